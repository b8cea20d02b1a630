//! `gaitplan plan --plots DIR`: one search feeds both the answer and the
//! figures.
//!
//! The request is planned once with the margin map and the series the
//! figures read; the answer printed keeps only what the request asked for,
//! so it is the same as without `--plots`. Fig. 9 compares both presets:
//! each is planned alike unless it is the request itself.

use crate::api::PlanRequest;
use crate::plan::search::Plan;
use crate::plan::{Job, Output, PlanJob};
use crate::plot::{write_figures, Figures, PlotError, DEFAULT_PLOT_STEPS};
use std::path::{Path, PathBuf};

/// A plan request searched for its figures.
pub struct Planned {
    /// The job as the request asked for it.
    asked: PlanJob,
    /// The same job with what the figures read.
    job: PlanJob,
    plan: Plan,
    presets: [(&'static str, PlanJob, Plan); 2],
    steps: usize,
}

/// Plans `req` (and both presets, unless one is `req` itself) for its
/// figures.
pub fn plan(req: &PlanRequest) -> crate::Result<Planned> {
    let asked = req.job()?;
    let steps = crate::plan::walk::validate_steps(req.steps.unwrap_or(DEFAULT_PLOT_STEPS))?;
    let job = for_figures(asked.clone());
    let plan = job.run()?;
    let [a, b] = ["paper-fig7", "paper-fig8"].map(|name| -> crate::Result<_> {
        let mut r = req.clone();
        r.preset = Some(name.to_string());
        let other = for_figures(r.job()?);
        let planned = if other == job {
            plan.clone()
        } else {
            other.run()?
        };
        Ok((name, other, planned))
    });
    Ok(Planned {
        presets: [a?, b?],
        asked,
        job,
        plan,
        steps,
    })
}

impl Planned {
    /// The answer the request asks for: the same as planning it without
    /// figures.
    pub fn answer(&self) -> crate::Result<Plan> {
        let mut answer = self.plan.clone();
        if !self.asked.map {
            answer.search.map = None;
        }
        if !self.asked.output.series {
            answer.series = None;
            answer.actuators.series = None;
        }
        answer.walk = self.asked.walk(&answer)?;
        Ok(answer)
    }

    /// Writes every figure into `dir`.
    pub fn draw(&self, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
        let (model, hip) = self.job.steady_hip(&self.plan)?;
        let [(a, ja, pa), (b, jb, pb)] = &self.presets;
        let figures = Figures {
            model: &model,
            plan: &self.plan,
            hip: &hip,
            steps: self.steps,
            presets: [(a, &ja.model, pa), (b, &jb.model, pb)],
        };
        write_figures(&figures, dir)
    }
}

/// `job` with the map and the series every figure reads, and no walk (the
/// figures draw their own).
fn for_figures(job: PlanJob) -> PlanJob {
    PlanJob {
        map: true,
        output: Output {
            series: true,
            steps: None,
        },
        ..job
    }
}

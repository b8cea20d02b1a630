//! `gaitplan plan --plots DIR`: one search feeds both the answer and the
//! figures.
//!
//! The request is planned once with the margin map and the series the
//! figures read; the answer printed keeps only what the request asked for,
//! so it is the same as without `--plots`. Fig. 9 compares both presets:
//! each is planned alike unless it is the request itself. A request with
//! `lateral` is planned in 3-D (docs/model.md §11) and draws the lateral
//! figures (`crate::plot::lateral`) from that plan.

use crate::api::PlanRequest;
use crate::plan::search::Plan;
use crate::plan::spatial::LateralPlan;
use crate::plan::{Job, LateralPlanJob, Output, PlanAnswer, PlanCallJob, PlanJob};
use crate::plot::lateral::{write_lateral_figures, LateralFigures};
use crate::plot::{write_figures, Figures, PlotError, DEFAULT_PLOT_STEPS};
use std::path::{Path, PathBuf};

/// A plan request searched for its figures.
pub struct Planned(Kind);

#[allow(clippy::large_enum_variant)] // one per command, moved once
enum Kind {
    Sagittal {
        /// The job as the request asked for it.
        asked: PlanJob,
        /// The same job with what the figures read.
        job: PlanJob,
        plan: Plan,
        presets: [(&'static str, PlanJob, Plan); 2],
        steps: usize,
    },
    Lateral {
        asked: LateralPlanJob,
        job: LateralPlanJob,
        plan: LateralPlan,
    },
}

/// Plans `req` (and, in the sagittal plane, both presets unless one is
/// `req` itself) for its figures.
pub fn plan(req: &PlanRequest) -> crate::Result<Planned> {
    let asked = match req.call_job()? {
        PlanCallJob::Sagittal(job) => job,
        PlanCallJob::Lateral(asked) => {
            // `steps` stays as asked: the 3-D planner answers it as it
            // does without figures.
            let job = LateralPlanJob {
                map: true,
                output: Output {
                    series: true,
                    ..asked.output
                },
                ..asked.clone()
            };
            let plan = job.run()?;
            return Ok(Planned(Kind::Lateral { asked, job, plan }));
        }
    };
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
    Ok(Planned(Kind::Sagittal {
        presets: [a?, b?],
        asked,
        job,
        plan,
        steps,
    }))
}

impl Planned {
    /// The answer the request asks for: the same as planning it without
    /// figures.
    pub fn answer(&self) -> crate::Result<PlanAnswer> {
        match &self.0 {
            Kind::Sagittal { asked, plan, .. } => {
                let mut answer = plan.clone();
                if !asked.map {
                    answer.search.map = None;
                }
                if !asked.output.series {
                    answer.series = None;
                    answer.actuators.series = None;
                }
                answer.walk = asked.walk(&answer)?;
                Ok(PlanAnswer::Sagittal(answer))
            }
            Kind::Lateral { asked, plan, .. } => {
                let mut answer = plan.clone();
                if !asked.map {
                    answer.search.map = None;
                    answer.search.lateral.map = None;
                }
                if !asked.output.series {
                    answer.series = None;
                    answer.actuators.series = None;
                    if let Some(walk) = answer.walk.as_mut() {
                        walk.series = None;
                        if let Some(a) = walk.actuators.as_mut() {
                            a.series = None;
                        }
                    }
                }
                Ok(PlanAnswer::Lateral(answer))
            }
        }
    }

    /// Writes every figure into `dir`.
    pub fn draw(&self, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
        match &self.0 {
            Kind::Sagittal {
                job,
                plan,
                presets,
                steps,
                ..
            } => {
                let (model, hip) = job.steady_hip(plan)?;
                let [(a, ja, pa), (b, jb, pb)] = presets;
                let figures = Figures {
                    model: &model,
                    plan,
                    hip: &hip,
                    steps: *steps,
                    presets: [(a, &ja.model, pa), (b, &jb.model, pb)],
                };
                write_figures(&figures, dir)
            }
            Kind::Lateral { job, plan, .. } => write_lateral_figures(
                &LateralFigures {
                    model: &job.model,
                    lateral: &job.search.lateral,
                    plan,
                },
                dir,
            ),
        }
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

//! The planner's entry points: a validated model plus what a call asks for,
//! run to the response it answers with.
//!
//! The wire layer (`api`) only decodes a request into a job and encodes what
//! the job returns; the CLI, the batch runner, the exports, the figures and
//! both transports run jobs. So "plan the whole walk when `steps` is set",
//! "walk with the best heel-off delay" and the terrain advice are written
//! once, here.

use crate::model::error::{Error, Result};
use crate::model::footsteps::Footsteps;
use crate::model::lateral::{Lateral, LateralKnots};
use crate::model::{Gait, HipKnots, Model};
use crate::motion::hip::HipTrajectory;
use crate::motion::sway::Sway;
use crate::plan::design::{design_range, Design, Problem};
use crate::plan::evaluate::Report;
use crate::plan::footsteps::FootstepWalk;
use crate::plan::optimise::optimise_footstep_walk;
use crate::plan::optimise::{
    optimise_lateral_until, optimise_until, shape_transitions, Optimised, Options,
};
use crate::plan::replan::{
    check_changes, references, replan, ContinuationHip, Measured, Reference, Replanned,
};
use crate::plan::search::{delay_models, plan_with_delays, Grid, Plan, Stop, MAX_GRID_POINTS};
use crate::plan::spatial::{
    evaluate_lateral, plan_lateral, LateralHip, LateralPlan, LateralSearch, SpatialStage,
};
use crate::plan::walk::{Walk, WalkReport, WalkSway};
use serde::Serialize;
use std::sync::atomic::AtomicUsize;

/// What an answer carries besides its summary (docs/api.md `output`, `steps`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Output {
    /// Time series of the steady period (and of the walk).
    pub series: bool,
    /// Also plan a whole walk of this many steady steps.
    pub steps: Option<usize>,
}

/// One planner call, ready to run.
pub trait Job: Send + 'static {
    type Output: Send + 'static;

    /// Runs the call, giving up once `stop` returns true (nobody waits for
    /// the answer any more); quick calls never look.
    fn run_until(&self, stop: Stop) -> Result<Self::Output>;

    /// Runs the call to the end.
    fn run(&self) -> Result<Self::Output> {
        self.run_until(&|| false)
    }

    /// Runs the call here and now when it is quick, about as long as
    /// handing it to another thread would take: `None` when it is not.
    fn run_quick(&self) -> Option<Result<Self::Output>> {
        None
    }

    /// How many hip trajectories the call evaluated (or would have), for
    /// `/metrics`.
    fn evaluations(result: &Result<Self::Output>) -> u64;
}

/// `evaluate`: the report of one given hip.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluateJob {
    pub model: Model,
    pub hip: HipKnots,
    pub output: Output,
    /// The lateral plane and its knots: evaluate in 3-D (docs/model.md §11).
    pub lateral: Option<LateralHip>,
    /// A footstep walk to evaluate (docs/model.md §12), with `lateral`.
    pub footsteps: Option<Footsteps>,
}

impl EvaluateJob {
    /// The steady hip this job evaluates.
    pub fn steady_hip(&self) -> HipTrajectory {
        HipTrajectory::two_knot(&self.model.gait, self.hip)
    }
}

/// Most samples per period of an evaluate that [`Job::run_quick`] runs.
const QUICK_SAMPLES: usize = 500;

impl EvaluateJob {
    /// The sagittal evaluate on a prepared stage, with the walk when asked.
    fn run_on(&self, stage: &crate::plan::evaluate::Stage) -> Result<Report> {
        let mut report = crate::plan::evaluate::evaluate_on(stage, self.hip, self.output.series)
            .map_err(advice(&self.model))?;
        report.walk = walk(&self.model, &self.steady_hip(), self.output)?;
        Ok(report)
    }
}

impl Job for EvaluateJob {
    type Output = Report;

    fn run_until(&self, _stop: Stop) -> Result<Report> {
        if let Some((lateral, knots)) = &self.lateral {
            let mut report =
                evaluate_lateral(&self.model, lateral, self.hip, *knots, self.output.series)?;
            let sway = Sway::two_knot(&self.model.gait, *knots);
            report.walk = match &self.footsteps {
                Some(plan) => {
                    let stage = SpatialStage::new(&self.model, lateral)?;
                    let walk = FootstepWalk::new(
                        &self.model,
                        lateral,
                        plan.clone(),
                        &self.steady_hip(),
                        &sway,
                    )?;
                    Some(walk.evaluate(&stage, self.output.series)?)
                }
                None => walk_3d(
                    &self.model,
                    lateral,
                    &self.steady_hip(),
                    &sway,
                    self.output,
                    None,
                )?,
            };
            return Ok(report);
        }
        let stage = crate::plan::stages::shared().stage(&self.model);
        self.run_on(&stage)
    }

    /// A sagittal evaluate without series or walk whose stage is kept: a
    /// margin and the actuator peaks, ≈ 100 µs at the default sampling.
    fn run_quick(&self) -> Option<Result<Report>> {
        let simple = self.lateral.is_none() && self.output == Output::default();
        if !simple || self.model.samples > QUICK_SAMPLES {
            return None;
        }
        let stage = crate::plan::stages::shared().kept(&self.model)?;
        Some(self.run_on(&stage))
    }

    fn evaluations(result: &Result<Report>) -> u64 {
        match result {
            Ok(_) | Err(Error::Unreachable { .. } | Error::Airborne { .. }) => 1,
            Err(
                Error::InvalidJson { .. }
                | Error::InvalidField { .. }
                | Error::NoFeasiblePoint { .. }
                | Error::Cancelled { .. },
            ) => 0,
        }
    }
}

/// `plan`: the grid search (with the heel-off delays, when searched).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanJob {
    pub model: Model,
    pub grid: Grid,
    /// The heel-off delays to search too, if asked for.
    pub delays: Option<Vec<f64>>,
    /// Return the margin map.
    pub map: bool,
    pub output: Output,
}

/// A `plan` answer: sagittal, or 3-D with the lateral plane.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
#[allow(clippy::large_enum_variant)] // one per call, moved once
pub enum PlanAnswer {
    Sagittal(Plan),
    Lateral(LateralPlan),
}

impl PlanJob {
    /// The model and steady hip of a plan's answer: the best knots, with the
    /// best heel-off delay when that was searched.
    pub fn steady_hip(&self, plan: &Plan) -> Result<(Model, HipTrajectory)> {
        let gait = Gait {
            heel_off_delay: plan
                .hip
                .heel_off_delay
                .unwrap_or(self.model.gait.heel_off_delay),
            ..self.model.gait
        };
        let model = self.model.with_gait(gait)?;
        let hip = HipTrajectory::two_knot(&model.gait, plan.hip.knots());
        Ok((model, hip))
    }

    /// The whole walk `output.steps` asks for around a plan's best point.
    pub fn walk(&self, plan: &Plan) -> Result<Option<WalkReport>> {
        if self.output.steps.is_none() {
            return Ok(None);
        }
        let (model, hip) = self.steady_hip(plan)?;
        walk(&model, &hip, self.output)
    }
}

impl Job for PlanJob {
    type Output = Plan;

    fn run_until(&self, stop: Stop) -> Result<Plan> {
        let mut plan = plan_with_delays(
            &self.model,
            &self.grid,
            self.delays.as_deref(),
            self.map,
            self.output.series,
            stop,
        )
        .map_err(advice(&self.model))?;
        plan.walk = self.walk(&plan)?;
        Ok(plan)
    }

    /// Every grid point, plus the best point's full report.
    fn evaluations(result: &Result<Plan>) -> u64 {
        match result {
            Ok(plan) => plan.search.evaluated as u64 + 1,
            Err(Error::NoFeasiblePoint { evaluated, .. } | Error::Cancelled { evaluated }) => {
                *evaluated as u64
            }
            Err(
                Error::InvalidJson { .. }
                | Error::InvalidField { .. }
                | Error::Unreachable { .. }
                | Error::Airborne { .. },
            ) => 0,
        }
    }
}

/// `plan` with the lateral plane: the decoupled 3-D method (docs/model.md
/// §11).
#[derive(Debug, Clone, PartialEq)]
pub struct LateralPlanJob {
    pub model: Model,
    pub grid: Grid,
    pub search: LateralSearch,
    /// The heel-off delays to search too, if asked for: the decoupled
    /// search is run on each delay's stage and the best 3-D margin wins.
    pub delays: Option<Vec<f64>>,
    /// Return both stages' margin maps.
    pub map: bool,
    pub output: Output,
}

impl LateralPlanJob {
    /// The model, steady hip and sway of a plan's answer: the best knots,
    /// with the best heel-off delay when that was searched.
    pub fn steady(&self, plan: &LateralPlan) -> Result<(Model, HipTrajectory, Sway)> {
        let h = &plan.hip;
        let gait = Gait {
            heel_off_delay: h.heel_off_delay.unwrap_or(self.model.gait.heel_off_delay),
            ..self.model.gait
        };
        let model = self.model.with_gait(gait)?;
        let hip = HipTrajectory::two_knot(
            &model.gait,
            HipKnots {
                x_sd: h.x_sd,
                x_ed: h.x_ed,
            },
        );
        let sway = Sway::two_knot(
            &model.gait,
            LateralKnots {
                y_s: h.y_s,
                y_e: h.y_e,
            },
        );
        Ok((model, hip, sway))
    }

    /// The decoupled search on every delay's stage (the model's own delay
    /// when none is searched); the largest 3-D margin wins, ties going to
    /// the earliest delay, and the counts add up over all delays (as the
    /// sagittal search over delays does).
    fn search_delays(&self, stop: Stop) -> Result<LateralPlan> {
        let delays = self.delays.as_deref();
        let (xs, xe) = self.grid.axes()?;
        let (ys, ye) = self.search.axes(self.grid.resolution)?;
        let tries = delays.map_or(1, <[f64]>::len);
        let points = (xs.len() * xe.len()).max(ys.len() * ye.len());
        if points * tries > MAX_GRID_POINTS {
            return Err(Error::field(
                "search.resolution",
                format!(
                    "{points} grid points for each of {tries} heel-off delays exceed \
                     {MAX_GRID_POINTS}"
                ),
            ));
        }
        let (mut evaluated, mut infeasible) = ([0; 2], [0; 2]);
        let mut best: Option<LateralPlan> = None;
        for model in delay_models(&self.model, delays)? {
            let found = plan_lateral(
                &model,
                &self.grid,
                &self.search,
                self.map,
                self.output.series,
                stop,
            );
            match found {
                Ok(mut plan) => {
                    let s = &plan.search;
                    evaluated = [
                        evaluated[0] + s.evaluated,
                        evaluated[1] + s.lateral.evaluated,
                    ];
                    infeasible = [
                        infeasible[0] + s.infeasible,
                        infeasible[1] + s.lateral.infeasible,
                    ];
                    if best.as_ref().is_none_or(|b| plan.margin.min > b.margin.min) {
                        plan.hip.heel_off_delay = delays.map(|_| model.gait.heel_off_delay);
                        best = Some(plan);
                    }
                }
                Err(Error::NoFeasiblePoint {
                    evaluated: e,
                    infeasible: i,
                    ..
                }) => {
                    evaluated[0] += e;
                    infeasible[0] += i;
                }
                Err(Error::Cancelled { evaluated: e }) => {
                    return Err(Error::Cancelled {
                        evaluated: evaluated[0] + evaluated[1] + e,
                    })
                }
                Err(e) => return Err(e),
            }
        }
        let mut plan = best.ok_or(Error::NoFeasiblePoint {
            evaluated: evaluated[0] + evaluated[1],
            infeasible: infeasible[0] + infeasible[1],
            lower_hip: None,
        })?;
        plan.search.evaluated = evaluated[0];
        plan.search.infeasible = infeasible[0];
        plan.search.lateral.evaluated = evaluated[1];
        plan.search.lateral.infeasible = infeasible[1];
        Ok(plan)
    }
}

impl Job for LateralPlanJob {
    type Output = LateralPlan;

    fn run_until(&self, stop: Stop) -> Result<LateralPlan> {
        let mut plan = self.search_delays(stop)?;
        let (model, hip, sway) = self.steady(&plan)?;
        plan.walk = walk_3d(
            &model,
            &self.search.lateral,
            &hip,
            &sway,
            self.output,
            Some((&Options::default(), stop)),
        )?;
        Ok(plan)
    }

    /// Both stages' grid points, plus the best point's full report.
    fn evaluations(result: &Result<LateralPlan>) -> u64 {
        match result {
            Ok(p) => (p.search.evaluated + p.search.lateral.evaluated) as u64 + 1,
            Err(Error::NoFeasiblePoint { evaluated, .. } | Error::Cancelled { evaluated }) => {
                *evaluated as u64
            }
            Err(_) => 0,
        }
    }
}

/// What a `plan` call runs: sagittal, or 3-D with `lateral`.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanCallJob {
    Sagittal(PlanJob),
    Lateral(LateralPlanJob),
}

impl Job for PlanCallJob {
    type Output = PlanAnswer;

    fn run_until(&self, stop: Stop) -> Result<PlanAnswer> {
        match self {
            PlanCallJob::Sagittal(j) => j.run_until(stop).map(PlanAnswer::Sagittal),
            PlanCallJob::Lateral(j) => j.run_until(stop).map(PlanAnswer::Lateral),
        }
    }

    fn evaluations(result: &Result<PlanAnswer>) -> u64 {
        match result {
            Ok(PlanAnswer::Sagittal(p)) => PlanJob::evaluations(&Ok(p.clone())),
            Ok(PlanAnswer::Lateral(p)) => LateralPlanJob::evaluations(&Ok(p.clone())),
            Err(e) => PlanJob::evaluations(&Err(e.clone())),
        }
    }
}

/// `optimise`: the SQP over the hip family of docs/model.md §9.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimiseJob {
    pub model: Model,
    pub options: Options,
    pub output: Output,
    /// The lateral plane and the start's lateral knots: optimise the x and
    /// y knots together on the 3-D margin (docs/model.md §11).
    pub lateral: Option<LateralHip>,
    /// A footstep walk whose hip to optimise (docs/model.md §12).
    pub footsteps: Option<Footsteps>,
}

impl OptimiseJob {
    /// The steady hip through the optimised knots.
    pub fn steady_hip(&self, optimised: &Optimised) -> HipTrajectory {
        let (t, x): (Vec<f64>, Vec<f64>) = optimised.hip.knots.iter().map(|k| (k.t, k.x)).unzip();
        HipTrajectory::through(&self.model.gait, &t, &x)
    }

    /// With the lateral plane, the steady sway through the optimised y
    /// knots: they are the even step's `y_h` and `Sway::through` takes the
    /// odd step's, their negatives.
    pub fn steady_sway(&self, optimised: &Optimised) -> Option<Sway> {
        let y = optimised.hip.y_knots.as_ref()?;
        let (t, v): (Vec<f64>, Vec<f64>) = y.iter().map(|k| (k.t, -k.y)).unzip();
        Some(Sway::through(&self.model.gait, &t, &v))
    }
}

impl OptimiseJob {
    /// With `footsteps`: the walk optimised from the evaluate hip of the
    /// steady optimum's two-knot summary `out` (which the whole walk's
    /// family holds exactly), with the stage that scores it.
    pub fn footstep_walk(
        &self,
        out: &Optimised,
        stop: Stop,
    ) -> Result<Option<(SpatialStage, FootstepWalk)>> {
        let (Some(plan), Some((lateral, sway))) = (&self.footsteps, &self.lateral) else {
            return Ok(None);
        };
        let g = &self.model.gait;
        let h = &out.hip;
        let hip = HipTrajectory::two_knot(
            g,
            HipKnots {
                x_sd: h.x_sd,
                x_ed: h.x_ed,
            },
        );
        let knots = LateralKnots {
            y_s: h.y_s.unwrap_or(sway.y_s),
            y_e: h.y_e.unwrap_or(sway.y_e),
        };
        let stage = SpatialStage::new(&self.model, lateral)?;
        let walk = FootstepWalk::new(
            &self.model,
            lateral,
            plan.clone(),
            &hip,
            &Sway::two_knot(g, knots),
        )?;
        let (walk, _) = optimise_footstep_walk(&stage, walk, &self.options, stop)?;
        Ok(Some((stage, walk)))
    }
}

impl Job for OptimiseJob {
    type Output = Optimised;

    fn run_until(&self, stop: Stop) -> Result<Optimised> {
        if let Some((lateral, sway)) = &self.lateral {
            let mut out = optimise_lateral_until(
                &self.model,
                lateral,
                *sway,
                &self.options,
                self.output.series,
                stop,
            )?;
            if let Some((stage, walk)) = self.footstep_walk(&out, stop)? {
                out.walk = Some(walk.evaluate(&stage, self.output.series)?);
                return Ok(out);
            }
            if let (Some(sway), Some(steps)) = (self.steady_sway(&out), self.output.steps) {
                let (stage, walk, sway) = spatial_walk(
                    &self.model,
                    lateral,
                    &self.steady_hip(&out),
                    &sway,
                    steps,
                    Some((&self.options, stop)),
                )?;
                out.walk = Some(stage.evaluate_walk(&walk, &sway, self.output.series)?);
            }
            return Ok(out);
        }
        let mut out = optimise_until(&self.model, &self.options, self.output.series, stop)
            .map_err(advice(&self.model))?;
        if self.output.steps.is_some() {
            out.walk = walk(&self.model, &self.steady_hip(&out), self.output)?;
        }
        Ok(out)
    }

    /// Every iterate tried and the report of the result (the start grid's
    /// points are not counted).
    fn evaluations(result: &Result<Optimised>) -> u64 {
        match result {
            Ok(o) => o.iterations.len() as u64 + 2,
            Err(
                Error::InvalidJson { .. }
                | Error::InvalidField { .. }
                | Error::Unreachable { .. }
                | Error::Airborne { .. }
                | Error::NoFeasiblePoint { .. }
                | Error::Cancelled { .. },
            ) => 0,
        }
    }
}

/// `replan`: a footstep walk's continuation from the measured state
/// (docs/model.md §12, *Replanning*).
#[derive(Debug, Clone, PartialEq)]
pub struct ReplanJob {
    /// The walk as `optimise` plans it (with `footsteps`).
    pub walk: OptimiseJob,
    pub from: Measured,
    /// The footsteps the walk was planned with, when they changed.
    pub planned: Option<Footsteps>,
    pub warm: Option<ContinuationHip>,
}

impl ReplanJob {
    /// The kept walk (its stage and optimised hip), built as `optimise`
    /// plans it when not kept; and whether it was kept.
    pub fn reference(&self, stop: Stop) -> Result<(std::sync::Arc<Reference>, bool)> {
        let job = &self.walk;
        let key = format!(
            "{:?}",
            (&job.model, &job.lateral, &job.footsteps, &job.options)
        );
        references().get_or_build(key, || {
            let (lateral, sway) = job.lateral.as_ref().expect("replan walks have lateral");
            let out =
                optimise_lateral_until(&job.model, lateral, *sway, &job.options, false, stop)?;
            let (stage, walk) = job
                .footstep_walk(&out, stop)?
                .expect("replan walks have footsteps");
            let sway = job.steady_sway(&out).expect("replan walks have lateral");
            Ok(Reference::new(stage, walk, (job.steady_hip(&out), sway)))
        })
    }

    /// The answer, the kept walk and the continuation itself (which the
    /// exports sample).
    pub fn continuation(
        &self,
        stop: Stop,
    ) -> Result<(Replanned, std::sync::Arc<Reference>, FootstepWalk)> {
        if let (Some(planned), Some(now)) = (&self.planned, &self.walk.footsteps) {
            check_changes(planned, now, self.from.t)?;
        }
        let (reference, kept) = self.reference(stop)?;
        let (mut out, walk) = replan(
            &reference,
            &self.from,
            self.warm.as_ref(),
            &self.walk.options,
            self.walk.output.series,
            stop,
        )?;
        out.kept = kept;
        Ok((out, reference, walk))
    }
}

impl Job for ReplanJob {
    type Output = Replanned;

    fn run_until(&self, stop: Stop) -> Result<Replanned> {
        self.continuation(stop).map(|(out, _, _)| out)
    }

    fn evaluations(result: &Result<Replanned>) -> u64 {
        u64::from(result.is_ok())
    }
}

impl Job for Problem {
    type Output = Design;

    fn run_until(&self, stop: Stop) -> Result<Design> {
        design_range(self, 0..self.candidates(), stop, &AtomicUsize::new(0))
    }

    /// Every hip trajectory tried over all candidates.
    fn evaluations(result: &Result<Design>) -> u64 {
        match result {
            Ok(d) => d.counts.evaluated as u64,
            Err(Error::Cancelled { evaluated }) => *evaluated as u64,
            Err(
                Error::InvalidJson { .. }
                | Error::InvalidField { .. }
                | Error::Unreachable { .. }
                | Error::Airborne { .. }
                | Error::NoFeasiblePoint { .. },
            ) => 0,
        }
    }
}

/// The whole walk around the steady hip, when `output.steps` asks for one.
fn walk(model: &Model, hip: &HipTrajectory, output: Output) -> Result<Option<WalkReport>> {
    output
        .steps
        .map(|n| {
            Walk::new(model, hip, n)
                .evaluate(output.series)
                .map_err(advice(model))
        })
        .transpose()
}

/// The whole walk in 3-D around the steady hip and sway (docs/model.md
/// §11), when `output.steps` asks for one; `plan` shapes its transitions
/// with the default options (docs/walk.md §7).
fn walk_3d(
    model: &Model,
    lateral: &Lateral,
    hip: &HipTrajectory,
    sway: &Sway,
    output: Output,
    shaped: Option<(&Options, Stop)>,
) -> Result<Option<WalkReport>> {
    output
        .steps
        .map(|n| {
            let (stage, walk, sway) = spatial_walk(model, lateral, hip, sway, n, shaped)?;
            stage.evaluate_walk(&walk, &sway, output.series)
        })
        .transpose()
}

/// The 3-D walk of `steps` steps around the steady hip and sway
/// (docs/walk.md §7) with the stage that evaluates it; `optimise` passes
/// its options, and the walk's transitions are shaped on their margins.
pub fn spatial_walk(
    model: &Model,
    lateral: &Lateral,
    hip: &HipTrajectory,
    sway: &Sway,
    steps: usize,
    shaped: Option<(&Options, Stop)>,
) -> Result<(SpatialStage, Walk, WalkSway)> {
    let stage = SpatialStage::new(model, lateral)?;
    let walk = Walk::new(model, hip, steps);
    let walk_sway = walk.sway(sway);
    let (walk, walk_sway) = match shaped {
        Some((options, stop)) => shape_transitions(&stage, walk, walk_sway, options, stop)?,
        None => (walk, walk_sway),
    };
    Ok((stage, walk, walk_sway))
}

/// On a terrain, `unreachable` and `no_feasible_point` say how low the hip
/// should go: `0.745 − 1.5·|Δz|` keeps a fig7 gait's whole box reachable
/// with the default robot (docs/model.md §10).
fn advice(model: &Model) -> impl Fn(Error) -> Error {
    let terrain = !model.ground.is_level();
    let hip = 0.745 - 1.5 * model.ground.rise.abs();
    move |e| if terrain { e.with_lower_hip(hip) } else { e }
}

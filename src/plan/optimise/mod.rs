//! `optimise`: beyond the paper's grid. A trust-region SQP over the hip knot
//! values (docs/model.md §9), each step a convex QP (`active_set`, or Clarabel) over the
//! ZMP margin linearised at every evaluation instant.
//!
//! At the current knots `p`, every instant `i` has gaps `a_i = x_zmp − x_min`
//! and `b_i = x_max − x_zmp` and an exact gradient `J_i = ∂x_zmp,i/∂p`
//! (forward-mode duals through the leg chain, times the spline basis). Each
//! QP in `(δ, s)` maximises `s − (ρ/2)‖δ‖² − w·E(p+δ)` subject to
//! `a_i + J_i δ ≥ s`, `b_i − J_i δ ≥ s`, `‖δ‖∞ ≤ Δ`, the search box of §5 on
//! `x_sd` and `x_ed`, and every hip–ankle distance linearised below
//! `(l_th + l_sh)(1 − κ)`. A step is kept when the re-evaluated objective
//! improves by at least a tenth of the prediction; `Δ` grows on good
//! agreement and shrinks otherwise.

mod active_set;
mod family;
pub mod qp;
mod spatial;
mod walk;

pub(crate) use walk::{optimise_continuation, Continuation};
pub use walk::{optimise_footstep_walk, shape_transitions, Guess};

pub use family::HipFamily;
pub use spatial::LateralKnot;

use crate::model::error::{Error, Result};
use crate::model::{HipKnots, Model};
use crate::plan::evaluate::Stage;
use crate::plan::report::{MarginReport, Series, Warning};
use crate::plan::search::{grid_best, grid_search, Grid};
use qp::Qp;
use serde::Serialize;
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};

/// Reachability safety factor κ: legs stay below `(1 − κ)` of full stretch
/// (0.08 mm on the default 0.8 m leg), so the knee never locks.
pub const REACH_MARGIN: f64 = 1e-4;
/// Proximal weight ρ on the step (1/m): keeps each QP strictly convex.
const PROXIMAL: f64 = 1e-4;
/// Resolution of the default start's grid (m) (docs/model.md §9).
pub const START_RESOLUTION: f64 = 0.01;
const INITIAL_RADIUS: f64 = 0.005;
const MAX_RADIUS: f64 = 0.05;
const MIN_RADIUS: f64 = 1e-9;
/// Accept a step when the actual gain is at least this share of the
/// predicted one.
const ACCEPT_RATIO: f64 = 0.1;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// `m`: extra knots per phase (0 is the paper's two-knot family).
    pub knots_per_phase: usize,
    /// `w` (s³/m) on `∫ẍ_h² dt`.
    pub smoothness_weight: f64,
    pub max_iterations: usize,
    /// Stop when the predicted gain falls below this (m).
    pub tolerance: f64,
    /// Starting `(x_sd, x_ed)`; `None` for the 10 mm grid's best point.
    pub start: Option<HipKnots>,
    /// The QP solver (the library's choice: the API always takes the
    /// default).
    pub solver: qp::Solver,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            knots_per_phase: 0,
            smoothness_weight: 1e-4,
            max_iterations: 50,
            tolerance: 1e-7,
            start: None,
            solver: qp::Solver::default(),
        }
    }
}

/// Most extra knots per phase: the flat-footed Fig. 8 gait needs about 16
/// per phase to beat ZMP preview control in the sagittal plane, and 32 to
/// reach the lateral plane's ceiling (README, *Optimiser*).
pub const MAX_KNOTS_PER_PHASE: usize = 32;
/// Most SQP iterations (docs/api.md).
pub const MAX_ITERATIONS: usize = 1000;

impl Options {
    pub fn validate(&self) -> Result<()> {
        if self.knots_per_phase > MAX_KNOTS_PER_PHASE {
            return Err(Error::field(
                "knots_per_phase",
                format!(
                    "must be 0 to {MAX_KNOTS_PER_PHASE}, got {}",
                    self.knots_per_phase
                ),
            ));
        }
        let w = self.smoothness_weight;
        if !(w.is_finite() && w >= 0.0) {
            return Err(Error::field(
                "smoothness_weight",
                format!("must be >= 0, got {}", crate::model::error::Shown(w)),
            ));
        }
        if !(1..=MAX_ITERATIONS).contains(&self.max_iterations) {
            return Err(Error::field(
                "max_iterations",
                format!("must be 1 to {MAX_ITERATIONS}, got {}", self.max_iterations),
            ));
        }
        let t = self.tolerance;
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::field(
                "tolerance",
                format!("must be > 0, got {}", crate::model::error::Shown(t)),
            ));
        }
        match self.start {
            Some(s) => crate::plan::evaluate::finite_knots(s, ["start.x_sd", "start.x_ed"]),
            None => Ok(()),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The predicted gain fell below `tolerance`.
    Converged,
    MaxIterations,
    /// The trust region shrank to nothing without progress.
    Stalled,
    /// The given start was unreachable or airborne; the optimiser restarted
    /// from the nearest feasible point of the 10 mm grid.
    InfeasibleStart,
    /// Stopped early because nobody waits for the answer any more (the
    /// service's client went away or its deadline passed).
    Cancelled,
}

#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Iteration {
    /// Margin at the iterate after this step (m).
    pub margin: f64,
    /// Euclidean length of the step tried (m).
    pub step: f64,
    /// Trust radius after this step (m).
    pub trust_radius: f64,
    pub accepted: bool,
    /// The QP solver's status for this QP (`Solved`, or Clarabel's).
    pub solver_status: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Knot {
    /// Step-local time (s).
    pub t: f64,
    /// `x_h − kD_s` (m).
    pub x: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct OptimisedHip {
    pub x_sd: f64,
    pub x_ed: f64,
    pub knots: Vec<Knot>,
    /// With the lateral plane: the lateral knots (docs/model.md §11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_e: Option<f64>,
    /// With the lateral plane: `y_h` at the knot times of the even step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_knots: Option<Vec<LateralKnot>>,
}

/// The `optimise` response (docs/api.md).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Optimised {
    pub hip: OptimisedHip,
    pub margin: MarginReport,
    pub start_margin: f64,
    pub iterations: Vec<Iteration>,
    pub status: Status,
    /// `√(∫ẍ_h² dt / T_c)` of the result (m/s²).
    pub hip_rms_acceleration: f64,
    /// With the lateral plane: `√(∫ÿ_h² dt / T_c)` (m/s²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_rms_acceleration: Option<f64>,
    /// Peak joint torques and velocities over the result's period (in 3-D
    /// with the roll and yaw joints).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actuators: Option<crate::motion::dynamics::Actuators>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
    /// The whole walk, when `steps` was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walk: Option<crate::plan::walk::WalkReport>,
}

/// What the SQP works with at one iterate.
struct Point {
    p: Vec<f64>,
    margin: f64,
    objective: f64,
}

struct Sqp<'a> {
    stage: &'a Stage,
    family: HipFamily,
    options: Options,
    boxes: ([f64; 2], [f64; 2]),
    reach_limit: f64,
    /// The last QP's active rows.
    warm: RefCell<Vec<u64>>,
}

impl Problem for Sqp<'_> {
    fn point(&self, p: Vec<f64>) -> Result<Point> {
        let margin = self.stage.margin(&self.family.trajectory(&p))?.min;
        let objective =
            margin - self.options.smoothness_weight * self.family.acceleration_energy(&p);
        Ok(Point {
            p,
            margin,
            objective,
        })
    }

    /// The QP at `x` with trust radius `radius`; returns the step, the
    /// predicted objective gain and the QP solver's status.
    fn step(&self, x: &Point, radius: f64) -> Result<(Vec<f64>, f64, String, bool)> {
        let fam = &self.family;
        let n = fam.len();
        let lin = self.stage.linearise(&fam.trajectory(&x.p))?;
        // Rows that cannot bind inside the trust region are left out: the
        // model's value is at most U, and a row whose gap stays above U over
        // the whole box never binds. ‖J_i‖₁ with J = Σ_order
        // diag(∂x_zmp/∂order)·B_order, one for each side of the region (they
        // differ only where the region moves with the hip, on stairs).
        let l1 = |i: usize, g: [f64; 3]| {
            (0..n)
                .map(|k| {
                    (0..3)
                        .map(|o| g[o] * fam.basis[o][(i, k)])
                        .sum::<f64>()
                        .abs()
                })
                .sum::<f64>()
        };
        let reach_bound =
            |i: usize| l1(i, lin[i].lower_gradient).max(l1(i, lin[i].upper_gradient)) * radius;
        let bounds: Vec<f64> = (0..lin.len()).map(reach_bound).collect();
        let upper_bound = lin
            .iter()
            .zip(&bounds)
            .map(|(r, b)| r.lower.min(r.upper) + b)
            .fold(f64::INFINITY, f64::min);
        let w = self.options.smoothness_weight;
        let mut qp = StepQp::new(&[(fam, &x.p)], w, radius, self.options.solver);
        for (i, r) in lin.iter().enumerate() {
            // lower + ∇lower·δ ≥ s and upper − J_upper·δ ≥ s.
            if r.lower - bounds[i] <= upper_bound {
                let a = StepQp::local(0, fam, i, &r.lower_gradient, -1.0);
                qp.row(row_key(HALF_PLANE, i, 0), &a, 1.0, r.lower);
            }
            if r.upper - bounds[i] <= upper_bound {
                let a = StepQp::local(0, fam, i, &r.upper_gradient, 1.0);
                qp.row(row_key(HALF_PLANE, i, 1), &a, 1.0, r.upper);
            }
            // ℓ + (∂ℓ/∂x_h)·δx_h ≤ (l_th + l_sh)(1 − κ) where the limit is
            // within reach.
            let b0: f64 = (0..n).map(|k| fam.basis[0][(i, k)].abs()).sum();
            for (j, &(l, dl)) in r.legs.iter().enumerate() {
                if l + dl.abs() * b0 * radius >= self.reach_limit {
                    let a = StepQp::local(0, fam, i, &[dl, 0.0, 0.0], 1.0);
                    qp.row(row_key(REACH, i, j), &a, 0.0, self.reach_limit - l);
                }
            }
        }
        qp.bound(0, self.boxes.0, x.p[0]);
        qp.bound(fam.ed_index, self.boxes.1, x.p[fam.ed_index]);
        let Some((delta, s, status)) = qp.solve(&[(0, n)], &self.warm) else {
            return Ok((vec![0.0; n], 0.0, qp.status, false));
        };
        let trial: Vec<f64> = x.p.iter().zip(&delta).map(|(a, b)| a + b).collect();
        let predicted = (s - w * fam.acceleration_energy(&trial)) - x.objective;
        Ok((delta, predicted, status, true))
    }
}

/// The QP of one SQP step over one or more hip families: each family's
/// knot changes `δp` and moment changes `δM` (at its offset), then `s`.
/// Its objective is `−s + (ρ/2)‖δp‖² + w·E(M + δM)` (constants dropped),
/// under the families' continuity and the trust region `‖δp‖∞ ≤ Δ`.
struct StepQp {
    qp: Qp,
    s: usize,
    /// The QP solver's status of the last solve.
    status: String,
}

impl StepQp {
    fn new(families: &[(&HipFamily, &[f64])], w: f64, radius: f64, solver: qp::Solver) -> StepQp {
        let total: usize = families.iter().map(|(f, _)| 2 * f.len()).sum();
        let mut qp = Qp::new(total + 1);
        qp.solver = solver;
        let mut offset = 0;
        for (fam, p) in families {
            let n = fam.len();
            let m = fam.moments(p);
            // ∇(wE) = 2wQ_M·M and the Hessian 2wQ_M, in the moments.
            for (k, l, v) in fam.moment_energy() {
                qp.p[offset + n + k][offset + n + l] += 2.0 * w * v;
                qp.q[offset + n + k] += 2.0 * w * v * m[l];
            }
            for k in 0..n {
                qp.p[offset + k][offset + k] += PROXIMAL;
            }
            for e in fam.continuity() {
                qp.equalities
                    .push(e.into_iter().map(|(c, v)| (offset + c, v)).collect());
            }
            offset += 2 * n;
        }
        qp.q[total] = -1.0;
        qp.epigraph = Some(total);
        let mut out = StepQp {
            qp,
            s: total,
            status: String::new(),
        };
        let mut offset = 0;
        for (fam, _) in families {
            for k in 0..fam.len() {
                out.row(
                    row_key(TRUST, offset + k, 0),
                    &[(offset + k, 1.0)],
                    0.0,
                    radius,
                );
                out.row(
                    row_key(TRUST, offset + k, 1),
                    &[(offset + k, -1.0)],
                    0.0,
                    radius,
                );
            }
            offset += 2 * fam.len();
        }
        out
    }

    /// `sign·Σ_order g[order]·∂(x, ẋ, ẍ)[order](t_i)` as a sparse row over
    /// the family at `offset`.
    fn local(offset: usize, fam: &HipFamily, i: usize, g: &[f64], sign: f64) -> Vec<(usize, f64)> {
        let l = &fam.local[i];
        (0..4)
            .map(|k| {
                let c = (0..3).map(|o| g[o] * l.coef[o][k]).sum::<f64>();
                (offset + l.vars[k], sign * c)
            })
            .collect()
    }

    /// `a·δ + s_coef·s ≤ b`, named `key` (see [`row_key`]).
    fn row(&mut self, key: u64, a: &[(usize, f64)], s_coef: f64, b: f64) {
        let mut entries: Vec<(usize, f64)> = Vec::with_capacity(a.len() + 1);
        for &(c, v) in a {
            match entries.iter_mut().find(|e| e.0 == c) {
                Some(e) => e.1 += v,
                None => entries.push((c, v)),
            }
        }
        entries.push((self.s, s_coef));
        self.qp.keyed_sparse_row(key, entries, b);
    }

    /// `lo ≤ p_var + δ_var ≤ hi`.
    fn bound(&mut self, var: usize, [lo, hi]: [f64; 2], p: f64) {
        self.row(row_key(BOX, var, 0), &[(var, 1.0)], 0.0, hi - p);
        self.row(row_key(BOX, var, 1), &[(var, -1.0)], 0.0, p - lo);
    }

    /// Solves from the last step's active set `warm` (then updated); the
    /// knot changes of the families' `(offset, len)` in order, and `s`, or
    /// `None` (the status kept) when the solver gave nothing usable.
    fn solve(
        &mut self,
        families: &[(usize, usize)],
        warm: &RefCell<Vec<u64>>,
    ) -> Option<(Vec<f64>, f64, String)> {
        self.qp.warm = warm.borrow().clone();
        let sol = self.qp.solve();
        *warm.borrow_mut() = sol.active.clone();
        self.status = sol.status.clone();
        if !sol.usable {
            return None;
        }
        let delta = families
            .iter()
            .flat_map(|&(o, n)| sol.x[o..o + n].iter().copied())
            .collect();
        Some((delta, sol.x[self.s], sol.status))
    }
}

/// Kinds of QP rows, for [`row_key`].
const HALF_PLANE: u64 = 0;
const REACH: u64 = 1;
const TRUST: u64 = 2;
const BOX: u64 = 3;

/// A row's name from one SQP step to the next: its kind, instant (or
/// variable) and index there. Below 2⁵³, so a JSON client keeps it exact.
fn row_key(kind: u64, i: usize, j: usize) -> u64 {
    ((i as u64) << 20) | (kind << 16) | j as u64
}

/// The kind of a row from its key.
fn row_kind(key: u64) -> u64 {
    (key >> 16) & 0xf
}

/// The instant and half-plane of a half-plane row's key.
fn half_plane_of(key: u64) -> Option<(usize, usize)> {
    (row_kind(key) == HALF_PLANE).then_some(((key >> 20) as usize, (key & 0xffff) as usize))
}

/// Whether a row belongs to an instant (a half-plane or a leg's reach),
/// not to a variable's bound.
fn instant_row(key: u64) -> bool {
    matches!(row_kind(key), HALF_PLANE | REACH)
}

/// One problem of the trust-region loop: the objective at a point and the
/// QP step from it (`(δ, predicted gain, the QP solver's status, usable)`).
trait Problem {
    fn point(&self, p: Vec<f64>) -> Result<Point>;
    fn step(&self, x: &Point, radius: f64) -> Result<(Vec<f64>, f64, String, bool)>;
}

/// The trust-region loop of docs/model.md §9 from `x`: the best point, the
/// iterations and why it stopped.
fn trust_region(
    problem: &impl Problem,
    mut x: Point,
    options: &Options,
    stop: &dyn Fn() -> bool,
) -> Result<(Point, Vec<Iteration>, Status)> {
    let mut radius = INITIAL_RADIUS;
    let mut iterations = Vec::new();
    let mut status = Status::MaxIterations;
    while iterations.len() < options.max_iterations {
        if stop() {
            status = Status::Cancelled;
            break;
        }
        let (delta, predicted, solver_status, usable) = problem.step(&x, radius)?;
        let step = delta.iter().map(|d| d * d).sum::<f64>().sqrt();
        let step_inf = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        if usable && predicted < options.tolerance {
            iterations.push(Iteration {
                margin: x.margin,
                step,
                trust_radius: radius,
                accepted: false,
                solver_status,
            });
            status = Status::Converged;
            break;
        }
        let trial = usable
            .then(|| {
                let p: Vec<f64> = x.p.iter().zip(&delta).map(|(a, b)| a + b).collect();
                problem.point(p).ok()
            })
            .flatten();
        let ratio = trial.as_ref().map_or(f64::NEG_INFINITY, |t| {
            (t.objective - x.objective) / predicted
        });
        let accepted = ratio >= ACCEPT_RATIO;
        if ratio < 0.25 {
            radius = 0.25
                * if usable {
                    step_inf.max(MIN_RADIUS)
                } else {
                    radius
                };
        } else if ratio > 0.75 && step_inf >= 0.99 * radius {
            radius = (2.0 * radius).min(MAX_RADIUS);
        }
        if accepted {
            x = trial.expect("accepted steps were evaluated");
        }
        iterations.push(Iteration {
            margin: x.margin,
            step,
            trust_radius: radius,
            accepted,
            solver_status,
        });
        if radius < MIN_RADIUS {
            status = Status::Stalled;
            break;
        }
    }
    Ok((x, iterations, status))
}

/// [`trust_region`] from `x` with `beside(abandoned)` on the other
/// core: work on the start point (a continuation's report) that the
/// first step's QP, serial, leaves that core free for. Its result is
/// returned when the loop ends where it started, as a warm replan does
/// after one step; `abandoned` is set once the loop evaluates a trial, and
/// the work may then give up instead of taking the cores from the loop.
fn trust_region_beside<R: Send>(
    problem: &(impl Problem + Sync),
    x: Point,
    options: &Options,
    stop: crate::plan::search::Stop,
    beside: impl FnOnce(&AtomicBool) -> R + Send,
) -> Result<(Point, Status, Option<R>)> {
    /// The problem, flagging the first trial it evaluates.
    struct Watched<'a, P> {
        problem: &'a P,
        abandoned: &'a AtomicBool,
    }
    impl<P: Problem> Problem for Watched<'_, P> {
        fn point(&self, p: Vec<f64>) -> Result<Point> {
            self.abandoned.store(true, Ordering::Relaxed);
            self.problem.point(p)
        }
        fn step(&self, x: &Point, radius: f64) -> Result<(Vec<f64>, f64, String, bool)> {
            self.problem.step(x, radius)
        }
    }
    let abandoned = AtomicBool::new(false);
    let watched = Watched {
        problem,
        abandoned: &abandoned,
    };
    let (solved, work) = rayon::join(
        || trust_region(&watched, x, options, stop),
        || beside(&abandoned),
    );
    let (best, iterations, status) = solved?;
    let moved = iterations.iter().any(|i| i.accepted);
    Ok((best, status, (!moved).then_some(work)))
}

/// The feasible point of `grid` nearest to `target`.
fn nearest_feasible(map: &crate::plan::search::MarginMap, target: HipKnots) -> Option<HipKnots> {
    let mut best: Option<(f64, HipKnots)> = None;
    for (i, &x_sd) in map.x_sd.iter().enumerate() {
        for (j, &x_ed) in map.x_ed.iter().enumerate() {
            if map.margin[i][j].is_some() {
                let d = (x_sd - target.x_sd).hypot(x_ed - target.x_ed);
                if best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, HipKnots { x_sd, x_ed }));
                }
            }
        }
    }
    best.map(|b| b.1)
}

/// Runs the SQP from `options.start` (or the 10 mm grid's best point).
pub fn optimise(model: &Model, options: &Options, with_series: bool) -> Result<Optimised> {
    optimise_until(model, options, with_series, &|| false)
}

/// [`optimise`], checking `stop` before every iteration: once it returns
/// true the best point so far is reported with [`Status::Cancelled`].
pub fn optimise_until(
    model: &Model,
    options: &Options,
    with_series: bool,
    stop: &dyn Fn() -> bool,
) -> Result<Optimised> {
    options.validate()?;
    let stage = Stage::new(model);
    let boxes = model.search_box();
    let mut restored = None;
    let start = match options.start {
        Some(s) => {
            // The box is a constraint: a start outside it is moved onto it.
            let s = HipKnots {
                x_sd: s.x_sd.clamp(boxes.0[0], boxes.0[1]),
                x_ed: s.x_ed.clamp(boxes.1[0], boxes.1[1]),
            };
            let hip = crate::motion::hip::HipTrajectory::two_knot(&model.gait, s);
            match stage.margin(&hip) {
                Ok(_) => s,
                Err(e) => {
                    let grid = grid_search(&stage, &Grid::paper(model, START_RESOLUTION))?;
                    let near = nearest_feasible(&grid.map, s).ok_or(Error::NoFeasiblePoint {
                        evaluated: grid.evaluated,
                        infeasible: grid.infeasible,
                        lower_hip: None,
                    })?;
                    restored = Some((s, near, e));
                    near
                }
            }
        }
        None => grid_best(&stage, &Grid::paper(model, START_RESOLUTION))?.0,
    };
    let times: Vec<f64> = stage.instant_times().collect();
    let family = HipFamily::new(&model.gait, options.knots_per_phase, &times);
    let (lt, ls) = (model.robot.thigh.length, model.robot.shin.length);
    let sqp = Sqp {
        stage: &stage,
        options: *options,
        boxes,
        reach_limit: (lt + ls) * (1.0 - REACH_MARGIN),
        family,
        warm: RefCell::default(),
    };
    let x = sqp.point(sqp.family.from_two_knot(start))?;
    let start_margin = x.margin;
    let (x, iterations, mut status) = trust_region(&sqp, x, options, stop)?;
    let fam = &sqp.family;
    let hip = fam.trajectory(&x.p);
    let report = stage.evaluate(&hip, with_series)?;
    let actuators = crate::plan::evaluate::stage_actuators(&stage, &hip, with_series)?;
    let mut margin = report.margin;
    if let Some((given, near, why)) = restored {
        if status != Status::Cancelled {
            status = Status::InfeasibleStart;
        }
        margin.warnings.push(Warning {
            code: "infeasible_start",
            message: format!(
                "start ({}, {}) is infeasible ({why}); restarted from the nearest feasible \
                 10 mm grid point ({}, {})",
                given.x_sd, given.x_ed, near.x_sd, near.x_ed
            ),
            time: None,
            height: None,
        });
    }
    Ok(Optimised {
        hip: OptimisedHip {
            x_sd: x.p[0],
            x_ed: x.p[fam.ed_index],
            knots: fam
                .times
                .iter()
                .zip(&x.p)
                .map(|(&t, &x)| Knot { t, x })
                .collect(),
            y_s: None,
            y_e: None,
            y_knots: None,
        },
        margin,
        start_margin,
        iterations,
        status,
        hip_rms_acceleration: fam.rms_acceleration(&x.p),
        lateral_rms_acceleration: None,
        actuators: Some(actuators),
        series: report.series,
        walk: None,
    })
}

/// `optimise` with the lateral plane (docs/model.md §11): the x and y knots
/// together on the 3-D margin, from `options.start` with the lateral knots
/// `sway`, or from the decoupled plan on the 10 mm grid.
pub fn optimise_lateral_until(
    model: &Model,
    lateral: &crate::model::lateral::Lateral,
    sway: crate::model::lateral::LateralKnots,
    options: &Options,
    with_series: bool,
    stop: crate::plan::search::Stop,
) -> Result<Optimised> {
    options.validate()?;
    sway.validate(["start.y_s", "start.y_e"])?;
    let o = spatial::optimise_lateral(model, lateral, sway, options, with_series, stop)?;
    Ok(Optimised {
        hip: OptimisedHip {
            x_sd: o.x_sd,
            x_ed: o.x_ed,
            knots: o.x_knots,
            y_s: Some(o.lateral.y_s),
            y_e: Some(o.lateral.y_e),
            y_knots: Some(o.lateral.y_knots),
        },
        margin: o.margin,
        start_margin: o.start_margin,
        iterations: o.iterations,
        status: o.status,
        hip_rms_acceleration: o.hip_rms_acceleration,
        lateral_rms_acceleration: Some(o.lateral.rms_acceleration),
        actuators: o.actuators,
        series: o.series,
        walk: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Maximises `−(p − 1)²`; a step goes straight to 1.
    struct Bowl;

    impl Problem for Bowl {
        fn point(&self, p: Vec<f64>) -> Result<Point> {
            let objective = -(p[0] - 1.0).powi(2);
            Ok(Point {
                p,
                margin: objective,
                objective,
            })
        }
        fn step(&self, x: &Point, _radius: f64) -> Result<(Vec<f64>, f64, String, bool)> {
            let d = 1.0 - x.p[0];
            Ok((vec![d], d * d, "Solved".to_string(), true))
        }
    }

    #[test]
    fn the_work_beside_the_loop_is_kept_only_where_the_loop_did_not_move() {
        for (start, kept) in [(1.0, true), (0.9, false)] {
            let x = Bowl.point(vec![start]).unwrap();
            let (best, status, work) =
                trust_region_beside(&Bowl, x, &Options::default(), &|| false, |_| start).unwrap();
            assert_eq!(status, Status::Converged);
            assert!((best.p[0] - 1.0).abs() < 1e-12, "{}", best.p[0]);
            assert_eq!(work, kept.then_some(start), "from {start}");
        }
    }
}

//! `design`: which foot motion suits the robot's actuators (docs/model.md,
//! *Designing the foot motion*; docs/api.md `design`).
//!
//! The paper picks between two foot motions by hand, by their knee torque
//! and speed. Here every foot motion of a grid over the gait's foot-motion
//! parameters is a candidate: each gets its own hip-independent stage and
//! its hip from the paper's grid search (docs/model.md §8) or from the
//! optimiser (§9), then its margin and the peak torque and speed of every
//! joint. Candidates that break a constraint are rejected; the answer is
//! the Pareto front of the rest in the chosen objectives and the front
//! member with the largest margin.
//!
//! With the lateral plane each candidate's hip is the decoupled 3-D plan
//! (docs/model.md §11) or the 3-D optimiser's, its margin the 3-D signed
//! distance, and its peaks those of all twelve joints.
//!
//! Candidates are numbered in a fixed order, so a design splits into
//! shards by candidate number and the shards' fronts merge into exactly
//! the front of one run ([`merge`]).

use crate::model::error::{Error, Result};
use crate::model::lateral::Lateral;
use crate::model::{Gait, Model};
use crate::motion::dynamics::Actuators;
use crate::motion::hip::HipTrajectory;
use crate::plan::evaluate::Stage;
use crate::plan::optimise::{Options, START_RESOLUTION};
use crate::plan::report::MarginReport;
use crate::plan::search::{axis, grid_search_until, Grid, Stop};
use crate::plan::spatial::{plan_lateral, LateralSearch};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most candidates × hip points one design may evaluate (docs/api.md `design`).
pub const MAX_WORK: usize = 100_000;

/// The gait fields a design may range over: the foot motion, and the step.
pub const PARAMETERS: [&str; 9] = [
    "toe_off_angle",
    "heel_strike_angle",
    "apex_x",
    "apex_lift",
    "apex_time",
    "double_support",
    "heel_off_delay",
    "step_period",
    "step_length",
];

/// The actuated joints, each standing for both legs.
pub const JOINTS: [&str; 3] = ["hip", "knee", "ankle"];

/// The lateral plane's joints (docs/model.md §11), each standing for both
/// legs: peaks, limits and objectives only with `lateral`.
pub const LATERAL_JOINTS: [&str; 3] = ["hip_yaw", "hip_roll", "ankle_roll"];

fn gait_slot<'a>(gait: &'a mut Gait, name: &str) -> Option<&'a mut f64> {
    Some(match name {
        "toe_off_angle" => &mut gait.toe_off_angle,
        "heel_strike_angle" => &mut gait.heel_strike_angle,
        "apex_x" => &mut gait.apex_x,
        "apex_lift" => &mut gait.apex_lift,
        "apex_time" => &mut gait.apex_time,
        "double_support" => &mut gait.double_support,
        "heel_off_delay" => &mut gait.heel_off_delay,
        "step_period" => &mut gait.step_period,
        "step_length" => &mut gait.step_length,
        _ => return None,
    })
}

/// The nine foot-motion values of a gait, by field name.
pub fn gait_values(gait: &Gait) -> BTreeMap<String, f64> {
    let mut g = *gait;
    PARAMETERS
        .iter()
        .map(|&p| (p.to_string(), *gait_slot(&mut g, p).expect("a parameter")))
        .collect()
}

/// The peaks of `<joint>_torque` (N·m) and `<joint>_velocity` (rad/s), each
/// the larger of the two legs; in 3-D also those of [`LATERAL_JOINTS`].
pub fn peaks(a: &Actuators) -> BTreeMap<String, f64> {
    let (t, v) = (&a.peak_torque, &a.peak_velocity);
    let both = |l: Option<f64>, r: Option<f64>| l.zip(r).map(|(l, r)| l.max(r));
    let lateral = [
        (
            "hip_yaw",
            both(t.left_hip_yaw, t.right_hip_yaw),
            both(v.left_hip_yaw, v.right_hip_yaw),
        ),
        (
            "hip_roll",
            both(t.left_hip_roll, t.right_hip_roll),
            both(v.left_hip_roll, v.right_hip_roll),
        ),
        (
            "ankle_roll",
            both(t.left_ankle_roll, t.right_ankle_roll),
            both(v.left_ankle_roll, v.right_ankle_roll),
        ),
    ]
    .into_iter()
    .filter_map(|(j, t, v)| Some((j, t?, v?)));
    [
        (
            "hip",
            t.left_hip.max(t.right_hip),
            v.left_hip.max(v.right_hip),
        ),
        (
            "knee",
            t.left_knee.max(t.right_knee),
            v.left_knee.max(v.right_knee),
        ),
        (
            "ankle",
            t.left_ankle.max(t.right_ankle),
            v.left_ankle.max(v.right_ankle),
        ),
    ]
    .into_iter()
    .chain(lateral)
    .flat_map(|(j, t, v)| [(format!("{j}_torque"), t), (format!("{j}_velocity"), v)])
    .collect()
}

/// How each candidate's hip is found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HipSearch {
    /// The paper's grid over its box at this resolution (m) (§8).
    Grid { resolution: f64 },
    /// The optimiser from the 10 mm grid's best point (§9).
    Optimise { knots_per_phase: usize },
}

/// Default grid resolution of a design (m): coarser than `plan`'s, so that
/// a design of a few hundred candidates fits [`MAX_WORK`].
pub const DEFAULT_RESOLUTION: f64 = 0.025;

/// A quantity to maximise (`margin`) or minimise (a peak, by its name).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Objective(pub String);

/// Is `name` the peak `<joint>_torque` or `<joint>_velocity` of one of `joints`?
fn is_peak_of(joints: &[&str], name: &str) -> bool {
    joints
        .iter()
        .any(|j| name == format!("{j}_torque") || name == format!("{j}_velocity"))
}

impl Objective {
    /// Parses `margin`, `<joint>_torque` or `<joint>_velocity`; the lateral
    /// plane's joints only when `lateral`.
    pub fn parse(name: &str, field: &str, lateral: bool) -> Result<Objective> {
        if name == "margin" || is_peak_of(&JOINTS, name) {
            return Ok(Objective(name.to_string()));
        }
        if is_peak_of(&LATERAL_JOINTS, name) {
            return if lateral {
                Ok(Objective(name.to_string()))
            } else {
                Err(Error::field(
                    field,
                    format!("{name:?} is a joint of the lateral plane: add \"lateral\": {{}}"),
                ))
            };
        }
        Err(Error::field(
            field,
            format!(
                "unknown objective {name:?}; use \"margin\", \"<joint>_torque\" or \
                 \"<joint>_velocity\" with joint hip, knee or ankle (with \"lateral\" also \
                 hip_yaw, hip_roll or ankle_roll)"
            ),
        ))
    }

    /// The candidate's value, signed so that smaller is better.
    fn cost(&self, c: &Candidate) -> f64 {
        if self.0 == "margin" {
            -c.margin
        } else {
            c.peaks.get(&self.0).copied().unwrap_or(f64::INFINITY)
        }
    }
}

/// The default objectives: the paper's comparison. In 3-D, where twelve
/// joints could be sized, the margin and every limited peak (the joints a
/// robot team bounds are the ones it trades against the margin), or the
/// paper's comparison when nothing is limited.
pub fn default_objectives(limits: &BTreeMap<String, JointLimit>, lateral: bool) -> Vec<Objective> {
    let paper = vec![Objective("margin".into()), Objective("knee_torque".into())];
    if !lateral {
        return paper;
    }
    let limited: Vec<Objective> = JOINTS
        .iter()
        .chain(&LATERAL_JOINTS)
        .filter_map(|&j| limits.get(j).map(|l| (j, l)))
        .flat_map(|(j, l)| {
            [("torque", l.torque), ("velocity", l.velocity)]
                .into_iter()
                .filter(|(_, b)| b.is_some())
                .map(move |(what, _)| Objective(format!("{j}_{what}")))
        })
        .collect();
    if limited.is_empty() {
        return paper;
    }
    std::iter::once(Objective("margin".into()))
        .chain(limited)
        .collect()
}

/// Upper bounds on one joint's peaks (either leg).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointLimit {
    /// N·m
    pub torque: Option<f64>,
    /// rad/s
    pub velocity: Option<f64>,
}

/// A validated design problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The resolved model every candidate starts from.
    pub base: Model,
    /// True when `apex_time` was neither given nor ranged: it then follows
    /// each candidate's `(T_c + T_d)/2`, as the inputs' default does.
    pub apex_follows: bool,
    /// Each ranged parameter with its values, in [`PARAMETERS`] order.
    pub axes: Vec<(&'static str, Vec<f64>)>,
    pub hip_search: HipSearch,
    /// By joint name ([`JOINTS`], and [`LATERAL_JOINTS`] in 3-D).
    pub limits: BTreeMap<String, JointLimit>,
    pub min_margin: Option<f64>,
    /// Least height of a swing-foot dip (docs/model.md §7's swing clearance).
    pub min_clearance: Option<f64>,
    pub objectives: Vec<Objective>,
    /// The lateral plane: every candidate planned and scored in 3-D.
    pub lateral: Option<Lateral>,
}

/// `[from, to, step]` of `ranges.<name>`, both ends included as for the
/// grid's axes (docs/model.md §8).
pub fn parameter_axis(name: &str, range: [f64; 3]) -> Result<(&'static str, Vec<f64>)> {
    let field = format!("ranges.{name}");
    let name = PARAMETERS.iter().find(|&&p| p == name).ok_or_else(|| {
        Error::field(
            &field,
            format!(
                "unknown parameter {name:?}; use one of {}",
                PARAMETERS.join(", ")
            ),
        )
    })?;
    let [from, to, step] = range;
    if !(range.iter().all(|v| v.is_finite()) && step > 0.0 && from <= to) {
        return Err(Error::field(
            field,
            format!("must be [from, to, step] with from <= to and step > 0, got {range:?}"),
        ));
    }
    let values = axis([from, to], step, MAX_WORK)
        .ok_or_else(|| Error::field(&field, format!("gives more than {MAX_WORK} values")))?;
    Ok((name, values))
}

impl Problem {
    /// How many candidates the ranges give.
    pub fn candidates(&self) -> usize {
        self.axes.iter().map(|(_, v)| v.len()).product()
    }

    /// The ranged values of candidate `k` (the last parameter runs fastest).
    fn values(&self, mut k: usize) -> Vec<(&'static str, f64)> {
        let mut out: Vec<(&'static str, f64)> = self
            .axes
            .iter()
            .rev()
            .map(|(name, values)| {
                let v = values[k % values.len()];
                k /= values.len();
                (*name, v)
            })
            .collect();
        out.reverse();
        out
    }

    /// The gait of candidate `k`, not yet validated.
    pub fn gait(&self, k: usize) -> Gait {
        let mut gait = self.base.gait;
        for (name, v) in self.values(k) {
            *gait_slot(&mut gait, name).expect("axes name parameters") = v;
        }
        if self.apex_follows {
            gait.apex_time = 0.5 * (gait.step_period + gait.double_support);
        }
        gait
    }

    /// Hip points one candidate of step length `d` costs: its grid on the
    /// box of docs/model.md §5, or for the optimiser the 10 mm start grid
    /// (§9), and in 3-D the lateral stage's grid on `[−W/2, W/2]²` (§11);
    /// `None` past [`MAX_WORK`].
    fn hip_points(&self, d: f64) -> Option<usize> {
        let r = match self.hip_search {
            HipSearch::Grid { resolution } => resolution,
            HipSearch::Optimise { .. } => START_RESOLUTION,
        };
        let a = axis([0.0, 0.5 * d], r, MAX_WORK)?.len();
        let b = axis([0.5 * d, d], r, MAX_WORK)?.len();
        let lateral = match &self.lateral {
            None => 0,
            Some(l) => axis(l.search_box(), r, MAX_WORK)?.len().checked_pow(2)?,
        };
        a.checked_mul(b)?.checked_add(lateral)
    }

    /// Checks the bound of [`MAX_WORK`] candidates × hip points.
    pub fn check_size(&self) -> Result<()> {
        let n = self.candidates();
        if n > MAX_WORK {
            return Err(Error::field(
                "ranges",
                format!("give {n} candidates; at most {MAX_WORK} are allowed"),
            ));
        }
        let steps = self
            .axes
            .iter()
            .find(|(p, _)| *p == "step_length")
            .map_or_else(|| vec![self.base.gait.step_length], |(_, v)| v.clone());
        let per_step = n / steps.len();
        let work = steps.iter().try_fold(0usize, |sum, &d| {
            sum.checked_add(per_step.checked_mul(self.hip_points(d)?)?)
        });
        if work.is_none_or(|w| w > MAX_WORK) {
            let work = work.map_or_else(|| "more than 100000".into(), |w| w.to_string());
            let field = match self.hip_search {
                HipSearch::Grid { .. } => "hip_search.resolution",
                HipSearch::Optimise { .. } => "ranges",
            };
            return Err(Error::field(
                field,
                format!("{n} candidates give {work} hip points; at most {MAX_WORK} are allowed"),
            ));
        }
        Ok(())
    }
}

/// A candidate's hip: the two knots, and every knot when optimised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct DesignHip {
    pub x_sd: f64,
    pub x_ed: f64,
    /// `[t, x]` of every knot (§9), step-local s and m; only when optimised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knots: Option<Vec<[f64; 2]>>,
    /// The lateral knots (m), only with `lateral` (docs/model.md §11).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_e: Option<f64>,
    /// `[t, y]` of every lateral knot, only when optimised with `lateral`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_knots: Option<Vec<[f64; 2]>>,
}

/// One evaluated foot motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Candidate {
    /// Its number in the design's candidate order.
    pub index: usize,
    /// Its nine foot-motion values, by gait field name.
    pub gait: BTreeMap<String, f64>,
    pub hip: DesignHip,
    /// Stability margin at that hip (m); in 3-D the signed distance to the
    /// support polygon.
    pub margin: f64,
    /// With `lateral`: the ZMP's least gaps to the polygon's x and y
    /// extents (m), as in evaluate's `margin`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sagittal_min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_min: Option<f64>,
    /// `<joint>_torque` (N·m) and `<joint>_velocity` (rad/s), both legs; in
    /// 3-D also the roll and yaw joints.
    pub peaks: BTreeMap<String, f64>,
    /// docs/model.md §7's swing clearance (m); absent without a dip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swing_clearance: Option<f64>,
    /// docs/model.md §10's terrain clearance (m) on a slope or stairs;
    /// absent on level ground and without a dip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain_clearance: Option<f64>,
    /// docs/model.md §10's `friction_required` at that hip.
    pub friction_required: f64,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Counts {
    /// Foot motions evaluated.
    pub candidates: usize,
    /// Unreachable or airborne at every hip tried.
    pub infeasible: usize,
    /// Gaits the model rejects (a heel-off delay beyond double support, …).
    pub invalid: usize,
    /// Feasible candidates breaking each constraint (one candidate may
    /// count under several).
    pub rejected: BTreeMap<String, usize>,
    /// Hip trajectories evaluated over all candidates.
    pub evaluated: usize,
}

/// Which slice of a sharded design an answer covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// The `design` response (docs/api.md `design`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Design {
    pub objectives: Vec<String>,
    /// The non-dominated candidates within the constraints, by margin
    /// descending.
    pub front: Vec<Candidate>,
    /// The front member with the largest margin (ties: lower torque).
    pub recommended: Option<Candidate>,
    pub counts: Counts,
    /// Only on a shard's answer (`gaitplan design --shard`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

/// What became of one candidate.
enum Outcome {
    Invalid,
    Infeasible {
        evaluated: usize,
    },
    Found {
        candidate: Box<Candidate>,
        evaluated: usize,
    },
}

/// What one candidate's hip search found: the hip, its report, its joints'
/// peaks and the hip trajectories it cost.
struct Searched {
    hip: DesignHip,
    margin: MarginReport,
    actuators: Actuators,
    evaluated: usize,
}

/// The hip of `model` by the problem's hip search, in the plane or in 3-D.
fn search_hip(problem: &Problem, model: &Model, stop: Stop) -> Result<Searched> {
    let two_knot = |x_sd, x_ed, y: Option<[f64; 2]>| DesignHip {
        x_sd,
        x_ed,
        knots: None,
        y_s: y.map(|y| y[0]),
        y_e: y.map(|y| y[1]),
        y_knots: None,
    };
    match (problem.hip_search, &problem.lateral) {
        (HipSearch::Grid { resolution }, None) => {
            let stage = Stage::new(model);
            let found = grid_search_until(&stage, &Grid::paper(model, resolution), stop)?;
            let trajectory = HipTrajectory::two_knot(&model.gait, found.best);
            let report = stage.evaluate(&trajectory, false)?;
            let actuators = crate::plan::evaluate::stage_actuators(&stage, &trajectory, false)?;
            Ok(Searched {
                hip: two_knot(found.best.x_sd, found.best.x_ed, None),
                margin: report.margin,
                actuators,
                evaluated: found.evaluated + 1,
            })
        }
        (HipSearch::Grid { resolution }, Some(lateral)) => {
            let search = LateralSearch {
                lateral: *lateral,
                knots: lateral.default_knots(),
                y_s: lateral.search_box(),
                y_e: lateral.search_box(),
            };
            let grid = Grid::paper(model, resolution);
            let p = plan_lateral(model, &grid, &search, false, false, stop)?;
            Ok(Searched {
                hip: two_knot(p.hip.x_sd, p.hip.x_ed, Some([p.hip.y_s, p.hip.y_e])),
                margin: p.margin,
                actuators: p.actuators,
                evaluated: p.search.evaluated + p.search.lateral.evaluated + 1,
            })
        }
        (HipSearch::Optimise { knots_per_phase }, lateral) => {
            let options = Options {
                knots_per_phase,
                ..Options::default()
            };
            let o = match lateral {
                None => crate::plan::optimise::optimise_until(model, &options, false, stop)?,
                Some(l) => crate::plan::optimise::optimise_lateral_until(
                    model,
                    l,
                    l.default_knots(),
                    &options,
                    false,
                    stop,
                )?,
            };
            let hip = DesignHip {
                x_sd: o.hip.x_sd,
                x_ed: o.hip.x_ed,
                knots: Some(o.hip.knots.iter().map(|k| [k.t, k.x]).collect()),
                y_s: o.hip.y_s,
                y_e: o.hip.y_e,
                y_knots: o
                    .hip
                    .y_knots
                    .as_ref()
                    .map(|ks| ks.iter().map(|k| [k.t, k.y]).collect()),
            };
            Ok(Searched {
                hip,
                margin: o.margin,
                actuators: o.actuators.expect("optimise reports its actuators"),
                evaluated: o.iterations.len() + 2,
            })
        }
    }
}

/// The hip, margin, peaks and clearance of one foot motion.
fn evaluate_candidate(problem: &Problem, k: usize, stop: Stop) -> Result<Outcome> {
    let Ok(model) = problem.base.with_gait(problem.gait(k)) else {
        return Ok(Outcome::Invalid);
    };
    let found = match search_hip(problem, &model, stop) {
        Ok(f) => f,
        Err(Error::NoFeasiblePoint { evaluated, .. }) => {
            return Ok(Outcome::Infeasible { evaluated })
        }
        Err(Error::Unreachable { .. } | Error::Airborne { .. }) => {
            return Ok(Outcome::Infeasible { evaluated: 0 })
        }
        Err(e) => return Err(e),
    };
    let m = found.margin;
    Ok(Outcome::Found {
        candidate: Box::new(Candidate {
            index: k,
            gait: gait_values(&model.gait),
            hip: found.hip,
            margin: m.min,
            sagittal_min: m.sagittal_min,
            lateral_min: m.lateral_min,
            peaks: peaks(&found.actuators),
            swing_clearance: m.swing_clearance,
            terrain_clearance: m.terrain_clearance.filter(|_| !model.ground.is_level()),
            friction_required: m.friction_required,
        }),
        evaluated: found.evaluated,
    })
}

/// The constraints `c` breaks, by name: `min_margin`, `min_clearance`,
/// `<joint>_torque`, `<joint>_velocity`.
fn broken(problem: &Problem, c: &Candidate) -> Vec<String> {
    let mut out = Vec::new();
    if problem.min_margin.is_some_and(|m| c.margin < m) {
        out.push("min_margin".to_string());
    }
    // The swing clearance on level ground, the terrain clearance on a
    // slope or stairs (where the swing clearance is not reported).
    let clearance = if problem.base.ground.is_level() {
        c.swing_clearance
    } else {
        c.terrain_clearance
    };
    if let (Some(min), Some(h)) = (problem.min_clearance, clearance) {
        if h < min {
            out.push("min_clearance".to_string());
        }
    }
    for (joint, limit) in &problem.limits {
        for (what, bound) in [("torque", limit.torque), ("velocity", limit.velocity)] {
            let name = format!("{joint}_{what}");
            if bound.is_some_and(|b| c.peaks[&name] > b) {
                out.push(name);
            }
        }
    }
    out
}

/// Every constraint the problem sets, each counted from zero.
fn constraint_names(problem: &Problem) -> BTreeMap<String, usize> {
    let mut names = BTreeMap::new();
    if problem.min_margin.is_some() {
        names.insert("min_margin".to_string(), 0);
    }
    if problem.min_clearance.is_some() {
        names.insert("min_clearance".to_string(), 0);
    }
    for (joint, limit) in &problem.limits {
        for (what, bound) in [("torque", limit.torque), ("velocity", limit.velocity)] {
            if bound.is_some() {
                names.insert(format!("{joint}_{what}"), 0);
            }
        }
    }
    names
}

/// `a` dominates `b`: no worse in any objective, better in one.
pub fn dominates(objectives: &[Objective], a: &Candidate, b: &Candidate) -> bool {
    let mut better = false;
    for o in objectives {
        let (x, y) = (o.cost(a), o.cost(b));
        if x > y {
            return false;
        }
        better |= x < y;
    }
    better
}

/// The torque that breaks margin ties: the torque objectives summed, the
/// knee's peak when none is an objective.
fn tie_torque(objectives: &[Objective], c: &Candidate) -> f64 {
    let torques: Vec<f64> = objectives
        .iter()
        .filter(|o| o.0.ends_with("_torque"))
        .map(|o| o.cost(c))
        .collect();
    if torques.is_empty() {
        c.peaks.get("knee_torque").copied().unwrap_or(0.0)
    } else {
        torques.iter().sum()
    }
}

/// The non-dominated members of `pool`, by margin descending, then lower
/// torque, then candidate order; and the first of them, recommended.
fn front(objectives: &[Objective], pool: Vec<Candidate>) -> (Vec<Candidate>, Option<Candidate>) {
    let mut front: Vec<Candidate> = pool
        .iter()
        .filter(|c| !pool.iter().any(|d| dominates(objectives, d, c)))
        .cloned()
        .collect();
    front.sort_by(|a, b| {
        b.margin
            .total_cmp(&a.margin)
            .then(tie_torque(objectives, a).total_cmp(&tie_torque(objectives, b)))
            .then(a.index.cmp(&b.index))
    });
    let recommended = front.first().cloned();
    (front, recommended)
}

/// Runs the design over all candidates.
pub fn design(problem: &Problem) -> Result<Design> {
    design_range(
        problem,
        0..problem.candidates(),
        &|| false,
        &AtomicUsize::new(0),
    )
}

/// Evaluates candidates `range` in parallel, counting each one finished in
/// `done`; gives up with [`Error::Cancelled`] once `stop` says so (checked
/// before every candidate, and inside each one's hip search).
pub fn design_range(
    problem: &Problem,
    range: Range<usize>,
    stop: Stop,
    done: &AtomicUsize,
) -> Result<Design> {
    problem.check_size()?;
    let evaluated = AtomicUsize::new(0);
    let outcomes: Vec<Option<Result<Outcome>>> = range
        .clone()
        .into_par_iter()
        .map(|k| {
            if stop() {
                return None;
            }
            let out = evaluate_candidate(problem, k, stop);
            if let Ok(Outcome::Found { evaluated: e, .. } | Outcome::Infeasible { evaluated: e }) =
                &out
            {
                evaluated.fetch_add(*e, Ordering::Relaxed);
            }
            done.fetch_add(1, Ordering::Relaxed);
            Some(out)
        })
        .collect();
    if stop() {
        return Err(Error::Cancelled {
            evaluated: evaluated.into_inner(),
        });
    }
    let mut counts = Counts {
        candidates: range.len(),
        rejected: constraint_names(problem),
        evaluated: evaluated.into_inner(),
        ..Counts::default()
    };
    let mut pool = Vec::new();
    for out in outcomes {
        let Some(out) = out else {
            return Err(Error::Cancelled {
                evaluated: counts.evaluated,
            });
        };
        match out? {
            Outcome::Invalid => counts.invalid += 1,
            Outcome::Infeasible { .. } => counts.infeasible += 1,
            Outcome::Found { candidate, .. } => {
                let broken = broken(problem, &candidate);
                for name in &broken {
                    *counts.rejected.entry(name.clone()).or_default() += 1;
                }
                if broken.is_empty() {
                    pool.push(*candidate);
                }
            }
        }
    }
    let (front, recommended) = front(&problem.objectives, pool);
    Ok(Design {
        objectives: problem.objectives.iter().map(|o| o.0.clone()).collect(),
        front,
        recommended,
        counts,
        shard: None,
    })
}

/// Combines the answers of shards `0 … N−1` of one design into the answer
/// of a single run: a candidate on the whole front is on its shard's front,
/// and one dominated on the whole is dominated by some shard's front member.
pub fn merge(parts: Vec<Design>) -> std::result::Result<Design, String> {
    let first = parts.first().ok_or("no shard answers to merge")?;
    let objectives = first.objectives.clone();
    let count = first.shard.map_or(1, |s| s.count);
    let mut seen = vec![false; count];
    let mut counts = Counts {
        rejected: first
            .counts
            .rejected
            .keys()
            .map(|k| (k.clone(), 0))
            .collect(),
        ..Counts::default()
    };
    let mut pool = Vec::new();
    for p in parts {
        let s = p.shard.unwrap_or(Shard { index: 0, count: 1 });
        if s.count != count || s.index >= count {
            return Err(format!(
                "shard {}/{} is not one of {count}",
                s.index, s.count
            ));
        }
        if std::mem::replace(&mut seen[s.index], true) {
            return Err(format!("shard {} given twice", s.index));
        }
        if p.objectives != objectives {
            return Err(format!(
                "shard {} has objectives {:?}, not {objectives:?}",
                s.index, p.objectives
            ));
        }
        let complete = |c: &Candidate| {
            let peak = |name: &String| name == "margin" || c.peaks.contains_key(name);
            JOINTS.iter().all(|j| {
                c.peaks.contains_key(&format!("{j}_torque"))
                    && c.peaks.contains_key(&format!("{j}_velocity"))
            }) && objectives.iter().all(peak)
        };
        if !p.front.iter().all(complete) {
            return Err(format!(
                "shard {} has a candidate without every peak",
                s.index
            ));
        }
        if p.counts.rejected.keys().ne(counts.rejected.keys()) {
            return Err(format!("shard {} has other constraints", s.index));
        }
        counts.candidates += p.counts.candidates;
        counts.infeasible += p.counts.infeasible;
        counts.invalid += p.counts.invalid;
        counts.evaluated += p.counts.evaluated;
        for (k, n) in p.counts.rejected {
            *counts.rejected.entry(k).or_default() += n;
        }
        pool.extend(p.front);
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(format!("shard {missing} of {count} is missing"));
    }
    let objectives_parsed: Vec<Objective> = objectives
        .iter()
        .map(|o| Objective::parse(o, "objectives", true))
        .collect::<Result<_>>()
        .map_err(|e| e.to_string())?;
    let (front, recommended) = front(&objectives_parsed, pool);
    Ok(Design {
        objectives,
        front,
        recommended,
        counts,
        shard: None,
    })
}

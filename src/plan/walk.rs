//! Whole walks from rest to rest (docs/model.md §5, docs/api.md *Whole walks*): a
//! starting phase, `N` steady steps that are exactly the steady gait of the
//! core shifted in time and x, and an ending phase.
//!
//! The construction (equations in `docs/walk.md`): both feet start flat side
//! by side at `x = 0`. Walk step `j` occupies `[jT_c, (j+1)T_c]`; its rear
//! foot (left for even `j`) makes stride `j`, starting at `jT_c` like every
//! stride of docs/model.md §4. Stride 0 is a half stride (`0 → D_s`), strides
//! `1..=N+1` are the steady strides (`(j−1)D_s → (j+1)D_s`), stride `N+2` is
//! a half stride again, bringing the feet side by side at `(N+2)D_s`; the
//! walk ends when that foot is flat, at `t_e = (N+3)T_c + T_d`. Steps
//! `2..=N+1` see only steady strides, so with the steady hip there they are
//! the core's steady period exactly.
//!
//! The hip is the steady one on `[2T_c, (N+2)T_c]`. Before and after it is
//! a C² piecewise cubic on three segments whose breakpoints are the feet's
//! phase boundaries (`0, T_c, T_c + T_d, 2T_c` and `(N+2)T_c, (N+2)T_c +
//! T_d, (N+3)T_c, t_e`): at rest it stands above the middle of the soles
//! with zero velocity and zero acceleration, and at the junction it takes
//! the steady hip's value, velocity and acceleration. Six end conditions and
//! six continuity conditions fix its twelve coefficients, so the whole hip
//! is C² from standing to standing.
//!
//! On a terrain (docs/model.md §10) the same construction stands on the
//! footholds `P_j = (jD_s, jΔz)`: the feet start on `P_0` and end on
//! `P_{N+2}` (on stairs the first and the last tread), every stride is the
//! terrain's stride moved by whole footholds, and the hip keeps its height
//! above the footholds' line, `z_h + (Δz/D_s)·x_h`, so it is C² in `z` too.

use crate::model::error::Result;
use crate::model::jet::{Jet, Jet2};
use crate::model::spline::solve_dense;
use crate::model::terrain::Ground;
use crate::model::{Gait, Model};
use crate::motion::contact::{
    contact_region_on, stride_clearance, stride_switches, terrain_clearance, Point,
    COLLISION_TOLERANCE,
};
use crate::motion::dynamics::{joint_torques_on, ActuatorSeries, Actuators, Body};
use crate::motion::foot::{FootPhase, FootState, FootTrajectory, Side, KNOT_TOLERANCE};
use crate::motion::hip::HipTrajectory;
use crate::motion::sway::Sway;
use crate::motion::zmp::Region;
use crate::plan::report::{InstantKind, Sample, Series, Warning};
use serde::Serialize;

/// Most steady steps a walk may have (docs/api.md `steps`).
pub const MAX_STEPS: usize = 1000;

/// A C² piecewise cubic `Σ c_p (t − t_i)^p` on consecutive segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Piecewise {
    t: Vec<f64>,
    c: Vec<[f64; 4]>,
}

impl Piecewise {
    /// The C² cubic on the three segments of `t` with value, slope and
    /// curvature `start` at `t_0` and `end` at `t_3`: 12 coefficients, 6 end
    /// conditions and 3 continuity conditions at each of the 2 inner knots.
    pub fn fit(t: [f64; 4], start: [f64; 3], end: [f64; 3]) -> Self {
        const N: usize = 12;
        // Derivative `order` of segment `i` at local offset `s`.
        let row = |i: usize, order: usize, s: f64| {
            let mut r = vec![0.0; N];
            let d = [
                [1.0, s, s * s, s * s * s],
                [0.0, 1.0, 2.0 * s, 3.0 * s * s],
                [0.0, 0.0, 2.0, 6.0 * s],
            ][order];
            r[4 * i..4 * i + 4].copy_from_slice(&d);
            r
        };
        let mut a = Vec::with_capacity(N);
        let mut b = Vec::with_capacity(N);
        for (order, &v) in start.iter().enumerate() {
            a.push(row(0, order, 0.0));
            b.push(v);
        }
        for i in 1..3 {
            for order in 0..3 {
                let mut r = row(i - 1, order, t[i] - t[i - 1]);
                for (x, y) in r.iter_mut().zip(row(i, order, 0.0)) {
                    *x -= y;
                }
                a.push(r);
                b.push(0.0);
            }
        }
        for (order, &v) in end.iter().enumerate() {
            a.push(row(2, order, t[3] - t[2]));
            b.push(v);
        }
        let x = solve_dense(a, b);
        let seg = |i: usize| [x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]];
        Piecewise {
            t: t.to_vec(),
            c: vec![seg(0), seg(1), seg(2)],
        }
    }

    /// The cubic Hermite pieces through the knots `t` with the values `v`
    /// and the slopes `s` (C¹; C² when the knots' curvatures agree, as
    /// docs/walk.md §7's shaped transitions ask).
    pub fn hermite(t: &[f64], v: &[f64], s: &[f64]) -> Self {
        let c = t
            .windows(2)
            .enumerate()
            .map(|(i, k)| {
                let h = k[1] - k[0];
                let dv = (v[i + 1] - v[i]) / h;
                [
                    v[i],
                    s[i],
                    (3.0 * dv - 2.0 * s[i] - s[i + 1]) / h,
                    (s[i] + s[i + 1] - 2.0 * dv) / (h * h),
                ]
            })
            .collect();
        Piecewise { t: t.to_vec(), c }
    }

    /// These pieces followed by `next`, which starts where they end.
    pub fn then(mut self, next: Piecewise) -> Piecewise {
        self.t.extend_from_slice(&next.t[1..]);
        self.c.extend(next.c);
        self
    }

    /// Breakpoints.
    pub fn knots(&self) -> &[f64] {
        &self.t
    }

    /// Value, slope and curvature of segment `i` at `t`.
    #[inline]
    pub fn eval_segment(&self, i: usize, t: f64) -> Jet {
        let [a, b, c, d] = self.c[i];
        let s = t - self.t[i];
        Jet::new(
            a + s * (b + s * (c + s * d)),
            b + s * (2.0 * c + 3.0 * s * d),
            2.0 * c + 6.0 * s * d,
        )
    }

    #[inline]
    pub fn eval(&self, t: f64) -> Jet {
        let inner = &self.t[1..self.t.len() - 1];
        let i = inner.partition_point(|&k| k <= t);
        self.eval_segment(i, t)
    }
}

/// Which part of a walk an instant belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Start,
    Steady,
    End,
}

/// A planned walk: steady hip and feet plus the two transitions.
#[derive(Debug, Clone)]
pub struct Walk {
    model: Model,
    steps: usize,
    steady: HipTrajectory,
    start: Piecewise,
    end: Piecewise,
    full: FootTrajectory,
    half: FootTrajectory,
}

/// The walk's lateral hip: the steady sway and its two transitions
/// ([`Walk::sway`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WalkSway {
    steady: Sway,
    start: Piecewise,
    end: Piecewise,
}

impl WalkSway {
    /// The two transition pieces (start, end).
    pub fn transitions(&self) -> (&Piecewise, &Piecewise) {
        (&self.start, &self.end)
    }

    /// The same sway with other transition pieces (docs/walk.md §7's
    /// shaped transitions).
    pub fn with_transitions(self, start: Piecewise, end: Piecewise) -> WalkSway {
        WalkSway { start, end, ..self }
    }
}

/// The start and end pieces of one hip coordinate: from `rest[0]` at `t =
/// 0` (zero rate and acceleration) to `steady`'s value, rate and
/// acceleration at `2T_c`, and from `steady` at `(N+2)T_c` to `rest[1]` at
/// `t_e`, on the feet's phase boundaries.
fn transitions(
    g: &Gait,
    steps: usize,
    steady: impl Fn(f64) -> Jet,
    rest: [f64; 2],
) -> (Piecewise, Piecewise) {
    let (tc, td) = (g.step_period, g.double_support);
    let n = steps as f64;
    let j = steady(2.0 * tc);
    let start = Piecewise::fit(
        [0.0, tc, tc + td, 2.0 * tc],
        [rest[0], 0.0, 0.0],
        [j.v, j.d, j.dd],
    );
    let (a, b) = ((n + 2.0) * tc, (n + 3.0) * tc);
    let j = steady(a);
    let end = Piecewise::fit(
        [a, a + td, b, b + td],
        [j.v, j.d, j.dd],
        [rest[1], 0.0, 0.0],
    );
    (start, end)
}

/// The hip's x at rest above feet side by side on the foothold at
/// `x_foot`: straight above the middle of the soles, `x_foot + (l_af −
/// l_ab)/2·cos σ`.
fn rest_hip(model: &Model, x_foot: f64) -> f64 {
    let f = &model.robot.foot;
    x_foot + 0.5 * (f.toe_length - f.heel_length) * model.ground.cos
}

impl Walk {
    /// `steps` steady steps (1..=1000, checked by the caller) with the
    /// steady hip `steady`.
    pub fn new(model: &Model, steady: &HipTrajectory, steps: usize) -> Walk {
        let g = &model.gait;
        let (tc, d) = (g.step_period, g.step_length);
        let n = steps as f64;
        // Walk time t is core time t − T_c: walk step j is core step j − 1.
        let (start, end) = transitions(
            g,
            steps,
            |t| steady.eval(t - tc),
            [rest_hip(model, 0.0), rest_hip(model, (n + 2.0) * d)],
        );
        // The half stride lands one foothold on, its apex x halved.
        let half = FootTrajectory::landing_on(
            &model.robot,
            &Gait {
                apex_x: 0.5 * g.apex_x,
                ..*g
            },
            &model.ground,
            1.0,
        );
        Walk {
            model: *model,
            steps,
            steady: steady.clone(),
            start,
            end,
            full: FootTrajectory::on(&model.robot, g, &model.ground),
            half,
        }
    }

    pub fn steps(&self) -> usize {
        self.steps
    }

    /// `t_e = (N+3)T_c + T_d` (s).
    pub fn duration(&self) -> f64 {
        let g = &self.model.gait;
        (self.steps as f64 + 3.0) * g.step_period + g.double_support
    }

    /// `[from, to]` of the start, steady and end phases (s).
    pub fn phases(&self) -> [(Phase, f64, f64); 3] {
        let tc = self.model.gait.step_period;
        let a = 2.0 * tc;
        let b = (self.steps as f64 + 2.0) * tc;
        [
            (Phase::Start, 0.0, a),
            (Phase::Steady, a, b),
            (Phase::End, b, self.duration()),
        ]
    }

    /// The phase of an instant at `t` on `side` of any boundary.
    pub fn phase_of(&self, t: f64, side: Side) -> Phase {
        let [_, (_, a, b), _] = self.phases();
        let before =
            |x: f64| t < x - KNOT_TOLERANCE || (t <= x + KNOT_TOLERANCE && side == Side::Left);
        if before(a) {
            Phase::Start
        } else if before(b) {
            Phase::Steady
        } else {
            Phase::End
        }
    }

    /// Hip x with velocity and acceleration at walk time `t`; before and
    /// after the walk the robot stands still.
    pub fn hip(&self, t: f64) -> Jet {
        let tc = self.model.gait.step_period;
        self.joined(t, [&self.start, &self.end], |t| self.steady.eval(t - tc))
    }

    /// The C² join at walk time `t` of the `steady` motion on the steady
    /// steps and the two transition pieces, at rest outside the walk.
    fn joined(&self, t: f64, [start, end]: [&Piecewise; 2], steady: impl Fn(f64) -> Jet) -> Jet {
        let [_, (_, a, b), _] = self.phases();
        let te = self.duration();
        if t < 0.0 {
            Jet::constant(start.eval(0.0).v)
        } else if t > te {
            Jet::constant(end.eval(te).v)
        } else if t <= a {
            start.eval(t)
        } else if t < b {
            steady(t)
        } else {
            end.eval(t)
        }
    }

    /// The walk's lateral hip `y_h` around the steady sway (docs/model.md
    /// §11): the sway itself on the steady steps, with no shift (walk step
    /// `j` and the sway's step `j` have the same stance foot, the right one
    /// for even `j`), and from rest (`y_h = 0` above the middle of the feet)
    /// to it and back the C² pieces on the hip x's breakpoints.
    pub fn sway(&self, steady: &Sway) -> WalkSway {
        let (start, end) =
            transitions(&self.model.gait, self.steps, |t| steady.eval(t), [0.0, 0.0]);
        WalkSway {
            steady: steady.clone(),
            start,
            end,
        }
    }

    /// `y_h` with its velocity and acceleration at walk time `t`.
    pub fn hip_y(&self, sway: &WalkSway, t: f64) -> Jet {
        self.joined(t, [&sway.start, &sway.end], |t| sway.steady.eval(t))
    }

    /// The two transition pieces (start, end).
    pub fn transitions(&self) -> (&Piecewise, &Piecewise) {
        (&self.start, &self.end)
    }

    /// The same walk with other transition pieces of the hip x (docs/walk.md
    /// §7's shaped transitions).
    pub fn with_transitions(self, start: Piecewise, end: Piecewise) -> Walk {
        Walk { start, end, ..self }
    }

    /// The breakpoints a transition may use: every phase boundary of the
    /// feet inside it (docs/walk.md §7), in order.
    pub fn transition_boundaries(&self, phase: Phase) -> Vec<f64> {
        let g = &self.model.gait;
        let (tc, td, th) = (g.step_period, g.double_support, g.heel_off_delay);
        let n = self.steps as f64;
        // The step starts as `transitions` computes them.
        let starts = match phase {
            Phase::Start => [0.0, tc],
            _ => [(n + 2.0) * tc, (n + 3.0) * tc],
        };
        let mut out = Vec::new();
        for t0 in starts {
            out.push(t0);
            if th > 0.0 {
                out.push(t0 + th);
            }
            out.push(t0 + td);
        }
        if phase == Phase::Start {
            out.push(2.0 * tc);
        }
        out
    }

    /// The evaluation instants of `phase` with the feet there (absolute).
    pub(crate) fn instants_of(&self, phase: Phase) -> Vec<(Instant, Footed)> {
        self.instants()
            .into_iter()
            .filter(|i| self.phase_of(i.t, i.side) == phase)
            .map(|i| (i, self.feet_on(i.t, i.side)))
            .collect()
    }

    /// The exports' sample times: every `dt` from 0, plus `t_e` when the
    /// grid misses it, each taken from the right of a boundary except the
    /// last (the walk's end, from the left).
    pub fn sample_times(&self) -> Vec<(f64, Side)> {
        let te = self.duration();
        let (tc, n) = (self.model.gait.step_period, self.model.samples as f64);
        let last = (te * n / tc + 1e-6).floor() as usize;
        let mut times: Vec<f64> = (0..=last).map(|i| tc * i as f64 / n).collect();
        if times.last().is_some_and(|&t| te - t > 1e-9) {
            times.push(te);
        }
        let end = times.len() - 1;
        times
            .into_iter()
            .enumerate()
            .map(|(i, t)| (t, if i == end { Side::Left } else { Side::Right }))
            .collect()
    }

    /// The terrain the walk is on.
    fn ground(&self) -> &Ground {
        &self.model.ground
    }

    /// Stride `j`: its trajectory and the index of the foothold it starts
    /// from, or `None` when there is none.
    fn stride(&self, j: i64) -> Option<(&FootTrajectory, f64)> {
        let last = self.steps as i64 + 2;
        match j {
            0 => Some((&self.half, 0.0)),
            j if j >= 1 && j < last => Some((&self.full, (j - 1) as f64)),
            j if j == last => Some((&self.half, (j - 1) as f64)),
            _ => None,
        }
    }

    /// The state of the foot that makes stride `j`, `tau` after `jT_c`, and
    /// the foothold it stands on (absolute; the landing one in the air); a
    /// missing stride stands flat where that foot is: on `P_0` before the
    /// walk, on `P_{N+2}` after it.
    fn stride_state(&self, j: i64, tau: f64, side: Side) -> (FootState, (f64, f64)) {
        let ground = self.ground();
        match self.stride(j) {
            Some((traj, from)) => {
                let mut s = traj.state(tau, side);
                let (x0, z0) = ground.foothold(from);
                s.ankle.x = s.ankle.x + Jet::constant(x0);
                if z0 != 0.0 {
                    s.ankle.z = s.ankle.z + Jet::constant(z0);
                }
                let (hx, hz) = traj.foothold(s.phase);
                (s, (hx + x0, hz + z0))
            }
            None => {
                let hold = ground.foothold(if j < 0 { 0.0 } else { self.steps as f64 + 2.0 });
                let l_an = self.model.robot.foot.ankle_height;
                let state = FootState {
                    ankle: Jet2::new(
                        Jet::constant(hold.0 - l_an * ground.sin),
                        Jet::constant(hold.1 + l_an * ground.cos),
                    ),
                    angle: Jet::constant(ground.angle),
                    phase: if j < 0 {
                        FootPhase::RestAfter
                    } else {
                        FootPhase::RestBefore
                    },
                };
                (state, hold)
            }
        }
    }

    /// The step holding `t` on `side` (boundaries within 1e-9 s snap).
    fn step_at(&self, t: f64, side: Side) -> i64 {
        let tc = self.model.gait.step_period;
        let x = t / tc;
        let r = x.round();
        let j = if (x - r).abs() * tc <= KNOT_TOLERANCE {
            match side {
                Side::Right => r,
                Side::Left => r - 1.0,
            }
        } else {
            x.floor()
        };
        (j as i64).clamp(0, self.steps as i64 + 3)
    }

    /// Left and right foot at walk time `t`, absolute x and z.
    pub fn feet(&self, t: f64, side: Side) -> [FootState; 2] {
        self.feet_on(t, side).0
    }

    /// [`Self::feet`] with the footholds they stand on (absolute sole
    /// points `P_j`; a swinging foot's is where it lands), and the height of
    /// the step's rear foothold, whose tread plane the ZMP is taken on, on
    /// stairs.
    pub fn feet_on(&self, t: f64, side: Side) -> Footed {
        let tc = self.model.gait.step_period;
        let j = self.step_at(t, side);
        let rear = self.stride_state(j, t - j as f64 * tc, side);
        let front = self.stride_state(j - 1, t - (j - 1) as f64 * tc, side);
        // Step j's rear foot leaves P_{j−1} (P_0 in steps 0 and 1); after
        // the last stride both feet stand on P_{N+2}.
        let from = (j - 1).clamp(0, self.steps as i64 + 2);
        let z_ref = self.ground().foothold(from as f64).1;
        if j % 2 == 0 {
            ([rear.0, front.0], [rear.1, front.1], z_ref)
        } else {
            ([front.0, rear.0], [front.1, rear.1], z_ref)
        }
    }

    /// Contact-switch instants of stride `j`'s foot (docs/model.md §7): the heel
    /// leaving in the toe-off roll and the toe landing in the heel-strike
    /// roll, as absolute times with the point that switches.
    fn contact_switches(&self, j: i64, per_kind: &[(Vec<f64>, Vec<f64>); 2]) -> Vec<(f64, Point)> {
        let Some((traj, _)) = self.stride(j) else {
            return Vec::new();
        };
        let kind = usize::from(std::ptr::eq(traj, &self.half));
        let t0 = j as f64 * self.model.gait.step_period;
        let (heel, toe) = &per_kind[kind];
        heel.iter()
            .map(|&t| (t0 + t, Point::Heel))
            .chain(toe.iter().map(|&t| (t0 + t, Point::Toe)))
            .collect()
    }
}

/// Both feet at an instant with the footholds they stand on and the
/// height of the ZMP's plane ([`Walk::feet_on`]).
pub type Footed = ([FootState; 2], [(f64, f64); 2], f64);

/// The margin of one phase of a walk (fields as in the steady report, times
/// absolute (s), x absolute (m)).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PhaseMargin {
    /// `[from, to]` of the phase (s).
    pub from: f64,
    pub to: f64,
    pub min: f64,
    pub min_time: f64,
    pub min_kind: InstantKind,
    /// Mean of `d` over the samples in the phase (m).
    pub mean: f64,
    pub pivot_error: f64,
    pub swing_clearance: Option<f64>,
    pub events: Vec<f64>,
    pub warnings: Vec<Warning>,
    /// With the lateral plane (docs/model.md §11): the smallest
    /// `min(x_zmp − x_min, x_max − x_zmp)` over the support polygon's x
    /// extent in the phase (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sagittal_min: Option<f64>,
    /// The same over the polygon's y extent (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_min: Option<f64>,
    /// A footstep walk on raised patches (docs/model.md §12): the swings'
    /// smallest gap to the patches and the ground below them (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub terrain_clearance: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct WalkMargins {
    pub start: PhaseMargin,
    pub steady: PhaseMargin,
    pub end: PhaseMargin,
    pub whole: PhaseMargin,
}

/// One step's margin (docs/api.md `walk.footsteps`): the instants from
/// its start to its landing (the last step's up to `t_e`).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct StepMargin {
    /// `t_i`: heel strike on this footstep (s).
    pub landing: f64,
    pub from: f64,
    pub to: f64,
    pub min: f64,
    pub min_time: f64,
    pub min_kind: InstantKind,
    pub sagittal_min: f64,
    pub lateral_min: f64,
}

/// docs/api.md's `walk` object.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct WalkReport {
    pub steps: usize,
    /// `t_e` (s).
    pub duration: f64,
    pub margin: WalkMargins,
    /// Peak joint torques and velocities over the walk's samples (in 3-D
    /// all twelve joints, docs/model.md §11).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actuators: Option<Actuators>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
    /// A footstep walk's steps (docs/model.md §12), in landing order.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub footsteps: Option<Vec<StepMargin>>,
}

/// One evaluation instant of a walk.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Instant {
    pub t: f64,
    pub side: Side,
    pub kind: InstantKind,
    /// A sample of the series (and of the mean and the actuators).
    pub sample: bool,
    /// The foot and point crossing `ε` here, which does not count.
    pub leaving: Option<(usize, Point)>,
}

impl Instant {
    /// A sample at `t` from the right, where a continuation starts.
    pub(crate) fn sample_at(t: f64) -> Instant {
        Instant {
            t,
            side: Side::Right,
            kind: InstantKind::Sample,
            sample: true,
            leaving: None,
        }
    }
}

/// What one plane makes of one walk instant: the margin `d` and, in 3-D,
/// the smallest gaps to the polygon's x and y extents.
#[derive(Debug, Clone, Copy)]
pub(crate) struct InstantScore {
    pub d: f64,
    pub gaps: Option<[f64; 2]>,
}

/// One walk instant as a plane scores it: the feet (absolute), their
/// footholds and the ZMP's reference height ([`Walk::feet_on`]), and where a
/// sample goes.
pub(crate) struct AtInstant<'a> {
    pub instant: &'a Instant,
    pub feet: [FootState; 2],
    pub holds: [(f64, f64); 2],
    pub z_ref: f64,
    pub series: Option<&'a mut Series>,
    pub actuators: Option<&'a mut Actuators>,
}

fn rank(k: InstantKind) -> u8 {
    match k {
        InstantKind::PhaseBoundaryLeft => 0,
        InstantKind::ContactSwitch => 1,
        _ => 2,
    }
}

/// A walk's instants in time order (docs/walk.md §4): samples every
/// `T_c/samples` from 0 to `t_e` (`t_e` itself from the left), a sample
/// within 1e-9 s of a boundary taken there (`snap`); every boundary up to
/// `t_e` from both sides (0 only from the right, `t_e` only from the left);
/// every contact switch with the foot and point that leave.
pub(crate) fn timeline(
    tc: f64,
    samples: usize,
    te: f64,
    snap: impl Fn(f64) -> Option<f64>,
    bounds: impl IntoIterator<Item = f64>,
    switches: impl IntoIterator<Item = (f64, (usize, Point))>,
) -> Vec<Instant> {
    let dt = tc / samples as f64;
    let mut out = Vec::new();
    let mut on_bounds = std::collections::HashSet::new();
    let m = (te / dt + 1e-6).floor() as usize;
    for i in 0..=m {
        let t = tc * i as f64 / samples as f64;
        let last = (te - t).abs() <= KNOT_TOLERANCE;
        let side = if last { Side::Left } else { Side::Right };
        let (t, kind) = match snap(t) {
            Some(b) if last => (b, InstantKind::PhaseBoundaryLeft),
            Some(b) => (b, InstantKind::PhaseBoundaryRight),
            None => (t, InstantKind::Sample),
        };
        on_bounds.insert((t.to_bits(), side == Side::Left));
        out.push(Instant {
            t,
            side,
            kind,
            sample: true,
            leaving: None,
        });
    }
    if out.last().is_some_and(|i| i.side == Side::Right) {
        out.push(Instant {
            t: te,
            side: Side::Left,
            kind: InstantKind::PhaseBoundaryLeft,
            sample: true,
            leaving: None,
        });
    }
    for b in bounds {
        if b > te + KNOT_TOLERANCE {
            continue;
        }
        for side in [Side::Left, Side::Right] {
            let outside = (side == Side::Left && b <= 0.0)
                || (side == Side::Right && b >= te - KNOT_TOLERANCE);
            if !outside && on_bounds.insert((b.to_bits(), side == Side::Left)) {
                out.push(Instant {
                    t: b,
                    side,
                    kind: match side {
                        Side::Left => InstantKind::PhaseBoundaryLeft,
                        Side::Right => InstantKind::PhaseBoundaryRight,
                    },
                    sample: false,
                    leaving: None,
                });
            }
        }
    }
    out.extend(switches.into_iter().map(|(t, leaving)| Instant {
        t,
        side: Side::Right,
        kind: InstantKind::ContactSwitch,
        sample: false,
        leaving: Some(leaving),
    }));
    out.sort_by(|a, b| a.t.total_cmp(&b.t).then(rank(a.kind).cmp(&rank(b.kind))));
    out
}

impl Walk {
    /// Samples every `dt` from 0 to `t_e` (plus `t_e` itself), every phase
    /// boundary of every stride from both sides (0 only from the right,
    /// `t_e` only from the left) and every contact switch.
    fn instants(&self) -> Vec<Instant> {
        let g = &self.model.gait;
        let (tc, td, th) = (g.step_period, g.double_support, g.heel_off_delay);
        let te = self.duration();
        // The boundaries of step j, computed the same way wherever used so
        // that equal instants compare equal.
        let of_step = |j: usize| {
            let t0 = j as f64 * tc;
            [t0, t0 + th, t0 + td]
        };
        let snap = |t: f64| {
            let j = (t / tc).floor().max(0.0) as usize;
            [of_step(j.saturating_sub(1)), of_step(j), of_step(j + 1)]
                .into_iter()
                .flatten()
                .find(|&b| (t - b).abs() <= KNOT_TOLERANCE)
        };
        // T_h = 0 makes the heel-off boundary the step start.
        let bounds = (0..=self.steps + 3).flat_map(|j| {
            of_step(j)
                .into_iter()
                .enumerate()
                .filter(|&(n, _)| n != 1 || th > 0.0)
                .map(|(_, b)| b)
        });
        let per_kind = [
            stride_switches(
                &self.full,
                &self.model.robot.foot,
                self.model.sampling.contact_tolerance,
            ),
            stride_switches(
                &self.half,
                &self.model.robot.foot,
                self.model.sampling.contact_tolerance,
            ),
        ];
        let switches = (0..=self.steps as i64 + 2).flat_map(|j| {
            self.contact_switches(j, &per_kind)
                .into_iter()
                .map(move |(t, point)| (t, ((j % 2) as usize, point)))
        });
        timeline(tc, self.model.samples, te, snap, bounds, switches)
    }

    /// Margins per phase and over the whole walk, the actuators' peaks, and
    /// the series on request (samples only, absolute time and x).
    pub fn evaluate(&self, with_series: bool) -> Result<WalkReport> {
        let model = &self.model;
        self.evaluate_by(with_series, |at| {
            let inst = at.instant;
            let body = Body::new(model, self.hip(inst.t), at.feet, inst.t)?;
            let (zmp, region) = self.zmp_and_region(&body, &at.holds, at.z_ref, inst.leaving)?;
            let d = region.margin(zmp);
            if let Some(a) = at.actuators {
                a.record(inst.t, &body, &joint_torques_on(model, &body, at.holds)?);
            }
            if let Some(s) = at.series {
                s.push(Sample {
                    t: inst.t,
                    hip_x: body.hip.x.v,
                    hip_z: body.hip.z.v,
                    zmp,
                    region,
                    margin: d,
                    feet: &body.feet,
                    joints: body.joints(),
                });
            }
            Ok(InstantScore { d, gaps: None })
        })
    }

    /// The walk's instants scored by `score` (which sees the series and
    /// the actuators at the samples only), with the margins per phase and
    /// over the whole walk.
    pub(crate) fn evaluate_by(
        &self,
        with_series: bool,
        mut score: impl FnMut(AtInstant<'_>) -> Result<InstantScore>,
    ) -> Result<WalkReport> {
        let model = &self.model;
        let f = &model.robot.foot;
        let instants = self.instants();
        let mut series = with_series.then(Series::default);
        let mut actuators = Actuators {
            series: with_series.then(ActuatorSeries::default),
            ..Actuators::default()
        };
        // (instant, phase, score) for every instant; pivot errors per phase.
        let mut scored = Vec::with_capacity(instants.len());
        let mut pivot = [0.0f64; 3];
        let ground = self.ground();
        for inst in &instants {
            let (feet, holds, z_ref) = self.feet_on(inst.t, inst.side);
            let phase = self.phase_of(inst.t, inst.side);
            if inst.sample {
                let p = &mut pivot[phase as usize];
                for (s, &hold) in feet.iter().zip(&holds) {
                    let point = match s.phase {
                        FootPhase::ToeOff => s.toe(f),
                        FootPhase::HeelStrike => s.heel(f),
                        _ => continue,
                    };
                    let h = if ground.is_level() {
                        point.z.v
                    } else {
                        ground.height((point.x.v, point.z.v), hold)
                    };
                    *p = p.max(h.abs());
                }
            }
            let at = AtInstant {
                instant: inst,
                feet,
                holds,
                z_ref,
                series: series.as_mut().filter(|_| inst.sample),
                actuators: Some(&mut actuators).filter(|_| inst.sample),
            };
            scored.push((inst, phase, score(at)?));
        }
        // docs/model.md §10: the swing clearance is level ground's; on a
        // terrain the sole's gap to the ground and the stairs' nosings.
        let clearance = [&self.half, &self.full].map(|traj| {
            if ground.is_level() {
                stride_clearance(traj, &model.robot.foot)
            } else {
                None
            }
        });
        let gaps = [&self.half, &self.full].map(|traj| {
            if ground.is_level() {
                None
            } else {
                terrain_clearance(traj, &model.robot.foot)
            }
        });
        let phases = self.phases();
        let report = |which: Option<Phase>| {
            let inside = |p: Phase| which.is_none_or(|w| w == p);
            let mine: Vec<_> = scored.iter().filter(|(_, p, _)| inside(*p)).collect();
            let min = mine.iter().map(|s| s.2.d).fold(f64::INFINITY, f64::min);
            let gap = |k: usize| {
                mine.iter()
                    .map(|s| s.2.gaps.map(|g| g[k]))
                    .try_fold(f64::INFINITY, |m, g| g.map(|g| m.min(g)))
            };
            // The earliest instant attaining the minimum up to rounding: the
            // steady steps repeat one period with times shifted by j·T_c.
            let at = mine
                .iter()
                .find(|s| s.2.d <= min + 1e-12)
                .expect("every phase has instants");
            let samples: Vec<f64> = mine.iter().filter(|s| s.0.sample).map(|s| s.2.d).collect();
            let (from, to) = match which {
                Some(w) => {
                    let (_, a, b) = phases[w as usize];
                    (a, b)
                }
                None => (0.0, self.duration()),
            };
            // Stride j swings inside step j: steps 0, 1 start, N+2 end.
            let lowest = |c: &[Option<f64>; 2]| {
                match which {
                    Some(Phase::Start) => c[0].into_iter().chain(c[1]).collect(),
                    Some(Phase::Steady) => c[1].into_iter().collect(),
                    Some(Phase::End) => c[0].into_iter().collect(),
                    None => c.iter().flatten().copied().collect::<Vec<_>>(),
                }
                .into_iter()
                .fold(None, |b: Option<f64>, h| Some(b.map_or(h, |b| b.min(h))))
            };
            let swing = lowest(&clearance);
            let mut warnings = Vec::new();
            if let Some(c) = swing.filter(|&c| c < 0.0) {
                warnings.push(Warning {
                    code: "swing_collision",
                    message: format!("the swing foot goes {:.4} m below the ground", -c),
                    time: None,
                    height: None,
                });
            }
            if let Some(c) = lowest(&gaps).filter(|&c| c < -COLLISION_TOLERANCE) {
                warnings.push(Warning {
                    code: "terrain_collision",
                    message: format!(
                        "the swing foot goes {:.4} m into the ground or a stair's nosing (a \
                         higher apex_lift or another apex_x clears it)",
                        -c
                    ),
                    time: None,
                    height: None,
                });
            }
            PhaseMargin {
                from,
                to,
                min,
                min_time: at.0.t,
                min_kind: at.0.kind,
                mean: samples.iter().sum::<f64>() / samples.len() as f64,
                pivot_error: match which {
                    Some(w) => pivot[w as usize],
                    None => pivot.iter().copied().fold(0.0, f64::max),
                },
                swing_clearance: swing,
                events: mine
                    .iter()
                    .filter(|s| s.0.kind == InstantKind::ContactSwitch)
                    .map(|s| s.0.t)
                    .collect(),
                warnings,
                sagittal_min: gap(0),
                lateral_min: gap(1),
                terrain_clearance: None,
            }
        };
        Ok(WalkReport {
            steps: self.steps,
            duration: self.duration(),
            margin: WalkMargins {
                start: report(Some(Phase::Start)),
                steady: report(Some(Phase::Steady)),
                end: report(Some(Phase::End)),
                whole: report(None),
            },
            actuators: Some(actuators),
            series,
            footsteps: None,
        })
    }
}

impl Walk {
    /// The ZMP and the stable region of one instant (docs/model.md §7 and
    /// §10) in absolute coordinates: on level ground `x`; on a slope the
    /// distance along it from `P_0`; on stairs `x` on the rear foot's tread
    /// plane `z = z_ref`, every contact projected onto it along the ground
    /// force. `leaving` is a point crossing `ε` at this instant, which does
    /// not count.
    pub fn zmp_and_region(
        &self,
        body: &Body,
        holds: &[(f64, f64); 2],
        z_ref: f64,
        leaving: Option<(usize, Point)>,
    ) -> Result<(f64, Region)> {
        let model = &self.model;
        let (f, eps, ground) = (
            &model.robot.foot,
            model.sampling.contact_tolerance,
            self.ground(),
        );
        let spans = [0, 1].map(|k| {
            let own = leaving.filter(|&(i, _)| i == k).map(|(_, p)| p);
            contact_region_on(f, eps, &body.feet[k], own, ground, holds[k])
        });
        let mut region = Region::EMPTY;
        if !ground.is_stairs() {
            for c in spans {
                region.merge(c);
            }
            return Ok((body.zmp(model)?, region));
        }
        // On the plane z = z_ref the ZMP and each projected contact move by
        // r·z_ref from their values on z = 0, r = F_x/F_z.
        let s = body.zmp_sums(model);
        if s.den <= 0.0 {
            return Err(crate::model::error::Error::Airborne {
                time: body.time,
                vertical_force: s.den,
            });
        }
        let r = s.tan / s.den;
        for (c, hold) in spans.iter().zip(holds) {
            if c.min <= c.max {
                let shift = r * (hold.1 - z_ref);
                region.merge(Region {
                    min: c.min - shift,
                    max: c.max - shift,
                });
            }
        }
        Ok(((s.num + s.tan * z_ref) / s.den, region))
    }
}

/// Checks docs/api.md's bound on `steps`.
pub fn validate_steps(steps: i64) -> Result<usize> {
    if (1..=MAX_STEPS as i64).contains(&steps) {
        Ok(steps as usize)
    } else {
        Err(crate::model::error::Error::field(
            "steps",
            format!("must be an integer in [1, {MAX_STEPS}], got {steps}"),
        ))
    }
}

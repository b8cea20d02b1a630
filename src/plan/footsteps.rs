//! Footstep walks (docs/model.md §12, docs/walk.md §8): the feet placed on a
//! footstep plan by yawed rolling strides, the trunk turning with them, the
//! hip of `evaluate` (the request's knots in each step's own frame) or of
//! `optimise`, and the 3-D margin at every instant, per step and per phase.

use crate::model::error::{Error, Leg, Result};
use crate::model::footsteps::{wrap, Footstep, Footsteps};
use crate::model::jet::Jet;
use crate::model::lateral::Lateral;
use crate::model::spline::Spline;
use crate::model::{Gait, Model};
use crate::motion::contact::{stride_clearance, stride_switches, Point, COLLISION_TOLERANCE};
use crate::motion::dynamics::{ActuatorSeries, Actuators};
use crate::motion::foot::{FootPhase, FootState, FootTrajectory, Side, KNOT_TOLERANCE};
use crate::motion::hip::HipTrajectory;
use crate::motion::spatial::{Frame, SpatialJoints, Vec3};
use crate::motion::spatial_dynamics::{
    self, PlacedFoot, SpatialBody, SpatialSample, SpatialTorques,
};
use crate::motion::sway::Sway;
use crate::plan::report::{InstantKind, Series, Warning};
use crate::plan::spatial::{Measured, SpatialInstant, SpatialLinearisation, SpatialStage};
use crate::plan::walk::{
    timeline, Instant, PhaseMargin, Piecewise, StepMargin, WalkMargins, WalkReport,
};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// A continuation's instants in time order: those its rejoin moves,
/// built, then the planned walk's from the rejoin's end on, shared.
pub(crate) struct ContinuationInstants<'a> {
    /// The walk's index of the first (the last at or before `t0`, which
    /// `t0` replaces), so that every instant of a continuation keeps its
    /// walk's index.
    pub first: usize,
    fresh: Vec<(Instant, SpatialInstant)>,
    kept: &'a [(Instant, SpatialInstant)],
}

impl ContinuationInstants<'_> {
    /// Every instant, in order.
    pub(crate) fn all(&self) -> Vec<(Instant, &SpatialInstant)> {
        self.fresh
            .iter()
            .chain(self.kept)
            .map(|(i, s)| (*i, s))
            .collect()
    }
}

/// A footstep walk: its plan, strides and hip `(x_h, y_h)` on `[0, t_e]`.
#[derive(Debug, Clone)]
pub struct FootstepWalk {
    model: Model,
    lateral: Lateral,
    plan: Footsteps,
    /// `strides[i]` lands on footstep `i ≥ 2` (`None` below).
    strides: Vec<Option<FootTrajectory>>,
    /// On raised patches: each stride's terrain clearance `(gap, t)`, the
    /// smallest counted local minimum (`None` when none counts).
    clearances: Vec<Option<(f64, f64)>>,
    /// Each stride's swing clearance (docs/model.md §7), found at the
    /// first report: it does not depend on the hip, so it is found once
    /// for all of a walk's reports (a replan's continuations carry the
    /// kept walk's).
    swing_clearances: OnceLock<Vec<Option<f64>>>,
    hip: [Piecewise; 2],
    /// A replanned continuation's return onto the walk's hip height and
    /// trunk yaw (docs/model.md §12, *Replanning*).
    rejoin: Option<Rejoin>,
}

/// The rise of the stride landing on footstep `i ≥ 2` (m): its height
/// over the footstep the same foot left.
fn rise(plan: &Footsteps, i: usize) -> f64 {
    plan.footsteps()[i].z - plan.footsteps()[i - 2].z
}

/// Offsets that carry a measured hip height and heading back onto the
/// walk's over `[from, to]`: value, rate and acceleration at `from`, none
/// at `to` (docs/model.md §12, *Replanning*).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rejoin {
    pub from: f64,
    pub to: f64,
    pub lift: [f64; 3],
    pub yaw: [f64; 3],
}

/// The quintic that starts at `from` with value, rate and acceleration
/// `start` and reaches zero with zero rate and acceleration at `to`; zero
/// after `to`.
pub fn quintic_return(t: f64, from: f64, to: f64, [v, d, a]: [f64; 3]) -> Jet {
    if t >= to {
        return Jet::constant(0.0);
    }
    let h = to - from;
    let u = ((t - from) / h).max(0.0);
    let (u2, u3) = (u * u, u * u * u);
    let (u4, u5) = (u3 * u, u3 * u2);
    let basis = [
        [
            1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5,
            -30.0 * u2 + 60.0 * u3 - 30.0 * u4,
            -60.0 * u + 180.0 * u2 - 120.0 * u3,
        ],
        [
            u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5,
            1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4,
            -36.0 * u + 96.0 * u2 - 60.0 * u3,
        ],
        [
            0.5 * (u2 - 3.0 * u3 + 3.0 * u4 - u5),
            0.5 * (2.0 * u - 9.0 * u2 + 12.0 * u3 - 5.0 * u4),
            0.5 * (2.0 - 18.0 * u + 36.0 * u2 - 20.0 * u3),
        ],
    ];
    let w = [v, d * h, a * h * h];
    let at = |k: usize| (0..3).map(|j| w[j] * basis[j][k]).sum::<f64>();
    Jet::new(at(0), at(1) / h, at(2) / (h * h))
}

/// The quintic smoothstep `10u³ − 15u⁴ + 6u⁵` of `u = (t − a)/(b − a)`
/// clamped to `[0, 1]`, with its rates: 0 and 1 with zero rate and
/// curvature at both ends.
fn smoothstep(t: f64, a: f64, b: f64) -> Jet {
    if t <= a {
        return Jet::constant(0.0);
    }
    if t >= b {
        return Jet::constant(1.0);
    }
    let h = b - a;
    let u = (t - a) / h;
    let w = 1.0 - u;
    Jet::new(
        u * u * u * (10.0 + u * (-15.0 + 6.0 * u)),
        30.0 * u * u * w * w / h,
        60.0 * u * w * (w - u) / (h * h),
    )
}

/// The largest turn between the two feet standing together, and of one
/// foot over its stride (rad, docs/api.md `footsteps`): each hip-yaw joint
/// then turns at most a quarter turn from the trunk's heading.
pub const MAX_TURN: f64 = std::f64::consts::FRAC_PI_2;

/// Samples per swing at which the swinging sole is checked against the
/// standing one.
const SWING_CHECKS: usize = 32;

/// The sole's four corners on the ground for the ankle `(x, y)` at yaw `ψ`.
fn sole(f: &crate::model::Foot, width: f64, [x, y]: [f64; 2], yaw: f64) -> [[f64; 2]; 4] {
    let [c, s] = heading(yaw);
    let w = 0.5 * width;
    [
        (-f.heel_length, -w),
        (f.toe_length, -w),
        (f.toe_length, w),
        (-f.heel_length, w),
    ]
    .map(|(a, b)| [x + a * c - b * s, y + a * s + b * c])
}

/// Whether two convex quadrilaterals share interior points (touching
/// edges do not): no edge normal of either separates them.
fn overlap(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> bool {
    let separated = |p: &[[f64; 2]; 4], q: &[[f64; 2]; 4]| {
        (0..4).any(|i| {
            let (u, v) = (p[i], p[(i + 1) % 4]);
            let n = [v[1] - u[1], u[0] - v[0]];
            let proj = |r: &[f64; 2]| n[0] * (r[0] - u[0]) + n[1] * (r[1] - u[1]);
            let (pmax, qmin) = (
                p.iter().map(proj).fold(f64::NEG_INFINITY, f64::max),
                q.iter().map(proj).fold(f64::INFINITY, f64::min),
            );
            qmin >= pmax - 1e-12
        })
    };
    !(separated(a, b) || separated(b, a))
}

/// `poly` clipped to the convex quadrilateral `clip` (counter-clockwise):
/// Sutherland–Hodgman, one edge's half-plane at a time.
fn clip(poly: &[[f64; 2]], clip: &[[f64; 2]; 4]) -> Vec<[f64; 2]> {
    let mut out = poly.to_vec();
    for i in 0..4 {
        let (u, v) = (clip[i], clip[(i + 1) % 4]);
        let side = |p: &[f64; 2]| (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]);
        let input = std::mem::take(&mut out);
        for (j, p) in input.iter().enumerate() {
            let q = &input[(j + 1) % input.len()];
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                out.push(*p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let w = sp / (sp - sq);
                out.push([p[0] + w * (q[0] - p[0]), p[1] + w * (q[1] - p[1])]);
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

/// The grid step of the terrain clearance (s, docs/model.md §12).
const CLEARANCE_STEP: f64 = 1e-4;

fn heading(yaw: f64) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    [c, s]
}

impl FootstepWalk {
    /// The walk of `plan` with the `evaluate` hip of docs/model.md §12: the
    /// steady hip `steady` and sway `sway` (the request's knots) applied in
    /// each step's frame, joined C² to rest. Fails naming the footstep when
    /// two standing soles overlap, a swing passes through the standing
    /// foot, or a turn exceeds [`MAX_TURN`].
    pub fn new(
        model: &Model,
        lateral: &Lateral,
        plan: Footsteps,
        steady: &HipTrajectory,
        sway: &Sway,
    ) -> Result<FootstepWalk> {
        let mut walk = FootstepWalk::feet(model, lateral, plan)?;
        walk.hip = walk.evaluate_hip(steady, sway);
        Ok(walk)
    }

    /// The walk's feet alone (its hip still at the origin), checked as
    /// [`Self::new`] checks them: what a request is validated with.
    pub fn feet(model: &Model, lateral: &Lateral, plan: Footsteps) -> Result<FootstepWalk> {
        let strides = (0..=plan.last())
            .map(|i| {
                (i >= 2)
                    .then(|| FootTrajectory::between(&model.robot, plan.gait(i), rise(&plan, i)))
            })
            .collect();
        let mut walk = FootstepWalk {
            model: *model,
            lateral: *lateral,
            plan,
            strides,
            clearances: Vec::new(),
            swing_clearances: OnceLock::new(),
            hip: std::array::from_fn(|_| Piecewise::hermite(&[0.0, 1.0], &[0.0; 2], &[0.0; 2])),
            rejoin: None,
        };
        walk.check()?;
        if walk.plan.has_patches() {
            walk.clearances = (0..=walk.plan.last())
                .map(|i| if i >= 2 { walk.clearance(i) } else { None })
                .collect();
            walk.check_clearances()?;
        }
        Ok(walk)
    }

    /// Each stride's swing clearance off raised patches (none on them: the
    /// terrain clearance replaces it), found once for strides of the same
    /// gait and rise (they are the same trajectory).
    pub(crate) fn swing_clearances(&self) -> &[Option<f64>] {
        self.swing_clearances.get_or_init(|| {
            if self.plan.has_patches() {
                return Vec::new();
            }
            self.find_swing_clearances()
        })
    }

    fn find_swing_clearances(&self) -> Vec<Option<f64>> {
        let f = &self.model.robot.foot;
        let mut found: Vec<(&Gait, f64, Option<f64>)> = Vec::new();
        (0..=self.plan.last())
            .map(|i| {
                let stride = self.strides[i].as_ref()?;
                let (gait, rise) = (self.plan.gait(i), rise(&self.plan, i));
                if let Some(&(_, _, c)) = found.iter().find(|s| s.0 == gait && s.1 == rise) {
                    return c;
                }
                let c = stride_clearance(stride, f);
                found.push((gait, rise, c));
                c
            })
            .collect()
    }

    /// The swing onto footstep `i`'s gap to the terrain below it at `t`
    /// (docs/model.md §12, *Raised patches*): the sole's corners above the
    /// ground, and its height above each raised patch's top where the two
    /// overlap seen from above.
    fn gap(&self, i: usize, t: f64, side: Side) -> f64 {
        let f = &self.model.robot.foot;
        let w = 0.5 * self.lateral.foot_width;
        let k = usize::from(self.step(i).side == Leg::Right);
        let foot = self.foot(k, t, side);
        let (a, fr) = (foot.ankle.value(), &foot.frame);
        let [x, y, z] = [fr.x.value(), fr.y.value(), fr.z.value()];
        let corners = [
            (-f.heel_length, -w),
            (f.toe_length, -w),
            (f.toe_length, w),
            (-f.heel_length, w),
        ]
        .map(|(u, v)| [0, 1, 2].map(|c| a[c] + u * x[c] + v * y[c] - f.ankle_height * z[c]));
        let mut gap = corners.iter().map(|c| c[2]).fold(f64::INFINITY, f64::min);
        // The sole's plane: height at (p, q) from its normal z.
        let height = |p: &[f64; 2]| {
            let c = &corners[0];
            c[2] - (z[0] * (p[0] - c[0]) + z[1] * (p[1] - c[1])) / z[2]
        };
        let outline = corners.map(|c| [c[0], c[1]]);
        let reach = f.heel_length.max(f.toe_length) + w;
        for s in self.plan.footsteps().iter().filter(|s| s.z > 0.0) {
            if (s.x - a[0]).hypot(s.y - a[1]) > 2.0 * reach {
                continue;
            }
            let top = sole(f, self.lateral.foot_width, s.point(), s.yaw);
            for v in clip(&outline, &top) {
                gap = gap.min(height(&v) - s.z);
            }
        }
        gap
    }

    /// The smallest of the counted local minima of [`Self::gap`] over the
    /// swing onto footstep `i`, with its time: on the grid from lift-off
    /// every [`CLEARANCE_STEP`], touchdown's left-hand limit closing it.
    fn clearance(&self, i: usize) -> Option<(f64, f64)> {
        let p = &self.plan;
        let (lift, land) = (p.time(i - 1) + p.gait(i).double_support, p.time(i));
        let mut grid: Vec<(f64, Side)> = vec![(lift, Side::Right)];
        let mut j = 1;
        loop {
            let t = lift + j as f64 * CLEARANCE_STEP;
            if t >= land - 1e-9 {
                break;
            }
            grid.push((t, Side::Right));
            j += 1;
        }
        grid.push((land, Side::Left));
        let gaps: Vec<f64> = grid.iter().map(|&(t, side)| self.gap(i, t, side)).collect();
        (1..gaps.len() - 1)
            .filter(|&j| gaps[j] < gaps[j - 1] && gaps[j] <= gaps[j + 1])
            .map(|j| (gaps[j], grid[j].0))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// A swing that passes through a patch or the ground is refused,
    /// naming the footstep it lands on.
    fn check_clearances(&self) -> Result<()> {
        for (i, c) in self.clearances.iter().enumerate() {
            if let Some((gap, t)) = *c {
                if gap < -COLLISION_TOLERANCE {
                    return Err(Error::field(
                        format!("footsteps[{i}]"),
                        format!(
                            "the swing onto it passes {:.4} m below a patch or the ground at t = \
                             {t:.4} s: raise its gait.apex_lift or move the footstep",
                            -gap
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The footsteps' geometry (docs/api.md `footsteps`, *Validation*).
    fn check(&self) -> Result<()> {
        let f = &self.model.robot.foot;
        let w = self.lateral.foot_width;
        let p = &self.plan;
        let at = |i: usize| {
            let s = self.step(i);
            sole(f, w, s.point(), s.yaw)
        };
        for i in 1..=p.last() {
            if overlap(&at(i), &at(i - 1)) {
                return Err(Error::field(
                    format!("footsteps[{i}]"),
                    format!(
                        "its sole overlaps footsteps[{}]'s, standing beside it",
                        i - 1
                    ),
                ));
            }
            let turn = wrap(self.step(i).yaw - self.step(i - 1).yaw).abs();
            let stride = if i >= 2 {
                (self.step(i).yaw - self.step(i - 2).yaw).abs()
            } else {
                0.0
            };
            if turn > MAX_TURN + 1e-12 || stride > MAX_TURN + 1e-12 {
                return Err(Error::field(
                    format!("footsteps[{i}].yaw"),
                    format!(
                        "turns {turn:.3} rad from the other foot and {stride:.3} rad over its \
                         stride: the hip-yaw joints allow at most {MAX_TURN:.3} rad"
                    ),
                ));
            }
        }
        for i in 2..=p.last() {
            let g = p.gait(i);
            let k = usize::from(self.step(i).side == Leg::Right);
            let stance = at(i - 1);
            for j in 1..SWING_CHECKS {
                let t = p.time(i - 1)
                    + g.double_support
                    + (g.step_period - g.double_support) * j as f64 / SWING_CHECKS as f64;
                let foot = self.foot(k, t, Side::Right);
                let a = foot.ankle.value();
                let y = foot.frame.y.value();
                if overlap(&sole(f, w, [a[0], a[1]], (-y[0]).atan2(y[1])), &stance) {
                    return Err(Error::field(
                        format!("footsteps[{i}]"),
                        format!(
                            "its swing passes through the foot standing on footsteps[{}] at \
                             t = {t:.3} s",
                            i - 1
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The same walk with another hip `(x_h, y_h)` on `[0, t_e]`.
    pub fn with_hip(self, hip: [Piecewise; 2]) -> FootstepWalk {
        FootstepWalk { hip, ..self }
    }

    /// The same walk with its hip height and trunk yaw offset by `rejoin`.
    pub fn with_rejoin(self, rejoin: Rejoin) -> FootstepWalk {
        FootstepWalk {
            rejoin: Some(rejoin),
            ..self
        }
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn plan(&self) -> &Footsteps {
        &self.plan
    }

    pub fn hip_pieces(&self) -> &[Piecewise; 2] {
        &self.hip
    }

    /// `t_e` (s).
    pub fn duration(&self) -> f64 {
        self.plan.duration()
    }

    fn step(&self, i: usize) -> &Footstep {
        &self.plan.footsteps()[i]
    }

    /// Where the hip stands at rest on footsteps `a` and `b`: above the
    /// middle of their soles' centres.
    fn rest(&self, a: usize, b: usize) -> [f64; 2] {
        let f = &self.model.robot.foot;
        let off = 0.5 * (f.toe_length - f.heel_length);
        let centre = |i: usize| {
            let s = self.step(i);
            let h = heading(s.yaw);
            [s.x + off * h[0], s.y + off * h[1]]
        };
        let (p, q) = (centre(a), centre(b));
        [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]
    }

    /// Step `i`'s knot map (docs/model.md §12): the steady hip's state at
    /// its local time `tau` as `(t, [x, y] jets)` of the walk.
    fn knot(&self, i: usize, tau: f64, steady: &HipTrajectory, sway: &Sway) -> (f64, [Jet; 2]) {
        let base = &self.model.gait;
        let (d, w_ref) = (base.step_length, self.lateral.step_width);
        let g = self.plan.gait(i);
        let (a, b) = (self.step(i - 2), self.step(i - 1));
        let m = [0.5 * (a.x + b.x), 0.5 * (a.y + b.y)];
        let h = heading(self.plan.mean_yaw(i - 2, i - 1));
        let n = [-h[1], h[0]];
        let gap = [b.x - a.x, b.y - a.y];
        let along = (gap[0] * h[0] + gap[1] * h[1]).abs() / d;
        let across = (gap[0] * n[0] + gap[1] * n[1]).abs() / w_ref;
        // Double support maps onto T_{d,i}, single support onto the rest.
        let (t, rate) = if tau <= base.double_support {
            (
                tau * g.double_support / base.double_support,
                base.double_support / g.double_support,
            )
        } else {
            let (ss, own) = (
                base.step_period - base.double_support,
                g.step_period - g.double_support,
            );
            (
                g.double_support + (tau - base.double_support) * own / ss,
                ss / own,
            )
        };
        let x = steady.eval(tau);
        let left_stance = b.side == Leg::Left;
        let y = sway.eval(tau + if left_stance { base.step_period } else { 0.0 });
        let u = Jet::new((x.v - 0.5 * d) * along, x.d * along, x.dd * along);
        let v = Jet::new(y.v * across, y.d * across, y.dd * across);
        let world = |k: usize, o: f64| {
            let (p, q) = (h[k], n[k]);
            Jet::new(
                o + u.v * p + v.v * q,
                rate * (u.d * p + v.d * q),
                rate * rate * (u.dd * p + v.dd * q),
            )
        };
        (self.plan.time(i - 1) + t, [world(0, m[0]), world(1, m[1])])
    }

    /// docs/model.md §12's evaluate hip, both coordinates.
    fn evaluate_hip(&self, steady: &HipTrajectory, sway: &Sway) -> [Piecewise; 2] {
        let l = self.plan.last();
        if l < 5 {
            // No step between leaving rest and coming to rest: one C²
            // cubic from rest to rest in three equal segments.
            let te = self.duration();
            let [r0, r1] = [self.rest(0, 1), self.rest(l - 1, l)];
            return [0, 1].map(|c| {
                Piecewise::fit(
                    [0.0, te / 3.0, 2.0 * te / 3.0, te],
                    [r0[c], 0.0, 0.0],
                    [r1[c], 0.0, 0.0],
                )
            });
        }
        let mut knots: Vec<(f64, [Jet; 2])> = Vec::new();
        for i in 4..l {
            for &tau in steady.knot_times() {
                knots.push(self.knot(i, tau, steady, sway));
            }
        }
        knots.push(self.knot(l, 0.0, steady, sway));
        let times: Vec<f64> = knots.iter().map(|k| k.0).collect();
        let (first, last) = (knots[0].1, knots[knots.len() - 1].1);
        let (t3, tl1) = (times[0], times[times.len() - 1]);
        let [r0, r1] = [self.rest(0, 1), self.rest(l - 1, l)];
        let p = &self.plan;
        [0, 1].map(|c| {
            let values: Vec<f64> = knots.iter().map(|k| k.1[c].v).collect();
            let spline = Spline::clamped(&times, &values, first[c].d, last[c].d);
            let at = |t: f64| spline.eval(t);
            let (join0, join1) = (at(t3), at(tl1));
            let t2 = p.time(2);
            let start = Piecewise::fit(
                [0.0, t2, t2 + p.gait(3).double_support, t3],
                [r0[c], 0.0, 0.0],
                [join0.v, join0.d, join0.dd],
            );
            let te = p.duration();
            let end = Piecewise::fit(
                [tl1, tl1 + p.gait(l).double_support, p.time(l), te],
                [join1.v, join1.d, join1.dd],
                [r1[c], 0.0, 0.0],
            );
            let slopes: Vec<f64> = times.iter().map(|&t| at(t).d).collect();
            let vals: Vec<f64> = times.iter().map(|&t| at(t).v).collect();
            start
                .then(Piecewise::hermite(&times, &vals, &slopes))
                .then(end)
        })
    }

    /// `(x_h, y_h)` at `t`; at rest outside the walk.
    pub fn hip(&self, t: f64) -> [Jet; 2] {
        let te = self.duration();
        self.hip.each_ref().map(|p| {
            if t <= 0.0 {
                Jet::constant(p.eval(0.0).v)
            } else if t >= te {
                Jet::constant(p.eval(te).v)
            } else {
                p.eval(t)
            }
        })
    }

    /// The trunk's yaw `ψ_t(t)`.
    pub fn trunk_yaw(&self, t: f64) -> Jet {
        let yaw = self.between_landings(t, |k| self.plan.mean_yaw(k - 1, k));
        match &self.rejoin {
            Some(r) if t >= r.from && t < r.to => yaw + quintic_return(t, r.from, r.to, r.yaw),
            _ => yaw,
        }
    }

    /// `ζ(t)`, how far the hip stands above `z_h` (docs/model.md §12,
    /// *Raised patches*): the mean height of the two patches standing
    /// after each landing, blended as the trunk's yaw.
    pub fn hip_lift(&self, t: f64) -> Jet {
        let z = |k: usize| self.step(k).z;
        let lift = self.between_landings(t, |k| 0.5 * (z(k) + z(k - 1)));
        match &self.rejoin {
            Some(r) if t >= r.from && t < r.to => lift + quintic_return(t, r.from, r.to, r.lift),
            _ => lift,
        }
    }

    /// `v(k)` at each landing `t_k` (`k ≥ 1`), the quintic smoothstep
    /// between landings, constant before `t_1` and after `t_L`.
    fn between_landings(&self, t: f64, v: impl Fn(usize) -> f64) -> Jet {
        let p = &self.plan;
        let l = p.last();
        if t <= 0.0 {
            return Jet::constant(v(1));
        }
        match (2..=l).find(|&k| t < p.time(k)) {
            None => Jet::constant(v(l)),
            Some(k) => {
                let (a, b) = (v(k - 1), v(k));
                let s = smoothstep(t, p.time(k - 1), p.time(k));
                Jet::new(a + s.v * (b - a), s.d * (b - a), s.dd * (b - a))
            }
        }
    }

    /// The patch the ZMP is taken on at `t` on `side` of a landing: the
    /// footstep landed last (docs/model.md §12, *Raised patches*).
    pub fn reference_height(&self, t: f64, side: Side) -> f64 {
        let p = &self.plan;
        let landed = |i: usize| {
            t > p.time(i) + KNOT_TOLERANCE
                || (t >= p.time(i) - KNOT_TOLERANCE && side == Side::Right)
        };
        let i = (2..=p.last())
            .take_while(|&i| landed(i))
            .last()
            .unwrap_or(1);
        self.step(i).z
    }

    /// `e` naming the footstep at fault (docs/api.md `footsteps`): for a leg
    /// out of reach the one its foot stands on or is bound for at that
    /// time, for feet that would leave the ground the one the step lands on.
    pub fn name_footstep(&self, e: Error) -> Error {
        let p = &self.plan;
        if let Error::Airborne { time, .. } = e {
            let i = (2..=p.last())
                .find(|&i| time < p.time(i))
                .unwrap_or(p.last());
            return Error::field(
                format!("footsteps[{i}]"),
                format!("{e}: in the step that lands on footsteps[{i}]"),
            );
        }
        let Error::Unreachable { leg, time, .. } = e else {
            return e;
        };
        let k = usize::from(leg == Leg::Right);
        let first = self.first_of(k);
        let i = (first + 2..=p.last())
            .step_by(2)
            .take_while(|&i| time >= p.time(i - 1))
            .last()
            .unwrap_or(first);
        Error::field(
            format!("footsteps[{i}]"),
            format!("{e}: the {leg} foot on or bound for footsteps[{i}] is out of the hip's reach"),
        )
    }

    /// The first footstep of foot `k` (0 left, 1 right).
    fn first_of(&self, k: usize) -> usize {
        let want = if k == 0 { Leg::Left } else { Leg::Right };
        usize::from(self.step(0).side != want)
    }

    /// Foot `k` at `t` on `side` of any boundary.
    pub(crate) fn foot(&self, k: usize, t: f64, side: Side) -> PlacedFoot {
        let p = &self.plan;
        let l_an = self.model.robot.foot.ankle_height;
        let begun = |i: usize| {
            let t0 = p.time(i - 1);
            t > t0 + KNOT_TOLERANCE || (t >= t0 - KNOT_TOLERANCE && side == Side::Right)
        };
        let first = self.first_of(k);
        let stride = (first + 2..=p.last())
            .step_by(2)
            .take_while(|&i| begun(i))
            .last();
        let rest = |i: usize, phase: FootPhase| {
            let s = self.step(i);
            PlacedFoot {
                state: FootState {
                    ankle: crate::model::jet::Jet2::new(Jet::constant(0.0), Jet::constant(l_an)),
                    angle: Jet::constant(0.0),
                    phase,
                },
                ankle: Vec3::constant([s.x, s.y, s.z + l_an]),
                frame: Frame::yawed(Jet::constant(s.yaw), Jet::constant(0.0)),
                patch: s.z,
            }
        };
        let Some(i) = stride else {
            return rest(first, FootPhase::RestBefore);
        };
        let traj = self.strides[i].as_ref().expect("strides land on i ≥ 2");
        let g = p.gait(i);
        let tau = t - p.time(i - 1);
        let mut state = traj.state(tau, side);
        match state.phase {
            FootPhase::RestBefore => return rest(i - 2, FootPhase::RestBefore),
            FootPhase::RestAfter => return rest(i, FootPhase::RestAfter),
            _ => {}
        }
        let (a, b) = (self.step(i - 2), self.step(i));
        let ell = 2.0 * g.step_length;
        let (ha, hb) = (heading(a.yaw), heading(b.yaw));
        let beta = smoothstep(tau, g.double_support, g.step_period);
        let s = state.ankle.x;
        let coord = |c: usize, a0: f64, b0: f64| {
            let q = (b0 - a0) - ell * hb[c];
            let r = hb[c] - ha[c];
            Jet::constant(a0) + s * ha[c] + beta * (s * r + Jet::constant(q))
        };
        let yaw = Jet::constant(a.yaw) + beta * (b.yaw - a.yaw);
        let z = state.ankle.z + Jet::constant(a.z);
        // Contact heights from the foot's own foothold's patch.
        let mut patch = a.z;
        if state.phase == FootPhase::HeelStrike {
            state.ankle.z = state.ankle.z - Jet::constant(b.z - a.z);
            patch = b.z;
        }
        PlacedFoot {
            state,
            ankle: Vec3::new(coord(0, a.x, b.x), coord(1, a.y, b.y), z),
            frame: Frame::yawed(yaw, state.angle),
            patch,
        }
    }

    /// Every instant of the walk: samples every `dt` from 0 to `t_e`
    /// (`t_e` itself from the left), every stride's phase boundaries from
    /// both sides (0 only from the right, `t_e` only from the left) and
    /// every contact switch, in time order.
    fn instants(&self) -> Vec<Instant> {
        let p = &self.plan;
        let te = self.duration();
        let f = &self.model.robot.foot;
        let eps = self.model.sampling.contact_tolerance;
        let mut bounds: Vec<f64> = Vec::new();
        let mut switches = Vec::new();
        for i in 2..=p.last() {
            let t0 = p.time(i - 1);
            let traj = self.strides[i].as_ref().expect("strides land on i ≥ 2");
            bounds.push(t0);
            bounds.extend(traj.bounds().map(|b| t0 + b));
            let k = usize::from(self.step(i).side == Leg::Right);
            let (heel, toe) = stride_switches(traj, f, eps);
            for (times, point) in [(heel, Point::Heel), (toe, Point::Toe)] {
                switches.extend(times.into_iter().map(|t| (t0 + t, (k, point))));
            }
        }
        bounds.sort_by(f64::total_cmp);
        bounds.dedup_by(|b, a| (*b - *a).abs() <= KNOT_TOLERANCE);
        let snap = |t: f64| {
            let i = bounds.partition_point(|&b| b < t - KNOT_TOLERANCE);
            bounds
                .get(i)
                .copied()
                .filter(|b| (b - t).abs() <= KNOT_TOLERANCE)
        };
        let (tc, n) = (self.model.gait.step_period, self.model.samples);
        timeline(tc, n, te, snap, bounds.iter().copied(), switches)
    }

    /// The samples' times and sides: every `dt` from 0, and `t_e` from the
    /// left (the exports' and the actuators' samples).
    pub fn sample_times(&self) -> Vec<(f64, Side)> {
        self.sample_times_from(0.0)
    }

    /// [`Self::sample_times`] of the continuation from `t0`: `t0`, then
    /// every sample after it.
    pub fn sample_times_from(&self, t0: f64) -> Vec<(f64, Side)> {
        self.instants_from(t0)
            .into_iter()
            .filter(|i| i.sample)
            .map(|i| (i.t, i.side))
            .collect()
    }

    /// The 3-D inverse dynamics at `t` on `side` of any boundary: the
    /// turned body at the walk's hip and feet, its ZMP, contacts and the
    /// twelve joints' torques (docs/model.md §11, §12).
    pub fn sample(&self, t: f64, side: Side) -> Result<SpatialSample> {
        self.sample_unnamed(t, side)
            .map_err(|e| self.name_footstep(e))
    }

    fn sample_unnamed(&self, t: f64, side: Side) -> Result<SpatialSample> {
        let feet = [0, 1].map(|k| self.foot(k, t, side));
        let [x, y] = self.hip(t);
        let z = Jet::constant(self.model.gait.hip_height) + self.hip_lift(t);
        let body = SpatialBody::placed(
            &self.model,
            &self.lateral,
            [x, y, z],
            &feet,
            (self.trunk_yaw(t), self.reference_height(t, side)),
            t,
        )?;
        spatial_dynamics::solve(&self.model, &self.lateral, body)
    }

    /// The walk's instants with their hip-independent 3-D state.
    pub(crate) fn spatial_instants(&self) -> Vec<(Instant, SpatialInstant)> {
        self.spatial_instants_from(0.0)
    }

    /// The instants of the continuation from `t0` (docs/model.md §12,
    /// *Replanning*): `t0` itself from the right, as a sample, then every
    /// instant of the walk after it; the whole walk's from 0.
    pub(crate) fn spatial_instants_from(&self, t0: f64) -> Vec<(Instant, SpatialInstant)> {
        self.instants_from(t0)
            .into_par_iter()
            .map(|i| (i, self.spatial_instant(&i)))
            .collect()
    }

    /// [`Self::spatial_instants_from`] of this walk with its rejoin, the
    /// instants from the rejoin's end on shared with `kept` (the same walk's
    /// without it: past the rejoin nothing an instant holds differs), so
    /// that a replan builds only the instants the measured state moves and
    /// copies none.
    pub(crate) fn continuation_instants<'a>(
        &self,
        t0: f64,
        kept: &'a [(Instant, SpatialInstant)],
    ) -> ContinuationInstants<'a> {
        let settled = self.rejoin.map_or(f64::INFINITY, |r| r.to);
        // From 0 the whole walk, else `t0` in place of the instants to then.
        let after = match t0 > 0.0 {
            true => kept.partition_point(|(i, _)| i.t <= t0 + KNOT_TOLERANCE),
            false => 0,
        };
        let moved = after + kept[after..].partition_point(|(i, _)| i.t < settled);
        let fresh: Vec<Instant> = (t0 > 0.0)
            .then(|| Instant::sample_at(t0))
            .into_iter()
            .chain(kept[after..moved].iter().map(|(i, _)| *i))
            .collect();
        ContinuationInstants {
            first: after.saturating_sub(1),
            fresh: fresh
                .into_par_iter()
                .map(|i| (i, self.spatial_instant(&i)))
                .collect(),
            kept: &kept[moved..],
        }
    }

    fn instants_from(&self, t0: f64) -> Vec<Instant> {
        let mut all = self.instants();
        if t0 > 0.0 {
            all.retain(|i| i.t > t0 + KNOT_TOLERANCE);
            all.insert(0, Instant::sample_at(t0));
        }
        all
    }

    fn spatial_instant(&self, i: &Instant) -> SpatialInstant {
        let feet = [0, 1].map(|k| self.foot(k, i.t, i.side));
        SpatialInstant::placed(
            &self.model,
            &self.lateral,
            (i.t, i.kind),
            &feet,
            i.leaving,
            self.trunk_yaw(i.t),
            (self.hip_lift(i.t), self.reference_height(i.t, i.side)),
        )
    }

    /// The boundaries of the optimiser's hip family (docs/model.md §12):
    /// every phase boundary of the feet, in order, with the time from
    /// which fewer pieces per interval suffice and until which.
    pub(crate) fn hip_boundaries(&self) -> (Vec<f64>, [f64; 2]) {
        let p = &self.plan;
        let mut b = vec![0.0];
        for i in 2..=p.last() {
            let t0 = p.time(i - 1);
            let g = p.gait(i);
            b.push(t0);
            if g.heel_off_delay > 0.0 {
                b.push(t0 + g.heel_off_delay);
            }
            b.push(t0 + g.double_support);
        }
        b.push(p.time(p.last()));
        b.push(self.duration());
        b.sort_by(f64::total_cmp);
        b.dedup_by(|x, y| (*x - *y).abs() <= KNOT_TOLERANCE);
        let (a, e) = p.phases();
        (b, [a, e])
    }

    /// Every instant scored at the walk's hip: the margins per step, per
    /// phase (start `[0, t_3]`, steady `[t_3, t_{L−1}]`, end
    /// `[t_{L−1}, t_e]`) and over the whole walk, and the 3-D series on
    /// request.
    pub fn evaluate(&self, stage: &SpatialStage, with_series: bool) -> Result<WalkReport> {
        self.evaluate_from(stage, 0.0, with_series)
    }

    /// [`Self::evaluate`] of the continuation from `t0`: its instants only,
    /// each phase and step cut to `[t0, t_e]` (one that ended before is
    /// reported at `t0` alone), the steps that end after `t0`.
    pub fn evaluate_from(
        &self,
        stage: &SpatialStage,
        t0: f64,
        with_series: bool,
    ) -> Result<WalkReport> {
        let instants = self.spatial_instants_from(t0);
        let instants: Vec<_> = instants.iter().map(|(i, s)| (*i, s)).collect();
        let report = self.evaluate_instants(stage, t0, (&instants, None), with_series, None)?;
        Ok(report.expect("a report without a flag is never abandoned"))
    }

    /// [`Self::evaluate_from`] on the continuation's instants, already
    /// built (they do not depend on the hip), and on their linearisations
    /// at this walk's hip when the optimiser has them: an instant then
    /// takes its distance and gaps from its linearisation (the same bits
    /// as its score) unless a series records it. `None` when `abandoned`
    /// was set before every instant was measured.
    pub(crate) fn evaluate_instants(
        &self,
        stage: &SpatialStage,
        t0: f64,
        (instants, linearised): (
            &[(Instant, &SpatialInstant)],
            Option<&[SpatialLinearisation]>,
        ),
        with_series: bool,
        abandoned: Option<&AtomicBool>,
    ) -> Result<Option<WalkReport>> {
        let te = self.duration();
        let mut series = with_series.then(Series::default);
        let mut actuators = Actuators {
            series: with_series.then(ActuatorSeries::default),
            ..Actuators::default()
        };
        let f = &self.model.robot.foot;
        let mut scored = Vec::new();
        // The samples' inverse dynamics and the scores on both cores,
        // recorded in order. Of a sample only its joints and torques are
        // kept (the body it carries is most of its size), of a score its
        // distance and gaps, and the whole of it for a series sample.
        type Sample = ([SpatialJoints; 2], [SpatialTorques; 2]);
        type Score = (f64, [f64; 2], Option<Box<Measured>>);
        type Scored = (Option<Result<Sample>>, Result<Score>);
        debug_assert!(linearised.is_none_or(|l| l.len() == instants.len()));
        let Some(measured): Option<Vec<Scored>> = instants
            .par_iter()
            .enumerate()
            .map(|(k, (i, inst))| {
                if abandoned.is_some_and(|a| a.load(Ordering::Relaxed)) {
                    return None;
                }
                let [x, y] = self.hip(i.t);
                let sample = i
                    .sample
                    .then(|| self.sample(i.t, i.side).map(|s| (s.joints, s.torques)));
                let record = with_series && i.sample;
                // A linearisation holds the walk's hip where `hip` does not
                // clamp it: strictly inside the walk.
                let kept = linearised
                    .filter(|_| !record && i.t > 0.0 && i.t < te)
                    .map(|l| Ok((l[k].d, l[k].extent_gaps, None)));
                let score = kept.unwrap_or_else(|| {
                    stage.score(inst, x, y).map(|m| {
                        let (d, gaps) = (m.d, m.gaps);
                        (d, gaps, record.then(|| Box::new(m)))
                    })
                });
                Some((sample, score))
            })
            .collect::<Option<_>>()
        else {
            return Ok(None);
        };
        for ((i, inst), (sample, m)) in instants.iter().zip(measured) {
            if let Some(s) = sample {
                let (joints, torques) = s?;
                actuators.record_spatial(i.t, &joints, &torques);
            }
            // A sample names its footstep itself.
            let (d, gaps, kept) = m.map_err(|e| self.name_footstep(e))?;
            if let (Some(out), Some(m)) = (series.as_mut(), kept) {
                stage.record(out, inst, &m);
            }
            let pivot = if i.sample {
                inst.feet()
                    .iter()
                    .map(|s| match s.phase {
                        FootPhase::ToeOff => s.toe(f).z.v,
                        FootPhase::HeelStrike => s.heel(f).z.v,
                        _ => 0.0,
                    })
                    .fold(0.0f64, |m, h| m.max(h.abs()))
            } else {
                0.0
            };
            scored.push((*i, d, gaps, pivot));
        }
        let p = &self.plan;
        let l = p.last();
        let before = |i: &Instant, b: f64| {
            i.t < b - KNOT_TOLERANCE || (i.t <= b + KNOT_TOLERANCE && i.side == Side::Left)
        };
        let within = |i: &Instant, a: f64, b: f64| !before(i, a) && (before(i, b) || b >= te);
        let strides_in = |a: f64, b: f64| {
            (2..=l).filter(move |&i| {
                p.time(i - 1) >= a - KNOT_TOLERANCE && p.time(i) <= b + KNOT_TOLERANCE
            })
        };
        let lowest = |c: &mut dyn Iterator<Item = f64>| {
            c.fold(None, |m: Option<f64>, c| Some(m.map_or(c, |m| m.min(c))))
        };
        let clearance = |a: f64, b: f64| {
            let kept = self.swing_clearances();
            let mut c = strides_in(a, b).filter_map(|i| *kept.get(i)?);
            lowest(&mut c)
        };
        let eps = self.model.sampling.contact_tolerance;
        let terrain = |a: f64, b: f64| {
            let mut near: Vec<(f64, f64)> = strides_in(a, b)
                .filter_map(|i| *self.clearances.get(i)?)
                .collect();
            near.sort_by(|x, y| x.0.total_cmp(&y.0));
            let graze = near.first().filter(|c| c.0 < eps).map(|&(gap, t)| Warning {
                code: "terrain_graze",
                message: format!(
                    "the swing foot passes {gap:.4} m above a patch or the ground: within the \
                     contact tolerance"
                ),
                time: Some(t),
                height: Some(gap),
            });
            (near.first().map(|c| c.0), graze)
        };
        let phase = |a: f64, b: f64| {
            let (a, b) = (a.max(t0), b.max(t0));
            let mine: Vec<_> = if b <= a + KNOT_TOLERANCE && b < te {
                scored
                    .iter()
                    .filter(|s| (s.0.t - a).abs() <= KNOT_TOLERANCE)
                    .collect()
            } else {
                scored.iter().filter(|s| within(&s.0, a, b)).collect()
            };
            let min = mine.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
            let at = mine
                .iter()
                .find(|s| s.1 <= min + 1e-12)
                .expect("every phase has instants");
            let samples: Vec<f64> = mine.iter().filter(|s| s.0.sample).map(|s| s.1).collect();
            let gap = |k: usize| mine.iter().map(|s| s.2[k]).fold(f64::INFINITY, f64::min);
            let swing = clearance(a, b);
            let (terrain_clearance, graze) = terrain(a, b);
            let warnings = swing
                .filter(|&c| c < 0.0)
                .map(|c| Warning {
                    code: "swing_collision",
                    message: format!("the swing foot goes {:.4} m below the ground", -c),
                    time: None,
                    height: None,
                })
                .into_iter()
                .chain(graze)
                .collect();
            PhaseMargin {
                from: a,
                to: b,
                min,
                min_time: at.0.t,
                min_kind: at.0.kind,
                mean: samples.iter().sum::<f64>() / samples.len().max(1) as f64,
                pivot_error: mine.iter().map(|s| s.3).fold(0.0, f64::max),
                swing_clearance: swing,
                events: mine
                    .iter()
                    .filter(|s| s.0.kind == InstantKind::ContactSwitch)
                    .map(|s| s.0.t)
                    .collect(),
                warnings,
                sagittal_min: Some(gap(0)),
                lateral_min: Some(gap(1)),
                terrain_clearance,
            }
        };
        let (t3, tl1) = p.phases();
        let steps: Vec<StepMargin> = (2..=l)
            .filter(|&i| i == l || p.time(i) > t0 + KNOT_TOLERANCE)
            .map(|i| {
                let to = if i == l { te } else { p.time(i) };
                let m = phase(p.time(i - 1), to);
                StepMargin {
                    landing: p.time(i),
                    from: m.from,
                    to,
                    min: m.min,
                    min_time: m.min_time,
                    min_kind: m.min_kind,
                    sagittal_min: m.sagittal_min.unwrap_or(f64::INFINITY),
                    lateral_min: m.lateral_min.unwrap_or(f64::INFINITY),
                }
            })
            .collect();
        Ok(Some(WalkReport {
            steps: steps.len(),
            duration: te,
            margin: WalkMargins {
                start: phase(0.0, t3),
                steady: phase(t3, tl1),
                end: phase(tl1, te),
                whole: phase(0.0, te),
            },
            actuators: Some(actuators),
            series,
            footsteps: Some(steps),
        }))
    }
}

#[cfg(test)]
pub(crate) mod tests_support {
    pub use super::*;
    pub use crate::model::footsteps::{FootstepSpec, StepGait};
    use crate::model::lateral::{LateralKnots, LateralSpec, LinkOverrides};
    use crate::model::{FootModel, Gait, HipKnots, Preset, Robot, Sampling};

    /// fig8 with rolling feet in 3-D at the 5 mm plans' knots `(0.17,
    /// 0.325, −0.025, 0.03)`, default widths.
    pub fn fig8() -> (Model, Lateral, HipTrajectory, Sway) {
        let gait = Gait {
            foot_model: FootModel::Rolling,
            ..Preset::PaperFig8.gait()
        };
        let model = Model::new(Robot::default(), gait, Sampling::default()).unwrap();
        let lateral = Lateral::new(
            &model.robot,
            LateralSpec::default(),
            LinkOverrides::default(),
        )
        .unwrap();
        let hip = HipKnots {
            x_sd: 0.17,
            x_ed: 0.325,
        };
        let sway = LateralKnots {
            y_s: -0.025,
            y_e: 0.03,
        };
        (
            model,
            lateral,
            HipTrajectory::two_knot(&model.gait, hip),
            Sway::two_knot(&model.gait, sway),
        )
    }

    pub fn walk_of(
        model: &Model,
        lateral: &Lateral,
        specs: &[FootstepSpec],
        h: &HipTrajectory,
        s: &Sway,
    ) -> FootstepWalk {
        let plan = Footsteps::new(model, specs).unwrap();
        FootstepWalk::new(model, lateral, plan, h, s).unwrap()
    }

    /// Footsteps along a centre line: both feet at rest at the origin, then
    /// one footstep per `(advance, heading, gait)`, the last two side by
    /// side.
    pub fn along(steps: &[(f64, f64, StepGait)], width: f64) -> Vec<FootstepSpec> {
        let mut c = [0.0f64, 0.0];
        let place = |c: [f64; 2], yaw: f64, i: usize, gait: StepGait| {
            let side = if i.is_multiple_of(2) {
                Leg::Left
            } else {
                Leg::Right
            };
            let w = if side == Leg::Left {
                0.5 * width
            } else {
                -0.5 * width
            };
            FootstepSpec {
                side,
                x: c[0] - w * yaw.sin(),
                y: c[1] + w * yaw.cos(),
                z: 0.0,
                yaw,
                gait,
            }
        };
        let mut out = vec![
            place(c, 0.0, 0, StepGait::default()),
            place(c, 0.0, 1, StepGait::default()),
        ];
        for (k, &(advance, yaw, gait)) in steps.iter().enumerate() {
            c = [c[0] + advance * yaw.cos(), c[1] + advance * yaw.sin()];
            out.push(place(c, yaw, k + 2, gait));
        }
        out
    }

    /// The target walks with their names.
    pub fn targets() -> Vec<(&'static str, Vec<FootstepSpec>)> {
        let none = StepGait::default();
        let straight = Footsteps::of_steps(6, 0.5, 0.2);
        let quarter = std::f64::consts::FRAC_PI_2;
        let mut turn: Vec<(f64, f64, StepGait)> = (1..=7)
            .map(|k| (0.3, quarter * k as f64 / 7.0, none))
            .collect();
        turn.push((0.0, quarter, none));
        let lengths = [0.2, 0.3, 0.4, 0.5, 0.4, 0.3, 0.2];
        let periods = [0.8, 0.9, 1.0, 0.9, 0.8, 0.9, 1.0];
        let mut varied: Vec<(f64, f64, StepGait)> = lengths
            .iter()
            .zip(periods)
            .map(|(&l, p)| {
                (
                    l,
                    0.0,
                    StepGait {
                        step_period: Some(p),
                        ..none
                    },
                )
            })
            .collect();
        varied.push((0.0, 0.0, none));
        vec![
            ("straight 6 steps", straight),
            ("90 degree turn in 8 steps", along(&turn, 0.2)),
            ("lengths 0.2-0.5 m, periods 0.8-1.0 s", along(&varied, 0.2)),
            ("up three 0.08 m treads onto a landing", stairs()),
        ]
    }

    /// Three strides up 0.08 m treads onto a landing: each foot climbs
    /// 0.16 m per stride after the first (sim/check.py's case).
    pub fn stairs() -> Vec<FootstepSpec> {
        let mut s = along(
            &[
                (0.3, 0.0, StepGait::default()),
                (0.3, 0.0, StepGait::default()),
                (0.3, 0.0, StepGait::default()),
                (0.3, 0.0, StepGait::default()),
                (0.0, 0.0, StepGait::default()),
            ],
            0.2,
        );
        for (i, z) in [0.0, 0.0, 0.08, 0.16, 0.24, 0.24, 0.24]
            .into_iter()
            .enumerate()
        {
            s[i].z = z;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::*;

    #[test]
    fn the_hip_is_c2_from_rest_to_rest() {
        let (model, lateral, hip, sway) = fig8();
        for (name, specs) in targets() {
            let walk = walk_of(&model, &lateral, &specs, &hip, &sway);
            let te = walk.duration();
            for p in walk.hip_pieces() {
                let k = p.knots();
                assert!(k[0] == 0.0 && (k[k.len() - 1] - te).abs() < 1e-12, "{name}");
                for (i, &at) in k.iter().enumerate().take(k.len() - 1).skip(1) {
                    let (a, b) = (p.eval_segment(i - 1, at), p.eval_segment(i, at));
                    for (u, v) in [(a.v, b.v), (a.d, b.d), (a.dd, b.dd)] {
                        assert!((u - v).abs() < 1e-8, "{name} at {at}: {u} vs {v}");
                    }
                }
                for t in [0.0, te] {
                    let j = p.eval(t);
                    assert!(
                        j.d.abs() < 1e-9 && j.dd.abs() < 1e-9,
                        "{name}: not at rest at {t}"
                    );
                }
            }
        }
    }

    #[test]
    fn touching_corners_stay_put_and_the_feet_land_on_their_footsteps() {
        let (model, lateral, hip, sway) = fig8();
        let f = model.robot.foot;
        let eps = model.sampling.contact_tolerance;
        let half = 0.5 * lateral.foot_width;
        for (name, specs) in targets() {
            let walk = walk_of(&model, &lateral, &specs, &hip, &sway);
            let mut worst = 0.0f64;
            for k in 0..2 {
                let mut held: std::collections::HashMap<(bool, bool), [f64; 3]> =
                    Default::default();
                let n = (walk.duration() / 1e-3) as usize;
                for m in 0..=n {
                    let p = walk.foot(k, m as f64 * 1e-3, Side::Right);
                    let touching = crate::motion::contact::contact_points(&f, eps, &p.state, None);
                    held.retain(|key, _| touching.iter().any(|q| (*q == Point::Toe) == key.0));
                    for q in touching {
                        for side in [false, true] {
                            let w = if side { half } else { -half };
                            let c = (p.ankle + p.frame.x.scale(q.along(&f)) + p.frame.y.scale(w)
                                - p.frame.z.scale(f.ankle_height))
                            .value();
                            let first = *held.entry((q == Point::Toe, side)).or_insert(c);
                            let d = ((c[0] - first[0]).powi(2) + (c[1] - first[1]).powi(2)).sqrt();
                            worst = worst.max(d);
                        }
                    }
                }
            }
            assert!(worst < 1e-4, "{name}: a touching corner slides {worst} m");
            let plan = walk.plan();
            for (i, s) in plan.footsteps().iter().enumerate().skip(2) {
                let k = usize::from(s.side == Leg::Right);
                let t = plan.time(i) + plan.gait(i).double_support + 1e-6;
                let p = walk.foot(k, t.min(walk.duration()), Side::Right);
                let a = p.ankle.value();
                let y = p.frame.y.value();
                assert!(
                    (a[0] - s.x).abs() < 1e-12
                        && (a[1] - s.y).abs() < 1e-12
                        && (a[2] - s.z - f.ankle_height).abs() < 1e-12,
                    "{name} {i}"
                );
                assert!(
                    ((-y[0]).atan2(y[1]) - wrap(s.yaw)).abs() < 1e-12,
                    "{name} {i}"
                );
            }
        }
    }

    #[test]
    fn overlapping_soles_swings_through_a_foot_and_sharp_turns_are_refused() {
        let (model, lateral, _, _) = fig8();
        let field = |specs: &[FootstepSpec]| {
            let plan = Footsteps::new(&model, specs).unwrap();
            match FootstepWalk::feet(&model, &lateral, plan) {
                Err(crate::model::error::Error::InvalidField { field, .. }) => field,
                other => panic!("{:?}", other.map(|_| ())),
            }
        };
        let base = Footsteps::of_steps(2, 0.5, 0.2);
        let mut s = base.clone();
        s[1].y = 0.02;
        assert_eq!(field(&s), "footsteps[1]");
        // The right foot steps across to the left of the standing left foot.
        let mut s = base.clone();
        s[3].y = 0.3;
        assert_eq!(field(&s), "footsteps[3]");
        let mut s = base.clone();
        s[4].yaw = 1.7;
        assert_eq!(field(&s), "footsteps[4].yaw");
        // Onto a 0.3 m patch with no lift: the toe dips below its top.
        let mut s = stairs();
        for (i, z) in [0.0, 0.0, 0.3, 0.3, 0.3, 0.3, 0.3].into_iter().enumerate() {
            s[i].z = z;
        }
        s[2].gait.apex_lift = Some(0.0);
        assert_eq!(field(&s), "footsteps[2]");
        // The same walk with a lift clears it.
        s[2].gait.apex_lift = Some(0.05);
        let plan = Footsteps::new(&model, &s).unwrap();
        assert!(FootstepWalk::feet(&model, &lateral, plan).is_ok());
    }

    #[test]
    fn a_swing_that_only_grazes_a_patch_is_warned_with_its_time() {
        let (model, lateral, hip, sway) = fig8();
        let stage = SpatialStage::new(&model, &lateral).unwrap();
        let mut s = stairs();
        for (i, z) in [0.0, 0.0, 0.16, 0.16, 0.16, 0.16, 0.16]
            .into_iter()
            .enumerate()
        {
            s[i].z = z;
        }
        // The lowest lift the climb accepts, to 1e-7 m: its swing grazes.
        let accepted = |lift: f64| {
            let mut s = s.clone();
            s[2].gait.apex_lift = Some(lift);
            let plan = Footsteps::new(&model, &s).unwrap();
            FootstepWalk::feet(&model, &lateral, plan).is_ok()
        };
        let (mut lo, mut hi) = (0.0, 0.05);
        assert!(!accepted(lo) && accepted(hi));
        while hi - lo > 1e-7 {
            let mid = 0.5 * (lo + hi);
            if accepted(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        s[2].gait.apex_lift = Some(hi);
        let walk = walk_of(&model, &lateral, &s, &hip, &sway);
        let start = walk.evaluate(&stage, false).unwrap().margin.start;
        let graze = start
            .warnings
            .iter()
            .find(|w| w.code == "terrain_graze")
            .expect("a graze warning");
        let gap = start.terrain_clearance.unwrap();
        assert!((-1e-9..1e-6).contains(&gap), "{gap}");
        assert_eq!(graze.height, Some(gap));
        let t = graze.time.unwrap();
        let p = walk.plan();
        assert!(
            t > p.time(1) + p.gait(2).double_support && t < p.time(2),
            "{t}"
        );
    }

    #[test]
    fn a_walk_raised_on_every_footstep_is_the_level_walk_lifted() {
        let (model, lateral, hip, sway) = fig8();
        let stage = SpatialStage::new(&model, &lateral).unwrap();
        let level = along(
            &[
                (0.3, 0.0, StepGait::default()),
                (0.3, 0.2, StepGait::default()),
                (0.3, 0.4, StepGait::default()),
                (0.0, 0.4, StepGait::default()),
            ],
            0.2,
        );
        let mut raised = level.clone();
        for s in &mut raised {
            s.z = 0.1;
        }
        let [a, b] = [&level, &raised].map(|specs| {
            walk_of(&model, &lateral, specs, &hip, &sway)
                .evaluate(&stage, true)
                .unwrap()
        });
        let (sa, sb) = (a.series.unwrap(), b.series.unwrap());
        assert_eq!(sa.t, sb.t);
        let close = |u: &[f64], v: &[f64], shift: f64| {
            u.iter().zip(v).all(|(x, y)| (x + shift - y).abs() < 1e-9)
        };
        assert!(close(&sa.margin, &sb.margin, 0.0));
        assert!(close(&sa.zmp_x, &sb.zmp_x, 0.0) && close(&sa.zmp_y, &sb.zmp_y, 0.0));
        assert!(close(&sa.hip_z, &sb.hip_z, 0.1) && close(&sa.left.z, &sb.left.z, 0.1));
        assert!(sb.zmp_z.iter().all(|&z| z == 0.1) && sa.zmp_z.iter().all(|&z| z == 0.0));
        assert!((a.margin.whole.min - b.margin.whole.min).abs() < 1e-9);
    }

    /// The swing clearances a walk keeps are each stride's own, also where
    /// strides share a gait and where neighbours differ, and the report's
    /// whole-walk clearance is their smallest.
    #[test]
    fn the_kept_swing_clearances_are_each_strides() {
        let (model, lateral, hip, sway) = fig8();
        let stage = SpatialStage::new(&model, &lateral).unwrap();
        let low = |lift: f64| StepGait {
            apex_lift: Some(lift),
            toe_off_angle: Some(-0.2),
            heel_strike_angle: Some(0.2),
            ..StepGait::default()
        };
        let steps = [0.01, 0.03, 0.01, 0.03, 0.01].map(|l| (0.3, 0.0, low(l)));
        let walk = walk_of(&model, &lateral, &along(&steps, 0.2), &hip, &sway);
        let f = &model.robot.foot;
        let direct: Vec<Option<f64>> = walk
            .strides
            .iter()
            .map(|s| stride_clearance(s.as_ref()?, f))
            .collect();
        assert_eq!(walk.swing_clearances(), direct);
        let lowest = direct.iter().flatten().copied().reduce(f64::min);
        assert!(lowest.is_some(), "the low swings have interior minima");
        let report = walk.evaluate(&stage, false).unwrap();
        assert_eq!(report.margin.whole.swing_clearance, lowest);
    }

    /// A linearisation's distance and extent gaps are the score's, bit for
    /// bit, on one height and on two (the projected polygon), and a hip no
    /// leg reaches fails both with the same error: the optimiser scores
    /// its points from their linearisations, and a replan reports them.
    #[test]
    fn the_linearisations_distance_and_gaps_are_the_scores() {
        let (model, lateral, hip, sway) = fig8();
        let stage = SpatialStage::new(&model, &lateral).unwrap();
        let level = along(&[(0.3, 0.0, StepGait::default()); 4], 0.2);
        // The stairs stand on two heights at some samples (the next test
        // counts them).
        for specs in [level, stairs()] {
            let walk = walk_of(&model, &lateral, &specs, &hip, &sway);
            for (_, inst) in walk.spatial_instants() {
                let [x, y] = walk.hip(inst.t);
                for dx in [0.0, 0.02, -0.03] {
                    let x = Jet { v: x.v + dx, ..x };
                    let lin = stage.linearise_at(&inst, x, y).unwrap();
                    let score = stage.score(&inst, x, y).unwrap();
                    assert_eq!(lin.d.to_bits(), score.d.to_bits(), "t {}", inst.t);
                    let bits = |g: [f64; 2]| g.map(f64::to_bits);
                    assert_eq!(bits(lin.extent_gaps), bits(score.gaps), "t {}", inst.t);
                }
                let far = Jet { v: x.v + 1.0, ..x };
                let a = stage
                    .linearise_at(&inst, far, y)
                    .err()
                    .map(|e| e.to_string());
                let b = stage.score(&inst, far, y).err().map(|e| e.to_string());
                assert!(a.is_some() && a == b, "t {}: {a:?} vs {b:?}", inst.t);
            }
        }
    }

    #[test]
    fn on_two_patches_the_margin_is_the_zmps_distance_to_the_projected_soles() {
        // Independently of the reference plane: the ZMP on z = 0 and every
        // touching corner moved along the ground force by its own height.
        let (model, lateral, hip, sway) = fig8();
        let stage = SpatialStage::new(&model, &lateral).unwrap();
        let walk = walk_of(&model, &lateral, &stairs(), &hip, &sway);
        let report = walk.evaluate(&stage, true).unwrap();
        let series = report.series.unwrap();
        let f = &model.robot.foot;
        let eps = model.sampling.contact_tolerance;
        let mut two_heights = 0;
        for (k, &(t, side)) in walk.sample_times().iter().enumerate() {
            let s = walk.sample(t, side).unwrap();
            let turn = s.body.turn.as_ref().unwrap();
            let (force, moment) = s.body.ground_wrench(&model, &lateral);
            let r = [force[0] / force[2], force[1] / force[2]];
            // The ZMP on z = 0 from the wrench about the origin.
            let zmp0 = [-moment[1] / force[2], moment[0] / force[2]];
            let mut corners = Vec::new();
            for p in &turn.feet {
                for c in p.touching_corners(f, eps, lateral.foot_width, None) {
                    corners.push([c[0] - r[0] * p.patch, c[1] - r[1] * p.patch]);
                }
            }
            let heights: Vec<f64> = turn
                .feet
                .iter()
                .filter(|p| {
                    !p.touching_corners(f, eps, lateral.foot_width, None)
                        .is_empty()
                })
                .map(|p| p.patch)
                .collect();
            if heights.windows(2).any(|w| w[0] != w[1]) {
                two_heights += 1;
            }
            let d = crate::motion::polygon::Polygon::hull(&corners).signed_distance(zmp0);
            assert!(
                (d - series.margin[k]).abs() < 1e-9,
                "t = {t}: {d} vs {}",
                series.margin[k]
            );
            let h = series.zmp_z[k];
            assert!(
                (zmp0[0] + r[0] * h - series.zmp_x[k]).abs() < 1e-9,
                "t = {t}"
            );
        }
        assert!(two_heights > 50, "{two_heights} samples on two patches");
        let lift = |t: f64| walk.hip_lift(t).v;
        let plan = walk.plan();
        for i in 2..=plan.last() {
            let z = |j: usize| plan.footsteps()[j].z;
            assert!((lift(plan.time(i)) - 0.5 * (z(i) + z(i - 1))).abs() < 1e-12);
        }
    }
}

#[cfg(test)]
mod figures {
    use super::tests_support::*;

    #[test]
    #[ignore = "prints the footstep targets' figures"]
    fn print_targets() {
        let only: Option<usize> = std::env::var("GP_ONLY").ok().and_then(|v| v.parse().ok());
        for (k, (name, specs)) in targets().into_iter().enumerate() {
            if only.is_some_and(|o| o != k) {
                continue;
            }
            let (model, lateral, hip, sway) = fig8();
            let stage = SpatialStage::new(&model, &lateral).unwrap();
            let walk = walk_of(&model, &lateral, &specs, &hip, &sway);
            let e = walk.evaluate(&stage, false).unwrap();
            let t0 = std::time::Instant::now();
            let (best, status) = crate::plan::optimise::optimise_footstep_walk(
                &stage,
                walk,
                &crate::plan::optimise::Options::default(),
                &|| false,
            )
            .unwrap();
            let dt = t0.elapsed();
            let o = best.evaluate(&stage, false).unwrap();
            println!(
                "{name}: evaluate whole {:.2} mm (start {:.2}, end {:.2}); optimise whole {:.2} mm (start {:.2}, steady {:.2}, end {:.2}) {status:?} in {dt:?}",
                e.margin.whole.min * 1e3,
                e.margin.start.min * 1e3,
                e.margin.end.min * 1e3,
                o.margin.whole.min * 1e3,
                o.margin.start.min * 1e3,
                o.margin.steady.min * 1e3,
                o.margin.end.min * 1e3,
            );
        }
    }
}

//! Foot trajectories (docs/model.md §4): one stride of the swing foot as three
//! clamped cubic splines `θ_a`, `x_a`, `z_a` through the heel/toe knots, with
//! the foot at rest before and after it.
//!
//! Times here are *stride-local*: `τ = 0` is the start of the step in which
//! the foot is the rear foot, so the stride runs over `[T_h, T_c + T_d]` and
//! carries the ankle from `x = 0` to `x = 2·D_s`. The rear (left) foot of
//! step `k = 0` is at `τ = t`; the front (right) foot is at `τ = t + T_c`,
//! shifted back by `D_s` (docs/model.md §3).

use crate::model::jet::{Jet, Jet2};
use crate::model::spline::Spline;
use crate::model::terrain::{Ground, Terrain};
use crate::model::{Foot, FootModel, Gait, Robot, StrideEnds};

/// Times within 1e-9 s of a knot count as that knot (docs/model.md §7).
pub const KNOT_TOLERANCE: f64 = 1e-9;

/// Which side of a phase boundary an instant belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The limit from the left (the earlier phase).
    Left,
    /// The limit from the right, or an instant strictly inside a phase.
    Right,
}

/// What a foot is doing (docs/model.md §7's contact rules depend on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FootPhase {
    /// Flat at the stride's start, before heel-off.
    RestBefore,
    /// Rolling on the toe from flat to `q_b`.
    ToeOff,
    /// In the air.
    Swing,
    /// Rolling on the heel from `q_f` to flat.
    HeelStrike,
    /// Flat at the stride's end.
    RestAfter,
}

/// Ankle position and foot angle as jets, and the phase they belong to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootState {
    pub ankle: Jet2,
    pub angle: Jet,
    pub phase: FootPhase,
}

impl FootState {
    /// Sole direction `u` and sole normal `n` (docs/model.md §2) as jets.
    #[inline]
    fn frame(&self) -> (Jet, Jet) {
        self.angle.sin_cos()
    }

    /// Heel point: ankle − `l_an`·n − `l_ab`·u.
    #[inline]
    pub fn heel(&self, f: &Foot) -> Jet2 {
        self.sole_point(f, -f.heel_length)
    }

    /// Toe point: ankle − `l_an`·n + `l_af`·u.
    #[inline]
    pub fn toe(&self, f: &Foot) -> Jet2 {
        self.sole_point(f, f.toe_length)
    }

    /// Point of the sole at signed distance `along` from below the ankle.
    #[inline]
    pub fn sole_point(&self, f: &Foot, along: f64) -> Jet2 {
        self.sole_point_in(self.frame(), f, along)
    }

    /// Heel and toe, sharing one `sin_cos`.
    #[inline]
    pub fn heel_and_toe(&self, f: &Foot) -> (Jet2, Jet2) {
        let frame = self.frame();
        (
            self.sole_point_in(frame, f, -f.heel_length),
            self.sole_point_in(frame, f, f.toe_length),
        )
    }

    #[inline]
    fn sole_point_in(&self, (s, c): (Jet, Jet), f: &Foot, along: f64) -> Jet2 {
        // n = (−sin, cos), u = (cos, sin)
        Jet2::new(
            self.ankle.x + s * f.ankle_height + c * along,
            self.ankle.z - c * f.ankle_height + s * along,
        )
    }

    /// The foot's centre of mass (docs/model.md §2).
    #[inline]
    pub fn com(&self, f: &Foot) -> Jet2 {
        let (s, c) = self.frame();
        let below = f.com_below * f.ankle_height;
        let along = -f.heel_length + f.com_along * (f.heel_length + f.toe_length);
        Jet2::new(
            self.ankle.x + s * below + c * along,
            self.ankle.z - c * below + s * along,
        )
    }
}

/// One stride of a foot: immutable, built once per gait.
#[derive(Debug, Clone, PartialEq)]
pub struct FootTrajectory {
    model: FootModel,
    angle: Spline,
    /// Ankle splines: over the whole stride for the spline model, over the
    /// swing `[T_d, T_c]` for the rolling model.
    x: Spline,
    z: Spline,
    /// Phase boundaries in stride time: `[T_h, T_d, T_c, T_c + T_d]`.
    bounds: [f64; 4],
    foot: Foot,
    /// The terrain (docs/model.md §10); level ground in §4.
    ground: Ground,
    /// Resting ankle at the stride's start and end: `P_0 + l_an n(σ)`,
    /// `P_2 + l_an n(σ)`.
    rest: [(f64, f64); 2],
    /// Toe x during toe-off and heel x during heel strike (on the ground).
    pivots: (f64, f64),
    /// Index of the foothold the stride lands on: 2 for a stride of §4,
    /// 1 for a walk's half stride.
    landing: f64,
    /// The same pivots with their heights `(x, z)`.
    pivot_points: [(f64, f64); 2],
}

/// Ankle `(x, z)` of a foot rotated by `angle` about its toe at `toe_x` on
/// the ground (docs/model.md §4, toe-off pivot).
pub fn toe_pivot_ankle(f: &Foot, toe_x: f64, angle: f64) -> (f64, f64) {
    let a = pivot_ankle(f, toe_x, f.toe_length, Jet::constant(angle));
    (a.x.v, a.z.v)
}

/// Ankle `(x, z)` of a foot rotated by `angle` about its heel at `heel_x` on
/// the ground (docs/model.md §4, heel-strike pivot).
pub fn heel_pivot_ankle(f: &Foot, heel_x: f64, angle: f64) -> (f64, f64) {
    let a = pivot_ankle(f, heel_x, -f.heel_length, Jet::constant(angle));
    (a.x.v, a.z.v)
}

/// The ankle of a rigid foot at angle `θ` whose sole point at signed
/// distance `along` (toe `+l_af`, heel `−l_ab`) rests on the ground at
/// `pivot_x`: ankle = pivot + `l_an`·n − along·u, as jets.
#[inline]
fn pivot_ankle(f: &Foot, pivot_x: f64, along: f64, angle: Jet) -> Jet2 {
    let (s, c) = angle.sin_cos();
    Jet2::new(
        Jet::constant(pivot_x) - s * f.ankle_height - c * along,
        c * f.ankle_height - s * along,
    )
}

/// [`pivot_ankle`] about a pivot at `(x, z)` (docs/model.md §10's toe and
/// heel pivots on a terrain); the level one when `z = 0`.
#[inline]
fn pivot_ankle_at(f: &Foot, pivot: (f64, f64), along: f64, angle: Jet) -> Jet2 {
    let mut a = pivot_ankle(f, pivot.0, along, angle);
    if pivot.1 != 0.0 {
        a.z = a.z + Jet::constant(pivot.1);
    }
    a
}

impl FootTrajectory {
    /// The knots of docs/model.md §4 for `k = 0`, with the gait's foot model and
    /// stride ends (docs/feet.md).
    pub fn new(robot: &Robot, gait: &Gait) -> FootTrajectory {
        FootTrajectory::on(robot, gait, &Ground::level(gait.step_length))
    }

    /// The knots of docs/model.md §10 on `ground`, stride from `P_0` to
    /// `P_2` (§4's when the ground is level): angles relative to the ground,
    /// ankles over the footholds along the ground normal, the apex above
    /// the ground under it.
    pub fn on(robot: &Robot, gait: &Gait, ground: &Ground) -> FootTrajectory {
        FootTrajectory::landing_on(robot, gait, ground, 2.0)
    }

    /// A stride from `P_0` to `P_landing` on `ground` (`landing` 2: the
    /// stride of [`Self::on`]; 1: a walk's half stride, docs/walk.md), the
    /// apex on stairs above the higher of the treads of `P_0` and `P_1`.
    pub fn landing_on(robot: &Robot, gait: &Gait, ground: &Ground, landing: f64) -> FootTrajectory {
        let apex_base = ground.apex_base(gait.apex_x);
        FootTrajectory::stride(robot, gait, ground, landing, apex_base)
    }

    /// A footstep walk's stride (docs/model.md §12, *Raised patches*): from
    /// the sole point `(0, 0)` to `(2D_s, rise)`, rolling about the toe on
    /// the first patch and the heel on the second, the apex above the
    /// higher of the two. On stairs of half that rise per step, whose
    /// risers it does not use; level ground when `rise = 0`.
    pub fn between(robot: &Robot, gait: &Gait, rise: f64) -> FootTrajectory {
        let d_s = gait.step_length;
        let ground = Terrain::Stairs {
            rise: 0.5 * rise,
            riser_offset: 0.5 * d_s,
        }
        .ground(d_s);
        FootTrajectory::stride(robot, gait, &ground, 2.0, rise.max(0.0))
    }

    fn stride(
        robot: &Robot,
        gait: &Gait,
        ground: &Ground,
        landing: f64,
        apex_base: f64,
    ) -> FootTrajectory {
        let f = robot.foot;
        let g = gait;
        let (th, td, to, tc) = (
            g.heel_off_delay,
            g.double_support,
            g.apex_time,
            g.step_period,
        );
        let end = tc + td;
        let sigma = ground.angle;
        let (start, finish) = (ground.foothold(0.0), ground.foothold(landing));
        let l_an = f.ankle_height;
        // Ankle over a foothold along n(σ); level: (x, l_an).
        let over = |p: (f64, f64)| (p.0 - l_an * ground.sin, p.1 + l_an * ground.cos);
        let rest = [over(start), over(finish)];
        // Toe T_0 = P_0 + l_af u(σ), heel B = P_2 − l_ab u(σ).
        let pivot_points = [
            (
                start.0 + f.toe_length * ground.cos,
                start.1 + f.toe_length * ground.sin,
            ),
            (
                finish.0 - f.heel_length * ground.cos,
                finish.1 - f.heel_length * ground.sin,
            ),
        ];
        let pivots = (pivot_points[0].0, pivot_points[1].0);
        // Clamped (the paper) or at rest: zero slope, and zero curvature too.
        let spline = |t: &[f64], v: &[f64]| match g.stride_ends {
            StrideEnds::Clamped => Spline::clamped(t, v, 0.0, 0.0),
            StrideEnds::Rest => Spline::clamped_c2(t, v, (0.0, 0.0), 0.0, 0.0),
        };
        let angle = spline(
            &[th, td, tc, end],
            &[
                sigma,
                sigma + g.toe_off_angle,
                sigma + g.heel_strike_angle,
                sigma,
            ],
        );
        let toe_pose = |a: Jet| pivot_ankle_at(&f, pivot_points[0], f.toe_length, a);
        let heel_pose = |a: Jet| pivot_ankle_at(&f, pivot_points[1], -f.heel_length, a);
        let apex_z = l_an + g.apex_lift + apex_base;
        let (x, z) = match g.foot_model {
            FootModel::Spline => {
                let b = toe_pose(Jet::constant(sigma + g.toe_off_angle));
                let e = heel_pose(Jet::constant(sigma + g.heel_strike_angle));
                let times = [th, td, to, tc, end];
                (
                    spline(&times, &[rest[0].0, b.x.v, g.apex_x, e.x.v, rest[1].0]),
                    spline(&times, &[rest[0].1, b.z.v, apex_z, e.z.v, rest[1].1]),
                )
            }
            FootModel::Rolling => {
                // The swing joins both rolls in value, slope and curvature.
                let off = toe_pose(angle.eval(td));
                let on = heel_pose(angle.eval(tc));
                let times = [td, to, tc];
                let join = |a: Jet, apex: f64, b: Jet| {
                    Spline::clamped_c2(&times, &[a.v, apex, b.v], (a.d, b.d), a.dd, b.dd)
                };
                (join(off.x, g.apex_x, on.x), join(off.z, apex_z, on.z))
            }
        };
        FootTrajectory {
            model: g.foot_model,
            angle,
            x,
            z,
            bounds: [th, td, tc, end],
            foot: f,
            ground: *ground,
            rest,
            pivots,
            pivot_points,
            landing,
        }
    }

    /// The terrain this stride is on.
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// The foothold a foot in `phase` stands on: `P_0` before the swing,
    /// `P_2` after it (`P_1` for a half stride) (stride coordinates).
    pub fn foothold(&self, phase: FootPhase) -> (f64, f64) {
        match phase {
            FootPhase::RestBefore | FootPhase::ToeOff => self.ground.foothold(0.0),
            _ => self.ground.foothold(self.landing),
        }
    }

    /// Height of the sole point at `along` of a state of this stride above
    /// its foothold's ground line, along `n(σ)` (docs/model.md §10); the
    /// point's `z` on level ground.
    #[inline]
    pub fn sole_height(&self, s: &FootState, along: f64) -> f64 {
        let p = s.sole_point(&self.foot, along);
        if self.ground.is_level() {
            p.z.v
        } else {
            self.ground.height((p.x.v, p.z.v), self.foothold(s.phase))
        }
    }

    /// The toe-off and heel-strike pivots `(x, z)` on the ground.
    pub fn pivot_points(&self) -> [(f64, f64); 2] {
        self.pivot_points
    }

    /// Phase boundaries in stride time: `[T_h, T_d, T_c, T_c + T_d]`.
    pub fn bounds(&self) -> [f64; 4] {
        self.bounds
    }

    /// Where the pivot rests: toe x in toe-off, heel x in heel strike.
    pub fn pivots(&self) -> (f64, f64) {
        self.pivots
    }

    /// The phase at stride time `tau`, on the given side of a boundary.
    pub fn phase(&self, tau: f64, side: Side) -> FootPhase {
        let passed = match side {
            Side::Right => self
                .bounds
                .iter()
                .filter(|&&b| b <= tau + KNOT_TOLERANCE)
                .count(),
            Side::Left => self
                .bounds
                .iter()
                .filter(|&&b| b < tau - KNOT_TOLERANCE)
                .count(),
        };
        match passed {
            0 => FootPhase::RestBefore,
            1 => FootPhase::ToeOff,
            2 => FootPhase::Swing,
            3 => FootPhase::HeelStrike,
            _ => FootPhase::RestAfter,
        }
    }

    /// The moving foot's state at `tau` as the given phase computes it (on
    /// the stride; used as its one-sided limits at the phase ends).
    #[inline]
    pub fn spline_state(&self, tau: f64, phase: FootPhase) -> FootState {
        let angle = self.angle.eval(tau);
        let ankle = match (self.model, phase) {
            (FootModel::Rolling, FootPhase::ToeOff) => pivot_ankle_at(
                &self.foot,
                self.pivot_points[0],
                self.foot.toe_length,
                angle,
            ),
            (FootModel::Rolling, FootPhase::HeelStrike) => pivot_ankle_at(
                &self.foot,
                self.pivot_points[1],
                -self.foot.heel_length,
                angle,
            ),
            _ => Jet2::new(self.x.eval(tau), self.z.eval(tau)),
        };
        FootState {
            ankle,
            angle,
            phase,
        }
    }

    /// The foot's state at stride time `tau` on `side` of any boundary.
    pub fn state(&self, tau: f64, side: Side) -> FootState {
        let phase = self.phase(tau, side);
        let rest = |(x, z): (f64, f64)| FootState {
            ankle: Jet2::new(Jet::constant(x), Jet::constant(z)),
            angle: Jet::constant(self.ground.angle),
            phase,
        };
        match phase {
            FootPhase::RestBefore => rest(self.rest[0]),
            FootPhase::RestAfter => rest(self.rest[1]),
            _ => self.spline_state(tau, phase),
        }
    }

    /// Lipschitz bounds over stride times `[a, b]` (inside one `phase`) for
    /// a sole point at signed distance `along` from below the ankle:
    /// `(max |ḣ|, max |ḧ|)` of its height `h = z_a − l_an cos θ + along·sin θ`.
    pub fn height_bounds(&self, along: f64, a: f64, b: f64, phase: FootPhase) -> (f64, f64) {
        let (q1, q2) = self.angle.derivative_bounds(a, b);
        let pivot = match (self.model, phase) {
            (FootModel::Rolling, FootPhase::ToeOff) => Some(self.foot.toe_length),
            (FootModel::Rolling, FootPhase::HeelStrike) => Some(-self.foot.heel_length),
            _ => None,
        };
        match pivot {
            // On a rigid roll h = (along − pivot)·sin(θ − σ).
            Some(p) => {
                let k = (along - p).abs();
                (k * q1, k * (q2 + q1 * q1))
            }
            // h = (ankle − P)·n(σ) − l_an cos(θ − σ) + along·sin(θ − σ).
            None => {
                let (z1, z2) = self.z.derivative_bounds(a, b);
                let r = self.foot.ankle_height.hypot(along);
                let (mut b1, mut b2) = (z1 + r * q1, z2 + r * (q2 + q1 * q1));
                if self.ground.is_tilted() {
                    let (x1, x2) = self.x.derivative_bounds(a, b);
                    let (s, c) = (self.ground.sin.abs(), self.ground.cos);
                    b1 = z1 * c + x1 * s + r * q1;
                    b2 = z2 * c + x2 * s + r * (q2 + q1 * q1);
                }
                (b1, b2)
            }
        }
    }

    /// Bounds over swing times `[a, b]` for the sole point at signed
    /// distance `along` from below the ankle: `((max |ẋ|, max |ẍ|), (max |ż|,
    /// max |z̈|))`, from the ankle splines and `|d/dt (n, u)| ≤ |θ̇|`.
    pub fn swing_point_bounds(&self, along: f64, a: f64, b: f64) -> [(f64, f64); 2] {
        let (q1, q2) = self.angle.derivative_bounds(a, b);
        let r = self.foot.ankle_height.hypot(along);
        let (x1, x2) = self.x.derivative_bounds(a, b);
        let (z1, z2) = self.z.derivative_bounds(a, b);
        let turn = (r * q1, r * (q2 + q1 * q1));
        [(x1 + turn.0, x2 + turn.1), (z1 + turn.0, z2 + turn.1)]
    }

    /// Jumps in `(ẍ_a, z̈_a, θ̈_a)` at the stride's start and end (the foot
    /// rests on the other side): non-zero for clamped ends, zero for rest.
    pub fn acceleration_jumps(&self) -> [[f64; 3]; 2] {
        let at = |t: f64, phase| {
            let s = self.spline_state(t, phase);
            [s.ankle.x.dd, s.ankle.z.dd, s.angle.dd]
        };
        [
            at(self.bounds[0], FootPhase::ToeOff),
            at(self.bounds[3], FootPhase::HeelStrike),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knots_and_pivot_poses() {
        let r = Robot::default();
        let g = Gait::default();
        let ft = FootTrajectory::new(&r, &g);
        let f = &r.foot;
        // Toe-off pose: the toe is on the ground at l_af.
        let s = ft.state(g.double_support, Side::Left);
        assert!((s.angle.v - g.toe_off_angle).abs() < 1e-12);
        let toe = s.toe(f);
        assert!((toe.x.v - f.toe_length).abs() < 1e-12 && toe.z.v.abs() < 1e-12);
        // docs/model.md's closed form of the toe-off ankle.
        let q = g.toe_off_angle;
        let xa = f.toe_length * (1.0 - q.cos()) - f.ankle_height * q.sin();
        let za = f.ankle_height * q.cos() - f.toe_length * q.sin();
        assert!((s.ankle.x.v - xa).abs() < 1e-12 && (s.ankle.z.v - za).abs() < 1e-12);
        // Heel strike: heel on the ground at 2 D_s − l_ab.
        let s = ft.state(g.step_period, Side::Left);
        let heel = s.heel(f);
        assert!((heel.x.v - (2.0 * g.step_length - f.heel_length)).abs() < 1e-12);
        assert!(heel.z.v.abs() < 1e-12);
        let q = g.heel_strike_angle;
        let xa = 2.0 * g.step_length - f.heel_length * (1.0 - q.cos()) - f.ankle_height * q.sin();
        assert!((s.ankle.x.v - xa).abs() < 1e-12);
        // Apex.
        let s = ft.state(g.apex_time, Side::Right);
        assert!((s.ankle.x.v - g.apex_x).abs() < 1e-12);
        assert!((s.ankle.z.v - (f.ankle_height + g.apex_lift)).abs() < 1e-12);
        // Ends: flat at rest, zero slope on the spline side.
        let s = ft.state(0.0, Side::Right);
        assert_eq!(s.phase, FootPhase::ToeOff);
        assert!(s.ankle.x.v.abs() < 1e-12 && s.ankle.x.d.abs() < 1e-12);
        let end = g.step_period + g.double_support;
        let s = ft.state(end, Side::Left);
        assert_eq!(s.phase, FootPhase::HeelStrike);
        assert!((s.ankle.x.v - 1.0).abs() < 1e-12 && s.angle.d.abs() < 1e-12);
        assert_eq!(ft.state(end, Side::Right).phase, FootPhase::RestAfter);
    }

    #[test]
    fn phases_follow_the_boundaries() {
        let g = Gait {
            heel_off_delay: 0.05,
            ..Gait::default()
        };
        let ft = FootTrajectory::new(&Robot::default(), &g);
        assert_eq!(ft.phase(0.0, Side::Right), FootPhase::RestBefore);
        assert_eq!(ft.phase(0.05, Side::Left), FootPhase::RestBefore);
        assert_eq!(ft.phase(0.05, Side::Right), FootPhase::ToeOff);
        assert_eq!(ft.phase(0.18, Side::Left), FootPhase::ToeOff);
        assert_eq!(ft.phase(0.18, Side::Right), FootPhase::Swing);
        assert_eq!(ft.phase(0.5, Side::Left), FootPhase::Swing);
        assert_eq!(ft.phase(0.9, Side::Right), FootPhase::HeelStrike);
        assert_eq!(ft.phase(1.2, Side::Right), FootPhase::RestAfter);
    }
}

//! Foot trajectories (MODEL.md §4): one stride of the swing foot as three
//! clamped cubic splines `θ_a`, `x_a`, `z_a` through the heel/toe knots, with
//! the foot at rest before and after it.
//!
//! Times here are *stride-local*: `τ = 0` is the start of the step in which
//! the foot is the rear foot, so the stride runs over `[T_h, T_c + T_d]` and
//! carries the ankle from `x = 0` to `x = 2·D_s`. The rear (left) foot of
//! step `k = 0` is at `τ = t`; the front (right) foot is at `τ = t + T_c`,
//! shifted back by `D_s` (MODEL.md §3).

use crate::jet::{Jet, Jet2};
use crate::model::{Foot, Gait, Robot};
use crate::spline::Spline;

/// Times within 1e-9 s of a knot count as that knot (MODEL.md §7).
pub const KNOT_TOLERANCE: f64 = 1e-9;

/// Which side of a phase boundary an instant belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The limit from the left (the earlier phase).
    Left,
    /// The limit from the right, or an instant strictly inside a phase.
    Right,
}

/// What a foot is doing (MODEL.md §7's contact rules depend on it).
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
    /// Sole direction `u` and sole normal `n` (MODEL.md §2) as jets.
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
        let (s, c) = self.frame();
        // n = (−sin, cos), u = (cos, sin)
        Jet2::new(
            self.ankle.x + s * f.ankle_height + c * along,
            self.ankle.z - c * f.ankle_height + s * along,
        )
    }

    /// The foot's centre of mass (MODEL.md §2).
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
    angle: Spline,
    x: Spline,
    z: Spline,
    /// Phase boundaries in stride time: `[T_h, T_d, T_c, T_c + T_d]`.
    bounds: [f64; 4],
    /// Ankle height at rest, `l_an`.
    rest_z: f64,
    /// Ankle x at the stride's end, `2·D_s`.
    end_x: f64,
}

/// Ankle `(x, z)` of a foot rotated by `angle` about its toe at `toe_x` on
/// the ground (MODEL.md §4, toe-off pivot).
pub fn toe_pivot_ankle(f: &Foot, toe_x: f64, angle: f64) -> (f64, f64) {
    let (s, c) = angle.sin_cos();
    (
        toe_x - f.toe_length * c - f.ankle_height * s,
        f.ankle_height * c - f.toe_length * s,
    )
}

/// Ankle `(x, z)` of a foot rotated by `angle` about its heel at `heel_x` on
/// the ground (MODEL.md §4, heel-strike pivot).
pub fn heel_pivot_ankle(f: &Foot, heel_x: f64, angle: f64) -> (f64, f64) {
    let (s, c) = angle.sin_cos();
    (
        heel_x + f.heel_length * c - f.ankle_height * s,
        f.ankle_height * c + f.heel_length * s,
    )
}

impl FootTrajectory {
    /// The knots of MODEL.md §4 for `k = 0`.
    pub fn new(robot: &Robot, gait: &Gait) -> FootTrajectory {
        let f = &robot.foot;
        let g = gait;
        let (th, td, to, tc) = (
            g.heel_off_delay,
            g.double_support,
            g.apex_time,
            g.step_period,
        );
        let end = tc + td;
        let stride = 2.0 * g.step_length;
        let (xb, zb) = toe_pivot_ankle(f, f.toe_length, g.toe_off_angle);
        let (xf, zf) = heel_pivot_ankle(f, stride - f.heel_length, g.heel_strike_angle);
        let l_an = f.ankle_height;
        let angle = Spline::clamped(
            &[th, td, tc, end],
            &[0.0, g.toe_off_angle, g.heel_strike_angle, 0.0],
            0.0,
            0.0,
        );
        let times = [th, td, to, tc, end];
        let x = Spline::clamped(&times, &[0.0, xb, g.apex_x, xf, stride], 0.0, 0.0);
        let z = Spline::clamped(&times, &[l_an, zb, l_an + g.apex_lift, zf, l_an], 0.0, 0.0);
        FootTrajectory {
            angle,
            x,
            z,
            bounds: [th, td, tc, end],
            rest_z: l_an,
            end_x: stride,
        }
    }

    /// Phase boundaries in stride time: `[T_h, T_d, T_c, T_c + T_d]`.
    pub fn bounds(&self) -> [f64; 4] {
        self.bounds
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

    /// The splines' state at `tau` (valid on the stride, used as its limits
    /// at the ends).
    #[inline]
    pub fn spline_state(&self, tau: f64, phase: FootPhase) -> FootState {
        FootState {
            ankle: Jet2::new(self.x.eval(tau), self.z.eval(tau)),
            angle: self.angle.eval(tau),
            phase,
        }
    }

    /// The foot's state at stride time `tau` on `side` of any boundary.
    pub fn state(&self, tau: f64, side: Side) -> FootState {
        let phase = self.phase(tau, side);
        let rest = |x: f64| FootState {
            ankle: Jet2::new(Jet::constant(x), Jet::constant(self.rest_z)),
            angle: Jet::constant(0.0),
            phase,
        };
        match phase {
            FootPhase::RestBefore => rest(0.0),
            FootPhase::RestAfter => rest(self.end_x),
            _ => self.spline_state(tau, phase),
        }
    }

    /// Lipschitz bounds over stride times `[a, b]` for a sole point at
    /// signed distance `along` from below the ankle: `(max |ḣ|, max |ḧ|)`
    /// of its height `h = z_a − l_an cos θ + along·sin θ`.
    pub fn height_bounds(&self, f: &Foot, along: f64, a: f64, b: f64) -> (f64, f64) {
        let (z1, z2) = self.z.derivative_bounds(a, b);
        let (q1, q2) = self.angle.derivative_bounds(a, b);
        let r = f.ankle_height.hypot(along);
        (z1 + r * q1, z2 + r * (q2 + q1 * q1))
    }

    /// Jumps in `(ẍ_a, z̈_a, θ̈_a)` at the stride's start and end: the
    /// clamped splines start and stop with non-zero acceleration.
    pub fn acceleration_jumps(&self) -> [[f64; 3]; 2] {
        let at = |t: f64| [self.x.eval(t).dd, self.z.eval(t).dd, self.angle.eval(t).dd];
        [at(self.bounds[0]), at(self.bounds[3])]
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
        // MODEL.md's closed form of the toe-off ankle.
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

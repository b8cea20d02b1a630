//! The lateral hip sway `y_h(t)` of docs/model.md §11.
//!
//! A periodic C² cubic spline of period `2T_c` whose knots at `kT_c + τ_j`
//! take the values `s_k·v_j` (`s_k = −1` for even `k`, when the right foot
//! is the stance foot): the same `2 + 2m` local times as the sagittal
//! family of docs/model.md §9 in every step, mirrored from one step to the
//! next, so that `y_h(t + T_c) = −y_h(t)`.

use crate::model::jet::{Jet, Lanes, LANES};
use crate::model::lateral::LateralKnots;
use crate::model::spline::Spline;
use crate::model::Gait;

#[derive(Debug, Clone, PartialEq)]
pub struct Sway {
    y: Spline,
}

impl Sway {
    /// The two-knot sway: `y_h(kT_c) = s_k·y_s`, `y_h(kT_c + T_d) = s_k·y_e`.
    pub fn two_knot(gait: &Gait, knots: LateralKnots) -> Sway {
        Sway::through(gait, &[0.0, gait.double_support], &[knots.y_s, knots.y_e])
    }

    /// The sway through `v_j` at the step-local times `τ_j` (strictly
    /// increasing in `[0, T_c)`, at least one), as seen from an odd step
    /// (`s_k = +1`); even steps take `−v_j`.
    pub fn through(gait: &Gait, times: &[f64], values: &[f64]) -> Sway {
        let tc = gait.step_period;
        let t: Vec<f64> = times
            .iter()
            .copied()
            .chain(times.iter().map(|t| t + tc))
            .collect();
        let y: Vec<f64> = values
            .iter()
            .map(|v| -v)
            .chain(values.iter().copied())
            .collect();
        Sway {
            y: Spline::periodic(&t, &y, 2.0 * tc),
        }
    }

    /// `y_h` with its velocity and acceleration at time `t` relative to the
    /// start of an even step.
    #[inline]
    pub fn eval(&self, t: f64) -> Jet {
        self.y.eval(t)
    }

    /// [`Self::eval`] at [`LANES`] times at once, bit-identical per lane.
    #[inline(always)]
    pub fn eval_lanes(&self, t: [f64; LANES]) -> Jet<Lanes> {
        self.y.eval_lanes(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn antiperiodic_c2_and_through_its_knots() {
        let g = Gait::default();
        let s = Sway::two_knot(
            &g,
            LateralKnots {
                y_s: -0.02,
                y_e: 0.03,
            },
        );
        let tc = g.step_period;
        assert!((s.eval(0.0).v - 0.02).abs() < 1e-15);
        assert!((s.eval(g.double_support).v + 0.03).abs() < 1e-15);
        assert!((s.eval(tc).v + 0.02).abs() < 1e-15);
        for i in 0..200 {
            let t = i as f64 * 0.0137;
            let (a, b, c) = (s.eval(t), s.eval(t + tc), s.eval(t + 2.0 * tc));
            assert!((a.v + b.v).abs() < 1e-12 && (a.d + b.d).abs() < 1e-12);
            assert!((a.dd + b.dd).abs() < 1e-9);
            assert!((a.v - c.v).abs() < 1e-12 && (a.dd - c.dd).abs() < 1e-9);
        }
        // C² at every knot, the period's end included.
        let e = 1e-9;
        for k in [0.0, g.double_support, tc, tc + g.double_support, 2.0 * tc] {
            let (l, r) = (s.eval(k - e), s.eval(k + e));
            assert!((l.v - r.v).abs() < 1e-9);
            assert!((l.d - r.d).abs() < 1e-7);
            assert!((l.dd - r.dd).abs() < 1e-5, "{k}: {} {}", l.dd, r.dd);
        }
    }
}

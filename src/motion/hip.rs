//! The steady hip trajectory (docs/model.md §5, generalised in §9).
//!
//! `x_h(t) = y(t) + D_s·t/T_c` in step-local time and position (`k = 0`),
//! with `y` a periodic cubic spline of period `T_c`. Then `x_h` is C²,
//! cubic between knots, and advances exactly `D_s` per period.

use crate::model::jet::{Jet, Lanes, Real, LANES};
use crate::model::spline::Spline;
use crate::model::{Gait, HipKnots};

#[derive(Debug, Clone, PartialEq)]
pub struct HipTrajectory {
    y: Spline,
    /// `D_s / T_c` (m/s)
    drift: f64,
}

impl HipTrajectory {
    /// The paper's two-knot hip: `x_h(0) = x_sd`, `x_h(T_d) = x_ed`.
    pub fn two_knot(gait: &Gait, hip: HipKnots) -> HipTrajectory {
        HipTrajectory::through(gait, &[0.0, gait.double_support], &[hip.x_sd, hip.x_ed])
    }

    /// The C² periodic hip through `x_h(t_j) = x_j` (step-local `t_j` in
    /// `[0, T_c)`, strictly increasing, at least two).
    pub fn through(gait: &Gait, times: &[f64], xs: &[f64]) -> HipTrajectory {
        let drift = gait.step_length / gait.step_period;
        let y: Vec<f64> = times.iter().zip(xs).map(|(t, x)| x - drift * t).collect();
        HipTrajectory {
            y: Spline::periodic(times, &y, gait.step_period),
            drift,
        }
    }

    /// The knots' step-local times in `[0, T_c)`.
    pub fn knot_times(&self) -> &[f64] {
        let t = self.y.knots();
        &t[..t.len() - 1]
    }

    /// `x_h` with its velocity and acceleration at step-local time `t`
    /// (any `t`: the periodic part wraps, the drift does not).
    #[inline]
    pub fn eval(&self, t: f64) -> Jet {
        let y = self.y.eval(t);
        Jet::new(y.v + self.drift * t, y.d + self.drift, y.dd)
    }

    /// [`Self::eval`] at [`LANES`] times at once, bit-identical per lane.
    #[inline(always)]
    pub fn eval_lanes(&self, t: [f64; LANES]) -> Jet<Lanes> {
        let y = self.y.eval_lanes(t);
        let drift = Lanes::cst(self.drift);
        Jet::new(y.v + drift * Lanes(t), y.d + drift, y.dd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advances_one_step_per_period_and_hits_its_knots() {
        let g = Gait::default();
        let h = HipTrajectory::two_knot(
            &g,
            HipKnots {
                x_sd: 0.17,
                x_ed: 0.3,
            },
        );
        assert!((h.eval(0.0).v - 0.17).abs() < 1e-12);
        assert!((h.eval(g.double_support).v - 0.3).abs() < 1e-12);
        for i in 0..50 {
            let t = i as f64 * 0.0173;
            let a = h.eval(t);
            let b = h.eval(t + g.step_period);
            assert!((b.v - a.v - g.step_length).abs() < 1e-12);
            assert!((b.d - a.d).abs() < 1e-9 && (b.dd - a.dd).abs() < 1e-9);
        }
    }
}

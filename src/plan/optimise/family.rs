//! The optimiser's hip family (docs/model.md §9): a C² periodic hip through
//! `2 + 2m` knots per period, linear in its knot values `p`.
//!
//! Because the periodic spline is linear in its knot values, `x_h`, `ẋ_h`
//! and `ẍ_h` at every evaluation instant are `B·y + drift` with a fixed basis
//! `B` (one column per knot), built once per gait. So is the acceleration
//! energy `E = ∫ẍ_h² dt = yᵀQy`, `y_k = p_k − D_s·τ_k/T_c`.

use crate::model::spline::Spline;
use crate::model::{Gait, HipKnots};
use crate::motion::hip::HipTrajectory;
use faer::Mat;

#[derive(Debug, Clone)]
pub struct HipFamily {
    gait: Gait,
    /// Knot times `τ_k` in `[0, T_c)`.
    pub times: Vec<f64>,
    /// Index of `x_ed` (the knot at `T_d`) in `p`; `x_sd` is index 0.
    pub ed_index: usize,
    /// `∂(x_h, ẋ_h, ẍ_h)(t_i)/∂p_k` at every instant: rows `i`, columns `k`.
    pub basis: [Mat<f64>; 3],
    /// `Q_kl = ∫ B_k'' B_l'' dt` over one period.
    pub energy: Mat<f64>,
}

impl HipFamily {
    /// The family with `m` extra knots per phase, evaluated at `instants`.
    pub fn new(gait: &Gait, m: usize, instants: &[f64]) -> HipFamily {
        let (td, tc) = (gait.double_support, gait.step_period);
        let mut times = vec![0.0];
        times.extend((1..=m).map(|j| td * j as f64 / (m + 1) as f64));
        times.push(td);
        times.extend((1..=m).map(|j| td + (tc - td) * j as f64 / (m + 1) as f64));
        let n = times.len();
        let unit: Vec<Spline> = (0..n)
            .map(|k| {
                let e: Vec<f64> = (0..n).map(|j| if j == k { 1.0 } else { 0.0 }).collect();
                Spline::periodic(&times, &e, tc)
            })
            .collect();
        let at = |order: usize| {
            Mat::from_fn(instants.len(), n, |i, k| {
                let j = unit[k].eval(instants[i]);
                [j.v, j.d, j.dd][order]
            })
        };
        let basis = [at(0), at(1), at(2)];
        // B'' is linear on each segment: Simpson's rule integrates the
        // product of two of them exactly.
        let mut ends = times.clone();
        ends.push(tc);
        let mut energy = Mat::<f64>::zeros(n, n);
        for w in ends.windows(2) {
            let (a, b) = (w[0], w[1]);
            let h = b - a;
            let pts = [(a, 1.0), (0.5 * (a + b), 4.0), (b, 1.0)];
            for k in 0..n {
                for l in 0..n {
                    let mut s = 0.0;
                    for &(t, wt) in &pts {
                        // Evaluate inside the segment so a knot's own side is used.
                        let t = t.clamp(a + 1e-12 * h, b - 1e-12 * h);
                        s += wt * unit[k].eval(t).dd * unit[l].eval(t).dd;
                    }
                    energy[(k, l)] += s * h / 6.0;
                }
            }
        }
        HipFamily {
            gait: *gait,
            ed_index: m + 1,
            times,
            basis,
            energy,
        }
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    fn drift(&self) -> f64 {
        self.gait.step_length / self.gait.step_period
    }

    /// The knot values of the two-knot hip (the same function, resampled).
    pub fn from_two_knot(&self, hip: HipKnots) -> Vec<f64> {
        let h = HipTrajectory::two_knot(&self.gait, hip);
        let mut p: Vec<f64> = self.times.iter().map(|&t| h.eval(t).v).collect();
        // The two shared knots keep their exact values.
        p[0] = hip.x_sd;
        p[self.ed_index] = hip.x_ed;
        p
    }

    pub fn trajectory(&self, p: &[f64]) -> HipTrajectory {
        HipTrajectory::through(&self.gait, &self.times, p)
    }

    /// `y = p − drift·τ`, the periodic part's knot values.
    pub fn periodic_part(&self, p: &[f64]) -> Vec<f64> {
        let d = self.drift();
        p.iter().zip(&self.times).map(|(x, t)| x - d * t).collect()
    }

    /// `E(p) = ∫ẍ_h² dt` over one period (m²/s³).
    pub fn acceleration_energy(&self, p: &[f64]) -> f64 {
        let y = self.periodic_part(p);
        let n = y.len();
        let mut e = 0.0;
        for k in 0..n {
            for l in 0..n {
                e += y[k] * self.energy[(k, l)] * y[l];
            }
        }
        e
    }

    /// RMS hip acceleration over one period (m/s²).
    pub fn rms_acceleration(&self, p: &[f64]) -> f64 {
        (self.acceleration_energy(p).max(0.0) / self.gait.step_period).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_reproduces_the_trajectory_and_energy_matches_quadrature() {
        let g = Gait::default();
        let ts: Vec<f64> = (0..=90).map(|i| i as f64 * 0.01).collect();
        let fam = HipFamily::new(&g, 2, &ts);
        assert_eq!(fam.len(), 6);
        let p = vec![0.15, 0.19, 0.24, 0.31, 0.42, 0.55];
        let y = fam.periodic_part(&p);
        let hip = fam.trajectory(&p);
        let drift = g.step_length / g.step_period;
        for (i, &t) in ts.iter().enumerate() {
            let h = hip.eval(t);
            let lin = |o: usize| (0..6).map(|k| fam.basis[o][(i, k)] * y[k]).sum::<f64>();
            assert!((lin(0) + drift * t - h.v).abs() < 1e-12);
            assert!((lin(1) + drift - h.d).abs() < 1e-10);
            assert!((lin(2) - h.dd).abs() < 1e-9);
        }
        // Fine midpoint quadrature of ẍ² against the exact quadratic form.
        let n = 90_000;
        let dt = g.step_period / n as f64;
        let e: f64 = (0..n)
            .map(|i| hip.eval((i as f64 + 0.5) * dt).dd.powi(2) * dt)
            .sum();
        let exact = fam.acceleration_energy(&p);
        assert!((e - exact).abs() < 1e-6 * exact, "{e} vs {exact}");
    }

    #[test]
    fn two_knot_start_is_the_same_hip() {
        let g = Gait::default();
        let fam = HipFamily::new(&g, 1, &[0.0]);
        let knots = HipKnots {
            x_sd: 0.17,
            x_ed: 0.3,
        };
        let p = fam.from_two_knot(knots);
        assert_eq!((p[0], p[fam.ed_index]), (0.17, 0.3));
        let (a, b) = (fam.trajectory(&p), HipTrajectory::two_knot(&g, knots));
        for i in 0..50 {
            let t = i as f64 * 0.018;
            assert!((a.eval(t).v - b.eval(t).v).abs() < 1e-12);
            assert!((a.eval(t).dd - b.eval(t).dd).abs() < 1e-9);
        }
    }
}

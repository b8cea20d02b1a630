//! The optimiser's hip families (docs/model.md §9, §11): a C² periodic hip
//! `x_h` through `2 + 2m` knots per period, and the lateral sway `y_h`
//! through the same local times of every step (antiperiodic, period `2T_c`),
//! each linear in its knot values `p`.
//!
//! Because both splines are linear in their knot values, the hip and its
//! rates at every evaluation instant are `B·y + drift` with a fixed basis
//! `B` (one column per knot), built once per gait, `y_k = p_k − D_s·τ_k/T_c`
//! for `x_h` and `y_k = p_k` for the sway. Locally each instant depends on
//! two knots and the spline's moments there ([`Local`]), and the
//! acceleration energy `E = ∫ẍ_h² dt` over one step is a tridiagonal
//! quadratic form in the moments.

use crate::model::jet::Jet;
use crate::model::lateral::LateralKnots;
use crate::model::spline::Spline;
use crate::model::{Gait, HipKnots};
use crate::motion::hip::HipTrajectory;
use crate::motion::sway::Sway;
use faer::Mat;

#[derive(Debug, Clone)]
pub struct HipFamily {
    gait: Gait,
    /// The lateral sway `y_h` rather than `x_h`.
    lateral: bool,
    /// Knot times `τ_k` in `[0, T_c)`.
    pub times: Vec<f64>,
    /// Index of `x_ed` (the knot at `T_d`) in `p`; `x_sd` is index 0.
    pub ed_index: usize,
    /// `∂(x_h, ẋ_h, ẍ_h)(t_i)/∂p_k` at every instant: rows `i`, columns `k`.
    pub basis: [Mat<f64>; 3],
    /// Every instant's hip and rates as a function of four knot values and
    /// moments (see `Local`).
    pub local: Vec<Local>,
}

/// One instant's `(x_h, ẋ_h, ẍ_h)` (or the sway's) changes linearly with
/// the changes of four QP variables: two knot values `p_j`, `p_{j+1}` and
/// the spline's moments (second derivatives) `M_j`, `M_{j+1}` at them.
/// Indices are into `[p (n), M (n)]`. With the moments as variables, tied
/// to the knot values by [`HipFamily::continuity`], every row of the
/// optimiser's QP touches a few variables instead of all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Local {
    pub vars: [usize; 4],
    /// `coef[order][k]`: `∂(x, ẋ, ẍ)[order]/∂vars[k]`.
    pub coef: [[f64; 4]; 3],
}

impl HipFamily {
    /// The family with `m` extra knots per phase, evaluated at `instants`.
    pub fn new(gait: &Gait, m: usize, instants: &[f64]) -> HipFamily {
        HipFamily::build(gait, m, instants, false)
    }

    /// The lateral family of docs/model.md §11 with `m` extra knots per
    /// phase: `p` holds the odd step's values `v_j` (`v_0 = y_s`, the value
    /// at `T_d` is `y_e`); the instants are an even step's.
    pub fn lateral(gait: &Gait, m: usize, instants: &[f64]) -> HipFamily {
        HipFamily::build(gait, m, instants, true)
    }

    fn build(gait: &Gait, m: usize, instants: &[f64], lateral: bool) -> HipFamily {
        let (td, tc) = (gait.double_support, gait.step_period);
        let mut times = vec![0.0];
        times.extend((1..=m).map(|j| td * j as f64 / (m + 1) as f64));
        times.push(td);
        times.extend((1..=m).map(|j| td + (tc - td) * j as f64 / (m + 1) as f64));
        let n = times.len();
        let unit: Vec<Box<dyn Fn(f64) -> Jet>> = (0..n)
            .map(|k| {
                let e: Vec<f64> = (0..n).map(|j| if j == k { 1.0 } else { 0.0 }).collect();
                if lateral {
                    let s = Sway::through(gait, &times, &e);
                    Box::new(move |t| s.eval(t)) as Box<dyn Fn(f64) -> Jet>
                } else {
                    let s = Spline::periodic(&times, &e, tc);
                    Box::new(move |t| s.eval(t))
                }
            })
            .collect();
        let mut basis = [0, 1, 2].map(|_| Mat::<f64>::zeros(instants.len(), n));
        for (k, unit) in unit.iter().enumerate() {
            for (i, &t) in instants.iter().enumerate() {
                let j = unit(t);
                basis[0][(i, k)] = j.v;
                basis[1][(i, k)] = j.d;
                basis[2][(i, k)] = j.dd;
            }
        }
        let mut family = HipFamily {
            gait: *gait,
            lateral,
            ed_index: m + 1,
            times,
            basis,
            local: Vec::new(),
        };
        family.local = instants.iter().map(|&t| family.local_at(t)).collect();
        family
    }

    /// `∂q/∂p` of the instants' curve `q` (the periodic part of `x_h`, or
    /// the even step's sway `−v`) and the wrap `q(τ + T_c) = ω q(τ)`.
    fn signs(&self) -> (f64, f64) {
        if self.lateral {
            (-1.0, -1.0)
        } else {
            (1.0, 1.0)
        }
    }

    /// Knot `j` of the unbounded sequence: its index in `[0, n)`, the sign
    /// the wrap gives it, and its time.
    fn knot(&self, j: isize) -> (usize, f64, f64) {
        let n = self.len() as isize;
        let (_, omega) = self.signs();
        let period = j.div_euclid(n);
        let k = j.rem_euclid(n) as usize;
        let sign = if period % 2 == 0 { 1.0 } else { omega };
        (
            k,
            sign,
            self.times[k] + period as f64 * self.gait.step_period,
        )
    }

    fn local_at(&self, t: f64) -> Local {
        let j = self.times.iter().rposition(|&tau| tau <= t).unwrap_or(0);
        let (a, sa, ta) = self.knot(j as isize);
        let (b, sb, tb) = self.knot(j as isize + 1);
        let (sigma, _) = self.signs();
        let n = self.len();
        let h = tb - ta;
        let (wa, wb) = ((tb - t) / h, (t - ta) / h);
        let c = [
            [
                wa,
                wb,
                h * h / 6.0 * (wa.powi(3) - wa),
                h * h / 6.0 * (wb.powi(3) - wb),
            ],
            [
                -1.0 / h,
                1.0 / h,
                -h * (3.0 * wa * wa - 1.0) / 6.0,
                h * (3.0 * wb * wb - 1.0) / 6.0,
            ],
            [0.0, 0.0, wa, wb],
        ];
        let scale = [sigma * sa, sigma * sb, sa, sb];
        Local {
            vars: [a, b, n + a, n + b],
            coef: c.map(|row| [0, 1, 2, 3].map(|k| row[k] * scale[k])),
        }
    }

    /// The moments `M_j` (second derivatives at the knots) of the curve
    /// through `p`, as the instants see it.
    pub fn moments(&self, p: &[f64]) -> Vec<f64> {
        if self.lateral {
            let s = self.sway(p);
            self.times.iter().map(|&t| s.eval(t).dd).collect()
        } else {
            let h = self.trajectory(p);
            self.times.iter().map(|&t| h.eval(t).dd).collect()
        }
    }

    /// The rows `a·(δp, δM) = 0` that keep a change C²: at every knot the
    /// slope from the left equals the slope from the right (the moments
    /// already make the second derivative continuous).
    pub fn continuity(&self) -> Vec<Vec<(usize, f64)>> {
        let n = self.len();
        let (sigma, _) = self.signs();
        (0..n as isize)
            .map(|j| {
                let (l, sl, tl) = self.knot(j - 1);
                let (c, _, tc) = self.knot(j);
                let (r, sr, tr) = self.knot(j + 1);
                let (hl, hr) = (tc - tl, tr - tc);
                // (q_j − q_{j−1})/h_l + h_l/6·M_{j−1} + h_l/3·M_j
                //   − (q_{j+1} − q_j)/h_r + h_r/3·M_j + h_r/6·M_{j+1} = 0
                vec![
                    (c, sigma * (1.0 / hl + 1.0 / hr)),
                    (l, -sigma * sl / hl),
                    (r, -sigma * sr / hr),
                    (n + l, sl * hl / 6.0),
                    (n + c, (hl + hr) / 3.0),
                    (n + r, sr * hr / 6.0),
                ]
            })
            .collect()
    }

    /// `∫ẍ² dt` over one step as `Mᵀ Q_M M`: entries `(k, l, Q_kl)` over
    /// the moment indices `[0, n)`, both triangles.
    pub fn moment_energy(&self) -> Vec<(usize, usize, f64)> {
        let n = self.len();
        (0..n as isize)
            .flat_map(|j| {
                let (a, _, ta) = self.knot(j);
                let (b, sb, tb) = self.knot(j + 1);
                let h = tb - ta;
                // ∫(A M_a + B s M_b)² = h/3 (M_a² + s M_a M_b + M_b²)
                [
                    (a, a, h / 3.0),
                    (b, b, h / 3.0),
                    (a, b, sb * h / 6.0),
                    (b, a, sb * h / 6.0),
                ]
            })
            .collect()
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    fn drift(&self) -> f64 {
        if self.lateral {
            0.0
        } else {
            self.gait.step_length / self.gait.step_period
        }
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

    /// The knot values of the two-knot sway (the same function, resampled).
    pub fn from_two_knot_sway(&self, knots: LateralKnots) -> Vec<f64> {
        let s = Sway::two_knot(&self.gait, knots);
        // The even step's sway is minus the knot values.
        let mut p: Vec<f64> = self.times.iter().map(|&t| -s.eval(t).v).collect();
        p[0] = knots.y_s;
        p[self.ed_index] = knots.y_e;
        p
    }

    /// The sway through the lateral family's knot values.
    pub fn sway(&self, p: &[f64]) -> Sway {
        Sway::through(&self.gait, &self.times, p)
    }

    pub fn trajectory(&self, p: &[f64]) -> HipTrajectory {
        HipTrajectory::through(&self.gait, &self.times, p)
    }

    /// `y = p − drift·τ`, the periodic part's knot values.
    pub fn periodic_part(&self, p: &[f64]) -> Vec<f64> {
        let d = self.drift();
        p.iter().zip(&self.times).map(|(x, t)| x - d * t).collect()
    }

    /// `E(p) = ∫ẍ_h² dt` over one period (m²/s³): `ẍ_h` is linear on each
    /// segment, so `E = Mᵀ Q_M M` in the moments exactly.
    pub fn acceleration_energy(&self, p: &[f64]) -> f64 {
        let m = self.moments(p);
        self.moment_energy()
            .iter()
            .map(|&(k, l, v)| m[k] * v * m[l])
            .sum()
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

    /// A change of the knots moves every instant exactly as its local rows
    /// say, with moments that satisfy the continuity rows, and the moments'
    /// energy is the integral of ẍ², for both families.
    #[test]
    fn local_rows_continuity_and_moment_energy_are_the_curve() {
        let g = Gait::default();
        let ts: Vec<f64> = (0..=90).map(|i| i as f64 * 0.01).collect();
        for lateral in [false, true] {
            let fam = if lateral {
                HipFamily::lateral(&g, 2, &ts)
            } else {
                HipFamily::new(&g, 2, &ts)
            };
            let n = fam.len();
            let p: Vec<f64> = if lateral {
                vec![-0.02, 0.01, 0.03, 0.025, 0.0, -0.01]
            } else {
                vec![0.15, 0.19, 0.24, 0.31, 0.42, 0.55]
            };
            let dp = [0.003, -0.002, 0.001, 0.004, -0.001, 0.002];
            let q: Vec<f64> = p.iter().zip(dp).map(|(a, b)| a + b).collect();
            let (m0, m1) = (fam.moments(&p), fam.moments(&q));
            let change: Vec<f64> = dp
                .iter()
                .copied()
                .chain(m0.iter().zip(&m1).map(|(a, b)| b - a))
                .collect();
            for row in fam.continuity() {
                let r: f64 = row.iter().map(|&(c, v)| v * change[c]).sum();
                assert!(r.abs() < 1e-9, "lateral {lateral}: continuity {r}");
            }
            let at = |p: &[f64], t: f64| {
                if lateral {
                    fam.sway(p).eval(t)
                } else {
                    fam.trajectory(p).eval(t)
                }
            };
            for (i, &t) in ts.iter().enumerate() {
                let (a, b) = (at(&p, t), at(&q, t));
                let l = &fam.local[i];
                let predicted = |o: usize| {
                    (0..4)
                        .map(|k| l.coef[o][k] * change[l.vars[k]])
                        .sum::<f64>()
                };
                assert!((predicted(0) - (b.v - a.v)).abs() < 1e-12, "{lateral} {t}");
                assert!((predicted(1) - (b.d - a.d)).abs() < 1e-10, "{lateral} {t}");
                assert!((predicted(2) - (b.dd - a.dd)).abs() < 1e-9, "{lateral} {t}");
            }
            // Fine midpoint quadrature of ẍ² over one step.
            let steps = 90_000;
            let dt = g.step_period / steps as f64;
            let e: f64 = (0..steps)
                .map(|i| at(&p, (i as f64 + 0.5) * dt).dd.powi(2) * dt)
                .sum();
            let exact = fam.acceleration_energy(&p);
            assert!(
                (e - exact).abs() < 1e-6 * exact,
                "{lateral}: {e} vs {exact}"
            );
            assert_eq!(n, 6);
        }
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

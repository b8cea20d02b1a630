//! Cubic splines of the paper's appendix (eq. 18–21): clamped (given end
//! slopes, zero for every foot trajectory) and periodic (the hip).
//!
//! A spline stores its knots `t_j`, values `f_j` and second derivatives
//! `M_j`; on `[t_j, t_{j+1}]` it is eq. 18. The `M_j` come from the
//! tridiagonal (clamped) or cyclic tridiagonal (periodic) system of eq. 19–21,
//! written in the equivalent un-normalised form
//! `h_{j-1} M_{j-1} + 2(h_{j-1}+h_j) M_j + h_j M_{j+1} = 6(c_j − c_{j-1})`,
//! and solved directly. The printed eq. 21 lacks a factor `h` in its end rows
//! (docs/model.md erratum 7); the end rows here are derived from `S'(t_1) = s_0`,
//! `S'(t_n) = s_1`.

use crate::model::jet::{Jet, Lanes, Real, LANES};

/// A cubic spline through `(t_j, f_j)`, C² on `[t_1, t_n]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    t: Vec<f64>,
    f: Vec<f64>,
    m: Vec<f64>,
    /// `Some(P)` for a periodic spline: evaluation wraps `t` into one period.
    period: Option<f64>,
}

impl Spline {
    /// The clamped spline with `S'(t_1) = slope_start`, `S'(t_n) = slope_end`.
    ///
    /// `t` must be strictly increasing with at least two knots (callers
    /// validate the gait that produces them).
    pub fn clamped(t: &[f64], f: &[f64], slope_start: f64, slope_end: f64) -> Spline {
        let n = t.len();
        assert!(n >= 2 && f.len() == n, "a clamped spline needs ≥ 2 knots");
        let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let c: Vec<f64> = (0..n - 1).map(|j| (f[j + 1] - f[j]) / h[j]).collect();
        // Tridiagonal rows (sub, diag, sup | rhs).
        let mut sub = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut sup = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        diag[0] = 2.0 * h[0];
        sup[0] = h[0];
        rhs[0] = 6.0 * (c[0] - slope_start);
        for j in 1..n - 1 {
            sub[j] = h[j - 1];
            diag[j] = 2.0 * (h[j - 1] + h[j]);
            sup[j] = h[j];
            rhs[j] = 6.0 * (c[j] - c[j - 1]);
        }
        sub[n - 1] = h[n - 2];
        diag[n - 1] = 2.0 * h[n - 2];
        rhs[n - 1] = 6.0 * (slope_end - c[n - 2]);
        let m = solve_tridiagonal(&sub, &diag, &sup, rhs);
        Spline {
            t: t.to_vec(),
            f: f.to_vec(),
            m,
            period: None,
        }
    }

    /// A spline with prescribed slopes *and* curvatures at both ends: the
    /// clamped spline through `(t, f)` plus one free knot at the middle of the
    /// first and of the last segment, whose values are chosen so that
    /// `S''(t_1) = curv_start` and `S''(t_n) = curv_end`. Needs `≥ 2` knots.
    pub fn clamped_c2(
        t: &[f64],
        f: &[f64],
        slopes: (f64, f64),
        curv_start: f64,
        curv_end: f64,
    ) -> Spline {
        let n = t.len();
        let mut tt = Vec::with_capacity(n + 2);
        tt.push(t[0]);
        tt.push(0.5 * (t[0] + t[1]));
        tt.extend_from_slice(&t[1..n - 1]);
        if n > 2 {
            tt.push(0.5 * (t[n - 2] + t[n - 1]));
        } else {
            // One segment: both free knots split it in three.
            tt[1] = t[0] + (t[1] - t[0]) / 3.0;
            tt.push(t[0] + 2.0 * (t[1] - t[0]) / 3.0);
        }
        tt.push(t[n - 1]);
        let last = tt.len() - 1;
        let build = |u: f64, v: f64| {
            let mut ff = Vec::with_capacity(tt.len());
            ff.push(f[0]);
            ff.push(u);
            ff.extend_from_slice(&f[1..n - 1]);
            ff.push(v);
            ff.push(f[n - 1]);
            Spline::clamped(&tt, &ff, slopes.0, slopes.1)
        };
        // End curvatures are affine in the two free values: solve the 2×2.
        let curv = |sp: &Spline| {
            (
                sp.eval_segment(0, tt[0]).dd,
                sp.eval_segment(last - 1, tt[last]).dd,
            )
        };
        let guess_u = f[0] + (f[1] - f[0]) * 0.5;
        let guess_v = f[n - 1] + (f[n - 2] - f[n - 1]) * 0.5;
        let c0 = curv(&build(guess_u, guess_v));
        let cu = curv(&build(guess_u + 1.0, guess_v));
        let cv = curv(&build(guess_u, guess_v + 1.0));
        let (a, b, c, d) = (cu.0 - c0.0, cv.0 - c0.0, cu.1 - c0.1, cv.1 - c0.1);
        let (r0, r1) = (curv_start - c0.0, curv_end - c0.1);
        let det = a * d - b * c;
        let du = (r0 * d - b * r1) / det;
        let dv = (a * r1 - c * r0) / det;
        build(guess_u + du, guess_v + dv)
    }

    /// The periodic spline of period `period` through knots `t` (strictly
    /// increasing, all inside `[t_1, t_1 + period)`, at least two): C²
    /// everywhere, including across the period's end.
    pub fn periodic(t: &[f64], f: &[f64], period: f64) -> Spline {
        let n = t.len();
        assert!(n >= 2 && f.len() == n, "a periodic spline needs ≥ 2 knots");
        let h: Vec<f64> = (0..n)
            .map(|j| {
                if j + 1 < n {
                    t[j + 1] - t[j]
                } else {
                    t[0] + period - t[j]
                }
            })
            .collect();
        let c: Vec<f64> = (0..n).map(|j| (f[(j + 1) % n] - f[j]) / h[j]).collect();
        // Cyclic system; with two knots both neighbours are the same unknown,
        // so the coefficients are accumulated into a small dense matrix.
        let mut a = vec![vec![0.0; n]; n];
        let mut rhs = vec![0.0; n];
        for j in 0..n {
            let prev = (j + n - 1) % n;
            a[j][prev] += h[prev];
            a[j][j] += 2.0 * (h[prev] + h[j]);
            a[j][(j + 1) % n] += h[j];
            rhs[j] = 6.0 * (c[j] - c[prev]);
        }
        let m = solve_dense(a, rhs);
        let mut tt = t.to_vec();
        let mut ff = f.to_vec();
        let mut mm = m;
        // Close the period with a copy of the first knot so that evaluation
        // needs no wrap-around inside a segment.
        tt.push(t[0] + period);
        ff.push(f[0]);
        mm.push(mm[0]);
        Spline {
            t: tt,
            f: ff,
            m: mm,
            period: Some(period),
        }
    }

    /// Knot times (for a periodic spline, one period plus the closing knot).
    pub fn knots(&self) -> &[f64] {
        &self.t
    }

    /// Index of the segment `[t_j, t_{j+1}]` containing `t` (end segments
    /// extend beyond the knots).
    #[inline]
    pub fn segment(&self, t: f64) -> usize {
        let last = self.t.len() - 2;
        self.t[1..=last].partition_point(|&k| k <= t).min(last)
    }

    #[inline]
    fn wrap(&self, t: f64) -> f64 {
        match self.period {
            Some(p) => {
                let t0 = self.t[0];
                t - ((t - t0) / p).floor() * p
            }
            None => t,
        }
    }

    /// Value, slope and curvature at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> Jet {
        let t = self.wrap(t);
        self.eval_segment(self.segment(t), t)
    }

    /// Eq. 18 and its derivatives on segment `j`, at any `t` (used for
    /// one-sided limits at a knot).
    #[inline]
    pub fn eval_segment(&self, j: usize, t: f64) -> Jet {
        let (t0, t1) = (self.t[j], self.t[j + 1]);
        let (m0, m1) = (self.m[j], self.m[j + 1]);
        let (f0, f1) = (self.f[j], self.f[j + 1]);
        segment(t0, t1, m0, m1, f0, f1, t)
    }

    /// [`Self::eval`] at [`LANES`] times at once, each lane bit-identical to
    /// [`Self::eval`] at its time.
    #[inline(always)]
    pub fn eval_lanes(&self, t: [f64; LANES]) -> Jet<Lanes> {
        let mut k = [[0.0; LANES]; 7];
        for (lane, &t) in t.iter().enumerate() {
            let t = self.wrap(t);
            let j = self.segment(t);
            let c = [
                self.t[j],
                self.t[j + 1],
                self.m[j],
                self.m[j + 1],
                self.f[j],
                self.f[j + 1],
                t,
            ];
            for (row, v) in k.iter_mut().zip(c) {
                row[lane] = v;
            }
        }
        let [t0, t1, m0, m1, f0, f1, t] = k.map(Lanes);
        segment(t0, t1, m0, m1, f0, f1, t)
    }
}

/// Eq. 18 and its derivatives between knots `t0` and `t1` with values `f`
/// and second derivatives `m`, on any [`Real`].
#[inline(always)]
fn segment<S: Real>(t0: S, t1: S, m0: S, m1: S, f0: S, f1: S, t: S) -> Jet<S> {
    let six = S::cst(6.0);
    let h = t1 - t0;
    let a = t1 - t;
    let b = t - t0;
    let v = (m0 * a * a * a + m1 * b * b * b) / (h * 6.0)
        + (f0 - m0 * h * h / six) * a / h
        + (f1 - m1 * h * h / six) * b / h;
    let d = (-m0 * a * a + m1 * b * b) / (h * 2.0) + (f1 - f0) / h - (m1 - m0) * h / six;
    let dd = (m0 * a + m1 * b) / h;
    Jet::new(v, d, dd)
}

impl Spline {
    /// Bounds `(max |S'|, max |S''|)` over `[a, b]`, exact per segment
    /// (`S'` is quadratic, `S''` linear); used to skip root-free stretches of
    /// a bracketing grid without changing what it finds.
    pub fn derivative_bounds(&self, a: f64, b: f64) -> (f64, f64) {
        let (mut d1, mut d2) = (0.0f64, 0.0f64);
        for j in 0..self.t.len() - 1 {
            let lo = self.t[j].max(a);
            let hi = self.t[j + 1].min(b);
            if lo > hi {
                continue;
            }
            let (m0, m1) = (self.m[j], self.m[j + 1]);
            let mut candidates = vec![lo, hi];
            if m0 != m1 {
                // S'' = 0 where the slope has its extremum on this segment.
                let t = self.t[j] + m0 * (self.t[j + 1] - self.t[j]) / (m0 - m1);
                if t > lo && t < hi {
                    candidates.push(t);
                }
            }
            for t in candidates {
                let e = self.eval_segment(j, t);
                d1 = d1.max(e.d.abs());
                d2 = d2.max(e.dd.abs());
            }
        }
        (d1, d2)
    }
}

/// Thomas algorithm; the clamped systems are diagonally dominant, so no
/// pivoting is needed.
fn solve_tridiagonal(sub: &[f64], diag: &[f64], sup: &[f64], mut rhs: Vec<f64>) -> Vec<f64> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut beta = diag[0];
    c[0] = sup[0] / beta;
    rhs[0] /= beta;
    for i in 1..n {
        beta = diag[i] - sub[i] * c[i - 1];
        c[i] = sup[i] / beta;
        rhs[i] = (rhs[i] - sub[i] * rhs[i - 1]) / beta;
    }
    for i in (0..n - 1).rev() {
        rhs[i] -= c[i] * rhs[i + 1];
    }
    rhs
}

/// Gaussian elimination with partial pivoting, for the small cyclic systems
/// (at most a few dozen knots per period).
pub(crate) fn solve_dense(a: Vec<Vec<f64>>, b: Vec<f64>) -> Vec<f64> {
    let columns = solve_dense_many(a, b.into_iter().map(|r| vec![r]).collect());
    columns.into_iter().map(|mut r| r.remove(0)).collect()
}

/// [`solve_dense`] for several right-hand sides at once (`b[row]` holds
/// each one's entry of that row): one elimination, so a family of splines
/// on one set of knots costs one factorisation, not one per member.
pub(crate) fn solve_dense_many(mut a: Vec<Vec<f64>>, mut b: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = b.len();
    let m = b.first().map_or(0, Vec::len);
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let k = a[row][col] / a[col][col];
            if k != 0.0 {
                let (upper, lower) = a.split_at_mut(row);
                for (x, p) in lower[0][col..].iter_mut().zip(&upper[col][col..]) {
                    *x -= k * p;
                }
                let (upper, lower) = b.split_at_mut(row);
                for (x, p) in lower[0].iter_mut().zip(&upper[col]) {
                    *x -= k * p;
                }
            }
        }
    }
    let mut x = vec![vec![0.0; m]; n];
    for row in (0..n).rev() {
        for r in 0..m {
            let s: f64 = (row + 1..n).map(|c| a[row][c] * x[c][r]).sum();
            x[row][r] = (b[row][r] - s) / a[row][row];
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: [f64; 5] = [0.0, 0.18, 0.54, 0.9, 1.08];
    const F: [f64; 5] = [0.0, 0.07, 0.25, 0.93, 1.0];

    #[test]
    fn clamped_hits_knots_is_c2_and_flat_at_ends() {
        let s = Spline::clamped(&T, &F, 0.0, 0.0);
        for (j, (&t, &f)) in T.iter().zip(&F).enumerate() {
            assert!((s.eval(t).v - f).abs() < 1e-12);
            if j > 0 && j + 1 < T.len() {
                let l = s.eval_segment(j - 1, t);
                let r = s.eval_segment(j, t);
                assert!((l.v - r.v).abs() < 1e-12);
                assert!((l.d - r.d).abs() < 1e-9);
                assert!((l.dd - r.dd).abs() < 1e-9);
            }
        }
        assert!(s.eval(0.0).d.abs() < 1e-12);
        assert!(s.eval(1.08).d.abs() < 1e-12);
    }

    #[test]
    fn clamped_reproduces_a_cubic_with_flat_ends() {
        // p(t) = 3t² − 2t³ has p'(0) = p'(1) = 0: the spline must be p itself.
        let p = |t: f64| 3.0 * t * t - 2.0 * t * t * t;
        let t = [0.0, 0.2, 0.45, 0.7, 1.0];
        let f: Vec<f64> = t.iter().map(|&x| p(x)).collect();
        let s = Spline::clamped(&t, &f, 0.0, 0.0);
        for i in 0..=100 {
            let x = i as f64 / 100.0;
            let j = s.eval(x);
            assert!((j.v - p(x)).abs() < 1e-12);
            assert!((j.d - (6.0 * x - 6.0 * x * x)).abs() < 1e-11);
            assert!((j.dd - (6.0 - 12.0 * x)).abs() < 1e-10);
        }
    }

    #[test]
    fn clamped_c2_meets_slopes_and_curvatures() {
        for (t, f) in [(&T[..], &F[..]), (&T[..2], &F[..2]), (&T[1..4], &F[1..4])] {
            let s = Spline::clamped_c2(t, f, (0.3, -0.2), 1.5, -2.0);
            for (&ti, &fi) in t.iter().zip(f) {
                assert!((s.eval(ti).v - fi).abs() < 1e-12);
            }
            let (a, b) = (s.eval(t[0]), s.eval(*t.last().unwrap()));
            assert!((a.d - 0.3).abs() < 1e-12 && (b.d + 0.2).abs() < 1e-12);
            assert!(
                (a.dd - 1.5).abs() < 1e-9 && (b.dd + 2.0).abs() < 1e-9,
                "{a:?} {b:?}"
            );
        }
    }

    #[test]
    fn periodic_is_c2_across_the_period() {
        let t = [0.0, 0.18, 0.4];
        let f = [0.17, -0.02, 0.05];
        let p = 0.9;
        let s = Spline::periodic(&t, &f, p);
        for (&ti, &fi) in t.iter().zip(&f) {
            assert!((s.eval(ti).v - fi).abs() < 1e-12);
            assert!((s.eval(ti + 3.0 * p).v - fi).abs() < 1e-12);
        }
        let last = s.knots().len() - 2;
        let end = s.eval_segment(last, p);
        let start = s.eval_segment(0, 0.0);
        assert!((end.v - start.v).abs() < 1e-12);
        assert!((end.d - start.d).abs() < 1e-9);
        assert!((end.dd - start.dd).abs() < 1e-9);
        for j in 1..=last {
            let l = s.eval_segment(j - 1, s.knots()[j]);
            let r = s.eval_segment(j, s.knots()[j]);
            assert!((l.d - r.d).abs() < 1e-9 && (l.dd - r.dd).abs() < 1e-9);
        }
    }

    #[test]
    fn derivative_bounds_hold_on_a_dense_grid() {
        let s = Spline::clamped(&T, &F, 0.0, 0.0);
        let (d1, d2) = s.derivative_bounds(0.1, 0.95);
        let (mut m1, mut m2) = (0.0f64, 0.0f64);
        for i in 0..=8500 {
            let e = s.eval(0.1 + i as f64 * 1e-4);
            m1 = m1.max(e.d.abs());
            m2 = m2.max(e.dd.abs());
        }
        assert!(m1 <= d1 + 1e-12 && d1 - m1 < 1e-6, "{m1} {d1}");
        assert!(m2 <= d2 + 1e-12 && d2 - m2 < 1e-2, "{m2} {d2}");
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let s = Spline::clamped(&T, &F, 0.0, 0.0);
        let h = 1e-6;
        for &x in &[0.05, 0.3, 0.6, 1.0] {
            let j = s.eval(x);
            let d = (s.eval(x + h).v - s.eval(x - h).v) / (2.0 * h);
            let dd = (s.eval(x + h).d - s.eval(x - h).d) / (2.0 * h);
            assert!((j.d - d).abs() < 1e-6 * (1.0 + d.abs()));
            assert!((j.dd - dd).abs() < 1e-6 * (1.0 + dd.abs()));
        }
    }
}

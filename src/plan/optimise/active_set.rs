//! A dense primal active-set method for the SQP's QPs (docs/model.md §9,
//! *The QP solver*).
//!
//! Every SQP step maximises an epigraph variable `s` under a few hundred
//! rows in a few dozen knot variables. An interior point refactors a KKT
//! system per iteration and stops at its tolerance; here the rows that bind
//! are found one at a time, each change an `O(n²)` update, and the answer is
//! the QP's exact vertex (its KKT conditions hold to rounding).
//!
//! The method works in the null space of the equalities (`x = Z u`, `Z`
//! orthonormal), where the Hessian `H = ZᵀPZ` must be positive definite. `s`
//! has no curvature, so it is carried by one active *reference* row
//! (`s = b_r − a_r·x`): the start `u = 0` with `s` at the smallest gap is
//! feasible and puts that row in place, and a step keeps it active. The
//! other active rows' normals, relative to the reference, are kept as a QR
//! factorisation of `L⁻¹N` (`H = LLᵀ`), so the range-space step
//! `d = −L⁻ᵀQ₂Q₂ᵀL⁻¹h` and the multipliers `Rμ = −Q₁ᵀL⁻¹h` cost a few
//! triangular and orthogonal products.
//!
//! A primal start far from the optimum adds and drops rows many times over,
//! so the rows are first found by a dual (Goldfarb–Idnani) search on the
//! QP with a small curvature on `s`, which adds only violated rows; the
//! primal method starts at that point with those rows and, the QPs being
//! nearly the same, usually confirms them in one iteration.
//!
//! It declines (and the caller falls back to Clarabel) when a problem is
//! outside that shape: no epigraph variable, a start that violates a row
//! without `s`, a Hessian not positive definite on the null space, a
//! degenerate row, or an iteration budget spent.

use super::qp::{Qp, UNKEYED};
use std::cell::RefCell;
use std::sync::Arc;

/// Rows below this share of their size count as parallel or as met.
const EPS: f64 = 1e-13;
/// A multiplier above `−TOL_DUAL` is taken as nonnegative.
const TOL_DUAL: f64 = 1e-12;
/// The largest null space solved here: each added or dropped row costs
/// `O(n²)`, and the first QP of a run adds and drops hundreds. Measured:
/// the walks' transitions (up to 90) solve twice as fast as with Clarabel,
/// the 3-D family at `m = 32` (132) slower.
pub const MAX_DIMENSION: usize = 100;
/// The primal iterations a warm start's rows get before the dual search:
/// the optimum's own rows take two.
const GUESSED_ITERATIONS: usize = 10;

/// The equalities' null space and the Hessian on it: the same for every
/// QP of one SQP run, so kept between calls (see [`reduction`]).
struct Reduction {
    p: Vec<Vec<f64>>,
    equalities: Vec<Vec<(usize, f64)>>,
    /// `Z`, `nf × nr`, row-major: `x_f = Z u`.
    z: Vec<f64>,
    nr: usize,
    /// Lower Cholesky factor of `ZᵀPZ`, `nr × nr`, row-major.
    l: Vec<f64>,
}

thread_local! {
    /// The last reduction built on this thread.
    static LAST: RefCell<Option<Arc<Reduction>>> = const { RefCell::new(None) };
}

/// One inequality row over the non-`s` variables: `a·x + c s ≤ b`.
struct Row {
    a: Vec<(usize, f64)>,
    c: f64,
    b: f64,
}

/// Solves `qp` whose variable `s` is an epigraph variable (no curvature,
/// no equality entries, objective `q_s < 0`); `None` when the method
/// declines.
pub fn solve(qp: &Qp, s: usize) -> Option<(Vec<f64>, Vec<u64>)> {
    let nv = qp.q.len();
    if s >= nv || qp.q[s] >= 0.0 || (0..nv).any(|k| qp.p[s][k] != 0.0 || qp.p[k][s] != 0.0) {
        return None;
    }
    if qp.equalities.iter().flatten().any(|&(c, _)| c == s) {
        return None;
    }
    // Variables without s, as `f` indices.
    let f = |k: usize| if k < s { k } else { k - 1 };
    let nf = nv - 1;
    let scale_s = -qp.q[s];
    let mut rows = Vec::with_capacity(qp.rows.len() + qp.sparse_rows.len());
    let mut push = |entries: &mut dyn Iterator<Item = (usize, f64)>, b: f64| {
        let mut a = Vec::with_capacity(entries.size_hint().0.min(nv));
        let mut c = 0.0;
        for (k, v) in entries {
            if k == s {
                c += v;
            } else if v != 0.0 {
                a.push((f(k), v));
            }
        }
        rows.push(Row { a, c, b });
    };
    for (a, b) in &qp.rows {
        push(&mut a.iter().copied().enumerate(), *b);
    }
    for (a, b) in &qp.sparse_rows {
        push(&mut a.iter().copied(), *b);
    }
    // Scale every row with s to c = 1 (its gap in units of s).
    for r in rows.iter_mut().filter(|r| r.c != 0.0) {
        if r.c < 0.0 {
            return None;
        }
        let k = 1.0 / r.c;
        r.a.iter_mut().for_each(|e| e.1 *= k);
        r.b *= k;
        r.c = 1.0;
    }
    if nf.saturating_sub(qp.equalities.len()) > MAX_DIMENSION {
        return None;
    }
    let red = reduction(qp, s, nf)?;
    if red.nr > MAX_DIMENSION {
        return None;
    }
    let keys: Vec<u64> = qp.row_keys.iter().chain(&qp.sparse_keys).copied().collect();
    let guess: Vec<usize> = if qp.warm.is_empty() {
        Vec::new()
    } else {
        let warm: std::collections::HashSet<u64> = qp.warm.iter().copied().collect();
        (0..keys.len())
            .filter(|&i| keys[i] != UNKEYED && warm.contains(&keys[i]))
            .collect()
    };
    let mut set = ActiveSet::new(&red, qp, s, rows, scale_s)?;
    let named = |(x, active): (Vec<f64>, Vec<usize>)| {
        Some((x, active.into_iter().map(|i| keys[i]).collect()))
    };
    // A warm start that names the optimum's rows (a replan from the state
    // its previous answer started at) is confirmed in a few primal
    // iterations; one that does not is given up after them.
    if !guess.is_empty() {
        if let Some(found) = set.run(&guess, GUESSED_ITERATIONS) {
            return named(found);
        }
        set.start_at(vec![0.0; red.nr]);
    }
    let guess = match dual_search(&red, &set.rows, &set.g, scale_s, &guess) {
        Some((rows, u)) => {
            set.start_at(u);
            rows
        }
        None => guess,
    };
    let budget = 4 * (set.rows.len() + red.nr) + 50;
    named(set.run(&guess, budget)?)
}

/// The reduction for `qp`'s Hessian and equalities, reused when the last
/// one on this thread had the same.
fn reduction(qp: &Qp, s: usize, nf: usize) -> Option<Arc<Reduction>> {
    if let Some(r) = LAST.with(|l| l.borrow().clone()) {
        if r.p == qp.p && r.equalities == qp.equalities {
            return Some(r);
        }
    }
    let r = Arc::new(Reduction::new(qp, s, nf)?);
    LAST.with(|l| *l.borrow_mut() = Some(r.clone()));
    Some(r)
}

impl Reduction {
    fn new(qp: &Qp, s: usize, nf: usize) -> Option<Reduction> {
        let f = |k: usize| if k < s { k } else { k - 1 };
        // Eᵀ, nf × m_e, column by column.
        let me = qp.equalities.len();
        let mut cols: Vec<Vec<f64>> = qp
            .equalities
            .iter()
            .map(|e| {
                let mut c = vec![0.0; nf];
                for &(k, v) in e {
                    c[f(k)] += v;
                }
                c
            })
            .collect();
        // Householder QR of Eᵀ with column pivoting, to its numerical rank.
        let size = cols
            .iter()
            .map(|c| norm(c))
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut reflectors: Vec<Vec<f64>> = Vec::new();
        for j in 0..me.min(nf) {
            let (piv, best) = (j..me)
                .map(|c| (c, norm(&cols[c][j..])))
                .fold((j, -1.0), |m, x| if x.1 > m.1 { x } else { m });
            if best <= 1e-12 * size {
                break;
            }
            cols.swap(j, piv);
            let mut v = cols[j][j..].to_vec();
            let alpha = if v[0] >= 0.0 { -best } else { best };
            v[0] -= alpha;
            let vn = norm(&v);
            v.iter_mut().for_each(|x| *x /= vn);
            for col in cols.iter_mut().skip(j) {
                reflect(&v, &mut col[j..]);
            }
            reflectors.push(v);
        }
        let rank = reflectors.len();
        let nr = nf - rank;
        // Z = Q e_c for c = rank … nf − 1.
        let mut z = vec![0.0; nf * nr];
        let mut e = vec![0.0; nf];
        for c in 0..nr {
            e.iter_mut().for_each(|x| *x = 0.0);
            e[rank + c] = 1.0;
            for (j, v) in reflectors.iter().enumerate().rev() {
                reflect(v, &mut e[j..]);
            }
            for (k, x) in e.iter().enumerate() {
                z[k * nr + c] = *x;
            }
        }
        // H = ZᵀPZ over the non-s variables.
        let pf: Vec<&[f64]> = (0..qp.q.len())
            .filter(|&k| k != s)
            .map(|k| &qp.p[k][..])
            .collect();
        let mut pz = vec![0.0; nf * nr];
        for (i, prow) in pf.iter().enumerate() {
            for (k, &v) in prow.iter().enumerate() {
                if v != 0.0 && k != s {
                    let kf = f(k);
                    for c in 0..nr {
                        pz[i * nr + c] += v * z[kf * nr + c];
                    }
                }
            }
        }
        let mut h = vec![0.0; nr * nr];
        for i in 0..nf {
            for a in 0..nr {
                let za = z[i * nr + a];
                if za != 0.0 {
                    for b in 0..nr {
                        h[a * nr + b] += za * pz[i * nr + b];
                    }
                }
            }
        }
        let l = cholesky(&h, nr)?;
        Some(Reduction {
            p: qp.p.clone(),
            equalities: qp.equalities.clone(),
            z,
            nr,
            l,
        })
    }

    /// `Zᵀa` for a sparse `a` over the non-s variables.
    fn project(&self, a: &[(usize, f64)], out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        let nr = self.nr;
        for &(k, v) in a {
            let zr = &self.z[k * nr..(k + 1) * nr];
            for (o, z) in out.iter_mut().zip(zr) {
                *o += v * z;
            }
        }
    }

    /// `x_f = Z u`.
    fn lift(&self, u: &[f64], out: &mut [f64]) {
        let nr = self.nr;
        for (k, o) in out.iter_mut().enumerate() {
            *o = dot(&self.z[k * nr..(k + 1) * nr], u);
        }
    }

    /// `L⁻¹v` in place.
    fn forward(&self, v: &mut [f64]) {
        forward(&self.l, v);
    }

    /// `L⁻ᵀv` in place.
    fn backward(&self, v: &mut [f64]) {
        backward(&self.l, v);
    }
}

/// The iterate and its working set.
struct ActiveSet<'a> {
    red: &'a Reduction,
    rows: Vec<Row>,
    nf: usize,
    /// `Zᵀq_f`.
    g: Vec<f64>,
    /// The current point `u` and its lift `x_f`.
    u: Vec<f64>,
    x: Vec<f64>,
    /// The reference row (carries `s`) and the other active rows in the
    /// order of `R`'s columns.
    reference: usize,
    active: Vec<usize>,
    in_set: Vec<bool>,
    /// The QR factorisation of `L⁻¹N`.
    qr: Qr,
    s: usize,
    /// `σ = −q_s`.
    scale_s: f64,
    /// The size of the rows' right-hand sides, for the tolerances.
    size: f64,
}

impl<'a> ActiveSet<'a> {
    fn new(
        red: &'a Reduction,
        qp: &Qp,
        s: usize,
        rows: Vec<Row>,
        scale_s: f64,
    ) -> Option<ActiveSet<'a>> {
        let nr = red.nr;
        let nf = qp.q.len() - 1;
        // The start: u = 0, s at the smallest gap; rows without s must hold.
        let size = rows.iter().map(|r| r.b.abs()).fold(1e-3, f64::max);
        if rows.iter().any(|r| r.c == 0.0 && r.b < -EPS * size) {
            return None;
        }
        let reference = (0..rows.len())
            .filter(|&i| rows[i].c > 0.0)
            .min_by(|&i, &j| rows[i].b.total_cmp(&rows[j].b))?;
        let qf: Vec<(usize, f64)> = (0..qp.q.len())
            .filter(|&k| k != s)
            .enumerate()
            .map(|(i, k)| (i, qp.q[k]))
            .collect();
        let mut g = vec![0.0; nr];
        red.project(&qf, &mut g);
        let mut set = ActiveSet {
            red,
            nf,
            g,
            u: vec![0.0; nr],
            x: vec![0.0; nf],
            reference,
            active: Vec::new(),
            in_set: vec![false; rows.len()],
            rows,
            qr: Qr::new(nr),
            s,
            scale_s,
            size,
        };
        set.reset(reference);
        Some(set)
    }

    /// An empty working set on the reference row `reference`.
    fn reset(&mut self, reference: usize) {
        let nr = self.red.nr;
        self.in_set.iter_mut().for_each(|x| *x = false);
        self.reference = reference;
        self.in_set[reference] = true;
        self.active.clear();
        self.qr = Qr::new(nr);
    }

    /// Moves the start to `u` (which must hold every row without `s`),
    /// with `s` at the smallest gap there.
    fn start_at(&mut self, u: Vec<f64>) {
        self.u = u;
        self.red.lift(&self.u, &mut self.x);
        let gap = |r: &Row| r.b - sparse_dot(&r.a, &self.x);
        let reference = (0..self.rows.len())
            .filter(|&i| self.rows[i].c > 0.0)
            .min_by(|&i, &j| gap(&self.rows[i]).total_cmp(&gap(&self.rows[j])))
            .expect("a row with s");
        self.reset(reference);
    }

    /// `s` at the current point: the reference row's gap.
    fn s_value(&self) -> f64 {
        let r = &self.rows[self.reference];
        r.b - sparse_dot(&r.a, &self.x)
    }

    /// Row `i`'s slack at the current point.
    fn gap(&self, i: usize, s: f64) -> f64 {
        let r = &self.rows[i];
        r.b - sparse_dot(&r.a, &self.x) - r.c * s
    }

    /// Row `i`'s normal relative to the reference, in `u`: `Zᵀ(a_i − c_i a_r)`.
    fn normal(&self, i: usize) -> Vec<f64> {
        let nr = self.red.nr;
        let mut n = vec![0.0; nr];
        self.red.project(&self.rows[i].a, &mut n);
        if self.rows[i].c != 0.0 {
            let mut nref = vec![0.0; nr];
            self.red.project(&self.rows[self.reference].a, &mut nref);
            n.iter_mut()
                .zip(&nref)
                .for_each(|(a, b)| *a -= self.rows[i].c * b);
        }
        n
    }

    /// Appends row `i` to the working set; false (and the set unchanged)
    /// when it is numerically dependent on it.
    fn add(&mut self, i: usize) -> bool {
        if self.active.len() >= self.red.nr {
            return false;
        }
        let mut w = self.normal(i);
        self.red.forward(&mut w);
        let size = norm(&w);
        let mut z = self.qr.qt(&w);
        let k = self.qr.fold(&mut z);
        if z[k].abs().partial_cmp(&(1e-12 * size)) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        self.qr.push(z);
        self.active.push(i);
        self.in_set[i] = true;
        true
    }

    /// Drops the `j`-th active row (not the reference).
    fn drop_at(&mut self, j: usize) {
        let i = self.active.remove(j);
        self.in_set[i] = false;
        self.qr.remove(j);
    }

    /// Makes row `reference` (with `s`, active at the current point) carry
    /// `s`, with the rows `others` active beside it where independent.
    fn rebase(&mut self, reference: usize, others: &[usize]) {
        self.reset(reference);
        for &i in others {
            if i != reference {
                self.add(i);
            }
        }
    }

    /// The range-space step from the current point and the working set's
    /// multipliers `(d, μ)`: `d` minimises the model with every working row
    /// moved by `shift` (none: kept).
    fn step(&self, shift: Option<&[f64]>) -> (Vec<f64>, Vec<f64>) {
        let nr = self.red.nr;
        let l = &self.red.l;
        // h = Hu + g + σZᵀa_ref (the objective's −σs with s on the
        // reference row), with Hu = L(Lᵀu).
        let ltu: Vec<f64> = (0..nr)
            .map(|i| (i..nr).map(|j| l[j * nr + i] * self.u[j]).sum())
            .collect();
        let mut h: Vec<f64> = (0..nr)
            .map(|i| dot(&l[i * nr..i * nr + i + 1], &ltu[..=i]))
            .collect();
        let mut aref = vec![0.0; nr];
        self.red.project(&self.rows[self.reference].a, &mut aref);
        for ((h, g), a) in h.iter_mut().zip(&self.g).zip(&aref) {
            *h += g + self.scale_s * a;
        }
        self.red.forward(&mut h);
        let z = self.qr.qt(&h);
        let k = self.active.len();
        let r = &self.qr.r;
        // R μ = −z₁.
        let mut mu = vec![0.0; k];
        for i in (0..k).rev() {
            let v: f64 = (i + 1..k).map(|j| r[j][i] * mu[j]).sum();
            mu[i] = (-z[i] - v) / r[i][i];
        }
        // Lᵀd = −Q₂z₂ (+ Q₁R⁻ᵀ shift).
        let mut y: Vec<f64> = (0..k).map(|_| 0.0).collect();
        if let Some(shift) = shift {
            for i in 0..k {
                let v = shift[i] - (0..i).map(|j| r[i][j] * y[j]).sum::<f64>();
                y[i] = v / r[i][i];
            }
        }
        let mut d = vec![0.0; nr];
        for (c, col) in self.qr.q.chunks_exact(nr).enumerate() {
            let w = if c < k { y[c] } else { -z[c] };
            d.iter_mut().zip(col).for_each(|(d, q)| *d += w * q);
        }
        self.red.backward(&mut d);
        (d, mu)
    }

    /// The optimum from the current point with the rows `guess` as
    /// targets, within `budget` iterations.
    fn run(&mut self, guess: &[usize], budget: usize) -> Option<(Vec<f64>, Vec<usize>)> {
        // A guessed row joins the working set as a target: the steps move
        // towards it holding with equality, and it is given up only when a
        // blocking row conflicts with it.
        for &i in guess {
            if !self.in_set[i] {
                self.add(i);
            }
        }
        let tol = 1e-12 * self.size;
        let mut at_minimum = false;
        let mut dx = vec![0.0; self.nf];
        for _ in 0..budget {
            let s_now = self.s_value();
            let shift: Vec<f64> = self
                .active
                .iter()
                .map(|&i| self.gap(i, s_now).max(0.0))
                .collect();
            let pending = shift.iter().any(|&g| g > tol);
            let (d, mu) = self.step(Some(&shift));
            let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let umax = self.u.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            if !pending && (at_minimum || dmax <= 1e-15 * umax) {
                // The multipliers: the reference's follows from ∂/∂s = 0.
                let mut worst: Option<(usize, f64)> = None;
                let mut lambda_ref = self.scale_s;
                for (j, &m) in mu.iter().enumerate() {
                    lambda_ref -= self.rows[self.active[j]].c * m;
                    if m < -TOL_DUAL && worst.is_none_or(|w| m < w.1) {
                        worst = Some((j, m));
                    }
                }
                if lambda_ref < -TOL_DUAL && worst.is_none_or(|w| lambda_ref < w.1) {
                    // The reference leaves: the active row with s and the
                    // largest multiplier carries s instead.
                    let new = (0..mu.len())
                        .filter(|&j| self.rows[self.active[j]].c > 0.0)
                        .max_by(|&a, &b| mu[a].total_cmp(&mu[b]))?;
                    let others = self.active.clone();
                    self.rebase(others[new], &others);
                    if self.active.len() + 1 != others.len() {
                        return None;
                    }
                } else if let Some((j, _)) = worst {
                    self.drop_at(j);
                } else {
                    let mut active = self.active.clone();
                    active.push(self.reference);
                    return Some((self.solution(), active));
                }
                at_minimum = false;
                continue;
            }
            // The ratio test along d.
            self.red.lift(&d, &mut dx);
            let rref = &self.rows[self.reference];
            let ds = -sparse_dot(&rref.a, &dx);
            let mut alpha = 1.0;
            let mut block = None;
            for (i, r) in self.rows.iter().enumerate() {
                if self.in_set[i] {
                    continue;
                }
                let (mut slope, mut size) = (r.c * ds, (r.c * ds).abs());
                for &(k, v) in &r.a {
                    slope += v * dx[k];
                    size += (v * dx[k]).abs();
                }
                if slope > EPS * size && slope > 0.0 {
                    let gap = (r.b - sparse_dot(&r.a, &self.x) - r.c * s_now).max(0.0);
                    if gap < alpha * slope {
                        alpha = gap / slope;
                        block = Some(i);
                    }
                }
            }
            self.u.iter_mut().zip(&d).for_each(|(u, d)| *u += alpha * d);
            self.red.lift(&self.u, &mut self.x);
            match block {
                Some(i) => {
                    if !self.add(i) {
                        // It conflicts with the targets: they go.
                        for j in (0..self.active.len()).rev() {
                            if shift[j] > tol {
                                self.drop_at(j);
                            }
                        }
                        if !self.add(i) {
                            // Nearly dependent rows: start the working set
                            // again from the reference here.
                            self.reset(self.reference);
                            if !self.add(i) {
                                return None;
                            }
                        }
                    }
                    at_minimum = false;
                }
                None => at_minimum = true,
            }
        }
        None
    }

    /// The full variable vector `(x, s)` in `qp`'s order.
    fn solution(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.nf + 1);
        out.extend_from_slice(&self.x[..self.s]);
        out.push(self.s_value());
        out.extend_from_slice(&self.x[self.s..]);
        out
    }
}

/// The rows active at the optimum of the QP with `s` given the small
/// curvature `ε` (so that the whole Hessian is positive definite), found by
/// the dual method of Goldfarb and Idnani: from the unconstrained minimum,
/// the most violated row is added each time, dropping the rows whose
/// multipliers would turn negative. It adds only rows that are violated,
/// so it does not wander as a primal start far from the optimum does; the
/// primal method then solves the exact QP from its rows.
fn dual_search(
    red: &Reduction,
    rows: &[Row],
    g: &[f64],
    scale_s: f64,
    guess: &[usize],
) -> Option<(Vec<usize>, Vec<f64>)> {
    let nr = red.nr;
    let n = nr + 1;
    let lmin = (0..nr)
        .map(|i| red.l[i * nr + i])
        .fold(f64::INFINITY, f64::min);
    let eps = 1e-3 * lmin * lmin;
    // L of blockdiag(ZᵀPZ, ε), row-major.
    let mut l = vec![0.0; n * n];
    for i in 0..nr {
        l[i * n..i * n + nr].copy_from_slice(&red.l[i * nr..(i + 1) * nr]);
    }
    l[n * n - 1] = eps.sqrt();
    let forward = |v: &mut [f64]| forward(&l, v);
    let backward = |v: &mut [f64]| backward(&l, v);
    // The unconstrained minimum v = −G⁻¹(g, −σ).
    let mut v: Vec<f64> = g.iter().copied().chain([-scale_s]).map(|x| -x).collect();
    forward(&mut v);
    backward(&mut v);
    let mut qr = Qr::new(n);
    let mut active: Vec<usize> = Vec::new();
    let mut lambda: Vec<f64> = Vec::new();
    let mut in_set = vec![false; rows.len()];
    let size = rows.iter().map(|r| r.b.abs()).fold(1e-3, f64::max);
    let tol = 1e-12 * size;
    // The row's normal (Zᵀa, c) in (u, s).
    let normal = |i: usize| {
        let mut nv = vec![0.0; n];
        red.project(&rows[i].a, &mut nv[..nr]);
        nv[nr] = rows[i].c;
        nv
    };
    let mut x = vec![0.0; red.z.len() / nr];
    let budget = 4 * (rows.len() + n) + 50;
    let mut steps = 0;
    let mut guessed = guess.iter();
    loop {
        // A guessed row that is violated, else the most violated row.
        red.lift(&v[..nr], &mut x);
        let slack = |i: usize| rows[i].b - sparse_dot(&rows[i].a, &x) - rows[i].c * v[nr];
        let next = guessed
            .by_ref()
            .map(|&i| (i, slack(i)))
            .find(|&(i, s)| !in_set[i] && s < -tol);
        let Some((p, sp)) = next.or_else(|| {
            (0..rows.len())
                .filter(|&i| !in_set[i])
                .map(|i| (i, slack(i)))
                .filter(|&(_, s)| s < -tol)
                .min_by(|a, b| a.1.total_cmp(&b.1))
        }) else {
            return Some((active, v[..nr].to_vec()));
        };
        let mut sp = sp;
        let np = normal(p);
        let mut lambda_p = 0.0;
        loop {
            steps += 1;
            if steps > budget {
                return None;
            }
            let k = active.len();
            // d = Qᵀ L⁻¹ (−n_p): the row as Cᵀv ≥ c₀.
            let mut w: Vec<f64> = np.iter().map(|x| -x).collect();
            forward(&mut w);
            let d = qr.qt(&w);
            // The primal step z = L⁻ᵀ Q₂ d₂ and the dual one R⁻¹d₁.
            let mut z = vec![0.0; n];
            for (c, col) in qr.q.chunks_exact(n).enumerate().skip(k) {
                z.iter_mut().zip(col).for_each(|(z, q)| *z += d[c] * q);
            }
            backward(&mut z);
            let mut rd = vec![0.0; k];
            for i in (0..k).rev() {
                let t: f64 = (i + 1..k).map(|j| qr.r[j][i] * rd[j]).sum();
                rd[i] = (d[i] - t) / qr.r[i][i];
            }
            let zn: f64 = -dot(&z, &np);
            let full = if zn > EPS * norm(&z) * norm(&np) {
                -sp / zn
            } else {
                f64::INFINITY
            };
            let partial = (0..k)
                .filter(|&j| rd[j] > 0.0)
                .map(|j| (j, lambda[j] / rd[j]))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let t = partial.map_or(full, |(_, t)| t.min(full));
            if !t.is_finite() {
                return None;
            }
            if full.is_finite() {
                v.iter_mut().zip(&z).for_each(|(v, z)| *v += t * z);
            }
            lambda.iter_mut().zip(&rd).for_each(|(u, r)| *u -= t * r);
            lambda_p += t;
            if t == full {
                let mut d = d;
                qr.fold(&mut d);
                qr.push(d);
                active.push(p);
                lambda.push(lambda_p);
                in_set[p] = true;
                break;
            }
            // Drop the row whose multiplier reached zero, then go on with p.
            let (j, _) = partial.expect("a partial step");
            in_set[active.remove(j)] = false;
            lambda.remove(j);
            qr.remove(j);
            red.lift(&v[..nr], &mut x);
            sp = rows[p].b - sparse_dot(&rows[p].a, &x) - rows[p].c * v[nr];
        }
    }
}

/// `Q [R; 0]` of the working rows' normals (scaled by `L⁻¹`), kept up to
/// date by Givens rotations as rows come and go.
struct Qr {
    n: usize,
    /// `Q`, `n × n`, column by column.
    q: Vec<f64>,
    /// `R`'s columns, each of length `n`, zero below its diagonal.
    r: Vec<Vec<f64>>,
}

impl Qr {
    fn new(n: usize) -> Qr {
        let mut q = vec![0.0; n * n];
        (0..n).for_each(|i| q[i * n + i] = 1.0);
        Qr {
            n,
            q,
            r: Vec::new(),
        }
    }

    /// `Qᵀw`.
    fn qt(&self, w: &[f64]) -> Vec<f64> {
        self.q.chunks_exact(self.n).map(|c| dot(c, w)).collect()
    }

    /// Folds `z = Qᵀw`'s entries from `k = R`'s width on into `z[k]`,
    /// rotating `Q`'s columns `k..` (where `R` is zero); returns `k`.
    fn fold(&mut self, z: &mut [f64]) -> usize {
        let k = self.r.len();
        for j in (k + 1..self.n).rev() {
            if z[j] != 0.0 {
                let (c, sn, rr) = givens(z[j - 1], z[j]);
                z[j - 1] = rr;
                z[j] = 0.0;
                self.rotate(j - 1, j, c, sn);
            }
        }
        k
    }

    /// Appends the folded `z` as `R`'s next column.
    fn push(&mut self, mut z: Vec<f64>) {
        let k = self.r.len();
        z[k + 1..].iter_mut().for_each(|x| *x = 0.0);
        self.r.push(z);
    }

    /// Removes `R`'s `j`-th column and retriangulates.
    fn remove(&mut self, j: usize) {
        self.r.remove(j);
        for c in j..self.r.len() {
            let (a, b) = (self.r[c][c], self.r[c][c + 1]);
            if b == 0.0 {
                continue;
            }
            let (cs, sn, rr) = givens(a, b);
            self.r[c][c] = rr;
            self.r[c][c + 1] = 0.0;
            for col in self.r.iter_mut().skip(c + 1) {
                let (x, y) = (col[c], col[c + 1]);
                col[c] = cs * x + sn * y;
                col[c + 1] = -sn * x + cs * y;
            }
            self.rotate(c, c + 1, cs, sn);
        }
    }

    /// `Q ← QGᵀ` for the rotation of coordinates `(a, b)`, `a < b`.
    fn rotate(&mut self, a: usize, b: usize, c: f64, s: f64) {
        let n = self.n;
        let (lo, hi) = self.q.split_at_mut(b * n);
        for (x, y) in lo[a * n..(a + 1) * n].iter_mut().zip(hi[..n].iter_mut()) {
            let (xa, xb) = (*x, *y);
            *x = c * xa + s * xb;
            *y = -s * xa + c * xb;
        }
    }
}

/// `L⁻¹v` in place for a lower triangular `L` (row-major, `n × n`).
fn forward(l: &[f64], v: &mut [f64]) {
    let n = v.len();
    for i in 0..n {
        let s = dot(&l[i * n..i * n + i], &v[..i]);
        v[i] = (v[i] - s) / l[i * n + i];
    }
}

/// `L⁻ᵀv` in place.
fn backward(l: &[f64], v: &mut [f64]) {
    let n = v.len();
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| l[j * n + i] * v[j]).sum();
        v[i] = (v[i] - s) / l[i * n + i];
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sparse_dot(a: &[(usize, f64)], x: &[f64]) -> f64 {
    a.iter().map(|&(k, v)| v * x[k]).sum()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `x ← (I − 2vvᵀ)x` for a unit `v`.
fn reflect(v: &[f64], x: &mut [f64]) {
    let t = 2.0 * dot(v, x);
    x.iter_mut().zip(v).for_each(|(x, v)| *x -= t * v);
}

/// `(c, s, r)` with `[c s; −s c]·(a, b) = (r, 0)`.
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let r = a.hypot(b);
    (a / r, b / r, r)
}

/// Lower Cholesky factor of the symmetric `n × n` `h`; `None` unless it is
/// positive definite.
fn cholesky(h: &[f64], n: usize) -> Option<Vec<f64>> {
    let scale = (0..n).map(|i| h[i * n + i].abs()).fold(0.0f64, f64::max);
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let s = h[i * n + j] - dot(&l[i * n..i * n + j], &l[j * n..j * n + j]);
            if i == j {
                if s <= 1e-14 * scale || !s.is_finite() {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    Some(l)
}

#[cfg(test)]
mod tests {
    use super::super::qp::{Qp, Solver};

    /// A random epigraph QP of the SQP's shape: `max s − ρ/2‖x‖²` under
    /// rows `s ≤ g_i + a_i·x`, a box `|x_k| ≤ Δ` and two equalities.
    fn random_qp(seed: u64, n: usize, rows: usize) -> Qp {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut qp = Qp::new(n + 1);
        for k in 0..n {
            qp.p[k][k] = 1e-2 * (1.0 + next().abs());
        }
        qp.p[0][1] = 1e-3;
        qp.p[1][0] = 1e-3;
        qp.q[n] = -1.0;
        qp.epigraph = Some(n);
        qp.equalities.push(vec![(0, 1.0), (2, -1.0), (3, 0.5)]);
        qp.equalities.push(vec![(1, 1.0), (4, 1.0)]);
        for r in 0..rows {
            let mut a: Vec<(usize, f64)> = (0..n).map(|k| (k, -next())).collect();
            a.push((n, 1.0));
            qp.keyed_sparse_row(r as u64, a, 0.1 + 0.05 * next());
        }
        for k in 0..n {
            qp.keyed_sparse_row((1000 + 2 * k) as u64, vec![(k, 1.0)], 0.3);
            qp.keyed_sparse_row((1001 + 2 * k) as u64, vec![(k, -1.0)], 0.3);
        }
        qp
    }

    fn clarabel(qp: &Qp) -> Vec<f64> {
        let mut c = qp.clone();
        c.solver = Solver::Clarabel;
        let s = c.solve();
        assert!(s.usable, "{}", s.status);
        s.x
    }

    fn objective(qp: &Qp, x: &[f64]) -> f64 {
        let n = x.len();
        let quad: f64 = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| 0.5 * x[i] * qp.p[i][j] * x[j])
            .sum();
        quad + qp.q.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    }

    #[test]
    fn random_qps_reach_clarabels_optimum_and_hold_every_row() {
        for seed in 0..40 {
            let qp = random_qp(seed, 8, 30);
            let (x, active) = super::solve(&qp, 8).expect("the method solves it");
            let reference = clarabel(&qp);
            let (f, g) = (objective(&qp, &x), objective(&qp, &reference));
            assert!((f - g).abs() <= 1e-7, "seed {seed}: {f} vs Clarabel's {g}");
            for (a, b) in &qp.sparse_rows {
                let v: f64 = a.iter().map(|&(k, c)| c * x[k]).sum();
                assert!(
                    v <= b + 1e-12,
                    "seed {seed}: a row is violated by {}",
                    v - b
                );
            }
            for e in &qp.equalities {
                let v: f64 = e.iter().map(|&(k, c)| c * x[k]).sum();
                assert!(v.abs() <= 1e-12, "seed {seed}: an equality is off by {v}");
            }
            // Started from its own active set it answers the same; so it
            // does from a wrong guess (every bound, each pair in conflict),
            // which is given up for the dual search.
            for (name, guess) in [
                ("its active set", active),
                ("a wrong guess", (1000..1016).collect()),
            ] {
                let mut warm = qp.clone();
                warm.warm = guess;
                let (y, _) = super::solve(&warm, 8).unwrap();
                let d = x
                    .iter()
                    .zip(&y)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(d <= 1e-9, "seed {seed}: {name} moved the answer by {d}");
            }
        }
    }

    #[test]
    fn a_start_outside_a_row_without_s_is_declined() {
        let mut qp = random_qp(1, 8, 30);
        qp.sparse_row(vec![(0, 1.0)], -0.01);
        assert!(super::solve(&qp, 8).is_none());
        // Qp::solve then answers with Clarabel.
        assert!(qp.solve().usable);
    }

    #[test]
    fn a_singular_hessian_is_declined() {
        let mut qp = random_qp(2, 8, 30);
        qp.p[5][5] = 0.0;
        assert!(super::solve(&qp, 8).is_none());
    }
}

//! The 3-D walk's transitions shaped on its margin (docs/walk.md §7): the
//! hip's `x_h` and `y_h` from rest to the steady steps, and back, each
//! chosen by §9's trust-region SQP to maximise its own phase's 3-D margin.
//!
//! A transition is a C² cubic spline on the feet's phase boundaries, each
//! segment between two of them cut into at least twelve equal pieces no
//! longer than `T_c / 8`. Its ends are fixed (rest: value, zero rate and acceleration;
//! the join: the steady hip's value, rate and acceleration), so with
//! knots `t_0 … t_K` the free parameters are the values at `t_2 … t_{K−2}`:
//! the values at `t_1`, `t_{K−1}` and every slope follow from C² and the
//! two end curvatures (one square linear system). The start point is the
//! unshaped C² cubic of docs/walk.md §2, which this family holds exactly,
//! and steps are accepted on the true phase minimum, so shaping never
//! makes a transition worse.

use super::qp::Qp;
use super::{
    half_plane_of, instant_row, row_key, trust_region, trust_region_beside, Options, Point,
    Problem, Status, HALF_PLANE, PROXIMAL, REACH, REACH_MARGIN, TRUST,
};
use crate::model::error::Result;
use crate::model::spline::solve_dense_many;
use crate::motion::foot::KNOT_TOLERANCE;
use crate::plan::footsteps::{quintic_return, FootstepWalk};
use crate::plan::search::Stop;
use crate::plan::spatial::{SpatialInstant, SpatialLinearisation, SpatialStage};
use crate::plan::walk::{Instant, Phase, Piecewise, Walk, WalkReport, WalkSway};
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, MutexGuard};

/// The longest piece of a shaped transition, as a share of `T_c`.
const PIECES_PER_PERIOD: f64 = 8.0;
/// The fewest pieces between two phase boundaries: the double supports at
/// rest are where the ZMP must cross from foot to foot fastest (fig8's
/// 6-step walk: +35.2 mm with 6, +40.4 mm with 10, +41.6 mm with 12).
const MIN_PIECES: f64 = 12.0;

/// The hip's value, rate and acceleration at both ends of a transition,
/// per coordinate (`x_h`, `y_h`).
type Ends = [[[f64; 3]; 2]; 2];

/// One transition's SQP.
struct Transition<'a> {
    stage: &'a SpatialStage,
    instants: Vec<&'a SpatialInstant>,
    /// Knots `t_0 … t_K`.
    t: Vec<f64>,
    /// The knots' values and slopes as `a_c + B·f` of coordinate `c`'s free
    /// values `f` (rows `v_0 … v_K`, then `s_0 … s_K`): the ends only move
    /// `a_c`, so both coordinates share `B`.
    offsets: [Vec<f64>; 2],
    basis: Vec<Vec<f64>>,
    /// Per instant: `∂(x, ẋ, ẍ)/∂f` (the same for `y` in its own `f`).
    local: Vec<[Vec<f64>; 3]>,
    options: Options,
    reach_limit: f64,
    /// The last QP's active rows.
    warm: Mutex<Vec<u64>>,
    /// The linearisations at the points evaluated last: a point is scored
    /// from its linearisation (the same distances), so the step from it
    /// needs no second pass over the instants.
    linearised: Mutex<Linearised>,
    /// The key of `instants[0]`'s rows: a continuation's instants keep
    /// their walk's index, so its rows keep their keys between replans.
    first_instant: usize,
}

/// Every instant's linearisation at a point `p`.
type AtPoint = (Vec<f64>, Arc<Vec<SpatialLinearisation>>);

/// The linearisations a trust-region loop asks for again: the point it
/// steps from (kept while trials from it are rejected) and the last trial.
#[derive(Default)]
struct Linearised {
    current: Option<AtPoint>,
    trial: Option<AtPoint>,
}

impl Linearised {
    /// The linearisation at `p`, if it is one of the two kept; `p` then
    /// becomes the current point.
    fn at(&mut self, p: &[f64]) -> Option<Arc<Vec<SpatialLinearisation>>> {
        if self.trial.as_ref().is_some_and(|(q, _)| q == p) {
            self.current = self.trial.take();
        }
        self.current
            .as_ref()
            .filter(|(q, _)| q == p)
            .map(|(_, l)| l.clone())
    }
}

/// The value behind `m`, also after a panic elsewhere in the call.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Cubic Hermite weights of `(v_i, s_i, v_{i+1}, s_{i+1})` for the value,
/// rate and acceleration at `u = (t − t_i)/h`.
fn hermite_weights(u: f64, h: f64) -> [[f64; 4]; 3] {
    let (u2, u3) = (u * u, u * u * u);
    [
        [
            2.0 * u3 - 3.0 * u2 + 1.0,
            h * (u3 - 2.0 * u2 + u),
            -2.0 * u3 + 3.0 * u2,
            h * (u3 - u2),
        ],
        [
            (6.0 * u2 - 6.0 * u) / h,
            3.0 * u2 - 4.0 * u + 1.0,
            (-6.0 * u2 + 6.0 * u) / h,
            3.0 * u2 - 2.0 * u,
        ],
        [
            (12.0 * u - 6.0) / (h * h),
            (6.0 * u - 4.0) / h,
            (-12.0 * u + 6.0) / (h * h),
            (6.0 * u - 2.0) / h,
        ],
    ]
}

impl Transition<'_> {
    fn knots(&self) -> usize {
        self.t.len() - 1
    }

    /// Every instant linearised at `p`, on both cores; the first error in
    /// time order.
    fn linearise(&self, p: &[f64]) -> Result<Arc<Vec<SpatialLinearisation>>> {
        let [x, y] = self.pieces(p);
        let lin: Vec<Result<_>> = self
            .instants
            .par_iter()
            .map(|inst| {
                self.stage
                    .linearise_at(inst, x.eval(inst.t), y.eval(inst.t))
            })
            .collect();
        Ok(Arc::new(lin.into_iter().collect::<Result<_>>()?))
    }

    /// Free values per coordinate.
    fn free(&self) -> usize {
        self.knots() - 3
    }

    /// The segment holding `t` (a knot belongs to the segment it starts).
    fn segment(&self, t: f64) -> usize {
        self.t[1..self.knots()].partition_point(|&k| k <= t)
    }

    /// The knots' values and slopes (`v_0 … v_K`, then `s_0 … s_K`) of
    /// the member with ends `e` and free values `f`, per case `(e, f)`:
    /// the unknowns `v_1`, `v_{K−1}` and `s_1 … s_{K−1}` solve C² at the
    /// inner knots and the two end curvatures, in one elimination for all.
    fn solve(t: &[f64], cases: &[(&[[f64; 3]; 2], &[f64])]) -> Vec<Vec<f64>> {
        let k = t.len() - 1;
        let knowns: Vec<Vec<f64>> = cases
            .iter()
            .map(|(ends, f)| {
                let mut x = vec![0.0; 2 * (k + 1)];
                (x[0], x[k + 1], x[k], x[2 * k + 1]) =
                    (ends[0][0], ends[0][1], ends[1][0], ends[1][1]);
                x[2..k - 1].copy_from_slice(f);
                x
            })
            .collect();
        // A full row over (v_0 … v_K, s_0 … s_K) is split into unknowns
        // and knowns.
        let unknown = |j: usize| -> Option<usize> {
            match j {
                1 => Some(0),
                j if j == k - 1 => Some(1),
                j if j >= k + 2 && j <= 2 * k => Some(j - k),
                _ => None,
            }
        };
        // Acceleration of segment i at its start (u = 0) or end (u = 1).
        let accel = |i: usize, u: f64| -> Vec<(usize, f64)> {
            let w = hermite_weights(u, t[i + 1] - t[i])[2];
            vec![
                (i, w[0]),
                (k + 1 + i, w[1]),
                (i + 1, w[2]),
                (k + 2 + i, w[3]),
            ]
        };
        let mut rows = vec![accel(0, 0.0)];
        for i in 1..k {
            let mut row = accel(i - 1, 1.0);
            row.extend(accel(i, 0.0).into_iter().map(|(j, w)| (j, -w)));
            rows.push(row);
        }
        rows.push(accel(k - 1, 1.0));
        let n = k + 1;
        let (mut a, mut b) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for (r, row) in rows.iter().enumerate() {
            let mut dense = vec![0.0; n];
            let mut rhs: Vec<f64> = cases
                .iter()
                .map(|(ends, _)| match r {
                    0 => ends[0][2],
                    r if r == k => ends[1][2],
                    _ => 0.0,
                })
                .collect();
            for &(j, w) in row {
                match unknown(j) {
                    Some(u) => dense[u] += w,
                    None => {
                        for (x, known) in rhs.iter_mut().zip(&knowns) {
                            *x -= w * known[j];
                        }
                    }
                }
            }
            a.push(dense);
            b.push(rhs);
        }
        let x = solve_dense_many(a, b);
        knowns
            .into_iter()
            .enumerate()
            .map(|(c, mut v)| {
                v[1] = x[0][c];
                v[k - 1] = x[1][c];
                for i in 1..k {
                    v[k + 1 + i] = x[i + 1][c];
                }
                v
            })
            .collect()
    }

    /// Coordinate `c`'s knot values and slopes (as [`Self::solve`] orders
    /// them) for its free values `f`: the family is affine in `f`.
    fn values(&self, c: usize, f: &[f64]) -> Vec<f64> {
        self.offsets[c]
            .iter()
            .zip(&self.basis)
            .map(|(a, b)| a + b.iter().zip(f).map(|(b, x)| b * x).sum::<f64>())
            .collect()
    }

    fn piece(&self, c: usize, f: &[f64]) -> Piecewise {
        let vs = self.values(c, f);
        let (v, s) = vs.split_at(self.knots() + 1);
        Piecewise::hermite(&self.t, v, s)
    }

    fn pieces(&self, p: &[f64]) -> [Piecewise; 2] {
        let (fx, fy) = p.split_at(self.free());
        [self.piece(0, fx), self.piece(1, fy)]
    }

    /// `∫ẍ² dt + ∫ÿ² dt` over the transition (exact: the curvature is
    /// linear on each piece).
    fn energy(&self, p: &[f64]) -> f64 {
        let nf = self.free();
        let k = self.knots();
        let mut e = 0.0;
        for c in 0..2 {
            let vs = self.values(c, &p[c * nf..(c + 1) * nf]);
            for i in 0..k {
                let h = self.t[i + 1] - self.t[i];
                let idx = [i, k + 1 + i, i + 1, k + 2 + i];
                let curvature = |u: f64| {
                    let w = hermite_weights(u, h)[2];
                    w.iter().zip(&idx).map(|(wj, &j)| wj * vs[j]).sum::<f64>()
                };
                let (ca, cb) = (curvature(0.0), curvature(1.0));
                // ∫ of the linear curvature: h(A² + AB + B²)/3.
                e += h * (ca * ca + ca * cb + cb * cb) / 3.0;
            }
        }
        e
    }
}

impl Problem for Transition<'_> {
    fn point(&self, p: Vec<f64>) -> Result<Point> {
        let lin = self.linearise(&p)?;
        let margin = lin.iter().map(|l| l.d).fold(f64::INFINITY, f64::min);
        let objective = margin - self.options.smoothness_weight * self.energy(&p);
        lock(&self.linearised).trial = Some((p.clone(), lin));
        Ok(Point {
            p,
            margin,
            objective,
        })
    }

    fn step(&self, x: &Point, radius: f64) -> Result<(Vec<f64>, f64, String, bool)> {
        let nf = self.free();
        let n = 2 * nf;
        let kept = lock(&self.linearised).at(&x.p);
        let lin = match kept {
            Some(lin) => lin,
            None => {
                let lin = self.linearise(&x.p)?;
                lock(&self.linearised).current = Some((x.p.clone(), lin.clone()));
                lin
            }
        };
        // Per half-plane: its gap, and the most its linear model moves
        // per unit of trust radius, the 1-norm of ∂gap/∂p (the ZMP's
        // gradient in (x, ẋ, ẍ, y, ẏ, ÿ) times both coordinates' local rows).
        let local = &self.local;
        let norm = |i: usize, g: &[f64; 6]| -> f64 {
            let l = &local[i];
            let mut sum = 0.0;
            for c in 0..2 {
                for ((r0, r1), r2) in l[0].iter().zip(&l[1]).zip(&l[2]) {
                    sum += (g[3 * c] * r0 + g[3 * c + 1] * r1 + g[3 * c + 2] * r2).abs();
                }
            }
            sum
        };
        let rows: Vec<Vec<(f64, f64)>> = lin
            .par_iter()
            .enumerate()
            .map(|(i, l)| l.gaps.iter().map(|(gap, g)| (*gap, norm(i, g))).collect())
            .collect();
        // A half-plane whose gap stays above the best reachable `s` over the
        // whole trust region never binds, and is left out.
        let upper_bound = rows
            .iter()
            .flatten()
            .map(|(gap, a)| gap + a * radius)
            .fold(f64::INFINITY, f64::min);
        let w = self.options.smoothness_weight;
        // The QP in every knot's value and slope (the C² conditions as
        // equalities): each row then touches one segment's four entries
        // per coordinate, and the KKT system stays sparse.
        let k = self.knots();
        let m = 2 * (k + 1);
        let nv = 2 * m;
        let value = |c: usize, j: usize| c * m + j;
        let slope = |c: usize, j: usize| c * m + k + 1 + j;
        // Segment i's (v_i, s_i, v_{i+1}, s_{i+1}) of coordinate c.
        let entries =
            |c: usize, i: usize| [value(c, i), slope(c, i), value(c, i + 1), slope(c, i + 1)];
        let vs: Vec<(Vec<f64>, Vec<f64>)> = (0..2)
            .map(|c| {
                let mut v = self.values(c, &x.p[c * nf..(c + 1) * nf]);
                let s = v.split_off(k + 1);
                (v, s)
            })
            .collect();
        let mut qp = Qp::new(nv + 1);
        for (c, (v, sl)) in vs.iter().enumerate() {
            for i in 0..k {
                let h = self.t[i + 1] - self.t[i];
                let idx = entries(c, i);
                let at = [v[i], sl[i], v[i + 1], sl[i + 1]];
                let curvature = |u: f64| {
                    let wts = hermite_weights(u, h)[2];
                    (wts.iter().zip(&at).map(|(w, x)| w * x).sum::<f64>(), wts)
                };
                let ((ca, ga), (cb, gb)) = (curvature(0.0), curvature(1.0));
                for r in 0..4 {
                    qp.q[idx[r]] +=
                        w * h * (2.0 * ca * ga[r] + cb * ga[r] + ca * gb[r] + 2.0 * cb * gb[r])
                            / 3.0;
                    for q in 0..4 {
                        qp.p[idx[r]][idx[q]] += w
                            * h
                            * (2.0 * ga[r] * ga[q]
                                + ga[r] * gb[q]
                                + gb[r] * ga[q]
                                + 2.0 * gb[r] * gb[q])
                            / 3.0;
                    }
                }
            }
            for j in 2..k - 1 {
                qp.p[value(c, j)][value(c, j)] += PROXIMAL;
            }
            // The ends stay put; C² at the inner knots and the end
            // curvatures keep their values.
            for e in [value(c, 0), slope(c, 0), value(c, k), slope(c, k)] {
                qp.equalities.push(vec![(e, 1.0)]);
            }
            let accel = |i: usize, u: f64, sign: f64| {
                let wts = hermite_weights(u, self.t[i + 1] - self.t[i])[2];
                entries(c, i)
                    .into_iter()
                    .zip(wts)
                    .map(move |(e, w)| (e, sign * w))
            };
            qp.equalities.push(accel(0, 0.0, 1.0).collect());
            qp.equalities.push(accel(k - 1, 1.0, 1.0).collect());
            for i in 1..k {
                qp.equalities
                    .push(accel(i - 1, 1.0, 1.0).chain(accel(i, 0.0, -1.0)).collect());
            }
        }
        qp.q[nv] = -1.0;
        qp.epigraph = Some(nv);
        qp.solver = self.options.solver;
        // Instant i's row over both coordinates' segment entries, for
        // weights `g` of (x, ẋ, ẍ, y, ẏ, ÿ).
        let local_row = |i: usize, g: [f64; 6], orders: usize| {
            let t = self.instants[i].t;
            let seg = self.segment(t);
            let h = self.t[seg + 1] - self.t[seg];
            let wts = hermite_weights((t - self.t[seg]) / h, h);
            // Room for a half-plane's `s` entry too.
            let mut row = Vec::with_capacity(9);
            for c in 0..2 {
                for (r, e) in entries(c, seg).into_iter().enumerate() {
                    let a: f64 = (0..orders).map(|o| g[3 * c + o] * wts[o][r]).sum();
                    row.push((e, a));
                }
            }
            row
        };
        for (i, (l, plane_rows)) in lin.iter().zip(&rows).enumerate() {
            for (j, ((gap, a), (_, g))) in plane_rows.iter().zip(&l.gaps).enumerate() {
                if gap - a * radius <= upper_bound {
                    // gap + a·δ ≥ s.
                    let mut row: Vec<(usize, f64)> = local_row(i, *g, 3)
                        .into_iter()
                        .map(|(e, v)| (e, -v))
                        .collect();
                    row.push((nv, 1.0));
                    let key = row_key(HALF_PLANE, self.first_instant + i, j);
                    qp.keyed_sparse_row(key, row, *gap);
                }
            }
            let b0 = &self.local[i][0];
            for (j, &(len, [dx, dy])) in l.legs.iter().enumerate() {
                let reach: f64 = b0.iter().map(|r| r.abs()).sum::<f64>() * (dx.abs() + dy.abs());
                if len + reach * radius >= self.reach_limit {
                    qp.keyed_sparse_row(
                        row_key(REACH, self.first_instant + i, j),
                        local_row(i, [dx, 0.0, 0.0, dy, 0.0, 0.0], 1),
                        self.reach_limit - len,
                    );
                }
            }
        }
        for c in 0..2 {
            for j in 2..k - 1 {
                let key = |sign| row_key(TRUST, value(c, j), sign);
                qp.keyed_sparse_row(key(0), vec![(value(c, j), 1.0)], radius);
                qp.keyed_sparse_row(key(1), vec![(value(c, j), -1.0)], radius);
            }
        }
        qp.warm = lock(&self.warm).clone();
        let sol = qp.solve();
        *lock(&self.warm) = sol.active.clone();
        if !sol.usable {
            return Ok((vec![0.0; n], 0.0, sol.status, false));
        }
        let delta: Vec<f64> = (0..2)
            .flat_map(|c| (2..k - 1).map(move |j| (c, j)))
            .map(|(c, j)| sol.x[value(c, j)])
            .collect();
        let t_gain = sol.x[nv];
        let trial: Vec<f64> = x.p.iter().zip(&delta).map(|(a, b)| a + b).collect();
        // The gain the model predicts, measured in the model: outside the
        // polygon its smallest gap is above the true signed distance, and a
        // gain counted from the true value would never be realised.
        let model_now = rows
            .iter()
            .flatten()
            .map(|(gap, _)| *gap)
            .fold(f64::INFINITY, f64::min);
        let energy_now = x.margin - x.objective;
        let predicted = (t_gain - w * self.energy(&trial)) - (model_now - energy_now);
        Ok((delta, predicted, sol.status, true))
    }
}

/// The knots of a transition on `boundaries`: each segment cut into equal
/// pieces no longer than `T_c / 8`, at least [`MIN_PIECES`] of them. A
/// boundary within [`KNOT_TOLERANCE`] of the last knot (a heel-off delay of
/// almost 0 or almost `T_d`) is dropped, as the walk's instants snap; the
/// transition's last boundary replaces the knot it is near instead.
fn knots(boundaries: &[f64], tc: f64, min_pieces: impl Fn(f64) -> f64) -> Vec<f64> {
    let longest = tc / PIECES_PER_PERIOD;
    let mut t = vec![boundaries[0]];
    for (i, &b) in boundaries.iter().enumerate().skip(1) {
        let a = *t.last().expect("the first boundary is a knot");
        if b - a <= KNOT_TOLERANCE {
            if i == boundaries.len() - 1 && t.len() > 1 {
                *t.last_mut().expect("checked") = b;
            }
            continue;
        }
        let pieces = ((b - a) / longest - 1e-9).ceil().max(min_pieces(a)) as usize;
        for j in 1..pieces {
            t.push(a + (b - a) * j as f64 / pieces as f64);
        }
        t.push(b);
    }
    t
}

/// The SQP on the knots `t` over `instants` of the hip whose C² pieces
/// are `x0`, `y0` (held by the family), and its start point (their values
/// at the free knots).
fn transition<'a>(
    stage: &'a SpatialStage,
    t: Vec<f64>,
    instants: Vec<&'a SpatialInstant>,
    [x0, y0]: [&Piecewise; 2],
    options: &Options,
) -> (Transition<'a>, Vec<f64>) {
    let k = t.len() - 1;
    let end_state = |p: &Piecewise, at: f64| {
        let j = p.eval(at);
        [j.v, j.d, j.dd]
    };
    let ends: Ends = [x0, y0].map(|p| [end_state(p, t[0]), end_state(p, t[k])]);
    let guess = |c: usize, at: f64| [x0, y0][c].eval(at).v;
    transition_with(stage, t, instants, ends, guess, options)
}

/// [`transition`] with its ends given and its start point the family's
/// values at the free knots of `guess(coordinate, t)`.
fn transition_with<'a>(
    stage: &'a SpatialStage,
    t: Vec<f64>,
    instants: Vec<&'a SpatialInstant>,
    ends: Ends,
    guess: impl Fn(usize, f64) -> f64,
    options: &Options,
) -> (Transition<'a>, Vec<f64>) {
    let model = stage.model();
    let k = t.len() - 1;
    let nf = k - 3;
    // The solve is affine in `f`: both ends' members at `f = 0`, and the
    // columns for unit `f` less the first (with coordinate x's ends; the
    // linear part does not depend on them).
    let zeros = vec![0.0; nf];
    let units: Vec<Vec<f64>> = (0..nf)
        .map(|j| (0..nf).map(|i| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    let cases: Vec<(&[[f64; 3]; 2], &[f64])> = [(&ends[0], &zeros[..]), (&ends[1], &zeros[..])]
        .into_iter()
        .chain(units.iter().map(|f| (&ends[0], &f[..])))
        .collect();
    let mut members = Transition::solve(&t, &cases);
    let cols: Vec<Vec<f64>> = members
        .split_off(2)
        .into_iter()
        .map(|c| c.iter().zip(&members[0]).map(|(c, a)| c - a).collect())
        .collect();
    let offsets: [Vec<f64>; 2] = members.try_into().expect("two ends' members");
    let basis = (0..offsets[0].len())
        .map(|r| cols.iter().map(|c| c[r]).collect())
        .collect();
    let (lt, ls) = (model.robot.thigh.length, model.robot.shin.length);
    let mut problem = Transition {
        stage,
        instants,
        t,
        offsets,
        basis,
        local: Vec::new(),
        options: *options,
        reach_limit: (lt + ls) * (1.0 - REACH_MARGIN),
        warm: Default::default(),
        linearised: Default::default(),
        first_instant: 0,
    };
    problem.local = problem
        .instants
        .iter()
        .map(|inst| {
            let i = problem.segment(inst.t);
            let h = problem.t[i + 1] - problem.t[i];
            let w = hermite_weights((inst.t - problem.t[i]) / h, h);
            let idx = [i, k + 1 + i, i + 1, k + 2 + i];
            let basis = &problem.basis;
            w.map(|wo| {
                (0..nf)
                    .map(|c| wo.iter().zip(&idx).map(|(w, &j)| w * basis[j][c]).sum())
                    .collect()
            })
        })
        .collect();
    let start = (0..2)
        .flat_map(|c| problem.t[2..k - 1].iter().map(move |&t| (c, t)))
        .map(|(c, t)| guess(c, t))
        .collect();
    (problem, start)
}

/// One transition of the walk shaped from its C² pieces: the best pieces
/// found and why the SQP stopped.
fn shape(
    stage: &SpatialStage,
    walk: &Walk,
    phase: Phase,
    pieces: [&Piecewise; 2],
    options: &Options,
    stop: Stop,
) -> Result<([Piecewise; 2], Status)> {
    let t = knots(
        &walk.transition_boundaries(phase),
        stage.model().gait.step_period,
        |_| MIN_PIECES,
    );
    let instants = stage.walk_instants(walk, phase);
    let (problem, start) = transition(stage, t, instants.iter().collect(), pieces, options);
    let x = problem.point(start)?;
    let (best, _, status) = trust_region(&problem, x, options, stop)?;
    Ok((problem.pieces(&best.p), status))
}

/// The walk and its lateral hip with both transitions shaped on their
/// phases' 3-D margins (docs/walk.md §7).
pub fn shape_transitions(
    stage: &SpatialStage,
    walk: Walk,
    sway: WalkSway,
    options: &Options,
    stop: Stop,
) -> Result<(Walk, WalkSway)> {
    let (xs, xe) = walk.transitions();
    let (ys, ye) = sway.transitions();
    let ([x_start, y_start], _) = shape(stage, &walk, Phase::Start, [xs, ys], options, stop)?;
    let ([x_end, y_end], _) = shape(stage, &walk, Phase::End, [xe, ye], options, stop)?;
    Ok((
        walk.with_transitions(x_start, x_end),
        sway.with_transitions(y_start, y_end),
    ))
}

/// A footstep walk's hip pieces are at most `T_c/4` long, and the
/// intervals of the steps that leave and reach rest have at least six: the
/// 90° turn of `plan::footsteps`' targets gives +43.7 mm in 79 s with
/// §11's transitions' `T_c/8` and twelve, +37.0 mm in 13.6 s with these,
/// +29.5 mm in 6.5 s with `T_c/2` and four (docs/performance.md).
const FOOTSTEP_PIECES: f64 = 1.0;
const LEAVING_PIECES: f64 = 6.0;

/// A footstep walk's hip optimised on its whole 3-D margin (docs/model.md
/// §12): §11's SQP over the C² splines from rest to rest on the feet's
/// phase boundaries, started from the walk's own hip.
pub fn optimise_footstep_walk(
    stage: &SpatialStage,
    walk: FootstepWalk,
    options: &Options,
    stop: Stop,
) -> Result<(FootstepWalk, Status)> {
    let (boundaries, [a, b]) = walk.hip_boundaries();
    let t = knots(
        &boundaries,
        FOOTSTEP_PIECES * stage.model().gait.step_period,
        |s| {
            if s < a - KNOT_TOLERANCE || s >= b - KNOT_TOLERANCE {
                LEAVING_PIECES
            } else {
                1.0
            }
        },
    );
    let instants = walk.spatial_instants();
    let instants = instants.iter().map(|(_, i)| i).collect();
    let [x0, y0] = walk.hip_pieces();
    let (problem, start) = transition(stage, t, instants, [x0, y0], options);
    let solved = problem
        .point(start)
        .and_then(|x| trust_region(&problem, x, options, stop));
    let (best, _, status) = solved.map_err(|e| walk.name_footstep(e))?;
    let hip = problem.pieces(&best.p);
    Ok((walk.with_hip(hip), status))
}

/// A continuation found by [`optimise_continuation`].
pub(crate) struct Continuation {
    /// The walk with the continuation's hip.
    pub walk: FootstepWalk,
    pub status: Status,
    /// The instants' rows active in its last QP: the next call's guess.
    pub rows: Vec<u64>,
    /// Its report, each instant's distance and gaps taken from the SQP's
    /// linearisations at its hip instead of scored again.
    pub report: WalkReport,
}

/// Where a continuation's SQP starts: the hip it is moved from, the rows
/// a previous answer's last QP had active (its first QP's guess), and the
/// continuation's instants (built once, for the SQP and the report) with
/// the walk's index of the first.
pub struct Guess<'a> {
    pub hip: &'a [Piecewise; 2],
    pub rows: &'a [u64],
    pub(crate) instants: &'a [(Instant, &'a SpatialInstant)],
    pub(crate) first_instant: usize,
}

/// How far apart (m) the start point's gaps at the previous answer's
/// active half-planes may be for the start to count as that answer's
/// optimum. Measured on the quarter turn's warm replans: 0.5–1.6 µm where
/// the first step finds no gain, 0.1–2 mm where the loop takes a step.
const BALANCED: f64 = 1e-5;

/// Whether the linearisation `lin` (its first instant keyed
/// `first_instant`) holds the half-planes of `rows`, at least one, at gaps
/// within [`BALANCED`] of each other: the start is then (nearly) the vertex
/// of the QP those rows came from, and the first step is expected to end
/// the loop.
fn balanced(lin: &[SpatialLinearisation], first_instant: usize, rows: &[u64]) -> bool {
    let gaps = rows.iter().filter_map(|&k| {
        let (i, j) = half_plane_of(k)?;
        Some(lin.get(i.checked_sub(first_instant)?)?.gaps.get(j)?.0)
    });
    let (lo, hi) = gaps.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), g| {
        (lo.min(g), hi.max(g))
    });
    lo <= hi && hi - lo <= BALANCED
}

/// A footstep walk's continuation from `t0` (docs/model.md §12,
/// *Replanning*): the family on the knots from `t0` to `t_e` with the
/// hip's value, rate and acceleration `start` at `t0` per coordinate and
/// `guess.hip`'s rest at `t_e`, optimised from `guess.hip` moved onto
/// `start` by [`quintic_return`] over `[t0, t0 + T_c/2]`; and its report
/// (with `series` when asked).
pub(crate) fn optimise_continuation(
    stage: &SpatialStage,
    walk: FootstepWalk,
    (t0, start): (f64, [[f64; 3]; 2]),
    guess: Guess,
    options: &Options,
    series: bool,
    stop: Stop,
) -> Result<Continuation> {
    let reference = guess.hip;
    let tc = stage.model().gait.step_period;
    let (boundaries, [_, b]) = walk.hip_boundaries();
    let mut from = vec![t0];
    from.extend(boundaries.into_iter().filter(|&s| s > t0 + tc / 16.0));
    let t = knots(&from, FOOTSTEP_PIECES * tc, |s| {
        if s >= b - KNOT_TOLERANCE {
            LEAVING_PIECES
        } else {
            1.0
        }
    });
    let te = walk.duration();
    let rest = |c: usize| {
        let j = reference[c].eval(te);
        [j.v, j.d, j.dd]
    };
    let ends: Ends = [0, 1].map(|c| [start[c], rest(c)]);
    let to = (t0 + 0.5 * tc).min(te);
    let offset = [0, 1].map(|c| {
        let r = reference[c].eval(t0);
        [start[c][0] - r.v, start[c][1] - r.d, start[c][2] - r.dd]
    });
    let moved =
        |c: usize, at: f64| reference[c].eval(at).v + quintic_return(at, t0, to, offset[c]).v;
    let instants = guess.instants.iter().map(|(_, s)| *s).collect();
    let (mut problem, p) = transition_with(stage, t, instants, ends, moved, options);
    problem.first_instant = guess.first_instant;
    *lock(&problem.warm) = guess.rows.to_vec();
    let start = problem.point(p).map_err(|e| walk.name_footstep(e))?;
    let walk = walk.with_hip(problem.pieces(&start.p));
    let report_at = |walk: &FootstepWalk,
                     linearised: Option<&[SpatialLinearisation]>,
                     abandoned: Option<&AtomicBool>| {
        walk.evaluate_instants(stage, t0, (guess.instants, linearised), series, abandoned)
    };
    // The report at the start point beside the first step when the loop
    // is expected to end there: the start balances the previous answer's
    // rows. Otherwise the report would only slow the loop's first QP
    // (two busy cores run each slower here) and be thrown away.
    let at_start = lock(&problem.linearised).at(&start.p);
    let expected = at_start
        .as_deref()
        .is_some_and(|lin| balanced(lin, guess.first_instant, guess.rows));
    let (best, status, early) = trust_region_beside(&problem, start, options, stop, |abandoned| {
        if !expected {
            return Ok(None);
        }
        report_at(
            &walk,
            at_start.as_deref().map(Vec::as_slice),
            Some(abandoned),
        )
    })
    .map_err(|e| walk.name_footstep(e))?;
    let (walk, report) = match early.transpose()?.flatten() {
        Some(report) => (walk, report),
        None => {
            let walk = walk.with_hip(problem.pieces(&best.p));
            let linearised = lock(&problem.linearised).at(&best.p);
            let report = report_at(&walk, linearised.as_deref().map(Vec::as_slice), None)?;
            (
                walk,
                report.expect("a report without a flag is never abandoned"),
            )
        }
    };
    let mut rows = problem.warm.into_inner().unwrap_or_else(|e| e.into_inner());
    rows.retain(|&k| instant_row(k));
    Ok(Continuation {
        walk,
        status,
        rows,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lateral::{Lateral, LateralKnots};
    use crate::model::lateral::{LateralSpec, LinkOverrides};
    use crate::model::Model;
    use crate::model::{HipKnots, Preset, Robot, Sampling};
    use crate::motion::hip::HipTrajectory;
    use crate::motion::sway::Sway;

    /// Each instant's gaps move with the free values as the local rows
    /// say: central differences of the true ZMP against the model.
    #[test]
    fn the_linear_model_matches_central_differences() {
        for preset in [Preset::PaperFig7, Preset::PaperFig8] {
            let model = Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap();
            let lateral = Lateral::new(
                &model.robot,
                LateralSpec::default(),
                LinkOverrides::default(),
            )
            .unwrap();
            let stage = SpatialStage::new(&model, &lateral).unwrap();
            let gait = &model.gait;
            let hip = HipTrajectory::two_knot(
                gait,
                HipKnots {
                    x_sd: 0.17,
                    x_ed: 0.3,
                },
            );
            let sway = Sway::two_knot(
                gait,
                LateralKnots {
                    y_s: -0.025,
                    y_e: 0.03,
                },
            );
            let walk = Walk::new(&model, &hip, 2);
            let walk_sway = walk.sway(&sway);
            for phase in [Phase::Start, Phase::End] {
                let (xs, xe) = walk.transitions();
                let (ys, ye) = walk_sway.transitions();
                let pieces = if phase == Phase::Start {
                    [xs, ys]
                } else {
                    [xe, ye]
                };
                let t = knots(&walk.transition_boundaries(phase), 0.9, |_| MIN_PIECES);
                let instants = stage.walk_instants(&walk, phase);
                let (problem, p) = transition(
                    &stage,
                    t,
                    instants.iter().collect(),
                    pieces,
                    &Options::default(),
                );
                let n = p.len();
                let [px, py] = problem.pieces(&p);
                let h = 1e-6;
                for (i, inst) in problem.instants.iter().enumerate().step_by(5) {
                    let lin = stage
                        .linearise_at(inst, px.eval(inst.t), py.eval(inst.t))
                        .unwrap();
                    for k in (0..n).step_by(3) {
                        let gaps = |e: f64| {
                            let mut q = p.clone();
                            q[k] += e;
                            let [qx, qy] = problem.pieces(&q);
                            stage
                                .linearise_at(inst, qx.eval(inst.t), qy.eval(inst.t))
                                .unwrap()
                                .gaps
                        };
                        let (up, down) = (gaps(h), gaps(-h));
                        let (c, nf) = (k / problem.free(), problem.free());
                        for (j, (_, g)) in lin.gaps.iter().enumerate() {
                            let fd = (up[j].0 - down[j].0) / (2.0 * h);
                            let model: f64 = (0..3)
                                .map(|o| g[3 * c + o] * problem.local[i][o][k % nf])
                                .sum();
                            assert!(
                                (fd - model).abs() < 1e-5 * (1.0 + fd.abs()),
                                "{preset:?} {phase:?} t {} var {k}: {fd} vs {model}",
                                inst.t
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_family_holds_its_ends_and_is_c2() {
        let t = knots(&[0.0, 0.18, 0.9, 1.08, 1.8], 0.9, |_| MIN_PIECES);
        let ends = [[0.05, 0.0, 0.0], [0.4, 0.3, -1.2]];
        let f: Vec<f64> = (0..t.len() - 4).map(|j| 0.05 + 0.02 * j as f64).collect();
        let k = t.len() - 1;
        let vs = Transition::solve(&t, &[(&ends, &f[..])]).remove(0);
        let (v, s) = vs.split_at(k + 1);
        let p = Piecewise::hermite(&t, v, s);
        let a = p.eval_segment(0, t[0]);
        let b = p.eval_segment(k - 1, t[k]);
        for (j, e) in [(a, ends[0]), (b, ends[1])] {
            assert!((j.v - e[0]).abs() < 1e-12 && (j.d - e[1]).abs() < 1e-10);
            assert!((j.dd - e[2]).abs() < 1e-8, "{} vs {}", j.dd, e[2]);
        }
        for (i, &ti) in t.iter().enumerate().take(k).skip(1) {
            let (l, r) = (p.eval_segment(i - 1, ti), p.eval_segment(i, ti));
            assert!((l.v - r.v).abs() < 1e-12 && (l.d - r.d).abs() < 1e-10);
            assert!((l.dd - r.dd).abs() < 1e-8, "curvature at {ti}");
        }
        for (j, &x) in f.iter().enumerate() {
            assert!((p.eval(t[j + 2]).v - x).abs() < 1e-12);
        }
    }

    #[test]
    fn boundaries_closer_than_the_knot_tolerance_merge() {
        for b in [
            vec![0.0, 1e-300, 0.18, 0.9, 0.9 + 1e-12, 1.08 - 1e-13, 1.08, 1.8],
            vec![0.0, 0.18, 0.9, 1.08, 1.8 - 1e-12, 1.8],
        ] {
            let t = knots(&b, 0.9, |_| MIN_PIECES);
            assert!(t.windows(2).all(|w| w[1] - w[0] > 1e-3), "{t:?}");
            assert_eq!((t[0], *t.last().unwrap()), (0.0, 1.8));
            assert_eq!(t.len(), 1 + 4 * 12);
        }
    }

    #[test]
    fn pieces_are_at_most_an_eighth_of_a_period_and_twelve_per_phase() {
        let t = knots(&[0.0, 0.18, 0.9, 1.08, 1.8], 0.9, |_| MIN_PIECES);
        assert!(t.windows(2).all(|w| w[1] - w[0] <= 0.9 / 8.0 + 1e-12));
        assert_eq!(t.len(), 1 + 4 * 12);
    }
}

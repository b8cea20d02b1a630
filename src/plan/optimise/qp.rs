//! The SQP's QPs: dense data in, solution out.
//!
//! Problems here are small (a few dozen variables, a few hundred rows). An
//! SQP step's QP maximises an epigraph variable `s`, and the dense
//! active-set method of `active_set` solves it exactly; Clarabel
//! (an interior point, the reference) solves what that method declines, and
//! every QP when [`Solver::Clarabel`] is asked for. Every constraint is a
//! row `a·x ≤ b` (Clarabel's nonnegative cone on the slack `b − a·x`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Which method solves the SQP's QPs (docs/model.md §9, *The QP solver*).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// The dense active-set method, with Clarabel for what it declines.
    #[default]
    ActiveSet,
    /// Clarabel alone (the reference).
    Clarabel,
}

/// `minimise ½ xᵀPx + qᵀx  subject to  e_r·x = 0,  a_r·x ≤ b_r`.
#[derive(Debug, Clone, PartialEq)]
pub struct Qp {
    /// Symmetric `P`, dense, `n × n` (only its upper triangle is passed on).
    pub p: Vec<Vec<f64>>,
    pub q: Vec<f64>,
    /// Homogeneous equalities `e_r·x = 0`, sparse: `(column, value)`.
    pub equalities: Vec<Vec<(usize, f64)>>,
    /// Rows `(a_r, b_r)`.
    pub rows: Vec<(Vec<f64>, f64)>,
    /// Rows `a·x ≤ b` given by their nonzero entries, after `rows`.
    pub sparse_rows: Vec<(Vec<(usize, f64)>, f64)>,
    /// A key per row of `rows` and of `sparse_rows` ([`UNKEYED`] for none):
    /// what names a row from one SQP step's QP to the next.
    pub row_keys: Vec<u64>,
    pub sparse_keys: Vec<u64>,
    /// Keys of the rows guessed active (the last step's active set): the
    /// active-set method starts from them.
    pub warm: Vec<u64>,
    /// The epigraph variable `s` (no curvature, no equality entries,
    /// `q_s < 0`), which lets the active-set method start.
    pub epigraph: Option<usize>,
    pub solver: Solver,
}

#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    pub x: Vec<f64>,
    /// Clarabel's status, e.g. `"Solved"`.
    pub status: String,
    /// True when the solution can be used (`Solved` or `AlmostSolved`).
    pub usable: bool,
    /// The keys of the rows active at the solution (the active-set method's;
    /// empty from Clarabel).
    pub active: Vec<u64>,
}

/// The key of a row that has none.
pub const UNKEYED: u64 = u64::MAX;

impl Qp {
    pub fn new(n: usize) -> Qp {
        Qp {
            p: vec![vec![0.0; n]; n],
            q: vec![0.0; n],
            equalities: Vec::new(),
            rows: Vec::new(),
            sparse_rows: Vec::new(),
            row_keys: Vec::new(),
            sparse_keys: Vec::new(),
            warm: Vec::new(),
            epigraph: None,
            solver: Solver::default(),
        }
    }

    /// A row `a·x ≤ b` by its nonzero entries.
    pub fn sparse_row(&mut self, a: Vec<(usize, f64)>, b: f64) {
        self.keyed_sparse_row(UNKEYED, a, b);
    }

    pub fn keyed_sparse_row(&mut self, key: u64, a: Vec<(usize, f64)>, b: f64) {
        self.sparse_rows.push((a, b));
        self.sparse_keys.push(key);
    }

    pub fn row(&mut self, a: Vec<f64>, b: f64) {
        self.keyed_row(UNKEYED, a, b);
    }

    pub fn keyed_row(&mut self, key: u64, a: Vec<f64>, b: f64) {
        self.rows.push((a, b));
        self.row_keys.push(key);
    }

    pub fn solve(&self) -> QpSolution {
        if let (Solver::ActiveSet, Some(s)) = (self.solver, self.epigraph) {
            if let Some((x, active)) = super::active_set::solve(self, s) {
                return QpSolution {
                    x,
                    status: "Solved".to_string(),
                    usable: true,
                    active,
                };
            }
        }
        self.solve_clarabel()
    }

    /// Clarabel's solution.
    pub fn solve_clarabel(&self) -> QpSolution {
        let n = self.q.len();
        let upper = csc(n, n, |r, c| if r <= c { self.p[r][c] } else { 0.0 });
        let eq = self.equalities.len();
        let dense = eq + self.rows.len();
        // Row by row (the dense rows are stored so), as (column, row, value).
        let mut entries: Vec<(usize, usize, f64)> = Vec::new();
        for (r, e) in self.equalities.iter().enumerate() {
            entries.extend(e.iter().map(|&(c, v)| (c, r, v)));
        }
        for (r, (row, _)) in self.rows.iter().enumerate() {
            entries.extend(
                row.iter()
                    .enumerate()
                    .filter(|(_, v)| **v != 0.0)
                    .map(|(c, &v)| (c, eq + r, v)),
            );
        }
        for (r, (row, _)) in self.sparse_rows.iter().enumerate() {
            entries.extend(row.iter().map(|&(c, v)| (c, dense + r, v)));
        }
        let a = triplets(dense + self.sparse_rows.len(), n, entries);
        let b: Vec<f64> = std::iter::repeat_n(0.0, eq)
            .chain(self.rows.iter().map(|r| r.1))
            .chain(self.sparse_rows.iter().map(|r| r.1))
            .collect();
        let mut cones = Vec::with_capacity(2);
        if eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(eq));
        }
        cones.push(SupportedConeT::NonnegativeConeT(
            self.rows.len() + self.sparse_rows.len(),
        ));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .expect("static solver settings are valid");
        let mut solver = match DefaultSolver::new(&upper, &self.q, &a, &b, &cones, settings) {
            Ok(s) => s,
            Err(e) => {
                return QpSolution {
                    x: vec![0.0; n],
                    status: format!("SetupError({e})"),
                    usable: false,
                    active: Vec::new(),
                }
            }
        };
        solver.solve();
        let status = solver.solution.status;
        QpSolution {
            x: solver.solution.x.clone(),
            status: format!("{status:?}"),
            usable: matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved),
            active: Vec::new(),
        }
    }
}

/// Column-compressed copy of the nonzeros of an `m × n` matrix given by entry.
/// The `m × n` matrix of `(column, row, value)` entries, duplicates summed.
fn triplets(m: usize, n: usize, mut entries: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    entries.sort_by_key(|&(c, r, _)| (c, r));
    let mut colptr = vec![0; n + 1];
    let mut rowval: Vec<usize> = Vec::with_capacity(entries.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(entries.len());
    let mut last = None;
    for (c, r, v) in entries {
        if last == Some((c, r)) {
            *nzval.last_mut().expect("a previous entry") += v;
            continue;
        }
        last = Some((c, r));
        rowval.push(r);
        nzval.push(v);
        colptr[c + 1] = rowval.len();
    }
    for c in 1..=n {
        colptr[c] = colptr[c].max(colptr[c - 1]);
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

fn csc(m: usize, n: usize, at: impl Fn(usize, usize) -> f64) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for c in 0..n {
        for r in 0..m {
            let v = at(r, c);
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_onto_a_box_is_exact() {
        // min ½‖x − c‖² s.t. x ≤ u: x = min(c, u).
        let (c, u) = ([0.3, -1.0, 2.0], [1.0, -2.0, 1.5]);
        let mut qp = Qp::new(3);
        for k in 0..3 {
            qp.p[k][k] = 1.0;
            qp.q[k] = -c[k];
            let mut a = vec![0.0; 3];
            a[k] = 1.0;
            qp.row(a, u[k]);
        }
        let s = qp.solve();
        assert!(s.usable, "{}", s.status);
        for k in 0..3 {
            assert!((s.x[k] - c[k].min(u[k])).abs() < 1e-7, "{:?}", s.x);
        }
    }

    #[test]
    fn max_min_of_two_lines_in_a_box() {
        // max s s.t. s ≤ 1 + 2δ, s ≤ 3 − δ, |δ| ≤ 5: δ = 2/3, s = 7/3.
        let mut qp = Qp::new(2);
        qp.q[1] = -1.0;
        qp.row(vec![-2.0, 1.0], 1.0);
        qp.row(vec![1.0, 1.0], 3.0);
        qp.row(vec![1.0, 0.0], 5.0);
        qp.row(vec![-1.0, 0.0], 5.0);
        let s = qp.solve();
        assert!(s.usable);
        assert!((s.x[0] - 2.0 / 3.0).abs() < 1e-7 && (s.x[1] - 7.0 / 3.0).abs() < 1e-7);
    }

    #[test]
    fn infeasible_problems_are_reported_not_used() {
        let mut qp = Qp::new(1);
        qp.row(vec![1.0], -1.0);
        qp.row(vec![-1.0], -1.0);
        let s = qp.solve();
        assert!(!s.usable);
        assert!(s.status.contains("Infeasible"), "{}", s.status);
    }
}

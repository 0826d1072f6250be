//! The convex QP subproblem of each SQP iteration, behind a small trait so a structured solver
//! (a Riccati recursion over the shooting stages) can replace the general sparse one.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT};

/// A sparse QP: minimize ½ xᵀ P x + qᵀ x subject to `A_eq x = b_eq` and `A_in x ≤ b_in`.
/// Matrices are triplets `(row, col, value)`; repeated entries add up. `p` holds the upper
/// triangle only.
#[derive(Debug, Clone, Default)]
pub struct Qp {
    /// Number of variables.
    pub n: usize,
    /// Upper-triangular Hessian triplets.
    pub p: Vec<(usize, usize, f64)>,
    /// Linear cost.
    pub q: Vec<f64>,
    /// Equality rows: triplets and right-hand side.
    pub a_eq: Vec<(usize, usize, f64)>,
    /// Right-hand side of the equalities.
    pub b_eq: Vec<f64>,
    /// Inequality rows (≤): triplets.
    pub a_in: Vec<(usize, usize, f64)>,
    /// Right-hand side of the inequalities.
    pub b_in: Vec<f64>,
    /// Seconds the solver may take (none: no limit); running out is an error.
    pub time_limit: Option<f64>,
}

/// A QP solution: the primal point and the multipliers of the equality and inequality rows.
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// The minimizer.
    pub x: Vec<f64>,
    /// Multipliers of the equalities.
    pub y_eq: Vec<f64>,
    /// Multipliers of the inequalities (≥ 0).
    pub y_in: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Why a QP could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("QP solver failed: {0}")]
pub struct QpError(pub String);

/// A convex QP solver.
pub trait QpSolver {
    /// Solves `qp`.
    fn solve(&mut self, qp: &Qp) -> Result<QpSolution, QpError>;
}

/// Clarabel's interior-point method on the sparse QP.
#[derive(Debug, Default)]
pub struct ClarabelQp;

fn csc(m: usize, n: usize, t: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let (i, j, v) = t.iter().fold((Vec::new(), Vec::new(), Vec::new()), |(mut i, mut j, mut v), &(r, c, x)| {
        i.push(r);
        j.push(c);
        v.push(x);
        (i, j, v)
    });
    CscMatrix::new_from_triplets(m, n, i, j, v)
}

impl QpSolver for ClarabelQp {
    fn solve(&mut self, qp: &Qp) -> Result<QpSolution, QpError> {
        let (me, mi) = (qp.b_eq.len(), qp.b_in.len());
        let p = csc(qp.n, qp.n, &qp.p);
        let mut rows: Vec<(usize, usize, f64)> = qp.a_eq.clone();
        rows.extend(qp.a_in.iter().map(|&(r, c, v)| (r + me, c, v)));
        let a = csc(me + mi, qp.n, &rows);
        let b: Vec<f64> = qp.b_eq.iter().chain(qp.b_in.iter()).copied().collect();
        let cones = [ZeroConeT(me), NonnegativeConeT(mi)];
        let settings = DefaultSettings {
            verbose: false,
            max_iter: 200,
            time_limit: qp.time_limit.unwrap_or(f64::INFINITY),
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p, &qp.q, &a, &b, &cones, settings).map_err(|e| QpError(format!("setup: {e:?}")))?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(QpSolution {
                x: sol.x.clone(),
                y_eq: sol.z[..me].to_vec(),
                y_in: sol.z[me..].to_vec(),
                iterations: sol.iterations,
            }),
            other => Err(QpError(format!("{other:?}"))),
        }
    }
}

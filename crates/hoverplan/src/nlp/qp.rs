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

/// Clarabel refines each KKT solve iteratively (by default up to ten times, to 10⁻¹³), and on the
/// SQP's QPs that was half of its solve time: timed on a 264-variable, 450-row QP, 4.4 ms with
/// it, 2.2 ms without, in the same 16 interior-point iterations. Its static and dynamic
/// regularization keep the factorization well-posed without it. `hoverplan bench --seeds 1..100
/// --threads 2`, with → without: 100/100 on all four either way (from the paper's guess too);
/// mean SQP iterations SIMPLE 11.1 → 11.0, MAZE 7.3, TWOSTOREY 13.1, CAVE 14.2 (unchanged);
/// median totals SIMPLE 0.039 → 0.029 s, MAZE 0.063 → 0.056 s, TWOSTOREY 0.091 → 0.076 s, CAVE
/// 0.100 → 0.074 s.
const ITERATIVE_REFINEMENT: bool = false;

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
            iterative_refinement_enable: ITERATIVE_REFINEMENT,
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

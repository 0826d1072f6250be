//! [`ClarabelQp`]: clarabel's general sparse interior point on the sparse form of a QP, the
//! test oracle of the stagewise solver.

use super::{Qp, QpError, QpSolution, QpSolver, StageQp};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT};

/// Clarabel's interior-point method on the sparse QP. `tolerance` overrides clarabel's
/// feasibility and gap tolerances (10⁻⁸ when `None`, what the SQP uses) and turns its
/// iterative refinement on: the oracle's settings.
#[derive(Debug, Default, Clone, Copy)]
pub struct ClarabelQp {
    /// clarabel's `tol_feas`, `tol_gap_abs` and `tol_gap_rel`, with iterative refinement (None:
    /// its default tolerances, no refinement).
    pub tolerance: Option<f64>,
}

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
    fn solve(&mut self, qp: &StageQp) -> Result<QpSolution, QpError> {
        self.solve_sparse(&qp.to_sparse())
    }
}

impl ClarabelQp {
    /// Solves the sparse QP `qp`.
    pub fn solve_sparse(&self, qp: &Qp) -> Result<QpSolution, QpError> {
        let (me, mi) = (qp.b_eq.len(), qp.b_in.len());
        let p = csc(qp.n, qp.n, &qp.p);
        let mut rows: Vec<(usize, usize, f64)> = qp.a_eq.clone();
        rows.extend(qp.a_in.iter().map(|&(r, c, v)| (r + me, c, v)));
        let a = csc(me + mi, qp.n, &rows);
        let b: Vec<f64> = qp.b_eq.iter().chain(qp.b_in.iter()).copied().collect();
        let cones = [ZeroConeT(me), NonnegativeConeT(mi)];
        let mut settings = DefaultSettings {
            verbose: false,
            max_iter: 200,
            time_limit: qp.time_limit.unwrap_or(f64::INFINITY),
            iterative_refinement_enable: ITERATIVE_REFINEMENT,
            ..DefaultSettings::default()
        };
        if let Some(tol) = self.tolerance {
            (settings.tol_feas, settings.tol_gap_abs, settings.tol_gap_rel) = (tol, tol, tol);
            settings.iterative_refinement_enable = true;
        }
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

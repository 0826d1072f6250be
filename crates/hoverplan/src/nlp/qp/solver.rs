//! [`QpSolver`], the trait both QP backends implement, and what they return.

use super::StageQp;

/// A QP solution in the sparse form's layout ([`StageQp::to_sparse`]): the primal point
/// (d, s⁺, s⁻, t) and the multipliers of the equality and inequality rows, with
/// H d + g + A_eqᵀ y_eq + A_inᵀ y_in = 0 and y_in ≥ 0.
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

/// Why a QP could not be solved (infeasible, out of time, a numerical failure).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("QP solver failed: {0}")]
pub struct QpError(pub String);

/// A convex QP solver of the SQP's stage-structured QPs.
pub trait QpSolver {
    /// Solves `qp`.
    fn solve(&mut self, qp: &StageQp) -> Result<QpSolution, QpError>;
}

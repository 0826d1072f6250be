//! [`Qp`]: a convex QP as sparse triplets, the form clarabel takes.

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

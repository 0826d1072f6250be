//! The convex QP subproblem of each SQP iteration and its two solvers.
//!
//! The SQP builds a [`StageQp`] once per iteration, its data in the stage structure of multiple
//! shooting (per stage z_i = (dy_{i−1}, du_i), the dense blocks H_i, [A_i B_i], the collision
//! rows, the box within the trust region). Two backends solve it behind [`QpSolver`]:
//! [`StagewiseQp`] (ours, the default: a primal-dual interior point whose Newton steps are one
//! block-tridiagonal factorization over the stages) and [`ClarabelQp`] (clarabel's general
//! sparse interior point on [`StageQp::to_sparse`], kept as the test oracle). Both return the
//! solution in the sparse form's layout and multiplier convention ([`QpSolution`]).
//!
//! [`Qp`] is the sparse form itself, which other convex QPs of the planner (the effort guess)
//! give clarabel directly.

mod clarabel;
mod solver;
mod sparse;
mod stage;
mod stagewise;

pub use clarabel::ClarabelQp;
pub use solver::{QpError, QpSolution, QpSolver};
pub use sparse::Qp;
pub use stage::{QpStage, SqpQpData, SqpRow, StageQp, StageRow, NU, NX, NZ};
pub use stagewise::{StagewiseQp, StagewiseSettings};

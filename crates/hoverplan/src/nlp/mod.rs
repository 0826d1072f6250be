//! The NLP (section III-D): the multiple-shooting transcription, the QP subproblem and our SQP
//! solver.

mod hessian;
pub mod qp;
mod settings;
pub mod sqp;
pub mod transcription;

pub use settings::{CollisionMode, InitialGuess, SolverSettings};
pub use sqp::{solve, solve_until, SolveReport, SolverStatus};
pub use transcription::{Evaluation, Transcription};

//! The NLP (section III-D): the multiple-shooting transcription, the QP subproblem, our SQP
//! solver, and the fixed-structure form the optional IPOPT backend solves.

pub mod fixed;
mod hessian;
#[cfg(feature = "ipopt")]
pub mod ipopt;
pub mod qp;
mod settings;
mod soc;
mod solve;
pub mod sqp;
pub mod transcription;
mod tuning;

pub use settings::{
    Backend, CollisionMode, Contact, InitialGuess, IpoptHessian, IpoptOption, QpBackend, SolverSettings,
};
pub use solve::{solve, BackendError, SolveOptions};
pub use sqp::{SolveReport, SolverStatus, SqpState};
pub use transcription::{Evaluation, Transcription};
pub use tuning::{
    ElasticSettings, LineSearchSettings, ProjectionSettings, Range, TerminationSettings, TranscriptionSettings,
    TrustRegionSettings, TuningError,
};

//! The exception classes: `HoverplanError` (a `ValueError`) and its subclasses `ScenarioError`,
//! `MeshError`, `QueryError` and `PlanFileError`, each carrying the CLI's message for the same
//! input. Files that cannot be read raise `OSError` (`FileNotFoundError`, `PermissionError`).

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::PyErr;

pyo3::create_exception!(hoverplan, HoverplanError, PyValueError, "Bad input to hoverplan (also a ValueError).");
pyo3::create_exception!(
    hoverplan,
    ScenarioError,
    HoverplanError,
    "A scenario that cannot be planned: a bad file, key or value."
);
pyo3::create_exception!(
    hoverplan,
    MeshError,
    HoverplanError,
    "A mesh that cannot be used: bad file contents, non-finite vertices, indices out of range, bad array shapes."
);
pyo3::create_exception!(
    hoverplan,
    QueryError,
    HoverplanError,
    "A start, goal or batch of queries that cannot be planned (bad shapes or values)."
);
pyo3::create_exception!(hoverplan, PlanFileError, HoverplanError, "A plan.json that cannot be read or verified.");

/// An operating-system error with the library's message (which names the file).
pub fn os_error(kind: std::io::ErrorKind, message: String) -> PyErr {
    match kind {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// The exception for a library `ScenarioError`.
pub fn scenario_error(e: hoverplan::scenario::ScenarioError) -> PyErr {
    use hoverplan::env::EnvError;
    use hoverplan::scenario::ScenarioError as E;
    match &e {
        E::Io { cause, .. } => os_error(cause.kind(), e.to_string()),
        E::Env(EnvError::Io { cause, .. }) => os_error(cause.kind(), e.to_string()),
        E::Env(_) => MeshError::new_err(e.to_string()),
        _ => ScenarioError::new_err(e.to_string()),
    }
}

/// The exception for a library `EnvError`.
pub fn mesh_error(e: hoverplan::env::EnvError) -> PyErr {
    scenario_error(e.into())
}

/// The exception for a library `PlanFileError`.
pub fn plan_file_error(e: hoverplan::verify::PlanFileError) -> PyErr {
    match &e {
        hoverplan::verify::PlanFileError::Io { cause, .. } => os_error(cause.kind(), e.to_string()),
        _ => PlanFileError::new_err(e.to_string()),
    }
}

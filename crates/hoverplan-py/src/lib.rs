//! `hoverplan._hoverplan`: the native half of the Python package `hoverplan`. The public names
//! are re-exported by `python/hoverplan/__init__.py`; everything here calls the library's own
//! functions (the same ones the CLI calls), so a plan from Python is the CLI's plan, bit for bit.
//!
//! One concept per file:
//! - `errors.rs`: the exception classes and the mapping of the library's errors onto them;
//! - `arrays.rs`: read-only numpy arrays from the library's vectors, and bytes for pickling;
//! - `convert.rs`: Python values to and from JSON values (settings dicts, plan.json blocks);
//! - `scenario.rs`: `Scenario` (a built-in, a file, or an in-memory mesh);
//! - `plan.rs`: `Plan` (a plan.json held in memory) and `load_plan`;
//! - `planning.rs`: `plan`, the whole pipeline with the GIL released;
//! - `batch.rs`: `plan_batch` and `BatchResult`;
//! - `verify.rs`: `verify` (the CLI's verify) and `VerifyResult`.
//!
//! Everything is behind the feature `python` (maturin turns it on): without it the crate is
//! empty, so a plain `cargo build`/`cargo test --workspace` needs no Python.
#![cfg(feature = "python")]

mod arrays;
mod batch;
mod convert;
mod errors;
mod plan;
mod planning;
mod scenario;
mod verify;

use pyo3::prelude::*;

/// The native module; see the package `hoverplan` for the documented API.
#[pymodule]
fn _hoverplan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HoverplanError", py.get_type::<errors::HoverplanError>())?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("MeshError", py.get_type::<errors::MeshError>())?;
    m.add("QueryError", py.get_type::<errors::QueryError>())?;
    m.add("PlanFileError", py.get_type::<errors::PlanFileError>())?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<batch::PyBatchResult>()?;
    m.add_class::<verify::PyVerifyResult>()?;
    m.add_function(wrap_pyfunction!(planning::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::load_plan, m)?)?;
    m.add_function(wrap_pyfunction!(batch::plan_batch, m)?)?;
    m.add_function(wrap_pyfunction!(verify::verify, m)?)?;
    m.add("builtin_names", hoverplan::scenario::builtin::NAMES.to_vec())?;
    Ok(())
}

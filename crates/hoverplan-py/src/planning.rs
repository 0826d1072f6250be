//! `plan`: the whole pipeline for one scenario and seed (the library's `Planner`, what
//! `hoverplan plan` runs), with the GIL released while it plans.

use crate::errors::{HoverplanError, QueryError};
use crate::plan::PyPlan;
use crate::scenario::PyScenario;
use hoverplan::scenario::Scenario;
use hoverplan::Planner;
use pyo3::prelude::*;

/// Worker threads allowed per core (as `hoverplan --threads`).
pub const THREADS_PER_CORE: usize = 4;

/// The CLI's check of `--threads`, with its message.
pub fn check_threads(threads: Option<usize>) -> PyResult<()> {
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    match threads {
        Some(0) => Err(HoverplanError::new_err("threads must be at least 1")),
        Some(n) if n > THREADS_PER_CORE * cores => Err(HoverplanError::new_err(format!(
            "threads {n}: at most {THREADS_PER_CORE} per core, {} on this machine's {cores} cores",
            THREADS_PER_CORE * cores
        ))),
        _ => Ok(()),
    }
}

/// The CLI's check of `--time-limit`, with its message.
pub fn check_time_limit(t: Option<f64>) -> PyResult<()> {
    match t {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            Err(HoverplanError::new_err(format!("time_limit {t}: must be a non-negative number of seconds")))
        }
        _ => Ok(()),
    }
}

/// plan(scenario, seed=None, start=None, goal=None, threads=None, time_limit=None) -> Plan
///
/// Plans ``scenario`` (roadmap, refined path, multiple-shooting NLP, independent verification)
/// with ``seed`` (default: the scenario's), from ``start`` to ``goal`` (default: the scenario's),
/// on ``threads`` workers (default: all cores; the plan is the same for any count) within
/// ``time_limit`` seconds (default: the scenario's). The same plan as ``hoverplan plan`` for the
/// same scenario and seed. Releases the GIL while planning. A failed plan is a status; raises
/// QueryError for a start or goal outside the box or closer than d_min to the mesh, and
/// HoverplanError for a bad ``threads`` or ``time_limit``.
#[pyfunction]
#[pyo3(signature = (scenario, seed=None, start=None, goal=None, threads=None, time_limit=None))]
pub fn plan(
    py: Python<'_>,
    scenario: &PyScenario,
    seed: Option<u64>,
    start: Option<[f64; 3]>,
    goal: Option<[f64; 3]>,
    threads: Option<usize>,
    time_limit: Option<f64>,
) -> PyResult<PyPlan> {
    check_threads(threads)?;
    check_time_limit(time_limit)?;
    let sc = scenario.inner.clone();
    let load_s = scenario.load_s;
    py.detach(move || {
        // Another start or goal: the scenario with them, validated as a scenario file's are.
        let moved = if start.is_some() || goal.is_some() {
            let mut set = sc.settings.clone();
            set.start = start.unwrap_or(set.start);
            set.goal = goal.unwrap_or(set.goal);
            let s = Scenario::from_parts(set, sc.env.clone(), sc.name.clone(), sc.mesh_source.clone(), "query")
                .map_err(|e| QueryError::new_err(e.to_string()))?;
            Some(s)
        } else {
            None
        };
        let s: &Scenario = moved.as_ref().unwrap_or(&sc);
        let mut planner = Planner::new(s).seed(seed.unwrap_or(s.settings.seed));
        if let Some(t) = time_limit {
            planner = planner.time_limit(t);
        }
        if let Some(k) = threads {
            planner = planner.threads(k);
        }
        let p = planner.plan();
        Ok(PyPlan::of(s, &p, load_s))
    })
}

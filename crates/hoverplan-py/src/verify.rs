//! `verify`: the CLI's `hoverplan verify` of a plan against a scenario — the plan file's checks,
//! its consistency with the scenario (start, goal, d_min, vehicle, the knots against the
//! rollout), then the library's independent verification.

use crate::errors::{plan_file_error, PlanFileError};
use crate::plan::PyPlan;
use crate::scenario::PyScenario;
use hoverplan::model::hover_state;
use hoverplan::verify::{verify as verify_controls, PlanFile, VerifyReport};
use pyo3::prelude::*;

/// What the verifier found (the fields of ``hoverplan verify``'s report and plan.json's
/// ``verification``).
#[pyclass(name = "VerifyResult", module = "hoverplan", frozen, get_all)]
pub struct PyVerifyResult {
    /// Every check passed.
    pub safe: bool,
    /// Smallest distance of the flown curve to the mesh, m.
    pub min_clearance: f64,
    /// When it occurs, s.
    pub min_clearance_time: f64,
    /// Where it occurs.
    pub min_clearance_at: [f64; 3],
    /// Largest violation of a state or control bound (0 when all hold).
    pub worst_bound_violation: f64,
    /// Which bound, or None.
    pub worst_bound: Option<String>,
    /// Length of the flown path, m.
    pub flown_length: f64,
    /// Distance of the end position from the goal, m.
    pub end_position_error: f64,
    /// End speed, m/s.
    pub end_speed: f64,
    /// Required clearance, m.
    pub d_min: f64,
    /// Hover commands held after the end keep d_min.
    pub hold_clear: bool,
}

impl From<VerifyReport> for PyVerifyResult {
    fn from(r: VerifyReport) -> Self {
        PyVerifyResult {
            safe: r.safe,
            min_clearance: r.min_clearance,
            min_clearance_time: r.min_clearance_time,
            min_clearance_at: r.min_clearance_at,
            worst_bound_violation: r.worst_bound_violation,
            worst_bound: r.worst_bound,
            flown_length: r.flown_length,
            end_position_error: r.end_position_error,
            end_speed: r.end_speed,
            d_min: r.d_min,
            hold_clear: r.hold_clear,
        }
    }
}

#[pymethods]
impl PyVerifyResult {
    fn __repr__(&self) -> String {
        format!("VerifyResult(safe={}, min_clearance={:.3}, d_min={})", self.safe, self.min_clearance, self.d_min)
    }
}

/// verify(plan, scenario) -> VerifyResult
///
/// ``hoverplan verify plan.json --scenario ...``: checks the plan as a plan file (shapes,
/// finite numbers), against the scenario (same start, goal, d_min and vehicle; the stored knots
/// within tolerance of the 1 ms rollout), then flies its controls from the start hover with the
/// independent 1 ms verifier. An unsafe plan is ``safe == False``; raises PlanFileError when the
/// plan has no controls or does not belong to the scenario (the CLI's messages).
#[pyfunction]
pub fn verify(py: Python<'_>, plan: &PyPlan, scenario: &PyScenario) -> PyResult<PyVerifyResult> {
    let label = plan.label();
    let text = serde_json::to_string(&plan.document()).map_err(|e| PlanFileError::new_err(e.to_string()))?;
    let mut file = PlanFile::parse(&text, &label).map_err(plan_file_error)?;
    // The exact arrays, not their decimal round trip.
    file.controls = plan.controls.clone();
    file.times = Some(plan.times.clone());
    file.states = Some(plan.states.iter().map(|s| s.to_vec()).collect());
    let s = scenario.inner.clone();
    let set = &s.settings;
    file.check_endpoints(set.start, set.goal).map_err(PlanFileError::new_err)?;
    file.check_consistent(set.d_min, &set.vehicle, set.start)
        .map_err(|why| PlanFileError::new_err(format!("{}: plan file inconsistent: {why}", label.display())))?;
    let h = file.scenario.final_time / file.scenario.horizon_steps as f64;
    let y0 = hover_state(&set.vehicle, set.start, 0.0);
    let (goal, d_min) = (set.goal, set.d_min);
    let rep = py.detach(|| verify_controls(&s.env, &s.settings.vehicle, &y0, &file.controls, h, goal, d_min).0);
    Ok(rep.into())
}

//! `Plan`: one plan as plan.json (`hoverplan.plan/1`) holds it, with its arrays kept exact —
//! made by `plan`, or read back by `load_plan` — and `sample`, the trajectory `--csv` writes.

use crate::arrays;
use crate::errors::{plan_file_error, HoverplanError, PlanFileError};
use hoverplan::model::{Control, State, VehicleParams};
use hoverplan::plan::{plan_json, Plan};
use hoverplan::scenario::Scenario;
use hoverplan::verify::PlanFile;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The name a plan made in memory goes by in messages.
const MEMORY_PLAN: &str = "plan";

/// A plan: status, knot times, states and controls, the paths, timings and the solver's summary,
/// as in plan.json. A failed plan is a status (``ok`` false), not an exception. Immutable; its
/// arrays are read-only; pickles exactly.
#[pyclass(name = "Plan", module = "hoverplan", frozen)]
pub struct PyPlan {
    /// The plan.json document (its arrays are replaced by the exact ones below when written).
    pub doc: Value,
    pub times: Vec<f64>,
    pub states: Vec<State>,
    pub controls: Vec<Control>,
    pub prepath: Vec<[f64; 3]>,
    pub refined: Vec<[f64; 3]>,
    /// The vehicle it was planned for (what `sample` flies it with).
    pub vehicle: VehicleParams,
    /// The file it was read from, naming it in errors.
    pub source: Option<PathBuf>,
}

impl PyPlan {
    /// The Python plan of a library plan made in `scenario` (`load_s`: the scenario's load time).
    pub fn of(scenario: &Scenario, p: &Plan, load_s: f64) -> Self {
        PyPlan {
            doc: plan_json(scenario, p, load_s),
            times: p.times.clone(),
            states: p.states.clone(),
            controls: p.controls.clone(),
            prepath: p.prepath.iter().map(|v| v.to_array()).collect(),
            refined: p.refined.iter().map(|v| v.to_array()).collect(),
            vehicle: scenario.settings.vehicle.clone(),
            source: None,
        }
    }

    /// The document with the exact arrays.
    pub fn document(&self) -> Value {
        let mut d = self.doc.clone();
        d["times"] = serde_json::json!(self.times);
        d["states"] = serde_json::json!(self.states);
        d["controls"] = serde_json::json!(self.controls);
        d["prepath"] = serde_json::json!(self.prepath);
        d["refined_path"] = serde_json::json!(self.refined);
        d
    }

    /// The name it goes by in messages: its file, or "plan".
    pub fn label(&self) -> PathBuf {
        self.source.clone().unwrap_or_else(|| PathBuf::from(MEMORY_PLAN))
    }

    /// The document's `final_time`, s.
    pub fn final_time(&self) -> f64 {
        self.doc["scenario"]["final_time"].as_f64().unwrap_or(f64::NAN)
    }

    /// Reads plan.json text: checked as `hoverplan verify` checks it, with the numbers parsed by
    /// Python's `json` (correctly rounded) so that a saved plan reads back bit for bit.
    fn parse(py: Python<'_>, text: &str, path: &Path) -> PyResult<Self> {
        // The checks and their messages are the CLI's; a plan without controls (a failed one)
        // is still a plan here, so only a document that is not plan.json at all is refused.
        use hoverplan::verify::PlanFileError as E;
        match PlanFile::parse(text, path) {
            Err(E::Invalid { key, .. }) if key == "controls" => {}
            Err(e) => return Err(plan_file_error(e)),
            Ok(_) => {}
        }
        let doc: Value = serde_json::from_str(text.trim_start_matches('\u{feff}'))
            .map_err(|e| PlanFileError::new_err(format!("{}: not a valid plan.json: {e}", path.display())))?;
        let exact = py.import("json")?.call_method1("loads", (text.trim_start_matches('\u{feff}'),))?;
        let bad =
            |key: &str| PlanFileError::new_err(format!("{}: {key}: not an array of finite numbers", path.display()));
        let get = |key: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
            let v = exact.get_item(key).ok();
            Ok(v.filter(|v| !v.is_none()))
        };
        let list = |key: &str| -> PyResult<Vec<f64>> {
            get(key)?.map(|v| v.extract::<Vec<f64>>().map_err(|_| bad(key))).transpose().map(Option::unwrap_or_default)
        };
        fn rows<const W: usize>(v: Option<Bound<'_, PyAny>>, bad: PyErr) -> PyResult<Vec<[f64; W]>> {
            match v {
                None => Ok(Vec::new()),
                Some(v) => v.extract::<Vec<[f64; W]>>().map_err(|_| bad),
            }
        }
        let vehicle = match get("vehicle")? {
            None => VehicleParams::default(),
            Some(v) => serde_json::from_value(crate::convert::to_json(&v, "vehicle")?)
                .map_err(|e| PlanFileError::new_err(format!("{}: vehicle: {e}", path.display())))?,
        };
        Ok(PyPlan {
            times: list("times")?,
            states: rows::<10>(get("states")?, bad("states"))?,
            controls: rows::<3>(get("controls")?, bad("controls"))?,
            prepath: rows::<3>(get("prepath")?, bad("prepath"))?,
            refined: rows::<3>(get("refined_path")?, bad("refined_path"))?,
            doc,
            vehicle,
            source: Some(path.to_path_buf()),
        })
    }

    fn field<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_py(py, self.doc.get(key).unwrap_or(&Value::Null))
    }
}

/// load_plan(path) -> Plan
///
/// Reads a plan.json (``hoverplan.plan/1``) written by ``hoverplan plan --out`` or
/// ``Plan.save``. Raises PlanFileError (not a plan.json) or OSError.
#[pyfunction]
pub fn load_plan(py: Python<'_>, path: PathBuf) -> PyResult<PyPlan> {
    let text = std::fs::read_to_string(&path).map_err(|cause| {
        crate::errors::os_error(cause.kind(), format!("{}: cannot read plan file: {cause}", path.display()))
    })?;
    PyPlan::parse(py, &text, &path)
}

#[pymethods]
impl PyPlan {
    /// Plan.from_json(text) -> Plan: a plan from plan.json text (one line of ``--queries``' JSONL).
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Self> {
        PyPlan::parse(py, text, Path::new(MEMORY_PLAN)).map(|mut p| {
            p.source = None;
            p
        })
    }

    /// ``success``, ``no_path``, ``not_converged``, ``infeasible``, ``unsafe``, ``timeout`` or
    /// ``invalid``.
    #[getter]
    fn status(&self) -> String {
        self.doc["status"].as_str().unwrap_or("").to_string()
    }

    /// Whether the status is ``success`` (converged and verified safe).
    #[getter]
    fn ok(&self) -> bool {
        self.status() == "success"
    }

    /// Why a plan did not succeed (None on success).
    #[getter]
    fn message(&self) -> Option<String> {
        self.doc["message"].as_str().map(String::from)
    }

    /// The seed it was planned with.
    #[getter]
    fn seed(&self) -> u64 {
        self.doc["seed"].as_u64().unwrap_or(0)
    }

    /// Knot times t_0..t_N, s: (N+1,).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::vec1(py, &self.times)
    }

    /// Knot states y_0..y_N (x, y, z, vx, vy, vz, theta, phi, psi, T): (N+1, 10); (0, 10)
    /// without a plan.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::rows(py, &self.states)
    }

    /// Controls u_1..u_N (pitch, roll, thrust commands): (N, 3); (0, 3) without a plan.
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::rows(py, &self.controls)
    }

    /// The roadmap's pre-path: (k, 3).
    #[getter]
    fn prepath<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::rows(py, &self.prepath)
    }

    /// Algorithm 1's refined path: (k, 3).
    #[getter]
    fn refined_path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::rows(py, &self.refined)
    }

    /// Seconds per stage (plan.json's ``timings_s``: load, roadmap, query, refine, nlp,
    /// verify, total).
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "timings_s")
    }

    /// The solver's summary (plan.json's ``solver``).
    #[getter]
    fn solver<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "solver")
    }

    /// The verifier's report (plan.json's ``verification``), or None.
    #[getter]
    fn verification<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "verification")
    }

    /// plan.json's ``scenario`` block (name, mesh, d_min, start, goal, final_time, horizon_steps).
    #[getter]
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "scenario")
    }

    /// plan.json's ``min_clearance`` (``knot_chords`` and ``flown``, m).
    #[getter]
    fn min_clearance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "min_clearance")
    }

    /// The start it was planned from.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_py(py, &self.doc["scenario"]["start"])
    }

    /// The goal it was planned to.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_py(py, &self.doc["scenario"]["goal"])
    }

    /// The whole plan.json document as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_py(py, &self.document())
    }

    /// The plan.json text (``hoverplan.plan/1``, as ``hoverplan plan --out`` writes it).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.document()).map_err(|e| HoverplanError::new_err(e.to_string()))
    }

    /// Writes plan.json to ``path`` atomically (readable by ``hoverplan verify``/``view`` and
    /// ``load_plan``). Raises OSError.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let text = self.to_json()?;
        py.detach(|| hoverplan::atomic::write_atomic(&path, text.as_bytes()))
            .map_err(|e| crate::errors::os_error(e.kind(), format!("cannot write {}: {e}", path.display())))
    }

    /// sample(dt=0.01) -> dict of arrays
    ///
    /// The trajectory re-simulated from the start hover with the verifier's 1 ms RK4 rollout,
    /// every ``dt`` seconds (rounded to a whole number of rollout steps) and at the end: the
    /// columns of ``hoverplan plan --csv`` (t, x, y, z, vx, vy, vz, theta, phi, psi, T, u_theta,
    /// u_phi, u_T), each a (m,) array. At the default 0.01 s these are the CSV's rows. Empty
    /// arrays for a plan without controls.
    #[pyo3(signature = (dt=0.01))]
    fn sample<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyDict>> {
        const NAMES: [&str; 14] =
            ["t", "x", "y", "z", "vx", "vy", "vz", "theta", "phi", "psi", "T", "u_theta", "u_phi", "u_T"];
        if !(dt.is_finite() && dt > 0.0) {
            return Err(HoverplanError::new_err(format!("dt = {dt}: must be a positive number of seconds")));
        }
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); NAMES.len()];
        if let Some(first) = self.states.first() {
            let h = self.final_time() / self.controls.len().max(1) as f64;
            let (vehicle, controls, first) = (&self.vehicle, &self.controls, *first);
            let rows = py.detach(|| hoverplan::plan::sample_flight(vehicle, &first, controls, h, dt));
            for (t, y, u) in rows {
                cols[0].push(t);
                for (k, v) in y.iter().chain(u.iter()).enumerate() {
                    cols[k + 1].push(*v);
                }
            }
        }
        let out = PyDict::new(py);
        for (name, col) in NAMES.iter().zip(&cols) {
            out.set_item(name, arrays::vec1(py, col)?)?;
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!("Plan(status={:?}, seed={}, N={})", self.status(), self.seed(), self.controls.len())
    }

    /// Pickles as its plan.json text, its arrays as raw f64 bytes and its vehicle as TOML.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let vehicle = toml::to_string(&self.vehicle).map_err(|e| HoverplanError::new_err(e.to_string()))?;
        let b = |v: Vec<u8>| PyBytes::new(py, &v).into_any();
        let args = PyTuple::new(
            py,
            [
                self.doc.to_string().into_pyobject(py)?.into_any(),
                b(arrays::to_bytes(self.times.iter().copied())),
                b(arrays::to_bytes(self.states.iter().flatten().copied())),
                b(arrays::to_bytes(self.controls.iter().flatten().copied())),
                b(arrays::to_bytes(self.prepath.iter().flatten().copied())),
                b(arrays::to_bytes(self.refined.iter().flatten().copied())),
                vehicle.into_pyobject(py)?.into_any(),
                self.source.as_ref().map(|p| p.display().to_string()).into_pyobject(py)?.into_any(),
            ],
        )?;
        Ok((py.import("hoverplan")?.getattr("_plan_from_state")?, args))
    }

    /// The inverse of ``__reduce__`` (not for direct use).
    #[staticmethod]
    fn _from_state(
        doc: &str,
        times: &Bound<'_, PyBytes>,
        states: &Bound<'_, PyBytes>,
        controls: &Bound<'_, PyBytes>,
        prepath: &Bound<'_, PyBytes>,
        refined: &Bound<'_, PyBytes>,
        vehicle: &str,
        source: Option<String>,
    ) -> PyResult<Self> {
        Ok(PyPlan {
            doc: serde_json::from_str(doc).map_err(|e| PlanFileError::new_err(e.to_string()))?,
            times: arrays::from_bytes(times.as_bytes()),
            states: arrays::chunked::<10>(&arrays::from_bytes(states.as_bytes())),
            controls: arrays::chunked::<3>(&arrays::from_bytes(controls.as_bytes())),
            prepath: arrays::chunked::<3>(&arrays::from_bytes(prepath.as_bytes())),
            refined: arrays::chunked::<3>(&arrays::from_bytes(refined.as_bytes())),
            vehicle: toml::from_str(vehicle).map_err(|e| PlanFileError::new_err(e.to_string()))?,
            source: source.map(PathBuf::from),
        })
    }
}

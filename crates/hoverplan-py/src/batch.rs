//! `plan_batch`: many start/goal queries on one world (the library's `Batch`, what
//! `hoverplan plan --queries` runs), planned in parallel with the GIL released, and
//! `BatchResult`, its outcome as arrays.

use crate::arrays;
use crate::errors::{HoverplanError, QueryError};
use crate::planning::check_threads;
use crate::scenario::PyScenario;
use hoverplan::plan::{Batch, Plan, Query};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};

/// The outcome of a batch, one row per query in input order: ``status`` (n,), ``ok`` (n,),
/// ``message`` (n,), ``seeds`` (n,), ``iterations`` (n,), ``total_s`` (n,), ``min_clearance``
/// (n,), ``controls`` (n, N, 3), ``states`` (n, N+1, 10) and ``times`` (N+1,). Rows without a
/// plan are NaN. Immutable; pickles exactly.
#[pyclass(name = "BatchResult", module = "hoverplan", frozen)]
pub struct PyBatchResult {
    /// N.
    n_steps: usize,
    times: Vec<f64>,
    status: Vec<String>,
    message: Vec<Option<String>>,
    seeds: Vec<u64>,
    iterations: Vec<u64>,
    total_s: Vec<f64>,
    min_clearance: Vec<f64>,
    /// n · N · 3, row-major, NaN where no plan.
    controls: Vec<f64>,
    /// n · (N+1) · 10, row-major, NaN where no plan.
    states: Vec<f64>,
}

/// plan.json's name of a status.
fn status_name(p: &Plan) -> String {
    serde_json::to_value(p.status).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
}

impl PyBatchResult {
    fn of(n_steps: usize, times: Vec<f64>, plans: &[Plan]) -> Self {
        let mut r = PyBatchResult {
            n_steps,
            times,
            status: Vec::with_capacity(plans.len()),
            message: Vec::with_capacity(plans.len()),
            seeds: Vec::with_capacity(plans.len()),
            iterations: Vec::with_capacity(plans.len()),
            total_s: Vec::with_capacity(plans.len()),
            min_clearance: Vec::with_capacity(plans.len()),
            controls: Vec::with_capacity(plans.len() * n_steps * 3),
            states: Vec::with_capacity(plans.len() * (n_steps + 1) * 10),
        };
        for p in plans {
            r.status.push(status_name(p));
            r.message.push(p.message.clone());
            r.seeds.push(p.seed);
            r.iterations.push(p.solver.iterations as u64);
            r.total_s.push(p.timings.total);
            r.min_clearance.push(p.verification.as_ref().map_or(f64::NAN, |v| v.min_clearance));
            if p.controls.len() == n_steps && p.states.len() == n_steps + 1 {
                r.controls.extend(p.controls.iter().flatten());
                r.states.extend(p.states.iter().flatten());
            } else {
                r.controls.extend(std::iter::repeat_n(f64::NAN, n_steps * 3));
                r.states.extend(std::iter::repeat_n(f64::NAN, (n_steps + 1) * 10));
            }
        }
        r
    }
}

/// plan_batch(scenario, queries, seeds=None, threads=None) -> BatchResult
///
/// Plans every row of ``queries`` (n, 6) — ``sx sy sz gx gy gz`` — on ``scenario``'s world,
/// each on the roadmap of its seed (``seeds``: (n,) integers, or one integer for all; default
/// the scenario's), in parallel on ``threads`` workers (default: all cores). Each row's plan is
/// the one ``hoverplan plan --queries`` makes for it, whatever the batch's order or thread
/// count. A bad row (not finite, outside the box, too close to the mesh, a negative seed) is
/// status ``invalid`` with a message, never an exception; raises QueryError for arrays of the
/// wrong shape.
#[pyfunction]
#[pyo3(signature = (scenario, queries, seeds=None, threads=None))]
pub fn plan_batch(
    py: Python<'_>,
    scenario: &PyScenario,
    queries: PyReadonlyArray2<'_, f64>,
    seeds: Option<PyReadonlyArray1<'_, i64>>,
    threads: Option<usize>,
) -> PyResult<PyBatchResult> {
    check_threads(threads)?;
    let q = queries.as_array();
    if q.ncols() != 6 {
        return Err(QueryError::new_err(format!(
            "queries must have shape (n, 6) (sx, sy, sz, gx, gy, gz), got {:?}",
            q.shape()
        )));
    }
    let seeds: Option<Vec<i64>> = seeds.map(|s| s.as_array().to_vec());
    if let Some(s) = &seeds {
        if s.len() != q.nrows() {
            return Err(QueryError::new_err(format!("{} seeds for {} queries", s.len(), q.nrows())));
        }
    }
    // Each row: its query, or why it is not one (as a bad row of a queries file).
    let rows: Vec<Result<Query, (Option<u64>, String)>> = q
        .rows()
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            let seed = match seeds.as_ref().map(|s| s[i]) {
                None => None,
                Some(s) if s < 0 => return Err((None, format!("row {i}: seed = {s} is not a non-negative integer"))),
                Some(s) => Some(s as u64),
            };
            Ok(Query { start: [r[0], r[1], r[2]], goal: [r[3], r[4], r[5]], seed })
        })
        .collect();
    let sc = scenario.inner.clone();
    let run = move || {
        let valid: Vec<Query> = rows.iter().filter_map(|r| r.as_ref().ok().cloned()).collect();
        let batch = Batch::new(&sc, &valid);
        let plans: Vec<Plan> = {
            use rayon::prelude::*;
            rows.par_iter()
                .map(|r| match r {
                    Ok(q) => batch.plan_one(q),
                    Err((seed, why)) => batch.invalid(*seed, why.clone()),
                })
                .collect()
        };
        let n = sc.settings.horizon_steps;
        let h = sc.settings.final_time / n as f64;
        PyBatchResult::of(n, (0..=n).map(|i| i as f64 * h).collect(), &plans)
    };
    py.detach(move || match threads {
        None => Ok(run()),
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .map(|pool| pool.install(run))
            .map_err(|e| HoverplanError::new_err(format!("cannot start {k} threads: {e}"))),
    })
}

#[pymethods]
impl PyBatchResult {
    /// The number of queries.
    fn __len__(&self) -> usize {
        self.status.len()
    }

    /// Each query's status: (n,) str.
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let a = py.import("numpy")?.call_method1("array", (self.status.clone(), "U"))?;
        a.call_method1("setflags", (false,))?;
        Ok(a)
    }

    /// Whether each query succeeded: (n,) bool.
    #[getter]
    fn ok<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::vec_of(py, self.status.iter().map(|s| s == "success").collect::<Vec<bool>>())
    }

    /// Why each query did not succeed (None where it did): a list of n.
    #[getter]
    fn message(&self) -> Vec<Option<String>> {
        self.message.clone()
    }

    /// The seed each query was planned with: (n,) uint64.
    #[getter]
    fn seeds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::vec_of(py, self.seeds.clone())
    }

    /// SQP iterations of each query's reported solve: (n,) uint64.
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::vec_of(py, self.iterations.clone())
    }

    /// Seconds each query took (roadmap query through verification): (n,).
    #[getter]
    fn total_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::vec1(py, &self.total_s)
    }

    /// The verified flown clearance of each query, m (NaN where nothing was verified): (n,).
    #[getter]
    fn min_clearance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::vec1(py, &self.min_clearance)
    }

    /// Knot times t_0..t_N, s, shared by every query: (N+1,).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::vec1(py, &self.times)
    }

    /// Controls: (n, N, 3), NaN rows where no plan.
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::cube(py, (self.status.len(), self.n_steps, 3), &self.controls)
    }

    /// Knot states: (n, N+1, 10), NaN rows where no plan.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::cube(py, (self.status.len(), self.n_steps + 1, 10), &self.states)
    }

    fn __repr__(&self) -> String {
        let ok = self.status.iter().filter(|s| *s == "success").count();
        format!("BatchResult({ok} of {} succeeded, N={})", self.status.len(), self.n_steps)
    }

    /// Pickles as its strings (JSON) and its numbers (raw little-endian bytes): exact.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let text = serde_json::json!({ "status": self.status, "message": self.message }).to_string();
        let b = |v: Vec<u8>| PyBytes::new(py, &v).into_any();
        let ints = |v: &[u64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let args = PyTuple::new(
            py,
            [
                self.n_steps.into_pyobject(py)?.into_any(),
                text.into_pyobject(py)?.into_any(),
                b(arrays::to_bytes(self.times.iter().copied())),
                b(ints(&self.seeds)),
                b(ints(&self.iterations)),
                b(arrays::to_bytes(self.total_s.iter().copied())),
                b(arrays::to_bytes(self.min_clearance.iter().copied())),
                b(arrays::to_bytes(self.controls.iter().copied())),
                b(arrays::to_bytes(self.states.iter().copied())),
            ],
        )?;
        Ok((py.import("hoverplan")?.getattr("_batch_from_state")?, args))
    }

    /// The inverse of ``__reduce__`` (not for direct use).
    #[staticmethod]
    fn _from_state(
        n_steps: usize,
        text: &str,
        times: &Bound<'_, PyBytes>,
        seeds: &Bound<'_, PyBytes>,
        iterations: &Bound<'_, PyBytes>,
        total_s: &Bound<'_, PyBytes>,
        min_clearance: &Bound<'_, PyBytes>,
        controls: &Bound<'_, PyBytes>,
        states: &Bound<'_, PyBytes>,
    ) -> PyResult<Self> {
        #[derive(serde::Deserialize)]
        struct Strings {
            status: Vec<String>,
            message: Vec<Option<String>>,
        }
        let s: Strings = serde_json::from_str(text).map_err(|e| HoverplanError::new_err(e.to_string()))?;
        let ints = |b: &Bound<'_, PyBytes>| -> Vec<u64> {
            b.as_bytes().chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect()
        };
        Ok(PyBatchResult {
            n_steps,
            times: arrays::from_bytes(times.as_bytes()),
            status: s.status,
            message: s.message,
            seeds: ints(seeds),
            iterations: ints(iterations),
            total_s: arrays::from_bytes(total_s.as_bytes()),
            min_clearance: arrays::from_bytes(min_clearance.as_bytes()),
            controls: arrays::from_bytes(controls.as_bytes()),
            states: arrays::from_bytes(states.as_bytes()),
        })
    }
}

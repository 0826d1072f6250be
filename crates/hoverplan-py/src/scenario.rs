//! `Scenario`: a world to plan in — a built-in, a scenario file, or a mesh given as arrays — with
//! its environment (mesh and BVH) built once and shared by every plan made in it.

use crate::arrays;
use crate::errors::{mesh_error, scenario_error, MeshError, ScenarioError};
use hoverplan::env::{Environment, TriangleSoup};
use hoverplan::scenario::Scenario;
use hoverplan::ScenarioSettings;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// The name an in-memory mesh goes by in messages and in plan.json's `scenario.mesh`.
pub const MEMORY_MESH: &str = "from_mesh";

/// A validated scenario with its environment built. Immutable; pickles (with its mesh, so a
/// worker on another machine needs no file).
#[pyclass(name = "Scenario", module = "hoverplan", frozen)]
pub struct PyScenario {
    pub inner: Arc<Scenario>,
    /// Seconds spent reading the mesh and building its BVH (plan.json's `timings_s.load`).
    pub load_s: f64,
}

impl PyScenario {
    fn new(inner: Scenario, load_s: f64) -> Self {
        PyScenario { inner: Arc::new(inner), load_s }
    }
}

/// The settings as a JSON value, the sampling box left out (its open sides are ±∞, which JSON
/// cannot hold).
fn settings_json(s: &ScenarioSettings) -> PyResult<serde_json::Value> {
    let boxed = ScenarioSettings { bounds_min: [0.0; 3], bounds_max: [1.0; 3], ..s.clone() };
    serde_json::to_value(boxed).map_err(|e| ScenarioError::new_err(e.to_string()))
}

/// Merges `extra` into `base`, section by section.
fn merge(base: &mut serde_json::Value, extra: serde_json::Value) {
    match (base, extra) {
        (serde_json::Value::Object(b), serde_json::Value::Object(e)) => {
            for (k, v) in e {
                match b.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(slot, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, e) => *b = e,
    }
}

#[pymethods]
impl PyScenario {
    /// Scenario.load(name_or_path) -> Scenario
    ///
    /// A built-in name (``simple``, ``maze``, ``twostorey``, ``cave``) or a ``.toml``/``.json``
    /// scenario file, loaded as ``hoverplan plan`` loads it. Raises ScenarioError (bad file,
    /// key or value), MeshError (bad mesh) or OSError (unreadable file).
    #[staticmethod]
    fn load(py: Python<'_>, name_or_path: PathBuf) -> PyResult<Self> {
        let name = name_or_path.to_string_lossy().into_owned();
        py.detach(|| {
            let t = Instant::now();
            Scenario::resolve(&name).map(|s| (s, t.elapsed().as_secs_f64()))
        })
        .map(|(s, load_s)| Self::new(s, load_s))
        .map_err(scenario_error)
    }

    /// Scenario.from_mesh(vertices, faces, *, start, goal, bounds_min=None, bounds_max=None, ...)
    ///
    /// A scenario on a mesh given as arrays: ``vertices`` (V, 3) float, ``faces`` (F, 3) int
    /// (zero-based). The settings not given are ``ScenarioSettings::new``'s (the paper's
    /// defaults); ``settings`` is a dict of further scenario-file keys (``{"roadmap": {...}}``).
    /// A missing box side is taken from the mesh's bounding box. Raises MeshError or
    /// ScenarioError with the messages of the file readers.
    #[staticmethod]
    #[pyo3(signature = (vertices, faces, *, start, goal, bounds_min=None, bounds_max=None, d_min=None,
                        horizon_steps=None, final_time=None, prm_nodes=None, seed=None, time_limit=None,
                        name=None, settings=None))]
    fn from_mesh(
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        start: [f64; 3],
        goal: [f64; 3],
        bounds_min: Option<[f64; 3]>,
        bounds_max: Option<[f64; 3]>,
        d_min: Option<f64>,
        horizon_steps: Option<usize>,
        final_time: Option<f64>,
        prm_nodes: Option<usize>,
        seed: Option<u64>,
        time_limit: Option<f64>,
        name: Option<String>,
        settings: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let vertices: PyReadonlyArray2<'_, f64> =
            arrays::float_rows(vertices, &format!("{MEMORY_MESH}: vertices"), "(V, 3)", 3, MeshError::new_err)?;
        let faces: PyReadonlyArray2<'_, i64> =
            arrays::int_rows(faces, &format!("{MEMORY_MESH}: faces"), "(F, 3)", 3, MeshError::new_err)?;
        let (v, f) = (vertices.as_array(), faces.as_array());
        let mut soup = TriangleSoup {
            vertices: v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect(),
            triangles: Vec::with_capacity(f.nrows()),
        };
        for (i, r) in f.rows().into_iter().enumerate() {
            if let Some(&bad) = r.iter().find(|&&k| k < 0) {
                return Err(MeshError::new_err(format!(
                    "{MEMORY_MESH}: triangle {i} uses vertex index {bad}, but indices are zero-based and non-negative"
                )));
            }
            soup.triangles.push([r[0] as u64, r[1] as u64, r[2] as u64]);
        }
        let mut base = ScenarioSettings::new(MEMORY_MESH, start, goal);
        base.name = name;
        if let Some(extra) = settings {
            let extra = crate::convert::to_json(&extra, "settings")?;
            let has = |k: &str| extra.get(k).is_some();
            let (has_min, has_max) = (has("bounds_min"), has("bounds_max"));
            let mut value = settings_json(&base)?;
            merge(&mut value, extra);
            base = serde_json::from_value(value)
                .map_err(|e| ScenarioError::new_err(format!("{MEMORY_MESH}: settings: {e}")))?;
            if !has_min {
                base.bounds_min = [f64::NEG_INFINITY; 3];
            }
            if !has_max {
                base.bounds_max = [f64::INFINITY; 3];
            }
        }
        base.start = start;
        base.goal = goal;
        base.mesh = PathBuf::from(MEMORY_MESH);
        if let Some(b) = bounds_min {
            base.bounds_min = b;
        }
        if let Some(b) = bounds_max {
            base.bounds_max = b;
        }
        base.d_min = d_min.unwrap_or(base.d_min);
        base.horizon_steps = horizon_steps.unwrap_or(base.horizon_steps);
        base.final_time = final_time.unwrap_or(base.final_time);
        base.prm_nodes = prm_nodes.unwrap_or(base.prm_nodes);
        base.seed = seed.unwrap_or(base.seed);
        base.time_limit = time_limit.or(base.time_limit);
        py.detach(move || {
            let t = Instant::now();
            let env = Environment::from_owned_soup(soup, Path::new(MEMORY_MESH)).map_err(mesh_error)?;
            let s = Scenario::from_mesh(base, env).map_err(scenario_error)?;
            Ok(Self::new(s, t.elapsed().as_secs_f64()))
        })
    }

    /// The scenario's name (``name``, else the file stem or the built-in's name).
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Where the mesh came from: its file, ``builtin:<name>`` or ``from_mesh``.
    #[getter]
    fn mesh_source(&self) -> String {
        self.inner.mesh_source.display().to_string()
    }

    /// Start hover position, m.
    #[getter]
    fn start(&self) -> [f64; 3] {
        self.inner.settings.start
    }

    /// Goal hover position, m.
    #[getter]
    fn goal(&self) -> [f64; 3] {
        self.inner.settings.goal
    }

    /// The PRM sampling box's smallest corner, m.
    #[getter]
    fn bounds_min(&self) -> [f64; 3] {
        self.inner.settings.bounds_min
    }

    /// The PRM sampling box's largest corner, m.
    #[getter]
    fn bounds_max(&self) -> [f64; 3] {
        self.inner.settings.bounds_max
    }

    /// Required clearance, m.
    #[getter]
    fn d_min(&self) -> f64 {
        self.inner.settings.d_min
    }

    /// N, the number of control intervals.
    #[getter]
    fn horizon_steps(&self) -> usize {
        self.inner.settings.horizon_steps
    }

    /// tf, s.
    #[getter]
    fn final_time(&self) -> f64 {
        self.inner.settings.final_time
    }

    /// The scenario's default seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.settings.seed
    }

    /// Every setting as the scenario file's keys (a dict; the mesh as the file names it).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut v = settings_json(&self.inner.settings)?;
        v["bounds_min"] = serde_json::json!(self.inner.settings.bounds_min);
        v["bounds_max"] = serde_json::json!(self.inner.settings.bounds_max);
        crate::convert::to_py(py, &v)
    }

    /// The mesh: ``(vertices (V, 3) float64, faces (F, 3) int64)`` as the planner holds it.
    fn mesh<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let soup = self.inner.env.to_soup();
        let faces: Vec<i64> = soup.triangles.iter().flatten().map(|&k| k as i64).collect();
        let faces = numpy::ndarray::Array2::from_shape_vec((soup.triangles.len(), 3), faces)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok((arrays::rows(py, &soup.vertices)?, numpy::IntoPyArray::into_pyarray(faces, py).into_any()))
    }

    fn __repr__(&self) -> String {
        let m = self.inner.env.stats();
        format!(
            "Scenario({:?}, mesh={:?}, {} triangles, start={:?}, goal={:?})",
            self.inner.name,
            self.mesh_source(),
            m.triangles,
            self.inner.settings.start,
            self.inner.settings.goal
        )
    }

    /// Pickles as its settings (TOML, exact floats), its mesh (raw f64 and u64 bytes), its name
    /// and mesh source: unpickling rebuilds the same environment, hence the same plans.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let s = &self.inner;
        let toml = toml::to_string(&s.settings).map_err(|e| ScenarioError::new_err(e.to_string()))?;
        let soup = s.env.to_soup();
        let verts = arrays::to_bytes(soup.vertices.iter().flatten().copied());
        let tris: Vec<u8> = soup.triangles.iter().flatten().flat_map(|k| k.to_le_bytes()).collect();
        let args = PyTuple::new(
            py,
            [
                toml.into_pyobject(py)?.into_any(),
                PyBytes::new(py, &verts).into_any(),
                PyBytes::new(py, &tris).into_any(),
                s.name.clone().into_pyobject(py)?.into_any(),
                s.mesh_source.display().to_string().into_pyobject(py)?.into_any(),
                self.load_s.into_pyobject(py)?.into_any(),
            ],
        )?;
        Ok((py.import("hoverplan")?.getattr("_scenario_from_state")?, args))
    }

    /// The inverse of ``__reduce__`` (not for direct use).
    #[staticmethod]
    fn _from_state(
        py: Python<'_>,
        toml: String,
        vertices: &Bound<'_, PyBytes>,
        triangles: &Bound<'_, PyBytes>,
        name: String,
        mesh_source: String,
        load_s: f64,
    ) -> PyResult<Self> {
        let settings: ScenarioSettings = toml::from_str(&toml).map_err(|e| ScenarioError::new_err(e.to_string()))?;
        let soup = TriangleSoup {
            vertices: arrays::chunked::<3>(&arrays::from_bytes(vertices.as_bytes())),
            triangles: triangles
                .as_bytes()
                .chunks_exact(24)
                .map(|c| std::array::from_fn(|i| u64::from_le_bytes(c[8 * i..8 * i + 8].try_into().unwrap_or([0; 8]))))
                .collect(),
        };
        py.detach(move || {
            let env = Environment::from_owned_soup(soup, Path::new(&mesh_source)).map_err(mesh_error)?;
            let source_name = mesh_source.clone();
            Scenario::from_parts(settings, env, name, PathBuf::from(mesh_source), &source_name)
                .map(|s| Self::new(s, load_s))
                .map_err(scenario_error)
        })
    }
}

//! Loading a scenario the way the planner will: parse, resolve the mesh, build the environment,
//! validate every field against it.

use super::{builtin, ScenarioError, ScenarioSettings};
use crate::env::{fmt_point, Environment, MeshFormat, Vec3};
use std::path::{Path, PathBuf};

/// A validated scenario with its environment built.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The settings as read (with `mesh` as written in the file).
    pub settings: ScenarioSettings,
    /// The environment mesh with its BVH.
    pub env: Environment,
    /// The scenario's name: `name`, else the file stem or the built-in's name.
    pub name: String,
    /// Where the mesh came from: the resolved file path, or `builtin:<name>`.
    pub mesh_source: PathBuf,
}

impl ScenarioSettings {
    /// Parses scenario text (TOML, or JSON when `json`) and validates everything that does not
    /// need the mesh; `path` names the source in errors.
    pub fn parse(text: &str, json: bool, path: &Path) -> Result<Self, ScenarioError> {
        let parse_err = |message: String| ScenarioError::Parse { path: path.to_path_buf(), message };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let settings: ScenarioSettings = if json {
            crate::json::from_str(text).map_err(parse_err)?
        } else {
            toml::from_str(text).map_err(|e| parse_err(e.to_string().trim_end().to_string()))?
        };
        validate_settings(&settings, &path.display().to_string())?;
        Ok(settings)
    }
}

impl Scenario {
    /// A built-in name (`simple`, `maze`, `twostorey`, `cave`) or the path of a scenario file.
    pub fn resolve(name_or_path: &str) -> Result<Self, ScenarioError> {
        if let Some(s) = Self::builtin(name_or_path) {
            return s;
        }
        Self::from_file(Path::new(name_or_path))
    }

    /// One of the built-in scenarios, or `None` for an unknown name.
    pub fn builtin(name: &str) -> Option<Result<Self, ScenarioError>> {
        let (settings, soup) = builtin::generate(name)?;
        let source = format!("builtin:{name}");
        Some(
            Environment::from_soup(&soup, Path::new(&source))
                .map_err(ScenarioError::from)
                .and_then(|env| Self::from_parts(settings, env, name.to_string(), PathBuf::from(source), name)),
        )
    }

    /// Reads a `.toml` or `.json` scenario file and the mesh it names.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if ext != "toml" && ext != "json" {
            if !path.exists() {
                return Err(ScenarioError::Io {
                    path: path.to_path_buf(),
                    cause: std::io::Error::new(
                        std::io::ErrorKind::NotFound,
                        format!("no such file, and not a built-in scenario ({})", builtin::NAMES.join(", ")),
                    ),
                });
            }
            return Err(ScenarioError::UnknownFormat { path: path.to_path_buf() });
        }
        let text =
            std::fs::read_to_string(path).map_err(|cause| ScenarioError::Io { path: path.to_path_buf(), cause })?;
        // Check what can be checked before the (possibly slow) mesh load.
        let settings = ScenarioSettings::parse(&text, ext == "json", path)?;
        let source_name = path.display().to_string();
        let mesh_path = settings.mesh_path(path);
        let env = Environment::load(&mesh_path)?;
        let name = settings
            .name
            .clone()
            .unwrap_or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
        Self::from_parts(settings, env, name, mesh_path, &source_name)
    }

    /// Assembles and validates a scenario from settings and an environment; `source_name` (the
    /// scenario file or built-in name) prefixes validation errors.
    pub fn from_parts(
        settings: ScenarioSettings,
        env: Environment,
        name: String,
        mesh_source: PathBuf,
        source_name: &str,
    ) -> Result<Self, ScenarioError> {
        validate_against(&settings, &env, source_name)?;
        Ok(Scenario { settings, env, name, mesh_source })
    }

    /// Clearance of the start position, m.
    pub fn start_clearance(&self) -> f64 {
        self.env.point_clearance(Vec3::from(self.settings.start))
    }

    /// Clearance of the goal position, m.
    pub fn goal_clearance(&self) -> f64 {
        self.env.point_clearance(Vec3::from(self.settings.goal))
    }

    /// Writes `<dir>/<name>.<mesh ext>` and `<dir>/<name>.toml`; loading the TOML gives the same
    /// triangles and settings.
    pub fn export(&self, dir: &Path, format: MeshFormat) -> std::io::Result<(PathBuf, PathBuf)> {
        write_scenario(&self.settings, &self.env.to_soup(), &self.name, dir, format)
    }
}

fn invalid(source: &str, field: &str, value: impl std::fmt::Display, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        source_name: source.into(),
        field: field.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// The checks that need no mesh: finiteness, signs, the box, start and goal inside it.
/// Writes `<dir>/<name>.<format>` and `<dir>/<name>.toml` (naming that mesh), atomically;
/// returns both paths.
pub fn write_scenario(
    settings: &ScenarioSettings,
    soup: &crate::env::TriangleSoup,
    name: &str,
    dir: &Path,
    format: MeshFormat,
) -> std::io::Result<(PathBuf, PathBuf)> {
    std::fs::create_dir_all(dir)?;
    let mesh_name = format!("{name}.{}", format.extension());
    let mesh_path = dir.join(&mesh_name);
    match format {
        MeshFormat::Obj => crate::env::write_obj(soup, &mesh_path)?,
        MeshFormat::Stl => crate::env::write_stl(soup, &mesh_path)?,
        MeshFormat::Ply => crate::env::write_ply(soup, &mesh_path)?,
    }
    let mut settings = settings.clone();
    settings.mesh = PathBuf::from(mesh_name);
    settings.name = Some(name.to_string());
    let toml = toml::to_string(&settings).map_err(std::io::Error::other)?;
    let toml_path = dir.join(format!("{name}.toml"));
    crate::atomic::write_atomic(&toml_path, toml.as_bytes())?;
    Ok((mesh_path, toml_path))
}

/// Validates `s` and checks its start and goal against `env` (clear by at least d_min).
pub(crate) fn validate_against(
    s: &ScenarioSettings,
    env: &Environment,
    source_name: &str,
) -> Result<(), ScenarioError> {
    validate_settings(s, source_name)?;
    for (field, p) in [("start", s.start), ("goal", s.goal)] {
        let c = env.point_clearance(Vec3::from(p));
        if c < s.d_min {
            return Err(ScenarioError::Invalid {
                source_name: source_name.to_string(),
                field: field.into(),
                value: fmt_point(p),
                reason: format!(
                    "{c:.3} m from the mesh, closer than d_min = {} m; move it into free space or lower d_min",
                    s.d_min
                ),
            });
        }
    }
    Ok(())
}

fn validate_settings(s: &ScenarioSettings, src: &str) -> Result<(), ScenarioError> {
    for (field, p) in [("bounds_min", s.bounds_min), ("bounds_max", s.bounds_max), ("start", s.start), ("goal", s.goal)]
    {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(invalid(src, field, fmt_point(p), "every coordinate must be a finite number"));
        }
    }
    for axis in 0..3 {
        if s.bounds_min[axis] >= s.bounds_max[axis] {
            return Err(invalid(
                src,
                "bounds_max",
                fmt_point(s.bounds_max),
                format!("the box is empty: bounds_min {} is not below it on every axis", fmt_point(s.bounds_min)),
            ));
        }
    }
    for (field, p) in [("start", s.start), ("goal", s.goal)] {
        if (0..3).any(|i| p[i] < s.bounds_min[i] || p[i] > s.bounds_max[i]) {
            return Err(invalid(
                src,
                field,
                fmt_point(p),
                format!("outside the sampling box {} .. {}", fmt_point(s.bounds_min), fmt_point(s.bounds_max)),
            ));
        }
    }
    if !(s.d_min.is_finite() && s.d_min > 0.0) {
        return Err(invalid(src, "d_min", s.d_min, "must be a positive number of metres"));
    }
    if !(s.final_time.is_finite() && s.final_time > 0.0) {
        return Err(invalid(src, "final_time", s.final_time, "must be a positive number of seconds"));
    }
    if let Some(t) = s.time_limit {
        if !(t.is_finite() && t >= 0.0) {
            return Err(invalid(src, "time_limit", t, "must be a non-negative number of seconds"));
        }
    }
    if s.horizon_steps < 2 {
        return Err(invalid(src, "horizon_steps", s.horizon_steps, "N must be at least 2"));
    }
    if s.prm_nodes == 0 {
        return Err(invalid(src, "prm_nodes", 0, "the roadmap needs at least one node"));
    }
    let model_err = |e: crate::model::ModelError| {
        let (field, value) = match &e {
            crate::model::ModelError::NotPositive { field, value } => (field.to_string(), value.to_string()),
            crate::model::ModelError::CannotHover { max, .. } => ("vehicle.thrust_max".into(), max.to_string()),
        };
        invalid(src, &field, value, e.to_string())
    };
    s.vehicle.validate().map_err(model_err)?;
    s.integrator.validate().map_err(model_err)?;
    s.roadmap.validate().map_err(|(field, value)| invalid(src, field, value, "invalid roadmap setting"))?;
    s.solver.validate().map_err(|(field, value)| invalid(src, field, value, "invalid solver setting"))?;
    check_budget(s).map_err(|(field, value, why)| invalid(src, field, value, why))
}

/// The settings' buffers against the memory budget ([`budget`](crate::budget)), before any is
/// allocated: `(field, value, why)` for the first that does not fit.
fn check_budget(s: &ScenarioSettings) -> Result<(), (&'static str, String, String)> {
    use crate::budget;
    let diag = (0..3).map(|k| (s.bounds_max[k] - s.bounds_min[k]).powi(2)).sum::<f64>().sqrt();
    let d_incr = s.roadmap.d_incr.unwrap_or(s.d_min / 2.0);
    let nodes = s.prm_nodes as f64 * s.roadmap.max_nodes_factor.max(1.0);
    let h = s.final_time / s.horizon_steps as f64;
    let checks = [
        ("prm_nodes", s.prm_nodes.to_string(), budget::roadmap(nodes, s.roadmap.k_neighbors)),
        ("roadmap.d_incr", d_incr.to_string(), budget::subdivision(diag, d_incr)),
        (
            "horizon_steps",
            s.horizon_steps.to_string(),
            budget::transcription(s.horizon_steps, h, s.integrator.max_step),
        ),
        ("final_time", s.final_time.to_string(), budget::rollout(s.final_time)),
    ];
    for (field, value, need) in checks {
        need.check().map_err(|why| (field, value, why))?;
    }
    Ok(())
}

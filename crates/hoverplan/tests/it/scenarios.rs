//! Scenario files: export round trip, unknown keys, and validation errors that name the field.

use hoverplan::env::MeshFormat;
use hoverplan::scenario::{builtin, Scenario, ScenarioError};
use std::path::Path;

/// Each triangle as its three corner coordinates, in mesh order.
fn corners(s: &Scenario) -> Vec<[[f64; 3]; 3]> {
    s.env.triangles().map(|t| t.map(|v| v.to_array())).collect()
}

#[test]
fn exported_builtins_load_back_identically() {
    let dir = tempfile::tempdir().unwrap();
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        let (_, toml) = s.export(dir.path(), MeshFormat::Obj).unwrap();
        let back = Scenario::from_file(&toml).unwrap();
        assert_eq!(back.name, name);
        let mut want = s.settings.clone();
        want.mesh = format!("{name}.obj").into();
        assert_eq!(back.settings, want, "{name}");
        assert_eq!(corners(&back), corners(&s), "{name}: triangles differ after export");
    }
}

#[test]
fn stl_and_ply_exports_load() {
    let dir = tempfile::tempdir().unwrap();
    let s = Scenario::resolve("simple").unwrap();
    for f in [MeshFormat::Stl, MeshFormat::Ply] {
        let sub = dir.path().join(f.extension());
        let (_, toml) = s.export(&sub, f).unwrap();
        let back = Scenario::from_file(&toml).unwrap();
        assert_eq!(back.env.stats().triangles, s.env.stats().triangles);
    }
}

/// Writes the SIMPLE scenario with `edit` applied to its TOML text, and loads it.
fn load_edited(dir: &Path, edit: impl Fn(String) -> String) -> Result<Scenario, ScenarioError> {
    let s = Scenario::resolve("simple").unwrap();
    let (_, toml) = s.export(dir, MeshFormat::Obj).unwrap();
    let text = std::fs::read_to_string(&toml).unwrap();
    let edited = dir.join("edited.toml");
    std::fs::write(&edited, edit(text)).unwrap();
    Scenario::from_file(&edited)
}

fn field_of(e: &ScenarioError) -> String {
    match e {
        ScenarioError::Invalid { field, .. } => field.clone(),
        other => panic!("expected a validation error, got {other}"),
    }
}

#[test]
fn validation_names_field_and_value() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: [(&str, &str, &str, &str); 9] = [
        ("start = [2.0, 2.0, 1.5]", "start = [20.0, 2.0, 1.5]", "start", "outside the sampling box"),
        ("goal = [14.0, 2.0, 1.5]", "goal = [14.0, 2.0, 0.2]", "goal", "closer than d_min = 0.5 m"),
        ("start = [2.0, 2.0, 1.5]", "start = [8.0, 2.0, 1.5]", "start", "from the mesh"),
        ("horizon_steps = 10", "horizon_steps = 1", "horizon_steps", "at least 2"),
        ("final_time = 40.0", "final_time = 0.0", "final_time", "positive"),
        ("d_min = 0.5", "d_min = -0.1", "d_min", "positive"),
        ("d_min = 0.5", "d_min = nan", "d_min", "positive"),
        ("start = [2.0, 2.0, 1.5]", "start = [nan, 2.0, 1.5]", "start", "finite"),
        ("mass = 1.826", "mass = 0.0", "vehicle.mass", "positive"),
    ];
    for (from, to, field, reason) in cases {
        let e = load_edited(d, |t| {
            assert!(t.contains(from), "{from}");
            t.replace(from, to)
        })
        .unwrap_err();
        assert_eq!(field_of(&e), field, "{e}");
        assert!(e.to_string().contains(reason), "{e}");
        assert!(e.to_string().contains("edited.toml"), "{e}");
    }
}

#[test]
fn unknown_and_missing_keys_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let e = load_edited(dir.path(), |t| t.replace("seed = 0", "seed = 0\nspeed = 3")).unwrap_err();
    assert!(matches!(e, ScenarioError::Parse { .. }) && e.to_string().contains("speed"), "{e}");
    let e = load_edited(dir.path(), |t| t.replace("tau_att", "tau_attitude")).unwrap_err();
    assert!(e.to_string().contains("tau_attitude"), "{e}");
    let e = load_edited(dir.path(), |t| t.replace("d_min = 0.5\n", "")).unwrap_err();
    assert!(e.to_string().contains("d_min"), "{e}");
}

#[test]
fn json_scenarios_load_and_mesh_errors_name_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let s = Scenario::resolve("simple").unwrap();
    s.export(dir.path(), MeshFormat::Obj).unwrap();
    let mut v = serde_json::to_value(&s.settings).unwrap();
    let p = dir.path().join("s.json");
    std::fs::write(&p, v.to_string()).unwrap();
    assert_eq!(Scenario::from_file(&p).unwrap().env.stats().triangles, 256);
    v["mesh"] = "missing.stl".into();
    std::fs::write(&p, v.to_string()).unwrap();
    let e = Scenario::from_file(&p).unwrap_err();
    assert!(e.to_string().contains("missing.stl"), "{e}");
    let e = Scenario::resolve("no-such-scenario").unwrap_err();
    assert!(e.to_string().contains("simple, maze, twostorey, cave"), "{e}");
}

#[test]
fn the_readme_scenario_example_parses_with_its_documented_defaults() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let start = readme.find("```toml\n").expect("README has a TOML example") + 8;
    let end = start + readme[start..].find("```").unwrap();
    let s: hoverplan::scenario::ScenarioSettings = toml::from_str(&readme[start..end]).unwrap();
    let defaults = Scenario::resolve("simple").unwrap().settings;
    assert_eq!(s.solver, defaults.solver, "README [solver] must show the defaults");
    assert_eq!(s.roadmap.k_neighbors, defaults.roadmap.k_neighbors);
    assert_eq!(s.roadmap.edges, defaults.roadmap.edges);
    assert_eq!(s.integrator, defaults.integrator);
    assert!((s.vehicle.thrust_max - defaults.vehicle.thrust_max).abs() < 1e-9);
}

#[test]
fn generated_worlds_have_about_the_requested_triangles_and_load_as_scenarios() {
    use hoverplan::scenario::builtin::{generate_world, WorldKind};
    let dir = tempfile::tempdir().unwrap();
    for (kind, n) in [(WorldKind::City, 5000), (WorldKind::Cave, 5000), (WorldKind::City, 20000)] {
        let (settings, soup) = generate_world(kind, n, 3);
        let got = soup.triangles.len() as f64;
        assert!((got - n as f64).abs() <= 0.05 * n as f64, "{kind:?} {n}: {got} triangles");
        let name = settings.name.clone().unwrap();
        assert_eq!(name, format!("{}-{n}", kind.name()));
        let (_, toml) =
            hoverplan::scenario::write_scenario(&settings, &soup, &name, dir.path(), MeshFormat::Ply).unwrap();
        // Loads back through the ordinary path: start and goal valid, straight line blocked.
        let s = Scenario::from_file(&toml).unwrap();
        let (a, b) = (s.settings.start.into(), s.settings.goal.into());
        assert!(!s.env.line_of_sight(a, b, s.settings.d_min), "{kind:?}: the straight line is free");
        if kind == WorldKind::Cave {
            assert!(s.env.stats().closed, "the generated cave is closed");
        }
        // Deterministic given the seed; another seed gives another world.
        assert_eq!(generate_world(kind, n, 3).1.vertices, soup.vertices);
        assert_ne!(generate_world(kind, n, 4).1.vertices, soup.vertices);
    }
}

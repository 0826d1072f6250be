//! Plans through a user's OBJ (or STL, PLY) mesh with the library API alone.
//! `cargo run --release --example plan_obj -- room.obj 1,1,1 9,5,1.5 plan.json`
use hoverplan::{env::Environment, plan, scenario::builtin, scenario::Scenario};
use std::path::{Path, PathBuf};

fn point(s: &str) -> [f64; 3] {
    let v: Vec<f64> = s.split(',').map(|c| c.trim().parse().expect("x,y,z")).collect();
    [v[0], v[1], v[2]]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [mesh, start, goal, out] = &args[..] else { return Err("usage: plan_obj MESH X,Y,Z X,Y,Z OUT.json".into()) };
    let env = Environment::load(Path::new(mesh))?;
    let stats = env.stats().clone();
    // Start from SIMPLE's settings (the paper's vehicle, N = 10, tf = 40 s) and set the rest.
    let mut settings = builtin::generate("simple").expect("built-in").0;
    settings.name = Some("user".into());
    settings.mesh = PathBuf::from(mesh);
    settings.bounds_min = stats.bounds_min;
    settings.bounds_max = stats.bounds_max;
    settings.start = point(start);
    settings.goal = point(goal);
    let scenario = Scenario::from_parts(settings, env, "user".into(), PathBuf::from(mesh), mesh)?;
    let p = plan::plan(&scenario, 1);
    println!("{:?}: {}", p.status, p.message.as_deref().unwrap_or("verified safe"));
    let json = serde_json::to_string_pretty(&plan::plan_json(&scenario, &p, 0.0))?;
    hoverplan::atomic::write_atomic(Path::new(out), json.as_bytes())?;
    Ok(())
}

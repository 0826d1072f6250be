//! `hoverplan verify`: an independent check of a plan file.

use crate::args::VerifyArgs;
use hoverplan::env::Environment;
use hoverplan::model::{hover_state, VehicleParams};
use hoverplan::scenario::{fmt_point, Scenario};
use hoverplan::verify::{verify, PlanFile};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The world a plan file is checked or drawn against.
pub struct World {
    pub env: Environment,
    pub vehicle: VehicleParams,
    pub d_min: f64,
    pub start: [f64; 3],
    pub goal: [f64; 3],
    /// d_min, the vehicle, start and goal are the scenario's (given, named by the plan file, or
    /// its built-in), not the plan file's own.
    pub from_scenario: bool,
}

/// The scenario a plan is judged by: `--scenario`, else the scenario file the plan names
/// (relative to the plan file), else its built-in.
fn plan_scenario(plan: &PlanFile, plan_path: &Path, scenario: Option<&str>) -> Option<String> {
    let dir = plan_path.parent().unwrap_or(Path::new(""));
    scenario
        .map(String::from)
        .or_else(|| plan.scenario.file.as_ref().map(|f| dir.join(f).display().to_string()))
        .or_else(|| plan.scenario.mesh.strip_prefix("builtin:").map(String::from))
}

/// The mesh file a plan names, a relative path taken against the plan file's directory (where
/// `plan` writes it from); `None` for a built-in.
pub fn plan_mesh(plan: &PlanFile, plan_path: &Path) -> Option<PathBuf> {
    if plan.scenario.mesh.starts_with("builtin:") {
        return None;
    }
    Some(plan_path.parent().unwrap_or(Path::new("")).join(&plan.scenario.mesh))
}

/// The files `verify`, `view` and `plot` read: the plan file, and the scenario given or the
/// plan's mesh.
pub fn inputs(plan: &PlanFile, plan_path: &Path, scenario: Option<&str>) -> Vec<(String, PathBuf)> {
    let mut out = vec![("the plan file".to_string(), plan_path.to_path_buf())];
    match plan_scenario(plan, plan_path, scenario) {
        Some(s) => out.extend(crate::paths::scenario_inputs(&s)),
        None => out.extend(plan_mesh(plan, plan_path).map(|m| ("the plan's mesh".to_string(), m))),
    }
    out
}

/// Refuses (exit 2) an `--out` of `view` or `plot` that is one of the files they read.
pub fn check_output(plan: &PlanFile, plan_path: &Path, scenario: Option<&str>, out: &Path) -> anyhow::Result<()> {
    let owned = inputs(plan, plan_path, scenario);
    let named: Vec<crate::paths::Named> = owned.iter().map(|(w, p)| (w.clone(), p.as_path())).collect();
    crate::paths::check(&named, &[("--out".to_string(), out)])
}

/// The scenario given, else the plan's built-in, else its mesh file (with the plan's vehicle).
pub fn world(plan: &PlanFile, plan_path: &Path, scenario: Option<&str>) -> anyhow::Result<World> {
    let ps = &plan.scenario;
    let w = match plan_scenario(plan, plan_path, scenario) {
        Some(name) => {
            let s = Scenario::resolve(&name)?;
            World {
                vehicle: s.settings.vehicle.clone(),
                d_min: s.settings.d_min,
                start: s.settings.start,
                goal: s.settings.goal,
                env: s.env,
                from_scenario: true,
            }
        }
        None => {
            let mesh = plan_mesh(plan, plan_path).unwrap_or_default();
            World {
                env: Environment::load(&mesh)?,
                vehicle: plan.vehicle.clone().unwrap_or_default(),
                d_min: ps.d_min,
                start: ps.start,
                goal: ps.goal,
                from_scenario: false,
            }
        }
    };
    plan.check_endpoints(w.start, w.goal).map_err(anyhow::Error::msg)?;
    Ok(w)
}

pub fn run(args: VerifyArgs) -> anyhow::Result<ExitCode> {
    let plan = PlanFile::load(&args.plan)?;
    let w = world(&plan, &args.plan, args.scenario.as_deref())?;
    if !w.from_scenario {
        anyhow::bail!(
            "{}: the plan file names no scenario (no scenario.file, not a built-in): pass --scenario FILE; \
             d_min and the vehicle are judged from the scenario, never from the plan file",
            args.plan.display()
        );
    }
    let inconsistent = |why: String| anyhow::anyhow!("{}: plan file inconsistent: {why}", args.plan.display());
    plan.check_consistent(w.d_min, &w.vehicle, w.start).map_err(inconsistent)?;
    let h = plan.scenario.final_time / plan.scenario.horizon_steps as f64;
    let y0 = hover_state(&w.vehicle, w.start, 0.0);
    let (rep, _) = verify(&w.env, &w.vehicle, &y0, &plan.controls, h, w.goal, w.d_min);
    print_report(&rep);
    Ok(if rep.safe { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn print_report(rep: &hoverplan::verify::VerifyReport) {
    crate::say!("{}", if rep.safe { "safe" } else { "UNSAFE" });
    let ok = |b: bool| if b { "ok" } else { "FAIL" };
    crate::say!(
        "  clearance  {:<4} min {:.3} m (d_min {}) at t = {:.3} s, {}",
        ok(rep.min_clearance >= rep.d_min),
        rep.min_clearance,
        rep.d_min,
        rep.min_clearance_time,
        fmt_point(rep.min_clearance_at)
    );
    match &rep.worst_bound {
        Some(b) => crate::say!("  bounds     FAIL worst violation {:.3e}: {b}", rep.worst_bound_violation),
        None => crate::say!("  bounds     ok"),
    }
    crate::say!(
        "  end hover  {:<4} position error {:.4} m (≤ {}), speed {:.4} m/s (≤ {})",
        ok(rep.end_position_error <= hoverplan::verify::END_POS_TOL && rep.end_speed <= hoverplan::verify::END_VEL_TOL),
        rep.end_position_error,
        hoverplan::verify::END_POS_TOL,
        rep.end_speed,
        hoverplan::verify::END_VEL_TOL
    );
    crate::say!("  hover hold {:<4} hover commands held after the end keep d_min", ok(rep.hold_clear));
}

//! `hoverplan verify`: an independent check of a plan file.

use crate::args::VerifyArgs;
use hoverplan::env::Environment;
use hoverplan::model::{hover_state, VehicleParams};
use hoverplan::scenario::{fmt_point, Scenario};
use hoverplan::verify::{verify, PlanFile};
use std::path::Path;
use std::process::ExitCode;

pub fn run(args: VerifyArgs) -> anyhow::Result<ExitCode> {
    let plan = PlanFile::load(&args.plan)?;
    let ps = &plan.scenario;
    // The environment: the scenario given, else the plan's built-in, else its mesh file.
    let (env, vehicle, d_min, start, goal) = match &args.scenario {
        Some(name) => {
            let s = Scenario::resolve(name)?;
            let v = s.settings.vehicle.clone();
            (s.env, v, s.settings.d_min, s.settings.start, s.settings.goal)
        }
        None => {
            let vehicle = plan.vehicle.clone().unwrap_or_default();
            let env = match ps.mesh.strip_prefix("builtin:") {
                Some(name) => Scenario::resolve(name)?.env,
                None => Environment::load(Path::new(&ps.mesh))?,
            };
            (env, vehicle, ps.d_min, ps.start, ps.goal)
        }
    };
    check_same(ps.start, start, "start")?;
    check_same(ps.goal, goal, "goal")?;
    let h = ps.final_time / ps.horizon_steps as f64;
    let y0 = hover_state(&vehicle, start, 0.0);
    let (rep, _) = verify(&env, &vehicle, &y0, &plan.controls, h, goal, d_min);
    print_report(&rep, &vehicle);
    Ok(if rep.safe { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn check_same(a: [f64; 3], b: [f64; 3], what: &str) -> anyhow::Result<()> {
    if a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-9) {
        anyhow::bail!("the plan's {what} {} differs from the scenario's {}", fmt_point(a), fmt_point(b));
    }
    Ok(())
}

fn print_report(rep: &hoverplan::verify::VerifyReport, _vehicle: &VehicleParams) {
    println!("{}", if rep.safe { "safe" } else { "UNSAFE" });
    let ok = |b: bool| if b { "ok" } else { "FAIL" };
    println!(
        "  clearance  {:<4} min {:.3} m (d_min {}) at t = {:.3} s, {}",
        ok(rep.min_clearance >= rep.d_min),
        rep.min_clearance,
        rep.d_min,
        rep.min_clearance_time,
        fmt_point(rep.min_clearance_at)
    );
    match &rep.worst_bound {
        Some(b) => println!("  bounds     FAIL worst violation {:.3e}: {b}", rep.worst_bound_violation),
        None => println!("  bounds     ok"),
    }
    println!(
        "  end hover  {:<4} position error {:.4} m (≤ {}), speed {:.4} m/s (≤ {})",
        ok(rep.end_position_error <= hoverplan::verify::END_POS_TOL && rep.end_speed <= hoverplan::verify::END_VEL_TOL),
        rep.end_position_error,
        hoverplan::verify::END_POS_TOL,
        rep.end_speed,
        hoverplan::verify::END_VEL_TOL
    );
}

//! plan.json (format "hoverplan.plan/1", a public contract) and the 10 ms trajectory CSV.

use super::report::Plan;
use crate::model::{Control, State, VehicleParams};
use crate::scenario::Scenario;
use crate::verify::dense_rollout;
use serde_json::{json, Value};
use std::io::Write;

fn pts(p: &[crate::env::Vec3]) -> Vec<[f64; 3]> {
    p.iter().map(|v| v.to_array()).collect()
}

/// JSON numbers cannot be NaN or infinite; those become null.
fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The plan.json document. `load_s` is the time spent reading the mesh and building its BVH.
/// The start and goal are the plan's own (a batch query's, where it has them); a plan without a
/// roadmap sketch (batch plans share theirs) has `"roadmap": null`. `scenario.mesh` is the mesh
/// file's absolute path (`builtin:NAME` for a built-in), so that the document names it wherever
/// it is written; the CLI rewrites it relative to the file it writes.
pub fn plan_json(scenario: &Scenario, plan: &Plan, load_s: f64) -> Value {
    let set = &scenario.settings;
    let t = &plan.timings;
    let v = plan.verification.as_ref();
    json!({
        "format": "hoverplan.plan/1",
        "scenario": {
            "name": scenario.name,
            "mesh": std::fs::canonicalize(&scenario.mesh_source)
                .unwrap_or_else(|_| scenario.mesh_source.clone())
                .display()
                .to_string(),
            "d_min": set.d_min,
            "start": plan.start,
            "goal": plan.goal,
            "final_time": set.final_time,
            "horizon_steps": set.horizon_steps,
        },
        "mesh_stats": scenario.env.stats(),
        "vehicle": set.vehicle,
        "seed": plan.seed,
        "status": plan.status,
        "message": plan.message,
        "timings_s": {
            "load": load_s,
            "roadmap": t.roadmap,
            "query": t.query,
            "refine": t.refine,
            "nlp": t.nlp,
            "verify": t.verify,
            "total": t.total,
        },
        "solver": {
            "name": plan.solver.name,
            "qp": plan.solver.qp,
            "status": plan.solver.status,
            "iterations": plan.solver.iterations,
            "objective": num(plan.solver.objective),
            "max_violation": num(plan.solver.max_violation),
            "stationarity": num(plan.solver.stationarity),
            "collision": set.solver.collision,
            "qp_s": plan.solver.qp_s,
            "eval_s": plan.solver.eval_s,
            "hessian_s": plan.solver.hessian_s,
            "initial_guess": plan.solver.initial_guess,
            "attempts": plan.solver.attempts,
        },
        "times": plan.times,
        "controls": plan.controls,
        "states": plan.states,
        "prepath": pts(&plan.prepath),
        "refined_path": pts(&plan.refined),
        "roadmap": if plan.roadmap.nodes.is_empty() { Value::Null } else { json!(plan.roadmap) },
        "min_clearance": {
            "knot_chords": num(plan.min_clearance_knot_chords),
            "flown": v.map(|v| num(v.min_clearance)).unwrap_or(Value::Null),
        },
        "verification": v,
    })
}

/// The CSV's sampling period, s.
const CSV_DT: f64 = 0.01;

/// Writes t, the 10 states and the 3 controls every 10 ms ([`sample_flight`]); the last row is
/// the end of the flight.
pub fn write_csv(scenario: &Scenario, plan: &Plan, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "t,x,y,z,vx,vy,vz,theta,phi,psi,T,u_theta,u_phi,u_T")?;
    let Some(first) = plan.states.first() else { return Ok(()) };
    let h = scenario.settings.final_time / plan.controls.len().max(1) as f64;
    for (t, y, u) in sample_flight(&scenario.settings.vehicle, first, &plan.controls, h, CSV_DT) {
        write!(w, "{t:.3}")?;
        for v in y.iter().chain(u.iter()) {
            write!(w, ",{v}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// The flight re-simulated from `first` with the verifier's 1 ms RK4 rollout of `controls`
/// (each held `h` seconds), every `dt` seconds (rounded to a whole number of rollout steps, at
/// least one) and at its end: the time, the state and the control held. Empty without controls.
pub fn sample_flight(
    p: &VehicleParams,
    first: &State,
    controls: &[Control],
    h: f64,
    dt: f64,
) -> Vec<(f64, State, Control)> {
    let n = controls.len();
    if n == 0 {
        return Vec::new();
    }
    let states = dense_rollout(p, first, controls, h);
    let steps = (states.len() - 1) / n;
    let sub = h / steps as f64;
    let stride = (dt / sub).round().max(1.0) as usize;
    let last = states.len() - 1;
    (0..=last)
        .step_by(stride)
        .chain((last % stride != 0).then_some(last))
        .map(|j| (j as f64 * sub, states[j], controls[(j / steps).min(n - 1)]))
        .collect()
}

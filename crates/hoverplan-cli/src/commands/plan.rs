//! `hoverplan plan`: the whole planner.

use crate::args::{CollisionArg, ContactArg, GuessArg, ObjectiveArg, PlanArgs, QpArg, SolverArg, SolverFlags};
use hoverplan::nlp::{Backend, CollisionMode, Contact, InitialGuess, QpBackend};
use hoverplan::plan::{min_time, plan, plan_json, write_csv, MinTimeOptions, Plan, PlanStatus};
use hoverplan::scenario::Scenario;
use std::process::ExitCode;
use std::time::Instant;

/// Applies the solver flags shared by `plan` and `bench` to a scenario's settings.
pub fn apply_overrides(s: &mut Scenario, flags: &SolverFlags) -> anyhow::Result<()> {
    if let Some(t) = flags.time_limit {
        if !(t.is_finite() && t >= 0.0) {
            anyhow::bail!("--time-limit {t}: must be a non-negative number of seconds");
        }
        s.settings.time_limit = Some(t);
    }
    if let Some(b) = flags.solver {
        s.settings.solver.backend = match b {
            SolverArg::Sqp => Backend::Sqp,
            SolverArg::Ipopt => Backend::Ipopt,
        };
        if let Err((key, why)) = s.settings.solver.validate() {
            anyhow::bail!("--solver: {key} = {why}");
        }
    }
    if let Some(q) = flags.qp {
        s.settings.solver.qp = match q {
            QpArg::Stagewise => QpBackend::Stagewise,
            QpArg::Clarabel => QpBackend::Clarabel,
        };
    }
    if let Some(c) = flags.collision {
        s.settings.solver.collision = match c {
            CollisionArg::Flown => CollisionMode::Flown,
            CollisionArg::Paper => CollisionMode::Paper,
        };
    }
    if let Some(c) = flags.contact {
        s.settings.solver.contact = match c {
            ContactArg::GuideRamp => Contact::GuideRamp,
            ContactArg::Guide => Contact::Guide,
            ContactArg::Depth => Contact::Depth,
        };
    }
    if let Some(g) = flags.initial_guess {
        s.settings.solver.initial_guess = match g {
            GuessArg::Paper => InitialGuess::Paper,
            GuessArg::Tracking => InitialGuess::Tracking,
            GuessArg::Effort => InitialGuess::Effort,
        };
    }
    Ok(())
}

pub fn run(args: PlanArgs, v: super::Verbosity) -> anyhow::Result<ExitCode> {
    let queries: Vec<crate::paths::Named> =
        args.queries.iter().map(|q| ("--queries".to_string(), q.as_path())).collect();
    crate::paths::check_command(
        &[&args.scenario],
        &queries,
        &[("--out", args.out.as_ref()), ("--csv", args.csv.as_ref())],
    )?;
    let t = Instant::now();
    let mut s = Scenario::resolve(&args.scenario)?;
    let load_s = t.elapsed().as_secs_f64();
    apply_overrides(&mut s, &args.flags)?;
    if let Some(q) = &args.queries {
        return super::queries::run(&s, q, &args, load_s);
    }
    if args.shard.is_some() || args.allow_failures {
        anyhow::bail!("--shard and --allow-failures apply to a batch: give --queries <CSV>");
    }
    let seed = args.seed.unwrap_or(s.settings.seed);
    let tf0 = s.settings.final_time;
    let (p, s, probes) = match args.objective {
        ObjectiveArg::Effort => (super::with_threads(args.flags.threads, || plan(&s, seed))?, s, None),
        ObjectiveArg::MinTime => {
            let w = args.time_weight;
            if !(w.is_finite() && w >= 0.0) {
                anyhow::bail!("--time-weight {w}: must be a non-negative number");
            }
            let (p, s2, probes) = super::with_threads(args.flags.threads, || {
                min_time(&s, seed, &MinTimeOptions { effort_weight: w, ..MinTimeOptions::default() })
            })?;
            (p, s2, Some(probes))
        }
    };
    if let Some(probes) = &probes {
        let tried: Vec<String> = probes.iter().map(|q| format!("{:.2} s {:?}", q.final_time, q.status)).collect();
        crate::say!("min-time: tf = {} s (scenario's {}); probes: {}", s.settings.final_time, tf0, tried.join(", "));
    }
    if let Some(out) = &args.out {
        let mut doc = plan_json(&s, &p, load_s);
        crate::paths::Sources::new(&s.mesh_source, &args.scenario, out).record(&mut doc);
        if let Some(probes) = &probes {
            doc["min_time"] = serde_json::json!({ "probes": probes });
        }
        let text = serde_json::to_string_pretty(&doc)?;
        hoverplan::atomic::write_atomic(out, text.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    }
    if let Some(csv) = &args.csv {
        hoverplan::atomic::write_atomic_with(csv, |w| write_csv(&s, &p, w))
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", csv.display()))?;
    }
    print_summary(&s, &p, load_s, v);
    Ok(if p.status == PlanStatus::Success { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// "12000 triangles", with the degenerate ones kept as segments and points when there are any.
fn mesh_summary(m: &hoverplan::env::MeshStats) -> String {
    match m.degenerate {
        0 => format!("{} triangles", m.triangles),
        d => format!("{} triangles, {d} of them degenerate, kept as segments and points", m.triangles),
    }
}

fn print_summary(s: &Scenario, p: &Plan, load_s: f64, v: super::Verbosity) {
    let status = serde_json::to_value(p.status).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
    crate::say!("{} seed {}: {status}", s.name, p.seed);
    if let Some(m) = &p.message {
        crate::say!("  {m}");
    }
    if v.quiet {
        return;
    }
    let t = &p.timings;
    crate::say!(
        "  timings: load {:.1} ms ({}) | roadmap {:.1} ms, query {:.1} ms, refine {:.1} ms, nlp {:.1} ms, verify {:.1} ms, total {:.1} ms",
        load_s * 1e3,
        mesh_summary(s.env.stats()),
        t.roadmap * 1e3,
        t.query * 1e3,
        t.refine * 1e3,
        t.nlp * 1e3,
        t.verify * 1e3,
        t.total * 1e3
    );
    let sv = &p.solver;
    // IPOPT reports no stationarity through its C interface, and its own time is not QPs.
    let (stationarity, own) = if sv.name == "ipopt" {
        (String::new(), "ipopt")
    } else {
        (format!(", stationarity {:.1e}", sv.stationarity), "qp")
    };
    crate::say!(
        "  solver: {} {}, {} iterations, J = {:.6}, max violation {:.1e}{stationarity} ({own} {:.1} ms, eval {:.1} ms, hessian {:.1} ms)",
        sv.name,
        sv.status.map(|st| format!("{st:?}").to_lowercase()).unwrap_or_else(|| "not run".into()),
        sv.iterations,
        sv.objective,
        sv.max_violation,
        sv.qp_s * 1e3,
        sv.eval_s * 1e3,
        sv.hessian_s * 1e3
    );
    if v.verbose > 0 {
        crate::say!(
            "  {:>4} {:>13} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6} {:>5}",
            "it",
            "J",
            "viol",
            "stat",
            "step",
            "alpha",
            "radius",
            "rows",
            "qp it"
        );
        for (k, h) in sv.history.iter().enumerate() {
            crate::say!(
                "  {:>4} {:>13.6e} {:>9.2e} {:>9.2e} {:>9.2e} {:>9.2e} {:>9.2e} {:>6} {:>5}",
                k,
                h.objective,
                h.max_violation,
                h.stationarity,
                h.step,
                h.alpha,
                h.radius,
                h.collision_rows,
                h.qp_iterations
            );
        }
    }
    if let Some(v) = &p.verification {
        crate::say!(
            "  verified (1 ms rollout): min clearance {:.3} m at t = {:.2} s (d_min {}), knot chords {:.3} m, end error {:.4} m, end speed {:.4} m/s{}",
            v.min_clearance,
            v.min_clearance_time,
            v.d_min,
            p.min_clearance_knot_chords,
            v.end_position_error,
            v.end_speed,
            v.worst_bound.as_ref().map(|b| format!(", worst bound violation {:.2e} ({b})", v.worst_bound_violation)).unwrap_or_default()
        );
    }
}

//! `hoverplan fly`: receding-horizon flight, reported like a plan (plan.json format plus
//! `replans`).

use crate::args::FlyArgs;
use hoverplan::model::hover_state;
use hoverplan::plan::{fly, FlyOptions};
use hoverplan::scenario::Scenario;
use hoverplan::verify::verify;
use serde_json::json;
use std::process::ExitCode;
use std::time::Instant;

/// The q-quantile of `sorted`, interpolated linearly between the order statistics around
/// position q (n − 1): for q = ½ and an even count the mean of the two middle values, the median
/// `bench` reports.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let at = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    sorted[lo] + (at - lo as f64) * (sorted[hi] - sorted[lo])
}

pub fn run(args: FlyArgs) -> anyhow::Result<ExitCode> {
    crate::paths::check_command(&[&args.scenario], &[], &[("--out", args.out.as_ref())])?;
    let t = Instant::now();
    let s = Scenario::resolve(&args.scenario)?;
    let load_s = t.elapsed().as_secs_f64();
    if args.horizon < 2 || args.execute == 0 || args.execute > args.horizon {
        anyhow::bail!(
            "--horizon {} / --execute {}: need horizon ≥ 2 and 1 ≤ execute ≤ horizon",
            args.horizon,
            args.execute
        );
    }
    if !(args.interval.is_finite() && args.interval > 0.0) {
        anyhow::bail!("--interval {}: must be a positive number of seconds", args.interval);
    }
    if let Some(t) = args.time_limit.filter(|t| !(t.is_finite() && *t >= 0.0)) {
        anyhow::bail!("--time-limit {t}: must be a non-negative number of seconds");
    }
    // Each replan is a transcription of the horizon and a verified rollout of it; the whole
    // flight, at most `max_replans` of `execute` intervals (the vehicle holds its hover while
    // replans fail), is verified by one rollout at the end.
    use hoverplan::budget;
    let max_step = s.settings.integrator.max_step;
    let longest = FlyOptions::default().max_replans as f64 * args.execute as f64 * args.interval;
    for need in [
        budget::transcription(args.horizon, args.interval, max_step),
        budget::rollout(args.horizon as f64 * args.interval),
    ] {
        need.check()
            .map_err(|why| anyhow::anyhow!("--horizon {} / --interval {}: {why}", args.horizon, args.interval))?;
    }
    budget::rollout(longest).check().map_err(|why| {
        anyhow::anyhow!(
            "--interval {} × --execute {} × {} replans (the longest flight, {longest} s): {why}",
            args.interval,
            args.execute,
            FlyOptions::default().max_replans
        )
    })?;
    if args.replan_iterations == Some(0) {
        anyhow::bail!("--replan-iterations 0: need at least one SQP iteration per replan");
    }
    let seeds = match &args.seeds {
        Some(r) => {
            if args.seed.is_some() || args.out.is_some() {
                anyhow::bail!("--seeds flies several flights: it takes neither --seed nor --out");
            }
            super::bench::parse_seeds(r)?
        }
        None => vec![args.seed.unwrap_or(s.settings.seed)],
    };
    let opt = FlyOptions {
        horizon_steps: args.horizon,
        interval: args.interval,
        execute_steps: args.execute,
        replan_iterations: args.replan_iterations,
        ..FlyOptions::default()
    };
    let opt = match args.time_limit {
        Some(t) => FlyOptions { replan_budget: t, budget_iterations: None, ..opt },
        None => opt,
    };
    let flights =
        seeds.iter().map(|&seed| one(&args, &s, seed, &opt, load_s)).collect::<anyhow::Result<Vec<Summary>>>()?;
    if flights.len() > 1 {
        let mut solves: Vec<f64> = flights.iter().flat_map(|f| f.solves.iter().copied()).collect();
        solves.sort_by(f64::total_cmp);
        let mut reached: Vec<f64> = flights.iter().filter(|f| f.safe).map(|f| f.flight_s).collect();
        reached.sort_by(f64::total_cmp);
        crate::say!(
            "{} flights: {}/{} reached and verified, median flight {:.1} s; {} replans ({} accepted, {} resumed), \
             solve p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms over all of them",
            flights.len(),
            reached.len(),
            flights.len(),
            percentile(&reached, 0.5),
            solves.len(),
            flights.iter().map(|f| f.accepted).sum::<usize>(),
            flights.iter().map(|f| f.resumed).sum::<usize>(),
            percentile(&solves, 0.5) * 1e3,
            percentile(&solves, 0.99) * 1e3,
            solves.last().copied().unwrap_or(f64::NAN) * 1e3,
        );
    }
    Ok(if flights.iter().all(|f| f.safe) { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// What one flight contributes to a `--seeds` summary.
struct Summary {
    safe: bool,
    flight_s: f64,
    solves: Vec<f64>,
    accepted: usize,
    resumed: usize,
}

/// Flies one seed, prints its summary and writes `--out`.
fn one(args: &FlyArgs, s: &Scenario, seed: u64, opt: &FlyOptions, load_s: f64) -> anyhow::Result<Summary> {
    let t = Instant::now();
    let f = super::with_threads(args.threads, || fly(s, seed, opt))?;
    let total_s = t.elapsed().as_secs_f64();
    let set = &s.settings;
    let tf = f.controls.len() as f64 * f.interval;
    let t = Instant::now();
    let y0 = hover_state(&set.vehicle, set.start, 0.0);
    let report = (!f.controls.is_empty())
        .then(|| verify(&s.env, &set.vehicle, &y0, &f.controls, f.interval, set.goal, set.d_min).0);
    let verify_s = t.elapsed().as_secs_f64();
    let safe = f.reached && report.as_ref().is_some_and(|r| r.safe);
    let mut solves: Vec<f64> = f.replans.iter().map(|r| r.solve_s).collect();
    solves.sort_by(f64::total_cmp);
    let accepted = f.replans.iter().filter(|r| r.status == "accepted").count();
    let resumed = f.replans.iter().filter(|r| r.resumed).count();
    let mean_iterations = f.replans.iter().map(|r| r.iterations as f64).sum::<f64>() / f.replans.len().max(1) as f64;
    let (p50, p99, max) =
        (percentile(&solves, 0.5), percentile(&solves, 0.99), solves.last().copied().unwrap_or(f64::NAN));
    crate::say!("{} seed {seed}: {}", s.name, if safe { "success" } else { "not reached" });
    if let Some(m) = &f.message {
        crate::say!("  {m}");
    }
    let solve_times = if solves.is_empty() {
        "no solve".to_string()
    } else {
        format!("solve p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms", p50 * 1e3, p99 * 1e3, max * 1e3)
    };
    crate::say!(
        "  flight {tf:.1} s in {} intervals of {} s; {} replans ({accepted} accepted, {resumed} resumed, {mean_iterations:.1} SQP iterations on average), {solve_times}; wall {:.2} s",
        f.controls.len(),
        f.interval,
        f.replans.len(),
        total_s
    );
    if let Some(r) = &report {
        crate::say!(
            "  verified (1 ms rollout of the whole flight): min clearance {:.3} m (d_min {}), end error {:.4} m, end speed {:.4} m/s",
            r.min_clearance, set.d_min, r.end_position_error, r.end_speed
        );
    }
    if let Some(out) = &args.out {
        let nlp_s: f64 = solves.iter().sum();
        let doc = json!({
            "format": "hoverplan.plan/1",
            "scenario": {
                "name": s.name,
                "mesh": crate::paths::reference_from(&s.mesh_source, out),
                "file": crate::paths::scenario_file(&args.scenario).map(|f| crate::paths::reference_from(f, out)),
                "d_min": set.d_min,
                "start": set.start,
                "goal": set.goal,
                "final_time": tf,
                "horizon_steps": f.controls.len(),
            },
            "vehicle": set.vehicle,
            "seed": seed,
            "status": if safe { "success" } else if f.reached { "unsafe" } else { "not_converged" },
            "message": f.message,
            "timings_s": { "load": load_s, "roadmap": f.roadmap_s, "nlp": nlp_s, "verify": verify_s, "total": total_s + verify_s },
            "times": (0..=f.controls.len()).map(|i| i as f64 * f.interval).collect::<Vec<_>>(),
            "controls": f.controls,
            "states": f.states,
            "prepath": [],
            "refined_path": f.refined.iter().map(|v| v.to_array()).collect::<Vec<_>>(),
            "min_clearance": { "flown": report.as_ref().map(|r| r.min_clearance) },
            "verification": report,
            "replans": f.replans,
            "replan_solve_s": { "p50": p50, "p99": p99, "max": max },
        });
        hoverplan::atomic::write_atomic(out, serde_json::to_string_pretty(&doc)?.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    }
    Ok(Summary { safe, flight_s: tf, solves, accepted, resumed })
}

#[cfg(test)]
mod tests {
    use super::percentile;

    #[test]
    fn percentiles_interpolate_and_the_median_of_an_even_count_is_the_middle_mean() {
        assert_eq!(percentile(&[1.0, 2.0, 4.0, 8.0], 0.5), 3.0);
        assert_eq!(percentile(&[1.0, 2.0, 4.0], 0.5), 2.0);
        assert_eq!(percentile(&[1.0, 2.0, 4.0, 8.0], 1.0), 8.0);
        assert_eq!(percentile(&[1.0, 2.0, 4.0, 8.0], 0.0), 1.0);
        assert!((percentile(&[0.0, 10.0], 0.99) - 9.9).abs() < 1e-12);
        assert!(percentile(&[], 0.5).is_nan());
    }
}

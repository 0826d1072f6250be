//! `hoverplan bench`: Table II of the paper, measured here, beside the paper's numbers, then the
//! distribution of total plan time and iterations per scenario and over all of them (for suites
//! of worlds such as `benchmarks/worlds/`: `--scenarios` also takes directories).

use crate::args::BenchArgs;
use hoverplan::plan::{plan, plan_json, PlanStatus};
use hoverplan::scenario::{builtin, Scenario};
use indicatif::ProgressStyle;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use tracing_indicatif::span_ext::IndicatifSpanExt;

/// Table II (Core 2 Duo 2.8 GHz, Python + IPOPT + PQP, 10 successful runs each): PRM
/// construction s, solver iterations, solver CPU s, CPU-to-flight-time ratio.
fn paper_row(name: &str) -> Option<[f64; 4]> {
    match name {
        "simple" => Some([5.49, 9.2, 25.93, 0.48]),
        "maze" => Some([22.89, 10.8, 62.52, 0.72]),
        "twostorey" => Some([25.26, 13.1, 86.97, 0.86]),
        "cave" => Some([9.46, 8.0, 27.37, 0.59]),
        _ => None,
    }
}

/// Seeds one `bench` or `fly --seeds` run takes at most: its results are kept for the summary
/// (about 50 kB a plan in bench's --out), and a million plans take days on one machine.
pub(crate) const MAX_SEEDS: u64 = 1_000_000;

pub(crate) fn parse_seeds(s: &str) -> anyhow::Result<Vec<u64>> {
    let bad = || anyhow::anyhow!("--seeds {s:?}: expected a seed or an inclusive range A..B, e.g. 1..10");
    match s.split_once("..") {
        Some((a, b)) => {
            let (a, b): (u64, u64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
            if a > b {
                return Err(bad());
            }
            if b - a >= MAX_SEEDS {
                anyhow::bail!(
                    "--seeds {s}: {} seeds, more than the {MAX_SEEDS} one run takes; split the range over several runs",
                    (b - a) as u128 + 1
                );
            }
            Ok((a..=b).collect())
        }
        None => Ok(vec![s.trim().parse().map_err(|_| bad())?]),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The value at the nearest rank `⌈q·n⌉` of `v` (q = 0.95: p95; for 5 runs that is the max).
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// `--scenarios` entries with each directory replaced by its `*.toml` files, sorted by name
/// (non-recursive: a suite's meshes may sit in subfolders).
fn expand_scenarios(entries: &[String]) -> anyhow::Result<Vec<String>> {
    let mut out = Vec::new();
    for e in entries {
        let dir = Path::new(e);
        // A built-in name stays one, as `Scenario::resolve` takes it, even beside a folder of that name.
        if builtin::NAMES.contains(&e.as_str()) || !dir.is_dir() {
            out.push(e.clone());
            continue;
        }
        let read = |err: std::io::Error| anyhow::anyhow!("{}: cannot read the directory: {err}", dir.display());
        let mut files: Vec<PathBuf> = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(read)? {
            let path = entry.map_err(read)?.path();
            if path.extension().is_some_and(|x| x == "toml") && path.is_file() {
                files.push(path);
            }
        }
        if files.is_empty() {
            anyhow::bail!("{}: no *.toml scenario files in this directory", dir.display());
        }
        files.sort();
        for f in files {
            out.push(f.to_str().ok_or_else(|| anyhow::anyhow!("{}: not a UTF-8 path", f.display()))?.to_string());
        }
    }
    Ok(out)
}

/// The spread of one quantity over runs, as `--out`'s `stats` gives it.
fn spread(v: &[f64]) -> serde_json::Value {
    json!({ "median": median(v.to_vec()), "p95": quantile(v, 0.95), "max": quantile(v, 1.0) })
}

/// What the per-world table and `--out`'s `stats` report of a set of runs.
#[derive(Default)]
struct Spread {
    total: Vec<f64>,
    iterations: Vec<f64>,
    attempts: Vec<f64>,
    verified: usize,
    last_resort: usize,
}

impl Spread {
    fn add(&mut self, other: &Spread) {
        self.total.extend(&other.total);
        self.iterations.extend(&other.iterations);
        self.attempts.extend(&other.attempts);
        self.verified += other.verified;
        self.last_resort += other.last_resort;
    }

    fn row(&self, name: &str, width: usize) -> String {
        let verified = format!("{}/{}", self.verified, self.total.len());
        format!(
            "{name:<width$} | {:>8.4} {:>8.4} {:>8.4} | {:>6.1} {:>6.0} {:>6.0} | {:>8} | {:>4.0} | {:>11}",
            median(self.total.clone()),
            quantile(&self.total, 0.95),
            quantile(&self.total, 1.0),
            median(self.iterations.clone()),
            quantile(&self.iterations, 0.95),
            quantile(&self.iterations, 1.0),
            verified,
            quantile(&self.attempts, 1.0),
            self.last_resort,
        )
    }

    fn json(&self, name: &str) -> serde_json::Value {
        json!({
            "name": name,
            "runs": self.total.len(),
            "verified": self.verified,
            "total_s": spread(&self.total),
            "iterations": spread(&self.iterations),
            "attempts": spread(&self.attempts),
            "last_resort": self.last_resort,
        })
    }
}

pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    let entries = expand_scenarios(&args.scenarios)?;
    let names: Vec<&str> = entries.iter().map(String::as_str).collect();
    crate::paths::check_command(&names, &[], &[("--out", args.out.as_ref()), ("--ompl-log", args.ompl_log.as_ref())])?;
    let seeds = parse_seeds(&args.seeds)?;
    let mut scenarios = Vec::new();
    for name in &entries {
        let t = Instant::now();
        let mut s = Scenario::resolve(name)?;
        super::plan::apply_overrides(&mut s, &args.solver)?;
        scenarios.push((s, t.elapsed().as_secs_f64()));
    }
    // The bar is the `bench` span's (drawn by the CLI's progress layer, hidden off a terminal
    // and with -q); each plan's stages show beneath it.
    let bar = tracing::info_span!("bench");
    bar.pb_set_style(&ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} {elapsed}").expect("valid template"));
    bar.pb_set_length((scenarios.len() * seeds.len()) as u64);
    let _entered = bar.enter();
    let mut runs = Vec::new();
    let mut rows = Vec::new();
    let mut spreads: Vec<(String, Spread)> = Vec::new();
    let mut ompl: Vec<(String, Vec<super::ompl_log::OmplRun>)> = Vec::new();
    let t_all = Instant::now();
    for (s, load_s) in &scenarios {
        let mut prm = Vec::new();
        let mut iters = Vec::new();
        let mut cpu = Vec::new();
        let mut ratio = Vec::new();
        let mut ok = 0;
        let mut min_clear = f64::INFINITY;
        let mut ompl_runs = Vec::new();
        let mut sp = Spread::default();
        let solver_set = &s.settings.solver;
        for &seed in &seeds {
            bar.pb_set_message(&format!("{} seed {seed}", s.name));
            let p = super::with_threads(args.solver.threads, || plan(s, seed))?;
            prm.push(p.timings.roadmap + p.timings.query);
            // All attempts count (a fallback solve adds its iterations).
            iters.push(p.solver.attempts.iter().map(|a| a.iterations).sum::<usize>() as f64);
            cpu.push(p.timings.nlp);
            ratio.push(p.timings.total / s.settings.final_time);
            sp.total.push(p.timings.total);
            // Iterations of the runs that reached the NLP (a run without a path has none).
            if !p.solver.attempts.is_empty() {
                sp.iterations.push(*iters.last().expect("pushed above"));
            }
            sp.attempts.push(p.solver.attempts.len() as f64);
            // The last-resort attempt is the only one at `fallback_penalty` (see plan::attempts).
            let last_resort = solver_set.fallback_penalty > 0.0 && solver_set.fallback_penalty != solver_set.penalty;
            if last_resort && p.solver.attempts.iter().any(|a| a.penalty == solver_set.fallback_penalty) {
                sp.last_resort += 1;
            }
            if p.status == PlanStatus::Success {
                sp.verified += 1;
                ok += 1;
                if let Some(v) = &p.verification {
                    min_clear = min_clear.min(v.min_clearance);
                }
            }
            if args.ompl_log.is_some() {
                ompl_runs.push(super::ompl_log::OmplRun {
                    time: p.timings.total,
                    memory_mb: super::ompl_log::peak_rss_mb(),
                    solved: p.status == PlanStatus::Success,
                    length: p.verification.as_ref().map_or(f64::NAN, |v| v.flown_length),
                    clearance: p.verification.as_ref().map_or(f64::NAN, |v| v.min_clearance),
                    iterations: p.solver.attempts.iter().map(|a| a.iterations).sum(),
                });
            }
            runs.push(plan_json(s, &p, *load_s));
            bar.pb_inc(1);
        }
        ompl.push((format!("hoverplan_sqp_{}", s.name), ompl_runs));
        spreads.push((s.name.clone(), sp));
        rows.push((
            s.name.clone(),
            median(prm),
            iters.iter().sum::<f64>() / iters.len() as f64,
            median(cpu),
            median(ratio),
            ok,
            min_clear,
        ));
    }
    // Names longer than the built-ins' widen the first column (the built-ins' table is unchanged).
    let name_w = rows.iter().map(|r| r.0.len()).max().unwrap_or(0).max(10);
    crate::say!(
        "{:<name_w$} | {:>17} | {:>15} | {:>17} | {:>15} | {:>7} | {:>9}",
        "scenario",
        "PRM s (paper)",
        "iters (paper)",
        "solver s (paper)",
        "ratio (paper)",
        "success",
        "min clr m"
    );
    for (name, prm, it, cpu, ratio, ok, clr) in &rows {
        let p = paper_row(name)
            .map(|r| r.map(|v| format!("{v}")))
            .unwrap_or_else(|| ["-".into(), "-".into(), "-".into(), "-".into()]);
        crate::say!(
            "{:<name_w$} | {:>8.4} ({:>6}) | {:>6.1} ({:>6}) | {:>8.3} ({:>6}) | {:>6.4} ({:>6}) | {:>3}/{:<3} | {:>9.3}",
            name,
            prm,
            p[0],
            it,
            p[1],
            cpu,
            p[2],
            ratio,
            p[3],
            ok,
            seeds.len(),
            clr
        );
    }
    crate::say!(
        "(ours: medians over seeds; iterations the mean, summed over fallback attempts; solver s includes all \
         attempts; ratio = total plan time / tf; min clr = smallest flown clearance of the verified runs; \
         paper: Table II)"
    );
    let mut overall = Spread::default();
    for (_, sp) in &spreads {
        overall.add(sp);
    }
    let width = spreads.iter().map(|(n, _)| n.len()).chain(["overall".len()]).max().unwrap_or(0);
    crate::say!("");
    crate::say!(
        "{:<width$} | {:>26} | {:>20} | {:>8} | {:>4} | {:>11}",
        "scenario",
        "total s: median p95 max",
        "iters: median p95 max",
        "verified",
        "att.",
        "last resort"
    );
    for (name, sp) in &spreads {
        crate::say!("{}", sp.row(name, width));
    }
    crate::say!("{}", overall.row("overall", width));
    crate::say!(
        "(total = roadmap to verification, wall clock; iterations summed over attempts, of the runs that reached \
         the NLP; p95 the nearest rank; att. = most solve attempts in one run; last resort = runs that reached \
         the fallback-penalty attempt)"
    );
    if let Some(path) = &args.ompl_log {
        let setup: Vec<String> = scenarios
            .iter()
            .map(|(s, _)| {
                format!(
                    "scenario {}: {} triangles, d_min {} m, N {}, tf {} s, collision {:?}, initial guess {:?}",
                    s.name,
                    s.env.stats().triangles,
                    s.settings.d_min,
                    s.settings.horizon_steps,
                    s.settings.final_time,
                    s.settings.solver.collision,
                    s.settings.solver.initial_guess
                )
            })
            .collect();
        let total = t_all.elapsed().as_secs_f64();
        hoverplan::atomic::write_atomic_with(path, |w| super::ompl_log::write(w, seeds[0], total, &setup, &ompl))
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    }
    if let Some(out) = &args.out {
        let stats = json!({
            "scenarios": spreads.iter().map(|(n, sp)| sp.json(n)).collect::<Vec<_>>(),
            "overall": overall.json("overall"),
        });
        let doc = json!({ "format": "hoverplan.bench/1", "seeds": seeds, "runs": runs, "stats": stats });
        hoverplan::atomic::write_atomic(out, serde_json::to_string_pretty(&doc)?.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}

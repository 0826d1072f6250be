//! Limits instead of panics, aborts and hangs (issue 22 §3): random values fed to each numeric
//! field of the scenario file, of the flags of `plan`, `fly`, `bench`, `roadmap` and `verify`,
//! and of plan files, through the real binary. Every run must exit 0, 1 or 2 (no panic, abort or
//! signal, no "panicked" on stderr), within 2 × its time limit + 1 s (a watchdog kills it
//! otherwise, and a kill is a failure), under a 2 GB address-space limit (`prlimit --as`, from
//! util-linux; the test is skipped with a message where it is missing).
//!
//! The default run is a few dozen cases; `cargo test --release -p hoverplan-cli --test limits --
//! --ignored` runs the large sweep (`HOVERPLAN_LIMITS_CASES`, default 2000, and
//! `HOVERPLAN_LIMITS_SEED`).

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The address-space limit every run is held to, bytes.
const AS_LIMIT: u64 = 2 << 30;
/// The time limit given to planning commands, s.
const LIMIT: f64 = 0.5;
/// `fly`'s per-replan budget, s, and its most replans (`FlyOptions::default().max_replans`).
const FLY_LIMIT: f64 = 0.05;
const FLY_REPLANS: f64 = 400.0;
/// Commands without a time limit (`roadmap` of the built-in, `verify`, `scenario check`) must
/// still return within this, s: the memory budget bounds their work.
const UNTIMED: f64 = 30.0;

/// xorshift64*: reproducible cases without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn pick<'a>(&mut self, v: &[&'a str]) -> &'a str {
        v[self.below(v.len())]
    }
}

/// A random value as text, of every kind the issue lists: random finite (any sign and scale),
/// huge, tiny, negative, zero, NaN and infinities, integers near u64::MAX and small integers.
fn value(rng: &mut Rng, toml: bool) -> String {
    match rng.below(10) {
        0 | 1 => {
            let v = 10f64.powf(rng.unit() * 24.0 - 12.0);
            format!("{}", if rng.below(3) == 0 { -v } else { v })
        }
        2 => rng.pick(&["1e300", "1.7976931348623157e308", "1e19", "1e9", "4e9", "1e7"]).into(),
        3 => rng.pick(&["1e-300", "5e-324", "1e-12", "1e-9", "1e-6"]).into(),
        4 => rng.pick(&["-1", "-0.0", "-1e300", "-5"]).into(),
        5 => rng.pick(&["0", "0.0"]).into(),
        6 if toml => rng.pick(&["nan", "inf", "-inf", "+inf"]).into(),
        6 => rng.pick(&["NaN", "nan", "inf", "-inf", "1e999", "-1e999"]).into(),
        7 => rng
            .pick(&[
                "18446744073709551615",
                "18446744073709551614",
                "9223372036854775807",
                "9223372036854775808",
                "4294967296",
            ])
            .into(),
        _ => format!("{}", rng.below(2000) as i64 - 10),
    }
}

/// The scenario file's numeric fields as `(section, key)`.
const SCENARIO_FIELDS: &[(&str, &str)] = &[
    ("", "d_min"),
    ("", "prm_nodes"),
    ("", "horizon_steps"),
    ("", "final_time"),
    ("", "seed"),
    ("", "time_limit"),
    ("", "bounds_min"),
    ("", "bounds_max"),
    ("", "start"),
    ("", "goal"),
    ("vehicle", "gravity"),
    ("vehicle", "drag"),
    ("vehicle", "mass"),
    ("vehicle", "tau_att"),
    ("vehicle", "tau_thr"),
    ("vehicle", "thrust_max"),
    ("vehicle", "tilt_max"),
    ("integrator", "max_step"),
    ("roadmap", "k_neighbors"),
    ("roadmap", "max_nodes_factor"),
    ("roadmap", "max_draws_per_node"),
    ("roadmap", "d_incr"),
    ("roadmap", "radius"),
    ("solver", "max_iterations"),
    ("solver", "tol_violation"),
    ("solver", "tol_clearance"),
    ("solver", "tol_step"),
    ("solver", "tol_objective"),
    ("solver", "tol_stationarity"),
    ("solver", "acceptable_violation"),
    ("solver", "acceptable_stationarity"),
    ("solver", "screen_margin"),
    ("solver", "regularization"),
    ("solver", "penalty"),
    ("solver", "fallback_penalty"),
];

/// `toml` with `key` of `section` ("" for the top level) set to `v` (a point's coordinate, for
/// the four points), added if missing.
fn set_toml(toml: &str, section: &str, key: &str, v: &str, rng: &mut Rng) -> String {
    let point = matches!(key, "bounds_min" | "bounds_max" | "start" | "goal");
    let mut out = Vec::new();
    let mut current = String::new();
    let mut done = false;
    let line_for = |rng: &mut Rng| {
        if point {
            let mut c = ["1.0", "1.0", "1.0"].map(String::from);
            c[rng.below(3)] = v.to_string();
            format!("{key} = [{}]", c.join(", "))
        } else {
            format!("{key} = {v}")
        }
    };
    for line in toml.lines() {
        if line.starts_with('[') {
            if current == section && !done {
                out.push(line_for(rng));
                done = true;
            }
            current = line.trim_matches(|c| c == '[' || c == ']').to_string();
        }
        if current == section && line.split('=').next().is_some_and(|k| k.trim() == key) {
            if point {
                // Keep the other coordinates: replace one.
                let inner = line.split_once('[').and_then(|(_, r)| r.split_once(']')).map(|(i, _)| i).unwrap_or("");
                let mut c: Vec<String> = inner.split(',').map(|s| s.trim().to_string()).collect();
                if c.len() == 3 {
                    c[rng.below(3)] = v.to_string();
                }
                out.push(format!("{key} = [{}]", c.join(", ")));
            } else {
                out.push(format!("{key} = {v}"));
            }
            done = true;
            continue;
        }
        out.push(line.to_string());
    }
    if !done {
        out.push(line_for(rng));
    }
    out.join("\n") + "\n"
}

/// `json` (a plan file) with one numeric field set to the raw text `v`.
fn set_plan(json: &str, rng: &mut Rng, v: &str) -> String {
    let mut doc: serde_json::Value = serde_json::from_str(json).unwrap();
    const MARK: &str = "@@value@@";
    let paths: &[&[&str]] = &[
        &["scenario", "final_time"],
        &["scenario", "horizon_steps"],
        &["scenario", "d_min"],
        &["scenario", "start", "#"],
        &["scenario", "goal", "#"],
        &["vehicle", "#key"],
        &["times", "#"],
        &["controls", "#", "#"],
        &["states", "#", "#"],
        &["seed"],
        &["roadmap", "edges", "#", "#"],
        &["roadmap", "nodes", "#", "#"],
        &["refined_path", "#", "#"],
    ];
    let path = paths[rng.below(paths.len())];
    // The JSON pointer of the field, choosing an element or key at random where the path says.
    let mut pointer = String::new();
    for step in path {
        let Some(at) = doc.pointer(&pointer) else { break };
        let next = match (*step, at) {
            ("#", serde_json::Value::Array(a)) if !a.is_empty() => rng.below(a.len()).to_string(),
            ("#key", serde_json::Value::Object(o)) if !o.is_empty() => {
                o.keys().nth(rng.below(o.len())).unwrap().clone()
            }
            (key, serde_json::Value::Object(o)) if o.contains_key(key) => key.to_string(),
            _ => break,
        };
        pointer = format!("{pointer}/{next}");
    }
    if let Some(at) = doc.pointer_mut(&pointer) {
        *at = serde_json::Value::String(MARK.into());
    }
    serde_json::to_string_pretty(&doc).unwrap().replace(&format!("\"{MARK}\""), v)
}

/// Where the runs' inputs are: SIMPLE exported, and its plan file.
struct Inputs {
    dir: tempfile::TempDir,
    toml: String,
    plan: String,
}

impl Inputs {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().to_str().unwrap().to_string();
        let o =
            Command::new(env!("CARGO_BIN_EXE_hoverplan")).args(["scenario", "export", "simple", &d]).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let toml = std::fs::read_to_string(dir.path().join("simple.toml")).unwrap();
        let plan_path = dir.path().join("plan.json");
        let o = Command::new(env!("CARGO_BIN_EXE_hoverplan"))
            .args(["plan", "simple", "--seed", "1", "--out", plan_path.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let plan = std::fs::read_to_string(&plan_path).unwrap();
        Inputs { dir, toml, plan }
    }
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

/// One run: its arguments, the file it writes first (name, text) and its wall-clock bound, s.
struct Case {
    what: String,
    args: Vec<String>,
    file: Option<(String, String)>,
    bound: f64,
}

fn strs(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Case `k` of the sweep seeded `seed`: a command, and one of its numeric inputs at random.
fn case(inp: &Inputs, rng: &mut Rng, k: usize) -> Case {
    let scen = inp.path(&format!("case{k}.toml"));
    let scen_s = scen.to_str().unwrap().to_string();
    let timed = |limit: f64| 2.0 * limit + 1.0;
    match rng.below(8) {
        // A scenario field, planned within LIMIT (or the field's own time limit).
        0..=2 => {
            let (section, key) = SCENARIO_FIELDS[rng.below(SCENARIO_FIELDS.len())];
            let v = value(rng, true);
            let toml = set_toml(&inp.toml, section, key, &v, rng);
            let own_limit = key == "time_limit";
            let mut args = strs(&["plan", &scen_s]);
            let bound = if own_limit {
                // A time limit the scenario itself sets: SIMPLE plans in well under 10 s.
                timed(v.parse::<f64>().ok().filter(|t| *t >= 0.0 && *t < 10.0).unwrap_or(10.0))
            } else {
                args.extend(strs(&["--time-limit", &LIMIT.to_string()]));
                timed(LIMIT)
            };
            if rng.below(4) == 0 && !own_limit {
                args.extend(strs(&["--objective", "min-time"]));
            }
            Case { what: format!("scenario {section}.{key} = {v}"), args, file: Some((scen_s, toml)), bound }
        }
        // A flag of `plan`.
        3 => {
            let v = value(rng, false);
            let flag = rng.pick(&["--seed", "--time-limit", "--threads", "--time-weight", "--max-memory"]);
            let mut args = strs(&["plan", "simple", flag, &v]);
            let bound = if flag == "--time-limit" {
                timed(v.parse::<f64>().ok().filter(|t| *t >= 0.0 && *t < 10.0).unwrap_or(10.0))
            } else {
                args.extend(strs(&["--time-limit", &LIMIT.to_string()]));
                if flag == "--time-weight" {
                    args.extend(strs(&["--objective", "min-time"]));
                }
                timed(LIMIT)
            };
            Case { what: format!("plan {flag} {v}"), args, file: None, bound }
        }
        // A flag of `fly`: each replan within FLY_LIMIT, at most FLY_REPLANS of them.
        4 => {
            let v = value(rng, false);
            let flag = rng.pick(&[
                "--seed",
                "--horizon",
                "--interval",
                "--execute",
                "--replan-iterations",
                "--threads",
                "--time-limit",
            ]);
            let mut args = strs(&["fly", "simple", flag, &v]);
            let limit = if flag == "--time-limit" {
                v.parse::<f64>().ok().filter(|t| *t >= 0.0 && *t < 0.05).unwrap_or(0.05)
            } else {
                args.extend(strs(&["--time-limit", &FLY_LIMIT.to_string()]));
                FLY_LIMIT
            };
            Case { what: format!("fly {flag} {v}"), args, file: None, bound: timed(FLY_REPLANS * limit) }
        }
        // `bench --seeds`: a range of 1, 2 or 3 seeds (each plan within LIMIT), or one too wide.
        5 => {
            let a = value(rng, false);
            let width = [0u64, 1, 2, 10_000_000, u64::MAX][rng.below(5)];
            let seeds = match a.parse::<u64>() {
                Ok(n) if rng.below(4) > 0 => format!("{a}..{}", n.saturating_add(width)),
                // An end that is no seed, below any start but 0, or a range too wide to run.
                _ => format!("{a}..{}", rng.pick(&["-1", "nan", "1e3", "0", "18446744073709551615"])),
            };
            let mut args = strs(&["bench", "--scenarios", "simple", "--seeds", &seeds]);
            let flag = rng.pick(&["--time-limit", "--threads"]);
            let v = if flag == "--time-limit" { LIMIT.to_string() } else { value(rng, false) };
            args.extend(strs(&[flag, &v]));
            if flag != "--time-limit" {
                args.extend(strs(&["--time-limit", &LIMIT.to_string()]));
            }
            Case { what: format!("bench --seeds {seeds} {flag} {v}"), args, file: None, bound: timed(3.0 * LIMIT) }
        }
        // A flag of `roadmap`.
        6 => {
            let v = value(rng, false);
            let flag = rng.pick(&["--seed", "--threads", "--max-memory"]);
            Case {
                what: format!("roadmap {flag} {v}"),
                args: strs(&["roadmap", "simple", flag, &v]),
                file: None,
                bound: UNTIMED,
            }
        }
        // A plan file's field, verified.
        _ => {
            let v = value(rng, false);
            let json = set_plan(&inp.plan, rng, &v);
            let path = inp.path(&format!("case{k}.json")).to_str().unwrap().to_string();
            Case {
                what: format!("verify of a plan file with a field = {v}"),
                args: strs(&["verify", &path, "--scenario", "simple"]),
                file: Some((path, json)),
                bound: UNTIMED,
            }
        }
    }
}

/// Runs one case under the address-space limit and the watchdog: `Err` with what went wrong.
fn run(case: &Case) -> Result<(), String> {
    if let Some((path, text)) = &case.file {
        std::fs::write(path, text).unwrap();
    }
    let mut child = Command::new("prlimit")
        .arg(format!("--as={AS_LIMIT}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_hoverplan"))
        .args(&case.args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("prlimit: {e}"))?;
    // Read stderr on its own thread, so that a full pipe never stalls the child.
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut s);
        s
    });
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if t0.elapsed().as_secs_f64() > case.bound {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "still running after {:.1} s (bound {:.1} s): killed",
                t0.elapsed().as_secs_f64(),
                case.bound
            ));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let stderr = reader.join().unwrap_or_default();
    let tail: String = stderr.lines().rev().take(4).collect::<Vec<_>>().join(" | ");
    match status.code() {
        Some(0..=2) if !stderr.contains("panicked") => Ok(()),
        Some(c) => Err(format!("exit {c} after {:.2} s: {tail}", t0.elapsed().as_secs_f64())),
        None => Err(format!("killed by a signal ({status}) after {:.2} s: {tail}", t0.elapsed().as_secs_f64())),
    }
}

fn have_prlimit() -> bool {
    Command::new("prlimit").arg("--version").output().is_ok_and(|o| o.status.success())
}

/// `cases` cases from `seed`; panics listing every failure.
fn sweep(seed: u64, cases: usize) {
    if !have_prlimit() {
        eprintln!("SKIPPED: prlimit (util-linux) is not installed, so the 2 GB address-space limit cannot be set");
        return;
    }
    let inp = Inputs::new();
    let mut rng = Rng(seed.max(1));
    let mut failures = Vec::new();
    for k in 0..cases {
        let c = case(&inp, &mut rng, k);
        if let Err(why) = run(&c) {
            failures.push(format!("case {k}: {}: `hoverplan {}`: {why}", c.what, c.args.join(" ")));
        }
    }
    eprintln!("{cases} cases from seed {seed}: {} failures", failures.len());
    assert!(failures.is_empty(), "{} of {cases} cases failed:\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn random_values_in_every_numeric_field_exit_0_1_or_2_in_time_and_memory() {
    sweep(22, 20);
}

/// Twenty more cases from a second seed, in a test of their own so that the two halves run side
/// by side.
#[test]
fn random_values_from_a_second_seed_exit_0_1_or_2_in_time_and_memory() {
    sweep(23, 20);
}

/// The large sweep: `HOVERPLAN_LIMITS_CASES` (default 2000) cases from `HOVERPLAN_LIMITS_SEED`.
#[test]
#[ignore = "minutes: run in release with --ignored"]
fn random_values_sweep() {
    let env = |k: &str, d: u64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    sweep(env("HOVERPLAN_LIMITS_SEED", 1), env("HOVERPLAN_LIMITS_CASES", 2000) as usize);
}

/// The values the sweep draws: every kind, and a point field keeps three coordinates.
#[test]
fn the_sweep_draws_every_kind_of_value_and_edits_the_field_it_names() {
    let mut rng = Rng(7);
    let vals: Vec<String> = (0..400).map(|_| value(&mut rng, true)).collect();
    for want in ["nan", "18446744073709551615", "0", "1e300"] {
        assert!(vals.iter().any(|v| v == want), "{want} never drawn");
    }
    let t = "d_min = 0.5\nstart = [2.0, 2.0, 1.5]\n[roadmap]\nk_neighbors = 12\n";
    let e = set_toml(t, "roadmap", "k_neighbors", "inf", &mut rng);
    assert!(e.contains("k_neighbors = inf") && !e.contains("= 12"), "{e}");
    let e = set_toml(t, "roadmap", "d_incr", "1e-12", &mut rng);
    assert!(e.contains("[roadmap]\nk_neighbors = 12\nd_incr = 1e-12") || e.ends_with("d_incr = 1e-12\n"), "{e}");
    let e = set_toml(t, "", "start", "nan", &mut rng);
    let line = e.lines().find(|l| l.starts_with("start")).unwrap();
    assert_eq!(line.matches(',').count(), 2, "{line}");
    assert!(line.contains("nan"), "{line}");
    let e = set_toml(t, "", "time_limit", "0", &mut rng);
    assert!(e.starts_with("d_min") && e.contains("time_limit = 0\n[roadmap]"), "{e}");
}

/// Under a 2 GB address-space limit the memory budget is 1 GB, not a quarter of RAM: a 30 000 s
/// flight, whose 1 ms verification rollout alone takes 2.4 GB, is refused (exit 2, naming the
/// budget) instead of aborting on a failed allocation.
#[test]
fn an_address_space_limit_lowers_the_memory_budget() {
    if !have_prlimit() {
        eprintln!("SKIPPED: prlimit (util-linux) is not installed");
        return;
    }
    let inp = Inputs::new();
    let mut rng = Rng(1);
    let mut toml = set_toml(&inp.toml, "", "final_time", "30000.0", &mut rng);
    toml = set_toml(&toml, "integrator", "max_step", "1000.0", &mut rng);
    toml = set_toml(&toml, "solver", "max_iterations", "1", &mut rng);
    let path = inp.path("long.toml");
    std::fs::write(&path, toml).unwrap();
    let o = Command::new("prlimit")
        .arg(format!("--as={AS_LIMIT}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_hoverplan"))
        .args(["plan", path.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("final_time") && err.contains("memory budget of 1.1 GB"), "{err}");
}

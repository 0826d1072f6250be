//! The `hoverplan` binary: outputs and exit codes (0 ok, 1 no plan or path, 2 bad input).

use std::process::{Command, Output};

fn hoverplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hoverplan")).args(args).output().expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exports built-in `name` into `dir` (its mesh as OBJ) and returns the scenario file's path.
fn export_builtin(name: &str, dir: &std::path::Path) -> std::path::PathBuf {
    let o = hoverplan(&["scenario", "export", name, dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    dir.join(format!("{name}.toml"))
}

/// Appends to SIMPLE's OBJ a closed 2 m box around its goal (14, 2, 1.5).
fn seal_simple_goal(obj: &mut String) {
    let base = obj.lines().filter(|l| l.starts_with("v ")).count();
    for k in 0..8 {
        let (x, y, z) = (
            if k & 1 == 0 { 13.0 } else { 15.0 },
            if k & 2 == 0 { 1.0 } else { 3.0 },
            if k & 4 == 0 { 0.5 } else { 2.5 },
        );
        obj.push_str(&format!("v {x} {y} {z}\n"));
    }
    for f in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
        let i = |k: usize| base + 1 + f[k];
        obj.push_str(&format!("f {} {} {}\nf {} {} {}\n", i(0), i(1), i(2), i(0), i(2), i(3)));
    }
}

#[test]
fn scenario_list_shows_the_four_builtins() {
    let o = hoverplan(&["scenario", "list"]);
    assert_eq!(o.status.code(), Some(0));
    let out = stdout(&o);
    for (name, tris) in [("simple", "256"), ("maze", "1240"), ("twostorey", "2308"), ("cave", "65536")] {
        let line = out.lines().find(|l| l.starts_with(name)).unwrap_or_else(|| panic!("{name} missing:\n{out}"));
        assert!(line.contains(tris), "{line}");
    }
}

#[test]
fn export_then_check_round_trips_and_bad_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = hoverplan(&["scenario", "export", "maze", d]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let toml = dir.path().join("maze.toml");
    let o = hoverplan(&["scenario", "check", toml.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("1240"), "{}", stdout(&o));

    // A start inside the wall: exit 2, naming the field and the clearance.
    let text = std::fs::read_to_string(&toml).unwrap().replace("start = [2.0, 2.0, 1.5]", "start = [4.0, 2.0, 1.5]");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let o = hoverplan(&["scenario", "check", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("start = (4, 2, 1.5)") && stderr(&o).contains("closer than d_min"), "{}", stderr(&o));

    // A missing file and a broken mesh.
    let o = hoverplan(&["scenario", "check", "does-not-exist.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("does-not-exist.toml"));
    std::fs::write(dir.path().join("maze.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let o = hoverplan(&["scenario", "check", toml.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("maze.obj") && stderr(&o).contains("line 2"), "{}", stderr(&o));
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(hoverplan(&["scenario", "frobnicate"]).status.code(), Some(2));
    assert_eq!(hoverplan(&[]).status.code(), Some(2));
}

#[test]
fn roadmap_writes_its_json_contract_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("roadmap.json");
    let o = hoverplan(&["roadmap", "simple", "--seed", "3", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["status"], "success");
    for key in ["nodes", "edges", "prepath", "refined_path"] {
        assert!(v[key].as_array().is_some_and(|a| !a.is_empty()), "{key}");
    }
    assert_eq!(v["node_count"].as_u64(), Some(v["nodes"].as_array().unwrap().len() as u64));
    for key in ["build", "query", "refine"] {
        assert!(v["timings_s"][key].as_f64().is_some_and(|t| t >= 0.0), "{key}");
    }
    assert_eq!(v["refined_path"][0], serde_json::json!([2.0, 2.0, 1.5]));

    // A goal sealed inside a closed box: exit 1, status no_path, and the file still written.
    let o = hoverplan(&["scenario", "export", "simple", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let toml = dir.path().join("simple.toml");
    let mut obj = std::fs::read_to_string(dir.path().join("simple.obj")).unwrap();
    seal_simple_goal(&mut obj);
    std::fs::write(dir.path().join("simple.obj"), obj).unwrap();
    let o = hoverplan(&["roadmap", toml.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["status"], "no_path");
    assert!(stdout(&o).contains("other side"), "{}", stdout(&o));

    assert_eq!(hoverplan(&["roadmap", "nowhere.toml"]).status.code(), Some(2));
}

#[test]
fn plan_writes_the_plan_json_contract_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let (out, csv) = (dir.path().join("plan.json"), dir.path().join("traj.csv"));
    let o =
        hoverplan(&["plan", "simple", "--seed", "1", "--out", out.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("simple seed 1: success"), "{}", stdout(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["format"], "hoverplan.plan/1");
    assert_eq!(v["status"], "success");
    assert_eq!(v["seed"], 1);
    for k in ["name", "mesh", "d_min", "start", "goal", "final_time", "horizon_steps"] {
        assert!(!v["scenario"][k].is_null(), "scenario.{k}");
    }
    for k in ["load", "roadmap", "query", "refine", "nlp", "verify", "total"] {
        assert!(v["timings_s"][k].as_f64().is_some(), "timings_s.{k}");
    }
    for k in ["name", "iterations", "objective", "max_violation"] {
        assert!(!v["solver"][k].is_null(), "solver.{k}");
    }
    let n = v["scenario"]["horizon_steps"].as_u64().unwrap() as usize;
    assert_eq!(v["times"].as_array().unwrap().len(), n + 1);
    assert_eq!(v["controls"].as_array().unwrap().len(), n);
    assert_eq!(v["states"].as_array().unwrap().len(), n + 1);
    assert_eq!(v["states"][0].as_array().unwrap().len(), 10);
    assert!(v["min_clearance"]["flown"].as_f64().unwrap() >= 0.5);
    assert!(v["min_clearance"]["knot_chords"].as_f64().is_some());
    assert!(!v["prepath"].as_array().unwrap().is_empty() && !v["refined_path"].as_array().unwrap().is_empty());
    // 10 ms rows over 40 s, plus the header and the final row.
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().next().unwrap(), "t,x,y,z,vx,vy,vz,theta,phi,psi,T,u_theta,u_phi,u_T");
    assert_eq!(text.lines().count(), 1 + 4000 + 1);
}

#[test]
fn plan_bad_input_exits_2() {
    if !cfg!(feature = "ipopt") {
        // A build without the backend says so and names the feature.
        let o = hoverplan(&["plan", "simple", "--solver", "ipopt"]);
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains("--features ipopt"), "{}", stderr(&o));
    }
    assert_eq!(hoverplan(&["plan", "no-such.toml"]).status.code(), Some(2));
    assert_eq!(hoverplan(&["bench", "--seeds", "5..1"]).status.code(), Some(2));
}

#[cfg(feature = "ipopt")]
#[test]
fn plan_with_ipopt_writes_its_name_and_a_verified_plan() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan.json");
    let o = hoverplan(&[
        "plan",
        "simple",
        "--seed",
        "1",
        "--solver",
        "ipopt",
        "--collision",
        "paper",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["solver"]["name"], "ipopt");
    assert_eq!(v["status"], "success");
    let o = hoverplan(&["verify", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn verify_passes_a_plan_and_catches_tampering() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan.json");
    let o = hoverplan(&["plan", "simple", "--seed", "2", "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let o = hoverplan(&["verify", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("safe"));

    // One command rolled hard toward the wall at y = 0, its states left as they were: the file
    // is inconsistent (exit 2); with the states the new commands fly: unsafe, with the time of
    // the violation.
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    v["controls"][1][1] = serde_json::json!(-0.3);
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    let o = hoverplan(&["verify", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(stderr(&o).contains("plan file inconsistent: states[2]"), "{}", stderr(&o));
    let s = hoverplan::scenario::Scenario::resolve("simple").unwrap();
    let controls: Vec<hoverplan::model::Control> = serde_json::from_value(v["controls"].clone()).unwrap();
    let n = controls.len();
    let y0 = hoverplan::model::hover_state(&s.settings.vehicle, s.settings.start, 0.0);
    let dense = hoverplan::verify::dense_rollout(&s.settings.vehicle, &y0, &controls, s.settings.final_time / n as f64);
    let steps = (dense.len() - 1) / n;
    v["states"] = serde_json::json!((0..=n).map(|k| dense[k * steps]).collect::<Vec<_>>());
    std::fs::write(&bad, v.to_string()).unwrap();
    let o = hoverplan(&["verify", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let line = stdout(&o).lines().find(|l| l.contains("clearance")).unwrap().to_string();
    assert!(line.contains("FAIL") && line.contains("at t = "), "{line}");

    // Truncated, wrong format tag, missing controls: exit 2 naming the problem.
    let text = std::fs::read_to_string(&out).unwrap();
    let cases = [
        ("trunc.json", text[..text.len() / 2].to_string(), "not a valid plan.json"),
        ("tag.json", text.replace("hoverplan.plan/1", "something/9"), "format"),
        (
            "nan.json",
            {
                let mut w = v.clone();
                w["controls"][0][0] = serde_json::json!("x");
                w.to_string()
            },
            "not a valid plan.json",
        ),
    ];
    for (name, body, want) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        let o = hoverplan(&["verify", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        assert!(stderr(&o).contains(want) && stderr(&o).contains(name), "{name}: {}", stderr(&o));
    }
}

#[test]
fn plan_reports_each_bad_input_class_and_an_unreachable_goal() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_eq!(hoverplan(&["scenario", "export", "simple", d.to_str().unwrap()]).status.code(), Some(0));
    let toml = std::fs::read_to_string(d.join("simple.toml")).unwrap();
    let write = |name: &str, text: String| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    // (file, expected stderr fragments)
    let cases = [
        (write("key.toml", toml.replace("seed = 0", "seed = 0\nsped = 1")), vec!["key.toml", "sped"]),
        (
            write("start.toml", toml.replace("start = [2.0, 2.0, 1.5]", "start = [2.0, 0.2, 1.5]")),
            vec!["start", "closer than d_min"],
        ),
        (write("mesh.toml", toml.replace("mesh = \"simple.obj\"", "mesh = \"absent.ply\"")), vec!["absent.ply"]),
        (write("nan.toml", toml.replace("final_time = 40.0", "final_time = nan")), vec!["final_time", "NaN"]),
    ];
    for (path, want) in cases {
        let o = hoverplan(&["plan", &path, "-q"]);
        assert_eq!(o.status.code(), Some(2), "{path}: {}", stdout(&o));
        for w in want {
            assert!(stderr(&o).contains(w), "{path}: expected {w:?} in {}", stderr(&o));
        }
    }
    // A goal sealed in a closed box: no path, exit 1, and plan.json says so.
    let mut obj = std::fs::read_to_string(d.join("simple.obj")).unwrap();
    seal_simple_goal(&mut obj);
    std::fs::write(d.join("sealed.obj"), obj).unwrap();
    let sealed = write("sealed.toml", toml.replace("mesh = \"simple.obj\"", "mesh = \"sealed.obj\""));
    let out = d.join("plan.json");
    let o = hoverplan(&["plan", &sealed, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["status"], "no_path");
    assert!(v["message"].as_str().unwrap().contains("other side"), "{}", v["message"]);
}

#[test]
fn plot_writes_a_png_and_rejects_a_bad_plan() {
    let dir = tempfile::tempdir().unwrap();
    let (plan, png) = (dir.path().join("plan.json"), dir.path().join("plan.png"));
    assert_eq!(
        hoverplan(&["plan", "simple", "--seed", "1", "--out", plan.to_str().unwrap(), "-q"]).status.code(),
        Some(0)
    );
    let o = hoverplan(&["plot", plan.to_str().unwrap(), "--out", png.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 50_000, "{} bytes", bytes.len());
    // A plan file that is not one: exit 2, and no PNG (not even a partial one) is left behind.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"format\": \"hoverplan.plan/1\"}").unwrap();
    let out2 = dir.path().join("never.png");
    let o = hoverplan(&["plot", bad.to_str().unwrap(), "--out", out2.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out2.exists());
    assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().contains(".tmp")));
}

/// Checks a log against the EBNF of OMPL's benchmark log format ("The benchmark logfile format"
/// in OMPL's benchmarking documentation); returns the planners and their run counts.
fn parse_ompl_log(text: &str) -> Result<Vec<(String, usize)>, String> {
    let mut lines = text.lines().peekable();
    let mut next = |what: &str| lines.next().ok_or_else(|| format!("missing {what}"));
    let int_prefix = |line: &str, suffix: &str| -> Result<usize, String> {
        line.strip_suffix(suffix).and_then(|n| n.parse().ok()).ok_or_else(|| format!("{line:?} is not `<int>{suffix}`"))
    };
    let float_prefix = |line: &str, suffix: &str| -> Result<f64, String> {
        line.strip_suffix(suffix)
            .and_then(|n| n.parse().ok())
            .ok_or_else(|| format!("{line:?} is not `<float>{suffix}`"))
    };
    let mut line = next("version or experiment")?;
    if line.contains(" version ") {
        line = next("experiment")?;
    }
    if !line.starts_with("Experiment ") {
        return Err(format!("{line:?} is not `Experiment <name>`"));
    }
    let host = next("hostname")?;
    if !host.starts_with("Running on ") || host["Running on ".len()..].contains(char::is_whitespace) {
        return Err(format!("bad hostname line {host:?}"));
    }
    let date = next("date")?;
    if !date.starts_with("Starting at ") || date["Starting at ".len()..].contains(char::is_whitespace) {
        return Err(format!("bad date line {date:?}"));
    }
    if next("setup")? != "<<<|" {
        return Err("setup must open with <<<|".into());
    }
    while next("setup body")? != "|>>>" {}
    let mut line = next("seed")?;
    if line == "<<<|" {
        while next("cpuinfo body")? != "|>>>" {}
        line = next("seed")?;
    }
    int_prefix(line, " is the random seed")?;
    float_prefix(next("time limit")?, " seconds per run")?;
    float_prefix(next("memory limit")?, " MB per run")?;
    let mut line = next("run count or total time")?;
    if line.ends_with(" runs per planner") {
        int_prefix(line, " runs per planner")?;
        line = next("total time")?;
    }
    float_prefix(line, " seconds spent to collect the data")?;
    let planners = int_prefix(next("planner count")?, " planners")?;
    let mut out = Vec::new();
    for _ in 0..planners {
        let name = next("planner name")?.to_string();
        for _ in 0..int_prefix(next("common properties")?, " common properties")? {
            if !next("planner property")?.contains(" = ") {
                return Err("a planner property is `name = value`".into());
            }
        }
        let k = int_prefix(next("run property count")?, " properties for each run")?;
        for _ in 0..k {
            let p = next("run property")?;
            let ty = p.rsplit(' ').next().unwrap_or("");
            if !["BOOLEAN", "INTEGER", "REAL"].contains(&ty) || !p.contains(' ') {
                return Err(format!("{p:?} is not `<name> BOOLEAN|INTEGER|REAL`"));
            }
        }
        let runs = int_prefix(next("run count")?, " runs")?;
        for _ in 0..runs {
            let m = next("run measurement")?;
            let fields: Vec<&str> = m.split("; ").collect();
            // k fields each followed by "; ": the split leaves one empty tail.
            if fields.len() != k + 1 || !fields[k].is_empty() {
                return Err(format!("{m:?} does not hold {k} `data; ` fields"));
            }
            for f in &fields[..k] {
                if !(f.is_empty() || *f == "inf" || *f == "nan" || f.parse::<f64>().is_ok()) {
                    return Err(format!("{f:?} is not a number, inf, nan or empty"));
                }
            }
        }
        if next("planner end")? != "." {
            return Err("a planner's data ends with `.`".into());
        }
        out.push((name, runs));
    }
    if lines.next().is_some() {
        return Err("text after the last planner".into());
    }
    Ok(out)
}

#[test]
fn bench_writes_an_ompl_log_that_follows_the_grammar() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bench.log");
    let json = dir.path().join("bench.json");
    let o = hoverplan(&[
        "bench",
        "--scenarios",
        "simple",
        "--seeds",
        "1..2",
        "--ompl-log",
        log.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("simple") && stdout(&o).contains("2/2"), "{}", stdout(&o));
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(parse_ompl_log(&text), Ok(vec![("hoverplan_sqp_simple".to_string(), 2)]), "{text}");
    // The checker is not a rubber stamp.
    assert!(parse_ompl_log(&text.replace("solver iterations INTEGER", "solver iterations INT")).is_err());
    assert!(parse_ompl_log(&text.replacen("; \n", ";\n", 1)).is_err());
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["runs"].as_array().unwrap().len(), 2);
}

#[test]
fn view_writes_one_page_and_rejects_a_bad_plan() {
    let dir = tempfile::tempdir().unwrap();
    let (plan, page) = (dir.path().join("plan.json"), dir.path().join("view.html"));
    assert_eq!(
        hoverplan(&["plan", "simple", "--seed", "1", "--out", plan.to_str().unwrap(), "-q"]).status.code(),
        Some(0)
    );
    let o = hoverplan(&["view", plan.to_str().unwrap(), "--out", page.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("<script type=\"importmap\">") && html.contains("\"unchecked_edges\":["));
    // A roadmap edge naming a node that does not exist: exit 2 naming the key, no page written.
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let n = doc["roadmap"]["nodes"].as_array().unwrap().len();
    doc["roadmap"]["edges"][0] = serde_json::json!([0, n]);
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, doc.to_string()).unwrap();
    let never = dir.path().join("never.html");
    let o = hoverplan(&["view", bad.to_str().unwrap(), "--out", never.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("roadmap.edges"), "{}", stderr(&o));
    assert!(!never.exists());
}

#[test]
fn verbosity_flags_decide_what_reaches_stderr() {
    // Off a terminal: no progress bars, no escape codes, nothing on stderr by default.
    let o = hoverplan(&["plan", "simple", "--seed", "1"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(stderr(&o), "", "stderr off a terminal must stay clean");
    // -v: one log line per stage on stderr, and the iteration table on stdout.
    let o = hoverplan(&["plan", "simple", "--seed", "1", "-v"]);
    let err = stderr(&o);
    assert!(err.contains("INFO") && err.contains("nlp solved") && err.contains("verified"), "{err}");
    assert!(!err.contains('\u{1b}'), "no colour codes when stderr is a pipe");
    assert!(stdout(&o).contains("qp it"), "{}", stdout(&o));
    // -vv: every SQP iteration.
    let o = hoverplan(&["-vv", "plan", "simple", "--seed", "1"]);
    assert!(stderr(&o).contains("sqp iteration"));
    // -q: the status line only.
    let o = hoverplan(&["plan", "simple", "--seed", "1", "-q"]);
    assert_eq!(stdout(&o).lines().count(), 1, "{}", stdout(&o));
    assert_eq!(stderr(&o), "");
    assert_eq!(hoverplan(&["plan", "simple", "-q", "-v"]).status.code(), Some(2), "-q and -v conflict");
}

#[test]
fn time_limit_gives_timeout_without_controls_and_rejects_a_bad_value() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan.json");
    let o = hoverplan(&["plan", "cave", "--seed", "1", "--time-limit", "0.01", "--out", out.to_str().unwrap()]);
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    match doc["status"].as_str().unwrap() {
        "timeout" => {
            assert_eq!(o.status.code(), Some(1));
            assert_eq!(doc["controls"].as_array().unwrap().len(), 0, "no unverified controls");
        }
        "success" => assert_eq!(o.status.code(), Some(0)),
        other => panic!("status {other}"),
    }
    // Zero is a limit like any other (answered at once: settings_that_would_exhaust_...).
    for bad in ["--time-limit=-1", "--time-limit=nan", "--time-limit=inf"] {
        let o = hoverplan(&["plan", "simple", bad]);
        assert_eq!(o.status.code(), Some(2), "--time-limit {bad}");
        assert!(stderr(&o).contains("--time-limit"), "{}", stderr(&o));
    }
}

#[test]
fn queries_csv_gives_one_json_line_per_query_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, out) = (dir.path().join("q.csv"), dir.path().join("plans.jsonl"));
    std::fs::write(&csv, "sx,sy,sz,gx,gy,gz,seed\n2,2,1.5,14,2,1.5,\n\n8,5,1.5,14,2,1.5,\n2,8,2,14,8,1,4\n").unwrap();
    let o = hoverplan(&["plan", "simple", "--queries", csv.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "one query is invalid: {}", stdout(&o));
    assert!(stdout(&o).contains("2 of 3 queries succeeded") && stdout(&o).contains("line 4"), "{}", stdout(&o));
    let lines: Vec<serde_json::Value> =
        std::fs::read_to_string(&out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let statuses: Vec<&str> = lines.iter().map(|l| l["status"].as_str().unwrap()).collect();
    assert_eq!(statuses, ["success", "invalid", "success"]);
    assert_eq!(lines[2]["seed"], 4);
    assert_eq!(lines[2]["scenario"]["start"], serde_json::json!([2.0, 8.0, 2.0]));
    assert_eq!(lines[0]["format"], "hoverplan.plan/1");
    // A bad header: exit 2 naming the line and column, and no output.
    std::fs::write(&csv, "sx,sy,sz,gx,gy\n1,2,3,4,5\n").unwrap();
    let never = dir.path().join("never.jsonl");
    let o = hoverplan(&["plan", "simple", "--queries", csv.to_str().unwrap(), "--out", never.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no column \"gz\""), "{}", stderr(&o));
    assert!(!never.exists());
    // Bad rows: each is its own "invalid" with the reason, and the batch goes on.
    std::fs::write(
        &csv,
        "sx,sy,sz,gx,gy,gz,seed\n1,2,x,4,5,6,\n1,2,3,4,5\n2,2,1.5,14,2,1.5,1e3\n2,2,1.5,14,2,1.5,-1\n2,2,1.5,14,2,1.5,\n",
    )
    .unwrap();
    let o = hoverplan(&["plan", "simple", "--queries", csv.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("1 of 5 queries succeeded"), "{}", stdout(&o));
    let lines: Vec<serde_json::Value> =
        std::fs::read_to_string(&out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let got: Vec<(&str, &str)> =
        lines.iter().map(|l| (l["status"].as_str().unwrap(), l["message"].as_str().unwrap_or(""))).collect();
    assert_eq!(got.len(), 5);
    for (k, needle) in [
        (0, "line 2: sz = \"x\""),
        (1, "line 3: 5 fields"),
        (2, "line 4: seed = \"1e3\""),
        (3, "line 5: seed = \"-1\""),
    ] {
        assert_eq!(got[k].0, "invalid", "{got:?}");
        assert!(got[k].1.contains(needle), "{k}: {got:?}");
    }
    assert_eq!(got[4].0, "success");
}

/// A batch streams: chunk after chunk, each written as it finishes, in input order, roadmaps
/// kept across chunks by seed (2,100 queries over three chunks, most of them invalid rows or
/// starts outside the box so that the test stays quick).
#[test]
fn a_long_queries_file_is_planned_chunk_by_chunk_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, out) = (dir.path().join("q.csv"), dir.path().join("plans.jsonl"));
    let mut text = String::from("sx,sy,sz,gx,gy,gz,seed\n");
    for i in 0..2100 {
        match i {
            5 | 1500 | 2099 => text.push_str(&format!("2,2,1.5,14,2,1.5,{}\n", i % 3)),
            _ if i % 2 == 0 => text.push_str(&format!("{i},x,1,1,1,1,\n")),
            _ => text.push_str(&format!("-{i},2,1.5,14,2,1.5,\n")),
        }
    }
    std::fs::write(&csv, text).unwrap();
    let o = hoverplan(&["plan", "simple", "--queries", csv.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("3 of 2100 queries succeeded") && stdout(&o).contains("more that did not succeed"),
        "{}",
        stdout(&o)
    );
    let lines: Vec<serde_json::Value> =
        std::fs::read_to_string(&out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2100);
    for (i, l) in lines.iter().enumerate() {
        let want = if matches!(i, 5 | 1500 | 2099) { "success" } else { "invalid" };
        assert_eq!(l["status"], want, "query {i}");
    }
    assert_eq!(lines[1500]["seed"], 0);
    assert_eq!(lines[2099]["seed"], 2);
}

#[test]
fn fly_reaches_the_goal_and_its_flight_verifies() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("flight.json");
    // A fixed budget no replan reaches: the adaptive default follows the clock, so a loaded test
    // machine would fly another flight (its rule is unit-tested in the library).
    let o = hoverplan(&["fly", "simple", "--seed", "1", "--time-limit", "60", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(doc["status"], "success");
    let replans = doc["replans"].as_array().unwrap();
    assert!(replans.len() >= 2, "a receding-horizon flight replans");
    for r in replans {
        assert!(r["t"].as_f64().is_some() && r["solve_s"].as_f64().unwrap() > 0.0 && r["status"].is_string());
        assert!(r["resumed"].is_boolean());
    }
    let n = doc["scenario"]["horizon_steps"].as_u64().unwrap() as usize;
    assert_eq!(doc["controls"].as_array().unwrap().len(), n);
    assert_eq!(doc["states"].as_array().unwrap().len(), n + 1);
    // The flown trajectory is a plan file the independent verifier accepts.
    let o = hoverplan(&["verify", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert_eq!(hoverplan(&["fly", "simple", "--execute", "0"]).status.code(), Some(2));
    // Several seeds: one summary line over every flight's replans.
    let o = hoverplan(&["fly", "simple", "--seeds", "1..2", "--replan-iterations", "3"]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(stdout(&o).contains("simple seed 1:") && stdout(&o).contains("simple seed 2:"), "{}", stdout(&o));
    assert!(stdout(&o).contains("2 flights: 2/2 reached and verified"), "{}", stdout(&o));
    let o = hoverplan(&["fly", "simple", "--seeds", "1..2", "--out", "x.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--seeds"), "{}", stderr(&o));
    let o = hoverplan(&["fly", "simple", "--replan-iterations", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--replan-iterations 0"), "{}", stderr(&o));
}

/// A binary STL whose header counts fewer triangles than its body holds was read up to the
/// count, and `plan` called a path through the dropped walls safe: now the mesh is refused
/// (exit 2, naming the file and both numbers) by `scenario check`, `plan` and `verify` alike.
#[test]
fn a_stl_whose_count_disagrees_with_its_body_is_refused_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = hoverplan(&["scenario", "export", "maze", d, "--format", "stl"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let toml = dir.path().join("maze.toml");
    let plan = dir.path().join("plan.json");
    let o = hoverplan(&["plan", toml.to_str().unwrap(), "--seed", "1", "-q", "--out", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stl = dir.path().join("maze.stl");
    let mut bytes = std::fs::read(&stl).unwrap();
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap());
    assert_eq!(bytes.len() as u64, 84 + 50 * count as u64);
    // The header now counts only the first half: the rest of the walls would be dropped.
    bytes[80..84].copy_from_slice(&(count / 2).to_le_bytes());
    std::fs::write(&stl, &bytes).unwrap();
    let want = format!("the header counts {} triangles", count / 2);
    for args in [
        vec!["scenario", "check", toml.to_str().unwrap()],
        vec!["plan", toml.to_str().unwrap(), "--seed", "1", "-q"],
        vec!["verify", plan.to_str().unwrap(), "--scenario", toml.to_str().unwrap()],
    ] {
        let o = hoverplan(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("maze.stl") && e.contains(&want) && e.contains(&format!("({count} whole triangles)")),
            "{args:?}: {e}"
        );
    }
}

/// No output may be an input or another output (exit 2, naming both, nothing written); `-` is
/// standard output and then carries the file alone; a link stays a link, a mode stays.
#[test]
fn outputs_never_destroy_inputs_links_modes_or_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    export_builtin("simple", d);
    let toml = d.join("simple.toml");
    let obj = d.join("simple.obj");
    let (toml_s, obj_s) = (toml.to_str().unwrap(), obj.to_str().unwrap());
    let before = (std::fs::read(&toml).unwrap(), std::fs::read(&obj).unwrap());
    let queries = d.join("q.csv");
    std::fs::write(&queries, "sx,sy,sz,gx,gy,gz\n2,2,1.5,14,2,1.5\n").unwrap();
    let q = queries.to_str().unwrap();
    let out = d.join("p.json");
    let p = out.to_str().unwrap();
    for (args, names) in [
        (vec!["plan", toml_s, "--out", toml_s], ["--out", "the scenario file"]),
        (vec!["plan", toml_s, "--out", obj_s], ["--out", "the scenario's mesh"]),
        (vec!["plan", toml_s, "--csv", obj_s], ["--csv", "the scenario's mesh"]),
        (vec!["plan", toml_s, "--queries", q, "--out", q], ["--out", "--queries"]),
        (vec!["plan", "simple", "--out", p, "--csv", p], ["--out", "--csv"]),
        (vec!["bench", "--scenarios", toml_s, "--seeds", "1", "--out", p, "--ompl-log", p], ["--out", "--ompl-log"]),
        (vec!["roadmap", toml_s, "--out", obj_s], ["--out", "the scenario's mesh"]),
        (vec!["fly", toml_s, "--out", toml_s], ["--out", "the scenario file"]),
        (vec!["scenario", "export", toml_s, d.to_str().unwrap()], ["the exported mesh", "the scenario's mesh"]),
    ] {
        let o = hoverplan(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(names.iter().all(|n| e.contains(n)), "{args:?}: {e}");
    }
    assert_eq!((std::fs::read(&toml).unwrap(), std::fs::read(&obj).unwrap()), before, "an input changed");
    assert!(!out.exists());

    // `-`: the plan on standard output, parseable whole; the report on standard error.
    let o = hoverplan(&["plan", "simple", "--seed", "1", "--out", "-"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is the plan alone");
    assert_eq!(doc["format"], "hoverplan.plan/1");
    assert!(stderr(&o).contains("simple seed 1: success"), "{}", stderr(&o));

    // A device is written into (and a full one is an error), never replaced by a file.
    let o = hoverplan(&["plan", "simple", "--seed", "1", "-q", "--out", "/dev/null"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    if std::path::Path::new("/dev/full").exists() {
        let o = hoverplan(&["plan", "simple", "--seed", "1", "-q", "--out", "/dev/full"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("/dev/full"), "{}", stderr(&o));
        assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
    }

    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // Through a link: the file it points to is replaced, the link stays; the mode stays.
        let real = d.join("real.json");
        std::fs::write(&real, "old").unwrap();
        std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o600)).unwrap();
        let link = d.join("link.json");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let o = hoverplan(&["plan", "simple", "--seed", "1", "-q", "--out", link.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert!(std::fs::read_to_string(&real).unwrap().contains("hoverplan.plan/1"));
        assert_eq!(std::fs::metadata(&real).unwrap().permissions().mode() & 0o777, 0o600);
    }
    let names: Vec<String> =
        std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

/// A plan file names its mesh relative to where it is written, and `verify` resolves it from
/// there, run from any directory.
#[test]
fn verify_finds_the_plans_mesh_from_any_directory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let worlds = d.join("worlds");
    export_builtin("maze", &worlds);
    std::fs::create_dir_all(d.join("out")).unwrap();
    let plan = d.join("out/plan.json");
    let o = hoverplan(&["plan", worlds.join("maze.toml").to_str().unwrap(), "-q", "--out", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(doc["scenario"]["mesh"], "../worlds/maze.obj");
    let elsewhere = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_hoverplan"))
        .args(["verify", plan.to_str().unwrap()])
        .current_dir(elsewhere.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("safe"), "{}", stdout(&o));
}

/// `verify` judges by the scenario and the controls, never by the plan file's own numbers:
/// each tampering of issue 22 is refused as "plan file inconsistent" (exit 2), saying what.
#[test]
fn verify_catches_every_tampering_of_states_times_and_settings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    export_builtin("maze", d);
    let plan = d.join("plan.json");
    let toml = d.join("maze.toml");
    let o = hoverplan(&["plan", toml.to_str().unwrap(), "--seed", "1", "-q", "--out", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&plan).unwrap();
    let good: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(good["scenario"]["file"], "maze.toml");
    let o = hoverplan(&["verify", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    type Tamper = fn(&mut serde_json::Value);
    let cases: [(&str, Tamper, &str); 8] = [
        ("moved.json", |v| v["states"][5][0] = (v["states"][5][0].as_f64().unwrap() + 0.05).into(), "states[5].x"),
        ("nine.json", |v| drop(v["states"][3].as_array_mut().unwrap().pop()), "state row 3 has 9 values"),
        ("removed.json", |v| drop(v["states"].as_array_mut().unwrap().pop()), "state rows for"),
        (
            "order.json",
            |v| {
                let t = v["times"].as_array_mut().unwrap();
                t.swap(2, 3);
            },
            "times[2]",
        ),
        ("dmin.json", |v| v["scenario"]["d_min"] = 0.01.into(), "scenario.d_min = 0.01"),
        ("tilt.json", |v| v["vehicle"]["tilt_max"] = 3.0.into(), "vehicle.tilt_max = 3.0"),
        ("nostates.json", |v| drop(v.as_object_mut().unwrap().remove("states")), "it has no states"),
        ("noscenario.json", |v| drop(v["scenario"].as_object_mut().unwrap().remove("file")), "names no scenario"),
    ];
    for (name, tamper, want) in cases {
        let mut v = good.clone();
        tamper(&mut v);
        let p = d.join(name);
        std::fs::write(&p, v.to_string()).unwrap();
        let o = hoverplan(&["verify", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}{}", stdout(&o), stderr(&o));
        assert!(stderr(&o).contains(want) && stderr(&o).contains(name), "{name}: {}", stderr(&o));
    }
}

/// Values that used to abort, allocate without end or crawl are refused up front (exit 2),
/// saying which limit: a seed range past a million, more threads than 4 a core, a generated
/// world past 50 million triangles.
#[test]
fn runaway_counts_are_refused_with_their_limit() {
    for (args, want) in [
        (vec!["bench", "--seeds", "0..18446744073709551615"], "more than the 1000000 one run takes"),
        (vec!["bench", "--seeds", "1..100000000000"], "split the range"),
        (vec!["fly", "simple", "--seeds", "0..18446744073709551615"], "more than the 1000000"),
        (vec!["plan", "simple", "--threads", "1000"], "at most 4 per core"),
        (
            vec!["scenario", "generate", "--kind", "cave", "--triangles", "18446744073709551615", "/tmp/never"],
            "at most 50000000",
        ),
    ] {
        let o = hoverplan(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    assert!(!std::path::Path::new("/tmp/never").exists());
}

/// Every scenario value of issue 22 that allocated until the machine died, ran without end or
/// panicked is refused before anything is allocated (exit 2, naming the field and the limit),
/// or, for time limits, answered promptly; the same for fly's horizon and a plan file's tf.
#[test]
fn settings_that_would_exhaust_memory_or_time_are_refused_or_answered_promptly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    export_builtin("simple", d);
    let base = std::fs::read_to_string(d.join("simple.toml")).unwrap();
    let cases = [
        ("d_min = 0.5", "d_min = 1e-8", "roadmap.d_incr"),
        ("same_region_only = true", "same_region_only = true\nd_incr = 1e-12", "roadmap.d_incr"),
        ("k_neighbors = 12", "k_neighbors = 1000000000", "prm_nodes"),
        ("prm_nodes = 200", "prm_nodes = 1000000000", "prm_nodes"),
        ("horizon_steps = 10", "horizon_steps = 10000000", "horizon_steps"),
        ("final_time = 40.0", "final_time = 1e9", "horizon_steps"),
        ("max_step = 0.05", "max_step = 1e-9", "horizon_steps"),
    ];
    for (from, to, field) in cases {
        assert!(base.contains(from), "{from}");
        let p = d.join("bad.toml");
        std::fs::write(&p, base.replace(from, to)).unwrap();
        let t = std::time::Instant::now();
        let o = hoverplan(&["plan", p.to_str().unwrap(), "-q"]);
        assert_eq!(o.status.code(), Some(2), "{to}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(field) && e.contains("memory budget") && e.contains("--max-memory"), "{to}: {e}");
        assert!(t.elapsed().as_secs_f64() < 10.0, "{to}: not refused at once");
    }
    // The budget is the user's: at 1 kB even SIMPLE does not fit, and a bad size is a usage error.
    let o = hoverplan(&["--max-memory", "1K", "plan", "simple", "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("memory budget of 1 kB"), "{}", stderr(&o));
    let o = hoverplan(&["--max-memory", "lots", "plan", "simple", "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // Time limits of any non-negative size: a prompt answer, never a panic.
    for limit in ["0", "0.001", "1e19"] {
        let o = hoverplan(&["plan", "simple", "--seed", "1", "-q", "--time-limit", limit]);
        assert!(matches!(o.status.code(), Some(0 | 1)), "--time-limit {limit}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
    for args in [["--horizon", "100000"], ["--interval", "1e9"]] {
        let o = hoverplan(&["fly", "simple", "-q", args[0], args[1]]);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("memory budget"), "{args:?}: {}", stderr(&o));
    }
    let plan = d.join("plan.json");
    let o = hoverplan(&["plan", "simple", "--seed", "1", "-q", "--out", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    v["scenario"]["final_time"] = 4e9.into();
    std::fs::write(&plan, v.to_string()).unwrap();
    for cmd in ["verify", "view", "plot"] {
        let out = d.join(format!("out-{cmd}"));
        let o = hoverplan(&[cmd, plan.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let o = if cmd == "verify" { hoverplan(&[cmd, plan.to_str().unwrap()]) } else { o };
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(stderr(&o).contains("scenario.final_time") && stderr(&o).contains("memory budget"), "{}", stderr(&o));
    }
}

/// Scenario and plan files are read strictly: an array of the wrong length, a wrong type or an
/// unknown key names the field (and the line); a JSON error names the field, the line and the
/// column; a UTF-8 byte-order mark is skipped.
#[test]
fn files_are_parsed_strictly_with_the_field_and_line_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    export_builtin("simple", d);
    let base = std::fs::read_to_string(d.join("simple.toml")).unwrap();
    for (from, to, needles) in [
        ("start = [2.0, 2.0, 1.5]", "start = [2.0, 2.0, 1.5, 9.0]", vec!["start", "exactly three numbers", "line 5"]),
        ("goal = [14.0, 2.0, 1.5]", "goal = [14.0, 2.0]", vec!["goal", "exactly three numbers"]),
        ("d_min = 0.5", "d_min = \"x\"", vec!["d_min", "expected f64", "line 7"]),
        ("seed = 0", "seed = 0\nspeed = 3", vec!["unknown field `speed`"]),
    ] {
        let p = d.join("bad.toml");
        std::fs::write(&p, base.replace(from, to)).unwrap();
        let o = hoverplan(&["scenario", "check", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{to}: {}", stdout(&o));
        assert!(needles.iter().all(|n| stderr(&o).contains(n)), "{to}: {}", stderr(&o));
    }
    let bom = d.join("bom.toml");
    std::fs::write(&bom, format!("\u{feff}{base}")).unwrap();
    let o = hoverplan(&["scenario", "check", bom.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // JSON: the field's path, the line and the column.
    let plan = d.join("plan.json");
    let o = hoverplan(&["plan", "simple", "-q", "--out", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&plan).unwrap().replacen("\"d_min\": 0.5", "\"d_min\": \"far\"", 1);
    std::fs::write(&plan, &text).unwrap();
    let o = hoverplan(&["verify", plan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("scenario.d_min: invalid type") && e.contains(" line ") && e.contains("column"), "{e}");
}

/// A flight from a start at the goal is a hover held for one interval, at once: reached, and a
/// flight.json that verify accepts.
#[test]
fn a_flight_that_starts_at_its_goal_holds_its_hover() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    export_builtin("simple", d);
    let toml = d.join("simple.toml");
    let text = std::fs::read_to_string(&toml).unwrap().replace("goal = [14.0, 2.0, 1.5]", "goal = [2.0, 2.0, 1.5]");
    std::fs::write(&toml, text).unwrap();
    let flight = d.join("flight.json");
    let o = hoverplan(&["fly", toml.to_str().unwrap(), "--out", flight.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("success") && !stdout(&o).contains("NaN"), "{}", stdout(&o));
    let o = hoverplan(&["verify", flight.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
}

/// `bench --scenarios DIR` runs every `*.toml` in the directory, sorted by name, and prints the
/// per-scenario and overall spread of total time and iterations; `--out` keeps its keys and adds
/// `stats`. An empty directory, or one with a broken file, is bad input naming it.
#[test]
fn bench_runs_a_directory_of_scenarios_with_per_world_and_overall_stats() {
    let dir = tempfile::tempdir().unwrap();
    let worlds = dir.path().join("worlds");
    export_builtin("simple", &worlds);
    let a = std::fs::read_to_string(worlds.join("simple.toml")).unwrap();
    let b = a.replacen("name = \"simple\"", "name = \"b-simple\"", 1);
    assert_ne!(a, b, "the exported file names its scenario");
    std::fs::write(worlds.join("b-simple.toml"), b).unwrap();
    std::fs::write(worlds.join("notes.txt"), "not a scenario").unwrap();
    let json = dir.path().join("bench.json");
    let o = hoverplan(&[
        "bench",
        "--scenarios",
        worlds.to_str().unwrap(),
        "--seeds",
        "1..1",
        "--threads",
        "1",
        "--out",
        json.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    // Table II first, then the spread table: a row per scenario in file-name order, then overall.
    let spread = &out[out.find("total s: median p95 max").expect("the spread table's header")..];
    let row = |name: &str| spread.lines().position(|l| l.starts_with(&format!("{name} "))).expect(name);
    assert!(row("b-simple") < row("simple") && row("simple") < row("overall"), "{spread}");
    assert!(spread.lines().nth(row("overall")).unwrap().contains("2/2"), "{spread}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["format"], "hoverplan.bench/1");
    assert_eq!(v["runs"].as_array().unwrap().len(), 2);
    let names: Vec<&str> =
        v["stats"]["scenarios"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["b-simple", "simple"]);
    let overall = &v["stats"]["overall"];
    assert_eq!((overall["runs"].as_u64(), overall["verified"].as_u64()), (Some(2), Some(2)));
    for key in ["total_s", "iterations", "attempts"] {
        let s = &overall[key];
        let (m, p, x) = (s["median"].as_f64().unwrap(), s["p95"].as_f64().unwrap(), s["max"].as_f64().unwrap());
        assert!(m > 0.0 && m <= p && p <= x, "{key}: {s}");
    }
    assert_eq!(overall["last_resort"].as_u64(), Some(0));
    // A directory and a name can be mixed.
    let o = hoverplan(&["bench", "--scenarios", &format!("simple,{}", worlds.display()), "--seeds", "1", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = hoverplan(&["bench", "--scenarios", empty.to_str().unwrap(), "--seeds", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no *.toml scenario files") && stderr(&o).contains("empty"), "{}", stderr(&o));
    std::fs::write(worlds.join("c-broken.toml"), "name = \"broken\"\nmesh = \"simple.obj\"\nd_min = \"far\"\n")
        .unwrap();
    let o = hoverplan(&["bench", "--scenarios", worlds.to_str().unwrap(), "--seeds", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("c-broken.toml"), "{}", stderr(&o));
    assert!(stdout(&o).is_empty(), "nothing is planned before every file loads: {}", stdout(&o));
}

/// The kinds added for the benchmark suite generate the same bytes for the same seed, other
/// worlds for other seeds, and scenarios that load with start and goal in free space.
#[test]
fn generated_rooms_forest_and_stairs_are_deterministic_and_usable() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ["rooms", "forest", "stairs"] {
        let mut meshes = Vec::new();
        for (sub, seed) in [("a", "1"), ("b", "1"), ("c", "2")] {
            let d = dir.path().join(format!("{kind}-{sub}"));
            let o = hoverplan(&[
                "scenario",
                "generate",
                "--kind",
                kind,
                "--triangles",
                "3000",
                "--seed",
                seed,
                d.to_str().unwrap(),
            ]);
            assert_eq!(o.status.code(), Some(0), "{kind}: {}", stderr(&o));
            let toml = d.join(format!("{kind}-3000.toml"));
            let o = hoverplan(&["scenario", "check", toml.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(0), "{kind}: {}", stderr(&o));
            meshes.push(std::fs::read(d.join(format!("{kind}-3000.obj"))).unwrap());
        }
        assert_eq!(meshes[0], meshes[1], "{kind}: same seed, same world");
        assert_ne!(meshes[0], meshes[2], "{kind}: another seed, another world");
    }
}

/// `inspect` counts what a mesh holds: a closed box (12 triangles over 8 corners), then the same
/// box with a corner written twice, a triangle repeated with its corners rotated, a point
/// element and a collinear sliver; a missing file exits 2 naming it.
#[test]
fn inspect_counts_triangles_points_repeats_and_closedness() {
    let dir = tempfile::tempdir().unwrap();
    let corners = (0..8).map(|i| format!("v {} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1)).collect::<String>();
    let faces =
        "f 1 3 2\nf 2 3 4\nf 5 6 7\nf 6 8 7\nf 1 2 5\nf 2 6 5\nf 3 7 4\nf 4 7 8\nf 1 5 3\nf 3 5 7\nf 2 4 6\nf 4 8 6\n";
    let closed = dir.path().join("box.obj");
    std::fs::write(&closed, format!("{corners}{faces}")).unwrap();
    let o = hoverplan(&["inspect", closed.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let line = |out: &str, key: &str| {
        out.lines().find(|l| l.starts_with(key)).unwrap_or_else(|| panic!("no {key} in {out}")).to_string()
    };
    let out = stdout(&o);
    for (key, want) in [("triangles", "12"), ("degenerate", "0"), ("points", "0"), ("vertices", "8")] {
        assert_eq!(line(&out, key).split_whitespace().nth(1), Some(want), "{out}");
    }
    assert_eq!(line(&out, "duplicate_vertices").split_whitespace().nth(1), Some("0"), "{out}");
    assert_eq!(line(&out, "duplicate_triangles").split_whitespace().nth(1), Some("0"), "{out}");
    assert!(line(&out, "bounds").contains("(0, 0, 0) .. (1, 1, 1)"), "{out}");
    assert!(line(&out, "closed").contains("yes"), "{out}");

    // Vertex 9 repeats vertex 1's position; face 1 again, rotated, through vertex 9; the point
    // element `p 2`; a sliver 1-2-10, vertex 10 on the line through 1 and 2.
    let extra = "v 0 0 0\nv 2 0 0\nf 3 2 9\np 2\nf 1 2 10\n";
    let messy = dir.path().join("messy.obj");
    std::fs::write(&messy, format!("{corners}{faces}{extra}")).unwrap();
    let out = stdout(&hoverplan(&["inspect", messy.to_str().unwrap()]));
    let count = |key: &str| line(&out, key).split_whitespace().nth(1).unwrap().to_string();
    assert_eq!(count("triangles"), "15", "{out}");
    assert_eq!(count("degenerate"), "2", "the point and the sliver: {out}");
    assert_eq!(count("points"), "1", "{out}");
    assert_eq!(count("duplicate_vertices"), "1", "{out}");
    assert_eq!(count("duplicate_triangles"), "1", "{out}");
    assert!(line(&out, "closed").contains("no"), "{out}");

    let missing = dir.path().join("missing.obj");
    let o = hoverplan(&["inspect", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.obj"), "{}", stderr(&o));
}

/// `roadmap` keeps the scenario's `time_limit`: at 0 s on a roadmap of 200 000 nodes it stops at
/// once with status "timeout" (exit 1), in roadmap.json too.
#[test]
fn roadmap_keeps_the_scenarios_time_limit() {
    let dir = tempfile::tempdir().unwrap();
    let toml = export_builtin("simple", dir.path());
    let text = std::fs::read_to_string(&toml).unwrap();
    let text = format!("time_limit = 0\n{}", text.replace("prm_nodes = 200\n", "prm_nodes = 200000\n"));
    assert!(text.contains("prm_nodes = 200000"), "{text}");
    std::fs::write(&toml, text).unwrap();
    let out = dir.path().join("roadmap.json");
    let o = hoverplan(&["roadmap", toml.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(doc["status"], "timeout", "{doc}");
    assert!(doc["message"].as_str().unwrap().contains("time limit"), "{doc}");
}

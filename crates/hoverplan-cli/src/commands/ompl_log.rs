//! OMPL's benchmark log format (the EBNF in OMPL's "How to Benchmark Planners"), so hoverplan
//! runs load with `ompl_benchmark_statistics.py` into its SQLite database and Planner Arena.

use std::io::Write;

/// One run's measurements, in the order of [`RUN_PROPERTIES`].
pub struct OmplRun {
    pub time: f64,
    pub memory_mb: f64,
    pub solved: bool,
    pub length: f64,
    pub clearance: f64,
    pub iterations: usize,
}

/// The per-run properties, with their OMPL types.
pub const RUN_PROPERTIES: [&str; 6] = [
    "time REAL",
    "memory REAL",
    "solved BOOLEAN",
    "solution length REAL",
    "solution clearance REAL",
    "solver iterations INTEGER",
];

fn num(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        "inf".into()
    } else {
        format!("{v}")
    }
}

/// UTC date and time as `YYYY-MM-DDTHH:MM:SS` (the grammar allows no whitespace in it).
fn utc_now() -> String {
    let secs =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// Writes the log: `planners` are (name, settings lines, runs).
pub fn write(
    w: &mut dyn Write,
    seed: u64,
    total_s: f64,
    setup: &[String],
    planners: &[(String, Vec<OmplRun>)],
) -> std::io::Result<()> {
    let host = std::fs::read_to_string("/etc/hostname").ok().map(|h| h.trim().to_string()).filter(|h| !h.is_empty());
    let runs = planners.iter().map(|p| p.1.len()).max().unwrap_or(0);
    writeln!(w, "hoverplan version {}", env!("CARGO_PKG_VERSION"))?;
    writeln!(w, "Experiment hoverplan_bench")?;
    writeln!(w, "Running on {}", host.unwrap_or_else(|| "localhost".into()).replace(char::is_whitespace, "_"))?;
    writeln!(w, "Starting at {}", utc_now())?;
    writeln!(w, "<<<|")?;
    for line in setup {
        writeln!(w, "{line}")?;
    }
    writeln!(w, "|>>>")?;
    writeln!(w, "{seed} is the random seed")?;
    // hoverplan has no per-run time or memory limit yet; 0 says "none".
    writeln!(w, "0 seconds per run")?;
    writeln!(w, "0 MB per run")?;
    writeln!(w, "{runs} runs per planner")?;
    writeln!(w, "{} seconds spent to collect the data", num(total_s))?;
    writeln!(w, "{} planners", planners.len())?;
    for (name, list) in planners {
        writeln!(w, "{name}")?;
        writeln!(w, "0 common properties")?;
        writeln!(w, "{} properties for each run", RUN_PROPERTIES.len())?;
        for p in RUN_PROPERTIES {
            writeln!(w, "{p}")?;
        }
        writeln!(w, "{} runs", list.len())?;
        for r in list {
            let vals = [
                num(r.time),
                num(r.memory_mb),
                u8::from(r.solved).to_string(),
                num(r.length),
                num(r.clearance),
                r.iterations.to_string(),
            ];
            for v in vals {
                write!(w, "{v}; ")?;
            }
            writeln!(w)?;
        }
        writeln!(w, ".")?;
    }
    Ok(())
}

/// The process's peak resident memory so far, MB (Linux `VmHWM`; NaN elsewhere).
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

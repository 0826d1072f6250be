//! `hoverplan plan <scenario> --queries queries.csv --out plans.jsonl`: many start/goal queries
//! on one world (see `hoverplan::plan::Batch`).

use crate::args::{ObjectiveArg, PlanArgs};
use hoverplan::plan::{plan_json, Batch, Plan, PlanStatus, Query};
use hoverplan::scenario::Scenario;
use rayon::prelude::*;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Queries planned and written per chunk: the chunk's plans are the only ones held in memory.
const CHUNK: usize = 1024;

/// Roadmaps (one per seed) kept between chunks; older ones are rebuilt if needed again.
const KEEP_ROADMAPS: usize = 64;

/// Failed queries listed one by one in the report; the rest are counted.
const LISTED_FAILURES: usize = 20;

/// A queries CSV read a row at a time: a header naming `sx,sy,sz,gx,gy,gz` (any order) and
/// optionally `seed`. A bad header is an error naming the file and the column; a bad row is that
/// row's own error (its query is "invalid"), and reading goes on.
pub struct QueryReader<R> {
    lines: std::io::Lines<R>,
    line: usize,
    path: std::path::PathBuf,
    width: usize,
    names: Vec<String>,
    cols: [usize; 6],
    seed_col: Option<usize>,
}

impl QueryReader<std::io::BufReader<std::fs::File>> {
    /// Opens `path` and reads its header.
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let file = std::fs::File::open(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read queries file: {e}", path.display()))?;
        QueryReader::new(std::io::BufReader::new(file), path)
    }
}

impl<R: std::io::BufRead> QueryReader<R> {
    /// Reads the header from `r`; `path` names the file in errors.
    pub fn new(r: R, path: &Path) -> anyhow::Result<Self> {
        let mut lines = r.lines();
        let mut line = 0;
        let header = loop {
            line += 1;
            match lines.next() {
                None => {
                    anyhow::bail!("{}: empty queries file; expected a header sx,sy,sz,gx,gy,gz[,seed]", path.display())
                }
                Some(Err(e)) => anyhow::bail!("{}: line {line}: {e}", path.display()),
                Some(Ok(l)) if l.trim().is_empty() => continue,
                Some(Ok(l)) => break l.trim_start_matches('\u{feff}').to_string(),
            }
        };
        let names: Vec<String> = header.split(',').map(|n| n.trim().to_string()).collect();
        let col = |name: &str| names.iter().position(|n| n == name);
        let wanted = ["sx", "sy", "sz", "gx", "gy", "gz"];
        let mut cols = [0usize; 6];
        for (k, name) in wanted.iter().enumerate() {
            cols[k] = col(name).ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: line {line}: header {header:?} has no column {name:?} (expected sx,sy,sz,gx,gy,gz[,seed])",
                    path.display()
                )
            })?;
        }
        if let Some(extra) = names.iter().find(|n| !wanted.contains(&n.as_str()) && *n != "seed") {
            anyhow::bail!(
                "{}: line {line}: unknown column {extra:?} (expected sx,sy,sz,gx,gy,gz[,seed])",
                path.display()
            );
        }
        let seed_col = col("seed");
        Ok(QueryReader { lines, line, path: path.to_path_buf(), width: names.len(), names, cols, seed_col })
    }

    /// The next row: its line number and its query, or why it is not one. `None` at the end;
    /// an error reading the file (not a bad row) ends the batch.
    pub fn next_row(&mut self) -> anyhow::Result<Option<(usize, Result<Query, String>)>> {
        loop {
            self.line += 1;
            let text = match self.lines.next() {
                None => return Ok(None),
                Some(Err(e)) => anyhow::bail!("{}: line {}: {e}", self.path.display(), self.line),
                Some(Ok(t)) => t,
            };
            if text.trim().is_empty() {
                continue;
            }
            return Ok(Some((self.line, self.parse_row(&text))));
        }
    }

    fn parse_row(&self, text: &str) -> Result<Query, String> {
        let line = self.line;
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != self.width {
            return Err(format!("line {line}: {} fields, the header has {}", fields.len(), self.width));
        }
        let mut v = [0.0; 6];
        for (k, &c) in self.cols.iter().enumerate() {
            v[k] =
                fields[c].parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                    format!("line {line}: {} = {:?} is not a finite number", self.names[c], fields[c])
                })?;
        }
        let seed = match self.seed_col.map(|c| fields[c]) {
            None | Some("") => None,
            Some(s) => {
                Some(s.parse::<u64>().map_err(|_| format!("line {line}: seed = {s:?} is not a non-negative integer"))?)
            }
        };
        Ok(Query { start: [v[0], v[1], v[2]], goal: [v[3], v[4], v[5]], seed })
    }
}

pub fn run(s: &Scenario, path: &Path, args: &PlanArgs, load_s: f64) -> anyhow::Result<ExitCode> {
    let Some(out) = &args.out else {
        anyhow::bail!("--queries needs --out <plans.jsonl> for the plans");
    };
    if args.csv.is_some() || args.objective != ObjectiveArg::Effort {
        anyhow::bail!("--queries plans with the scenario's objective and writes only --out; drop --csv / --objective");
    }
    let mut reader = QueryReader::open(path)?;
    let t = Instant::now();
    let sources = crate::paths::Sources::new(&s.mesh_source, &args.scenario, out);
    let (mut total, mut ok, mut build_s) = (0usize, 0usize, 0.0);
    let mut failures: Vec<String> = Vec::new();
    // Data rows read so far, for --shard.
    let mut row_no: u64 = 0;
    super::with_threads(args.flags.threads, || {
        let mut batch = Batch::new(s, &[]);
        hoverplan::atomic::write_atomic_with(out, |w| loop {
            let mut rows = Vec::with_capacity(CHUNK);
            while rows.len() < CHUNK {
                match reader.next_row().map_err(std::io::Error::other)? {
                    Some((line, mut row)) => {
                        row_no += 1;
                        if args.shard.is_some_and(|sh| !sh.holds(row_no - 1)) {
                            continue;
                        }
                        if let (Ok(q), Some(seed)) = (&mut row, args.seed) {
                            q.seed = q.seed.or(Some(seed));
                        }
                        rows.push((line, row));
                    }
                    None => break,
                }
            }
            if rows.is_empty() {
                return Ok(());
            }
            let valid: Vec<Query> = rows.iter().filter_map(|(_, r)| r.as_ref().ok().cloned()).collect();
            batch.prepare(&valid, KEEP_ROADMAPS);
            let plans: Vec<Plan> = rows
                .par_iter()
                .map(|(_, r)| match r {
                    Ok(q) => batch.plan_one(q),
                    Err(why) => batch.invalid(args.seed, why.clone()),
                })
                .collect();
            for ((line, _), p) in rows.iter().zip(&plans) {
                total += 1;
                let mut doc = plan_json(s, p, load_s);
                sources.record(&mut doc);
                writeln!(w, "{doc}")?;
                if p.status == PlanStatus::Success {
                    ok += 1;
                } else if failures.len() < LISTED_FAILURES {
                    let status = serde_json::to_value(p.status)
                        .ok()
                        .and_then(|v| v.as_str().map(String::from))
                        .unwrap_or_default();
                    failures.push(format!(
                        "  query {total} (line {line}): {status}: {}",
                        p.message.as_deref().unwrap_or("")
                    ));
                }
            }
        })?;
        build_s = batch.build_s;
        Ok::<(), std::io::Error>(())
    })?
    .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    let wall = t.elapsed().as_secs_f64();
    let shard = args.shard.map(|sh| format!(" (shard {}/{})", sh.index, sh.count)).unwrap_or_default();
    crate::say!(
        "{}{shard}: {ok} of {total} queries succeeded; roadmap build {:.1} ms, all queries {:.3} s wall ({:.1} queries/s); wrote {}",
        s.name,
        build_s * 1e3,
        wall,
        total as f64 / wall,
        out.display()
    );
    for f in &failures {
        crate::say!("{f}");
    }
    if total - ok > failures.len() {
        crate::say!("  and {} more that did not succeed", total - ok - failures.len());
    }
    Ok(if ok == total || args.allow_failures { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

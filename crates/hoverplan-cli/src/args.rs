//! Command-line flags (clap derive; the doc comments are the help text).

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Plans dynamically feasible, collision-free quadrotor trajectories through triangle-mesh worlds.
#[derive(Debug, Parser)]
#[command(name = "hoverplan", version, about)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
    /// More output: -v logs each stage (and `plan` prints the solver's iteration log), -vv each
    /// SQP iteration, -vvv everything. `RUST_LOG` is not read; these flags decide.
    #[arg(long, short, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// Less output: no progress bars, errors only, and `plan` prints only its status line.
    #[arg(long, short, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Memory budget the settings are checked against before anything is allocated (roadmap
    /// nodes × neighbours, N × RK4 sub-steps, the verifier's rollout, …), e.g. `6G`, `512M` or
    /// bytes. Default: a quarter of the machine's RAM, or half the address-space
    /// limit (`ulimit -v`) when that is smaller.
    #[arg(long, global = true, value_name = "SIZE", value_parser = parse_size)]
    pub max_memory: Option<u64>,
}

/// `6G`, `512M`, `64K` or a number of bytes.
fn parse_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, unit) = match t.char_indices().find(|(_, c)| c.is_ascii_alphabetic()) {
        Some((i, _)) => (&t[..i], t[i..].to_ascii_uppercase()),
        None => (t, String::new()),
    };
    let scale: f64 = match unit.trim_end_matches('B') {
        "" => 1.0,
        "K" => 1024.0,
        "M" => 1024.0 * 1024.0,
        "G" => 1024.0 * 1024.0 * 1024.0,
        "T" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return Err(format!("{s:?}: expected a size such as 6G, 512M, 64K or a number of bytes")),
    };
    let v: f64 = num.trim().parse().map_err(|_| format!("{s:?}: expected a size such as 6G, 512M or 64K"))?;
    let bytes = v * scale;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("{s:?}: must be at least one byte and below 16 EB"));
    }
    Ok(bytes as u64)
}

/// hoverplan's commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Built-in scenarios and scenario files: list, export, check.
    #[command(subcommand)]
    Scenario(ScenarioCommand),
    /// Build the roadmap, query it from start to goal (densifying if needed) and refine the
    /// pre-path with Algorithm 1. Exit 0 with a path, 1 without, 2 on bad input.
    Roadmap(RoadmapArgs),
    /// Plan a trajectory: roadmap, refined path, multiple-shooting NLP, independent verification.
    /// Exit 0 when the plan is verified safe, 1 when no safe plan was found, 2 on bad input.
    Plan(PlanArgs),
    /// Run plans over scenarios and seeds and print the paper's Table II beside ours, then the
    /// median, p95 and max of total time and iterations per scenario and over all.
    Bench(BenchArgs),
    /// Check a plan.json independently: re-simulate its controls with 1 ms steps, exact clearance
    /// of the whole flown curve, bounds, end hover. Exit 0 safe, 1 unsafe, 2 bad input.
    Verify(VerifyArgs),
    /// Draw a plan.json as a PNG: position, velocity, attitude and thrust against time with the
    /// commands as steps and the bounds dashed, and top and side views over the mesh.
    Plot(PlotArgs),
    /// Fly by receding horizon: short hover-terminated plans toward sub-goals on the refined
    /// path, the first intervals flown, replanned from the state reached, until the goal hover.
    /// Exit 0 when the flown trajectory reaches the goal and verifies, 1 otherwise.
    Fly(FlyArgs),
    /// Write a plan.json as one self-contained HTML page (no network needed): the mesh, roadmap,
    /// pre-path, refined path and flown trajectory coloured by speed, with a time slider.
    View(ViewArgs),
    /// Print what a mesh file holds: triangles, points, vertices, degenerate triangles, repeated
    /// vertices and triangles, its bounding box and whether it is closed. Exit 0, 2 on a bad file.
    Inspect(InspectArgs),
}

/// `hoverplan inspect <mesh>`
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// An OBJ, STL or PLY file (read whole, as the planner reads it).
    pub mesh: PathBuf,
}

/// `hoverplan fly <scenario> [--seed S] [--out flight.json]`
#[derive(Debug, clap::Args)]
pub struct FlyArgs {
    /// A built-in name or a scenario file.
    pub scenario: String,
    /// Seed of the roadmap; defaults to the scenario's `seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Fly once per seed of an inclusive range `A..B` (or a single seed) and end with a summary
    /// over all flights' replans (instead of --seed; not with --out).
    #[arg(long)]
    pub seeds: Option<String>,
    /// Write the flown trajectory in the plan.json format, with a `replans` array (atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Intervals per short-horizon plan.
    #[arg(long, default_value_t = 6)]
    pub horizon: usize,
    /// Interval length, s.
    #[arg(long, default_value_t = 1.0)]
    pub interval: f64,
    /// Intervals flown between replans.
    #[arg(long, default_value_t = 2)]
    pub execute: usize,
    /// Wall-clock budget per replan, s, fixed. A solve cut short by it still counts if its
    /// commands verify, and the next replan resumes it when the vehicle held its hover. Default:
    /// adaptive, two SQP iterations at the flight's measured time per iteration, within 6 ms and
    /// 0.5 s.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// SQP iterations per replan (default: the scenario's `solver.max_iterations`): the
    /// deterministic counterpart of --time-limit, which then only bounds it (default 0.5 s);
    /// a cut-short solve is handled the same way.
    #[arg(long)]
    pub replan_iterations: Option<usize>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `hoverplan view <plan.json> [--out view.html] [--scenario <file-or-name>]`
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// The plan file.
    pub plan: PathBuf,
    /// The HTML file to write (atomically).
    #[arg(long, default_value = "view.html")]
    pub out: PathBuf,
    /// The scenario whose mesh to draw (default: the one named in the plan).
    #[arg(long)]
    pub scenario: Option<String>,
}

/// `hoverplan plot <plan.json> [--out plan.png] [--scenario <file-or-name>]`
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// The plan file.
    pub plan: PathBuf,
    /// The PNG to write (atomically).
    #[arg(long, default_value = "plan.png")]
    pub out: PathBuf,
    /// The scenario whose mesh to draw (default: the one named in the plan).
    #[arg(long)]
    pub scenario: Option<String>,
}

/// `hoverplan verify <plan.json> [--scenario <file-or-name>]`
#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// The plan file.
    pub plan: PathBuf,
    /// The scenario to check against (default: the built-in or mesh named in the plan).
    #[arg(long)]
    pub scenario: Option<String>,
}

/// `hoverplan bench [--scenarios NAME|FILE|DIR,...] [--seeds A..B] [--out bench.json]`
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Comma-separated built-in names, scenario files or directories (a directory stands for
    /// every `*.toml` file in it, sorted by name; e.g. `benchmarks/worlds`).
    #[arg(long, default_value = "simple,maze,twostorey,cave", value_delimiter = ',')]
    pub scenarios: Vec<String>,
    /// Seeds as an inclusive range `A..B` (or a single seed).
    #[arg(long, default_value = "1..10")]
    pub seeds: String,
    /// Write every run as JSON (atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write OMPL's benchmark log format (for ompl_benchmark_statistics.py and Planner
    /// Arena): one experiment, one "planner" per scenario (atomically).
    #[arg(long)]
    pub ompl_log: Option<PathBuf>,
    /// Solver options for every run (runs are sequential so timings stay comparable).
    #[command(flatten)]
    pub solver: SolverFlags,
}

/// `hoverplan plan <scenario> [...]`
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// A built-in name (simple, maze, twostorey, cave) or a .toml/.json scenario file.
    pub scenario: String,
    /// Seed of every random choice; defaults to the scenario's `seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write plan.json (atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write t, state and control at 10 ms resolution as CSV (atomically).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Solver, collision mode, initial guess, threads.
    #[command(flatten)]
    pub flags: SolverFlags,
    /// `effort`: the paper's J at the scenario's tf. `min-time`: the smallest tf (within 2 %)
    /// with a verified plan, found by bisection; plan.json's final_time is that tf.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::Effort)]
    pub objective: ObjectiveArg,
    /// With `--objective min-time`: trade time against effort, choosing the verified plan that
    /// minimizes tf + W · J between the fastest tf and the scenario's (W in s per unit of J; J
    /// is ~1e-4 on the built-ins). 0 (the default) is the fastest plan.
    #[arg(long, value_name = "W", default_value_t = 0.0)]
    pub time_weight: f64,
    /// Many queries on one world: a CSV with header `sx,sy,sz,gx,gy,gz` and an optional `seed`
    /// column. The environment and one roadmap per seed are built once; queries are planned in
    /// parallel and written to --out as JSON lines (one plan.json object per query, in input
    /// order). Exit 0 when every query succeeded, 1 otherwise.
    #[arg(long, value_name = "CSV")]
    pub queries: Option<PathBuf>,
    /// With --queries: plan only shard I of N (0 ≤ I < N), every N-th data row from row I
    /// (rows counted from 0 after the header, bad rows included), for job arrays; --out then
    /// holds that shard's plans in input order.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// With --queries: exit 0 once the batch ran and --out is written, whatever each query's
    /// outcome (a job array's task succeeded; the statuses are in --out).
    #[arg(long)]
    pub allow_failures: bool,
}

/// `--shard I/N`: shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// I, from 0.
    pub index: u64,
    /// N, at least 1.
    pub count: u64,
}

impl Shard {
    /// Whether data row `row` (from 0) belongs to this shard.
    pub fn holds(&self, row: u64) -> bool {
        row % self.count == self.index
    }
}

/// `I/N` with 0 ≤ I < N.
fn parse_shard(s: &str) -> Result<Shard, String> {
    let (i, n) = s.split_once('/').ok_or_else(|| format!("{s:?} is not I/N (e.g. 0/4: shard 0 of 4)"))?;
    let num = |t: &str, what: &str| {
        t.trim().parse::<u64>().map_err(|_| format!("{s:?}: {what} {t:?} is not a non-negative integer"))
    };
    let (index, count) = (num(i, "I")?, num(n, "N")?);
    if count == 0 {
        return Err(format!("{s:?}: N must be at least 1"));
    }
    if index >= count {
        return Err(format!("{s:?}: I must be below N (shards are numbered 0 to {})", count - 1));
    }
    Ok(Shard { index, count })
}

/// Options shared by `plan` and `bench`.
#[derive(Debug, clap::Args)]
pub struct SolverFlags {
    /// NLP solver (default: the scenario's `solver.backend`, sqp unless it says otherwise).
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// The SQP's QP solver (default: the scenario's `solver.qp`).
    #[arg(long, value_enum)]
    pub qp: Option<QpArg>,
    /// Collision constraints on the flown curve (sub-step chords) or, as in the paper, on knot chords.
    #[arg(long, value_enum)]
    pub collision: Option<CollisionArg>,
    /// What the collision constraint measures on a segment in contact with the mesh: the depth
    /// plus the paper's distβ toward a guide segment faded in over the first millimetre (the
    /// default, continuous across contact), the paper's distβ alone, or the depth alone.
    #[arg(long, value_enum)]
    pub contact: Option<ContactArg>,
    /// The NLP's first iterate: the paper's hover knots along the path, or commands fitted to
    /// fly the path at constant speed.
    #[arg(long, value_enum)]
    pub initial_guess: Option<GuessArg>,
    /// Worker threads (default: all cores). Plans are the same for any count.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Wall-clock budget per plan (for min-time: for the whole search), s. The planner returns
    /// by then with the best verified plan so far, or status `timeout` (exit 1).
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
}

/// What `plan` optimizes.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ObjectiveArg {
    /// Control effort J at the scenario's tf (the paper's problem).
    Effort,
    /// The smallest tf with a verified plan.
    MinTime,
}

/// NLP solvers.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum SolverArg {
    /// hoverplan's own SQP.
    Sqp,
    /// IPOPT, the paper's solver (needs a build with the `ipopt` feature).
    Ipopt,
}

/// The SQP's QP solvers.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum QpArg {
    /// Ours: an interior point over the stage structure.
    Stagewise,
    /// clarabel's general sparse interior point.
    Clarabel,
}

/// Contact measures.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ContactArg {
    /// −(depth + min(1, depth / 1 mm) · distβ): guide's pull faded in over the first millimetre
    /// of depth, continuous across contact (the default).
    GuideRamp,
    /// −distβ: the midpoint's distance to L_ref or the nearest refined-path segment (the paper's).
    Guide,
    /// −depth: how far the segment must move to stop crossing each triangle.
    Depth,
}

/// Initial guesses.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum GuessArg {
    /// Knots spread along the refined path by arc length, at hover (the paper's).
    Paper,
    /// The path at constant speed and the commands of the hover-linearized model that follow it
    /// best, ending at rest at the goal: knots and commands nearly satisfy the dynamics.
    Tracking,
    /// The tracking guess moved by a few convex QPs to the hover-linearized model's least effort
    /// clear of the mesh, along the cheaper of the shortest and a climb-averse roadmap path: the
    /// NLP starts near its optimum
    Effort,
}

/// Collision constraint placement.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum CollisionArg {
    /// Sub-step chords of the flown curve, with the deviation margin.
    Flown,
    /// Knot chords, exactly as in the paper.
    Paper,
}

/// `hoverplan roadmap <scenario> [--seed S] [--out roadmap.json]`
#[derive(Debug, clap::Args)]
pub struct RoadmapArgs {
    /// A built-in name (simple, maze, twostorey, cave) or a .toml/.json scenario file.
    pub scenario: String,
    /// Seed of the roadmap's samples; defaults to the scenario's `seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write the roadmap, pre-path and refined path as JSON (atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Check every edge while building instead of lazily along candidate paths.
    #[arg(long)]
    pub eager: bool,
    /// Worker threads (default: all cores). The result is the same for any count.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `hoverplan scenario ...`
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// List the built-in scenarios: name, triangles, sampling box, N, tf.
    List,
    /// Write a built-in scenario as `<dir>/<name>.<mesh>` and `<dir>/<name>.toml`.
    Export {
        /// A built-in scenario name (or a scenario file, to convert its mesh).
        name: String,
        /// The directory to write to (created if missing).
        dir: PathBuf,
        /// Mesh format of the exported file.
        #[arg(long, value_enum, default_value_t = MeshFormatArg::Obj)]
        format: MeshFormatArg,
    },
    /// Generate a large world for scale tests: `<dir>/<kind>-<N>.<format>` and
    /// `<dir>/<kind>-<N>.toml` with about N triangles, deterministic given the seed.
    Generate {
        /// `cave` (CAVE's tube, tessellated finer), `city` (streets between buildings), `rooms`
        /// (a floor of rooms and doors), `forest` (thin poles) or `stairs` (a stairwell).
        #[arg(long, value_enum)]
        kind: WorldKindArg,
        /// About how many triangles.
        #[arg(long)]
        triangles: usize,
        /// Seed of the world's random shapes (also the scenario's seed).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Mesh format.
        #[arg(long, value_enum, default_value_t = MeshFormatArg::Obj)]
        format: MeshFormatArg,
        /// The directory to write to (created if missing).
        dir: PathBuf,
    },
    /// Load a scenario the way the planner will and report whether it is usable (exit 0) or not
    /// (exit 2, with the reason).
    Check {
        /// A built-in name or a .toml/.json scenario file.
        scenario: String,
    },
}

/// Generated world kinds.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum WorldKindArg {
    /// A closed tube, as CAVE.
    Cave,
    /// Streets between buildings.
    City,
    /// Rooms joined by 0.9 m doors.
    Rooms,
    /// Thin poles on a clearing.
    Forest,
    /// Three storeys joined by stairwells.
    Stairs,
}

/// Mesh file formats for export.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum MeshFormatArg {
    /// Wavefront OBJ.
    Obj,
    /// Binary STL.
    Stl,
    /// Binary little-endian PLY.
    Ply,
}

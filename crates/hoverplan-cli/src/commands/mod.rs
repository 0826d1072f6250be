//! One module per command.

mod bench;
mod fly;
mod inspect;
mod ompl_log;
mod plan;
mod plot;
mod queries;
mod roadmap;
mod scenario;
mod verify;
mod view;

use crate::args::{Cli, Command};
use std::process::ExitCode;

/// How much a command prints, from the global `-v`/`-q`.
#[derive(Debug, Clone, Copy)]
pub struct Verbosity {
    /// `-q`.
    pub quiet: bool,
    /// The number of `-v`.
    pub verbose: u8,
}

/// Runs the parsed command; `Err` means bad input (exit 2).
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let v = Verbosity { quiet: cli.quiet, verbose: cli.verbose };
    match cli.command {
        Command::Scenario(c) => scenario::run(c),
        Command::Roadmap(a) => roadmap::run(a),
        Command::Plan(a) => plan::run(a, v),
        Command::Bench(a) => bench::run(a),
        Command::Verify(a) => verify::run(a),
        Command::Plot(a) => plot::run(a),
        Command::View(a) => view::run(a),
        Command::Fly(a) => fly::run(a),
        Command::Inspect(a) => inspect::run(a),
    }
}

/// Threads per core at most: more only adds scheduling (1,000 threads took a plan from 0.16 s
/// to 17.5 s on 2 cores).
const THREADS_PER_CORE: usize = 4;

/// Runs `f` on a pool of `threads` workers (all cores when `None`).
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    match threads {
        None => Ok(f()),
        Some(0) => anyhow::bail!("--threads must be at least 1"),
        Some(n) if n > THREADS_PER_CORE * cores => anyhow::bail!(
            "--threads {n}: at most {THREADS_PER_CORE} per core, {} on this machine's {cores} cores",
            THREADS_PER_CORE * cores
        ),
        Some(n) => {
            // The pool's workers carry the caller's span, so progress and logs nest under it.
            let span = tracing::Span::current();
            Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build()?.install(|| span.in_scope(f)))
        }
    }
}

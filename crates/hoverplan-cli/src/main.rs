//! `hoverplan`: the command-line front end. Thin: parse flags, run one command, map the outcome
//! to an exit code (0 success, 1 no feasible plan or path, 2 bad input or usage).

mod args;
mod commands;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match commands::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

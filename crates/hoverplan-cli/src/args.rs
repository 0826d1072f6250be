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
    /// Load a scenario the way the planner will and report whether it is usable (exit 0) or not
    /// (exit 2, with the reason).
    Check {
        /// A built-in name or a .toml/.json scenario file.
        scenario: String,
    },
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

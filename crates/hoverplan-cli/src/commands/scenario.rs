//! `hoverplan scenario list | export | check`.

use crate::args::{MeshFormatArg, ScenarioCommand, WorldKindArg};
use hoverplan::env::MeshFormat;
use hoverplan::scenario::{builtin, fmt_point, write_scenario, Scenario};
use std::process::ExitCode;

/// Triangles `scenario generate` makes at most, and about what each costs it in memory (its
/// share of the soup's vertices and its indices: 42 MB peak for a million, cave or city).
const MAX_GENERATED: usize = 50_000_000;
const BYTES_PER_GENERATED: usize = 45;

fn mesh_format(f: MeshFormatArg) -> MeshFormat {
    match f {
        MeshFormatArg::Obj => MeshFormat::Obj,
        MeshFormatArg::Stl => MeshFormat::Stl,
        MeshFormatArg::Ply => MeshFormat::Ply,
    }
}

pub fn run(cmd: ScenarioCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ScenarioCommand::List => list(),
        ScenarioCommand::Export { name, dir, format } => {
            let s = Scenario::resolve(&name)?;
            let format = mesh_format(format);
            let mesh_out = dir.join(format!("{}.{}", s.name, format.extension()));
            let toml_out = dir.join(format!("{}.toml", s.name));
            crate::paths::check_command(
                &[&name],
                &[],
                &[("the exported mesh", Some(&mesh_out)), ("the exported scenario", Some(&toml_out))],
            )?;
            let (mesh, toml) =
                s.export(&dir, format).map_err(|e| anyhow::anyhow!("cannot write to {}: {e}", dir.display()))?;
            crate::say!("wrote {} and {}", mesh.display(), toml.display());
            Ok(ExitCode::SUCCESS)
        }
        ScenarioCommand::Generate { kind, triangles, seed, format, dir } => {
            if triangles < 100 {
                anyhow::bail!("--triangles {triangles}: a generated world needs at least 100 triangles");
            }
            if triangles > MAX_GENERATED {
                anyhow::bail!(
                    "--triangles {triangles}: at most {MAX_GENERATED} (about {} GB to generate and write)",
                    MAX_GENERATED * BYTES_PER_GENERATED / 1_000_000_000
                );
            }
            let kind = match kind {
                WorldKindArg::Cave => builtin::WorldKind::Cave,
                WorldKindArg::City => builtin::WorldKind::City,
                WorldKindArg::Rooms => builtin::WorldKind::Rooms,
                WorldKindArg::Forest => builtin::WorldKind::Forest,
                WorldKindArg::Stairs => builtin::WorldKind::Stairs,
            };
            let (settings, soup) = builtin::generate_world(kind, triangles, seed);
            let name = settings.name.clone().unwrap_or_default();
            let (mesh, toml) = write_scenario(&settings, &soup, &name, &dir, mesh_format(format))
                .map_err(|e| anyhow::anyhow!("cannot write to {}: {e}", dir.display()))?;
            crate::say!("wrote {} ({} triangles) and {}", mesh.display(), soup.triangles.len(), toml.display());
            Ok(ExitCode::SUCCESS)
        }
        ScenarioCommand::Check { scenario } => {
            let t = std::time::Instant::now();
            let s = Scenario::resolve(&scenario)?;
            let load_s = t.elapsed().as_secs_f64();
            let st = s.env.stats();
            crate::say!("scenario      {}", s.name);
            crate::say!("mesh          {}", s.mesh_source.display());
            crate::say!("triangles     {} ({} degenerate: kept as segments and points)", st.triangles, st.degenerate);
            crate::say!(
                "load          {:.3} s: parse {:.3} s, BVH + topology {:.3} s",
                load_s,
                load_s - s.env.build_seconds(),
                s.env.build_seconds()
            );
            crate::say!("mesh bounds   {} .. {}", fmt_point(st.bounds_min), fmt_point(st.bounds_max));
            let set = &s.settings;
            crate::say!("sampling box  {} .. {}", fmt_point(set.bounds_min), fmt_point(set.bounds_max));
            crate::say!("start         {}  clearance {:.3} m", fmt_point(set.start), s.start_clearance());
            crate::say!("goal          {}  clearance {:.3} m", fmt_point(set.goal), s.goal_clearance());
            crate::say!(
                "d_min {} m, prm_nodes {}, N {}, tf {} s, seed {}",
                set.d_min,
                set.prm_nodes,
                set.horizon_steps,
                set.final_time,
                set.seed
            );
            crate::say!("usable");
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn list() -> anyhow::Result<ExitCode> {
    crate::say!(
        "{:<10} {:>9}  {:<36} {:>5} {:>6} {:>6} {:>6}",
        "name",
        "triangles",
        "sampling box (m)",
        "nodes",
        "N",
        "tf (s)",
        "d_min"
    );
    for name in builtin::NAMES {
        let s = Scenario::resolve(name)?;
        let set = &s.settings;
        let bx = format!("{} .. {}", fmt_point(set.bounds_min), fmt_point(set.bounds_max));
        crate::say!(
            "{:<10} {:>9}  {:<36} {:>5} {:>6} {:>6} {:>6}",
            name,
            s.env.stats().triangles,
            bx,
            set.prm_nodes,
            set.horizon_steps,
            set.final_time,
            set.d_min
        );
    }
    Ok(ExitCode::SUCCESS)
}

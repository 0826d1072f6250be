//! `hoverplan inspect <mesh>`: what a mesh file holds, read as the planner reads it.

use crate::args::InspectArgs;
use hoverplan::env::{census, load_mesh, Environment};
use hoverplan::scenario::fmt_point;
use std::process::ExitCode;

pub fn run(args: InspectArgs) -> anyhow::Result<ExitCode> {
    let soup = load_mesh(&args.mesh)?;
    let c = census(&soup);
    let env = Environment::from_owned_soup(soup, &args.mesh)?;
    let s = env.stats();
    crate::say!("mesh                 {}", args.mesh.display());
    crate::say!("triangles            {}", s.triangles);
    crate::say!("degenerate           {} (kept as the segments and points they are)", s.degenerate);
    crate::say!("points               {}", c.points);
    crate::say!("vertices             {}", s.vertices);
    crate::say!("duplicate_vertices   {}", c.duplicate_vertices);
    crate::say!("duplicate_triangles  {}", c.duplicate_triangles);
    crate::say!("bounds               {} .. {}", fmt_point(s.bounds_min), fmt_point(s.bounds_max));
    crate::say!(
        "closed               {}",
        if s.closed { "yes (every edge shared by exactly two triangles)" } else { "no" }
    );
    Ok(ExitCode::SUCCESS)
}

//! `hoverplan roadmap`: the first half of the planner, on its own.

use crate::args::RoadmapArgs;
use hoverplan::env::Vec3;
use hoverplan::plan::RoadmapSketch;
use hoverplan::roadmap::EdgeChecking;
use hoverplan::scenario::Scenario;
use serde_json::json;
use std::process::ExitCode;

fn points(p: &[Vec3]) -> Vec<[f64; 3]> {
    p.iter().map(|v| v.to_array()).collect()
}

pub fn run(args: RoadmapArgs) -> anyhow::Result<ExitCode> {
    crate::paths::check_command(&[&args.scenario], &[], &[("--out", args.out.as_ref())])?;
    let mut s = Scenario::resolve(&args.scenario)?;
    if args.eager {
        s.settings.roadmap.edges = EdgeChecking::Eager;
    }
    let seed = args.seed.unwrap_or(s.settings.seed);
    let (map, result) = super::with_threads(args.threads, || s.find_path(seed))?;
    let sketch = RoadmapSketch::of(&map);
    let mut doc = json!({
        "format": "hoverplan.roadmap/1",
        "scenario": s.name,
        "seed": seed,
        "nodes": sketch.nodes,
        "edges": sketch.edges,
        "unchecked_edges": sketch.unchecked_edges,
        "node_count": map.nodes().len(),
    });
    let code = match &result {
        Ok(r) => {
            doc["status"] = "success".into();
            doc["prepath"] = json!(points(&r.prepath.points));
            doc["refined_path"] = json!(points(&r.refined));
            doc["prepath_length"] = r.prepath.length.into();
            doc["refined_length"] = hoverplan::polyline::path_length(&r.refined).into();
            doc["densify_rounds"] = r.densify_rounds.into();
            doc["timings_s"] = json!({ "build": r.build_s, "query": r.query_s, "refine": r.refine_s });
            crate::say!(
                "{}: path found, {} nodes, pre-path {} points / {:.2} m, refined {} points / {:.2} m",
                s.name,
                map.nodes().len(),
                r.prepath.points.len(),
                r.prepath.length,
                r.refined.len(),
                hoverplan::polyline::path_length(&r.refined)
            );
            crate::say!(
                "timings: build {:.2} ms, query {:.2} ms, refine {:.2} ms{}",
                r.build_s * 1e3,
                r.query_s * 1e3,
                r.refine_s * 1e3,
                if r.densify_rounds > 0 {
                    format!(" ({} densification rounds)", r.densify_rounds)
                } else {
                    String::new()
                }
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            let timeout = matches!(e, hoverplan::roadmap::RoadmapError::Timeout { .. });
            doc["status"] = if timeout { "timeout" } else { "no_path" }.into();
            doc["message"] = e.to_string().into();
            doc["prepath"] = json!([]);
            doc["refined_path"] = json!([]);
            crate::say!("{}: {e}", s.name);
            ExitCode::from(1)
        }
    };
    if let Some(out) = &args.out {
        let text = serde_json::to_string_pretty(&doc)?;
        hoverplan::atomic::write_atomic(out, text.as_bytes())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    }
    Ok(code)
}

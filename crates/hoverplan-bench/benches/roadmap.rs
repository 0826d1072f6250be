//! Roadmap stages on the four built-in scenarios: build, query, refine, and the whole
//! build + query + refine, eager and lazy, on 1 and 2 threads.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hoverplan::env::Vec3;
use hoverplan::roadmap::{refine, EdgeChecking, Roadmap};
use hoverplan::scenario::{builtin, Scenario};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("roadmap");
    for name in builtin::NAMES {
        for edges in [EdgeChecking::Lazy, EdgeChecking::Eager] {
            let mut s = Scenario::resolve(name).unwrap();
            s.settings.roadmap.edges = edges;
            let set = s.settings.clone();
            let (start, goal) = (Vec3::from(set.start), Vec3::from(set.goal));
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let tag = format!("{name}/{edges:?}/{threads}t").to_lowercase();
                g.bench_function(BenchmarkId::new("total", &tag), |b| {
                    b.iter(|| pool.install(|| black_box(&s).find_path(1).1.unwrap().refined.len()))
                });
                if threads == 1 {
                    let bounds = (set.bounds_min, set.bounds_max);
                    g.bench_function(BenchmarkId::new("build", &tag), |b| {
                        b.iter(|| {
                            pool.install(|| {
                                Roadmap::build(&s.env, bounds, Some(start), set.d_min, set.prm_nodes, &set.roadmap, 1)
                            })
                        })
                    });
                    g.bench_function(BenchmarkId::new("build+query", &tag), |b| {
                        b.iter(|| {
                            pool.install(|| {
                                let m = Roadmap::build(
                                    &s.env,
                                    bounds,
                                    Some(start),
                                    set.d_min,
                                    set.prm_nodes,
                                    &set.roadmap,
                                    1,
                                );
                                m.query(&s.env, start, goal).map(|p| p.length).ok()
                            })
                        })
                    });
                    let pre = s.find_path(1).1.unwrap().prepath.points;
                    g.bench_function(BenchmarkId::new("refine", &tag), |b| {
                        b.iter(|| refine(&s.env, black_box(&pre), set.d_min, set.roadmap.d_incr(set.d_min)).len())
                    });
                }
            }
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(300));
    targets = bench
}
criterion_main!(benches);

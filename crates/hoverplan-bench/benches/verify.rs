//! The final verification of seed 1's plan on each built-in, whole and by its two parts: the
//! 1 ms RK4 re-simulation of the controls and the exact clearance of the flown polyline.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hoverplan::model::{hover_state, position};
use hoverplan::plan::plan;
use hoverplan::scenario::{builtin, Scenario};
use hoverplan::verify::{dense_rollout, polyline_clearance, verify};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("verify");
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        let set = &s.settings;
        let p = plan(&s, 1);
        let h = set.final_time / set.horizon_steps as f64;
        let y0 = hover_state(&set.vehicle, set.start, 0.0);
        g.bench_function(BenchmarkId::new("whole", name), |b| {
            b.iter(|| verify(&s.env, &set.vehicle, &y0, black_box(&p.controls), h, set.goal, set.d_min).0.safe)
        });
        g.bench_function(BenchmarkId::new("rollout", name), |b| {
            b.iter(|| dense_rollout(&set.vehicle, &y0, black_box(&p.controls), h).len())
        });
        let pts: Vec<_> = dense_rollout(&set.vehicle, &y0, &p.controls, h).iter().map(position).collect();
        g.bench_function(BenchmarkId::new("clearance", name), |b| {
            b.iter(|| polyline_clearance(&s.env, black_box(&pts)).0)
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);

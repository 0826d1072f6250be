//! Whole plans (roadmap through verification) on the built-in scenarios, seed 1.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hoverplan::plan::plan;
use hoverplan::scenario::{builtin, Scenario};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        g.bench_function(BenchmarkId::new("total", name), |b| b.iter(|| plan(black_box(&s), 1).status));
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);

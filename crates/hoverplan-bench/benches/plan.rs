//! Whole plans (roadmap through verification) on the built-in scenarios, seed 1.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hoverplan::plan::{plan, Problem};
use hoverplan::scenario::{builtin, Scenario};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        g.bench_function(BenchmarkId::new("total", name), |b| b.iter(|| plan(black_box(&s), 1).status));
    }
    g.finish();
    // One NLP evaluation with derivatives at the default initial guess (the fitted tracking
    // guess on seed 1's refined path), the screen at its largest: the rollouts with
    // sensitivities and every sub-step chord's clearance gather, as each SQP iteration does it
    // once (on one thread).
    let mut g = c.benchmark_group("evaluate");
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        let (_, r) = s.find_path(1);
        let (tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        g.bench_function(BenchmarkId::new("derivatives", name), |b| {
            b.iter(|| pool.install(|| tr.evaluate(black_box(&x0), true).collisions.len()))
        });
        // The same at seed 1's solved plan, where the flown chords sweep along the walls. At
        // the paper's guess (hover controls) each interval's chords barely move, which flatters
        // anything that shares work between neighbouring chords.
        let p = plan(&s, 1);
        let xs = tr.pack(&p.controls, &p.states);
        g.bench_function(BenchmarkId::new("derivatives_at_plan", name), |b| {
            b.iter(|| pool.install(|| tr.evaluate(black_box(&xs), true).collisions.len()))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);

//! Clearance queries on the four built-in scenarios: µs per query over a seeded batch of 1 m
//! segments (and their start points) inside each sampling box.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hoverplan::env::Vec3;
use hoverplan::scenario::{builtin, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const BATCH: usize = 256;

fn segments(s: &Scenario) -> Vec<(Vec3, Vec3)> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (lo, hi) = (s.settings.bounds_min, s.settings.bounds_max);
    (0..BATCH)
        .map(|_| {
            let a = Vec3::new(
                rng.random_range(lo[0]..hi[0]),
                rng.random_range(lo[1]..hi[1]),
                rng.random_range(lo[2]..hi[2]),
            );
            let d = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            (a, a + d.normalize())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("clearance");
    g.throughput(Throughput::Elements(BATCH as u64));
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        let segs = segments(&s);
        let env = &s.env;
        let d_min = s.settings.d_min;
        g.bench_with_input(BenchmarkId::new("point", name), &segs, |b, segs| {
            b.iter(|| segs.iter().map(|(a, _)| env.point_clearance(black_box(*a))).sum::<f64>())
        });
        g.bench_with_input(BenchmarkId::new("segment", name), &segs, |b, segs| {
            b.iter(|| segs.iter().map(|(a, e)| env.segment_clearance(black_box(*a), *e).distance).sum::<f64>())
        });
        g.bench_with_input(BenchmarkId::new("line_of_sight", name), &segs, |b, segs| {
            b.iter(|| segs.iter().filter(|(a, e)| env.line_of_sight(black_box(*a), *e, d_min)).count())
        });
        g.bench_with_input(BenchmarkId::new("intersects", name), &segs, |b, segs| {
            b.iter(|| segs.iter().filter(|(a, e)| env.segment_intersects(black_box(*a), *e)).count())
        });
        g.bench_with_input(BenchmarkId::new("dist_lref", name), &segs, |b, segs| {
            b.iter(|| segs.iter().map(|(a, e)| env.dist_lref(black_box(*a), *e, *a, *e).value).sum::<f64>())
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);

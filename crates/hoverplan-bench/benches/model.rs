//! One shooting interval of the built-in plans (h = 4 s, 80 RK4 sub-steps): the rollout with
//! its sub-step sensitivities (every evaluation), the adjoint sweep, and the exact curvature
//! block the SQP's Hessian takes per interval (`rk4_curvature`), against the 14 adjoint sweeps
//! a forward-difference block needed before.

use criterion::{criterion_group, criterion_main, Criterion};
use hoverplan::model::{hover_control, hover_state, rk4_adjoint, rk4_curvature, rk4_interval, VehicleParams};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let p = VehicleParams::default();
    let mut y = hover_state(&p, [1.0, 2.0, 1.5], 0.0);
    y[3] = 0.4;
    y[6] = 0.05;
    let mut u = hover_control(&p);
    u[0] = 0.08;
    u[1] = -0.03;
    let lambda = [0.3, -0.2, 0.1, 0.05, -0.04, 0.02, 0.01, -0.01, 0.0, 0.002];
    let (h, k) = (4.0, 80);
    let mut g = c.benchmark_group("interval");
    g.bench_function("rk4_interval (sensitivities)", |b| b.iter(|| rk4_interval(&p, black_box(&y), &u, h, k)));
    g.bench_function("rk4_adjoint", |b| b.iter(|| rk4_adjoint(&p, black_box(&y), &u, h, k, &lambda)));
    g.bench_function("rk4_curvature (exact block)", |b| b.iter(|| rk4_curvature(&p, black_box(&y), &u, h, k, &lambda)));
    g.bench_function("14 adjoint sweeps (the differenced block)", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for j in 0..14 {
                let mut yy = y;
                yy[j % 10] += 1e-6;
                acc += rk4_adjoint(&p, black_box(&yy), &u, h, k, &lambda).0[0];
            }
            acc
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(300));
    targets = bench
}
criterion_main!(benches);

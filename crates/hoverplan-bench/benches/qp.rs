//! Both QP backends on the same QPs recorded from SQP runs (tests/data/qp/, see docs/solver.md):
//! at N = 10 (SIMPLE), 22 (TWOSTOREY) and 100 (CAVE with 100 intervals). The stagewise
//! solver's workspace is reused across iterations, as in the SQP.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hoverplan::nlp::qp::{ClarabelQp, QpSolver, StageQp, StagewiseQp};
use std::hint::black_box;
use std::path::Path;

/// The recorded QP named `file`.
fn load(file: &str) -> StageQp {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hoverplan/tests/data/qp").join(file);
    serde_json::from_str(&std::fs::read_to_string(&path).expect("a recorded QP")).expect("a stage QP")
}

fn qp(c: &mut Criterion) {
    let mut group = c.benchmark_group("qp");
    group.sample_size(30);
    for file in ["simple-n10.json", "twostorey-n22.json", "cave-n100.json"] {
        let qp = load(file);
        let n = qp.n_stages();
        let mut stagewise = StagewiseQp::default();
        let mut clarabel = ClarabelQp::default();
        let (a, b) = (stagewise.solve(&qp).expect("solved"), clarabel.solve(&qp).expect("solved"));
        eprintln!("{file}: N = {n}, interior-point iterations: stagewise {}, clarabel {}", a.iterations, b.iterations);
        group.bench_with_input(BenchmarkId::new("stagewise", n), &qp, |b, qp| {
            b.iter(|| black_box(stagewise.solve(qp).expect("solved")))
        });
        group.bench_with_input(BenchmarkId::new("clarabel", n), &qp, |b, qp| {
            b.iter(|| black_box(clarabel.solve(qp).expect("solved")))
        });
    }
    group.finish();
}

criterion_group!(benches, qp);
criterion_main!(benches);

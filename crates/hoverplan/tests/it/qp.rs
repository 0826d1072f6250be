//! The stagewise QP solver against clarabel, the oracle: random stage-structured QPs
//! (proptest, fixed seed; PD and PSD blocks, stable and unstable dynamics, 0–80 rows a stage,
//! tight and degenerate boxes, elastic and hard defects, feasible and infeasible without
//! slacks) and QPs recorded from SQP runs of the four built-ins (tests/data/qp/). Both must
//! agree on the status, on the objective and solution within 1e-6 (relative), and on the
//! multipliers within 1e-5 where the QP is nondegenerate.

use hoverplan::nlp::qp::{
    ClarabelQp, QpSolution, QpSolver, QpStage, StageQp, StageRow, StagewiseQp, StagewiseSettings, NU, NX, NZ,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn config(cases: u32) -> Config {
    Config { cases, rng_algorithm: RngAlgorithm::ChaCha, rng_seed: RngSeed::Fixed(0x51a9_e0c7), ..Config::default() }
}

/// What a random QP is made of.
#[derive(Debug, Clone, Copy)]
struct Shape {
    n: usize,
    max_rows: usize,
    psd: bool,
    unstable: bool,
    hard: bool,
    tight: bool,
}

/// A random stage-structured QP of `shape` from `seed`. PSD blocks have rank 4 (they leave
/// the solution non-unique unless the rows and the box pin it down).
fn random_qp(seed: u64, shape: Shape) -> StageQp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let stages = (0..shape.n)
        .map(|k| {
            let nz = if k == 0 { NU } else { NZ };
            let rank = if shape.psd { 4.min(nz) } else { nz + 2 };
            let m: Vec<Vec<f64>> = (0..rank).map(|_| (0..nz).map(|_| rng.random_range(-1.0..1.0)).collect()).collect();
            let mut hess = vec![0.0; nz * nz];
            for p in 0..nz {
                for q in 0..nz {
                    hess[p * nz + q] = m.iter().map(|v| v[p] * v[q]).sum::<f64>();
                }
                if !shape.psd {
                    hess[p * nz + p] += 0.05;
                }
            }
            let hess_pattern = (0..nz * nz).map(|e| e / nz <= e % nz).collect();
            let grad = (0..nz).map(|_| rng.random_range(-1.0..1.0)).collect();
            let scale = if shape.unstable { 1.6 } else { 0.25 };
            let mut jac = vec![0.0; NX * nz];
            for r in 0..NX {
                for l in 0..nz {
                    let y = k > 0 && l < NX;
                    let v = rng.random_range(-1.0..1.0) * if y { scale / (NX as f64).sqrt() } else { 0.5 };
                    jac[r * nz + l] = v + if y && l == r { 0.9 } else { 0.0 };
                }
            }
            let defect = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
            let count = match rng.random_range(0..4) {
                0 => 0,
                1 => rng.random_range(1..=4),
                2 => rng.random_range(5..=20),
                _ => rng.random_range(0..=shape.max_rows),
            }
            .min(shape.max_rows);
            let rows = (0..count)
                .map(|_| {
                    let next = k + 1 < shape.n && rng.random_bool(0.2);
                    let mut grad: Vec<(usize, f64)> = (0..nz).map(|l| (l, rng.random_range(-1.0..1.0))).collect();
                    if next {
                        grad.extend((0..3).map(|l| (nz + l, rng.random_range(-1.0..1.0))));
                    }
                    let value = rng.random_range(-1.0..0.6);
                    StageRow { value, grad, elastic: value > 0.0 }
                })
                .collect();
            let bound = |rng: &mut ChaCha8Rng| {
                if shape.tight {
                    rng.random_range(1e-4..0.05)
                } else {
                    rng.random_range(0.1..2.0)
                }
            };
            let mut upper: Vec<f64> = (0..nz).map(|_| bound(&mut rng)).collect();
            let mut lower: Vec<f64> = (0..nz).map(|_| bound(&mut rng)).collect();
            if shape.tight {
                // Degenerate boxes: a few variables fixed (upper = −lower).
                for l in 0..nz {
                    if rng.random_bool(0.15) {
                        let v = rng.random_range(-0.01..0.01);
                        (upper[l], lower[l]) = (v, -v);
                    }
                }
            }
            QpStage { nz, hess, hess_pattern, grad, jac, defect, rows, upper, lower }
        })
        .collect();
    StageQp { stages, rho: rng.random_range(0.1..20.0), hard_defects: shape.hard, time_limit: None }
}

/// The largest violation of the KKT conditions of `sol` for `qp` (in the sparse form):
/// stationarity, primal feasibility, y_in ≥ 0 and complementarity, relative to the data.
fn kkt_violation(qp: &StageQp, sol: &QpSolution) -> f64 {
    let sp = qp.to_sparse();
    let mut grad = sp.q.clone();
    for &(r, c, v) in &sp.p {
        grad[r] += v * sol.x[c];
        if r != c {
            grad[c] += v * sol.x[r];
        }
    }
    let mut ax_eq = vec![0.0; sp.b_eq.len()];
    for &(r, c, v) in &sp.a_eq {
        grad[c] += v * sol.y_eq[r];
        ax_eq[r] += v * sol.x[c];
    }
    let mut ax_in = vec![0.0; sp.b_in.len()];
    for &(r, c, v) in &sp.a_in {
        grad[c] += v * sol.y_in[r];
        ax_in[r] += v * sol.x[c];
    }
    let scale = 1.0 + sp.q.iter().chain(&sp.b_in).fold(0.0f64, |m, v| m.max(v.abs()));
    let stat = grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let eq = ax_eq.iter().zip(&sp.b_eq).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let ineq = ax_in.iter().zip(&sp.b_in).fold(0.0f64, |m, (a, b)| m.max(a - b));
    let dual = sol.y_in.iter().fold(0.0f64, |m, v| m.max(-v));
    let comp = ax_in.iter().zip(&sp.b_in).zip(&sol.y_in).fold(0.0f64, |m, ((a, b), y)| m.max(((b - a) * y).abs()));
    stat.max(eq).max(ineq).max(dual).max(comp) / scale
}

/// Is the QP nondegenerate at clarabel's solution: strict complementarity in every row, and
/// no more active rows and equalities than variables?
fn nondegenerate(qp: &StageQp, sol: &QpSolution) -> bool {
    let sp = qp.to_sparse();
    let mut ax = vec![0.0; sp.b_in.len()];
    for &(r, c, v) in &sp.a_in {
        ax[r] += v * sol.x[c];
    }
    let mut active = 0;
    for ((a, b), y) in ax.iter().zip(&sp.b_in).zip(&sol.y_in) {
        let slack = b - a;
        if slack < 1e-5 {
            active += 1;
            if *y < 1e-5 {
                return false;
            }
        }
    }
    active + sp.b_eq.len() <= sp.n
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = 1.0 + a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

/// What one comparison measured.
#[derive(Debug, Default, Clone, Copy)]
struct Agreement {
    solved: bool,
    objective: f64,
    solution: f64,
    multipliers: Option<f64>,
}

/// Solves `qp` with both and checks they agree (see the module doc), the solutions within
/// `solution_tol`; `unique`: the solution is unique (H positive definite). Both run at 10⁻¹¹: the SQP's Hessians carry only 10⁻⁶ of
/// regularization in some directions, so a solution agrees to 10⁻⁶ only when both satisfy
/// stationarity to about 10⁻¹².
fn agree(qp: &StageQp, unique: bool, solution_tol: f64) -> Result<Agreement, String> {
    let tol = 1e-11;
    let oracle = ClarabelQp { tolerance: Some(tol) }.solve(qp);
    let settings = StagewiseSettings { tol_feas: tol, tol_gap: tol, ..Default::default() };
    let ours = StagewiseQp::new(settings).solve(qp);
    let (o, s) = match (oracle, ours) {
        (Err(_), Err(_)) => return Ok(Agreement::default()),
        (Ok(_), Err(e)) => return Err(format!("clarabel solved it, stagewise failed: {e}")),
        (Err(e), Ok(_)) => return Err(format!("stagewise solved it, clarabel failed: {e}")),
        (Ok(o), Ok(s)) => (o, s),
    };
    let kkt = kkt_violation(qp, &s);
    if kkt > 1e-7 {
        return Err(format!("stagewise's KKT violation {kkt:e}"));
    }
    let (fo, fs) = (qp.objective(&o.x), qp.objective(&s.x));
    let objective = (fo - fs).abs() / fo.abs().max(1.0);
    if objective > 1e-6 {
        return Err(format!("objectives {fo} (clarabel) and {fs} (stagewise)"));
    }
    let solution = rel(&o.x, &s.x);
    if unique && solution > solution_tol {
        return Err(format!("solutions differ by {solution:e}"));
    }
    let mut multipliers = None;
    if unique && nondegenerate(qp, &o) {
        let m = rel(&o.y_eq, &s.y_eq).max(rel(&o.y_in, &s.y_in));
        if m > 1e-5 {
            return Err(format!("multipliers differ by {m:e}"));
        }
        multipliers = Some(m);
    }
    Ok(Agreement { solved: true, objective, solution: if unique { solution } else { 0.0 }, multipliers })
}

fn shape() -> impl Strategy<Value = Shape> {
    (1usize..=6, prop::bool::weighted(0.2), any::<bool>(), any::<bool>(), prop::bool::weighted(0.3), any::<bool>())
        .prop_map(|(n, big, psd, unstable, tight, hard)| Shape {
            n,
            max_rows: if big { 80 } else { 12 },
            psd,
            unstable,
            hard,
            tight,
        })
}

proptest! {
    #![proptest_config(config(160))]

    #[test]
    fn stagewise_agrees_with_clarabel_on_random_stage_qps(seed in any::<u64>(), shape in shape()) {
        let qp = random_qp(seed, shape);
        if let Err(why) = agree(&qp, !shape.psd, 1e-6) {
            prop_assert!(false, "{why} ({shape:?}, seed {seed})");
        }
    }
}

/// The larger sweep (`cargo test --release -p hoverplan --test it qp:: -- --ignored
/// --nocapture`): 1500 QPs, with counts and the largest differences printed.
#[test]
#[ignore = "a long sweep; run it in release"]
fn stagewise_agrees_with_clarabel_on_a_large_sweep() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x9e37_79b9);
    let (mut solved, mut failed, mut compared) = (0, 0, 0);
    let (mut obj, mut sol, mut mult) = (0.0f64, 0.0f64, 0.0f64);
    let mut errors = Vec::new();
    for case in 0..1500u64 {
        let shape = Shape {
            n: rng.random_range(1..=22),
            max_rows: if rng.random_bool(0.3) { 80 } else { 12 },
            psd: rng.random_bool(0.3),
            unstable: rng.random_bool(0.5),
            hard: rng.random_bool(0.5),
            tight: rng.random_bool(0.3),
        };
        match agree(&random_qp(case, shape), !shape.psd, 1e-6) {
            Ok(a) if a.solved => {
                solved += 1;
                obj = obj.max(a.objective);
                sol = sol.max(a.solution);
                if let Some(m) = a.multipliers {
                    compared += 1;
                    mult = mult.max(m);
                }
            }
            Ok(_) => failed += 1,
            Err(e) => errors.push(format!("case {case} {shape:?}: {e}")),
        }
    }
    println!(
        "1500 QPs: {solved} solved by both, {failed} failed by both (infeasible), {} disagreements; \
         max objective diff {obj:e}, solution {sol:e}, multipliers {mult:e} over {compared} nondegenerate",
        errors.len()
    );
    assert!(errors.is_empty(), "{errors:#?}");
}

/// The QPs recorded from SQP runs of the built-ins (`HOVERPLAN_RECORD_QP`, see docs/solver.md).
pub(crate) fn recorded() -> Vec<(String, StageQp)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/qp");
    let mut files: Vec<_> = std::fs::read_dir(&dir).expect("tests/data/qp").map(|e| e.unwrap().path()).collect();
    files.sort();
    files
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| {
            let qp: StageQp = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            (p.file_name().unwrap().to_string_lossy().into_owned(), qp)
        })
        .collect()
}

#[test]
fn stagewise_agrees_with_clarabel_on_qps_recorded_from_the_built_ins() {
    let qps = recorded();
    assert!(qps.len() >= 8, "recorded QPs of the four built-ins");
    for (name, qp) in &qps {
        // The SQP's Hessians are positive definite, but only by its 10⁻⁶ regularization in
        // some directions: there a KKT residual of 10⁻¹¹ moves d by 10⁻⁵, and the two solvers'
        // d agree to 10⁻⁴ (measured: at most 6·10⁻⁵, on a hard-defect QP), their objectives to
        // 10⁻⁶, and each solution satisfies the KKT conditions to 10⁻⁷.
        let a = agree(qp, true, 1e-4).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(a.solved, "{name}: the SQP's recorded QPs are solvable");
        println!("{name}: objective {:.1e}, solution {:.1e}, multipliers {:?}", a.objective, a.solution, a.multipliers);
    }
}

#[test]
fn a_hard_defect_qp_the_box_cannot_satisfy_is_an_error_for_both_and_its_elastic_form_is_solved() {
    let mut qp = random_qp(7, Shape { n: 4, max_rows: 5, psd: false, unstable: false, hard: true, tight: true });
    for st in &mut qp.stages {
        st.defect = [5.0; NX];
    }
    assert!(ClarabelQp::default().solve(&qp).is_err());
    assert!(StagewiseQp::default().solve(&qp).is_err());
    qp.hard_defects = false;
    let a = agree(&qp, true, 1e-6).unwrap();
    assert!(a.solved);
}

#[test]
fn the_qp_setting_parses_both_names_and_refuses_others_naming_the_key() {
    use hoverplan::nlp::{QpBackend, SolverSettings};
    let set: SolverSettings = toml::from_str("qp = \"stagewise\"").unwrap();
    assert_eq!(set.qp, QpBackend::Stagewise);
    let set: SolverSettings = toml::from_str("qp = \"clarabel\"").unwrap();
    assert_eq!(set.qp, QpBackend::Clarabel);
    let err = toml::from_str::<SolverSettings>("qp = \"fast\"").unwrap_err().to_string();
    assert!(err.contains("qp") && err.contains("stagewise") && err.contains("clarabel"), "{err}");
}

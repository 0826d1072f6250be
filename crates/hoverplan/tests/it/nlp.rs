//! The NLP and the SQP on fixed paths: derivatives against finite differences, KKT conditions
//! at the solution, convergence from a perturbed guess, the fixed structure and grouped chord
//! tests against the screened evaluation, and a resumed solve.

use hoverplan::env::{Environment, TriangleSoup, Vec3};
use hoverplan::model::{position, rk4_states};
use hoverplan::nlp::{solve, CollisionMode, Contact, SolveOptions, SolverStatus};
use hoverplan::plan::Problem;
use hoverplan::scenario::{builtin, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// Open space: one small triangle 50 m below, N = 3, a 3.4 m hop in 9 s.
pub(crate) fn tiny() -> Scenario {
    tiny_with(TriangleSoup {
        vertices: vec![[0.0, 0.0, -50.0], [1.0, 0.0, -50.0], [0.0, 1.0, -50.0]],
        triangles: vec![[0, 1, 2]],
    })
}

/// [`tiny`]'s hop (a 10 m box around the origin, N = 3, 9 s) over the mesh `soup`.
pub(crate) fn tiny_with(soup: TriangleSoup) -> Scenario {
    let env = Environment::from_soup(&soup, Path::new("tiny")).unwrap();
    let mut settings = builtin::generate("simple").unwrap().0;
    settings.name = Some("tiny".into());
    settings.bounds_min = [-5.0, -5.0, -5.0];
    settings.bounds_max = [5.0, 5.0, 5.0];
    settings.start = [0.0, 0.0, 0.0];
    settings.goal = [3.0, 1.0, 1.0];
    settings.horizon_steps = 3;
    settings.final_time = 9.0;
    Scenario::from_parts(settings, env, "tiny".into(), PathBuf::from("tiny"), "tiny").unwrap()
}

/// Solves a small dense system by Gaussian elimination with partial pivoting.
fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs())).unwrap();
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        x[k] = (b[k] - (k + 1..n).map(|j| a[k][j] * x[j]).sum::<f64>()) / a[k][k];
    }
    x
}

#[test]
fn kkt_conditions_hold_at_the_solution_of_a_tiny_problem() {
    let s = tiny();
    let path = [Vec3::from(s.settings.start), Vec3::from(s.settings.goal)];
    let (tr, x0) = Problem::of(&s).build(&path);
    let rep = solve(&tr, &x0, &s.settings.solver, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(rep.status, SolverStatus::Converged, "{rep:?}");
    let ev = tr.evaluate(&rep.x, true);
    assert!(ev.max_defect <= 1e-6, "defects {}", ev.max_defect);
    assert!(ev.collisions.iter().all(|c| c.value < 0.0), "no collision row may be active");
    let (lo, hi) = tr.bounds();
    assert!(rep.x.iter().zip(lo.iter().zip(&hi)).all(|(x, (l, h))| *x > l + 1e-6 && *x < h - 1e-6), "bounds inactive");
    // Stationarity: ∇J + Aᵀλ = 0 for the least-squares multipliers λ.
    let (m, n) = (ev.defects.len(), tr.dim());
    let mut a = vec![vec![0.0; n]; m];
    for &(r, c, v) in &ev.defect_jac {
        a[r][c] += v;
    }
    let g = &ev.cost_grad;
    let aat: Vec<Vec<f64>> =
        (0..m).map(|i| (0..m).map(|j| (0..n).map(|k| a[i][k] * a[j][k]).sum()).collect()).collect();
    let rhs: Vec<f64> = (0..m).map(|i| -(0..n).map(|k| a[i][k] * g[k]).sum::<f64>()).collect();
    let lambda = solve_dense(aat, rhs);
    let resid = (0..n).map(|k| (g[k] + (0..m).map(|i| a[i][k] * lambda[i]).sum::<f64>()).abs()).fold(0.0, f64::max);
    let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(resid <= 1e-4 * scale.max(1e-3), "stationarity residual {resid} (gradient scale {scale})");
}

#[test]
fn a_perturbed_guess_converges_to_the_same_objective() {
    let s = tiny();
    let path = [Vec3::from(s.settings.start), Vec3::from(s.settings.goal)];
    let (tr, x0) = Problem::of(&s).build(&path);
    let base = solve(&tr, &x0, &s.settings.solver, SolveOptions::default()).expect("the SQP backend runs");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..3 {
        let x: Vec<f64> = x0.iter().map(|v| v + rng.random_range(-0.02..0.02)).collect();
        let rep = solve(&tr, &x, &s.settings.solver, SolveOptions::default()).expect("the SQP backend runs");
        assert_eq!(rep.status, SolverStatus::Converged);
        assert!(
            (rep.objective - base.objective).abs() <= 1e-4 * base.objective,
            "{} vs {}",
            rep.objective,
            base.objective
        );
    }
}

#[test]
fn defect_and_collision_jacobians_match_finite_differences() {
    for (mode, contact, gap_rows) in [
        (CollisionMode::Flown, Contact::GuideRamp, false),
        (CollisionMode::Paper, Contact::GuideRamp, false),
        (CollisionMode::Flown, Contact::Guide, false),
        (CollisionMode::Paper, Contact::Guide, false),
        (CollisionMode::Flown, Contact::Depth, false),
        (CollisionMode::Flown, Contact::Guide, true),
    ] {
        let mut s = Scenario::resolve("simple").unwrap();
        s.settings.solver.collision = mode;
        s.settings.solver.contact = contact;
        let (_, r) = s.find_path(1);
        let (mut tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
        tr.gap_rows = gap_rows;
        // Move off the hover guess so the dynamics are nonlinear and chords come near walls.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let x: Vec<f64> = x0.iter().map(|v| v + rng.random_range(-0.05..0.05)).collect();
        let ev = tr.evaluate(&x, true);
        assert!(!ev.collisions.is_empty(), "{mode:?}: the test needs collision rows");
        let n = tr.dim();
        let mut checked_rows = 0;
        for c in (0..n).step_by(7) {
            let eps = 1e-6;
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += eps;
            xm[c] -= eps;
            let (ep, em) = (tr.evaluate(&xp, true), tr.evaluate(&xm, true));
            for r in 0..ev.defects.len() {
                let fd = (ep.defects[r] - em.defects[r]) / (2.0 * eps);
                let ex: f64 = ev.defect_jac.iter().filter(|t| t.0 == r && t.1 == c).map(|t| t.2).sum();
                assert!((fd - ex).abs() <= 1e-5 * ex.abs().max(1.0), "{mode:?} defect {r} col {c}: {ex} vs {fd}");
            }
            for row in &ev.collisions {
                let find = |e: &hoverplan::nlp::Evaluation| {
                    e.collisions
                        .iter()
                        .find(|q| q.interval == row.interval && q.key == row.key && q.chord == row.chord)
                        .map(|q| q.value)
                };
                // Rows whose nearest piece changed under the perturbation are not comparable.
                let (Some(vp), Some(vm)) = (find(&ep), find(&em)) else { continue };
                let fd = (vp - vm) / (2.0 * eps);
                let ex: f64 = row.grad.iter().filter(|g| g.0 == c).map(|g| g.1).sum();
                assert!((fd - ex).abs() <= 1e-4 * ex.abs().max(1.0), "{mode:?} row {row:?} col {c}: {ex} vs {fd}");
                checked_rows += 1;
            }
        }
        assert!(checked_rows > 10, "{mode:?}: only {checked_rows} row derivatives compared");
    }
}

#[test]
fn the_fixed_structure_matches_the_screened_evaluation_and_finite_differences() {
    for mode in [CollisionMode::Flown, CollisionMode::Paper] {
        let mut s = Scenario::resolve("simple").unwrap();
        s.settings.solver.collision = mode;
        let (_, r) = s.find_path(1);
        let (tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let x: Vec<f64> = x0.iter().map(|v| v + rng.random_range(-0.05..0.05)).collect();
        let ev = tr.evaluate_fixed(&x, true);
        let m = tr.fixed_constraint_count();
        assert_eq!(ev.g.len(), m);
        // Same cost, defects and worst collision value as the SQP's screened evaluation.
        let screened = tr.evaluate(&x, true);
        assert_eq!(ev.cost, screened.cost);
        assert_eq!(&ev.g[..10 * tr.n], &screened.defects[..]);
        assert!((ev.max_collision - screened.max_collision).abs() <= 1e-12, "{mode:?}");
        // The structure does not depend on x.
        let structure =
            |e: &hoverplan::nlp::fixed::FixedEvaluation| e.jac.iter().map(|t| (t.0, t.1)).collect::<Vec<_>>();
        assert_eq!(structure(&ev), structure(&tr.evaluate_fixed(&x0, true)), "{mode:?}");
        let n = tr.dim();
        let mut dense = vec![vec![0.0; n]; m];
        for &(r, c, v) in &ev.jac {
            dense[r][c] += v;
        }
        let mut compared = 0;
        for c in (0..n).step_by(3) {
            let eps = 1e-6;
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += eps;
            xm[c] -= eps;
            let (gp, gm) = (tr.evaluate_fixed(&xp, false).g, tr.evaluate_fixed(&xm, false).g);
            assert!(
                ((tr.evaluate_fixed(&xp, false).cost - tr.evaluate_fixed(&xm, false).cost) / (2.0 * eps)
                    - ev.cost_grad[c])
                    .abs()
                    <= 1e-6
            );
            for r in 0..m {
                let fd = (gp[r] - gm[r]) / (2.0 * eps);
                // A collision row whose nearest triangle or contact state changed is not comparable.
                if r >= 10 * tr.n && (gp[r] - ev.g[r]).abs() + (ev.g[r] - gm[r]).abs() > 1e-3 {
                    continue;
                }
                let ex = dense[r][c];
                assert!((fd - ex).abs() <= 1e-4 * ex.abs().max(1.0), "{mode:?} row {r} col {c}: {ex} vs {fd}");
                compared += usize::from(ex != 0.0);
            }
        }
        assert!(compared > 100, "{mode:?}: only {compared} entries compared");
    }
}

/// A collision row's interval, key, chord, value and gradient, as bits.
type RowBits = (usize, u64, usize, u64, Vec<(usize, u64)>);

/// Chords tested in groups (`chord_group`) give exactly the evaluation of chords tested one by
/// one within d + `kink_reach`: the same rows with the same values and gradients, violations
/// and slack, at the guess and off it, with and without derivatives (the screened reach is
/// larger with them), on every built-in world. Beyond it, a group of far chords is constrained
/// against the triangle nearest its axis: those rows are never nearer than the chord's true
/// clearance, and no nearer row is among them.
#[test]
fn grouped_chord_tests_change_no_evaluation() {
    for name in builtin::NAMES {
        let s = Scenario::resolve(name).unwrap();
        let (_, r) = s.find_path(1);
        let (mut tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
        assert!(tr.chord_group > 1, "grouping is the default");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let off: Vec<f64> = x0.iter().map(|v| v + rng.random_range(-0.3..0.3)).collect();
        let mut rows = 0;
        let mut far_total = 0;
        for x in [&x0, &off] {
            for derivs in [false, true] {
                tr.chord_group = 8;
                let grouped = tr.evaluate(x, derivs);
                tr.chord_group = 0;
                let single = tr.evaluate(x, derivs);
                let far = -hoverplan::nlp::TranscriptionSettings::default().kink_reach;
                let key = |e: &hoverplan::nlp::Evaluation| -> Vec<RowBits> {
                    e.collisions
                        .iter()
                        .filter(|r| r.value > far)
                        .map(|r| {
                            let g = r.grad.iter().map(|&(c, v)| (c, v.to_bits())).collect();
                            (r.interval, r.key, r.chord, r.value.to_bits(), g)
                        })
                        .collect()
                };
                assert_eq!(key(&grouped), key(&single), "{name}, derivs {derivs}");
                assert_eq!(grouped.l1_violation.to_bits(), single.l1_violation.to_bits(), "{name}");
                assert_eq!(grouped.max_collision.to_bits(), single.max_collision.to_bits(), "{name}");
                assert_eq!(grouped.min_slack.to_bits(), single.min_slack.to_bits(), "{name}");
                let far_rows: Vec<_> = grouped.collisions.iter().filter(|r| r.value <= far).collect();
                let d_req = tr.required_distance();
                for r in &far_rows {
                    // No row claims less clearance than its chord has, and a far group's row is
                    // against a triangle within the group's extent of the chord's nearest.
                    let i = r.interval;
                    let states = rk4_states(tr.params, &tr.state(x, i - 1), &tr.control(x, i), tr.h, tr.substeps);
                    let p = |k: usize| position(&states[k]);
                    let clearance = tr.env.segment_clearance(p(r.chord), p(r.chord + 1)).distance;
                    let row_distance = d_req - r.value;
                    assert!(row_distance >= clearance - 1e-12, "{name}: row {r:?} nearer than its chord, {clearance}");
                    let (k0, k1) = (r.chord / 8 * 8, (r.chord / 8 * 8 + 8).min(tr.substeps));
                    let width = (k0..=k1).map(|k| (p(k) - p(k0)).length()).fold(0.0, f64::max);
                    assert!(
                        row_distance <= clearance + 2.0 * width + 1e-9,
                        "{name}: row {r:?}, chord clearance {clearance}"
                    );
                }
                far_total += far_rows.len();
                rows += single.collisions.len();
            }
        }
        assert!(rows > 0, "{name}: the comparison needs collision rows");
        if name == "cave" {
            assert!(far_total > 0, "cave: the comparison needs far groups");
        }
    }
}

/// A solve stopped early and resumed from its reported state takes the same path as one
/// uninterrupted solve: the same iterates (their J), the same trust region, the same result.
#[test]
fn a_resumed_solve_continues_the_interrupted_one() {
    let s = Scenario::resolve("simple").unwrap();
    let (_, r) = s.find_path(1);
    let (tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
    let set = s.settings.solver.clone();
    let whole = solve(&tr, &x0, &set, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(whole.status, SolverStatus::Converged);
    let k = 4;
    assert!(whole.iterations > k + 2, "{} iterations", whole.iterations);
    let mut short = set.clone();
    short.max_iterations = k;
    let first = solve(&tr, &x0, &short, SolveOptions::default()).expect("the SQP backend runs");
    assert_eq!(first.status, SolverStatus::MaxIterations);
    let state = first.resume.expect("a state to resume from");
    let rest =
        solve(&tr, &x0, &set, SolveOptions { resume: Some(&state), deadline: None }).expect("the SQP backend runs");
    assert_eq!(rest.status, SolverStatus::Converged);
    assert_eq!(k + rest.iterations, whole.iterations);
    for (j, h) in rest.history.iter().enumerate() {
        let w = &whole.history[k + j];
        assert_eq!((h.objective, h.radius, h.step), (w.objective, w.radius, w.step), "iteration {}", k + j);
    }
    assert_eq!(rest.x, whole.x);
    assert!(whole.resume.is_none(), "a converged solve leaves nothing to resume");
}

/// A backend this build lacks is an error of `nlp::solve`, not a status; a planner given such
/// hand-made settings (scenario files are validated before) reports it as the plan's message.
#[cfg(not(feature = "ipopt"))]
#[test]
fn a_missing_backend_is_an_error_and_the_plan_says_why() {
    let mut s = tiny();
    s.settings.solver.backend = hoverplan::nlp::Backend::Ipopt;
    let (_, r) = s.find_path(1);
    let (tr, x0) = Problem::of(&s).build(&r.unwrap().refined);
    let e = solve(&tr, &x0, &s.settings.solver, SolveOptions::default()).expect_err("no IPOPT in this build");
    assert_eq!(e.backend, "ipopt");
    assert!(e.to_string().contains("feature `ipopt`"), "{e}");
    let p = hoverplan::Planner::new(&s).seed(1).plan();
    assert_eq!(p.status, hoverplan::PlanStatus::NotConverged);
    assert_eq!(p.message.as_deref(), Some(e.to_string().as_str()));
    assert!(p.controls.is_empty(), "nothing unsolved is handed out to be flown");
}

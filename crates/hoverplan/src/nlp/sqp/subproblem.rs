//! The QP subproblem of an iteration: the Hessian (∇²J, the rollouts' curvature made convex,
//! a proximal term), the elastic QP over it, and what its step measures (the step's size, the
//! stationarity residual, the merit's predicted decrease).

use super::workspace::Sqp;
use crate::nlp::hessian::{dynamics_curvature, quad_form, rollout_weights};
use crate::nlp::qp::{QpSolution, SqpQpData, SqpRow, StageQp};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The QP's step at the iterate, and what the termination tests, the line search and the
/// updates read of it.
pub(super) struct Step {
    /// The QP's solution: the step d (its first `dim` components), the slacks, the multipliers.
    pub(super) sol: QpSolution,
    /// The number of variables (d's length).
    pub(super) dim: usize,
    /// The QP's collision rows, whose multipliers come first in `sol.y_in`.
    pub(super) collision_rows: usize,
    /// The step's largest component in the trust region's scaled units.
    pub(super) scaled: f64,
    /// The QP's largest multiplier of a defect or a collision row.
    pub(super) lam: f64,
    /// The merit's penalty ρ_m, just above `lam`.
    pub(super) rho_m: f64,
    /// The merit φ = J + ρ_m (Σ|h| + Σ c⁺) at the iterate.
    pub(super) phi0: f64,
    /// The linearized violation the full step leaves: the sum of the QP's slacks.
    pub(super) lin_after: f64,
    /// The QP model's change of J along the full step (negative: a decrease).
    pub(super) model_change: f64,
    /// The model's decrease of the merit along the full step (≥ 0).
    pub(super) pred: f64,
}

impl Step {
    /// The step d.
    pub(super) fn d(&self) -> &[f64] {
        &self.sol.x[..self.dim]
    }
}

impl Sqp<'_, '_> {
    /// The QP's Hessian at the iterate: ∇²J, the rollouts' curvature weighted by the last QP's
    /// multipliers (made convex, see `hessian`), and `regularization` on the diagonal.
    pub(super) fn build_hessian(&mut self) -> Vec<(usize, usize, f64)> {
        let t = Instant::now();
        let n = self.tr.dim();
        let mut hess = self.cost_hess.clone();
        hess.extend(dynamics_curvature(&self.tr, &self.state.x, &self.state.lambda, &self.state.along));
        hess.extend((0..n).map(|c| (c, c, self.set.regularization)));
        self.progress.hessian_s += t.elapsed().as_secs_f64();
        hess
    }

    /// The elastic QP at the iterate in stage form (see [`StageQp::build`]: only violated
    /// collision rows get a slack, and with `hard_defects` the defects none), with the time
    /// left as its limit. A collision row satisfied at x (c ≤ 0) is hard (c + C d ≤ 0, no t):
    /// d = 0 satisfies it, so the QP stays feasible, and a slack would only let the QP trade
    /// the clearance it already has for J at the price ρ, at the cost of a variable and a row
    /// (see docs/experiments.md).
    fn build_qp(&self, hess: &[(usize, usize, f64)], hard_defects: bool) -> StageQp {
        let s = &self.state;
        let ev = &self.ev;
        let rows: Vec<SqpRow> = ev.collisions.iter().map(|c| (c.value, c.interval, &c.grad[..])).collect();
        let data = SqpQpData {
            n_stages: self.tr.n,
            hess,
            cost_grad: &ev.cost_grad,
            defects: &ev.defects,
            defect_jac: &ev.defect_jac,
            rows: &rows,
            x: &s.x,
            bounds: (&self.lo, &self.hi),
            trust: (&self.scales, s.radius),
        };
        let mut qp = StageQp::build(&data, s.rho, hard_defects);
        qp.time_limit = self.deadline.map(|d| d.saturating_duration_since(Instant::now()).as_secs_f64());
        qp
    }

    /// Solves the QP: with hard defects when they are all within `elastic.hard_defects`, the
    /// elastic QP should that fail. `None` when it fails (or time runs out).
    pub(super) fn solve_qp(&mut self, hess: &[(usize, usize, f64)]) -> Option<QpSolution> {
        let t = Instant::now();
        let hard = self.ev.max_defect <= self.set.elastic.hard_defects;
        let qp = self.build_qp(hess, hard);
        record(&qp);
        let mut sol = self.qp_solver.solve(&qp);
        if hard && sol.is_err() && !self.late() {
            let qp = self.build_qp(hess, false);
            record(&qp);
            sol = self.qp_solver.solve(&qp);
        }
        self.progress.qp_s += t.elapsed().as_secs_f64();
        sol.ok()
    }

    /// Measures the QP's step: its size (recorded as the last step), the KKT stationarity
    /// residual at the iterate (recorded), the merit's penalty and the model's decreases.
    pub(super) fn measure_step(&mut self, hess: Vec<(usize, usize, f64)>, sol: QpSolution) -> Step {
        let ev = &self.ev;
        let n = self.tr.dim();
        let mc = ev.collisions.len();
        let d = &sol.x[..n];
        self.progress.last_step = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let scaled = d.iter().zip(&self.scales).fold(0.0f64, |m, (v, s)| m.max(v.abs() / s));
        // The KKT stationarity residual at x with the QP's multipliers is H d (the QP's own
        // stationarity: H d + ∇J + Aᵀλ + Cᵀμ = 0), valid when the trust region is inactive.
        self.progress.stationarity = hess_times(&hess, d).iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let lam = sol.y_eq.iter().map(|v| v.abs()).chain(sol.y_in[..mc].iter().copied()).fold(0.0f64, f64::max);
        let rho_m = self.merit_penalty(lam);
        let phi0 = ev.cost + rho_m * ev.l1_violation;
        let gd: f64 = ev.cost_grad.iter().zip(d).map(|(g, v)| g * v).sum();
        let lin_after: f64 = sol.x[n..].iter().map(|v| v.max(0.0)).sum();
        let model_change = -(gd + 0.5 * quad_form(&hess, d));
        let pred = (model_change + rho_m * (ev.l1_violation - lin_after)).max(0.0);
        Step { sol, dim: n, collision_rows: mc, scaled, lam, rho_m, phi0, lin_after, model_change, pred }
    }

    /// The next Hessian's weights: the QP's defect multipliers, and its collision rows'
    /// multipliers carried onto the rollouts' sub-step positions.
    pub(super) fn update_multipliers(&mut self, step: &Step) {
        self.state.lambda.copy_from_slice(&step.sol.y_eq);
        self.state.along = rollout_weights(&self.tr, &self.ev.collisions, &step.sol.y_in[..step.collision_rows]);
    }
}

/// With the environment variable `HOVERPLAN_RECORD_QP` naming a directory, writes `qp` there
/// as JSON (`qp-<process>-<count>.json`): the recorded QPs of the oracle tests and the QP bench
/// (see docs/solver.md). A write that fails is logged and skipped.
fn record(qp: &StageQp) {
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let Some(dir) = std::env::var_os("HOVERPLAN_RECORD_QP") else {
        return;
    };
    let k = COUNT.fetch_add(1, Ordering::Relaxed);
    let path = std::path::Path::new(&dir).join(format!("qp-{}-{k:05}.json", std::process::id()));
    let text = serde_json::to_string(qp).expect("a QP serializes");
    if let Err(e) = std::fs::write(&path, text) {
        tracing::warn!("HOVERPLAN_RECORD_QP: cannot write {}: {e}", path.display());
    }
}

/// H d for H given by its upper-triangle triplets.
fn hess_times(upper: &[(usize, usize, f64)], d: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; d.len()];
    for &(r, c, v) in upper {
        out[r] += v * d[c];
        if r != c {
            out[c] += v * d[r];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::qp::{ClarabelQp, Qp, QpSolver, StagewiseQp};
    use crate::nlp::transcription::{CollisionRow, Evaluation};

    /// Builds the elastic QP in (d, s⁺, s⁻, t): min ½ dᵀHd + ∇Jᵀd + ρ Σ(s⁺ + s⁻ + t) subject to
    /// h + A d = s⁺ − s⁻, c + C d ≤ t, slacks ≥ 0, and the bounds within the trust region. With
    /// `hard_defects`, h + A d = 0 instead and there are no s⁺, s⁻ (see `elastic.hard_defects`).
    ///
    /// A collision row satisfied at x (c ≤ 0) is hard (c + C d ≤ 0, no t): d = 0 satisfies it, so
    /// the QP stays feasible, and a slack would only let the QP trade the clearance it already has
    /// for J at the price ρ, at the cost of a variable and a row (see docs/experiments.md).
    fn elastic_qp(
        ev: &Evaluation,
        hess: &[(usize, usize, f64)],
        x: &[f64],
        bounds: (&[f64], &[f64]),
        trust: (&[f64], f64),
        rho: f64,
        hard_defects: bool,
    ) -> Qp {
        let n = x.len();
        let (lo, hi) = bounds;
        let (scales, radius) = trust;
        let me = ev.defects.len();
        // Only violated collision rows get a slack: d = 0 satisfies the others, so the QP stays
        // feasible without them, and each slack costs a variable and a row.
        let elastic = |c: &CollisionRow| c.value > 0.0;
        let mc = ev.collisions.iter().filter(|c| elastic(c)).count();
        let ms = if hard_defects { 0 } else { me };
        let (sp, sm, tc) = (n, n + ms, n + 2 * ms);
        let nv = n + 2 * ms + mc;
        let mut qp = Qp { n: nv, q: vec![rho; nv], p: hess.to_vec(), ..Default::default() };
        qp.q[..n].copy_from_slice(&ev.cost_grad);
        qp.a_eq.extend(ev.defect_jac.iter().copied());
        for r in 0..ms {
            qp.a_eq.push((r, sp + r, -1.0));
            qp.a_eq.push((r, sm + r, 1.0));
        }
        qp.b_eq = ev.defects.iter().map(|h| -h).collect();
        let mut row = 0;
        let mut j = 0;
        for c in &ev.collisions {
            qp.a_in.extend(c.grad.iter().map(|&(col, g)| (row, col, g)));
            if elastic(c) {
                qp.a_in.push((row, tc + j, -1.0));
                j += 1;
            }
            qp.b_in.push(-c.value);
            row += 1;
        }
        for k in n..nv {
            qp.a_in.push((row, k, -1.0));
            qp.b_in.push(0.0);
            row += 1;
        }
        for c in 0..n {
            qp.a_in.push((row, c, 1.0));
            qp.b_in.push((hi[c] - x[c]).min(radius * scales[c]));
            qp.a_in.push((row + 1, c, -1.0));
            qp.b_in.push((x[c] - lo[c]).min(radius * scales[c]));
            row += 2;
        }
        qp
    }

    /// The stage QP of an evaluation, as the SQP builds it.
    fn stage_qp(
        ev: &Evaluation,
        n: usize,
        hess: &[(usize, usize, f64)],
        x: &[f64],
        b: (&[f64], &[f64]),
        trust: (&[f64], f64),
        rho: f64,
        hard: bool,
    ) -> StageQp {
        let rows: Vec<SqpRow> = ev.collisions.iter().map(|c| (c.value, c.interval, &c.grad[..])).collect();
        let data = SqpQpData {
            n_stages: n,
            hess,
            cost_grad: &ev.cost_grad,
            defects: &ev.defects,
            defect_jac: &ev.defect_jac,
            rows: &rows,
            x,
            bounds: b,
            trust,
        };
        StageQp::build(&data, rho, hard)
    }

    /// One defect of 0.5 in u_1's first component, N = 1.
    fn one_defect() -> Evaluation {
        let mut defects = vec![0.0; 10];
        defects[0] = 0.5;
        Evaluation {
            cost_grad: vec![0.0; 3],
            defects,
            defect_jac: vec![(0, 0, 1.0)],
            max_defect: 0.5,
            max_violation: 0.5,
            l1_violation: 0.5,
            ..Default::default()
        }
    }

    #[test]
    fn hard_defects_close_exactly_and_need_the_elastic_qp_when_the_trust_region_is_too_small() {
        let ev = one_defect();
        let hess = [(0, 0, 1.0), (1, 1, 1.0), (2, 2, 1.0)];
        let (x, lo, hi, scales) = ([0.0; 3], [-10.0; 3], [10.0; 3], [1.0; 3]);
        let qp = |radius: f64, hard: bool| stage_qp(&ev, 1, &hess, &x, (&lo, &hi), (&scales, radius), 1.0, hard);
        let solvers: [&mut dyn QpSolver; 2] = [&mut ClarabelQp::default(), &mut StagewiseQp::default()];
        for solver in solvers {
            // Without the slack pair the QP has only d, and its step closes the defect.
            let hard = qp(1.0, true);
            assert_eq!(hard.to_sparse().n, 3);
            let sol = solver.solve(&hard).expect("solvable within the trust region");
            assert!((sol.x[0] + 0.5).abs() < 1e-7, "{:?}", sol.x);
            // A trust region of 0.1 cannot close 0.5: the hard QP is infeasible, the elastic one
            // takes the largest step and carries the rest in its slacks.
            assert!(solver.solve(&qp(0.1, true)).is_err());
            let elastic = qp(0.1, false);
            assert_eq!(elastic.to_sparse().n, 23);
            let sol = solver.solve(&elastic).expect("the elastic QP always has a solution");
            assert!((sol.x[0] + 0.1).abs() < 1e-6, "{:?}", sol.x);
            assert!((sol.x[3] + sol.x[13] - 0.4).abs() < 1e-6, "slacks {:?}", &sol.x[3..]);
        }
    }

    /// A sparse matrix's entries summed in order (as clarabel's CSC assembly does), by position.
    fn canonical(t: &[(usize, usize, f64)]) -> Vec<(usize, usize, u64)> {
        let mut m: std::collections::BTreeMap<(usize, usize), f64> = Default::default();
        for &(r, c, v) in t {
            m.entry((c, r)).and_modify(|s| *s += v).or_insert(v);
        }
        m.into_iter().map(|((c, r), v)| (r, c, v.to_bits())).collect()
    }

    fn same_qp(a: &Qp, b: &Qp) {
        assert_eq!(a.n, b.n);
        assert_eq!(canonical(&a.p), canonical(&b.p), "P");
        assert_eq!(a.q, b.q, "q");
        assert_eq!(canonical(&a.a_eq), canonical(&b.a_eq), "A_eq");
        assert_eq!(a.b_eq, b.b_eq, "b_eq");
        assert_eq!(canonical(&a.a_in), canonical(&b.a_in), "A_in");
        assert_eq!(a.b_in, b.b_in, "b_in");
    }

    #[test]
    fn the_stage_qp_of_a_real_evaluation_is_exactly_the_sqps_sparse_qp_in_both_collision_modes() {
        use crate::nlp::hessian::dynamics_curvature;
        use crate::nlp::CollisionMode;
        use crate::plan::Problem;
        use crate::Scenario;
        for (name, mode, gap) in [
            ("simple", CollisionMode::Flown, false),
            ("maze", CollisionMode::Paper, false),
            ("cave", CollisionMode::Flown, true),
        ] {
            let mut s = Scenario::resolve(name).unwrap();
            s.settings.solver.collision = mode;
            let (_, path) = s.find_path(1);
            let (mut tr, x) = Problem::of(&s).build(&path.unwrap().refined);
            tr.gap_rows = gap;
            tr.screen = 1.0;
            let ev = tr.evaluate(&x, true);
            assert!(!ev.collisions.is_empty(), "{name}: rows to map");
            let n = tr.dim();
            let lambda: Vec<f64> = (0..10 * tr.n).map(|k| 0.1 * ((k % 7) as f64 - 3.0)).collect();
            let mut hess = tr.cost_hessian();
            hess.extend(dynamics_curvature(&tr, &x, &lambda, &vec![Vec::new(); tr.n]));
            hess.extend((0..n).map(|c| (c, c, 1e-6)));
            let (lo, hi) = tr.bounds();
            let scales = tr.scales();
            for hard in [false, true] {
                let want = elastic_qp(&ev, &hess, &x, (&lo, &hi), (&scales, 0.3), 0.05, hard);
                let got = stage_qp(&ev, tr.n, &hess, &x, (&lo, &hi), (&scales, 0.3), 0.05, hard).to_sparse();
                same_qp(&got, &want);
            }
        }
    }
}

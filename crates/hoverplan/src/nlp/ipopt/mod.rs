//! IPOPT, the paper's NLP solver, as a reference backend (cargo feature `ipopt`).
//!
//! It solves the fixed-structure form of our transcription ([`super::fixed`]): the same
//! variables, bounds, cost, defects and collision constraints as the SQP, with collision rows
//! that are always present (the N knot chords in `paper` mode, as in the paper; in `flown` mode
//! the worst of each group of sub-step chords). The Hessian (setting `ipopt_hessian`) is the Lagrangian's with the
//! dynamics' curvature, the SQP's blocks before they are made convex (IPOPT corrects the inertia
//! itself), and no collision curvature (the rows are only piecewise smooth); or IPOPT's own
//! limited-memory BFGS approximation. Tolerances map from [`SolverSettings`]: `tol_stationarity` → `tol`, the smaller of
//! `tol_violation` and `tol_clearance` → `constr_viol_tol`, `acceptable_violation` →
//! `acceptable_constr_viol_tol`, `acceptable_stationarity` → `acceptable_tol`, `max_iterations`
//! → `max_iter`; a deadline stops IPOPT from its per-iteration callback. Solves are serialized
//! process-wide (IPOPT's MUMPS keeps global state) and evaluate on the calling thread.

mod ffi;

pub use ffi::IpoptError;

use super::fixed::FixedEvaluation;
use super::hessian::lagrangian_hessian;
use super::sqp::{SolveReport, SolverStatus};
use super::{IpoptHessian, IpoptOption, SolverSettings, Transcription};
use ffi::{Definition, IterationInfo, OptionValue, Problem, ReturnStatus};
use std::time::Instant;

/// The transcription as IPOPT's problem, with the last evaluation cached: IPOPT asks for f, g,
/// ∇f and ∂g at the same point in separate calls.
struct Nlp<'t, 'a> {
    tr: &'t Transcription<'a>,
    last: Option<(Vec<f64>, bool, FixedEvaluation)>,
    eval_s: f64,
    hessian_s: f64,
    iterations: usize,
    deadline: Option<Instant>,
    timed_out: bool,
}

impl Nlp<'_, '_> {
    /// The evaluation at x, with derivatives when `derivs`, reusing the cached one if it fits.
    fn at(&mut self, x: &[f64], derivs: bool) -> &FixedEvaluation {
        let fits = self.last.as_ref().is_some_and(|(lx, ld, _)| lx.as_slice() == x && (*ld || !derivs));
        if !fits {
            let t = Instant::now();
            let ev = self.tr.evaluate_fixed(x, derivs);
            self.eval_s += t.elapsed().as_secs_f64();
            self.last = Some((x.to_vec(), derivs, ev));
        }
        &self.last.as_ref().expect("just evaluated").2
    }
}

impl Problem for Nlp<'_, '_> {
    fn objective(&mut self, x: &[f64]) -> Option<f64> {
        Some(self.at(x, false).cost).filter(|v| v.is_finite())
    }

    fn gradient(&mut self, x: &[f64], out: &mut [f64]) -> bool {
        out.copy_from_slice(&self.at(x, true).cost_grad);
        true
    }

    fn constraints(&mut self, x: &[f64], out: &mut [f64]) -> bool {
        let ev = self.at(x, false);
        out.copy_from_slice(&ev.g);
        ev.g.iter().all(|v| v.is_finite())
    }

    fn jacobian(&mut self, x: &[f64], out: &mut [f64]) -> bool {
        let ev = self.at(x, true);
        for (o, t) in out.iter_mut().zip(&ev.jac) {
            *o = t.2;
        }
        ev.jac.iter().all(|t| t.2.is_finite())
    }

    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], out: &mut [f64]) -> bool {
        let t = Instant::now();
        let h = lagrangian_hessian(self.tr, x, sigma, &lambda[..10 * self.tr.n]);
        self.hessian_s += t.elapsed().as_secs_f64();
        for (o, e) in out.iter_mut().zip(&h) {
            *o = e.2;
        }
        h.iter().all(|e| e.2.is_finite())
    }

    fn iteration(&mut self, info: &IterationInfo) -> bool {
        self.iterations = info.iteration.max(0) as usize;
        tracing::debug!(
            iteration = info.iteration,
            objective = info.objective,
            inf_pr = info.inf_pr,
            inf_du = info.inf_du,
            restoration = info.restoration,
            "ipopt iteration"
        );
        self.timed_out = self.deadline.is_some_and(|d| Instant::now() >= d);
        !self.timed_out
    }
}

/// Solves the NLP with IPOPT from `x0` (within `deadline`, if any), reported like the SQP's
/// solve: `qp_s` is the time IPOPT spent outside our callbacks (its linear algebra and line
/// search), `hessian_s` the time in our Hessian (0 with `limited-memory`), `history` is empty.
pub fn solve_until(
    tr: &Transcription,
    x0: &[f64],
    set: &SolverSettings,
    deadline: Option<Instant>,
) -> Result<SolveReport, IpoptError> {
    let t0 = Instant::now();
    let (x_lo, x_hi) = tr.bounds();
    let (g_lo, g_hi) = tr.fixed_constraint_bounds();
    // The structure is the same at every x; the evaluation it is read from is IPOPT's first.
    let t = Instant::now();
    let first = tr.evaluate_fixed(x0, true);
    let first_s = t.elapsed().as_secs_f64();
    let jacobian: Vec<(usize, usize)> = first.jac.iter().map(|t| (t.0, t.1)).collect();
    let hessian: Option<Vec<(usize, usize)>> = (set.ipopt_hessian == IpoptHessian::Dynamics)
        .then(|| lagrangian_hessian(tr, x0, 1.0, &vec![0.0; 10 * tr.n]).iter().map(|e| (e.0, e.1)).collect());
    let def = Definition {
        x_lo: &x_lo,
        x_hi: &x_hi,
        g_lo: &g_lo,
        g_hi: &g_hi,
        jacobian: &jacobian,
        hessian: hessian.as_deref(),
    };
    let options = [
        ("sb", OptionValue::Str("yes")),
        ("print_level", OptionValue::Int(0)),
        // Measured on SIMPLE (paper mode, seed 0): with the default monotone barrier update
        // IPOPT stopped at 200 iterations unconverged, with the adaptive one it converged in 62.
        ("mu_strategy", OptionValue::Str("adaptive")),
        ("tol", OptionValue::Num(set.tol_stationarity)),
        ("constr_viol_tol", OptionValue::Num(set.tol_violation.min(set.tol_clearance))),
        ("acceptable_tol", OptionValue::Num(set.acceptable_stationarity.max(set.tol_stationarity))),
        ("acceptable_constr_viol_tol", OptionValue::Num(set.acceptable_violation.max(set.tol_violation))),
        ("max_iter", OptionValue::Int(i32::try_from(set.max_iterations).unwrap_or(i32::MAX))),
    ];
    let mut options = options.to_vec();
    for (name, value) in &set.ipopt_options {
        options.push((
            name.as_str(),
            match value {
                IpoptOption::Int(v) => OptionValue::Int(i32::try_from(*v).unwrap_or(i32::MAX)),
                IpoptOption::Num(v) => OptionValue::Num(*v),
                IpoptOption::Str(v) => OptionValue::Str(v.as_str()),
            },
        ));
    }
    let mut nlp = Nlp {
        tr,
        last: Some((x0.to_vec(), true, first)),
        eval_s: first_s,
        hessian_s: 0.0,
        iterations: 0,
        deadline,
        timed_out: false,
    };
    let mut x = x0.to_vec();
    let (code, _) = ffi::solve(&def, &options, &mut nlp, &mut x)?;
    // Statuses from -10 down mean IPOPT could not work on the problem at all.
    if code.0 <= -10 {
        return Err(IpoptError::Failed { name: code.name(), code: code.0 });
    }
    let ev = tr.evaluate_fixed(&x, false);
    let feasible = ev.max_defect <= set.tol_violation && ev.max_collision <= set.tol_clearance;
    let status = match code {
        ReturnStatus::SUCCEEDED if feasible => SolverStatus::Converged,
        ReturnStatus::SUCCEEDED | ReturnStatus::ACCEPTABLE => SolverStatus::Acceptable,
        ReturnStatus::INFEASIBLE => SolverStatus::Infeasible,
        ReturnStatus::MAX_ITERATIONS => SolverStatus::MaxIterations,
        ReturnStatus::USER_STOP if nlp.timed_out => SolverStatus::Timeout,
        ReturnStatus::MAX_CPU_TIME => SolverStatus::Timeout,
        _ => SolverStatus::NumericalError,
    };
    tracing::debug!(
        code = code.0,
        ?status,
        max_defect = ev.max_defect,
        max_collision = ev.max_collision,
        "ipopt returned"
    );
    let total = t0.elapsed().as_secs_f64();
    Ok(SolveReport {
        status,
        x,
        iterations: nlp.iterations,
        objective: ev.cost,
        max_violation: ev.max_violation(),
        last_step: f64::NAN,
        qp_s: (total - nlp.eval_s - nlp.hessian_s).max(0.0),
        eval_s: nlp.eval_s,
        hessian_s: nlp.hessian_s,
        stationarity: f64::NAN,
        history: Vec::new(),
        resume: None,
    })
}

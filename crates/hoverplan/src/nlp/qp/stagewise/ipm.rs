//! The interior-point loop: Mehrotra's predictor–corrector on G x + s = h, s, z ≥ 0, from
//! cvxopt's two-solve starting point, each Newton direction from one factorization of the
//! stage-structured system (`kkt`).

use super::super::stage::{StageQp, NX};
use super::super::{QpError, QpSolution};
use super::workspace::Workspace;
use super::StagewiseSettings;
use std::time::Instant;

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The largest α ≤ 1 with v + α dv ≥ 0.
fn max_step(v: &[f64], dv: &[f64]) -> f64 {
    v.iter().zip(dv).fold(1.0f64, |a, (x, d)| if *d < 0.0 { a.min(-x / d) } else { a })
}

impl Workspace {
    /// Solves the reduced system (P + Gᵀ W G) Δx + Aᵀ Δλ = `px`, A Δx = `pl` for (dx, dlam),
    /// the ℓ1 slacks eliminated and recovered.
    fn reduced_solve(&mut self, qp: &StageQp, set: &StagewiseSettings) {
        let (o_sp, o_sm, o_t, ..) = self.segments();
        let (nd, ms) = (self.nd, self.ms);
        self.rhs_d.copy_from_slice(&self.px[..nd]);
        self.rhs_l.copy_from_slice(&self.pl);
        if ms > 0 {
            for j in 0..ms {
                self.rhs_l[j] += self.px[nd + j] / self.w[o_sp + j] - self.px[nd + ms + j] / self.w[o_sm + j];
            }
        }
        for t in 0..self.nt {
            let r = self.t_row[t];
            let (wr, wt) = (self.w[r], self.w[o_t + t]);
            let a = wr * self.px[nd + 2 * ms + t] / (wr + wt);
            let k = self.row_stage[r];
            let (nz, off) = (self.nz[k], self.off[k]);
            for l in 0..nz {
                self.rhs_d[off + l] += self.row_g[r][l] * a;
            }
            if self.cross[k] {
                let next = self.off[k + 1];
                for l in 0..NX {
                    self.rhs_d[next + l] += self.row_g[r][nz + l] * a;
                }
            }
        }
        self.solve_reduced_system(qp, set);
        self.dx[..nd].copy_from_slice(&self.sol_d);
        self.dlam.copy_from_slice(&self.sol_l);
        for j in 0..ms {
            self.dx[nd + j] = (self.px[nd + j] + self.dlam[j]) / self.w[o_sp + j];
            self.dx[nd + ms + j] = (self.px[nd + ms + j] - self.dlam[j]) / self.w[o_sm + j];
        }
        for t in 0..self.nt {
            let r = self.t_row[t];
            let (wr, wt) = (self.w[r], self.w[o_t + t]);
            let gd = self.row_dot(r, &self.sol_d);
            self.dx[nd + 2 * ms + t] = (self.px[nd + 2 * ms + t] + wr * gd) / (wr + wt);
        }
    }

    /// The Newton direction for the complementarity residual in `rc` (the factorization of the
    /// current weights done).
    fn newton(&mut self, qp: &StageQp, set: &StagewiseSettings) {
        let m = self.segments().5;
        for i in 0..m {
            self.xi[i] = (self.z[i] * self.rg[i] - self.rc[i]) / self.s[i];
        }
        for (p, r) in self.px.iter_mut().zip(&self.rd) {
            *p = -r;
        }
        let mut px = std::mem::take(&mut self.px);
        let mut xi = std::mem::take(&mut self.xi);
        for v in xi.iter_mut() {
            *v = -*v;
        }
        self.gt_times_add(&xi, &mut px);
        for v in xi.iter_mut() {
            *v = -*v;
        }
        self.xi = xi;
        self.px = px;
        for (p, r) in self.pl.iter_mut().zip(&self.rp) {
            *p = -r;
        }
        self.reduced_solve(qp, set);
        let mut pg = std::mem::take(&mut self.pg);
        self.g_times(&self.dx, &mut pg);
        for i in 0..m {
            self.dz[i] = self.w[i] * pg[i] + self.xi[i];
            self.ds[i] = -self.rg[i] - pg[i];
        }
        self.pg = pg;
    }

    /// The residuals at the iterate: r_d = P x + q + Aᵀλ + Gᵀz, r_p = A x − b, r_g = G x + s − h.
    fn residuals(&mut self, qp: &StageQp) {
        let mut rd = std::mem::take(&mut self.rd);
        rd.copy_from_slice(&self.q);
        self.p_times_add(qp, &self.x, &mut rd);
        self.at_times_add(qp, &self.lam, &mut rd);
        self.gt_times_add(&self.z, &mut rd);
        self.rd = rd;
        let mut rp = std::mem::take(&mut self.rp);
        self.a_times(qp, &self.x, &mut rp);
        for (k, st) in qp.stages.iter().enumerate() {
            for r in 0..NX {
                rp[NX * k + r] += st.defect[r];
            }
        }
        self.rp = rp;
        let mut rg = std::mem::take(&mut self.rg);
        self.g_times(&self.x, &mut rg);
        for ((r, s), h) in rg.iter_mut().zip(&self.s).zip(&self.h) {
            *r += s - h;
        }
        self.rg = rg;
    }

    /// Is the hard-defect QP proven infeasible by the current multipliers? With v = Aᵀλ + Gᵀz
    /// and every feasible d within the box (|d_c| ≤ B_c), bᵀλ + hᵀz ≥ dᵀv ≥ −Σ B_c |v_c|; a
    /// value below that bound is a Farkas certificate.
    fn proven_infeasible(&mut self, qp: &StageQp) -> bool {
        let (.., o_u, o_l, _) = self.segments();
        let mut v = std::mem::take(&mut self.px);
        v.fill(0.0);
        self.at_times_add(qp, &self.lam, &mut v);
        self.gt_times_add(&self.z, &mut v);
        let bound: f64 = (0..self.nd).map(|c| self.h[o_u + c].abs().max(self.h[o_l + c].abs()) * v[c].abs()).sum();
        self.px = v;
        let by: f64 =
            qp.stages.iter().enumerate().map(|(k, st)| -dot(&st.defect, &self.lam[NX * k..NX * (k + 1)])).sum();
        let cert = -(by + dot(&self.h, &self.z));
        cert > 0.0 && cert > bound * (1.0 + 1e-9) + 1e-300
    }

    /// Runs the interior point on `qp` (loaded into the workspace first); the iterations taken.
    pub(super) fn run(&mut self, qp: &StageQp, set: &StagewiseSettings) -> Result<u32, QpError> {
        let start = Instant::now();
        self.load(qp);
        let nx = self.nx();
        let m = self.segments().5;
        // Start (cvxopt): x from min ½xᵀPx + ½‖Gx − h‖² s.t. Ax = b, z from min ½‖z‖² s.t.
        // Px + q + Aᵀλ + Gᵀz = 0 (one factorization with unit weights), both shifted inside.
        self.w.fill(1.0);
        self.assemble(qp);
        self.factor(qp, set);
        self.px.fill(0.0);
        let h = std::mem::take(&mut self.h);
        let mut px = std::mem::take(&mut self.px);
        self.gt_times_add(&h, &mut px);
        self.h = h;
        self.px = px;
        for (k, st) in qp.stages.iter().enumerate() {
            for r in 0..NX {
                self.pl[NX * k + r] = -st.defect[r];
            }
        }
        self.reduced_solve(qp, set);
        self.x.copy_from_slice(&self.dx);
        let mut s = std::mem::take(&mut self.s);
        self.g_times(&self.x, &mut s);
        for (s, h) in s.iter_mut().zip(&self.h) {
            *s = h - *s;
        }
        self.s = s;
        for (p, q) in self.px.iter_mut().zip(&self.q) {
            *p = -q;
        }
        self.pl.fill(0.0);
        self.reduced_solve(qp, set);
        self.lam.copy_from_slice(&self.dlam);
        let mut z = std::mem::take(&mut self.z);
        self.g_times(&self.dx, &mut z);
        self.z = z;
        for v in [&mut self.s, &mut self.z] {
            let lowest = v.iter().copied().fold(f64::INFINITY, f64::min);
            if lowest < set.start_min {
                let shift = set.start_min.max(1.0) - lowest.min(0.0);
                v.iter_mut().for_each(|x| *x += shift);
            }
        }
        let q_norm = norm_inf(&self.q);
        let h_norm = norm_inf(&self.h);
        let b_norm = qp.stages.iter().map(|s| norm_inf(&s.defect)).fold(0.0, f64::max);
        for it in 0..=set.max_iterations {
            self.residuals(qp);
            let gap = dot(&self.s, &self.z);
            let mut px = std::mem::take(&mut self.px);
            px.fill(0.0);
            self.p_times_add(qp, &self.x, &mut px);
            let f = 0.5 * dot(&px[..nx], &self.x) + dot(&self.q, &self.x);
            self.px = px;
            let within = |tol_feas: f64, tol_gap: f64| {
                norm_inf(&self.rp) <= tol_feas * (1.0 + b_norm)
                    && norm_inf(&self.rg) <= tol_feas * (1.0 + h_norm)
                    && norm_inf(&self.rd) <= tol_feas * (1.0 + q_norm)
                    && gap <= tol_gap * f.abs().max(1.0)
            };
            if within(set.tol_feas, set.tol_gap) {
                return Ok(it);
            }
            if !(gap.is_finite() && f.is_finite()) {
                return Err(QpError("stagewise: the iterate is not finite".into()));
            }
            // Within the reduced tolerances: what is returned should the step from here fail.
            let almost = within(set.tol_reduced, set.tol_reduced).then_some(it);
            if it == set.max_iterations {
                return almost
                    .ok_or_else(|| QpError(format!("stagewise: no convergence in {} iterations", set.max_iterations)));
            }
            if norm_inf(&self.z).max(norm_inf(&self.lam)) > set.divergence {
                return Err(QpError("stagewise: the multipliers diverge (infeasible QP?)".into()));
            }
            if self.ms == 0 && self.proven_infeasible(qp) {
                return Err(QpError("stagewise: primal infeasible".into()));
            }
            if qp.time_limit.is_some_and(|t| start.elapsed().as_secs_f64() > t) {
                return Err(QpError("stagewise: time limit reached".into()));
            }
            let mu = gap / m as f64;
            if set.verbose {
                eprintln!(
                    "stagewise {it:3}: f {f:.9e} mu {mu:.2e} rp {:.2e} rg {:.2e} rd {:.2e} |z| {:.2e}",
                    norm_inf(&self.rp),
                    norm_inf(&self.rg),
                    norm_inf(&self.rd),
                    norm_inf(&self.z)
                );
            }
            for i in 0..m {
                self.w[i] = self.z[i] / self.s[i];
            }
            self.assemble(qp);
            let replaced = self.factor(qp, set);
            if set.verbose && replaced > 0 {
                eprintln!("stagewise {it:3}: {replaced} pivots regularized");
            }
            // Predictor: the affine direction.
            for i in 0..m {
                self.rc[i] = self.s[i] * self.z[i];
            }
            self.newton(qp, set);
            let alpha = max_step(&self.s, &self.ds).min(max_step(&self.z, &self.dz));
            let mu_aff =
                (0..m).map(|i| (self.s[i] + alpha * self.ds[i]) * (self.z[i] + alpha * self.dz[i])).sum::<f64>()
                    / m as f64;
            let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3);
            // Corrector: centring and the second-order term.
            for i in 0..m {
                self.rc[i] = self.s[i] * self.z[i] + self.ds[i] * self.dz[i] - sigma * mu;
            }
            self.newton(qp, set);
            let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
            if !(finite(&self.dx) && finite(&self.dlam) && finite(&self.ds) && finite(&self.dz)) {
                return almost.ok_or_else(|| QpError("stagewise: the Newton step is not finite".into()));
            }
            let alpha = (set.step_fraction * max_step(&self.s, &self.ds).min(max_step(&self.z, &self.dz))).min(1.0);
            for (v, d) in self.x.iter_mut().zip(&self.dx) {
                *v += alpha * d;
            }
            for (v, d) in self.lam.iter_mut().zip(&self.dlam) {
                *v += alpha * d;
            }
            for (v, d) in self.s.iter_mut().zip(&self.ds) {
                *v += alpha * d;
            }
            for (v, d) in self.z.iter_mut().zip(&self.dz) {
                *v += alpha * d;
            }
        }
        unreachable!("the last pass of the loop returns")
    }

    /// The solution in the sparse form's layout and row order.
    pub(super) fn solution(&self, qp: &StageQp, iterations: u32) -> QpSolution {
        let (o_sp, _, _, o_u, o_l, _) = self.segments();
        let nd = self.nd;
        let mut x = self.x.clone();
        let mut y_in = vec![0.0; self.mc + (o_u - o_sp) + 2 * nd];
        y_in[..o_u].copy_from_slice(&self.z[..o_u]);
        for (k, st) in qp.stages.iter().enumerate() {
            for l in 0..st.nz {
                let (i, c) = (self.off[k] + l, qp.column(k, l));
                x[c] = self.x[i];
                y_in[o_u + 2 * c] = self.z[o_u + i];
                y_in[o_u + 2 * c + 1] = self.z[o_l + i];
            }
        }
        QpSolution { x, y_eq: self.lam.clone(), y_in, iterations }
    }
}

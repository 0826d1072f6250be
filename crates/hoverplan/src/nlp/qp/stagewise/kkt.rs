//! The Newton step's linear algebra. With the inequality slacks and multipliers eliminated and
//! the ℓ1 slacks folded into diagonals, each step solves
//!
//! [Φ Eᵀ; E −D] [Δd; Δλ] = [r_d; r_λ],
//!
//! Φ = H + Gᵀ W G + the box's barrier weights (W the rows' weights z/s, an elastic row's
//! combined with its slack's as W_r W_t / (W_r + W_t)), E the defect rows, D the elastic
//! defects' 1/W⁺ + 1/W⁻. Ordered by stage, block k = (z_k, λ_k) couples only with block k + 1,
//! through the −I of dy_k in defect k and the rows of stage k that touch the next knot: the
//! matrix is block tridiagonal and quasi-definite (Φ positive definite, −D − δ negative), so a
//! forward block elimination, one 23 × 23 LDLᵀ per stage without pivoting, factors it exactly.
//! Without rows on the next knot this is the Riccati recursion run forward: what block k passes
//! to block k + 1 is the cost-to-arrive's Hessian on dy_k, (D_k + δ + E_k Φ̂_k⁻¹ E_kᵀ)⁻¹.

use super::super::stage::{StageQp, NU, NX, NZ};
use super::dense::{backward, dot, dot_row, forward, ldl_kkt, NB};
use super::workspace::Workspace;
use super::StagewiseSettings;

impl Workspace {
    /// Φ_k, the couplings and D_k from the current weights `w` (Φ, coupling and D unregularized).
    pub(super) fn assemble(&mut self, qp: &StageQp) {
        let (o_sp, o_sm, o_t, o_u, o_l, _) = self.segments();
        for (k, st) in qp.stages.iter().enumerate() {
            let (nz, off) = (st.nz, self.off[k]);
            let phi = &mut self.phi[k];
            for p in 0..nz {
                for q in 0..nz {
                    phi[p * NB + q] = st.hess[p * nz + q];
                }
                phi[p * NB + p] += self.w[o_u + off + p] + self.w[o_l + off + p];
            }
            if self.cross[k] {
                self.coup[k][..NX * NB].fill(0.0);
            }
            for r in 0..NX {
                self.dk[k][r] =
                    if self.ms > 0 { 1.0 / self.w[o_sp + NX * k + r] + 1.0 / self.w[o_sm + NX * k + r] } else { 0.0 };
            }
        }
        for r in 0..self.mc {
            let k = self.row_stage[r];
            let nz = self.nz[k];
            let wt = match self.row_t[r] {
                usize::MAX => self.w[r],
                t => {
                    let (wr, ws) = (self.w[r], self.w[o_t + t]);
                    wr * ws / (wr + ws)
                }
            };
            let g = &self.row_g[r];
            let phi = &mut self.phi[k];
            for p in 0..nz {
                let gp = wt * g[p];
                if gp != 0.0 {
                    for q in 0..nz {
                        phi[p * NB + q] += gp * g[q];
                    }
                }
            }
            if self.cross[k] {
                // The next knot's part: its own block on dy_k (stage k + 1's first 10) and the
                // coupling with z_k.
                let coup = &mut self.coup[k];
                for a in 0..NX {
                    let ga = wt * g[nz + a];
                    if ga != 0.0 {
                        for q in 0..nz {
                            coup[a * NB + q] += ga * g[q];
                        }
                    }
                }
                let next = &mut self.phi[k + 1];
                for a in 0..NX {
                    let ga = wt * g[nz + a];
                    if ga != 0.0 {
                        for b in 0..NX {
                            next[a * NB + b] += ga * g[nz + b];
                        }
                    }
                }
            }
        }
    }

    /// Factors the block-tridiagonal system with Φ + `reg_primal` I and D + `reg_dual` I.
    /// Returns how many pivots were replaced (dynamic regularization).
    pub(super) fn factor(&mut self, qp: &StageQp, set: &StagewiseSettings) -> usize {
        let mut replaced = 0;
        for (k, st) in qp.stages.iter().enumerate() {
            let nz = st.nz;
            let nb = nz + NX;
            // Block k = [Φ_k, E_kᵀ; E_k, −D_k] (lower triangle), minus what block k − 1 passed on
            // (`carry[k]`, on dy_{k−1}: z_k's first NX).
            let f = &mut self.fac[k];
            let phi = &self.phi[k];
            for p in 0..nz {
                f[p][..=p].copy_from_slice(&phi[p * NB..p * NB + p + 1]);
                f[p][p] += set.reg_primal;
            }
            if k > 0 {
                for (row, c) in f.iter_mut().zip(&self.carry[k]) {
                    for (x, v) in row.iter_mut().zip(c) {
                        *x -= v;
                    }
                }
            }
            for r in 0..NX {
                let row = &mut f[nz + r];
                row[..nz].copy_from_slice(&st.jac[r * nz..(r + 1) * nz]);
                row[nz..nz + r].fill(0.0);
                row[nz + r] = -(self.dk[k][r] + set.reg_dual);
            }
            for row in f[nb..].iter_mut() {
                row.fill(0.0);
            }
            replaced += match nz {
                NZ => ldl_kkt::<NZ>(f, &mut self.dfac[k], set.pivot_min, set.pivot_reg),
                // The first stage: z_1 = u_1.
                _ => ldl_kkt::<NU>(f, &mut self.dfac[k], set.pivot_min, set.pivot_reg),
            };
            if k + 1 == self.n {
                break;
            }
            // Pass on C̄ M⁻¹ C̄ᵀ, C̄ = [coupling | −I] the rows of dy_k: with Y = L⁻¹ C̄ᵀ (nb × NX,
            // by rows) it is Yᵀ D⁻¹ Y. Without a coupling Y's first nz rows vanish.
            let from = if self.cross[k] { 0 } else { nz };
            let mut y = [[0.0; NX]; NB];
            if self.cross[k] {
                for (q, yq) in y[..nz].iter_mut().enumerate() {
                    for (a, v) in yq.iter_mut().enumerate() {
                        *v = self.coup[k][a * NB + q];
                    }
                }
            }
            for a in 0..NX {
                y[nz + a][a] = -1.0;
            }
            let f = &self.fac[k];
            for i in from + 1..nb {
                let mut yi = y[i];
                for (l, yj) in f[i][from..i].iter().zip(&y[from..i]) {
                    for (v, w) in yi.iter_mut().zip(yj) {
                        *v -= l * w;
                    }
                }
                y[i] = yi;
            }
            // D⁻¹ Y, kept: its transpose is the factor's sub-diagonal block L_{k+1,k}
            // (L_{k+1,k} D_k L_kᵀ = C̄_k), which the solves apply instead of solving with block k
            // a second time.
            let d = &self.dfac[k];
            let mut carry = [[0.0; NB]; NX];
            let lsub = &mut self.lsub[k];
            for j in from..nb {
                let mut yd = y[j];
                for v in yd.iter_mut() {
                    *v /= d[j];
                }
                for (row, ya) in carry.iter_mut().zip(&y[j]) {
                    for (c, w) in row.iter_mut().zip(&yd) {
                        *c += ya * w;
                    }
                }
                lsub[j] = yd;
            }
            self.carry[k + 1] = carry;
            self.lfrom[k] = from;
        }
        self.regularized = replaced > 0;
        replaced
    }

    /// Solves the factored system L D Lᵀ for the right-hand side (`rhs_d`, `rhs_l`) into
    /// (`sol_d`, `sol_l`): L is block lower bidiagonal, its diagonal blocks the stages' unit
    /// lower factors L_k and its sub-diagonal blocks L_{k+1,k} (`lsub`), so each stage takes one
    /// forward and one backward triangular sweep.
    pub(super) fn solve_factored(&mut self) {
        let n = self.n;
        // Forward: w_k = L_k⁻¹ (r_k − L_{k,k−1} w_{k−1}).
        for k in 0..n {
            let (nz, off) = (self.nz[k], self.off[k]);
            let nb = nz + NX;
            let mut v = [0.0; NB];
            v[..nz].copy_from_slice(&self.rhs_d[off..off + nz]);
            v[nz..nb].copy_from_slice(&self.rhs_l[NX * k..NX * (k + 1)]);
            if k > 0 {
                let (pb, from) = (self.nz[k - 1] + NX, self.lfrom[k - 1]);
                let (prev, sub) = (&self.u[k - 1], &self.lsub[k - 1]);
                for (p, row) in prev[from..pb].iter().zip(&sub[from..pb]) {
                    for (va, l) in v.iter_mut().zip(row) {
                        *va -= l * p;
                    }
                }
            }
            forward(&self.fac[k], nb, &mut v);
            self.u[k] = v;
        }
        // Backward: x_k = L_k⁻ᵀ (D_k⁻¹ w_k − L_{k+1,k}ᵀ x_{k+1}), where L_{k+1,k} acts on the
        // next block's first NX entries (dy_k).
        let mut next = [0.0; NX];
        for k in (0..n).rev() {
            let (nz, off) = (self.nz[k], self.off[k]);
            let nb = nz + NX;
            let mut x = self.u[k];
            for (xj, d) in x[..nb].iter_mut().zip(&self.dfac[k]) {
                *xj /= d;
            }
            if k + 1 < n {
                let (from, sub) = (self.lfrom[k], &self.lsub[k]);
                for (xj, row) in x[from..nb].iter_mut().zip(&sub[from..nb]) {
                    *xj -= dot_row(row, &next);
                }
            }
            backward(&self.fac[k], nb, &mut x);
            self.sol_d[off..off + nz].copy_from_slice(&x[..nz]);
            self.sol_l[NX * k..NX * (k + 1)].copy_from_slice(&x[nz..nb]);
            next.copy_from_slice(&x[..NX]);
        }
    }

    /// (res_d, res_l) = (rhs_d, rhs_l) − K (sol_d, sol_l), K the unregularized system.
    pub(super) fn kkt_residual(&mut self, qp: &StageQp) {
        let n = self.n;
        self.res_d.copy_from_slice(&self.rhs_d);
        self.res_l.copy_from_slice(&self.rhs_l);
        for (k, st) in qp.stages.iter().enumerate() {
            let (nz, off) = (st.nz, self.off[k]);
            let lk = &self.sol_l[NX * k..NX * (k + 1)];
            for p in 0..nz {
                let mut v = dot(&self.phi[k][p * NB..p * NB + nz], &self.sol_d[off..off + nz]);
                v += (0..NX).map(|r| st.jac[r * nz + p] * lk[r]).sum::<f64>();
                self.res_d[off + p] -= v;
            }
            for r in 0..NX {
                let mut v: f64 = (0..nz).map(|l| st.jac[r * nz + l] * self.sol_d[off + l]).sum();
                v -= self.dk[k][r] * lk[r];
                if k + 1 < n {
                    v -= self.sol_d[self.off[k + 1] + r];
                }
                self.res_l[NX * k + r] -= v;
            }
            if k + 1 < n {
                // dy_k's rows: −λ_k, and the coupling with z_k both ways.
                let next = self.off[k + 1];
                for a in 0..NX {
                    self.res_d[next + a] += lk[a];
                }
                if self.cross[k] {
                    for a in 0..NX {
                        let ca: f64 = (0..nz).map(|q| self.coup[k][a * NB + q] * self.sol_d[off + q]).sum();
                        self.res_d[next + a] -= ca;
                        let xa = self.sol_d[next + a];
                        for q in 0..nz {
                            self.res_d[off + q] -= self.coup[k][a * NB + q] * xa;
                        }
                    }
                }
            }
        }
    }

    /// Solves K (sol_d, sol_l) = (rhs_d, rhs_l) with the factorization, refined
    /// `set.refinement_steps` times on the unregularized system when the factorization replaced
    /// a pivot (it is then not the system's own; otherwise it is, but for the static
    /// regularization, and refining moved nothing measurable).
    pub(super) fn solve_reduced_system(&mut self, qp: &StageQp, set: &StagewiseSettings) {
        self.solve_factored();
        let steps = if self.regularized { set.refinement_steps } else { 0 };
        for _ in 0..steps {
            self.kkt_residual(qp);
            // The correction solves K c = residual; the solution so far waits in cor_*.
            std::mem::swap(&mut self.sol_d, &mut self.cor_d);
            std::mem::swap(&mut self.sol_l, &mut self.cor_l);
            std::mem::swap(&mut self.rhs_d, &mut self.res_d);
            std::mem::swap(&mut self.rhs_l, &mut self.res_l);
            self.solve_factored();
            std::mem::swap(&mut self.rhs_d, &mut self.res_d);
            std::mem::swap(&mut self.rhs_l, &mut self.res_l);
            for (s, c) in self.sol_d.iter_mut().zip(&self.cor_d) {
                *s += c;
            }
            for (s, c) in self.sol_l.iter_mut().zip(&self.cor_l) {
                *s += c;
            }
        }
    }
}

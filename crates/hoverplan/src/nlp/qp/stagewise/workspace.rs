//! [`Workspace`]: the stagewise solver's arrays, sized on a QP and reused by every later QP
//! that fits (no allocation while the interior point iterates), and the structured products
//! with the QP's matrices.
//!
//! Primal variables: d in stage layout (stage k's z at `off[k]`), then the slacks s⁺, s⁻ (10
//! per stage, elastic QPs only) and t (one per elastic collision row). Inequality rows, each
//! with a slack s ≥ 0 and a multiplier z ≥ 0 (G x + s = h): the collision rows, then −v ≤ 0 for
//! every slack variable v (s⁺, s⁻, t), then d ≤ upper and −d ≤ lower in stage layout.

use super::super::stage::{StageQp, NX};
use super::dense::{Block, Factor, NB};

/// The interior point's arrays.
#[derive(Debug, Default)]
pub(super) struct Workspace {
    /// N.
    pub(super) n: usize,
    /// Number of d variables.
    pub(super) nd: usize,
    /// Slacks on the defects (10 N each of s⁺, s⁻; 0 with hard defects).
    pub(super) ms: usize,
    /// Elastic collision rows (slacks t).
    pub(super) nt: usize,
    /// Collision rows.
    pub(super) mc: usize,
    /// Per stage: z's size and offset in d, the first collision row, whether a row of the
    /// stage touches the next knot.
    pub(super) nz: Vec<usize>,
    pub(super) off: Vec<usize>,
    pub(super) row0: Vec<usize>,
    pub(super) cross: Vec<bool>,
    /// Per collision row: its dense gradient on (z_k, dy_k), its stage, its slack t's index
    /// (`usize::MAX`: hard).
    pub(super) row_g: Vec<[f64; NB]>,
    pub(super) row_stage: Vec<usize>,
    pub(super) row_t: Vec<usize>,
    /// Per t: its row.
    pub(super) t_row: Vec<usize>,
    /// The right-hand side h of every inequality row.
    pub(super) h: Vec<f64>,
    /// The linear cost of every primal variable.
    pub(super) q: Vec<f64>,
    /// The iterate: primal x, defect multipliers λ, inequality slacks s and multipliers z.
    pub(super) x: Vec<f64>,
    pub(super) lam: Vec<f64>,
    pub(super) s: Vec<f64>,
    pub(super) z: Vec<f64>,
    /// A Newton direction (affine, then combined).
    pub(super) dx: Vec<f64>,
    pub(super) dlam: Vec<f64>,
    pub(super) ds: Vec<f64>,
    pub(super) dz: Vec<f64>,
    /// Residuals: dual r_d (primal space), equality r_p, inequality r_g, complementarity r_c.
    pub(super) rd: Vec<f64>,
    pub(super) rp: Vec<f64>,
    pub(super) rg: Vec<f64>,
    pub(super) rc: Vec<f64>,
    /// Barrier weights z / s, and ξ = (z r_g − r_c) / s.
    pub(super) w: Vec<f64>,
    pub(super) xi: Vec<f64>,
    /// Scratch in primal space, in the equality space, in the inequality space.
    pub(super) px: Vec<f64>,
    pub(super) pl: Vec<f64>,
    pub(super) pg: Vec<f64>,
    /// The reduced system's right-hand side and solution (d and λ), and a refinement residual.
    pub(super) rhs_d: Vec<f64>,
    pub(super) rhs_l: Vec<f64>,
    pub(super) sol_d: Vec<f64>,
    pub(super) sol_l: Vec<f64>,
    pub(super) res_d: Vec<f64>,
    pub(super) res_l: Vec<f64>,
    /// The solution while iterative refinement computes its correction.
    pub(super) cor_d: Vec<f64>,
    pub(super) cor_l: Vec<f64>,
    /// Per stage: Φ_k (nz × nz, stride NB), the coupling of the next knot's rows with z_k
    /// (10 × nz, stride NB), the equality block's diagonal D_k, the factor of the block
    /// (z_k, λ_k) after the previous stage's elimination.
    pub(super) phi: Vec<Block>,
    pub(super) coup: Vec<Block>,
    pub(super) dk: Vec<[f64; NX]>,
    pub(super) fac: Vec<Factor>,
    /// Per stage: the factor's pivots D, and what the previous stage's elimination passed on
    /// to dy_{k−1} (rows of NB, NX × NX used).
    pub(super) dfac: Vec<[f64; NB]>,
    pub(super) carry: Vec<[[f64; NB]; NX]>,
    /// Per stage but the last: the factor's sub-diagonal block L_{k+1,k} as NX rows (nonzero
    /// from row `lfrom[k]` on, by rows of the stage's block: 0 when a row of the stage touches the next knot, nz otherwise).
    pub(super) lsub: Vec<[[f64; NX]; NB]>,
    pub(super) lfrom: Vec<usize>,
    /// The last factorization replaced a pivot (dynamic regularization).
    pub(super) regularized: bool,
    /// Per stage, a block vector for the sweeps.
    pub(super) u: Vec<[f64; NB]>,
}

impl Workspace {
    /// Offsets of the inequality segments: s⁺ bounds, s⁻ bounds, t bounds, upper, lower; and
    /// the row count.
    pub(super) fn segments(&self) -> (usize, usize, usize, usize, usize, usize) {
        let o_sp = self.mc;
        let o_sm = o_sp + self.ms;
        let o_t = o_sm + self.ms;
        let o_u = o_t + self.nt;
        let o_l = o_u + self.nd;
        (o_sp, o_sm, o_t, o_u, o_l, o_l + self.nd)
    }

    /// Primal variables: d, s⁺, s⁻, t.
    pub(super) fn nx(&self) -> usize {
        self.nd + 2 * self.ms + self.nt
    }

    /// Loads `qp`'s structure: sizes every array (growing them only when `qp` is larger than
    /// any before) and fills the rows, h and q.
    pub(super) fn load(&mut self, qp: &StageQp) {
        let n = qp.n_stages();
        self.n = n;
        self.nd = qp.dim();
        self.ms = if qp.hard_defects { 0 } else { NX * n };
        self.mc = qp.collision_rows();
        self.nt = qp.elastic_rows();
        let (nx, ne) = (self.nx(), NX * n);
        let m = self.segments().5;
        for v in [&mut self.nz, &mut self.off, &mut self.row0] {
            v.resize(n + 1, 0);
        }
        self.cross.resize(n, false);
        self.row_g.resize(self.mc, [0.0; NB]);
        self.row_stage.resize(self.mc, 0);
        self.row_t.resize(self.mc, 0);
        self.t_row.resize(self.nt, 0);
        for v in [&mut self.q, &mut self.x, &mut self.dx, &mut self.rd, &mut self.px] {
            v.resize(nx, 0.0);
        }
        for v in [
            &mut self.lam,
            &mut self.dlam,
            &mut self.rp,
            &mut self.pl,
            &mut self.rhs_l,
            &mut self.sol_l,
            &mut self.res_l,
            &mut self.cor_l,
        ] {
            v.resize(ne, 0.0);
        }
        for v in [&mut self.rhs_d, &mut self.sol_d, &mut self.res_d, &mut self.cor_d] {
            v.resize(self.nd, 0.0);
        }
        for v in [
            &mut self.h,
            &mut self.s,
            &mut self.z,
            &mut self.ds,
            &mut self.dz,
            &mut self.rg,
            &mut self.rc,
            &mut self.w,
            &mut self.xi,
            &mut self.pg,
        ] {
            v.resize(m, 0.0);
        }
        for v in [&mut self.phi, &mut self.coup] {
            v.resize(n, [0.0; NB * NB]);
        }
        self.fac.resize(n, [[0.0; NB]; NB]);
        self.dfac.resize(n, [0.0; NB]);
        self.carry.resize(n, [[0.0; NB]; NX]);
        self.dk.resize(n, [0.0; NX]);
        self.u.resize(n, [0.0; NB]);
        self.lsub.resize(n, [[0.0; NX]; NB]);
        self.lfrom.resize(n, 0);

        let (o_sp, _, o_t, o_u, o_l, _) = self.segments();
        let (mut off, mut row, mut t) = (0, 0, 0);
        for (k, st) in qp.stages.iter().enumerate() {
            self.nz[k] = st.nz;
            self.off[k] = off;
            self.row0[k] = row;
            self.cross[k] = false;
            for l in 0..st.nz {
                self.q[off + l] = st.grad[l];
                self.h[o_u + off + l] = st.upper[l];
                self.h[o_l + off + l] = st.lower[l];
            }
            for r in &st.rows {
                let g = &mut self.row_g[row];
                g.fill(0.0);
                for &(l, v) in &r.grad {
                    g[l] += v;
                    if l >= st.nz {
                        self.cross[k] = true;
                    }
                }
                self.row_stage[row] = k;
                self.h[row] = -r.value;
                if r.elastic {
                    self.row_t[row] = t;
                    self.t_row[t] = row;
                    t += 1;
                } else {
                    self.row_t[row] = usize::MAX;
                }
                row += 1;
            }
            off += st.nz;
        }
        self.nz[n] = 0;
        self.off[n] = off;
        self.row0[n] = row;
        self.q[self.nd..].fill(qp.rho);
        self.h[o_sp..o_u].fill(0.0);
        debug_assert_eq!(o_t + self.nt, o_u);
    }

    /// g_r · v over the row's stage (and the next knot).
    pub(super) fn row_dot(&self, r: usize, v: &[f64]) -> f64 {
        let k = self.row_stage[r];
        let (nz, off) = (self.nz[k], self.off[k]);
        let g = &self.row_g[r];
        let mut a: f64 = (0..nz).map(|l| g[l] * v[off + l]).sum();
        if self.cross[k] {
            let next = self.off[k + 1];
            a += (0..NX).map(|l| g[nz + l] * v[next + l]).sum::<f64>();
        }
        a
    }

    /// out = G v (v in primal space, out in inequality space).
    pub(super) fn g_times(&self, v: &[f64], out: &mut [f64]) {
        let (o_sp, o_sm, o_t, o_u, o_l, _) = self.segments();
        let (nd, ms) = (self.nd, self.ms);
        for r in 0..self.mc {
            let mut a = self.row_dot(r, v);
            if self.row_t[r] != usize::MAX {
                a -= v[nd + 2 * ms + self.row_t[r]];
            }
            out[r] = a;
        }
        for j in 0..2 * ms + self.nt {
            out[o_sp + j] = -v[nd + j];
        }
        debug_assert_eq!(o_sm + ms + self.nt, o_u);
        let _ = o_t;
        for c in 0..nd {
            out[o_u + c] = v[c];
            out[o_l + c] = -v[c];
        }
    }

    /// out += Gᵀ y (y in inequality space).
    pub(super) fn gt_times_add(&self, y: &[f64], out: &mut [f64]) {
        let (o_sp, _, _, o_u, o_l, _) = self.segments();
        let (nd, ms) = (self.nd, self.ms);
        for r in 0..self.mc {
            let k = self.row_stage[r];
            let (nz, off) = (self.nz[k], self.off[k]);
            let g = &self.row_g[r];
            let yr = y[r];
            for l in 0..nz {
                out[off + l] += g[l] * yr;
            }
            if self.cross[k] {
                let next = self.off[k + 1];
                for l in 0..NX {
                    out[next + l] += g[nz + l] * yr;
                }
            }
            if self.row_t[r] != usize::MAX {
                out[nd + 2 * ms + self.row_t[r]] -= yr;
            }
        }
        for j in 0..2 * ms + self.nt {
            out[nd + j] -= y[o_sp + j];
        }
        for c in 0..nd {
            out[c] += y[o_u + c] - y[o_l + c];
        }
    }

    /// out += P v (P: the stage blocks H_k on d).
    pub(super) fn p_times_add(&self, qp: &StageQp, v: &[f64], out: &mut [f64]) {
        for (k, st) in qp.stages.iter().enumerate() {
            let (nz, off) = (st.nz, self.off[k]);
            for p in 0..nz {
                let row = &st.hess[p * nz..(p + 1) * nz];
                out[off + p] += row.iter().zip(&v[off..off + nz]).map(|(a, b)| a * b).sum::<f64>();
            }
        }
    }

    /// out = A v (the defect rows: [A_k B_k] z_k − dy_k − s⁺_k + s⁻_k).
    pub(super) fn a_times(&self, qp: &StageQp, v: &[f64], out: &mut [f64]) {
        let (nd, ms) = (self.nd, self.ms);
        for (k, st) in qp.stages.iter().enumerate() {
            let (nz, off) = (st.nz, self.off[k]);
            for r in 0..NX {
                let row = &st.jac[r * nz..(r + 1) * nz];
                let mut a: f64 = row.iter().zip(&v[off..off + nz]).map(|(a, b)| a * b).sum();
                if k + 1 < self.n {
                    a -= v[self.off[k + 1] + r];
                }
                if ms > 0 {
                    a += v[nd + ms + NX * k + r] - v[nd + NX * k + r];
                }
                out[NX * k + r] = a;
            }
        }
    }

    /// out += Aᵀ y.
    pub(super) fn at_times_add(&self, qp: &StageQp, y: &[f64], out: &mut [f64]) {
        let (nd, ms) = (self.nd, self.ms);
        for (k, st) in qp.stages.iter().enumerate() {
            let (nz, off) = (st.nz, self.off[k]);
            let yk = &y[NX * k..NX * (k + 1)];
            for r in 0..NX {
                let row = &st.jac[r * nz..(r + 1) * nz];
                for l in 0..nz {
                    out[off + l] += row[l] * yk[r];
                }
            }
            if k + 1 < self.n {
                let next = self.off[k + 1];
                for r in 0..NX {
                    out[next + r] -= yk[r];
                }
            }
            if ms > 0 {
                for r in 0..NX {
                    out[nd + NX * k + r] -= yk[r];
                    out[nd + ms + NX * k + r] += yk[r];
                }
            }
        }
    }
}

//! [`StageQp`]: the SQP's QP subproblem in the stage structure of multiple shooting, the one
//! form both backends read (the stagewise solver directly, clarabel through
//! [`StageQp::to_sparse`]), so both provably solve the same QP.
//!
//! The unknowns are the step d in x = [u_1 … u_N, y_1 … y_{N−1}] and the ℓ1 slacks. Stage
//! i = 1..N owns z_i = (dy_{i−1}, du_i) (13 variables; 3 at i = 1, where y_0 is fixed): every
//! column of d belongs to exactly one stage. The QP is
//!
//! min ½ Σ z_iᵀ H_i z_i + g_iᵀ z_i + ρ Σ (s⁺ + s⁻ + t) subject to
//! - defects: h_i + [A_i B_i] z_i − dy_i = s⁺_i − s⁻_i (no dy_i at i = N; s± = 0 when hard),
//! - collision rows of stage i: c_r + G_r (z_i, dy_i) ≤ t_r (a row may touch the next knot
//!   dy_i: the paper's knot chords and flown mode's gap rows do; t_r only for elastic rows),
//! - s±, t ≥ 0, and −lower ≤ z_i ≤ upper (the box intersected with the trust region).

use super::Qp;
use serde::{Deserialize, Serialize};

/// State dimension (a knot y).
pub const NX: usize = 10;
/// Control dimension (u).
pub const NU: usize = 3;
/// The largest stage: z = (y, u).
pub const NZ: usize = NX + NU;

/// One linearized collision row of a stage: `value + grad · (z_i, dy_i) ≤ t` (t only when
/// `elastic`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRow {
    /// c at the iterate.
    pub value: f64,
    /// Sparse gradient in the stage's local columns: 0..nz for z_i, nz..nz + 10 for dy_i (the
    /// next knot, only at stages i < N), in the SQP's order.
    pub grad: Vec<(usize, f64)>,
    /// Has an ℓ1 slack t (rows violated at the iterate).
    pub elastic: bool,
}

/// One stage i of the QP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpStage {
    /// Number of variables of z_i: 13, or 3 at i = 1.
    pub nz: usize,
    /// H_i, nz × nz row-major, symmetric.
    pub hess: Vec<f64>,
    /// Which upper-triangle entries of H_i the SQP's triplets named (zeros included): the
    /// pattern the sparse form keeps, so that clarabel sees exactly today's matrix.
    pub hess_pattern: Vec<bool>,
    /// g_i, the cost gradient on z_i.
    pub grad: Vec<f64>,
    /// [A_i B_i], 10 × nz row-major: the defect's Jacobian in z_i.
    pub jac: Vec<f64>,
    /// h_i, the defect at the iterate.
    pub defect: [f64; NX],
    /// The collision rows, in the SQP's order.
    pub rows: Vec<StageRow>,
    /// z_i ≤ upper.
    pub upper: Vec<f64>,
    /// −z_i ≤ lower.
    pub lower: Vec<f64>,
}

/// The SQP's QP in stage form (see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageQp {
    /// The stages 1..N.
    pub stages: Vec<QpStage>,
    /// The ℓ1 penalty ρ of the slacks.
    pub rho: f64,
    /// Defects are equalities without slacks (the QP can then be infeasible).
    pub hard_defects: bool,
    /// Seconds the solver may take (none: no limit); running out is an error.
    #[serde(skip)]
    pub time_limit: Option<f64>,
}

/// Where column c of x lives: (stage index 0-based, local column in z).
fn locate(n_stages: usize, c: usize) -> (usize, usize) {
    if c < NU * n_stages {
        let i = c / NU;
        (i, if i == 0 { c % NU } else { NX + c % NU })
    } else {
        let j = (c - NU * n_stages) / NX; // knot y_{j+1}, in stage j + 2 (index j + 1)
        (j + 1, (c - NU * n_stages) % NX)
    }
}

/// Column of x of stage `k`'s (0-based) local column `l` of z.
fn column(n_stages: usize, k: usize, l: usize) -> usize {
    if k == 0 {
        l
    } else if l >= NX {
        NU * k + l - NX
    } else {
        NU * n_stages + NX * (k - 1) + l
    }
}

/// A collision row as the SQP holds it: its value, its interval (1-based) and its sparse
/// gradient in x's columns.
pub type SqpRow<'a> = (f64, usize, &'a [(usize, f64)]);

/// The SQP's QP data in x's columns, from which [`StageQp::build`] gathers the stages.
#[derive(Debug, Clone, Copy)]
pub struct SqpQpData<'a> {
    /// N.
    pub n_stages: usize,
    /// Upper-triangle Hessian triplets (repeated entries add, in order).
    pub hess: &'a [(usize, usize, f64)],
    /// ∇J.
    pub cost_grad: &'a [f64],
    /// The 10 N defects.
    pub defects: &'a [f64],
    /// Their Jacobian as triplets (row, column, value).
    pub defect_jac: &'a [(usize, usize, f64)],
    /// The collision rows: value, interval (1-based), sparse gradient in x's columns.
    pub rows: &'a [SqpRow<'a>],
    /// The iterate.
    pub x: &'a [f64],
    /// The variable bounds (lo, hi).
    pub bounds: (&'a [f64], &'a [f64]),
    /// The trust region: the scales and the radius.
    pub trust: (&'a [f64], f64),
}

impl StageQp {
    /// Gathers the SQP's QP into stages: only rows violated at x (c > 0) get a slack; with
    /// `hard_defects` the defects have none.
    ///
    /// # Panics
    /// If the data does not have the shape of the multiple-shooting transcription: a Hessian
    /// entry coupling two stages, a defect entry outside z_i and −dy_i, a collision row outside
    /// its interval's z_i and dy_i, or rows not in the order of their intervals.
    pub fn build(data: &SqpQpData<'_>, rho: f64, hard_defects: bool) -> StageQp {
        let n = data.n_stages;
        let dim = 13 * n - 10;
        assert_eq!(data.x.len(), dim, "x has N_opt = 13 N − 10 entries");
        let (lo, hi) = data.bounds;
        let (scales, radius) = data.trust;
        let mut stages: Vec<QpStage> = (0..n)
            .map(|k| {
                let nz = if k == 0 { NU } else { NZ };
                QpStage {
                    nz,
                    hess: vec![0.0; nz * nz],
                    hess_pattern: vec![false; nz * nz],
                    grad: vec![0.0; nz],
                    jac: vec![0.0; NX * nz],
                    defect: std::array::from_fn(|r| data.defects[NX * k + r]),
                    rows: Vec::new(),
                    upper: vec![0.0; nz],
                    lower: vec![0.0; nz],
                }
            })
            .collect();
        for &(r, c, v) in data.hess {
            let ((kr, lr), (kc, lc)) = (locate(n, r), locate(n, c));
            assert_eq!(kr, kc, "Hessian entry ({r}, {c}) couples stages {} and {}", kr + 1, kc + 1);
            let st = &mut stages[kr];
            let (p, q) = (lr.min(lc), lr.max(lc));
            let e = p * st.nz + q;
            if st.hess_pattern[e] {
                st.hess[e] += v;
            } else {
                st.hess[e] = v;
                st.hess_pattern[e] = true;
            }
            st.hess[q * st.nz + p] = st.hess[e];
        }
        for c in 0..dim {
            let (k, l) = locate(n, c);
            let st = &mut stages[k];
            st.grad[l] = data.cost_grad[c];
            st.upper[l] = (hi[c] - data.x[c]).min(radius * scales[c]);
            st.lower[l] = (data.x[c] - lo[c]).min(radius * scales[c]);
        }
        for &(r, c, v) in data.defect_jac {
            let k = r / NX;
            let (kc, l) = locate(n, c);
            if kc == k {
                let nz = stages[k].nz;
                stages[k].jac[(r % NX) * nz + l] = v;
            } else {
                assert!(kc == k + 1 && l == r % NX && v == -1.0, "defect entry ({r}, {c}, {v}) is not −dy_i");
            }
        }
        let mut last = 1;
        for &(value, interval, grad) in data.rows {
            assert!(interval >= last && interval <= n, "collision rows in the order of their intervals");
            last = interval;
            let k = interval - 1;
            let nz = stages[k].nz;
            let grad = grad
                .iter()
                .map(|&(c, g)| {
                    let (kc, l) = locate(n, c);
                    let local = if kc == k {
                        l
                    } else {
                        assert!(kc == k + 1 && l < NX, "row of interval {interval} touches column {c}");
                        nz + l
                    };
                    (local, g)
                })
                .collect();
            stages[k].rows.push(StageRow { value, grad, elastic: value > 0.0 });
        }
        StageQp { stages, rho, hard_defects, time_limit: None }
    }

    /// N.
    pub fn n_stages(&self) -> usize {
        self.stages.len()
    }

    /// The number of d's variables, 13 N − 10.
    pub fn dim(&self) -> usize {
        self.stages.iter().map(|s| s.nz).sum()
    }

    /// The number of collision rows.
    pub fn collision_rows(&self) -> usize {
        self.stages.iter().map(|s| s.rows.len()).sum()
    }

    /// The number of elastic collision rows (slacks t).
    pub fn elastic_rows(&self) -> usize {
        self.stages.iter().flat_map(|s| &s.rows).filter(|r| r.elastic).count()
    }

    /// The column of x of stage `k`'s (0-based) local column `l` (l ≥ nz: the next knot's).
    pub fn column(&self, k: usize, l: usize) -> usize {
        let nz = self.stages[k].nz;
        if l < nz {
            column(self.n_stages(), k, l)
        } else {
            column(self.n_stages(), k + 1, l - nz)
        }
    }

    /// The QP's objective at a point of the sparse form's layout (d, s⁺, s⁻, t).
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.dim();
        let mut f = 0.0;
        for (k, st) in self.stages.iter().enumerate() {
            let z: Vec<f64> = (0..st.nz).map(|l| x[self.column(k, l)]).collect();
            for p in 0..st.nz {
                f += st.grad[p] * z[p];
                for q in 0..st.nz {
                    f += 0.5 * z[p] * st.hess[p * st.nz + q] * z[q];
                }
            }
        }
        f + self.rho * x[n..].iter().sum::<f64>()
    }

    /// The same QP as sparse triplets in (d, s⁺, s⁻, t), the multiplier convention and row
    /// order the SQP reads: equalities are the defects; inequalities the collision rows, then
    /// −v ≤ 0 for each slack v, then for each column of d its upper and its lower bound.
    pub fn to_sparse(&self) -> Qp {
        let n = self.dim();
        let ns = self.n_stages();
        let me = NX * ns;
        let ms = if self.hard_defects { 0 } else { me };
        let mc = self.elastic_rows();
        let (sp, sm, tc) = (n, n + ms, n + 2 * ms);
        let nv = n + 2 * ms + mc;
        let mut qp = Qp { n: nv, q: vec![self.rho; nv], ..Default::default() };
        for (k, st) in self.stages.iter().enumerate() {
            for p in 0..st.nz {
                qp.q[self.column(k, p)] = st.grad[p];
            }
        }
        // P in column order of x, each column's rows ascending: the order does not change the
        // matrix (entries are unique), the pattern is the SQP's.
        for (k, st) in self.stages.iter().enumerate() {
            for p in 0..st.nz {
                for q in p..st.nz {
                    if st.hess_pattern[p * st.nz + q] {
                        let (cp, cq) = (self.column(k, p), self.column(k, q));
                        qp.p.push((cp.min(cq), cp.max(cq), st.hess[p * st.nz + q]));
                    }
                }
            }
        }
        for (k, st) in self.stages.iter().enumerate() {
            for r in 0..NX {
                let row = NX * k + r;
                for l in 0..st.nz {
                    let v = st.jac[r * st.nz + l];
                    if v != 0.0 {
                        qp.a_eq.push((row, self.column(k, l), v));
                    }
                }
                if k + 1 < ns {
                    qp.a_eq.push((row, self.column(k + 1, r), -1.0));
                }
            }
            qp.b_eq.extend(st.defect.iter().map(|h| -h));
        }
        for r in 0..ms {
            qp.a_eq.push((r, sp + r, -1.0));
            qp.a_eq.push((r, sm + r, 1.0));
        }
        let mut row = 0;
        let mut j = 0;
        for (k, st) in self.stages.iter().enumerate() {
            for r in &st.rows {
                qp.a_in.extend(r.grad.iter().map(|&(l, g)| (row, self.column(k, l), g)));
                if r.elastic {
                    qp.a_in.push((row, tc + j, -1.0));
                    j += 1;
                }
                qp.b_in.push(-r.value);
                row += 1;
            }
        }
        for k in n..nv {
            qp.a_in.push((row, k, -1.0));
            qp.b_in.push(0.0);
            row += 1;
        }
        let mut bounds = vec![(0.0, 0.0); n];
        for (k, st) in self.stages.iter().enumerate() {
            for l in 0..st.nz {
                bounds[self.column(k, l)] = (st.upper[l], st.lower[l]);
            }
        }
        for (c, (up, low)) in bounds.into_iter().enumerate() {
            qp.a_in.push((row, c, 1.0));
            qp.b_in.push(up);
            qp.a_in.push((row + 1, c, -1.0));
            qp.b_in.push(low);
            row += 2;
        }
        qp.time_limit = self.time_limit;
        qp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_stages_map_one_to_one() {
        for n in [1, 2, 5] {
            let dim = 13 * n - 10;
            let mut seen = vec![false; dim];
            for k in 0..n {
                let nz = if k == 0 { NU } else { NZ };
                for l in 0..nz {
                    let c = column(n, k, l);
                    assert_eq!(locate(n, c), (k, l));
                    assert!(!seen[c]);
                    seen[c] = true;
                }
            }
            assert!(seen.iter().all(|s| *s));
        }
    }
}

//! The second-order correction of an SQP step (Nocedal & Wright, §18.3).
//!
//! A full step d linearizes the defects: h(x) + A d = 0. At x + d the defects are not zero but
//! O(|d|²), and with the ℓ1 merit this second-order error can cost as much as the step gains in
//! J (the Maratos effect): the ratio of actual to predicted decrease stays near ½, the trust
//! region never grows and the iterates creep, each step restoring the feasibility the last one
//! lost. Measured on CAVE seed 1: 90 iterations, 75 of them in that tail.
//!
//! The correction is the least-change step that removes the defects left at x + d to first
//! order, in the trust region's metric D = diag(scales²):
//! p = −D Aᵀ (A D Aᵀ)⁻¹ h(x + d). A D Aᵀ is block tridiagonal over the shooting intervals (each
//! defect row touches its own interval's u and knots), so a banded Cholesky factorization costs
//! O(rows · band²), far less than a QP solve or an evaluation. The collision rows violated at
//! x + d join their interval's defects (their own second-order error, from the clearance's
//! curvature, is as large), which keeps the system banded.

use super::transcription::Evaluation;
use crate::model::NY;
use std::collections::HashMap;

/// The rows the correction removes the violation of at x + d, in an order that keeps the system
/// banded: per interval, its ten defects, then its collision rows violated at x + d that the QP
/// linearized at x (matched by interval and key; a piece new at x + d has no gradient yet and is
/// left to the next iteration). Returns the triplets of their gradients at x and their values
/// at x + d.
pub fn violated_rows(ev: &Evaluation, trial: &Evaluation) -> (Vec<(usize, usize, f64)>, Vec<f64>) {
    let n = ev.defects.len() / NY;
    let mut grads: HashMap<(usize, u64), &[(usize, f64)]> = HashMap::new();
    for r in &ev.collisions {
        grads.entry((r.interval, r.key)).or_insert(&r.grad);
    }
    let mut by_row: Vec<Vec<(usize, f64)>> = vec![Vec::new(); ev.defects.len()];
    for &(r, c, v) in &ev.defect_jac {
        by_row[r].push((c, v));
    }
    let mut triplets = Vec::new();
    let mut values = Vec::new();
    for i in 1..=n {
        for r in NY * (i - 1)..NY * i {
            triplets.extend(by_row[r].iter().map(|&(c, v)| (values.len(), c, v)));
            values.push(trial.defects[r]);
        }
        for row in trial.collisions.iter().filter(|r| r.interval == i && r.value > 0.0) {
            if let Some(g) = grads.get(&(row.interval, row.key)) {
                triplets.extend(g.iter().map(|&(c, v)| (values.len(), c, v)));
                values.push(row.value);
            }
        }
    }
    (triplets, values)
}

/// The correction p for the defects `h_trial` left at x + d, with `jac` the defect Jacobian at x
/// (triplets over `dim` columns) and `scales` the variable scales. `None` when A D Aᵀ cannot be
/// factorized even with its small diagonal shift, or the correction is not finite.
pub fn correction(jac: &[(usize, usize, f64)], h_trial: &[f64], scales: &[f64], dim: usize) -> Option<Vec<f64>> {
    let m = h_trial.len();
    if m == 0 {
        return Some(vec![0.0; dim]);
    }
    // Rows of A by column, to form A D Aᵀ from each column's outer product.
    let mut by_col: Vec<Vec<(usize, f64)>> = vec![Vec::new(); dim];
    for &(r, c, v) in jac {
        by_col[c].push((r, v));
    }
    let band = by_col
        .iter()
        .filter_map(|col| {
            let lo = col.iter().map(|e| e.0).min()?;
            let hi = col.iter().map(|e| e.0).max()?;
            Some(hi - lo)
        })
        .max()
        .unwrap_or(0);
    let mut banded = Banded::zeros(m, band);
    for (c, col) in by_col.iter().enumerate() {
        let d = scales[c] * scales[c];
        for &(r1, v1) in col {
            for &(r2, v2) in col {
                if r2 <= r1 {
                    banded.add(r1, r2, v1 * v2 * d);
                }
            }
        }
    }
    let w = banded.cholesky_solve(h_trial)?;
    let mut p = vec![0.0; dim];
    for &(r, c, v) in jac {
        p[c] -= scales[c] * scales[c] * v * w[r];
    }
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// The diagonal shift of A D Aᵀ, relative to its largest diagonal entry.
const REGULARIZATION: f64 = 1e-10;

/// A symmetric positive definite band matrix, lower triangle stored row-wise: `a[i][j − i + band]`
/// for i − band ≤ j ≤ i.
struct Banded {
    band: usize,
    a: Vec<Vec<f64>>,
}

impl Banded {
    fn zeros(m: usize, band: usize) -> Self {
        Banded { band, a: vec![vec![0.0; band + 1]; m] }
    }

    /// Adds `v` to entry (i, j), j ≤ i ≤ j + band.
    fn add(&mut self, i: usize, j: usize, v: f64) {
        self.a[i][j + self.band - i] += v;
    }

    /// Factorizes in place (A = L Lᵀ) and solves A w = b; `None` on a pivot that is not clearly
    /// positive.
    fn cholesky_solve(mut self, b: &[f64]) -> Option<Vec<f64>> {
        let (m, band) = (self.a.len(), self.band);
        let at = |a: &Vec<Vec<f64>>, i: usize, j: usize| a[i][j + band - i];
        let scale = (0..m).map(|i| self.a[i][band]).fold(0.0f64, f64::max);
        if !(scale.is_finite() && scale > 0.0) {
            return None;
        }
        // Some rows are dependent by construction: yaw has no control, so its defects over all
        // intervals sum to ψ_N − ψ_0, fixed at zero. A tiny diagonal shift solves such
        // consistent systems in the least-squares sense instead of failing on a zero pivot.
        for row in &mut self.a {
            row[band] += REGULARIZATION * scale;
        }
        for i in 0..m {
            let j0 = i.saturating_sub(band);
            for j in j0..=i {
                let k0 = j0.max(j.saturating_sub(band));
                let mut s = at(&self.a, i, j);
                for k in k0..j {
                    s -= at(&self.a, i, k) * at(&self.a, j, k);
                }
                if j == i {
                    if s.is_nan() || s <= 0.5 * REGULARIZATION * scale {
                        return None;
                    }
                    self.a[i][band] = s.sqrt();
                } else {
                    self.a[i][j + band - i] = s / at(&self.a, j, j);
                }
            }
        }
        let mut w = b.to_vec();
        for i in 0..m {
            for k in i.saturating_sub(band)..i {
                w[i] -= at(&self.a, i, k) * w[k];
            }
            w[i] /= at(&self.a, i, i);
        }
        for i in (0..m).rev() {
            for k in i + 1..(i + band + 1).min(m) {
                w[i] -= at(&self.a, k, i) * w[k];
            }
            w[i] /= at(&self.a, i, i);
        }
        Some(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small wide system with band structure: the correction satisfies A p = −h exactly and is
    /// the minimum-norm such p in the D metric (it lies in the range of D Aᵀ).
    #[test]
    fn the_correction_removes_the_linearized_defects_with_least_change() {
        // 4 rows, 7 columns, each row touching a window of 4 columns.
        let mut jac = Vec::new();
        for r in 0..4 {
            for k in 0..4 {
                let c = r + k;
                jac.push((r, c, ((r * 7 + c * 3) % 5) as f64 - 1.7 + if k == 1 { 3.0 } else { 0.0 }));
            }
        }
        let h = [0.3, -1.2, 0.05, 2.0];
        let scales = [1.0, 0.5, 2.0, 1.0, 0.1, 3.0, 1.0];
        let p = correction(&jac, &h, &scales, 7).expect("full row rank");
        let mut ap = [0.0; 4];
        for &(r, c, v) in &jac {
            ap[r] += v * p[c];
        }
        for r in 0..4 {
            assert!((ap[r] + h[r]).abs() < 1e-8, "row {r}: {} vs {}", ap[r], -h[r]);
        }
        // Least change: any null-space direction z of A (A z = 0) is D⁻¹-orthogonal to p.
        // Build one from the dense null space by perturbing column 6 and solving for columns 0..3.
        let dense = |r: usize, c: usize| jac.iter().filter(|e| e.0 == r && e.1 == c).map(|e| e.2).sum::<f64>();
        let mut z = [0.0; 7];
        z[6] = 1.0;
        // Solve the 4×4 system in columns 0..3 for A z = 0 by Gaussian elimination.
        let mut m: Vec<Vec<f64>> =
            (0..4).map(|r| (0..4).map(|c| dense(r, c)).chain([-dense(r, 6)]).collect()).collect();
        for col in 0..4 {
            let piv = (col..4).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs())).unwrap();
            m.swap(col, piv);
            for r in 0..4 {
                if r != col {
                    let f = m[r][col] / m[col][col];
                    for c in col..5 {
                        m[r][c] -= f * m[col][c];
                    }
                }
            }
        }
        for r in 0..4 {
            z[r] = m[r][4] / m[r][r];
        }
        let inner: f64 = (0..7).map(|c| p[c] * z[c] / (scales[c] * scales[c])).sum();
        assert!(inner.abs() < 1e-9, "not least-change: {inner}");
    }

    /// Yaw's defects are dependent (they sum to ψ_N − ψ_0): consistent dependent rows still get
    /// their correction.
    #[test]
    fn dependent_consistent_rows_are_still_corrected() {
        // Rows −e1, e1 − e2, e2 (they sum to zero), with defects that sum to zero too.
        let jac = vec![(0, 0, -1.0), (1, 0, 1.0), (1, 1, -1.0), (2, 1, 1.0)];
        let h = [0.2, -0.5, 0.3];
        let p = correction(&jac, &h, &[1.0, 1.0], 2).expect("consistent");
        let ap = [-p[0], p[0] - p[1], p[1]];
        for r in 0..3 {
            assert!((ap[r] + h[r]).abs() < 1e-8, "row {r}: {} vs {}", ap[r], -h[r]);
        }
    }
}

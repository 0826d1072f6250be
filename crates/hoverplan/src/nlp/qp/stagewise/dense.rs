//! Tiny dense kernels on the stage blocks: an LDLᵀ factorization without pivoting of a
//! quasi-definite block (its leading `np` pivots positive, the rest negative), and its solves.
//! Matrices are row-major with a fixed row stride [`NB`].

use super::super::stage::{NX, NZ};

/// The largest block of the Newton system: a stage's z (13) and its defect multipliers (10).
pub(super) const NB: usize = NZ + NX;

/// A block matrix, row-major with stride [`NB`].
pub(super) type Block = [f64; NB * NB];

/// Σ a_k b_k, in four independent sums (so the loop pipelines and vectorizes).
#[inline]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// A factored block: rows of NB, the unit lower factor L strictly below the diagonal and zeros
/// on and above it (and in the rows and columns past the block's size), so that the solves can
/// run over whole rows of fixed length (the compiler unrolls and vectorizes them).
pub(super) type Factor = [[f64; NB]; NB];

/// Σ a_k b_k over two rows of fixed length, in four independent sums.
#[inline]
pub(super) fn dot_row<const M: usize>(a: &[f64; M], b: &[f64; M]) -> f64 {
    let mut acc = [0.0; 4];
    let mut k = 0;
    while k + 4 <= M {
        for l in 0..4 {
            acc[l] += a[k + l] * b[k + l];
        }
        k += 4;
    }
    let mut tail = 0.0;
    while k < M {
        tail += a[k] * b[k];
        k += 1;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Factors the leading n × n of `a` (its lower triangle read; rows from n on must be zero) in
/// place as L D Lᵀ, right-looking: L into `a` as [`Factor`] holds it, D into `d`. The first
/// `np` pivots are expected positive, the others negative (a quasi-definite matrix: every such
/// matrix has this factorization in any order); a pivot of the wrong sign or smaller than
/// `pivot_min` in magnitude is replaced by ±`pivot_reg` (dynamic regularization). Returns how
/// many were replaced. The reference for [`ldl_kkt`], which the solver uses.
#[cfg(test)]
pub(super) fn ldl(a: &mut Factor, d: &mut [f64; NB], n: usize, np: usize, pivot_min: f64, pivot_reg: f64) -> usize {
    let mut replaced = 0;
    for j in 0..n {
        let mut dj = a[j][j];
        let sign = if j < np { 1.0 } else { -1.0 };
        // NaN fails the test too.
        let acceptable = sign * dj >= pivot_min;
        if !acceptable {
            dj = sign * pivot_reg;
            replaced += 1;
        }
        d[j] = dj;
        // Column j below the pivot: the rank-one update of the lower triangle, row by row.
        let mut c = [0.0; NB];
        for i in j + 1..n {
            c[i] = a[i][j];
        }
        for i in j + 1..n {
            let l = c[i] / dj;
            let row = &mut a[i];
            for (x, cv) in row[j + 1..=i].iter_mut().zip(&c[j + 1..=i]) {
                *x -= l * cv;
            }
            row[j] = l;
        }
    }
    for (i, row) in a.iter_mut().enumerate() {
        row[i..].fill(0.0);
    }
    replaced
}

/// [`ldl`] of a stage's Newton block [Φ Eᵀ; E −D] (Φ the leading `Z` × `Z`, expected
/// positive definite; E the next NX rows; −D their lower triangle, expected negative definite),
/// by blocks, each on rows of fixed length: Φ = L₁₁ D₁ L₁₁ᵀ, then Wᵀ = L₁₁⁻¹ Eᵀ by rows of NX
/// (L₂₁ = W D₁⁻¹), then the Schur complement S = −D − W D₁⁻¹ Wᵀ = L₂₂ D₂ L₂₂ᵀ. The same unique
/// factorization as [`ldl`] of the whole block (no pivoting), with the same pivot rule; the
/// result in `a` and `d` as [`ldl`] leaves it.
pub(super) fn ldl_kkt<const Z: usize>(a: &mut Factor, d: &mut [f64; NB], pivot_min: f64, pivot_reg: f64) -> usize {
    let mut replaced = 0;
    let pivot = |dj: f64, sign: f64, replaced: &mut usize| {
        // NaN fails the test too.
        if sign * dj >= pivot_min {
            dj
        } else {
            *replaced += 1;
            sign * pivot_reg
        }
    };
    // Φ, right-looking on rows of Z.
    let mut phi = [[0.0; Z]; Z];
    for (p, row) in phi.iter_mut().enumerate() {
        row[..=p].copy_from_slice(&a[p][..=p]);
    }
    for j in 0..Z {
        let dj = pivot(phi[j][j], 1.0, &mut replaced);
        d[j] = dj;
        let mut c = [0.0; Z];
        for i in j + 1..Z {
            c[i] = phi[i][j];
        }
        for i in j + 1..Z {
            let l = c[i] / dj;
            for (x, cv) in phi[i].iter_mut().zip(&c) {
                *x -= l * cv;
            }
            phi[i][j] = l;
        }
    }
    // Wᵀ = L₁₁⁻¹ Eᵀ.
    let mut wt = [[0.0; NX]; Z];
    for (i, w) in wt.iter_mut().enumerate() {
        for (r, v) in w.iter_mut().enumerate() {
            *v = a[Z + r][i];
        }
    }
    for i in 1..Z {
        let mut w = wt[i];
        for (l, wk) in phi[i][..i].iter().zip(&wt[..i]) {
            for (v, x) in w.iter_mut().zip(wk) {
                *v -= l * x;
            }
        }
        wt[i] = w;
    }
    // S = −D − Σ_i w_i w_iᵀ / d_i, and L₂₁ = W D₁⁻¹.
    let mut schur = [[0.0; NX]; NX];
    for (r, row) in schur.iter_mut().enumerate() {
        row[..=r].copy_from_slice(&a[Z + r][Z..=Z + r]);
    }
    let mut l21 = [[0.0; NX]; Z];
    for i in 0..Z {
        let mut wd = wt[i];
        for v in wd.iter_mut() {
            *v /= d[i];
        }
        for (row, w) in schur.iter_mut().zip(&wt[i]) {
            for (x, v) in row.iter_mut().zip(&wd) {
                *x -= w * v;
            }
        }
        l21[i] = wd;
    }
    // S, right-looking on rows of NX, its pivots negative.
    for j in 0..NX {
        let dj = pivot(schur[j][j], -1.0, &mut replaced);
        d[Z + j] = dj;
        let mut c = [0.0; NX];
        for i in j + 1..NX {
            c[i] = schur[i][j];
        }
        for i in j + 1..NX {
            let l = c[i] / dj;
            for (x, cv) in schur[i].iter_mut().zip(&c) {
                *x -= l * cv;
            }
            schur[i][j] = l;
        }
    }
    for (p, row) in a.iter_mut().enumerate() {
        row.fill(0.0);
        if p < Z {
            row[..p].copy_from_slice(&phi[p][..p]);
        } else if p < Z + NX {
            let r = p - Z;
            for (x, l) in row[..Z].iter_mut().zip(&l21) {
                *x = l[r];
            }
            row[Z..Z + r].copy_from_slice(&schur[r][..r]);
        }
    }
    replaced
}

/// Solves L y = b in place on `x` (entries from the block's size on zero), L of [`ldl`].
pub(super) fn forward(f: &Factor, n: usize, x: &mut [f64; NB]) {
    for i in 1..n {
        let v = dot_row(&f[i], x);
        x[i] -= v;
    }
}

/// Solves Lᵀ x = b in place on `x`, by rows of L: once x_i is final, its share is taken out of
/// every x_k, k < i.
pub(super) fn backward(f: &Factor, n: usize, x: &mut [f64; NB]) {
    for i in (1..n).rev() {
        let xi = x[i];
        for (xk, l) in x.iter_mut().zip(&f[i]) {
            *xk -= l * xi;
        }
    }
}

/// Solves (L D Lᵀ) x = b in place on `x`.
#[cfg(test)]
pub(super) fn solve(f: &Factor, d: &[f64; NB], n: usize, x: &mut [f64; NB]) {
    forward(f, n, x);
    for i in 0..n {
        x[i] /= d[i];
    }
    backward(f, n, x);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blockwise_factorization_is_the_plain_one() {
        let mut m = [[0.0; NB]; NB];
        let mut seed = 7u64;
        let mut rand = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = NZ + NX;
        for i in 0..n {
            for j in 0..=i {
                m[i][j] = if i >= NZ && j >= NZ { 0.0 } else { rand() };
            }
        }
        for i in 0..NZ {
            m[i][i] += 4.0;
        }
        for i in NZ..n {
            m[i][i] = -0.5;
        }
        let (mut a, mut b) = (m, m);
        let (mut da, mut db) = ([0.0; NB], [0.0; NB]);
        assert_eq!(ldl(&mut a, &mut da, n, NZ, 1e-14, 1e-8), 0);
        assert_eq!(ldl_kkt::<NZ>(&mut b, &mut db, 1e-14, 1e-8), 0);
        for i in 0..NB {
            assert!((da[i] - db[i]).abs() < 1e-12, "pivot {i}");
            for j in 0..NB {
                assert!((a[i][j] - b[i][j]).abs() < 1e-12, "L[{i}][{j}]");
            }
        }
    }

    #[test]
    fn ldl_solves_a_quasi_definite_system() {
        // [[4, 1, 1], [1, 3, 0], [1, 0, -2]]: two positive pivots, one negative.
        let m = [[4.0, 1.0, 1.0], [1.0, 3.0, 0.0], [1.0, 0.0, -2.0]];
        let mut a = [[0.0; NB]; NB];
        for i in 0..3 {
            for j in 0..=i {
                a[i][j] = m[i][j];
            }
        }
        let mut d = [0.0; NB];
        assert_eq!(ldl(&mut a, &mut d, 3, 2, 1e-14, 1e-8), 0);
        let mut x = [0.0; NB];
        x[..3].copy_from_slice(&[1.0, 2.0, 3.0]);
        solve(&a, &d, 3, &mut x);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| m[i][j] * x[j]).sum();
            assert!((r - [1.0, 2.0, 3.0][i]).abs() < 1e-12, "{x:?}");
        }
    }
}

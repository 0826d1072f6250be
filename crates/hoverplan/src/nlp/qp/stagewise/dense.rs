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

/// Factors the leading n × n of `a` (its lower triangle read) in place as L D Lᵀ: L unit lower
/// below the diagonal, D on it. The first `np` pivots are expected positive, the others
/// negative (a quasi-definite matrix: every such matrix has this factorization in any order);
/// a pivot of the wrong sign or smaller than `pivot_min` in magnitude is replaced by
/// ±`pivot_reg` (dynamic regularization). Returns how many were replaced.
pub(super) fn ldl(a: &mut Block, n: usize, np: usize, pivot_min: f64, pivot_reg: f64) -> usize {
    let mut replaced = 0;
    let mut w = [0.0; NB];
    for j in 0..n {
        let rj = j * NB;
        for k in 0..j {
            w[k] = a[rj + k] * a[k * NB + k];
        }
        let mut d = a[rj + j] - dot(&a[rj..rj + j], &w[..j]);
        let sign = if j < np { 1.0 } else { -1.0 };
        // NaN fails the test too.
        let acceptable = sign * d >= pivot_min;
        if !acceptable {
            d = sign * pivot_reg;
            replaced += 1;
        }
        a[rj + j] = d;
        for i in j + 1..n {
            let ri = i * NB;
            let v = a[ri + j] - dot(&a[ri..ri + j], &w[..j]);
            a[ri + j] = v / d;
        }
    }
    replaced
}

/// Solves L y = b in place on `x[..n]`, L the unit lower factor of [`ldl`], starting at row
/// `from` (the entries before it are zero and stay so).
pub(super) fn forward(f: &Block, n: usize, from: usize, x: &mut [f64]) {
    for i in from..n {
        let ri = i * NB;
        let v = dot(&f[ri + from..ri + i], &x[from..i]);
        x[i] -= v;
    }
}

/// Solves (L D Lᵀ) x = b in place on `x[..n]`.
pub(super) fn solve(f: &Block, n: usize, x: &mut [f64]) {
    forward(f, n, 0, x);
    for i in 0..n {
        x[i] /= f[i * NB + i];
    }
    // Lᵀ x = y by rows of L: once x_i is final, take its share out of every x_k, k < i.
    for i in (1..n).rev() {
        let xi = x[i];
        let row = &f[i * NB..i * NB + i];
        for (xk, l) in x[..i].iter_mut().zip(row) {
            *xk -= l * xi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldl_solves_a_quasi_definite_system() {
        // [[4, 1, 1], [1, 3, 0], [1, 0, -2]]: two positive pivots, one negative.
        let m = [[4.0, 1.0, 1.0], [1.0, 3.0, 0.0], [1.0, 0.0, -2.0]];
        let mut a = [0.0; NB * NB];
        for i in 0..3 {
            for j in 0..3 {
                a[i * NB + j] = m[i][j];
            }
        }
        assert_eq!(ldl(&mut a, 3, 2, 1e-14, 1e-8), 0);
        let mut x = [1.0, 2.0, 3.0];
        solve(&a, 3, &mut x);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| m[i][j] * x[j]).sum();
            assert!((r - [1.0, 2.0, 3.0][i]).abs() < 1e-12, "{x:?}");
        }
    }
}

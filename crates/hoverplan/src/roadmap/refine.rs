//! Algorithm 1 of the paper: cut the pre-path's corners by line of sight with margin d_min.
//!
//! The pre-path Q is subdivided into pieces of length at most d_incr (Q′). From q′_a the pass
//! advances b while the segment q′_a q′_b keeps d_min, appends the farthest visible point
//! q′_{b−1} and continues from it. The pass is run forward on Q′, then on the reversed result
//! Q′′′ (steps 9–11), and the twice-reversed result is returned.

use crate::env::{Environment, Vec3};
use std::time::Instant;

/// Q′: every segment of `path` split into equal pieces no longer than `d_incr`; the original
/// vertices are kept, so consecutive points always lie on one segment of Q.
pub fn subdivide(path: &[Vec3], d_incr: f64) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(path.len());
    if let Some(first) = path.first() {
        out.push(*first);
    }
    for w in path.windows(2) {
        let pieces = ((w[1] - w[0]).length() / d_incr).ceil().max(1.0) as usize;
        for k in 1..pieces {
            out.push(w[0] + (w[1] - w[0]) * (k as f64 / pieces as f64));
        }
        // The vertex itself, not w[0] + (w[1] − w[0]) · 1, which can be an ulp off.
        out.push(w[1]);
    }
    out
}

/// Line-of-sight checks between two looks at the deadline.
const CHECKS_PER_LOOK: usize = 256;

/// Steps 2–8: one greedy line-of-sight pass over `pts`; `None` once `deadline` has passed.
fn pass(env: &Environment, pts: &[Vec3], d_min: f64, deadline: Option<Instant>) -> Option<Vec<Vec3>> {
    let m = pts.len();
    let mut out = vec![pts[0]];
    let mut a = 0;
    let mut checks = 0usize;
    while a + 1 < m {
        let mut b = a + 1;
        while b < m && env.line_of_sight(pts[a], pts[b], d_min) {
            b += 1;
            checks += 1;
            if checks % CHECKS_PER_LOOK == 0 && deadline.is_some_and(|d| Instant::now() >= d) {
                return None;
            }
        }
        // q′_{b−1} is the farthest point visible from q′_a. When not even q′_{a+1} is visible
        // (an input segment that itself lacks clearance) step to it anyway, so the pass ends
        // and never makes the path longer.
        let next = (b - 1).max(a + 1);
        out.push(pts[next]);
        a = next;
        checks += 1;
        if checks % CHECKS_PER_LOOK == 0 && deadline.is_some_and(|d| Instant::now() >= d) {
            return None;
        }
    }
    Some(out)
}

/// Algorithm 1: forward over the subdivided pre-path, then backward over the result.
pub fn refine(env: &Environment, prepath: &[Vec3], d_min: f64, d_incr: f64) -> Vec<Vec3> {
    // Never `None` without a deadline.
    refine_until(env, prepath, d_min, d_incr, None).unwrap_or_default()
}

/// [`refine`], or `None` once `deadline` has passed.
pub fn refine_until(
    env: &Environment,
    prepath: &[Vec3],
    d_min: f64,
    d_incr: f64,
    deadline: Option<Instant>,
) -> Option<Vec<Vec3>> {
    if prepath.len() < 2 {
        return Some(prepath.to_vec());
    }
    let q1 = subdivide(prepath, d_incr);
    let q2 = pass(env, &q1, d_min, deadline)?;
    let q3: Vec<Vec3> = q2.into_iter().rev().collect();
    let mut out = pass(env, &q3, d_min, deadline)?;
    out.reverse();
    Some(out)
}

//! Uniform samples in the scenario's box from the seeded RNG, kept only where the point clearance
//! is at least d_min (the paper defers this to the query; rejecting early changes no result,
//! since an edge from such a node could never keep d_min, and it is cheaper).

use crate::env::{Environment, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::Instant;

/// Candidates checked between two looks at the deadline.
const CHECK_CHUNK: usize = 1 << 12;

/// When `region` is given (the start) and the mesh is closed, candidates on the other side of the
/// surface are rejected too: no collision-free path could ever reach them. The test runs
/// against the nearest point already accepted (short segments are cheap); every accepted point is
/// on the start's side of every closed component, so the chain stays sound.
///
/// Draws candidates until `wanted` free points are accepted or `max_draws` are spent; returns the
/// accepted points and the number of draws. Candidates are drawn sequentially in batches that
/// grow with the accepted set (so the stream and the result are the same for any thread count)
/// and checked in parallel. No batch starts (and a batch's checks stop part-way) once
/// `deadline` has passed: fewer points are returned.
pub(crate) fn sample_free(
    env: &Environment,
    lo: [f64; 3],
    hi: [f64; 3],
    d_min: f64,
    region: Option<Vec3>,
    known: &[Vec3],
    wanted: usize,
    max_draws: usize,
    rng: &mut ChaCha8Rng,
    deadline: Option<Instant>,
) -> (Vec<Vec3>, usize) {
    let late = || deadline.is_some_and(|d| Instant::now() >= d);
    let region = region.filter(|_| env.stats().closed);
    let mut accepted: Vec<Vec3> = Vec::with_capacity(wanted);
    let mut draws = 0;
    while accepted.len() < wanted && draws < max_draws && !late() {
        let batch = (wanted - accepted.len()).min(16 + known.len() + accepted.len()).min(max_draws - draws);
        let candidates: Vec<Vec3> = (0..batch)
            .map(|_| {
                Vec3::new(
                    rng.random_range(lo[0]..=hi[0]),
                    rng.random_range(lo[1]..=hi[1]),
                    rng.random_range(lo[2]..=hi[2]),
                )
            })
            .collect();
        draws += batch;
        let refs: Vec<[f64; 3]> = match region {
            Some(r) => std::iter::once(r)
                .chain(known.iter().copied())
                .chain(accepted.iter().copied())
                .map(|p| p.to_array())
                .collect(),
            None => Vec::new(),
        };
        let tree = (!refs.is_empty()).then(|| ImmutableKdTree::<f64, 3>::new_from_slice(&refs).ok()).flatten();
        let check = |p: &Vec3| {
            env.point_is_clear(*p, d_min)
                && tree.as_ref().is_none_or(|t| {
                    let nearest = t.query(&p.to_array()).nearest_one::<SquaredEuclidean<f64>>().execute();
                    env.same_region(Vec3::from(refs[nearest.item as usize]), *p)
                })
        };
        let mut free: Vec<bool> = Vec::with_capacity(candidates.len());
        for chunk in candidates.chunks(CHECK_CHUNK) {
            if late() {
                // Out of time: this batch's unchecked candidates are not accepted.
                break;
            }
            free.extend(chunk.par_iter().map(check).collect::<Vec<bool>>());
        }
        for (p, ok) in candidates.into_iter().zip(free) {
            if ok && accepted.len() < wanted {
                accepted.push(p);
            }
        }
    }
    (accepted, draws)
}

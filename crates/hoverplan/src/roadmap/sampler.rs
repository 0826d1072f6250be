//! Uniform samples in the scenario's box from the seeded RNG, kept only where the point clearance
//! is at least d_min (the paper defers this to the query; rejecting early changes no result,
//! since an edge from such a node could never keep d_min, and it is cheaper).
//!
//! Densification may also draw by the bridge test (Hsu et al., "The bridge test for sampling
//! narrow passages with probabilistic roadmap planners", ICRA 2003): two points a bridge's length
//! apart that both lie within d_min of the mesh, whose midpoint is free. Such midpoints sit in
//! doorways, slots and gaps between obstacles, which uniform samples hit in proportion to their
//! tiny volume.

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
/// accepted points and the number of draws. With `bridge` = Some(length), a candidate is the
/// midpoint of a bridge of at most that length in a random direction from a uniform point,
/// accepted only when both ends are within d_min of the mesh. Candidates are drawn sequentially in batches that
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
    bridge: Option<f64>,
    rng: &mut ChaCha8Rng,
    deadline: Option<Instant>,
) -> (Vec<Vec3>, usize) {
    let late = || deadline.is_some_and(|d| Instant::now() >= d);
    let region = region.filter(|_| env.stats().closed);
    let mut accepted: Vec<Vec3> = Vec::with_capacity(wanted);
    let mut draws = 0;
    while accepted.len() < wanted && draws < max_draws && !late() {
        let batch = (wanted - accepted.len()).min(16 + known.len() + accepted.len()).min(max_draws - draws);
        let uniform = |rng: &mut ChaCha8Rng| {
            Vec3::new(rng.random_range(lo[0]..=hi[0]), rng.random_range(lo[1]..=hi[1]), rng.random_range(lo[2]..=hi[2]))
        };
        // (candidate, the bridge's two ends); a uniform candidate has none.
        let candidates: Vec<(Vec3, Option<(Vec3, Vec3)>)> = (0..batch)
            .map(|_| {
                let a = uniform(rng);
                match bridge {
                    None => (a, None),
                    Some(length) => {
                        let half = unit_vector(rng) * (0.5 * length * rng.random_range(0.0..=1.0));
                        (a + half, Some((a, a + 2.0 * half)))
                    }
                }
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
        let inside = |p: &Vec3| (0..3).all(|i| p[i] >= lo[i] && p[i] <= hi[i]);
        let check = |(p, ends): &(Vec3, Option<(Vec3, Vec3)>)| {
            ends.is_none_or(|(a, b)| inside(p) && !env.point_is_clear(a, d_min) && !env.point_is_clear(b, d_min))
                && env.point_is_clear(*p, d_min)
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
        for ((p, _), ok) in candidates.into_iter().zip(free) {
            if ok && accepted.len() < wanted {
                accepted.push(p);
            }
        }
    }
    (accepted, draws)
}

/// A direction uniform on the unit sphere.
fn unit_vector(rng: &mut ChaCha8Rng) -> Vec3 {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

//! A* with the Euclidean heuristic over an adjacency given by a closure. Ties are broken by node
//! index so the result never depends on hash order or thread count.

use crate::env::Vec3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

#[derive(PartialEq)]
struct Open {
    f: f64,
    g: f64,
    node: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on f, then on node index.
        other.f.total_cmp(&self.f).then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// An adjacency: `neighbours(n, push)` calls `push(m, length)` for every usable edge of `n`.
pub(crate) type Neighbours<'a> = &'a dyn Fn(usize, &mut dyn FnMut(usize, f64));

/// The shortest path from `start` to `goal` (node indices, both included) and its length, where
/// `neighbours(n, push)` calls `push(m, length)` for every usable edge of `n`.
pub(crate) fn astar(
    points: &dyn Fn(usize) -> Vec3,
    node_count: usize,
    start: usize,
    goal: usize,
    neighbours: Neighbours<'_>,
) -> Option<(Vec<usize>, f64)> {
    let target = points(goal);
    let h = |n: usize| (points(n) - target).length();
    let mut g = vec![f64::INFINITY; node_count];
    let mut parent = vec![usize::MAX; node_count];
    let mut closed = vec![false; node_count];
    let mut open = BinaryHeap::new();
    g[start] = 0.0;
    open.push(Open { f: h(start), g: 0.0, node: start });
    while let Some(Open { g: gn, node, .. }) = open.pop() {
        if closed[node] || gn > g[node] {
            continue;
        }
        if node == goal {
            let mut path = vec![goal];
            while let Some(&last) = path.last() {
                if last == start {
                    break;
                }
                path.push(parent[last]);
            }
            path.reverse();
            return Some((path, gn));
        }
        closed[node] = true;
        neighbours(node, &mut |m, len| {
            let cand = gn + len;
            if !closed[m] && cand < g[m] {
                g[m] = cand;
                parent[m] = node;
                open.push(Open { f: cand + h(m), g: cand, node: m });
            }
        });
    }
    None
}

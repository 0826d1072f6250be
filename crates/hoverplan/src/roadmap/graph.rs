//! The roadmap graph: collision-free nodes, kNN edges with a checked/unchecked status, and the
//! query that joins start and goal like ordinary nodes and runs A* (eagerly or lazily checked).

use super::sampler::sample_free;
use super::search::{astar, Neighbours};
use super::{EdgeChecking, RoadmapSettings};
use crate::env::{Environment, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::num::NonZero;
use std::sync::atomic::{AtomicU8, Ordering};
use std::time::Instant;

/// Index of a roadmap node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(pub u32);

/// What is known about an edge's clearance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeStatus {
    /// Not checked yet (lazy mode).
    Unchecked,
    /// The whole segment keeps d_min.
    Free,
    /// The segment comes closer than d_min to the mesh.
    Blocked,
}

const UNCHECKED: u8 = 0;
const FREE: u8 = 1;
const BLOCKED: u8 = 2;

/// An undirected kNN edge. Its status is atomic so queries can take `&self` and run in parallel;
/// a check's outcome is a pure function of the geometry, so racing checks agree.
#[derive(Debug)]
pub struct Edge {
    /// Lower node index.
    pub a: NodeId,
    /// Higher node index.
    pub b: NodeId,
    /// Euclidean length, m.
    pub length: f64,
    status: AtomicU8,
}

impl Clone for Roadmap {
    fn clone(&self) -> Self {
        // The kNN index has no Clone; it is rebuilt from the same nodes (deterministically).
        let pts: Vec<[f64; 3]> = self.nodes.iter().map(|p| p.to_array()).collect();
        Roadmap {
            nodes: self.nodes.clone(),
            tree: self.tree.as_ref().and_then(|_| ImmutableKdTree::new_from_slice(&pts).ok()),
            edges: self.edges.clone(),
            adjacency: self.adjacency.clone(),
            settings: self.settings.clone(),
            d_min: self.d_min,
            bounds: self.bounds,
            region: self.region,
            deadline: self.deadline,
            rng: self.rng.clone(),
            draws: self.draws,
        }
    }
}

impl Clone for Edge {
    fn clone(&self) -> Self {
        Edge::new(self.a.0, self.b.0, self.length, self.status.load(Ordering::Relaxed))
    }
}

impl Edge {
    fn new(a: u32, b: u32, length: f64, status: u8) -> Self {
        Edge { a: NodeId(a), b: NodeId(b), length, status: AtomicU8::new(status) }
    }

    /// The edge's current status.
    pub fn status(&self) -> EdgeStatus {
        match self.status.load(Ordering::Relaxed) {
            FREE => EdgeStatus::Free,
            BLOCKED => EdgeStatus::Blocked,
            _ => EdgeStatus::Unchecked,
        }
    }

    /// Checks the edge if needed; returns whether it is free.
    fn check(&self, env: &Environment, p: Vec3, q: Vec3, d_min: f64) -> bool {
        match self.status.load(Ordering::Relaxed) {
            FREE => true,
            BLOCKED => false,
            _ => {
                let free = env.line_of_sight(p, q, d_min);
                self.status.store(if free { FREE } else { BLOCKED }, Ordering::Relaxed);
                free
            }
        }
    }
}

/// A probabilistic roadmap over one environment. Keep it to answer further queries without
/// rebuilding; [`Roadmap::densify`] adds nodes when a query fails. A clone carries the edge
/// statuses checked so far and continues the same sample stream.
pub struct Roadmap {
    nodes: Vec<Vec3>,
    /// kNN index over `nodes`, rebuilt whenever nodes are added.
    tree: Option<ImmutableKdTree<f64, 3>>,
    edges: Vec<Edge>,
    adjacency: Vec<Vec<(u32, u32)>>,
    settings: RoadmapSettings,
    d_min: f64,
    bounds: ([f64; 3], [f64; 3]),
    region: Option<Vec3>,
    rng: ChaCha8Rng,
    draws: usize,
    /// Sampling, connecting and searching stop once this has passed, leaving fewer nodes or
    /// edges than asked, or no path ([`Disconnected::OutOfTime`]).
    deadline: Option<Instant>,
}

/// A roadmap query's answer: the pre-path Q, start first and goal last.
#[derive(Debug, Clone, PartialEq)]
pub struct PrePath {
    /// The points of Q.
    pub points: Vec<Vec3>,
    /// Roadmap nodes along Q (start and goal are not roadmap nodes and are left out).
    pub nodes: Vec<NodeId>,
    /// Length of Q, m.
    pub length: f64,
}

/// Why a query found no path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Disconnected {
    /// No collision-free edge joins the start to the roadmap.
    Start,
    /// No collision-free edge joins the goal to the roadmap.
    Goal,
    /// The mesh is closed and the goal is on the other side of a surface from the start: no path
    /// can exist, whatever the roadmap.
    Separated,
    /// Both are joined, but to different components; how many roadmap nodes each side reaches
    /// (over edges not known to be blocked).
    Components {
        /// Nodes reachable from the start.
        start_reaches: usize,
        /// Nodes reachable from the goal.
        goal_reaches: usize,
    },
    /// The deadline passed before the search (or the roadmap it searched) was done.
    OutOfTime,
}

impl std::fmt::Display for Disconnected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Disconnected::Start => f.write_str("the start has no collision-free edge to the roadmap"),
            Disconnected::Goal => f.write_str("the goal has no collision-free edge to the roadmap"),
            Disconnected::Separated => {
                f.write_str("the mesh is closed and the goal lies on the other side of its surface from the start")
            }
            Disconnected::Components { start_reaches, goal_reaches } => write!(
                f,
                "start and goal lie in different components of the roadmap (the start reaches {start_reaches} nodes, \
                 the goal {goal_reaches})"
            ),
            Disconnected::OutOfTime => f.write_str("the time limit ran out before the search was done"),
        }
    }
}

impl std::fmt::Debug for Roadmap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Roadmap").field("nodes", &self.nodes.len()).field("edges", &self.edges.len()).finish()
    }
}

impl Roadmap {
    /// Samples `nodes` collision-free nodes in `bounds` from `seed` and joins each to its k nearest
    /// neighbours (checking the edges now in eager mode). With `region` (normally the start) and
    /// `same_region_only` set, samples a closed mesh separates from it are rejected.
    pub fn build(
        env: &Environment,
        bounds: ([f64; 3], [f64; 3]),
        region: Option<Vec3>,
        d_min: f64,
        nodes: usize,
        settings: &RoadmapSettings,
        seed: u64,
    ) -> Self {
        Self::build_until(env, bounds, region, d_min, nodes, settings, seed, None)
    }

    /// [`build`](Self::build) that stops sampling and connecting once `deadline` has passed
    /// (the roadmap then has fewer nodes or edges; see [`Roadmap::out_of_time`]), and keeps
    /// `deadline` for its densification and queries.
    pub(crate) fn build_until(
        env: &Environment,
        bounds: ([f64; 3], [f64; 3]),
        region: Option<Vec3>,
        d_min: f64,
        nodes: usize,
        settings: &RoadmapSettings,
        seed: u64,
        deadline: Option<Instant>,
    ) -> Self {
        let mut map = Roadmap {
            nodes: Vec::new(),
            tree: None,
            edges: Vec::new(),
            adjacency: Vec::new(),
            settings: settings.clone(),
            d_min,
            bounds,
            region: region.filter(|_| settings.same_region_only),
            rng: ChaCha8Rng::seed_from_u64(seed),
            draws: 0,
            deadline,
        };
        map.add_nodes(env, nodes);
        map
    }

    /// Sets the deadline of further densification and queries (see [`Roadmap::build_until`]).
    pub(crate) fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    /// The deadline of its densification and queries.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// Has the roadmap's deadline passed?
    pub fn out_of_time(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Adds up to `count` sampled nodes and reconnects the graph (statuses of surviving edges are
    /// kept). Returns how many nodes were added (fewer when the draw budget runs out).
    fn add_nodes(&mut self, env: &Environment, count: usize) -> usize {
        let added = self.sample(env, count, None);
        self.connect(env);
        added
    }

    /// Samples up to `count` free nodes (uniform, or by the bridge test with `bridge` = its
    /// longest bridge) into the node list, without reconnecting; returns how many.
    fn sample(&mut self, env: &Environment, count: usize, bridge: Option<f64>) -> usize {
        if count == 0 {
            return 0;
        }
        let budget = count.saturating_mul(self.settings.max_draws_per_node);
        let (pts, draws) = sample_free(
            env,
            self.bounds.0,
            self.bounds.1,
            self.d_min,
            self.region,
            &self.nodes,
            count,
            budget,
            bridge,
            &mut self.rng,
            self.deadline,
        );
        self.draws += draws;
        let added = pts.len();
        self.nodes.extend(pts);
        added
    }

    /// Doubles the node count (up to `max_nodes_factor × base`), for a query that failed:
    /// `bridge_fraction` of the new nodes by the bridge test, the rest uniform. Returns the
    /// number of nodes added (0 at the cap, or when neither kind of draw finds a free point).
    pub fn densify(&mut self, env: &Environment, base: usize) -> usize {
        let cap = (self.settings.max_nodes_factor * base as f64) as usize;
        let want = self.nodes.len().max(1).min(cap.saturating_sub(self.nodes.len()));
        if want == 0 {
            return 0;
        }
        let bridges = (want as f64 * self.settings.bridge_fraction).round() as usize;
        let mut added = 0;
        if bridges > 0 {
            let length = self.settings.bridge_length(self.d_min);
            added += self.sample(env, bridges, Some(length));
        }
        added += self.sample(env, want - bridges, None);
        self.connect(env);
        added
    }

    /// The k nearest other nodes of `p` (within the radius, if one is set) as `(index, distance)`.
    fn nearest(&self, tree: &ImmutableKdTree<f64, 3>, p: Vec3, skip: Option<u32>) -> Vec<(u32, f64)> {
        let k = self.settings.k_neighbors + usize::from(skip.is_some());
        let at = p.to_array();
        let q = tree.query(&at).nearest_n::<SquaredEuclidean<f64>>(NonZero::new(k).expect("k ≥ 1"));
        let found = match self.settings.radius {
            Some(r) => q.within(r * r).execute(),
            None => q.execute(),
        };
        found.into_iter().filter(|r| Some(r.item) != skip).map(|r| (r.item, r.distance.sqrt())).collect()
    }

    /// Rebuilds the kNN edge set over all nodes, keeping known statuses, and checks every edge in
    /// eager mode (in parallel; the outcome does not depend on the thread count).
    fn connect(&mut self, env: &Environment) {
        let known: BTreeMap<(u32, u32), u8> =
            self.edges.iter().map(|e| ((e.a.0, e.b.0), e.status.load(Ordering::Relaxed))).collect();
        let mut pairs: BTreeMap<(u32, u32), f64> = BTreeMap::new();
        let pts: Vec<[f64; 3]> = self.nodes.iter().map(|p| p.to_array()).collect();
        self.tree = ImmutableKdTree::new_from_slice(&pts).ok();
        if let Some(tree) = &self.tree {
            // In chunks, so that a deadline stops a large roadmap's connection part-way (the
            // graph is then missing edges, and the query reports [`Disconnected::OutOfTime`]).
            for chunk in (0..self.nodes.len()).collect::<Vec<_>>().chunks(CONNECT_CHUNK) {
                if self.out_of_time() {
                    break;
                }
                let lists: Vec<Vec<(u32, f64)>> =
                    chunk.par_iter().map(|&i| self.nearest(tree, self.nodes[i], Some(i as u32))).collect();
                for (&i, list) in chunk.iter().zip(lists) {
                    for (j, d) in list {
                        let key = ((i as u32).min(j), (i as u32).max(j));
                        if key.0 != key.1 {
                            pairs.insert(key, d);
                        }
                    }
                }
            }
        }
        self.edges = pairs
            .into_iter()
            .map(|((a, b), d)| Edge::new(a, b, d, known.get(&(a, b)).copied().unwrap_or(UNCHECKED)))
            .collect();
        if self.settings.edges == EdgeChecking::Eager {
            let (nodes, d_min) = (&self.nodes, self.d_min);
            for chunk in self.edges.chunks(CONNECT_CHUNK) {
                if self.out_of_time() {
                    break;
                }
                chunk.par_iter().for_each(|e| {
                    e.check(env, nodes[e.a.0 as usize], nodes[e.b.0 as usize], d_min);
                });
            }
        }
        self.adjacency = vec![Vec::new(); self.nodes.len()];
        for (k, e) in self.edges.iter().enumerate() {
            self.adjacency[e.a.0 as usize].push((e.b.0, k as u32));
            self.adjacency[e.b.0 as usize].push((e.a.0, k as u32));
        }
    }

    /// The roadmap's nodes.
    pub fn nodes(&self) -> &[Vec3] {
        &self.nodes
    }

    /// The roadmap's edges (in lazy mode some are still unchecked).
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Candidate points drawn so far (accepted or not).
    pub fn draws(&self) -> usize {
        self.draws
    }

    /// Finds the shortest collision-free pre-path from `start` to `goal`, joining both like
    /// ordinary nodes (to their k nearest neighbours, and to each other when they are among
    /// those). Lazy mode checks only the edges of candidate paths, deleting blocked ones and
    /// searching again; the returned path is then exactly as eager checking would accept it.
    pub fn query(&self, env: &Environment, start: Vec3, goal: Vec3) -> Result<PrePath, Disconnected> {
        self.query_climbing(env, start, goal, 1.0)
    }

    /// [`query`](Self::query) with each edge's height change weighed `climb` (≥ 1) times in its
    /// length for the search: √(dx² + dy² + (climb · dz)²). The pre-path's length is its own.
    pub fn query_climbing(
        &self,
        env: &Environment,
        start: Vec3,
        goal: Vec3,
        climb: f64,
    ) -> Result<PrePath, Disconnected> {
        let n = self.nodes.len();
        let (s, g) = (n, n + 1);
        let point = |i: usize| match i {
            i if i == s => start,
            i if i == g => goal,
            i => self.nodes[i],
        };
        // Query edges: start and goal to their k nearest nodes, and to each other when either is
        // among the other's k nearest (within the radius, if set).
        let near = |p: Vec3| self.tree.as_ref().map(|t| self.nearest(t, p, None)).unwrap_or_default();
        let (near_s, near_g) = (near(start), near(goal));
        let sg = (goal - start).length();
        let k = self.settings.k_neighbors;
        let among = |list: &[(u32, f64)]| list.len() < k || list.last().is_some_and(|l| sg < l.1);
        let mut query_edges: Vec<Edge> = Vec::new();
        if self.settings.radius.is_none_or(|r| sg <= r) && (among(&near_s) || among(&near_g)) {
            query_edges.push(Edge::new(s as u32, g as u32, sg, UNCHECKED));
        }
        for (id, list) in [(s, &near_s), (g, &near_g)] {
            query_edges.extend(list.iter().map(|&(j, d)| Edge::new(id as u32, j, d, UNCHECKED)));
        }
        let mut extra: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n + 2];
        for (k, e) in query_edges.iter().enumerate() {
            extra[e.a.0 as usize].push((e.b.0, k as u32));
            extra[e.b.0 as usize].push((e.a.0, k as u32));
        }
        let edge = |tagged: u32| -> &Edge {
            if tagged & QUERY_TAG != 0 {
                &query_edges[(tagged & !QUERY_TAG) as usize]
            } else {
                &self.edges[tagged as usize]
            }
        };
        let eager = self.settings.edges == EdgeChecking::Eager;
        if eager {
            query_edges.par_iter().for_each(|e| {
                e.check(env, point(e.a.0 as usize), point(e.b.0 as usize), self.d_min);
            });
        }
        let weigh = |a: usize, b: usize, length: f64| {
            if climb == 1.0 {
                return length;
            }
            let d = point(b) - point(a);
            (d.x * d.x + d.y * d.y + climb * climb * d.z * d.z).sqrt()
        };
        let neighbours = |node: usize, push: &mut dyn FnMut(usize, f64)| {
            let own = if node < n { self.adjacency[node].as_slice() } else { &[] };
            for &(m, k) in own.iter() {
                if self.edges[k as usize].status() != EdgeStatus::Blocked {
                    push(m as usize, weigh(node, m as usize, self.edges[k as usize].length));
                }
            }
            for &(m, k) in &extra[node] {
                if query_edges[k as usize].status() != EdgeStatus::Blocked {
                    push(m as usize, weigh(node, m as usize, query_edges[k as usize].length));
                }
            }
        };
        loop {
            if self.out_of_time() {
                return Err(Disconnected::OutOfTime);
            }
            let Some((path, length)) = astar(&point, n + 2, s, g, &neighbours) else {
                if self.out_of_time() {
                    return Err(Disconnected::OutOfTime);
                }
                return Err(self.diagnose(env, &query_edges, &point, s, g, &neighbours));
            };
            // Check the path's unchecked edges (in parallel); repeat if any is blocked.
            let tagged: Vec<u32> = path
                .windows(2)
                .map(|w| {
                    let (u, v) = (w[0], w[1]);
                    let find =
                        |list: &[(u32, u32)], target: usize| list.iter().find(|x| x.0 as usize == target).map(|x| x.1);
                    if u < n && v < n {
                        find(&self.adjacency[u], v).expect("path edge exists")
                    } else {
                        QUERY_TAG | find(&extra[u], v).expect("path edge exists")
                    }
                })
                .collect();
            let free: Vec<bool> = tagged
                .par_iter()
                .zip(path.par_windows(2))
                .map(|(&t, w)| edge(t).check(env, point(w[0]), point(w[1]), self.d_min))
                .collect();
            if free.iter().all(|&f| f) {
                let points: Vec<Vec3> = path.iter().map(|&i| point(i)).collect();
                let length = if climb == 1.0 { length } else { crate::polyline::path_length(&points) };
                return Ok(PrePath {
                    points,
                    nodes: path.iter().filter(|&&i| i < n).map(|&i| NodeId(i as u32)).collect(),
                    length,
                });
            }
        }
    }

    /// After a failed search: is the start, the goal, or neither joined to the roadmap?
    fn diagnose(
        &self,
        env: &Environment,
        query_edges: &[Edge],
        point: &dyn Fn(usize) -> Vec3,
        s: usize,
        g: usize,
        neighbours: Neighbours<'_>,
    ) -> Disconnected {
        let joined = |id: usize| {
            query_edges
                .iter()
                .filter(|e| e.a.0 as usize == id || e.b.0 as usize == id)
                .any(|e| e.check(env, point(e.a.0 as usize), point(e.b.0 as usize), self.d_min))
        };
        if !joined(s) {
            Disconnected::Start
        } else if !joined(g) {
            Disconnected::Goal
        } else {
            let reach = |from: usize| {
                let mut seen = vec![false; self.nodes.len() + 2];
                let mut stack = vec![from];
                seen[from] = true;
                while let Some(u) = stack.pop() {
                    neighbours(u, &mut |m, _| {
                        if !seen[m] {
                            seen[m] = true;
                            stack.push(m);
                        }
                    });
                }
                seen[..self.nodes.len()].iter().filter(|&&x| x).count()
            };
            Disconnected::Components { start_reaches: reach(s), goal_reaches: reach(g) }
        }
    }
}

/// Nodes (or edges) connected (or checked) between two looks at the deadline.
const CONNECT_CHUNK: usize = 1 << 14;

/// Marks an edge index as one of the query's own edges rather than the roadmap's.
const QUERY_TAG: u32 = 1 << 31;

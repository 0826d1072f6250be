//! Generated worlds for scale tests and the benchmark suite: a cave (the built-in CAVE's tube,
//! tessellated finer), a city (streets between tessellated buildings), rooms joined by doors, a
//! forest of thin poles and a stairwell, each of about a requested number of triangles,
//! deterministic given a seed.

use super::builder::MeshBuilder;
use super::{cave_centre, cave_tube, settings};
use crate::env::TriangleSoup;
use crate::scenario::ScenarioSettings;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The kinds of world `generate_world` makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorldKind {
    /// A closed tube 40 m long, radius about 2 m (as CAVE), with the same start, goal, N and tf.
    Cave,
    /// A 5 × 5 grid of 8 m blocks with buildings 8 to 20 m tall, 4 m streets, the flight below
    /// the rooftops from one corner intersection to the opposite one.
    City,
    /// A 4 × 3 grid of 5 × 5 × 3 m rooms, 0.2 m walls, joined by 0.9 × 2.1 m doors (a random
    /// spanning tree of them and a few more), the flight from one corner room to the opposite one.
    Rooms,
    /// A 32 × 14 m clearing, 6 m poles of radius 4 to 12 cm at least 1.4 m apart, the flight
    /// across it at 1.5 m.
    Forest,
    /// A 10 × 8 m building of three 3 m storeys; each slab has a 2.6 × 4.4 m opening with a
    /// staircase under it, at a random end; the flight from the ground floor to the top one.
    Stairs,
}

impl WorldKind {
    /// `cave` or `city`.
    pub fn name(self) -> &'static str {
        match self {
            WorldKind::Cave => "cave",
            WorldKind::City => "city",
            WorldKind::Rooms => "rooms",
            WorldKind::Forest => "forest",
            WorldKind::Stairs => "stairs",
        }
    }
}

/// A world of `kind` with about `triangles` triangles (the cave exactly a multiple of its ring
/// size, the city within a few per cent, the others at least the fixed parts' triangles), named
/// `<kind>-<triangles>`.
pub fn generate_world(kind: WorldKind, triangles: usize, seed: u64) -> (ScenarioSettings, TriangleSoup) {
    let name = format!("{}-{triangles}", kind.name());
    match kind {
        WorldKind::Cave => {
            // 2·a·(r − 1) + 2·a ≈ 2·a·r triangles with r = 2a rings: a = √(N / 4).
            let around = ((triangles as f64 / 4.0).sqrt().round() as usize).max(8);
            let rings = (triangles / (2 * around)).max(2);
            let soup = cave_tube(around, rings, seed);
            let mut s = settings(
                &name,
                [0.0, -3.0, -3.5],
                [40.0, 9.0, 3.5],
                cave_centre(3.0),
                cave_centre(37.0),
                0.3,
                250,
                10,
                40.0,
            );
            s.seed = seed;
            (s, soup)
        }
        WorldKind::City => city(&name, triangles, seed),
        WorldKind::Rooms => rooms(&name, triangles, seed),
        WorldKind::Forest => forest(&name, triangles, seed),
        WorldKind::Stairs => stairs(&name, triangles, seed),
    }
}

/// Cells along a length `len` at cell size `c`, at least one.
fn cells(len: f64, c: f64) -> usize {
    ((len / c).round() as usize).max(1)
}

/// The cell size that spreads `triangles` (two per cell) evenly over `area` m², or the whole
/// area in one cell per face when the budget is spent.
fn cell_size(area: f64, triangles: usize) -> f64 {
    if triangles < 2 {
        return f64::INFINITY;
    }
    (area / (triangles as f64 / 2.0)).sqrt()
}

/// A shell `lo..hi` (floor, ceiling, four walls) at cell size `c`.
fn shell(m: &mut MeshBuilder, lo: [f64; 3], hi: [f64; 3], c: f64) {
    let d = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    m.room(lo, hi, cells(d[0], c), cells(d[1], c), cells(d[2], c));
}

fn rooms(name: &str, triangles: usize, seed: u64) -> (ScenarioSettings, TriangleSoup) {
    const NX: usize = 4;
    const NY: usize = 3;
    const ROOM: f64 = 5.0;
    const WALL: f64 = 0.2;
    const HEIGHT: f64 = 3.0;
    const DOOR: f64 = 0.9;
    const DOOR_H: f64 = 2.1;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Walls between neighbouring rooms: (room a, room b); a random spanning tree gets doors
    // (depth first from room 0, neighbours shuffled), then each other wall one with p = 0.25.
    let id = |i: usize, j: usize| j * NX + i;
    let mut door = std::collections::BTreeSet::new();
    let mut seen = [false; NX * NY];
    let mut stack = vec![0usize];
    seen[0] = true;
    while let Some(&r) = stack.last() {
        let (i, j) = (r % NX, r / NX);
        let mut next: Vec<usize> = Vec::new();
        if i > 0 {
            next.push(id(i - 1, j));
        }
        if i + 1 < NX {
            next.push(id(i + 1, j));
        }
        if j > 0 {
            next.push(id(i, j - 1));
        }
        if j + 1 < NY {
            next.push(id(i, j + 1));
        }
        next.retain(|&n| !seen[n]);
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let n = next[rng.random_range(0..next.len())];
        seen[n] = true;
        door.insert((r.min(n), r.max(n)));
        stack.push(n);
    }
    let mut m = MeshBuilder::default();
    let (w, h) = (NX as f64 * ROOM, NY as f64 * ROOM);
    let mut walls = Vec::new();
    for j in 0..NY {
        for i in 0..NX {
            // The wall on the +x side of room (i, j), then the one on its +y side.
            if i + 1 < NX {
                walls.push((id(i, j), id(i + 1, j), 0, (i + 1) as f64 * ROOM, j as f64 * ROOM));
            }
            if j + 1 < NY {
                walls.push((id(i, j), id(i, j + 1), 1, (j + 1) as f64 * ROOM, i as f64 * ROOM));
            }
        }
    }
    for (a, b, axis, at, from) in walls {
        let has_door = door.contains(&(a, b)) || rng.random_range(0.0..1.0) < 0.25;
        let d0 = from + rng.random_range(0.6..ROOM - 0.6 - DOOR);
        // Pieces along the wall: [from, d0] and [d0 + DOOR, from + ROOM] full height, the lintel.
        let mut pieces = vec![(from, from + ROOM, 0.0)];
        if has_door {
            pieces = vec![(from, d0, 0.0), (d0 + DOOR, from + ROOM, 0.0), (d0, d0 + DOOR, DOOR_H)];
        }
        for (s0, s1, z0) in pieces {
            let (lo, hi) = if axis == 0 {
                ([at - WALL / 2.0, s0, z0], [at + WALL / 2.0, s1, HEIGHT])
            } else {
                ([s0, at - WALL / 2.0, z0], [s1, at + WALL / 2.0, HEIGHT])
            };
            m.cuboid(lo, hi);
        }
    }
    let area = 2.0 * w * h + 2.0 * (w + h) * HEIGHT;
    let c = cell_size(area, triangles.saturating_sub(m.soup.triangles.len()));
    shell(&mut m, [0.0, 0.0, 0.0], [w, h, HEIGHT], c);
    let centre = |i: usize, j: usize| [(i as f64 + 0.5) * ROOM, (j as f64 + 0.5) * ROOM, 1.2];
    let mut s =
        settings(name, [0.0, 0.0, 0.0], [w, h, HEIGHT], centre(0, 0), centre(NX - 1, NY - 1), 0.25, 500, 20, 80.0);
    s.seed = seed;
    (s, m.soup)
}

/// A vertical prism of `sides` sides and radius `r` around `(x, y)` from z = 0 to `top`, its
/// side split into `nz` rows, closed by two fans.
fn pole(m: &mut MeshBuilder, x: f64, y: f64, r: f64, top: f64, sides: usize, nz: usize) {
    let base = m.soup.vertices.len() as u64;
    for k in 0..=nz {
        let z = top * k as f64 / nz as f64;
        for j in 0..sides {
            let a = std::f64::consts::TAU * j as f64 / sides as f64;
            m.soup.vertices.push([x + r * a.cos(), y + r * a.sin(), z]);
        }
    }
    let v = |k: usize, j: usize| base + (k * sides + j % sides) as u64;
    for k in 0..nz {
        for j in 0..sides {
            m.soup.triangles.push([v(k, j), v(k, j + 1), v(k + 1, j + 1)]);
            m.soup.triangles.push([v(k, j), v(k + 1, j + 1), v(k + 1, j)]);
        }
    }
    for (k, z) in [(0, 0.0), (nz, top)] {
        m.soup.vertices.push([x, y, z]);
        let c = (m.soup.vertices.len() - 1) as u64;
        for j in 0..sides {
            if k == 0 {
                m.soup.triangles.push([c, v(k, j + 1), v(k, j)]);
            } else {
                m.soup.triangles.push([c, v(k, j), v(k, j + 1)]);
            }
        }
    }
}

fn forest(name: &str, triangles: usize, seed: u64) -> (ScenarioSettings, TriangleSoup) {
    const W: f64 = 32.0;
    const H: f64 = 14.0;
    const TOP: f64 = 6.0;
    const SPACING: f64 = 1.4;
    const SIDES: usize = 8;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Dart throwing in x ∈ [4, 28], y ∈ [0.5, 13.5]: a fixed number of draws, so the count
    // depends on the seed alone.
    let mut poles: Vec<[f64; 3]> = Vec::new();
    for _ in 0..4000 {
        let (x, y) = (rng.random_range(4.0..W - 4.0), rng.random_range(0.5..H - 0.5));
        let r = rng.random_range(0.04..0.12);
        if poles.iter().all(|p| (p[0] - x).hypot(p[1] - y) >= SPACING) {
            poles.push([x, y, r]);
        }
    }
    // Half the budget on the ground, half on the poles' sides (2 · SIDES per row) and caps.
    let per_pole = (triangles / 2) / poles.len().max(1);
    let nz = (per_pole.saturating_sub(2 * SIDES) / (2 * SIDES)).max(1);
    let mut m = MeshBuilder::default();
    for p in &poles {
        pole(&mut m, p[0], p[1], p[2], TOP, SIDES, nz);
    }
    let c = cell_size(W * H, triangles.saturating_sub(m.soup.triangles.len()));
    m.grid([0.0, 0.0, 0.0], [W, 0.0, 0.0], [0.0, H, 0.0], cells(W, c), cells(H, c));
    let mut s =
        settings(name, [0.0, 0.0, 0.5], [W, H, 4.0], [1.5, H / 2.0, 1.5], [W - 1.5, H / 2.0, 1.5], 0.3, 500, 20, 80.0);
    s.seed = seed;
    (s, m.soup)
}

fn stairs(name: &str, triangles: usize, seed: u64) -> (ScenarioSettings, TriangleSoup) {
    const W: f64 = 10.0;
    const D: f64 = 8.0;
    const STOREY: f64 = 3.0;
    const FLOORS: usize = 3;
    const SLAB: f64 = 0.2;
    // The opening, x ∈ [x0, x0 + OPEN_X] at one end, y ∈ [D − OPEN_Y, D] along the back wall;
    // its staircase 1.1 m wide along the back wall, 15 steps of 0.2 m rise and 0.27 m run.
    const OPEN_X: f64 = 4.4;
    const OPEN_Y: f64 = 2.6;
    const STAIR_W: f64 = 1.1;
    const STEPS: usize = 15;
    const RUN: f64 = 0.27;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut m = MeshBuilder::default();
    let mut ends: Vec<bool> = Vec::new();
    for f in 1..FLOORS {
        // Each opening at the west (false) or the east (true) end, the first one at random and
        // then alternating, so that the flight crosses each storey.
        let east = if f == 1 { rng.random_range(0.0..1.0) < 0.5 } else { !ends[f - 2] };
        ends.push(east);
        let z0 = f as f64 * STOREY - SLAB;
        let z1 = f as f64 * STOREY;
        let x0 = if east { W - OPEN_X } else { 0.0 };
        let (ox0, ox1, oy0) = (x0, x0 + OPEN_X, D - OPEN_Y);
        // The slab around the opening.
        m.cuboid([0.0, 0.0, z0], [W, oy0, z1]);
        if ox0 > 0.0 {
            m.cuboid([0.0, oy0, z0], [ox0, D, z1]);
        }
        if ox1 < W {
            m.cuboid([ox1, oy0, z0], [W, D, z1]);
        }
        // The staircase climbs toward the building's inner side, its top step at the slab.
        let floor = (f - 1) as f64 * STOREY;
        let rise = (z1 - floor) / STEPS as f64;
        for k in 0..STEPS {
            let (a, b) = if east {
                (W - (k + 1) as f64 * RUN, W - k as f64 * RUN)
            } else {
                (k as f64 * RUN, (k + 1) as f64 * RUN)
            };
            let (a, b) = if east { (a - 0.2, b - 0.2) } else { (a + 0.2, b + 0.2) };
            m.cuboid([a, D - STAIR_W, floor], [b, D, floor + (k + 1) as f64 * rise]);
        }
    }
    let h = FLOORS as f64 * STOREY;
    let area = 2.0 * W * D + 2.0 * (W + D) * h;
    let c = cell_size(area, triangles.saturating_sub(m.soup.triangles.len()));
    shell(&mut m, [0.0, 0.0, 0.0], [W, D, h], c);
    // Start on the ground floor at the end away from the first opening, goal on the top floor
    // away from the last one, both over the front half.
    let x_away = |east: bool| if east { 1.5 } else { W - 1.5 };
    let start = [x_away(ends[0]), 2.0, 1.5];
    let goal = [x_away(*ends.last().expect("two slabs")), 2.0, (FLOORS - 1) as f64 * STOREY + 1.5];
    let mut s = settings(name, [0.0, 0.0, 0.0], [W, D, h], start, goal, 0.3, 500, 20, 80.0);
    s.seed = seed;
    (s, m.soup)
}

fn city(name: &str, triangles: usize, seed: u64) -> (ScenarioSettings, TriangleSoup) {
    const BLOCKS: usize = 5;
    const BLOCK: f64 = 8.0;
    const STREET: f64 = 4.0;
    const PITCH: f64 = BLOCK + STREET;
    let extent = BLOCKS as f64 * PITCH + STREET;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Buildings fill their block less a 0.5 m pavement; about one block in six is a park.
    let mut buildings = Vec::new();
    for i in 0..BLOCKS {
        for j in 0..BLOCKS {
            let h: f64 = rng.random_range(8.0..20.0);
            if rng.random_range(0.0..1.0) < 0.16 {
                continue;
            }
            let (x, y) = (STREET + i as f64 * PITCH + 0.5, STREET + j as f64 * PITCH + 0.5);
            buildings.push(([x, y, 0.0], [x + BLOCK - 1.0, y + BLOCK - 1.0, h]));
        }
    }
    // One cell size c for every surface, so the density is even: N/2 cells over the total area.
    let side = BLOCK - 1.0;
    let area: f64 = extent * extent + buildings.iter().map(|(_, hi)| 4.0 * side * hi[2] + side * side).sum::<f64>();
    let c = (area / (triangles as f64 / 2.0)).sqrt();
    let cells = |len: f64| ((len / c).round() as usize).max(1);
    let mut m = MeshBuilder::default();
    m.grid([0.0, 0.0, 0.0], [extent, 0.0, 0.0], [0.0, extent, 0.0], cells(extent), cells(extent));
    for (lo, hi) in &buildings {
        let (dx, dy, dz) = (hi[0] - lo[0], hi[1] - lo[1], hi[2]);
        let (nx, ny, nz) = (cells(dx), cells(dy), cells(dz));
        m.grid(*lo, [dx, 0.0, 0.0], [0.0, 0.0, dz], nx, nz);
        m.grid([lo[0], hi[1], 0.0], [dx, 0.0, 0.0], [0.0, 0.0, dz], nx, nz);
        m.grid(*lo, [0.0, dy, 0.0], [0.0, 0.0, dz], ny, nz);
        m.grid([hi[0], lo[1], 0.0], [0.0, dy, 0.0], [0.0, 0.0, dz], ny, nz);
        m.grid([lo[0], lo[1], hi[2]], [dx, 0.0, 0.0], [0.0, dy, 0.0], nx, ny);
    }
    let (a, b) = (STREET / 2.0, extent - STREET / 2.0);
    let mut s = settings(name, [0.0, 0.0, 0.5], [extent, extent, 6.0], [a, a, 2.0], [b, b, 2.0], 0.5, 500, 30, 120.0);
    s.seed = seed;
    (s, m.soup)
}

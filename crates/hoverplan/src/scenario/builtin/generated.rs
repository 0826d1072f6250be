//! Large generated worlds for scale tests: a cave (the built-in CAVE's tube, tessellated finer)
//! and a city (streets between tessellated buildings), each of about a requested number of
//! triangles, deterministic given a seed.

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
}

impl WorldKind {
    /// `cave` or `city`.
    pub fn name(self) -> &'static str {
        match self {
            WorldKind::Cave => "cave",
            WorldKind::City => "city",
        }
    }
}

/// A world of `kind` with about `triangles` triangles (the cave exactly a multiple of its ring
/// size, the city within a few per cent), named `<kind>-<triangles>`.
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
    }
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

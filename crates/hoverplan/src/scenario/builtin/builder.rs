//! A small mesh builder for the built-in worlds: boxes and subdivided quads with shared vertices.

use crate::env::TriangleSoup;

/// Accumulates triangles with shared vertices.
#[derive(Default)]
pub(crate) struct MeshBuilder {
    pub soup: TriangleSoup,
}

fn add(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

impl MeshBuilder {
    fn vertex(&mut self, p: [f64; 3]) -> u64 {
        self.soup.vertices.push(p);
        (self.soup.vertices.len() - 1) as u64
    }

    /// A quad `origin + s u + t v`, s, t ∈ [0, 1], split into `nu × nv` cells (2 nu nv triangles).
    pub fn grid(&mut self, origin: [f64; 3], u: [f64; 3], v: [f64; 3], nu: usize, nv: usize) {
        let base = self.soup.vertices.len() as u64;
        for j in 0..=nv {
            for i in 0..=nu {
                let p = add(add(origin, u, i as f64 / nu as f64), v, j as f64 / nv as f64);
                self.vertex(p);
            }
        }
        let w = (nu + 1) as u64;
        for j in 0..nv as u64 {
            for i in 0..nu as u64 {
                let k = base + j * w + i;
                self.soup.triangles.push([k, k + 1, k + w + 1]);
                self.soup.triangles.push([k, k + w + 1, k + w]);
            }
        }
    }

    /// A closed axis-aligned box (12 triangles, 8 shared vertices).
    pub fn cuboid(&mut self, lo: [f64; 3], hi: [f64; 3]) {
        let base = self.soup.vertices.len() as u64;
        for k in 0..8 {
            let p = [
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            ];
            self.vertex(p);
        }
        const FACES: [[u64; 4]; 6] =
            [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        for f in FACES {
            self.soup.triangles.push([base + f[0], base + f[1], base + f[2]]);
            self.soup.triangles.push([base + f[0], base + f[2], base + f[3]]);
        }
    }

    /// The six inner faces of a room `lo..hi`, each subdivided: floor and ceiling `nx × ny`, the
    /// walls `nx × nz` and `ny × nz`.
    pub fn room(&mut self, lo: [f64; 3], hi: [f64; 3], nx: usize, ny: usize, nz: usize) {
        let (dx, dy, dz) = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
        self.grid(lo, [dx, 0.0, 0.0], [0.0, dy, 0.0], nx, ny);
        self.grid([lo[0], lo[1], hi[2]], [dx, 0.0, 0.0], [0.0, dy, 0.0], nx, ny);
        self.grid(lo, [dx, 0.0, 0.0], [0.0, 0.0, dz], nx, nz);
        self.grid([lo[0], hi[1], lo[2]], [dx, 0.0, 0.0], [0.0, 0.0, dz], nx, nz);
        self.grid(lo, [0.0, dy, 0.0], [0.0, 0.0, dz], ny, nz);
        self.grid([hi[0], lo[1], lo[2]], [0.0, dy, 0.0], [0.0, 0.0, dz], ny, nz);
    }
}

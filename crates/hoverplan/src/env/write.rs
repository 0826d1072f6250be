//! Mesh writers (OBJ, binary STL, binary little-endian PLY), atomic like every output.

use super::TriangleSoup;
use crate::atomic::write_atomic_with;
use std::path::Path;

/// Writes a Wavefront OBJ with shortest round-trip decimal coordinates (reading it back gives the
/// same f64 values).
pub fn write_obj(soup: &TriangleSoup, path: &Path) -> std::io::Result<()> {
    write_atomic_with(path, |w| {
        writeln!(w, "# hoverplan mesh: {} vertices, {} triangles", soup.vertices.len(), soup.triangles.len())?;
        for v in &soup.vertices {
            writeln!(w, "v {:?} {:?} {:?}", v[0], v[1], v[2])?;
        }
        for t in &soup.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    })
}

/// Writes a binary STL (coordinates rounded to f32, as the format requires).
pub fn write_stl(soup: &TriangleSoup, path: &Path) -> std::io::Result<()> {
    write_atomic_with(path, |w| {
        let mut header = [0u8; 80];
        let tag = b"hoverplan binary STL";
        header[..tag.len()].copy_from_slice(tag);
        w.write_all(&header)?;
        w.write_all(&(soup.triangles.len() as u32).to_le_bytes())?;
        for t in &soup.triangles {
            let [a, b, c] = t.map(|k| soup.vertices[k as usize]);
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(f64::MIN_POSITIVE);
            for x in n.iter().map(|x| x / len).chain(a).chain(b).chain(c) {
                w.write_all(&(x as f32).to_le_bytes())?;
            }
            w.write_all(&[0, 0])?;
        }
        Ok(())
    })
}

/// Writes a binary little-endian PLY with double-precision vertices.
pub fn write_ply(soup: &TriangleSoup, path: &Path) -> std::io::Result<()> {
    write_atomic_with(path, |w| {
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment hoverplan mesh\nelement vertex {}\n\
             property double x\nproperty double y\nproperty double z\nelement face {}\n\
             property list uchar uint vertex_indices\nend_header\n",
            soup.vertices.len(),
            soup.triangles.len()
        )?;
        for v in &soup.vertices {
            for x in v {
                w.write_all(&x.to_le_bytes())?;
            }
        }
        for t in &soup.triangles {
            w.write_all(&[3u8])?;
            for k in t {
                w.write_all(&(*k as u32).to_le_bytes())?;
            }
        }
        Ok(())
    })
}

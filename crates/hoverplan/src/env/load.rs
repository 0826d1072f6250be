//! Mesh loading by file extension: Wavefront OBJ (tobj; polygons fan-triangulated), STL ASCII and
//! binary (stl_io), PLY ASCII and binary (our reader in `ply`).

use super::{EnvError, TriangleSoup};
use std::io::BufReader;
use std::path::Path;

/// The mesh file formats hoverplan reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ.
    Obj,
    /// STL, ASCII or binary.
    Stl,
    /// Stanford PLY, ASCII or binary.
    Ply,
}

impl MeshFormat {
    /// The format a path's extension names (case-insensitive).
    pub fn from_path(path: &Path) -> Result<Self, EnvError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Ok(MeshFormat::Obj),
            "stl" => Ok(MeshFormat::Stl),
            "ply" => Ok(MeshFormat::Ply),
            _ => Err(EnvError::UnknownFormat { path: path.to_path_buf(), ext }),
        }
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Obj => "obj",
            MeshFormat::Stl => "stl",
            MeshFormat::Ply => "ply",
        }
    }
}

/// Reads a mesh file into a triangle soup (not yet validated; see
/// [`Environment::from_soup`](super::Environment::from_soup)).
pub fn load_mesh(path: &Path) -> Result<TriangleSoup, EnvError> {
    let format = MeshFormat::from_path(path)?;
    let io = |cause| EnvError::Io { path: path.to_path_buf(), cause };
    let file = std::fs::File::open(path).map_err(io)?;
    match format {
        // STL and PLY are streamed through a buffer, never held whole next to the soup.
        MeshFormat::Stl => read_stl(&mut BufReader::new(file), path),
        MeshFormat::Ply => super::ply::read_ply(&mut BufReader::with_capacity(1 << 16, file))
            .map_err(|(location, message)| EnvError::Parse { path: path.to_path_buf(), location, message }),
        _ => {
            let bytes = std::fs::read(path).map_err(io)?;
            parse_mesh(&bytes, format, path)
        }
    }
}

/// Parses mesh file contents in `format`; `path` names the source in errors.
pub fn parse_mesh(bytes: &[u8], format: MeshFormat, path: &Path) -> Result<TriangleSoup, EnvError> {
    match format {
        MeshFormat::Obj => load_obj(bytes, path),
        MeshFormat::Stl => read_stl(&mut std::io::Cursor::new(bytes), path),
        MeshFormat::Ply => super::ply::parse_ply(bytes).map_err(|(location, message)| EnvError::Parse {
            path: path.to_path_buf(),
            location,
            message,
        }),
    }
}

fn read_stl<R: std::io::Read + std::io::Seek>(r: &mut R, path: &Path) -> Result<TriangleSoup, EnvError> {
    let mesh = stl_io::read_stl(r).map_err(|e| EnvError::Parse {
        path: path.to_path_buf(),
        location: None,
        message: format!("not a valid ASCII or binary STL file: {e}"),
    })?;
    Ok(TriangleSoup {
        vertices: mesh.vertices.iter().map(|v| v.0.map(f64::from)).collect(),
        triangles: mesh.faces.iter().map(|f| f.vertices.map(|k| k as u64)).collect(),
    })
}

fn load_obj(bytes: &[u8], path: &Path) -> Result<TriangleSoup, EnvError> {
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let mut reader = std::io::Cursor::new(bytes);
    // Materials do not matter for collision; a missing .mtl file is not an error.
    let result = tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed));
    let models = match result {
        Ok((models, _materials)) => models,
        Err(e) => {
            let location = locate_obj_error(bytes);
            return Err(EnvError::Parse {
                path: path.to_path_buf(),
                message: match &location {
                    Some((_, what)) => format!("{e}: {what}"),
                    None => e.to_string(),
                },
                location: location.map(|(line, _)| format!("line {line}")),
            });
        }
    };
    let mut soup = TriangleSoup::default();
    for m in &models {
        let part = TriangleSoup {
            vertices: m.mesh.positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            triangles: m.mesh.indices.chunks_exact(3).map(|c| [c[0] as u64, c[1] as u64, c[2] as u64]).collect(),
        };
        soup.append(&part);
    }
    Ok(soup)
}

/// tobj reports what went wrong but not where; find the first `v` or `f` line that cannot be
/// read, so the user gets a line number.
fn locate_obj_error(bytes: &[u8]) -> Option<(usize, String)> {
    let text = String::from_utf8_lossy(bytes);
    let mut vertices: i64 = 0;
    for (i, line) in text.lines().enumerate() {
        let mut tok = line.split_whitespace();
        match tok.next() {
            Some("v") => {
                let coords: Vec<&str> = tok.collect();
                if coords.len() < 3 || coords.iter().take(3).any(|c| c.parse::<f64>().is_err()) {
                    return Some((i + 1, format!("vertex line {:?} needs three numbers", line.trim())));
                }
                vertices += 1;
            }
            Some("f") => {
                let corners: Vec<&str> = tok.collect();
                if corners.len() < 3 {
                    return Some((i + 1, format!("face {:?} has fewer than three corners", line.trim())));
                }
                for c in corners {
                    let idx = c.split('/').next().unwrap_or("");
                    match idx.parse::<i64>() {
                        Ok(k) if k > 0 && k <= vertices => {}
                        Ok(k) if k < 0 && -k <= vertices => {}
                        Ok(k) => {
                            return Some((
                                i + 1,
                                format!("face index {k} does not name one of the {vertices} vertices defined so far"),
                            ))
                        }
                        Err(_) => return Some((i + 1, format!("face corner {c:?} is not a vertex index"))),
                    }
                }
            }
            _ => {}
        }
    }
    None
}

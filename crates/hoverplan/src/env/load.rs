//! Mesh loading by file extension: Wavefront OBJ (`obj`: polygons fan-triangulated, polylines and
//! points kept as zero-area triangles), STL ASCII and binary (`stl`), PLY ASCII and binary
//! (`ply`). Every reader takes the file whole or refuses it with the file, the element and the
//! counts: no count mismatch, truncation or trailing data is passed over.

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
    let t0 = std::time::Instant::now();
    let soup = read_mesh(path)?;
    tracing::debug!(path = %path.display(), parse_s = t0.elapsed().as_secs_f64(), "mesh parsed");
    Ok(soup)
}

/// [`load_mesh`] without its timing.
fn read_mesh(path: &Path) -> Result<TriangleSoup, EnvError> {
    let format = MeshFormat::from_path(path)?;
    let io = |cause| EnvError::Io { path: path.to_path_buf(), cause };
    let file = std::fs::File::open(path).map_err(io)?;
    let parse = |(location, message)| EnvError::Parse { path: path.to_path_buf(), location, message };
    match format {
        // STL and PLY are streamed through a buffer, never held whole next to the soup.
        MeshFormat::Stl => {
            let len = file.metadata().map_err(io)?.len();
            super::stl::read_stl(&mut BufReader::with_capacity(1 << 16, file), len).map_err(parse)
        }
        MeshFormat::Ply => super::ply::read_ply(&mut BufReader::with_capacity(1 << 16, file)).map_err(parse),
        MeshFormat::Obj => {
            drop(file);
            let bytes = std::fs::read(path).map_err(io)?;
            super::obj::parse_obj(&bytes).map_err(parse)
        }
    }
}

/// Parses mesh file contents in `format`; `path` names the source in errors.
pub fn parse_mesh(bytes: &[u8], format: MeshFormat, path: &Path) -> Result<TriangleSoup, EnvError> {
    let parsed = match format {
        MeshFormat::Obj => super::obj::parse_obj(bytes),
        MeshFormat::Stl => super::stl::read_stl(&mut std::io::Cursor::new(bytes), bytes.len() as u64),
        MeshFormat::Ply => super::ply::parse_ply(bytes),
    };
    parsed.map_err(|(location, message)| EnvError::Parse { path: path.to_path_buf(), location, message })
}

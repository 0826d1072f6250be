//! Mesh files in every supported format load to the same triangles; every bad input class gives
//! its own error naming the file.

use hoverplan::env::{load_mesh, write_obj, write_ply, write_stl, EnvError, Environment, TriangleSoup};
use std::path::{Path, PathBuf};

fn tetra() -> TriangleSoup {
    TriangleSoup {
        vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}

/// The triangles as sorted corner coordinates, to compare soups regardless of vertex sharing.
fn corners(soup: &TriangleSoup) -> Vec<[[f64; 3]; 3]> {
    let mut v: Vec<_> = soup.triangles.iter().map(|t| t.map(|k| soup.vertices[k as usize])).collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn obj_stl_ply_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let soup = tetra();
    for (name, w) in [
        ("t.obj", write_obj as fn(&TriangleSoup, &Path) -> std::io::Result<()>),
        ("t.stl", write_stl),
        ("t.ply", write_ply),
    ] {
        let p = dir.path().join(name);
        w(&soup, &p).unwrap();
        let back = load_mesh(&p).unwrap();
        assert_eq!(corners(&back), corners(&soup), "{name}");
        let env = Environment::load(&p).unwrap();
        assert_eq!(env.stats().triangles, 4);
    }
}

#[test]
fn obj_polygons_are_triangulated_and_objects_merged() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "quad.OBJ",
        b"mtllib missing.mtl\no a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 5/1 6/1 7/1\nf -3 -2 -1\n",
    );
    let soup = load_mesh(&p).unwrap();
    assert_eq!(soup.triangles.len(), 4);
    let env = Environment::from_soup(&soup, &p).unwrap();
    // The second face repeats the first: both kept (a soup keeps what it is given).
    assert_eq!(env.stats().triangles, 4);
}

#[test]
fn stl_ascii_and_ply_ascii_and_big_endian_load() {
    let dir = tempfile::tempdir().unwrap();
    let stl = write(
        dir.path(),
        "a.stl",
        b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
    );
    assert_eq!(load_mesh(&stl).unwrap().triangles.len(), 1);
    let ply = write(
        dir.path(),
        "a.ply",
        b"ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 9\n1 0 0 9\n1 1 0 9\n0 1 0 9\n4 0 1 2 3\n",
    );
    let s = load_mesh(&ply).unwrap();
    assert_eq!((s.vertices.len(), s.triangles.len()), (4, 2));
    let mut be = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar ushort vertex_indices\nend_header\n".to_vec();
    for v in [[0.0f64, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.5]] {
        for x in v {
            be.extend_from_slice(&x.to_be_bytes());
        }
    }
    be.push(3);
    for k in [0u16, 1, 2] {
        be.extend_from_slice(&k.to_be_bytes());
    }
    let p = write(dir.path(), "be.ply", &be);
    let s = load_mesh(&p).unwrap();
    assert_eq!(s.vertices[2], [0.0, 2.0, 0.5]);
    assert_eq!(s.triangles, vec![[0, 1, 2]]);
}

fn err(dir: &Path, name: &str, bytes: &[u8]) -> EnvError {
    let p = write(dir, name, bytes);
    let e = Environment::load(&p).unwrap_err();
    assert!(e.to_string().contains(name), "error must name the file: {e}");
    e
}

#[test]
fn each_bad_input_class_has_its_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let e = Environment::load(&d.join("nope.obj")).unwrap_err();
    assert!(matches!(e, EnvError::Io { .. }) && e.to_string().contains("nope.obj"), "{e}");
    let e = err(d, "mesh.dae", b"<collada/>");
    assert!(matches!(e, EnvError::UnknownFormat { .. }), "{e}");
    let e = err(d, "bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 x 0\nf 1 2 3\n");
    assert!(matches!(&e, EnvError::Parse { location: Some(l), .. } if l == "line 3"), "{e}");
    let e = err(d, "range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    assert!(e.to_string().contains("line 4"), "{e}");
    let e = err(d, "empty.obj", b"# nothing\nv 0 0 0\n");
    assert!(matches!(e, EnvError::NoTriangles { .. }), "{e}");
    let e = err(d, "nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    assert!(matches!(e, EnvError::NonFinite { vertex: 1, .. }), "{e}");
    let e = err(d, "flat.obj", b"v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n");
    assert!(matches!(e, EnvError::NoTriangles { dropped: 1, .. }), "{e}");
    let e = err(d, "junk.stl", b"\x00\x01garbage that is not an stl");
    assert!(matches!(e, EnvError::Parse { .. }), "{e}");
    let e = err(d, "trunc.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x00\x00");
    assert!(matches!(&e, EnvError::Parse { location: Some(l), .. } if l.starts_with("byte")), "{e}");
    let e = err(d, "idx.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n");
    assert!(matches!(e, EnvError::IndexOutOfRange { index: 5, vertex_count: 3, .. }), "{e}");
    let e = err(d, "word.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 zero 0\n");
    assert!(matches!(&e, EnvError::Parse { location: Some(l), .. } if l == "line 8"), "{e}");
    let e = err(d, "nohdr.ply", b"plyx\n");
    assert!(matches!(e, EnvError::Parse { .. }), "{e}");
}

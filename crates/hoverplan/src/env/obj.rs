//! A strict, parallel Wavefront OBJ reader: geometry is read whole or the file is refused.
//!
//! - `v x y z [w]` (or `v x y z r g b`, vertex colours): three, four, six or seven numbers;
//! - `f` with three or more corners `i`, `i/t`, `i//n` or `i/t/n`, fan-triangulated; an index is
//!   1-based, or negative counting back from the last vertex defined so far, and must name a
//!   vertex defined before the face;
//! - `l` polylines (each consecutive pair a segment) and `p` points: kept as the zero-area
//!   triangles `[a, b, b]` and `[a, a, a]` they are, which block space as segments and points;
//! - texture, normal, grouping and material statements are skipped; free-form geometry
//!   (`cstype`, `curv`, `surf`, …) and unknown statements are refused, as are lines that are
//!   not text. A `\` at the end of a line continues it.
//!
//! The bytes are cut at line ends into one chunk per worker, the chunks parsed in parallel and
//! their vertex and line counts added up in file order, so errors name the same line whatever
//! the number of threads.

use super::TriangleSoup;
use rayon::prelude::*;

/// A parse failure: an optional location ("line 7") and a message.
pub(crate) type ObjError = (Option<String>, String);

/// Chunks smaller than this are not worth a task of their own.
const MIN_CHUNK: usize = 1 << 20;

/// Statements that carry no geometry a planner needs.
const SKIPPED: &[&[u8]] = &[
    b"vt",
    b"vn",
    b"vp",
    b"g",
    b"o",
    b"s",
    b"usemtl",
    b"mtllib",
    b"lod",
    b"maplib",
    b"usemap",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"call",
    b"csh",
];

/// Free-form geometry statements: their surfaces cannot be read as triangles.
const FREE_FORM: &[&[u8]] = &[
    b"cstype", b"deg", b"bmat", b"step", b"curv", b"curv2", b"surf", b"parm", b"trim", b"hole", b"scrv", b"sp", b"end",
    b"con", b"mg",
];

/// What one chunk holds: its vertices; its triangles' corners as written (1-based, or negative
/// counting back from the vertices defined so far in the whole file), how many vertices the
/// chunk had defined when each triangle was read, and where each triangle's line starts (a line
/// index within the chunk); and its number of lines.
#[derive(Default)]
struct Chunk {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[i64; 3]>,
    locals: Vec<u32>,
    lines_of: Vec<u32>,
    lines: usize,
}

/// Parses OBJ bytes into a triangle soup.
pub(crate) fn parse_obj(bytes: &[u8]) -> Result<TriangleSoup, ObjError> {
    let chunks = split(bytes, rayon::current_num_threads());
    let parsed: Vec<Result<Chunk, (usize, String)>> = chunks.par_iter().map(|c| parse_chunk(c)).collect();
    // Line and vertex offsets of each chunk, in file order.
    let mut line_base = 0usize;
    let mut vertex_base = 0u64;
    let mut bases = Vec::with_capacity(parsed.len());
    let mut done = Vec::with_capacity(parsed.len());
    for p in parsed {
        match p {
            Err((line, msg)) => return Err((Some(format!("line {}", line_base + line + 1)), msg)),
            Ok(c) => {
                bases.push((line_base, vertex_base));
                line_base += c.lines;
                vertex_base += c.vertices.len() as u64;
                done.push(c);
            }
        }
    }
    // Each chunk resolves its corners straight into its own part of the soup's triangles.
    let mut triangles = vec![[0u64; 3]; done.iter().map(|c| c.triangles.len()).sum()];
    let mut parts = Vec::with_capacity(done.len());
    let mut rest = triangles.as_mut_slice();
    for c in &done {
        let (part, tail) = rest.split_at_mut(c.triangles.len());
        parts.push(part);
        rest = tail;
    }
    let resolved: Vec<Result<(), ObjError>> =
        done.par_iter().zip(parts).zip(&bases).map(|((c, part), &(line0, v0))| resolve(c, line0, v0, part)).collect();
    resolved.into_iter().collect::<Result<(), _>>()?;
    let mut vertices = Vec::with_capacity(vertex_base as usize);
    for c in done {
        vertices.extend_from_slice(&c.vertices);
    }
    Ok(TriangleSoup { vertices, triangles })
}

/// Cuts `bytes` into about `parts` pieces, each ending at a line end that no `\` continues.
fn split(bytes: &[u8], parts: usize) -> Vec<&[u8]> {
    let size = (bytes.len() / parts.max(1)).max(MIN_CHUNK);
    let mut out = Vec::new();
    let mut start = 0;
    while start < bytes.len() {
        let mut end = (start + size).min(bytes.len());
        while end < bytes.len() {
            match bytes[end..].iter().position(|&b| b == b'\n') {
                None => end = bytes.len(),
                Some(k) => {
                    end += k + 1;
                    if !continued(&bytes[start..end - 1]) {
                        break;
                    }
                }
            }
        }
        out.push(&bytes[start..end]);
        start = end;
    }
    out
}

/// Does this line (without its `\n`) end in a continuation `\`?
fn continued(line: &[u8]) -> bool {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    line.last() == Some(&b'\\')
}

/// Parses one chunk; an error carries the chunk's line index.
fn parse_chunk(bytes: &[u8]) -> Result<Chunk, (usize, String)> {
    let mut c = Chunk::default();
    let mut logical: Vec<u8> = Vec::new();
    let mut first = 0usize;
    let mut pending = false;
    let mut polygon: Vec<i64> = Vec::new();
    for (k, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        if !pending {
            first = k;
            logical.clear();
        }
        if let Some(head) = raw.strip_suffix(b"\\") {
            logical.extend_from_slice(head);
            logical.push(b' ');
            pending = true;
            continue;
        }
        let line: &[u8] = if pending {
            logical.extend_from_slice(raw);
            pending = false;
            &logical
        } else {
            raw
        };
        statement(line, &mut c, &mut polygon, first as u32).map_err(|m| (first, m))?;
    }
    if pending {
        statement(&logical, &mut c, &mut polygon, first as u32).map_err(|m| (first, m))?;
    }
    c.lines = bytes.iter().filter(|&&b| b == b'\n').count() + usize::from(bytes.last().is_some_and(|&b| b != b'\n'));
    Ok(c)
}

fn statement(line: &[u8], c: &mut Chunk, polygon: &mut Vec<i64>, line_no: u32) -> Result<(), String> {
    let line = match line.iter().position(|&b| b == b'#') {
        Some(k) => &line[..k],
        None => line,
    };
    let mut tok = line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty());
    let Some(word) = tok.next() else { return Ok(()) };
    match word {
        b"v" => {
            let mut xyz = [0.0; 3];
            let mut n = 0;
            for t in tok {
                let x = number(t).ok_or_else(|| format!("vertex coordinate {:?} is not a number", text(t)))?;
                if n < 3 {
                    xyz[n] = x;
                }
                n += 1;
            }
            if !matches!(n, 3 | 4 | 6 | 7) {
                return Err(format!(
                    "a vertex line needs x y z (and optionally w, or r g b), found {n} numbers: {:?}",
                    text(line).trim()
                ));
            }
            c.vertices.push(xyz);
        }
        b"f" | b"l" | b"p" => {
            polygon.clear();
            let local = c.vertices.len() as u32;
            for t in tok {
                let idx = t.split(|&b| b == b'/').next().unwrap_or(b"");
                let index = integer(idx)
                    .filter(|&i| i != 0)
                    .ok_or_else(|| format!("corner {:?} is not a vertex index", text(t)))?;
                polygon.push(index);
            }
            let need = match word {
                b"f" => 3,
                b"l" => 2,
                _ => 1,
            };
            if polygon.len() < need {
                return Err(format!("{:?} has {} corners; it needs at least {need}", text(line).trim(), polygon.len()));
            }
            let mut push = |t: [i64; 3]| {
                c.triangles.push(t);
                c.locals.push(local);
                c.lines_of.push(line_no);
            };
            match word {
                b"f" => (1..polygon.len() - 1).for_each(|j| push([polygon[0], polygon[j], polygon[j + 1]])),
                b"l" => polygon.windows(2).for_each(|w| push([w[0], w[1], w[1]])),
                _ => polygon.iter().for_each(|&p| push([p, p, p])),
            }
        }
        w if SKIPPED.contains(&w) => {}
        w if FREE_FORM.contains(&w) => {
            return Err(format!("free-form geometry ({:?}) is not supported: export the surfaces as polygons", text(w)))
        }
        w => return Err(format!("unknown OBJ statement {:?}", text(w))),
    }
    Ok(())
}

/// Turns the chunk's corners into 0-based vertex indices, written to `out` (one per triangle);
/// `line0` and `v0` are the lines and vertices of the chunks before it.
fn resolve(c: &Chunk, line0: usize, v0: u64, out: &mut [[u64; 3]]) -> Result<(), ObjError> {
    for (((t, &local), &line), tri) in c.triangles.iter().zip(&c.locals).zip(&c.lines_of).zip(out) {
        let defined = v0 + local as u64;
        for (k, &index) in t.iter().enumerate() {
            let i = if index > 0 { index - 1 } else { defined as i64 + index };
            if i < 0 || i as u64 >= defined {
                return Err((
                    Some(format!("line {}", line0 + line as usize + 1)),
                    format!(
                        "index {index} does not name one of the {defined} vertices defined so far \
                         (is the file truncated, or the face before its vertices?)"
                    ),
                ));
            }
            tri[k] = i as u64;
        }
    }
    Ok(())
}

fn number(t: &[u8]) -> Option<f64> {
    std::str::from_utf8(t).ok()?.parse().ok()
}

/// A decimal integer with an optional sign, as `str::parse::<i64>` reads it (`None` when it
/// is not one or overflows), without building a string.
fn integer(t: &[u8]) -> Option<i64> {
    let (negative, digits) = match t.first() {
        Some(b'-') => (true, &t[1..]),
        Some(b'+') => (false, &t[1..]),
        _ => (false, t),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value: i64 = 0;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        let d = i64::from(d - b'0');
        value = value.checked_mul(10)?;
        value = if negative { value.checked_sub(d)? } else { value.checked_add(d)? };
    }
    Some(value)
}

fn text(t: &[u8]) -> String {
    String::from_utf8_lossy(t).into_owned()
}

#[cfg(test)]
mod tests {
    use super::integer;

    #[test]
    fn integers_are_read_as_str_parse_reads_them() {
        for t in [
            "1",
            "+7",
            "-3",
            "0",
            "-0",
            "007",
            "",
            "+",
            "-",
            "1a",
            " 1",
            "1 ",
            "--1",
            "+-1",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "1.0",
            "١",
        ] {
            assert_eq!(integer(t.as_bytes()), t.parse::<i64>().ok(), "{t:?}");
        }
    }
}

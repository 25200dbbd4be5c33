//! Wavefront OBJ reader and writer.
//!
//! The reader is a small parser of its own rather than `tobj`, because `tobj` (4.x, with
//! `single_index: false`) renumbers the positions of every model (`o`/`g`) separately, in the
//! order the faces first use them, and drops unreferenced positions: vertex ids would then no
//! longer equal the order of the `v` lines (e.g. stanford-bunny.obj would lose its 1113
//! unreferenced vertices, and `cow.obj` vertex 253 would be another vertex); its default
//! `Float` is also `f32`, and its errors do not name the face or the index. `tests/io.rs`
//! cross-checks this parser against `tobj` on the shipped meshes.
//!
//! What is read: `v x y z [w | r g b]` (the first three numbers), `vt u [v [w]]`, and
//! `f`/`fo` statements whose corners are `v`, `v/vt`, `v//vn` or `v/vt/vn`, with 1-based or
//! negative (relative) indices. Faces are indexed by POSITION only: texture and normal indices
//! never split a vertex. Polygons are fan-triangulated `(v0, vi, vi+1)`. Comments (`#` to the
//! end of the line), line continuations (`\` at the end of a line) and every other statement
//! (`vn`, `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, `p`, ...) are ignored; materials are never
//! loaded. Positive indices may refer to vertices defined later in the file.
use std::io::Write;

use super::{check_write_input, fan, finish, os_err, parse_f64, parse_i64, perr, show, strip_comment, tokens, IoError, Lines};
use crate::mesh::Mesh;

/// Everything the OBJ reader keeps: the mesh and the texture coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjData {
    /// Positions in `v`-line order, triangles, source polygon per triangle.
    pub mesh: Mesh,
    /// The `vt` lines in file order (`v` defaults to 0 when absent).
    pub texcoords: Vec<[f64; 2]>,
    /// For each triangle of `mesh`, the texture-coordinate index of each corner; `None` when
    /// some face corner has no `vt` index.
    pub triangle_texcoords: Option<Vec<[u32; 3]>>,
}

/// Read an OBJ file from its bytes (positions and faces only); see [`parse_obj`].
pub fn read_obj(bytes: &[u8]) -> Result<Mesh, IoError> {
    parse_obj(bytes).map(|d| d.mesh)
}

/// Calls `f(line_number, statement_tokens)` for every logical line (continuations joined,
/// comments removed) that has at least one token.
fn for_each_statement(
    bytes: &[u8],
    mut f: impl FnMut(usize, &mut dyn Iterator<Item = &[u8]>) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let mut lines = Lines::new(bytes);
    let mut joined: Vec<u8> = Vec::new();
    while let Some((ln, raw)) = lines.next() {
        let line: &[u8] = if raw.last() == Some(&b'\\') {
            joined.clear();
            joined.extend_from_slice(&raw[..raw.len() - 1]);
            joined.push(b' ');
            for (_, next) in lines.by_ref() {
                if next.last() == Some(&b'\\') {
                    joined.extend_from_slice(&next[..next.len() - 1]);
                    joined.push(b' ');
                } else {
                    joined.extend_from_slice(next);
                    break;
                }
            }
            &joined
        } else {
            raw
        };
        let mut toks = tokens(strip_comment(line)).peekable();
        if toks.peek().is_some() {
            f(ln, &mut toks)?;
        }
    }
    Ok(())
}

/// Resolve one OBJ index (1-based or negative relative) against `so_far` elements defined
/// before this line and `total` in the whole file; returns the 0-based index.
fn resolve(
    tok: &[u8],
    so_far: usize,
    total: usize,
    what: &str,
    whats: &str,
    ln: usize,
    face: u64,
) -> Result<u32, IoError> {
    let x = parse_i64(tok).ok_or_else(|| {
        perr(format!("line {ln}: face {face} has {what} index '{}', not an integer", show(tok)))
    })?;
    let idx: u64 = if x > 0 {
        let i = (x - 1) as u64;
        if i >= total as u64 {
            return Err(perr(format!(
                "line {ln}: face {face} refers to {what} {x} but the file has {total} {whats}"
            )));
        }
        i
    } else if x < 0 {
        let back = x.unsigned_abs();
        if back > so_far as u64 {
            return Err(perr(format!(
                "line {ln}: face {face} refers to {what} {x} (relative) but only {so_far} {whats} precede it"
            )));
        }
        so_far as u64 - back
    } else {
        return Err(perr(format!(
            "line {ln}: face {face} uses {what} index 0 (OBJ indices start at 1)"
        )));
    };
    u32::try_from(idx).map_err(|_| perr(format!("line {ln}: face {face}: {what} index {x} does not fit in u32")))
}

/// Parse an OBJ file: positions, fan-triangulated faces with their source polygon, and texture
/// coordinates. Errors name the line, the face (0-based polygon index) and the index as
/// written, e.g. `line 17: face 3 refers to vertex 99 but the file has 10 vertices`.
pub fn parse_obj(bytes: &[u8]) -> Result<ObjData, IoError> {
    // Pass 1: how many positions and texture coordinates the file defines, so that every
    // positive index can be checked where it is read (forward references are legal).
    let (mut total_v, mut total_vt) = (0usize, 0usize);
    for_each_statement(bytes, |_, toks| {
        match toks.next() {
            Some(b"v") => total_v += 1,
            Some(b"vt") => total_vt += 1,
            _ => {}
        }
        Ok(())
    })?;

    let mut positions: Vec<[f64; 3]> = Vec::with_capacity(total_v);
    let mut texcoords: Vec<[f64; 2]> = Vec::with_capacity(total_vt);
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut sources: Vec<u32> = Vec::new();
    let mut tri_vt: Vec<[u32; 3]> = Vec::new();
    let mut all_vt = true;
    let mut n_polys: u64 = 0;
    let mut poly_v: Vec<u32> = Vec::new();
    let mut poly_vt: Vec<u32> = Vec::new();
    let mut dummy: Vec<u32> = Vec::new();

    for_each_statement(bytes, |ln, toks| {
        let kw = toks.next().unwrap_or(b"");
        match kw {
            b"v" => {
                let mut c = [0.0f64; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let t = toks.next().ok_or_else(|| {
                        perr(format!(
                            "line {ln}: vertex {} has {k} coordinates, needs 3",
                            positions.len() + 1
                        ))
                    })?;
                    *slot = parse_f64(t).ok_or_else(|| {
                        perr(format!(
                            "line {ln}: vertex {} coordinate '{}' is not a number",
                            positions.len() + 1,
                            show(t)
                        ))
                    })?;
                }
                positions.push(c);
            }
            b"vt" => {
                let mut c = [0.0f64; 2];
                for (k, slot) in c.iter_mut().enumerate() {
                    match toks.next() {
                        Some(t) => {
                            *slot = parse_f64(t).ok_or_else(|| {
                                perr(format!(
                                    "line {ln}: texture coordinate {} value '{}' is not a number",
                                    texcoords.len() + 1,
                                    show(t)
                                ))
                            })?
                        }
                        None if k == 0 => {
                            return Err(perr(format!(
                                "line {ln}: texture coordinate {} has no values",
                                texcoords.len() + 1
                            )))
                        }
                        None => {}
                    }
                }
                texcoords.push(c);
            }
            b"f" | b"fo" => {
                let face = n_polys;
                if face > u32::MAX as u64 {
                    return Err(perr(format!("line {ln}: more than {} faces", u32::MAX)));
                }
                poly_v.clear();
                poly_vt.clear();
                let mut this_all_vt = true;
                for t in toks {
                    let mut parts = t.split(|&b| b == b'/');
                    let p = parts.next().unwrap_or(b"");
                    if p.is_empty() {
                        return Err(perr(format!(
                            "line {ln}: face {face} corner '{}' has no vertex index",
                            show(t)
                        )));
                    }
                    poly_v.push(resolve(p, positions.len(), total_v, "vertex", "vertices", ln, face)?);
                    match parts.next() {
                        Some(s) if !s.is_empty() => poly_vt.push(resolve(
                            s,
                            texcoords.len(),
                            total_vt,
                            "texture coordinate",
                            "texture coordinates",
                            ln,
                            face,
                        )?),
                        _ => this_all_vt = false,
                    }
                    if let Some(s) = parts.next() {
                        if !s.is_empty() && parse_i64(s).is_none() {
                            return Err(perr(format!(
                                "line {ln}: face {face} has normal index '{}', not an integer",
                                show(s)
                            )));
                        }
                    }
                    if parts.next().is_some() {
                        return Err(perr(format!(
                            "line {ln}: face {face} corner '{}' has more than three '/' fields",
                            show(t)
                        )));
                    }
                }
                if poly_v.len() < 3 {
                    return Err(perr(format!("line {ln}: face {face} has {} vertices", poly_v.len())));
                }
                fan(&poly_v, face as u32, &mut triangles, &mut sources);
                if all_vt && this_all_vt {
                    dummy.clear();
                    fan(&poly_vt, face as u32, &mut tri_vt, &mut dummy);
                } else {
                    all_vt = false;
                    tri_vt = Vec::new();
                }
                n_polys += 1;
            }
            _ => {}
        }
        Ok(())
    })?;

    let n_tris = triangles.len();
    let mesh = finish(positions, triangles, sources)?;
    let triangle_texcoords = if all_vt && tri_vt.len() == n_tris { Some(tri_vt) } else { None };
    Ok(ObjData { mesh, texcoords, triangle_texcoords })
}

/// Write an OBJ file: one `v` line per position (shortest round-trip `f64` text), then, when
/// `uv` is given (one `[u, v]` per vertex), one `vt` line per vertex and faces
/// `f a/a b/b c/c`; otherwise faces `f a b c` (1-based).
pub fn write_obj(
    mut w: impl Write,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: Option<&[[f64; 2]]>,
) -> Result<(), IoError> {
    check_write_input(positions, triangles, uv)?;
    writeln!(w, "# conformal: {} vertices, {} triangles", positions.len(), triangles.len())
        .map_err(os_err)?;
    for p in positions {
        writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2]).map_err(os_err)?;
    }
    if let Some(uv) = uv {
        for t in uv {
            writeln!(w, "vt {:?} {:?}", t[0], t[1]).map_err(os_err)?;
        }
    }
    for t in triangles {
        let (a, b, c) = (t[0] as u64 + 1, t[1] as u64 + 1, t[2] as u64 + 1);
        if uv.is_some() {
            writeln!(w, "f {a}/{a} {b}/{b} {c}/{c}").map_err(os_err)?;
        } else {
            writeln!(w, "f {a} {b} {c}").map_err(os_err)?;
        }
    }
    Ok(())
}

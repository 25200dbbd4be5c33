//! Stanford PLY reader and writer: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! The reader needs an element `vertex` with scalar properties `x`, `y`, `z` (any numeric
//! type; `float` values are widened exactly to `f64`) and an element `face` with a list
//! property `vertex_indices` (or `vertex_index`) whose count and item types are integers.
//! Every other property (normals, colours, other lists) and every other element (edges,
//! materials, ...) is skipped according to its declared types; `comment` and `obj_info` lines
//! are ignored. Texture coordinates are kept when the vertex element has `u`/`v` (or `s`/`t`,
//! `texture_u`/`texture_v`). Counts in the header are never trusted for allocation: an
//! absurd count only leads to a "file ends after ..." error. ASCII values are read as
//! whitespace-separated tokens; binary data must end exactly after the last element.
use std::collections::BTreeSet;
use std::io::Write;

use super::{bounded_capacity, check_write_input, fan, finish, os_err, parse_f64, parse_i64, perr, show, tokens, IoError};
use crate::mesh::Mesh;

/// Everything the PLY reader keeps: the mesh and, when present, per-vertex texture
/// coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct PlyData {
    /// Positions in file order, triangles, source polygon per triangle.
    pub mesh: Mesh,
    /// One `[u, v]` per vertex when the vertex element has both texture properties.
    pub uv: Option<Vec<[f64; 2]>>,
}

/// A scalar type of the PLY header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &[u8]) -> Option<Scalar> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

/// What the reader does with a property.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Skip,
    Coord(usize),
    Uv(usize),
    FaceList,
}

#[derive(Debug)]
struct Property {
    name: Vec<u8>,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    props: Vec<Property>,
    line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// A number read from the data section.
#[derive(Debug, Clone, Copy)]
enum Num {
    Int(i64),
    Float(f64),
}

impl Num {
    fn as_f64(self) -> f64 {
        match self {
            Num::Int(i) => i as f64,
            Num::Float(x) => x,
        }
    }
}

/// A position in the file for error messages.
#[derive(Debug, Clone, Copy)]
enum Loc {
    Line(usize),
    Byte(usize),
}

impl std::fmt::Display for Loc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Loc::Line(l) => write!(f, "line {l}"),
            Loc::Byte(b) => write!(f, "byte {b}"),
        }
    }
}

/// Cursor over the data section.
enum Data<'a> {
    Ascii { b: &'a [u8], pos: usize, line: usize },
    Bin { b: &'a [u8], pos: usize, offset: usize, big: bool },
}

impl<'a> Data<'a> {
    /// Where the cursor is (after whitespace), for error messages; formatting is deferred to
    /// the error path.
    fn loc(&mut self) -> Loc {
        self.skip_ws();
        match self {
            Data::Ascii { line, .. } => Loc::Line(*line),
            Data::Bin { pos, offset, .. } => Loc::Byte(pos.saturating_add(*offset)),
        }
    }

    /// ASCII: move past whitespace, counting lines.
    fn skip_ws(&mut self) {
        let Data::Ascii { b, pos, line } = self else { return };
        while let Some(&c) = b.get(*pos) {
            if c == b'\n' {
                *line += 1;
            }
            if c.is_ascii_whitespace() || c == 0x0b {
                *pos += 1;
            } else {
                break;
            }
        }
    }

    fn next_token(&mut self) -> Option<&'a [u8]> {
        self.skip_ws();
        let Data::Ascii { b, pos, .. } = self else { return None };
        let start = *pos;
        while let Some(&c) = b.get(*pos) {
            if c.is_ascii_whitespace() || c == 0x0b {
                break;
            }
            *pos += 1;
        }
        if *pos > start {
            b.get(start..*pos)
        } else {
            None
        }
    }

    /// Bytes left in a binary section (`usize::MAX` for ASCII: unknown).
    fn remaining(&self) -> usize {
        match self {
            Data::Ascii { .. } => usize::MAX,
            Data::Bin { b, pos, .. } => b.len().saturating_sub(*pos),
        }
    }

    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let Data::Bin { b, pos, .. } = self else { return None };
        let end = pos.checked_add(n)?;
        let s = b.get(*pos..end)?;
        *pos = end;
        Some(s)
    }

    /// Read one value of type `ty`; `what` describes it for the error message.
    fn read(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<Num, IoError> {
        if let Data::Ascii { .. } = self {
            let loc = self.loc();
            let tok = self
                .next_token()
                .ok_or_else(|| perr(format!("{loc}: PLY data ends before {}", what())))?;
            let loc = self.loc();
            return if ty.is_float() {
                parse_f64(tok).map(Num::Float).ok_or_else(|| {
                    perr(format!("{loc}: {} '{}' is not a number", what(), show(tok)))
                })
            } else {
                parse_i64(tok).map(Num::Int).ok_or_else(|| {
                    perr(format!("{loc}: {} '{}' is not an integer", what(), show(tok)))
                })
            };
        }
        let big = matches!(self, Data::Bin { big: true, .. });
        let loc = self.loc();
        let s = self
            .take(ty.size())
            .ok_or_else(|| perr(format!("{loc}: PLY data ends before {}", what())))?;
        let mut a = [0u8; 8];
        for (dst, src) in a.iter_mut().zip(s) {
            *dst = *src;
        }
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut x = [0u8; $n];
                x.copy_from_slice(&a[..$n]);
                if big {
                    <$t>::from_be_bytes(x)
                } else {
                    <$t>::from_le_bytes(x)
                }
            }};
        }
        Ok(match ty {
            Scalar::I8 => Num::Int(get!(i8, 1) as i64),
            Scalar::U8 => Num::Int(get!(u8, 1) as i64),
            Scalar::I16 => Num::Int(get!(i16, 2) as i64),
            Scalar::U16 => Num::Int(get!(u16, 2) as i64),
            Scalar::I32 => Num::Int(get!(i32, 4) as i64),
            Scalar::U32 => Num::Int(get!(u32, 4) as i64),
            Scalar::F32 => Num::Float(get!(f32, 4) as f64),
            Scalar::F64 => Num::Float(get!(f64, 8)),
        })
    }

    /// Skip one value without interpreting it (ASCII: one token).
    fn skip(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<(), IoError> {
        let loc = self.loc();
        let ok = match self {
            Data::Ascii { .. } => self.next_token().is_some(),
            Data::Bin { .. } => self.take(ty.size()).is_some(),
        };
        if ok {
            Ok(())
        } else {
            Err(perr(format!("{loc}: PLY data ends before {}", what())))
        }
    }

    /// Read a list length (a non-negative integer).
    fn read_len(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<u64, IoError> {
        let loc = self.loc();
        match self.read(ty, what)? {
            Num::Int(n) if n >= 0 => Ok(n as u64),
            Num::Int(n) => Err(perr(format!("{loc}: {} is negative ({n})", what()))),
            Num::Float(_) => Err(perr(format!("{loc}: {} has a floating-point type", what()))),
        }
    }
}

/// Parsed header: encoding, elements, and the byte offset where data starts.
fn parse_header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, usize, usize), IoError> {
    let mut pos = 0usize;
    let mut ln = 0usize;
    let mut encoding: Option<Encoding> = None;
    let mut elements: Vec<Element> = Vec::new();
    // Names seen, so that duplicate checks stay O(log n) however long the header is.
    let mut element_names: BTreeSet<Vec<u8>> = BTreeSet::new();
    let mut property_names: BTreeSet<Vec<u8>> = BTreeSet::new();
    loop {
        let rest = bytes.get(pos..).unwrap_or(b"");
        if rest.is_empty() {
            return Err(perr(if ln == 0 {
                "empty PLY file".to_string()
            } else {
                format!("PLY header has no end_header line (file ends after line {ln})")
            }));
        }
        let (line, next) = match rest.iter().position(|&c| c == b'\n') {
            Some(i) => (&rest[..i], pos + i + 1),
            None => (rest, bytes.len()),
        };
        pos = next;
        ln += 1;
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let mut t = tokens(line);
        let kw = t.next().unwrap_or(b"");
        if ln == 1 {
            if kw != b"ply" || t.next().is_some() {
                return Err(perr("line 1: not a PLY file (the first line must be 'ply')"));
            }
            continue;
        }
        match kw {
            b"format" => {
                if encoding.is_some() {
                    return Err(perr(format!("line {ln}: second 'format' line")));
                }
                let f = t.next().unwrap_or(b"");
                encoding = Some(match f {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::Little,
                    b"binary_big_endian" => Encoding::Big,
                    _ => return Err(perr(format!("line {ln}: unknown PLY format '{}'", show(f)))),
                });
            }
            b"comment" | b"obj_info" | b"" => {}
            b"element" => {
                let name = t.next().ok_or_else(|| perr(format!("line {ln}: element without a name")))?;
                let c = t.next().unwrap_or(b"");
                let count = match parse_i64(c) {
                    Some(n) if n >= 0 => n as u64,
                    _ => {
                        return Err(perr(format!(
                            "line {ln}: element '{}' count '{}' is not a non-negative integer",
                            show(name),
                            show(c)
                        )))
                    }
                };
                if !element_names.insert(name.to_vec()) {
                    return Err(perr(format!("line {ln}: second element '{}'", show(name))));
                }
                property_names.clear();
                elements.push(Element { name: name.to_vec(), count, props: Vec::new(), line: ln });
            }
            b"property" => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| perr(format!("line {ln}: property before any element")))?;
                let ty = t.next().unwrap_or(b"");
                let kind = if ty == b"list" {
                    let ct = t.next().unwrap_or(b"");
                    let it = t.next().unwrap_or(b"");
                    let count = Scalar::parse(ct)
                        .ok_or_else(|| perr(format!("line {ln}: unknown PLY type '{}'", show(ct))))?;
                    let item = Scalar::parse(it)
                        .ok_or_else(|| perr(format!("line {ln}: unknown PLY type '{}'", show(it))))?;
                    if count.is_float() {
                        return Err(perr(format!("line {ln}: list count type '{}' is not an integer type", show(ct))));
                    }
                    Kind::List { count, item }
                } else {
                    Kind::Scalar(
                        Scalar::parse(ty)
                            .ok_or_else(|| perr(format!("line {ln}: unknown PLY type '{}'", show(ty))))?,
                    )
                };
                let name = t.next().ok_or_else(|| perr(format!("line {ln}: property without a name")))?;
                if !property_names.insert(name.to_vec()) {
                    return Err(perr(format!("line {ln}: second property '{}'", show(name))));
                }
                el.props.push(Property { name: name.to_vec(), kind });
            }
            b"end_header" => break,
            _ => return Err(perr(format!("line {ln}: unknown PLY header line '{}'", show(kw)))),
        }
    }
    let encoding = encoding.ok_or_else(|| perr("PLY header has no 'format' line"))?;
    Ok((encoding, elements, pos, ln))
}

/// Read a PLY file from its bytes (positions and faces); see [`parse_ply`].
pub fn read_ply(bytes: &[u8]) -> Result<Mesh, IoError> {
    parse_ply(bytes).map(|d| d.mesh)
}

/// Parse a PLY file: positions, fan-triangulated faces with their source polygon, and
/// per-vertex texture coordinates when present. Errors name the line (ASCII) or byte offset
/// (binary) and the element, e.g. `line 20: face 3 refers to vertex 99 but the file has 10
/// vertices`.
pub fn parse_ply(bytes: &[u8]) -> Result<PlyData, IoError> {
    let (encoding, elements, start, header_lines) = parse_header(bytes)?;
    let body = bytes.get(start..).unwrap_or(b"");

    let vertex = elements
        .iter()
        .position(|e| e.name == b"vertex")
        .ok_or_else(|| perr("PLY header has no 'vertex' element"))?;
    let face = elements.iter().position(|e| e.name == b"face");
    for c in ["x", "y", "z"] {
        if !elements[vertex].props.iter().any(|p| p.name == c.as_bytes()) {
            return Err(perr(format!("PLY vertex element has no property '{c}'")));
        }
    }
    let face = face.ok_or_else(|| perr("PLY header has no 'face' element"))?;
    let nv = elements[vertex].count;
    let nf = elements[face].count;
    if nv > u32::MAX as u64 - 1 {
        return Err(perr(format!(
            "line {}: {nv} vertices is more than a u32 id can address",
            elements[vertex].line
        )));
    }
    if nf > u32::MAX as u64 {
        return Err(perr(format!("line {}: {nf} faces is more than a u32 id can address", elements[face].line)));
    }

    // Roles of the properties of every element.
    let mut roles: Vec<Vec<Role>> = Vec::with_capacity(elements.len());
    let mut have_uv = [false; 2];
    for (ei, e) in elements.iter().enumerate() {
        let mut r = Vec::with_capacity(e.props.len());
        for p in &e.props {
            let role = if ei == vertex {
                let coord = match p.name.as_slice() {
                    b"x" => Some(Role::Coord(0)),
                    b"y" => Some(Role::Coord(1)),
                    b"z" => Some(Role::Coord(2)),
                    b"u" | b"s" | b"texture_u" => Some(Role::Uv(0)),
                    b"v" | b"t" | b"texture_v" => Some(Role::Uv(1)),
                    _ => None,
                };
                match (coord, p.kind) {
                    (Some(Role::Coord(k)), Kind::List { .. }) => {
                        return Err(perr(format!(
                            "PLY vertex property '{}' is a list, expected a scalar",
                            ["x", "y", "z"].get(k).copied().unwrap_or("?")
                        )))
                    }
                    (Some(Role::Uv(k)), Kind::Scalar(_)) => {
                        if let Some(h) = have_uv.get_mut(k) {
                            if *h {
                                Role::Skip // a second name for the same coordinate: keep the first
                            } else {
                                *h = true;
                                Role::Uv(k)
                            }
                        } else {
                            Role::Skip
                        }
                    }
                    (Some(role @ Role::Coord(_)), Kind::Scalar(_)) => role,
                    _ => Role::Skip,
                }
            } else if ei == face && (p.name == b"vertex_indices" || p.name == b"vertex_index") {
                match p.kind {
                    Kind::List { item, .. } if !item.is_float() => Role::FaceList,
                    _ => {
                        return Err(perr(
                            "PLY face property 'vertex_indices' must be a list of an integer type",
                        ))
                    }
                }
            } else {
                Role::Skip
            };
            r.push(role);
        }
        if e.count > 0 && e.props.is_empty() {
            return Err(perr(format!("line {}: element '{}' has no properties", e.line, show(&e.name))));
        }
        roles.push(r);
    }
    for (k, c) in ["x", "y", "z"].iter().enumerate() {
        if !roles.get(vertex).is_some_and(|r| r.contains(&Role::Coord(k))) {
            return Err(perr(format!("PLY vertex element has no property '{c}'")));
        }
    }
    let face_lists = roles.get(face).map_or(0, |r| r.iter().filter(|&&x| x == Role::FaceList).count());
    if face_lists != 1 {
        return Err(perr(
            "PLY face element needs exactly one list property 'vertex_indices' (or 'vertex_index')",
        ));
    }
    let use_uv = have_uv[0] && have_uv[1];

    // Smallest size of one element instance, to bound pre-allocation by the data size.
    let min_size = |e: &Element| -> usize {
        e.props
            .iter()
            .map(|p| match (encoding, p.kind) {
                (Encoding::Ascii, _) => 2,
                (_, Kind::Scalar(s)) => s.size(),
                (_, Kind::List { count, .. }) => count.size(),
            })
            .sum::<usize>()
            .max(1)
    };
    let mut positions: Vec<[f64; 3]> =
        Vec::with_capacity(bounded_capacity(nv, body.len(), min_size(&elements[vertex])));
    let mut uv: Vec<[f64; 2]> = if use_uv { Vec::with_capacity(positions.capacity()) } else { Vec::new() };
    let mut triangles: Vec<[u32; 3]> =
        Vec::with_capacity(bounded_capacity(nf, body.len(), min_size(&elements[face])));
    let mut sources: Vec<u32> = Vec::with_capacity(triangles.capacity());
    let mut poly: Vec<u32> = Vec::new();

    let mut data = match encoding {
        Encoding::Ascii => Data::Ascii { b: body, pos: 0, line: header_lines + 1 },
        Encoding::Little => Data::Bin { b: body, pos: 0, offset: start, big: false },
        Encoding::Big => Data::Bin { b: body, pos: 0, offset: start, big: true },
    };

    for (ei, e) in elements.iter().enumerate() {
        let role = roles.get(ei).map(Vec::as_slice).unwrap_or(&[]);
        let ename = String::from_utf8_lossy(&e.name).into_owned();
        for i in 0..e.count {
            let mut c = [0.0f64; 3];
            let mut t = [0.0f64; 2];
            for (p, &r) in e.props.iter().zip(role) {
                let pname = String::from_utf8_lossy(&p.name);
                let what = || format!("{ename} {i} property '{pname}'");
                match (r, p.kind) {
                    (Role::Coord(k), Kind::Scalar(s)) => {
                        let x = data.read(s, &what)?.as_f64();
                        if let Some(slot) = c.get_mut(k) {
                            *slot = x;
                        }
                    }
                    (Role::Uv(k), Kind::Scalar(s)) => {
                        let x = data.read(s, &what)?.as_f64();
                        if let Some(slot) = t.get_mut(k) {
                            *slot = x;
                        }
                    }
                    (Role::FaceList, Kind::List { count, item }) => {
                        let what_n = || format!("the vertex count of face {i}");
                        let loc = data.loc();
                        let n = data.read_len(count, &what_n)?;
                        if n < 3 {
                            return Err(perr(format!("{loc}: face {i} has {n} vertices")));
                        }
                        let need = n.saturating_mul(item.size() as u64);
                        if need > data.remaining() as u64 {
                            return Err(perr(format!(
                                "{loc}: face {i} declares {n} vertices but the file ends before them"
                            )));
                        }
                        poly.clear();
                        for j in 0..n {
                            let what_j = || format!("index {j} of face {i}");
                            let loc = data.loc();
                            let idx = match data.read(item, &what_j)? {
                                Num::Int(x) => x,
                                Num::Float(_) => return Err(perr(format!("{loc}: face {i} index is not an integer"))),
                            };
                            if idx < 0 || idx as u64 >= nv {
                                return Err(perr(format!(
                                    "{loc}: face {i} refers to vertex {idx} but the file has {nv} vertices"
                                )));
                            }
                            poly.push(idx as u32);
                        }
                        fan(&poly, i as u32, &mut triangles, &mut sources);
                    }
                    (_, Kind::Scalar(s)) => data.skip(s, &what)?,
                    (_, Kind::List { count, item }) => {
                        let loc = data.loc();
                        let n = data.read_len(count, &what)?;
                        let need = n.saturating_mul(item.size() as u64);
                        if need > data.remaining() as u64 {
                            return Err(perr(format!("{loc}: {} declares {n} items but the file ends before them", what())));
                        }
                        for _ in 0..n {
                            data.skip(item, &what)?;
                        }
                    }
                }
            }
            if ei == vertex {
                positions.push(c);
                if use_uv {
                    uv.push(t);
                }
            }
        }
    }
    match &mut data {
        Data::Ascii { .. } => {
            if let Some(tok) = data.next_token() {
                return Err(perr(format!(
                    "{}: unexpected data '{}' after the last PLY element",
                    data.loc(),
                    show(tok)
                )));
            }
        }
        Data::Bin { .. } => {
            let left = data.remaining();
            if left > 0 {
                return Err(perr(format!(
                    "{}: {left} bytes of unexpected data after the last PLY element",
                    data.loc()
                )));
            }
        }
    }
    let mesh = finish(positions, triangles, sources)?;
    Ok(PlyData { mesh, uv: if use_uv { Some(uv) } else { None } })
}

/// Write a PLY file without texture coordinates; see [`write_ply_uv`].
pub fn write_ply(
    w: impl Write,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    binary: bool,
) -> Result<(), IoError> {
    write_ply_uv(w, positions, triangles, None, binary)
}

/// Write a PLY file, ASCII or `binary_little_endian`: vertex properties `double x, y, z`
/// (plus `double u, v` when `uv` is given, one pair per vertex), faces as
/// `list uchar int vertex_indices` (`uint` when an index exceeds `i32::MAX`). ASCII values use
/// the shortest round-trip `f64` text, so both encodings read back bit-exactly.
pub fn write_ply_uv(
    mut w: impl Write,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: Option<&[[f64; 2]]>,
    binary: bool,
) -> Result<(), IoError> {
    check_write_input(positions, triangles, uv)?;
    let wide = triangles.iter().flatten().any(|&i| i > i32::MAX as u32);
    let fmt = if binary { "binary_little_endian" } else { "ascii" };
    let mut h = format!(
        "ply\nformat {fmt} 1.0\ncomment conformal\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\n",
        positions.len()
    );
    if uv.is_some() {
        h.push_str("property double u\nproperty double v\n");
    }
    h.push_str(&format!(
        "element face {}\nproperty list uchar {} vertex_indices\nend_header\n",
        triangles.len(),
        if wide { "uint" } else { "int" }
    ));
    w.write_all(h.as_bytes()).map_err(os_err)?;
    for (k, p) in positions.iter().enumerate() {
        let t = uv.and_then(|u| u.get(k));
        if binary {
            for x in p.iter().chain(t.into_iter().flatten()) {
                w.write_all(&x.to_le_bytes()).map_err(os_err)?;
            }
        } else if let Some(t) = t {
            writeln!(w, "{:?} {:?} {:?} {:?} {:?}", p[0], p[1], p[2], t[0], t[1]).map_err(os_err)?;
        } else {
            writeln!(w, "{:?} {:?} {:?}", p[0], p[1], p[2]).map_err(os_err)?;
        }
    }
    for t in triangles {
        if binary {
            let mut buf = [0u8; 13];
            buf[0] = 3;
            for (k, &i) in t.iter().enumerate() {
                buf[1 + 4 * k..5 + 4 * k].copy_from_slice(&i.to_le_bytes());
            }
            w.write_all(&buf).map_err(os_err)?;
        } else {
            writeln!(w, "3 {} {} {}", t[0], t[1], t[2]).map_err(os_err)?;
        }
    }
    Ok(())
}

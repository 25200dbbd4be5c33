//! Landmark curves on a mesh (dissertation §4.4.1, "topology optimization": the surface is cut
//! along landmark curves before its hyperbolic metric is computed): the plain-text file format,
//! its reader and writer, validation against a mesh, and the arc-length correspondence of
//! paired landmarks on two surfaces.
//!
//! # File format
//!
//! One curve per line; blank lines and everything after a `#` are ignored:
//!
//! ```text
//! # name=...   kind  vertex ids (0-based, the mesh file's vertex order)
//! name=left_eye slit 12 13 27 40
//! loop 5 6 7 8 9          # closed: the edge 9-5 closes it
//! name=neck loop 1 2 3 1  # the first vertex may be repeated at the end (dropped)
//! ```
//!
//! * `name=NAME` is optional and, when present, the **first** token; `NAME` is non-empty and
//!   unique in the file (it cannot contain whitespace or `#`).
//! * `slit v0 v1 … vn`: an open curve, **at least 3 vertices** (2 edges). A one-edge slit
//!   cannot be opened into a boundary loop of a simplicial surface (its two sides would be two
//!   edges joining the same two vertices).
//! * `loop v0 v1 … vn`: a closed curve through the edges `v_i v_{i+1}` and `vn v0`, **at
//!   least 3 distinct vertices**. The first vertex may be repeated as the last one; that
//!   repetition is dropped (and never written).
//! * Consecutive vertices (and, for a loop, the last and the first) must be joined by an edge.
//! * A curve is simple: no vertex twice (a repeated vertex is a self-crossing or a
//!   self-touching).
//! * Curves are **vertex-disjoint**: two curves sharing a vertex cross or touch, and are
//!   rejected (`Crossing`). Two curves may run along neighbouring vertices.
//! * Curves lie in the **interior**: a landmark vertex on the mesh's existing boundary is
//!   rejected (`OnBoundary`); a slit touching the boundary would merge with that boundary
//!   loop instead of becoming a boundary of its own, which the cut's bookkeeping (one loop per
//!   slit, two per loop) does not allow.
//!
//! Every error is a [`LandmarkError`] naming the 1-based line of the offending curve. The
//! reader holds the text and one vertex list per line, so its memory is bounded by a small
//! multiple of the input size (no count read from the file is ever used to allocate).
use crate::metric::EdgeLengths;
use crate::{EdgeId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use thiserror::Error;

/// Open (`slit`) or closed (`loop`) landmark curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum LandmarkKind {
    /// An open curve `v0 … vn`; cut open it becomes one boundary loop around the slit.
    Slit,
    /// A closed curve `v0 … vn v0`; cut open it becomes two boundary loops.
    Loop,
}

impl LandmarkKind {
    /// The keyword of the file format (`slit` or `loop`).
    pub fn keyword(self) -> &'static str {
        match self {
            LandmarkKind::Slit => "slit",
            LandmarkKind::Loop => "loop",
        }
    }
    /// Fewest vertices a curve of this kind needs (3 for both; see the module doc).
    pub fn min_vertices(self) -> usize {
        3
    }
}

/// One landmark curve of a file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Landmark {
    /// The optional `name=...`.
    pub name: Option<String>,
    /// Open or closed.
    pub kind: LandmarkKind,
    /// The vertex path; for a loop the closing vertex is not repeated.
    pub vertices: Vec<VertexId>,
    /// 1-based line of the file it was read from (0 for a landmark built in code).
    pub line: usize,
}

impl Landmark {
    /// The curve's edges as half-edges of `mesh` in curve order (`v_i → v_{i+1}`, and for a
    /// loop the closing `vn → v0`). Fails like the reader when two consecutive vertices are not
    /// joined by an edge.
    pub fn halfedges(&self, mesh: &HalfEdgeMesh) -> Result<Vec<HalfedgeId>, LandmarkError> {
        let n = self.vertices.len();
        let m = self.n_edges();
        let mut out = Vec::with_capacity(m);
        for i in 0..m {
            let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
            for v in [a, b] {
                if v.idx() >= mesh.n_vertices() {
                    return Err(LandmarkError::VertexOutOfRange {
                        line: self.line,
                        vertex: v.idx() as u64,
                        n_vertices: mesh.n_vertices(),
                    });
                }
            }
            match halfedge_between(mesh, a, b) {
                Some(h) => out.push(h),
                None => return Err(LandmarkError::NotAnEdge { line: self.line, from: a.idx(), to: b.idx(), position: i }),
            }
        }
        Ok(out)
    }

    /// Number of curve edges: `n − 1` for a slit, `n` for a loop (`n` vertices).
    pub fn n_edges(&self) -> usize {
        match self.kind {
            LandmarkKind::Slit => self.vertices.len().saturating_sub(1),
            LandmarkKind::Loop => self.vertices.len(),
        }
    }

    /// A short label for messages: the name, else `line N`.
    pub fn label(&self) -> String {
        match &self.name {
            Some(n) => n.clone(),
            None => format!("line {}", self.line),
        }
    }
}

/// Why a landmark file (or a landmark set) was rejected. Every variant names the 1-based line
/// of the curve (`line`; 0 for landmarks built in code) except [`LandmarkError::Io`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LandmarkError {
    /// The file could not be read.
    #[error("{path}: {detail}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        detail: String,
    },
    /// A line does not follow the format.
    #[error("line {line}: {detail}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// A vertex id is not a vertex of the mesh.
    #[error("line {line}: vertex {vertex} does not exist (the mesh has {n_vertices} vertices)")]
    VertexOutOfRange {
        /// 1-based line.
        line: usize,
        /// The id read.
        vertex: u64,
        /// Vertices of the mesh.
        n_vertices: usize,
    },
    /// Two consecutive vertices of a curve are not joined by an edge.
    #[error("line {line}: vertices {from} and {to} (curve edge {position}) are not joined by an edge")]
    NotAnEdge {
        /// 1-based line.
        line: usize,
        /// First vertex.
        from: usize,
        /// Next vertex.
        to: usize,
        /// Index of the curve edge (`v_position → v_position+1`).
        position: usize,
    },
    /// A curve visits a vertex twice.
    #[error("line {line}: the curve visits vertex {vertex} twice (positions {first} and {second}); curves must be simple")]
    SelfCrossing {
        /// 1-based line.
        line: usize,
        /// The repeated vertex.
        vertex: usize,
        /// Its first position in the curve.
        first: usize,
        /// Its second position.
        second: usize,
    },
    /// Two curves share a vertex (they cross or touch); curves must be vertex-disjoint.
    #[error("line {line}: the curve shares vertex {vertex} with the curve of line {other_line}; landmark curves must be vertex-disjoint")]
    Crossing {
        /// 1-based line of the later curve.
        line: usize,
        /// 1-based line of the earlier curve.
        other_line: usize,
        /// The shared vertex.
        vertex: usize,
    },
    /// A curve has too few vertices.
    #[error("line {line}: a {kind:?} needs at least {need} distinct vertices, got {got}")]
    TooShort {
        /// 1-based line.
        line: usize,
        /// Its kind.
        kind: LandmarkKind,
        /// Distinct vertices given.
        got: usize,
        /// Fewest allowed.
        need: usize,
    },
    /// Two curves have the same name.
    #[error("line {line}: name {name:?} was already used on line {first_line}")]
    DuplicateName {
        /// 1-based line of the second use.
        line: usize,
        /// The name.
        name: String,
        /// Line of the first use.
        first_line: usize,
    },
    /// A curve touches the existing boundary of the mesh.
    #[error("line {line}: vertex {vertex} lies on the mesh boundary; landmark curves must lie in the interior")]
    OnBoundary {
        /// 1-based line.
        line: usize,
        /// The boundary vertex.
        vertex: usize,
    },
    /// Paired landmarks have different kinds (correspondence).
    #[error("line {line}: a {kind:?} is paired with the {other_kind:?} of line {other_line} of the other file")]
    KindMismatch {
        /// Line of the landmark of the first set.
        line: usize,
        /// Its kind.
        kind: LandmarkKind,
        /// Line of its partner in the second set.
        other_line: usize,
        /// The partner's kind.
        other_kind: LandmarkKind,
    },
    /// A landmark has no partner in the other set (correspondence).
    #[error("line {line}: landmark {label} has no partner in the {side} set ({detail})")]
    Unpaired {
        /// Line of the landmark without a partner.
        line: usize,
        /// Its label (name or `line N`).
        label: String,
        /// `first` or `second`: the set the partner is missing from.
        side: &'static str,
        /// Why.
        detail: String,
    },
    /// A curve has zero or non-finite length in the metric given (correspondence).
    #[error("line {line}: the curve has length {length} in the given metric; a positive finite length is required")]
    BadLength {
        /// 1-based line.
        line: usize,
        /// Its length.
        length: f64,
    },
    /// [`spread_slits`] found no room for the next slit (names which and why).
    #[error("generating slit {slit}: {detail}")]
    NoRoom {
        /// 0-based index of the slit being generated.
        slit: usize,
        /// Why.
        detail: String,
    },
}

/// `count` open landmark curves (`name=s<c> slit ...`) of `steps` edges each, for tests,
/// benchmarks and demos: started at spread-out interior vertices (the one of least `x` first,
/// then farthest-point sampling in 3D distance) and walked straight away from their start, each
/// vertex at graph distance ≥ 2 from the mesh boundary and from the other curves (so the curves
/// are vertex-disjoint and do not touch), a walk never stepping next to its own earlier
/// vertices. Deterministic. [`LandmarkError::NoRoom`] when a start or a next step is missing.
pub fn spread_slits(mesh: &HalfEdgeMesh, positions: &[[f64; 3]], count: usize, steps: usize) -> Result<Vec<Landmark>, LandmarkError> {
    use std::collections::HashSet;
    let dist = |a: usize, b: usize| {
        let (p, q) = (positions[a], positions[b]);
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    };
    let deep = |v: usize, blocked: &HashSet<usize>| {
        let vid = VertexId::from_idx(v);
        !mesh.is_boundary_vertex(vid)
            && !blocked.contains(&v)
            && mesh.neighbors(vid).iter().all(|n| !mesh.is_boundary_vertex(*n) && !blocked.contains(&n.idx()))
    };
    let no_room = |slit: usize, detail: String| LandmarkError::NoRoom { slit, detail };
    let mut blocked = HashSet::new();
    let mut starts: Vec<usize> = Vec::new();
    let mut out = Vec::with_capacity(count);
    for c in 0..count {
        let n = mesh.n_vertices().min(positions.len());
        let cand = (0..n).filter(|&v| deep(v, &blocked));
        let s = if starts.is_empty() {
            cand.min_by(|&a, &b| positions[a][0].total_cmp(&positions[b][0]))
        } else {
            cand.max_by(|&a, &b| {
                let da = starts.iter().map(|&s| dist(a, s)).fold(f64::MAX, f64::min);
                let db = starts.iter().map(|&s| dist(b, s)).fold(f64::MAX, f64::min);
                da.total_cmp(&db)
            })
        }
        .ok_or_else(|| no_room(c, "no interior vertex two edges away from the boundary and the other slits".into()))?;
        let mut path = vec![s];
        while path.len() <= steps {
            let cur = path[path.len() - 1];
            let next = mesh
                .neighbors(VertexId::from_idx(cur))
                .into_iter()
                .map(|v| v.idx())
                .filter(|&v| deep(v, &blocked) && !path.contains(&v))
                .filter(|&v| path.len() < 2 || !mesh.neighbors(VertexId::from_idx(v)).iter().any(|n| path[..path.len() - 1].contains(&n.idx())))
                .max_by(|&a, &b| dist(a, s).total_cmp(&dist(b, s)))
                .ok_or_else(|| no_room(c, format!("no straight step from vertex {cur} after {} edges", path.len() - 1)))?;
            path.push(next);
        }
        for &v in &path {
            blocked.insert(v);
            for n in mesh.neighbors(VertexId::from_idx(v)) {
                blocked.insert(n.idx());
            }
        }
        starts.push(s);
        out.push(Landmark {
            name: Some(format!("s{c}")),
            kind: LandmarkKind::Slit,
            vertices: path.into_iter().map(VertexId::from_idx).collect(),
            line: c + 2,
        });
    }
    Ok(out)
}

/// The half-edge `a → b` of `mesh`, if `a` and `b` are joined by an edge (interior or
/// boundary half-edge). `a` must be a valid vertex.
pub fn halfedge_between(mesh: &HalfEdgeMesh, a: VertexId, b: VertexId) -> Option<HalfedgeId> {
    for h in mesh.outgoing(a) {
        if mesh.head(h) == b {
            return Some(h);
        }
        // a boundary vertex's last fan face touches the other boundary edge: the boundary
        // half-edge a → (previous boundary vertex) is the twin of an incoming interior one
        let p = mesh.prev(h);
        if mesh.tail(p) == b {
            return Some(mesh.twin(p));
        }
    }
    None
}

/// Parse a landmark file's text and validate it against `mesh` (see the module doc for the
/// rules). The landmarks come back in file order, each with its line.
pub fn parse_landmarks(text: &str, mesh: &HalfEdgeMesh) -> Result<Vec<Landmark>, LandmarkError> {
    let mut out: Vec<Landmark> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = match raw.find('#') {
            Some(p) => &raw[..p],
            None => raw,
        };
        let mut tokens = content.split_whitespace().peekable();
        let Some(&first) = tokens.peek() else { continue };
        let mut name = None;
        if let Some(n) = first.strip_prefix("name=") {
            if n.is_empty() {
                return Err(LandmarkError::Syntax { line, detail: "empty name after name=".into() });
            }
            name = Some(n.to_string());
            tokens.next();
        }
        let kind = match tokens.next() {
            Some("slit") => LandmarkKind::Slit,
            Some("loop") => LandmarkKind::Loop,
            Some(t) if t.starts_with("name=") => {
                return Err(LandmarkError::Syntax { line, detail: "name=... must come first, once".into() })
            }
            Some(t) => {
                return Err(LandmarkError::Syntax {
                    line,
                    detail: format!("expected `slit` or `loop`, found {:?}", truncate(t)),
                })
            }
            None => return Err(LandmarkError::Syntax { line, detail: "a name without a curve (expected `slit` or `loop`)".into() }),
        };
        let mut vertices = Vec::new();
        for t in tokens {
            let v: u64 = t.parse().map_err(|_| LandmarkError::Syntax {
                line,
                detail: format!("{:?} is not a vertex id (a non-negative integer)", truncate(t)),
            })?;
            if v >= mesh.n_vertices() as u64 {
                return Err(LandmarkError::VertexOutOfRange { line, vertex: v, n_vertices: mesh.n_vertices() });
            }
            vertices.push(VertexId::from_idx(v as usize));
        }
        if kind == LandmarkKind::Loop && vertices.len() >= 2 && vertices.first() == vertices.last() {
            vertices.pop();
        }
        out.push(Landmark { name, kind, vertices, line });
    }
    validate_landmarks(&out, mesh)?;
    Ok(out)
}

fn truncate(t: &str) -> String {
    t.chars().take(40).collect()
}

/// Check a landmark set against `mesh` with the rules of the module doc (the reader runs this;
/// [`crate::topology::landmark_cut::cut_along_landmarks`] runs it again on landmarks built in
/// code). Per curve, in this order: vertex range, length, simplicity, edges, interior; then
/// names and vertex-disjointness across curves (the later curve's line is named).
pub fn validate_landmarks(landmarks: &[Landmark], mesh: &HalfEdgeMesh) -> Result<(), LandmarkError> {
    let nv = mesh.n_vertices();
    let mut owner: HashMap<VertexId, usize> = HashMap::new();
    let mut names: HashMap<&str, usize> = HashMap::new();
    for lm in landmarks {
        let line = lm.line;
        for &v in &lm.vertices {
            if v.idx() >= nv {
                return Err(LandmarkError::VertexOutOfRange { line, vertex: v.idx() as u64, n_vertices: nv });
            }
        }
        let mut seen: HashMap<VertexId, usize> = HashMap::new();
        let mut first_repeat = None;
        for (p, &v) in lm.vertices.iter().enumerate() {
            if let Some(&q) = seen.get(&v) {
                if first_repeat.is_none() {
                    first_repeat = Some((v, q, p));
                }
            } else {
                seen.insert(v, p);
            }
        }
        let need = lm.kind.min_vertices();
        if seen.len() < need {
            return Err(LandmarkError::TooShort { line, kind: lm.kind, got: seen.len(), need });
        }
        if let Some((v, first, second)) = first_repeat {
            return Err(LandmarkError::SelfCrossing { line, vertex: v.idx(), first, second });
        }
        lm.halfedges(mesh)?;
        if let Some(&v) = lm.vertices.iter().find(|&&v| mesh.is_boundary_vertex(v)) {
            return Err(LandmarkError::OnBoundary { line, vertex: v.idx() });
        }
        if let Some(name) = &lm.name {
            if name.is_empty() || name.contains(|c: char| c.is_whitespace() || c == '#') {
                return Err(LandmarkError::Syntax { line, detail: format!("name {name:?} is empty or contains whitespace or '#'") });
            }
            if let Some(&first_line) = names.get(name.as_str()) {
                return Err(LandmarkError::DuplicateName { line, name: name.clone(), first_line });
            }
            names.insert(name, line);
        }
        for &v in &lm.vertices {
            if let Some(&other_line) = owner.get(&v) {
                return Err(LandmarkError::Crossing { line, other_line, vertex: v.idx() });
            }
        }
        for &v in &lm.vertices {
            owner.insert(v, line);
        }
    }
    Ok(())
}

/// Read and validate a landmark file (see [`parse_landmarks`]). The file is read whole (its
/// size bounds the memory used); text that is not UTF-8 is a [`LandmarkError::Syntax`] naming
/// the line of the first invalid byte.
pub fn read_landmarks(path: &Path, mesh: &HalfEdgeMesh) -> Result<Vec<Landmark>, LandmarkError> {
    let bytes = std::fs::read(path).map_err(|e| LandmarkError::Io { path: path.display().to_string(), detail: e.to_string() })?;
    parse_landmark_bytes(&bytes, mesh)
}

/// [`parse_landmarks`] on raw bytes (UTF-8 required; the error names the line of the first
/// invalid byte).
pub fn parse_landmark_bytes(bytes: &[u8], mesh: &HalfEdgeMesh) -> Result<Vec<Landmark>, LandmarkError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_landmarks(text, mesh),
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            Err(LandmarkError::Syntax { line, detail: "the text is not UTF-8".into() })
        }
    }
}

/// The landmark file text of `landmarks` (one line each, `name=` first when named, loops
/// without the closing repetition); [`parse_landmarks`] reads it back to the same curves (the
/// `line` fields become the written line numbers, 1, 2, …). A name that the format cannot
/// carry (empty, whitespace, `#`) is a [`LandmarkError::Syntax`] naming its output line.
pub fn format_landmarks(landmarks: &[Landmark]) -> Result<String, LandmarkError> {
    let mut s = String::new();
    for (i, lm) in landmarks.iter().enumerate() {
        if let Some(name) = &lm.name {
            if name.is_empty() || name.contains(|c: char| c.is_whitespace() || c == '#') {
                return Err(LandmarkError::Syntax { line: i + 1, detail: format!("name {name:?} cannot be written") });
            }
            let _ = write!(s, "name={name} ");
        }
        s.push_str(lm.kind.keyword());
        for v in &lm.vertices {
            let _ = write!(s, " {v}");
        }
        s.push('\n');
    }
    Ok(s)
}

/// Write [`format_landmarks`] to `path`.
pub fn write_landmarks(path: &Path, landmarks: &[Landmark]) -> Result<(), LandmarkError> {
    let text = format_landmarks(landmarks)?;
    std::fs::write(path, text).map_err(|e| LandmarkError::Io { path: path.display().to_string(), detail: e.to_string() })
}

// ---------------------------------------------------------------------------------------------
// correspondence

/// Pair the landmarks of two sets: named landmarks by name, the unnamed ones by order (the
/// k-th unnamed of `a` with the k-th unnamed of `b`). Returns `(index in a, index in b)` in
/// the order of `a`. A landmark without a partner is [`LandmarkError::Unpaired`], paired
/// landmarks of different kinds [`LandmarkError::KindMismatch`].
pub fn pair_landmarks(a: &[Landmark], b: &[Landmark]) -> Result<Vec<(usize, usize)>, LandmarkError> {
    let by_name: HashMap<&str, usize> =
        b.iter().enumerate().filter_map(|(j, l)| l.name.as_deref().map(|n| (n, j))).collect();
    let unnamed_b: Vec<usize> = (0..b.len()).filter(|&j| b[j].name.is_none()).collect();
    let mut used = vec![false; b.len()];
    let mut k = 0usize;
    let mut pairs = Vec::with_capacity(a.len());
    for (i, la) in a.iter().enumerate() {
        let j = match &la.name {
            Some(n) => *by_name.get(n.as_str()).ok_or_else(|| LandmarkError::Unpaired {
                line: la.line,
                label: la.label(),
                side: "second",
                detail: format!("no landmark named {n:?}"),
            })?,
            None => {
                let j = *unnamed_b.get(k).ok_or_else(|| LandmarkError::Unpaired {
                    line: la.line,
                    label: la.label(),
                    side: "second",
                    detail: format!("it is unnamed landmark {} of the first set, the second has {} unnamed", k + 1, unnamed_b.len()),
                })?;
                k += 1;
                j
            }
        };
        if la.kind != b[j].kind {
            return Err(LandmarkError::KindMismatch { line: la.line, kind: la.kind, other_line: b[j].line, other_kind: b[j].kind });
        }
        used[j] = true;
        pairs.push((i, j));
    }
    if let Some(j) = (0..b.len()).find(|&j| !used[j]) {
        return Err(LandmarkError::Unpaired {
            line: b[j].line,
            label: b[j].label(),
            side: "first",
            detail: "no landmark of the first set is paired with it".into(),
        });
    }
    Ok(pairs)
}

/// A point on a landmark curve: on curve edge `segment` (`v_segment → v_segment+1`, the mesh
/// half-edge `halfedge`, edge `edge`) at parameter `t ∈ [0, 1]` from its first vertex.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurvePoint {
    /// Index of the curve edge.
    pub segment: usize,
    /// The mesh half-edge `v_segment → v_segment+1`.
    pub halfedge: HalfedgeId,
    /// Its undirected edge.
    pub edge: EdgeId,
    /// Parameter along the half-edge, 0 at its tail, 1 at its head.
    pub t: f64,
    /// The normalised arc length `s ∈ [0, 1]` of the point.
    pub s: f64,
}

/// Cumulative normalised arc length at each curve vertex (`s_0 = 0`; a slit ends at 1 at its
/// last vertex, a loop returns to 1 at `v0`) and the total length, in the metric `lengths`.
pub fn normalized_arc_length(
    lm: &Landmark,
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
) -> Result<(Vec<f64>, f64), LandmarkError> {
    let hs = lm.halfedges(mesh)?;
    let mut cum = Vec::with_capacity(hs.len() + 1);
    cum.push(0.0);
    let mut total = 0.0;
    for &h in &hs {
        let l = lengths.try_get(mesh.edge(h)).unwrap_or(f64::NAN);
        total += l;
        cum.push(total);
    }
    if !(total.is_finite() && total > 0.0) || cum.windows(2).any(|w| w[1] < w[0]) {
        return Err(LandmarkError::BadLength { line: lm.line, length: total });
    }
    Ok((cum.into_iter().map(|c| c / total).collect(), total))
}

/// Arc-length correspondence of a pair of landmarks on two surfaces (§4.4.1: paired
/// landmarks are matched consistently before the registration): each vertex `v_i` of `a`
/// (normalised arc length `s_i` from `a`'s first vertex, in the metric `lengths_a`) maps to the
/// point of `b` at the same normalised arc length from `b`'s first vertex, in the same
/// direction (the file's vertex order), in the metric `lengths_b`. For a slit the ends map to
/// the ends; for a loop `s` runs over `[0, 1)` and the closing edge is included. Paired curves
/// of different kinds are [`LandmarkError::KindMismatch`].
pub fn arc_length_correspondence(
    a: &Landmark,
    mesh_a: &HalfEdgeMesh,
    lengths_a: &EdgeLengths,
    b: &Landmark,
    mesh_b: &HalfEdgeMesh,
    lengths_b: &EdgeLengths,
) -> Result<Vec<CurvePoint>, LandmarkError> {
    if a.kind != b.kind {
        return Err(LandmarkError::KindMismatch { line: a.line, kind: a.kind, other_line: b.line, other_kind: b.kind });
    }
    let (sa, _) = normalized_arc_length(a, mesh_a, lengths_a)?;
    let (sb, _) = normalized_arc_length(b, mesh_b, lengths_b)?;
    let hb = b.halfedges(mesh_b)?;
    let m = hb.len();
    let n_points = a.vertices.len();
    let mut out = Vec::with_capacity(n_points);
    let mut seg = 0usize;
    for &s in sa.iter().take(n_points) {
        // sa is non-decreasing, so the segment index only moves forward
        while seg + 1 < m && sb[seg + 1] < s {
            seg += 1;
        }
        // skip zero-length segments ending exactly at s
        while seg + 1 < m && sb[seg + 1] <= s && sb[seg + 1] == sb[seg] {
            seg += 1;
        }
        let (s0, s1) = (sb[seg], sb[seg + 1]);
        let t = if s1 > s0 { ((s - s0) / (s1 - s0)).clamp(0.0, 1.0) } else { 0.0 };
        out.push(CurvePoint { segment: seg, halfedge: hb[seg], edge: mesh_b.edge(hb[seg]), t, s });
    }
    Ok(out)
}

//! Immutable half-edge connectivity, built once in O(V + F) from a valid manifold mesh.
//!
//! Layout (geometry-central style, ids say what they index):
//! * interior half-edge `3f + k` runs from corner `k` to corner `(k+1) % 3` of face `f`, so
//!   per-corner data can be stored per half-edge; the corner *opposite* half-edge `3f+k` is
//!   corner `(k+2) % 3`;
//! * every boundary edge also gets a boundary half-edge (no face), numbered from `3F` on, so
//!   every edge has exactly two half-edges and `twin` is total;
//! * edges are numbered in order of their first interior half-edge;
//! * a boundary vertex's [`HalfEdgeMesh::vertex_halfedge`] is its clockwise-most outgoing
//!   interior half-edge, so [`HalfEdgeMesh::outgoing`] walks its whole fan counter-clockwise.
use super::buckets::Buckets;
use super::validate::{Element, Problem, ProblemKind};
use super::{EdgeId, FaceId, HalfedgeId, Mesh, MeshError, VertexId};

const NONE: u32 = u32::MAX;

/// Half-edge connectivity of a connected-or-not, consistently oriented, edge- and
/// vertex-manifold triangle mesh in which every vertex is used by some face.
#[derive(Debug, Clone)]
pub struct HalfEdgeMesh {
    triangles: Vec<[u32; 3]>,
    n_vertices: usize,
    he_twin: Vec<u32>,
    he_next: Vec<u32>,
    he_tail: Vec<u32>,
    he_edge: Vec<u32>,
    v_he: Vec<u32>,
    e_he: Vec<u32>,
    /// Boundary loops as interior half-edges in order, surface on the left.
    loops: Vec<Vec<HalfedgeId>>,
    /// For each half-edge on a boundary (interior side), the loop it belongs to.
    n_components: usize,
    face_component: Vec<u32>,
}

fn invalid(kind: ProblemKind, element: Element, detail: String) -> MeshError {
    MeshError::Invalid(Problem { kind, element, detail })
}

/// The interior half-edges `h = 3f + k` (corner `k` to `k + 1` of face `f`) with their
/// undirected keys `(min end << 32) | max end`, sorted by `(key, h)`: two stable counting sorts
/// (by the larger end, then by the smaller), the order of a comparison sort in O(V + F).
/// Indices must be `< n_vertices`.
fn sorted_by_edge_key(n_vertices: usize, triangles: &[[u32; 3]]) -> Vec<(u64, u32)> {
    let nh = 3 * triangles.len();
    let end = |h: usize| -> (u32, u32) {
        let t = &triangles[h / 3];
        let (a, b) = (t[h % 3], t[(h % 3 + 1) % 3]);
        (a.min(b), a.max(b))
    };
    let by_larger = Buckets::new(n_vertices, (0..nh as u32).map(|h| (end(h as usize).1 as usize, h))).items;
    Buckets::new(n_vertices, by_larger.iter().map(|&h| (end(h as usize).0 as usize, h)))
        .items
        .into_iter()
        .map(|h| {
            let (a, b) = end(h as usize);
            ((u64::from(a) << 32) | u64::from(b), h)
        })
        .collect()
}

impl HalfEdgeMesh {
    /// Build the connectivity of `mesh`. Fails, naming the element, on a face repeating a
    /// vertex, an edge with more than two faces, inconsistent orientation, a pinch vertex,
    /// or an unreferenced vertex. Geometry is not looked at.
    pub fn new(mesh: &Mesh) -> Result<HalfEdgeMesh, MeshError> {
        HalfEdgeMesh::from_triangles(mesh.n_vertices(), mesh.triangles())
    }

    /// Build from a vertex count and triangles (indices must be `< n_vertices`).
    pub fn from_triangles(n_vertices: usize, triangles: &[[u32; 3]]) -> Result<HalfEdgeMesh, MeshError> {
        let nf = triangles.len();
        if nf == 0 {
            return Err(MeshError::Empty);
        }
        if nf > (u32::MAX as usize) / 4 || n_vertices >= u32::MAX as usize {
            return Err(MeshError::TooLarge { what: "face", count: nf });
        }
        for (f, t) in triangles.iter().enumerate() {
            for &i in t {
                if i as usize >= n_vertices {
                    return Err(MeshError::IndexOutOfRange { face: f, index: i as u64, n_vertices });
                }
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                let r = if t[0] == t[1] || t[0] == t[2] { t[0] } else { t[1] };
                return Err(invalid(
                    ProblemKind::RepeatedVertex,
                    Element::Face(f as u32),
                    format!("face {f} repeats vertex {r}"),
                ));
            }
        }
        let nh_int = 3 * nf;
        let sorted = sorted_by_edge_key(n_vertices, triangles);
        let mut he_twin = vec![NONE; nh_int];
        let mut i = 0;
        while i < nh_int {
            let mut j = i + 1;
            while j < nh_int && sorted[j].0 == sorted[i].0 {
                j += 1;
            }
            let k = sorted[i].0;
            let (a, b) = ((k >> 32) as u32, (k & 0xffff_ffff) as u32);
            match j - i {
                1 => {}
                2 => {
                    let (h0, h1) = (sorted[i].1 as usize, sorted[i + 1].1 as usize);
                    let tail = |h: usize| triangles[h / 3][h % 3];
                    if tail(h0) == tail(h1) {
                        return Err(invalid(
                            ProblemKind::InconsistentOrientation,
                            Element::Edge(a, b),
                            format!(
                                "faces {} and {} traverse edge ({a}, {b}) in the same direction",
                                h0 / 3,
                                h1 / 3
                            ),
                        ));
                    }
                    he_twin[h0] = h1 as u32;
                    he_twin[h1] = h0 as u32;
                }
                m => {
                    return Err(invalid(
                        ProblemKind::NonManifoldEdge,
                        Element::Edge(a, b),
                        format!("edge ({a}, {b}) is shared by {m} faces"),
                    ));
                }
            }
            i = j;
        }
        let mut he_tail: Vec<u32> = (0..nh_int).map(|h| triangles[h / 3][h % 3]).collect();
        let mut he_next: Vec<u32> = (0..nh_int).map(|h| (3 * (h / 3) + (h % 3 + 1) % 3) as u32).collect();
        // Boundary half-edges.
        let mut boundary_out = vec![NONE; n_vertices];
        for h in 0..nh_int {
            if he_twin[h] == NONE {
                let b = he_tail.len() as u32;
                let head = he_tail[he_next[h] as usize];
                he_twin[h] = b;
                he_twin.push(h as u32);
                he_tail.push(head);
                he_next.push(NONE);
                if boundary_out[head as usize] != NONE {
                    return Err(invalid(
                        ProblemKind::NonManifoldVertex,
                        Element::Vertex(head),
                        format!("vertex {head} is a pinch: several boundary fans meet there"),
                    ));
                }
                boundary_out[head as usize] = b;
            }
        }
        let nh = he_tail.len();
        for b in nh_int..nh {
            // b runs y -> x; next starts at x.
            let x = he_tail[he_twin[b] as usize];
            he_next[b] = boundary_out[x as usize];
        }
        // Vertex half-edges and fan check.
        let mut v_he = vec![NONE; n_vertices];
        for h in 0..nh_int {
            let v = he_tail[h] as usize;
            if v_he[v] == NONE {
                v_he[v] = h as u32;
            }
        }
        for v in 0..n_vertices {
            if boundary_out[v] != NONE {
                v_he[v] = NONE; // set below to the clockwise-most outgoing interior half-edge
            }
        }
        for b in nh_int..nh {
            // boundary b: y -> x; its twin is x -> y interior, outgoing from x with boundary twin.
            let h = he_twin[b];
            let x = he_tail[h as usize] as usize;
            v_he[x] = h;
        }
        let mut incident = vec![0u32; n_vertices];
        for t in triangles {
            for &v in t {
                incident[v as usize] += 1;
            }
        }
        for v in 0..n_vertices {
            if v_he[v] == NONE {
                return Err(invalid(
                    ProblemKind::UnreferencedVertex,
                    Element::Vertex(v as u32),
                    format!("vertex {v} is used by no face"),
                ));
            }
            // walk the fan counter-clockwise: h -> twin(prev(h))
            let start = v_he[v];
            let mut h = start;
            let mut count = 0u32;
            loop {
                count += 1;
                if count > incident[v] {
                    break;
                }
                let prev = he_next[he_next[h as usize] as usize];
                let t = he_twin[prev as usize];
                if t as usize >= nh_int || t == start {
                    break;
                }
                h = t;
            }
            if count != incident[v] {
                return Err(invalid(
                    ProblemKind::NonManifoldVertex,
                    Element::Vertex(v as u32),
                    format!(
                        "vertex {v} is a pinch: its {} faces form more than one fan",
                        incident[v]
                    ),
                ));
            }
        }
        // Edges.
        let mut he_edge = vec![NONE; nh];
        let mut e_he = Vec::with_capacity(nh / 2);
        for h in 0..nh_int {
            if he_edge[h] == NONE {
                let e = e_he.len() as u32;
                he_edge[h] = e;
                he_edge[he_twin[h] as usize] = e;
                e_he.push(h as u32);
            }
        }
        // Boundary loops: follow boundary next, then reverse into interior half-edges.
        let mut seen = vec![false; nh - nh_int];
        let mut loops = Vec::new();
        for b0 in nh_int..nh {
            if seen[b0 - nh_int] {
                continue;
            }
            let mut cyc = Vec::new();
            let mut b = b0;
            while !seen[b - nh_int] {
                seen[b - nh_int] = true;
                cyc.push(b);
                b = he_next[b] as usize;
            }
            cyc.reverse();
            loops.push(cyc.into_iter().map(|b| HalfedgeId(he_twin[b])).collect::<Vec<_>>());
        }
        // Components over faces (union by BFS through twins).
        let mut face_component = vec![NONE; nf];
        let mut n_components = 0u32;
        let mut stack = Vec::new();
        for f0 in 0..nf {
            if face_component[f0] != NONE {
                continue;
            }
            face_component[f0] = n_components;
            stack.push(f0);
            while let Some(f) = stack.pop() {
                for k in 0..3 {
                    let t = he_twin[3 * f + k] as usize;
                    if t < nh_int {
                        let g = t / 3;
                        if face_component[g] == NONE {
                            face_component[g] = n_components;
                            stack.push(g);
                        }
                    }
                }
            }
            n_components += 1;
        }
        Ok(HalfEdgeMesh {
            triangles: triangles.to_vec(),
            n_vertices,
            he_twin,
            he_next,
            he_tail,
            he_edge,
            v_he,
            e_he,
            loops,
            n_components: n_components as usize,
            face_component,
        })
    }

    // ---- counts
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }
    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.triangles.len()
    }
    /// Number of undirected edges.
    pub fn n_edges(&self) -> usize {
        self.e_he.len()
    }
    /// Number of half-edges, boundary half-edges included (= 2E).
    pub fn n_halfedges(&self) -> usize {
        self.he_tail.len()
    }
    /// Number of interior (face) half-edges (= 3F).
    pub fn n_interior_halfedges(&self) -> usize {
        3 * self.triangles.len()
    }
    /// The triangles (vertex triples, counter-clockwise).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    // ---- half-edge navigation
    /// The opposite half-edge.
    #[inline]
    pub fn twin(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.he_twin[h.idx()])
    }
    /// The next half-edge around the face (or around the boundary loop, for boundary half-edges).
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.he_next[h.idx()])
    }
    /// The previous half-edge around an interior face (two `next` steps). For boundary
    /// half-edges, the previous boundary half-edge.
    #[inline]
    pub fn prev(&self, h: HalfedgeId) -> HalfedgeId {
        if self.is_boundary_halfedge(h) {
            // the boundary half-edge ending at tail(h)
            // v's clockwise-most outgoing interior half-edge has the boundary half-edge
            // ending at v as its twin.
            let v = self.tail(h);
            self.twin(HalfedgeId(self.v_he[v.idx()]))
        } else {
            HalfedgeId(self.he_next[self.he_next[h.idx()] as usize])
        }
    }
    /// The vertex a half-edge starts from.
    #[inline]
    pub fn tail(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.he_tail[h.idx()])
    }
    /// The vertex a half-edge points to.
    #[inline]
    pub fn head(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.he_tail[self.he_twin[h.idx()] as usize])
    }
    /// The face of a half-edge, `None` for boundary half-edges.
    #[inline]
    pub fn face(&self, h: HalfedgeId) -> Option<FaceId> {
        if h.idx() < 3 * self.triangles.len() {
            Some(FaceId((h.0) / 3))
        } else {
            None
        }
    }
    /// True for the half-edges that have no face.
    #[inline]
    pub fn is_boundary_halfedge(&self, h: HalfedgeId) -> bool {
        h.idx() >= 3 * self.triangles.len()
    }
    /// The undirected edge of a half-edge.
    #[inline]
    pub fn edge(&self, h: HalfedgeId) -> EdgeId {
        EdgeId(self.he_edge[h.idx()])
    }
    /// The vertex at the corner opposite an interior half-edge.
    #[inline]
    pub fn opposite_vertex(&self, h: HalfedgeId) -> VertexId {
        self.tail(self.prev(h))
    }

    // ---- faces
    /// Vertex ids of a face, counter-clockwise.
    #[inline]
    pub fn face_vertices(&self, f: FaceId) -> [VertexId; 3] {
        let t = self.triangles[f.idx()];
        [VertexId(t[0]), VertexId(t[1]), VertexId(t[2])]
    }
    /// Half-edge `k` (0..3) of a face: from corner `k` to corner `k+1`.
    #[inline]
    pub fn face_halfedge(&self, f: FaceId, k: usize) -> HalfedgeId {
        HalfedgeId((3 * f.idx() + k) as u32)
    }
    /// The three edges of a face, edge `k` running from corner `k` to corner `k+1`.
    #[inline]
    pub fn face_edges(&self, f: FaceId) -> [EdgeId; 3] {
        let b = 3 * f.idx();
        [EdgeId(self.he_edge[b]), EdgeId(self.he_edge[b + 1]), EdgeId(self.he_edge[b + 2])]
    }
    /// The connected component (0-based) of a face.
    pub fn face_component(&self, f: FaceId) -> usize {
        self.face_component[f.idx()] as usize
    }

    // ---- edges
    /// The canonical half-edge of an edge (always an interior one).
    #[inline]
    pub fn edge_halfedge(&self, e: EdgeId) -> HalfedgeId {
        HalfedgeId(self.e_he[e.idx()])
    }
    /// The two endpoints of an edge, `[tail, head]` of its canonical half-edge.
    #[inline]
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = self.edge_halfedge(e);
        [self.tail(h), self.head(h)]
    }
    /// True when an edge has a face on one side only.
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        let h = self.edge_halfedge(e);
        self.is_boundary_halfedge(self.twin(h))
    }

    // ---- vertices
    /// An outgoing interior half-edge of `v`; for boundary vertices the clockwise-most one
    /// (its twin is a boundary half-edge).
    #[inline]
    pub fn vertex_halfedge(&self, v: VertexId) -> HalfedgeId {
        HalfedgeId(self.v_he[v.idx()])
    }
    /// True when `v` lies on a boundary loop.
    #[inline]
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        let h = self.vertex_halfedge(v);
        self.is_boundary_halfedge(self.twin(h))
    }
    /// The outgoing interior half-edges of `v`, counter-clockwise. For a boundary vertex the
    /// walk starts on one boundary edge; the last half-edge's face touches the other one.
    pub fn outgoing(&self, v: VertexId) -> Outgoing<'_> {
        let start = self.vertex_halfedge(v);
        Outgoing { mesh: self, start, cur: Some(start) }
    }
    /// The neighbours of `v` in counter-clockwise order (for boundary vertices, from one
    /// boundary neighbour to the other, both included).
    pub fn neighbors(&self, v: VertexId) -> Vec<VertexId> {
        let mut out = Vec::new();
        self.neighbors_into(v, &mut out);
        out
    }
    /// [`HalfEdgeMesh::neighbors`] of `v` into `out` (cleared first; the same order), for a
    /// traversal that reuses one buffer.
    pub fn neighbors_into(&self, v: VertexId, out: &mut Vec<VertexId>) {
        out.clear();
        let mut last = None;
        for h in self.outgoing(v) {
            out.push(self.head(h));
            last = Some(h);
        }
        if self.is_boundary_vertex(v) {
            if let Some(last) = last {
                out.push(self.tail(self.prev(last)));
            }
        }
    }
    /// Number of edges at `v`.
    pub fn valence(&self, v: VertexId) -> usize {
        let n = self.outgoing(v).count();
        if self.is_boundary_vertex(v) {
            n + 1
        } else {
            n
        }
    }

    // ---- topology
    /// Boundary loops, each as the interior half-edges along it in order (surface on the left).
    pub fn boundary_loops(&self) -> &[Vec<HalfedgeId>] {
        &self.loops
    }
    /// The vertices of boundary loop `i` in order (surface on the left).
    pub fn boundary_loop_vertices(&self, i: usize) -> Vec<VertexId> {
        self.loops[i].iter().map(|&h| self.tail(h)).collect()
    }
    /// Number of connected components.
    pub fn n_components(&self) -> usize {
        self.n_components
    }
    /// Euler characteristic V − E + F.
    pub fn euler_characteristic(&self) -> i64 {
        self.n_vertices as i64 - self.n_edges() as i64 + self.n_faces() as i64
    }
    /// Genus of a connected surface, from χ = 2 − 2g − b. `None` with several components.
    pub fn genus(&self) -> Option<usize> {
        if self.n_components != 1 {
            return None;
        }
        let g2 = 2 - self.euler_characteristic() - self.loops.len() as i64;
        if g2 < 0 || g2 % 2 != 0 {
            return None;
        }
        Some((g2 / 2) as usize)
    }
}

/// Iterator over the outgoing interior half-edges of a vertex, counter-clockwise.
pub struct Outgoing<'a> {
    mesh: &'a HalfEdgeMesh,
    start: HalfedgeId,
    cur: Option<HalfedgeId>,
}

impl Iterator for Outgoing<'_> {
    type Item = HalfedgeId;
    fn next(&mut self) -> Option<HalfedgeId> {
        let h = self.cur?;
        let m = self.mesh;
        let prev = HalfedgeId(m.he_next[m.he_next[h.idx()] as usize]);
        let t = m.twin(prev);
        self.cur = if m.is_boundary_halfedge(t) || t == self.start { None } else { Some(t) };
        Some(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_sort_of_edge_keys_is_the_comparison_sort() {
        let mut s = 0x1234_5678_9ABC_DEF1u64;
        let mut next = |m: u64| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s % m
        };
        for n in [3u64, 5, 40, 1000] {
            let tris: Vec<[u32; 3]> = (0..3 * n).map(|_| [next(n) as u32, next(n) as u32, next(n) as u32]).collect();
            let got = sorted_by_edge_key(n as usize, &tris);
            // the former implementation: ids sorted by (key, id)
            let key = |h: usize| {
                let t = &tris[h / 3];
                let (a, b) = (t[h % 3] as u64, t[(h % 3 + 1) % 3] as u64);
                (a.min(b) << 32) | a.max(b)
            };
            let mut want: Vec<u32> = (0..3 * tris.len() as u32).collect();
            want.sort_unstable_by_key(|&h| (key(h as usize), h));
            let want: Vec<(u64, u32)> = want.into_iter().map(|h| (key(h as usize), h)).collect();
            assert_eq!(got, want, "n = {n}");
            // planted: two entries of equal key swapped are not the reference order
            if let Some(i) = (1..got.len()).find(|&i| got[i].0 == got[i - 1].0) {
                let mut bad = got.clone();
                bad.swap(i - 1, i);
                assert_ne!(bad, want);
            }
        }
    }

    fn tet() -> Vec<[u32; 3]> {
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]
    }

    #[test]
    fn closed_tetrahedron() {
        let m = HalfEdgeMesh::from_triangles(4, &tet()).unwrap();
        assert_eq!(m.n_edges(), 6);
        assert_eq!(m.n_halfedges(), 12);
        assert_eq!(m.euler_characteristic(), 2);
        assert_eq!(m.genus(), Some(0));
        assert!(m.boundary_loops().is_empty());
        for h in 0..12 {
            let h = HalfedgeId(h);
            assert_eq!(m.twin(m.twin(h)), h);
            assert_eq!(m.head(h), m.tail(m.twin(h)));
            assert_eq!(m.next(m.next(m.next(h))), h);
        }
        for v in 0..4 {
            assert_eq!(m.valence(VertexId(v)), 3);
        }
    }

    #[test]
    fn open_fan_boundary() {
        // a square split in 4 around the centre vertex 4
        let t = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        let m = HalfEdgeMesh::from_triangles(5, &t).unwrap();
        assert_eq!(m.n_edges(), 8);
        assert_eq!(m.boundary_loops().len(), 1);
        assert_eq!(m.boundary_loop_vertices(0).len(), 4);
        let lv = m.boundary_loop_vertices(0);
        // surface on the left: loop goes 0,1,2,3 cyclically
        let i0 = lv.iter().position(|&v| v == VertexId(0)).unwrap();
        assert_eq!(lv[(i0 + 1) % 4], VertexId(1));
        assert_eq!(m.neighbors(VertexId(4)).len(), 4);
        assert!(m.is_boundary_vertex(VertexId(0)));
        assert!(!m.is_boundary_vertex(VertexId(4)));
        assert_eq!(m.valence(VertexId(0)), 3);
        let nb = m.neighbors(VertexId(0));
        assert_eq!(nb.len(), 3);
        assert_eq!(m.genus(), Some(0));
        for b in m.n_interior_halfedges()..m.n_halfedges() {
            let b = HalfedgeId(b as u32);
            assert_eq!(m.next(m.prev(b)), b);
        }
    }

    #[test]
    fn rejects_defects() {
        let e = HalfEdgeMesh::from_triangles(3, &[[0, 1, 1]]).unwrap_err();
        assert!(e.to_string().contains("face 0 repeats vertex 1"), "{e}");
        let e = HalfEdgeMesh::from_triangles(4, &[[0, 1, 2], [0, 1, 3]]).unwrap_err();
        assert!(matches!(e, MeshError::Invalid(ref p) if p.kind == ProblemKind::InconsistentOrientation));
        let e = HalfEdgeMesh::from_triangles(5, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap_err();
        assert!(matches!(e, MeshError::Invalid(ref p) if p.kind == ProblemKind::NonManifoldEdge));
        // two triangles touching at vertex 0 only
        let e = HalfEdgeMesh::from_triangles(5, &[[0, 1, 2], [0, 3, 4]]).unwrap_err();
        assert!(matches!(e, MeshError::Invalid(ref p) if p.kind == ProblemKind::NonManifoldVertex), "{e}");
        let e = HalfEdgeMesh::from_triangles(4, &[[0, 1, 2]]).unwrap_err();
        assert!(matches!(e, MeshError::Invalid(ref p) if p.kind == ProblemKind::UnreferencedVertex));
    }
}

//! Plain-data helpers shared by the checkers: per-face side lengths from positions or from a
//! per-edge length list, and an index of an oriented edge list.
//!
//! Per-face convention: for face `[v0, v1, v2]`, `l[k]` is the length of the side opposite
//! corner `k`: `l[0] = |v1 v2|`, `l[1] = |v2 v0|`, `l[2] = |v0 v1|`.
use crate::error::InputError;
use std::collections::BTreeMap;

/// Euclidean distance between two points of R^n without overflow or underflow
/// (scaled by the largest coordinate difference).
pub fn distance<const N: usize>(p: [f64; N], q: [f64; N]) -> f64 {
    let mut d = [0.0f64; N];
    let mut m = 0.0f64;
    for i in 0..N {
        d[i] = q[i] - p[i];
        m = m.max(d[i].abs());
    }
    if m == 0.0 || !m.is_finite() {
        return if d.iter().any(|x| x.is_nan()) { f64::NAN } else { m };
    }
    let s: f64 = d.iter().map(|x| (x / m) * (x / m)).sum();
    m * s.sqrt()
}

/// Check every face index against `n_vertices`.
pub fn check_indices(triangles: &[[u32; 3]], n_vertices: usize) -> Result<(), InputError> {
    for (f, t) in triangles.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            if v as usize >= n_vertices {
                return Err(InputError::VertexOutOfRange { face: f, corner: k, vertex: v, n_vertices });
            }
        }
    }
    Ok(())
}

/// Per-face side lengths (convention above) of a mesh with vertex positions in R^N (N = 2 for a
/// planar map, 3 for a surface). Errors name the out-of-range face or the non-finite vertex.
pub fn face_lengths_from_positions<const N: usize>(
    positions: &[[f64; N]],
    triangles: &[[u32; 3]],
) -> Result<Vec<[f64; 3]>, InputError> {
    check_indices(triangles, positions.len())?;
    for (i, p) in positions.iter().enumerate() {
        if p.iter().any(|x| !x.is_finite()) {
            return Err(InputError::NonFinite { what: "vertex", index: i });
        }
    }
    Ok(triangles
        .iter()
        .map(|t| {
            let p = [positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]];
            [distance(p[1], p[2]), distance(p[2], p[0]), distance(p[0], p[1])]
        })
        .collect())
}

/// An index of an edge list `&[[u32;2]]` (tail → head): finds the edge of an unordered vertex
/// pair and the sign (+1 along tail → head, −1 against).
#[derive(Debug, Clone)]
pub struct EdgeIndex {
    map: BTreeMap<(u32, u32), usize>,
    edges: Vec<[u32; 2]>,
}

impl EdgeIndex {
    /// Index `edges`; errors on a repeated undirected edge or an edge from a vertex to itself.
    pub fn new(edges: &[[u32; 2]]) -> Result<EdgeIndex, InputError> {
        let mut map = BTreeMap::new();
        for (i, e) in edges.iter().enumerate() {
            if e[0] == e[1] {
                return Err(InputError::LoopEdge { edge: i, vertex: e[0] });
            }
            let key = (e[0].min(e[1]), e[0].max(e[1]));
            if let Some(&first) = map.get(&key) {
                return Err(InputError::DuplicateEdge { edge: i, first, a: e[0], b: e[1] });
            }
            map.insert(key, i);
        }
        Ok(EdgeIndex { map, edges: edges.to_vec() })
    }

    /// `(edge index, sign)` of the step `a → b`: sign +1 when the edge is stored as `[a, b]`,
    /// −1 when stored as `[b, a]`; `None` when no such edge exists.
    pub fn find(&self, a: u32, b: u32) -> Option<(usize, f64)> {
        let &i = self.map.get(&(a.min(b), a.max(b)))?;
        let e = self.edges.get(i)?;
        Some((i, if e[0] == a { 1.0 } else { -1.0 }))
    }

    /// The number of edges.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }
}

/// Per-face side lengths (convention above) from per-edge lengths on an edge list: side
/// `v_i v_j` of each face takes the length of the edge `{v_i, v_j}`. Errors name the face whose
/// side is missing, a duplicate edge, or a non-finite length.
pub fn face_lengths_from_edges(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    edge_lengths: &[f64],
) -> Result<Vec<[f64; 3]>, InputError> {
    if edges.len() != edge_lengths.len() {
        return Err(InputError::LengthMismatch {
            what: "edge_lengths vs edges",
            expected: edges.len(),
            found: edge_lengths.len(),
        });
    }
    let index = EdgeIndex::new(edges)?;
    let mut out = Vec::with_capacity(triangles.len());
    for (f, t) in triangles.iter().enumerate() {
        let mut l = [0.0; 3];
        for k in 0..3 {
            let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            let (e, _) = index.find(a, b).ok_or(InputError::MissingEdge { face: Some(f), a, b })?;
            let len = edge_lengths[e];
            if !len.is_finite() {
                return Err(InputError::NonFinite { what: "edge length", index: e });
            }
            l[k] = len;
        }
        out.push(l);
    }
    Ok(out)
}

/// Number of connected components of the boundary edges (edges with exactly one incident face)
/// of a triangle list over `n` vertices, by union–find over the edges, independent of any
/// half-edge structure (at a non-manifold boundary vertex two loops touching there count once).
pub fn boundary_components(triangles: &[[u32; 3]], n: usize) -> usize {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], x: usize) -> usize {
        let mut r = x;
        while p[r] != r {
            r = p[r];
        }
        p[x] = r;
        r
    }
    let mut on = vec![false; n];
    let edges = edge_runs(triangles);
    for (i, &(a, b)) in edges.ends.iter().enumerate() {
        let (a, b) = (a as usize, b as usize);
        if edges.faces_of(i).len() == 1 && a < n && b < n {
            on[a] = true;
            on[b] = true;
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            parent[ra] = rb;
        }
    }
    (0..n).filter(|&v| on[v] && find(&mut parent, v) == v).count()
}

/// The undirected edges of a triangle list with their incident faces, in sorted order of
/// `(min vertex, max vertex)`: `(a, b, faces)` with `a < b`. Faces with a repeated vertex
/// contribute only their proper sides.
pub fn undirected_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32, Vec<usize>)> {
    let r = edge_runs(triangles);
    (0..r.ends.len()).map(|i| (r.ends[i].0, r.ends[i].1, r.faces_of(i).to_vec())).collect()
}

/// [`undirected_edges`] in compressed rows (no list per edge): edge `i` is `ends[i]`
/// (`a < b`), its incident faces `faces[start[i]..start[i + 1]]`, ascending (a face with a
/// repeated side lists it twice); edges in sorted `(a, b)` order.
pub(crate) struct EdgeRuns {
    pub(crate) ends: Vec<(u32, u32)>,
    start: Vec<usize>,
    faces: Vec<usize>,
}

impl EdgeRuns {
    /// The incident faces of edge `i`.
    pub(crate) fn faces_of(&self, i: usize) -> &[usize] {
        &self.faces[self.start[i]..self.start[i + 1]]
    }
}

/// [`EdgeRuns`] of a triangle list: every proper side as (larger vertex, face), grouped by its
/// smaller vertex in face order (a counting sort), each group sorted — the order of one sort of
/// all `(min, max, face)` sides. Memory stays linear in the list: where the largest index
/// exceeds [`dense_extent`], the sides are sorted in one piece instead (the same runs).
pub(crate) fn edge_runs(triangles: &[[u32; 3]]) -> EdgeRuns {
    let n = vertex_extent(triangles);
    let sides = || {
        triangles.iter().enumerate().flat_map(|(f, t)| {
            (0..3).filter_map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (a != b).then(|| (a.min(b), a.max(b), f))
            })
        })
    };
    // every side (a, b, face), sorted
    let sorted: Vec<(u32, u32, usize)> = if n > dense_extent(triangles) {
        let mut all: Vec<(u32, u32, usize)> = sides().collect();
        all.sort_unstable();
        all
    } else {
        let mut row = vec![0usize; n + 1];
        for (a, _, _) in sides() {
            row[a as usize + 1] += 1;
        }
        for v in 0..n {
            row[v + 1] += row[v];
        }
        let mut fill = row.clone();
        let mut grouped = vec![(0u32, 0u32, 0usize); row[n]];
        for x in sides() {
            grouped[fill[x.0 as usize]] = x;
            fill[x.0 as usize] += 1;
        }
        for a in 0..n {
            grouped[row[a]..row[a + 1]].sort_unstable();
        }
        grouped
    };
    let mut ends = Vec::with_capacity(sorted.len() / 2 + 1);
    let mut start = Vec::with_capacity(sorted.len() / 2 + 2);
    for (i, x) in sorted.iter().enumerate() {
        if i == 0 || (sorted[i - 1].0, sorted[i - 1].1) != (x.0, x.1) {
            ends.push((x.0, x.1));
            start.push(i);
        }
    }
    start.push(sorted.len());
    let faces = sorted.into_iter().map(|x| x.2).collect();
    EdgeRuns { ends, start, faces }
}

/// Vertex counts and Euler characteristic `χ = V − E + F` of a triangle list, with V the
/// number of distinct vertices referenced by faces (unreferenced indices do not count), E the
/// number of distinct undirected sides and F the number of faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct EulerCounts {
    /// Distinct referenced vertices.
    pub vertices: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Faces.
    pub faces: usize,
    /// Edges with exactly one incident face.
    pub boundary_edges: usize,
    /// Edges with more than two incident faces.
    pub nonmanifold_edges: usize,
    /// `V − E + F`.
    pub euler_characteristic: i64,
}

/// Count V, E, F, boundary and non-manifold edges, and χ of a triangle list (see
/// [`EulerCounts`]).
pub fn euler_counts(triangles: &[[u32; 3]]) -> EulerCounts {
    euler_counts_of(triangles, &edge_runs(triangles))
}

/// [`euler_counts`] with the triangle list's [`edge_runs`] already built.
pub(crate) fn euler_counts_of(triangles: &[[u32; 3]], edges: &EdgeRuns) -> EulerCounts {
    let n_referenced = if vertex_extent(triangles) > dense_extent(triangles) {
        let mut verts: Vec<u32> = triangles.iter().flat_map(|t| t.iter().copied()).collect();
        verts.sort_unstable();
        verts.dedup();
        verts.len()
    } else {
        let mut referenced = vec![false; vertex_extent(triangles)];
        for t in triangles {
            for &v in t {
                referenced[v as usize] = true;
            }
        }
        referenced.iter().filter(|&&r| r).count()
    };
    let faces = |i: usize| edges.faces_of(i).len();
    let boundary_edges = (0..edges.ends.len()).filter(|&i| faces(i) == 1).count();
    let nonmanifold_edges = (0..edges.ends.len()).filter(|&i| faces(i) > 2).count();
    let (v, e, f) = (n_referenced, edges.ends.len(), triangles.len());
    EulerCounts {
        vertices: v,
        edges: e,
        faces: f,
        boundary_edges,
        nonmanifold_edges,
        euler_characteristic: v as i64 - e as i64 + f as i64,
    }
}

/// Per-vertex flag (indexed `0..n`): does the vertex lie on a boundary edge (an edge with
/// exactly one incident face)?
pub fn boundary_vertices(triangles: &[[u32; 3]], n: usize) -> Vec<bool> {
    boundary_vertices_of(&edge_runs(triangles), n)
}

/// [`boundary_vertices`] from a triangle list's [`undirected_edges`].
pub(crate) fn boundary_vertices_of(edges: &EdgeRuns, n: usize) -> Vec<bool> {
    let mut out = vec![false; n];
    for (i, &(a, b)) in edges.ends.iter().enumerate() {
        if edges.faces_of(i).len() == 1 {
            if let Some(x) = out.get_mut(a as usize) {
                *x = true;
            }
            if let Some(x) = out.get_mut(b as usize) {
                *x = true;
            }
        }
    }
    out
}

/// The largest vertex extent for which [`edge_runs`] and [`euler_counts`] use per-vertex
/// arrays: a few times the corners, so their memory stays linear in the triangle list
/// whatever its indices (a stray index near `u32::MAX` sorts instead).
fn dense_extent(triangles: &[[u32; 3]]) -> usize {
    4 * 3 * triangles.len() + 1024
}

/// `1 + max index` over all faces (0 for no faces): the length of per-vertex arrays.
pub fn vertex_extent(triangles: &[[u32; 3]]) -> usize {
    triangles.iter().flat_map(|t| t.iter()).map(|&v| v as usize + 1).max().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn boundary_components_count_loops() {
        // two triangles sharing an edge: one loop; two disjoint triangles: two; a closed
        // tetrahedron: none
        assert_eq!(super::boundary_components(&[[0, 1, 2], [0, 2, 3]], 4), 1);
        assert_eq!(super::boundary_components(&[[0, 1, 2], [3, 4, 5]], 6), 2);
        assert_eq!(super::boundary_components(&[[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]], 4), 0);
    }

    /// The map-based definition: each proper side under its sorted key, faces pushed in order.
    fn reference(triangles: &[[u32; 3]]) -> Vec<(u32, u32, Vec<usize>)> {
        let mut map: std::collections::BTreeMap<(u32, u32), Vec<usize>> = std::collections::BTreeMap::new();
        for (f, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a != b {
                    map.entry((a.min(b), a.max(b))).or_default().push(f);
                }
            }
        }
        map.into_iter().map(|((a, b), fs)| (a, b, fs)).collect()
    }

    /// `undirected_edges` (compressed rows) equals the map definition on random triangle lists
    /// with repeated vertices, repeated sides and non-manifold edges, on lists with indices near
    /// `u32::MAX` (the sorted path, memory linear in the list) and on the empty list; the Euler
    /// counts equal the map definition's, and those and the boundary flags built from one edge
    /// list equal the standalone ones.
    /// Planted: a list with one face dropped gives a different result.
    #[test]
    fn undirected_edges_match_the_map_definition() {
        assert!(super::undirected_edges(&[]).is_empty());
        let mut state = 0x2545f4914f6cdd1du64;
        let mut next = |m: u32| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % u64::from(m)) as u32
        };
        for round in 0..60 {
            let nv = 3 + next(40);
            let mut tris: Vec<[u32; 3]> = (0..1 + next(200)).map(|_| [next(nv), next(nv), next(nv)]).collect();
            if round >= 50 {
                // indices far beyond the list (the sorted path; memory linear in the list)
                for t in tris.iter_mut().step_by(3) {
                    t[0] = u32::MAX - next(4);
                }
            }
            let got = super::undirected_edges(&tris);
            assert_eq!(got, reference(&tris), "round {round}");
            let n = super::vertex_extent(&tris).min(64);
            let runs = super::edge_runs(&tris);
            assert_eq!(super::boundary_vertices_of(&runs, n), super::boundary_vertices(&tris, n));
            assert_eq!(super::euler_counts_of(&tris, &runs), super::euler_counts(&tris));
            // the counts against the map definition's edges and a set of the vertices
            let want = reference(&tris);
            let verts: std::collections::BTreeSet<u32> = tris.iter().flatten().copied().collect();
            let c = super::euler_counts(&tris);
            assert_eq!((c.vertices, c.edges, c.faces), (verts.len(), want.len(), tris.len()), "round {round}");
            assert_eq!(c.boundary_edges, want.iter().filter(|e| e.2.len() == 1).count(), "round {round}");
            assert_eq!(c.nonmanifold_edges, want.iter().filter(|e| e.2.len() > 2).count(), "round {round}");
            if tris.len() > 1 {
                assert_ne!(super::undirected_edges(&tris[1..]), reference(&tris), "round {round}: a dropped face must show");
            }
        }
    }
}

//! Shortest-path spanning tree of the vertex–edge graph (Dijkstra on edge lengths), step 1
//! of the fundamental-group algorithm of §3.1.
use super::{check_lengths, TopologyError};
use crate::{EdgeId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Options of [`shortest_path_tree_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TreeOptions {
    /// When true, a path is charged first by the number of boundary vertices it passes
    /// *through* (the root and the path's end do not count) and only then by its length
    /// (lexicographic cost). The tree then reaches boundary vertices as leaves wherever
    /// the interior allows, which keeps tree–cotree loops off the boundary. Default false:
    /// plain shortest paths.
    pub avoid_boundary: bool,
}

/// A spanning tree of the vertices reachable from `root`, stored as parent pointers.
#[derive(Debug, Clone, PartialEq)]
pub struct SpanningTree {
    /// The root vertex.
    pub root: VertexId,
    /// For each vertex, the half-edge from its parent to it (`head(parent[v]) == v`);
    /// `None` for the root and for vertices the tree does not reach (other components).
    pub parent: Vec<Option<HalfedgeId>>,
    /// For each vertex, the length of its tree path to the root (the Dijkstra distance
    /// when [`TreeOptions::avoid_boundary`] is false); `f64::INFINITY` when not reached.
    pub dist: Vec<f64>,
    /// The reached vertices in the order Dijkstra settled them (root first, `dist`
    /// non-decreasing for plain shortest paths).
    pub order: Vec<VertexId>,
}

impl SpanningTree {
    /// True when the tree reaches `v` (false for ids out of range).
    pub fn reached(&self, v: VertexId) -> bool {
        v == self.root || matches!(self.parent.get(v.idx()), Some(Some(_)))
    }

    /// The half-edges of the tree path from `v` up to the root, consecutive head to tail
    /// (`tail(first) == v`, `head(last) == root`). Empty for the root, for unreached
    /// vertices and for ids out of range.
    pub fn path_to_root(&self, mesh: &HalfEdgeMesh, v: VertexId) -> Vec<HalfedgeId> {
        let (mut out, end) = walk_parents(&self.parent, mesh, v);
        if end != self.root {
            out.clear();
        }
        out
    }

    /// The half-edges of the tree path from the root down to `v` (`tail(first) == root`,
    /// `head(last) == v`). Empty for the root and for unreached vertices.
    pub fn path_from_root(&self, mesh: &HalfEdgeMesh, v: VertexId) -> Vec<HalfedgeId> {
        let mut p: Vec<HalfedgeId> = self.path_to_root(mesh, v).into_iter().map(|h| mesh.twin(h)).collect();
        p.reverse();
        p
    }

    /// Per-edge mask of the tree edges (indexed by `EdgeId`).
    pub fn edge_mask(&self, mesh: &HalfEdgeMesh) -> Vec<bool> {
        let mut m = vec![false; mesh.n_edges()];
        for h in self.parent.iter().flatten() {
            if h.idx() < mesh.n_halfedges() {
                m[mesh.edge(*h).idx()] = true;
            }
        }
        m
    }

    /// The tree edges, sorted by id.
    pub fn edges(&self, mesh: &HalfEdgeMesh) -> Vec<EdgeId> {
        self.edge_mask(mesh).iter().enumerate().filter(|(_, &b)| b).map(|(e, _)| EdgeId::from_idx(e)).collect()
    }
}

/// Lexicographic Dijkstra key: (boundary vertices passed through, length, vertex id).
#[derive(Clone, Copy, PartialEq)]
struct Key {
    hops: u32,
    dist: f64,
    v: u32,
}
impl Eq for Key {}
impl Ord for Key {
    fn cmp(&self, o: &Self) -> Ordering {
        // reversed: BinaryHeap is a max-heap
        o.hops.cmp(&self.hops).then(o.dist.total_cmp(&self.dist)).then(o.v.cmp(&self.v))
    }
}
impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Shortest-path tree from `root` over all edges (boundary edges included), with edge
/// lengths `lengths[e]` (indexed by `EdgeId`, finite and ≥ 0): Dijkstra's algorithm,
/// `dist(w) = min_u dist(u) + l(uw)`, the tree of §3.1 step 1.
///
/// Deterministic: the queue is ordered by (distance, vertex id) and among equally short
/// paths a vertex keeps the parent half-edge with the smallest id. Only the component of
/// `root` is spanned; other vertices keep `parent = None`, `dist = ∞`.
pub fn shortest_path_tree(mesh: &HalfEdgeMesh, lengths: &[f64], root: VertexId) -> Result<SpanningTree, TopologyError> {
    shortest_path_tree_with(mesh, lengths, root, &TreeOptions::default())
}

/// [`shortest_path_tree`] with options (see [`TreeOptions`]).
pub fn shortest_path_tree_with(
    mesh: &HalfEdgeMesh,
    lengths: &[f64],
    root: VertexId,
    opts: &TreeOptions,
) -> Result<SpanningTree, TopologyError> {
    let f = shortest_path_forest_with(mesh, lengths, &[root], opts)?;
    Ok(SpanningTree { root, parent: f.parent, dist: f.dist, order: f.order })
}

/// A shortest-path forest grown from several sources at once (each at distance 0): for every
/// reached vertex the half-edge from its parent, its distance to the nearest source, and the
/// number of boundary vertices its path passes through (with [`TreeOptions::avoid_boundary`];
/// the sources and the path's end do not count).
#[derive(Debug, Clone, PartialEq)]
pub struct ShortestPathForest {
    /// The sources (distance 0, no parent), as given.
    pub sources: Vec<VertexId>,
    /// For each vertex, the half-edge from its parent to it; `None` for the sources and for
    /// unreached vertices.
    pub parent: Vec<Option<HalfedgeId>>,
    /// Length of each vertex's forest path to its source (`f64::INFINITY` when not reached).
    pub dist: Vec<f64>,
    /// Boundary vertices each vertex's path passes through (the first key of the
    /// lexicographic cost; always 0 without `avoid_boundary`); `u32::MAX` when not reached.
    pub through_boundary: Vec<u32>,
    /// The reached vertices in the order they were settled.
    pub order: Vec<VertexId>,
}

impl ShortestPathForest {
    /// The half-edges of the forest path from `v` to its source, consecutive head to tail
    /// (`tail(first) == v`, `head(last)` a source). Empty for a source or an unreached vertex.
    pub fn path_to_source(&self, mesh: &HalfEdgeMesh, v: VertexId) -> Vec<HalfedgeId> {
        let (mut out, end) = walk_parents(&self.parent, mesh, v);
        if !self.sources.contains(&end) {
            out.clear();
        }
        out
    }
}

/// The half-edges from `v` up its parents (consecutive head to tail) and the vertex where the
/// walk stops (no parent, or an out-of-range one). At most one step per vertex: guards against
/// a corrupted parent array.
fn walk_parents(parent: &[Option<HalfedgeId>], mesh: &HalfEdgeMesh, v: VertexId) -> (Vec<HalfedgeId>, VertexId) {
    let mut out = Vec::new();
    let mut cur = v;
    for _ in 0..parent.len() {
        match parent.get(cur.idx()) {
            Some(Some(h)) if h.idx() < mesh.n_halfedges() => {
                out.push(mesh.twin(*h));
                cur = mesh.tail(*h);
            }
            _ => break,
        }
    }
    (out, cur)
}

/// [`shortest_path_tree_with`] from several sources (Dijkstra with every source at distance
/// 0: the forest of shortest paths to the nearest source). With one source it is exactly
/// [`shortest_path_tree_with`] (same parents, distances and order). Deterministic as that one;
/// duplicate sources are ignored.
pub fn shortest_path_forest_with(
    mesh: &HalfEdgeMesh,
    lengths: &[f64],
    sources: &[VertexId],
    opts: &TreeOptions,
) -> Result<ShortestPathForest, TopologyError> {
    check_lengths(mesh, lengths)?;
    let n = mesh.n_vertices();
    let mut is_source = vec![false; n];
    for &s in sources {
        if s.idx() >= n {
            return Err(TopologyError::InvalidVertex { vertex: s.idx(), n_vertices: n });
        }
        is_source[s.idx()] = true;
    }
    let mut hops = vec![u32::MAX; n];
    let mut dist = vec![f64::INFINITY; n];
    let mut parent: Vec<Option<HalfedgeId>> = vec![None; n];
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut heap = BinaryHeap::new();
    for &s in sources {
        if hops[s.idx()] == 0 {
            continue;
        }
        hops[s.idx()] = 0;
        dist[s.idx()] = 0.0;
        heap.push(Key { hops: 0, dist: 0.0, v: s.0 });
    }
    while let Some(Key { hops: ku, dist: du, v }) = heap.pop() {
        let u = v as usize;
        if done[u] || ku != hops[u] || du != dist[u] {
            continue;
        }
        done[u] = true;
        order.push(VertexId(v));
        let uv = VertexId(v);
        let on_boundary = mesh.is_boundary_vertex(uv);
        let through = u32::from(opts.avoid_boundary && !is_source[u] && on_boundary);
        let mut relax = |h: HalfedgeId| {
            let w = mesh.head(h).idx();
            if done[w] {
                return;
            }
            let nh = ku.saturating_add(through);
            let nd = du + lengths[mesh.edge(h).idx()];
            let better = match (nh.cmp(&hops[w]), nd.total_cmp(&dist[w])) {
                (Ordering::Less, _) => true,
                (Ordering::Equal, Ordering::Less) => true,
                (Ordering::Equal, Ordering::Equal) => parent[w].is_none_or(|p| h < p),
                _ => false,
            };
            if better {
                let improved = nh != hops[w] || nd != dist[w];
                hops[w] = nh;
                dist[w] = nd;
                parent[w] = Some(h);
                if improved {
                    heap.push(Key { hops: nh, dist: nd, v: w as u32 });
                }
            }
        };
        // all outgoing half-edges, then the boundary one of a boundary vertex (the order of
        // before, without collecting them)
        let mut last = None;
        for h in mesh.outgoing(uv) {
            relax(h);
            last = Some(h);
        }
        if on_boundary {
            if let Some(last) = last {
                relax(mesh.twin(mesh.prev(last)));
            }
        }
    }
    Ok(ShortestPathForest { sources: sources.to_vec(), parent, dist, through_boundary: hops, order })
}

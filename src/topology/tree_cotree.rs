//! Tree–cotree construction of the fundamental-group generators (dissertation §3.1,
//! "Fundamental Group Generators", Eq. 3.1).
//!
//! 1. `T` = shortest-path tree of the vertex graph from a root ([`super::tree`]).
//! 2. The dual graph: faces, joined across every edge *not* in `T`.
//! 3. Each such dual edge `ē` gets the weight `w(ē) = l(γ₁) + l(γ₂) + l(e)` (the length of
//!    the loop `e` would close with the tree paths `γ₁, γ₂` from its ends to the root).
//! 4. `T*` = a maximal spanning tree of the dual graph for these weights (Kruskal).
//! 5. The edges in neither `T` nor `T*` are exactly `2g` edges `e₁, …, e_{2g}`.
//! 6. `T ∪ e_k` contains a unique loop `γ_k`; `{γ_k}` generate `π₁(S, root)` and form a
//!    basis of `H₁(S, ℤ)` (of the closed surface obtained by capping the holes).
//!
//! Surfaces with boundary: every boundary loop is capped by one *virtual face* (a dual
//! vertex of its own), so the dual graph is that of the closed surface of the same genus
//! and step 5 still leaves exactly `2g` edges. The boundary loops themselves are returned
//! separately; only `b − 1` of them are independent in `H₁` (their sum bounds). Together,
//! the `2g` genus loops and any `b − 1` boundary loops form a basis of `H₁(S, ℤ)` (rank
//! `2g + b − 1`; `π₁` is free of that rank, with the boundary loops joined to the root by
//! tree paths). To keep the loops off the boundary the
//! primal tree uses [`TreeOptions::avoid_boundary`] and dual edges touching a boundary
//! vertex are taken into `T*` first, so generators leave the boundary only where the
//! interior cannot close them.
//!
//! Genus 0 with `b ≥ 2` boundary loops: [`Generators::boundary_cuts`] holds the *comb*
//! ([`boundary_comb`]: every loop joined to the longest by its shortest interior path), which
//! [`crate::topology::cut::cut_graph`] cuts along instead of tree paths through the root, and
//! [`central_root_in`] picks a root at the centre of that domain: the side pairings of the
//! fundamental domain then each go round one loop and stay small in the root's frame.
use super::loops::{check_loop, integer_determinant, intersection_matrix, simple_cycle};
use super::tree::{shortest_path_forest_with, shortest_path_tree_with, SpanningTree, TreeOptions};
use super::{check_lengths, TopologyError};
use crate::report::{Check, Report};
use crate::{EdgeId, HalfEdgeMesh, HalfedgeId, VertexId};

/// The output of [`generators`].
#[derive(Debug, Clone)]
pub struct Generators {
    /// The base point of the loops (the tree root).
    pub root: VertexId,
    /// Exactly `2g` closed loops based at `root`, each `path(root → tail(e)), e,
    /// path(head(e) → root)` for one generator edge `e` (oriented along
    /// `edge_halfedge(e)`), consecutive half-edges head to tail. They generate `π₁(S, root)`
    /// (closed surfaces) and are sorted by length, then by generator edge id. A loop walks
    /// the stem from the root to where its two tree paths meet out and back.
    pub genus_loops: Vec<Vec<HalfedgeId>>,
    /// `genus_loops[k]` without its stem ([`simple_cycle`]): a simple cycle through the
    /// generator edge, freely homotopic to the loop; use it to slice along one generator.
    pub genus_cycles: Vec<Vec<HalfedgeId>>,
    /// The generator edge of each loop (`G − T_G` of §3.1 step 5), in loop order.
    pub generator_edges: Vec<EdgeId>,
    /// One loop per boundary component, interior half-edges with the surface on the left
    /// (as [`HalfEdgeMesh::boundary_loops`]). Only `b − 1` of them are independent in
    /// `H₁(S)`.
    pub boundary_loops: Vec<Vec<HalfedgeId>>,
    /// The primal spanning tree `T`.
    pub tree: SpanningTree,
    /// Genus 0 with `b ≥ 2` boundary loops: the *comb* that [`crate::topology::cut::cut_graph`]
    /// cuts along instead of tree paths through the root ([`boundary_comb`]): for every
    /// boundary loop but the base one, the shortest path through the interior from it to the
    /// base loop, as half-edges from the loop's vertex to the base loop. Empty otherwise (and
    /// when no such comb exists; then the cut graph is the tree paths, see there).
    pub boundary_cuts: Vec<Vec<HalfedgeId>>,
    /// The base boundary loop of [`Generators::boundary_cuts`] (index into
    /// [`Generators::boundary_loops`]); `None` when there is no comb.
    pub comb_base: Option<usize>,
    /// Checks: loop count = 2g, every loop closed, intersection form of the loops
    /// unimodular (`|det| = 1`, i.e. the loops are a basis of `H₁`; run for `2g ≤ 64`).
    pub report: Report,
}

struct Dsu {
    p: Vec<u32>,
    sz: Vec<u32>,
}
impl Dsu {
    fn new(n: usize) -> Dsu {
        Dsu { p: (0..n as u32).collect(), sz: vec![1; n] }
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.p[x as usize] != x {
            let g = self.p[self.p[x as usize] as usize];
            self.p[x as usize] = g;
            x = g;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) -> bool {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return false;
        }
        if self.sz[a as usize] < self.sz[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.p[b as usize] = a;
        self.sz[a as usize] += self.sz[b as usize];
        true
    }
}

/// The default root: vertex 0 on a closed surface, otherwise the interior vertex of
/// smallest id (vertex 0 if every vertex is on the boundary). See [`central_root`] for a root
/// that keeps the loops short.
pub fn default_root(mesh: &HalfEdgeMesh) -> VertexId {
    if mesh.boundary_loops().is_empty() {
        return VertexId(0);
    }
    (0..mesh.n_vertices())
        .map(VertexId::from_idx)
        .find(|&v| !mesh.is_boundary_vertex(v))
        .unwrap_or(VertexId(0))
}

/// An approximate centre of the vertex graph: the middle of a double-sweep breadth-first
/// diameter path from vertex 0, moved to the nearest interior vertex on a surface with
/// boundary. As a tree–cotree root it keeps the loops short (each runs root → edge → root),
/// which keeps deck and Fuchsian generators well conditioned (on `genus_surface(3, 8)` the
/// largest |trace| drops from about 100 to 12 and the relation residual from 5e-8 to 2e-9).
/// Deterministic: ties go to the smallest vertex id.
pub fn central_root(mesh: &HalfEdgeMesh) -> VertexId {
    let n = mesh.n_vertices();
    if n == 0 {
        return VertexId(0);
    }
    // breadth-first search in hops; returns (parents, order of discovery)
    let bfs = |src: VertexId| -> (Vec<u32>, Vec<VertexId>) {
        let mut parent = vec![u32::MAX; n];
        let mut order = Vec::with_capacity(n);
        parent[src.idx()] = src.0;
        order.push(src);
        let mut head = 0;
        let mut nb = Vec::new();
        while head < order.len() {
            let v = order[head];
            head += 1;
            mesh.neighbors_into(v, &mut nb);
            nb.sort_unstable();
            for &w in &nb {
                if parent[w.idx()] == u32::MAX {
                    parent[w.idx()] = v.0;
                    order.push(w);
                }
            }
        }
        (parent, order)
    };
    let (_, order0) = bfs(VertexId(0));
    let a = *order0.last().unwrap_or(&VertexId(0));
    let (parent, order_a) = bfs(a);
    let b = *order_a.last().unwrap_or(&a);
    let mut path = vec![b];
    let mut v = b;
    while v != a && path.len() <= n {
        v = VertexId(parent[v.idx()]);
        path.push(v);
    }
    let mid = path[path.len() / 2];
    if mesh.boundary_loops().is_empty() || !mesh.is_boundary_vertex(mid) {
        return mid;
    }
    let (_, order_m) = bfs(mid);
    order_m.into_iter().find(|&v| !mesh.is_boundary_vertex(v)).unwrap_or(mid)
}

/// Sweeps of the centre refinement of [`central_root_in`] (each: two shortest-path searches).
pub const CENTRE_SWEEPS: usize = 6;

/// A tree–cotree root central in the *fundamental domain* for the metric `lengths`, where
/// that domain does not depend on the root: a genus-0 surface with `b ≥ 2` boundary loops,
/// cut along its [`boundary_comb`]. The root is the interior vertex of the domain (off the
/// comb and the boundary) of smallest eccentricity found by refining a far-point set (start at
/// [`central_root`]; repeatedly add the vertex farthest from the current centre to the set
/// and move the centre to the vertex minimising its largest distance to the set; keep the
/// centre of smallest eccentricity seen; [`CENTRE_SWEEPS`] sweeps), in the domain's own path
/// metric (shortest paths that do not cross the comb). The deck group's side pairings are
/// evaluated in the root's frame, with entries ~`e^R/4` for copies at distance `R` from the
/// root: a central root keeps `R` near the domain's radius.
///
/// Every other surface (closed, genus ≥ 1, a disk, no comb, bad lengths): exactly
/// [`central_root`] (combinatorial), so their results do not change. Deterministic.
pub fn central_root_in(mesh: &HalfEdgeMesh, lengths: &[f64]) -> VertexId {
    central_root_in_with(mesh, lengths, CENTRE_SWEEPS).0
}

/// [`central_root_in`] with `sweeps` refinement sweeps (0: the copy of [`central_root`] when
/// it is inside the domain); also returns the root's eccentricity in the domain's path metric
/// (`NaN` where [`central_root`] is returned unchanged).
pub fn central_root_in_with(mesh: &HalfEdgeMesh, lengths: &[f64], sweeps: usize) -> (VertexId, f64) {
    let hop = central_root(mesh);
    let hop_nan = (hop, f64::NAN);
    if mesh.genus() != Some(0) || mesh.boundary_loops().len() < 2 || check_lengths(mesh, lengths).is_err() {
        return hop_nan;
    }
    let Ok(Some(comb)) = boundary_comb(mesh, lengths) else { return hop_nan };
    let mut edges: Vec<EdgeId> = comb.paths.iter().flatten().map(|&h| mesh.edge(h)).collect();
    edges.sort_unstable();
    edges.dedup();
    let Ok(sl) = super::cut::slice(mesh, &edges) else { return hop_nan };
    let sm = &sl.mesh;
    let sll: Vec<f64> = sl.edge_to_original.iter().map(|e| lengths[e.idx()]).collect();
    let n = sm.n_vertices();
    let interior: Vec<bool> = (0..n).map(|v| !sm.is_boundary_vertex(VertexId::from_idx(v))).collect();
    let dist = |s: usize| -> Option<Vec<f64>> {
        super::tree::shortest_path_forest_with(sm, &sll, &[VertexId::from_idx(s)], &TreeOptions::default()).ok().map(|f| f.dist)
    };
    let farthest = |d: &[f64]| -> (usize, f64) {
        let mut best = (0usize, f64::NEG_INFINITY);
        for (v, &x) in d.iter().enumerate() {
            if x > best.1 {
                best = (v, x);
            }
        }
        best
    };
    let Some(mut c) = (0..n).find(|&v| sl.to_original[v] == hop && interior[v]).or_else(|| interior.iter().position(|&b| b)) else {
        return hop_nan;
    };
    let mut far_max = vec![0.0f64; n];
    let mut set: Vec<usize> = Vec::new();
    let mut best = (f64::INFINITY, c);
    for _ in 0..=sweeps {
        let Some(dc) = dist(c) else { return hop_nan };
        let (f, ecc) = farthest(&dc);
        if !ecc.is_finite() {
            return hop_nan;
        }
        if ecc < best.0 {
            best = (ecc, c);
        }
        if set.contains(&f) || set.len() == sweeps {
            break;
        }
        set.push(f);
        let Some(df) = dist(f) else { return hop_nan };
        for (m, &x) in far_max.iter_mut().zip(&df) {
            *m = m.max(x);
        }
        let next = (0..n).filter(|&v| interior[v]).min_by(|&a, &b| far_max[a].total_cmp(&far_max[b]).then(a.cmp(&b)));
        match next {
            Some(v) => c = v,
            None => break,
        }
    }
    (sl.to_original[best.1], best.0)
}

/// Map each boundary half-edge (no face) to the index of its boundary loop.
pub(crate) fn boundary_loop_of(mesh: &HalfEdgeMesh) -> Vec<u32> {
    let nint = mesh.n_interior_halfedges();
    let mut m = vec![u32::MAX; mesh.n_halfedges() - nint];
    for (i, lp) in mesh.boundary_loops().iter().enumerate() {
        for &h in lp {
            let b = mesh.twin(h);
            if b.idx() >= nint {
                m[b.idx() - nint] = i as u32;
            }
        }
    }
    m
}

/// Fundamental-group generators by tree–cotree (§3.1, Eq. 3.1): exactly `2g` closed loops
/// through `root` (default [`default_root`]), short for the metric `lengths` (per edge,
/// indexed by `EdgeId`, finite and ≥ 0), plus the `b` boundary loops.
///
/// Works for any connected orientable surface, closed or with boundary (holes are capped
/// by virtual dual vertices, see the module docs). Genus 0 gives no genus loops.
/// Errors: [`TopologyError::NotConnected`] for several components, bad lengths or root,
/// and [`TopologyError::GeneratorCount`] if the leftover count is not 2g (never expected).
/// Deterministic: Kruskal sorts dual edges by (touches boundary, weight) descending, ties
/// by edge id.
pub fn generators(mesh: &HalfEdgeMesh, lengths: &[f64], root: Option<VertexId>) -> Result<Generators, TopologyError> {
    generators_with(mesh, lengths, root, true)
}

/// [`generators`], with the genus-0 [`boundary_comb`] only when `comb` is true (false: no
/// [`Generators::boundary_cuts`], so the cut graph joins the boundary loops by tree paths
/// through the root, the construction before the comb).
pub fn generators_with(mesh: &HalfEdgeMesh, lengths: &[f64], root: Option<VertexId>, comb: bool) -> Result<Generators, TopologyError> {
    if mesh.n_components() != 1 {
        return Err(TopologyError::NotConnected(mesh.n_components()));
    }
    check_lengths(mesh, lengths)?;
    let root = root.unwrap_or_else(|| default_root(mesh));
    if root.idx() >= mesh.n_vertices() {
        return Err(TopologyError::InvalidVertex { vertex: root.idx(), n_vertices: mesh.n_vertices() });
    }
    let has_boundary = !mesh.boundary_loops().is_empty();
    let tree = shortest_path_tree_with(mesh, lengths, root, &TreeOptions { avoid_boundary: has_boundary })?;
    let in_tree = tree.edge_mask(mesh);
    let nf = mesh.n_faces();
    let nb = mesh.boundary_loops().len();
    let loop_of = boundary_loop_of(mesh);
    let nint = mesh.n_interior_halfedges();
    let node = |h: HalfedgeId| -> u32 {
        match mesh.face(h) {
            Some(f) => f.0,
            None => nf as u32 + loop_of[h.idx() - nint],
        }
    };
    // dual edges: every edge not in T
    let mut cand: Vec<(bool, f64, u32)> = Vec::with_capacity(mesh.n_edges());
    for e in 0..mesh.n_edges() {
        if in_tree[e] {
            continue;
        }
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        let touches = mesh.is_boundary_vertex(a) || mesh.is_boundary_vertex(b);
        let w = tree.dist[a.idx()] + tree.dist[b.idx()] + lengths[e];
        cand.push((touches, w, e as u32));
    }
    // maximal spanning tree: larger key first, ties by smaller edge id
    cand.sort_by(|x, y| y.0.cmp(&x.0).then(y.1.total_cmp(&x.1)).then(x.2.cmp(&y.2)));
    let mut dsu = Dsu::new(nf + nb);
    let mut leftover: Vec<(f64, u32)> = Vec::new();
    for &(_, w, e) in &cand {
        let h = mesh.edge_halfedge(EdgeId(e));
        if !dsu.union(node(h), node(mesh.twin(h))) {
            leftover.push((w, e));
        }
    }
    let g = mesh.genus().unwrap_or(0);
    if leftover.len() != 2 * g {
        return Err(TopologyError::GeneratorCount { expected: 2 * g, got: leftover.len() });
    }
    leftover.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut genus_loops = Vec::with_capacity(2 * g);
    let mut genus_cycles = Vec::with_capacity(2 * g);
    let mut generator_edges = Vec::with_capacity(2 * g);
    for &(_, e) in &leftover {
        let h = mesh.edge_halfedge(EdgeId(e));
        let mut lp = tree.path_from_root(mesh, mesh.tail(h));
        lp.push(h);
        lp.extend(tree.path_to_root(mesh, mesh.head(h)));
        genus_cycles.push(simple_cycle(mesh, &lp));
        genus_loops.push(lp);
        generator_edges.push(EdgeId(e));
    }
    let mut report = Report::new("tree_cotree_generators");
    report.push_check(Check::at_most(
        "genus_loop_count_error",
        (genus_loops.len() as f64 - 2.0 * g as f64).abs(),
        0.0,
        format!("{} loops for genus {g}", genus_loops.len()),
    ).because("exact count: a surface of genus g has 2g tree-cotree generators"));
    let open = genus_loops.iter().enumerate().filter(|(i, lp)| check_loop(mesh, lp, *i).is_err()).count();
    report.push_check(
        Check::at_most("open_loops", open as f64, 0.0, "loops that are not closed").because("exact: every generator is a closed edge loop"),
    );
    if g > 0 && 2 * g <= 64 {
        match intersection_matrix(mesh, &genus_loops) {
            Ok(m) => {
                let det = integer_determinant(&m);
                let abs = if det < num_bigint::BigInt::from(0) { -det.clone() } else { det.clone() };
                let dev = if abs == num_bigint::BigInt::from(1) { 0.0 } else { 1.0 };
                report.push_check(Check::at_most(
                    "intersection_form_not_unimodular",
                    dev,
                    0.0,
                    format!("det of the {}x{} intersection matrix = {det}", 2 * g, 2 * g),
                ).because("exact integer determinant: the loops form a basis of H1 exactly when their intersection form is unimodular"));
            }
            Err(e) => report.note(format!("intersection matrix not computed: {e}")),
        }
    } else if g > 0 {
        report.note("intersection form check skipped (2g > 64)");
    }
    report.note(format!(
        "root {root}, genus {g}, {nb} boundary loops, tree {}",
        if has_boundary { "avoiding boundary vertices" } else { "of shortest paths" }
    ));
    let (comb_base, boundary_cuts) = if comb && g == 0 && nb >= 2 {
        match boundary_comb(mesh, lengths)? {
            Some(c) => {
                report.note(format!(
                    "genus 0 with {nb} boundary loops: cut along the comb of {} shortest interior paths to boundary loop {} (the longest)",
                    c.paths.len(),
                    c.base
                ));
                (Some(c.base), c.paths)
            }
            None => {
                report.note("genus 0: no comb of disjoint interior paths to the longest boundary loop; cut along tree paths");
                (None, Vec::new())
            }
        }
    } else {
        (None, Vec::new())
    };
    Ok(Generators {
        root,
        genus_loops,
        genus_cycles,
        generator_edges,
        boundary_loops: mesh.boundary_loops().to_vec(),
        tree,
        boundary_cuts,
        comb_base,
        report,
    })
}

/// The comb of [`boundary_comb`].
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryComb {
    /// The base loop (index into [`HalfEdgeMesh::boundary_loops`]).
    pub base: usize,
    /// One path per other boundary loop, in loop order: half-edges from the loop's vertex
    /// nearest the base loop to a base-loop vertex, through interior vertices only.
    pub paths: Vec<Vec<HalfedgeId>>,
    /// The length of each path in the given metric.
    pub lengths: Vec<f64>,
}

/// The cut of a genus-0 surface with `b ≥ 2` boundary loops used for its fundamental domain:
/// the base loop is the longest (in `lengths`; ties: the first), and every other loop is
/// joined to it by its shortest path through the interior (a multi-source shortest-path
/// forest grown from the base loop's vertices, [`TreeOptions::avoid_boundary`], from the
/// loop's vertex nearest the base loop, ties by vertex id). The paths lie in one forest, so
/// they never cross (they may merge), and the surface cut along them is a disk whose side
/// pairings each go round the loops beyond one path (one loop where the paths do not merge).
///
/// Why not tree paths through the root (the cut of surfaces of genus ≥ 1): those join every
/// loop through the root, which then sits at a corner of the domain, and the domain's far
/// side lies beyond whole subtrees of loops: on conte69 cut along 20 landmarks the root
/// frame's farthest copy was at hyperbolic distance 23.2 (side pairings with entries 4e9,
/// beyond f64's SU(1,1) rounding); with the comb and a central root 10–11.
///
/// `None` when some loop cannot be joined without passing through a vertex of a third loop
/// (or is not reached): the paths would then not cut the surface into a disk.
pub fn boundary_comb(mesh: &HalfEdgeMesh, lengths: &[f64]) -> Result<Option<BoundaryComb>, TopologyError> {
    check_lengths(mesh, lengths)?;
    let loops = mesh.boundary_loops();
    if loops.len() < 2 {
        return Ok(None);
    }
    let len = |bl: &[HalfedgeId]| -> f64 { bl.iter().map(|&h| lengths[mesh.edge(h).idx()]).sum() };
    let mut base = 0usize;
    let mut best = len(&loops[0]);
    for (i, bl) in loops.iter().enumerate().skip(1) {
        let l = len(bl);
        if l > best {
            best = l;
            base = i;
        }
    }
    let sources: Vec<VertexId> = loops[base].iter().map(|&h| mesh.tail(h)).collect();
    let forest = shortest_path_forest_with(mesh, lengths, &sources, &TreeOptions { avoid_boundary: true })?;
    let mut paths = Vec::with_capacity(loops.len() - 1);
    let mut plen = Vec::with_capacity(loops.len() - 1);
    for (i, bl) in loops.iter().enumerate() {
        if i == base {
            continue;
        }
        let start = bl
            .iter()
            .map(|&h| mesh.tail(h))
            .min_by(|a, b| {
                let (ka, kb) = ((forest.through_boundary[a.idx()], forest.dist[a.idx()]), (forest.through_boundary[b.idx()], forest.dist[b.idx()]));
                ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1)).then(a.cmp(b))
            });
        let Some(v) = start else { return Ok(None) };
        if forest.through_boundary[v.idx()] != 0 || !forest.dist[v.idx()].is_finite() {
            return Ok(None);
        }
        let p = forest.path_to_source(mesh, v);
        if p.is_empty() {
            return Ok(None);
        }
        plen.push(p.iter().map(|&h| lengths[mesh.edge(h).idx()]).sum());
        paths.push(p);
    }
    Ok(Some(BoundaryComb { base, paths, lengths: plen }))
}

//! Cut graphs, slicing a surface open along edges, and the fundamental domain (§3.1
//! "Fuchs Group Generators": slice the surface along the cut graph `G` of Eq. 3.1 to get a
//! fundamental domain `M̄`; the generators and their inverses become boundary segments).
use super::loops::check_ids;
use super::tree_cotree::{generators, Generators};
use super::TopologyError;
use crate::report::{Check, Report};
use crate::{EdgeId, HalfEdgeMesh, HalfedgeId, Mesh, VertexId};

/// A surface sliced open along a set of edges.
///
/// Faces keep their ids and their corner order, so interior half-edge `3f + k` of
/// [`Sliced::mesh`] corresponds to interior half-edge `3f + k` of the original mesh
/// (per-corner and per-face data carry over unchanged).
#[derive(Debug, Clone)]
pub struct Sliced {
    /// The triangles of the sliced surface (face `f` is original face `f`, same corner
    /// order, vertices renumbered).
    pub triangles: Vec<[u32; 3]>,
    /// For each new vertex, the original vertex it is a copy of. New vertices are numbered
    /// by original vertex, then counter-clockwise by wedge.
    pub to_original: Vec<VertexId>,
    /// Connectivity of the sliced surface.
    pub mesh: HalfEdgeMesh,
    /// For each edge of the sliced surface, the original edge it is (a side of).
    pub edge_to_original: Vec<EdgeId>,
    /// For each edge actually cut (sorted by original edge id): its two interior
    /// half-edges `[h, twin(h)]` in the original numbering. In the sliced surface both are
    /// boundary half-edges' twins, one on each side of the cut; a deck/Fuchsian
    /// transformation maps one side onto the other.
    pub cut_sides: Vec<[HalfedgeId; 2]>,
    /// Topology of the result (components, χ, boundary loops) and any notes.
    pub report: Report,
}

impl Sliced {
    /// Per-vertex data of the original surface pulled back to the sliced one
    /// (`out[i] = data[to_original[i]]`). Fails when `data` is shorter than the original
    /// vertex count used.
    pub fn pull_back<T: Clone>(&self, data: &[T]) -> Result<Vec<T>, TopologyError> {
        self.to_original
            .iter()
            .map(|v| {
                data.get(v.idx()).cloned().ok_or(TopologyError::Mismatch(format!(
                    "per-vertex array has {} entries but vertex {v} is referenced",
                    data.len()
                )))
            })
            .collect()
    }

    /// Per-edge data of the original surface (e.g. edge lengths) pulled back to the edges
    /// of the sliced one.
    pub fn pull_back_edges<T: Clone>(&self, data: &[T]) -> Result<Vec<T>, TopologyError> {
        self.edge_to_original
            .iter()
            .map(|e| {
                data.get(e.idx()).cloned().ok_or(TopologyError::Mismatch(format!(
                    "per-edge array has {} entries but edge {e} is referenced",
                    data.len()
                )))
            })
            .collect()
    }

    /// The sliced surface as a [`Mesh`] with the original positions copied to each vertex
    /// copy.
    pub fn to_mesh(&self, positions: &[[f64; 3]]) -> Result<Mesh, TopologyError> {
        Ok(Mesh::new(slice_positions(self, positions)?, self.triangles.clone())?)
    }
}

/// Positions of the sliced surface's vertices (each copy at its original's position).
pub fn slice_positions(sliced: &Sliced, positions: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, TopologyError> {
    sliced.pull_back(positions)
}

/// Cut the surface open along `cut_edges` (any order, duplicates and boundary edges
/// ignored): every cut interior edge becomes two boundary edges, and every vertex splits
/// into one copy per *wedge* — a maximal fan of consecutive faces around it not separated
/// by a cut edge or the boundary. An interior vertex with `k ≥ 1` incident cut edges gets
/// `k` copies (1 if `k = 0`); a boundary vertex gets `k + 1`. Junctions of several cut
/// paths and boundary vertices are handled by the same rule.
///
/// A cut edge whose two ends are interior vertices with no other cut edge cannot open
/// (no vertex splits) and stays glued; it is then absent from [`Sliced::cut_sides`] and
/// noted in the report.
pub fn slice(mesh: &HalfEdgeMesh, cut_edges: &[EdgeId]) -> Result<Sliced, TopologyError> {
    let ne = mesh.n_edges();
    let mut cut = vec![false; ne];
    for &e in cut_edges {
        if e.idx() >= ne {
            return Err(TopologyError::InvalidEdge { edge: e.idx(), n_edges: ne });
        }
        if !mesh.is_boundary_edge(e) {
            cut[e.idx()] = true;
        }
    }
    let nv = mesh.n_vertices();
    // corner (interior half-edge) -> new vertex id
    let mut corner = vec![u32::MAX; mesh.n_interior_halfedges()];
    let mut to_original: Vec<VertexId> = Vec::with_capacity(nv);
    let mut fan: Vec<HalfedgeId> = Vec::new();
    for v in 0..nv {
        let vid = VertexId::from_idx(v);
        fan.clear();
        fan.extend(mesh.outgoing(vid));
        if fan.is_empty() {
            continue;
        }
        let n = fan.len();
        // the edge crossed when stepping from fan[i-1] to fan[i] is edge(fan[i])
        let start = if mesh.is_boundary_vertex(vid) {
            0
        } else {
            (0..n).find(|&i| cut[mesh.edge(fan[i]).idx()]).unwrap_or(0)
        };
        let mut id = to_original.len() as u32;
        to_original.push(vid);
        for s in 0..n {
            let i = (start + s) % n;
            if s > 0 && cut[mesh.edge(fan[i]).idx()] {
                id = to_original.len() as u32;
                to_original.push(vid);
            }
            corner[fan[i].idx()] = id;
        }
    }
    if corner.contains(&u32::MAX) {
        return Err(TopologyError::Mismatch("a face corner was not reached by its vertex fan".into()));
    }
    let triangles: Vec<[u32; 3]> =
        (0..mesh.n_faces()).map(|f| [corner[3 * f], corner[3 * f + 1], corner[3 * f + 2]]).collect();
    let new_mesh = HalfEdgeMesh::from_triangles(to_original.len(), &triangles)?;
    let edge_to_original: Vec<EdgeId> =
        (0..new_mesh.n_edges()).map(|e| mesh.edge(new_mesh.edge_halfedge(EdgeId::from_idx(e)))).collect();
    let mut cut_sides = Vec::new();
    let mut glued = 0usize;
    for (e, &c) in cut.iter().enumerate() {
        if !c {
            continue;
        }
        let h = mesh.edge_halfedge(EdgeId::from_idx(e));
        let t = mesh.twin(h);
        if new_mesh.is_boundary_halfedge(new_mesh.twin(h)) && new_mesh.is_boundary_halfedge(new_mesh.twin(t)) {
            cut_sides.push([h, t]);
        } else {
            glued += 1;
        }
    }
    let mut report = Report::new("slice");
    report.note(format!(
        "{} cut edges opened, {} vertices -> {}, {} components, chi {}, {} boundary loops",
        cut_sides.len(),
        nv,
        to_original.len(),
        new_mesh.n_components(),
        new_mesh.euler_characteristic(),
        new_mesh.boundary_loops().len()
    ));
    if glued > 0 {
        report.note(format!("{glued} cut edges stayed glued (isolated slits between interior vertices)"));
    }
    Ok(Sliced { triangles, to_original, mesh: new_mesh, edge_to_original, cut_sides, report })
}

/// Slice along the edges of the given loops (e.g. [`Generators::genus_cycles`] or
/// `genus_loops`); see [`slice()`].
pub fn slice_along_loops(mesh: &HalfEdgeMesh, loops: &[Vec<HalfedgeId>]) -> Result<Sliced, TopologyError> {
    let mut edges = Vec::new();
    for lp in loops {
        check_ids(mesh, lp)?;
        edges.extend(lp.iter().map(|&h| mesh.edge(h)));
    }
    edges.sort_unstable();
    edges.dedup();
    slice(mesh, &edges)
}

/// The cut graph of §3.1 (Eq. 3.1): the interior edges to slice along so that the
/// surface becomes one topological disk, sorted by id.
///
/// Construction: a spanning tree `D` of the dual graph (faces, joined across interior
/// edges) is grown by Kruskal taking first the edges in neither the primal tree nor a
/// generator loop, then the remaining tree edges not on a loop (deepest first), then loop
/// edges; the cut graph is every interior edge not crossed by `D`, pruned of dangling
/// edges (a vertex with one cut edge that is neither on the boundary nor, for genus ≥ 1,
/// the root). Slicing along the complement of a dual spanning tree always gives a disk
/// (a tree of triangles), and pruning keeps it a disk.
///
/// * Closed surfaces of genus ≥ 1: exactly the union of the edges of the `2g` genus loops
///   (stems to the root included), so each generator and its inverse lie on the boundary
///   of the fundamental domain.
/// * Genus 0 with several boundary loops: the comb [`Generators::boundary_cuts`] (every loop
///   joined to the longest by its shortest interior path,
///   [`super::tree_cotree::boundary_comb`]), not paths through the root: the root stays
///   inside the domain, which is then compact around it (when no comb exists, as below).
/// * Surfaces with boundary: the genus loops plus tree paths joining every boundary loop to
///   the rest. If a genus loop cannot be cut without disconnecting the domain (it touches
///   a boundary loop at two separate places), some of its edges stay uncut; the count is
///   noted in the returned report.
/// * A closed genus-0 surface has an empty cut graph (it is its own universal cover); a
///   disk likewise.
pub fn cut_graph(mesh: &HalfEdgeMesh, gens: &Generators) -> Result<Vec<EdgeId>, TopologyError> {
    cut_graph_with_report(mesh, gens).map(|(c, _)| c)
}

/// [`cut_graph`] with a report: the number of genus-loop edges left uncut (0 on closed
/// surfaces) and the cut size.
pub fn cut_graph_with_report(mesh: &HalfEdgeMesh, gens: &Generators) -> Result<(Vec<EdgeId>, Report), TopologyError> {
    let nv = mesh.n_vertices();
    let ne = mesh.n_edges();
    if gens.tree.parent.len() != nv || gens.tree.dist.len() != nv || gens.root.idx() >= nv {
        return Err(TopologyError::Mismatch(format!(
            "generators have a tree over {} vertices, the mesh has {nv}",
            gens.tree.parent.len()
        )));
    }
    let mut on_loop = vec![false; ne];
    for lp in &gens.genus_loops {
        check_ids(mesh, lp)?;
        for &h in lp {
            on_loop[mesh.edge(h).idx()] = true;
        }
    }
    for h in gens.tree.parent.iter().flatten() {
        check_ids(mesh, &[*h])?;
    }
    // genus 0 with several boundary loops: the comb of shortest interior paths to the base
    // loop (see `tree_cotree::boundary_comb`), so the domain is compact around its root
    if gens.genus_loops.is_empty() && !gens.boundary_cuts.is_empty() {
        let mut cutset = Vec::new();
        for p in &gens.boundary_cuts {
            check_ids(mesh, p)?;
            cutset.extend(p.iter().map(|&h| mesh.edge(h)).filter(|&e| !mesh.is_boundary_edge(e)));
        }
        cutset.sort_unstable();
        cutset.dedup();
        let mut report = Report::new("cut_graph");
        report.note(format!(
            "{} interior edges in the cut graph: the comb of {} paths to boundary loop {}",
            cutset.len(),
            gens.boundary_cuts.len(),
            gens.comb_base.map(|b| b.to_string()).unwrap_or_else(|| "?".into())
        ));
        return Ok((cutset, report));
    }
    let in_tree = gens.tree.edge_mask(mesh);
    // class 0: neither tree nor loop; 1: tree, not loop (deepest first); 2: loop
    let depth = |e: usize| -> f64 {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        let (da, db) = (gens.tree.dist[a.idx()], gens.tree.dist[b.idx()]);
        let d = da.max(db);
        if d.is_finite() {
            d
        } else {
            0.0
        }
    };
    let mut order: Vec<(u8, f64, u32)> = (0..ne)
        .filter(|&e| !mesh.is_boundary_edge(EdgeId::from_idx(e)))
        .map(|e| {
            let class = if on_loop[e] {
                2
            } else if in_tree[e] {
                1
            } else {
                0
            };
            (class, if class == 1 { -depth(e) } else { 0.0 }, e as u32)
        })
        .collect();
    order.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)).then(x.2.cmp(&y.2)));
    let nf = mesh.n_faces();
    let mut parent: Vec<u32> = (0..nf as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            let g = p[p[x as usize] as usize];
            p[x as usize] = g;
            x = g;
        }
        x
    }
    // K starts as every edge; the dual tree removes the edges it crosses
    let mut in_k = vec![true; ne];
    for &(_, _, e) in &order {
        let h = mesh.edge_halfedge(EdgeId(e));
        let (fa, fb) = match (mesh.face(h), mesh.face(mesh.twin(h))) {
            (Some(a), Some(b)) => (a.0, b.0),
            _ => continue,
        };
        let (ra, rb) = (find(&mut parent, fa), find(&mut parent, fb));
        if ra != rb {
            parent[ra as usize] = rb;
            in_k[e as usize] = false;
        }
    }
    // prune dangling edges
    let mut deg = vec![0u32; nv];
    for (e, _) in in_k.iter().enumerate().filter(|(_, &k)| k) {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        deg[a.idx()] += 1;
        deg[b.idx()] += 1;
    }
    let pinned = |v: VertexId| mesh.is_boundary_vertex(v) || (!gens.genus_loops.is_empty() && v == gens.root);
    let mut stack: Vec<VertexId> = (0..nv).map(VertexId::from_idx).filter(|&v| deg[v.idx()] == 1 && !pinned(v)).collect();
    while let Some(v) = stack.pop() {
        if deg[v.idx()] != 1 {
            continue;
        }
        // its only cut edge
        let mut only = None;
        for h in mesh.outgoing(v) {
            if in_k[mesh.edge(h).idx()] {
                only = Some(h);
                break;
            }
        }
        let Some(h) = only else { continue };
        let e = mesh.edge(h).idx();
        in_k[e] = false;
        deg[v.idx()] -= 1;
        let w = mesh.head(h);
        deg[w.idx()] -= 1;
        if deg[w.idx()] == 1 && !pinned(w) {
            stack.push(w);
        }
    }
    let cutset: Vec<EdgeId> = (0..ne)
        .filter(|&e| in_k[e] && !mesh.is_boundary_edge(EdgeId::from_idx(e)))
        .map(EdgeId::from_idx)
        .collect();
    let uncut = (0..ne).filter(|&e| on_loop[e] && !in_k[e]).count();
    let mut report = Report::new("cut_graph");
    report.note(format!("{} interior edges in the cut graph", cutset.len()));
    if uncut > 0 {
        report.note(format!("{uncut} genus-loop edges left uncut to keep the domain connected"));
    }
    Ok((cutset, report))
}

/// The cut graph without its dangling chains: repeatedly removes every interior cut edge with
/// an endpoint that has no other cut edge and is not on the boundary. [`cut_graph`] keeps the
/// stem from the tree root to the genus loops (so the generators, based at the root, lie on
/// the domain's boundary, as the deck group needs); sliced, that stem is a slit whose two
/// sides coincide in any layout, so the boundary of a *flattening* overlaps itself there.
/// Maps that only need a disk (the flat torus) cut along this pruned graph instead; slicing
/// the complement of a dual spanning tree minus dangling edges is still a disk.
pub fn prune_dangling(mesh: &HalfEdgeMesh, cut: &[EdgeId]) -> Vec<EdgeId> {
    let nv = mesh.n_vertices();
    let mut in_k = vec![false; mesh.n_edges()];
    let mut deg = vec![0u32; nv];
    for &e in cut {
        if e.idx() < in_k.len() && !in_k[e.idx()] {
            in_k[e.idx()] = true;
            let [a, b] = mesh.edge_vertices(e);
            deg[a.idx()] += 1;
            deg[b.idx()] += 1;
        }
    }
    let mut stack: Vec<VertexId> =
        (0..nv).map(VertexId::from_idx).filter(|&v| deg[v.idx()] == 1 && !mesh.is_boundary_vertex(v)).collect();
    while let Some(v) = stack.pop() {
        if deg[v.idx()] != 1 {
            continue;
        }
        let Some(h) = mesh.outgoing(v).find(|&h| in_k[mesh.edge(h).idx()]) else { continue };
        in_k[mesh.edge(h).idx()] = false;
        deg[v.idx()] -= 1;
        let w = mesh.head(h);
        deg[w.idx()] -= 1;
        if deg[w.idx()] == 1 && !mesh.is_boundary_vertex(w) {
            stack.push(w);
        }
    }
    let mut out: Vec<EdgeId> = (0..in_k.len()).filter(|&e| in_k[e]).map(EdgeId::from_idx).collect();
    out.sort();
    out
}

/// Fundamental domain: [`generators`] (tree–cotree) → [`cut_graph`] → [`slice()`]. The
/// result is one topological disk (χ = 1, one boundary loop, one component), checked in
/// its report; otherwise [`TopologyError::NotADisk`]. A closed genus-0 surface is
/// returned uncut (χ = 2): it is simply connected and is its own universal cover.
pub fn fundamental_domain(mesh: &HalfEdgeMesh, lengths: &[f64]) -> Result<Sliced, TopologyError> {
    let gens = generators(mesh, lengths, None)?;
    fundamental_domain_from(mesh, &gens)
}

/// [`fundamental_domain`] for generators computed already (any root): [`cut_graph`] →
/// [`slice()`], with the disk checks (χ = 1, one boundary loop, one component; χ = 2 for a
/// closed genus-0 surface) in the returned [`Sliced::report`], which also carries the
/// generators' and the cut's notes and checks.
pub fn fundamental_domain_from(mesh: &HalfEdgeMesh, gens: &Generators) -> Result<Sliced, TopologyError> {
    let (cut, cut_report) = cut_graph_with_report(mesh, gens)?;
    let mut sliced = slice(mesh, &cut)?;
    let m = &sliced.mesh;
    let (chi, nb, nc) = (m.euler_characteristic(), m.boundary_loops().len(), m.n_components());
    let sphere = mesh.boundary_loops().is_empty() && gens.genus_loops.is_empty();
    let mut report = Report::new("fundamental_domain");
    report.notes.extend(gens.report.notes.iter().cloned());
    report.notes.extend(cut_report.notes);
    report.notes.append(&mut sliced.report.notes);
    report.checks.extend(gens.report.checks.iter().cloned());
    let (want_chi, want_b) = if sphere { (2, 0) } else { (1, 1) };
    // the disk (or, uncut, sphere) topology re-derived by the independent checker
    if sphere {
        let zeros = vec![[0.0f64; 3]; m.n_vertices()];
        let sm = verify::mesh::mesh_summary(&zeros, &sliced.triangles);
        report.push_check(
            Check::at_most(
                "fundamental_domain_is_sphere",
                ((sm.euler_characteristic - 2).abs() + sm.n_components as i64 - 1 + sm.n_boundary_edges as i64).unsigned_abs() as f64,
                0.0,
                format!("chi {}, {} components, {} boundary edges (sphere: 2, 1, 0)", sm.euler_characteristic, sm.n_components, sm.n_boundary_edges),
            )
            .because("topology is exact: a closed genus-0 surface is its own fundamental domain (chi 2, connected, no boundary)"),
        );
    } else {
        report.push_check(verify::periods::disk_check(&sliced.triangles, 0.0).because(
            "topology is exact: slicing along a cut graph gives a disk (chi 1, one boundary loop, one component) or the cut is wrong",
        ));
    }
    if nc != 1 || chi != want_chi || nb != want_b {
        return Err(TopologyError::NotADisk { chi, boundaries: nb, components: nc });
    }
    sliced.report = report;
    Ok(sliced)
}

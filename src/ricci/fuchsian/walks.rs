//! Walks across the cut (module doc of [`super`]): the branches of the cut graph (one side
//! pairing each), the crossings of a rotation around a vertex and of an edge loop pushed off
//! to its left, and the deck transformation of a loop as the product of the pairings it
//! crosses ([`loop_deck_transformation`], in f64 and in 256-bit).
use super::hp::{hp_identity, hp_mul, hp_inverse, hp_round, HpMatrix};
use super::{rigid, rigid_parts, su11_projection, DeckGroup, Geometry, Layout, Mobius};
use crate::{EdgeId, HalfEdgeMesh, HalfedgeId, VertexId};

/// Branch structure of the opened cut edges.
pub(super) struct Branches {
    pub(super) paths: Vec<Vec<HalfedgeId>>,
    /// Per original edge: (branch, path half-edge) when opened.
    pub(super) of_edge: Vec<Option<(u32, HalfedgeId)>>,
}

pub(super) fn branches(mesh: &HalfEdgeMesh, opened: &[bool]) -> Branches {
    let nv = mesh.n_vertices();
    let mut deg = vec![0u32; nv];
    for (e, _) in opened.iter().enumerate().filter(|(_, &o)| o) {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        deg[a.idx()] += 1;
        deg[b.idx()] += 1;
    }
    let mut of_edge: Vec<Option<(u32, HalfedgeId)>> = vec![None; opened.len()];
    let mut paths = Vec::new();
    let other_cut = |v: VertexId, not: EdgeId, of_edge: &Vec<Option<(u32, HalfedgeId)>>| -> Option<HalfedgeId> {
        mesh.outgoing(v).find(|&o| {
            let e = mesh.edge(o);
            e != not && opened[e.idx()] && of_edge[e.idx()].is_none()
        })
    };
    for e in 0..opened.len() {
        if !opened[e] || of_edge[e].is_some() {
            continue;
        }
        let b = paths.len() as u32;
        let h0 = mesh.edge_halfedge(EdgeId::from_idx(e));
        of_edge[e] = Some((b, h0));
        let mut fwd = vec![h0];
        // forward
        loop {
            let last = *fwd.last().unwrap_or(&h0);
            let v = mesh.head(last);
            if deg[v.idx()] != 2 {
                break;
            }
            let Some(o) = other_cut(v, mesh.edge(last), &of_edge) else { break };
            of_edge[mesh.edge(o).idx()] = Some((b, o));
            fwd.push(o);
        }
        // backward
        let mut bwd: Vec<HalfedgeId> = Vec::new();
        loop {
            let first = *bwd.last().unwrap_or(&h0);
            let v = mesh.tail(first);
            if deg[v.idx()] != 2 {
                break;
            }
            let Some(o) = other_cut(v, mesh.edge(first), &of_edge) else { break };
            let h = mesh.twin(o);
            of_edge[mesh.edge(h).idx()] = Some((b, h));
            bwd.push(h);
        }
        bwd.reverse();
        bwd.extend(fwd);
        paths.push(bwd);
    }
    Branches { paths, of_edge }
}

/// Rotate around `tail(start)` from the face of `start` to the face of `target` (both
/// outgoing from the same vertex), calling `cross(x)` for every half-edge `x` crossed from
/// `face(x)` to `face(twin(x))`. Both ways round differ by a full turn around the vertex,
/// which is trivial in `π₁` (the vertex is flat); the way crossing fewer edges for which
/// `counts(x)` holds (cut edges) is taken, clockwise on ties, and the only open way when a
/// boundary blocks the other. Returns false when `target` cannot be reached.
pub(super) fn rotate_to(
    mesh: &HalfEdgeMesh,
    start: HalfedgeId,
    target: HalfedgeId,
    counts: &dyn Fn(HalfedgeId) -> bool,
    cross: &mut impl FnMut(HalfedgeId),
) -> bool {
    // clockwise: o -> next(twin(o)), crossing edge(o) from face(o)
    let cw = rotation_crossings(mesh, start, target, |o| (o, mesh.twin(o), mesh.next(mesh.twin(o))));
    // counter-clockwise: o -> twin(prev(o)), crossing edge(prev(o)) from face(o)
    let ccw = rotation_crossings(mesh, start, target, |o| (mesh.prev(o), mesh.twin(mesh.prev(o)), mesh.twin(mesh.prev(o))));
    let n = |v: &Vec<HalfedgeId>| v.iter().filter(|&&x| counts(x)).count();
    let way = match (cw, ccw) {
        (Some(a), Some(b)) => {
            if n(&b) < n(&a) {
                b
            } else {
                a
            }
        }
        (Some(a), None) => a,
        (None, Some(b)) => b,
        (None, None) => return false,
    };
    for x in way {
        cross(x);
    }
    true
}

/// The half-edges crossed rotating from `start` to `target` around their common tail, one
/// `step(o) = (crossed, twin of crossed, next o)` at a time; `None` when a boundary blocks the
/// way or `target` is not reached within one turn.
pub(super) fn rotation_crossings(
    mesh: &HalfEdgeMesh,
    start: HalfedgeId,
    target: HalfedgeId,
    step: impl Fn(HalfedgeId) -> (HalfedgeId, HalfedgeId, HalfedgeId),
) -> Option<Vec<HalfedgeId>> {
    let mut way = Vec::new();
    let mut o = start;
    for _ in 0..=mesh.n_halfedges() + 1 {
        if o == target {
            return Some(way);
        }
        let (crossed, t, next) = step(o);
        if mesh.is_boundary_halfedge(t) {
            return None;
        }
        way.push(crossed);
        o = next;
    }
    None
}

/// The deck transformation of the closed loop `lp` (original half-edges, consecutive head to
/// tail, starting and ending at `tail(base)`) with respect to the side pairings: the product
/// of the pairings crossed by the loop pushed to its left, from the face of `base` (an
/// outgoing half-edge at the loop's base vertex) back to it. `pairing(x)` returns the factor
/// for crossing half-edge `x` from `face(x)` to `face(twin(x))` (the identity for an uncut
/// edge). `None` when the loop is not closed at `tail(base)` or the rotation is blocked.
pub(super) fn loop_transformation(
    mesh: &HalfEdgeMesh,
    base: HalfedgeId,
    lp: &[HalfedgeId],
    pairing: &dyn Fn(HalfedgeId) -> Option<Mobius>,
) -> Option<Mobius> {
    let counts = |x: HalfedgeId| pairing(x).is_some();
    let mut d = Mobius::IDENTITY;
    for x in loop_crossings(mesh, base, lp, &counts)? {
        if let Some(m) = pairing(x) {
            d = d.compose(&m);
        }
    }
    Some(d)
}

/// The half-edges crossed (from `face(x)` to `face(twin(x))`) by the loop `lp` pushed to its
/// left, from the face of `base` back to it (see [`loop_transformation`]); `counts(x)` marks
/// the cut edges (the rotations around a vertex take the way crossing fewer of them).
pub(super) fn loop_crossings(
    mesh: &HalfEdgeMesh,
    base: HalfedgeId,
    lp: &[HalfedgeId],
    counts: &dyn Fn(HalfedgeId) -> bool,
) -> Option<Vec<HalfedgeId>> {
    let first = *lp.first()?;
    let last = *lp.last()?;
    if mesh.tail(first) != mesh.tail(base) || mesh.head(last) != mesh.tail(base) {
        return None;
    }
    let mut out = Vec::new();
    let mut cross = |x: HalfedgeId| {
        if counts(x) {
            out.push(x);
        }
    };
    if !rotate_to(mesh, base, first, counts, &mut cross) {
        return None;
    }
    for w in lp.windows(2) {
        if mesh.head(w[0]) != mesh.tail(w[1]) {
            return None;
        }
        if !rotate_to(mesh, mesh.next(w[0]), w[1], counts, &mut cross) {
            return None;
        }
    }
    if !rotate_to(mesh, mesh.next(last), base, counts, &mut cross) {
        return None;
    }
    Some(out)
}

/// The deck transformation of any closed edge loop of the original mesh based at the tree
/// root (`tail(lp[0]) = head(lp.last()) = layout.generators.root`), as a product of the side
/// pairings of `group` (see the module doc). `None` when the loop is not closed at the root.
pub fn loop_deck_transformation(layout: &Layout, group: &DeckGroup, lp: &[HalfedgeId]) -> Option<Mobius> {
    let mesh = &layout.mesh;
    let mut opened = vec![false; mesh.n_edges()];
    let mut of_edge: Vec<Option<(usize, HalfedgeId)>> = vec![None; mesh.n_edges()];
    for (b, p) in group.pairings.iter().enumerate() {
        for &h in &p.path {
            let e = mesh.edge(h).idx();
            opened[e] = true;
            of_edge[e] = Some((b, h));
        }
    }
    let pairing = |x: HalfedgeId| -> Option<Mobius> {
        let (b, p) = (*of_edge.get(mesh.edge(x).idx())?)?;
        let m = group.pairings.get(b)?.map;
        Some(if x == p { m.inverse() } else { m })
    };
    let root = layout.generators.root;
    if root.idx() >= mesh.n_vertices() || lp.iter().any(|h| h.idx() >= mesh.n_halfedges()) {
        return None;
    }
    let d = loop_transformation(mesh, mesh.vertex_halfedge(root), lp, &pairing)?;
    match layout.geometry {
        Geometry::Hyperbolic => su11_projection(&d),
        _ => {
            let (rot, t) = rigid_parts(&d);
            rigid(rot, t)
        }
    }
}

/// Per mesh edge: the side pairing of `group` whose cut path contains it, with that path's
/// half-edge (`None` off the cut).
pub(super) fn pairing_of_edges(mesh: &HalfEdgeMesh, group: &DeckGroup) -> Vec<Option<(usize, HalfedgeId)>> {
    let mut of_edge: Vec<Option<(usize, HalfedgeId)>> = vec![None; mesh.n_edges()];
    for (b, p) in group.pairings.iter().enumerate() {
        for &h in &p.path {
            of_edge[mesh.edge(h).idx()] = Some((b, h));
        }
    }
    of_edge
}

/// [`loop_deck_transformation_from`] with the product of the pairings in [`HP_BITS`]-bit
/// arithmetic ([`DeckGroup::pairings_hp`]; falls back to the f64 one without them), rounded
/// once.
pub fn loop_deck_transformation_from_hp(layout: &Layout, group: &DeckGroup, base: HalfedgeId, lp: &[HalfedgeId]) -> Option<Mobius> {
    if group.pairings_hp.len() != group.pairings.len() || group.pairings.is_empty() {
        return loop_deck_transformation_from(layout, group, base, lp);
    }
    if base.idx() >= layout.mesh.n_halfedges() || layout.mesh.face(base).is_none() {
        return None;
    }
    hp_round(&loop_deck_transformation_hp(layout, group, base, lp)?).and_then(|m| su11_projection(&m))
}

/// [`loop_deck_transformation_from_hp`] not rounded: the product of the high-precision
/// pairings ([`DeckGroup::pairings_hp`], required) crossed by the loop. A deck element read in
/// the domain coordinates of a face far from the root has large entries (`~e^{d}` at distance
/// `d`), so rounding it to f64 loses `ε·e^{2d}` once it is conjugated back near that face.
pub fn loop_deck_transformation_hp(layout: &Layout, group: &DeckGroup, base: HalfedgeId, lp: &[HalfedgeId]) -> Option<HpMatrix> {
    if group.pairings_hp.len() != group.pairings.len() || group.pairings.is_empty() {
        return None;
    }
    let mesh = &layout.mesh;
    if base.idx() >= mesh.n_halfedges() || lp.iter().any(|h| h.idx() >= mesh.n_halfedges()) {
        return None;
    }
    let of_edge = pairing_of_edges(mesh, group);
    let is_cut = |x: HalfedgeId| of_edge.get(mesh.edge(x).idx()).is_some_and(|o| o.is_some());
    let mut d = hp_identity();
    for x in loop_crossings(mesh, base, lp, &is_cut)? {
        let (b, p) = (*of_edge.get(mesh.edge(x).idx())?)?;
        let m = group.pairings_hp.get(b)?;
        d = hp_mul(&d, &if x == p { hp_inverse(m) } else { m.clone() });
    }
    Some(d)
}

/// The deck transformation of a closed edge loop `lp` based at `tail(base)` (any vertex),
/// read in the domain coordinates of `face(base)`: the product of the side pairings of
/// `group` crossed by the loop pushed to its left from `face(base)` back to it. It maps that
/// face's domain copy onto the copy reached after one turn (a translation along the loop's
/// direction for a geodesic loop). `None` when the loop is not closed at `tail(base)`, the
/// rotation is blocked, or `face(base)` is a boundary half-edge's.
pub fn loop_deck_transformation_from(layout: &Layout, group: &DeckGroup, base: HalfedgeId, lp: &[HalfedgeId]) -> Option<Mobius> {
    let mesh = &layout.mesh;
    if base.idx() >= mesh.n_halfedges() || mesh.face(base).is_none() || lp.iter().any(|h| h.idx() >= mesh.n_halfedges()) {
        return None;
    }
    let of_edge = pairing_of_edges(mesh, group);
    let pairing = |x: HalfedgeId| -> Option<Mobius> {
        let (b, p) = (*of_edge.get(mesh.edge(x).idx())?)?;
        let m = group.pairings.get(b)?.map;
        Some(if x == p { m.inverse() } else { m })
    };
    let d = loop_transformation(mesh, base, lp, &pairing)?;
    match layout.geometry {
        Geometry::Hyperbolic => su11_projection(&d),
        _ => {
            let (rot, t) = rigid_parts(&d);
            rigid(rot, t)
        }
    }
}

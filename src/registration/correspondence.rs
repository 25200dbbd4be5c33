//! The correspondence of homotopy classes between two closed hyperbolic surfaces (issue 12
//! item 1, dissertation §4.4.3): an initial vertex correspondence, the target's universal
//! cover as deck elements of the fundamental domain's vertex copies, and the transfer of
//! every source edge to a target path with its holonomy.
//!
//! **Initial correspondence** ([`initial_correspondence`]). Both meshes are normalised by
//! their vertex centroid, their RMS radius and their principal axes (the eigenvectors of the
//! 3×3 covariance, largest first); of the four proper sign choices of the axes (`det = +1`,
//! so orientation is kept) the one with the smallest ICP-style residual — the RMS distance of
//! every source vertex to its nearest target vertex — is kept, then every source vertex is
//! sent to its nearest target vertex (a uniform grid; ties to the lower index). This is the
//! documented choice for surfaces in similar poses (rotation, translation, uniform scale,
//! different triangulations); user-given paired loops are the way to fix a class it gets
//! wrong.
//!
//! **The target cover** ([`TargetCover`]). The target's fundamental domain
//! ([`crate::ricci::layout::Layout`]) has several copies of some vertices (on the cut graph).
//! The first copy of each vertex is its *representative*; every copy `s` is the image of the
//! representative under a deck element `D_s` (`pos(s) = D_s(pos(rep))`), found by a
//! breadth-first search over the side pairings: crossing a cut half-edge `h` from face `f`
//! into `g`, the copies of the shared corners satisfy `pos(a_f) = P(h)(pos(a_g))`, so
//! `D_{a_f} = P(h)·D_{a_g}` (the convention of [`super::geodesics::Charts::cross`]). A target
//! half-edge `u → u'` in face `F` (copies `s_u`, `s_u'`) then lifts from `rep(u)` to
//! `H(h)·rep(u')` with `H(h) = D_{s_u}⁻¹ D_{s_u'}` (independent of the face chosen), and a
//! target path `h_1 ⋯ h_k` ends at `H(h_1)⋯H(h_k)·rep(u_k)`.
//!
//! **Transfer** ([`transfer_edges`]). Every source edge `(v, w)` becomes the shortest target
//! path (breadth first, deterministic) from `φ(v)` to `φ(w)`; its holonomy `K_vw` is the
//! product of the `H` along it. The map `v ↦ φ(v)` on the 1-skeleta induces the isomorphism
//! `ρ: Γ_src → Γ_tgt` in the gauge where the lift of `v` is placed at `rep(φ(v))`: the
//! equivariant harmonic map's edge term is `d(f(v), K_vw·f(w))`. It extends over the source's
//! 2-cells — i.e. `ρ` is a homomorphism of the surface groups — iff every source face's
//! product `K_01 K_12 K_20` is the identity ([`face_relations`]), which the pipeline checks
//! (the deck group is discrete, so a product is either the identity up to rounding or a
//! non-trivial element far from it).
use crate::hyperbolic::{Mobius, C64};
use crate::registration::geodesics::Charts;
use crate::{HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::VecDeque;

/// Nearest-point correspondence after normalisation (see the module doc).
#[derive(Debug, Clone)]
pub struct InitialCorrespondence {
    /// Per source vertex the target vertex it is sent to.
    pub target_vertex: Vec<u32>,
    /// The RMS nearest-point residual of the kept sign choice (normalised units: RMS radius 1).
    pub residual: f64,
    /// The residuals of the four sign choices (in the order tried).
    pub residuals: [f64; 4],
    /// Which sign choice was kept (index into `residuals`).
    pub choice: usize,
}

fn normalise(p: &[[f64; 3]]) -> Option<Vec<[f64; 3]>> {
    let n = p.len();
    if n < 4 {
        return None;
    }
    let mut c = [0.0; 3];
    for q in p {
        for k in 0..3 {
            c[k] += q[k] / n as f64;
        }
    }
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    let mut r2 = 0.0;
    for q in p {
        let d = [q[0] - c[0], q[1] - c[1], q[2] - c[2]];
        r2 += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / n as f64;
        for i in 0..3 {
            for j in 0..3 {
                cov[(i, j)] += d[i] * d[j] / n as f64;
            }
        }
    }
    let r = r2.sqrt();
    if !(r > 0.0) || !r.is_finite() {
        return None;
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let mut axes: Vec<[f64; 3]> = order
        .iter()
        .map(|&k| {
            let v = eig.eigenvectors.column(k);
            [v[0], v[1], v[2]]
        })
        .collect();
    // a right-handed frame: third axis = first × second
    let (a, b) = (axes[0], axes[1]);
    axes[2] = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    // deterministic sign of the first two axes: the third moment along them positive
    for k in 0..2 {
        let m3: f64 = p
            .iter()
            .map(|q| {
                let d = [q[0] - c[0], q[1] - c[1], q[2] - c[2]];
                (d[0] * axes[k][0] + d[1] * axes[k][1] + d[2] * axes[k][2]).powi(3)
            })
            .sum();
        if m3 < 0.0 {
            axes[k] = [-axes[k][0], -axes[k][1], -axes[k][2]];
        }
    }
    let (a, b) = (axes[0], axes[1]);
    axes[2] = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    Some(
        p.iter()
            .map(|q| {
                let d = [(q[0] - c[0]) / r, (q[1] - c[1]) / r, (q[2] - c[2]) / r];
                [0, 1, 2].map(|k| d[0] * axes[k][0] + d[1] * axes[k][1] + d[2] * axes[k][2])
            })
            .collect(),
    )
}

/// A uniform grid over points for nearest-neighbour queries.
pub struct PointGrid<'a> {
    pts: &'a [[f64; 3]],
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    start: Vec<usize>,
    items: Vec<u32>,
}

impl<'a> PointGrid<'a> {
    /// A grid with about two points per cell.
    pub fn new(pts: &'a [[f64; 3]]) -> PointGrid<'a> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in pts {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let ext = [0, 1, 2].map(|k| (hi[k] - lo[k]).max(1e-12));
        let vol = ext[0] * ext[1] * ext[2];
        let cell = (vol / (pts.len().max(1) as f64 / 2.0)).cbrt().max(1e-9 * ext.iter().fold(0.0f64, |a, &b| a.max(b)));
        let dims = [0, 1, 2].map(|k| ((ext[k] / cell).ceil() as usize).clamp(1, 512));
        let idx = |p: &[f64; 3]| -> usize {
            let c = [0, 1, 2].map(|k| (((p[k] - lo[k]) / cell) as usize).min(dims[k] - 1));
            (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        };
        let nc = dims[0] * dims[1] * dims[2];
        let mut start = vec![0usize; nc + 1];
        for p in pts {
            start[idx(p) + 1] += 1;
        }
        for i in 0..nc {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; pts.len()];
        for (i, p) in pts.iter().enumerate() {
            let c = idx(p);
            items[fill[c]] = i as u32;
            fill[c] += 1;
        }
        PointGrid { pts, lo, cell, dims, start, items }
    }

    /// The nearest point to `q` (ties to the lower index) and its distance.
    pub fn nearest(&self, q: [f64; 3]) -> (u32, f64) {
        let c = [0, 1, 2].map(|k| (((q[k] - self.lo[k]) / self.cell).floor() as i64).clamp(0, self.dims[k] as i64 - 1));
        let mut best = (u32::MAX, f64::INFINITY);
        let maxr = self.dims.iter().copied().max().unwrap_or(1) as i64;
        for r in 0..=maxr {
            // shell r
            for z in (c[2] - r)..=(c[2] + r) {
                for y in (c[1] - r)..=(c[1] + r) {
                    for x in (c[0] - r)..=(c[0] + r) {
                        let on_shell = (x - c[0]).abs() == r || (y - c[1]).abs() == r || (z - c[2]).abs() == r;
                        if !on_shell || x < 0 || y < 0 || z < 0 || x >= self.dims[0] as i64 || y >= self.dims[1] as i64 || z >= self.dims[2] as i64 {
                            continue;
                        }
                        let cell = ((z as usize) * self.dims[1] + y as usize) * self.dims[0] + x as usize;
                        for &i in &self.items[self.start[cell]..self.start[cell + 1]] {
                            let p = self.pts[i as usize];
                            let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                            if d < best.1 || (d == best.1 && i < best.0) {
                                best = (i, d);
                            }
                        }
                    }
                }
            }
            // every point outside shell r is at least r·cell away from q's cell
            if best.0 != u32::MAX && (r as f64) * self.cell >= best.1.sqrt() {
                break;
            }
        }
        (best.0, best.1.sqrt())
    }
}

/// The documented initial correspondence (module doc); `None` for degenerate inputs (fewer
/// than 4 vertices, zero radius).
pub fn initial_correspondence(src: &[[f64; 3]], tgt: &[[f64; 3]]) -> Option<InitialCorrespondence> {
    let s = normalise(src)?;
    let t = normalise(tgt)?;
    let grid = PointGrid::new(&t);
    // proper sign choices (det +1) of the axes
    let signs: [[f64; 3]; 4] = [[1.0, 1.0, 1.0], [-1.0, -1.0, 1.0], [-1.0, 1.0, -1.0], [1.0, -1.0, -1.0]];
    let flip = |p: [f64; 3], k: usize| [p[0] * signs[k][0], p[1] * signs[k][1], p[2] * signs[k][2]];
    // ICP-style residual on a deterministic subsample (every step-th vertex)
    let step = (s.len() / 2000).max(1);
    let mut residuals = [0.0; 4];
    for (k, r) in residuals.iter_mut().enumerate() {
        let mut acc = 0.0;
        let mut cnt = 0.0;
        for p in s.iter().step_by(step) {
            let (_, d) = grid.nearest(flip(*p, k));
            acc += d * d;
            cnt += 1.0;
        }
        *r = (acc / cnt).sqrt();
    }
    let mut choice = 0;
    for k in 1..4 {
        if residuals[k] < residuals[choice] {
            choice = k;
        }
    }
    let mut target_vertex = Vec::with_capacity(s.len());
    let mut acc = 0.0;
    for p in &s {
        let (i, d) = grid.nearest(flip(*p, choice));
        target_vertex.push(i);
        acc += d * d;
    }
    Some(InitialCorrespondence { target_vertex, residual: (acc / s.len() as f64).sqrt(), residuals, choice })
}

/// The target's universal cover seen from its fundamental domain (module doc).
pub struct TargetCover<'c, 'a> {
    /// The charts of the target layout (root frame).
    pub charts: &'c Charts<'a>,
    /// Per sliced vertex `s`: `D_s` with `pos(s) = D_s(pos(rep))`.
    pub copy_deck: Vec<Mobius>,
    /// Per original vertex: its representative sliced copy.
    pub rep: Vec<u32>,
    /// Largest `|pos(a_f) − P(h)(pos(a_g))|` over the cut corners (layout consistency).
    pub pairing_mismatch: f64,
}

/// Per target vertex its representative copy in the fundamental domain: its first copy in
/// the sliced mesh. `Err` names a vertex without a copy.
pub(super) fn representative_copies(charts: &Charts) -> Result<Vec<u32>, String> {
    let sl = &charts.layout.sliced;
    let mut rep = vec![u32::MAX; charts.layout.mesh.n_vertices()];
    for (s, v) in sl.to_original.iter().enumerate() {
        if rep[v.idx()] == u32::MAX {
            rep[v.idx()] = s as u32;
        }
    }
    if let Some(v) = rep.iter().position(|&r| r == u32::MAX) {
        return Err(format!("target vertex {v} has no copy in the fundamental domain"));
    }
    Ok(rep)
}

impl<'c, 'a> TargetCover<'c, 'a> {
    /// Build the cover data; `Err` names a vertex copy the side pairings do not reach.
    pub fn new(charts: &'c Charts<'a>) -> Result<TargetCover<'c, 'a>, String> {
        let layout = charts.layout;
        let mesh = &layout.mesh;
        let sl = &layout.sliced;
        let ns = sl.to_original.len();
        let rep = representative_copies(charts)?;
        // adjacency: (neighbour copy, map) with D_self = map · D_neighbour
        let mut adj: Vec<Vec<(u32, Mobius)>> = vec![Vec::new(); ns];
        let mut mismatch: f64 = 0.0;
        let pos = |s: u32| -> C64 {
            let z = layout.coords[s as usize];
            C64::new(z[0], z[1])
        };
        for f in 0..mesh.n_faces() {
            for k in 0..3 {
                let h = mesh.face_halfedge(crate::FaceId(f as u32), k);
                let Some(p) = charts.pairing(h) else { continue };
                let t = mesh.twin(h);
                let Some(g) = mesh.face(t) else { continue };
                let kt = (0..3).find(|&j| mesh.face_halfedge(g, j) == t).ok_or_else(|| format!("half-edge {} not in its face", t.idx()))?;
                let tf = sl.triangles[f];
                let tg = sl.triangles[g.idx()];
                let pairs = [(tf[k], tg[(kt + 1) % 3]), (tf[(k + 1) % 3], tg[kt])];
                for (a, a2) in pairs {
                    mismatch = mismatch.max((pos(a) - p.apply_c64(pos(a2))).abs());
                    adj[a as usize].push((a2, p));
                    adj[a2 as usize].push((a, p.inverse()));
                }
            }
        }
        let mut deck: Vec<Option<Mobius>> = vec![None; ns];
        let mut q = VecDeque::new();
        for &r in &rep {
            deck[r as usize] = Some(Mobius::IDENTITY);
            q.push_back(r);
        }
        while let Some(s) = q.pop_front() {
            let ds = deck[s as usize].unwrap_or(Mobius::IDENTITY);
            for &(t, m) in &adj[s as usize] {
                // D_s = m · D_t  ⇒  D_t = m⁻¹ · D_s
                if deck[t as usize].is_none() {
                    deck[t as usize] = Some(m.inverse().compose(&ds));
                    q.push_back(t);
                }
            }
        }
        let mut copy_deck = Vec::with_capacity(ns);
        for (s, d) in deck.into_iter().enumerate() {
            copy_deck.push(d.ok_or_else(|| format!("copy {s} of target vertex {} is not reached through the side pairings", sl.to_original[s].idx()))?);
        }
        Ok(TargetCover { charts, copy_deck, rep, pairing_mismatch: mismatch })
    }

    /// Position of the representative copy of target vertex `u` (root frame).
    pub fn rep_position(&self, u: u32) -> C64 {
        let z = self.charts.layout.coords[self.rep[u as usize] as usize];
        C64::new(z[0], z[1])
    }

    /// `H(h) = D_{s_tail}⁻¹ D_{s_head}` of the interior target half-edge `h` (module doc).
    pub fn halfedge_holonomy(&self, h: HalfedgeId) -> Mobius {
        let mesh = &self.charts.layout.mesh;
        let (h, flip) = match mesh.face(h) {
            Some(_) => (h, false),
            None => (mesh.twin(h), true),
        };
        let f = match mesh.face(h) {
            Some(f) => f,
            None => return Mobius::IDENTITY,
        };
        let k = (0..3).find(|&j| mesh.face_halfedge(f, j) == h).unwrap_or(0);
        let tri = self.charts.layout.sliced.triangles[f.idx()];
        let (a, b) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
        let m = self.copy_deck[a].inverse().compose(&self.copy_deck[b]);
        if flip {
            m.inverse()
        } else {
            m
        }
    }
}

/// Breadth-first path search in the target from `a` to `b` that accumulates the holonomy
/// (reusable scratch, see [`transfer_edges`]).
struct PathSearch {
    stamp: Vec<u32>,
    hol: Vec<Mobius>,
    cur: u32,
    queue: VecDeque<u32>,
}

impl PathSearch {
    fn new(n: usize) -> PathSearch {
        PathSearch { stamp: vec![0; n], hol: vec![Mobius::IDENTITY; n], cur: 0, queue: VecDeque::new() }
    }

    fn holonomy(&mut self, mesh: &HalfEdgeMesh, h_of: &[Mobius], a: u32, b: u32, max_visits: usize) -> Option<Mobius> {
        if a == b {
            return Some(Mobius::IDENTITY);
        }
        self.cur += 1;
        let cur = self.cur;
        self.queue.clear();
        self.stamp[a as usize] = cur;
        self.hol[a as usize] = Mobius::IDENTITY;
        self.queue.push_back(a);
        let mut visits = 0;
        while let Some(u) = self.queue.pop_front() {
            visits += 1;
            if visits > max_visits {
                return None;
            }
            let hu = self.hol[u as usize];
            for h in mesh.outgoing(VertexId(u)) {
                let w = mesh.head(h).0;
                if self.stamp[w as usize] == cur {
                    continue;
                }
                self.stamp[w as usize] = cur;
                let m = hu.compose(&h_of[h.idx()]);
                if w == b {
                    return Some(m);
                }
                self.hol[w as usize] = m;
                self.queue.push_back(w);
            }
        }
        None
    }
}

/// The transferred source edges: per source edge (`mesh.edge_vertices` order `v → w`) the
/// target holonomy `K_vw` of the shortest target path `φ(v) → φ(w)`.
#[derive(Debug, Clone)]
pub struct TransferredEdges {
    /// Per source edge.
    pub holonomy: Vec<Mobius>,
}

/// Transfer every source edge (module doc); `Err` names a source edge whose endpoints' images
/// are not joined within `max_visits` target vertices.
pub fn transfer_edges(src: &HalfEdgeMesh, phi: &[u32], cover: &TargetCover, max_visits: usize) -> Result<TransferredEdges, String> {
    let tmesh = &cover.charts.layout.mesh;
    let h_of: Vec<Mobius> = (0..tmesh.n_halfedges()).map(|i| cover.halfedge_holonomy(HalfedgeId::from_idx(i))).collect();
    transfer_edges_with(src, phi, tmesh, &h_of, max_visits)
}

/// [`transfer_edges`] with the per-target-half-edge holonomies `h_of` given (e.g. the
/// chart transitions of [`super::atlas::TargetAtlas`], a gauge in which every source vertex's
/// lift sits at the centre of its image vertex's chart).
pub fn transfer_edges_with(src: &HalfEdgeMesh, phi: &[u32], tmesh: &HalfEdgeMesh, h_of: &[Mobius], max_visits: usize) -> Result<TransferredEdges, String> {
    if let Some((v, &u)) = phi.iter().enumerate().find(|&(_, &u)| u as usize >= tmesh.n_vertices()) {
        return Err(format!("source vertex {v}: φ = {u} is not a target vertex ({} of them)", tmesh.n_vertices()));
    }
    // each edge's breadth-first search depends on its two end points only: fixed chunks of
    // edges searched in parallel (one search state per chunk) give the same holonomies as the
    // serial loop, and the first failing edge is reported (chunks in order)
    use rayon::prelude::*;
    const CHUNK: usize = 4096;
    let ne = src.n_edges();
    let chunks: Vec<Result<Vec<Mobius>, String>> = (0..ne.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut search = PathSearch::new(tmesh.n_vertices());
            (c * CHUNK..((c + 1) * CHUNK).min(ne))
                .map(|e| {
                    let [v, w] = src.edge_vertices(crate::EdgeId(e as u32));
                    let (a, b) = (phi[v.idx()], phi[w.idx()]);
                    search.holonomy(tmesh, h_of, a, b, max_visits).ok_or_else(|| {
                        format!("source edge {e} ({} – {}): target vertices {a} and {b} are not joined within {max_visits} vertices", v.idx(), w.idx())
                    })
                })
                .collect()
        })
        .collect();
    let mut holonomy = Vec::with_capacity(ne);
    for c in chunks {
        holonomy.extend(c?);
    }
    Ok(TransferredEdges { holonomy })
}

/// Holonomy `K` of the source half-edge `h` (tail → head) from the per-edge transfer.
pub fn halfedge_transfer(src: &HalfEdgeMesh, t: &TransferredEdges, h: HalfedgeId) -> Mobius {
    let e = src.edge(h);
    let [v, _] = src.edge_vertices(e);
    let m = t.holonomy[e.idx()];
    if src.tail(h) == v {
        m
    } else {
        m.inverse()
    }
}

/// Per source face the distance of `K_01 K_12 K_20` to the identity (`±I`, Frobenius): 0 up
/// to rounding when the transferred classes extend over the face.
pub fn face_relations(src: &HalfEdgeMesh, t: &TransferredEdges) -> Vec<f64> {
    use rayon::prelude::*;
    // per face independent: the same values with any number of threads
    (0..src.n_faces())
        .into_par_iter()
        .map(|f| {
            let fid = crate::FaceId(f as u32);
            let mut m = Mobius::IDENTITY;
            for k in 0..3 {
                m = m.compose(&halfedge_transfer(src, t, src.face_halfedge(fid, k)));
            }
            super::geodesics::matrix_distance(&m, &Mobius::IDENTITY)
        })
        .collect()
}

//! Isometric layout of the fundamental domain in E², H² (Poincaré disk) or on S²
//! (dissertation §3.1 "Fuchs Group Generators": "we isometrically embed face by face onto
//! the plane / the Poincaré disk", §4.4.3).
//!
//! The surface is cut open along its tree–cotree cut graph
//! ([`crate::topology::cut::cut_graph`]; genus 0 closed surfaces stay uncut) and the faces of
//! the resulting disk are placed one by one in breadth-first order over the dual graph: the
//! first face — by default the face of the tree root's first outgoing half-edge (H²: see
//! below) — is normalised (its root corner at the origin, the next corner on the positive real axis; on
//! S², at the north pole `(0, 0, 1)` and on the meridian towards `+x`; putting the base
//! point of the fundamental group at the origin keeps the matrices of the deck
//! transformations small and well conditioned),
//! and each further face, entered across an edge `ab` whose ends are placed, gets its third
//! vertex `c` from the angle `θ_a` at `a` (cosine law of the geometry) and the length `l_ac`:
//!
//! * E²: `c = a + l_ac · e^{iθ_a} (b − a)/|b − a|`;
//! * H²: Möbius normalisation — `T(z) = (z − a)/(1 − ā z)` moves `a` to 0, there
//!   `c' = tanh(l_ac/2) · e^{iθ_a} T(b)/|T(b)|` (the disk point at hyperbolic distance
//!   `l_ac`, curvature −1), and `c = T⁻¹(c')`;
//! * S²: `c = cos l_ac · a + sin l_ac (cos θ_a u + sin θ_a (a × u))`, `u` the unit tangent at
//!   `a` towards `b`.
//!
//! **H² default** (`first_face: None`): the placement starts at a central face of the domain
//! (double-sweep Dijkstra over the domain's edges) and runs in 128-bit arithmetic; the
//! result is then moved (in 128-bit) by the disk automorphism that normalises the root's face
//! as above. f64 Poincaré coordinates resolve a point only to `ε/(1 − |z|)` in hyperbolic
//! distance and a placement error at one face moves the faces placed from it at distance
//! `ρ` by about `sinh ρ` times as much, so a large domain (genus 3) laid out in f64 from its
//! end was inconsistent by 1.6·10⁻⁶. [`Layout::placed_coords`] / [`Layout::placed_frame`]
//! keep the placement frame, from which [`crate::ricci::fuchsian::deck_group`] builds the
//! side pairings.
//!
//! A vertex is placed once (when first reached); the remaining edges are checked: the
//! report's `layout_edge_length_mismatch` is the largest `|d(layout) − l|` over every edge of
//! the domain.
use super::fuchsian::{from_c, to_c, C64};
use crate::hyperbolic::cosine_law::{angles_from_lengths, CosineLawError, Geometry};
use crate::report::{Check, Report};
use crate::topology::cut::{fundamental_domain_from, Sliced};
use crate::topology::tree_cotree::{generators, Generators};
use crate::topology::TopologyError;
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::VecDeque;
use thiserror::Error;

/// Errors of [`layout`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LayoutError {
    /// A check of the result failed: the full report and the result (see
    /// [`crate::report`] for the policy; `CheckPolicy::Lenient` returns `Ok` instead).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// Generators, cut graph or slicing failed (not connected, not a disk after cutting, …).
    #[error(transparent)]
    Topology(#[from] TopologyError),
    /// The metric does not have one length per edge.
    #[error("expected {expected} edge lengths (one per edge), got {got}")]
    LengthCount {
        /// Number of edges.
        expected: usize,
        /// Number given.
        got: usize,
    },
    /// An edge length is not a finite positive number.
    #[error("edge {edge} has length {value}; lengths must be finite and > 0")]
    BadLength {
        /// The edge.
        edge: usize,
        /// Its length.
        value: f64,
    },
    /// A face is not a valid triangle of the geometry (certified triangle inequality, S²
    /// lengths below π and perimeter below 2π).
    #[error("face {face}: {source}")]
    Face {
        /// The face.
        face: usize,
        /// Why its lengths were refused.
        source: CosineLawError,
    },
    /// The requested first face does not exist.
    #[error("first face {face} does not exist (the mesh has {n_faces} faces)")]
    FirstFace {
        /// The id given.
        face: usize,
        /// Number of faces.
        n_faces: usize,
    },
    /// Placing a vertex failed numerically (coincident points, or a hyperbolic point
    /// rounded onto or outside the unit circle).
    #[error("placing vertex {vertex} of face {face} failed: {detail}")]
    Placement {
        /// The sliced-mesh vertex.
        vertex: usize,
        /// The face being placed.
        face: usize,
        /// What went wrong.
        detail: String,
    },
    /// Some face was not reached (the domain is not connected).
    #[error("{0} faces were not reached by the breadth-first layout")]
    NotReached(usize),
}

/// Parameters of [`layout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutParams {
    /// The face placed first and normalised, with its corner 0 at the origin (face ids are
    /// shared by the mesh and the fundamental domain; placed in f64). Default `None`: the
    /// face of `vertex_halfedge(root)`, with the root's corner at the origin — in H² placed
    /// from a central face in 128-bit arithmetic and moved there (see the module doc).
    pub first_face: Option<FaceId>,
    /// Root of the tree–cotree generators (default
    /// [`crate::topology::tree_cotree::default_root`]).
    pub root: Option<VertexId>,
    /// Tolerance (absolute, length units of the metric) of the edge-length check
    /// `max_e |d(layout) − l_e|`.
    pub length_tolerance: f64,
}

impl Default for LayoutParams {
    fn default() -> Self {
        LayoutParams { first_face: None, root: None, length_tolerance: 1e-8 }
    }
}

/// An isometric layout of the fundamental domain.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The background geometry.
    pub geometry: Geometry,
    /// The original (uncut) mesh.
    pub mesh: HalfEdgeMesh,
    /// The metric, per original edge.
    pub lengths: Vec<f64>,
    /// Tree–cotree generators used for the cut (root, the 2g loops, generator edges).
    pub generators: Generators,
    /// The fundamental domain (the mesh sliced along the cut graph; face ids kept).
    pub sliced: Sliced,
    /// Per sliced vertex: E² plane coordinates, H² Poincaré-disk coordinates (curvature −1);
    /// empty for S².
    pub coords: Vec<[f64; 2]>,
    /// Per sliced vertex: S² points on the unit sphere; empty otherwise.
    pub sphere: Vec<[f64; 3]>,
    /// H² default layout only: the coordinates as placed from the central face (before the
    /// normalising move, see [`Layout::placed_frame`]); empty otherwise. Far from the root
    /// they are more accurate than [`Layout::coords`] (whose points near the unit circle are
    /// resolved by f64 only to `ε/(1 − |z|)` in hyperbolic distance);
    /// [`crate::ricci::fuchsian::deck_group`] builds the side pairings from them.
    pub placed_coords: Vec<[f64; 2]>,
    /// H² default layout only: `(p, e^{iφ})` with `coords = e^{iφ}(z − p)/(1 − p̄z)` of
    /// `placed_coords` (evaluated in 128-bit arithmetic and rounded); `None` otherwise.
    pub placed_frame: Option<([f64; 2], [f64; 2])>,
    /// The first (normalised) face: the root corner at the origin, the next corner on the
    /// positive real axis (H² default: the face of the root, although the placement started
    /// at `face_order[0]`, a central face).
    pub first_face: FaceId,
    /// The corner of the first face placed at the origin (the next corner lies on the
    /// positive real axis).
    pub first_corner: usize,
    /// Faces in placement order (`face_order[0] = first_face`, except for the H² default,
    /// where `face_order[0]` is the central face the placement started from).
    pub face_order: Vec<FaceId>,
    /// For each face, the sliced-mesh half-edge of that face across which it was entered
    /// (`None` for the first face).
    pub entered_by: Vec<Option<HalfedgeId>>,
    /// `max_e |d(layout) − l_e|` over all edges of the domain.
    pub max_length_mismatch: f64,
}

impl Layout {
    /// The domain's triangles (indices into [`Layout::coords`] / [`Layout::sphere`]).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.sliced.triangles
    }

    /// Genus of the surface (`generators.genus_loops.len() / 2`).
    pub fn genus(&self) -> usize {
        self.generators.genus_loops.len() / 2
    }

    /// The vertices of the domain boundary in order (sliced-mesh ids; empty for an uncut
    /// sphere).
    pub fn boundary_vertices(&self) -> Vec<u32> {
        if self.sliced.mesh.boundary_loops().is_empty() {
            return vec![];
        }
        self.sliced.mesh.boundary_loop_vertices(0).iter().map(|v| v.0).collect()
    }
}

/// Hyperbolic distance in the Poincaré disk (curvature −1),
/// `2·asinh(|z − w| / √((1 − |z|²)(1 − |w|²)))` ([`crate::hyperbolic::distance`]);
/// `f64::MAX` for a point not strictly inside.
pub fn disk_distance(z: C64, w: C64) -> f64 {
    let d = crate::hyperbolic::distance(z, w);
    if d.is_finite() {
        d
    } else {
        f64::MAX
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn norm3(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Great-circle distance between unit vectors, `atan2(|p × q|, p·q)`.
pub fn sphere_distance(p: [f64; 3], q: [f64; 3]) -> f64 {
    norm3(cross(p, q)).atan2(dot(p, q))
}

fn place_plane(a: C64, b: C64, theta: f64, d: f64) -> Option<C64> {
    let ab = b - a;
    let n = ab.abs();
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    Some(a + ab / n * C64::from_polar(d, theta))
}

fn place_disk(a: C64, b: C64, theta: f64, d: f64) -> Option<C64> {
    let bp = (b - a) / (C64::ONE - a.conj() * b);
    let n = bp.abs();
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    let cp = bp / n * C64::from_polar((0.5 * d).tanh(), theta);
    let z = (cp + a) / (C64::ONE + a.conj() * cp);
    (z.norm_sqr() < 1.0 && z.re.is_finite() && z.im.is_finite()).then_some(z)
}

/// [`place_disk`] in [`HP_LAYOUT_BITS`]-bit arithmetic (the tanh and the angle come from
/// the f64 metric).
fn place_disk_hp(a: &rug::Complex, b: &rug::Complex, theta: f64, d: f64) -> Option<rug::Complex> {
    use rug::{Complex, Float};
    let prec = HP_LAYOUT_BITS;
    let ac = Complex::with_val(prec, a.conj_ref());
    let num = Complex::with_val(prec, b - a);
    let den = Complex::with_val(prec, 1 - Complex::with_val(prec, &ac * b));
    let bp = Complex::with_val(prec, &num / &den);
    let n = Float::with_val(prec, bp.abs_ref());
    if !n.is_finite() || n.is_zero() {
        return None;
    }
    let th = Float::with_val(prec, 0.5 * d).tanh();
    let (sn, cs) = Float::with_val(prec, theta).sin_cos(Float::new(prec));
    let rot = Complex::with_val(prec, (Float::with_val(prec, &cs * &th), Float::with_val(prec, &sn * &th)));
    let cp = Complex::with_val(prec, &bp / &n) * rot;
    let num = Complex::with_val(prec, &cp + a);
    let den = Complex::with_val(prec, 1 + Complex::with_val(prec, &ac * &cp));
    let z = Complex::with_val(prec, &num / &den);
    let r = Float::with_val(prec, z.norm_ref());
    (r < 1 && z.real().is_finite() && z.imag().is_finite()).then_some(z)
}

/// Working precision (bits) of the H² placement.
const HP_LAYOUT_BITS: u32 = 128;

fn place_sphere(a: [f64; 3], b: [f64; 3], theta: f64, d: f64) -> Option<[f64; 3]> {
    let ab = dot(a, b);
    let w = [b[0] - ab * a[0], b[1] - ab * a[1], b[2] - ab * a[2]];
    let n = norm3(w);
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    let u = [w[0] / n, w[1] / n, w[2] / n];
    let v = cross(a, u);
    let (s, cd) = d.sin_cos();
    let (st, ct) = theta.sin_cos();
    let c = [
        cd * a[0] + s * (ct * u[0] + st * v[0]),
        cd * a[1] + s * (ct * u[1] + st * v[1]),
        cd * a[2] + s * (ct * u[2] + st * v[2]),
    ];
    let m = norm3(c);
    (m > 0.0 && m.is_finite()).then(|| [c[0] / m, c[1] / m, c[2] / m])
}

/// H² default first face: a corner at an approximate centre of the domain (in the domain's
/// own metric). Points of the Poincaré disk at hyperbolic distance `ρ` from the origin are
/// resolved by f64 only to about `ε·e^{ρ}` and a rotation error `δ` of a placed face moves
/// the faces placed from it at distance `ρ` by about `δ·sinh ρ`, so the layout error grows
/// exponentially with the distance from the first face; starting at the centre halves that
/// distance (a genus-3 domain of hyperbolic diameter ≈ 15 laid out from its end reaches
/// `1 − |z| ≈ 4·10⁻⁷`, and its side pairings then miss their twins by 1.6·10⁻⁶).
///
/// Double sweep of Dijkstra over the domain's edges (lengths of the metric): from the root's
/// copy to the farthest vertex `a`, from `a` to the farthest `b`, and the centre is the vertex
/// minimising `max(d(a, ·), d(b, ·))`. Returns `(face, corner)`.
fn central_corner(sm: &HalfEdgeMesh, face_l: &[[f64; 3]], root_halfedge: HalfedgeId) -> (FaceId, usize) {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let nv = sm.n_vertices();
    let nf = sm.n_faces().min(face_l.len());
    // adjacency from the faces: side k of face f joins corner k and k+1 and is opposite
    // corner k+2 (face_l[f][j] is the length opposite corner j)
    let mut adj: Vec<Vec<(u32, f64)>> = vec![Vec::new(); nv];
    let mut corner_of: Vec<Option<(FaceId, usize)>> = vec![None; nv];
    for (f, l) in face_l.iter().enumerate().take(nf) {
        let fv = sm.face_vertices(FaceId::from_idx(f));
        for k in 0..3 {
            let (a, b) = (fv[k].idx(), fv[(k + 1) % 3].idx());
            let w = l[(k + 2) % 3];
            adj[a].push((b as u32, w));
            adj[b].push((a as u32, w));
            if corner_of[a].is_none() {
                corner_of[a] = Some((FaceId::from_idx(f), k));
            }
        }
    }
    let dijkstra = |s: usize| -> Vec<f64> {
        let mut d = vec![f64::INFINITY; nv];
        let mut heap = BinaryHeap::new();
        d[s] = 0.0;
        heap.push(Reverse((0u64, s as u32)));
        while let Some(Reverse((dk, v))) = heap.pop() {
            let dv = f64::from_bits(dk);
            let v = v as usize;
            if dv > d[v] {
                continue;
            }
            for &(u, w) in &adj[v] {
                let nd = dv + w;
                if nd < d[u as usize] {
                    d[u as usize] = nd;
                    // non-negative finite f64 order agrees with the order of their bits
                    heap.push(Reverse((nd.to_bits(), u)));
                }
            }
        }
        d
    };
    let far = |d: &[f64]| -> usize {
        let mut best = (0usize, -1.0f64);
        for (v, &x) in d.iter().enumerate() {
            if x.is_finite() && x > best.1 {
                best = (v, x);
            }
        }
        best.0
    };
    let fallback = match sm.face(root_halfedge) {
        Some(f) => (f, root_halfedge.idx() - 3 * f.idx()),
        None => (FaceId(0), 0),
    };
    if nv == 0 || nf == 0 {
        return fallback;
    }
    let s = fallback.0.idx().min(nf - 1);
    let s = sm.face_vertices(FaceId::from_idx(s))[0].idx();
    let a = far(&dijkstra(s));
    let da = dijkstra(a);
    let b = far(&da);
    let db = dijkstra(b);
    let mut best = (usize::MAX, f64::INFINITY);
    for v in 0..nv {
        let r = da[v].max(db[v]);
        if corner_of[v].is_some() && r < best.1 {
            best = (v, r);
        }
    }
    match corner_of.get(best.0).copied().flatten() {
        Some(c) => c,
        None => fallback,
    }
}

/// Isometric layout of the fundamental domain of a surface with a metric of zero discrete
/// curvature at interior vertices in the background `geometry` (flat E², hyperbolic H² of
/// curvature −1, or spherical S²), dissertation §3.1 ("isometrically embed face by face").
/// See the module doc for the placement formulas.
///
/// `lengths` has one finite positive length per edge of `mesh` (by `EdgeId`). The surface
/// is cut by tree–cotree generators ([`generators`]), the cut graph and [`slice()`]; the result
/// must be one disk (or, for a closed genus-0 surface, stays the closed sphere, laid out
/// whole). Every face must satisfy the (certified) triangle inequality of `geometry`.
///
/// The report checks the topology of the domain and `layout_edge_length_mismatch`
/// (`max_e |d(layout) − l_e|` ≤ [`LayoutParams::length_tolerance`]); H² also
/// `layout_inside_disk` (every point strictly inside the unit circle, decided exactly by
/// `verify::exact::unit_circle_side`).
pub fn layout(
    mesh: &HalfEdgeMesh,
    lengths: &[f64],
    geometry: Geometry,
    params: &LayoutParams,
) -> Result<(Layout, Report), LayoutError> {
    let ne = mesh.n_edges();
    if lengths.len() != ne {
        return Err(LayoutError::LengthCount { expected: ne, got: lengths.len() });
    }
    for (e, &l) in lengths.iter().enumerate() {
        if !(l.is_finite() && l > 0.0) {
            return Err(LayoutError::BadLength { edge: e, value: l });
        }
    }
    let nf = mesh.n_faces();
    if let Some(f) = params.first_face {
        if f.idx() >= nf {
            return Err(LayoutError::FirstFace { face: f.idx(), n_faces: nf });
        }
    }
    // per-face lengths (l[k] opposite corner k = edge of half-edge 3f + (k+1)%3) and angles
    let mut face_l = Vec::with_capacity(nf);
    let mut face_t = Vec::with_capacity(nf);
    for f in 0..nf {
        let e = |k: usize| mesh.edge(HalfedgeId((3 * f + k) as u32)).idx();
        let l = [lengths[e(1)], lengths[e(2)], lengths[e(0)]];
        let t = angles_from_lengths(geometry, l).map_err(|source| LayoutError::Face { face: f, source })?;
        face_l.push(l);
        face_t.push(t);
    }
    let gens = generators(mesh, lengths, params.root)?;
    let sliced = fundamental_domain_from(mesh, &gens)?;
    let sm = &sliced.mesh;
    let mut report = Report::new("layout");
    report.notes.extend(sliced.report.notes.iter().cloned());
    report.checks.extend(sliced.report.checks.iter().cloned());
    let (first, k0) = match params.first_face {
        Some(f) => (f, 0usize),
        None if geometry == Geometry::Hyperbolic => central_corner(sm, &face_l, mesh.vertex_halfedge(gens.root)),
        None => {
            let b = mesh.vertex_halfedge(gens.root);
            match mesh.face(b) {
                Some(f) => (f, b.idx() - 3 * f.idx()),
                None => (FaceId(0), 0),
            }
        }
    };
    let nv = sm.n_vertices();
    let mut placed = vec![false; nv];
    let mut p2 = vec![C64::new(0.0, 0.0); if geometry == Geometry::Spherical { 0 } else { nv }];
    let mut p3 = vec![[0.0f64; 3]; if geometry == Geometry::Spherical { nv } else { 0 }];
    // first face
    {
        let fv = sm.face_vertices(first);
        let (v0, v1, v2) = (fv[k0], fv[(k0 + 1) % 3], fv[(k0 + 2) % 3]);
        let l0 = face_l[first.idx()];
        let t0 = face_t[first.idx()];
        // rotate the corner order so that corner k0 comes first
        let l = [l0[k0], l0[(k0 + 1) % 3], l0[(k0 + 2) % 3]];
        let t = [t0[k0], t0[(k0 + 1) % 3], t0[(k0 + 2) % 3]];
        let fail = |v: VertexId| LayoutError::Placement {
            vertex: v.idx(),
            face: first.idx(),
            detail: "first face is degenerate".into(),
        };
        match geometry {
            Geometry::Spherical => {
                let a = [0.0, 0.0, 1.0];
                let (s, c) = l[2].sin_cos();
                let b = [s, 0.0, c];
                let c3 = place_sphere(a, b, t[0], l[1]).ok_or_else(|| fail(v2))?;
                p3[v0.idx()] = a;
                p3[v1.idx()] = b;
                p3[v2.idx()] = c3;
            }
            Geometry::Euclidean | Geometry::Hyperbolic => {
                let a = C64::new(0.0, 0.0);
                let b = if geometry == Geometry::Euclidean {
                    C64::new(l[2], 0.0)
                } else {
                    C64::new((0.5 * l[2]).tanh(), 0.0)
                };
                let c2 = if geometry == Geometry::Euclidean {
                    place_plane(a, b, t[0], l[1])
                } else {
                    place_disk(a, b, t[0], l[1])
                }
                .ok_or_else(|| fail(v2))?;
                p2[v0.idx()] = a;
                p2[v1.idx()] = b;
                p2[v2.idx()] = c2;
            }
        }
        placed[v0.idx()] = true;
        placed[v1.idx()] = true;
        placed[v2.idx()] = true;
    }
    // H²: the placement runs in HP_LAYOUT_BITS-bit arithmetic (f64 loses ε/(1 − |z|) of
    // hyperbolic accuracy per step near the unit circle, and the errors grow with the
    // distance from the first face)
    let mut ph: Vec<rug::Complex> = if geometry == Geometry::Hyperbolic {
        p2.iter().map(|z| rug::Complex::with_val(HP_LAYOUT_BITS, (z.re, z.im))).collect()
    } else {
        Vec::new()
    };
    let mut visited = vec![false; nf];
    let mut entered_by = vec![None; nf];
    let mut order = Vec::with_capacity(nf);
    let mut queue = VecDeque::new();
    visited[first.idx()] = true;
    queue.push_back(first.idx());
    while let Some(f) = queue.pop_front() {
        order.push(FaceId::from_idx(f));
        for k in 0..3 {
            let h = HalfedgeId((3 * f + k) as u32);
            let t = sm.twin(h);
            let Some(gf) = sm.face(t) else { continue };
            let gi = gf.idx();
            if visited[gi] {
                continue;
            }
            visited[gi] = true;
            entered_by[gi] = Some(t);
            queue.push_back(gi);
            let j = t.idx() - 3 * gi;
            let a = sm.tail(t);
            let b = sm.head(t);
            let cv = sm.head(sm.next(t));
            if placed[cv.idx()] {
                continue;
            }
            let theta = face_t[gi][j];
            let d = face_l[gi][(j + 1) % 3];
            let ok = match geometry {
                Geometry::Euclidean => place_plane(p2[a.idx()], p2[b.idx()], theta, d).map(|z| p2[cv.idx()] = z),
                Geometry::Hyperbolic => place_disk_hp(&ph[a.idx()], &ph[b.idx()], theta, d).map(|z| {
                    p2[cv.idx()] = C64::new(z.real().to_f64(), z.imag().to_f64());
                    ph[cv.idx()] = z;
                }),
                Geometry::Spherical => place_sphere(p3[a.idx()], p3[b.idx()], theta, d).map(|z| p3[cv.idx()] = z),
            };
            if ok.is_none() {
                return Err(LayoutError::Placement {
                    vertex: cv.idx(),
                    face: gi,
                    detail: if geometry == Geometry::Hyperbolic {
                        "coincident points or a point rounded onto the unit circle".into()
                    } else {
                        "coincident points".into()
                    },
                });
            }
            placed[cv.idx()] = true;
        }
    }
    let unreached = visited.iter().filter(|&&v| !v).count();
    if unreached > 0 {
        return Err(LayoutError::NotReached(unreached));
    }
    // H² default: the faces were placed from a central face (see `central_corner`); move
    // the layout by the disk automorphism that normalises the root's face (root corner at the
    // origin, next corner on the positive real axis), so that the base point of the
    // fundamental group sits at the origin and the deck transformations stay small.
    let mut placed_coords = Vec::new();
    let mut placed_frame = None;
    let (first, k0) = if geometry == Geometry::Hyperbolic && params.first_face.is_none() {
        let b = mesh.vertex_halfedge(gens.root);
        match mesh.face(b) {
            Some(rf) => {
                let rk = b.idx() - 3 * rf.idx();
                let fv = sm.face_vertices(rf);
                let (p, q) = (p2[fv[rk].idx()], p2[fv[(rk + 1) % 3].idx()]);
                let den = |z: C64| C64::ONE - p.conj() * z;
                let u = (q - p) / den(q);
                if u.is_finite() && !u.is_zero() {
                    let rot = u.conj().unit();
                    placed_coords = p2.iter().map(|&z| from_c(z)).collect();
                    placed_frame = Some((from_c(p), from_c(rot)));
                    // In 128-bit arithmetic: near the root, 1 − p̄z cancels to ~1 − |p| and
                    // f64 would lose a factor 1/(1 − |p|) of the far points' accuracy.
                    let prec = 128;
                    let mp = |z: C64| rug::Complex::with_val(prec, (z.re, z.im));
                    let (pm, pc, rm) = (mp(p), mp(p.conj()), mp(rot));
                    for (z, zm) in p2.iter_mut().zip(&ph) {
                        let num = rug::Complex::with_val(prec, zm - &pm);
                        let den = rug::Complex::with_val(prec, 1 - rug::Complex::with_val(prec, &pc * zm));
                        let w = rug::Complex::with_val(prec, &rm * rug::Complex::with_val(prec, &num / &den));
                        *z = C64::new(w.real().to_f64(), w.imag().to_f64());
                    }
                    p2[fv[rk].idx()] = C64::ZERO;
                    (rf, rk)
                } else {
                    (first, k0)
                }
            }
            None => (first, k0),
        }
    } else {
        (first, k0)
    };
    // edge-length check over every edge of the domain
    let mut worst = 0.0f64;
    let mut worst_edge = 0usize;
    for e in 0..sm.n_edges() {
        let [u, v] = sm.edge_vertices(EdgeId::from_idx(e));
        let l = lengths[sliced.edge_to_original[e].idx()];
        let d = match geometry {
            Geometry::Euclidean => (p2[u.idx()] - p2[v.idx()]).abs(),
            Geometry::Hyperbolic => disk_distance(p2[u.idx()], p2[v.idx()]),
            Geometry::Spherical => sphere_distance(p3[u.idx()], p3[v.idx()]),
        };
        let m = (d - l).abs();
        if m.is_nan() || m > worst {
            worst = if m.is_nan() { f64::MAX } else { m };
            worst_edge = e;
        }
    }
    report.push_check(Check::at_most(
        "layout_edge_length_mismatch",
        worst,
        params.length_tolerance,
        format!(
            "max |d(layout) - l| over {} domain edges, worst domain edge {worst_edge} (original edge {})",
            sm.n_edges(),
            sliced.edge_to_original.get(worst_edge).map(|e| e.idx()).unwrap_or(0)
        ),
    ));
    let coords: Vec<[f64; 2]> = p2.iter().map(|&z| from_c(z)).collect();
    if geometry == Geometry::Hyperbolic {
        let outside = coords
            .iter()
            .filter(|&&z| verify::exact::unit_circle_side(z) != Some(verify::exact::Sign::Negative))
            .count();
        let rmax = coords.iter().map(|&z| to_c(z).abs()).fold(0.0, f64::max);
        report.push_check(Check::at_most(
            "layout_inside_disk",
            outside as f64,
            0.0,
            format!("points not strictly inside the unit circle (exact); max |z| = {rmax:.17}"),
        ));
    }
    report.note(format!(
        "{} faces placed from face {} in {:?} geometry; {} domain vertices",
        order.len(),
        first.idx(),
        geometry,
        nv
    ));
    let lay = Layout {
        geometry,
        mesh: mesh.clone(),
        lengths: lengths.to_vec(),
        generators: gens,
        sliced,
        coords,
        sphere: p3,
        placed_coords,
        placed_frame,
        first_face: first,
        first_corner: k0,
        face_order: order,
        entered_by,
        max_length_mismatch: worst,
    };
    Ok((lay, report))
}

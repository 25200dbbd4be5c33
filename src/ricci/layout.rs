//! Isometric layout of the fundamental domain in E², H² (Poincaré disk) or on S²
//! (dissertation §3.1 "Fuchs Group Generators": "we isometrically embed face by face onto
//! the plane / the Poincaré disk", §4.4.3).
//!
//! The surface is cut open along its tree–cotree cut graph
//! ([`crate::topology::cut::cut_graph`]; genus 0 closed surfaces stay uncut) and the faces of
//! the resulting disk are placed in breadth-first order over the dual graph.
//!
//! # The placement model (E², H²): frames, not points
//!
//! Every face gets a *frame*: the isometry of the model plane (H²: a disk automorphism
//! `z ↦ (a z + b)/(b̄ z + ā)`, stored as the pair `(a, b)` so that every product is again
//! exactly of that form; E²: a rigid motion `z ↦ a z + b`) that carries the half-edge through
//! which the face was entered from the standard position — tail at 0, head on the positive
//! real axis — to its place. A child face's frame is its parent's frame times *one local
//! isometry computed from the metric alone*: walk along the parent's half-edge by its length
//! and turn to the next corner (`T(l) ∘ R(π − θ)`, with `T(l)` the translation by `l` along the
//! real axis — H²: `[[cosh l/2, sinh l/2], [sinh l/2, cosh l/2]]` — and `R` a rotation), then
//! across the shared edge by a half turn. A vertex is placed once, as
//! `frame(w)` with `w` its position in the standard triangle (H²: `tanh(l_ac/2)·e^{iθ_a}`,
//! E²: `l_ac·e^{iθ_a}`, `θ_a` from the cosine law of the geometry).
//!
//! **Why it is stable.** The earlier scheme placed each new vertex from the *positions* of
//! two already-placed vertices (which may have come down different branches of the
//! breadth-first tree). The non-rigid part of their error — a wrong distance between them —
//! is then passed on magnified by the ratio of the triangle's sides, and compounds from face
//! to face: the mismatch grew geometrically with the breadth-first depth (8·10⁻¹⁰ at 12k
//! vertices, 8·10⁻² at 49k, O(1) at 196k, even in 128-bit arithmetic, since the growth is a
//! property of the recursion, not of the precision). A frame is an exact isometry by
//! construction (any `(a, b)` with `|a| > |b|` is a disk automorphism), so a rounding error
//! in a frame is itself a tiny isometry: it moves the faces placed from it rigidly and is
//! never amplified by the triangles' shapes. Errors only add up, one rounding (~ε) per step
//! along the breadth-first chain, each felt at distance `r` by at most `sinh r` (a rotation
//! error `δ` moves a point at hyperbolic distance `r` by `δ·sinh r`). The breadth-first search
//! starts at a central face (double-sweep breadth-first search over the domain's dual graph,
//! see `central_corner`), which bounds both the chain length (the dual radius of the domain)
//! and `r` (about half the domain's diameter).
//!
//! **Also fixed on the way** (in [`crate::ricci::flow`]): the flow evaluated `K = 2π − Σθ`
//! with f64's `2π`, which is 2.4e-16 short, so every converged vertex kept a true curvature
//! of +2.4e-16; the layout (whose frames turn by exact half-angles) saw their sum, growing
//! linearly with the mesh, as inconsistency (relation residual 8.5e-10 at 49k, 2.8e-8 at 786k).
//!
//! **Output frame.** With the default `first_face: None` the output puts the tree root at
//! the origin and its next corner on the positive real axis (the base point of the
//! fundamental group; the deck transformations stay small): the inverse of the root
//! half-edge's frame is composed with every face frame *before* any point is evaluated, so no
//! f64 point is ever moved (a point near the unit circle would lose `ε/(1 − |z|)` of
//! hyperbolic accuracy). The Poincaré-disk coordinates are only the output format.
//! [`Layout::placed_coords`] / [`Layout::placed_frame`] keep the central placement frame (H²),
//! from which [`crate::ricci::fuchsian::deck_group`] builds the side pairings.
//!
//! S² keeps the point-based placement `c = cos l_ac · a + sin l_ac (cos θ_a u + sin θ_a (a × u))`
//! (`u` the unit tangent at `a` towards `b`), first face at the north pole.
//!
//! The report's `layout_edge_length_mismatch` is the largest `|d(layout) − l| / l` over every
//! face side, measured by the independent `verify::layout` (its own distance formulas); in H²
//! each side's mismatch is taken beyond the rounding allowance of its two end points
//! (`verify::layout::edge_length_mismatch_resolved`, see [`LAYOUT_RESOLUTION_ULPS`]), since a
//! side far shorter than the f64 resolution where it lies (1e-6 at |z| = 0.98, on surfaces
//! whose conformal factor spans many orders) cannot meet 1e-9 relative in any f64 chart; the
//! raw relative figures stay measurements.
use super::fuchsian::{from_c, to_c, C64};
use crate::hyperbolic::cosine_law::{angles_from_lengths, CosineLawError, Geometry};
use crate::report::{Check, CheckPolicy, Report};
use crate::topology::cut::{fundamental_domain_from, Sliced};
use crate::topology::tree_cotree::{generators_with, Generators};
use crate::topology::TopologyError;
use crate::{FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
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

/// The rounding allowance of the H² edge-length check for a vertex placed from a face at
/// breadth-first depth `D`: `LAYOUT_RESOLUTION_ULPS + LAYOUT_FRAME_ULPS_PER_STEP × D` ulps of
/// its chart, i.e. `|d − l| ≤ 1e-9 l + ε (u_a sinh r_a + u_b sinh r_b)` per side (`r` the
/// hyperbolic distance of an end point from the chart origin,
/// [`verify::layout::disk_resolution`]): a relative rounding `δ` of a point at distance `r`
/// moves it by `δ·sinh r` of hyperbolic length, and so does a rigid frame error `δ` (a
/// rotation about the origin moves it by `δ sinh r`, a translation of size `δ` by at most
/// `δ cosh r`). Per end point: storing `z` (≤ 1 ulp), evaluating the face frame's Möbius map
/// (≈ 8 flops), the check's own `|z − w|` (cancellation, ≤ 2): 16; and each of the `D` frame
/// products along the breadth-first chain (two complex products and a renormalisation, ≤ 4
/// relative roundings of the frame, first order). Measured, in units of
/// `ε (sinh r_a + sinh r_b)`: 8.8 / 15.4 / 27 on face.off with 3 slits at 4.4k / 16.7k and the
/// cut conte69 cortex at 29k (`layout_mismatch_in_resolution_units`). On a side of ordinary
/// length (≥ 1e-3) the allowance changes the relative figure by < 1e-9 only for `D·sinh r`
/// above 1e3; a point moved by more than its allowance still fails. Surfaces whose conformal
/// factor varies over many orders (a narrow peninsula of the boundary is shrunk exponentially
/// by a hyperbolic metric with geodesic boundary) have sides of 1e-7–1e-6 far out in the
/// chart: no f64 chart resolves them to 1e-9 relative.
pub const LAYOUT_RESOLUTION_ULPS: f64 = 16.0;

/// Per breadth-first step of the frame chain (see [`LAYOUT_RESOLUTION_ULPS`]).
pub const LAYOUT_FRAME_ULPS_PER_STEP: f64 = 4.0;

/// Parameters of [`layout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutParams {
    /// The face placed first, with its corner 0 at the origin and corner 1 on the positive
    /// real axis (face ids are shared by the mesh and the fundamental domain). Default
    /// `None`: E²/H² place from a central face and output in the frame of the face of
    /// `vertex_halfedge(root)`, the root's corner at the origin (see the module doc); S²
    /// starts at that face.
    pub first_face: Option<FaceId>,
    /// Root of the tree–cotree generators (default
    /// [`crate::topology::tree_cotree::default_root`]).
    pub root: Option<VertexId>,
    /// Tolerance (relative, dimensionless) of the edge-length check
    /// `max |d(layout) − l| / l` over every face side (default 1e-9, the accuracy the
    /// frame placement promises at any mesh size, see the module doc).
    pub length_tolerance: f64,
    /// What a failed check does (see [`crate::report`]).
    pub policy: CheckPolicy,
    /// How a genus-0 surface with several boundary loops is cut open (default
    /// [`DomainCut::Comb`]; closed surfaces and genus ≥ 1 are cut the same way by both).
    pub cut: DomainCut,
}

/// The cut graph of a genus-0 surface with `b ≥ 2` boundary loops (see
/// [`crate::topology::cut::cut_graph`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DomainCut {
    /// Every loop joined to the longest by its shortest interior path
    /// ([`crate::topology::tree_cotree::boundary_comb`]): the root stays inside the domain,
    /// which is compact around it (conte69 cut along 20 landmarks: root frame reaches 9.0 in
    /// hyperbolic distance, side pairings ≤ 2.6e3).
    #[default]
    Comb,
    /// The tree paths joining every loop through the root (the construction before the comb,
    /// kept to measure it): the root sits at a corner of the domain and its far copies lie
    /// beyond whole subtrees of loops (conte69, 20 landmarks: 23.2, side pairings 4e9).
    TreePaths,
}

impl Default for LayoutParams {
    fn default() -> Self {
        LayoutParams { first_face: None, root: None, length_tolerance: 1e-9, policy: CheckPolicy::Gate, cut: DomainCut::Comb }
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
    /// H² default layout only: the coordinates in the placement frame (the central face at
    /// the origin, see [`Layout::placed_frame`]); empty otherwise. The domain is centred there,
    /// so far from the root they are better resolved than [`Layout::coords`] (whose points
    /// near the unit circle are resolved by f64 only to `ε/(1 − |z|)` in hyperbolic distance);
    /// [`crate::ricci::fuchsian::deck_group`] builds the side pairings from them.
    pub placed_coords: Vec<[f64; 2]>,
    /// H² default layout only: `(p, e^{iφ})` with `coords = e^{iφ}(z − p)/(1 − p̄z)` of
    /// `placed_coords` (the output frame; both are evaluated from the same face frames, not
    /// from each other); `None` otherwise.
    pub placed_frame: Option<([f64; 2], [f64; 2])>,
    /// The first (normalised) face: the root corner at the origin, the next corner on the
    /// positive real axis (E²/H² default: the face of the root, although the placement
    /// started at `face_order[0]`, a central face).
    pub first_face: FaceId,
    /// The corner of the first face placed at the origin (the next corner lies on the
    /// positive real axis).
    pub first_corner: usize,
    /// Faces in placement order (`face_order[0] = first_face`, except for the E²/H² default,
    /// where `face_order[0]` is the central face the placement started from).
    pub face_order: Vec<FaceId>,
    /// For each face, the sliced-mesh half-edge of that face across which it was entered
    /// (`None` for the first face).
    pub entered_by: Vec<Option<HalfedgeId>>,
    /// `max |d(layout) − l|` over every face side of the domain (length units).
    pub max_length_mismatch: f64,
    /// `max |d(layout) − l| / l` over every face side of the domain (the checked figure).
    pub max_relative_length_mismatch: f64,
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
/// An orientation-preserving isometry used as a *frame* of the placement (see the module
/// doc): H² — the disk automorphism `z ↦ (a z + b)/(b̄ z + ā)` (SU(1,1) up to a positive
/// scale, stored as `(a, b)` so that every product is exactly of that form); E² — the rigid
/// motion `z ↦ a z + b` (`|a| = 1`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame {
    a: C64,
    b: C64,
}

impl Frame {
    const IDENTITY: Frame = Frame { a: C64::ONE, b: C64::ZERO };

    /// `self ∘ o`, renormalised (H²: `|a|² − |b|² = 1`; E²: `|a| = 1`).
    fn compose(self, o: Frame, hyperbolic: bool) -> Frame {
        if hyperbolic {
            let a = self.a * o.a + self.b * o.b.conj();
            let b = self.a * o.b + self.b * o.a.conj();
            let q = a.norm_sqr() - b.norm_sqr();
            let k = if q > 0.0 && q.is_finite() { 1.0 / q.sqrt() } else { 1.0 };
            Frame { a: a.scale(k), b: b.scale(k) }
        } else {
            let a = self.a * o.a;
            let n = a.abs();
            Frame { a: if n > 0.0 { a.scale(1.0 / n) } else { a }, b: self.a * o.b + self.b }
        }
    }

    /// The inverse map.
    fn inverse(self, hyperbolic: bool) -> Frame {
        if hyperbolic {
            Frame { a: self.a.conj(), b: -self.b }
        } else {
            let ai = self.a.conj();
            Frame { a: ai, b: -(ai * self.b) }
        }
    }

    /// The image of `w`.
    fn apply(self, w: C64, hyperbolic: bool) -> C64 {
        if hyperbolic {
            (self.a * w + self.b) / (self.b.conj() * w + self.a.conj())
        } else {
            self.a * w + self.b
        }
    }

    /// Move forward by `l` along the frame's real axis, then turn left by the angle whose
    /// half has sine `sh` and cosine `ch` (`φ = 2·atan2(sh, ch)`): `T(l) ∘ R(φ)`.
    /// H²: `T(l) = [[cosh(l/2), sinh(l/2)], [sinh(l/2), cosh(l/2)]]`,
    /// `R(φ) = diag(e^{iφ/2}, e^{−iφ/2})`; E²: `z ↦ e^{iφ} z + l`.
    fn step(l: f64, half_turn: C64, hyperbolic: bool) -> Frame {
        if hyperbolic {
            let (c, s) = ((0.5 * l).cosh(), (0.5 * l).sinh());
            Frame { a: half_turn.scale(c), b: half_turn.conj().scale(s) }
        } else {
            Frame { a: half_turn * half_turn, b: C64::new(l, 0.0) }
        }
    }
}

/// `e^{iφ/2}` for the left turn `φ = π − θ` at a corner of interior angle `θ`:
/// `sin(θ/2) + i cos(θ/2)` (no rounding of π).
fn corner_turn(theta: f64) -> C64 {
    let (s, c) = (0.5 * theta).sin_cos();
    C64::new(s, c)
}

/// `e^{iπ/2} = i`: the half-turn that reverses a half-edge onto its twin.
const REVERSE: C64 = C64 { re: 0.0, im: 1.0 };

/// The canonical position, in the frame of half-edge `a → b`, of the corner `c` at distance
/// `l_ac` from `a` with interior angle `θ_a` (H²: `tanh(l_ac/2)·e^{iθ_a}`, E²: `l_ac·e^{iθ_a}`).
fn corner_point(theta: f64, l_ac: f64, hyperbolic: bool) -> C64 {
    let r = if hyperbolic { (0.5 * l_ac).tanh() } else { l_ac };
    C64::from_polar(r, theta)
}

/// Placement of a sliced vertex: the face whose frame placed it and its canonical position
/// in the frame of that face's entry half-edge.
#[derive(Debug, Clone, Copy)]
struct Source {
    face: u32,
    w: C64,
}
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

/// Default first face (E², H²): a face at the centre of the domain's dual graph. The frame
/// placement accumulates one rounding per breadth-first step, each felt at distance `r` from
/// the first face by at most `sinh r` (see the module doc), so the breadth-first search starts
/// where both the chain length and `r` are smallest: double sweep of breadth-first search over
/// the faces (from the root's face to the farthest face `a`, from `a` to the farthest `b`),
/// the centre is the face minimising `max(d(a, ·), d(b, ·))` (ties: the smaller
/// `d(a, ·) + d(b, ·)`, then the smaller id). O(F). Returns `(face, corner 0)`.
fn central_corner(sm: &HalfEdgeMesh, root_halfedge: HalfedgeId) -> (FaceId, usize) {
    let nf = sm.n_faces();
    let fallback = match sm.face(root_halfedge) {
        Some(f) => (f, root_halfedge.idx() - 3 * f.idx()),
        None => (FaceId(0), 0),
    };
    if nf == 0 {
        return fallback;
    }
    let bfs = |s: usize| -> Vec<u32> {
        let mut d = vec![u32::MAX; nf];
        let mut q = VecDeque::with_capacity(nf);
        d[s] = 0;
        q.push_back(s);
        while let Some(f) = q.pop_front() {
            for k in 0..3 {
                if let Some(g) = sm.face(sm.twin(HalfedgeId((3 * f + k) as u32))) {
                    if d[g.idx()] == u32::MAX {
                        d[g.idx()] = d[f] + 1;
                        q.push_back(g.idx());
                    }
                }
            }
        }
        d
    };
    let far = |d: &[u32]| -> usize {
        let mut best = (0usize, 0u32);
        for (f, &x) in d.iter().enumerate() {
            if x != u32::MAX && x > best.1 {
                best = (f, x);
            }
        }
        best.0
    };
    let s = fallback.0.idx().min(nf - 1);
    let a = far(&bfs(s));
    let da = bfs(a);
    let b = far(&da);
    let db = bfs(b);
    let mut best = (fallback.0.idx(), u64::MAX, u64::MAX);
    for f in 0..nf {
        if da[f] == u32::MAX || db[f] == u32::MAX {
            continue;
        }
        let (r, t) = (da[f].max(db[f]) as u64, da[f] as u64 + db[f] as u64);
        if (r, t) < (best.1, best.2) {
            best = (f, r, t);
        }
    }
    (FaceId::from_idx(best.0), 0)
}

/// Isometric layout of the fundamental domain of a surface with a metric of zero discrete
/// curvature at interior vertices in the background `geometry` (flat E², hyperbolic H² of
/// curvature −1, or spherical S²), dissertation §3.1 ("isometrically embed face by face").
/// See the module doc for the placement (frames, stable at any size) and its accuracy.
///
/// `lengths` has one finite positive length per edge of `mesh` (by `EdgeId`). The surface
/// is cut by tree–cotree generators ([`generators`]), the cut graph and [`slice()`]; the result
/// must be one disk (or, for a closed genus-0 surface, stays the closed sphere, laid out
/// whole). Every face must satisfy the (certified) triangle inequality of `geometry`.
///
/// The report checks the topology of the domain and `layout_edge_length_mismatch`
/// (`max |d(layout) − l| / l` over every face side ≤ [`LayoutParams::length_tolerance`],
/// measured by `verify::layout::edge_length_mismatch` with its own distance formulas); H²
/// also `layout_inside_disk` (every point strictly inside the unit circle, decided exactly by
/// `verify::exact::unit_circle_side`). A failed check is [`LayoutError::CheckFailed`]
/// carrying the report and the [`Layout`] unless `params.policy` is lenient.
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
    let clock = std::time::Instant::now();
    let mut lap = {
        let mut last = 0.0f64;
        move || {
            let now = clock.elapsed().as_secs_f64();
            let d = now - last;
            last = now;
            d
        }
    };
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
    let t_angles = lap();
    let gens = generators_with(mesh, lengths, params.root, params.cut == DomainCut::Comb)?;
    let t_generators = lap();
    let sliced = fundamental_domain_from(mesh, &gens)?;
    let t_cut = lap();
    let sm = &sliced.mesh;
    let mut report = Report::new("layout");
    report.time("angles", t_angles);
    report.time("generators", t_generators);
    report.time("cut", t_cut);
    report.notes.extend(sliced.report.notes.iter().cloned());
    report.checks.extend(sliced.report.checks.iter().cloned());
    let hyperbolic = geometry == Geometry::Hyperbolic;
    let root_corner = || {
        let b = mesh.vertex_halfedge(gens.root);
        match mesh.face(b) {
            Some(f) => (f, b.idx() - 3 * f.idx()),
            None => (FaceId(0), 0),
        }
    };
    let (first, k0) = match params.first_face {
        Some(f) => (f, 0usize),
        None if geometry != Geometry::Spherical => central_corner(sm, mesh.vertex_halfedge(gens.root)),
        None => root_corner(),
    };
    report.time("centre", lap());
    let nv = sm.n_vertices();
    let mut visited = vec![false; nf];
    let mut entered_by = vec![None; nf];
    let mut order = Vec::with_capacity(nf);
    let mut queue = VecDeque::new();
    visited[first.idx()] = true;
    queue.push_back(first.idx());
    let mut p3 = Vec::new();
    let mut p2 = Vec::new();
    let mut placed_coords = Vec::new();
    let mut placed_frame = None;
    // per sliced vertex: the breadth-first depth of the face it was placed from (E², H²)
    let mut vdepth: Vec<u32> = Vec::new();
    let (first, k0) = if geometry == Geometry::Spherical {
        p3 = vec![[0.0f64; 3]; nv];
        let mut placed = vec![false; nv];
        let fv = sm.face_vertices(first);
        let (v0, v1, v2) = (fv[k0], fv[(k0 + 1) % 3], fv[(k0 + 2) % 3]);
        let (l0, t0) = (face_l[first.idx()], face_t[first.idx()]);
        let l = [l0[k0], l0[(k0 + 1) % 3], l0[(k0 + 2) % 3]];
        let a = [0.0, 0.0, 1.0];
        let (s, c) = l[2].sin_cos();
        let b = [s, 0.0, c];
        let c3 = place_sphere(a, b, t0[k0], l[1]).ok_or(LayoutError::Placement {
            vertex: v2.idx(),
            face: first.idx(),
            detail: "first face is degenerate".into(),
        })?;
        for (v, p) in [(v0, a), (v1, b), (v2, c3)] {
            p3[v.idx()] = p;
            placed[v.idx()] = true;
        }
        while let Some(f) = queue.pop_front() {
            order.push(FaceId::from_idx(f));
            for k in 0..3 {
                let t = sm.twin(HalfedgeId((3 * f + k) as u32));
                let Some(gf) = sm.face(t) else { continue };
                let gi = gf.idx();
                if visited[gi] {
                    continue;
                }
                visited[gi] = true;
                entered_by[gi] = Some(t);
                queue.push_back(gi);
                let j = t.idx() - 3 * gi;
                let (a, b, cv) = (sm.tail(t), sm.head(t), sm.head(sm.next(t)));
                if placed[cv.idx()] {
                    continue;
                }
                let z = place_sphere(p3[a.idx()], p3[b.idx()], face_t[gi][j], face_l[gi][(j + 1) % 3]).ok_or(
                    LayoutError::Placement { vertex: cv.idx(), face: gi, detail: "coincident points".into() },
                )?;
                p3[cv.idx()] = z;
                placed[cv.idx()] = true;
            }
        }
        (first, k0)
    } else {
        // E², H²: frames (see the module doc). `entry[f]` is the placement-frame isometry of
        // the half-edge through which face f was entered (for the first face: its corner k0).
        let mut entry = vec![Frame::IDENTITY; nf];
        let mut entry_corner = vec![0u8; nf];
        entry_corner[first.idx()] = k0 as u8;
        let mut source: Vec<Option<Source>> = vec![None; nv];
        let mut depth = vec![0u32; nf];
        // the frame of the half-edge of face f leaving corner i
        let halfedge_frame = |entry: &[Frame], entry_corner: &[u8], f: usize, i: usize| -> Frame {
            let mut fr = entry[f];
            let mut c = entry_corner[f] as usize;
            while c != i {
                // half-edge c → c+1 has length l[(c+2)%3]; turn at corner c+1
                fr = fr.compose(Frame::step(face_l[f][(c + 2) % 3], corner_turn(face_t[f][(c + 1) % 3]), hyperbolic), hyperbolic);
                c = (c + 1) % 3;
            }
            fr
        };
        {
            let fv = sm.face_vertices(first);
            let fi = first.idx();
            let (l, t) = (face_l[fi], face_t[fi]);
            let r1 = if hyperbolic { (0.5 * l[(k0 + 2) % 3]).tanh() } else { l[(k0 + 2) % 3] };
            source[fv[k0].idx()] = Some(Source { face: fi as u32, w: C64::ZERO });
            source[fv[(k0 + 1) % 3].idx()] = Some(Source { face: fi as u32, w: C64::new(r1, 0.0) });
            source[fv[(k0 + 2) % 3].idx()] =
                Some(Source { face: fi as u32, w: corner_point(t[k0], l[(k0 + 1) % 3], hyperbolic) });
        }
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
                // the twin's frame: along h by its length, then turn around
                let fh = halfedge_frame(&entry, &entry_corner, f, k);
                entry[gi] = fh.compose(Frame::step(face_l[f][(k + 2) % 3], REVERSE, hyperbolic), hyperbolic);
                depth[gi] = depth[f] + 1;
                let j = t.idx() - 3 * gi;
                entry_corner[gi] = j as u8;
                let cv = sm.head(sm.next(t));
                if source[cv.idx()].is_none() {
                    source[cv.idx()] =
                        Some(Source { face: gi as u32, w: corner_point(face_t[gi][j], face_l[gi][(j + 1) % 3], hyperbolic) });
                }
            }
        }
        // Default (E², H²): the output frame puts the tree root at the origin with its next corner
        // on the positive real axis (the base point of the fundamental group; the deck
        // transformations stay small). Its frame is the inverse of the root half-edge's
        // placement frame, composed with each face frame *before* a point is evaluated, so
        // no f64 point is moved (a point near the unit circle would lose ε/(1 − |z|)).
        let (normalise, out_first) = if params.first_face.is_none() {
            let (rf, rk) = root_corner();
            if visited.get(rf.idx()).copied().unwrap_or(false) {
                (Some(halfedge_frame(&entry, &entry_corner, rf.idx(), rk).inverse(hyperbolic)), (rf, rk))
            } else {
                (None, (first, k0))
            }
        } else {
            (None, (first, k0))
        };
        let n = normalise.unwrap_or(Frame::IDENTITY);
        let out_entry: Vec<Frame> = match normalise {
            Some(n) => entry.iter().map(|&e| n.compose(e, hyperbolic)).collect(),
            None => Vec::new(),
        };
        p2 = vec![C64::ZERO; nv];
        let keep_placed = hyperbolic && normalise.is_some();
        // the output frame adds the chain to the root face (the checked frame is the
        // placement frame when kept, else the output one)
        let extra = if normalise.is_some() && !keep_placed { depth[out_first.0.idx()] } else { 0 };
        vdepth = source.iter().map(|s| s.map(|s| depth[s.face as usize] + extra).unwrap_or(0)).collect();
        let mut placed_p = if keep_placed { vec![C64::ZERO; nv] } else { Vec::new() };
        for (v, s) in source.iter().enumerate() {
            let Some(s) = s else { continue };
            let fi = s.face as usize;
            if normalise.is_some() {
                if keep_placed {
                    placed_p[v] = entry[fi].apply(s.w, hyperbolic);
                }
                p2[v] = out_entry[fi].apply(s.w, hyperbolic);
            } else {
                p2[v] = entry[fi].apply(s.w, hyperbolic);
            }
            let z = p2[v];
            if !(z.re.is_finite() && z.im.is_finite()) {
                return Err(LayoutError::Placement { vertex: v, face: fi, detail: "non-finite position".into() });
            }
        }
        if normalise.is_some() {
            // the root's face exactly in its standard position (root at the origin, the next
            // corner on the positive real axis)
            let (rf, rk) = (out_first.0.idx(), out_first.1);
            let fv = sm.face_vertices(out_first.0);
            let (l, t) = (face_l[rf], face_t[rf]);
            let r1 = if hyperbolic { (0.5 * l[(rk + 2) % 3]).tanh() } else { l[(rk + 2) % 3] };
            p2[fv[rk].idx()] = C64::ZERO;
            p2[fv[(rk + 1) % 3].idx()] = C64::new(r1, 0.0);
            p2[fv[(rk + 2) % 3].idx()] = corner_point(t[rk], l[(rk + 1) % 3], hyperbolic);
        }
        if keep_placed {
            // coords = rot·(z − p)/(1 − p̄ z) of the placement-frame points
            let p = -(n.b / n.a);
            let rot = (n.a / n.a.conj()).unit();
            placed_frame = Some((from_c(p), from_c(rot)));
            placed_coords = placed_p.iter().map(|&z| from_c(z)).collect();
        }
        out_first
    };
    report.time("placement", lap());
    let unreached = visited.iter().filter(|&&v| !v).count();
    if unreached > 0 {
        return Err(LayoutError::NotReached(unreached));
    }
    // edge-length check (verify, its own distance formulas) over every face side
    let coords: Vec<[f64; 2]> = p2.iter().map(|&z| from_c(z)).collect();
    let placement = match geometry {
        Geometry::Euclidean => verify::layout::Placement::Plane(&coords),
        Geometry::Hyperbolic => verify::layout::Placement::Disk(&coords),
        Geometry::Spherical => verify::layout::Placement::Sphere(&p3),
    };
    let mm = match geometry {
        // the same figure, each point's radius computed once
        Geometry::Hyperbolic => verify::layout::disk_edge_length_mismatches(&coords, &sliced.triangles, &face_l, &[]).raw,
        _ => verify::layout::edge_length_mismatch(placement, &sliced.triangles, &face_l),
    };
    // H² placed from a central face: the layout's accuracy is that of the placement frame; the
    // root frame is the same face frames moved by one isometry before evaluation, but its f64
    // points far from the root (the far side of a long domain, e.g. a disk with 4 slits, within
    // 1e-5 of the circle) resolve a short side only to ε/(1 − |z|) (3.3e-9 relative on a
    // 0.016-long side of face.off with 4 slits, 5e-11 absolute), whatever the frames' accuracy;
    // that figure is a measurement, the check is the placement frame's
    // the checked figure: each side's mismatch beyond the f64 resolution of its end points
    // (`LAYOUT_RESOLUTION_ULPS`), relative to the side — see the constant. verify measures the
    // checked frame's raw and resolved mismatch and the worst side in units of the allowance's
    // scale in one pass over the sides
    let (placed_mm, resolved) = if hyperbolic {
        let placed = placed_coords.len() == coords.len();
        let pc: &[[f64; 2]] = if placed { &placed_coords } else { &coords };
        let ulps: Vec<f64> = vdepth.iter().map(|&d| LAYOUT_RESOLUTION_ULPS + LAYOUT_FRAME_ULPS_PER_STEP * d as f64).collect();
        let dm = verify::layout::disk_edge_length_mismatches(pc, &sliced.triangles, &face_l, &ulps);
        let r = dm.resolved;
        report.measure("layout_resolved_rel_length_mismatch", r.max_rel, "max over face sides of max(0, |d - l| - eps (u_a sinh r_a + u_b sinh r_b)) / l in the checked frame, u = 16 + 4 x breadth-first depth (the checked figure)");
        report.measure("layout_max_depth", vdepth.iter().copied().max().unwrap_or(0) as f64, "largest breadth-first depth of a vertex's placing face (frame chain length)");
        // the same sides in units of the allowance's scale, eps (sinh r_a + sinh r_b)
        report.measure("layout_mismatch_in_resolution_units", dm.max_units, "max over face sides of |d - l| / (eps (sinh r_a + sinh r_b)) in the checked frame (the allowance is 16 + 4 x depth per end point)");
        (placed.then_some(dm.raw), Some(r))
    } else {
        (None, None)
    };
    let checked = resolved.as_ref().or(placed_mm.as_ref()).unwrap_or(&mm);
    report.push_check(checked.check(params.length_tolerance).because(
        "f64 frames: each face frame is its parent's times one exact local isometry, so the rounding \
         (~1e-16 per step) only adds up along the breadth-first chain, felt at distance r by at most sinh r; \
         measured 1.8e-11 / 4.7e-11 / 1.6e-10 relative on eight.off refined to 49k / 196k / 786k vertices \
         and 3.8e-10 on the genus-3 surface at 110k; 1e-9 relative is the accuracy the layout promises at any size \
         (H²: measured in the placement frame, central face at the origin, each side's mismatch beyond 16 eps (sinh r_a + sinh r_b), \
         the f64 resolution of its end points: a side of 1e-6 at |z| = 0.98 cannot be resolved to 1e-9 relative by any f64 chart)",
    ));
    if let Some(pm) = &placed_mm {
        report.measure("layout_root_frame_rel_length_mismatch", mm.max_rel, "max |d - l| / l of the root-frame (output) coordinates");
        report.measure("layout_placement_frame_rel_length_mismatch", pm.max_rel, "max |d - l| / l of the placement-frame coordinates (checked)");
    }
    report.measure("layout_max_abs_length_mismatch", mm.max_abs, "max |d(layout) - l| over every face side (metric units)");
    report.measure("layout_max_rel_length_mismatch", mm.max_rel, "max |d(layout) - l| / l over every face side");
    if hyperbolic {
        let outside = coords
            .iter()
            .filter(|&&z| verify::exact::unit_circle_side(z) != Some(verify::exact::Sign::Negative))
            .count();
        let rmax = coords.iter().map(|&z| to_c(z).abs()).fold(0.0, f64::max);
        report.push_check(
            Check::at_most(
                "layout_inside_disk",
                outside as f64,
                0.0,
                format!("points not strictly inside the unit circle (exact); max |z| = {rmax:.17}"),
            )
            .because("a Poincaré-disk layout has every point strictly inside the unit circle (exact predicate, count must be 0)"),
        );
        report.measure("layout_max_abs_z", rmax, "largest |z| of the output (root) frame");
        if !placed_coords.is_empty() {
            let r = placed_coords.iter().map(|&z| to_c(z).abs()).fold(0.0, f64::max);
            report.measure("layout_placement_max_abs_z", r, "largest |z| of the placement frame (central face at the origin)");
        }
    }
    report.time("checks", lap());
    report.note(format!(
        "{} faces placed from face {} in {:?} geometry; {} domain vertices",
        order.len(),
        order.first().map(|f| f.idx()).unwrap_or(0),
        geometry,
        nv
    ));
    report.lenient = params.policy == CheckPolicy::Lenient;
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
        max_length_mismatch: mm.max_abs,
        max_relative_length_mismatch: mm.max_rel,
    };
    match report.gate(lay, params.policy) {
        Ok(lay) => Ok((lay, report)),
        Err(f) => Err(LayoutError::CheckFailed(f)),
    }
}

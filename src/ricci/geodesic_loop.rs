//! The closed geodesic homotopic to an edge loop (dissertation §4.4.3, Alg. 5 "Hyperbolic
//! Geodesic"): one-ring charts along the loop glued by Möbius maps, the holonomy of the loop
//! and its axis.
//!
//! For the loop `h_0, …, h_{n−1}` (vertices `v_k = tail(h_k)`):
//! 1. every `v_k` gets a chart `τ_k` of its one-ring: `v_k` at the origin, `h_k` along the
//!    positive real axis, the neighbours at the cumulative corner angles counter-clockwise
//!    (at hyperbolic distance `l`: `tanh(l/2)·e^{iα}` in the Poincaré disk, curvature −1; at
//!    `l·e^{iα}` in E²);
//! 2. `φ_k` is the isometry mapping chart `k+1` onto chart `k` along their common edge
//!    (`τ_{k+1}(v_{k+1}) ↦ τ_k(v_{k+1})`, `τ_{k+1}(v_k) ↦ τ_k(v_k)`); the angle of `v_k`
//!    in chart `k+1` is measured counter-clockwise from `h_{k+1}` to `twin(h_k)`, i.e. on the
//!    left of the loop (a full turn at a U-turn), so the charts develop the loop pushed to
//!    its left;
//! 3. the holonomy `φ = φ_0 ∘ φ_1 ∘ ⋯ ∘ φ_{n−1}` maps the chart of `v_0` at the end of the
//!    loop onto its position at the start: a deck transformation of the class of the loop;
//! 4. for a hyperbolic metric `φ` is hyperbolic; its axis (through the fixed points
//!    `φ^{±∞}(0)`) is a lift of the unique closed geodesic freely homotopic to the loop, and
//!    its length is the translation length `2·acosh(|tr φ|/2)` (trace of `φ` normalised to
//!    det 1).
//!
//! Only the metric and the loop are used (no layout), so the result cross-checks the Fuchsian
//! generators of [`super::fuchsian::deck_group`]: for a tree–cotree loop both must give the
//! same trace and translation length.
//!
//! The geodesic itself is traced on the surface by clipping one period of the axis against
//! the developed chart faces in the Klein model (where it is straight): [`GeodesicLoop::path`]
//! with its [`GeodesicLoop::coverage`]. The closed geodesic often leaves the one-rings of an
//! edge loop (a tree–cotree loop is far from geodesic); [`super::cover::geodesic_path`] traces
//! it through the tiles of the universal cover instead.
use super::fuchsian::{axis, disk_two_point, from_c, plane_two_point, rigid, rigid_parts, su11_projection, Axis, Mobius, MobiusKind, C64};
use crate::hyperbolic::cosine_law::{angles_from_lengths, CosineLawError, Geometry};
use crate::report::{Check, Report};
use crate::topology::loops::{check_loop, loop_length};
use crate::topology::TopologyError;
use crate::{HalfEdgeMesh, HalfedgeId, VertexId};
use std::f64::consts::TAU;
use thiserror::Error;

/// Errors of [`geodesic_loop`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeodesicLoopError {
    /// A check of the result failed: the full report and the result (see
    /// [`crate::report`] for the policy; `CheckPolicy::Lenient` returns `Ok` instead).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// The loop is empty, not closed, or names a half-edge that does not exist.
    #[error(transparent)]
    Loop(#[from] TopologyError),
    /// Only E² and H² metrics have one-ring charts in the plane / disk.
    #[error("geodesic loops need a Euclidean or hyperbolic metric, not {0:?}")]
    Geometry(Geometry),
    /// The metric does not have one finite positive length per edge.
    #[error("expected {expected} finite positive edge lengths; edge {edge} is {value}")]
    BadLength {
        /// Number of edges.
        expected: usize,
        /// First offending edge (or the count given, when the count is wrong).
        edge: usize,
        /// Its value (NaN when the count is wrong).
        value: f64,
    },
    /// A face of a one-ring is not a valid triangle of the geometry.
    #[error("face {face}: {source}")]
    Face {
        /// The face.
        face: usize,
        /// Why its lengths were refused.
        source: CosineLawError,
    },
    /// Two consecutive charts could not be glued (a zero-length edge or a point rounded out
    /// of the disk) at the given loop position.
    #[error("one-ring charts {0} and {0}+1 of the loop could not be glued (degenerate edge)")]
    Degenerate(usize),
    /// A loop vertex lies on the boundary, so its one-ring is not a full disk chart.
    #[error("loop vertex {0} is on the boundary; its one-ring chart is not a disk")]
    BoundaryVertex(usize),
}

/// Parameters of [`geodesic_loop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeodesicLoopParams {
    /// Tolerance on `|Σθ − 2π|` at the loop vertices (radians): the charts are isometric
    /// only where the curvature vanishes.
    pub curvature_tolerance: f64,
    /// What a failed check does (see [`crate::report`]).
    pub policy: crate::report::CheckPolicy,
}

impl Default for GeodesicLoopParams {
    fn default() -> Self {
        GeodesicLoopParams { curvature_tolerance: 1e-8, policy: crate::report::CheckPolicy::Gate }
    }
}

/// The one-ring chart of one loop vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct OneRingChart {
    /// The centre vertex (at the origin of the chart).
    pub center: VertexId,
    /// Each outgoing half-edge (counter-clockwise from the loop's outgoing half-edge) and the
    /// chart position of its head.
    pub neighbors: Vec<(HalfedgeId, [f64; 2])>,
    /// The map from this chart into the frame of chart 0 (`φ_0 ∘ ⋯ ∘ φ_{k−1}`).
    pub to_start: Mobius,
}

/// The holonomy of a closed edge loop and the closed geodesic in its free homotopy class.
#[derive(Debug, Clone, PartialEq)]
pub struct GeodesicLoop {
    /// The background geometry.
    pub geometry: Geometry,
    /// The holonomy `φ_0 ∘ ⋯ ∘ φ_{n−1}` (H²: normalised to det 1; E²: `z ↦ e^{iψ}z + t`).
    pub holonomy: Mobius,
    /// Real part of the normalised trace.
    pub trace: f64,
    /// Certified type of the holonomy ([`Mobius::classify`] of its exact SU(1,1) form in H²);
    /// hyperbolic for any non-contractible loop of a hyperbolic metric. E²: parabolic (a
    /// translation) when `|rotation| ≤ 1e-12`, elliptic otherwise (a tolerance decision).
    pub kind: MobiusKind,
    /// Length of the closed geodesic: H² `2·acosh(|tr|/2)`, E² `|t|`.
    pub length: f64,
    /// Length of the edge loop itself (never less than `length`, up to rounding).
    pub edge_loop_length: f64,
    /// H²: the axis of the holonomy in the frame of chart 0 (a lift of the geodesic).
    pub axis: Option<Axis>,
    /// E²: the translation `t`; H²: `[0, 0]`.
    pub translation: [f64; 2],
    /// E²: the rotation ψ of the holonomy (0 on a flat surface); H²: 0.
    pub rotation: f64,
    /// Loop vertices `v_0, …, v_n = v_0` developed into the frame of chart 0.
    pub developed: Vec<[f64; 2]>,
    /// The one-ring charts, one per loop vertex.
    pub charts: Vec<OneRingChart>,
    /// The closed geodesic on the surface, as far as it runs through the one-ring charts:
    /// one period of the axis (H²; E²: the line through `v_0` along the translation) clipped
    /// against the developed chart faces, in order along the geodesic.
    pub path: Vec<GeodesicSegment>,
    /// Fraction of the geodesic's length covered by [`GeodesicLoop::path`] (1 when the
    /// geodesic stays inside the one-rings of the loop vertices).
    pub coverage: f64,
}

/// A piece of a closed geodesic inside one face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeodesicSegment {
    /// The face.
    pub face: crate::FaceId,
    /// Entry point, barycentric in the face's corner order. H²: hyperboloid barycentrics
    /// (the point is `Σ μ_i V_i` normalised onto the hyperboloid, `V_i` the corners; invariant
    /// under isometries, and the geodesic is straight in them); E²: ordinary barycentrics.
    pub from: [f64; 3],
    /// Exit point, same convention.
    pub to: [f64; 3],
    /// Arclength along the geodesic at the entry, from the start of the period.
    pub start: f64,
    /// Arclength at the exit.
    pub end: f64,
}

/// Hyperbolic geodesic homotopic to an edge loop (dissertation Alg. 5): holonomy of the
/// one-ring charts of the loop vertices glued by Möbius maps, its translation length and its
/// axis (see the module doc for the construction). `geometry` is
/// [`Geometry::Hyperbolic`] (the Alg. 5 case) or [`Geometry::Euclidean`] (flat surfaces: the
/// holonomy is a translation whose length is that of the closed geodesics of the class).
///
/// `lengths` is the metric per `EdgeId`; `lp` a closed loop of half-edges (head to tail,
/// cyclically), through interior vertices. The report checks `loop_vertex_curvature`
/// (`max |Σθ − 2π|` at the loop vertices), H² `holonomy_certified_hyperbolic` and
/// `geodesic_not_longer_than_loop` (`length ≤ edge_loop_length·(1 + 1e-12)`).
pub fn geodesic_loop(
    mesh: &HalfEdgeMesh,
    lengths: &[f64],
    lp: &[HalfedgeId],
    geometry: Geometry,
    params: &GeodesicLoopParams,
) -> Result<(GeodesicLoop, Report), GeodesicLoopError> {
    if geometry == Geometry::Spherical {
        return Err(GeodesicLoopError::Geometry(geometry));
    }
    let ne = mesh.n_edges();
    if lengths.len() != ne {
        return Err(GeodesicLoopError::BadLength { expected: ne, edge: lengths.len(), value: f64::NAN });
    }
    if let Some((e, &v)) = lengths.iter().enumerate().find(|(_, l)| !(l.is_finite() && **l > 0.0)) {
        return Err(GeodesicLoopError::BadLength { expected: ne, edge: e, value: v });
    }
    check_loop(mesh, lp, 0)?;
    let n = lp.len();
    let angle_at = |o: HalfedgeId| -> Result<f64, GeodesicLoopError> {
        // angle at tail(o) in face(o); o = 3f + k is corner k
        let Some(f) = mesh.face(o) else { return Ok(0.0) };
        let fi = f.idx();
        let e = |k: usize| mesh.edge(HalfedgeId((3 * fi + k) as u32)).idx();
        let l = [lengths[e(1)], lengths[e(2)], lengths[e(0)]];
        let t = angles_from_lengths(geometry, l).map_err(|source| GeodesicLoopError::Face { face: fi, source })?;
        Ok(t[o.idx() - 3 * fi])
    };
    let to_point = |l: f64, alpha: f64| -> C64 {
        match geometry {
            Geometry::Hyperbolic => C64::from_polar((0.5 * l).tanh(), alpha),
            _ => C64::from_polar(l, alpha),
        }
    };
    let mut charts: Vec<OneRingChart> = Vec::with_capacity(n);
    // chart positions of v_{k+1} (along h_k) and of v_{k-1} (along twin(h_{k-1}))
    let mut pos_next = Vec::with_capacity(n);
    let mut pos_prev = Vec::with_capacity(n);
    let mut worst_k = 0.0f64;
    for k in 0..n {
        let h = lp[k];
        let v = mesh.tail(h);
        if mesh.is_boundary_vertex(v) {
            return Err(GeodesicLoopError::BoundaryVertex(v.idx()));
        }
        let back = mesh.twin(lp[(k + n - 1) % n]);
        let mut neighbors = Vec::new();
        let mut alpha = 0.0f64;
        let mut o = h;
        let mut prev_pos = None;
        for _ in 0..mesh.n_halfedges() {
            let l = lengths[mesh.edge(o).idx()];
            let z = to_point(l, alpha);
            if o == back && o != h {
                prev_pos = Some(z);
            }
            neighbors.push((o, from_c(z)));
            alpha += angle_at(o)?;
            o = mesh.twin(mesh.prev(o));
            if o == h {
                break;
            }
        }
        worst_k = worst_k.max((alpha - TAU).abs());
        if back == h {
            // U-turn: v_{k-1} = v_{k+1}, reached after the full turn
            prev_pos = Some(to_point(lengths[mesh.edge(h).idx()], alpha));
        }
        let Some(pp) = prev_pos else {
            return Err(TopologyError::NotClosed {
                index: 0,
                position: k,
                detail: "incoming half-edge not found around its head".into(),
            }
            .into());
        };
        pos_next.push(to_point(lengths[mesh.edge(h).idx()], 0.0));
        pos_prev.push(pp);
        charts.push(OneRingChart { center: v, neighbors, to_start: Mobius::IDENTITY });
    }
    // glue: phi_k maps chart k+1 to chart k
    let origin = C64::new(0.0, 0.0);
    let mut acc = Mobius::IDENTITY;
    let mut developed = vec![from_c(origin)];
    for k in 0..n {
        charts[k].to_start = acc;
        let k1 = (k + 1) % n;
        let phi = match geometry {
            Geometry::Hyperbolic => disk_two_point(origin, pos_prev[k1], pos_next[k], origin),
            _ => plane_two_point(origin, pos_prev[k1], pos_next[k], origin),
        }
        .ok_or(GeodesicLoopError::Degenerate(k))?;
        acc = acc.compose(&phi);
        developed.push(from_c(acc.apply_c64(origin)));
    }
    let edge_loop_length = loop_length(mesh, lp, lengths);
    let mut report = Report::new("geodesic_loop");
    report.measure("loop_vertex_curvature_library", worst_k, "max |angle sum - 2pi| at the loop vertices, this module's angles");
    // the angle sums re-derived by the independent checker (its own half-angle formulas)
    let lambda = if geometry == Geometry::Hyperbolic { -1.0 } else { 0.0 };
    let mut worst_v = 0.0f64;
    for &h in lp {
        let v = mesh.tail(h);
        let mut sum = 0.0f64;
        let mut bad = false;
        for o in mesh.outgoing(v) {
            let Some(f) = mesh.face(o) else { continue };
            let fi = f.idx();
            let e = |k: usize| mesh.edge(HalfedgeId((3 * fi + k) as u32)).idx();
            match verify::gauss_bonnet::corner_angles([lengths[e(1)], lengths[e(2)], lengths[e(0)]], lambda) {
                Some(t) => sum += t[o.idx() - 3 * fi],
                None => bad = true,
            }
        }
        let k = if bad { verify::UNBOUNDED } else { (sum - TAU).abs() };
        if k > worst_v || k.is_nan() {
            worst_v = k;
        }
    }
    report.push_check(Check::at_most(
        "loop_vertex_curvature",
        if worst_v.is_finite() { worst_v } else { verify::UNBOUNDED },
        params.curvature_tolerance,
        "max |angle sum - 2pi| at the loop vertices (radians, verify's angles)",
    ).because("the one-ring charts glue isometrically only at flat vertices; the Ricci flow reaches 1e-11 or better, 1e-8 leaves room for a caller's metric"));
    let gl = match geometry {
        Geometry::Hyperbolic => {
            let hol = su11_projection(&acc).ok_or(GeodesicLoopError::Degenerate(n))?;
            let kind = hol.classify().kind;
            let length = super::fuchsian::translation_length(&hol);
            // verify's own exact |tr|^2 > 4|det| decision on the stored matrix
            let mut c = verify::fuchsian::generators_hyperbolic(&[super::fuchsian::to_pairs(&hol)]);
            c.name = "holonomy_certified_hyperbolic".into();
            c.detail = format!("{}; this module's classification: {kind:?}, tr = {:.17}", c.detail, hol.trace().re);
            report.push_check(c.because("a non-trivial closed loop of a hyperbolic surface has hyperbolic holonomy (exact decision, 0 or 1)"));
            GeodesicLoop {
                geometry,
                holonomy: hol,
                trace: hol.trace().re,
                kind,
                length,
                edge_loop_length,
                axis: axis(&hol),
                translation: [0.0, 0.0],
                rotation: 0.0,
                developed,
                charts,
                path: vec![],
                coverage: 0.0,
            }
        }
        _ => {
            let (rot, t) = rigid_parts(&acc);
            let hol = rigid(rot, t).ok_or(GeodesicLoopError::Degenerate(n))?;
            let nrm = hol;
            GeodesicLoop {
                geometry,
                holonomy: hol,
                trace: nrm.trace().re,
                kind: if rot.arg().abs() <= 1e-12 { MobiusKind::Parabolic } else { MobiusKind::Elliptic },
                length: t.abs(),
                edge_loop_length,
                axis: None,
                translation: from_c(t),
                rotation: rot.arg(),
                developed,
                charts,
                path: vec![],
                coverage: 0.0,
            }
        }
    };
    let (path, coverage) = surface_trace(mesh, &gl);
    let gl = GeodesicLoop { path, coverage, ..gl };
    report.note(format!(
        "geodesic traced through {} face pieces, covering {:.1}% of its length within the one-ring charts",
        gl.path.len(),
        100.0 * gl.coverage
    ));
    report.push_check(Check::at_most(
        "geodesic_not_longer_than_loop",
        (gl.length - gl.edge_loop_length * (1.0 + 1e-12)).max(0.0),
        0.0,
        format!("geodesic length {:.12} vs edge loop length {:.12}", gl.length, gl.edge_loop_length),
    ).because("the closed geodesic is the shortest curve in its free homotopy class; 1e-12 relative absorbs the rounding of the two lengths"));
    report.note(format!("{n} one-ring charts glued"));
    report.lenient = params.policy == crate::report::CheckPolicy::Lenient;
    match report.gate(gl, params.policy) {
        Ok(gl) => Ok((gl, report)),
        Err(f) => Err(GeodesicLoopError::CheckFailed(f)),
    }
}

/// A face developed into a model plane: `pts[i]` is the position (Poincaré disk for H², the
/// plane for E²) of face corner `(corner0 + i) % 3`, counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DevelopedFace {
    pub(crate) face: crate::FaceId,
    pub(crate) corner0: usize,
    pub(crate) pts: [C64; 3],
}

/// One period of the geodesic line `p → q` clipped against developed faces, in order along
/// the line, without overlaps. H² (`hyper`): `p`, `q` are the ideal endpoints (repelling,
/// attracting) of an axis, clipping is done in the Klein model (where the line and the faces'
/// sides are straight), the period starts at the foot of the perpendicular from the origin and
/// has length `total`; barycentric coordinates are hyperboloid ones (`X ∝ Σ μ_i V_i`, `V_i`
/// the corners on the hyperboloid), invariant under isometries. E²: the segment from `p` to
/// `q` (`total = |q − p|`), ordinary barycentrics. Returns the pieces and the covered
/// fraction of `total`.
pub(crate) fn clip_line(faces: &[DevelopedFace], hyper: bool, p: C64, q: C64, total: f64) -> (Vec<GeodesicSegment>, f64) {
    let d = q - p;
    if !(total > 0.0 && total.is_finite()) || d.abs() == 0.0 || !d.is_finite() {
        return (vec![], 0.0);
    }
    let lam = |t: f64| if hyper { 0.5 * (t / (1.0 - t)).ln() } else { t * total };
    let t_of = |l: f64| if hyper { 1.0 / (1.0 + (-2.0 * l).exp()) } else { l / total };
    let t0 = if hyper { (-(p.dot(d)) / d.norm_sqr()).clamp(1e-300, 1.0 - 1e-16) } else { 0.0 };
    let (l0, l1) = (lam(t0), lam(t0) + total);
    struct Piece {
        la: f64,
        lb: f64,
        tri: [C64; 3],
        f: DevelopedFace,
    }
    let mut pieces: Vec<Piece> = Vec::new();
    for f in faces {
        let tri: [C64; 3] = if hyper { f.pts.map(crate::hyperbolic::to_klein) } else { f.pts };
        if !tri.iter().all(|z| z.is_finite()) || (tri[1] - tri[0]).cross(tri[2] - tri[0]) <= 0.0 {
            continue;
        }
        // Cyrus–Beck clipping of X(t) = p + t d, t ∈ [0, 1], against the triangle
        let (mut ta, mut tb) = (0.0f64, 1.0f64);
        let mut empty = false;
        for e in 0..3 {
            let (u, v) = (tri[e], tri[(e + 1) % 3]);
            let edge = v - u;
            let c0 = edge.cross(p - u);
            let c1 = edge.cross(d);
            if c1 == 0.0 {
                empty |= c0 < 0.0;
            } else if c1 > 0.0 {
                ta = ta.max(-c0 / c1);
            } else {
                tb = tb.min(-c0 / c1);
            }
        }
        if empty || !(tb > ta) {
            continue;
        }
        let (la, lb) = (lam(ta), lam(tb));
        if lb <= l0 || la >= l1 {
            continue;
        }
        pieces.push(Piece { la, lb, tri, f: *f });
    }
    pieces.sort_by(|x, y| x.la.total_cmp(&y.la));
    let bary = |pc: &Piece, l: f64| -> [f64; 3] {
        let x = p + d.scale(t_of(l));
        let tri = pc.tri;
        let area = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
        let mut w = [
            (tri[2] - tri[1]).cross(x - tri[1]) / area,
            (tri[0] - tri[2]).cross(x - tri[2]) / area,
            (tri[1] - tri[0]).cross(x - tri[0]) / area,
        ];
        if hyper {
            // Klein affine weights to hyperboloid weights: μ_i ∝ w_i √(1 − |k_i|²)
            for i in 0..3 {
                w[i] *= (1.0 - tri[i].norm_sqr()).max(0.0).sqrt();
            }
            let s = w[0] + w[1] + w[2];
            if s != 0.0 {
                for x in w.iter_mut() {
                    *x /= s;
                }
            }
        }
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[(pc.f.corner0 + i) % 3] = w[i];
        }
        out
    };
    let mut out = Vec::new();
    let mut reach = l0;
    let mut covered = 0.0;
    for pc in &pieces {
        let (s0, s1) = (pc.la.max(reach), pc.lb.min(l1));
        if s1 <= s0 + 1e-13 * total {
            continue;
        }
        covered += s1 - s0;
        out.push(GeodesicSegment { face: pc.f.face, from: bary(pc, s0), to: bary(pc, s1), start: s0 - l0, end: s1 - l0 });
        reach = s1;
    }
    (out, (covered / total).clamp(0.0, 1.0))
}

/// The developed chart faces of a geodesic loop (charts 0..n, chart 0 again through the
/// holonomy, and chart n−1 pulled back by its inverse) clipped by [`clip_line`].
fn surface_trace(mesh: &HalfEdgeMesh, gl: &GeodesicLoop) -> (Vec<GeodesicSegment>, f64) {
    let hyper = gl.geometry == Geometry::Hyperbolic;
    let (p, q) = if hyper {
        match gl.axis {
            Some(a) => (C64::new(a.repelling[0], a.repelling[1]), C64::new(a.attracting[0], a.attracting[1])),
            None => return (vec![], 0.0),
        }
    } else {
        (C64::ZERO, C64::new(gl.translation[0], gl.translation[1]))
    };
    let n = gl.charts.len();
    let mut frames: Vec<(usize, Mobius)> = (0..n).map(|k| (k, gl.charts[k].to_start)).collect();
    if n > 0 {
        frames.push((0, gl.holonomy));
        frames.push((n - 1, gl.holonomy.inverse().compose(&gl.charts[n - 1].to_start)));
    }
    let mut faces = Vec::new();
    for (k, m) in frames {
        let ch = &gl.charts[k];
        let c0 = m.apply_c64(C64::ZERO);
        let m_nb = ch.neighbors.len();
        for j in 0..m_nb {
            let (o, a) = ch.neighbors[j];
            let b = ch.neighbors[(j + 1) % m_nb].1;
            let Some(f) = mesh.face(o) else { continue };
            let pa = m.apply_c64(C64::new(a[0], a[1]));
            let pb = m.apply_c64(C64::new(b[0], b[1]));
            faces.push(DevelopedFace { face: f, corner0: o.idx() - 3 * f.idx(), pts: [c0, pa, pb] });
        }
    }
    clip_line(&faces, hyper, p, q, gl.length)
}

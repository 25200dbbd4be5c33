//! Closed geodesics traced on the mesh (dissertation §4.4.3, Alg. 5 "geodesic loop": the
//! unique geodesic in a free homotopy class is the projection of the axis of its holonomy).
//!
//! **Charts.** The fundamental domain is laid out in the Poincaré disk
//! ([`crate::ricci::layout::Layout::coords`], root frame) and every face of the mesh has one
//! copy there. A *chart* `T` (a disk automorphism) places a lift of face `f` at `T(D_f)`,
//! `D_f` its domain copy. Walking from face `f` to `g = face(twin h)` keeps `T` unless `h`
//! lies on the cut graph, where it becomes `T·P(h)` with `P(h)` the side pairing crossed
//! (the same convention as [`crate::ricci::fuchsian::loop_deck_transformation`]).
//!
//! **Tracing.** The axis of a hyperbolic deck element `A` (repelling → attracting fixed
//! point, in the root frame) is a fixed line of the cover. The walk works in each face's
//! **own frame** ([`Charts::local_corners`]: the face laid out from its three lengths near the
//! origin), carrying the high-precision *cover chart* (own frame → cover) as the product of
//! the start face's frame ([`Charts::face_frame_hp`]) and the local transitions crossed; the
//! axis' end points (high precision) are pulled back by it once per face. In the Klein model
//! (Eq. 4.6) hyperbolic triangles are straight and the line is the chord between its ideal
//! end points (which the Klein map fixes), so where it leaves the face is decided by the
//! **exact orientation** of the face corners relative to the chord (`crate::exact::orient2d`;
//! a corner exactly on the chord counts as left, a consistent symbolic perturbation). The
//! next face is entered through the twin half-edge, whose two corner signs are carried over
//! (not recomputed), so the walk is combinatorially consistent on both sides of every edge;
//! only the new corner is classified in the new frame. Crossing points are stored as
//! hyperbolic arc-length fractions along the crossed side (chart independent). The walk
//! starts at the face containing the point of the axis closest to the origin (located by
//! walking the straight Klein chord from the first face), restarts from the best-conditioned
//! face of one period, and stops when it crosses its first side again after one translation
//! length; it is then walked once more along the axis of the holonomy of the loop of faces
//! just walked, read from the local transitions (see [`trace_holonomy_hp`]).
//!
//! **Precision** (issue 11): a domain vertex at hyperbolic distance `r` from the root lies
//! within `δ ≈ 2e^{−r}` of the unit circle, where its f64 coordinates fix it only to `ε/δ`
//! (and the Klein model to `ε/δ²`); deciding crossings there bent face.off's long curves by
//! up to 1.4e-4 rad (tests/pants.rs, the planted root-frame route). In own frames every face
//! is resolved to `ε`. Deck elements far from the root (entries `~e^d`) are kept unrounded
//! ([`TracedGeodesic::deck_hp`], [`TracedGeodesic::holonomy_hp`]) where the pants lifts are
//! built from them, and the word's holonomy (a product of side pairings, each exact at the
//! faces it was fitted to but felt at the walk amplified by `e^d`) is replaced for the second
//! walk by the loop's own holonomy from the local transitions.
use super::PantsError;
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::cosine_law::Geometry;
use crate::hyperbolic::poincare::{distance, to_klein};
use crate::hyperbolic::{Mobius, MobiusKind, C64};
use crate::ricci::fuchsian::{hp_from, hp_mul, hp_round, DeckGroup, HpMatrix};
use crate::ricci::layout::Layout;
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId};

mod charts;
pub use charts::{Charts, FrameDiagnostics};

/// The point at hyperbolic fraction `s` of the geodesic segment from `z` to `w` (Poincaré).
pub fn point_at(z: C64, w: C64, s: f64) -> C64 {
    let u = (w - z) / (C64::ONE - z.conj() * w);
    let r = u.abs();
    if r == 0.0 || !(r < 1.0) {
        return z;
    }
    let d = 2.0 * r.atanh();
    let v = u.scale((0.5 * s * d).tanh() / r);
    (v + z) / (C64::ONE + z.conj() * v)
}

/// Face `f`'s corners in its own frame (see [`Charts::local_corners`]).
fn local_corners(layout: &Layout, f: usize) -> Result<[C64; 3], PantsError> {
    let mesh = &layout.mesh;
    let len = |k: usize| layout.lengths[mesh.edge(HalfedgeId::from_idx(3 * f + k)).idx()];
    let (l01, l12, l20) = (len(0), len(1), len(2));
    let t = crate::hyperbolic::cosine_law::angles_from_lengths(Geometry::Hyperbolic, [l12, l20, l01])
        .map_err(|e| PantsError::Unsupported(format!("face {f}: {e}")))?;
    let c2 = C64::new(t[0].cos(), t[0].sin()).scale((0.5 * l20).tanh());
    Ok([C64::ZERO, C64::new((0.5 * l01).tanh(), 0.0), c2])
}

fn sign_left(s: Sign) -> bool {
    s != Sign::Negative
}

pub(crate) fn klein_of(z: C64) -> [f64; 2] {
    let k = to_klein(z);
    [k.re, k.im]
}

pub(crate) fn kpoint_to_poincare(k: [f64; 2]) -> C64 {
    let n = (k[0] * k[0] + k[1] * k[1]).min(1.0);
    C64::new(k[0], k[1]).scale(1.0 / (1.0 + (1.0 - n).sqrt()))
}

pub(crate) fn orient_value(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// One piece of a traced geodesic: the straight (hyperbolic) segment inside one face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracedSegment {
    /// The face.
    pub face: FaceId,
    /// Half-edge of `face` through which the geodesic enters.
    pub entry: HalfedgeId,
    /// Hyperbolic fraction of the entry point from `tail(entry)`.
    pub entry_s: f64,
    /// Half-edge of `face` through which it leaves.
    pub exit: HalfedgeId,
    /// Hyperbolic fraction of the exit point from `tail(exit)`.
    pub exit_s: f64,
    /// Chart of this lift of the face (see the module doc).
    pub chart: Mobius,
    /// Hyperbolic length of the segment (in the face's domain coordinates).
    pub length: f64,
}

/// A closed geodesic traced across the faces of the mesh.
#[derive(Debug, Clone)]
pub struct TracedGeodesic {
    /// The word in the deck generators (letters `±(k+1)`) whose holonomy it is.
    pub word: Vec<i32>,
    /// The holonomy (in the chart frame of [`Charts`], det 1).
    pub holonomy: Mobius,
    /// Translation length `2·acosh(|tr|/2)` of the holonomy: the length of the geodesic.
    pub length: f64,
    /// Sum of the segment lengths.
    pub traced_length: f64,
    /// The segments in order (segment `i` enters where segment `i − 1` leaves, cyclically).
    pub segments: Vec<TracedSegment>,
    /// `|s_end − s_start|` of the closing crossing (fraction units).
    pub fraction_closure: f64,
    /// `‖T_end − A·T_start‖` (± sign) of the charts at the closing crossing.
    pub chart_closure: f64,
    /// The holonomy in high precision (the one traced; [`TracedGeodesic::holonomy`] is its
    /// rounding).
    pub holonomy_hp: HpMatrix,
    /// The distinct deck charts of the segments in high precision, in order.
    pub deck_hp: Vec<HpMatrix>,
    /// Per segment: its deck chart's index into [`TracedGeodesic::deck_hp`].
    pub segment_deck: Vec<u32>,
    /// The deck chart of the start face (before the first segment).
    pub chart_closure_start: Mobius,
    /// The side pairings the walk crossed in one period, multiplied unrounded and moved to
    /// the start's deck chart: `Λ = S_end · S_start⁻¹` (the word's holonomy up to the cycle
    /// relations of the pairings; [`TracedGeodesic::local_loop_holonomy_hp`]).
    pub loop_deck_hp: HpMatrix,
}

impl TracedGeodesic {
    /// The crossings as (edge, hyperbolic fraction from `edge_vertices(edge)[0]`), in order.
    pub fn edge_crossings(&self, mesh: &HalfEdgeMesh) -> Vec<(EdgeId, f64)> {
        self.segments
            .iter()
            .map(|s| {
                let e = mesh.edge(s.exit);
                let t = if mesh.tail(s.exit) == mesh.edge_vertices(e)[0] { s.exit_s } else { 1.0 - s.exit_s };
                (e, t)
            })
            .collect()
    }

    /// The holonomy conjugated into the domain coordinates of segment `i`'s face: its axis is
    /// the line through that segment.
    pub fn local_holonomy(&self, i: usize) -> Mobius {
        let t = self.segments[i].chart;
        t.inverse().compose(&self.holonomy).compose(&t)
    }

    /// [`TracedGeodesic::local_holonomy`] in high precision, not rounded: `T⁻¹ A T` with the
    /// segment's deck chart `T` and the holonomy `A` both unrounded (a lift far from the root
    /// has entries `~e^d`; rounding them first would cost `ε·e^{2d}`).
    pub fn local_holonomy_hp(&self, i: usize) -> HpMatrix {
        self.in_segment_frame_hp(i, &self.holonomy_hp).unwrap_or_else(|| hp_from(&self.local_holonomy(i)))
    }

    /// `S_i⁻¹ · m · S_i`, `S_i` segment `i`'s 256-bit deck chart, unrounded (`None` where the
    /// walk kept none for it).
    fn in_segment_frame_hp(&self, i: usize, m: &HpMatrix) -> Option<HpMatrix> {
        let t = self.segment_deck.get(i).and_then(|&j| self.deck_hp.get(j as usize))?;
        Some(hp_mul(&hp_mul(&crate::ricci::fuchsian::hp_inverse(t), m), t))
    }

    /// The walk's own loop `Λ` ([`TracedGeodesic::loop_deck_hp`]) in the domain coordinates
    /// of segment `i`'s face, unrounded: `S_i⁻¹ Λ S_i`, a product of the side pairings alone.
    /// A pants lift whose charts are products of the same pairings
    /// ([`super::hexagons`]) then meets the relation `A_a A_b A_c = ±I` to the pairings'
    /// cycle relations, where the word's holonomy ([`TracedGeodesic::local_holonomy_hp`])
    /// differs from the pairings' product by their rounding amplified along the word.
    pub fn local_loop_holonomy_hp(&self, i: usize) -> HpMatrix {
        self.in_segment_frame_hp(i, &self.loop_deck_hp).unwrap_or_else(|| self.local_holonomy_hp(i))
    }

    /// 3D polyline of the crossing points (linear interpolation of the side end points by the
    /// hyperbolic fraction), closed (first point repeated).
    pub fn polyline_3d(&self, mesh: &HalfEdgeMesh, positions: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let mut out: Vec<[f64; 3]> = self
            .segments
            .iter()
            .map(|s| {
                let (a, b) = (positions[mesh.tail(s.exit).idx()], positions[mesh.head(s.exit).idx()]);
                [0, 1, 2].map(|k| a[k] + s.exit_s * (b[k] - a[k]))
            })
            .collect();
        if let Some(&p) = out.first() {
            out.push(p);
        }
        out
    }
}

/// Frobenius distance of `m` to `±n`.
pub fn matrix_distance(m: &Mobius, n: &Mobius) -> f64 {
    let (a, b) = (m.entries(), n.entries());
    let plus: f64 = (0..4).map(|i| (a[i] - b[i]).norm_sqr()).sum::<f64>().sqrt();
    let minus: f64 = (0..4).map(|i| (a[i] + b[i]).norm_sqr()).sum::<f64>().sqrt();
    plus.min(minus)
}

/// The holonomy of a word (letters `±(k+1)`): `D_{w_1} D_{w_2} ⋯` (the map `γ ↦ D_γ` is a
/// homomorphism, see [`crate::ricci::fuchsian`]).
pub fn word_holonomy(group: &DeckGroup, word: &[i32]) -> Result<Mobius, PantsError> {
    let gens: Vec<Mobius> = group.generators.iter().map(|g| g.map).collect();
    word_holonomy_of(&gens, word)
}

/// [`word_holonomy`] over given generator maps.
pub fn word_holonomy_of(gens: &[Mobius], word: &[i32]) -> Result<Mobius, PantsError> {
    let mut m = Mobius::IDENTITY;
    for &l in word {
        let k = l.unsigned_abs() as usize;
        if l == 0 || k > gens.len() {
            return Err(PantsError::BadWord { word: word.to_vec(), letter: l, generators: gens.len() });
        }
        let g = gens[k - 1];
        m = m.compose(&if l > 0 { g } else { g.inverse() });
    }
    Ok(m)
}

/// State of a walk along a fixed line of the cover.
///
/// The walk works in each face's **own frame** ([`Charts::local_corners`], near the origin):
/// `cover` maps the current face's own frame onto its lift in the cover (root frame), the
/// product in high precision of the start face's frame ([`Charts::face_frame_hp`]) and the
/// local transitions crossed; the line's ideal end points (root frame, high precision) are
/// pulled back by it once per face. Exits, crossing fractions and lengths are decided there,
/// where f64 resolves the face to `ε` wherever its domain copy lies (the domain coordinates
/// of a face at distance `r` from the root resolve only `ε·e^r`).
struct LineWalk<'c, 'a> {
    charts: &'c Charts<'a>,
    /// Ideal end points (cover frame, high precision), walking from `u` to `v`.
    u: rug::Complex,
    v: rug::Complex,
    face: usize,
    /// The deck chart of the current lift (see the module doc), f64 and high precision.
    chart: Mobius,
    chart_hp: HpMatrix,
    /// Own frame of `face` → its lift in the cover.
    cover: HpMatrix,
    /// Side of the chord (left = true) of the three corners of `face`.
    left: [bool; 3],
    /// The line's ideal end points in the own frame of `face`.
    ends: ([f64; 2], [f64; 2]),
    /// Corners of `face` in its own frame: Poincaré, Klein.
    loc: [C64; 3],
    kl: [[f64; 2]; 3],
}

/// A face moved near the origin: `map` (domain → recentred), its corners there in the
/// Poincaré disk and the Klein model.
#[derive(Debug, Clone, Copy)]
pub struct Recentred {
    /// Domain coordinates → recentred coordinates.
    pub map: Mobius,
    /// Corners, Poincaré.
    pub poincare: [C64; 3],
    /// Corners, Klein.
    pub klein: [[f64; 2]; 3],
}

impl<'c, 'a> LineWalk<'c, 'a> {
    /// The line's ideal end points in the current face's own frame.
    fn local_ends(&self) -> ([f64; 2], [f64; 2]) {
        let ci = crate::ricci::fuchsian::hp_inverse(&self.cover);
        let a = crate::ricci::fuchsian::hp_to_c64(&crate::ricci::fuchsian::hp_apply(&ci, &self.u)).unit();
        let b = crate::ricci::fuchsian::hp_to_c64(&crate::ricci::fuchsian::hp_apply(&ci, &self.v)).unit();
        ([a.re, a.im], [b.re, b.im])
    }

    fn set_face(&mut self, face: usize) {
        self.face = face;
        self.loc = self.charts.local[face];
        self.kl = self.loc.map(klein_of);
        self.ends = self.local_ends();
    }

    /// Start in `face` from an unrounded deck chart and its cover chart (a deck element
    /// far from the root has entries `~e^d`: rounding it would move the line by `ε·e^{2d}`
    /// in the face's own frame, and make the lifts built from it leave the group).
    fn start_hp(charts: &'c Charts<'a>, u: rug::Complex, v: rug::Complex, face: usize, chart_hp: HpMatrix, cover: HpMatrix) -> LineWalk<'c, 'a> {
        let chart = hp_round(&chart_hp).and_then(|m| crate::ricci::fuchsian::su11_projection(&m)).unwrap_or(Mobius::IDENTITY);
        let z = [C64::ZERO; 3];
        let mut w = LineWalk { charts, u, v, face, chart, chart_hp, cover, left: [true; 3], ends: ([0.0; 2], [0.0; 2]), loc: z, kl: [[0.0; 2]; 3] };
        w.set_face(face);
        let (a, b) = w.ends;
        for k in 0..3 {
            w.left[k] = sign_left(orient2d(a, b, w.kl[k]));
        }
        w
    }

    /// Smallest Klein distance of a corner of the current face to the chord, relative to the
    /// face's size: how far the face is from a degenerate (through-a-vertex) crossing.
    fn conditioning(&self) -> f64 {
        let (a, b) = self.ends;
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let k = &self.kl;
        let size = (0..3).map(|i| ((k[i][0] - k[(i + 1) % 3][0]).powi(2) + (k[i][1] - k[(i + 1) % 3][1]).powi(2)).sqrt()).fold(0.0, f64::max);
        if !(len > 0.0 && size > 0.0) {
            return 0.0;
        }
        (0..3).map(|i| orient_value(a, b, k[i]).abs() / len).fold(f64::INFINITY, f64::min) / size
    }

    /// The corner `k` whose side `k → k+1` the line leaves through (right → left corner).
    fn exit_corner(&self) -> Option<usize> {
        (0..3).find(|&k| !self.left[k] && self.left[(k + 1) % 3])
    }

    /// Hyperbolic fraction (from the tail) where the line crosses side `k` of the face.
    fn crossing_fraction(&self, k: usize) -> f64 {
        let (a, b) = self.ends;
        let (ka, kb) = (self.kl[k], self.kl[(k + 1) % 3]);
        let (oa, ob) = (orient_value(a, b, ka), orient_value(a, b, kb));
        let t = if oa != ob { (oa / (oa - ob)).clamp(0.0, 1.0) } else { 0.5 };
        let x = [ka[0] + t * (kb[0] - ka[0]), ka[1] + t * (kb[1] - ka[1])];
        let z = kpoint_to_poincare(x);
        let (pa, pb) = (self.loc[k], self.loc[(k + 1) % 3]);
        let d = distance(pa, pb);
        if !(d > 0.0) {
            return t;
        }
        (distance(pa, z) / d).clamp(0.0, 1.0)
    }

    /// The point at fraction `s` of side `k` of the current face, in its own frame.
    fn side_point(&self, k: usize, s: f64) -> C64 {
        point_at(self.loc[k], self.loc[(k + 1) % 3], s)
    }

    /// Cross the side `k` of the current face into the neighbour; returns the half-edge of
    /// the new face entered through, or `None` at a mesh boundary.
    fn cross(&mut self, k: usize) -> Option<HalfedgeId> {
        let mesh = self.charts.mesh();
        let h = HalfedgeId::from_idx(3 * self.face + k);
        let t = mesh.twin(h);
        let g = mesh.face(t)?.idx();
        let kt = t.idx() - 3 * g;
        let m = self.charts.transition_local(self.face, k, g, kt)?;
        self.cover = hp_mul(&self.cover, &hp_from(&m));
        // the deck chart unrounded: the pairings crossed (at the cut only) multiplied in high
        // precision; the pants lifts conjugate with it (`hexagons`). Without per-face 256-bit
        // charts the f64 chart is composed on its own, and its product drifts from the
        // pairings' by ε·|T|² per pairing: on the symmetric `genus_surface(3, 16)` chart
        // closures of 1e-8..2e-7, and a pants relation of 4e-8 after the metric changed by
        // 1e-12; with them it is the rounding of the high-precision one
        let paired = self.charts.pairing(h).is_some();
        if paired {
            self.chart_hp = self.charts.cross_hp(&self.chart_hp, h);
        }
        if !self.charts.has_hp() {
            self.chart = self.charts.cross(&self.chart, h);
        } else if paired {
            self.chart = hp_round(&self.chart_hp).and_then(|m| crate::ricci::fuchsian::su11_projection(&m)).unwrap_or_else(|| self.charts.cross(&self.chart, h));
        }
        self.set_face(g);
        // tail(t) = head(h) was left, head(t) = tail(h) right
        self.left[kt] = true;
        self.left[(kt + 1) % 3] = false;
        let (a, b) = self.ends;
        self.left[(kt + 2) % 3] = sign_left(orient2d(a, b, self.kl[(kt + 2) % 3]));
        Some(t)
    }
}

/// Klein-model ideal end points of the chord through interior points `p → q`.
pub(crate) fn chord_ends(p: [f64; 2], q: [f64; 2]) -> Option<(C64, C64)> {
    let d = [q[0] - p[0], q[1] - p[1]];
    let dd = d[0] * d[0] + d[1] * d[1];
    if !(dd > 0.0) {
        return None;
    }
    let pd = p[0] * d[0] + p[1] * d[1];
    let pp = p[0] * p[0] + p[1] * p[1];
    let disc = pd * pd - dd * (pp - 1.0);
    if !(disc > 0.0) {
        return None;
    }
    let (t0, t1) = ((-pd - disc.sqrt()) / dd, (-pd + disc.sqrt()) / dd);
    let e = |t: f64| C64::new(p[0] + t * d[0], p[1] + t * d[1]).unit();
    Some((e(t0), e(t1)))
}

/// Locate the cover point `p` (root frame, Poincaré): a face and a chart with
/// `p ∈ chart(D_face)`, by walking the straight Klein chord from the first face's centroid.
fn hp_c(z: C64) -> rug::Complex {
    rug::Complex::with_val(crate::ricci::fuchsian::HP_BITS, (z.re, z.im))
}

/// Locate the cover point `p` (root frame, Poincaré): a face and a chart with
/// `p ∈ chart(D_face)`, by walking the straight Klein chord from the first face's centroid.
pub fn locate(charts: &Charts, p: C64, max_steps: usize) -> Result<(usize, Mobius), String> {
    locate_hp(charts, p, max_steps).map(|(f, t, _, _)| (f, t))
}

/// [`locate`] with the deck chart also unrounded and the face's cover chart (its own frame
/// → the cover).
fn locate_hp(charts: &Charts, p: C64, max_steps: usize) -> Result<(usize, Mobius, HpMatrix, HpMatrix), String> {
    let f0 = charts.start_face();
    let c = {
        let k: Vec<[f64; 2]> = (0..3).map(|k| charts.klein(f0, k)).collect();
        [(k[0][0] + k[1][0] + k[2][0]) / 3.0, (k[0][1] + k[1][1] + k[2][1]) / 3.0]
    };
    let kp = klein_of(p);
    let inside = |face: usize, chart: &Mobius| -> bool {
        let r = charts.recentred(face);
        let q = klein_of(r.map.apply_c64(chart.inverse().apply_c64(p)));
        (0..3).all(|k| sign_left(orient2d(r.klein[k], r.klein[(k + 1) % 3], q)))
    };
    let frame0 = charts.face_frame_hp(f0).ok_or_else(|| format!("no frame for face {f0}"))?;
    if inside(f0, &Mobius::IDENTITY) {
        return Ok((f0, Mobius::IDENTITY, crate::ricci::fuchsian::hp_identity(), frame0));
    }
    let (u, v) = chord_ends(c, kp).ok_or_else(|| format!("degenerate chord from face {f0} to the point {p}"))?;
    let mut w = LineWalk::start_hp(charts, hp_c(u), hp_c(v), f0, crate::ricci::fuchsian::hp_identity(), frame0);
    for _ in 0..max_steps {
        let k = w.exit_corner().ok_or_else(|| format!("the chord to {p} misses face {}", w.face))?;
        w.cross(k).ok_or_else(|| format!("the chord to {p} reached the mesh boundary at face {}", w.face))?;
        if inside(w.face, &w.chart) {
            return Ok((w.face, w.chart, w.chart_hp, w.cover));
        }
    }
    Err(format!("point {p} not reached in {max_steps} face steps"))
}

/// Trace the closed geodesic of the word `word` (holonomy [`word_holonomy`]) across the mesh
/// (see the module doc). Errors name the face where the walk broke.
pub fn trace(charts: &Charts, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    if let Some(h) = charts.word_holonomy_hp(word) {
        return trace_holonomy_hp(charts, &h?, word);
    }
    let holonomy = word_holonomy_of(&charts.generators, word)?;
    trace_holonomy(charts, holonomy, word)
}

/// [`trace`] for a given hyperbolic holonomy (in the chart frame, e.g. a word in
/// [`Charts::generators`]).
pub fn trace_holonomy(charts: &Charts, holonomy: Mobius, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    trace_holonomy_hp(charts, &hp_from(&holonomy), word)
}

/// [`trace_holonomy`] for a holonomy given in high precision (e.g.
/// [`Charts::word_holonomy_hp`]): its axis is computed and pulled back into each face's own
/// frame in high precision (see [`LineWalk`]); after one period the walk is repeated along
/// the axis of `C_start Λ C_start⁻¹`, `Λ` the product of the local transitions of the loop of
/// faces just walked (the metric's holonomy of that loop), and the repeat is kept when it
/// closes at least as well. [`TracedGeodesic::holonomy`] and `length` stay the word's.
/// The translation length `2·acosh(|tr|/2)` of a 256-bit holonomy, its trace summed in 256
/// bits and rounded once (`None` when `|tr| ≤ 2`: not hyperbolic).
pub fn hp_translation_length(holonomy_hp: &HpMatrix) -> Option<f64> {
    let tr = crate::ricci::fuchsian::hp_to_c64(&rug::Complex::with_val(crate::ricci::fuchsian::HP_BITS, &holonomy_hp[0] + &holonomy_hp[3]));
    let x = 0.5 * tr.abs();
    (x > 1.0).then(|| 2.0 * x.acosh())
}

pub fn trace_holonomy_hp(charts: &Charts, holonomy_hp: &HpMatrix, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    let err = |detail: String| PantsError::Trace { word: word.to_vec(), detail };
    let holonomy = hp_round(holonomy_hp)
        .and_then(|m| crate::ricci::fuchsian::su11_projection(&m))
        .ok_or_else(|| err("the holonomy is singular".into()))?;
    if holonomy.classify().kind != MobiusKind::Hyperbolic {
        return Err(PantsError::NotHyperbolic { word: word.to_vec(), trace: holonomy.trace().re });
    }
    let (uh, vh) = crate::ricci::fuchsian::hp_axis(holonomy_hp).ok_or_else(|| err("the holonomy has no axis".into()))?;
    let length = hp_translation_length(holonomy_hp).unwrap_or_else(|| holonomy.translation_length().unwrap_or(0.0));
    let (u, v) = (crate::ricci::fuchsian::hp_to_c64(&uh).unit(), crate::ricci::fuchsian::hp_to_c64(&vh).unit());
    // the axis point closest to the origin: Klein midpoint of the chord
    let mid = [(u.re + v.re) / 2.0, (u.im + v.im) / 2.0];
    let p = kpoint_to_poincare(mid);
    let mesh = charts.mesh();
    let max_steps = 4 * mesh.n_faces() + 1000;
    let (f, _, t_hp, cover) = locate_hp(charts, p, max_steps).map_err(err)?;
    // pre-walk one period and restart from the best-conditioned face on it (corners farthest
    // from the chord), so that the closing crossing repeats the decisions of the start even
    // when the geodesic passes very close to a vertex elsewhere (symmetric meshes)
    let (f, t_hp, cover) = {
        let mut w = LineWalk::start_hp(charts, uh.clone(), vh.clone(), f, t_hp, cover);
        let mut best = (w.conditioning(), w.face, w.chart_hp.clone(), w.cover.clone());
        let mut k = w.exit_corner().ok_or_else(|| err(format!("the axis misses its start face {f}")))?;
        let mut cum = 0.0;
        let mut prev_s = w.crossing_fraction(k);
        for _ in 0..max_steps {
            let entry = w.cross(k).ok_or_else(|| err(format!("reached the mesh boundary at face {}", w.face)))?;
            let kx = w.exit_corner().ok_or_else(|| err(format!("no exit side in face {}", w.face)))?;
            let s = w.crossing_fraction(kx);
            cum += distance(w.side_point(entry.idx() - 3 * w.face, 1.0 - prev_s), w.side_point(kx, s));
            let c = w.conditioning();
            if c > best.0 {
                best = (c, w.face, w.chart_hp.clone(), w.cover.clone());
            }
            prev_s = s;
            k = kx;
            if cum > length {
                break;
            }
        }
        (best.1, best.2, best.3)
    };
    // one period along the word's axis; then once more along the axis of the holonomy of the
    // loop of faces just walked, read from the local transitions (`Λ = C_start⁻¹ C_end`,
    // the start face's own frame): the word's holonomy is a product of side pairings, each
    // exact to ε at the faces it was built from but felt at the walk (up to ~10 away in the
    // cover) amplified by e^d, while `Λ` is the metric's own holonomy of that loop, its
    // errors (ε per face step) located along the walk itself. The face sequences agree unless
    // the line moved across a vertex; the first walk is kept if the second fails.
    let first = walk_period(charts, uh, vh, f, t_hp.clone(), cover.clone(), length, max_steps, word)?;
    let mut out = first.0;
    let lambda = hp_mul(&crate::ricci::fuchsian::hp_inverse(&cover), &first.1);
    let refined = hp_mul(&hp_mul(&cover, &lambda), &crate::ricci::fuchsian::hp_inverse(&cover));
    if let Some((ur, vr)) = crate::ricci::fuchsian::hp_axis(&refined) {
        if let Ok((second, _)) = walk_period(charts, ur, vr, f, t_hp, cover, length, max_steps, word) {
            if second.fraction_closure <= out.fraction_closure {
                out = second;
            }
        }
    }
    out.holonomy = holonomy;
    out.holonomy_hp = holonomy_hp.clone();
    out.chart_closure = matrix_distance(&out.segments.last().map(|s| s.chart).unwrap_or(Mobius::IDENTITY), &holonomy.compose(&out.chart_closure_start));
    Ok(out)
}

/// One period of the walk along the line `u → v` from face `f` (deck chart `t_hp`, cover
/// chart `cover`): the traced geodesic (holonomy fields left for the caller) and the cover
/// chart of the start face's lift reached at the end.
#[allow(clippy::too_many_arguments)]
fn walk_period(
    charts: &Charts,
    uh: rug::Complex,
    vh: rug::Complex,
    f: usize,
    t_hp: HpMatrix,
    cover: HpMatrix,
    length: f64,
    max_steps: usize,
    word: &[i32],
) -> Result<(TracedGeodesic, HpMatrix), PantsError> {
    let err = |detail: String| PantsError::Trace { word: word.to_vec(), detail };
    let mut w = LineWalk::start_hp(charts, uh, vh, f, t_hp, cover);
    let k0 = w.exit_corner().ok_or_else(|| err(format!("the axis misses its start face {f}")))?;
    let h0 = HalfedgeId::from_idx(3 * f + k0);
    let s0 = w.crossing_fraction(k0);
    let chart0 = w.chart;
    let chart0_hp = w.chart_hp.clone();
    let mut prev_s = s0;
    let mut segments: Vec<TracedSegment> = Vec::new();
    let mut deck_hp: Vec<HpMatrix> = Vec::new();
    let mut segment_deck: Vec<u32> = Vec::new();
    let mut cum = 0.0;
    // closing decision only (not a check): the curve checks measure the traced length
    let tol = 1e-4 * length + 1e-12;
    let mut k = k0;
    // max crossings: generous bound from the length and the shortest side
    let cap = max_steps.max(64);
    for _ in 0..cap {
        let before = w.chart;
        let entry = w.cross(k).ok_or_else(|| err(format!("reached the mesh boundary at face {}", w.face)))?;
        let entry_s = 1.0 - prev_s;
        let kx = w.exit_corner().ok_or_else(|| err(format!("no exit side in face {}", w.face)))?;
        let s = w.crossing_fraction(kx);
        let exit = HalfedgeId::from_idx(3 * w.face + kx);
        let len = distance(w.side_point(entry.idx() - 3 * w.face, entry_s), w.side_point(kx, s));
        cum += len;
        if deck_hp.is_empty() || w.chart != before {
            deck_hp.push(w.chart_hp.clone());
        }
        segment_deck.push((deck_hp.len() - 1) as u32);
        segments.push(TracedSegment { face: FaceId::from_idx(w.face), entry, entry_s, exit, exit_s: s, chart: w.chart, length: len });
        prev_s = s;
        k = kx;
        if exit == h0 && cum > length - tol {
            if cum > length + tol {
                return Err(err(format!("the walk passed its start side after {cum} > translation length {length}")));
            }
            let fraction_closure = (s - s0).abs();
            return Ok((
                TracedGeodesic {
                    word: word.to_vec(),
                    holonomy: Mobius::IDENTITY,
                    length,
                    traced_length: cum,
                    segments,
                    fraction_closure,
                    chart_closure: 0.0,
                    holonomy_hp: crate::ricci::fuchsian::hp_identity(),
                    deck_hp,
                    segment_deck,
                    chart_closure_start: chart0,
                    loop_deck_hp: hp_mul(&w.chart_hp, &crate::ricci::fuchsian::hp_inverse(&chart0_hp)),
                },
                w.cover,
            ));
        }
        if cum > length + tol {
            return Err(err(format!("did not close: traced {cum} > translation length {length} without returning to the start side")));
        }
    }
    Err(err(format!("did not close within {cap} face crossings")))
}

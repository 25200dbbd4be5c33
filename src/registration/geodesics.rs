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
//! point, in the root frame) is a fixed line of the cover. In face `f` with chart `T` it is
//! the line `T⁻¹(axis)`; in the Klein model (Eq. 4.6) hyperbolic triangles are straight and
//! the line is the chord between its ideal end points (which the Klein map fixes), so where
//! it leaves the face is decided by the **exact orientation** of the face corners relative
//! to the chord (`crate::exact::orient2d`; a corner exactly on the chord counts as left, a
//! consistent symbolic perturbation). The next face is entered through the twin half-edge,
//! whose two corner signs are carried over (not recomputed), so the walk is combinatorially
//! consistent on both sides of every edge; only the new corner is classified in the new
//! chart. Crossing points are stored as hyperbolic arc-length fractions along the crossed
//! side (chart independent). The walk starts at the face containing the point of the axis
//! closest to the origin (located by walking the straight Klein chord from the first face)
//! and stops when it crosses its first side again after one translation length.
use super::PantsError;
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::cosine_law::Geometry;
use crate::hyperbolic::poincare::{distance, to_klein};
use crate::hyperbolic::{Mobius, MobiusKind, C64};
use crate::ricci::fuchsian::{axis, DeckGroup};
use crate::ricci::layout::Layout;
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId};

/// The charts of a laid-out hyperbolic surface: per original half-edge the side pairing
/// crossed (if on the cut graph), per domain vertex its Poincaré and Klein coordinates.
#[derive(Debug, Clone)]
pub struct Charts<'a> {
    /// The layout.
    pub layout: &'a Layout,
    pairing: Vec<Option<Mobius>>,
    klein: Vec<[f64; 2]>,
}

impl<'a> Charts<'a> {
    /// Charts of `layout` with the side pairings of `group`.
    pub fn new(layout: &'a Layout, group: &DeckGroup) -> Result<Charts<'a>, PantsError> {
        if layout.geometry != Geometry::Hyperbolic {
            return Err(PantsError::Unsupported(format!("the layout is {:?}; pants need a hyperbolic metric", layout.geometry)));
        }
        let mesh = &layout.mesh;
        let mut pairing = vec![None; mesh.n_halfedges()];
        for p in &group.pairings {
            let inv = p.map.inverse();
            for &h in &p.path {
                pairing[h.idx()] = Some(inv);
                pairing[mesh.twin(h).idx()] = Some(p.map);
            }
        }
        let klein = layout.coords.iter().map(|z| {
            let k = to_klein(C64::new(z[0], z[1]));
            [k.re, k.im]
        }).collect();
        Ok(Charts { layout, pairing, klein })
    }

    /// The original mesh.
    pub fn mesh(&self) -> &HalfEdgeMesh {
        &self.layout.mesh
    }

    /// The side pairing crossed from `face(h)` to `face(twin h)` (`None` off the cut graph).
    pub fn pairing(&self, h: HalfedgeId) -> Option<Mobius> {
        self.pairing.get(h.idx()).copied().flatten()
    }

    /// Chart after crossing `h` from chart `t`.
    pub fn cross(&self, t: &Mobius, h: HalfedgeId) -> Mobius {
        match self.pairing(h) {
            Some(p) => t.compose(&p),
            None => *t,
        }
    }

    /// Poincaré coordinates (domain copy) of corner `k` of face `f`.
    pub fn poincare(&self, f: usize, k: usize) -> C64 {
        let z = self.layout.coords[self.layout.sliced.triangles[f][k] as usize];
        C64::new(z[0], z[1])
    }

    /// Klein coordinates (domain copy) of corner `k` of face `f`.
    pub fn klein(&self, f: usize, k: usize) -> [f64; 2] {
        self.klein[self.layout.sliced.triangles[f][k] as usize]
    }

    /// The point at hyperbolic fraction `s` from the tail of interior half-edge `h` to its
    /// head, in the domain coordinates of `face(h)`.
    pub fn side_point(&self, h: HalfedgeId, s: f64) -> C64 {
        let (f, k) = (h.idx() / 3, h.idx() % 3);
        point_at(self.poincare(f, k), self.poincare(f, (k + 1) % 3), s)
    }
}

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

fn sign_left(s: Sign) -> bool {
    s != Sign::Negative
}

fn klein_of(z: C64) -> [f64; 2] {
    let k = to_klein(z);
    [k.re, k.im]
}

fn kpoint_to_poincare(k: [f64; 2]) -> C64 {
    let n = (k[0] * k[0] + k[1] * k[1]).min(1.0);
    C64::new(k[0], k[1]).scale(1.0 / (1.0 + (1.0 - n).sqrt()))
}

fn orient_value(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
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
    /// The holonomy (root frame, det 1).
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
    let mut m = Mobius::IDENTITY;
    for &l in word {
        let k = l.unsigned_abs() as usize;
        if l == 0 || k > group.generators.len() {
            return Err(PantsError::BadWord { word: word.to_vec(), letter: l, generators: group.generators.len() });
        }
        let g = group.generators[k - 1].map;
        m = m.compose(&if l > 0 { g } else { g.inverse() });
    }
    Ok(m)
}

/// State of a walk along a fixed line of the cover.
struct LineWalk<'c, 'a> {
    charts: &'c Charts<'a>,
    /// Ideal end points (cover frame), walking from `u` to `v`.
    u: C64,
    v: C64,
    face: usize,
    chart: Mobius,
    /// Side of the chord (left = true) of the three corners of `face`.
    left: [bool; 3],
}

impl<'c, 'a> LineWalk<'c, 'a> {
    fn local_ends(&self) -> ([f64; 2], [f64; 2]) {
        let inv = self.chart.inverse();
        let (a, b) = (inv.apply_c64(self.u).unit(), inv.apply_c64(self.v).unit());
        ([a.re, a.im], [b.re, b.im])
    }

    fn start(charts: &'c Charts<'a>, u: C64, v: C64, face: usize, chart: Mobius) -> LineWalk<'c, 'a> {
        let mut w = LineWalk { charts, u, v, face, chart, left: [true; 3] };
        let (a, b) = w.local_ends();
        for k in 0..3 {
            w.left[k] = sign_left(orient2d(a, b, charts.klein(face, k)));
        }
        w
    }

    /// The corner `k` whose side `k → k+1` the line leaves through (right → left corner).
    fn exit_corner(&self) -> Option<usize> {
        (0..3).find(|&k| !self.left[k] && self.left[(k + 1) % 3])
    }

    /// Hyperbolic fraction (from the tail) where the line crosses side `k` of the face.
    fn crossing_fraction(&self, k: usize) -> f64 {
        let (a, b) = self.local_ends();
        let f = self.face;
        let (ka, kb) = (self.charts.klein(f, k), self.charts.klein(f, (k + 1) % 3));
        let (oa, ob) = (orient_value(a, b, ka), orient_value(a, b, kb));
        let t = if oa != ob { (oa / (oa - ob)).clamp(0.0, 1.0) } else { 0.5 };
        let x = [ka[0] + t * (kb[0] - ka[0]), ka[1] + t * (kb[1] - ka[1])];
        let z = kpoint_to_poincare(x);
        let (pa, pb) = (self.charts.poincare(f, k), self.charts.poincare(f, (k + 1) % 3));
        let d = distance(pa, pb);
        if !(d > 0.0) {
            return t;
        }
        (distance(pa, z) / d).clamp(0.0, 1.0)
    }

    /// Cross the side `k` of the current face into the neighbour; returns the half-edge of
    /// the new face entered through, or `None` at a mesh boundary.
    fn cross(&mut self, k: usize) -> Option<HalfedgeId> {
        let mesh = self.charts.mesh();
        let h = HalfedgeId::from_idx(3 * self.face + k);
        let t = mesh.twin(h);
        let g = mesh.face(t)?.idx();
        let kt = t.idx() - 3 * g;
        self.chart = self.charts.cross(&self.chart, h);
        self.face = g;
        // tail(t) = head(h) was left, head(t) = tail(h) right
        self.left[kt] = true;
        self.left[(kt + 1) % 3] = false;
        let (a, b) = self.local_ends();
        self.left[(kt + 2) % 3] = sign_left(orient2d(a, b, self.charts.klein(g, (kt + 2) % 3)));
        Some(t)
    }
}

/// Klein-model ideal end points of the chord through interior points `p → q`.
fn chord_ends(p: [f64; 2], q: [f64; 2]) -> Option<(C64, C64)> {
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
pub fn locate(charts: &Charts, p: C64, max_steps: usize) -> Result<(usize, Mobius), String> {
    let f0 = charts.layout.first_face.idx();
    let c = {
        let k: Vec<[f64; 2]> = (0..3).map(|k| charts.klein(f0, k)).collect();
        [(k[0][0] + k[1][0] + k[2][0]) / 3.0, (k[0][1] + k[1][1] + k[2][1]) / 3.0]
    };
    let kp = klein_of(p);
    let inside = |face: usize, chart: &Mobius| -> bool {
        let q = klein_of(chart.inverse().apply_c64(p));
        (0..3).all(|k| sign_left(orient2d(charts.klein(face, k), charts.klein(face, (k + 1) % 3), q)))
    };
    if inside(f0, &Mobius::IDENTITY) {
        return Ok((f0, Mobius::IDENTITY));
    }
    let (u, v) = chord_ends(c, kp).ok_or_else(|| format!("degenerate chord from face {f0} to the point {p}"))?;
    let mut w = LineWalk::start(charts, u, v, f0, Mobius::IDENTITY);
    for _ in 0..max_steps {
        let k = w.exit_corner().ok_or_else(|| format!("the chord to {p} misses face {}", w.face))?;
        w.cross(k).ok_or_else(|| format!("the chord to {p} reached the mesh boundary at face {}", w.face))?;
        if inside(w.face, &w.chart) {
            return Ok((w.face, w.chart));
        }
    }
    Err(format!("point {p} not reached in {max_steps} face steps"))
}

/// Trace the closed geodesic of the word `word` (holonomy [`word_holonomy`]) across the mesh
/// (see the module doc). Errors name the face where the walk broke.
pub fn trace(charts: &Charts, group: &DeckGroup, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    let holonomy = word_holonomy(group, word)?;
    trace_holonomy(charts, holonomy, word)
}

/// [`trace`] for a given hyperbolic holonomy (root frame).
pub fn trace_holonomy(charts: &Charts, holonomy: Mobius, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    let err = |detail: String| PantsError::Trace { word: word.to_vec(), detail };
    if holonomy.classify().kind != MobiusKind::Hyperbolic {
        return Err(PantsError::NotHyperbolic { word: word.to_vec(), trace: holonomy.trace().re });
    }
    let ax = axis(&holonomy).ok_or_else(|| err("the holonomy has no axis".into()))?;
    let length = holonomy.translation_length().unwrap_or(0.0);
    let (u, v) = (C64::new(ax.repelling[0], ax.repelling[1]).unit(), C64::new(ax.attracting[0], ax.attracting[1]).unit());
    // the axis point closest to the origin: Klein midpoint of the chord
    let mid = [(u.re + v.re) / 2.0, (u.im + v.im) / 2.0];
    let p = kpoint_to_poincare(mid);
    let mesh = charts.mesh();
    let max_steps = 4 * mesh.n_faces() + 1000;
    let (f, t) = locate(charts, p, max_steps).map_err(err)?;
    let mut w = LineWalk::start(charts, u, v, f, t);
    let k0 = w.exit_corner().ok_or_else(|| err(format!("the axis misses its start face {f}")))?;
    let h0 = HalfedgeId::from_idx(3 * f + k0);
    let s0 = w.crossing_fraction(k0);
    let chart0 = w.chart;
    let mut prev_s = s0;
    let mut segments: Vec<TracedSegment> = Vec::new();
    let mut cum = 0.0;
    let tol = 1e-6 * length + 1e-12;
    let mut k = k0;
    // max crossings: generous bound from the length and the shortest side
    let cap = max_steps.max(64);
    for _ in 0..cap {
        let entry = w.cross(k).ok_or_else(|| err(format!("reached the mesh boundary at face {}", w.face)))?;
        let entry_s = 1.0 - prev_s;
        let kx = w.exit_corner().ok_or_else(|| err(format!("no exit side in face {}", w.face)))?;
        let s = w.crossing_fraction(kx);
        let exit = HalfedgeId::from_idx(3 * w.face + kx);
        let zi = charts.side_point(entry, entry_s);
        let zo = charts.side_point(exit, s);
        let len = distance(zi, zo);
        cum += len;
        segments.push(TracedSegment { face: FaceId::from_idx(w.face), entry, entry_s, exit, exit_s: s, chart: w.chart, length: len });
        prev_s = s;
        k = kx;
        if exit == h0 && cum > length - tol {
            if cum > length + tol {
                return Err(err(format!("the walk passed its start side after {cum} > translation length {length}")));
            }
            let fraction_closure = (s - s0).abs();
            let expect = holonomy.compose(&chart0);
            let chart_closure = matrix_distance(&w.chart, &expect);
            // the last segment is the start face's: rotate so that segment 0 is entered at h0's crossing
            return Ok(TracedGeodesic { word: word.to_vec(), holonomy, length, traced_length: cum, segments, fraction_closure, chart_closure });
        }
        if cum > length + tol {
            return Err(err(format!("did not close: traced {cum} > translation length {length} without returning to the start side")));
        }
    }
    Err(err(format!("did not close within {cap} face crossings")))
}

//! Isometric-layout check on plain data: does a placed triangulation realise its target
//! metric?
//!
//! Input: the placed vertex coordinates (plane `[x, y]`, Poincaré disk `[x, y]` with
//! `|z| < 1`, or unit sphere `[x, y, z]`), the triangles indexing them (so every face corner
//! has its placed coordinate) and the target side lengths per face (`l[k]` opposite corner
//! `k`, the crate convention). Every face side is measured with this module's own distance
//! formulas:
//!
//! * E²: `|p − q|` (overflow-safe, [`crate::lengths::distance`]);
//! * H² (curvature −1): `2·asinh(|z − w| / √((1 − |z|²)(1 − |w|²)))`, with `1 − |z|²`
//!   evaluated as `(1 − |z|)(1 + |z|)` (no cancellation beyond the one in `1 − |z|`);
//! * S²: `atan2(|p × q|, p·q)` (accurate at every angle, unlike `acos(p·q)`).
//!
//! The result gives the largest absolute mismatch `|d − l|` and the largest mismatch relative
//! to the side, `|d − l| / l` — the scale-free figure a layout can promise at any mesh size
//! (the side lengths of a refined mesh shrink like `h`, so an absolute tolerance would be
//! meaningless across sizes).
use crate::check::Check;
use crate::{failed, finite_or_unbounded, worse};

/// The placed coordinates and their geometry.
#[derive(Debug, Clone, Copy)]
pub enum Placement<'a> {
    /// Euclidean plane.
    Plane(&'a [[f64; 2]]),
    /// Poincaré disk of curvature −1 (points strictly inside the unit circle).
    Disk(&'a [[f64; 2]]),
    /// Unit sphere (points normalised by this module before measuring).
    Sphere(&'a [[f64; 3]]),
}

impl Placement<'_> {
    fn len(&self) -> usize {
        match self {
            Placement::Plane(p) | Placement::Disk(p) => p.len(),
            Placement::Sphere(p) => p.len(),
        }
    }
    /// Distance between vertices `a` and `b` (indices checked by the caller); NaN when a
    /// disk point is not strictly inside.
    fn distance(&self, a: usize, b: usize) -> f64 {
        match self {
            Placement::Plane(p) => crate::lengths::distance(p[a], p[b]),
            Placement::Disk(p) => disk_distance(p[a], p[b]),
            Placement::Sphere(p) => sphere_distance(p[a], p[b]),
        }
    }
}

/// Hyperbolic distance (curvature −1) of two Poincaré-disk points,
/// `2·asinh(|z − w| / √((1 − |z|²)(1 − |w|²)))`; NaN unless both lie strictly inside.
pub fn disk_distance(z: [f64; 2], w: [f64; 2]) -> f64 {
    let rz = z[0].hypot(z[1]);
    let rw = w[0].hypot(w[1]);
    if !(rz < 1.0 && rw < 1.0) {
        return f64::NAN;
    }
    let den = ((1.0 - rz) * (1.0 + rz) * (1.0 - rw) * (1.0 + rw)).sqrt();
    let num = crate::lengths::distance(z, w);
    2.0 * (num / den).asinh()
}

/// Great-circle distance of two points of R³ \ {0} (normalised first),
/// `atan2(|p × q|, p·q)`.
pub fn sphere_distance(p: [f64; 3], q: [f64; 3]) -> f64 {
    let n = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let (np, nq) = (n(p), n(q));
    let p = [p[0] / np, p[1] / np, p[2] / np];
    let q = [q[0] / nq, q[1] / nq, q[2] / nq];
    let c = [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
    n(c).atan2(p[0] * q[0] + p[1] * q[1] + p[2] * q[2])
}

/// The measured mismatch of a layout with its target side lengths.
#[derive(Debug, Clone, PartialEq)]
pub struct LengthMismatch {
    /// Face sides measured (3 per face).
    pub sides: usize,
    /// `max |d − l|` over every face side (length units of the metric).
    pub max_abs: f64,
    /// `max |d − l| / l` over every face side (dimensionless).
    pub max_rel: f64,
    /// `(face, corner)` of the side (opposite that corner) with the largest relative mismatch.
    pub worst: (usize, usize),
    /// Why the input could not be measured (the values are then [`crate::UNBOUNDED`]).
    pub error: Option<String>,
}

impl LengthMismatch {
    /// No side measured yet, for `sides` sides.
    fn empty(sides: usize) -> Self {
        LengthMismatch { sides, max_abs: 0.0, max_rel: 0.0, worst: (0, 0), error: None }
    }

    /// An input that could not be measured: unbounded values and the reason.
    fn unmeasured(sides: usize, error: String) -> Self {
        LengthMismatch { sides, max_abs: crate::UNBOUNDED, max_rel: crate::UNBOUNDED, worst: (0, 0), error: Some(error) }
    }

    /// Record one side's `|d − l|` and relative figure (a NaN is worse than anything).
    fn record(&mut self, abs: f64, rel: f64, side: (usize, usize)) {
        if worse(abs, self.max_abs) {
            self.max_abs = abs;
        }
        if worse(rel, self.max_rel) {
            self.max_rel = rel;
            self.worst = side;
        }
    }

    /// A NaN relative figure (a side that could not be measured) becomes an error.
    fn finish(mut self) -> Self {
        if self.max_rel.is_nan() {
            self.max_rel = crate::UNBOUNDED;
            self.max_abs = crate::UNBOUNDED;
            self.error = Some(format!(
                "face {}: a side could not be measured (a disk point not strictly inside, or a non-finite coordinate)",
                self.worst.0
            ));
        }
        self
    }

    /// The check `layout_edge_length_mismatch`: `max |d − l| / l ≤ rel_tolerance`.
    pub fn check(&self, rel_tolerance: f64) -> Check {
        let name = "layout_edge_length_mismatch";
        if let Some(e) = &self.error {
            return failed(name, rel_tolerance, e.clone());
        }
        Check::at_most(
            name,
            finite_or_unbounded(self.max_rel),
            rel_tolerance,
            format!(
                "max |d(layout) - l| / l over {} face sides (worst: face {} side opposite corner {}); max |d - l| = {:.3e}",
                self.sides, self.worst.0, self.worst.1, self.max_abs
            ),
        )
    }
}

/// Why face `f` (corners `t`, target side lengths `l`, `n` points placed) cannot be measured:
/// a corner out of range, or a target length not finite and > 0.
fn face_input_error(f: usize, t: &[u32; 3], l: &[f64; 3], n: usize) -> Option<String> {
    if let Some(k) = (0..3).find(|&k| t[k] as usize >= n) {
        return Some(format!("face {f} corner {k}: vertex {} out of range ({n} placed)", t[k]));
    }
    (0..3)
        .find(|&k| !(l[k].is_finite() && l[k] > 0.0))
        .map(|k| format!("face {f}: target length {} opposite corner {k} is not finite and > 0", l[k]))
}

/// The rounding allowance of point `v` in ulps; missing or non-positive entries count 0.
fn ulps_of(ulps: &[f64], v: usize) -> f64 {
    ulps.get(v).copied().filter(|x| x.is_finite() && *x > 0.0).unwrap_or(0.0)
}

/// Measure every face side of a layout against its target length (see the module doc).
/// Never panics: an out-of-range index, a count mismatch, a non-positive target or a disk
/// point not strictly inside gives `error` / an unbounded value naming the face.
pub fn edge_length_mismatch(placement: Placement<'_>, triangles: &[[u32; 3]], lengths: &[[f64; 3]]) -> LengthMismatch {
    mismatch_beyond(placement, triangles, lengths, &[])
}

/// `sinh r` of a Poincaré-disk point at hyperbolic distance `r` from the origin,
/// `2|z| / ((1 − |z|)(1 + |z|))`: the hyperbolic displacement of `z` moved by a relative
/// rounding `δ` (`|Δz| = δ|z|`) is `δ·sinh r` to first order — the f64 resolution of a point
/// stored (or evaluated from a frame) in that chart, in units of `ε`. Infinite on or outside
/// the unit circle.
pub fn disk_resolution(z: [f64; 2]) -> f64 {
    let r = z[0].hypot(z[1]);
    if r < 1.0 {
        2.0 * r / ((1.0 - r) * (1.0 + r))
    } else {
        f64::INFINITY
    }
}

/// [`edge_length_mismatch`] for H², with each side's mismatch taken *beyond the f64
/// resolution of its two end points*: `max(0, |d − l| − ε·(u_a sinh r_a + u_b sinh r_b)) / l`
/// ([`disk_resolution`]; `u_v = ulps[v]` the rounding allowance of vertex `v` in ulps of its
/// chart, e.g. a few per arithmetic step that produced it; missing entries count 0), so that a side far shorter than what f64 coordinates resolve where
/// it lies (a side of 1e-6 at `|z| = 0.98`, where one ulp of `z` is 1e-14 of hyperbolic
/// length) is held to the arithmetic's own bound instead of a relative figure no chart of f64
/// points can meet. `max_abs` stays the raw `|d − l|`. For the plane and the sphere it is
/// [`edge_length_mismatch`]. A point moved by more than its allowance still fails.
pub fn edge_length_mismatch_resolved(placement: Placement<'_>, triangles: &[[u32; 3]], lengths: &[[f64; 3]], ulps: &[f64]) -> LengthMismatch {
    match placement {
        Placement::Disk(_) => mismatch_beyond(placement, triangles, lengths, ulps),
        _ => mismatch_beyond(placement, triangles, lengths, &[]),
    }
}

/// The H² figures of a layout in one pass over its sides: [`edge_length_mismatch`]
/// (`raw`), [`edge_length_mismatch_resolved`] with `ulps` (`resolved`), and `max_units`, the
/// largest `|d − l| / (ε (sinh r_a + sinh r_b))` over the sides where it is finite and the
/// scale positive (the worst side in units of the allowance's scale; 0 when there is none).
/// Each figure is the one its own function gives, bit for bit: the same distance and
/// resolution formulas ([`disk_distance`], [`disk_resolution`]), with each point's radius
/// computed once instead of once per side.
#[derive(Debug, Clone, PartialEq)]
pub struct DiskMismatches {
    /// [`edge_length_mismatch`] of the points.
    pub raw: LengthMismatch,
    /// [`edge_length_mismatch_resolved`] of the points.
    pub resolved: LengthMismatch,
    /// Largest mismatch in units of `ε (sinh r_a + sinh r_b)`.
    pub max_units: f64,
}

/// [`DiskMismatches`] of Poincaré-disk points (see there).
pub fn disk_edge_length_mismatches(points: &[[f64; 2]], triangles: &[[u32; 3]], lengths: &[[f64; 3]], ulps: &[f64]) -> DiskMismatches {
    let sides = 3 * triangles.len();
    let fail = |e: String| DiskMismatches { raw: LengthMismatch::unmeasured(sides, e.clone()), resolved: LengthMismatch::unmeasured(sides, e), max_units: 0.0 };
    if lengths.len() != triangles.len() {
        return fail(format!("{} face length triples for {} triangles", lengths.len(), triangles.len()));
    }
    let n = points.len();
    // per point: |z| (as disk_distance computes it) and sinh r (disk_resolution)
    let radius: Vec<f64> = points.iter().map(|z| z[0].hypot(z[1])).collect();
    let resolution: Vec<f64> = radius.iter().map(|&r| if r < 1.0 { 2.0 * r / ((1.0 - r) * (1.0 + r)) } else { f64::INFINITY }).collect();
    let u = |v: usize| ulps_of(ulps, v);
    let (mut raw, mut resolved, mut units) = (LengthMismatch::empty(sides), LengthMismatch::empty(sides), 0.0f64);
    for (f, (t, l)) in triangles.iter().zip(lengths).enumerate() {
        if let Some(e) = face_input_error(f, t, l, n) {
            return fail(e);
        }
        for k in 0..3 {
            let target = l[k];
            let (a, b) = (t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
            let (rz, rw) = (radius[a], radius[b]);
            let d = if !(rz < 1.0 && rw < 1.0) {
                f64::NAN
            } else {
                let den = ((1.0 - rz) * (1.0 + rz) * (1.0 - rw) * (1.0 + rw)).sqrt();
                2.0 * (crate::lengths::distance(points[a], points[b]) / den).asinh()
            };
            let abs = (d - target).abs();
            let rel_raw = abs / target;
            let rel_res = if !ulps.is_empty() { beyond(abs, f64::EPSILON * (u(a) * resolution[a] + u(b) * resolution[b]), target) } else { rel_raw };
            raw.record(abs, rel_raw, (f, k));
            resolved.record(abs, rel_res, (f, k));
            let scale = f64::EPSILON * (resolution[a] + resolution[b]);
            let x = abs / scale;
            if x.is_finite() && scale > 0.0 {
                units = units.max(x);
            }
        }
    }
    let (raw, resolved) = (raw.finish(), resolved.finish());
    DiskMismatches { raw, resolved, max_units: units }
}

/// `max(|d − l| − floor, 0) / l`, NaN where `|d − l|` or the floor is (a side that could not be
/// measured, or a point on or outside the circle, whose allowance is `0 · ∞`): `f64::max`
/// would turn such a NaN into 0, a pass.
fn beyond(abs: f64, floor: f64, target: f64) -> f64 {
    let x = abs - floor;
    if x.is_nan() {
        f64::NAN
    } else {
        x.max(0.0) / target
    }
}

fn mismatch_beyond(placement: Placement<'_>, triangles: &[[u32; 3]], lengths: &[[f64; 3]], ulps: &[f64]) -> LengthMismatch {
    let sides = 3 * triangles.len();
    if lengths.len() != triangles.len() {
        return LengthMismatch::unmeasured(sides, format!("{} face length triples for {} triangles", lengths.len(), triangles.len()));
    }
    let n = placement.len();
    let mut out = LengthMismatch::empty(sides);
    for (f, (t, l)) in triangles.iter().zip(lengths).enumerate() {
        if let Some(e) = face_input_error(f, t, l, n) {
            return LengthMismatch::unmeasured(sides, e);
        }
        for k in 0..3 {
            let target = l[k];
            let (a, b) = (t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
            let d = placement.distance(a, b);
            let abs = (d - target).abs();
            let rel = if !ulps.is_empty() {
                let floor = match placement {
                    Placement::Disk(p) => f64::EPSILON * (ulps_of(ulps, a) * disk_resolution(p[a]) + ulps_of(ulps, b) * disk_resolution(p[b])),
                    _ => 0.0,
                };
                beyond(abs, floor, target)
            } else {
                abs / target
            };
            out.record(abs, rel, (f, k));
        }
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_pass_disk_mismatches_equal_the_separate_figures() {
        // bit patterns (a NaN figure compares equal to itself)
        let bits = |m: &LengthMismatch| (m.sides, m.max_abs.to_bits(), m.max_rel.to_bits(), m.worst, m.error.clone());
        // points spread over the disk up to |z| = 0.995, a strip of faces, target lengths the
        // true distances times 1 ± 1e-9 ... 1e-6 (deterministic), ulps varying per point
        let pts: Vec<[f64; 2]> = (0..40)
            .map(|i| {
                let r = 0.995 * ((i as f64 * 0.37).sin().abs());
                let a = i as f64 * 2.399;
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let tris: Vec<[u32; 3]> = (0..38).map(|i| [i as u32, i as u32 + 1, i as u32 + 2]).collect();
        let lens: Vec<[f64; 3]> = tris
            .iter()
            .enumerate()
            .map(|(f, t)| {
                let mut l = [0.0; 3];
                for k in 0..3 {
                    let d = disk_distance(pts[t[(k + 1) % 3] as usize], pts[t[(k + 2) % 3] as usize]);
                    l[k] = d * (1.0 + 10f64.powi(-9 + ((f + k) % 4) as i32) * if (f + k) % 2 == 0 { 1.0 } else { -1.0 });
                }
                l
            })
            .collect();
        let ulps: Vec<f64> = (0..40).map(|i| 16.0 + 4.0 * (i % 7) as f64).collect();
        let dm = disk_edge_length_mismatches(&pts, &tris, &lens, &ulps);
        assert_eq!(bits(&dm.raw), bits(&edge_length_mismatch(Placement::Disk(&pts), &tris, &lens)));
        assert_eq!(bits(&dm.resolved), bits(&edge_length_mismatch_resolved(Placement::Disk(&pts), &tris, &lens, &ulps)));
        let mut units = 0.0f64;
        for (t, l) in tris.iter().zip(&lens) {
            for k in 0..3 {
                let (a, b) = (pts[t[(k + 1) % 3] as usize], pts[t[(k + 2) % 3] as usize]);
                let s = f64::EPSILON * (disk_resolution(a) + disk_resolution(b));
                let x = (disk_distance(a, b) - l[k]).abs() / s;
                if x.is_finite() && s > 0.0 {
                    units = units.max(x);
                }
            }
        }
        assert_eq!(dm.max_units.to_bits(), units.to_bits());
        assert!(dm.raw.max_rel > 1e-7 && dm.resolved.max_rel > 0.0 && dm.max_units > 1.0, "{dm:?}");
        // planted: one point moved by 1e-6 raises both figures, in both implementations alike
        let mut moved = pts.clone();
        moved[20][0] += 1e-6;
        let dm2 = disk_edge_length_mismatches(&moved, &tris, &lens, &ulps);
        assert!(dm2.raw.max_rel > dm.raw.max_rel && dm2.resolved.max_rel > dm.resolved.max_rel);
        assert_eq!(bits(&dm2.resolved), bits(&edge_length_mismatch_resolved(Placement::Disk(&moved), &tris, &lens, &ulps)));
        // a point outside the disk and an out-of-range index: the separate functions' errors
        moved[3] = [1.0, 0.0];
        let dm3 = disk_edge_length_mismatches(&moved, &tris, &lens, &ulps);
        assert_eq!(bits(&dm3.raw), bits(&edge_length_mismatch(Placement::Disk(&moved), &tris, &lens)));
        assert_eq!(bits(&dm3.resolved), bits(&edge_length_mismatch_resolved(Placement::Disk(&moved), &tris, &lens, &ulps)));
        assert!(dm3.raw.error.is_some());
        assert!(dm3.resolved.error.is_some(), "a point on the circle passed the resolved figure: {:?}", dm3.resolved);
        let far = vec![[0u32, 1, 99]];
        let dm4 = disk_edge_length_mismatches(&pts, &far, &lens[..1], &ulps);
        assert_eq!(bits(&dm4.resolved), bits(&edge_length_mismatch_resolved(Placement::Disk(&pts), &far, &lens[..1], &ulps)));
    }

    #[test]
    fn resolved_mismatch_fails_a_side_it_cannot_measure() {
        // A NaN coordinate or a point on the circle makes the side's distance NaN or ∞ and its
        // allowance 0·∞: the resolved figure must fail there, as the raw one does (f64::max
        // once turned that NaN into 0, a pass).
        let good = [[0.1, 0.0], [0.0, 0.1], [-0.1, 0.0]];
        let t = [[0u32, 1, 2]];
        let ls = [[disk_distance(good[1], good[2]), disk_distance(good[2], good[0]), disk_distance(good[0], good[1])]];
        let ok = edge_length_mismatch_resolved(Placement::Disk(&good), &t, &ls, &[16.0; 3]);
        assert!(ok.error.is_none() && ok.max_rel < 1e-14, "{ok:?}");
        for bad in [[f64::NAN, 0.0], [1.0, 0.0], [0.0, -2.0]] {
            let mut p = good;
            p[1] = bad;
            for ulps in [&[16.0; 3][..], &[0.0; 3][..]] {
                let one = edge_length_mismatch_resolved(Placement::Disk(&p), &t, &ls, ulps);
                assert!(one.error.is_some() && one.max_rel == crate::UNBOUNDED, "{bad:?} ulps {ulps:?}: {one:?}");
                let both = disk_edge_length_mismatches(&p, &t, &ls, ulps);
                assert!(both.resolved.error.is_some() && both.raw.error.is_some(), "{bad:?}: {both:?}");
            }
        }
    }

    #[test]
    fn resolved_mismatch_forgives_rounding_only() {
        // a side of hyperbolic length 1e-6 far out (|z| = 0.98): the exact points rounded to
        // f64 leave a relative mismatch far above 1e-9, the resolved one is 0; the same point
        // moved by 1e-12 (≈ 50 ulps there, 5e-11 of hyperbolic length) still fails
        let r0: f64 = 0.98;
        let d0 = 2.0 * r0.atanh();
        let l = 1e-6;
        let r1 = (0.5 * (d0 + l)).tanh();
        let p = [[r0, 0.0], [r1, 0.0], [r0, 1e-3]];
        let t = [[0u32, 1, 2]];
        let third = [disk_distance(p[1], p[2]), disk_distance(p[2], p[0])];
        let ls = [[third[0], third[1], l]];
        let raw = edge_length_mismatch(Placement::Disk(&p), &t, &ls);
        let res = edge_length_mismatch_resolved(Placement::Disk(&p), &t, &ls, &[16.0; 3]);
        assert!(res.max_rel <= 1e-9 && res.check(1e-9).pass, "{res:?} raw {raw:?}");
        let q = [[r0, 0.0], [r1 + 1e-12, 0.0], [r0, 1e-3]];
        let moved = edge_length_mismatch_resolved(Placement::Disk(&q), &t, &ls, &[16.0; 3]);
        assert!(!moved.check(1e-9).pass && moved.max_rel > 1e-6, "{moved:?}");
        assert!(disk_resolution([1.0, 0.0]).is_infinite());
    }

    #[test]
    fn exact_triangles_pass_and_a_moved_vertex_fails() {
        // an equilateral Euclidean triangle of side 1
        let p = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.75f64.sqrt()]];
        let t = [[0u32, 1, 2]];
        let l = [[1.0, 1.0, 1.0]];
        let m = edge_length_mismatch(Placement::Plane(&p), &t, &l);
        assert!(m.max_rel < 1e-15 && m.check(1e-12).pass);
        let q = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.75f64.sqrt() + 1e-6]];
        let m = edge_length_mismatch(Placement::Plane(&q), &t, &l);
        assert!(!m.check(1e-9).pass && m.max_rel > 1e-7);
        // hyperbolic: the disk point at distance d from 0 on the real axis is tanh(d/2)
        let d = 0.3f64;
        let z = [[0.0, 0.0], [(d / 2.0).tanh(), 0.0], [0.0, (d / 2.0).tanh()]];
        let c = (d.cosh() * d.cosh()).acosh(); // right angle at the origin
        let m = edge_length_mismatch(Placement::Disk(&z), &t, &[[c, d, d]]);
        assert!(m.max_rel < 1e-14, "{m:?}");
        // a point outside the disk is an unbounded failure naming the face
        let w = [[0.0, 0.0], [1.5, 0.0], [0.0, 0.5]];
        let m = edge_length_mismatch(Placement::Disk(&w), &t, &[[1.0, 1.0, 1.0]]);
        assert!(!m.check(1.0).pass && m.error.is_some());
        // sphere: an octant triangle, sides π/2
        let s = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let h = std::f64::consts::FRAC_PI_2;
        assert!(edge_length_mismatch(Placement::Sphere(&s), &t, &[[h, h, h]]).max_rel < 1e-15);
        // malformed input
        assert!(edge_length_mismatch(Placement::Plane(&p), &[[0, 1, 7]], &l).error.is_some());
        assert!(edge_length_mismatch(Placement::Plane(&p), &t, &[]).error.is_some());
    }
}

/// The optimality residual of a weighted geodesic mass center (dissertation Alg. 7) in the
/// Poincaré disk of curvature −1: `|Σ λ_i log_c(z_i)| / Σ λ_i`, the log map in the orthonormal
/// frame at `c`, re-derived here: the disk automorphism `w = (z − c)/(1 − c̄z)` moves `c` to 0
/// with a real positive derivative (no rotation of the frame), and `log_0(w) = 2·atanh|w| ·
/// w/|w|`. NaN when a point or the centre is not strictly inside the disk, the counts differ or
/// the total weight is not positive.
pub fn mass_center_gradient(points: &[[f64; 2]], weights: &[f64], center: [f64; 2]) -> f64 {
    let inside = |p: [f64; 2]| p[0].hypot(p[1]) < 1.0;
    if points.len() != weights.len() || !inside(center) {
        return f64::NAN;
    }
    let total: f64 = weights.iter().sum();
    if !(total > 0.0) {
        return f64::NAN;
    }
    let (cr, ci) = (center[0], center[1]);
    let (mut gx, mut gy) = (0.0f64, 0.0f64);
    for (p, &l) in points.iter().zip(weights) {
        if !inside(*p) {
            return f64::NAN;
        }
        // w = (z − c) / (1 − conj(c) z)
        let (nr, ni) = (p[0] - cr, p[1] - ci);
        let (dr, di) = (1.0 - (cr * p[0] + ci * p[1]), -(cr * p[1] - ci * p[0]));
        let d2 = dr * dr + di * di;
        let (wr, wi) = ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2);
        let r = wr.hypot(wi);
        if r > 0.0 {
            let s = 2.0 * r.atanh() / r;
            gx += l * s * wr;
            gy += l * s * wi;
        }
    }
    gx.hypot(gy) / total
}

//! Fold-overs of a planar map and of a map to the sphere, counted with this crate's EXACT
//! orientation predicates ([`crate::exact::orient2d`], [`crate::exact::orient3d`]).
//!
//! * Planar ([`flip_report`]): the orientation of face `[a, b, c]` is the exact sign of
//!   `det[uv_b − uv_a, uv_c − uv_a]`; a face is *zero-area* when that sign is 0 (collinear or
//!   repeated corners, counted apart), *flipped* when it is opposite to the expected
//!   orientation, *positive* otherwise.
//! * Sphere ([`sphere_flips`]): a face is flipped when its normal `(b − a) × (c − a)` points
//!   into the sphere, i.e. when the exact `orient3d(a, b, c, origin) > 0` (the origin is on the
//!   normal's side); zero when the face's plane passes through the origin or it is degenerate.
//!
//! Expected orientation: counter-clockwise in the plane / outward on the sphere, or whichever
//! of the two non-zero signs the majority of faces has (ties go to counter-clockwise/outward),
//! or the sign of the map's total signed area (plane: `Σ_f det[b − a, c − a]`, the shoelace
//! sum `Σ_f (x_a y_b − x_b y_a + x_b y_c − x_c y_b + x_c y_a − x_a y_c)`) / signed volume
//! (sphere: `Σ_f det[a; b; c]`, six times the volume enclosed by outward faces), decided
//! EXACTLY ([`signed_area_sign`], [`signed_volume_sign`]; a total of exactly 0 goes to
//! counter-clockwise/outward).
//! `flipped_area_ratio` = (Σ area of flipped faces) / (Σ area of all faces), f64, unsigned
//! areas (planar or 3D), 0 when the total is 0.
use crate::check::Check;
use crate::exact::{orient2d, orient3d, Sign};
use crate::lengths::distance;
use crate::finite_or_unbounded;
use serde::{Deserialize, Serialize};

/// Which orientation counts as "not flipped".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ExpectedOrientation {
    /// Counter-clockwise in the plane; outward normals on the sphere.
    CounterClockwise,
    /// The majority orientation among the non-degenerate faces.
    Majority,
    /// The orientation of the total signed area (plane) / signed volume (sphere), exact.
    SignedArea,
}

/// Counts of the exact orientation classes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlipReport {
    /// `"flips"` (planar) or `"sphere_flips"`.
    pub name: String,
    /// Number of faces.
    pub n_faces: usize,
    /// Faces with the expected orientation.
    pub positive: usize,
    /// Faces with the opposite orientation.
    pub flipped: usize,
    /// Faces of exactly zero (signed) area / coplanar with the origin.
    pub zero_area: usize,
    /// Faces with an out-of-range index or a non-finite coordinate.
    pub invalid: usize,
    /// The flipped faces.
    pub flipped_faces: Vec<usize>,
    /// The zero-area faces.
    pub zero_area_faces: Vec<usize>,
    /// The invalid faces.
    pub invalid_faces: Vec<usize>,
    /// The orientation counted as expected: `Positive` = counter-clockwise / outward.
    pub reference: Sign,
    /// Area of flipped faces over total area (0 ≤ ratio ≤ 1).
    pub flipped_area_ratio: f64,
}

impl FlipReport {
    /// One check: value = flipped + zero-area + invalid faces, tolerance 0.
    pub fn check(&self) -> Check {
        let bad = self.flipped + self.zero_area + self.invalid;
        let mut detail = format!(
            "{} positive, {} flipped, {} zero-area, {} invalid of {} faces (reference {}); flipped area ratio {:.3e}",
            self.positive,
            self.flipped,
            self.zero_area,
            self.invalid,
            self.n_faces,
            if self.reference == Sign::Negative { "clockwise/inward" } else { "counter-clockwise/outward" },
            self.flipped_area_ratio
        );
        if let Some(f) = self.flipped_faces.first() {
            detail.push_str(&format!("; first flipped face {f}"));
        }
        if let Some(f) = self.zero_area_faces.first() {
            detail.push_str(&format!("; first zero-area face {f}"));
        }
        if let Some(f) = self.invalid_faces.first() {
            detail.push_str(&format!("; first invalid face {f}"));
        }
        Check::at_most(&self.name, bad as f64, 0.0, detail)
    }
}

impl From<&FlipReport> for Check {
    fn from(r: &FlipReport) -> Check {
        r.check()
    }
}

fn classify(
    name: &str,
    signs: Vec<Option<Sign>>,
    areas: Vec<f64>,
    expected: ExpectedOrientation,
    outward: Sign,
    total: impl FnOnce() -> Sign,
) -> FlipReport {
    let pos = signs.iter().filter(|s| **s == Some(outward)).count();
    let neg = signs.iter().filter(|s| **s == Some(outward.reversed())).count();
    let reference = match expected {
        ExpectedOrientation::CounterClockwise => outward,
        ExpectedOrientation::Majority => {
            if neg > pos {
                outward.reversed()
            } else {
                outward
            }
        }
        // The totals are positive for counter-clockwise / outward maps.
        ExpectedOrientation::SignedArea => {
            if total() == Sign::Negative {
                outward.reversed()
            } else {
                outward
            }
        }
    };
    let mut r = FlipReport {
        name: name.to_string(),
        n_faces: signs.len(),
        positive: 0,
        flipped: 0,
        zero_area: 0,
        invalid: 0,
        flipped_faces: Vec::new(),
        zero_area_faces: Vec::new(),
        invalid_faces: Vec::new(),
        // Report in the planar convention: Positive = counter-clockwise / outward.
        reference: if reference == outward { Sign::Positive } else { Sign::Negative },
        flipped_area_ratio: 0.0,
    };
    let (mut flipped_area, mut total_area) = (0.0f64, 0.0f64);
    for (f, s) in signs.iter().enumerate() {
        match s {
            None => {
                r.invalid += 1;
                r.invalid_faces.push(f);
                continue;
            }
            Some(Sign::Zero) => {
                r.zero_area += 1;
                r.zero_area_faces.push(f);
            }
            Some(s) if *s == reference => r.positive += 1,
            Some(_) => {
                r.flipped += 1;
                r.flipped_faces.push(f);
                flipped_area += areas[f];
            }
        }
        total_area += areas[f];
    }
    r.flipped_area_ratio = if total_area > 0.0 && total_area.is_finite() {
        (flipped_area / total_area).min(1.0)
    } else if r.flipped > 0 {
        1.0
    } else {
        0.0
    };
    r
}

/// Exact flip count of a planar map `uv` (one point per vertex) on `triangles`.
pub fn flip_report(triangles: &[[u32; 3]], uv: &[[f64; 2]], expected: ExpectedOrientation) -> FlipReport {
    let mut signs = Vec::with_capacity(triangles.len());
    let mut areas = Vec::with_capacity(triangles.len());
    for t in triangles {
        let p: Option<Vec<[f64; 2]>> = t.iter().map(|&v| uv.get(v as usize).copied()).collect();
        match p {
            Some(p) => {
                signs.push(orient2d(p[0], p[1], p[2]));
                let cross = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
                areas.push(if cross.is_finite() { 0.5 * cross.abs() } else { 0.0 });
            }
            None => {
                signs.push(None);
                areas.push(0.0);
            }
        }
    }
    classify("flips", signs, areas, expected, Sign::Positive, || signed_area_sign(triangles, uv))
}

/// Exact inward-normal count of a map to the sphere (`points` one per vertex, centred at the
/// origin). `CounterClockwise` expects outward normals.
pub fn sphere_flips(triangles: &[[u32; 3]], points: &[[f64; 3]], expected: ExpectedOrientation) -> FlipReport {
    let mut signs = Vec::with_capacity(triangles.len());
    let mut areas = Vec::with_capacity(triangles.len());
    for t in triangles {
        let p: Option<Vec<[f64; 3]>> = t.iter().map(|&v| points.get(v as usize).copied()).collect();
        match p {
            Some(p) => {
                // orient3d(a, b, c, 0) < 0 <=> the origin is behind the face <=> outward normal.
                signs.push(orient3d(p[0], p[1], p[2], [0.0; 3]));
                let u = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
                let v = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
                let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
                let a = 0.5 * distance([0.0; 3], n);
                areas.push(if a.is_finite() { a } else { 0.0 });
            }
            None => {
                signs.push(None);
                areas.push(0.0);
            }
        }
    }
    classify("sphere_flips", signs, areas, expected, Sign::Negative, || signed_volume_sign(triangles, points))
}

/// Can the f64 filter of the totals be trusted for this coordinate (no underflow or overflow
/// in products of up to three coordinates and their sums)?
fn filter_safe(x: f64) -> bool {
    const LO: f64 = 4.909093465297727e-91; // 2^-300
    const HI: f64 = 2.037035976334486e90; // 2^300
    x == 0.0 || (x.abs() >= LO && x.abs() <= HI)
}

/// The faces whose corners are all in range and finite, with their corner points.
fn valid_faces<'a, const N: usize>(
    triangles: &'a [[u32; 3]],
    pts: &'a [[f64; N]],
) -> impl Iterator<Item = [[f64; N]; 3]> + 'a {
    triangles.iter().filter_map(move |t| {
        let a = *pts.get(t[0] as usize)?;
        let b = *pts.get(t[1] as usize)?;
        let c = *pts.get(t[2] as usize)?;
        [a, b, c].iter().all(|p| p.iter().all(|x| x.is_finite())).then_some([a, b, c])
    })
}

/// Exact sign of the total signed area `Σ_f det[b − a, c − a]` of a planar map (faces with an
/// out-of-range index or a non-finite coordinate are left out). The shoelace form has
/// products of input coordinates only: the f64 sum of the `6F` products `p̂` is within
/// `(6F + 1)·ε·Σ|p̂|` of the exact value (each product rounds by ≤ u|p|, the sum by ≤
/// (n − 1)u Σ|terms|, ε = 2u) when no coordinate is outside `[2⁻³⁰⁰, 2³⁰⁰]`; otherwise, or when
/// the filter cannot decide, the sum is evaluated exactly in integers over the common
/// power-of-two denominator of all coordinates.
pub fn signed_area_sign(triangles: &[[u32; 3]], uv: &[[f64; 2]]) -> Sign {
    let faces: Vec<[[f64; 2]; 3]> = valid_faces(triangles, uv).collect();
    let (mut s, mut mag, mut safe) = (0.0f64, 0.0f64, true);
    for f in &faces {
        for k in 0..3 {
            let (p, q) = (f[k], f[(k + 1) % 3]);
            safe &= filter_safe(p[0]) && filter_safe(p[1]);
            let (x, y) = (p[0] * q[1], q[0] * p[1]);
            s += x - y;
            mag += x.abs() + y.abs();
        }
    }
    let bound = (6.0 * faces.len() as f64 + 2.0) * f64::EPSILON * mag;
    if safe && s.is_finite() && bound.is_finite() && s.abs() > bound {
        return Sign::of(s);
    }
    exact_total_sign(&faces, |c| {
        let mut t = num_bigint::BigInt::from(0);
        for k in 0..3 {
            let j = (k + 1) % 3;
            t += &c[2 * k] * &c[2 * j + 1] - &c[2 * j] * &c[2 * k + 1];
        }
        t
    })
}

/// The exact sign of `Σ_f term(face)`, each face's coordinates (flattened, `N·3` per face)
/// scaled to integers over the common power-of-two denominator of all coordinates: the exact
/// fallback of [`signed_area_sign`] and [`signed_volume_sign`].
fn exact_total_sign<const N: usize>(
    faces: &[[[f64; N]; 3]],
    term: impl Fn(&[num_bigint::BigInt]) -> num_bigint::BigInt,
) -> Sign {
    let coords: Vec<f64> = faces.iter().flat_map(|f| f.iter().flat_map(|p| p.iter().copied())).collect();
    let n = crate::exact::common_scale(&coords);
    let mut total = num_bigint::BigInt::from(0);
    for c in n.chunks(3 * N) {
        total += term(c);
    }
    Sign::of_bigint(&total)
}

/// Exact sign of the total signed volume `Σ_f det[a; b; c]` (six times the volume enclosed,
/// positive for outward normals) of a map to the sphere; faces with an out-of-range index or
/// a non-finite coordinate are left out. Filter: each triple product rounds by ≤ 2u(1+u)|p|,
/// the sum of `6F` of them by ≤ (n − 1)u Σ|terms|: bound `(6F + 3)·ε·Σ|p̂|`, trusted when every
/// coordinate is 0 or in `[2⁻³⁰⁰, 2³⁰⁰]`; otherwise exact integers as in [`signed_area_sign`].
pub fn signed_volume_sign(triangles: &[[u32; 3]], points: &[[f64; 3]]) -> Sign {
    let faces: Vec<[[f64; 3]; 3]> = valid_faces(triangles, points).collect();
    let (mut s, mut mag, mut safe) = (0.0f64, 0.0f64, true);
    // det[a; b; c] = Σ over the 6 permutations σ of sgn(σ)·a_σ0 b_σ1 c_σ2.
    const PERMS: [([usize; 3], bool); 6] =
        [([0, 1, 2], true), ([1, 2, 0], true), ([2, 0, 1], true), ([0, 2, 1], false), ([2, 1, 0], false), ([1, 0, 2], false)];
    for f in &faces {
        safe &= f.iter().all(|p| p.iter().all(|&x| filter_safe(x)));
        for (p, plus) in PERMS {
            let t = f[0][p[0]] * f[1][p[1]] * f[2][p[2]];
            s += if plus { t } else { -t };
            mag += t.abs();
        }
    }
    let bound = (6.0 * faces.len() as f64 + 3.0) * f64::EPSILON * mag;
    if safe && s.is_finite() && bound.is_finite() && s.abs() > bound {
        return Sign::of(s);
    }
    exact_total_sign(&faces, |c| {
        let mut t = num_bigint::BigInt::from(0);
        for (p, plus) in PERMS {
            let x = &c[p[0]] * &c[3 + p[1]] * &c[6 + p[2]];
            if plus {
                t += x;
            } else {
                t -= x;
            }
        }
        t
    })
}

/// `max_i | |p_i| − 1 |` (how far the points are from the unit sphere), absolute, in units of
/// the radius.
pub fn on_unit_sphere(points: &[[f64; 3]], tolerance: f64) -> Check {
    let (mut worst, mut at) = (0.0f64, 0usize);
    for (i, p) in points.iter().enumerate() {
        let d = (distance([0.0; 3], *p) - 1.0).abs();
        if crate::worse(d, worst) {
            worst = d;
            at = i;
        }
    }
    Check::at_most("on_unit_sphere", finite_or_unbounded(worst), tolerance, format!("worst point {at}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_area_decides_the_reference_not_the_majority() {
        // One large counter-clockwise face and three small clockwise ones: the majority is
        // clockwise, the total signed area counter-clockwise.
        let uv = vec![[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [20.0, 20.0], [21.0, 20.0], [20.0, 21.0]];
        let tris = vec![[0, 1, 2], [3, 5, 4], [3, 5, 4], [3, 5, 4]];
        assert_eq!(signed_area_sign(&tris, &uv), Sign::Positive);
        let m = flip_report(&tris, &uv, ExpectedOrientation::Majority);
        assert_eq!((m.flipped, m.reference), (1, Sign::Negative));
        let a = flip_report(&tris, &uv, ExpectedOrientation::SignedArea);
        assert_eq!((a.flipped, a.reference, a.flipped_faces.clone()), (3, Sign::Positive, vec![1, 2, 3]));
        // Mirrored: everything reverses.
        let mir: Vec<[f64; 2]> = uv.iter().map(|p| [-p[0], p[1]]).collect();
        assert_eq!(signed_area_sign(&tris, &mir), Sign::Negative);
        let b = flip_report(&tris, &mir, ExpectedOrientation::SignedArea);
        assert_eq!((b.flipped, b.reference), (3, Sign::Negative));
    }

    #[test]
    fn signed_area_exact_on_cancellation() {
        // Two faces of opposite orientation whose areas differ by far less than f64 rounding
        // of their products: the exact stage decides; compare with rationals.
        let e = f64::EPSILON;
        let uv = vec![[0.0, 0.0], [1.0 + e, 0.0], [0.0, 1.0], [1e-20, 1e-20], [1.0, 1e-20], [1e-20, 1.0]];
        let tris = vec![[0, 1, 2], [3, 5, 4]];
        let r = |x: f64| crate::exact::rational(x).unwrap();
        let mut total = num_rational::BigRational::from_integer(0.into());
        for t in &tris {
            for k in 0..3 {
                let (p, q) = (uv[t[k] as usize], uv[t[(k + 1) % 3] as usize]);
                total += r(p[0]) * r(q[1]) - r(q[0]) * r(p[1]);
            }
        }
        assert_eq!(signed_area_sign(&tris, &uv), Sign::of_rational(&total));
        // Exact zero: a face and its mirror image.
        let z = vec![[0.1, 0.3], [0.7, 0.2], [0.4, 0.9]];
        assert_eq!(signed_area_sign(&[[0, 1, 2], [0, 2, 1]], &z), Sign::Zero);
        assert_eq!(signed_area_sign(&[], &z), Sign::Zero);
    }

    #[test]
    fn signed_volume_of_an_octahedron() {
        let p = vec![[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
        // outward faces
        let t: Vec<[u32; 3]> = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        assert_eq!(signed_volume_sign(&t, &p), Sign::Positive);
        let s = sphere_flips(&t, &p, ExpectedOrientation::SignedArea);
        assert_eq!((s.flipped, s.reference), (0, Sign::Positive));
        let inv: Vec<[u32; 3]> = t.iter().map(|f| [f[0], f[2], f[1]]).collect();
        assert_eq!(signed_volume_sign(&inv, &p), Sign::Negative);
        let s = sphere_flips(&inv, &p, ExpectedOrientation::SignedArea);
        assert_eq!((s.flipped, s.reference), (0, Sign::Negative));
        // one face reversed: it is the one flipped
        let mut one = t.clone();
        one[3] = [3, 4, 0];
        let s = sphere_flips(&one, &p, ExpectedOrientation::SignedArea);
        assert_eq!(s.flipped_faces, vec![3]);
    }
}

//! Discrete Gauss–Bonnet (dissertation Thm 3.8) and curvature comparisons, with the crate's own
//! angle formulas in E², H² and S².
//!
//! **Curvature.** The angle-deficit curvature of vertex `i` is `K_i = 2π − Σ θ` at an interior
//! vertex and `K_i = π − Σ θ` at a boundary vertex (one on an edge with a single face), the sum
//! running over the corner angles at `i` (radians).
//!
//! **Theorem.** For a triangulated surface with the metric of constant background curvature
//! `λ` on every face, `Σ_i K_i + λ·Area = 2π χ`, `χ = V − E + F` counted from the triangles by
//! this crate (V = referenced vertices, E = distinct undirected sides).
//!
//! **Angles** (all from side lengths, `l[k]` opposite corner k, semi-perimeter `s`,
//! `x_k = s − l_k`, computed from Kahan's sorted factors so that needles stay accurate):
//! * E²: `tan(θ_k/2) = √(x_i x_j / (s x_k))` (half-angle form of the cosine law);
//! * H² (λ = −1): `tan(θ_k/2) = √(sinh x_i sinh x_j / (sinh s sinh x_k))`, the half-angle form
//!   of the hyperbolic cosine law `cosh l_k = cosh l_i cosh l_j − sinh l_i sinh l_j cos θ_k`;
//! * S² (λ = +1): `tan(θ_k/2) = √(sin x_i sin x_j / (sin s sin x_k))`.
//!
//! A general `λ ≠ 0` rescales the lengths by `√|λ|` to the unit model.
//! **Area**: Heron `¼√((a+b+c)(−a+b+c)(a−b+c)(a+b−c))` in E²; `(π − Σθ)/|λ|` for `λ < 0`;
//! `(Σθ − π)/λ` for `λ > 0`. Hence `λ·Area_f = Σθ_f − π` for `λ ≠ 0`.
//!
//! A face whose lengths are not a triangle (decided exactly,
//! [`crate::triangle_inequality`]) has no angles: the check fails and names it.
use crate::check::Check;
use crate::lengths::{boundary_vertices, euler_counts, face_lengths_from_positions, vertex_extent};
use crate::triangle_inequality::{triangle_valid, Geometry};
use crate::{failed, finite_or_unbounded, neumaier_sum, UNBOUNDED};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Kahan's factors `[2x_0, 2x_1, 2x_2, 2s]` (`x_k = s − l_k`), accurate for valid triangles.
fn heron_factors(l: [f64; 3]) -> [f64; 4] {
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| l[j].total_cmp(&l[i]));
    let (a, b, c) = (l[idx[0]], l[idx[1]], l[idx[2]]);
    let mut f = [0.0; 4];
    f[idx[0]] = c - (a - b);
    f[idx[1]] = c + (a - b);
    f[idx[2]] = a + (b - c);
    f[3] = a + (b + c);
    f
}

/// Corner angles (radians) of a Euclidean triangle with side lengths `l` (`l[k]` opposite corner
/// k); `None` when the lengths are not a non-degenerate triangle.
pub fn euclidean_angles(l: [f64; 3]) -> Option<[f64; 3]> {
    if !triangle_valid(l, Geometry::Euclidean) {
        return None;
    }
    // Angles do not depend on scale. Kahan's factors are formed at the input scale (halved
    // by an exact power of two only when the sum could overflow), and each
    // `tan²(θ_k/2) = (x_i x_j)/(s x_k)` is evaluated as mantissa × 2^exponent, so that factors
    // whose ratio exceeds the f64 range (a needle with sides 1e308 and 1e-12) neither
    // underflow to 0/0 nor overflow.
    let f = heron_factors(l);
    let f16 = heron_factors([l[0] / 16.0, l[1] / 16.0, l[2] / 16.0]);
    // a factor that overflowed is taken from the lengths / 16 (it is then a sum of large
    // lengths, where the tiny ones' lost bits do not matter)
    let part = |k: usize| {
        if f[k].is_finite() {
            split_pow2(f[k])
        } else {
            let (m, e) = split_pow2(f16[k]);
            (m, e + 4)
        }
    };
    let parts = [part(0), part(1), part(2), part(3)];
    let mut th = [0.0; 3];
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let (num, den) = (parts[i].0 * parts[j].0, parts[3].0 * parts[k].0);
        th[k] = if num == 0.0 {
            0.0
        } else if den == 0.0 {
            PI
        } else {
            // num/den in [1/4, 4) times 2^e; sqrt halves the exponent (odd e: fold one 2 in)
            let e = parts[i].1 + parts[j].1 - parts[3].1 - parts[k].1;
            let (q, e) = if e % 2 == 0 { (num / den, e) } else { (2.0 * num / den, e - 1) };
            let t = q.sqrt() * pow2(e / 2);
            2.0 * t.atan()
        };
    }
    finite(th)
}

/// `x = m · 2^e` with `m ∈ [1, 2)` for finite `x > 0` (subnormals included); `(0, 0)` for 0.
/// Read off the bits (exact: `m` is `x`'s significand, `e` its exponent; a subnormal is first
/// scaled by the exact `2^64`).
fn split_pow2(x: f64) -> (f64, i32) {
    if !(x.is_finite() && x > 0.0) {
        return (if x.is_finite() { 0.0 } else { x }, 0);
    }
    let (y, shift) = if x < f64::MIN_POSITIVE { (x * TWO_POW_64, 64) } else { (x, 0) };
    let bits = y.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32 - 1023 - shift;
    (f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52)), e)
}

/// `2^64`, exact.
const TWO_POW_64: f64 = 18_446_744_073_709_551_616.0;

/// `2^e` saturating to 0 / infinity outside the f64 range (exact inside it, subnormals too),
/// built from the bits.
fn pow2(e: i32) -> f64 {
    if e > 1023 {
        f64::INFINITY
    } else if e >= -1022 {
        f64::from_bits(((e + 1023) as u64) << 52)
    } else if e >= -1074 {
        f64::from_bits(1u64 << (e + 1074))
    } else {
        0.0
    }
}

/// Exact power-of-two rescaling that brings the largest magnitude `m` (finite, `> 0`) into
/// `[1, 2)`: `2^-e` applied as two representable factors (a single `2^1074` would overflow for
/// subnormal `m`). Used where a quantity is scale-invariant (Euclidean angles, area ratios), so
/// that subnormal or huge inputs neither underflow nor overflow in products of lengths; values
/// far below `m` (ratios under 2^-1074) may still underflow, as they would at unit scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pow2Scale {
    factors: [f64; 2],
}

impl Pow2Scale {
    /// The rescaling for the largest magnitude `m` (identity for 0, NaN, infinity).
    pub fn for_max(m: f64) -> Pow2Scale {
        if !(m.is_finite() && m > 0.0) {
            return Pow2Scale { factors: [1.0, 1.0] };
        }
        // exponent of m: m in [2^e, 2^(e+1)), also for subnormals (`pow2`, not `powi`: a
        // negative `powi` is `1 / 2^|e|`, which is 0 below 2^-1023)
        let e = split_pow2(m).1;
        let h = -e / 2;
        Pow2Scale { factors: [pow2(h), pow2(-e - h)] }
    }
    /// `x` times `2^-e` (exact unless the result underflows).
    pub fn apply(self, x: f64) -> f64 {
        x * self.factors[0] * self.factors[1]
    }
}

/// `Some(th)` when every angle is finite (extreme inputs can overflow or underflow).
fn finite(th: [f64; 3]) -> Option<[f64; 3]> {
    th.iter().all(|t| t.is_finite()).then_some(th)
}

/// Area of a Euclidean triangle by Heron's formula in Kahan's stable form; `None` when the
/// lengths are not a non-degenerate triangle.
pub fn heron_area(l: [f64; 3]) -> Option<f64> {
    if !triangle_valid(l, Geometry::Euclidean) {
        return None;
    }
    let f = heron_factors(l);
    let a = 0.25 * (f[0] * f[1]).sqrt() * (f[2] * f[3]).sqrt();
    a.is_finite().then_some(a)
}

/// `ln sinh x` for `x > 0`, without overflow.
fn ln_sinh(x: f64) -> f64 {
    if x < 20.0 {
        x.sinh().ln()
    } else {
        x - std::f64::consts::LN_2 + (-(-2.0 * x).exp()).ln_1p()
    }
}

/// Corner angles of a triangle in the hyperbolic plane of curvature −1 with side lengths `l`;
/// `None` when the lengths violate the strict triangle inequality.
pub fn hyperbolic_angles(l: [f64; 3]) -> Option<[f64; 3]> {
    if !triangle_valid(l, Geometry::Hyperbolic) {
        return None;
    }
    let f = heron_factors(l);
    let ls = [ln_sinh(0.5 * f[0]), ln_sinh(0.5 * f[1]), ln_sinh(0.5 * f[2]), ln_sinh(0.5 * f[3])];
    let mut th = [0.0; 3];
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        th[k] = 2.0 * (0.5 * (ls[i] + ls[j] - ls[3] - ls[k])).exp().atan();
    }
    finite(th)
}

/// Corner angles of a triangle on the unit sphere with side lengths `l` (radians of arc);
/// `None` unless the strict triangle inequalities hold and the perimeter is `< 2π`.
pub fn spherical_angles(l: [f64; 3]) -> Option<[f64; 3]> {
    if !triangle_valid(l, Geometry::Spherical) {
        return None;
    }
    let f = heron_factors(l);
    let r = [
        (0.5 * f[0]).sin().max(0.0).sqrt(),
        (0.5 * f[1]).sin().max(0.0).sqrt(),
        (0.5 * f[2]).sin().max(0.0).sqrt(),
        (0.5 * f[3]).sin().max(0.0).sqrt(),
    ];
    let mut th = [0.0; 3];
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        th[k] = 2.0 * (r[i] * r[j]).atan2(r[3] * r[k]);
    }
    finite(th)
}

/// Corner angles of a triangle with side lengths `l` in the plane of constant curvature
/// `lambda` (lengths rescaled by `√|λ|` to H² or S²); `None` for an invalid triangle or a
/// non-finite `lambda`.
pub fn corner_angles(l: [f64; 3], lambda: f64) -> Option<[f64; 3]> {
    if !lambda.is_finite() {
        return None;
    }
    if lambda == 0.0 {
        euclidean_angles(l)
    } else {
        let s = lambda.abs().sqrt();
        let m = [l[0] * s, l[1] * s, l[2] * s];
        if lambda < 0.0 {
            hyperbolic_angles(m)
        } else {
            spherical_angles(m)
        }
    }
}

/// Area of a triangle with side lengths `l` in curvature `lambda` (see the module doc).
pub fn triangle_area(l: [f64; 3], lambda: f64) -> Option<f64> {
    if lambda == 0.0 {
        return heron_area(l);
    }
    let th = corner_angles(l, lambda)?;
    Some((th[0] + th[1] + th[2] - PI) / lambda)
}

/// Everything the Gauss–Bonnet check measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaussBonnetReport {
    /// Angle-deficit curvature per vertex index `0..=max index` (0 for unreferenced indices).
    pub curvature: Vec<f64>,
    /// Per vertex: on a boundary edge?
    pub is_boundary: Vec<bool>,
    /// `Σ K_i` (compensated sum).
    pub total_curvature: f64,
    /// Total area in the background geometry when computed from lengths (`None` from angles).
    pub area: Option<f64>,
    /// The term `λ·Area` used in the residual.
    pub lambda_area: f64,
    /// χ = V − E + F.
    pub euler_characteristic: i64,
    /// Edges in more than two faces (the theorem does not apply; reported).
    pub nonmanifold_edges: usize,
    /// Faces without valid angles (invalid lengths or non-finite angles).
    pub invalid_faces: Vec<usize>,
    /// `|Σ K_i + λ·Area − 2πχ|` in radians ([`UNBOUNDED`] when undefined).
    pub residual: f64,
    /// The tolerance on the residual (radians, absolute).
    pub tolerance: f64,
    /// Why the input could not be evaluated, if so.
    pub input_error: Option<String>,
}

impl GaussBonnetReport {
    /// The check: `gauss_bonnet_residual`, value = residual, passes when ≤ tolerance.
    pub fn check(&self) -> Check {
        let mut detail = format!(
            "sum K = {:.12}, lambda*Area = {:.12}, 2*pi*chi = {:.12} (chi = {})",
            self.total_curvature,
            self.lambda_area,
            2.0 * PI * self.euler_characteristic as f64,
            self.euler_characteristic
        );
        if let Some(e) = &self.input_error {
            detail = e.clone();
        }
        if let Some(f) = self.invalid_faces.first() {
            detail.push_str(&format!("; {} faces without valid angles, first {f}", self.invalid_faces.len()));
        }
        if self.nonmanifold_edges > 0 {
            detail.push_str(&format!("; {} non-manifold edges", self.nonmanifold_edges));
        }
        Check::at_most("gauss_bonnet_residual", self.residual, self.tolerance, detail)
    }
}

impl From<&GaussBonnetReport> for Check {
    fn from(r: &GaussBonnetReport) -> Check {
        r.check()
    }
}

fn error_report(msg: String, tolerance: f64) -> GaussBonnetReport {
    GaussBonnetReport {
        curvature: Vec::new(),
        is_boundary: Vec::new(),
        total_curvature: 0.0,
        area: None,
        lambda_area: 0.0,
        euler_characteristic: 0,
        nonmanifold_edges: 0,
        invalid_faces: Vec::new(),
        residual: UNBOUNDED,
        tolerance,
        input_error: Some(msg),
    }
}

/// Angle-deficit curvature per vertex index from per-face corner angles
/// (`corner_angles[f][k]` = angle at corner k of face f, radians); boundary vertices get
/// `π − Σθ`. Unreferenced indices get 0.
pub fn angle_deficits(triangles: &[[u32; 3]], corner_angles: &[[f64; 3]]) -> Result<Vec<f64>, crate::InputError> {
    if triangles.len() != corner_angles.len() {
        return Err(crate::InputError::LengthMismatch {
            what: "corner_angles vs triangles",
            expected: triangles.len(),
            found: corner_angles.len(),
        });
    }
    let n = vertex_extent(triangles);
    let boundary = boundary_vertices(triangles, n);
    Ok(deficits(triangles, corner_angles, &boundary))
}

fn deficits(triangles: &[[u32; 3]], angles: &[[f64; 3]], boundary: &[bool]) -> Vec<f64> {
    let n = boundary.len();
    // each vertex's corner angles in face order (one flat array by vertex, the same order
    // per vertex as pushing them face by face)
    let mut start = vec![0usize; n + 1];
    for t in triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut flat = vec![0.0f64; start[n]];
    for (t, a) in triangles.iter().zip(angles) {
        for k in 0..3 {
            let v = t[k] as usize;
            flat[fill[v]] = a[k];
            fill[v] += 1;
        }
    }
    (0..n)
        .map(|v| {
            let s = &flat[start[v]..start[v + 1]];
            if s.is_empty() {
                0.0
            } else {
                let base = if boundary[v] { PI } else { 2.0 * PI };
                base - neumaier_sum(s.iter().copied())
            }
        })
        .collect()
}

fn finish(
    triangles: &[[u32; 3]],
    angles: &[[f64; 3]],
    invalid_faces: Vec<usize>,
    area: Option<f64>,
    lambda_area: f64,
    tolerance: f64,
) -> GaussBonnetReport {
    let n = vertex_extent(triangles);
    let edges = crate::lengths::edge_runs(triangles);
    let is_boundary = crate::lengths::boundary_vertices_of(&edges, n);
    let curvature = deficits(triangles, angles, &is_boundary);
    let counts = crate::lengths::euler_counts_of(triangles, &edges);
    let total = neumaier_sum(curvature.iter().copied());
    let chi = counts.euler_characteristic;
    let residual = if invalid_faces.is_empty() {
        finite_or_unbounded((total + lambda_area - 2.0 * PI * chi as f64).abs())
    } else {
        UNBOUNDED
    };
    GaussBonnetReport {
        curvature,
        is_boundary,
        total_curvature: total,
        area,
        lambda_area,
        euler_characteristic: chi,
        nonmanifold_edges: counts.nonmanifold_edges,
        invalid_faces,
        residual,
        tolerance,
        input_error: None,
    }
}

/// Thm 3.8 from per-face side lengths (`l[k]` opposite corner k) in background curvature
/// `lambda` (0 = E², −1 = H², +1 = S², any finite value by rescaling): residual
/// `|Σ K_i + λ·Area − 2πχ|` in radians, compared with `tolerance` (absolute, radians; a few
/// `1e-9·F` is ample for f64 angles). Angles and areas use this module's own formulas.
pub fn gauss_bonnet(triangles: &[[u32; 3]], face_lengths: &[[f64; 3]], lambda: f64, tolerance: f64) -> GaussBonnetReport {
    if triangles.len() != face_lengths.len() {
        return error_report(
            format!("face_lengths has {} entries for {} triangles", face_lengths.len(), triangles.len()),
            tolerance,
        );
    }
    if !lambda.is_finite() {
        return error_report(format!("background curvature {lambda} is not finite"), tolerance);
    }
    let mut angles = Vec::with_capacity(triangles.len());
    let mut invalid = Vec::new();
    let mut area_terms = Vec::with_capacity(triangles.len());
    let mut lambda_terms = Vec::with_capacity(triangles.len());
    for (f, &l) in face_lengths.iter().enumerate() {
        match corner_angles(l, lambda) {
            Some(th) => {
                let excess = th[0] + th[1] + th[2] - PI;
                if lambda == 0.0 {
                    area_terms.push(heron_area(l).unwrap_or(0.0));
                    lambda_terms.push(0.0);
                } else {
                    area_terms.push(excess / lambda);
                    lambda_terms.push(excess);
                }
                angles.push(th);
            }
            None => {
                invalid.push(f);
                angles.push([0.0; 3]);
            }
        }
    }
    let area = neumaier_sum(area_terms);
    let lambda_area = neumaier_sum(lambda_terms);
    finish(triangles, &angles, invalid, Some(area), lambda_area, tolerance)
}

/// Thm 3.8 for a mesh in E³ with its induced (flat, λ = 0) metric: lengths from `positions`.
pub fn gauss_bonnet_positions(positions: &[[f64; 3]], triangles: &[[u32; 3]], tolerance: f64) -> GaussBonnetReport {
    match face_lengths_from_positions(positions, triangles) {
        Ok(fl) => gauss_bonnet(triangles, &fl, 0.0, tolerance),
        Err(e) => error_report(e.to_string(), tolerance),
    }
}

/// Thm 3.8 from given corner angles (`corner_angles[f][k]` at corner k of face f, radians) and a
/// given background term `lambda_area = λ·Area` (0 for a flat metric). With λ = 0 this detects
/// faces whose angle sums differ from π; with angles of another tool it cross-checks that tool.
pub fn gauss_bonnet_angles(
    triangles: &[[u32; 3]],
    corner_angles: &[[f64; 3]],
    lambda_area: f64,
    tolerance: f64,
) -> GaussBonnetReport {
    if triangles.len() != corner_angles.len() {
        return error_report(
            format!("corner_angles has {} entries for {} triangles", corner_angles.len(), triangles.len()),
            tolerance,
        );
    }
    let invalid: Vec<usize> =
        (0..triangles.len()).filter(|&f| corner_angles[f].iter().any(|a| !a.is_finite())).collect();
    finish(triangles, corner_angles, invalid, None, lambda_area, tolerance)
}

/// Thm 3.8 on a curvature vector produced elsewhere (e.g. by the algorithm under test):
/// `|Σ K_i + lambda_area − 2πχ|` with χ counted here from `triangles`; `curvature` is indexed by
/// vertex and must cover every referenced vertex (the sum runs over the referenced vertices,
/// like χ). Tolerance in radians.
pub fn gauss_bonnet_total(triangles: &[[u32; 3]], curvature: &[f64], lambda_area: f64, tolerance: f64) -> Check {
    let name = "gauss_bonnet_total";
    let n = vertex_extent(triangles);
    if curvature.len() < n {
        return failed(name, tolerance, format!("curvature has {} entries, mesh refers to vertex {}", curvature.len(), n.saturating_sub(1)));
    }
    if let Some(i) = curvature.iter().position(|k| !k.is_finite()) {
        return failed(name, tolerance, format!("curvature of vertex {i} is not finite"));
    }
    let chi = euler_counts(triangles).euler_characteristic;
    let mut referenced = vec![false; n];
    for t in triangles {
        for &v in t {
            referenced[v as usize] = true;
        }
    }
    let total = neumaier_sum((0..n).filter(|&i| referenced[i]).map(|i| curvature[i]));
    let r = finite_or_unbounded((total + lambda_area - 2.0 * PI * chi as f64).abs());
    Check::at_most(name, r, tolerance, format!("sum K = {total:.12}, lambda*Area = {lambda_area:.12}, chi = {chi}"))
}

/// `max_i |K̄_i − K_i|` (radians) between a measured curvature and a target; lengths must match.
pub fn curvature_error(measured: &[f64], target: &[f64], tolerance: f64) -> Check {
    curvature_error_masked(measured, target, None, tolerance)
}

/// [`curvature_error`] over the vertices with `mask[i] == true` only (e.g. interior vertices
/// when the boundary is free); `None` = all vertices.
pub fn curvature_error_masked(measured: &[f64], target: &[f64], mask: Option<&[bool]>, tolerance: f64) -> Check {
    let name = "curvature_error";
    if measured.len() != target.len() {
        return failed(name, tolerance, format!("{} measured vs {} target curvatures", measured.len(), target.len()));
    }
    if let Some(m) = mask {
        if m.len() != measured.len() {
            return failed(name, tolerance, format!("mask has {} entries for {} vertices", m.len(), measured.len()));
        }
    }
    let mut worst = 0.0f64;
    let mut at = None;
    for i in 0..measured.len() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        let d = (target[i] - measured[i]).abs();
        if d.is_nan() {
            return failed(name, tolerance, format!("vertex {i}: non-finite curvature"));
        }
        if d > worst || at.is_none() {
            worst = d;
            at = Some(i);
        }
    }
    let detail = match at {
        Some(i) => format!("worst vertex {i}: measured {:.6e}, target {:.6e}", measured[i], target[i]),
        None => "no vertex selected".to_string(),
    };
    Check::at_most(name, finite_or_unbounded(worst), tolerance, detail)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The former `split_pow2` (log2 and `powi`), the reference of the bit-level one.
    fn split_pow2_reference(x: f64) -> (f64, i32) {
        if !(x.is_finite() && x > 0.0) {
            return (if x.is_finite() { 0.0 } else { x }, 0);
        }
        let mut e = x.log2().floor() as i32;
        if pow2_reference(e) > x {
            e -= 1;
        } else if pow2_reference(e + 1) <= x {
            e += 1;
        }
        let h = -e / 2;
        (x * pow2_reference(h) * pow2_reference(-e - h), e)
    }

    /// The former `pow2` (`powi`), the reference of the bit-level one.
    fn pow2_reference(e: i32) -> f64 {
        if e >= 0 {
            2f64.powi(e.min(1024))
        } else if e >= -1022 {
            2f64.powi(e)
        } else {
            2f64.powi(-1022) * 2f64.powi((e + 1022).max(-60))
        }
    }

    #[test]
    fn bit_level_pow2_and_split_match_the_reference() {
        for e in -1200..=1200 {
            assert_eq!(pow2(e).to_bits(), pow2_reference(e).to_bits(), "2^{e}");
        }
        let mut s = 0x2545_F491_4F6C_DD1Du64;
        let mut xs = vec![0.0, -0.0, 1.0, 2.0, 0.5, f64::MIN_POSITIVE, f64::MAX, 5e-324, 1e-310, f64::INFINITY, f64::NAN, -1.0, 1.5, 3.0];
        for e in -1074..=1023 {
            xs.push(pow2_reference(e));
            xs.push(pow2_reference(e) * 1.75);
            xs.push(f64::from_bits(pow2_reference(e).to_bits().wrapping_sub(1)));
        }
        for _ in 0..200_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            xs.push(f64::from_bits(s >> 1));
        }
        for x in xs {
            let (a, b) = (split_pow2(x), split_pow2_reference(x));
            assert!(a.0.to_bits() == b.0.to_bits() && a.1 == b.1, "{x:e}: {a:?} vs {b:?}");
        }
        // planted: an exponent off by one is not the reference
        let (m, e) = split_pow2(3.0);
        assert_ne!((m, e + 1), split_pow2_reference(3.0));
    }

    #[test]
    fn euclidean_angles_known() {
        let th = euclidean_angles([3.0, 4.0, 5.0]).unwrap();
        assert!((th[2] - PI / 2.0).abs() < 1e-15);
        assert!((th[0] - (3.0f64 / 5.0).asin()).abs() < 1e-15);
        assert!((th.iter().sum::<f64>() - PI).abs() < 4e-16);
        assert!((heron_area([3.0, 4.0, 5.0]).unwrap() - 6.0).abs() < 1e-14);
        assert!(euclidean_angles([1.0, 2.0, 3.0]).is_none());
        // A needle: angles stay accurate.
        let th = euclidean_angles([1e-8, 1.0, 1.0]).unwrap();
        assert!((th[0] - 1e-8).abs() < 1e-20);
    }

    /// Side ratios beyond the f64 range within one face (the fuzz finding
    /// `known-gauss-bonnet-extreme-ratio`): the needle's two large angles stay π/2 − θ_0/2 and
    /// the small one `≈ c/a`, also subnormal or underflowing to 0.
    #[test]
    fn euclidean_angles_extreme_ratios() {
        for (a, c) in [(1e308, 1e-12), (1e300, 1e-300), (1.0, 1e-320), (f64::MAX, 5e-324), (1e-10, 1e-320)] {
            let th = euclidean_angles([c, a, a]).unwrap();
            assert!((th[1] - PI / 2.0).abs() <= 4e-16 && (th[2] - PI / 2.0).abs() <= 4e-16, "{a} {c}: {th:?}");
            assert!((th.iter().sum::<f64>() - PI).abs() <= 8e-16, "{a} {c}: {th:?}");
            let expect = c / a;
            assert!((th[0] - expect).abs() <= 1e-15 * expect + 5e-324, "{a} {c}: {} vs {expect}", th[0]);
        }
        // a right triangle with legs 1e300 and 1e-300: angles atan(1e-600) ≈ 0 and π/2 − that
        let (a, b) = (1e300f64, 1e-300f64);
        let th = euclidean_angles([b, a, a]).unwrap();
        assert!((th.iter().sum::<f64>() - PI).abs() <= 8e-16);
    }

    #[test]
    fn hyperbolic_angles_match_cosine_law() {
        for l in [[0.3, 0.4, 0.5], [1.0, 1.5, 2.0], [5.0, 4.0, 3.0], [0.01, 0.012, 0.015]] {
            let th = hyperbolic_angles(l).unwrap();
            for k in 0..3 {
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let c = (l[i].cosh() * l[j].cosh() - l[k].cosh()) / (l[i].sinh() * l[j].sinh());
                assert!((th[k] - c.acos()).abs() < 1e-9, "{l:?} {k}");
            }
            assert!(th.iter().sum::<f64>() < PI);
        }
        // Large lengths: no overflow, angles tend to 0.
        let th = hyperbolic_angles([800.0, 800.0, 800.0]).unwrap();
        assert!(th.iter().all(|t| t.is_finite() && *t >= 0.0 && *t < 1e-100));
    }

    #[test]
    fn spherical_angles_match_cosine_law() {
        for l in [[0.3, 0.4, 0.5], [1.0, 1.5, 2.0], [2.0, 2.0, 2.0]] {
            let th = spherical_angles(l).unwrap();
            for k in 0..3 {
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let c = (l[k].cos() - l[i].cos() * l[j].cos()) / (l[i].sin() * l[j].sin());
                assert!((th[k] - c.acos()).abs() < 1e-9, "{l:?} {k}");
            }
            assert!(th.iter().sum::<f64>() > PI);
        }
        let q = PI / 2.0;
        let th = spherical_angles([q, q, q]).unwrap();
        assert!(th.iter().all(|t| (t - q).abs() < 1e-14));
        assert!(spherical_angles([2.2, 2.2, 2.2]).is_none());
    }

    #[test]
    fn general_lambda_rescales() {
        // Curvature −4: lengths l behave like 2l in curvature −1; area = (π − Σθ)/4.
        let l = [0.3, 0.35, 0.4];
        let a = corner_angles(l, -4.0).unwrap();
        let b = hyperbolic_angles([0.6, 0.7, 0.8]).unwrap();
        assert_eq!(a, b);
        let area = triangle_area(l, -4.0).unwrap();
        assert!((area - (PI - b.iter().sum::<f64>()) / 4.0).abs() < 1e-15);
    }
}

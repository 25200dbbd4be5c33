//! Conformality of a piecewise-linear map from a triangulated surface to the plane: per-face
//! Beltrami coefficient and per-corner angle distortion.
//!
//! For a face with side lengths `l` (from 3D positions or any metric), the crate lays the
//! face out isometrically in its own frame: `q0 = 0`, `q1 = (l_2, 0)`,
//! `q2 = l_1·(cos θ_0, sin θ_0)` (θ_0 the angle at corner 0, from
//! [`crate::gauss_bonnet::euclidean_angles`]). The affine map `q_k ↦ uv_k` has Jacobian
//! `J = [[a, b], [c, d]] = W·Q⁻¹` (`W`, `Q` the edge-vector matrices) and, in complex form
//! `f(z) = f_z·z + f_z̄·z̄`,
//! `f_z = ½((a + d) + i(c − b))`, `f_z̄ = ½((a − d) + i(c + b))`, `μ = f_z̄ / f_z`.
//! `|μ|` is dimensionless and frame-independent: 0 for a similarity (conformal), `< 1` for an
//! orientation-preserving map, `> 1` when the face is flipped, `1` when the image is degenerate.
//! The quasi-conformal dilatation is `K = (1 + |μ|)/(1 − |μ|)`.
//! Angle distortion per corner: `θ'/θ` (mapped over original corner angle), or `|ln(θ'/θ)|`.
use crate::check::Check;
use crate::error::InputError;
use crate::gauss_bonnet::euclidean_angles;
use crate::lengths::{check_indices, face_lengths_from_positions};
use crate::{failed, finite_or_unbounded, UNBOUNDED};
use serde::{Deserialize, Serialize};

/// The Beltrami coefficient of one face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaceBeltrami {
    /// `μ = f_z̄/f_z` as `[re, im]`, in the face frame whose x axis runs from corner 0 to corner 1.
    pub mu: [f64; 2],
    /// `|μ|`.
    pub abs_mu: f64,
    /// `det J = |f_z|² − |f_z̄|²` (area scale factor; negative when flipped).
    pub det_j: f64,
}

/// The Beltrami coefficient of the affine map from a triangle with side lengths `l` to the
/// planar triangle `w`; `None` when `l` is not a triangle or `f_z = 0`.
pub fn face_beltrami(l: [f64; 3], w: [[f64; 2]; 3]) -> Option<FaceBeltrami> {
    let th = euclidean_angles(l)?;
    let (x2, y2) = (l[1] * th[0].cos(), l[1] * th[0].sin());
    let c0 = l[2];
    if !(y2 > 0.0 && c0 > 0.0) {
        return None;
    }
    let (w00, w01) = (w[1][0] - w[0][0], w[2][0] - w[0][0]);
    let (w10, w11) = (w[1][1] - w[0][1], w[2][1] - w[0][1]);
    let a = w00 / c0;
    let b = (w01 - a * x2) / y2;
    let c = w10 / c0;
    let d = (w11 - c * x2) / y2;
    let fz = [0.5 * (a + d), 0.5 * (c - b)];
    let fzb = [0.5 * (a - d), 0.5 * (c + b)];
    let n2 = fz[0] * fz[0] + fz[1] * fz[1];
    if n2.is_nan() || n2 <= 0.0 || !n2.is_finite() {
        return None;
    }
    // μ = fzb · conj(fz) / |fz|².
    let mu = [(fzb[0] * fz[0] + fzb[1] * fz[1]) / n2, (fzb[1] * fz[0] - fzb[0] * fz[1]) / n2];
    let abs_mu = fzb[0].hypot(fzb[1]) / fz[0].hypot(fz[1]);
    let det_j = a * d - b * c;
    if !(abs_mu.is_finite() && mu[0].is_finite() && mu[1].is_finite()) {
        return None;
    }
    Some(FaceBeltrami { mu, abs_mu, det_j })
}

/// Beltrami coefficients of a whole map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeltramiReport {
    /// Per face (`None` = undefined: degenerate source face or `f_z = 0`).
    pub faces: Vec<Option<FaceBeltrami>>,
    /// `max |μ|` over faces with a defined value (0 if none).
    pub max_abs_mu: f64,
    /// Mean `|μ|` over faces with a defined value.
    pub mean_abs_mu: f64,
    /// Source-area-weighted mean `|μ|`.
    pub area_weighted_mean_abs_mu: f64,
    /// Source-area-weighted 95th percentile of `|μ|` (the smallest value below which 95 % of
    /// the source area lies).
    #[serde(default)]
    pub p95_abs_mu: f64,
    /// Dimensionless mesh size `h = mean side length / √(total source area)`; it halves under
    /// one midpoint refinement, so a bound `C·h` shrinks under refinement.
    #[serde(default)]
    pub mesh_size: f64,
    /// The face attaining `max |μ|`.
    pub worst_face: Option<usize>,
    /// Faces with `|μ| > 1` (orientation reversed).
    pub orientation_reversing: usize,
    /// Faces without a defined `μ`.
    pub undefined_faces: Vec<usize>,
    /// `max K = (1 + |μ|)/(1 − |μ|)`; [`UNBOUNDED`] if some `|μ| ≥ 1`.
    pub max_dilatation: f64,
    /// `max |ln(θ'/θ)|` over corners with both angles defined.
    pub max_abs_log_angle_ratio: f64,
    /// Why the input could not be evaluated, if so.
    pub input_error: Option<String>,
}

impl BeltramiReport {
    /// `beltrami_max_abs_mu`: value = `max |μ|` ([`UNBOUNDED`] if a face is undefined or the
    /// input is malformed), passing when ≤ `tolerance` (dimensionless).
    pub fn check(&self, tolerance: f64) -> Check {
        let name = "beltrami_max_abs_mu";
        if let Some(e) = &self.input_error {
            return failed(name, tolerance, e.clone());
        }
        let value = if self.undefined_faces.is_empty() { self.max_abs_mu } else { UNBOUNDED };
        let mut detail = format!(
            "max |mu| {:.3e} (face {:?}), mean {:.3e}, area-weighted {:.3e}, max K {:.6}, {} reversed, max |ln angle ratio| {:.3e}",
            self.max_abs_mu,
            self.worst_face,
            self.mean_abs_mu,
            self.area_weighted_mean_abs_mu,
            self.max_dilatation,
            self.orientation_reversing,
            self.max_abs_log_angle_ratio
        );
        if let Some(f) = self.undefined_faces.first() {
            detail.push_str(&format!("; {} faces undefined, first {f}", self.undefined_faces.len()));
        }
        Check::at_most(name, value, tolerance, detail)
    }

    /// `beltrami_mean_abs_mu`, the conformality check: the source-area-weighted mean `|μ|`
    /// against `constant · h` ([`BeltramiReport::mesh_size`]). A piecewise-linear
    /// approximation of a conformal map has `|μ| = O(h)` on shape-regular meshes, so the bound
    /// shrinks under refinement, while a smooth non-conformal stretch keeps its `|μ|` whatever
    /// the refinement. `constant` is the algorithm's promise (state it in the reason). Malformed
    /// input or undefined faces fail.
    pub fn conformality_check(&self, constant: f64) -> Check {
        let detail = format!(
            "area-weighted mean |mu| {:.3e}, 95th percentile {:.3e}, max {:.3e} (face {:?})",
            self.area_weighted_mean_abs_mu, self.p95_abs_mu, self.max_abs_mu, self.worst_face
        );
        self.mesh_size_bound("beltrami_mean_abs_mu", self.area_weighted_mean_abs_mu, constant, detail)
    }

    /// `beltrami_p95_abs_mu`: the source-area-weighted 95th percentile of `|μ|` against
    /// `constant · h`, the companion of [`BeltramiReport::conformality_check`] that a
    /// localized defect (a patch of badly mapped faces the mean averages away) cannot pass.
    /// Malformed input or undefined faces fail.
    pub fn p95_check(&self, constant: f64) -> Check {
        let detail = format!(
            "area-weighted 95th percentile of |mu| {:.3e}, mean {:.3e}",
            self.p95_abs_mu, self.area_weighted_mean_abs_mu
        );
        self.mesh_size_bound("beltrami_p95_abs_mu", self.p95_abs_mu, constant, detail)
    }

    /// A statistic of `|μ|` against `constant · h`: fails (with a finite tolerance) when `h`
    /// gives no finite bound, on malformed input, and when some face has no `μ`.
    fn mesh_size_bound(&self, name: &str, statistic: f64, constant: f64, detail: String) -> Check {
        let tolerance = constant * self.mesh_size;
        if !(tolerance.is_finite() && tolerance < UNBOUNDED) {
            return failed(name, 0.0, format!("mesh size {:e} gives no finite bound {constant} * h", self.mesh_size));
        }
        if let Some(e) = &self.input_error {
            return failed(name, tolerance, e.clone());
        }
        let value = if self.undefined_faces.is_empty() { statistic } else { UNBOUNDED };
        let detail = format!(
            "{detail}; bound {constant} * h, h = {:.3e}; {} undefined faces",
            self.mesh_size,
            self.undefined_faces.len()
        );
        Check::at_most(name, value, tolerance, detail)
    }
}

/// The source-area-weighted `q`-quantile of `values` (pairs `(value, area)`), 0 if empty.
fn weighted_quantile(mut pairs: Vec<(f64, f64)>, q: f64) -> f64 {
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = pairs.iter().map(|p| p.1).sum();
    if pairs.is_empty() || !(total > 0.0) {
        return pairs.last().map(|p| p.0).unwrap_or(0.0);
    }
    let mut acc = 0.0;
    for (v, w) in &pairs {
        acc += w;
        if acc >= q * total {
            return *v;
        }
    }
    pairs.last().map(|p| p.0).unwrap_or(0.0)
}

fn error_report(e: InputError) -> BeltramiReport {
    BeltramiReport {
        faces: Vec::new(),
        max_abs_mu: 0.0,
        mean_abs_mu: 0.0,
        area_weighted_mean_abs_mu: 0.0,
        p95_abs_mu: 0.0,
        mesh_size: 0.0,
        worst_face: None,
        orientation_reversing: 0,
        undefined_faces: Vec::new(),
        max_dilatation: 0.0,
        max_abs_log_angle_ratio: 0.0,
        input_error: Some(e.to_string()),
    }
}

/// Per-corner ratios `θ'/θ` of mapped (`uv`) to original (`face_lengths`) corner angles;
/// `None` for faces where either triangle is degenerate.
pub fn corner_angle_ratios_lengths(
    triangles: &[[u32; 3]],
    face_lengths: &[[f64; 3]],
    uv: &[[f64; 2]],
) -> Result<Vec<Option<[f64; 3]>>, InputError> {
    if triangles.len() != face_lengths.len() {
        return Err(InputError::LengthMismatch { what: "face_lengths vs triangles", expected: triangles.len(), found: face_lengths.len() });
    }
    let mapped = face_lengths_from_positions(uv, triangles)?;
    Ok(face_lengths
        .iter()
        .zip(&mapped)
        .map(|(l, m)| {
            let (a, b) = (euclidean_angles(*l)?, euclidean_angles(*m)?);
            Some([b[0] / a[0], b[1] / a[1], b[2] / a[2]])
        })
        .collect())
}

/// [`corner_angle_ratios_lengths`] with the source metric induced by 3D `positions`.
pub fn corner_angle_ratios(
    triangles: &[[u32; 3]],
    positions: &[[f64; 3]],
    uv: &[[f64; 2]],
) -> Result<Vec<Option<[f64; 3]>>, InputError> {
    let fl = face_lengths_from_positions(positions, triangles)?;
    corner_angle_ratios_lengths(triangles, &fl, uv)
}

/// Beltrami coefficients of the map `uv` on a surface with per-face side lengths
/// `face_lengths` (`l[k]` opposite corner k; any metric, e.g. a Ricci-flow metric).
pub fn beltrami_lengths(triangles: &[[u32; 3]], face_lengths: &[[f64; 3]], uv: &[[f64; 2]]) -> BeltramiReport {
    beltrami_lengths_with_ratios(triangles, face_lengths, uv).0
}

/// [`beltrami_lengths`] together with [`corner_angle_ratios_lengths`] of the same map (the
/// report is computed from those ratios: one angle evaluation serves both), each exactly
/// what the two functions return when called one after the other.
pub fn beltrami_lengths_with_ratios(
    triangles: &[[u32; 3]],
    face_lengths: &[[f64; 3]],
    uv: &[[f64; 2]],
) -> (BeltramiReport, Result<Vec<Option<[f64; 3]>>, InputError>) {
    if let Err(e) = check_indices(triangles, uv.len()) {
        return (error_report(e), corner_angle_ratios_lengths(triangles, face_lengths, uv));
    }
    let ratios = match corner_angle_ratios_lengths(triangles, face_lengths, uv) {
        Ok(r) => r,
        Err(e) => return (error_report(e.clone()), Err(e)),
    };
    let report = aggregate(triangles, face_lengths, &ratios, |_, t, l| {
        face_beltrami(*l, [uv[t[0] as usize], uv[t[1] as usize], uv[t[2] as usize]])
    });
    (report, Ok(ratios))
}

/// Beltrami coefficients of a map into 3-space, e.g. onto the unit sphere: each face goes to
/// its **chordal** image triangle `points[t]`, laid out isometrically in its own frame,
/// counter-clockwise (so `|μ| < 1` whatever the orientation: flips are the business of
/// [`crate::flips::sphere_flips`]). For a smooth conformal map onto a smooth surface the
/// chordal triangles are `O(h²)`-close in angle to the curved ones, so `|μ| = O(h)` as in
/// the plane and [`BeltramiReport::conformality_check`] applies unchanged.
pub fn beltrami_chordal(triangles: &[[u32; 3]], face_lengths: &[[f64; 3]], points: &[[f64; 3]]) -> BeltramiReport {
    if let Err(e) = check_indices(triangles, points.len()) {
        return error_report(e);
    }
    if triangles.len() != face_lengths.len() {
        return error_report(InputError::LengthMismatch {
            what: "face_lengths vs triangles",
            expected: triangles.len(),
            found: face_lengths.len(),
        });
    }
    let image = match face_lengths_from_positions(points, triangles) {
        Ok(m) => m,
        Err(e) => return error_report(e),
    };
    let ratios: Vec<Option<[f64; 3]>> = face_lengths
        .iter()
        .zip(&image)
        .map(|(l, m)| {
            let (a, b) = (euclidean_angles(*l)?, euclidean_angles(*m)?);
            Some([b[0] / a[0], b[1] / a[1], b[2] / a[2]])
        })
        .collect();
    aggregate(triangles, face_lengths, &ratios, |f, _, l| {
        let m = image[f];
        let b = euclidean_angles(m)?;
        face_beltrami(*l, [[0.0, 0.0], [m[2], 0.0], [m[1] * b[0].cos(), m[1] * b[0].sin()]])
    })
}

/// The statistics of per-face Beltrami coefficients `face(f, triangle, lengths)`.
fn aggregate(
    triangles: &[[u32; 3]],
    face_lengths: &[[f64; 3]],
    ratios: &[Option<[f64; 3]>],
    face: impl Fn(usize, &[u32; 3], &[f64; 3]) -> Option<FaceBeltrami>,
) -> BeltramiReport {
    let mut faces = Vec::with_capacity(triangles.len());
    let (mut max, mut sum, mut wsum, mut wtot, mut n) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
    let (mut worst, mut reversed, mut undefined) = (None, 0usize, Vec::new());
    let mut pairs = Vec::with_capacity(triangles.len());
    let (mut side_sum, mut area_sum) = (0.0f64, 0.0f64);
    // the area weights and the mesh size are scale-invariant: compute them on lengths brought
    // near 1 by one exact power of two, so huge or tiny meshes neither overflow nor underflow
    let lmax = face_lengths.iter().flatten().copied().filter(|x| x.is_finite()).fold(0.0f64, f64::max);
    let sc = crate::gauss_bonnet::Pow2Scale::for_max(lmax);
    for (f, (t, l)) in triangles.iter().zip(face_lengths).enumerate() {
        let ls = [sc.apply(l[0]), sc.apply(l[1]), sc.apply(l[2])];
        side_sum += ls[0] + ls[1] + ls[2];
        let area = crate::gauss_bonnet::heron_area(ls).unwrap_or(0.0);
        area_sum += area;
        let fb = face(f, t, l);
        match fb {
            Some(b) => {
                if b.abs_mu > max || worst.is_none() {
                    max = b.abs_mu;
                    worst = Some(f);
                }
                if b.abs_mu > 1.0 {
                    reversed += 1;
                }
                sum += b.abs_mu;
                n += 1;
                wsum += area * b.abs_mu;
                wtot += area;
                pairs.push((b.abs_mu, area));
            }
            None => undefined.push(f),
        }
        faces.push(fb);
    }
    let max_dilatation = if max < 1.0 { (1.0 + max) / (1.0 - max) } else { UNBOUNDED };
    let mut max_log = 0.0f64;
    for r in ratios.iter().flatten() {
        for x in r {
            max_log = max_log.max(x.ln().abs());
        }
    }
    BeltramiReport {
        faces,
        max_abs_mu: max,
        mean_abs_mu: if n > 0 { sum / n as f64 } else { 0.0 },
        area_weighted_mean_abs_mu: if wtot > 0.0 { wsum / wtot } else { 0.0 },
        p95_abs_mu: weighted_quantile(pairs, 0.95),
        mesh_size: if area_sum > 0.0 && !triangles.is_empty() {
            finite_or_unbounded(side_sum / (3.0 * triangles.len() as f64) / area_sum.sqrt())
        } else {
            0.0
        },
        worst_face: worst,
        orientation_reversing: reversed,
        undefined_faces: undefined,
        max_dilatation: finite_or_unbounded(max_dilatation),
        max_abs_log_angle_ratio: finite_or_unbounded(max_log),
        input_error: None,
    }
}

/// Beltrami coefficients of the map `uv` on the surface with 3D `positions` (induced metric).
pub fn beltrami(triangles: &[[u32; 3]], positions: &[[f64; 3]], uv: &[[f64; 2]]) -> BeltramiReport {
    match face_lengths_from_positions(positions, triangles) {
        Ok(fl) => beltrami_lengths(triangles, &fl, uv),
        Err(e) => error_report(e),
    }
}

/// Shorthand: `beltrami(..).check(tolerance)`.
pub fn beltrami_check(triangles: &[[u32; 3]], positions: &[[f64; 3]], uv: &[[f64; 2]], tolerance: f64) -> Check {
    beltrami(triangles, positions, uv).check(tolerance)
}

/// A histogram of per-corner angle distortion `|ln(θ'/θ)|` (0 = angle preserved).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AngleHistogram {
    /// `bins + 1` increasing edges, uniform on `[0, max]` (the last bin includes `max`).
    pub bin_edges: Vec<f64>,
    /// Corners per bin.
    pub counts: Vec<usize>,
    /// Largest `|ln(θ'/θ)|`.
    pub max: f64,
    /// Mean `|ln(θ'/θ)|`.
    pub mean: f64,
    /// Corners counted.
    pub n_corners: usize,
    /// Corners skipped (degenerate source or image triangle).
    pub n_skipped: usize,
}

/// Histogram of `|ln(θ'/θ)|` (dimensionless; 0.01 ≈ 1 % angle change) over all corners, in
/// `bins` uniform bins on `[0, max]` (self-scaling; `bins = 0` is treated as 1; an exactly
/// angle-preserving map puts every corner in the first bin with `max = 0`). Corner angles of
/// both triangles come from this crate's own formula on side lengths; corners of degenerate
/// source or image triangles are skipped and counted.
pub fn angle_distortion_histogram(
    triangles: &[[u32; 3]],
    positions: &[[f64; 3]],
    uv: &[[f64; 2]],
    bins: usize,
) -> Result<AngleHistogram, InputError> {
    let ratios = corner_angle_ratios(triangles, positions, uv)?;
    let mut vals = Vec::with_capacity(3 * ratios.len());
    let mut skipped = 0;
    for r in &ratios {
        match r {
            Some(r) => vals.extend(r.iter().map(|x| x.ln().abs())),
            None => skipped += 3,
        }
    }
    let max = vals.iter().copied().fold(0.0f64, f64::max);
    let mean = if vals.is_empty() { 0.0 } else { crate::neumaier_sum(vals.iter().copied()) / vals.len() as f64 };
    let bins = bins.max(1);
    let width = if max > 0.0 { max / bins as f64 } else { 1.0 };
    let bin_edges: Vec<f64> = (0..=bins).map(|i| if i == bins && max > 0.0 { max } else { i as f64 * width }).collect();
    let mut counts = vec![0usize; bins];
    for v in &vals {
        let i = ((v / width) as usize).min(bins - 1);
        counts[i] += 1;
    }
    Ok(AngleHistogram { bin_edges, counts, max, mean, n_corners: vals.len(), n_skipped: skipped })
}

#[cfg(test)]
mod chordal_tests {
    use super::*;

    #[test]
    fn chordal_map_of_an_isometry_is_conformal_and_a_stretch_is_not() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.3, 0.8, 0.0]];
        let t = [[0u32, 1, 2]];
        let l = face_lengths_from_positions(&p, &t).unwrap();
        // the image rotated into 3-space: an isometry
        let q: Vec<[f64; 3]> = p.iter().map(|x| [x[0], 0.6 * x[1], 0.8 * x[1]]).collect();
        let b = beltrami_chordal(&t, &l, &q);
        assert!(b.max_abs_mu < 1e-12, "{b:?}");
        // a 1.3x stretch along x: |mu| = 0.3/2.3
        let s: Vec<[f64; 3]> = p.iter().map(|x| [1.3 * x[0], x[1], 5.0]).collect();
        let b = beltrami_chordal(&t, &l, &s);
        assert!((b.max_abs_mu - 0.3 / 2.3).abs() < 1e-12, "{b:?}");
        assert!(beltrami_chordal(&[[0, 1, 7]], &l, &q).input_error.is_some());
    }
}

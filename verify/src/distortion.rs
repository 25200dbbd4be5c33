//! Distortion distributions of a map between two triangulations with the same faces, from side
//! lengths only (so planar maps, maps to the sphere and seamed parameterizations are treated
//! alike): per-face **area distortion** and per-corner **angle distortion**. These are
//! measurements (informational), not checks: no bound on them is promised for an arbitrary
//! map.
//!
//! * Area distortion of face `f`: `ln((a'_f / A') / (a_f / A))`, `a_f` the source area and
//!   `a'_f` the image area (Heron, [`crate::gauss_bonnet::heron_area`]; unsigned, so a flipped
//!   face has the area of its image), `A`, `A'` their totals over the faces where both are
//!   defined. 0 everywhere for a map that scales every face alike (a similarity). Quantiles are
//!   weighted by source area.
//! * Angle distortion of a corner: `|ln(θ'/θ)|` with both angles from
//!   [`crate::gauss_bonnet::euclidean_angles`]; the histogram has the layout of
//!   [`crate::cauchy_riemann::angle_distortion_histogram`] (equal for planar maps).
use crate::cauchy_riemann::AngleHistogram;
use crate::error::InputError;
use crate::gauss_bonnet::{euclidean_angles, heron_area};
use crate::neumaier_sum;
use serde::{Deserialize, Serialize};

/// The distribution of `ln(normalised image area / normalised source area)` over faces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AreaDistortion {
    /// Faces with both areas defined and positive.
    pub n_faces: usize,
    /// Faces left out: a degenerate (zero-area or invalid) source or image triangle.
    pub skipped: Vec<usize>,
    /// Smallest log ratio.
    pub min: f64,
    /// Source-area-weighted 5th, 25th, 50th, 75th, 95th percentiles.
    pub p05: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub median: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest log ratio.
    pub max: f64,
    /// Source-area-weighted mean of `|ln ratio|`.
    pub mean_abs_log: f64,
    /// `bins + 1` increasing edges, uniform on `[min, max]`.
    pub bin_edges: Vec<f64>,
    /// Faces per bin.
    pub counts: Vec<usize>,
}

/// Source-area-weighted `q`-quantile of `(value, weight)` pairs sorted by value.
fn quantile(sorted: &[(f64, f64)], total: f64, q: f64) -> f64 {
    let mut acc = 0.0;
    for (v, w) in sorted {
        acc += w;
        if acc >= q * total {
            return *v;
        }
    }
    sorted.last().map(|p| p.0).unwrap_or(0.0)
}

/// Area distortion of the map from the triangles with side lengths `source` to those with
/// side lengths `image` (face by face, `l[k]` opposite corner k), in `bins` uniform bins.
pub fn area_distortion(source: &[[f64; 3]], image: &[[f64; 3]], bins: usize) -> Result<AreaDistortion, InputError> {
    if source.len() != image.len() {
        return Err(InputError::LengthMismatch { what: "image vs source face lengths", expected: source.len(), found: image.len() });
    }
    let mut skipped = Vec::new();
    let mut pairs = Vec::new();
    for (f, (s, i)) in source.iter().zip(image).enumerate() {
        match (heron_area(*s), heron_area(*i)) {
            (Some(a), Some(b)) if a > 0.0 && b > 0.0 => pairs.push((f, a, b)),
            _ => skipped.push(f),
        }
    }
    let ta = neumaier_sum(pairs.iter().map(|p| p.1));
    let tb = neumaier_sum(pairs.iter().map(|p| p.2));
    let mut vals: Vec<(f64, f64)> = pairs.iter().map(|&(_, a, b)| (((b / tb) / (a / ta)).ln(), a)).filter(|v| v.0.is_finite()).collect();
    vals.sort_by(|x, y| x.0.total_cmp(&y.0));
    let total = neumaier_sum(vals.iter().map(|v| v.1));
    let (min, max) = (vals.first().map_or(0.0, |v| v.0), vals.last().map_or(0.0, |v| v.0));
    let bins = bins.max(1);
    let width = if max > min { (max - min) / bins as f64 } else { 1.0 };
    let bin_edges: Vec<f64> = (0..=bins).map(|i| if i == bins && max > min { max } else { min + i as f64 * width }).collect();
    let mut counts = vec![0usize; bins];
    for v in &vals {
        counts[(((v.0 - min) / width) as usize).min(bins - 1)] += 1;
    }
    let mean_abs_log = if total > 0.0 { neumaier_sum(vals.iter().map(|v| v.0.abs() * v.1)) / total } else { 0.0 };
    Ok(AreaDistortion {
        n_faces: vals.len(),
        skipped,
        min,
        p05: quantile(&vals, total, 0.05),
        p25: quantile(&vals, total, 0.25),
        median: quantile(&vals, total, 0.5),
        p75: quantile(&vals, total, 0.75),
        p95: quantile(&vals, total, 0.95),
        max,
        mean_abs_log,
        bin_edges,
        counts,
    })
}

/// Histogram of the per-corner angle distortion `|ln(θ'/θ)|` of the map from the triangles with
/// side lengths `source` to those with side lengths `image`, with the bins of
/// [`crate::cauchy_riemann::angle_distortion_histogram`]; corners of degenerate triangles are
/// skipped and counted.
pub fn angle_distortion_histogram_lengths(source: &[[f64; 3]], image: &[[f64; 3]], bins: usize) -> Result<AngleHistogram, InputError> {
    if source.len() != image.len() {
        return Err(InputError::LengthMismatch { what: "image vs source face lengths", expected: source.len(), found: image.len() });
    }
    let mut vals = Vec::with_capacity(3 * source.len());
    let mut skipped = 0;
    for (s, i) in source.iter().zip(image) {
        match (euclidean_angles(*s), euclidean_angles(*i)) {
            (Some(a), Some(b)) => vals.extend((0..3).map(|k| (b[k] / a[k]).ln().abs())),
            _ => skipped += 3,
        }
    }
    let max = vals.iter().copied().fold(0.0f64, f64::max);
    let mean = if vals.is_empty() { 0.0 } else { neumaier_sum(vals.iter().copied()) / vals.len() as f64 };
    let bins = bins.max(1);
    let width = if max > 0.0 { max / bins as f64 } else { 1.0 };
    let bin_edges: Vec<f64> = (0..=bins).map(|i| if i == bins && max > 0.0 { max } else { i as f64 * width }).collect();
    let mut counts = vec![0usize; bins];
    for v in &vals {
        counts[((v / width) as usize).min(bins - 1)] += 1;
    }
    Ok(AngleHistogram { bin_edges, counts, max, mean, n_corners: vals.len(), n_skipped: skipped })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lengths::face_lengths_from_positions;

    fn grid(n: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                p.push([i as f64 / n as f64, j as f64 / n as f64, 0.0]);
            }
        }
        let mut t = Vec::new();
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        for j in 0..n {
            for i in 0..n {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (p, t)
    }

    #[test]
    fn similarity_has_no_distortion_and_a_stretch_has_the_known_one() {
        let (p, t) = grid(6);
        let src = face_lengths_from_positions(&p, &t).unwrap();
        // similarity: rotate and scale by 3
        let (c, s) = (0.6 * 3.0, 0.8 * 3.0);
        let sim: Vec<[f64; 2]> = p.iter().map(|q| [c * q[0] - s * q[1] + 7.0, s * q[0] + c * q[1]]).collect();
        let img = face_lengths_from_positions(&sim, &t).unwrap();
        let a = area_distortion(&src, &img, 10).unwrap();
        assert!(a.max.abs() < 1e-13 && a.min.abs() < 1e-13, "{a:?}");
        let h = angle_distortion_histogram_lengths(&src, &img, 10).unwrap();
        assert!(h.max < 1e-13);
        // u ↦ (u, 2v) on the left half, (u, v) ... a map doubling the area of the faces with
        // x < 1/2 only: x ↦ x, y ↦ y·(1 + [x < 1/2]) is not continuous; use a per-face check:
        // a global stretch (2x, y) keeps normalised areas equal and distorts angles.
        let st: Vec<[f64; 2]> = p.iter().map(|q| [2.0 * q[0], q[1]]).collect();
        let img = face_lengths_from_positions(&st, &t).unwrap();
        let a = area_distortion(&src, &img, 10).unwrap();
        assert!(a.max.abs() < 1e-13, "{a:?}");
        let h = angle_distortion_histogram_lengths(&src, &img, 10).unwrap();
        // the right angle of each half-square becomes atan2(2,1)+...; the 45° corner becomes
        // atan(1/2) (26.57°): |ln(26.57/45)| = 0.5268
        let expected = ((0.5f64).atan() / std::f64::consts::FRAC_PI_4).ln().abs();
        assert!(h.max >= expected - 1e-12, "{} vs {expected}", h.max);
        // equal to the planar histogram of cauchy_riemann
        let planar = crate::cauchy_riemann::angle_distortion_histogram(&t, &p, &st, 10).unwrap();
        assert_eq!(planar, h);
    }

    #[test]
    fn planted_area_change_is_measured() {
        // two faces, the image of the second twice as large: ratios 2/3 and 4/3 after
        // normalisation (areas 1 : 2 over total 3 vs 1 : 1 over 2).
        let src = vec![[1.0, 1.0, 2f64.sqrt()], [1.0, 1.0, 2f64.sqrt()]];
        let img = vec![[1.0, 1.0, 2f64.sqrt()], [2f64.sqrt(), 2f64.sqrt(), 2.0]];
        let a = area_distortion(&src, &img, 4).unwrap();
        assert!((a.min - (2.0f64 / 3.0).ln()).abs() < 1e-14);
        assert!((a.max - (4.0f64 / 3.0).ln()).abs() < 1e-14);
        assert_eq!(a.counts.iter().sum::<usize>(), 2);
        // a degenerate image face is skipped
        let img = vec![[1.0, 1.0, 2.0], [1.0, 1.0, 2f64.sqrt()]];
        let a = area_distortion(&src, &img, 4).unwrap();
        assert_eq!(a.skipped, vec![0]);
        assert!(area_distortion(&src, &img[..1], 4).is_err());
    }
}

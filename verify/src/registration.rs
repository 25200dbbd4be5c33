//! Evaluation of a surface registration into a hyperbolic target (issue 12 item 6,
//! dissertation §4.5), on plain arrays: the image of every source triangle as three points of
//! the Poincaré disk (curvature −1).
//!
//! Input per source face `[v0, v1, v2]` and per corner `k`: the lift of the image triangle in
//! which corner `k` sits at *its own* image `f(v_k)` (the chart of `v_k`):
//! `lifts[f][k] = [p_k, p_{k+1}, p_{k+2}]` (for an equivariant map, `p_j = ρ(g) f(v_j)` with
//! `g` the deck element of the edge `v_k → v_j`). All three lifts of a face are congruent for
//! a consistent map. Per face the weights of its three sides (`weights[f][k]` the share of
//! this face in the weight of the side **opposite** corner `k`).
//!
//! Checks and measurements (every quantity re-derived here: recentring Möbius maps, Klein
//! coordinates, angles, Gauss–Bonnet areas):
//! * **flips**: the orientation of every image triangle, decided *exactly*
//!   ([`crate::exact::orient2d`]) in the Klein model of the chart centred at `p_0`
//!   (`z ↦ (z − p_0)/(1 − p̄_0 z)`, then `k = 2z/(1 + |z|²)`): geodesic triangles are straight
//!   there, so the sign is the hyperbolic orientation. A face is flipped when its sign is not
//!   positive. The flipped-area ratio is the source area of flipped faces over the total.
//! * **winding**: per vertex the sum of the signed image angles at its corners
//!   (`arg(T(p_{k+2}) / T(p_{k+1}))` in the chart centred at `p_k`), divided by 2π, must be an
//!   integer (margin 0.25) and equal 1 at every vertex of a closed surface;
//! * **degree**: the signed image area `Σ ±(π − α − β − γ)` over the target area is the
//!   degree of the map times 1 (exact for a continuous piecewise-geodesic map, up to rounding);
//!   bijective = no flip, every winding 1, degree 1;
//! * **mean value** (Eq. 4.11): per vertex `|Σ_w k_vw log_{f(v)}(q_w)| / Σ_w k_vw`, the
//!   distance of the image from the weighted geodesic mass centre of its neighbours to first
//!   order;
//! * **distortion** (measurements): `log(image area / source area)` per face (histogram,
//!   quantiles), `|image angle − source angle|` per corner.
use crate::check::Check;
use crate::exact::{orient2d, Sign};
use crate::InputError;
use std::f64::consts::PI;

/// Plain-data input of [`evaluate`].
pub struct RegistrationInput<'a> {
    /// Source triangles.
    pub triangles: &'a [[u32; 3]],
    /// Number of source vertices.
    pub n_vertices: usize,
    /// Per face, per corner `k`: `[p_k, p_{k+1}, p_{k+2}]` (module doc), Poincaré disk.
    pub lifts: &'a [[[[f64; 2]; 3]; 3]],
    /// Per face: the share of the face in the weight of the side opposite corner `k`.
    pub weights: &'a [[f64; 3]],
    /// Per face: its source area (any consistent unit; used for ratios and log-ratios).
    pub source_areas: &'a [f64],
    /// Per face: source corner angles (radians), for the angle distortion.
    pub source_angles: &'a [[f64; 3]],
    /// Area of the target surface (hyperbolic, curvature −1: `4π(g − 1)` for a closed one).
    pub target_area: f64,
    /// Per vertex: on the source boundary (empty: a closed surface). Boundary vertices are
    /// left out of the winding and mean-value tests.
    pub boundary: &'a [bool],
}

/// Result of [`evaluate`].
#[derive(Debug, Clone, PartialEq)]
pub struct RegistrationEvaluation {
    /// Faces whose image is not positively oriented (exact).
    pub flipped_faces: usize,
    /// The first flipped face, if any.
    pub first_flipped: Option<usize>,
    /// Source area of the flipped faces / total source area.
    pub flipped_area_ratio: f64,
    /// Per vertex: the winding (sum of image angles / 2π), rounded, or `None` when not within
    /// 0.25 of an integer.
    pub winding: Vec<Option<i64>>,
    /// Vertices whose winding is not exactly 1 (or not an integer).
    pub bad_winding: usize,
    /// The first such vertex.
    pub first_bad_winding: Option<usize>,
    /// Boundary vertices whose image angles do not sum to a half-turn (`Σθ/π` not within
    /// 0.25 of 1): on a map onto a surface with geodesic boundary, a boundary vertex goes to
    /// the boundary geodesic with its two boundary neighbours on it on either side, so its
    /// image corners fill exactly the half-plane (a fold at the boundary gives 0 or 2).
    pub bad_boundary_turn: usize,
    /// The first such vertex.
    pub first_bad_boundary_turn: Option<usize>,
    /// Signed image area / target area.
    pub degree_ratio: f64,
    /// Per vertex: `|Σ k log| / Σ k` (hyperbolic units).
    pub mean_value_residual: Vec<f64>,
    /// Per face: `log(image area / source area)` with the areas normalised to the same total.
    pub log_area_ratio: Vec<f64>,
    /// Mean and max `|image angle − source angle|` over corners (radians).
    pub angle_distortion_mean: f64,
    /// See `angle_distortion_mean`.
    pub angle_distortion_max: f64,
}

fn recentre(p0: [f64; 2], z: [f64; 2]) -> [f64; 2] {
    // (z − p0)/(1 − conj(p0) z)
    let num = [z[0] - p0[0], z[1] - p0[1]];
    let den = [1.0 - (p0[0] * z[0] + p0[1] * z[1]), -(p0[0] * z[1] - p0[1] * z[0])];
    let dd = den[0] * den[0] + den[1] * den[1];
    [(num[0] * den[0] + num[1] * den[1]) / dd, (num[1] * den[0] - num[0] * den[1]) / dd]
}

fn klein(z: [f64; 2]) -> [f64; 2] {
    let s = 2.0 / (1.0 + z[0] * z[0] + z[1] * z[1]);
    [z[0] * s, z[1] * s]
}

fn inside(z: [f64; 2]) -> bool {
    z[0].is_finite() && z[1].is_finite() && z[0] * z[0] + z[1] * z[1] < 1.0
}

/// Signed angle at `p0` from the geodesic to `p1` to the geodesic to `p2`, in `(−π, π]`.
fn signed_angle(p0: [f64; 2], p1: [f64; 2], p2: [f64; 2]) -> f64 {
    let (a, b) = (recentre(p0, p1), recentre(p0, p2));
    // arg(b / a) = atan2(a × b, a · b)
    (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1])
}

/// Hyperbolic log at `p0` of `p` in the chart centred at `p0` (`|log| = d(p0, p)`).
fn log_at(p0: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    let z = recentre(p0, p);
    let r = (z[0] * z[0] + z[1] * z[1]).sqrt();
    if r == 0.0 {
        return [0.0, 0.0];
    }
    let d = 2.0 * r.atanh();
    [z[0] * d / r, z[1] * d / r]
}

/// Evaluate a registration (module doc). Malformed input (lengths, indices, points not
/// strictly inside the disk, non-finite weights) is an [`InputError`] naming the element.
pub fn evaluate(input: &RegistrationInput) -> Result<RegistrationEvaluation, InputError> {
    let nf = input.triangles.len();
    let n = input.n_vertices;
    for (name, len) in [
        ("lifts", input.lifts.len()),
        ("weights", input.weights.len()),
        ("source_areas", input.source_areas.len()),
        ("source_angles", input.source_angles.len()),
    ] {
        if len != nf {
            return Err(InputError::Malformed { what: "registration input", detail: format!("{name} has {len} entries, the source has {nf} faces") });
        }
    }
    if !input.boundary.is_empty() && input.boundary.len() != n {
        return Err(InputError::Malformed {
            what: "registration input",
            detail: format!("boundary has {} entries, the source has {n} vertices", input.boundary.len()),
        });
    }
    if !(input.target_area > 0.0 && input.target_area.is_finite()) {
        return Err(InputError::Malformed { what: "registration input", detail: format!("target area {} is not finite and positive", input.target_area) });
    }
    for (f, t) in input.triangles.iter().enumerate() {
        if t.iter().any(|&v| v as usize >= n) {
            return Err(InputError::Malformed { what: "registration input", detail: format!("face {f} has a vertex out of range (n = {n})") });
        }
        for k in 0..3 {
            for j in 0..3 {
                if !inside(input.lifts[f][k][j]) {
                    return Err(InputError::Malformed {
                        what: "registration input",
                        detail: format!("face {f}, lift {k}, point {j}: {:?} is not inside the unit disk", input.lifts[f][k][j]),
                    });
                }
            }
            if !input.weights[f][k].is_finite() {
                return Err(InputError::Malformed { what: "registration input", detail: format!("face {f}: weight {k} is not finite") });
            }
        }
        if !(input.source_areas[f] > 0.0 && input.source_areas[f].is_finite()) {
            return Err(InputError::Malformed {
                what: "registration input",
                detail: format!("face {f}: source area {} is not positive", input.source_areas[f]),
            });
        }
    }
    let total_src: f64 = input.source_areas.iter().sum();
    let mut flipped = 0usize;
    let mut first_flipped = None;
    let mut flipped_area = 0.0;
    let mut angle_sum = vec![0.0f64; n];
    let mut signed_area = 0.0;
    let mut image_area = vec![0.0f64; nf];
    let mut res = vec![[0.0f64; 2]; n];
    let mut wsum = vec![0.0f64; n];
    let (mut ad_sum, mut ad_max) = (0.0f64, 0.0f64);
    for (f, t) in input.triangles.iter().enumerate() {
        let l0 = input.lifts[f][0];
        let (a, b) = (klein(recentre(l0[0], l0[1])), klein(recentre(l0[0], l0[2])));
        let sign = orient2d([0.0, 0.0], a, b);
        let positive = sign == Some(Sign::Positive);
        if !positive {
            flipped += 1;
            first_flipped.get_or_insert(f);
            flipped_area += input.source_areas[f];
        }
        let mut unsigned = 0.0;
        for k in 0..3 {
            let l = input.lifts[f][k];
            let ang = signed_angle(l[0], l[1], l[2]);
            angle_sum[t[k] as usize] += ang;
            unsigned += ang.abs();
            let d = (ang.abs() - input.source_angles[f][k]).abs();
            ad_sum += d;
            ad_max = ad_max.max(d);
            // mean value: the two neighbours of corner k, sides opposite corners k+2 and k+1
            let v = t[k] as usize;
            for (j, opp) in [(1usize, (k + 2) % 3), (2usize, (k + 1) % 3)] {
                let w = input.weights[f][opp];
                let g = log_at(l[0], l[j]);
                res[v][0] += w * g[0];
                res[v][1] += w * g[1];
                wsum[v] += w;
            }
        }
        let area = (PI - unsigned).max(0.0);
        image_area[f] = area;
        signed_area += if positive { area } else { -area };
    }
    let winding: Vec<Option<i64>> = angle_sum
        .iter()
        .map(|&s| {
            let w = s / (2.0 * PI);
            let r = w.round();
            if (w - r).abs() < 0.25 {
                Some(r as i64)
            } else {
                None
            }
        })
        .collect();
    let on_boundary = |v: usize| input.boundary.get(v).copied().unwrap_or(false);
    let bad: Vec<usize> = (0..n).filter(|&v| !on_boundary(v) && winding[v] != Some(1)).collect();
    let bad_turn: Vec<usize> = (0..n).filter(|&v| on_boundary(v) && !((angle_sum[v] / PI - 1.0).abs() < 0.25)).collect();
    let mean_value_residual: Vec<f64> =
        (0..n).map(|v| if wsum[v] > 0.0 && !on_boundary(v) { (res[v][0] * res[v][0] + res[v][1] * res[v][1]).sqrt() / wsum[v] } else { 0.0 }).collect();
    let total_img: f64 = image_area.iter().sum();
    let log_area_ratio = (0..nf)
        .map(|f| {
            let a = image_area[f] / total_img;
            let s = input.source_areas[f] / total_src;
            if a > 0.0 {
                (a / s).ln()
            } else {
                f64::NEG_INFINITY.max(-1e300)
            }
        })
        .collect();
    Ok(RegistrationEvaluation {
        flipped_faces: flipped,
        first_flipped,
        flipped_area_ratio: flipped_area / total_src,
        bad_winding: bad.len(),
        first_bad_winding: bad.first().copied(),
        bad_boundary_turn: bad_turn.len(),
        first_bad_boundary_turn: bad_turn.first().copied(),
        winding,
        degree_ratio: signed_area / input.target_area,
        mean_value_residual,
        log_area_ratio,
        angle_distortion_mean: ad_sum / (3 * nf.max(1)) as f64,
        angle_distortion_max: ad_max,
    })
}

impl RegistrationEvaluation {
    /// `registration_flipped_faces` ≤ 0 (exact orientation).
    pub fn flip_check(&self) -> Check {
        Check::at_most(
            "registration_flipped_faces",
            self.flipped_faces as f64,
            0.0,
            format!("flipped-area ratio {:.3e}; first flipped face {:?}", self.flipped_area_ratio, self.first_flipped),
        )
        .because("an orientation-preserving diffeomorphism has no flipped triangle; the sign is exact")
    }

    /// `registration_winding` ≤ 0: vertices whose image one-ring does not wind exactly once.
    pub fn winding_check(&self) -> Check {
        let detail = match self.first_bad_winding {
            Some(v) => format!("first bad vertex {v}: winding {:?}", self.winding[v]),
            None => "every vertex's image corners sum to 2π".to_string(),
        };
        Check::at_most("registration_winding", self.bad_winding as f64, 0.0, detail)
            .because("a local homeomorphism winds exactly once around every interior vertex (an integer, decided with margin 0.25)")
    }

    /// `registration_boundary_half_turn` ≤ 0: boundary vertices whose image corners do not
    /// sum to π (margin 0.25 π).
    pub fn boundary_half_turn_check(&self) -> Check {
        let detail = match self.first_bad_boundary_turn {
            Some(v) => format!("{} boundary vertices; first {v}", self.bad_boundary_turn),
            None => "every boundary vertex's image corners sum to a half-turn".to_string(),
        };
        Check::at_most("registration_boundary_half_turn", self.bad_boundary_turn as f64, 0.0, detail)
            .because("a homeomorphism onto a surface with geodesic boundary sends a boundary vertex's one-ring onto a half-disk at its image (the boundary neighbours on the boundary geodesic on either side); decided with margin 0.25 π")
    }

    /// [`RegistrationEvaluation::bijective`] and every boundary vertex a half-turn.
    pub fn bijective_with_boundary(&self) -> bool {
        self.bijective() && self.bad_boundary_turn == 0
    }

    /// `registration_degree`: `|signed image area / target area − 1|` ≤ 1e-6.
    pub fn degree_check(&self) -> Check {
        Check::at_most("registration_degree", (self.degree_ratio - 1.0).abs(), 1e-6, format!("signed image area / target area = {:.12}", self.degree_ratio))
            .because("for a continuous piecewise-geodesic map the signed image area is deg × target area exactly; 1e-6 is the f64 rounding of π − Σθ summed over up to 10⁶ faces with margin")
    }

    /// All three bijectivity checks passed.
    pub fn bijective(&self) -> bool {
        self.flipped_faces == 0 && self.bad_winding == 0 && (self.degree_ratio - 1.0).abs() <= 1e-6
    }

    /// `registration_mean_value`: `max_v |Σ k log| / Σ k` ≤ `tol`.
    pub fn mean_value_check(&self, tol: f64, reason: &str) -> Check {
        let (mut worst, mut at) = (0.0f64, 0usize);
        for (v, &r) in self.mean_value_residual.iter().enumerate() {
            if crate::worse(r, worst) {
                worst = r;
                at = v;
            }
        }
        Check::at_most("registration_mean_value", worst, tol, format!("worst vertex {at}")).because(reason)
    }

    /// Quantiles (5 %, 50 %, 95 %) of the log area ratio.
    pub fn log_area_quantiles(&self) -> [f64; 3] {
        let mut v: Vec<f64> = self.log_area_ratio.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return [0.0; 3];
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        [q(0.05), q(0.5), q(0.95)]
    }

    /// Histogram of the log area ratio: counts in `bins` equal bins over `[-range, range]`
    /// (values outside go to the end bins).
    pub fn log_area_histogram(&self, bins: usize, range: f64) -> Vec<usize> {
        let mut h = vec![0usize; bins.max(1)];
        for &x in &self.log_area_ratio {
            let t = ((x + range) / (2.0 * range) * bins as f64).floor();
            let i = if t.is_finite() { t.clamp(0.0, (bins - 1) as f64) as usize } else { 0 };
            h[i] += 1;
        }
        h
    }
}

/// `registration_landmark_mismatch` ≤ `tol`: the largest distance of a landmark vertex's
/// image from its target landmark position.
pub fn landmark_check(mismatch: &[f64], tol: f64) -> Check {
    let worst = mismatch.iter().copied().fold(0.0f64, |a, b| if crate::worse(b, a) { b } else { a });
    Check::at_most("registration_landmark_mismatch", worst, tol, format!("{} landmark vertices", mismatch.len()))
        .because("landmarks are hard constraints: matched exactly up to rounding")
}

/// One sliding landmark copy for [`landmark_parameter_check`]: its signed hyperbolic
/// displacement along its boundary axis from its start, the arclength change `a(σ) − a(σ₀)`
/// its parameter `σ` names, and the resolution the comparison is held to (the caller's
/// `max(1e-9, 1e3 ε/δ)`, δ = 1 − |z| of the image).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandmarkParameterRow {
    /// Index of the copy (a cut-surface vertex), named in the detail.
    pub copy: usize,
    /// Signed hyperbolic displacement along the axis.
    pub displacement: f64,
    /// `a(σ) − a(σ₀)`, the arclength change the parameter says.
    pub arclength_change: f64,
    /// The resolution the two are compared at (> 0).
    pub resolution: f64,
}

/// `registration_landmark_on_parameter` ≤ 1: per sliding landmark copy,
/// `|displacement − arclength_change| / resolution` ([`LandmarkParameterRow`]): the image sits at
/// the target point its (edge, fraction) names. A NaN, infinite or non-positive entry fails.
pub fn landmark_parameter_check(rows: &[LandmarkParameterRow]) -> Check {
    let (mut worst, mut gap, mut at) = (0.0f64, 0.0f64, 0usize);
    for r in rows {
        let g = (r.displacement - r.arclength_change).abs();
        let x = if r.resolution > 0.0 && r.resolution.is_finite() { g / r.resolution } else { f64::NAN };
        if crate::worse(x, worst) {
            (worst, gap, at) = (x, g, r.copy);
        }
    }
    Check::at_most(
        "registration_landmark_on_parameter",
        crate::finite_or_unbounded(worst),
        1.0,
        format!("max over {} sliding landmark copies of |signed displacement along its axis − (a(σ) − a(σ₀))| / max(1e-9, 1e3 ε/δ); worst copy {at}: {gap:.3e}", rows.len()),
    )
    .because("each accepted step moves both copies along their axes by exactly the arclength change of their σ (exp along the tangent), so the image is at the target point its (edge, fraction) names up to rounding; 1e3 × the disk's resolution ε/δ, far below an edge")
}

/// One located image for [`locate_agreement_check`]: the face the map's locate chose, and the
/// face a second, independent walk found in the image's own chart with the image's smallest
/// barycentric weight there (`None` where that walk did not end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocateAgreementRow {
    /// The source vertex (named in the detail).
    pub vertex: usize,
    /// The target face the map gives it.
    pub located_face: usize,
    /// The target face containing the image in its own chart, and the image's smallest
    /// weight in that face.
    pub chart_face: Option<(usize, f64)>,
}

/// Smallest weight at which an image counts as strictly inside its chart face: 1e-6 of the
/// face, far above the rounding of weights computed in a one-ring chart (≤ 1e-12 there) and
/// far below a face.
pub const LOCATE_INSIDE_WEIGHT: f64 = 1e-6;

/// `registration_locate_chart_agreement` = 0: the number of images that lie strictly inside
/// (smallest weight > [`LOCATE_INSIDE_WEIGHT`]) a face of their own chart other than the face
/// the map gives them. An image within that margin of a side may be given either face of the
/// side. Rows without a chart face are counted in the detail, not as failures.
pub fn locate_agreement_check(rows: &[LocateAgreementRow]) -> Check {
    let (mut wrong, mut unchecked, mut first) = (0usize, 0usize, None);
    for r in rows {
        match r.chart_face {
            None => unchecked += 1,
            Some((f, w)) => {
                if f != r.located_face && !(w <= LOCATE_INSIDE_WEIGHT) {
                    wrong += 1;
                    first.get_or_insert((r.vertex, r.located_face, f, w));
                }
            }
        }
    }
    let detail = match first {
        Some((v, a, b, w)) => format!("{wrong} of {} images lie inside another face of their chart; first: source vertex {v} given face {a}, inside face {b} (smallest weight {w:.3e}); {unchecked} not walked in their chart", rows.len()),
        None => format!("{} images, each in the face of its own chart or within {LOCATE_INSIDE_WEIGHT:e} of its side; {unchecked} not walked in their chart", rows.len()),
    };
    Check::at_most("registration_locate_chart_agreement", wrong as f64, 0.0, detail).because(
        "the map's (face, weights) must name the face that holds the image: located a second time in the image's own well-conditioned chart, away from a side only that face can; a locate through an ill-conditioned frame (deck entries ~1e6) once gave 7 conte69 vertices faces 4–5 mm away with every other check passing",
    )
}

/// The stationarity violation of one vertex sliding along a landmark polyline from its
/// one-sided derivatives `dE/dσ` (normalised to a length by the caller): inside a segment
/// (`backward` `None`) the derivative itself, `|forward|`; at a polyline vertex (a kink of
/// the piecewise-linear parameterisation) a minimum needs `forward ≥ 0` and `backward ≤ 0`,
/// so the violation is `max(0, −forward, backward)`.
pub fn slide_violation(forward: f64, backward: Option<f64>) -> f64 {
    match backward {
        None => crate::finite_or_unbounded(forward.abs()),
        Some(b) => crate::finite_or_unbounded(0.0f64.max(-forward).max(b)),
    }
}

/// `registration_landmark_slide_stationary` ≤ `tol`: the mean-value property of the vertices
/// sliding along their landmarks, restricted to their one allowed direction (the gradient
/// projected on the tied direction of the two copies, one-sided at a polyline vertex:
/// [`slide_violation`]); `rows[i] = (forward, backward)`.
pub fn landmark_slide_check(rows: &[(f64, Option<f64>)], tol: f64) -> Check {
    let (mut worst, mut at, mut kinks) = (0.0f64, 0usize, 0usize);
    for (i, &(f, b)) in rows.iter().enumerate() {
        kinks += b.is_some() as usize;
        let x = slide_violation(f, b);
        if crate::worse(x, worst) {
            worst = x;
            at = i;
        }
    }
    Check::at_most("registration_landmark_slide_stationary", worst, tol, format!("{} sliding landmark vertices ({kinks} at a target landmark vertex); worst {at}", rows.len()))
        .because("at the harmonic map with the landmark vertices free along the landmark, the energy is stationary along each vertex's tied direction (one-sided at a kink): at a Newton fixed point the residual is bounded by the last steps, as the mean-value residual")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inside a segment the derivative must vanish; at a kink it may be one-sided-positive
    /// both ways (a V-shaped minimum) but not descending on either side. Planted: a descending
    /// side at a kink, and a non-zero derivative inside a segment, fail.
    #[test]
    fn slide_stationarity_one_sided_at_kinks() {
        let ok = landmark_slide_check(&[(1e-13, None), (0.3, Some(-0.2)), (0.0, Some(0.0))], 1e-9);
        assert!(ok.pass, "{ok:?}");
        let bad = landmark_slide_check(&[(1e-13, None), (-0.3, Some(-0.4))], 1e-9);
        assert!(!bad.pass && bad.detail.contains("worst 1"), "{bad:?}");
        let bad = landmark_slide_check(&[(0.3, Some(0.2))], 1e-9);
        assert!(!bad.pass);
        let bad = landmark_slide_check(&[(-1e-6, None)], 1e-9);
        assert!(!bad.pass && (bad.value - 1e-6).abs() < 1e-18);
        assert!(!landmark_slide_check(&[(f64::NAN, None)], 1e-9).pass);
    }

    /// A copy on its parameter passes; planted: one copy moved along its axis by twice its
    /// resolution without its σ (the image no longer at the point its (edge, fraction) names),
    /// a NaN displacement and a zero resolution fail, naming the copy.
    #[test]
    fn landmark_parameter_check_fails_a_copy_off_its_parameter() {
        let row = |copy, displacement: f64, arclength_change: f64| LandmarkParameterRow { copy, displacement, arclength_change, resolution: 1e-9 };
        let ok = landmark_parameter_check(&[row(3, 0.25, 0.25 + 4e-10), row(7, -0.1, -0.1)]);
        assert!(ok.pass && ok.value < 0.5, "{ok:?}");
        let bad = landmark_parameter_check(&[row(3, 0.25, 0.25), row(7, -0.1 + 2e-9, -0.1)]);
        assert!(!bad.pass && bad.detail.contains("worst copy 7") && (bad.value - 2.0).abs() < 1e-3, "{bad:?}");
        assert!(!landmark_parameter_check(&[row(1, f64::NAN, 0.0)]).pass);
        assert!(!landmark_parameter_check(&[LandmarkParameterRow { resolution: 0.0, ..row(1, 0.0, 0.0) }]).pass);
        assert!(landmark_parameter_check(&[]).pass);
    }

    /// Same face, or another face with the image on their common side, pass; planted: an image
    /// well inside another face of its chart fails and is named; an unwalked image is counted,
    /// not failed; a NaN weight fails.
    #[test]
    fn locate_agreement_fails_an_image_given_the_wrong_face() {
        let row = |vertex, located_face, chart_face| LocateAgreementRow { vertex, located_face, chart_face };
        let ok = locate_agreement_check(&[row(0, 5, Some((5, 0.2))), row(1, 6, Some((7, 1e-9))), row(2, 8, None)]);
        assert!(ok.pass && ok.detail.contains("1 not walked"), "{ok:?}");
        let bad = locate_agreement_check(&[row(0, 5, Some((5, 0.2))), row(9, 6, Some((7, 0.1)))]);
        assert!(!bad.pass && bad.value == 1.0 && bad.detail.contains("source vertex 9 given face 6, inside face 7"), "{bad:?}");
        assert!(!locate_agreement_check(&[row(3, 1, Some((2, f64::NAN)))]).pass);
    }

    /// A hexagon fan around one interior vertex (the ring is boundary): flips, the centre's
    /// winding and mean value, the degree against the fan's own area.
    fn fan(r: f64, centre: [f64; 2]) -> (Vec<[u32; 3]>, Vec<[f64; 2]>) {
        let mut pts = vec![centre];
        for i in 0..6 {
            let a = i as f64 * PI / 3.0;
            pts.push([centre[0] + r * a.cos(), centre[1] + r * a.sin()]);
        }
        let tris = (0..6).map(|i| [0, 1 + i as u32, 1 + ((i + 1) % 6) as u32]).collect();
        (tris, pts)
    }

    fn lifts_of(tris: &[[u32; 3]], pts: &[[f64; 2]]) -> Vec<[[[f64; 2]; 3]; 3]> {
        tris.iter().map(|t| [0, 1, 2].map(|k| [0, 1, 2].map(|j| pts[t[(k + j) % 3] as usize]))).collect()
    }

    fn eval(tris: &[[u32; 3]], pts: &[[f64; 2]], target_area: f64) -> RegistrationEvaluation {
        let lifts = lifts_of(tris, pts);
        let w = vec![[0.5; 3]; tris.len()];
        let areas = vec![1.0; tris.len()];
        let ang = vec![[PI / 3.0; 3]; tris.len()];
        let b: Vec<bool> = (0..pts.len()).map(|v| v != 0).collect();
        evaluate(&RegistrationInput {
            triangles: tris,
            n_vertices: pts.len(),
            lifts: &lifts,
            weights: &w,
            source_areas: &areas,
            source_angles: &ang,
            target_area,
            boundary: &b,
        })
        .expect("valid input")
    }

    #[test]
    fn symmetric_fan_passes_and_planted_defects_fail() {
        let (tris, pts) = fan(0.3, [0.0, 0.0]);
        let e = eval(&tris, &pts, 1.0);
        assert!(e.flip_check().pass);
        assert_eq!(e.winding[0], Some(1));
        assert!(e.mean_value_residual[0] < 1e-14, "{}", e.mean_value_residual[0]);
        // the signed image area of the fan is its hyperbolic area: degree 1 against it
        let area: f64 = {
            let lifts = lifts_of(&tris, &pts);
            lifts.iter().map(|l| PI - (0..3).map(|k| signed_angle(l[k][0], l[k][1], l[k][2]).abs()).sum::<f64>()).sum()
        };
        let e1 = eval(&tris, &pts, area);
        assert!(e1.degree_check().pass, "{}", e1.degree_ratio);
        // planted: a degree-2 covering (every face twice) fails the degree
        let mut t2 = tris.clone();
        t2.extend(tris.iter().copied());
        let e2 = eval(&t2, &pts, area);
        assert!(!e2.degree_check().pass && (e2.degree_ratio - 2.0).abs() < 1e-9);
        assert_eq!(e2.winding[0], Some(2));
        assert!(!e2.winding_check().pass);
        // planted: a perturbed centre fails the mean value check at 1e-6 and is named
        let mut p3 = pts.clone();
        p3[0] = [0.01, 0.0];
        let e3 = eval(&tris, &p3, area);
        let c = e3.mean_value_check(1e-6, "test");
        assert!(!c.pass && c.detail.contains("vertex 0"), "{c:?}");
        // planted: a flipped triangle (the centre moved outside the ring) is counted exactly
        let mut p4 = pts.clone();
        p4[0] = [0.45, 0.0];
        let e4 = eval(&tris, &p4, area);
        assert!(e4.flipped_faces >= 1 && !e4.flip_check().pass && e4.flipped_area_ratio > 0.0);
        assert!(!e4.bijective());
    }

    /// A boundary vertex whose one-ring image is a half-disk passes the half-turn test;
    /// planted: a boundary neighbour moved across (the ring folds back) fails it.
    #[test]
    fn boundary_half_turn_and_a_planted_fold() {
        let tris = vec![[0u32, 1, 2], [0, 2, 3]];
        let run = |pts: &[[f64; 2]]| {
            let lifts = lifts_of(&tris, pts);
            let b = vec![true, false, false, false];
            evaluate(&RegistrationInput {
                triangles: &tris,
                n_vertices: 4,
                lifts: &lifts,
                weights: &[[0.5; 3]; 2],
                source_areas: &[1.0; 2],
                source_angles: &[[PI / 3.0; 3]; 2],
                target_area: 1.0,
                boundary: &b,
            })
            .unwrap()
        };
        let good = run(&[[0.0, 0.0], [0.3, 0.0], [0.0, 0.3], [-0.3, 0.0]]);
        assert!(good.boundary_half_turn_check().pass, "{:?}", good.boundary_half_turn_check());
        let folded = run(&[[0.0, 0.0], [0.3, 0.0], [0.0, 0.3], [0.3, 0.05]]);
        let c = folded.boundary_half_turn_check();
        assert!(!c.pass && c.detail.contains("first 0"), "{c:?}");
        assert!(!folded.bijective_with_boundary());
    }

    #[test]
    fn far_from_the_origin_the_fan_is_still_recognised() {
        let (tris, pts) = fan(0.01, [0.9, 0.2]);
        let e = eval(&tris, &pts, 1.0);
        assert_eq!(e.flipped_faces, 0);
        assert_eq!(e.winding[0], Some(1));
    }

    #[test]
    fn malformed_input_is_an_error_naming_the_face() {
        let (tris, mut pts) = fan(0.3, [0.0, 0.0]);
        pts[2] = [1.5, 0.0];
        let lifts = lifts_of(&tris, &pts);
        let w = vec![[0.5; 3]; tris.len()];
        let areas = vec![1.0; tris.len()];
        let ang = vec![[PI / 3.0; 3]; tris.len()];
        let e = evaluate(&RegistrationInput {
            triangles: &tris,
            n_vertices: pts.len(),
            lifts: &lifts,
            weights: &w,
            source_areas: &areas,
            source_angles: &ang,
            target_area: 1.0,
            boundary: &[],
        });
        assert!(e.unwrap_err().to_string().contains("face"));
    }

    #[test]
    fn landmark_check_fails_on_a_mismatch() {
        assert!(landmark_check(&[0.0, 1e-15], 1e-12).pass);
        assert!(!landmark_check(&[0.0, 1e-3], 1e-12).pass);
    }
}

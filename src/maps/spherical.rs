//! The spherical conformal map of a closed genus-0 surface (§3.3): the harmonic map
//! `φ: S → S²` normalised by `∫_S φ ds = 0`, which for genus 0 is conformal.
//!
//! §3.3 computes it by the heat flow `dφ/dt = −Δ^∥φ`, where `Δ^∥φ = Δφ − ⟨Δφ, φ⟩φ` is the
//! tangential part of the Laplacian, started at the Gauss map, with the mass centre kept at
//! the origin. The flow from the Gauss map is slow (explicit steps need `dt ~ h²`), so the
//! default reaches the same harmonic map faster:
//!
//! 1. **Pole map** (Angenent–Haker–Tannenbaum–Kikinis): the conformal map of `S \ {p}` to
//!    the plane with a simple pole at the centroid `p` of a puncture face solves the linear
//!    system `L z = 2π (∂_x − i∂_y) δ_p`; discretely the right-hand side is
//!    `2π(∂_x φ_k − i ∂_y φ_k)` at the three corners of the face (`φ_k` the hat functions,
//!    in an orthonormal frame of the face), zero elsewhere. `L` is singular with the
//!    constants as kernel and the data sum to zero, so one pinned vertex fixes the gauge.
//! 2. **Inverse stereographic projection** `z ↦ (2x, 2y, |z|² − 1)/(|z|² + 1)`, the pole
//!    going to the north pole; the orientation is made outward.
//! 3. **Möbius normalisation**: the boost `x ↦ (1 − |b|²)(x − b)/|x − b|² − b` (a conformal
//!    automorphism of the sphere) composed until the area-weighted mass centre
//!    `Σ A_i φ_i / Σ A_i` vanishes (Newton's method with the exact Jacobian `2(I − S)` at
//!    `b = 0`, `S = Σ w_i φ_i φ_iᵀ`).
//! 4. **Tangential-Laplacian flow** to the discrete harmonic map, implicit in `L`:
//!    `(M + τL) φ̃ = M φ + τ Λ φ`, `Λ = diag(⟨(Lφ)_i, φ_i⟩)`, `φ ← φ̃/|φ̃|`, then step 3.
//!    Harmonic maps (`Lφ = Λφ`) are its fixed points; one factorization of `M + τL` serves
//!    every step. It stops when no point moves by more than the tolerance.
//!
//! Flips are decided exactly: a face is inverted when `orient3d(a, b, c, 0) > 0` (its normal
//! points towards the origin). If the map has flips (negative cotangent weights), the
//! default falls back to the intrinsic-Delaunay Laplacian, then to a safe construction:
//! puncture the face, map the disk `S \ f` onto a triangle with mean-value weights (an
//! embedding by Floater's theorem), project and normalise (no flow).
use super::harmonic::face_lengths;
use super::weights::{laplacian, mean_value_weights, WeightKind, WeightedLaplacian};
use super::MapError;
use crate::dec::laplace::{cotan_weights, mass_lumped};
use crate::linalg::{DirichletSolver, SparseCholesky, SparseLu};
use crate::metric::angles::face_areas;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::{EdgeId, FaceId, HalfEdgeMesh, VertexId};
use faer::sparse::SparseColMat;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use crate::exact::{orient3d_checked, Sign};

/// Parameters of [`spherical_conformal_map`].
#[derive(Debug, Clone, PartialEq)]
pub struct SphereOptions {
    /// Weights of the pole map and the flow (default: cotangent).
    pub weights: WeightKind,
    /// The face punctured for the pole (default: the face of largest area, lowest id on ties).
    pub puncture: Option<FaceId>,
    /// Maximum tangential-Laplacian flow steps after the initial map (default 200; 0 = none).
    pub max_flow_steps: usize,
    /// The flow stops when no point moves by more than this (chordal distance on the unit
    /// sphere; default 1e-9).
    pub flow_tolerance: f64,
    /// Implicit time step of the flow, in units of `Area(S)/4π` (dimensionless; default 10).
    pub time_step: f64,
    /// Möbius normalisation stops when `|mass centre| ≤` this (default 1e-12).
    pub mobius_tolerance: f64,
    /// Cap on Möbius Newton steps per normalisation (default 100).
    pub mobius_max_iterations: usize,
    /// On flips, try the intrinsic-Delaunay Laplacian and then the mean-value puncture map
    /// (default true).
    pub fallback: bool,
    /// When every attempt has flips, keep the last attempt (else the best earlier one). Kept
    /// for compatibility: `true` also means `policy: CheckPolicy::Lenient`.
    pub allow_flips: bool,
    /// The verdict policy ([`crate::report`]): `Gate` (default) turns a failed check into
    /// [`MapError::CheckFailed`] carrying the [`SphereMap`]; `Lenient` returns `Ok`.
    pub policy: CheckPolicy,
}

impl Default for SphereOptions {
    fn default() -> Self {
        SphereOptions {
            weights: WeightKind::Cotangent,
            puncture: None,
            max_flow_steps: 200,
            flow_tolerance: 1e-9,
            time_step: 10.0,
            mobius_tolerance: 1e-12,
            mobius_max_iterations: 100,
            fallback: true,
            allow_flips: false,
            policy: CheckPolicy::Gate,
        }
    }
}

/// Quality of a map to the unit sphere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SphereQuality {
    /// Faces whose chordal image has its normal towards the origin (exact `orient3d`).
    pub flipped_faces: usize,
    /// Faces whose chordal image is coplanar with the origin (exact).
    pub zero_area_faces: usize,
    /// The first flipped face.
    pub first_flipped: Option<FaceId>,
    /// `max |ln(θ'/θ)|` over corners, θ' the corner angle of the chordal image triangle.
    pub max_angle_distortion: f64,
    /// Mean `|ln(θ'/θ)|` over corners.
    pub mean_angle_distortion: f64,
    /// `max |μ|` of the affine map from each source face to its chordal image (flips are
    /// counted separately: both triangles are laid out counter-clockwise).
    pub max_beltrami: f64,
    /// Mean `|μ|`.
    pub mean_beltrami: f64,
    /// Source-area-weighted mean `|μ|` of the chordal map.
    #[serde(default)]
    pub area_weighted_beltrami: f64,
    /// Source-area-weighted 95th percentile of `|μ|`.
    #[serde(default)]
    pub p95_beltrami: f64,
    /// Mesh size `h = mean side / √area` of the source.
    #[serde(default)]
    pub mesh_size: f64,
    /// Harmonic energy `½ Σ_e w_e |φ_a − φ_b|²` with the source's cotangent weights
    /// (`4π` for a smooth conformal map; ≥ the image area).
    pub harmonic_energy: f64,
    /// Total area of the chordal image triangles (`< 4π`).
    pub image_area: f64,
    /// `|Σ A_i φ_i| / Σ A_i` (the §3.3 normalisation; 0 when centred).
    pub mass_center: f64,
    /// `max_i |(Lφ)_i − ⟨(Lφ)_i, φ_i⟩ φ_i| / Σ_j |w_ij|`: the tangential Laplacian relative
    /// to the local weight scale (0 for a discrete harmonic map).
    pub tangential_residual: f64,
    /// `max_i ||φ_i| − 1|`.
    pub unit_error: f64,
}

/// One attempt of [`spherical_conformal_map`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SphereAttempt {
    /// `"pole_flow"` or `"puncture_mean_value"`.
    pub method: String,
    /// Weights used.
    pub weights: WeightKind,
    /// Flow steps taken.
    pub flow_steps: usize,
    /// Flipped faces (exact).
    pub flipped_faces: usize,
    /// Zero faces (exact).
    pub zero_area_faces: usize,
    /// `max |μ|`.
    pub max_beltrami: f64,
    /// Harmonic energy.
    pub harmonic_energy: f64,
}

/// A conformal map to the unit sphere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SphereMap {
    /// One point of the unit sphere per vertex.
    pub points: Vec<[f64; 3]>,
    /// How the returned map was made (`"pole_flow"` or `"puncture_mean_value"`).
    pub method: String,
    /// Its weights.
    pub weights: WeightKind,
    /// True when a fallback was used.
    pub fell_back: bool,
    /// The punctured face.
    pub puncture: FaceId,
    /// Flow steps of the returned map.
    pub flow_steps: usize,
    /// Whether the flow met its tolerance (true when no flow was run).
    pub converged: bool,
    /// Every attempt in order.
    pub attempts: Vec<SphereAttempt>,
    /// Quality of the returned map.
    pub quality: SphereQuality,
}

/// Error unless `mesh` is a closed connected genus-0 surface.
pub fn check_sphere(mesh: &HalfEdgeMesh) -> Result<(), MapError> {
    if mesh.n_components() == 1 && mesh.boundary_loops().is_empty() && mesh.euler_characteristic() == 2 {
        return Ok(());
    }
    Err(MapError::WrongTopology {
        expected: "a closed genus-0 surface (connected, no boundary, Euler characteristic 2)".into(),
        found: super::harmonic::describe_topology(mesh),
    })
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 && n.is_finite() {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Inverse stereographic projection from the north pole: `z ↦ (2x, 2y, |z|² − 1)/(|z|² + 1)`.
pub fn inverse_stereographic(z: [f64; 2]) -> [f64; 3] {
    let r2 = z[0] * z[0] + z[1] * z[1];
    if !r2.is_finite() {
        return [0.0, 0.0, 1.0];
    }
    let d = r2 + 1.0;
    normalize([2.0 * z[0] / d, 2.0 * z[1] / d, (r2 - 1.0) / d])
}

/// The Möbius boost of the unit sphere moving `b` (|b| < 1) to the origin of the ball:
/// `x ↦ (1 − |b|²)(x − b)/|x − b|² − b`. Orientation preserving, conformal.
pub fn mobius_boost(x: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let bb = dot(b, b);
    let d = sub(x, b);
    let dd = dot(d, d);
    if dd <= 0.0 {
        return normalize(x);
    }
    let s = (1.0 - bb) / dd;
    normalize([s * d[0] - b[0], s * d[1] - b[1], s * d[2] - b[2]])
}

/// Compose Möbius boosts until the `weights`-weighted mass centre of `points` is below `tol`
/// (Newton steps `b = (2(I − S))⁻¹ c`, `|b| ≤ 0.5`). Returns `(steps, final |c|)`.
pub fn mobius_center(points: &mut [[f64; 3]], weights: &[f64], tol: f64, max_iter: usize) -> (usize, f64) {
    let total: f64 = weights.iter().sum();
    let center = |pts: &[[f64; 3]]| -> ([f64; 3], [[f64; 3]; 3]) {
        let mut c = [0.0; 3];
        let mut s = [[0.0; 3]; 3];
        for (p, &w) in pts.iter().zip(weights) {
            let w = w / total;
            for i in 0..3 {
                c[i] += w * p[i];
                for j in 0..3 {
                    s[i][j] += w * p[i] * p[j];
                }
            }
        }
        (c, s)
    };
    let mut it = 0;
    loop {
        let (c, s) = center(points);
        let nc = norm(c);
        if nc <= tol || it >= max_iter || !nc.is_finite() {
            return (it, nc);
        }
        let j = nalgebra::Matrix3::from_fn(|r, k| 2.0 * ((r == k) as u8 as f64 - s[r][k]));
        let cv = nalgebra::Vector3::new(c[0], c[1], c[2]);
        let mut b = match j.lu().solve(&cv) {
            Some(b) if b.iter().all(|x| x.is_finite()) => [b[0], b[1], b[2]],
            _ => [0.75 * c[0], 0.75 * c[1], 0.75 * c[2]],
        };
        let nb = norm(b);
        if nb > 0.5 {
            b = [0.5 * b[0] / nb, 0.5 * b[1] / nb, 0.5 * b[2] / nb];
        }
        for p in points.iter_mut() {
            *p = mobius_boost(*p, b);
        }
        it += 1;
    }
}

/// Exact orientation classes of a map to the sphere: `(inverted, coplanar-with-origin)`,
/// decided by [`crate::exact::orient3d`] with the origin as fourth point.
pub fn exact_sphere_orientation(triangles: &[[u32; 3]], pts: &[[f64; 3]]) -> (Vec<FaceId>, Vec<FaceId>) {
    let (mut flipped, mut zero) = (Vec::new(), Vec::new());
    for (f, t) in triangles.iter().enumerate() {
        let p = |k: usize| pts.get(t[k] as usize).copied().unwrap_or([f64::NAN; 3]);
        // Shewchuk's convention: Positive when the origin lies below the face (outward normal)
        match orient3d_checked(p(0), p(1), p(2), [0.0; 3]) {
            Some(Sign::Positive) => {}
            Some(Sign::Negative) => flipped.push(FaceId::from_idx(f)),
            Some(Sign::Zero) | None => zero.push(FaceId::from_idx(f)),
        }
    }
    (flipped, zero)
}

/// The three lengths (opposite corners) of the triangle `p`.
fn tri_lengths(p: [[f64; 3]; 3]) -> [f64; 3] {
    [norm(sub(p[2], p[1])), norm(sub(p[0], p[2])), norm(sub(p[1], p[0]))]
}

/// Measure a map to the unit sphere on the source metric `lengths`, with the checks (all
/// from `verify`) `sphere_flips` (exact, tolerance 0), `on_unit_sphere` (1e-12),
/// `mass_center` (1e-9), the fold test `beltrami_max_abs_mu` (< 1) and the conformality check
/// `beltrami_mean_abs_mu ≤ 4h`, both on the **chordal** map (each source face to the flat
/// triangle of its image points, [`verify::cauchy_riemann::beltrami_chordal`]; flips are
/// `sphere_flips`' business). Angle distortion, energy, image area, tangential residual are
/// measurements ([`sphere_measurements`]).
pub fn sphere_quality(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    points: &[[f64; 3]],
) -> Result<(SphereQuality, Vec<Check>), MapError> {
    if points.len() != mesh.n_vertices() {
        return Err(MapError::InvalidParameter(format!(
            "{} sphere points for {} vertices",
            points.len(),
            mesh.n_vertices()
        )));
    }
    let tris = mesh.triangles();
    let (flipped, zero) = exact_sphere_orientation(tris, points);
    let fl = face_lengths(mesh, lengths);
    let (mut max_log, mut sum_log, mut n_log) = (0.0f64, 0.0f64, 0usize);
    let mut image_area = 0.0;
    for (t, l) in tris.iter().zip(&fl) {
        let p = [points[t[0] as usize], points[t[1] as usize], points[t[2] as usize]];
        let m = tri_lengths(p);
        image_area += crate::metric::angles::triangle_area(m);
        let (Some(a), Some(b)) = (verify::gauss_bonnet::euclidean_angles(*l), verify::gauss_bonnet::euclidean_angles(m))
        else {
            continue;
        };
        for k in 0..3 {
            let v = (b[k] / a[k]).ln().abs();
            if v.is_finite() {
                max_log = max_log.max(v);
                sum_log += v;
                n_log += 1;
            }
        }
    }
    let br = verify::cauchy_riemann::beltrami_chordal(tris, &fl, points);
    let w = cotan_weights(mesh, lengths)?;
    let mut energy = 0.0;
    let mut lphi = vec![[0.0f64; 3]; mesh.n_vertices()];
    let mut wsum = vec![0.0f64; mesh.n_vertices()];
    for (e, &we) in w.iter().enumerate() {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        let d = sub(points[a.idx()], points[b.idx()]);
        energy += we * dot(d, d);
        for i in 0..3 {
            lphi[a.idx()][i] += we * d[i];
            lphi[b.idx()][i] -= we * d[i];
        }
        wsum[a.idx()] += we.abs();
        wsum[b.idx()] += we.abs();
    }
    energy *= 0.5;
    let mut tres = 0.0f64;
    for (i, (g, p)) in lphi.iter().zip(points).enumerate() {
        let lam = dot(*g, *p);
        let t = [g[0] - lam * p[0], g[1] - lam * p[1], g[2] - lam * p[2]];
        if wsum[i] > 0.0 {
            tres = tres.max(norm(t) / wsum[i]);
        }
    }
    let mass = mass_lumped(mesh, lengths)?;
    let total: f64 = mass.iter().sum();
    let mut c = [0.0; 3];
    for (p, &m) in points.iter().zip(&mass) {
        for i in 0..3 {
            c[i] += m * p[i] / total;
        }
    }
    let unit_error = points.iter().map(|p| (norm(*p) - 1.0).abs()).fold(0.0, f64::max);
    let q = SphereQuality {
        flipped_faces: flipped.len(),
        zero_area_faces: zero.len(),
        first_flipped: flipped.first().copied(),
        max_angle_distortion: max_log,
        mean_angle_distortion: if n_log > 0 { sum_log / n_log as f64 } else { 0.0 },
        max_beltrami: if br.undefined_faces.is_empty() { br.max_abs_mu } else { verify::UNBOUNDED },
        mean_beltrami: br.mean_abs_mu,
        area_weighted_beltrami: br.area_weighted_mean_abs_mu,
        p95_beltrami: br.p95_abs_mu,
        mesh_size: br.mesh_size,
        harmonic_energy: energy,
        image_area,
        mass_center: norm(c),
        tangential_residual: tres,
        unit_error,
    };
    let checks = vec![
        verify::flips::sphere_flips(tris, points, verify::flips::ExpectedOrientation::CounterClockwise)
            .check()
            .because(super::harmonic::FLIPS_REASON),
        verify::flips::on_unit_sphere(points, 1e-12)
            .because("every point is normalised by p/|p| in f64: |p| = 1 to a few ulps"),
        verify::maps::mass_center(tris, &fl, points, 1e-9).because(
            "the Mobius Newton iteration stops at |centre| <= 1e-12 (quadratic convergence); 1e-9 leaves room for \
             the mass matrix being recomputed independently",
        ),
        br.check(1.0 - 1e-12).because(super::harmonic::FOLD_TEST_REASON),
        super::harmonic::conformality_check(&br),
        super::harmonic::p95_check(&br),
    ];
    Ok((q, checks))
}

/// The informational numbers of a sphere map, for a report's measurements.
pub fn sphere_measurements(report: &mut Report, q: &SphereQuality) {
    super::harmonic::distortion_measurements(
        report,
        "chordal map, ",
        [q.max_angle_distortion, q.mean_angle_distortion],
        [q.area_weighted_beltrami, q.p95_beltrami, q.max_beltrami, q.mesh_size],
    );
    report.measure("harmonic_energy", q.harmonic_energy, "cotangent Dirichlet energy (4 pi for a smooth conformal map)");
    report.measure("image_area", q.image_area, "area of the chordal image triangles (< 4 pi)");
    report.measure("tangential_residual", q.tangential_residual, "max |tangential Laplacian| / local weight scale");
    report.measure("mass_center", q.mass_center, "|sum A_i phi_i| / sum A_i (library mass matrix)");
}

/// The default puncture face: largest area, lowest id among ties.
fn default_puncture(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Result<FaceId, MapError> {
    let a = face_areas(mesh, lengths)?;
    let mut best = 0usize;
    for (f, &x) in a.iter().enumerate() {
        if x > a[best] {
            best = f;
        }
    }
    Ok(FaceId::from_idx(best))
}

/// An isometric counter-clockwise layout of face `f`: corners `[P0, P1, P2]`.
fn layout_face(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, f: FaceId) -> [[f64; 2]; 3] {
    let l = lengths.face_lengths(mesh, f);
    let th = crate::metric::angles::triangle_angles(l);
    [[0.0, 0.0], [l[2], 0.0], [l[1] * th[0].cos(), l[1] * th[0].sin()]]
}

/// Make the majority of faces outward: reflect (`y ↦ −y`) all points otherwise.
fn orient_outward(tris: &[[u32; 3]], pts: &mut [[f64; 3]]) {
    let (flipped, _) = exact_sphere_orientation(tris, pts);
    if 2 * flipped.len() > tris.len() {
        for p in pts.iter_mut() {
            p[1] = -p[1];
        }
    }
}

/// Centre and scale planar points before projection: subtract the area-weighted mean and
/// divide by the median distance, so the projection is well spread.
fn planar_prenormalize(z: &mut [[f64; 2]], mass: &[f64]) {
    let total: f64 = mass.iter().sum();
    let mut c = [0.0; 2];
    for (p, &m) in z.iter().zip(mass) {
        c[0] += m * p[0] / total;
        c[1] += m * p[1] / total;
    }
    let mut r: Vec<f64> = z.iter().map(|p| (p[0] - c[0]).hypot(p[1] - c[1])).filter(|x| x.is_finite()).collect();
    r.sort_by(|a, b| a.total_cmp(b));
    let s = r.get(r.len() / 2).copied().filter(|&s| s > 0.0 && s.is_finite()).unwrap_or(1.0);
    for p in z.iter_mut() {
        *p = [(p[0] - c[0]) / s, (p[1] - c[1]) / s];
    }
}

/// Step 1–2: the pole map of `S \ {centroid of f}` for the Laplacian `lap`, projected to the
/// sphere (outward, not yet normalised).
fn pole_map(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, lap: &WeightedLaplacian, f: FaceId, mass: &[f64]) -> Result<Vec<[f64; 3]>, MapError> {
    let n = mesh.n_vertices();
    let p = layout_face(mesh, lengths, f);
    let area2 = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
    if area2.is_nan() || area2 <= 0.0 {
        return Err(MapError::InvalidParameter(format!("puncture face {f} has zero area")));
    }
    let fv = mesh.face_vertices(f);
    let mut re = vec![0.0; n];
    let mut im = vec![0.0; n];
    for k in 0..3 {
        // grad phi_k = J(P_{k+2} - P_{k+1}) / (2A), J(x, y) = (-y, x)
        let e = [p[(k + 2) % 3][0] - p[(k + 1) % 3][0], p[(k + 2) % 3][1] - p[(k + 1) % 3][1]];
        let g = [-e[1] / area2, e[0] / area2];
        re[fv[k].idx()] += 2.0 * PI * g[0];
        im[fv[k].idx()] -= 2.0 * PI * g[1];
    }
    // pin one vertex off the face (the constants are the kernel; the data sum to zero)
    let pin = (0..n).find(|&v| !fv.iter().any(|u| u.idx() == v)).unwrap_or(0);
    let solver = DirichletSolver::new(&lap.matrix, &[pin])?;
    let sols = solver.solve_many(&[vec![0.0], vec![0.0]], Some(&[re, im]))?;
    let mut z: Vec<[f64; 2]> = sols[0].x.iter().zip(&sols[1].x).map(|(&u, &v)| [u, v]).collect();
    planar_prenormalize(&mut z, mass);
    let mut pts: Vec<[f64; 3]> = z.iter().map(|&q| inverse_stereographic(q)).collect();
    orient_outward(mesh.triangles(), &mut pts);
    Ok(pts)
}

enum Factor {
    Chol(SparseCholesky),
    Lu(SparseLu),
}

/// `τ L + diag(mass)` on the pattern of `l` (whose diagonal is stored).
fn shifted(l: &SparseColMat<usize, f64>, tau: f64, mass: &[f64]) -> SparseColMat<usize, f64> {
    let mut k = l.clone();
    let n = k.ncols();
    let (sym, val) = k.parts_mut();
    let cp = sym.col_ptr();
    let ri = sym.row_idx();
    for j in 0..n {
        for p in cp[j]..cp[j + 1] {
            val[p] *= tau;
            if ri[p] == j {
                val[p] += mass[j];
            }
        }
    }
    k
}

/// Rotate `pts` by the proper rotation that best aligns them with `reference` in the
/// `weights`-weighted least-squares sense (Kabsch).
pub fn align_rotation(pts: &mut [[f64; 3]], reference: &[[f64; 3]], weights: &[f64]) {
    let mut h = nalgebra::Matrix3::<f64>::zeros();
    for ((q, p), &w) in pts.iter().zip(reference).zip(weights) {
        for i in 0..3 {
            for j in 0..3 {
                h[(i, j)] += w * p[i] * q[j];
            }
        }
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return;
    };
    let d = (u * vt).determinant().signum();
    let r = u * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, d)) * vt;
    if !r.iter().all(|x| x.is_finite()) {
        return;
    }
    for q in pts.iter_mut() {
        let v = r * nalgebra::Vector3::new(q[0], q[1], q[2]);
        *q = normalize([v[0], v[1], v[2]]);
    }
}

/// Step 4: the implicit tangential-Laplacian flow from `pts` (see the module documentation).
/// Returns `(steps, converged, last step size)`.
fn tangential_flow(
    lap: &WeightedLaplacian,
    mass: &[f64],
    area: f64,
    pts: &mut [[f64; 3]],
    opts: &SphereOptions,
    residuals: &mut Vec<f64>,
) -> Result<(usize, bool, f64), MapError> {
    if opts.max_flow_steps == 0 {
        return Ok((0, true, 0.0));
    }
    if !(opts.time_step > 0.0 && opts.time_step.is_finite()) {
        return Err(MapError::InvalidParameter(format!("time_step must be positive, got {}", opts.time_step)));
    }
    let n = pts.len();
    let tau = opts.time_step * area / (4.0 * PI);
    let k = shifted(&lap.matrix, tau, mass);
    let factor = if lap.symmetric { Factor::Chol(SparseCholesky::new(&k)?) } else { Factor::Lu(SparseLu::new(&k)?) };
    let l = &lap.matrix;
    let (cp, ri, val) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    let mut last = f64::INFINITY;
    for step in 1..=opts.max_flow_steps {
        // L phi (L stored by columns: (L x)_r = sum_c L_rc x_c)
        let mut lp = vec![[0.0f64; 3]; n];
        for c in 0..n {
            for q in cp[c]..cp[c + 1] {
                let r = ri[q];
                for i in 0..3 {
                    lp[r][i] += val[q] * pts[c][i];
                }
            }
        }
        let mut rhs = vec![vec![0.0; n]; 3];
        for v in 0..n {
            let lam = dot(lp[v], pts[v]);
            for i in 0..3 {
                rhs[i][v] = mass[v] * pts[v][i] + tau * lam * pts[v][i];
            }
        }
        let sols = match &factor {
            Factor::Chol(c) => c.solve_many(&rhs)?,
            Factor::Lu(f) => f.solve_many(&rhs)?,
        };
        let mut moved = 0.0f64;
        let mut next: Vec<[f64; 3]> =
            (0..n).map(|v| normalize([sols[0].x[v], sols[1].x[v], sols[2].x[v]])).collect();
        mobius_center(&mut next, mass, opts.mobius_tolerance, opts.mobius_max_iterations);
        // rotations are symmetries of the energy and of the normalisation: remove the drift
        // along them, so that the motion measures the approach to the harmonic map
        align_rotation(&mut next, pts, mass);
        for (p, q) in pts.iter_mut().zip(&next) {
            moved = moved.max(norm(sub(*p, *q)));
            *p = *q;
        }
        residuals.push(moved);
        log::info!("spherical heat flow ({} vertices): step {step}, max motion {moved:.2e}", pts.len());
        last = moved;
        if moved <= opts.flow_tolerance {
            return Ok((step, true, moved));
        }
    }
    Ok((opts.max_flow_steps, false, last))
}

/// Local untangling with positive weights: while some face is inverted (exact), move the
/// vertices of the inverted faces and their `r`-ring (r grows every 5 rounds) to the
/// normalised mean-value-weighted average of their neighbours (Gauss–Seidel sweeps, in
/// vertex order), re-centre (Möbius), and check again. A positive combination lies inside
/// the spherical hull of the neighbours, which unfolds a fold confined to a few faces.
/// Returns `(rounds, vertices moved, faces still inverted or degenerate)`.
fn untangle(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    pts: &mut [[f64; 3]],
    mass: &[f64],
    opts: &SphereOptions,
    max_rounds: usize,
) -> Result<(usize, usize, usize), MapError> {
    let w = mean_value_weights(mesh, lengths)?;
    let n = mesh.n_vertices();
    let mut moved = vec![false; n];
    for round in 0..max_rounds {
        let (bad, zero) = exact_sphere_orientation(mesh.triangles(), pts);
        if bad.is_empty() && zero.is_empty() {
            return Ok((round, moved.iter().filter(|&&m| m).count(), 0));
        }
        let mut in_region = vec![false; n];
        for f in bad.iter().chain(&zero) {
            for v in mesh.face_vertices(*f) {
                in_region[v.idx()] = true;
            }
        }
        for _ in 0..(1 + round / 5) {
            let cur: Vec<usize> = (0..n).filter(|&v| in_region[v]).collect();
            for v in cur {
                for h in mesh.outgoing(VertexId::from_idx(v)) {
                    in_region[mesh.head(h).idx()] = true;
                }
            }
        }
        let region: Vec<usize> = (0..n).filter(|&v| in_region[v]).collect();
        for _sweep in 0..10 {
            for &v in &region {
                let mut s = [0.0f64; 3];
                for h in mesh.outgoing(VertexId::from_idx(v)) {
                    let q = pts[mesh.head(h).idx()];
                    let wh = w[h.idx()];
                    for i in 0..3 {
                        s[i] += wh * q[i];
                    }
                }
                pts[v] = normalize(s);
                moved[v] = true;
            }
        }
        mobius_center(pts, mass, opts.mobius_tolerance, opts.mobius_max_iterations);
    }
    let (bad, zero) = exact_sphere_orientation(mesh.triangles(), pts);
    Ok((max_rounds, moved.iter().filter(|&&m| m).count(), bad.len() + zero.len()))
}

/// The safe construction: puncture `f`, map `S \ f` onto a triangle with mean-value weights
/// (positive: an embedding by Floater's theorem), project, normalise.
fn puncture_mean_value(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, f: FaceId) -> Result<Vec<[f64; 3]>, MapError> {
    let n = mesh.n_vertices();
    let lap = laplacian(mesh, lengths, WeightKind::MeanValue)?;
    let p = layout_face(mesh, lengths, f);
    let fv = mesh.face_vertices(f);
    // S \ f has boundary loop (v0, v2, v1): reflect the layout so that loop is counter-clockwise
    let cx = (p[0][0] + p[1][0] + p[2][0]) / 3.0;
    let cy = (p[0][1] + p[1][1] + p[2][1]) / 3.0;
    let r = p.iter().map(|q| (q[0] - cx).hypot(q[1] - cy)).fold(0.0, f64::max);
    let fixed: Vec<usize> = fv.iter().map(|v| v.idx()).collect();
    let xs: Vec<f64> = p.iter().map(|q| (q[0] - cx) / r).collect();
    let ys: Vec<f64> = p.iter().map(|q| -(q[1] - cy) / r).collect();
    let solver = DirichletSolver::new(&lap.matrix, &fixed)?;
    let sols = solver.solve_many(&[xs, ys], None)?;
    let z: Vec<[f64; 2]> = (0..n).map(|v| [sols[0].x[v], sols[1].x[v]]).collect();
    let mut pts: Vec<[f64; 3]> = z.iter().map(|&q| inverse_stereographic(q)).collect();
    orient_outward(mesh.triangles(), &mut pts);
    Ok(pts)
}

/// The area-weighted Gauss map `v ↦ n_v/|n_v|` (normals summed over incident faces, weighted
/// by area), the initial map of §3.3's heat flow. Needs an embedding (`positions`).
pub fn gauss_map(mesh: &HalfEdgeMesh, positions: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, MapError> {
    if positions.len() != mesh.n_vertices() {
        return Err(MapError::InvalidParameter(format!(
            "{} positions for {} vertices",
            positions.len(),
            mesh.n_vertices()
        )));
    }
    let mut n = vec![[0.0f64; 3]; mesh.n_vertices()];
    for t in mesh.triangles() {
        let (a, b, c) = (positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]);
        let u = sub(b, a);
        let v = sub(c, a);
        let x = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        for &i in t {
            for k in 0..3 {
                n[i as usize][k] += x[k];
            }
        }
    }
    Ok(n.into_iter().map(normalize).collect())
}

/// §3.3 literally: the tangential-Laplacian heat flow from a given initial map (e.g.
/// [`gauss_map`]) with the mass centre kept at the origin, using the weights of `opts` and
/// its flow parameters. Returns the map and a report (residuals: the largest point motion
/// of each step; checks as in [`sphere_quality`]; measurement `flow_last_motion`). Gated by
/// [`SphereOptions::policy`].
pub fn spherical_heat_flow(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    initial: &[[f64; 3]],
    opts: &SphereOptions,
) -> Result<(SphereMap, Report), MapError> {
    check_sphere(mesh)?;
    lengths.check_mesh(mesh)?;
    if initial.len() != mesh.n_vertices() || initial.iter().any(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(MapError::InvalidParameter("initial map: one finite point per vertex required".into()));
    }
    let mass = mass_lumped(mesh, lengths)?;
    let area: f64 = mass.iter().sum();
    let lap = laplacian(mesh, lengths, opts.weights)?;
    let mut pts: Vec<[f64; 3]> = initial.iter().map(|&p| normalize(p)).collect();
    mobius_center(&mut pts, &mass, opts.mobius_tolerance, opts.mobius_max_iterations);
    let mut report = Report::new("spherical_heat_flow");
    let (steps, converged, last) = tangential_flow(&lap, &mass, area, &mut pts, opts, &mut report.residuals)?;
    let (quality, checks) = sphere_quality(mesh, lengths, &pts)?;
    report.iterations = steps;
    report.measure("flow_last_motion", last, format!("{steps} implicit tangential-Laplacian steps; converged: {converged}"));
    if !converged {
        report.note(format!("the flow stopped at its cap of {} steps (last motion {last:.3e})", opts.max_flow_steps));
    }
    for c in checks {
        report.push_check(c);
    }
    sphere_measurements(&mut report, &quality);
    let attempt = SphereAttempt {
        method: "heat_flow".into(),
        weights: opts.weights,
        flow_steps: steps,
        flipped_faces: quality.flipped_faces,
        zero_area_faces: quality.zero_area_faces,
        max_beltrami: quality.max_beltrami,
        harmonic_energy: quality.harmonic_energy,
    };
    let map = SphereMap {
        points: pts,
        method: "heat_flow".into(),
        weights: opts.weights,
        fell_back: false,
        puncture: FaceId(0),
        flow_steps: steps,
        converged,
        attempts: vec![attempt],
        quality,
    };
    let policy = if opts.allow_flips { CheckPolicy::Lenient } else { opts.policy };
    report.lenient = policy == CheckPolicy::Lenient;
    let map = report.gate(map, policy).map_err(MapError::CheckFailed)?;
    Ok((map, report))
}

/// The spherical conformal map of a closed genus-0 surface (§3.3): the harmonic map to the
/// unit sphere with `∫_S φ ds = 0`, by the pole map, inverse stereographic projection,
/// Möbius normalisation and the implicit tangential-Laplacian flow (module documentation).
///
/// Flips are decided exactly (`orient3d` with the origin); a map with flips is replaced by the
/// intrinsic-Delaunay attempt and then the mean-value puncture map (if
/// [`SphereOptions::fallback`]), and never returned as a success unless
/// [`SphereOptions::allow_flips`].
///
/// Report: residuals = largest point motion per flow step; checks (from `verify`, see
/// [`sphere_quality`]) `sphere_flips`, `on_unit_sphere`, `mass_center`, `beltrami_max_abs_mu`
/// (fold test of the chordal map), `beltrami_mean_abs_mu` (conformality, ≤ 4h);
/// measurements `flow_last_motion`, angle distortion, `|μ|`, energy, image area. A failed
/// check is [`MapError::CheckFailed`] carrying the [`SphereMap`] unless the policy is lenient.
pub fn spherical_conformal_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    opts: &SphereOptions,
) -> Result<(SphereMap, Report), MapError> {
    check_sphere(mesh)?;
    lengths.check_mesh(mesh)?;
    let f = match opts.puncture {
        Some(f) if f.idx() < mesh.n_faces() => f,
        Some(f) => return Err(MapError::InvalidParameter(format!("puncture face {f} does not exist"))),
        None => default_puncture(mesh, lengths)?,
    };
    let mass = mass_lumped(mesh, lengths)?;
    let area: f64 = mass.iter().sum();
    let mut report = Report::new("spherical_conformal_map");
    let mut kinds = vec![opts.weights];
    if opts.fallback && opts.weights != WeightKind::IntrinsicDelaunay {
        kinds.push(WeightKind::IntrinsicDelaunay);
    }
    let mut attempts = Vec::new();
    struct Best {
        points: Vec<[f64; 3]>,
        quality: SphereQuality,
        checks: Vec<Check>,
        method: String,
        kind: WeightKind,
        steps: usize,
        converged: bool,
        last: f64,
    }
    let mut best: Option<Best> = None;
    let mut run_mv = opts.fallback;
    for &kind in &kinds {
        let lap = laplacian(mesh, lengths, kind)?;
        let mut pts = pole_map(mesh, lengths, &lap, f, &mass)?;
        mobius_center(&mut pts, &mass, opts.mobius_tolerance, opts.mobius_max_iterations);
        let mut res = Vec::new();
        let (steps, converged, last) = tangential_flow(&lap, &mass, area, &mut pts, opts, &mut res)?;
        let (mut q, mut checks) = sphere_quality(mesh, lengths, &pts)?;
        let mut method = "pole_flow".to_string();
        if (q.flipped_faces > 0 || q.zero_area_faces > 0) && opts.fallback {
            attempts.push(SphereAttempt {
                method: method.clone(),
                weights: kind,
                flow_steps: steps,
                flipped_faces: q.flipped_faces,
                zero_area_faces: q.zero_area_faces,
                max_beltrami: q.max_beltrami,
                harmonic_energy: q.harmonic_energy,
            });
            let (e0, m0, f0) = (q.harmonic_energy, q.max_beltrami, q.flipped_faces + q.zero_area_faces);
            let first = q.first_flipped.map(|f| f.0);
            let (rounds, n_moved, left) = untangle(mesh, lengths, &mut pts, &mass, opts, 30)?;
            (q, checks) = sphere_quality(mesh, lengths, &pts)?;
            method = "pole_flow_untangled".into();
            report.note(format!(
                "{kind} harmonic map had {f0} inverted/degenerate faces (first {first:?}); local untangling with \
                 mean-value weights moved {n_moved} vertices in {rounds} rounds, {left} left; harmonic energy \
                 {e0:.6} -> {:.6}, max |mu| {m0:.4} -> {:.4}",
                q.harmonic_energy, q.max_beltrami
            ));
        }
        attempts.push(SphereAttempt {
            method: method.clone(),
            weights: kind,
            flow_steps: steps,
            flipped_faces: q.flipped_faces,
            zero_area_faces: q.zero_area_faces,
            max_beltrami: q.max_beltrami,
            harmonic_energy: q.harmonic_energy,
        });
        let ok = q.flipped_faces == 0 && q.zero_area_faces == 0;
        if !ok {
            report.note(format!(
                "pole map + flow with {kind} weights ({} negative) has {} inverted and {} degenerate faces (first {:?})",
                lap.negative_weights,
                q.flipped_faces,
                q.zero_area_faces,
                q.first_flipped.map(|f| f.0)
            ));
        }
        report.residuals = res;
        best = Some(Best { points: pts, quality: q, checks, method, kind, steps, converged, last });
        if ok {
            run_mv = false;
            break;
        }
    }
    if run_mv {
        let mut pts = puncture_mean_value(mesh, lengths, f)?;
        mobius_center(&mut pts, &mass, opts.mobius_tolerance, opts.mobius_max_iterations);
        let (q, checks) = sphere_quality(mesh, lengths, &pts)?;
        attempts.push(SphereAttempt {
            method: "puncture_mean_value".into(),
            weights: WeightKind::MeanValue,
            flow_steps: 0,
            flipped_faces: q.flipped_faces,
            zero_area_faces: q.zero_area_faces,
            max_beltrami: q.max_beltrami,
            harmonic_energy: q.harmonic_energy,
        });
        let ok = q.flipped_faces == 0 && q.zero_area_faces == 0;
        report.note(format!(
            "fell back to the mean-value puncture map (face {f} at the north pole, no flow): {} inverted faces; \
             harmonic energy {:.6}, max |mu| {:.4}",
            q.flipped_faces, q.harmonic_energy, q.max_beltrami
        ));
        if ok || opts.allow_flips {
            report.residuals.clear();
            best = Some(Best {
                points: pts,
                quality: q,
                checks,
                method: "puncture_mean_value".into(),
                kind: WeightKind::MeanValue,
                steps: 0,
                converged: true,
                last: 0.0,
            });
        }
    }
    let Some(Best { points, quality, checks, method, kind, steps, converged, last }) = best else {
        return Err(MapError::InvalidParameter("no attempt was made".into()));
    };
    report.iterations = steps;
    report.measure(
        "flow_last_motion",
        if converged { 0.0 } else { last },
        format!("{method}: {steps} implicit tangential-Laplacian steps (time step {} x area/4pi); converged: {converged}", opts.time_step),
    );
    if !converged {
        report.note(format!("the flow stopped at its cap of {} steps (last motion {last:.3e})", opts.max_flow_steps));
    }
    for c in checks {
        report.push_check(c);
    }
    sphere_measurements(&mut report, &quality);
    let ok = quality.flipped_faces == 0 && quality.zero_area_faces == 0;
    let fell_back = kind != opts.weights || method != "pole_flow";
    if fell_back && ok {
        report.note(format!("returned map: {method} with {kind} weights"));
    }
    let map = SphereMap { points, method, weights: kind, fell_back, puncture: f, flow_steps: steps, converged, attempts, quality };
    let policy = if opts.allow_flips { CheckPolicy::Lenient } else { opts.policy };
    report.lenient = policy == CheckPolicy::Lenient;
    let map = report.gate(map, policy).map_err(MapError::CheckFailed)?;
    Ok((map, report))
}

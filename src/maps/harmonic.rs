//! Discrete harmonic maps of topological disks onto the unit disk (Eq. 4.8), and harmonic
//! functions with arbitrary Dirichlet data.
//!
//! A map `f: V → ℝ²` is discrete harmonic when, at every interior vertex,
//! `Σ_j w_ij (f(v_j) − f(v_i)) = 0` (Eq. 4.8; equivalently `f(v_i)` is the `w`-weighted mass
//! centre of its neighbours, Eq. 4.9). With the boundary loop sent to the unit circle by arc
//! length and cotangent weights, `f` minimises the Dirichlet energy
//! `E(f) = ½ Σ_ij w_ij |f_i − f_j|²` (the discrete harmonic = discrete conformal map of a
//! disk up to the boundary parametrization). The library's sign is used throughout: the
//! system solved is `L_FF f_F = −L_FB f_B` with `L_ij = −w_ij`, `L_ii = Σ_j w_ij`
//! ([`crate::dec::laplace`]).
//!
//! Cotangent weights go negative on obtuse meshes and the map can then fold. Every
//! candidate map is checked **exactly** (the sign of `orient2d` of each image triangle) and
//! a folded one is never returned as a success: the default [`DiskMapOptions`] fall back to
//! the intrinsic-Delaunay Laplacian, then mean-value weights (an embedding by Floater's
//! theorem, the circle being convex), then Tutte weights, and the report says which was
//! used, with the conformal distortion (max/mean Beltrami `|μ|`) before and after.
use super::weights::{laplacian, WeightKind};
use super::MapError;
use crate::dec::laplace::cotan_weights;
use crate::linalg::{DirichletSolver, Solved};
use crate::metric::lengths::face_lengths_of;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::{FaceId, HalfEdgeMesh, VertexId};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use crate::exact::{orient2d_checked, Sign};

/// How the boundary vertices are spaced on the unit circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundarySpacing {
    /// Angle proportional to the arc length along the boundary (libigl's
    /// `map_vertices_to_circle`): `θ_k = 2π s_k / L`.
    ArcLength,
    /// Equal angles `2πk/n`.
    Uniform,
}

/// Parameters of [`disk_harmonic_map`].
#[derive(Debug, Clone, PartialEq)]
pub struct DiskMapOptions {
    /// Weights of the first attempt (default: cotangent, the discrete conformal map).
    pub weights: WeightKind,
    /// Weights tried in order when an attempt folds (a face of negative or zero exact
    /// orientation). Default `[IntrinsicDelaunay, MeanValue, Tutte]`; empty: no fallback.
    pub fallback: Vec<WeightKind>,
    /// Boundary spacing on the circle (default: arc length).
    pub spacing: BoundarySpacing,
    /// The boundary vertex sent to `(1, 0)`; the loop then runs counter-clockwise (surface on
    /// the left). Default: the first vertex of the mesh's boundary loop.
    pub start: Option<VertexId>,
    /// Kept for compatibility: `true` is the same as `policy: CheckPolicy::Lenient` (the
    /// last, folded attempt comes back as `Ok` with its failing `flips` check). With the
    /// default `false` a map that still folds after every fallback is a
    /// [`MapError::CheckFailed`] carrying the map and the report.
    pub allow_flips: bool,
    /// The verdict policy ([`crate::report`]): `Gate` (default) turns any failed check into
    /// [`MapError::CheckFailed`] (the [`DiskMap`] inside, `failure.result::<DiskMap>()`),
    /// `Lenient` returns `Ok` and marks the report `lenient`.
    pub policy: CheckPolicy,
}

impl Default for DiskMapOptions {
    fn default() -> Self {
        DiskMapOptions {
            weights: WeightKind::Cotangent,
            fallback: vec![WeightKind::IntrinsicDelaunay, WeightKind::MeanValue, WeightKind::Tutte],
            spacing: BoundarySpacing::ArcLength,
            start: None,
            allow_flips: false,
            policy: CheckPolicy::Gate,
        }
    }
}

/// Quality of a planar map `uv` of a triangulated surface, from exact orientation tests and
/// the `verify` crate's Beltrami and angle checkers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanarQuality {
    /// Faces whose image is clockwise (exact `orient2d` sign negative).
    pub flipped_faces: usize,
    /// Faces whose image has exactly zero area.
    pub zero_area_faces: usize,
    /// The first flipped face, if any.
    pub first_flipped: Option<FaceId>,
    /// `max |μ|` of the Beltrami coefficient over faces (0: conformal; ≥ 1: folded/degenerate).
    pub max_beltrami: f64,
    /// Mean `|μ|` over faces.
    pub mean_beltrami: f64,
    /// Source-area-weighted mean `|μ|`.
    pub area_weighted_beltrami: f64,
    /// Source-area-weighted 95th percentile of `|μ|`.
    #[serde(default)]
    pub p95_beltrami: f64,
    /// Dimensionless mesh size `h = mean side / √area` of the source (halves under midpoint
    /// refinement); the conformality checks bound the area-weighted mean `|μ|` by `C·h`.
    #[serde(default)]
    pub mesh_size: f64,
    /// `max |ln(θ'/θ)|` over corners (angle distortion; 0 = angles preserved).
    pub max_angle_distortion: f64,
    /// Mean `|ln(θ'/θ)|` over corners.
    pub mean_angle_distortion: f64,
    /// Dirichlet energy `½ Σ_e w_e |f_a − f_b|²` with the source's cotangent weights
    /// (`= ½∫|∇f|²`, exact for the piecewise-linear map; ≥ image area, equal iff conformal).
    pub harmonic_energy: f64,
    /// Signed image area `Σ_f area(f(face))`.
    pub image_area: f64,
}

/// One attempt of [`disk_harmonic_map`] (one choice of weights).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// The weights.
    pub weights: WeightKind,
    /// Flipped faces (exact).
    pub flipped_faces: usize,
    /// Zero-area faces (exact).
    pub zero_area_faces: usize,
    /// `max |μ|`.
    pub max_beltrami: f64,
    /// Mean `|μ|`.
    pub mean_beltrami: f64,
    /// Negative weights in the Laplacian.
    pub negative_weights: usize,
    /// Largest relative residual of the linear solves.
    pub residual: f64,
}

/// A harmonic map of a disk onto the unit disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiskMap {
    /// One point per vertex (by `VertexId`).
    pub uv: Vec<[f64; 2]>,
    /// The boundary loop in order, starting at the vertex sent to `(1, 0)`, counter-clockwise.
    pub boundary: Vec<VertexId>,
    /// The weights of the returned map.
    pub weights: WeightKind,
    /// True when the first choice of weights folded and a fallback was used.
    pub fell_back: bool,
    /// Every attempt, in order (the last one is the returned map).
    pub attempts: Vec<Attempt>,
    /// Quality of the returned map.
    pub quality: PlanarQuality,
}

/// Error unless `mesh` is a topological disk: connected, one boundary loop, χ = 1.
pub fn check_disk(mesh: &HalfEdgeMesh) -> Result<(), MapError> {
    let (c, b, chi) = (mesh.n_components(), mesh.boundary_loops().len(), mesh.euler_characteristic());
    if c == 1 && b == 1 && chi == 1 {
        return Ok(());
    }
    Err(MapError::WrongTopology {
        expected: "a topological disk (connected, genus 0, one boundary loop)".into(),
        found: describe_topology(mesh),
    })
}

/// `"genus g, b boundary loops"` (or the component count when not connected).
pub fn describe_topology(mesh: &HalfEdgeMesh) -> String {
    let b = mesh.boundary_loops().len();
    match mesh.genus() {
        Some(g) => format!("genus {g}, {b} boundary loop{}", if b == 1 { "" } else { "s" }),
        None => format!(
            "{} components, {b} boundary loops, Euler characteristic {}",
            mesh.n_components(),
            mesh.euler_characteristic()
        ),
    }
}

/// Exact orientation classes of the image triangles: `(flipped, zero_area)` face lists.
/// The sign of each triangle is decided exactly ([`crate::exact::orient2d`]), never with a
/// tolerance; non-finite coordinates count as zero-area.
pub fn exact_orientation(triangles: &[[u32; 3]], uv: &[[f64; 2]]) -> (Vec<FaceId>, Vec<FaceId>) {
    let (mut flipped, mut zero) = (Vec::new(), Vec::new());
    for (f, t) in triangles.iter().enumerate() {
        let p = |k: usize| uv.get(t[k] as usize).copied().unwrap_or([f64::NAN; 2]);
        match orient2d_checked(p(0), p(1), p(2)) {
            Some(Sign::Positive) => {}
            Some(Sign::Negative) => flipped.push(FaceId::from_idx(f)),
            Some(Sign::Zero) | None => zero.push(FaceId::from_idx(f)),
        }
    }
    (flipped, zero)
}

/// Per-face lengths `[l0, l1, l2]` (`l[k]` opposite corner `k`) of a metric.
pub fn face_lengths(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Vec<[f64; 3]> {
    (0..mesh.n_faces()).map(|f| face_lengths_of(mesh, lengths.as_slice(), f)).collect()
}

/// Why `beltrami_max_abs_mu` (the fold test) has the tolerance `1 − 1e-12`.
pub const FOLD_TEST_REASON: &str = "fold test: |mu| < 1 exactly when the affine map of a face preserves orientation and \
     is non-degenerate; 1e-12 below 1 so that a face collapsed to rounding does not pass";

/// Why `flips` has tolerance 0.
pub const FLIPS_REASON: &str = "a map that is an embedding has no face of negative or zero exact orientation (exact \
     orient2d, no rounding); any such face is a fold";

/// Why `solve_residual` has tolerance 1e-8.
pub const SOLVE_RESIDUAL_REASON: &str = "the sparse direct solves leave relative residuals of 1e-15..1e-12 on the meshes \
     tested (condition ~ 1/h^2); 1e-8 flags a solve that lost more than half the digits";

/// Measure a planar map: exact flips, Beltrami coefficient and angle distortion (computed by
/// the independent `verify` crate on the source metric), cotangent Dirichlet energy and image
/// area. Returns the numbers and the checks `flips` (tolerance 0) and the fold test
/// `beltrami_max_abs_mu` (below 1, i.e. orientation-preserving and non-degenerate); angle
/// distortion, energy and area are measurements ([`planar_measurements`]).
pub fn planar_quality(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    uv: &[[f64; 2]],
) -> Result<(PlanarQuality, Vec<Check>), MapError> {
    let (q, checks, _) = planar_quality_full(mesh, lengths, uv)?;
    Ok((q, checks))
}

/// The informational numbers of a planar map, for a report's measurements.
pub fn planar_measurements(report: &mut Report, q: &PlanarQuality) {
    report.measure("beltrami_mean_abs_mu", q.mean_beltrami, "mean |mu| over faces (unweighted)");
    distortion_measurements(
        report,
        "",
        [q.max_angle_distortion, q.mean_angle_distortion],
        [q.area_weighted_beltrami, q.p95_beltrami, q.max_beltrami, q.mesh_size],
    );
    report.measure("harmonic_energy", q.harmonic_energy, "cotangent Dirichlet energy 1/2 sum w_e |f_a - f_b|^2");
    report.measure("image_area", q.image_area, "signed area of the image");
}

/// The distortion measurements shared by the planar and the sphere maps: angle distortion
/// `[max, mean]` and the |μ| statistics `[area-weighted mean, p95, max, h]`; `what` prefixes the
/// details (e.g. `"chordal map, "`).
pub(crate) fn distortion_measurements(report: &mut Report, what: &str, angle: [f64; 2], mu: [f64; 4]) {
    let [aw, p95, max, h] = mu;
    report.measure("angle_distortion_max", angle[0], format!("{what}max |ln(mapped/source corner angle)| (0: angles kept)"));
    report.measure("angle_distortion_mean", angle[1], format!("{what}mean |ln(mapped/source corner angle)|"));
    report.measure("beltrami_area_weighted_abs_mu", aw, format!("{what}source-area-weighted mean |mu|"));
    report.measure("beltrami_p95_abs_mu", p95, format!("{what}source-area-weighted 95th percentile of |mu|"));
    report.measure("beltrami_max_abs_mu", max, format!("{what}max |mu| over faces"));
    report.measure("mesh_size", h, "h = mean side length / sqrt(source area)");
    if h > 0.0 {
        report.measure("beltrami_mean_over_h", aw / h, "area-weighted mean |mu| / h");
    }
}

/// Directed weights `(i, j, w_ij)` of a Laplacian matrix (`w_ij = −L_ij`, `i ≠ j`), for the
/// `verify` residual checks.
pub(crate) fn weight_triplets(lap: &faer::sparse::SparseColMat<usize, f64>) -> Vec<(u32, u32, f64)> {
    let (rows, vals) = (lap.row_idx(), lap.val());
    let mut out = Vec::with_capacity(vals.len());
    for j in 0..lap.ncols() {
        let r = lap.col_range(j);
        for (&i, &v) in rows[r.clone()].iter().zip(&vals[r]) {
            if i != j && v != 0.0 {
                out.push((i as u32, j as u32, -v));
            }
        }
    }
    out
}

/// `solve_residual` of a harmonic map: the `verify` residual of Eq. 4.8 at the free vertices.
pub(crate) fn residual_check(lap: &faer::sparse::SparseColMat<usize, f64>, values: &[Vec<f64>], fixed: &[bool], what: &str) -> Check {
    let mut c = verify::maps::dirichlet_residual("solve_residual", &weight_triplets(lap), values, fixed, 1e-8)
        .because(SOLVE_RESIDUAL_REASON);
    c.detail = format!("{what}: {}", c.detail);
    c
}

/// The cotangent Dirichlet energy `½ Σ_e w_e |f_a − f_b|²` of a planar map (Eq. 4.10), the
/// `harmonic_energy` of [`planar_quality`] (the same sum, bit for bit) without its flip and
/// distortion analysis.
pub fn dirichlet_energy(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, uv: &[[f64; 2]]) -> Result<f64, MapError> {
    if uv.len() != mesh.n_vertices() {
        return Err(MapError::InvalidParameter(format!("{} uv points for {} vertices", uv.len(), mesh.n_vertices())));
    }
    let w = cotan_weights(mesh, lengths)?;
    let mut energy = 0.0;
    for (e, &we) in w.iter().enumerate() {
        let [a, c] = mesh.edge_vertices(crate::EdgeId::from_idx(e));
        let (p, q) = (uv[a.idx()], uv[c.idx()]);
        energy += we * ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2));
    }
    Ok(0.5 * energy)
}

/// [`planar_quality`] and the `verify` Beltrami report it came from.
pub(crate) fn planar_quality_full(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    uv: &[[f64; 2]],
) -> Result<(PlanarQuality, Vec<Check>, verify::cauchy_riemann::BeltramiReport), MapError> {
    if uv.len() != mesh.n_vertices() {
        return Err(MapError::InvalidParameter(format!(
            "{} uv points for {} vertices",
            uv.len(),
            mesh.n_vertices()
        )));
    }
    let tris = mesh.triangles();
    let (flipped, zero) = exact_orientation(tris, uv);
    let fl = face_lengths(mesh, lengths);
    // the Beltrami report and the corner angle ratios from one angle evaluation
    let (b, ratios) = verify::cauchy_riemann::beltrami_lengths_with_ratios(tris, &fl, uv);
    let (mut sum_log, mut n_log) = (0.0f64, 0usize);
    if let Ok(r) = ratios {
        for x in r.iter().flatten().flatten() {
            let v = x.ln().abs();
            if v.is_finite() {
                sum_log += v;
                n_log += 1;
            }
        }
    }
    let energy = dirichlet_energy(mesh, lengths, uv)?;
    let mut area = 0.0;
    for t in tris {
        let (p, q, r) = (uv[t[0] as usize], uv[t[1] as usize], uv[t[2] as usize]);
        area += 0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]));
    }
    let q = PlanarQuality {
        flipped_faces: flipped.len(),
        zero_area_faces: zero.len(),
        first_flipped: flipped.first().copied(),
        max_beltrami: b.max_abs_mu,
        mean_beltrami: b.mean_abs_mu,
        area_weighted_beltrami: b.area_weighted_mean_abs_mu,
        p95_beltrami: b.p95_abs_mu,
        mesh_size: b.mesh_size,
        max_angle_distortion: b.max_abs_log_angle_ratio,
        mean_angle_distortion: if n_log > 0 { sum_log / n_log as f64 } else { 0.0 },
        harmonic_energy: energy,
        image_area: area,
    };
    let checks = vec![
        verify::flips::flip_report(tris, uv, verify::flips::ExpectedOrientation::CounterClockwise).check().because(FLIPS_REASON),
        b.check(1.0 - 1e-12).because(FOLD_TEST_REASON),
    ];
    Ok((q, checks, b))
}

/// The boundary loop of a disk starting at `start` (default: the loop's first vertex),
/// counter-clockwise, and its points on the unit circle.
pub fn circle_boundary(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    start: Option<VertexId>,
    spacing: BoundarySpacing,
) -> Result<(Vec<VertexId>, Vec<[f64; 2]>), MapError> {
    check_disk(mesh)?;
    lengths.check_mesh(mesh)?;
    let hs = &mesh.boundary_loops()[0];
    let n = hs.len();
    let k0 = match start {
        None => 0,
        Some(v) => hs.iter().position(|&h| mesh.tail(h) == v).ok_or_else(|| {
            MapError::InvalidParameter(format!("start vertex {v} is not on the boundary"))
        })?,
    };
    let order: Vec<usize> = (0..n).map(|i| (k0 + i) % n).collect();
    let verts: Vec<VertexId> = order.iter().map(|&k| mesh.tail(hs[k])).collect();
    let el: Vec<f64> = order.iter().map(|&k| lengths.get(mesh.edge(hs[k]))).collect();
    let mut s = Vec::with_capacity(n);
    let mut acc = 0.0;
    for &len in &el {
        s.push(acc);
        acc += match spacing {
            BoundarySpacing::ArcLength => len,
            BoundarySpacing::Uniform => 1.0,
        };
    }
    let total = acc;
    let pts = s
        .iter()
        .map(|&si| {
            let a = 2.0 * PI * si / total;
            [a.cos(), a.sin()]
        })
        .collect();
    Ok((verts, pts))
}

fn check_fixed(mesh: &HalfEdgeMesh, fixed: &[VertexId]) -> Result<(), MapError> {
    let n = mesh.n_vertices();
    let mut seen = vec![false; n];
    for &v in fixed {
        if v.idx() >= n {
            return Err(MapError::InvalidParameter(format!("fixed vertex {v} does not exist ({n} vertices)")));
        }
        if seen[v.idx()] {
            return Err(MapError::InvalidParameter(format!("vertex {v} is fixed twice")));
        }
        seen[v.idx()] = true;
    }
    // every connected component needs a fixed vertex, else the problem is singular
    let mut comp_has = vec![false; mesh.n_components()];
    let mut comp_of = vec![usize::MAX; n];
    for (f, t) in mesh.triangles().iter().enumerate() {
        let c = mesh.face_component(FaceId::from_idx(f));
        for &v in t {
            comp_of[v as usize] = c;
        }
    }
    for &v in fixed {
        if let Some(c) = comp_of.get(v.idx()).copied().filter(|&c| c != usize::MAX) {
            comp_has[c] = true;
        }
    }
    if let Some(c) = comp_has.iter().position(|&h| !h) {
        return Err(MapError::InvalidParameter(format!("connected component {c} has no fixed vertex")));
    }
    Ok(())
}

/// Harmonic functions with Dirichlet data (Eq. 4.8 at every free vertex): for each
/// `values[c]` (one value per vertex of `fixed`, in that order) the function `f` with
/// `f(fixed[k]) = values[c][k]` and `Σ_j w_ij (f_j − f_i) = 0` at every other vertex, for
/// weights `kind`. One factorization serves all right-hand sides. Every connected component
/// must hold a fixed vertex.
///
/// Returns one full per-vertex array per data set, and a report with the solve residuals and
/// the check `solve_residual` (the `verify` residual of Eq. 4.8 at the free vertices). A
/// failed check is [`MapError::CheckFailed`] carrying the functions (`Vec<Vec<f64>>`); see
/// [`harmonic_functions_with`] for a lenient run.
pub fn harmonic_functions(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    kind: WeightKind,
    fixed: &[VertexId],
    values: &[Vec<f64>],
) -> Result<(Vec<Vec<f64>>, Report), MapError> {
    harmonic_functions_with(mesh, lengths, kind, fixed, values, CheckPolicy::Gate)
}

/// [`harmonic_functions`] with an explicit verdict policy.
pub fn harmonic_functions_with(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    kind: WeightKind,
    fixed: &[VertexId],
    values: &[Vec<f64>],
    policy: CheckPolicy,
) -> Result<(Vec<Vec<f64>>, Report), MapError> {
    lengths.check_mesh(mesh)?;
    check_data(mesh, fixed, values)?;
    let lap = laplacian(mesh, lengths, kind)?;
    solve_harmonic(mesh, &lap, fixed, values, policy)
}

/// The fixed set and the data sets of a Dirichlet problem are valid (see [`check_fixed`]).
fn check_data(mesh: &HalfEdgeMesh, fixed: &[VertexId], values: &[Vec<f64>]) -> Result<(), MapError> {
    check_fixed(mesh, fixed)?;
    for (c, v) in values.iter().enumerate() {
        if v.len() != fixed.len() {
            return Err(MapError::InvalidParameter(format!(
                "data set {c} has {} values for {} fixed vertices",
                v.len(),
                fixed.len()
            )));
        }
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(MapError::InvalidParameter(format!("data set {c}: value at vertex {} is {}", fixed[k], v[k])));
        }
    }
    Ok(())
}

/// [`harmonic_functions_with`] for a Laplacian built already ([`laplacian`] of the mesh and
/// its lengths), so that several Dirichlet problems on one mesh share it (the same numbers
/// as [`harmonic_functions_with`] with `lap.kind`).
pub fn harmonic_functions_on(
    mesh: &HalfEdgeMesh,
    lap: &super::weights::WeightedLaplacian,
    fixed: &[VertexId],
    values: &[Vec<f64>],
    policy: CheckPolicy,
) -> Result<(Vec<Vec<f64>>, Report), MapError> {
    if lap.matrix.nrows() != mesh.n_vertices() || lap.matrix.ncols() != mesh.n_vertices() {
        return Err(MapError::InvalidParameter(format!(
            "a {}x{} Laplacian for {} vertices",
            lap.matrix.nrows(),
            lap.matrix.ncols(),
            mesh.n_vertices()
        )));
    }
    check_data(mesh, fixed, values)?;
    solve_harmonic(mesh, lap, fixed, values, policy)
}

/// The solve and the `solve_residual` check of [`harmonic_functions_with`] (inputs valid).
fn solve_harmonic(
    mesh: &HalfEdgeMesh,
    lap: &super::weights::WeightedLaplacian,
    fixed: &[VertexId],
    values: &[Vec<f64>],
    policy: CheckPolicy,
) -> Result<(Vec<Vec<f64>>, Report), MapError> {
    let kind = lap.kind;
    let idx: Vec<usize> = fixed.iter().map(|v| v.idx()).collect();
    let solver = DirichletSolver::new(&lap.matrix, &idx)?;
    let sols = solver.solve_many(values, None)?;
    let mut report = Report::new("harmonic_functions");
    report.note(format!("weights {kind}, {} negative, {} fixed vertices", lap.negative_weights, fixed.len()));
    report.residuals = sols.iter().map(|s| s.residual).collect();
    let out: Vec<Vec<f64>> = sols.into_iter().map(|s| s.x).collect();
    let mut is_fixed = vec![false; mesh.n_vertices()];
    for &i in &idx {
        is_fixed[i] = true;
    }
    report.push_check(residual_check(&lap.matrix, &out, &is_fixed, &format!("{kind} weights")));
    report.lenient = policy == CheckPolicy::Lenient;
    let out = report.gate(out, policy).map_err(MapError::CheckFailed)?;
    Ok((out, report))
}

/// [`harmonic_functions`] for one data set given as `(vertex, value)` pairs.
pub fn harmonic_function(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    kind: WeightKind,
    fixed: &[(VertexId, f64)],
) -> Result<(Vec<f64>, Report), MapError> {
    let (idx, vals): (Vec<VertexId>, Vec<f64>) = fixed.iter().copied().unzip();
    let (mut f, r) = harmonic_functions(mesh, lengths, kind, &idx, &[vals])?;
    Ok((f.pop().unwrap_or_default(), r))
}

/// Solve the two coordinates of a planar map with Dirichlet data `pts` on `fixed` for the
/// weights `kind`; returns the map, the Laplacian and the solver's residual.
pub(crate) fn solve_planar(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    kind: WeightKind,
    fixed: &[VertexId],
    pts: &[[f64; 2]],
) -> Result<(Vec<[f64; 2]>, super::weights::WeightedLaplacian, f64), MapError> {
    let lap = laplacian(mesh, lengths, kind)?;
    let idx: Vec<usize> = fixed.iter().map(|v| v.idx()).collect();
    let solver = DirichletSolver::new(&lap.matrix, &idx)?;
    let xs: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    let sols: Vec<Solved> = solver.solve_many(&[xs, ys], None)?;
    let res = sols.iter().map(|s| s.residual).fold(0.0, f64::max);
    let uv = sols[0].x.iter().zip(&sols[1].x).map(|(&u, &v)| [u, v]).collect();
    Ok((uv, lap, res))
}

/// The constant `C` of the conformality check `beltrami_mean_abs_mu ≤ C·h` of every map
/// whose continuum limit is conformal (rectangle, annulus, cylinder, slit, sphere maps):
/// the area-weighted mean `|μ|` of a piecewise-linear approximation of a conformal map is
/// `O(h)`. Measured `mean |μ| / h`: spot.obj 2.90 (2.90 after one midpoint refinement),
/// woody.obj rectangle 2.44 (2.77), eight.open.off slit 2.12 (2.14), maxplanck sphere 1.78,
/// face.off rectangle 1.70, built-in meshes ≤ 1.7. A smooth 1.3× stretch of a correct map
/// has `|μ| = 0.13` at every resolution and fails once `h < 0.13/C`.
pub const CONFORMALITY_CONSTANT: f64 = 4.0;

/// The reason stated with every `beltrami_mean_abs_mu` check.
pub const CONFORMALITY_REASON: &str = "a piecewise-linear approximation of a conformal map has area-weighted mean |mu| = \
     O(h); measured mean|mu|/h <= 2.9 on the real meshes (spot 2.90, woody rectangle 2.77, eight.open slit 2.14) and \
     constant under midpoint refinement; C = 4 leaves a 1.4x margin, and a 1.3x stretch (|mu| = 0.13) fails for h < 0.033";

/// `beltrami_mean_abs_mu ≤ 4h`, the conformality check of every map with a conformal
/// continuum limit (rectangle, annulus, cylinder, slit, sphere; see
/// [`CONFORMALITY_CONSTANT`]), from `verify`'s Beltrami report. Maps built with weights that
/// are not conformal (mean-value, Tutte fallbacks) are not conformal maps, and the check
/// says so by failing when their distortion exceeds the bound (bunny's rectangle map with
/// the mean-value fallback: mean `|μ|/h` 4.5).
pub fn conformality_check(b: &verify::cauchy_riemann::BeltramiReport) -> Check {
    b.conformality_check(CONFORMALITY_CONSTANT).because(CONFORMALITY_REASON)
}

/// The constant of `beltrami_p95_abs_mu ≤ 12·h` (see [`p95_check`]). Measured p95/h:
/// maxplanck sphere 7.98, spot 7.26 (7.32 refined), woody rectangle 5.73 (6.44), face.off
/// rectangle 5.27, eight.open slit 3.86 (3.96), built-in meshes ≤ 4.2.
pub const P95_CONSTANT: f64 = 12.0;

/// `beltrami_p95_abs_mu ≤ 12·h`: the 95th percentile of `|μ|` (source-area weighted), which a
/// patch of badly mapped faces cannot average away, for the same maps as
/// [`conformality_check`].
pub fn p95_check(b: &verify::cauchy_riemann::BeltramiReport) -> Check {
    b.p95_check(P95_CONSTANT).because(
        "the 95th percentile of |mu| of a PL approximation of a conformal map is O(h) too; measured p95/h <= 8.0 on \
         the real meshes (maxplanck sphere 7.98, spot 7.3, woody rectangle 6.4 refined), constant under refinement; \
         C = 12 leaves a 1.5x margin",
    )
}

/// The harmonic map of a topological disk onto the unit disk (Eq. 4.8): the boundary loop
/// goes to the unit circle (by arc length by default, counter-clockwise from
/// [`DiskMapOptions::start`] at `(1, 0)`), each interior vertex satisfies
/// `Σ_j w_ij (f(v_j) − f(v_i)) = 0`.
///
/// Each attempt is checked exactly for flipped and zero-area faces; a folded attempt is
/// replaced by the next weights of [`DiskMapOptions::fallback`], and the report notes the
/// fallback with `max/mean |μ|` before and after. If every attempt folds, the last one fails
/// its `flips` check and comes back as [`MapError::CheckFailed`] (the [`DiskMap`] inside),
/// unless the policy is lenient (or [`DiskMapOptions::allow_flips`]).
///
/// Report checks (all from `verify`): `solve_residual` (Eq. 4.8 at the interior vertices,
/// ≤ 1e-8 relative), `boundary_on_unit_circle` (1e-12), `flips` (exact, 0),
/// `beltrami_max_abs_mu` (fold test, < 1). The harmonic map with a prescribed (arc-length)
/// boundary is **not** conformal — its continuum limit has `μ ≠ 0` (face.off: area-weighted
/// mean `|μ|` 0.070, 0.061, 0.058 under two midpoint refinements; woody.obj 0.44, 0.43) — so
/// its `|μ|` distribution is a measurement, not a check. Measurements: angle distortion,
/// `|μ|` (mean, area-weighted, p95, max, mean/h), energy, image area. Residuals: one per
/// attempt.
pub fn disk_harmonic_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    opts: &DiskMapOptions,
) -> Result<(DiskMap, Report), MapError> {
    let (boundary, pts) = circle_boundary(mesh, lengths, opts.start, opts.spacing)?;
    let mut report = Report::new("disk_harmonic_map");
    let kinds: Vec<WeightKind> = std::iter::once(opts.weights).chain(opts.fallback.iter().copied()).collect();
    let mut attempts: Vec<Attempt> = Vec::new();
    struct Candidate {
        uv: Vec<[f64; 2]>,
        quality: PlanarQuality,
        checks: Vec<Check>,
        kind: WeightKind,
        lap: super::weights::WeightedLaplacian,
    }
    let mut last: Option<Candidate> = None;
    for (i, &kind) in kinds.iter().enumerate() {
        if i > 0 && kinds[..i].contains(&kind) {
            continue;
        }
        let (uv, lap, residual) = solve_planar(mesh, lengths, kind, &boundary, &pts)?;
        let negative_weights = lap.negative_weights;
        let (q, checks) = planar_quality(mesh, lengths, &uv)?;
        report.residuals.push(residual);
        attempts.push(Attempt {
            weights: kind,
            flipped_faces: q.flipped_faces,
            zero_area_faces: q.zero_area_faces,
            max_beltrami: q.max_beltrami,
            mean_beltrami: q.mean_beltrami,
            negative_weights,
            residual,
        });
        let ok = q.flipped_faces == 0 && q.zero_area_faces == 0;
        if !ok {
            report.note(format!(
                "{kind} weights ({negative_weights} negative) fold the map: {} flipped and {} zero-area faces \
                 (first flipped face {:?}); max |mu| {:.4}, mean |mu| {:.4}",
                q.flipped_faces,
                q.zero_area_faces,
                q.first_flipped.map(|f| f.0),
                q.max_beltrami,
                q.mean_beltrami
            ));
        }
        last = Some(Candidate { uv, quality: q, checks, kind, lap });
        if ok {
            break;
        }
    }
    let Some(Candidate { uv, quality, checks, kind, lap }) = last else {
        return Err(MapError::InvalidParameter("no weights to try".into()));
    };
    let fell_back = kind != opts.weights;
    let ok = quality.flipped_faces == 0 && quality.zero_area_faces == 0;
    if fell_back && ok {
        let first = &attempts[0];
        report.note(format!(
            "fell back from {} to {kind} weights: 0 flipped faces; conformal distortion max |mu| {:.4} -> {:.4}, \
             mean |mu| {:.4} -> {:.4}",
            first.weights, first.max_beltrami, quality.max_beltrami, first.mean_beltrami, quality.mean_beltrami
        ));
    }
    let mut fixed = vec![false; mesh.n_vertices()];
    for v in &boundary {
        fixed[v.idx()] = true;
    }
    let xs: Vec<f64> = uv.iter().map(|p| p[0]).collect();
    let ys: Vec<f64> = uv.iter().map(|p| p[1]).collect();
    report.push_check(residual_check(&lap.matrix, &[xs, ys], &fixed, &format!("{kind} weights")));
    let bverts: Vec<u32> = boundary.iter().map(|v| v.0).collect();
    report.push_check(
        verify::maps::on_circle("boundary_on_unit_circle", &uv, &bverts, [0.0, 0.0], 1.0, 1e-12)
            .because("the boundary is Dirichlet data (cos, sin) of the arc-length angle: only rounding, ~1e-16"),
    );
    for c in checks {
        report.push_check(c);
    }
    planar_measurements(&mut report, &quality);
    report.iterations = attempts.len();
    let policy = if opts.allow_flips { CheckPolicy::Lenient } else { opts.policy };
    report.lenient = policy == CheckPolicy::Lenient;
    let map = DiskMap { uv, boundary, weights: kind, fell_back, attempts, quality };
    let map = report.gate(map, policy).map_err(MapError::CheckFailed)?;
    Ok((map, report))
}

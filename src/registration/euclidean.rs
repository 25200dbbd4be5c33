//! The Euclidean baseline of landmark-constrained registration (dissertation §4.4.6, after
//! [144]): the disk harmonic maps of both surfaces, the landmark curves as hard interior
//! constraints, and the composition. Its flips are **counted, not prevented** — the point of
//! the dissertation's comparison (Fig. 24: "there are flipping at the constrained region").
//!
//! # Algorithm
//!
//! Both surfaces must be topological disks (connected, genus 0, one boundary loop; other
//! topologies: [`RegisterError::Unsupported`] naming what is supported, or
//! [`RegisterError::TopologyMismatch`] when the two differ).
//!
//! 1. **Target disk map** ([`crate::maps::harmonic::disk_harmonic_map`], Eq. 4.8): the
//!    target's boundary to the unit circle by arc length from the first vertex of its boundary
//!    loop, cotangent weights (with that function's fallbacks; the weights it ends with are
//!    used for the source too). It is gated like every disk map (exact flips, residual).
//! 2. **Landmark correspondence** (§4.4.6, "unit speed parameterizations"): landmarks are
//!    paired by name, else by order ([`crate::topology::landmarks::pair_landmarks`]); each
//!    vertex of a source curve corresponds to the point of the paired target curve at the same
//!    normalised arc length (3D lengths,
//!    [`crate::topology::landmarks::arc_length_correspondence`]), and its constraint is that
//!    point's position in the target disk (linear along the target edge).
//! 3. **Boundary correspondence**: the source boundary goes to the unit circle by arc length
//!    too. The start point is the one remaining freedom (a rotation `θ`); with landmarks it is
//!    chosen so that the source's *unconstrained* disk map best matches the landmark
//!    constraints in the least-squares sense (`θ = arg Σ q_k · conj(p_k)`, `p_k` the source
//!    landmark vertex in its free disk map, `q_k` its constraint), without landmarks `θ = 0`
//!    (the first vertex of each mesh's boundary loop go to `(1, 0)`). For two copies of the
//!    same mesh `θ = 0` exactly.
//! 4. **Constrained source map** (the Dirichlet problem of Eq. 6.13 with the boundary and the
//!    landmark vertices fixed): `Σ_j w_ij (f_j − f_i) = 0` at every other vertex
//!    ([`crate::maps::harmonic::harmonic_functions_with`]).
//! 5. **Composition**: each source vertex's disk point is located in the target's disk
//!    triangulation (a bucket grid; the target face and the barycentric weights there). A
//!    source boundary point between two target boundary vertices lies on the circle, outside
//!    the target's inscribed polygon: it goes to the closest point of the nearest boundary
//!    face (the largest such distance is the measurement `max_outside_distance`).
//!
//! # Evaluation (§4.5) and what gates
//!
//! The baseline does not promise a diffeomorphism, so its folds are **measurements**:
//! `flipped_faces`, `zero_area_faces`, `flipped_area_ratio` (source 3D area of the faces whose
//! image in the target disk chart has negative or zero exact orientation, over the total), the
//! area-distortion quantiles (`ln` of the normalised 3D image area over the source area) and
//! the angle distortion ([`map_distortion`]), the Dirichlet energies. `bijective` is the
//! measurement-backed field "no flipped or zero-area face and the boundary winds once" (a
//! locally injective PL map of a disk whose boundary goes once around the target's boundary is
//! a homeomorphism).
//!
//! Gating checks (a failure is [`RegisterError::CheckFailed`] with the [`Registration`]
//! inside, unless `params.policy` is lenient):
//! * `landmark_mismatch` ≤ 1e-9 × target bounding-box diagonal: each landmark vertex's image
//!   against its corresponding target point (holds by construction up to rounding; any larger
//!   value is a bug in the composition).
//! * `map_finite`: every barycentric triple finite, in `[−1e-12, 1 + 1e-12]`, summing to 1
//!   within 1e-12 — no NaN ever reaches the output.
//! * `flip_count_agrees`: the exact flip count of this module equals the independent count of
//!   `verify::flips` (the same exact predicate written twice).
//! * `folds_away_from_landmarks` ≤ 0.005 ([`MAX_FAR_FOLD_RATIO`]): the source-area fraction
//!   of folded faces farther than [`FAR_RINGS`] edge rings from every landmark vertex. The
//!   baseline's expected folds lie at the constrained curves; folds spread over the surface
//!   mean that the constraints contradict each other (a wrong landmark pairing).
//! * the stages' checks: the target disk map's and the constrained solve's `solve_residual`.
use crate::mesh::buckets::Buckets;
use super::map::SurfaceMap;
use super::register::{Method, RegisterError, RegisterParams, Registration};
use crate::maps::harmonic::{
    check_disk, circle_boundary, describe_topology, dirichlet_energy, disk_harmonic_map, exact_orientation, harmonic_functions_on,
    harmonic_functions_with, BoundarySpacing, DiskMapOptions,
};
use crate::maps::weights::{laplacian, WeightKind};
use crate::maps::MapError;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::topology::landmarks::{arc_length_correspondence, pair_landmarks, validate_landmarks};
use crate::{HalfEdgeMesh, Mesh, VertexId};

/// Folds of the baseline are expected **at the constrained curves** (Fig. 24); a fold with
/// every corner at least this many edge rings from every landmark vertex is "far".
pub const FAR_RINGS: usize = 3;

/// The gate on the source-area fraction of far folds (see [`FAR_RINGS`]). Measured on the
/// generated face.off pairs (1180 vertices, [`super::synthetic`]): every fold of the
/// displaced-landmark pairs (displacement 0.35 and 0.6 rad: 2 and 16 flipped faces) lies
/// within 2 rings of a landmark vertex (far ratio 0), while a permuted landmark pairing of the
/// same pairs folds 48–94 faces at ≥ 3 rings (far ratio ≥ 0.02). The ring count is a mesh
/// unit: on much finer meshes the same geometric fold spans more rings.
pub const MAX_FAR_FOLD_RATIO: f64 = 0.005;

const FAR_FOLD_REASON: &str = "the baseline folds at the constrained curves (dissertation Fig. 24); on the generated \
     face.off pairs every fold lies within 2 edge rings of a landmark vertex (far ratio 0), a permuted landmark pairing \
     folds >= 2% of the area at >= 3 rings; 0.5% separates the two by 4x";

/// Area and angle distortion of a map between two surfaces, in 3D (the evaluation of §4.5):
/// per source face `ln((a'/A') / (a/A))` with `a'` the area of the triangle spanned by the
/// images of its corners on the target, and the per-corner `|ln(θ'/θ)|`. Works for any
/// [`SurfaceMap`] (either method).
pub fn map_distortion(
    source: &Mesh,
    target: &Mesh,
    map: &SurfaceMap,
    bins: usize,
) -> Result<(verify::distortion::AreaDistortion, verify::cauchy_riemann::AngleHistogram), RegisterError> {
    if map.len() != source.n_vertices() || map.target_face.iter().any(|&f| f as usize >= target.n_faces()) {
        return Err(RegisterError::Unsupported {
            method: "distortion",
            detail: format!("the map has {} vertices for a source of {} (or a target face out of range)", map.len(), source.n_vertices()),
        });
    }
    let img = map.image_positions(target.positions(), target.triangles());
    let side = |p: &[[f64; 3]], t: &[u32; 3]| -> [f64; 3] {
        let d = |a: u32, b: u32| {
            let (x, y) = (p[a as usize], p[b as usize]);
            ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
        };
        [d(t[1], t[2]), d(t[2], t[0]), d(t[0], t[1])]
    };
    let src: Vec<[f64; 3]> = source.triangles().iter().map(|t| side(source.positions(), t)).collect();
    let im: Vec<[f64; 3]> = source.triangles().iter().map(|t| side(&img, t)).collect();
    let bad = |e: verify::error::InputError| RegisterError::Unsupported { method: "distortion", detail: e.to_string() };
    let area = verify::distortion::area_distortion(&src, &im, bins).map_err(bad)?;
    let angle = verify::distortion::angle_distortion_histogram_lengths(&src, &im, bins).map_err(bad)?;
    Ok((area, angle))
}

/// Put the area/angle distortion numbers into `report.measurements` (`area_log_ratio_*`,
/// `angle_distortion_*`).
pub fn distortion_measurements(
    report: &mut Report,
    area: &verify::distortion::AreaDistortion,
    angle: &verify::cauchy_riemann::AngleHistogram,
) {
    let d = "ln(normalised 3D image area / source area) per face, source-area weighted";
    report.measure("area_log_ratio_p05", area.p05, d);
    report.measure("area_log_ratio_median", area.median, d);
    report.measure("area_log_ratio_p95", area.p95, d);
    report.measure("area_log_ratio_mean_abs", area.mean_abs_log, d);
    report.measure("area_distortion_skipped_faces", area.skipped.len() as f64, "faces with a degenerate source or image triangle");
    report.measure("angle_distortion_mean", angle.mean, "mean |ln(theta'/theta)| over corners (3D)");
    report.measure("angle_distortion_max", angle.max, "max |ln(theta'/theta)| over corners (3D)");
}

fn mesh_stage(stage: &'static str) -> impl Fn(crate::mesh::MeshError) -> RegisterError {
    move |e| RegisterError::stage(stage, e)
}

/// Bounding-box diagonal of the points.
pub(super) fn bbox_diagonal(p: &[[f64; 3]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for q in p {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
}

/// The Euclidean baseline (§4.4.6; see the module doc for the algorithm, the evaluation and
/// which checks gate). `params.landmarks_src` / `landmarks_tgt` are validated against their
/// meshes (typed errors naming the line: crossing, on the boundary, not an edge, …) and paired
/// ([`crate::topology::landmarks::LandmarkError::Unpaired`], `KindMismatch`); loops are not
/// used by this method (a disk needs no cutting curves) and are refused.
///
/// Returns a [`Registration`] with `method: Euclidean`, `sweeps: 0`, `energy` = the Dirichlet
/// energies `[target disk map, constrained source map]`, and no cross ratios.
pub fn register_euclidean(source: &Mesh, target: &Mesh, params: &RegisterParams) -> Result<Registration, RegisterError> {
    register_euclidean_with_disks(source, target, params).map(|(r, _)| r)
}

/// The two disk maps behind a Euclidean registration: the target's disk map and the
/// landmark-constrained source map into the same disk (the images of the source vertices in
/// the target's disk chart, before they are located in the target's faces).
#[derive(Debug, Clone, PartialEq)]
pub struct DiskImages {
    /// Per source vertex, its point in the target's disk chart.
    pub source_uv: Vec<[f64; 2]>,
    /// Per target vertex, its disk point.
    pub target_uv: Vec<[f64; 2]>,
}

/// [`register_euclidean`] that also returns the [`DiskImages`] (for pictures and independent
/// checks); a failed gate is the same [`RegisterError::CheckFailed`] (with the
/// [`Registration`] inside).
pub fn register_euclidean_with_disks(
    source: &Mesh,
    target: &Mesh,
    params: &RegisterParams,
) -> Result<(Registration, DiskImages), RegisterError> {
    euclidean(source, target, params, true, None)
}

/// [`register_euclidean`] for use as an initial correspondence (the hyperbolic pipeline's φ):
/// the same map, the same gating checks, flips and every other measurement, without the
/// area and angle distortion measurements (`area_log_ratio_*`, `angle_distortion_*`:
/// [`map_distortion`], about 15 % of the baseline's work on conte69), which a caller that
/// reports the baseline's distortion computes itself (the CLI's histograms do).
pub fn register_euclidean_initial(source: &Mesh, target: &Mesh, params: &RegisterParams) -> Result<Registration, RegisterError> {
    euclidean(source, target, params, false, None).map(|(r, _)| r)
}

/// [`register_euclidean_initial`] on the connectivities `he` of `source` and `target` already
/// built by the caller (the hyperbolic pipeline's).
pub(super) fn register_euclidean_initial_on(
    source: &Mesh,
    target: &Mesh,
    he: (&HalfEdgeMesh, &HalfEdgeMesh),
    params: &RegisterParams,
) -> Result<Registration, RegisterError> {
    euclidean(source, target, params, false, Some(he)).map(|(r, _)| r)
}

/// [`register_euclidean_with_disks`], the distortion measurements only when `distortion`; on
/// the connectivities `he` of `source` and `target` when given, else built here.
fn euclidean(
    source: &Mesh,
    target: &Mesh,
    params: &RegisterParams,
    distortion: bool,
    he: Option<(&HalfEdgeMesh, &HalfEdgeMesh)>,
) -> Result<(Registration, DiskImages), RegisterError> {
    let t_total = std::time::Instant::now();
    let mut report = Report::new("register_euclidean");
    let built;
    let (he_s, he_t) = match he {
        Some(he) => he,
        None => {
            // the two connectivities side by side (errors: the source's first)
            let (s, t) = rayon::join(|| HalfEdgeMesh::new(source), || HalfEdgeMesh::new(target));
            built = (s.map_err(mesh_stage("source mesh"))?, t.map_err(mesh_stage("target mesh"))?);
            (&built.0, &built.1)
        }
    };
    let (ds, dt) = (check_disk(&he_s).is_ok(), check_disk(&he_t).is_ok());
    let (top_s, top_t) = (describe_topology(&he_s), describe_topology(&he_t));
    if ds != dt || (!ds && top_s != top_t) {
        return Err(RegisterError::TopologyMismatch(format!("source: {top_s}; target: {top_t}")));
    }
    if !ds {
        return Err(RegisterError::Unsupported {
            method: "euclidean",
            detail: format!(
                "the Euclidean baseline maps topological disks (connected, genus 0, one boundary loop); both surfaces \
                 are {top_s} (use the hyperbolic method)"
            ),
        });
    }
    if !params.loops_src.is_empty() || !params.loops_tgt.is_empty() {
        return Err(RegisterError::Unsupported {
            method: "euclidean",
            detail: "cutting loops are not used by the Euclidean baseline (a disk needs none); give landmarks only".into(),
        });
    }
    validate_landmarks(&params.landmarks_src, &he_s)?;
    validate_landmarks(&params.landmarks_tgt, &he_t)?;
    let pairs = pair_landmarks(&params.landmarks_src, &params.landmarks_tgt)?;
    let ls = EdgeLengths::from_positions(&he_s, source.positions()).map_err(|e| RegisterError::stage("source lengths", e))?;
    let lt = EdgeLengths::from_positions(&he_t, target.positions()).map_err(|e| RegisterError::stage("target lengths", e))?;

    // 1. target disk map (gated through the stage's checks below); beside it (two cores) the
    // source's boundary on the circle and, when landmarks are given, its free disk map with
    // the first weight kind the target tries (step 3 uses the kind the target's map ended
    // with: recomputed there when the target fell back to another)
    let t = std::time::Instant::now();
    let opts = DiskMapOptions { policy: CheckPolicy::Lenient, ..Default::default() };
    let to_xy = |pts: &[[f64; 2]]| -> Vec<Vec<f64>> { vec![pts.iter().map(|p| p[0]).collect(), pts.iter().map(|p| p[1]).collect()] };
    let free_map = |kind: WeightKind, bverts: &[VertexId], bpts: &[[f64; 2]]| harmonic_functions_with(&he_s, &ls, kind, bverts, &to_xy(bpts), CheckPolicy::Lenient);
    // the source's Laplacian for the first weight kind, built once for the free map (step 3)
    // and the constrained map (step 4) when the target keeps that kind
    let (tdisk, source_branch) = rayon::join(
        || disk_harmonic_map(&he_t, &lt, &opts),
        || {
            let t = std::time::Instant::now();
            let b = circle_boundary(&he_s, &ls, None, BoundarySpacing::ArcLength);
            let lap = laplacian(&he_s, &ls, opts.weights);
            let free = match (&b, &lap) {
                (Ok((bverts, bpts)), Ok(lap)) if !params.landmarks_src.is_empty() => {
                    Some(harmonic_functions_on(&he_s, lap, bverts, &to_xy(bpts), CheckPolicy::Lenient))
                }
                _ => None,
            };
            ((b, lap, free), t.elapsed().as_secs_f64())
        },
    );
    let ((boundary_s, lap_s, free_s), t_source_free) = source_branch;
    let (tmap, trep) = tdisk.map_err(|e| RegisterError::stage("target disk map", e))?;
    report.time("target_disk_map", t.elapsed().as_secs_f64());
    // the source's boundary, Laplacian and free map ran beside (inside target_disk_map's
    // seconds on one thread)
    report.time("source_free_map", t_source_free);
    let kind = tmap.weights;
    let uv_t = tmap.uv.clone();
    report.push_stage(trep);

    // 2. landmark constraints: source landmark vertex -> target disk point (+ its 3D point)
    let mut lm_vertices: Vec<VertexId> = Vec::new();
    let mut lm_disk: Vec<[f64; 2]> = Vec::new();
    let mut lm_3d: Vec<[f64; 3]> = Vec::new();
    for &(i, j) in &pairs {
        let (a, b) = (&params.landmarks_src[i], &params.landmarks_tgt[j]);
        let cps = arc_length_correspondence(a, &he_s, &ls, b, &he_t, &lt)?;
        for (&v, cp) in a.vertices.iter().zip(&cps) {
            let (x, y) = (he_t.tail(cp.halfedge).idx(), he_t.head(cp.halfedge).idx());
            let lerp2 = |p: [f64; 2], q: [f64; 2]| [(1.0 - cp.t) * p[0] + cp.t * q[0], (1.0 - cp.t) * p[1] + cp.t * q[1]];
            let pt = target.positions();
            lm_vertices.push(v);
            lm_disk.push(lerp2(uv_t[x], uv_t[y]));
            lm_3d.push([0, 1, 2].map(|k| (1.0 - cp.t) * pt[x][k] + cp.t * pt[y][k]));
        }
    }

    // 3. source boundary on the circle, rotated to best match the constraints
    let t = std::time::Instant::now();
    let (bverts, bpts) = boundary_s.map_err(|e| RegisterError::stage("source boundary", e))?;
    let stage_map = |stage: &'static str| move |e: MapError| RegisterError::stage(stage, e);
    let (mut c, mut s) = (1.0, 0.0);
    if !lm_vertices.is_empty() {
        let free = match free_s {
            Some(f) if kind == opts.weights => f,
            _ => free_map(kind, &bverts, &bpts),
        };
        let (free, _) = free.map_err(stage_map("source free disk map"))?;
        let (mut re, mut im) = (0.0, 0.0);
        for (v, q) in lm_vertices.iter().zip(&lm_disk) {
            let p = [free[0][v.idx()], free[1][v.idx()]];
            // q * conj(p)
            re += q[0] * p[0] + q[1] * p[1];
            im += q[1] * p[0] - q[0] * p[1];
        }
        let r = (re * re + im * im).sqrt();
        if r > 0.0 && r.is_finite() {
            (c, s) = (re / r, im / r);
        }
        report.measure("boundary_rotation", s.atan2(c), "radians: the start of the source boundary on the circle (least-squares landmark fit)");
    }
    let rotated: Vec<[f64; 2]> = bpts.iter().map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]]).collect();

    // 4. constrained source map
    let mut fixed = bverts.clone();
    fixed.extend(lm_vertices.iter().copied());
    let mut data = rotated.clone();
    data.extend(lm_disk.iter().copied());
    let constrained = match lap_s {
        Ok(lap) if kind == opts.weights => harmonic_functions_on(&he_s, &lap, &fixed, &to_xy(&data), CheckPolicy::Lenient),
        // another kind (the target fell back), or the first kind's Laplacian failed: built
        // here, errors in the order of harmonic_functions_with
        _ => harmonic_functions_with(&he_s, &ls, kind, &fixed, &to_xy(&data), CheckPolicy::Lenient),
    };
    let (f, srep) = constrained.map_err(stage_map("constrained source map"))?;
    let uv_s: Vec<[f64; 2]> = f[0].iter().zip(&f[1]).map(|(&x, &y)| [x, y]).collect();
    report.push_stage(srep);
    report.time("source_disk_map", t.elapsed().as_secs_f64());

    // 5. composition
    let t = std::time::Instant::now();
    let loc = DiskLocator::new(&uv_t, he_t.triangles(), &he_t);
    let mut target_face = Vec::with_capacity(uv_s.len());
    let mut barycentric = Vec::with_capacity(uv_s.len());
    let mut max_outside: f64 = 0.0;
    for p in &uv_s {
        let (face, b, dist) = loc.locate(*p);
        max_outside = max_outside.max(dist);
        target_face.push(face as u32);
        barycentric.push(b);
    }
    let map = SurfaceMap { target_face, barycentric, cross_ratio: None };
    report.time("compose", t.elapsed().as_secs_f64());

    // evaluation
    let t = std::time::Instant::now();
    let tri_s = he_s.triangles();
    let (flipped, zero) = exact_orientation(tri_s, &uv_s);
    let vf = verify::flips::flip_report(tri_s, &uv_s, verify::flips::ExpectedOrientation::CounterClockwise);
    let face_area = |t: &[u32; 3]| -> f64 {
        let p = source.positions();
        let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
    };
    let total_area: f64 = tri_s.iter().map(face_area).sum();
    let bad_area: f64 = flipped.iter().chain(&zero).fold(0.0, |acc, f| acc + face_area(&tri_s[f.idx()]));
    let ring = ring_distance(&he_s, &lm_vertices);
    let far: Vec<usize> = flipped
        .iter()
        .chain(&zero)
        .map(|f| f.idx())
        .filter(|&f| tri_s[f].iter().all(|&v| ring[v as usize] >= FAR_RINGS))
        .collect();
    let far_area: f64 = far.iter().fold(0.0, |acc, &f| acc + face_area(&tri_s[f]));
    let far_ratio = if total_area > 0.0 { (far_area / total_area).min(1.0) } else { 1.0 };
    let flipped_area_ratio = if total_area > 0.0 { (bad_area / total_area).min(1.0) } else { 1.0 };
    report.measure("flipped_faces", flipped.len() as f64, "source faces whose image in the target disk chart is clockwise (exact orient2d)");
    report.measure("zero_area_faces", zero.len() as f64, "source faces whose image has exactly zero area (exact)");
    report.measure("flipped_area_ratio", flipped_area_ratio, "source 3D area of flipped and zero-area faces / total source area");
    // a source disk point lies in the closed unit disk (maximum principle: the Dirichlet data
    // lie in it, the disk is convex); outside the target's inscribed boundary polygon it lies
    // in a circular segment, at most that segment's height (sagitta) from the chord
    let nb = tmap.boundary.len();
    let mut sagitta: f64 = 0.0;
    for k in 0..nb {
        let (a, b) = (uv_t[tmap.boundary[k].idx()], uv_t[tmap.boundary[(k + 1) % nb].idx()]);
        let half = 0.5 * ((a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1])).abs();
        sagitta = sagitta.max(1.0 - half.cos());
    }
    report.push_check(
        Check::at_most(
            "map_located",
            max_outside,
            sagitta + 1e-12,
            format!("largest distance (disk units) of a source disk point outside the target's disk polygon to its closest target face; largest boundary sagitta {sagitta:.3e}"),
        )
        .because("the source disk lies in the unit disk, so a point outside the target's inscribed polygon is within one \
                  circular segment of the chord (its height 1 - cos(half the chord's angle)); 1e-12 for rounding"),
    );
    report.push_check(
        Check::at_most(
            "flip_count_agrees",
            ((flipped.len() + zero.len()) as f64 - (vf.flipped + vf.zero_area + vf.invalid) as f64).abs(),
            0.0,
            format!("exact orient2d here: {} flipped + {} zero; verify::flips: {}", flipped.len(), zero.len(), vf.check().detail),
        )
        .because("two implementations of the same exact predicate count the same faces; any difference is a bug"),
    );
    report.push_check(
        Check::at_most(
            "folds_away_from_landmarks",
            far_ratio,
            MAX_FAR_FOLD_RATIO,
            format!(
                "{} of the {} flipped/zero-area faces have every corner >= {FAR_RINGS} edge rings from every landmark vertex{}",
                far.len(),
                flipped.len() + zero.len(),
                far.first().map(|f| format!("; first: face {f}")).unwrap_or_default()
            ),
        )
        .because(FAR_FOLD_REASON),
    );
    report.push_check(finite_check(&map));
    let (mismatch, lm_check) = landmark_check(&map, target, &lm_vertices, &lm_3d);
    report.push_check(lm_check);
    report.measure("landmark_vertices", lm_vertices.len() as f64, "constrained source landmark vertices");
    // boundary winding (the boundary data is the circle by arc length, rotated)
    let mut turn = 0.0;
    for k in 0..rotated.len() {
        let (a, b) = (rotated[k], rotated[(k + 1) % rotated.len()]);
        turn += (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1]);
    }
    let winding = (turn / (2.0 * std::f64::consts::PI)).round();
    report.measure("boundary_winding", winding, "turns of the source boundary's image around the disk centre");
    let bijective = flipped.is_empty() && zero.is_empty() && winding == 1.0;
    let energy_s = dirichlet_energy(&he_s, &ls, &uv_s).map_err(stage_map("source map quality"))?;
    let energy = vec![tmap.quality.harmonic_energy, energy_s];
    report.measure("energy_target_disk", energy[0], "Dirichlet energy of the target disk map (Eq. 4.10 with cotangent weights)");
    report.measure("energy_source_constrained", energy[1], "Dirichlet energy of the constrained source disk map");
    if distortion {
        let (area, angle) = map_distortion(source, target, &map, 20)?;
        distortion_measurements(&mut report, &area, &angle);
    }
    report.time("evaluate", t.elapsed().as_secs_f64());
    report.time("total", t_total.elapsed().as_secs_f64());
    report.iterations = 0;
    report.note(format!(
        "Euclidean baseline (§4.4.6): {} landmark pairs, {kind} weights, {} flipped and {} zero-area faces (measurements: \
         the baseline does not prevent folds)",
        pairs.len(),
        flipped.len(),
        zero.len()
    ));
    report.lenient = params.policy == CheckPolicy::Lenient;
    let reg = Registration {
        map,
        method: Method::Euclidean,
        energy,
        sweeps: 0,
        flipped_faces: flipped.len() + zero.len(),
        flipped_area_ratio,
        landmark_mismatch: mismatch,
        bijective,
        report: report.clone(),
    };
    let reg = report.gate(reg, params.policy).map_err(RegisterError::CheckFailed)?;
    Ok((reg, DiskImages { source_uv: uv_s, target_uv: uv_t }))
}

/// Point location in a planar triangulation (the target disk): a bucket grid over the
/// bounding box; points outside every face go to the closest point of the nearest face with a
/// boundary edge.
struct DiskLocator<'a> {
    uv: &'a [[f64; 2]],
    tris: &'a [[u32; 3]],
    lo: [f64; 2],
    cell: f64,
    dims: [usize; 2],
    /// Per grid cell the faces whose bounding box meets it, in face order.
    buckets: Buckets<u32>,
    boundary_faces: Vec<u32>,
}

/// Barycentric coordinates of `p` in the triangle `t` (None when degenerate).
fn barycentric(t: [[f64; 2]; 3], p: [f64; 2]) -> Option<[f64; 3]> {
    let det = (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[1][1] - t[0][1]) * (t[2][0] - t[0][0]);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let l1 = ((p[0] - t[0][0]) * (t[2][1] - t[0][1]) - (p[1] - t[0][1]) * (t[2][0] - t[0][0])) / det;
    let l2 = ((t[1][0] - t[0][0]) * (p[1] - t[0][1]) - (t[1][1] - t[0][1]) * (p[0] - t[0][0])) / det;
    Some([1.0 - l1 - l2, l1, l2])
}

/// Closest point of the triangle `t` to `p`: its barycentric weights and the distance.
fn closest_on_triangle(t: [[f64; 2]; 3], p: [f64; 2]) -> ([f64; 3], f64) {
    if let Some(l) = barycentric(t, p) {
        if l.iter().all(|&x| x >= 0.0) {
            return (l, 0.0);
        }
    }
    let mut best = ([1.0, 0.0, 0.0], f64::INFINITY);
    for k in 0..3 {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let dd = d[0] * d[0] + d[1] * d[1];
        let s = if dd > 0.0 { (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / dd).clamp(0.0, 1.0) } else { 0.0 };
        let q = [a[0] + s * d[0], a[1] + s * d[1]];
        let dist = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
        if dist < best.1 {
            let mut l = [0.0; 3];
            l[k] = 1.0 - s;
            l[(k + 1) % 3] = s;
            best = (l, dist);
        }
    }
    best
}

impl<'a> DiskLocator<'a> {
    fn new(uv: &'a [[f64; 2]], tris: &'a [[u32; 3]], he: &HalfEdgeMesh) -> DiskLocator<'a> {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in uv {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
        }
        let nf = tris.len().max(1) as f64;
        let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(1e-300);
        let cell = (area / nf).sqrt().max(1e-12);
        let dim = |k: usize| (((hi[k] - lo[k]) / cell).ceil().max(1.0) as usize).min(4096);
        let dims = [dim(0), dim(1)];
        let cell_of = move |x: f64, k: usize| -> usize { (((x - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1) };
        // each face into the cells its bounding box meets, in face order (compressed rows)
        let cells = tris.iter().enumerate().flat_map(move |(f, t)| {
            let (mut a, mut b) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for &v in t {
                let p = uv[v as usize];
                for k in 0..2 {
                    a[k] = a[k].min(p[k]);
                    b[k] = b[k].max(p[k]);
                }
            }
            let ok = a[0].is_finite() && a[1].is_finite() && b[0].is_finite() && b[1].is_finite();
            let (i, j) = if ok { ((cell_of(a[0], 0), cell_of(b[0], 0)), (cell_of(a[1], 1), cell_of(b[1], 1))) } else { ((1, 0), (1, 0)) };
            (i.0..=i.1).flat_map(move |i| (j.0..=j.1).map(move |j| (j * dims[0] + i, f as u32)))
        });
        let buckets = Buckets::new(dims[0] * dims[1], cells);
        let boundary_faces = (0..tris.len())
            .filter(|&f| tris[f].iter().any(|&v| he.is_boundary_vertex(VertexId::from_idx(v as usize))))
            .map(|f| f as u32)
            .collect();
        DiskLocator { uv, tris, lo, cell, dims, buckets, boundary_faces }
    }

    fn corners(&self, f: u32) -> [[f64; 2]; 3] {
        self.tris[f as usize].map(|v| self.uv[v as usize])
    }

    /// `(face, barycentric, distance outside)`; the weights are clamped and renormalised.
    fn locate(&self, p: [f64; 2]) -> (usize, [f64; 3], f64) {
        let mut best: Option<(u32, [f64; 3], f64)> = None;
        if p[0].is_finite() && p[1].is_finite() {
            let i = ((p[0] - self.lo[0]) / self.cell).floor();
            let j = ((p[1] - self.lo[1]) / self.cell).floor();
            if i >= 0.0 && j >= 0.0 && i < self.dims[0] as f64 && j < self.dims[1] as f64 {
                for &f in self.buckets.of(j as usize * self.dims[0] + i as usize) {
                    if let Some(l) = barycentric(self.corners(f), p) {
                        let m = l[0].min(l[1]).min(l[2]);
                        if best.as_ref().is_none_or(|b| m > b.2) {
                            best = Some((f, l, m));
                        }
                    }
                }
            }
        }
        if let Some((f, l, _)) = best.filter(|b| b.2 >= -1e-12) {
            let l = l.map(|x| x.max(0.0));
            let s = l[0] + l[1] + l[2];
            return (f as usize, l.map(|x| x / s), 0.0);
        }
        // outside the polygon (or a non-finite point): nearest boundary face
        let mut near = (0u32, [1.0, 0.0, 0.0], f64::INFINITY);
        for &f in &self.boundary_faces {
            let (l, d) = closest_on_triangle(self.corners(f), p);
            if d < near.2 {
                near = (f, l, d);
            }
        }
        if !near.2.is_finite() {
            // a non-finite point: report the first face, weights at its first corner; the
            // caller's checks see the infinite distance
            return (near.0 as usize, [1.0, 0.0, 0.0], f64::INFINITY);
        }
        let s = near.1[0] + near.1[1] + near.1[2];
        (near.0 as usize, near.1.map(|x| x / s), near.2)
    }
}

/// Edge-ring distance of every vertex from the set `from` (`usize::MAX` when unreachable or
/// `from` is empty).
fn ring_distance(he: &HalfEdgeMesh, from: &[VertexId]) -> Vec<usize> {
    let mut d = vec![usize::MAX; he.n_vertices()];
    let mut queue = std::collections::VecDeque::new();
    for v in from {
        if d[v.idx()] == usize::MAX {
            d[v.idx()] = 0;
            queue.push_back(*v);
        }
    }
    while let Some(v) = queue.pop_front() {
        for w in he.neighbors(v) {
            if d[w.idx()] == usize::MAX {
                d[w.idx()] = d[v.idx()] + 1;
                queue.push_back(w);
            }
        }
    }
    d
}

/// `map_finite`: every barycentric triple finite, in `[−1e-12, 1 + 1e-12]`, summing to 1.
fn finite_check(map: &SurfaceMap) -> Check {
    let bad_bary: Vec<usize> = map
        .barycentric
        .iter()
        .enumerate()
        .filter(|(_, b)| {
            !(b.iter().all(|x| x.is_finite() && *x >= -1e-12 && *x <= 1.0 + 1e-12) && (b[0] + b[1] + b[2] - 1.0).abs() <= 1e-12)
        })
        .map(|(v, _)| v)
        .collect();
    Check::at_most(
        "map_finite",
        bad_bary.len() as f64,
        0.0,
        match bad_bary.first() {
            Some(v) => format!("{} source vertices with invalid barycentric weights; first: vertex {v} {:?}", bad_bary.len(), map.barycentric[*v]),
            None => format!("{} source vertices, every weight finite in [0, 1] summing to 1", map.len()),
        },
    )
    .because("the located weights are clamped to the face and renormalised: only rounding (1e-12) may remain")
}

/// `landmark_mismatch`: the largest 3D distance of a landmark vertex's image from its
/// arc-length partner `lm_3d` on the target curve, against 1e-9 × the target's diagonal.
fn landmark_check(map: &SurfaceMap, target: &Mesh, lm_vertices: &[VertexId], lm_3d: &[[f64; 3]]) -> (f64, Check) {
    let img = map.image_positions(target.positions(), target.triangles());
    let mut mismatch: f64 = 0.0;
    let mut worst = None;
    for (v, q) in lm_vertices.iter().zip(lm_3d) {
        let p = img[v.idx()];
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        if !(d <= mismatch) {
            mismatch = d;
            worst = Some(*v);
        }
    }
    let diag = bbox_diagonal(target.positions());
    let check = Check::at_most(
        "landmark_mismatch",
        mismatch,
        1e-9 * diag,
        format!(
            "largest 3D distance of a source landmark vertex's image from its arc-length partner on the target curve \
             ({} landmark vertices{}); target bounding-box diagonal {diag:.6e}",
            lm_vertices.len(),
            worst.map(|v| format!(", worst vertex {v}")).unwrap_or_default()
        ),
    )
    .because(
        "landmark vertices are Dirichlet data at their partner's own target disk position, and composing back through \
         the target disk triangulation returns it up to rounding (~1e-15 relative); 1e-9 of the diagonal",
    );
    (mismatch, check)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;
    use crate::topology::landmarks::{Landmark, LandmarkKind};

    /// A disk and a bumped copy, one landmark slit through three interior vertices.
    fn setup() -> (Mesh, Mesh, RegisterParams) {
        let src = generate::disk(4).unwrap();
        let pos: Vec<[f64; 3]> = src.positions().iter().map(|p| [1.2 * p[0], p[1], 0.2 * (2.0 * p[0]).sin()]).collect();
        let tgt = Mesh::new(pos, src.triangles().to_vec()).unwrap();
        let he = HalfEdgeMesh::new(&src).unwrap();
        // a path of interior vertices: walk from the centre
        let mut path = vec![VertexId::from_idx(0)];
        while path.len() < 3 {
            let last = *path.last().unwrap();
            let next = he.neighbors(last).into_iter().find(|w| !he.is_boundary_vertex(*w) && !path.contains(w)).unwrap();
            path.push(next);
        }
        let lm = vec![Landmark { name: None, kind: LandmarkKind::Slit, vertices: path, line: 1 }];
        let p = RegisterParams { method: Method::Euclidean, landmarks_src: lm.clone(), landmarks_tgt: lm, ..Default::default() };
        (src, tgt, p)
    }

    #[test]
    fn checks_pass_on_the_map_and_fail_on_planted_defects() {
        let (src, tgt, p) = setup();
        let r = register_euclidean(&src, &tgt, &p).unwrap();
        assert!(r.report.all_passed());
        assert!(finite_check(&r.map).pass);
        // planted: a NaN weight
        let mut bad = r.map.clone();
        bad.barycentric[3] = [f64::NAN, 0.5, 0.5];
        assert!(!finite_check(&bad).pass);
        // planted: a landmark vertex sent to another face
        let v = p.landmarks_src[0].vertices[1];
        let he = HalfEdgeMesh::new(&tgt).unwrap();
        let lt = EdgeLengths::from_positions(&he, tgt.positions()).unwrap();
        let hs = HalfEdgeMesh::new(&src).unwrap();
        let ls = EdgeLengths::from_positions(&hs, src.positions()).unwrap();
        let cps = arc_length_correspondence(&p.landmarks_src[0], &hs, &ls, &p.landmarks_tgt[0], &he, &lt).unwrap();
        let lm_3d: Vec<[f64; 3]> = cps
            .iter()
            .map(|cp| {
                let (x, y) = (he.tail(cp.halfedge).idx(), he.head(cp.halfedge).idx());
                [0, 1, 2].map(|k| (1.0 - cp.t) * tgt.positions()[x][k] + cp.t * tgt.positions()[y][k])
            })
            .collect();
        let (m, c) = landmark_check(&r.map, &tgt, &p.landmarks_src[0].vertices, &lm_3d);
        assert!(c.pass && m <= 1e-12 && m == r.landmark_mismatch, "{m} vs {}", r.landmark_mismatch);
        let mut moved = r.map.clone();
        let f = (0..tgt.n_faces()).find(|&f| !tgt.triangles()[f].contains(&(v.0))).unwrap();
        moved.target_face[v.idx()] = f as u32;
        let (m2, c2) = landmark_check(&moved, &tgt, &p.landmarks_src[0].vertices, &lm_3d);
        assert!(!c2.pass && m2 > 1e-3, "{m2}");
    }

    #[test]
    fn the_locator_finds_faces_and_measures_points_outside() {
        let (src, _, _) = setup();
        let he = HalfEdgeMesh::new(&src).unwrap();
        let l = EdgeLengths::from_positions(&he, src.positions()).unwrap();
        let (dm, _) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
        let loc = DiskLocator::new(&dm.uv, he.triangles(), &he);
        // every vertex is found at itself
        for (v, p) in dm.uv.iter().enumerate() {
            let (f, b, d) = loc.locate(*p);
            assert_eq!(d, 0.0);
            let t = he.triangles()[f];
            let q = [0, 1].map(|k| (0..3).map(|i| b[i] * dm.uv[t[i] as usize][k]).sum::<f64>());
            assert!((q[0] - p[0]).abs() < 1e-14 && (q[1] - p[1]).abs() < 1e-14, "vertex {v}");
        }
        // a point on the circle between two boundary vertices is outside, by at most the sagitta
        let (a, b) = (dm.uv[dm.boundary[0].idx()], dm.uv[dm.boundary[1].idx()]);
        let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let r = (m[0] * m[0] + m[1] * m[1]).sqrt();
        let (_, _, d) = loc.locate([m[0] / r, m[1] / r]);
        assert!(d > 0.0 && d <= 1.0 - r + 1e-12, "{d} vs sagitta {}", 1.0 - r);
        // planted: a point far outside the disk is far (the map_located check would fail)
        let (_, _, d) = loc.locate([2.0, 0.0]);
        assert!(d > 0.5);
        // a NaN point: infinite distance, weights still valid
        let (_, b, d) = loc.locate([f64::NAN, 0.0]);
        assert!(d.is_infinite() && b == [1.0, 0.0, 0.0]);
    }
}

//! The hyperbolic registration of surfaces with boundary and landmark curves (dissertation
//! Alg. 3 and 8 with "boundary vertices slide along their boundary geodesic", Eq. 4.10–4.11,
//! §4.4.1, §4.4.5): the harmonic map between the hyperbolic metrics with geodesic boundary of
//! the two surfaces cut open along their paired landmarks. Entry: [`register_landmarked`]
//! (reached through [`super::harmonic::register_hyperbolic`] whenever a surface has boundary
//! or landmarks are given).
//!
//! # Pipeline
//! 1. **Ears** ([`crate::topology::landmark_cut::trim_boundary_ears`]): a boundary vertex in a
//!    single face cannot lie on a geodesic boundary (its one angle would be π), so both
//!    surfaces lose their ears first (face.off has some). Each source ear vertex is outside the
//!    hyperbolic domain: its image in the MAP is the Euclidean baseline's (counted in the report,
//!    `ear_vertices`); ear faces are not part of the certificate.
//! 2. **Cut** both along the paired landmarks ([`crate::topology::landmarks::pair_landmarks`],
//!    by name else order; [`crate::topology::landmark_cut::cut_along_landmarks`]): every landmark
//!    becomes boundary, the cut surfaces have χ < 0 and get their hyperbolic metrics with
//!    geodesic boundary, layout and deck group with the boundary classes
//!    ([`crate::topology::landmark_cut::hyperbolic_metric`], gated by its own checks).
//! 3. **Correspondence of classes** (issue 12: "transferred from the source through an initial
//!    correspondence"): the documented choice for landmarked (non-rigid) pairs is the
//!    landmark-constrained **Euclidean baseline** ([`super::euclidean`]) as `φ`: a source
//!    vertex goes to the corner of its Euclidean image face with the largest barycentric weight
//!    (a source vertex of the original boundary to the largest boundary corner), a landmark
//!    vertex copy to the copy on the *same side* of the nearer end of its arc-length partner
//!    segment. Edges are transferred as for closed surfaces, but in the gauge of the target's
//!    one-ring chart atlas ([`super::atlas`]: 256-bit chart transitions rounded once; the
//!    root-frame products cancelled ε·E² with deck entries E up to 2.5e6 on conte69 with 10
//!    slits), and checked the same way: every source face's
//!    `K_01 K_12 K_20 = I`, else [`RegisterError::Correspondence`] naming the face. Then every
//!    source boundary loop (a landmark side, or an original boundary loop, paired by order)
//!    must be carried to its paired target boundary's class: the product of the transferred
//!    holonomies around it must have the `|trace|` of the target loop's holonomy (relative
//!    1e-6; a necessary condition of conjugacy, and boundary lengths of a generic metric are
//!    distinct) — else [`RegisterError::Correspondence`] naming the boundary.
//! 4. **Newton diffusion with boundary conditions** (the core of [`super::harmonic`], shared),
//!    started from the Euclidean baseline itself: an interior vertex starts at its Euclidean
//!    image point (the image face's corners placed in the chart of `φ(v)`, one of them, by
//!    [`super::atlas::TargetAtlas::face_in_corner_chart`]; the barycentric weights applied in
//!    the Klein model), not at `φ(v)` (conte69, 10 curves: 32 flipped faces at the start
//!    instead of 5716, 4 sweeps instead of 5, the same fixed point):
//!    * a vertex of an **original boundary loop slides** along the lifted axis of its target
//!      boundary class: with `A_v` the transferred class of the loop based at `v` (`A_{v_j} =
//!      P_j⁻¹ A_{v_0} P_j`, `P_j` the transferred holonomy from `v_0` to `v_j` along the loop),
//!      `f(v)` is constrained to the axis of `A_v` (one degree of freedom: the Newton system is
//!      projected on the axis tangent, and the update `exp` along the tangent keeps the image
//!      on the geodesic; the distance to it is checked, `registration_boundary_on_axis`);
//!    * **landmark vertices slide along the target landmark, both cut copies together**
//!      ([`LandmarkMode::Sliding`], the default): a point of the target landmark is
//!      `σ = j + λ` (target landmark edge `j`, fraction `λ`: the MAP's weights `(1 − λ, λ)` of
//!      that edge), its left and right copies lie on the lifted axes of the landmark boundary's
//!      transferred class (computed as for original boundary loops) at the hyperbolic arclengths
//!      `a_L(σ)`, `a_R(σ)` — piecewise linear, slopes the two hyperbolic lengths of edge `j`'s
//!      copies ([`LandmarkLine`]). Each interior vertex of a slit landmark has the one unknown
//!      `σ` (starting at its arc-length partner, [`crate::topology::landmarks::arc_length_correspondence`]),
//!      the tips are fixed. The Newton system is reduced exactly to these motions
//!      ([`super::slide::constrain_system`]: `δ_L = τ u_L`, `δ_R = (ℓ_R/ℓ_L) τ u_R`, so the
//!      reduced Hessian merges the two copies' rows and columns; the matrix pattern couples the
//!      right copy's edges to the left copy, analysed once); a step moves `σ` within the
//!      target edge of the Newton system's slopes (clamped at a target vertex: at a kink the
//!      next sweep takes the descending side's slopes, or keeps the vertex when neither side
//!      descends), both images move along their axes by exactly the arclength change, and a
//!      step that would let a vertex reach or pass its neighbour on the landmark is not
//!      feasible (the line search shortens it). So both copies always land on the same target
//!      point of the landmark and the landmarks match exactly. Checks:
//!      `registration_landmark_on_parameter` (each copy's displacement along its axis equals its
//!      `σ`'s arclength change), `registration_landmark_slide_stationary`
//!      ([`verify::registration::landmark_slide_check`]: the energy's derivative along the tied
//!      direction vanishes, one-sided at a target vertex), `registration_landmark_copies_agree`
//!      and the on-axis check as for boundary vertices. Closed landmark loops stay fixed;
//!    * with [`LandmarkMode::Fixed`] (CLI `--landmarks-fixed`) a **landmark vertex is Dirichlet
//!      data**: each copy is fixed at the target point at the same normalised arc length, on
//!      the target side (left/right) of the same name, at the hyperbolic fraction of the target
//!      boundary edge (both copies agree; no tangential freedom along the landmark). (Letting
//!      the copies slide *independently* on their boundary geodesics would send the two copies
//!      of one source landmark vertex to different target points, since the two sides of a
//!      slit have different hyperbolic lengths: the planted defect
//!      `LandmarkMode::UntiedPlanted`, caught by `registration_landmark_copies_agree`);
//!    * interior vertices as for closed surfaces. The energy is monotone by construction
//!      (checked), the sweeps bounded by `params.max_sweeps`.
//! 5. **Locate** (§4.4.5) each free or sliding boundary image in the target's charts (the
//!    visibility walk stops at a boundary side; where the root-frame chart does not resolve the
//!    image, the walk of [`super::atlas::TargetAtlas::locate_in_chart`] in chart φ(v));
//!    landmark images are given on their target edge directly (fixed: the arc-length partner;
//!    sliding: the final `σ`).
//!    The distance between each image and the point its (face, barycentric) reconstructs is
//!    checked (`registration_locate_residual`).
//! 6. **Evaluation** (`verify::registration`, gating): exact flips, the bijectivity certificate
//!    with boundary (interior windings 1, every boundary vertex's image angles summing to a
//!    half-turn, `registration_boundary_half_turn`; degree: signed image area = target area
//!    −2πχ), mean-value residual at interior vertices, landmark mismatch in 3D (each landmark
//!    vertex's MAP image against the target landmark polyline, and the two copies of each
//!    landmark vertex against each other, ≤ 1e-9 × the target's bounding-box diagonal: the
//!    point is written as weights `(1 − t, t)` of a target edge, so only rounding remains).
//!    The Euclidean baseline's flips and flipped-area ratio are measurements beside them.
//!
//! The MAP is per **original** source vertex (the first cut copy; landmark copies agree by
//! construction and by check), target faces in the target file's numbering.
//!
//! Not supported (typed errors): paired cutting loops together with landmarks, pairs the
//! Euclidean baseline cannot initialise (it needs topological disks), separating loops.
use super::atlas::{checked_transfer_atlas, TargetAtlas};
use super::correspondence::{halfedge_transfer, TargetCover};
use super::geodesics::Charts;
use super::harmonic::{
    barycentric, cot_weights, diffuse_tied, diffusion_checks, energy_edges, hyperbolic_faces, locate_image, normalised_curvature,
    evaluate_map, project_to_axis, push_evaluation, LandmarkLine, Slide,
};
use super::map::SurfaceMap;
use super::newton::newton_analysis_with_pattern;
use super::register::{LandmarkMode, Method, RegisterError, RegisterParams, Registration};
use crate::hyperbolic::poincare::{distance, to_klein};
use crate::hyperbolic::{FixedPoints, Mobius, Point, C64};
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::ricci::uniformize::UniformizeParams;
use crate::topology::landmark_cut::{cut_along_landmarks, hyperbolic_metric, trim_boundary_ears, HyperbolicMetricParams, LandmarkCut};
use crate::topology::landmarks::{arc_length_correspondence, pair_landmarks, Landmark};
use crate::{HalfEdgeMesh, HalfedgeId, Mesh, VertexId};
use crate::ricci::fuchsian::DeckGroup;
use crate::ricci::layout::Layout;
use super::PantsError;
use std::sync::OnceLock;
use std::time::Instant;

/// Relative `|trace|` gap above which a source boundary's transferred class is refused as not
/// the paired target boundary's (as for user-given paired loops in [`super::harmonic`]).
pub const BOUNDARY_CLASS_TOLERANCE: f64 = 1e-6;

/// How far (relative to the target's bounding-box diagonal) a landmark vertex's image may lie
/// from the target landmark polyline, and the two copies of one landmark vertex from each
/// other: the image is written as weights `(1 − t, t)` on a target landmark edge, so the 3D
/// point is on the polyline up to the rounding of one interpolation (≈ 1e-16 relative); 1e-9
/// leaves seven orders of margin and still catches any wrong edge or side (≥ one edge length,
/// 1e-3 of the diagonal on these meshes).
pub const LANDMARK_TOLERANCE: f64 = 1e-9;

/// Ideal end points (on the unit circle) of the axis of a hyperbolic disk automorphism.
fn axis_ends(m: &Mobius) -> Option<[C64; 2]> {
    match m.fixed_points() {
        FixedPoints::Two(Point::Finite(p), Point::Finite(q)) if p.abs() > 0.5 && q.abs() > 0.5 => Some([p.scale(1.0 / p.abs()), q.scale(1.0 / q.abs())]),
        _ => None,
    }
}

/// What `φ` and the constraint of a source cut vertex are.
#[derive(Clone, Copy)]
enum Role {
    Interior,
    /// On an original boundary loop: sliding.
    Boundary,
    /// A landmark copy fixed on the target half-edge `h` (cut target mesh) at hyperbolic
    /// fraction `s` from its tail.
    Landmark { h: HalfedgeId, s: f64 },
}

/// Steps of [`prepare_side`], in the order the sequential pipeline took them (errors are
/// reported in this order, source before target within a step; step 4 is the pair's topology
/// check between the cuts and the lengths).
const STEP_TRIM: u8 = 0;
const STEP_LANDMARKS: u8 = 1;
const STEP_CONNECTIVITY: u8 = 2;
const STEP_CUT: u8 = 3;
const STEP_LENGTHS: u8 = 5;
const STEP_METRIC: u8 = 6;

/// The lengths, the hyperbolic metric and their seconds, or the failed step.
type Rest = Result<(EdgeLengths, (crate::ricci::uniformize::Uniformization, Report), f64, f64), (u8, RegisterError)>;

/// One surface trimmed and cut along its landmarks; `rest` its lengths and hyperbolic metric
/// (computed before the topology check of the pair, reported after it).
struct Side {
    trim: crate::topology::landmark_cut::TrimmedEars,
    lm: Vec<Landmark>,
    h0: HalfEdgeMesh,
    cut: LandmarkCut,
    rest: Rest,
    /// Seconds for ears, landmarks, connectivity and cut.
    t_trim: f64,
}

/// The tie map the sliding diffusion will use on the source cut `cut` if every slit landmark
/// with at least 3 vertices gets a [`LandmarkLine`] (the usual case: the diffusion compares the
/// patterns and ignores a prepared analysis that does not match): each interior landmark
/// vertex's right copy onto its left copy, every other vertex onto itself.
fn expected_ties(cut: &LandmarkCut) -> Vec<usize> {
    let mut master: Vec<usize> = (0..cut.mesh.n_vertices()).collect();
    for ss in &cut.landmarks {
        let nv = ss.left_vertices.len();
        if !matches!(ss.kind, crate::topology::landmarks::LandmarkKind::Slit) || nv < 3 || ss.right_vertices.len() != nv {
            continue;
        }
        for at in 1..nv - 1 {
            master[ss.right_vertices[at].idx()] = ss.left_vertices[at].idx();
        }
    }
    master
}

/// Steps 1–2 of the module doc for one surface (`which`: "source" or "target"): ears trimmed,
/// the landmarks moved to the trimmed mesh (and put in pairing order by `order`), cut along
/// them, the lengths and the hyperbolic metric with geodesic boundary (with layout and deck group when `hp` asks: the target).
/// A failure is returned with its step.
///
/// `beside` is the branch's other work, given the cut (`None` when a step before it failed:
/// then it runs alone): it is a job beside the metric, so the thread that finishes its own
/// work first takes it up (rayon's work stealing) — the source's branch gives it the
/// Euclidean baseline, the tied analysis and the curvatures ([`register_landmarked`]).
fn prepare_side<B: Send>(
    mesh: &Mesh,
    landmarks: &[Landmark],
    order: &(dyn Fn(Vec<Landmark>) -> Vec<Landmark> + Sync),
    which: &'static str,
    hp: &HyperbolicMetricParams,
    beside: impl FnOnce(Option<&LandmarkCut>) -> B + Send,
) -> (Result<Side, (u8, RegisterError)>, B) {
    let st = |s: &'static str, t: &'static str| if which == "source" { s } else { t };
    let t = Instant::now();
    let early = (|| {
        let trim = trim_boundary_ears(mesh).map_err(|e| (STEP_TRIM, RegisterError::stage(st("trim source ears", "trim target ears"), e)))?;
        let lm = order(trim.landmarks_to_trimmed(landmarks).map_err(|e| (STEP_LANDMARKS, e.into()))?);
        let h0 = HalfEdgeMesh::new(&trim.mesh).map_err(|e| (STEP_CONNECTIVITY, RegisterError::stage(st("source connectivity", "target connectivity"), e)))?;
        let cut = cut_along_landmarks(&h0, &lm).map_err(|e| (STEP_CUT, RegisterError::stage(st("cut source", "cut target"), e)))?;
        Ok((trim, lm, h0, cut))
    })();
    let (trim, lm, h0, cut) = match early {
        Ok(x) => x,
        Err(e) => return (Err(e), beside(None)),
    };
    let t_trim = t.elapsed().as_secs_f64();
    let (rest, b) = rayon::join(
        || {
            let t = Instant::now();
            let l0 = EdgeLengths::from_positions(&h0, trim.mesh.positions()).map_err(|e| (STEP_LENGTHS, RegisterError::stage(st("source lengths", "target lengths"), e)))?;
            let tl = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let metric = hyperbolic_metric(&cut, &l0, hp)
                .map_err(|e| (STEP_METRIC, RegisterError::stage(st("hyperbolic metric of the cut source", "hyperbolic metric of the cut target"), e)))?;
            Ok((l0, metric, tl, t.elapsed().as_secs_f64()))
        },
        || beside(Some(&cut)),
    );
    (Ok(Side { trim, lm, h0, cut, rest, t_trim }), b)
}

/// The target charts' part of steps 3 and 4, built in the target's branch beside the source's
/// metric ([`register_landmarked`]); the errors are reported in steps 3 and 4, in the sequential
/// order.
struct TargetPre<'c, 'a> {
    /// `None`: the uniformization has no layout / deck group; `Err`: the charts failed; else
    /// the charts with their cover and their one-ring chart atlas (an atlas failure is left to
    /// step 3, which builds it from the cover instead, as the sequential pipeline did).
    charts: Option<Result<(&'c Charts<'a>, Result<TargetCover<'c, 'a>, String>, Result<TargetAtlas, String>), PantsError>>,
    /// Seconds of the charts with their cover, and of the atlas.
    t_charts: f64,
    t_atlas: f64,
    /// The target faces' hyperbolic angles and areas (step 4) and their seconds.
    faces: Result<(Vec<[f64; 3]>, Vec<f64>), String>,
    t_faces: f64,
}

/// Both sides' results, or the error of the earlier failed step (the source's on a tie), as
/// the sequential pipeline would have reported it.
fn first_failed_step<A, B>(source: Result<A, (u8, RegisterError)>, target: Result<B, (u8, RegisterError)>) -> Result<(A, B), RegisterError> {
    match (source, target) {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (Err((ka, ea)), Err((kb, eb))) => Err(if ka <= kb { ea } else { eb }),
        (Err((_, e)), Ok(_)) | (Ok(_), Err((_, e))) => Err(e),
    }
}

/// The hyperbolic registration of surfaces with boundary and/or landmarks (module doc).
pub fn register_landmarked(source: &Mesh, target: &Mesh, params: &RegisterParams) -> Result<Registration, RegisterError> {
    let (hs, ht) = rayon::join(|| HalfEdgeMesh::new(source), || HalfEdgeMesh::new(target));
    let hs = hs.map_err(|e| RegisterError::stage("source connectivity", e))?;
    let ht = ht.map_err(|e| RegisterError::stage("target connectivity", e))?;
    register_landmarked_on(source, target, (&hs, &ht), params)
}

/// [`register_landmarked`] on the connectivities `he` of `source` and `target` built by the
/// caller ([`super::harmonic::register_hyperbolic`]; the Euclidean baseline uses them).
pub(super) fn register_landmarked_on(source: &Mesh, target: &Mesh, he: (&HalfEdgeMesh, &HalfEdgeMesh), params: &RegisterParams) -> Result<Registration, RegisterError> {
    let mut report = Report::new("register_hyperbolic_landmarked");
    let t_all = Instant::now();
    let unsupported = |d: String| RegisterError::Unsupported { method: "hyperbolic", detail: d };
    if !params.loops_src.is_empty() || !params.loops_tgt.is_empty() {
        return Err(unsupported("paired cutting loops together with landmarks or boundary are not supported yet".into()));
    }
    if !(params.tolerance > 0.0 && params.tolerance.is_finite()) {
        return Err(unsupported(format!("tolerance {} must be finite and positive", params.tolerance)));
    }
    let pairs = pair_landmarks(&params.landmarks_src, &params.landmarks_tgt)?;
    if pairs.len() != params.landmarks_tgt.len() {
        return Err(RegisterError::Landmark(crate::topology::landmarks::LandmarkError::Unpaired {
            line: params.landmarks_tgt.first().map(|l| l.line).unwrap_or(0),
            label: "target".into(),
            side: "first",
            detail: format!("{} target landmarks for {} source landmarks", params.landmarks_tgt.len(), pairs.len()),
        }));
    }
    // 0.–2. independent work side by side (two cores): the Euclidean baseline (the initial
    // correspondence φ, also reported beside) and, per surface, ears, cut and hyperbolic metric
    // (each a sequential computation, so the bits do not depend on the thread count). Errors
    // are reported in the order of the sequential pipeline: the baseline's, then each step's
    // (source before target), the topology check, then the metrics'.
    let ep = RegisterParams { method: Method::Euclidean, policy: CheckPolicy::Lenient, ..params.clone() };
    // the cut surfaces' first Newton steps are cut by a few faces near the slit ends, often
    // well above ½: the line search steps to those faces' admissible limit (conte69 at 10
    // curves: 6 + 6 Newton iterations instead of 8 + 7; `LineSearch::step_from_faces`)
    let line_search = crate::ricci::flow::LineSearch { step_from_faces: true, ..Default::default() };
    // (and near the solution the flows' Newton matrices by conjugate gradients on the last
    // factorization: `RicciParams::stale_factor_solves`; conte69 4 numeric factorizations per
    // flow instead of 6)
    let hp = HyperbolicMetricParams {
        uniformize: UniformizeParams { with_layout: true, policy: params.policy, line_search, stale_factor_solves: true, ..UniformizeParams::default() },
        policy: params.policy,
    };
    // the source side needs its metric only (`us.ricci.lengths`: angles and areas of the
    // diffusion); its layout, deck group and their root choice (and the pre-layout polish)
    // fed nothing, so they are not built (the target's feed the charts and the atlas)
    let hp_s = HyperbolicMetricParams { uniformize: UniformizeParams { with_layout: false, ..hp.uniformize }, ..hp };
    let lm_tgt_paired = |all: Vec<Landmark>| -> Vec<Landmark> { pairs.iter().map(|&(_, j)| all[j].clone()).collect() };
    // (the target's branch, cut, metric, layout, charts and atlas, is the longest chain; the
    // source's cut and metric run beside it with the rest — the baseline, the tied analysis,
    // the curvatures — as jobs the first free thread takes up: conte69 at 10 curves, the
    // target's chain about 0.7 s of the front half's 1.6 s of one-thread work)
    log::info!("register: cut along the landmarks, hyperbolic metrics of both sides ({} + {} vertices), Euclidean baseline beside", source.n_vertices(), target.n_vertices());
    // The target's layout and deck group, moved out of its uniformization by the target's
    // branch, and the charts of them built there: they outlive the branch, so the charts,
    // their cover and atlas and the target's face terms are built once, beside the source's
    // metric, and serve steps 3 and 4.
    let target_layout: OnceLock<(Layout, DeckGroup)> = OnceLock::new();
    let target_charts: OnceLock<Charts<'_>> = OnceLock::new();
    let tie = params.landmark_mode == LandmarkMode::Sliding;
    let ((side_t, target_pre), (side_s, (eu_timed, (tied, (curvatures, t_curvatures))))) = rayon::join(
        || {
            let (mut side, ()) = prepare_side(target, &params.landmarks_tgt, &lm_tgt_paired, "target", &hp, |_| ());
            let pre = side.as_mut().ok().and_then(|s| {
                let Side { cut, rest, .. } = s;
                let (_, (ut, _), _, _) = rest.as_mut().ok()?;
                // the face terms (the metric only) a job beside the charts and the atlas
                let (charts, (faces, t_faces)) = rayon::join(
                    || {
                        let t = Instant::now();
                        let charts = match (ut.layout.take(), ut.group.take()) {
                            (Some(l), Some(g)) => {
                                let (l, g) = target_layout.get_or_init(|| (l, g));
                                Some(Charts::new(l, g).map(|c| target_charts.get_or_init(|| c)).map(|c| (c, TargetCover::new(c))))
                            }
                            _ => None,
                        };
                        let t_charts = t.elapsed().as_secs_f64();
                        let t = Instant::now();
                        // (the atlas needs the charts and each vertex's first copy, not the f64 cover)
                        let charts = charts.map(|r| r.map(|(c, cover)| (c, cover, TargetAtlas::from_charts(c))));
                        (charts, t_charts, t.elapsed().as_secs_f64())
                    },
                    || {
                        let t = Instant::now();
                        (hyperbolic_faces(&cut.mesh, &ut.ricci.lengths), t.elapsed().as_secs_f64())
                    },
                );
                let (charts, t_charts, t_atlas) = charts;
                Some(TargetPre { charts, t_charts, t_atlas, faces, t_faces })
            });
            (side, pre)
        },
        || {
            // Beside the source's flow, one job: the Euclidean baseline, and beside it a second
            // job with the tied Newton analysis of the source cut (connectivity only: the serial
            // diffusion does not wait for it) and the evaluation's normalised curvatures of the
            // two meshes (they depend on the input meshes alone). The thread done first takes up
            // what is left (work stealing: the oldest job first), so the baseline's chain starts
            // as soon as the source's flow ends, and the analysis goes to the target's thread
            // when that one is done first; each job is a sequential computation, the bits do not
            // depend on the thread count.
            prepare_side(source, &params.landmarks_src, &|l| l, "source", &hp_s, |cut| {
                rayon::join(
                    || {
                        // the baseline's map, flips and checks without its area / angle distortion
                        // measurements (`--method euclidean` reports those)
                        let t = Instant::now();
                        (super::euclidean::register_euclidean_initial_on(source, target, he, &ep), t.elapsed().as_secs_f64())
                    },
                    || {
                        rayon::join(
                            || cut.filter(|_| tie).and_then(|c| newton_analysis_with_pattern(&c.mesh, &expected_ties(c)).ok()),
                            || {
                                let t = Instant::now();
                                (rayon::join(|| normalised_curvature(source), || normalised_curvature(target)), t.elapsed().as_secs_f64())
                            },
                        )
                    },
                )
            })
        },
    );
    let eu = eu_timed.0.map_err(|e| match e {
        RegisterError::Unsupported { detail, .. } => unsupported(format!("the initial correspondence (Euclidean baseline) is not available: {detail}")),
        other => other,
    })?;
    report.measure("euclidean_flipped_faces", eu.flipped_faces as f64, "flipped faces of the Euclidean baseline (§4.4.6) on the same pair, counted not prevented");
    report.measure("euclidean_flipped_area_ratio", eu.flipped_area_ratio, "source area of the Euclidean baseline's flipped faces / total");
    report.time("initial_euclidean", eu_timed.1);
    // errors in the sequential pipeline's order: each step source before target, up to the
    // cut; the topology check; lengths and metrics
    let (side_s, side_t) = first_failed_step(side_s, side_t)?;
    let (cut_s, cut_t) = (&side_s.cut, &side_t.cut);
    let (nb_s, nb_t) = (cut_s.mesh.boundary_loops().len(), cut_t.mesh.boundary_loops().len());
    if cut_s.euler_characteristic != cut_t.euler_characteristic || nb_s != nb_t || cut_s.original_boundaries.len() != cut_t.original_boundaries.len() {
        return Err(RegisterError::TopologyMismatch(format!(
            "cut along the landmarks: source chi {} with {nb_s} boundary loops ({} original), target chi {} with {nb_t} ({} original)",
            cut_s.euler_characteristic,
            cut_s.original_boundaries.len(),
            cut_t.euler_characteristic,
            cut_t.original_boundaries.len()
        )));
    }
    let Side { trim: trim_s, lm: lm_s, h0: hs0, cut: cut_s, rest: rest_s, t_trim: tc_s } = side_s;
    let Side { trim: trim_t, lm: lm_t, h0: ht0, cut: cut_t, rest: rest_t, t_trim: tc_t, .. } = side_t;
    let (rest_s, rest_t) = first_failed_step(rest_s, rest_t)?;
    let (ls0, (us, rep_s), tl_s, ts_s) = rest_s;
    let (lt0, (ut, rep_t), tl_t, tt_s) = rest_t;
    report.measure("ear_vertices", (source.n_vertices() - trim_s.mesh.n_vertices()) as f64, "source ear vertices (boundary vertices in one face) left out of the hyperbolic domain; their MAP image is placed so their face is positively oriented (registration_ear_faces_oriented)");
    report.time("trim_cut", tc_s + tc_t + tl_s + tl_t);
    report.time("uniformize_source", ts_s);
    report.time("uniformize_target", tt_s);
    // (the target's branch built the charts, their cover and atlas and the target's face
    // terms when its metric succeeded, as it has here)
    let (ks, kt) = curvatures;
    let Some(TargetPre { charts: pre_charts, t_charts, t_atlas, faces: faces_t, t_faces: t_faces_t }) = target_pre else {
        return Err(unsupported("the cut target's branch returned no charts".into()));
    };
    let Some(pre_charts) = pre_charts else {
        return Err(unsupported("the cut target's uniformization has no layout / deck group".into()));
    };
    let hs = &cut_s.mesh;
    let ht = &cut_t.mesh;
    // 3. φ and the roles
    log::info!("register: correspondence and target atlas");
    let t0 = Instant::now();
    // the source faces' hyperbolic angles and areas of step 4 (the metric only; their errors
    // are reported there, in the sequential order) beside φ, the roles and the transfer
    let (corr, (faces_s, t_faces_s)) = rayon::join(
        || -> Result<_, RegisterError> {
            let (roles, sigma0) = source_roles(&cut_s, &cut_t, &lm_s, &lm_t, &hs0, &ht0, &ls0, &lt0)?;
            let (phi, eu_point) = initial_phi(&cut_s, &cut_t, &trim_s, &trim_t, &eu.map, &roles, target.triangles(), target.positions())?;
            let t_phi = t0.elapsed().as_secs_f64();
            let (charts, cover, atlas_pre) = pre_charts.map_err(|e| RegisterError::stage("target charts", e))?;
            let cover = cover.map_err(|d| RegisterError::Correspondence(format!("target cover: {d}")))?;
            // the one-ring chart atlas of the target (§4.4.5): every source vertex's lift sits
            // at the centre of its image vertex's chart, the edge classes are products of
            // moderate chart transitions (module doc of [`super::atlas`])
            let t1 = Instant::now();
            let atlas = match atlas_pre {
                Ok(a) => a,
                Err(_) => TargetAtlas::new(&cover).map_err(|d| RegisterError::Correspondence(format!("target atlas: {d}")))?,
            };
            let t_atlas_late = t1.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let tr = checked_transfer_atlas(hs, &phi, &atlas, ht, &mut report)?;
            Ok((roles, sigma0, phi, eu_point, charts, cover, atlas, tr, t_phi, t_atlas_late, t1.elapsed().as_secs_f64()))
        },
        || {
            let t = Instant::now();
            (hyperbolic_faces(hs, &us.ricci.lengths), t.elapsed().as_secs_f64())
        },
    );
    let (mut roles, sigma0, phi, eu_point, charts, cover, atlas, tr, t_phi, t_atlas_late, t_transfer) = corr?;
    let t_atlas = t_atlas + t_atlas_late;
    // the target's layout (in `target_layout`, which the charts borrow)
    let lt = charts.layout;
    // boundary classes: source loop k ↔ target loop k (landmark sides, then original loops)
    let bpairs = boundary_pairs(&cut_s, &cut_t);
    let mut gap_max = 0.0f64;
    let mut axes: Vec<Option<[C64; 2]>> = vec![None; hs.n_vertices()];
    for (name, bs, bt, original) in &bpairs {
        let lp_s = &hs.boundary_loops()[*bs];
        let lp_t = &ht.boundary_loops()[*bt];
        let a0 = lp_s.iter().fold(Mobius::IDENTITY, |m, &h| m.compose(&halfedge_transfer(hs, &tr, h)));
        let at = lp_t.iter().fold(Mobius::IDENTITY, |m, &h| m.compose(&atlas.halfedge_transition(h)));
        let (a, b) = (a0.trace().abs(), at.trace().abs());
        let gap = (a - b).abs() / a.max(b).max(2.0);
        gap_max = gap_max.max(gap);
        if !(gap <= BOUNDARY_CLASS_TOLERANCE) {
            return Err(RegisterError::Correspondence(format!(
                "source boundary {name} (boundary loop {bs}): its transferred class (|trace| {a:.9}) is not the paired target boundary's (loop {bt}, |trace| {b:.9}); the initial correspondence does not carry it there"
            )));
        }
        if *original || params.landmark_mode != LandmarkMode::Fixed {
            let ends = axis_ends(&a0).ok_or_else(|| RegisterError::Correspondence(format!("source boundary {name}: its transferred class is not hyperbolic")))?;
            let mut p = Mobius::IDENTITY;
            for &h in lp_s {
                let v = hs.tail(h).idx();
                let pinv = p.inverse();
                axes[v] = Some(ends.map(|e| {
                    let z = pinv.apply_c64(e);
                    z.scale(1.0 / z.abs())
                }));
                p = p.compose(&halfedge_transfer(hs, &tr, h));
            }
        }
    }
    report.measure("boundary_class_trace_gap", gap_max, format!("max relative |trace| gap between each of the {} source boundary loops' transferred class and its paired target boundary's (refused above {BOUNDARY_CLASS_TOLERANCE:e})", bpairs.len()));
    report.time("correspondence", t0.elapsed().as_secs_f64());
    for (stage, secs) in [("correspondence_phi", t_phi), ("correspondence_charts", t_charts), ("correspondence_atlas", t_atlas), ("correspondence_transfer", t_transfer)] {
        report.time(stage, secs);
    }
    // 4. weights, initial map, constraints
    let t0 = Instant::now();
    let (angles, areas) = faces_s.map_err(|d| unsupported(format!("source hyperbolic metric: {d}")))?;
    let (_, tareas) = faces_t.map_err(|d| unsupported(format!("target hyperbolic metric: {d}")))?;
    report.time("initial_faces", t_faces_s + t_faces_t);
    let kw = cot_weights(hs, &angles);
    report.measure("negative_weights", kw.iter().filter(|&&x| x < 0.0).count() as f64, "source edges with a negative cot weight, kept (Eq. 4.10)");
    let edges = energy_edges(hs, &tr, &kw);
    let sliced = &lt.sliced;
    // the domain copy of target vertex u in face F
    let copy_in = |face: usize, u: usize| -> Option<u32> { sliced.triangles[face].iter().copied().find(|&s| sliced.to_original[s as usize].idx() == u) };
    let mut f0: Vec<C64> = Vec::with_capacity(hs.n_vertices());
    let mut slide = Vec::with_capacity(hs.n_vertices());
    let mut init_axis_gap = 0.0f64;
    for v in 0..hs.n_vertices() {
        // in the atlas gauge the representative of φ(v) is its chart's origin
        let rep = C64::ZERO;
        match roles[v] {
            Role::Interior => {
                // the Euclidean baseline's image point (its face and weights), placed in the
                // chart of φ(v), a corner of that face: Klein-linear in the face's corners
                let q = match eu_point[v] {
                    Some((face, k, b)) => {
                        let z = atlas.face_in_corner_chart(ht, face as usize, k as usize).map(crate::hyperbolic::poincare::to_klein);
                        let kq = C64::new((0..3).map(|i| b[i] * z[i].re).sum(), (0..3).map(|i| b[i] * z[i].im).sum());
                        match crate::hyperbolic::poincare::from_klein(kq) {
                            Ok(p) if p.norm_sqr() < 1.0 && p.re.is_finite() && p.im.is_finite() => p,
                            _ => rep,
                        }
                    }
                    None => rep,
                };
                f0.push(q);
                slide.push(Slide::Free);
            }
            Role::Boundary => {
                let e = axes[v].ok_or_else(|| unsupported(format!("source boundary vertex {v} has no axis (not on a paired boundary loop)")))?;
                // twice: from a point far off the axis one projection resolves only ε e^d
                let q = project_to_axis(project_to_axis(rep, e), e);
                init_axis_gap = init_axis_gap.max(distance(rep, q));
                f0.push(q);
                slide.push(Slide::Axis(e));
            }
            Role::Landmark { h, s } => {
                let face = h.idx() / 3;
                let q = charts.side_point(h, s);
                let c = copy_in(face, phi[v] as usize).ok_or_else(|| unsupported(format!("source landmark copy {v}: its φ is not a corner of target face {face}")))?;
                f0.push(atlas.copy_point_to_chart(phi[v], c, q));
                slide.push(Slide::Fixed);
            }
        }
    }
    // sliding landmark lines (module doc, step 4): interior vertices of slit landmarks
    let mut lines: Vec<LandmarkLine> = Vec::new();
    let mut line_of: Vec<usize> = Vec::new();
    let mut lm_axis_gap = 0.0f64;
    if params.landmark_mode != LandmarkMode::Fixed {
        for (i, (ss, st)) in cut_s.landmarks.iter().zip(&cut_t.landmarks).enumerate() {
            let sig = &sigma0[i];
            let nv = ss.left_vertices.len();
            if !matches!(ss.kind, crate::topology::landmarks::LandmarkKind::Slit) || nv < 3 || st.left.is_empty() || st.left.len() != st.right.len() || sig.len() != nv || sig.windows(2).any(|w| !(w[1] > w[0])) {
                continue;
            }
            let len: Vec<[f64; 2]> = st.left.iter().zip(&st.right).map(|(&l, &r)| [ut.ricci.lengths.get(ht.edge(l)), ut.ricci.lengths.get(ht.edge(r))]).collect();
            if len.iter().any(|l| !(l[0] > 0.0 && l[1] > 0.0 && l[0].is_finite() && l[1].is_finite())) {
                return Err(unsupported(format!("landmark {}: a target landmark edge has a non-positive hyperbolic length", lm_s[i].label())));
            }
            let copies: Vec<[usize; 2]> = ss.left_vertices.iter().zip(&ss.right_vertices).map(|(l, r)| [l.idx(), r.idx()]).collect();
            let k = lines.len();
            for at in 1..nv - 1 {
                for side in 0..2 {
                    let c = copies[at][side];
                    let axis = axes[c].ok_or_else(|| unsupported(format!("landmark copy {c} has no axis (not on a paired boundary loop)")))?;
                    // start on the axis (the target point is on the lifted landmark geodesic
                    // up to the layout's rounding: measured)
                    let q = project_to_axis(project_to_axis(f0[c], axis), axis);
                    lm_axis_gap = lm_axis_gap.max(distance(f0[c], q));
                    f0[c] = q;
                    // orientation: the neighbour at the next larger σ, brought into this copy's
                    // frame along their source boundary edge, lies towards increasing σ
                    let hside = if side == 0 { ss.left.get(at) } else { ss.right.get(at) };
                    let nb = copies[at + 1][side];
                    let e = hside.map(|&h| &edges[hs.edge(h).idx()]).filter(|e| (e.v == c && e.w == nb) || (e.w == c && e.v == nb));
                    let Some(e) = e else {
                        return Err(unsupported(format!("landmark copy {c}: no source edge to its neighbour {nb} on the landmark side")));
                    };
                    let q = if e.v == c { super::newton::apply_compensated(&e.m, f0[nb]) } else { super::newton::apply_compensated(&e.minv, f0[nb]) };
                    let dir = super::newton::to_origin(f0[c], q);
                    let u = super::newton::axis_tangent(f0[c], axis);
                    let dot = dir.re * u.re + dir.im * u.im;
                    if !(dot.abs() > 0.0) {
                        return Err(unsupported(format!("landmark copy {c}: its neighbour's image is not along its axis (orientation undecided)")));
                    }
                    let sign = dot.signum();
                    slide[c] = Slide::Landmark { line: k, at, side, axis, sign };
                }
            }
            lines.push(LandmarkLine { len, sigma: sig.clone(), copies, seg: vec![None; nv] });
            line_of.push(i);
        }
        report.measure("landmark_initial_axis_gap", lm_axis_gap, "max hyperbolic distance of a sliding landmark copy's start (its arc-length partner in the target's charts) from the axis of its transferred landmark boundary class (it starts at its projection)");
    }
    report.measure("initial_axis_gap", init_axis_gap, "max hyperbolic distance of a sliding boundary vertex's initial lift rep(φ(v)) from the axis of its transferred boundary class (it starts at its projection)");
    report.time("initial", t0.elapsed().as_secs_f64());
    // 4. diffusion
    log::info!("register: harmonic map diffusion (Alg. 8)");
    let t0 = Instant::now();
    let f_start = f0.clone();
    let mut lines_run = if params.landmark_mode == LandmarkMode::Sliding { lines.clone() } else { Vec::new() };
    // (the planted defect: each copy slides on its own axis, untied)
    let slide_run: Vec<Slide> = match params.landmark_mode {
        LandmarkMode::UntiedPlanted => slide.iter().map(|s| if let Slide::Landmark { axis, .. } = *s { Slide::Axis(axis) } else { *s }).collect(),
        _ => slide.clone(),
    };
    let (tied_analysis, tied_pattern) = tied.map_or((None, None), |(a, p)| (Some(a), p));
    let d = diffuse_tied(hs, &tr, &edges, f0, params.tolerance, params.max_sweeps, &slide_run, &mut lines_run, tied_analysis, tied_pattern)?;
    report.time("diffusion", t0.elapsed().as_secs_f64());
    d.push_timings(&mut report);
    report.measure(
        "diffusion_prepared_analysis",
        if d.prepared_analysis { 1.0 } else { 0.0 },
        "1 when the tied Newton pattern's symbolic analysis built from the source cut beside the flows served the diffusion (its tie map was the diffusion's), 0 when the diffusion analysed its own",
    );
    {
        // the conditioning of the edge terms: the largest (det-normalised) holonomy entry and
        // the largest hyperbolic gap between the plain and the compensated application at the
        // final images (the rounding floor of one edge term in plain f64)
        let (mut big, mut gap) = (0.0f64, 0.0f64);
        for e in &edges {
            let s = e.m.det().abs().sqrt().max(f64::MIN_POSITIVE);
            big = big.max(e.m.entries().iter().map(|x| x.abs() / s).fold(0.0, f64::max));
            let g = distance(e.m.apply_c64(d.f[e.w]), super::newton::apply_compensated(&e.m, d.f[e.w]));
            if g.is_finite() {
                gap = gap.max(g);
            }
        }
        report.measure("holonomy_entry_max", big, "largest |entry| of an edge's transferred holonomy (det-normalised)");
        report.measure("holonomy_apply_rounding", gap, "max hyperbolic distance between an edge's holonomy applied in plain f64 and compensated, at the final images");
    }
    report.iterations = d.sweeps;
    report.residuals = d.displacement.clone();
    diffusion_checks(&mut report, &d, params.tolerance);
    // per sliding vertex its distance from the axis over the f64 resolution there: a point
    // within δ = 1 − |z| of the unit circle carries a hyperbolic rounding ~ε/δ
    let (mut axis_ratio, mut axis_gap, mut axis_at) = (0.0f64, 0.0f64, 0usize);
    for v in 0..hs.n_vertices() {
        if let Slide::Axis(e) | Slide::Landmark { axis: e, .. } = slide[v] {
            let g = distance(d.f[v], project_to_axis(d.f[v], e));
            let res = (1e-9f64).max(1e3 * f64::EPSILON / (1.0 - d.f[v].abs()));
            let r = if g.is_finite() { g / res } else { f64::INFINITY };
            if !(r <= axis_ratio) {
                (axis_ratio, axis_gap, axis_at) = (r, g, v);
            }
        }
    }
    report.push_check(
        Check::at_most(
            "registration_boundary_on_axis",
            axis_ratio,
            1.0,
            format!("max over sliding boundary vertices and landmark copies of (hyperbolic distance from the axis of its target boundary class) / max(1e-9, 1e3 ε/δ), δ = 1 − |f(v)|; worst vertex {axis_at}: distance {axis_gap:.3e}"),
        )
        .because("each update is exp along the axis tangent, so the image stays on the geodesic up to rounding; near the circle the disk coordinates resolve ε/δ only, so the bound is 1e3 × that resolution (floor 1e-9), far below an edge (≥ 1e-3 hyperbolic)"),
    );
    if !lines.is_empty() {
        landmark_slide_checks(&mut report, &cut_t, &line_of, &lines, &lines_run, &slide, &edges, &f_start, &d.f, &mut roles, params)?;
    }
    // 5. locate
    log::info!("register: locating the images, certificates");
    let t0 = Instant::now();
    let mut rep_face = vec![usize::MAX; ht.n_vertices()];
    for (f, tri) in sliced.triangles.iter().enumerate() {
        for &s in tri {
            let u = sliced.to_original[s as usize].idx();
            if cover.rep[u] == s && rep_face[u] == usize::MAX {
                rep_face[u] = f;
            }
        }
    }
    let max_steps = 4 * ht.n_faces() + 100;
    // per vertex (in parallel: each depends on its own image only) its face, weights, residual
    // over the bound, δ and agreement row; then reduced in vertex order (the first error, the
    // worst residual): the same result with any number of threads
    let located: Vec<Result<(usize, [f64; 3], Option<(f64, f64, verify::registration::LocateAgreementRow)>), RegisterError>> = {
        use rayon::prelude::*;
        d.f.par_iter().enumerate().with_min_len(256).map(|(v, &g)| -> Result<_, RegisterError> {
            if let Role::Landmark { h, s } = roles[v] {
                let (face, k) = (h.idx() / 3, h.idx() % 3);
                let mut b = [0.0; 3];
                b[k] = 1.0 - s;
                b[(k + 1) % 3] = s;
                return Ok((face, b, None));
            }
            // the weights are Klein barycentrics in the face's chart *moved so that the corners'
            // centroid is at the origin*: near the unit circle the Klein model resolves a point only
            // to ε/δ_K, δ_K = 1 − |k| = (1 − |z|)²/(1 + |z|²) (conte69's cut cortex: an image 1.75e-7
            // from the point its unmoved Klein weights reconstructed), while near the origin the
            // two models agree to first order; the move costs the Poincaré chart's own ε/δ.
            // Returns the weights, the residual in units of its bound, and δ.
            let weigh = |corners0: [C64; 3], z0: C64| -> ([f64; 3], f64, f64) {
                let centre = (corners0[0] + corners0[1] + corners0[2]).scale(1.0 / 3.0);
                let (corners, z) = match Mobius::disk_automorphism(0.0, centre) {
                    Ok(m) => (corners0.map(|w| m.apply_c64(w)), m.apply_c64(z0)),
                    Err(_) => (corners0, z0),
                };
                let kc = corners.map(to_klein);
                let b = barycentric(kc, to_klein(z));
                // the point the (face, weights) reconstructs, against the image
                let kr = kc[0].scale(b[0]) + kc[1].scale(b[1]) + kc[2].scale(b[2]);
                let zr = kr.scale(1.0 / (1.0 + (1.0 - kr.norm_sqr()).max(0.0).sqrt()));
                let r = distance(zr, z);
                let delta = 1.0 - z0.abs();
                let res = (1e-7f64).max(1e3 * f64::EPSILON / delta.max(f64::MIN_POSITIVE));
                (b, if r.is_finite() { r / res } else { f64::INFINITY }, delta)
            };
            // in the root frame (the charts' frame) from the domain, as for closed surfaces; where
            // that chart does not resolve the point (its residual over the bound: root-frame
            // charts with entries ~1e6 near the circle, conte69 with 10 slits), in the atlas: a walk
            // from φ(v) with the faces placed in chart φ(v) (module doc of [`super::atlas`]), kept
            // when its residual is smaller
            let p = atlas.from_chart(phi[v], g);
            let start = rep_face.get(phi[v] as usize).copied().filter(|&f| f != usize::MAX);
            let root = locate_image(&charts, start, p, max_steps).map(|((face, chart), _)| {
                let corners0 = [charts.poincare(face, 0), charts.poincare(face, 1), charts.poincare(face, 2)];
                let z0 = chart.inverse().apply_c64(p);
                (face, weigh(corners0, z0))
            });
            // the walk in chart φ(v) always runs: it is the fallback, and the independent
            // second locate of `registration_locate_chart_agreement`
            let in_atlas = atlas.locate_in_chart(ht, phi[v], g, 2000).map(|(face, c)| (face, weigh(c, g)));
            let (face, (b, r, delta)) = match root {
                Ok(x) if x.1 .1 <= 1.0 => x,
                Ok(x) => match in_atlas {
                    Some(y) if y.1 .1 < x.1 .1 => y,
                    _ => x,
                },
                Err(e) => in_atlas.ok_or_else(|| RegisterError::Stage {
                    stage: "locate",
                    source: Box::new(crate::Error::Register(unsupported(format!("source vertex {v}: {e}")))),
                })?,
            };
            let row = verify::registration::LocateAgreementRow {
                vertex: v,
                located_face: face,
                chart_face: in_atlas.map(|(f2, (b2, _, _))| (f2, b2[0].min(b2[1]).min(b2[2]))),
            };
            Ok((face, b, Some((r, delta, row))))
        }).collect()
    };
    let mut cut_face = Vec::with_capacity(hs.n_vertices());
    let mut cut_bary = Vec::with_capacity(hs.n_vertices());
    let (mut locate_res, mut locate_at, mut locate_delta) = (0.0f64, 0usize, 1.0f64);
    let mut agreement = Vec::with_capacity(hs.n_vertices());
    for (v, x) in located.into_iter().enumerate() {
        let (face, b, rest) = x?;
        if let Some((r, delta, row)) = rest {
            agreement.push(row);
            if !(r <= locate_res) {
                locate_res = r;
                locate_at = v;
                locate_delta = delta;
            }
        }
        cut_face.push(face);
        cut_bary.push(b);
    }
    report.push_check(
        Check::at_most(
            "registration_locate_residual",
            locate_res,
            1.0,
            format!("max over located images of (hyperbolic distance to the point its (face, Klein weights) reconstructs) / max(1e-7, 1e3 ε/δ), δ = 1 − |z| in the face's chart; worst source cut vertex {locate_at} (δ = {locate_delta:.3e}); weights: Klein barycentrics in the face's chart moved to its corners' centroid"),
        )
        .because("the face is found by exact orientation, so only the clamping of the weights of a point on a side remains (rounding, ε/δ near the circle); the bound is far below an edge and catches a point located outside its face"),
    );
    report.push_check(verify::registration::locate_agreement_check(&agreement));
    report.time("locate", t0.elapsed().as_secs_f64());
    // 6. evaluation
    let t0 = Instant::now();
    let ev = evaluate_map(hs, &tr, &d.f, &kw, &areas, &angles, tareas.iter().sum(), true)?;
    push_evaluation(
        &mut report,
        &ev,
        params.tolerance,
        true,
        "at interior vertices, at a Newton fixed point |r_v|/Σk ≤ |δ_v| + max_w|δ_w| ≤ 2 × the last displacement (< tolerance); ×2 margin, floor 1e-11",
    );
    // 7. the map per original source vertex (target faces in the target file's numbering)
    let n0 = source.n_vertices();
    let mut first_copy = vec![usize::MAX; n0];
    for c in 0..hs.n_vertices() {
        let o = trim_s.to_original[cut_s.to_original[c].idx()].idx();
        if first_copy[o] == usize::MAX {
            first_copy[o] = c;
        }
    }
    let mut target_face = Vec::with_capacity(n0);
    let mut bary = Vec::with_capacity(n0);
    for o in 0..n0 {
        match first_copy[o] {
            usize::MAX => {
                target_face.push(eu.map.target_face[o]);
                bary.push(eu.map.barycentric[o]);
            }
            c => {
                target_face.push(trim_t.faces[cut_face[c]].0);
                bary.push(cut_bary[c]);
            }
        }
    }
    // ear vertices: an image orienting their face (module doc of [`super::ears`]), checked
    let has_image: Vec<bool> = first_copy.iter().map(|&c| c != usize::MAX).collect();
    let ears = super::ears::place_ear_images(source.triangles(), &trim_s.removed_faces, &has_image, &mut target_face, &mut bary, target.positions(), target.triangles());
    report.push_check(
        Check::at_most(
            "registration_ear_faces_oriented",
            ears.flipped as f64,
            0.0,
            format!(
                "{} trimmed source ear faces; {} ear vertices placed, {} kept at the Euclidean image; first non-positive ear face {:?}",
                trim_s.removed_faces.len(),
                ears.placed,
                ears.kept_euclidean,
                ears.first_flipped
            ),
        )
        .because("the ear faces are outside the hyperbolic certificate; each ear vertex's image is chosen so that its face's piecewise-linear image is positively oriented in the target face planes (exact orient2d), so any non-positive ear face is a fold of the written MAP"),
    );
    // landmark mismatch (3D) and copies agreeing
    let tp = target.positions();
    let ttri = target.triangles();
    let point3 = |face: usize, b: [f64; 3]| -> [f64; 3] {
        let t = ttri[face];
        [0, 1, 2].map(|i| b[0] * tp[t[0] as usize][i] + b[1] * tp[t[1] as usize][i] + b[2] * tp[t[2] as usize][i])
    };
    let diag = bbox_diagonal(tp);
    let mut mismatch = Vec::new();
    let mut copy_gap = 0.0f64;
    for (i, side) in cut_s.landmarks.iter().enumerate() {
        let pts: Vec<[f64; 3]> = params.landmarks_tgt[pairs[i].1].vertices.iter().map(|v| tp[v.idx()]).collect();
        let closed = matches!(params.landmarks_tgt[pairs[i].1].kind, crate::topology::landmarks::LandmarkKind::Loop);
        for (&cl, &cr) in side.left_vertices.iter().zip(&side.right_vertices) {
            let pl = point3(trim_t.faces[cut_face[cl.idx()]].idx(), cut_bary[cl.idx()]);
            let pr = point3(trim_t.faces[cut_face[cr.idx()]].idx(), cut_bary[cr.idx()]);
            mismatch.push(polyline_distance(pl, &pts, closed) / diag);
            copy_gap = copy_gap.max(dist3(pl, pr) / diag);
        }
    }
    let lm_mismatch = mismatch.iter().copied().fold(0.0f64, f64::max);
    report.push_check(verify::registration::landmark_check(&mismatch, LANDMARK_TOLERANCE));
    report.push_check(
        Check::at_most("registration_landmark_copies_agree", copy_gap, LANDMARK_TOLERANCE, "max 3D distance between the images of the two cut copies of one source landmark vertex, / target bbox diagonal")
            .because("the cut duplicates each landmark vertex; both copies must land on the same target point (the map is continuous across the landmark): written on the same target edge at the same arc-length fraction, so only rounding remains"),
    );
    report.measure("landmark_mismatch", lm_mismatch, "max distance of a landmark vertex's image from its target landmark polyline / target bbox diagonal");
    let mut dk: Vec<f64> = (0..n0)
        .map(|v| {
            let (t, b) = (ttri[target_face[v] as usize], bary[v]);
            (ks[v] - (b[0] * kt[t[0] as usize] + b[1] * kt[t[1] as usize] + b[2] * kt[t[2] as usize])).abs()
        })
        .collect();
    dk.sort_by(f64::total_cmp);
    report.measure("curvature_difference_mean", dk.iter().sum::<f64>() / dk.len().max(1) as f64, "mean |K̂_src(v) − K̂_tgt(f(v))| (3D, normalised)");
    report.time("verify", t0.elapsed().as_secs_f64());
    // (its curvatures, computed in the target's branch)
    report.time("verify_curvatures", t_curvatures);
    report.time("total", t_all.elapsed().as_secs_f64());
    let mut r = rep_s;
    r.algorithm = format!("{} (cut source)", r.algorithm);
    report.push_stage(r);
    let mut r = rep_t;
    r.algorithm = format!("{} (cut target)", r.algorithm);
    report.push_stage(r);
    let mut r = eu.report.clone();
    r.algorithm = format!("{} (initial correspondence and baseline)", r.algorithm);
    report.push_stage(r);
    let reg = Registration {
        // cross ratios are degenerate (0, 1 or ∞) for images on target edges and corners —
        // every landmark image and many boundary ones — so this map carries none: the
        // (face, barycentric) pair is the representation
        map: SurfaceMap { target_face, barycentric: bary, cross_ratio: None },
        method: Method::Hyperbolic,
        energy: d.energy,
        sweeps: d.sweeps,
        // the certificate's flips and the ear faces not positively oriented
        flipped_faces: ev.flipped_faces + ears.flipped,
        flipped_area_ratio: ev.flipped_area_ratio,
        landmark_mismatch: lm_mismatch,
        bijective: ev.bijective_with_boundary(),
        report: report.clone(),
    };
    report.gate(reg, params.policy).map_err(RegisterError::CheckFailed)
}

/// Hyperbolic arclength of side `side` (0 left, 1 right) of a landmark line at `σ`, from the
/// tip `σ = 0` ([`LandmarkLine`]: piecewise linear, slope `len[j][side]` on target edge `j`).
fn arclength(line: &LandmarkLine, side: usize, sigma: f64) -> f64 {
    let j = line.edge_of(sigma);
    line.len[..j].iter().map(|l| l[side]).sum::<f64>() + (sigma - j as f64) * line.len[j][side]
}

/// The inverse of [`arclength`] (clamped to `[0, m]`).
fn sigma_of(line: &LandmarkLine, side: usize, a: f64) -> f64 {
    let mut acc = 0.0;
    for (j, l) in line.len.iter().enumerate() {
        if a <= acc + l[side] || j + 1 == line.len.len() {
            return (j as f64 + (a - acc) / l[side]).clamp(0.0, line.len.len() as f64);
        }
        acc += l[side];
    }
    0.0
}

/// The landmark slide's checks (module doc, step 4) and the final target point of each sliding
/// copy into `roles` (half-edge of the cut target's landmark side and fraction from its tail):
/// * `registration_landmark_on_parameter`: per sliding copy, its signed hyperbolic
///   displacement along its axis from its start against the arclength change `a(σ) − a(σ₀)`
///   its line's `σ` says (the image is where its (edge, fraction) puts it);
/// * `registration_landmark_slide_stationary` ([`verify::registration::landmark_slide_check`]).
///
/// With [`LandmarkMode::UntiedPlanted`] (`lines_run` empty) each copy's `σ` is read back from
/// its own displacement (the planted defect: the copies then disagree).
#[allow(clippy::too_many_arguments)]
fn landmark_slide_checks(
    report: &mut Report,
    cut_t: &LandmarkCut,
    line_of: &[usize],
    lines0: &[LandmarkLine],
    lines_run: &[LandmarkLine],
    slide: &[Slide],
    edges: &[super::newton::Edge],
    f_start: &[C64],
    f: &[C64],
    roles: &mut [Role],
    params: &RegisterParams,
) -> Result<(), RegisterError> {
    let mut rows = Vec::new();
    let mut moved = 0.0f64;
    for (k, ln0) in lines0.iter().enumerate() {
        let st = &cut_t.landmarks[line_of[k]];
        for at in 1..ln0.sigma.len() - 1 {
            for side in 0..2 {
                let c = ln0.copies[at][side];
                let Slide::Landmark { axis, sign, .. } = slide[c] else { continue };
                let u = super::newton::axis_tangent(f_start[c], axis).scale(sign);
                let w = super::newton::to_origin(f_start[c], f[c]);
                let disp = distance(f_start[c], f[c]) * if w.re * u.re + w.im * u.im < 0.0 { -1.0 } else { 1.0 };
                let a0 = arclength(ln0, side, ln0.sigma[at]);
                let sigma = match lines_run.get(k) {
                    Some(ln) => {
                        let want = arclength(ln, side, ln.sigma[at]) - a0;
                        let res = (1e-9f64).max(1e3 * f64::EPSILON / (1.0 - f[c].abs()).max(f64::MIN_POSITIVE));
                        rows.push(verify::registration::LandmarkParameterRow { copy: c, displacement: disp, arclength_change: want, resolution: res });
                        ln.sigma[at]
                    }
                    None => sigma_of(ln0, side, a0 + disp),
                };
                moved = moved.max((sigma - ln0.sigma[at]).abs());
                let j = ln0.edge_of(sigma);
                let lam = sigma - j as f64;
                roles[c] = if side == 0 { Role::Landmark { h: st.left[j], s: lam } } else { Role::Landmark { h: st.right[j], s: 1.0 - lam } };
            }
        }
    }
    report.measure("landmark_slide_max", moved, "largest |σ − σ₀| of a sliding landmark vertex from its arc-length partner, in target landmark edges");
    if lines_run.is_empty() {
        return Ok(());
    }
    report.push_check(verify::registration::landmark_parameter_check(&rows));
    let stationarity = super::newton::landmark_stationarity(edges, f, slide, lines_run)?;
    report.push_check(verify::registration::landmark_slide_check(&stationarity, 4.0 * params.tolerance.max(1e-11)));
    Ok(())
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The bounding-box diagonal ([`super::euclidean::bbox_diagonal`]), kept positive (a divisor).
fn bbox_diagonal(p: &[[f64; 3]]) -> f64 {
    super::euclidean::bbox_diagonal(p).max(f64::MIN_POSITIVE)
}

/// Distance of `p` from the polyline `pts` (closed: with the closing segment).
fn polyline_distance(p: [f64; 3], pts: &[[f64; 3]], closed: bool) -> f64 {
    let seg = |a: [f64; 3], b: [f64; 3]| {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
        let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let t = if dd > 0.0 { ((w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / dd).clamp(0.0, 1.0) } else { 0.0 };
        dist3(p, [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]])
    };
    let mut best = pts.first().map(|&a| dist3(p, a)).unwrap_or(f64::INFINITY);
    for w in pts.windows(2) {
        best = best.min(seg(w[0], w[1]));
    }
    if closed && pts.len() > 2 {
        best = best.min(seg(pts[pts.len() - 1], pts[0]));
    }
    best
}

/// The paired boundary loops `(name, source loop, target loop, is an original boundary)`:
/// each landmark's sides in order, then the original boundary loops by order.
fn boundary_pairs(cut_s: &LandmarkCut, cut_t: &LandmarkCut) -> Vec<(String, usize, usize, bool)> {
    let mut out = Vec::new();
    for (a, b) in cut_s.landmarks.iter().zip(&cut_t.landmarks) {
        for (k, (x, y)) in a.boundaries.iter().zip(&b.boundaries).enumerate() {
            let name = a.name.clone().unwrap_or_else(|| format!("line {}", a.line));
            out.push((format!("landmark {name} side {k}"), x.loop_index, y.loop_index, false));
        }
    }
    for (k, (&x, &y)) in cut_s.original_boundaries.iter().zip(&cut_t.original_boundaries).enumerate() {
        out.push((format!("original boundary {k}"), x, y, true));
    }
    out
}

/// Per source cut vertex its [`Role`] (landmark copies get their fixed target point).
#[allow(clippy::too_many_arguments)]
fn source_roles(
    cut_s: &LandmarkCut,
    cut_t: &LandmarkCut,
    lm_s: &[Landmark],
    lm_t: &[Landmark],
    hs0: &HalfEdgeMesh,
    ht0: &HalfEdgeMesh,
    ls0: &EdgeLengths,
    lt0: &EdgeLengths,
) -> Result<(Vec<Role>, Vec<Vec<f64>>), RegisterError> {
    let hs = &cut_s.mesh;
    let mut sigma = Vec::with_capacity(cut_s.landmarks.len());
    let mut roles: Vec<Role> = (0..hs.n_vertices()).map(|v| if hs.is_boundary_vertex(VertexId::from_idx(v)) { Role::Boundary } else { Role::Interior }).collect();
    for (i, (ss, st)) in cut_s.landmarks.iter().zip(&cut_t.landmarks).enumerate() {
        let corr = arc_length_correspondence(&lm_s[i], hs0, ls0, &lm_t[i], ht0, lt0)?;
        sigma.push(corr.iter().map(|cp| cp.segment as f64 + cp.t).collect());
        for (j, cp) in corr.iter().enumerate() {
            let seg = cp.segment;
            let (hl, hr) = match (st.left.get(seg), st.right.get(seg)) {
                (Some(&l), Some(&r)) => (l, r),
                _ => return Err(RegisterError::Correspondence(format!("landmark {}: segment {seg} has no side on the cut target", lm_s[i].label()))),
            };
            roles[ss.left_vertices[j].idx()] = Role::Landmark { h: hl, s: cp.t };
            if ss.right_vertices[j] != ss.left_vertices[j] {
                // right[seg] runs v_{seg+1}'' → v_seg''
                roles[ss.right_vertices[j].idx()] = Role::Landmark { h: hr, s: 1.0 - cp.t };
            }
        }
    }
    Ok((roles, sigma))
}

/// `φ`: per source cut vertex a target cut vertex (module doc, step 3).
fn initial_phi(
    cut_s: &LandmarkCut,
    cut_t: &LandmarkCut,
    trim_s: &crate::topology::landmark_cut::TrimmedEars,
    trim_t: &crate::topology::landmark_cut::TrimmedEars,
    eu: &SurfaceMap,
    roles: &[Role],
    target_tris: &[[u32; 3]],
    target_pos: &[[f64; 3]],
) -> Result<(Vec<u32>, Vec<Option<(u32, u8, [f64; 3])>>), RegisterError> {
    let ht = &cut_t.mesh;
    // original target face → trimmed (= cut) face; trimmed target vertex → its first cut copy
    let nf0 = trim_t.faces.iter().map(|f| f.idx() + 1).max().unwrap_or(0).max(trim_t.removed_faces.iter().map(|f| f.idx() + 1).max().unwrap_or(0));
    let mut face_of = vec![usize::MAX; nf0];
    for (i, f) in trim_t.faces.iter().enumerate() {
        face_of[f.idx()] = i;
    }
    let nv0 = trim_t.to_original.iter().map(|v| v.idx() + 1).max().unwrap_or(0);
    let mut trimmed_of = vec![usize::MAX; nv0.max(1)];
    for (i, v) in trim_t.to_original.iter().enumerate() {
        trimmed_of[v.idx()] = i;
    }
    let mut cut_copy = vec![usize::MAX; trim_t.mesh.n_vertices()];
    for (c, v) in cut_t.to_original.iter().enumerate() {
        if cut_copy[v.idx()] == usize::MAX {
            cut_copy[v.idx()] = c;
        }
    }
    let t_original_boundary: Vec<bool> = {
        let mut b = vec![false; ht.n_vertices()];
        for &l in &cut_t.original_boundaries {
            for &h in &ht.boundary_loops()[l] {
                b[ht.tail(h).idx()] = true;
            }
        }
        b
    };
    let mut phi = Vec::with_capacity(cut_s.mesh.n_vertices());
    let mut point = vec![None; cut_s.mesh.n_vertices()];
    for (c, role) in roles.iter().enumerate() {
        if let Role::Landmark { h, s } = *role {
            phi.push(if s < 0.5 { ht.tail(h).0 } else { ht.head(h).0 });
            continue;
        }
        let o = trim_s.to_original[cut_s.to_original[c].idx()].idx();
        let (f0, b) = (eu.target_face[o] as usize, eu.barycentric[o]);
        let pick = match face_of.get(f0).copied().filter(|&f| f != usize::MAX) {
            Some(f) => {
                let tri = cut_t.triangles[f];
                let want_boundary = matches!(role, Role::Boundary);
                let mut order = [0usize, 1, 2];
                order.sort_by(|&a, &b2| b[b2].total_cmp(&b[a]));
                let best = if want_boundary { order.iter().copied().find(|&k| t_original_boundary[tri[k] as usize]) } else { None };
                let k = best.unwrap_or(order[0]);
                point[c] = Some((f as u32, k as u8, b));
                tri[k]
            }
            None => {
                // an ear face of the target: its kept corner of largest weight (never a
                // landmark vertex: ears are on the original boundary)
                let tri = target_tris.get(f0).copied().ok_or_else(|| RegisterError::Correspondence(format!("source vertex {o}: Euclidean image face {f0} is not a target face")))?;
                let mut order = [0usize, 1, 2];
                order.sort_by(|&a, &b2| b[b2].total_cmp(&b[a]));
                let kept = order.iter().find_map(|&k| trimmed_of.get(tri[k] as usize).copied().filter(|&t| t != usize::MAX));
                // (trimming cascades: when no corner is kept, the kept target vertex nearest in
                // 3D to the Euclidean image point)
                let kept = kept.or_else(|| {
                    let q = [0, 1, 2].map(|i| (0..3).map(|k| b[k] * target_pos[tri[k] as usize][i]).sum::<f64>());
                    trim_t.to_original.iter().enumerate().map(|(t, v)| (t, dist3(q, target_pos[v.idx()]))).min_by(|x, y| x.1.total_cmp(&y.1)).map(|x| x.0)
                });
                match kept.and_then(|t| cut_copy.get(t).copied()).filter(|&c| c != usize::MAX) {
                    Some(c) => c as u32,
                    None => return Err(RegisterError::Correspondence(format!("source vertex {o}: its Euclidean image face {f0} (a target ear) has no kept corner"))),
                }
            }
        };
        phi.push(pick);
    }
    Ok((phi, point))
}

//! Uniformization by topology with the discrete Ricci flow (dissertation §3.5, §4.4.2,
//! Thm. 2.34 / 4.6): a conformal (same circle-packing weights η) metric of constant
//! curvature.
//!
//! | surface                         | geometry | targets                                         |
//! |---------------------------------|----------|-------------------------------------------------|
//! | closed, genus 0                 | S²       | `K = 0` everywhere, area 4π (see below)          |
//! | closed, genus 1                 | E²       | `K = 0` everywhere                               |
//! | closed, genus g ≥ 2             | H²       | `K = 0` everywhere, area `4π(g − 1)`             |
//! | boundary, χ < 0                 | H²       | interior `K = 0`, geodesic boundary `k_g = 0`    |
//! | boundary, χ = 0 (annulus)       | E²       | interior `K = 0`, geodesic boundary `k_g = 0`    |
//! | boundary, χ = 1 (disk)          | E²       | interior `K = 0`, boundary as [`UniformizeParams::disk_boundary`] |
//!
//! **Genus 0** uses the Euclidean flow instead of the spherical one (whose Hessian is
//! indefinite and, at the solution, singular along the 3-dimensional Möbius orbit): one face
//! `f0 = (a, b, c)` is removed, which leaves a disk whose boundary has the three vertices
//! `a, b, c` only. The flat metric with interior `K = 0` and boundary geodesic curvature
//! `π − θ_v(f0)` (`θ(f0)` the input angles of `f0`, summing to π) makes the disk a straight
//! triangle with the same three side lengths as `f0` — so `f0` fits as the outer face. The
//! flat circle pattern (centres from an isometric layout, radii `e^u`) is mapped to the unit
//! sphere by inverse stereographic projection; Möbius maps preserve the inversive distances
//! η, so the spherical circles form an S² circle-packing metric with the *same* η on every
//! edge (including those of `f0`), i.e. the spherical metric is discrete-conformal to the
//! input. Its curvature vanishes at every vertex because the spherical centres are the
//! vertices of a geodesic triangulation of S² (checked: no flipped triangle, total area 4π).
//! The Möbius normalization: the layout's vertex centroid goes to the north pole and the
//! median distance from it to the equator.
use super::circle_packing::{u_from_radius, PackingScheme};
use super::flow::{
    evaluate_packing, final_checks, ricci_flow, BoundaryTarget, InitialScale, LineSearch, Method, RicciError,
    RicciParams, RicciResult, Targets,
};
use super::fuchsian::{deck_group, DeckGroup, FuchsianError, FuchsianParams};
use super::layout::{layout, Layout, LayoutError, LayoutParams};
use crate::hyperbolic::cosine_law::{self, Geometry};
use crate::metric::EdgeLengths;
use crate::report::{Check, Report};
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::VecDeque;
use std::f64::consts::PI;
use thiserror::Error;

/// Parameters of [`uniformize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformizeParams {
    /// Circle-packing model (default: inversive distance, which reproduces the input lengths).
    pub model: PackingScheme,
    /// Curvature tolerance of the flow (radians).
    pub tol: f64,
    /// Newton iteration cap.
    pub max_iterations: usize,
    /// Line-search parameters.
    pub line_search: LineSearch,
    /// Boundary condition for topological disks (default: free boundary, `u` fixed).
    pub disk_boundary: BoundaryTarget,
    /// Tolerance on the spherical curvature of the genus-0 result (radians); it absorbs the
    /// rounding of the planar layout that positions the circles.
    pub sphere_tol: f64,
    /// Model to retry with when the inversive-distance flow fails to converge (a face
    /// degenerates, the line search stalls, the iteration cap is reached or the Newton system
    /// fails): inversive distances far from 1 (meshes with slivers) can make the conformal
    /// class unrealizable or the energy non-convex, while Thurston's packings (η ∈ [0, 1])
    /// always satisfy the triangle inequality and have a convex energy. The retry is noted in
    /// the report (and the result's `model` says which model was used); `None` disables it.
    pub fallback_model: Option<PackingScheme>,
    /// What a failed check does (see [`crate::report`]); the verdict covers every check of
    /// the run: the flow, and with [`UniformizeParams::with_layout`] the layout and the deck
    /// group (nested stages of [`Uniformization::report`]).
    pub policy: crate::report::CheckPolicy,
    /// Surfaces other than genus 0: lay out the fundamental domain
    /// ([`crate::ricci::layout::layout`], tree root [`crate::topology::tree_cotree::central_root_in`]:
    /// [`crate::topology::tree_cotree::central_root`], or on a genus-0 surface with several
    /// boundary loops the centre of its comb-cut domain, stage `root_choice` in the timings)
    /// and build its deck group ([`crate::ricci::fuchsian::deck_group`]) after the flow
    /// (default `true`). Their checks gate the result like the flow's. H²: when the relation's
    /// condition exceeds [`ROOT_SEARCH_CONDITION`], [`ROOT_CANDIDATES`] more base points are
    /// tried (stage `root_search` in the timings, noted in the report) and the layout with the
    /// smallest first-order error bound `condition × edge mismatch` is kept.
    pub with_layout: bool,
    /// [`RicciParams::stale_factor_solves`] for the flows (default `false`).
    pub stale_factor_solves: bool,
}

impl Default for UniformizeParams {
    fn default() -> Self {
        UniformizeParams {
            model: PackingScheme::InversiveDistance,
            tol: 1e-11,
            max_iterations: 200,
            line_search: LineSearch::default(),
            disk_boundary: BoundaryTarget::Free,
            sphere_tol: 1e-9,
            fallback_model: Some(PackingScheme::Thurston),
            policy: crate::report::CheckPolicy::Gate,
            with_layout: true,
            stale_factor_solves: false,
        }
    }
}

/// Why uniformization failed.
#[derive(Debug, Error)]
pub enum UniformizeError {
    /// A check of the result failed: the full report and the result (see
    /// [`crate::report`] for the policy; `CheckPolicy::Lenient` returns `Ok` instead).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// The Ricci flow failed (the error names the elements).
    #[error(transparent)]
    Ricci(#[from] RicciError),
    /// The mesh is not a connected surface.
    #[error("the mesh has {components} connected components; uniformization needs a connected surface")]
    Disconnected {
        /// Number of components.
        components: usize,
    },
    /// The genus-0 construction failed (names the element).
    #[error("sphere construction: {0}")]
    Sphere(String),
    /// Building an auxiliary mesh failed.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// A metric array is inconsistent with the mesh.
    #[error(transparent)]
    Metric(#[from] crate::metric::MetricError),
    /// The layout of the fundamental domain failed (not a check: a typed error naming the
    /// element; failed layout checks are [`UniformizeError::CheckFailed`]).
    #[error("layout: {0}")]
    Layout(#[from] LayoutError),
    /// The deck group could not be built (typed error; failed checks are
    /// [`UniformizeError::CheckFailed`]).
    #[error("deck group: {0}")]
    DeckGroup(#[from] FuchsianError),
}

/// The spherical realization of a genus-0 surface.
#[derive(Debug, Clone)]
pub struct SphereEmbedding {
    /// Spherical circle centre of every vertex on the unit sphere (input vertex order).
    pub positions: Vec<[f64; 3]>,
    /// The face removed for the Euclidean flow (it contains the south pole).
    pub removed_face: usize,
    /// Planar circle centres after the Möbius normalization (the flat layout of the disk).
    pub plane: Vec<[f64; 2]>,
    /// `max_e |geodesic distance of the centres − l_e| / l_e`: agreement of the embedding with
    /// the spherical packing metric.
    pub layout_consistency: f64,
}

/// A uniformized surface.
#[derive(Debug, Clone)]
pub struct Uniformization {
    /// The constant-curvature geometry.
    pub geometry: Geometry,
    /// Genus.
    pub genus: usize,
    /// Number of boundary loops.
    pub boundary_loops: usize,
    /// The final metric (for genus 0 the spherical packing metric on the whole mesh, with the
    /// report of the Euclidean flow and the spherical checks).
    pub ricci: RicciResult,
    /// Genus 0 only: the spherical embedding.
    pub sphere: Option<SphereEmbedding>,
    /// Other surfaces with [`UniformizeParams::with_layout`]: the isometric layout of the
    /// fundamental domain.
    pub layout: Option<Layout>,
    /// With the layout: the deck group (side pairings, generators, relation).
    pub group: Option<DeckGroup>,
    /// The whole run: stages `flow` (= `ricci.report`), `layout`, `deck_group` (when run),
    /// `timings` in seconds per stage (`flow`, `layout`, `deck_group`, and `root_search` when
    /// the base-point search ran). Its verdict
    /// (`all_passed`) covers every check of the run.
    pub report: Report,
}

/// Uniformize `mesh` with metric `lengths` according to its topology (see the module doc):
/// Ricci flow (dissertation §3.5, Alg. 2) to constant curvature with the targets of the table;
/// then (genus ≥ 1 and surfaces with boundary, [`UniformizeParams::with_layout`]) the
/// isometric layout of the fundamental domain and its deck group (§3.1). The result's
/// [`Uniformization::report`] nests the three reports as stages; any failed check among them
/// is [`UniformizeError::CheckFailed`] carrying that report and the [`Uniformization`]
/// (unless `params.policy` is lenient).
pub fn uniformize(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &UniformizeParams,
) -> Result<Uniformization, UniformizeError> {
    lengths.check_mesh(mesh)?;
    if mesh.n_components() != 1 {
        return Err(UniformizeError::Disconnected { components: mesh.n_components() });
    }
    let chi = mesh.euler_characteristic();
    let b = mesh.boundary_loops().len();
    let genus = mesh.genus().unwrap_or(0);
    let flow_params = |geometry| RicciParams {
        geometry,
        model: params.model,
        method: Method::Newton,
        tol: params.tol,
        max_iterations: params.max_iterations,
        line_search: params.line_search,
        initial_scale: InitialScale::MatchTargetArea,
        policy: params.policy,
        stale_factor_solves: params.stale_factor_solves,
    };
    let (geometry, targets) = if b == 0 {
        match genus {
            0 => {
                let t = std::time::Instant::now();
                let mut r = uniformize_sphere(mesh, lengths, params, &flow_params(Geometry::Euclidean));
                let secs = t.elapsed().as_secs_f64();
                match &mut r {
                    Ok(u) => u.report.time("flow", secs),
                    Err(UniformizeError::CheckFailed(f)) => f.report.time("flow", secs),
                    Err(_) => {}
                }
                return r;
            }
            1 => (Geometry::Euclidean, Targets::uniform(mesh, 0.0, BoundaryTarget::GeodesicCurvature(0.0))),
            _ => (Geometry::Hyperbolic, Targets::uniform(mesh, 0.0, BoundaryTarget::GeodesicCurvature(0.0))),
        }
    } else if chi < 0 {
        (Geometry::Hyperbolic, Targets::uniform(mesh, 0.0, BoundaryTarget::GeodesicCurvature(0.0)))
    } else if chi == 0 {
        (Geometry::Euclidean, Targets::uniform(mesh, 0.0, BoundaryTarget::GeodesicCurvature(0.0)))
    } else {
        (Geometry::Euclidean, Targets::uniform(mesh, 0.0, params.disk_boundary))
    };
    let t = std::time::Instant::now();
    let mut ricci = flow_with_fallback(mesh, lengths, &targets, &flow_params(geometry), params.fallback_model)?;
    if params.with_layout {
        ricci = polish(mesh, ricci, &targets, &flow_params(geometry));
    }
    let mut report = Report::new("uniformize");
    report.time("flow", t.elapsed().as_secs_f64());
    report.push_stage(ricci.report.clone());
    let (mut lay_out, mut group) = (None, None);
    if params.with_layout {
        // run leniently: their checks are gated below, with the flow's, by the caller's policy
        let lp = |root| LayoutParams { root: Some(root), policy: crate::report::CheckPolicy::Lenient, ..Default::default() };
        let fp = FuchsianParams { policy: crate::report::CheckPolicy::Lenient, ..Default::default() };
        // genus 0 with several boundary loops: central in the (comb-cut) domain for the final
        // metric; every other surface: `central_root` as before
        log::info!("uniformize: layout of the fundamental domain and deck group ({} vertices)", mesh.n_vertices());
        let root0 = report.timed("root_choice", || crate::topology::tree_cotree::central_root_in(mesh, ricci.lengths.as_slice()));
        let (lay, lrep) = report.timed("layout", || layout(mesh, ricci.lengths.as_slice(), geometry, &lp(root0)))?;
        let (grp, grep) = report.timed("deck_group", || deck_group(&lay, &fp))?;
        let mut best = (lay, lrep, grp, grep);
        // an ill-conditioned relation (see `ROOT_SEARCH_CONDITION`): other base points
        if geometry == Geometry::Hyperbolic && best.2.relation_condition > ROOT_SEARCH_CONDITION {
            let t = std::time::Instant::now();
            let cond0 = best.2.relation_condition;
            let cands = root_candidates(mesh, ricci.lengths.as_slice(), root0, ROOT_CANDIDATES);
            let mut tried = Vec::new();
            for &r in &cands {
                let Ok((lay, lrep)) = layout(mesh, ricci.lengths.as_slice(), geometry, &lp(r)) else { continue };
                let Ok((grp, grep)) = deck_group(&lay, &fp) else { continue };
                let b = relation_error_bound(&lay, &grp);
                tried.push(format!("{r}: condition {:.2e}, edge mismatch {:.2e}", grp.relation_condition, lay.max_relative_length_mismatch));
                // on the a-priori error bound, not on the residual (the checked figure)
                if b < relation_error_bound(&best.0, &best.2) {
                    best = (lay, lrep, grp, grep);
                }
            }
            report.time("root_search", t.elapsed().as_secs_f64());
            report.note(format!(
                "relation condition {cond0:.2e} at the central root {root0} > {ROOT_SEARCH_CONDITION:.0e}: base points tried [{}]; kept root {} (condition {:.2e}, edge mismatch {:.2e}: the smallest condition x mismatch)",
                tried.join("; "),
                best.0.generators.root,
                best.2.relation_condition,
                best.0.max_relative_length_mismatch
            ));
        }
        let (lay, mut lrep, grp, mut grep) = best;
        lrep.lenient = false;
        grep.lenient = false;
        report.push_stage(lrep);
        report.push_stage(grep);
        lay_out = Some(lay);
        group = Some(grp);
    }
    report.lenient = params.policy == crate::report::CheckPolicy::Lenient;
    let result = Uniformization { geometry, genus, boundary_loops: b, ricci, sphere: None, layout: lay_out, group, report };
    result.report.clone().gate(result, params.policy).map_err(UniformizeError::CheckFailed)
}

/// Relation condition above which [`uniformize`] tries other base points for the
/// generators: the relation residual is about `1e-15 × condition` (the relative backward error
/// of the generators, measured on eight.off and genus_surface(3, ·) at 8k–110k vertices), so
/// the 1e-9 needs a condition below about 1e6; 1e5 leaves a margin. eight.off
/// (condition ~4e3) never searches.
pub const ROOT_SEARCH_CONDITION: f64 = 1e5;

/// First-order bound on the relation residual of a layout and its deck group, used to choose
/// among base points: `relation_condition × max(edge mismatch, ε)` — the condition times the
/// layout's relative edge mismatch in the output (root) frame, the backward error of the
/// metric the layout realises there. (The residual itself is the checked figure and is not
/// used to choose.) On genus_surface(3, 120) the candidates' condition varies 7e5–1e6 and
/// their mismatch 2e-10–5e-8, and the residual follows the mismatch.
fn relation_error_bound(lay: &Layout, grp: &DeckGroup) -> f64 {
    let m = lay.max_relative_length_mismatch;
    grp.relation_condition * if m.is_finite() { m.max(f64::EPSILON) } else { f64::INFINITY }
}

/// Number of extra base points [`uniformize`] tries when the relation is ill-conditioned.
pub const ROOT_CANDIDATES: usize = 8;

/// Candidate base points for the generators, in the metric `l` after the flow: the
/// condition of the relation grows like `e^{2R}`, `R` the spread of the domain's corners (the
/// copies of the base point), which is smallest for a base point in the metric middle of the
/// surface (on a chain of handles joined by necks, the middle handle). A double sweep of
/// Dijkstra from `root0` gives a diametral pair `a, b`; the candidates are the vertices of
/// smallest eccentricity proxy `max(d(a, v), d(b, v))` — the best tenth of them — spread out by
/// farthest-point sampling in hops (the base point's position on the middle handle also
/// changes the word, and the condition varies by 10–100× there). Deterministic.
fn root_candidates(mesh: &HalfEdgeMesh, l: &[f64], root0: VertexId, k: usize) -> Vec<VertexId> {
    use crate::topology::tree::{shortest_path_tree_with, TreeOptions};
    let n = mesh.n_vertices();
    let dist = |r: VertexId| shortest_path_tree_with(mesh, l, r, &TreeOptions::default()).map(|t| t.dist).ok();
    let far = |d: &[f64]| -> VertexId {
        let mut best = (0usize, f64::NEG_INFINITY);
        for (v, &x) in d.iter().enumerate() {
            if x.is_finite() && x > best.1 {
                best = (v, x);
            }
        }
        VertexId::from_idx(best.0)
    };
    let Some(d0) = dist(root0) else { return vec![] };
    let a = far(&d0);
    let Some(da) = dist(a) else { return vec![] };
    let b = far(&da);
    let Some(db) = dist(b) else { return vec![] };
    let ecc: Vec<f64> = (0..n).map(|v| da[v].max(db[v])).collect();
    let mut order: Vec<usize> = (0..n).filter(|&v| ecc[v].is_finite()).collect();
    order.sort_by(|&x, &y| ecc[x].total_cmp(&ecc[y]).then(x.cmp(&y)));
    let region: Vec<usize> = order[..order.len().div_ceil(10)].to_vec();
    let mut in_region = vec![false; n];
    for &v in &region {
        in_region[v] = true;
    }
    // farthest-point sampling in hops, restricted to the region
    let mut hop = vec![u32::MAX; n];
    let mut out: Vec<VertexId> = Vec::new();
    let mut next = region.first().copied();
    while let Some(s) = next {
        if out.len() >= k {
            break;
        }
        let sv = VertexId::from_idx(s);
        if sv != root0 {
            out.push(sv);
        }
        let mut q = VecDeque::from([sv]);
        hop[s] = 0;
        while let Some(v) = q.pop_front() {
            let hv = hop[v.idx()];
            for w in mesh.neighbors(v) {
                if hop[w.idx()] > hv + 1 {
                    hop[w.idx()] = hv + 1;
                    q.push_back(w);
                }
            }
        }
        next = region.iter().copied().filter(|&v| in_region[v] && hop[v] > 0 && hop[v] != u32::MAX).max_by(|&x, &y| hop[x].cmp(&hop[y]).then(y.cmp(&x)));
    }
    out
}

/// Newton iterations the inversive-distance flow gets to reach [`PROBE_TOL`] before
/// [`uniformize`] abandons it for the fallback model (see [`flow_with_fallback`]).
pub const PROBE_ITERATIONS: usize = 5;

/// Curvature error (radians) the inversive-distance flow must reach within
/// [`PROBE_ITERATIONS`] Newton iterations.
pub const PROBE_TOL: f64 = 0.1;

/// A probe iteration after the first whose accepted step is shorter than this abandons the
/// probe at once (for the fallback model). Measured on every probe of the test suite and the
/// registration benches: each that took such a step failed after its [`PROBE_ITERATIONS`]
/// (face.off cut along its landmarks, 4.3k–259k vertices: steps 0.3, 0.1–0.2, 0.03–0.08, …,
/// each cut by the triangle inequality), while converging probes step 0.5–1 (conte69's cut
/// cortex: 0.55, 0.81, then 1). Abandoning at the third iteration instead of after the fifth
/// saves 2 of the probe's 5 factorizations and evaluations.
pub const PROBE_CRAWL_STEP: f64 = 0.1;

/// [`ricci_flow`], retried once with `fallback` when the inversive-distance flow fails.
///
/// With a fallback, the inversive-distance flow is first run as a *probe* (at most
/// [`PROBE_ITERATIONS`] Newton iterations to [`PROBE_TOL`]), then continued from the probe's
/// conformal factors to the caller's tolerance with the rest of the iteration budget (same
/// weights; one Newton solver for both stages, `super::flow::ricci_flow_probed`: one symbolic
/// analysis, the same iterates as a second flow started from the probe's factors).
/// A probe that does not get there is pressed against the inadmissible metrics (every step cut
/// by the triangle inequality): on face.off with 3 slits (4.4k vertices, a boundary peninsula
/// whose hyperbolic metric shrinks by 1e-5) the inversive-distance flow crawled from 3.1 to
/// 1.1 rad in 121 iterations (11.6 s; 2.3 rad after 5) before failing, where Thurston's model converges in 6
/// (0.23 s). Such a flow goes to the fallback at once (noted), already at its first step
/// shorter than [`PROBE_CRAWL_STEP`] after the first iteration. A flow that would have
/// converged only after more than [`PROBE_ITERATIONS`] damped iterations also gets the
/// fallback model (the result's `model` says which).
fn flow_with_fallback(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    targets: &Targets,
    params: &RicciParams,
    fallback: Option<PackingScheme>,
) -> Result<RicciResult, RicciError> {
    let can_fall_back = matches!(fallback, Some(m) if params.model == PackingScheme::InversiveDistance && m != params.model);
    let probing = can_fall_back && params.method == Method::Newton && params.tol < PROBE_TOL && params.max_iterations > PROBE_ITERATIONS;
    let first = if probing { probe_then_continue(mesh, lengths, targets, params) } else { ricci_flow(mesh, lengths, targets, params) };
    let failure = match &first {
        Err(e @ RicciError::NotConverged { tol, report, .. }) if probing && *tol == PROBE_TOL => {
            match report.notes.iter().rev().find(|n| n.starts_with("probe abandoned")) {
                Some(why) => format!("{why}; probe: {e}"),
                None => format!("probe: {e}"),
            }
        }
        Err(e @ (RicciError::Degenerate { .. }
        | RicciError::LineSearch { .. }
        | RicciError::NotConverged { .. }
        | RicciError::Linalg { .. })) => e.to_string(),
        _ => return first,
    };
    match fallback {
        Some(model) if can_fall_back => {
            let mut res = ricci_flow(mesh, lengths, targets, &RicciParams { model, ..*params })?;
            res.report.note(format!("the inversive-distance flow failed ({failure}); recomputed with the {model:?} model"));
            Ok(res)
        }
        _ => first,
    }
}

/// The probe of [`flow_with_fallback`] and its continuation.
fn probe_then_continue(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, targets: &Targets, params: &RicciParams) -> Result<RicciResult, RicciError> {
    let pp = RicciParams { tol: PROBE_TOL, max_iterations: PROBE_ITERATIONS, policy: crate::report::CheckPolicy::Lenient, ..*params };
    // one flow, two stages: the same iterates as the probe run by `ricci_flow` then continued
    // by `ricci_flow_packing` from its conformal factors, with one symbolic analysis
    super::flow::ricci_flow_probed(mesh, lengths, targets, params, &pp, Some(PROBE_CRAWL_STEP), |done| {
        format!("probe: {done} Newton iteration(s) to {PROBE_TOL:e} rad, then continued from its conformal factors")
    })
}

/// Curvature residual below which a metric is left as it is before its layout.
const POLISH_TOL: f64 = 1e-12;

/// Before a layout, for a flow run at the default tolerance (1e-11) or tighter: Newton steps
/// from the converged metric down to [`POLISH_TOL`] (at most 3, same model and weights). A metric that stopped at the flow's tolerance (e.g. 2e-12 after a
/// quadratic step from 1e-5) is curved by that much at every vertex, and the layout — which
/// develops the metric along chains of hundreds of faces — shows the enclosed curvature as an
/// edge mismatch above 1e-9 (torus(3, 1, 90, 30): 1.3e-9). One more Newton step costs one
/// factorization and lands at the rounding level. When it fails, the metric is kept as it was
/// (noted), and the layout's checks decide.
fn polish(mesh: &HalfEdgeMesh, r: RicciResult, targets: &Targets, params: &RicciParams) -> RicciResult {
    let last = r.report.residuals.last().copied().unwrap_or(0.0);
    // only a flow asked for a layout-ready metric (the default tolerance 1e-11 or tighter) is
    // polished; a caller's loose tolerance is respected, and the layout checks then report it
    if !(last > POLISH_TOL) || params.method != Method::Newton || params.tol > 1e-11 {
        return r;
    }
    let p = RicciParams { model: r.model, tol: POLISH_TOL, max_iterations: 3, ..*params };
    match super::flow::ricci_flow_packing(mesh, &r.eta, &r.u, targets, &p) {
        Ok(mut q) if q.report.all_passed() && q.report.residuals.last().is_some_and(|&x| x < last) => {
            let mut residuals = r.report.residuals.clone();
            residuals.extend(q.report.residuals.iter().skip(1));
            q.report.note(format!(
                "polished before the layout: {} more Newton step(s) from residual {last:.3e} to {:.3e}",
                q.report.iterations,
                q.report.residuals.last().copied().unwrap_or(last)
            ));
            let mut notes = r.report.notes.clone();
            notes.append(&mut q.report.notes);
            q.report.notes = notes;
            q.report.iterations += r.report.iterations;
            q.report.residuals = residuals;
            q.report.algorithm = r.report.algorithm.clone();
            q.input_scale = r.input_scale;
            q.initial_length_error = r.initial_length_error;
            q
        }
        other => {
            let mut r = r;
            let why = match other {
                Ok(_) => "no improvement".to_string(),
                Err(e) => e.to_string(),
            };
            r.report.note(format!("polishing before the layout failed ({why}); metric kept at residual {last:.3e}"));
            r
        }
    }
}

/// Input Euclidean angles of face `f` (corner order).
fn face_angles(mesh: &HalfEdgeMesh, l: &[f64], f: usize) -> Result<[f64; 3], UniformizeError> {
    let es = mesh.face_edges(FaceId::from_idx(f));
    let fl = [l[es[1].idx()], l[es[2].idx()], l[es[0].idx()]];
    cosine_law::angles_from_lengths(Geometry::Euclidean, fl).map_err(|e| UniformizeError::Sphere(format!("face {f}: {e}")))
}

/// Lookup of an edge by its (unordered) end points.
struct EdgeIndex {
    keys: Vec<(u32, u32, u32)>,
}

impl EdgeIndex {
    fn new(mesh: &HalfEdgeMesh) -> EdgeIndex {
        let mut keys: Vec<(u32, u32, u32)> = (0..mesh.n_edges())
            .map(|e| {
                let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
                (a.0.min(b.0), a.0.max(b.0), e as u32)
            })
            .collect();
        keys.sort_unstable();
        EdgeIndex { keys }
    }
    fn find(&self, a: u32, b: u32) -> Option<usize> {
        let k = (a.min(b), a.max(b));
        self.keys.binary_search_by(|x| (x.0, x.1).cmp(&k)).ok().map(|i| self.keys[i].2 as usize)
    }
}

fn uniformize_sphere(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &UniformizeParams,
    flow_params: &RicciParams,
) -> Result<Uniformization, UniformizeError> {
    let n = mesh.n_vertices();
    let l = lengths.as_slice();
    // Candidates for f0, best first: faces whose own smallest angle is largest, then faces
    // whose neighbourhood (the faces touching their corners) has the largest smallest angle
    // (the conformal factor varies fastest next to f0). The Euclidean flow is tried on the
    // disk of each candidate in turn (each with the model fallback) until one converges.
    let mut min_angle = vec![0.0f64; mesh.n_faces()];
    let mut vertex_min = vec![f64::INFINITY; n];
    for (f, t) in mesh.triangles().iter().enumerate() {
        let a = face_angles(mesh, l, f)?;
        min_angle[f] = a[0].min(a[1]).min(a[2]);
        for &v in t {
            vertex_min[v as usize] = vertex_min[v as usize].min(min_angle[f]);
        }
    }
    let hood: Vec<f64> = mesh
        .triangles()
        .iter()
        .enumerate()
        .map(|(f, t)| t.iter().map(|&v| vertex_min[v as usize]).fold(min_angle[f], f64::min))
        .collect();
    let best_by = |score: &[f64], k: usize| -> Vec<usize> {
        let mut idx: Vec<usize> = (0..score.len()).collect();
        idx.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
        idx.truncate(k);
        idx
    };
    let mut candidates: Vec<usize> = Vec::new();
    for f in best_by(&min_angle, 2).into_iter().chain(best_by(&hood, 2)) {
        if !candidates.contains(&f) {
            candidates.push(f);
        }
    }
    let mut failures: Vec<String> = Vec::new();
    let mut found = None;
    for &f0 in &candidates {
        match disk_flow(mesh, l, f0, params, flow_params) {
            Ok(x) => {
                found = Some((f0, x));
                break;
            }
            Err(UniformizeError::Ricci(e)) if candidates.len() > failures.len() + 1 => {
                failures.push(format!("removing face {f0}: {e}"));
            }
            Err(e) => return Err(e),
        }
    }
    let Some((f0, (disk, disk_to_mesh, flat))) = found else {
        return Err(UniformizeError::Sphere(format!("no candidate face gave a flat disk: {}", failures.join("; "))));
    };
    let corners = mesh.face_vertices(FaceId::from_idx(f0));
    // isometric layout of the flat disk, started far from f0
    let start = far_face(&disk, corners.map(|v| v.0));
    let plane = layout_flat(&disk, flat.lengths.as_slice(), start).map_err(UniformizeError::Sphere)?;
    // Möbius normalization: centroid to 0, median |c| to 1.
    let mut cx = 0.0;
    let mut cy = 0.0;
    for p in &plane {
        cx += p[0];
        cy += p[1];
    }
    cx /= n as f64;
    cy /= n as f64;
    let mut d: Vec<f64> = plane.iter().map(|p| (p[0] - cx).hypot(p[1] - cy)).collect();
    d.sort_by(f64::total_cmp);
    let med = d[n / 2];
    if !(med.is_finite() && med > 0.0) {
        return Err(UniformizeError::Sphere(format!("degenerate planar layout (median radius {med})")));
    }
    let s = 1.0 / med;
    let plane: Vec<[f64; 2]> = plane.iter().map(|p| [(p[0] - cx) * s, (p[1] - cy) * s]).collect();
    // project every circle: inverse stereographic projection from the south pole,
    // z ↦ (2x, 2y, 1 − |z|²)/(1 + |z|²); a circle (c, r) becomes the spherical circle with
    // polar angles 2 atan(|c| ∓ r) from the north pole along the meridian through c.
    let mut positions = vec![[0.0; 3]; n];
    let mut rho = vec![0.0; n];
    for v in 0..n {
        let c = plane[v];
        let r = flat.radii[v] * s;
        let dist = c[0].hypot(c[1]);
        let (ux, uy) = if dist > 0.0 { (c[0] / dist, c[1] / dist) } else { (1.0, 0.0) };
        // ρ = atan(d + r) − atan(d − r), φ = atan(d + r) + atan(d − r) (no cancellation)
        rho[v] = (2.0 * r).atan2(1.0 + dist * dist - r * r);
        let phi = (2.0 * dist).atan2(1.0 - dist * dist + r * r);
        let (sp, cp) = phi.sin_cos();
        positions[v] = [sp * ux, sp * uy, cp];
        if !(rho[v] > 0.0 && rho[v] < PI && positions[v].iter().all(|x| x.is_finite())) {
            return Err(UniformizeError::Sphere(format!("vertex {v}: projected circle is not valid (radius {})", rho[v])));
        }
    }
    // the same η on every mesh edge (those of f0 included, which are disk edges too)
    let mut eta = vec![0.0; mesh.n_edges()];
    for (e_disk, &e_mesh) in disk_to_mesh.iter().enumerate() {
        eta[e_mesh] = flat.eta[e_disk];
    }
    let u: Vec<f64> = rho
        .iter()
        .map(|&r| u_from_radius(Geometry::Spherical, r))
        .collect::<Result<_, _>>()
        .map_err(|e| UniformizeError::Sphere(e.to_string()))?;
    let sph = evaluate_packing(mesh, Geometry::Spherical, &eta, &u)?;
    // consistency of the packing lengths with the embedding
    let mut consistency = 0.0f64;
    let mut worst_edge = 0;
    for e in 0..mesh.n_edges() {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        // great-circle distance re-derived by the independent checker
        let geo = verify::layout::sphere_distance(positions[a.idx()], positions[b.idx()]);
        let le = sph.lengths.as_slice()[e];
        let rel = (geo - le).abs() / le;
        if rel > consistency || rel.is_nan() {
            consistency = rel;
            worst_edge = e;
        }
    }
    let mut report = Report::new("uniformize_sphere");
    report.iterations = flat.report.iterations;
    report.residuals = flat.report.residuals.clone();
    for c in &flat.report.checks {
        let mut c = c.clone();
        c.name = format!("disk_{}", c.name);
        report.push_check(c);
    }
    for nnote in &flat.report.notes {
        report.note(format!("disk flow: {nnote}"));
    }
    for f in &failures {
        report.note(format!("genus 0: {f}; next candidate face"));
    }
    report.note(format!(
        "genus 0: face {f0} (vertices {}, {}, {}) removed; Euclidean flow on the disk with boundary geodesic curvature pi - theta(f0); circles mapped to S^2 by inverse stereographic projection",
        corners[0], corners[1], corners[2]
    ));
    let zeros = vec![0.0; n];
    let active = vec![true; n];
    for c in final_checks(mesh, Geometry::Spherical, &sph.face_lengths, &zeros, &active, params.sphere_tol) {
        report.push_check(c);
    }
    let tris = mesh.triangles();
    let flips = verify::flips::sphere_flips(tris, &positions, verify::flips::ExpectedOrientation::CounterClockwise);
    report.push_check(flips.check().because("a geodesic triangulation of S^2 has no flipped face (exact orientation, count must be 0)"));
    // the total area as verify computes it: with background curvature +1 the Gauss-Bonnet
    // "lambda area" is the sum of the faces' angle excesses, i.e. the spherical area
    let area_tol = 1e-9 + 1e-12 * mesh.n_faces() as f64;
    let vgb = verify::gauss_bonnet::gauss_bonnet(tris, &sph.face_lengths, 1.0, area_tol);
    report.push_check(Check::at_most(
        "sphere_total_area",
        (vgb.lambda_area - 4.0 * PI).abs(),
        area_tol,
        format!("total spherical area {:.15} (verify) vs 4*pi; the flow's own total {:.15}", vgb.lambda_area, sph.total_area),
    ).because("a flat vertex set on S^2 covers it once: area 4*pi; tolerance 1e-9 plus 1e-12 per face of rounding"));
    report.push_check(Check::at_most(
        "sphere_layout_consistency",
        consistency,
        1e-8,
        format!("worst edge {worst_edge}: geodesic distance of the circle centres vs packing length"),
    ).because("the stereographic projection of the planar layout is exact up to the rounding of the planar layout (~1e-12 relative on the corpus)"));
    report.lenient = params.policy == crate::report::CheckPolicy::Lenient;
    let ricci = RicciResult {
        geometry: Geometry::Spherical,
        model: flat.model,
        u,
        radii: sph.radii,
        eta,
        lengths: sph.lengths,
        curvature: sph.curvature,
        total_area: sph.total_area,
        input_scale: flat.input_scale,
        initial_length_error: flat.initial_length_error,
        report,
        verified: None,
    };
    let mut top = Report::new("uniformize");
    top.push_stage(ricci.report.clone());
    top.lenient = ricci.report.lenient;
    let result = Uniformization {
        geometry: Geometry::Spherical,
        genus: 0,
        boundary_loops: 0,
        ricci,
        sphere: Some(SphereEmbedding { positions, removed_face: f0, plane, layout_consistency: consistency }),
        layout: None,
        group: None,
        report: top,
    };
    result.report.clone().gate(result, params.policy).map_err(UniformizeError::CheckFailed)
}

/// The Euclidean flow on the disk `mesh − f0`: interior `K = 0`, boundary geodesic
/// curvature `π − θ_v(f0)` at the three corners of `f0`. Returns the disk, its edge map to
/// the mesh and the flat metric.
fn disk_flow(
    mesh: &HalfEdgeMesh,
    l: &[f64],
    f0: usize,
    params: &UniformizeParams,
    flow_params: &RicciParams,
) -> Result<(HalfEdgeMesh, Vec<usize>, RicciResult), UniformizeError> {
    let n = mesh.n_vertices();
    let theta0 = face_angles(mesh, l, f0)?;
    let tris: Vec<[u32; 3]> =
        mesh.triangles().iter().enumerate().filter(|&(f, _)| f != f0).map(|(_, t)| *t).collect();
    let disk = HalfEdgeMesh::from_triangles(n, &tris)?;
    if disk.n_components() != 1 || disk.boundary_loops().len() != 1 {
        return Err(UniformizeError::Sphere(format!(
            "removing face {f0} does not leave a disk ({} components, {} boundary loops)",
            disk.n_components(),
            disk.boundary_loops().len()
        )));
    }
    // map metric arrays between the sphere mesh and the disk
    let index = EdgeIndex::new(mesh);
    let mut disk_to_mesh = vec![0usize; disk.n_edges()];
    for e in 0..disk.n_edges() {
        let [a, b] = disk.edge_vertices(EdgeId::from_idx(e));
        disk_to_mesh[e] = index
            .find(a.0, b.0)
            .ok_or_else(|| UniformizeError::Sphere(format!("disk edge {a}-{b} is not an edge of the mesh")))?;
    }
    let disk_lengths = EdgeLengths::new_unchecked(&disk, disk_to_mesh.iter().map(|&e| l[e]).collect())?;
    let corners = mesh.face_vertices(FaceId::from_idx(f0));
    let mut targets = Targets::uniform(&disk, 0.0, BoundaryTarget::GeodesicCurvature(0.0));
    for k in 0..3 {
        targets.curvature[corners[k].idx()] = PI - theta0[k];
    }
    let flat = flow_with_fallback(&disk, &disk_lengths, &targets, flow_params, params.fallback_model)?;
    Ok((disk, disk_to_mesh, flat))
}

/// The face farthest (dual breadth-first distance) from the boundary vertices `from`.
fn far_face(mesh: &HalfEdgeMesh, from: [u32; 3]) -> usize {
    let nf = mesh.n_faces();
    let mut depth = vec![usize::MAX; nf];
    let mut q = VecDeque::new();
    for (f, t) in mesh.triangles().iter().enumerate() {
        if t.iter().any(|v| from.contains(v)) {
            depth[f] = 0;
            q.push_back(f);
        }
    }
    let mut last = 0;
    while let Some(f) = q.pop_front() {
        last = f;
        for k in 0..3 {
            let h = mesh.twin(mesh.face_halfedge(FaceId::from_idx(f), k));
            if let Some(g) = mesh.face(h) {
                if depth[g.idx()] == usize::MAX {
                    depth[g.idx()] = depth[f] + 1;
                    q.push_back(g.idx());
                }
            }
        }
    }
    last
}

/// Isometric layout of a flat simply connected mesh with edge lengths `l` (per edge) by
/// breadth-first face unfolding from face `start` (its first edge along +x), each new vertex
/// placed from the stable Euclidean corner angle at a placed vertex.
fn layout_flat(mesh: &HalfEdgeMesh, l: &[f64], start: usize) -> Result<Vec<[f64; 2]>, String> {
    let n = mesh.n_vertices();
    let nf = mesh.n_faces();
    let mut pos = vec![[f64::NAN; 2]; n];
    let mut placed = vec![false; n];
    let mut seen = vec![false; nf];
    let len = |h: HalfedgeId| l[mesh.edge(h).idx()];
    let angles = |f: usize| -> Result<[f64; 3], String> {
        let es = mesh.face_edges(FaceId::from_idx(f));
        let fl = [l[es[1].idx()], l[es[2].idx()], l[es[0].idx()]];
        cosine_law::angles_from_lengths(Geometry::Euclidean, fl).map_err(|e| format!("face {f}: {e}"))
    };
    let [a, b, c] = mesh.face_vertices(FaceId::from_idx(start));
    let h0 = mesh.face_halfedge(FaceId::from_idx(start), 0);
    let th = angles(start)?;
    let (lab, lca) = (len(h0), len(mesh.face_halfedge(FaceId::from_idx(start), 2)));
    pos[a.idx()] = [0.0, 0.0];
    pos[b.idx()] = [lab, 0.0];
    pos[c.idx()] = [lca * th[0].cos(), lca * th[0].sin()];
    for v in [a, b, c] {
        placed[v.idx()] = true;
    }
    seen[start] = true;
    let mut q = VecDeque::from([start]);
    while let Some(f) = q.pop_front() {
        for k in 0..3 {
            let h = mesh.twin(mesh.face_halfedge(FaceId::from_idx(f), k));
            let Some(g) = mesh.face(h) else { continue };
            let gi = g.idx();
            if seen[gi] {
                continue;
            }
            seen[gi] = true;
            q.push_back(gi);
            // h runs p → q in face g; w is the third corner, to the left of p → q.
            let (p, qv) = (mesh.tail(h), mesh.head(h));
            let w = mesh.opposite_vertex(h);
            if placed[w.idx()] {
                continue;
            }
            let kk = h.idx() - 3 * gi; // corner of p in g
            let tg = angles(gi)?;
            let theta_p = tg[kk];
            let pp = pos[p.idx()];
            let pq = pos[qv.idx()];
            let (dx, dy) = (pq[0] - pp[0], pq[1] - pp[1]);
            let dl = dx.hypot(dy);
            if !(dl > 0.0) {
                return Err(format!("face {gi}: edge {}-{} has zero length in the layout", p, qv));
            }
            let (ex, ey) = (dx / dl, dy / dl);
            let lpw = len(mesh.prev(h));
            let (st, ct) = theta_p.sin_cos();
            pos[w.idx()] = [pp[0] + lpw * (ct * ex - st * ey), pp[1] + lpw * (st * ex + ct * ey)];
            placed[w.idx()] = true;
        }
    }
    if let Some(v) = placed.iter().position(|&p| !p) {
        return Err(format!("vertex {} was not reached by the layout", VertexId::from_idx(v)));
    }
    Ok(pos)
}

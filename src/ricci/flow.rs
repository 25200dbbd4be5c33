//! Discrete surface Ricci flow as energy minimization (dissertation §3.5, Alg. 2, §4.4.2).
//!
//! A circle-packing metric ([`super::circle_packing`]) with fixed edge weights η and
//! per-vertex conformal factors `u` induces edge lengths `l(u)`, corner angles and the
//! angle-deficit curvature `K_i(u) = 2π − Σθ_i` (interior) / `π − Σθ_i` (boundary, the
//! geodesic curvature; Eq. 3.16). Given target curvatures `K̄`, the flow solves
//! `K(u) = K̄` by minimizing the Ricci energy
//!
//! ```text
//! E(u) = ∫_{u0}^{u} Σ_i (K_i − K̄_i) du_i ,   ∇E = K − K̄ ,   ∇²E = H = ∂K/∂u = −Σ_faces ∂θ/∂u
//! ```
//!
//! (the dissertation writes the energy with the opposite sign, `f = −E`, and maximizes it;
//! its update `u ← u − εK` of Alg. 2 step 5 is the target-0 case of `u ← u + ε(K̄ − K)`).
//! `H` is the discrete Laplace form of §3.5 in E² (positive semi-definite, kernel = constants:
//! scaling), its hyperbolic analogue (positive definite) in H², and indefinite in S².
//!
//! * [`Method::Newton`]: `H δ = K̄ − K`, sparse Cholesky (E², H²; LU in S²) whose symbolic
//!   factorization is computed once and reused at every iteration, with a backtracking line
//!   search.
//! * [`Method::Gradient`]: the flow of Alg. 2, `u ← u + ε(K̄ − K)`, with the same line search.
//!
//! The line search accepts a step only if every face of the trial metric satisfies the
//! **certified** triangle inequality ([`crate::hyperbolic::cosine_law::check_lengths`]), every
//! conformal factor is admissible (H²: `u < 0`), and the merit decreases (Newton: Armijo on
//! `‖K − K̄‖₂`; gradient: the energy decrease `E(u + tδ) − E(u) ≈ t/2 (⟨∇E(u), δ⟩ +
//! ⟨∇E(u+tδ), δ⟩) ≤ σ t ⟨∇E(u), δ⟩`). A face that keeps degenerating however short the step
//! is a typed error naming it.
//!
//! **Euclidean gauge.** In E² the curvature is invariant under `u ↦ u + c`, so `H` is
//! singular when no vertex is held fixed. The Newton system is gauge-fixed by pinning one
//! vertex (its row and column replaced by the identity, right-hand side 0, pattern unchanged);
//! because `1ᵀH = 0` and Gauss–Bonnet makes `Σ (K̄ − K) = 0`, the pinned solution solves the
//! full system exactly. The step is then shifted to `Σ δ_i = 0`, i.e. `Σ u_i` keeps its
//! initial value (the dissertation normalizes `Σ u_i = 0`; keeping the initial sum keeps the
//! input's scale instead — the two differ by one global scale factor of all lengths).
//!
//! **Targets.** Every vertex either has a target curvature (interior: Gaussian curvature,
//! boundary: geodesic curvature) or is *fixed* (its `u` keeps the initial value: the "free
//! boundary" of a Euclidean flattening). Targets are checked before the flow: per vertex
//! `K̄ < 2π` (interior) / `K̄ < π` (boundary), and when no vertex is fixed the Gauss–Bonnet
//! condition `Σ K̄ + λ·Area = 2πχ` (E²: `Σ K̄ = 2πχ`; H²: `Area = Σ K̄ − 2πχ > 0`; S²:
//! `Area = 2πχ − Σ K̄ > 0`).
use super::circle_packing::{initial_packing, u_from_radius, CirclePackingError, PackingScheme};
use crate::hyperbolic::cosine_law::{self, Geometry};
use crate::linalg::LinalgError;
use crate::metric::{EdgeLengths, MetricError};
use crate::report::{Check, Report};
use crate::{HalfEdgeMesh, VertexId};
use std::f64::consts::PI;

/// `π − fl(π)`: the rounding error of the f64 constant π.
const PI_LO: f64 = 1.2246467991473532e-16;
use thiserror::Error;

/// How many failing elements an error names at most.
const MAX_NAMED: usize = 8;
/// A line-search trial rejected by at most this many inadmissible faces (and no vertex) is
/// followed by a step found from those faces alone ([`newton`]'s line search).
const MAX_STEP_FACES: usize = 4096;
/// Halvings of the bisection for the largest step at which those faces are admissible.
const STEP_BISECTIONS: usize = 24;
/// The next trial's fraction of that largest step (a margin from degenerate triangles).
const STEP_MARGIN: f64 = 0.9;
/// An accepted step shorter than this counts as a stalled iteration ...
const STALL_STEP: f64 = 1e-6;
/// ... and this many stalled iterations in a row, each limited by an invalid metric, end the
/// flow with [`RicciError::Degenerate`].
const STALL_ITERATIONS: usize = 5;
/// When the last factored Newton matrix was that of an iterate with a curvature error (max
/// over the vertices, radians) below this, a Newton iteration first solves its new matrix by
/// conjugate gradients preconditioned with that factorization ([`newton`]'s stale-factor
/// solve: the matrix has moved by about the steps since, each of the order of the error
/// then, so each iteration divides the error by about that much), and factors it only when
/// they are slow.
const STALE_FACTOR_BELOW: f64 = 5e-2;
/// At most this many such iterations (each one pair of triangular solves and a product; a
/// numeric factorization costs about 8 on the conte69 cortex, 29k vertices, and the direct
/// solve after it 2 more).
const STALE_FACTOR_MAX_ITERATIONS: usize = 5;
/// The factor `γ` of the stale-factor solve's forcing term `γ·ρ^φ` (relative linear residual;
/// Eisenstat and Walker suggest 0.9; a tenth of that keeps the exact iteration's curvature
/// errors to a few percent on the cortex and the closed pairs).
const STALE_FORCING: f64 = 0.1;
/// The share of the tolerance (and of the sum criterion's) the stale-factor solve's linear
/// residual may reach at the end: to first order the residual `b − H δ` is the curvature error
/// the inexact step adds to the next iterate, so a last step leaves a hundredth of the
/// tolerance.
const STALE_ERROR_SHARE: f64 = 1e-2;

mod evaluator;
mod newton;
use evaluator::Evaluator;
use newton::Flow;

// ---------------------------------------------------------------------------------------------
// parameters

/// The minimization method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Newton's method on the Ricci energy with the Hessian of dissertation §3.5 (quadratic
    /// convergence).
    Newton,
    /// The discrete Ricci flow of Alg. 2: explicit gradient steps `u ← u + step·(K̄ − K)`
    /// (`step` dimensionless, in units of `u` per radian of curvature; linear convergence).
    Gradient {
        /// The step size ε of Alg. 2 (the line search may shorten it).
        step: f64,
    },
}

/// Backtracking line-search parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearch {
    /// Factor by which a rejected step length is multiplied (in (0, 1)).
    pub shrink: f64,
    /// Armijo constant σ of the sufficient-decrease test (in (0, ½)).
    pub sufficient_decrease: f64,
    /// Rejected trial steps allowed per iteration before giving up.
    pub max_backtracks: usize,
    /// After a trial rejected by at most a few thousand inadmissible faces (and no vertex),
    /// try next 0.9 × the largest step at which those faces are admissible (a bisection by
    /// the same certified test), instead of `shrink` × the step; `false` (the default):
    /// always `shrink`. The landmarked registration turns it on for its cut surfaces (fewer
    /// Newton iterations there). Not the default: on the metric it reaches on face.off with 4
    /// slits (the same minimiser to the flow's tolerance) the pants decomposition's
    /// hexagon-precision checks read 1.016e-6 against 1e-6 (README, Known limitations).
    pub step_from_faces: bool,
}

impl Default for LineSearch {
    fn default() -> Self {
        LineSearch { shrink: 0.5, sufficient_decrease: 1e-4, max_backtracks: 50, step_from_faces: false }
    }
}

/// How the input lengths are scaled before the initial circle packing is fitted to them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitialScale {
    /// Use the input lengths as given (the inversive-distance model then reproduces them).
    Input,
    /// H² and S² only (ignored in E², where scaling does not change the conformal class):
    /// scale the input so that its Euclidean total area equals the area the targets require
    /// by Gauss–Bonnet (`|2πχ − Σ K̄|`), so that the flow starts near the solution. Falls back
    /// to [`InitialScale::Input`] when vertices are fixed (the area is then not determined).
    MatchTargetArea,
}

/// Parameters of [`ricci_flow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RicciParams {
    /// Background geometry of the faces: E², H² (curvature −1) or S² (curvature +1).
    pub geometry: Geometry,
    /// Circle-packing model of the initial metric (default: inversive distance).
    pub model: PackingScheme,
    /// Newton (default) or gradient flow.
    pub method: Method,
    /// Stop when `max_i |K̄_i − K_i| < tol` over the non-fixed vertices (radians) and also
    /// `|Σ_i (K̄_i − K_i)| < tol·√n` (by Gauss–Bonnet the error of the total area in H², S²).
    pub tol: f64,
    /// Iteration cap; reaching it is [`RicciError::NotConverged`].
    pub max_iterations: usize,
    /// Line-search parameters.
    pub line_search: LineSearch,
    /// Scaling of the input lengths before fitting the packing.
    pub initial_scale: InitialScale,
    /// What a failed final check does (see [`crate::report`]): an error (default) or,
    /// lenient, `Ok` with the report marked.
    pub policy: crate::report::CheckPolicy,
    /// Newton only (Cholesky): near the solution, solve each new Newton matrix by conjugate
    /// gradients preconditioned with the last factorization, factoring only when they are
    /// slow (`STALE_FACTOR_BELOW` in the source; default `false`). The iterations and their
    /// curvature errors are those of the exact steps to a few percent and the result meets
    /// the same tolerance, but its conformal factors differ from the exact steps' in the
    /// last digits the tolerance leaves free (1e-12 where those reach 1e-14): callers whose
    /// later stages read the metric below its tolerance (the pants decomposition of
    /// symmetric meshes) keep it off.
    pub stale_factor_solves: bool,
}

impl Default for RicciParams {
    fn default() -> Self {
        RicciParams {
            geometry: Geometry::Euclidean,
            model: PackingScheme::InversiveDistance,
            method: Method::Newton,
            tol: 1e-11,
            max_iterations: 200,
            line_search: LineSearch::default(),
            initial_scale: InitialScale::Input,
            policy: crate::report::CheckPolicy::Gate,
            stale_factor_solves: false,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// targets

/// What a boundary vertex is asked to do in [`Targets::uniform`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoundaryTarget {
    /// Free boundary: the boundary vertices keep their initial conformal factor (Dirichlet
    /// condition on `u`); their curvature is whatever results.
    Free,
    /// Prescribed geodesic curvature `π − Σθ` at every boundary vertex (radians); 0 gives
    /// geodesic boundaries.
    GeodesicCurvature(f64),
}

/// Target curvature per vertex (indexed by [`VertexId`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Targets {
    /// Target `K̄_i` (radians): Gaussian curvature `2π − Σθ` at interior vertices, geodesic
    /// curvature `π − Σθ` at boundary vertices. Ignored where `fixed[i]`.
    pub curvature: Vec<f64>,
    /// Vertices whose conformal factor is held at its initial value.
    pub fixed: Vec<bool>,
}

impl Targets {
    /// Targets from explicit per-vertex arrays.
    pub fn new(curvature: Vec<f64>, fixed: Vec<bool>) -> Targets {
        Targets { curvature, fixed }
    }

    /// Every vertex gets the given target; none is fixed.
    pub fn prescribed(curvature: Vec<f64>) -> Targets {
        let n = curvature.len();
        Targets { curvature, fixed: vec![false; n] }
    }

    /// `interior` at every interior vertex; boundary vertices as `boundary` says.
    pub fn uniform(mesh: &HalfEdgeMesh, interior: f64, boundary: BoundaryTarget) -> Targets {
        let n = mesh.n_vertices();
        let mut curvature = vec![interior; n];
        let mut fixed = vec![false; n];
        for v in 0..n {
            if mesh.is_boundary_vertex(VertexId::from_idx(v)) {
                match boundary {
                    BoundaryTarget::Free => {
                        fixed[v] = true;
                        curvature[v] = 0.0;
                    }
                    BoundaryTarget::GeodesicCurvature(k) => curvature[v] = k,
                }
            }
        }
        Targets { curvature, fixed }
    }
}

// ---------------------------------------------------------------------------------------------
// errors and result

/// Why the Ricci flow refused or failed. Every variant names the elements involved; the
/// iteration failures carry the report of the iterations done so far.
#[derive(Debug, Error)]
pub enum RicciError {
    /// A per-element array has the wrong length.
    #[error("{what}: expected {expected} entries, got {got}")]
    Count {
        /// What was counted.
        what: &'static str,
        /// Required count.
        expected: usize,
        /// Given count.
        got: usize,
    },
    /// The mesh is not connected.
    #[error("the mesh has {components} connected components; the Ricci flow needs a connected surface")]
    Disconnected {
        /// Number of components.
        components: usize,
    },
    /// A parameter is out of range.
    #[error("parameter {name} = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// A target curvature is NaN or infinite.
    #[error("vertex {vertex}: target curvature {value} is not finite")]
    NonFiniteTarget {
        /// The vertex.
        vertex: usize,
        /// The value.
        value: f64,
    },
    /// A target curvature would need a non-positive angle sum.
    #[error("vertex {vertex} ({}): target curvature {value} is not below {bound} (the angle sum must stay positive)", if *.boundary { "boundary" } else { "interior" })]
    TargetOutOfRange {
        /// The vertex.
        vertex: usize,
        /// The target.
        value: f64,
        /// The bound it must stay below: 2π interior, π boundary.
        bound: f64,
        /// Is the vertex on the boundary?
        boundary: bool,
    },
    /// The targets violate Gauss–Bonnet (`Σ K̄ + λ·Area = 2πχ` with `Area > 0`).
    #[error("target curvature is not admissible for {geometry:?} geometry: sum of targets {sum_targets:.15} vs 2*pi*chi = {two_pi_chi:.15} (chi = {chi}): {detail}")]
    NotAdmissible {
        /// The geometry.
        geometry: Geometry,
        /// `Σ K̄`.
        sum_targets: f64,
        /// `2πχ`.
        two_pi_chi: f64,
        /// χ.
        chi: i64,
        /// What is violated.
        detail: String,
    },
    /// The input lengths are not a metric (count, finiteness, positivity).
    #[error("input metric: {0}")]
    Metric(#[from] MetricError),
    /// The initial circle packing could not be built (names the face or vertex).
    #[error("initial circle packing: {0}")]
    Packing(#[from] CirclePackingError),
    /// The initial conformal factors give an invalid metric.
    #[error("initial metric is not valid: {detail}")]
    InvalidInitialMetric {
        /// Which elements fail.
        detail: String,
    },
    /// Every trial step of the line search made some face violate the (certified) triangle
    /// inequality or some conformal factor leave the admissible set.
    #[error("iteration {iteration}: the line search cannot keep the metric valid (step down to {step:e}): {detail}")]
    Degenerate {
        /// The iteration (0-based) at which it happened.
        iteration: usize,
        /// Faces that degenerate at the shortest step tried (at most 8).
        faces: Vec<usize>,
        /// Their vertices.
        face_vertices: Vec<[usize; 3]>,
        /// Vertices whose conformal factor left the admissible set (at most 8).
        vertices: Vec<usize>,
        /// The shortest step length tried.
        step: f64,
        /// Human-readable description.
        detail: String,
        /// The iterations done so far.
        report: Box<Report>,
    },
    /// The line search found no step that decreases the merit function.
    #[error("iteration {iteration}: the line search found no decrease (max curvature error {residual:e})")]
    LineSearch {
        /// The iteration.
        iteration: usize,
        /// Max curvature error at the current iterate.
        residual: f64,
        /// The iterations done so far.
        report: Box<Report>,
    },
    /// The iteration cap was reached.
    #[error("not converged after {iterations} iterations: max curvature error {residual:e}, |sum of errors| {total_error:e} (tol {tol:e}; the target may not be admissible)")]
    NotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Final max curvature error.
        residual: f64,
        /// Final `|Σ (K_i − K̄_i)|`.
        total_error: f64,
        /// The tolerance.
        tol: f64,
        /// The iterations done.
        report: Box<Report>,
    },
    /// The Newton system could not be solved.
    #[error("iteration {iteration}: Newton system: {source}")]
    Linalg {
        /// The iteration.
        iteration: usize,
        /// The solver error.
        source: LinalgError,
    },
    /// The flow converged but an independent check of the result failed: the full report and
    /// the [`RicciResult`] (see [`crate::report`]; `CheckPolicy::Lenient` returns `Ok`).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
}

/// The converged circle-packing metric.
#[derive(Debug, Clone)]
pub struct RicciResult {
    /// Background geometry of the final metric.
    pub geometry: Geometry,
    /// Circle-packing model.
    pub model: PackingScheme,
    /// Final conformal factor per vertex (input vertex order).
    pub u: Vec<f64>,
    /// Final circle radius per vertex.
    pub radii: Vec<f64>,
    /// Edge weight η per edge (constant during the flow).
    pub eta: Vec<f64>,
    /// Final edge lengths (the metric).
    pub lengths: EdgeLengths,
    /// Final curvature per vertex (`2π − Σθ` interior, `π − Σθ` boundary).
    pub curvature: Vec<f64>,
    /// Total area of the final metric in its geometry.
    pub total_area: f64,
    /// Factor the input lengths were multiplied by before fitting the packing.
    pub input_scale: f64,
    /// `max_e |l_e(initial packing) − s·l_e(input)| / (s·l_e(input))` (0 up to rounding for
    /// the inversive-distance model).
    pub initial_length_error: f64,
    /// Iterations, residuals (`residuals[0]` = initial max curvature error, then one per
    /// iteration), checks (certified triangle inequality, Gauss–Bonnet, curvature error) and
    /// notes.
    pub report: Report,
    /// The final checks' own `verify` Gauss–Bonnet pass over this metric, with the triangles
    /// and lengths it was computed for (see [`RicciResult::verified_gauss_bonnet`]).
    pub(crate) verified: Option<std::sync::Arc<VerifiedMetric>>,
}

/// `verify::gauss_bonnet::gauss_bonnet` of a final metric (curvature of its geometry,
/// tolerance `1e-10 + 1e-13·F`) and exactly what it was evaluated on.
#[derive(Debug)]
pub(crate) struct VerifiedMetric {
    geometry: Geometry,
    triangles: Vec<[u32; 3]>,
    lengths: Vec<f64>,
    gauss_bonnet: verify::gauss_bonnet::GaussBonnetReport,
}

impl RicciResult {
    /// The final checks' `verify` Gauss–Bonnet evaluation (per-vertex curvature, boundary
    /// flags, area, χ) when it is the one `verify::gauss_bonnet::gauss_bonnet(mesh.triangles(),
    /// face lengths of self.lengths, g.curvature(), 1e-10 + 1e-13·F)` would give now: same
    /// geometry `g`, the same triangles and bit for bit the same lengths (a metric changed
    /// after the flow, or another mesh, gets `None`: recompute). A later check of the same
    /// metric reuses it instead of evaluating every face's angles again.
    pub(crate) fn verified_gauss_bonnet(&self, mesh: &HalfEdgeMesh, g: Geometry) -> Option<&verify::gauss_bonnet::GaussBonnetReport> {
        let v = self.verified.as_deref()?;
        let same_lengths = v.lengths.len() == self.lengths.len()
            && v.lengths.iter().zip(self.lengths.as_slice()).all(|(a, b)| a.to_bits() == b.to_bits());
        (v.geometry == g && same_lengths && v.triangles.as_slice() == mesh.triangles()).then_some(&v.gauss_bonnet)
    }
}

// ---------------------------------------------------------------------------------------------
// entry points

/// Discrete Ricci flow (dissertation §3.5, Alg. 2; §4.4.2 for H²): find the circle-packing
/// metric, conformal (same weights η) to the initial packing fitted to `lengths` with
/// `params.model`, whose curvature equals `targets`, by minimizing the Ricci energy
/// `E(u) = ∫ Σ (K_i − K̄_i) du_i` (gradient `K − K̄`, Hessian `H = ∂K/∂u`; Newton solves
/// `H δu = K̄ − K`).
///
/// The initial packing is [`super::circle_packing::initial_packing`] for the Thurston and
/// inversive-distance models; for [`PackingScheme::Tangential`] all circles get the same
/// radius (half the mean scaled input length) and `η = 1`, so the result depends on the
/// combinatorics only (unique in H²; unique up to the Euclidean gauge in E²).
///
/// Returns the converged metric with its report, or a typed error: inconsistent inputs, a
/// non-admissible target (Gauss–Bonnet, per-vertex bounds), a degenerating face the line
/// search cannot avoid, non-convergence within `params.max_iterations` (with the report), or
/// a failed post-convergence check.
pub fn ricci_flow(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    targets: &Targets,
    params: &RicciParams,
) -> Result<RicciResult, RicciError> {
    let (scale, u0, eta, fit_err) = initial_metric(mesh, lengths, targets, params)?;
    let mut res = ricci_flow_packing(mesh, &eta, &u0, targets, params)?;
    res.input_scale = scale;
    res.initial_length_error = fit_err;
    res.report.note(initial_packing_note(params, scale, fit_err));
    Ok(res)
}

fn initial_packing_note(params: &RicciParams, scale: f64, fit_err: f64) -> String {
    format!(
        "initial packing: model {:?}, input lengths scaled by {scale:.17e}, max relative length error of the initial packing {fit_err:.3e}",
        params.model
    )
}

/// The checks and the initial packing of [`ricci_flow`]: input scale, `u0`, `η`, and the
/// packing's largest relative length error.
fn initial_metric(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, targets: &Targets, params: &RicciParams) -> Result<(f64, Vec<f64>, Vec<f64>, f64), RicciError> {
    lengths.check_mesh(mesh)?;
    check_params(params)?;
    check_targets(mesh, params.geometry, targets, params.tol)?;
    let g = params.geometry;
    let scale = match (params.initial_scale, g) {
        (InitialScale::MatchTargetArea, Geometry::Hyperbolic | Geometry::Spherical)
            if !targets.fixed.iter().any(|&f| f) =>
        {
            let chi = mesh.euler_characteristic() as f64;
            let want = (2.0 * PI * chi - crate::metric::curvature::total_curvature(&targets.curvature)).abs();
            let areas = crate::metric::angles::face_areas(mesh, lengths)?;
            let have = crate::metric::curvature::total_curvature(&areas);
            if have > 0.0 && want > 0.0 && (want / have).is_finite() {
                (want / have).sqrt()
            } else {
                1.0
            }
        }
        _ => 1.0,
    };
    let scaled: Vec<f64> = lengths.as_slice().iter().map(|&l| l * scale).collect();
    if scaled.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(RicciError::InvalidParameter {
            name: "initial scale",
            value: scale,
            reason: "a scaled input length is not finite and positive",
        });
    }
    let (u0, eta, fit_err) = match params.model {
        PackingScheme::Tangential => {
            let mean = crate::metric::curvature::total_curvature(&scaled) / scaled.len().max(1) as f64;
            let mut r0 = 0.5 * mean;
            if g == Geometry::Spherical {
                r0 = r0.min(0.25 * PI);
            }
            let u = u_from_radius(g, r0)?;
            let eta = vec![1.0; mesh.n_edges()];
            let err = scaled.iter().map(|&l| ((2.0 * r0 - l) / l).abs()).fold(0.0, f64::max);
            (vec![u; mesh.n_vertices()], eta, err)
        }
        scheme => {
            let p = initial_packing(g, scheme, mesh, &scaled)?;
            (p.u, p.eta, p.max_relative_length_error)
        }
    };
    Ok((scale, u0, eta, fit_err))
}

/// [`ricci_flow`] in two stages on one Newton solver: a *probe* to `probe_tol` within
/// `probe_iterations` iterations (`probe` = the probe's parameters: its tolerance, iteration
/// cap and policy), then continued to `params.tol` with the rest of `params.max_iterations`
/// (at least one more). The iterates are those of a probe run by [`ricci_flow`] followed by
/// [`ricci_flow_packing`] from its conformal factors and weights (the caller
/// `ricci::uniformize`'s probe used to be exactly that), bit for bit, without a second
/// symbolic analysis, evaluator set-up, evaluation of the same iterate, or the probe's final
/// checks. With `abandon_below`, a probe iteration after the first whose accepted step is
/// shorter than it ends the probe at once (noted in the report). A probe that does not reach
/// `probe_tol` (or is abandoned) is [`RicciError::NotConverged`] with
/// `tol = probe_tol`; the report's residuals and iterations cover both stages, its notes
/// are the probe's, the initial packing's, `probe_note(probe iterations)` and the
/// continuation's.
pub(crate) fn ricci_flow_probed(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    targets: &Targets,
    params: &RicciParams,
    probe: &RicciParams,
    abandon_below: Option<f64>,
    probe_note: impl Fn(usize) -> String,
) -> Result<RicciResult, RicciError> {
    let (scale, u0, eta, fit_err) = initial_metric(mesh, lengths, targets, probe)?;
    if let Some(e) = eta.iter().position(|x| !(x.is_finite() && *x >= -1.0)) {
        return Err(RicciError::Packing(CirclePackingError::InvalidEta { value: eta[e] }));
    }
    let mut flow = Flow::new(mesh, &eta, targets, params);
    let mut report = flow.new_report(&u0);
    let mut st = flow.start(&u0, &mut report)?;
    flow.abandon_below = abandon_below;
    let mut report = flow.iterate(&mut st, probe.tol, probe.max_iterations, report)?;
    flow.abandon_below = None;
    let done = st.iteration;
    report.note(initial_packing_note(params, scale, fit_err));
    report.note(probe_note(done));
    // the continuation's own checks (those of `ricci_flow_packing`)
    check_params(params)?;
    check_targets(mesh, params.geometry, targets, params.tol)?;
    let cap = done + params.max_iterations.saturating_sub(done).max(1);
    let mut report = flow.iterate(&mut st, params.tol, cap, report)?;
    flow.cholesky_note(&st, &mut report);
    let mut r = flow.finish(st, report)?;
    r.input_scale = scale;
    r.initial_length_error = fit_err;
    Ok(r)
}

/// [`ricci_flow`] from an explicit circle packing: weights `eta` per edge and initial
/// conformal factors `u0` per vertex (e.g. to restart, or to check uniqueness from different
/// starting points). `params.model` only labels the result.
pub fn ricci_flow_packing(
    mesh: &HalfEdgeMesh,
    eta: &[f64],
    u0: &[f64],
    targets: &Targets,
    params: &RicciParams,
) -> Result<RicciResult, RicciError> {
    check_params(params)?;
    if eta.len() != mesh.n_edges() {
        return Err(RicciError::Count { what: "edge weights", expected: mesh.n_edges(), got: eta.len() });
    }
    if u0.len() != mesh.n_vertices() {
        return Err(RicciError::Count { what: "initial conformal factors", expected: mesh.n_vertices(), got: u0.len() });
    }
    check_targets(mesh, params.geometry, targets, params.tol)?;
    if let Some(e) = eta.iter().position(|x| !(x.is_finite() && *x >= -1.0)) {
        return Err(RicciError::Packing(CirclePackingError::InvalidEta { value: eta[e] }));
    }
    Flow::new(mesh, eta, targets, params).run(u0)
}

/// The metric of a circle packing without any flow: radii, edge lengths, curvature and area
/// for weights `eta` (per edge) and conformal factors `u` (per vertex) in geometry `g`.
#[derive(Debug, Clone)]
pub struct PackingMetric {
    /// Radius per vertex.
    pub radii: Vec<f64>,
    /// Edge lengths.
    pub lengths: EdgeLengths,
    /// Per-face lengths, `face_lengths[f][k]` opposite corner `k`.
    pub face_lengths: Vec<[f64; 3]>,
    /// Curvature per vertex (`2π − Σθ` interior, `π − Σθ` boundary).
    pub curvature: Vec<f64>,
    /// Total area in geometry `g`.
    pub total_area: f64,
}

/// Evaluate the circle-packing metric `(u, eta)` in geometry `g` (dissertation Alg. 2 steps
/// 2–4): lengths from the packing cosine law, corner angles from the inverse cosine law (every
/// face checked with the certified triangle inequality), curvature by Eq. 3.16, and the total
/// area. Errors name the faces or vertices that are not valid.
pub fn evaluate_packing(mesh: &HalfEdgeMesh, g: Geometry, eta: &[f64], u: &[f64]) -> Result<PackingMetric, RicciError> {
    if eta.len() != mesh.n_edges() {
        return Err(RicciError::Count { what: "edge weights", expected: mesh.n_edges(), got: eta.len() });
    }
    if u.len() != mesh.n_vertices() {
        return Err(RicciError::Count { what: "conformal factors", expected: mesh.n_vertices(), got: u.len() });
    }
    let mut ev = Evaluator::new(mesh, g, eta);
    if let Err(bad) = ev.evaluate(u, false) {
        return Err(RicciError::InvalidInitialMetric { detail: bad.describe(&ev.face_v) });
    }
    let mut curvature = vec![0.0; mesh.n_vertices()];
    ev.curvature_into(&mut curvature);
    let face_lengths = ev.face_lengths();
    let total_area = total_area(g, &face_lengths)?;
    let lengths = EdgeLengths::new_unchecked(mesh, ev.l.clone())?;
    Ok(PackingMetric { radii: ev.r, lengths, face_lengths, curvature, total_area })
}

/// `Σ_f Area_f` (compensated) from per-face lengths.
fn total_area(g: Geometry, face_lengths: &[[f64; 3]]) -> Result<f64, RicciError> {
    let mut areas = Vec::with_capacity(face_lengths.len());
    for (f, &l) in face_lengths.iter().enumerate() {
        match cosine_law::triangle_area(g, l) {
            Ok(a) => areas.push(a),
            Err(e) => return Err(RicciError::InvalidInitialMetric { detail: format!("face {f}: {e}") }),
        }
    }
    Ok(crate::metric::curvature::total_curvature(&areas))
}

fn check_params(p: &RicciParams) -> Result<(), RicciError> {
    let bad = |name, value, reason| Err(RicciError::InvalidParameter { name, value, reason });
    if !(p.tol.is_finite() && p.tol > 0.0) {
        return bad("tol", p.tol, "must be finite and positive");
    }
    let ls = &p.line_search;
    if !(ls.shrink > 0.0 && ls.shrink < 1.0) {
        return bad("line_search.shrink", ls.shrink, "must lie in (0, 1)");
    }
    if !(ls.sufficient_decrease > 0.0 && ls.sufficient_decrease < 0.5) {
        return bad("line_search.sufficient_decrease", ls.sufficient_decrease, "must lie in (0, 0.5)");
    }
    if let Method::Gradient { step } = p.method {
        if !(step.is_finite() && step > 0.0) {
            return bad("method.step", step, "must be finite and positive");
        }
    }
    Ok(())
}

/// Per-vertex bounds and Gauss–Bonnet admissibility of the targets.
fn check_targets(mesh: &HalfEdgeMesh, g: Geometry, t: &Targets, tol: f64) -> Result<(), RicciError> {
    let n = mesh.n_vertices();
    if t.curvature.len() != n {
        return Err(RicciError::Count { what: "target curvatures", expected: n, got: t.curvature.len() });
    }
    if t.fixed.len() != n {
        return Err(RicciError::Count { what: "fixed-vertex flags", expected: n, got: t.fixed.len() });
    }
    if mesh.n_components() != 1 {
        return Err(RicciError::Disconnected { components: mesh.n_components() });
    }
    for v in 0..n {
        if t.fixed[v] {
            continue;
        }
        let k = t.curvature[v];
        if !k.is_finite() {
            return Err(RicciError::NonFiniteTarget { vertex: v, value: k });
        }
        let boundary = mesh.is_boundary_vertex(VertexId::from_idx(v));
        let bound = if boundary { PI } else { 2.0 * PI };
        if k >= bound {
            return Err(RicciError::TargetOutOfRange { vertex: v, value: k, bound, boundary });
        }
    }
    if t.fixed.iter().any(|&f| f) {
        return Ok(());
    }
    let chi = mesh.euler_characteristic();
    let two_pi_chi = 2.0 * PI * chi as f64;
    let sum = crate::metric::curvature::total_curvature(&t.curvature);
    let err = |detail: String| Err(RicciError::NotAdmissible { geometry: g, sum_targets: sum, two_pi_chi, chi, detail });
    match g {
        Geometry::Euclidean => {
            // The pinned Newton system concentrates any inconsistency at one vertex, so it
            // must stay well below the tolerance.
            let gap = crate::metric::curvature::total_curvature(&[sum, -two_pi_chi]).abs();
            if gap > 0.5 * tol {
                return err(format!(
                    "Euclidean Gauss-Bonnet needs sum K = 2*pi*chi; the gap {gap:.3e} exceeds tol/2 = {:.3e}",
                    0.5 * tol
                ));
            }
        }
        Geometry::Hyperbolic => {
            let area = sum - two_pi_chi;
            if !(area > 1e-12 * (1.0 + two_pi_chi.abs())) {
                return err(format!(
                    "hyperbolic Gauss-Bonnet gives area = sum K - 2*pi*chi = {area:.6e}, which must be positive"
                ));
            }
        }
        Geometry::Spherical => {
            let area = two_pi_chi - sum;
            if !(area > 1e-12 * (1.0 + two_pi_chi.abs())) {
                return err(format!(
                    "spherical Gauss-Bonnet gives area = 2*pi*chi - sum K = {area:.6e}, which must be positive"
                ));
            }
        }
    }
    Ok(())
}

/// The independent checks of a converged metric (from the `verify` crate, which recomputes
/// angles and curvature with its own formulas): certified triangle inequality on every face,
/// Gauss–Bonnet `Σ K_i + λ·Area = 2πχ`, and the curvature error on the active vertices.
pub fn final_checks(
    mesh: &HalfEdgeMesh,
    g: Geometry,
    face_lengths: &[[f64; 3]],
    target: &[f64],
    active: &[bool],
    tol: f64,
) -> Vec<Check> {
    final_checks_with_gb(mesh, g, face_lengths, target, active, tol).0
}

/// [`final_checks`] and the `verify` Gauss–Bonnet evaluation they were made from.
fn final_checks_with_gb(
    mesh: &HalfEdgeMesh,
    g: Geometry,
    face_lengths: &[[f64; 3]],
    target: &[f64],
    active: &[bool],
    tol: f64,
) -> (Vec<Check>, verify::gauss_bonnet::GaussBonnetReport) {
    let vg = match g {
        Geometry::Euclidean => verify::triangle_inequality::Geometry::Euclidean,
        Geometry::Hyperbolic => verify::triangle_inequality::Geometry::Hyperbolic,
        Geometry::Spherical => verify::triangle_inequality::Geometry::Spherical,
    };
    let tris = mesh.triangles();
    let mut out = vec![verify::triangle_inequality::triangle_inequality(face_lengths, vg)
        .check()
        .because("a metric is only defined when every face satisfies the triangle inequality of its geometry (exact)")];
    let nf = face_lengths.len() as f64;
    let gb_tol = 1e-10 + 1e-13 * nf;
    let gb = verify::gauss_bonnet::gauss_bonnet(tris, face_lengths, g.curvature(), gb_tol);
    out.push(gb.check().because(
        "Gauss-Bonnet holds exactly for any metric; the tolerance is the rounding of F angle sums (1e-13 per face) plus 1e-10",
    ));
    // Two independent f64 evaluations of the same angles: allow a rounding-level slack.
    let ce_tol = tol + 1e-13;
    if gb.curvature.len() == target.len() {
        out.push(
            verify::gauss_bonnet::curvature_error_masked(&gb.curvature, target, Some(active), ce_tol)
                .because("the flow's stopping tolerance, plus 1e-13 for two independent f64 evaluations of the same angles"),
        );
    } else {
        out.push(Check::at_most(
            "curvature_error",
            verify::UNBOUNDED,
            ce_tol,
            format!("verify recomputed {} curvatures for {} vertices", gb.curvature.len(), target.len()),
        ).because("the flow's stopping tolerance, plus 1e-13 for two independent f64 evaluations of the same angles"));
    }
    (out, gb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FaceId;

    /// The kept `verify` evaluation of a result is offered for exactly its own metric: the
    /// same triangles and lengths (and geometry); it equals a fresh `verify` call there, and a
    /// metric changed in one length (planted defect), another geometry or another mesh get
    /// `None`.
    #[test]
    fn verified_gauss_bonnet_is_offered_only_for_the_same_metric() {
        let m = crate::mesh::generate::disk_with_holes(2, 6).unwrap();
        let h = HalfEdgeMesh::new(&m).unwrap();
        let l = EdgeLengths::from_positions(&h, m.positions()).unwrap();
        let t = Targets::uniform(&h, 0.0, BoundaryTarget::GeodesicCurvature(0.0));
        let p = RicciParams { geometry: Geometry::Hyperbolic, initial_scale: InitialScale::MatchTargetArea, ..Default::default() };
        let r = ricci_flow(&h, &l, &t, &p).unwrap();
        let kept = r.verified_gauss_bonnet(&h, Geometry::Hyperbolic).expect("kept for its own metric");
        let fl: Vec<[f64; 3]> = (0..h.n_faces()).map(|f| r.lengths.face_lengths(&h, FaceId::from_idx(f))).collect();
        let fresh = verify::gauss_bonnet::gauss_bonnet(h.triangles(), &fl, -1.0, 1e-10 + 1e-13 * h.n_faces() as f64);
        assert_eq!(kept.curvature.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), fresh.curvature.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        assert_eq!(kept.area.map(f64::to_bits), fresh.area.map(f64::to_bits));
        assert_eq!((kept.euler_characteristic, &kept.is_boundary, kept.residual.to_bits()), (fresh.euler_characteristic, &fresh.is_boundary, fresh.residual.to_bits()));
        assert!(r.verified_gauss_bonnet(&h, Geometry::Euclidean).is_none());
        let mut changed = r.clone();
        let mut v = r.lengths.as_slice().to_vec();
        v[0] *= 1.0 + 1e-15;
        changed.lengths = EdgeLengths::new_unchecked(&h, v).unwrap();
        assert!(changed.verified_gauss_bonnet(&h, Geometry::Hyperbolic).is_none());
        let other = HalfEdgeMesh::new(&crate::mesh::generate::disk_with_holes(2, 7).unwrap()).unwrap();
        assert!(r.verified_gauss_bonnet(&other, Geometry::Hyperbolic).is_none());
    }

    /// Cross-check of the stale-factor solves ([`STALE_FACTOR_BELOW`]): the hyperbolic flow of
    /// a genus-2 surface with them and with every Newton matrix factored (`stale_factor_solves` off)
    /// takes the same iterations, the same curvature errors per iteration within 10 % (the
    /// forcing term keeps the superlinear rate), a final error within a hundredth of the
    /// tolerance of the exact one's, and the same conformal factors within 1e-10; the stale
    /// path factors fewer matrices (2 factorizations and 3 stale solves against 5 on 2.9k
    /// vertices). Planted by hand: with the forcing factor 10 instead of 0.1 an iteration more
    /// is taken (4 stale solves); with the final share 0.5 instead of 1e-2 the final error is
    /// 1.6e-12 against 3.6e-14 (the factors still agree within 1e-10); with 1e2 two more
    /// iterations are taken. Each fails the test.
    #[test]
    fn stale_factor_solves_keep_the_newton_iterates() {
        let m = crate::mesh::generate::genus_surface(2, 24).unwrap();
        let h = HalfEdgeMesh::new(&m).unwrap();
        let l = EdgeLengths::from_positions(&h, m.positions()).unwrap();
        let t = Targets::uniform(&h, 0.0, BoundaryTarget::GeodesicCurvature(0.0));
        let p = RicciParams { geometry: Geometry::Hyperbolic, initial_scale: InitialScale::MatchTargetArea, stale_factor_solves: true, ..Default::default() };
        let (_, u0, eta, _) = initial_metric(&h, &l, &t, &p).unwrap();
        let run = |stale_factor_solves: bool| {
            let p = RicciParams { stale_factor_solves, ..p };
            let mut flow = Flow::new(&h, &eta, &t, &p);
            let mut report = flow.new_report(&u0);
            let mut st = flow.start(&u0, &mut report).unwrap();
            let report = flow.iterate(&mut st, p.tol, p.max_iterations, report).unwrap();
            let factorizations = match &st.solver {
                Some(newton::Solver::Cholesky(c)) => c.n_factorizations(),
                _ => panic!("the hyperbolic flow factors by Cholesky"),
            };
            (st.u.clone(), report.residuals.clone(), factorizations, flow.stale_iterations.clone())
        };
        let (u_exact, res_exact, f_exact, stale_exact) = run(false);
        let (u_stale, res_stale, f_stale, stale) = run(true);
        assert!(stale_exact.is_empty());
        assert!(!stale.is_empty() && f_stale + stale.len() == f_exact, "factorizations {f_stale} + stale solves {stale:?} against {f_exact}");
        assert_eq!(res_stale.len(), res_exact.len(), "iterations: {res_stale:?} against {res_exact:?}");
        for (a, b) in res_stale.iter().zip(&res_exact) {
            assert!(*a <= p.tol || (a / b - 1.0).abs() <= 0.1, "curvature errors {res_stale:?} against {res_exact:?}");
        }
        // the last inexact step leaves at most a hundredth of the tolerance (2× margin)
        let (last, last_exact) = (res_stale[res_stale.len() - 1], res_exact[res_exact.len() - 1]);
        assert!(last <= last_exact + 2.0 * 1e-2 * p.tol, "final curvature error {last:e} against {last_exact:e} (tolerance {:e})", p.tol);
        let gap = u_stale.iter().zip(&u_exact).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
        assert!(gap <= 1e-10, "conformal factors differ by {gap:e}");
    }

}

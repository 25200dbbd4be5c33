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
use super::circle_packing::{initial_packing, radius_from_u, u_from_radius, CirclePackingError, PackingScheme};
use crate::hyperbolic::cosine_law::{self, check_lengths, Geometry};
use crate::linalg::sparse::csc_from_parts;
use crate::linalg::{LinalgError, SparseCholesky, SparseLu};
use crate::metric::{EdgeLengths, MetricError};
use crate::report::{Check, Report};
use crate::{EdgeId, FaceId, HalfEdgeMesh, VertexId};
use faer::sparse::SparseColMat;
use std::f64::consts::PI;

/// `π − fl(π)`: the rounding error of the f64 constant π.
const PI_LO: f64 = 1.2246467991473532e-16;
use thiserror::Error;

/// How many failing elements an error names at most.
const MAX_NAMED: usize = 8;
/// An accepted step shorter than this counts as a stalled iteration ...
const STALL_STEP: f64 = 1e-6;
/// ... and this many stalled iterations in a row, each limited by an invalid metric, end the
/// flow with [`RicciError::Degenerate`].
const STALL_ITERATIONS: usize = 5;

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
}

impl Default for LineSearch {
    fn default() -> Self {
        LineSearch { shrink: 0.5, sufficient_decrease: 1e-4, max_backtracks: 50 }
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
// the evaluator: lengths, angles, curvature and Hessian for given u

/// Why an evaluation at some `u` failed.
#[derive(Debug, Clone, Default)]
struct Invalid {
    vertices: Vec<usize>,
    faces: Vec<usize>,
    n_vertices: usize,
    n_faces: usize,
    reason: Option<String>,
    /// Only the Hessian failed (a non-finite entry): the lengths and angles are valid.
    hessian_only: bool,
}

impl Invalid {
    fn describe(&self, faces_v: &[[u32; 3]]) -> String {
        let mut s = String::new();
        if self.n_faces > 0 {
            let named: Vec<String> = self
                .faces
                .iter()
                .map(|&f| {
                    let t = faces_v[f];
                    format!("face {f} (vertices {}, {}, {})", t[0], t[1], t[2])
                })
                .collect();
            s.push_str(&format!(
                "{} face(s) violate the certified triangle inequality, e.g. {}",
                self.n_faces,
                named.join(", ")
            ));
        }
        if self.n_vertices > 0 {
            if !s.is_empty() {
                s.push_str("; ");
            }
            s.push_str(&format!(
                "{} vertex/vertices leave the admissible conformal factors, e.g. {:?}",
                self.n_vertices, self.vertices
            ));
        }
        if let Some(r) = &self.reason {
            if !s.is_empty() {
                s.push_str("; ");
            }
            s.push_str(r);
        }
        s
    }
}

/// Precomputed connectivity and buffers of one flow.
struct Evaluator<'a> {
    g: Geometry,
    eta: &'a [f64],
    n: usize,
    face_v: Vec<[u32; 3]>,
    /// Edge opposite corner k.
    face_e: Vec<[u32; 3]>,
    edge_v: Vec<[u32; 2]>,
    is_boundary: Vec<bool>,
    // per vertex
    r: Vec<f64>,
    sr: Vec<f64>,
    cr: Vec<f64>,
    // per edge
    l: Vec<f64>,
    sl: Vec<f64>,
    /// `∂l_e/∂u_a`, `∂l_e/∂u_b` for the edge `e = (a, b)` of `edge_v` (filled with the
    /// Hessian: each edge's are shared by its two faces)
    dl: Vec<[f64; 2]>,
    // per vertex
    angle_sum: Vec<f64>,
    /// Rounding error of `angle_sum` (compensated summation, TwoSum).
    angle_lo: Vec<f64>,
    // Hessian H = ∂K/∂u in CSC with a fixed pattern
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    val: Vec<f64>,
    face_pos: Vec<[u32; 9]>,
}

impl<'a> Evaluator<'a> {
    fn new(mesh: &HalfEdgeMesh, g: Geometry, eta: &'a [f64]) -> Evaluator<'a> {
        let n = mesh.n_vertices();
        let nf = mesh.n_faces();
        let ne = mesh.n_edges();
        let mut face_v = Vec::with_capacity(nf);
        let mut face_e = Vec::with_capacity(nf);
        for f in 0..nf {
            let fid = FaceId::from_idx(f);
            let vs = mesh.face_vertices(fid);
            let es = mesh.face_edges(fid);
            face_v.push([vs[0].0, vs[1].0, vs[2].0]);
            // face_edges[k] joins corners k, k+1: opposite corner k+2.
            face_e.push([es[1].0, es[2].0, es[0].0]);
        }
        let edge_v = (0..ne)
            .map(|e| {
                let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
                [a.0, b.0]
            })
            .collect();
        let is_boundary = (0..n).map(|v| mesh.is_boundary_vertex(VertexId::from_idx(v))).collect();
        // Pattern: vertex adjacency plus diagonal, rows sorted per column: per column its
        // face neighbours (two per incident face) and itself, in one flat buffer (no
        // per-vertex allocation), sorted and deduplicated.
        let mut start = vec![0usize; n + 1];
        for t in &face_v {
            for &v in t {
                start[v as usize + 1] += 2;
            }
        }
        for j in 0..n {
            start[j + 1] += start[j] + 1;
        }
        let mut fill: Vec<usize> = start[..n].to_vec();
        let mut flat = vec![0usize; start[n]];
        for t in &face_v {
            for k in 0..3 {
                let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
                flat[fill[a]] = b;
                fill[a] += 1;
                flat[fill[b]] = a;
                fill[b] += 1;
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(start[n]);
        col_ptr.push(0);
        for j in 0..n {
            let rows = &mut flat[start[j]..start[j + 1]];
            rows[rows.len() - 1] = j;
            rows.sort_unstable();
            let first = row_idx.len();
            for &i in rows.iter() {
                if row_idx.len() == first || row_idx[row_idx.len() - 1] != i {
                    row_idx.push(i);
                }
            }
            col_ptr.push(row_idx.len());
        }
        drop(flat);
        let pos = |i: usize, j: usize| -> u32 {
            let s = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            // (i, j) is in the pattern by construction
            (col_ptr[j] + s.binary_search(&i).unwrap_or(0)) as u32
        };
        let face_pos = face_v
            .iter()
            .map(|t| {
                let mut p = [0u32; 9];
                for a in 0..3 {
                    for b in 0..3 {
                        p[3 * a + b] = pos(t[a] as usize, t[b] as usize);
                    }
                }
                p
            })
            .collect();
        let nnz = row_idx.len();
        Evaluator {
            g,
            eta,
            n,
            face_v,
            face_e,
            edge_v,
            is_boundary,
            r: vec![0.0; n],
            sr: vec![0.0; n],
            cr: vec![0.0; n],
            l: vec![0.0; ne],
            sl: vec![0.0; ne],
            dl: vec![[0.0; 2]; ne],
            angle_sum: vec![0.0; n],
            angle_lo: vec![0.0; n],
            col_ptr,
            row_idx,
            val: vec![0.0; nnz],
            face_pos,
        }
    }

    /// Lengths, angles and curvature at `u` (and the Hessian when `hessian`). On failure the
    /// buffers hold garbage and the failing elements are returned.
    fn evaluate(&mut self, u: &[f64], hessian: bool) -> Result<(), Invalid> {
        let g = self.g;
        let mut bad = Invalid::default();
        for (i, &ui) in u.iter().enumerate() {
            match radius_from_u(g, ui) {
                Ok(r) => {
                    self.r[i] = r;
                    match g {
                        Geometry::Euclidean => {
                            self.sr[i] = r;
                            self.cr[i] = 1.0;
                        }
                        Geometry::Hyperbolic => {
                            self.sr[i] = r.sinh();
                            self.cr[i] = r.cosh();
                        }
                        Geometry::Spherical => {
                            let (s, c) = r.sin_cos();
                            self.sr[i] = s;
                            self.cr[i] = c;
                        }
                    }
                }
                Err(_) => {
                    bad.n_vertices += 1;
                    if bad.vertices.len() < MAX_NAMED {
                        bad.vertices.push(i);
                    }
                }
            }
        }
        if bad.n_vertices > 0 {
            return Err(bad);
        }
        for (e, &[a, b]) in self.edge_v.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            match edge_length(g, self.r[a], self.r[b], self.sr[a], self.sr[b], self.eta[e]) {
                Some((l, sl)) => {
                    self.l[e] = l;
                    self.sl[e] = sl;
                    if hessian {
                        let eta = self.eta[e];
                        self.dl[e] = [self.dl_du(a, b, eta, l, sl), self.dl_du(b, a, eta, l, sl)];
                    }
                }
                None => {
                    bad.reason = Some(format!(
                        "edge {e} (vertices {a}-{b}) has no length for radii {}, {} and weight {}",
                        self.r[a], self.r[b], self.eta[e]
                    ));
                    return Err(bad);
                }
            }
        }
        self.angle_sum.iter_mut().for_each(|x| *x = 0.0);
        self.angle_lo.iter_mut().for_each(|x| *x = 0.0);
        if hessian {
            self.val.iter_mut().for_each(|x| *x = 0.0);
        }
        for f in 0..self.face_v.len() {
            let t = self.face_v[f];
            let es = self.face_e[f];
            let l = [self.l[es[0] as usize], self.l[es[1] as usize], self.l[es[2] as usize]];
            let data = match check_lengths(g, l).and_then(|_| cosine_law::angle_data_unchecked(g, l, hessian)) {
                Ok(d) => d,
                Err(_) => {
                    bad.n_faces += 1;
                    if bad.faces.len() < MAX_NAMED {
                        bad.faces.push(f);
                    }
                    continue;
                }
            };
            if bad.n_faces > 0 {
                // the evaluation fails: the remaining faces are only counted (same test, same
                // flag), their angle sums and Hessian entries would be discarded
                continue;
            }
            for k in 0..3 {
                // TwoSum: the rounding of each addition is kept in angle_lo
                let v = t[k] as usize;
                let (a, b) = (self.angle_sum[v], data.theta[k]);
                let s = a + b;
                let bb = s - a;
                self.angle_lo[v] += (a - (s - bb)) + (b - bb);
                self.angle_sum[v] = s;
            }
            if hessian {
                let d = cosine_law::derivatives_from_data(&data);
                // M[m][c] = ∂l_m/∂u_c for the edge m opposite corner m (zero for c = m).
                let mut m = [[0.0f64; 3]; 3];
                for k in 0..3 {
                    let (a, b) = ((k + 1) % 3, (k + 2) % 3);
                    let e = es[k] as usize;
                    // the edge's derivatives in its own vertex order (the same evaluation of
                    // `dl_du` the face would make)
                    let [d0, d1] = self.dl[e];
                    if t[a] == self.edge_v[e][0] {
                        m[k][a] = d0;
                        m[k][b] = d1;
                    } else {
                        m[k][a] = d1;
                        m[k][b] = d0;
                    }
                }
                let mut jac = [[0.0f64; 3]; 3];
                for i in 0..3 {
                    for c in 0..3 {
                        jac[i][c] = d[i][0] * m[0][c] + d[i][1] * m[1][c] + d[i][2] * m[2][c];
                    }
                }
                for i in 0..3 {
                    for c in (i + 1)..3 {
                        let s = 0.5 * (jac[i][c] + jac[c][i]);
                        jac[i][c] = s;
                        jac[c][i] = s;
                    }
                }
                if g == Geometry::Euclidean {
                    for i in 0..3 {
                        jac[i][i] = -(jac[i][(i + 1) % 3] + jac[i][(i + 2) % 3]);
                    }
                }
                let p = &self.face_pos[f];
                for a in 0..3 {
                    for b in 0..3 {
                        // H = ∂K/∂u = −Σ ∂θ/∂u
                        self.val[p[3 * a + b] as usize] -= jac[a][b];
                    }
                }
            }
        }
        if bad.n_faces > 0 {
            return Err(bad);
        }
        if hessian {
            if let Some(p) = self.val.iter().position(|v| !v.is_finite()) {
                bad.reason = Some(format!("Hessian entry {p} is not finite"));
                bad.hessian_only = true;
                return Err(bad);
            }
        }
        Ok(())
    }

    /// `∂l/∂u_a` for the edge `(a, b)` with weight `eta`, length `l`, `S(l)` = `sl`.
    #[inline(always)]
    fn dl_du(&self, a: usize, b: usize, eta: f64, l: f64, sl: f64) -> f64 {
        let (ra, rb) = (self.r[a], self.r[b]);
        match self.g {
            // l ∂l/∂r_a = r_a + r_b η, ∂r/∂u = r.
            Geometry::Euclidean => ra * (ra + rb * eta) / l,
            // sinh l ∂l/∂r_a = sinh r_a cosh r_b + cosh r_a sinh r_b η, ∂r/∂u = sinh r.
            Geometry::Hyperbolic => {
                let num = if eta < 0.0 {
                    (ra - rb).sinh() + self.cr[a] * self.sr[b] * (1.0 + eta)
                } else {
                    self.sr[a] * self.cr[b] + self.cr[a] * self.sr[b] * eta
                };
                self.sr[a] * num / sl
            }
            // sin l ∂l/∂r_a = sin r_a cos r_b + cos r_a sin r_b η, ∂r/∂u = sin r.
            Geometry::Spherical => {
                let num = if eta < 0.0 {
                    (ra - rb).sin() + self.cr[a] * self.sr[b] * (1.0 + eta)
                } else {
                    self.sr[a] * self.cr[b] + self.cr[a] * self.sr[b] * eta
                };
                self.sr[a] * num / sl
            }
        }
    }

    /// Curvature `K_i` from the current angle sums.
    /// `K_i = 2π − Σθ` (π at boundary vertices), evaluated without the two systematic
    /// roundings of a naive f64 evaluation: the angle sum is compensated (TwoSum) and the
    /// rounding of `2π` itself (`2π − fl(2π) ≈ 2.4e-16`) is added back. Without the latter
    /// every converged vertex is left with a true curvature of +2.4e-16, which sums to
    /// `V·2.4e-16` over the surface (1.9e-10 at 786k vertices) and shows as a relation
    /// residual of the Fuchsian group growing linearly with the mesh size.
    fn curvature_into(&self, k: &mut [f64]) {
        for i in 0..self.n {
            let (full, lo) = if self.is_boundary[i] { (PI, PI_LO) } else { (2.0 * PI, 2.0 * PI_LO) };
            k[i] = ((full - self.angle_sum[i]) - self.angle_lo[i]) + lo;
        }
    }

    fn face_lengths(&self) -> Vec<[f64; 3]> {
        self.face_e
            .iter()
            .map(|es| [self.l[es[0] as usize], self.l[es[1] as usize], self.l[es[2] as usize]])
            .collect()
    }

    fn matrix(&self) -> SparseColMat<usize, f64> {
        csc_from_parts(self.n, self.n, self.col_ptr.clone(), self.row_idx.clone(), self.val.clone())
    }

    /// Replace the rows and columns of `held` vertices by the identity.
    fn hold_rows(&mut self, held: &[bool]) {
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                if held[i] || held[j] {
                    self.val[p] = if i == j { 1.0 } else { 0.0 };
                }
            }
        }
    }
}

/// Circle-packing edge length and `S(l)` (`l`, `sinh l`, `sin l`) from radii `r` and their
/// `S(r)` (the same cancellation-free forms as [`super::circle_packing::edge_length`]).
#[inline(always)]
fn edge_length(g: Geometry, ra: f64, rb: f64, sa: f64, sb: f64, eta: f64) -> Option<(f64, f64)> {
    if !(eta.is_finite() && eta >= -1.0) {
        return None;
    }
    let p = 1.0 + eta;
    let (l, sl) = match g {
        Geometry::Euclidean => {
            let d = ra - rb;
            let l = (d * d + 2.0 * ra * rb * p).sqrt();
            (l, l)
        }
        Geometry::Hyperbolic => {
            let h = (0.5 * (ra - rb)).sinh();
            let s = h * h + 0.5 * sa * sb * p;
            let q = s.sqrt();
            // sinh l = 2 sinh(l/2) cosh(l/2) = 2 q sqrt(1 + q²)
            (2.0 * q.asinh(), 2.0 * q * (1.0 + s).sqrt())
        }
        Geometry::Spherical => {
            let h = (0.5 * (ra - rb)).sin();
            let prod = 0.5 * sa * sb;
            let s = h * h + prod * p;
            let c0 = (0.5 * (ra + rb)).cos();
            let c = c0 * c0 + prod * (1.0 - eta);
            if c < 0.0 {
                return None;
            }
            let l = 2.0 * s.sqrt().atan2(c.sqrt());
            (l, l.sin())
        }
    };
    (l.is_finite() && l > 0.0 && sl.is_finite()).then_some((l, sl))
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
/// checks. A probe that does not reach `probe_tol` is [`RicciError::NotConverged`] with
/// `tol = probe_tol`; the report's residuals and iterations cover both stages, its notes
/// are the probe's, the initial packing's, `probe_note(probe iterations)` and the
/// continuation's.
pub(crate) fn ricci_flow_probed(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    targets: &Targets,
    params: &RicciParams,
    probe: &RicciParams,
    probe_note: impl Fn(usize) -> String,
) -> Result<RicciResult, RicciError> {
    let (scale, u0, eta, fit_err) = initial_metric(mesh, lengths, targets, probe)?;
    if let Some(e) = eta.iter().position(|x| !(x.is_finite() && *x >= -1.0)) {
        return Err(RicciError::Packing(CirclePackingError::InvalidEta { value: eta[e] }));
    }
    let mut flow = Flow::new(mesh, &eta, targets, params);
    let mut report = flow.new_report(&u0);
    let mut st = flow.start(&u0, &mut report)?;
    let mut report = flow.iterate(&mut st, probe.tol, probe.max_iterations, report)?;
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

enum Solver {
    Cholesky(SparseCholesky),
    Lu(SparseLu),
}

/// The iterate of a [`Flow`] and what its iterations reuse (the Newton matrix and its
/// factorization: one symbolic analysis for the whole flow, whatever its stages).
struct FlowState {
    u: Vec<f64>,
    k: Vec<f64>,
    grad: Vec<f64>,
    residual: f64,
    solver: Option<Solver>,
    matrix: Option<SparseColMat<usize, f64>>,
    /// Iterations done since the flow's start.
    iteration: usize,
    /// The evaluator's Hessian is that of `u`.
    hessian_at_u: bool,
    /// The evaluator's lengths and angles are those of `u`.
    evaluated_at_u: bool,
}

struct Flow<'a> {
    mesh: &'a HalfEdgeMesh,
    ev: Evaluator<'a>,
    targets: &'a Targets,
    params: RicciParams,
    /// Vertices held in the linear system: fixed ones plus the Euclidean pin.
    held: Vec<bool>,
    /// Vertices whose curvature is enforced.
    active: Vec<bool>,
    /// Euclidean flow without fixed vertices: gauge-fix Σδ = 0.
    gauge: bool,
    pin: Option<usize>,
}

fn norm2(x: &[f64]) -> f64 {
    let m = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * x.iter().map(|v| (v / m) * (v / m)).sum::<f64>().sqrt()
}

impl<'a> Flow<'a> {
    fn new(mesh: &'a HalfEdgeMesh, eta: &'a [f64], targets: &'a Targets, params: &RicciParams) -> Flow<'a> {
        let ev = Evaluator::new(mesh, params.geometry, eta);
        let n = mesh.n_vertices();
        let active: Vec<bool> = targets.fixed.iter().map(|&f| !f).collect();
        let mut held = targets.fixed.clone();
        let gauge = params.geometry == Geometry::Euclidean && !held.iter().any(|&h| h);
        let pin = if gauge && n > 0 { Some(0) } else { None };
        if let Some(p) = pin {
            held[p] = true;
        }
        Flow { mesh, ev, targets, params: *params, held, active, gauge, pin }
    }

    /// `g = K − K̄` on active vertices (0 elsewhere) and the max curvature error.
    fn gradient(&self, k: &[f64], out: &mut [f64]) -> f64 {
        let mut worst = 0.0f64;
        for i in 0..k.len() {
            if self.active[i] {
                let d = k[i] - self.targets.curvature[i];
                out[i] = d;
                worst = worst.max(d.abs());
            } else {
                out[i] = 0.0;
            }
        }
        worst
    }

    fn algorithm_name(&self) -> String {
        let m = match self.params.method {
            Method::Newton => "newton",
            Method::Gradient { .. } => "gradient",
        };
        let g = match self.params.geometry {
            Geometry::Euclidean => "euclidean",
            Geometry::Hyperbolic => "hyperbolic",
            Geometry::Spherical => "spherical",
        };
        format!("ricci_flow_{m}_{g}")
    }

    fn run(mut self, u0: &[f64]) -> Result<RicciResult, RicciError> {
        let mut report = self.new_report(u0);
        let mut st = self.start(u0, &mut report)?;
        let (tol, cap) = (self.params.tol, self.params.max_iterations);
        let mut report = self.iterate(&mut st, tol, cap, report)?;
        self.cholesky_note(&st, &mut report);
        self.finish(st, report)
    }

    fn new_report(&self, u0: &[f64]) -> Report {
        let mut report = Report::new(&self.algorithm_name());
        if let Some(p) = self.pin {
            report.note(format!(
                "Euclidean gauge: vertex {p} pinned in the Newton system, steps shifted to sum(du) = 0 (sum u stays {:.17e})",
                u0.iter().sum::<f64>()
            ));
        }
        report
    }

    /// Evaluate the start `u0` (its residual is the report's first).
    fn start(&mut self, u0: &[f64], report: &mut Report) -> Result<FlowState, RicciError> {
        let n = self.mesh.n_vertices();
        let u = u0.to_vec();
        let mut k = vec![0.0; n];
        let mut grad = vec![0.0; n];
        // Newton: the start's Hessian with its angles (the first iteration needs it; the
        // angles do not depend on the flag). A start whose Hessian is not finite is judged on
        // its angles (the first iteration evaluates it again and fails as before); one
        // invalid with the Hessian is evaluated again without it, as before, for the verdict.
        let mut hessian_at_u = false;
        let with_hessian = matches!(self.params.method, Method::Newton) && self.ev.evaluate(&u, true).is_ok_and(|()| {
            hessian_at_u = true;
            true
        });
        if !with_hessian {
            if let Err(bad) = self.ev.evaluate(&u, false) {
                return Err(RicciError::InvalidInitialMetric { detail: bad.describe(&self.ev.face_v) });
            }
        }
        self.ev.curvature_into(&mut k);
        let residual = self.gradient(&k, &mut grad);
        report.residuals.push(residual);
        Ok(FlowState { u, k, grad, residual, solver: None, matrix: None, iteration: 0, hessian_at_u, evaluated_at_u: true })
    }

    fn cholesky_note(&self, st: &FlowState, report: &mut Report) {
        if let Some(Solver::Cholesky(c)) = &st.solver {
            report.note(format!(
                "sparse Cholesky: one symbolic analysis, {} numeric factorizations, {} nonzeros in L",
                c.n_factorizations(),
                c.nnz_factor()
            ));
        }
    }

    /// Newton / gradient iterations from `st` until the curvature error is below `tol` (and
    /// its sum below `tol·√n`), at most until iteration `max_iterations` (counted from the
    /// flow's start). The solver (symbolic analysis, pattern) and the evaluation at the
    /// iterate stay in `st`, so a later call continues exactly as one run would.
    fn iterate(&mut self, st: &mut FlowState, tol: f64, max_iterations: usize, mut report: Report) -> Result<Report, RicciError> {
        let n = self.mesh.n_vertices();
        // the state's parts as locals (put back at the end; an error ends the flow)
        let mut u = std::mem::take(&mut st.u);
        let mut k = std::mem::take(&mut st.k);
        let mut grad = std::mem::take(&mut st.grad);
        let mut residual = st.residual;
        let mut solver = st.solver.take();
        let mut matrix = st.matrix.take();
        let mut iteration = st.iteration;
        let mut hessian_at_u = st.hessian_at_u;
        // Also require the *sum* of the errors to be small: by Gauss–Bonnet it is the error of
        // the total area (H², S²), and the last Newton step can leave a smooth residual whose
        // maximum is below `tol` but whose sum grows with the number of vertices.
        let n_active = self.active.iter().filter(|&&a| a).count().max(1);
        let sum_tol = tol * (n_active as f64).sqrt();
        let sum_error = |g: &[f64]| crate::metric::curvature::total_curvature(g).abs();
        let mut total_error = sum_error(&grad);
        let mut delta = vec![0.0; n];
        let mut trial = vec![0.0; n];
        let mut k_trial = vec![0.0; n];
        let mut g_trial = vec![0.0; n];
        let mut stalled = 0usize;
        let ls = self.params.line_search;
        // Newton: each trial is evaluated with its Hessian, so an accepted one needs no second
        // evaluation at the next iteration (the angles do not depend on the Hessian flag)
        let trial_hessian = matches!(self.params.method, Method::Newton);
        while !(residual < tol && total_error < sum_tol) {
            if iteration >= max_iterations {
                report.iterations = iteration;
                return Err(RicciError::NotConverged {
                    iterations: iteration,
                    residual,
                    total_error,
                    tol,
                    report: Box::new(report),
                });
            }
            // ---- search direction
            match self.params.method {
                Method::Newton => {
                    // the accepted trial of the last line search was evaluated with its
                    // Hessian (the same lengths and angles): the buffers already hold `u`'s
                    if !hessian_at_u {
                        if let Err(bad) = self.ev.evaluate(&u, true) {
                            // cannot happen at an accepted iterate; report rather than panic
                            return Err(RicciError::InvalidInitialMetric { detail: bad.describe(&self.ev.face_v) });
                        }
                    }
                    if self.held.iter().any(|&h| h) {
                        self.ev.hold_rows(&self.held);
                    }
                    let mat = match matrix.as_mut() {
                        Some(m) => {
                            m.val_mut().copy_from_slice(&self.ev.val);
                            m
                        }
                        None => matrix.insert(self.ev.matrix()),
                    };
                    let lin = |source| RicciError::Linalg { iteration, source };
                    // Cholesky in E² and H² (positive definite Hessian); LU in S², and from the
                    // first iteration whose Hessian is not positive definite (inversive distances
                    // far from 1 can make the energy non-convex): Newton's direction still
                    // decreases the merit ‖K − K̄‖ whenever H is nonsingular.
                    let chol_failed = match solver.as_mut() {
                        None if self.params.geometry == Geometry::Spherical => {
                            solver = Some(Solver::Lu(SparseLu::new(mat).map_err(lin)?));
                            None
                        }
                        None => {
                            let mut c = SparseCholesky::analyze(mat).map_err(lin)?;
                            match c.factor(mat) {
                                Ok(()) => {
                                    solver = Some(Solver::Cholesky(c));
                                    None
                                }
                                Err(LinalgError::NotPositiveDefinite(msg)) => Some(msg),
                                Err(e) => return Err(lin(e)),
                            }
                        }
                        Some(Solver::Cholesky(c)) => match c.factor(mat) {
                            Ok(()) => None,
                            Err(LinalgError::NotPositiveDefinite(msg)) => Some(msg),
                            Err(e) => return Err(lin(e)),
                        },
                        Some(Solver::Lu(l)) => {
                            l.refactor(mat).map_err(lin)?;
                            None
                        }
                    };
                    if let Some(msg) = chol_failed {
                        report.note(format!(
                            "iteration {iteration}: the Hessian is not positive definite ({msg}); Newton steps use sparse LU from here on"
                        ));
                        solver = Some(Solver::Lu(SparseLu::new(mat).map_err(lin)?));
                    }
                    let rhs: Vec<f64> = (0..n).map(|i| if self.held[i] { 0.0 } else { -grad[i] }).collect();
                    let solved = match solver.as_ref() {
                        Some(Solver::Cholesky(c)) => c.solve(&rhs),
                        Some(Solver::Lu(l)) => l.solve(&rhs),
                        None => Err(LinalgError::Solver("no factorization".into())),
                    }
                    .map_err(lin)?;
                    if solved.residual > 1e-8 {
                        report.note(format!(
                            "iteration {iteration}: Newton system solved to relative residual {:.3e}",
                            solved.residual
                        ));
                    }
                    delta.copy_from_slice(&solved.x);
                }
                Method::Gradient { step } => {
                    for i in 0..n {
                        delta[i] = -step * grad[i];
                    }
                }
            }
            for i in 0..n {
                if self.targets.fixed[i] {
                    delta[i] = 0.0;
                }
            }
            if self.gauge {
                let mean = delta.iter().sum::<f64>() / n as f64;
                delta.iter_mut().for_each(|d| *d -= mean);
            }
            // ---- line search
            let g0 = norm2(&grad);
            let slope0: f64 = grad.iter().zip(&delta).map(|(a, b)| a * b).sum();
            let mut t = 1.0f64;
            let mut accepted = false;
            let mut last_invalid: Option<Invalid> = None;
            let mut first_invalid: Option<Invalid> = None;
            let (mut n_invalid, mut n_no_decrease) = (0usize, 0usize);
            let mut new_residual = residual;
            let mut trial_has_hessian = false;
            for _ in 0..=ls.max_backtracks {
                for i in 0..n {
                    trial[i] = u[i] + t * delta[i];
                }
                let mut evaluated = self.ev.evaluate(&trial, trial_hessian);
                trial_has_hessian = trial_hessian;
                if evaluated.as_ref().is_err_and(|bad| bad.hessian_only) {
                    // the metric is valid: judge it without the Hessian (a non-finite
                    // Hessian entry is the next iteration's failure, as it was before the
                    // evaluations were shared)
                    evaluated = Ok(());
                    trial_has_hessian = false;
                }
                match evaluated {
                    Err(bad) => {
                        n_invalid += 1;
                        if first_invalid.is_none() {
                            first_invalid = Some(bad.clone());
                        }
                        last_invalid = Some(bad);
                    }
                    Ok(()) => {
                        last_invalid = None;
                        self.ev.curvature_into(&mut k_trial);
                        let r = self.gradient(&k_trial, &mut g_trial);
                        let ok = match self.params.method {
                            Method::Newton => norm2(&g_trial) <= (1.0 - ls.sufficient_decrease * t) * g0,
                            Method::Gradient { .. } => {
                                let slope: f64 = g_trial.iter().zip(&delta).map(|(a, b)| a * b).sum();
                                slope <= (1.0 - 2.0 * ls.sufficient_decrease) * slope0.abs()
                            }
                        };
                        if ok && r.is_finite() {
                            accepted = true;
                            new_residual = r;
                            break;
                        }
                        n_no_decrease += 1;
                    }
                }
                t *= ls.shrink;
            }
            let degenerate = |bad: Invalid, step: f64, report: Report| {
                let detail = bad.describe(&self.ev.face_v);
                let face_vertices = bad.faces.iter().map(|&f| self.ev.face_v[f].map(|v| v as usize)).collect();
                RicciError::Degenerate {
                    iteration,
                    faces: bad.faces,
                    face_vertices,
                    vertices: bad.vertices,
                    step,
                    detail,
                    report: Box::new(report),
                }
            };
            if !accepted {
                report.iterations = iteration;
                let tried = t / ls.shrink;
                return Err(match last_invalid {
                    Some(bad) => degenerate(bad, tried, report),
                    None => RicciError::LineSearch { iteration, residual, report: Box::new(report) },
                });
            }
            if t < 1.0 {
                let mut msg = format!(
                    "iteration {iteration}: step length {t:e} after {} rejected trial(s): {n_invalid} with an invalid metric, {n_no_decrease} without sufficient decrease",
                    n_invalid + n_no_decrease
                );
                if let Some(bad) = &first_invalid {
                    msg.push_str(&format!(" (first invalid: {})", bad.describe(&self.ev.face_v)));
                }
                report.note(msg);
            }
            // Stall: the line search keeps the metric valid only with vanishing steps, i.e. the
            // iterates press against the boundary of the admissible metrics.
            if t < STALL_STEP {
                stalled += 1;
            } else {
                stalled = 0;
            }
            if stalled >= STALL_ITERATIONS {
                if let Some(bad) = first_invalid {
                    report.iterations = iteration;
                    return Err(degenerate(bad, t, report));
                }
            }
            hessian_at_u = trial_has_hessian;
            std::mem::swap(&mut u, &mut trial);
            std::mem::swap(&mut k, &mut k_trial);
            std::mem::swap(&mut grad, &mut g_trial);
            residual = new_residual;
            total_error = sum_error(&grad);
            report.residuals.push(residual);
            iteration += 1;
        }
        report.iterations = iteration;
        // the evaluator's buffers hold the last evaluation: the accepted trial, now `u` (or
        // the start's, with no iteration)
        *st = FlowState { u, k, grad, residual, solver, matrix, iteration, hessian_at_u, evaluated_at_u: true };
        Ok(report)
    }

    /// Final lengths, area and the independent checks.
    fn finish(mut self, st: FlowState, mut report: Report) -> Result<RicciResult, RicciError> {
        let FlowState { u, k, evaluated_at_u, .. } = st;
        // the lengths and radii of `u` (the iterations leave its evaluation in the buffers)
        if !evaluated_at_u {
            if let Err(bad) = self.ev.evaluate(&u, false) {
                return Err(RicciError::InvalidInitialMetric { detail: bad.describe(&self.ev.face_v) });
            }
        }
        let g = self.params.geometry;
        let mesh = self.mesh;
        let lengths = EdgeLengths::new_unchecked(mesh, self.ev.l.clone())?;
        let face_lengths = self.ev.face_lengths();
        let total_area = total_area(g, &face_lengths)?;
        let (checks, gb) = final_checks_with_gb(mesh, g, &face_lengths, &self.targets.curvature, &self.active, self.params.tol);
        for c in checks {
            report.push_check(c);
        }
        let verified = std::sync::Arc::new(VerifiedMetric {
            geometry: g,
            triangles: mesh.triangles().to_vec(),
            lengths: lengths.as_slice().to_vec(),
            gauss_bonnet: gb,
        });
        report.lenient = self.params.policy == crate::report::CheckPolicy::Lenient;
        let radii = std::mem::take(&mut self.ev.r);
        let result = RicciResult {
            geometry: g,
            model: self.params.model,
            u,
            radii,
            eta: self.ev.eta.to_vec(),
            lengths,
            curvature: k,
            total_area,
            input_scale: 1.0,
            initial_length_error: 0.0,
            report,
            verified: Some(verified),
        };
        let policy = self.params.policy;
        result.report.clone().gate(result, policy).map_err(RicciError::CheckFailed)
    }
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
    use crate::ricci::circle_packing::triangle_angles_and_jacobian;
    use rand::{Rng, SeedableRng};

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

    /// The optimized per-face Jacobian of the evaluator equals the reference
    /// `triangle_angles_and_jacobian` (tested against central differences there).
    #[test]
    fn evaluator_hessian_matches_reference_jacobian() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mesh = HalfEdgeMesh::from_triangles(3, &[[0, 1, 2]]).unwrap();
        for g in [Geometry::Euclidean, Geometry::Hyperbolic, Geometry::Spherical] {
            let mut tested = 0;
            while tested < 200 {
                let r: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.05..1.2));
                let eta_f: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.5..2.0));
                let Ok(reference) = triangle_angles_and_jacobian(g, r, eta_f) else { continue };
                // eta per EdgeId: edge of face_edges[k] joins corners k, k+1 (opposite k+2)
                let es = mesh.face_edges(FaceId::from_idx(0));
                let mut eta = vec![0.0; 3];
                for k in 0..3 {
                    eta[es[k].idx()] = eta_f[(k + 2) % 3];
                }
                let u: Vec<f64> = r.iter().map(|&ri| u_from_radius(g, ri).unwrap()).collect();
                let mut ev = Evaluator::new(&mesh, g, &eta);
                ev.evaluate(&u, true).unwrap();
                let h = ev.matrix();
                for a in 0..3 {
                    assert!((ev.angle_sum[a] - reference.angles[a]).abs() <= 1e-15 * 4.0, "{g:?}");
                    for b in 0..3 {
                        let got = {
                            let col = &ev.row_idx[ev.col_ptr[b]..ev.col_ptr[b + 1]];
                            let p = ev.col_ptr[b] + col.iter().position(|&i| i == a).unwrap();
                            h.val()[p]
                        };
                        let want = -reference.jacobian[a][b];
                        assert!(
                            (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                            "{g:?} r {r:?} eta {eta_f:?} ({a},{b}): {got} vs {want}"
                        );
                    }
                }
                tested += 1;
            }
        }
    }
}

//! The Laplace–Beltrami spectrum of a triangulated surface with a given metric (dissertation
//! Def. 6.2, Eq. 6.6–6.9): the `k` smallest eigenpairs of `L φ = λ M φ`, with `L` the
//! positive semi-definite cotangent Laplacian of the edge lengths (library sign, NOTES.md:
//! `L_ij = −½(cot α_ij + cot β_ij)`, `L_ii = −Σ_j L_ij`) and `M` one of
//!
//! * [`MassMatrix::Lumped`] (default): barycentric, `M_ii = ⅓ Σ_{f∋i} A_f` — the usual
//!   discretisation of `−Δ φ = λ φ`, whose eigenvalues converge to the smooth ones
//!   (a unit sphere: `l(l+1)` with multiplicity `2l+1`);
//! * [`MassMatrix::Consistent`]: the P1 finite-element mass, `M_ij = A_f/12` per face on an
//!   edge, `M_ii = Σ_{f∋i} A_f/6`;
//! * [`MassMatrix::None`]: `M = I`, the plain cotangent Laplacian of Def. 6.2 (the chapter's
//!   convention for the heat-diffusion metric, eigenvalues in units of 1/length⁰).
//!
//! Solved by [`crate::linalg::eigen::smallest_eigenpairs`] (shift-invert thick-restart Lanczos
//! on faer's sparse Cholesky of `L + σM`); every result is checked by
//! `verify::spectrum::check_eigenpairs` from the plain triplets of `L` and `M`, plus a
//! Sylvester inertia count that certifies no eigenvalue below the gap after `λ_{k−1}` was
//! missed (clusters complete), and gated by the report policy.
use crate::dec::laplace::{cotan_laplacian, mass_lumped};
use crate::dec::DecError;
use crate::linalg::eigen::{smallest_eigenpairs, EigenMethod, EigenOptions, Mass};
use crate::linalg::{LinalgError, Triplets};
use crate::metric::angles::face_areas;
use crate::metric::{EdgeLengths, MetricError};
use crate::report::{CheckFailure, CheckPolicy, Report};
use crate::{FaceId, HalfEdgeMesh};
use faer::sparse::SparseColMat;
use serde::{Deserialize, Serialize};
use thiserror::Error;
use verify::check::Check;
use verify::spectrum::{check_eigenpairs, SpectrumTolerances};

/// Which mass matrix the pencil `L φ = λ M φ` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MassMatrix {
    /// Barycentric lumped mass: one third of the incident face areas per vertex.
    #[default]
    Lumped,
    /// The consistent P1 finite-element mass matrix.
    Consistent,
    /// No mass (`M = I`): the plain cotangent Laplacian (Def. 6.2).
    None,
}

impl std::str::FromStr for MassMatrix {
    type Err = String;
    fn from_str(s: &str) -> Result<MassMatrix, String> {
        match s {
            "lumped" => Ok(MassMatrix::Lumped),
            "consistent" => Ok(MassMatrix::Consistent),
            "none" => Ok(MassMatrix::None),
            _ => Err(format!("unknown mass matrix {s:?} (expected lumped, consistent or none)")),
        }
    }
}

/// Parameters of [`lbo_spectrum`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumParams {
    /// Number of eigenpairs (the smallest), capped at the number of vertices. Default 50.
    pub k: usize,
    /// The mass matrix. Default [`MassMatrix::Lumped`].
    pub mass: MassMatrix,
    /// Lanczos convergence tolerance (relative Ritz residual of the shift-inverted operator;
    /// see [`EigenOptions::tol`]). Default `1e-10`.
    pub tol: f64,
    /// Maximum thick restarts of the Lanczos iteration. Default 1000.
    pub max_restarts: usize,
    /// Seed of the Lanczos start vector (results are deterministic per seed).
    pub seed: u64,
    /// Gate (default) or lenient.
    pub policy: CheckPolicy,
}

impl Default for SpectrumParams {
    fn default() -> Self {
        let e = EigenOptions::default();
        SpectrumParams { k: 50, mass: MassMatrix::Lumped, tol: e.tol, max_restarts: e.max_restarts, seed: e.seed, policy: CheckPolicy::Gate }
    }
}

/// Errors of [`lbo_spectrum`].
#[derive(Debug, Error)]
pub enum SpectrumError {
    /// A check of the result failed: the full report and the [`Spectrum`] (see
    /// [`crate::report`]; `CheckPolicy::Lenient` returns `Ok` instead).
    #[error(transparent)]
    CheckFailed(Box<CheckFailure>),
    /// The metric does not fit the mesh or is invalid.
    #[error(transparent)]
    Metric(#[from] MetricError),
    /// Building the Laplacian or the mass failed (degenerate face, wrong array length).
    #[error(transparent)]
    Dec(#[from] DecError),
    /// The eigensolver failed (non-positive mass, `L` indefinite, no convergence).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// A vertex has zero mass (isolated vertex or only zero-area faces), so `M` is singular.
    #[error("vertex {vertex} has mass {mass:e}: M is not positive definite (isolated vertex or degenerate incident faces)")]
    SingularMass {
        /// The vertex.
        vertex: usize,
        /// Its mass.
        mass: f64,
    },
    /// Invalid parameters.
    #[error("invalid spectrum parameter: {0}")]
    Params(String),
}

/// The mass of a pencil, owned.
#[derive(Debug, Clone)]
pub enum PencilMass {
    /// `M = I`.
    Identity,
    /// `M = diag(m)`.
    Diagonal(Vec<f64>),
    /// Sparse `M` (both triangles).
    Sparse(SparseColMat<usize, f64>),
}

/// The matrices of the pencil `L φ = λ M φ` of a mesh with a metric.
#[derive(Debug, Clone)]
pub struct Pencil {
    /// The positive semi-definite cotangent Laplacian (both triangles).
    pub l: SparseColMat<usize, f64>,
    /// The mass.
    pub mass: PencilMass,
}

impl Pencil {
    /// The mass as the solver's view.
    pub fn mass_view(&self) -> Mass<'_> {
        match &self.mass {
            PencilMass::Identity => Mass::Identity,
            PencilMass::Diagonal(d) => Mass::Diagonal(d),
            PencilMass::Sparse(m) => Mass::Sparse(m),
        }
    }
    /// Triplets `(row, col, value)` of `L` (both triangles).
    pub fn l_triplets(&self) -> Vec<(usize, usize, f64)> {
        csc_triplets(&self.l)
    }
    /// Triplets of `M`; `None` for `M = I`.
    pub fn m_triplets(&self) -> Option<Vec<(usize, usize, f64)>> {
        match &self.mass {
            PencilMass::Identity => None,
            PencilMass::Diagonal(d) => Some(d.iter().enumerate().map(|(i, &v)| (i, i, v)).collect()),
            PencilMass::Sparse(m) => Some(csc_triplets(m)),
        }
    }
}

fn csc_triplets(a: &SparseColMat<usize, f64>) -> Vec<(usize, usize, f64)> {
    let a = a.as_ref();
    let mut t = Vec::new();
    for j in 0..a.ncols() {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            t.push((i, j, v));
        }
    }
    t
}

/// The consistent P1 mass matrix: per face `f` of area `A_f`, `A_f/6` on the diagonal of each
/// corner and `A_f/12` on each pair of its corners (both triangles stored). `Σ_ij M_ij` is the
/// total area.
pub fn consistent_mass(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Result<SparseColMat<usize, f64>, SpectrumError> {
    let a = face_areas(mesh, lengths)?;
    let n = mesh.n_vertices();
    let mut t = Triplets::with_capacity(n, n, 9 * mesh.n_faces());
    for f in 0..mesh.n_faces() {
        let v = mesh.face_vertices(FaceId::from_idx(f));
        let af = a[f];
        for p in 0..3 {
            for q in 0..3 {
                t.push(v[p].idx(), v[q].idx(), if p == q { af / 6.0 } else { af / 12.0 });
            }
        }
    }
    Ok(t.to_csc()?)
}

/// The pencil `(L, M)` of `mesh` with metric `lengths` and the chosen mass. Errors name a
/// vertex of zero mass.
pub fn pencil(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, mass: MassMatrix) -> Result<Pencil, SpectrumError> {
    lengths.check_mesh(mesh)?;
    let l = cotan_laplacian(mesh, lengths)?;
    let lumped = mass_lumped(mesh, lengths)?;
    if let Some(i) = lumped.iter().position(|m| !(m.is_finite() && *m > 0.0)) {
        return Err(SpectrumError::SingularMass { vertex: i, mass: lumped[i] });
    }
    let mass = match mass {
        MassMatrix::Lumped => PencilMass::Diagonal(lumped),
        MassMatrix::Consistent => PencilMass::Sparse(consistent_mass(mesh, lengths)?),
        MassMatrix::None => PencilMass::Identity,
    };
    Ok(Pencil { l, mass })
}

/// The `k` smallest Laplace–Beltrami eigenpairs and the report.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// Eigenvalues `λ_0 ≤ λ_1 ≤ …` (ascending; `λ_0 = 0` on a closed connected mesh).
    pub eigenvalues: Vec<f64>,
    /// Eigenvectors, one per eigenvalue, indexed by `VertexId`, `M`-orthonormal
    /// (`φ_iᵀ M φ_j = δ_ij`; Euclidean-orthonormal for [`MassMatrix::None`]). Signs are
    /// arbitrary.
    pub eigenvectors: Vec<Vec<f64>>,
    /// The mass matrix used.
    pub mass: MassMatrix,
    /// The eigenvalue after the last returned one (the solver's guard pairs), if computed.
    pub next_eigenvalue: Option<f64>,
    /// Iterations, residuals (`‖Lφ − λMφ‖₂/‖φ‖₂` per pair), checks, measurements, timings.
    pub report: Report,
}

/// The `k` smallest eigenpairs of the Laplace–Beltrami operator of `mesh` with metric
/// `lengths` (Def. 6.2; Eq. 6.6–6.9): `L φ = λ M φ`, `L` the positive semi-definite cotangent
/// Laplacian of the lengths, `M` chosen by [`SpectrumParams::mass`].
///
/// The report holds: `iterations` = applications of the shift-inverted operator;
/// `residuals` = per pair `‖Lφ − λMφ‖₂ / ‖φ‖₂`; the checks `eigen_residual_max` (normwise
/// backward error), `eigen_m_orthonormality` (`max |ΦᵀMΦ − I|`), `eigen_ascending`,
/// `eigen_nonnegative`, on a closed connected mesh `eigen_null_value` and
/// `eigen_null_constant` (all from `verify::spectrum`), and `eigen_count_below_gap`
/// (Sylvester inertia: the number of eigenvalues below a threshold in the widest relative
/// gap from `λ_{k−1}` on equals the number computed below it); measurements `spectral_gap` (`λ_1 − λ_0`), `gap_after_k`
/// (`λ_k − λ_{k−1}`), `shift`, `factor_nnz`; timings `factor`, `lanczos`, `inertia`,
/// `checks`.
pub fn lbo_spectrum(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, params: &SpectrumParams) -> Result<Spectrum, SpectrumError> {
    if params.k == 0 {
        return Err(SpectrumError::Params("k must be at least 1".into()));
    }
    if !(params.tol.is_finite() && params.tol > 0.0 && params.tol < 1e-2) {
        return Err(SpectrumError::Params(format!("tol must be in (0, 1e-2), got {}", params.tol)));
    }
    let mut report = Report::new("lbo_spectrum");
    let t = std::time::Instant::now();
    let pen = pencil(mesh, lengths, params.mass)?;
    report.time("assemble", t.elapsed().as_secs_f64());
    let opts = EigenOptions {
        tol: params.tol,
        max_restarts: params.max_restarts,
        seed: params.seed,
        ..EigenOptions::default()
    };
    let n = mesh.n_vertices();
    let k = params.k.min(n);
    let pairs = smallest_eigenpairs(&pen.l, pen.mass_view(), k, &opts)?;
    report.iterations = pairs.operator_applications;
    report.time("factor", pairs.factor_seconds);
    report.time("lanczos", pairs.solve_seconds);
    report.time("inertia", pairs.inertia_seconds);
    report.measure("inertia_overlapped_seconds", pairs.inertia_overlapped_seconds, "seconds of the first inertia count, run beside the last Lanczos cycles or the back-transformation (inside the lanczos stage)");
    report.measure("inertia_early", if pairs.inertia_early { 1.0 } else { 0.0 }, "1: the inertia count was started beside the last Lanczos cycles (threshold from the Ritz values at a restart, confirmed by the final pairs)");
    let ph = pairs.phases;
    for (name, secs) in [
        ("lanczos.solves", ph.solves),
        ("lanczos.mass", ph.mass),
        ("lanczos.orthogonalisation", ph.orthogonalisation),
        ("lanczos.restarts", ph.restarts),
        ("lanczos.rayleigh_ritz", ph.rayleigh_ritz),
        ("lanczos.back_transform", ph.back_transform),
    ] {
        report.time(name, secs);
    }
    report.note(match pairs.method {
        EigenMethod::Dense => format!("dense generalized eigendecomposition (n = {n} small)"),
        EigenMethod::ShiftInvertLanczos => format!(
            "shift-invert thick-restart Lanczos (faer) on the Cholesky factor of L + sigma M, sigma = {:e}; {} of {} requested pairs (k + guard) converged",
            pairs.shift, pairs.converged, k
        ),
    });
    let closed_connected = mesh.boundary_loops().is_empty() && mesh.n_components() == 1;
    let t = std::time::Instant::now();
    let lt = pen.l_triplets();
    let mt = pen.m_triplets();
    let sc = check_eigenpairs(n, &lt, mt.as_deref(), &pairs.values, &pairs.vectors, closed_connected, &SpectrumTolerances::default());
    report.checks.extend(sc.checks);
    report.residuals = sc.residuals;
    report.time("checks", t.elapsed().as_secs_f64());
    match pairs.inertia_count {
        Some(ic) => {
            report.push_check(
                Check::at_most(
                    "eigen_count_below_gap",
                    (ic.below as f64 - ic.expected as f64).abs(),
                    0.0,
                    format!(
                        "{} eigenvalues of the pencil below tau = {:e} by Sylvester inertia of L - tau M (min |pivot|/|diag| = {:e}), {} computed below tau ({k} returned)",
                        ic.below, ic.threshold, ic.min_relative_pivot, ic.expected
                    ),
                )
                .because("Sylvester's law of inertia counts the eigenvalues below tau exactly; a difference means a member of a cluster was missed"),
            );
        }
        None => report.note("inertia count skipped: no gap after the last eigenvalue (k = n, or a cluster straddles k)"),
    }
    if pairs.values.len() >= 2 {
        report.measure("spectral_gap", pairs.values[1] - pairs.values[0], "lambda_1 - lambda_0 (eigenvalue units)");
    }
    if let (Some(next), Some(last)) = (pairs.next_value, pairs.values.last()) {
        report.measure("gap_after_k", next - last, "lambda_k - lambda_{k-1}: the next eigenvalue after the returned ones");
    }
    report.measure("m_orthonormality", sc.orthonormality, "max |Phi^T M Phi - I|");
    report.measure("shift", pairs.shift, "sigma of the factored L + sigma M (0: dense path)");
    report.measure("deflations", pairs.deflations as f64, "deflated Lanczos runs that recovered eigenvalues the inertia count showed missing");
    report.measure("restarts", pairs.restarts as f64, "thick restarts of the Lanczos iteration");
    report.measure("factor_nnz", pairs.factor_nnz as f64, "nonzeros of the Cholesky factor");
    report.measure("sweep_top_share", pairs.sweep_split.0, "share of the triangular sweeps' entries in the serial top part of the elimination tree");
    report.measure("sweep_bin_share", pairs.sweep_split.1, "share of the triangular sweeps' entries in the heaviest parallel subtree bin");
    report.measure("reorth_skipped", pairs.phases.reorth_skipped as f64, "Lanczos blocks accepted after the local pass (overlap with the basis <= 1e-12, measured): no full Gram-Schmidt pass");
    report.measure("reorth_full", pairs.phases.reorth_full as f64, "Lanczos blocks that needed the full block Gram-Schmidt pass");
    report.measure("reorth_second", pairs.phases.reorth_second as f64, "Lanczos blocks that needed a second full pass (DGKS)");
    report.measure("reorth_columns", pairs.phases.reorth_columns as f64, "basis vectors the updated blocks were projected against (those with an overlap above 0.5e-12), summed over the blocks of reorth_full");
    report.measure("reorth_columns_possible", pairs.phases.reorth_columns_possible as f64, "the basis sizes at the updated blocks, summed (what full updates would stream)");
    report.measure("threads", pairs.threads as f64, "threads of the Lanczos iteration (the result does not depend on it)");
    let spectrum = Spectrum {
        eigenvalues: pairs.values,
        eigenvectors: pairs.vectors,
        mass: params.mass,
        next_eigenvalue: pairs.next_value,
        report,
    };
    if params.policy == CheckPolicy::Lenient {
        let mut s = spectrum;
        s.report.lenient = true;
        return Ok(s);
    }
    let rep = spectrum.report.clone();
    rep.gate(spectrum, params.policy).map_err(SpectrumError::CheckFailed)
}

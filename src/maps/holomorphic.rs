//! Holomorphic 1-forms on closed surfaces of genus `g ≥ 1` (dissertation §3.4, Alg. 1), the
//! flat torus of a genus-1 surface with its conformal modulus τ, and the global conformal
//! parameterization of genus `g ≥ 2` surfaces with its zeros.
//!
//! Pipeline of [`holomorphic_basis`]:
//! 1. **Homology**: tree–cotree generators `γ_1 … γ_{2g}` ([`generators`], §3.1).
//! 2. **Cohomology**: for each simple cycle `γ_k`, the closed integer 1-form `τ_k = dh_k` of
//!    §3.4 (slice along `γ_k`, `h_k = 1` on `γ_k⁺`, 0 elsewhere; [`dual_cochain`]), so that
//!    `∮_b τ_k = γ_k · b` for every loop `b`.
//! 3. **Harmonic projection** (§3.4 "Harmonic 1-form Basis"): `ω_k = τ_k + d g_k` with
//!    `δ(τ_k + d g_k) = 0`, `δ = −⋆d⋆` (NOTES.md), i.e. the Neumann problem
//!    `L g_k = −d0ᵀ ⋆₁ τ_k` with the cotangent Laplacian `L = d0ᵀ ⋆₁ d0` (Eq. 3.5–3.6). One
//!    Cholesky factorization (one vertex pinned) serves all `2g` right-hand sides.
//! 4. **Conjugates** (Eq. 3.14–3.15): `⋆ω_i = Σ_j C_ij ω_j` with
//!    `Σ_j C_ij ∫ω_k∧ω_j = ∫ω_k∧⋆ω_i` for every `k`, i.e. `W Cᵀ = B`, with the wedge
//!    (Eq. 3.8) `W_kj = ∫ω_k∧ω_j` and the star-wedge (Eq. 3.9–3.10, the Whitney L² product;
//!    Eq. 3.11 as printed is wrong, see [`crate::dec::wedge`]) `B_ki = ∫ω_k∧⋆ω_i`. On closed
//!    forms the Whitney interpolant is constant per face, so `B` equals the cotangent
//!    (diagonal-star) product `Σ_e w_e ω_k(e) ω_i(e)` exactly.
//! 5. **Holomorphic basis**: `η_k = ω_k + i⋆ω_k` (§2.3.3), and its periods on the generators.
//!
//! Checks and verdict: every check of the reports comes from the independent `verify` crate
//! (`verify::forms`, `verify::periods`, `verify::flips`, `verify::cauchy_riemann`) on plain
//! data, each with a finite tolerance and its reason; a failed check makes
//! [`holomorphic_basis`], [`torus_map`] and [`global_parameterization`] return
//! [`MapError::CheckFailed`] with the report and the result, unless
//! [`HolomorphicParams::policy`] is [`CheckPolicy::Lenient`] (the policy of [`crate::report`]).
//!
//! Conventions: `⋆dx = dy` (Eq. 6.5, rotation by +90° in the oriented tangent plane), so
//! `∫ ω∧⋆ω = ∫|ω|² dA > 0` and `η = du + i dv` for a holomorphic `u + iv`.
use super::periods::{
    check_sliced, conformality_check, edge_list, face_lengths, form_checks, integrate_sliced, layout_checks,
    loop_period, loop_vertices, CheckTolerances,
};
use super::MapError;
use crate::dec::laplace::{codifferential, cotan_weights, laplacian_from_weights};
use crate::dec::operators::{apply_d0, halfedge_form};
use crate::dec::wedge::{star_wedge_integral, wedge_integral};
use crate::linalg::NeumannSolver;
use crate::metric::EdgeLengths;
use crate::report::{CheckPolicy, Report};
use crate::topology::cut::{cut_graph_with_report, slice, Sliced};
use crate::topology::loops::dual_cochain;
use crate::topology::tree_cotree::{generators, Generators};
use crate::{HalfEdgeMesh, HalfedgeId, VertexId};
use nalgebra::DMatrix;

/// Parameters of [`holomorphic_basis`], [`torus_map`] and [`global_parameterization`].
#[derive(Debug, Clone, PartialEq)]
pub struct HolomorphicParams {
    /// Base point of the tree–cotree generators (default: vertex 0).
    pub root: Option<VertexId>,
    /// Tolerances of the report's checks (relative form residuals, `max |μ|` fold test).
    pub tolerances: CheckTolerances,
    /// Largest accepted `max_ij |(C² + I)_ij|` (dimensionless): the discrete conjugation
    /// should square to `−1`; the deviation measures the discretization error (default 0.05;
    /// measured 3.4e-4 … 9e-3 on the corpus tori, 1.3e-2 on eight.off, 4.0e-2 on the coarse
    /// `genus_surface(3, 6)`).
    pub conjugacy_tolerance: f64,
    /// The conformality promise: the layout of [`torus_map`] / [`global_parameterization`] has
    /// area-weighted mean `|μ|` at most `constant · h` (`h` = mean side / √area,
    /// `verify::cauchy_riemann::BeltramiReport::conformality_check`). Default `None`: the
    /// algorithm's own promise, [`TORUS_CONFORMALITY_CONSTANT`] or
    /// [`GLOBAL_CONFORMALITY_CONSTANT`].
    pub conformality_constant: Option<f64>,
    /// [`global_parameterization`] only: the complex coefficients `c_k = [re, im]` of the
    /// integrated form `η = Σ_k c_k η_k` (default `None`: `η = η_1`, the first basis form).
    pub coefficients: Option<Vec<[f64; 2]>>,
    /// What a failed check does (default [`CheckPolicy::Gate`]: the function returns
    /// [`MapError::CheckFailed`] carrying the report and the result; `Lenient`: `Ok`, with
    /// `report.lenient` set). See [`crate::report`].
    pub policy: CheckPolicy,
}

/// The conformality promise of [`torus_map`] (see [`HolomorphicParams::conformality_constant`]):
/// area-weighted mean `|μ| ≤ 5 h`. Measured `mean |μ| / h`: 0.63–0.64 on torus.off and its
/// two midpoint refinements, 1.31–1.33 on knot.obj, 2.19–2.21 on kitten.nf20k.off, 2.26–2.30
/// on rocker-arm.obj (input and one refinement: the ratio is constant, so the mean is O(h)),
/// 0.72–1.12 on generated tori; 5 is about 2.2× the largest. A smooth stretch
/// `Im z ↦ 1.3 Im z` has `|μ| = 0.13` on every face and fails once `h < 0.026`.
pub const TORUS_CONFORMALITY_CONSTANT: f64 = 5.0;

/// The conformality promise of [`global_parameterization`]: area-weighted mean `|μ| ≤ 6 h`.
/// Near the `2g − 2` zeros the map folds (|μ| ≥ 1 on a few faces, whose area share is
/// O(h²)); measured `mean |μ| / h`: 1.65–1.73 on eight.off and its refinement, 2.67–2.75 on
/// `genus_surface(3, 6)` and its refinement, 1.93 on `genus_surface(2, 8)`; 6 is about 2.2×
/// the largest.
pub const GLOBAL_CONFORMALITY_CONSTANT: f64 = 6.0;

impl Default for HolomorphicParams {
    fn default() -> Self {
        HolomorphicParams {
            root: None,
            tolerances: CheckTolerances::default(),
            conjugacy_tolerance: 0.05,
            conformality_constant: None,
            coefficients: None,
            policy: CheckPolicy::Gate,
        }
    }
}

/// A basis of holomorphic 1-forms `η_k = ω_k + i⋆ω_k`, `k = 1 … 2g` (indices from 0), with
/// all the intermediate data. Per-edge forms are stored along `edge_halfedge(e)`.
#[derive(Debug, Clone)]
pub struct HolomorphicBasis {
    /// Genus `g`.
    pub genus: usize,
    /// The tree–cotree generators; `generators.genus_loops[j]` is the loop `γ_j` the periods
    /// are taken on.
    pub generators: Generators,
    /// `τ_k`: the closed integer 1-form dual to `γ_k` (`∮_b τ_k = γ_k · b`).
    pub cohomology: Vec<Vec<f64>>,
    /// `ω_k = τ_k + d g_k`: harmonic (`dω_k = 0`, `δω_k = 0`), cohomologous to `τ_k`.
    pub harmonic: Vec<Vec<f64>>,
    /// `⋆ω_k = Σ_j C[k][j] ω_j`.
    pub conjugate: Vec<Vec<f64>>,
    /// `C` of Eq. 3.15 (row `k`: the coefficients of `⋆ω_k` in the basis `ω_j`).
    pub conjugate_coefficients: Vec<Vec<f64>>,
    /// `W_ij = ∫ ω_i∧ω_j` (Eq. 3.8): the intersection pairing of the classes.
    pub wedge: Vec<Vec<f64>>,
    /// `B_ij = ∫ ω_i∧⋆ω_j` (Eq. 3.10): the Gram matrix (L² inner products).
    pub inner_products: Vec<Vec<f64>>,
    /// `periods[k][j] = [Re, Im] ∮_{γ_j} η_k = [∮ ω_k, ∮ ⋆ω_k]`.
    pub periods: Vec<Vec<[f64; 2]>>,
    /// `∮_{γ_j} τ_k` (integers): the periods of the cohomology basis, `= γ_k · γ_j`.
    pub integer_periods: Vec<Vec<i64>>,
}

impl HolomorphicBasis {
    /// `η = Σ_k c_k η_k` for complex coefficients `c_k = [re, im]`, returned as its real and
    /// imaginary parts `(α, β)`, `η = α + iβ`:
    /// `α = Σ (Re c_k ω_k − Im c_k ⋆ω_k)`, `β = Σ (Im c_k ω_k + Re c_k ⋆ω_k)`.
    pub fn combine(&self, coefficients: &[[f64; 2]]) -> Result<(Vec<f64>, Vec<f64>), MapError> {
        if coefficients.len() != self.harmonic.len() {
            return Err(MapError::InvalidParameter(format!(
                "{} coefficients given for a basis of {} holomorphic forms",
                coefficients.len(),
                self.harmonic.len()
            )));
        }
        if coefficients.iter().flatten().any(|x| !x.is_finite()) {
            return Err(MapError::InvalidParameter("non-finite coefficient".into()));
        }
        let ne = self.harmonic.first().map_or(0, |w| w.len());
        let (mut re, mut im) = (vec![0.0; ne], vec![0.0; ne]);
        for (k, c) in coefficients.iter().enumerate() {
            for e in 0..ne {
                let (w, s) = (self.harmonic[k][e], self.conjugate[k][e]);
                re[e] += c[0] * w - c[1] * s;
                im[e] += c[1] * w + c[0] * s;
            }
        }
        Ok((re, im))
    }

    /// `[Re, Im] ∮_{γ_j} η` for `η = Σ_k c_k η_k` (from the stored periods).
    pub fn combined_periods(&self, coefficients: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let n = self.periods.first().map_or(0, |p| p.len());
        (0..n)
            .map(|j| {
                let mut p = [0.0, 0.0];
                for (k, c) in coefficients.iter().enumerate() {
                    if let Some(q) = self.periods.get(k).and_then(|r| r.get(j)) {
                        p[0] += c[0] * q[0] - c[1] * q[1];
                        p[1] += c[0] * q[1] + c[1] * q[0];
                    }
                }
                p
            })
            .collect()
    }
}

pub(crate) fn topology_string(mesh: &HalfEdgeMesh) -> String {
    let g = mesh.genus().map_or("undefined".to_string(), |g| g.to_string());
    format!(
        "genus {g}, {} boundary loops, {} components, chi {}",
        mesh.boundary_loops().len(),
        mesh.n_components(),
        mesh.euler_characteristic()
    )
}

/// Solve the small dense system `A X = B` (columns of `B` are right-hand sides).
pub(crate) fn dense_solve(a: &[Vec<f64>], b: &[Vec<f64>], what: &str) -> Result<Vec<Vec<f64>>, MapError> {
    let n = a.len();
    let m = b.first().map_or(0, |r| r.len());
    let am = DMatrix::from_fn(n, n, |i, j| a[i][j]);
    let bm = DMatrix::from_fn(n, m, |i, j| b[i][j]);
    let x = am
        .lu()
        .solve(&bm)
        .ok_or_else(|| MapError::Solver(format!("{what}: the {n}x{n} matrix is singular")))?;
    if x.iter().any(|v| !v.is_finite()) {
        return Err(MapError::Solver(format!("{what}: the {n}x{n} matrix is numerically singular")));
    }
    Ok((0..n).map(|i| (0..m).map(|j| x[(i, j)]).collect()).collect())
}

/// Harmonic projection `ω = τ + d g` with `δω = 0` at every vertex (the Neumann problem
/// `L g = −d0ᵀ ⋆₁ τ`, compatible because `Σ_v (d0ᵀ x)_v = 0`), for several closed forms
/// sharing one factorization ([`NeumannSolver`]). Returns the harmonic forms and the
/// relative residuals of the solves.
pub(crate) fn harmonic_projection(
    mesh: &HalfEdgeMesh,
    weights: &[f64],
    forms: &[Vec<f64>],
) -> Result<(Vec<Vec<f64>>, Vec<f64>), MapError> {
    if forms.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let lap = laplacian_from_weights(mesh, weights)?;
    let solver = NeumannSolver::new(&lap)?;
    let mut out = Vec::with_capacity(forms.len());
    let mut res = Vec::with_capacity(forms.len());
    for t in forms {
        let rhs: Vec<f64> = codifferential(mesh, weights, t, None)?.into_iter().map(|x| -x).collect();
        let s = solver.solve(&rhs)?;
        let dg = apply_d0(mesh, &s.x)?;
        out.push(t.iter().zip(&dg).map(|(a, b)| a + b).collect());
        res.push(s.residual);
    }
    Ok((out, res))
}

/// A basis of holomorphic 1-forms of a closed surface of genus `g ≥ 1` (§3.4, Alg. 1):
/// tree–cotree homology → dual cohomology cochains `τ_k` → harmonic forms `ω_k` with
/// `δ(τ_k + d g_k) = 0` → conjugates from `W Cᵀ = B` (Eq. 3.14–3.15) → `η_k = ω_k + i⋆ω_k`,
/// with the periods `∮_{γ_j} η_k` (see the module docs for the equations).
///
/// Errors: [`MapError::WrongTopology`] unless the mesh is connected, closed, with genus ≥ 1;
/// metric/solver errors; [`MapError::CheckFailed`] (report and `HolomorphicBasis` inside,
/// `failure.result::<HolomorphicBasis>()`) when a check fails, unless
/// `params.policy` is `Lenient`. Every check comes from `verify`: closedness and harmonicity
/// of every `ω_k` and `⋆ω_k` (`verify::forms`), the conjugation (Eq. 3.14 residual and
/// `max |C² + I|`, `verify::periods::conjugation`), the periods of `ω_k` against the integer
/// periods of `τ_k` and the stored periods (`verify::periods`), the integer intersection form
/// `W` and the positive definite Gram matrix `B`. Solve residuals go to `report.residuals`.
pub fn holomorphic_basis(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &HolomorphicParams,
) -> Result<(HolomorphicBasis, Report), MapError> {
    let (basis, mut report) = basis_with_checks(mesh, lengths, params)?;
    report.lenient = params.policy == CheckPolicy::Lenient;
    let basis = report.gate(basis, params.policy).map_err(MapError::CheckFailed)?;
    Ok((basis, report))
}

/// Largest accepted `max B_ii / min pivot` of the Gram matrix (see
/// `verify::periods::positive_definite_check`).
pub(crate) const GRAM_CONDITION_TOLERANCE: f64 = 1e8;
/// Why [`GRAM_CONDITION_TOLERANCE`] is what it is.
pub(crate) const GRAM_REASON: &str = "B is the Gram matrix of 2g independent harmonic forms: measured max B_ii / min pivot <= 52 (knot.obj) on the corpus; a pivot below 1e-8 of the diagonal means numerically dependent forms (entries carry ~1e-14 relative rounding)";

/// [`holomorphic_basis`] without the verdict: the basis and its full report.
fn basis_with_checks(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &HolomorphicParams,
) -> Result<(HolomorphicBasis, Report), MapError> {
    for (name, v) in [
        ("conjugacy_tolerance", params.conjugacy_tolerance),
        ("conformality_constant", params.conformality_constant.unwrap_or(1.0)),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(MapError::InvalidParameter(format!("{name} = {v} must be finite and positive")));
        }
    }
    lengths.check_mesh(mesh)?;
    let genus = mesh.genus();
    if mesh.n_components() != 1 || !mesh.boundary_loops().is_empty() || genus.unwrap_or(0) < 1 {
        return Err(MapError::WrongTopology {
            expected: "a connected closed surface of genus >= 1".into(),
            found: topology_string(mesh),
        });
    }
    let genus = genus.unwrap_or(0);
    let mut report = Report::new("holomorphic_basis");
    let gens = generators(mesh, lengths.as_slice(), params.root)?;
    // the tree-cotree's own self-checks become measurements; the checks are verify's
    // (generator count here, basis property through the unimodular intersection form below)
    for c in &gens.report.checks {
        report.measure(&format!("tree_cotree_{}", c.name), c.value, c.detail.clone());
    }
    report.push_check(
        verify::periods::generator_count_check(mesh.triangles(), gens.genus_cycles.len(), 0.0)
            .because("topology is exact: a closed genus-g surface has 2g generators"),
    );
    let n = gens.genus_cycles.len();
    if n != 2 * genus {
        return Err(MapError::Solver(format!("tree-cotree returned {n} generators for genus {genus}")));
    }
    let mut cohomology = Vec::with_capacity(n);
    for c in &gens.genus_cycles {
        cohomology.push(dual_cochain(mesh, c)?.into_iter().map(f64::from).collect::<Vec<f64>>());
    }
    let weights = cotan_weights(mesh, lengths)?;
    let (harmonic, residuals) = harmonic_projection(mesh, &weights, &cohomology)?;
    report.residuals.extend(&residuals);
    report.note(format!(
        "harmonic projection: {n} Neumann solves on one Cholesky factorization, max relative residual {:.3e}",
        residuals.iter().fold(0.0f64, |m, r| m.max(*r))
    ));
    // Eq. 3.14-3.15
    let mut wedge = vec![vec![0.0; n]; n];
    let mut gram = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            if j > i {
                wedge[i][j] = wedge_integral(mesh, &harmonic[i], &harmonic[j])?;
                wedge[j][i] = -wedge[i][j];
            }
            if j >= i {
                gram[i][j] = star_wedge_integral(mesh, lengths, &harmonic[i], &harmonic[j])?;
                gram[j][i] = gram[i][j];
            }
        }
    }
    // W Cᵀ = B
    let ct = dense_solve(&wedge, &gram, "conjugate system W C^T = B (Eq. 3.15)")?;
    let coeffs: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| ct[j][i]).collect()).collect();
    let ne = mesh.n_edges();
    let conjugate: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut s = vec![0.0; ne];
            for (j, c) in coeffs[i].iter().enumerate() {
                for (x, w) in s.iter_mut().zip(&harmonic[j]) {
                    *x += c * w;
                }
            }
            s
        })
        .collect();
    let tris = mesh.triangles().to_vec();
    let edges = edge_list(mesh);
    let fl = face_lengths(mesh, lengths);
    let conj = verify::periods::conjugation(&tris, &edges, &fl, &harmonic, &conjugate);
    report.push_check(conj.defining_check(1e-9).because(
        "W C^T = B is a 2g x 2g solve of O(1) entries: Eq. 3.14 holds to rounding (measured <= 1.5e-16); a wrong conjugate misses it by O(1)",
    ));
    report.push_check(conj.square_check(params.conjugacy_tolerance).because(
        "the discrete conjugation squares to -1 only in the limit: measured max |C^2 + I| 3.4e-4 .. 9e-3 on the corpus tori, 1.3e-2 on eight.off, 4.0e-2 on genus_surface(3, 6) (492 vertices); 0.05 bounds the discretization error the algorithm promises",
    ));
    let mut periods = vec![vec![[0.0; 2]; n]; n];
    let mut integer_periods = vec![vec![0i64; n]; n];
    for k in 0..n {
        for (j, lp) in gens.genus_loops.iter().enumerate() {
            integer_periods[k][j] = loop_period(mesh, &cohomology[k], lp)?.round() as i64;
            periods[k][j] = [loop_period(mesh, &harmonic[k], lp)?, loop_period(mesh, &conjugate[k], lp)?];
        }
    }
    let loops: Vec<Vec<u32>> = gens.genus_loops.iter().map(|lp| loop_vertices(mesh, lp)).collect();
    report.push_check(
        verify::periods::cohomology_periods_check(&loops, &edges, &cohomology, &harmonic, 1e-8).because(
            "omega_k = tau_k + d g_k has the integer periods of tau_k exactly; loop sums of O(1) values round far below (measured <= 1.1e-16)",
        ),
    );
    report.push_check(
        verify::periods::stored_periods_check(&loops, &edges, &harmonic, &conjugate, &periods, 1e-9)
            .because("the same loop sums in another order: equal to rounding (measured 0)"),
    );
    report.push_check(verify::periods::intersection_form_check(&tris, &edges, &harmonic, &wedge, 1e-8).because(
        "exact parts d g_k integrate to 0 against closed forms, so W is the integer intersection form up to the rounding of the face sums (measured <= 6.4e-17)",
    ));
    report.push_check(verify::periods::positive_definite_check(&gram, GRAM_CONDITION_TOLERANCE).because(GRAM_REASON));
    for k in 0..n {
        report.checks.extend(form_checks(
            &tris,
            &edges,
            &fl,
            &weights,
            &harmonic[k],
            &format!("omega_{k}"),
            true,
            params.tolerances.form,
        ));
        report.checks.extend(form_checks(
            &tris,
            &edges,
            &fl,
            &weights,
            &conjugate[k],
            &format!("star_omega_{k}"),
            true,
            params.tolerances.form,
        ));
    }
    let basis = HolomorphicBasis {
        genus,
        generators: gens,
        cohomology,
        harmonic,
        conjugate,
        conjugate_coefficients: coeffs,
        wedge,
        inner_products: gram,
        periods,
        integer_periods,
    };
    Ok((basis, report))
}

/// Reduce a modulus τ (`Im τ > 0`) to the fundamental domain of the modular group
/// `SL(2, ℤ)`: `|Re τ| ≤ 1/2`, `|τ| ≥ 1`, `Im τ > 0`, by alternating `τ ↦ τ − round(Re τ)`
/// and `τ ↦ −1/τ` (at most [`MODULAR_ITERATION_CAP`] steps; each inversion multiplies
/// `Im τ` by `1/|τ|² > 1`). `Im τ < 0` is first replaced by `−τ` (the same lattice
/// `ℤ + τℤ`); `Im τ = 0` or non-finite input is returned unchanged (no lattice).
pub fn reduce_modular(tau: [f64; 2]) -> [f64; 2] {
    reduce_modular_detailed(tau).tau
}

/// Iteration cap of [`reduce_modular`].
pub const MODULAR_ITERATION_CAP: usize = 10_000;

/// The result of [`reduce_modular_detailed`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModularReduction {
    /// The reduced modulus.
    pub tau: [f64; 2],
    /// `[[a, b], [c, d]] ∈ SL(2, ℤ)` with reduced `= (a τ₀ + b)/(c τ₀ + d)`, `τ₀` the input
    /// after the sign change (`Im τ₀ > 0`).
    pub matrix: [[i64; 2]; 2],
    /// False when an entry of `matrix` would overflow `i64` (absurdly large `|Re τ|`); the
    /// matrix is then `[[0, 0], [0, 0]]` while `tau` is still reduced.
    pub matrix_valid: bool,
    /// Steps taken (translations and inversions).
    pub iterations: usize,
    /// True when the result lies in the fundamental domain (false at the cap or for
    /// degenerate input).
    pub converged: bool,
}

/// [`reduce_modular`] with the `SL(2, ℤ)` matrix and the step count.
pub fn reduce_modular_detailed(tau: [f64; 2]) -> ModularReduction {
    let mut t = tau;
    let mut m = Some([[1i64, 0], [0, 1]]);
    let done = |t: [f64; 2], m: Option<[[i64; 2]; 2]>, it: usize, converged: bool| ModularReduction {
        tau: t,
        matrix: m.unwrap_or([[0, 0], [0, 0]]),
        matrix_valid: m.is_some(),
        iterations: it,
        converged,
    };
    if !(t[0].is_finite() && t[1].is_finite()) || t[1] == 0.0 {
        return done(tau, m, 0, false);
    }
    if t[1] < 0.0 {
        t = [-t[0], -t[1]];
    }
    // T^{-n} M: rows (a − n c, b − n d); checked so that huge inputs cannot overflow
    let translate = |m: [[i64; 2]; 2], n: i64| -> Option<[[i64; 2]; 2]> {
        Some([
            [m[0][0].checked_sub(n.checked_mul(m[1][0])?)?, m[0][1].checked_sub(n.checked_mul(m[1][1])?)?],
            m[1],
        ])
    };
    let mut it = 0usize;
    while it < MODULAR_ITERATION_CAP {
        let n = t[0].round();
        if n != 0.0 {
            t[0] -= n;
            let ni = if n.abs() < 9.0e18 { Some(n as i64) } else { None };
            m = match (m, ni) {
                (Some(mm), Some(ni)) => translate(mm, ni),
                _ => None,
            };
            it += 1;
        }
        let r2 = t[0] * t[0] + t[1] * t[1];
        if r2 < 1.0 {
            // −1/τ = −τ̄/|τ|²; S M with S = [[0, −1], [1, 0]]
            t = [-t[0] / r2, t[1] / r2];
            m = m.and_then(|mm| Some([[mm[1][0].checked_neg()?, mm[1][1].checked_neg()?], mm[0]]));
            it += 1;
        } else {
            return done(t, m, it, true);
        }
    }
    done(t, m, it, false)
}

fn cmul(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}

fn cdiv(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = b[0] * b[0] + b[1] * b[1];
    [(a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d]
}

/// The flat torus of a genus-1 surface (see [`torus_map`]).
#[derive(Debug, Clone)]
pub struct TorusMap {
    /// The fundamental domain: the surface sliced along the two generator loops.
    pub sliced: Sliced,
    /// The layout `z(v) = ∫_{v₀}^{v} η / A` per vertex of `sliced`, `[Re, Im]`.
    pub uv: Vec<[f64; 2]>,
    /// The modulus reduced to the fundamental domain of `SL(2, ℤ)` ([`reduce_modular`]).
    pub tau: [f64; 2],
    /// `τ = B/A` with `A`, `B` the periods of `η` along `α = γ_1` and `β = ±γ_2`, the sign
    /// of `β` chosen so that `Im τ > 0`.
    pub tau_unreduced: [f64; 2],
    /// The `SL(2, ℤ)` matrix taking `tau_unreduced` to `tau`.
    pub reduction: [[i64; 2]; 2],
    /// Periods `[A, B]` of the unnormalized form `η = ω_1 + i⋆ω_1` along `γ_1`, `γ_2` (as
    /// stored, before any sign change of `β`).
    pub periods: [[f64; 2]; 2],
    /// True when `β = −γ_2` was used (`Im(B/A) < 0`, i.e. `γ_1 · γ_2 = −1`).
    pub beta_reversed: bool,
    /// The normalized holomorphic form `η/A`, real part per edge.
    pub form_re: Vec<f64>,
    /// Imaginary part of `η/A` per edge.
    pub form_im: Vec<f64>,
    /// The holomorphic basis it came from.
    pub basis: HolomorphicBasis,
}

/// Cut graph + slice + disk check (the fundamental domain of §3.1 for given generators).
fn fundamental_domain_of(mesh: &HalfEdgeMesh, gens: &Generators, report: &mut Report) -> Result<Sliced, MapError> {
    let (cut, cut_report) = cut_graph_with_report(mesh, gens)?;
    report.notes.extend(cut_report.notes);
    // the root stem of the cut graph would be a slit of the flattening (its two sides coincide)
    let pruned = crate::topology::cut::prune_dangling(mesh, &cut);
    if pruned.len() < cut.len() {
        report.note(format!("{} dangling cut edges (the stem to the tree root) not cut", cut.len() - pruned.len()));
    }
    let sliced = slice(mesh, &pruned)?;
    let m = &sliced.mesh;
    let (chi, nb, nc) = (m.euler_characteristic(), m.boundary_loops().len(), m.n_components());
    report.push_check(verify::periods::disk_check(&sliced.triangles, 0.0).because(
        "topology is exact: a fundamental domain is a disk (chi 1, one boundary loop, one component) or the cut is wrong",
    ));
    if chi != 1 || nb != 1 || nc != 1 {
        return Err(MapError::Topology(crate::topology::TopologyError::NotADisk {
            chi,
            boundaries: nb,
            components: nc,
        }));
    }
    Ok(sliced)
}

/// Integrate a complex form over a fundamental domain: per sliced vertex `[Re, Im]`.
fn layout(mesh: &HalfEdgeMesh, sliced: &Sliced, re: &[f64], im: &[f64]) -> Result<Vec<[f64; 2]>, MapError> {
    check_sliced(mesh, sliced)?;
    let x = integrate_sliced(mesh, sliced, re, VertexId(0))?;
    let y = integrate_sliced(mesh, sliced, im, VertexId(0))?;
    Ok(x.into_iter().zip(y).map(|(a, b)| [a, b]).collect())
}

/// The flat torus of a closed genus-1 surface (§3.4; Alg. 1 followed by integration): the
/// holomorphic form `η = ω_1 + i⋆ω_1` of [`holomorphic_basis`] (unique up to a complex
/// factor), normalized so that its period along `α = γ_1` is 1, integrated over the
/// fundamental domain: `z(v) = ∫_{v₀}^{v} η/A`. The periods `A = ∮_α η`, `B = ∮_β η` give the
/// conformal modulus `τ = B/A` (the surface is conformal to `ℂ/(ℤ + τℤ)`), which is then
/// reduced to the fundamental domain of `SL(2, ℤ)` ([`reduce_modular`]).
///
/// The report adds to the basis checks (all from `verify`): the disk topology of the
/// fundamental domain, the lattice consistency of the layout (all copies of a vertex differ by
/// `m + nτ` with integers `m, n`, `verify::periods::lattice_check`), flips of the layout
/// (exact `orient2d`), its `max |μ| < 1` (the fold test), the conformality check
/// `beltrami_mean_abs_mu` (area-weighted mean `|μ| ≤ conformality_constant · h`, shrinking
/// under refinement) and the modular reduction (`verify::periods::modular_reduction_check`).
///
/// Errors: as [`holomorphic_basis`]; [`MapError::CheckFailed`] carrying the report and the
/// [`TorusMap`] (`failure.result::<TorusMap>()`) when a check fails, unless
/// `params.policy` is `Lenient`.
pub fn torus_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &HolomorphicParams,
) -> Result<(TorusMap, Report), MapError> {
    if mesh.genus() != Some(1) || !mesh.boundary_loops().is_empty() || mesh.n_components() != 1 {
        return Err(MapError::WrongTopology {
            expected: "a connected closed surface of genus 1".into(),
            found: topology_string(mesh),
        });
    }
    let (basis, mut report) = basis_with_checks(mesh, lengths, params)?;
    report.algorithm = "torus_map".into();
    let a = basis.periods[0][0];
    let b = basis.periods[0][1];
    let an = a[0].hypot(a[1]);
    if !(an > 0.0 && an.is_finite()) {
        return Err(MapError::Solver(format!("the holomorphic form has period {a:?} along the first generator")));
    }
    let mut tau = cdiv(b, a);
    let beta_reversed = tau[1] < 0.0;
    if beta_reversed {
        tau = [-tau[0], -tau[1]];
        report.note("Im(B/A) < 0 (gamma_1 . gamma_2 = -1): beta = -gamma_2 is used");
    }
    if !(tau[1] > 0.0 && tau[0].is_finite() && tau[1].is_finite()) {
        return Err(MapError::Solver(format!("degenerate modulus tau = {tau:?} (periods {a:?}, {b:?})")));
    }
    let inv_a = cdiv([1.0, 0.0], a);
    let ne = mesh.n_edges();
    let (mut re, mut im) = (vec![0.0; ne], vec![0.0; ne]);
    for e in 0..ne {
        let z = cmul([basis.harmonic[0][e], basis.conjugate[0][e]], inv_a);
        re[e] = z[0];
        im[e] = z[1];
    }
    let sliced = fundamental_domain_of(mesh, &basis.generators, &mut report)?;
    let uv = layout(mesh, &sliced, &re, &im)?;
    let copies: Vec<u32> = sliced.to_original.iter().map(|v| v.0).collect();
    report.push_check(verify::periods::lattice_check(&copies, &uv, [[1.0, 0.0], tau], 1e-6).because(
        "copies differ by integrals of a closed form (closedness <= 1e-8 relative) along two tree paths; measured <= 5.3e-15 on the corpus and refinements, a wrong period or cut gives O(1)",
    ));
    let fl = face_lengths(mesh, lengths);
    let (checks, bad) = layout_checks(&sliced.triangles, &fl, &uv, "torus_layout", params.tolerances.mu);
    report.checks.extend(checks);
    let constant = params.conformality_constant.unwrap_or(TORUS_CONFORMALITY_CONSTANT);
    report.push_check(conformality_check(&sliced.triangles, &fl, &uv, "torus_layout", constant));
    report.note(format!("{bad} flipped or degenerate faces in the torus layout"));
    let red = reduce_modular_detailed(tau);
    report.push_check(verify::periods::modular_reduction_check(tau, red.tau, red.matrix, 1e-9).because(
        "the reduction is O(10) exact integer steps on an O(1) modulus: its image is in the fundamental domain and equals M(tau) to rounding",
    ));
    report.note(format!("modular reduction: {} steps, matrix {:?}, converged {}", red.iterations, red.matrix, red.converged));
    report.measure("tau_re", red.tau[0], "reduced modulus, real part");
    report.measure("tau_im", red.tau[1], "reduced modulus, imaginary part");
    report.note(format!(
        "tau (unreduced) = {:.12} + {:.12} i, reduced = {:.12} + {:.12} i",
        tau[0], tau[1], red.tau[0], red.tau[1]
    ));
    let map = TorusMap {
        sliced,
        uv,
        tau: red.tau,
        tau_unreduced: tau,
        reduction: red.matrix,
        periods: [a, b],
        beta_reversed,
        form_re: re,
        form_im: im,
        basis,
    };
    report.lenient = params.policy == CheckPolicy::Lenient;
    let map = report.gate(map, params.policy).map_err(MapError::CheckFailed)?;
    Ok((map, report))
}

/// Where a zero of a holomorphic 1-form was found (see [`global_parameterization`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZeroLocation {
    /// At a vertex whose one-ring image winds `order + 1` times around its image.
    Vertex(VertexId),
    /// Inside a face whose image is reversed (a simple zero between the vertices folds the
    /// piecewise-linear map there).
    Face(crate::FaceId),
}

/// A zero of a holomorphic 1-form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FormZero {
    /// Where it is.
    pub location: ZeroLocation,
    /// Its order `k ≥ 1` (the map is locally `z ↦ z^{k+1}`); 1 for a face zero.
    pub order: usize,
}

/// The global conformal parameterization of a closed surface of genus `g ≥ 2`.
#[derive(Debug, Clone)]
pub struct GlobalParameterization {
    /// The fundamental domain.
    pub sliced: Sliced,
    /// `z(v) = ∫_{v₀}^{v} η` per vertex of `sliced`.
    pub uv: Vec<[f64; 2]>,
    /// The coefficients `c_k` of `η = Σ c_k η_k`.
    pub coefficients: Vec<[f64; 2]>,
    /// Real part of `η` per edge.
    pub form_re: Vec<f64>,
    /// Imaginary part of `η` per edge.
    pub form_im: Vec<f64>,
    /// Winding index of `η` at every original vertex (1 at a regular point, `k + 1` at a
    /// zero of order `k`).
    pub vertex_index: Vec<i64>,
    /// The zeros: vertices with index ≥ 2 (by vertex id), then faces with a reversed image
    /// (by face id). Their orders add up to `2g − 2` (checked in the report).
    pub zeros: Vec<FormZero>,
    /// `[Re, Im] ∮_{γ_j} η` along the generators.
    pub periods: Vec<[f64; 2]>,
    /// The basis.
    pub basis: HolomorphicBasis,
}

/// The winding index of the complex form `(re, im)` at each vertex: the sum over the faces
/// around `v` of the signed angle `arg(η(h_{i+1})/η(h_i))` between consecutive outgoing
/// half-edges, divided by 2π (the number of turns the image of the one-ring makes around the
/// image of `v`). Boundary vertices get 1. Vertices where `η` vanishes on an edge get 0.
pub fn vertex_winding_index(mesh: &HalfEdgeMesh, re: &[f64], im: &[f64]) -> Result<Vec<i64>, MapError> {
    super::periods::check_form(mesh, re)?;
    super::periods::check_form(mesh, im)?;
    let mut out = vec![1i64; mesh.n_vertices()];
    for (v, o) in out.iter_mut().enumerate() {
        let vid = VertexId::from_idx(v);
        if mesh.is_boundary_vertex(vid) {
            continue;
        }
        let fan: Vec<HalfedgeId> = mesh.outgoing(vid).collect();
        let vals: Vec<[f64; 2]> =
            fan.iter().map(|&h| [halfedge_form(mesh, re, h), halfedge_form(mesh, im, h)]).collect();
        if vals.iter().any(|z| z[0] == 0.0 && z[1] == 0.0) {
            *o = 0;
            continue;
        }
        let n = vals.len();
        let total: f64 = (0..n)
            .map(|i| {
                let q = cdiv(vals[(i + 1) % n], vals[i]);
                q[1].atan2(q[0])
            })
            .sum();
        *o = (total / (2.0 * std::f64::consts::PI)).round() as i64;
    }
    Ok(out)
}

/// Global conformal parameterization of a closed surface of genus `g ≥ 2` (§3.4, Alg. 1):
/// a holomorphic form `η = Σ c_k η_k` of [`holomorphic_basis`] (default `η_1`; see
/// [`HolomorphicParams::coefficients`]) integrated over the fundamental domain,
/// `z(v) = ∫_{v₀}^{v} η`. A holomorphic 1-form on a genus-`g` surface has `2g − 2` zeros
/// counted with multiplicity, where the map branches (Fig. 25); they are found as the
/// vertices whose one-ring image winds more than once ([`vertex_winding_index`]) and the faces
/// whose image is reversed (a zero inside the face). Checked in the report: the orders add to
/// `2g − 2` (with `Σ_v (index_v − 1) = 2g − 2 − flipped`, an identity of the angle sums, this
/// fails only on zero-area image faces or inconsistent input).
pub fn global_parameterization(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &HolomorphicParams,
) -> Result<(GlobalParameterization, Report), MapError> {
    let g = mesh.genus();
    if g.unwrap_or(0) < 2 || !mesh.boundary_loops().is_empty() || mesh.n_components() != 1 {
        return Err(MapError::WrongTopology {
            expected: "a connected closed surface of genus >= 2".into(),
            found: topology_string(mesh),
        });
    }
    let g = g.unwrap_or(0);
    let (basis, mut report) = basis_with_checks(mesh, lengths, params)?;
    report.algorithm = "global_parameterization".into();
    let coefficients = match &params.coefficients {
        Some(c) => c.clone(),
        None => {
            let mut c = vec![[0.0, 0.0]; 2 * g];
            c[0] = [1.0, 0.0];
            c
        }
    };
    let (re, im) = basis.combine(&coefficients)?;
    let periods = basis.combined_periods(&coefficients);
    let sliced = fundamental_domain_of(mesh, &basis.generators, &mut report)?;
    let uv = layout(mesh, &sliced, &re, &im)?;
    let fl = face_lengths(mesh, lengths);
    // zeros of a holomorphic form flip nothing but concentrate |μ|; report without failing
    let fr = verify::flips::flip_report(&sliced.triangles, &uv, verify::flips::ExpectedOrientation::CounterClockwise);
    let index = vertex_winding_index(mesh, &re, &im)?;
    let mut zeros: Vec<FormZero> = index
        .iter()
        .enumerate()
        .filter(|(_, &i)| i >= 2)
        .map(|(v, &i)| FormZero { location: ZeroLocation::Vertex(VertexId::from_idx(v)), order: (i - 1) as usize })
        .collect();
    zeros.extend(
        fr.flipped_faces
            .iter()
            .map(|&f| FormZero { location: ZeroLocation::Face(crate::FaceId::from_idx(f)), order: 1 }),
    );
    // Σ_v 2π·index_v = Σ_f (signed image angle sum) = π(F − 2·flipped) and χ = V − F/2 give
    // Σ_v (index_v − 1) = 2g − 2 − flipped: vertex and face zeros together have order 2g − 2
    // (re-derived by verify from the per-edge form and the layout)
    report.push_check(
        verify::periods::zero_order_check(mesh.triangles(), &edge_list(mesh), &re, &im, &sliced.triangles, &uv, 0.0)
            .because("an identity of angle sums (Poincare-Hopf for a holomorphic 1-form): integers, so any deviation is a wrong form or a zero-area image face"),
    );
    let constant = params.conformality_constant.unwrap_or(GLOBAL_CONFORMALITY_CONSTANT);
    report.push_check(conformality_check(&sliced.triangles, &fl, &uv, "layout", constant));
    let bel = verify::cauchy_riemann::beltrami_lengths(&sliced.triangles, &fl, &uv);
    report.measure("layout_flipped_faces", fr.flipped as f64, "faces of the layout with reversed image (simple zeros of the form)");
    report.measure("beltrami_area_weighted_mean_abs_mu", bel.area_weighted_mean_abs_mu, "large near the zeros");
    report.measure("beltrami_p95_abs_mu", bel.p95_abs_mu, "area-weighted 95th percentile of |mu|");
    report.measure("beltrami_max_abs_mu", bel.max_abs_mu, "largest |mu| (at a zero: a fold)");
    report.measure("mesh_size", bel.mesh_size, "h = mean side / sqrt(area)");
    report.note(format!(
        "layout: {} flipped faces (zeros); |mu| mean {:.3e}, area-weighted {:.3e}, max {:.3e} (large near the zeros)",
        fr.flipped, bel.mean_abs_mu, bel.area_weighted_mean_abs_mu, bel.max_abs_mu
    ));
    let map = GlobalParameterization {
        sliced,
        uv,
        coefficients,
        form_re: re,
        form_im: im,
        vertex_index: index,
        zeros,
        periods,
        basis,
    };
    report.lenient = params.policy == CheckPolicy::Lenient;
    let map = report.gate(map, params.policy).map_err(MapError::CheckFailed)?;
    Ok((map, report))
}

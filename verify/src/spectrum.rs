//! Checks of computed eigenpairs of a symmetric pencil `L φ = λ M φ` (the Laplace–Beltrami
//! spectrum, dissertation Def. 6.2 / Eq. 6.6–6.9), recomputed from plain data: the triplets of
//! `L` and `M` and the eigenpairs. Nothing of the solver is trusted.
//!
//! * `eigen_residual_max`: the largest normwise backward error of a pair,
//!   `η = ‖Lφ − λMφ‖₂ / ((‖L‖₁ + |λ| ‖M‖₁) ‖φ‖₂)` (the smallest relative perturbation of `L`
//!   and `M` that makes `(λ, φ)` exact, up to the 1-norm vs 2-norm factor); the raw residuals
//!   `‖Lφ − λMφ‖₂ / ‖φ‖₂` are returned per pair as measurements.
//! * `eigen_m_orthonormality`: `max_ij |φ_iᵀ M φ_j − δ_ij|`.
//! * `eigen_ascending`: the number of descents `λ_{i+1} < λ_i` beyond rounding.
//! * `eigen_nonnegative`: `max(0, −λ_min) / λ_scale` with `λ_scale = ‖L‖₁ / min_i M_ii`
//!   (an upper bound of the spectrum by Gershgorin on `M⁻¹ L` for diagonal `M`; a scale
//!   otherwise): `L` is positive semi-definite.
//! * on a closed connected mesh, `eigen_null_value` (`|λ₀| / λ_scale`) and
//!   `eigen_null_constant` (`max_i |φ₀(i) − φ̄₀| / |φ̄₀|`, the eigenvector of 0 is constant).
use crate::check::Check;
use crate::error::InputError;
use crate::{failed, finite_or_unbounded, worse};

/// Tolerances of [`check_eigenpairs`]; every one finite, with the reason in its doc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumTolerances {
    /// Backward error bound of a pair. A shift-invert Lanczos pair converged to a relative Ritz
    /// residual `τ` in the operator `K = C⁻¹MC⁻ᵀ` has a pencil backward error of order
    /// `τ · λ/(λ+σ) ≤ τ`, and a dense backward-stable solve has `O(n ε)`; `1e-8` is two orders
    /// above the solver's default `1e-10` and far below any wrong pair (`η ≈ gap / ‖L‖`).
    pub residual: f64,
    /// `max |ΦᵀMΦ − I|`: Lanczos with full reorthogonalisation keeps the basis orthonormal to
    /// `O(√n ε)`, and mapping back by `C⁻ᵀ` is exact in the `M`-inner product up to the
    /// residual; `1e-8` is far above that and far below a duplicated or mixed pair (`≈ 1`).
    pub orthonormality: f64,
    /// `|λ₀| / λ_scale` and `max(0, −λ_min) / λ_scale`: rounding of a backward-stable solve
    /// puts `λ₀` at `O(η)` times the top of the spectrum; `1e-9` allows `η` up to the
    /// residual tolerance with a factor 10 for the `‖·‖₁` vs spectral-norm scale.
    pub null_value: f64,
    /// `max_i |φ₀(i) − φ̄₀| / |φ̄₀|`: the eigenvector error is at most residual / gap
    /// (Davis–Kahan), `λ₁ / λ_scale ≳ 1/n²` on a mesh, so `1e-4` allows `η ≤ 1e-8` on meshes
    /// up to `n ≈ 10⁵`… and a non-constant vector (any other eigenfunction) has relative
    /// variation `≥ 1`.
    pub null_constant: f64,
    /// Relative descent allowed by `eigen_ascending` (ties and rounding within a cluster):
    /// `λ_{i+1} < λ_i − ascending · max|λ|` counts as a descent.
    pub ascending: f64,
}

impl Default for SpectrumTolerances {
    fn default() -> Self {
        SpectrumTolerances { residual: 1e-8, orthonormality: 1e-8, null_value: 1e-9, null_constant: 1e-4, ascending: 1e-12 }
    }
}

/// A square matrix in compressed sparse row form, built from triplets (duplicates summed).
#[derive(Debug, Clone, PartialEq)]
pub struct CsrMatrix {
    /// Dimension.
    pub n: usize,
    /// Row pointers (`n + 1`).
    pub row_ptr: Vec<usize>,
    /// Column of each stored entry.
    pub col: Vec<usize>,
    /// Value of each stored entry.
    pub val: Vec<f64>,
}

impl CsrMatrix {
    /// From `(row, col, value)` triplets of an `n × n` matrix; errors name an out-of-range or
    /// non-finite entry.
    pub fn from_triplets(n: usize, t: &[(usize, usize, f64)]) -> Result<CsrMatrix, InputError> {
        for (i, &(r, c, v)) in t.iter().enumerate() {
            if r >= n || c >= n {
                return Err(InputError::EntryOutOfRange { entry: i, row: r, col: c, n_rows: n, n_cols: n });
            }
            if !v.is_finite() {
                return Err(InputError::NonFinite { what: "matrix entry", index: i });
            }
        }
        let mut order: Vec<usize> = (0..t.len()).collect();
        order.sort_by_key(|&i| (t[i].0, t[i].1, i));
        let mut row_ptr = vec![0usize; n + 1];
        let mut col = Vec::with_capacity(t.len());
        let mut val: Vec<f64> = Vec::with_capacity(t.len());
        let mut last: Option<(usize, usize)> = None;
        for &i in &order {
            let (r, c, v) = t[i];
            if last == Some((r, c)) {
                if let Some(x) = val.last_mut() {
                    *x += v;
                }
            } else {
                col.push(c);
                val.push(v);
                row_ptr[r + 1] += 1;
                last = Some((r, c));
            }
        }
        for i in 0..n {
            row_ptr[i + 1] += row_ptr[i];
        }
        Ok(CsrMatrix { n, row_ptr, col, val })
    }

    /// The identity.
    pub fn identity(n: usize) -> CsrMatrix {
        CsrMatrix { n, row_ptr: (0..=n).collect(), col: (0..n).collect(), val: vec![1.0; n] }
    }

    /// `y = A x`.
    pub fn mul(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| (self.row_ptr[i]..self.row_ptr[i + 1]).map(|p| self.val[p] * x[self.col[p]]).sum())
            .collect()
    }

    /// `‖A‖₁` (= `‖A‖_∞` for a symmetric matrix): the largest absolute row sum.
    pub fn norm1(&self) -> f64 {
        (0..self.n).map(|i| (self.row_ptr[i]..self.row_ptr[i + 1]).map(|p| self.val[p].abs()).sum::<f64>()).fold(0.0, f64::max)
    }

    /// The diagonal.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| (self.row_ptr[i]..self.row_ptr[i + 1]).filter(|&p| self.col[p] == i).map(|p| self.val[p]).sum())
            .collect()
    }
}

/// What [`check_eigenpairs`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumChecks {
    /// Per pair `‖Lφ − λMφ‖₂ / ‖φ‖₂` (units of eigenvalues × mass; a measurement).
    pub residuals: Vec<f64>,
    /// Per pair normwise backward error `η` (dimensionless; the checked quantity).
    pub backward_errors: Vec<f64>,
    /// `max |ΦᵀMΦ − I|`.
    pub orthonormality: f64,
    /// `λ_scale = ‖L‖₁ / min_i M_ii`.
    pub lambda_scale: f64,
    /// The checks, in the order of the module documentation.
    pub checks: Vec<Check>,
}

/// Check eigenpairs `(values[i], vectors[i])` of `L φ = λ M φ` given by triplets of `L` and `M`
/// (`m = None`: `M = I`). `closed_connected` adds the null-space checks (λ₀ = 0 with a constant
/// eigenvector). Malformed input (lengths, indices, non-finite values) gives failing checks
/// naming the problem, never a panic.
pub fn check_eigenpairs(
    n: usize,
    l: &[(usize, usize, f64)],
    m: Option<&[(usize, usize, f64)]>,
    values: &[f64],
    vectors: &[Vec<f64>],
    closed_connected: bool,
    tol: &SpectrumTolerances,
) -> SpectrumChecks {
    let fail_all = |why: String| SpectrumChecks {
        residuals: vec![],
        backward_errors: vec![],
        orthonormality: crate::UNBOUNDED,
        lambda_scale: crate::UNBOUNDED,
        checks: vec![
            failed("eigen_residual_max", tol.residual, why.clone()).because("malformed input cannot be checked"),
            failed("eigen_m_orthonormality", tol.orthonormality, why).because("malformed input cannot be checked"),
        ],
    };
    let lm = match CsrMatrix::from_triplets(n, l) {
        Ok(x) => x,
        Err(e) => return fail_all(format!("L: {e}")),
    };
    let mm = match m {
        Some(t) => match CsrMatrix::from_triplets(n, t) {
            Ok(x) => x,
            Err(e) => return fail_all(format!("M: {e}")),
        },
        None => CsrMatrix::identity(n),
    };
    if values.len() != vectors.len() {
        return fail_all(format!("{} eigenvalues but {} eigenvectors", values.len(), vectors.len()));
    }
    if let Some(i) = vectors.iter().position(|v| v.len() != n) {
        return fail_all(format!("eigenvector {i} has {} entries, the matrices are {n}x{n}", vectors[i].len()));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return fail_all(format!("eigenvalue {i} is {}", values[i]));
    }
    if let Some(i) = vectors.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
        return fail_all(format!("eigenvector {i} has a non-finite entry"));
    }
    let nl = lm.norm1();
    let nm = mm.norm1();
    let mdiag = mm.diagonal();
    let mmin = mdiag.iter().cloned().fold(f64::INFINITY, f64::min);
    let lambda_scale = if mmin > 0.0 { finite_or_unbounded(nl / mmin) } else { crate::UNBOUNDED };
    let mut checks = Vec::new();
    let mut residuals = Vec::with_capacity(values.len());
    let mut bwd = Vec::with_capacity(values.len());
    let mut mphi: Vec<Vec<f64>> = Vec::with_capacity(values.len());
    let (mut worst, mut worst_i) = (0.0f64, 0usize);
    for (i, (lam, phi)) in values.iter().zip(vectors).enumerate() {
        let lp = lm.mul(phi);
        let mp = mm.mul(phi);
        let r: f64 = lp.iter().zip(&mp).map(|(a, b)| (a - lam * b).powi(2)).sum::<f64>().sqrt();
        let np: f64 = phi.iter().map(|x| x * x).sum::<f64>().sqrt();
        let res = if np > 0.0 { r / np } else { crate::UNBOUNDED };
        let denom = nl + lam.abs() * nm;
        let eta = if np > 0.0 && denom > 0.0 { r / (denom * np) } else if r == 0.0 { 0.0 } else { crate::UNBOUNDED };
        if worse(eta, worst) {
            worst = eta;
            worst_i = i;
        }
        residuals.push(finite_or_unbounded(res));
        bwd.push(finite_or_unbounded(eta));
        mphi.push(mp);
    }
    checks.push(
        Check::at_most(
            "eigen_residual_max",
            finite_or_unbounded(worst),
            tol.residual,
            format!("pair {worst_i}: ||L phi - lambda M phi||_2 / ((||L||_1 + |lambda| ||M||_1) ||phi||_2); ||L||_1 = {nl:e}, ||M||_1 = {nm:e}"),
        )
        .because("normwise backward error of a converged shift-invert Lanczos pair is of the order of the Lanczos tolerance (1e-10); 1e-8 leaves two orders of room and is far below a wrong pair"),
    );
    let (mut orth, mut oi, mut oj) = (0.0f64, 0usize, 0usize);
    for i in 0..vectors.len() {
        for j in 0..=i {
            let g: f64 = vectors[j].iter().zip(&mphi[i]).map(|(a, b)| a * b).sum();
            let d = (g - if i == j { 1.0 } else { 0.0 }).abs();
            if worse(d, orth) {
                orth = d;
                oi = i;
                oj = j;
            }
        }
    }
    checks.push(
        Check::at_most("eigen_m_orthonormality", finite_or_unbounded(orth), tol.orthonormality, format!("max |phi_i^T M phi_j - delta_ij| at ({oi}, {oj})"))
            .because("full reorthogonalisation keeps the Lanczos basis orthonormal to O(sqrt(n) eps) and x = C^-T y preserves it in the M-inner product; a duplicated or mixed pair gives ~1"),
    );
    let vmax = values.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let descents = values.windows(2).filter(|w| w[1] < w[0] - tol.ascending * vmax).count();
    let first = values.windows(2).position(|w| w[1] < w[0] - tol.ascending * vmax);
    checks.push(
        Check::at_most(
            "eigen_ascending",
            descents as f64,
            0.0,
            match first {
                Some(i) => format!("lambda_{} = {:e} > lambda_{} = {:e}", i, values[i], i + 1, values[i + 1]),
                None => "eigenvalues ascending".to_string(),
            },
        )
        .because("the contract orders eigenvalues ascending; ties within 1e-12 relative count as ordered"),
    );
    let lmin = values.iter().cloned().fold(f64::INFINITY, f64::min);
    let neg = if values.is_empty() { 0.0 } else { (-lmin).max(0.0) / lambda_scale };
    checks.push(
        Check::at_most("eigen_nonnegative", finite_or_unbounded(neg), tol.null_value, format!("max(0, -lambda_min) / lambda_scale, lambda_min = {lmin:e}, lambda_scale = {lambda_scale:e}"))
            .because("L is positive semi-definite, so a negative eigenvalue can only be rounding of size backward error times the top of the spectrum"),
    );
    if closed_connected && !values.is_empty() {
        checks.push(
            Check::at_most("eigen_null_value", finite_or_unbounded(values[0].abs() / lambda_scale), tol.null_value, format!("|lambda_0| / lambda_scale, lambda_0 = {:e}", values[0]))
                .because("a closed connected mesh has the constants as the one-dimensional kernel of L: lambda_0 = 0 up to backward error times the top of the spectrum"),
        );
        let phi = &vectors[0];
        let mean = phi.iter().sum::<f64>() / n.max(1) as f64;
        let var = phi.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max);
        let rel = if mean != 0.0 { var / mean.abs() } else { crate::UNBOUNDED };
        checks.push(
            Check::at_most("eigen_null_constant", finite_or_unbounded(rel), tol.null_constant, format!("max_i |phi_0(i) - mean| / |mean|, mean = {mean:e}"))
                .because("the eigenvector error is at most residual / spectral gap (Davis-Kahan); any other eigenfunction varies by more than its mean"),
        );
    }
    SpectrumChecks { residuals, backward_errors: bwd, orthonormality: finite_or_unbounded(orth), lambda_scale, checks }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Path graph Laplacian on 4 vertices, M = I: eigenvalues 2 − 2cos(kπ/4).
    fn path4() -> (Vec<(usize, usize, f64)>, Vec<f64>, Vec<Vec<f64>>) {
        let n = 4;
        let mut t = vec![];
        for i in 0..n - 1 {
            t.push((i, i + 1, -1.0));
            t.push((i + 1, i, -1.0));
            t.push((i, i, 1.0));
            t.push((i + 1, i + 1, 1.0));
        }
        let mut vals = vec![];
        let mut vecs = vec![];
        for k in 0..n {
            let th = std::f64::consts::PI * k as f64 / n as f64;
            vals.push(2.0 - 2.0 * th.cos());
            let v: Vec<f64> = (0..n).map(|j| (th * (j as f64 + 0.5)).cos()).collect();
            let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            vecs.push(v.iter().map(|x| x / nv).collect());
        }
        (t, vals, vecs)
    }

    #[test]
    fn exact_pairs_pass() {
        let (t, vals, vecs) = path4();
        let r = check_eigenpairs(4, &t, None, &vals, &vecs, true, &SpectrumTolerances::default());
        assert!(r.checks.iter().all(|c| c.pass), "{:?}", r.checks);
        assert!(r.checks.iter().all(|c| !c.reason.is_empty()));
    }

    #[test]
    fn planted_defects_fail() {
        let (t, vals, vecs) = path4();
        let tol = SpectrumTolerances::default();
        let name_fails = |r: &SpectrumChecks, name: &str| r.checks.iter().any(|c| c.name == name && !c.pass);
        // wrong eigenvalue
        let mut v2 = vals.clone();
        v2[2] *= 1.0 + 1e-5;
        assert!(name_fails(&check_eigenpairs(4, &t, None, &v2, &vecs, true, &tol), "eigen_residual_max"));
        // duplicated vector
        let mut w = vecs.clone();
        w[2] = w[1].clone();
        let r = check_eigenpairs(4, &t, None, &vals, &w, true, &tol);
        assert!(name_fails(&r, "eigen_m_orthonormality"));
        // wrong order
        let (mut v3, mut w3) = (vals.clone(), vecs.clone());
        v3.swap(1, 3);
        w3.swap(1, 3);
        assert!(name_fails(&check_eigenpairs(4, &t, None, &v3, &w3, true, &tol), "eigen_ascending"));
        // non-constant null vector, with a consistent "eigenvalue" 0 claimed
        let (mut v4, mut w4) = (vals.clone(), vecs.clone());
        v4.swap(0, 1);
        w4.swap(0, 1);
        let r = check_eigenpairs(4, &t, None, &v4, &w4, true, &tol);
        assert!(name_fails(&r, "eigen_null_value"));
        assert!(name_fails(&r, "eigen_null_constant"));
        // negative eigenvalue claimed
        let mut v5 = vals.clone();
        v5[0] = -0.1;
        assert!(name_fails(&check_eigenpairs(4, &t, None, &v5, &vecs, true, &tol), "eigen_nonnegative"));
        // malformed input: no panic, failing checks
        let r = check_eigenpairs(4, &t, None, &vals, &vecs[..2], true, &tol);
        assert!(r.checks.iter().all(|c| !c.pass));
        let r = check_eigenpairs(3, &t, None, &vals, &vecs, true, &tol);
        assert!(r.checks.iter().all(|c| !c.pass));
    }
}

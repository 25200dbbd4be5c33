//! Dense generalized eigensolver for small pencils.

use super::super::LinalgError;
use faer::{Mat, Par, Side};
use super::pencil::{rayleigh_normalise, Csc, MassRep};
use super::{EigenMethod, EigenPairs, EigenPhases};

/// Dense generalized eigensolver: `M = R Rᵀ` (Cholesky), `B = R⁻¹ L R⁻ᵀ`, `B y = λ y`,
/// `x = R⁻ᵀ y`. Returns the `want` smallest pairs.
pub(super) fn dense_pairs(lc: &Csc, mrep: &MassRep, want: usize) -> Result<EigenPairs, LinalgError> {
    let n = lc.n;
    let t0 = std::time::Instant::now();
    let mut ld = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for p in lc.cp[j]..lc.cp[j + 1] {
            ld[(lc.ri[p], j)] += lc.va[p];
        }
    }
    let mut md = Mat::<f64>::zeros(n, n);
    for (i, j, v) in mrep.triplets(n) {
        md[(i, j)] += v;
    }
    let llt = md
        .llt(Side::Lower)
        .map_err(|e| LinalgError::NotPositiveDefinite(format!("mass matrix: {e:?}")))?;
    let r = llt.L().to_owned();
    // B = R⁻¹ L R⁻ᵀ: solve R X = L, then R Bᵀ = Xᵀ
    let mut x = ld.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(r.as_ref(), x.as_mut(), Par::Seq);
    let mut b = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(r.as_ref(), b.as_mut(), Par::Seq);
    // symmetrise rounding
    let bs = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (b[(i, j)] + b[(j, i)]));
    let evd = bs
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| LinalgError::Solver(format!("dense eigendecomposition failed: {e:?}")))?;
    let s = evd.S();
    let u = evd.U();
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| s[a].total_cmp(&s[b]));
    let mut y = Mat::<f64>::from_fn(n, want, |i, c| u[(i, idx[c])]);
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(r.transpose(), y.as_mut(), Par::Seq);
    let mut pairs = Vec::with_capacity(want);
    for c in 0..want {
        let mut xv: Vec<f64> = (0..n).map(|i| y[(i, c)]).collect();
        let lam = rayleigh_normalise(lc, mrep, &mut xv)?;
        pairs.push((lam, xv));
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (values, vectors): (Vec<f64>, Vec<Vec<f64>>) = pairs.into_iter().unzip();
    Ok(EigenPairs {
        values,
        vectors,
        next_value: None,
        shift: 0.0,
        method: EigenMethod::Dense,
        operator_applications: 0,
        restarts: 0,
        converged: want,
        factor_nnz: 0,
        sweep_split: (0.0, 0.0),
        factor_seconds: 0.0,
        solve_seconds: t0.elapsed().as_secs_f64(),
        inertia_seconds: 0.0,
        inertia_overlapped_seconds: 0.0,
        inertia_early: false,
        inertia_count: None,
        deflations: 0,
        phases: EigenPhases::default(),
        threads: 1,
    })
}

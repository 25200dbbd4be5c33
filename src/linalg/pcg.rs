//! Preconditioned conjugate gradients for the Newton systems of the iterative solvers (the
//! Ricci flow's, the registration's diffusion), with the stopping rule as a parameter
//! ([`PcgStop`]): a Newton step needs only the accuracy its iteration can use, and a
//! preconditioner that is a *previous* Newton matrix's factor (the matrix has moved by about
//! the last step) reaches it in a few iterations, each one pair of triangular solves and a
//! product, where a new numeric factorization costs several such pairs.
use super::LinalgError;

/// Relative residual `‖A x − b‖₂ / ‖b‖₂` at which [`conjugate_gradients`] always stops (the
/// floor; a [`PcgStop`] usually stops them earlier). An inexact Newton step with relative
/// residual `η` converges as the exact one while `η` is below the step's own quadratic error:
/// on the registration's closed 36k pair the steps are 3.3e-2, 9.1e-5, 5.7e-10 with relative
/// errors of order `η·√κ(H)` (κ ≤ ~1e6 for these Laplacians: ≤ 1e-7), far below the next
/// step's size. Measured there: each iteration divides the residual by ~300 (1e-10 takes 4).
pub(crate) const PCG_TOLERANCE: f64 = 1e-10;

/// A solve by [`conjugate_gradients`].
pub(crate) struct PcgSolve {
    /// The iterate.
    pub(crate) x: Vec<f64>,
    /// Iterations done (preconditioned products with the matrix).
    pub(crate) iterations: usize,
    /// Its relative residual `‖b − A x‖₂ / ‖b‖₂` (of the recursive residual).
    #[allow(dead_code)]
    pub(crate) residual: f64,
}

/// When [`conjugate_gradients`] stop before the residual floor [`PCG_TOLERANCE`]: after
/// every iteration the rule reads the iterate and its residual and returns the estimated
/// error with the error allowed ([`PcgStop::estimate`]); the iterations stop once the
/// estimate is within the allowance.
pub(crate) trait PcgStop {
    /// `(estimated error, allowed error)` of the iterate `x` whose (recursive) residual is
    /// `r = b − A x`, with `rz = rᵀ M⁻¹ r` and `bx = bᵀ x`. The estimate must be 1 at `x = 0`
    /// ([`PcgStop::give_up_when_slow`] predicts from the decrease since).
    fn estimate(&self, x: &[f64], r: &[f64], rz: f64, bx: f64) -> (f64, f64);
    /// Give up as soon as the estimate's decrease per iteration so far (geometric) predicts
    /// more than one iteration beyond the limit (a preconditioner far from the matrix: the
    /// caller's factorization is then cheaper than the iterations that would precede it).
    fn give_up_when_slow(&self) -> bool;
}

/// `y = A x` for a symmetric matrix stored with both triangles in compressed columns (row `i`
/// is column `i`), rows in parallel, each row's sum in storage order (the same bits on any
/// thread count).
pub(crate) fn apply_symmetric(col_ptr: &[usize], row_idx: &[usize], val: &[f64], x: &[f64], y: &mut [f64]) {
    use rayon::prelude::*;
    y.par_iter_mut().enumerate().with_min_len(4096).for_each(|(i, yi)| {
        let mut s = 0.0;
        for p in col_ptr[i]..col_ptr[i + 1] {
            s += val[p] * x[row_idx[p]];
        }
        *yi = s;
    });
}

/// Preconditioned conjugate gradients on `A x = b` (`apply`: `y ← A x`, `precondition`:
/// `z ← M⁻¹ r`, both symmetric positive definite), from `x = 0`, until the relative residual
/// `‖r‖₂/‖b‖₂` is at most [`PCG_TOLERANCE`] or `stop` is met ([`PcgStop`]). `Ok(None)` after
/// `max_iterations` without either, when `stop` gives up, or at a direction of non-positive
/// curvature (`A` not positive definite) or a non-finite residual: the caller then factors
/// `A`. Every sum runs in index order (the same bits on any thread count).
pub(crate) fn conjugate_gradients(
    apply: impl Fn(&[f64], &mut [f64]),
    precondition: impl Fn(&[f64], &mut [f64]) -> Result<(), LinalgError>,
    b: &[f64],
    max_iterations: usize,
    stop: &impl PcgStop,
) -> Result<Option<PcgSolve>, LinalgError> {
    let m = b.len();
    let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(x, y)| x * y).sum::<f64>();
    let nb = dot(b, b).sqrt();
    let mut x = vec![0.0; m];
    if nb == 0.0 {
        return Ok(Some(PcgSolve { x, iterations: 0, residual: 0.0 }));
    }
    let mut r = b.to_vec();
    let mut z = vec![0.0; m];
    precondition(&r, &mut z)?;
    let mut p = z.clone();
    let mut q = vec![0.0; m];
    let mut rz = dot(&r, &z);
    // the estimated error of the last iterate (x = 0: 1)
    let mut err_prev = 1.0f64;
    for it in 1..=max_iterations {
        apply(&p, &mut q);
        let pq = dot(&p, &q);
        if !(pq > 0.0) {
            return Ok(None);
        }
        let alpha = rz / pq;
        for i in 0..m {
            x[i] += alpha * p[i];
            r[i] -= alpha * q[i];
        }
        let res = dot(&r, &r).sqrt() / nb;
        if !res.is_finite() {
            return Ok(None);
        }
        if res <= PCG_TOLERANCE {
            return Ok(Some(PcgSolve { x, iterations: it, residual: res }));
        }
        precondition(&r, &mut z)?;
        let rz_new = dot(&r, &z);
        let (err, allowed) = stop.estimate(&x, &r, rz_new, dot(b, &x));
        if err <= allowed {
            return Ok(Some(PcgSolve { x, iterations: it, residual: res }));
        }
        if it == max_iterations {
            break;
        }
        if stop.give_up_when_slow() {
            // the decrease of this iteration, geometric from here on
            let q = err / err_prev;
            let more = (allowed / err).ln() / q.ln();
            if !(q < 1.0) || !(it as f64 + more <= (max_iterations + 1) as f64) {
                return Ok(None);
            }
        }
        err_prev = err;
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..m {
            p[i] = z[i] + beta * p[i];
        }
    }
    Ok(None)
}

//! Weighted geodesic mass center in the Poincaré disk (Alg. 7), curvature −1.
// Negated comparisons (`!(x > 0.0)`) are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
use super::complex::C64;
use super::poincare::{distance, exp0, from_origin, inside_disk, log0_unchecked, to_origin};
use crate::exact::Sign;
use crate::report::{Check, Report};
use thiserror::Error;

/// Errors of [`mass_center`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MassCenterError {
    /// A check of the result failed: the full report and the result (see
    /// [`crate::report`] for the policy; `CheckPolicy::Lenient` returns `Ok` instead).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// No points were given.
    #[error("no points")]
    Empty,
    /// `points` and `weights` differ in length.
    #[error("{points} points but {weights} weights")]
    LengthMismatch {
        /// Number of points.
        points: usize,
        /// Number of weights.
        weights: usize,
    },
    /// A weight is negative or not finite.
    #[error("weight {index} = {value} is negative or not finite")]
    BadWeight {
        /// Index of the weight.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// All weights are zero.
    #[error("the weights sum to zero")]
    ZeroTotalWeight,
    /// A point is not (certified) strictly inside the unit disk.
    #[error("point {index} = {z} is not strictly inside the unit disk")]
    NotInside {
        /// Index of the point.
        index: usize,
        /// The point.
        z: C64,
    },
    /// The initial centre is not strictly inside the unit disk.
    #[error("initial centre {z} is not strictly inside the unit disk")]
    BadInitial {
        /// The initial centre.
        z: C64,
    },
}

/// Parameters of [`mass_center`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MassCenterParams {
    /// Stop when the hyperbolic distance (curvature −1) between consecutive centres is below
    /// this (Alg. 7's ε). Default `1e-12`.
    pub tolerance: f64,
    /// Maximal number of iterations. Default `200`.
    pub max_iterations: usize,
    /// Starting centre `c_0` (Alg. 7 uses 0). Default `None` = the origin.
    pub initial: Option<C64>,
    /// Alg. 7 takes the full step `exp_c(C)` — a unit-step Riemannian gradient descent on
    /// `½ Σ λ_i ρ²(·, z_i) / Σ λ_i`, whose Hessian has eigenvalues in `[1, L]` with
    /// `L = Σ λ_i ρ_i coth ρ_i / Σ λ_i` (curvature −1). The unit step contracts only for
    /// `L < 2`; when `L` exceeds this threshold the step is damped to `2/(1+L)` (contraction
    /// `(L−1)/(L+1)`). Default `1.5` (concentrated point sets, `ρ ≲ 1.2`, run Alg. 7 unchanged).
    pub unit_step_max_curvature: f64,
    /// What a failed check (no convergence, gradient not small) does: an error carrying the
    /// report and the [`MassCenter`] (default), or lenient `Ok` (see [`crate::report`]).
    #[serde(default)]
    pub policy: crate::report::CheckPolicy,
}

impl Default for MassCenterParams {
    fn default() -> Self {
        MassCenterParams {
            tolerance: 1e-12,
            max_iterations: 200,
            initial: None,
            unit_step_max_curvature: 1.5,
            policy: crate::report::CheckPolicy::Gate,
        }
    }
}

/// The result of [`mass_center`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct MassCenter {
    /// The weighted geodesic mass center (the last iterate when not converged).
    pub center: C64,
    /// Whether the step fell below the tolerance within the iteration cap.
    pub converged: bool,
    /// Energy `Σ λ_i ρ²(center, z_i)` (curvature −1) at the returned centre.
    pub energy: f64,
    /// Iterations, per-iteration step lengths `ρ(c_n, c_{n+1})` as residuals, checks
    /// `mass_center_step` (last step ≤ tolerance) and `mass_center_gradient`
    /// (`|Σ λ_i log_c z_i| / Σ λ_i` at the returned centre), notes on damping and
    /// non-convergence.
    pub report: Report,
}

/// Weighted geodesic mass center `c(Q, Λ) = argmin_q Σ λ_i ρ²(q, z_i)` (Eq. 4.9) of points
/// `z_i` of the Poincaré disk, by the fixed-point iteration of Alg. 7 at curvature −1:
///
/// * step 1: `c_0 = 0` (or `params.initial`);
/// * steps 2–3: move `c_n` to the origin by `φ_n(z) = (z − c_n)/(1 − c̄_n z)`;
/// * steps 4–5: `C = Σ λ_i log_0(φ_n(z_i)) / Σ λ_i` with `log_0(w) = 2 atanh|w|·w/|w|`
///   (Eq. 4.5 at curvature −1);
/// * step 6: `c_{n+1} = φ_n^{-1}(exp_0(C))` with `exp_0(C) = tanh(|C|/2)·C/|C|` (Eq. 4.4 at
///   curvature −1), until `ρ(c_n, c_{n+1}) < ε`.
///
/// Steps 7–8 of Alg. 7 (a three-point Möbius map undoing the accumulated `φ_n`) are replaced,
/// as `shared/seed/NOTES.md` suggests, by keeping the centre in the original coordinates:
/// each iteration maps the *original* points by `φ_n`, so no composition accumulates and
/// nothing has to be undone. This is the same iteration (the accumulated composition differs
/// from `φ_n` only by a rotation, which commutes with the tangent-space mean). The
/// curvature −4 form of the dissertation gives the same point (the energy only scales).
///
/// For widely spread points the unit step of Alg. 7 overshoots (and diverges for
/// `L ≥ 2`, see [`MassCenterParams::unit_step_max_curvature`]); the step is then damped to
/// `2/(1+L)`, noted in the report. Non-convergence within `params.max_iterations` is reported (`converged = false`, a failed
/// check and a note), never silent.
pub fn mass_center(points: &[C64], weights: &[f64], params: &MassCenterParams) -> Result<MassCenter, MassCenterError> {
    if points.is_empty() {
        return Err(MassCenterError::Empty);
    }
    if points.len() != weights.len() {
        return Err(MassCenterError::LengthMismatch { points: points.len(), weights: weights.len() });
    }
    let mut total = 0.0;
    for (index, &w) in weights.iter().enumerate() {
        if !(w.is_finite() && w >= 0.0) {
            return Err(MassCenterError::BadWeight { index, value: w });
        }
        total += w;
    }
    if !(total > 0.0) || !total.is_finite() {
        return Err(MassCenterError::ZeroTotalWeight);
    }
    for (index, &z) in points.iter().enumerate() {
        if inside_disk(z) != Sign::Positive {
            return Err(MassCenterError::NotInside { index, z });
        }
    }
    let mut c = params.initial.unwrap_or(C64::ZERO);
    if inside_disk(c) != Sign::Positive {
        return Err(MassCenterError::BadInitial { z: c });
    }
    let mut report = Report::new("weighted_geodesic_mass_center");
    report.note("Alg. 7 at curvature −1; centre kept in original coordinates (NOTES.md, step 7)");

    // At c: tangent mean C = Σ λ_i log_c(z_i) / Σ λ_i, energy Σ λ_i ρ_i², and the Hessian bound
    // L = Σ λ_i ρ_i coth ρ_i / Σ λ_i.
    let eval = |c: C64| -> (C64, f64, f64) {
        let mut sum = C64::ZERO;
        let mut energy = 0.0;
        let mut lip = 0.0;
        for (&z, &w) in points.iter().zip(weights) {
            if w == 0.0 {
                continue;
            }
            let l = log0_unchecked(to_origin(c, z));
            let rho = l.abs();
            sum += l.scale(w);
            energy += w * rho * rho;
            lip += w * if rho > 1e-8 { rho / rho.tanh() } else { 1.0 };
        }
        (sum.scale(1.0 / total), energy, lip / total)
    };

    let (mut grad, mut energy, mut lip) = eval(c);
    let mut converged = false;
    let mut damped = 0usize;
    let mut iterations = 0usize;
    let tol = if params.tolerance.is_finite() && params.tolerance > 0.0 { params.tolerance } else { 1e-12 };
    while iterations < params.max_iterations {
        iterations += 1;
        let s = if lip <= params.unit_step_max_curvature { 1.0 } else { 2.0 / (1.0 + lip) };
        if s < 1.0 {
            damped += 1;
        }
        let cand = from_origin(c, exp0(grad.scale(s)));
        if inside_disk(cand) != Sign::Positive {
            report.note(format!("iteration {iterations}: the step left the disk (points too close to the boundary); stopped"));
            break;
        }
        let res = distance(c, cand);
        report.residuals.push(res);
        c = cand;
        (grad, energy, lip) = eval(c);
        if res < tol {
            converged = true;
            break;
        }
    }
    report.iterations = iterations;
    if damped > 0 {
        report.note(format!("{damped} iteration(s) used the damped step 2/(1+L) (spread point set)"));
    }
    let last = report.residuals.last().copied().unwrap_or(f64::INFINITY);
    report.push_check(
        Check::at_most("mass_center_step", last, tol, format!("after {iterations} iterations"))
            .because("Alg. 7's stopping rule: the last step is below the requested tolerance (hyperbolic distance)"),
    );
    report.measure("mass_center_gradient_library", grad.abs(), "the iteration's own |sum l_i log_c(z_i)| / sum l_i");
    // the optimality residual re-derived by the independent checker
    let pts: Vec<[f64; 2]> = points.iter().map(|z| [z.re, z.im]).collect();
    let gnorm = verify::layout::mass_center_gradient(&pts, weights, [c.re, c.im]);
    let gnorm = if gnorm.is_finite() { gnorm } else { verify::UNBOUNDED };
    report.push_check(Check::at_most(
        "mass_center_gradient",
        gnorm,
        (1e3 * tol).max(1e-9),
        "|Σ λ_i log_c(z_i)| / Σ λ_i at the returned centre",
    ).because("first-order optimality of the weighted geodesic centre; the gradient is at most the Lipschitz bound L times the last step, so 1e3 x the step tolerance (at least 1e-9) leaves room for L up to 1e3"));
    if !converged {
        report.note(format!(
            "did not converge: last step {last:e} ≥ tolerance {tol:e} after {iterations} iterations"
        ));
    }
    report.lenient = params.policy == crate::report::CheckPolicy::Lenient;
    let result = MassCenter { center: c, converged, energy, report };
    result.report.clone().gate(result, params.policy).map_err(MassCenterError::CheckFailed)
}

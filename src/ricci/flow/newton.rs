//! The Newton (and gradient) iterations of one Ricci flow (module doc of [`super`]): solve
//! `H δ = K̄ − K` with one symbolic Cholesky analysis for the whole flow (LU in S² or when `H`
//! stops being positive definite), backtracking on `‖K − K̄‖₂` with only certified-valid
//! trial metrics accepted, then the final lengths and the independent `verify` checks.
use super::evaluator::{Evaluator, Invalid};
use super::{
    final_checks_with_gb, total_area, Method, RicciError, RicciParams, RicciResult, Targets, VerifiedMetric, STALE_ERROR_SHARE, STALE_FACTOR_BELOW, STALE_FORCING,
    STALE_FACTOR_MAX_ITERATIONS, STALL_ITERATIONS, STALL_STEP, STEP_BISECTIONS, STEP_MARGIN,
};
use super::Geometry;
use crate::linalg::pcg::{apply_symmetric, conjugate_gradients, PcgStop};
use crate::linalg::{LinalgError, SparseCholesky, SparseLu};
use crate::metric::EdgeLengths;
use crate::report::Report;
use crate::HalfEdgeMesh;
use faer::sparse::SparseColMat;
use std::time::Instant;

pub(super) enum Solver {
    Cholesky(SparseCholesky),
    Lu(SparseLu),
}

/// The iterate of a [`Flow`] and what its iterations reuse (the Newton matrix and its
/// factorization: one symbolic analysis for the whole flow, whatever its stages).
pub(super) struct FlowState {
    pub(super) u: Vec<f64>,
    pub(super) k: Vec<f64>,
    pub(super) grad: Vec<f64>,
    pub(super) residual: f64,
    pub(super) solver: Option<Solver>,
    pub(super) matrix: Option<SparseColMat<usize, f64>>,
    /// Iterations done since the flow's start.
    pub(super) iteration: usize,
    /// The evaluator's Hessian is that of `u`.
    pub(super) hessian_at_u: bool,
    /// The evaluator's lengths and angles are those of `u`.
    pub(super) evaluated_at_u: bool,
}

pub(super) struct Flow<'a> {
    pub(super) mesh: &'a HalfEdgeMesh,
    pub(super) ev: Evaluator<'a>,
    pub(super) targets: &'a Targets,
    pub(super) params: RicciParams,
    /// Vertices held in the linear system: fixed ones plus the Euclidean pin.
    pub(super) held: Vec<bool>,
    /// Vertices whose curvature is enforced.
    pub(super) active: Vec<bool>,
    /// Euclidean flow without fixed vertices: gauge-fix Σδ = 0.
    pub(super) gauge: bool,
    pub(super) pin: Option<usize>,
    /// Seconds spent in the Newton iterations (reported as `newton_*` timings):
    /// the Newton matrix's evaluation, its factorization, the solve and the line search.
    pub(super) secs: FlowSecs,
    /// Per Newton iteration solved with the last factorization as the preconditioner
    /// ([`STALE_FACTOR_BELOW`]), its conjugate-gradient iterations.
    pub(super) stale_iterations: Vec<usize>,
    /// The curvature error of the iterate whose Newton matrix was factored last (Cholesky).
    pub(super) factored_at: Option<f64>,
    /// The last accepted step's curvature error after / before.
    pub(super) last_contraction: Option<f64>,
    /// While set (a probe stage of [`super::ricci_flow_probed`]): an accepted step shorter
    /// than this after the first iteration ends the iterations as
    /// [`RicciError::NotConverged`] (with a note), the flow being pressed against the
    /// inadmissible metrics.
    pub(super) abandon_below: Option<f64>,
}

/// `φ = (1 + √5)/2`, the exponent of the forcing term ([`Flow::stale_solve`]).
const GOLDEN_RATIO: f64 = 1.618_033_988_749_895;

/// The stop of [`Flow::stale_solve`]: the linear residual's largest entry within
/// `allow_inf` and its sum within `allow_sum`, as one estimate, `max(‖r‖∞, w·|Σr|)` with
/// `w = allow_inf / allow_sum`, relative to its value at `x = 0` (`r = b`).
struct CurvatureStop {
    w: f64,
    scale: f64,
    allowed: f64,
}

impl CurvatureStop {
    fn new(b: &[f64], allow_inf: f64, allow_sum: f64) -> CurvatureStop {
        let w = allow_inf / allow_sum;
        let scale = CurvatureStop::size(b, w);
        CurvatureStop { w, scale, allowed: allow_inf / scale }
    }

    fn size(r: &[f64], w: f64) -> f64 {
        let (mut m, mut sum) = (0.0f64, 0.0f64);
        for &v in r {
            m = m.max(v.abs());
            sum += v;
        }
        m.max(w * sum.abs())
    }
}

impl PcgStop for CurvatureStop {
    fn estimate(&self, _x: &[f64], r: &[f64], _rz: f64, _bx: f64) -> (f64, f64) {
        (CurvatureStop::size(r, self.w) / self.scale, self.allowed)
    }

    fn give_up_when_slow(&self) -> bool {
        true
    }
}

/// Seconds per part of the iterations ([`Flow::secs`]).
#[derive(Default, Clone, Copy)]
pub(super) struct FlowSecs {
    hessian: f64,
    factor: f64,
    solve: f64,
    line_search: f64,
}

fn norm2(x: &[f64]) -> f64 {
    let m = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * x.iter().map(|v| (v / m) * (v / m)).sum::<f64>().sqrt()
}

impl<'a> Flow<'a> {
    pub(super) fn new(mesh: &'a HalfEdgeMesh, eta: &'a [f64], targets: &'a Targets, params: &RicciParams) -> Flow<'a> {
        let ev = Evaluator::new(mesh, params.geometry, eta);
        let n = mesh.n_vertices();
        let active: Vec<bool> = targets.fixed.iter().map(|&f| !f).collect();
        let mut held = targets.fixed.clone();
        let gauge = params.geometry == Geometry::Euclidean && !held.iter().any(|&h| h);
        let pin = if gauge && n > 0 { Some(0) } else { None };
        if let Some(p) = pin {
            held[p] = true;
        }
        Flow { mesh, ev, targets, params: *params, held, active, gauge, pin, secs: FlowSecs::default(), stale_iterations: Vec::new(), factored_at: None, last_contraction: None, abandon_below: None }
    }

    /// `g = K − K̄` on active vertices (0 elsewhere) and the max curvature error.
    pub(super) fn gradient(&self, k: &[f64], out: &mut [f64]) -> f64 {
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

    pub(super) fn algorithm_name(&self) -> String {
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

    pub(super) fn run(mut self, u0: &[f64]) -> Result<RicciResult, RicciError> {
        let mut report = self.new_report(u0);
        let mut st = self.start(u0, &mut report)?;
        let (tol, cap) = (self.params.tol, self.params.max_iterations);
        let mut report = self.iterate(&mut st, tol, cap, report)?;
        self.cholesky_note(&st, &mut report);
        self.finish(st, report)
    }

    pub(super) fn new_report(&self, u0: &[f64]) -> Report {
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
    pub(super) fn start(&mut self, u0: &[f64], report: &mut Report) -> Result<FlowState, RicciError> {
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

    pub(super) fn cholesky_note(&self, st: &FlowState, report: &mut Report) {
        if let Some(Solver::Cholesky(c)) = &st.solver {
            report.note(format!(
                "sparse Cholesky: one symbolic analysis, {} numeric factorizations, {} nonzeros in L; {} Newton systems solved by conjugate gradients preconditioned with the last factorization instead (iterations {:?})",
                c.n_factorizations(),
                c.nnz_factor(),
                self.stale_iterations.len(),
                self.stale_iterations
            ));
        }
        if self.params.stale_factor_solves {
            report.measure(
                "newton_stale_factor_solves",
                self.stale_iterations.len() as f64,
                format!(
                    "Newton systems solved by conjugate gradients preconditioned with the last factorization instead of a new one (iterations {:?}; at most {STALE_FACTOR_MAX_ITERATIONS} each, else factored)",
                    self.stale_iterations
                ),
            );
        }
    }

    /// Newton / gradient iterations from `st` until the curvature error is below `tol` (and
    /// its sum below `tol·√n`), at most until iteration `max_iterations` (counted from the
    /// flow's start). The solver (symbolic analysis, pattern) and the evaluation at the
    /// iterate stay in `st`, so a later call continues exactly as one run would.
    pub(super) fn iterate(&mut self, st: &mut FlowState, tol: f64, max_iterations: usize, mut report: Report) -> Result<Report, RicciError> {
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
        // the stale-factor solves start afresh in each call (a probe's continuation iterates as
        // a new flow from the probe's factors would, bit for bit)
        (self.factored_at, self.last_contraction) = (None, None);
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
                    let t_h = Instant::now();
                    if !hessian_at_u {
                        if let Err(bad) = self.ev.evaluate(&u, true) {
                            // cannot happen at an accepted iterate; report rather than panic
                            return Err(RicciError::InvalidInitialMetric { detail: bad.describe(&self.ev.face_v) });
                        }
                    }
                    if self.held.iter().any(|&h| h) {
                        self.ev.hold_rows(&self.held);
                    }
                    // near the solution: the new Hessian by conjugate gradients preconditioned
                    // with the last factorization, to the accuracy the iteration needs
                    let t_f = Instant::now();
                    let rhs: Vec<f64> = (0..n).map(|i| if self.held[i] { 0.0 } else { -grad[i] }).collect();
                    let stale = match (&solver, self.factored_at, self.last_contraction) {
                        (Some(Solver::Cholesky(c)), Some(at), Some(rho)) if self.params.stale_factor_solves && c.is_factored() && at < STALE_FACTOR_BELOW => {
                            self.stale_solve(c, &rhs, residual, rho, tol, (n_active as f64).sqrt()).map_err(|source| RicciError::Linalg { iteration, source })?
                        }
                        _ => None,
                    };
                    self.secs.hessian += (t_f - t_h).as_secs_f64();
                    self.secs.solve += t_f.elapsed().as_secs_f64();
                    if let Some(x) = stale {
                        delta.copy_from_slice(&x);
                    } else {
                        let mat = match matrix.as_mut() {
                            Some(m) => {
                                m.val_mut().copy_from_slice(&self.ev.val);
                                m
                            }
                            None => matrix.insert(self.ev.matrix()),
                        };
                        let lin = |source| RicciError::Linalg { iteration, source };
                        let t_f = Instant::now();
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
                            // the refactorizations by value: the evaluator's Hessian is
                            // symmetric by construction (each face's symmetrized Jacobian is
                            // subtracted at both positions of an entry, in face order;
                            // `evaluator_hessian_is_symmetric_bit_for_bit`), so the pattern
                            // copies and the symmetry check of `factor` (run on the first
                            // matrix) are skipped: the same faer call on the same values
                            Some(Solver::Cholesky(c)) => match c.factor_values(self.ev.val.clone()) {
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
                        self.factored_at = matches!(solver, Some(Solver::Cholesky(_))).then_some(residual);
                        let t_s = Instant::now();
                        self.secs.factor += (t_s - t_f).as_secs_f64();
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
                        self.secs.solve += t_s.elapsed().as_secs_f64();
                    }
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
            let t_ls = Instant::now();
            let g0 = norm2(&grad);
            let slope0: f64 = grad.iter().zip(&delta).map(|(a, b)| a * b).sum();
            let mut t = 1.0f64;
            let mut accepted = false;
            let mut last_invalid: Option<Invalid> = None;
            let mut first_invalid: Option<Invalid> = None;
            let (mut n_invalid, mut n_no_decrease) = (0usize, 0usize);
            let mut new_residual = residual;
            let mut trial_has_hessian = false;
            let mut tried = t;
            for _ in 0..=ls.max_backtracks {
                tried = t;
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
                let mut next_t = t * ls.shrink;
                match evaluated {
                    Err(bad) => {
                        n_invalid += 1;
                        if let Some(s) = self.admissible_step(&u, &delta, t, &bad, &mut trial) {
                            next_t = s;
                        }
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
                t = next_t;
            }
            self.secs.line_search += t_ls.elapsed().as_secs_f64();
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
            if let Some(min) = self.abandon_below.filter(|&m| iteration >= 1 && t < m) {
                report.note(format!(
                    "probe abandoned at iteration {iteration}: step length {t:e} below {min:e} (the iterates press against the inadmissible metrics; curvature error {residual:e} before the step)"
                ));
                report.residuals.push(new_residual);
                report.iterations = iteration + 1;
                return Err(RicciError::NotConverged {
                    iterations: iteration + 1,
                    residual: new_residual,
                    total_error: sum_error(&g_trial),
                    tol,
                    report: Box::new(report),
                });
            }
            self.last_contraction = Some(new_residual / residual);
            hessian_at_u = trial_has_hessian;
            std::mem::swap(&mut u, &mut trial);
            std::mem::swap(&mut k, &mut k_trial);
            std::mem::swap(&mut grad, &mut g_trial);
            residual = new_residual;
            total_error = sum_error(&grad);
            report.residuals.push(residual);
            iteration += 1;
            log::info!("ricci flow ({:?}, {n} vertices): iteration {iteration}, curvature error {residual:.2e}", self.params.geometry);
        }
        report.iterations = iteration;
        // the evaluator's buffers hold the last evaluation: the accepted trial, now `u` (or
        // the start's, with no iteration)
        *st = FlowState { u, k, grad, residual, solver, matrix, iteration, hessian_at_u, evaluated_at_u: true };
        Ok(report)
    }

    /// The Newton step `H δ = rhs` of the current Hessian (`self.ev.val`, held rows included;
    /// `rhs = −g`, 0 on held rows) by conjugate gradients preconditioned with the last
    /// factorization `c`, or `None` when they are slow (the caller factors). The linear
    /// residual `r = −g − H δ` is, to first order, the curvature error the inexact step adds to
    /// the next iterate; the iterations stop once it is below the forcing term of Eisenstat
    /// and Walker (1996, choice 2) `η = γ·ρ^φ` times the curvature error `e` now (`ρ` the last
    /// step's contraction `e_after / e_before`, `φ` the golden ratio, `γ` = [`STALE_FORCING`]:
    /// the iteration's superlinear rate is kept), or below [`STALE_ERROR_SHARE`] × the
    /// tolerance once that is larger; likewise its sum against the flow's sum criterion
    /// (`× √n`, `sqrt_active` = √n over the active vertices).
    fn stale_solve(&mut self, c: &SparseCholesky, rhs: &[f64], residual: f64, rho: f64, tol: f64, sqrt_active: f64) -> Result<Option<Vec<f64>>, LinalgError> {
        let forcing = STALE_FORCING * rho.min(1.0).powf(GOLDEN_RATIO);
        let allow_inf = (STALE_ERROR_SHARE * tol).max(forcing * residual);
        // (the flow's sum criterion is `tol·√n` over the n active vertices)
        let allow_sum = (STALE_ERROR_SHARE * (tol * sqrt_active)).max(forcing * residual * sqrt_active);
        let stop = CurvatureStop::new(rhs, allow_inf, allow_sum);
        let ev = &self.ev;
        let solved = conjugate_gradients(
            |x, y| apply_symmetric(&ev.col_ptr, &ev.row_idx, &ev.val, x, y),
            |r, z| {
                z.copy_from_slice(r);
                c.solve_block_in_place(z, 1)
            },
            rhs,
            STALE_FACTOR_MAX_ITERATIONS,
            &stop,
        )?;
        Ok(solved.map(|s| {
            self.stale_iterations.push(s.iterations);
            s.x
        }))
    }

    /// The next line-search step after the trial `u + t·delta` was rejected as inadmissible
    /// (`bad`): [`STEP_MARGIN`] × the largest step in `(0, t)` at which every face that
    /// failed is admissible ([`STEP_BISECTIONS`] halvings of `[0, t]`, each deciding by the
    /// certified test of the evaluation, [`Evaluator::faces_admissible`]), instead of
    /// halving. The next trial is evaluated in full as any other, so this only chooses where
    /// to look: a step cut by a few faces at 0.8 is taken near 0.8, not at 0.5 (the cut
    /// cortex of conte69: 8 and 7 Newton iterations become 6 and 6). `None` (halve) when a
    /// vertex failed, more than [`MAX_STEP_FACES`] faces did, or none of the bisection's steps
    /// is admissible. `scratch` holds the bisection's points.
    fn admissible_step(&self, u: &[f64], delta: &[f64], t: f64, bad: &Invalid, scratch: &mut [f64]) -> Option<f64> {
        if !self.params.line_search.step_from_faces || bad.n_vertices > 0 || bad.reason.is_some() || bad.step_faces.is_empty() || bad.step_faces.len() != bad.n_faces {
            return None;
        }
        let (mut lo, mut hi) = (0.0f64, t);
        for _ in 0..STEP_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            for i in 0..u.len() {
                scratch[i] = u[i] + mid * delta[i];
            }
            if self.ev.faces_admissible(scratch, &bad.step_faces) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (lo > 0.0).then_some(STEP_MARGIN * lo)
    }

    /// Final lengths, area and the independent checks.
    pub(super) fn finish(mut self, st: FlowState, mut report: Report) -> Result<RicciResult, RicciError> {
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
        let t_c = Instant::now();
        let (checks, gb) = final_checks_with_gb(mesh, g, &face_lengths, &self.targets.curvature, &self.active, self.params.tol);
        let s = self.secs;
        for (name, secs) in [("newton_hessian", s.hessian), ("newton_factor", s.factor), ("newton_solve", s.solve), ("line_search", s.line_search), ("checks", t_c.elapsed().as_secs_f64())] {
            report.time(name, secs);
        }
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

//! The diffusion's Newton systems solved by conjugate gradients preconditioned with the
//! factor of their **complex-linear part**.
//!
//! In the per-vertex charts of [`super::system::edge_term`] each 2×2 block of the Newton
//! matrix `H` is a rotation times `−k` (the transition `P_vw`, complex multiplication) plus
//! the curvature terms `k (c − 1) n nᵀ`, `c − 1 = O(ρ²)` in the image edge length `ρ`. A real
//! 2×2 block `M` splits into a complex-linear part `z ↦ c z`, `c = ((M₀₀ + M₁₁) + i (M₁₀ − M₀₁))/2`,
//! and an anti-linear rest `z ↦ a z̄`; the complex-linear parts of a real symmetric `H` form a
//! Hermitian `n × n` matrix `C` (the block at `(w, v)` is `Mᵀ`, whose `c` is the conjugate).
//! Its real form is `H` without the anisotropic rest of the curvature terms, so `C` is positive
//! definite where `H` is and `C⁻¹ H` is the identity up to `O(ρ²)`: conjugate gradients on
//! `H δ = g` with `C⁻¹` as the preconditioner reach a relative residual of
//! [`PCG_TOLERANCE`] in a few iterations, and `C`'s factor has a quarter of the entries of
//! `H`'s (measured on the conte69 cortex, 29k vertices: 1.67M complex against 6.23M real
//! entries, numeric factorization 0.06–0.08 s against 0.16–0.23 s).
//!
//! The same iterations ([`conjugate_gradients`]) serve the real path of the landmarked
//! diffusion near its fixed point, preconditioned with the last *real* factorization instead
//! of a new one (`super::STALE_FACTOR_BELOW`). Both stop as soon as the step is as accurate as
//! the Newton iteration needs ([`PcgStop`]): well below its own quadratic error early, well
//! below the diffusion's tolerance late (36k closed pair: 2, 3, 1 iterations against 4, 4, 4
//! to the residual floor).
use super::system::NewtonPattern;
pub(super) use crate::linalg::pcg::{apply_symmetric, conjugate_gradients, PcgSolve, PCG_TOLERANCE};
use crate::linalg::{HermitianCholesky, LinalgError};
use faer::c64;

/// Iterations after which the conjugate gradients give up (the caller then factors `H`).
pub(super) const PCG_MAX_ITERATIONS: usize = 60;

/// The complex-linear Newton factor and the real matrix it preconditions.
pub(in crate::registration) struct ComplexNewton {
    /// Per complex entry (storage order) the positions `[M₀₀, M₁₀, M₀₁, M₁₁]` of its 2×2 block
    /// in the real pattern's values.
    quad: Vec<[u32; 4]>,
    chol: HermitianCholesky,
    /// The real pattern's column pointers and rows (the operator of the iterations).
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// The real values of the last factored matrix.
    val: Vec<f64>,
    /// Preconditioner buffer.
    z: std::sync::Mutex<Vec<c64>>,
}

impl ComplexNewton {
    /// The complex pattern of `p` (vertex `w`'s rows in vertex `v`'s column wherever the real
    /// pattern holds their 2×2 block) and its symbolic analysis; `None` if some block of `p` is
    /// not complete (never for [`NewtonPattern::from_ends`]).
    pub(super) fn new(p: &NewtonPattern) -> Option<Result<ComplexNewton, LinalgError>> {
        let n = p.n;
        let (cp, ri) = (&p.col_ptr, &p.row_idx);
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(ri.len() / 4);
        let mut quad = Vec::with_capacity(ri.len() / 4);
        col_ptr.push(0usize);
        for j in 0..n {
            let (a0, a1) = (cp[2 * j], cp[2 * j + 1]);
            let (b0, b1) = (cp[2 * j + 1], cp[2 * j + 2]);
            if a1 - a0 != b1 - b0 || (a1 - a0) % 2 != 0 {
                return None;
            }
            for k in (0..a1 - a0).step_by(2) {
                let (pa, pb) = (a0 + k, b0 + k);
                let r = ri[pa];
                if r % 2 != 0 || ri[pa + 1] != r + 1 || ri[pb] != r || ri[pb + 1] != r + 1 {
                    return None;
                }
                row_idx.push(r / 2);
                quad.push([pa as u32, pa as u32 + 1, pb as u32, pb as u32 + 1]);
            }
            col_ptr.push(row_idx.len());
        }
        Some(HermitianCholesky::analyze(n, col_ptr, row_idx).map(|chol| ComplexNewton {
            quad,
            chol,
            col_ptr: p.col_ptr.clone(),
            row_idx: p.row_idx.clone(),
            val: Vec::new(),
            z: std::sync::Mutex::new(vec![c64::new(0.0, 0.0); n]),
        }))
    }

    /// Whether this was built from the pattern `p` (the real pattern's arrays are equal).
    pub(super) fn serves(&self, p: &NewtonPattern) -> bool {
        self.col_ptr == p.col_ptr && self.row_idx == p.row_idx
    }

    /// Whether a factorization is current.
    pub(super) fn is_factored(&self) -> bool {
        self.chol.is_factored()
    }

    /// Numeric factorization of the complex-linear part of the real matrix with the values
    /// `val` (storage order of the pattern it was built from); `val` is kept as the operator of
    /// the next solves.
    pub(super) fn factor(&mut self, val: Vec<f64>) -> Result<(), LinalgError> {
        let c: Vec<c64> = self
            .quad
            .iter()
            .map(|q| {
                let [m00, m10, m01, m11] = q.map(|p| val[p as usize]);
                c64::new(0.5 * (m00 + m11), 0.5 * (m10 - m01))
            })
            .collect();
        self.val = val;
        self.chol.factor_values(&c)
    }

    /// `z = C⁻¹ r` (real layout `[re, im]` per vertex).
    fn precondition(&self, r: &[f64], out: &mut [f64]) -> Result<(), LinalgError> {
        // (a poisoned buffer is only scratch: overwritten below)
        let mut z = self.z.lock().unwrap_or_else(|e| e.into_inner());
        for (v, zv) in z.iter_mut().enumerate() {
            *zv = c64::new(r[2 * v], r[2 * v + 1]);
        }
        self.chol.solve_in_place(&mut z)?;
        for (v, zv) in z.iter().enumerate() {
            out[2 * v] = zv.re;
            out[2 * v + 1] = zv.im;
        }
        Ok(())
    }

    /// Conjugate gradients on `H x = b` (`H` the last factored real matrix) preconditioned
    /// by `C⁻¹`, from `x = 0`, until `stop` ([`conjugate_gradients`]). `Ok(None)` when they
    /// do not get there in [`PCG_MAX_ITERATIONS`] or meet a direction of non-positive
    /// curvature (`H` not positive definite): the caller factors `H` instead.
    pub(super) fn solve(&self, b: &[f64], stop: &PcgStop) -> Result<Option<PcgSolve>, LinalgError> {
        self.solve_other(&self.val, b, PCG_MAX_ITERATIONS, stop)
    }

    /// [`ComplexNewton::solve`] for another real matrix of the same pattern (values `val`, e.g.
    /// the next sweep's) with this factorization as the preconditioner, at most
    /// `max_iterations`. The operator of later [`ComplexNewton::solve`]s stays the factored one.
    pub(super) fn solve_other(&self, val: &[f64], b: &[f64], max_iterations: usize, stop: &PcgStop) -> Result<Option<PcgSolve>, LinalgError> {
        conjugate_gradients(|x, y| apply_symmetric(&self.col_ptr, &self.row_idx, val, x, y), |r, z| self.precondition(r, z), b, max_iterations, stop)
    }
}

/// When the conjugate gradients of a Newton solve stop (besides the relative residual
/// [`PCG_TOLERANCE`], which always suffices).
///
/// An inexact Newton step whose error is well below the step's own quadratic error `C·d²`
/// (`d` its largest per-vertex length) converges as the exact one; near the end, an error
/// well below the diffusion's tolerance changes neither the stopping decision nor the fixed
/// point beyond it. So the iterations stop once the estimated error of the step, in the
/// largest per-vertex length, is below `ERROR_SHARE · max(tolerance, C·d²)`: the relative
/// error is estimated in the energy norm, `‖x − x_i‖_H / ‖x‖_H ≈ √(r_iᵀ M⁻¹ r_i / bᵀx_i)`
/// (exact when the preconditioner `M` is `H`; CG keeps `bᵀx_i > 0`), times `max_v |x_i,v|`.
/// `ERROR_SHARE` = [`PCG_ERROR_SHARE`] leaves a factor 10 below the 0.1 at which the inexactness
/// would start to show in the next step, for the gap between the energy norm and the largest
/// per-vertex length.
#[derive(Clone, Copy, Debug)]
pub(super) struct PcgStop {
    /// The diffusion's displacement tolerance.
    pub(super) tolerance: f64,
    /// The quadratic convergence constant `C` (next step ≈ `C·d²`; from the diffusion's
    /// last two full steps, else [`QUADRATIC_CONSTANT_DEFAULT`]); 0: no quadratic allowance.
    pub(super) quadratic: f64,
    /// Give up as soon as the error's decrease per iteration so far (geometric) predicts more
    /// than one iteration beyond the limit (a preconditioner far from the matrix: the caller's
    /// factorization is then cheaper than the iterations that would precede it).
    pub(super) give_up_when_slow: bool,
}

/// The largest per-vertex length of `x` (real layout `[re, im]` per vertex): a step's `d`.
pub(super) fn largest_vertex_length(x: &[f64]) -> f64 {
    x.chunks_exact(2).map(|c| c[0].hypot(c[1])).fold(0.0f64, f64::max)
}

/// The share of `max(tolerance, C·d²)` a solve's estimated step error may reach ([`PcgStop`]).
pub(super) const PCG_ERROR_SHARE: f64 = 1e-2;

/// `C` before the diffusion has measured one (next step ≈ `C·d²`): measured 0.07–0.17 on
/// conte69 and 0.08 on the 36k closed pair, so 0.05 undershoots them (a tighter stop).
pub(super) const QUADRATIC_CONSTANT_DEFAULT: f64 = 0.05;

impl PcgStop {
    /// Only the relative residual [`PCG_TOLERANCE`] stops the iterations.
    #[cfg(test)]
    pub(super) const RESIDUAL_ONLY: PcgStop = PcgStop { tolerance: 0.0, quadratic: 0.0, give_up_when_slow: false };
}

impl crate::linalg::pcg::PcgStop for PcgStop {
    /// For the iterate `x` (real layout `[re, im]` per vertex) with `r·z = rz`, `b·x = bx`: the
    /// estimated relative error (energy norm; 1 at `x = 0`) and the relative error [`PcgStop`]
    /// allows.
    fn estimate(&self, x: &[f64], _r: &[f64], rz: f64, bx: f64) -> (f64, f64) {
        if !(bx > 0.0) || !(rz >= 0.0) {
            return (f64::INFINITY, 0.0);
        }
        let d = largest_vertex_length(x);
        ((rz / bx).sqrt(), PCG_ERROR_SHARE * self.tolerance.max(self.quadratic * d * d) / d)
    }

    fn give_up_when_slow(&self) -> bool {
        self.give_up_when_slow
    }
}

#[cfg(test)]
mod tests {
    use super::super::system::{assemble_system_serial, NewtonPattern};
    use super::super::Edge;
    use super::*;
    use crate::hyperbolic::{Mobius, C64};
    use crate::linalg::SparseCholesky;

    /// A triangulated `s × s` grid imaged near the origin (edges ~0.02 hyperbolic) whose right
    /// half is stored in charts rotated by `θ` (its edges to the left half carry the rotation as
    /// their holonomy, as the transitions of a cover do), three anchor vertices with an extra
    /// identity diagonal (the positive definite part a fixed image gives), and the Newton
    /// system there: `(pattern, real values, rhs)`. `wiggle`: the amplitude of the images'
    /// sine displacement (0.003 for the tests of one matrix).
    fn grid_system_at(s: usize, theta: f64, wiggle: f64) -> (NewtonPattern, Vec<f64>, Vec<f64>) {
        let n = s * s;
        let id = |i: usize, j: usize| i * s + j;
        let rot = Mobius::disk_automorphism(theta, C64::ZERO).unwrap();
        let right = |v: usize| v % s >= s / 2;
        let f: Vec<C64> = (0..n)
            .map(|v| {
                let p = C64::new(0.01 * (v % s) as f64 - 0.1, 0.01 * (v / s) as f64 - 0.1 + wiggle * ((v % s) as f64 * 0.7).sin());
                // a right-half image in its own chart: rot⁻¹ of its grid point
                if right(v) {
                    rot.inverse().apply_c64(p)
                } else {
                    p
                }
            })
            .collect();
        let mut edges = Vec::new();
        let mut push = |v: usize, w: usize, k: f64| {
            // K maps w's chart into v's: the rotation when only w is on the right, its inverse
            // when only v is
            let m = match (right(v), right(w)) {
                (false, true) => rot,
                (true, false) => rot.inverse(),
                _ => Mobius::IDENTITY,
            };
            edges.push(Edge { v, w, k, m, minv: m.inverse() });
        };
        for i in 0..s {
            for j in 0..s {
                if j + 1 < s {
                    push(id(i, j), id(i, j + 1), 1.0);
                }
                if i + 1 < s {
                    push(id(i, j), id(i + 1, j), 1.0);
                }
                if i + 1 < s && j + 1 < s {
                    push(id(i, j), id(i + 1, j + 1), 0.3);
                }
            }
        }
        let (mut vals, mut diag, mut rhs) = (vec![[0.0; 4]; edges.len()], vec![[0.0; 3]; n], vec![0.0; 2 * n]);
        assemble_system_serial(&edges, &f, &mut vals, &mut diag, &mut rhs).unwrap();
        for v in [0, s - 1, n - 1] {
            diag[v][0] += 1.0;
            diag[v][2] += 1.0;
        }
        let ends = |i: usize| (edges[i].v, edges[i].w);
        let p = NewtonPattern::from_ends(n, ends, edges.len()).unwrap();
        let val = p.fill_values(&vals, &diag).unwrap();
        (p, val, rhs)
    }

    fn grid_system(s: usize, theta: f64) -> (NewtonPattern, Vec<f64>, Vec<f64>) {
        grid_system_at(s, theta, 0.003)
    }

    fn direct_solve(p: &NewtonPattern, val: &[f64], rhs: &[f64]) -> Vec<f64> {
        SparseCholesky::new(&p.matrix(val.to_vec())).unwrap().solve(rhs).unwrap().x
    }

    /// Largest per-vertex length of `x` and of `x − y` (real layout `[re, im]` per vertex).
    fn vertex_max(x: &[f64], y: &[f64]) -> (f64, f64) {
        let diff: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
        (largest_vertex_length(x), largest_vertex_length(&diff))
    }

    /// The error-target stop ([`PcgStop`]) ends the iterations before the residual floor and
    /// the step then errs, in its largest per-vertex length, by at most 10× the allowed
    /// `PCG_ERROR_SHARE · max(tolerance, C·d²)` (the factor-10 gap `PCG_ERROR_SHARE` leaves for
    /// the energy norm against the largest per-vertex length), for a quadratic allowance and
    /// for a tolerance allowance. Checked by hand on a planted defect: with the estimate's
    /// square root left out (`rz / bx`), the solve stops after 1 iteration with an error 74×
    /// the allowance.
    #[test]
    fn error_target_stops_early_within_its_bound() {
        let (p, val, rhs) = grid_system(30, 1.1);
        let direct = direct_solve(&p, &val, &rhs);
        let mut cx = ComplexNewton::new(&p).unwrap().unwrap();
        cx.factor(val).unwrap();
        let full = cx.solve(&rhs, &PcgStop::RESIDUAL_ONLY).unwrap().expect("converges");
        let (d, _) = vertex_max(&direct, &direct);
        for (tolerance, quadratic) in [(1e-9, QUADRATIC_CONSTANT_DEFAULT), (1e-3 * d, 0.0)] {
            let stop = PcgStop { tolerance, quadratic, give_up_when_slow: false };
            let s = cx.solve(&rhs, &stop).unwrap().expect("converges");
            let (_, err) = vertex_max(&s.x, &direct);
            let allowed = PCG_ERROR_SHARE * tolerance.max(quadratic * d * d);
            assert!(s.iterations < full.iterations, "{} iterations with the error target against {} to the residual floor", s.iterations, full.iterations);
            assert!(err <= 10.0 * allowed, "step error {err:e} against the allowed {allowed:e} (tolerance {tolerance:e}, C {quadratic})");
        }
    }

    /// The Newton matrix at moved images solved by conjugate gradients preconditioned with the
    /// factor of the matrix before the move ([`super::super::STALE_FACTOR_BELOW`]): within 4
    /// iterations, the step within 10× the allowed error of the direct solve of the new
    /// matrix; likewise with the complex-linear factor before the move (within 8). Planted: the factor of another gauge's matrix (charts rotated by 0.2 instead
    /// of 1.1 rad) makes the iterations give up at once (`give_up_when_slow`), after at most
    /// two preconditioner applications, rather than spend the iterations a factorization
    /// would cost.
    #[test]
    fn stale_factor_preconditions_the_moved_matrix_or_gives_up() {
        let (p, val0, _) = grid_system_at(30, 1.1, 0.003);
        let (p1, val1, rhs1) = grid_system_at(30, 1.1, 0.0033);
        assert!(p1.col_ptr == p.col_ptr && p1.row_idx == p.row_idx);
        let direct = direct_solve(&p, &val1, &rhs1);
        let (d, _) = vertex_max(&direct, &direct);
        // the allowance of a step near the tolerance: 1e-7 of the step
        let stop = PcgStop { tolerance: 1e-5 * d, quadratic: 0.0, give_up_when_slow: true };
        let allowed = PCG_ERROR_SHARE * stop.tolerance;
        let run = |pre: &SparseCholesky, calls: &std::cell::Cell<usize>| {
            conjugate_gradients(
                |x, y| apply_symmetric(&p.col_ptr, &p.row_idx, &val1, x, y),
                |r, z| {
                    calls.set(calls.get() + 1);
                    z.copy_from_slice(r);
                    pre.solve_block_in_place(z, 1)
                },
                &rhs1,
                4,
                &stop,
            )
            .unwrap()
        };
        let stale = SparseCholesky::new(&p.matrix(val0)).unwrap();
        let calls = std::cell::Cell::new(0);
        let s = run(&stale, &calls).expect("the factor before the move preconditions the moved matrix");
        let (_, err) = vertex_max(&s.x, &direct);
        assert!(s.iterations <= 4 && err <= 10.0 * allowed, "{} iterations, step error {err:e} against the allowed {allowed:e}", s.iterations);
        // planted: another gauge's factor
        let (_, val_g, _) = grid_system_at(30, 0.2, 0.003);
        let other = SparseCholesky::new(&p.matrix(val_g)).unwrap();
        let calls = std::cell::Cell::new(0);
        assert!(run(&other, &calls).is_none(), "another gauge's factor must not serve");
        assert!(calls.get() <= 2, "{} preconditioner applications before giving up", calls.get());
        // the complex-linear factor before the move (the closed diffusion's stale solve,
        // `super::super::STALE_COMPLEX_MAX_ITERATIONS`), and another gauge's
        let mut cx = ComplexNewton::new(&p).unwrap().unwrap();
        cx.factor(grid_system_at(30, 1.1, 0.003).1).unwrap();
        let s = cx.solve_other(&val1, &rhs1, 8, &stop).unwrap().expect("the complex factor before the move preconditions the moved matrix");
        let (_, err) = vertex_max(&s.x, &direct);
        assert!(err <= 10.0 * allowed, "{} iterations, step error {err:e} against the allowed {allowed:e}", s.iterations);
        let mut cg = ComplexNewton::new(&p).unwrap().unwrap();
        cg.factor(grid_system_at(30, 0.2, 0.003).1).unwrap();
        assert!(cg.solve_other(&val1, &rhs1, 8, &stop).unwrap().is_none(), "another gauge's complex factor must not serve");
    }

    /// On the rotated grid the preconditioned conjugate gradients reach [`PCG_TOLERANCE`] in a
    /// few iterations (the anisotropic rest is O(ρ²)), their step is the direct real
    /// Cholesky solve's to 1e-8 relative, and its true residual is within 10× the tolerance;
    /// on an indefinite matrix whose complex-linear part is positive definite they give up
    /// (the caller's fallback to the real factorization). Planted: the preconditioner with the conjugate transitions (`M₁₀ ↔ M₀₁`, the sign of
    /// `c`'s imaginary part) — a complex structure wrong on every edge across the rotated
    /// charts — needs several times the iterations or does not converge.
    #[test]
    fn complex_preconditioned_gradients_give_the_direct_newton_step() {
        let (p, val, rhs) = grid_system(30, 1.1);
        let direct = {
            let a = p.matrix(val.clone());
            let c = SparseCholesky::new(&a).unwrap();
            c.solve(&rhs).unwrap().x
        };
        let mut cx = ComplexNewton::new(&p).unwrap().unwrap();
        assert!(cx.serves(&p));
        cx.factor(val.clone()).unwrap();
        let s = cx.solve(&rhs, &PcgStop::RESIDUAL_ONLY).unwrap().expect("converges");
        let scale = direct.iter().map(|x| x.abs()).fold(0.0f64, f64::max);
        let err = s.x.iter().zip(&direct).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max) / scale;
        let mut hx = vec![0.0; rhs.len()];
        apply_symmetric(&cx.col_ptr, &cx.row_idx, &cx.val, &s.x, &mut hx);
        let nb = rhs.iter().map(|x| x * x).sum::<f64>().sqrt();
        let true_res = hx.iter().zip(&rhs).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt() / nb;
        assert!(s.iterations <= 8, "{} iterations", s.iterations);
        assert!(err < 1e-8, "PCG step differs from the direct solve by {err:e} (relative)");
        assert!(true_res < 10.0 * PCG_TOLERANCE, "true residual {true_res:e}");
        // an indefinite matrix whose complex-linear part stays positive definite (an
        // anisotropic diagonal block [[d + a, 0], [0, d − a]], a = 100 d, at one vertex): the
        // iterations meet non-positive curvature and give up, so the caller factors the real
        // matrix (with its Levenberg shift) instead of taking a step of an indefinite model
        {
            let v = 465usize;
            let (d0, d1) = (p.col_ptr[2 * v], p.col_ptr[2 * v + 1]);
            let px = d0 + p.row_idx[d0..d1].binary_search(&(2 * v)).unwrap();
            let py = d1 + p.row_idx[d1..p.col_ptr[2 * v + 2]].binary_search(&(2 * v + 1)).unwrap();
            let mut ind = val.clone();
            let a = 100.0 * ind[px];
            ind[px] += a;
            ind[py] -= a;
            let mut cx = ComplexNewton::new(&p).unwrap().unwrap();
            cx.factor(ind).unwrap();
            let mut b = vec![0.0; rhs.len()];
            b[2 * v + 1] = 1.0;
            assert!(cx.solve(&b, &PcgStop::RESIDUAL_ONLY).unwrap().is_none(), "an indefinite direction must end the iterations");
        }
        // planted: conjugate transitions
        let mut bad = ComplexNewton::new(&p).unwrap().unwrap();
        bad.quad.iter_mut().for_each(|q| q.swap(1, 2));
        bad.factor(val).unwrap();
        match bad.solve(&rhs, &PcgStop::RESIDUAL_ONLY).unwrap() {
            None => {}
            Some(b) => assert!(b.iterations >= 3 * s.iterations, "the conjugated preconditioner converged in {} iterations against {}", b.iterations, s.iterations),
        }
    }
}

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
use super::system::NewtonPattern;
use crate::linalg::{HermitianCholesky, LinalgError};
use faer::c64;

/// Relative residual `‖H δ − g‖₂ / ‖g‖₂` the conjugate gradients stop at. An inexact Newton
/// step with relative residual `η` converges as the exact one while `η` is below the step's
/// own quadratic error: on the closed 36k pair the steps are 3.3e-2, 9.1e-5, 5.7e-10 with
/// relative errors of order `η·√κ(H)` (κ ≤ ~1e6 for these Laplacians: ≤ 1e-7), far below
/// the next step's size. Measured: each iteration divides the residual by ~300 (1e-12 took 4–5
/// iterations, 1e-10 takes 4), so the tolerance costs little.
pub(super) const PCG_TOLERANCE: f64 = 1e-10;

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
    z: std::cell::RefCell<Vec<c64>>,
}

/// A solve by [`ComplexNewton::solve`].
pub(super) struct PcgSolve {
    pub(super) x: Vec<f64>,
    pub(super) iterations: usize,
    #[allow(dead_code)]
    pub(super) residual: f64,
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
            z: std::cell::RefCell::new(vec![c64::new(0.0, 0.0); n]),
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

    /// `y = H x` (symmetric, both triangles stored: row `i` is column `i`).
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        use rayon::prelude::*;
        let (cp, ri, val) = (&self.col_ptr, &self.row_idx, &self.val);
        y.par_iter_mut().enumerate().with_min_len(4096).for_each(|(i, yi)| {
            let mut s = 0.0;
            for p in cp[i]..cp[i + 1] {
                s += val[p] * x[ri[p]];
            }
            *yi = s;
        });
    }

    /// `z = C⁻¹ r` (real layout `[re, im]` per vertex).
    fn precondition(&self, r: &[f64], out: &mut [f64]) -> Result<(), LinalgError> {
        let mut z = self.z.borrow_mut();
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
    /// by `C⁻¹`, from `x = 0`, to the relative residual [`PCG_TOLERANCE`]. `Ok(None)` when they
    /// do not get there in [`PCG_MAX_ITERATIONS`] or meet a direction of non-positive
    /// curvature (`H` not positive definite): the caller factors `H` instead. Every sum runs
    /// in index order (the same bits on any thread count).
    pub(super) fn solve(&self, b: &[f64]) -> Result<Option<PcgSolve>, LinalgError> {
        let m = b.len();
        let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(x, y)| x * y).sum::<f64>();
        let nb = dot(b, b).sqrt();
        let mut x = vec![0.0; m];
        if nb == 0.0 {
            return Ok(Some(PcgSolve { x, iterations: 0, residual: 0.0 }));
        }
        let mut r = b.to_vec();
        let mut z = vec![0.0; m];
        self.precondition(&r, &mut z)?;
        let mut p = z.clone();
        let mut q = vec![0.0; m];
        let mut rz = dot(&r, &z);
        for it in 1..=PCG_MAX_ITERATIONS {
            self.apply(&p, &mut q);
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
            self.precondition(&r, &mut z)?;
            let rz_new = dot(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..m {
                p[i] = z[i] + beta * p[i];
            }
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::super::system::{assemble_system_serial, newton_matrix, NewtonPattern};
    use super::super::Edge;
    use super::*;
    use crate::hyperbolic::{Mobius, C64};
    use crate::linalg::SparseCholesky;

    /// A triangulated `s × s` grid imaged near the origin (edges ~0.02 hyperbolic) whose right
    /// half is stored in charts rotated by `θ` (its edges to the left half carry the rotation as
    /// their holonomy, as the transitions of a cover do), three anchor vertices with an extra
    /// identity diagonal (the positive definite part a fixed image gives), and the Newton
    /// system there: `(pattern, real values, rhs)`.
    fn grid_system(s: usize, theta: f64) -> (NewtonPattern, Vec<f64>, Vec<f64>) {
        let n = s * s;
        let id = |i: usize, j: usize| i * s + j;
        let rot = Mobius::disk_automorphism(theta, C64::ZERO).unwrap();
        let right = |v: usize| v % s >= s / 2;
        let f: Vec<C64> = (0..n)
            .map(|v| {
                let p = C64::new(0.01 * (v % s) as f64 - 0.1, 0.01 * (v / s) as f64 - 0.1 + 0.003 * ((v % s) as f64 * 0.7).sin());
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
        let s = cx.solve(&rhs).unwrap().expect("converges");
        let scale = direct.iter().map(|x| x.abs()).fold(0.0f64, f64::max);
        let err = s.x.iter().zip(&direct).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max) / scale;
        let mut hx = vec![0.0; rhs.len()];
        cx.apply(&s.x, &mut hx);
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
            assert!(cx.solve(&b).unwrap().is_none(), "an indefinite direction must end the iterations");
        }
        // planted: conjugate transitions
        let mut bad = ComplexNewton::new(&p).unwrap().unwrap();
        bad.quad.iter_mut().for_each(|q| q.swap(1, 2));
        bad.factor(val).unwrap();
        match bad.solve(&rhs).unwrap() {
            None => {}
            Some(b) => assert!(b.iterations >= 3 * s.iterations, "the conjugated preconditioner converged in {} iterations against {}", b.iterations, s.iterations),
        }
    }
}

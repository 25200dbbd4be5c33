//! The shift-inverted operator `K = C⁻¹ M C⁻ᵀ` on faer's sparse Cholesky factor of `L + σM`.

use super::super::LinalgError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, supernodal, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering};
use faer::sparse::linalg::triangular_solve;
use faer::sparse::{SparseColMat, SparseColMatRef};
use faer::reborrow::ReborrowMut;
use faer::{Conj, MatMut, MatRef, Par, Side};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use super::pencil::MassRep;

pub(super) struct Factor {
    pub(super) symbolic: SymbolicCholesky<usize>,
    pub(super) values: Vec<f64>,
    pub(super) n: usize,
    /// A column-compressed copy of a supernodal factor's `R` (diagonal first in each column,
    /// 32-bit indices), built once, so the block solves run faer's simplicial multi-column
    /// kernel (`sparse::linalg::triangular_solve`, four columns per sweep of the factor)
    /// instead of the supernodal solve, whose per-supernode dense-kernel calls dominate for
    /// the small supernodes of a surface mesh's factor. `None` for a simplicial factor (already
    /// column-compressed) or when the factor does not fit 32-bit indices.
    pub(super) csc: Option<SparseColMat<u32, f64>>,
}

/// The supernodal factor `R` as a compressed sparse column matrix with 32-bit indices, the
/// diagonal entry first in every column (what faer's simplicial triangular solves assume);
/// `None` when `nnz(R)` or `n` exceed `u32`.
fn supernodal_to_csc(s: &faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky<usize>, values: &[f64], n: usize) -> Option<SparseColMat<u32, f64>> {
    use faer::sparse::SymbolicSparseColMat;
    let llt = supernodal::SupernodalLltRef::<'_, usize, f64>::new(s, values);
    let mut col_ptr: Vec<u32> = Vec::with_capacity(n + 1);
    let mut row_idx: Vec<u32> = Vec::new();
    let mut val: Vec<f64> = Vec::new();
    col_ptr.push(0);
    for sn in 0..s.n_supernodes() {
        let node = llt.supernode(sn);
        let start = node.start();
        let m = node.val();
        let ncols = m.ncols();
        let pattern = node.pattern();
        for jj in 0..ncols {
            for r in jj..ncols {
                row_idx.push(u32::try_from(start + r).ok()?);
                val.push(m[(r, jj)]);
            }
            for (pr, &row) in pattern.iter().enumerate() {
                row_idx.push(u32::try_from(row).ok()?);
                val.push(m[(ncols + pr, jj)]);
            }
            col_ptr.push(u32::try_from(row_idx.len()).ok()?);
        }
    }
    if col_ptr.len() != n + 1 {
        return None;
    }
    let sym = SymbolicSparseColMat::new_unsorted_checked(n, n, col_ptr, None, row_idx);
    Some(SparseColMat::new(sym, val))
}

impl Factor {
    pub(super) fn new(a: &SparseColMat<usize, f64>) -> Result<Factor, LinalgError> {
        let n = a.nrows();
        let symbolic = factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default())
            .map_err(|e| LinalgError::Solver(format!("symbolic Cholesky failed: {e:?}")))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let mut buf = MemBuffer::try_new(req).map_err(|_| LinalgError::Solver("out of memory for the Cholesky workspace".into()))?;
        let res = symbolic.factorize_numeric_llt::<f64>(
            &mut values,
            a.as_ref(),
            Side::Lower,
            LltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        );
        match res {
            Ok(_) => {}
            Err(LltError::NonPositivePivot { index }) => {
                return Err(LinalgError::NotPositiveDefinite(format!(
                    "L + σM has a non-positive pivot at elimination step {index} of {n}: L is not positive semi-definite or M is not positive definite"
                )))
            }
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(LinalgError::NonFinite("the Cholesky factor of L + σM is not finite".into()));
        }
        let csc = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => supernodal_to_csc(s, &values, n),
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        Ok(Factor { symbolic, values, n, csc })
    }

    pub(super) fn scratch_cols(&self, cols: usize) -> faer::dyn_stack::StackReq {
        self.symbolic.solve_in_place_scratch::<f64>(cols.max(1), Par::Seq)
    }

    /// `x ← R⁻¹ x` (in permuted coordinates).
    pub(super) fn l_solve(&self, x: MatMut<'_, f64>, stack: &mut MemStack) {
        if let Some(c) = &self.csc {
            triangular_solve::solve_lower_triangular_in_place(c.as_ref(), Conj::No, x, Par::Seq);
            return;
        }
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let l = SparseColMatRef::<'_, usize, f64>::new(s.factor(), &self.values);
                triangular_solve::solve_lower_triangular_in_place(l, Conj::No, x, Par::Seq);
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                supernodal::SupernodalLltRef::<'_, usize, f64>::new(s, &self.values).l_solve_with_conj(Conj::No, x, Par::Seq, stack);
            }
        }
    }

    /// `x ← R⁻ᵀ x` (in permuted coordinates).
    pub(super) fn lt_solve(&self, x: MatMut<'_, f64>, stack: &mut MemStack) {
        if let Some(c) = &self.csc {
            triangular_solve::solve_lower_triangular_transpose_in_place(c.as_ref(), Conj::No, x, Par::Seq);
            return;
        }
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let l = SparseColMatRef::<'_, usize, f64>::new(s.factor(), &self.values);
                triangular_solve::solve_lower_triangular_transpose_in_place(l, Conj::No, x, Par::Seq);
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                supernodal::SupernodalLltRef::<'_, usize, f64>::new(s, &self.values)
                    .l_transpose_solve_with_conj(Conj::No, x, Par::Seq, stack);
            }
        }
    }

    /// `out ← Pᵀ v` (`out[i] = v[inv[i]]`).
    pub(super) fn unpermute(&self, v: &[f64], out: &mut [f64]) {
        match self.symbolic.perm() {
            Some(p) => {
                let inv = p.arrays().1;
                for i in 0..self.n {
                    out[i] = v[inv[i]];
                }
            }
            None => out.copy_from_slice(v),
        }
    }

    /// `out ← P v` (`out[i] = v[fwd[i]]`).
    pub(super) fn permute(&self, v: &[f64], out: &mut [f64]) {
        match self.symbolic.perm() {
            Some(p) => {
                let fwd = p.arrays().0;
                for i in 0..self.n {
                    out[i] = v[fwd[i]];
                }
            }
            None => out.copy_from_slice(v),
        }
    }

    /// `x = C⁻ᵀ y = Pᵀ R⁻ᵀ y`.
    /// Column by column (groups of columns in parallel; columns are independent).
    pub(super) fn back_block(&self, y: MatRef<'_, f64>) -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        const GROUP: usize = 8;
        let mut z = y.to_owned();
        z.as_mut().par_col_chunks_mut(GROUP).for_each(|part| {
            let mut buf = MemBuffer::new(self.scratch_cols(part.ncols()));
            self.lt_solve(part, MemStack::new(&mut buf));
        });
        (0..z.ncols())
            .into_par_iter()
            .map(|c| {
                let mut x = vec![0.0; self.n];
                self.unpermute(z.col_as_slice(c), &mut x);
                x
            })
            .collect()
    }
}

/// `K = C⁻¹ M C⁻ᵀ` as a faer linear operator.
pub(super) struct ShiftInvert<'a> {
    pub(super) factor: &'a Factor,
    pub(super) mass: &'a MassRep,
    pub(super) applications: AtomicUsize,
    /// nanoseconds in the triangular solves and in the mass products
    pub(super) solve_ns: AtomicU64,
    pub(super) mass_ns: AtomicU64,
}

pub(super) fn add_ns(a: &AtomicU64, t: std::time::Instant) {
    a.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
}

impl std::fmt::Debug for ShiftInvert<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftInvert").field("n", &self.factor.n).finish_non_exhaustive()
    }
}

impl ShiftInvert<'_> {
    /// Columns per parallel group of [`ShiftInvert::apply_block`]: 4, the width of faer's
    /// simplicial kernel (one sweep of the factor per four columns) and a group size fixed by
    /// the shapes, so the supernodal kernel's rounding (which depends on the columns per call)
    /// is the same for any thread count too. On the column-compressed copy the grouping does not
    /// change the result; splitting a block of 4 into two groups of 2 on the 2 cores was slower
    /// on the 28k torus (Lanczos 1.93-2.17 s vs 1.45-1.52 s, load average 7, same command):
    /// each group sweeps the whole factor.
    pub(super) fn group(&self, _b: usize) -> usize {
        4
    }

    /// `out ← K rhs` for a block of columns; the columns are split into one contiguous group
    /// per thread (each group's triangular solves read the factor once for all its columns;
    /// columns are independent, so the result does not depend on the grouping).
    pub(super) fn apply_block(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>) {
        use rayon::prelude::*;
        let b = rhs.ncols();
        self.applications.fetch_add(b, Ordering::Relaxed);
        // fixed groups of 4 columns (see `group`)
        let mut out = out;
        out.copy_from(rhs);
        let per = self.group(b);
        out.par_col_chunks_mut(per).for_each(|mut part| {
            let cols = part.ncols();
            let mut buf = MemBuffer::new(self.factor.scratch_cols(cols));
            let stack = MemStack::new(&mut buf);
            let t = std::time::Instant::now();
            self.factor.lt_solve(part.rb_mut(), stack);
            add_ns(&self.solve_ns, t);
            let t = std::time::Instant::now();
            let n = self.factor.n;
            let mut u = vec![0.0; n];
            let mut w = vec![0.0; n];
            for c in 0..cols {
                let col = part.rb_mut().col_mut(c).try_as_col_major_mut().map(|x| x.as_slice_mut());
                let Some(col) = col else { continue };
                self.factor.unpermute(col, &mut u);
                self.mass.mul(&u, &mut w);
                self.factor.permute(&w, col);
            }
            add_ns(&self.mass_ns, t);
            let t = std::time::Instant::now();
            self.factor.l_solve(part, stack);
            add_ns(&self.solve_ns, t);
        });
    }
}

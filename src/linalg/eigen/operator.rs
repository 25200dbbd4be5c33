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
use super::interleaved::Lower4;
use super::pencil::MassRep;

pub(super) struct Factor {
    pub(super) symbolic: SymbolicCholesky<usize>,
    pub(super) values: Vec<f64>,
    pub(super) n: usize,
    /// A copy of `R` for the interleaved four-column substitution sweeps
    /// ([`Lower4`]: one 32-byte row of the block per unknown, 32-bit row indices), built once
    /// after the factorization, so a block solve touches one cache line of the right-hand
    /// sides per stored entry instead of four (faer's simplicial kernel on column-major
    /// columns) and never calls the supernodal solve, whose per-supernode dense-kernel calls
    /// dominate for the small supernodes of a surface mesh's factor. `None` when the factor
    /// does not fit 32-bit indices (faer's own solves are used then).
    pub(super) tri: Option<Lower4>,
}

/// The factor `R` (supernodal or simplicial) as column-compressed arrays with the diagonal entry
/// first in every column, copied into a [`Lower4`]; `None` when it does not fit.
fn factor_to_lower4(symbolic: &SymbolicCholesky<usize>, values: &[f64], n: usize) -> Option<Lower4> {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => {
            let llt = supernodal::SupernodalLltRef::<'_, usize, f64>::new(s, values);
            let mut col_ptr: Vec<usize> = Vec::with_capacity(n + 1);
            let mut row_idx: Vec<usize> = Vec::new();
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
                        row_idx.push(start + r);
                        val.push(m[(r, jj)]);
                    }
                    for (pr, &row) in pattern.iter().enumerate() {
                        row_idx.push(row);
                        val.push(m[(ncols + pr, jj)]);
                    }
                    col_ptr.push(row_idx.len());
                }
            }
            Lower4::new(n, &col_ptr, &row_idx, &val)
        }
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = s.factor();
            let cp = f.col_ptr();
            let ri = f.row_idx();
            Lower4::new(n, cp, ri, values.get(..cp[n])?)
        }
    }
}

impl Factor {
    pub(super) fn new(a: &SparseColMat<usize, f64>) -> Result<Factor, LinalgError> {
        let n = a.nrows();
        let symbolic = factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default())
            .map_err(|e| LinalgError::Solver(format!("symbolic Cholesky failed: {e:?}")))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let par = Par::Seq;
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default());
        let mut buf = MemBuffer::try_new(req).map_err(|_| LinalgError::Solver("out of memory for the Cholesky workspace".into()))?;
        let res = symbolic.factorize_numeric_llt::<f64>(
            &mut values,
            a.as_ref(),
            Side::Lower,
            LltRegularization::default(),
            par,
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
        let tri = factor_to_lower4(&symbolic, &values, n);
        Ok(Factor { symbolic, values, n, tri })
    }

    pub(super) fn scratch_cols(&self, cols: usize) -> faer::dyn_stack::StackReq {
        self.symbolic.solve_in_place_scratch::<f64>(cols.max(1), Par::Seq)
    }

    /// `x ← R⁻¹ x` (in permuted coordinates).
    pub(super) fn l_solve(&self, x: MatMut<'_, f64>, stack: &mut MemStack) {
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
    /// Groups of four columns in parallel (interleaved sweeps, see [`Lower4`]; columns are
    /// independent, so the grouping does not change the result).
    pub(super) fn back_block(&self, y: MatRef<'_, f64>) -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        if let Some(tri) = &self.tri {
            let starts: Vec<usize> = (0..y.ncols()).step_by(4).collect();
            let groups: Vec<Vec<Vec<f64>>> = starts
                .into_par_iter()
                .map(|c0| {
                    let part = y.get(.., c0..(c0 + 4).min(y.ncols()));
                    let mut buf = tri.load::<4>(part);
                    tri.solve_lower_transpose(&mut buf);
                    (0..part.ncols())
                        .map(|c| {
                            let mut z = vec![0.0; self.n];
                            tri.store_lane(&buf, c, &mut z);
                            let mut x = vec![0.0; self.n];
                            self.unpermute(&z, &mut x);
                            x
                        })
                        .collect()
                })
                .collect();
            return groups.into_iter().flatten().collect();
        }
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
    /// A diagonal `M` in the factor's permuted coordinates (`P M Pᵀ = diag(m[fwd[i]])`), so the
    /// operator scales the interleaved block in place; `None` for the identity or a sparse `M`.
    mass_perm: Option<Vec<f64>>,
}

pub(super) fn add_ns(a: &AtomicU64, t: std::time::Instant) {
    a.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
}

impl std::fmt::Debug for ShiftInvert<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftInvert").field("n", &self.factor.n).finish_non_exhaustive()
    }
}

impl<'a> ShiftInvert<'a> {
    pub(super) fn new(factor: &'a Factor, mass: &'a MassRep) -> ShiftInvert<'a> {
        let mass_perm = match mass {
            MassRep::Diagonal(d) => {
                let mut mp = vec![0.0; factor.n];
                factor.permute(d, &mut mp);
                // in the sweeps' relabelled order (see `Lower4`)
                Some(match &factor.tri {
                    Some(t) => t.relabel(&mp),
                    None => mp,
                })
            }
            _ => None,
        };
        ShiftInvert { factor, mass, applications: AtomicUsize::new(0), solve_ns: AtomicU64::new(0), mass_ns: AtomicU64::new(0), mass_perm }
    }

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

    /// `out ← K rhs` for at most `W` columns, interleaved (see [`Lower4`]).
    fn apply_group<const W: usize>(&self, tri: &Lower4, part: MatMut<'_, f64>, rhs: MatRef<'_, f64>) {
        let cols = part.ncols();
        let mut buf = tri.load::<W>(rhs);
        let t = std::time::Instant::now();
        tri.solve_lower_transpose(&mut buf);
        add_ns(&self.solve_ns, t);
        let t = std::time::Instant::now();
        match (&self.mass_perm, self.mass) {
            (Some(mp), _) => {
                for (r, &m) in buf.iter_mut().zip(mp) {
                    for v in r.iter_mut() {
                        *v *= m;
                    }
                }
            }
            (None, MassRep::Identity) => {}
            (None, mass) => {
                let n = self.factor.n;
                let (mut z, mut u, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                for c in 0..cols {
                    tri.store_lane(&buf, c, &mut z);
                    self.factor.unpermute(&z, &mut u);
                    mass.mul(&u, &mut w);
                    self.factor.permute(&w, &mut z);
                    tri.load_lane(&mut buf, c, &z);
                }
            }
        }
        add_ns(&self.mass_ns, t);
        let t = std::time::Instant::now();
        tri.solve_lower(&mut buf);
        add_ns(&self.solve_ns, t);
        tri.store(&buf, part);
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
        let per = self.group(b);
        if let Some(tri) = &self.factor.tri {
            out.par_col_chunks_mut(per).enumerate().for_each(|(g, part)| {
                let r = rhs.get(.., g * per..g * per + part.ncols());
                self.apply_group::<4>(tri, part, r);
            });
            return;
        }
        out.copy_from(rhs);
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

#[cfg(test)]
mod tests {
    use super::*;
    use super::super::interleaved::TOP;
    use faer::Mat;

    use crate::linalg::test_matrices::grid;

    /// The interleaved sweeps on the column-compressed copy of the factor agree with faer's own
    /// solves (simplicial on a small grid, supernodal on a larger one) to rounding; a copy built
    /// from a factor with one off-diagonal value changed does not.
    #[test]
    fn interleaved_sweeps_match_faer_solves() {
        let mut kinds = vec![];
        for g in [30, 160] {
            let a = grid(g);
            let n = a.nrows();
            let f = Factor::new(&a).unwrap();
            kinds.push(matches!(f.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_)));
            let tri = f.tri.as_ref().expect("the factor fits 32-bit indices");
            let rhs = Mat::<f64>::from_fn(n, 4, |i, c| ((i * 31 + c * 17) % 101) as f64 / 101.0 - 0.4);
            // faer's solves: R⁻¹ and R⁻ᵀ
            let mut buf = MemBuffer::new(f.scratch_cols(4));
            let mut want = rhs.clone();
            f.l_solve(want.as_mut(), MemStack::new(&mut buf));
            let mut want_t = rhs.clone();
            f.lt_solve(want_t.as_mut(), MemStack::new(&mut buf));
            let run = |tri: &Lower4, transpose: bool| -> Mat<f64> {
                let mut x = tri.load::<4>(rhs.as_ref());
                if transpose {
                    tri.solve_lower_transpose(&mut x);
                } else {
                    tri.solve_lower(&mut x);
                }
                let mut out = Mat::<f64>::zeros(n, 4);
                tri.store(&x, out.as_mut());
                out
            };
            for (transpose, reference) in [(false, &want), (true, &want_t)] {
                let x = run(tri, transpose);
                let err = (&x - reference).norm_max() / reference.norm_max();
                assert!(err < 1e-12, "grid {g}: interleaved vs faer solve: {err:e} (transpose {transpose})");
            }
            // planted defect: the copy made from a factor with one off-diagonal value changed
            // (the first stored entry below a diagonal one that is not the diagonal itself)
            let mut bad = f.values.clone();
            let at = match f.symbolic.raw() {
                SymbolicCholeskyRaw::Supernodal(s) => {
                    let sn = (0..s.n_supernodes()).find(|&k| !s.supernode(k).pattern().is_empty()).unwrap();
                    s.col_ptr_for_val()[sn] + s.supernode_end()[sn] - s.supernode_begin()[sn]
                }
                SymbolicCholeskyRaw::Simplicial(s) => {
                    let cp = s.factor().col_ptr();
                    (0..n).find(|&j| cp[j + 1] > cp[j] + 1).map(|j| cp[j] + 1).unwrap()
                }
            };
            bad[at] += 0.1;
            let tri_bad = factor_to_lower4(&f.symbolic, &bad, n).unwrap();
            let x_bad = run(&tri_bad, false);
            let err = (&x_bad - &want).norm_max() / want.norm_max();
            assert!(err > 1e-6, "grid {g}: a changed factor value went unnoticed ({err:e})");
        }
        assert!(kinds.contains(&true), "no supernodal factor was tested ({kinds:?})");
    }

    /// The elimination-tree partitioned sweeps on a real factor (a 160 × 160 grid, 25 600
    /// unknowns, supernodal): the partition splits the work (a top part and two bins within 10 %), the results equal the same sweeps with every column in one bin (serial
    /// order) to rounding and are bit-identical on 1 and 2 threads. Planted defects: skipping
    /// the bins' contributions to the top rows breaks the forward sweep; a partition with a
    /// column moved into the other bin, or a top column that a column of bin 1 writes to moved into
    /// bin 0, is refused.
    #[test]
    fn partitioned_sweeps_match_serial_and_any_thread_count() {
        let a = grid(160);
        let n = a.nrows();
        let f = Factor::new(&a).unwrap();
        let tri = f.tri.as_ref().unwrap();
        let (cp, ri, va) = lower_parts(&f);
        let (top_share, bin_share) = tri.work_split();
        eprintln!("grid 160: top share {top_share:.4}, heaviest bin {bin_share:.4}");
        assert!(top_share > 0.0 && top_share < 0.5, "top share {top_share}");
        assert!(bin_share <= 1.1 * (1.0 - top_share) / 2.0 + 1e-12, "heaviest bin {bin_share}, top {top_share}");
        let serial = Lower4::with_owner(n, &cp, &ri, &va, &vec![0; n]).unwrap();
        let rhs = Mat::<f64>::from_fn(n, 4, |i, c| ((i * 31 + c * 17) % 101) as f64 / 101.0 - 0.4);
        let run = |t: &Lower4, transpose: bool, threads: usize| -> Mat<f64> {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut x = t.load::<4>(rhs.as_ref());
                if transpose {
                    t.solve_lower_transpose(&mut x);
                } else {
                    t.solve_lower(&mut x);
                }
                let mut out = Mat::<f64>::zeros(n, 4);
                t.store(&x, out.as_mut());
                out
            })
        };
        for transpose in [false, true] {
            let want = run(&serial, transpose, 1);
            let one = run(tri, transpose, 1);
            let two = run(tri, transpose, 2);
            let err = (&one - &want).norm_max() / want.norm_max();
            assert!(err < 1e-12, "partitioned vs serial sweep: {err:e} (transpose {transpose})");
            assert!(one == two, "1 and 2 threads differ (transpose {transpose})");
        }
        // planted defect: the top rows miss the bins' contributions
        let mut bad = Lower4::new(n, &cp, &ri, &va).unwrap();
        bad.skip_combine = true;
        let err = (&run(&bad, false, 2) - &run(&serial, false, 1)).norm_max();
        assert!(err > 1e-6, "a skipped top-part combine went unnoticed ({err:e})");
        // planted defect: a column of bin 0 (with a parent in bin 0) put into bin 1, and a top
        // column put into bin 0, are refused
        let owner = tri.owner_of_factor_columns();
        let mut parent = vec![usize::MAX; n];
        for j in 0..n {
            parent[j] = ri[cp[j] + 1..cp[j + 1]].iter().copied().min().unwrap_or(usize::MAX);
        }
        let j = (0..n).find(|&j| owner[j] == 0 && parent[j] != usize::MAX && owner[parent[j]] == 0).unwrap();
        let mut wrong = owner.clone();
        wrong[j] = 1;
        assert!(Lower4::with_owner(n, &cp, &ri, &va, &wrong).is_none(), "a column in the wrong bin was accepted");
        let j1 = (0..n).find(|&j| owner[j] == 1 && parent[j] != usize::MAX && owner[parent[j]] == TOP).unwrap();
        let mut wrong = owner.clone();
        wrong[parent[j1]] = 0;
        assert!(Lower4::with_owner(n, &cp, &ri, &va, &wrong).is_none(), "a top column in a bin was accepted");
    }

    /// The factor as column-compressed arrays, diagonal first (as given to [`Lower4::new`]).
    fn lower_parts(f: &Factor) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let SymbolicCholeskyRaw::Supernodal(s) = f.symbolic.raw() else { panic!("expected a supernodal factor") };
        let llt = supernodal::SupernodalLltRef::<'_, usize, f64>::new(s, &f.values);
        let (mut cp, mut ri, mut va) = (vec![0usize], vec![], vec![]);
        for sn in 0..s.n_supernodes() {
            let node = llt.supernode(sn);
            let m = node.val();
            for jj in 0..m.ncols() {
                for r in jj..m.ncols() {
                    ri.push(node.start() + r);
                    va.push(m[(r, jj)]);
                }
                for (pr, &row) in node.pattern().iter().enumerate() {
                    ri.push(row);
                    va.push(m[(m.ncols() + pr, jj)]);
                }
                cp.push(ri.len());
            }
        }
        (cp, ri, va)
    }
}

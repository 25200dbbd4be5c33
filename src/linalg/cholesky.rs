//! Sparse direct solvers on faer 0.24: Cholesky `A = L Lᵀ` with a symbolic factorization
//! (AMD ordering, elimination tree, supernodes) computed once and reused by every numeric
//! refactorization with the same sparsity pattern — what Newton's method in Ricci flow needs,
//! since its Hessian changes values but not pattern — and a sparse LU for non-symmetric
//! systems (e.g. mean-value weights).
//!
//! Every solve reports its relative residual `‖A x − b‖ / ‖b‖` ([`Solved`]) and applies up to
//! [`SolveOptions::max_refinement_steps`] steps of iterative refinement when it exceeds
//! [`SolveOptions::refine_above`]. Inputs and outputs are checked for finiteness.
//! Factorizations run sequentially (`Par::Seq`), so results are reproducible.
use super::sparse::{compressed_parts, norm2};
use super::{LinalgError, Solved};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::linalg::cholesky::llt::factor::LltError;
use faer::sparse::linalg::LuError;
use faer::sparse::SparseColMat;
use faer::{Conj, Mat, Par, Side};

/// Options of the sparse solves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// Refine (`x += A⁻¹(b − A x)`) while the relative residual exceeds this (dimensionless);
    /// a step is kept only if it at least halves the residual. A backward-stable solve of a
    /// well-scaled system lands far below the default 1e-10, so refinement costs nothing there.
    pub refine_above: f64,
    /// At most this many refinement steps per right-hand side.
    pub max_refinement_steps: usize,
    /// Relative tolerance of the symmetry check run by [`SparseCholesky::factor`].
    pub symmetry_tol: f64,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions { refine_above: 1e-10, max_refinement_steps: 2, symmetry_tol: 1e-12 }
    }
}

/// The stored copy of the factored matrix (compressed CSC), used for residuals.
#[derive(Debug, Clone)]
struct Stored {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    val: Vec<f64>,
}

impl Stored {
    fn matvec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        for (j, &xj) in x.iter().enumerate().take(self.n) {
            if xj == 0.0 {
                continue;
            }
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                y[self.row_idx[p]] += self.val[p] * xj;
            }
        }
        y
    }

    /// `(r = b − A x, ‖r‖/‖b‖)`.
    fn residual(&self, x: &[f64], b: &[f64]) -> (Vec<f64>, f64) {
        let ax = self.matvec(x);
        let r: Vec<f64> = b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect();
        let nb = norm2(b);
        let nr = norm2(&r);
        (r, if nb > 0.0 { nr / nb } else { nr })
    }
}

fn check_rhs(n: usize, b: &[f64]) -> Result<(), LinalgError> {
    if b.len() != n {
        return Err(LinalgError::Dimension(format!("system has {n} unknowns, right-hand side has {} entries", b.len())));
    }
    if let Some(i) = b.iter().position(|v| !v.is_finite()) {
        return Err(LinalgError::NonFinite(format!("right-hand side entry {i} is {}", b[i])));
    }
    Ok(())
}

fn check_values_finite(val: &[f64], row_idx: &[usize], col_ptr: &[usize]) -> Result<(), LinalgError> {
    if let Some(p) = val.iter().position(|v| !v.is_finite()) {
        let j = col_ptr.partition_point(|&c| c <= p).saturating_sub(1);
        return Err(LinalgError::NonFinite(format!("matrix entry ({}, {j}) is {}", row_idx[p], val[p])));
    }
    Ok(())
}

/// Solve-and-refine driver shared by the Cholesky and LU wrappers: `solve_in_place` overwrites
/// a column with `A⁻¹` of it.
fn solve_refined(
    stored: &Stored,
    opts: &SolveOptions,
    b: &[f64],
    solve_in_place: &dyn Fn(&mut [f64]),
) -> Result<Solved, LinalgError> {
    let mut x = b.to_vec();
    solve_in_place(&mut x);
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(LinalgError::Singular(format!(
            "solution entry {i} is not finite: the matrix is numerically singular"
        )));
    }
    let (mut r, mut res) = stored.residual(&x, b);
    let mut steps = 0;
    while res > opts.refine_above && steps < opts.max_refinement_steps {
        solve_in_place(&mut r);
        if r.iter().any(|v| !v.is_finite()) {
            break;
        }
        let x_new: Vec<f64> = x.iter().zip(&r).map(|(a, d)| a + d).collect();
        let (r_new, res_new) = stored.residual(&x_new, b);
        steps += 1;
        if res_new < 0.5 * res {
            x = x_new;
            r = r_new;
            res = res_new;
        } else {
            break;
        }
    }
    if !res.is_finite() {
        return Err(LinalgError::NonFinite("residual overflowed".into()));
    }
    Ok(Solved { x, residual: res, refinement_steps: steps })
}

/// Sparse Cholesky factorization `P A Pᵀ = L Lᵀ` of a symmetric positive definite matrix,
/// with the symbolic analysis (AMD ordering, elimination tree, supernodal structure) done
/// once by [`SparseCholesky::analyze`] and reused by every [`SparseCholesky::factor`] call on a
/// matrix with the same sparsity pattern.
///
/// The matrix must be given in full (both triangles, as the assembly routines of this
/// library produce it); the factorization reads its lower triangle and the residuals use
/// the whole matrix.
pub struct SparseCholesky {
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    stored: Stored,
    factored: bool,
    n_factorizations: usize,
    scratch: MemBuffer,
    opts: SolveOptions,
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("n", &self.stored.n)
            .field("nnz_a", &self.stored.row_idx.len())
            .field("nnz_l", &self.l_values.len())
            .field("factored", &self.factored)
            .field("n_factorizations", &self.n_factorizations)
            .finish()
    }
}

impl SparseCholesky {
    /// Symbolic analysis of the pattern of `a` (values are ignored). Fails if `a` is not square.
    pub fn analyze(a: &SparseColMat<usize, f64>) -> Result<SparseCholesky, LinalgError> {
        SparseCholesky::analyze_with(a, SolveOptions::default())
    }

    /// [`SparseCholesky::analyze`] with explicit solve options.
    pub fn analyze_with(a: &SparseColMat<usize, f64>, opts: SolveOptions) -> Result<SparseCholesky, LinalgError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(LinalgError::Dimension(format!("matrix is {}x{}, not square", n, a.ncols())));
        }
        let (col_ptr, row_idx, val) = compressed_parts(a);
        Self::analyze_parts(n, col_ptr, row_idx, val, opts)
    }

    /// [`SparseCholesky::analyze_with`] of the pattern `(col_ptr, row_idx)` of an `n × n`
    /// matrix (compressed columns, rows strictly increasing in each column, both triangles),
    /// taken by value: no matrix, no copy of the pattern (the registration's Newton pattern of
    /// 0.8M entries). A malformed pattern is a [`LinalgError::Dimension`]. The analysis is the
    /// one `analyze_with` makes of a matrix with this pattern, bit for bit.
    pub(crate) fn analyze_pattern(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>, opts: SolveOptions) -> Result<SparseCholesky, LinalgError> {
        let bad = |d: String| Err(LinalgError::Dimension(format!("pattern of a {n}x{n} matrix: {d}")));
        if col_ptr.len() != n + 1 || col_ptr[0] != 0 || col_ptr[n] != row_idx.len() {
            return bad(format!("{} column pointers ending at {:?} for {} row indices", col_ptr.len(), col_ptr.last(), row_idx.len()));
        }
        for j in 0..n {
            if col_ptr[j] > col_ptr[j + 1] {
                return bad(format!("column {j} ends before it starts"));
            }
            let rows = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            if rows.windows(2).any(|w| w[0] >= w[1]) || rows.last().is_some_and(|&r| r >= n) {
                return bad(format!("rows of column {j} are not strictly increasing below {n}"));
            }
        }
        let val = vec![0.0; row_idx.len()];
        Self::analyze_parts(n, col_ptr, row_idx, val, opts)
    }

    /// The symbolic analysis of the checked compressed pattern `(col_ptr, row_idx)` (values
    /// `val` stored for [`SparseCholesky::factor`]'s comparisons), its factor storage and
    /// numeric workspace written once.
    fn analyze_parts(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>, val: Vec<f64>, opts: SolveOptions) -> Result<SparseCholesky, LinalgError> {
        let sym = faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(sym, Side::Lower, SymmetricOrdering::Amd, Default::default())
            .map_err(|e| LinalgError::Solver(format!("symbolic Cholesky failed: {e:?}")))?;
        // the factor's storage and the numeric workspace, written once here: an analysis done
        // ahead of its first factorization (the registration's tied Newton pattern, beside the
        // flows) takes their first-touch page faults with it (conte69's diffusion factor:
        // 51 MB, about a quarter of its first factorization's time). `vec![0.0; n]` takes
        // zeroed pages from the allocator untouched (the faults would come back in the first
        // factorization), so [`touch_pages`] writes into each page, in parallel chunks: the
        // faults, not the writing, are the cost.
        let mut l_values = vec![0.0; symbolic.len_val()];
        touch_pages(&mut l_values);
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let mut scratch = MemBuffer::try_new(req).map_err(|_| LinalgError::Solver("out of memory for Cholesky workspace".into()))?;
        scratch.iter_mut().for_each(|b| *b = std::mem::MaybeUninit::new(0));
        Ok(SparseCholesky {
            symbolic,
            l_values,
            stored: Stored { n, col_ptr, row_idx, val },
            factored: false,
            n_factorizations: 0,
            scratch,
            opts,
        })
    }

    /// Analyze and factor in one call.
    pub fn new(a: &SparseColMat<usize, f64>) -> Result<SparseCholesky, LinalgError> {
        let mut c = SparseCholesky::analyze(a)?;
        c.factor(a)?;
        Ok(c)
    }

    /// Numeric factorization of `a`, which must have exactly the sparsity pattern given to
    /// [`SparseCholesky::analyze`] (else [`LinalgError::PatternMismatch`]), finite values,
    /// be symmetric (within [`SolveOptions::symmetry_tol`]) and positive definite (else
    /// [`LinalgError::NotPositiveDefinite`], naming the row where a pivot failed). The
    /// symbolic analysis is reused.
    pub fn factor(&mut self, a: &SparseColMat<usize, f64>) -> Result<(), LinalgError> {
        self.factored = false;
        let n = self.stored.n;
        if a.nrows() != n || a.ncols() != n {
            return Err(LinalgError::PatternMismatch(format!(
                "analyzed a {n}x{n} matrix, got {}x{}",
                a.nrows(),
                a.ncols()
            )));
        }
        let (col_ptr, row_idx, val) = compressed_parts(a);
        if col_ptr != self.stored.col_ptr || row_idx != self.stored.row_idx {
            let j = (0..n)
                .find(|&j| {
                    let (s, t) = (col_ptr[j], col_ptr[j + 1]);
                    let (s0, t0) = (self.stored.col_ptr[j], self.stored.col_ptr[j + 1]);
                    row_idx.get(s..t) != self.stored.row_idx.get(s0..t0)
                })
                .unwrap_or(0);
            return Err(LinalgError::PatternMismatch(format!(
                "column {j} has a different sparsity pattern than the analyzed matrix"
            )));
        }
        check_values_finite(&val, &row_idx, &col_ptr)?;
        super::sparse::check_symmetric(a, self.opts.symmetry_tol)?;
        self.stored.val = val;
        self.factor_stored()
    }

    /// Whether the analyzed pattern is exactly `(col_ptr, row_idx)` (compressed CSC, sorted
    /// rows): the precondition of [`SparseCholesky::factor_values`].
    pub fn has_pattern(&self, col_ptr: &[usize], row_idx: &[usize]) -> bool {
        self.stored.col_ptr == col_ptr && self.stored.row_idx == row_idx
    }

    /// [`SparseCholesky::factor`] of the matrix with the analyzed pattern (see
    /// [`SparseCholesky::has_pattern`]) and the values `val` in its storage order, for a caller
    /// whose matrix is **symmetric by construction** (each off-diagonal value written at both
    /// of its positions from one number, e.g. a block and its transpose): the symmetry check
    /// of [`SparseCholesky::factor`] and its copies of the pattern (to compare it) are
    /// skipped; finiteness is still checked. The factor is the one [`SparseCholesky::factor`]
    /// computes from the same matrix, bit for bit (the same faer call on the same values,
    /// `Par::Seq`).
    pub fn factor_values(&mut self, val: Vec<f64>) -> Result<(), LinalgError> {
        self.factored = false;
        if val.len() != self.stored.row_idx.len() {
            return Err(LinalgError::PatternMismatch(format!(
                "{} values for an analyzed pattern of {} entries",
                val.len(),
                self.stored.row_idx.len()
            )));
        }
        check_values_finite(&val, &self.stored.row_idx, &self.stored.col_ptr)?;
        self.stored.val = val;
        self.factor_stored()
    }

    /// The numeric factorization of `self.stored` (pattern, finiteness and symmetry checked by
    /// the caller).
    fn factor_stored(&mut self) -> Result<(), LinalgError> {
        let n = self.stored.n;
        let par = Par::Seq;
        let buf = &mut self.scratch;
        let sym = faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &self.stored.col_ptr, None, &self.stored.row_idx);
        let a = faer::sparse::SparseColMatRef::new(sym, &self.stored.val);
        let res = self.symbolic.factorize_numeric_llt::<f64>(
            &mut self.l_values,
            a,
            Side::Lower,
            LltRegularization::default(),
            par,
            MemStack::new(buf),
            Default::default(),
        );
        match res {
            Ok(_) => {}
            Err(LltError::NonPositivePivot { index }) => {
                let orig = match self.symbolic.perm() {
                    Some(p) => p.arrays().0.get(index).copied().unwrap_or(index),
                    None => index,
                };
                return Err(LinalgError::NotPositiveDefinite(format!(
                    "non-positive pivot at row/column {orig} (elimination step {index} of {n})"
                )));
            }
        }
        if let Some(p) = self.l_values.iter().position(|v| !v.is_finite()) {
            return Err(LinalgError::NotPositiveDefinite(format!("factor entry {p} is not finite")));
        }
        self.factored = true;
        self.n_factorizations += 1;
        Ok(())
    }

    /// Dimension of the system.
    pub fn n(&self) -> usize {
        self.stored.n
    }

    /// Number of nonzeros stored in the factor `L` (fill-in included).
    pub fn nnz_factor(&self) -> usize {
        self.l_values.len()
    }

    /// How many numeric factorizations this symbolic analysis has served.
    pub fn n_factorizations(&self) -> usize {
        self.n_factorizations
    }

    /// True after a successful [`SparseCholesky::factor`].
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    fn solve_cols_in_place(&self, x: &mut [f64], k: usize) {
        let n = self.stored.n;
        let par = Par::Seq;
        let mut m = Mat::<f64>::zeros(n, k);
        for c in 0..k {
            for i in 0..n {
                m[(i, c)] = x[c * n + i];
            }
        }
        let req = self.symbolic.solve_in_place_scratch::<f64>(k, par);
        let mut buf = MemBuffer::new(req);
        LltRef::<'_, usize, f64>::new(&self.symbolic, &self.l_values).solve_in_place_with_conj(
            Conj::No,
            m.as_mut(),
            par,
            MemStack::new(&mut buf),
        );
        for c in 0..k {
            for i in 0..n {
                x[c * n + i] = m[(i, c)];
            }
        }
    }

    fn ensure_factored(&self) -> Result<(), LinalgError> {
        if !self.factored {
            return Err(LinalgError::Solver("solve called before a successful factor()".into()));
        }
        Ok(())
    }

    /// Solve `A x = b` with the current factorization; reports the relative residual.
    pub fn solve(&self, b: &[f64]) -> Result<Solved, LinalgError> {
        self.ensure_factored()?;
        check_rhs(self.stored.n, b)?;
        solve_refined(&self.stored, &self.opts, b, &|x: &mut [f64]| self.solve_cols_in_place(x, 1))
    }

    /// Solve `A X = B` in place for `k` right-hand sides stored column by column in `x`
    /// (`x[c·n + i]`), all at once through faer's (supernodal or simplicial) triangular solves,
    /// **without** iterative refinement or a residual: for callers that check their result
    /// another way (e.g. the exit distributions of `walks::jump`, whose sums are checked
    /// against 1) and need many right-hand sides fast.
    pub fn solve_block_in_place(&self, x: &mut [f64], k: usize) -> Result<(), LinalgError> {
        self.ensure_factored()?;
        let n = self.stored.n;
        if x.len() != n * k {
            return Err(LinalgError::Solver(format!("block of {} values for {k} right-hand sides of size {n}", x.len())));
        }
        if k > 0 {
            self.solve_cols_in_place(x, k);
        }
        Ok(())
    }

    /// Solve `A x_k = b_k` for several right-hand sides with one factorization (the first
    /// solve runs on all columns at once).
    pub fn solve_many(&self, bs: &[Vec<f64>]) -> Result<Vec<Solved>, LinalgError> {
        self.ensure_factored()?;
        let n = self.stored.n;
        for b in bs {
            check_rhs(n, b)?;
        }
        let k = bs.len();
        let mut all: Vec<f64> = bs.iter().flat_map(|b| b.iter().copied()).collect();
        if k > 0 {
            self.solve_cols_in_place(&mut all, k);
        }
        let mut out = Vec::with_capacity(k);
        for (c, b) in bs.iter().enumerate() {
            let x0 = all[c * n..(c + 1) * n].to_vec();
            // the first solve is done: feed it to the refinement driver
            let first = std::cell::Cell::new(Some(x0));
            let s = solve_refined(&self.stored, &self.opts, b, &|x: &mut [f64]| match first.take() {
                Some(x0) => x.copy_from_slice(&x0),
                None => self.solve_cols_in_place(x, 1),
            })?;
            out.push(s);
        }
        Ok(out)
    }
}

/// Writes a zero into every 4 KiB page of `v` (an opaque zero, `black_box`, so the writes stay
/// though the values are zero already), in parallel chunks of 256 KiB, so its first-touch page
/// faults are taken here rather than by the first factorization.
fn touch_pages(v: &mut [f64]) {
    use rayon::prelude::*;
    const PAGE: usize = 4096 / std::mem::size_of::<f64>();
    v.par_chunks_mut(64 * PAGE).for_each(|c| {
        for i in (0..c.len()).step_by(PAGE) {
            c[i] = std::hint::black_box(0.0);
        }
    });
}

/// Sparse LU factorization (faer's supernodal LU with COLAMD ordering and partial pivoting)
/// for non-symmetric systems, e.g. Tutte or mean-value weight Laplacians. The symbolic
/// analysis is reused by [`SparseLu::refactor`]. Sequential (`Par::Seq`), reproducible.
pub struct SparseLu {
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    stored: Stored,
    opts: SolveOptions,
    factored: bool,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu")
            .field("n", &self.stored.n)
            .field("nnz_a", &self.stored.row_idx.len())
            .field("factored", &self.factored)
            .finish()
    }
}

fn map_lu_err(e: LuError) -> LinalgError {
    match e {
        LuError::SymbolicSingular { index } => {
            LinalgError::Singular(format!("structurally singular: no pivot at elimination step {index}"))
        }
        LuError::Generic(g) => LinalgError::Solver(format!("sparse LU failed: {g:?}")),
    }
}

impl SparseLu {
    /// Analyze and factor a square matrix with finite entries.
    pub fn new(a: &SparseColMat<usize, f64>) -> Result<SparseLu, LinalgError> {
        SparseLu::new_with(a, SolveOptions::default())
    }

    /// [`SparseLu::new`] with explicit solve options.
    pub fn new_with(a: &SparseColMat<usize, f64>, opts: SolveOptions) -> Result<SparseLu, LinalgError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(LinalgError::Dimension(format!("matrix is {}x{}, not square", n, a.ncols())));
        }
        let (col_ptr, row_idx, val) = compressed_parts(a);
        let symbolic = factorize_symbolic_lu(a.symbolic(), Default::default())
            .map_err(|e| LinalgError::Solver(format!("symbolic LU failed: {e:?}")))?;
        let mut lu = SparseLu {
            symbolic,
            numeric: NumericLu::new(),
            stored: Stored { n, col_ptr, row_idx, val },
            opts,
            factored: false,
        };
        lu.factor_values(a)?;
        Ok(lu)
    }

    fn factor_values(&mut self, a: &SparseColMat<usize, f64>) -> Result<(), LinalgError> {
        self.factored = false;
        let (col_ptr, row_idx, val) = compressed_parts(a);
        check_values_finite(&val, &row_idx, &col_ptr)?;
        let par = Par::Seq;
        let req = self.symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default());
        let mut buf =
            MemBuffer::try_new(req).map_err(|_| LinalgError::Solver("out of memory for LU workspace".into()))?;
        self.symbolic
            .factorize_numeric_lu::<f64>(&mut self.numeric, a.as_ref(), par, MemStack::new(&mut buf), Default::default())
            .map_err(map_lu_err)?;
        self.stored.val = val;
        self.factored = true;
        Ok(())
    }

    /// Numeric refactorization of a matrix with the same sparsity pattern (symbolic analysis
    /// reused).
    pub fn refactor(&mut self, a: &SparseColMat<usize, f64>) -> Result<(), LinalgError> {
        let (col_ptr, row_idx, _) = compressed_parts(a);
        if a.nrows() != self.stored.n || col_ptr != self.stored.col_ptr || row_idx != self.stored.row_idx {
            self.factored = false;
            return Err(LinalgError::PatternMismatch("matrix pattern differs from the analyzed one".into()));
        }
        self.factor_values(a)
    }

    /// Dimension of the system.
    pub fn n(&self) -> usize {
        self.stored.n
    }

    fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.stored.n;
        let par = Par::Seq;
        let mut m = Mat::<f64>::from_fn(n, 1, |i, _| x[i]);
        let req = self.symbolic.solve_in_place_scratch::<f64>(1, par);
        let mut buf = MemBuffer::new(req);
        LuRef::<'_, usize, f64>::new_unchecked(&self.symbolic, &self.numeric).solve_in_place_with_conj(
            Conj::No,
            m.as_mut(),
            par,
            MemStack::new(&mut buf),
        );
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = m[(i, 0)];
        }
    }

    /// Solve `A x = b`; reports the relative residual. A numerically singular matrix gives
    /// [`LinalgError::Singular`] (non-finite solution), never NaN.
    pub fn solve(&self, b: &[f64]) -> Result<Solved, LinalgError> {
        if !self.factored {
            return Err(LinalgError::Solver("solve called without a successful factorization".into()));
        }
        check_rhs(self.stored.n, b)?;
        solve_refined(&self.stored, &self.opts, b, &|x: &mut [f64]| self.solve_in_place(x))
    }

    /// Solve for several right-hand sides with one factorization.
    pub fn solve_many(&self, bs: &[Vec<f64>]) -> Result<Vec<Solved>, LinalgError> {
        bs.iter().map(|b| self.solve(b)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_matrices::grid;

    /// `analyze_pattern` on the pattern's arrays is the analysis `analyze` makes of the
    /// matrix: the same factor size and, factored by value, the solution's bits. Planted:
    /// malformed patterns (a missing column pointer, a pointer past the rows, a decreasing
    /// pointer, unsorted or repeated rows, a row beyond `n`) are typed errors, not panics.
    #[test]
    fn pattern_analysis_is_the_matrix_analysis() {
        let a = grid(30);
        let n = a.nrows();
        let (cp, ri, val) = compressed_parts(&a);
        let mut by_matrix = SparseCholesky::analyze(&a).unwrap();
        let mut by_pattern = SparseCholesky::analyze_pattern(n, cp.clone(), ri.clone(), SolveOptions::default()).unwrap();
        assert_eq!(by_matrix.nnz_factor(), by_pattern.nnz_factor());
        assert!(by_pattern.has_pattern(&cp, &ri));
        by_matrix.factor(&a).unwrap();
        by_pattern.factor_values(val).unwrap();
        let b: Vec<f64> = (0..n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        let (x, y) = (by_matrix.solve(&b).unwrap(), by_pattern.solve(&b).unwrap());
        assert!(y.residual < 1e-12, "residual {}", y.residual);
        assert_eq!(bits(&x.x), bits(&y.x));
        let bad = |cp: Vec<usize>, ri: Vec<usize>| matches!(SparseCholesky::analyze_pattern(n, cp, ri, SolveOptions::default()), Err(LinalgError::Dimension(_)));
        assert!(bad(cp[..n].to_vec(), ri.clone()), "a missing column pointer");
        let mut past = cp.clone();
        past[n] += 1;
        assert!(bad(past, ri.clone()), "a pointer past the rows");
        let mut dec = cp.clone();
        dec[1] = dec[2] + 1;
        assert!(bad(dec, ri.clone()), "a decreasing pointer");
        let mut unsorted = ri.clone();
        unsorted.swap(cp[3], cp[3] + 1);
        assert!(bad(cp.clone(), unsorted), "unsorted rows");
        let mut repeated = ri.clone();
        repeated[cp[3] + 1] = repeated[cp[3]];
        assert!(bad(cp.clone(), repeated), "a repeated row");
        let mut beyond = ri.clone();
        beyond[cp[n] - 1] = n;
        assert!(bad(cp.clone(), beyond), "a row beyond n");
    }
}

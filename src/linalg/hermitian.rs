//! Sparse Cholesky factorization of a complex Hermitian positive definite matrix
//! (`P A Pᵀ = L Lᴴ`, faer's supernodal LLᴴ in `c64`, AMD ordering), analysed once and
//! refactored by value: the preconditioner of the registration diffusion's Newton systems,
//! whose 2×2 real blocks are complex-linear up to the target's curvature terms (a complex
//! `n × n` factor has a quarter of the entries and half the arithmetic of the real `2n × 2n`
//! one on the same vertex graph).
use super::LinalgError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering};
use faer::{c64, Conj, MatMut, Par, Side};

/// Sparse Cholesky factorization of a Hermitian positive definite `c64` matrix with a fixed
/// pattern (compressed columns, rows sorted, both triangles stored; the factorization reads
/// the lower one).
pub struct HermitianCholesky {
    symbolic: SymbolicCholesky<usize>,
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    l_values: Vec<c64>,
    scratch: Option<MemBuffer>,
    factored: bool,
    n_factorizations: usize,
}

impl std::fmt::Debug for HermitianCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HermitianCholesky")
            .field("n", &self.n)
            .field("nnz_a", &self.row_idx.len())
            .field("nnz_l", &self.l_values.len())
            .field("factored", &self.factored)
            .finish()
    }
}

impl HermitianCholesky {
    /// Symbolic analysis of the `n × n` pattern `(col_ptr, row_idx)` (compressed columns,
    /// sorted rows, both triangles). Fails on an inconsistent pattern.
    pub fn analyze(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Result<HermitianCholesky, LinalgError> {
        let sym = faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(sym, Side::Lower, SymmetricOrdering::Amd, Default::default())
            .map_err(|e| LinalgError::Solver(format!("symbolic Hermitian Cholesky failed: {e:?}")))?;
        let l_values = vec![c64::new(0.0, 0.0); symbolic.len_val()];
        Ok(HermitianCholesky { symbolic, n, col_ptr, row_idx, l_values, scratch: None, factored: false, n_factorizations: 0 })
    }

    /// Dimension of the system.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of (complex) nonzeros stored in the factor.
    pub fn nnz_factor(&self) -> usize {
        self.l_values.len()
    }

    /// The analysed pattern's column pointers and row indices.
    pub fn pattern(&self) -> (&[usize], &[usize]) {
        (&self.col_ptr, &self.row_idx)
    }

    /// True after a successful [`HermitianCholesky::factor_values`].
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// How many numeric factorizations this analysis has served.
    pub fn n_factorizations(&self) -> usize {
        self.n_factorizations
    }

    /// Numeric factorization of the matrix with the analysed pattern and the values `val`
    /// in its storage order (Hermitian by construction: the caller writes each off-diagonal
    /// pair from one number and its conjugate). Non-finite values and a non-positive pivot
    /// are errors ([`LinalgError::NonFinite`], [`LinalgError::NotPositiveDefinite`] naming
    /// the row).
    pub fn factor_values(&mut self, val: &[c64]) -> Result<(), LinalgError> {
        self.factored = false;
        let n = self.n;
        if val.len() != self.row_idx.len() {
            return Err(LinalgError::PatternMismatch(format!("{} values for an analysed pattern of {} entries", val.len(), self.row_idx.len())));
        }
        if let Some(p) = val.iter().position(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(LinalgError::NonFinite(format!("matrix value {p} is not finite")));
        }
        let par = Par::Seq;
        if self.scratch.is_none() {
            let req = self.symbolic.factorize_numeric_llt_scratch::<c64>(par, Default::default());
            self.scratch = Some(MemBuffer::try_new(req).map_err(|_| LinalgError::Solver("out of memory for Cholesky workspace".into()))?);
        }
        let Some(buf) = self.scratch.as_mut() else {
            return Err(LinalgError::Solver("no Cholesky workspace".into()));
        };
        let sym = faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let a = faer::sparse::SparseColMatRef::new(sym, val);
        match self.symbolic.factorize_numeric_llt::<c64>(&mut self.l_values, a, Side::Lower, LltRegularization::default(), par, MemStack::new(buf), Default::default()) {
            Ok(_) => {}
            Err(LltError::NonPositivePivot { index }) => {
                let orig = match self.symbolic.perm() {
                    Some(p) => p.arrays().0.get(index).copied().unwrap_or(index),
                    None => index,
                };
                return Err(LinalgError::NotPositiveDefinite(format!("non-positive pivot at row/column {orig} (elimination step {index} of {n})")));
            }
        }
        if let Some(p) = self.l_values.iter().position(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(LinalgError::NotPositiveDefinite(format!("factor entry {p} is not finite")));
        }
        self.factored = true;
        self.n_factorizations += 1;
        Ok(())
    }

    /// `x ← A⁻¹ x` with the current factorization (no refinement: the caller iterates).
    pub fn solve_in_place(&self, x: &mut [c64]) -> Result<(), LinalgError> {
        if !self.factored {
            return Err(LinalgError::Solver("solve called before a successful factor_values()".into()));
        }
        if x.len() != self.n {
            return Err(LinalgError::Dimension(format!("right-hand side of {} values for a system of {}", x.len(), self.n)));
        }
        let par = Par::Seq;
        let req = self.symbolic.solve_in_place_scratch::<c64>(1, par);
        let mut buf = MemBuffer::new(req);
        let m = MatMut::from_column_major_slice_mut(x, self.n, 1);
        LltRef::<'_, usize, c64>::new(&self.symbolic, &self.l_values).solve_in_place_with_conj(Conj::No, m, par, MemStack::new(&mut buf));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random Hermitian positive definite matrix on a ring graph, solved against the dense
    /// product: the solve is the inverse of the matrix the values describe (conjugates at the
    /// transposed positions).
    #[test]
    fn hermitian_solve_inverts_the_matrix() {
        let n = 40;
        let mut seed = 7u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // dense A: ring couplings (i, i±1, i±3), diagonal dominant
        let mut a = vec![vec![c64::new(0.0, 0.0); n]; n];
        for i in 0..n {
            for d in [1, 3] {
                let j = (i + d) % n;
                let z = c64::new(rnd(), rnd());
                a[i][j] = z;
                a[j][i] = z.conj();
            }
        }
        for (i, row) in a.iter_mut().enumerate() {
            let s: f64 = row.iter().map(|z| z.norm()).sum();
            row[i] = c64::new(s + 0.5, 0.0);
        }
        let (mut col_ptr, mut row_idx, mut val) = (vec![0], vec![], vec![]);
        for j in 0..n {
            for (i, row) in a.iter().enumerate() {
                if row[j] != c64::new(0.0, 0.0) {
                    row_idx.push(i);
                    val.push(row[j]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let mut c = HermitianCholesky::analyze(n, col_ptr, row_idx).unwrap();
        c.factor_values(&val).unwrap();
        let b: Vec<c64> = (0..n).map(|_| c64::new(rnd(), rnd())).collect();
        let mut x = b.clone();
        c.solve_in_place(&mut x).unwrap();
        let worst = (0..n)
            .map(|i| {
                let ax: c64 = (0..n).map(|j| a[i][j] * x[j]).fold(c64::new(0.0, 0.0), |s, t| s + t);
                (ax - b[i]).norm()
            })
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-12, "residual {worst}");
        // an indefinite diagonal is refused, naming a row
        let mut bad = val.clone();
        for v in bad.iter_mut() {
            if v.im == 0.0 && v.re > 1.0 {
                *v = c64::new(-v.re, 0.0);
            }
        }
        assert!(matches!(c.factor_values(&bad), Err(LinalgError::NotPositiveDefinite(_))));
    }
}

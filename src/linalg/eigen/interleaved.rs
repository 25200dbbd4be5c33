//! Triangular solves `R x = b` and `Rᵀ x = b` with a sparse lower triangular Cholesky factor
//! `R` (computed by faer, copied here once) for four right-hand sides stored **interleaved**
//! (`x[i] = [x₀ᵢ, x₁ᵢ, x₂ᵢ, x₃ᵢ]`, one 32-byte row per unknown).
//!
//! This is no factorization, only the two substitution sweeps over a finished factor. faer's
//! simplicial multi-column kernel (`sparse::linalg::triangular_solve`) runs the same column
//! sweeps on four column-major right-hand sides, so each stored entry of `R` touches four
//! separate cache lines of `x`; here it touches one (a single vector load/store of four
//! lanes), and the factor's row indices are 32-bit. The arithmetic is faer's, operation for
//! operation (multiplication by the reciprocal pivot, the transposed sweep accumulating a
//! column's entries in reverse storage order before subtracting), so the results are the
//! same bits as faer's kernel on the same factor.

/// Four interleaved right-hand sides per unknown.
#[cfg(test)]
type Row4 = [f64; 4];

/// The strictly lower part of `R` by columns (32-bit row indices) and the reciprocals of its
/// diagonal.
#[derive(Debug)]
pub(super) struct Lower4 {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<u32>,
    val: Vec<f64>,
    inv_diag: Vec<f64>,
}

impl Lower4 {
    /// From a column-compressed lower triangular `R` whose columns store the diagonal entry
    /// first (faer's convention); `None` when `n` does not fit 32-bit indices, a column lacks
    /// its leading diagonal entry, or an index is out of range.
    pub(super) fn new(n: usize, col_ptr: &[usize], row_idx: &[usize], val: &[f64]) -> Option<Lower4> {
        if u32::try_from(n).is_err() || col_ptr.len() != n + 1 {
            return None;
        }
        let off = col_ptr[n].checked_sub(n)?;
        let mut cp = Vec::with_capacity(n + 1);
        let mut ri = Vec::with_capacity(off);
        let mut va = Vec::with_capacity(off);
        let mut inv_diag = Vec::with_capacity(n);
        cp.push(0);
        for j in 0..n {
            let (s, e) = (col_ptr[j], col_ptr[j + 1]);
            if s >= e || e > row_idx.len() || row_idx[s] != j {
                return None;
            }
            inv_diag.push(val[s].recip());
            for p in s + 1..e {
                let i = row_idx[p];
                if i <= j || i >= n {
                    return None;
                }
                ri.push(i as u32);
                va.push(val[p]);
            }
            cp.push(ri.len());
        }
        Some(Lower4 { n, col_ptr: cp, row_idx: ri, val: va, inv_diag })
    }

    /// `x ← R⁻¹ x` (forward substitution by columns), `W` interleaved right-hand sides.
    pub(super) fn solve_lower<const W: usize>(&self, x: &mut [[f64; W]]) {
        debug_assert_eq!(x.len(), self.n);
        for j in 0..self.n {
            let d = self.inv_diag[j];
            let mut xj = x[j];
            for v in xj.iter_mut() {
                *v *= d;
            }
            x[j] = xj;
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            for (&i, &l) in self.row_idx[s..e].iter().zip(&self.val[s..e]) {
                let xi = &mut x[i as usize];
                for c in 0..W {
                    xi[c] -= l * xj[c];
                }
            }
        }
    }

    /// `x ← R⁻ᵀ x` (backward substitution, each column's entries accumulated in reverse
    /// storage order as faer does).
    pub(super) fn solve_lower_transpose<const W: usize>(&self, x: &mut [[f64; W]]) {
        debug_assert_eq!(x.len(), self.n);
        for j in (0..self.n).rev() {
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            let mut acc = [0.0f64; W];
            for (&i, &l) in self.row_idx[s..e].iter().zip(&self.val[s..e]).rev() {
                let xi = x[i as usize];
                for c in 0..W {
                    acc[c] += l * xi[c];
                }
            }
            let d = self.inv_diag[j];
            let mut xj = x[j];
            for c in 0..W {
                xj[c] = (xj[c] - acc[c]) * d;
            }
            x[j] = xj;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small lower triangular matrix (diagonal first per column) solved both ways equals the
    /// dense substitution; a planted wrong entry breaks the agreement.
    #[test]
    fn interleaved_solves_match_dense_substitution() {
        let n = 7;
        // dense lower triangular r
        let mut r = vec![vec![0.0f64; n]; n];
        for j in 0..n {
            r[j][j] = 2.0 + j as f64 * 0.3;
            for i in j + 1..n {
                if (i * 3 + j) % 4 != 0 {
                    r[i][j] = 0.1 * (i as f64 - 2.5 * j as f64).sin();
                }
            }
        }
        let build = |r: &Vec<Vec<f64>>| {
            let mut cp = vec![0usize];
            let mut ri = vec![];
            let mut va = vec![];
            for j in 0..n {
                ri.push(j);
                va.push(r[j][j]);
                for i in (j + 1..n).rev() {
                    if r[i][j] != 0.0 {
                        ri.push(i);
                        va.push(r[i][j]);
                    }
                }
                cp.push(ri.len());
            }
            Lower4::new(n, &cp, &ri, &va).unwrap()
        };
        let l4 = build(&r);
        let b: Vec<Row4> = (0..n).map(|i| [1.0 + i as f64, (i as f64).cos(), -0.5, 0.25 * i as f64]).collect();
        // forward: r x = b
        let mut x = b.clone();
        l4.solve_lower(&mut x);
        for c in 0..4 {
            for i in 0..n {
                let ri: f64 = (0..n).map(|k| r[i][k] * x[k][c]).sum();
                assert!((ri - b[i][c]).abs() < 1e-13, "forward row {i} col {c}: {ri} vs {}", b[i][c]);
            }
        }
        // transpose: rᵀ x = b
        let mut y = b.clone();
        l4.solve_lower_transpose(&mut y);
        for c in 0..4 {
            for i in 0..n {
                let ri: f64 = (0..n).map(|k| r[k][i] * y[k][c]).sum();
                assert!((ri - b[i][c]).abs() < 1e-13, "transpose row {i} col {c}: {ri} vs {}", b[i][c]);
            }
        }
        // planted defect: one factor entry perturbed; the solution no longer satisfies r x = b
        let mut bad = r.clone();
        bad[5][1] += 0.05;
        let mut z = b.clone();
        build(&bad).solve_lower(&mut z);
        let worst = (0..n)
            .map(|i| ((0..n).map(|k| r[i][k] * z[k][0]).sum::<f64>() - b[i][0]).abs())
            .fold(0.0f64, f64::max);
        assert!(worst > 1e-6, "a perturbed factor went unnoticed ({worst:e})");
        // a column without its leading diagonal entry is refused
        assert!(Lower4::new(2, &[0, 1, 2], &[1, 1], &[1.0, 1.0]).is_none());
    }
}

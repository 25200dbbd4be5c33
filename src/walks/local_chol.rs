//! A small sparse Cholesky factorization for the jump sampler's local Dirichlet problems
//! (regions of a few thousand nodes, ~100–300 right-hand sides each).
//!
//! AMD ordering (faer's `amd::order`), an up-looking simplicial factorization `P A Pᵀ = L Lᵀ`
//! (CSparse's `cs_chol`: the pattern of row `k` of `L` is the reach of column `k` of `A` in the
//! elimination tree), and triangular solves on a *block* of right-hand sides stored node-major
//! (`x[i * k + c]`, the `k` right-hand sides of one unknown contiguous), so that every entry of
//! `L` costs one contiguous `k`-wide multiply-add, which vectorizes. The general
//! [`crate::linalg::SparseCholesky`] solves one column at a time with a residual per column;
//! on the 10k-node disk's 67 regions this one is several times faster for the same factor.
//! Accuracy: a direct solve of a symmetric diagonally dominant M-matrix (the region's
//! `L_RR = D − W`); the caller checks every local exit distribution's sum against 1.
use super::WalksError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

/// `P A Pᵀ = L Lᵀ` of a symmetric positive definite matrix given by its full symmetric pattern.
pub(crate) struct LocalCholesky {
    n: usize,
    /// `perm[new] = old`.
    perm: Vec<usize>,
    /// `inv[old] = new`.
    inv: Vec<usize>,
    /// CSC of `L`: column `j` is `lp[j]..lp[j + 1]`, diagonal first, then rows increasing.
    lp: Vec<usize>,
    li: Vec<u32>,
    lx: Vec<f64>,
}

impl LocalCholesky {
    /// Factor the `n × n` matrix with diagonal `diag` and off-diagonal entries given per row
    /// `i` as `(j, a_ij)` (symmetric: `(j, a)` in row `i` iff `(i, a)` in row `j`).
    pub(crate) fn new(diag: &[f64], offdiag: &[Vec<(u32, f64)>]) -> Result<LocalCholesky, WalksError> {
        let n = diag.len();
        // full pattern (with diagonal), sorted columns, for AMD
        let mut cp = Vec::with_capacity(n + 1);
        let mut ri: Vec<usize> = Vec::new();
        cp.push(0usize);
        for (i, row) in offdiag.iter().enumerate() {
            let mut col: Vec<usize> = row.iter().map(|&(j, _)| j as usize).collect();
            col.push(i);
            col.sort_unstable();
            col.dedup();
            ri.extend(col);
            cp.push(ri.len());
        }
        let (mut perm, mut inv) = (vec![0usize; n], vec![0usize; n]);
        let solver = |why: String| WalksError::Degenerate(format!("local factorization of a jump region: {why}"));
        {
            let pat = SymbolicSparseColMatRef::new_checked(n, n, &cp, None, &ri);
            let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(n, ri.len())).map_err(|_| solver("out of memory for the AMD workspace".into()))?;
            amd::order(&mut perm, &mut inv, pat, amd::Control::default(), MemStack::new(&mut mem)).map_err(|e| solver(format!("AMD ordering failed: {e:?}")))?;
        }
        // upper part of C = P A Pᵀ by columns: column k holds rows i ≤ k (i, c_ik)
        let mut cu: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for old in 0..n {
            let k = inv[old];
            cu[k].push((k, diag[old]));
            for &(j, a) in &offdiag[old] {
                let i = inv[j as usize];
                if i < k {
                    cu[k].push((i, a));
                }
            }
        }
        // elimination tree of C
        let mut parent = vec![usize::MAX; n];
        let mut ancestor = vec![usize::MAX; n];
        for k in 0..n {
            for &(i0, _) in &cu[k] {
                let mut i = i0;
                while i != usize::MAX && i < k {
                    let next = ancestor[i];
                    ancestor[i] = k;
                    if next == usize::MAX {
                        parent[i] = k;
                    }
                    i = next;
                }
            }
        }
        // symbolic pass: column counts of L from the row patterns (ereach)
        let mut mark = vec![usize::MAX; n];
        let mut stack: Vec<usize> = Vec::with_capacity(n);
        let mut pattern: Vec<usize> = Vec::with_capacity(n);
        let ereach = |k: usize, cu: &[(usize, f64)], mark: &mut [usize], stack: &mut Vec<usize>, pattern: &mut Vec<usize>| {
            // rows i < k with l_ki ≠ 0, in topological order (descendants before ancestors)
            pattern.clear();
            mark[k] = k;
            for &(i0, _) in cu {
                let mut i = i0;
                stack.clear();
                while mark[i] != k {
                    stack.push(i);
                    mark[i] = k;
                    i = parent[i];
                }
                while let Some(x) = stack.pop() {
                    pattern.push(x);
                }
            }
            // `pattern` holds paths pushed root-first per path; reverse the whole for a valid
            // topological order (CSparse stacks them the same way)
            pattern.reverse();
        };
        let mut count = vec![1usize; n];
        for k in 0..n {
            ereach(k, &cu[k], &mut mark, &mut stack, &mut pattern);
            for &i in &pattern {
                count[i] += 1;
            }
        }
        let mut lp = vec![0usize; n + 1];
        for j in 0..n {
            lp[j + 1] = lp[j] + count[j];
        }
        let nnz = lp[n];
        let mut li = vec![0u32; nnz];
        let mut lx = vec![0f64; nnz];
        let mut next: Vec<usize> = lp[..n].iter().map(|&p| p + 1).collect(); // slot 0 = diagonal
        let mut x = vec![0f64; n];
        mark.iter_mut().for_each(|m| *m = usize::MAX);
        for k in 0..n {
            ereach(k, &cu[k], &mut mark, &mut stack, &mut pattern);
            for &(i, a) in &cu[k] {
                x[i] += a;
            }
            let mut d = x[k];
            x[k] = 0.0;
            for &i in &pattern {
                let lki = x[i] / lx[lp[i]];
                x[i] = 0.0;
                for p in lp[i] + 1..next[i] {
                    x[li[p] as usize] -= lx[p] * lki;
                }
                d -= lki * lki;
                let p = next[i];
                next[i] += 1;
                li[p] = k as u32;
                lx[p] = lki;
            }
            if !(d > 0.0) || !d.is_finite() {
                return Err(solver(format!("non-positive pivot at region node {} (step {k} of {n})", perm[k])));
            }
            li[lp[k]] = k as u32;
            lx[lp[k]] = d.sqrt();
        }
        Ok(LocalCholesky { n, perm, inv, lp, li, lx })
    }

    /// Number of stored entries of `L`.
    #[allow(dead_code)]
    pub(crate) fn nnz(&self) -> usize {
        self.lx.len()
    }

    /// Solve `A X = B` for `k` right-hand sides stored node-major in the *original* order
    /// (`b[i * k + c]`); returns `X` node-major in the *factor's* order: the solution row of
    /// original unknown `i` is `x[p * k..(p + 1) * k]` with `p = self.position(i)`.
    pub(crate) fn solve_block(&self, b: &[f64], k: usize) -> Vec<f64> {
        let n = self.n;
        let mut x = vec![0f64; n * k];
        for new in 0..n {
            let old = self.perm[new];
            x[new * k..(new + 1) * k].copy_from_slice(&b[old * k..(old + 1) * k]);
        }
        let mut tmp = vec![0f64; k];
        // forward: L y = b
        for j in 0..n {
            let (p0, p1) = (self.lp[j], self.lp[j + 1]);
            let inv_d = 1.0 / self.lx[p0];
            let xj = &mut x[j * k..(j + 1) * k];
            for v in xj.iter_mut() {
                *v *= inv_d;
            }
            tmp.copy_from_slice(xj);
            for p in p0 + 1..p1 {
                let (i, l) = (self.li[p] as usize, self.lx[p]);
                let xi = &mut x[i * k..(i + 1) * k];
                for (a, &t) in xi.iter_mut().zip(&tmp) {
                    *a -= l * t;
                }
            }
        }
        // backward: Lᵀ x = y
        for j in (0..n).rev() {
            let (p0, p1) = (self.lp[j], self.lp[j + 1]);
            tmp.copy_from_slice(&x[j * k..(j + 1) * k]);
            for p in p0 + 1..p1 {
                let (i, l) = (self.li[p] as usize, self.lx[p]);
                let xi = &x[i * k..(i + 1) * k];
                for (t, &a) in tmp.iter_mut().zip(xi) {
                    *t -= l * a;
                }
            }
            let inv_d = 1.0 / self.lx[p0];
            for (v, &t) in x[j * k..(j + 1) * k].iter_mut().zip(&tmp) {
                *v = t * inv_d;
            }
        }
        x
    }

    /// Row of original unknown `i` in [`Self::solve_block`]'s output.
    pub(crate) fn position(&self, i: usize) -> usize {
        self.inv[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path graph Laplacian plus a diagonal shift against a dense solve, several RHS.
    #[test]
    fn solves_a_small_spd_system() {
        let n = 30;
        let mut diag = vec![2.5; n];
        diag[0] = 3.0;
        let mut off: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for i in 0..n {
            for j in [i + 1, i + 7] {
                if j < n {
                    off[i].push((j as u32, -1.0 / (1 + (i % 3)) as f64));
                    off[j].push((i as u32, -1.0 / (1 + (i % 3)) as f64));
                }
            }
        }
        for i in 0..n {
            diag[i] += off[i].iter().map(|e| -e.1).sum::<f64>();
        }
        let c = LocalCholesky::new(&diag, &off).unwrap();
        let k = 3;
        let b: Vec<f64> = (0..n * k).map(|t| ((t * 37 % 11) as f64) - 5.0).collect();
        let xp = c.solve_block(&b, k);
        let x = |i: usize, col: usize| xp[c.position(i) * k + col];
        for col in 0..k {
            for i in 0..n {
                let mut r = diag[i] * x(i, col);
                for &(j, a) in &off[i] {
                    r += a * x(j as usize, col);
                }
                assert!((r - b[i * k + col]).abs() < 1e-12, "row {i} col {col}: {r} vs {}", b[i * k + col]);
            }
        }
        // planted: a non-SPD matrix is a typed error
        let mut bad = diag.clone();
        bad[5] = -1.0;
        assert!(LocalCholesky::new(&bad, &off).is_err());
    }
}

//! Triangular solves `R x = b` and `Rᵀ x = b` with a sparse lower triangular Cholesky factor
//! `R` (computed by faer, copied here once) for four right-hand sides stored **interleaved**
//! (`x[i] = [x₀ᵢ, x₁ᵢ, x₂ᵢ, x₃ᵢ]`, one 32-byte row per unknown), the sweeps split over the
//! **elimination tree** so that disjoint subtrees run on different cores.
//!
//! This is no factorization, only the two substitution sweeps over a finished factor, with
//! faer's arithmetic (multiplication by the reciprocal pivot; the transposed sweep
//! accumulating a column's entries in reverse storage order before subtracting). faer's
//! simplicial multi-column kernel (`sparse::linalg::triangular_solve`) runs the same column
//! sweeps on four column-major right-hand sides, so each stored entry of `R` touches four
//! separate cache lines of `x`; here it touches one, and the row indices are 32-bit.
//!
//! **Elimination-tree split.** Every off-diagonal entry `R_ij` of column `j` has `i` an
//! ancestor of `j` in the elimination tree (`parent(j)` = the smallest off-diagonal row of
//! column `j`), so the columns of disjoint subtrees never meet except through their common
//! ancestors. [`partition`] chooses, from the structure alone (never from the thread count), a
//! *top* set closed under ancestors and packs the subtrees hanging below it into [`BINS`] bins
//! of nearly equal work (stored entries). The columns are relabelled (a symmetric permutation
//! that keeps every column after its descendants, so the copy is still lower triangular): bin
//! 0's columns first, then bin 1's, …, the top columns last. Then
//! * `R x = b` (forward, scatter form): the bins in parallel, each writing its own rows of `x`
//!   and accumulating its contributions to the top rows in a private buffer; the buffers are
//!   subtracted from the top rows in bin order; then the top columns, serially;
//! * `Rᵀ x = b` (backward, gather form): the top columns first, serially, then the bins in
//!   parallel (each reads the finished top rows and writes only its own rows).
//!
//! The same partitioned algorithm runs with one thread (the bins one after the other), so the
//! result bits do not depend on the thread count.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Four interleaved right-hand sides per unknown.
#[cfg(test)]
type Row4 = [f64; 4];

/// Bins the subtrees below the top set are packed into (the sweeps' parallel width). Fixed, so
/// the relabelling and the result bits do not depend on the machine.
pub(super) const BINS: usize = 2;

/// A packing is accepted when its heaviest bin holds at most this factor times the mean.
const BALANCE: f64 = 1.1;

/// Which part of the relabelled factor a column belongs to: a bin `0..BINS`, or [`TOP`].
pub(super) const TOP: u32 = u32::MAX;

/// `CONFORMAL_SERIAL_SWEEPS` set (read once per process): every column in bin 0, i.e. the
/// unpartitioned serial sweeps, for before/after measurements in one command.
fn serial_sweeps() -> bool {
    static SERIAL: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *SERIAL.get_or_init(|| std::env::var_os("CONFORMAL_SERIAL_SWEEPS").is_some())
}

/// The owner (bin or [`TOP`]) of every column of a lower triangular factor given its
/// elimination tree (`parent[j] > j`, or `usize::MAX` for a root) and the stored entries per
/// column: starting from the roots, the heaviest subtree root is moved into the top set
/// (its children join the frontier), one root at a time; at each step where the frontier
/// subtrees pack into `bins` bins (largest first onto the lightest bin, ties by index) with
/// the heaviest bin at most [`BALANCE`] times the mean, the packing is a candidate, and the
/// candidate with the least critical-path work (top part + heaviest bin) is kept (the search
/// ends once `top + frontier / bins`, which only grows, reaches it). Deterministic, from the
/// structure only. When no packing saves at least a tenth of
/// the serial work (a chain-like tree), every column goes to bin 0 (the serial sweeps).
pub(super) fn partition(parent: &[usize], col_work: &[usize], bins: usize) -> Vec<u32> {
    let n = parent.len();
    let serial = vec![0u32; n];
    if bins < 2 || n == 0 {
        return serial;
    }
    // subtree work (children before parents: parent[j] > j)
    let mut work: Vec<usize> = col_work.to_vec();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for j in 0..n {
        let p = parent[j];
        if p != usize::MAX {
            work[p] += work[j];
            children[p].push(j);
        }
    }
    let total: usize = col_work.iter().sum();
    let mut heap: BinaryHeap<(usize, Reverse<usize>)> = (0..n).filter(|&j| parent[j] == usize::MAX).map(|j| (work[j], Reverse(j))).collect();
    let mut frontier_work: usize = heap.iter().map(|e| e.0).sum();
    let mut top_work = 0usize;
    let mut popped: Vec<usize> = Vec::new();
    // the best packing so far: (critical-path work top + heaviest bin, roots moved to the top
    // set, (subtree root, bin) pairs)
    let mut best: Option<(usize, usize, Vec<(usize, u32)>)> = None;
    loop {
        let Some(&(heaviest, Reverse(root))) = heap.peek() else { break };
        let mean = frontier_work as f64 / bins as f64;
        let bound = top_work + heaviest.max(frontier_work.div_ceil(bins));
        // top + frontier/bins only grows as roots move up: no later packing can beat `best`
        if best.as_ref().is_some_and(|b| top_work + frontier_work / bins >= b.0) {
            break;
        }
        if heaviest as f64 <= BALANCE * mean && best.as_ref().is_none_or(|b| bound < b.0) {
            // largest first onto the lightest bin
            let mut roots: Vec<(usize, Reverse<usize>)> = heap.clone().into_sorted_vec();
            roots.reverse();
            let mut load = vec![0usize; bins];
            let mut bin_of = Vec::with_capacity(roots.len());
            for &(w, Reverse(r)) in &roots {
                let b = (0..bins).min_by_key(|&b| (load[b], b)).unwrap_or(0);
                load[b] += w;
                bin_of.push((r, b as u32));
            }
            let max = load.iter().copied().max().unwrap_or(0);
            if max as f64 <= BALANCE * mean && best.as_ref().is_none_or(|b| top_work + max < b.0) {
                best = Some((top_work + max, popped.len(), bin_of));
            }
        }
        // move the heaviest root into the top set
        heap.pop();
        popped.push(root);
        top_work += col_work[root];
        frontier_work -= col_work[root];
        for &c in &children[root] {
            heap.push((work[c], Reverse(c)));
        }
        if top_work as f64 > 0.9 * total as f64 {
            break;
        }
    }
    let Some((cost, moved, packing)) = best else { return serial };
    if cost as f64 > 0.9 * total as f64 {
        return serial;
    }
    let mut is_top = vec![false; n];
    for &r in &popped[..moved] {
        is_top[r] = true;
    }
    let mut owner = vec![TOP; n];
    for (r, b) in packing {
        owner[r] = b;
    }
    // every other column inherits its parent's owner (parents are visited first)
    for j in (0..n).rev() {
        if owner[j] == TOP && !is_top[j] {
            let p = parent[j];
            owner[j] = if p == usize::MAX { 0 } else { owner[p] };
        }
    }
    owner
}

/// The strictly lower part of `R` by columns, relabelled by [`partition`] (32-bit row indices,
/// local to the column's bin for rows in the bin, local to the top part for top rows) and the
/// reciprocals of its diagonal.
#[derive(Debug)]
pub(super) struct Lower4 {
    n: usize,
    /// relabelled index → the factor's index
    old_of: Vec<u32>,
    col_ptr: Vec<usize>,
    /// per column, the first entry whose row is in the top part (entries sorted by row)
    split: Vec<usize>,
    row_idx: Vec<u32>,
    val: Vec<f64>,
    inv_diag: Vec<f64>,
    /// bin `b` holds the relabelled columns `bins[b]..bins[b + 1]`; the top part is
    /// `bins[BINS]..n`
    bins: Vec<usize>,
    /// planted defect for the tests: skip subtracting the bins' contributions to the top rows
    #[cfg(test)]
    pub(super) skip_combine: bool,
}

impl Lower4 {
    /// From a column-compressed lower triangular `R` whose columns store the diagonal entry
    /// first (faer's convention), partitioned by [`partition`]; `None` when `n` does not fit
    /// 32-bit indices, a column lacks its leading diagonal entry, or an index is out of range.
    pub(super) fn new(n: usize, col_ptr: &[usize], row_idx: &[usize], val: &[f64]) -> Option<Lower4> {
        if u32::try_from(n).is_err() || col_ptr.len() != n + 1 || col_ptr[n] > row_idx.len() || col_ptr[n] > val.len() {
            return None;
        }
        let mut parent = vec![usize::MAX; n];
        let mut col_work = vec![0usize; n];
        for j in 0..n {
            let (s, e) = (col_ptr[j], col_ptr[j + 1]);
            if s >= e || e > row_idx.len() || row_idx[s] != j {
                return None;
            }
            for &i in &row_idx[s + 1..e] {
                if i <= j || i >= n {
                    return None;
                }
                parent[j] = parent[j].min(i);
            }
            col_work[j] = e - s;
        }
        let owner = if serial_sweeps() { vec![0; n] } else { partition(&parent, &col_work, BINS) };
        Lower4::with_owner(n, col_ptr, row_idx, val, &owner)
    }

    /// As [`Lower4::new`] with a given owner per column (bin `0..BINS` or [`TOP`]); `None` also
    /// when an entry's row lies in neither its column's bin nor the top part, or a top
    /// column has a row outside the top part (the partition does not follow the tree).
    pub(super) fn with_owner(n: usize, col_ptr: &[usize], row_idx: &[usize], val: &[f64], owner: &[u32]) -> Option<Lower4> {
        if owner.len() != n || owner.iter().any(|&o| o != TOP && o as usize >= BINS) {
            return None;
        }
        // relabelling: bins in order, then the top part, each in increasing original order
        let mut old_of: Vec<u32> = Vec::with_capacity(n);
        let mut bins = Vec::with_capacity(BINS + 1);
        for b in (0..BINS as u32).chain([TOP]) {
            bins.push(old_of.len());
            old_of.extend((0..n as u32).filter(|&j| owner[j as usize] == b));
        }
        let top = bins[BINS];
        let mut new_of = vec![0u32; n];
        for (k, &o) in old_of.iter().enumerate() {
            new_of[o as usize] = k as u32;
        }
        let bin_of_new = |k: usize| bins.partition_point(|&s| s <= k) - 1;
        let off = col_ptr[n].checked_sub(n)?;
        let mut cp = Vec::with_capacity(n + 1);
        let mut split = Vec::with_capacity(n);
        let mut ri = Vec::with_capacity(off);
        let mut va = Vec::with_capacity(off);
        let mut inv_diag = Vec::with_capacity(n);
        let mut entries: Vec<(u32, f64)> = Vec::new();
        cp.push(0);
        for k in 0..n {
            let j = old_of[k] as usize;
            let (s, e) = (col_ptr[j], col_ptr[j + 1]);
            inv_diag.push(val[s].recip());
            entries.clear();
            entries.extend((s + 1..e).map(|p| (new_of[row_idx[p]], val[p])));
            entries.sort_by_key(|e| e.0);
            let (lo, base) = if k >= top { (top, top) } else { let b = bin_of_new(k); (bins[b], bins[b]) };
            let hi = if k >= top { n } else { bins[bin_of_new(k) + 1] };
            let mut sp = None;
            for &(i, v) in &entries {
                let i = i as usize;
                if i <= k {
                    return None;
                }
                if i >= top {
                    sp.get_or_insert(ri.len());
                    ri.push((i - top) as u32);
                } else if i >= lo && i < hi && sp.is_none() {
                    ri.push((i - base) as u32);
                } else {
                    return None;
                }
                va.push(v);
            }
            split.push(if k >= top { cp[k] } else { sp.unwrap_or(ri.len()) });
            cp.push(ri.len());
        }
        Some(Lower4 {
            n,
            old_of,
            col_ptr: cp,
            split,
            row_idx: ri,
            val: va,
            inv_diag,
            bins,
            #[cfg(test)]
            skip_combine: false,
        })
    }

    /// Stored entries in the top part and in the heaviest bin, over all stored entries
    /// (diagonal included): the serial and the parallel share of a sweep.
    pub(super) fn work_split(&self) -> (f64, f64) {
        let top = self.bins[BINS];
        let w = |a: usize, b: usize| (self.col_ptr[b] - self.col_ptr[a] + (b - a)) as f64;
        let total = w(0, self.n).max(1.0);
        let max_bin = (0..BINS).map(|b| w(self.bins[b], self.bins[b + 1])).fold(0.0, f64::max);
        (w(top, self.n) / total, max_bin / total)
    }

    /// The owner (bin or [`TOP`]) of every column in the factor's order.
    #[cfg(test)]
    pub(super) fn owner_of_factor_columns(&self) -> Vec<u32> {
        let mut owner = vec![TOP; self.n];
        for (k, &o) in self.old_of.iter().enumerate() {
            let b = self.bins.partition_point(|&s| s <= k) - 1;
            owner[o as usize] = if b >= BINS { TOP } else { b as u32 };
        }
        owner
    }

    /// Up to `W` columns of `cols` (the factor's coordinates) as interleaved rows in the
    /// relabelled order (missing columns zero).
    pub(super) fn load<const W: usize>(&self, cols: faer::MatRef<'_, f64>) -> Vec<[f64; W]> {
        let mut buf = vec![[0.0f64; W]; self.n];
        for c in 0..cols.ncols().min(W) {
            let col = cols.col(c);
            for (r, &o) in buf.iter_mut().zip(&self.old_of) {
                r[c] = col[o as usize];
            }
        }
        buf
    }

    /// Lane `c` of `buf` (relabelled order) into `out` (the factor's coordinates).
    pub(super) fn store_lane<const W: usize>(&self, buf: &[[f64; W]], c: usize, out: &mut [f64]) {
        for (r, &o) in buf.iter().zip(&self.old_of) {
            out[o as usize] = r[c];
        }
    }

    /// Lane `c` of `buf` set from `v` (the factor's coordinates).
    pub(super) fn load_lane<const W: usize>(&self, buf: &mut [[f64; W]], c: usize, v: &[f64]) {
        for (r, &o) in buf.iter_mut().zip(&self.old_of) {
            r[c] = v[o as usize];
        }
    }

    /// `v` (the factor's coordinates) in the relabelled order.
    pub(super) fn relabel(&self, v: &[f64]) -> Vec<f64> {
        self.old_of.iter().map(|&o| v[o as usize]).collect()
    }

    /// The first `out.ncols()` (at most `W`) lanes of `buf` (relabelled order) into the columns
    /// of `out` (the factor's coordinates).
    pub(super) fn store<const W: usize>(&self, buf: &[[f64; W]], mut out: faer::MatMut<'_, f64>) {
        use faer::reborrow::ReborrowMut;
        for c in 0..out.ncols().min(W) {
            let mut col = out.rb_mut().col_mut(c);
            for (r, &o) in buf.iter().zip(&self.old_of) {
                col[o as usize] = r[c];
            }
        }
    }

    /// The bins' parts of `x` (relabelled order) and the top part.
    fn split_parts<'x, T>(&self, x: &'x mut [T]) -> (Vec<&'x mut [T]>, &'x mut [T]) {
        let (mut rest, top) = x.split_at_mut(self.bins[BINS]);
        let mut parts = Vec::with_capacity(BINS);
        for b in 0..BINS {
            let (p, r) = rest.split_at_mut(self.bins[b + 1] - self.bins[b]);
            parts.push(p);
            rest = r;
        }
        (parts, top)
    }

    /// `x ← R⁻¹ x` (forward substitution by columns), `W` interleaved right-hand sides in the
    /// relabelled order.
    pub(super) fn solve_lower<const W: usize>(&self, x: &mut [[f64; W]]) {
        use rayon::prelude::*;
        debug_assert_eq!(x.len(), self.n);
        let top = self.bins[BINS];
        let ntop = self.n - top;
        let (parts, xt) = self.split_parts(x);
        // the bins: own rows in place, the top rows into a private accumulator
        let accs: Vec<Vec<[f64; W]>> = parts
            .into_par_iter()
            .enumerate()
            .map(|(b, xb)| {
                let base = self.bins[b];
                let mut acc = vec![[0.0f64; W]; if xb.is_empty() { 0 } else { ntop }];
                for k in 0..xb.len() {
                    let j = base + k;
                    let d = self.inv_diag[j];
                    let mut xj = xb[k];
                    for v in xj.iter_mut() {
                        *v *= d;
                    }
                    xb[k] = xj;
                    let (s, m, e) = (self.col_ptr[j], self.split[j], self.col_ptr[j + 1]);
                    for (&i, &l) in self.row_idx[s..m].iter().zip(&self.val[s..m]) {
                        let xi = &mut xb[i as usize];
                        for c in 0..W {
                            xi[c] -= l * xj[c];
                        }
                    }
                    for (&i, &l) in self.row_idx[m..e].iter().zip(&self.val[m..e]) {
                        let ai = &mut acc[i as usize];
                        for c in 0..W {
                            ai[c] += l * xj[c];
                        }
                    }
                }
                acc
            })
            .collect();
        // the bins' contributions to the top rows, in bin order
        #[cfg(test)]
        let skip = self.skip_combine;
        #[cfg(not(test))]
        let skip = false;
        if !skip {
            for acc in &accs {
                for (xi, ai) in xt.iter_mut().zip(acc) {
                    for c in 0..W {
                        xi[c] -= ai[c];
                    }
                }
            }
        }
        // the top part
        for k in 0..ntop {
            let j = top + k;
            let d = self.inv_diag[j];
            let mut xj = xt[k];
            for v in xj.iter_mut() {
                *v *= d;
            }
            xt[k] = xj;
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            for (&i, &l) in self.row_idx[s..e].iter().zip(&self.val[s..e]) {
                let xi = &mut xt[i as usize];
                for c in 0..W {
                    xi[c] -= l * xj[c];
                }
            }
        }
    }

    /// `x ← R⁻ᵀ x` (backward substitution, each column's entries accumulated in reverse
    /// storage order as faer does), relabelled order.
    pub(super) fn solve_lower_transpose<const W: usize>(&self, x: &mut [[f64; W]]) {
        use rayon::prelude::*;
        debug_assert_eq!(x.len(), self.n);
        let top = self.bins[BINS];
        let ntop = self.n - top;
        let (parts, xt) = self.split_parts(x);
        // the top part first
        for k in (0..ntop).rev() {
            let j = top + k;
            let (s, e) = (self.col_ptr[j], self.col_ptr[j + 1]);
            let mut acc = [0.0f64; W];
            for (&i, &l) in self.row_idx[s..e].iter().zip(&self.val[s..e]).rev() {
                let xi = xt[i as usize];
                for c in 0..W {
                    acc[c] += l * xi[c];
                }
            }
            let d = self.inv_diag[j];
            let mut xj = xt[k];
            for c in 0..W {
                xj[c] = (xj[c] - acc[c]) * d;
            }
            xt[k] = xj;
        }
        // then the bins, reading the finished top rows
        let xt: &[[f64; W]] = xt;
        parts.into_par_iter().enumerate().for_each(|(b, xb)| {
            let base = self.bins[b];
            for k in (0..xb.len()).rev() {
                let j = base + k;
                let (s, m, e) = (self.col_ptr[j], self.split[j], self.col_ptr[j + 1]);
                let mut acc = [0.0f64; W];
                for (&i, &l) in self.row_idx[m..e].iter().zip(&self.val[m..e]).rev() {
                    let xi = xt[i as usize];
                    for c in 0..W {
                        acc[c] += l * xi[c];
                    }
                }
                for (&i, &l) in self.row_idx[s..m].iter().zip(&self.val[s..m]).rev() {
                    let xi = xb[i as usize];
                    for c in 0..W {
                        acc[c] += l * xi[c];
                    }
                }
                let d = self.inv_diag[j];
                let mut xj = xb[k];
                for c in 0..W {
                    xj[c] = (xj[c] - acc[c]) * d;
                }
                xb[k] = xj;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One sweep on rows given in the factor's order (relabelled in and back).
    fn solve_in_order(t: &Lower4, b: &[Row4], transpose: bool) -> Vec<Row4> {
        let mut x: Vec<Row4> = t.old_of.iter().map(|&o| b[o as usize]).collect();
        if transpose {
            t.solve_lower_transpose(&mut x);
        } else {
            t.solve_lower(&mut x);
        }
        let mut out = vec![[0.0; 4]; b.len()];
        for (r, &o) in x.iter().zip(&t.old_of) {
            out[o as usize] = *r;
        }
        out
    }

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
        let x = solve_in_order(&l4, &b, false);
        for c in 0..4 {
            for i in 0..n {
                let ri: f64 = (0..n).map(|k| r[i][k] * x[k][c]).sum();
                assert!((ri - b[i][c]).abs() < 1e-13, "forward row {i} col {c}: {ri} vs {}", b[i][c]);
            }
        }
        // transpose: rᵀ x = b
        let y = solve_in_order(&l4, &b, true);
        for c in 0..4 {
            for i in 0..n {
                let ri: f64 = (0..n).map(|k| r[k][i] * y[k][c]).sum();
                assert!((ri - b[i][c]).abs() < 1e-13, "transpose row {i} col {c}: {ri} vs {}", b[i][c]);
            }
        }
        // planted defect: one factor entry perturbed; the solution no longer satisfies r x = b
        let mut bad = r.clone();
        bad[5][1] += 0.05;
        let z = solve_in_order(&build(&bad), &b, false);
        let worst = (0..n)
            .map(|i| ((0..n).map(|k| r[i][k] * z[k][0]).sum::<f64>() - b[i][0]).abs())
            .fold(0.0f64, f64::max);
        assert!(worst > 1e-6, "a perturbed factor went unnoticed ({worst:e})");
        // a column without its leading diagonal entry is refused
        assert!(Lower4::new(2, &[0, 1, 2], &[1, 1], &[1.0, 1.0]).is_none());
    }
}

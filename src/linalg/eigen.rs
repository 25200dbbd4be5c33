//! The smallest eigenpairs of a sparse symmetric pencil `L φ = λ M φ` (`L` symmetric positive
//! semi-definite, `M` symmetric positive definite: the identity, a positive diagonal, or a
//! sparse matrix), for the Laplace–Beltrami spectrum (dissertation Def. 6.2, Eq. 6.6–6.9).
//!
//! # Method: shift-invert on faer's sparse Cholesky, faer's thick-restart Lanczos
//!
//! `L` is only semi-definite (its kernel holds the constants on a closed mesh), so the
//! factored matrix is `A = L + σM` with a small **positive** `σ` (the shift `−σ` lies below the
//! spectrum; `A` is SPD). With the fill-reducing permutation `P` and the Cholesky factor
//! `P A Pᵀ = R Rᵀ` (faer, AMD ordering, simplicial or supernodal), write `C = Pᵀ R`, so
//! `A = C Cᵀ`. The operator
//!
//! `K = C⁻¹ M C⁻ᵀ` (i.e. `R⁻¹ P M Pᵀ R⁻ᵀ`)
//!
//! is symmetric positive definite, and `K y = θ y` iff `L x = λ M x` with `x = C⁻ᵀ y` and
//! `θ = 1/(λ + σ)`: the smallest `λ` are the largest `θ`, well separated, which is what
//! a block thick-restart Lanczos iteration with full reorthogonalisation computes (our own:
//! faer 0.24.4's `partial_self_adjoint_eigen` duplicates eigenvectors of clustered eigenvalues
//! in its locking step and is single-vector; see [`EigenOptions::block`]). One application of
//! `K` to a block costs one forward and one backward triangular solve with the block and one
//! product with `M`; the Cholesky factor is computed once.
//!
//! The returned eigenvalues are the Rayleigh quotients `λ = xᵀLx / xᵀMx` of the computed
//! vectors (more accurate than `1/θ − σ` for the smallest ones), sorted ascending, and each
//! vector is scaled to `xᵀ M x = 1`.
//!
//! # Clusters
//! Multiple eigenvalues (a sphere's `2l + 1` copies of `l(l+1)`) are found one copy per
//! restart cycle out of the rounding noise, so the solver computes `k + guard` pairs and
//! returns the first `k`; [`smallest_eigenpairs`] also counts, by Sylvester's law of inertia
//! (the signs of the pivots of an `L D Lᵀ` factorization of `L − τ M`), how many eigenvalues
//! of the pencil lie below a threshold `τ` placed in the gap after the `k`-th eigenvalue,
//! and reports it in [`EigenPairs::inertia_count`], so a missing member of a cluster is
//! detected rather than assumed away.
//!
//! # Cost and threads
//! Per block step: one application of `K` (two triangular solves on the block, in fixed groups
//! of 4 columns run in parallel), a local Gram–Schmidt pass against the two blocks the
//! three-term recurrence couples (the whole basis for the first block after a restart), one full
//! block classical Gram–Schmidt pass against the basis (a second one only where DGKS asks), and
//! Cholesky QR twice within the block. The dense products run over row chunks whose size depends
//! on the shapes only, summed in chunk order, so the result is bit-identical for any number of
//! threads ([`EigenOptions::threads`]); [`EigenPairs::phases`] times each part.
//!
//! Small problems (`n ≤` [`EigenOptions::dense_below`]) are solved densely (faer's
//! self-adjoint eigendecomposition of `R_M⁻¹ L R_M⁻ᵀ`, `M = R_M R_Mᵀ`).
use super::LinalgError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, simplicial, supernodal, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::triangular_solve;
use faer::sparse::{SparseColMat, SparseColMatRef};
use faer::reborrow::ReborrowMut;
use faer::{Conj, Mat, MatMut, MatRef, Par, Side};
use rand::{Rng, SeedableRng};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// The mass matrix `M` of the pencil `L φ = λ M φ`.
#[derive(Debug, Clone, Copy)]
pub enum Mass<'a> {
    /// `M = I` (the plain eigenproblem `L φ = λ φ`).
    Identity,
    /// `M = diag(m)`, every entry positive and finite.
    Diagonal(&'a [f64]),
    /// A sparse symmetric positive definite `M` (both triangles stored), e.g. the consistent
    /// finite-element mass matrix.
    Sparse(&'a SparseColMat<usize, f64>),
}

/// Options of [`smallest_eigenpairs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenOptions {
    /// Lanczos convergence: a Ritz pair `(θ, y)` of `K` is locked when its residual bound
    /// `|β_m q_m|` is at most `tol · θ₁` (θ₁ the largest Ritz value, `1/(λ₀ + σ)`);
    /// dimensionless. Since Ritz values of a symmetric operator err by the square of the
    /// residual over the gap, `1e-9` gives eigenvalues to about machine precision.
    pub tol: f64,
    /// Maximum number of thick restarts of the Lanczos iteration.
    pub max_restarts: usize,
    /// Seed of the random start vector (the result is deterministic for a given seed).
    pub seed: u64,
    /// The shift `σ > 0` of the factored `L + σM`, in units of eigenvalues; `None` picks
    /// [`default_shift`] (`σ = 0.03 · tr(L) / tr(M) / n`).
    pub shift: Option<f64>,
    /// Extra pairs computed beyond the `k` requested (not returned; they complete clusters and
    /// give the gap after the `k`-th eigenvalue). `None`: `max(8, k/5)`.
    pub guard: Option<usize>,
    /// Solve densely when `n` is at most this (and always when the Lanczos subspace would not
    /// be smaller than `n`).
    pub dense_below: usize,
    /// Block size of the Lanczos iteration (1 to 16): each step applies the operator to this
    /// many vectors at once, so the triangular solves read the Cholesky factor once per block
    /// and the reorthogonalisation runs as matrix–matrix products; a block also starts every
    /// cluster of up to this multiplicity directly (larger clusters are completed by the
    /// inertia-driven deflation). Default 4: on the 28k torus (k = 50) blocks of 4 need 216
    /// operator applications, blocks of 8 312 and of 12 408, which outweighs the cheaper
    /// per-column solves of larger blocks.
    pub block: usize,
    /// Run the inertia count of [`EigenPairs::inertia_count`] (one extra `L D Lᵀ`
    /// factorization).
    pub inertia_check: bool,
    /// Threads of the Lanczos iteration (the row-chunked block Gram–Schmidt and restart
    /// products, the column groups of the triangular solves): 0 = rayon's global pool
    /// (`RAYON_NUM_THREADS`, else one per core). The result is bit-identical for every thread
    /// count (fixed row chunks summed in order; columns are independent).
    pub threads: usize,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            tol: 1e-10,
            max_restarts: 1000,
            seed: 0x5eed_1b0,
            shift: None,
            guard: None,
            dense_below: 300,
            block: 4,
            inertia_check: true,
            threads: 0,
        }
    }
}

/// How the pairs were computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EigenMethod {
    /// Dense self-adjoint eigendecomposition (small problems).
    Dense,
    /// Shift-invert thick-restart Lanczos on the sparse Cholesky factor of `L + σM`.
    ShiftInvertLanczos,
}

/// The count of eigenvalues below a threshold by Sylvester's law of inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaCount {
    /// The threshold `τ` (between the `k`-th and the `(k+1)`-th computed eigenvalue).
    pub threshold: f64,
    /// Number of negative pivots of `L − τM = P ᵀ Lₓ D Lₓᵀ P`, i.e. the number of eigenvalues of
    /// the pencil below `τ` (exact when no pivot is within rounding of 0).
    pub below: usize,
    /// Smallest `|pivot| / |diagonal entry|` met (how close the count came to ambiguity).
    pub min_relative_pivot: f64,
    /// The number of computed eigenvalues below the threshold (what `below` must equal).
    pub expected: usize,
}

/// Seconds per phase of the shift-invert Lanczos iteration (all zero on the dense path).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EigenPhases {
    /// The triangular solves `R⁻ᵀ`, `R⁻¹` of the operator applications (blocks of columns).
    pub solves: f64,
    /// The products with `M` (and the permutations around them) in the operator.
    pub mass: f64,
    /// Block Gram–Schmidt of each new block against the basis and within itself.
    pub orthogonalisation: f64,
    /// The thick restarts' products `V·Y` (keeping the best Ritz vectors).
    pub restarts: f64,
    /// The projected eigenproblems (Rayleigh–Ritz on `T`) and the Ritz residuals.
    pub rayleigh_ritz: f64,
    /// The final Ritz vectors, the back-transformation `x = C⁻ᵀ y` and the Rayleigh quotients.
    pub back_transform: f64,
}

/// The computed smallest eigenpairs.
#[derive(Debug, Clone)]
pub struct EigenPairs {
    /// Eigenvalues, ascending (Rayleigh quotients of [`EigenPairs::vectors`]).
    pub values: Vec<f64>,
    /// Eigenvectors, one per eigenvalue, each of length `n`, scaled to `φᵀ M φ = 1`.
    pub vectors: Vec<Vec<f64>>,
    /// The next eigenvalue after the returned ones (from the guard pairs), when computed.
    pub next_value: Option<f64>,
    /// The shift `σ` of the factored `L + σM` (0 for the dense path).
    pub shift: f64,
    /// Which method ran.
    pub method: EigenMethod,
    /// Applications of the shift-invert operator (each: two triangular solves and one `M`
    /// product); 0 for the dense path.
    pub operator_applications: usize,
    /// Pairs the Lanczos iteration reported converged (`≥ k` on success).
    pub converged: usize,
    /// Thick restarts of the Lanczos iteration.
    pub restarts: usize,
    /// Deflated Lanczos runs that recovered eigenvalues the inertia count showed missing.
    pub deflations: usize,
    /// Number of nonzeros of the Cholesky factor (0 for the dense path).
    pub factor_nnz: usize,
    /// Seconds in the (symbolic + numeric) factorization.
    pub factor_seconds: f64,
    /// Seconds in the Lanczos iteration (or the dense eigendecomposition) and the Rayleigh
    /// quotients.
    pub solve_seconds: f64,
    /// Seconds in the inertia count.
    pub inertia_seconds: f64,
    /// The inertia count, when [`EigenOptions::inertia_check`] was on and a gap existed.
    pub inertia_count: Option<InertiaCount>,
    /// Seconds per phase of the Lanczos iteration (their sum is about `solve_seconds`).
    pub phases: EigenPhases,
    /// Threads the Lanczos iteration ran on (1 on the dense path).
    pub threads: usize,
}

fn dim_err(msg: String) -> LinalgError {
    LinalgError::Dimension(msg)
}

fn csc_parts(a: &SparseColMat<usize, f64>) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let a = a.as_ref();
    let n = a.ncols();
    let mut cp = Vec::with_capacity(n + 1);
    let mut ri = Vec::new();
    let mut va = Vec::new();
    cp.push(0);
    for j in 0..n {
        ri.extend_from_slice(a.row_idx_of_col_raw(j));
        va.extend_from_slice(a.val_of_col(j));
        cp.push(ri.len());
    }
    (cp, ri, va)
}

/// A symmetric matrix in CSC form for products (both triangles stored).
#[derive(Debug, Clone)]
struct Csc {
    n: usize,
    cp: Vec<usize>,
    ri: Vec<usize>,
    va: Vec<f64>,
}

impl Csc {
    fn from(a: &SparseColMat<usize, f64>) -> Csc {
        let (cp, ri, va) = csc_parts(a);
        Csc { n: a.ncols(), cp, ri, va }
    }
    fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.n {
            let xj = x[j];
            if xj == 0.0 {
                continue;
            }
            for p in self.cp[j]..self.cp[j + 1] {
                y[self.ri[p]] += self.va[p] * xj;
            }
        }
    }
    fn diag(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.n];
        for j in 0..self.n {
            for p in self.cp[j]..self.cp[j + 1] {
                if self.ri[p] == j {
                    d[j] += self.va[p];
                }
            }
        }
        d
    }
    fn max_asymmetry(&self) -> (f64, f64) {
        // (max |a_ij - a_ji|, max |a_ij|) via a transposed copy
        let mut t: Vec<Vec<(usize, f64)>> = vec![Vec::new(); self.n];
        let mut amax: f64 = 0.0;
        for j in 0..self.n {
            for p in self.cp[j]..self.cp[j + 1] {
                t[self.ri[p]].push((j, self.va[p]));
                amax = amax.max(self.va[p].abs());
            }
        }
        let mut worst: f64 = 0.0;
        for j in 0..self.n {
            let mut col: Vec<(usize, f64)> = (self.cp[j]..self.cp[j + 1]).map(|p| (self.ri[p], self.va[p])).collect();
            col.sort_by_key(|e| e.0);
            let mut tr = t[j].clone();
            tr.sort_by_key(|e| e.0);
            let (mut a, mut b) = (0, 0);
            while a < col.len() || b < tr.len() {
                let ra = col.get(a).map(|e| e.0).unwrap_or(usize::MAX);
                let rb = tr.get(b).map(|e| e.0).unwrap_or(usize::MAX);
                if ra == rb {
                    worst = worst.max((col[a].1 - tr[b].1).abs());
                    a += 1;
                    b += 1;
                } else if ra < rb {
                    worst = worst.max(col[a].1.abs());
                    a += 1;
                } else {
                    worst = worst.max(tr[b].1.abs());
                    b += 1;
                }
            }
        }
        (worst, amax)
    }
}

/// The mass operator as used internally.
#[derive(Debug, Clone)]
enum MassRep {
    Identity,
    Diagonal(Vec<f64>),
    Sparse(Csc),
}

impl MassRep {
    fn mul(&self, x: &[f64], y: &mut [f64]) {
        match self {
            MassRep::Identity => y.copy_from_slice(x),
            MassRep::Diagonal(d) => {
                for i in 0..x.len() {
                    y[i] = d[i] * x[i];
                }
            }
            MassRep::Sparse(m) => m.mul(x, y),
        }
    }
    fn trace(&self, n: usize) -> f64 {
        match self {
            MassRep::Identity => n as f64,
            MassRep::Diagonal(d) => d.iter().sum(),
            MassRep::Sparse(m) => m.diag().iter().sum(),
        }
    }
    /// Triplets of `M` (both triangles).
    fn triplets(&self, n: usize) -> Vec<(usize, usize, f64)> {
        match self {
            MassRep::Identity => (0..n).map(|i| (i, i, 1.0)).collect(),
            MassRep::Diagonal(d) => d.iter().enumerate().map(|(i, &v)| (i, i, v)).collect(),
            MassRep::Sparse(m) => {
                let mut t = Vec::with_capacity(m.va.len());
                for j in 0..m.n {
                    for p in m.cp[j]..m.cp[j + 1] {
                        t.push((m.ri[p], j, m.va[p]));
                    }
                }
                t
            }
        }
    }
}

fn validate(l: &SparseColMat<usize, f64>, mass: &Mass<'_>) -> Result<(Csc, MassRep), LinalgError> {
    let n = l.nrows();
    if l.ncols() != n {
        return Err(dim_err(format!("L is {}x{}, not square", n, l.ncols())));
    }
    let lc = Csc::from(l);
    if let Some(p) = lc.va.iter().position(|v| !v.is_finite()) {
        let j = lc.cp.partition_point(|&c| c <= p).saturating_sub(1);
        return Err(LinalgError::NonFinite(format!("L entry ({}, {j}) is {}", lc.ri[p], lc.va[p])));
    }
    let (asym, amax) = lc.max_asymmetry();
    if asym > 1e-12 * amax.max(f64::MIN_POSITIVE) {
        return Err(LinalgError::NotSymmetric(format!("L: max |L_ij - L_ji| = {asym:e} (max entry {amax:e})")));
    }
    let rep = match *mass {
        Mass::Identity => MassRep::Identity,
        Mass::Diagonal(d) => {
            if d.len() != n {
                return Err(dim_err(format!("diagonal mass has {} entries, L has {n} rows", d.len())));
            }
            if let Some(i) = d.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(LinalgError::NotPositiveDefinite(format!("mass entry {i} is {} (must be positive and finite)", d[i])));
            }
            MassRep::Diagonal(d.to_vec())
        }
        Mass::Sparse(m) => {
            if m.nrows() != n || m.ncols() != n {
                return Err(dim_err(format!("mass is {}x{}, L is {n}x{n}", m.nrows(), m.ncols())));
            }
            let mc = Csc::from(m);
            if let Some(p) = mc.va.iter().position(|v| !v.is_finite()) {
                let j = mc.cp.partition_point(|&c| c <= p).saturating_sub(1);
                return Err(LinalgError::NonFinite(format!("M entry ({}, {j}) is {}", mc.ri[p], mc.va[p])));
            }
            let (asym, amax) = mc.max_asymmetry();
            if asym > 1e-12 * amax.max(f64::MIN_POSITIVE) {
                return Err(LinalgError::NotSymmetric(format!("M: max |M_ij - M_ji| = {asym:e}")));
            }
            if let Some(i) = mc.diag().iter().position(|v| !(*v > 0.0)) {
                return Err(LinalgError::NotPositiveDefinite(format!("mass diagonal entry {i} is not positive")));
            }
            MassRep::Sparse(mc)
        }
    };
    Ok((lc, rep))
}

/// The default shift: `σ = 0.03 · (tr L / tr M) / n`. For a mesh Laplacian `tr L / tr M` is
/// about `n` times the scale `1/area` of the first nonzero eigenvalue (≈ 7 λ₁ n on a round
/// sphere), so `σ` sits one to two orders of magnitude below `λ₁`: the shift-inverted
/// spectrum stays well separated and `cond(L + σM) ≈ λ_max / σ` stays near `100 n`.
pub fn default_shift(trace_l: f64, trace_m: f64, n: usize) -> f64 {
    let s = 0.03 * trace_l / trace_m / (n.max(1) as f64);
    if s.is_finite() && s > 0.0 {
        s
    } else {
        1e-8
    }
}

/// `A = L + s·M` as CSC (both triangles), by triplets.
fn shifted(l: &Csc, m: &MassRep, s: f64) -> Result<SparseColMat<usize, f64>, LinalgError> {
    let n = l.n;
    let mut t = super::Triplets::with_capacity(n, n, l.va.len() + n);
    for j in 0..n {
        for p in l.cp[j]..l.cp[j + 1] {
            t.push(l.ri[p], j, l.va[p]);
        }
    }
    for (i, j, v) in m.triplets(n) {
        t.push(i, j, s * v);
    }
    t.to_csc()
}

/// A Cholesky factor `P A Pᵀ = R Rᵀ` with the half solves `R⁻¹`, `R⁻ᵀ` the operator needs.
struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    n: usize,
}

impl Factor {
    fn new(a: &SparseColMat<usize, f64>) -> Result<Factor, LinalgError> {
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
        Ok(Factor { symbolic, values, n })
    }

    fn scratch_cols(&self, cols: usize) -> faer::dyn_stack::StackReq {
        self.symbolic.solve_in_place_scratch::<f64>(cols.max(1), Par::Seq)
    }

    /// `x ← R⁻¹ x` (in permuted coordinates).
    fn l_solve(&self, x: MatMut<'_, f64>, stack: &mut MemStack) {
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
    fn lt_solve(&self, x: MatMut<'_, f64>, stack: &mut MemStack) {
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
    fn unpermute(&self, v: &[f64], out: &mut [f64]) {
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
    fn permute(&self, v: &[f64], out: &mut [f64]) {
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
    fn back_block(&self, y: MatRef<'_, f64>) -> Vec<Vec<f64>> {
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
struct ShiftInvert<'a> {
    factor: &'a Factor,
    mass: &'a MassRep,
    applications: AtomicUsize,
    /// nanoseconds in the triangular solves and in the mass products
    solve_ns: AtomicU64,
    mass_ns: AtomicU64,
}

fn add_ns(a: &AtomicU64, t: std::time::Instant) {
    a.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
}

impl std::fmt::Debug for ShiftInvert<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftInvert").field("n", &self.factor.n).finish_non_exhaustive()
    }
}

impl ShiftInvert<'_> {
    /// `out ← K rhs` for a block of columns; the columns are split into one contiguous group
    /// per thread (each group's triangular solves read the factor once for all its columns;
    /// columns are independent, so the result does not depend on the grouping).
    fn apply_block(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>) {
        use rayon::prelude::*;
        let b = rhs.ncols();
        self.applications.fetch_add(b, Ordering::Relaxed);
        // fixed groups of 4 columns (not one per thread): the solve kernels' rounding depends
        // on the number of columns per call, the result must not depend on the thread count
        let mut out = out;
        out.copy_from(rhs);
        let per = 4;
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

/// Rayleigh quotient and M-normalisation of `x` in place; returns `xᵀLx / xᵀMx`.
fn rayleigh_normalise(l: &Csc, m: &MassRep, x: &mut [f64]) -> Result<f64, LinalgError> {
    let n = x.len();
    let mut t = vec![0.0; n];
    m.mul(x, &mut t);
    let xm: f64 = x.iter().zip(&t).map(|(a, b)| a * b).sum();
    l.mul(x, &mut t);
    let xl: f64 = x.iter().zip(&t).map(|(a, b)| a * b).sum();
    if !(xm > 0.0 && xm.is_finite() && xl.is_finite()) {
        return Err(LinalgError::NonFinite(format!("an eigenvector has M-norm² {xm} and energy {xl}")));
    }
    let s = 1.0 / xm.sqrt();
    x.iter_mut().for_each(|v| *v *= s);
    Ok(xl / xm)
}

/// The `k` smallest eigenpairs of `L φ = λ M φ` (see the module documentation for the
/// method). `L` must be symmetric (both triangles stored) and positive semi-definite, `M`
/// positive definite. Errors: non-square or mismatched dimensions, non-finite or asymmetric
/// entries, a mass that is not positive, `L + σM` not positive definite (`L` indefinite), or
/// fewer than `k` pairs converged within [`EigenOptions::max_restarts`]
/// ([`LinalgError::Solver`]). `k` is capped at `n`.
pub fn smallest_eigenpairs(
    l: &SparseColMat<usize, f64>,
    mass: Mass<'_>,
    k: usize,
    opts: &EigenOptions,
) -> Result<EigenPairs, LinalgError> {
    let (lc, mrep) = validate(l, &mass)?;
    let n = lc.n;
    let k = k.min(n);
    if k == 0 {
        return Ok(EigenPairs {
            values: vec![],
            vectors: vec![],
            next_value: None,
            shift: 0.0,
            method: EigenMethod::Dense,
            operator_applications: 0,
            restarts: 0,
            converged: 0,
            factor_nnz: 0,
            factor_seconds: 0.0,
            solve_seconds: 0.0,
            inertia_seconds: 0.0,
            inertia_count: None,
            deflations: 0,
            phases: EigenPhases::default(),
            threads: 1,
        });
    }
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(LinalgError::Solver(format!("tolerance must be positive and finite, got {}", opts.tol)));
    }
    let guard = opts.guard.unwrap_or((k / 5).max(8));
    let want = (k + guard).min(n);
    let max_dim = (2 * want).max(64);
    let mut out = if n <= opts.dense_below || max_dim + 40 >= n {
        dense_pairs(&lc, &mrep, want)?
    } else {
        if opts.threads == 0 {
            lanczos_pairs(&lc, &mrep, k, want, opts)?
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(opts.threads)
                .build()
                .map_err(|e| LinalgError::Solver(format!("could not start {} threads: {e}", opts.threads)))?;
            pool.install(|| lanczos_pairs(&lc, &mrep, k, want, opts))?
        }
    };
    if opts.inertia_check && out.method == EigenMethod::Dense {
        let t0 = std::time::Instant::now();
        out.inertia_count = inertia_for(&out.values, k, &lc, &mrep)?;
        out.inertia_seconds = t0.elapsed().as_secs_f64();
    }
    out.next_value = out.values.get(k).copied();
    out.values.truncate(k);
    out.vectors.truncate(k);
    if out.converged < k {
        return Err(LinalgError::Solver(format!(
            "only {} of {k} eigenpairs converged within {} restarts (tol {:e}); raise max_restarts or tol",
            out.converged, opts.max_restarts, opts.tol
        )));
    }
    Ok(out)
}

/// The inertia count at `tau` in the widest relative gap at or after the `k`-th of the
/// (ascending, converged) `values`: the count below `tau` must equal the number of values
/// below it. `None` when there is no gap.
fn inertia_for(values: &[f64], k: usize, lc: &Csc, mrep: &MassRep) -> Result<Option<InertiaCount>, LinalgError> {
    if k == 0 || values.len() <= k {
        return Ok(None);
    }
    let mut best: Option<(usize, f64)> = None;
    for j in (k - 1)..(values.len() - 1) {
        let g = (values[j + 1] - values[j]) / values[j + 1].abs().max(f64::MIN_POSITIVE);
        if g > 0.0 && best.is_none_or(|(_, bg)| g > bg) {
            best = Some((j, g));
        }
    }
    match best {
        Some((j, _)) => {
            let mut ic = inertia_below(lc, mrep, 0.5 * (values[j] + values[j + 1]))?;
            ic.expected = j + 1;
            Ok(Some(ic))
        }
        None => Ok(None),
    }
}

fn lanczos_pairs(lc: &Csc, mrep: &MassRep, k: usize, want: usize, opts: &EigenOptions) -> Result<EigenPairs, LinalgError> {
    let n = lc.n;
    let t0 = std::time::Instant::now();
    let trace_l: f64 = lc.diag().iter().sum();
    let sigma = match opts.shift {
        Some(s) if s.is_finite() && s > 0.0 => s,
        Some(s) => return Err(LinalgError::Solver(format!("shift must be positive and finite, got {s}"))),
        None => default_shift(trace_l, mrep.trace(n), n),
    };
    let a = shifted(lc, mrep, sigma)?;
    let factor = Factor::new(&a)?;
    let factor_seconds = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let op = ShiftInvert { factor: &factor, mass: mrep, applications: AtomicUsize::new(0), solve_ns: AtomicU64::new(0), mass_ns: AtomicU64::new(0) };
    let mut phases = EigenPhases::default();
    let bs = opts.block.clamp(1, 16);
    let max_dim = (2 * want).max(want + 32);
    let (theta, y, mut converged, mut restarts) =
        thick_restart_lanczos(&op, n, want, max_dim, bs, opts.tol, opts.max_restarts, opts.seed, None, &mut phases)?;
    let mut ys = y;
    let mut pairs: Vec<(f64, Vec<f64>)> = Vec::with_capacity(want);
    let to_x = |ycols: &Mat<f64>, c0: usize, pairs: &mut Vec<(f64, Vec<f64>)>| -> Result<(), LinalgError> {
        use rayon::prelude::*;
        let xs = factor.back_block(ycols.as_ref().get(.., c0..));
        let got: Vec<Result<(f64, Vec<f64>), LinalgError>> = xs
            .into_par_iter()
            .map(|mut x| rayleigh_normalise(lc, mrep, &mut x).map(|lam| (lam, x)))
            .collect();
        for g in got {
            pairs.push(g?);
        }
        Ok(())
    };
    let tb = std::time::Instant::now();
    to_x(&ys, 0, &mut pairs)?;
    phases.back_transform += tb.elapsed().as_secs_f64();
    let _ = theta;
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let solve_seconds_first = t1.elapsed().as_secs_f64();
    // completeness by Sylvester inertia; a missed member of a cluster is recovered by a
    // Lanczos run deflated against every vector found so far (at most 3 rounds)
    let mut inertia_count = None;
    let mut inertia_seconds = 0.0;
    let mut deflations = 0usize;
    if opts.inertia_check {
        loop {
            let ti = std::time::Instant::now();
            let vals: Vec<f64> = pairs.iter().map(|p| p.0).collect();
            let ic = inertia_for(&vals, k, lc, mrep)?;
            inertia_seconds += ti.elapsed().as_secs_f64();
            inertia_count = ic;
            let Some(c) = ic else { break };
            if c.below <= c.expected || deflations >= 3 {
                break;
            }
            deflations += 1;
            let missing = c.below - c.expected;
            let want2 = (missing + 2).min(n - ys.ncols() - 1);
            if want2 == 0 {
                break;
            }
            let m2 = (2 * want2).max(want2 + 32);
            let (_, y2, conv2, r2) = thick_restart_lanczos(
                &op,
                n,
                want2,
                m2,
                bs,
                opts.tol,
                opts.max_restarts,
                opts.seed.wrapping_add(deflations as u64),
                Some(ys.as_ref()),
                &mut phases,
            )?;
            restarts += r2;
            converged += conv2.min(want2);
            let c0 = ys.ncols();
            let mut merged = Mat::<f64>::zeros(n, c0 + y2.ncols());
            merged.as_mut().get_mut(.., 0..c0).copy_from(ys.as_ref());
            merged.as_mut().get_mut(.., c0..).copy_from(y2.as_ref());
            ys = merged;
            let tb = std::time::Instant::now();
            to_x(&ys, c0, &mut pairs)?;
            phases.back_transform += tb.elapsed().as_secs_f64();
            pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
    }
    let solve_seconds = t1.elapsed().as_secs_f64() - inertia_seconds;
    let _ = solve_seconds_first;
    let (values, vectors): (Vec<f64>, Vec<Vec<f64>>) = pairs.into_iter().unzip();
    Ok(EigenPairs {
        values,
        vectors,
        next_value: None,
        shift: sigma,
        method: EigenMethod::ShiftInvertLanczos,
        operator_applications: op.applications.load(Ordering::Relaxed),
        restarts,
        converged,
        factor_nnz: factor.values.len(),
        factor_seconds,
        solve_seconds,
        inertia_seconds,
        inertia_count,
        deflations,
        phases: EigenPhases {
            solves: op.solve_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            mass: op.mass_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            ..phases
        },
        threads: rayon::current_num_threads(),
    })
}


/// Rows per chunk of the row-parallel dense kernels for an `n × p` by `p × q` (or `pᵀ q`)
/// product: about `2²¹ / (p·q)` rows (at least 2048), so narrow products run as one chunk and
/// wide ones split for the threads. The chunking depends on the shapes only, never on the
/// number of threads, so every rounding (and the result) is bit-identical for any thread count.
fn row_chunk(p: usize, q: usize) -> usize {
    ((1usize << 21) / (p * q).max(1)).max(2048)
}

/// `aᵀ b` (`a`: `n × p`, `b`: `n × q`), summed over fixed row chunks in chunk order.
fn gram_tn(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    use faer::linalg::matmul::matmul;
    use faer::Accum;
    use rayon::prelude::*;
    let (p, q) = (a.ncols(), b.ncols());
    let parts: Vec<Mat<f64>> = a
        .par_row_chunks(row_chunk(p, q))
        .zip(b.par_row_chunks(row_chunk(p, q)))
        .map(|(ac, bc)| {
            let mut g = Mat::<f64>::zeros(p, q);
            matmul(g.as_mut(), Accum::Replace, ac.transpose(), bc, 1.0, Par::Seq);
            g
        })
        .collect();
    let mut g = Mat::<f64>::zeros(p, q);
    for part in &parts {
        g += part;
    }
    g
}

/// `w ← w + alpha · a h` (`accumulate`) or `w ← alpha · a h`, row chunks in parallel.
fn mul_rows(w: MatMut<'_, f64>, a: MatRef<'_, f64>, h: MatRef<'_, f64>, alpha: f64, accumulate: bool) {
    use faer::linalg::matmul::matmul;
    use faer::Accum;
    use rayon::prelude::*;
    let acc = if accumulate { Accum::Add } else { Accum::Replace };
    let rows = row_chunk(a.ncols(), w.ncols());
    w.par_row_chunks_mut(rows).zip(a.par_row_chunks(rows)).for_each(|(wc, ac)| {
        matmul(wc, acc, ac, h, alpha, Par::Seq);
    });
}

/// One classical Gram–Schmidt pass against the orthonormal columns of `basis`:
/// `w ← w − B (Bᵀ w)`, returning `Bᵀ w`.
fn project_out(w: MatMut<'_, f64>, basis: MatRef<'_, f64>) -> Mat<f64> {
    let h = gram_tn(basis, w.as_ref());
    mul_rows(w, basis, h.as_ref(), -1.0, true);
    h
}

/// Block thick-restart Lanczos (Wu & Simon 2000, with blocks of `bs` vectors) with full
/// reorthogonalisation (two passes of block classical Gram–Schmidt, as ARPACK's DGKS step) for
/// the `want` largest eigenvalues of the symmetric positive definite operator `op`
/// (dimension `n`), subspace dimension about `m`.
///
/// After the basis `V` (`m` columns) is built, `K V = V T + V₊ R Eᵀ` with `T = Vᵀ K V`
/// symmetric (computed from the Gram–Schmidt coefficients), `V₊` the next block and `R` its
/// `bs × bs` triangular coupling; the Ritz pairs `(θ_i, V y_i)` of `T` have residual
/// `‖R y_i[last bs rows]‖`. A pair counts as converged when that residual is at most
/// `tol · θ_i`. If the `want` largest have not all converged, the best `p ≥ want` Ritz vectors
/// are kept, `T` becomes `diag(θ)` (its border is recomputed by the next step's projection),
/// `V₊` moves to columns `p..p+bs` and the iteration continues. A rank-deficient block (an
/// invariant subspace) is completed with random vectors orthogonal to the basis, so the
/// other members of a multiple eigenvalue can still enter. Vectors in `locked` are projected
/// out of every block (deflation).
///
/// Returns `(θ descending, Ritz vectors n × want, converged count, restarts)`. faer's own
/// `partial_self_adjoint_eigen` (0.24.4) is not used: its locking step overwrites a retained
/// Ritz vector with a locked one when a converged pair follows an unconverged one (it
/// duplicated eigenvectors of clustered eigenvalues in our tests), and it is single-vector.
/// Orthonormalise the columns of `w` by Cholesky QR twice (`G = wᵀw = L Lᵀ`, `w ← w L⁻ᵀ`,
/// twice: two Gram matrices and two triangular updates instead of column-by-column
/// Gram–Schmidt; the second pass restores orthogonality to rounding while
/// `cond(w) ≲ 1/√ε`). Returns the upper triangular `R` with `w_in = w_out R`, or `None`
/// (and `w` unchanged) when a pivot ratio `min L_ii / max L_ii` falls below `1e-6` or the
/// block is below `1e-13 · scale` (numerically rank deficient: the caller's column-wise path
/// handles it).
fn chol_qr2(w: &mut Mat<f64>, scale: f64) -> Option<Mat<f64>> {
    let b = w.ncols();
    let n = w.nrows();
    let mut rtot = Mat::<f64>::identity(b, b);
    let mut cur = w.clone();
    for _ in 0..2 {
        let g = gram_tn(cur.as_ref(), cur.as_ref());
        let llt = g.llt(Side::Lower).ok()?;
        let l = llt.L().to_owned();
        let diag: Vec<f64> = (0..b).map(|i| l[(i, i)]).collect();
        let dmax = diag.iter().cloned().fold(0.0f64, f64::max);
        let dmin = diag.iter().cloned().fold(f64::INFINITY, f64::min);
        if !(dmax.is_finite() && dmin > 1e-6 * dmax && dmin > 1e-13 * scale) {
            return None;
        }
        let mut rinv = Mat::<f64>::identity(b, b);
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), rinv.as_mut(), Par::Seq);
        let mut next = Mat::<f64>::zeros(n, b);
        mul_rows(next.as_mut(), cur.as_ref(), rinv.as_ref(), 1.0, false);
        cur = next;
        rtot = l.transpose() * &rtot;
    }
    *w = cur;
    Some(rtot)
}

#[allow(clippy::too_many_arguments)]
fn thick_restart_lanczos(
    op: &ShiftInvert<'_>,
    n: usize,
    want: usize,
    m: usize,
    bs: usize,
    tol: f64,
    max_restarts: usize,
    seed: u64,
    locked: Option<MatRef<'_, f64>>,
    phases: &mut EigenPhases,
) -> Result<(Vec<f64>, Mat<f64>, usize, usize), LinalgError> {
    let nlocked = locked.map(|l| l.ncols()).unwrap_or(0);
    let avail = n.saturating_sub(nlocked);
    // the subspace: a multiple of bs above want, leaving room for the next block
    let bs = bs.max(1).min(avail.saturating_sub(want) / 3).max(1);
    let mut m = m.max(want + 2 * bs);
    m = m.div_ceil(bs) * bs;
    while m + bs > avail && m > want + bs {
        m -= bs;
    }
    if m + bs > avail || m <= want {
        return Err(LinalgError::Solver(format!("the Lanczos subspace ({m} + {bs}) does not fit dimension {avail}: use the dense path")));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut v = Mat::<f64>::zeros(n, m + bs);
    let mut t = Mat::<f64>::zeros(m, m);
    let mut w = Mat::<f64>::zeros(n, bs);
    let mut h = Mat::<f64>::zeros(m + bs, bs);
    let mut r_last = Mat::<f64>::zeros(bs, bs);
    let deflate = |w: MatMut<'_, f64>| {
        if let Some(lk) = locked {
            let mut w = w;
            for _ in 0..2 {
                project_out(w.rb_mut(), lk);
            }
        }
    };
    // orthonormalise the columns of w against v[:, 0..cols] (block classical Gram-Schmidt,
    // a second pass where the first cancelled: DGKS) and among themselves (classical
    // Gram-Schmidt with reorthogonalisation, column by column); returns R (w = V h + Q R);
    // rank-deficient columns are replaced by random vectors with zero coupling
    let mut theta_scale = 0.0f64;
    let orthonormalise = |w: &mut Mat<f64>, v: &Mat<f64>, cols: usize, local_from: usize, rng: &mut rand_chacha::ChaCha8Rng, hsum: Option<&mut Mat<f64>>, theta_scale: f64| -> Result<Mat<f64>, LinalgError> {
        let b = w.ncols();
        let mut hs = Mat::<f64>::zeros(cols, b);
        if cols > 0 {
            let basis = v.as_ref().get(.., 0..cols);
            let norms = |w: &Mat<f64>| -> Vec<f64> { (0..b).map(|c| w.col(c).norm_l2()).collect() };
            let mut before = norms(w);
            if local_from > 0 {
                // the three-term part: in exact arithmetic K v_j only couples to the blocks
                // v_{j-1}, v_j (local_from..cols); the full pass below then removes what
                // rounding left along the rest of the basis
                let hh = project_out(w.as_mut(), v.as_ref().get(.., local_from..cols));
                let mut sub = hs.as_mut().get_mut(local_from..cols, ..);
                sub += &hh;
                before = norms(w);
            }
            for pass in 0..2 {
                if pass == 1 {
                    // DGKS: a second full pass only where the first one cancelled (norm
                    // dropped below 1/sqrt(2) of what it was), as ARPACK's dsaitr does
                    let cancelled = (0..b).any(|c| w.col(c).norm_l2() < std::f64::consts::FRAC_1_SQRT_2 * before[c]);
                    if !cancelled {
                        break;
                    }
                    before = norms(w);
                }
                let hh = project_out(w.as_mut(), basis);
                hs += &hh;
            }
        }
        if let Some(hsum) = hsum {
            hsum.as_mut().get_mut(0..cols, 0..b).copy_from(hs.as_ref());
        }
        // the block among itself: Cholesky QR twice (CholQR2), while the block is well
        // conditioned; otherwise (near rank deficiency) column-wise Gram-Schmidt below, which
        // completes a deficient block with random directions
        if let Some(r) = chol_qr2(w, theta_scale) {
            return Ok(r);
        }
        let mut r = Mat::<f64>::zeros(b, b);
        for c in 0..b {
            let before = w.col(c).norm_l2();
            if c > 0 {
                let (prev, mut cur) = w.as_mut().split_at_col_mut(c);
                let prev = prev.as_ref();
                for _ in 0..2 {
                    let d = project_out(cur.rb_mut().get_mut(.., 0..1), prev);
                    for c2 in 0..c {
                        r[(c2, c)] += d[(c2, 0)];
                    }
                }
            }
            let mut nc = w.col(c).norm_l2();
            if !nc.is_finite() {
                return Err(LinalgError::NonFinite("the Lanczos block overflowed".into()));
            }
            if nc <= 1e-13 * theta_scale.max(before).max(f64::MIN_POSITIVE) {
                // rank deficiency: a random direction orthogonal to everything so far
                let mut one = Mat::<f64>::from_fn(n, 1, |_, _| rng.random::<f64>() - 0.5);
                deflate(one.as_mut());
                for _ in 0..2 {
                    if cols > 0 {
                        project_out(one.as_mut(), v.as_ref().get(.., 0..cols));
                    }
                    if c > 0 {
                        project_out(one.as_mut(), w.as_ref().get(.., 0..c));
                    }
                }
                nc = one.col(0).norm_l2();
                if !(nc > 0.0) {
                    return Err(LinalgError::Solver("Lanczos could not extend the basis".into()));
                }
                let inv = 1.0 / nc;
                w.col_mut(c).copy_from(one.col(0));
                w.col_mut(c).iter_mut().for_each(|x| *x *= inv);
                for c2 in 0..b {
                    r[(c2, c)] = 0.0;
                }
                continue;
            }
            r[(c, c)] = nc;
            let inv = 1.0 / nc;
            w.col_mut(c).iter_mut().for_each(|x| *x *= inv);
        }
        Ok(r)
    };
    for c in 0..bs {
        for i in 0..n {
            w[(i, c)] = rng.random::<f64>() - 0.5;
        }
    }
    deflate(w.as_mut());
    orthonormalise(&mut w, &v, 0, 0, &mut rng, None, 0.0)?;
    v.as_mut().get_mut(.., 0..bs).copy_from(w.as_ref());
    let mut j0 = 0usize;
    let mut restarts = 0usize;
    loop {
        let mut j = j0;
        while j < m {
            op.apply_block(w.as_mut(), v.as_ref().get(.., j..j + bs));
            let to = std::time::Instant::now();
            deflate(w.as_mut());
            // the first block of a cycle couples to the whole basis (the thick restart's arrowhead)
            let local_from = if j == j0 { 0 } else { j - bs };
            let r = orthonormalise(&mut w, &v, j + bs, local_from, &mut rng, Some(&mut h), theta_scale)?;
            phases.orthogonalisation += to.elapsed().as_secs_f64();
            for c in 0..bs {
                for i in 0..j + bs {
                    t[(i, j + c)] = h[(i, c)];
                }
                theta_scale = theta_scale.max(h[(j + c, c)].abs());
            }
            v.as_mut().get_mut(.., j + bs..j + 2 * bs).copy_from(w.as_ref());
            r_last = r;
            j += bs;
        }
        let trr = std::time::Instant::now();
        let ts = Mat::<f64>::from_fn(m, m, |i, k| if i <= k { t[(i, k)] } else { t[(k, i)] });
        let evd = ts
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| LinalgError::Solver(format!("projected eigenproblem failed: {e:?}")))?;
        let s = evd.S();
        let u = evd.U();
        let mut idx: Vec<usize> = (0..m).collect();
        idx.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
        let res: Vec<f64> = idx
            .iter()
            .map(|&c| {
                let mut acc = 0.0;
                for a in 0..bs {
                    let mut x = 0.0;
                    for b2 in 0..bs {
                        x += r_last[(a, b2)] * u[(m - bs + b2, c)];
                    }
                    acc += x * x;
                }
                acc.sqrt()
            })
            .collect();
        let conv = (0..want).take_while(|&i| res[i] <= tol * s[idx[i]].abs()).count();
        phases.rayleigh_ritz += trr.elapsed().as_secs_f64();
        if conv >= want || restarts >= max_restarts {
            let tb = std::time::Instant::now();
            let yk = Mat::<f64>::from_fn(m, want, |r, c| u[(r, idx[c])]);
            let mut x = Mat::<f64>::zeros(n, want);
            mul_rows(x.as_mut(), v.as_ref().get(.., 0..m), yk.as_ref(), 1.0, false);
            let theta: Vec<f64> = (0..want).map(|c| s[idx[c]]).collect();
            phases.back_transform += tb.elapsed().as_secs_f64();
            return Ok((theta, x, conv, restarts));
        }
        let tr = std::time::Instant::now();
        restarts += 1;
        // keep p Ritz vectors, m - p a multiple of bs, p >= want
        let mut p = m - bs * (m - want).div_ceil(2 * bs);
        if p < want {
            p = want;
        }
        while (m - p) % bs != 0 {
            p -= 1;
        }
        if p < want.min(m - bs) {
            p = m - bs;
        }
        let yp = Mat::<f64>::from_fn(m, p, |r, c| u[(r, idx[c])]);
        let mut vp = Mat::<f64>::zeros(n, p);
        mul_rows(vp.as_mut(), v.as_ref().get(.., 0..m), yp.as_ref(), 1.0, false);
        v.as_mut().get_mut(.., 0..p).copy_from(vp.as_ref());
        let next = v.as_ref().get(.., m..m + bs).to_owned();
        v.as_mut().get_mut(.., p..p + bs).copy_from(next.as_ref());
        t.fill(0.0);
        for c in 0..p {
            t[(c, c)] = s[idx[c]];
        }
        phases.restarts += tr.elapsed().as_secs_f64();
        j0 = p;
    }
}

/// Dense generalized eigensolver: `M = R Rᵀ` (Cholesky), `B = R⁻¹ L R⁻ᵀ`, `B y = λ y`,
/// `x = R⁻ᵀ y`. Returns the `want` smallest pairs.
fn dense_pairs(lc: &Csc, mrep: &MassRep, want: usize) -> Result<EigenPairs, LinalgError> {
    let n = lc.n;
    let t0 = std::time::Instant::now();
    let mut ld = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for p in lc.cp[j]..lc.cp[j + 1] {
            ld[(lc.ri[p], j)] += lc.va[p];
        }
    }
    let mut md = Mat::<f64>::zeros(n, n);
    for (i, j, v) in mrep.triplets(n) {
        md[(i, j)] += v;
    }
    let llt = md
        .llt(Side::Lower)
        .map_err(|e| LinalgError::NotPositiveDefinite(format!("mass matrix: {e:?}")))?;
    let r = llt.L().to_owned();
    // B = R⁻¹ L R⁻ᵀ: solve R X = L, then R Bᵀ = Xᵀ
    let mut x = ld.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(r.as_ref(), x.as_mut(), Par::Seq);
    let mut b = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(r.as_ref(), b.as_mut(), Par::Seq);
    // symmetrise rounding
    let bs = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (b[(i, j)] + b[(j, i)]));
    let evd = bs
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| LinalgError::Solver(format!("dense eigendecomposition failed: {e:?}")))?;
    let s = evd.S();
    let u = evd.U();
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| s[a].total_cmp(&s[b]));
    let mut y = Mat::<f64>::from_fn(n, want, |i, c| u[(i, idx[c])]);
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(r.transpose(), y.as_mut(), Par::Seq);
    let mut pairs = Vec::with_capacity(want);
    for c in 0..want {
        let mut xv: Vec<f64> = (0..n).map(|i| y[(i, c)]).collect();
        let lam = rayleigh_normalise(lc, mrep, &mut xv)?;
        pairs.push((lam, xv));
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (values, vectors): (Vec<f64>, Vec<Vec<f64>>) = pairs.into_iter().unzip();
    Ok(EigenPairs {
        values,
        vectors,
        next_value: None,
        shift: 0.0,
        method: EigenMethod::Dense,
        operator_applications: 0,
        restarts: 0,
        converged: want,
        factor_nnz: 0,
        factor_seconds: 0.0,
        solve_seconds: t0.elapsed().as_secs_f64(),
        inertia_seconds: 0.0,
        inertia_count: None,
        deflations: 0,
        phases: EigenPhases::default(),
        threads: 1,
    })
}

/// Sylvester's law of inertia: the number of eigenvalues of `L φ = λ M φ` below `tau` equals
/// the number of negative pivots of any congruence `L − τM = P ᵀ X D Xᵀ P`; computed with
/// faer's sparse `L D Lᵀ` (no pivoting, no dynamic regularisation) on the AMD ordering.
pub fn inertia_below_pencil(l: &SparseColMat<usize, f64>, mass: Mass<'_>, tau: f64) -> Result<InertiaCount, LinalgError> {
    let (lc, mrep) = validate(l, &mass)?;
    inertia_below(&lc, &mrep, tau)
}

fn inertia_below(lc: &Csc, mrep: &MassRep, tau: f64) -> Result<InertiaCount, LinalgError> {
    let n = lc.n;
    let a = shifted(lc, mrep, -tau)?;
    let symbolic = factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default())
        .map_err(|e| LinalgError::Solver(format!("symbolic LDLT failed: {e:?}")))?;
    let mut values = vec![0.0; symbolic.len_val()];
    let req = symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default());
    let mut buf = MemBuffer::try_new(req).map_err(|_| LinalgError::Solver("out of memory for the LDLT workspace".into()))?;
    symbolic
        .factorize_numeric_ldlt::<f64>(
            &mut values,
            a.as_ref(),
            Side::Lower,
            LdltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|e| LinalgError::Solver(format!("LDLT of L - tau M failed: {e:?}")))?;
    // the pivots D, in elimination order
    let mut d = Vec::with_capacity(n);
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = SparseColMatRef::<'_, usize, f64>::new(s.factor(), &values);
            for j in 0..n {
                let rows = f.row_idx_of_col_raw(j);
                let vals = f.val_of_col(j);
                let pos = rows.iter().position(|&r| r == j).ok_or_else(|| LinalgError::Solver(format!("no pivot in column {j}")))?;
                d.push(vals[pos]);
            }
            let _ = simplicial::SimplicialLdltRef::<'_, usize, f64>::new(s, &values);
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let f = supernodal::SupernodalLdltRef::<'_, usize, f64>::new(s, &values);
            for sn in 0..s.n_supernodes() {
                let node = f.supernode(sn);
                let m = node.val();
                for c in 0..m.ncols() {
                    d.push(m[(c, c)]);
                }
            }
        }
    }
    if d.len() != n || d.iter().any(|v| !v.is_finite()) {
        return Err(LinalgError::Solver(format!("LDLT of L - tau M gave {} pivots (n = {n}) or a non-finite pivot", d.len())));
    }
    // diagonal of A in elimination order, for the relative pivot size
    let adiag = {
        let mut ad = vec![0.0; n];
        let diag_l = lc.diag();
        let diag_m = match mrep {
            MassRep::Identity => vec![1.0; n],
            MassRep::Diagonal(m) => m.clone(),
            MassRep::Sparse(m) => m.diag(),
        };
        let orig: Vec<f64> = (0..n).map(|i| (diag_l[i] - tau * diag_m[i]).abs().max(tau.abs() * diag_m[i])).collect();
        match symbolic.perm() {
            Some(p) => {
                let fwd = p.arrays().0;
                for i in 0..n {
                    ad[i] = orig[fwd[i]];
                }
            }
            None => ad.copy_from_slice(&orig),
        }
        ad
    };
    let below = d.iter().filter(|v| **v < 0.0).count();
    let min_rel = d.iter().zip(&adiag).map(|(p, a)| if *a > 0.0 { p.abs() / a } else { p.abs() }).fold(f64::INFINITY, f64::min);
    Ok(InertiaCount { threshold: tau, below, min_relative_pivot: min_rel, expected: 0 })
}

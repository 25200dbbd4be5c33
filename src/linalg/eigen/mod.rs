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
//! detected rather than assumed away. The `L D Lᵀ` reuses the symbolic analysis (ordering,
//! supernodes) of the Cholesky factor of `L + σM` when `L − τM` has the same pattern (always,
//! unless an entry cancels to zero; then it runs its own).
//!
//! # Layout
//! `pencil.rs` (validation, the matrices as held, `L + sM`, Rayleigh quotients), `operator.rs`
//! (the Cholesky factor and `K`), `interleaved.rs` (its triangular sweeps), `lanczos.rs` (the block thick-restart iteration and its dense
//! kernels), `inertia.rs` (the Sylvester count), `dense.rs` (small problems); this file holds
//! the public types and the driver [`smallest_eigenpairs`].
//!
//! # Cost and threads
//! Per block step: one application of `K` (the two triangular solves on the block: for a
//! column-compressed copy of `R` made once after the factorization, with the four columns
//! interleaved (`interleaved.rs`: one sweep of the factor per four columns, one 32-byte row of
//! the block per stored entry, instead of faer's supernodal solve calling the dense kernels once
//! per small supernode; groups of 4 columns), a local Gram–Schmidt pass
//! against the two blocks the three-term recurrence couples (the whole basis for the first
//! block after a restart), one Gram product `Vᵀw` with the whole basis that measures what
//! rounding left (the classical Gram–Schmidt update runs only when an overlap of the
//! orthonormalised block exceeds `1e-12`, and then only against the basis vectors whose overlap
//! exceeds `0.5e-12`; a DGKS second pass where it cancelled), and Cholesky QR twice
//! within the block. The dense products run over row chunks whose size depends on the shapes
//! only, summed in chunk order, so the result is bit-identical for any number of threads
//! ([`EigenOptions::threads`]); [`EigenPairs::phases`] times each part and counts the
//! reorthogonalisation paths. The first inertia count starts beside the last Lanczos cycles (at
//! the first restart where every wanted Ritz residual is below `1e-2`; kept only if its
//! threshold lies in the gap the final values place it in), else beside the back-transformation;
//! only the pairs converged to `tol` are back-transformed (the guards keep their Ritz values).
//!
//! Small problems (`n ≤` [`EigenOptions::dense_below`]) are solved densely (faer's
//! self-adjoint eigendecomposition of `R_M⁻¹ L R_M⁻ᵀ`, `M = R_M R_Mᵀ`).
use super::LinalgError;
use faer::sparse::SparseColMat;
use faer::Mat;
use std::sync::atomic::Ordering;

mod dense;
mod inertia;
mod interleaved;
mod lanczos;
mod operator;
mod pencil;

pub use inertia::inertia_below_pencil;
use dense::dense_pairs;
use inertia::inertia_below_reusing;
use lanczos::thick_restart_lanczos;
use operator::{Factor, ShiftInvert};
use pencil::{rayleigh_normalise, shifted, validate, Csc, MassRep};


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
    /// give the gap after the `k`-th eigenvalue). `None`: `max(8, k/5)`. The guard pairs are
    /// converged to `√tol` (at most `1e-4`) instead of `tol`, except any within `1e-3`
    /// (relative, in `θ`) of the `k`-th, so a cluster split by `k` is converged whole; on the 28k
    /// torus this takes 184 operator applications (2 restarts) instead of 216 (3).
    /// Their Rayleigh quotients (upper bounds of the eigenvalues) place the inertia threshold: a
    /// poor guard can only make the count exceed the computed pairs (a recovery run), never
    /// certify a missing one.
    pub guard: Option<usize>,
    /// Solve densely when `n` is at most this (and always when the Lanczos subspace would not
    /// be smaller than `n`).
    pub dense_below: usize,
    /// Block size of the Lanczos iteration (1 to 16): each step applies the operator to this
    /// many vectors at once, so the triangular solves read the Cholesky factor once per block
    /// and the reorthogonalisation runs as matrix–matrix products; a block also starts every
    /// cluster of up to this multiplicity directly (larger clusters are completed by the
    /// inertia-driven deflation). Default 4: on the 28k torus (k = 50) blocks of 4 need 184
    /// operator applications, blocks of 8 248 (before the looser guards: 216, 312, and blocks of
    /// 12 408), which outweighs the cheaper per-column solves of larger blocks (measured: blocks
    /// of 8 in one solve call per block, Lanczos 3.2-4.0 s vs 3.2-3.4 s, load average 7).
    pub block: usize,
    /// Run the inertia count of [`EigenPairs::inertia_count`] (one extra `L D Lᵀ`
    /// factorization).
    pub inertia_check: bool,
    /// The largest overlap `|vᵢᵀ qⱼ|` of a new (orthonormalised) Lanczos block with the basis
    /// that is left in it (measured every step by the Gram product `Vᵀw`): a block within it
    /// skips the update, and an update projects out only the basis vectors with an overlap above
    /// half of it. Default `1e-12` (keeps the returned vectors M-orthonormal to about `1e-10`
    /// in the worst case, `m · 1e-12`); larger values trade orthogonality for fewer passes over
    /// the basis, and the `eigen_m_orthonormality` gate (`1e-8`) catches what is lost (`1.0`
    /// never reorthogonalises beyond the three-term pass: duplicated pairs).
    pub reorth_overlap: f64,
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
            reorth_overlap: lanczos::REORTH_OVERLAP,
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
    /// Blocks whose overlap with the basis after the local (three-term) pass was already within
    /// rounding (`1e-12` per basis vector, measured by one Gram product): no full
    /// Gram–Schmidt pass.
    pub reorth_skipped: usize,
    /// Blocks that needed the full block Gram–Schmidt pass against the basis.
    pub reorth_full: usize,
    /// Blocks that needed a second full pass (DGKS: the first one cancelled).
    pub reorth_second: usize,
    /// Basis vectors the updated blocks were projected against (only those with an overlap
    /// above `0.5e-12`), summed over the blocks of [`EigenPhases::reorth_full`].
    pub reorth_columns: usize,
    /// The basis sizes at those blocks, summed (the columns full updates would have streamed).
    pub reorth_columns_possible: usize,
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
    /// Shares of the triangular sweeps' stored entries in the serial top part and in the
    /// heaviest of the elimination-tree bins run in parallel (`interleaved.rs`; `(0, 0)` on
    /// the dense path or without the 32-bit copy of the factor).
    pub sweep_split: (f64, f64),
    /// Seconds in the (symbolic + numeric) factorization.
    pub factor_seconds: f64,
    /// Seconds in the Lanczos iteration (or the dense eigendecomposition) and the Rayleigh
    /// quotients.
    pub solve_seconds: f64,
    /// Seconds in the inertia counts outside [`EigenPairs::solve_seconds`] (the dense path's
    /// count, and those after a deflated recovery run); the first count of the Lanczos path runs
    /// beside the back-transformation, inside `solve_seconds` (its own duration:
    /// [`EigenPairs::inertia_overlapped_seconds`]).
    pub inertia_seconds: f64,
    /// Seconds of the inertia count that ran beside the back-transformation (inside
    /// `solve_seconds`, on the other thread; 0 on the dense path).
    pub inertia_overlapped_seconds: f64,
    /// Whether the inertia count in [`EigenPairs::inertia_count`] is the one started beside the
    /// last Lanczos cycles (from the Ritz values at a restart; kept only when its threshold lies
    /// in the gap the final values place it in, at or after the `k`-th, and it equals the pairs
    /// found below it; otherwise the count is redone from the final values).
    pub inertia_early: bool,
    /// The inertia count, when [`EigenOptions::inertia_check`] was on and a gap existed.
    pub inertia_count: Option<InertiaCount>,
    /// Seconds per phase of the Lanczos iteration (their sum is about `solve_seconds`).
    pub phases: EigenPhases,
    /// Threads the Lanczos iteration ran on (1 on the dense path).
    pub threads: usize,
}

pub(super) fn dim_err(msg: String) -> LinalgError {
    LinalgError::Dimension(msg)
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
            sweep_split: (0.0, 0.0),
            factor_seconds: 0.0,
            solve_seconds: 0.0,
            inertia_seconds: 0.0,
            inertia_overlapped_seconds: 0.0,
            inertia_early: false,
            inertia_count: None,
            deflations: 0,
            phases: EigenPhases::default(),
            threads: 1,
        });
    }
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(LinalgError::Solver(format!("tolerance must be positive and finite, got {}", opts.tol)));
    }
    if !(opts.reorth_overlap.is_finite() && opts.reorth_overlap > 0.0) {
        return Err(LinalgError::Solver(format!("reorth_overlap must be positive and finite, got {}", opts.reorth_overlap)));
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
    inertia_for_reusing(values, k, lc, mrep, None)
}

/// The index `j ≥ k − 1` of the widest relative gap `(v[j+1] − v[j]) / |v[j+1]|` of the
/// ascending `values` (where the inertia threshold goes), `None` when there is none.
fn widest_gap(values: &[f64], k: usize) -> Option<usize> {
    if k == 0 || values.len() <= k {
        return None;
    }
    let mut best: Option<(usize, f64)> = None;
    for j in (k - 1)..(values.len() - 1) {
        let g = (values[j + 1] - values[j]) / values[j + 1].abs().max(f64::MIN_POSITIVE);
        if g > 0.0 && best.is_none_or(|(_, bg)| g > bg) {
            best = Some((j, g));
        }
    }
    best.map(|(j, _)| j)
}

/// As [`inertia_for`], reusing the factor's symbolic analysis where the patterns agree.
fn inertia_for_reusing(
    values: &[f64],
    k: usize,
    lc: &Csc,
    mrep: &MassRep,
    reuse: Option<(&faer::sparse::linalg::cholesky::SymbolicCholesky<usize>, &[usize], &[usize])>,
) -> Result<Option<InertiaCount>, LinalgError> {
    match widest_gap(values, k) {
        Some(j) => {
            let mut ic = inertia_below_reusing(lc, mrep, 0.5 * (values[j] + values[j + 1]), reuse)?;
            ic.expected = j + 1;
            Ok(Some(ic))
        }
        None => Ok(None),
    }
}

/// The largest relative Ritz residual of every wanted pair at which the first inertia count
/// starts beside the remaining Lanczos cycles: the Ritz values then err by about the residual
/// squared over the gap (1e-4 of a relative gap of 1e-2 at worst; on the 28k torus the second
/// restart, at 4.8e-4, starts it). A threshold placed from poor values costs only a recount.
const EARLY_INERTIA_RESIDUAL: f64 = 1e-2;

/// An inertia count, its seconds, and whether it was started early.
type Counted = (Result<Option<InertiaCount>, LinalgError>, f64, bool);

/// Spawn the inertia count at the threshold placed from the Ritz values `th` (of `K`) on the scope.
#[allow(clippy::too_many_arguments)]
fn spawn_count<'s>(
    s: &rayon::Scope<'s>,
    counted: &'s std::sync::Mutex<Option<Counted>>,
    th: &[f64],
    sigma: f64,
    k: usize,
    lc: &'s Csc,
    mrep: &'s MassRep,
    reuse: Option<(&'s faer::sparse::linalg::cholesky::SymbolicCholesky<usize>, &'s [usize], &'s [usize])>,
    early: bool,
) {
    let mut ritz: Vec<f64> = th.iter().map(|&t| 1.0 / t - sigma).collect();
    ritz.sort_by(f64::total_cmp);
    s.spawn(move |_| {
        let ti = std::time::Instant::now();
        let ic = inertia_for_reusing(&ritz, k, lc, mrep, reuse);
        if let Ok(mut g) = counted.lock() {
            *g = Some((ic, ti.elapsed().as_secs_f64(), early));
        }
    });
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
    // the pattern of L + σM, for the inertia count's reuse of the symbolic analysis
    let (a_cp, a_ri): (Vec<usize>, Vec<usize>) = {
        let ar = a.as_ref();
        let mut cp = Vec::with_capacity(n + 1);
        let mut ri = Vec::with_capacity(ar.compute_nnz());
        cp.push(0);
        for j in 0..n {
            ri.extend_from_slice(ar.row_idx_of_col_raw(j));
            cp.push(ri.len());
        }
        (cp, ri)
    };
    drop(a);
    let factor_seconds = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let op = ShiftInvert::new(&factor, mrep);
    let mut phases = EigenPhases::default();
    let bs = opts.block.clamp(1, 16);
    // subspace 2(k + guard): measured on the 28k torus (load average 7, one command) 184
    // operator applications and Lanczos 1.45-1.52 s; 100 columns: 200 and 1.62-2.01 s;
    // 140: 180 and 1.46-1.78 s
    let max_dim = (2 * want).max(want + 32);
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
    let reuse = Some((&factor.symbolic, a_cp.as_slice(), a_ri.as_slice()));
    // The first inertia count runs as a task beside the Lanczos iteration: it starts at the
    // first restart where every wanted Ritz pair has a relative residual of at most
    // EARLY_INERTIA_RESIDUAL (its Ritz value then errs by about the residual squared over the
    // gap, far less than the gap the threshold is placed in), so it runs while the iteration
    // finishes (on the thread the sequential triangular solves leave idle), or else beside the
    // back-transformation from the final Ritz values. The count is certain at any threshold; it
    // is used only if the threshold lies in the gap the final values place it in (the widest
    // relative gap at or after the k-th) and the count equals the computed pairs below it,
    // otherwise it is recounted at the threshold from the final values.
    let counted: std::sync::Mutex<Option<Counted>> = std::sync::Mutex::new(None);
    let mut run: Option<Result<(Vec<f64>, Mat<f64>, usize, usize), LinalgError>> = None;
    let mut first: Option<Result<(Vec<(f64, Vec<f64>)>, Vec<(f64, usize)>), LinalgError>> = None;
    let mut tb: Option<std::time::Instant> = None;
    rayon::scope(|s| {
        let mut spawned = false;
        {
            let mut on_restart = |th: &[f64], rel: &[f64]| {
                if !spawned && opts.inertia_check && th.len() > k && rel.iter().all(|&r| r <= EARLY_INERTIA_RESIDUAL) {
                    spawned = true;
                    spawn_count(s, &counted, th, sigma, k, lc, mrep, reuse, true);
                }
            };
            run = Some(thick_restart_lanczos(&op, n, want, max_dim, bs, opts.tol, opts.reorth_overlap, k, opts.max_restarts, opts.seed, None, &mut phases, &mut on_restart));
        }
        let Some(Ok((theta, ys, _, _))) = &run else { return };
        if !spawned && opts.inertia_check {
            spawn_count(s, &counted, theta, sigma, k, lc, mrep, reuse, false);
        }
        tb = Some(std::time::Instant::now());
        // only the pairs converged to `tol` (the first k, and any guard within 1e-3 of the k-th
        // in θ, as the convergence test treats them) are back-transformed; the other guards are
        // never returned and keep their Ritz values `1/θ − σ` (upper bounds of their
        // eigenvalues, as the Rayleigh quotients are), which only place the inertia threshold
        // and `next_value`
        let theta_k = theta[k.min(theta.len()) - 1];
        let nstrict = (0..theta.len()).take_while(|&i| i < k || theta[i] >= theta_k * (1.0 - 1e-3)).count();
        let guards: Vec<(f64, usize)> = (nstrict..theta.len()).map(|c| (1.0 / theta[c] - sigma, c)).collect();
        let mut p = Vec::with_capacity(want);
        first = Some(to_x(&ys.as_ref().get(.., 0..nstrict).to_owned(), 0, &mut p).map(|_| (p, guards)));
    });
    // the back-transformation, and the wait for an inertia count still running at its end
    let back_secs = tb.map(|t| t.elapsed().as_secs_f64()).unwrap_or(0.0);
    let (_theta, y, mut converged, mut restarts) = run.unwrap_or_else(|| Err(LinalgError::Solver("the Lanczos iteration did not run".into())))?;
    let (first, guards) = first.unwrap_or_else(|| Err(LinalgError::Solver("the back-transformation did not run".into())))?;
    let mut ys = y;
    let mut pairs: Vec<(f64, Vec<f64>)> = Vec::with_capacity(want);
    let (ic_first, inertia_first_secs, early_count) = match counted.into_inner().ok().flatten() {
        Some((ic, secs, early)) => (ic?, secs, early),
        None => (None, 0.0, false),
    };
    pairs.extend(first);
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    // a guard whose Ritz value falls among the k smallest (never seen: the guards lie 1e-3 beyond
    // the k-th in θ) is back-transformed after all, so the k returned pairs are Rayleigh quotients
    // of converged vectors
    let kth = pairs.get(k.min(pairs.len()).saturating_sub(1)).map(|p| p.0).unwrap_or(f64::INFINITY);
    let (late, guards): (Vec<(f64, usize)>, Vec<(f64, usize)>) = guards.into_iter().partition(|g| pairs.len() < k || g.0 <= kth);
    if !late.is_empty() {
        let cols = Mat::<f64>::from_fn(n, late.len(), |r, c| ys[(r, late[c].1)]);
        to_x(&cols, 0, &mut pairs)?;
    }
    pairs.extend(guards.iter().map(|g| (g.0, Vec::new())));
    phases.back_transform += back_secs;
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    // completeness by Sylvester inertia; a missed member of a cluster is recovered by a
    // Lanczos run deflated against every vector found so far (at most 3 rounds)
    let mut inertia_count = None;
    let mut inertia_seconds = 0.0;
    let mut deflations = 0usize;
    let mut early_used = false;
    if opts.inertia_check {
        // an early count is kept only if its threshold lies above the k-th returned eigenvalue
        // and it equals the pairs found below it; otherwise recount from the final values
        let vals: Vec<f64> = pairs.iter().map(|p| p.0).collect();
        let gap = widest_gap(&vals, k);
        let early_ok = ic_first.is_some_and(|c| {
            let found = pairs.iter().filter(|p| p.0 < c.threshold).count();
            // in the gap the final values place the threshold in, so the count certifies the
            // same pairs as a recount would
            let in_gap = gap.is_some_and(|j| vals[j] < c.threshold && c.threshold < vals[j + 1]);
            in_gap && found >= k && found == c.below
        });
        early_used = early_count && early_ok;
        let mut pending = if early_count && !early_ok { None } else { Some((ic_first, inertia_first_secs)) };
        loop {
            let ic = match pending.take() {
                Some((ic, _)) => {
                    ic.map(|mut c| {
                        c.expected = pairs.iter().filter(|p| p.0 < c.threshold).count();
                        c
                    })
                }
                None => {
                    let ti = std::time::Instant::now();
                    let vals: Vec<f64> = pairs.iter().map(|p| p.0).collect();
                    let ic = inertia_for_reusing(&vals, k, lc, mrep, reuse)?;
                    inertia_seconds += ti.elapsed().as_secs_f64();
                    ic
                }
            };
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
                opts.reorth_overlap,
                want2,
                opts.max_restarts,
                opts.seed.wrapping_add(deflations as u64),
                Some(ys.as_ref()),
                &mut phases,
                &mut |_, _| {},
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
    // the first inertia count ran beside the back-transformation: only the later ones are
    // outside the Lanczos wall time
    let solve_seconds = t1.elapsed().as_secs_f64() - inertia_seconds;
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
        sweep_split: factor.tri.as_ref().map_or((0.0, 0.0), |t| t.work_split()),
        factor_seconds,
        solve_seconds,
        inertia_seconds,
        inertia_overlapped_seconds: if opts.inertia_check { inertia_first_secs } else { 0.0 },
        inertia_early: early_used,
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

//! Sparse linear algebra on faer: CSC assembly, Cholesky with reused symbolic
//! factorization, sparse LU, Dirichlet and gauge-fixed Neumann solves.
//!
//! * [`sparse`]: [`Triplets`] → `SparseColMat<usize, f64>`, [`matvec`], [`residual_norm`].
//! * [`cholesky`]: [`SparseCholesky`] (analyze once, factor many times), [`SparseLu`].
//! * [`dirichlet`]: `A x = b` on free unknowns with prescribed values elsewhere
//!   ([`dirichlet_solve`], [`dirichlet_solve_many`], [`DirichletSolver`]).
//! * [`neumann`]: singular Laplacian-like systems with the constant kernel gauge-fixed
//!   ([`neumann_solve`], [`NeumannSolver`] with refactorization).
//!
//! * [`eigen`]: smallest eigenpairs of a sparse symmetric pencil `L φ = λ M φ`
//!   ([`eigen::smallest_eigenpairs`], shift-invert Lanczos on the sparse Cholesky factor).
//!
//! Every solve returns its relative residual, checks finiteness of inputs and outputs, and
//! never returns NaN.
use thiserror::Error;

pub mod sparse;
pub mod cholesky;
pub mod hermitian;
pub mod dirichlet;
pub mod neumann;
pub mod eigen;
pub(crate) mod pcg;

/// Test matrices shared by the solvers' unit tests.
#[cfg(test)]
pub(crate) mod test_matrices {
    use faer::sparse::SparseColMat;

    /// `L + D` of a `g × g` grid (5-point stencil, symmetric weights varying per edge, `D`
    /// positive): SPD, large enough for faer to choose a supernodal factor.
    pub(crate) fn grid(g: usize) -> SparseColMat<usize, f64> {
        let n = g * g;
        let mut t = crate::linalg::Triplets::with_capacity(n, n, 5 * n);
        let mut diag = vec![0.0; n];
        for y in 0..g {
            for x in 0..g {
                let i = y * g + x;
                for j in [if x + 1 < g { Some(i + 1) } else { None }, if y + 1 < g { Some(i + g) } else { None }].into_iter().flatten() {
                    let w = 1.0 + 0.01 * ((i % 7) as f64);
                    t.push(i, j, -w);
                    t.push(j, i, -w);
                    diag[i] += w;
                    diag[j] += w;
                }
            }
        }
        for (i, d) in diag.iter().enumerate() {
            t.push(i, i, d + 1.0 + 0.05 * ((i % 5) as f64));
        }
        t.to_csc().unwrap()
    }
}

pub use cholesky::{SolveOptions, SparseCholesky, SparseLu};
pub use hermitian::HermitianCholesky;
pub use dirichlet::{dirichlet_solve, dirichlet_solve_many, dirichlet_solve_masked, DirichletSolver, SolverKind};
pub use neumann::{neumann_solve, neumann_solve_with, NeumannOptions, NeumannSolution, NeumannSolver};
pub use sparse::{check_symmetric, matvec, residual_norm, Triplets};

/// Errors of the sparse solvers.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LinalgError {
    /// The matrix is not (numerically) positive definite.
    #[error("matrix is not positive definite: {0}")]
    NotPositiveDefinite(String),
    /// Dimensions do not agree.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// A non-finite value was met.
    #[error("non-finite value: {0}")]
    NonFinite(String),
    /// Anything faer reports.
    #[error("solver failed: {0}")]
    Solver(String),
    /// The matrix is singular (structurally, or numerically: the solution is not finite).
    #[error("matrix is singular: {0}")]
    Singular(String),
    /// A matrix required to be symmetric is not.
    #[error("matrix is not symmetric: {0}")]
    NotSymmetric(String),
    /// A refactorization was given a matrix whose sparsity pattern differs from the analyzed one.
    #[error("sparsity pattern mismatch: {0}")]
    PatternMismatch(String),
    /// An index (fixed unknown, ...) is out of range or repeated.
    #[error("invalid index: {0}")]
    InvalidIndex(String),
    /// A singular system's right-hand side is not in the range of the matrix.
    #[error("incompatible right-hand side: {0}")]
    Incompatible(String),
}

/// The result of a linear solve: the solution and its relative residual
/// `‖A x − b‖₂ / ‖b‖₂` (absolute `‖A x‖₂` when `b = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Solved {
    /// The solution.
    pub x: Vec<f64>,
    /// Relative residual of the system that was solved (see each solver for which system).
    pub residual: f64,
    /// Iterative-refinement steps that were applied.
    pub refinement_steps: usize,
}

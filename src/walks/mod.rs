//! Random walks on sensor networks, discrete harmonic measure and source localization
//! (dissertation ch. 5: §5.3.5, §5.4 ALG1 and ALG2, §5.5).
//!
//! * [`network`]: [`Network`] — nodes with positions, symmetric non-negative transition
//!   weights `w_uv` (the walk steps `u → v` with probability `w_uv / Σ_x w_ux`, i.e.
//!   `P = D⁻¹W`), boundary (absorbing) nodes; built from a triangle mesh (TM, cotangent
//!   weights Def. 5.6–5.7 or uniform) or as a unit disk graph (UDG); seeded generators of the
//!   chapter's four domains in the 2×2 box.
//! * [`harmonic_measure`]: the exact discrete harmonic measure `ω_v(b)` (the exit
//!   distribution of the walk from `v`) from one sparse Cholesky factorization of the
//!   interior block of `L = D − W`.
//! * [`random_walk`]: seeded parallel Monte Carlo walks recording first boundary hits (the
//!   plain stepping sampler, the reference).
//! * [`jump`]: the same walks by exact jumps over precomputed local exit distributions.
//! * [`localize`]: ALG1 (boundary integration), ALG2 (maximum likelihood), Fisher information
//!   and the Cramér–Rao bound.
//! * [`multi`]: a source moving on a line, the bound of `k` indistinguishable sources, the
//!   chapter's two-source grid experiment.
//! * [`coords`]: ALG1 through harmonic disk coordinates of the network's own walk (surfaces,
//!   TM and UDG, and an unbiased ALG1 for the uniform walk).
use thiserror::Error;

pub mod network;
pub mod harmonic_measure;
pub mod random_walk;
pub mod jump;
pub mod localize;
pub mod multi;
pub mod coords;

pub use network::{Domain, Network, WeightKind};
pub use harmonic_measure::{HarmonicMeasure, HarmonicMeasureParams};
pub use random_walk::{simulate, Hits, WalkParams};
pub use jump::{JumpParams, JumpTable};

/// Errors of the walks module; each names the node, edge or line that caused it.
#[derive(Debug, Error)]
pub enum WalksError {
    /// A parameter is out of range.
    #[error("invalid parameter {name} = {value}: {why}")]
    BadParameter { name: String, value: f64, why: String },
    /// A transition weight is negative or not finite.
    #[error("edge ({u}, {v}) has transition weight {w}: weights must be finite and non-negative (cotangent weights need a Delaunay mesh)")]
    BadWeight { u: usize, v: usize, w: f64 },
    /// An interior node from which no boundary node can be reached.
    #[error("interior node {node} cannot reach any boundary node (isolated or in a component without boundary)")]
    Unreachable { node: usize },
    /// A node index out of range or of the wrong kind.
    #[error("node {node}: {why}")]
    BadNode { node: usize, why: String },
    /// The network has no boundary or no interior node.
    #[error("degenerate network: {0}")]
    Degenerate(String),
    /// A walk exceeded the step cap.
    #[error("walk {walk} from node {source_node} did not reach the boundary within {cap} steps")]
    StepCap { walk: usize, source_node: usize, cap: usize },
    /// Hit counts that are not usable (no hit, hits on non-boundary nodes, ...).
    #[error("bad hits: {0}")]
    BadHits(String),
    /// A mesh could not be built or generated.
    #[error(transparent)]
    Generate(#[from] crate::mesh::generate::GenerateError),
    /// A mesh is not a valid manifold mesh.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// A sparse solve failed.
    #[error(transparent)]
    Linalg(#[from] crate::linalg::LinalgError),
    /// ALG1 cannot run on this network (a non-planar network with holes: no circle-domain
    /// map of the walk is built); the message says why and what to use instead.
    #[error("ALG1 (boundary integration) is not available here: {0}")]
    Alg1Unavailable(String),
    /// A check failed (the report and the result are inside).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
}

//! The error type shared by every map of [`crate::maps`] (harmonic, spherical, holomorphic,
//! slit, quadrilateral maps).
use thiserror::Error;

/// Errors of the conformal and harmonic maps.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MapError {
    /// A check of the result failed: the full report and the result (see
    /// [`crate::report`] for the policy; `CheckPolicy::Lenient` returns `Ok` instead).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// The mesh itself is unusable.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// A topological step (generators, cut graph, slicing) failed.
    #[error(transparent)]
    Topology(#[from] crate::topology::TopologyError),
    /// A sparse solve failed.
    #[error(transparent)]
    Linalg(#[from] crate::linalg::LinalgError),
    /// The metric (edge lengths, angles) is invalid.
    #[error(transparent)]
    Metric(#[from] crate::metric::MetricError),
    /// A discrete-exterior-calculus operator failed.
    #[error(transparent)]
    Dec(#[from] crate::dec::DecError),
    /// The surface does not have the topology the map needs.
    #[error("wrong topology: expected {expected}, found {found}")]
    WrongTopology {
        /// What the map needs (`"genus 1, no boundary"`).
        expected: String,
        /// What the mesh has (`"genus 0, 2 boundary loops"`).
        found: String,
    },
    /// An iterative method stopped at its iteration cap.
    #[error("{what} did not converge after {iterations} iterations (residual {residual:e})")]
    NotConverged {
        /// Which iteration.
        what: String,
        /// Iterations performed.
        iterations: usize,
        /// Residual when it stopped.
        residual: f64,
    },
    /// The resulting layout has flipped (negatively oriented) faces.
    #[error("the layout has {faces} flipped faces")]
    Flipped {
        /// Number of faces with non-positive orientation.
        faces: usize,
    },
    /// A parameter is out of range (named in the message).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// A solver-level failure that no other variant describes (singular period matrix, ...).
    #[error("solver failed: {0}")]
    Solver(String),
}

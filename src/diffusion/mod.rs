//! Chapter 6 of the dissertation: the Laplace–Beltrami spectrum and what is built on it (the
//! heat-diffusion metric, colon flattening, handle detection).
//!
//! * [`spectrum`]: the `k` smallest eigenpairs of the cotangent Laplacian with a lumped,
//!   consistent or no mass matrix (Def. 6.2, Eq. 6.6–6.9), metric-in, gated by the
//!   `verify::spectrum` checks ([`lbo_spectrum`]).
//! * [`hdd_metric`]: the heat-diffusion metric (Eq. 6.10) with the triangle-inequality repair;
//!   [`flatten`]: flattening with a given metric (Alg. 9, boundary basis on surfaces with
//!   handles); [`handles`]: handle detection and removal (§6.5.3); [`colon`]: synthetic colons.
pub mod spectrum;

pub use spectrum::{consistent_mass, lbo_spectrum, pencil, MassMatrix, Pencil, PencilMass, Spectrum, SpectrumError, SpectrumParams};
pub mod colon;
pub mod flatten;
pub mod flatten_dispatch;
pub mod handle_layout;
pub mod handles;
pub mod hdd_metric;

use thiserror::Error;

/// Errors of the heat-diffusion pipeline (metric, flattening, handles, colon generator).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HddError {
    /// A check of the result failed: the full report and the result inside.
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// A map step failed.
    #[error(transparent)]
    Map(#[from] crate::maps::MapError),
    /// The mesh is unusable.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// The metric is invalid.
    #[error(transparent)]
    Metric(#[from] crate::metric::MetricError),
    /// A DEC operator failed.
    #[error(transparent)]
    Dec(#[from] crate::dec::DecError),
    /// A sparse solve failed.
    #[error(transparent)]
    Linalg(#[from] crate::linalg::LinalgError),
    /// The eigen solve failed.
    #[error("spectrum: {0}")]
    Spectrum(String),
    /// The surface does not have the topology the step needs.
    #[error("wrong topology: expected {expected}, found {found}")]
    WrongTopology {
        /// What the step needs.
        expected: String,
        /// What the mesh has.
        found: String,
    },
    /// A parameter or input is out of range (the message names it).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
}

impl HddError {
    /// The check failure inside, if any (directly or through a map error).
    pub fn check_failure(&self) -> Option<&crate::report::CheckFailure> {
        match self {
            HddError::CheckFailed(f) => Some(f),
            HddError::Map(crate::maps::MapError::CheckFailed(f)) => Some(f),
            _ => None,
        }
    }
}

//! Chapter 6 of the dissertation: the Laplace–Beltrami spectrum and what is built on it (the
//! heat-diffusion metric, colon flattening, handle detection).
//!
//! * [`spectrum`]: the `k` smallest eigenpairs of the cotangent Laplacian with a lumped,
//!   consistent or no mass matrix (Def. 6.2, Eq. 6.6–6.9), metric-in, gated by the
//!   `verify::spectrum` checks ([`lbo_spectrum`]).
pub mod spectrum;

pub use spectrum::{consistent_mass, lbo_spectrum, pencil, MassMatrix, Pencil, PencilMass, Spectrum, SpectrumError, SpectrumParams};

//! PLACEHOLDER (being written this round): the hyperbolic registration method.
use super::register::{RegisterError, RegisterParams, Registration};
use crate::Mesh;

/// The hyperbolic registration (not implemented yet: returns `RegisterError::Unsupported`).
pub fn register_hyperbolic(_source: &Mesh, _target: &Mesh, _params: &RegisterParams) -> Result<Registration, RegisterError> {
    Err(RegisterError::Unsupported { method: "hyperbolic", detail: "not implemented yet".into() })
}

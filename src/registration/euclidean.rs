//! PLACEHOLDER (being written this round): the euclidean registration method.
use super::register::{RegisterError, RegisterParams, Registration};
use crate::Mesh;

/// The euclidean registration (not implemented yet: returns `RegisterError::Unsupported`).
pub fn register_euclidean(_source: &Mesh, _target: &Mesh, _params: &RegisterParams) -> Result<Registration, RegisterError> {
    Err(RegisterError::Unsupported { method: "euclidean", detail: "not implemented yet".into() })
}

//! Conformal and harmonic maps: disk harmonic maps (Eq. 4.8), the spherical conformal map
//! (§3.3), holomorphic 1-forms and global conformal parameterization (§3.4), slit maps and
//! annuli for genus-0 surfaces with boundaries (§6.4.2), quadrilaterals to rectangles.
pub mod error;
pub mod weights;
pub mod harmonic;
pub mod spherical;
pub mod quadrilateral;
pub mod holomorphic;
pub mod slit;
pub mod periods;
pub mod period_matrix;

pub use error::MapError;

//! The crate-level error, wrapping each module's own error enum.
use thiserror::Error;

/// Any error the library returns. Each variant wraps the error enum of one module, which
/// names the element (vertex, face, edge) that caused it.
#[derive(Debug, Error)]
pub enum Error {
    /// Reading or writing a mesh file.
    #[error(transparent)]
    Io(#[from] crate::mesh::io::IoError),
    /// Building or validating a mesh.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// A linear solve failed.
    #[error(transparent)]
    Linalg(#[from] crate::linalg::LinalgError),
    /// A topological precondition failed.
    #[error(transparent)]
    Topology(#[from] crate::topology::TopologyError),
    /// Edge lengths that do not form a valid metric.
    #[error(transparent)]
    Metric(#[from] crate::metric::MetricError),
    /// A discrete-exterior-calculus operator got inconsistent input.
    #[error(transparent)]
    Dec(#[from] crate::dec::DecError),
    /// A built-in mesh was asked for with invalid parameters.
    #[error(transparent)]
    Generate(#[from] crate::mesh::generate::GenerateError),
    /// A cosine-law evaluation failed (triangle inequality, angle sums).
    #[error(transparent)]
    CosineLaw(#[from] crate::hyperbolic::cosine_law::CosineLawError),
    /// A circle-packing metric could not be built.
    #[error(transparent)]
    CirclePacking(#[from] crate::ricci::circle_packing::CirclePackingError),
    /// A harmonic / holomorphic / slit map failed.
    #[error(transparent)]
    Map(#[from] crate::maps::MapError),
    /// The Ricci flow failed (non-admissible target, degenerate face, no convergence).
    #[error(transparent)]
    Ricci(#[from] crate::ricci::flow::RicciError),
    /// Uniformization failed.
    #[error(transparent)]
    Uniformize(#[from] crate::ricci::uniformize::UniformizeError),
    /// The isometric layout failed.
    #[error(transparent)]
    Layout(#[from] crate::ricci::layout::LayoutError),
    /// The deck / Fuchsian group could not be built.
    #[error(transparent)]
    Fuchsian(#[from] crate::ricci::fuchsian::FuchsianError),
    /// A hyperbolic geodesic loop (Alg. 5) failed.
    #[error(transparent)]
    GeodesicLoop(#[from] crate::ricci::geodesic_loop::GeodesicLoopError),
    /// A Möbius transformation could not be built.
    #[error(transparent)]
    Mobius(#[from] crate::hyperbolic::MobiusError),
    /// A Poincaré-disk operation got a point outside the disk or degenerate geodesics.
    #[error(transparent)]
    Poincare(#[from] crate::hyperbolic::PoincareError),
    /// A cross ratio of coincident points.
    #[error(transparent)]
    CrossRatio(#[from] crate::hyperbolic::CrossRatioError),
    /// The geodesic mass center failed.
    #[error(transparent)]
    MassCenter(#[from] crate::hyperbolic::MassCenterError),
    /// A landmark file or landmark set was rejected (names the line).
    #[error(transparent)]
    Landmark(#[from] crate::topology::landmarks::LandmarkError),
    /// Cutting along landmarks or the hyperbolic metric of the cut failed.
    #[error(transparent)]
    LandmarkCut(#[from] crate::topology::landmark_cut::LandmarkCutError),
    /// A random-walk network, harmonic measure or localization failed.
    #[error(transparent)]
    Walks(#[from] crate::walks::WalksError),
    /// A pants decomposition (geodesic cutting curves, hexagons) failed.
    #[error(transparent)]
    Pants(#[from] crate::registration::PantsError),
    /// A surface registration (hyperbolic harmonic map or Euclidean baseline) failed.
    #[error(transparent)]
    Register(#[from] crate::registration::RegisterError),
    /// The Laplace–Beltrami spectrum failed.
    #[error(transparent)]
    Spectrum(#[from] crate::diffusion::SpectrumError),
    /// The heat-diffusion metric, the colon flattening or handle detection failed.
    #[error(transparent)]
    Hdd(#[from] crate::diffusion::HddError),
}

impl Error {
    /// The [`crate::report::CheckFailure`] (report and result) when this error is a failed
    /// check of any algorithm, else `None`.
    pub fn check_failure(&self) -> Option<&crate::report::CheckFailure> {
        use crate::{maps::MapError, ricci};
        match self {
            Error::Map(MapError::CheckFailed(f))
            | Error::Ricci(ricci::flow::RicciError::CheckFailed(f))
            | Error::Uniformize(ricci::uniformize::UniformizeError::CheckFailed(f))
            | Error::Uniformize(ricci::uniformize::UniformizeError::Ricci(ricci::flow::RicciError::CheckFailed(f)))
            | Error::Layout(ricci::layout::LayoutError::CheckFailed(f))
            | Error::Fuchsian(ricci::fuchsian::FuchsianError::CheckFailed(f))
            | Error::GeodesicLoop(ricci::geodesic_loop::GeodesicLoopError::CheckFailed(f))
            | Error::MassCenter(crate::hyperbolic::MassCenterError::CheckFailed(f))
            | Error::Walks(crate::walks::WalksError::CheckFailed(f))
            | Error::Pants(crate::registration::PantsError::CheckFailed(f))
            | Error::Register(crate::registration::RegisterError::CheckFailed(f))
            | Error::LandmarkCut(crate::topology::landmark_cut::LandmarkCutError::CheckFailed(f))
            | Error::LandmarkCut(crate::topology::landmark_cut::LandmarkCutError::Uniformize(
                ricci::uniformize::UniformizeError::CheckFailed(f),
            ))
            | Error::Spectrum(crate::diffusion::SpectrumError::CheckFailed(f))
            | Error::Hdd(crate::diffusion::HddError::CheckFailed(f)) => Some(f),
            Error::Register(crate::registration::RegisterError::Stage { source, .. }) => source.check_failure(),
            _ => None,
        }
    }
}

/// Result alias using [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

//! Landmark-constrained surface registration (dissertation ch. 4, Alg. 3): the entry point
//! [`register`], its parameters, result and error, shared by the two methods:
//!
//! * [`Method::Hyperbolic`] ([`super::harmonic`]): the harmonic map between the two surfaces'
//!   hyperbolic metrics in the homotopy class fixed by the paired landmarks / loops (Alg. 6–8,
//!   §4.4.5); certified free of flips and bijective.
//! * [`Method::Euclidean`] ([`super::euclidean`]): the baseline of §4.4.6, the disk (or
//!   rectangle) harmonic maps of both surfaces with the landmarks as hard constraints; its flips
//!   are counted, not prevented.
//!
//! Both return a [`Registration`]: the [`SurfaceMap`] (per source vertex: target face and
//! barycentric weights) and a [`Report`] whose measurements and checks carry the evaluation of
//! §4.5 (`verify::registration`).
use super::map::{MapFileError, SurfaceMap};
use crate::report::{CheckPolicy, Report};
use crate::topology::landmarks::Landmark;
use crate::Mesh;
use thiserror::Error;

/// Which registration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Hyperbolic harmonic map (Alg. 3, 6–8).
    #[default]
    Hyperbolic,
    /// Euclidean harmonic baseline with landmark constraints (§4.4.6).
    Euclidean,
}

impl Method {
    /// `"hyperbolic"` / `"euclidean"` (the report's `method` field).
    pub fn name(self) -> &'static str {
        match self {
            Method::Hyperbolic => "hyperbolic",
            Method::Euclidean => "euclidean",
        }
    }
}

/// The start of the closed pipeline's Newton diffusion ([`RegisterParams::initial`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Initial {
    /// The nearest-point correspondence after normalisation
    /// ([`super::correspondence::initial_correspondence`]): each source vertex at its nearest
    /// target vertex.
    #[default]
    NearestPoint,
    /// Alg. 6 ([`super::initial_hexagons`]): corresponding pants decompositions, per hexagon
    /// pair the mean-value-weight map onto the target's Klein hexagon, glued.
    Hexagons,
    /// Test hook: [`Initial::Hexagons`] with a planted defect.
    #[doc(hidden)]
    HexagonsPlanted(super::initial_hexagons::PlantedDefect),
}

impl Initial {
    /// `"nearest"` / `"hexagons"` (the CLI's `--initial` and the report's `initial` note).
    pub fn name(self) -> &'static str {
        match self {
            Initial::NearestPoint => "nearest",
            Initial::Hexagons | Initial::HexagonsPlanted(_) => "hexagons",
        }
    }
}

/// Parameters of [`register`].
#[derive(Clone, Debug)]
pub struct RegisterParams {
    /// The method.
    pub method: Method,
    /// Landmark curves on the source and on the target (paired by name, else by order:
    /// `topology::landmarks::pair_landmarks`).
    pub landmarks_src: Vec<Landmark>,
    /// See `landmarks_src`.
    pub landmarks_tgt: Vec<Landmark>,
    /// Optional paired cutting loops (`loop` entries of the landmark format) fixing the
    /// homotopy classes of the cutting curves on both surfaces.
    pub loops_src: Vec<Landmark>,
    /// See `loops_src`.
    pub loops_tgt: Vec<Landmark>,
    /// Stop the diffusion when the largest geodesic displacement of a sweep is below this
    /// (hyperbolic units).
    pub tolerance: f64,
    /// Upper bound on the sweeps.
    pub max_sweeps: usize,
    /// Gate (default): a failed check is [`RegisterError::CheckFailed`]; lenient: `Ok`.
    pub policy: CheckPolicy,
    /// The Newton start of the closed pipeline (default [`Initial::NearestPoint`]; the
    /// landmarked pipeline ignores it).
    pub initial: Initial,
    /// How landmark vertices move in the landmarked hyperbolic pipeline (default
    /// [`LandmarkMode::Sliding`]; the CLI's `--landmarks-fixed` is [`LandmarkMode::Fixed`]).
    pub landmark_mode: LandmarkMode,
}

/// How the two cut copies of a source landmark vertex move in the landmarked hyperbolic
/// pipeline ([`super::landmarked`], step 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LandmarkMode {
    /// Interior vertices of a slit landmark slide along the target landmark, both copies
    /// together (one degree of freedom per vertex: the target point, written as target edge
    /// and fraction), the tips fixed; closed landmark loops stay fixed.
    #[default]
    Sliding,
    /// Every landmark copy fixed at the target point at the same normalised arc length.
    Fixed,
    /// Test hook (planted defect): each copy slides on its own axis, untied.
    #[doc(hidden)]
    UntiedPlanted,
}

impl Default for RegisterParams {
    fn default() -> Self {
        RegisterParams {
            method: Method::Hyperbolic,
            landmarks_src: Vec::new(),
            landmarks_tgt: Vec::new(),
            loops_src: Vec::new(),
            loops_tgt: Vec::new(),
            tolerance: 1e-9,
            max_sweeps: 200,
            policy: CheckPolicy::Gate,
            initial: Initial::NearestPoint,
            landmark_mode: LandmarkMode::Sliding,
        }
    }
}

/// The result of [`register`].
#[derive(Clone, Debug)]
pub struct Registration {
    /// The map (per source vertex: target face, barycentric weights, cross ratio).
    pub map: SurfaceMap,
    /// The method that produced it.
    pub method: Method,
    /// Harmonic energy per sweep (Eq. 4.10; for the Euclidean method the Dirichlet energies
    /// of its solves).
    pub energy: Vec<f64>,
    /// Sweeps of the diffusion (0 for the Euclidean method).
    pub sweeps: usize,
    /// Flipped image triangles (exact orientation in target charts).
    pub flipped_faces: usize,
    /// Source area of the flipped faces / total source area.
    pub flipped_area_ratio: f64,
    /// Largest distance of a landmark vertex's image from its target landmark curve.
    pub landmark_mismatch: f64,
    /// The bijectivity certificate held (no flip, every vertex winding 1, degree 1).
    pub bijective: bool,
    /// Iterations, residuals, checks, measurements (distortion histograms), timings.
    pub report: Report,
}

/// Why a registration failed (each variant names the element).
#[derive(Debug, Error)]
pub enum RegisterError {
    /// A gating check failed: the full report and the [`Registration`] (unless lenient).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// The two surfaces cannot be registered to each other (different genus, boundary count,
    /// components), with both values.
    #[error("source and target differ in topology: {0}")]
    TopologyMismatch(String),
    /// The landmarks of the two surfaces do not pair (count, names, kinds).
    #[error(transparent)]
    Landmark(#[from] crate::topology::landmarks::LandmarkError),
    /// The two pants decompositions do not correspond (gluing graph, classes), with details.
    #[error("the decompositions do not correspond: {0}")]
    Correspondence(String),
    /// The method does not support this input (names why).
    #[error("registration ({method}): {detail}")]
    Unsupported {
        /// The method.
        method: &'static str,
        /// Why.
        detail: String,
    },
    /// A map file was rejected.
    #[error(transparent)]
    MapFile(#[from] MapFileError),
    /// A step of the pipeline failed (uniformization, cut, pants, linear solve, …).
    #[error("registration: {stage}: {source}")]
    Stage {
        /// Which step.
        stage: &'static str,
        /// The underlying library error.
        #[source]
        source: Box<crate::Error>,
    },
}

impl RegisterError {
    /// Wrap a library error of the pipeline step `stage`.
    pub fn stage(stage: &'static str, e: impl Into<crate::Error>) -> RegisterError {
        RegisterError::Stage { stage, source: Box::new(e.into()) }
    }
}

/// Register `source` onto `target` (dissertation Alg. 3): dispatches on `params.method` to
/// [`super::harmonic::register_hyperbolic`] or [`super::euclidean::register_euclidean`].
pub fn register(source: &Mesh, target: &Mesh, params: &RegisterParams) -> Result<Registration, RegisterError> {
    match params.method {
        Method::Hyperbolic => super::harmonic::register_hyperbolic(source, target, params),
        Method::Euclidean => super::euclidean::register_euclidean(source, target, params),
    }
}

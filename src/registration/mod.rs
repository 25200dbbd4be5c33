//! Registration foundations (dissertation ch. 4): hyperbolic pants decompositions (§4.4.3,
//! Alg. 4) with geodesic cutting curves traced on the mesh, and right-angled hexagons
//! (§4.4.4).
//!
//! * [`geodesics`]: the closed geodesic in the free homotopy class of a deck element, traced
//!   across the faces of the mesh (the axis of the holonomy in the Klein model of each laid-out
//!   face, exit sides decided by exact orientation), its length (translation length
//!   `2·acosh(|tr|/2)`).
//! * [`pants`]: the cutting curves (a maximal system of disjoint simple closed geodesics chosen
//!   shortest first among short words in the deck generators), the mesh refined along them
//!   and cut into pants, the gluing graph, and the report with the gating checks of
//!   `verify::pants`.
//! * [`hexagons`]: per pants the two right-angled hexagons from lifted boundary axes and their
//!   common perpendiculars (the seams), embedded in the Poincaré disk and the Klein model
//!   (Eq. 4.6).
//! * [`seams`]: the seams traced across each pants mesh (exact orientation in the Klein model of
//!   faces developed from their hyperbolic lengths), the pants cut along them into two hexagon
//!   meshes, each laid out isometrically and measured against its analytic hexagon.
//!
//! This layer stands above `ricci` / `hyperbolic` / `topology`; nothing below imports it.
use thiserror::Error;

pub mod atlas;
pub mod correspondence;
pub mod ears;
pub mod euclidean;
pub mod geodesics;
pub mod harmonic;
pub mod hexagon_map;
pub mod hexagons;
pub mod initial_hexagons;
pub mod landmarked;
pub mod map;
pub(crate) mod newton;
pub(crate) mod slide;
pub mod pants;
pub mod register;
pub mod seams;
pub mod synthetic;

pub use map::{MapFileError, SurfaceMap};
pub use pants::{decompose, PantsDecomposition, PantsParams};
pub use register::{register, Initial, LandmarkMode, Method, RegisterError, RegisterParams, Registration};

/// Why a pants decomposition failed (each variant names the element).
#[derive(Debug, Error)]
pub enum PantsError {
    /// A gating check failed: the full report and the [`PantsDecomposition`] (unless the
    /// policy is lenient).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// The surface is not supported (geometry, topology), with the reason.
    #[error("pants decomposition: {0}")]
    Unsupported(String),
    /// The uniformization has no layout or no deck group.
    #[error("pants decomposition needs the layout and deck group of the uniformization (UniformizeParams::with_layout)")]
    NoLayout,
    /// A word letter names no generator.
    #[error("word {word:?}: letter {letter} names no generator (the group has {generators})")]
    BadWord {
        /// The word.
        word: Vec<i32>,
        /// The letter.
        letter: i32,
        /// Number of generators.
        generators: usize,
    },
    /// The holonomy of a word is not hyperbolic (no closed geodesic).
    #[error("word {word:?}: holonomy is not hyperbolic (trace {trace})")]
    NotHyperbolic {
        /// The word.
        word: Vec<i32>,
        /// Real part of its trace.
        trace: f64,
    },
    /// Tracing a geodesic across the faces failed.
    #[error("tracing word {word:?}: {detail}")]
    Trace {
        /// The word.
        word: Vec<i32>,
        /// What went wrong (names the face / half-edge).
        detail: String,
    },
    /// Not enough disjoint simple closed geodesics among the candidate words.
    #[error("found {found} of the {needed} disjoint simple closed geodesics among {tried} candidate words up to length {max_len}")]
    NotEnoughCurves {
        /// Found.
        found: usize,
        /// 3g − 3 (+ b).
        needed: usize,
        /// Candidates traced.
        tried: usize,
        /// Longest word considered.
        max_len: usize,
    },
    /// Building, slicing or splitting the refined mesh failed.
    #[error(transparent)]
    Topology(#[from] crate::topology::TopologyError),
    /// Building a mesh failed.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// A construction of the hexagons failed (names the pants).
    #[error("pants {pants}: {detail}")]
    Hexagon {
        /// The pants.
        pants: usize,
        /// What failed.
        detail: String,
    },
}

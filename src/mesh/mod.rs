//! Triangle meshes: the raw, possibly defective triangle soup ([`Mesh`]), its I/O, validation,
//! explicit repairs, the immutable half-edge connectivity built from a valid mesh, and the
//! deterministic built-in meshes.

pub mod io;
pub mod validate;
pub mod repair;
pub mod halfedge;
pub mod generate;
pub(crate) mod buckets;

use serde::{Deserialize, Serialize};
use thiserror::Error;

macro_rules! typed_id {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        pub struct $name(pub u32);
        impl $name {
            /// The id as an array index.
            #[inline]
            pub fn idx(self) -> usize {
                self.0 as usize
            }
            /// Build from an array index (panics only if it does not fit in u32, which the
            /// mesh constructors rule out).
            #[inline]
            pub fn from_idx(i: usize) -> Self {
                debug_assert!(i <= u32::MAX as usize);
                $name(i as u32)
            }
        }
        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}
typed_id!(
    /// Index of a vertex (into `Mesh::positions`).
    VertexId
);
typed_id!(
    /// Index of a triangle (into `Mesh::triangles`).
    FaceId
);
typed_id!(
    /// Index of an undirected edge of a [`halfedge::HalfEdgeMesh`].
    EdgeId
);
typed_id!(
    /// Index of a half-edge of a [`halfedge::HalfEdgeMesh`]. Interior half-edge `3f+k` runs
    /// from corner `k` to corner `k+1` of face `f`; boundary half-edges follow after `3F`.
    HalfedgeId
);

/// Errors building a mesh or its connectivity; each names the offending element.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MeshError {
    /// A triangle refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {n_vertices} vertices")]
    IndexOutOfRange { face: usize, index: u64, n_vertices: usize },
    /// More vertices or faces than a u32 id can address.
    #[error("mesh too large: {what} count {count} exceeds u32")]
    TooLarge { what: &'static str, count: usize },
    /// The mesh has no faces.
    #[error("mesh has no faces")]
    Empty,
    /// A validation problem that prevents the requested operation.
    #[error("{0}")]
    Invalid(validate::Problem),
}

/// A triangle soup as read from a file: positions, triangles and, for each triangle, the
/// polygon of the source file it came from (fan triangulation `(v0, vi, vi+1)`).
///
/// Construction only guarantees that every index is in range; everything else (finite
/// coordinates, manifoldness, orientation, ...) is checked by [`validate::validate`], and
/// is never altered silently: [`repair`] holds the explicit repairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    source_face: Vec<u32>,
}

impl Mesh {
    /// A mesh whose triangles are their own source faces.
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<Mesh, MeshError> {
        let source_face = (0..triangles.len() as u64).map(|i| i as u32).collect();
        Mesh::with_source_faces(positions, triangles, source_face)
    }

    /// A mesh with an explicit map triangle → source polygon index.
    pub fn with_source_faces(
        positions: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
        source_face: Vec<u32>,
    ) -> Result<Mesh, MeshError> {
        if positions.len() > u32::MAX as usize - 1 {
            return Err(MeshError::TooLarge { what: "vertex", count: positions.len() });
        }
        if triangles.len() > (u32::MAX as usize) / 4 {
            return Err(MeshError::TooLarge { what: "face", count: triangles.len() });
        }
        let n = positions.len();
        for (f, t) in triangles.iter().enumerate() {
            for &i in t {
                if i as usize >= n {
                    return Err(MeshError::IndexOutOfRange { face: f, index: i as u64, n_vertices: n });
                }
            }
        }
        let source_face = if source_face.len() == triangles.len() {
            source_face
        } else {
            (0..triangles.len() as u64).map(|i| i as u32).collect()
        };
        Ok(Mesh { positions, triangles, source_face })
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }
    /// Triangles as vertex-index triples (counter-clockwise seen from outside).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }
    /// For each triangle, the index of the polygon in the source file it came from.
    pub fn source_faces(&self) -> &[u32] {
        &self.source_face
    }
    /// Number of vertices (including unreferenced ones).
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }
    /// Number of triangles.
    pub fn n_faces(&self) -> usize {
        self.triangles.len()
    }
    /// Position of vertex `v`.
    pub fn position(&self, v: VertexId) -> [f64; 3] {
        self.positions[v.idx()]
    }
    /// Vertex ids of face `f`.
    pub fn face(&self, f: FaceId) -> [VertexId; 3] {
        let t = self.triangles[f.idx()];
        [VertexId(t[0]), VertexId(t[1]), VertexId(t[2])]
    }
    /// Decompose into owned parts.
    pub fn into_parts(self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<u32>) {
        (self.positions, self.triangles, self.source_face)
    }
}

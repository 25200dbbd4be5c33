//! Topology: Euler characteristic, genus, boundaries, components (on
//! [`crate::HalfEdgeMesh`]), tree–cotree fundamental-group generators (§3.1), cut graphs,
//! slicing and fundamental domains.
//!
//! * [`tree`]: shortest-path spanning tree (Dijkstra on edge lengths).
//! * [`tree_cotree`]: the 2g homotopy/homology generators of §3.1 (Eq. 3.1).
//! * [`cut`]: cut graph, slicing a surface open, fundamental domain.
//! * [`loops`]: closed edge loops: closedness, reduction to simple cycles, the dual
//!   (cohomology) cochain of a cycle, algebraic intersection numbers.
//! * [`landmarks`], [`landmark_cut`]: landmark curve files, cutting along them (§4.4.1), the
//!   hyperbolic metric of the cut surface.
use thiserror::Error;

pub mod tree;
pub mod tree_cotree;
pub mod cut;
pub mod loops;
pub mod soup;
pub mod landmarks;
pub mod landmark_cut;

/// Errors of topological algorithms; each names the offending element.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TopologyError {
    /// The algorithm needs a connected surface.
    #[error("mesh has {0} connected components; a connected surface is required")]
    NotConnected(usize),
    /// A precondition on the topology failed.
    #[error("{0}")]
    Unsupported(String),
    /// The per-edge array does not have one entry per edge.
    #[error("expected {expected} edge lengths (one per edge), got {got}")]
    LengthCount {
        /// Number of edges of the mesh.
        expected: usize,
        /// Length of the array passed.
        got: usize,
    },
    /// An edge length is negative, NaN or infinite.
    #[error("edge {edge} has length {value}; lengths must be finite and >= 0")]
    BadLength {
        /// The edge.
        edge: usize,
        /// Its length.
        value: f64,
    },
    /// A vertex id is out of range.
    #[error("vertex {vertex} does not exist (the mesh has {n_vertices} vertices)")]
    InvalidVertex {
        /// The id passed.
        vertex: usize,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// An edge id is out of range.
    #[error("edge {edge} does not exist (the mesh has {n_edges} edges)")]
    InvalidEdge {
        /// The id passed.
        edge: usize,
        /// Number of edges.
        n_edges: usize,
    },
    /// A half-edge id is out of range.
    #[error("half-edge {halfedge} does not exist (the mesh has {n_halfedges} half-edges)")]
    InvalidHalfedge {
        /// The id passed.
        halfedge: usize,
        /// Number of half-edges.
        n_halfedges: usize,
    },
    /// A loop is empty or two consecutive half-edges do not join head to tail.
    #[error("loop {index} is not closed at position {position}: {detail}")]
    NotClosed {
        /// Which loop of the input.
        index: usize,
        /// Position in the loop where it breaks.
        position: usize,
        /// What is wrong there.
        detail: String,
    },
    /// A cycle visits a vertex twice where a simple cycle is required.
    #[error("cycle visits vertex {vertex} more than once; a simple cycle is required")]
    NotSimple {
        /// The repeated vertex.
        vertex: usize,
    },
    /// Tree–cotree found a number of generators other than 2g (a bug or a broken mesh).
    #[error("tree-cotree found {got} generator edges, expected 2g = {expected}")]
    GeneratorCount {
        /// 2g.
        expected: usize,
        /// Leftover edges found.
        got: usize,
    },
    /// Slicing along the cut graph did not give a topological disk.
    #[error("cut surface is not a disk: chi = {chi}, {boundaries} boundary loops, {components} components")]
    NotADisk {
        /// Euler characteristic of the cut surface.
        chi: i64,
        /// Its boundary loop count.
        boundaries: usize,
        /// Its component count.
        components: usize,
    },
    /// The input structure (tree, generators) does not belong to this mesh.
    #[error("{0}")]
    Mismatch(String),
    /// Rebuilding the connectivity of a sliced surface failed.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
}

/// Check that `lengths` has one finite, non-negative entry per edge of `mesh`.
pub(crate) fn check_lengths(mesh: &crate::HalfEdgeMesh, lengths: &[f64]) -> Result<(), TopologyError> {
    if lengths.len() != mesh.n_edges() {
        return Err(TopologyError::LengthCount { expected: mesh.n_edges(), got: lengths.len() });
    }
    for (e, &l) in lengths.iter().enumerate() {
        if !(l.is_finite() && l >= 0.0) {
            return Err(TopologyError::BadLength { edge: e, value: l });
        }
    }
    Ok(())
}

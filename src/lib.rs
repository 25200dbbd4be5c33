//! # conformal
//!
//! A kernel for computational conformal geometry after Rui Shi, *Computational Conformal
//! Geometry and its Applications* (2014). Data flows
//! `file -> Mesh -> HalfEdgeMesh -> EdgeLengths (metric) -> algorithm -> (result, Report)`.
//!
//! * [`mesh`]: triangle soups, I/O, validation, explicit repairs, half-edge connectivity, built-in meshes.
//! * [`topology`]: Euler characteristic, genus, boundaries, tree–cotree generators, cut graphs, slicing.
//! * [`metric`]: everything computed from edge lengths (angles, areas, curvature).
//! * [`dec`]: discrete exterior calculus (d0, d1, cotangent Laplacian, wedge, star-wedge).
//! * [`linalg`]: sparse assembly and solvers on faer.
//! * [`exact`]: adaptive-precision predicates (f64 filter, exact / MPFR fallback).
//! * [`hyperbolic`]: Möbius maps, cross ratios, Poincaré/Klein models, cosine laws, mass centers.
//! * [`maps`]: harmonic maps, spherical maps, holomorphic 1-forms, slit maps.
//! * [`ricci`]: discrete Ricci flow, isometric layout, deck and Fuchsian groups.
//! * [`diffusion`]: the Laplace–Beltrami spectrum (ch. 6).
//! * [`render`]: PNG/SVG pictures from plain data.
//!
//! Conventions (stated once): the hyperbolic plane has curvature −1 (distance
//! `2·atanh|(z1−z2)/(1−z̄1 z2)|` in the Poincaré disk); the cotangent Laplacian is positive
//! semi-definite with `L_ij = −½(cot α_ij + cot β_ij)`; faces are counter-clockwise.

// Tolerances are tested in the negated form `!(x <= tol)` on purpose: it is true for NaN, so
// a non-finite value fails the check or takes the error path instead of passing it silently.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod mesh;
pub mod topology;
pub mod metric;
pub mod dec;
pub mod linalg;
pub mod exact;
pub mod hyperbolic;
pub mod maps;
pub mod ricci;
pub mod registration;
pub mod render;
pub mod report;

pub use error::Error;
pub use mesh::{Mesh, VertexId, FaceId, EdgeId, HalfedgeId};
pub use mesh::halfedge::HalfEdgeMesh;
pub use report::Report;
pub mod walks;
pub mod diffusion;

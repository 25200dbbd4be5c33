//! `conformal.flatten`: the dispatch of `conformal flatten` on an in-memory mesh, without
//! files or pictures. The dispatch itself is the library's
//! (`conformal::diffusion::flatten_dispatch`), the one function `src/cli/flatten.rs` calls
//! too, so the same input gives the same bits (tested from Python on `face.off`).
pub use conformal::diffusion::flatten_dispatch::{flatten, FlattenError, FlattenOptions};

//! Fuzz target: the `verify` crate's checkers (mesh structure, flips, Beltrami coefficients,
//! Gauss–Bonnet, triangle inequality) on small valid and degenerate meshes and arbitrary UVs,
//! sphere points and lengths (see `verify_check::check_verify`), cross-checked against the
//! library's own exact predicates and validation; never a panic, never NaN.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../verify_check.rs"]
mod verify_check;

fuzz_target!(|data: &[u8]| {
    verify_check::check_verify(data);
});

//! Fuzz target: the maps behind `conformal flatten` (disk, sphere, torus, rect on a disk and
//! on a cylinder, annulus, slit) on small perturbed and degenerate meshes (see
//! `flatten_check::check_flatten`): a result whose numbers are finite and whose invariants
//! hold, or a typed error; never a panic, never NaN.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../flatten_check.rs"]
mod flatten_check;

fuzz_target!(|data: &[u8]| {
    let _ = flatten_check::check_flatten(data);
});

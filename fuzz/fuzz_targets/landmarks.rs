//! Fuzz target: landmark files on small built-in meshes (see
//! `landmarks_check::check_landmarks`): the reader gives accepted curves that obey the format
//! or a typed error naming an existing line; accepted curves round-trip, cut with passing
//! checks and consistent maps; never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../landmarks_check.rs"]
mod landmarks_check;

fuzz_target!(|data: &[u8]| {
    landmarks_check::check_landmarks(data);
});

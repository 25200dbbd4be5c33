//! Fuzz target: random small landmark sets on random small meshes through
//! `registration::register` (see `register_check::check_register`): a `Registration` with
//! valid weights and passing checks, or a typed error; never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../register_check.rs"]
mod register_check;

fuzz_target!(|data: &[u8]| {
    register_check::check_register(data);
});

//! Seeds for the property tests (tests/cosine_law.rs, tests/predicates.rs,
//! tests/hyperbolic.rs). Every proptest and quickcheck campaign runs from a fixed seed, so CI
//! sees the same cases on every run; set `CONFORMAL_TEST_SEED=<u64>` to explore other cases
//! (the same value replays them).
#![allow(dead_code)]
use proptest::test_runner::{Config as ProptestConfig, RngSeed};
use quickcheck::{Gen, QuickCheck};

/// The seed of one campaign: `salt` names it, `CONFORMAL_TEST_SEED` (default 0) moves all.
pub fn test_seed(salt: u64) -> u64 {
    let base = std::env::var("CONFORMAL_TEST_SEED").ok().and_then(|s| s.parse::<u64>().ok()).unwrap_or(0);
    base.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ salt
}

/// A proptest configuration with `cases` cases from the campaign `salt`'s seed; failures
/// are not persisted to files (the seed replays them).
pub fn proptest_cfg(cases: u32, salt: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(test_seed(salt)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A quickcheck runner with `tests` passing cases (up to `max_tests` tries) from the
/// campaign `salt`'s seed.
pub fn quickcheck(tests: u64, max_tests: u64, salt: u64) -> QuickCheck {
    QuickCheck::new().tests(tests).max_tests(max_tests).rng(Gen::from_size_and_seed(100, test_seed(salt)))
}

//! The CLI modules reused verbatim (same code as the `conformal` binary, so that the Python
//! verdict, `verify` checks and hits parsing cannot drift from the command line).
#![allow(dead_code)]

#[path = "../../src/cli/verdict.rs"]
pub mod verdict;

/// `verdict::finish` clears the binary's spinner (`src/cli/progress.rs`); Python shows none.
pub mod progress {
    pub fn clear() {}
}

#[path = "../../src/cli/verify.rs"]
pub mod verify_cmd;

#[path = "../../src/cli/locate.rs"]
pub mod locate;

#[path = "../../src/cli/pants_report.rs"]
pub mod pants_report;

#[path = "../../src/cli/info.rs"]
pub mod info;

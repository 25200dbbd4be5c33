//! The common result type of every checker.
use serde::{Deserialize, Serialize};

/// One invariant check: what was measured, against which tolerance, and whether it passed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Stable machine-readable name, e.g. `gauss_bonnet_residual`.
    pub name: String,
    /// The measured value (a residual, a count, ...).
    pub value: f64,
    /// The tolerance the value is compared against (`value <= tolerance` passes).
    pub tolerance: f64,
    /// Whether the check passed.
    pub pass: bool,
    /// Free-form detail (which element was worst, ...).
    pub detail: String,
    /// Why the tolerance is what it is (derived from the algorithm, or a bound it promises).
    #[serde(default)]
    pub reason: String,
}

impl Check {
    /// A check that passes when `value <= tolerance` (NaN never passes). A tolerance that is
    /// not finite, or is `f64::MAX`, is not a check: it never passes, and the detail says so
    /// (informational numbers belong in a report's measurements).
    pub fn at_most(name: &str, value: f64, tolerance: f64, detail: impl Into<String>) -> Check {
        let mut detail = detail.into();
        let bounded = tolerance.is_finite() && tolerance < f64::MAX;
        if !bounded {
            detail.push_str("; invalid check: the tolerance must be finite");
        }
        Check { name: name.to_string(), value, tolerance, pass: bounded && value <= tolerance, detail, reason: String::new() }
    }

    /// The same check with the reason for its tolerance.
    pub fn because(mut self, reason: impl Into<String>) -> Check {
        self.reason = reason.into();
        self
    }
}

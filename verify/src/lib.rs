//! # verify — independent invariant checkers
//!
//! Checkers on plain data (positions `&[[f64;3]]`, triangles `&[[u32;3]]`, UVs `&[[f64;2]]`,
//! per-face or per-edge lengths, 2×2 complex matrices, probability vectors). The crate does not
//! import the `conformal` library: every quantity a check needs (orientation, angles, cotangent
//! weights, χ) is re-derived here with its own formulas and its own exact predicates, so a bug in
//! an algorithm cannot hide behind the same bug in its checker, and any tool's output can be
//! checked.
//!
//! Every checker returns a [`check::Check`] (name, value, tolerance, pass, detail) or a richer
//! report that converts into one. Checkers never panic on malformed input: a malformed input
//! gives a failing check whose `value` is [`UNBOUNDED`] and whose `detail` names the element.
//!
//! Conventions shared by all modules:
//! * a face `[v0, v1, v2]` has per-face lengths `l` with `l[k]` the length of the side
//!   **opposite** corner `k` (`l[0] = |v1 v2|`, `l[1] = |v2 v0|`, `l[2] = |v0 v1|`);
//! * the hyperbolic plane has curvature −1 (Poincaré-disk distance `2·atanh|(z−w)/(1−z̄w)|`);
//! * an edge list `&[[u32;2]]` is oriented tail → head, and a 1-form value on it is the
//!   integral from tail to head.

// Tolerances are tested in the negated form `!(x <= tol)` on purpose: it is true for NaN, so
// a non-finite value fails the check or takes the error path instead of passing it silently.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod check;
pub mod error;
pub mod exact;
pub mod lengths;
pub mod mesh;
pub mod triangle_inequality;
pub mod gauss_bonnet;
pub mod laplacian;
pub mod flips;
pub mod cauchy_riemann;
pub mod forms;
pub mod periods;
pub mod fuchsian;
pub mod harmonic_measure;
pub mod intersections;
pub mod distortion;
pub mod maps;
pub mod layout;
pub mod relation;
pub mod pants;
pub mod spectrum;
pub mod registration;

pub use check::Check;
pub use error::InputError;

/// The value a failing check reports when the measured quantity is undefined or unbounded
/// (malformed input, a singular matrix, a degenerate face). It is `f64::MAX` rather than
/// infinity so that every check stays serialisable as JSON.
pub const UNBOUNDED: f64 = f64::MAX;

/// A failing check for an input the checker could not evaluate.
pub(crate) fn failed(name: &str, tolerance: f64, detail: impl Into<String>) -> Check {
    Check { name: name.to_string(), value: UNBOUNDED, tolerance, pass: false, detail: detail.into(), reason: String::new() }
}

/// Does `x` replace `worst` in a running maximum? True for larger values and for NaN, so a
/// NaN never disappears from a maximum.
pub(crate) fn worse(x: f64, worst: f64) -> bool {
    x.is_nan() || x > worst
}

/// Sanitise a measured value for a check: NaN becomes [`UNBOUNDED`] (and fails), infinities too.
pub(crate) fn finite_or_unbounded(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        UNBOUNDED
    }
}

/// Compensated (Neumaier) sum, so that sum checks do not raise false alarms on long vectors.
pub(crate) fn neumaier_sum<I: IntoIterator<Item = f64>>(xs: I) -> f64 {
    let mut s = 0.0f64;
    let mut c = 0.0f64;
    for x in xs {
        let t = s + x;
        if s.abs() >= x.abs() {
            c += (s - t) + x;
        } else {
            c += (x - t) + s;
        }
        s = t;
    }
    s + c
}

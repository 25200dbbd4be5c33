//! The report every algorithm returns beside its result, and the one verdict policy.
//!
//! # The verdict policy (one for every algorithm)
//!
//! * A report holds **checks** (each a [`Check`] from the independent `verify` crate, with a
//!   finite tolerance and the reason for it), **measurements** (informational numbers such as
//!   angle distortion, energy or reciprocity gaps, never pass/fail), **notes**, **timings**
//!   (seconds per stage) and the reports of nested **stages** (flow → layout → deck group).
//! * A public algorithm whose check fails (anywhere, nested stages included) returns an error
//!   that carries a [`CheckFailure`]: the whole report *and* the result, so a caller can still
//!   inspect what was computed ([`CheckFailure::result`]).
//! * Unless the caller asked for a lenient run: every algorithm's parameters have a
//!   `policy: CheckPolicy` field; with [`CheckPolicy::Lenient`] the algorithm returns `Ok`
//!   whatever its checks say, and its report records `lenient: true`.
//! * The CLI exits 3 when anything it wrote failed a check, printing one line per failed check
//!   on stderr (`check NAME: value V > tolerance T (detail)`), and still writes its outputs.
use serde::{Deserialize, Serialize};
use std::any::Any;
use std::fmt;
use std::sync::Arc;
pub use verify::check::Check;

/// What to do when a check of an algorithm fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckPolicy {
    /// A failed check is an error carrying the report and the result (the default).
    #[default]
    Gate,
    /// Return `Ok` whatever the checks say; the report is marked `lenient`.
    Lenient,
}

impl CheckPolicy {
    /// `Lenient` when `lenient` is true, else `Gate`.
    pub fn lenient_if(lenient: bool) -> CheckPolicy {
        if lenient {
            CheckPolicy::Lenient
        } else {
            CheckPolicy::Gate
        }
    }
}

/// An informational number: reported, never compared against a tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Stable machine-readable name, e.g. `angle_distortion_max`.
    pub name: String,
    /// The measured value.
    pub value: f64,
    /// Units or how it was measured.
    pub detail: String,
}

impl Measurement {
    /// A measurement; a non-finite value is kept as `f64::MAX` with a note, so the report
    /// stays valid JSON.
    pub fn new(name: &str, value: f64, detail: impl Into<String>) -> Measurement {
        let mut detail = detail.into();
        let value = if value.is_finite() {
            value
        } else {
            detail.push_str(&format!(" (value was {value})"));
            f64::MAX
        };
        Measurement { name: name.to_string(), value, detail }
    }
}

/// Seconds spent in one stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Stage name (`flow`, `layout`, ...).
    pub stage: String,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// What an algorithm did: iterations, residuals, the checks it ran (from the `verify` crate),
/// measurements, notes, timings and nested stage reports.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Report {
    /// Name of the algorithm, e.g. `ricci_flow_hyperbolic`.
    pub algorithm: String,
    /// Iterations performed (0 for direct methods).
    pub iterations: usize,
    /// Residual after each iteration (or the final residual of a direct solve).
    pub residuals: Vec<f64>,
    /// Invariant checks that were run, with their values and tolerances.
    pub checks: Vec<Check>,
    /// Informational quantities (never pass/fail).
    #[serde(default)]
    pub measurements: Vec<Measurement>,
    /// Human-readable notes: fallbacks taken, precision used, and so on.
    pub notes: Vec<String>,
    /// Seconds per stage.
    #[serde(default)]
    pub timings: Vec<Timing>,
    /// Reports of nested stages; the verdict covers them too.
    #[serde(default)]
    pub stages: Vec<Report>,
    /// True when the run was asked to be lenient ([`CheckPolicy::Lenient`]).
    #[serde(default)]
    pub lenient: bool,
}

impl Report {
    /// An empty report for the named algorithm.
    pub fn new(algorithm: &str) -> Report {
        Report { algorithm: algorithm.to_string(), ..Default::default() }
    }
    /// True when every check passed, in this report and every nested stage.
    pub fn all_passed(&self) -> bool {
        self.checks.iter().all(|c| c.pass) && self.stages.iter().all(Report::all_passed)
    }
    /// Every failed check, this report's first, then the nested stages' in order.
    pub fn failed_checks(&self) -> Vec<&Check> {
        let mut out: Vec<&Check> = self.checks.iter().filter(|c| !c.pass).collect();
        for s in &self.stages {
            out.extend(s.failed_checks());
        }
        out
    }
    /// Every check, this report's first, then the nested stages'.
    pub fn all_checks(&self) -> Vec<&Check> {
        let mut out: Vec<&Check> = self.checks.iter().collect();
        for s in &self.stages {
            out.extend(s.all_checks());
        }
        out
    }
    /// Find a check by name (this report first, then nested stages).
    pub fn check(&self, name: &str) -> Option<&Check> {
        self.all_checks().into_iter().find(|c| c.name == name)
    }
    /// Append a check.
    pub fn push_check(&mut self, c: Check) {
        self.checks.push(c);
    }
    /// Append a measurement.
    pub fn measure(&mut self, name: &str, value: f64, detail: impl Into<String>) {
        self.measurements.push(Measurement::new(name, value, detail));
    }
    /// Append a note.
    pub fn note(&mut self, s: impl Into<String>) {
        self.notes.push(s.into());
    }
    /// Record the seconds spent in a stage.
    pub fn time(&mut self, stage: &str, seconds: f64) {
        self.timings.push(Timing { stage: stage.to_string(), seconds });
    }
    /// Run `f`, recording its wall-clock time under `stage`.
    pub fn timed<T>(&mut self, stage: &str, f: impl FnOnce() -> T) -> T {
        let t = std::time::Instant::now();
        let out = f();
        self.time(stage, t.elapsed().as_secs_f64());
        out
    }
    /// Append a nested stage report.
    pub fn push_stage(&mut self, r: Report) {
        self.stages.push(r);
    }
    /// Apply the verdict policy: `Ok(result)` when every check passed or `policy` is
    /// lenient (then `self.lenient` is set before the caller stores the report), otherwise the
    /// [`CheckFailure`] carrying a copy of this report and the result.
    pub fn gate<T: Any + Send + Sync>(&self, result: T, policy: CheckPolicy) -> Result<T, Box<CheckFailure>> {
        if policy == CheckPolicy::Lenient || self.all_passed() {
            Ok(result)
        } else {
            Err(Box::new(CheckFailure::new(self.clone(), result)))
        }
    }
}

/// One line per failed check, as the CLI prints them on stderr:
/// `check NAME: value V > tolerance T (detail)`.
pub fn failed_check_line(c: &Check) -> String {
    let detail = c.detail.replace('\n', " ");
    format!("check {}: value {:e} > tolerance {:e} ({})", c.name, c.value, c.tolerance, detail)
}

/// A failed check of an algorithm: its full report and the result it computed.
/// Cloning shares the result; two failures compare equal when their reports' algorithm and
/// checks are equal.
#[derive(Clone)]
pub struct CheckFailure {
    /// The full report (every check, measurement, note, nested stage).
    pub report: Report,
    result: Arc<dyn Any + Send + Sync>,
}

impl PartialEq for CheckFailure {
    fn eq(&self, other: &CheckFailure) -> bool {
        self.report.algorithm == other.report.algorithm && self.report.all_checks() == other.report.all_checks()
    }
}

impl CheckFailure {
    /// Wrap a report and the result that failed its checks.
    pub fn new<T: Any + Send + Sync>(report: Report, result: T) -> CheckFailure {
        CheckFailure { report, result: Arc::new(result) }
    }
    /// The failed checks.
    pub fn failed(&self) -> Vec<&Check> {
        self.report.failed_checks()
    }
    /// The result computed before the checks failed, if it is a `T`.
    pub fn result<T: Any>(&self) -> Option<&T> {
        self.result.downcast_ref::<T>()
    }
    /// Take the result out, if it is a `T` (and this failure was not cloned).
    pub fn into_result<T: Any + Send + Sync>(self) -> Option<T> {
        self.result.downcast::<T>().ok().and_then(|a| Arc::try_unwrap(a).ok())
    }
}

impl fmt::Debug for CheckFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CheckFailure").field("failed", &self.failed()).finish_non_exhaustive()
    }
}

impl fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let failed = self.failed();
        match failed.first() {
            Some(c) => {
                write!(f, "{}: {}", self.report.algorithm, failed_check_line(c))?;
                if failed.len() > 1 {
                    write!(f, " (and {} more failed checks)", failed.len() - 1)?;
                }
                Ok(())
            }
            None => write!(f, "{}: checks failed", self.report.algorithm),
        }
    }
}

impl std::error::Error for CheckFailure {}

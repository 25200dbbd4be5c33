//! The command line's progress spinner: elapsed time and the library's latest stage.
//!
//! The library reports its stages through the `log` facade (`log::info!`, targets under
//! `conformal`: "register: uniformizing the cut source and target", "ricci flow (Hyperbolic):
//! iteration 3, curvature error 2.8e-2", "diffusion: sweep 2, max displacement 1.8e-2", …).
//! [`install`] makes this module the process's logger; [`start`] shows an `indicatif` spinner
//! on stderr whose message is the latest such record. indicatif draws nothing when stderr is
//! not a terminal, so scripts that capture stderr see only the command's own lines
//! (`tests/register_cli.rs`; the records themselves: `tests/progress_log.rs`). [`clear`]
//! removes the spinner before a command writes its results: `verdict::finish`, where every
//! subcommand's output starts (the demo before its summary line), and `run` on an error.
use std::sync::Mutex;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The spinner shown now, if any.
static CURRENT: Mutex<Option<ProgressBar>> = Mutex::new(None);

/// The logger: records at `Info` or above from the library's targets become the spinner's
/// message; every other record is dropped.
struct StageLogger;

impl log::Log for StageLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Info && metadata.target().starts_with("conformal")
    }

    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        if let Ok(slot) = CURRENT.lock() {
            if let Some(bar) = slot.as_ref() {
                bar.set_message(record.args().to_string());
            }
        }
    }

    fn flush(&self) {}
}

static LOGGER: StageLogger = StageLogger;

/// Make the spinner's logger the process's logger (once; a second call, or a logger already
/// set, changes nothing).
pub(crate) fn install() {
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(log::LevelFilter::Info);
    }
}

/// Show a spinner for the subcommand `what` on stderr (hidden when stderr is not a terminal).
pub(crate) fn start(what: &str) {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed:>4} {wide_msg}") {
        bar.set_style(style);
    }
    bar.set_message(format!("{what}: starting"));
    bar.enable_steady_tick(Duration::from_millis(120));
    if let Ok(mut slot) = CURRENT.lock() {
        if let Some(old) = slot.replace(bar) {
            old.finish_and_clear();
        }
    }
}

/// Remove the spinner (before a command writes to stdout or stderr); no-op without one.
pub(crate) fn clear() {
    if let Ok(mut slot) = CURRENT.lock() {
        if let Some(bar) = slot.take() {
            bar.finish_and_clear();
        }
    }
}

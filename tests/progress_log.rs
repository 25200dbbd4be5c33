//! The library's stage records (`log::info!`, the CLI spinner's messages, `src/cli/progress.rs`):
//! a landmarked registration reports its stages in pipeline order, one record per diffusion
//! sweep and one per Newton iteration of its Ricci flows. Its own test binary: the logger is
//! process-wide. Planted by hand: the diffusion's record of an accepted sweep left out fails
//! the per-sweep count (0 of 4 sweeps recorded).
use std::sync::Mutex;

use conformal::registration::synthetic::{landmarked_pair, PairParams};
use conformal::registration::{register, Method, RegisterParams};

static RECORDS: Mutex<Vec<String>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() <= log::Level::Info && m.target().starts_with("conformal")
    }
    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata()) {
            RECORDS.lock().unwrap().push(r.args().to_string());
        }
    }
    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;

#[test]
fn a_landmarked_registration_records_its_stages_sweeps_and_iterations() {
    log::set_logger(&CAPTURE).unwrap();
    log::set_max_level(log::LevelFilter::Info);
    let face = conformal::mesh::io::read(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/face.off"))).unwrap();
    let pair = landmarked_pair(&face, &PairParams::default()).unwrap();
    let params = RegisterParams { method: Method::Hyperbolic, landmarks_src: pair.landmarks_src.clone(), landmarks_tgt: pair.landmarks_tgt.clone(), ..RegisterParams::default() };
    let reg = register(&pair.source, &pair.target, &params).unwrap();
    let rec = RECORDS.lock().unwrap().clone();
    // the stages, in pipeline order
    let at = |prefix: &str| rec.iter().position(|m| m.starts_with(prefix)).unwrap_or_else(|| panic!("no record {prefix:?} in {rec:#?}"));
    let stages = ["register: cut along the landmarks", "register: correspondence", "register: harmonic map diffusion", "register: locating the images"];
    let pos: Vec<usize> = stages.iter().map(|s| at(s)).collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "stages out of order: {pos:?}");
    // one record per sweep, numbered 1..=sweeps, after the diffusion's stage record
    let sweeps: Vec<&String> = rec.iter().filter(|m| m.starts_with("diffusion (")).collect();
    assert_eq!(sweeps.len(), reg.sweeps, "{sweeps:#?}");
    for (k, m) in sweeps.iter().enumerate() {
        assert!(m.contains(&format!("sweep {}, ", k + 1)), "{m}");
    }
    // the flows' Newton iterations: at least the two cut surfaces' iterations in the report
    let flow_iterations: usize = reg.report.stages.iter().filter(|s| s.algorithm.starts_with("landmark_hyperbolic_metric")).map(|s| total_iterations(s)).sum();
    let flows = rec.iter().filter(|m| m.starts_with("ricci flow (Hyperbolic")).count();
    assert!(flow_iterations >= 2 && flows >= flow_iterations, "{flows} flow records for {flow_iterations} iterations");
}

/// Newton iterations of the Ricci flows in a report's stage tree.
fn total_iterations(r: &conformal::report::Report) -> usize {
    let own = if r.algorithm.starts_with("ricci_flow") { r.iterations } else { 0 };
    own + r.stages.iter().map(total_iterations).sum::<usize>()
}

//! Issue 12, Deliver 4: "boundary vertices slide along their boundary geodesic (landmarks stay
//! matched exactly)" for landmark vertices (`registration::LandmarkMode::Sliding`, the
//! default): the two cut copies of each interior landmark vertex slide *together* along the
//! target landmark (one parameter: target edge and fraction), the tips fixed. On the generated
//! face.off pair (`registration::synthetic`, vertex-index truth) against the fixed run
//! (`LandmarkMode::Fixed`), and the planted defect of untied copies.
mod support_register;
use support_register::truth_error;
use conformal::registration::synthetic::{landmarked_pair, LandmarkedPair, PairParams};
use conformal::registration::{register, LandmarkMode, Method, RegisterParams, Registration};
use conformal::report::CheckPolicy;
use conformal::Mesh;

fn read(name: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(&format!("../shared/meshes/{name}"))).unwrap()
}

fn run(pair: &LandmarkedPair, mode: LandmarkMode) -> Registration {
    let p = RegisterParams {
        method: Method::Hyperbolic,
        landmarks_src: pair.landmarks_src.clone(),
        landmarks_tgt: pair.landmarks_tgt.clone(),
        landmark_mode: mode,
        policy: CheckPolicy::Lenient,
        ..Default::default()
    };
    register(&pair.source, &pair.target, &p).unwrap()
}

fn check<'a>(r: &'a Registration, name: &str) -> &'a conformal::report::Check {
    r.report.checks.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no check {name}"))
}

fn measure(r: &Registration, name: &str) -> f64 {
    r.report.measurements.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no measurement {name}")).value
}

fn failed(r: &Registration) -> Vec<String> {
    r.report.checks.iter().filter(|c| !c.pass).map(|c| format!("{}={:.3e} ({})", c.name, c.value, c.detail)).collect()
}


fn compare(base: &Mesh, pp: &PairParams) -> (LandmarkedPair, Registration, Registration) {
    let pair = landmarked_pair(base, pp).unwrap();
    let s = run(&pair, LandmarkMode::Sliding);
    let f = run(&pair, LandmarkMode::Fixed);
    let (es, ef) = (s.energy.last().copied().unwrap(), f.energy.last().copied().unwrap());
    let (ts, tf) = (truth_error(&pair, &s), truth_error(&pair, &f));
    eprintln!(
        "{} source vertices: energy sliding {es:.9e} fixed {ef:.9e}; truth (median, p95) sliding {:.4e}/{:.4e} fixed {:.4e}/{:.4e}; sweeps {} vs {}; slide max {:.3e} edges; landmark axis gap {:.3e}",
        pair.source.n_vertices(),
        ts.0,
        ts.1,
        tf.0,
        tf.1,
        s.sweeps,
        f.sweeps,
        measure(&s, "landmark_slide_max"),
        measure(&s, "landmark_initial_axis_gap")
    );
    for c in ["registration_landmark_on_parameter", "registration_landmark_slide_stationary", "registration_landmark_copies_agree", "registration_boundary_on_axis"] {
        let k = check(&s, c);
        eprintln!("  {c} = {:.3e} ({})", k.value, k.detail);
    }
    (pair, s, f)
}

fn assert_sliding_certified(s: &Registration, f: &Registration) {
    assert!(s.report.checks.iter().all(|c| c.pass), "sliding failed {:?}", failed(s));
    assert!(f.report.checks.iter().all(|c| c.pass), "fixed failed {:?}", failed(f));
    assert_eq!(s.flipped_faces, 0);
    assert!(s.bijective);
    assert!(s.landmark_mismatch <= 1e-9, "{}", s.landmark_mismatch);
    // the sliding run's checks include the new ones
    for c in ["registration_landmark_on_parameter", "registration_landmark_slide_stationary"] {
        assert!(check(s, c).pass, "{c}");
    }
    // copies of each landmark vertex coincide in 3D within the existing tolerance
    assert!(check(s, "registration_landmark_copies_agree").value <= 1e-9);
    // energy monotone per sweep
    assert!(s.energy.windows(2).all(|w| w[1] <= w[0]), "{:?}", s.energy);
    // more freedom, same functional: the minimum is not above the fixed one (the fixed map
    // is a feasible point of the sliding problem)
    let (es, ef) = (s.energy.last().copied().unwrap(), f.energy.last().copied().unwrap());
    assert!(es <= ef, "sliding energy {es:e} above fixed {ef:e}");
    // the landmark vertices really moved (else the test would not exercise the slide)
    assert!(measure(s, "landmark_slide_max") > 1e-3, "{}", measure(s, "landmark_slide_max"));
}

#[test]
fn sliding_landmarks_on_the_face_pair_pass_every_check_below_the_fixed_energy() {
    let (_, s, f) = compare(&read("face.off"), &PairParams::default());
    assert_sliding_certified(&s, &f);
}

#[test]
fn sliding_landmarks_on_the_4k_face_pair_pass_every_check() {
    let base = conformal::mesh::generate::midpoint_subdivide(&read("face.off")).unwrap();
    let (pair, s, f) = compare(&base, &PairParams::default());
    assert!(pair.source.n_vertices() >= 4000);
    assert_sliding_certified(&s, &f);
}

/// Planted defect: the two copies of each landmark vertex slide each on its own boundary
/// geodesic (untied): they end on different target points and the copies-agree check fails.
#[test]
fn untied_copies_fail_the_copies_agree_check() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let u = run(&pair, LandmarkMode::UntiedPlanted);
    let c = check(&u, "registration_landmark_copies_agree");
    eprintln!("untied: copies gap {:.3e} ({}), failed {:?}", c.value, c.detail, failed(&u));
    assert!(!c.pass, "untied copies should disagree: {:.3e}", c.value);
    let s = run(&pair, LandmarkMode::Sliding);
    assert!(check(&s, "registration_landmark_copies_agree").pass);
}

/// Planted defect for the stationarity check: the same sliding run stopped after one sweep
/// (lenient) is not stationary along the landmarks, and the check says so; the converged run
/// passes it (the test above).
#[test]
fn stopped_slide_fails_the_stationarity_check() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let p = RegisterParams {
        method: Method::Hyperbolic,
        landmarks_src: pair.landmarks_src.clone(),
        landmarks_tgt: pair.landmarks_tgt.clone(),
        max_sweeps: 1,
        policy: CheckPolicy::Lenient,
        ..Default::default()
    };
    let r = register(&pair.source, &pair.target, &p).unwrap();
    let c = check(&r, "registration_landmark_slide_stationary");
    eprintln!("one sweep: {:.3e} ({})", c.value, c.detail);
    assert!(!c.pass, "{c:?}");
}

/// The third generated size (face.off subdivided twice, 16.7k source vertices).
#[test]
fn sliding_landmarks_on_the_16k_face_pair_pass_every_check() {
    let base = conformal::mesh::generate::midpoint_subdivide(&conformal::mesh::generate::midpoint_subdivide(&read("face.off")).unwrap()).unwrap();
    let (pair, s, f) = compare(&base, &PairParams::default());
    assert!(pair.source.n_vertices() >= 16000);
    assert_sliding_certified(&s, &f);
}

/// The CLI: sliding by default, `--landmarks-fixed` selects the fixed landmarks; the report
/// says which (`landmark_mode`), both pass every check, and the sliding energy is not above the
/// fixed one.
#[test]
fn cli_landmarks_fixed_flag() {
    use std::process::Command;
    let d = std::env::temp_dir().join(format!("conformal_register_sliding_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    landmarked_pair(&read("face.off"), &PairParams::default()).unwrap().write(&d).unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let run = |extra: &[&str], rep: &str| -> serde_json::Value {
        let mut a = vec![s(&d.join("source.off")), s(&d.join("target.off")), "--landmarks-src".into(), s(&d.join("landmarks_src.txt")), "--landmarks-tgt".into(), s(&d.join("landmarks_tgt.txt"))];
        a.extend(["-o".into(), s(&d.join(format!("{rep}.tsv"))), "--report".into(), s(&d.join(format!("{rep}.json")))]);
        a.extend(extra.iter().map(|x| x.to_string()));
        let out = Command::new(env!("CARGO_BIN_EXE_conformal")).arg("register").args(&a).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_str(&std::fs::read_to_string(d.join(format!("{rep}.json"))).unwrap()).unwrap()
    };
    let sl = run(&[], "sliding");
    let fx = run(&["--landmarks-fixed"], "fixed");
    assert_eq!(sl["landmark_mode"], "sliding");
    assert_eq!(fx["landmark_mode"], "fixed");
    assert_eq!(sl["all_checks_passed"], true);
    assert_eq!(fx["all_checks_passed"], true);
    let last = |r: &serde_json::Value| r["energy"].as_array().unwrap().last().unwrap().as_f64().unwrap();
    assert!(last(&sl) <= last(&fx), "{} > {}", last(&sl), last(&fx));
    assert!(sl.to_string().contains("registration_landmark_slide_stationary"));
    assert!(!fx.to_string().contains("registration_landmark_slide_stationary"));
}

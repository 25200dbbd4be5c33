//! The hyperbolic registration with landmarks and boundary (issue 12, `registration::landmarked`)
//! on the generated landmarked pairs of `registration::synthetic` (face.off bent and stretched,
//! 3 slit landmarks; the vertex index is the true correspondence), with the Euclidean baseline
//! beside it, and the typed refusals.
use conformal::registration::synthetic::{landmarked_pair, LandmarkedPair, PairParams};
use conformal::registration::{register, Method, RegisterError, RegisterParams, Registration};
use conformal::report::CheckPolicy;
use conformal::Mesh;

fn read(name: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(&format!("../shared/meshes/{name}"))).unwrap()
}

fn params(pair: &LandmarkedPair, method: Method) -> RegisterParams {
    RegisterParams { method, landmarks_src: pair.landmarks_src.clone(), landmarks_tgt: pair.landmarks_tgt.clone(), ..Default::default() }
}

fn summary(r: &Registration) -> String {
    let failed: Vec<String> = r.report.checks.iter().filter(|c| !c.pass).map(|c| format!("{}={:.3e} ({})", c.name, c.value, c.detail)).collect();
    format!("flips {} ratio {:.3e} bijective {} mismatch {:.3e} sweeps {} energy {:?} failed {:?}", r.flipped_faces, r.flipped_area_ratio, r.bijective, r.landmark_mismatch, r.sweeps, r.energy, failed)
}

fn measure(r: &Registration, name: &str) -> f64 {
    r.report.measurements.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no measurement {name}")).value
}

/// Median distance of each source vertex's image from its true partner (the same vertex index
/// on the target) over the target's bounding-box diagonal.
fn median_truth_error(pair: &LandmarkedPair, r: &Registration) -> f64 {
    let (tp, tt) = (pair.target.positions(), pair.target.triangles());
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in tp {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let mut e: Vec<f64> = (0..tp.len())
        .map(|v| {
            let (t, b) = (tt[r.map.target_face[v] as usize], r.map.barycentric[v]);
            let q: Vec<f64> = (0..3).map(|i| b[0] * tp[t[0] as usize][i] + b[1] * tp[t[1] as usize][i] + b[2] * tp[t[2] as usize][i]).collect();
            ((q[0] - tp[v][0]).powi(2) + (q[1] - tp[v][1]).powi(2) + (q[2] - tp[v][2]).powi(2)).sqrt() / diag
        })
        .collect();
    e.sort_by(f64::total_cmp);
    e[e.len() / 2]
}

fn run_both(pp: &PairParams) -> (LandmarkedPair, Registration, Registration) {
    let pair = landmarked_pair(&read("face.off"), pp).unwrap();
    let lenient = RegisterParams { policy: CheckPolicy::Lenient, ..params(&pair, Method::Hyperbolic) };
    let h = register(&pair.source, &pair.target, &lenient).unwrap();
    eprintln!("hyperbolic: {}", summary(&h));
    for m in ["initial_axis_gap", "ear_vertices", "boundary_class_trace_gap", "correspondence_face_relation", "log_area_ratio_p05", "log_area_ratio_median", "log_area_ratio_p95", "angle_distortion_mean"] {
        eprintln!("  {m} = {:.4e}", measure(&h, m));
    }
    eprintln!("  timings {:?}", h.report.timings);
    let e = register(&pair.source, &pair.target, &RegisterParams { policy: CheckPolicy::Lenient, ..params(&pair, Method::Euclidean) }).unwrap();
    eprintln!("euclidean: flips {} ratio {:.3e}", e.flipped_faces, e.flipped_area_ratio);
    eprintln!("median truth error: hyperbolic {:.4e}, euclidean {:.4e}", median_truth_error(&pair, &h), median_truth_error(&pair, &e));
    (pair, h, e)
}

fn assert_certified(pair: &LandmarkedPair, h: &Registration, e: &Registration) {
    assert!(h.report.checks.iter().all(|c| c.pass), "{}", summary(h));
    assert_eq!(h.flipped_faces, 0, "{}", summary(h));
    assert!(h.bijective, "{}", summary(h));
    assert!(h.landmark_mismatch <= 1e-9, "{}", summary(h));
    assert!(h.energy.windows(2).all(|w| w[1] <= w[0]), "{:?}", h.energy);
    assert!(h.sweeps >= 1 && h.sweeps <= 50, "{}", h.sweeps);
    assert_eq!(h.map.target_face.len(), pair.source.n_vertices());
    // the Euclidean baseline's figures beside it, the same as its own run
    assert_eq!(measure(h, "euclidean_flipped_faces") as usize, e.flipped_faces);
    assert_eq!(measure(h, "euclidean_flipped_area_ratio"), e.flipped_area_ratio);
    // the gate accepts it
    let g = register(&pair.source, &pair.target, &params(pair, Method::Hyperbolic)).unwrap();
    assert_eq!(g.map, h.map, "gated and lenient runs differ");
}

#[test]
fn landmarked_pair_is_certified_with_the_euclidean_baseline_beside() {
    let (pair, h, e) = run_both(&PairParams::default());
    assert_certified(&pair, &h, &e);
}

#[test]
fn displaced_landmarks_certified_where_the_euclidean_map_folds() {
    let (pair, h, e) = run_both(&PairParams { displacement: 0.5, ..Default::default() });
    assert!(e.flipped_faces > 0, "the baseline should fold with displaced landmarks");
    assert_certified(&pair, &h, &e);
}

#[test]
fn crosswise_paired_landmarks_are_refused_naming_the_boundary() {
    let mut pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    // pair curve 0 of the source with curve 1 of the target and vice versa (by order)
    for l in pair.landmarks_src.iter_mut().chain(pair.landmarks_tgt.iter_mut()) {
        l.name = None;
    }
    pair.landmarks_tgt.swap(0, 1);
    let r = register(&pair.source, &pair.target, &params(&pair, Method::Hyperbolic));
    match r {
        Err(RegisterError::Correspondence(d)) => assert!(d.contains("boundary") || d.contains("face"), "{d}"),
        Err(e) => panic!("expected a Correspondence error, got {e}"),
        Ok(r) => panic!("crosswise landmarks accepted: {}", summary(&r)),
    }
}

#[test]
fn unpaired_landmarks_and_different_topology_are_typed_errors() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let mut p = params(&pair, Method::Hyperbolic);
    p.landmarks_tgt.pop();
    match register(&pair.source, &pair.target, &p) {
        Err(RegisterError::Landmark(_)) => {}
        other => panic!("expected a Landmark error, got {:?}", other.map(|r| summary(&r))),
    }
    let eight = read("eight.off");
    let p = RegisterParams { landmarks_tgt: Vec::new(), landmarks_src: Vec::new(), ..params(&pair, Method::Hyperbolic) };
    match register(&pair.source, &eight, &p) {
        Err(RegisterError::TopologyMismatch(d)) => assert!(d.contains("genus"), "{d}"),
        other => panic!("expected TopologyMismatch, got {:?}", other.map(|r| summary(&r))),
    }
}

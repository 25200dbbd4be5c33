//! The Euclidean registration baseline (dissertation §4.4.6) on the generated landmarked pairs
//! of `registration::synthetic` (face.off bent and stretched, 3 landmark curves; the vertex
//! index is the true correspondence).
use conformal::registration::euclidean::register_euclidean_with_disks;
use conformal::registration::synthetic::{landmarked_pair, LandmarkedPair, PairParams};
use conformal::registration::{register, Method, RegisterError, RegisterParams, Registration};
use conformal::report::CheckPolicy;
use conformal::topology::landmarks::{LandmarkError, LandmarkKind};
use conformal::{HalfEdgeMesh, Mesh, VertexId};

fn read(name: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(&format!("../shared/meshes/{name}"))).unwrap()
}

fn params(pair: &LandmarkedPair) -> RegisterParams {
    RegisterParams {
        method: Method::Euclidean,
        landmarks_src: pair.landmarks_src.clone(),
        landmarks_tgt: pair.landmarks_tgt.clone(),
        ..Default::default()
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The independent flip count: `verify::flips` on the source triangles with the source
/// vertices' images in the target disk chart.
fn independent_flips(pair: &LandmarkedPair, p: &RegisterParams) -> usize {
    let p = RegisterParams { policy: CheckPolicy::Lenient, ..p.clone() };
    let (_, d) = register_euclidean_with_disks(&pair.source, &pair.target, &p).unwrap();
    let f = verify::flips::flip_report(pair.source.triangles(), &d.source_uv, verify::flips::ExpectedOrientation::CounterClockwise);
    f.flipped + f.zero_area + f.invalid
}

/// Distance of `p` from the polyline of the target curve.
fn polyline_distance(p: [f64; 3], pts: &[[f64; 3]]) -> f64 {
    pts.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1] + (p[2] - a[2]) * d[2]) / dd).clamp(0.0, 1.0);
            dist(p, [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]])
        })
        .fold(f64::INFINITY, f64::min)
}

fn measurement(r: &Registration, name: &str) -> f64 {
    r.report.measurements.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no measurement {name}")).value
}

#[test]
fn generated_pair_matches_landmarks_exactly_without_folds() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    assert_eq!(pair.landmarks_src.len(), 3);
    assert_eq!(pair.landmarks_src, pair.landmarks_tgt);
    let r = register(&pair.source, &pair.target, &params(&pair)).unwrap();
    assert!(r.report.all_passed(), "{:?}", r.report.failed_checks());
    assert_eq!(r.method, Method::Euclidean);
    assert_eq!(r.sweeps, 0);
    assert_eq!(r.energy.len(), 2);
    assert!(r.landmark_mismatch <= 1e-12, "landmark mismatch {}", r.landmark_mismatch);
    // every landmark vertex lands on the paired target curve (independently of the library's
    // arc-length partner: distance to the curve's polyline); the end points on its end points
    let img = r.map.image_positions(pair.target.positions(), pair.target.triangles());
    for (ls, lt) in pair.landmarks_src.iter().zip(&pair.landmarks_tgt) {
        let poly: Vec<[f64; 3]> = lt.vertices.iter().map(|v| pair.target.positions()[v.idx()]).collect();
        for v in &ls.vertices {
            let d = polyline_distance(img[v.idx()], &poly);
            assert!(d <= 1e-12, "vertex {v}: {d} from its curve");
        }
        for (a, b) in [(ls.vertices[0], lt.vertices[0]), (*ls.vertices.last().unwrap(), *lt.vertices.last().unwrap())] {
            assert!(dist(img[a.idx()], pair.target.positions()[b.idx()]) <= 1e-12);
        }
    }
    assert_eq!(r.flipped_faces, 0, "the gentle pair does not fold");
    assert_eq!(independent_flips(&pair, &params(&pair)), r.flipped_faces);
    assert!(r.bijective);
    assert_eq!(r.flipped_area_ratio, 0.0);
    // distortion is reported, and the bend + 1.35/0.8 stretch is visible in it
    assert!(measurement(&r, "area_log_ratio_mean_abs") > 0.01);
    assert!(measurement(&r, "angle_distortion_mean") > 0.01);
    // the map is a registration, not the truth: the median error to the true correspondence
    // is small against the target's size
    let diag = {
        let p = pair.target.positions();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for q in p {
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        dist(lo, hi)
    };
    let mut e: Vec<f64> = img.iter().zip(pair.target.positions()).map(|(a, b)| dist(*a, *b)).collect();
    e.sort_by(f64::total_cmp);
    // README: median 1.96 of the diagonal 277.4 (0.71 %); asserted within 2x
    assert!(e[e.len() / 2] < 0.014 * diag, "median error {} of diagonal {diag}", e[e.len() / 2]);
}

#[test]
fn identical_surfaces_give_the_identity_and_a_permuted_pairing_is_refused() {
    let base = read("face.off");
    let pair = landmarked_pair(&base, &PairParams::default()).unwrap();
    let same = LandmarkedPair { target: base.clone(), landmarks_tgt: pair.landmarks_src.clone(), ..pair.clone() };
    let r = register(&same.source, &same.target, &params(&same)).unwrap();
    let img = r.map.image_positions(base.positions(), base.triangles());
    let worst = img.iter().zip(base.positions()).map(|(a, b)| dist(*a, *b)).fold(0.0, f64::max);
    assert!(worst <= 1e-9, "identity pair: a vertex moved by {worst}");
    assert_eq!(r.flipped_faces, 0);
    assert!(r.bijective);
    assert!(measurement(&r, "boundary_rotation").abs() == 0.0);

    // planted defect: the pairing of curves 0 and 1 swapped (unnamed, paired by order)
    let mut p = params(&same);
    for l in p.landmarks_src.iter_mut().chain(p.landmarks_tgt.iter_mut()) {
        l.name = None;
    }
    p.landmarks_tgt.swap(0, 1);
    match register(&same.source, &same.target, &p) {
        Err(RegisterError::CheckFailed(f)) => {
            assert!(f.failed().iter().any(|c| c.name == "folds_away_from_landmarks"), "{:?}", f.failed());
            let r = f.result::<Registration>().expect("the failure carries the registration");
            assert!(r.flipped_faces > 0 && !r.bijective);
            assert!(r.landmark_mismatch <= 1e-12, "landmarks still matched to the (wrong) partners");
        }
        other => panic!("a permuted pairing must fail a gating check, got {:?}", other.map(|r| r.flipped_faces)),
    }
    // and lenient returns it with the failed check in the report
    p.policy = CheckPolicy::Lenient;
    let r = register(&same.source, &same.target, &p).unwrap();
    assert!(r.report.check("folds_away_from_landmarks").is_some_and(|c| !c.pass));
    assert!(r.report.lenient);
}

#[test]
fn displaced_landmarks_fold_and_the_folds_are_reported_not_refused() {
    let pair = landmarked_pair(&read("face.off"), &PairParams { displacement: 0.6, ..Default::default() }).unwrap();
    assert_ne!(pair.landmarks_src, pair.landmarks_tgt);
    let r = register(&pair.source, &pair.target, &params(&pair)).expect("folds are measurements, not a gate");
    assert!(r.report.all_passed(), "{:?}", r.report.failed_checks());
    // README: 16 flipped faces, flipped area ratio 0.004; asserted within 2x
    assert!(r.flipped_faces > 0 && r.flipped_faces <= 32, "the displaced constraints fold the Euclidean map: {}", r.flipped_faces);
    assert!(!r.bijective);
    assert!(r.flipped_area_ratio > 0.0 && r.flipped_area_ratio < 0.008, "{}", r.flipped_area_ratio);
    assert_eq!(measurement(&r, "flipped_faces") as usize + measurement(&r, "zero_area_faces") as usize, r.flipped_faces);
    assert_eq!(independent_flips(&pair, &params(&pair)), r.flipped_faces);
    assert!(r.landmark_mismatch <= 1e-12, "landmark mismatch {}", r.landmark_mismatch);
    // the target curves are really elsewhere: the images of the source landmarks are far from
    // the true corresponding vertices
    let img = r.map.image_positions(pair.target.positions(), pair.target.triangles());
    let v = pair.landmarks_src[0].vertices[0].idx();
    assert!(dist(img[v], pair.target.positions()[v]) > 1.0);
}

#[test]
fn without_landmarks_the_map_is_the_composition_of_the_disk_maps() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let p = RegisterParams { method: Method::Euclidean, ..Default::default() };
    let r = register(&pair.source, &pair.target, &p).unwrap();
    assert!(r.report.all_passed());
    assert_eq!(r.landmark_mismatch, 0.0);
    assert_eq!(r.flipped_faces, 0);
    assert!(r.bijective);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let eight = read("eight.off");
    // different topology
    let p = params(&pair);
    let e = register(&pair.source, &eight, &RegisterParams { landmarks_tgt: vec![], landmarks_src: vec![], ..p.clone() }).unwrap_err();
    assert!(matches!(e, RegisterError::TopologyMismatch(ref s) if s.contains("genus 2")), "{e}");
    // both non-disks: unsupported, says what is
    let e = register(&eight, &eight, &RegisterParams { method: Method::Euclidean, ..Default::default() }).unwrap_err();
    assert!(matches!(e, RegisterError::Unsupported { method: "euclidean", ref detail } if detail.contains("topological disks")), "{e}");
    // unpaired landmarks
    let mut q = p.clone();
    q.landmarks_tgt.pop();
    assert!(matches!(register(&pair.source, &pair.target, &q), Err(RegisterError::Landmark(LandmarkError::Unpaired { .. }))));
    // landmarks that cross (share a vertex)
    let mut q = p.clone();
    let shared = q.landmarks_src[0].vertices[1];
    q.landmarks_src[1].vertices.insert(0, shared);
    let e = register(&pair.source, &pair.target, &q).unwrap_err();
    assert!(
        matches!(e, RegisterError::Landmark(LandmarkError::Crossing { .. }) | RegisterError::Landmark(LandmarkError::NotAnEdge { .. })),
        "{e}"
    );
    // a landmark on the boundary
    let he = HalfEdgeMesh::new(&pair.source).unwrap();
    let b0 = he.tail(he.boundary_loops()[0][0]);
    let b1 = he.head(he.boundary_loops()[0][0]);
    let b2 = he.head(he.boundary_loops()[0][1]);
    let mut q = p.clone();
    q.landmarks_src[0].vertices = vec![b0, b1, b2];
    assert!(matches!(register(&pair.source, &pair.target, &q), Err(RegisterError::Landmark(LandmarkError::OnBoundary { .. }))));
    // kinds differ
    let mut q = p.clone();
    q.landmarks_tgt[0].kind = LandmarkKind::Loop;
    assert!(register(&pair.source, &pair.target, &q).is_err());
    // loops are refused by the baseline
    let mut q = p.clone();
    q.loops_src = q.landmarks_src.clone();
    assert!(matches!(register(&pair.source, &pair.target, &q), Err(RegisterError::Unsupported { .. })));
    let _ = VertexId::from_idx(0);
}

#[test]
fn the_generator_is_deterministic_and_its_files_read_back() {
    let base = read("face.off");
    let a = landmarked_pair(&base, &PairParams { displacement: 0.6, ..Default::default() }).unwrap();
    let b = landmarked_pair(&base, &PairParams { displacement: 0.6, ..Default::default() }).unwrap();
    assert_eq!(a.target.positions(), b.target.positions());
    assert_eq!(a.landmarks_tgt, b.landmarks_tgt);
    assert_eq!(a.source.triangles(), a.target.triangles());
    let dir = std::env::temp_dir().join(format!("conformal_synth_{}", std::process::id()));
    a.write(&dir).unwrap();
    let t = conformal::mesh::io::read(&dir.join("target.off")).unwrap();
    let he = HalfEdgeMesh::new(&t).unwrap();
    let l = conformal::topology::landmarks::read_landmarks(&dir.join("landmarks_tgt.txt"), &he).unwrap();
    assert_eq!(l.iter().map(|x| &x.vertices).collect::<Vec<_>>(), a.landmarks_tgt.iter().map(|x| &x.vertices).collect::<Vec<_>>());
    // the deformation is not rigid: edge lengths change by more than 10 %
    let he0 = HalfEdgeMesh::new(&a.source).unwrap();
    let l0 = conformal::metric::EdgeLengths::from_positions(&he0, a.source.positions()).unwrap();
    let l1 = conformal::metric::EdgeLengths::from_positions(&he0, a.target.positions()).unwrap();
    let max_ratio = l0.as_slice().iter().zip(l1.as_slice()).map(|(x, y)| (y / x).max(x / y)).fold(0.0, f64::max);
    assert!(max_ratio > 1.1, "{max_ratio}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `register_euclidean_initial` (the hyperbolic pipeline's φ) is the full baseline without the
/// distortion measurements: the same map bits, flips, checks and every other measurement, on a
/// folding pair; planted: a different pair's map is not the same.
#[test]
fn the_initial_correspondence_variant_is_the_baseline_without_distortion() {
    use conformal::registration::euclidean::{register_euclidean, register_euclidean_initial};
    let pair = landmarked_pair(&read("face.off"), &PairParams { displacement: 0.6, ..Default::default() }).unwrap();
    let p = params(&pair);
    let full = register_euclidean(&pair.source, &pair.target, &p).unwrap();
    let init = register_euclidean_initial(&pair.source, &pair.target, &p).unwrap();
    let bits = |r: &Registration| (r.map.target_face.clone(), r.map.barycentric.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>());
    assert_eq!(bits(&full), bits(&init));
    assert!(full.flipped_faces > 0);
    assert_eq!((full.flipped_faces, full.flipped_area_ratio.to_bits(), full.bijective), (init.flipped_faces, init.flipped_area_ratio.to_bits(), init.bijective));
    assert_eq!(full.energy, init.energy);
    assert_eq!(full.report.checks, init.report.checks);
    let distortion = |n: &str| n.starts_with("area_") || n.starts_with("angle_distortion");
    let kept: Vec<_> = full.report.measurements.iter().filter(|m| !distortion(&m.name)).cloned().collect();
    assert!(kept.len() < full.report.measurements.len());
    assert_eq!(kept, init.report.measurements);
    let other = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let o = register_euclidean_initial(&other.source, &other.target, &params(&other)).unwrap();
    assert_ne!(bits(&o), bits(&full));
}

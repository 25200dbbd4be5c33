//! The Euclidean registration baseline (§4.4.6) on generated landmarked pairs.
use conformal::registration::synthetic::{landmarked_pair, PairParams};
use conformal::registration::{register, Method, RegisterParams};
use conformal::report::CheckPolicy;
use conformal::Mesh;

fn face() -> Mesh {
    conformal::mesh::io::read(std::path::Path::new("../shared/meshes/face.off")).unwrap()
}

#[test]
fn explore() {
    let base = face();
    for (name, pp) in [
        ("gentle", PairParams::default()),
        ("displaced", PairParams { displacement: 0.35, ..Default::default() }),
        ("displaced0.6", PairParams { displacement: 0.6, ..Default::default() }),
    ] {
        let pair = landmarked_pair(&base, &pp).unwrap();
        for perm in [false, true] {
            let mut lt = pair.landmarks_tgt.clone();
            if perm {
                lt.swap(0, 1);
                for l in lt.iter_mut() { l.name = None; }
            }
            let mut ls = pair.landmarks_src.clone();
            if perm { for l in ls.iter_mut() { l.name = None; } }
            let p = RegisterParams { method: Method::Euclidean, landmarks_src: ls, landmarks_tgt: lt, policy: CheckPolicy::Lenient, ..Default::default() };
            let r = register(&pair.source, &pair.target, &p).unwrap();
            let tv = r.map.image_positions(pair.target.positions(), pair.target.triangles());
            let mut err: Vec<f64> = tv.iter().zip(pair.target.positions()).map(|(a, b)| ((a[0]-b[0]).powi(2)+(a[1]-b[1]).powi(2)+(a[2]-b[2]).powi(2)).sqrt()).collect();
            err.sort_by(|a, b| a.total_cmp(b));
            eprintln!("{name} perm={perm}: flips {} ratio {:.4} mismatch {:.3e} bij {} median err {:.4} p95 {:.4} failed {:?} lens {:?}", r.flipped_faces, r.flipped_area_ratio, r.landmark_mismatch, r.bijective, err[err.len()/2], err[err.len()*95/100], r.report.failed_checks().iter().map(|c| c.name.clone()).collect::<Vec<_>>(), pair.landmarks_src.iter().map(|l| l.vertices.len()).collect::<Vec<_>>());
        }
    }
}

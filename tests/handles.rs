//! Handle detection and removal on synthetic colons (§6.5.3): every inserted handle found,
//! no false positive, each region holding exactly one handle; after removal genus 0, two
//! boundaries and a rectangle flattening with zero flips.
use conformal::diffusion::colon::{synthetic_colon, Colon, ColonParams};
use conformal::diffusion::handles::{detect_handles, remove_handles, winding_number, HandleParams};
use conformal::diffusion::hdd_metric::{hdd_metric, HddParams};
use conformal::maps::slit::{rectangle_map_with, SlitParams};
use conformal::metric::EdgeLengths;
use conformal::report::CheckPolicy;
use conformal::HalfEdgeMesh;
use std::collections::BTreeSet;

fn run(c: &Colon, hdd: bool) {
    let he = HalfEdgeMesh::new(&c.mesh).unwrap();
    let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
    let lengths = if hdd { hdd_metric(&he, &eu, &HddParams::default()).expect("hdd metric").0.lengths } else { eu };
    let (det, report) = detect_handles(&he, c.mesh.positions(), &lengths, &HandleParams::default()).expect("detection passes its checks");
    assert!(report.all_passed());
    assert!(det.unresolved.is_empty(), "false positives: {:?}", det.unresolved);
    assert_eq!(det.regions.len(), c.handles.len(), "one region per handle");
    let mut matched = vec![0usize; c.handles.len()];
    for (ri, r) in det.regions.iter().enumerate() {
        let vs: BTreeSet<u32> = r.vertices.iter().copied().collect();
        let inside: Vec<usize> = (0..c.handles.len())
            .filter(|&h| c.handles[h].tube_vertices.iter().any(|v| vs.contains(v)))
            .collect();
        assert_eq!(inside.len(), 1, "region {ri} touches handles {inside:?}");
        let h = inside[0];
        assert!(c.handles[h].tube_vertices.iter().all(|v| vs.contains(v)), "region {ri} holds all of handle {h}");
        assert_eq!(r.genus, 1);
        matched[h] += 1;
    }
    assert!(matched.iter().all(|&m| m == 1), "every handle detected exactly once: {matched:?}");
    let rm = remove_handles(&c.mesh, &det.regions).unwrap();
    assert_eq!(rm.genus_before, c.handles.len());
    assert_eq!(rm.genus_after, 0);
    assert_eq!(rm.boundaries_after, 2);
    let he2 = HalfEdgeMesh::new(&rm.mesh).unwrap();
    assert_eq!(he2.euler_characteristic(), 0, "a cylinder");
    let l2 = EdgeLengths::from_positions(&he2, rm.mesh.positions()).unwrap();
    let (_, rr) = rectangle_map_with(&he2, &l2, &SlitParams { policy: CheckPolicy::Lenient, ..Default::default() }).unwrap();
    let flips = rr.check("layout_flips").expect("flip check");
    assert_eq!(flips.value, 0.0, "{}", flips.detail);
}

fn colon(k: usize, na: usize, nl: usize, seed: u64) -> Colon {
    synthetic_colon(&ColonParams { handles: k, n_around: na, n_along: nl, seed, ..Default::default() }).unwrap()
}

#[test]
fn ten_handles_hdd_metric() {
    run(&colon(10, 32, 150, 1), true);
}

#[test]
fn ten_handles_euclidean_metric() {
    run(&colon(10, 32, 150, 2), false);
}

#[test]
#[ignore = "large: 25 handles on a 48x300 colon (run with --ignored)"]
fn twenty_five_handles() {
    run(&colon(25, 48, 300, 3), true);
}

#[test]
#[ignore = "large: 50 handles on a 64x400 colon (run with --ignored)"]
fn fifty_handles() {
    run(&colon(50, 64, 400, 4), true);
}

#[test]
fn no_handles_no_false_positive() {
    let c = colon(0, 32, 120, 5);
    let he = HalfEdgeMesh::new(&c.mesh).unwrap();
    let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
    let h = hdd_metric(&he, &eu, &HddParams::default()).unwrap().0.lengths;
    for l in [eu, h] {
        let (det, _) = detect_handles(&he, c.mesh.positions(), &l, &HandleParams::default()).unwrap();
        assert!(det.curvature.singular.is_empty(), "{:?}", det.curvature.singular);
        assert!(det.regions.is_empty());
    }
}

/// Planted defect: regions not allowed to grow cannot contain their handle: the
/// `unresolved_clusters` and `regions_genus_total` checks fail and the error carries them.
#[test]
fn planted_defect_regions_that_cannot_grow_fail_the_checks() {
    let c = colon(3, 24, 100, 6);
    let he = HalfEdgeMesh::new(&c.mesh).unwrap();
    let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
    let e = detect_handles(&he, c.mesh.positions(), &eu, &HandleParams { max_rings: 0, link_rings: 0, ..Default::default() }).unwrap_err();
    let f = e.check_failure().expect("check failure");
    let names: Vec<&str> = f.failed().iter().map(|c| c.name.as_str()).collect();
    assert!(names.contains(&"regions_genus_total"), "{names:?}");
    // the crate-wide error finds the same failure
    let crate_err: conformal::Error = e.into();
    assert!(crate_err.check_failure().is_some_and(|g| g.failed().iter().any(|c| c.name == "regions_genus_total")));
    // the same input with the default growth passes
    assert!(detect_handles(&he, c.mesh.positions(), &eu, &HandleParams::default()).is_ok());
}

#[test]
fn exact_winding_numbers() {
    let sq = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
    assert_eq!(winding_number(&sq), Some(1));
    let rev: Vec<[f64; 2]> = sq.iter().rev().copied().collect();
    assert_eq!(winding_number(&rev), Some(-1));
    let twice: Vec<[f64; 2]> = sq.iter().chain(sq.iter()).copied().collect();
    assert_eq!(winding_number(&twice), Some(2));
    assert_eq!(winding_number(&[[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]), Some(0));
    // the origin on a side: undecidable, never guessed
    assert_eq!(winding_number(&[[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), None);
    // a tiny offset decided exactly
    assert_eq!(winding_number(&[[-1.0, -1e-300], [1.0, -1e-300], [0.0, 1.0]]), Some(1));
}

/// The CLI contract: `colon` writes the mesh and `C.handles.json`; `hdd` writes the metric;
/// `flatten --metric` reads it (and lays out the colon with its handles); `handles --remove`
/// reports genus before/after and the regions.
#[test]
fn cli_colon_hdd_flatten_handles() {
    use std::process::Command;
    let exe = env!("CARGO_BIN_EXE_conformal");
    let dir = std::env::temp_dir().join(format!("hdd_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("c.obj");
    let st = Command::new(exe).args(["colon", "--handles", "3", "--seed", "5", "--faces", "6000", "-o"]).arg(&obj).status().unwrap();
    assert_eq!(st.code(), Some(0));
    let side: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("c.handles.json")).unwrap()).unwrap();
    assert_eq!(side["handles"].as_array().unwrap().len(), 3);
    assert!(side["handles"][0]["centroid"].is_array());
    assert!(side["polyps"].is_array());
    let tsv = dir.join("m.tsv");
    let out = Command::new(exe).args(["hdd"]).arg(&obj).arg("--metric-out").arg(&tsv).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let h: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(h["all_checks_passed"], serde_json::Value::Bool(true));
    assert_eq!(h["eigenvalues"].as_array().unwrap().len(), 50);
    // flatten --metric on the colon with its 3 handles: the layout outside the handle regions
    // (exit 0), the report names the genus and the 3 regions, 0 flips outside them
    let flat = dir.join("flat.obj");
    let frep = dir.join("flat.json");
    let out = Command::new(exe).args(["flatten"]).arg(&obj).args(["--method", "rect", "--metric"]).arg(&tsv).arg("-o").arg(&flat).arg("--report").arg(&frep).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let fr: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&frep).unwrap()).unwrap();
    assert_eq!(fr["genus"], 3);
    assert_eq!(fr["handles"].as_array().unwrap().len(), 3);
    assert_eq!(fr["flipped_faces"], 0);
    assert!(flat.exists());
    let clean = dir.join("clean.obj");
    let out = Command::new(exe).args(["handles"]).arg(&obj).args(["--remove", "-o"]).arg(&clean).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["genus_before"], 3);
    assert_eq!(r["genus_after"], 0);
    let hs = r["handles"].as_array().unwrap();
    assert_eq!(hs.len(), 3);
    for x in hs {
        assert!(x["vertices"].is_array() && x["faces"].is_array() && x["centroid"].is_array());
    }
    // each reported centroid is near one recorded handle centroid
    for x in hs {
        let c: Vec<f64> = x["centroid"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let near = side["handles"].as_array().unwrap().iter().filter(|s| {
            let d: f64 = (0..3).map(|k| (s["centroid"][k].as_f64().unwrap() - c[k]).powi(2)).sum::<f64>().sqrt();
            d < 0.5
        }).count();
        assert_eq!(near, 1);
    }
    // flatten with the metric: the cleaned colon is genus 0, so run it on a cylinder metric
    let cyl = dir.join("cyl.obj");
    assert_eq!(Command::new(exe).args(["colon", "--handles", "0", "--faces", "3000", "-o"]).arg(&cyl).status().unwrap().code(), Some(0));
    let tsv2 = dir.join("m2.tsv");
    assert_eq!(Command::new(exe).args(["hdd"]).arg(&cyl).arg("--metric-out").arg(&tsv2).status().unwrap().code(), Some(0));
    let rep = dir.join("f.json");
    let st = Command::new(exe).args(["flatten"]).arg(&cyl).args(["--method", "rect", "--metric"]).arg(&tsv2).arg("-o").arg(dir.join("f.obj")).arg("--report").arg(&rep).status().unwrap();
    assert_eq!(st.code(), Some(0));
    let f: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    assert!(f["module"].as_f64().unwrap() > 0.0);
    assert_eq!(f["flipped_faces"], 0);
    // a bad metric file is a one-line error, exit 1
    std::fs::write(&tsv2, "edge v0 v1 length\n0 0 1 nan\n").unwrap();
    let st = Command::new(exe).args(["flatten"]).arg(&cyl).args(["--method", "rect", "--metric"]).arg(&tsv2).arg("-o").arg(dir.join("g.obj")).status().unwrap();
    assert_eq!(st.code(), Some(1));
}

/// The single-valued layout of a colon with handles (`diffusion::handle_layout`): with the
/// detected regions left out, the integral of the boundary-basis form closes (1e-8), the
/// path copies differ by the period 2π, 0 flips outside the regions, height/width = module.
/// Planted defects: no regions (the layout integrated across the handles) and one region
/// dropped fail `flips_outside_handles` (the form folds at its zeros); one edge value off by
/// 1e-3 fails `layout_closure_outside_handles`; the boundary period off by 0.1 % fails
/// `cut_translation_error`; the mirrored form fails `flips_outside_handles`; under `Gate` the
/// failure is an error carrying the check.
#[test]
fn handle_layout_closes_outside_the_regions_and_planted_defects_fail() {
    use conformal::diffusion::flatten::FlattenParams;
    use conformal::diffusion::handle_layout::{flatten_with_handles, layout_outside_regions};
    let c = colon(3, 24, 100, 6);
    let he = HalfEdgeMesh::new(&c.mesh).unwrap();
    let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
    let (lay, rep) = flatten_with_handles(&he, c.mesh.positions(), &eu, &FlattenParams::default(), &HandleParams::default()).expect("passes its checks");
    assert!(rep.all_passed());
    assert_eq!(lay.genus, 3);
    assert_eq!(lay.regions.len(), 3);
    assert!(lay.closure_residual < 1e-8, "{}", lay.closure_residual);
    assert!(lay.flips_outside.is_empty());
    assert!((lay.height / lay.width - lay.module).abs() < 1e-12 * lay.module);
    assert_eq!(lay.triangles.len(), he.n_faces());
    let lenient = FlattenParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let run = |f: &conformal::diffusion::flatten::Flattening, regions: &[conformal::diffusion::handles::HandleRegion]| {
        layout_outside_regions(&he, &eu, f, regions, &lenient).unwrap().1
    };
    let passed = |r: &conformal::report::Report, name: &str| r.check(name).unwrap().pass;
    let r = run(&lay.flattening, &lay.regions);
    assert!(r.all_passed());
    // no regions: the layout integrated across the handles folds at them
    let r = run(&lay.flattening, &[]);
    assert!(!passed(&r, "flips_outside_handles"), "{}", r.check("flips_outside_handles").unwrap().detail);
    let r = run(&lay.flattening, &lay.regions[1..]);
    assert!(!passed(&r, "flips_outside_handles"), "one handle left in: {}", r.check("flips_outside_handles").unwrap().detail);
    // a wrong cochain (one edge value off by 1e-3, dη ≠ 0 on its faces): the closure fails
    let mut wrong = lay.flattening.clone();
    let f0 = (0..he.n_faces()).find(|&f| lay.region_of_face[f].is_none()).unwrap();
    let e0 = he.edge(he.face_halfedge(conformal::FaceId::from_idx(f0), 0)).idx();
    wrong.form_im[e0] += 1e-3;
    let r = run(&wrong, &lay.regions);
    let c = r.check("layout_closure_outside_handles").unwrap();
    assert!(!c.pass && c.value > 1e-4, "{}", c.detail);
    // the period around the boundaries off by 0.1 % (the form scaled): the cut translation fails
    let mut shifted = lay.flattening.clone();
    for x in shifted.form_im.iter_mut() {
        *x *= 1.001;
    }
    let r = run(&shifted, &lay.regions);
    assert!(!passed(&r, "cut_translation_error"), "{}", r.check("cut_translation_error").unwrap().detail);
    let mut mirrored = lay.flattening.clone();
    for x in mirrored.form_im.iter_mut() {
        *x = -*x;
    }
    let (_, r) = layout_outside_regions(&he, &eu, &mirrored, &lay.regions, &lenient).unwrap();
    assert!(!r.check("flips_outside_handles").unwrap().pass);
    let e = layout_outside_regions(&he, &eu, &wrong, &lay.regions, &FlattenParams::default()).unwrap_err();
    assert!(e.check_failure().is_some_and(|f| f.failed().iter().any(|c| c.name == "layout_closure_outside_handles")));
}

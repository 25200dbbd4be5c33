//! Issue 9 for the disk, sphere, rectangle, annulus, cylinder and slit maps: a failed check
//! is `MapError::CheckFailed` carrying the report and the result, a lenient run returns `Ok`
//! with `report.lenient`, `conformal flatten` exits 3 with `check NAME:` on stderr; and the
//! conformality check `beltrami_mean_abs_mu ≤ 4h` shrinks with the mesh while a smooth
//! non-conformal stretch of a correct map fails it at two resolutions.
use conformal::maps::harmonic::{conformality_check, disk_harmonic_map, face_lengths, harmonic_functions, DiskMap, DiskMapOptions};
use conformal::maps::periods::CheckTolerances;
use conformal::maps::quadrilateral::{quadrilateral_map, quarter_corners, QuadMap, QuadOptions};
use conformal::maps::slit::{annulus_map_with, rectangle_map_with, slit_map_with, PlanarMap, SlitParams};
use conformal::maps::spherical::{gauss_map, spherical_conformal_map, spherical_heat_flow, SphereMap, SphereOptions};
use conformal::maps::weights::WeightKind;
use conformal::maps::MapError;
use conformal::mesh::validate::{validated_allowing, ProblemKind};
use conformal::mesh::{generate, io};
use conformal::metric::EdgeLengths;
use conformal::report::{CheckFailure, CheckPolicy, Report};
use conformal::{HalfEdgeMesh, Mesh, VertexId};
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_conformal");

fn mesh_path(name: &str) -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/").to_string() + name
}

fn prepare(m: Mesh) -> (Mesh, HalfEdgeMesh, EdgeLengths) {
    let (m, he) = validated_allowing(m, &[ProblemKind::DuplicateVertex]).expect("valid mesh");
    let l = EdgeLengths::from_positions(&he, m.positions()).expect("metric");
    (m, he, l)
}

fn load(name: &str) -> (Mesh, HalfEdgeMesh, EdgeLengths) {
    prepare(io::read(Path::new(&mesh_path(name))).expect("readable"))
}

/// The failure of a gated run, asserting that `check` is among its failed checks.
fn failure<T>(r: Result<T, MapError>, check: &str) -> Box<CheckFailure> {
    match r {
        Err(MapError::CheckFailed(f)) => {
            assert!(f.failed().iter().any(|c| c.name == check), "{check} not among {:?}", f.failed());
            assert!(!f.report.all_passed() && !f.report.lenient);
            f
        }
        Err(e) => panic!("expected CheckFailed({check}), got the error {e}"),
        Ok(_) => panic!("expected CheckFailed({check}), got Ok"),
    }
}

fn assert_lenient(rep: &Report, check: &str) {
    assert!(rep.lenient, "a lenient run says so");
    assert!(rep.failed_checks().iter().any(|c| c.name == check), "{check} must still fail in the report");
}

fn out_dir(tag: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("gating_maps_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `conformal flatten`; returns (exit code, stderr, report JSON if written, OBJ written).
fn flatten(input: &str, method: &str, extra: &[&str], tag: &str) -> (i32, String, Option<serde_json::Value>, bool) {
    let d = out_dir(tag);
    let (obj, rep) = (d.join("out.obj"), d.join("report.json"));
    let _ = std::fs::remove_file(&obj);
    let _ = std::fs::remove_file(&rep);
    let out = Command::new(BIN)
        .arg("flatten")
        .arg(input)
        .args(["--method", method, "-o"])
        .arg(&obj)
        .arg("--report")
        .arg(&rep)
        .args(extra)
        .output()
        .expect("run conformal");
    let report = std::fs::read_to_string(&rep).ok().map(|s| serde_json::from_str(&s).expect("JSON"));
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into(), report, obj.exists())
}

/// Exit 3, the failed check on stderr, outputs written, `all_checks_passed: false`; with
/// `--lenient` exit 0, the same stderr line, `lenient: true`.
fn assert_cli_fails(input: &str, method: &str, extra: &[&str], check: &str, tag: &str) {
    let (code, err, rep, wrote) = flatten(input, method, extra, tag);
    assert_eq!(code, 3, "{method} {extra:?}: {err}");
    assert!(err.contains(&format!("check {check}: value ")), "{method}: {err}");
    assert!(wrote, "{method}: the output is written for inspection");
    let rep = rep.expect("report written");
    assert_eq!(rep["all_checks_passed"], false);
    let mut extra = extra.to_vec();
    extra.push("--lenient");
    let (code, err, rep, wrote) = flatten(input, method, &extra, &format!("{tag}_lenient"));
    assert_eq!(code, 0, "{method} --lenient: {err}");
    assert!(err.contains(&format!("check {check}: value ")) && wrote, "{err}");
    assert_eq!(rep.expect("report")["lenient"], true);
}

// ---------------------------------------------------------------- disk

#[test]
fn disk_cotangent_map_of_bunny_fails_flips_and_carries_the_map() {
    let (_m, he, l) = load("bunny.obj");
    let o = DiskMapOptions { fallback: vec![], ..Default::default() };
    let f = failure(disk_harmonic_map(&he, &l, &o), "flips");
    let d = f.result::<DiskMap>().expect("the folded map is inside the error");
    assert_eq!(d.weights, WeightKind::Cotangent);
    assert_eq!(d.quality.flipped_faces, 133);
    assert_eq!(f.report.check("flips").unwrap().value, 133.0);
    let (d2, rep) = disk_harmonic_map(&he, &l, &DiskMapOptions { policy: CheckPolicy::Lenient, ..o }).unwrap();
    assert_lenient(&rep, "flips");
    assert_eq!(d2.uv, d.uv);
    assert_cli_fails(&mesh_path("bunny.obj"), "disk", &["--allow-flips"], "flips", "disk");
}

#[test]
fn disk_checks_all_have_finite_tolerances_and_reasons() {
    for name in ["face.off", "woody.obj", "bunny.obj"] {
        let (_m, he, l) = load(name);
        let (_d, rep) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
        for c in rep.all_checks() {
            assert!(c.tolerance.is_finite() && c.tolerance < f64::MAX, "{name}: {c:?}");
            assert!(!c.reason.is_empty(), "{name}: check {} has no reason", c.name);
        }
        for m in ["angle_distortion_max", "beltrami_p95_abs_mu", "beltrami_mean_over_h", "harmonic_energy"] {
            assert!(rep.measurements.iter().any(|x| x.name == m), "{name}: measurement {m}");
        }
        assert!(rep.check("angle_distortion").is_none(), "angle distortion is a measurement");
    }
}

/// Why the disk map has no conformality check: with the boundary fixed by arc length the
/// harmonic map is not conformal, and its |μ| does not shrink under refinement.
#[test]
fn disk_harmonic_map_is_not_conformal_so_mu_is_measured_not_checked() {
    let (m, he, l) = load("face.off");
    let mut prev = f64::INFINITY;
    for (k, m) in [m.clone(), generate::midpoint_subdivide(&m).unwrap()].into_iter().enumerate() {
        let (_m, he2, l2) = if k == 0 { (m, he.clone(), l.clone()) } else { prepare(m) };
        let (d, rep) = disk_harmonic_map(&he2, &l2, &DiskMapOptions::default()).unwrap();
        let mean = d.quality.area_weighted_beltrami;
        assert!(mean > 0.05 && mean < prev, "face.off refinement {k}: mean |mu| {mean}");
        prev = mean;
        assert!(rep.check("beltrami_mean_abs_mu").is_none());
    }
}

#[test]
fn disk_boundary_and_residual_checks_fail_on_a_planted_defect() {
    let (_m, he, l) = load("face.off");
    let (d, _) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
    let b: Vec<u32> = d.boundary.iter().map(|v| v.0).collect();
    assert!(verify::maps::on_circle("c", &d.uv, &b, [0.0, 0.0], 1.0, 1e-12).pass);
    let mut uv = d.uv.clone();
    uv[d.boundary[3].idx()][0] *= 1.0 + 1e-9;
    assert!(!verify::maps::on_circle("c", &uv, &b, [0.0, 0.0], 1.0, 1e-12).pass);
    // an interior vertex moved off the harmonic solution
    let lap = conformal::maps::weights::laplacian(&he, &l, WeightKind::Cotangent).unwrap();
    let w = triplets(&lap.matrix);
    let mut fixed = vec![false; he.n_vertices()];
    for v in &d.boundary {
        fixed[v.idx()] = true;
    }
    let cols = |uv: &[[f64; 2]]| vec![uv.iter().map(|p| p[0]).collect::<Vec<_>>(), uv.iter().map(|p| p[1]).collect()];
    assert!(verify::maps::dirichlet_residual("r", &w, &cols(&d.uv), &fixed, 1e-8).pass);
    let inner = (0..he.n_vertices()).find(|&v| !fixed[v]).unwrap();
    let mut uv = d.uv.clone();
    uv[inner][1] += 1e-4;
    assert!(!verify::maps::dirichlet_residual("r", &w, &cols(&uv), &fixed, 1e-8).pass);
}

fn triplets(a: &faer::sparse::SparseColMat<usize, f64>) -> Vec<(u32, u32, f64)> {
    let (rows, vals) = (a.row_idx(), a.val());
    let mut out = Vec::new();
    for j in 0..a.ncols() {
        let r = a.col_range(j);
        for (&i, &v) in rows[r.clone()].iter().zip(&vals[r]) {
            if i != j {
                out.push((i as u32, j as u32, -v));
            }
        }
    }
    out
}

#[test]
fn harmonic_functions_residual_is_a_verify_check() {
    let (_m, he, l) = load("face.off");
    let b = he.boundary_loop_vertices(0);
    let vals: Vec<f64> = b.iter().enumerate().map(|(k, _)| (k as f64 * 0.1).sin()).collect();
    let (f, rep) = harmonic_functions(&he, &l, WeightKind::Cotangent, &b, &[vals]).unwrap();
    let c = rep.check("solve_residual").unwrap();
    assert!(c.pass && c.value < 1e-12 && !c.reason.is_empty(), "{c:?}");
    // the same verify check on a planted defect (one interior value off by 1e-6) fails
    let lap = conformal::maps::weights::laplacian(&he, &l, WeightKind::Cotangent).unwrap();
    let mut fixed = vec![false; he.n_vertices()];
    for v in &b {
        fixed[v.idx()] = true;
    }
    let mut g = f[0].clone();
    let inner = (0..he.n_vertices()).find(|&v| !fixed[v]).unwrap();
    g[inner] += 1e-6;
    assert!(!verify::maps::dirichlet_residual("solve_residual", &triplets(&lap.matrix), &[g], &fixed, 1e-8).pass);
}

// ---------------------------------------------------------------- rectangle (quadrilateral)

#[test]
fn quadrilateral_with_tutte_weights_is_not_conformal() {
    let (_m, he, l) = load("face.off");
    let c = quarter_corners(&he, &l).unwrap();
    let o = QuadOptions { weights: WeightKind::Tutte, fallback: vec![], ..Default::default() };
    let f = failure(quadrilateral_map(&he, &l, c, &o), "beltrami_mean_abs_mu");
    let q = f.result::<QuadMap>().expect("the map is inside the error");
    assert_eq!(q.weights, WeightKind::Tutte);
    let (_q, rep) = quadrilateral_map(&he, &l, c, &QuadOptions { policy: CheckPolicy::Lenient, ..o }).unwrap();
    assert_lenient(&rep, "beltrami_mean_abs_mu");
    // the default (cotangent) map of the same quadrilateral passes every check
    let (_q, rep) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
    assert!(rep.all_passed(), "{:?}", rep.failed_checks());
    let corners: Vec<String> = c.iter().map(|v| v.0.to_string()).collect();
    let cs = corners.join(",");
    assert_cli_fails(&mesh_path("face.off"), "rect", &["--weights", "tutte", "--allow-flips", "--corners", &cs], "beltrami_mean_abs_mu", "rect");
}

// ---------------------------------------------------------------- sphere

#[test]
fn sphere_gauss_map_without_flow_fails_and_tutte_map_is_not_conformal() {
    let (m, he, l) = load("spot.obj");
    let g = gauss_map(&he, m.positions()).unwrap();
    let o = SphereOptions { max_flow_steps: 0, ..Default::default() };
    let f = failure(spherical_heat_flow(&he, &l, &g, &o), "beltrami_mean_abs_mu");
    assert!(f.result::<SphereMap>().is_some());
    let (_s, rep) = spherical_heat_flow(&he, &l, &g, &SphereOptions { policy: CheckPolicy::Lenient, ..o }).unwrap();
    assert_lenient(&rep, "beltrami_mean_abs_mu");
    let o = SphereOptions { weights: WeightKind::Tutte, fallback: false, ..Default::default() };
    let f = failure(spherical_conformal_map(&he, &l, &o), "beltrami_mean_abs_mu");
    assert_eq!(f.result::<SphereMap>().unwrap().weights, WeightKind::Tutte);
    let (_s, rep) = spherical_conformal_map(&he, &l, &SphereOptions { policy: CheckPolicy::Lenient, ..o }).unwrap();
    assert_lenient(&rep, "beltrami_mean_abs_mu");
    assert_cli_fails(&mesh_path("spot.obj"), "sphere", &["--weights", "tutte", "--allow-flips"], "beltrami_mean_abs_mu", "sphere");
}

#[test]
fn sphere_mass_center_check_fails_on_a_planted_defect() {
    let (_m, he, l) = load("sphere.off");
    let (s, rep) = spherical_conformal_map(&he, &l, &SphereOptions::default()).unwrap();
    assert!(rep.check("mass_center").unwrap().pass);
    let fl = face_lengths(&he, &l);
    // rotate a cap of points towards the north pole: still on the sphere, no longer centred
    let moved: Vec<[f64; 3]> = s
        .points
        .iter()
        .map(|p| if p[2] > 0.5 { [0.0, 0.0, 1.0] } else { *p })
        .collect();
    let c = verify::maps::mass_center(he.triangles(), &fl, &moved, 1e-9);
    assert!(!c.pass && c.value > 1e-3, "{c:?}");
}

// ---------------------------------------------------------------- annulus, cylinder, slit

fn strict_mu() -> SlitParams {
    SlitParams { tolerances: CheckTolerances { mu: 0.0, ..Default::default() }, ..Default::default() }
}

#[test]
fn annulus_cylinder_and_slit_maps_gate_their_fold_test() {
    let d = out_dir("slit_inputs");
    let cases: Vec<(&str, Mesh, &str)> = vec![
        ("annulus", generate::annulus(0.4, 1.0, 8, 64).unwrap(), "layout_max_abs_mu"),
        ("rect", generate::open_cylinder(1.0, 2.0, 32, 16).unwrap(), "layout_max_abs_mu"),
        ("slit", generate::disk_with_holes(3, 8).unwrap(), "layout_max_abs_mu_away_from_slits"),
    ];
    for (method, m, check) in cases {
        let (m, he, l) = prepare(m);
        let run = |p: &SlitParams| match method {
            "annulus" => annulus_map_with(&he, &l, p),
            "rect" => rectangle_map_with(&he, &l, p),
            _ => slit_map_with(&he, &l, p),
        };
        // the default tolerances pass
        let (_pm, rep) = run(&SlitParams::default()).unwrap_or_else(|e| panic!("{method}: {e}"));
        assert!(rep.all_passed(), "{method}: {:?}", rep.failed_checks());
        for c in rep.all_checks() {
            assert!(c.tolerance.is_finite() && !c.reason.is_empty(), "{method}: {c:?}");
        }
        // |mu| = 0 exactly is not what a discrete map achieves (even the exact cylinder map has
        // |mu| ~ 1e-13 from rounding): a planted defect in the tolerance
        let f = failure(run(&strict_mu()), check);
        let pm = f.result::<PlanarMap>().expect("the map is inside the error");
        assert!(!pm.uv.is_empty());
        let (_pm, rep) = run(&SlitParams { policy: CheckPolicy::Lenient, ..strict_mu() }).unwrap();
        assert_lenient(&rep, check);
        let input = d.join(format!("{method}.obj"));
        io::write(&input, &m, None).unwrap();
        assert_cli_fails(input.to_str().unwrap(), method, &["--max-abs-mu", "0"], check, method);
    }
}

// ---------------------------------------------------------------- conformality under refinement

/// `(check on the map, check on the map stretched by (u, v) ↦ (1.3u, v))`.
fn conformality(tris: &[[u32; 3]], fl: &[[f64; 3]], uv: &[[f64; 2]]) -> (verify::Check, verify::Check, f64) {
    let b = verify::cauchy_riemann::beltrami_lengths(tris, fl, uv);
    let s: Vec<[f64; 2]> = uv.iter().map(|p| [1.3 * p[0], p[1]]).collect();
    let bs = verify::cauchy_riemann::beltrami_lengths(tris, fl, &s);
    (conformality_check(&b), conformality_check(&bs), b.mesh_size)
}

/// The measured value shrinks roughly like h (ratio ≤ 0.7 for h halved), the check passes at
/// both resolutions and the stretched map fails at both.
fn assert_shrinks_and_stretch_fails(what: &str, runs: &[(verify::Check, verify::Check, f64)]) {
    assert_eq!(runs.len(), 2);
    let (c0, s0, h0) = &runs[0];
    let (c1, s1, h1) = &runs[1];
    println!("{what}: mean |mu| {:.3e} (h {h0:.3e}) -> {:.3e} (h {h1:.3e}); stretched {:.3e} -> {:.3e}", c0.value, c1.value, s0.value, s1.value);
    assert!((h1 / h0 - 0.5).abs() < 0.05, "{what}: h {h0} -> {h1} is not halved");
    assert!(c0.pass && c1.pass, "{what}: {c0:?} {c1:?}");
    assert!(c1.value <= 0.7 * c0.value, "{what}: {} -> {} does not shrink like h", c0.value, c1.value);
    assert!(!s0.pass && !s1.pass, "{what}: the stretch passed: {s0:?} {s1:?}");
}

fn refine(m: &Mesh) -> Mesh {
    generate::midpoint_subdivide(m).unwrap()
}

#[test]
fn conformality_of_the_annulus_map_shrinks_and_a_stretch_fails() {
    // a disk with one hole (the round generate::annulus is so regular that its error is at
    // rounding-like 0.01 h and dominated by the polygonal boundary, not by h)
    let m = refine(&generate::disk_with_holes(1, 16).unwrap());
    let runs: Vec<_> = [m.clone(), refine(&m)]
        .into_iter()
        .map(|m| {
            let (_m, he, l) = prepare(m);
            let (pm, _) = annulus_map_with(&he, &l, &SlitParams::default()).unwrap();
            conformality(&pm.triangles, &face_lengths(&he, &l), &pm.uv)
        })
        .collect();
    assert_shrinks_and_stretch_fails("annulus", &runs);
}

#[test]
fn conformality_of_the_rectangle_map_of_woody_shrinks_and_a_stretch_fails() {
    let (m, _, _) = load("woody.obj");
    let runs: Vec<_> = [m.clone(), refine(&m)]
        .into_iter()
        .map(|m| {
            let (_m, he, l) = prepare(m);
            let c = quarter_corners(&he, &l).unwrap();
            let (q, _) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
            assert_eq!(q.weights, WeightKind::Cotangent);
            let keep: Vec<usize> = (0..he.n_faces()).filter(|f| !q.side_ears.iter().any(|e| e.idx() == *f)).collect();
            let fl = face_lengths(&he, &l);
            let tris: Vec<[u32; 3]> = keep.iter().map(|&f| he.triangles()[f]).collect();
            let kfl: Vec<[f64; 3]> = keep.iter().map(|&f| fl[f]).collect();
            conformality(&tris, &kfl, &q.uv)
        })
        .collect();
    assert_shrinks_and_stretch_fails("woody rectangle", &runs);
}

#[test]
fn conformality_of_the_slit_map_of_eight_open_shrinks() {
    let (m, _, _) = load("eight.open.off");
    let mut vals = Vec::new();
    for m in [m.clone(), refine(&m)] {
        let (_m, he, l) = prepare(m);
        let (_pm, rep) = slit_map_with(&he, &l, &SlitParams::default()).unwrap();
        let c = rep.check("beltrami_mean_abs_mu").unwrap().clone();
        assert!(c.pass, "{c:?}");
        vals.push(c.value);
    }
    println!("eight.open slit map: mean |mu| {:.3e} -> {:.3e}", vals[0], vals[1]);
    assert!(vals[1] <= 0.7 * vals[0], "{vals:?}");
}

#[test]
fn conformality_of_the_slit_map_shrinks_and_a_stretch_fails() {
    let m = refine(&generate::disk_with_holes(3, 16).unwrap());
    let runs: Vec<_> = [m.clone(), refine(&m)]
        .into_iter()
        .map(|m| {
            let (_m, he, l) = prepare(m);
            let (pm, rep) = slit_map_with(&he, &l, &SlitParams::default()).unwrap();
            assert!(rep.all_passed(), "{:?}", rep.failed_checks());
            // the faces away from the slits, as in the map's own check
            let mut on_slit = vec![false; he.n_vertices()];
            for b in pm.boundaries.iter().filter(|b| b.role == conformal::maps::slit::BoundaryRole::Slit) {
                for v in he.boundary_loop_vertices(b.loop_index) {
                    on_slit[v.idx()] = true;
                }
            }
            let fl = face_lengths(&he, &l);
            let keep: Vec<usize> = (0..he.n_faces()).filter(|&f| pm.triangles[f].iter().all(|&v| !on_slit[v as usize])).collect();
            let tris: Vec<[u32; 3]> = keep.iter().map(|&f| pm.triangles[f]).collect();
            let kfl: Vec<[f64; 3]> = keep.iter().map(|&f| fl[f]).collect();
            conformality(&tris, &kfl, &pm.uv)
        })
        .collect();
    assert_shrinks_and_stretch_fails("slit (3 holes)", &runs);
}

#[test]
fn sphere_and_rectangle_checks_all_have_finite_tolerances_and_reasons() {
    let (_m, he, l) = load("spot.obj");
    let (_s, rep) = spherical_conformal_map(&he, &l, &SphereOptions::default()).unwrap();
    let (_m, he2, l2) = load("woody.obj");
    let c = quarter_corners(&he2, &l2).unwrap();
    let (_q, rep2) = quadrilateral_map(&he2, &l2, c, &QuadOptions::default()).unwrap();
    for (what, rep, names) in [
        ("sphere", &rep, &["sphere_flips", "on_unit_sphere", "mass_center", "beltrami_max_abs_mu", "beltrami_mean_abs_mu", "beltrami_p95_abs_mu"][..]),
        ("rectangle", &rep2, &["solve_residual", "rectangle_sides", "flips", "beltrami_max_abs_mu", "beltrami_mean_abs_mu", "beltrami_p95_abs_mu"][..]),
    ] {
        for n in names {
            assert!(rep.check(n).is_some(), "{what}: no check {n}");
        }
        for c in rep.all_checks() {
            assert!(c.tolerance.is_finite() && c.tolerance < f64::MAX && !c.reason.is_empty(), "{what}: {c:?}");
        }
        assert!(rep.all_passed(), "{what}: {:?}", rep.failed_checks());
    }
    assert!(rep.check("flow_converged").is_none() && rep.measurements.iter().any(|m| m.name == "flow_last_motion"));
    assert!(rep2.measurements.iter().any(|m| m.name == "module_reciprocity"));
}

#[test]
fn conformality_of_the_sphere_map_of_spot_shrinks_and_a_stretch_fails() {
    let (m, _, _) = load("spot.obj");
    let runs: Vec<_> = [m.clone(), refine(&m)]
        .into_iter()
        .map(|m| {
            let (_m, he, l) = prepare(m);
            let (s, rep) = spherical_conformal_map(&he, &l, &SphereOptions::default()).unwrap();
            assert!(rep.all_passed(), "{:?}", rep.failed_checks());
            let fl = face_lengths(&he, &l);
            let b = verify::cauchy_riemann::beltrami_chordal(he.triangles(), &fl, &s.points);
            // stretch along x, projected back onto the sphere: smooth, not conformal
            let st: Vec<[f64; 3]> = s
                .points
                .iter()
                .map(|p| {
                    let q = [1.3 * p[0], p[1], p[2]];
                    let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                    [q[0] / r, q[1] / r, q[2] / r]
                })
                .collect();
            let bs = verify::cauchy_riemann::beltrami_chordal(he.triangles(), &fl, &st);
            (conformality_check(&b), conformality_check(&bs), b.mesh_size)
        })
        .collect();
    assert_shrinks_and_stretch_fails("spot sphere", &runs);
}

#[test]
fn quadrilateral_sides_and_ears_are_checked_by_verify() {
    let (_m, he, l) = load("face.off");
    let c = quarter_corners(&he, &l).unwrap();
    let (q, rep) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
    assert!(rep.check("rectangle_sides").unwrap().pass);
    assert!(!q.side_ears.is_empty(), "face.off has ears at its corners");
    let ears: Vec<usize> = q.side_ears.iter().map(|f| f.idx()).collect();
    assert!(verify::maps::flips_allowing(he.triangles(), &q.uv, &ears).pass);
    // without the ear allowance the zero-area faces count, and a moved side vertex fails
    assert!(!verify::maps::flips_allowing(he.triangles(), &q.uv, &[]).pass);
    let s0: Vec<u32> = vec![c[0].0];
    let mut uv = q.uv.clone();
    uv[c[0].idx()][1] = 1e-9;
    assert!(!verify::maps::on_line("s", &uv, &s0, 1, 0.0, 1e-12).pass);
    let _ = VertexId(0);
}

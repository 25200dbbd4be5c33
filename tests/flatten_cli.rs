//! `conformal flatten`: runs the binary and checks its outputs (OBJ with `vt` or sphere
//! positions, the JSON report, the PNG) and its exit status on wrong input.
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_conformal");

fn mesh(name: &str) -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/").to_string() + name
}

fn out_dir(tag: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("flatten_cli_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

struct Run {
    code: i32,
    stderr: String,
    report: Option<serde_json::Value>,
    obj: Option<String>,
    png: Option<Vec<u8>>,
}

fn flatten(input: &str, method: &str, extra: &[&str], tag: &str) -> Run {
    let d = out_dir(tag);
    let (obj, rep, png) = (d.join("out.obj"), d.join("report.json"), d.join("pic.png"));
    for p in [&obj, &rep, &png] {
        let _ = std::fs::remove_file(p);
    }
    let out = Command::new(BIN)
        .arg("flatten")
        .arg(input)
        .args(["--method", method, "-o"])
        .arg(&obj)
        .arg("--report")
        .arg(&rep)
        .arg("--png")
        .arg(&png)
        .args(extra)
        .output()
        .expect("run conformal");
    Run {
        code: out.status.code().unwrap_or(-1),
        stderr: String::from_utf8_lossy(&out.stderr).to_string(),
        report: std::fs::read_to_string(&rep).ok().map(|s| serde_json::from_str(&s).expect("report is JSON")),
        obj: std::fs::read_to_string(&obj).ok(),
        png: std::fs::read(&png).ok(),
    }
}

fn count_lines(obj: &str, prefix: &str) -> usize {
    obj.lines().filter(|l| l.starts_with(prefix)).count()
}

fn assert_common(r: &Run, method: &str) -> serde_json::Value {
    assert_eq!(r.code, 0, "{method}: {}", r.stderr);
    let rep = r.report.clone().expect("report written");
    assert_eq!(rep["method"], method);
    for k in ["flipped_faces", "zero_area_faces", "max_beltrami", "mean_beltrami", "harmonic_energy", "checks", "notes"] {
        assert!(!rep[k].is_null(), "{method}: report lacks {k}: {rep}");
    }
    assert_eq!(rep["flipped_faces"], 0, "{method}");
    let png = r.png.as_ref().expect("png written");
    assert!(png.len() > 1000 && png.starts_with(&[0x89, b'P', b'N', b'G']), "{method}: not a PNG");
    rep
}

#[test]
fn face_disk() {
    let r = flatten(&mesh("face.off"), "disk", &[], "disk");
    let rep = assert_common(&r, "disk");
    assert_eq!(rep["zero_area_faces"], 0);
    assert_eq!(rep["weights"], "cotangent");
    assert_eq!(rep["fell_back"], false);
    assert!(rep["max_beltrami"].as_f64().unwrap() < 1.0);
    assert!(rep["all_checks_passed"].as_bool().unwrap());
    assert!(rep.get("module").is_none() && rep.get("tau").is_none());
    let obj = r.obj.unwrap();
    assert_eq!(count_lines(&obj, "vt "), 1180);
    assert_eq!(count_lines(&obj, "v "), 1180);
    assert_eq!(count_lines(&obj, "f "), 2000);
    // every vt inside the unit disk
    for l in obj.lines().filter(|l| l.starts_with("vt ")) {
        let c: Vec<f64> = l.split_whitespace().skip(1).map(|x| x.parse().unwrap()).collect();
        assert!(c[0].hypot(c[1]) <= 1.0 + 1e-12, "{l}");
    }
}

#[test]
fn face_disk_with_other_weights_and_checkerboard() {
    let r = flatten(&mesh("face.off"), "disk", &["--weights", "mean-value", "--color", "checker", "--size", "300"], "mv");
    let rep = assert_common(&r, "disk");
    assert_eq!(rep["weights"], "mean_value");
}

#[test]
fn bunny_disk_reports_the_fallback() {
    let r = flatten(&mesh("bunny.obj"), "disk", &[], "bunny");
    let rep = assert_common(&r, "disk");
    assert_eq!(rep["fell_back"], true);
    assert!(rep["attempts"][0]["flipped_faces"].as_u64().unwrap() > 0);
    assert!(rep["notes"].as_array().unwrap().iter().any(|n| n.as_str().unwrap().contains("fell back")));
    assert_eq!(rep["all_checks_passed"], true);
    assert_eq!(rep["lenient"], false);
    // without fallback, the folded map fails its checks: written for inspection, exit 3
    let r = flatten(&mesh("bunny.obj"), "disk", &["--no-fallback"], "bunny_strict");
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(r.stderr.contains("check flips: value 1.33e2 > tolerance 0e0"), "{}", r.stderr);
    assert!(r.obj.is_some() && r.report.is_some());
    assert_eq!(r.report.unwrap()["all_checks_passed"], false);
}

/// `(vt, faces)` of an OBJ written by `flatten` (0-based faces).
fn read_vt_obj(obj: &str) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let vt = obj
        .lines()
        .filter(|l| l.starts_with("vt "))
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().skip(1).map(|x| x.parse().unwrap()).collect();
            [c[0], c[1]]
        })
        .collect();
    let f = obj
        .lines()
        .filter(|l| l.starts_with("f "))
        .map(|l| {
            let c: Vec<u32> = l.split_whitespace().skip(1).map(|x| x.split('/').next().unwrap().parse::<u32>().unwrap() - 1).collect();
            [c[0], c[1], c[2]]
        })
        .collect();
    (vt, f)
}

#[test]
fn bunny_allow_flips_writes_the_flipped_cotangent_map() {
    let r = flatten(&mesh("bunny.obj"), "disk", &["--allow-flips"], "bunny_flips");
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(r.stderr.contains("check flips:"), "{}", r.stderr);
    let rep = r.report.expect("report written");
    assert_eq!(rep["weights"], "cotangent");
    assert_eq!(rep["fell_back"], false);
    assert_eq!(rep["all_checks_passed"], false);
    // the written file has exactly the flipped faces the report claims, by verify's own count
    let (vt, f) = read_vt_obj(&r.obj.expect("obj written"));
    let fr = verify::flips::flip_report(&f, &vt, verify::flips::ExpectedOrientation::CounterClockwise);
    assert_eq!(fr.flipped as u64, rep["flipped_faces"].as_u64().unwrap());
    assert_eq!(fr.flipped, 133, "README: cotangent flips 133 faces of bunny.obj");
    // lenient: same outputs and failed-check lines, exit 0, the report says lenient
    let r = flatten(&mesh("bunny.obj"), "disk", &["--allow-flips", "--lenient"], "bunny_flips_lenient");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("check flips:"), "{}", r.stderr);
    let rep = r.report.unwrap();
    assert_eq!((rep["lenient"].as_bool(), rep["all_checks_passed"].as_bool()), (Some(true), Some(false)));
}

/// The written rectangle and the reported modules agree: width 1, height `√(M/M̃)` inside
/// the Dirichlet bracket `[1/M̃, M]`, and `M·M̃ ≥ 1` (both are upper bounds).
fn rect_consistent(vt: &[[f64; 2]], rep: &serde_json::Value) -> Result<(), String> {
    let (m, mt) = (rep["module"].as_f64().unwrap(), rep["module_swapped"].as_f64().unwrap());
    let (lo, hi) = vt.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    });
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    if (w - 1.0).abs() > 1e-12 || lo[0].abs() > 1e-12 || lo[1].abs() > 1e-12 {
        return Err(format!("not [0, 1] x [0, h]: {lo:?} .. {hi:?}"));
    }
    if (h - (m / mt).sqrt()).abs() > 1e-12 * h.max(1.0) || h < 1.0 / mt - 1e-12 || h > m + 1e-12 {
        return Err(format!("height {h} vs M = {m}, M~ = {mt}"));
    }
    if m * mt < 1.0 - 1e-12 {
        return Err(format!("M M~ = {} < 1", m * mt));
    }
    Ok(())
}

#[test]
fn face_rect_is_the_quadrilateral_map() {
    let r = flatten(&mesh("face.off"), "rect", &[], "rect");
    let rep = assert_common(&r, "rect");
    let obj = r.obj.clone().unwrap();
    let (vt, _) = read_vt_obj(&obj);
    rect_consistent(&vt, &rep).unwrap();
    // planted defect: a rectangle stretched by 1.3 in height no longer matches its module
    let stretched: Vec<[f64; 2]> = vt.iter().map(|p| [p[0], 1.3 * p[1]]).collect();
    assert!(rect_consistent(&stretched, &rep).is_err());
    assert_eq!(rep["corners"].as_array().unwrap().len(), 4);
    assert_eq!(rep["zero_area_faces"], rep["side_ears"]);
    assert_eq!(rep["all_checks_passed"], true);
    assert_eq!(count_lines(&obj, "vt "), 1180);
    // explicit corners, and bad ones
    let c: Vec<String> = rep["corners"].as_array().unwrap().iter().map(|x| x.to_string()).collect();
    let r2 = flatten(&mesh("face.off"), "rect", &["--corners", &c.join(",")], "rect2");
    assert_eq!(r2.code, 0, "{}", r2.stderr);
    assert_eq!(r2.report.unwrap()["module"], rep["module"]);
    let r3 = flatten(&mesh("face.off"), "rect", &["--corners", "1,2,3"], "rect3");
    assert_eq!(r3.code, 1);
    assert!(r3.stderr.contains("4 comma-separated"), "{}", r3.stderr);
    let r4 = flatten(&mesh("face.off"), "rect", &["--corners", "0,1,2,99999"], "rect4");
    assert_eq!(r4.code, 1);
    assert!(r4.stderr.contains("99999"), "{}", r4.stderr);
}

#[test]
fn face_refuses_methods_that_do_not_apply() {
    for m in ["sphere", "torus", "annulus", "slit"] {
        let r = flatten(&mesh("face.off"), m, &[], &format!("refuse_{m}"));
        assert_eq!(r.code, 1, "{m}");
        assert!(r.stderr.starts_with("error:") && r.stderr.contains("wrong topology"), "{m}: {}", r.stderr);
        assert!(r.obj.is_none(), "{m}: nothing is written on error");
    }
}

#[test]
fn sphere_writes_positions_on_the_unit_sphere() {
    let r = flatten(&mesh("sphere.off"), "sphere", &[], "sphere");
    let rep = assert_common(&r, "sphere");
    assert!(rep["mass_center"].as_f64().unwrap() < 1e-9);
    let e = rep["harmonic_energy"].as_f64().unwrap();
    assert!((e - 4.0 * std::f64::consts::PI).abs() < 0.2, "{e}");
    let obj = r.obj.unwrap();
    assert_eq!(count_lines(&obj, "vt "), 0);
    let vs: Vec<Vec<f64>> = obj
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| l.split_whitespace().skip(1).map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(vs.len(), 482);
    assert!(vs.iter().all(|p| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs() < 1e-12));
}

#[test]
fn torus_reports_tau() {
    let r = flatten(&mesh("torus.off"), "torus", &[], "torus");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.report.as_ref().unwrap()["flipped_faces"], 0);
    let rep = r.report.expect("report");
    let tau = rep["tau"].as_array().expect("tau");
    let (re, im) = (tau[0].as_f64().unwrap(), tau[1].as_f64().unwrap());
    // reduced to the fundamental domain: |re| <= 1/2, |tau| >= 1
    assert!(re.abs() <= 0.5 + 1e-9 && re.hypot(im) >= 1.0 - 1e-9 && im > 0.0, "{re} {im}");
    assert!(count_lines(&r.obj.unwrap(), "vt ") > 1200, "the fundamental domain has more vertices than the torus");
}

#[test]
fn annulus_reports_its_module() {
    let d = out_dir("annulus_in");
    let input = d.join("annulus.obj");
    let m = conformal::mesh::generate::annulus(0.5, 1.0, 8, 64).unwrap();
    conformal::mesh::io::write(&input, &m, None).unwrap();
    let r = flatten(input.to_str().unwrap(), "annulus", &[], "annulus");
    let rep = assert_common(&r, "annulus");
    let module = rep["module"].as_f64().unwrap();
    let exact = 2f64.ln() / (2.0 * std::f64::consts::PI);
    assert!((module - exact).abs() < 5e-3 * exact, "{module} vs ln 2 / 2 pi = {exact}");
    assert!(!rep["outer"].is_null());
}

#[test]
fn invalid_input_is_refused_and_repair_is_reported() {
    let d = out_dir("invalid_in");
    let input = d.join("bad.obj");
    // a square of two triangles plus a face repeating a vertex and an unreferenced vertex
    std::fs::write(&input, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\nf 1 3 4\nf 1 2 2\n").unwrap();
    let r = flatten(input.to_str().unwrap(), "disk", &[], "invalid");
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("invalid mesh") && r.stderr.contains("face 2"), "{}", r.stderr);
    assert!(r.obj.is_none());
    let r = flatten(input.to_str().unwrap(), "disk", &["--repair"], "repaired");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let rep = r.report.unwrap();
    let repairs = rep["repairs"].as_array().expect("repairs listed");
    let changed: Vec<&str> =
        repairs.iter().filter(|a| a["count"].as_u64().unwrap() > 0).map(|a| a["name"].as_str().unwrap()).collect();
    assert!(changed.contains(&"drop_degenerate_faces") && changed.contains(&"drop_unreferenced_vertices"), "{changed:?}");
    assert_eq!(rep["vertices"], 4);
    // a missing file and a bad method
    let r = flatten("/nonexistent/x.obj", "disk", &[], "missing");
    assert_eq!(r.code, 1);
    let r = flatten(&mesh("face.off"), "cone", &[], "badmethod");
    assert_eq!(r.code, 2);
}

/// A colon with handles through `colon` → (`hdd` →) `flatten --method rect`: what the written
/// layout must satisfy (the checks the test asserts, as a function so a planted defect can
/// be shown failing). `input` is the input mesh (its boundary vertices by position), `side`
/// the generator's `C.handles.json`.
fn handle_rect_consistent(input: &conformal::mesh::Mesh, side: &serde_json::Value, vt: &[[f64; 2]], f: &[[u32; 3]], rep: &serde_json::Value) -> Result<(), String> {
    use std::collections::{BTreeSet, HashMap};
    let he = conformal::HalfEdgeMesh::new(input).unwrap();
    let hs = rep["handles"].as_array().ok_or("no handles")?;
    // every inserted handle inside exactly one region, one region per handle
    let regions: Vec<BTreeSet<u64>> = hs.iter().map(|h| h["vertices"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect()).collect();
    let sites = side["handles"].as_array().unwrap();
    if regions.len() != sites.len() {
        return Err(format!("{} regions for {} handles", regions.len(), sites.len()));
    }
    for (i, s) in sites.iter().enumerate() {
        let tube: Vec<u64> = s["tube_vertices"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
        let holding = regions.iter().filter(|r| tube.iter().all(|v| r.contains(v))).count();
        if holding != 1 {
            return Err(format!("handle {i} is inside {holding} regions"));
        }
    }
    // faces outside the regions: 0 flips by verify's exact count
    let in_region: BTreeSet<u64> = hs.iter().flat_map(|h| h["faces"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap())).collect();
    let outside: Vec<[u32; 3]> = f.iter().enumerate().filter(|(i, _)| !in_region.contains(&(*i as u64))).map(|(_, t)| *t).collect();
    let fr = verify::flips::flip_report(&outside, vt, verify::flips::ExpectedOrientation::CounterClockwise);
    if fr.flipped + fr.zero_area + fr.invalid != 0 || rep["flipped_faces"] != 0 {
        return Err(format!("flips outside the handle regions: {} (report {})", fr.flipped + fr.zero_area, rep["flipped_faces"]));
    }
    // a rectangle: the outer boundary on v = 0 from u = 0 to u = w = 2π, the inner on v = h,
    // every vertex outside the regions inside [.., ..] x [0, h], h / w = module
    let m = rep["module"].as_f64().ok_or("no module")?;
    let outer = rep["outer"].as_u64().unwrap() as usize;
    let key = |p: [f64; 3]| p.map(f64::to_bits);
    let mut loop_of: HashMap<[u64; 3], usize> = HashMap::new();
    for i in 0..2 {
        for v in he.boundary_loop_vertices(i) {
            loop_of.insert(key(input.positions()[v.idx()]), i);
        }
    }
    let pos: Vec<[f64; 3]> = obj_positions(rep)?;
    let used: BTreeSet<u32> = outside.iter().flatten().copied().collect();
    let (mut hmax, mut hmin) = (f64::NEG_INFINITY, f64::INFINITY);
    for &v in &used {
        hmax = hmax.max(vt[v as usize][1]);
        hmin = hmin.min(vt[v as usize][1]);
    }
    let h = hmax - hmin;
    let (mut ulo, mut uhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in &used {
        let p = vt[v as usize];
        match loop_of.get(&key(pos[v as usize])) {
            Some(&i) if i == outer => {
                if p[1].abs() > 1e-9 * h {
                    return Err(format!("outer boundary vertex {v} at v = {}", p[1]));
                }
                ulo = ulo.min(p[0]);
                uhi = uhi.max(p[0]);
            }
            Some(_) => {
                if (p[1] - h).abs() > 1e-9 * h {
                    return Err(format!("inner boundary vertex {v} at v = {} (h = {h})", p[1]));
                }
            }
            None => {}
        }
    }
    let w = uhi - ulo;
    if hmin.abs() > 1e-9 * h || ulo.abs() > 1e-9 || (w - 2.0 * std::f64::consts::PI).abs() > 1e-8 {
        return Err(format!("not a rectangle from (0, 0): u in [{ulo}, {uhi}], v in [{hmin}, {hmax}]"));
    }
    if ((h / w) - m).abs() > 1e-9 * m {
        return Err(format!("height/width = {} but module {m}", h / w));
    }
    Ok(())
}

/// The `v` lines of the OBJ the report names (positions: copies of the input's).
fn obj_positions(rep: &serde_json::Value) -> Result<Vec<[f64; 3]>, String> {
    let s = std::fs::read_to_string(rep["output"].as_str().ok_or("no output")?).map_err(|e| e.to_string())?;
    Ok(s.lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().skip(1).map(|x| x.parse().unwrap()).collect();
            [c[0], c[1], c[2]]
        })
        .collect())
}

fn colon_with_handles(tag: &str, handles: usize) -> (PathBuf, serde_json::Value, conformal::mesh::Mesh) {
    let d = out_dir(tag);
    let obj = d.join("c.obj");
    let st = Command::new(BIN).args(["colon", "--handles", &handles.to_string(), "--seed", "1", "--faces", "9600", "-o"]).arg(&obj).status().unwrap();
    assert_eq!(st.code(), Some(0));
    let side: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("c.handles.json")).unwrap()).unwrap();
    let mesh = conformal::mesh::io::read(&obj).unwrap();
    (obj, side, mesh)
}

/// Deliver 3: a 10-handle colon, hdd metric, `flatten --metric --method rect`: exit 0, the
/// handles not cut but found (each inside one region), 0 flips outside the regions, a
/// rectangle of width 2π and height 2π·module; planted defects (a wrong module, a handle
/// missing from the regions, a flipped face) fail the same check.
#[test]
fn colon_with_ten_handles_hdd_metric_rect() {
    let (obj, side, input) = colon_with_handles("hdd10", 10);
    let tsv = obj.with_file_name("m.tsv");
    let st = Command::new(BIN).arg("hdd").arg(&obj).arg("--metric-out").arg(&tsv).status().unwrap();
    assert_eq!(st.code(), Some(0));
    let r = flatten(obj.to_str().unwrap(), "rect", &["--metric", tsv.to_str().unwrap()], "hdd10_rect");
    let rep = assert_common(&r, "rect");
    assert_eq!(rep["genus"], 10);
    assert_eq!(rep["all_checks_passed"], true);
    let names: Vec<&str> = rep["checks"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    for n in ["flips_outside_handles", "layout_closure_outside_handles", "cut_translation_error", "boundaries_on_lines", "regions_genus_total"] {
        assert!(names.contains(&n), "{n} missing: {names:?}");
    }
    for h in rep["handles"].as_array().unwrap() {
        assert!(h["faces"].is_array() && h["centroid"].as_array().unwrap().len() == 3);
    }
    let (vt, f) = read_vt_obj(&r.obj.unwrap());
    assert_eq!(f.len(), input.n_faces(), "every face written (the region faces per face)");
    handle_rect_consistent(&input, &side, &vt, &f, &rep).unwrap();
    // the module is the inverse capacity 1/(f^T L f) of the metric (independent solve; the
    // boundary-basis C = ∫ω∧⋆ω / ∫ω∧h with ∫ω∧h = 1 to the wedge_stokes check)
    let he = conformal::HalfEdgeMesh::new(&input).unwrap();
    let lengths = conformal::diffusion::hdd_metric::read_metric_tsv(&tsv, &he).unwrap();
    let cap = conformal::diffusion::flatten::conformal_module(&he, &lengths).unwrap();
    let m = rep["module"].as_f64().unwrap();
    assert!((m - cap).abs() < 1e-6 * cap, "module {m} vs 1/capacity {cap}");
    // planted defects
    let mut bad = rep.clone();
    bad["module"] = serde_json::json!(m * 1.02);
    assert!(handle_rect_consistent(&input, &side, &vt, &f, &bad).is_err(), "a 2% wrong module passes");
    let mut bad = rep.clone();
    bad["handles"].as_array_mut().unwrap().remove(0);
    assert!(handle_rect_consistent(&input, &side, &vt, &f, &bad).is_err(), "a missing region passes");
    let mut ft = f.clone();
    let in_region: std::collections::BTreeSet<u64> =
        rep["handles"].as_array().unwrap().iter().flat_map(|h| h["faces"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap())).collect();
    let g = (0..ft.len()).find(|i| !in_region.contains(&(*i as u64))).unwrap();
    ft[g].swap(0, 1);
    assert!(handle_rect_consistent(&input, &side, &vt, &ft, &rep).is_err(), "a flipped face outside the regions passes");
}

/// The same colon with the Euclidean metric (no `--metric`): the same properties; and
/// `--method annulus` puts the boundaries on the unit circle and `r = exp(−2π·module)`.
#[test]
fn colon_with_ten_handles_euclidean_rect_and_annulus() {
    let (obj, side, input) = colon_with_handles("eu10", 10);
    let r = flatten(obj.to_str().unwrap(), "rect", &[], "eu10_rect");
    let rep = assert_common(&r, "rect");
    assert_eq!(rep["genus"], 10);
    let (vt, f) = read_vt_obj(&r.obj.unwrap());
    handle_rect_consistent(&input, &side, &vt, &f, &rep).unwrap();
    let r = flatten(obj.to_str().unwrap(), "annulus", &[], "eu10_annulus");
    let ra = assert_common(&r, "annulus");
    let names: Vec<&str> = ra["checks"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert!(names.contains(&"boundaries_on_circles"), "{names:?}");
    let (vt, f) = read_vt_obj(&r.obj.unwrap());
    let in_region: std::collections::BTreeSet<u64> =
        ra["handles"].as_array().unwrap().iter().flat_map(|h| h["faces"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap())).collect();
    let used: std::collections::BTreeSet<u32> = f.iter().enumerate().filter(|(i, _)| !in_region.contains(&(*i as u64))).flat_map(|(_, t)| *t).collect();
    let rad: Vec<f64> = used.iter().map(|&v| (vt[v as usize][0].powi(2) + vt[v as usize][1].powi(2)).sqrt()).collect();
    let (rmin, rmax) = rad.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let want = (-2.0 * std::f64::consts::PI * ra["module"].as_f64().unwrap()).exp();
    assert!((rmax - 1.0).abs() < 1e-9 && (rmin - want).abs() < 1e-9, "annulus radii {rmin} .. {rmax}, r = {want}");
}

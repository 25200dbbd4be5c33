//! `conformal register`: the contract for scripts (MAP.tsv, report fields), exit codes, bad
//! inputs, pictures.
use conformal::registration::synthetic::{landmarked_pair, PairParams};
use conformal::registration::SurfaceMap;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_conformal")).arg("register").args(args).output().expect("run conformal")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("conformal_register_cli_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn pair(d: &Path, displacement: f64) {
    let base = conformal::mesh::io::read(Path::new("../shared/meshes/face.off")).unwrap();
    landmarked_pair(&base, &PairParams { displacement, ..Default::default() }).unwrap().write(d).unwrap();
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn euclidean(d: &Path, extra: &[&str]) -> Output {
    let mut a = vec![
        s(&d.join("source.off")).to_string(),
        s(&d.join("target.off")).to_string(),
        "--landmarks-src".into(),
        s(&d.join("landmarks_src.txt")).into(),
        "--landmarks-tgt".into(),
        s(&d.join("landmarks_tgt.txt")).into(),
        "-o".into(),
        s(&d.join("map.tsv")).into(),
        "--report".into(),
        s(&d.join("report.json")).into(),
        "--method".into(),
        "euclidean".into(),
    ];
    a.extend(extra.iter().map(|x| x.to_string()));
    run(&a.iter().map(|x| x.as_str()).collect::<Vec<_>>())
}

fn report(d: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap()
}

#[test]
fn the_contract_fields_and_the_map_file() {
    let d = dir("contract");
    pair(&d, 0.0);
    let png = d.join("p.png");
    let hist = d.join("h.png");
    let out = euclidean(&d, &["--png", s(&png), "--hist", s(&hist)]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let r = report(&d);
    for key in ["flipped_faces", "flipped_area_ratio", "landmark_mismatch", "bijective", "energy", "sweeps", "method", "timings", "all_checks_passed"] {
        assert!(r.get(key).is_some(), "report lacks {key}");
    }
    assert_eq!(r["method"], "euclidean");
    assert_eq!(r["flipped_faces"], 0);
    assert_eq!(r["bijective"], true);
    assert_eq!(r["sweeps"], 0);
    assert_eq!(r["all_checks_passed"], true);
    assert!(r["landmark_mismatch"].as_f64().unwrap() <= 1e-12);
    assert!(r["energy"].as_array().unwrap().len() == 2);
    assert!(r["timings"]["total"].as_f64().unwrap() > 0.0);
    assert!(r["histograms"]["area_log_ratio"]["counts"].as_array().unwrap().len() == 20);
    // MAP.tsv: header, one line per source vertex, faces in range, weights summing to 1
    let src = conformal::mesh::io::read(&d.join("source.off")).unwrap();
    let tgt = conformal::mesh::io::read(&d.join("target.off")).unwrap();
    let text = std::fs::read_to_string(d.join("map.tsv")).unwrap();
    assert!(text.starts_with("source_vertex\ttarget_face\tb0\tb1\tb2\n"));
    let m = SurfaceMap::from_tsv(&text, src.n_vertices(), tgt.n_faces()).unwrap();
    assert!(m.barycentric.iter().all(|b| (b[0] + b[1] + b[2] - 1.0).abs() < 1e-12 && b.iter().all(|x| *x >= 0.0)));
    // pictures: PNG signature, two panels side by side
    for p in [&png, &hist] {
        let bytes = std::fs::read(p).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn folds_are_reported_and_a_failed_check_exits_3_with_every_output_written() {
    let d = dir("folds");
    pair(&d, 0.6);
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(0), "folds of the baseline are measurements: {}", String::from_utf8_lossy(&out.stderr));
    let r = report(&d);
    assert!(r["flipped_faces"].as_u64().unwrap() > 0);
    assert_eq!(r["bijective"], false);
    assert!(r["flipped_area_ratio"].as_f64().unwrap() > 0.0);

    // planted defect: the target curves' order reversed and unnamed (a permuted pairing)
    let t = std::fs::read_to_string(d.join("landmarks_tgt.txt")).unwrap();
    let mut lines: Vec<String> = t.lines().map(|l| l.split_once(' ').unwrap().1.to_string()).collect();
    lines.swap(0, 1);
    std::fs::write(d.join("landmarks_tgt.txt"), lines.join("\n") + "\n").unwrap();
    let sl: Vec<String> = std::fs::read_to_string(d.join("landmarks_src.txt")).unwrap().lines().map(|l| l.split_once(' ').unwrap().1.to_string()).collect();
    std::fs::write(d.join("landmarks_src.txt"), sl.join("\n") + "\n").unwrap();
    let _ = std::fs::remove_file(d.join("map.tsv"));
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("check folds_away_from_landmarks"), "{err}");
    let r = report(&d);
    assert_eq!(r["all_checks_passed"], false);
    assert!(d.join("map.tsv").exists(), "outputs are written even when a check fails");
    // --lenient: exit 0, the report says so
    let out = euclidean(&d, &["--lenient"]);
    assert_eq!(out.status.code(), Some(0));
    let r = report(&d);
    assert_eq!(r["lenient"], true);
    assert_eq!(r["all_checks_passed"], false);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_inputs_exit_1_naming_the_line_and_write_nothing() {
    let d = dir("bad");
    pair(&d, 0.0);
    // a landmark file with a non-edge on line 2
    let t = std::fs::read_to_string(d.join("landmarks_tgt.txt")).unwrap();
    let mut lines: Vec<&str> = t.lines().collect();
    lines[1] = "name=c1 slit 0 500 900";
    std::fs::write(d.join("landmarks_tgt.txt"), lines.join("\n") + "\n").unwrap();
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("landmarks_tgt.txt") && err.contains("line 2"), "{err}");
    assert!(!d.join("map.tsv").exists() && !d.join("report.json").exists(), "nothing written on an error");
    // unpaired landmarks
    std::fs::write(d.join("landmarks_tgt.txt"), lines[0].to_string() + "\n").unwrap();
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no partner"), "{}", String::from_utf8_lossy(&out.stderr));
    // different topology
    let out = run(&[s(&d.join("source.off")), "../shared/meshes/eight.off", "-o", s(&d.join("map.tsv")), "--method", "euclidean"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("differ in topology"));
    assert!(!d.join("map.tsv").exists());
    // a missing file
    let out = run(&["nope.off", s(&d.join("target.off")), "-o", s(&d.join("map.tsv"))]);
    assert_eq!(out.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_bad_command_line_exits_2() {
    assert_eq!(run(&[]).status.code(), Some(2));
    assert_eq!(run(&["a.off", "b.off"]).status.code(), Some(2), "-o is required");
    assert_eq!(run(&["a.off", "b.off", "-o", "m.tsv", "--method", "affine"]).status.code(), Some(2));
    assert_eq!(run(&["a.off", "b.off", "-o", "m.tsv", "--landmarks-src", "a.txt"]).status.code(), Some(2), "landmarks come in pairs");
}

/// `--method hyperbolic` on the landmarked pair (surfaces with boundary and landmarks,
/// `registration::landmarked`): exit 0, the contract fields, 0 flips, bijective, landmarks
/// exact, the Euclidean baseline's flips beside it in the report, a valid MAP.tsv and PNG.
#[test]
fn hyperbolic_on_the_landmarked_pair() {
    let d = dir("hyperbolic");
    pair(&d, 0.0);
    let png = d.join("p.png");
    let (a, b, la, lb, map, rep) = (d.join("source.off"), d.join("target.off"), d.join("landmarks_src.txt"), d.join("landmarks_tgt.txt"), d.join("map.tsv"), d.join("report.json"));
    let out = run(&[s(&a), s(&b), "--landmarks-src", s(&la), "--landmarks-tgt", s(&lb), "-o", s(&map), "--report", s(&rep), "--method", "hyperbolic", "--png", s(&png)]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let r = report(&d);
    assert_eq!(r["method"], "hyperbolic");
    assert_eq!(r["flipped_faces"], 0);
    assert_eq!(r["bijective"], true);
    assert_eq!(r["all_checks_passed"], true);
    assert!(r["landmark_mismatch"].as_f64().unwrap() <= 1e-9);
    assert!(r["sweeps"].as_u64().unwrap() >= 1);
    assert!(r.to_string().contains("euclidean_flipped_faces"), "the baseline's flips are reported beside");
    let src = conformal::mesh::io::read(&d.join("source.off")).unwrap();
    let tgt = conformal::mesh::io::read(&d.join("target.off")).unwrap();
    let m = SurfaceMap::from_tsv(&std::fs::read_to_string(d.join("map.tsv")).unwrap(), src.n_vertices(), tgt.n_faces()).unwrap();
    assert!(m.barycentric.iter().all(|b| (b[0] + b[1] + b[2] - 1.0).abs() < 1e-12 && b.iter().all(|x| *x >= 0.0)));
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&d);
}

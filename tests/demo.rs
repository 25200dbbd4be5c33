//! `conformal demo` is part of the test suite: it runs every section on the built-in meshes and
//! must pass every check it runs (exit 0), so `cargo test` (and CI) fails when the demo does.
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_conformal");

#[test]
fn demo_passes_every_check_it_runs() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("demo_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(BIN).arg("demo").arg("--out").arg(&out).output().expect("run conformal demo");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "conformal demo failed a check:\n{stderr}");
    assert!(!stderr.lines().any(|l| l.starts_with("check ")), "{stderr}");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(md.contains("## Verdict"), "report.md has no verdict section");
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("checks.json")).expect("checks.json")).unwrap();
    assert_eq!(j["all_checks_passed"], true);
    assert_eq!(j["failed"].as_array().map(|a| a.len()), Some(0));
    // every case reported, each with checks that all passed
    let cases = j["cases"].as_array().unwrap();
    assert!(cases.len() >= 12, "only {} algorithm runs recorded", cases.len());
    let mut n = 0;
    for c in cases {
        let checks = c["checks"].as_array().unwrap();
        assert!(!checks.is_empty(), "case {} ran no check", c["case"]);
        for k in checks {
            assert_eq!(k["pass"], true, "{}: {k}", c["case"]);
            assert!(k["tolerance"].as_f64().is_some_and(|t| t.is_finite() && t < f64::MAX), "{}: {k}", c["case"]);
            n += 1;
        }
    }
    assert_eq!(j["n_checks"].as_u64(), Some(n as u64));
    for png in ["disk_map.png", "torus_flat.png", "annulus.png", "slit_map.png", "registration_hyperbolic.png", "registration_landmarked.png"] {
        assert!(std::fs::metadata(out.join(png)).map(|m| m.len() > 100).unwrap_or(false), "{png} missing");
    }
    // the registration section: the landmarked pair with both methods, their flip counts in
    // the summary, the two-row picture (800 × 800: one 400 px row per method)
    for m in ["hyperbolic", "euclidean"] {
        assert!(cases.iter().any(|c| c["case"].as_str().is_some_and(|s| s.contains("landmark curves displaced") && s.ends_with(&format!("{m} map")))), "no landmarked {m} case");
    }
    assert!(md.contains("**Hyperbolic** (Alg. 3, 8 with landmarks): 0 flipped faces"), "the hyperbolic flip count is not in the summary");
    assert!(md.contains("**Euclidean baseline** (§4.4.6): "), "the Euclidean flip count is not in the summary");
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(out.join("registration_landmarked.png")).unwrap()));
    let info = dec.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), (800, 800));
}

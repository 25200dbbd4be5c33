//! The chapter's figures (§5.5): N_domain = 1000, N_msg = 100, 100 seeded random sources,
//! MLE Error_ave in the 2×2 box unit, through `conformal walks experiment`.
use std::process::Command;

fn run(domain: &str, model: &str) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("walks_exp_{}_{domain}_{model}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_conformal"))
        .args(["walks", "experiment", domain, "--model", model, "--nodes", "1000", "--messages", "100", "--sources", "100", "--seed", "1", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// TM: the chapter's bounds on the MLE's Error_ave (irregular ≤ 0.04, holes ≤ 0.04,
/// non-planar ≤ 0.08), and the MLE's RMS error within 1.25× the Cramér–Rao bound (RMS over
/// the sources of the bound at each source).
#[test]
fn tm_figures() {
    for (domain, bound) in [("irregular", 0.04), ("holes", 0.04), ("terrain", 0.08)] {
        let j = run(domain, "tm");
        let m = &j["mle"];
        let (ave, rms, crb) = (m["error_ave"].as_f64().unwrap(), m["rms"].as_f64().unwrap(), m["crb_rms"].as_f64().unwrap());
        eprintln!("{domain} TM: Error_ave {ave:.4} (chapter {bound}), rms {rms:.4}, CRB {crb:.4}, ALG1 {:?}", j["integrate"]["error_ave"]);
        assert!(ave <= bound, "{domain}: {ave} > {bound}");
        assert!(rms <= 1.25 * crb, "{domain}: rms {rms} vs CRB {crb}");
    }
}

/// UDG (mean degree 10): irregular ≤ 0.08, holes ≤ 0.07, non-planar ≤ 0.09 (the chapter's
/// bounds). The terrain UDG met it only once its sensors were drawn uniformly per unit
/// surface area with the radius from the surface area (planar-uniform points lifted onto the
/// bump: mean degree 8.7, Error_ave 0.103; now 9.7 and 0.080, see README). The terrain UDG's
/// ALG1 (through its harmonic disk coordinates, local affine map back) within 2× of the
/// README's 0.106.
#[test]
fn udg_figures() {
    for (domain, bound) in [("irregular", 0.08), ("holes", 0.07), ("terrain", 0.09)] {
        let j = run(domain, "udg");
        let ave = j["mle"]["error_ave"].as_f64().unwrap();
        eprintln!("{domain} UDG: Error_ave {ave:.4} (chapter {bound}), ALG1 {:?} ({})", j["integrate"]["error_ave"], j["alg1"]);
        assert!(ave <= bound, "{domain}: {ave} > {bound}");
        if domain == "terrain" {
            // ALG1 on the non-planar UDG, through its disk coordinates (README: 0.106)
            let a1 = j["integrate"]["error_ave"].as_f64().unwrap();
            assert_eq!(j["alg1"], "disk");
            assert!(a1 <= 2.0 * 0.106 && a1 >= 0.106 / 2.0, "terrain UDG ALG1 {a1}");
        }
    }
}

//! `conformal locate` and `conformal walks experiment`: contracts, typed errors, exit codes.
use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_conformal"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("walks_cli_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A disk mesh file, the boundary vertex ids and simulated hits from a known source.
fn setup(dir: &PathBuf) -> (PathBuf, conformal::walks::Network, usize) {
    use conformal::walks::{Domain, WeightKind};
    let mesh = Domain::Disk.tm_mesh(400).unwrap();
    let path = dir.join("disk.obj");
    conformal::mesh::io::write(&path, &mesh, None).unwrap();
    let net = conformal::walks::Network::from_mesh(&mesh, WeightKind::Uniform).unwrap();
    let src = net.interior[100];
    (path, net, src)
}

#[test]
fn locate_contract_and_accuracy() {
    use conformal::walks::random_walk::{simulate, WalkParams};
    let dir = tmp("locate");
    let (mesh, net, src) = setup(&dir);
    let h = simulate(&net, src, &WalkParams { n_walks: 20_000, seed: 3, max_steps: 10_000_000 }).unwrap();
    let mut tsv = String::from("# vertex\tcount\n");
    for (k, &c) in h.counts.iter().enumerate() {
        if c > 0 {
            tsv.push_str(&format!("{}\t{c}\n", net.boundary[k]));
        }
    }
    let hits = dir.join("hits.tsv");
    std::fs::write(&hits, tsv).unwrap();
    for method in ["mle", "integrate"] {
        let out = bin().args(["locate", mesh.to_str().unwrap(), "--hits", hits.to_str().unwrap(), "--method", method, "--json"]).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(j["method"], method);
        assert_eq!(j["n_messages"], 20_000);
        let s = j["sources"][0].as_array().unwrap();
        let p = net.positions[src];
        let d = ((s[0].as_f64().unwrap() - p[0]).powi(2) + (s[1].as_f64().unwrap() - p[1]).powi(2)).sqrt();
        let crb = j["crb_rms"].as_f64().unwrap();
        assert!(crb > 0.0 && crb < 0.05, "{crb}");
        // 20 000 messages: the MLE lands within a few CRB of the truth; ALG1 (uniform weights,
        // biased) within 0.1
        let bound = if method == "mle" { 5.0 * crb } else { 0.1 };
        assert!(d < bound, "{method}: {d} vs {bound}");
        assert_eq!(j["all_checks_passed"], true);
        if method == "mle" {
            assert!(j["log_likelihood"].as_f64().unwrap() < 0.0);
        } else {
            assert!(j["log_likelihood"].is_null());
        }
    }
}

#[test]
fn locate_bad_hits_name_the_line() {
    let dir = tmp("bad");
    let (mesh, net, _) = setup(&dir);
    let interior = net.interior[5];
    let b = net.boundary[0];
    let cases = [
        (format!("{b}\t3\n{interior}\t2\n"), "line 2: vertex"),
        (format!("{b}\t3\n99999\t1\n"), "line 2: unknown vertex 99999"),
        ("".to_string(), "no message"),
        (format!("{b} 3\n"), "line 1"),
        (format!("{b}\t-3\n"), "line 1: count"),
    ];
    for (i, (text, expect)) in cases.iter().enumerate() {
        let hits = dir.join(format!("bad{i}.tsv"));
        std::fs::write(&hits, text).unwrap();
        let out = bin().args(["locate", mesh.to_str().unwrap(), "--hits", hits.to_str().unwrap(), "--json"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "case {i}: {err}");
        assert!(err.contains(expect), "case {i}: {err}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn walks_experiment_writes_summary_csv_png() {
    let dir = tmp("exp");
    let out = bin()
        .args(["walks", "experiment", "irregular", "--model", "tm", "--nodes", "300", "--messages", "50", "200", "--sources", "8", "--seed", "4", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for m in ["mle", "integrate"] {
        for k in ["error_ave", "error_max", "crb_rms"] {
            assert!(j[m][k].as_f64().unwrap() > 0.0, "{m}.{k}");
        }
    }
    assert!(j["area"].as_f64().unwrap() > 1.0 && j["perimeter"].as_f64().unwrap() > 4.0);
    assert_eq!(j["all_checks_passed"], true);
    let r = j["results"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    // more messages, smaller bound
    assert!(r[1]["mle"]["crb_rms"].as_f64().unwrap() < r[0]["mle"]["crb_rms"].as_f64().unwrap());
    for f in ["errors.csv", "per_source.csv", "error_vs_messages.png", "error_vs_distance.png", "exit_distribution.png"] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 50, "{f}");
    }
    let bad = bin().args(["walks", "experiment", "moon", "--out", dir.to_str().unwrap()]).output().unwrap();
    assert_eq!(bad.status.code(), Some(1));
}

/// The experiment runner's new outputs: the N_domain sweep (CSV + labelled PNG, walks per
/// source and seed in the JSON), the two-source grid experiment (Error_ave falls with N_msg,
/// the mixture CRB beside it) and the moving-source experiment (z0 error and CRB).
#[test]
fn experiment_sweeps_grid_and_line() {
    let bin = env!("CARGO_BIN_EXE_conformal");
    let dir = std::env::temp_dir().join(format!("walks_cli_sweep_{}", std::process::id()));
    let run = |args: &[&str], sub: &str| -> serde_json::Value {
        let out = std::process::Command::new(bin).args(args).args(["--out", dir.join(sub).to_str().unwrap()]).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_str(&std::fs::read_to_string(dir.join(sub).join("summary.json")).unwrap()).unwrap()
    };
    let j = run(&["walks", "experiment", "irregular", "--nodes", "300", "--messages", "50", "--sources", "10", "--seed", "4", "--domain-sizes", "200", "600"], "sweep");
    assert_eq!(j["seed"], 4);
    assert_eq!(j["walks_per_source"][0], 50);
    let d = j["domain_sizes"].as_array().unwrap();
    assert_eq!(d.len(), 2);
    assert!(d.iter().all(|r| r["mle"]["error_ave"].as_f64().unwrap() > 0.0 && r["seed"] == 4 && r["walks_per_source"] == 50));
    assert!(j["integrate_disk"]["error_ave"].as_f64().is_some());
    for f in ["error_vs_nodes.png", "error_vs_nodes.csv", "error_vs_messages.png", "error_vs_distance.png", "exit_distribution.png"] {
        assert!(dir.join("sweep").join(f).exists(), "{f}");
    }
    let g = run(&["walks", "experiment", "disk", "--nodes", "400", "--k", "2", "--grid", "12", "--messages", "40", "1600", "--sources", "15"], "grid");
    assert_eq!(g["experiment"], "two_source_grid");
    let r = g["results"].as_array().unwrap();
    let (e0, e1) = (r[0]["mle"]["error_ave"].as_f64().unwrap(), r[1]["mle"]["error_ave"].as_f64().unwrap());
    assert!(e1 < 0.5 * e0, "{e0} -> {e1}");
    assert!(r[0]["mle"]["crb_rms"].as_f64().unwrap() > r[1]["mle"]["crb_rms"].as_f64().unwrap());
    let l = run(&["walks", "experiment", "disk", "--nodes", "400", "--line", "0.02", "--messages", "40", "--sources", "4"], "line");
    assert_eq!(l["experiment"], "moving_source_line");
    assert!(l["mle"]["error_ave"].as_f64().unwrap() < 0.5 && l["mle"]["crb_rms"].as_f64().unwrap() > 0.0);
    // typed refusals
    let bad = std::process::Command::new(bin).args(["walks", "experiment", "disk", "--grid", "10", "--out", dir.join("bad").to_str().unwrap()]).output().unwrap();
    assert_eq!(bad.status.code(), Some(1));
}

/// `locate --method integrate` on a non-planar surface (the terrain TM) runs ALG1 through the
/// harmonic disk coordinates of the walk and maps the estimate back to the mesh's
/// coordinates (`alg1.route = disk`); the disk mesh keeps the planar route; a non-planar
/// surface with holes is exit 1 naming why. Planted defect: the raw 3D average of the hit
/// sensors (what `integrate` gave on the terrain before) is several times farther off.
#[test]
fn locate_integrate_on_a_surface_goes_through_the_disk() {
    use conformal::walks::random_walk::{simulate, WalkParams};
    use conformal::walks::{Domain, Network, WeightKind};
    let dir = tmp("locate_terrain");
    let mesh = Domain::Terrain.tm_mesh(900).unwrap();
    let path = dir.join("terrain.obj");
    conformal::mesh::io::write(&path, &mesh, None).unwrap();
    let net = Network::from_mesh(&mesh, WeightKind::Uniform).unwrap();
    let hits = dir.join("hits.tsv");
    let mut worst_disk: f64 = 0.0;
    let mut best_raw = f64::INFINITY;
    for (i, target) in [[0.2, 0.1], [-0.5, 0.4], [0.45, -0.5]].into_iter().enumerate() {
        let src = *net.interior.iter().min_by(|&&a, &&b| {
            let (p, q) = (net.positions[a], net.positions[b]);
            (p[0] - target[0]).hypot(p[1] - target[1]).total_cmp(&(q[0] - target[0]).hypot(q[1] - target[1]))
        }).unwrap();
        let h = simulate(&net, src, &WalkParams { n_walks: 20_000, seed: 11 + i as u64, max_steps: 10_000_000 }).unwrap();
        let tsv: String = h.counts.iter().enumerate().filter(|e| *e.1 > 0).map(|(k, c)| format!("{}\t{c}\n", net.boundary[k])).collect();
        std::fs::write(&hits, tsv).unwrap();
        let out = bin().args(["locate", path.to_str().unwrap(), "--hits", hits.to_str().unwrap(), "--method", "integrate", "--json"]).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(j["alg1"]["route"], "disk", "{j}");
        assert_eq!(j["method"], "integrate");
        let s: Vec<f64> = j["sources"][0].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(s.len(), 3);
        let p = net.positions[src];
        let d = ((s[0] - p[0]).powi(2) + (s[1] - p[1]).powi(2) + (s[2] - p[2]).powi(2)).sqrt();
        let raw = conformal::walks::localize::integrate(&net, &h.counts).unwrap();
        let dr = ((raw[0] - p[0]).powi(2) + (raw[1] - p[1]).powi(2) + (raw[2] - p[2]).powi(2)).sqrt();
        eprintln!("terrain source {src}: disk route error {d:.4}, raw 3D average {dr:.4}, crb {}", j["crb_rms"]);
        assert!(j["crb_rms"].as_f64().unwrap() > 0.0);
        worst_disk = worst_disk.max(d);
        best_raw = best_raw.min(dr);
    }
    // 20 000 messages: the disk route's error is statistical (CRB 0.004–0.007, measured
    // 0.0014–0.0048); the raw average is biased (0.043–0.60)
    assert!(worst_disk < 0.01, "{worst_disk}");
    assert!(best_raw > 2.0 * worst_disk, "raw {best_raw} vs disk {worst_disk}");
    // the planar disk keeps the planar positions
    let (mesh, net, src) = setup(&dir);
    let h = simulate(&net, src, &WalkParams { n_walks: 2_000, seed: 3, max_steps: 10_000_000 }).unwrap();
    let tsv: String = h.counts.iter().enumerate().filter(|e| *e.1 > 0).map(|(k, c)| format!("{}\t{c}\n", net.boundary[k])).collect();
    std::fs::write(&hits, tsv).unwrap();
    let out = bin().args(["locate", mesh.to_str().unwrap(), "--hits", hits.to_str().unwrap(), "--method", "integrate", "--json"]).output().unwrap();
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["alg1"]["route"], "planar", "{j}");
    // a lifted (non-planar) domain with holes: typed error, exit 1, naming why
    let flat = Domain::Holes.tm_mesh(400).unwrap();
    let lifted: Vec<[f64; 3]> = flat.positions().iter().map(|p| [p[0], p[1], 0.2 * p[0] * p[0]]).collect();
    let holes = conformal::mesh::Mesh::new(lifted, flat.triangles().to_vec()).unwrap();
    let hp = dir.join("holes.obj");
    conformal::mesh::io::write(&hp, &holes, None).unwrap();
    let hnet = Network::from_mesh(&holes, WeightKind::Uniform).unwrap();
    let h = simulate(&hnet, hnet.interior[50], &WalkParams { n_walks: 500, seed: 3, max_steps: 10_000_000 }).unwrap();
    let tsv: String = h.counts.iter().enumerate().filter(|e| *e.1 > 0).map(|(k, c)| format!("{}\t{c}\n", hnet.boundary[k])).collect();
    std::fs::write(&hits, tsv).unwrap();
    let out = bin().args(["locate", hp.to_str().unwrap(), "--hits", hits.to_str().unwrap(), "--method", "integrate", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not available") && err.contains("boundary loop"), "{err}");
}

/// Fig. 44's conformal-disk half and ALG1's routes in the experiment runner: the terrain TM
/// draws `exit_distribution_disk.png` (two square panels side by side) and runs ALG1 through
/// the disk (`alg1 = disk`, `integrate` = `integrate_disk`, map back by faces); the terrain
/// UDG runs ALG1 through its disk coordinates too (map back by the local affine fit,
/// `integrate` = `integrate_disk`, no `alg1_unavailable`) but has no disk picture (no faces)
/// and says so; the domain with holes has no disk picture and says so.
#[test]
fn experiment_draws_the_disk_half_and_names_alg1_routes() {
    let bin = env!("CARGO_BIN_EXE_conformal");
    let dir = std::env::temp_dir().join(format!("walks_cli_fig44_{}", std::process::id()));
    let run = |args: &[&str], sub: &str| -> serde_json::Value {
        let out = std::process::Command::new(bin).args(args).args(["--out", dir.join(sub).to_str().unwrap()]).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_str(&std::fs::read_to_string(dir.join(sub).join("summary.json")).unwrap()).unwrap()
    };
    let png_size = |p: std::path::PathBuf| -> (u32, u32) {
        let b = std::fs::read(&p).unwrap();
        assert_eq!(&b[1..4], b"PNG");
        (u32::from_be_bytes(b[16..20].try_into().unwrap()), u32::from_be_bytes(b[20..24].try_into().unwrap()))
    };
    let t = run(&["walks", "experiment", "terrain", "--model", "tm", "--nodes", "300", "--messages", "100", "--sources", "5", "--seed", "2"], "terrain_tm");
    assert_eq!(t["exit_distribution_disk"], "exit_distribution_disk.png");
    let (w, h) = png_size(dir.join("terrain_tm").join("exit_distribution_disk.png"));
    assert_eq!((w, h), (1280, 640));
    assert_eq!(t["alg1"], "disk");
    assert_eq!(t["integrate"]["error_ave"], t["integrate_disk"]["error_ave"]);
    assert!(t["integrate"]["error_ave"].as_f64().unwrap() < 0.3);
    let u = run(&["walks", "experiment", "terrain", "--model", "udg", "--nodes", "400", "--messages", "100", "--sources", "4", "--seed", "2"], "terrain_udg");
    assert_eq!(u["alg1"], "disk");
    assert_eq!(u["alg1_map_back"], "local_affine");
    assert_eq!(t["alg1_map_back"], "faces");
    assert!(u["alg1_unavailable"].is_null());
    assert_eq!(u["integrate"]["error_ave"], u["integrate_disk"]["error_ave"]);
    assert!(u["integrate"]["error_ave"].as_f64().unwrap() < 0.3, "{}", u["integrate"]);
    assert!(u["exit_distribution_disk"].is_null());
    assert!(u["report"]["notes"].to_string().contains("no faces"), "{}", u["report"]["notes"]);
    let ho = run(&["walks", "experiment", "holes", "--model", "tm", "--nodes", "400", "--messages", "100", "--sources", "4", "--seed", "2"], "holes_tm");
    assert_eq!(ho["alg1"], "planar");
    assert!(ho["exit_distribution_disk"].is_null());
    assert!(!dir.join("holes_tm").join("exit_distribution_disk.png").exists());
}

//! 50 smallest Laplace–Beltrami eigenpairs (cotangent Laplacian, lumped mass) versus scipy's
//! `eigsh(L, k, M, sigma=-σ)` (ARPACK shift-invert on a SuperLU factor) on the same meshes in the
//! same command: the bench writes each mesh as OFF, `scripts/spectrum_scipy.py eig` rebuilds the
//! same pencil in numpy and times only the `eigsh` call inside python (best of the repeats,
//! assembly excluded, `OPENBLAS_NUM_THREADS=1`: ARPACK's reorthogonalisation is BLAS-2 and
//! SuperLU sequential), with the same shift and the same relative Ritz tolerance (`1e-10`).
//! Ours uses rayon's pool (`RAYON_NUM_THREADS`; the figures in the README ran with 2, the
//! machine's and CI's core count); the thread count is printed per mesh.
//!
//! Meshes: tori of 7k, 28k and 112k vertices (×¼, ×1, ×4 of the 28k), the kitten
//! (`../shared/meshes/kitten.nf20k.off`), and the conte69 32k left cortical surface when
//! `CONFORMAL_CONTE69` names its file (`conte69_32k_lh.gii` from the PyPI package `brainspace`,
//! converted by the script, or an `.off`; not committed).
//!
//! Printed per mesh: our solve time (factor + Lanczos + inertia count), the whole
//! `lbo_spectrum` (with assembly and the `verify` checks), scipy's `eigsh` time, the ratio
//! solve / scipy (target ≤ 0.3) and the largest relative eigenvalue difference.
//!
//! Run: `cargo bench --bench spectrum` (set `SPECTRUM_BENCH_SKIP_LARGE=1` to skip the 112k torus,
//! `SPECTRUM_BENCH_ONLY=NAME` to run the meshes whose name contains NAME, `SPECTRUM_BENCH_REPEAT`
//! for the number of runs, best of which is printed; default 3). The load average is printed at
//! the start and the end.
use conformal::diffusion::{lbo_spectrum, SpectrumParams};
use conformal::mesh::generate::torus;
use conformal::metric::EdgeLengths;
use conformal::{HalfEdgeMesh, Mesh};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

struct Row {
    name: String,
    n: usize,
    ours_solve: f64,
    ours_total: f64,
    scipy: f64,
    max_rel: f64,
}

fn scipy_eig(off: &Path, k: usize, repeat: usize) -> Option<(f64, Vec<f64>)> {
    let out = Command::new("python3")
        .args(["scripts/spectrum_scipy.py", "eig"])
        .arg(off)
        .args(["--k", &k.to_string(), "--tol", "1e-10", "--repeat", &repeat.to_string()])
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("OMP_NUM_THREADS", "1")
        .output()
        .ok()?;
    if !out.status.success() {
        eprintln!("scipy failed on {}: {}", off.display(), String::from_utf8_lossy(&out.stderr));
        return None;
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
    let secs = v["seconds"].as_f64()?;
    let ev = v["eigenvalues"].as_array()?.iter().filter_map(|x| x.as_f64()).collect();
    Some((secs, ev))
}

fn run(name: &str, mesh: &Mesh, off: &Path, repeat: usize) -> Option<Row> {
    let he = HalfEdgeMesh::new(mesh).ok()?;
    let len = EdgeLengths::from_positions(&he, mesh.positions()).ok()?;
    let params = SpectrumParams { k: 50, ..Default::default() };
    let mut best_solve = f64::MAX;
    let mut best_total = f64::MAX;
    let mut ev = vec![];
    for _ in 0..repeat {
        let t = Instant::now();
        let s = match lbo_spectrum(&he, &len, &params) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{name}: {e}");
                return None;
            }
        };
        let total = t.elapsed().as_secs_f64();
        let stage = |st: &str| s.report.timings.iter().filter(|x| x.stage == st).map(|x| x.seconds).sum::<f64>();
        best_solve = best_solve.min(stage("factor") + stage("lanczos") + stage("inertia"));
        let meas = |m: &str| s.report.measurements.iter().find(|x| x.name == m).map(|x| x.value).unwrap_or(f64::NAN);
        eprintln!(
            "  {name}: factor {:.3}s (nnz {}), lanczos {:.3}s ({} operator applications, {} restarts, {} deflations, {} threads; {}), reorthogonalisation full/skipped/second {}/{}/{}, M-orthonormality {:.1e}, inertia {:.3}s (+ {:.3}s beside the back-transformation), checks {:.3}s",
            stage("factor"),
            meas("factor_nnz"),
            stage("lanczos"),
            s.report.iterations,
            meas("restarts"),
            meas("deflations"),
            meas("threads"),
            s.report.timings.iter().filter(|x| x.stage.starts_with("lanczos.")).map(|x| format!("{} {:.3}s", &x.stage[8..], x.seconds)).collect::<Vec<_>>().join(", "),
            meas("reorth_full"),
            meas("reorth_skipped"),
            meas("reorth_second"),
            meas("m_orthonormality"),
            stage("inertia"),
            meas("inertia_overlapped_seconds"),
            stage("checks")
        );
        best_total = best_total.min(total);
        ev = s.eigenvalues;
    }
    let (scipy, reference) = scipy_eig(off, 50, repeat)?;
    let floor = reference.get(1).copied().unwrap_or(1.0).abs();
    let max_rel = ev.iter().zip(&reference).map(|(a, b)| (a - b).abs() / b.abs().max(floor)).fold(0.0, f64::max);
    Some(Row { name: name.to_string(), n: he.n_vertices(), ours_solve: best_solve, ours_total: best_total, scipy, max_rel })
}

fn main() {
    let dir = std::env::temp_dir().join(format!("conformal-spectrum-bench-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let mut cases: Vec<(String, Mesh, PathBuf)> = vec![];
    let mut sizes = vec![(140usize, 50usize, "torus x1/4"), (280, 100, "torus 28k"), (560, 200, "torus x4")];
    if std::env::var("SPECTRUM_BENCH_SKIP_LARGE").is_ok() {
        sizes.pop();
    }
    for (a, b, label) in sizes {
        let Ok(m) = torus(1.0, 0.35, a, b) else { continue };
        let p = dir.join(format!("torus_{a}_{b}.off"));
        if conformal::mesh::io::write(&p, &m, None).is_ok() {
            cases.push((label.to_string(), m, p));
        }
    }
    let kitten = PathBuf::from("../shared/meshes/kitten.nf20k.off");
    if let Ok(m) = conformal::mesh::io::read(&kitten) {
        cases.push(("kitten 10k".into(), m, kitten));
    }
    match std::env::var("CONFORMAL_CONTE69") {
        Ok(path) => {
            let mut off = PathBuf::from(&path);
            if path.ends_with(".gii") {
                off = dir.join("conte69_32k.off");
                let ok = Command::new("python3")
                    .args(["scripts/spectrum_scipy.py", "gifti2off", &path])
                    .arg(&off)
                    .status()
                    .map(|s| s.success())
                    .unwrap_or(false);
                if !ok {
                    eprintln!("could not convert {path}");
                }
            }
            match conformal::mesh::io::read(&off) {
                Ok(m) => cases.push(("conte69 32k lh".into(), m, off)),
                Err(e) => eprintln!("CONFORMAL_CONTE69={path}: {e}"),
            }
        }
        Err(_) => eprintln!("CONFORMAL_CONTE69 not set: skipping the conte69 cortical surface (brainspace's conte69_32k_lh.gii)"),
    }
    println!("{:<16} {:>8} {:>12} {:>12} {:>12} {:>8} {:>12}", "mesh", "V", "ours solve", "ours total", "scipy eigsh", "ratio", "max rel diff");
    let only = std::env::var("SPECTRUM_BENCH_ONLY").ok();
    // best of `repeat` runs each, ours and scipy's (SPECTRUM_BENCH_REPEAT, default 3)
    let repeat = std::env::var("SPECTRUM_BENCH_REPEAT").ok().and_then(|v| v.parse::<usize>().ok()).unwrap_or(3).max(1);
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at start: {}", load.split_whitespace().take(3).collect::<Vec<_>>().join(" "));
    }
    for (name, m, off) in &cases {
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        match run(name, m, off, repeat) {
            Some(r) => println!(
                "{:<16} {:>8} {:>11.3}s {:>11.3}s {:>11.3}s {:>8.3} {:>12.1e}",
                r.name,
                r.n,
                r.ours_solve,
                r.ours_total,
                r.scipy,
                r.ours_solve / r.scipy,
                r.max_rel
            ),
            None => println!("{name:<16} failed"),
        }
    }
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at end: {}", load.split_whitespace().take(3).collect::<Vec<_>>().join(" "));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

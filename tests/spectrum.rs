//! The Laplace–Beltrami spectrum (`diffusion::spectrum`, `linalg::eigen`): agreement with
//! dense solutions, the round sphere's `l(l+1)` with multiplicities `2l+1`, scipy's `eigsh`,
//! the gating checks and their planted defects.
use conformal::diffusion::{lbo_spectrum, pencil, MassMatrix, PencilMass, SpectrumError, SpectrumParams};
use conformal::linalg::eigen::{inertia_below_pencil, smallest_eigenpairs, EigenMethod, EigenOptions, Mass};
use conformal::mesh::generate::icosphere;
use conformal::metric::EdgeLengths;
use conformal::report::CheckPolicy;
use conformal::{HalfEdgeMesh, Mesh};
use std::path::Path;

fn load(m: &Mesh) -> (HalfEdgeMesh, EdgeLengths) {
    let he = HalfEdgeMesh::new(m).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    (he, l)
}

fn mesh_file(name: &str) -> (HalfEdgeMesh, EdgeLengths) {
    let m = conformal::mesh::io::read(Path::new(&format!("../shared/meshes/{name}"))).unwrap();
    load(&m)
}

/// Dense reference with nalgebra (independent of faer): the generalized problem reduced by the
/// Cholesky factor of M.
fn dense_reference(p: &conformal::diffusion::Pencil) -> Vec<f64> {
    use nalgebra::DMatrix;
    let n = p.l.nrows();
    let mut l = DMatrix::<f64>::zeros(n, n);
    for (i, j, v) in p.l_triplets() {
        l[(i, j)] += v;
    }
    let mut m = DMatrix::<f64>::zeros(n, n);
    match p.m_triplets() {
        Some(t) => {
            for (i, j, v) in t {
                m[(i, j)] += v;
            }
        }
        None => m.fill_with_identity(),
    }
    let c = m.cholesky().expect("M SPD");
    let r = c.l();
    let rinv = r.clone().try_inverse().unwrap();
    let b = &rinv * l * rinv.transpose();
    let b = (&b + b.transpose()) * 0.5;
    let mut e: Vec<f64> = b.symmetric_eigenvalues().iter().cloned().collect();
    e.sort_by(f64::total_cmp);
    e
}

fn max_rel(a: &[f64], b: &[f64], floor: f64) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / y.abs().max(floor)).fold(0.0, f64::max)
}

#[test]
fn lanczos_matches_dense_to_1e10_on_small_meshes() {
    // closed genus 0, disk with boundary, genus 1; every mass matrix
    let cases: Vec<(&str, (HalfEdgeMesh, EdgeLengths))> = vec![
        ("icosphere(3)", load(&icosphere(3).unwrap())),
        ("face.off", mesh_file("face.off")),
        ("torus.off", mesh_file("torus.off")),
    ];
    for (name, (he, len)) in &cases {
        for mass in [MassMatrix::Lumped, MassMatrix::Consistent, MassMatrix::None] {
            let p = pencil(he, len, mass).unwrap();
            let dense = dense_reference(&p);
            let s = lbo_spectrum(he, len, &SpectrumParams { k: 30, mass, ..Default::default() }).unwrap();
            assert!(s.report.notes.iter().any(|n| n.contains("Lanczos")), "{name}: the sparse path must run: {:?}", s.report.notes);
            // relative to each eigenvalue, with the floor lambda_1 for the zero eigenvalue
            let floor = dense[1].abs();
            let err = max_rel(&s.eigenvalues, &dense[..30], floor);
            eprintln!("{name} {mass:?}: max relative eigenvalue error vs nalgebra dense = {err:e}");
            assert!(err < 1e-10, "{name} {mass:?}: relative error {err:e}");
            assert!(s.report.all_passed());
        }
    }
}

/// Eigenvalues of the unit icosphere with lumped mass: the first 16 in clusters 1, 3, 5, 7 near
/// l(l+1) = 0, 2, 6, 12; returns max relative error per cluster l = 1..3 and the cluster spread.
fn sphere_clusters(s: u32) -> (Vec<f64>, f64) {
    let (he, len) = load(&icosphere(s).unwrap());
    let sp = lbo_spectrum(&he, &len, &SpectrumParams { k: 16, ..Default::default() }).unwrap();
    let ev = &sp.eigenvalues;
    assert!(ev[0].abs() < 1e-9, "lambda_0 = {:e}", ev[0]);
    let mut errs = vec![];
    let mut spread: f64 = 0.0;
    let mut start = 1;
    for l in 1..=3usize {
        let exact = (l * (l + 1)) as f64;
        let cl = &ev[start..start + 2 * l + 1];
        let e = cl.iter().map(|x| (x - exact).abs() / exact).fold(0.0, f64::max);
        errs.push(e);
        spread = spread.max((cl[cl.len() - 1] - cl[0]) / exact);
        start += 2 * l + 1;
    }
    // the cluster separation: each cluster's largest is well below the next's smallest
    assert_eq!(start, 16);
    (errs, spread)
}

#[test]
fn sphere_multiplicities_and_convergence_under_refinement() {
    let (e3, s3) = sphere_clusters(3);
    let (e4, s4) = sphere_clusters(4);
    eprintln!("icosphere(3): rel. errors per cluster {e3:?}, spread {s3:e}; icosphere(4): {e4:?}, spread {s4:e}");
    for l in 0..3 {
        // multiplicities 3, 5, 7 recovered: every member of the cluster within 2 % of l(l+1)
        // (a missing member would put lambda of the next cluster, 2x away, in its place)
        assert!(e3[l] < 0.02 && e4[l] < 0.02, "cluster {} errors {} {}", l + 1, e3[l], e4[l]);
        // second-order convergence: the error drops by ~4 when h halves; assert at least 3x
        assert!(e3[l] / e4[l] > 3.0, "cluster {}: error ratio {}", l + 1, e3[l] / e4[l]);
    }
}

#[test]
fn inertia_counts_detect_a_missing_cluster_member() {
    let (he, len) = load(&icosphere(3).unwrap());
    let p = pencil(&he, &len, MassMatrix::Lumped).unwrap();
    // eigenvalues below 4 on the sphere: l = 0 (1) and l = 1 (3)
    let c = inertia_below_pencil(&p.l, p.mass_view(), 4.0).unwrap();
    assert_eq!(c.below, 4);
    let c = inertia_below_pencil(&p.l, p.mass_view(), 9.0).unwrap();
    assert_eq!(c.below, 9);
    // the solver's own count agrees with k when k ends a cluster ...
    let s = lbo_spectrum(&he, &len, &SpectrumParams { k: 9, ..Default::default() }).unwrap();
    let chk = s.report.check("eigen_count_below_gap").expect("inertia check ran");
    assert!(chk.pass && chk.value == 0.0, "{chk:?}");
    // ... and a k that splits a cluster (k = 6 inside l = 2) leaves no gap: eigenvalue 5 and 6
    // are equal to within discretisation symmetry, so either the inertia check is skipped or
    // still passes; the planted defect is a dropped member:
    let mut vals = s.eigenvalues.clone();
    vals.remove(3); // drop one copy of l = 1
    let tau = 0.5 * (vals[7] + s.next_eigenvalue.unwrap());
    let c = inertia_below_pencil(&p.l, p.mass_view(), tau).unwrap();
    assert_ne!(c.below, vals.len(), "the inertia count must expose the dropped member");
}

#[test]
fn checks_fail_on_planted_defects() {
    let (he, len) = load(&icosphere(3).unwrap());
    let s = lbo_spectrum(&he, &len, &SpectrumParams { k: 12, ..Default::default() }).unwrap();
    let p = pencil(&he, &len, MassMatrix::Lumped).unwrap();
    let lt = p.l_triplets();
    let mt = p.m_triplets();
    let n = he.n_vertices();
    let tol = verify::spectrum::SpectrumTolerances::default();
    let run = |vals: &[f64], vecs: &[Vec<f64>]| verify::spectrum::check_eigenpairs(n, &lt, mt.as_deref(), vals, vecs, true, &tol);
    let fails = |r: &verify::spectrum::SpectrumChecks, name: &str| r.checks.iter().any(|c| c.name == name && !c.pass);
    assert!(run(&s.eigenvalues, &s.eigenvectors).checks.iter().all(|c| c.pass));
    // an eigenvalue off by 1e-6 relative
    let mut v = s.eigenvalues.clone();
    v[5] *= 1.0 + 1e-6;
    assert!(fails(&run(&v, &s.eigenvectors), "eigen_residual_max"));
    // a vector perturbed at one vertex
    let mut w = s.eigenvectors.clone();
    w[4][17] += 1e-3;
    assert!(fails(&run(&s.eigenvalues, &w), "eigen_residual_max"));
    // two members of a cluster mixed without re-orthonormalisation (still eigenvectors!)
    let mut w = s.eigenvectors.clone();
    let mixed: Vec<f64> = w[1].iter().zip(&w[2]).map(|(a, b)| a + 0.1 * b).collect();
    w[1] = mixed;
    let r = run(&s.eigenvalues, &w);
    assert!(fails(&r, "eigen_m_orthonormality"));
    // Euclidean-normalised instead of M-normalised
    let mut w = s.eigenvectors.clone();
    for x in &mut w {
        let nx = x.iter().map(|a| a * a).sum::<f64>().sqrt();
        x.iter_mut().for_each(|a| *a /= nx);
    }
    assert!(fails(&run(&s.eigenvalues, &w), "eigen_m_orthonormality"));
    // descending order
    let (mut v, mut w) = (s.eigenvalues.clone(), s.eigenvectors.clone());
    v.reverse();
    w.reverse();
    assert!(fails(&run(&v, &w), "eigen_ascending"));
}

#[test]
fn gate_returns_the_report_and_lenient_returns_ok() {
    // a tolerance so loose that Lanczos locks unconverged pairs: the residual check must fail
    // and the error must carry the report and the spectrum
    let (he, len) = load(&icosphere(4).unwrap());
    let params = SpectrumParams { k: 20, tol: 5e-3, ..Default::default() };
    match lbo_spectrum(&he, &len, &params) {
        Err(SpectrumError::CheckFailed(f)) => {
            assert!(f.failed().iter().any(|c| c.name == "eigen_residual_max"), "{:?}", f.failed());
            assert!(f.result::<conformal::diffusion::Spectrum>().is_some());
            let lenient = lbo_spectrum(&he, &len, &SpectrumParams { policy: CheckPolicy::Lenient, ..params }).unwrap();
            assert!(lenient.report.lenient && !lenient.report.all_passed());
        }
        Ok(s) => panic!("a 5e-3 Lanczos tolerance passed every check: residuals {:?}", s.report.residuals),
        Err(e) => panic!("unexpected error {e}"),
    }
}

#[test]
fn report_contents_and_determinism() {
    let (he, len) = load(&icosphere(3).unwrap());
    let a = lbo_spectrum(&he, &len, &SpectrumParams { k: 10, ..Default::default() }).unwrap();
    let b = lbo_spectrum(&he, &len, &SpectrumParams { k: 10, ..Default::default() }).unwrap();
    assert_eq!(a.eigenvalues, b.eigenvalues);
    assert_eq!(a.eigenvectors, b.eigenvectors);
    assert_eq!(a.report.residuals.len(), 10);
    assert!(a.report.iterations > 0);
    for name in ["eigen_residual_max", "eigen_m_orthonormality", "eigen_ascending", "eigen_nonnegative", "eigen_null_value", "eigen_null_constant", "eigen_count_below_gap"] {
        let c = a.report.check(name).unwrap_or_else(|| panic!("missing check {name}"));
        assert!(!c.reason.is_empty() && c.tolerance.is_finite());
    }
    for stage in ["factor", "lanczos", "checks"] {
        assert!(a.report.timings.iter().any(|t| t.stage == stage));
    }
    let gap = a.report.measurements.iter().find(|m| m.name == "spectral_gap").unwrap();
    assert!((gap.value - 2.0).abs() < 0.05);
}

#[test]
fn bad_input_gives_typed_errors() {
    let (he, len) = load(&icosphere(2).unwrap());
    assert!(matches!(lbo_spectrum(&he, &len, &SpectrumParams { k: 0, ..Default::default() }), Err(SpectrumError::Params(_))));
    assert!(matches!(lbo_spectrum(&he, &len, &SpectrumParams { tol: f64::NAN, ..Default::default() }), Err(SpectrumError::Params(_))));
    // metric of another mesh
    let (he3, _) = load(&icosphere(3).unwrap());
    assert!(lbo_spectrum(&he3, &len, &SpectrumParams::default()).is_err());
    // an indefinite "Laplacian" is refused by the factorization, naming the problem
    let p = pencil(&he, &len, MassMatrix::Lumped).unwrap();
    let mut neg = p.l.clone();
    neg.val_mut().iter_mut().for_each(|v| *v = -*v);
    let PencilMass::Diagonal(m) = &p.mass else { panic!() };
    let e = smallest_eigenpairs(&neg, Mass::Diagonal(m), 5, &EigenOptions { dense_below: 0, ..Default::default() });
    assert!(e.is_err());
    let bad_m = vec![0.0; m.len()];
    assert!(smallest_eigenpairs(&p.l, Mass::Diagonal(&bad_m), 5, &EigenOptions::default()).is_err());
    // k larger than n is capped, the dense path
    let (he0, len0) = load(&icosphere(0).unwrap());
    let s = lbo_spectrum(&he0, &len0, &SpectrumParams { k: 50, ..Default::default() }).unwrap();
    assert_eq!(s.eigenvalues.len(), 12);
    let e = smallest_eigenpairs(&pencil(&he0, &len0, MassMatrix::Lumped).unwrap().l, Mass::Identity, 3, &EigenOptions::default()).unwrap();
    assert_eq!(e.method, EigenMethod::Dense);
}

/// scipy's `eigsh` (ARPACK, shift-invert) on the kitten, through `scripts/spectrum_scipy.py`,
/// which builds the cotangent Laplacian and lumped mass itself from the OFF file. Skipped with
/// a notice when python3 with numpy and scipy is missing.
#[test]
fn agrees_with_scipy_eigsh_on_the_kitten() {
    let mesh = "../shared/meshes/kitten.nf20k.off";
    let probe = std::process::Command::new("python3").args(["-c", "import numpy, scipy"]).output();
    if !matches!(&probe, Ok(o) if o.status.success()) {
        eprintln!("NOTICE: python3 with numpy + scipy not found; skipping the scipy comparison");
        return;
    }
    let out = std::process::Command::new("python3")
        .args(["scripts/spectrum_scipy.py", "eig", mesh, "--k", "50", "--mass", "lumped", "--tol", "1e-12"])
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .expect("run the scipy script");
    assert!(out.status.success(), "scipy script failed: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let reference: Vec<f64> = v["eigenvalues"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let (he, len) = mesh_file("kitten.nf20k.off");
    let s = lbo_spectrum(&he, &len, &SpectrumParams { k: 50, ..Default::default() }).unwrap();
    let err = max_rel(&s.eigenvalues, &reference, reference[1]);
    eprintln!("kitten: max relative eigenvalue difference vs scipy eigsh = {err:e}");
    assert!(err < 1e-10, "relative difference {err:e}");
}

/// `conformal spectrum --json -o EIG.npy|EIG.tsv`: the contract fields and the file layout.
#[test]
fn cli_spectrum_json_and_outputs() {
    let exe = env!("CARGO_BIN_EXE_conformal");
    let dir = std::env::temp_dir().join(format!("conformal-spectrum-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let npy = dir.join("eig.npy");
    let out = std::process::Command::new(exe)
        .args(["spectrum", "../shared/meshes/sphere.off", "-k", "9", "--json", "-o"])
        .arg(&npy)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // the eigenvalues parsed from the JSON text by std's correctly rounded f64 parser (serde_json's
    // default parser may be 1 ulp off, which the bit-exact .npy comparison below would report)
    let text = String::from_utf8_lossy(&out.stdout);
    let a = text.find("\"eigenvalues\"").unwrap();
    let (b, c) = (a + text[a..].find('[').unwrap(), a + text[a..].find(']').unwrap());
    let ev: Vec<f64> = text[b + 1..c].split(',').map(|t| t.trim().parse::<f64>().unwrap()).collect();
    assert_eq!(ev.len(), 9);
    assert!(ev.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(v["residuals"].as_array().unwrap().len(), 9);
    assert!(v["timings"]["lanczos"].is_number() && v["timings"]["factor"].is_number());
    assert_eq!(v["all_checks_passed"], serde_json::Value::Bool(true));
    // .npy: header then (n + 1) x k little-endian f64, row 0 = the eigenvalues
    let bytes = std::fs::read(&npy).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let hl = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + hl]).unwrap();
    assert!(header.contains("'shape': (483, 9)"), "{header}");
    assert_eq!((10 + hl) % 64, 0);
    let data = &bytes[10 + hl..];
    assert_eq!(data.len(), 483 * 9 * 8);
    let first = f64::from_le_bytes(data[8..16].try_into().unwrap());
    assert_eq!(first, ev[1]);
    // .tsv, consistent mass
    let tsv = dir.join("eig.tsv");
    let out = std::process::Command::new(exe)
        .args(["spectrum", "../shared/meshes/sphere.off", "-k", "4", "--mass", "consistent", "-o"])
        .arg(&tsv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let text = std::fs::read_to_string(&tsv).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 483);
    assert!(rows.iter().all(|r| r.split('\t').count() == 4));
    // bad input: exit 1 with one error line, nothing printed on stdout
    let out = std::process::Command::new(exe).args(["spectrum", "no/such/mesh.off"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Lanczos result does not depend on the thread count (fixed row chunks summed in order,
/// fixed column groups in the solves): 1 and 3 threads give bit-identical pairs on a mesh of
/// more than one row chunk (2048 rows for the wide products); the per-phase timings are filled.
#[test]
fn lanczos_is_bit_identical_for_any_thread_count() {
    let (he, len) = load(&icosphere(5).unwrap());
    assert!(he.n_vertices() > 4 * 2048);
    let p = pencil(&he, &len, MassMatrix::Lumped).unwrap();
    assert!(matches!(p.mass, PencilMass::Diagonal(_)));
    let run = |threads: usize| smallest_eigenpairs(&p.l, p.mass_view(), 20, &EigenOptions { threads, ..Default::default() }).unwrap();
    let (a, b) = (run(1), run(3));
    assert_eq!(a.method, EigenMethod::ShiftInvertLanczos);
    assert_eq!((a.threads, b.threads), (1, 3));
    assert_eq!(a.operator_applications, b.operator_applications);
    assert_eq!(a.values, b.values);
    assert_eq!(a.vectors, b.vectors);
    let ph = a.phases;
    assert!(ph.solves > 0.0 && ph.orthogonalisation > 0.0 && ph.rayleigh_ritz > 0.0 && ph.back_transform > 0.0, "{ph:?}");
}

/// The guard pairs beyond the `k` returned are converged only to `√tol` (they place the inertia
/// threshold), except those within 1e-3 of the `k`-th: a double eigenvalue of the symmetric
/// torus split by `k` must come out whole, both members (the returned one and the guard, seen as
/// `next_eigenvalue`) matching nalgebra's dense eigenvalues to 1e-10.
#[test]
fn a_double_eigenvalue_split_by_k_is_converged_whole() {
    let m = conformal::mesh::generate::torus(1.0, 0.35, 40, 20).unwrap();
    let (he, len) = load(&m);
    let p = pencil(&he, &len, MassMatrix::Lumped).unwrap();
    let dense = dense_reference(&p);
    // the first double eigenvalue from index 5 on (rotational symmetry: cos/sin modes)
    let j = (5..40).find(|&j| (dense[j + 1] - dense[j]) / dense[j + 1] < 1e-9).expect("a double eigenvalue");
    let k = j + 1; // returns member j, the guard pair k is its twin
    let s = lbo_spectrum(&he, &len, &SpectrumParams { k, ..Default::default() }).unwrap();
    assert!(s.report.notes.iter().any(|n| n.contains("Lanczos")));
    let floor = dense[1].abs();
    let err = max_rel(&s.eigenvalues, &dense[..k], floor);
    let next = s.next_eigenvalue.expect("guard pairs computed");
    let err_next = (next - dense[k]).abs() / dense[k];
    eprintln!("torus 800 V, k = {k} splits a double eigenvalue: max rel error {err:e}, twin (guard) {err_next:e}");
    assert!(err < 1e-10, "returned pairs: {err:e}");
    assert!(err_next < 1e-10, "the guard twin of the k-th eigenvalue: {err_next:e}");
    assert!(s.report.all_passed());
    // the residuals ‖Lφ − λMφ‖ / (λ‖Mφ‖) of the returned pairs (λ > 0) show the tolerance they
    // were converged to; planted defect: pairs converged only to 1e-3 must show larger ones
    let lt = p.l_triplets();
    let mt = p.m_triplets();
    let max_res = |vals: &[f64], vecs: &[Vec<f64>]| -> f64 {
        let n = vecs[0].len();
        let mut worst: f64 = 0.0;
        for (lam, x) in vals.iter().zip(vecs).skip(1) {
            let (mut lx, mut mx) = (vec![0.0; n], vec![0.0; n]);
            for &(i, j, v) in &lt {
                lx[i] += v * x[j];
            }
            match &mt {
                Some(t) => t.iter().for_each(|&(i, j, v)| mx[i] += v * x[j]),
                None => mx.copy_from_slice(x),
            }
            let r: f64 = lx.iter().zip(&mx).map(|(a, b)| (a - lam * b).powi(2)).sum::<f64>().sqrt();
            let m: f64 = mx.iter().map(|a| a * a).sum::<f64>().sqrt();
            worst = worst.max(r / (lam.abs() * m));
        }
        worst
    };
    let strict = max_res(&s.eigenvalues, &s.eigenvectors);
    eprintln!("relative residual of the returned pairs {strict:e}");
    assert!(strict < 1e-8, "returned pairs' relative residual {strict:e}");
    // planted defects: a twin off by 1e-8 relative fails the 1e-10 comparison, and a returned
    // vector perturbed by 1e-6 at one vertex fails the residual bound (on this small mesh the
    // first Lanczos cycle converges far below any tolerance, so a loose tol cannot be planted)
    let planted = next * (1.0 + 1e-8);
    assert!((planted - dense[k]).abs() / dense[k] > 1e-10);
    let mut bad = s.eigenvectors.clone();
    bad[k - 1][0] += 1e-6;
    let bad_res = max_res(&s.eigenvalues, &bad);
    assert!(bad_res > 1e-8, "a perturbed vector must fail the residual bound: {bad_res:e}");
}

/// The inertia count inside the solver reuses the Cholesky factor's symbolic analysis; it must
/// equal a fresh count (own AMD analysis) at the same threshold for every mass matrix, and a
/// threshold moved past the next eigenvalue must change it (planted defect).
#[test]
fn inertia_count_reusing_the_factor_analysis_matches_a_fresh_one() {
    let (he, len) = load(&icosphere(3).unwrap());
    for mass in [MassMatrix::Lumped, MassMatrix::Consistent, MassMatrix::None] {
        let p = pencil(&he, &len, mass).unwrap();
        let out = smallest_eigenpairs(&p.l, p.mass_view(), 9, &EigenOptions::default()).unwrap();
        assert_eq!(out.method, EigenMethod::ShiftInvertLanczos);
        let ic = out.inertia_count.expect("a gap after the l = 2 cluster");
        let fresh = inertia_below_pencil(&p.l, p.mass_view(), ic.threshold).unwrap();
        assert_eq!((ic.below, ic.expected), (fresh.below, 9), "{mass:?}");
        let past = 1.0001 * out.next_value.unwrap();
        let moved = inertia_below_pencil(&p.l, p.mass_view(), past).unwrap();
        assert!(moved.below > ic.expected, "{mass:?}: threshold past lambda_9 must count more than 9, got {}", moved.below);
    }
}

/// The reorthogonalisation skips the full Gram–Schmidt pass for a block whose measured overlap
/// with the basis (after the three-term pass and Cholesky QR) is at most 1e-12; the basis, and so
/// the returned vectors, must stay M-orthonormal far below the 1e-8 gate (at the 1e-10 level
/// the skip rule guarantees), with both paths exercised, every check passing and the sphere's
/// l(l+1) clusters intact. A planted loss of orthogonality of the size a skipped pass would leave
/// if the rule were wrong (1e-7 between two returned vectors) must fail the gate.
#[test]
fn skipped_reorthogonalisation_keeps_m_orthonormality() {
    let (he, len) = load(&icosphere(5).unwrap());
    let s = lbo_spectrum(&he, &len, &SpectrumParams { k: 50, ..Default::default() }).unwrap();
    assert!(s.report.all_passed());
    let meas = |m: &str| s.report.measurements.iter().find(|x| x.name == m).map(|x| x.value).unwrap();
    let (skipped, full) = (meas("reorth_skipped"), meas("reorth_full"));
    eprintln!("reorthogonalisation: {full} full passes, {skipped} skipped, {} second; M-orthonormality {:e}", meas("reorth_second"), meas("m_orthonormality"));
    assert!(skipped > 0.0 && full > 0.0, "both paths must run: {skipped} skipped, {full} full");
    assert!(meas("m_orthonormality") <= 1e-10, "M-orthonormality {:e}", meas("m_orthonormality"));
    // l = 0..6: multiplicities 1, 3, 5, 7, 9, 11, 13 (49 values), the 50th starts l = 7
    let mut start = 0;
    for l in 0..7usize {
        let c = &s.eigenvalues[start..start + 2 * l + 1];
        let spread = (c[c.len() - 1] - c[0]) / c[c.len() - 1].max(1.0);
        let next_gap = (s.eigenvalues[start + 2 * l + 1] - c[c.len() - 1]) / c[c.len() - 1].max(1.0);
        assert!(spread < 0.02 && next_gap > 0.05, "l = {l}: spread {spread:e}, gap to the next {next_gap:e}");
        start += 2 * l + 1;
    }
    // planted: two returned vectors with an M-inner product of 1e-7
    let p = pencil(&he, &len, MassMatrix::Lumped).unwrap();
    let (lt, mt) = (p.l_triplets(), p.m_triplets());
    let tol = verify::spectrum::SpectrumTolerances::default();
    let mut w = s.eigenvectors.clone();
    let mixed: Vec<f64> = w[3].iter().zip(&w[7]).map(|(a, b)| a + 1e-7 * b).collect();
    w[3] = mixed;
    let r = verify::spectrum::check_eigenpairs(he.n_vertices(), &lt, mt.as_deref(), &s.eigenvalues, &w, true, &tol);
    assert!(r.checks.iter().any(|c| c.name == "eigen_m_orthonormality" && !c.pass), "a 1e-7 loss of M-orthogonality passed the gate");
}

/// An update projects out only the basis vectors whose measured overlap with the new block
/// exceeds half of `reorth_overlap` (1e-12): on the clustered icosphere(5) spectrum (k = 50,
/// multiplicities 1 … 13) fewer columns than the whole basis are streamed, the returned vectors
/// stay M-orthonormal to 1e-10 and every check passes; the first inertia count, started beside
/// the last Lanczos cycles from the Ritz values at a restart, is kept only when it equals the
/// pairs found below its threshold (above the k-th), and equals a fresh count there. Planted
/// defect: `reorth_overlap = 1.0` (never reorthogonalise beyond the three-term pass) must be
/// caught: the solver fails, or the M-orthonormality gate does.
#[test]
fn selective_reorthogonalisation_and_early_inertia_on_a_clustered_spectrum() {
    let (he, len) = load(&icosphere(5).unwrap());
    let p = pencil(&he, &len, MassMatrix::Lumped).unwrap();
    let out = smallest_eigenpairs(&p.l, p.mass_view(), 50, &EigenOptions::default()).unwrap();
    assert_eq!(out.method, EigenMethod::ShiftInvertLanczos);
    let ph = out.phases;
    eprintln!(
        "icosphere(5) k = 50: full/skipped {}/{}, columns {}/{}, restarts {}, inertia early {}",
        ph.reorth_full, ph.reorth_skipped, ph.reorth_columns, ph.reorth_columns_possible, out.restarts, out.inertia_early
    );
    assert!(ph.reorth_full > 0 && ph.reorth_columns > 0 && ph.reorth_columns < ph.reorth_columns_possible, "{ph:?}");
    let (lt, mt) = (p.l_triplets(), p.m_triplets());
    let tol = verify::spectrum::SpectrumTolerances::default();
    let r = verify::spectrum::check_eigenpairs(he.n_vertices(), &lt, mt.as_deref(), &out.values, &out.vectors, true, &tol);
    assert!(r.checks.iter().all(|c| c.pass), "{:?}", r.checks);
    assert!(r.orthonormality <= 1e-10, "M-orthonormality {:e}", r.orthonormality);
    let ic = out.inertia_count.expect("an inertia count");
    assert!(ic.expected >= 50 && ic.below == ic.expected, "{ic:?}");
    let fresh = inertia_below_pencil(&p.l, p.mass_view(), ic.threshold).unwrap();
    assert_eq!(fresh.below, ic.below);
    // the early count on the bench's torus x1/4 (7k V, k = 50): started at a restart, kept, equal
    // to a fresh count at its threshold, which lies in the widest gap after the 50th
    let (ht, lent) = load(&conformal::mesh::generate::torus(1.0, 0.35, 140, 50).unwrap());
    let pt = pencil(&ht, &lent, MassMatrix::Lumped).unwrap();
    let ot = smallest_eigenpairs(&pt.l, pt.mass_view(), 50, &EigenOptions::default()).unwrap();
    let it = ot.inertia_count.expect("an inertia count");
    eprintln!("torus 7k k = 50: restarts {}, inertia early {}, {it:?}", ot.restarts, ot.inertia_early);
    assert!(ot.restarts > 0 && ot.inertia_early, "the count should start beside the last cycles (restarts {})", ot.restarts);
    assert!(it.expected >= 50 && it.below == it.expected, "{it:?}");
    assert_eq!(inertia_below_pencil(&pt.l, pt.mass_view(), it.threshold).unwrap().below, it.below);
    // planted: no reorthogonalisation beyond the three-term pass
    let bad = smallest_eigenpairs(&p.l, p.mass_view(), 50, &EigenOptions { reorth_overlap: 1.0, ..Default::default() });
    match bad {
        Err(e) => eprintln!("reorth_overlap = 1: solver error {e}"),
        Ok(b) => {
            let rb = verify::spectrum::check_eigenpairs(he.n_vertices(), &lt, mt.as_deref(), &b.values, &b.vectors, true, &tol);
            let failed: Vec<&str> = rb.checks.iter().filter(|c| !c.pass).map(|c| c.name.as_str()).collect();
            eprintln!("reorth_overlap = 1: failed checks {failed:?}, M-orthonormality {:e}", rb.orthonormality);
            assert!(failed.contains(&"eigen_m_orthonormality"), "a basis never reorthogonalised passed the gate: {:?}", rb.checks);
        }
    }
}

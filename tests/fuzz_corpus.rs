//! Replays every file of the fuzz corpus (`fuzz/corpus/<target>/`) through the same checks
//! the cargo-fuzz targets run (`fuzz/check.rs`, `fuzz/ricci_check.rs`,
//! `fuzz/flatten_check.rs`, `fuzz/verify_check.rs`), under plain `cargo test`, so the
//! targets' logic is compiled and run by CI: no panic; every successful read has indices in
//! range, round-trips bit-exactly through every writer and yields consistent half-edge
//! connectivity when it builds; every error has a message; every map and checker returns
//! finite numbers and keeps its invariants (see each check file).
use std::path::PathBuf;

use conformal::mesh::io::Format;

#[path = "../fuzz/check.rs"]
mod check;

/// The corpus `fuzz/corpus/<target>/` (minimized by `cargo fuzz cmin`) and the findings
/// `fuzz/regressions/<target>/` (minimized reproducers, kept whatever cmin does).
fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let dir = root.join("corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    assert!(files.len() >= 10, "{target}: corpus has only {} files", files.len());
    if let Ok(found) = std::fs::read_dir(root.join("regressions").join(target)) {
        files.extend(found.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()));
    }
    files.sort();
    files.into_iter().map(|p| {
        let b = std::fs::read(&p).unwrap();
        (p, b)
    }).collect()
}

fn replay(target: &str, f: impl Fn(&[u8])) {
    for (path, bytes) in corpus(target) {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&bytes)));
        assert!(r.is_ok(), "{target}: {} panicked", path.display());
    }
}

#[test]
fn corpus_read_obj() {
    replay("read_obj", |b| check::check_read(b, Format::Obj));
}

#[test]
fn corpus_read_off() {
    replay("read_off", |b| check::check_read(b, Format::Off));
}

#[test]
fn corpus_read_ply() {
    replay("read_ply", |b| check::check_read(b, Format::Ply));
}

#[test]
fn corpus_build_mesh() {
    replay("build_mesh", check::check_build);
}

/// The corpus holds both accepted and rejected inputs, so both paths are replayed.
#[test]
fn corpus_exercises_success_and_failure() {
    for (target, format) in [("read_obj", Format::Obj), ("read_off", Format::Off), ("read_ply", Format::Ply)] {
        let results: Vec<bool> = corpus(target)
            .iter()
            .map(|(_, b)| conformal::mesh::io::read_bytes(b, format).is_ok())
            .collect();
        assert!(results.iter().any(|&ok| ok), "{target}: no valid seed");
        assert!(results.iter().any(|&ok| !ok), "{target}: no malformed seed");
    }
    let built = corpus("build_mesh")
        .iter()
        .filter(|(_, b)| {
            let (p, t) = check::decode_mesh(b);
            conformal::Mesh::new(p, t).map(|m| conformal::HalfEdgeMesh::new(&m).is_ok()).unwrap_or(false)
        })
        .count();
    assert!(built > 0, "build_mesh: no seed builds a half-edge mesh");
}

#[path = "../fuzz/ricci_check.rs"]
mod ricci_check;

/// Replays `fuzz/corpus/ricci/` through the `ricci` target's checks.
#[test]
fn corpus_ricci() {
    replay("ricci", ricci_check::check_ricci);
}

#[path = "../fuzz/flatten_check.rs"]
mod flatten_check;

#[path = "../fuzz/verify_check.rs"]
mod verify_check;

/// Replays `fuzz/corpus/flatten/` through the `flatten` target's checks and asserts that the
/// corpus exercises every method both to a computed map and to a typed error. A map returned
/// `Ok` with failing checks is a finding unless the run was lenient (`allow_flips`).
#[test]
fn corpus_flatten() {
    use flatten_check::{Method, Outcome};
    let mut seen: Vec<(Method, bool, bool)> = Method::ALL.iter().map(|&m| (m, false, false)).collect();
    let mut ok_failed = 0;
    for (path, bytes) in corpus("flatten") {
        let r = std::panic::catch_unwind(|| flatten_check::check_flatten(&bytes));
        let outcome = r.unwrap_or_else(|_| panic!("flatten: {} panicked", path.display()));
        let method = Method::ALL[bytes.first().copied().unwrap_or(0) as usize % Method::ALL.len()];
        let entry = seen.iter_mut().find(|e| e.0 == method).expect("method");
        match &outcome {
            Outcome::Passed => entry.1 = true,
            Outcome::OkWithFailedChecks(lines) => {
                entry.1 = true;
                ok_failed += 1;
                eprintln!("flatten: {} ({method:?}) returned Ok with failed checks: {}", path.display(), lines.join("; "));
            }
            // a failed check still computed the map: it is carried inside the error
            Outcome::Error(name) => {
                entry.2 = true;
                if name == "CheckFailed" {
                    entry.1 = true;
                }
            }
            Outcome::Skipped => {}
        }
    }
    eprintln!("flatten: {ok_failed} lenient inputs returned Ok with failed checks");
    for (m, ok, err) in seen {
        assert!(ok, "flatten corpus: no input where {m:?} computes a map (Ok, or CheckFailed carrying it)");
        assert!(err, "flatten corpus: no input where {m:?} returns an error");
    }
}

#[path = "../fuzz/landmarks_check.rs"]
mod landmarks_check;

/// Replays `fuzz/corpus/landmarks/` through the `landmarks` target's checks.
#[test]
fn corpus_landmarks() {
    replay("landmarks", landmarks_check::check_landmarks);
    let (mut ok, mut err, mut cut_hyperbolic) = (0, 0, 0);
    for (_, b) in corpus("landmarks") {
        let Some((&k, text)) = b.split_first() else { continue };
        let h = conformal::HalfEdgeMesh::new(&landmarks_check::base_mesh(k).unwrap()).unwrap();
        match conformal::topology::landmarks::parse_landmark_bytes(text, &h) {
            Ok(l) => {
                ok += 1;
                let c = conformal::topology::landmark_cut::cut_along_landmarks(&h, &l).unwrap();
                if c.euler_characteristic < 0 && c.components == 1 {
                    cut_hyperbolic += 1;
                }
            }
            Err(_) => err += 1,
        }
    }
    assert!(ok > 0 && err > 0 && cut_hyperbolic > 0, "landmarks corpus: {ok} accepted, {err} rejected, {cut_hyperbolic} hyperbolic cuts");
}

/// Planted defect: the `landmarks` harness's independent rule check catches curves that a
/// reader without the edge, simplicity, disjointness or boundary checks would accept.
#[test]
fn landmarks_harness_catches_planted_defects() {
    use conformal::topology::landmarks::{Landmark, LandmarkKind};
    use conformal::VertexId;
    let h = conformal::HalfEdgeMesh::new(&conformal::mesh::generate::disk(4).unwrap()).unwrap();
    let deep: Vec<VertexId> = (0..h.n_vertices())
        .map(VertexId::from_idx)
        .filter(|&v| !h.is_boundary_vertex(v) && h.neighbors(v).iter().all(|n| !h.is_boundary_vertex(*n)))
        .collect();
    let v = deep[0];
    let ring = h.neighbors(v);
    let lm = |vs: Vec<VertexId>| Landmark { name: None, kind: LandmarkKind::Slit, vertices: vs, line: 1 };
    let good = lm(vec![ring[0], v, ring[2]]);
    assert!(!panics(|| landmarks_check::obeys_rules(&[good.clone()], &h)));
    let far = (0..h.n_vertices()).map(VertexId::from_idx).find(|w| !h.neighbors(v).contains(w) && *w != v).unwrap();
    for bad in [
        vec![lm(vec![ring[0], v, far])],                    // not an edge
        vec![lm(vec![ring[0], v, ring[0]])],                // repeated vertex
        vec![good.clone(), lm(vec![ring[2], ring[3], ring[4]])], // shares ring[2]
        vec![lm(vec![ring[0], v])],                         // too short
    ] {
        assert!(panics(|| landmarks_check::obeys_rules(&bad, &h)), "{bad:?}");
    }
}

/// Replays `fuzz/corpus/verify/` through the `verify` target's checks.
#[test]
fn corpus_verify() {
    replay("verify", verify_check::check_verify);
}

fn panics(f: impl FnOnce()) -> bool {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).is_err()
}

/// Planted defects: the `flatten` harness catches a NaN, a flip the map's quality does not
/// count, and a boundary vertex off the circle, in an otherwise correct disk map.
#[test]
fn flatten_harness_catches_planted_defects() {
    use conformal::maps::harmonic::{disk_harmonic_map, DiskMapOptions};
    let mesh = conformal::mesh::generate::disk(3).unwrap();
    let he = conformal::HalfEdgeMesh::new(&mesh).unwrap();
    let l = conformal::metric::EdgeLengths::from_positions(&he, mesh.positions()).unwrap();
    let (d, rep) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
    assert!(!panics(|| {
        flatten_check::disk_ok(&he, &d, &rep, false);
    }));
    // the centre vertex (0) is interior: NaN, then a fold through the boundary
    let mut nan = d.clone();
    nan.uv[0] = [f64::NAN, 0.0];
    assert!(panics(|| {
        flatten_check::disk_ok(&he, &nan, &rep, false);
    }));
    let mut folded = d.clone();
    folded.uv[0] = [5.0, 5.0];
    assert!(panics(|| {
        flatten_check::disk_ok(&he, &folded, &rep, false);
    }));
    let mut off = d.clone();
    let b = off.boundary[0].idx();
    off.uv[b] = [off.uv[b][0] * (1.0 + 1e-9), off.uv[b][1] * (1.0 + 1e-9)];
    assert!(panics(|| {
        flatten_check::disk_ok(&he, &off, &rep, false);
    }));
    // a report with a NaN residual or a check that passes above its tolerance
    let mut bad = rep.clone();
    bad.residuals.push(f64::NAN);
    assert!(panics(|| {
        flatten_check::disk_ok(&he, &d, &bad, false);
    }));
    let mut lying = rep.clone();
    lying.checks.push(conformal::report::Check { pass: true, ..conformal::report::Check::at_most("x", 2.0, 1.0, "") });
    assert!(panics(|| {
        flatten_check::disk_ok(&he, &d, &lying, false);
    }));
}

/// Planted defect: the `verify` harness catches a flip report that misclassifies one face.
#[test]
fn verify_harness_catches_planted_defects() {
    use verify::flips::{flip_report, ExpectedOrientation};
    let tris = [[0, 1, 2], [0, 2, 3]];
    let uv = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let signs = verify_check::planar_signs(&tris, &uv);
    let good = flip_report(&tris, &uv, ExpectedOrientation::CounterClockwise);
    assert!(!panics(|| verify_check::flips_agree(&good, &signs, verify::exact::Sign::Positive)));
    let mut wrong = good.clone();
    wrong.positive -= 1;
    wrong.flipped += 1;
    wrong.flipped_faces.push(1);
    assert!(panics(|| verify_check::flips_agree(&wrong, &signs, verify::exact::Sign::Positive)));
}

/// The finding `fuzz_input::KNOWN_GAUSS_BONNET_EXTREME_RATIO` (side ratios beyond ~2^1000
/// within one face collapsed the Euclidean corner angles), fixed in `verify/src/gauss_bonnet.rs`:
/// the reproducer passes with the known-finding exemption enforced.
#[test]
fn gauss_bonnet_extreme_ratio_stays_fixed() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz/regressions/verify/known-gauss-bonnet-extreme-ratio");
    let bytes = std::fs::read(path).expect("reproducer");
    verify_check::fuzz_input::enforce_known(|| verify_check::check_verify(&bytes));
}

/// The findings of the `verify` campaign, fixed in `verify` (exact power-of-two rescaling of
/// scale-invariant quantities): an infinite area-weighted mean |μ| when a face's area overflows
/// (a vertex at 1e300), an infinite conformality tolerance from an overflowing mesh size, and
/// Gauss–Bonnet failing a valid Euclidean metric with subnormal lengths. The minimized
/// reproducers (`fuzz/regressions/verify/known-*`, 16–17 bytes) are replayed by
/// `corpus_verify` too; this test names them.
#[test]
fn verify_findings_stay_fixed() {
    for name in [
        "known-beltrami-mean-overflow",
        "known-beltrami-mean-overflow-check",
        "known-beltrami-tolerance-overflow",
        "known-gauss-bonnet-tiny-lengths",
    ] {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions/verify").join(name);
        let bytes = std::fs::read(&path).expect("reproducer");
        assert!(!panics(|| verify_check::check_verify(&bytes)), "{name} reproduces again");
    }
}

#[path = "../fuzz/register_check.rs"]
mod register_check;

/// Replays `fuzz/corpus/register/` (and `fuzz/regressions/register/`) through the `register`
/// target's checks, both methods on every input; the corpus reaches a computed registration
/// of each method (the Euclidean `ok`), the landmarked hyperbolic path (`ok_landmarked`: a certified map with
/// landmarks) and the typed refusals (unpaired or malformed landmarks, different topology,
/// the Euclidean baseline on a closed surface).
#[test]
fn corpus_register() {
    let mut seen = [std::collections::BTreeMap::new(), std::collections::BTreeMap::new()];
    for (path, bytes) in corpus("register") {
        let r = std::panic::catch_unwind(|| register_check::check_register(&bytes));
        let outcome = r.unwrap_or_else(|_| panic!("register: {} panicked", path.display()));
        for k in 0..2 {
            *seen[k].entry(outcome[k]).or_insert(0usize) += 1;
        }
    }
    eprintln!("register corpus outcomes: euclidean {:?}, hyperbolic {:?}", seen[0], seen[1]);
    let [eu, hy] = &seen;
    for key in ["ok", "Landmark", "TopologyMismatch", "Unsupported"] {
        assert!(eu.contains_key(key), "euclidean never {key}: {eu:?}");
    }
    // (the target's meshes have no closed surface of genus >= 2, so the hyperbolic method's
    // maps are all landmarked ones; its closed path is tests/register_hyperbolic.rs's)
    for key in ["ok_landmarked", "Landmark", "TopologyMismatch", "Unsupported"] {
        assert!(hy.contains_key(key), "hyperbolic never {key}: {hy:?}");
    }
}

/// Planted defects: the `register` harness's validity check catches a NaN in the MAP, a
/// target face out of range, weights not summing to 1, and a map claimed bijective with a
/// flip, in an otherwise valid registration (the generated landmarked pair's Euclidean map).
#[test]
fn register_harness_catches_planted_defects() {
    use conformal::registration::{register, Method, RegisterParams};
    let (src, tgt, ls, lt) = register_check::pair(8, 2).expect("the generated pair");
    let good = register(&src, &tgt, &RegisterParams { method: Method::Euclidean, landmarks_src: ls, landmarks_tgt: lt, ..Default::default() }).expect("the Euclidean map of the pair");
    assert!(!panics(|| register_check::assert_valid(&good, &src, &tgt)));
    let mut nan = good.clone();
    nan.map.barycentric[3] = [f64::NAN, 0.5, 0.5];
    let mut out_of_range = good.clone();
    out_of_range.map.target_face[0] = tgt.n_faces() as u32;
    let mut not_affine = good.clone();
    not_affine.map.barycentric[1] = [0.5, 0.5, 0.5];
    let mut claimed = good.clone();
    claimed.flipped_faces = 1;
    claimed.bijective = true;
    for (what, bad) in [("NaN", nan), ("face out of range", out_of_range), ("weights", not_affine), ("bijective with a flip", claimed)] {
        assert!(panics(|| register_check::assert_valid(&bad, &src, &tgt)), "{what} not caught");
    }
}

/// A mutation campaign of the `register` target without cargo-fuzz (not run by default:
/// `cargo test --test fuzz_corpus -- --ignored register_mutation_campaign`): each case takes a
/// corpus file and mutates it (random bytes overwritten, inserted or dropped, xorshift seeded
/// by `CONFORMAL_FUZZ_SEED`, default 1), then runs both methods. A panic prints the input
/// bytes (write them to `fuzz/regressions/register/`) and fails. `CONFORMAL_FUZZ_CASES`
/// (default 300) cases.
#[test]
#[ignore]
fn register_mutation_campaign() {
    let env = |k: &str, d: u64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let mut state = env("CONFORMAL_FUZZ_SEED", 1).max(1);
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let seeds = corpus("register");
    let mut seen = std::collections::BTreeMap::new();
    let mut panicked = Vec::new();
    let prev = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for _ in 0..env("CONFORMAL_FUZZ_CASES", 300) {
        let mut b = seeds[(next() % seeds.len() as u64) as usize].1.clone();
        for _ in 0..1 + next() % 4 {
            let r = next();
            let at = if b.is_empty() { 0 } else { (r >> 8) as usize % b.len() };
            match r % 4 {
                0 | 1 if !b.is_empty() => b[at] = (r >> 32) as u8,
                2 => b.insert(at, (r >> 32) as u8),
                _ if b.len() > 5 => {
                    b.remove(at);
                }
                _ => b.push((r >> 32) as u8),
            }
        }
        match std::panic::catch_unwind(|| register_check::check_register(&b)) {
            Ok(o) => *seen.entry(o).or_insert(0usize) += 1,
            Err(p) => {
                let msg = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
                panicked.push((b, msg));
            }
        }
    }
    std::panic::set_hook(prev);
    eprintln!("register campaign outcomes [euclidean, hyperbolic]: {seen:?}");
    for (b, msg) in &panicked {
        eprintln!("PANIC on {b:?}: {msg}");
    }
    assert!(panicked.is_empty(), "{} inputs panicked", panicked.len());
}

//! Issue 10: the hyperbolic layout and the Fuchsian group stay correct at 50k–800k vertices.
//!
//! `uniformize` (flow + layout + deck group, one verdict) on `eight.off` refined by midpoint
//! subdivision and on the built-in genus-3 surface. Each run asserts the figures:
//! layout edge-length mismatch ≤ 1e-9 *relative to the edge*, layout consistency ≤ 1e-9,
//! relation residual ≤ 1e-9, every check passing (genus 3 through `uniformize`'s base-point
//! search and the best-conditioned rotation of the relation word, see
//! [`conformal::ricci::uniformize::ROOT_SEARCH_CONDITION`]).
//!
//! * `eight_49k_layout_and_group_are_exact` (3 rounds, 49k vertices) runs in CI;
//! * the 196k / 786k / genus-3 runs are `#[ignore]`d (minutes on a 2-core machine): run them
//!   with `cargo test --release --test layout_large -- --ignored --nocapture`.
use conformal::metric::EdgeLengths;
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, Uniformization, UniformizeParams};
use conformal::{HalfEdgeMesh, Mesh};

const EIGHT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off");

fn eight(rounds: usize) -> Mesh {
    let mut m = conformal::mesh::io::read(std::path::Path::new(EIGHT)).expect("eight.off");
    for _ in 0..rounds {
        m = conformal::mesh::generate::midpoint_subdivide(&m).expect("subdivision");
    }
    m
}

/// The bound, for all three figures.
const BOUND: f64 = 1e-9;

/// Every figure is asserted against the 1e-9.
fn run(name: &str, m: &Mesh) -> Uniformization {
    let he = HalfEdgeMesh::new(m).expect("connectivity");
    let l = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
    // lenient: the test's own assertions below decide (and print every figure first)
    let u = uniformize(&he, &l, &UniformizeParams { policy: CheckPolicy::Lenient, ..Default::default() }).expect("uniformize");
    let lay = u.layout.as_ref().expect("layout");
    let grp = u.group.as_ref().expect("deck group");
    let secs = |s: &str| u.report.timings.iter().find(|t| t.stage == s).map(|t| t.seconds).unwrap_or(f64::NAN);
    eprintln!(
        "{name}: V = {}, F = {}: edge mismatch {:.2e} relative ({:.2e} absolute), layout consistency {:.2e}, \
         relation residual {:.2e} (condition {:.2e}); flow {:.2} s, layout {:.2} s, deck group {:.2} s",
        he.n_vertices(),
        he.n_faces(),
        lay.max_relative_length_mismatch,
        lay.max_length_mismatch,
        grp.layout_consistency,
        grp.relation_residual,
        grp.relation_condition,
        secs("flow"),
        secs("layout"),
        secs("deck_group"),
    );
    for c in u.report.failed_checks() {
        eprintln!("  {}", conformal::report::failed_check_line(c));
    }
    assert!(lay.max_relative_length_mismatch <= BOUND, "{name}: edge mismatch {:e}", lay.max_relative_length_mismatch);
    assert!(grp.layout_consistency <= BOUND, "{name}: consistency {:e}", grp.layout_consistency);
    assert!(grp.relation_residual <= BOUND, "{name}: relation residual {:e}", grp.relation_residual);
    assert!(u.report.all_passed(), "{name}: {:?}", u.report.failed_checks());
    u
}

#[test]
fn eight_49k_layout_and_group_are_exact() {
    let u = run("eight.off x3 (49k)", &eight(3));
    // the layout and the deck group cost less than the flow (issue 10: end-to-end ≤ 2× flow)
    let secs = |s: &str| u.report.timings.iter().find(|t| t.stage == s).map(|t| t.seconds).unwrap_or(f64::NAN);
    eprintln!("layout + deck group = {:.2} x flow", (secs("layout") + secs("deck_group")) / secs("flow"));
    // eight.off's relation is well conditioned at the central root: no base-point search
    assert!(u.group.as_ref().unwrap().relation_condition < conformal::ricci::uniformize::ROOT_SEARCH_CONDITION);
    assert!(!u.report.notes.iter().any(|n| n.contains("base points tried")), "{:?}", u.report.notes);
}

/// The conditioning of the relation (genus_surface(3, 16), 2k vertices, in CI): the central
/// root's relation is ill-conditioned (condition > `ROOT_SEARCH_CONDITION`), `uniformize`
/// searches base points and keeps one whose error bound `condition × edge mismatch` is no
/// larger; the kept word is a relator (residual 3.4e-9 at this coarse size, asserted at 2×:
/// the 1e-9 is met from ~8k vertices on, 5.9e-10 at 110k) and every cyclic rotation of it is a
/// relator too (a conjugate), while a word with two letters swapped is not (planted defect).
#[test]
fn genus3_relation_is_read_where_it_is_well_conditioned() {
    use conformal::ricci::fuchsian::{deck_group, to_pairs, FuchsianParams};
    use conformal::ricci::layout::{layout, LayoutParams};
    let m = conformal::mesh::generate::genus_surface(3, 16).expect("genus 3");
    let he = HalfEdgeMesh::new(&m).expect("connectivity");
    let l = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
    let u = uniformize(&he, &l, &UniformizeParams { policy: CheckPolicy::Lenient, ..Default::default() }).expect("uniformize");
    let (lay, grp) = (u.layout.as_ref().unwrap(), u.group.as_ref().unwrap());
    // the central root, as uniformize tries it first
    let root0 = conformal::topology::tree_cotree::central_root(&he);
    let lp = LayoutParams { root: Some(root0), policy: CheckPolicy::Lenient, ..Default::default() };
    let (lay0, _) = layout(&he, u.ricci.lengths.as_slice(), u.geometry, &lp).expect("layout");
    let (grp0, _) = deck_group(&lay0, &FuchsianParams { policy: CheckPolicy::Lenient, ..Default::default() }).expect("group");
    let bound = |c: f64, m: f64| c * m.max(f64::EPSILON);
    eprintln!(
        "central root {root0}: condition {:.2e}, mismatch {:.2e}, residual {:.2e}; kept root {}: condition {:.2e}, mismatch {:.2e}, residual {:.2e}",
        grp0.relation_condition,
        lay0.max_relative_length_mismatch,
        grp0.relation_residual,
        lay.generators.root,
        grp.relation_condition,
        lay.max_relative_length_mismatch,
        grp.relation_residual
    );
    assert!(grp0.relation_condition > conformal::ricci::uniformize::ROOT_SEARCH_CONDITION);
    assert!(u.report.notes.iter().any(|n| n.contains("base points tried")), "{:?}", u.report.notes);
    assert!(
        bound(grp.relation_condition, lay.max_relative_length_mismatch)
            <= bound(grp0.relation_condition, lay0.max_relative_length_mismatch)
    );
    assert!(grp.relation_residual <= 6.8e-9, "relation residual {:e}", grp.relation_residual);
    assert!(u.report.all_passed(), "{:?}", u.report.failed_checks());
    // verify's f64 product on the root-frame generators: every rotation of the kept word is a
    // relator (the conjugate by a corner's deck transformation: residual 1.2e-6 in the
    // worst-conditioned rotation, whose corners lie far from the root — which is why the
    // residual is read at the best-conditioned one), a word with two letters swapped is not
    let gm: Vec<[[f64; 2]; 4]> = grp.generators.iter().map(|x| to_pairs(&x.map)).collect();
    let w = grp.relation_word.clone();
    for k in 0..w.len() {
        let mut r = w.clone();
        r.rotate_left(k);
        let v = verify::fuchsian::word_residual(&gm, &r, 1e-5);
        assert!(v.pass, "rotation {k}: {}", v.value);
    }
    let mut bad = w.clone();
    bad.swap(0, 1);
    assert_ne!(bad, w);
    let v = verify::fuchsian::word_residual(&gm, &bad, 1e-5);
    assert!(!v.pass && v.value > 1e-3, "swapped word: {}", v.value);
}

#[test]
#[ignore = "196k vertices: ~10 s in release"]
fn eight_196k_layout_and_group_are_exact() {
    run("eight.off x4 (196k)", &eight(4));
}

#[test]
#[ignore = "786k vertices: ~1 min in release"]
fn eight_786k_layout_and_group_are_exact() {
    run("eight.off x5 (786k)", &eight(5));
}

#[test]
#[ignore = "genus 3 at >= 100k vertices: ~25 s in release (flow, then 9 layouts in the base-point search)"]
fn genus3_100k_layout_and_group_are_exact() {
    let m = conformal::mesh::generate::genus_surface(3, 120).expect("genus 3");
    assert!(m.n_vertices() >= 100_000, "{} vertices", m.n_vertices());
    let u = run("genus_surface(3, 120)", &m);
    // the central root's relation is ill-conditioned here: the base-point search ran
    assert!(u.report.notes.iter().any(|n| n.contains("base points tried")), "{:?}", u.report.notes);
}

fn cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_conformal")).arg("uniformize").args(args).output().expect("run conformal")
}

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("layout_large").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("out dir");
    d
}

fn read_json(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).expect("report")).expect("json")
}

/// The report contract: `all_checks_passed`, `layout_max_length_mismatch`,
/// `layout_consistency`, `relation_residual` and `timings` with every stage.
#[test]
fn cli_report_has_the_contract_fields_and_timings() {
    let d = out_dir("contract");
    let (obj, rep) = (d.join("out.obj"), d.join("r.json"));
    let out = cli(&[EIGHT, "-o", obj.to_str().unwrap(), "--report", rep.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let r = read_json(&rep);
    assert_eq!(r["all_checks_passed"], true);
    assert_eq!(r["lenient"], false);
    for k in ["layout_max_length_mismatch", "layout_max_relative_length_mismatch", "layout_consistency", "relation_residual"] {
        assert!(r[k].as_f64().is_some_and(|x| (0.0..1e-9).contains(&x)), "{k}: {}", r[k]);
    }
    let t = &r["timings"];
    let stages = ["read", "flow", "layout", "deck_group", "cover", "write"];
    let mut sum = 0.0;
    for k in stages {
        let x = t[k].as_f64().unwrap_or_else(|| panic!("timings.{k} missing: {t}"));
        assert!(x >= 0.0, "{k}");
        sum += x;
    }
    let total = t["total"].as_f64().expect("total");
    assert!(total >= sum * (1.0 - 1e-9) && t["flow"].as_f64().unwrap() > 0.0, "{t}");
}

/// Planted defect: a flow stopped at curvature 1e-3 (`--tolerance 1e-3`) passes the flow's
/// own checks, but its metric is not flat enough for an isometric layout: the CLI names the
/// failed layout and deck-group checks on stderr, writes every output and exits 3; with
/// `--lenient` it exits 0 and the report says so.
#[test]
fn cli_exits_3_on_an_inconsistent_layout() {
    let d = out_dir("planted");
    let (obj, rep) = (d.join("out.obj"), d.join("r.json"));
    let out = cli(&[EIGHT, "-o", obj.to_str().unwrap(), "--report", rep.to_str().unwrap(), "--tolerance", "1e-3"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.lines().any(|l| l.starts_with("check layout_edge_length_mismatch: value ")), "{err}");
    assert!(err.lines().any(|l| l.starts_with("check layout_consistency: value ")), "{err}");
    assert!(!err.contains("check curvature_error"), "the flow's own checks pass: {err}");
    let r = read_json(&rep);
    assert_eq!(r["all_checks_passed"], false);
    assert!(r["layout_max_relative_length_mismatch"].as_f64().unwrap() > 1e-6);
    assert!(obj.exists() && d.join("out.lengths.tsv").exists(), "outputs are written for inspection");
    // lenient: same report verdict, exit 0
    let out = cli(&[EIGHT, "-o", obj.to_str().unwrap(), "--report", rep.to_str().unwrap(), "--tolerance", "1e-3", "--lenient"]);
    assert_eq!(out.status.code(), Some(0));
    let r = read_json(&rep);
    assert_eq!(r["all_checks_passed"], false);
    assert_eq!(r["lenient"], true);
}

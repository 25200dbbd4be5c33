//! scratch
use conformal::hyperbolic::cosine_law::Geometry;
use conformal::metric::EdgeLengths;
use conformal::ricci::fuchsian::{deck_group, FuchsianParams};
use conformal::ricci::layout::{layout, LayoutParams};
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::HalfEdgeMesh;
use std::time::Instant;

const EIGHT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off");

fn run(rounds: usize) {
    let mut m = conformal::mesh::io::read(std::path::Path::new(EIGHT)).expect("eight.off");
    for _ in 0..rounds {
        m = conformal::mesh::generate::midpoint_subdivide(&m).unwrap();
    }
    let he = HalfEdgeMesh::new(&m).unwrap();
    let l0 = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let t = Instant::now();
    let u = uniformize(&he, &l0, &UniformizeParams::default()).expect("flow");
    eprintln!("V={} flow {:.2}s", he.n_vertices(), t.elapsed().as_secs_f64());
    let ks: f64 = u.ricci.curvature.iter().sum();
    let ka: f64 = u.ricci.curvature.iter().map(|x| x.abs()).sum();
    let km = u.ricci.curvature.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    eprintln!("sum K {ks:e} sum|K| {ka:e} max {km:e} residuals {:?}", u.ricci.report.residuals);
    let l = u.ricci.lengths.as_slice().to_vec();
    let t = Instant::now();
    let (lay, rep) = layout(&he, &l, Geometry::Hyperbolic, &LayoutParams { root: Some(conformal::topology::tree_cotree::central_root(&he)), policy: conformal::report::CheckPolicy::Lenient, ..Default::default() }).expect("layout");
    eprintln!("layout {:.2}s mismatch {:e} rel {:e}", t.elapsed().as_secs_f64(), lay.max_length_mismatch, lay.max_relative_length_mismatch);
    for c in &rep.checks { eprintln!("  {} {:e} {}", c.name, c.value, c.detail); }
    for c in &rep.measurements { eprintln!("  {} {:e}", c.name, c.value); }
    let t = Instant::now();
    let (grp, grep) = deck_group(&lay, &FuchsianParams::default()).expect("deck");
    eprintln!("deck {:.2}s consistency {:e} relation {:e}", t.elapsed().as_secs_f64(), grp.layout_consistency, grp.relation_residual);
    for c in &grep.checks { eprintln!("  {} {:e} {}", c.name, c.value, c.detail); }
    if let Some((p, rot)) = lay.placed_frame {
        use conformal::hyperbolic::{Mobius, C64};
        let p = C64::new(p[0], p[1]);
        let s = C64::new(rot[0], rot[1]).sqrt();
        let t = Mobius::new(s, -(s * p), -(s.conj() * p.conj()), s.conj()).unwrap();
        let gm: Vec<[[f64; 2]; 4]> = grp.generators.iter().map(|x| conformal::ricci::fuchsian::to_pairs(&t.inverse().compose(&x.map).compose(&t))).collect();
        let c = verify::fuchsian::word_residual(&gm, &grp.relation_word, 1e-9);
        eprintln!("relation in placement frame {:e} {}", c.value, c.detail);
        let g0: Vec<[[f64; 2]; 4]> = grp.generators.iter().map(|x| conformal::ricci::fuchsian::to_pairs(&x.map)).collect();
        let c = verify::fuchsian::word_residual(&g0, &grp.relation_word, 1e-9);
        eprintln!("relation in root frame {:e} {} cond {:e}", c.value, c.detail, grp.relation_condition);
    }
    for n in &grep.notes { eprintln!("  note {n}"); }
}

#[test]
#[ignore]
fn scratch0() { run(0); }
#[test]
#[ignore]
fn scratch2() { run(2); }
#[test]
#[ignore]
fn scratch3() { run(3); }
#[test]
#[ignore]
fn scratch4() { run(4); }

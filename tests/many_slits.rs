//! Fundamental domains of genus-0 surfaces with many boundary loops (issue 12: conte69 cut along
//! 20 landmark curves was refused in the cut source's deck group, a side pairing with entries
//! 4e9 having no f64 SU(1,1) rounding). The cause, measured there: the cut graph joined every
//! slit to the others by tree paths through the root, so the root sat at a corner of the domain
//! and its far copies lay beyond whole subtrees of slits (root frame reaching hyperbolic
//! distance 23.2, pairings ~e^R/4). Now a genus-0 surface with several boundary loops is cut
//! along the *comb* (`topology::tree_cotree::boundary_comb`: every loop joined to the longest
//! by its shortest interior path) around a root central in that domain
//! (`central_root_in`), and boundary classes are normalised to SU(1,1) in 256-bit
//! (`ricci::fuchsian::hp_su11`) and checked in double-double.
//!
//! The synthetic case: the unit disk (`generate::disk(24)`, 1801 vertices) with 20 slits of 3
//! edges on five rings, which reproduces the failure with the old cut.
mod support_register;
use conformal::hyperbolic::cosine_law::Geometry;
use conformal::hyperbolic::C64;
use conformal::report::CheckPolicy;
use conformal::ricci::fuchsian::{deck_group, FuchsianError, FuchsianParams};
use conformal::ricci::layout::{disk_distance, layout, DomainCut, Layout, LayoutParams};
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::{HalfEdgeMesh, VertexId};

/// The disk with 20 slits (rings 5, 9, 13, 17, 21 carry 2, 3, 4, 5, 6 slits of 4 vertices),
/// cut open along them, with its hyperbolic metric (geodesic boundary).
fn slit_disk() -> (HalfEdgeMesh, Vec<f64>) {
    let (cut, l) = support_register::slit_disk_cut();
    let up = UniformizeParams { with_layout: false, ..Default::default() };
    let u = uniformize(&cut.mesh, &l, &up).unwrap();
    assert_eq!(cut.mesh.boundary_loops().len(), 21);
    (cut.mesh.clone(), u.ricci.lengths.as_slice().to_vec())
}

fn farthest_from_root(lay: &Layout) -> f64 {
    lay.coords.iter().map(|p| disk_distance(C64::new(p[0], p[1]), C64::new(0.0, 0.0))).fold(0.0f64, f64::max)
}

fn largest_pairing_entry(g: &conformal::ricci::fuchsian::DeckGroup) -> f64 {
    g.pairings_hp.iter().flat_map(|h| h.iter().map(|z| z.real().to_f64().abs().max(z.imag().to_f64().abs()))).fold(0.0f64, f64::max)
}

/// The failure mode and its fix on the same metric: cut by tree paths through the (hop-)central
/// root, the root frame reaches 27.8 and a side pairing has entries 7.4e8 (refused, as conte69
/// was); cut along the comb around `central_root_in`, the root frame reaches 8.2, the pairings
/// stay below 1e3 and every check of the deck group passes, the boundary holonomy lengths
/// included (gated on double-double classes).
#[test]
fn many_slits_overflow_f64_through_the_root_and_not_along_the_comb() {
    let (mesh, hl) = slit_disk();
    let lenient = FuchsianParams { policy: CheckPolicy::Lenient, ..Default::default() };
    // planted (the construction before): tree paths through the hop-central root
    let old_root = conformal::topology::tree_cotree::central_root(&mesh);
    let lp = LayoutParams { root: Some(old_root), cut: DomainCut::TreePaths, policy: CheckPolicy::Lenient, ..Default::default() };
    let (lay, _) = layout(&mesh, &hl, Geometry::Hyperbolic, &lp).unwrap();
    let far_old = farthest_from_root(&lay);
    assert!(lay.generators.boundary_cuts.is_empty());
    match deck_group(&lay, &lenient) {
        Err(FuchsianError::DegeneratePairing { detail, .. }) => {
            let e: f64 = detail.split("largest entry ").nth(1).and_then(|s| s.split(')').next()).and_then(|s| s.parse().ok()).unwrap();
            assert!(e > 1e8, "{detail}");
            eprintln!("tree paths: root frame reaches {far_old:.2}, refused: {detail}");
        }
        other => panic!("the tree-path cut was expected to overflow f64: {:?}", other.map(|(g, _)| largest_pairing_entry(&g))),
    }
    assert!(far_old > 20.0, "{far_old}");
    // the fix, through uniformize (gated): the comb and the central root
    let up = UniformizeParams { with_layout: true, policy: CheckPolicy::Gate, ..Default::default() };
    let l = conformal::metric::EdgeLengths::new(&mesh, hl.clone()).unwrap();
    let u = uniformize(&mesh, &l, &up).unwrap();
    assert!(u.report.all_passed());
    let (lay, g) = (u.layout.as_ref().unwrap(), u.group.as_ref().unwrap());
    assert_eq!(lay.generators.boundary_cuts.len(), 20);
    let (far, big) = (farthest_from_root(lay), largest_pairing_entry(g));
    eprintln!("comb: root {} frame reaches {far:.2}, largest pairing entry {big:.3e}", lay.generators.root);
    assert!(far < 12.0, "{far}");
    assert!(big < 1e4, "{big}");
    // every boundary class keeps its length (the outer one, 25.5, has entries ~5e6)
    for (x, &len) in g.boundary_generators.iter().zip(&g.boundary_lengths) {
        assert!((x.translation_length - len).abs() <= 1e-8 * len, "{} vs {len}", x.translation_length);
    }
}

/// The comb cuts the surface into a disk (the domain's topology check passes) with one path per
/// non-base loop, each from a vertex of its loop to the base loop through interior vertices;
/// planted: dropping one path leaves an annulus, refused as not a disk (χ 0, 2 boundary loops).
#[test]
fn the_comb_is_a_disk_and_a_missing_path_is_caught() {
    let (mesh, hl) = slit_disk();
    let root = conformal::topology::tree_cotree::central_root_in(&mesh, &hl);
    let gens = conformal::topology::tree_cotree::generators(&mesh, &hl, Some(root)).unwrap();
    let loops = mesh.boundary_loops();
    let base = gens.comb_base.unwrap();
    let base_len: f64 = loops[base].iter().map(|&h| hl[mesh.edge(h).idx()]).sum();
    for (i, bl) in loops.iter().enumerate() {
        let len: f64 = bl.iter().map(|&h| hl[mesh.edge(h).idx()]).sum();
        assert!(len <= base_len, "loop {i} is longer than the base");
    }
    assert_eq!(gens.boundary_cuts.len(), loops.len() - 1);
    let on_base: Vec<VertexId> = loops[base].iter().map(|&h| mesh.tail(h)).collect();
    for p in &gens.boundary_cuts {
        let (first, last) = (mesh.tail(p[0]), mesh.head(*p.last().unwrap()));
        assert!(mesh.is_boundary_vertex(first) && !on_base.contains(&first));
        assert!(on_base.contains(&last));
        for w in p.windows(2) {
            assert_eq!(mesh.head(w[0]), mesh.tail(w[1]));
            assert!(!mesh.is_boundary_vertex(mesh.head(w[0])), "a comb path passes through a boundary vertex");
        }
    }
    // the root is off the comb: one copy, inside the domain
    assert!(!mesh.is_boundary_vertex(root));
    assert!(gens.boundary_cuts.iter().flatten().all(|&h| mesh.tail(h) != root && mesh.head(h) != root));
    let dom = conformal::topology::cut::fundamental_domain_from(&mesh, &gens).unwrap();
    assert!(dom.report.all_passed(), "{:?}", dom.report.failed_checks());
    // planted: one path fewer
    let mut broken = gens.clone();
    broken.boundary_cuts.pop();
    match conformal::topology::cut::fundamental_domain_from(&mesh, &broken) {
        Err(conformal::topology::TopologyError::NotADisk { chi, boundaries, .. }) => assert_eq!((chi, boundaries), (0, 2)),
        Ok(dom) => assert!(!dom.report.all_passed(), "a comb without one path still passed the disk check"),
        Err(e) => panic!("unexpected error {e}"),
    }
    // the refined root is no less central than the combinatorial one (domain path metric)
    let (_, e0) = conformal::topology::tree_cotree::central_root_in_with(&mesh, &hl, 0);
    let (_, e) = conformal::topology::tree_cotree::central_root_in_with(&mesh, &hl, conformal::topology::tree_cotree::CENTRE_SWEEPS);
    assert!(e <= e0, "{e} > {e0}");
}

/// A boundary class of length 25.5 with its axis at distance ~5.3 from the origin (entries
/// > 1e6): normalised to SU(1,1) in 256-bit and checked in double-double it keeps its length to
/// 1e-12; planted: the f64 projection of its rounding (the path before) fails the 1e-8 check.
#[test]
fn a_long_boundary_class_keeps_its_length_only_when_normalised_in_256_bit() {
    use conformal::ricci::fuchsian::{hp_frame, hp_mul, hp_round, hp_round_dd, hp_su11, su11_projection, to_pairs, HP_BITS};
    let len = 25.511393781594062f64;
    let half = rug::Float::with_val(HP_BITS, len) / 2u32;
    let (ch, sh) = (rug::Float::with_val(HP_BITS, half.cosh_ref()), rug::Float::with_val(HP_BITS, half.sinh_ref()));
    let c = |x: &rug::Float| rug::Complex::with_val(HP_BITS, (x, 0));
    let t = [c(&ch), c(&sh), c(&sh), c(&ch)];
    let (f, fi) = hp_frame(C64::new(0.985, 0.1), C64::new(1.0, 0.0)).unwrap();
    let m = hp_mul(&hp_mul(&fi, &t), &f);
    let big = m.iter().map(|z| z.real().to_f64().abs().max(z.imag().to_f64().abs())).fold(0.0f64, f64::max);
    assert!(big > 1e6, "{big}");
    let (h, m64) = hp_su11(&m).unwrap();
    let dd = hp_round_dd(&h).unwrap();
    let ok = verify::pants::boundary_holonomy_lengths_dd(&[dd], &[len], 1e-8);
    assert!(ok.pass && ok.value < 1e-12, "{ok:?}");
    // and the double-double check still sees a wrong length (planted: 1e-6 relative)
    assert!(!verify::pants::boundary_holonomy_lengths_dd(&[dd], &[len * (1.0 + 1e-6)], 1e-8).pass);
    // the f64 rounding of the same class, read as f64, is off by its determinant's rounding
    let f64_read = verify::pants::boundary_holonomy_lengths(&[to_pairs(&m64)], &[len], 1e-8);
    eprintln!("entries {big:.3e}: double-double {:.3e}, f64 rounding {:.3e}", ok.value, f64_read.value);
    // planted: the f64 SU(1,1) projection of the f64 rounding (the path before)
    let old = su11_projection(&hp_round(&m).unwrap()).unwrap();
    let bad = verify::pants::boundary_holonomy_lengths(&[to_pairs(&old)], &[len], 1e-8);
    assert!(!bad.pass, "{bad:?}");
}

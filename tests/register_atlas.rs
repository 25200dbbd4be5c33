//! The target's one-ring chart atlas (`registration::atlas`, issue 12 §4.4.5), the gauge of
//! the landmarked registration's transfer and diffusion: on the cut surface of the generated
//! face.off pair (3 slits), each chart transition moves its chart's centre by exactly the
//! edge's hyperbolic length, transitions of the two half-edges of an edge are inverse (across
//! the cut: two different copies' deck elements), every face's transitions close up, and the
//! atlas agrees with the root-frame cover it replaces. Planted defects show each check firing.
use conformal::hyperbolic::poincare::distance;
use conformal::hyperbolic::{Mobius, C64};
use conformal::registration::atlas::TargetAtlas;
use conformal::registration::correspondence::TargetCover;
use conformal::registration::geodesics::{matrix_distance, Charts};
use conformal::registration::synthetic::{landmarked_pair, PairParams};
use conformal::ricci::uniformize::{Uniformization, UniformizeParams};
use conformal::topology::landmark_cut::{cut_along_landmarks, hyperbolic_metric, trim_boundary_ears, HyperbolicMetricParams, LandmarkCut};
use conformal::{FaceId, HalfedgeId};

fn cut_face() -> (LandmarkCut, Uniformization) {
    let base = conformal::mesh::io::read(std::path::Path::new("../shared/meshes/face.off")).unwrap();
    let pair = landmarked_pair(&base, &PairParams::default()).unwrap();
    let trim = trim_boundary_ears(&pair.source).unwrap();
    let lm = trim.landmarks_to_trimmed(&pair.landmarks_src).unwrap();
    let h0 = conformal::HalfEdgeMesh::new(&trim.mesh).unwrap();
    let cut = cut_along_landmarks(&h0, &lm).unwrap();
    let l0 = conformal::metric::EdgeLengths::from_positions(&h0, trim.mesh.positions()).unwrap();
    let hp = HyperbolicMetricParams { uniformize: UniformizeParams { with_layout: true, ..UniformizeParams::default() }, ..Default::default() };
    let (u, _) = hyperbolic_metric(&cut, &l0, &hp).unwrap();
    (cut, u)
}

/// The atlas's defects: (max |d(0, H′(h)(0)) − ℓ_h|, max ‖H′(h) H′(twin h) − I‖ over interior
/// edges, max ‖H′(h_0) H′(h_1) H′(h_2) − I‖ over faces).
fn atlas_errors(atlas: &TargetAtlas, mesh: &conformal::HalfEdgeMesh, lengths: &[f64]) -> (f64, f64, f64) {
    let (mut len_err, mut twin_err, mut face_err) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..mesh.n_halfedges() {
        let h = HalfedgeId::from_idx(i);
        let m = atlas.halfedge_transition(h);
        let l = lengths[mesh.edge(h).idx()];
        len_err = len_err.max((distance(C64::ZERO, m.apply_c64(C64::ZERO)) - l).abs());
        let t = mesh.twin(h);
        if mesh.face(h).is_some() && mesh.face(t).is_some() {
            twin_err = twin_err.max(matrix_distance(&m.compose(&atlas.halfedge_transition(t)), &Mobius::IDENTITY));
        }
    }
    for f in 0..mesh.n_faces() {
        let m = (0..3).fold(Mobius::IDENTITY, |m, k| m.compose(&atlas.halfedge_transition(mesh.face_halfedge(FaceId(f as u32), k))));
        face_err = face_err.max(matrix_distance(&m, &Mobius::IDENTITY));
    }
    (len_err, twin_err, face_err)
}

#[test]
fn atlas_transitions_are_the_edges_and_close_up_with_planted_defects_caught() {
    let (cut, u) = cut_face();
    let (layout, group) = (u.layout.as_ref().unwrap(), u.group.as_ref().unwrap());
    let charts = Charts::new(layout, group).unwrap();
    let cover = TargetCover::new(&charts).unwrap();
    let mut atlas = TargetAtlas::new(&cover).unwrap();
    let mesh = &cut.mesh;
    let lengths: Vec<f64> = u.ricci.lengths.as_slice().to_vec();
    let (len_err, twin_err, face_err) = atlas_errors(&atlas, mesh, &lengths);
    eprintln!(
        "len_err {len_err:.3e} twin_err {twin_err:.3e} face_err {face_err:.3e}; transition entries ≤ {:.3e}, root-frame deck entries ≤ {:.3e}",
        atlas.transition_entry_max, atlas.deck_entry_max
    );
    // the layout places each face from its edge lengths (its own checks bound the layout's edge
    // mismatch at 1e-9 relative, measured here 2.7e-14 absolute; 9.2e-13 with the tree-path cut),
    // the pairings are fitted to those copies (twin 9.4e-16, faces 9.5e-16 measured): 1e-10 absolute leaves a margin of
    // 100 and catches any transition that is not the edge's isometry
    assert!(len_err <= 1e-10, "{len_err:e}");
    assert!(twin_err <= 1e-10, "{twin_err:e}");
    assert!(face_err <= 1e-10, "{face_err:e}");
    // moderate transitions: the longest edge's cosh(ℓ/2) (det 1), with a factor 2
    let lmax = lengths.iter().copied().fold(0.0, f64::max);
    assert!(atlas.transition_entry_max <= 2.0 * (0.5 * lmax).cosh() + 1.0, "{}", atlas.transition_entry_max);
    // cross-check with the root-frame cover (f64): chart u's image of vertex u′ is the cover's
    // H(h)·rep(u′), i.e. T_u⁻¹(H′(h)(0)) = H(h)(p_u′)
    let mut gap = 0.0f64;
    for i in 0..mesh.n_halfedges() {
        let h = HalfedgeId::from_idx(i);
        let (a, b) = (mesh.tail(h).0, mesh.head(h).0);
        let via_atlas = atlas.from_chart(a, atlas.halfedge_transition(h).apply_c64(C64::ZERO));
        let via_cover = cover.halfedge_holonomy(h).apply_c64(cover.rep_position(b));
        gap = gap.max(distance(via_atlas, via_cover));
    }
    eprintln!("atlas vs root-frame cover: {gap:.3e}");
    // (the cover's f64 root-frame products resolve these copies to about ε·E², E ≈ 4.5 along the comb, 7e2 with the
    // tree-path cut: 1.4e-14 / 1e-10
    // measured; 1e-8 leaves a margin of 100)
    assert!(gap <= 1e-8, "{gap:e}");
    // planted defects: a cut half-edge whose pairing is forgotten (its transition as if not
    // cut), and one transition rotated by 1e-6 rad
    // the transition between the two chart centres with no deck element
    let forgotten = |h: HalfedgeId| {
        let ta = Mobius::disk_automorphism(0.0, cover.rep_position(mesh.tail(h).0)).unwrap();
        let tb = Mobius::disk_automorphism(0.0, cover.rep_position(mesh.head(h).0)).unwrap();
        ta.compose(&tb.inverse())
    };
    // a cut half-edge whose transition carries a deck element (along a cut edge both end
    // copies may lie on one side, where the transition has none and forgetting changes nothing)
    let cut_h = (0..mesh.n_halfedges())
        .map(HalfedgeId::from_idx)
        .find(|&h| {
            charts.pairing(h).is_some()
                && mesh.face(h).is_some()
                && distance(atlas.transition[h.idx()].apply_c64(C64::new(0.5, 0.0)), forgotten(h).apply_c64(C64::new(0.5, 0.0))) > 1e-3
        })
        .unwrap();
    let good = atlas.transition[cut_h.idx()];
    atlas.transition[cut_h.idx()] = forgotten(cut_h);
    let (l1, t1, f1) = atlas_errors(&atlas, mesh, &lengths);
    eprintln!("forgotten pairing: len {l1:.3e} twin {t1:.3e} face {f1:.3e}");
    assert!(t1 > 1e-10 && f1 > 1e-10, "a forgotten pairing must break the twin and face relations");
    atlas.transition[cut_h.idx()] = good.compose(&Mobius::disk_automorphism(1e-6, C64::ZERO).unwrap());
    let (_, t2, f2) = atlas_errors(&atlas, mesh, &lengths);
    eprintln!("rotated transition: twin {t2:.3e} face {f2:.3e}");
    assert!(t2 > 1e-10 && f2 > 1e-10);
    atlas.transition[cut_h.idx()] = good;
    assert_eq!(atlas_errors(&atlas, mesh, &lengths), (len_err, twin_err, face_err));
}

//! The target's one-ring chart atlas (`registration::atlas`, issue 12 §4.4.5), the gauge of
//! the landmarked registration's transfer and diffusion: on the cut surface of the generated
//! face.off pair (3 slits), each chart transition moves its chart's centre by exactly the
//! edge's hyperbolic length, transitions of the two half-edges of an edge are inverse (across
//! the cut: two different copies' deck elements), every face's transitions close up, and the
//! atlas agrees with the root-frame cover it replaces. Planted defects show each check firing.
mod support_register;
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

/// The disk with 20 slits of `tests/many_slits.rs` (1801 vertices, five rings of 2…6 slits),
/// cut open, with its hyperbolic metric, layout and deck group (the comb: root frame reaching
/// 8.2, far from the root's chart).
fn slit_disk() -> Uniformization {
    let (cut, l) = support_register::slit_disk_cut();
    let up = UniformizeParams { with_layout: true, ..Default::default() };
    conformal::ricci::uniformize::uniformize(&cut.mesh, &l, &up).unwrap()
}

fn bits(m: &Mobius) -> [u64; 8] {
    let e = m.entries();
    [e[0].re, e[0].im, e[1].re, e[1].im, e[2].re, e[2].im, e[3].re, e[3].im].map(f64::to_bits)
}

/// Transitions (and the chart-to-root map at each neighbour's centre) that differ from the
/// reference's bits: (count, largest matrix distance).
fn differences(atlas: &TargetAtlas, reference: &TargetAtlas, mesh: &conformal::HalfEdgeMesh) -> (usize, f64) {
    let (mut n, mut worst) = (0usize, 0.0f64);
    for i in 0..mesh.n_halfedges() {
        let h = HalfedgeId::from_idx(i);
        let (a, b) = (atlas.halfedge_transition(h), reference.halfedge_transition(h));
        if bits(&a) != bits(&b) {
            n += 1;
            worst = worst.max(matrix_distance(&a, &b));
        }
        let g = b.apply_c64(C64::ZERO);
        let u = mesh.tail(h).0;
        let (p, q) = (atlas.from_chart(u, g), reference.from_chart_reference(u, g));
        if [p.re.to_bits(), p.im.to_bits()] != [q.re.to_bits(), q.im.to_bits()] {
            n += 1;
            worst = worst.max((p - q).abs());
        }
    }
    (n, worst)
}

/// The double-word transitions between representative copies (`TargetAtlas::new`) are the
/// 256-bit ones (`TargetAtlas::new_reference`) bit for bit, on the cut face.off (3 slits) and
/// the disk with 20 slits (far from the root: frame scales ~1e2); almost every interior
/// half-edge takes the fast path, its certified bounds are the arithmetic's (≤ 32·REL·k²_max),
/// and `from_chart` agrees too. Planted: one fast transition off by one ulp (the cross-check
/// sees it; the atlas's 1e-10 relations do not), rotated by 1e-6 (the atlas's twin and face
/// relations see it), and the fast path in plain f64 (`T_u ∘ T_w⁻¹` composed in f64: the
/// cross-check sees it beyond the certified bound).
#[test]
fn fast_transitions_are_the_256_bit_ones_bit_for_bit_with_planted_defects_caught() {
    let (cut, face_u) = cut_face();
    let slits = slit_disk();
    for (name, u, lengths) in [("face.off 3 slits", &face_u, face_u.ricci.lengths.as_slice().to_vec()), ("disk 20 slits", &slits, slits.ricci.lengths.as_slice().to_vec())] {
        let (layout, group) = (u.layout.as_ref().unwrap(), u.group.as_ref().unwrap());
        let mesh = &layout.mesh;
        let charts = Charts::new(layout, group).unwrap();
        let cover = TargetCover::new(&charts).unwrap();
        let mut atlas = TargetAtlas::new(&cover).unwrap();
        let reference = TargetAtlas::new_reference(&cover).unwrap();
        let s = atlas.stats;
        eprintln!("{name}: {s:?}; reference {:?}", reference.stats);
        assert_eq!(reference.stats.fast + reference.stats.fast_refused, 0);
        assert_eq!(s.fast + s.fast_refused + s.hp, 3 * mesh.n_faces());
        assert!(s.fast >= 3 * mesh.n_faces() / 2, "{s:?}");
        assert!(s.fast_refused * 100 <= s.fast, "{s:?}");
        // derived bound (module dd): ≤ 16·REL·(k_u² + k_w²)
        assert!(s.fast_bound_max > 0.0 && s.fast_bound_max <= 32.0 * conformal::registration::atlas::DOUBLE_WORD_REL * s.frame_scale_max.powi(2), "{s:?}");
        assert!(s.hp_frames < mesh.n_vertices(), "{s:?}");
        assert_eq!((atlas.deck_entry_max, atlas.transition_entry_max), (reference.deck_entry_max, reference.transition_entry_max));
        assert_eq!(differences(&atlas, &reference, mesh), (0, 0.0), "{name}");
        let errs = atlas_errors(&atlas, mesh, &lengths);
        assert!(errs.0 <= 1e-10 && errs.1 <= 1e-10 && errs.2 <= 1e-10, "{errs:?}");
        // a fast half-edge: both ends representative copies, interior
        let sl = &layout.sliced;
        let rep = |s: u32| cover.rep[sl.to_original[s as usize].idx()] == s;
        let fh = (0..mesh.n_faces())
            .flat_map(|f| (0..3).map(move |k| (f, k)))
            .find(|&(f, k)| {
                let tri = sl.triangles[f];
                let h = mesh.face_halfedge(FaceId(f as u32), k);
                rep(tri[k]) && rep(tri[(k + 1) % 3]) && mesh.face(mesh.twin(h)).is_some()
            })
            .map(|(f, k)| mesh.face_halfedge(FaceId(f as u32), k))
            .unwrap();
        let good = atlas.transition[fh.idx()];
        // planted: one ulp on one entry
        let e = good.entries();
        let up = |x: f64| f64::from_bits(x.to_bits() + 1);
        atlas.transition[fh.idx()] = Mobius::new(C64::new(up(e[0].re), e[0].im), e[1], e[2], e[3]).unwrap();
        let (n1, d1) = differences(&atlas, &reference, mesh);
        let e1 = atlas_errors(&atlas, mesh, &lengths);
        eprintln!("{name}: one ulp: {n1} differences (≤ {d1:.1e}); relations {e1:?}");
        assert!(n1 >= 1 && d1 > 0.0);
        assert!(e1.1 <= 1e-10 && e1.2 <= 1e-10, "one ulp was expected below the atlas's own relations: {e1:?}");
        // planted: rotated by 1e-6
        atlas.transition[fh.idx()] = good.compose(&Mobius::disk_automorphism(1e-6, C64::ZERO).unwrap());
        let e2 = atlas_errors(&atlas, mesh, &lengths);
        assert!(e2.1 > 1e-10 && e2.2 > 1e-10, "{e2:?}");
        atlas.transition[fh.idx()] = good;
        // planted: the fast path in plain f64
        let t = |v: u32| Mobius::disk_automorphism(0.0, cover.rep_position(v)).unwrap();
        let mut plain = 0usize;
        for f in 0..mesh.n_faces() {
            let tri = sl.triangles[f];
            for k in 0..3 {
                if rep(tri[k]) && rep(tri[(k + 1) % 3]) {
                    let h = mesh.face_halfedge(FaceId(f as u32), k);
                    let m = t(mesh.tail(h).0).compose(&t(mesh.head(h).0).inverse());
                    atlas.transition[h.idx()] = conformal::ricci::fuchsian::su11_projection(&m).unwrap_or(m);
                    plain += 1;
                }
            }
        }
        let (n3, d3) = differences(&atlas, &reference, mesh);
        eprintln!("{name}: plain f64 on {plain} half-edges: {n3} differ, by up to {d3:.2e} (certified bound {:.2e})", s.fast_bound_max);
        assert!(n3 * 20 >= plain, "{n3} of {plain}");
        assert!(d3 > s.fast_bound_max * 100.0, "{d3:e}");
    }
    drop(cut);
}

/// `TargetAtlas::face_in_corner_chart` (the landmarked diffusion's start: the Euclidean image
/// point is placed in the face's corners in the chart of one corner): for every face and each
/// of its corners, that corner sits at the origin, the three corners are the face's hyperbolic
/// side lengths apart (side `k` from corner `k` to `k + 1`), counter-clockwise, and the face in
/// the chart of corner `j` is the face in the chart of corner 0 moved by the transitions (the
/// same triangle up to an isometry: equal sides). Planted: one transition replaced by its
/// inverse moves a corner off its side length.
#[test]
fn faces_in_corner_charts_have_their_side_lengths() {
    let (cut, u) = cut_face();
    let (layout, group) = (u.layout.as_ref().unwrap(), u.group.as_ref().unwrap());
    let charts = Charts::new(layout, group).unwrap();
    let atlas = TargetAtlas::from_charts(&charts).unwrap();
    let mesh = &cut.mesh;
    let lengths = u.ricci.lengths.as_slice();
    let (mut origin_err, mut side_err) = (0.0f64, 0.0f64);
    let mut clockwise = 0usize;
    for f in 0..mesh.n_faces() {
        let e = mesh.face_edges(FaceId(f as u32));
        for j in 0..3 {
            let z = atlas.face_in_corner_chart(mesh, f, j);
            origin_err = origin_err.max(z[j].abs());
            for k in 0..3 {
                side_err = side_err.max((distance(z[k], z[(k + 1) % 3]) - lengths[e[k].idx()]).abs() / lengths[e[k].idx()].max(1e-3));
            }
            let k = z.map(conformal::hyperbolic::poincare::to_klein);
            let area2 = (k[1].re - k[0].re) * (k[2].im - k[0].im) - (k[1].im - k[0].im) * (k[2].re - k[0].re);
            if !(area2 > 0.0) {
                clockwise += 1;
            }
        }
    }
    eprintln!("faces in corner charts: |corner| {origin_err:.3e}, relative side error {side_err:.3e}, clockwise {clockwise}");
    assert!(origin_err < 1e-12, "corner off the origin by {origin_err:e}");
    assert!(side_err < 1e-9, "side lengths off by {side_err:e} (relative)");
    assert_eq!(clockwise, 0);
    // planted: corner 1's chart reached through the inverse of half-edge 0's transition
    let f = (0..mesh.n_faces()).find(|&f| lengths[mesh.face_edges(FaceId(f as u32))[0].idx()] > 1e-2).unwrap();
    let h0 = atlas.halfedge_transition(mesh.face_halfedge(FaceId(f as u32), 0));
    let wrong = h0.inverse().apply_c64(C64::ZERO);
    let z = atlas.face_in_corner_chart(mesh, f, 0);
    let l = lengths[mesh.face_edges(FaceId(f as u32))[0].idx()];
    assert!((distance(z[0], z[1]) - l).abs() < 1e-9 * l.max(1.0));
    assert!((distance(wrong, z[1]) - 0.0).abs() > 1e-3 * l, "planted: the inverse transition must land elsewhere");
}

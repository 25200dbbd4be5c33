//! Isometric layout, deck / Fuchsian groups, universal cover, geodesic loops.
//!
//! * flat grid torus (lengths of a parallelogram grid, flat by construction): deck
//!   translations = the lattice vectors predicted by the loops' grid steps, τ exact, layout
//!   consistent to 1e-12, tiles disjoint;
//! * genus 2 (eight.off with the hyperbolic metric of `ricci::uniformize`, inversive-distance
//!   Ricci flow to |K| < 1e-11): relation residual, certified hyperbolic generators,
//!   layout consistency, geodesic-loop lengths (Alg. 5, from the metric only) equal to the
//!   translation lengths of the generators (from the layout), homomorphism on a product
//!   loop, tiles disjoint from the domain;
//! * unit icosphere with great-circle lengths: the S² layout is congruent to the input;
//! * typed errors on bad input; pictures.
use conformal::hyperbolic::cosine_law::{triangle_area, Geometry};
use conformal::mesh::generate;
use conformal::metric::EdgeLengths;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::render::cover::cover_pictures;
use conformal::ricci::cover::{domain_center, geodesic_path, path_polyline, universal_cover, CoverParams};
use conformal::ricci::fuchsian::{
    apply2, deck_group, distance_to_identity, loop_deck_transformation, to_c, to_pairs, translation_length, DeckGroup, FuchsianError,
    FuchsianParams, Mobius, MobiusKind, C64,
};
use conformal::ricci::geodesic_loop::{geodesic_loop, GeodesicLoopError, GeodesicLoopParams};
use conformal::report::CheckPolicy;
use conformal::ricci::layout::{layout, Layout, LayoutError, LayoutParams};
use conformal::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId};
use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::OnceLock;

const EIGHT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off");

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("layout");
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

// ---------------------------------------------------------------------------------------
// flat grid torus

const NU: usize = 12;
const NV: usize = 9;

fn grid_vectors() -> (C64, C64) {
    // a generic parallelogram (u × v > 0 so the grid triangles are counter-clockwise)
    (C64::new(0.37, 0.05), C64::new(0.11, 0.29))
}

/// Grid step vector of a half-edge of the torus grid (vertex (i, j) = i·NV + j).
fn grid_step(he: &HalfEdgeMesh, h: HalfedgeId) -> C64 {
    let (u, v) = grid_vectors();
    let (a, b) = (he.tail(h).idx(), he.head(h).idx());
    let wrap = |d: i64, n: i64| -> i64 {
        let d = d.rem_euclid(n);
        if d > n / 2 {
            d - n
        } else {
            d
        }
    };
    let di = wrap((b / NV) as i64 - (a / NV) as i64, NU as i64);
    let dj = wrap((b % NV) as i64 - (a % NV) as i64, NV as i64);
    u * di as f64 + v * dj as f64
}

fn flat_torus() -> (HalfEdgeMesh, Vec<f64>) {
    let m = generate::torus(2.0, 0.7, NU, NV).expect("torus");
    let he = HalfEdgeMesh::new(&m).expect("connectivity");
    let l = (0..he.n_edges()).map(|e| grid_step(&he, he.edge_halfedge(EdgeId::from_idx(e))).abs()).collect();
    (he, l)
}

fn reduce(mut t: C64) -> C64 {
    for _ in 0..100 {
        t.re -= (t.re + 0.5).floor();
        if t.norm_sqr() < 1.0 {
            t = -t.inv();
        } else {
            break;
        }
    }
    t
}

#[test]
fn flat_torus_deck_translations_and_tau() {
    let (he, l) = flat_torus();
    let (lay, rep) = layout(&he, &l, Geometry::Euclidean, &LayoutParams::default()).expect("layout");
    assert!(rep.all_passed(), "{:#?}", rep.checks);
    assert!(lay.max_length_mismatch < 1e-12, "edge mismatch {}", lay.max_length_mismatch);
    // first face normalised: corner 0 at the origin, edge 0 -> 1 on the positive real axis
    let [v0, v1, _] = lay.sliced.mesh.face_vertices(lay.first_face);
    assert_eq!(lay.coords[v0.idx()], [0.0, 0.0]);
    assert!(lay.coords[v1.idx()][0] > 0.0 && lay.coords[v1.idx()][1] == 0.0);

    let (grp, grep) = deck_group(&lay, &FuchsianParams { consistency_tolerance: 1e-12, ..Default::default() }).expect("deck");
    assert!(grep.all_passed(), "{:#?}", grep.checks);
    assert_eq!(grp.genus, 1);
    assert_eq!(grp.generators.len(), 2);
    assert!(grp.layout_consistency < 1e-12, "consistency {}", grp.layout_consistency);
    assert!(grp.relation_residual < 1e-12, "relation {}", grp.relation_residual);
    assert_eq!(grp.relation_word.len(), 4);

    // rotation from grid frame to layout frame: the first face's edge 0 -> 1
    let w = grid_step(&he, HalfedgeId((3 * lay.first_face.idx()) as u32));
    let rot = C64::real(w.abs()) / w;
    let (u, v) = grid_vectors();
    let (om1, om2) = (u * NU as f64, v * NV as f64);
    let mut coeff = Vec::new();
    for (k, g) in grp.generators.iter().enumerate() {
        let s: C64 = lay.generators.genus_loops[k].iter().fold(C64::ZERO, |acc, &h| acc + grid_step(&he, h));
        let t = C64::new(g.translation[0], g.translation[1]);
        assert!((t - rot * s).abs() < 1e-12, "generator {k}: translation {t} vs grid {}", rot * s);
        assert!(g.rotation.abs() < 1e-13);
        // s = a·ω1 + b·ω2 with integer a, b
        let det = om1.re * om2.im - om1.im * om2.re;
        let a = (s.re * om2.im - s.im * om2.re) / det;
        let b = (om1.re * s.im - om1.im * s.re) / det;
        assert!((a - a.round()).abs() < 1e-9 && (b - b.round()).abs() < 1e-9, "not a lattice vector: {a} {b}");
        coeff.push((a.round() as i64, b.round() as i64));
        // E² geodesic loop (one-ring charts) gives the same translation length
        let (gl, glr) = geodesic_loop(&he, &l, &lay.generators.genus_loops[k], Geometry::Euclidean, &Default::default())
            .expect("geodesic loop");
        assert!(glr.all_passed(), "{:#?}", glr.checks);
        assert!((gl.length - g.translation_length).abs() < 1e-12, "{} vs {}", gl.length, g.translation_length);
        assert!(gl.rotation.abs() < 1e-12);
        // the straight closed geodesic through v_0 stays in the one-ring strip of a grid loop
        let planar: f64 = gl.path.iter().map(|s| s.end - s.start).sum();
        assert!(gl.coverage > 1.0 - 1e-9 && (planar - gl.length).abs() < 1e-9);
    }
    // the two translations form a basis of the lattice
    let d = coeff[0].0 * coeff[1].1 - coeff[0].1 * coeff[1].0;
    assert_eq!(d.abs(), 1, "translations {coeff:?} do not span the lattice");
    // tau of the lattice, reduced
    let mut r = om2 / om1;
    if r.im < 0.0 {
        r = om1 / om2;
    }
    let want = reduce(r);
    let tau = grp.tau.expect("tau");
    assert!((C64::new(tau[0], tau[1]) - want).abs() < 1e-12, "tau {tau:?} vs {want}");
    assert!(tau[0].abs() <= 0.5 && tau[0] * tau[0] + tau[1] * tau[1] >= 1.0 && tau[1] > 0.0);

    // universal cover: 25 translates, pairwise disjoint interiors
    let tiles = universal_cover(&lay, &grp, &CoverParams::default());
    assert_eq!(tiles.len(), 25);
    assert_tiles_disjoint(&lay, &tiles.iter().map(|t| t.coords.clone()).collect::<Vec<_>>(), 1);
    let pics = cover_pictures(&lay, &grp, &tiles, 600);
    pics.png.write_png(&out_dir().join("torus_tiling.png")).expect("png");
    std::fs::write(out_dir().join("torus_tiling.svg"), pics.svg.expect("svg")).expect("svg");
}

/// No sampled face centroid of a tile other than tile 0 lies inside a triangle of tile 0
/// (straight-edged triangles; the faces are small).
fn assert_tiles_disjoint(lay: &Layout, tiles: &[Vec<[f64; 2]>], step: usize) {
    let tri = lay.triangles();
    let dom = &tiles[0];
    let inside = |p: [f64; 2], t: &[u32; 3]| -> bool {
        let [a, b, c] = [dom[t[0] as usize], dom[t[1] as usize], dom[t[2] as usize]];
        let s = |x: [f64; 2], y: [f64; 2]| (y[0] - x[0]) * (p[1] - x[1]) - (y[1] - x[1]) * (p[0] - x[0]);
        s(a, b) > 0.0 && s(b, c) > 0.0 && s(c, a) > 0.0
    };
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in dom {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    for (ti, tile) in tiles.iter().enumerate().skip(1) {
        for (f, t) in tri.iter().enumerate().step_by(step) {
            let c = [
                (tile[t[0] as usize][0] + tile[t[1] as usize][0] + tile[t[2] as usize][0]) / 3.0,
                (tile[t[0] as usize][1] + tile[t[1] as usize][1] + tile[t[2] as usize][1]) / 3.0,
            ];
            if c[0] < lo[0] || c[0] > hi[0] || c[1] < lo[1] || c[1] > hi[1] {
                continue;
            }
            assert!(!tri.iter().any(|d| inside(c, d)), "tile {ti} face {f} centroid {c:?} lies inside the domain");
        }
    }
}

// ---------------------------------------------------------------------------------------
// genus 2 with a hyperbolic metric

struct Genus2 {
    he: HalfEdgeMesh,
    l: Vec<f64>,
    lay: Layout,
    grp: DeckGroup,
}

fn genus2() -> &'static Genus2 {
    static G: OnceLock<Genus2> = OnceLock::new();
    G.get_or_init(|| {
        let m = conformal::mesh::io::read(std::path::Path::new(EIGHT)).expect("eight.off");
        let he = HalfEdgeMesh::new(&m).expect("connectivity");
        let l0 = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
        let u = uniformize(&he, &l0, &UniformizeParams::default()).expect("hyperbolic Ricci flow");
        assert_eq!(u.geometry, Geometry::Hyperbolic);
        let l = u.ricci.lengths.as_slice().to_vec();
        let (lay, rep) = layout(&he, &l, Geometry::Hyperbolic, &LayoutParams::default()).expect("layout");
        assert!(rep.all_passed(), "{:#?}", rep.checks);
        let (grp, grep) = deck_group(&lay, &FuchsianParams::default()).expect("deck group");
        assert!(grep.all_passed(), "{:#?}", grep.checks);
        Genus2 { he, l, lay, grp }
    })
}

#[test]
fn genus2_metric_is_hyperbolic() {
    let g = genus2();
    // Gauss–Bonnet: total hyperbolic area 4π(g − 1) = 4π when every vertex is flat
    let area: f64 = (0..g.he.n_faces())
        .map(|f| {
            let e = |k: usize| g.he.edge(HalfedgeId((3 * f + k) as u32)).idx();
            triangle_area(Geometry::Hyperbolic, [g.l[e(1)], g.l[e(2)], g.l[e(0)]]).expect("area")
        })
        .sum();
    assert!((area - 4.0 * PI).abs() < 1e-9, "area {area}");
}

#[test]
fn genus2_layout_and_fuchsian_group() {
    let g = genus2();
    assert_eq!(g.lay.genus(), 2);
    eprintln!(
        "eight.off: edge mismatch {:.2e} (relative {:.2e}), consistency {:.2e}, relation residual {:.2e}",
        g.lay.max_length_mismatch, g.lay.max_relative_length_mismatch, g.grp.layout_consistency, g.grp.relation_residual
    );
    // the README's figures (eight.off, default root), asserted at most 2x above them
    assert!(g.lay.max_relative_length_mismatch < 1.6e-12, "relative edge mismatch {}", g.lay.max_relative_length_mismatch);
    assert!(g.lay.max_length_mismatch < 1.9e-13, "edge mismatch {}", g.lay.max_length_mismatch);
    assert!(g.lay.coords.iter().all(|z| z[0] * z[0] + z[1] * z[1] < 1.0));
    assert_eq!(g.grp.generators.len(), 4);
    assert!(g.grp.relation_residual < 2.9e-11, "relation residual {}", g.grp.relation_residual);
    assert_eq!(g.grp.relation_word.len(), 8);
    assert!(g.grp.layout_consistency < 1.45e-13, "consistency {}", g.grp.layout_consistency);
    for (k, x) in g.grp.generators.iter().enumerate() {
        assert_eq!(x.kind, MobiusKind::Hyperbolic, "generator {k}");
        assert!(x.trace.abs() > 2.0 && x.trace_imag.abs() < 1e-9);
        assert!((x.translation_length - 2.0 * (0.5 * x.trace.abs()).acosh()).abs() < 1e-12);
        // stored exactly in SU(1,1) form: d = conj(a), c = conj(b)
        let m = x.map;
        assert!(m.d() == m.a().conj() && m.c() == m.b().conj());
        // the axis is invariant: fixed points on the unit circle, attracting one attracts
        let ax = x.axis.expect("axis");
        for p in [ax.attracting, ax.repelling] {
            assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0).abs() < 1e-9);
        }
        let mut z = C64::new(0.1, -0.2);
        for _ in 0..60 {
            z = m.apply_c64(z);
        }
        assert!((z - C64::new(ax.attracting[0], ax.attracting[1])).abs() < 1e-6);
    }
    // a relation word that is not the boundary word fails (the check has teeth)
    let gm: Vec<[[f64; 2]; 4]> = g.grp.generators.iter().map(|x| to_pairs(&x.map)).collect();
    let mut w = g.grp.relation_word.clone();
    w.swap(0, 1);
    if w != g.grp.relation_word {
        assert!(verify::fuchsian::word_residual(&gm, &w, 1e-8).value > 1e-3);
    }
}

#[test]
fn genus2_geodesic_loops_match_generators() {
    let g = genus2();
    for (k, x) in g.grp.generators.iter().enumerate() {
        let lp = &g.lay.generators.genus_loops[k];
        let (gl, rep) = geodesic_loop(&g.he, &g.l, lp, Geometry::Hyperbolic, &GeodesicLoopParams::default()).expect("alg 5");
        assert!(rep.all_passed(), "{:#?}", rep.checks);
        assert_eq!(gl.kind, MobiusKind::Hyperbolic);
        assert!(
            (gl.length - x.translation_length).abs() < 1e-8,
            "loop {k}: Alg. 5 length {} vs generator {}",
            gl.length,
            x.translation_length
        );
        assert!((gl.trace.abs() - x.trace.abs()).abs() < 1e-8);
        assert!(gl.length < gl.edge_loop_length);
    }
    // homomorphism: the product loop γ0·γ1 has transformation D0·D1, and Alg. 5 agrees
    let (a, b) = (&g.lay.generators.genus_loops[0], &g.lay.generators.genus_loops[1]);
    let prod: Vec<HalfedgeId> = a.iter().chain(b.iter()).copied().collect();
    let d = loop_deck_transformation(&g.lay, &g.grp, &prod).expect("product loop");
    let want = g.grp.generators[0].map.compose(&g.grp.generators[1].map);
    let (de, we) = (d.entries(), want.entries());
    let diff = |s: f64| (0..4).map(|i| (de[i] - we[i].scale(s)).abs()).fold(0.0, f64::max);
    assert!(diff(1.0).min(diff(-1.0)) < 1e-8, "D(γ0γ1) != D0 D1");
    let (gl, _) = geodesic_loop(&g.he, &g.l, &prod, Geometry::Hyperbolic, &GeodesicLoopParams::default()).expect("alg 5");
    assert!((gl.length - translation_length(&want)).abs() < 1e-8);
    // the inverse loop (reversed, twins) has the same length
    let inv: Vec<HalfedgeId> = a.iter().rev().map(|&h| g.he.twin(h)).collect();
    let (gi, _) = geodesic_loop(&g.he, &g.l, &inv, Geometry::Hyperbolic, &GeodesicLoopParams::default()).expect("alg 5");
    assert!((gi.length - g.grp.generators[0].translation_length).abs() < 1e-8);
}

#[test]
fn genus2_universal_cover_tiles_do_not_overlap_domain() {
    let g = genus2();
    let tiles = universal_cover(&g.lay, &g.grp, &CoverParams::default());
    // identity + family γ1^i γ2^j + words of length <= 2, deduplicated
    assert!(tiles.len() > 60, "{} tiles", tiles.len());
    assert!(tiles[0].word.is_empty());
    for t in &tiles[1..] {
        assert!(distance_to_identity(&t.map) > 1e-3);
    }
    let coords: Vec<Vec<[f64; 2]>> = tiles.iter().map(|t| t.coords.clone()).collect();
    assert_tiles_disjoint(&g.lay, &coords, 7);
    let pics = cover_pictures(&g.lay, &g.grp, &tiles, 800);
    // the domain's colour at the centroid of the first face
    let [a, b, c] = g.lay.sliced.mesh.face_vertices(g.lay.first_face);
    let cen = [
        (g.lay.coords[a.idx()][0] + g.lay.coords[b.idx()][0] + g.lay.coords[c.idx()][0]) / 3.0,
        (g.lay.coords[a.idx()][1] + g.lay.coords[b.idx()][1] + g.lay.coords[c.idx()][1]) / 3.0,
    ];
    // the picture is recentred by the disk automorphism taking domain_center to 0
    let t = Mobius::disk_automorphism(0.0, to_c(domain_center(&g.lay))).expect("centre inside");
    let view = conformal::render::png::View::fit([-1.0, -1.0], [1.0, 1.0], 800, 800, 8.0);
    let px = view.px(apply2(&t, cen));
    let col = pics.png.get(px[0] as usize, px[1] as usize).expect("pixel");
    let dom = conformal::render::tiling::tile_palette(1)[0];
    assert!(col.iter().zip(dom.iter()).all(|(x, y)| (*x as i32 - *y as i32).abs() <= 14), "{col:?}");
    pics.png.write_png(&out_dir().join("genus2_disk.png")).expect("png");
    let svg = pics.svg.expect("svg");
    assert!(svg.contains("<circle") && svg.matches("<polygon").count() == tiles.len());
    std::fs::write(out_dir().join("genus2_disk.svg"), svg).expect("svg");
}

// ---------------------------------------------------------------------------------------
// sphere

#[test]
fn sphere_layout_is_congruent() {
    let m = generate::icosphere(3).expect("icosphere");
    let he = HalfEdgeMesh::new(&m).expect("connectivity");
    let p = m.positions();
    let arc = |a: [f64; 3], b: [f64; 3]| {
        let c = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt().atan2(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
    };
    let l: Vec<f64> = (0..he.n_edges())
        .map(|e| {
            let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
            arc(p[a.idx()], p[b.idx()])
        })
        .collect();
    let (lay, rep) = layout(&he, &l, Geometry::Spherical, &LayoutParams::default()).expect("layout");
    assert!(rep.all_passed(), "{:#?}", rep.checks);
    assert!(lay.max_length_mismatch < 1e-12);
    assert_eq!(lay.sphere.len(), he.n_vertices());
    // congruence: every pairwise great-circle distance to three reference vertices matches
    for &r in &[0usize, 100, 400] {
        for v in 0..he.n_vertices() {
            let ro = lay.sliced.to_original[r].idx();
            let vo = lay.sliced.to_original[v].idx();
            let d1 = arc(lay.sphere[r], lay.sphere[v]);
            let d0 = arc(p[ro], p[vo]);
            assert!((d1 - d0).abs() < 1e-10, "{r} {v}: {d1} vs {d0}");
        }
    }
    // orientation preserved: faces are counter-clockwise seen from outside
    for t in lay.triangles() {
        let [a, b, c] = [lay.sphere[t[0] as usize], lay.sphere[t[1] as usize], lay.sphere[t[2] as usize]];
        let n = [
            (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
            (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]),
        ];
        assert!(n[0] * a[0] + n[1] * a[1] + n[2] * a[2] > 0.0);
    }
    let (grp, _) = deck_group(&lay, &FuchsianParams::default()).expect("trivial group");
    assert!(grp.generators.is_empty());
    let tiles = universal_cover(&lay, &grp, &CoverParams::default());
    let pics = cover_pictures(&lay, &grp, &tiles, 400);
    pics.png.write_png(&out_dir().join("sphere.png")).expect("png");
}

// ---------------------------------------------------------------------------------------
// errors

#[test]
fn bad_inputs_are_typed_errors() {
    let (he, l) = flat_torus();
    assert!(matches!(
        layout(&he, &l[1..], Geometry::Euclidean, &LayoutParams::default()),
        Err(LayoutError::LengthCount { .. })
    ));
    let mut bad = l.clone();
    bad[5] = f64::NAN;
    assert!(matches!(
        layout(&he, &bad, Geometry::Euclidean, &LayoutParams::default()),
        Err(LayoutError::BadLength { edge: 5, .. })
    ));
    let mut bad = l.clone();
    bad[7] = 100.0;
    let f7 = (0..he.n_faces()).find(|&f| he.face_edges(FaceId::from_idx(f)).contains(&EdgeId(7))).expect("face");
    match layout(&he, &bad, Geometry::Euclidean, &LayoutParams::default()) {
        Err(LayoutError::Face { face, .. }) => assert_eq!(face, f7),
        other => panic!("expected a face error, got {other:?}"),
    }
    assert!(matches!(
        layout(&he, &l, Geometry::Euclidean, &LayoutParams { first_face: Some(FaceId(1_000_000)), ..Default::default() }),
        Err(LayoutError::FirstFace { .. })
    ));
    // a flat metric laid out as hyperbolic is not consistent: the layout returns the error
    // carrying the report and the layout; a lenient run returns them
    let lenient = LayoutParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let (lay, rep) = layout(&he, &l, Geometry::Hyperbolic, &lenient).expect("lenient layout runs");
    assert!(!rep.all_passed() && rep.lenient && lay.max_length_mismatch > 1e-3);
    match layout(&he, &l, Geometry::Hyperbolic, &LayoutParams::default()) {
        Err(LayoutError::CheckFailed(f)) => {
            assert_eq!(f.failed()[0].name, "layout_edge_length_mismatch");
            let failed_lay = f.result::<Layout>().expect("the failure carries the layout");
            assert_eq!(failed_lay.coords, lay.coords);
        }
        other => panic!("expected CheckFailed, got {other:?}"),
    }
    // geodesic loop: an open path is refused, spherical geometry is refused
    let h0 = he.edge_halfedge(EdgeId(0));
    assert!(matches!(
        geodesic_loop(&he, &l, &[h0], Geometry::Euclidean, &Default::default()),
        Err(GeodesicLoopError::Loop(_))
    ));
    assert!(matches!(
        geodesic_loop(&he, &l, &[h0, he.twin(h0)], Geometry::Spherical, &Default::default()),
        Err(GeodesicLoopError::Geometry(_))
    ));
    // a contractible loop (there and back) has trivial holonomy
    let (gl, _) = geodesic_loop(&he, &l, &[h0, he.twin(h0)], Geometry::Euclidean, &Default::default()).expect("trivial");
    assert!(gl.length < 1e-12 && gl.rotation.abs() < 1e-12);
}

#[test]
fn curved_torus_metric_fails_consistency() {
    // one edge 1% longer: two vertices get curvature, the cut copies no longer match
    let (he, mut l) = flat_torus();
    l[40] *= 1.01;
    let lenient = LayoutParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let (lay, rep) = layout(&he, &l, Geometry::Euclidean, &lenient).expect("layout");
    assert!(!rep.all_passed() && lay.max_relative_length_mismatch > 1e-4);
    assert!(matches!(layout(&he, &l, Geometry::Euclidean, &LayoutParams::default()), Err(LayoutError::CheckFailed(_))));
    let fl = FuchsianParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let (grp, grep) = deck_group(&lay, &fl).expect("deck");
    assert!(!grep.all_passed() && grp.layout_consistency > 1e-6);
    // the gated deck group returns the error naming the consistency check
    match deck_group(&lay, &FuchsianParams::default()) {
        Err(FuchsianError::CheckFailed(f)) => {
            assert!(f.failed().iter().any(|c| c.name == "layout_consistency"), "{f}");
            assert!(f.result::<DeckGroup>().is_some());
        }
        other => panic!("expected CheckFailed, got {other:?}"),
    }
}

#[test]
fn planar_annulus_and_disk_are_congruent() {
    for m in [generate::annulus(0.4, 1.0, 4, 24).expect("annulus"), generate::disk(5).expect("disk")] {
        let he = HalfEdgeMesh::new(&m).expect("connectivity");
        let p = m.positions();
        let d = |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let l: Vec<f64> = (0..he.n_edges())
            .map(|e| {
                let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
                d(p[a.idx()], p[b.idx()])
            })
            .collect();
        let (lay, rep) = layout(&he, &l, Geometry::Euclidean, &LayoutParams::default()).expect("layout");
        assert!(rep.all_passed(), "{:#?}", rep.checks);
        // the layout is a rigid motion of the input: all distances to two vertices agree
        let sl = &lay.sliced;
        for r in [0usize, sl.to_original.len() / 2] {
            for v in 0..sl.to_original.len() {
                let (ro, vo) = (sl.to_original[r].idx(), sl.to_original[v].idx());
                let dl = ((lay.coords[r][0] - lay.coords[v][0]).powi(2) + (lay.coords[r][1] - lay.coords[v][1]).powi(2)).sqrt();
                assert!((dl - d(p[ro], p[vo])).abs() < 1e-12);
            }
        }
        let (grp, grep) = deck_group(&lay, &FuchsianParams::default()).expect("deck");
        assert!(grep.all_passed(), "{:#?}", grep.checks);
        assert!(grp.generators.is_empty());
        // the annulus is cut along one path whose two sides coincide in the plane
        for pr in &grp.pairings {
            assert!(distance_to_identity(&pr.map) < 1e-12);
        }
        assert_eq!(grp.pairings.is_empty(), he.boundary_loops().len() == 1);
    }
}
/// Hyperboloid point `Σ μ_i V_i` (normalised) of barycentrics `mu` in face `f` laid out from
/// its own edge lengths: corner 0 at (1, 0, 0), corner 1 on the x axis.
fn hyperboloid_point(he: &HalfEdgeMesh, l: &[f64], f: FaceId, mu: [f64; 3]) -> [f64; 3] {
    let e = |k: usize| he.edge(HalfedgeId((3 * f.idx() + k) as u32)).idx();
    let lf = [l[e(1)], l[e(2)], l[e(0)]];
    let th = conformal::hyperbolic::cosine_law::angles_from_lengths(Geometry::Hyperbolic, lf).expect("angles");
    let v = [
        [1.0, 0.0, 0.0],
        [lf[2].cosh(), lf[2].sinh(), 0.0],
        [lf[1].cosh(), lf[1].sinh() * th[0].cos(), lf[1].sinh() * th[0].sin()],
    ];
    let mut x = [0.0; 3];
    for i in 0..3 {
        for c in 0..3 {
            x[c] += mu[i] * v[i][c];
        }
    }
    let n = (x[0] * x[0] - x[1] * x[1] - x[2] * x[2]).sqrt();
    [x[0] / n, x[1] / n, x[2] / n]
}

fn hyperboloid_distance(x: [f64; 3], y: [f64; 3]) -> f64 {
    let d = [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
    let q = (-d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).max(0.0);
    2.0 * (0.5 * q.sqrt()).asinh()
}

/// Surface point as {original vertex: weight} for weights above 1e-9.
fn surface_point(he: &HalfEdgeMesh, f: FaceId, mu: [f64; 3]) -> Vec<(usize, f64)> {
    let vs = he.face_vertices(f);
    let mut p: Vec<(usize, f64)> = (0..3).filter(|&i| mu[i].abs() > 1e-9).map(|i| (vs[i].idx(), mu[i])).collect();
    p.sort_by_key(|x| x.0);
    p
}

#[test]
fn genus2_closed_geodesics_on_the_surface() {
    let g = genus2();
    let tiles = universal_cover(&g.lay, &g.grp, &CoverParams::default());
    for (k, x) in g.grp.generators.iter().enumerate() {
        let (path, cov) = geodesic_path(&g.lay, &tiles, x).expect("axis");
        assert!(cov > 1.0 - 1e-9, "generator {k}: the tiles cover {cov} of the geodesic");
        // lengths recomputed face by face from the metric add up to the translation length
        let mut total = 0.0;
        for s in &path {
            assert!(s.from.iter().chain(s.to.iter()).all(|&w| w > -1e-9 && w < 1.0 + 1e-9));
            let (a, b) = (hyperboloid_point(&g.he, &g.l, s.face, s.from), hyperboloid_point(&g.he, &g.l, s.face, s.to));
            let d = hyperboloid_distance(a, b);
            assert!((d - (s.end - s.start)).abs() < 1e-9, "piece length {d} vs {}", s.end - s.start);
            total += d;
        }
        assert!((total - x.translation_length).abs() < 1e-8, "generator {k}: {total} vs {}", x.translation_length);
        // consecutive pieces meet at the same surface point (on a shared edge), and it closes
        for (i, w) in path.iter().enumerate() {
            let nx = &path[(i + 1) % path.len()];
            let (p, q) = (surface_point(&g.he, w.face, w.to), surface_point(&g.he, nx.face, nx.from));
            assert_eq!(p.len(), q.len(), "piece {i}: {p:?} vs {q:?}");
            for (a, b) in p.iter().zip(&q) {
                assert!(a.0 == b.0 && (a.1 - b.1).abs() < 1e-8, "piece {i}: {p:?} vs {q:?}");
            }
        }
    }
    // picture: the four closed geodesics on the surface
    let m = conformal::mesh::io::read(std::path::Path::new(EIGHT)).expect("eight.off");
    let (yaw, pitch) = (0.3, -0.9);
    let curves: Vec<Vec<([f64; 3], bool)>> = g
        .grp
        .generators
        .iter()
        .map(|x| path_polyline(&g.he, m.positions(), &geodesic_path(&g.lay, &tiles, x).expect("path").0, yaw, pitch))
        .collect();
    let colors = vec![[210, 210, 215]; g.he.n_faces()];
    let cv = conformal::render::tiling::surface_with_curves_png(
        g.he.triangles(),
        m.positions(),
        &colors,
        &curves,
        [200, 0, 30],
        yaw,
        pitch,
        700,
    );
    cv.write_png(&out_dir().join("genus2_geodesics.png")).expect("png");
    // Alg. 5 traces the same geodesic only where it stays inside the one-rings of the loop
    let (gl, _) = geodesic_loop(&g.he, &g.l, &g.lay.generators.genus_loops[0], Geometry::Hyperbolic, &Default::default())
        .expect("alg 5");
    assert!((0.0..=1.0).contains(&gl.coverage));
}

/// Planted defect for Alg. 5: a loop vertex made curved (one incident edge 1% longer) fails
/// `loop_vertex_curvature`; the default policy returns the error with the report and the
/// loop, a lenient run returns them with `all_passed() == false`.
#[test]
fn geodesic_loop_gates_on_a_curved_loop_vertex() {
    let (he, mut l) = flat_torus();
    let (lay, _) = layout(&he, &l, Geometry::Euclidean, &LayoutParams::default()).expect("layout");
    let lp = lay.generators.genus_loops[0].clone();
    let (gl, rep) = geodesic_loop(&he, &l, &lp, Geometry::Euclidean, &GeodesicLoopParams::default()).expect("flat loop");
    assert!(rep.all_passed() && gl.rotation.abs() < 1e-12);
    // lengthen an edge at the loop's second vertex that is not on the loop
    let v = he.head(lp[0]);
    let e = he.outgoing(v).map(|h| he.edge(h)).find(|e| lp.iter().all(|&h| he.edge(h) != *e)).expect("off-loop edge");
    l[e.idx()] *= 1.01;
    let lenient = GeodesicLoopParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let (_, rep) = geodesic_loop(&he, &l, &lp, Geometry::Euclidean, &lenient).expect("lenient");
    assert!(!rep.all_passed() && rep.lenient);
    match geodesic_loop(&he, &l, &lp, Geometry::Euclidean, &GeodesicLoopParams::default()) {
        Err(GeodesicLoopError::CheckFailed(f)) => {
            assert_eq!(f.failed()[0].name, "loop_vertex_curvature");
            assert!(f.result::<conformal::ricci::geodesic_loop::GeodesicLoop>().is_some());
        }
        other => panic!("expected CheckFailed, got {:?}", other.map(|_| ())),
    }
}

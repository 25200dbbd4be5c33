//! Disk harmonic maps (Eq. 4.8), harmonic functions with Dirichlet data, the weights
//! (cotangent, Tutte, mean-value, intrinsic Delaunay) and quadrilateral → rectangle maps.
use conformal::maps::harmonic::*;
use conformal::maps::quadrilateral::{quadrilateral_map, quarter_corners, QuadOptions};
use conformal::maps::weights::{intrinsic_delaunay, laplacian, WeightKind};
use conformal::maps::MapError;
use conformal::mesh::{generate, io, validate::validated};
use conformal::metric::EdgeLengths;
use conformal::{HalfEdgeMesh, Mesh, VertexId};
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;
use std::path::Path;

fn meshes_dir() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes").to_string()
}

fn prepare(m: Mesh) -> (Mesh, HalfEdgeMesh, EdgeLengths) {
    let (m, he) = validated(m).expect("valid mesh");
    let l = EdgeLengths::from_positions(&he, m.positions()).expect("metric");
    (m, he, l)
}

fn load(name: &str) -> (Mesh, HalfEdgeMesh, EdgeLengths) {
    prepare(io::read(Path::new(&format!("{}/{name}", meshes_dir()))).expect("readable"))
}

/// The disk-topology meshes of the corpus, read from MANIFEST.tsv (genus 0, one boundary
/// loop, one component, no defects).
fn disk_meshes() -> Vec<String> {
    let text = std::fs::read_to_string(format!("{}/MANIFEST.tsv", meshes_dir())).expect("manifest");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split('\t').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
    let (file, comps, loops, genus) = (col("file"), col("components"), col("boundary_loops"), col("genus"));
    let defects = [col("unreferenced"), col("dup_vertices"), col("degenerate_faces"), col("nonmanifold_edges")];
    let mut out: Vec<String> = lines
        .map(|l| l.split('\t').collect::<Vec<_>>())
        .filter(|r| r[comps] == "1" && r[loops] == "1" && r[genus] == "0" && defects.iter().all(|&c| r[c] == "0"))
        .map(|r| r[file].to_string())
        .collect();
    out.sort();
    out
}

#[test]
fn manifest_lists_the_three_disk_meshes() {
    assert_eq!(disk_meshes(), vec!["bunny.obj", "face.off", "woody.obj"]);
}

fn assert_on_circle_ccw(d: &DiskMap) {
    let mut prev = -1.0;
    for (k, v) in d.boundary.iter().enumerate() {
        let p = d.uv[v.idx()];
        assert!((p[0].hypot(p[1]) - 1.0).abs() < 1e-14, "boundary vertex {v} off the circle");
        let a = p[1].atan2(p[0]).rem_euclid(2.0 * PI);
        let a = if k == 0 { 0.0 } else { a };
        assert!(a > prev, "boundary not counter-clockwise at position {k}");
        prev = a;
    }
}

/// Σ_f |area(f(face))| − area of the boundary polygon: 0 (to rounding) exactly when the
/// image triangles cover the polygon once.
fn unsigned_area_excess(tris: &[[u32; 3]], d: &DiskMap) -> f64 {
    let poly: f64 = (0..d.boundary.len())
        .map(|k| {
            let (p, q) = (d.uv[d.boundary[k].idx()], d.uv[d.boundary[(k + 1) % d.boundary.len()].idx()]);
            0.5 * (p[0] * q[1] - p[1] * q[0])
        })
        .sum();
    let unsigned: f64 = tris
        .iter()
        .map(|t| {
            let (p, q, r) = (d.uv[t[0] as usize], d.uv[t[1] as usize], d.uv[t[2] as usize]);
            (0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))).abs()
        })
        .sum();
    unsigned - poly
}

#[test]
fn every_disk_mesh_flattens_without_flips_by_default() {
    for name in disk_meshes() {
        let (m, he, l) = load(&name);
        let (d, r) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
        assert_eq!(d.quality.flipped_faces, 0, "{name}");
        assert_eq!(d.quality.zero_area_faces, 0, "{name}");
        // independent check by the verify crate's own exact predicate
        let fr = verify::flips::flip_report(m.triangles(), &d.uv, verify::flips::ExpectedOrientation::CounterClockwise);
        assert_eq!((fr.flipped, fr.zero_area, fr.invalid), (0, 0, 0), "{name}");
        assert!(r.all_passed(), "{name}: {:?}", r.checks);
        assert!(d.quality.max_beltrami < 1.0, "{name}");
        assert_on_circle_ccw(&d);
        // the map covers the boundary polygon once: the UNSIGNED image areas add up to the
        // polygon's area (a fold covers some region three times, so the unsigned sum exceeds
        // it; the signed sum equals it for any map, which is why that is not asserted)
        let cover = unsigned_area_excess(m.triangles(), &d);
        assert!(cover.abs() < 1e-12, "{name}: unsigned image area - polygon area = {cover:e}");
        // every vertex strictly inside or on the unit circle
        assert!(d.uv.iter().all(|p| p[0].hypot(p[1]) <= 1.0 + 1e-14), "{name}");
    }
}

#[test]
fn tutte_and_mean_value_never_flip_on_disk_meshes() {
    for name in disk_meshes() {
        let (_m, he, l) = load(&name);
        for w in [WeightKind::Tutte, WeightKind::MeanValue] {
            let o = DiskMapOptions { weights: w, fallback: vec![], ..Default::default() };
            let (d, _) = disk_harmonic_map(&he, &l, &o).unwrap_or_else(|e| panic!("{name} {w}: {e}"));
            assert_eq!((d.quality.flipped_faces, d.quality.zero_area_faces), (0, 0), "{name} {w}");
            assert_eq!(d.weights, w);
            assert!(!d.fell_back);
        }
    }
}

#[test]
fn bunny_cotangent_map_folds_and_the_default_falls_back() {
    let (m, he, l) = load("bunny.obj");
    // cotangent weights alone: a folded map is an error carrying the map, never a success
    let strict = DiskMapOptions { fallback: vec![], ..Default::default() };
    match disk_harmonic_map(&he, &l, &strict) {
        Err(MapError::CheckFailed(f)) => {
            let d = f.result::<DiskMap>().expect("the folded map is inside the error");
            assert!((100..=170).contains(&d.quality.flipped_faces), "{} flipped faces", d.quality.flipped_faces);
            assert!(f.failed().iter().any(|c| c.name == "flips"), "{:?}", f.failed());
        }
        other => panic!("expected a folded cotangent map, got {other:?}"),
    }
    // asked for explicitly (lenient), the folded map comes back with failing checks
    let diag = DiskMapOptions { fallback: vec![], policy: conformal::report::CheckPolicy::Lenient, ..Default::default() };
    let (folded, r) = disk_harmonic_map(&he, &l, &diag).unwrap();
    assert!(folded.quality.flipped_faces > 0);
    assert!(!r.all_passed() && r.lenient);
    assert!(r.checks.iter().any(|c| c.name == "flips" && !c.pass));
    // planted defect for the covering assertion of the test above: a folded map covers part
    // of the disk three times, so its unsigned image area exceeds the polygon's
    let excess = unsigned_area_excess(m.triangles(), &folded);
    assert!(excess > 1e-12, "folded map: unsigned area excess {excess:e}");
    // default: falls back, says so, with max/mean |mu| before and after
    let (d, r) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
    assert!(d.fell_back);
    assert_ne!(d.weights, WeightKind::Cotangent);
    assert_eq!(d.attempts[0].weights, WeightKind::Cotangent);
    assert_eq!(d.attempts[0].flipped_faces, folded.quality.flipped_faces);
    assert!(d.attempts[0].max_beltrami > 1.0, "a folded face has |mu| > 1");
    assert_eq!((d.quality.flipped_faces, d.quality.zero_area_faces), (0, 0));
    assert!(d.quality.max_beltrami < 1.0);
    let note = r.notes.iter().find(|n| n.contains("fell back")).expect("fallback note");
    assert!(note.contains("max |mu|") && note.contains("mean |mu|"), "{note}");
    assert!(r.all_passed(), "{:?}", r.checks);
}

/// Boundary values from the mesh's own coordinates: weights with linear precision reproduce
/// a planar mesh exactly (up to rounding); Tutte weights do not.
#[test]
fn planar_meshes_are_reproduced_by_linear_precision_weights() {
    let woody = load("woody.obj");
    let disk = prepare(generate::disk(12).unwrap());
    for (name, (m, he, l)) in [("woody", woody), ("disk(12)", disk)] {
        assert!(m.positions().iter().all(|p| p[2] == 0.0));
        let bnd = he.boundary_loop_vertices(0);
        let xs: Vec<f64> = bnd.iter().map(|v| m.positions()[v.idx()][0]).collect();
        let ys: Vec<f64> = bnd.iter().map(|v| m.positions()[v.idx()][1]).collect();
        let scale = m.positions().iter().map(|p| p[0].abs().max(p[1].abs())).fold(0.0, f64::max);
        for w in [WeightKind::Cotangent, WeightKind::MeanValue, WeightKind::IntrinsicDelaunay, WeightKind::Tutte] {
            let (f, r) = harmonic_functions(&he, &l, w, &bnd, &[xs.clone(), ys.clone()]).unwrap();
            assert!(r.all_passed());
            let err = (0..m.n_vertices())
                .map(|v| (f[0][v] - m.positions()[v][0]).abs().max((f[1][v] - m.positions()[v][1]).abs()))
                .fold(0.0, f64::max)
                / scale;
            if w == WeightKind::Tutte {
                assert!(err > 1e-3, "{name}: Tutte weights should not reproduce the mesh (err {err:e})");
            } else {
                assert!(err < 1e-10, "{name} {w}: relative error {err:e}");
            }
        }
    }
}

/// `x² − y²` is harmonic: the discrete harmonic extension of its boundary values converges
/// to it at second order under refinement.
#[test]
fn harmonic_extension_converges_to_the_harmonic_polynomial() {
    let mut errs = Vec::new();
    for rings in [8, 16, 32] {
        let (m, he, l) = prepare(generate::disk(rings).unwrap());
        let g = |p: [f64; 3]| p[0] * p[0] - p[1] * p[1] + 0.5 * p[0] * p[1];
        let bnd = he.boundary_loop_vertices(0);
        let fixed: Vec<(VertexId, f64)> = bnd.iter().map(|&v| (v, g(m.positions()[v.idx()]))).collect();
        let (f, _) = harmonic_function(&he, &l, WeightKind::Cotangent, &fixed).unwrap();
        let e = (0..m.n_vertices()).map(|v| (f[v] - g(m.positions()[v])).abs()).fold(0.0, f64::max);
        errs.push(e);
    }
    assert!(errs[0] < 1e-2, "{errs:?}");
    // h halves with each doubling of the rings: the measured order log2(e_k / e_{k+1})
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("harmonic extension errors {errs:?}, orders {orders:?}");
    assert!(orders.iter().all(|&p| p >= 1.8), "not second order: errors {errs:?}, orders {orders:?}");
}

/// Dirichlet's principle: with the same boundary values, the cotangent harmonic map has the
/// least cotangent Dirichlet energy of all maps (here: the Tutte and mean-value maps).
#[test]
fn cotangent_map_minimises_the_dirichlet_energy() {
    for name in ["face.off", "woody.obj"] {
        let (_m, he, l) = load(name);
        let mk = |w| {
            let o = DiskMapOptions { weights: w, fallback: vec![], ..Default::default() };
            disk_harmonic_map(&he, &l, &o).unwrap().0.quality.harmonic_energy
        };
        let (ec, et, em) = (mk(WeightKind::Cotangent), mk(WeightKind::Tutte), mk(WeightKind::MeanValue));
        assert!(ec <= em && ec <= et, "{name}: cot {ec} mv {em} tutte {et}");
        // and the energy of a map onto the disk is at least the area it covers (= pi - polygon defect)
        assert!(ec >= 0.999 * PI, "{name}: {ec}");
    }
}

#[test]
fn intrinsic_delaunay_weights_are_nonnegative_inside() {
    for name in ["bunny.obj", "face.off"] {
        let (_m, he, l) = load(name);
        let idt = intrinsic_delaunay(&he, &l, None).unwrap();
        assert!(idt.flips > 0, "{name}: obtuse mesh needs flips");
        assert_eq!(idt.edges.len(), he.n_edges(), "flips keep the edge count");
        for ((w, b), e) in idt.weights.iter().zip(&idt.boundary).zip(&idt.edges) {
            if !b {
                assert!(*w >= -1e-12, "{name}: interior edge {e:?} has weight {w}");
            }
        }
        let cot = laplacian(&he, &l, WeightKind::Cotangent).unwrap();
        let lap = laplacian(&he, &l, WeightKind::IntrinsicDelaunay).unwrap();
        assert!(cot.negative_weights > 0 && lap.negative_weights == 0 && lap.symmetric);
        // same metric, same surface: the Laplacians agree on constants (zero row sums)
        let ones = vec![1.0; he.n_vertices()];
        let r = conformal::linalg::matvec(&lap.matrix, &ones).unwrap();
        assert!(r.iter().all(|x| x.abs() < 1e-9), "{name}");
    }
}

#[test]
fn mean_value_weights_are_positive_and_not_symmetric() {
    let (_m, he, l) = load("face.off");
    let w = conformal::maps::weights::mean_value_weights(&he, &l).unwrap();
    assert!(w.iter().all(|&x| x > 0.0));
    let lap = laplacian(&he, &l, WeightKind::MeanValue).unwrap();
    assert!(!lap.symmetric);
    assert!(conformal::linalg::check_symmetric(&lap.matrix, 1e-12).is_err());
}

#[test]
fn wrong_input_is_a_typed_error() {
    let (_m, he, l) = prepare(generate::icosphere(1).unwrap());
    assert!(matches!(disk_harmonic_map(&he, &l, &DiskMapOptions::default()), Err(MapError::WrongTopology { .. })));
    let (_m, he, l) = prepare(generate::annulus(0.5, 1.0, 3, 24).unwrap());
    let e = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap_err();
    assert!(e.to_string().contains("2 boundary loops"), "{e}");
    let (_m, he, l) = prepare(generate::disk(3).unwrap());
    let o = DiskMapOptions { start: Some(VertexId(0)), ..Default::default() }; // the centre
    assert!(matches!(disk_harmonic_map(&he, &l, &o), Err(MapError::InvalidParameter(s)) if s.contains("vertex 0")));
    let e = harmonic_function(&he, &l, WeightKind::Cotangent, &[(VertexId(1), 0.0), (VertexId(1), 1.0)]).unwrap_err();
    assert!(e.to_string().contains("vertex 1 is fixed twice"), "{e}");
    let e = harmonic_function(&he, &l, WeightKind::Cotangent, &[(VertexId(1), f64::NAN)]).unwrap_err();
    assert!(e.to_string().contains("NaN"), "{e}");
    let e = harmonic_function(&he, &l, WeightKind::Cotangent, &[(VertexId(999), 0.0)]).unwrap_err();
    assert!(e.to_string().contains("999"), "{e}");
}

#[test]
fn start_vertex_rotates_the_map() {
    let (_m, he, l) = load("woody.obj");
    let (a, _) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
    let s = a.boundary[7];
    let (b, _) = disk_harmonic_map(&he, &l, &DiskMapOptions { start: Some(s), ..Default::default() }).unwrap();
    assert_eq!(b.boundary[0], s);
    // b = a rotated by -angle(s)
    let th = a.uv[s.idx()][1].atan2(a.uv[s.idx()][0]);
    let (c, sn) = (th.cos(), th.sin());
    for v in 0..a.uv.len() {
        let p = a.uv[v];
        let q = [c * p[0] + sn * p[1], -sn * p[0] + c * p[1]];
        assert!((q[0] - b.uv[v][0]).abs() < 1e-12 && (q[1] - b.uv[v][1]).abs() < 1e-12);
    }
}

// ---------------------------------------------------------------- quadrilaterals

/// A planar rectangle [0,a]×[0,1]: an n×m grid with alternating diagonals and interior
/// vertices jittered (seeded), corners at the rectangle's corners.
fn rectangle(a: f64, nx: usize, ny: usize, seed: u64) -> (Mesh, [VertexId; 4]) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut pos = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let (mut x, mut y) = (a * i as f64 / nx as f64, j as f64 / ny as f64);
            if i > 0 && i < nx && j > 0 && j < ny {
                x += rng.random_range(-0.25..0.25) * a / nx as f64;
                y += rng.random_range(-0.25..0.25) / ny as f64;
            }
            pos.push([x, y, 0.0]);
        }
    }
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (p, q, r, s) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                tris.push([p, q, r]);
                tris.push([p, r, s]);
            } else {
                tris.push([p, q, s]);
                tris.push([q, r, s]);
            }
        }
    }
    let c = [VertexId(id(0, 0)), VertexId(id(nx, 0)), VertexId(id(nx, ny)), VertexId(id(0, ny))];
    (Mesh::new(pos, tris).unwrap(), c)
}

#[test]
fn rectangle_recovers_its_module_and_the_reciprocal_identity() {
    for (a, nx, ny) in [(2.0, 24, 12), (0.5, 8, 16), (3.7, 30, 8)] {
        let (m, c) = rectangle(a, nx, ny, 7);
        let (m, he, l) = prepare(m);
        let (q, r) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
        assert!((q.module - 1.0 / a).abs() < 1e-3 / a, "a = {a}: M = {}", q.module);
        assert!((q.module_swapped - a).abs() < 1e-3 * a, "a = {a}: M~ = {}", q.module_swapped);
        assert!(q.reciprocity_error < 1e-3, "a = {a}: M M~ = {}", q.reciprocal_product);
        // linear precision makes it exact up to rounding, and the map is the similarity 1/a
        assert!((q.module * a - 1.0).abs() < 1e-10 && q.reciprocity_error < 1e-10);
        for (v, p) in m.positions().iter().enumerate() {
            assert!((q.uv[v][0] - p[0] / a).abs() < 1e-10 && (q.uv[v][1] - p[1] / a).abs() < 1e-10);
        }
        assert_eq!((q.quality.flipped_faces, q.quality.zero_area_faces), (0, 0));
        assert!(r.all_passed(), "{:?}", r.checks);
    }
}

fn agm(mut a: f64, mut b: f64) -> f64 {
    for _ in 0..60 {
        let (x, y) = (0.5 * (a + b), (a * b).sqrt());
        a = x;
        b = y;
    }
    a
}

/// Complete elliptic integral K(k) = π / (2 AGM(1, √(1 − k²))).
fn ellk(k: f64) -> f64 {
    PI / (2.0 * agm(1.0, (1.0 - k * k).sqrt()))
}

/// Module of the unit disk with corners at angles `t` (counter-clockwise): by the cross ratio,
/// the quad is conformal to the upper half-plane with corners −1, 1, 1/k, −1/k, i.e. to the
/// rectangle [−K, K] × [0, K'] of sn⁻¹: M = K(k') / (2 K(k)).
fn disk_quad_module(t: [f64; 4]) -> f64 {
    type C = (f64, f64);
    let z: Vec<C> = t.iter().map(|a| (a.cos(), a.sin())).collect();
    let sub = |a: C, b: C| (a.0 - b.0, a.1 - b.1);
    let mul = |a: C, b: C| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: C, b: C| {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let cr = div(mul(sub(z[0], z[2]), sub(z[1], z[3])), mul(sub(z[0], z[3]), sub(z[1], z[2])));
    // CR(-1, 1, 1/k, -1/k) = ((1 + k)/(1 - k))^2 > 1
    assert!(cr.1.abs() < 1e-12 && cr.0 > 1.0, "{cr:?}");
    let s = cr.0.sqrt();
    let k = (s - 1.0) / (s + 1.0);
    ellk((1.0 - k * k).sqrt()) / (2.0 * ellk(k))
}

#[test]
fn disk_quadrilateral_module_matches_the_elliptic_integral_formula() {
    // corners at 0, 60, 180, 240 degrees: odd rings (offset 0) have vertices at those angles
    let exact = disk_quad_module([0.0, PI / 3.0, PI, 4.0 * PI / 3.0]);
    let mut errs = Vec::new();
    let mut products = Vec::new();
    for rings in [9, 17, 33] {
        let (m, he, l) = prepare(generate::disk(rings).unwrap());
        let bnd = he.boundary_loop_vertices(0);
        let find = |deg: f64| {
            *bnd.iter()
                .min_by(|a, b| {
                    let d = |v: &VertexId| {
                        let p = m.positions()[v.idx()];
                        let t = p[1].atan2(p[0]).rem_euclid(2.0 * PI);
                        (t - deg.to_radians()).abs()
                    };
                    d(a).total_cmp(&d(b))
                })
                .unwrap()
        };
        let c = [find(0.0), find(60.0), find(180.0), find(240.0)];
        let (q, _) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
        // Dirichlet's principle: both energies are upper bounds, so M M~ >= 1
        assert!(q.reciprocal_product >= 1.0 - 1e-12, "{rings}: {}", q.reciprocal_product);
        assert_eq!(q.quality.flipped_faces, 0);
        errs.push((q.height - exact).abs() / exact);
        products.push(q.reciprocity_error);
    }
    println!("disk quadrilateral module relative errors {errs:?}, reciprocity {products:?}");
    // README: "on a disk quad it matches the elliptic-integral value to 3e-5" (finest mesh)
    assert!(errs[2] <= 2.0 * 3e-5, "{errs:?} (exact {exact})");
    assert!(errs[1] < errs[0] && errs[2] < errs[1], "{errs:?}");
    assert!(products[1] < products[0] && products[2] < products[1], "{products:?}");
}

#[test]
fn face_quadrilateral_with_quarter_corners() {
    let (_m, he, l) = load("face.off");
    let c = quarter_corners(&he, &l).unwrap();
    let (q, r) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
    assert_eq!(q.quality.flipped_faces, 0);
    // zero-area faces are exactly the "ears" with all corners on one side
    assert_eq!(q.quality.zero_area_faces, q.side_ears.len());
    assert!(q.module > 0.0 && q.module_swapped > 0.0 && q.reciprocal_product >= 1.0 - 1e-12);
    assert!(q.module_bounds[0] <= q.height && q.height <= q.module_bounds[1]);
    // the reciprocity gap is informational (a measurement), every check passes
    assert!(r.measurements.iter().any(|m| m.name == "module_reciprocity"));
    assert!(r.checks.iter().all(|c| c.name != "module_reciprocity"));
    assert!(r.all_passed(), "{:?}", r.failed_checks());
    // swapping the roles of the sides swaps the modules
    let (s, _) = quadrilateral_map(&he, &l, [c[1], c[2], c[3], c[0]], &QuadOptions::default()).unwrap();
    assert!((s.module - q.module_swapped).abs() < 1e-10 && (s.module_swapped - q.module).abs() < 1e-10);
}

#[test]
fn quadrilateral_rejects_bad_corners() {
    let (m, c) = rectangle(1.0, 4, 4, 1);
    let (_m, he, l) = prepare(m);
    let e = quadrilateral_map(&he, &l, [c[0], c[2], c[1], c[3]], &QuadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("counter-clockwise"), "{e}");
    let e = quadrilateral_map(&he, &l, [c[0], c[1], c[2], VertexId(6)], &QuadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("vertex 6") && e.to_string().contains("not a boundary vertex"), "{e}");
    let e = quadrilateral_map(&he, &l, [c[0], c[0], c[2], c[3]], &QuadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("distinct"), "{e}");
}

// ---------------------------------------------------------------- snapshots

fn r4(x: f64) -> f64 {
    let y = (x * 1e4).round() / 1e4;
    if y == 0.0 {
        0.0
    } else {
        y
    }
}
fn r6(x: f64) -> f64 {
    let y = (x * 1e6).round() / 1e6;
    if y == 0.0 {
        0.0
    } else {
        y
    }
}

#[test]
fn disk_map_snapshots() {
    for name in disk_meshes() {
        let (_m, he, l) = load(&name);
        let (d, _) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
        let q = &d.quality;
        let sample: Vec<[f64; 2]> = d.uv.iter().step_by(50).map(|p| [r4(p[0]), r4(p[1])]).collect();
        let v = serde_json::json!({
            "weights": d.weights,
            "fell_back": d.fell_back,
            "attempts": d.attempts.iter().map(|a| serde_json::json!({
                "weights": a.weights, "flipped_faces": a.flipped_faces, "zero_area_faces": a.zero_area_faces,
                "max_beltrami": r4(a.max_beltrami), "mean_beltrami": r6(a.mean_beltrami)})).collect::<Vec<_>>(),
            "flipped_faces": q.flipped_faces,
            "zero_area_faces": q.zero_area_faces,
            "harmonic_energy": r6(q.harmonic_energy),
            "image_area": r6(q.image_area),
            "max_beltrami": r4(q.max_beltrami),
            "mean_beltrami": r6(q.mean_beltrami),
            "uv_every_50th": sample,
        });
        insta::with_settings!({snapshot_path => concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots"), prepend_module_to_snapshot => false}, {
            insta::assert_json_snapshot!(format!("harmonic_disk_{name}"), v);
        });
    }
}

#[test]
fn quadrilateral_snapshot() {
    let (_m, he, l) = load("face.off");
    let c = quarter_corners(&he, &l).unwrap();
    let (q, _) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
    let v = serde_json::json!({
        "corners": c.map(|v| v.0),
        "module": r6(q.module),
        "module_swapped": r6(q.module_swapped),
        "reciprocal_product": r6(q.reciprocal_product),
        "height": r6(q.height),
        "weights": q.weights,
        "flipped_faces": q.quality.flipped_faces,
        "zero_area_faces": q.quality.zero_area_faces,
        "side_ears": q.side_ears.len(),
        "harmonic_energy": r6(q.quality.harmonic_energy),
        "uv_every_50th": q.uv.iter().step_by(50).map(|p| [r4(p[0]), r4(p[1])]).collect::<Vec<_>>(),
    });
    insta::with_settings!({snapshot_path => concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots"), prepend_module_to_snapshot => false}, {
        insta::assert_json_snapshot!("harmonic_quad_face.off", v);
    });
}

/// `dirichlet_energy` is `planar_quality`'s `harmonic_energy` bit for bit (the Euclidean
/// baseline uses it instead of the whole quality analysis), and `harmonic_functions_on` with
/// a Laplacian built once gives `harmonic_functions_with`'s functions, residuals and checks bit
/// for bit; planted: a moved vertex changes the energy, another Laplacian changes the functions.
#[test]
fn energy_and_shared_laplacian_paths_match_the_full_ones() {
    let (m, he, l) = load("face.off");
    let (d, _) = disk_harmonic_map(&he, &l, &DiskMapOptions::default()).unwrap();
    let (q, _) = planar_quality(&he, &l, &d.uv).unwrap();
    let e = dirichlet_energy(&he, &l, &d.uv).unwrap();
    assert_eq!(e.to_bits(), q.harmonic_energy.to_bits());
    let mut moved = d.uv.clone();
    let v = (0..m.n_vertices()).find(|&v| !he.is_boundary_vertex(VertexId::from_idx(v))).unwrap();
    moved[v][0] += 1e-3;
    assert!(dirichlet_energy(&he, &l, &moved).unwrap() > e, "a harmonic map minimises the energy");
    assert!(dirichlet_energy(&he, &l, &d.uv[1..]).is_err());
    // boundary and a few interior vertices fixed, two data sets
    let mut fixed = he.boundary_loop_vertices(0);
    fixed.extend((0..m.n_vertices()).map(VertexId::from_idx).filter(|&v| !he.is_boundary_vertex(v)).step_by(97));
    let data: Vec<Vec<f64>> = (0..2).map(|c| fixed.iter().map(|v| m.positions()[v.idx()][c]).collect()).collect();
    for kind in [WeightKind::Cotangent, WeightKind::MeanValue] {
        let (a, ra) = harmonic_functions_with(&he, &l, kind, &fixed, &data, conformal::report::CheckPolicy::Gate).unwrap();
        let lap = laplacian(&he, &l, kind).unwrap();
        let (b, rb) = harmonic_functions_on(&he, &lap, &fixed, &data, conformal::report::CheckPolicy::Gate).unwrap();
        let bits = |f: &Vec<Vec<f64>>| f.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b), "{kind}");
        assert_eq!(ra.residuals, rb.residuals);
        assert_eq!(ra.checks, rb.checks);
        let other = laplacian(&he, &l, if kind == WeightKind::Cotangent { WeightKind::Tutte } else { WeightKind::Cotangent }).unwrap();
        let (c, _) = harmonic_functions_on(&he, &other, &fixed, &data, conformal::report::CheckPolicy::Gate).unwrap();
        assert_ne!(bits(&a), bits(&c));
    }
    // a Laplacian of another mesh is refused, not used
    let (_, he2, l2) = prepare(generate::disk(3).unwrap());
    let small = laplacian(&he2, &l2, WeightKind::Cotangent).unwrap();
    assert!(matches!(harmonic_functions_on(&he, &small, &fixed, &data, conformal::report::CheckPolicy::Gate), Err(MapError::InvalidParameter(_))));
}

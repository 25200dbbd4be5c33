//! Each checker detects a planted defect and passes a correct case.
use std::collections::BTreeMap;
use std::f64::consts::PI;
use verify::cauchy_riemann::{angle_distortion_histogram, beltrami};
use verify::exact::{orient2d, orient2d_exact, orient3d, orient3d_exact, Sign};
use verify::flips::{flip_report, on_unit_sphere, sphere_flips, ExpectedOrientation};
use verify::forms::{closedness, codifferential, harmonicity, harmonicity_positions, period, period_check};
use verify::fuchsian::{
    disk_automorphism_residual, generators_hyperbolic, is_hyperbolic, layout_consistency, relation_residual,
    word_residual, CutCopy, Mobius, Transformations,
};
use verify::gauss_bonnet::{
    gauss_bonnet, gauss_bonnet_angles, gauss_bonnet_positions, gauss_bonnet_total, hyperbolic_angles, curvature_error,
};
use verify::harmonic_measure::{probability_vector, sums_to};
use verify::laplacian::{matches_cotangent, reproduces_linear, symmetry, zero_row_sums, SparseMatrix};
use verify::lengths::face_lengths_from_positions;
use verify::mesh::{check_mesh, mesh_summary, MeshProblem};
use verify::triangle_inequality::{pi_enclosure, triangle_inequality, triangle_valid, Geometry};

fn next_up(x: f64) -> f64 {
    if x >= 0.0 { f64::from_bits(x.to_bits() + 1) } else { f64::from_bits(x.to_bits() - 1) }
}
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

// ---------------------------------------------------------------- fixtures

/// An n×n grid of [0,1]², jittered at interior vertices (deterministically); CCW faces.
fn grid(n: usize, jitter: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<bool>) {
    let h = 1.0 / n as f64;
    let mut p = Vec::new();
    let mut interior = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let inner = i > 0 && i < n && j > 0 && j < n;
            let (dx, dy) = if inner {
                let s = (i * 7 + j * 13) as f64;
                (jitter * h * (s * 1.3).sin(), jitter * h * (s * 0.7).cos())
            } else {
                (0.0, 0.0)
            };
            p.push([i as f64 * h + dx, j as f64 * h + dy, 0.0]);
            interior.push(inner);
        }
    }
    let id = |i: usize, j: usize| (i + (n + 1) * j) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (p, t, interior)
}

fn octahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let p = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let t = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
    (p, t)
}

fn icosahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p = Vec::new();
    for &s1 in &[-1.0, 1.0] {
        for &s2 in &[-g, g] {
            p.push([0.0, s1, s2]);
            p.push([s1, s2, 0.0]);
            p.push([s2, 0.0, s1]);
        }
    }
    let d2 = |a: [f64; 3], b: [f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
    let mut t = Vec::new();
    for a in 0..12 {
        for b in a + 1..12 {
            for c in b + 1..12 {
                if [d2(p[a], p[b]), d2(p[b], p[c]), d2(p[a], p[c])].iter().all(|&d| (d - 4.0).abs() < 1e-9) {
                    let (u, v) = ([0, 1, 2].map(|k| p[b][k] - p[a][k]), [0, 1, 2].map(|k| p[c][k] - p[a][k]));
                    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
                    let out = n[0] * p[a][0] + n[1] * p[a][1] + n[2] * p[a][2] > 0.0;
                    t.push(if out { [a as u32, b as u32, c as u32] } else { [a as u32, c as u32, b as u32] });
                }
            }
        }
    }
    assert_eq!(t.len(), 20);
    (p, t)
}

/// The shared test meshes live in `shared/meshes` beside the repository (CI: `<repo>/../shared`;
/// this crate is `<repo>/verify`). Search the ancestors of the crate directory for it.
fn mesh_path(name: &str) -> std::path::PathBuf {
    let start = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in start.ancestors() {
        let p = dir.join("shared").join("meshes").join(name);
        if p.exists() {
            return p;
        }
    }
    panic!("shared/meshes/{name} not found above {}", start.display());
}

/// Minimal OFF / OBJ readers (positions and fan-triangulated faces), for real test meshes.
fn read_mesh(name: &str) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let text = std::fs::read_to_string(mesh_path(name)).expect("test mesh present");
    let mut p = Vec::new();
    let mut t = Vec::new();
    let fan = |poly: &[u32], t: &mut Vec<[u32; 3]>| {
        for k in 1..poly.len() - 1 {
            t.push([poly[0], poly[k], poly[k + 1]]);
        }
    };
    if name.ends_with(".off") {
        let mut toks = text
            .lines()
            .map(|l| l.split('#').next().unwrap_or(""))
            .flat_map(|l| l.split_whitespace())
            .filter(|s| !s.is_empty());
        assert_eq!(toks.next(), Some("OFF"));
        let nv: usize = toks.next().unwrap().parse().unwrap();
        let nf: usize = toks.next().unwrap().parse().unwrap();
        let _ne = toks.next();
        for _ in 0..nv {
            let x: Vec<f64> = (0..3).map(|_| toks.next().unwrap().parse().unwrap()).collect();
            p.push([x[0], x[1], x[2]]);
        }
        for _ in 0..nf {
            let k: usize = toks.next().unwrap().parse().unwrap();
            let poly: Vec<u32> = (0..k).map(|_| toks.next().unwrap().parse().unwrap()).collect();
            fan(&poly, &mut t);
        }
    } else {
        for line in text.lines() {
            let mut it = line.split_whitespace();
            match it.next() {
                Some("v") => {
                    let x: Vec<f64> = it.take(3).map(|s| s.parse().unwrap()).collect();
                    p.push([x[0], x[1], x[2]]);
                }
                Some("f") => {
                    let poly: Vec<u32> =
                        it.map(|s| s.split('/').next().unwrap().parse::<u32>().unwrap() - 1).collect();
                    fan(&poly, &mut t);
                }
                _ => {}
            }
        }
    }
    (p, t)
}

// ---------------------------------------------------------------- exact predicates

#[test]
fn exact_orientation_matches_robust_on_near_degenerate_inputs() {
    // Kettner et al.'s classic: p near (0.5, 0.5) on the line through (12,12), (24,24).
    let (q, r) = ([12.0, 12.0], [24.0, 24.0]);
    let e = f64::EPSILON * 0.5;
    let mut zeros = 0;
    for i in 0..64 {
        for j in 0..64 {
            let p = [0.5 + i as f64 * e, 0.5 + j as f64 * e];
            let ours = orient2d(p, q, r).unwrap();
            assert_eq!(ours, orient2d_exact(p, q, r));
            let theirs = robust::orient2d(
                robust::Coord { x: p[0], y: p[1] },
                robust::Coord { x: q[0], y: q[1] },
                robust::Coord { x: r[0], y: r[1] },
            );
            assert_eq!(ours, Sign::of(theirs), "p = {p:?}");
            if ours == Sign::Zero {
                zeros += 1;
            }
        }
    }
    assert!(zeros > 0);
    // 3D: points near the plane x + y + z = 1 (fourth point perturbed by ulps).
    let (a, b, c) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    for i in 0..32 {
        for j in 0..32 {
            let d = [1.0 / 3.0 + i as f64 * e, 1.0 / 3.0 + j as f64 * e, 1.0 / 3.0];
            let ours = orient3d(a, b, c, d).unwrap();
            assert_eq!(ours, orient3d_exact(a, b, c, d));
            let theirs = robust::orient3d(
                robust::Coord3D { x: a[0], y: a[1], z: a[2] },
                robust::Coord3D { x: b[0], y: b[1], z: b[2] },
                robust::Coord3D { x: c[0], y: c[1], z: c[2] },
                robust::Coord3D { x: d[0], y: d[1], z: d[2] },
            );
            // Ours is minus Shewchuk's.
            assert_eq!(ours, Sign::of(theirs).reversed(), "d = {d:?}");
        }
    }
}

// ---------------------------------------------------------------- mesh

#[test]
fn real_meshes_topology_matches_manifest() {
    for (name, chi) in [("sphere.off", 2), ("torus.off", 0), ("eight.off", -2), ("face.off", 1)] {
        let (p, t) = read_mesh(name);
        let s = mesh_summary(&p, &t);
        assert!(s.problems.is_empty(), "{name}: {:?}", &s.problems[..s.problems.len().min(3)]);
        assert_eq!(s.euler_characteristic, chi, "{name}");
        assert!(check_mesh(&p, &t).pass);
    }
    // cow.obj: vertex 253 is a pinch vertex (two fans), per MANIFEST.
    let (p, t) = read_mesh("cow.obj");
    let s = mesh_summary(&p, &t);
    assert_eq!(s.problems, vec![MeshProblem::NonManifoldVertex { vertex: 253, fans: 2 }]);
    assert_eq!(s.euler_characteristic, 1);
    assert!(!check_mesh(&p, &t).pass);
}

// ---------------------------------------------------------------- flips

#[test]
fn flips_counted_and_zero_area_apart() {
    let uv = vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [0.0, 1.0],
        [1.0, 1.0],
        [2.0, 0.0],
        [0.1, 0.1],               // exactly on the diagonal y = x
        [0.1, next_up(0.1)],      // one ulp above it
    ];
    let tri = vec![[0, 1, 2], [1, 3, 2], [1, 4, 3], [0, 2, 1], [0, 5, 3], [0, 6, 3], [0, 3, 6]];
    let r = flip_report(&tri, &uv, ExpectedOrientation::CounterClockwise);
    assert_eq!((r.positive, r.flipped, r.zero_area, r.invalid), (4, 2, 1, 0));
    assert_eq!(r.flipped_faces, vec![3, 5]);
    assert_eq!(r.zero_area_faces, vec![4]);
    assert!(!r.check().pass);
    assert_eq!(r.check().value, 3.0);
    // Area ratio: flipped areas 0.5 and ~0; total = 0.5·4 + ~0.
    assert!((r.flipped_area_ratio - 0.25).abs() < 1e-12);
    // The correct sub-map passes.
    let ok = flip_report(&tri[..3], &uv, ExpectedOrientation::CounterClockwise);
    assert!(ok.check().pass);
    // Majority: a fully clockwise map has no flip relative to the majority.
    let cw: Vec<[u32; 3]> = tri[..3].iter().map(|t| [t[0], t[2], t[1]]).collect();
    assert_eq!(flip_report(&cw, &uv, ExpectedOrientation::CounterClockwise).flipped, 3);
    let m = flip_report(&cw, &uv, ExpectedOrientation::Majority);
    assert_eq!((m.flipped, m.reference), (0, Sign::Negative));
    // Out-of-range and non-finite are invalid, not flipped.
    let bad = flip_report(&[[0, 1, 9], [0, 1, 2]], &[[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]], ExpectedOrientation::Majority);
    assert_eq!(bad.invalid, 2);
}

#[test]
fn folded_grid_flip_count_matches_direct_count() {
    let (p, t, _) = grid(6, 0.2);
    let mut uv: Vec<[f64; 2]> = p.iter().map(|q| [q[0], q[1]]).collect();
    assert_eq!(flip_report(&t, &uv, ExpectedOrientation::CounterClockwise).flipped, 0);
    // Fold: push interior vertex (3,3) far past its right neighbour.
    let v = 3 + 7 * 3;
    uv[v][0] += 0.4;
    let direct = t
        .iter()
        .filter(|f| {
            let [a, b, c] = [uv[f[0] as usize], uv[f[1] as usize], uv[f[2] as usize]];
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0.0
        })
        .count();
    assert!(direct > 0);
    let r = flip_report(&t, &uv, ExpectedOrientation::CounterClockwise);
    assert_eq!(r.flipped, direct);
    assert!(r.flipped_area_ratio > 0.0 && r.flipped_area_ratio < 0.1);
}

#[test]
fn sphere_flips_inward_normals() {
    let (p, mut t) = octahedron();
    assert!(on_unit_sphere(&p, 0.0).pass);
    let r = sphere_flips(&t, &p, ExpectedOrientation::CounterClockwise);
    assert_eq!((r.positive, r.flipped, r.zero_area), (8, 0, 0));
    t[3] = [t[3][0], t[3][2], t[3][1]];
    let r = sphere_flips(&t, &p, ExpectedOrientation::CounterClockwise);
    assert_eq!((r.flipped, r.flipped_faces.clone()), (1, vec![3]));
    // All reversed: every face inward; relative to the majority none is flipped.
    let rev: Vec<[u32; 3]> = octahedron().1.iter().map(|f| [f[0], f[2], f[1]]).collect();
    assert_eq!(sphere_flips(&rev, &p, ExpectedOrientation::CounterClockwise).flipped, 8);
    assert_eq!(sphere_flips(&rev, &p, ExpectedOrientation::Majority).flipped, 0);
    // A face whose plane contains the origin is zero, counted apart.
    let r = sphere_flips(&[[0, 2, 1]], &p, ExpectedOrientation::CounterClockwise);
    assert_eq!(r.zero_area, 1);
    assert!(!on_unit_sphere(&[[1.0, 0.0, 1e-3]], 1e-9).pass);
}

// ---------------------------------------------------------------- Cauchy–Riemann

/// Rotate planar points (x, y, 0) into a tilted plane of R³ (an isometry).
fn tilt(p: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let (a, b) = (0.7f64, 0.4f64);
    p.iter()
        .map(|q| {
            let (x, y) = (q[0], q[1]);
            // Rotation about the x axis by a, then about the z axis by b.
            let (y1, z1) = (y * a.cos(), y * a.sin());
            [x * b.cos() - y1 * b.sin(), x * b.sin() + y1 * b.cos(), z1 + 3.0]
        })
        .collect()
}

#[test]
fn beltrami_similarity_zero_stretch_one_third() {
    let (p, t, _) = grid(5, 0.25);
    let p3 = tilt(&p);
    // Similarity z ↦ (1.5 + 0.8i) z + (2 − i) of the plane coordinates.
    let sim: Vec<[f64; 2]> = p.iter().map(|q| [1.5 * q[0] - 0.8 * q[1] + 2.0, 0.8 * q[0] + 1.5 * q[1] - 1.0]).collect();
    let r = beltrami(&t, &p3, &sim);
    assert!(r.max_abs_mu < 1e-13, "{}", r.max_abs_mu);
    assert!(r.check(1e-12).pass);
    let h = angle_distortion_histogram(&t, &p3, &sim, 10).unwrap();
    assert!(h.max < 1e-12 && h.mean <= h.max);
    assert_eq!((h.counts.iter().sum::<usize>(), h.n_corners, h.n_skipped), (3 * t.len(), 3 * t.len(), 0));
    // Stretch (x, y) ↦ (2x, y): |μ| = 1/3 on every face, K = 2.
    let st: Vec<[f64; 2]> = p.iter().map(|q| [2.0 * q[0], q[1]]).collect();
    let r = beltrami(&t, &p3, &st);
    for f in &r.faces {
        assert!((f.unwrap().abs_mu - 1.0 / 3.0).abs() < 1e-14);
    }
    assert!((r.max_dilatation - 2.0).abs() < 1e-12);
    assert!(!r.check(1e-3).pass);
    let h = angle_distortion_histogram(&t, &p3, &st, 10).unwrap();
    assert!(h.max > 0.1);
    assert_eq!(h.counts.iter().sum::<usize>(), 3 * t.len());
}

#[test]
fn beltrami_of_z_squared_is_first_order_small() {
    let zsq = |n: usize| {
        let (p, t, _) = grid(n, 0.0);
        let a = 0.1;
        let p: Vec<[f64; 3]> = p.iter().map(|q| [1.0 + a * q[0], 1.0 + a * q[1], 0.0]).collect();
        let uv: Vec<[f64; 2]> = p.iter().map(|q| [q[0] * q[0] - q[1] * q[1], 2.0 * q[0] * q[1]]).collect();
        beltrami(&t, &p, &uv)
    };
    let (m8, m16) = (zsq(8).max_abs_mu, zsq(16).max_abs_mu);
    assert!(m8 < 1e-2 && m8 > 1e-5, "{m8}");
    let ratio = m8 / m16;
    assert!((1.8..2.2).contains(&ratio), "first-order convergence, ratio {ratio}");
}

#[test]
fn beltrami_flags_flipped_and_degenerate_images() {
    let p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let r = beltrami(&[[0, 1, 2]], &p, &[[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]);
    assert!(r.faces[0].unwrap().abs_mu > 1.0);
    assert_eq!(r.orientation_reversing, 1);
    let r = beltrami(&[[0, 1, 2]], &p, &[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]);
    assert!((r.faces[0].unwrap().abs_mu - 1.0).abs() < 1e-15);
    assert!(!r.check(0.5).pass);
    // A degenerate source face has no μ and fails the check.
    let q = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
    let r = beltrami(&[[0, 1, 2]], &q, &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    assert_eq!(r.undefined_faces, vec![0]);
    assert!(!r.check(10.0).pass);
}

// ---------------------------------------------------------------- Gauss–Bonnet

#[test]
fn gauss_bonnet_platonic_and_planar() {
    let (p, t) = octahedron();
    let r = gauss_bonnet_positions(&p, &t, 1e-12);
    assert!(r.check().pass, "{:?}", r.check());
    assert_eq!(r.euler_characteristic, 2);
    assert!(r.curvature.iter().all(|k| (k - 2.0 * PI / 3.0).abs() < 1e-14));
    let (p, t) = icosahedron();
    let r = gauss_bonnet_positions(&p, &t, 1e-12);
    assert!(r.check().pass);
    assert!(r.curvature.iter().all(|k| (k - PI / 3.0).abs() < 1e-14));
    // Planar jittered grid: a disk, K = 0 inside, π/2 at the four corners.
    let (p, t, interior) = grid(7, 0.3);
    let r = gauss_bonnet_positions(&p, &t, 1e-12);
    assert!(r.check().pass);
    assert_eq!(r.euler_characteristic, 1);
    for (i, k) in r.curvature.iter().enumerate() {
        let corner = [0, 7, 8 * 7, 8 * 8 - 1].contains(&i);
        let expect = if corner { PI / 2.0 } else { 0.0 };
        assert!((k - expect).abs() < 1e-13, "vertex {i}: {k}");
        assert_eq!(r.is_boundary[i], !interior[i]);
    }
}

#[test]
fn gauss_bonnet_detects_perturbed_angles_and_curvature() {
    let (_, t) = octahedron();
    let mut angles = vec![[PI / 3.0; 3]; t.len()];
    assert!(gauss_bonnet_angles(&t, &angles, 0.0, 1e-12).check().pass);
    angles[5][1] += 1e-6;
    let r = gauss_bonnet_angles(&t, &angles, 0.0, 1e-9);
    assert!(!r.check().pass);
    assert!((r.residual - 1e-6).abs() < 1e-12);
    let k = vec![2.0 * PI / 3.0; 6];
    assert!(gauss_bonnet_total(&t, &k, 0.0, 1e-12).pass);
    let mut k2 = k.clone();
    k2[2] += 1e-7;
    assert!(!gauss_bonnet_total(&t, &k2, 0.0, 1e-9).pass);
    assert!(curvature_error(&k, &k, 0.0).pass);
    let c = curvature_error(&k2, &k, 1e-9);
    assert!(!c.pass && (c.value - 1e-7).abs() < 1e-12);
    // Invalid lengths are named, not NaN.
    let mut fl = face_lengths_from_positions(&octahedron().0, &t).unwrap();
    fl[4] = [1.0, 1.0, 2.0];
    let r = gauss_bonnet(&t, &fl, 0.0, 1e-9);
    assert_eq!(r.invalid_faces, vec![4]);
    assert!(!r.check().pass);
}

#[test]
fn hyperbolic_and_spherical_gauss_bonnet() {
    // Equilateral hyperbolic triangle with angle θ: cosh l = cos θ / (1 − cos θ).
    let theta = PI / 4.0;
    let l = (theta.cos() / (1.0 - theta.cos())).acosh();
    let th = hyperbolic_angles([l; 3]).unwrap();
    assert!(th.iter().all(|a| (a - theta).abs() < 1e-14), "{th:?}");
    let (_, t) = octahedron();
    let r = gauss_bonnet(&t, &[[l; 3]; 8], -1.0, 1e-12);
    assert!(r.check().pass, "{:?}", r.check());
    assert!((r.area.unwrap() - 8.0 * (PI - 3.0 * theta)).abs() < 1e-12);
    assert!((r.total_curvature - 6.0 * (2.0 * PI - 4.0 * theta)).abs() < 1e-12);
    // A genus-2 closed mesh (eight.off) with all faces hyperbolic equilateral (angle π/5).
    let (_, t8) = read_mesh("eight.off");
    let th5 = PI / 5.0;
    let l5 = (th5.cos() / (1.0 - th5.cos())).acosh();
    let r = gauss_bonnet(&t8, &vec![[l5; 3]; t8.len()], -1.0, 1e-9);
    assert_eq!(r.euler_characteristic, -2);
    assert!(r.check().pass, "{:?}", r.check());
    // The wrong background term is detected.
    assert!(!gauss_bonnet_total(&t8, &r.curvature, 0.0, 1e-6).pass);
    assert!(gauss_bonnet_total(&t8, &r.curvature, r.lambda_area, 1e-9).pass);
    // Spherical octahedron: sides π/2, right angles, K = 0, area 4π.
    let r = gauss_bonnet(&t, &[[PI / 2.0; 3]; 8], 1.0, 1e-12);
    assert!(r.check().pass);
    assert!((r.area.unwrap() - 4.0 * PI).abs() < 1e-12);
    assert!(r.curvature.iter().all(|k| k.abs() < 1e-14));
}

#[test]
fn gauss_bonnet_on_real_meshes() {
    for (name, chi) in [("sphere.off", 2), ("torus.off", 0), ("face.off", 1), ("eight.off", -2)] {
        let (p, t) = read_mesh(name);
        let r = gauss_bonnet_positions(&p, &t, 1e-9);
        assert_eq!(r.euler_characteristic, chi);
        assert!(r.check().pass, "{name}: {:?}", r.check());
    }
}

// ---------------------------------------------------------------- Laplacian

/// Cotangent Laplacian built here from positions with cot = (u·v)/|u×v|.
fn hand_cotan(p: &[[f64; 3]], t: &[[u32; 3]]) -> Vec<(usize, usize, f64)> {
    let mut trip = Vec::new();
    for f in t {
        for k in 0..3 {
            let (o, i, j) = (f[k] as usize, f[(k + 1) % 3] as usize, f[(k + 2) % 3] as usize);
            let u = [p[i][0] - p[o][0], p[i][1] - p[o][1]];
            let v = [p[j][0] - p[o][0], p[j][1] - p[o][1]];
            let cot = (u[0] * v[0] + u[1] * v[1]) / (u[0] * v[1] - u[1] * v[0]).abs();
            let w = 0.5 * cot;
            trip.extend_from_slice(&[(i, j, -w), (j, i, -w), (i, i, w), (j, j, w)]);
        }
    }
    trip
}

#[test]
fn laplacian_checks_pass_and_catch_perturbations() {
    let (p, t, interior) = grid(6, 0.3);
    let n = p.len();
    let trip = hand_cotan(&p, &t);
    let l = SparseMatrix::from_triplets(n, n, &trip).unwrap();
    let fl = face_lengths_from_positions(&p, &t).unwrap();
    assert!(symmetry(&l, 1e-14).pass);
    assert!(zero_row_sums(&l, 1e-13).pass);
    assert!(reproduces_linear(&l, &p, &interior, 1e-13).pass);
    assert!(matches_cotangent(&l, &t, &fl, 1e-12).pass);
    // Linear precision fails at boundary vertices (so the mask matters).
    assert!(!reproduces_linear(&l, &p, &vec![true; n], 1e-6).pass);
    // Perturb one off-diagonal entry.
    let (i, j) = (8, 9);
    let mut bad = trip.clone();
    bad.push((i, j, 1e-6));
    let lb = SparseMatrix::from_triplets(n, n, &bad).unwrap();
    let s = symmetry(&lb, 1e-9);
    assert!(!s.pass && (s.value - 1e-6).abs() < 1e-12);
    assert!(!zero_row_sums(&lb, 1e-9).pass);
    // A symmetric, row-sum-preserving perturbation is caught by linear precision and by
    // the comparison with the crate's own cotangent weights.
    let mut bad = trip.clone();
    bad.extend_from_slice(&[(i, j, 1e-3), (j, i, 1e-3), (i, i, -1e-3), (j, j, -1e-3)]);
    let lb = SparseMatrix::from_triplets(n, n, &bad).unwrap();
    assert!(symmetry(&lb, 1e-14).pass && zero_row_sums(&lb, 1e-13).pass);
    assert!(!reproduces_linear(&lb, &p, &interior, 1e-9).pass);
    assert!(!matches_cotangent(&lb, &t, &fl, 1e-9).pass);
    // CSC input gives the same matrix.
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (&(r, c), &v) in &l.entries {
        cols[c].push((r, v));
    }
    let mut col_ptr = vec![0];
    let (mut rows, mut vals) = (Vec::new(), Vec::new());
    for c in &cols {
        for &(r, v) in c {
            rows.push(r);
            vals.push(v);
        }
        col_ptr.push(rows.len());
    }
    assert_eq!(SparseMatrix::from_csc(n, n, &col_ptr, &rows, &vals).unwrap(), l);
    assert!(SparseMatrix::from_triplets(3, 3, &[(3, 0, 1.0)]).is_err());
}

// ---------------------------------------------------------------- forms

/// A flat n×n torus: faces, the edge list (orientation alternating by index parity), the form
/// dx (unwrapped increments) and per-face lengths of the flat metric.
type Torus = (Vec<[u32; 3]>, Vec<[u32; 2]>, Vec<f64>, Vec<[f64; 3]>);

fn flat_torus(n: usize) -> Torus {
    let id = |i: usize, j: usize| ((i % n) + n * (j % n)) as u32;
    let h = 1.0 / n as f64;
    let mut t = Vec::new();
    let mut dx: BTreeMap<(u32, u32), f64> = BTreeMap::new();
    let mut fl = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let cell = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            for tri in [[0usize, 1, 2], [0, 2, 3]] {
                let c: Vec<(usize, usize)> = tri.iter().map(|&k| cell[k]).collect();
                t.push([id(c[0].0, c[0].1), id(c[1].0, c[1].1), id(c[2].0, c[2].1)]);
                for k in 0..3 {
                    let (a, b) = (c[k], c[(k + 1) % 3]);
                    dx.insert((id(a.0, a.1), id(b.0, b.1)), (b.0 as f64 - a.0 as f64) * h);
                }
                let len = |a: (usize, usize), b: (usize, usize)| {
                    ((a.0 as f64 - b.0 as f64).powi(2) + (a.1 as f64 - b.1 as f64).powi(2)).sqrt() * h
                };
                fl.push([len(c[1], c[2]), len(c[2], c[0]), len(c[0], c[1])]);
            }
        }
    }
    let mut edges = Vec::new();
    let mut omega = Vec::new();
    for (&(a, b), &w) in &dx {
        if a < b {
            if (edges.len() % 2) == 0 {
                edges.push([a, b]);
                omega.push(w);
            } else {
                edges.push([b, a]);
                omega.push(-w);
            }
        }
    }
    (t, edges, omega, fl)
}

#[test]
fn forms_closed_harmonic_periods_on_flat_torus() {
    let n = 6;
    let (t, edges, omega, fl) = flat_torus(n);
    assert_eq!(edges.len(), 3 * n * n);
    assert!(closedness(&t, &edges, &omega, 1e-15).pass);
    assert!(harmonicity(&t, &edges, &omega, &fl, None, 1e-13).pass);
    let row: Vec<u32> = (0..n as u32).collect();
    let col: Vec<u32> = (0..n as u32).map(|j| j * n as u32).collect();
    assert!((period(&row, &edges, &omega).unwrap() - 1.0).abs() < 1e-14);
    assert!(period(&col, &edges, &omega).unwrap().abs() < 1e-15);
    assert!(period_check(&row, &edges, &omega, 1.0, 1e-12).pass);
    assert!(!period_check(&row, &edges, &omega, 0.0, 1e-12).pass);
    // Plant a defect on one edge: closedness and harmonicity both catch it.
    let mut bad = omega.clone();
    bad[7] += 1e-4;
    let c = closedness(&t, &edges, &bad, 1e-9);
    assert!(!c.pass && (c.value - 1e-4).abs() < 1e-12);
    assert!(!harmonicity(&t, &edges, &bad, &fl, None, 1e-9).pass);
    // A missing edge is named.
    let c = closedness(&t, &edges[1..], &omega[1..], 1e-9);
    assert!(!c.pass && c.detail.contains("not in the edge list"));
}

#[test]
fn exact_forms_are_closed_and_harmonic_only_when_f_is() {
    let (p, t, interior) = grid(8, 0.25);
    let mut edges = Vec::new();
    for f in &t {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if !edges.contains(&[a, b]) && !edges.contains(&[b, a]) {
                edges.push([a, b]);
            }
        }
    }
    let d = |f: &dyn Fn([f64; 3]) -> f64| -> Vec<f64> {
        edges.iter().map(|e| f(p[e[1] as usize]) - f(p[e[0] as usize])).collect()
    };
    // d(any f) is closed.
    let g = d(&|q| (3.0 * q[0]).sin() * q[1] + q[0] * q[0]);
    assert!(closedness(&t, &edges, &g, 1e-14).pass);
    // d(x + 2y) is harmonic at interior vertices; d(x²) is not.
    let lin = d(&|q| q[0] + 2.0 * q[1]);
    assert!(harmonicity_positions(&t, &edges, &lin, &p, Some(&interior), 1e-13).pass);
    assert!(harmonicity_positions(&t, &edges, &lin, &p, None, 1e-13).pass);
    let quad = d(&|q| q[0] * q[0]);
    assert!(!harmonicity_positions(&t, &edges, &quad, &p, None, 1e-6).pass);
    // On the regular grid (h = 1/8, diagonal weights cot 90° = 0, axis weights 1) the
    // codifferential of d(x²) is (x+h)² + (x−h)² − 2x² = 2h² at every interior vertex.
    let (pg, tg, ig) = grid(8, 0.0);
    let mut eg = Vec::new();
    for f in &tg {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if !eg.contains(&[a, b]) && !eg.contains(&[b, a]) {
                eg.push([a, b]);
            }
        }
    }
    let qg: Vec<f64> = eg.iter().map(|e| pg[e[1] as usize][0].powi(2) - pg[e[0] as usize][0].powi(2)).collect();
    let fl = face_lengths_from_positions(&pg, &tg).unwrap();
    let delta = codifferential(&tg, &eg, &qg, &fl).unwrap();
    for i in 0..pg.len() {
        if ig[i] {
            assert!((delta[i] - 2.0 / 64.0).abs() < 1e-14, "vertex {i}: {}", delta[i]);
        }
    }
    // A rotation field (−y, x) integrated along edges is not closed.
    let rot: Vec<f64> = edges
        .iter()
        .map(|e| {
            let (a, b) = (p[e[0] as usize], p[e[1] as usize]);
            let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            -m[1] * (b[0] - a[0]) + m[0] * (b[1] - a[1])
        })
        .collect();
    assert!(!closedness(&t, &edges, &rot, 1e-6).pass);
}

// ---------------------------------------------------------------- Fuchsian

type C = (f64, f64);
fn cm(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn mm(x: [C; 4], y: [C; 4]) -> [C; 4] {
    let add = |a: C, b: C| (a.0 + b.0, a.1 + b.1);
    [
        add(cm(x[0], y[0]), cm(x[1], y[2])),
        add(cm(x[0], y[1]), cm(x[1], y[3])),
        add(cm(x[2], y[0]), cm(x[3], y[2])),
        add(cm(x[2], y[1]), cm(x[3], y[3])),
    ]
}
fn inv(x: [C; 4]) -> [C; 4] {
    // det = 1 for the matrices built here.
    [x[3], (-x[1].0, -x[1].1), (-x[2].0, -x[2].1), x[0]]
}
fn to_m(x: [C; 4]) -> Mobius {
    x.map(|c| [c.0, c.1])
}

/// Side pairings of the regular hyperbolic octagon with angles π/4 (genus 2, canonical gluing
/// a1 b1 a1⁻¹ b1⁻¹ a2 b2 a2⁻¹ b2⁻¹): side i (midpoint direction iπ/4) → side j is
/// Rot(θ_j + π) · Translate(−2d) · Rot(−θ_i), cosh d = cot(π/8).
fn octagon_pairing(i: usize, j: usize) -> [C; 4] {
    let ch = 1.0 + 2f64.sqrt();
    let sh = (ch * ch - 1.0).sqrt();
    let rot = |t: f64| [((t / 2.0).cos(), (t / 2.0).sin()), (0.0, 0.0), (0.0, 0.0), ((t / 2.0).cos(), -(t / 2.0).sin())];
    let tr = [(ch, 0.0), (-sh, 0.0), (-sh, 0.0), (ch, 0.0)];
    let th = |k: usize| k as f64 * PI / 4.0;
    mm(mm(rot(th(j) + PI), tr), rot(-th(i)))
}

#[test]
fn fuchsian_genus_two_relation_and_hyperbolicity() {
    let a1 = octagon_pairing(2, 0);
    let b1 = inv(octagon_pairing(3, 1));
    let a2 = octagon_pairing(6, 4);
    let b2 = inv(octagon_pairing(7, 5));
    let gens = [to_m(a1), to_m(b1), to_m(a2), to_m(b2)];
    let r = relation_residual(&gens, 1e-11);
    assert!(r.pass, "{r:?}");
    assert!(generators_hyperbolic(&gens).pass);
    assert!(disk_automorphism_residual(&gens, 1e-14).pass);
    // Scaling a generator (PSL) changes nothing.
    let mut scaled = gens;
    scaled[1] = scaled[1].map(|e| [3.0 * e[0] - 2.0 * e[1], 2.0 * e[0] + 3.0 * e[1]]);
    assert!(relation_residual(&scaled, 1e-11).pass);
    // Planted: a perturbed generator breaks the relation; the wrong order too.
    let mut bad = gens;
    bad[2][1][0] += 1e-6;
    assert!(!relation_residual(&bad, 1e-9).pass);
    let swapped = [gens[0], gens[2], gens[1], gens[3]];
    assert!(!relation_residual(&swapped, 1e-3).pass);
    // Commutator of two hyperbolic matrices with different axes is not ±I; with a common
    // axis it is I.
    let d = |s: f64| [[s, 0.0], [0.0, 0.0], [0.0, 0.0], [1.0 / s, 0.0]];
    assert!(relation_residual(&[d(2.0), d(3.0)], 1e-15).pass);
    let c = word_residual(&[gens[0], d(3.0)], &[1, 2, -1, -2], 1e-3);
    assert!(!c.pass && c.value > 0.1);
    assert!(!relation_residual(&gens[..3], 1.0).pass);
}

#[test]
fn hyperbolicity_is_exact_at_trace_two() {
    let m = |t: f64| -> Mobius { [[t, 0.0], [-1.0, 0.0], [1.0, 0.0], [0.0, 0.0]] };
    assert_eq!(is_hyperbolic(&m(2.0)), Some(false)); // parabolic
    assert_eq!(is_hyperbolic(&m(next_up(2.0))), Some(true));
    assert_eq!(is_hyperbolic(&m(-next_up(2.0))), Some(true));
    assert_eq!(is_hyperbolic(&m(next_down(2.0))), Some(false)); // elliptic
    // Multiplying by i keeps the class (|tr|² and |det| scale alike).
    let mi = |t: f64| -> Mobius { [[0.0, t], [0.0, -1.0], [0.0, 1.0], [0.0, 0.0]] };
    assert_eq!(is_hyperbolic(&mi(2.0)), Some(false));
    assert_eq!(is_hyperbolic(&mi(next_up(2.0))), Some(true));
    // Singular and non-finite matrices are not hyperbolic.
    assert_eq!(is_hyperbolic(&[[3.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), Some(false));
    assert_eq!(is_hyperbolic(&[[f64::NAN, 0.0], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]), None);
    let c = generators_hyperbolic(&[m(3.0), m(2.0)]);
    assert!(!c.pass && c.value == 1.0);
}

#[test]
fn layout_consistency_octagon_and_translations() {
    // Regular octagon vertices: v_k at angle kπ/4 − π/8, cosh R = cot²(π/8).
    let big_r = ((1.0 + 2f64.sqrt()).powi(2)).acosh();
    let rad = (big_r / 2.0).tanh();
    let v = |k: usize| {
        let a = k as f64 * PI / 4.0 - PI / 8.0;
        [rad * a.cos(), rad * a.sin()]
    };
    let gens = [to_m(octagon_pairing(2, 0)), to_m(octagon_pairing(3, 1))];
    // pairing(i, j) maps side i = (v_i, v_{i+1}) to side j reversed: v_i -> v_{j+1}, v_{i+1} -> v_j.
    let copies = vec![
        CutCopy { source: v(2), image: v(1), generator: 0, inverse: false },
        CutCopy { source: v(3), image: v(0), generator: 0, inverse: false },
        CutCopy { source: v(3), image: v(2), generator: 1, inverse: false },
        CutCopy { source: v(4), image: v(1), generator: 1, inverse: false },
        CutCopy { source: v(1), image: v(2), generator: 0, inverse: true },
    ];
    let c = layout_consistency(&copies, Transformations::Disk(&gens), 1e-12);
    assert!(c.pass, "{c:?}");
    let mut bad = copies.clone();
    bad[3].image[0] += 1e-6;
    let c = layout_consistency(&bad, Transformations::Disk(&gens), 1e-9);
    assert!(!c.pass && c.value > 1e-6);
    let mut out = copies.clone();
    out[0].image = [1.0, 0.0];
    assert!(!layout_consistency(&out, Transformations::Disk(&gens), 1.0).pass);
    // E²: a square torus layout.
    let ts = [[1.0, 0.0], [0.0, 1.0]];
    let copies = vec![
        CutCopy { source: [0.0, 0.3], image: [1.0, 0.3], generator: 0, inverse: false },
        CutCopy { source: [0.7, 1.0], image: [0.7, 0.0], generator: 1, inverse: true },
    ];
    assert!(layout_consistency(&copies, Transformations::Translations(&ts), 1e-15).pass);
    assert!(!layout_consistency(&copies, Transformations::Translations(&[[1.0, 0.0], [0.0, 1.001]]), 1e-6).pass);
}

// ---------------------------------------------------------------- triangle inequality

#[test]
fn triangle_inequality_one_ulp_from_the_boundary() {
    let h = next_up(0.5);
    // 0.5 + next_up(0.5) = 1 + 2⁻⁵³ exactly, which rounds to 1 in f64: naive f64 says
    // "1 < 1" is false, the exact decision says valid.
    assert!(1.0 >= 0.5 + h);
    assert!(triangle_valid([1.0, 0.5, h], Geometry::Euclidean));
    assert!(triangle_valid([h, 1.0, 0.5], Geometry::Hyperbolic));
    assert!(!triangle_valid([1.0, 0.5, 0.5], Geometry::Euclidean));
    assert!(!triangle_valid([1.0, 0.5, next_down(0.5)], Geometry::Euclidean));
    assert!(!triangle_valid([next_up(1.0), 0.5, h], Geometry::Euclidean));
    assert!(!triangle_valid([0.0, 1.0, 1.0], Geometry::Euclidean));
    assert!(!triangle_valid([f64::NAN, 1.0, 1.0], Geometry::Euclidean));
    let r = triangle_inequality(&[[1.0, 0.5, h], [1.0, 0.5, 0.5], [3.0, 4.0, 5.0]], Geometry::Euclidean);
    assert_eq!(r.violating, vec![1]);
    assert!(!r.check().pass);
}

#[test]
fn spherical_perimeter_decided_against_mpfr_pi() {
    use rug::float::Constant;
    use rug::Float;
    let prec = 4000;
    let two_pi = Float::with_val(prec, Constant::Pi) * 2u32;
    // Lengths whose sum is within an ulp or two of 2π, from both sides.
    let a = 2.0 * PI / 3.0;
    let mut n_valid = 0;
    let mut n_invalid = 0;
    for x in [next_down(next_down(a)), next_down(a), a, next_up(a), next_up(next_up(a))] {
        for y in [next_down(a), a, next_up(a)] {
            let z = a;
            let p = Float::with_val(prec, x) + Float::with_val(prec, y) + Float::with_val(prec, z);
            let expect = p < two_pi;
            assert_eq!(triangle_valid([x, y, z], Geometry::Spherical), expect, "{x} {y} {z}");
            if expect { n_valid += 1 } else { n_invalid += 1 }
        }
    }
    assert!(n_valid > 0 && n_invalid > 0, "both sides of 2π exercised");
    // Two sides f64(π) ≈ π − 1.2e-16 and a tiny third side: perimeters within ~1e-32 of 2π.
    let c0 = Float::with_val(prec, &two_pi - Float::with_val(prec, 2.0 * PI)).to_f64();
    let mut sides = [0usize; 2];
    for c in [next_down(c0), c0, next_up(c0)] {
        let p = Float::with_val(prec, PI) * 2u32 + Float::with_val(prec, c);
        let expect = p < two_pi;
        assert_eq!(triangle_valid([PI, PI, c], Geometry::Spherical), expect, "c = {c:e}");
        assert!(triangle_valid([PI, PI, c], Geometry::Euclidean));
        sides[expect as usize] += 1;
    }
    assert!(sides[0] > 0 && sides[1] > 0);
    // The rational enclosure contains π and narrows as promised.
    let (lo, hi) = pi_enclosure(64);
    let pi = Float::with_val(prec, Constant::Pi);
    let big = |x: &num_bigint::BigInt| Float::with_val(prec, rug::Integer::from_str_radix(&x.to_str_radix(16), 16).unwrap());
    let lo_f = big(lo.numer()) / big(lo.denom());
    let hi_f = big(hi.numer()) / big(hi.denom());
    assert!(lo_f < pi && pi < hi_f);
    let width = Float::with_val(prec, &hi_f - &lo_f);
    assert!(width < Float::with_val(prec, 1e-90));
    // Spherical also requires the ordinary inequalities.
    assert!(!triangle_valid([1.0, 1.0, 2.5], Geometry::Spherical));
    assert!(triangle_valid([1.0, 1.0, 1.5], Geometry::Spherical));
}

// ---------------------------------------------------------------- harmonic measure

#[test]
fn probability_vectors() {
    assert!(probability_vector(&[0.25, 0.25, 0.5], 1e-15).pass);
    assert!(probability_vector(&[0.1; 10], 1e-15).pass);
    let c = probability_vector(&[0.6, 0.5, -0.1], 1e-12);
    assert!(!c.pass && (c.value - 0.1).abs() < 1e-15);
    assert!(!probability_vector(&[0.5, 0.49], 1e-3).pass);
    assert!(!probability_vector(&[f64::NAN, 1.0], 1.0).pass);
    assert!(sums_to(&[1.0, 2.0, 3.5], 6.5, 0.0).pass);
    assert!(!sums_to(&[1.0, 2.0], 3.1, 1e-3).pass);
}

// ---------------------------------------------------------------- periods (holomorphic forms)

/// A flat 3 × 3 grid torus (unit squares split along one diagonal), vertex (i, j) = 3i + j,
/// with its edge list and the closed forms dx, dy (edge values = coordinate differences).
fn grid_torus() -> (Vec<[u32; 3]>, Vec<[u32; 2]>, Vec<f64>, Vec<f64>) {
    let n = 3u32;
    let v = |i: u32, j: u32| (i % n) * n + (j % n);
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            tris.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
            tris.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
        }
    }
    let mut edges = Vec::new();
    let (mut dx, mut dy) = (Vec::new(), Vec::new());
    for i in 0..n {
        for j in 0..n {
            for (di, dj) in [(1u32, 0u32), (0, 1), (1, 1)] {
                edges.push([v(i, j), v(i + di, j + dj)]);
                dx.push(di as f64);
                dy.push(dj as f64);
            }
        }
    }
    (tris, edges, dx, dy)
}

#[test]
fn periods_wedge_conjugation_and_lattice_on_a_flat_grid_torus() {
    use verify::periods::*;
    let (tris, edges, dx, dy) = grid_torus();
    // ∫dx∧dy = area of the flat torus 3 × 3 = 9; antisymmetric
    let w = wedge(&tris, &edges, &dx, &dy).unwrap();
    assert!((w - 9.0).abs() < 1e-12, "{w}");
    assert!((wedge(&tris, &edges, &dy, &dx).unwrap() + 9.0).abs() < 1e-12);
    // ⋆dx = dy, ⋆dy = −dx on the flat torus: C = [[0, 1], [−1, 0]], C² = −I exactly
    let lengths: Vec<[f64; 3]> = tris
        .iter()
        .enumerate()
        .map(|(f, _)| if f % 2 == 0 { [1.0, 2f64.sqrt(), 1.0] } else { [1.0, 1.0, 2f64.sqrt()] })
        .collect();
    let minus_dx: Vec<f64> = dx.iter().map(|x| -x).collect();
    let forms = vec![dx.clone(), dy.clone()];
    let r = conjugation(&tris, &edges, &lengths, &forms, &[dy.clone(), minus_dx.clone()]);
    assert!(r.input_error.is_none(), "{r:?}");
    assert!(r.defining_check(1e-12).pass && r.square_check(1e-12).pass, "{r:?}");
    // a wrong conjugate (⋆dx = 2 dy) breaks Eq. 3.14
    let twice: Vec<f64> = dy.iter().map(|x| 2.0 * x).collect();
    assert!(!conjugation(&tris, &edges, &lengths, &forms, &[twice, minus_dx]).defining_check(1e-9).pass);
    // periods along the loop (0,0) → (1,0) → (2,0) → (0,0): ∮dx = 3, ∮dy = 0
    let lp = vec![vec![0u32, 3, 6]];
    let p = loop_periods(&lp, &edges, &forms).unwrap();
    assert!((p[0][0] - 3.0).abs() < 1e-15 && p[1][0].abs() < 1e-15);
    assert!(loop_periods(&[vec![0u32, 4, 5]], &edges, &forms).is_err(), "4 -> 5 -> 0: 5 -> 0 is not an edge");
    // a lattice of copies: vertex 0 laid out at 0 and at 3 + 3i (periods 3, 3i)
    let copies = [0u32, 1, 0];
    let uv = [[0.0, 0.0], [1.0, 0.0], [3.0, 3.0]];
    assert!(lattice_check(&copies, &uv, [[3.0, 0.0], [0.0, 3.0]], 1e-9).pass);
    assert!(!lattice_check(&copies, &[[0.0, 0.0], [1.0, 0.0], [3.0, 2.9]], [[3.0, 0.0], [0.0, 3.0]], 1e-9).pass);
    assert!(!lattice_check(&copies, &uv, [[3.0, 0.0], [6.0, 0.0]], 1e-9).pass, "degenerate lattice");
    // the closed torus is not a disk; one triangle is
    assert!(!disk_check(&tris, 0.0).pass);
    assert!(disk_check(&[[0, 1, 2]], 0.0).pass);
}

#[test]
fn period_matrix_checkers_on_small_matrices() {
    use verify::periods::*;
    assert_eq!(dense_solve(&[vec![2.0, 1.0], vec![1.0, 3.0]], &[3.0, 5.0]).map(|x| x.iter().map(|v| (v * 1e9).round() / 1e9).collect::<Vec<_>>()), Some(vec![0.8, 1.4]));
    assert!(dense_solve(&[vec![1.0, 2.0], vec![2.0, 4.0]], &[1.0, 1.0]).is_none());
    assert!(positive_definite_check(&[vec![2.0, 1.0], vec![1.0, 2.0]], 10.0).pass);
    assert!(!positive_definite_check(&[vec![1.0, 2.0], vec![2.0, 1.0]], 10.0).pass);
    assert!(!positive_definite_check(&[vec![1.0, 0.5], vec![0.4, 1.0]], 10.0).pass, "not symmetric");
    // modular reduction: 3.25 + 2i → 0.25 + 2i by T^-3
    assert!(modular_reduction_check([3.25, 2.0], [0.25, 2.0], [[1, -3], [0, 1]], 1e-12).pass);
    assert!(!modular_reduction_check([3.25, 2.0], [0.25, 2.0], [[1, -2], [0, 1]], 1e-12).pass);
    assert!(!modular_reduction_check([3.25, 2.0], [0.25, 2.0], [[2, -3], [0, 1]], 1e-12).pass, "det 2");
    // CSC residual
    let (cp, ri, va) = ([0usize, 2, 4], [0usize, 1, 0, 1], [2.0, 1.0, 1.0, 3.0]);
    let (x, b) = ([1.0, 1.0], [3.0, 4.0]);
    assert!(linear_residual_check(2, &cp, &ri, &va, &[(&x, &b)], 1e-15).pass);
    assert!(!linear_residual_check(2, &cp, &ri, &va, &[(&[1.0, 1.1], &b)], 1e-6).pass);
    assert!(!linear_residual_check(2, &cp, &[0, 5, 0, 1], &va, &[(&x, &b)], 1e-6).pass, "row out of range");
}

/// Scale invariance of the Euclidean checks (fuzz findings): a valid metric with subnormal or
/// huge lengths has exactly the angles and |μ| statistics of the same metric near unit size.
#[test]
fn euclidean_checks_are_scale_invariant_down_to_subnormal_and_up_to_huge_lengths() {
    use verify::cauchy_riemann::beltrami_lengths;
    use verify::gauss_bonnet::euclidean_angles;
    // few-bit lengths, so the scaled copies are exact even as subnormals
    let l = [0.75, 0.875, 1.125];
    let th = euclidean_angles(l).unwrap();
    for s in [2f64.powi(-1000), 2f64.powi(-1060), 2f64.powi(1000)] {
        let t = euclidean_angles([l[0] * s, l[1] * s, l[2] * s]).unwrap();
        for k in 0..3 {
            assert!((t[k] - th[k]).abs() < 1e-14, "scale {s:e}: {t:?} vs {th:?}");
        }
    }
    // a square of two triangles mapped by a 1.3 stretch: mean |mu| and h do not depend on scale
    let tris = [[0u32, 1, 2], [0, 2, 3]];
    let uv = [[0.0, 0.0], [1.3, 0.0], [1.3, 1.0], [0.0, 1.0]];
    let fl = |s: f64| vec![[s, s * 2f64.sqrt(), s], [s, s, s * 2f64.sqrt()]];
    let base = beltrami_lengths(&tris, &fl(1.0), &uv);
    for s in [1e-300, 1e300] {
        let r = beltrami_lengths(&tris, &fl(s), &uv);
        assert!(r.area_weighted_mean_abs_mu.is_finite() && r.mesh_size.is_finite(), "scale {s:e}");
        assert!((r.mesh_size - base.mesh_size).abs() < 1e-12 * base.mesh_size, "scale {s:e}: h {} vs {}", r.mesh_size, base.mesh_size);
        let c = r.conformality_check(4.0);
        assert!(c.tolerance.is_finite() && c.value.is_finite(), "{c:?}");
    }
}

/// `deck_rotation` from verify: translations have angle 0; a planted rotation by 0.3 rad is
/// measured exactly and fails a 1e-8 tolerance; a matrix that is not a Euclidean motion fails.
#[test]
fn euclidean_rotation_of_deck_transformations() {
    use verify::fuchsian::euclidean_rotation;
    let translation = [[1.0, 0.0], [0.7, -0.2], [0.0, 0.0], [1.0, 0.0]];
    let c = euclidean_rotation(&[translation, [[1.0, 0.0], [0.0, 1.5], [0.0, 0.0], [1.0, 0.0]]], 1e-8);
    assert!(c.pass && c.value == 0.0, "{c:?}");
    let (s, co) = 0.3f64.sin_cos();
    let rotated = [[co, s], [0.1, 0.0], [0.0, 0.0], [1.0, 0.0]];
    let c = euclidean_rotation(&[translation, rotated], 1e-8);
    assert!(!c.pass && (c.value - 0.3).abs() < 1e-15, "{c:?}");
    let mobius = [[1.0, 0.0], [0.0, 0.0], [0.5, 0.0], [1.0, 0.0]];
    let c = euclidean_rotation(&[mobius], 1e-8);
    assert!(!c.pass && c.value == verify::UNBOUNDED, "{c:?}");
}

/// `beltrami_lengths_with_ratios` returns exactly `beltrami_lengths` and
/// `corner_angle_ratios_lengths` of the same map (one angle evaluation for both), also on
/// bad input; planted: the ratios of another map differ.
#[test]
fn beltrami_with_ratios_is_the_two_calls() {
    use verify::cauchy_riemann::{beltrami_lengths, beltrami_lengths_with_ratios, corner_angle_ratios_lengths};
    let (p, t, _) = grid(9, 0.3);
    let fl = face_lengths_from_positions(&p, &t).unwrap();
    let uv: Vec<[f64; 2]> = p.iter().map(|q| [q[0] + 0.2 * q[1] * q[1], q[1] - 0.1 * q[0]]).collect();
    let (b, r) = beltrami_lengths_with_ratios(&t, &fl, &uv);
    assert_eq!(b, beltrami_lengths(&t, &fl, &uv));
    let bits = |r: &Vec<Option<[f64; 3]>>| r.iter().map(|x| x.map(|y| y.map(f64::to_bits))).collect::<Vec<_>>();
    let direct = corner_angle_ratios_lengths(&t, &fl, &uv).unwrap();
    assert_eq!(bits(r.as_ref().unwrap()), bits(&direct));
    let other: Vec<[f64; 2]> = uv.iter().map(|q| [q[0] * 1.3, q[1]]).collect();
    assert_ne!(bits(&beltrami_lengths_with_ratios(&t, &fl, &other).1.unwrap()), bits(&direct));
    // bad input: the same error report and the same error
    let short = &uv[..uv.len() - 1];
    let (b, r) = beltrami_lengths_with_ratios(&t, &fl, short);
    assert_eq!(b, beltrami_lengths(&t, &fl, short));
    assert_eq!(r, corner_angle_ratios_lengths(&t, &fl, short));
    assert!(r.is_err() && b.input_error.is_some());
}

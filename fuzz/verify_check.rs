//! What the `verify` fuzz target does with its input, shared with `tests/fuzz_corpus.rs`
//! (which replays `fuzz/corpus/verify/` through [`check_verify`] under plain `cargo test`).
//!
//! Input bytes give a small surface (`fuzz_input::decode_surface`: valid, perturbed or
//! degenerate), optionally with corrupted connectivity (an out-of-range index, a repeated
//! vertex, a reversed, duplicated or dropped face), and a "map" of it: planar UVs (the
//! positions' projection, a similarity of it, a reflection, or arbitrary values including
//! exactly collinear grid points, huge, tiny, non-finite and raw `f64` bit patterns), points
//! for the sphere checks, and per-face lengths (induced, perturbed, or arbitrary including 0,
//! negative and non-finite). Every checker of the `verify` crate that the reports and
//! `conformal verify` use runs on them, and must not panic, must return checks per
//! `fuzz_input::check_ok` (no NaN, no infinity, `UNBOUNDED` only failing), and must agree with
//! the library, which it imports nothing of:
//!
//! * `mesh::mesh_summary`: counts; each problem names existing elements and is true; the
//!   non-finite, out-of-range and repeated-vertex problems are exactly those the input has;
//!   a mesh without problems builds the library's `HalfEdgeMesh` with the same χ;
//! * `flips::flip_report` / `sphere_flips`: the classes partition the faces; each valid face
//!   is classified by the same sign as the library's exact `orient2d` / `orient3d`; a
//!   reflection swaps flipped and positive faces exactly;
//! * `cauchy_riemann::beltrami`: consistent statistics (mean, p95 ≤ max; the worst face
//!   attains the max; reversed faces are those with `|μ| > 1`); a similarity of a flat mesh
//!   has `|μ| ≤ 1e-7` on its well-shaped counter-clockwise faces;
//! * `gauss_bonnet::gauss_bonnet`: on a manifold mesh whose faces all have valid angles the
//!   residual is ≤ 1e-9·(F + 1) in E², H² and S² (the theorem holds exactly for any
//!   valid metric);
//! * `triangle_inequality::triangle_inequality`: each face's decision equals the library's
//!   certified `hyperbolic::cosine_law::triangle_inequality`, in E², H² and S².
#![allow(dead_code)]

#[path = "fuzz_input.rs"]
pub mod fuzz_input;

use conformal::exact::Sign as LibSign;
use conformal::hyperbolic::cosine_law::{self, Geometry as LibGeometry};
use conformal::HalfEdgeMesh;
use fuzz_input::{
    check_ok, decode_surface, known, Bytes, Shape, KNOWN_GAUSS_BONNET_EXTREME_RATIO,
};
use verify::exact::Sign;
use verify::flips::{flip_report, sphere_flips, ExpectedOrientation, FlipReport};
use verify::mesh::{mesh_summary, MeshProblem};
use verify::triangle_inequality::Geometry;

/// A coordinate from one byte: mostly small grid values (exact degeneracies), sometimes
/// specials or a raw bit pattern.
fn coordinate(b: &mut Bytes) -> f64 {
    let x = b.u8();
    match x {
        0xF0 => f64::NAN,
        0xF1 => f64::INFINITY,
        0xF2 => -1e300,
        0xF3 => -0.0,
        0xF4 => f64::MAX,
        0xF5 => f64::MIN_POSITIVE,
        0xF6 => 5e-324,
        0xF7..=0xFF => {
            let mut raw = [0u8; 8];
            for r in raw.iter_mut() {
                *r = b.u8();
            }
            f64::from_bits(u64::from_le_bytes(raw))
        }
        _ => (x as f64 - 120.0) / 4.0,
    }
}

fn lib_sign(s: LibSign) -> Sign {
    match s {
        LibSign::Positive => Sign::Positive,
        LibSign::Negative => Sign::Negative,
        LibSign::Zero => Sign::Zero,
    }
}

/// The classes of a flip report partition the faces, each list matches its count, and each
/// valid face's class follows `signs` (the library's exact signs, `None` = invalid face).
pub fn flips_agree(r: &FlipReport, signs: &[Option<Sign>], outward: Sign) {
    let nf = signs.len();
    assert_eq!(r.n_faces, nf);
    assert_eq!(r.positive + r.flipped + r.zero_area + r.invalid, nf, "{}: classes do not partition the faces", r.name);
    assert_eq!(r.flipped_faces.len(), r.flipped);
    assert_eq!(r.zero_area_faces.len(), r.zero_area);
    assert_eq!(r.invalid_faces.len(), r.invalid);
    assert!((0.0..=1.0).contains(&r.flipped_area_ratio), "{}: flipped area ratio {}", r.name, r.flipped_area_ratio);
    let reference = if r.reference == Sign::Positive { outward } else { outward.reversed() };
    let mut class = vec![0u8; nf];
    for &f in &r.flipped_faces {
        class[f] = 1;
    }
    for &f in &r.zero_area_faces {
        class[f] = 2;
    }
    for &f in &r.invalid_faces {
        class[f] = 3;
    }
    for (f, s) in signs.iter().enumerate() {
        let expected = match s {
            None => 3,
            Some(Sign::Zero) => 2,
            Some(s) if *s == reference => 0,
            Some(_) => 1,
        };
        assert_eq!(class[f], expected, "{}: face {f} classified {} but the library's exact sign is {s:?}", r.name, class[f]);
    }
    let c = r.check();
    check_ok(&c);
    assert_eq!(c.value, (r.flipped + r.zero_area + r.invalid) as f64);
    assert_eq!(c.pass, r.flipped + r.zero_area + r.invalid == 0);
}

pub fn planar_signs(tris: &[[u32; 3]], uv: &[[f64; 2]]) -> Vec<Option<Sign>> {
    tris.iter()
        .map(|t| {
            let p: Option<Vec<[f64; 2]>> = t.iter().map(|&v| uv.get(v as usize).copied()).collect();
            let p = p?;
            conformal::exact::orient2d_checked(p[0], p[1], p[2]).map(lib_sign)
        })
        .collect()
}

fn sphere_signs(tris: &[[u32; 3]], pts: &[[f64; 3]]) -> Vec<Option<Sign>> {
    tris.iter()
        .map(|t| {
            let p: Option<Vec<[f64; 3]>> = t.iter().map(|&v| pts.get(v as usize).copied()).collect();
            let p = p?;
            // the library's orient3d is Shewchuk's (positive when d is below the face), verify's
            // is its negative
            conformal::exact::orient3d_checked(p[0], p[1], p[2], [0.0; 3]).map(|s| lib_sign(s).reversed())
        })
        .collect()
}

fn check_mesh_summary(pos: &[[f64; 3]], tris: &[[u32; 3]]) {
    let s = mesh_summary(pos, tris);
    let (nv, nf) = (pos.len(), tris.len());
    assert_eq!((s.n_vertices, s.n_faces), (nv, nf));
    let mut non_finite = Vec::new();
    let mut out_of_range = Vec::new();
    let mut repeated = Vec::new();
    for p in &s.problems {
        assert!(!p.to_string().is_empty());
        match p {
            MeshProblem::IndexOutOfRange { face, corner, vertex } => {
                assert!(*face < nf && *corner < 3 && tris[*face][*corner] == *vertex && *vertex as usize >= nv, "{p}");
                out_of_range.push((*face, *corner));
            }
            MeshProblem::NonFiniteCoordinate { vertex } => {
                assert!(*vertex < nv && !pos[*vertex].iter().all(|x| x.is_finite()), "{p}");
                non_finite.push(*vertex);
            }
            MeshProblem::RepeatedVertex { face, vertex } => {
                let t = tris[*face];
                assert!(t.iter().filter(|&&v| v == *vertex).count() >= 2, "{p}");
                repeated.push(*face);
            }
            MeshProblem::DuplicateFace { face, first } => {
                assert!(first < face && *face < nf, "{p}");
                let (mut a, mut b) = (tris[*face], tris[*first]);
                a.sort_unstable();
                b.sort_unstable();
                assert_eq!(a, b, "{p}");
            }
            MeshProblem::NonManifoldEdge { a, b, faces } => {
                assert!(faces.len() > 2, "{p}");
                for &f in faces {
                    assert!(tris[f].contains(a) && tris[f].contains(b), "{p}");
                }
            }
            MeshProblem::InconsistentOrientation { tail, head, faces } => {
                for &f in faces {
                    let t = tris[f];
                    assert!((0..3).any(|k| t[k] == *tail && t[(k + 1) % 3] == *head), "{p}");
                }
            }
            MeshProblem::NonManifoldVertex { vertex, fans } => {
                assert!((*vertex as usize) < nv && *fans > 1, "{p}");
            }
        }
    }
    let expect_nf: Vec<usize> = (0..nv).filter(|&v| !pos[v].iter().all(|x| x.is_finite())).collect();
    assert_eq!(non_finite, expect_nf, "non-finite vertices reported exactly");
    let expect_oor: Vec<(usize, usize)> =
        (0..nf).flat_map(|f| (0..3).map(move |k| (f, k))).filter(|&(f, k)| tris[f][k] as usize >= nv).collect();
    assert_eq!(out_of_range, expect_oor, "out-of-range indices reported exactly");
    let expect_rep: Vec<usize> = (0..nf).filter(|&f| {
        let t = tris[f];
        t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
    }).collect();
    assert_eq!(repeated, expect_rep, "repeated-vertex faces reported exactly");
    let c = s.check();
    check_ok(&c);
    assert_eq!(c.value, s.problems.len() as f64);
    // cross-check with the library: a mesh verify finds clean builds a half-edge mesh with
    // the same Euler characteristic
    if s.problems.is_empty() && nf > 0 {
        let m = conformal::Mesh::new(pos.to_vec(), tris.to_vec()).expect("verify-clean mesh refused by Mesh::new");
        match HalfEdgeMesh::new(&m) {
            Ok(h) => assert_eq!(h.euler_characteristic(), s.euler_characteristic, "chi: library vs verify"),
            Err(e) => panic!("verify finds no problem but HalfEdgeMesh::new refuses: {e}"),
        }
    }
}

fn check_beltrami(tris: &[[u32; 3]], pos: &[[f64; 3]], uv: &[[f64; 2]], similarity: bool) {
    let r = verify::cauchy_riemann::beltrami(tris, pos, uv);
    check_ok(&r.check(0.999));
    check_ok(&r.conformality_check(2.0));
    check_ok(&r.p95_check(6.0));
    if r.input_error.is_some() {
        return;
    }
    assert_eq!(r.faces.len(), tris.len());
    let mut max = 0.0f64;
    let mut undefined = Vec::new();
    let mut reversed = 0;
    for (f, fb) in r.faces.iter().enumerate() {
        match fb {
            None => undefined.push(f),
            Some(b) => {
                assert!(b.abs_mu.is_finite() && b.abs_mu >= 0.0, "face {f}: |mu| = {}", b.abs_mu);
                max = max.max(b.abs_mu);
                if b.abs_mu > 1.0 {
                    reversed += 1;
                }
            }
        }
    }
    assert_eq!(r.undefined_faces, undefined, "undefined faces");
    assert_eq!(r.orientation_reversing, reversed, "faces with |mu| > 1");
    assert_eq!(r.max_abs_mu, max, "max |mu|");
    for (what, x) in [("mean", r.mean_abs_mu), ("area-weighted mean", r.area_weighted_mean_abs_mu)] {
        assert!(x.is_finite() && x >= 0.0, "beltrami {what} = {x}");
    }
    for (what, x) in [
        ("p95", r.p95_abs_mu),
        ("mesh size", r.mesh_size),
        ("max K", r.max_dilatation),
        ("max |ln angle ratio|", r.max_abs_log_angle_ratio),
    ] {
        assert!(x.is_finite() && x >= 0.0, "beltrami {what} = {x}");
    }
    let slack = 1e-12 * (1.0 + max);
    assert!(r.mean_abs_mu <= max + slack && r.area_weighted_mean_abs_mu <= max + slack,
        "mean {} / weighted {} above max {max}", r.mean_abs_mu, r.area_weighted_mean_abs_mu);
    assert!(r.p95_abs_mu <= max + slack, "p95 {} above max {max}", r.p95_abs_mu);
    if let Some(w) = r.worst_face {
        assert_eq!(r.faces[w].map(|b| b.abs_mu), Some(max), "worst face {w}");
    }
    if similarity {
        // a similarity of a flat mesh is conformal: |mu| ~ rounding on well-shaped faces
        let extent = pos.iter().flatten().filter(|x| x.is_finite()).fold(0.0f64, |m, x| m.max(x.abs()));
        for (f, t) in tris.iter().enumerate() {
            let p = t.map(|v| pos[v as usize]);
            let e = |i: usize, j: usize| ((p[i][0] - p[j][0]).powi(2) + (p[i][1] - p[j][1]).powi(2)).sqrt();
            let longest = e(0, 1).max(e(1, 2)).max(e(2, 0));
            // signed: a face that is clockwise in the plane (coarse generated annuli have some)
            // is mapped orientation-reversing by the identity of the plane, |mu| = infinity
            let area = 0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]));
            // large enough that rounding at the mesh's scale (uv relative error 1e-16 of the
            // extent) moves |mu| by at most ~1e-9
            let shaped = longest > 1e-100 && longest < 1e100 && longest >= 1e-4 * extent && area > 1e-3 * longest * longest;
            if shaped {
                let mu = r.faces[f].map(|b| b.abs_mu);
                assert!(mu.is_some_and(|m| m <= 1e-7), "similarity: face {f} has |mu| {mu:?}");
            }
        }
    }
}

fn check_gauss_bonnet(tris: &[[u32; 3]], fl: &[[f64; 3]], lambda: f64, manifold: bool) {
    let tol = 1e-9 * (tris.len() as f64 + 1.0);
    let r = verify::gauss_bonnet::gauss_bonnet(tris, fl, lambda, tol);
    check_ok(&r.check());
    assert!(!r.residual.is_nan() && !r.total_curvature.is_nan() && !r.lambda_area.is_nan());
    assert!(r.curvature.iter().all(|k| k.is_finite()), "non-finite curvature");
    if manifold && r.input_error.is_none() && r.invalid_faces.is_empty() && r.nonmanifold_edges == 0 {
        let msg = || format!("Gauss-Bonnet fails on a valid metric (lambda {lambda}): residual {} > {tol}", r.residual);
        let ratio = fl.iter().any(|l| {
            let (lo, hi) = (l[0].min(l[1]).min(l[2]), l[0].max(l[1]).max(l[2]));
            lo < hi * 2f64.powi(-1000)
        });
        // fixed for E² (mantissa/exponent half-angle tangents); still tolerated in H²/S²,
        // where the lengths are rescaled by sqrt|lambda| and the cosine laws' sinh / sin
        // overflow for such lengths (not yet seen failing)
        if ratio && lambda != 0.0 {
            known(KNOWN_GAUSS_BONNET_EXTREME_RATIO, r.residual <= tol, msg);
            return;
        }
        assert!(r.residual <= tol, "{}", msg());
        let total = verify::gauss_bonnet::gauss_bonnet_total(tris, &r.curvature, r.lambda_area, tol);
        check_ok(&total);
        assert!(total.pass, "gauss_bonnet_total disagrees: {total:?}");
    }
}

fn check_triangle_inequality(fl: &[[f64; 3]]) {
    for (g, lg) in [
        (Geometry::Euclidean, LibGeometry::Euclidean),
        (Geometry::Hyperbolic, LibGeometry::Hyperbolic),
        (Geometry::Spherical, LibGeometry::Spherical),
    ] {
        let r = verify::triangle_inequality::triangle_inequality(fl, g);
        check_ok(&r.check());
        assert!(r.undecided.is_empty(), "{g:?}: undecided faces {:?}", r.undecided);
        assert!(r.min_relative_margin.is_finite(), "{g:?}: min relative margin {}", r.min_relative_margin);
        for (f, &l) in fl.iter().enumerate() {
            let lib = cosine_law::triangle_inequality(lg, l);
            let ver = !r.violating.contains(&f);
            assert_eq!(ver, lib, "{g:?}: face {f} lengths {l:?}: verify says {ver}, the library says {lib}");
            assert_eq!(verify::triangle_inequality::triangle_valid(l, g), lib, "{g:?}: triangle_valid on {l:?}");
        }
    }
}

/// The fuzz body (layout: shape, connectivity-defect byte, map-mode byte, lengths-mode byte,
/// the surface of `fuzz_input::decode_surface`, then the map's and lengths' bytes).
pub fn check_verify(data: &[u8]) {
    let mut b = Bytes::new(data);
    let shape = Shape::ALL[b.below(Shape::ALL.len())];
    let conn = b.u8();
    let map_mode = b.u8();
    let len_mode = b.u8();
    let Some(surface) = decode_surface(&mut b, shape) else { return };
    let pos = surface.mesh.positions().to_vec();
    let mut tris = surface.mesh.triangles().to_vec();
    let nv = pos.len();
    // connectivity defects
    let manifold_input = conn & 7 == 0;
    if !manifold_input && !tris.is_empty() {
        let f = b.below(tris.len());
        match conn & 7 {
            1 => tris[f][b.below(3)] = nv as u32 + b.u8() as u32,
            2 => tris[f][1] = tris[f][0],
            3 => tris[f].swap(0, 1),
            4 => {
                let t = tris[f];
                tris.push(t);
            }
            5 => {
                tris.remove(f);
            }
            6 => {
                let t = tris[f];
                tris.push([t[1], t[0], t[2]]);
            }
            _ => tris[f][2] = b.below(nv) as u32,
        }
    }
    check_mesh_summary(&pos, &tris);
    let manifold = conformal::Mesh::new(pos.clone(), tris.clone()).is_ok_and(|m| HalfEdgeMesh::new(&m).is_ok());

    // a planar map
    let flat = pos.iter().all(|p| p[2] == 0.0);
    let (uv, similarity): (Vec<[f64; 2]>, bool) = match map_mode & 3 {
        0 => (pos.iter().map(|p| [p[0], p[1]]).collect(), flat),
        1 => {
            let (s, a) = (0.5 + 4.0 * b.fraction(), 6.3 * b.fraction());
            let (c, d) = (s * a.cos(), s * a.sin());
            // a translation at the mesh's own scale (a unit one would round a 1e-20 mesh away)
            let extent = pos.iter().flatten().filter(|x| x.is_finite()).fold(0.0f64, |m, x| m.max(x.abs()));
            let (tx, ty) = (extent * b.unit(), extent * b.unit());
            (pos.iter().map(|p| [c * p[0] - d * p[1] + tx, d * p[0] + c * p[1] + ty]).collect(), flat)
        }
        2 => (pos.iter().map(|p| [-p[0], p[1]]).collect(), false),
        _ => ((0..nv).map(|_| [coordinate(&mut b), coordinate(&mut b)]).collect(), false),
    };
    let signs = planar_signs(&tris, &uv);
    for expected in [ExpectedOrientation::CounterClockwise, ExpectedOrientation::Majority] {
        flips_agree(&flip_report(&tris, &uv, expected), &signs, Sign::Positive);
    }
    // a reflection swaps the flipped and the positive faces exactly
    let mirrored: Vec<[f64; 2]> = uv.iter().map(|p| [-p[0], p[1]]).collect();
    let (r1, r2) = (
        flip_report(&tris, &uv, ExpectedOrientation::CounterClockwise),
        flip_report(&tris, &mirrored, ExpectedOrientation::CounterClockwise),
    );
    assert_eq!((r1.positive, r1.flipped, r1.zero_area, r1.invalid), (r2.flipped, r2.positive, r2.zero_area, r2.invalid), "reflection");
    check_beltrami(&tris, &pos, &uv, similarity);

    // points for the sphere checks: the positions (centred, optionally normalised) or the
    // arbitrary UVs lifted
    let pts: Vec<[f64; 3]> = if map_mode & 16 == 0 {
        let n = nv.max(1) as f64;
        let c = [0, 1, 2].map(|k| pos.iter().map(|p| p[k]).sum::<f64>() / n);
        pos.iter()
            .map(|p| {
                let q = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
                let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                if map_mode & 32 != 0 && r > 0.0 {
                    q.map(|x| x / r)
                } else {
                    q
                }
            })
            .collect()
    } else {
        uv.iter().map(|p| [p[0], p[1], coordinate(&mut b)]).collect()
    };
    let ssigns = sphere_signs(&tris, &pts);
    for expected in [ExpectedOrientation::CounterClockwise, ExpectedOrientation::Majority] {
        flips_agree(&sphere_flips(&tris, &pts, expected), &ssigns, Sign::Negative);
    }
    check_ok(&verify::flips::on_unit_sphere(&pts, 1e-12));

    // per-face lengths
    let mut fl: Vec<[f64; 3]> = match verify::lengths::face_lengths_from_positions(&pos, &tris) {
        Ok(fl) => fl,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            // out-of-range faces: lengths of the others only
            tris.iter()
                .map(|t| {
                    let p: Option<Vec<[f64; 3]>> = t.iter().map(|&v| pos.get(v as usize).copied()).collect();
                    match p {
                        Some(p) => [0, 1, 2].map(|k| verify::lengths::distance(p[(k + 1) % 3], p[(k + 2) % 3])),
                        None => [1.0; 3],
                    }
                })
                .collect()
        }
    };
    // keep the metric consistent per edge unless perturbed per face
    match len_mode & 3 {
        0 => {}
        1 => {
            let s = [1e-300, 1e-8, 0.1, 3.0, 1e8, 1e300][b.below(6)];
            for l in fl.iter_mut() {
                *l = l.map(|x| x * s);
            }
        }
        2 => {
            let amp = 0.5 * b.fraction();
            for l in fl.iter_mut() {
                for x in l.iter_mut() {
                    *x *= 1.0 + amp * b.unit();
                }
            }
        }
        _ => {
            for l in fl.iter_mut() {
                for x in l.iter_mut() {
                    if b.u8() & 3 == 0 {
                        *x = coordinate(&mut b);
                    }
                }
            }
        }
    }
    // Gauss–Bonnet needs one length per edge: per-face perturbations break that, so the
    // theorem is asserted only for the unperturbed or uniformly scaled metric
    let consistent = len_mode & 3 < 2 && manifold;
    let lambda = [0.0, -1.0, 1.0][(len_mode >> 2) as usize % 3];
    check_gauss_bonnet(&tris, &fl, lambda, consistent);
    check_triangle_inequality(&fl);
}

//! What the `flatten` fuzz target does with its input, shared with `tests/fuzz_corpus.rs`
//! (which replays `fuzz/corpus/flatten/` through [`check_flatten`] under plain `cargo test`).
//!
//! Input bytes choose one of the library entry points behind `conformal flatten` (disk,
//! sphere, torus, rect on a disk, rect on a cylinder, annulus, slit), a surface of the
//! matching topology (one input in sixteen gets an arbitrary one, to exercise the topology
//! errors) perturbed and made degenerate by `fuzz_input::decode_surface`, and the map's
//! options (weights, fallback, `allow_flips`, boundary spacing, corners, outer boundary).
//! The map must return either
//!
//! * `Ok` with finite numbers everywhere (UVs, sphere points, moduli, quality, the report per
//!   `fuzz_input::report_ok`) and the invariants the map promises: no flipped or zero-area face
//!   (counted again by `verify::flips`, which must agree with the map's own count) unless
//!   flips were allowed; disk boundary on the unit circle; sphere points on the unit sphere;
//!   quadrilateral corners at `(0,0), (1,0), (1,h), (0,h)`; a reduced torus modulus in the
//!   fundamental domain, equal to its `SL(2, ℤ)` matrix applied to the unreduced one; a
//!   positive finite module. Failing checks in an `Ok` are accepted for now (printed by the
//!   corpus replay; a finding with `CONFORMAL_FUZZ_STRICT=1`);
//! * or a typed error with a message, whose report (for `CheckFailed`) passes `report_ok`
//!   and names at least one failed check.
//!
//! A panic, a NaN or an infinity is a finding.
#![allow(dead_code)]

#[path = "fuzz_input.rs"]
pub mod fuzz_input;

use conformal::maps::harmonic::{disk_harmonic_map, BoundarySpacing, DiskMap, DiskMapOptions, PlanarQuality};
use conformal::report::Report;
use conformal::maps::holomorphic::{torus_map, HolomorphicParams};
use conformal::maps::quadrilateral::{quadrilateral_map, quarter_corners, QuadOptions};
use conformal::maps::slit;
use conformal::maps::spherical::{spherical_conformal_map, SphereOptions};
use conformal::maps::weights::WeightKind;
use conformal::maps::MapError;
use conformal::{HalfEdgeMesh, VertexId};
pub use fuzz_input::Outcome;
use fuzz_input::{decode_surface, finite_points, ok_outcome, report_ok, Bytes, Shape};
use verify::flips::{flip_report, sphere_flips, ExpectedOrientation};

/// The entry points of `conformal flatten --method ...`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// `maps::harmonic::disk_harmonic_map` (`--method disk`).
    Disk,
    /// `maps::spherical::spherical_conformal_map` (`--method sphere`).
    Sphere,
    /// `maps::holomorphic::torus_map` (`--method torus`).
    Torus,
    /// `maps::quadrilateral::quadrilateral_map` (`--method rect` on a disk).
    RectQuad,
    /// `maps::slit::rectangle_map` (`--method rect` on a cylinder).
    RectCylinder,
    /// `maps::slit::annulus_map` (`--method annulus`).
    Annulus,
    /// `maps::slit::slit_map` (`--method slit`).
    Slit,
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 7] =
        [Method::Disk, Method::Sphere, Method::Torus, Method::RectQuad, Method::RectCylinder, Method::Annulus, Method::Slit];

    fn shape(self, k: u8) -> Shape {
        match self {
            Method::Disk | Method::RectQuad => Shape::Disk,
            Method::Sphere => Shape::Sphere,
            Method::Torus => Shape::Torus,
            Method::RectCylinder | Method::Annulus => {
                if k & 1 == 0 {
                    Shape::Cylinder
                } else {
                    Shape::Annulus
                }
            }
            Method::Slit => [Shape::Holes, Shape::Annulus, Shape::Cylinder][k as usize % 3],
        }
    }
}

const WEIGHTS: [WeightKind; 4] = [WeightKind::Cotangent, WeightKind::IntrinsicDelaunay, WeightKind::MeanValue, WeightKind::Tutte];

/// The typed-error contract: a message; a `CheckFailed` carries a finite report with a failed
/// check; numbers in the error are not NaN.
pub fn error_outcome(e: &MapError) -> Outcome {
    assert!(!e.to_string().is_empty(), "empty error message: {e:?}");
    match e {
        MapError::CheckFailed(f) => {
            report_ok(&f.report);
            assert!(!f.failed().is_empty(), "CheckFailed without a failed check");
        }
        MapError::NotConverged { residual, .. } => assert!(!residual.is_nan(), "NotConverged with a NaN residual"),
        MapError::Flipped { faces } => assert!(*faces > 0, "Flipped with 0 faces"),
        _ => {}
    }
    // the variant name (no exhaustive match, so that new variants keep this compiling)
    let debug = format!("{e:?}");
    let name = debug.split(|c: char| !c.is_alphanumeric()).next().unwrap_or("").to_string();
    Outcome::Error(name)
}

/// Planar quality: finite numbers (`max_beltrami` may be verify's `UNBOUNDED` for degenerate
/// faces), and flip counts equal to the independent exact count of `verify::flips`.
fn planar_quality_ok(triangles: &[[u32; 3]], uv: &[[f64; 2]], q: &PlanarQuality) {
    for (what, x) in [
        ("max_beltrami", q.max_beltrami),
        ("mean_beltrami", q.mean_beltrami),
        ("area_weighted_beltrami", q.area_weighted_beltrami),
        ("max_angle_distortion", q.max_angle_distortion),
        ("mean_angle_distortion", q.mean_angle_distortion),
        ("harmonic_energy", q.harmonic_energy),
        ("image_area", q.image_area),
    ] {
        assert!(x.is_finite(), "quality {what} is {x}");
    }
    let f = flip_report(triangles, uv, ExpectedOrientation::CounterClockwise);
    assert_eq!(f.invalid, 0, "verify finds invalid faces in a returned map: {:?}", f.invalid_faces);
    assert_eq!(f.flipped, q.flipped_faces, "flipped faces: verify {} vs map {}", f.flipped, q.flipped_faces);
    assert_eq!(f.zero_area, q.zero_area_faces, "zero-area faces: verify {} vs map {}", f.zero_area, q.zero_area_faces);
}

fn disk(he: &HalfEdgeMesh, l: &conformal::metric::EdgeLengths, opt: u8) -> Outcome {
    let mut o = DiskMapOptions {
        weights: WEIGHTS[(opt & 3) as usize],
        spacing: if opt & 32 != 0 { BoundarySpacing::Uniform } else { BoundarySpacing::ArcLength },
        allow_flips: opt & 8 != 0,
        ..Default::default()
    };
    if opt & 4 != 0 {
        o.fallback.clear();
    }
    match disk_harmonic_map(he, l, &o) {
        Ok((d, rep)) => disk_ok(he, &d, &rep, o.allow_flips),
        Err(e) => error_outcome(&e),
    }
}

/// The contract of a returned disk map (see the module doc); public for the planted-defect
/// tests of `tests/fuzz_corpus.rs`.
pub fn disk_ok(he: &HalfEdgeMesh, d: &DiskMap, rep: &Report, allow_flips: bool) -> Outcome {
    assert_eq!(d.uv.len(), he.n_vertices());
    finite_points("disk uv", &d.uv);
    planar_quality_ok(he.triangles(), &d.uv, &d.quality);
    if !allow_flips {
        assert_eq!(d.quality.flipped_faces + d.quality.zero_area_faces, 0, "disk map returned with flips");
    }
    let lp = he.boundary_loops().first().expect("a disk map of a surface without boundary");
    assert_eq!(d.boundary.len(), lp.len(), "boundary loop length");
    for v in &d.boundary {
        let p = d.uv[v.idx()];
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
        assert!((r - 1.0).abs() <= 1e-12, "boundary vertex {v} at radius {r}");
    }
    assert_eq!(d.attempts.last().map(|a| a.weights), Some(d.weights));
    ok_outcome(rep)
}

fn sphere(he: &HalfEdgeMesh, l: &conformal::metric::EdgeLengths, opt: u8) -> Outcome {
    let o = SphereOptions {
        weights: WEIGHTS[(opt & 3) as usize],
        fallback: opt & 4 == 0,
        allow_flips: opt & 8 != 0,
        max_flow_steps: [200, 0, 3, 50][((opt >> 5) & 3) as usize],
        ..Default::default()
    };
    match spherical_conformal_map(he, l, &o) {
        Ok((s, rep)) => {
            assert_eq!(s.points.len(), he.n_vertices());
            finite_points("sphere points", &s.points);
            let q = &s.quality;
            for (what, x) in [
                ("max_beltrami", q.max_beltrami),
                ("mean_beltrami", q.mean_beltrami),
                ("max_angle_distortion", q.max_angle_distortion),
                ("harmonic_energy", q.harmonic_energy),
                ("image_area", q.image_area),
                ("mass_center", q.mass_center),
                ("tangential_residual", q.tangential_residual),
                ("unit_error", q.unit_error),
            ] {
                assert!(x.is_finite(), "sphere quality {what} is {x}");
            }
            let f = sphere_flips(he.triangles(), &s.points, ExpectedOrientation::CounterClockwise);
            assert_eq!(f.invalid, 0);
            assert_eq!(f.flipped, q.flipped_faces, "sphere flips: verify {} vs map {}", f.flipped, q.flipped_faces);
            assert_eq!(f.zero_area, q.zero_area_faces, "sphere zero faces: verify {} vs map {}", f.zero_area, q.zero_area_faces);
            if !o.allow_flips {
                assert_eq!(q.flipped_faces + q.zero_area_faces, 0, "sphere map returned with flips");
            }
            for (i, p) in s.points.iter().enumerate() {
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                assert!((r - 1.0).abs() <= 1e-9, "sphere point {i} at radius {r}");
            }
            assert!(s.puncture.idx() < he.n_faces());
            ok_outcome(&rep)
        }
        Err(e) => error_outcome(&e),
    }
}

fn torus(he: &HalfEdgeMesh, l: &conformal::metric::EdgeLengths) -> Outcome {
    match torus_map(he, l, &HolomorphicParams::default()) {
        Ok((t, rep)) => {
            assert_eq!(t.uv.len(), t.sliced.mesh.n_vertices());
            finite_points("torus uv", &t.uv);
            finite_points("tau", &[t.tau, t.tau_unreduced]);
            finite_points("periods", &t.periods);
            assert!(t.tau_unreduced[1] > 0.0, "Im tau_unreduced = {}", t.tau_unreduced[1]);
            let [x, y] = t.tau;
            assert!(y > 0.0 && x.abs() <= 0.5 + 1e-12 && x * x + y * y >= 1.0 - 1e-12, "tau {:?} not reduced", t.tau);
            let [[a, b], [c, d]] = t.reduction.map(|r| r.map(|v| v as f64));
            if a != 0.0 || b != 0.0 || c != 0.0 || d != 0.0 {
                assert_eq!(a * d - b * c, 1.0, "reduction {:?} not in SL(2, Z)", t.reduction);
                let t0 = t.tau_unreduced;
                let num = [a * t0[0] + b, a * t0[1]];
                let den = [c * t0[0] + d, c * t0[1]];
                let dd = den[0] * den[0] + den[1] * den[1];
                let z = [(num[0] * den[0] + num[1] * den[1]) / dd, (num[1] * den[0] - num[0] * den[1]) / dd];
                let err = ((z[0] - x).powi(2) + (z[1] - y).powi(2)).sqrt();
                assert!(err <= 1e-6 * (1.0 + y), "reduction {:?} takes {t0:?} to {z:?}, not {:?}", t.reduction, t.tau);
            }
            assert!(t.form_re.iter().chain(&t.form_im).all(|x| x.is_finite()), "non-finite torus form");
            ok_outcome(&rep)
        }
        Err(e) => error_outcome(&e),
    }
}

fn quad(he: &HalfEdgeMesh, l: &conformal::metric::EdgeLengths, opt: u8, param: u8, b: &mut Bytes) -> Outcome {
    let corners = if opt & 64 == 0 {
        match quarter_corners(he, l) {
            Ok(c) => c,
            Err(e) => return error_outcome(&e),
        }
    } else {
        // four boundary vertices chosen by the input, in loop order unless `param` says not
        let lp = &he.boundary_loops()[0];
        let mut pick: Vec<usize> = (0..4).map(|_| b.below(lp.len())).collect();
        if param & 1 == 0 {
            pick.sort_unstable();
        }
        let c: Vec<VertexId> = pick.iter().map(|&i| he.tail(lp[i])).collect();
        [c[0], c[1], c[2], c[3]]
    };
    let mut o = QuadOptions { weights: WEIGHTS[(opt & 3) as usize], allow_flips: opt & 8 != 0, ..Default::default() };
    if opt & 4 != 0 {
        o.fallback.clear();
    }
    match quadrilateral_map(he, l, corners, &o) {
        Ok((q, rep)) => {
            assert_eq!(q.uv.len(), he.n_vertices());
            finite_points("quad uv", &q.uv);
            planar_quality_ok(he.triangles(), &q.uv, &q.quality);
            for (what, x) in [
                ("module", q.module),
                ("module_swapped", q.module_swapped),
                ("height", q.height),
                ("reciprocal_product", q.reciprocal_product),
            ] {
                assert!(x.is_finite() && x > 0.0, "quad {what} = {x}");
            }
            assert!(q.reciprocity_error.is_finite());
            if !o.allow_flips {
                assert_eq!(q.quality.flipped_faces, 0, "quad map returned with flips");
                assert_eq!(q.quality.zero_area_faces, q.side_ears.len(), "quad map returned with zero-area faces");
            }
            let target = [[0.0, 0.0], [1.0, 0.0], [1.0, q.height], [0.0, q.height]];
            for (k, c) in q.corners.iter().enumerate() {
                let p = q.uv[c.idx()];
                let err = (p[0] - target[k][0]).abs().max((p[1] - target[k][1]).abs());
                assert!(err <= 1e-9 * (1.0 + q.height), "corner {k} (vertex {c}) at {p:?}, not {:?}", target[k]);
            }
            ok_outcome(&rep)
        }
        Err(e) => error_outcome(&e),
    }
}

fn planar(he: &HalfEdgeMesh, l: &conformal::metric::EdgeLengths, method: Method, param: u8) -> Outcome {
    let outer = if param & 2 == 0 { None } else { Some((param >> 2) as usize % 5) };
    let r = match method {
        Method::RectCylinder => slit::rectangle_map(he, l, outer),
        Method::Annulus => slit::annulus_map(he, l, outer),
        _ => slit::slit_map(he, l, outer),
    };
    match r {
        Ok((m, rep)) => {
            finite_points("planar uv", &m.uv);
            finite_points("planar z", &m.z);
            let nb = he.boundary_loops().len();
            assert!(m.outer < nb && m.inner_circle < nb, "outer {} / inner {} of {nb} loops", m.outer, m.inner_circle);
            if let Some(o) = outer {
                assert_eq!(m.outer, o, "the requested outer boundary");
            }
            match &m.sliced {
                Some(s) => assert_eq!(m.uv.len(), s.mesh.n_vertices()),
                None => assert_eq!(m.uv.len(), he.n_vertices()),
            }
            if let Some(module) = m.module {
                assert!(module.is_finite() && module > 0.0, "module {module}");
            }
            for bi in &m.boundaries {
                assert!(bi.radius.is_finite() && bi.angular_extent.is_finite() && bi.winding.is_finite(), "boundary image {bi:?}");
            }
            assert!(m.lambda.iter().chain(&m.form_re).chain(&m.form_im).all(|x| x.is_finite()));
            if method == Method::Annulus {
                // the planar annulus r <= |w| <= 1 (up to rounding)
                for (i, p) in m.uv.iter().enumerate() {
                    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                    assert!(r <= 1.0 + 1e-6, "annulus point {i} at radius {r}");
                }
            }
            ok_outcome(&rep)
        }
        Err(e) => error_outcome(&e),
    }
}

/// The fuzz body (layout: method, shape override, option byte, parameter byte, then the
/// surface of `fuzz_input::decode_surface`, then corner picks).
pub fn check_flatten(data: &[u8]) -> Outcome {
    let mut b = Bytes::new(data);
    let method = Method::ALL[b.below(Method::ALL.len())];
    let wrong = b.u8();
    let opt = b.u8();
    let param = b.u8();
    let shape = if wrong < 16 { Shape::ALL[wrong as usize % Shape::ALL.len()] } else { method.shape(wrong) };
    let Some(surface) = decode_surface(&mut b, shape) else { return Outcome::Skipped };
    let Some((he, l)) = surface.input() else { return Outcome::Skipped };
    match method {
        Method::Disk => disk(&he, &l, opt),
        Method::Sphere => sphere(&he, &l, opt),
        Method::Torus => torus(&he, &l),
        Method::RectQuad => {
            if he.boundary_loops().len() != 1 {
                // what `conformal flatten --method rect` does with other surfaces
                return planar(&he, &l, Method::RectCylinder, param);
            }
            quad(&he, &l, opt, param, &mut b)
        }
        m => planar(&he, &l, m, param),
    }
}

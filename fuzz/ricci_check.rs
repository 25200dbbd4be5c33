//! What the `ricci` fuzz target does with its input, shared with `tests/fuzz_corpus.rs`
//! (which replays `fuzz/corpus/ricci/` through [`check_ricci`] under plain `cargo test`).
//!
//! Input bytes choose a small built-in mesh, perturb its vertex positions (and optionally its
//! edge lengths) so that near-degenerate triangles appear, and choose the background
//! geometry, the packing model and the boundary condition. The Ricci flow must either return
//! a metric whose every check passes (certified triangle inequality, Gauss–Bonnet, curvature
//! error) with finite numbers everywhere, or a typed error whose message is not empty and
//! whose report (when it carries one) holds finite residuals. A panic or a NaN is a finding.
#![allow(dead_code)]

use conformal::hyperbolic::cosine_law::Geometry;
use conformal::mesh::{generate, Mesh};
use conformal::metric::EdgeLengths;
use conformal::ricci::circle_packing::PackingScheme;
use conformal::ricci::flow::{ricci_flow, BoundaryTarget, InitialScale, RicciError, RicciParams, Targets};
use conformal::ricci::uniformize::{uniformize, UniformizeError, UniformizeParams};
use conformal::HalfEdgeMesh;

/// A byte reader that yields zeros once the input is exhausted.
struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    /// A value in [−1, 1].
    fn unit(&mut self) -> f64 {
        let v = u16::from_le_bytes([self.u8(), self.u8()]);
        v as f64 / 32767.5 - 1.0
    }
}

fn base_mesh(k: u8) -> Option<Mesh> {
    match k % 6 {
        0 => generate::icosphere(0).ok(),
        1 => generate::icosphere(1).ok(),
        2 => generate::torus(1.0, 0.4, 8, 6).ok(),
        3 => generate::genus_surface(2, 8).ok(),
        4 => generate::disk(3).ok(),
        _ => generate::annulus(0.5, 1.0, 2, 10).ok(),
    }
}

fn report_finite(r: &conformal::Report) {
    assert!(r.residuals.iter().all(|x| x.is_finite()), "non-finite residual in {:?}", r.residuals);
}

fn check_error(e: &RicciError) {
    assert!(!e.to_string().is_empty(), "empty error message");
    match e {
        RicciError::Degenerate { report, faces, vertices, .. } => {
            report_finite(report);
            assert!(!faces.is_empty() || !vertices.is_empty() || !e.to_string().is_empty());
        }
        RicciError::LineSearch { report, residual, .. } | RicciError::NotConverged { report, residual, .. } => {
            report_finite(report);
            assert!(residual.is_finite(), "non-finite residual {residual}");
        }
        RicciError::CheckFailed(f) => report_finite(&f.report),
        _ => {}
    }
}

fn check_result(h: &HalfEdgeMesh, r: &conformal::ricci::flow::RicciResult, tol: f64, active: &[bool], target: &[f64]) {
    assert!(r.report.all_passed(), "a returned result failed a check: {:?}", r.report.checks);
    report_finite(&r.report);
    assert!(r.u.iter().all(|x| x.is_finite()), "non-finite u");
    assert!(r.radii.iter().all(|x| x.is_finite() && *x > 0.0), "bad radius");
    assert!(r.lengths.as_slice().iter().all(|x| x.is_finite() && *x > 0.0), "bad length");
    assert!(r.curvature.iter().all(|x| x.is_finite()), "non-finite curvature");
    assert!(r.total_area.is_finite() && r.total_area > 0.0, "bad area {}", r.total_area);
    assert_eq!(r.u.len(), h.n_vertices());
    for v in 0..h.n_vertices() {
        if active[v] {
            assert!((r.curvature[v] - target[v]).abs() < tol, "vertex {v}: curvature {} vs {}", r.curvature[v], target[v]);
        }
    }
}

/// The fuzz body.
pub fn check_ricci(data: &[u8]) {
    let mut b = Bytes { data, pos: 0 };
    // header: mesh, mode, model, selection, collapsed face, collapse exponent; then the
    // coordinate perturbations, then the length perturbations
    let Some(mesh) = base_mesh(b.u8()) else { return };
    let mode = b.u8();
    let model_byte = b.u8();
    let sel = b.u8();
    let collapse_face = b.u8();
    let collapse_exp = b.u8();
    let amplitude = [0.0, 0.05, 0.3, 1.0][(mode & 3) as usize];
    // perturb positions; optionally collapse one vertex almost onto a neighbour (needles)
    let mut pos = mesh.positions().to_vec();
    for p in pos.iter_mut() {
        for c in p.iter_mut() {
            *c += amplitude * 0.1 * b.unit();
        }
    }
    if mode & 4 != 0 && !mesh.triangles().is_empty() {
        let t = mesh.triangles()[collapse_face as usize % mesh.n_faces()];
        let (a, c) = (t[0] as usize, t[1] as usize);
        let s = 10f64.powi(-((collapse_exp % 14) as i32));
        let q = pos[c];
        for k in 0..3 {
            pos[a][k] = q[k] + s * (pos[a][k] - q[k]);
        }
    }
    let Ok(h) = HalfEdgeMesh::new(&mesh) else { return };
    let Ok(l) = EdgeLengths::from_positions(&h, &pos) else { return };
    let mut l = l.into_vec();
    if mode & 8 != 0 {
        // perturb the lengths themselves (may break the triangle inequality: a typed error)
        for x in l.iter_mut() {
            *x *= 1.0 + 0.05 * amplitude * b.unit();
        }
    }
    let Ok(l) = EdgeLengths::new_unchecked(&h, l) else { return };
    let model = [PackingScheme::InversiveDistance, PackingScheme::Thurston, PackingScheme::Tangential][(model_byte % 3) as usize];
    if sel & 1 == 0 {
        // the uniformization pipeline
        let params = UniformizeParams { model, max_iterations: 60, ..Default::default() };
        match uniformize(&h, &l, &params) {
            Ok(u) => {
                let n = h.n_vertices();
                if u.sphere.is_none() {
                    let r = &u.ricci;
                    assert!(r.report.all_passed(), "{:?}", r.report.checks);
                    report_finite(&r.report);
                    assert!(r.u.iter().chain(r.curvature.iter()).all(|x| x.is_finite()));
                    let _ = n;
                } else {
                    let r = &u.ricci;
                    assert!(r.report.all_passed());
                    assert!(r.curvature.iter().all(|x| x.is_finite()));
                }
            }
            Err(UniformizeError::Ricci(e)) => check_error(&e),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
        return;
    }
    let geometry = [Geometry::Euclidean, Geometry::Hyperbolic, Geometry::Spherical][((sel >> 1) % 3) as usize];
    let boundary = if sel & 8 != 0 { BoundaryTarget::Free } else { BoundaryTarget::GeodesicCurvature(0.0) };
    // targets: interior 0 with a free boundary, else one constant that satisfies Gauss–Bonnet
    // for a target area chosen by the input
    let targets = if boundary == BoundaryTarget::Free && !h.boundary_loops().is_empty() {
        Targets::uniform(&h, 0.0, boundary)
    } else {
        let area = 4.0 * std::f64::consts::PI * (0.1 + collapse_face as f64 / 64.0);
        let chi = h.euler_characteristic() as f64;
        let c = (2.0 * std::f64::consts::PI * chi - geometry.curvature() * area) / h.n_vertices() as f64;
        Targets::prescribed(vec![c; h.n_vertices()])
    };
    let params = RicciParams {
        geometry,
        model,
        max_iterations: 60,
        initial_scale: if sel & 16 != 0 { InitialScale::MatchTargetArea } else { InitialScale::Input },
        ..Default::default()
    };
    match ricci_flow(&h, &l, &targets, &params) {
        Ok(r) => {
            let active: Vec<bool> = targets.fixed.iter().map(|f| !f).collect();
            check_result(&h, &r, params.tol, &active, &targets.curvature);
        }
        Err(e) => check_error(&e),
    }
}

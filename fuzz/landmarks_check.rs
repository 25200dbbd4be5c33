//! What the `landmarks` fuzz target does with its input, shared with `tests/fuzz_corpus.rs`
//! (which replays `fuzz/corpus/landmarks/` through [`check_landmarks`] under plain
//! `cargo test`).
//!
//! Input: the first byte picks a small built-in mesh (icosphere, torus, disk, genus-2 surface,
//! annulus); the rest is a landmark file, read with `parse_landmark_bytes`. Asserted:
//!
//! * an error is typed, has a message, and names a line that exists in the input (`1 ..=`
//!   number of lines; never 0 for text that was read);
//! * an accepted file obeys the format's rules (checked here independently: vertices in
//!   range, consecutive ones adjacent, simple, vertex-disjoint, interior, unique names), is
//!   written back and read back to the same curves, and **cuts** without error: the cut's
//!   checks pass and its counts are re-derived here (χ − slits, boundary loops
//!   b + 2·loops + slits, vertex count V + Σ loop sizes + Σ (slit sizes − 2)), every face
//!   corner maps back to its original vertex, `pieces()` covers every face once;
//! * on small cuts with χ < 0, the hyperbolic metric either passes every check with finite
//!   numbers or is a typed error with a message.
//!
//! A panic, a NaN or a broken invariant is a finding.
#![allow(dead_code)]

use conformal::mesh::{generate, Mesh};
use conformal::metric::EdgeLengths;
use conformal::topology::landmark_cut::{cut_along_landmarks, hyperbolic_metric, HyperbolicMetricParams, LandmarkCutError};
use conformal::topology::landmarks::{format_landmarks, parse_landmark_bytes, parse_landmarks, Landmark, LandmarkError, LandmarkKind};
use conformal::{HalfEdgeMesh, VertexId};
use std::collections::HashSet;

/// The base meshes the first byte chooses from.
pub fn base_mesh(k: u8) -> Option<Mesh> {
    match k % 5 {
        0 => generate::icosphere(1).ok(),
        1 => generate::torus(1.0, 0.4, 8, 6).ok(),
        2 => generate::disk(4).ok(),
        3 => generate::genus_surface(2, 8).ok(),
        _ => generate::annulus(0.5, 1.0, 3, 12).ok(),
    }
}

fn error_line(e: &LandmarkError) -> Option<usize> {
    use LandmarkError::*;
    match e {
        Io { .. } | NoRoom { .. } => None,
        Syntax { line, .. }
        | VertexOutOfRange { line, .. }
        | NotAnEdge { line, .. }
        | SelfCrossing { line, .. }
        | Crossing { line, .. }
        | TooShort { line, .. }
        | DuplicateName { line, .. }
        | OnBoundary { line, .. }
        | KindMismatch { line, .. }
        | Unpaired { line, .. }
        | BadLength { line, .. } => Some(*line),
    }
}

/// The format's rules, re-checked without the library's validator.
pub fn obeys_rules(lms: &[Landmark], h: &HalfEdgeMesh) {
    let mut used = HashSet::new();
    let mut names = HashSet::new();
    for lm in lms {
        let n = lm.vertices.len();
        assert!(n >= 3, "line {}: {n} vertices accepted", lm.line);
        let distinct: HashSet<_> = lm.vertices.iter().collect();
        assert_eq!(distinct.len(), n, "line {}: repeated vertex accepted", lm.line);
        let m = if lm.kind == LandmarkKind::Loop { n } else { n - 1 };
        for i in 0..m {
            let (a, b) = (lm.vertices[i], lm.vertices[(i + 1) % n]);
            assert!(a.idx() < h.n_vertices() && b.idx() < h.n_vertices());
            assert!(h.neighbors(a).contains(&b), "line {}: {a} {b} not adjacent but accepted", lm.line);
        }
        for &v in &lm.vertices {
            assert!(!h.is_boundary_vertex(v), "line {}: boundary vertex {v} accepted", lm.line);
            assert!(used.insert(v), "line {}: vertex {v} shared with another curve but accepted", lm.line);
        }
        if let Some(nm) = &lm.name {
            assert!(names.insert(nm.clone()), "duplicate name {nm} accepted");
        }
    }
}

/// The fuzz body.
pub fn check_landmarks(data: &[u8]) {
    let Some((&k, text)) = data.split_first() else { return };
    let Some(mesh) = base_mesh(k) else { return };
    let Ok(h) = HalfEdgeMesh::new(&mesh) else { return };
    let n_lines = text.split(|&b| b == b'\n').count();
    let lms = match parse_landmark_bytes(text, &h) {
        Err(e) => {
            assert!(!e.to_string().is_empty(), "empty message");
            let line = error_line(&e).expect("a parse error names a line");
            assert!(line >= 1 && line <= n_lines, "error names line {line} of {n_lines}: {e}");
            return;
        }
        Ok(l) => l,
    };
    obeys_rules(&lms, &h);
    // round trip
    let written = format_landmarks(&lms).expect("accepted landmarks can be written");
    let back = parse_landmarks(&written, &h).expect("written landmarks read back");
    assert_eq!(back.len(), lms.len());
    for (a, b) in lms.iter().zip(&back) {
        assert_eq!((&a.name, a.kind, &a.vertices), (&b.name, b.kind, &b.vertices));
    }
    // the cut
    let cut = match cut_along_landmarks(&h, &lms) {
        Ok(c) => c,
        Err(e) => panic!("valid landmarks did not cut: {e}"),
    };
    assert!(cut.report.all_passed());
    let slits = lms.iter().filter(|l| l.kind == LandmarkKind::Slit).count();
    let loops = lms.len() - slits;
    assert_eq!(cut.mesh.euler_characteristic(), h.euler_characteristic() - slits as i64);
    assert_eq!(cut.mesh.boundary_loops().len(), h.boundary_loops().len() + 2 * loops + slits);
    let extra: usize = lms.iter().map(|l| if l.kind == LandmarkKind::Loop { l.vertices.len() } else { l.vertices.len() - 2 }).sum();
    assert_eq!(cut.mesh.n_vertices(), h.n_vertices() + extra);
    for (f, t) in cut.triangles.iter().enumerate() {
        let o = h.triangles()[f];
        for c in 0..3 {
            assert_eq!(cut.to_original[t[c] as usize], VertexId(o[c]));
        }
    }
    let pieces = cut.pieces().expect("pieces");
    assert_eq!(pieces.len(), cut.components);
    assert_eq!(pieces.iter().map(|p| p.faces.len()).sum::<usize>(), h.n_faces());
    // the metric, on small hyperbolic cuts
    if cut.components == 1 && cut.euler_characteristic < 0 && h.n_faces() <= 400 {
        let Ok(l) = EdgeLengths::from_positions(&h, mesh.positions()) else { return };
        let mut p = HyperbolicMetricParams::default();
        p.uniformize.max_iterations = 60;
        match hyperbolic_metric(&cut, &l, &p) {
            Ok((u, rep)) => {
                assert!(rep.all_passed(), "{:?}", rep.failed_checks());
                assert!(u.ricci.lengths.as_slice().iter().all(|x| x.is_finite() && *x > 0.0));
                assert!(rep.measurements.iter().all(|m| m.value.is_finite()));
            }
            Err(LandmarkCutError::CheckFailed(f)) => {
                assert!(!f.report.failed_checks().is_empty());
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

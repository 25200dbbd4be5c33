//! What the `register` fuzz target does with its input, shared with `tests/fuzz_corpus.rs`
//! (which replays `fuzz/corpus/register/` through [`check_register`] under plain
//! `cargo test`).
//!
//! Input bytes: `[source mesh, target mesh, method, jitter, n_curves, (curve bytes)...]`. The
//! meshes are small built-ins (disks of 2–4 rings, the target optionally bumped in z by the
//! jitter byte, an annulus, an icosphere); each landmark curve is a walk `start, len,
//! turn_1 … turn_len` over the mesh's neighbours (which may revisit a vertex, touch the
//! boundary, cross another curve or not be an edge path — the library must say so), placed
//! on the source and, with ids from the same bytes, on the target; every curve is unnamed
//! (paired by order), and the target set drops its last curve when the method byte is odd
//! (unpaired). `register` must return a `Registration` or a typed error, never panic;
//! asserted on `Ok`: one map entry per source vertex, target faces in range, barycentric
//! weights finite in [0, 1] summing to 1, finite `landmark_mismatch`, `flipped_area_ratio` in
//! [0, 1], every gating check passed; on `CheckFailed`: the carried registration has the
//! same properties except the failed checks; every error has a message.
#![allow(dead_code)]

use conformal::mesh::{generate, Mesh};
use conformal::registration::{register, Method, RegisterError, RegisterParams, Registration};
use conformal::topology::landmarks::{Landmark, LandmarkKind};
use conformal::{HalfEdgeMesh, VertexId};

/// The small meshes the first two bytes choose from.
pub fn mesh(k: u8, jitter: u8) -> Option<Mesh> {
    let m = match k % 6 {
        0 => generate::disk(2).ok()?,
        1 | 4 => generate::disk(3).ok()?,
        2 => generate::disk(4).ok()?,
        3 => generate::annulus(0.5, 1.0, 2, 10).ok()?,
        _ => generate::icosphere(1).ok()?,
    };
    if jitter == 0 || k % 6 == 3 || k % 6 == 5 {
        return Some(m);
    }
    let a = jitter as f64 / 64.0;
    let pos: Vec<[f64; 3]> = m.positions().iter().map(|p| [p[0], p[1], p[2] + a * (3.0 * p[0]).sin() * (2.0 * p[1]).cos()]).collect();
    Mesh::new(pos, m.triangles().to_vec()).ok()
}

fn curves(he: &HalfEdgeMesh, bytes: &[u8], n: usize) -> Vec<Landmark> {
    let mut out = Vec::new();
    let mut it = bytes.iter().copied();
    for k in 0..n {
        let (Some(s), Some(len)) = (it.next(), it.next()) else { break };
        let mut v = VertexId::from_idx(s as usize % he.n_vertices());
        let mut path = vec![v];
        for _ in 0..(len % 8) as usize + 2 {
            let nb = he.neighbors(v);
            let Some(t) = it.next() else { break };
            if nb.is_empty() {
                break;
            }
            v = nb[t as usize % nb.len()];
            path.push(v);
        }
        let kind = if len & 0x80 != 0 { LandmarkKind::Loop } else { LandmarkKind::Slit };
        out.push(Landmark { name: None, kind, vertices: path, line: k + 1 });
    }
    out
}

fn assert_valid(r: &Registration, src: &Mesh, tgt: &Mesh) {
    assert_eq!(r.map.len(), src.n_vertices());
    for (f, b) in r.map.target_face.iter().zip(&r.map.barycentric) {
        assert!((*f as usize) < tgt.n_faces());
        assert!(b.iter().all(|x| x.is_finite() && *x >= -1e-12 && *x <= 1.0 + 1e-12), "{b:?}");
        assert!((b[0] + b[1] + b[2] - 1.0).abs() <= 1e-9, "{b:?}");
    }
    assert!(r.landmark_mismatch.is_finite());
    assert!((0.0..=1.0).contains(&r.flipped_area_ratio));
    assert!(r.energy.iter().all(|e| e.is_finite()));
    assert_eq!(r.bijective, r.bijective && r.flipped_faces == 0);
}

/// Run one input; returns the outcome's name (`ok`, or the error variant).
pub fn check_register(data: &[u8]) -> &'static str {
    if data.len() < 5 {
        return "short";
    }
    let (Some(src), Some(tgt)) = (mesh(data[0], 0), mesh(data[1], data[3])) else { return "mesh" };
    let (Ok(hs), Ok(ht)) = (HalfEdgeMesh::new(&src), HalfEdgeMesh::new(&tgt)) else { return "mesh" };
    let n = (data[4] % 4) as usize;
    let landmarks_src = curves(&hs, &data[5..], n);
    let mut landmarks_tgt = curves(&ht, &data[5..], n);
    if data[2] % 2 == 1 {
        landmarks_tgt.pop();
    }
    let method = if data[2] % 5 == 4 { Method::Hyperbolic } else { Method::Euclidean };
    let params = RegisterParams { method, landmarks_src, landmarks_tgt, ..Default::default() };
    match register(&src, &tgt, &params) {
        Ok(r) => {
            assert!(r.report.all_passed(), "Ok with failed checks: {:?}", r.report.failed_checks());
            assert_valid(&r, &src, &tgt);
            "ok"
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            match e {
                RegisterError::CheckFailed(f) => {
                    assert!(!f.failed().is_empty());
                    let r = f.result::<Registration>().expect("a failed check carries the registration");
                    assert_valid(r, &src, &tgt);
                    "CheckFailed"
                }
                RegisterError::TopologyMismatch(_) => "TopologyMismatch",
                RegisterError::Landmark(_) => "Landmark",
                RegisterError::Unsupported { .. } => "Unsupported",
                RegisterError::Stage { .. } => "Stage",
                _ => "other",
            }
        }
    }
}

//! What the `register` fuzz target does with its input, shared with `tests/fuzz_corpus.rs`
//! (which replays `fuzz/corpus/register/` and `fuzz/regressions/register/` through
//! [`check_register`] under plain `cargo test`).
//!
//! Input bytes: `[source mesh, target mesh, flags, jitter, n_curves, (curve bytes)...]`.
//!
//! * **Meshes** (byte `% 8`): small built-ins (disks of 2, 3, 4 and 6 rings, the target
//!   optionally bumped in z by the jitter byte, an annulus, an icosphere), or (`7`) a generated
//!   landmarked pair (`registration::synthetic::landmarked_pair` of `disk(8)`, bent and
//!   stretched by the jitter byte, `1 + n_curves % 3` curves, their end points displaced by
//!   the jitter byte's high bits) whose well-formed curves reach the landmarked hyperbolic path
//!   (`registration::landmarked`); the pair is used when **both** mesh bytes are 7, and its
//!   curves are kept unless flag bit 3 replaces them by the byte curves below.
//! * **Curves**: each a walk `start, len, turn_1 … turn_len` over the mesh's neighbours (it may
//!   revisit a vertex, touch the boundary, cross another curve or not be an edge path — the
//!   library must say so), `loop` when `len`'s high bit is set, placed on the source and, with
//!   ids from the same bytes, on the target; unnamed (paired by order).
//! * **Flags**: bit 0 drops the target's last curve (unpaired); bit 1 moves one vertex of the
//!   first source curve out of range (`+ n_vertices`); bit 2 makes the second curve start on
//!   the middle vertex of the first (crossing or touching); bit 3 see meshes; bit 4 names the
//!   curves `c0, c1, …` on the source and in reverse order on the target (a permuted pairing).
//!
//! **Both methods** run on every input (the Euclidean baseline, then the hyperbolic map);
//! each must return a `Registration` or a typed error, never panic. Asserted on `Ok`: one map
//! entry per source vertex, target faces in range, barycentric weights finite in [0, 1]
//! summing to 1, cross ratios (when given) finite, the images finite, finite
//! `landmark_mismatch`, `flipped_area_ratio` in [0, 1], finite energies, `bijective` only
//! without flips, the report finite (`fuzz_input::report_ok`) with every gating check
//! passed; a hyperbolic `Ok` with landmarks has its landmarks matched
//! (`landmark_mismatch ≤ 1e-9` × the target's bounding-box diagonal) and 0 flips, since it
//! claims a certified map. On `CheckFailed`: the carried registration has the same
//! properties except the failed checks. Every error has a message.
#![allow(dead_code)]

#[path = "fuzz_input.rs"]
pub mod fuzz_input;

use conformal::mesh::{generate, Mesh};
use conformal::registration::synthetic::{landmarked_pair, PairParams};
use conformal::registration::{register, Method, RegisterError, RegisterParams, Registration};
use conformal::topology::landmarks::{Landmark, LandmarkKind};
use conformal::{HalfEdgeMesh, VertexId};

/// The small meshes the first two bytes choose from (`k % 8 == 7`: see [`pair`]).
pub fn mesh(k: u8, jitter: u8) -> Option<Mesh> {
    let m = match k % 8 {
        0 => generate::disk(2).ok()?,
        1 | 4 => generate::disk(3).ok()?,
        2 => generate::disk(4).ok()?,
        3 => generate::annulus(0.5, 1.0, 2, 10).ok()?,
        5 => generate::icosphere(1).ok()?,
        _ => generate::disk(6).ok()?,
    };
    if jitter == 0 || k % 8 == 3 || k % 8 == 5 {
        return Some(m);
    }
    let a = jitter as f64 / 64.0;
    let pos: Vec<[f64; 3]> = m.positions().iter().map(|p| [p[0], p[1], p[2] + a * (3.0 * p[0]).sin() * (2.0 * p[1]).cos()]).collect();
    Mesh::new(pos, m.triangles().to_vec()).ok()
}

/// The generated landmarked pair of `disk(8)` (the smallest built-in disk on which 3 curves fit): bend `(jitter & 15) / 8`, stretch from bits
/// 4–5, displacement from bits 6–7 (0, 0.2, 0.4, 0.6 rad).
pub fn pair(jitter: u8, curves: usize) -> Option<(Mesh, Mesh, Vec<Landmark>, Vec<Landmark>)> {
    let base = generate::disk(8).ok()?;
    let pp = PairParams {
        bend: (jitter & 15) as f64 / 8.0,
        stretch: [1.0 + ((jitter >> 4) & 3) as f64 * 0.15, 0.8],
        curves,
        displacement: (jitter >> 6) as f64 * 0.2,
    };
    let p = landmarked_pair(&base, &pp).ok()?;
    Some((p.source, p.target, p.landmarks_src, p.landmarks_tgt))
}

fn curves(he: &HalfEdgeMesh, bytes: &[u8], n: usize, cross: bool) -> Vec<Landmark> {
    let mut out: Vec<Landmark> = Vec::new();
    let mut it = bytes.iter().copied();
    for k in 0..n {
        let (Some(s), Some(len)) = (it.next(), it.next()) else { break };
        let mut v = VertexId::from_idx(s as usize % he.n_vertices());
        if cross && k == 1 {
            if let Some(first) = out.first() {
                v = first.vertices[first.vertices.len() / 2];
            }
        }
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

fn diagonal(m: &Mesh) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in m.positions() {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

/// The properties of any returned registration (module doc).
pub fn assert_valid(r: &Registration, src: &Mesh, tgt: &Mesh) {
    assert_eq!(r.map.len(), src.n_vertices());
    assert_eq!(r.map.barycentric.len(), src.n_vertices());
    for (f, b) in r.map.target_face.iter().zip(&r.map.barycentric) {
        assert!((*f as usize) < tgt.n_faces(), "target face {f} of {}", tgt.n_faces());
        assert!(b.iter().all(|x| x.is_finite() && *x >= -1e-12 && *x <= 1.0 + 1e-12), "{b:?}");
        assert!((b[0] + b[1] + b[2] - 1.0).abs() <= 1e-9, "{b:?}");
    }
    if let Some(cr) = &r.map.cross_ratio {
        assert_eq!(cr.len(), src.n_vertices());
        assert!(cr.iter().all(|z| z.re.is_finite() && z.im.is_finite()), "a cross ratio is not finite");
    }
    let image = r.map.image_positions(tgt.positions(), tgt.triangles());
    fuzz_input::finite_points("image", &image);
    assert!(r.landmark_mismatch.is_finite());
    assert!((0.0..=1.0).contains(&r.flipped_area_ratio), "{}", r.flipped_area_ratio);
    assert!(r.energy.iter().all(|e| e.is_finite()));
    assert!(!r.bijective || r.flipped_faces == 0, "bijective with {} flips", r.flipped_faces);
    fuzz_input::report_ok(&r.report);
}

fn outcome(method: Method, landmarks: bool, res: Result<Registration, RegisterError>, src: &Mesh, tgt: &Mesh) -> &'static str {
    match res {
        Ok(r) => {
            assert!(r.report.all_passed(), "{}: Ok with failed checks: {:?}", method.name(), r.report.failed_checks());
            assert_valid(&r, src, tgt);
            assert_eq!(r.method, method);
            if method == Method::Hyperbolic {
                // a certified map: no flip, landmarks matched
                assert_eq!(r.flipped_faces, 0, "hyperbolic Ok with flips");
                assert!(r.landmark_mismatch <= 1e-9 * diagonal(tgt).max(1e-300), "hyperbolic landmark mismatch {}", r.landmark_mismatch);
                if landmarks {
                    return "ok_landmarked";
                }
            }
            "ok"
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            match e {
                RegisterError::CheckFailed(f) => {
                    assert!(!f.failed().is_empty());
                    let r = f.result::<Registration>().expect("a failed check carries the registration");
                    assert_valid(r, src, tgt);
                    "CheckFailed"
                }
                RegisterError::TopologyMismatch(_) => "TopologyMismatch",
                RegisterError::Landmark(_) => "Landmark",
                RegisterError::Unsupported { .. } => "Unsupported",
                RegisterError::Stage { .. } => "Stage",
                RegisterError::Correspondence(_) => "Correspondence",
                _ => "other",
            }
        }
    }
}

/// Run one input through both methods; returns each outcome's name (`ok`, `ok_landmarked` —
/// a hyperbolic map with landmarks — or the error variant), `[euclidean, hyperbolic]`.
pub fn check_register(data: &[u8]) -> [&'static str; 2] {
    if data.len() < 5 {
        return ["short"; 2];
    }
    let flags = data[2];
    let n = (data[4] % 4) as usize;
    let generated = data[0] % 8 == 7 && data[1] % 8 == 7;
    let (src, tgt, mut landmarks_src, mut landmarks_tgt) = if generated {
        let Some(p) = pair(data[3], 1 + n % 3) else { return ["mesh"; 2] };
        p
    } else {
        let (Some(src), Some(tgt)) = (mesh(data[0], 0), mesh(data[1], data[3])) else { return ["mesh"; 2] };
        (src, tgt, Vec::new(), Vec::new())
    };
    let (Ok(hs), Ok(ht)) = (HalfEdgeMesh::new(&src), HalfEdgeMesh::new(&tgt)) else { return ["mesh"; 2] };
    if !generated || flags & 8 != 0 {
        landmarks_src = curves(&hs, &data[5..], n, flags & 4 != 0);
        landmarks_tgt = curves(&ht, &data[5..], n, flags & 4 != 0);
    }
    if flags & 1 == 1 {
        landmarks_tgt.pop();
    }
    if flags & 2 != 0 {
        if let Some(v) = landmarks_src.first_mut().and_then(|l| l.vertices.last_mut()) {
            *v = VertexId::from_idx(v.idx() + src.n_vertices());
        }
    }
    if flags & 16 != 0 {
        let k = landmarks_tgt.len();
        for (i, l) in landmarks_src.iter_mut().enumerate() {
            l.name = Some(format!("c{i}"));
        }
        for (i, l) in landmarks_tgt.iter_mut().enumerate() {
            l.name = Some(format!("c{}", k - 1 - i));
        }
    }
    let landmarks = !landmarks_src.is_empty();
    let params = RegisterParams { landmarks_src, landmarks_tgt, ..Default::default() };
    let mut out = ["", ""];
    for (i, method) in [Method::Euclidean, Method::Hyperbolic].into_iter().enumerate() {
        let p = RegisterParams { method, ..params.clone() };
        out[i] = outcome(method, landmarks, register(&src, &tgt, &p), &src, &tgt);
    }
    out
}

//! Images of the source's boundary ears in the landmarked registration
//! ([`super::landmarked`]): a boundary vertex in a single face (an "ear",
//! [`crate::topology::landmark_cut::trim_boundary_ears`]) has no place in a metric with geodesic
//! boundary, so the hyperbolic map is computed on the trimmed surfaces and each ear vertex
//! needs an image of its own. Entry: [`place_ear_images`].
//!
//! The rule: each removed source face, in reverse removal order (the faces next to the trimmed
//! surface first, so every face has at most one corner still without an image when a cascade
//! of ears was trimmed), gets for that corner the target point, among candidates near the
//! images of its other two corners, that makes the face's piecewise-linear image positively
//! oriented ([`pl_face_positive`], decided by exact `orient2d`), the nearest such candidate to
//! the Euclidean baseline's image (the former choice); when none is, the Euclidean image
//! stays and the face is counted. Candidates: the centroid and the points of weights in
//! eighths (corners, sides, interior) of every target face touching a corner of the target faces that hold the two placed images
//! (the target's own ear region included, where the target has one there) and of the
//! Euclidean image's face.
use crate::exact::{orient2d, Sign};
use crate::FaceId;

/// The piecewise-linear image orientation of a source face whose corners' images are the 3D
/// points `p` lying in the target faces `faces`: projected into each corner's target face
/// plane (orthonormal frame with that face positively oriented), the image triangle's exact
/// orientation there; the face counts as positive unless two or more corners see it
/// non-positive (the rule of `render::registration::image_flips`, which the pictures and the
/// CLI's `marked_faces` use).
pub fn pl_face_positive(p: [[f64; 3]; 3], faces: [u32; 3], target_positions: &[[f64; 3]], target_triangles: &[[u32; 3]]) -> bool {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let unit = |a: [f64; 3]| {
        let n = dot(a, a).sqrt();
        (n > 0.0 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
    };
    if p.iter().any(|q| q.iter().any(|x| !x.is_finite())) {
        return false;
    }
    let bad = faces
        .iter()
        .filter(|&&f| {
            let frame = (|| {
                let t = target_triangles.get(f as usize)?;
                let q = |k: usize| target_positions.get(t[k] as usize).copied();
                let (q0, q1, q2) = (q(0)?, q(1)?, q(2)?);
                let e1 = unit(sub(q1, q0))?;
                let n = unit(cross(sub(q1, q0), sub(q2, q0)))?;
                Some((q0, e1, cross(n, e1)))
            })();
            let Some((o, e1, e2)) = frame else { return true };
            let pr = |x: [f64; 3]| [dot(sub(x, o), e1), dot(sub(x, o), e2)];
            orient2d(pr(p[0]), pr(p[1]), pr(p[2])) != Sign::Positive
        })
        .count();
    bad < 2
}

/// What [`place_ear_images`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct EarImages {
    /// Ear vertices given a new image.
    pub placed: usize,
    /// Ear vertices left at the Euclidean image (no candidate orients their face, or a face
    /// with two or more corners without an image).
    pub kept_euclidean: usize,
    /// Removed source faces whose image is not positively oriented at the end.
    pub flipped: usize,
    /// The first of them (original source face id).
    pub first_flipped: Option<usize>,
}

fn point(b: [f64; 3], t: [u32; 3], tp: &[[f64; 3]]) -> [f64; 3] {
    [0, 1, 2].map(|i| b[0] * tp[t[0] as usize][i] + b[1] * tp[t[1] as usize][i] + b[2] * tp[t[2] as usize][i])
}

/// Give every source ear vertex an image (module doc). `has_image[v]`: source vertex `v`
/// has its hyperbolic image in (`target_face`, `bary`) (the trimmed surface's vertices); the
/// others hold the Euclidean baseline's image there on entry and are overwritten with the
/// chosen one. `removed_faces`: the trimmed source faces in removal order (original ids).
pub fn place_ear_images(
    source_triangles: &[[u32; 3]],
    removed_faces: &[FaceId],
    has_image: &[bool],
    target_face: &mut [u32],
    bary: &mut [[f64; 3]],
    target_positions: &[[f64; 3]],
    target_triangles: &[[u32; 3]],
) -> EarImages {
    let (tp, tt) = (target_positions, target_triangles);
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); tp.len()];
    for (f, t) in tt.iter().enumerate() {
        for &v in t {
            if let Some(l) = faces_of.get_mut(v as usize) {
                l.push(f as u32);
            }
        }
    }
    // candidate weights per face: the centroid and the grid of eighths (corners, side points
    // at 1/8 … 7/8, interior points): an ear whose two placed corners lie on one target side
    // needs a point close to that side (a coarser grid of corners, midpoints and centroid left
    // one face.off ear folded once the landmark vertices slide)
    let mut weights: Vec<[f64; 3]> = vec![[1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0]];
    for i in 0..=8u32 {
        for j in 0..=(8 - i) {
            weights.push([i as f64 / 8.0, j as f64 / 8.0, (8 - i - j) as f64 / 8.0]);
        }
    }
    let valid = |f: u32| (f as usize) < tt.len() && tt[f as usize].iter().all(|&v| (v as usize) < tp.len());
    let mut done: Vec<bool> = has_image.to_vec();
    let mut out = EarImages { placed: 0, kept_euclidean: 0, flipped: 0, first_flipped: None };
    for face in removed_faces.iter().rev() {
        let Some(&t) = source_triangles.get(face.idx()) else { continue };
        let open: Vec<usize> = (0..3).filter(|&k| !done.get(t[k] as usize).copied().unwrap_or(true)).collect();
        if open.len() != 1 {
            for &k in &open {
                done[t[k] as usize] = true;
                out.kept_euclidean += 1;
            }
            continue;
        }
        let k = open[0];
        let v = t[k] as usize;
        if !t.iter().all(|&w| valid(target_face[w as usize])) {
            done[v] = true;
            out.kept_euclidean += 1;
            continue;
        }
        let euclid = point(bary[v], tt[target_face[v] as usize], tp);
        // candidate faces: those touching a corner of the faces holding the two placed images,
        // and the Euclidean image's face
        let mut cand_faces: Vec<u32> = Vec::new();
        for j in 0..3 {
            let f = target_face[t[j] as usize];
            for &c in &tt[f as usize] {
                cand_faces.extend(faces_of[c as usize].iter().copied());
            }
        }
        cand_faces.sort_unstable();
        cand_faces.dedup();
        let mut best: Option<(f64, u32, [f64; 3])> = None;
        for &g in &cand_faces {
            for &b in &weights {
                let q = point(b, tt[g as usize], tp);
                let mut p = [[0.0; 3]; 3];
                let mut fs = [0u32; 3];
                for j in 0..3 {
                    if j == k {
                        p[j] = q;
                        fs[j] = g;
                    } else {
                        let w = t[j] as usize;
                        p[j] = point(bary[w], tt[target_face[w] as usize], tp);
                        fs[j] = target_face[w];
                    }
                }
                if pl_face_positive(p, fs, tp, tt) {
                    let d = (0..3).map(|i| (q[i] - euclid[i]).powi(2)).sum::<f64>();
                    if best.is_none_or(|(bd, _, _)| d < bd) {
                        best = Some((d, g, b));
                    }
                }
            }
        }
        match best {
            Some((_, g, b)) => {
                target_face[v] = g;
                bary[v] = b;
                out.placed += 1;
            }
            None => out.kept_euclidean += 1,
        }
        done[v] = true;
    }
    for face in removed_faces {
        let Some(&t) = source_triangles.get(face.idx()) else { continue };
        let ok = t.iter().all(|&w| valid(target_face[w as usize])) && {
            let p = t.map(|w| point(bary[w as usize], tt[target_face[w as usize] as usize], tp));
            pl_face_positive(p, t.map(|w| target_face[w as usize]), tp, tt)
        };
        if !ok {
            out.flipped += 1;
            out.first_flipped.get_or_insert(face.idx());
        }
    }
    out
}

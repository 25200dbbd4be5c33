//! Intrinsic edge flips of the flat faces of a hexagon mesh, for [`super`].
use super::*;
use crate::exact::{expansion, filter};

/// A hexagon-mesh face is flat when its altitude onto its longest side is below this times
/// the mean longest side of the mesh's faces (the tiny-edge scale [`TINY_EDGE`]): the layout
/// from lengths places vertices with absolute errors around 1e-15 of the disk, so such a face
/// (e.g. lengths 1.009e-9 = 6.727e-10 + 3.363e-10, or 4.706e-5 against 2.353e-5 + 2.353e-5, on
/// `genus_surface(2, 70)`: angle within 3e-5 of π) can come out clockwise.
pub const FLAT_FACE: f64 = 1e-8;

/// Exact sign of `Σ terms` (the f64 filter, else a Shewchuk expansion).
fn sum_sign(terms: &[f64; 4]) -> Sign {
    filter::sum(terms).unwrap_or_else(|| {
        let mut e = [0.0f64; 5];
        let mut h = [0.0f64; 5];
        let mut n = 0;
        for &t in terms {
            n = expansion::grow_expansion(&e[..n], t, &mut h);
            e[..n].copy_from_slice(&h[..n]);
        }
        expansion::sign(&e[..n])
    })
}

/// A flat face's widest corner is within about `2·FLAT_ANGLE` of π: the altitude threshold
/// is also at most this times the shorter side at that corner (a needle — two long sides and a
/// tiny one, angles ≈ π/2, π/2, 0 — is not flat however thin).
pub const FLAT_ANGLE: f64 = 1e-3;

/// The corner of face lengths `l` opposite its longest side `a` when the face is flat: its
/// altitude onto `a` is below `h_max = min(h, FLAT_ANGLE·min(b, c))`, i.e. its excess
/// `b + c − a` is at most `h_max²·a / (2bc)` (the excess of a triangle of altitude `h_max ≪
/// b, c` onto `a`; Euclidean, at these sizes). The comparison is the exact sign of
/// `b + c − a − t` over the f64 values (`t` the rounded threshold), independent of the order
/// of the sum.
pub(super) fn flat_corner(l: [f64; 3], h: f64) -> Option<usize> {
    let k = (0..3).fold(0, |m, i| if l[i] > l[m] { i } else { m });
    let (a, b, c) = (l[k], l[(k + 1) % 3], l[(k + 2) % 3]);
    if !(b > 0.0 && c > 0.0 && a.is_finite()) {
        return None;
    }
    let hm = h.min(FLAT_ANGLE * b.min(c));
    let t = hm * hm * a / (2.0 * b * c);
    match sum_sign(&[b, c, -a, -t]) {
        Sign::Positive => None,
        _ => Some(k),
    }
}

/// The angle at corner `k` of face lengths `l` (clamped to 0 or π for a face whose triangle
/// inequality fails by rounding).
fn angle(l: [f64; 3], k: usize) -> Option<f64> {
    let r = rotated(l, k);
    match angles_from_lengths(Geometry::Hyperbolic, r) {
        Ok(a) => Some(a[0]),
        Err(_) => flat_angle(r),
    }
}

/// The hyperbolic distance between the ends of two sides of lengths `x`, `y` from one point
/// with angle `g` between them: `sinh²(d/2) = sinh²((x−y)/2) + sinh x sinh y sin²(g/2)` (the
/// law of cosines, eq. 2.6, in the form without cancellation for short sides).
fn third_side(x: f64, y: f64, g: f64) -> f64 {
    let s = (0.5 * (x - y)).sinh();
    let q = s * s + x.sinh() * y.sinh() * (0.5 * g).sin().powi(2);
    2.0 * q.max(0.0).sqrt().asinh()
}

/// Flip the side opposite the flat corner of every flat face ([`flat_corner`], altitude
/// below [`FLAT_FACE`] times the mean longest side) of a hexagon mesh, intrinsically: the
/// face `[c, p, q]` (flat at `c`) and its neighbour `[d, q, p]` across `pq` become `[c, p, d]`
/// and `[c, d, q]`, the new side `cd` from the angle `∠cpq + ∠qpd` at `p` (eq. 2.6), so the
/// metric — every angle sum, the boundary, the six corners — is unchanged; its ends' angle
/// sums at `c` become the flat angle ≈ π split by `cd`. A side is flipped only when it is
/// interior (boundary sides — seams and pants boundary — have one face and are never
/// flipped), `c` and `d` are not yet joined (the mesh stays a manifold disk), and the quad is
/// convex at `p` and `q` (both angle sums below π). New faces are checked again (at most
/// `3 ×` faces flips in all). Faces keep their indices (and so their pants face of origin: a
/// flipped face overlaps it and its neighbour's); `touched[f]` is set on the faces flipped. Returns (flips, flat faces left).
///
/// A flat face whose long side `pq` is on the boundary (a seam or pants boundary side: no
/// neighbour to flip with), whose flat corner `c` is interior and whose ends `p`, `q` are not
/// among the six `corners` is removed instead
/// (`removed[f]`): `c` joins the boundary between `p` and `q`, which then turns by `π − C`
/// (≤ about `2·FLAT_ANGLE`) at `c` and moves by at most the face's altitude (< `FLAT_FACE` of
/// the mean face size); the mesh stays a disk. Returns (flips, removals, flat faces left).
pub(super) fn flip_flat_faces(tris: &mut [[u32; 3]], lengths: &mut [[f64; 3]], touched: &mut [bool], removed: &mut [bool], corners: &[u32; 6], enabled: bool) -> (usize, usize, usize) {
    if tris.is_empty() {
        return (0, 0, 0);
    }
    let mean = lengths.iter().map(|l| l[0].max(l[1]).max(l[2])).sum::<f64>() / lengths.len() as f64;
    let h = FLAT_FACE * mean;
    let flat_count = |lengths: &[[f64; 3]], removed: &[bool]| lengths.iter().zip(removed).filter(|&(&l, &r)| !r && flat_corner(l, h).is_some()).count();
    if !enabled {
        return (0, 0, flat_count(lengths, removed));
    }
    // directed side (tail, head) -> (face, corner opposite)
    let mut side: HashMap<(u32, u32), (usize, usize)> = HashMap::with_capacity(3 * tris.len());
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            side.insert((t[(k + 1) % 3], t[(k + 2) % 3]), (f, k));
        }
    }
    let mut queue: std::collections::VecDeque<usize> = (0..tris.len()).filter(|&f| flat_corner(lengths[f], h).is_some()).collect();
    let mut flips = 0usize;
    let mut removals = 0usize;
    let budget = 3 * tris.len();
    while let Some(f) = queue.pop_front() {
        if flips >= budget {
            break;
        }
        let Some(k) = flat_corner(lengths[f], h) else { continue };
        let t = tris[f];
        let (c, p, q) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        if removed[f] {
            continue;
        }
        let Some(&(g, kg)) = side.get(&(q, p)) else {
            // on the boundary: remove the face when c is interior (every side at c has a twin)
            let interior = tris.iter().zip(removed.iter()).filter(|(u, &r)| !r && u.contains(&c)).all(|(u, _)| {
                let i = u.iter().position(|&x| x == c).unwrap_or(0);
                let (x, y) = (u[(i + 1) % 3], u[(i + 2) % 3]);
                side.contains_key(&(x, c)) && side.contains_key(&(c, y))
            });
            // not at a corner: the face's angles at p and q leave their angle sums (≈ the
            // altitude over b, c: a removal beside a seam foot turned the right corners of
            // genus_surface(2, 70) by 1.0e-5)
            if interior && !corners.contains(&p) && !corners.contains(&q) {
                for e in [(p, q), (q, c), (c, p)] {
                    side.remove(&e);
                }
                removed[f] = true;
                touched[f] = true;
                removals += 1;
            }
            continue;
        };
        let tg = tris[g];
        let d = tg[kg];
        if tg[(kg + 1) % 3] != q || tg[(kg + 2) % 3] != p || d == c || side.contains_key(&(c, d)) || side.contains_key(&(d, c)) {
            continue;
        }
        let (lf, lg) = (lengths[f], lengths[g]);
        let (cp, cq) = (lf[(k + 2) % 3], lf[(k + 1) % 3]);
        let (dq, dp) = (lg[(kg + 2) % 3], lg[(kg + 1) % 3]);
        let (Some(fp), Some(fq), Some(gp), Some(gq)) = (angle(lf, (k + 1) % 3), angle(lf, (k + 2) % 3), angle(lg, (kg + 2) % 3), angle(lg, (kg + 1) % 3)) else { continue };
        let (ap, aq) = (fp + gp, fq + gq);
        if !(ap < std::f64::consts::PI && aq < std::f64::consts::PI) {
            continue;
        }
        let cd = third_side(cp, dp, ap);
        if !(cd.is_finite() && cd > 0.0) {
            continue;
        }
        for e in [(p, q), (q, p), (c, p), (q, c), (d, q), (p, d)] {
            side.remove(&e);
        }
        tris[f] = [c, p, d];
        lengths[f] = [dp, cd, cp];
        tris[g] = [c, d, q];
        lengths[g] = [dq, cq, cd];
        for (x, tx) in [(f, tris[f]), (g, tris[g])] {
            for j in 0..3 {
                side.insert((tx[(j + 1) % 3], tx[(j + 2) % 3]), (x, j));
            }
        }
        touched[f] = true;
        touched[g] = true;
        flips += 1;
        queue.push_back(f);
        queue.push_back(g);
    }
    (flips, removals, flat_count(lengths, removed))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat face `[c, p, q]` (|pq| = 1e-5, c 1e-15 above it) with its neighbour `[d, q, p]`
    /// (sides ≈ 0.016):
    /// detected, flipped into `[c, p, d]`, `[c, d, q]` with `|cd|` the distance of the two
    /// points laid out in the disk; disabled, the face stays flat.
    #[test]
    fn a_flat_face_is_flipped_with_the_laid_out_diagonal() {
        let (zp, zq) = (C64::new(0.0, 0.0), C64::new(1e-5, 0.0));
        let zc = C64::new(4e-6, 1e-15);
        let zd = C64::new(5e-6, -0.008);
        let len = |a: C64, b: C64| distance(a, b);
        // vertices c 0, p 1, q 2, d 3; face 0 = [c, p, q] counter-clockwise (c above pq, d below)
        let mut tris = vec![[0u32, 1, 2], [3, 2, 1]];
        let mut l = vec![[len(zp, zq), len(zc, zq), len(zc, zp)], [len(zq, zp), len(zd, zp), len(zd, zq)]];
        assert_eq!(flat_corner(l[0], 1e-8 * 0.008), Some(0));
        assert_eq!(flat_corner(l[1], 1e-8 * 0.008), None);
        let mut touched = vec![false; 2];
        let (n0, _, left0) = flip_flat_faces(&mut tris.clone(), &mut l.clone(), &mut touched.clone(), &mut [false; 2], &[9; 6], false);
        assert_eq!((n0, left0), (0, 1));
        let (n, r, left) = flip_flat_faces(&mut tris, &mut l, &mut touched, &mut [false; 2], &[9; 6], true);
        assert_eq!((n, r, left), (1, 0, 0));
        assert_eq!(tris, vec![[0, 1, 3], [0, 3, 2]]);
        // the flat face fixes its angle at p (≈ 2.5e-10) from its rounded lengths only to about
        // sqrt(ulp(|pq|)/|pc|) ≈ 1e-8 rad, so |cd| to about |pc|·1e-8 ≈ 2e-13 (1e-11 relative)
        let cd = len(zc, zd);
        assert!((l[0][1] - cd).abs() <= 2e-13, "{} vs {cd}", l[0][1]);
        assert_eq!(l[1][2], l[0][1]);
        assert_eq!(touched, vec![true, true]);
        // the flip keeps the metric: the flipped faces laid out from the new lengths put q
        // where it was
        let z = super::super::develop::develop(&tris, &l, 4, 0, [zc, zp, zd]).expect("layout");
        // (to the same 2e-13 as |cd|)
        assert!((z[2] - zq).abs() <= 2e-13, "q at {:?}, was {zq:?}", z[2]);
    }

    /// A needle (sides 1.09e-5, 1.09e-5 + 1.4e-16, 2.8e-11: angles ≈ π/2, π/2, 0, as beside a
    /// seam foot on `genus_surface(2, 140)`) is thin but not flat.
    #[test]
    fn a_needle_is_not_flat() {
        assert_eq!(flat_corner([1.0882890322833641e-5, 1.0882890322978342e-5, 2.7942086784746417e-11], 1e-8 * 0.005), None);
        assert_eq!(flat_corner([1.0090517690314314e-9, 6.727061059433599e-10, 3.3634566319287165e-10], 1e-8 * 0.005), Some(0));
    }

    /// A flat face whose long side is on the boundary (one face) and whose flat corner is a
    /// boundary vertex too is left, and counted.
    #[test]
    fn a_boundary_side_is_not_flipped() {
        let l = [0.01, 0.006, 0.004];
        let mut tris = vec![[0u32, 1, 2]];
        let mut ls = vec![l];
        let (n, r, left) = flip_flat_faces(&mut tris, &mut ls, &mut [false], &mut [false], &[9; 6], true);
        assert_eq!((n, r, left), (0, 0, 1));
        assert_eq!(tris, vec![[0, 1, 2]]);
    }

    /// A flat face `[c, p, q]` on the boundary side `pq` with `c` interior (a fan of three
    /// faces around `c` inside the triangle `p q x`, `c` 1e-15 from `pq`) is removed; disabled, it stays and is counted.
    #[test]
    fn a_flat_boundary_face_with_an_interior_corner_is_removed() {
        let (zp, zq, zx) = (C64::new(0.0, 0.0), C64::new(1e-5, 0.0), C64::new(5e-6, 0.008));
        let zc = C64::new(4e-6, 1e-15);
        let len = |a: C64, b: C64| distance(a, b);
        // c 0, p 1, q 2, x 3: faces [c, p, q] (flat), [c, q, x], [c, x, p]
        let f = |a: C64, b: C64, c: C64| [len(b, c), len(c, a), len(a, b)];
        let tris = vec![[0u32, 1, 2], [0, 2, 3], [0, 3, 1]];
        let l = vec![f(zc, zp, zq), f(zc, zq, zx), f(zc, zx, zp)];
        let mut removed = vec![false; 3];
        let (n, r, left) = flip_flat_faces(&mut tris.clone(), &mut l.clone(), &mut [false; 3], &mut removed, &[9; 6], true);
        assert_eq!((n, r, left), (0, 1, 0));
        assert_eq!(removed, vec![true, false, false]);
        let mut removed = vec![false; 3];
        let (_, r0, left0) = flip_flat_faces(&mut tris.clone(), &mut l.clone(), &mut [false; 3], &mut removed, &[9; 6], false);
        assert_eq!((r0, left0), (0, 1));
        // p a hexagon corner: kept (its angle at p is part of the corner's sum)
        let (_, r1, left1) = flip_flat_faces(&mut tris.clone(), &mut l.clone(), &mut [false; 3], &mut [false; 3], &[1, 9, 9, 9, 9, 9], true);
        assert_eq!((r1, left1), (0, 1));
    }
}

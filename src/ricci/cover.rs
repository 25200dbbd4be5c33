//! A finite portion of the universal cover (dissertation §3.1 "Finite Portion of the
//! Universal Covering Space", Fig. 14 and 16): images of the laid-out fundamental domain
//! under a small set Γ of deck transformations, `M̃ = ∪_{α ∈ Γ} α ∘ φ(M̄)`.
//!
//! * Genus 1 (E²): `Γ = {α^i β^j : −n ≤ i, j ≤ n}` (translations, `n` = [`CoverParams::power`]).
//! * Genus ≥ 2 (H²): `Γ = {γ_1^i γ_2^j : −n ≤ i, j ≤ n}` for the first two generators, together
//!   with every reduced word of length ≤ [`CoverParams::word_length`] in all generators and
//!   their inverses, and every reduced word of length ≤ [`CoverParams::pairing_word_length`]
//!   in the side pairings and their inverses (the tiles across the sides of the domain and
//!   their neighbours, which surround it as in Fig. 14); duplicates (equal maps up to sign)
//!   are removed.
//! * Genus 0: the domain itself (the sphere is its own universal cover).
//!
//! Pictures of the tiles are drawn by `crate::render::cover::cover_pictures` (this module
//! returns data only); [`geodesic_path`] traces the closed geodesic of a generator on
//! the surface through the tiles, [`path_polyline`] turns it into a 3D polyline.
use super::fuchsian::{apply2, to_c, DeckGenerator, DeckGroup, Mobius, C64};
use super::geodesic_loop::{clip_line, DevelopedFace, GeodesicSegment};
use crate::FaceId;
use super::layout::Layout;
use crate::hyperbolic::cosine_law::Geometry;

/// Parameters of [`universal_cover`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoverParams {
    /// Largest exponent `n` in the family `γ_1^i γ_2^j`, `|i|, |j| ≤ n`.
    pub power: i32,
    /// Largest length of the (reduced) words in all generators and inverses (H² only).
    pub word_length: usize,
    /// Largest length of the (reduced) words in the side pairings and inverses (H² only; 0
    /// for none).
    pub pairing_word_length: usize,
}

impl Default for CoverParams {
    fn default() -> Self {
        CoverParams { power: 2, word_length: 2, pairing_word_length: 2 }
    }
}

/// One image of the fundamental domain.
#[derive(Debug, Clone, PartialEq)]
pub struct CoverTile {
    /// The word in the generators (letters `±(k+1)` for generator `k` or its inverse, the
    /// product taken left to right); empty for the domain itself and for pairing tiles.
    pub word: Vec<i32>,
    /// The word in the side pairings (letters `±(b+1)` for `group.pairings[b]` or its
    /// inverse); empty for generator tiles.
    pub pairing_word: Vec<i32>,
    /// The deck transformation: the product of the word (or of the pairing word).
    pub map: Mobius,
    /// The images of the domain's vertices (same indexing as `layout.coords`).
    pub coords: Vec<[f64; 2]>,
}

fn word_map(maps: &[Mobius], word: &[i32]) -> Option<Mobius> {
    let mut m = Mobius::IDENTITY;
    for &l in word {
        let g = *maps.get((l.unsigned_abs() as usize).checked_sub(1)?)?;
        m = m.compose(&if l > 0 { g } else { g.inverse() });
    }
    Some(m)
}

fn same_map(x: &Mobius, y: &Mobius) -> bool {
    let (x, y) = (x.entries(), y.entries());
    let scale = x.iter().map(|z| z.abs()).fold(1.0, f64::max);
    let diff = |s: f64| (0..4).map(|i| (x[i] - y[i].scale(s)).abs()).fold(0.0, f64::max);
    diff(1.0).min(diff(-1.0)) <= 1e-9 * scale
}

/// The finite portion of the universal cover described in the module doc: tile 0 is the
/// domain (empty word), then the family `γ_1^i γ_2^j` in order of `(i, j)`, then (H²) the
/// further words of length ≤ `word_length` in shortlex order, without duplicates.
/// Genus 0 or a group with fewer than two generators gives the domain alone (plus the
/// powers of a single generator when there is one).
pub fn universal_cover(layout: &Layout, group: &DeckGroup, params: &CoverParams) -> Vec<CoverTile> {
    let ng = group.generators.len() as i32;
    let mut words: Vec<Vec<i32>> = vec![vec![]];
    let pw = params.power.max(0);
    if ng >= 1 {
        for i in -pw..=pw {
            let jr = if ng >= 2 { -pw..=pw } else { 0..=0 };
            for j in jr {
                let mut w = Vec::new();
                w.extend(std::iter::repeat_n(if i > 0 { 1 } else { -1 }, i.unsigned_abs() as usize));
                w.extend(std::iter::repeat_n(if j > 0 { 2 } else { -2 }, j.unsigned_abs() as usize));
                words.push(w);
            }
        }
    }
    let hyperbolic = layout.geometry == Geometry::Hyperbolic;
    if hyperbolic && ng >= 1 {
        words.extend(reduced_words(ng, params.word_length));
    }
    let gens: Vec<Mobius> = group.generators.iter().map(|g| g.map).collect();
    let pairs: Vec<Mobius> = group.pairings.iter().map(|p| p.map).collect();
    let mut tiles: Vec<CoverTile> = Vec::new();
    let push = |word: Vec<i32>, pairing_word: Vec<i32>, m: Mobius, tiles: &mut Vec<CoverTile>| {
        if tiles.iter().any(|t| same_map(&t.map, &m)) {
            return;
        }
        let coords = layout.coords.iter().map(|&z| apply2(&m, z)).collect();
        tiles.push(CoverTile { word, pairing_word, map: m, coords });
    };
    for w in words {
        let Some(m) = word_map(&gens, &w) else { continue };
        push(w, vec![], m, &mut tiles);
    }
    if hyperbolic && !pairs.is_empty() {
        for w in reduced_words(pairs.len() as i32, params.pairing_word_length) {
            let Some(m) = word_map(&pairs, &w) else { continue };
            push(vec![], w, m, &mut tiles);
        }
    }
    tiles
}

/// All reduced words of length 1..=len over letters ±1..±n, shortlex order.
fn reduced_words(n: i32, len: usize) -> Vec<Vec<i32>> {
    let letters: Vec<i32> = (1..=n).flat_map(|k| [k, -k]).collect();
    let mut out = Vec::new();
    let mut frontier: Vec<Vec<i32>> = vec![vec![]];
    for _ in 0..len {
        let mut next = Vec::new();
        for w in &frontier {
            for &l in &letters {
                if w.last() == Some(&-l) {
                    continue;
                }
                let mut x = w.clone();
                x.push(l);
                next.push(x);
            }
        }
        out.extend(next.iter().cloned());
        frontier = next;
    }
    out
}

/// A hyperbolic centre of the domain: the mean of its vertices on the hyperboloid
/// `(1 + |z|², 2 Re z, 2 Im z)/(1 − |z|²)`, projected back to the disk.
pub fn domain_center(layout: &Layout) -> [f64; 2] {
    let mut s = [0.0f64; 3];
    for z in &layout.coords {
        let r2 = z[0] * z[0] + z[1] * z[1];
        let d = 1.0 - r2;
        if d > 0.0 {
            s[0] += (1.0 + r2) / d;
            s[1] += 2.0 * z[0] / d;
            s[2] += 2.0 * z[1] / d;
        }
    }
    let q = s[0] * s[0] - s[1] * s[1] - s[2] * s[2];
    if !(q > 0.0 && q.is_finite()) {
        return [0.0, 0.0];
    }
    let n = q.sqrt();
    let (t, x, y) = (s[0] / n, s[1] / n, s[2] / n);
    [x / (1.0 + t), y / (1.0 + t)]
}

/// The closed geodesic of a deck generator on the surface: one period of its axis (H²; E²:
/// the segment from the origin — the root — to its translate) clipped against the faces of
/// `tiles` (straight in the Klein model), as pieces of faces of the original mesh with
/// barycentric end points (see [`GeodesicSegment`]), in order along the geodesic. The second
/// value is the fraction of the period covered by the tiles (1 when they contain the whole
/// period; add tiles otherwise). `None` for a generator without axis (H²) or translation.
pub fn geodesic_path(layout: &Layout, tiles: &[CoverTile], generator: &DeckGenerator) -> Option<(Vec<GeodesicSegment>, f64)> {
    let hyper = layout.geometry == Geometry::Hyperbolic;
    let (p, q) = if hyper {
        let a = generator.axis?;
        (to_c(a.repelling), to_c(a.attracting))
    } else if layout.geometry == Geometry::Euclidean {
        (C64::ZERO, to_c(generator.translation))
    } else {
        return None;
    };
    let tri = layout.triangles();
    let mut faces = Vec::with_capacity(tiles.len() * tri.len());
    for t in tiles {
        for (f, v) in tri.iter().enumerate() {
            let (Some(a), Some(b), Some(c)) = (t.coords.get(v[0] as usize), t.coords.get(v[1] as usize), t.coords.get(v[2] as usize))
            else {
                continue;
            };
            faces.push(DevelopedFace { face: FaceId::from_idx(f), corner0: 0, pts: [to_c(*a), to_c(*b), to_c(*c)] });
        }
    }
    Some(clip_line(&faces, hyper, p, q, generator.translation_length))
}

/// The pieces of a geodesic path as 3D polylines on the mesh with `positions` (per original
/// vertex): each piece's barycentric end points interpolated on its face (for hyperbolic
/// paths the hyperboloid barycentrics are used as affine weights, which is a drawing
/// approximation), each point flagged visible when its face looks towards `+z` after the
/// view rotation of [`crate::render::png::draw_surface`] with `yaw`, `pitch`.
pub fn path_polyline(
    mesh: &crate::HalfEdgeMesh,
    positions: &[[f64; 3]],
    path: &[GeodesicSegment],
    yaw: f64,
    pitch: f64,
) -> Vec<([f64; 3], bool)> {
    let (sy, cy) = yaw.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let rz = |p: [f64; 3]| -> [f64; 3] {
        let x = cy * p[0] + sy * p[2];
        let z = -sy * p[0] + cy * p[2];
        [x, cp * p[1] - sp * z, sp * p[1] + cp * z]
    };
    let mut out = Vec::with_capacity(2 * path.len());
    for s in path {
        if s.face.idx() >= mesh.n_faces() {
            continue;
        }
        let vs = mesh.face_vertices(s.face);
        let (Some(a), Some(b), Some(c)) = (positions.get(vs[0].idx()), positions.get(vs[1].idx()), positions.get(vs[2].idx()))
        else {
            continue;
        };
        let (ra, rb, rc) = (rz(*a), rz(*b), rz(*c));
        let u = [rb[0] - ra[0], rb[1] - ra[1]];
        let v = [rc[0] - ra[0], rc[1] - ra[1]];
        let front = u[0] * v[1] - u[1] * v[0] > 0.0;
        for w in [s.from, s.to] {
            let p = [
                w[0] * a[0] + w[1] * b[0] + w[2] * c[0],
                w[0] * a[1] + w[1] * b[1] + w[2] * c[1],
                w[0] * a[2] + w[1] * b[2] + w[2] * c[2],
            ];
            out.push((p, front));
        }
    }
    out
}

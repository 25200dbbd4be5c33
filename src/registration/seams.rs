//! The seams of a pants traced on its mesh, and the pants cut along them into its two
//! right-angled hexagon meshes (dissertation §4.4.4).
//!
//! **Seams.** The hexagon `H₁` of [`super::hexagons`] has the seams (the common
//! perpendiculars of pairs of lifted boundary axes) as its sides 1, 3, 5, given in the
//! hexagon frame (the Poincaré disk of [`super::hexagons::Hexagon::poincare`]). The universal
//! cover of a pants with geodesic boundary is a convex region of the disk, and the pants mesh
//! is developed into it face by face from one face whose corners are known in the hexagon
//! frame ([`trace_and_cut`]'s `start`): crossing a side, the two shared corners are carried
//! over and the third is placed from the face's hyperbolic side lengths (no chart products).
//! Each seam is found by walking the straight Klein chord (Eq. 4.6) from the start face to
//! the seam's midpoint, then along the seam's line in both directions until the walk leaves
//! the pants through a boundary side: there are its two feet. Exit sides are decided as in
//! [`super::geodesics`]: **exact orientation** (`crate::exact::orient2d`) of the face corners
//! relative to the chord in the Klein model, a corner on the chord counting as left, the two
//! signs of the entered side carried over from the previous face. Each crossing is stored as
//! (pants face, side, hyperbolic fraction) and as (edge of the pants mesh, fraction from its
//! first vertex).
//!
//! **Cut.** Every face crossed by a seam is split along its chords (straight in the face's
//! Klein chart) into convex pieces, each triangulated from its Klein centroid, crossing
//! points shared by the two faces of their side (one vertex per crossing), as
//! [`super::pants`] splits faces along the cutting geodesics; sub-sides get the fraction of
//! the side length, chords and spokes the hyperbolic distance in the face's own layout. The
//! pieces left of a seam (walked from `H₁`'s vertex `2j+1` to `2j+2`) are `H₁`'s, those right
//! of it `H₂`'s; the faces not crossed take the label of their component (faces joined by
//! sides that are not seams). Each hexagon mesh is then laid out isometrically in the
//! Poincaré disk from its side lengths (breadth first from one piece whose corners are known
//! in the hexagon frame) and converted to the Klein model; `verify::pants::hexagon_mesh`
//! measures it against the analytic hexagon.
use super::geodesics::point_at;
use super::hexagons::Hexagon;
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::cosine_law::{angles_from_lengths, Geometry};
use crate::hyperbolic::poincare::{distance, to_klein};
use crate::hyperbolic::C64;
use crate::{HalfEdgeMesh, HalfedgeId};
use std::collections::{HashMap, VecDeque};

/// One crossing of a seam with a side of the pants mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeamCrossing {
    /// Pants face (index into [`super::pants::Pants::triangles`]) whose side it lies on.
    pub face: usize,
    /// The side `k` (corner `k` → corner `k + 1`) of that face.
    pub side: usize,
    /// Hyperbolic fraction from corner `k`.
    pub s: f64,
    /// The edge of the pants mesh (`HalfEdgeMesh::from_triangles` of the pants triangles).
    pub edge: usize,
    /// Hyperbolic fraction from the edge's first vertex (`edge_vertices(edge)[0]`).
    pub t: f64,
}

/// A seam traced on the pants mesh.
#[derive(Debug, Clone)]
pub struct Seam {
    /// The pants boundaries (indices into [`super::pants::Pants::boundaries`]) it joins, from
    /// its first foot to its last.
    pub boundaries: [usize; 2],
    /// The crossings in order; the first and the last are its feet on the two boundaries.
    pub crossings: Vec<SeamCrossing>,
    /// Hyperbolic length of the traced polyline (sum of its pieces in the developed faces).
    pub length: f64,
    /// The hexagon's seam side it traces (`H₁.sides[2j + 1]`).
    pub hexagon_side: f64,
    /// 3D polyline (crossing points interpolated along the sides; empty without positions).
    pub polyline_3d: Vec<[f64; 3]>,
}

/// One hexagon mesh: a topological disk, the pants faces (or pieces of them) of one hexagon.
#[derive(Debug, Clone)]
pub struct HexagonMesh {
    /// Triangles over compact vertex ids (counter-clockwise).
    pub triangles: Vec<[u32; 3]>,
    /// 3D positions (empty without positions).
    pub positions: Vec<[f64; 3]>,
    /// Per-face hyperbolic side lengths (opposite corner `k`).
    pub face_lengths: Vec<[f64; 3]>,
    /// Per face, the pants face it is (a piece of).
    pub face_origin: Vec<usize>,
    /// The six corner vertices in `H₁`'s labelling (corner `2j + 1` and `2j + 2` are the
    /// first and last foot of seam `j`).
    pub corners: [u32; 6],
    /// The isometric layout in the Poincaré disk (hexagon frame), per vertex.
    pub poincare: Vec<[f64; 2]>,
    /// The same in the Klein model.
    pub klein: Vec<[f64; 2]>,
    /// verify's measurements against the analytic hexagon.
    pub report: verify::pants::HexagonMeshReport,
}

/// The seams and hexagon meshes of one pants.
#[derive(Debug, Clone)]
pub struct PantsSeams {
    /// Seam `j` joins `H₁.boundary[j]` and `H₁.boundary[j + 1]`.
    pub seams: Vec<Seam>,
    /// `[H₁'s mesh, H₂'s mesh]`.
    pub meshes: Vec<HexagonMesh>,
    /// Number of pants faces split by the seams.
    pub split_faces: usize,
}

/// The pants mesh as [`trace_and_cut`] needs it.
pub(crate) struct PantsMeshRef<'a> {
    pub triangles: &'a [[u32; 3]],
    pub face_lengths: &'a [[f64; 3]],
    pub positions: &'a [[f64; 3]],
    pub n_vertices: usize,
}

use super::geodesics::{klein_of as klein, kpoint_to_poincare, orient_value};

fn to_origin(z: C64, w: C64) -> C64 {
    (w - z) / (C64::ONE - z.conj() * w)
}

fn from_origin(z: C64, u: C64) -> C64 {
    (u + z) / (C64::ONE + z.conj() * u)
}

/// Lengths of a face rotated so that corner `k` comes first.
fn rotated(l: [f64; 3], k: usize) -> [f64; 3] {
    [l[k % 3], l[(k + 1) % 3], l[(k + 2) % 3]]
}

/// The third corner of a triangle with lengths `l` (opposite corner k, corners 0, 1, 2
/// counter-clockwise) given its corners 0 and 1.
fn place_third(z0: C64, z1: C64, l: [f64; 3]) -> Result<C64, String> {
    let a0 = match angles_from_lengths(Geometry::Hyperbolic, l) {
        Ok(ang) => ang[0],
        // a sliver whose triangle inequality fails by rounding (a cut within 1e-12 of a
        // vertex): the half-angle formula clamped, a flat angle 0 or π
        Err(_) => flat_angle(l).ok_or_else(|| format!("face lengths {l:?} violate the triangle inequality beyond rounding"))?,
    };
    let d = to_origin(z0, z1);
    if !(d.abs() > 0.0) {
        return Err("coincident corners".into());
    }
    let u = C64::from_polar((0.5 * l[1]).tanh(), d.arg() + a0);
    Ok(from_origin(z0, u))
}

/// The angle at corner 0 of a sliver whose triangle inequality fails by at most 1e-12
/// (absolute, as `verify::pants::triangle_area` allows): 0 (opposite side the shortest) or π
/// (opposite side the longest).
fn flat_angle(l: [f64; 3]) -> Option<f64> {
    let s = l[0] + l[1] + l[2];
    let excess = [l[0] - l[1] - l[2], l[1] - l[0] - l[2], l[2] - l[0] - l[1]];
    let k = (0..3).max_by(|&a, &b| excess[a].total_cmp(&excess[b]))?;
    if !(s.is_finite() && s > 0.0) || excess[k] > 1e-12 {
        return None;
    }
    Some(if k == 0 { std::f64::consts::PI } else { 0.0 })
}

/// A face laid out from its lengths: corner 0 at the origin, corner 1 on the positive real axis.
fn local_layout(l: [f64; 3]) -> Result<[C64; 3], String> {
    let z0 = C64::ZERO;
    let z1 = C64::new((0.5 * l[2]).tanh(), 0.0);
    Ok([z0, z1, place_third(z0, z1, l)?])
}

/// The disk automorphism taking a face's local layout (`local_layout`) onto its corners `z`.
fn local_to_frame(z: &[C64; 3]) -> impl Fn(C64) -> C64 {
    let (z0, z1) = (z[0], z[1]);
    let rot = to_origin(z0, z1).unit();
    move |w: C64| from_origin(z0, rot * w)
}

/// Klein-model ideal end points of the chord through interior points `p → q`
/// ([`super::geodesics::chord_ends`]) as coordinate pairs.
fn chord_ends(p: [f64; 2], q: [f64; 2]) -> Option<([f64; 2], [f64; 2])> {
    super::geodesics::chord_ends(p, q).map(|(a, b)| ([a.re, a.im], [b.re, b.im]))
}

fn sign_left(s: Sign) -> bool {
    s != Sign::Negative
}

/// A walk along the Klein chord `a → b` (ideal end points, hexagon frame) across the pants
/// mesh, developing each entered face from its lengths.
struct Walk<'m> {
    mesh: &'m HalfEdgeMesh,
    lengths: &'m [[f64; 3]],
    face: usize,
    z: [C64; 3],
    k: [[f64; 2]; 3],
    left: [bool; 3],
    a: [f64; 2],
    b: [f64; 2],
}

impl<'m> Walk<'m> {
    fn start(mesh: &'m HalfEdgeMesh, lengths: &'m [[f64; 3]], face: usize, z: [C64; 3], a: [f64; 2], b: [f64; 2]) -> Walk<'m> {
        let k = z.map(klein);
        let left = [0, 1, 2].map(|i| sign_left(orient2d(a, b, k[i])));
        Walk { mesh, lengths, face, z, k, left, a, b }
    }

    /// The side `k` (right corner `k` → left corner `k + 1`) the chord leaves through.
    fn exit_side(&self) -> Option<usize> {
        (0..3).find(|&k| !self.left[k] && self.left[(k + 1) % 3])
    }

    fn fraction(&self, k: usize) -> f64 {
        let (ka, kb) = (self.k[k], self.k[(k + 1) % 3]);
        let (oa, ob) = (orient_value(self.a, self.b, ka), orient_value(self.a, self.b, kb));
        let t = if oa != ob { (oa / (oa - ob)).clamp(0.0, 1.0) } else { 0.5 };
        let x = [ka[0] + t * (kb[0] - ka[0]), ka[1] + t * (kb[1] - ka[1])];
        let p = kpoint_to_poincare(x);
        let (pa, pb) = (self.z[k], self.z[(k + 1) % 3]);
        let d = distance(pa, pb);
        if !(d > 0.0) {
            return t;
        }
        (distance(pa, p) / d).clamp(0.0, 1.0)
    }

    /// Is the Klein point `q` in the current face (exact orientation, closed)?
    fn contains(&self, q: [f64; 2]) -> bool {
        (0..3).all(|i| orient2d(self.k[i], self.k[(i + 1) % 3], q) != Sign::Negative)
    }

    /// Cross side `k`; `Ok(false)` at the pants boundary (the walk stays).
    fn cross(&mut self, k: usize) -> Result<bool, String> {
        let h = HalfedgeId::from_idx(3 * self.face + k);
        let t = self.mesh.twin(h);
        let Some(g) = self.mesh.face(t) else { return Ok(false) };
        let g = g.idx();
        let kt = t.idx() - 3 * g;
        let mut z = [C64::ZERO; 3];
        z[kt] = self.z[(k + 1) % 3];
        z[(kt + 1) % 3] = self.z[k];
        z[(kt + 2) % 3] = place_third(z[kt], z[(kt + 1) % 3], rotated(self.lengths[g], kt)).map_err(|e| format!("pants face {g}: {e}"))?;
        let mut left = [true; 3];
        left[kt] = true;
        left[(kt + 1) % 3] = false;
        let kk = z.map(klein);
        left[(kt + 2) % 3] = sign_left(orient2d(self.a, self.b, kk[(kt + 2) % 3]));
        self.face = g;
        self.z = z;
        self.k = kk;
        self.left = left;
        Ok(true)
    }
}

/// A point on a side: (face, side, fraction from the side's first corner).
#[derive(Debug, Clone, Copy)]
struct SidePt {
    face: usize,
    side: usize,
    s: f64,
}

/// Trace the three seams of `h1` (hexagon frame) on the pants mesh and cut it into the two
/// hexagon meshes (see the module doc). `start`: a pants face and its corners in the hexagon
/// frame; `boundary_of(face, side)`: the pants boundary a boundary side lies on.
pub(crate) fn trace_and_cut(
    pm: &PantsMeshRef,
    start: (usize, [C64; 3]),
    h1: &Hexagon,
    h2: &Hexagon,
    mirror_seam: usize,
    boundary_of: &dyn Fn(usize, usize) -> Option<usize>,
) -> Result<PantsSeams, String> {
    let nf = pm.triangles.len();
    let mesh = HalfEdgeMesh::from_triangles(pm.n_vertices, pm.triangles).map_err(|e| format!("pants mesh: {e}"))?;
    let max_steps = 4 * nf + 100;
    let (f0, z0) = start;
    let c0 = {
        let k = z0.map(klein);
        [(k[0][0] + k[1][0] + k[2][0]) / 3.0, (k[0][1] + k[1][1] + k[2][1]) / 3.0]
    };
    // developed corners (hexagon frame) of the faces the walks went through
    let mut frames: HashMap<usize, [C64; 3]> = HashMap::new();
    frames.insert(f0, z0);
    let mut seams: Vec<Seam> = Vec::new();
    let mut points: Vec<Vec<SidePt>> = Vec::new();
    let mut seam_faces: Vec<Vec<usize>> = Vec::new();
    for j in 0..3 {
        let v1 = C64::new(h1.poincare[2 * j + 1][0], h1.poincare[2 * j + 1][1]);
        let v2 = C64::new(h1.poincare[(2 * j + 2) % 6][0], h1.poincare[(2 * j + 2) % 6][1]);
        let mid = point_at(v1, v2, 0.5);
        let km = klein(mid);
        // locate the midpoint from the start face
        let mut w = if let Some((a, b)) = chord_ends(c0, km) {
            Walk::start(&mesh, pm.face_lengths, f0, z0, a, b)
        } else {
            Walk::start(&mesh, pm.face_lengths, f0, z0, [1.0, 0.0], [-1.0, 0.0])
        };
        let mut steps = 0;
        while !w.contains(km) {
            let k = w.exit_side().ok_or_else(|| format!("seam {j}: the chord to its midpoint misses pants face {}", w.face))?;
            if !w.cross(k)? {
                return Err(format!("seam {j}: the chord to its midpoint left the pants at face {} side {k}", w.face));
            }
            frames.entry(w.face).or_insert(w.z);
            steps += 1;
            if steps > max_steps {
                return Err(format!("seam {j}: midpoint not reached in {max_steps} steps"));
            }
        }
        let (mf, mz) = (w.face, w.z);
        let (u, e) = chord_ends(klein(v1), klein(v2)).ok_or_else(|| format!("seam {j}: degenerate line"))?;
        // forward (towards v2) and backward (towards v1)
        let mut walk_dir = |a: [f64; 2], b: [f64; 2]| -> Result<Vec<(SidePt, [C64; 3])>, String> {
            let mut w = Walk::start(&mesh, pm.face_lengths, mf, mz, a, b);
            let mut out = Vec::new();
            for _ in 0..max_steps {
                let k = w.exit_side().ok_or_else(|| format!("seam {j}: no exit side in pants face {}", w.face))?;
                out.push((SidePt { face: w.face, side: k, s: w.fraction(k) }, w.z));
                if !w.cross(k)? {
                    return Ok(out);
                }
                frames.entry(w.face).or_insert(w.z);
            }
            Err(format!("seam {j}: the boundary not reached in {max_steps} steps"))
        };
        let fwd = walk_dir(u, e)?;
        let bwd = walk_dir(e, u)?;
        if fwd[0].0.side == bwd[0].0.side {
            return Err(format!("seam {j}: enters and leaves face {mf} through one side"));
        }
        let n_bwd = bwd.len();
        let mut pts: Vec<(SidePt, [C64; 3])> = bwd.into_iter().rev().collect();
        pts.extend(fwd);
        let sp: Vec<SidePt> = pts.iter().map(|p| p.0).collect();
        // faces of the segments: segment t runs from point t to point t + 1 in face F_t (the
        // points up to the midpoint face are exits of the backward walk, those after it of
        // the forward walk)
        let r = n_bwd - 1;
        let faces: Vec<usize> = (0..sp.len() - 1).map(|t| if t <= r { sp[t].face } else { sp[t + 1].face }).collect();
        let pos3 = |p: &SidePt| -> Option<[f64; 3]> {
            if pm.positions.is_empty() {
                return None;
            }
            let t = pm.triangles[p.face];
            let (x, y) = (pm.positions[t[p.side] as usize], pm.positions[t[(p.side + 1) % 3] as usize]);
            Some([0, 1, 2].map(|i| x[i] + p.s * (y[i] - x[i])))
        };
        let zpt = |p: &(SidePt, [C64; 3])| point_at(p.1[p.0.side], p.1[(p.0.side + 1) % 3], p.0.s);
        let length: f64 = pts.windows(2).map(|q| distance(zpt(&q[0]), zpt(&q[1]))).sum();
        let crossings = sp
            .iter()
            .map(|p| {
                let h = HalfedgeId::from_idx(3 * p.face + p.side);
                let e = mesh.edge(h);
                let t = if mesh.tail(h) == mesh.edge_vertices(e)[0] { p.s } else { 1.0 - p.s };
                SeamCrossing { face: p.face, side: p.side, s: p.s, edge: e.idx(), t }
            })
            .collect();
        let ends = [boundary_of(sp[0].face, sp[0].side), boundary_of(sp[sp.len() - 1].face, sp[sp.len() - 1].side)];
        let want = [h1.boundary[j], h1.boundary[(j + 1) % 3]];
        if ends != [Some(want[0]), Some(want[1])] {
            return Err(format!("seam {j}: its feet lie on boundaries {ends:?}, expected {want:?}"));
        }
        seams.push(Seam {
            boundaries: want,
            crossings,
            length,
            hexagon_side: h1.sides[2 * j + 1],
            polyline_3d: sp.iter().filter_map(pos3).collect(),
        });
        points.push(sp);
        seam_faces.push(faces);
    }
    cut_hexagons(pm, &mesh, &points, &seam_faces, &frames, seams, h1, h2, mirror_seam)
}

/// A point of the boundary of a face being split: vertex id and position `k + s`.
#[derive(Clone, Copy, Debug)]
struct PolyV {
    id: u32,
    pos: f64,
}

/// Position of side point `p` along the boundary of face `f` (`k + s`), `None` if not on it.
fn pos_in(mesh: &HalfEdgeMesh, f: usize, p: SidePt) -> Option<f64> {
    if p.face == f {
        return Some(p.side as f64 + p.s);
    }
    let t = mesh.twin(HalfedgeId::from_idx(3 * p.face + p.side));
    if mesh.face(t).map(|g| g.idx()) == Some(f) {
        let kt = t.idx() - 3 * f;
        return Some(kt as f64 + (1.0 - p.s));
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn cut_hexagons(
    pm: &PantsMeshRef,
    mesh: &HalfEdgeMesh,
    points: &[Vec<SidePt>],
    seam_faces: &[Vec<usize>],
    frames: &HashMap<usize, [C64; 3]>,
    seams: Vec<Seam>,
    h1: &Hexagon,
    h2: &Hexagon,
    mirror_seam: usize,
) -> Result<PantsSeams, String> {
    let nv = pm.n_vertices as u32;
    let mut next = nv;
    let mut pos: Vec<[f64; 3]> = pm.positions.to_vec();
    let has_pos = !pm.positions.is_empty();
    // vertex of every seam point
    let mut pid: Vec<Vec<u32>> = Vec::new();
    for sp in points {
        let mut ids = Vec::with_capacity(sp.len());
        for p in sp {
            ids.push(next);
            next += 1;
            if has_pos {
                let t = pm.triangles[p.face];
                let (x, y) = (pm.positions[t[p.side] as usize], pm.positions[t[(p.side + 1) % 3] as usize]);
                pos.push([0, 1, 2].map(|i| x[i] + p.s * (y[i] - x[i])));
            }
        }
        pid.push(ids);
    }
    // chords per face: (entry, exit, seam)
    let mut chords: HashMap<usize, Vec<(PolyV, PolyV, usize)>> = HashMap::new();
    for (j, sp) in points.iter().enumerate() {
        for (t, &f) in seam_faces[j].iter().enumerate() {
            let pa = pos_in(mesh, f, sp[t]).ok_or_else(|| format!("seam {j}: point {t} not on face {f}"))?;
            let pb = pos_in(mesh, f, sp[t + 1]).ok_or_else(|| format!("seam {j}: point {} not on face {f}", t + 1))?;
            for x in [pa, pb] {
                let s = x - x.floor();
                if s < 1e-12 || s > 1.0 - 1e-12 {
                    return Err(format!("seam {j} passes within 1e-12 of a vertex of pants face {f} (fraction {s:e})"));
                }
            }
            chords.entry(f).or_default().push((PolyV { id: pid[j][t], pos: pa }, PolyV { id: pid[j][t + 1], pos: pb }, j));
        }
    }
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let mut flen: Vec<[f64; 3]> = Vec::new();
    let mut origin: Vec<usize> = Vec::new();
    let mut local: Vec<[C64; 3]> = Vec::new();
    let mut votes: Vec<Option<u8>> = Vec::new();
    // the seam of the chord that split off each piece
    let mut vote_seam: Vec<Option<usize>> = Vec::new();
    let mut seam_edges: std::collections::HashSet<(u32, u32)> = std::collections::HashSet::new();
    for f in 0..pm.triangles.len() {
        let tv = pm.triangles[f];
        let l = pm.face_lengths[f];
        let Some(chs) = chords.get(&f) else {
            tris.push(tv);
            flen.push(l);
            origin.push(f);
            // (only pieces along a seam seed a layout: no local coordinates needed here)
            local.push([C64::ZERO; 3]);
            votes.push(None);
            vote_seam.push(None);
            continue;
        };
        let zl = local_layout(l).map_err(|e| format!("pants face {f}: {e}"))?;
        let side_len = [l[2], l[0], l[1]];
        let mut ring: Vec<PolyV> = (0..3).map(|k| PolyV { id: tv[k], pos: k as f64 }).collect();
        for c in chs {
            ring.push(c.0);
            ring.push(c.1);
            seam_edges.insert((c.0.id.min(c.1.id), c.0.id.max(c.1.id)));
        }
        ring.sort_by(|a, b| a.pos.total_cmp(&b.pos));
        let mut polys: Vec<(Vec<PolyV>, Option<u8>, Option<usize>)> = vec![(ring, None, None)];
        for c in chs {
            let pi = polys
                .iter()
                .position(|p| p.0.iter().any(|v| v.id == c.0.id) && p.0.iter().any(|v| v.id == c.1.id))
                .ok_or_else(|| format!("pants face {f}: seam chords cross"))?;
            let (p, vote, _) = polys.swap_remove(pi);
            let ia = p.iter().position(|v| v.id == c.0.id).unwrap_or(0);
            let ib = p.iter().position(|v| v.id == c.1.id).unwrap_or(0);
            let n = p.len();
            let arc = |from: usize, to: usize| -> Vec<PolyV> {
                let mut out = vec![p[from]];
                let mut i = from;
                while i != to {
                    i = (i + 1) % n;
                    out.push(p[i]);
                }
                out
            };
            let agree = |v: Option<u8>, x: u8| -> Result<Option<u8>, String> {
                match v {
                    Some(y) if y != x => Err(format!("pants face {f}: a piece lies left of one seam and right of another")),
                    _ => Ok(Some(x)),
                }
            };
            // arc(a, b) closes with the chord b -> a: right of the walk (H2); arc(b, a) left (H1)
            polys.push((arc(ia, ib), agree(vote, 1)?, Some(c.2)));
            polys.push((arc(ib, ia), agree(vote, 0)?, Some(c.2)));
        }
        let zc = |v: &PolyV| -> C64 {
            let k = (v.pos.floor() as usize).min(2);
            let s = v.pos - k as f64;
            if s == 0.0 {
                zl[k]
            } else {
                point_at(zl[k], zl[(k + 1) % 3], s)
            }
        };
        let side_of = |a: &PolyV, b: &PolyV| -> Option<usize> {
            let ka = a.pos.floor() as usize;
            let kb_end = if b.pos == 0.0 { 3.0 } else { b.pos };
            if ka < 3 && kb_end <= ka as f64 + 1.0 && kb_end > a.pos {
                Some(ka)
            } else {
                None
            }
        };
        for (p, vote, vseam) in &polys {
            let zs: Vec<C64> = p.iter().map(zc).collect();
            let mut m = C64::ZERO;
            for z in &zs {
                m += to_klein(*z);
            }
            let m = m.scale(1.0 / zs.len() as f64);
            let zcen = m.scale(1.0 / (1.0 + (1.0 - m.norm_sqr()).max(0.0).sqrt()));
            let cid = next;
            next += 1;
            if has_pos {
                let mut c = [0.0; 3];
                for v in p {
                    let q = pos[v.id as usize];
                    for k in 0..3 {
                        c[k] += q[k] / p.len() as f64;
                    }
                }
                pos.push(c);
            }
            for i in 0..p.len() {
                let (a, b) = (&p[i], &p[(i + 1) % p.len()]);
                let (za, zb) = (zs[i], zs[(i + 1) % p.len()]);
                let lab = match side_of(a, b) {
                    Some(k) => {
                        let sb = if b.pos == 0.0 { 3.0 } else { b.pos };
                        (sb - a.pos) * side_len[k]
                    }
                    None => distance(za, zb),
                };
                tris.push([cid, a.id, b.id]);
                flen.push([lab, distance(zb, zcen), distance(zcen, za)]);
                origin.push(f);
                local.push([zcen, za, zb]);
                votes.push(*vote);
                vote_seam.push(*vseam);
            }
        }
    }
    // components of the faces joined across sides that are not seams
    let nt = tris.len();
    let mut parent: Vec<usize> = (0..nt).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut by_edge: HashMap<(u32, u32), usize> = HashMap::new();
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            if seam_edges.contains(&key) {
                continue;
            }
            if let Some(&g) = by_edge.get(&key) {
                let (ra, rb) = (find(&mut parent, f), find(&mut parent, g));
                parent[ra] = rb;
            } else {
                by_edge.insert(key, f);
            }
        }
    }
    let mut comp_label: HashMap<usize, u8> = HashMap::new();
    for f in 0..nt {
        if let Some(v) = votes[f] {
            let r = find(&mut parent, f);
            if let Some(&x) = comp_label.get(&r) {
                if x != v {
                    return Err(format!("the pieces of {} split faces are not separated by the seams (one component on both sides)", chords.len()));
                }
            } else {
                comp_label.insert(r, v);
            }
        }
    }
    let mut label = vec![0u8; nt];
    for f in 0..nt {
        let r = find(&mut parent, f);
        label[f] = *comp_label.get(&r).ok_or_else(|| format!("a component of the cut pants (face {f}) touches no seam"))?;
    }
    // the two hexagon meshes
    let feet: [u32; 6] = {
        let mut c = [0u32; 6];
        for j in 0..3 {
            c[2 * j + 1] = pid[j][0];
            c[(2 * j + 2) % 6] = pid[j][pid[j].len() - 1];
        }
        c
    };
    let mut meshes = Vec::with_capacity(2);
    for (hl, hex) in [(0u8, h1), (1u8, h2)] {
        let mut map: HashMap<u32, u32> = HashMap::new();
        let mut mt: Vec<[u32; 3]> = Vec::new();
        let mut mp: Vec<[f64; 3]> = Vec::new();
        let mut ml: Vec<[f64; 3]> = Vec::new();
        let mut mo: Vec<usize> = Vec::new();
        let mut seed: Option<usize> = None;
        for f in (0..nt).filter(|&f| label[f] == hl) {
            let t = tris[f];
            let mut n3 = [0u32; 3];
            for k in 0..3 {
                let id = map.len() as u32;
                n3[k] = *map.entry(t[k]).or_insert_with(|| {
                    if has_pos {
                        mp.push(pos[t[k] as usize]);
                    }
                    id
                });
            }
            // H2 = the mirror of H1 in the seam `mirror_seam` (the common perpendicular of the
            // first two lines): its layout starts from a piece across that seam
            let along = hl == 0 || vote_seam[f] == Some(mirror_seam);
            if seed.is_none() && votes[f].is_some() && along && frames.contains_key(&origin[f]) {
                seed = Some(mt.len());
            }
            mt.push(n3);
            ml.push(flen[f]);
            mo.push(origin[f]);
        }
        let corners = feet.map(|v| map.get(&v).copied().unwrap_or(u32::MAX));
        if corners.contains(&u32::MAX) {
            return Err(format!("hexagon {hl}: a seam foot is not a vertex of its mesh"));
        }
        let sf = seed.ok_or_else(|| format!("hexagon {hl}: no piece along a seam to start its layout"))?;
        // the seed's corners in the hexagon frame
        let global_f = (0..nt).filter(|&f| label[f] == hl).nth(sf).unwrap_or(0);
        // the developed corners of its pants face: local_layout(pants face) -> hexagon frame
        let to_frame = local_to_frame(&frames[&origin[global_f]]);
        let zseed = local[global_f].map(&to_frame);
        let zz = develop(&mt, &ml, map.len(), sf, zseed)?;
        let poincare: Vec<[f64; 2]> = zz.iter().map(|z| [z.re, z.im]).collect();
        let klein_pts: Vec<[f64; 2]> = zz.iter().map(|&z| klein(z)).collect();
        let report = verify::pants::hexagon_mesh(&mt, &ml, &corners, &poincare, &hex.poincare);
        meshes.push(HexagonMesh { triangles: mt, positions: mp, face_lengths: ml, face_origin: mo, corners, poincare, klein: klein_pts, report });
    }
    Ok(PantsSeams { seams, meshes, split_faces: chords.len() })
}

/// Isometric layout of a disk mesh from its face lengths, breadth first from face `seed`
/// placed at `zseed`.
fn develop(tris: &[[u32; 3]], lengths: &[[f64; 3]], nv: usize, seed: usize, zseed: [C64; 3]) -> Result<Vec<C64>, String> {
    let mut he: HashMap<(u32, u32), (usize, usize)> = HashMap::new();
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            he.insert((t[k], t[(k + 1) % 3]), (f, k));
        }
    }
    let mut z: Vec<Option<C64>> = vec![None; nv];
    for k in 0..3 {
        z[tris[seed][k] as usize] = Some(zseed[k]);
    }
    let mut seen = vec![false; tris.len()];
    seen[seed] = true;
    let mut q = VecDeque::from([seed]);
    while let Some(f) = q.pop_front() {
        let t = tris[f];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let Some(&(g, kg)) = he.get(&(b, a)) else { continue };
            if seen[g] {
                continue;
            }
            seen[g] = true;
            let tg = tris[g];
            let c = tg[(kg + 2) % 3] as usize;
            if z[c].is_none() {
                let (zb, za) = (z[b as usize].ok_or("unplaced corner")?, z[a as usize].ok_or("unplaced corner")?);
                z[c] = Some(place_third(zb, za, rotated(lengths[g], kg)).map_err(|e| format!("hexagon face {g}: {e}"))?);
            }
            q.push_back(g);
        }
    }
    z.into_iter().enumerate().map(|(v, x)| x.ok_or_else(|| format!("vertex {v} not reached by the layout (the mesh is not connected)"))).collect()
}

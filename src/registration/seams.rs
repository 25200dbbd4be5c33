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
//! relative to the chord in the Klein model, each pants vertex classified once per walk as
//! right, left or ON the chord (exactly, or within [`SEAM_SNAP_TOLERANCE`] of it): the chord
//! leaves a face through its side from a right to a left corner, or through a corner ON it
//! ahead; at such a vertex the walk turns through the vertex's one-ring to the face it goes on
//! into ([`SeamWalk::pivot`]), so a seam through a vertex crosses AT the vertex and a seam
//! along an edge runs along it, with no sliver. Each crossing is stored as (pants face, side,
//! hyperbolic fraction) and as (edge of the pants mesh, fraction from its first vertex), a
//! crossing at a vertex also as that vertex.
//!
//! **Cut.** Every face crossed by a seam is split along its chords (straight in the face's
//! Klein chart) into convex pieces, each triangulated from its Klein centroid, crossing
//! points shared by the two faces of their side (one vertex per crossing, the mesh vertex for a
//! crossing at a vertex; a seam segment along an edge splits nothing and its two faces take
//! the sides of the seam their orientation gives), as
//! [`super::pants`] splits faces along the cutting geodesics; sub-sides get the fraction of
//! the side length, chords and spokes the hyperbolic distance in the face's own layout. The
//! pieces left of a seam (walked from `H₁`'s vertex `2j+1` to `2j+2`) are `H₁`'s, those right
//! of it `H₂`'s; the faces not crossed take the label of their component (faces joined by
//! sides that are not seams). Each hexagon mesh is then laid out isometrically in the
//! Poincaré disk from its side lengths (breadth first from one piece whose corners are known
//! in the hexagon frame) and converted to the Klein model; `verify::pants::hexagon_mesh`
//! measures it against the analytic hexagon.
use super::geodesics::point_at;
use super::pants::{ring_arc, shared_side};
use super::hexagons::Hexagon;
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::cosine_law::{angles_from_lengths, Geometry};
use crate::hyperbolic::poincare::{distance, to_klein};
use crate::hyperbolic::C64;
use crate::{HalfEdgeMesh, HalfedgeId};
use std::collections::HashMap;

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
    /// A crossing AT a mesh vertex (ON the chord, see [`SEAM_SNAP_TOLERANCE`]): that vertex of
    /// the pants mesh; `face`, `side` are then a side starting or ending at it and `s` (and
    /// `t`) exactly 0 or 1.
    pub vertex: Option<u32>,
}

/// Snap tolerance of a seam walk: a pants vertex whose (Klein) distance to the seam's chord is
/// at most this times the largest Klein side of the face where the walk first meets it — or
/// which lies exactly ON the chord (exact orientation zero) — counts as ON the chord, and the
/// seam crosses AT it: the walk continues from the vertex into the face of its one-ring it
/// leaves through (exact orientation of the ring vertices), and a seam along a mesh edge runs
/// along it. Each vertex is classified once per walk, so the two faces of a side always agree.
/// A crossing `s·L` from a vertex would otherwise cut a sliver whose angles from lengths lose
/// about `ε/s` (right corners off by 1e-5 on the symmetric `genus_surface` meshes, whose seams
/// run through vertices and along edges up to rounding: 8 vertices within 1.5e-10 to 8.5e-9
/// of `h` on `genus_surface(3, 16)`); with the snap no crossing is closer than about `1e-8·h` to a
/// vertex, and the snap moves the seam by at most `1e-8·h` (a foot's corner angle by about
/// 1e-8 at worst, a tenth of its check's tolerance).
pub const SEAM_SNAP_TOLERANCE: f64 = 1e-8;

/// How [`trace_and_cut`] places the seam crossings.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SeamOptions {
    /// [`SEAM_SNAP_TOLERANCE`] (`PantsParams::seam_snap_tolerance`).
    pub snap_tol: f64,
    /// Re-solve each crossing in one face chart (`PantsParams::seam_local_crossings`): the
    /// walk decides its crossings in the developed hexagon frame, where a face lies far from
    /// the origin and each fraction carries a rounding of about `ε·e^{2r}` in Klein units —
    /// independent for the two ends of a segment. A segment of length `δ` (the seam passing
    /// `δ` from a vertex, e.g. 4.5e-9 on `genus_surface(2, 40)`, face size 7.2e-3) then turns
    /// by that rounding over `δ`, and with it the angle the seam makes with the boundary at a
    /// foot (without this option: right corners 1.0–1.2e-7 off at r = 40, tolerance 1e-7). With this option each crossing is recomputed in the own layout
    /// ([`local_layout`], the chart the cut measures the piece lengths in) of the face of its
    /// **shorter** adjacent segment, from the seam's line pulled back into that chart and
    /// written as a point near the face (the chord's midpoint) and a direction: the two ends of
    /// a short segment lie on one line in one frame, so the segment turns by the line's error
    /// (≈ ε), not by the rounding of its ends over its length. Where the seam passes near a
    /// vertex of several faces (a run of consecutive segments shorter than `SHORT_SEGMENT` =
    /// 1e-3 of their faces: on `genus_surface(2, 140)` a 2.8e-11 segment in a cutting-curve
    /// needle next to a 1e-14 one in its sliver), the whole run is solved in the layout of the
    /// face of its shortest segment, the run's other faces developed into it across the
    /// crossed sides (`develop_neighbour`). The crossing stays one point of
    /// its side shared by both faces (a single fraction); which side of it each vertex lies
    /// on is still the walk's exact decision (a re-solved fraction outside (0, 1) keeps the
    /// walk's).
    pub local_crossings: bool,
    /// Flip the side opposite the ≈π corner of each flat hexagon-mesh face
    /// (`PantsParams::seam_flip_flat`; [`flip::flip_flat_faces`], altitude below
    /// [`flip::FLAT_FACE`] of the mean face size).
    pub flip_flat: bool,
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
    /// Crossings AT a vertex ([`SEAM_SNAP_TOLERANCE`]) over the three seams.
    pub snapped: usize,
    /// The largest distance to its chord of a vertex classified ON it, relative to the Klein
    /// size of its face (0 when every one lay exactly on the chord).
    pub max_snap_fraction: f64,
    /// Seam segments running along a mesh edge (both ends snapped to its vertices).
    pub edge_segments: usize,
    /// Vertices merged away in the two hexagon meshes by [`TINY_EDGE`] collapses.
    pub collapsed_vertices: usize,
    /// Crossings re-solved in one face chart (`PantsParams::seam_local_crossings`).
    pub resolved: usize,
    /// The largest move of a re-solved crossing along its side (hyperbolic length).
    pub max_resolve_shift: f64,
    /// The shortest seam segment (hyperbolic length, in the walk's frame).
    pub min_segment: f64,
    /// Intrinsic flips of flat faces ([`flip::FLAT_FACE`]) in the two hexagon meshes.
    pub flipped_edges: usize,
    /// Flat faces on the boundary removed (their flat corner joins the boundary).
    pub flat_faces_removed: usize,
    /// Flat faces left in the two hexagon meshes (their long side on the boundary, or not
    /// flippable): 0 on every tested case.
    pub flat_faces_left: usize,
}

/// The pants mesh as [`trace_and_cut`] needs it.
pub(crate) struct PantsMeshRef<'a> {
    pub triangles: &'a [[u32; 3]],
    pub face_lengths: &'a [[f64; 3]],
    pub positions: &'a [[f64; 3]],
    pub n_vertices: usize,
}

use super::geodesics::{klein_of as klein, kpoint_to_poincare, orient_value};

mod develop;
mod flip;
mod walk;
pub use flip::FLAT_FACE;
pub use develop::TINY_EDGE;
use develop::*;
use walk::*;

/// A piece of a split face is fanned from its Klein centroid unless a fan triangle's signed
/// area over its longest side squared (Klein, the face's own layout) is below this; then from
/// the polygon vertex with the best worst triangle.
const FLAT_PIECE: f64 = 1e-6;

/// Most faces turned through around one vertex ([`SeamWalk::pivot`]).
const MAX_RING: usize = 10_000;

/// A point on a side: (face, side, fraction from the side's first corner).
#[derive(Debug, Clone, Copy)]
struct SidePt {
    face: usize,
    side: usize,
    s: f64,
    /// Snapped to this pants vertex (an end of the side; `s` is then 0 or 1).
    vertex: Option<u32>,
}

/// A crossing of a walk: the point, its place in the hexagon frame, and the face of the
/// segment that leads to it.
#[derive(Debug, Clone, Copy)]
struct WalkPt {
    p: SidePt,
    z: C64,
    face: usize,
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
    opts: SeamOptions,
) -> Result<PantsSeams, String> {
    let snap_tol = opts.snap_tol;
    let (mut resolved, mut max_resolve_shift, mut min_segment) = (0usize, 0.0f64, f64::INFINITY);
    let nf = pm.triangles.len();
    let (mut n_snapped, mut max_snap_fraction) = (0usize, 0.0f64);
    let (snapped, max_snap) = (&mut n_snapped, &mut max_snap_fraction);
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
        let mut walk_dir = |a: [f64; 2], b: [f64; 2]| -> Result<Vec<WalkPt>, String> {
            let mut w = SeamWalk::new(&mesh, pm.face_lengths, pm.triangles, a, b, snap_tol, mf, mz);
            let mut out: Vec<WalkPt> = Vec::new();
            // no exit: the midpoint is at a corner ON the chord (a symmetric mesh's seam through
            // a vertex at its middle); both walks start there (one copy kept below)
            let mut exit = match w.face_exit(km) {
                Some(e) => e,
                None => (0..3)
                    .filter(|&c| w.st[c] == St::On)
                    .min_by(|&x, &y| w.ahead(km, w.k[x]).abs().total_cmp(&w.ahead(km, w.k[y]).abs()))
                    .map(Exit::Corner)
                    .ok_or_else(|| format!("seam {j}: no exit from its midpoint face {mf}"))?,
            };
            for _ in 0..max_steps {
                match exit {
                    Exit::Side(k) => {
                        let s = w.fraction(k);
                        let zp = point_at(w.z[k], w.z[(k + 1) % 3], s);
                        out.push(WalkPt { p: SidePt { face: w.face, side: k, s, vertex: None }, z: zp, face: w.face });
                        let Some((g, _, z)) = w.neighbour(k)? else {
                            // the foot, on a boundary side
                            *max_snap = max_snap.max(w.max_on);
                            return Ok(out);
                        };
                        w.set_face(g, z);
                        frames.entry(g).or_insert(z);
                        exit = w.face_exit(klein(zp)).ok_or_else(|| format!("seam {j}: no exit side in pants face {g}"))?;
                    }
                    Exit::Corner(c) => {
                        let v = pm.triangles[w.face][c];
                        let (seg_face, zv) = (w.face, w.z[c]);
                        *snapped += 1;
                        exit = w.pivot(c, &mut |g, z| {
                            frames.entry(g).or_insert(z);
                        })?;
                        if let Exit::Foot(bf, bk) = exit {
                            let sb = if pm.triangles[bf][bk] == v { 0.0 } else { 1.0 };
                            out.push(WalkPt { p: SidePt { face: bf, side: bk, s: sb, vertex: Some(v) }, z: zv, face: seg_face });
                            *max_snap = max_snap.max(w.max_on);
                            return Ok(out);
                        }
                        out.push(WalkPt { p: SidePt { face: seg_face, side: c, s: 0.0, vertex: Some(v) }, z: zv, face: seg_face });
                    }
                    Exit::Foot(..) => return Err(format!("seam {j}: a foot without a vertex")),
                }
            }
            Err(format!("seam {j}: the boundary not reached in {max_steps} steps"))
        };
        let fwd = walk_dir(u, e)?;
        let bwd = walk_dir(e, u)?;
        let same = |x: &SidePt, y: &SidePt| match (x.vertex, y.vertex) {
            (Some(a), Some(b)) => a == b,
            (None, None) => x.face == y.face && x.side == y.side,
            _ => false,
        };
        let mut bwd = bwd;
        if same(&fwd[0].p, &bwd[0].p) {
            if fwd[0].p.vertex.is_none() || bwd.len() < 2 {
                return Err(format!("seam {j}: enters and leaves face {mf} through one side"));
            }
            // both walks started at the vertex of the midpoint: keep one
            bwd.remove(0);
        }
        let n_bwd = bwd.len();
        let mut pts: Vec<WalkPt> = bwd.into_iter().rev().collect();
        pts.extend(fwd);
        // faces of the segments: segment t runs from point t to point t + 1 in face F_t (the
        // face leading to a point of the backward walk up to the midpoint face, the face
        // leading to the next point after it)
        let r = n_bwd - 1;
        let faces: Vec<usize> = (0..pts.len() - 1).map(|t| if t <= r { pts[t].face } else { pts[t + 1].face }).collect();
        let seg_len: Vec<f64> = pts.windows(2).map(|q| distance(q[0].z, q[1].z)).collect();
        min_segment = seg_len.iter().copied().fold(min_segment, f64::min);
        if opts.local_crossings {
            let size = |f: usize| pm.face_lengths[f][0].max(pm.face_lengths[f][1]).max(pm.face_lengths[f][2]);
            let nseg = seg_len.len();
            let short: Vec<bool> = (0..nseg).map(|t| seg_len[t] < SHORT_SEGMENT * size(faces[t])).collect();
            let mut done = vec![false; pts.len()];
            let mut record = |pts: &mut Vec<WalkPt>, i: usize, f: usize, k: usize, s: f64, x: f64| {
                let side_len = pm.face_lengths[f][(k + 2) % 3];
                max_resolve_shift = max_resolve_shift.max((s - (x - k as f64)).abs() * side_len);
                pts[i].p = SidePt { face: f, side: k, s, vertex: None };
                resolved += 1;
            };
            // runs of short segments: every crossing of a run (its two ends included) solved in
            // the own layout of the face of its shortest segment, the run's other faces
            // developed into that layout across the crossed sides
            let mut t = 0;
            while t < nseg {
                if !short[t] {
                    t += 1;
                    continue;
                }
                let t0 = t;
                while t < nseg && short[t] {
                    t += 1;
                }
                let t1 = t;
                let ta = (t0..t1).min_by(|&x, &y| seg_len[x].total_cmp(&seg_len[y])).unwrap_or(t0);
                let fa = faces[ta];
                let (Some(zf), Ok(za)) = (frames.get(&fa), local_layout(pm.face_lengths[fa])) else { continue };
                let line = local_line(zf, (u, e));
                for fwd in [true, false] {
                    let (mut f, mut z, mut seg) = (fa, za, ta);
                    loop {
                        let i = if fwd { seg + 1 } else { seg };
                        if pts[i].p.vertex.is_some() {
                            break;
                        }
                        let Some(x) = pos_in(&mesh, f, pts[i].p) else { break };
                        let k = (x.floor() as usize).min(2);
                        if !done[i] {
                            if let Some(s) = line_fraction(&z, line, k) {
                                record(&mut pts, i, f, k, s, x);
                                done[i] = true;
                            }
                        }
                        let next = if fwd { seg + 1 } else { seg.wrapping_sub(1) };
                        if next < t0 || next >= t1 {
                            break;
                        }
                        let Ok(Some((g, _, zg))) = develop_neighbour(&mesh, pm.face_lengths, f, &z, k) else { break };
                        if g != faces[next] {
                            break;
                        }
                        (f, z, seg) = (g, zg, next);
                    }
                }
            }
            // the other crossings: in the face of their shorter adjacent segment
            for i in 0..pts.len() {
                if done[i] || pts[i].p.vertex.is_some() {
                    continue;
                }
                let Some(t) = [i.wrapping_sub(1), i].into_iter().filter(|&t| t < nseg).min_by(|&x, &y| seg_len[x].total_cmp(&seg_len[y])) else {
                    continue;
                };
                let f = faces[t];
                let (Some(x), Some(zf)) = (pos_in(&mesh, f, pts[i].p), frames.get(&f)) else { continue };
                let k = (x.floor() as usize).min(2);
                let Ok(zl) = local_layout(pm.face_lengths[f]) else { continue };
                if let Some(s) = line_fraction(&zl, local_line(zf, (u, e)), k) {
                    record(&mut pts, i, f, k, s, x);
                }
            }
        }
        let sp: Vec<SidePt> = pts.iter().map(|p| p.p).collect();
        let pos3 = |p: &SidePt| -> Option<[f64; 3]> {
            if pm.positions.is_empty() {
                return None;
            }
            if let Some(v) = p.vertex {
                return Some(pm.positions[v as usize]);
            }
            let t = pm.triangles[p.face];
            let (x, y) = (pm.positions[t[p.side] as usize], pm.positions[t[(p.side + 1) % 3] as usize]);
            Some([0, 1, 2].map(|i| x[i] + p.s * (y[i] - x[i])))
        };
        let length: f64 = pts.windows(2).map(|q| distance(q[0].z, q[1].z)).sum();
        let crossings = sp
            .iter()
            .map(|p| {
                let h = HalfedgeId::from_idx(3 * p.face + p.side);
                let e = mesh.edge(h);
                let t = if mesh.tail(h) == mesh.edge_vertices(e)[0] { p.s } else { 1.0 - p.s };
                SeamCrossing { face: p.face, side: p.side, s: p.s, edge: e.idx(), t, vertex: p.vertex }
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
    let mut out = cut_hexagons(pm, &mesh, &points, &seam_faces, &frames, seams, h1, h2, mirror_seam, opts.flip_flat)?;
    out.snapped = n_snapped;
    out.max_snap_fraction = max_snap_fraction;
    out.resolved = resolved;
    out.max_resolve_shift = max_resolve_shift;
    out.min_segment = min_segment;
    Ok(out)
}

/// A seam segment shorter than this times its face's longest side is solved with its
/// neighbours in one face layout ([`SeamOptions::local_crossings`]).
const SHORT_SEGMENT: f64 = 1e-3;

/// The seam line with Klein ideal end points `ends` (hexagon frame) in the own layout
/// ([`local_layout`]) of a face developed at corners `zf` (hexagon frame), as a point near the
/// face (the chord's midpoint, Klein) and a direction (see [`SeamOptions::local_crossings`]).
fn local_line(zf: &[C64; 3], ends: ([f64; 2], [f64; 2])) -> (C64, C64) {
    // the inverse of local_to_frame(zf): w = conj(rot) · to_origin(z0, z)
    let rot = to_origin(zf[0], zf[1]).unit();
    let back = |p: [f64; 2]| (rot.conj() * to_origin(zf[0], C64::new(p[0], p[1]))).unit();
    let (a, b) = (back(ends.0), back(ends.1));
    ((a + b).scale(0.5), b - a)
}

/// The hyperbolic fraction (from corner `k`) where `line` ([`local_line`]) crosses side `k`
/// of the face with corners `z` (Poincaré, the same layout); `None` when it misses the side's
/// inside there.
fn line_fraction(z: &[C64; 3], line: (C64, C64), k: usize) -> Option<f64> {
    let (p0, d) = line;
    let kl = z.map(klein);
    let o = |c: [f64; 2]| d.re * (c[1] - p0.im) - d.im * (c[0] - p0.re);
    let (pa, pb) = (kl[k], kl[(k + 1) % 3]);
    let (oa, ob) = (o(pa), o(pb));
    if !(oa != ob) {
        return None;
    }
    let t = oa / (oa - ob);
    if !(t > 0.0 && t < 1.0) {
        return None;
    }
    let x = [pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])];
    let dk = distance(z[k], z[(k + 1) % 3]);
    let s = distance(z[k], kpoint_to_poincare(x)) / dk;
    (s > 0.0 && s < 1.0).then_some(s)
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
    flip_flat: bool,
) -> Result<PantsSeams, String> {
    let nv = pm.n_vertices as u32;
    let mut next = nv;
    let mut pos: Vec<[f64; 3]> = pm.positions.to_vec();
    let has_pos = !pm.positions.is_empty();
    // vertex of every seam point (a snapped crossing is its mesh vertex)
    let mut pid: Vec<Vec<u32>> = Vec::new();
    for sp in points {
        let mut ids = Vec::with_capacity(sp.len());
        for p in sp {
            if let Some(v) = p.vertex {
                ids.push(v);
                continue;
            }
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
    // chords per face: (entry, exit, seam); a segment along a mesh edge (both ends vertices)
    // splits no face: its edge is a seam edge, the faces on its two sides vote by orientation
    let mut chords: HashMap<usize, Vec<(PolyV, PolyV, usize)>> = HashMap::new();
    let mut seam_edges: std::collections::HashSet<(u32, u32)> = std::collections::HashSet::new();
    // directed edge (walk order) -> seam: the face holding it is left of the seam (H1), the
    // face holding its reverse right (H2)
    let mut edge_votes: HashMap<(u32, u32), usize> = HashMap::new();
    let mut edge_segments = 0usize;
    for (j, sp) in points.iter().enumerate() {
        for (t, &f) in seam_faces[j].iter().enumerate() {
            let place = |i: usize| -> Result<f64, String> {
                let p = sp[i];
                if let Some(v) = p.vertex {
                    let k = pm.triangles[f].iter().position(|&x| x == v).ok_or_else(|| format!("seam {j}: vertex {v} (point {i}) is not a corner of pants face {f}"))?;
                    return Ok(k as f64);
                }
                let x = pos_in(mesh, f, p).ok_or_else(|| format!("seam {j}: point {i} not on face {f}"))?;
                let s = x - x.floor();
                #[allow(clippy::manual_range_contains)] // (NaN: neither, as before)
                if s < 1e-12 || s > 1.0 - 1e-12 {
                    return Err(format!("seam {j} passes within 1e-12 of a vertex of pants face {f} (fraction {s:e}) unsnapped"));
                }
                Ok(x)
            };
            let (pa, pb) = (place(t)?, place(t + 1)?);
            let (ia, ib) = (pid[j][t], pid[j][t + 1]);
            if ia == ib {
                return Err(format!("seam {j}: points {t} and {} are one vertex", t + 1));
            }
            if sp[t].vertex.is_some() && sp[t + 1].vertex.is_some() {
                seam_edges.insert((ia.min(ib), ia.max(ib)));
                edge_votes.insert((ia, ib), j);
                edge_segments += 1;
                continue;
            }
            seam_edges.insert((ia.min(ib), ia.max(ib)));
            chords.entry(f).or_default().push((PolyV { id: ia, pos: pa }, PolyV { id: ib, pos: pb }, j));
        }
    }
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let mut flen: Vec<[f64; 3]> = Vec::new();
    let mut origin: Vec<usize> = Vec::new();
    let mut local: Vec<[C64; 3]> = Vec::new();
    let mut votes: Vec<Option<u8>> = Vec::new();
    // the seam of the chord that split off each piece
    let mut vote_seam: Vec<Option<usize>> = Vec::new();
    // triangles that are whole pants faces (their local layout computed only if they vote)
    let mut whole: Vec<bool> = Vec::new();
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
            whole.push(true);
            continue;
        };
        let zl = local_layout(l).map_err(|e| format!("pants face {f}: {e}"))?;
        let side_len = [l[2], l[0], l[1]];
        let mut ring: Vec<PolyV> = (0..3).map(|k| PolyV { id: tv[k], pos: k as f64 }).collect();
        for c in chs {
            for x in [c.0, c.1] {
                // a snapped end is a corner, already on the ring
                if !ring.iter().any(|r| r.id == x.id) {
                    ring.push(x);
                }
            }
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
            let agree = |v: Option<u8>, x: u8| -> Result<Option<u8>, String> {
                match v {
                    Some(y) if y != x => Err(format!("pants face {f}: a piece lies left of one seam and right of another")),
                    _ => Ok(Some(x)),
                }
            };
            // arc(a, b) closes with the chord b -> a: right of the walk (H2); arc(b, a) left (H1)
            polys.push((ring_arc(&p, ia, ib), agree(vote, 1)?, Some(c.2)));
            polys.push((ring_arc(&p, ib, ia), agree(vote, 0)?, Some(c.2)));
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
        let side_of = |a: &PolyV, b: &PolyV| shared_side(a.pos, b.pos);
        // hyperbolic length between two points of the face: along a side, its fraction of the
        // side's length (what the neighbour across it uses); else in this face's layout
        let len_between = |a: &PolyV, b: &PolyV, za: C64, zb: C64| -> f64 {
            let along = |a: &PolyV, b: &PolyV| side_of(a, b).map(|k| ((if b.pos == 0.0 { 3.0 } else { b.pos }) - a.pos) * side_len[k]);
            along(a, b).or_else(|| along(b, a)).unwrap_or_else(|| distance(za, zb))
        };
        for (p, vote, vseam) in &polys {
            let n = p.len();
            let zs: Vec<C64> = p.iter().map(zc).collect();
            let kl: Vec<C64> = zs.iter().map(|&z| to_klein(z)).collect();
            let mut m = C64::ZERO;
            for k in &kl {
                m += *k;
            }
            let m = m.scale(1.0 / n as f64);
            let zcen = m.scale(1.0 / (1.0 + (1.0 - m.norm_sqr()).max(0.0).sqrt()));
            // the fan: from the Klein centroid, unless one of its triangles is flat (a sliver
            // piece, e.g. of a needle face the cutting curves left), then from the polygon
            // vertex whose fan has the best worst triangle (no Steiner point, no flat triangle
            // unless three corners are collinear)
            let apex = {
                let quality = |x: C64, y: C64, w: C64| -> f64 {
                    let l2 = (y - x).norm_sqr().max((w - y).norm_sqr()).max((x - w).norm_sqr());
                    if l2 > 0.0 {
                        (y - x).cross(w - x) / l2
                    } else {
                        0.0
                    }
                };
                let qc = (0..n).map(|i| quality(m, kl[i], kl[(i + 1) % n])).fold(f64::INFINITY, f64::min);
                if qc >= FLAT_PIECE {
                    None
                } else {
                    let fan = |i: usize| (1..n - 1).map(|d| quality(kl[i], kl[(i + d) % n], kl[(i + d + 1) % n])).fold(f64::INFINITY, f64::min);
                    let (bi, bq) = (0..n).map(|i| (i, fan(i))).fold((0, f64::NEG_INFINITY), |b, x| if x.1 > b.1 { x } else { b });
                    if bq > qc {
                        Some(bi)
                    } else {
                        None
                    }
                }
            };
            if let Some(i) = apex {
                for d in 1..n - 1 {
                    let (x, y, w) = (i, (i + d) % n, (i + d + 1) % n);
                    let (px, py, pw) = (&p[x], &p[y], &p[w]);
                    tris.push([px.id, py.id, pw.id]);
                    flen.push([len_between(py, pw, zs[y], zs[w]), len_between(pw, px, zs[w], zs[x]), len_between(px, py, zs[x], zs[y])]);
                    origin.push(f);
                    local.push([zs[x], zs[y], zs[w]]);
                    votes.push(*vote);
                    vote_seam.push(*vseam);
                    whole.push(false);
                }
                continue;
            }
            let cid = next;
            next += 1;
            if has_pos {
                let mut c = [0.0; 3];
                for v in p {
                    let q = pos[v.id as usize];
                    for k in 0..3 {
                        c[k] += q[k] / n as f64;
                    }
                }
                pos.push(c);
            }
            for i in 0..n {
                let (a, b) = (&p[i], &p[(i + 1) % n]);
                let (za, zb) = (zs[i], zs[(i + 1) % n]);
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
                whole.push(false);
            }
        }
    }
    // the faces along seam segments on mesh edges vote by the orientation of that edge
    if !edge_votes.is_empty() {
        for f in 0..tris.len() {
            let t = tris[f];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (x, j) = if let Some(&j) = edge_votes.get(&(a, b)) {
                    (0u8, j)
                } else if let Some(&j) = edge_votes.get(&(b, a)) {
                    (1u8, j)
                } else {
                    continue;
                };
                if votes[f].is_some_and(|y| y != x) {
                    return Err(format!("pants face {}: a face lies left of one seam and right of another", origin[f]));
                }
                votes[f] = Some(x);
                vote_seam[f] = Some(j);
                if whole[f] {
                    local[f] = local_layout(flen[f]).map_err(|e| format!("pants face {}: {e}", origin[f]))?;
                }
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
    let he = HalfEdges::new(&tris, next as usize)?;
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            // each interior edge once, from its smaller-tail half-edge
            if a > b || seam_edges.contains(&(a.min(b), a.max(b))) {
                continue;
            }
            if let Some((g, _)) = he.find(b, a) {
                let (ra, rb) = (find(&mut parent, f), find(&mut parent, g));
                parent[ra] = rb;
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
    let mut collapsed = 0usize;
    let (mut flipped, mut flat_removed, mut flat_left) = (0usize, 0usize, 0usize);
    for (hl, hex) in [(0u8, h1), (1u8, h2)] {
        let mut map: Vec<u32> = vec![u32::MAX; next as usize];
        let mut n_map = 0u32;
        let mut mt: Vec<[u32; 3]> = Vec::new();
        let mut mp: Vec<[f64; 3]> = Vec::new();
        let mut ml: Vec<[f64; 3]> = Vec::new();
        let mut mo: Vec<usize> = Vec::new();
        // per face of the mesh: its triangle in the cut, and whether it may seed the layout
        let mut gf: Vec<usize> = Vec::new();
        let mut seedable: Vec<bool> = Vec::new();
        for f in (0..nt).filter(|&f| label[f] == hl) {
            let t = tris[f];
            let mut n3 = [0u32; 3];
            for k in 0..3 {
                let m = &mut map[t[k] as usize];
                if *m == u32::MAX {
                    *m = n_map;
                    n_map += 1;
                    if has_pos {
                        mp.push(pos[t[k] as usize]);
                    }
                }
                n3[k] = *m;
            }
            // H2 = the mirror of H1 in the seam `mirror_seam` (the common perpendicular of the
            // first two lines): its layout starts from a piece across that seam
            let along = hl == 0 || vote_seam[f] == Some(mirror_seam);
            seedable.push(votes[f].is_some() && along && frames.contains_key(&origin[f]));
            gf.push(f);
            mt.push(n3);
            ml.push(flen[f]);
            mo.push(origin[f]);
        }
        let mut corners = feet.map(|v| map.get(v as usize).copied().unwrap_or(u32::MAX));
        if corners.contains(&u32::MAX) {
            return Err(format!("hexagon {hl}: a seam foot is not a vertex of its mesh"));
        }
        let (kept, n_mesh) = collapse_tiny_edges(&mut mt, &mut ml, &mut mp, &mut corners, n_map as usize);
        collapsed += n_map as usize - n_mesh;
        let gf: Vec<usize> = kept.iter().map(|&i| gf[i]).collect();
        let seedable: Vec<bool> = kept.iter().map(|&i| seedable[i]).collect();
        mo = kept.iter().map(|&i| mo[i]).collect();
        // flat faces: their side opposite the ≈π corner flipped (intrinsic, metric unchanged);
        // a flipped face no longer is its piece, so it does not seed the layout
        let mut touched = vec![false; mt.len()];
        let mut removed = vec![false; mt.len()];
        let (nf, nr, left) = flip::flip_flat_faces(&mut mt, &mut ml, &mut touched, &mut removed, &corners, flip_flat);
        flipped += nf;
        flat_removed += nr;
        flat_left += left;
        let keep_f: Vec<usize> = (0..mt.len()).filter(|&i| !removed[i]).collect();
        let (mt, ml) = (keep_f.iter().map(|&i| mt[i]).collect::<Vec<_>>(), keep_f.iter().map(|&i| ml[i]).collect::<Vec<_>>());
        let mo: Vec<usize> = keep_f.iter().map(|&i| mo[i]).collect();
        let gf: Vec<usize> = keep_f.iter().map(|&i| gf[i]).collect();
        let seedable: Vec<bool> = keep_f.iter().map(|&i| seedable[i] && !touched[i]).collect();
        let sf = seedable.iter().position(|&x| x).ok_or_else(|| format!("hexagon {hl}: no piece along a seam to start its layout"))?;
        // the seed's corners in the hexagon frame
        let global_f = gf[sf];
        // the developed corners of its pants face: local_layout(pants face) -> hexagon frame
        let to_frame = local_to_frame(&frames[&origin[global_f]]);
        let zseed = local[global_f].map(&to_frame);
        let zz = develop(&mt, &ml, n_mesh, sf, zseed)?;
        let poincare: Vec<[f64; 2]> = zz.iter().map(|z| [z.re, z.im]).collect();
        let klein_pts: Vec<[f64; 2]> = zz.iter().map(|&z| klein(z)).collect();
        let report = verify::pants::hexagon_mesh(&mt, &ml, &corners, &poincare, &hex.poincare);
        meshes.push(HexagonMesh { triangles: mt, positions: mp, face_lengths: ml, face_origin: mo, corners, poincare, klein: klein_pts, report });
    }
    Ok(PantsSeams { seams, meshes, split_faces: chords.len(), snapped: 0, max_snap_fraction: 0.0, edge_segments, collapsed_vertices: collapsed, resolved: 0, max_resolve_shift: 0.0, min_segment: 0.0, flipped_edges: flipped, flat_faces_removed: flat_removed, flat_faces_left: flat_left })
}

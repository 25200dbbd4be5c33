//! The pants' cut (module doc of [`super`]): the mesh refined along the traced simple closed
//! geodesics (each crossing of an edge becomes a vertex, each face split along its chords)
//! and sliced along them into the pants' meshes ([`Cut`]).
use super::super::geodesics::{Charts, TracedGeodesic};
use super::super::PantsError;
use super::{ring_arc, shared_side, side_pos, Side};
use crate::hyperbolic::poincare::{distance, to_klein};
use crate::hyperbolic::C64;
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId};
use std::collections::{HashMap, VecDeque};

/// The mesh refined along the geodesics and sliced along them.
#[derive(Debug, Clone)]
pub(crate) struct Cut {
    pub refined_triangles: Vec<[u32; 3]>,
    pub n_refined_vertices: usize,
    pub positions: Vec<[f64; 3]>,
    pub face_lengths: Vec<[f64; 3]>,
    pub face_origin: Vec<FaceId>,
    /// Per refined face and side k: the original half-edge this side lies on.
    pub face_sides: Vec<[Option<HalfedgeId>; 3]>,
    /// Per refined face and side k: the chord (geodesic, segment) it is, if any.
    pub face_chords: Vec<[Option<(usize, usize)>; 3]>,
    pub sliced_triangles: Vec<[u32; 3]>,
    pub sliced_to_refined: Vec<u32>,
    pub sliced_mesh: HalfEdgeMesh,
    pub face_pants: Vec<usize>,
    pub pants_faces: Vec<Vec<usize>>,
    /// Per pants: (curve, side) of its boundaries, in the order found.
    pub pants_boundaries: Vec<Vec<(usize, Side)>>,
    /// Per pants: the surface boundary loops (index into `HalfEdgeMesh::boundary_loops`) it
    /// carries.
    pub pants_surface_boundaries: Vec<Vec<usize>>,
    /// Per original interior half-edge along a surface boundary: its boundary loop.
    pub boundary_loop_of: HashMap<HalfedgeId, usize>,
    /// Refined vertex of each crossing (geodesic, exit of segment i).
    pub crossing_id: HashMap<(usize, usize), u32>,
    /// Segments per geodesic.
    pub n_segments: Vec<usize>,
}

impl Cut {
    /// Pants `p` as a mesh of its own: its faces' triangles with the vertices renumbered in
    /// order of first appearance, their positions (when the cut has positions), the faces'
    /// hyperbolic lengths, and the vertex count.
    pub(crate) fn pants_mesh(&self, p: usize) -> (Vec<[u32; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>, usize) {
        let faces = &self.pants_faces[p];
        let mut map: HashMap<u32, u32> = HashMap::new();
        let mut tris = Vec::with_capacity(faces.len());
        let mut pos = Vec::new();
        let mut fl = Vec::with_capacity(faces.len());
        for &f in faces {
            let t = self.sliced_triangles[f];
            let mut nt = [0u32; 3];
            for k in 0..3 {
                let next = map.len() as u32;
                nt[k] = *map.entry(t[k]).or_insert_with(|| {
                    if !self.positions.is_empty() {
                        pos.push(self.positions[self.sliced_to_refined[t[k] as usize] as usize]);
                    }
                    next
                });
            }
            tris.push(nt);
            fl.push(self.face_lengths[f]);
        }
        (tris, pos, fl, map.len())
    }

    /// The refined vertex where segment `si` of geodesic `gi` enters its face.
    pub fn entry_vertex(&self, gi: usize, si: usize) -> Option<u32> {
        let n = *self.n_segments.get(gi)?;
        self.crossing_id.get(&(gi, (si + n - 1) % n)).copied()
    }
}

#[derive(Clone, Copy)]
struct PolyVertex {
    id: u32,
    /// Position along the face boundary (k + s); NaN for none.
    pos: f64,
}

pub(super) fn refine_and_cut(charts: &Charts, geos: &[&TracedGeodesic], positions: Option<&[[f64; 3]]>) -> Result<Cut, PantsError> {
    let mesh = charts.mesh();
    let layout = charts.layout;
    let nv = mesh.n_vertices();
    let mut n_vertices = nv as u32;
    // crossing vertex ids: (geodesic, crossing index = exit of segment i)
    let mut crossing_id: HashMap<(usize, usize), u32> = HashMap::new();
    let mut vpos: Vec<[f64; 3]> = positions.map(|p| p.to_vec()).unwrap_or_default();
    // per face chords: (entry vertex, entry pos, exit vertex, exit pos, geodesic, segment)
    let mut face_chords: HashMap<usize, Vec<(PolyVertex, PolyVertex, usize, usize)>> = HashMap::new();
    for (gi, gd) in geos.iter().enumerate() {
        let n = gd.segments.len();
        for (i, s) in gd.segments.iter().enumerate() {
            let key = (gi, i);
            if let std::collections::hash_map::Entry::Vacant(e) = crossing_id.entry(key) {
                e.insert(n_vertices);
                if let Some(p) = positions {
                    let (a, b) = (p[mesh.tail(s.exit).idx()], p[mesh.head(s.exit).idx()]);
                    vpos.push([0, 1, 2].map(|k| a[k] + s.exit_s * (b[k] - a[k])));
                }
                n_vertices += 1;
            }
            let prev = (i + n - 1) % n;
            let entry_id = *crossing_id.entry((gi, prev)).or_insert_with(|| {
                let id = n_vertices;
                n_vertices += 1;
                if let Some(p) = positions {
                    let ps = &gd.segments[prev];
                    let (a, b) = (p[mesh.tail(ps.exit).idx()], p[mesh.head(ps.exit).idx()]);
                    vpos.push([0, 1, 2].map(|k| a[k] + ps.exit_s * (b[k] - a[k])));
                }
                id
            });
            let exit_id = crossing_id[&key];
            face_chords.entry(s.face.idx()).or_default().push((
                PolyVertex { id: entry_id, pos: side_pos(s.entry, s.entry_s) },
                PolyVertex { id: exit_id, pos: side_pos(s.exit, s.exit_s) },
                gi,
                i,
            ));
        }
    }
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let mut flen: Vec<[f64; 3]> = Vec::new();
    let mut forigin: Vec<FaceId> = Vec::new();
    let mut fsides: Vec<[Option<HalfedgeId>; 3]> = Vec::new();
    let mut fchords: Vec<[Option<(usize, usize)>; 3]> = Vec::new();
    let lengths = &layout.lengths;
    for f in 0..mesh.n_faces() {
        let fv = mesh.face_vertices(FaceId::from_idx(f));
        let corner = |k: usize| PolyVertex { id: fv[k].0, pos: k as f64 };
        let Some(chs) = face_chords.get(&f) else {
            tris.push([fv[0].0, fv[1].0, fv[2].0]);
            let es = mesh.face_edges(FaceId::from_idx(f));
            flen.push([lengths[es[1].idx()], lengths[es[2].idx()], lengths[es[0].idx()]]);
            forigin.push(FaceId::from_idx(f));
            fsides.push([0, 1, 2].map(|k| Some(HalfedgeId::from_idx(3 * f + k))));
            fchords.push([None; 3]);
            continue;
        };
        // boundary points sorted
        let mut ring: Vec<PolyVertex> = (0..3).map(corner).collect();
        for c in chs {
            ring.push(c.0);
            ring.push(c.1);
        }
        ring.sort_by(|a, b| a.pos.total_cmp(&b.pos));
        ring.dedup_by(|a, b| a.id == b.id);
        let mut polys: Vec<Vec<PolyVertex>> = vec![ring];
        let mut chord_of: HashMap<(u32, u32), (usize, usize)> = HashMap::new();
        for c in chs {
            chord_of.insert((c.0.id, c.1.id), (c.2, c.3));
            chord_of.insert((c.1.id, c.0.id), (c.2, c.3));
            let pi = polys
                .iter()
                .position(|p| p.iter().any(|v| v.id == c.0.id) && p.iter().any(|v| v.id == c.1.id))
                .ok_or_else(|| PantsError::Trace { word: geos[c.2].word.clone(), detail: format!("face {f}: chord end points not on one piece (crossing chords)") })?;
            let p = polys.swap_remove(pi);
            let ia = p.iter().position(|v| v.id == c.0.id).unwrap_or(0);
            let ib = p.iter().position(|v| v.id == c.1.id).unwrap_or(0);
            polys.push(ring_arc(&p, ia, ib));
            polys.push(ring_arc(&p, ib, ia));
        }
        // chart coordinates of the points in this face
        let zc = |v: &PolyVertex| -> C64 {
            let k = v.pos.floor() as usize;
            let s = v.pos - k as f64;
            // the face's own frame (near the origin; its domain copy may lie within 1e-7 of
            // the circle, where chord and spoke lengths would lose ε/(1 − |z|))
            if s == 0.0 && k < 3 && v.id == fv[k].0 {
                charts.local_corners(f)[k]
            } else {
                charts.local_side_point(HalfedgeId::from_idx(3 * f + k.min(2)), s)
            }
        };
        // both on side k (b may be the corner k+1 at pos k+1)
        let side_of = |a: &PolyVertex, b: &PolyVertex| shared_side(a.pos, b.pos);
        let es = mesh.face_edges(FaceId::from_idx(f));
        for p in &polys {
            let zs: Vec<C64> = p.iter().map(zc).collect();
            let kl: Vec<C64> = zs.iter().map(|&z| to_klein(z)).collect();
            let mut m = C64::ZERO;
            for k in &kl {
                m += *k;
            }
            let m = m.scale(1.0 / kl.len() as f64);
            let zcen = m.scale(1.0 / (1.0 + (1.0 - m.norm_sqr()).max(0.0).sqrt()));
            let cid = n_vertices;
            n_vertices += 1;
            if let Some(ps) = positions {
                let mut c = [0.0; 3];
                for v in p {
                    let q = if (v.id as usize) < nv { ps[v.id as usize] } else { vpos[v.id as usize] };
                    for k in 0..3 {
                        c[k] += q[k] / p.len() as f64;
                    }
                }
                vpos.push(c);
            }
            for i in 0..p.len() {
                let (a, b) = (&p[i], &p[(i + 1) % p.len()]);
                let side = side_of(a, b);
                let lab = match side {
                    Some(k) => {
                        let sb = if b.pos == 0.0 { 3.0 } else { b.pos };
                        (sb - a.pos) * lengths[es[k].idx()]
                    }
                    None => distance(zs[i], zs[(i + 1) % p.len()]),
                };
                let lca = distance(zcen, zs[i]);
                let lbc = distance(zs[(i + 1) % p.len()], zcen);
                tris.push([cid, a.id, b.id]);
                flen.push([lab, lbc, lca]);
                forigin.push(FaceId::from_idx(f));
                fsides.push([None, side.map(|k| HalfedgeId::from_idx(3 * f + k)), None]);
                fchords.push([None, if side.is_none() { chord_of.get(&(a.id, b.id)).copied() } else { None }, None]);
            }
        }
    }
    let refined = HalfEdgeMesh::from_triangles(n_vertices as usize, &tris)?;
    // cut along chord edges
    let mut cut_edges: Vec<EdgeId> = Vec::new();
    for (f, ch) in fchords.iter().enumerate() {
        if ch[1].is_some() {
            cut_edges.push(refined.edge(HalfedgeId::from_idx(3 * f + 1)));
        }
    }
    let sliced = crate::topology::cut::slice(&refined, &cut_edges)?;
    let sm = &sliced.mesh;
    // components of faces
    let nf = tris.len();
    let mut comp = vec![usize::MAX; nf];
    let mut pants_faces: Vec<Vec<usize>> = Vec::new();
    for f0 in 0..nf {
        if comp[f0] != usize::MAX {
            continue;
        }
        let c = pants_faces.len();
        let mut list = vec![f0];
        comp[f0] = c;
        let mut q = VecDeque::from([f0]);
        while let Some(f) = q.pop_front() {
            for k in 0..3 {
                let t = sm.twin(HalfedgeId::from_idx(3 * f + k));
                if let Some(g) = sm.face(t) {
                    if comp[g.idx()] == usize::MAX {
                        comp[g.idx()] = c;
                        list.push(g.idx());
                        q.push_back(g.idx());
                    }
                }
            }
        }
        pants_faces.push(list);
    }
    // boundaries: chord sides per pants, with orientation
    let mut pants_boundaries: Vec<Vec<(usize, Side)>> = vec![Vec::new(); pants_faces.len()];
    for (f, ch) in fchords.iter().enumerate() {
        if let Some((gi, si)) = ch[1] {
            // side 1 of face f runs a -> b (corners 1 -> 2); the trace runs entry -> exit
            let a = tris[f][1];
            let entry_id = crossing_id[&(gi, (si + geos[gi].segments.len() - 1) % geos[gi].segments.len())];
            let side = if a == entry_id { Side::Left } else { Side::Right };
            let p = comp[f];
            if !pants_boundaries[p].contains(&(gi, side)) {
                pants_boundaries[p].push((gi, side));
            }
        }
    }
    // surface boundaries per pants
    let mut boundary_loop_of: HashMap<HalfedgeId, usize> = HashMap::new();
    for (j, bl) in mesh.boundary_loops().iter().enumerate() {
        for &h in bl {
            boundary_loop_of.insert(h, j);
        }
    }
    let mut pants_surface_boundaries: Vec<Vec<usize>> = vec![Vec::new(); pants_faces.len()];
    for (f, sides) in fsides.iter().enumerate() {
        for h in sides.iter().flatten() {
            if let Some(&j) = boundary_loop_of.get(h) {
                if !pants_surface_boundaries[comp[f]].contains(&j) {
                    pants_surface_boundaries[comp[f]].push(j);
                }
            }
        }
    }
    for v in pants_surface_boundaries.iter_mut() {
        v.sort_unstable();
    }
    let sliced_to_refined: Vec<u32> = sliced.to_original.iter().map(|v| v.0).collect();
    Ok(Cut {
        refined_triangles: tris,
        n_refined_vertices: n_vertices as usize,
        positions: vpos,
        face_lengths: flen,
        face_origin: forigin,
        face_sides: fsides,
        face_chords: fchords,
        sliced_triangles: sliced.triangles.clone(),
        sliced_to_refined,
        sliced_mesh: sliced.mesh.clone(),
        face_pants: comp,
        pants_faces,
        pants_boundaries,
        pants_surface_boundaries,
        boundary_loop_of,
        n_segments: geos.iter().map(|g| g.segments.len()).collect(),
        crossing_id,
    })
}

//! The hexagon meshes' tiny-edge collapse and their isometric layout from face lengths
//! (best-conditioned vertex first), for [`super`].
use super::*;
use crate::mesh::buckets::Buckets;

/// Edges of a hexagon mesh shorter than this times the mean longest side of its faces (and,
/// at one of its six corners, than this times the longest side of every face at their ends
/// that is not tiny itself) are collapsed ([`collapse_tiny_edges`]).
pub const TINY_EDGE: f64 = 1e-8;

/// Collapse the edges of a hexagon mesh shorter than [`TINY_EDGE`] times its mean face size:
/// the cutting curves, where they pass within rounding of a mesh vertex (the symmetric
/// `genus_surface` meshes: 1e-15 to 1e-11), leave faces of that size, whose layout from lengths
/// cannot be strictly counter-clockwise in f64. Shortest first, an edge is contracted into its
/// smaller vertex when the link condition holds (the two ends' common neighbours are exactly
/// the third corners of the faces on the edge, and an interior edge does not join two boundary
/// vertices), so the mesh stays a manifold disk; its one or two faces are dropped, the others
/// keep their lengths (off by at most the edge). Vertex ids are compacted, `pos` and `corners`
/// follow (an edge joining two corners is kept). Returns the kept faces (indices into the
/// input) and the vertex count after.
pub(super) fn collapse_tiny_edges(tris: &mut Vec<[u32; 3]>, lengths: &mut Vec<[f64; 3]>, pos: &mut Vec<[f64; 3]>, corners: &mut [u32; 6], nv: usize) -> (Vec<usize>, usize) {
    let all: Vec<usize> = (0..tris.len()).collect();
    if tris.is_empty() {
        return (all, nv);
    }
    let mean = lengths.iter().map(|l| l[0].max(l[1]).max(l[2])).sum::<f64>() / lengths.len() as f64;
    let delta = TINY_EDGE * mean;
    // the tiny sides, shortest first (ties by face, side)
    let mut tiny: Vec<(f64, usize, usize)> = Vec::new();
    for (f, l) in lengths.iter().enumerate() {
        for k in 0..3 {
            if l[k] < delta {
                tiny.push((l[k], f, k));
            }
        }
    }
    if tiny.is_empty() {
        return (all, nv);
    }
    tiny.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut alive = vec![true; tris.len()];
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); nv];
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            faces_of[v as usize].push(f);
        }
    }
    // a vertex's neighbours with the number of alive faces on each edge
    let ring = |v: usize, tris: &[[u32; 3]], alive: &[bool], faces_of: &[Vec<usize>]| -> Vec<(u32, usize)> {
        let mut out: Vec<(u32, usize)> = Vec::new();
        for &f in &faces_of[v] {
            if !alive[f] {
                continue;
            }
            for &w in &tris[f] {
                if w as usize != v {
                    match out.iter_mut().find(|x| x.0 == w) {
                        Some(x) => x.1 += 1,
                        None => out.push((w, 1)),
                    }
                }
            }
        }
        out
    };
    let mut merged = vec![u32::MAX; nv];
    let mut n_merged = 0usize;
    for &(len, f, k) in &tiny {
        if !alive[f] {
            continue;
        }
        let (a, b) = (tris[f][(k + 1) % 3] as usize, tris[f][(k + 2) % 3] as usize);
        // at a corner (a seam foot), tiny also against the faces at its ends (those that are
        // not tiny themselves): the faces moved keep their lengths, so their angles at the
        // merged vertex move by about the edge over their size (a 2.8e-11 edge beside the 1e-5
        // pieces a seam cuts at a foot turned a right corner by 5e-6 on genus_surface(2, 140))
        let at_corner = corners.contains(&(a as u32)) || corners.contains(&(b as u32));
        let local = if !at_corner {
            f64::INFINITY
        } else {
            faces_of[a]
            .iter()
            .chain(faces_of[b].iter())
            .filter(|&&g| alive[g])
            .map(|&g| lengths[g][0].max(lengths[g][1]).max(lengths[g][2]))
            .filter(|&m| m >= delta)
            .fold(f64::INFINITY, f64::min)
        };
        if len > TINY_EDGE * local {
            continue;
        }
        let (keep, gone) = (a.min(b), a.max(b));
        if corners.contains(&(gone as u32)) && corners.contains(&(keep as u32)) {
            continue;
        }
        let (ra, rb) = (ring(a, tris, &alive, &faces_of), ring(b, tris, &alive, &faces_of));
        // link condition: the common neighbours are the third corners of the faces on the edge
        let shared: Vec<usize> = faces_of[a].iter().copied().filter(|&g| alive[g] && tris[g].contains(&(b as u32))).collect();
        let third: Vec<u32> = shared.iter().map(|&g| *tris[g].iter().find(|&&w| w as usize != a && w as usize != b).unwrap_or(&u32::MAX)).collect();
        let common: Vec<u32> = ra.iter().map(|x| x.0).filter(|w| *w as usize != b && rb.iter().any(|y| y.0 == *w)).collect();
        if common.len() != third.len() || common.iter().any(|w| !third.contains(w)) {
            continue;
        }
        // no pinch: two boundary vertices only along a boundary edge
        let boundary = |r: &[(u32, usize)]| r.iter().any(|x| x.1 == 1);
        if shared.len() == 2 && boundary(&ra) && boundary(&rb) {
            continue;
        }
        for &g in &shared {
            alive[g] = false;
        }
        let moved: Vec<usize> = faces_of[gone].iter().copied().filter(|&g| alive[g]).collect();
        for &g in &moved {
            for w in tris[g].iter_mut() {
                if *w as usize == gone {
                    *w = keep as u32;
                }
            }
        }
        faces_of[keep].extend(moved);
        merged[gone] = keep as u32;
        n_merged += 1;
        for c in corners.iter_mut() {
            if *c as usize == gone {
                *c = keep as u32;
            }
        }
    }
    if n_merged == 0 {
        return (all, nv);
    }
    // compact the vertex ids
    let mut newid = vec![u32::MAX; nv];
    let mut n = 0u32;
    let mut new_pos = Vec::new();
    for v in 0..nv {
        if merged[v] == u32::MAX {
            newid[v] = n;
            n += 1;
            if !pos.is_empty() {
                new_pos.push(pos[v]);
            }
        }
    }
    let kept: Vec<usize> = (0..tris.len()).filter(|&f| alive[f]).collect();
    *tris = kept.iter().map(|&f| tris[f].map(|v| newid[v as usize])).collect();
    *lengths = kept.iter().map(|&f| lengths[f]).collect();
    if !pos.is_empty() {
        *pos = new_pos;
    }
    for c in corners.iter_mut() {
        *c = newid[*c as usize];
    }
    (kept, n as usize)
}

/// Half-edges of a triangle list by tail vertex (compressed rows, built in linear time): the
/// twin of a side is found among the few half-edges leaving its head.
pub(super) struct HalfEdges {
    /// Per tail vertex the (head, face, side) of its half-edges.
    rows: Buckets<(u32, usize, usize)>,
}

impl HalfEdges {
    pub(super) fn new(tris: &[[u32; 3]], nv: usize) -> Result<HalfEdges, String> {
        if let Some(&v) = tris.iter().flatten().find(|&&v| v as usize >= nv) {
            return Err(format!("vertex {v} out of range ({nv} vertices)"));
        }
        Ok(HalfEdges { rows: Buckets::new(nv, tris.iter().enumerate().flat_map(|(f, t)| (0..3).map(move |k| (t[k] as usize, (t[(k + 1) % 3], f, k))))) })
    }

    /// The (face, side) of the half-edge `a → b`.
    pub(super) fn find(&self, a: u32, b: u32) -> Option<(usize, usize)> {
        let a = a as usize;
        self.rows.of(a).iter().find(|x| x.0 == b).map(|x| (x.1, x.2))
    }
}

/// A vertex to place from a face whose other two corners are placed ([`develop`]).
#[derive(PartialEq)]
pub(super) struct Placement {
    /// The known side's length over the face's longest side.
    pub(super) quality: f64,
    pub(super) face: usize,
    pub(super) side: usize,
}

impl Eq for Placement {}

impl PartialOrd for Placement {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Placement {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.quality.total_cmp(&o.quality).then_with(|| o.face.cmp(&self.face)).then_with(|| o.side.cmp(&self.side))
    }
}

/// Isometric layout of a disk mesh from its face lengths, from face `seed` placed at `zseed`:
/// each vertex is placed from the face, among those with two corners placed, whose known side
/// is the longest relative to its longest side (best first; ties by face). A vertex placed
/// across a side `s·L` long from a corner `L` away is off by about `ε L/s` (the angle from
/// lengths at the side loses `ε/s`): breadth first, the slivers left by cutting curves that
/// pass within 1e-9 of mesh vertices (the symmetric `genus_surface` meshes) put far vertices
/// 1e-4 off; across a long side the same sliver costs nothing.
pub(super) fn develop(tris: &[[u32; 3]], lengths: &[[f64; 3]], nv: usize, seed: usize, zseed: [C64; 3]) -> Result<Vec<C64>, String> {
    let he = HalfEdges::new(tris, nv)?;
    let mut z: Vec<Option<C64>> = vec![None; nv];
    let mut heap: std::collections::BinaryHeap<Placement> = std::collections::BinaryHeap::new();
    let candidates = |v: usize, z: &[Option<C64>], heap: &mut std::collections::BinaryHeap<Placement>| {
        for &(_, f, k) in he.rows.of(v) {
            let t = tris[f];
            // the two sides of f at v: k (v -> next) and k + 2 (previous -> v)
            for side in [k, (k + 2) % 3] {
                let (p, q, c) = (t[side] as usize, t[(side + 1) % 3] as usize, t[(side + 2) % 3] as usize);
                if z[p].is_some() && z[q].is_some() && z[c].is_none() {
                    let l = lengths[f];
                    let longest = l[0].max(l[1]).max(l[2]);
                    let quality = if longest > 0.0 { l[(side + 2) % 3] / longest } else { 0.0 };
                    heap.push(Placement { quality: if quality.is_finite() { quality } else { 0.0 }, face: f, side });
                }
            }
        }
    };
    for k in 0..3 {
        z[tris[seed][k] as usize] = Some(zseed[k]);
    }
    for k in 0..3 {
        candidates(tris[seed][k] as usize, &z, &mut heap);
    }
    let mut last_err = None;
    while let Some(c) = heap.pop() {
        let t = tris[c.face];
        let target = t[(c.side + 2) % 3] as usize;
        if z[target].is_some() {
            continue;
        }
        let (Some(za), Some(zb)) = (z[t[c.side] as usize], z[t[(c.side + 1) % 3] as usize]) else { continue };
        match place_third(za, zb, rotated(lengths[c.face], c.side)) {
            Ok(p) => {
                z[target] = Some(p);
                candidates(target, &z, &mut heap);
            }
            Err(e) => last_err = Some(format!("hexagon face {}: {e}", c.face)),
        }
    }
    z.into_iter()
        .enumerate()
        .map(|(v, x)| x.ok_or_else(|| format!("vertex {v} not reached by the layout (the mesh is not connected{})", last_err.as_ref().map(|e| format!("; {e}")).unwrap_or_default())))
        .collect()
}

//! Structural validity of a triangle mesh given as plain arrays.
//!
//! [`mesh_problems`] lists every defect, [`mesh_summary`] adds counts, [`check_mesh`] turns it
//! into one [`Check`] whose value is the number of problems (tolerance 0).
//!
//! Checked: every index is in range; every coordinate is finite; no face repeats a vertex; no
//! two faces use the same three vertices; every undirected edge lies in at most two faces;
//! the two faces of an interior edge traverse it in opposite directions (consistent
//! orientation); the faces around each vertex form a single fan (vertex manifoldness).
use crate::check::Check;
use serde::{Deserialize, Serialize};

/// One structural defect, naming the elements involved.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum MeshProblem {
    /// `face` corner `corner` refers to `vertex`, which is not `< n_vertices`.
    IndexOutOfRange {
        /// The face.
        face: usize,
        /// Its corner (0, 1, 2).
        corner: usize,
        /// The bad index.
        vertex: u32,
    },
    /// A vertex has a NaN or infinite coordinate.
    NonFiniteCoordinate {
        /// The vertex.
        vertex: usize,
    },
    /// A face uses the same vertex twice.
    RepeatedVertex {
        /// The face.
        face: usize,
        /// The repeated vertex.
        vertex: u32,
    },
    /// Two faces have the same vertex set.
    DuplicateFace {
        /// The later face.
        face: usize,
        /// The earlier face with the same vertices.
        first: usize,
    },
    /// An undirected edge lies in more than two faces.
    NonManifoldEdge {
        /// Smaller endpoint.
        a: u32,
        /// Larger endpoint.
        b: u32,
        /// The incident faces.
        faces: Vec<usize>,
    },
    /// Two faces traverse the edge `tail → head` in the same direction.
    InconsistentOrientation {
        /// Tail of the commonly traversed direction.
        tail: u32,
        /// Head of it.
        head: u32,
        /// The two faces.
        faces: [usize; 2],
    },
    /// The faces around a vertex form more than one fan (e.g. two cones touching at a point).
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
        /// The number of fans.
        fans: usize,
    },
}

impl std::fmt::Display for MeshProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshProblem::IndexOutOfRange { face, corner, vertex } => {
                write!(f, "face {face} corner {corner} refers to missing vertex {vertex}")
            }
            MeshProblem::NonFiniteCoordinate { vertex } => write!(f, "vertex {vertex} has a non-finite coordinate"),
            MeshProblem::RepeatedVertex { face, vertex } => write!(f, "face {face} repeats vertex {vertex}"),
            MeshProblem::DuplicateFace { face, first } => write!(f, "face {face} duplicates face {first}"),
            MeshProblem::NonManifoldEdge { a, b, faces } => {
                write!(f, "edge {a}-{b} lies in {} faces {:?}", faces.len(), faces)
            }
            MeshProblem::InconsistentOrientation { tail, head, faces } => write!(
                f,
                "faces {} and {} both traverse edge {tail}->{head} (inconsistent orientation)",
                faces[0], faces[1]
            ),
            MeshProblem::NonManifoldVertex { vertex, fans } => {
                write!(f, "vertex {vertex} is shared by {fans} separate fans of faces")
            }
        }
    }
}

/// Counts and problems of a mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshSummary {
    /// `positions.len()`.
    pub n_vertices: usize,
    /// `triangles.len()`.
    pub n_faces: usize,
    /// Distinct undirected edges of the valid faces.
    pub n_edges: usize,
    /// Edges in exactly one face.
    pub n_boundary_edges: usize,
    /// Vertices referenced by no valid face.
    pub n_isolated_vertices: usize,
    /// Connected components of the valid faces (through shared vertices).
    pub n_components: usize,
    /// `V − E + F` with V the referenced vertices, over the valid faces.
    pub euler_characteristic: i64,
    /// Every defect found, in a deterministic order.
    pub problems: Vec<MeshProblem>,
}

impl MeshSummary {
    /// One check: value = number of problems, tolerance 0; the detail lists the counts and the
    /// first few problems.
    pub fn check(&self) -> Check {
        let mut detail = format!(
            "V={} F={} E={} boundary_edges={} isolated={} components={} chi={}",
            self.n_vertices,
            self.n_faces,
            self.n_edges,
            self.n_boundary_edges,
            self.n_isolated_vertices,
            self.n_components,
            self.euler_characteristic
        );
        for p in self.problems.iter().take(5) {
            detail.push_str("; ");
            detail.push_str(&p.to_string());
        }
        if self.problems.len() > 5 {
            detail.push_str(&format!("; ... {} more", self.problems.len() - 5));
        }
        Check::at_most("mesh_problems", self.problems.len() as f64, 0.0, detail)
    }
}

impl From<&MeshSummary> for Check {
    fn from(s: &MeshSummary) -> Check {
        s.check()
    }
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb)] = ra.min(rb);
    }
}

/// Every structural defect of the mesh (see the module doc), in a deterministic order.
pub fn mesh_problems(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<MeshProblem> {
    mesh_summary(positions, triangles).problems
}

/// The per-vertex and per-face defects (non-finite coordinates, out-of-range indices, repeated
/// vertices) and which faces are valid for the edge, fan and χ analysis.
fn element_problems(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> (Vec<MeshProblem>, Vec<bool>) {
    let nv = positions.len();
    let mut problems = Vec::new();
    for (v, p) in positions.iter().enumerate() {
        if p.iter().any(|x| !x.is_finite()) {
            problems.push(MeshProblem::NonFiniteCoordinate { vertex: v });
        }
    }
    let mut valid = vec![true; triangles.len()];
    for (f, t) in triangles.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            if v as usize >= nv {
                problems.push(MeshProblem::IndexOutOfRange { face: f, corner: k, vertex: v });
                valid[f] = false;
            }
        }
        if t[0] == t[1] || t[0] == t[2] {
            problems.push(MeshProblem::RepeatedVertex { face: f, vertex: t[0] });
            valid[f] = false;
        } else if t[1] == t[2] {
            problems.push(MeshProblem::RepeatedVertex { face: f, vertex: t[1] });
            valid[f] = false;
        }
    }
    (problems, valid)
}

/// Counts and defects of the mesh. Faces with an out-of-range index or a repeated vertex are
/// reported and then left out of the edge, fan and χ analysis.
pub fn mesh_summary(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> MeshSummary {
    let nv = positions.len();
    let (mut problems, valid) = element_problems(positions, triangles);
    // Duplicate faces (same vertex set): sort the sorted vertex triples with their face, so a
    // run of equal triples is one vertex set and its first face is the earliest.
    let mut keyed: Vec<([u32; 3], u32)> = Vec::with_capacity(triangles.len());
    for (f, t) in triangles.iter().enumerate() {
        if valid[f] {
            let mut key = *t;
            key.sort_unstable();
            keyed.push((key, f as u32));
        }
    }
    keyed.sort_unstable();
    let mut duplicates: Vec<(usize, usize)> = Vec::new();
    for run in keyed.chunk_by(|x, y| x.0 == y.0) {
        duplicates.extend(run[1..].iter().map(|&(_, f)| (f as usize, run[0].1 as usize)));
    }
    duplicates.sort_unstable();
    problems.extend(duplicates.into_iter().map(|(face, first)| MeshProblem::DuplicateFace { face, first }));
    // Edges: (undirected key, face, traverses min->max), sorted by key then face; each run of
    // one key is one undirected edge with its faces in face order.
    let mut edges: Vec<(u64, u32, bool)> = Vec::with_capacity(3 * keyed.len());
    for (f, t) in triangles.iter().enumerate() {
        if !valid[f] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.push(((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), f as u32, a < b));
        }
    }
    edges.sort_unstable();
    let mut n_boundary_edges = 0;
    // Per-vertex incident faces in face order (compressed rows), for the fan analysis.
    let mut start = vec![0usize; nv + 1];
    for (f, t) in triangles.iter().enumerate() {
        if valid[f] {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut incident = vec![0usize; start[nv]];
    for (f, t) in triangles.iter().enumerate() {
        if valid[f] {
            for &v in t {
                incident[fill[v as usize]] = f;
                fill[v as usize] += 1;
            }
        }
    }
    // union-find over each vertex's incident faces (indices local to the vertex's row)
    let mut fan_parent: Vec<usize> = (0..nv).flat_map(|v| 0..start[v + 1] - start[v]).collect();
    let mut n_edges = 0;
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        n_edges += 1;
        let (a, b) = ((run[0].0 >> 32) as u32, run[0].0 as u32);
        match run.len() {
            1 => n_boundary_edges += 1,
            2 => {
                let ((f, df), (g, dg)) = ((run[0].1 as usize, run[0].2), (run[1].1 as usize, run[1].2));
                if df == dg {
                    let (tail, head) = if df { (a, b) } else { (b, a) };
                    problems.push(MeshProblem::InconsistentOrientation { tail, head, faces: [f, g] });
                }
                for v in [a, b] {
                    let r = start[v as usize]..start[v as usize + 1];
                    let inc = &incident[r.clone()];
                    if let (Ok(i), Ok(j)) = (inc.binary_search(&f), inc.binary_search(&g)) {
                        union(&mut fan_parent[r], i, j);
                    }
                }
            }
            _ => problems.push(MeshProblem::NonManifoldEdge { a, b, faces: run.iter().map(|x| x.1 as usize).collect() }),
        }
    }
    for v in 0..nv {
        let n = start[v + 1] - start[v];
        if n == 0 {
            continue;
        }
        let parent = &mut fan_parent[start[v]..start[v + 1]];
        let fans = (0..n).filter(|&i| find(parent, i) == i).count();
        if fans > 1 {
            problems.push(MeshProblem::NonManifoldVertex { vertex: v as u32, fans });
        }
    }
    // Components through shared vertices.
    let mut parent: Vec<usize> = (0..nv).collect();
    for (f, t) in triangles.iter().enumerate() {
        if valid[f] {
            union(&mut parent, t[0] as usize, t[1] as usize);
            union(&mut parent, t[0] as usize, t[2] as usize);
        }
    }
    let referenced: Vec<bool> = (0..nv).map(|v| start[v + 1] > start[v]).collect();
    let n_ref = referenced.iter().filter(|&&r| r).count();
    let n_components = (0..nv).filter(|&v| referenced[v] && find(&mut parent, v) == v).count();
    let n_faces_valid = valid.iter().filter(|&&x| x).count();
    MeshSummary {
        n_vertices: nv,
        n_faces: triangles.len(),
        n_edges,
        n_boundary_edges,
        n_isolated_vertices: nv - n_ref,
        n_components,
        euler_characteristic: n_ref as i64 - n_edges as i64 + n_faces_valid as i64,
        problems,
    }
}

/// One check of the mesh's structural validity: value = number of problems (tolerance 0);
/// the detail names counts (V, F, E, boundary edges, isolated vertices, components, χ) and the
/// first problems.
pub fn check_mesh(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Check {
    mesh_summary(positions, triangles).check()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        )
    }

    #[test]
    fn tetrahedron_is_clean() {
        let (p, t) = tetra();
        let s = mesh_summary(&p, &t);
        assert!(s.problems.is_empty(), "{:?}", s.problems);
        assert_eq!((s.n_edges, s.n_boundary_edges, s.euler_characteristic, s.n_components), (6, 0, 2, 1));
        assert!(check_mesh(&p, &t).pass);
    }

    #[test]
    fn planted_defects_are_named() {
        let (mut p, mut t) = tetra();
        t[1] = [1, 0, 3]; // flips face 1: edges 0-1 and 0-3/1-3 now inconsistent
        let probs = mesh_problems(&p, &t);
        assert!(probs.iter().any(|q| matches!(q, MeshProblem::InconsistentOrientation { .. })));
        t[1] = [0, 1, 3];
        t.push([0, 0, 2]);
        t.push([0, 1, 9]);
        p.push([f64::NAN, 0.0, 0.0]);
        let probs = mesh_problems(&p, &t);
        assert!(probs.contains(&MeshProblem::RepeatedVertex { face: 4, vertex: 0 }));
        assert!(probs.contains(&MeshProblem::IndexOutOfRange { face: 5, corner: 2, vertex: 9 }));
        assert!(probs.contains(&MeshProblem::NonFiniteCoordinate { vertex: 4 }));
        let c = check_mesh(&p, &t);
        assert!(!c.pass);
        assert_eq!(c.value, probs.len() as f64);
    }

    #[test]
    fn nonmanifold_edge_and_vertex() {
        let p = vec![[0.0; 3]; 7];
        // Three faces on edge 0-1.
        let t = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let probs = mesh_problems(&p, &t);
        assert!(probs.iter().any(|q| matches!(q, MeshProblem::NonManifoldEdge { a: 0, b: 1, .. })));
        // Two triangles touching at vertex 0 only (a bow tie).
        let t = vec![[0, 1, 2], [0, 3, 4]];
        let probs = mesh_problems(&p, &t);
        assert_eq!(probs, vec![MeshProblem::NonManifoldVertex { vertex: 0, fans: 2 }]);
        let s = mesh_summary(&p, &t);
        assert_eq!((s.n_isolated_vertices, s.n_components, s.n_boundary_edges), (2, 1, 6));
    }

    /// The former `BTreeMap` implementation of [`mesh_summary`], kept as the reference the
    /// sort-based one must reproduce exactly (counts and the problem list in order).
    fn mesh_summary_reference(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> MeshSummary {
        use std::collections::BTreeMap;
        let nv = positions.len();
        let (mut problems, valid) = super::element_problems(positions, triangles);
        let mut seen: BTreeMap<[u32; 3], usize> = BTreeMap::new();
        for (f, t) in triangles.iter().enumerate() {
            if !valid[f] {
                continue;
            }
            let mut key = *t;
            key.sort_unstable();
            if let Some(&first) = seen.get(&key) {
                problems.push(MeshProblem::DuplicateFace { face: f, first });
            } else {
                seen.insert(key, f);
            }
        }
        let mut edges: BTreeMap<(u32, u32), Vec<(usize, bool)>> = BTreeMap::new();
        for (f, t) in triangles.iter().enumerate() {
            if !valid[f] {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.entry((a.min(b), a.max(b))).or_default().push((f, a < b));
            }
        }
        let mut n_boundary_edges = 0;
        let mut incident: Vec<Vec<usize>> = vec![Vec::new(); nv];
        for (f, t) in triangles.iter().enumerate() {
            if valid[f] {
                for &v in t {
                    incident[v as usize].push(f);
                }
            }
        }
        let mut fan_parent: Vec<Vec<usize>> = incident.iter().map(|fs| (0..fs.len()).collect()).collect();
        for (&(a, b), fs) in &edges {
            match fs.len() {
                1 => n_boundary_edges += 1,
                2 => {
                    let ((f, df), (g, dg)) = (fs[0], fs[1]);
                    if df == dg {
                        let (tail, head) = if df { (a, b) } else { (b, a) };
                        problems.push(MeshProblem::InconsistentOrientation { tail, head, faces: [f, g] });
                    }
                    for v in [a, b] {
                        let inc = &incident[v as usize];
                        if let (Ok(i), Ok(j)) = (inc.binary_search(&f), inc.binary_search(&g)) {
                            union(&mut fan_parent[v as usize], i, j);
                        }
                    }
                }
                _ => problems.push(MeshProblem::NonManifoldEdge { a, b, faces: fs.iter().map(|x| x.0).collect() }),
            }
        }
        for v in 0..nv {
            let n = incident[v].len();
            if n == 0 {
                continue;
            }
            let parent = &mut fan_parent[v];
            let fans = (0..n).filter(|&i| find(parent, i) == i).count();
            if fans > 1 {
                problems.push(MeshProblem::NonManifoldVertex { vertex: v as u32, fans });
            }
        }
        let mut parent: Vec<usize> = (0..nv).collect();
        for (f, t) in triangles.iter().enumerate() {
            if valid[f] {
                union(&mut parent, t[0] as usize, t[1] as usize);
                union(&mut parent, t[0] as usize, t[2] as usize);
            }
        }
        let referenced: Vec<bool> = incident.iter().map(|fs| !fs.is_empty()).collect();
        let n_ref = referenced.iter().filter(|&&r| r).count();
        let n_components = (0..nv).filter(|&v| referenced[v] && find(&mut parent, v) == v).count();
        let n_faces_valid = valid.iter().filter(|&&x| x).count();
        MeshSummary {
            n_vertices: nv,
            n_faces: triangles.len(),
            n_edges: edges.len(),
            n_boundary_edges,
            n_isolated_vertices: nv - n_ref,
            n_components,
            euler_characteristic: n_ref as i64 - edges.len() as i64 + n_faces_valid as i64,
            problems,
        }
    }

    /// A grid of `n x n` squares, two triangles each, counter-clockwise.
    fn grid(n: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let p = (0..(n + 1) * (n + 1)).map(|i| [(i % (n + 1)) as f64, (i / (n + 1)) as f64, 0.0]).collect();
        let mut t = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i;
                t.push([a, a + 1, a + n + 2]);
                t.push([a, a + n + 2, a + n + 1]);
            }
        }
        (p, t)
    }

    #[test]
    fn sorted_summary_reproduces_the_reference_on_random_defects() {
        // xorshift, fixed seed: random defects planted into a grid (reversed faces, copied
        // faces, faces moved onto other vertices, out-of-range and repeated indices, NaN)
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = |m: u64| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s % m
        };
        let (p0, t0) = grid(7);
        assert_eq!(mesh_summary(&p0, &t0), mesh_summary_reference(&p0, &t0));
        assert!(mesh_summary(&p0, &t0).problems.is_empty());
        let mut kinds = std::collections::HashSet::new();
        for _ in 0..400 {
            let (mut p, mut t) = (p0.clone(), t0.clone());
            for _ in 0..1 + next(4) {
                let nv = p.len() as u64;
                let f = next(t.len() as u64) as usize;
                match next(7) {
                    0 => t[f].swap(0, 1),
                    1 => t.push(t[f]),
                    2 => t[f][next(3) as usize] = next(nv) as u32,
                    3 => t[f][next(3) as usize] = (nv + next(3)) as u32,
                    4 => t.push([t[f][2], t[f][1], t[f][0]]),
                    5 => p[next(nv) as usize][1] = f64::NAN,
                    _ => {
                        t.remove(f);
                        p.push([0.0; 3]);
                    }
                }
            }
            let (a, b) = (mesh_summary(&p, &t), mesh_summary_reference(&p, &t));
            assert_eq!(a, b);
            kinds.extend(a.problems.iter().map(|q| std::mem::discriminant(q)));
        }
        // every defect kind was produced, so the comparison covered each branch
        assert_eq!(kinds.len(), 7, "{kinds:?}");
    }

    #[test]
    fn summary_comparison_catches_a_planted_defect() {
        // planted: a summary whose edge count is off by one, or whose problems are out of
        // order, is not the reference
        let (p, mut t) = grid(3);
        t.push(t[0]);
        t.push([t[4][1], t[4][0], t[4][2]]);
        let r = mesh_summary_reference(&p, &t);
        let mut a = mesh_summary(&p, &t);
        assert_eq!(a, r);
        assert!(a.problems.len() >= 2);
        a.n_edges += 1;
        assert_ne!(a, r);
        a.n_edges -= 1;
        a.problems.swap(0, 1);
        assert_ne!(a, r);
    }

    #[test]
    fn duplicate_face() {
        let p = vec![[0.0; 3]; 3];
        let probs = mesh_problems(&p, &[[0, 1, 2], [1, 2, 0]]);
        assert!(probs.contains(&MeshProblem::DuplicateFace { face: 1, first: 0 }));
    }
}

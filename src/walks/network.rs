//! Sensor networks: nodes, symmetric transition weights, absorbing boundary nodes.
//!
//! The walk at node `u` steps to a neighbour `v` with probability `w_uv / d_u`,
//! `d_u = Σ_x w_ux` (`P = D⁻¹W`, §5.3.5). Weights are symmetric (`w_uv = w_vu`), so the
//! generator `L = D − W` is symmetric even though `P` is not when degrees differ.
//!
//! * [`Network::from_mesh`]: a triangle mesh (TM) with cotangent weights
//!   `w_uv = ½(cot α_uv + cot β_uv)` (Def. 5.6–5.7; non-negative on a Delaunay mesh) or
//!   uniform weights `w_uv = 1` (the chapter's simulations); boundary = mesh boundary.
//! * [`Network::unit_disk_graph`]: points, neighbours within radius `r`, uniform weights;
//!   boundary nodes given by a flag per node.
//! * [`Domain`] with [`Domain::tm`] / [`Domain::udg`]: deterministic seeded generators of the
//!   chapter's four domains scaled into the 2×2 box (2×2×2 for the terrain).
use super::WalksError;
use crate::mesh::{generate, Mesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Transition weights of a TM network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightKind {
    /// `w_uv = 1` for every mesh edge: the walk picks a neighbour uniformly.
    Uniform,
    /// `w_uv = ½(cot α + cot β)` (Def. 5.6–5.7); must be non-negative (Delaunay).
    Cotangent,
}

/// A network: positions, symmetric weights in compressed rows, boundary flags.
#[derive(Debug, Clone)]
pub struct Network {
    /// Node positions (`z = 0` for planar networks).
    pub positions: Vec<[f64; 3]>,
    /// `offsets[u]..offsets[u+1]` indexes the neighbours of `u` in `neighbors` / `weights`.
    pub offsets: Vec<usize>,
    /// Neighbour ids, sorted within each row.
    pub neighbors: Vec<u32>,
    /// Weight of each stored (u, v) pair; symmetric.
    pub weights: Vec<f64>,
    /// Absorbing (boundary) nodes.
    pub is_boundary: Vec<bool>,
    /// Boundary nodes in increasing id order; a boundary node's *index* is its position here.
    pub boundary: Vec<usize>,
    /// Interior nodes in increasing id order.
    pub interior: Vec<usize>,
    /// Index of each node in `boundary` (boundary nodes) or `interior` (interior nodes).
    pub local: Vec<usize>,
    /// Triangles of a TM network (empty for a UDG).
    pub faces: Vec<[u32; 3]>,
    /// True when every weight is 1 (uniform neighbour choice).
    pub uniform: bool,
}

impl Network {
    /// Build from symmetric weighted edges `(u, v, w)` (each undirected edge once; duplicates
    /// are summed). Fails naming the edge on a negative / non-finite weight, the node on an
    /// out-of-range id, and the first interior node that cannot reach the boundary.
    pub fn from_edges(
        positions: Vec<[f64; 3]>,
        edges: &[(usize, usize, f64)],
        is_boundary: Vec<bool>,
        faces: Vec<[u32; 3]>,
    ) -> Result<Network, WalksError> {
        let n = positions.len();
        if is_boundary.len() != n {
            return Err(WalksError::BadParameter {
                name: "is_boundary.len()".into(),
                value: is_boundary.len() as f64,
                why: format!("must equal the node count {n}"),
            });
        }
        if let Some(i) = positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(WalksError::BadNode { node: i, why: "position is not finite".into() });
        }
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for &(u, v, w) in edges {
            if u >= n || v >= n {
                return Err(WalksError::BadNode { node: u.max(v), why: format!("edge ({u}, {v}) refers to a node beyond {n}") });
            }
            if !w.is_finite() || w < 0.0 {
                return Err(WalksError::BadWeight { u, v, w });
            }
            if u == v {
                continue;
            }
            rows[u].push((v as u32, w));
            rows[v].push((u as u32, w));
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut neighbors = Vec::new();
        let mut weights = Vec::new();
        offsets.push(0);
        for r in rows.iter_mut() {
            r.sort_by_key(|e| e.0);
            let mut last = u32::MAX;
            for &(v, w) in r.iter() {
                if v == last {
                    if let Some(x) = weights.last_mut() {
                        *x += w;
                    }
                } else {
                    neighbors.push(v);
                    weights.push(w);
                    last = v;
                }
            }
            offsets.push(neighbors.len());
        }
        let uniform = weights.iter().all(|&w| w == 1.0);
        let boundary: Vec<usize> = (0..n).filter(|&i| is_boundary[i]).collect();
        let interior: Vec<usize> = (0..n).filter(|&i| !is_boundary[i]).collect();
        if boundary.is_empty() {
            return Err(WalksError::Degenerate("the network has no boundary node".into()));
        }
        if interior.is_empty() {
            return Err(WalksError::Degenerate("the network has no interior node".into()));
        }
        let mut local = vec![0usize; n];
        for (k, &b) in boundary.iter().enumerate() {
            local[b] = k;
        }
        for (k, &v) in interior.iter().enumerate() {
            local[v] = k;
        }
        let net = Network { positions, offsets, neighbors, weights, is_boundary, boundary, interior, local, faces, uniform };
        net.check_reachable()?;
        Ok(net)
    }

    /// Error naming the first interior node from which no positive-weight path leads to the
    /// boundary (its walk would never stop; `L_II` would be singular).
    fn check_reachable(&self) -> Result<(), WalksError> {
        let n = self.positions.len();
        let mut seen = vec![false; n];
        let mut stack: Vec<usize> = self.boundary.clone();
        for &b in &self.boundary {
            seen[b] = true;
        }
        while let Some(u) = stack.pop() {
            for k in self.offsets[u]..self.offsets[u + 1] {
                let v = self.neighbors[k] as usize;
                if !seen[v] && self.weights[k] > 0.0 {
                    seen[v] = true;
                    stack.push(v);
                }
            }
        }
        match (0..n).find(|&i| !seen[i]) {
            Some(node) => Err(WalksError::Unreachable { node }),
            None => Ok(()),
        }
    }

    /// A TM network: the mesh's vertices, its edges with `kind` weights, its boundary vertices
    /// absorbing. Cotangent weights `½(cot α + cot β)` are computed from the 3D positions
    /// (Def. 5.6–5.7); a negative one (non-Delaunay edge) is an error naming the edge.
    pub fn from_mesh(mesh: &Mesh, kind: WeightKind) -> Result<Network, WalksError> {
        let he = crate::mesh::halfedge::HalfEdgeMesh::new(mesh)?;
        let pos = mesh.positions().to_vec();
        let n = pos.len();
        let mut is_boundary = vec![false; n];
        for l in 0..he.boundary_loops().len() {
            for v in he.boundary_loop_vertices(l) {
                is_boundary[v.idx()] = true;
            }
        }
        let mut edges: Vec<(usize, usize, f64)> = Vec::with_capacity(3 * mesh.n_faces());
        for t in mesh.triangles() {
            for k in 0..3 {
                let (a, b, c) = (t[k] as usize, t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
                // each undirected edge appears in one or two faces; add half the weight per face
                let w = match kind {
                    WeightKind::Uniform => {
                        let interior_edge = he_edge_faces(&he, a, b) == 2;
                        if interior_edge { 0.5 } else { 1.0 }
                    }
                    WeightKind::Cotangent => 0.5 * cot_at(pos[c], pos[a], pos[b]),
                };
                edges.push((a.min(b), a.max(b), w));
            }
        }
        // sum per edge before validating signs (a Delaunay edge may have one negative cotangent)
        edges.sort_by_key(|x| (x.0, x.1));
        let mut merged: Vec<(usize, usize, f64)> = Vec::with_capacity(edges.len());
        for e in edges {
            match merged.last_mut() {
                Some(m) if m.0 == e.0 && m.1 == e.1 => m.2 += e.2,
                _ => merged.push(e),
            }
        }
        if kind == WeightKind::Cotangent {
            for e in merged.iter_mut() {
                // rounding on a cocircular (Delaunay-degenerate) pair: relative to the edge scale
                if e.2 < 0.0 && e.2 > -1e-12 {
                    e.2 = 0.0;
                }
            }
        }
        let faces = mesh.triangles().to_vec();
        Network::from_edges(pos, &merged, is_boundary, faces)
    }

    /// A unit disk graph: nodes `i, j` are joined (weight 1) when `|p_i − p_j| ≤ r`.
    /// `is_boundary` flags the sensors on the boundary. Grid hashing, O(N · degree).
    pub fn unit_disk_graph(points: Vec<[f64; 3]>, r: f64, is_boundary: Vec<bool>) -> Result<Network, WalksError> {
        if !(r.is_finite() && r > 0.0) {
            return Err(WalksError::BadParameter { name: "r".into(), value: r, why: "radius must be positive and finite".into() });
        }
        let edges = udg_edges(&points, r)?;
        Network::from_edges(points, &edges, is_boundary, Vec::new())
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.positions.len()
    }

    /// `(neighbour, weight)` pairs of `u`.
    pub fn row(&self, u: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        (self.offsets[u]..self.offsets[u + 1]).map(move |k| (self.neighbors[k] as usize, self.weights[k]))
    }

    /// Weighted degree `d_u = Σ_v w_uv`.
    pub fn degree(&self, u: usize) -> f64 {
        self.weights[self.offsets[u]..self.offsets[u + 1]].iter().sum()
    }

    /// Mean number of neighbours.
    pub fn mean_valence(&self) -> f64 {
        self.neighbors.len() as f64 / self.n_nodes() as f64
    }
}

fn he_edge_faces(he: &crate::mesh::halfedge::HalfEdgeMesh, a: usize, b: usize) -> usize {
    use crate::mesh::VertexId;
    for h in he.outgoing(VertexId::from_idx(a)) {
        if he.head(h).idx() == b {
            let e = he.edge(h);
            return if he.is_boundary_edge(e) { 1 } else { 2 };
        }
    }
    1
}

/// `cot` of the angle at `c` in the triangle `(c, a, b)`.
fn cot_at(c: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let u = [a[0] - c[0], a[1] - c[1], a[2] - c[2]];
    let v = [b[0] - c[0], b[1] - c[1], b[2] - c[2]];
    let dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let cr = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let s = (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
    if s > 0.0 { dot / s } else { f64::INFINITY }
}

fn udg_edges(points: &[[f64; 3]], r: f64) -> Result<Vec<(usize, usize, f64)>, WalksError> {
    use std::collections::HashMap;
    let key = |p: &[f64; 3]| ((p[0] / r).floor() as i64, (p[1] / r).floor() as i64, (p[2] / r).floor() as i64);
    let mut cells: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(WalksError::BadNode { node: i, why: "position is not finite".into() });
        }
        cells.entry(key(p)).or_default().push(i);
    }
    let r2 = r * r;
    let mut edges = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let (cx, cy, cz) = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = cells.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &j in list {
                            if j > i {
                                let q = points[j];
                                let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                                if d2 <= r2 {
                                    edges.push((i, j, 1.0));
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    edges.sort_by_key(|a| (a.0, a.1));
    Ok(edges)
}

/// The chapter's four domains, scaled into the 2×2 box (`[−1, 1]²`, terrain height ≤ 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Domain {
    /// The unit disk.
    Disk,
    /// A star-shaped irregular domain `|x| ≤ R(θ)`, `R = 0.8 + 0.12 cos 3θ + 0.08 sin 5θ`.
    Irregular,
    /// The rectangle `[−1, 1] × [−½, ½]` with two holes of radius ¼ at `(±½, 0)`
    /// ([`generate::disk_with_holes`]`(2, ·)` translated).
    Holes,
    /// A bump surface over the unit disk: `z = 0.6 exp(−|x − (0.2, 0.1)|²/0.15)`.
    Terrain,
}

impl Domain {
    /// Parse `disk | irregular | holes | terrain`.
    pub fn parse(s: &str) -> Option<Domain> {
        match s {
            "disk" => Some(Domain::Disk),
            "irregular" => Some(Domain::Irregular),
            "holes" => Some(Domain::Holes),
            "terrain" => Some(Domain::Terrain),
            _ => None,
        }
    }

    /// The name accepted by [`Domain::parse`].
    pub fn name(self) -> &'static str {
        match self {
            Domain::Disk => "disk",
            Domain::Irregular => "irregular",
            Domain::Holes => "holes",
            Domain::Terrain => "terrain",
        }
    }

    /// True for planar domains (`z = 0`).
    pub fn is_planar(self) -> bool {
        self != Domain::Terrain
    }

    fn star_radius(theta: f64) -> f64 {
        0.8 + 0.12 * (3.0 * theta).cos() + 0.08 * (5.0 * theta).sin()
    }

    /// The terrain height over `(x, y)`.
    pub fn height(self, x: f64, y: f64) -> f64 {
        match self {
            Domain::Terrain => 0.6 * (-((x - 0.2).powi(2) + (y - 0.1).powi(2)) / 0.15).exp(),
            _ => 0.0,
        }
    }

    /// `sqrt(1 + |∇h|²)` at `(x, y)` (1 for planar domains; central differences).
    pub fn area_element(self, x: f64, y: f64) -> f64 {
        let e = 1e-6;
        let hx = (self.height(x + e, y) - self.height(x - e, y)) / (2.0 * e);
        let hy = (self.height(x, y + e) - self.height(x, y - e)) / (2.0 * e);
        (1.0 + hx * hx + hy * hy).sqrt()
    }

    /// Distance-like margin of the planar point `(x, y)` inside the domain (negative
    /// outside): exact for the disk and the holes domain, `R(θ) − |x|` (radial) for the
    /// irregular domain, the planar disk margin for the terrain.
    pub fn margin(self, x: f64, y: f64) -> f64 {
        let rho = (x * x + y * y).sqrt();
        match self {
            Domain::Disk | Domain::Terrain => 1.0 - rho,
            Domain::Irregular => Domain::star_radius(y.atan2(x)) - rho,
            Domain::Holes => {
                let outer = (1.0 - x.abs()).min(0.5 - y.abs());
                let h1 = ((x - 0.5).powi(2) + y * y).sqrt() - generate::HOLE_RADIUS;
                let h2 = ((x + 0.5).powi(2) + y * y).sqrt() - generate::HOLE_RADIUS;
                outer.min(h1).min(h2)
            }
        }
    }

    /// Area (surface area for the terrain) and total boundary length, by quadrature on a
    /// fine polygon / grid (relative accuracy ~1e-5).
    pub fn area_perimeter(self) -> (f64, f64) {
        let m = 20000usize;
        match self {
            Domain::Disk => (PI, 2.0 * PI),
            Domain::Holes => {
                let r = generate::HOLE_RADIUS;
                (2.0 - 2.0 * PI * r * r, 6.0 + 4.0 * PI * r)
            }
            Domain::Irregular => {
                let (mut a, mut p) = (0.0, 0.0);
                for k in 0..m {
                    let t0 = 2.0 * PI * k as f64 / m as f64;
                    let t1 = 2.0 * PI * (k + 1) as f64 / m as f64;
                    let (r0, r1) = (Domain::star_radius(t0), Domain::star_radius(t1));
                    let (p0, p1) = ([r0 * t0.cos(), r0 * t0.sin()], [r1 * t1.cos(), r1 * t1.sin()]);
                    a += 0.5 * (p0[0] * p1[1] - p1[0] * p0[1]);
                    p += ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
                }
                (a, p)
            }
            Domain::Terrain => {
                // surface area ∫∫ sqrt(1 + |∇h|²) over the disk, midpoint rule in polar coordinates
                let (nr, nt) = (400usize, 800usize);
                let mut a = 0.0;
                for i in 0..nr {
                    let rho = (i as f64 + 0.5) / nr as f64;
                    for j in 0..nt {
                        let t = 2.0 * PI * (j as f64 + 0.5) / nt as f64;
                        let (x, y) = (rho * t.cos(), rho * t.sin());
                        a += self.area_element(x, y) * rho * (1.0 / nr as f64) * (2.0 * PI / nt as f64);
                    }
                }
                (a, 2.0 * PI)
            }
        }
    }

    /// A TM network of about `n_nodes` nodes (`kind` weights). Disk / terrain:
    /// [`generate::disk`] with the ring count giving the nearest node count (terrain lifted to
    /// the bump); irregular: the disk mapped radially by `R(θ)`; holes:
    /// [`generate::disk_with_holes`]`(2, m)` translated to `[−1, 1] × [−½, ½]`.
    pub fn tm(self, n_nodes: usize, kind: WeightKind) -> Result<Network, WalksError> {
        Network::from_mesh(&self.tm_mesh(n_nodes)?, kind)
    }

    /// The mesh of [`Domain::tm`].
    pub fn tm_mesh(self, n_nodes: usize) -> Result<Mesh, WalksError> {
        if n_nodes < 7 {
            return Err(WalksError::BadParameter { name: "nodes".into(), value: n_nodes as f64, why: "need at least 7 nodes".into() });
        }
        match self {
            Domain::Holes => {
                let count = |m: usize| {
                    let l = generate::disk_with_holes_layers(m);
                    8 * m * l + 2 * (2 * m + 1) + 3 * (m - 1)
                };
                let mut m = 2;
                while count(m + 1) <= n_nodes || (count(m + 1) as f64 - n_nodes as f64).abs() < (count(m) as f64 - n_nodes as f64).abs() {
                    m += 1;
                    if m > 4000 {
                        break;
                    }
                }
                let mesh = generate::disk_with_holes(2, m)?;
                let (pos, tris, _) = mesh.into_parts();
                let pos = pos.into_iter().map(|p| [p[0] - 1.0, p[1] - 0.5, 0.0]).collect();
                Ok(Mesh::new(pos, tris)?)
            }
            _ => {
                // V = 1 + 3 k (k + 1)
                let k = (((n_nodes as f64 - 1.0) / 3.0 + 0.25).sqrt() - 0.5).round().max(1.0) as usize;
                let mesh = generate::disk(k)?;
                let (pos, tris, _) = mesh.into_parts();
                let pos = pos
                    .into_iter()
                    .map(|p| match self {
                        Domain::Irregular => {
                            let s = Domain::star_radius(p[1].atan2(p[0]));
                            [p[0] * s, p[1] * s, 0.0]
                        }
                        Domain::Terrain => [p[0], p[1], self.height(p[0], p[1])],
                        _ => p,
                    })
                    .collect();
                Ok(Mesh::new(pos, tris)?)
            }
        }
    }

    /// A UDG network: `n_nodes` points uniform in the domain (seeded ChaCha8; terrain: uniform
    /// per unit surface area, by rejection from the planar disk, lifted), radius
    /// `r = sqrt(mean_degree · area / (π N))` (surface area for the terrain: uniform in the
    /// planar disk with the planar area, as before, gave mean degree 8.7 and Error_ave 0.103),
    /// boundary sensors = nodes within `r/2` of the boundary ([`Domain::margin`]). Nodes that
    /// cannot reach the boundary are dropped (the returned network may have a few fewer nodes).
    pub fn udg(self, n_nodes: usize, mean_degree: f64, seed: u64) -> Result<Network, WalksError> {
        if n_nodes < 10 {
            return Err(WalksError::BadParameter { name: "nodes".into(), value: n_nodes as f64, why: "need at least 10 nodes".into() });
        }
        if !(mean_degree.is_finite() && mean_degree > 0.0) {
            return Err(WalksError::BadParameter { name: "mean_degree".into(), value: mean_degree, why: "must be positive".into() });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts = Vec::with_capacity(n_nodes);
        while pts.len() < n_nodes {
            let x = rng.random::<f64>() * 2.0 - 1.0;
            let y = rng.random::<f64>() * 2.0 - 1.0;
            if self.margin(x, y) > 0.0 {
                // terrain: uniform per unit *surface* area (accept with probability
                // sqrt(1 + |∇h|²) / 1.7; max sqrt(1 + |∇h|²) = 1.663 for this bump)
                if self == Domain::Terrain && rng.random::<f64>() * 1.7 >= self.area_element(x, y) {
                    continue;
                }
                pts.push([x, y, self.height(x, y)]);
            }
        }
        // the (surface) area of the domain: the radius that gives the mean degree
        let area = self.area_perimeter().0;
        let r = (mean_degree * area / (PI * n_nodes as f64)).sqrt();
        let flags: Vec<bool> = pts.iter().map(|p| self.margin(p[0], p[1]) <= 0.5 * r).collect();
        // keep the nodes that reach a boundary sensor
        let edges = udg_edges(&pts, r)?;
        let n = pts.len();
        let mut adj = vec![Vec::new(); n];
        for &(i, j, _) in &edges {
            adj[i].push(j);
            adj[j].push(i);
        }
        let mut seen = flags.clone();
        let mut stack: Vec<usize> = (0..n).filter(|&i| flags[i]).collect();
        while let Some(u) = stack.pop() {
            for &v in &adj[u] {
                if !seen[v] {
                    seen[v] = true;
                    stack.push(v);
                }
            }
        }
        let keep: Vec<usize> = (0..n).filter(|&i| seen[i]).collect();
        let pts: Vec<[f64; 3]> = keep.iter().map(|&i| pts[i]).collect();
        let flags: Vec<bool> = keep.iter().map(|&i| flags[i]).collect();
        Network::unit_disk_graph(pts, r, flags)
    }
}

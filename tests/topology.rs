//! Topology: built-in meshes (counts, χ, genus, boundaries, orientation, quality,
//! embedding), shortest-path tree, tree–cotree generators (count, closedness, homology
//! independence via the intersection form), cut graph, slicing, fundamental domains.
use conformal::mesh::generate::{self, GenerateError};
use conformal::topology::cut::{cut_graph, cut_graph_with_report, fundamental_domain, slice, slice_along_loops, Sliced};
use conformal::topology::loops::{
    cochain_on, dual_cochain, integer_determinant, intersection_matrix, intersection_number, loop_is_closed,
    simple_cycle,
};
use conformal::topology::tree::{shortest_path_tree, SpanningTree};
use conformal::topology::tree_cotree::{generators, Generators};
use conformal::topology::TopologyError;
use conformal::{EdgeId, HalfEdgeMesh, HalfedgeId, Mesh, VertexId};
use num_bigint::BigInt;
use rand::{Rng, SeedableRng};

// ---------------------------------------------------------------- helpers

/// `../shared/meshes/NAME` beside the repository (CI, `/work/main`), else beside its parent
/// (a worktree under `/work/wt/`); `CONFORMAL_MESHES` overrides both.
fn mesh_path(name: &str) -> String {
    if let Ok(dir) = std::env::var("CONFORMAL_MESHES") {
        return format!("{dir}/{name}");
    }
    let root = env!("CARGO_MANIFEST_DIR");
    let near = format!("{root}/../shared/meshes/{name}");
    if std::path::Path::new(&near).exists() {
        near
    } else {
        format!("{root}/../../shared/meshes/{name}")
    }
}

/// Minimal OFF reader for the test meshes (the library reader lives on the `io` branch;
/// this private copy keeps the suite independent of it). Handles `#` comments, blank lines
/// and polygons (fan-triangulated).
fn read_off(name: &str) -> Mesh {
    let path = mesh_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut toks = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .flat_map(|l| l.split_whitespace())
        .map(str::to_string);
    let head = toks.next().expect("empty file");
    assert!(head.ends_with("OFF"), "{path}: not an OFF file");
    let mut num = || toks.next().expect("truncated OFF");
    let nv: usize = num().parse().unwrap();
    let nf: usize = num().parse().unwrap();
    let _ne: usize = num().parse().unwrap();
    let mut pos = Vec::with_capacity(nv);
    for _ in 0..nv {
        let p: Vec<f64> = (0..3).map(|_| num().parse().unwrap()).collect();
        pos.push([p[0], p[1], p[2]]);
    }
    let mut tris = Vec::with_capacity(2 * nf);
    for _ in 0..nf {
        let k: usize = num().parse().unwrap();
        let ids: Vec<u32> = (0..k).map(|_| num().parse().unwrap()).collect();
        for i in 1..k - 1 {
            tris.push([ids[0], ids[i], ids[i + 1]]);
        }
    }
    Mesh::new(pos, tris).unwrap()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn lengths(mesh: &Mesh, he: &HalfEdgeMesh) -> Vec<f64> {
    (0..he.n_edges())
        .map(|e| {
            let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
            norm(sub(mesh.position(a), mesh.position(b)))
        })
        .collect()
}

fn min_angle_deg(mesh: &Mesh) -> f64 {
    let mut m = 180.0f64;
    for t in mesh.triangles() {
        for k in 0..3 {
            let p = mesh.positions()[t[k] as usize];
            let a = sub(mesh.positions()[t[(k + 1) % 3] as usize], p);
            let b = sub(mesh.positions()[t[(k + 2) % 3] as usize], p);
            let c = (dot(a, b) / (norm(a) * norm(b))).clamp(-1.0, 1.0);
            m = m.min(c.acos().to_degrees());
        }
    }
    m
}

fn normal(mesh: &Mesh, f: usize) -> ([f64; 3], [f64; 3]) {
    let t = mesh.triangles()[f];
    let p = |i: usize| mesh.positions()[t[i] as usize];
    let n = cross(sub(p(1), p(0)), sub(p(2), p(0)));
    let c = [(p(0)[0] + p(1)[0] + p(2)[0]) / 3.0, (p(0)[1] + p(1)[1] + p(2)[1]) / 3.0, (p(0)[2] + p(1)[2] + p(2)[2]) / 3.0];
    (n, c)
}

/// Signed volume enclosed by a closed mesh (positive when faces point outward).
fn signed_volume(mesh: &Mesh) -> f64 {
    mesh.triangles()
        .iter()
        .map(|t| {
            let p = |i: usize| mesh.positions()[t[i] as usize];
            dot(p(0), cross(p(1), p(2))) / 6.0
        })
        .sum()
}

struct Topo {
    chi: i64,
    genus: Option<usize>,
    boundaries: usize,
    components: usize,
}
fn topo(he: &HalfEdgeMesh) -> Topo {
    Topo {
        chi: he.euler_characteristic(),
        genus: he.genus(),
        boundaries: he.boundary_loops().len(),
        components: he.n_components(),
    }
}

fn assert_topology(name: &str, he: &HalfEdgeMesh, chi: i64, genus: usize, boundaries: usize) {
    let t = topo(he);
    assert_eq!(t.components, 1, "{name}: components");
    assert_eq!(t.chi, chi, "{name}: chi");
    assert_eq!(t.genus, Some(genus), "{name}: genus");
    assert_eq!(t.boundaries, boundaries, "{name}: boundary loops");
}

fn assert_disk(name: &str, s: &Sliced, original_vertices: usize) {
    let t = topo(&s.mesh);
    assert_eq!(t.components, 1, "{name}: sliced components");
    assert_eq!(t.chi, 1, "{name}: sliced chi");
    assert_eq!(t.boundaries, 1, "{name}: sliced boundary loops");
    let mut hit = vec![false; original_vertices];
    for v in &s.to_original {
        hit[v.idx()] = true;
    }
    assert!(hit.iter().all(|&b| b), "{name}: to_original does not cover every original vertex");
    assert_eq!(s.to_original.len(), s.mesh.n_vertices());
    assert_eq!(s.edge_to_original.len(), s.mesh.n_edges());
}

fn halfedge_between(he: &HalfEdgeMesh, a: u32, b: u32) -> HalfedgeId {
    let mut out: Vec<HalfedgeId> = he.outgoing(VertexId(a)).collect();
    if he.is_boundary_vertex(VertexId(a)) {
        let last = *out.last().unwrap();
        out.push(he.twin(he.prev(last)));
    }
    *out.iter().find(|&&h| he.head(h) == VertexId(b)).unwrap_or_else(|| panic!("no edge {a}-{b}"))
}

/// Everything tree–cotree must satisfy on a connected orientable surface of genus `g`.
fn check_generators(name: &str, mesh: &Mesh, he: &HalfEdgeMesh, g: usize) -> Generators {
    let l = lengths(mesh, he);
    let gens = generators(he, &l, None).unwrap();
    assert_eq!(gens.genus_loops.len(), 2 * g, "{name}: genus loops");
    assert_eq!(gens.genus_cycles.len(), 2 * g);
    assert_eq!(gens.boundary_loops.len(), he.boundary_loops().len());
    assert!(gens.report.all_passed(), "{name}: {:?}", gens.report);
    for (i, lp) in gens.genus_loops.iter().enumerate() {
        assert!(loop_is_closed(he, lp), "{name}: loop {i} not closed");
        assert_eq!(he.tail(lp[0]), gens.root, "{name}: loop {i} not based at the root");
        let cyc = &gens.genus_cycles[i];
        assert!(loop_is_closed(he, cyc), "{name}: cycle {i} not closed");
        let mut vs: Vec<VertexId> = cyc.iter().map(|&h| he.tail(h)).collect();
        let n = vs.len();
        vs.sort();
        vs.dedup();
        assert_eq!(vs.len(), n, "{name}: cycle {i} is not simple");
        // the loop contains its generator edge exactly once
        let e = gens.generator_edges[i];
        assert_eq!(lp.iter().filter(|&&h| he.edge(h) == e).count(), 1);
    }
    for lp in &gens.boundary_loops {
        assert!(loop_is_closed(he, lp));
    }
    // homology independence: the intersection form on the loops is unimodular
    if g > 0 {
        let m = intersection_matrix(he, &gens.genus_loops).unwrap();
        for (i, row) in m.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                assert_eq!(x, -m[j][i], "{name}: intersection matrix not antisymmetric");
            }
        }
        assert_eq!(integer_determinant(&m), BigInt::from(1), "{name}: intersection matrix {m:?}");
        // the stem-free cycles have the same intersection numbers (homotopy invariance)
        let mc = intersection_matrix(he, &gens.genus_cycles).unwrap();
        assert_eq!(m, mc, "{name}");
    }
    gens
}

/// Cut graph + slicing → one disk; on closed surfaces the cut graph is the union of the
/// loops and the disk boundary runs along every cut edge twice.
fn check_cut(name: &str, mesh: &Mesh, he: &HalfEdgeMesh, gens: &Generators) -> Sliced {
    let (cut, rep) = cut_graph_with_report(he, gens).unwrap();
    let mut sorted = cut.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted, cut, "{name}: cut graph not sorted / has duplicates");
    assert!(cut.iter().all(|&e| !he.is_boundary_edge(e)));
    let s = slice(he, &cut).unwrap();
    assert_disk(name, &s, he.n_vertices());
    assert_eq!(s.cut_sides.len(), cut.len(), "{name}: every cut edge opens");
    let mut loop_edges: Vec<EdgeId> = gens.genus_loops.iter().flatten().map(|&h| he.edge(h)).collect();
    loop_edges.sort();
    loop_edges.dedup();
    if he.boundary_loops().is_empty() {
        assert_eq!(cut, loop_edges, "{name}: cut graph of a closed surface = union of loop edges");
        let blen: usize = s.mesh.boundary_loops().iter().map(|l| l.len()).sum();
        assert_eq!(blen, 2 * cut.len(), "{name}: each cut edge appears twice on the disk boundary");
    } else {
        let interior_loop_edges: Vec<EdgeId> = loop_edges.iter().copied().filter(|&e| !he.is_boundary_edge(e)).collect();
        assert!(
            interior_loop_edges.iter().all(|e| cut.binary_search(e).is_ok()),
            "{name}: some loop edges uncut: {:?}",
            rep.notes
        );
    }
    // the one-call fundamental domain agrees
    let fd = fundamental_domain(he, &lengths(mesh, he)).unwrap();
    assert_disk(name, &fd, he.n_vertices());
    assert!(fd.report.all_passed(), "{name}: {:?}", fd.report);
    assert_eq!(fd.triangles, s.triangles, "{name}: fundamental_domain differs from the manual pipeline");
    // sliced geometry: copies sit at their original's position, and the sliced mesh with
    // positions is valid
    let sm = s.to_mesh(mesh.positions()).unwrap();
    HalfEdgeMesh::new(&sm).unwrap();
    for (i, v) in s.to_original.iter().enumerate() {
        assert_eq!(sm.positions()[i], mesh.position(*v));
    }
    s
}

// ---------------------------------------------------------------- built-in meshes

#[test]
fn icosphere_counts_topology_orientation() {
    for s in 0..=3u32 {
        let m = generate::icosphere(s).unwrap();
        let p = 4usize.pow(s);
        assert_eq!(m.n_vertices(), 10 * p + 2);
        assert_eq!(m.n_faces(), 20 * p);
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_topology("icosphere", &he, 2, 0, 0);
        for v in m.positions() {
            assert!((norm(*v) - 1.0).abs() < 1e-12);
        }
        for f in 0..m.n_faces() {
            let (n, c) = normal(&m, f);
            assert!(dot(n, c) > 0.0, "face {f} points inward");
        }
        assert!(min_angle_deg(&m) > 50.0, "{}", min_angle_deg(&m));
    }
    assert!(generate::icosphere(10).is_err());
    assert_eq!(generate::icosphere(2).unwrap(), generate::icosphere(2).unwrap());
}

#[test]
fn torus_counts_topology_orientation() {
    let (big_r, r) = (1.0, 0.3);
    let m = generate::torus(big_r, r, 40, 14).unwrap();
    assert_eq!(m.n_vertices(), 40 * 14);
    assert_eq!(m.n_faces(), 2 * 40 * 14);
    let he = HalfEdgeMesh::new(&m).unwrap();
    assert_topology("torus", &he, 0, 1, 0);
    assert!(signed_volume(&m) > 0.0);
    let exact = 2.0 * std::f64::consts::PI.powi(2) * big_r * r * r;
    assert!((signed_volume(&m) - exact).abs() < 0.05 * exact);
    for f in 0..m.n_faces() {
        let (n, c) = normal(&m, f);
        let rho = (c[0] * c[0] + c[1] * c[1]).sqrt();
        let tube = [c[0] - big_r * c[0] / rho, c[1] - big_r * c[1] / rho, c[2]];
        assert!(dot(n, tube) > 0.0, "face {f} points into the tube");
    }
    assert!(matches!(generate::torus(1.0, 1.5, 10, 10), Err(GenerateError::BadParameter { name: "minor_r", .. })));
    assert!(generate::torus(1.0, 0.5, 2, 10).is_err());
    assert!(generate::torus(f64::NAN, 0.5, 8, 10).is_err());
}

#[test]
fn disk_counts_quality_density() {
    for rings in [1usize, 2, 5, 12] {
        let m = generate::disk(rings).unwrap();
        assert_eq!(m.n_vertices(), 1 + 3 * rings * (rings + 1));
        assert_eq!(m.n_faces(), 6 * rings * rings);
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_topology("disk", &he, 1, 0, 1);
        assert_eq!(he.boundary_loops()[0].len(), 6 * rings);
        for f in 0..m.n_faces() {
            assert!(normal(&m, f).0[2] > 0.0, "disk face {f} is clockwise");
        }
        for &v in he.boundary_loop_vertices(0).iter() {
            assert!((norm(m.position(v)) - 1.0).abs() < 1e-12);
        }
    }
    let m = generate::disk(30).unwrap();
    let a = min_angle_deg(&m);
    assert!(a > 35.0, "disk min angle {a}");
    // near-uniform density: triangle areas within a factor 2 of each other; total = π
    let areas: Vec<f64> = (0..m.n_faces()).map(|f| 0.5 * norm(normal(&m, f).0)).collect();
    let (mn, mx) = areas.iter().fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(mx / mn < 2.0, "area ratio {}", mx / mn);
    let total: f64 = areas.iter().sum();
    assert!((total - std::f64::consts::PI).abs() < 0.01);
    assert!(generate::disk(0).is_err());
}

#[test]
fn annulus_and_cylinder() {
    let m = generate::annulus(0.5, 1.0, 6, 40).unwrap();
    assert_eq!(m.n_vertices(), 40 * 7);
    assert_eq!(m.n_faces(), 2 * 40 * 6);
    let he = HalfEdgeMesh::new(&m).unwrap();
    assert_topology("annulus", &he, 0, 0, 2);
    for f in 0..m.n_faces() {
        assert!(normal(&m, f).0[2] > 0.0);
    }
    assert!(min_angle_deg(&m) > 30.0, "{}", min_angle_deg(&m));
    assert!(generate::annulus(1.0, 0.5, 3, 10).is_err());

    let c = generate::open_cylinder(1.0, 2.0, 32, 9).unwrap();
    assert_eq!(c.n_vertices(), 32 * 10);
    assert_eq!(c.n_faces(), 2 * 32 * 9);
    let he = HalfEdgeMesh::new(&c).unwrap();
    assert_topology("cylinder", &he, 0, 0, 2);
    for f in 0..c.n_faces() {
        let (n, ctr) = normal(&c, f);
        assert!(dot(n, [ctr[0], ctr[1], 0.0]) > 0.0, "cylinder face {f} points inward");
    }
    assert!(min_angle_deg(&c) > 40.0, "{}", min_angle_deg(&c));
}

#[test]
fn disk_with_holes_counts_topology() {
    for (k, res) in [(1usize, 4usize), (2, 4), (3, 6), (4, 3)] {
        let m = generate::disk_with_holes(k, res).unwrap();
        let l = generate::disk_with_holes_layers(res);
        assert_eq!(m.n_vertices(), 4 * k * res * l + 2 * (k * res + 1) + (k + 1) * (res - 1));
        assert_eq!(m.n_faces(), 8 * k * res * l);
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_topology("disk_with_holes", &he, 1 - k as i64, 0, k + 1);
        for f in 0..m.n_faces() {
            assert!(normal(&m, f).0[2] > 0.0, "face {f} clockwise");
        }
        assert!(min_angle_deg(&m) > 20.0, "k {k} res {res}: {}", min_angle_deg(&m));
    }
    assert_eq!(generate::disk_with_holes(2, 4).unwrap().n_faces(), 128);
    let d0 = generate::disk_with_holes(0, 5).unwrap();
    assert_eq!(d0, generate::disk(5).unwrap());
    assert!(generate::disk_with_holes(2, 1).is_err());
}

/// Segment–triangle intersection (Möller–Trumbore), strict.
fn segment_hits(p: [f64; 3], q: [f64; 3], t: [[f64; 3]; 3]) -> bool {
    let d = sub(q, p);
    let e1 = sub(t[1], t[0]);
    let e2 = sub(t[2], t[0]);
    let h = cross(d, e2);
    let a = dot(e1, h);
    if a.abs() < 1e-14 {
        return false;
    }
    let s = sub(p, t[0]);
    let u = dot(s, h) / a;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = cross(s, e1);
    let v = dot(d, qv) / a;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let tt = dot(e2, qv) / a;
    (0.0..=1.0).contains(&tt)
}

/// Brute-force check that no two faces without a common vertex intersect.
fn assert_embedded(name: &str, m: &Mesh) {
    let tri = |f: usize| {
        let t = m.triangles()[f];
        [m.positions()[t[0] as usize], m.positions()[t[1] as usize], m.positions()[t[2] as usize]]
    };
    let bbox: Vec<([f64; 3], [f64; 3])> = (0..m.n_faces())
        .map(|f| {
            let t = tri(f);
            let mut lo = t[0];
            let mut hi = t[0];
            for p in &t[1..] {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            (lo, hi)
        })
        .collect();
    for f in 0..m.n_faces() {
        for g in f + 1..m.n_faces() {
            let (a, b) = (m.triangles()[f], m.triangles()[g]);
            if a.iter().any(|v| b.contains(v)) {
                continue;
            }
            if (0..3).any(|k| bbox[f].1[k] < bbox[g].0[k] || bbox[g].1[k] < bbox[f].0[k]) {
                continue;
            }
            let (tf, tg) = (tri(f), tri(g));
            for k in 0..3 {
                assert!(!segment_hits(tf[k], tf[(k + 1) % 3], tg), "{name}: faces {f} and {g} intersect");
                assert!(!segment_hits(tg[k], tg[(k + 1) % 3], tf), "{name}: faces {f} and {g} intersect");
            }
        }
    }
}

#[test]
fn genus_surfaces_counts_topology_embedding() {
    for (g, res) in [(1usize, 8usize), (2, 8), (3, 8), (2, 16), (3, 16), (4, 12)] {
        let m = generate::genus_surface(g, res).unwrap();
        let (nu, nv, hu, hv, q) = generate::genus_surface_params(res);
        let gm = g as i64 - 1;
        let (nu, nv, hu, hv, q) = (nu as i64, nv as i64, hu as i64, hv as i64, q as i64);
        let v = g as i64 * nu * nv - 2 * gm * (2 * hu - 1) * (2 * hv - 1) + 4 * gm * (q - 1) * (hu + hv);
        let f = 2 * g as i64 * nu * nv - 16 * gm * hu * hv + 8 * gm * q * (hu + hv);
        assert_eq!(m.n_vertices() as i64, v, "g {g} res {res}: V");
        assert_eq!(m.n_faces() as i64, f, "g {g} res {res}: F");
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_topology("genus_surface", &he, 2 - 2 * g as i64, g, 0);
        assert!(signed_volume(&m) > 0.0, "g {g}: faces point inward");
        assert!(min_angle_deg(&m) > 15.0, "g {g} res {res}: min angle {}", min_angle_deg(&m));
        if res == 8 {
            assert_embedded("genus_surface", &m);
        }
    }
    assert_eq!(generate::genus_surface(2, 8).unwrap().n_faces(), 656);
    assert_eq!(generate::genus_surface(3, 16).unwrap().n_faces(), 3968);
    // the embedding check can fail: a segment through a triangle is detected
    let t = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    assert!(segment_hits([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], t));
    assert!(!segment_hits([0.0, 0.0, 0.5], [0.0, 0.0, 1.0], t));
    assert!(generate::genus_surface(0, 8).is_err());
}

// ---------------------------------------------------------------- shortest-path tree

fn bellman_ford(he: &HalfEdgeMesh, l: &[f64], root: usize) -> Vec<f64> {
    let mut d = vec![f64::INFINITY; he.n_vertices()];
    d[root] = 0.0;
    for _ in 0..he.n_vertices() {
        let mut changed = false;
        for (e, &le) in l.iter().enumerate() {
            let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
            let (a, b) = (a.idx(), b.idx());
            if d[a] + le < d[b] {
                d[b] = d[a] + le;
                changed = true;
            }
            if d[b] + le < d[a] {
                d[a] = d[b] + le;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    d
}

fn check_tree(he: &HalfEdgeMesh, l: &[f64], t: &SpanningTree) {
    for v in 0..he.n_vertices() {
        let vid = VertexId::from_idx(v);
        let p = t.path_to_root(he, vid);
        if vid == t.root {
            assert!(p.is_empty());
            continue;
        }
        assert_eq!(he.tail(p[0]), vid);
        assert_eq!(he.head(*p.last().unwrap()), t.root);
        for w in p.windows(2) {
            assert_eq!(he.head(w[0]), he.tail(w[1]));
        }
        let len: f64 = p.iter().map(|&h| l[he.edge(h).idx()]).sum();
        assert!((len - t.dist[v]).abs() <= 1e-12 * (1.0 + len));
        let down = t.path_from_root(he, vid);
        assert_eq!(he.tail(down[0]), t.root);
        assert_eq!(he.head(*down.last().unwrap()), vid);
        let h = t.parent[v].unwrap();
        assert_eq!(he.head(h), vid);
    }
}

#[test]
fn dijkstra_matches_bellman_ford() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // planar grids: the annulus (two boundaries) and the disk; random positive lengths and
    // the Euclidean ones
    for m in [generate::annulus(0.3, 1.0, 8, 30).unwrap(), generate::disk(9).unwrap()] {
        let he = HalfEdgeMesh::new(&m).unwrap();
        let euclid = lengths(&m, &he);
        let random: Vec<f64> = (0..he.n_edges()).map(|_| rng.random_range(0.1..2.0)).collect();
        // integer lengths make many ties
        let ties: Vec<f64> = (0..he.n_edges()).map(|_| rng.random_range(1..4) as f64).collect();
        for l in [euclid, random, ties] {
            for root in [0usize, he.n_vertices() / 2, he.n_vertices() - 1] {
                let t = shortest_path_tree(&he, &l, VertexId::from_idx(root)).unwrap();
                let bf = bellman_ford(&he, &l, root);
                for (v, (&d, &b)) in t.dist.iter().zip(&bf).enumerate() {
                    assert!((d - b).abs() <= 1e-12 * (1.0 + b), "vertex {v}: {d} vs {b}");
                }
                check_tree(&he, &l, &t);
                assert_eq!(t.order.len(), he.n_vertices());
                assert_eq!(t.edges(&he).len(), he.n_vertices() - 1);
                // deterministic
                assert_eq!(t, shortest_path_tree(&he, &l, VertexId::from_idx(root)).unwrap());
            }
        }
    }
}

#[test]
fn tree_rejects_bad_input() {
    let m = generate::disk(3).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let mut l = lengths(&m, &he);
    assert!(matches!(shortest_path_tree(&he, &l[1..], VertexId(0)), Err(TopologyError::LengthCount { .. })));
    assert!(matches!(shortest_path_tree(&he, &l, VertexId(10_000)), Err(TopologyError::InvalidVertex { .. })));
    l[5] = f64::NAN;
    let e = shortest_path_tree(&he, &l, VertexId(0)).unwrap_err();
    assert!(matches!(e, TopologyError::BadLength { edge: 5, .. }), "{e}");
    l[5] = -1.0;
    assert!(generators(&he, &l, None).is_err());
}

// ---------------------------------------------------------------- generators + cuts

#[test]
fn generated_closed_surfaces() {
    let cases: Vec<(&str, Mesh, usize)> = vec![
        ("icosphere", generate::icosphere(2).unwrap(), 0),
        ("torus", generate::torus(1.0, 0.4, 30, 12).unwrap(), 1),
        ("genus_surface(2)", generate::genus_surface(2, 12).unwrap(), 2),
        ("genus_surface(3)", generate::genus_surface(3, 10).unwrap(), 3),
    ];
    for (name, m, g) in cases {
        let he = HalfEdgeMesh::new(&m).unwrap();
        let gens = check_generators(name, &m, &he, g);
        if g == 0 {
            let cut = cut_graph(&he, &gens).unwrap();
            assert!(cut.is_empty());
            let fd = fundamental_domain(&he, &lengths(&m, &he)).unwrap();
            assert_eq!(fd.mesh.euler_characteristic(), 2, "the sphere is its own fundamental domain");
            continue;
        }
        check_cut(name, &m, &he, &gens);
    }
}

#[test]
fn real_closed_meshes() {
    for (name, g) in [("torus.off", 1usize), ("eight.off", 2), ("eight.nf7k.off", 2), ("kitten.nf20k.off", 1)] {
        let m = read_off(name);
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_topology(name, &he, 2 - 2 * g as i64, g, 0);
        let gens = check_generators(name, &m, &he, g);
        check_cut(name, &m, &he, &gens);
    }
}

#[test]
fn surfaces_with_boundary_cut_to_a_disk() {
    let cases: Vec<(&str, Mesh, usize, usize)> = vec![
        ("disk", generate::disk(4).unwrap(), 0, 1),
        ("annulus", generate::annulus(0.4, 1.0, 4, 24).unwrap(), 0, 2),
        ("open_cylinder", generate::open_cylinder(1.0, 1.0, 16, 4).unwrap(), 0, 2),
        ("disk_with_holes(1)", generate::disk_with_holes(1, 4).unwrap(), 0, 2),
        ("disk_with_holes(3)", generate::disk_with_holes(3, 5).unwrap(), 0, 4),
        ("eight.hole.off", read_off("eight.hole.off"), 2, 1),
        ("eight.open.off", read_off("eight.open.off"), 0, 4),
    ];
    for (name, m, g, b) in cases {
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_topology(name, &he, 2 - 2 * g as i64 - b as i64, g, b);
        let gens = check_generators(name, &m, &he, g);
        assert!(!he.is_boundary_vertex(gens.root), "{name}: default root should be interior");
        let s = check_cut(name, &m, &he, &gens);
        if b == 1 && g == 0 {
            assert!(s.cut_sides.is_empty(), "a disk needs no cut");
        }
    }
}

#[test]
fn slicing_one_generator() {
    // torus cut along one simple cycle: an annulus; genus 2 cut along one: genus 1, 2 holes
    for (m, g) in [(generate::torus(1.0, 0.4, 24, 10).unwrap(), 1usize), (read_off("eight.off"), 2)] {
        let he = HalfEdgeMesh::new(&m).unwrap();
        let gens = generators(&he, &lengths(&m, &he), None).unwrap();
        for cyc in &gens.genus_cycles {
            let s = slice_along_loops(&he, std::slice::from_ref(cyc)).unwrap();
            let t = topo(&s.mesh);
            assert_eq!((t.components, t.boundaries, t.genus), (1, 2, Some(g - 1)), "{:?}", s.report);
            assert_eq!(s.cut_sides.len(), cyc.len());
            // the two boundary loops each have as many edges as the cycle
            for lp in s.mesh.boundary_loops() {
                assert_eq!(lp.len(), cyc.len());
            }
        }
        // all generator cycles at once (no stems): still one disk? not necessarily; but
        // all genus loops (with stems) = the cut graph: one disk
        let s = slice_along_loops(&he, &gens.genus_loops).unwrap();
        assert_disk("all loops", &s, he.n_vertices());
    }
}

#[test]
fn torus_intersection_numbers_analytic() {
    let (nu, nv) = (20usize, 8usize);
    let m = generate::torus(1.0, 0.4, nu, nv).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let meridian: Vec<HalfedgeId> = (0..nv).map(|j| halfedge_between(&he, id(3, j), id(3, j + 1))).collect();
    let longitude: Vec<HalfedgeId> = (0..nu).map(|i| halfedge_between(&he, id(i, 2), id(i + 1, 2))).collect();
    let meridian2: Vec<HalfedgeId> = (0..nv).map(|j| halfedge_between(&he, id(11, j), id(11, j + 1))).collect();
    assert!(loop_is_closed(&he, &meridian) && loop_is_closed(&he, &longitude));
    let ml = intersection_number(&he, &meridian, &longitude).unwrap();
    assert_eq!(ml.abs(), 1);
    assert_eq!(intersection_number(&he, &longitude, &meridian).unwrap(), -ml);
    assert_eq!(intersection_number(&he, &meridian, &meridian).unwrap(), 0);
    assert_eq!(intersection_number(&he, &meridian, &meridian2).unwrap(), 0, "parallel meridians");
    // longitude twice around
    let twice: Vec<HalfedgeId> = longitude.iter().chain(longitude.iter()).copied().collect();
    assert_eq!(intersection_number(&he, &meridian, &twice).unwrap(), 2 * ml);
    // the reversed longitude
    let rev: Vec<HalfedgeId> = longitude.iter().rev().map(|&h| he.twin(h)).collect();
    assert_eq!(intersection_number(&he, &meridian, &rev).unwrap(), -ml);
    // the dual cochain is closed: zero around every face
    let w = dual_cochain(&he, &meridian).unwrap();
    for f in 0..he.n_faces() {
        let s: i64 = (0..3).map(|k| cochain_on(&he, &w, HalfedgeId((3 * f + k) as u32))).sum();
        assert_eq!(s, 0, "face {f}");
    }
    // tree–cotree loops: each is a (±1, ±1)-combination... their matrix is [[0, ±1], [∓1, 0]]
    let gens = generators(&he, &lengths(&m, &he), None).unwrap();
    let mm = intersection_matrix(&he, &gens.genus_loops).unwrap();
    assert_eq!(mm[0][0], 0);
    assert_eq!(mm[0][1].abs(), 1);
    // a generator cycle meets the meridian or the longitude
    let a = &gens.genus_cycles[0];
    let (p, q) = (intersection_number(&he, &meridian, a).unwrap(), intersection_number(&he, &longitude, a).unwrap());
    assert!(p != 0 || q != 0);
    // non-simple input is rejected by the dual cochain
    assert!(matches!(dual_cochain(&he, &twice), Err(TopologyError::NotSimple { .. })));
    assert!(dual_cochain(&he, &meridian[1..]).is_err());
}

#[test]
fn simple_cycle_cancels_backtracking() {
    let m = generate::torus(1.0, 0.4, 12, 6).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let a = halfedge_between(&he, 0, 1);
    let b = halfedge_between(&he, 1, 2);
    let lp = vec![a, b, he.twin(b), he.twin(a)];
    assert!(loop_is_closed(&he, &lp));
    assert!(simple_cycle(&he, &lp).is_empty());
    assert!(!loop_is_closed(&he, &[a, a]));
    assert!(!loop_is_closed(&he, &[]));
}

#[test]
fn generators_errors_and_determinism() {
    // two disjoint tori: not connected
    let t = generate::torus(1.0, 0.3, 10, 6).unwrap();
    let (p, tr, _) = t.clone().into_parts();
    let mut pos = p.clone();
    pos.extend(p.iter().map(|q| [q[0] + 5.0, q[1], q[2]]));
    let mut tris = tr.clone();
    tris.extend(tr.iter().map(|f| [f[0] + p.len() as u32, f[1] + p.len() as u32, f[2] + p.len() as u32]));
    let two = Mesh::new(pos, tris).unwrap();
    let he2 = HalfEdgeMesh::new(&two).unwrap();
    let l2 = lengths(&two, &he2);
    assert_eq!(generators(&he2, &l2, None).unwrap_err(), TopologyError::NotConnected(2));
    assert!(fundamental_domain(&he2, &l2).is_err());
    // the tree covers only the root's component
    let tr2 = shortest_path_tree(&he2, &l2, VertexId(0)).unwrap();
    assert!(!tr2.reached(VertexId(p.len() as u32)));
    assert!(tr2.dist[p.len()].is_infinite());
    assert!(tr2.path_to_root(&he2, VertexId(p.len() as u32)).is_empty());

    let m = read_off("eight.off");
    let he = HalfEdgeMesh::new(&m).unwrap();
    let l = lengths(&m, &he);
    let a = generators(&he, &l, None).unwrap();
    let b = generators(&he, &l, None).unwrap();
    assert_eq!(a.genus_loops, b.genus_loops);
    assert_eq!(a.generator_edges, b.generator_edges);
    // another root: still 2g independent loops based there
    let c = generators(&he, &l, Some(VertexId(100))).unwrap();
    assert_eq!(c.root, VertexId(100));
    assert_eq!(c.genus_loops.len(), 4);
    assert!(c.report.all_passed());
    assert!(matches!(generators(&he, &l, Some(VertexId(1 << 30))), Err(TopologyError::InvalidVertex { .. })));
    // slice rejects an edge id out of range
    assert!(matches!(slice(&he, &[EdgeId(1 << 30)]), Err(TopologyError::InvalidEdge { .. })));
    // loops are sorted by length
    let lens: Vec<f64> =
        a.genus_loops.iter().map(|lp| lp.iter().map(|&h| l[he.edge(h).idx()]).sum::<f64>()).collect();
    assert!(lens.windows(2).all(|w| w[0] <= w[1] + 1e-12), "{lens:?}");
}

#[test]
fn slice_vertex_copies_follow_wedges() {
    // a path of 3 cut edges inside a disk: the two interior end vertices stay single, the
    // two middle vertices split in two -> 2 extra vertices, one more boundary loop?
    // No: a slit is a disk with a slit = still a disk topologically, but with boundary
    // loop going around the slit: chi stays 1 and the new boundary is connected to ...
    // here the slit is interior, so the result is an annulus-like surface (2 loops).
    let m = generate::disk(6).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    // vertices on ring 2 along a path: pick centre 0 -> ring1 -> ring2 neighbour chain
    let c = VertexId(0);
    let n1 = he.neighbors(c)[0];
    let n2 = *he.neighbors(n1).iter().find(|&&v| v != c && !he.neighbors(c).contains(&v)).unwrap();
    let n3 = *he.neighbors(n2).iter().find(|&&v| v != n1 && !he.neighbors(n1).contains(&v) && !he.is_boundary_vertex(v)).unwrap();
    let e = |a: VertexId, b: VertexId| he.edge(halfedge_between(&he, a.0, b.0));
    let cut = vec![e(c, n1), e(n1, n2), e(n2, n3)];
    let s = slice(&he, &cut).unwrap();
    assert_eq!(s.mesh.n_vertices(), he.n_vertices() + 2);
    let t = topo(&s.mesh);
    assert_eq!((t.components, t.chi, t.boundaries), (1, 0, 2));
    assert_eq!(s.cut_sides.len(), 3);
    // cutting from the boundary inwards keeps a disk; the boundary vertex splits in two
    let bv = he.boundary_loop_vertices(0)[0];
    let inner = *he.neighbors(bv).iter().find(|&&v| !he.is_boundary_vertex(v)).unwrap();
    let s = slice(&he, &[e(bv, inner)]).unwrap();
    let t = topo(&s.mesh);
    assert_eq!((t.components, t.chi, t.boundaries), (1, 1, 1));
    assert_eq!(s.mesh.n_vertices(), he.n_vertices() + 1);
    // a single isolated interior edge cannot open
    let s = slice(&he, &[e(n1, n2)]).unwrap();
    assert_eq!(s.mesh.n_vertices(), he.n_vertices());
    assert!(s.cut_sides.is_empty());
    // per-edge pull-back
    let l = lengths(&m, &he);
    let ls = s.pull_back_edges(&l).unwrap();
    assert_eq!(ls.len(), s.mesh.n_edges());
    assert!(s.pull_back(&[0u8; 3]).is_err());
}


/// Remove the given faces (and the vertices no face uses any more).
fn remove_faces(m: &Mesh, drop: &[usize]) -> Mesh {
    let keep: Vec<[u32; 3]> =
        m.triangles().iter().enumerate().filter(|(f, _)| !drop.contains(f)).map(|(_, t)| *t).collect();
    let mut used = vec![false; m.n_vertices()];
    for t in &keep {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut id = vec![u32::MAX; m.n_vertices()];
    let mut pos = Vec::new();
    for v in 0..m.n_vertices() {
        if used[v] {
            id[v] = pos.len() as u32;
            pos.push(m.positions()[v]);
        }
    }
    let tris = keep.iter().map(|t| [id[t[0] as usize], id[t[1] as usize], id[t[2] as usize]]).collect();
    Mesh::new(pos, tris).unwrap()
}

#[test]
fn holes_in_closed_surfaces_and_degenerate_cases() {
    // a torus with three holes (one of them next to vertex 0), and a genus-3 surface with
    // two holes: genus loops plus boundary connections still cut them to a disk
    let t = generate::torus(1.0, 0.4, 30, 12).unwrap();
    let t3 = remove_faces(&t, &[0, 1, 2, 3, 200, 201, 401, 402, 403]);
    let s = generate::genus_surface(3, 10).unwrap();
    let s2 = remove_faces(&s, &[10, 11, 900, 901, 902]);
    // every vertex on the boundary (a strip), and a single triangle
    let strip = generate::annulus(0.8, 1.0, 1, 20).unwrap();
    let tri = Mesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
    for (name, m, g) in [("torus-3-holes", t3, 1usize), ("genus3-2-holes", s2, 3), ("strip", strip, 0), ("triangle", tri, 0)] {
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_eq!(he.genus(), Some(g), "{name}");
        let gens = check_generators(name, &m, &he, g);
        check_cut(name, &m, &he, &gens);
    }
}

#[test]
fn integer_determinant_exact() {
    assert_eq!(integer_determinant(&[vec![0, 1], vec![-1, 0]]), BigInt::from(1));
    assert_eq!(integer_determinant(&[vec![2, 0], vec![0, 3]]), BigInt::from(6));
    assert_eq!(integer_determinant(&[vec![1, 2], vec![2, 4]]), BigInt::from(0));
    // needs a row swap
    assert_eq!(integer_determinant(&[vec![0, 0, 1], vec![0, 1, 0], vec![1, 0, 0]]), BigInt::from(-1));
    let m = vec![vec![0, 1, 0, 0], vec![-1, 0, 0, 0], vec![0, 0, 0, 1], vec![0, 0, -1, 0]];
    assert_eq!(integer_determinant(&m), BigInt::from(1));
    assert_eq!(integer_determinant(&[]), BigInt::from(1));
}


/// Slits of a sliced surface: boundary vertices whose two boundary neighbours are copies of the
/// same original vertex (the two sides of a dangling cut edge).
fn slit_tips(s: &Sliced) -> usize {
    let m = &s.mesh;
    let mut tips = 0;
    for i in 0..m.boundary_loops().len() {
        let lv = m.boundary_loop_vertices(i);
        let n = lv.len();
        for k in 0..n {
            let (a, b) = (lv[(k + n - 1) % n], lv[(k + 1) % n]);
            if a != b && s.to_original[a.idx()] == s.to_original[b.idx()] {
                tips += 1;
            }
        }
    }
    tips
}

/// kitten.nf20k.off's tree–cotree cut keeps a stem from the root (vertex 0) to the genus loops:
/// sliced, it is a zero-width slit (a boundary vertex between two copies of one vertex), which
/// overlapped itself in the torus flattening. `prune_dangling` removes exactly those chains and
/// the result is still a disk without any slit; the unpruned cut is the planted defect.
#[test]
fn prune_dangling_removes_the_root_stem_slit_and_keeps_a_disk() {
    let mesh = conformal::mesh::io::read(std::path::Path::new(&mesh_path("kitten.nf20k.off"))).unwrap();
    let he = HalfEdgeMesh::new(&mesh).unwrap();
    let l = conformal::metric::lengths::EdgeLengths::from_positions(&he, mesh.positions()).unwrap();
    let gens = generators(&he, l.as_slice(), None).unwrap();
    let cut = cut_graph(&he, &gens).unwrap();
    let pruned = conformal::topology::cut::prune_dangling(&he, &cut);
    assert!(pruned.len() < cut.len(), "kitten's cut has a root stem");
    assert!(pruned.iter().all(|e| cut.contains(e)));
    let (full, thin) = (slice(&he, &cut).unwrap(), slice(&he, &pruned).unwrap());
    assert!(slit_tips(&full) >= 1, "the unpruned cut is a slit at the stem's end");
    assert_eq!(slit_tips(&thin), 0);
    for s in [&full, &thin] {
        assert_eq!((s.mesh.euler_characteristic(), s.mesh.boundary_loops().len(), s.mesh.n_components()), (1, 1, 1));
    }
    // a cut without dangling edges is left as it is
    assert_eq!(conformal::topology::cut::prune_dangling(&he, &pruned), pruned);
}

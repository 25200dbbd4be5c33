#[test]
fn scratch() {
    let mut m = conformal::mesh::io::read(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off"))).unwrap();
    for _ in 0..4 { m = conformal::mesh::generate::midpoint_subdivide(&m).unwrap(); }
    let he = conformal::HalfEdgeMesh::new(&m).unwrap();
    let l: Vec<f64> = (0..he.n_edges()).map(|e| { let [a, b] = he.edge_vertices(conformal::EdgeId::from_idx(e)); let (p, q) = (m.positions()[a.idx()], m.positions()[b.idx()]); ((p[0]-q[0]).powi(2)+(p[1]-q[1]).powi(2)+(p[2]-q[2]).powi(2)).sqrt() }).collect();
    let t = std::time::Instant::now();
    let r = conformal::ricci::layout::layout(&he, &l, conformal::hyperbolic::cosine_law::Geometry::Euclidean, &conformal::ricci::layout::LayoutParams { root: Some(conformal::topology::tree_cotree::central_root(&he)), policy: conformal::report::CheckPolicy::Lenient, ..Default::default() });
    eprintln!("total {:.2}", t.elapsed().as_secs_f64());
    let (_, rep) = r.unwrap();
    for x in &rep.timings { eprintln!("{} {:.3}", x.stage, x.seconds); }
}

//! Hyperbolic Ricci flow (Newton, inversive-distance packing, targets K = 0, geodesic area
//! 4π(g − 1)) on the genus-2 `eight.off` refined by 3, 4 and 5 rounds of midpoint (1 → 4)
//! subdivision (≈ 49k, 197k, 786k vertices), against ONE sparse Cholesky factorization
//! (symbolic analysis + numeric factorization, faer through `linalg::SparseCholesky`) of the
//! same mesh's cotangent Laplacian with a small diagonal shift, timed in the same process.
//!
//! Prints, per size: vertices, Newton iterations, flow seconds, the baseline factorization
//! seconds and their ratio ("factorization equivalents"); then the per-stage timings of the
//! whole `conformal uniformize` pipeline from the mesh file (`uniformize` with its default,
//! gating parameters, as the CLI runs it): read (file, half-edge mesh, lengths), flow (with
//! the polish), layout, deck group, root_search (only when the relation is ill-conditioned,
//! see `ricci::uniformize::ROOT_SEARCH_CONDITION`), cover (universal-cover tiles), write
//! (the domain OBJ with its Poincaré-disk `vt`), total, and total / flow (issue 10: at most
//! 2×, and ≤ 8 s at 196k; the default sizes are ¼×, 1× and 4× of 196k).
//!
//! Run: `cargo bench --bench ricci` (or, reusing the optimized dependencies of the dev
//! profile, `CARGO_PROFILE_DEV_OPT_LEVEL=3 CARGO_PROFILE_DEV_DEBUG=0 cargo bench --profile dev
//! --bench ricci`). Optional arguments: the subdivision rounds to run, e.g. `-- 3 4`, and
//! `g3` for a row of `genus_surface(3, 120)` (110k vertices, base-point search).
use conformal::dec::laplace::cotan_laplacian;
use conformal::hyperbolic::cosine_law::Geometry;
use conformal::linalg::SparseCholesky;
use conformal::metric::EdgeLengths;
use conformal::ricci::cover::{universal_cover, CoverParams};
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::{HalfEdgeMesh, Mesh};
use std::time::Instant;

fn midpoint_subdivide(mesh: &Mesh) -> Mesh {
    conformal::mesh::generate::midpoint_subdivide(mesh).expect("subdivided mesh")
}

fn main() {
    let rounds: Vec<u32> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect::<Vec<u32>>();
    let rounds = if rounds.is_empty() { vec![3, 4, 5] } else { rounds };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off");
    let base = conformal::mesh::io::read(std::path::Path::new(path)).expect("eight.off");
    println!("hyperbolic Ricci flow on eight.off (genus 2), midpoint subdivision; baseline: one Cholesky (symbolic + numeric) of the shifted cotangent Laplacian");
    println!(
        "{:>7} {:>9} {:>9} {:>6} {:>10} {:>12} {:>10} {:>14}",
        "rounds", "V", "F", "iters", "flow s", "factor s", "ratio", "max |K|"
    );
    for &k in &rounds {
        let mut mesh = base.clone();
        for _ in 0..k {
            mesh = midpoint_subdivide(&mesh);
        }
        let he = HalfEdgeMesh::new(&mesh).expect("half-edge");
        let lengths = EdgeLengths::from_positions(&he, mesh.positions()).expect("lengths");
        // baseline: one factorization of L + εI
        let lap = cotan_laplacian(&he, &lengths).expect("laplacian");
        let n = he.n_vertices();
        let mut trip = conformal::linalg::Triplets::with_capacity(n, n, lap.compute_nnz() + n);
        let mean_diag = {
            let mut s = 0.0;
            for j in 0..n {
                for (i, v) in lap.row_idx_of_col(j).zip(lap.val_of_col(j)) {
                    trip.push(i, j, *v);
                    if i == j {
                        s += v;
                    }
                }
            }
            s / n as f64
        };
        for i in 0..n {
            trip.push(i, i, 1e-8 * mean_diag);
        }
        let shifted = trip.to_csc().expect("csc");
        let t = Instant::now();
        let chol = SparseCholesky::new(&shifted).expect("baseline Cholesky");
        let factor_s = t.elapsed().as_secs_f64();
        let nnz_l = chol.nnz_factor();
        drop(chol);
        if std::env::var("RICCI_PROFILE").is_ok() {
            profile_parts(&he, &lengths);
        }
        drop((he, lengths));
        // the whole `conformal uniformize` pipeline, stage by stage, from the mesh file
        let file = std::env::temp_dir().join(format!("conformal_bench_ricci_{k}_{}.off", std::process::id()));
        conformal::mesh::io::write(&file, &mesh, None).expect("write input");
        let row = pipeline(&file);
        let _ = std::fs::remove_file(&file);
        println!(
            "{:>7} {:>9} {:>9} {:>6} {:>10.3} {:>12.3} {:>10.2} {:>14.3e}",
            k, n, row.faces, row.iterations, row.flow, factor_s, row.flow / factor_s, row.kmax
        );
        println!("        nnz(L) = {nnz_l}");
        row.print();
    }
    if std::env::args().any(|a| a == "g3") {
        // the genus-3 surface whose central root is ill-conditioned: the base-point search
        let m = conformal::mesh::generate::genus_surface(3, 120).expect("genus 3");
        let file = std::env::temp_dir().join(format!("conformal_bench_ricci_g3_{}.off", std::process::id()));
        conformal::mesh::io::write(&file, &m, None).expect("write input");
        let row = pipeline(&file);
        let _ = std::fs::remove_file(&file);
        println!("genus_surface(3, 120): V = {}, F = {}, {} Newton iterations", m.n_vertices(), row.faces, row.iterations);
        row.print();
    }
}

/// Stage timings of one `uniformize` run (what `conformal uniformize --png` does).
struct Row {
    faces: usize,
    iterations: usize,
    kmax: f64,
    read: f64,
    flow: f64,
    layout: f64,
    deck_group: f64,
    root_search: f64,
    cover: f64,
    write: f64,
    tiles: usize,
    mismatch: f64,
    consistency: f64,
    relation: f64,
    condition: f64,
    all_passed: bool,
}

impl Row {
    fn total(&self) -> f64 {
        self.read + self.flow + self.layout + self.deck_group + self.root_search + self.cover + self.write
    }
    fn print(&self) {
        println!(
            "        stages (s): read {:.3}, flow {:.3}, layout {:.3}, deck_group {:.3}, root_search {:.3}, cover {:.3} ({} tiles), write {:.3}, total {:.3}; total / flow = {:.2}",
            self.read,
            self.flow,
            self.layout,
            self.deck_group,
            self.root_search,
            self.cover,
            self.tiles,
            self.write,
            self.total(),
            self.total() / self.flow
        );
        println!(
            "        edge mismatch {:.2e} relative, consistency {:.2e}, relation residual {:.2e} (condition {:.2e}), all checks passed: {}",
            self.mismatch, self.consistency, self.relation, self.condition, self.all_passed
        );
    }
}

fn pipeline(file: &std::path::Path) -> Row {
    let t = Instant::now();
    let mesh = conformal::mesh::io::read(file).expect("read");
    let he = HalfEdgeMesh::new(&mesh).expect("half-edge");
    let lengths = EdgeLengths::from_positions(&he, mesh.positions()).expect("lengths");
    let read = t.elapsed().as_secs_f64();
    let u = uniformize(&he, &lengths, &UniformizeParams::default()).expect("uniformize (every check gated)");
    let secs = |s: &str| u.report.timings.iter().filter(|x| x.stage == s).map(|x| x.seconds).sum::<f64>() + 0.0; // an empty f64 sum is -0.0
    let (lay, grp) = (u.layout.as_ref().expect("layout"), u.group.as_ref().expect("deck group"));
    let t = Instant::now();
    let tiles = universal_cover(lay, grp, &CoverParams::default());
    let cover = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let out = file.with_extension("obj");
    let domain = lay.sliced.to_mesh(mesh.positions()).expect("domain");
    conformal::mesh::io::write(&out, &domain, Some(&lay.coords)).expect("write");
    let write = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&out);
    Row {
        faces: he.n_faces(),
        iterations: u.ricci.report.iterations,
        kmax: u.ricci.curvature.iter().fold(0.0f64, |a, x| a.max(x.abs())),
        read,
        flow: secs("flow"),
        layout: secs("layout"),
        deck_group: secs("deck_group"),
        root_search: secs("root_search"),
        cover,
        write,
        tiles: tiles.len(),
        mismatch: lay.max_relative_length_mismatch,
        consistency: grp.layout_consistency,
        relation: grp.relation_residual,
        condition: grp.relation_condition,
        all_passed: u.report.all_passed(),
    }
}

#[allow(dead_code)]
fn profile_parts(he: &HalfEdgeMesh, lengths: &EdgeLengths) {
    use conformal::ricci::circle_packing::{initial_packing, PackingScheme};
    use conformal::ricci::flow::{evaluate_packing, final_checks};
    let t = Instant::now();
    let p = initial_packing(Geometry::Hyperbolic, PackingScheme::InversiveDistance, he, lengths.as_slice()).unwrap();
    println!("  initial packing {:.3}", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let m = evaluate_packing(he, Geometry::Hyperbolic, &p.eta, &p.u).unwrap();
    println!("  evaluate_packing {:.3}", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let z = vec![0.0; he.n_vertices()];
    let a = vec![true; he.n_vertices()];
    let _ = final_checks(he, Geometry::Hyperbolic, &m.face_lengths, &z, &a, 1e-11);
    println!("  final checks {:.3}", t.elapsed().as_secs_f64());
}

//! Hyperbolic Ricci flow (Newton, inversive-distance packing, targets K = 0, geodesic area
//! 4π(g − 1)) on the genus-2 `eight.off` refined by 3, 4 and 5 rounds of midpoint (1 → 4)
//! subdivision (≈ 49k, 197k, 786k vertices), against ONE sparse Cholesky factorization
//! (symbolic analysis + numeric factorization, faer through `linalg::SparseCholesky`) of the
//! same mesh's cotangent Laplacian with a small diagonal shift, timed in the same process.
//!
//! Prints, per size: vertices, Newton iterations, residual history, flow seconds, the
//! baseline factorization seconds and their ratio ("factorization equivalents"); then the
//! per-stage timings of the rest of `conformal uniformize` on the same metric — layout
//! (with its sub-stages), deck group, cover (universal-cover tiles), write (the domain OBJ
//! with its Poincaré-disk `vt`) — and their sum as a ratio to the flow (issue 10: at most 1×,
//! growing near-linearly with the mesh; the default sizes are ¼×, 1× and 4× of 196k).
//!
//! Run: `cargo bench --bench ricci` (or, reusing the optimized dependencies of the dev
//! profile, `CARGO_PROFILE_DEV_OPT_LEVEL=3 CARGO_PROFILE_DEV_DEBUG=0 cargo bench --profile dev
//! --bench ricci`). Optional argument: the subdivision rounds to run, e.g. `-- 3 4`.
use conformal::dec::laplace::cotan_laplacian;
use conformal::hyperbolic::cosine_law::Geometry;
use conformal::linalg::SparseCholesky;
use conformal::metric::EdgeLengths;
use conformal::ricci::cover::{universal_cover, CoverParams};
use conformal::ricci::flow::{ricci_flow, BoundaryTarget, InitialScale, RicciParams, Targets};
use conformal::ricci::fuchsian::{deck_group, FuchsianParams};
use conformal::ricci::layout::{layout, LayoutParams};
use conformal::topology::tree_cotree::central_root;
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
        // the flow
        if std::env::var("RICCI_PROFILE").is_ok() { profile_parts(&he, &lengths); }
        let targets = Targets::uniform(&he, 0.0, BoundaryTarget::GeodesicCurvature(0.0));
        let params = RicciParams {
            geometry: Geometry::Hyperbolic,
            initial_scale: InitialScale::MatchTargetArea,
            ..Default::default()
        };
        let t = Instant::now();
        let res = ricci_flow(&he, &lengths, &targets, &params).expect("ricci flow");
        let flow_s = t.elapsed().as_secs_f64();
        let kmax = res.curvature.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        // the rest of the pipeline on the same metric
        let t = Instant::now();
        let lp = LayoutParams { root: Some(central_root(&he)), ..Default::default() };
        let (lay, lrep) = layout(&he, res.lengths.as_slice(), Geometry::Hyperbolic, &lp).expect("layout");
        let layout_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let (grp, _) = deck_group(&lay, &FuchsianParams::default()).expect("deck group");
        let deck_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let tiles = universal_cover(&lay, &grp, &CoverParams::default());
        let cover_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let out = std::env::temp_dir().join(format!("conformal_bench_ricci_{k}.obj"));
        let domain = lay.sliced.to_mesh(mesh.positions()).expect("domain");
        conformal::mesh::io::write(&out, &domain, Some(&lay.coords)).expect("write");
        let write_s = t.elapsed().as_secs_f64();
        let _ = std::fs::remove_file(&out);
        let sub: Vec<String> = lrep.timings.iter().map(|x| format!("{} {:.3}", x.stage, x.seconds)).collect();
        let rest = layout_s + deck_s + cover_s + write_s;
        println!(
            "{:>7} {:>9} {:>9} {:>6} {:>10.3} {:>12.3} {:>10.2} {:>14.3e}",
            k,
            n,
            he.n_faces(),
            res.report.iterations,
            flow_s,
            factor_s,
            flow_s / factor_s,
            kmax
        );
        println!(
            "        nnz(L) = {nnz_l}; total area {:.12} (4π = {:.12}); residuals {:?}",
            res.total_area,
            4.0 * std::f64::consts::PI,
            res.report.residuals.iter().map(|r| format!("{r:.2e}")).collect::<Vec<_>>()
        );
        println!(
            "        stages (s): flow {flow_s:.3}, layout {layout_s:.3} [{}], deck group {deck_s:.3}, cover {cover_s:.3} ({} tiles), write {write_s:.3}; rest / flow = {:.2}",
            sub.join(", "),
            tiles.len(),
            rest / flow_s
        );
        println!(
            "        layout: edge mismatch {:.2e} relative; deck group: consistency {:.2e}, relation residual {:.2e}",
            lay.max_relative_length_mismatch, grp.layout_consistency, grp.relation_residual
        );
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

//! Pants decomposition + hexagons (`registration::pants::decompose`: candidate words, traced
//! geodesics, refinement and cut, pants checks, hexagons, the seams traced and each pants cut
//! into its two hexagon meshes — `registration::seams`, column `seams_s`) of the genus-2
//! `mesh::generate::genus_surface(2, r)` after its hyperbolic uniformization, timed against
//! that uniformization's Ricci flow (the `flow` stage of `ricci::uniformize`) in the same
//! process. Prints per size: vertices, flow seconds, layout + deck-group seconds, pants
//! seconds (and its stages) and the ratio pants / flow (issue 11 target: ≤ 0.5× at 100k
//! vertices).
//!
//! Then the landmark case: an icosphere (`icosphere(k)`, default k = 5: 10k vertices) cut
//! along 3 slits (a pair of pants topologically), its hyperbolic metric with geodesic
//! boundary and layout (`topology::landmark_cut::hyperbolic_metric`), decomposed: pants
//! seconds vs that flow (argument `ico=K` to change k).
//!
//! Run: `cargo bench --bench pants` (or, reusing the optimized dev-profile dependencies,
//! `cargo bench --profile dev --bench pants`). Optional arguments: resolutions `r`
//! (default `70 140`: ≈ 25k and ≈ 100k vertices, the ¼× and 1× sizes; the 4× size is not
//! run by default).
use conformal::metric::EdgeLengths;
use conformal::registration::pants::{decompose, PantsParams};
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::HalfEdgeMesh;
use std::time::Instant;


fn landmark_case(k: u32) {
    use conformal::topology::landmark_cut::{cut_along_landmarks, hyperbolic_metric, HyperbolicMetricParams};
    let m = conformal::mesh::generate::icosphere(k).expect("icosphere");
    let he = HalfEdgeMesh::new(&m).expect("connectivity");
    let lms = conformal::topology::landmarks::spread_slits(&he, m.positions(), 3, 4).expect("slits");
    let cut = cut_along_landmarks(&he, &lms).expect("cut");
    let l = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
    let mut hp = HyperbolicMetricParams { policy: CheckPolicy::Lenient, ..Default::default() };
    hp.uniformize.with_layout = true;
    let (u, _) = hyperbolic_metric(&cut, &l, &hp).expect("hyperbolic metric");
    let flow = u.report.timings.iter().filter(|x| x.stage == "flow").map(|x| x.seconds).sum::<f64>();
    let pos = cut.pull_back(m.positions()).expect("positions");
    let t = Instant::now();
    let d = decompose(&u, Some(&pos), &PantsParams { policy: CheckPolicy::Lenient, ..Default::default() });
    let secs = t.elapsed().as_secs_f64();
    match d {
        Ok(d) => println!(
            "icosphere({k})+3 slits\t{}\t{flow:.3}\t-\t{secs:.3}\t-\t-\t{:.3}\t{} ({} pants, {} hexagons)",
            cut.mesh.n_vertices(),
            secs / flow,
            d.report.all_passed(),
            d.pants.len(),
            2 * d.pants.len()
        ),
        Err(e) => println!("icosphere({k})+3 slits\t{}\t{flow:.3}\t-\t{secs:.3}\t-\t-\t-\terror: {e}", cut.mesh.n_vertices()),
    }
}

fn main() {
    let ico: u32 = std::env::args().skip(1).find_map(|a| a.strip_prefix("ico=").and_then(|x| x.parse().ok())).unwrap_or(5);
    let res: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let res = if res.is_empty() { vec![70, 140] } else { res };
    println!("size\tvertices\tflow_s\tlayout_group_s\tpants_s\tcurves_s\tcut_s\tseams_s\tratio_pants_over_flow\tall_checks_passed\thexagon_meshes");
    for r in res {
        let m = conformal::mesh::generate::genus_surface(2, r).expect("genus-2 surface");
        let he = HalfEdgeMesh::new(&m).expect("connectivity");
        let l = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
        let up = UniformizeParams { policy: CheckPolicy::Lenient, ..Default::default() };
        let u = uniformize(&he, &l, &up).expect("uniformize");
        let stage = |n: &str| u.report.timings.iter().filter(|x| x.stage == n).map(|x| x.seconds).sum::<f64>();
        let flow = stage("flow");
        let t = Instant::now();
        let p = PantsParams { policy: CheckPolicy::Lenient, ..Default::default() };
        let d = decompose(&u, Some(m.positions()), &p);
        let secs = t.elapsed().as_secs_f64();
        match d {
            Ok(d) => {
                let st = |n: &str| d.report.timings.iter().filter(|x| x.stage == n).map(|x| x.seconds).sum::<f64>();
                let seams: f64 = d.pants.iter().map(|p| p.hexagons.seams_seconds).sum();
                let meshes: usize = d.pants.iter().filter_map(|p| p.hexagons.seams.as_ref().ok()).map(|s| s.meshes.len()).sum();
                println!(
                    "genus_surface(2,{r})\t{}\t{flow:.3}\t{:.3}\t{secs:.3}\t{:.3}\t{:.3}\t{seams:.3}\t{:.3}\t{}\t{meshes}",
                    he.n_vertices(),
                    stage("layout") + stage("deck_group"),
                    st("curves"),
                    st("cut"),
                    secs / flow,
                    d.report.all_passed()
                );
                println!("  stages: charts {:.3} s, curves {:.3} s, cut {:.3} s, pants checks {:.3} s, hexagons {:.3} s", st("charts"), st("curves"), st("cut"), st("pants_checks"), st("hexagons"));
                for c in d.report.failed_checks() {
                    println!("  failed: {}", conformal::report::failed_check_line(c));
                }
            }
            Err(e) => println!("genus_surface(2,{r})\t{}\t{flow:.3}\t-\t{secs:.3}\t-\t-\t-\terror: {e}", he.n_vertices()),
        }
    }
    landmark_case(ico);
}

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

/// `diag`: for each hexagon mesh corner off π/2 by more than 1e-7, the faces at it (lengths,
/// angle there, pants face), and every face not strictly counter-clockwise in the Klein layout.
fn diagnose(d: &conformal::registration::pants::PantsDecomposition) {
    use conformal::hyperbolic::cosine_law::{angles_from_lengths, Geometry};
    for (p, pa) in d.pants.iter().enumerate() {
        let Ok(s) = &pa.hexagons.seams else { continue };
        for (j, seam) in s.seams.iter().enumerate() {
            let c = &seam.crossings;
            let show = |i: usize| format!("f{} k{} s{:.17e} v{:?}", c[i].face, c[i].side, c[i].s, c[i].vertex);
            println!("  pants{p} seam{j}: {} crossings; first {} | {} ; last {} | {}", c.len(), show(0), show(1), show(c.len() - 1), show(c.len() - 2));
        }
        for (h, m) in s.meshes.iter().enumerate() {
            for (ci, &cv) in m.corners.iter().enumerate() {
                let err = (m.report.corner_angles[ci] - std::f64::consts::FRAC_PI_2).abs();
                if err <= 1e-7 {
                    continue;
                }
                println!("  pants{p} hexmesh{h} corner{ci} (vertex {cv}) off {err:.3e}:");
                for (f, t) in m.triangles.iter().enumerate() {
                    if let Some(k) = t.iter().position(|&v| v == cv) {
                        let l = m.face_lengths[f];
                        let a = angles_from_lengths(Geometry::Hyperbolic, l).map(|a| a[k]).unwrap_or(f64::NAN);
                        let o = m.face_origin[f];
                        println!("    face {f} {t:?} corner {k} angle {a:.17e} lengths {l:?} pants face {o} {:?} lengths {:?}", pa.triangles[o], pa.face_lengths[o]);
                    }
                }
            }
            for (f, t) in m.triangles.iter().enumerate() {
                let k = t.map(|v| m.klein[v as usize]);
                let o = (k[1][0] - k[0][0]) * (k[2][1] - k[0][1]) - (k[1][1] - k[0][1]) * (k[2][0] - k[0][0]);
                if !(o > 0.0) {
                    // per side: the neighbour across it (None: boundary) and its lengths
                    let nb: Vec<String> = (0..3)
                        .map(|s| {
                            let (a, b) = (t[(s + 1) % 3], t[(s + 2) % 3]);
                            match m.triangles.iter().position(|u| (0..3).any(|i| u[i] == b && u[(i + 1) % 3] == a)) {
                                Some(g) => format!("side {s}: face {g} {:?} {:?}", m.triangles[g], m.face_lengths[g]),
                                None => format!("side {s}: boundary"),
                            }
                        })
                        .collect();
                    println!("  pants{p} hexmesh{h} face {f} {t:?} Klein orientation {o:e} lengths {:?} pants face {}; {}", m.face_lengths[f], m.face_origin[f], nb.join("; "));
                }
            }
        }
    }
}

fn main() {
    let ico: u32 = std::env::args().skip(1).find_map(|a| a.strip_prefix("ico=").and_then(|x| x.parse().ok())).unwrap_or(5);
    let diag = std::env::args().skip(1).any(|a| a == "diag");
    // experiment knobs: snap=TOL (PantsParams::seam_snap_tolerance), nolocal (seam_local_crossings off), noflip (seam_flip_flat off)
    let snap: Option<f64> = std::env::args().skip(1).find_map(|a| a.strip_prefix("snap=").and_then(|x| x.parse().ok()));
    let nolocal = std::env::args().skip(1).any(|a| a == "nolocal");
    let noflip = std::env::args().skip(1).any(|a| a == "noflip");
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
        let mut p = PantsParams { policy: CheckPolicy::Lenient, ..Default::default() };
        if let Some(t) = snap {
            p.seam_snap_tolerance = t;
        }
        p.seam_local_crossings = !nolocal;
        p.seam_flip_flat = !noflip;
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
                if diag {
                    diagnose(&d);
                }
            }
            Err(e) => println!("genus_surface(2,{r})\t{}\t{flow:.3}\t-\t{secs:.3}\t-\t-\t-\terror: {e}", he.n_vertices()),
        }
    }
    landmark_case(ico);
}

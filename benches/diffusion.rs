//! Chapter-6 pipeline timings on synthetic colons (harness = false): the heat-diffusion
//! metric (spectrum k = 50 + Eq. 6.10) and the flattening with it (boundary-basis form,
//! Alg. 9) on a 55k-face colon with 10 handles and at ×¼ and ×4, against the dissertation's
//! 12.38 s (metric) and 11.55 s (flattening) for 55k faces; the in-process baseline is the
//! same flattening with the Euclidean metric (ratio printed). Targets: metric ≤ 2 s,
//! flattening ≤ 1 s at 55k faces. `handles_layout_s` is the whole single-valued flattening
//! of the genus-10 colon (`diffusion::handle_layout::flatten_with_handles`: boundary-basis
//! form, handle detection, slice and layout outside the regions) with the hdd metric, the
//! `flatten --metric --method rect` of a colon with handles. `cargo bench --bench diffusion [-- SCALES]`, e.g.
//! `-- 0.25 1` to skip ×4.
use conformal::diffusion::colon::{synthetic_colon, ColonParams};
use conformal::diffusion::flatten::{flatten_with_metric, FlattenParams};
use conformal::diffusion::handle_layout::flatten_with_handles;
use conformal::diffusion::handles::{detect_handles, HandleParams};
use conformal::diffusion::hdd_metric::{hdd_metric, HddParams};
use conformal::metric::EdgeLengths;
use conformal::report::CheckPolicy;
use conformal::HalfEdgeMesh;
use std::time::Instant;

fn main() {
    let scales: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let scales = if scales.is_empty() { vec![0.25, 1.0, 4.0] } else { scales };
    println!("faces\tvertices\tmetric_s\t(spectrum_s)\tflatten_hdd_s\tflatten_euclid_s\tratio_hdd/euclid\tdetect_s\thandles_layout_s\tlayout_only_s\tvs_dissertation_metric\tvs_dissertation_flatten");
    for s in scales {
        let faces = (55_000.0 * s) as usize;
        let c = synthetic_colon(&ColonParams::with_faces(faces, 10, 1)).expect("colon");
        let he = HalfEdgeMesh::new(&c.mesh).unwrap();
        let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
        let t0 = Instant::now();
        let (m, rep) = hdd_metric(&he, &eu, &HddParams { policy: CheckPolicy::Lenient, ..Default::default() }).expect("metric");
        let t_metric = t0.elapsed().as_secs_f64();
        let t_spec = rep.timings.iter().find(|t| t.stage == "spectrum").map_or(f64::NAN, |t| t.seconds);
        let fp = FlattenParams { policy: CheckPolicy::Lenient, ..Default::default() };
        let t1 = Instant::now();
        let (_, frep) = flatten_with_metric(&he, &m.lengths, &fp).expect("flatten");
        let t_flat = t1.elapsed().as_secs_f64();
        let stages: Vec<String> = frep.timings.iter().map(|t| format!("{} {:.3}", t.stage, t.seconds)).collect();
        let t2 = Instant::now();
        let _ = flatten_with_metric(&he, &eu, &fp).expect("flatten");
        let t_eu = t2.elapsed().as_secs_f64();
        let t3 = Instant::now();
        let (det, _) = detect_handles(&he, c.mesh.positions(), &m.lengths, &HandleParams { policy: CheckPolicy::Lenient, ..Default::default() }).expect("detect");
        let t_det = t3.elapsed().as_secs_f64();
        let t4 = Instant::now();
        let (lay, lrep) = flatten_with_handles(&he, c.mesh.positions(), &m.lengths, &fp, &HandleParams { policy: CheckPolicy::Lenient, ..Default::default() }).expect("layout");
        let t_lay = t4.elapsed().as_secs_f64();
        let t_lay_only = lrep.timings.iter().find(|t| t.stage == "layout").map_or(f64::NAN, |t| t.seconds);
        println!(
            "{}\t{}\t{t_metric:.3}\t({t_spec:.3})\t{t_flat:.3}\t{t_eu:.3}\t{:.2}\t{t_det:.3}\t{t_lay:.3}\t{t_lay_only:.3}\t{:.3}\t{:.3}\t[{} of 10 handles, all checks {}; layout: {} flips outside the regions, checks {}; flatten stages: {}]",
            he.n_faces(),
            he.n_vertices(),
            t_flat / t_eu,
            t_metric / 12.38,
            t_lay / 11.55,
            det.regions.len(),
            if rep.all_passed() { "passed" } else { "NOT passed" },
            lay.flips_outside.len(),
            if lrep.all_passed() { "passed" } else { "NOT passed" },
            stages.join(", ")
        );
    }
}

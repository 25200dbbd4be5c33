//! The target one-ring chart atlas (`registration::atlas`): `TargetAtlas::new` (transitions
//! between representative copies in certified double words, the rest in 256-bit) against
//! `TargetAtlas::new_reference` (every transition and frame in 256-bit, the construction
//! before), the charts and the f64 cover beside them, on the same cut surface in the same run
//! (alternating, best of `REPS`): the disk with 20 slits of `tests/many_slits.rs` at rings
//! 12 / 24 / 48 (×¼ / ×1 / ×4 vertices), and with `CONFORMAL_CONTE69=<dir>` the conte69 target
//! (`rh_mirrored.off` cut along `landmarks_10.txt`, the pipeline's target side).
//! Rows: `atlas  case  vertices  charts_s  cover_s  fast_s  reference_s  ratio_fast_over_reference
//! fast  refused  hp  identical  loadavg`; `identical` is whether every transition's bits agree.
use conformal::registration::atlas::TargetAtlas;
use conformal::registration::correspondence::TargetCover;
use conformal::registration::geodesics::Charts;
use conformal::ricci::uniformize::{Uniformization, UniformizeParams};
use conformal::topology::landmark_cut::{cut_along_landmarks, hyperbolic_metric, trim_boundary_ears, HyperbolicMetricParams};
use conformal::topology::landmarks::{Landmark, LandmarkKind};
use conformal::{HalfEdgeMesh, VertexId};
use std::time::Instant;

const REPS: usize = 5;

fn slit_disk(rings: usize) -> Uniformization {
    let m = conformal::mesh::generate::disk(rings).unwrap();
    let h = HalfEdgeMesh::new(&m).unwrap();
    let mut lms = vec![];
    // rings at the same relative radii as tests/many_slits.rs (5, 9, 13, 17, 21 of 24)
    for (ri, &(k0, c)) in [(5usize, 2usize), (9, 3), (13, 4), (17, 5), (21, 6)].iter().enumerate() {
        let k = (k0 * rings).div_ceil(24).max(1);
        let (n, start) = (6 * k, 1 + 3 * k * (k - 1));
        let len = (4 * rings / 24).max(3);
        for i in 0..c {
            let j0 = (i * n / c + ri * n / 7) % n;
            let vertices: Vec<VertexId> = (0..len).map(|t| VertexId::from_idx(start + (j0 + t) % n)).collect();
            lms.push(Landmark { name: None, kind: LandmarkKind::Slit, vertices, line: lms.len() + 1 });
        }
    }
    let cut = cut_along_landmarks(&h, &lms).unwrap();
    let l0 = conformal::metric::EdgeLengths::from_positions(&h, m.positions()).unwrap();
    let l = cut.lengths(&l0).unwrap();
    conformal::ricci::uniformize::uniformize(&cut.mesh, &l, &UniformizeParams { with_layout: true, ..Default::default() }).unwrap()
}

fn conte69(dir: &std::path::Path) -> Option<Uniformization> {
    let mesh = conformal::mesh::io::read(&dir.join("rh_mirrored.off")).ok()?;
    let h = HalfEdgeMesh::new(&mesh).ok()?;
    let lm = conformal::topology::landmarks::read_landmarks(&dir.join("landmarks_10.txt"), &h).ok()?;
    let trim = trim_boundary_ears(&mesh).ok()?;
    let lm = trim.landmarks_to_trimmed(&lm).ok()?;
    let h0 = HalfEdgeMesh::new(&trim.mesh).ok()?;
    let cut = cut_along_landmarks(&h0, &lm).ok()?;
    let l0 = conformal::metric::EdgeLengths::from_positions(&h0, trim.mesh.positions()).ok()?;
    let hp = HyperbolicMetricParams { uniformize: UniformizeParams { with_layout: true, ..UniformizeParams::default() }, ..Default::default() };
    hyperbolic_metric(&cut, &l0, &hp).ok().map(|(u, _)| u)
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg").map(|s| s.split_whitespace().next().unwrap_or("?").to_string()).unwrap_or_else(|_| "?".into())
}

fn row(name: &str, u: &Uniformization) {
    let (layout, group) = (u.layout.as_ref().unwrap(), u.group.as_ref().unwrap());
    let best = |v: &mut f64, t: Instant| *v = v.min(t.elapsed().as_secs_f64());
    let (mut tc, mut tv, mut tf, mut tr) = (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut out = None;
    for _ in 0..REPS {
        let t = Instant::now();
        let charts = Charts::new(layout, group).unwrap();
        best(&mut tc, t);
        let t = Instant::now();
        let cover = TargetCover::new(&charts).unwrap();
        best(&mut tv, t);
        let t = Instant::now();
        let fast = TargetAtlas::new(&cover).unwrap();
        best(&mut tf, t);
        let t = Instant::now();
        let reference = TargetAtlas::new_reference(&cover).unwrap();
        best(&mut tr, t);
        let same = fast.transition.iter().zip(&reference.transition).all(|(a, b)| {
            let (a, b) = (a.entries(), b.entries());
            (0..4).all(|k| a[k].re.to_bits() == b[k].re.to_bits() && a[k].im.to_bits() == b[k].im.to_bits())
        });
        out = Some((fast.stats, same));
    }
    let (s, same) = out.unwrap();
    println!(
        "atlas\t{name}\t{}\t{tc:.4}\t{tv:.4}\t{tf:.4}\t{tr:.4}\t{:.3}\t{}\t{}\t{}\t{same}\t{}",
        layout.mesh.n_vertices(),
        tf / tr,
        s.fast,
        s.fast_refused,
        s.hp,
        loadavg()
    );
}

fn main() {
    println!("# threads {}", rayon::current_num_threads());
    println!("atlas\tcase\tvertices\tcharts_s\tcover_s\tfast_s\treference_s\tratio_fast_over_reference\tfast\trefused\thp\tidentical\tloadavg");
    for rings in [12, 24, 48] {
        row(&format!("slit_disk_{rings}"), &slit_disk(rings));
    }
    match std::env::var("CONFORMAL_CONTE69") {
        Ok(d) => match conte69(std::path::Path::new(&d)) {
            Some(u) => row("conte69_rh_10", &u),
            None => println!("# conte69: could not build the target side from {d}"),
        },
        Err(_) => println!("# conte69 skipped: set CONFORMAL_CONTE69"),
    }
}

use conformal::maps::harmonic::*;
use conformal::maps::quadrilateral::*;
use conformal::maps::spherical::*;
use conformal::maps::slit::*;
use conformal::mesh::{generate, io, validate::validated};
use conformal::metric::EdgeLengths;
use conformal::{HalfEdgeMesh, Mesh};
use std::path::Path;

fn prep(m: Mesh) -> (Mesh, HalfEdgeMesh, EdgeLengths) {
    let (m, he) = conformal::mesh::validate::validated_allowing(m, &[conformal::mesh::validate::ProblemKind::DuplicateVertex]).expect("valid");
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    (m, he, l)
}
fn load(n: &str) -> Mesh { io::read(Path::new(&format!("{}/../shared/meshes/{n}", env!("CARGO_MANIFEST_DIR")))).unwrap() }
fn pr(tag: &str, b: &verify::cauchy_riemann::BeltramiReport) {
    println!("MEAS {tag:40} mean {:.3e} p95 {:.3e} max {:.3e} h {:.3e} mean/h {:.3} p95/h {:.3}", b.area_weighted_mean_abs_mu, b.p95_abs_mu, b.max_abs_mu, b.mesh_size, b.area_weighted_mean_abs_mu / b.mesh_size, b.p95_abs_mu / b.mesh_size);
}
fn fl(he: &HalfEdgeMesh, l: &EdgeLengths) -> Vec<[f64; 3]> { face_lengths(he, l) }

#[test]
fn measure() {
    let a = DiskMapOptions { allow_flips: true, ..Default::default() };
    let mut disks: Vec<(String, Mesh)> = vec![];
    for n in ["face.off", "woody.obj", "bunny.obj"] {
        let m = load(n);
        let m1 = generate::midpoint_subdivide(&m).unwrap();
        disks.push((n.into(), m)); disks.push((format!("{n}/1"), m1.clone()));
        if n == "face.off" { disks.push((format!("{n}/2"), generate::midpoint_subdivide(&m1).unwrap())); }
    }
    for (n, m) in disks {
        let (_m, he, l) = prep(m);
        for (w, o) in [("default", DiskMapOptions::default()), ("cot", DiskMapOptions { fallback: vec![], ..a.clone() })] {
            let Ok((d, _)) = disk_harmonic_map(&he, &l, &o) else { println!("MEAS disk {n} {w} failed"); continue };
            let b = verify::cauchy_riemann::beltrami_lengths(he.triangles(), &fl(&he, &l), &d.uv);
            pr(&format!("disk {n} {w} {:?}", d.weights), &b);
            if w == "default" {
                let s: Vec<[f64;2]> = d.uv.iter().map(|p| [1.3*p[0], p[1]]).collect();
                pr(&format!("disk-stretch {n}"), &verify::cauchy_riemann::beltrami_lengths(he.triangles(), &fl(&he, &l), &s));
                if let Ok(c) = quarter_corners(&he, &l) {
                    if let Ok((q, _)) = quadrilateral_map(&he, &l, c, &QuadOptions { allow_flips: true, ..Default::default() }) {
                        pr(&format!("quad {n} {:?}", q.weights), &verify::cauchy_riemann::beltrami_lengths(he.triangles(), &fl(&he, &l), &q.uv));
                        let s: Vec<[f64;2]> = q.uv.iter().map(|p| [1.3*p[0], p[1]]).collect();
                        pr(&format!("quad-stretch {n}"), &verify::cauchy_riemann::beltrami_lengths(he.triangles(), &fl(&he, &l), &s));
                    }
                }
            }
        }
    }
    for r in [8usize, 16, 32] {
        let (_m, he, l) = prep(generate::disk(r).unwrap());
        let c = quarter_corners(&he, &l).unwrap();
        let (q, _) = quadrilateral_map(&he, &l, c, &QuadOptions::default()).unwrap();
        pr(&format!("quad gen-disk({r})"), &verify::cauchy_riemann::beltrami_lengths(he.triangles(), &fl(&he, &l), &q.uv));
    }
    for (nr, na) in [(8usize, 64usize), (16, 128), (33, 300)] {
        let (_m, he, l) = prep(generate::annulus(0.4, 1.0, nr, na).unwrap());
        let (p, _) = annulus_map(&he, &l, None).unwrap();
        pr(&format!("annulus {nr}x{na}"), &verify::cauchy_riemann::beltrami_lengths(&p.triangles, &fl(&he, &l), &p.uv));
        let s: Vec<[f64;2]> = p.uv.iter().map(|p| [1.3*p[0], p[1]]).collect();
        pr(&format!("annulus-stretch {nr}x{na}"), &verify::cauchy_riemann::beltrami_lengths(&p.triangles, &fl(&he, &l), &s));
    }
    for (na, nu) in [(32usize, 16usize), (64, 32), (128, 64)] {
        let (_m, he, l) = prep(generate::open_cylinder(1.0, 2.0, na, nu).unwrap());
        let (p, _) = rectangle_map(&he, &l, None).unwrap();
        let s = p.sliced.as_ref().unwrap();
        let sl: Vec<f64> = s.edge_to_original.iter().map(|e| l.get(*e)).collect();
        let sl = EdgeLengths::new_unchecked(&s.mesh, sl).unwrap();
        pr(&format!("cylinder {na}x{nu}"), &verify::cauchy_riemann::beltrami_lengths(&p.triangles, &face_lengths(&s.mesh, &sl), &p.uv));
    }
    for res in [4usize, 8, 16] {
        let (_m, he, l) = prep(generate::disk_with_holes(3, res).unwrap());
        let (p, _) = slit_map(&he, &l, None).unwrap();
        pr(&format!("slit3 res{res}"), &verify::cauchy_riemann::beltrami_lengths(&p.triangles, &fl(&he, &l), &p.uv));
    }
    for n in ["eight.open.off"] {
        let m = load(n);
        for (k, m) in [(0, m.clone()), (1, generate::midpoint_subdivide(&m).unwrap())] {
            let (_m, he, l) = prep(m);
            match slit_map(&he, &l, None) {
                Ok((p, _)) => pr(&format!("slit {n}/{k}"), &verify::cauchy_riemann::beltrami_lengths(&p.triangles, &fl(&he, &l), &p.uv)),
                Err(e) => println!("MEAS slit {n} {e}"),
            }
        }
    }
    let mut sph: Vec<(String, Mesh)> = vec![];
    for n in ["sphere.off", "spot.obj", "maxplanck.nf25k.off"] { let m = load(n); sph.push((n.into(), m.clone())); if n != "maxplanck.nf25k.off" { sph.push((format!("{n}/1"), generate::midpoint_subdivide(&m).unwrap())); } }
    for s in 2..=5 { sph.push((format!("ico{s}"), generate::icosphere(s).unwrap())); }
    for (n, m) in sph {
        let (_m, he, l) = prep(m);
        let (s, _) = spherical_conformal_map(&he, &l, &SphereOptions::default()).unwrap();
        let b = verify::cauchy_riemann::beltrami_chordal(he.triangles(), &fl(&he, &l), &s.points);
        pr(&format!("sphere {n} {}", s.method), &b);
        let st: Vec<[f64;3]> = s.points.iter().map(|p| { let q = [1.3*p[0], p[1], p[2]]; let r = (q[0]*q[0]+q[1]*q[1]+q[2]*q[2]).sqrt(); [q[0]/r, q[1]/r, q[2]/r] }).collect();
        pr(&format!("sphere-stretch {n}"), &verify::cauchy_riemann::beltrami_chordal(he.triangles(), &fl(&he, &l), &st));
    }
}

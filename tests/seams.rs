//! Seams traced on the pants meshes and each pants cut into its two right-angled hexagon
//! meshes (issue 11 Deliver 5, 7): eight.off, eight.nf7k.off, a sphere with three slits;
//! face.off with four slits and genus_surface(3, 16) run leniently; planted defects of every
//! new check.
use conformal::metric::EdgeLengths;
use conformal::registration::pants::{decompose, PantsDecomposition, PantsParams};
use conformal::registration::PantsError;
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::HalfEdgeMesh;
use std::f64::consts::PI;
use std::sync::OnceLock;

fn mesh_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes").join(name)
}

fn lenient(d: Result<PantsDecomposition, PantsError>) -> PantsDecomposition {
    match d {
        Ok(d) => d,
        Err(PantsError::CheckFailed(f)) => f.into_result::<PantsDecomposition>().expect("result"),
        Err(e) => panic!("{e}"),
    }
}

fn decompose_closed(m: &conformal::Mesh) -> PantsDecomposition {
    let he = HalfEdgeMesh::new(m).expect("connectivity");
    let l0 = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
    let u = uniformize(&he, &l0, &UniformizeParams::default()).expect("hyperbolic uniformization");
    lenient(decompose(&u, Some(m.positions()), &PantsParams { policy: CheckPolicy::Lenient, ..Default::default() }))
}

fn eight() -> &'static PantsDecomposition {
    static C: OnceLock<PantsDecomposition> = OnceLock::new();
    C.get_or_init(|| decompose_closed(&conformal::mesh::io::read(&mesh_path("eight.off")).expect("eight.off")))
}

fn print_seam_checks(d: &PantsDecomposition) {
    for ch in d.report.all_checks() {
        if ch.name.contains("seam") || ch.name.contains("hexmesh") || !ch.pass {
            eprintln!("{} {:.3e} <= {:.1e} {} {}", ch.name, ch.value, ch.tolerance, ch.pass, if ch.pass { "" } else { &ch.detail });
        }
    }
}

/// The properties every cut pants must have, beyond the gating checks: two meshes, three
/// seams with feet on the boundaries they join, the hexagon meshes tiling the pants (areas
/// summing to its area, every pants face in one mesh or split between both), the six
/// corners at the seam feet.
fn assert_cut(d: &PantsDecomposition, hexagons: usize) {
    print_seam_checks(d);
    let mut n = 0;
    for (p, pa) in d.pants.iter().enumerate() {
        let s = pa.hexagons.seams.as_ref().unwrap_or_else(|e| panic!("pants {p}: {e}"));
        assert_eq!(s.meshes.len(), 2);
        assert_eq!(s.seams.len(), 3);
        n += s.meshes.len();
        let h1 = &pa.hexagons.hexagons[0];
        for (j, seam) in s.seams.iter().enumerate() {
            assert_eq!(seam.boundaries, [h1.boundary[j], h1.boundary[(j + 1) % 3]]);
            assert!(seam.crossings.len() >= 2);
            assert!((seam.length - seam.hexagon_side).abs() < 1e-6, "seam {j}: traced {} vs side {}", seam.length, seam.hexagon_side);
            for c in &seam.crossings {
                assert!(c.s > 0.0 && c.s < 1.0 && c.t > 0.0 && c.t < 1.0);
            }
        }
        let area: f64 = s.meshes.iter().map(|m| m.report.area).sum();
        assert!((area - pa.area).abs() < 1e-8, "hexagon areas {area} vs pants {}", pa.area);
        let mut seen = vec![0u8; pa.triangles.len()];
        for (h, m) in s.meshes.iter().enumerate() {
            for &o in &m.face_origin {
                seen[o] |= 1 << h;
            }
            assert_eq!((m.report.chi, m.report.loops, m.report.components), (1, 1, 1));
            for a in m.report.corner_angles {
                assert!((a - PI / 2.0).abs() < 1e-7, "corner angle {a}");
            }
            assert!((m.report.area - PI).abs() < 1e-8);
            assert_eq!(m.report.non_convex_corners + m.report.non_positive_faces, 0);
        }
        let split = seen.iter().filter(|&&x| x == 3).count();
        // a pants face in no hexagon mesh was dropped by a tiny-edge collapse
        // (seams::TINY_EDGE): it must be degenerate, a side below 1e-7 of the mean face size
        let mean = pa.face_lengths.iter().map(|l| l[0].max(l[1]).max(l[2])).sum::<f64>() / pa.face_lengths.len() as f64;
        for (f, _) in seen.iter().enumerate().filter(|(_, &x)| x == 0) {
            let l = pa.face_lengths[f];
            assert!(l[0].min(l[1]).min(l[2]) < 1e-7 * mean, "pants face {f} is in no hexagon mesh but not degenerate: {l:?}");
            assert!(s.collapsed_vertices > 0);
        }
        assert_eq!(split, s.split_faces, "faces split between the two hexagons");
    }
    assert_eq!(n, hexagons);
}

#[test]
fn eight_four_hexagon_meshes_all_checks_pass() {
    let d = eight();
    assert!(d.report.all_passed());
    assert_eq!(d.pants.len(), 2);
    assert_cut(d, 4);
    // the README's figures for eight.off, asserted at most 2x above them
    let worst = |suffix: &str| d.report.all_checks().iter().filter(|c| c.name.contains("hexmesh") && c.name.ends_with(suffix)).map(|c| c.value).fold(0.0, f64::max);
    let seam_side = d.report.all_checks().iter().filter(|c| c.name.contains("_seam") && c.name.ends_with("_side")).map(|c| c.value).fold(0.0, f64::max);
    eprintln!("FIGURES corners {:.2e} layout {:.2e} sides {:.2e} area {:.2e} seam_side {:.2e}", worst("_right_corners"), worst("_layout"), worst("_sides"), worst("_area"), seam_side);
    // (with f64 deck charts and the word's holonomy in the pants lifts: corners 4.8e-10,
    // layout 1.1e-8, seam sides 4.8e-10)
    assert!(worst("_right_corners") < 2.2e-12, "corner angles {}", worst("_right_corners"));
    assert!(worst("_layout") < 2.6e-12, "layout {}", worst("_layout"));
    assert!(worst("_sides") < 1.8e-9, "congruence {}", worst("_sides"));
    assert!(seam_side < 8.8e-14, "seam sides {seam_side}");
}

#[test]
fn eight_nf7k_four_hexagon_meshes_all_checks_pass() {
    let d = decompose_closed(&conformal::mesh::io::read(&mesh_path("eight.nf7k.off")).expect("eight.nf7k.off"));
    assert!(d.report.all_passed());
    assert_eq!(d.pants.len(), 2);
    assert_cut(&d, 4);
    // the README's figures, at most 2x above
    let worst = |suffix: &str| d.report.all_checks().iter().filter(|c| c.name.contains("hexmesh") && c.name.ends_with(suffix)).map(|c| c.value).fold(0.0, f64::max);
    let seam_side = d.report.all_checks().iter().filter(|c| c.name.contains("_seam") && c.name.ends_with("_side")).map(|c| c.value).fold(0.0, f64::max);
    eprintln!("FIGURES corners {:.2e} layout {:.2e} sides {:.2e} area {:.2e} seam_side {:.2e}", worst("_right_corners"), worst("_layout"), worst("_sides"), worst("_area"), seam_side);
    // (with f64 deck charts and the word's holonomy in the pants lifts: corners 1.0e-8,
    // layout 2.5e-7, sides 1.9e-8)
    assert!(worst("_right_corners") < 1.4e-12, "corner angles {}", worst("_right_corners"));
    assert!(worst("_layout") < 6.8e-12, "layout {}", worst("_layout"));
    assert!(worst("_sides") < 8.8e-13, "congruence {}", worst("_sides"));
}

fn cut_and_decompose(m: &conformal::Mesh, lms: &[conformal::topology::landmarks::Landmark]) -> PantsDecomposition {
    use conformal::topology::landmark_cut::{cut_along_landmarks, hyperbolic_metric, HyperbolicMetricParams};
    let he = HalfEdgeMesh::new(m).unwrap();
    let cut = cut_along_landmarks(&he, lms).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let mut hp = HyperbolicMetricParams { policy: CheckPolicy::Lenient, ..Default::default() };
    hp.uniformize.with_layout = true;
    let (u, _) = hyperbolic_metric(&cut, &l, &hp).unwrap();
    let positions = cut.pull_back(m.positions()).unwrap();
    lenient(decompose(&u, Some(&positions), &PantsParams { policy: CheckPolicy::Lenient, ..Default::default() }))
}

#[test]
fn sphere_with_three_slits_two_hexagon_meshes() {
    let m = conformal::mesh::generate::icosphere(3).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let lms = conformal::topology::landmarks::spread_slits(&he, m.positions(), 3, 3).expect("room for the slits");
    let d = cut_and_decompose(&m, &lms);
    assert!(d.report.all_passed());
    assert_eq!(d.pants.len(), 1);
    assert_cut(&d, 2);
    let worst = d.report.all_checks().iter().filter(|c| c.name.contains("hexmesh") || c.name.contains("seam")).map(|c| c.value).fold(0.0, f64::max);
    assert!(worst < 1.5e-13, "sphere with 3 slits: worst seam check {worst}");
}

#[test]
fn cli_writes_hexagon_groups_and_seams() {
    let dir = std::env::temp_dir().join(format!("conformal_seams_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (obj, rep, png) = (dir.join("out.obj"), dir.join("r.json"), dir.join("p.png"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_conformal"))
        .args(["pants", mesh_path("eight.off").to_str().unwrap(), "-o", obj.to_str().unwrap(), "--report", rep.to_str().unwrap(), "--png", png.to_str().unwrap()])
        .output()
        .expect("run conformal");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read_to_string(&obj).unwrap().lines().any(|l| l == "g pants1"), "the refined OBJ keeps its pants groups");
    let text = std::fs::read_to_string(dir.join("out.hexagons.obj")).unwrap();
    for g in ["g pants0_hex0", "g pants0_hex1", "g pants1_hex0", "g pants1_hex1"] {
        assert!(text.lines().any(|l| l == g), "missing {g}");
    }
    // every group a disk
    let mut groups: Vec<Vec<[u32; 3]>> = Vec::new();
    for l in text.lines() {
        if l.starts_with("g ") {
            groups.push(Vec::new());
        } else if let Some(f) = l.strip_prefix("f ") {
            let v: Vec<u32> = f.split_whitespace().map(|x| x.parse().unwrap()).collect();
            groups.last_mut().expect("a group before faces").push([v[0], v[1], v[2]]);
        }
    }
    assert_eq!(groups.len(), 4);
    for g in &groups {
        assert_eq!(verify::pants::surface_counts(g), (1, 1, 1));
    }
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(r["all_checks_passed"], true);
    let seams = r["seams"].as_array().unwrap();
    assert_eq!(seams.len(), 6);
    for x in seams {
        let (l, side) = (x["length"].as_f64().unwrap(), x["hexagon_side"].as_f64().unwrap());
        assert!((l - side).abs() < 1e-6 && l > 0.0);
        assert!(x["crossings"].as_array().unwrap().len() >= 2);
    }
    let hex = r["hexagons"].as_array().unwrap();
    assert_eq!(hex.len(), 4);
    let faces: u64 = hex.iter().map(|h| h["faces"].as_u64().unwrap()).sum();
    let f_lines = text.lines().filter(|l| l.starts_with("f ")).count() as u64;
    assert_eq!(faces, f_lines);
    for p in r["pants"].as_array().unwrap() {
        assert_eq!(p["seams"].as_array().unwrap().len(), 3);
        assert!(p["boundaries"].as_array().unwrap().iter().all(|b| b["length"].as_f64().unwrap() > 0.0));
    }
    assert!(r["cutting_curves"].as_array().unwrap().iter().all(|c| c["length"].as_f64().unwrap() > 0.0));
    assert!(hex.iter().all(|h| h["angles"].as_array().unwrap().len() == 6 && h["sides"].as_array().unwrap().len() == 6));
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    let _ = std::fs::remove_dir_all(&dir);
}

/// face.off with 4 slits and genus_surface(3, 16), run leniently with their seam checks
/// printed (both pass every check gated in tests/pants.rs); a pants that could not be cut
/// would say so in a failing `pants<p>_seams` check, never silently.
#[test]
fn face_four_slits_and_genus3_leniently() {
    let m0 = conformal::mesh::io::read(&mesh_path("face.off")).unwrap();
    let he0 = HalfEdgeMesh::new(&m0).unwrap();
    let lms0 = conformal::topology::landmarks::read_landmarks(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/face.4slits.landmarks")), &he0).unwrap();
    let trim = conformal::topology::landmark_cut::trim_boundary_ears(&m0).unwrap();
    let lms = trim.landmarks_to_trimmed(&lms0).unwrap();
    let face = cut_and_decompose(&trim.mesh, &lms);
    let g3 = decompose_closed(&conformal::mesh::generate::genus_surface(3, 16).unwrap());
    for (name, d, pants) in [("face.off 4 slits", &face, 3), ("genus_surface(3, 16)", &g3, 4)] {
        eprintln!("== {name}");
        assert_eq!(d.pants.len(), pants);
        print_seam_checks(d);
        for (p, pa) in d.pants.iter().enumerate() {
            match &pa.hexagons.seams {
                Ok(s) => {
                    assert_eq!(s.meshes.len(), 2);
                    eprintln!("{name}: pants {p} cut, {} + {} faces", s.meshes[0].triangles.len(), s.meshes[1].triangles.len());
                }
                Err(e) => {
                    eprintln!("{name}: pants {p} not cut: {e}");
                    let all = d.report.all_checks();
                    let c = all.iter().find(|c| c.name == format!("pants{p}_seams")).expect("a seams check");
                    assert!(!c.pass);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// planted defects: each new check fails on a perturbed hexagon mesh

fn mesh_checks(t: &[[u32; 3]], l: &[[f64; 3]], c: &[u32; 6], z: &[[f64; 2]], hex: &[[f64; 2]; 6]) -> Vec<conformal::report::Check> {
    use conformal::registration::hexagons::{SEAM_ANGLE_TOLERANCE, SEAM_AREA_TOLERANCE, SEAM_LAYOUT_TOLERANCE};
    let layout_tol = PantsParams::default().length_tolerance.max(SEAM_LAYOUT_TOLERANCE);
    verify::pants::hexagon_mesh(t, l, c, z, hex).checks("h_", SEAM_ANGLE_TOLERANCE, SEAM_AREA_TOLERANCE + 1e-11 * t.len() as f64, layout_tol)
}

fn failed(checks: &[conformal::report::Check]) -> Vec<String> {
    checks.iter().filter(|c| !c.pass).map(|c| c.name.clone()).collect()
}

fn to_poincare(k: [f64; 2]) -> [f64; 2] {
    let s = 1.0 / (1.0 + (1.0 - k[0] * k[0] - k[1] * k[1]).sqrt());
    [k[0] * s, k[1] * s]
}

#[test]
fn planted_defects_fail_the_hexagon_mesh_checks() {
    let d = eight();
    let pa = &d.pants[0];
    let s = pa.hexagons.seams.as_ref().expect("seams");
    for (h, m) in s.meshes.iter().enumerate() {
        let hex = &pa.hexagons.hexagons[h].poincare;
        let (t, l, c, z) = (&m.triangles, &m.face_lengths, &m.corners, &m.poincare);
        assert!(failed(&mesh_checks(t, l, c, z, hex)).is_empty());
        // a hole: one interior face removed (two boundary loops, chi 0)
        let interior = (0..t.len()).find(|&f| t[f].iter().all(|&v| !m.report.problem.is_some() && !is_boundary(t, v))).expect("an interior face");
        let (mut t2, mut l2) = (t.clone(), l.clone());
        t2.remove(interior);
        l2.remove(interior);
        assert!(failed(&mesh_checks(&t2, &l2, c, z, hex)).contains(&"h_disk".to_string()));
        // a corner angle off: the side opposite corner 0 in one of its faces lengthened by 1e-5
        let mut l3 = l.clone();
        let (f, k) = t.iter().enumerate().find_map(|(f, tr)| tr.iter().position(|&v| v == c[0]).map(|k| (f, k))).unwrap();
        l3[f][k] *= 1.0 + 1e-5;
        let fl = failed(&mesh_checks(t, &l3, c, z, hex));
        assert!(fl.contains(&"h_right_corners".to_string()), "{fl:?}");
        // the area off: every length scaled by 1 + 1e-6
        let l4: Vec<[f64; 3]> = l.iter().map(|x| x.map(|y| y * (1.0 + 1e-6))).collect();
        assert!(failed(&mesh_checks(t, &l4, c, z, hex)).contains(&"h_area".to_string()));
        // the layout moved by a hyperbolic translation of 1e-5: it no longer lies on the
        // analytic hexagon's lines, while everything intrinsic still passes
        let e = 0.5e-5;
        let z5: Vec<[f64; 2]> = z
            .iter()
            .map(|w| {
                // (w + e)/(1 + e w)
                let (nr, ni) = (w[0] + e, w[1]);
                let (dr, di) = (1.0 + e * w[0], e * w[1]);
                let dd = dr * dr + di * di;
                [(nr * dr + ni * di) / dd, (ni * dr - nr * di) / dd]
            })
            .collect();
        assert_eq!(failed(&mesh_checks(t, l, c, &z5, hex)), vec!["h_layout".to_string()]);
        // a reflex corner: corner 0 pushed inside past the chord of its boundary neighbours
        let nb: Vec<u32> = boundary_neighbours(t, c[0]);
        let k = |v: u32| verify::pants::poincare_to_klein(z[v as usize]);
        let (ka, kb, kc) = (k(nb[0]), k(nb[1]), k(c[0]));
        let mid = [(ka[0] + kb[0]) / 2.0, (ka[1] + kb[1]) / 2.0];
        let mut z6 = z.clone();
        z6[c[0] as usize] = to_poincare([mid[0] + 0.5 * (mid[0] - kc[0]), mid[1] + 0.5 * (mid[1] - kc[1])]);
        assert!(failed(&mesh_checks(t, l, c, &z6, hex)).contains(&"h_klein_corners".to_string()));
        // a folded face: an interior vertex moved onto a far vertex's position
        let v = t[interior][0];
        let far = t[(interior + t.len() / 2) % t.len()][0];
        let mut z7 = z.clone();
        z7[v as usize] = z[far as usize];
        assert!(failed(&mesh_checks(t, l, c, &z7, hex)).contains(&"h_klein_faces".to_string()));
    }
    // congruence of the two meshes' sides
    let a = s.meshes[0].report.arcs;
    let mut b = s.meshes[1].report.arcs;
    assert!(verify::pants::congruence("c", &a, &b, 1e-6).pass);
    b[3] += 1e-5;
    assert!(!verify::pants::congruence("c", &a, &b, 1e-6).pass);
}

fn is_boundary(t: &[[u32; 3]], v: u32) -> bool {
    !boundary_neighbours(t, v).is_empty()
}

/// The boundary neighbours of `v` (ends of its sides that lie in one face).
fn boundary_neighbours(t: &[[u32; 3]], v: u32) -> Vec<u32> {
    let mut count: std::collections::HashMap<(u32, u32), usize> = std::collections::HashMap::new();
    for tr in t {
        for k in 0..3 {
            let (a, b) = (tr[k], tr[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let mut out: Vec<u32> = count.iter().filter(|(e, &n)| n == 1 && (e.0 == v || e.1 == v)).map(|(e, _)| if e.0 == v { e.1 } else { e.0 }).collect();
    out.sort_unstable();
    out
}

// ---------------------------------------------------------------------------------------------
// Alg. 6's hexagon-to-hexagon map (issue 12 Deliver 2)

/// eight.off's hexagon meshes onto the Klein hexagons of its midpoint subdivision decomposed
/// along the same words (the loops carried over as in tests/pants.rs): no flipped image
/// triangle (exact), the target's corners in the same labelling, matched sides agreeing.
#[test]
fn eight_hexagons_map_onto_its_subdivision_without_flips() {
    use conformal::registration::hexagon_map::{hexagon_map, HexagonMapError, HexagonMapParams};
    use conformal::registration::pants::vertex_loop_holonomies;
    let mesh = conformal::mesh::io::read(&mesh_path("eight.off")).expect("eight.off");
    let he0 = HalfEdgeMesh::new(&mesh).unwrap();
    let l0 = EdgeLengths::from_positions(&he0, mesh.positions()).unwrap();
    let u = uniformize(&he0, &l0, &UniformizeParams::default()).unwrap();
    let d = eight();
    let sub = conformal::mesh::generate::midpoint_subdivide(&mesh).expect("subdivide");
    let he = HalfEdgeMesh::new(&sub).unwrap();
    let ls = EdgeLengths::from_positions(&he, sub.positions()).unwrap();
    let us = uniformize(&he, &ls, &UniformizeParams::default()).unwrap();
    let n0 = mesh.n_vertices() as u32;
    let mid = |a: u32, b: u32| -> u32 {
        let na: Vec<u32> = he.outgoing(conformal::VertexId(a)).map(|h| he.head(h).0).filter(|&v| v >= n0).collect();
        let m: Vec<u32> = he.outgoing(conformal::VertexId(b)).map(|h| he.head(h).0).filter(|v| na.contains(v)).collect();
        assert_eq!(m.len(), 1);
        m[0]
    };
    let lay = u.layout.as_ref().unwrap();
    let loops: Vec<Vec<u32>> = lay
        .generators
        .genus_loops
        .iter()
        .map(|lp| {
            let vs: Vec<u32> = lp.iter().map(|&h| lay.mesh.tail(h).0).collect();
            (0..vs.len()).flat_map(|i| [vs[i], mid(vs[i], vs[(i + 1) % vs.len()])]).collect()
        })
        .collect();
    let gens = vertex_loop_holonomies(&us, &loops).unwrap();
    let words: Vec<Vec<i32>> = d.curves.iter().map(|c| c.word.clone()).collect();
    let ds = lenient(decompose(&us, Some(sub.positions()), &PantsParams { words, generators: Some(gens), policy: CheckPolicy::Lenient, ..Default::default() }));
    assert_eq!(ds.pants.len(), 2);
    let mut maps = 0;
    for (p, (pa, pb)) in d.pants.iter().zip(&ds.pants).enumerate() {
        let (sa, sb) = (pa.hexagons.seams.as_ref().unwrap(), pb.hexagons.seams.as_ref().unwrap());
        for h in 0..2 {
            let (src, tgt) = (&sa.meshes[h], &sb.meshes[h]);
            // the same hexagon (up to the discretisation): sides within 1 %
            for k in 0..6 {
                let (x, y) = (src.report.arcs[k], tgt.report.arcs[k]);
                assert!((x - y).abs() <= 0.01 * x.max(y), "pants {p} hexagon {h} side {k}: {x} vs {y}");
            }
            let target = tgt.corners.map(|c| tgt.klein[c as usize]);
            let m = hexagon_map(src, &target, &HexagonMapParams::default()).unwrap_or_else(|e| panic!("pants {p} hexagon {h}: {e}"));
            assert_eq!(m.image.len(), src.poincare.len());
            assert_eq!(verify::pants::non_positive_triangles(&src.triangles, &m.image), 0);
            let res = m.report.measurements.iter().find(|x| x.name == "mean_value_residual").unwrap().value;
            assert!(res < 1e-9, "mean-value residual {res}");
            eprintln!("pants {p} hexagon {h}: {} faces mapped, mean-value residual {res:.2e}", src.triangles.len());
            maps += 1;
            // planted defect: the target's corners in clockwise order fold the map
            let mut rev = target;
            rev.reverse();
            match hexagon_map(src, &rev, &HexagonMapParams::default()) {
                Err(HexagonMapError::CheckFailed(f)) => assert!(f.failed().iter().any(|c| c.name == "hexagon_map_flips")),
                other => panic!("a clockwise target passed: {:?}", other.map(|m| m.report.all_passed())),
            }
        }
    }
    assert_eq!(maps, 4);
}


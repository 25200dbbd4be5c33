//! `conformal verify`: runs the built binary on maps written by this project, by the library
//! (a folded cotangent map), by planted defects and on bad input, and compares what it reports
//! with the `verify` crate called directly.
use std::path::{Path, PathBuf};
use std::process::Command;

use conformal::maps::harmonic::{disk_harmonic_map, DiskMap, DiskMapOptions};
use conformal::maps::weights::WeightKind;
use conformal::maps::MapError;
use conformal::mesh::{io, validate::validated, Mesh};
use conformal::metric::EdgeLengths;
use serde_json::Value;
use verify::flips::{flip_report, sphere_flips, ExpectedOrientation};

const BIN: &str = env!("CARGO_BIN_EXE_conformal");

fn mesh_path(name: &str) -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/").to_string() + name
}

fn out_dir(tag: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("verify_cli_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

impl Run {
    fn json(&self) -> Value {
        serde_json::from_str(&self.stdout).unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}\n{}", self.stdout, self.stderr))
    }
}

fn run(args: &[&str]) -> Run {
    let out = Command::new(BIN).args(args).output().expect("run conformal");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).to_string(),
        stderr: String::from_utf8_lossy(&out.stderr).to_string(),
    }
}

fn verify_json(mesh: &str, map: &Path) -> Run {
    run(&["verify", mesh, map.to_str().unwrap(), "--json"])
}

fn check<'a>(r: &'a Value, name: &str) -> &'a Value {
    r["checks"].as_array().unwrap().iter().find(|c| c["name"] == name).unwrap_or_else(|| panic!("no check {name} in {r}"))
}

fn ids(v: &Value) -> Vec<usize> {
    v.as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect()
}

/// Write `(u, v, 0)` as an OBJ with `mesh`'s faces (how libigl users write a flattening).
fn write_planar(path: &Path, mesh: &Mesh, uv: &[[f64; 2]]) {
    let pos: Vec<[f64; 3]> = uv.iter().map(|p| [p[0], p[1], 0.0]).collect();
    io::write(path, &Mesh::new(pos, mesh.triangles().to_vec()).unwrap(), None).unwrap();
}

/// The cotangent harmonic disk map of bunny.obj without fallback: bunny's slivers (min angle
/// 0.45°) give negative cotangent weights, and the map folds.
fn cotangent_bunny() -> (Mesh, Vec<[f64; 2]>) {
    let mesh = io::read(Path::new(&mesh_path("bunny.obj"))).unwrap();
    let (mesh, he) = validated(mesh).unwrap();
    let lengths = EdgeLengths::from_positions(&he, mesh.positions()).unwrap();
    let opts = DiskMapOptions { weights: WeightKind::Cotangent, fallback: vec![], allow_flips: true, ..Default::default() };
    let uv = match disk_harmonic_map(&he, &lengths, &opts) {
        Ok((d, _)) => d.uv,
        Err(MapError::CheckFailed(f)) => f.result::<DiskMap>().map(|d| d.uv.clone()).expect("the failure carries the map"),
        Err(e) => panic!("cotangent map: {e}"),
    };
    (mesh, uv)
}

#[test]
fn flipped_cotangent_map_of_bunny_reports_exactly_the_flips_verify_counts() {
    let d = out_dir("cot");
    let (mesh, mut uv) = cotangent_bunny();
    let tris = mesh.triangles();
    let direct = flip_report(tris, &uv, ExpectedOrientation::SignedArea);
    assert!(direct.flipped > 0, "the cotangent map of bunny.obj should fold");
    let path = d.join("bunny_cot.obj");
    write_planar(&path, &mesh, &uv);
    let r = verify_json(&mesh_path("bunny.obj"), &path);
    assert_eq!(r.code, 3, "{}", r.stderr);
    let j = r.json();
    assert_eq!(j["kind"], "planar");
    assert_eq!(j["flipped_faces"].as_u64().unwrap() as usize, direct.flipped);
    assert_eq!(ids(&j["flipped"]), direct.flipped_faces);
    assert_eq!(j["zero_area_faces"].as_u64().unwrap() as usize, direct.zero_area);
    assert_eq!(j["all_checks_passed"], false);
    assert_eq!(check(&j, "flipped_faces")["pass"], false);
    assert_eq!(check(&j, "beltrami_max_abs_mu")["pass"], false, "a folded face has |mu| > 1");
    assert!(r.stderr.lines().any(|l| l.starts_with("check flipped_faces: value ")), "{}", r.stderr);
    // every failed check has its stderr line, and only those
    let failed = j["checks"].as_array().unwrap().iter().filter(|c| c["pass"] == false).count();
    assert_eq!(r.stderr.lines().filter(|l| l.starts_with("check ")).count(), failed);

    // Plant more flips: reflect three interior vertices through the centroid of their first
    // neighbour face side, which turns their fans over.
    let boundary = verify::lengths::boundary_vertices(tris, uv.len());
    let mut moved = 0;
    for v in (0..uv.len()).step_by(97) {
        if boundary[v] || moved == 3 {
            continue;
        }
        let t = tris.iter().find(|t| t.contains(&(v as u32))).unwrap();
        let k = t.iter().position(|&x| x == v as u32).unwrap();
        let (a, b) = (uv[t[(k + 1) % 3] as usize], uv[t[(k + 2) % 3] as usize]);
        // reflect v across the line ab
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let s = ((uv[v][0] - a[0]) * dx + (uv[v][1] - a[1]) * dy) / (dx * dx + dy * dy);
        let foot = [a[0] + s * dx, a[1] + s * dy];
        uv[v] = [2.0 * foot[0] - uv[v][0], 2.0 * foot[1] - uv[v][1]];
        moved += 1;
    }
    let planted = flip_report(tris, &uv, ExpectedOrientation::SignedArea);
    assert!(planted.flipped > direct.flipped, "{} vs {}", planted.flipped, direct.flipped);
    // the same map written as per-vertex vt on bunny's own positions
    let path_vt = d.join("bunny_cot_vt.obj");
    io::write(&path_vt, &mesh, Some(&uv)).unwrap();
    let r = verify_json(&mesh_path("bunny.obj"), &path_vt);
    assert_eq!(r.code, 3);
    let j = r.json();
    assert_eq!(j["kind"], "uv");
    assert_eq!(ids(&j["flipped"]), planted.flipped_faces);
    assert_eq!(ids(&j["zero_area"]), planted.zero_area_faces);
    // --lenient: same report, exit 0, named lenient
    let r = run(&["verify", &mesh_path("bunny.obj"), path_vt.to_str().unwrap(), "--json", "--lenient"]);
    assert_eq!(r.code, 0);
    let j = r.json();
    assert_eq!((j["lenient"].clone(), j["all_checks_passed"].clone()), (Value::Bool(true), Value::Bool(false)));
    // the human summary names the count
    let r = run(&["verify", &mesh_path("bunny.obj"), path_vt.to_str().unwrap()]);
    assert_eq!(r.code, 3);
    assert!(r.stdout.contains(&format!("flipped faces: {}", planted.flipped)), "{}", r.stdout);
}

/// Every real mesh that `conformal flatten --method disk|sphere|torus` accepts: its output
/// passes `conformal verify` with 0 flips (or, where flatten itself reports flipped faces and
/// exits 3, verify reports the same count).
#[test]
fn own_disk_sphere_torus_outputs_of_every_real_mesh_pass() {
    let d = out_dir("own");
    let manifest = std::fs::read_to_string(mesh_path("MANIFEST.tsv")).unwrap();
    let mut verified = Vec::new();
    let mut refused = Vec::new();
    for line in manifest.lines().skip(1) {
        let name = line.split('\t').next().unwrap();
        if name == "ogre.obj" || name == "stanford-bunny.obj" {
            // ogre: dirty (zero-area faces, 44 components), refused by every method; the
            // stanford bunny has 5 boundary loops: not a disk, not closed. Both are large;
            // skip reading them here (flatten's refusal is tested in flatten_cli).
            continue;
        }
        for method in ["disk", "sphere", "torus"] {
            let out = d.join(format!("{name}.{method}.obj"));
            let rep = d.join(format!("{name}.{method}.json"));
            let _ = std::fs::remove_file(&out);
            let f = run(&["flatten", &mesh_path(name), "--method", method, "-o", out.to_str().unwrap(), "--report", rep.to_str().unwrap()]);
            if f.code == 1 {
                assert!(!out.exists(), "{name} {method}: exit 1 but output written");
                refused.push(format!("{name}/{method}"));
                continue;
            }
            assert!(f.code == 0 || f.code == 3, "{name} {method}: flatten exit {} {}", f.code, f.stderr);
            let frep: Value = serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
            let v = verify_json(&mesh_path(name), &out);
            assert_ne!(v.code, 1, "{name} {method}: verify could not read flatten's output: {}", v.stderr);
            let j = v.json();
            if f.code == 0 {
                assert_eq!(v.code, 0, "{name} {method}: {}", v.stderr);
                assert_eq!(j["all_checks_passed"], true);
                assert_eq!(j["flipped_faces"], 0, "{name} {method}");
                assert_eq!(j["zero_area_faces"], 0, "{name} {method}");
                assert_eq!(j["boundary_self_intersections"], 0, "{name} {method}");
            } else {
                assert_eq!(j["flipped_faces"], frep["flipped_faces"], "{name} {method}: flatten and verify disagree");
            }
            let kind = j["kind"].as_str().unwrap().to_string();
            match method {
                "disk" => assert_eq!(kind, "uv"),
                "sphere" => assert_eq!(kind, "sphere"),
                _ => assert_eq!(kind, "uv_cut"),
            }
            verified.push(format!("{name}/{method}:{}", f.code));
        }
    }
    eprintln!("verified {verified:?}; refused {refused:?}");
    for must in ["face.off/disk", "bunny.obj/disk", "woody.obj/disk", "sphere.off/sphere", "spot.obj/sphere", "torus.off/torus", "knot.obj/torus", "kitten.nf20k.off/torus"] {
        assert!(verified.iter().any(|v| v.starts_with(must)), "{must} was not verified: {verified:?}");
    }
}

#[test]
fn boundary_crossing_is_found_and_counted_exactly() {
    let d = out_dir("cross");
    let face = mesh_path("face.off");
    let out = d.join("face_disk.obj");
    let f = run(&["flatten", &face, "--method", "disk", "-o", out.to_str().unwrap()]);
    assert_eq!(f.code, 0, "{}", f.stderr);
    let r = verify_json(&face, &out);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j = r.json();
    assert_eq!(j["boundary_self_intersections"], 0);
    assert!(j["boundary_edges"].as_u64().unwrap() > 50);
    // Move one boundary vertex across the disk, beyond the far side.
    let data = io::obj::parse_obj(&std::fs::read(&out).unwrap()).unwrap();
    let mesh = io::read(Path::new(&face)).unwrap();
    // A mirrored (clockwise) map is not flipped: the reference is the total signed area.
    let mirrored: Vec<[f64; 2]> = data.texcoords.iter().map(|p| [-p[0], p[1]]).collect();
    let mirror = d.join("face_mirror.obj");
    write_planar(&mirror, &mesh, &mirrored);
    let r = verify_json(&face, &mirror);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j = r.json();
    assert_eq!((j["orientation"].as_str(), j["flipped_faces"].as_u64()), (Some("clockwise"), Some(0)));
    assert_eq!(check(&j, "beltrami_max_abs_mu")["value"], check(&verify_json(&face, &out).json(), "beltrami_max_abs_mu")["value"]);
    let mut uv = data.texcoords.clone();
    let edges = verify::intersections::boundary_edges(mesh.triangles());
    let v = edges[0][0] as usize;
    uv[v] = [-1.3 * uv[v][0], -1.3 * uv[v][1]];
    let planted = d.join("face_crossed.obj");
    write_planar(&planted, &mesh, &uv);
    let r = verify_json(&face, &planted);
    assert_eq!(r.code, 3);
    let j = r.json();
    let brute = verify::intersections::segment_self_intersections_brute_force(&edges, &uv);
    assert!(!brute.is_empty());
    assert_eq!(j["boundary_self_intersections"].as_u64().unwrap() as usize, brute.len());
    let pairs: Vec<[[u32; 2]; 2]> = brute.iter().map(|p| [edges[p[0]], edges[p[1]]]).collect();
    let reported: Vec<[[u32; 2]; 2]> = serde_json::from_value(j["boundary_intersecting_pairs"].clone()).unwrap();
    assert_eq!(reported, pairs);
    // both edges at the moved vertex are involved, no other edge pair
    assert!(pairs.iter().all(|p| p.iter().any(|e| e.contains(&(v as u32)))), "{pairs:?}");
    assert_eq!(check(&j, "boundary_self_intersections")["pass"], false);
    assert!(r.stderr.contains("check boundary_self_intersections: value "));

    // Planted zero-area face: an interior vertex moved exactly onto a neighbour (two corners
    // at one point: exactly zero signed area).
    let mut uv = data.texcoords.clone();
    let interior = verify::lengths::boundary_vertices(mesh.triangles(), uv.len());
    let (f, t) = mesh.triangles().iter().enumerate().find(|(_, t)| !interior[t[0] as usize]).unwrap();
    uv[t[0] as usize] = uv[t[1] as usize];
    let direct = flip_report(mesh.triangles(), &uv, ExpectedOrientation::SignedArea);
    let planted = d.join("face_zero.obj");
    write_planar(&planted, &mesh, &uv);
    let r = verify_json(&face, &planted);
    assert_eq!(r.code, 3);
    let j = r.json();
    assert_eq!(ids(&j["zero_area"]), direct.zero_area_faces);
    assert_eq!(j["zero_area_faces"].as_u64().unwrap() as usize, direct.zero_area);
    assert_eq!(check(&j, "zero_area_faces")["pass"], false);
    assert!(r.stderr.contains("check zero_area_faces: value "), "{}", r.stderr);
    assert!(direct.zero_area_faces.contains(&f));
}

#[test]
fn sphere_maps_planted_inward_faces_and_off_sphere_points() {
    let d = out_dir("sphere");
    let src = mesh_path("sphere.off");
    let out = d.join("sphere_map.obj");
    assert_eq!(run(&["flatten", &src, "--method", "sphere", "-o", out.to_str().unwrap()]).code, 0);
    let r = verify_json(&src, &out);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.json()["orientation"], "outward");
    let map = io::read(&out).unwrap();
    let mut p = map.positions().to_vec();
    // the antipode of one vertex turns its fan inward
    p[7] = [-p[7][0], -p[7][1], -p[7][2]];
    let direct = sphere_flips(map.triangles(), &p, ExpectedOrientation::SignedArea);
    assert!(direct.flipped > 0);
    let planted = d.join("sphere_inward.obj");
    io::write(&planted, &Mesh::new(p.clone(), map.triangles().to_vec()).unwrap(), None).unwrap();
    let r = verify_json(&src, &planted);
    assert_eq!(r.code, 3);
    let j = r.json();
    assert_eq!(ids(&j["flipped"]), direct.flipped_faces);
    assert_eq!(check(&j, "sphere_inward_faces")["pass"], false);
    assert!(r.stderr.contains("check sphere_inward_faces"));
    // a face through the centre: its third corner moved to the antipode of its first
    let mut z = map.positions().to_vec();
    let t = map.triangles()[11];
    z[t[2] as usize] = [-z[t[0] as usize][0], -z[t[0] as usize][1], -z[t[0] as usize][2]];
    let direct = sphere_flips(map.triangles(), &z, ExpectedOrientation::SignedArea);
    assert!(direct.zero_area_faces.contains(&11));
    let zp = d.join("sphere_zero.obj");
    io::write(&zp, &Mesh::new(z, map.triangles().to_vec()).unwrap(), None).unwrap();
    let r = verify_json(&src, &zp);
    assert_eq!(r.code, 3);
    let j = r.json();
    assert_eq!(ids(&j["zero_area"]), direct.zero_area_faces);
    assert_eq!(check(&j, "zero_area_faces")["pass"], false);
    // a point 1e-6 off the sphere: a sphere map, but on_unit_sphere fails
    let mut q = map.positions().to_vec();
    q[3] = [q[3][0] * (1.0 + 1e-6), q[3][1] * (1.0 + 1e-6), q[3][2] * (1.0 + 1e-6)];
    let off = d.join("sphere_off.obj");
    io::write(&off, &Mesh::new(q, map.triangles().to_vec()).unwrap(), None).unwrap();
    let r = verify_json(&src, &off);
    assert_eq!(r.code, 3, "{}", r.stderr);
    let j = r.json();
    assert_eq!(check(&j, "on_unit_sphere")["pass"], false);
    assert_eq!(check(&j, "sphere_inward_faces")["pass"], true);
    assert!(r.stderr.contains("check on_unit_sphere"));
}

#[test]
fn seamed_texture_atlas_is_verified_on_the_vt_connectivity() {
    // spot.obj carries its own texture atlas (3225 vt for 2930 vertices: seams).
    let spot = mesh_path("spot.obj");
    let r = run(&["verify", &spot, &spot, "--json"]);
    assert_ne!(r.code, 1, "{}", r.stderr);
    let j = r.json();
    assert_eq!(j["kind"], "uv_seamed");
    let data = io::obj::parse_obj(&std::fs::read(&spot).unwrap()).unwrap();
    let tc = data.triangle_texcoords.unwrap();
    let direct = flip_report(&tc, &data.texcoords, ExpectedOrientation::SignedArea);
    assert_eq!(ids(&j["flipped"]), direct.flipped_faces);
    assert_eq!(j["map_vertices"], data.texcoords.len());
    let bsi = verify::intersections::boundary_self_intersections(&tc, &data.texcoords);
    assert_eq!(j["boundary_self_intersections"].as_u64().unwrap() as usize, bsi.pairs.len());
    assert_eq!(j["boundary_edges"].as_u64().unwrap() as usize, bsi.segments.len());
    assert_eq!(r.code == 0, j["checks"].as_array().unwrap().iter().all(|c| c["pass"] == true));
}

#[test]
fn metric_lengths_triangle_inequality_and_gauss_bonnet() {
    let d = out_dir("metric");
    let torus = mesh_path("torus.off");
    let mesh = io::read(Path::new(&torus)).unwrap();
    // the induced metric, in the format uniformize writes
    let edges = verify::lengths::undirected_edges(mesh.triangles());
    let p = mesh.positions();
    let mut s = String::from("# final metric: one edge per line (input vertex numbering)\nedge\tv0\tv1\tlength\n");
    for (e, (a, b, _)) in edges.iter().enumerate() {
        s += &format!("{e}\t{a}\t{b}\t{:e}\n", verify::lengths::distance(p[*a as usize], p[*b as usize]));
    }
    let good = d.join("good.tsv");
    std::fs::write(&good, &s).unwrap();
    let r = run(&["verify", &torus, "--metric", good.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j = r.json();
    assert_eq!((j["geometry"].as_str(), j["euler_characteristic"].as_i64()), (Some("euclidean"), Some(0)));
    let gb = check(&j, "gauss_bonnet_residual");
    assert!(gb["value"].as_f64().unwrap() <= gb["tolerance"].as_f64().unwrap());
    assert!(gb["tolerance"].as_f64().unwrap() < 1e-8);
    // one length far too long: that face and its neighbour violate the triangle inequality
    let lines: Vec<String> = s.lines().map(String::from).collect();
    let mut bad = lines.clone();
    let f: Vec<&str> = lines[5].split('\t').collect();
    bad[5] = format!("{}\t{}\t{}\t100", f[0], f[1], f[2]);
    let badp = d.join("bad.tsv");
    std::fs::write(&badp, bad.join("\n")).unwrap();
    let r = run(&["verify", &torus, "--metric", badp.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 3);
    let j = r.json();
    assert_eq!(check(&j, "triangle_inequality")["value"], 2.0);
    assert_eq!(check(&j, "gauss_bonnet_residual")["pass"], false);
    assert!(r.stderr.contains("check triangle_inequality: value 2e0"), "{}", r.stderr);
    // a length file of another mesh, a per-vertex u file, a missing edge
    let mut other = lines.clone();
    other[4] = "0\t0\t999\t1.0".into();
    std::fs::write(&badp, other.join("\n")).unwrap();
    let r = run(&["verify", &torus, "--metric", badp.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.starts_with("error:") && r.stderr.contains("line 5: 0-999 is not an edge of MESH"), "{}", r.stderr);
    std::fs::write(&badp, "# conformal factor u per vertex (input vertex order)\nu\n0.1\n").unwrap();
    let r = run(&["verify", &torus, "--metric", badp.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("per-vertex conformal factor"), "{}", r.stderr);
    std::fs::write(&badp, lines[..lines.len() - 1].join("\n")).unwrap();
    let r = run(&["verify", &torus, "--metric", badp.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("face"), "{}", r.stderr);
}

#[test]
fn bad_input_exits_1_with_one_error_line() {
    let d = out_dir("bad");
    let face = mesh_path("face.off");
    let mesh = io::read(Path::new(&face)).unwrap();
    let one_error = |r: &Run| {
        assert_eq!(r.code, 1, "stdout {} stderr {}", r.stdout, r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
        assert!(r.stderr.starts_with("error: "), "{}", r.stderr);
    };
    // unreadable / missing / garbage
    let r = run(&["verify", &face, d.join("missing.obj").to_str().unwrap()]);
    one_error(&r);
    let garbage = d.join("garbage.obj");
    std::fs::write(&garbage, "v 1 2\nf 1 2 3\n").unwrap();
    one_error(&run(&["verify", &face, garbage.to_str().unwrap()]));
    one_error(&run(&["verify", d.join("nope.off").to_str().unwrap(), garbage.to_str().unwrap()]));
    one_error(&run(&["verify", &face]));
    // different connectivity: face 17 with its corners rotated is a different face
    let mut tris = mesh.triangles().to_vec();
    tris[17] = [tris[17][1], tris[17][0], tris[17][2]];
    let uv: Vec<[f64; 3]> = mesh.positions().iter().map(|p| [p[0], p[1], 0.0]).collect();
    let other = d.join("other.obj");
    io::write(&other, &Mesh::new(uv.clone(), tris).unwrap(), None).unwrap();
    let r = run(&["verify", &face, other.to_str().unwrap()]);
    one_error(&r);
    assert!(r.stderr.contains("face 17 is"), "{}", r.stderr);
    // fewer faces
    let fewer = d.join("fewer.obj");
    io::write(&fewer, &Mesh::new(uv.clone(), mesh.triangles()[..10].to_vec()).unwrap(), None).unwrap();
    let r = run(&["verify", &face, fewer.to_str().unwrap()]);
    one_error(&r);
    assert!(r.stderr.contains("MAP has 10 faces but MESH has 2000: face 10"), "{}", r.stderr);
    // NaN coordinate in the map
    let mut nan = uv.clone();
    nan[5][1] = f64::NAN;
    let nanp = d.join("nan.obj");
    io::write(&nanp, &Mesh::new(nan, mesh.triangles().to_vec()).unwrap(), None).unwrap();
    let r = run(&["verify", &face, nanp.to_str().unwrap()]);
    one_error(&r);
    assert!(r.stderr.contains("vertex 5 has a non-finite coordinate"), "{}", r.stderr);
    // NaN in the source
    let r = run(&["verify", nanp.to_str().unwrap(), other.to_str().unwrap()]);
    one_error(&r);
    // an extra (unreferenced) vertex: mismatched vertex counts
    let mut extra = uv.clone();
    extra.push([0.0, 0.0, 0.0]);
    let extrap = d.join("extra.obj");
    io::write(&extrap, &Mesh::new(extra, mesh.triangles().to_vec()).unwrap(), None).unwrap();
    let r = run(&["verify", &face, extrap.to_str().unwrap()]);
    one_error(&r);
    assert!(r.stderr.contains("MAP has 1181 vertices but MESH has 1180"), "{}", r.stderr);
    // neither planar nor spherical: the source itself as the map
    let r = run(&["verify", &face, &face]);
    one_error(&r);
    assert!(r.stderr.contains("neither in the plane"), "{}", r.stderr);
    // an empty mesh
    let empty = d.join("empty.obj");
    std::fs::write(&empty, "v 0 0 0\n").unwrap();
    let r = run(&["verify", empty.to_str().unwrap(), other.to_str().unwrap()]);
    one_error(&r);
    assert!(r.stderr.contains("no faces"), "{}", r.stderr);
    // both MAP and --metric
    one_error(&run(&["verify", &face, other.to_str().unwrap(), "--metric", garbage.to_str().unwrap()]));
}

/// `conformal uniformize`'s outputs: its `OUT.lengths.tsv` passes `--metric` (Euclidean for
/// the torus, hyperbolic for genus 2, chosen by `auto`) and its fundamental domain (MESH cut
/// open, `vt` = layout) passes as a `uv_cut` map; a PLY with `u, v` from `flatten` passes too.
#[test]
fn uniformize_metric_and_domain_and_ply_uv_pass() {
    let d = out_dir("uni");
    for (name, geometry, lambda_area) in [("torus.off", "euclidean", 0.0), ("eight.off", "hyperbolic", -4.0 * std::f64::consts::PI)] {
        let src = mesh_path(name);
        let out = d.join(format!("{name}.obj"));
        let u = run(&["uniformize", &src, "-o", out.to_str().unwrap()]);
        assert_eq!(u.code, 0, "{name}: {}", u.stderr);
        let lengths = d.join(format!("{name}.lengths.tsv"));
        let r = run(&["verify", &src, "--metric", lengths.to_str().unwrap(), "--json"]);
        assert_eq!(r.code, 0, "{name}: {}", r.stderr);
        let j = r.json();
        assert_eq!(j["geometry"], geometry);
        let la = j["measurements"].as_array().unwrap().iter().find(|m| m["name"] == "lambda_area").unwrap()["value"].as_f64().unwrap();
        // λ·Area = 2πχ − ΣK, and ΣK ≈ 0 for a uniformization: −4π(g − 1)
        assert!((la - lambda_area).abs() < 1e-6, "{name}: lambda*area {la}");
        let r = verify_json(&src, &out);
        assert_eq!(r.code, 0, "{name}: {}", r.stderr);
        assert_eq!(r.json()["kind"], "uv_cut");
    }
    let face = mesh_path("face.off");
    let ply = d.join("face.ply");
    assert_eq!(run(&["flatten", &face, "--method", "disk", "-o", ply.to_str().unwrap()]).code, 0);
    let r = verify_json(&face, &ply);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!((r.json()["kind"].as_str(), r.json()["map_source"].as_str()), (Some("uv"), Some("ply_uv")));
}

/// Random small valid and degenerate inputs (repeated corners, zero-area and needle faces,
/// coordinates at ±1e308 and 5e-324, NaN, out-of-range indices, seamed vt, metrics with
/// violating or non-finite lengths): `conformal verify` exits 0, 1 or 3, never panics, and
/// when it writes a report every check and measurement value is a finite number.
#[test]
fn random_degenerate_inputs_never_panic() {
    let d = out_dir("rand");
    let mut s = 0x853c49e6748fea9bu64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let pick = |r: u64| -> f64 {
        match r % 16 {
            0 => 0.0,
            1 => 1e308,
            2 => -1e308,
            3 => 5e-324,
            4 => 1.0,
            5 if r % 64 == 5 => f64::NAN,
            _ => ((r >> 16) % 2000) as f64 / 1000.0 - 1.0,
        }
    };
    let fmt = |x: f64| if x.is_nan() { "nan".to_string() } else { format!("{x:?}") };
    let mut codes = [0usize; 4];
    for case in 0..60 {
        let n = 3 + (rnd() % 6) as usize;
        let f = 1 + (rnd() % 7) as usize;
        let tris: Vec<[u64; 3]> = (0..f).map(|_| [rnd() % (n as u64 + (case % 7 == 0) as u64), rnd() % n as u64, rnd() % n as u64]).collect();
        let src: Vec<[f64; 3]> = (0..n).map(|_| [pick(rnd()), pick(rnd()), pick(rnd())]).collect();
        let mut off = format!("OFF\n{n} {f} 0\n");
        for p in &src {
            off += &format!("{} {} {}\n", fmt(p[0]), fmt(p[1]), fmt(p[2]));
        }
        for t in &tris {
            off += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        }
        let mesh = d.join(format!("m{case}.off"));
        std::fs::write(&mesh, off).unwrap();
        let map = d.join(format!("m{case}.obj"));
        let mut obj = String::new();
        let mode = rnd() % 3;
        for _ in 0..n {
            let p = [pick(rnd()), pick(rnd()), pick(rnd())];
            match mode {
                0 => obj += &format!("v {} {} 0\n", fmt(p[0]), fmt(p[1])),
                1 => {
                    let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                    obj += &format!("v {} {} {}\n", fmt(p[0] / r), fmt(p[1] / r), fmt(p[2] / r))
                }
                _ => obj += &format!("v {} {} {}\nvt {} {}\n", fmt(p[0]), fmt(p[1]), fmt(p[2]), fmt(pick(rnd())), fmt(pick(rnd()))),
            }
        }
        for t in &tris {
            if mode == 2 {
                // vt indices: usually the vertex's own, sometimes another (a seam)
                let vt = |v: u64, r: u64| if r % 5 == 0 { r % n as u64 + 1 } else { v + 1 };
                obj += &format!("f {}/{} {}/{} {}/{}\n", t[0] + 1, vt(t[0], rnd()), t[1] + 1, vt(t[1], rnd()), t[2] + 1, vt(t[2], rnd()));
            } else {
                obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
            }
        }
        std::fs::write(&map, obj).unwrap();
        let metric = d.join(format!("m{case}.tsv"));
        let mut tsv = String::from("edge\tv0\tv1\tlength\n");
        let mut e = 0;
        for t in &tris {
            for k in 0..3 {
                tsv += &format!("{e}\t{}\t{}\t{}\n", t[k], t[(k + 1) % 3], fmt(pick(rnd()).abs()));
                e += 1;
            }
        }
        std::fs::write(&metric, tsv).unwrap();
        for args in [
            vec!["verify", mesh.to_str().unwrap(), map.to_str().unwrap(), "--json"],
            vec!["verify", mesh.to_str().unwrap(), "--metric", metric.to_str().unwrap(), "--json"],
        ] {
            let r = run(&args);
            assert!([0, 1, 3].contains(&r.code), "case {case} {args:?}: exit {} {}", r.code, r.stderr);
            assert!(!r.stderr.contains("panicked"), "case {case}: {}", r.stderr);
            codes[r.code as usize] += 1;
            if r.code == 1 {
                assert_eq!(r.stderr.lines().count(), 1, "case {case}: {}", r.stderr);
                assert!(r.stderr.starts_with("error: "));
                continue;
            }
            let j = r.json();
            for list in ["checks", "measurements"] {
                for c in j[list].as_array().unwrap() {
                    assert!(c["value"].as_f64().is_some_and(f64::is_finite), "case {case}: {list} {c}");
                }
            }
            assert_eq!(j["all_checks_passed"] == true, r.code == 0, "case {case}");
        }
    }
    eprintln!("exit codes 0/1/3: {} / {} / {}", codes[0], codes[1], codes[3]);
    assert!(codes[3] > 0 && codes[1] > 0);
}

/// `uniformize`'s genus-0 output: the positions are the sphere (`--positions`: passes), the
/// `vt` the stereographic plane, where exactly the face around ∞ (the report's
/// `removed_face`) is flipped.
#[test]
fn uniformize_sphere_positions_and_plane_vt() {
    let d = out_dir("unisph");
    let src = mesh_path("sphere.off");
    let out = d.join("sph.obj");
    let rep = d.join("sph.json");
    let u = run(&["uniformize", &src, "-o", out.to_str().unwrap(), "--report", rep.to_str().unwrap()]);
    assert_eq!(u.code, 0, "{}", u.stderr);
    let removed = serde_json::from_str::<Value>(&std::fs::read_to_string(&rep).unwrap()).unwrap()["removed_face"].as_u64().unwrap() as usize;
    let r = run(&["verify", &src, out.to_str().unwrap(), "--json", "--positions"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.json()["kind"], "sphere");
    let r = verify_json(&src, &out);
    assert_eq!(r.code, 3);
    let j = r.json();
    assert_eq!(j["kind"], "uv");
    assert_eq!(ids(&j["flipped"]), vec![removed]);
}

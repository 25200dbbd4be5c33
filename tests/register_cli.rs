//! `conformal register`: the contract for scripts (MAP.tsv, report fields), exit codes, bad
//! inputs, pictures.
use conformal::registration::synthetic::{landmarked_pair, PairParams};
use conformal::registration::SurfaceMap;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_conformal")).arg("register").args(args).output().expect("run conformal")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("conformal_register_cli_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn pair(d: &Path, displacement: f64) {
    let base = conformal::mesh::io::read(Path::new("../shared/meshes/face.off")).unwrap();
    landmarked_pair(&base, &PairParams { displacement, ..Default::default() }).unwrap().write(d).unwrap();
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn euclidean(d: &Path, extra: &[&str]) -> Output {
    let mut a = vec![
        s(&d.join("source.off")).to_string(),
        s(&d.join("target.off")).to_string(),
        "--landmarks-src".into(),
        s(&d.join("landmarks_src.txt")).into(),
        "--landmarks-tgt".into(),
        s(&d.join("landmarks_tgt.txt")).into(),
        "-o".into(),
        s(&d.join("map.tsv")).into(),
        "--report".into(),
        s(&d.join("report.json")).into(),
        "--method".into(),
        "euclidean".into(),
    ];
    a.extend(extra.iter().map(|x| x.to_string()));
    run(&a.iter().map(|x| x.as_str()).collect::<Vec<_>>())
}

fn report(d: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap()
}

#[test]
fn the_contract_fields_and_the_map_file() {
    let d = dir("contract");
    pair(&d, 0.0);
    let png = d.join("p.png");
    let hist = d.join("h.png");
    let out = euclidean(&d, &["--png", s(&png), "--hist", s(&hist)]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let r = report(&d);
    for key in ["flipped_faces", "flipped_area_ratio", "landmark_mismatch", "bijective", "energy", "sweeps", "method", "timings", "all_checks_passed"] {
        assert!(r.get(key).is_some(), "report lacks {key}");
    }
    assert_eq!(r["method"], "euclidean");
    assert_eq!(r["flipped_faces"], 0);
    assert_eq!(r["bijective"], true);
    assert_eq!(r["sweeps"], 0);
    assert_eq!(r["all_checks_passed"], true);
    assert!(r["landmark_mismatch"].as_f64().unwrap() <= 1e-12);
    assert!(r["energy"].as_array().unwrap().len() == 2);
    assert!(r["timings"]["total"].as_f64().unwrap() > 0.0);
    assert!(r["histograms"]["area_log_ratio"]["counts"].as_array().unwrap().len() == 20);
    // MAP.tsv: header, one line per source vertex, faces in range, weights summing to 1
    let src = conformal::mesh::io::read(&d.join("source.off")).unwrap();
    let tgt = conformal::mesh::io::read(&d.join("target.off")).unwrap();
    let text = std::fs::read_to_string(d.join("map.tsv")).unwrap();
    assert!(text.starts_with("source_vertex\ttarget_face\tb0\tb1\tb2\n"));
    let m = SurfaceMap::from_tsv(&text, src.n_vertices(), tgt.n_faces()).unwrap();
    assert!(m.barycentric.iter().all(|b| (b[0] + b[1] + b[2] - 1.0).abs() < 1e-12 && b.iter().all(|x| *x >= 0.0)));
    // pictures: PNG signature, two panels side by side
    for p in [&png, &hist] {
        let bytes = std::fs::read(p).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn folds_are_reported_and_a_failed_check_exits_3_with_every_output_written() {
    let d = dir("folds");
    pair(&d, 0.6);
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(0), "folds of the baseline are measurements: {}", String::from_utf8_lossy(&out.stderr));
    let r = report(&d);
    assert!(r["flipped_faces"].as_u64().unwrap() > 0);
    assert_eq!(r["bijective"], false);
    assert!(r["flipped_area_ratio"].as_f64().unwrap() > 0.0);

    // planted defect: the target curves' order reversed and unnamed (a permuted pairing)
    let t = std::fs::read_to_string(d.join("landmarks_tgt.txt")).unwrap();
    let mut lines: Vec<String> = t.lines().map(|l| l.split_once(' ').unwrap().1.to_string()).collect();
    lines.swap(0, 1);
    std::fs::write(d.join("landmarks_tgt.txt"), lines.join("\n") + "\n").unwrap();
    let sl: Vec<String> = std::fs::read_to_string(d.join("landmarks_src.txt")).unwrap().lines().map(|l| l.split_once(' ').unwrap().1.to_string()).collect();
    std::fs::write(d.join("landmarks_src.txt"), sl.join("\n") + "\n").unwrap();
    let _ = std::fs::remove_file(d.join("map.tsv"));
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("check folds_away_from_landmarks"), "{err}");
    let r = report(&d);
    assert_eq!(r["all_checks_passed"], false);
    assert!(d.join("map.tsv").exists(), "outputs are written even when a check fails");
    // --lenient: exit 0, the report says so
    let out = euclidean(&d, &["--lenient"]);
    assert_eq!(out.status.code(), Some(0));
    let r = report(&d);
    assert_eq!(r["lenient"], true);
    assert_eq!(r["all_checks_passed"], false);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_inputs_exit_1_naming_the_line_and_write_nothing() {
    let d = dir("bad");
    pair(&d, 0.0);
    // a landmark file with a non-edge on line 2
    let t = std::fs::read_to_string(d.join("landmarks_tgt.txt")).unwrap();
    let mut lines: Vec<&str> = t.lines().collect();
    lines[1] = "name=c1 slit 0 500 900";
    std::fs::write(d.join("landmarks_tgt.txt"), lines.join("\n") + "\n").unwrap();
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("landmarks_tgt.txt") && err.contains("line 2"), "{err}");
    assert!(!d.join("map.tsv").exists() && !d.join("report.json").exists(), "nothing written on an error");
    // unpaired landmarks
    std::fs::write(d.join("landmarks_tgt.txt"), lines[0].to_string() + "\n").unwrap();
    let out = euclidean(&d, &[]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no partner"), "{}", String::from_utf8_lossy(&out.stderr));
    // different topology
    let out = run(&[s(&d.join("source.off")), "../shared/meshes/eight.off", "-o", s(&d.join("map.tsv")), "--method", "euclidean"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("differ in topology"));
    assert!(!d.join("map.tsv").exists());
    // a missing file
    let out = run(&["nope.off", s(&d.join("target.off")), "-o", s(&d.join("map.tsv"))]);
    assert_eq!(out.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_bad_command_line_exits_2() {
    assert_eq!(run(&[]).status.code(), Some(2));
    assert_eq!(run(&["a.off", "b.off"]).status.code(), Some(2), "-o is required");
    assert_eq!(run(&["a.off", "b.off", "-o", "m.tsv", "--method", "affine"]).status.code(), Some(2));
    assert_eq!(run(&["a.off", "b.off", "-o", "m.tsv", "--landmarks-src", "a.txt"]).status.code(), Some(2), "landmarks come in pairs");
}

/// `--method hyperbolic` on the landmarked pair with displaced landmarks (surfaces with
/// boundary and landmarks, `registration::landmarked`): exit 0, the contract fields, 0 flips,
/// bijective, landmarks exact, the Euclidean baseline's flips beside it in the report, a valid
/// MAP.tsv, no spinner output on the captured stderr; `--png` one row with nothing red; `--compare` both methods, one row each: the
/// hyperbolic row without red, the Euclidean row with its folds red, as many faces as it
/// counts.
#[test]
fn hyperbolic_on_the_landmarked_pair() {
    let d = dir("hyperbolic");
    pair(&d, 0.5);
    let (png, cmp) = (d.join("p.png"), d.join("c.png"));
    let (a, b, la, lb, map, rep) = (d.join("source.off"), d.join("target.off"), d.join("landmarks_src.txt"), d.join("landmarks_tgt.txt"), d.join("map.tsv"), d.join("report.json"));
    let out = run(&[s(&a), s(&b), "--landmarks-src", s(&la), "--landmarks-tgt", s(&lb), "-o", s(&map), "--report", s(&rep), "--method", "hyperbolic", "--png", s(&png), "--compare", s(&cmp), "--hist", s(&d.join("h.png"))]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    // the progress spinner draws only on a terminal: a script capturing stderr sees no
    // carriage returns or escape sequences (planted by hand: the stage records written to
    // stderr directly fail here)
    assert!(!out.stderr.iter().any(|&c| c == b'\r' || c == 0x1b), "spinner output on a non-terminal stderr: {:?}", String::from_utf8_lossy(&out.stderr));
    let r = report(&d);
    assert_eq!(r["method"], "hyperbolic");
    assert_eq!(r["flipped_faces"], 0);
    assert_eq!(r["bijective"], true);
    assert_eq!(r["all_checks_passed"], true);
    assert!(r["landmark_mismatch"].as_f64().unwrap() <= 1e-9);
    assert!(r["sweeps"].as_u64().unwrap() >= 1);
    assert!(r.to_string().contains("euclidean_flipped_faces"), "the baseline's flips are reported beside");
    let src = conformal::mesh::io::read(&d.join("source.off")).unwrap();
    let tgt = conformal::mesh::io::read(&d.join("target.off")).unwrap();
    let m = SurfaceMap::from_tsv(&std::fs::read_to_string(d.join("map.tsv")).unwrap(), src.n_vertices(), tgt.n_faces()).unwrap();
    assert!(m.barycentric.iter().all(|b| (b[0] + b[1] + b[2] - 1.0).abs() < 1e-12 && b.iter().all(|x| *x >= 0.0)));
    // --png: one row; the faces drawn red are reported (the piecewise-linear image's
    // orientation in 3D, not the certificate: see src/cli/register_picture.rs)
    let one = decode_png(&png);
    assert_eq!((one.width, one.height), (1000, 500));
    assert_eq!(r["picture"]["checker"], "disk");
    let c = &r["compare"];
    let marked = |m: &str| c[m]["marked_faces"].as_u64().unwrap();
    assert_eq!(r["picture"]["png"]["marked_faces"].as_u64(), Some(marked("hyperbolic")));
    assert!(c["hyperbolic"]["marked_outside_certificate"].as_u64().unwrap() <= marked("hyperbolic"));
    assert_eq!(red(&one, 0, 1000, 0, 500) > 0, marked("hyperbolic") > 0, "red drawn iff faces are marked");
    // --compare: hyperbolic row on top, Euclidean below; the Euclidean folds, and exactly its
    // counted flips are red (the same chart as its count)
    assert_eq!(c["hyperbolic"]["flipped_faces"], 0);
    let eu = c["euclidean"]["flipped_faces"].as_u64().unwrap();
    assert!(eu > 0, "the baseline folds with displaced landmarks: {c}");
    assert_eq!(marked("euclidean"), eu, "every counted fold drawn red, nothing else");
    assert_eq!(c["euclidean"]["marked_outside_certificate"], 0);
    // both methods' distortion histograms in the report (and in --hist)
    for m in ["hyperbolic", "euclidean"] {
        assert_eq!(c[m]["histograms"]["area_log_ratio"]["counts"].as_array().map(|a| a.len()), Some(20), "{m}");
    }
    assert_eq!(c["hyperbolic"]["histograms"], r["histograms"], "the --method run's histograms");
    assert_eq!(&std::fs::read(d.join("h.png")).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let both = decode_png(&cmp);
    assert_eq!((both.width, both.height), (1000, 1000));
    assert!(red(&both, 500, 1000, 500, 1000) > 0, "no red in the Euclidean row's target panel");
    eprintln!("compare: {c}");
    let _ = std::fs::remove_dir_all(&d);
}

// ---- the picture (`render::registration`): properties, not pixel hashes ----

use conformal::render::png::Canvas;
use conformal::render::registration::{checker_colors, comparison_picture, image_flips, registration_picture, PictureRow, CHECKER, FLIPPED};

fn is(c: [u8; 3], want: [u8; 3]) -> bool {
    (0..3).all(|k| (c[k] as i32 - want[k] as i32).abs() <= 3)
}

/// Pixels of exactly the flipped colour in the rectangle `[x0, x1) × [y0, y1)`.
fn red(cv: &Canvas, x0: usize, x1: usize, y0: usize, y1: usize) -> usize {
    (y0..y1).flat_map(|y| (x0..x1).map(move |x| (x, y))).filter(|&(x, y)| cv.get(x, y) == Some(FLIPPED)).count()
}

/// The runs of checker colours along pixel row `y` of `[x0, x1)` (0 light, 1 dark; other
/// colours — background, edges of a face — are skipped).
fn checker_runs(cv: &Canvas, y: usize, x0: usize, x1: usize) -> Vec<(usize, usize)> {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for x in x0..x1 {
        let c = cv.get(x, y).unwrap();
        let Some(k) = (0..2).find(|&k| is(c, CHECKER[k])) else { continue };
        match runs.last_mut() {
            Some((kk, n)) if *kk == k => *n += 1,
            _ => runs.push((k, 1)),
        }
    }
    runs
}

/// The identity map of a planar disk (each vertex onto itself, in a face that holds it).
fn identity(m: &conformal::Mesh) -> (Vec<u32>, Vec<[f64; 3]>) {
    let mut face = vec![u32::MAX; m.n_vertices()];
    for (f, t) in m.triangles().iter().enumerate() {
        for &v in t {
            if face[v as usize] == u32::MAX {
                face[v as usize] = f as u32;
            }
        }
    }
    (face, m.positions().to_vec())
}

/// Planted defect: reflecting one interior vertex's image through a neighbour flips the two
/// faces on their edge (the reflected point is on the other side of every line through the
/// neighbour); `image_flips` finds exactly the faces whose image is clockwise, and the picture
/// draws red exactly when there is a flip — nothing red for the identity map.
#[test]
fn the_picture_draws_planted_flips_red_and_nothing_red_without_one() {
    let m = conformal::mesh::generate::disk(8).unwrap();
    let (face, image) = identity(&m);
    let tris = m.triangles();
    let none = image_flips(tris, &face, &image, m.positions(), tris);
    assert_eq!(none.len(), m.n_faces());
    assert!(none.iter().all(|f| !f), "the identity map has no flip");
    let colors = checker_colors(tris, &image.iter().map(|p| [p[0], p[1]]).collect::<Vec<_>>(), 12);
    let size = 200;
    let cv = registration_picture(tris, m.positions(), &image, &colors, &none, size);
    assert_eq!((cv.width, cv.height), (2 * size, size));
    assert_eq!(red(&cv, 0, 2 * size, 0, size), 0, "red drawn without a flip");

    // plant: vertex 0 (the centre) reflected through its neighbour w
    let v = 0usize;
    let t0 = tris.iter().find(|t| t.contains(&(v as u32))).unwrap();
    let w = t0.iter().copied().find(|&x| x as usize != v).unwrap() as usize;
    let mut bad = image.clone();
    let (pv, pw) = (image[v], image[w]);
    bad[v] = [2.0 * pw[0] - pv[0], 2.0 * pw[1] - pv[1], 0.0];
    let mut bad_face = face.clone();
    bad_face[v] = face[w];
    let flips = image_flips(tris, &bad_face, &bad, m.positions(), tris);
    // independent count: the sign of the image triangle's area in the plane
    let expect: Vec<bool> = tris
        .iter()
        .map(|t| {
            let (a, b, c) = (bad[t[0] as usize], bad[t[1] as usize], bad[t[2] as usize]);
            (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]) <= 0.0
        })
        .collect();
    assert_eq!(flips, expect);
    let on_edge = tris.iter().enumerate().filter(|(_, t)| t.contains(&(v as u32)) && t.contains(&(w as u32))).map(|(f, _)| f).collect::<Vec<_>>();
    assert_eq!(on_edge.len(), 2);
    assert!(on_edge.iter().all(|&f| flips[f]), "the two faces on the reflected edge are flipped");
    assert!(flips.iter().enumerate().all(|(f, &x)| !x || tris[f].contains(&(v as u32))), "only faces at the moved vertex");
    let cv = registration_picture(tris, m.positions(), &bad, &colors, &flips, size);
    assert!(red(&cv, size, 2 * size, 0, size) > 20, "the flipped image faces are drawn red");
    assert!(red(&cv, 0, size, 0, size) > 20, "and marked on the source");
    // red is drawn over the other faces: a flipped face under the others still shows
    let n_red_faces = flips.iter().filter(|&&x| x).count();
    assert!(n_red_faces >= 2);
}

/// The checkerboard alternates: along the middle row of the source panel of a planar disk the
/// colours run light, dark, light, … with about `cells` runs of about equal length (12 cells
/// across the disk's diameter); the planted defect — one colour everywhere — is a single run.
#[test]
fn the_checkerboard_alternates_across_the_source() {
    let m = conformal::mesh::generate::disk(24).unwrap();
    let uv: Vec<[f64; 2]> = m.positions().iter().map(|p| [p[0], p[1]]).collect();
    let colors = checker_colors(m.triangles(), &uv, 12);
    let n_light = colors.iter().filter(|&&c| c == CHECKER[0]).count();
    assert!(colors.iter().all(|&c| c == CHECKER[0] || c == CHECKER[1]));
    assert!((n_light as f64 / colors.len() as f64 - 0.5).abs() < 0.1, "{n_light} of {} light", colors.len());
    let size = 300;
    let flat = vec![false; m.n_faces()];
    let cv = registration_picture(m.triangles(), m.positions(), m.positions(), &colors, &flat, size);
    let alternates = |runs: &[(usize, usize)]| runs.windows(2).all(|w| w[0].0 != w[1].0);
    let runs = checker_runs(&cv, size / 2 + 3, 0, size);
    assert!(alternates(&runs) && (9..=15).contains(&runs.len()), "{runs:?}");
    // the interior runs are one cell wide: (panel − 2 × 10 px margin) / 12, within a factor 2
    let cell = (size - 20) as f64 / 12.0;
    assert!(runs[1..runs.len() - 1].iter().all(|r| (r.1 as f64) > cell / 2.0 && (r.1 as f64) < 2.0 * cell), "{runs:?} (cell {cell})");
    // the right panel (the identity map) carries the same checkerboard
    let right = checker_runs(&cv, size / 2 + 3, size, 2 * size);
    assert_eq!(right.len(), runs.len());
    // planted defect: a constant colouring does not alternate
    let one = vec![CHECKER[0]; m.n_faces()];
    let cv = registration_picture(m.triangles(), m.positions(), m.positions(), &one, &flat, size);
    assert_eq!(checker_runs(&cv, size / 2 + 3, 0, size).len(), 1);
}

/// `comparison_picture`: one row per map, `2·size × rows·size`, the flips of each row red in
/// that row only.
#[test]
fn the_comparison_picture_has_one_row_per_method() {
    let m = conformal::mesh::generate::disk(6).unwrap();
    let (_, image) = identity(&m);
    let colors = checker_colors(m.triangles(), &image.iter().map(|p| [p[0], p[1]]).collect::<Vec<_>>(), 12);
    let none = vec![false; m.n_faces()];
    let mut some = none.clone();
    some[5] = true;
    let rows = [
        PictureRow { label: "hyperbolic: 0 flipped faces".into(), image: &image, flipped: &none },
        PictureRow { label: "euclidean: 1 flipped faces".into(), image: &image, flipped: &some },
    ];
    let size = 150;
    let cv = comparison_picture(m.triangles(), m.positions(), &colors, &rows, size);
    assert_eq!((cv.width, cv.height), (2 * size, 2 * size));
    assert_eq!(red(&cv, 0, 2 * size, 0, size), 0);
    assert!(red(&cv, size, 2 * size, size, 2 * size) > 0);
    // the label is written (black pixels in the row's top-left corner)
    let black = |y0: usize| (y0..y0 + 20).flat_map(|y| (0..200).map(move |x| (x, y))).filter(|&(x, y)| cv.get(x, y) == Some([0, 0, 0])).count();
    assert!(black(0) > 50 && black(size) > 50);
}

fn decode_png(p: &Path) -> Canvas {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let (w, h) = (info.width as usize, info.height as usize);
    let mut cv = Canvas::new(w, h, [255, 255, 255]);
    for y in 0..h {
        for x in 0..w {
            let i = 3 * (y * w + x);
            let p = [x as f64, y as f64];
            cv.line(p, p, [buf[i], buf[i + 1], buf[i + 2]]);
        }
    }
    cv
}

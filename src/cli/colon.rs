//! `conformal colon --handles K [--seed S] [--faces N] [--polyps P] [--span S] -o C.obj
//! [--json] [--lenient]`: a synthetic colon ([`conformal::diffusion::colon`]): a bent tube
//! with haustral folds, polyps and `K` tiny handles, deterministic by seed. Writes `C.obj` and
//! `C.handles.json` beside it: `handles` (list of `{centroid, bridge, feet, tube_vertices,
//! foot_vertices}`), `polyps` (list of `{center, cell, radius, height}`), `vertices`, `faces`,
//! `genus`, `boundaries`, `checks` (`colon_genus` and `colon_boundaries` from the independent
//! `verify::mesh` counts, tolerance 0), `all_checks_passed`, `lenient`. `--json` prints the
//! same on stdout. Exit: 0, 3 a check failed (outputs still written), 1 bad parameters, 2
//! bad command line.
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use conformal::diffusion::colon::{synthetic_colon, ColonParams};
use conformal::mesh::io;
use conformal::report::Check;

/// Arguments of `conformal colon`.
#[derive(Args, Debug)]
pub struct ColonArgs {
    /// Number of tiny handles.
    #[arg(long, default_value_t = 0)]
    pub handles: usize,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Approximate number of faces (default: the generator's 48x150 grid, 14.4k faces).
    #[arg(long)]
    pub faces: Option<usize>,
    /// Number of polyps.
    #[arg(long, default_value_t = 3)]
    pub polyps: usize,
    /// Grid cells between the two feet of a handle.
    #[arg(long, default_value_t = 2)]
    pub span: usize,
    /// Output mesh (.obj, .off, .ply); the sites go to `<stem>.handles.json` beside it.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Print the JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Exit 0 even when a check fails.
    #[arg(long)]
    pub lenient: bool,
}

/// Run `colon`.
pub fn run(a: ColonArgs) -> Result<i32, String> {
    let mut p = match a.faces {
        Some(f) => ColonParams::with_faces(f, a.handles, a.seed),
        None => ColonParams { handles: a.handles, seed: a.seed, ..Default::default() },
    };
    p.n_polyps = a.polyps;
    p.span = a.span;
    // many handles need room: keep the default separation only when the grid has space
    let cells = p.n_around * p.n_along;
    if a.handles > 0 && cells / a.handles < 4 * p.min_separation * p.min_separation {
        p.min_separation = ((cells / a.handles / 4) as f64).sqrt().floor().max(p.span as f64 + 3.0) as usize;
    }
    let c = synthetic_colon(&p).map_err(|e| e.to_string())?;
    io::write(&a.output, &c.mesh, None).map_err(|e| e.to_string())?;
    let s = verify::mesh::mesh_summary(c.mesh.positions(), c.mesh.triangles());
    let b = s.n_boundary_edges;
    let genus2 = 2 - s.euler_characteristic - 2; // χ = 2 − 2g − b with b = 2
    let loops = verify::lengths::boundary_components(c.mesh.triangles(), c.mesh.n_vertices());
    let checks = vec![
        Check::at_most("colon_genus", (genus2 as f64 / 2.0 - a.handles as f64).abs(), 0.0, format!("chi = {}, genus {} with 2 boundaries, {} handles asked", s.euler_characteristic, genus2 as f64 / 2.0, a.handles))
            .because("each handle lowers the Euler characteristic by 2 (independent verify::mesh counts): exact"),
        Check::at_most("colon_boundaries", (loops as f64 - 2.0).abs(), 0.0, format!("{loops} boundary loops ({b} boundary edges)"))
            .because("a tube has two open ends: exact count"),
    ];
    let mut v = json!({
        "mesh": a.output.display().to_string(),
        "vertices": c.mesh.n_vertices(),
        "faces": c.mesh.n_faces(),
        "genus": genus2 / 2,
        "boundaries": loops,
        "seed": a.seed,
        "handles": c.handles,
        "polyps": c.polyps,
        "checks": checks,
    });
    let stem = a.output.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "colon".into());
    let side = a.output.with_file_name(format!("{stem}.handles.json"));
    super::finish_and_write(&mut v, a.lenient, Some(&side), a.json)
}


//! `conformal handles MESH [--metric hdd|euclidean] [-t 8] [-k 50] [--remove -o OUT.obj]
//! [--png P.png] [--json] [--report R.json] [--lenient]`: handle detection (§6.5.3,
//! [`conformal::diffusion::handles`]) on a surface with two boundaries: flatten with the
//! metric (default the heat-diffusion metric, Eq. 6.10) through the boundary basis, find the
//! curvature of the flattened faces (exact windings), grow one region per handle. With
//! `--remove`, delete the regions, fill the holes with disks, write the cleaned cylinder to
//! `OUT.obj` with the rectangle map's uv (on the sliced surface) and check its flattening
//! for flips; `--png` draws that rectangle shaded from the 3D normals, the filled handle
//! regions in red.
//!
//! JSON: `handles` (list: `vertices`, `faces`, `centroid`, `size`, `genus`, `curvature`,
//! `singular_vertices`), `genus_before`, `genus_after` (= `genus_before` without
//! `--remove`), `boundaries_after`, `module` (the cleaned rectangle, with `--remove`),
//! `checks` (detection: `gauss_bonnet_flattened`, `winding_vs_angle_sum`,
//! `unresolved_clusters`, `regions_genus_total`; metric and flattening checks nested in
//! `stages`), `all_checks_passed`, `lenient`. Exit: 0, 3 a check failed (outputs written), 1
//! unreadable input or wrong topology, 2 bad command line.
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use conformal::diffusion::handles::{colon_pipeline, detect_handles_with_metric, ColonPipeline, HandleDetection, HandleParams};
use conformal::diffusion::hdd_metric::HddParams;
use conformal::mesh::{io, Mesh};
use conformal::report::{CheckPolicy, Report};
use conformal::HalfEdgeMesh;

use super::hdd::take_hdd;

/// Arguments of `conformal handles`.
#[derive(Args, Debug)]
pub struct HandlesArgs {
    /// Input mesh (two boundary loops, any genus).
    pub input: PathBuf,
    /// Metric of the flattening: `hdd` (default) or `euclidean`.
    #[arg(long, default_value = "hdd")]
    pub metric: String,
    /// Diffusion time of the hdd metric.
    #[arg(short = 't', long = "time", default_value_t = 8.0)]
    pub t: f64,
    /// Eigenpairs of the hdd metric.
    #[arg(short = 'k', long, default_value_t = 50)]
    pub k: usize,
    /// Remove the handles (needs `-o`).
    #[arg(long)]
    pub remove: bool,
    /// Output of `--remove`: the cleaned mesh with the rectangle uv.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Picture of the flattened cleaned colon (with `--remove`).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Picture size.
    #[arg(long, default_value_t = 1200)]
    pub size: usize,
    /// Print the JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the JSON here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Exit 0 even when a check fails.
    #[arg(long)]
    pub lenient: bool,
}

/// Run `handles`.
pub fn run(a: HandlesArgs) -> Result<i32, String> {
    let shown = a.input.display().to_string();
    let mesh: Mesh = io::read(&a.input).map_err(|e| e.to_string())?;
    let he = HalfEdgeMesh::new(&mesh).map_err(|e| format!("{shown}: {e}"))?;
    let policy = CheckPolicy::lenient_if(a.lenient);
    let hp = match a.metric.as_str() {
        "hdd" => Some(HddParams { t: a.t, k: a.k, policy, ..Default::default() }),
        "euclidean" => None,
        m => return Err(format!("unknown --metric {m:?} (hdd or euclidean)")),
    };
    if a.remove && a.output.is_none() {
        return Err("--remove needs -o OUT.obj".into());
    }
    let params = HandleParams { policy, ..Default::default() };
    let mut v;
    if a.remove {
        let (pl, report): (ColonPipeline, Report) = take_hdd(colon_pipeline(&mesh, hp.as_ref(), &params))?;
        v = serde_json::to_value(&report).map_err(|e| e.to_string())?;
        fill(&mut v, &pl.detection);
        v["genus_before"] = json!(pl.removal.genus_before);
        v["genus_after"] = json!(pl.removal.genus_after);
        v["boundaries_after"] = json!(pl.removal.boundaries_after);
        v["module"] = json!(pl.rectangle.module);
        let out = a.output.as_ref().ok_or("--remove needs -o")?;
        let sliced = pl.rectangle.sliced.as_ref().ok_or("rectangle map without sliced surface")?;
        let pos: Vec<[f64; 3]> = sliced.to_original.iter().map(|o| pl.removal.mesh.positions()[o.idx()]).collect();
        let m2 = Mesh::new(pos, pl.rectangle.triangles.clone()).map_err(|e| e.to_string())?;
        io::write(out, &m2, Some(&pl.rectangle.uv)).map_err(|e| e.to_string())?;
        v["output"] = json!(out.display().to_string());
        if let Some(p) = &a.png {
            let colors = conformal::render::colon::relief_colors(pl.removal.mesh.positions(), pl.removal.mesh.triangles(), &pl.filled_faces, 3);
            let (cv, _) = conformal::render::png::draw_layout(&pl.rectangle.triangles, &pl.rectangle.uv, &colors, None, a.size.clamp(64, 8192));
            cv.write_png(p).map_err(|e| format!("{}: {e}", p.display()))?;
        }
    } else {
        let (det, report): (HandleDetection, Report) = take_hdd(detect_handles_with_metric(&he, mesh.positions(), hp.as_ref(), &params))?;
        v = serde_json::to_value(&report).map_err(|e| e.to_string())?;
        fill(&mut v, &det);
        v["genus_before"] = json!(det.genus);
        v["genus_after"] = json!(det.genus);
    }
    v["input"] = json!(shown);
    v["metric"] = json!(a.metric);
    super::finish_and_write(&mut v, a.lenient, a.report.as_deref(), a.json)
}

fn fill(v: &mut serde_json::Value, det: &HandleDetection) {
    v["handles"] = json!(det.regions);
    v["unresolved"] = json!(det.unresolved);
    v["singular_vertices"] = json!(det.curvature.singular.len());
}

//! `conformal hdd MESH [-t 8] [-k 50] [--mass none|lumped] --metric-out M.tsv [--no-repair]
//! [--json] [--report R.json] [--lenient]`: the heat-diffusion metric (Eq. 6.10,
//! [`conformal::diffusion::hdd_metric`]). `--mass none` (default) is the chapter's convention
//! (cotangent Laplacian without mass, `t` in edge units), `lumped` the mass-normalised one.
//!
//! Writes `M.tsv` (per-edge lengths: `#` comments, header `edge v0 v1 length`, one line per
//! edge — the format `conformal verify --metric` and `conformal flatten --metric` read), also
//! when a check failed. JSON (stdout with `--json`, file with `--report`): `vertices`,
//! `faces`, `t`, `k`, `mass`, `eigenvalues`, `repaired_faces` (count), `quality_histogram`
//! (10 bins of 2r/R), `good_fraction`, `checks` (the exact `triangle_inequality` and the
//! spectrum's), `measurements`, `timings`, `stages`, `all_checks_passed`, `lenient`. Exit: 0,
//! 3 a check failed, 1 unreadable input, 2 bad command line.
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use conformal::diffusion::hdd_metric::{hdd_metric, write_metric_tsv, HddConvention, HddMetric, HddParams};
use conformal::diffusion::HddError;
use conformal::mesh::io;
use conformal::metric::EdgeLengths;
use conformal::report::{CheckPolicy, Report};
use conformal::HalfEdgeMesh;

/// Arguments of `conformal hdd`.
#[derive(Args, Debug)]
pub struct HddArgs {
    /// Input mesh.
    pub input: PathBuf,
    /// Diffusion time.
    #[arg(short = 't', long = "time", default_value_t = 8.0)]
    pub t: f64,
    /// Eigenpairs.
    #[arg(short = 'k', long, default_value_t = 50)]
    pub k: usize,
    /// Mass matrix: `none` (the chapter's convention) or `lumped`.
    #[arg(long, default_value = "none")]
    pub mass: String,
    /// Output per-edge metric (TSV).
    #[arg(long)]
    pub metric_out: PathBuf,
    /// Do not repair faces failing the triangle inequality (they fail the check instead).
    #[arg(long)]
    pub no_repair: bool,
    /// Print the JSON report on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the JSON report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Exit 0 even when a check fails.
    #[arg(long)]
    pub lenient: bool,
}

/// Result and report of a gated call, also when a check failed.
pub fn take_hdd<T: Clone + 'static>(r: Result<(T, Report), HddError>) -> Result<(T, Report), String> {
    match r {
        Ok(x) => Ok(x),
        Err(e) => match e.check_failure() {
            Some(f) => match f.result::<T>() {
                Some(t) => Ok((t.clone(), f.report.clone())),
                None => Err(one_line(f.to_string())),
            },
            None => Err(one_line(e.to_string())),
        },
    }
}

fn one_line(s: String) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Run `hdd`.
pub fn run(a: HddArgs) -> Result<i32, String> {
    let shown = a.input.display().to_string();
    let mesh = io::read(&a.input).map_err(|e| one_line(e.to_string()))?;
    let he = HalfEdgeMesh::new(&mesh).map_err(|e| one_line(format!("{shown}: {e}")))?;
    let eu = EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| one_line(format!("{shown}: {e}")))?;
    let convention = match a.mass.as_str() {
        "none" => HddConvention::Plain,
        "lumped" => HddConvention::MassNormalized,
        m => return Err(format!("unknown --mass {m:?} (none or lumped)")),
    };
    let p = HddParams { t: a.t, k: a.k, convention, repair: !a.no_repair, policy: CheckPolicy::lenient_if(a.lenient) };
    let (m, report): (HddMetric, Report) = take_hdd(hdd_metric(&he, &eu, &p))?;
    write_metric_tsv(&a.metric_out, &he, m.lengths.as_slice(), &format!("heat-diffusion metric of {shown}: t = {}, k = {}, mass {}", a.t, m.k, a.mass))
        .map_err(|e| format!("{}: {e}", a.metric_out.display()))?;
    let mut v = serde_json::to_value(&report).map_err(|e| e.to_string())?;
    v["input"] = json!(shown);
    v["metric"] = json!(a.metric_out.display().to_string());
    v["vertices"] = json!(mesh.n_vertices());
    v["faces"] = json!(mesh.n_faces());
    v["t"] = json!(a.t);
    v["k"] = json!(m.k);
    v["mass"] = json!(a.mass);
    v["repaired_faces"] = json!(m.repaired_faces.len());
    v["quality_histogram"] = json!(m.quality_histogram);
    v["good_fraction"] = json!(m.good_fraction);
    v["eigenvalues"] = json!(m.eigenvalues);
    super::finish_and_write(&mut v, a.lenient, a.report.as_deref(), a.json)
}

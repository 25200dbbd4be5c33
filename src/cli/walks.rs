//! `conformal walks experiment DOMAIN [--model tm|udg] [--nodes N] [--messages M...]
//! [--sources S] [--k K] [--seed X] [--grid N] [--line SPACING] [--domain-sizes N...]
//! [--out DIR] [--lenient]`: source-localization
//! experiments of dissertation §5.5 on the built-in domains (`disk`, `irregular`, `holes`,
//! `terrain`, in the 2×2 box).
//!
//! For each message count `M` and each of `S` sources (seeded uniform draws of interior
//! nodes; `K` sources at a time with `--k`, pooled messages), `M` walks are simulated and the
//! source is located by ALG2 (MLE) and, on planar domains with one source, ALG1. Errors are
//! Euclidean distances in the box unit. Writes into `DIR`:
//! * `summary.json`: domain, model, node / boundary counts, `area`, `perimeter`, seed,
//!   `walks_per_source`, and per message count `results[i] = {messages, mle: {error_ave,
//!   error_max, rms, crb_rms}, integrate: {...} | null}` (`crb_rms` = the root mean square over
//!   sources of the Cramér–Rao bound at each source, one-source family; `crb_median` its
//!   median — on a UDG a few sources have a nearly singular Fisher information and dominate
//!   the mean); top-level `mle` and
//!   `integrate` repeat the entry of the first `M`; `report` with the checks (every source's
//!   exit distribution is a probability vector); `all_checks_passed`, `lenient`;
//! * `errors.csv` (`messages,method,error_ave,error_max,rms,crb_rms`), `per_source.csv`;
//! * `error_vs_messages.png` (log–log: MLE Error_ave blue, MLE Error_max red, ALG1 Error_ave
//!   green, CRB black), `error_vs_distance.png` (first `M`: MLE error blue and CRB black against
//!   the source's distance from the centre), `exit_distribution.png` (the exact exit
//!   distribution of the first source on the domain, xy projection: boundary nodes coloured by
//!   ω, source ringed in black) and, on disk-topology TM domains, `exit_distribution_disk.png`
//!   (Fig. 44 both halves: the same distribution on the domain and on its conformal disk — the
//!   harmonic disk coordinates of the walk — side by side; `summary.exit_distribution_disk`
//!   names it, or is null with the reason in the report's notes for holes and UDGs).
//!
//! ALG1 (`integrate`) runs by [`conformal::walks::coords::alg1`]: planar positions on planar
//! domains (TM and UDG), the harmonic disk coordinates on the terrain (`summary.alg1` names
//! the route: `disk`, with `alg1_map_back` = `faces` on the TM, `local_affine` on the UDG); a
//! network where no route exists (a non-planar one with holes) gives `integrate` = null and
//! `summary.alg1_unavailable` (and a report note) says why.
//!
//! `--k 2 --grid N`: the two-source grid experiment (Fig. 46, [`conformal::walks::multi`]);
//! `--line SPACING`: the moving-source experiment; `--domain-sizes`: the N_domain sweep
//! (`error_vs_nodes.csv`, `error_vs_nodes.png`). ALG1 through the harmonic disk coordinates of
//! the walk is `integrate_disk` ([`conformal::walks::coords`]; TM and UDG of one boundary loop / band). Plots carry a title, axis labels
//! and ranges; a progress bar runs on stderr.
//!
//! Exit status: 0; 1 bad input; 2 bad command line; 3 a failed check (outputs still written).
use clap::{Args, Subcommand, ValueEnum};
use conformal::render::plot::{line_plot_labeled, Series};
use conformal::report::{CheckPolicy, Report};
use conformal::walks::localize::{crb_rms, distance, fisher, mle, ColumnCache};
use conformal::walks::coords::{alg1, alg1_in, Alg1Route, DiskCoordinates};
use conformal::walks::multi::{best_pair, crb_line, crb_mixture, grid_candidates, mle_line, FaceLocator};
use conformal::walks::random_walk::{sample_exits, simulate_mixture};
use conformal::walks::{Domain, HarmonicMeasure, Network, WalksError, WeightKind};
use rand::{Rng, SeedableRng};
use std::io::Write;
use std::path::PathBuf;

/// Network model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Model {
    /// Triangle mesh, uniform transitions.
    Tm,
    /// Unit disk graph (mean degree 10).
    Udg,
}

/// Arguments of `conformal walks`.
#[derive(Args, Debug)]
pub struct WalksArgs {
    #[command(subcommand)]
    pub command: WalksCommand,
}

/// Subcommands of `conformal walks`.
#[derive(Subcommand, Debug)]
pub enum WalksCommand {
    /// Run a localization experiment and write summary.json, CSV and PNG plots.
    Experiment(ExperimentArgs),
}

/// Arguments of `conformal walks experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// disk | irregular | holes | terrain
    pub domain: String,
    /// Network model.
    #[arg(long, value_enum, default_value = "tm")]
    pub model: Model,
    /// Node count N_domain.
    #[arg(long, default_value_t = 1000)]
    pub nodes: usize,
    /// Message counts N_msg (one or more).
    #[arg(long, num_args = 1.., default_values_t = vec![100usize])]
    pub messages: Vec<usize>,
    /// Number of random sources (experiments) per message count.
    #[arg(long, default_value_t = 100)]
    pub sources: usize,
    /// Indistinguishable sources per experiment.
    #[arg(long, default_value_t = 1)]
    pub k: usize,
    /// Seed of the network (UDG), the source draws and the walks.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Two-source grid experiment (the chapter's Fig. 46, with --k 2): candidate sources at
    /// the centres of an N × N grid over the box; the estimate is the best candidate pair.
    #[arg(long)]
    pub grid: Option<usize>,
    /// Moving-source experiment: message i leaves z0 + i·SPACING·e^{iθ} (TM, planar); the MLE
    /// estimates (z0, θ).
    #[arg(long)]
    pub line: Option<f64>,
    /// Also sweep N_domain over these node counts (first message count): error_vs_nodes.csv
    /// and error_vs_nodes.png.
    #[arg(long, num_args = 1..)]
    pub domain_sizes: Vec<usize>,
    /// Output folder.
    #[arg(long, default_value = "walks_out")]
    pub out: PathBuf,
    /// Exit 0 even when a check fails.
    #[arg(long)]
    pub lenient: bool,
}

#[derive(serde::Serialize, Clone, Copy)]
struct Stats {
    error_ave: f64,
    error_max: f64,
    rms: f64,
    crb_rms: f64,
    crb_median: f64,
}

fn stats(errs: &[f64], crb2: &[f64]) -> Stats {
    let n = errs.len().max(1) as f64;
    Stats {
        error_ave: errs.iter().sum::<f64>() / n,
        error_max: errs.iter().cloned().fold(0.0, f64::max),
        rms: (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        crb_rms: (crb2.iter().sum::<f64>() / crb2.len().max(1) as f64).sqrt(),
        crb_median: {
            let mut c: Vec<f64> = crb2.iter().map(|x| x.sqrt()).collect();
            c.sort_by(|a, b| a.total_cmp(b));
            if c.is_empty() { f64::NAN } else { c[c.len() / 2] }
        },
    }
}

/// Run `conformal walks ...`.
pub fn run(args: WalksArgs) -> Result<i32, String> {
    match args.command {
        WalksCommand::Experiment(a) => experiment(a),
    }
}

fn experiment(a: ExperimentArgs) -> Result<i32, String> {
    let domain = Domain::parse(&a.domain).ok_or_else(|| format!("unknown domain {:?} (disk, irregular, holes, terrain)", a.domain))?;
    if a.sources == 0 || a.k == 0 || a.messages.is_empty() || a.messages.contains(&0) {
        return Err("--sources, --k and every --messages value must be at least 1".into());
    }
    if a.grid.is_some() && a.k != 2 {
        return Err("--grid is the two-source experiment: use it with --k 2".into());
    }
    if a.grid.is_some() && a.line.is_some() {
        return Err("--grid and --line are separate experiments".into());
    }
    if let Some(e) = a.line {
        if !(e.is_finite() && e > 0.0) || a.k != 1 {
            return Err("--line SPACING needs a positive finite spacing and --k 1".into());
        }
    }
    let net: Network = match a.model {
        Model::Tm => domain.tm(a.nodes, WeightKind::Uniform),
        Model::Udg => domain.udg(a.nodes, 10.0, a.seed),
    }
    .map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&a.out).map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    let hm = HarmonicMeasure::new(&net).map_err(|e| e.to_string())?;
    let mut report = Report::new("walks_experiment");
    report.time("factor", hm.factor_seconds);
    let (area, perimeter) = domain.area_perimeter();
    // sources: seeded draws of interior nodes
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed ^ 0x5eed_5eed);
    let draws: Vec<Vec<usize>> = (0..a.sources).map(|_| (0..a.k).map(|_| net.interior[rng.random_range(0..net.interior.len())]).collect()).collect();
    // Fisher information per distinct source node (rows checked on the way)
    let mut tr_inv = std::collections::BTreeMap::new();
    let mut rows = Vec::new();
    for d in &draws {
        for &v in d {
            if let std::collections::btree_map::Entry::Vacant(e) = tr_inv.entry(v) {
                // a one-ring too degenerate for a gradient gives no bound (null in the JSON)
                let tr = fisher(&hm, v).map(|f| f.1).unwrap_or(f64::INFINITY);
                e.insert(tr);
                rows.push(hm.row(v).map_err(|e| e.to_string())?);
            }
        }
    }
    report.push_check(
        verify::harmonic_measure::exit_distributions(&rows, 1e-9).because(conformal::walks::harmonic_measure::SUM_TOLERANCE_REASON),
    );
    // ALG1 through the harmonic disk coordinates of the walk (one boundary loop: disk,
    // irregular, terrain TM; one band of sensors: disk, irregular, terrain UDG); None with holes
    let disk = DiskCoordinates::new(&hm).ok();
    let planar = conformal::walks::coords::is_planar(&net.positions);
    let mut cache = ColumnCache::new();
    let mut results = Vec::new();
    let progress = indicatif::ProgressBar::new((a.messages.len() * a.sources) as u64);
    progress.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} experiments, {elapsed} elapsed, eta {eta} {msg}").map_err(|e| e.to_string())?);
    let special = if let Some(n) = a.grid {
        Some(grid_experiment(&a, &net, &hm, n, &progress)?)
    } else if let Some(eps) = a.line {
        Some(line_experiment(&a, &net, &hm, eps, &progress)?)
    } else {
        None
    };
    let mut csv = String::from("messages,method,error_ave,error_max,rms,crb_rms\n");
    let mut per = String::from("messages,experiment,source,x,y,z,distance_from_centre,error_mle,error_alg1,crb_rms\n");
    let mut first_scatter: Option<(Vec<[f64; 2]>, Vec<[f64; 2]>)> = None;
    let (mut alg1_route, mut alg1_why): (Option<&str>, Option<String>) = (None, None);
    let mut alg1_map_back: Option<conformal::walks::coords::MapBack> = None;
    let t0 = std::time::Instant::now();
    for (mi, &m) in a.messages.iter().enumerate() {
        if special.is_some() {
            break;
        }
        let (mut e_mle, mut e_int, mut e_disk, mut crb2) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut sc_e, mut sc_c) = (Vec::new(), Vec::new());
        for (si, d) in draws.iter().enumerate() {
            let seed = a.seed.wrapping_mul(1_000_003).wrapping_add(((mi as u64) << 32) | si as u64);
            let counts = simulate_mixture(&net, d, m, seed, 100_000_000).map_err(|e| e.to_string())?;
            let fit = mle(&hm, &counts, a.k, &mut cache).map_err(|e| e.to_string())?;
            let truth: Vec<[f64; 3]> = d.iter().map(|&v| net.positions[v]).collect();
            let err = match a.k {
                1 => distance(fit.sources[0], truth[0]),
                _ => matched_error(&fit.sources, &truth),
            };
            e_mle.push(err);
            let c: f64 = if a.k == 1 { crb_rms(tr_inv[&d[0]], m).powi(2) } else { crb_mixture(&hm, d, m).map_err(|e| e.to_string())?.powi(2) };
            crb2.push(c);
            if let (Some(dc), 1) = (&disk, a.k) {
                let (p, _) = dc.integrate(&net, &counts).map_err(|e| e.to_string())?;
                e_disk.push(distance(p, truth[0]));
            }
            progress.inc(1);
            let e1 = if a.k == 1 {
                let z = match (&disk, planar) {
                    (Some(dc), false) => alg1_in(dc, &net, &counts),
                    _ => alg1(&hm, &counts),
                };
                match z {
                    Ok(z) => {
                        let e = distance(z.source, truth[0]);
                        e_int.push(e);
                        alg1_route.get_or_insert(match z.route {
                            Alg1Route::Planar => "planar",
                            Alg1Route::Disk { .. } => "disk",
                        });
                        if let Alg1Route::Disk { map_back, .. } = z.route {
                            alg1_map_back.get_or_insert(map_back);
                        }
                        Some(e)
                    }
                    Err(WalksError::Alg1Unavailable(why)) => {
                        alg1_why.get_or_insert(why);
                        None
                    }
                    Err(e) => return Err(e.to_string()),
                }
            } else {
                None
            };
            let t = truth[0];
            let r = (t[0] * t[0] + t[1] * t[1]).sqrt();
            sc_e.push([r, err]);
            sc_c.push([r, c.sqrt()]);
            per.push_str(&format!(
                "{m},{si},{},{},{},{},{r},{err},{},{}\n",
                d[0],
                t[0],
                t[1],
                t[2],
                e1.map(|x| x.to_string()).unwrap_or_default(),
                c.sqrt()
            ));
        }
        if first_scatter.is_none() {
            first_scatter = Some((sc_e, sc_c));
        }
        let s_mle = stats(&e_mle, &crb2);
        let s_int = if e_int.is_empty() { None } else { Some(stats(&e_int, &crb2)) };
        let s_disk = if e_disk.is_empty() { None } else { Some(stats(&e_disk, &crb2)) };
        csv.push_str(&format!("{m},mle,{},{},{},{}\n", s_mle.error_ave, s_mle.error_max, s_mle.rms, s_mle.crb_rms));
        if let Some(s) = s_int {
            csv.push_str(&format!("{m},integrate,{},{},{},{}\n", s.error_ave, s.error_max, s.rms, s.crb_rms));
        }
        if let Some(s) = s_disk {
            csv.push_str(&format!("{m},integrate_disk,{},{},{},{}\n", s.error_ave, s.error_max, s.rms, s.crb_rms));
        }
        progress.println(format!("[{}/{}] N_msg = {m}: MLE Error_ave {:.4}, rms {:.4}, CRB {:.4} ({:.1} s)", mi + 1, a.messages.len(), s_mle.error_ave, s_mle.rms, s_mle.crb_rms, t0.elapsed().as_secs_f64()));
        results.push(serde_json::json!({ "messages": m, "walks_per_source": m / a.k, "mle": s_mle, "integrate": s_int, "integrate_disk": s_disk }));
    }
    let experiment_kind = match (a.grid, a.line) {
        (Some(_), _) => "two_source_grid",
        (_, Some(_)) => "moving_source_line",
        _ if a.k > 1 => "k_sources",
        _ => "single_source",
    };
    if let Some((r, rows)) = special {
        results = r;
        csv.push_str(&rows);
    }
    progress.finish_and_clear();
    // N_domain sweep (first message count)
    let mut nodes_csv = String::from("nodes,boundary_nodes,method,error_ave,error_max,rms,crb_rms\n");
    let mut nodes_rows = Vec::new();
    for &n in &a.domain_sizes {
        let r = sweep_point(&a, domain, n)?;
        nodes_csv.push_str(&r.1);
        progress.println(format!("N_domain = {n}: {}", r.0));
        nodes_rows.push(r.0);
    }
    report.time("experiments", t0.elapsed().as_secs_f64());
    if let Some(why) = &alg1_why {
        report.note(format!("integrate (ALG1) not run: {why}"));
    }
    let fig44_disk: serde_json::Value = match &disk {
        Some(_) if !net.faces.is_empty() => serde_json::json!("exit_distribution_disk.png"),
        _ => {
            let why = if net.faces.is_empty() {
                "no conformal disk picture: a unit disk graph has no faces to map to the disk"
            } else {
                "no conformal disk picture: the domain has holes (a circle-domain map of the walk is not built)"
            };
            report.note(why);
            serde_json::Value::Null
        }
    };
    report.measure("column_solves", cache.solves as f64, "solves of L_II for boundary nodes that were hit (cached across experiments)");
    report.lenient = a.lenient;
    let _ = CheckPolicy::lenient_if(a.lenient);
    let mut summary = serde_json::json!({
        "domain": domain.name(),
        "model": match a.model { Model::Tm => "tm", Model::Udg => "udg" },
        "weights": "uniform",
        "nodes": net.n_nodes(),
        "boundary_nodes": net.boundary.len(),
        "mean_valence": net.mean_valence(),
        "area": area,
        "perimeter": perimeter,
        "seed": a.seed,
        "sources": a.sources,
        "k": a.k,
        "experiment": experiment_kind,
        "grid": a.grid,
        "line_spacing": a.line,
        "messages": a.messages,
        "walks_per_source": a.messages.iter().map(|m| m / a.k).collect::<Vec<_>>(),
        "mle": results.first().map(|r| r["mle"].clone()),
        "integrate": results.first().map(|r| r["integrate"].clone()),
        "integrate_disk": results.first().map(|r| r["integrate_disk"].clone()),
        "alg1": alg1_route,
        "alg1_map_back": alg1_map_back,
        "alg1_unavailable": alg1_why,
        "exit_distribution_disk": fig44_disk,
        "results": results,
        "domain_sizes": nodes_rows,
        "plots": {
            "error_vs_messages.png": "log-log, x = N_msg, y = error: MLE Error_ave blue, MLE Error_max red, ALG1 (planar positions) Error_ave green, ALG1 through the disk coordinates Error_ave purple, CRB rms black",
            "error_vs_nodes.png": "log-log, x = N_domain, y = error at the first N_msg: MLE Error_ave blue, ALG1 Error_ave green, CRB rms black (with --domain-sizes)",
            "error_vs_distance.png": "x = distance of the source from the centre, y = error (first N_msg): MLE blue, CRB black"
        },
        "report": report,
    });
    let code = super::verdict::finish(&mut summary, a.lenient);
    let write = |name: &str, s: &str| -> Result<(), String> {
        let p = a.out.join(name);
        std::fs::File::create(&p).and_then(|mut f| f.write_all(s.as_bytes())).map_err(|e| format!("cannot write {}: {e}", p.display()))
    };
    write("summary.json", &serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?)?;
    write("errors.csv", &csv)?;
    write("per_source.csv", &per)?;
    if !a.domain_sizes.is_empty() {
        write("error_vs_nodes.csv", &nodes_csv)?;
        let pick = |key: &str, method: &str| -> Vec<[f64; 2]> {
            summary["domain_sizes"].as_array().map(|r| r.iter().filter_map(|e| Some([e["nodes"].as_f64()?, e[method][key].as_f64()?])).collect()).unwrap_or_default()
        };
        let series = vec![
            Series { points: pick("error_ave", "mle"), color: [30, 80, 220] },
            Series { points: pick("error_ave", "integrate"), color: [30, 160, 60] },
            Series { points: pick("crb_rms", "mle"), color: [0, 0, 0] },
        ];
        let title = format!("{} {}: error vs N_domain, N_msg = {}, seed {}", domain.name(), model_name(a.model), a.messages[0], a.seed);
        line_plot_labeled(&series, true, true, 640, 480, "N_domain (nodes)", "Error_ave (box unit): MLE blue, ALG1 green, CRB black", &title, &a.out.join("error_vs_nodes.png")).map_err(|e| e.to_string())?;
    }
    let col = |method: &str, key: &str| -> Vec<[f64; 2]> {
        summary["results"].as_array().map(|r| r.iter().filter_map(|e| Some([e["messages"].as_f64()?, e[method][key].as_f64()?])).collect()).unwrap_or_default()
    };
    let series = vec![
        Series { points: col("mle", "error_ave"), color: [30, 80, 220] },
        Series { points: col("mle", "error_max"), color: [220, 40, 40] },
        Series { points: col("integrate", "error_ave"), color: [30, 160, 60] },
        Series { points: col("integrate_disk", "error_ave"), color: [150, 50, 180] },
        Series { points: col("mle", "crb_rms"), color: [0, 0, 0] },
    ];
    let title = format!("{} {} ({experiment_kind}), {} sources, seed {}", domain.name(), model_name(a.model), a.sources, a.seed);
    line_plot_labeled(&series, true, true, 640, 480, "N_msg (messages per experiment)", "error: MLE ave blue, max red, ALG1 green/purple, CRB black", &title, &a.out.join("error_vs_messages.png")).map_err(|e| e.to_string())?;
    if let Some((mut e, mut c)) = first_scatter {
        e.sort_by(|x, y| x[0].total_cmp(&y[0]));
        c.sort_by(|x, y| x[0].total_cmp(&y[0]));
        let title = format!("{} {}: N_msg = {}, seed {}", domain.name(), model_name(a.model), a.messages[0], a.seed);
        line_plot_labeled(&[Series { points: e, color: [30, 80, 220] }, Series { points: c, color: [0, 0, 0] }], false, false, 640, 480, "distance of the source from the centre", "error: MLE blue, CRB black", &title, &a.out.join("error_vs_distance.png")).map_err(|e| e.to_string())?;
    }
    // one exit distribution on the domain (Fig. 44), for the first source
    let v0 = draws[0][0];
    let omega = hm.row(v0).map_err(|e| e.to_string())?;
    let edges: Vec<[u32; 2]> = if net.faces.is_empty() {
        (0..net.n_nodes()).flat_map(|u| net.row(u).filter(move |&(w, _)| w > u).map(move |(w, _)| [u as u32, w as u32])).collect()
    } else {
        Vec::new()
    };
    conformal::render::plot::exit_distribution(&net.positions, &net.faces, &edges, &net.boundary, &omega, net.positions[v0], 640, &a.out.join("exit_distribution.png"))
        .map_err(|e| e.to_string())?;
    // Fig. 44 with its conformal-disk half: the same distribution on the harmonic disk
    // coordinates of the walk (disk-topology TM domains)
    if let (Some(dc), false) = (&disk, net.faces.is_empty()) {
        conformal::render::plot::exit_distribution_pair(&net.positions, &dc.uv, &net.faces, &net.boundary, &omega, net.positions[v0], dc.uv[v0], 640, &a.out.join("exit_distribution_disk.png"))
            .map_err(|e| e.to_string())?;
    }
    Ok(code)
}

/// Mean distance under the best assignment of estimates to true sources (k ≤ 3 exhaustive,
/// else greedy).
fn matched_error(est: &[[f64; 3]], truth: &[[f64; 3]]) -> f64 {
    let k = truth.len();
    let mut best = f64::INFINITY;
    let mut perm: Vec<usize> = (0..k).collect();
    permute(&mut perm, 0, &mut |p| {
        let e: f64 = p.iter().enumerate().map(|(i, &j)| distance(est[j], truth[i])).sum::<f64>() / k as f64;
        best = best.min(e);
    });
    best
}

fn permute(p: &mut Vec<usize>, i: usize, f: &mut dyn FnMut(&[usize])) {
    if i == p.len() {
        f(p);
        return;
    }
    for j in i..p.len() {
        p.swap(i, j);
        permute(p, i + 1, f);
        p.swap(i, j);
    }
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Tm => "tm",
        Model::Udg => "udg",
    }
}

type Special = (Vec<serde_json::Value>, String);

/// The chapter's two-source grid experiment: for each message count, `a.sources` seeded
/// random pairs of grid candidates, exits drawn from the exact law at each candidate point
/// (half the messages each), located by the best candidate pair; matched error, and the
/// mixture Cramér–Rao bound at the nodes nearest the two candidates.
fn grid_experiment(a: &ExperimentArgs, net: &Network, hm: &HarmonicMeasure, n: usize, progress: &indicatif::ProgressBar) -> Result<Special, String> {
    let cand = grid_candidates(hm, n).map_err(|e| e.to_string())?;
    if cand.len() < 2 {
        return Err(format!("--grid {n}: fewer than two candidates inside the domain"));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed ^ 0x96d);
    let pairs: Vec<(usize, usize)> = (0..a.sources).map(|_| (rng.random_range(0..cand.len()), rng.random_range(0..cand.len()))).collect();
    let near = |p: [f64; 3]| -> usize { *net.interior.iter().min_by(|&&x, &&y| distance(net.positions[x], p).total_cmp(&distance(net.positions[y], p))).unwrap_or(&net.interior[0]) };
    let (mut out, mut csv) = (Vec::new(), String::new());
    for (mi, &m) in a.messages.iter().enumerate() {
        let (mut errs, mut crb2) = (Vec::new(), Vec::new());
        for (r, &(i, j)) in pairs.iter().enumerate() {
            let seed = a.seed.wrapping_mul(1_000_003).wrapping_add(((mi as u64) << 32) | r as u64);
            let mut c = sample_exits(&cand[i].1, m / 2, seed).map_err(|e| e.to_string())?;
            for (x, y) in c.iter_mut().zip(sample_exits(&cand[j].1, m - m / 2, seed ^ 0xabcdef).map_err(|e| e.to_string())?) {
                *x += y;
            }
            let (bi, bj, _) = best_pair(&cand, &c).map_err(|e| e.to_string())?;
            let (p, q, x, y) = (cand[i].0, cand[j].0, cand[bi].0, cand[bj].0);
            errs.push(((distance(x, p) + distance(y, q)) / 2.0).min((distance(x, q) + distance(y, p)) / 2.0));
            crb2.push(crb_mixture(hm, &[near(p), near(q)], m).map_err(|e| e.to_string())?.powi(2));
            progress.inc(1);
        }
        let st = stats(&errs, &crb2);
        csv.push_str(&format!("{m},grid_pair,{},{},{},{}\n", st.error_ave, st.error_max, st.rms, st.crb_rms));
        out.push(serde_json::json!({ "messages": m, "walks_per_source": m / 2, "candidates": cand.len(), "mle": st, "integrate": null, "integrate_disk": null }));
    }
    Ok((out, csv))
}

/// Moving-source experiments: `z₀` a seeded random interior node and `θ` a seeded random
/// direction, redrawn until all `M` positions lie inside the domain; message `i` exits by the
/// exact law at `z_i`; error `|ẑ₀ − z₀|` beside the line's Cramér–Rao bound on `z₀`.
fn line_experiment(a: &ExperimentArgs, net: &Network, hm: &HarmonicMeasure, eps: f64, progress: &indicatif::ProgressBar) -> Result<Special, String> {
    let loc = FaceLocator::new(net).map_err(|e| e.to_string())?;
    let mut cache = ColumnCache::new();
    let (mut out, mut csv) = (Vec::new(), String::new());
    for (mi, &m) in a.messages.iter().enumerate() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed ^ 0x11e);
        let (mut errs, mut crb2, mut terr) = (Vec::new(), Vec::new(), Vec::new());
        for r in 0..a.sources {
            let mut draw = None;
            for _ in 0..1000 {
                let v = net.interior[rng.random_range(0..net.interior.len())];
                let th: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let z0 = [net.positions[v][0], net.positions[v][1]];
                let pts: Option<Vec<(usize, [f64; 3])>> = (0..m).map(|i| loc.locate(net, z0[0] + i as f64 * eps * th.cos(), z0[1] + i as f64 * eps * th.sin())).collect();
                if let Some(p) = pts {
                    draw = Some((z0, th, p));
                    break;
                }
            }
            let (z0, th, pts) = draw.ok_or_else(|| format!("--line {eps}: no segment of {m} messages fits in the domain"))?;
            let seed = a.seed.wrapping_mul(1_000_003).wrapping_add(((mi as u64) << 32) | r as u64);
            let mut hits = Vec::with_capacity(m);
            for (i, &(f, bary)) in pts.iter().enumerate() {
                let w = hm.row_at(f, bary).map_err(|e| e.to_string())?;
                let c = sample_exits(&w, 1, seed.wrapping_add((i as u64) << 20)).map_err(|e| e.to_string())?;
                hits.push(c.iter().position(|&k| k == 1).unwrap_or(0));
            }
            let fit = mle_line(hm, &hits, eps, &mut cache).map_err(|e| e.to_string())?;
            errs.push((fit.z0[0] - z0[0]).hypot(fit.z0[1] - z0[1]));
            let dt = (fit.theta - th + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
            terr.push(dt.abs());
            crb2.push(crb_line(hm, z0, th, eps, m).map_err(|e| e.to_string())?.0.powi(2));
            progress.inc(1);
        }
        let st = stats(&errs, &crb2);
        let theta_ave = terr.iter().sum::<f64>() / terr.len().max(1) as f64;
        csv.push_str(&format!("{m},line_z0,{},{},{},{}\n", st.error_ave, st.error_max, st.rms, st.crb_rms));
        out.push(serde_json::json!({ "messages": m, "walks_per_source": 1, "mle": st, "theta_error_ave": theta_ave, "integrate": null, "integrate_disk": null }));
    }
    Ok((out, csv))
}

/// One N_domain point: a fresh network of `n` nodes, `a.sources` seeded sources, the first
/// message count; MLE and ALG1 (disk coordinates when available, else planar positions).
fn sweep_point(a: &ExperimentArgs, domain: Domain, n: usize) -> Result<(serde_json::Value, String), String> {
    let net = match a.model {
        Model::Tm => domain.tm(n, WeightKind::Uniform),
        Model::Udg => domain.udg(n, 10.0, a.seed),
    }
    .map_err(|e| e.to_string())?;
    let hm = HarmonicMeasure::new(&net).map_err(|e| e.to_string())?;
    let disk = DiskCoordinates::new(&hm).ok();
    let m = a.messages[0];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed ^ 0x5eed_5eed);
    let mut cache = ColumnCache::new();
    let (mut e_mle, mut e_int, mut crb2) = (Vec::new(), Vec::new(), Vec::new());
    for si in 0..a.sources {
        let v = net.interior[rng.random_range(0..net.interior.len())];
        let seed = a.seed.wrapping_mul(1_000_003).wrapping_add(si as u64);
        let counts = simulate_mixture(&net, &[v], m, seed, 100_000_000).map_err(|e| e.to_string())?;
        let fit = mle(&hm, &counts, 1, &mut cache).map_err(|e| e.to_string())?;
        e_mle.push(distance(fit.sources[0], net.positions[v]));
        // the disk coordinates where the domain has them (unbiased for the uniform walk),
        // else ALG1's own route (planar positions; none on a non-planar UDG)
        let z = match &disk {
            Some(dc) => Some(dc.integrate(&net, &counts).map_err(|e| e.to_string())?.0),
            None => match alg1(&hm, &counts) {
                Ok(z) => Some(z.source),
                Err(WalksError::Alg1Unavailable(_)) => None,
                Err(e) => return Err(e.to_string()),
            },
        };
        if let Some(z) = z {
            e_int.push(distance(z, net.positions[v]));
        }
        crb2.push(fisher(&hm, v).map(|f| crb_rms(f.1, m).powi(2)).unwrap_or(f64::INFINITY));
    }
    let sm = stats(&e_mle, &crb2);
    let si = if e_int.is_empty() { None } else { Some(stats(&e_int, &crb2)) };
    let mut csv = format!("{},{},mle,{},{},{},{}\n", net.n_nodes(), net.boundary.len(), sm.error_ave, sm.error_max, sm.rms, sm.crb_rms);
    if let Some(s) = si {
        csv.push_str(&format!("{},{},integrate,{},{},{},{}\n", net.n_nodes(), net.boundary.len(), s.error_ave, s.error_max, s.rms, s.crb_rms));
    }
    Ok((serde_json::json!({ "nodes": net.n_nodes(), "boundary_nodes": net.boundary.len(), "messages": m, "walks_per_source": m, "seed": a.seed, "mle": sm, "integrate": si }), csv))
}

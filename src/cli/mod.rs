//! Subcommands of the `conformal` binary, one file each.
use clap::{Parser, Subcommand};

pub mod colon;
pub mod demo;
pub mod flatten;
pub mod handles;
pub mod hdd;
pub mod info;
pub mod locate;
pub mod pants;
pub mod pants_report;
pub mod progress;
pub mod register;
pub mod register_picture;
pub mod spectrum;
pub mod uniformize;
pub mod verdict;
pub mod verify;
pub mod walks;

/// Set the verdict of a report JSON ([`verdict::finish`]), write it pretty-printed to `path`
/// (when given) and to stdout (when `print`), and return the exit code.
pub(crate) fn finish_and_write(
    report: &mut serde_json::Value,
    lenient: bool,
    path: Option<&std::path::Path>,
    print: bool,
) -> Result<i32, String> {
    let code = verdict::finish(report, lenient);
    let text = serde_json::to_string_pretty(report).map_err(|e| e.to_string())?;
    if let Some(p) = path {
        std::fs::write(p, text.clone() + "\n").map_err(|e| format!("{}: {e}", p.display()))?;
    }
    if print {
        println!("{text}");
    }
    Ok(code)
}

/// Read a mesh file and build what most subcommands start from: the mesh, its half-edge
/// connectivity and its induced Euclidean metric; errors name the file.
pub(crate) fn read_mesh_metric(
    path: &std::path::Path,
) -> Result<(conformal::mesh::Mesh, conformal::HalfEdgeMesh, conformal::metric::EdgeLengths), String> {
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mesh = conformal::mesh::io::read(path).map_err(|e| e.to_string())?;
    let he = conformal::HalfEdgeMesh::new(&mesh).map_err(|e| at(&e))?;
    let lengths = conformal::metric::EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| at(&e))?;
    Ok((mesh, he, lengths))
}

/// conformal: computational conformal geometry with certified predicates and invariant checks.
#[derive(Parser, Debug)]
#[command(name = "conformal", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Print counts, topology and validation problems of a mesh file.
    Info(info::InfoArgs),
    /// Map a mesh conformally onto a disk, rectangle, annulus, slit domain, flat torus or sphere.
    Flatten(flatten::FlattenArgs),
    /// Run the built-in demonstration and write a report with pictures into a folder.
    Demo(demo::DemoArgs),
    /// Uniformize a surface with the discrete Ricci flow (sphere, flat, hyperbolic) and write
    /// its layout, metric, picture and report.
    Uniformize(uniformize::UniformizeArgs),
    /// Check any program's map of MESH (a UV OBJ/OFF/PLY with MESH's faces, a map to the unit
    /// sphere, or `--metric` edge lengths) with the independent `verify` checks; exit 3 when a
    /// check fails.
    Verify(verify::VerifyArgs),
    /// Locate the source(s) of random-walk messages from their first boundary hits.
    Locate(locate::LocateArgs),
    /// Random-walk experiments (source localization on the chapter's domains).
    Walks(walks::WalksArgs),
    /// Decompose a closed hyperbolic surface into pants along simple closed geodesics, and
    /// each pants into two right-angled hexagons; exit 3 when a check fails.
    Pants(pants::PantsArgs),
    /// Register a source surface onto a target with paired landmark curves (hyperbolic
    /// harmonic map, or the Euclidean baseline); write MAP.tsv; exit 3 when a check fails.
    Register(register::RegisterArgs),
    /// Heat-diffusion metric (Eq. 6.10) of a mesh, written as per-edge lengths.
    Hdd(hdd::HddArgs),
    /// Detect (and remove) the handles of a surface with two boundaries (§6.5.3).
    Handles(handles::HandlesArgs),
    /// Generate a synthetic colon with folds, polyps and tiny handles.
    Colon(colon::ColonArgs),
    /// The k smallest Laplace–Beltrami eigenpairs (cotangent Laplacian, lumped / consistent /
    /// no mass), gated by the `verify` spectrum checks.
    Spectrum(spectrum::SpectrumArgs),
}

/// Parse the command line, run, and return the process exit code.
pub fn run() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    // a spinner with the library's latest stage on stderr (hidden when stderr is not a
    // terminal); `walks` draws its own bar, `info` is instant
    progress::install();
    let name = match &cli.command {
        Command::Info(_) | Command::Walks(_) => None,
        Command::Demo(_) => Some("demo"),
        Command::Flatten(_) => Some("flatten"),
        Command::Uniformize(_) => Some("uniformize"),
        Command::Verify(_) => Some("verify"),
        Command::Locate(_) => Some("locate"),
        Command::Pants(_) => Some("pants"),
        Command::Register(_) => Some("register"),
        Command::Hdd(_) => Some("hdd"),
        Command::Handles(_) => Some("handles"),
        Command::Colon(_) => Some("colon"),
        Command::Spectrum(_) => Some("spectrum"),
    };
    if let Some(name) = name {
        progress::start(name);
    }
    let result = match cli.command {
        Command::Info(a) => info::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Flatten(a) => flatten::run(a),
        Command::Uniformize(a) => uniformize::run(a),
        Command::Verify(a) => verify::run(a),
        Command::Locate(a) => locate::run(a),
        Command::Walks(a) => walks::run(a),
        Command::Pants(a) => pants::run(a),
        Command::Register(a) => register::run(a),
        Command::Hdd(a) => hdd::run(a),
        Command::Handles(a) => handles::run(a),
        Command::Colon(a) => colon::run(a),
        Command::Spectrum(a) => spectrum::run(a),
    };
    progress::clear();
    match result {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("error: {msg}");
            1
        }
    }
}

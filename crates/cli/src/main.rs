//! `aneumesh`: the command-line front end of the `aneumesh` library. It parses arguments, reads
//! input files, calls the library, writes the files through its atomic writer, and maps errors
//! to exit codes (2 bad input, 1 geometry that cannot be built, 3 files that cannot be read
//! back or written: see [`exit_code`]). Nothing is written unless the whole run succeeded, and
//! `--out` then holds exactly the new run.

mod args;
mod boolean;
mod cohort;
mod summary;

use aneumesh::Error;
use args::{Cli, Command};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    on_signals_remove_staging();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", aneumesh::short_numbers(e.message()));
            ExitCode::from(exit_code(&e))
        }
    }
}

/// The exit code of a failure: 2 bad usage or input, 1 a geometry that cannot be built, 3 an
/// output (or a file of the tool's own) that cannot be written. Documented in `--help` and the
/// README.
pub(crate) fn exit_code(e: &Error) -> u8 {
    match e {
        Error::Input(_) => 2,
        Error::Geometry(_) => 1,
        Error::Io(_) => 3,
    }
}

/// SIGINT, SIGTERM and SIGHUP remove the staging directories of the run in progress (waiting
/// for a swap into `--out` to finish, so it holds the old or the new run), then exit with
/// 128 + the signal's number, as the default action's shells report it. SIGKILL cannot be
/// caught: its leftovers are removed by the next run into the same folder.
fn on_signals_remove_staging() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            std::thread::spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    aneumesh_io::abandon_staged();
                    std::process::exit(128 + sig);
                }
            });
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    let (request, common) = match &cli.command {
        Command::Cohort(a) => return cohort::run(a),
        Command::Boolean(_) | Command::Cut(_) => return boolean::run(&cli.command),
        Command::Preview(a) => return preview(a),
        c => args::request(c)?,
    };
    // Before the computation: a foreign or unwritable --out fails at once.
    let out = aneumesh::OutDir::prepare(&common.out)?;
    let built = aneumesh::build(&request)?;
    let report = built.into_write_to(out)?;
    if common.verbose {
        summary::print(&report, &common.out);
    }
    Ok(())
}

/// `aneumesh preview CASE_DIR`: preview.png from a finished case's report.json and STL
/// surfaces.
fn preview(a: &args::PreviewArgs) -> Result<(), Error> {
    if a.width < 64 || a.height < 64 || a.width > 8192 || a.height > 8192 {
        return Err(Error::Input(format!(
            "size = {}x{}: give a width and height between 64 and 8192 pixels",
            a.width, a.height
        )));
    }
    let dir = &a.case_dir;
    let path = dir.join("report.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::Input(format!("case_dir = {}: cannot read report.json: {e}", dir.display())))?;
    let report: aneumesh::Report =
        serde_json::from_str(&text).map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
    let mut surfaces = Vec::new();
    for r in &report.regions {
        let stl = r.files.iter().find(|f| f.ends_with(".stl")).ok_or_else(|| {
            Error::Input(format!(
                "case_dir = {}: region {} has no STL surface to render; rerun the case with --formats stl (or add stl)",
                dir.display(),
                r.region
            ))
        })?;
        let file = dir.join(stl);
        let bytes = std::fs::read(&file).map_err(|e| Error::Input(format!("{}: {e}", file.display())))?;
        let mesh = aneumesh_io::read::read_stl(&bytes).map_err(|e| Error::Input(format!("{}: {e}", file.display())))?;
        surfaces.push((r.region.as_str(), mesh));
    }
    if surfaces.is_empty() {
        return Err(Error::Input(format!("case_dir = {}: report.json lists no regions", dir.display())));
    }
    let default_title = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let meshes: Vec<(&str, &aneumesh::TriMesh)> = surfaces.iter().map(|(r, m)| (*r, m)).collect();
    let png = aneumesh::preview::render_meshes(
        a.title.as_deref().unwrap_or(&default_title),
        &report,
        &meshes,
        (a.width, a.height),
    );
    let mut out = aneumesh_io::OutputSet::new();
    out.add("preview.png", png);
    out.commit(dir).map_err(|e| Error::Io(format!("writing {}: {e}", dir.display())))?;
    Ok(())
}

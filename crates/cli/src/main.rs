//! `aneumesh`: the command-line front end of the `aneumesh` library. It parses arguments, reads
//! input files, calls the library, writes the files through its atomic writer, and maps errors
//! to exit codes (2 bad input, 1 geometry that cannot be built or files that cannot be
//! written). Nothing is written unless the whole run succeeded.

mod args;
mod boolean;
mod cohort;
mod summary;

use aneumesh::Error;
use args::{Cli, Command};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(match e {
                Error::Input(_) => 2,
                Error::Geometry(_) | Error::Io(_) => 1,
            })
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
    let built = aneumesh::build(&request)?;
    let report = built.into_write(&common.out)?;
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

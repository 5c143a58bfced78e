//! `aneumesh cohort`: a population of models from one spec, in parallel, optionally one shard
//! of it, each case in its own folder with the exact command that rebuilds it, a manifest of
//! all cases for pandas, and a contact sheet of their previews.
//!
//! Each case is the library's typed request of an ordinary single run
//! (`aneumesh::cohort::request`); its `command.txt` is that request's `to_argv`, which the
//! CLI's tests check parses back to the same request, so it rebuilds the case byte for byte.

use crate::args::{CohortArgs, MergeArgs};
use aneumesh::cohort::CohortRequest;
use aneumesh::Error as Failure;
use aneumesh_cohort::Row;
use aneumesh_io::OutputSet;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Shell quoting for command.txt (arguments with spaces or quotes survive copy and paste).
fn shell_line(argv: &[String]) -> String {
    argv.iter()
        .map(|s| {
            if s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./,=:+".contains(c)) {
                s.clone()
            } else {
                format!("'{}'", s.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

struct Done {
    row: Row,
    preview: Option<Vec<u8>>,
}

fn run_case(case: &CohortRequest, out: &Path) -> Done {
    let dir = out.join(&case.id);
    let fail = |reason: String| Done {
        row: Row {
            id: case.id.clone(),
            index: case.index,
            status: "failed".into(),
            reason,
            params: case.params.clone(),
            values: Vec::new(),
            path: String::new(),
        },
        preview: None,
    };
    // The cohort's pool runs the cases; each case runs on the worker that took it.
    let mut built = match aneumesh::build_here(&case.request) {
        Ok(b) => b,
        Err(e) => return fail(e.to_string()),
    };
    let mut params = serde_json::Map::new();
    for (k, v) in &case.params {
        params.insert(k.clone(), json!(v));
    }
    built.add_file(
        "params.json",
        (serde_json::to_string_pretty(&Value::Object(params)).unwrap_or_default() + "\n").into_bytes(),
    );
    // Recorded with the folder relative to the cohort folder, so the record is the same whether
    // the cohort ran whole or sharded, here or on a cluster node.
    let mut argv = vec!["aneumesh".to_string()];
    argv.extend(case.request.to_argv());
    argv.extend(["--out".to_string(), case.id.clone()]);
    let command = format!(
        "# Rebuilds this case byte for byte; run it from the cohort folder (this folder's parent).\n{}\n",
        shell_line(&argv)
    );
    built.add_file("command.txt", command.into_bytes());
    let preview_png = built.files().into_iter().find(|(n, _)| n == "preview.png").map(|(_, b)| b.to_vec());
    let report = match built.into_write(&dir) {
        Ok(r) => r,
        Err(e) => return fail(e.to_string()),
    };
    Done {
        row: Row {
            id: case.id.clone(),
            index: case.index,
            status: "ok".into(),
            reason: String::new(),
            params: case.params.clone(),
            values: report.manifest_values(),
            path: case.id.clone(),
        },
        preview: preview_png,
    }
}

pub fn run(a: &CohortArgs) -> Result<(), Failure> {
    if let Some(crate::args::CohortAction::Merge(m)) = &a.action {
        return merge(m);
    }
    let spec_path = a
        .spec
        .as_ref()
        .ok_or_else(|| Failure::Input("spec: give --spec FILE (or use `aneumesh cohort merge`)".into()))?;
    let loaded = aneumesh::cohort::load(spec_path)?;
    let (spec, table) = (&loaded.spec, &loaded.table);
    let all = aneumesh_cohort::cases(spec, table.as_deref())
        .map_err(|e| Failure::Input(format!("spec = {}: {e}", spec_path.display())))?;
    let shard = match &a.shard {
        Some(s) => Some(aneumesh_cohort::parse_shard(s).map_err(|e| Failure::Input(format!("shard = {s}: {e}")))?),
        None => {
            aneumesh_cohort::shard_from_env(&|k| std::env::var(k).ok()).map_err(|e| Failure::Input(e.to_string()))?
        }
    };
    let selected = match &shard {
        Some(s) => aneumesh_cohort::shard_cases(&all, s),
        None => all.clone(),
    };
    let preview = a.preview || spec.outputs.preview;
    let requests = selected
        .iter()
        .map(|c| aneumesh::cohort::request(&loaded, c, preview))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.prefixed(&format!("spec = {}", spec_path.display())))?;
    let done = run_all(&requests, a)?;
    let suffix = shard.as_ref().map(|s| format!(".shard-{}-of-{}", s.k, s.n)).unwrap_or_default();
    // What shards must agree on to be merged: the tool, the spec's content (not its path,
    // which differs between cluster nodes) and the cohort's size.
    let meta = json!({
        "tool": "aneumesh",
        "version": env!("CARGO_PKG_VERSION"),
        "spec_hash": aneumesh_cohort::spec_hash(spec, table.as_deref()),
        "count": all.len(),
        "shard": shard.as_ref().map(|s| json!({"k": s.k, "n": s.n})),
    });
    let rows: Vec<Row> = done.iter().map(|d| d.row.clone()).collect();
    let mut out = OutputSet::new();
    out.add(&format!("manifest{suffix}.json"), aneumesh_cohort::manifest_json(&rows, &meta).into_bytes());
    out.add(&format!("manifest{suffix}.csv"), aneumesh_cohort::manifest_csv(&rows).into_bytes());
    if preview {
        if let Some(sheet) = contact_sheet(&done) {
            out.add(&format!("contact_sheet{suffix}.png"), sheet);
        }
    }
    out.commit(&a.out).map_err(|e| Failure::Io(format!("writing {}: {e}", a.out.display())))?;
    if a.verbose {
        let failed = rows.iter().filter(|r| r.status != "ok").count();
        eprintln!(
            "aneumesh cohort: {} cases, {} ok, {failed} failed, manifest in {}",
            rows.len(),
            rows.len() - failed,
            a.out.display()
        );
    }
    Ok(())
}

/// Runs every case on a pool of the cohort's thread count, with a progress bar on a terminal
/// (lines with `--verbose` otherwise).
fn run_all(requests: &[CohortRequest], a: &CohortArgs) -> Result<Vec<Done>, Failure> {
    let pool = aneumesh::thread_pool(a.threads)?;
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(requests.len() as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases {elapsed_precise} (eta {eta})")
        {
            b.set_style(style);
        }
        b
    });
    let counter = std::sync::atomic::AtomicUsize::new(0);
    let total = requests.len();
    let done: Vec<Done> = pool.install(|| {
        requests
            .par_iter()
            .map(|c| {
                let d = run_case(c, &a.out);
                let k = counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                match &bar {
                    Some(b) => b.inc(1),
                    None if a.verbose => eprintln!("aneumesh cohort: {k}/{total} {} {}", c.id, d.row.status),
                    None => {}
                }
                d
            })
            .collect()
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(done)
}

/// The contact sheet of the cases' previews, if any has one. Each case kept its preview as the
/// PNG it wrote rather than as pixels: compressed it is some 50 times smaller than the
/// 1200 x 600 image, so a cohort of thousands holds its previews in megabytes, and decoding one
/// again for the sheet costs about 10 ms.
fn contact_sheet(done: &[Done]) -> Option<Vec<u8>> {
    let thumbs: Vec<(String, aneumesh_render::Image)> = done
        .iter()
        .filter_map(|d| {
            d.preview
                .as_ref()
                .and_then(|png| aneumesh_render::Image::from_png(png).ok())
                .map(|img| (d.row.id.clone(), img))
        })
        .collect();
    (!thumbs.is_empty()).then(|| aneumesh_render::contact_sheet(&thumbs, 8, 240, 120).to_png())
}

fn merge(m: &MergeArgs) -> Result<(), Failure> {
    let mut files: Vec<PathBuf> = m.manifests.clone();
    if files.is_empty() {
        let rd = std::fs::read_dir(&m.out).map_err(|e| Failure::Input(format!("out = {}: {e}", m.out.display())))?;
        files = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("manifest.shard-") && n.ends_with(".json"))
            })
            .collect();
        files.sort();
    }
    if files.is_empty() {
        return Err(Failure::Input(format!("out = {}: no manifest.shard-*.json to merge", m.out.display())));
    }
    let mut parsed = Vec::new();
    for f in &files {
        let t = std::fs::read_to_string(f).map_err(|e| Failure::Input(format!("{}: {e}", f.display())))?;
        parsed.push(
            aneumesh_cohort::parse_manifest_json(&t).map_err(|e| Failure::Input(format!("{}: {e}", f.display())))?,
        );
    }
    let (meta, rows) = aneumesh_cohort::merge(&parsed).map_err(|e| Failure::Input(e.to_string()))?;
    let mut out = OutputSet::new();
    out.add("manifest.json", aneumesh_cohort::manifest_json(&rows, &meta).into_bytes());
    out.add("manifest.csv", aneumesh_cohort::manifest_csv(&rows).into_bytes());
    out.commit(&m.out).map_err(|e| Failure::Geometry(format!("writing {}: {e}", m.out.display())))?;
    Ok(())
}

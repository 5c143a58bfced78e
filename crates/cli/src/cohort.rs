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
    /// Why the case failed, with its kind (for the cohort's exit code).
    error: Option<Failure>,
}

/// Whether `dir` is a case folder of an earlier cohort run: a run of aneumesh with the
/// `params.json` and `command.txt` a cohort adds to each case.
fn is_case_folder(dir: &Path) -> bool {
    ["report.json", "params.json", "command.txt"].iter().all(|f| dir.join(f).is_file())
}

/// Removes the folder of a case that an earlier run wrote, if it is that (never a folder
/// aneumesh did not write). Best effort.
fn remove_case_folder(dir: &Path) {
    if is_case_folder(dir) {
        let _ = aneumesh_io::remove_run(dir);
    }
}

fn run_case(case: &CohortRequest, out: &Path) -> Done {
    let dir = out.join(&case.id);
    let fail = |e: Failure| {
        // A case that fails leaves no folder, also on a rerun over an earlier success.
        remove_case_folder(&dir);
        Done {
            row: Row {
                id: case.id.clone(),
                index: case.index,
                status: "failed".into(),
                reason: e.to_string(),
                params: case.params.clone(),
                values: Vec::new(),
                path: String::new(),
            },
            preview: None,
            error: Some(e),
        }
    };
    // The cohort's pool runs the cases; each case runs on the worker that took it.
    let mut built = match aneumesh::build_here(&case.request) {
        Ok(b) => b,
        Err(e) => return fail(e),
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
        Err(e) => return fail(e),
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
        error: None,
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
    let ids: std::collections::BTreeSet<&str> = selected.iter().map(|c| c.id.as_str()).collect();
    // Bad thread counts are refused before the cohort folder is touched.
    let pool = aneumesh::thread_pool(a.threads)?;
    prepare_root(&a.out, shard.as_ref(), &ids)?;
    let requests = selected
        .iter()
        .map(|c| aneumesh::cohort::request(&loaded, c, preview))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.prefixed(&format!("spec = {}", spec_path.display())))?;
    let done = run_all(&requests, a, &pool)?;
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
    let failed: Vec<&Done> = done.iter().filter(|d| d.error.is_some()).collect();
    if a.verbose {
        eprintln!(
            "aneumesh cohort: {} cases, {} ok, {} failed, manifest in {}",
            rows.len(),
            rows.len() - failed.len(),
            failed.len(),
            a.out.display()
        );
    }
    match failed.first().and_then(|d| d.error.as_ref().map(|e| (d, e))) {
        None => Ok(()),
        Some((first, e)) => {
            let msg = format!(
                "cohort: {} of {} cases failed (first: {}: {}); {}manifest{suffix}.json lists every reason",
                failed.len(),
                rows.len(),
                first.row.id,
                e.message(),
                dir_prefix(&a.out)
            );
            let kinds = |f: fn(&Failure) -> bool| failed.iter().all(|d| d.error.as_ref().is_some_and(f));
            Err(if kinds(|e| matches!(e, Failure::Input(_))) {
                Failure::Input(msg)
            } else if kinds(|e| matches!(e, Failure::Io(_))) {
                Failure::Io(msg)
            } else {
                Failure::Geometry(msg)
            })
        }
    }
}

/// `dir/` as shown before a file name in messages.
fn dir_prefix(dir: &Path) -> String {
    format!("{}/", dir.display())
}

/// Before any case runs: the cohort folder is created and must be writable (an unwritable
/// `--out` fails at once, exit 3); leftovers of killed case writers in it are removed; and the
/// case folders of an earlier run that this run will not write are removed, so the folder holds
/// exactly this run's cases. Unsharded, that is every earlier case folder whose id is not a
/// case of this run (and the earlier shards' manifests, which this run's manifest replaces);
/// as shard K/N, only the cases listed in this shard's earlier manifest, so shards running
/// into one folder at the same time never touch each other's cases. Only folders that are
/// cases written by aneumesh are removed.
fn prepare_root(
    out: &Path,
    shard: Option<&aneumesh_cohort::Shard>,
    ids: &std::collections::BTreeSet<&str>,
) -> Result<(), Failure> {
    let io = |e: std::io::Error| Failure::Io(format!("out = {}: {e}", out.display()));
    std::fs::create_dir_all(out).map_err(io)?;
    let probe = out.join(format!(".aneumesh-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(io)?;
    let _ = std::fs::remove_file(&probe);
    aneumesh_io::clean_stale_in(out);
    let plain = |p: &str| !p.is_empty() && p != "." && p != ".." && !p.contains(['/', '\\']);
    match shard {
        Some(s) => {
            let old = out.join(format!("manifest.shard-{}-of-{}.json", s.k, s.n));
            let Ok(text) = std::fs::read_to_string(&old) else { return Ok(()) };
            let Ok((_, rows)) = aneumesh_cohort::parse_manifest_json(&text) else { return Ok(()) };
            for r in rows {
                if plain(&r.path) && !ids.contains(r.path.as_str()) {
                    remove_case_folder(&out.join(&r.path));
                }
            }
        }
        None => {
            let Ok(rd) = std::fs::read_dir(out) else { return Ok(()) };
            for e in rd.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                let stale_shard_file = ["manifest.shard-", "contact_sheet.shard-"].iter().any(|p| name.starts_with(p))
                    && [".json", ".csv", ".png"].iter().any(|x| name.ends_with(x));
                if stale_shard_file && e.file_type().is_ok_and(|t| t.is_file()) {
                    let _ = std::fs::remove_file(e.path());
                } else if e.file_type().is_ok_and(|t| t.is_dir()) && !ids.contains(name.as_str()) {
                    remove_case_folder(&e.path());
                }
            }
        }
    }
    Ok(())
}

/// Runs every case on a pool of the cohort's thread count, with a progress bar on a terminal
/// (lines with `--verbose` otherwise).
fn run_all(requests: &[CohortRequest], a: &CohortArgs, pool: &rayon::ThreadPool) -> Result<Vec<Done>, Failure> {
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
    let (meta, rows) = aneumesh_cohort::merge(&parsed).map_err(|e| Failure::Input(format!("cohort merge: {e}")))?;
    if !m.allow_missing {
        if let Some(Value::Array(missing)) = meta.get("missing") {
            let shown: Vec<String> = missing.iter().take(10).map(|v| v.to_string()).collect();
            let more = if missing.len() > 10 { format!(" and {} more", missing.len() - 10) } else { String::new() };
            return Err(Failure::Input(format!(
                "cohort merge: {} of {} cases are in none of the {} manifests merged (indices {}{more}); run the \
                 missing shards first, or pass --allow-missing to merge what there is (meta.missing lists them)",
                missing.len(),
                meta.get("count").cloned().unwrap_or(Value::Null),
                parsed.len(),
                shown.join(", ")
            )));
        }
        let absent: Vec<&str> = rows
            .iter()
            .filter(|r| r.status == "ok" && !m.out.join(&r.path).join("report.json").is_file())
            .map(|r| r.id.as_str())
            .collect();
        if !absent.is_empty() {
            let shown: Vec<&str> = absent.iter().take(10).copied().collect();
            let more = if absent.len() > 10 { format!(" and {} more", absent.len() - 10) } else { String::new() };
            return Err(Failure::Input(format!(
                "cohort merge: {} case(s) listed as ok have no folder with a report.json in {} ({}{more}); rerun their \
                 shards, or pass --allow-missing to merge the manifests anyway",
                absent.len(),
                m.out.display(),
                shown.join(", ")
            )));
        }
    }
    let mut out = OutputSet::new();
    out.add("manifest.json", aneumesh_cohort::manifest_json(&rows, &meta).into_bytes());
    out.add("manifest.csv", aneumesh_cohort::manifest_csv(&rows).into_bytes());
    out.commit(&m.out).map_err(|e| Failure::Io(format!("writing {}: {e}", m.out.display())))?;
    Ok(())
}

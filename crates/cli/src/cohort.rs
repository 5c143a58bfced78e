//! `aneumesh cohort`: a population of models from one spec, in parallel, optionally one shard
//! of it, each case in its own folder with the exact command that rebuilds it, a manifest of
//! all cases for pandas, and a contact sheet of their previews.
//!
//! Each case is run by turning it into the argument vector of an ordinary single run
//! (`aneumesh idealized --length ... --out DIR`) and parsing that with the same parser, so a
//! case folder's `command.txt` reproduces its files byte for byte by construction.

use crate::args::{Cli, CohortArgs, Command, MergeArgs};
use crate::{config, interp, produce, Failure};
use aneumesh_cohort::{Case as CohortCase, Row, Spec};
use aneumesh_core::Tolerances;
use aneumesh_io::OutputSet;
use clap::Parser;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The argument vector of a single run reproducing `case`.
fn case_argv(spec: &Spec, spec_dir: &Path, case: &CohortCase, dir: &Path, preview: bool) -> Vec<String> {
    let o = &spec.outputs;
    let mut a: Vec<String> = vec!["aneumesh".into()];
    fn push(a: &mut Vec<String>, k: &str, v: String) {
        a.push(k.into());
        a.push(v);
    }
    match spec.mode.as_str() {
        "patient" => {
            let base = spec.base.as_ref().expect("patient specs have a base (checked by parse_spec)");
            let abs = |p: &str| {
                let p = spec_dir.join(p);
                std::fs::canonicalize(&p).unwrap_or(p).display().to_string()
            };
            a.push("patient".into());
            push(&mut a, "--centerline", abs(&base.centerline));
            push(&mut a, "--wall-area", abs(&base.wall_area));
            push(&mut a, "--lumen-area", abs(&base.lumen_area));
            push(&mut a, "--normal", base.normal.as_str().to_string());
            for (k, v) in &case.params {
                let flag = match k.as_str() {
                    "wall_thickness" => "--wall-thickness",
                    "wall_area_scale" => "--wall-area-scale",
                    "lumen_area_scale" => "--lumen-area-scale",
                    "smooth" => "--smooth",
                    _ => continue,
                };
                push(&mut a, flag, if k == "smooth" { format!("{}", v.round() as i64) } else { format!("{v}") });
            }
        }
        _ => {
            a.push("idealized".into());
            for (k, v) in &case.params {
                push(&mut a, &format!("--{k}"), format!("{v}"));
            }
            push(&mut a, "--regions", o.regions.as_str().to_string());
        }
    }
    push(&mut a, "--formats", o.formats.join(","));
    if let Some(v) = &o.volume {
        push(&mut a, "--volume", v.as_str().to_string());
    }
    if o.binary {
        a.push("--binary".into());
    }
    if let Some(w) = o.wall_layers {
        push(&mut a, "--wall-layers", w.to_string());
    }
    if let Some(h) = o.edge_length {
        push(&mut a, "--edge-length", format!("{h}"));
    }
    if let Some(n) = o.segments {
        push(&mut a, "--segments", n.to_string());
    }
    if preview {
        a.push("--preview".into());
        push(&mut a, "--preview-title", case.id.clone());
    }
    // One thread per case: the cohort is parallel over cases, and the files do not depend on it.
    push(&mut a, "--threads", "1".into());
    push(&mut a, "--out", dir.display().to_string());
    a
}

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

fn run_case(spec: &Spec, spec_dir: &Path, case: &CohortCase, out: &Path, preview: bool) -> Done {
    let dir = out.join(&case.id);
    let argv = case_argv(spec, spec_dir, case, &dir, preview);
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
    let cli = match Cli::try_parse_from(&argv) {
        Ok(c) => c,
        Err(e) => return fail(format!("arguments: {}", e.to_string().lines().next().unwrap_or(""))),
    };
    let tol = Tolerances::default();
    let t0 = Instant::now();
    let built = match &cli.command {
        Command::Idealized(a) => config::idealized_case(a, interp(a.common.interp)).map(|c| (c, &a.common)),
        Command::Patient(a) => config::patient_case(a, interp(a.common.interp), &tol).map(|c| (c, &a.common)),
        _ => unreachable!("cohorts build idealized or patient cases"),
    };
    let (mut c, common) = match built {
        Ok(x) => x,
        Err(Failure::Input(m)) | Err(Failure::Geometry(m)) => return fail(m),
    };
    if let Err(Failure::Input(m)) | Err(Failure::Geometry(m)) = crate::apply_extensions(&mut c, common) {
        return fail(m);
    }
    let produced = match produce(&c, common, &tol, t0, t0.elapsed()) {
        Ok(p) => p,
        Err(Failure::Input(m)) | Err(Failure::Geometry(m)) => return fail(m),
    };
    let mut files = produced.out;
    let mut params = serde_json::Map::new();
    for (k, v) in &case.params {
        params.insert(k.clone(), json!(v));
    }
    files.add("params.json", (serde_json::to_string_pretty(&Value::Object(params)).unwrap() + "\n").into_bytes());
    // Recorded with the folder relative to the cohort folder, so the record is the same whether
    // the cohort ran whole or sharded, here or on a cluster node.
    let mut recorded = argv.clone();
    *recorded.last_mut().unwrap() = case.id.clone();
    let command = format!(
        "# Rebuilds this case byte for byte; run it from the cohort folder (this folder's parent).\n{}\n",
        shell_line(&recorded)
    );
    files.add("command.txt", command.into_bytes());
    let preview_png = files.get("preview.png").map(|b| b.to_vec());
    if let Err(e) = files.commit(&dir) {
        return fail(format!("writing {}: {e}", dir.display()));
    }
    Done {
        row: Row {
            id: case.id.clone(),
            index: case.index,
            status: "ok".into(),
            reason: String::new(),
            params: case.params.clone(),
            values: manifest_values(&produced.report),
            path: case.id.clone(),
        },
        preview: preview_png,
    }
}

/// The flat per-case figures of the manifest, from the case's report.
fn manifest_values(r: &Value) -> Vec<(String, Value)> {
    let mut v = Vec::new();
    for k in ["d_max", "l_aaa", "d_pn", "d_dn", "beta", "gamma", "chi"] {
        v.push((k.to_string(), r["descriptors"][k].clone()));
    }
    v.push(("total_volume".into(), r["total_volume"].clone()));
    for reg in r["regions"].as_array().cloned().unwrap_or_default() {
        let name = reg["region"].as_str().unwrap_or("").to_string();
        v.push((format!("volume_{name}"), reg["volume"].clone()));
        v.push((format!("triangles_{name}"), reg["triangles"].clone()));
    }
    let vm = &r["volume_mesh"];
    if !vm.is_null() {
        v.push(("nodes".into(), vm["nodes"].clone()));
        v.push(("cells".into(), vm["cells"].clone()));
        let mins = |key: &str| {
            vm["regions"].as_array().into_iter().flatten().filter_map(|x| x[key].as_f64()).fold(f64::INFINITY, f64::min)
        };
        let md = mins("min_dihedral_deg");
        let rr = mins("min_radius_ratio");
        v.push(("min_dihedral_deg".into(), if md.is_finite() { json!(md) } else { Value::Null }));
        v.push(("min_radius_ratio".into(), if rr.is_finite() { json!(rr) } else { Value::Null }));
    }
    v
}

pub fn run(a: &CohortArgs) -> Result<(), Failure> {
    if let Some(crate::args::CohortAction::Merge(m)) = &a.action {
        return merge(m);
    }
    let spec_path = a
        .spec
        .as_ref()
        .ok_or_else(|| Failure::Input("spec: give --spec FILE (or use `aneumesh cohort merge`)".into()))?;
    let text = std::fs::read_to_string(spec_path)
        .map_err(|e| Failure::Input(format!("spec = {}: cannot be read: {e}", spec_path.display())))?;
    let spec = aneumesh_cohort::parse_spec(&text)
        .map_err(|e| Failure::Input(format!("spec = {}: {e}", spec_path.display())))?;
    let spec_dir = spec_path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    let table = match spec.table.as_deref() {
        Some(t) => {
            let p = spec_dir.join(t);
            Some(
                std::fs::read_to_string(&p)
                    .map_err(|e| Failure::Input(format!("table = {}: cannot be read: {e}", p.display())))?,
            )
        }
        None => None,
    };
    let all = aneumesh_cohort::cases(&spec, table.as_deref())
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
    let pool = crate::thread_pool(a.threads)?;
    let preview = a.preview || spec.outputs.preview;
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(selected.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases {elapsed_precise} (eta {eta})")
                .unwrap(),
        );
        Some(b)
    } else {
        None
    };
    let counter = std::sync::atomic::AtomicUsize::new(0);
    let total = selected.len();
    let done: Vec<Done> = pool.install(|| {
        selected
            .par_iter()
            .map(|c| {
                let d = run_case(&spec, &spec_dir, c, &a.out, preview);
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
    let suffix = shard.as_ref().map(|s| format!(".shard-{}-of-{}", s.k, s.n)).unwrap_or_default();
    // What shards must agree on to be merged: the tool, the spec's content (not its path,
    // which differs between cluster nodes) and the cohort's size.
    let meta = json!({
        "tool": "aneumesh",
        "version": env!("CARGO_PKG_VERSION"),
        "spec_hash": aneumesh_cohort::spec_hash(&spec, table.as_deref()),
        "count": all.len(),
        "shard": shard.as_ref().map(|s| json!({"k": s.k, "n": s.n})),
    });
    let rows: Vec<Row> = done.iter().map(|d| d.row.clone()).collect();
    let mut out = OutputSet::new();
    out.add(&format!("manifest{suffix}.json"), aneumesh_cohort::manifest_json(&rows, &meta).into_bytes());
    out.add(&format!("manifest{suffix}.csv"), aneumesh_cohort::manifest_csv(&rows).into_bytes());
    if preview {
        // Each case kept its preview as the PNG it wrote rather than as pixels: compressed it is
        // some 50 times smaller than the 1200 x 600 image, so a cohort of thousands holds its
        // previews in megabytes, and decoding one again for the sheet costs about 10 ms.
        let thumbs: Vec<(String, aneumesh_render::Image)> = done
            .iter()
            .filter_map(|d| {
                d.preview
                    .as_ref()
                    .and_then(|png| aneumesh_render::Image::from_png(png).ok())
                    .map(|img| (d.row.id.clone(), img))
            })
            .collect();
        if !thumbs.is_empty() {
            let sheet = aneumesh_render::contact_sheet(&thumbs, 8, 240, 120);
            out.add(&format!("contact_sheet{suffix}.png"), sheet.to_png());
        }
    }
    out.commit(&a.out).map_err(|e| Failure::Geometry(format!("writing {}: {e}", a.out.display())))?;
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

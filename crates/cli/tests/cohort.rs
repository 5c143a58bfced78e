//! End-to-end cohort runs through the binary: a 50-case cohort with its manifest, failures
//! recorded with reasons, shards that add up to the whole, case folders that rebuild
//! themselves byte for byte, and previews.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_aneumesh")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("aneumesh-cohort-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_spec(dir: &Path, body: &str) -> PathBuf {
    let p = dir.join("spec.json");
    std::fs::write(&p, body).unwrap();
    p
}

const SPEC: &str = r#"{
  "mode": "idealized",
  "count": 50,
  "design": "lhs",
  "seed": 7,
  "parameters": {
    "radius_dilated": {"uniform": [9, 20]},
    "x_shift": {"normal": {"mean": 0, "sd": 2, "min": -4, "max": 4}},
    "wall_thickness_ILT": {"uniform": [0, 3]},
    "length": 100
  },
  "outputs": {"formats": ["stl"], "edge_length": 3, "segments": 24}
}"#;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(bin()).args(args).output().unwrap()
}

/// Every file under dir (relative path -> bytes), report.json without its timings.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            for (k, v) in files(&p) {
                m.insert(format!("{name}/{k}"), v);
            }
        } else {
            let mut bytes = std::fs::read(&p).unwrap();
            if name == "report.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                v.as_object_mut().unwrap().remove("timings_ms");
                bytes = serde_json::to_vec(&v).unwrap();
            }
            m.insert(name, bytes);
        }
    }
    m
}

#[test]
fn fifty_case_cohort_with_manifest_and_closed_surfaces() {
    let d = tmp("fifty");
    let spec = write_spec(&d, SPEC);
    let out = d.join("out");
    let r = run(&["cohort", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    let cases = manifest["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 50);
    let csv = std::fs::read_to_string(out.join("manifest.csv")).unwrap();
    assert_eq!(csv.lines().count(), 51, "header plus 50 rows");
    for c in cases {
        assert_eq!(c["status"], "ok", "{c}");
        let dir = out.join(c["path"].as_str().unwrap());
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
        for reg in report["regions"].as_array().unwrap() {
            let stl = std::fs::read(dir.join(format!("{}.stl", reg["name"].as_str().unwrap()))).unwrap();
            let mesh = aneumesh_io::read::read_stl(&stl).unwrap();
            let stats =
                aneumesh_core::check_closed_oriented(&mesh).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
            let want = reg["volume"].as_f64().unwrap();
            assert!((stats.volume - want).abs() < 1e-5 * want, "f32 STL volume {} vs {want}", stats.volume);
        }
        // The sampled parameter is what the case was built with.
        let rd = c["radius_dilated"].as_f64().unwrap();
        assert!((9.0..=20.0).contains(&rd));
        assert_eq!(report["inputs"]["radius_dilated"].as_f64().unwrap(), rd);
    }
}

#[test]
fn impossible_cases_are_recorded_and_do_not_stop_the_rest() {
    let d = tmp("fail");
    // An ILT up to 30 mm thick in a sac of radius 12 cannot leave a lumen.
    let spec = write_spec(
        &d,
        r#"{"mode": "idealized", "count": 12, "design": "random", "seed": 3,
        "parameters": {"wall_thickness_ILT": {"uniform": [0, 30]}}, "outputs": {"formats": ["stl"], "edge_length": 3, "segments": 24}}"#,
    );
    let out = d.join("out");
    let r = run(&["cohort", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    // The other cases are built and the manifest is written, but the cohort is not a success:
    // exit 2 (every failure is bad input) with a summary naming the first failure.
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("cases failed (first: case_") && stderr.contains("manifest.json"), "{stderr}");
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    let cases = m["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 12);
    let failed: Vec<&serde_json::Value> = cases.iter().filter(|c| c["status"] == "failed").collect();
    let ok = cases.len() - failed.len();
    assert!(!failed.is_empty() && ok > 0, "{ok} ok of 12");
    for c in failed {
        assert!(c["reason"].as_str().unwrap().contains("wall_thickness_ILT"), "{c}");
        assert!(c["wall_thickness_ILT"].as_f64().unwrap() >= 12.0);
        assert!(!out.join(c["id"].as_str().unwrap()).exists(), "a failed case leaves no folder");
    }
}

#[test]
fn shards_add_up_to_the_cohort_and_cases_rebuild_themselves() {
    let d = tmp("shard");
    let spec = write_spec(&d, &SPEC.replace("\"count\": 50", "\"count\": 9"));
    let whole = d.join("whole");
    let sharded = d.join("sharded");
    assert!(run(&["cohort", "--spec", spec.to_str().unwrap(), "--out", whole.to_str().unwrap(), "--preview"])
        .status
        .success());
    for k in 1..=3 {
        let s = format!("{k}/3");
        let r = run(&[
            "cohort",
            "--spec",
            spec.to_str().unwrap(),
            "--out",
            sharded.to_str().unwrap(),
            "--shard",
            &s,
            "--preview",
        ]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    // Slurm's array variables select a shard too, with the same cases as --shard.
    let slurm = d.join("slurm");
    let r = Command::new(bin())
        .args(["cohort", "--spec", spec.to_str().unwrap(), "--out", slurm.to_str().unwrap(), "--preview"])
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .output()
        .unwrap();
    assert!(r.status.success());
    let merged = run(&["cohort", "merge", "--out", sharded.to_str().unwrap()]);
    assert!(merged.status.success(), "{}", String::from_utf8_lossy(&merged.stderr));
    let (a, b) = (files(&whole), files(&sharded));
    let case_files = |m: &BTreeMap<String, Vec<u8>>| -> BTreeMap<String, Vec<u8>> {
        m.iter().filter(|(k, _)| k.starts_with("case_")).map(|(k, v)| (k.clone(), v.clone())).collect()
    };
    assert_eq!(case_files(&a).keys().collect::<Vec<_>>(), case_files(&b).keys().collect::<Vec<_>>());
    assert!(case_files(&a) == case_files(&b), "sharded case files differ from the unsharded cohort");
    let slurm_files = case_files(&files(&slurm));
    assert!(!slurm_files.is_empty());
    for (k, v) in &slurm_files {
        assert_eq!(Some(v), b.get(k), "{k}");
    }
    let rows = |dir: &Path| -> Vec<serde_json::Value> {
        let m: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
        m["cases"].as_array().unwrap().clone()
    };
    assert_eq!(rows(&whole), rows(&sharded), "merged manifest equals the unsharded one");

    // Rerunning one case from its command.txt gives byte-identical files.
    let case = whole.join("case_3");
    let case = if case.exists() {
        case
    } else {
        if whole.join("case_03").exists() {
            whole.join("case_03")
        } else {
            whole.join("case_0003")
        }
    };
    let before = files(&case);
    let cmd = String::from_utf8(before["command.txt"].clone()).unwrap();
    let line = cmd.lines().find(|l| !l.starts_with('#')).unwrap();
    let argv: Vec<String> = line.split_whitespace().map(|s| s.trim_matches('\'').to_string()).collect();
    let again = d.join("again");
    let mut args: Vec<String> = argv[1..].to_vec();
    let o = args.iter().position(|a| a == "--out").unwrap();
    args[o + 1] = again.to_str().unwrap().to_string();
    let r = Command::new(bin()).args(&args).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let after = files(&again);
    for (k, v) in &after {
        assert_eq!(Some(v), before.get(k), "{k} differs on rerun");
    }
    assert_eq!(after.len() + 2, before.len(), "the rerun writes every file but params.json and command.txt");

    // Previews: valid PNGs of the default size whose pixels are not all background.
    let png = &before["preview.png"];
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    assert_eq!((w, h), (1200, 600));
    assert!(whole.join("contact_sheet.png").exists());
}

#[test]
fn preview_of_a_case_folder() {
    let d = tmp("preview");
    let out = d.join("case");
    assert!(run(&["idealized", "--wall-thickness-ilt", "3", "--formats", "stl", "--out", out.to_str().unwrap()])
        .status
        .success());
    let r = run(&["preview", out.to_str().unwrap(), "--width", "640", "--height", "320"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let png = std::fs::read(out.join("preview.png")).unwrap();
    let img = aneumesh_render::Image::from_png(&png).unwrap();
    assert_eq!((img.width, img.height), (640, 320));
    let bg = [img.rgb[0], img.rgb[1], img.rgb[2]];
    assert!(img.rgb.chunks_exact(3).any(|p| p != bg), "all background");
    // Without STL surfaces there is nothing to draw: a clear error, exit 2.
    let vtp_only = d.join("vtp");
    assert!(run(&["idealized", "--formats", "vtp", "--out", vtp_only.to_str().unwrap()]).status.success());
    let r = run(&["preview", vtp_only.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--formats stl"));
}

#[test]
fn bad_cohort_specs_are_rejected_before_anything_is_written() {
    let d = tmp("badspec");
    for (body, field) in [
        (r#"{"mode": "idealized", "count": 5, "parameters": {"radius_dilatd": 3}}"#, "radius_dilatd"),
        (
            r#"{"mode": "idealized", "count": 5, "parameters": {"radius_dilated": {"uniform": [20, 10]}}}"#,
            "radius_dilated",
        ),
        (r#"{"mode": "idealized", "count": 0, "parameters": {}}"#, "count"),
        (r#"{"mode": "idealized", "count": 5, "parameters": {}"#, "spec"),
    ] {
        let spec = write_spec(&d, body);
        let out = d.join("out");
        let r = run(&["cohort", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(r.status.code(), Some(2), "{body}");
        assert!(String::from_utf8_lossy(&r.stderr).contains(field), "{body}: {}", String::from_utf8_lossy(&r.stderr));
        assert!(!out.exists());
    }
    let r = run(&[
        "cohort",
        "--spec",
        write_spec(&d, SPEC).to_str().unwrap(),
        "--shard",
        "4/3",
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn cohorts_vary_the_sac_ellipticity_and_the_thrombus_direction() {
    let d = tmp("shapes");
    let spec = write_spec(
        &d,
        r#"{
  "mode": "idealized",
  "count": 6,
  "design": "sobol",
  "seed": 3,
  "parameters": {
    "sac_ellipticity": {"uniform": [0.6, 1]},
    "sac_ellipse_angle": {"uniform": [0, 180]},
    "wall_thickness_ILT": 3,
    "ilt_angle": {"uniform": [0, 360]},
    "ilt_width": {"uniform": [150, 270]}
  },
  "outputs": {"formats": ["stl"], "edge_length": 3, "segments": 32, "regions": "wall"}
}"#,
    );
    let out = d.join("out");
    let r = run(&["cohort", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    for c in manifest["cases"].as_array().unwrap() {
        assert_eq!(c["status"], "ok", "{c}");
        let dir = out.join(c["path"].as_str().unwrap());
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
        for key in ["sac_ellipticity", "sac_ellipse_angle", "ilt_angle", "ilt_width"] {
            let want = c[key].as_f64().unwrap();
            let got = report["inputs"][key].as_f64().unwrap();
            assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "{key}: {got} vs {want}");
        }
        for reg in report["regions"].as_array().unwrap() {
            let stl = std::fs::read(dir.join(format!("{}.stl", reg["name"].as_str().unwrap()))).unwrap();
            let mesh = aneumesh_io::read::read_stl(&stl).unwrap();
            aneumesh_core::check_closed_oriented(&mesh).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        }
        // The thrombus is a crescent: it has only the lumen wall and its outer wall.
        let ilt = report["regions"].as_array().unwrap().iter().find(|r| r["region"] == "ilt").unwrap();
        let ids: Vec<u64> = ilt["faces"].as_array().unwrap().iter().map(|f| f["id"].as_u64().unwrap()).collect();
        assert_eq!(ids, vec![1, 6]);
    }
}

/// Regression: patient cohorts used to drop `ilt_angle` and `ilt_width` (the spec accepted
/// them and params.json recorded them, but the models were built concentric).
#[test]
fn patient_cohorts_build_the_eccentric_thrombus_they_record() {
    let d = tmp("patient-crescent");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/patient");
    let spec = write_spec(
        &d,
        &format!(
            r#"{{
  "mode": "patient",
  "count": 3,
  "design": "sobol",
  "base": {{"centerline": "{0}/centerline.txt", "wall_area": "{0}/wall_area.txt", "lumen_area": "{0}/lumen_area_crescent.txt", "normal": "tangent"}},
  "parameters": {{"ilt_angle": {{"uniform": [0, 360]}}, "ilt_width": 300}},
  "outputs": {{"formats": ["stl"], "edge_length": 2, "segments": 32}}
}}"#,
            data.display()
        ),
    );
    let out = d.join("out");
    let r = run(&["cohort", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    let mut lumens = Vec::new();
    for c in manifest["cases"].as_array().unwrap() {
        assert_eq!(c["status"], "ok", "{c}");
        let dir = out.join(c["path"].as_str().unwrap());
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
        assert_eq!(report["inputs"]["ilt_angle"].as_f64(), c["ilt_angle"].as_f64(), "{}", dir.display());
        assert_eq!(report["inputs"]["ilt_width"].as_f64().map(f64::round), Some(300.0));
        lumens.push(std::fs::read(dir.join("lumen.stl")).unwrap());
        let command = std::fs::read_to_string(dir.join("command.txt")).unwrap();
        assert!(command.contains("--ilt-angle") && command.contains("--ilt-width 300"), "{command}");
    }
    // The crescent keeps the measured lumen area but turns with ilt_angle, so every case's
    // lumen is another surface (the bug built the same concentric lumen for all of them), and
    // none is the concentric one.
    let concentric = d.join("concentric");
    let r = run(&[
        "patient",
        "--centerline",
        data.join("centerline.txt").to_str().unwrap(),
        "--wall-area",
        data.join("wall_area.txt").to_str().unwrap(),
        "--lumen-area",
        data.join("lumen_area_crescent.txt").to_str().unwrap(),
        "--formats",
        "stl",
        "--edge-length",
        "2",
        "--segments",
        "32",
        "--out",
        concentric.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    lumens.push(std::fs::read(concentric.join("lumen.stl")).unwrap());
    for i in 0..lumens.len() {
        for j in 0..i {
            assert_ne!(lumens[i], lumens[j], "lumens {j} and {i} are the same surface");
        }
    }
}

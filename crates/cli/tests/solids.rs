//! `aneumesh sections` with named solids combined by expressions, through the binary: every
//! region closed, oriented and free of self-intersections; tags from provenance; conforming
//! interfaces; volumes equal to the layered loft's and to inclusion-exclusion; bad expressions
//! refused with exit 2 and no files.

use aneumesh_core::intersect::find_self_intersections;
use aneumesh_core::{check_closed_oriented, FaceTag, Region, TriMesh};
use glam::DVec3;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sample_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/sections/aneupy_makecut.json")
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("aneumesh-solids-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_aneumesh")).args(args).arg("--out").arg(out).output().unwrap()
}

/// Runs a sections config (a file path) and returns its report.
fn run_ok(config: &Path, extra: &[&str], out: &Path) -> Value {
    let mut args = vec!["sections", "--config", config.to_str().unwrap()];
    args.extend_from_slice(extra);
    let r = run(&args, out);
    assert!(r.status.success(), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap()
}

fn write_config(name: &str, json: &Value) -> PathBuf {
    let p = std::env::temp_dir().join(format!("aneumesh-solids-{}-{name}.json", std::process::id()));
    std::fs::write(&p, serde_json::to_string_pretty(json).unwrap()).unwrap();
    p
}

/// A region's OBJ file as a mesh whose face ids are the tags of its groups.
fn read_obj(path: &Path) -> TriMesh {
    let text = std::fs::read_to_string(path).unwrap();
    let names: Vec<(String, u32)> = (1..300).filter_map(|id| FaceTag::from_id(id).map(|t| (t.name(), id))).collect();
    let mut m = TriMesh::new();
    let mut face = 0;
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                let c: Vec<f64> = w.map(|x| x.parse().unwrap()).collect();
                m.positions.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("g") => {
                let n = w.next().unwrap();
                face = names.iter().find(|(name, _)| name == n).unwrap_or_else(|| panic!("unknown group {n}")).1;
            }
            Some("f") => {
                let t: Vec<u32> = w.map(|x| x.parse::<u32>().unwrap() - 1).collect();
                m.push_triangle([t[0], t[1], t[2]], face);
            }
            _ => {}
        }
    }
    m
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn region<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["regions"].as_array().unwrap().iter().find(|r| r["name"] == name).unwrap()
}

/// Every region file closed, oriented, free of self-intersections, with the report's volume;
/// returns the meshes by region name.
fn check_regions(report: &Value, out: &Path) -> Vec<(String, TriMesh)> {
    let mut meshes = Vec::new();
    for r in report["regions"].as_array().unwrap() {
        let name = r["name"].as_str().unwrap();
        let m = read_obj(&out.join(format!("{name}.obj")));
        check_closed_oriented(&m).unwrap_or_else(|e| panic!("{name}: {e}"));
        let hits = find_self_intersections(&m, 10);
        assert!(hits.is_empty(), "{name}: self-intersecting triangles {hits:?}");
        assert!(rel(m.signed_volume(), r["volume"].as_f64().unwrap()) < 1e-12, "{name}");
        assert_eq!(m.triangles.len() as u64, r["triangles"].as_u64().unwrap());
        meshes.push((name.to_string(), m));
    }
    meshes
}

fn tags(m: &TriMesh) -> BTreeSet<FaceTag> {
    m.face_id_set().into_iter().map(|id| FaceTag::from_id(id).unwrap()).collect()
}

/// The triangles of tag `tag` as oriented corner lists, rotated to start at the smallest corner
/// (exact bits), reversed when `flip`: two regions conform on an interface when these agree.
fn oriented(m: &TriMesh, tag: FaceTag, flip: bool) -> BTreeSet<[[u64; 3]; 3]> {
    let bits = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    m.triangles
        .iter()
        .zip(&m.face_ids)
        .filter(|(_, &f)| f == tag.id())
        .map(|(t, _)| {
            let mut c = t.map(|v| bits(m.positions[v as usize]));
            if flip {
                c.swap(1, 2);
            }
            let k = (0..3).min_by_key(|&i| c[i]).unwrap();
            [c[k], c[(k + 1) % 3], c[(k + 2) % 3]]
        })
        .collect()
}

#[test]
fn makecut_regions_are_valid_tagged_and_conforming() {
    let out = temp("makecut");
    let report = run_ok(&sample_path(), &["--formats", "obj,vtp"], &out);
    let meshes = check_regions(&report, &out);
    let names: Vec<&str> = meshes.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["lumen", "wall"]);
    let (lumen, wall) = (&meshes[0].1, &meshes[1].1);
    use FaceTag::*;
    assert_eq!(tags(lumen), BTreeSet::from([LumenWall, Inlet(Region::Lumen), Outlet(Region::Lumen)]));
    assert_eq!(tags(wall), BTreeSet::from([LumenWall, OuterWall, Inlet(Region::Wall), Outlet(Region::Wall)]));
    // The lumen wall is the same triangles in both regions, facing opposite ways, so the
    // vertices on it are identical (conforming interface).
    let a = oriented(lumen, LumenWall, false);
    let b = oriented(wall, LumenWall, true);
    assert!(
        a == b,
        "{} lumen_wall triangles in lumen, {} in wall, {} in both",
        a.len(),
        b.len(),
        a.intersection(&b).count()
    );
    assert!(!a.is_empty());
    // The lumen region is evaluated through the wall's boolean, which leaves it the same solid.
    let l = region(&report, "lumen");
    assert_eq!(l["evaluated_as"], "(outer & lumen)");
    assert_eq!(l["rewritten_for_conformity"], true);
    assert_eq!(region(&report, "wall")["rewritten_for_conformity"], false);
    let iface = &report["interfaces"][0];
    assert_eq!(iface["face"], "lumen_wall");
    assert_eq!(iface["conforming"], true);
    assert_eq!(iface["unmatched_triangles"], 0);
    assert_eq!(report["warnings"].as_array().unwrap().len(), 0);
    // Inclusion-exclusion: lumen + wall = outer, lumen = the lumen solid.
    let solid = |n: &str| {
        report["solids"].as_array().unwrap().iter().find(|s| s["name"] == n).unwrap()["volume"].as_f64().unwrap()
    };
    assert!(rel(lumen.signed_volume(), solid("lumen")) < 1e-12);
    assert!(rel(lumen.signed_volume() + wall.signed_volume(), solid("outer")) < 1e-12);
    let _ = std::fs::remove_dir_all(&out);
}

/// The sample's two solids as the one two-boundary loft of the same stations (the layered
/// pipeline), written as a config named `name`.
fn layered_config(name: &str) -> PathBuf {
    let sample: Value = serde_json::from_slice(&std::fs::read(sample_path()).unwrap()).unwrap();
    let (outer, lumen) = (&sample["solids"]["outer"], &sample["solids"]["lumen"]);
    let stations: Vec<Value> = (0..outer.as_array().unwrap().len())
        .map(|i| {
            serde_json::json!({
                "name": outer[i]["name"],
                "origin": outer[i]["origin"],
                "radii": [lumen[i]["radii"][0], outer[i]["radii"][0]],
            })
        })
        .collect();
    write_config(name, &serde_json::json!({"stations": stations}))
}

/// 4 sqrt(3) area / sum of squared edge lengths: 1 for an equilateral triangle, 0 for a
/// degenerate one.
fn quality(m: &TriMesh, t: &[u32; 3]) -> f64 {
    let [a, b, c] = t.map(|v| m.positions[v as usize]);
    let sq = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    4.0 * 3f64.sqrt() * 0.5 * (b - a).cross(c - a).length() / sq
}

/// Triangle count, area and minimum quality of the triangles tagged `tag`.
fn face_stats(m: &TriMesh, tag: FaceTag) -> (usize, f64, f64) {
    m.triangles
        .iter()
        .zip(&m.face_ids)
        .filter(|(_, &f)| f == tag.id())
        .fold((0, 0.0, f64::INFINITY), |(n, area, q), (t, _)| (n + 1, area + m.triangle_area(t), q.min(quality(m, t))))
}

/// Where the solids share coplanar end caps, the booleans split the lumen's rim at every crossing
/// of the other cap's edges and leave thousands of slivers on the caps (17,998 triangles of
/// quality down to 3e-4 per lumen cap before the rim splits were removed and the caps
/// re-triangulated). Now every cap is within a factor of 2 of the layered build's triangle
/// count with the same area and no triangle of quality 0.3 or less, the lumen wall is as many
/// triangles as the layered build's (no rim splits left on the tube), and the regions stay
/// closed, free of self-intersections, conforming and of the solids' volumes; at two edge
/// lengths.
#[test]
fn caps_are_well_shaped_like_the_layered_build() {
    let layered = layered_config("layered-caps");
    use FaceTag::*;
    for extra in [&[][..], &["--edge-length", "0.5"][..]] {
        let mut args = vec!["--formats", "obj"];
        args.extend_from_slice(extra);
        let (o1, o2) = (temp("caps-layered"), temp("caps-solids"));
        let a = run_ok(&layered, &args, &o1);
        let b = run_ok(&sample_path(), &args, &o2);
        let want = check_regions(&a, &o1);
        let got = check_regions(&b, &o2);
        for ((name, l), (_, s)) in want.iter().zip(&got) {
            let r = if name == "lumen" { Region::Lumen } else { Region::Wall };
            for tag in [Inlet(r), Outlet(r)] {
                let (nl, al, _) = face_stats(l, tag);
                let (ns, as_, qs) = face_stats(s, tag);
                assert!(nl <= 2 * ns && ns <= 2 * nl, "{extra:?} {}: {ns} triangles, layered {nl}", tag.name());
                assert!(qs > 0.3, "{extra:?} {}: minimum quality {qs}", tag.name());
                assert!(rel(as_, al) < 1e-12, "{extra:?} {}: area {as_}, layered {al}", tag.name());
            }
            assert_eq!(face_stats(s, LumenWall).0, face_stats(l, LumenWall).0, "{extra:?} {name}: lumen wall");
            let info = region(&b, name);
            assert!(info["rim_splits_removed"].as_u64().unwrap() > 0, "{extra:?} {name}");
            assert!(info["caps"].as_array().unwrap().iter().all(|c| c["retriangulated"] == true), "{info}");
        }
        let (lumen, wall) = (&got[0].1, &got[1].1);
        assert_eq!(region(&b, "lumen")["rim_splits_removed"], region(&b, "wall")["rim_splits_removed"]);
        assert!(oriented(lumen, LumenWall, false) == oriented(wall, LumenWall, true), "{extra:?}");
        assert_eq!(b["interfaces"][0]["conforming"], true);
        let solid = |n: &str| {
            b["solids"].as_array().unwrap().iter().find(|s| s["name"] == n).unwrap()["volume"].as_f64().unwrap()
        };
        assert!(rel(lumen.signed_volume(), solid("lumen")) < 1e-12, "{extra:?}");
        assert!(rel(lumen.signed_volume() + wall.signed_volume(), solid("outer")) < 1e-12, "{extra:?}");
        let _ = std::fs::remove_dir_all(&o1);
        let _ = std::fs::remove_dir_all(&o2);
    }
}

/// `outer - lumen` is the wall of the single two-boundary loft of the same stations: on the
/// same grid (the stations make every interpolant linear in the radii, and the edge length sets
/// the ring spacing) both regions have the layered pipeline's volumes.
#[test]
fn wall_equals_the_layered_wall_of_the_same_stations() {
    let layered = layered_config("layered");
    for extra in [&[][..], &["--edge-length", "2"][..]] {
        let mut args = vec!["--formats", "obj"];
        args.extend_from_slice(extra);
        let (o1, o2) = (temp("layered-run"), temp("solids-run"));
        let a = run_ok(&layered, &args, &o1);
        let b = run_ok(&sample_path(), &args, &o2);
        for name in ["lumen", "wall"] {
            let (va, vb) = (region(&a, name)["volume"].as_f64().unwrap(), region(&b, name)["volume"].as_f64().unwrap());
            assert!(rel(vb, va) < 1e-9, "{name} {extra:?}: {vb} vs layered {va}");
        }
        let _ = std::fs::remove_dir_all(&o1);
        let _ = std::fs::remove_dir_all(&o2);
    }
}

/// Two crossing solids (parallel tubes 3 mm apart, the second longer, so no caps are
/// coplanar): intersection, both differences and the union obey inclusion-exclusion, every
/// region is valid, and the interfaces carry the interface tags and conform. At several segment
/// counts: at 80 and 96 an edge of b's tube crosses a's cap plane on a cap edge, and the
/// booleans once rounded that point differently in `a & b` and `b - a`; at 36 and 136 the
/// conforming rewrite of a - b or b - a is refused by the booleans (a robustness failure), and
/// the region is kept as written instead of failing the run.
#[test]
fn crossing_solids_obey_inclusion_exclusion() {
    let tube = |x: f64, z0: f64, z1: f64, r: f64| {
        serde_json::json!([
            {"origin": [x, 0.0, z0], "radii": [r]},
            {"origin": [x, 0.0, 0.5 * (z0 + z1)], "radii": [r * 1.4]},
            {"origin": [x, 0.0, z1], "radii": [r]},
        ])
    };
    let solids = serde_json::json!({"a": tube(0.0, 0.0, 60.0, 5.0), "b": tube(3.0, -10.0, 70.0, 4.0)});
    let split = write_config(
        "crossing",
        &serde_json::json!({"solids": solids, "regions": {"lumen": "a & b", "ilt": "a - b", "wall": "b-a"}}),
    );
    let union = write_config("union", &serde_json::json!({"solids": solids, "regions": {"lumen": "(a + b)"}}));
    for segments in ["36", "64", "80", "96", "112", "136"] {
        crossing_at(&split, &union, segments);
    }
}

/// One segment count of `crossing_solids_obey_inclusion_exclusion`.
fn crossing_at(split: &Path, union: &Path, segments: &str) {
    let out = temp(&format!("crossing-{segments}"));
    let flags = ["--formats", "obj", "--edge-length", "1.5", "--segments", segments];
    let report = run_ok(split, &flags, &out);
    let meshes = check_regions(&report, &out);
    let vol = |n: &str| region(&report, n)["volume"].as_f64().unwrap();
    let solid = |n: &str| {
        report["solids"].as_array().unwrap().iter().find(|s| s["name"] == n).unwrap()["volume"].as_f64().unwrap()
    };
    assert!(rel(vol("lumen") + vol("ilt"), solid("a")) < 1e-9, "{segments} segments");
    assert!(rel(vol("lumen") + vol("wall"), solid("b")) < 1e-9, "{segments} segments");
    use FaceTag::*;
    let t: Vec<BTreeSet<FaceTag>> = meshes.iter().map(|(_, m)| tags(m)).collect();
    // The intersection is bounded by both tubes and by a's caps, and all of it touches another
    // region: a's tube against b - a, b's tube against a - b, and a's caps against b - a, which
    // goes on beyond them because b is longer. So it is all lumen wall, with no inlet.
    assert_eq!(t[0], BTreeSet::from([LumenWall]), "{segments} segments");
    // a - b and b - a touch only along the curve where the tubes cross, so neither has an
    // ilt | wall interface; each is bounded by its own solid (outer wall) and the lumen.
    assert_eq!(t[1], BTreeSet::from([LumenWall, OuterWall, Inlet(Region::Ilt), Outlet(Region::Ilt)]));
    assert_eq!(t[2], BTreeSet::from([LumenWall, OuterWall, Inlet(Region::Wall), Outlet(Region::Wall)]));
    // Both interfaces are conforming: lumen | ilt shares the a & b / a - b boolean, lumen | wall
    // the b - a one, whose pieces of a's surface are those of a & b.
    let lw = |r: usize, flip: bool| oriented(&meshes[r].1, LumenWall, flip);
    assert!(lw(0, false).is_subset(&lw(1, true).union(&lw(2, true)).cloned().collect()), "{segments} segments");
    for f in report["interfaces"].as_array().unwrap() {
        assert_eq!(f["conforming"], true, "{segments} segments: {f}");
    }
    let out2 = temp(&format!("union-{segments}"));
    let u = run_ok(union, &flags, &out2);
    check_regions(&u, &out2);
    let vu = region(&u, "lumen")["volume"].as_f64().unwrap();
    assert!(rel(vu, solid("a") + solid("b") - vol("lumen")) < 1e-9, "{segments} segments");
    assert_eq!(region(&u, "lumen")["evaluated_as"], "(a + b)");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&out2);
}

/// Expressions parse left-associatively with one precedence; every bad input exits 2, names
/// the field and the value, and writes nothing.
#[test]
fn bad_expressions_and_flags_are_refused() {
    let sample: Value = serde_json::from_slice(&std::fs::read(sample_path()).unwrap()).unwrap();
    let with_regions = |regions: Value| {
        let mut c = sample.clone();
        c["regions"] = regions;
        c
    };
    let mut both = sample.clone();
    both["stations"] = sample["solids"]["outer"].clone();
    let mut no_regions = sample.clone();
    no_regions.as_object_mut().unwrap().remove("regions");
    let mut with_layers = sample.clone();
    with_layers["layers"] = serde_json::json!(["lumen"]);
    let mut bad_station = sample.clone();
    bad_station["solids"]["lumen"][1]["radii"] = serde_json::json!([-1.0]);
    let cases: Vec<(Value, &[&str], &[&str])> = vec![
        (with_regions(serde_json::json!({"wall": "outer - lumn"})), &[], &["regions.wall", "lumn", "outer - lumn"]),
        (with_regions(serde_json::json!({"wall": "outer -"})), &[], &["regions.wall", "\"outer -\"", "at the end"]),
        (with_regions(serde_json::json!({"wall": "(outer - lumen"})), &[], &["regions.wall", "\")\""]),
        (with_regions(serde_json::json!({"wall": "outer lumen"})), &[], &["regions.wall", "character 7"]),
        (with_regions(serde_json::json!({"wall": "outer - lumen)"})), &[], &["regions.wall", "unmatched"]),
        (with_regions(serde_json::json!({"wall": "outer * lumen"})), &[], &["regions.wall", "'*'"]),
        (with_regions(serde_json::json!({"blood": "lumen"})), &[], &["regions.blood", "unknown region"]),
        // Left-associative: (outer - lumen) & lumen is empty, while outer - (lumen & lumen) is not.
        (with_regions(serde_json::json!({"wall": "outer - lumen & lumen"})), &[], &["regions.wall", "empty"]),
        (with_regions(serde_json::json!({"lumen": "lumen - outer"})), &[], &["regions.lumen", "empty"]),
        (both, &[], &["stations", "solids"]),
        (no_regions, &[], &["solids / regions"]),
        (with_layers, &[], &["layers"]),
        (bad_station, &[], &["solids.lumen", "a3"]),
        (sample.clone(), &["--volume", "tet4"], &["volume = tet4", "booleans"]),
        (sample.clone(), &["--extend-inlet", "2"], &["extend_inlet"]),
        (sample.clone(), &["--formats", "msh"], &["formats = msh"]),
    ];
    let out = temp("bad");
    for (i, (config, extra, words)) in cases.iter().enumerate() {
        let path = write_config(&format!("bad-{i}"), config);
        let mut args = vec!["sections", "--config", path.to_str().unwrap()];
        args.extend_from_slice(extra);
        let r = run(&args, &out);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "case {i}: {err}");
        for w in *words {
            assert!(err.contains(w), "case {i}: {w:?} not in {err}");
        }
        assert!(!out.exists(), "case {i} wrote files");
    }
    let fine = write_config("fine", &with_regions(serde_json::json!({"wall": "outer - (lumen & lumen)"})));
    let r = run_ok(&fine, &["--formats", "obj"], &out);
    assert_eq!(region(&r, "wall")["evaluated_as"], "(outer - (lumen & lumen))");
    let _ = std::fs::remove_dir_all(&out);
}

/// The same files on one and two threads, caps included (the rim splits are removed in the
/// order of their coordinates, and the caps re-triangulated patch by patch in triangle order),
/// at the sample's edge length and a finer one; the report's cap entries agree too.
#[test]
fn same_bytes_on_one_and_two_threads() {
    for extra in [&[][..], &["--edge-length", "0.5"][..]] {
        let (o1, o2) = (temp("t1"), temp("t2"));
        let r1 = run_ok(&sample_path(), &[&["--threads", "1"][..], extra].concat(), &o1);
        let r2 = run_ok(&sample_path(), &[&["--threads", "2"][..], extra].concat(), &o2);
        for f in ["lumen.stl", "lumen.obj", "lumen.vtk", "lumen.vtp", "wall.stl", "wall.obj", "wall.vtk", "wall.vtp"] {
            assert_eq!(std::fs::read(o1.join(f)).unwrap(), std::fs::read(o2.join(f)).unwrap(), "{extra:?} {f}");
        }
        for name in ["lumen", "wall"] {
            assert_eq!(region(&r1, name)["caps"], region(&r2, name)["caps"], "{extra:?} {name}");
            assert_eq!(region(&r1, name)["rim_splits_removed"], region(&r2, name)["rim_splits_removed"]);
        }
        let _ = std::fs::remove_dir_all(&o1);
        let _ = std::fs::remove_dir_all(&o2);
    }
}

/// A branch: lumen = a + b in a wall of two outer tubes. Subtracting a and b one at a time cuts
/// the lumen wall differently from the union a + b, which the interface check reports (today's
/// behaviour: a warning, not a repair); subtracting the lumen's own expression conforms.
#[test]
fn non_conforming_interfaces_are_reported_and_the_documented_form_conforms() {
    let tube = |x: f64, z0: f64, z1: f64, r: f64| {
        serde_json::json!([
            {"origin": [x, 0.0, z0], "radii": [r]},
            {"origin": [x, 0.0, 0.5 * (z0 + z1)], "radii": [r * 1.4]},
            {"origin": [x, 0.0, z1], "radii": [r]},
        ])
    };
    let solids = serde_json::json!({
        "a": tube(0.0, 0.0, 60.0, 5.0), "b": tube(3.0, -10.0, 70.0, 4.0),
        "oa": tube(0.0, 0.0, 60.0, 6.0), "ob": tube(3.0, -10.0, 70.0, 5.0),
    });
    for (wall, conforming) in [("oa + ob - a - b", false), ("(oa + ob) - (a + b)", true)] {
        let config =
            write_config("branch", &serde_json::json!({"solids": solids, "regions": {"lumen": "a + b", "wall": wall}}));
        let out = temp("branch");
        let report = run_ok(&config, &["--formats", "obj", "--edge-length", "1.5"], &out);
        let meshes = check_regions(&report, &out);
        let iface = &report["interfaces"][0];
        assert_eq!(iface["conforming"], conforming, "{wall}: {iface}");
        assert_eq!(report["warnings"].as_array().unwrap().len(), usize::from(!conforming), "{wall}");
        let (a, b) =
            (oriented(&meshes[0].1, FaceTag::LumenWall, false), oriented(&meshes[1].1, FaceTag::LumenWall, true));
        assert_eq!(a == b, conforming, "{wall}");
        let _ = std::fs::remove_dir_all(&out);
    }
}

/// Regression: `aneumesh preview CASE_DIR` of a sections-solids case had no profile to draw
/// (its report had neither `profile` nor `descriptors`) and noted "D_max NaN mm". The report
/// now records each solid's profile, so the preview drawn again from the case folder is the
/// one the run drew (the STL surfaces are the run's to f32 rounding, below a pixel).
#[test]
fn preview_of_a_solids_case_folder_is_the_runs_preview() {
    let out = temp("preview-again");
    let report = run_ok(&sample_path(), &["--preview", "--preview-title", "makecut", "--formats", "stl"], &out);
    for s in report["solids"].as_array().unwrap() {
        let p = &s["profile"];
        assert_eq!(p["arc_length"].as_array().unwrap().len(), s["rings"].as_u64().unwrap() as usize);
        assert!(p["radii"].as_array().unwrap().iter().all(|r| r.as_f64().unwrap() > 0.0));
    }
    let first = std::fs::read(out.join("preview.png")).unwrap();
    let r = Command::new(env!("CARGO_BIN_EXE_aneumesh"))
        .args(["preview", out.to_str().unwrap(), "--title", "makecut"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let again = std::fs::read(out.join("preview.png")).unwrap();
    let (a, b) = (aneumesh_render::Image::from_png(&first).unwrap(), aneumesh_render::Image::from_png(&again).unwrap());
    assert_eq!((a.width, a.height), (b.width, b.height));
    let differ = a.rgb.chunks_exact(3).zip(b.rgb.chunks_exact(3)).filter(|(p, q)| p != q).count();
    assert!(differ * 1000 < (a.width * a.height) as usize, "{differ} pixels differ");
}

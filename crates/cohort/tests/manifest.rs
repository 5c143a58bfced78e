//! Manifests: the CSV's quoting and numbers read back by an independent RFC 4180 parser, the
//! JSON's round trip, the merge of shards against the unsharded run, and merge conflicts.

use serde_json::{json, Value};

use aneumesh_cohort::*;

/// A small RFC 4180 reader, independent of the writer: fields separated by commas, records by
/// `\n` (or `\r\n`), a quoted field may hold commas, doubled quotes and line breaks.
fn read_csv(text: &str) -> Vec<Vec<String>> {
    let mut records = Vec::new();
    let mut record = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => quoted = false,
                _ => field.push(c),
            }
            continue;
        }
        match c {
            '"' if field.is_empty() => quoted = true,
            ',' => record.push(std::mem::take(&mut field)),
            '\r' if chars.peek() == Some(&'\n') => {}
            '\n' => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
            }
            _ => field.push(c),
        }
    }
    assert!(!quoted, "unterminated quoted field");
    assert!(field.is_empty() && record.is_empty(), "the last record must end with a newline");
    records
}

fn tricky_rows() -> Vec<Row> {
    vec![
        Row {
            id: "case_2".into(),
            index: 1,
            status: "failed".into(),
            reason: "wall_thickness_ILT = 13: must be less than radius_dilated (12), \"so\" the lumen\nkeeps a radius"
                .into(),
            params: vec![("radius_dilated".into(), 12.0), ("wall_thickness_ILT".into(), 13.0)],
            values: vec![("time_ms".into(), json!(3))],
            path: "case_2".into(),
        },
        Row {
            id: "case_1".into(),
            index: 0,
            status: "ok".into(),
            reason: String::new(),
            params: vec![("radius_dilated".into(), 0.1 + 0.2), ("wall_thickness_ILT".into(), 1e-7)],
            values: vec![
                ("d_max".into(), json!(30.25)),
                ("volume_lumen".into(), json!(2.5e20)),
                ("cells".into(), json!(123456u64)),
                ("offset".into(), json!(-42)),
                ("watertight".into(), json!(true)),
                ("note".into(), json!("a, b")),
                ("missing".into(), Value::Null),
                ("quantiles".into(), json!([1.5, 2])),
                ("time_ms".into(), json!(17)),
            ],
            path: "shard dir/case_1".into(),
        },
    ]
}

#[test]
fn csv_quotes_fields_and_reads_back() {
    let rows = tricky_rows();
    let csv = manifest_csv(&rows);
    let recs = read_csv(&csv);
    assert_eq!(
        recs[0],
        [
            "id",
            "index",
            "status",
            "reason",
            "path",
            "radius_dilated",
            "wall_thickness_ILT",
            "d_max",
            "volume_lumen",
            "cells",
            "offset",
            "watertight",
            "note",
            "missing",
            "quantiles",
            "time_ms"
        ]
    );
    assert_eq!(recs.len(), 3);
    // Rows sorted by index; every record as wide as the header.
    assert!(recs.iter().all(|r| r.len() == recs[0].len()));
    let (a, b) = (&recs[1], &recs[2]);
    assert_eq!(a[0], "case_1");
    assert_eq!(a[4], "shard dir/case_1");
    // Shortest round-trip numbers: parse back to the same f64.
    assert_eq!(a[5], "0.30000000000000004");
    assert_eq!(a[5].parse::<f64>().unwrap(), 0.1 + 0.2);
    assert_eq!(a[6], "1e-7");
    assert_eq!(a[6].parse::<f64>().unwrap(), 1e-7);
    assert_eq!(a[7], "30.25");
    assert_eq!(a[8], "2.5e20");
    assert_eq!(a[9], "123456");
    assert_eq!(a[10], "-42");
    assert_eq!(a[11], "true");
    assert_eq!(a[12], "a, b");
    assert_eq!(a[13], "");
    assert_eq!(a[14], "[1.5,2]");
    // The failed case: its reason with a comma, quotes and a line break survives; the values it
    // does not have are empty cells.
    assert_eq!(b[3], rows[0].reason);
    assert_eq!(b[5], "12");
    assert_eq!(&b[7..15], ["", "", "", "", "", "", "", ""]);
    assert_eq!(b[15], "3");
    // The quoting is what RFC 4180 asks for, byte for byte.
    assert!(csv.contains(
        ",\"wall_thickness_ILT = 13: must be less than radius_dilated (12), \"\"so\"\" the lumen\nkeeps a radius\","
    ));
    assert!(csv.contains(",\"a, b\","));
    assert!(csv.contains(",\"[1.5,2]\","));
}

#[test]
fn json_round_trips_and_is_deterministic() {
    let rows = tricky_rows();
    let meta = json!({"spec_hash": "0123456789abcdef", "count": 2, "tool": {"name": "aneumesh", "version": "0.1.0"}});
    let text = manifest_json(&rows, &meta);
    let mut reversed = rows.clone();
    reversed.reverse();
    assert_eq!(text, manifest_json(&reversed, &meta));
    // Valid JSON for any reader, with the documented shape.
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["meta"], meta);
    assert_eq!(v["parameters"], json!(["radius_dilated", "wall_thickness_ILT"]));
    assert_eq!(v["cases"][0]["id"], "case_1");
    assert_eq!(v["cases"][0]["d_max"], 30.25);
    assert_eq!(v["cases"][1]["status"], "failed");
    // Read back: the same meta and the rows sorted by index, keys in their order.
    let (meta2, rows2) = parse_manifest_json(&text).unwrap();
    assert_eq!(meta2, meta);
    let mut sorted = rows.clone();
    sorted.sort_by_key(|r| r.index);
    assert_eq!(rows2, sorted);
    // One case per line.
    assert_eq!(text.lines().filter(|l| l.trim_start().starts_with("{\"id\"")).count(), 2);
    // An empty manifest is valid too.
    let empty = manifest_json(&[], &Value::Null);
    assert_eq!(parse_manifest_json(&empty).unwrap(), (Value::Null, vec![]));
}

#[test]
fn parse_manifest_rejects_what_it_cannot_read() {
    let fails = |text: &str, needle: &str| {
        let msg = parse_manifest_json(text).expect_err(text).to_string();
        assert!(msg.contains(needle), "{msg:?} should contain {needle:?}");
    };
    fails("[]", "expected an object");
    fails(r#"{"meta": {}, "cases": []}"#, "manifest.parameters");
    fails(r#"{"meta": {}, "parameters": [], "cases": [], "extra": 1}"#, "manifest.extra");
    fails(r#"{"parameters": [], "cases": [{"id": "a", "status": "ok"}]}"#, "manifest.cases[0].index");
    fails(r#"{"parameters": [], "cases": [{"index": 0, "status": "ok"}]}"#, "manifest.cases[0].id");
    fails(
        r#"{"parameters": ["x"], "cases": [{"id": "a", "index": 0, "status": "ok", "x": "1"}]}"#,
        "manifest.cases[0].x",
    );
    fails(
        r#"{"parameters": [], "cases": [{"id": "a", "index": 0, "status": "ok"}, {"id": "b", "index": 0, "status": "ok"}]}"#,
        "appears twice",
    );
}

/// A cohort's rows as the CLI would build them: a descriptor from the parameters, some cases
/// failed with a reason and fewer values.
fn rows_of(cases: &[Case]) -> Vec<Row> {
    cases
        .iter()
        .map(|c| {
            let r = c.params[0].1;
            let failed = c.index % 5 == 3;
            Row {
                id: c.id.clone(),
                index: c.index,
                status: if failed { "failed" } else { "ok" }.into(),
                reason: if failed { format!("radius_dilated = {r}: too small, for this case") } else { String::new() },
                params: c.params.clone(),
                values: if failed {
                    vec![("time_ms".into(), json!(c.index))]
                } else {
                    vec![
                        ("d_max".into(), json!(2.0 * r)),
                        ("cells".into(), json!(1000 + c.index)),
                        ("time_ms".into(), json!(c.index)),
                    ]
                },
                path: c.id.clone(),
            }
        })
        .collect()
}

fn cohort_meta(spec: &Spec, count: usize) -> Value {
    json!({"spec_hash": spec_hash(spec, None), "count": count, "mode": "idealized", "design": spec.design.as_str()})
}

#[test]
fn merged_shards_equal_the_unsharded_manifest() {
    let spec = parse_spec(
        r#"{"mode": "idealized", "count": 23, "design": "sobol",
            "parameters": {"radius_dilated": {"uniform": [10, 20]}, "x_shift": {"normal": {"mean": 2, "sd": 1, "min": 0, "max": 4}}, "length": 100}}"#,
    )
    .unwrap();
    let all = cases(&spec, None).unwrap();
    let meta = cohort_meta(&spec, all.len());
    let unsharded_text = manifest_json(&rows_of(&all), &meta);
    let (_, unsharded_rows) = parse_manifest_json(&unsharded_text).unwrap();

    for n in [1usize, 2, 3, 5, 23, 30] {
        let mut manifests = Vec::new();
        for k in 1..=n {
            let shard = Shard { k, n };
            let mut m = meta.clone();
            m["shard"] = json!(shard.to_string());
            // Each shard computes the whole cohort and keeps its slice, as the CLI does.
            let text = manifest_json(&rows_of(&shard_cases(&cases(&spec, None).unwrap(), &shard)), &m);
            manifests.push(parse_manifest_json(&text).unwrap());
        }
        // The order in which shard files are found does not matter.
        manifests.reverse();
        let (merged_meta, merged_rows) = merge(&manifests).unwrap();
        assert_eq!(merged_rows, unsharded_rows, "n {n}");
        assert_eq!(manifest_csv(&merged_rows), manifest_csv(&unsharded_rows));
        assert_eq!(manifest_json(&merged_rows, &meta), unsharded_text);
        assert_eq!(merged_meta["shards_merged"], json!(n));
        assert_eq!(merged_meta["shards"].as_array().unwrap().len(), n);
        assert_eq!(merged_meta["shards"][0], json!(format!("{n}/{n}")));
        let mut cohort_part = merged_meta.clone();
        for k in ["shards_merged", "shards"] {
            cohort_part.as_object_mut().unwrap().remove(k);
        }
        assert_eq!(cohort_part, meta, "n {n}: no missing cases, nothing else added");
    }
}

#[test]
fn merges_compose_and_report_missing_cases() {
    let spec =
        parse_spec(r#"{"mode": "idealized", "count": 10, "parameters": {"radius_dilated": {"uniform": [10, 20]}}}"#)
            .unwrap();
    let all = cases(&spec, None).unwrap();
    let meta = cohort_meta(&spec, 10);
    let shard = |k: usize| {
        let mut m = meta.clone();
        m["shard"] = json!(format!("{k}/4"));
        (m, rows_of(&shard_cases(&all, &Shard { k, n: 4 })))
    };
    // Shard 3 of 4 is missing: its indices are listed.
    let (partial, rows) = merge(&[shard(1), shard(2), shard(4)]).unwrap();
    assert_eq!(partial["missing"], json!([2, 6]));
    assert_eq!(partial["shards_merged"], json!(3));
    assert_eq!(rows.len(), 8);
    // Merging the partial merge with the missing shard completes it: `missing` is recomputed,
    // `shards_merged` adds up.
    let (full, rows) = merge(&[(partial, rows), shard(3)]).unwrap();
    assert!(full.get("missing").is_none());
    assert_eq!(full["shards_merged"], json!(4));
    assert_eq!(full["shards"], json!(["1/4", "2/4", "4/4", "3/4"]));
    assert_eq!(rows, rows_of(&all));
    // A shard given twice is refused, naming both manifests (it used to merge silently).
    let m = merge(&[shard(1), shard(1), shard(2), shard(3), shard(4)]).unwrap_err().to_string();
    assert!(
        m.contains("case index 0") && m.contains("manifest 1 (shard 1/4)") && m.contains("manifest 2 (shard 1/4)"),
        "{m}"
    );
    // So are overlapping shards of different counts.
    let mut half = meta.clone();
    half["shard"] = json!("1/2");
    let m = merge(&[shard(1), (half, rows_of(&shard_cases(&all, &Shard { k: 1, n: 2 })))]).unwrap_err().to_string();
    assert!(m.contains("case index 0") && m.contains("shard 1/2") && m.contains("overlap"), "{m}");
}

#[test]
fn merge_conflicts_are_errors() {
    let spec =
        parse_spec(r#"{"mode": "idealized", "count": 6, "parameters": {"radius_dilated": {"uniform": [10, 20]}}}"#)
            .unwrap();
    let all = cases(&spec, None).unwrap();
    let meta = cohort_meta(&spec, 6);
    let rows = rows_of(&all);
    let msg = |r: Result<(Value, Vec<Row>), SpecError>| r.unwrap_err().to_string();

    assert!(msg(merge(&[])).contains("no manifests"));

    // Another cohort: the spec hash differs.
    let mut other = meta.clone();
    other["spec_hash"] = json!("ffffffffffffffff");
    let m = msg(merge(&[(meta.clone(), rows[..3].to_vec()), (other, rows[3..].to_vec())]));
    assert!(m.contains("meta.spec_hash") && m.contains("manifest 2") && m.contains("different cohorts"), "{m}");
    // A key present in one meta only.
    let mut extra = meta.clone();
    extra["seed"] = json!(3);
    assert!(msg(merge(&[(meta.clone(), vec![]), (extra, vec![])])).contains("meta.seed"));
    // The per-shard keys may differ.
    let mut s1 = meta.clone();
    s1["shard"] = json!("1/2");
    let mut s2 = meta.clone();
    s2["shard"] = json!("2/2");
    assert!(merge(&[(s1, rows[..3].to_vec()), (s2, rows[3..].to_vec())]).is_ok());

    // One index, two contents.
    let mut changed = rows[2].clone();
    changed.status = "failed".into();
    let m = msg(merge(&[(meta.clone(), rows.clone()), (meta.clone(), vec![changed])]));
    assert!(
        m.contains("case index 2") && m.contains("status \"ok\" vs \"failed\"") && m.contains("manifests 1 and 2"),
        "{m}"
    );
    let mut changed = rows[4].clone();
    changed.values[0].1 = json!(99.0);
    let m = msg(merge(&[(meta.clone(), rows.clone()), (meta.clone(), vec![changed])]));
    assert!(m.contains("case index 4") && m.contains("d_max"), "{m}");
    // One id, two indices.
    let mut moved = rows[1].clone();
    moved.index = 5;
    let m = msg(merge(&[(meta.clone(), rows[..5].to_vec()), (meta.clone(), vec![moved])]));
    assert!(m.contains("case id case_2") && m.contains("unique"), "{m}");
    // An index past the cohort's count.
    let mut past = rows[0].clone();
    past.index = 6;
    past.id = "case_7".into();
    let m = msg(merge(&[(meta.clone(), vec![past])]));
    assert!(m.contains("case index 6") && m.contains("count 6"), "{m}");
}

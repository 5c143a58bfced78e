//! The manifest: one row per case, as JSON (with the cohort's meta) and as CSV, both flat and
//! ready for pandas; reading a JSON manifest back; merging the manifests of a cohort's shards.

use std::collections::BTreeMap;

use serde_json::{Map, Value};

use crate::json::Json;
use crate::spec::check_keys;
use crate::SpecError;

/// One case's line in the manifest, built by the CLI from the case's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub id: String,
    pub index: usize,
    /// `"ok"` or `"failed"`.
    pub status: String,
    /// Why the case failed (the error's message); empty when it did not.
    pub reason: String,
    /// The case's parameters, in spec order.
    pub params: Vec<(String, f64)>,
    /// Descriptors, volumes, counts, quality figures, timings, under flat keys such as
    /// `d_max`, `volume_lumen`, `cells`, `min_dihedral_deg`. A key must differ from the fixed
    /// columns (`id`, `index`, `status`, `reason`, `path`) and from the parameter names.
    pub values: Vec<(String, Value)>,
    /// The case's folder, relative to the cohort's output directory.
    pub path: String,
}

/// The columns every row has, first, in this order.
pub const FIXED_COLUMNS: [&str; 5] = ["id", "index", "status", "reason", "path"];

/// Meta keys that describe one shard rather than the cohort; every other key must agree for
/// manifests to merge.
pub const SHARD_META_KEYS: [&str; 4] = ["shard", "shards", "shards_merged", "missing"];

fn sorted(rows: &[Row]) -> Vec<&Row> {
    let mut r: Vec<&Row> = rows.iter().collect();
    r.sort_by_key(|row| row.index);
    r
}

/// The parameter names and the value keys of `rows` (sorted by index), each in first-seen order.
fn columns(rows: &[&Row]) -> (Vec<String>, Vec<String>) {
    let mut params: Vec<String> = Vec::new();
    let mut values: Vec<String> = Vec::new();
    for r in rows {
        for (k, _) in &r.params {
            if !params.contains(k) {
                params.push(k.clone());
            }
        }
    }
    for r in rows {
        for (k, _) in &r.values {
            debug_assert!(
                !FIXED_COLUMNS.contains(&k.as_str()) && !params.contains(k),
                "manifest value key `{k}` collides with a fixed column or a parameter"
            );
            if !values.contains(k) {
                values.push(k.clone());
            }
        }
    }
    (params, values)
}

fn key(k: &str) -> String {
    Value::from(k).to_string()
}

/// The JSON manifest:
///
/// ```json
/// {
///   "meta": { ... },
///   "parameters": ["length", "radius_dilated"],
///   "cases": [
///     {"id": "case_1", "index": 0, "status": "ok", "reason": "", "path": "case_1", "length": 100.0, "radius_dilated": 14.2, "d_max": 30.4},
///     ...
///   ]
/// }
/// ```
///
/// Rows are sorted by index, one per line, keys in a fixed order (the fixed columns, the
/// row's parameters, its values), so the same rows give the same bytes. `parameters` lists
/// the parameter names (spec order) so that a reader can tell parameters from values;
/// `pandas.DataFrame(json.load(f)["cases"])` gives the table.
pub fn manifest_json(rows: &[Row], meta: &Value) -> String {
    let rows = sorted(rows);
    let (params, _) = columns(&rows);
    let meta_text = serde_json::to_string_pretty(meta).expect("a serde_json::Value always serialises");
    let mut out = String::from("{\n  \"meta\": ");
    out.push_str(&meta_text.replace('\n', "\n  "));
    out.push_str(",\n  \"parameters\": ");
    out.push_str(&Value::from(params).to_string());
    out.push_str(",\n  \"cases\": [");
    for (i, r) in rows.iter().enumerate() {
        let mut fields = vec![
            format!("\"id\": {}", key(&r.id)),
            format!("\"index\": {}", r.index),
            format!("\"status\": {}", key(&r.status)),
            format!("\"reason\": {}", key(&r.reason)),
            format!("\"path\": {}", key(&r.path)),
        ];
        // A non-finite parameter (never produced by `cases`) becomes null.
        fields.extend(r.params.iter().map(|(k, v)| format!("{}: {}", key(k), Value::from(*v))));
        fields.extend(r.values.iter().map(|(k, v)| format!("{}: {}", key(k), v)));
        out.push_str(if i == 0 { "\n    {" } else { ",\n    {" });
        out.push_str(&fields.join(", "));
        out.push('}');
    }
    out.push_str(if rows.is_empty() { "]\n}\n" } else { "\n  ]\n}\n" });
    out
}

/// A number in its shortest round-trip decimal form: positional for magnitudes in
/// [1e-5, 1e16), scientific (`1e-7`, `2.5e20`) outside, so no cell is a run of zeros.
fn number_text(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.to_string()
            } else if let Some(i) = n.as_i64() {
                i.to_string()
            } else {
                number_text(n.as_f64().unwrap_or(f64::NAN))
            }
        }
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// RFC 4180: a field with a comma, a double quote or a line break is enclosed in double
/// quotes, with its quotes doubled.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV manifest: header `id,index,status,reason,path`, then the parameter names (spec
/// order), then the value keys (first-seen order over the rows sorted by index); one line per
/// case sorted by index, `\n` line ends. A missing value is an empty cell; numbers are in
/// shortest round-trip form; JSON arrays and objects are their compact JSON text.
pub fn manifest_csv(rows: &[Row]) -> String {
    let rows = sorted(rows);
    let (params, values) = columns(&rows);
    let mut out = String::new();
    let header: Vec<String> = FIXED_COLUMNS
        .iter()
        .map(|s| s.to_string())
        .chain(params.iter().cloned())
        .chain(values.iter().cloned())
        .collect();
    out.push_str(&header.iter().map(|h| csv_field(h)).collect::<Vec<_>>().join(","));
    out.push('\n');
    for r in rows {
        let mut cells =
            vec![csv_field(&r.id), r.index.to_string(), csv_field(&r.status), csv_field(&r.reason), csv_field(&r.path)];
        for p in &params {
            cells.push(r.params.iter().find(|(k, _)| k == p).map(|(_, v)| number_text(*v)).unwrap_or_default());
        }
        for k in &values {
            cells.push(
                r.values.iter().find(|(vk, _)| vk == k).map(|(_, v)| csv_field(&value_text(v))).unwrap_or_default(),
            );
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

fn case_string(entries: &[(String, Json)], field: &str, key: &str, required: bool) -> Result<String, SpecError> {
    match entries.iter().find(|(k, _)| k == key).map(|(_, v)| v) {
        Some(Json::Str(s)) => Ok(s.clone()),
        Some(other) => Err(SpecError::new(format!("{field}.{key}"), other.show(), "expected a string")),
        None if required => Err(SpecError::field(format!("{field}.{key}"), "missing")),
        None => Ok(String::new()),
    }
}

/// Reads a JSON manifest written by [`manifest_json`]: its meta and its rows, in file order.
/// Keys of a case listed in `parameters` are parameters (numbers; `null` means absent),
/// every other key past the fixed columns is a value, kept in the case's key order.
pub fn parse_manifest_json(text: &str) -> Result<(Value, Vec<Row>), SpecError> {
    let root = Json::parse(text, "manifest")?;
    let Json::Obj(top) = &root else {
        return Err(SpecError::new("manifest", root.show(), "expected an object with meta, parameters and cases"));
    };
    check_keys(top, "manifest.", &["meta", "parameters", "cases"])?;
    let field = |k: &str| top.iter().find(|(key, _)| key == k).map(|(_, v)| v);
    let meta = field("meta").map(Json::to_value).unwrap_or(Value::Null);
    let params: Vec<String> = match field("parameters") {
        Some(Json::Arr(a)) => a
            .iter()
            .enumerate()
            .map(|(i, j)| match j {
                Json::Str(s) => Ok(s.clone()),
                other => {
                    Err(SpecError::new(format!("manifest.parameters[{i}]"), other.show(), "expected a parameter name"))
                }
            })
            .collect::<Result<_, _>>()?,
        Some(other) => {
            return Err(SpecError::new("manifest.parameters", other.show(), "expected a list of parameter names"))
        }
        None => {
            return Err(SpecError::field(
                "manifest.parameters",
                "missing: the list of parameter names tells parameters from values",
            ))
        }
    };
    let cases = match field("cases") {
        Some(Json::Arr(a)) => a,
        Some(other) => return Err(SpecError::new("manifest.cases", other.show(), "expected a list of cases")),
        None => return Err(SpecError::field("manifest.cases", "missing")),
    };
    let mut rows: Vec<Row> = Vec::with_capacity(cases.len());
    for (i, c) in cases.iter().enumerate() {
        let f = format!("manifest.cases[{i}]");
        let Json::Obj(entries) = c else {
            return Err(SpecError::new(f, c.show(), "expected an object"));
        };
        let index = match entries.iter().find(|(k, _)| k == "index").map(|(_, v)| v) {
            Some(Json::Num(n)) if n.as_u64().is_some() => n.as_u64().unwrap_or_default() as usize,
            Some(other) => return Err(SpecError::new(format!("{f}.index"), other.show(), "expected a whole number")),
            None => return Err(SpecError::field(format!("{f}.index"), "missing")),
        };
        if rows.iter().any(|r| r.index == index) {
            return Err(SpecError::new(format!("{f}.index"), index, "appears twice in this manifest"));
        }
        let mut row = Row {
            id: case_string(entries, &f, "id", true)?,
            index,
            status: case_string(entries, &f, "status", true)?,
            reason: case_string(entries, &f, "reason", false)?,
            params: Vec::new(),
            values: Vec::new(),
            path: case_string(entries, &f, "path", false)?,
        };
        for (k, v) in entries {
            if FIXED_COLUMNS.contains(&k.as_str()) {
                continue;
            }
            if params.contains(k) {
                match v {
                    Json::Null => {}
                    Json::Num(n) => row.params.push((k.clone(), n.as_f64().unwrap_or(f64::NAN))),
                    other => {
                        return Err(SpecError::new(format!("{f}.{k}"), other.show(), "a parameter must be a number"))
                    }
                }
            } else {
                row.values.push((k.clone(), v.to_value()));
            }
        }
        rows.push(row);
    }
    Ok((meta, rows))
}

/// The part of a meta that identifies the cohort: everything but [`SHARD_META_KEYS`].
fn cohort_meta(meta: &Value) -> Value {
    match meta {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !SHARD_META_KEYS.contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// The first field in which two rows of the same index differ, for the error message.
fn difference(a: &Row, b: &Row) -> String {
    let show = |v: &dyn std::fmt::Debug| format!("{v:?}");
    if a.id != b.id {
        return format!("id {} vs {}", show(&a.id), show(&b.id));
    }
    if a.status != b.status {
        return format!("status {} vs {}", show(&a.status), show(&b.status));
    }
    if a.reason != b.reason {
        return format!("reason {} vs {}", show(&a.reason), show(&b.reason));
    }
    if a.path != b.path {
        return format!("path {} vs {}", show(&a.path), show(&b.path));
    }
    if a.params != b.params {
        return format!("parameters {:?} vs {:?}", a.params, b.params);
    }
    let mut keys: Vec<&String> = a.values.iter().chain(&b.values).map(|(k, _)| k).collect();
    keys.dedup();
    for k in keys {
        let va = a.values.iter().find(|(x, _)| x == k).map(|(_, v)| v);
        let vb = b.values.iter().find(|(x, _)| x == k).map(|(_, v)| v);
        if va != vb {
            let s = |v: Option<&Value>| v.map_or("(absent)".to_string(), |v| v.to_string());
            return format!("{k} {} vs {}", s(va), s(vb));
        }
    }
    "the order of their values".to_string()
}

/// Joins the manifests of a cohort's shards into one.
///
/// The metas must agree on every key except the per-shard ones ([`SHARD_META_KEYS`]: `shard`,
/// `shards`, `shards_merged`, `missing`); in particular the CLI's `spec_hash` and `count` tell
/// cohorts apart. Rows are joined by index: one index in two manifests is allowed only with
/// identical rows (a case rerun to the same result), and one id may not have two indices.
///
/// The merged meta is the common meta plus `shards_merged` (the number of shard manifests
/// merged, counting an already merged input as its own `shards_merged`), `shards` (the inputs'
/// `shard` values, or their `shards` lists, in input order; omitted when none has one) and,
/// when the meta has a `count` and some index below it has no row, `missing` (those indices,
/// ascending). A row whose index is not below `count` is an error. Rows come back sorted by
/// index, so merging the shards of a run gives the rows of the unsharded run.
pub fn merge(manifests: &[(Value, Vec<Row>)]) -> Result<(Value, Vec<Row>), SpecError> {
    let Some((first_meta, _)) = manifests.first() else {
        return Err(SpecError::field("merge", "no manifests to merge"));
    };
    let common = cohort_meta(first_meta);
    for (i, (meta, _)) in manifests.iter().enumerate().skip(1) {
        let other = cohort_meta(meta);
        if other == common {
            continue;
        }
        let (field, shown) = match (&common, &other) {
            (Value::Object(a), Value::Object(b)) => {
                let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
                keys.sort();
                keys.dedup();
                let k =
                    keys.into_iter().find(|k| a.get(*k) != b.get(*k)).expect("two different objects differ at a key");
                let s = |v: Option<&Value>| v.map_or("(absent)".to_string(), |v| v.to_string());
                (format!("meta.{k}"), format!("{} in manifest 1, {} in manifest {}", s(a.get(k)), s(b.get(k)), i + 1))
            }
            _ => ("meta".to_string(), format!("{common} in manifest 1, {other} in manifest {}", i + 1)),
        };
        return Err(SpecError::new(
            field,
            shown,
            format!(
                "the manifests belong to different cohorts; only shards of one spec merge (meta must agree on every key but {})",
                SHARD_META_KEYS.join(", ")
            ),
        ));
    }

    let mut by_index: BTreeMap<usize, (usize, &Row)> = BTreeMap::new();
    let mut by_id: BTreeMap<&str, usize> = BTreeMap::new();
    for (m, (_, rows)) in manifests.iter().enumerate() {
        for r in rows {
            if let Some((m0, r0)) = by_index.get(&r.index) {
                if *r0 != r {
                    return Err(SpecError::new(
                        format!("case index {}", r.index),
                        &r.id,
                        format!(
                            "manifests {} and {} disagree on this case ({}); a case belongs to one shard",
                            m0 + 1,
                            m + 1,
                            difference(r0, r)
                        ),
                    ));
                }
                // The same case twice: one shard given twice, or shards of different N that
                // overlap. Either way the shards are not one partition of the cohort.
                let label = |k: usize| {
                    let meta = &manifests[k].0;
                    match meta.get("shard") {
                        Some(Value::String(s)) => format!("manifest {} (shard {s})", k + 1),
                        Some(Value::Object(o)) => format!(
                            "manifest {} (shard {}/{})",
                            k + 1,
                            o.get("k").cloned().unwrap_or(Value::Null),
                            o.get("n").cloned().unwrap_or(Value::Null)
                        ),
                        _ => format!("manifest {}", k + 1),
                    }
                };
                return Err(SpecError::new(
                    format!("case index {}", r.index),
                    &r.id,
                    format!(
                        "is in both {} and {}: a shard given twice, or shards of different counts that \
                         overlap; merge each shard of one --shard K/N split once",
                        label(*m0),
                        label(m)
                    ),
                ));
            }
            if let Some(i0) = by_id.get(r.id.as_str()) {
                return Err(SpecError::new(
                    format!("case id {}", r.id),
                    format!("indices {i0} and {}", r.index),
                    format!("manifest {} gives this id another index; ids must be unique in a cohort", m + 1),
                ));
            }
            by_index.insert(r.index, (m, r));
            by_id.insert(&r.id, r.index);
        }
    }

    let mut merged = match common {
        Value::Object(m) => m,
        Value::Null => Map::new(),
        other => {
            let mut m = Map::new();
            m.insert("cohort".into(), other);
            m
        }
    };
    let shards_merged: u64 =
        manifests.iter().map(|(meta, _)| meta.get("shards_merged").and_then(Value::as_u64).unwrap_or(1)).sum();
    let mut shards: Vec<Value> = Vec::new();
    for (meta, _) in manifests {
        match (meta.get("shards"), meta.get("shard")) {
            (Some(Value::Array(list)), _) => shards.extend(list.iter().cloned()),
            (_, Some(s)) => shards.push(s.clone()),
            _ => {}
        }
    }
    if let Some(count) = merged.get("count").and_then(Value::as_u64) {
        if let Some((&index, (_, r))) = by_index.iter().next_back().filter(|(&i, _)| i as u64 >= count) {
            return Err(SpecError::new(
                format!("case index {index}"),
                &r.id,
                format!("is outside the cohort of count {count}"),
            ));
        }
        let missing: Vec<Value> = (0..count as usize).filter(|i| !by_index.contains_key(i)).map(Value::from).collect();
        if !missing.is_empty() {
            merged.insert("missing".into(), Value::Array(missing));
        }
    }
    merged.insert("shards_merged".into(), Value::from(shards_merged));
    if !shards.is_empty() {
        merged.insert("shards".into(), Value::Array(shards));
    }
    let rows = by_index.into_values().map(|(_, r)| r.clone()).collect();
    Ok((Value::Object(merged), rows))
}

//! The cohort spec (JSON) and the explicit table of cases (CSV): parsing and validation.
//!
//! The spec is read into an order-preserving tree and interpreted by hand rather than through
//! serde's derive, for two reasons: every error names its field path (serde's type errors give
//! a line and column but not the field), and the parameters keep the order they were written
//! in, which is the order of the manifest's columns.

use serde_json::{json, Value};

use crate::json::Json;
use crate::SpecError;

/// The largest cohort one spec may describe. Case ids, the design and the manifest are held in
/// memory; a million cases is far past any meshing campaign and keeps a typo (an extra zero or
/// three) from exhausting memory before the first case runs.
pub const MAX_COUNT: usize = 1_000_000;

/// Idealized mode: AneuPy's nine parameters, spelled as AneuPy's JSON spells them, then the
/// non-circular shape's (an elliptic sac, an eccentric thrombus).
pub const IDEALIZED_PARAMETERS: [&str; 13] = [
    "length",
    "radius_nondilated",
    "radius_dilated",
    "wall_thickness_intima",
    "wall_thickness_media",
    "wall_thickness_adventitia",
    "wall_thickness_ILT",
    "x_shift",
    "y_shift",
    "sac_ellipticity",
    "sac_ellipse_angle",
    "ilt_angle",
    "ilt_width",
];

/// Patient mode: variations of one patient's geometry.
pub const PATIENT_PARAMETERS: [&str; 6] =
    ["wall_thickness", "wall_area_scale", "lumen_area_scale", "smooth", "ilt_angle", "ilt_width"];

/// The enums a spec chooses among, with the spellings of the crates that own them.
pub use aneumesh_core::Named;
pub use aneumesh_io::Format;
pub use centerline::FrameMode;
pub use sweep::cases::{ProfileAxis, RegionSet};
pub use tetmesh::Element;

/// Idealized geometry from parameters, or variations of one patient's centerline and areas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Idealized,
    Patient,
}

impl Mode {
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Idealized => "idealized",
            Mode::Patient => "patient",
        }
    }

    /// The parameter names this mode accepts.
    pub fn parameter_names(self) -> &'static [&'static str] {
        match self {
            Mode::Idealized => &IDEALIZED_PARAMETERS,
            Mode::Patient => &PATIENT_PARAMETERS,
        }
    }
}

/// How the sampled parameters fill their ranges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Design {
    /// Independent uniform draws per case and parameter.
    Random,
    /// Latin hypercube: each parameter's range cut into `count` equally likely strata, one
    /// case in each.
    Lhs,
    /// Points 1..=count of the (unscrambled) Sobol sequence.
    Sobol,
}

impl Design {
    pub fn as_str(self) -> &'static str {
        match self {
            Design::Random => "random",
            Design::Lhs => "lhs",
            Design::Sobol => "sobol",
        }
    }
}

/// One parameter's distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    /// The same value in every case.
    Fixed(f64),
    /// Uniform on [lo, hi]. For the integer parameter `smooth`, uniform on the integers
    /// lo..=hi.
    Uniform { lo: f64, hi: f64 },
    /// The normal distribution with `mean` and `sd`, truncated exactly to [min, max].
    Normal { mean: f64, sd: f64, min: f64, max: f64 },
}

impl Param {
    /// Whether the design draws this parameter (takes a dimension of the design).
    pub fn is_sampled(&self) -> bool {
        !matches!(self, Param::Fixed(_))
    }
}

/// The patient data every case of a patient cohort varies. Paths are as written in the spec,
/// relative to the spec file's folder (the CLI resolves them).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Base {
    pub centerline: String,
    pub wall_area: String,
    pub lumen_area: String,
    pub normal: FrameMode,
    /// What the area profiles' length column is read against (the CLI's `--profile-axis`).
    pub profile_axis: ProfileAxis,
}

/// What each case writes. `None` and empty mean "the tool's default" (the CLI applies it).
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs {
    /// Formats in the order given, without repeats; empty: the tool's default.
    pub formats: Vec<Format>,
    pub volume: Option<Element>,
    /// Target edge length in mm.
    pub edge_length: Option<f64>,
    /// Segments around.
    pub segments: Option<usize>,
    pub regions: RegionSet,
    /// Whether each case also renders a preview image.
    pub preview: bool,
    /// Binary variants of the volume formats (much faster to write and read).
    pub binary: bool,
    /// Elements through each wall layer of the volume mesh.
    pub wall_layers: Option<usize>,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            formats: Vec::new(),
            volume: None,
            edge_length: None,
            segments: None,
            regions: RegionSet::Layered,
            preview: false,
            binary: false,
            wall_layers: None,
        }
    }
}

/// A parsed and validated cohort spec. See the crate documentation for the file format.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    pub mode: Mode,
    /// The number of cases; `None` only with a table, whose rows then count.
    pub count: Option<usize>,
    pub design: Design,
    pub seed: u64,
    /// Parameters in the order the spec lists them.
    pub parameters: Vec<(String, Param)>,
    /// The table of explicit cases, as written (relative to the spec file).
    pub table: Option<String>,
    /// Patient mode's data.
    pub base: Option<Base>,
    pub outputs: Outputs,
}

impl Spec {
    /// The number of parameters the design samples (its dimension).
    pub fn sampled_dims(&self) -> usize {
        self.parameters.iter().filter(|(_, p)| p.is_sampled()).count()
    }

    /// A canonical JSON form of the spec: every default filled in, parameters as an ordered
    /// list of `[name, distribution]`. Two specs that describe the same cohort (whitespace,
    /// key order, spelled-out defaults aside) have the same canonical form; the manifest's
    /// meta records it and [`spec_hash`] hashes it.
    pub fn canonical(&self) -> Value {
        let params: Vec<Value> = self
            .parameters
            .iter()
            .map(|(name, p)| {
                let dist = match *p {
                    Param::Fixed(v) => json!(v),
                    Param::Uniform { lo, hi } => json!({ "uniform": [lo, hi] }),
                    Param::Normal { mean, sd, min, max } => {
                        json!({ "normal": { "mean": mean, "sd": sd, "min": min, "max": max } })
                    }
                };
                json!([name, dist])
            })
            .collect();
        let base = self.base.as_ref().map(|b| {
            let mut v = json!({
                "centerline": b.centerline,
                "wall_area": b.wall_area,
                "lumen_area": b.lumen_area,
                "normal": b.normal.name(),
            });
            // Only when not the default, so the specs written before it existed keep their hash.
            if b.profile_axis != ProfileAxis::ArcLength {
                v["profile_axis"] = json!(b.profile_axis.name());
            }
            v
        });
        let o = &self.outputs;
        json!({
            "mode": self.mode.as_str(),
            "count": self.count,
            "design": if self.table.is_some() { Value::Null } else { json!(self.design.as_str()) },
            "seed": self.seed,
            "parameters": params,
            "table": self.table,
            "base": base,
            "outputs": {
                "formats": o.formats.iter().map(|f| f.name()).collect::<Vec<_>>(),
                "volume": o.volume.map(Named::name),
                "edge_length": o.edge_length,
                "segments": o.segments,
                "regions": o.regions.name(),
                "preview": o.preview,
                "binary": o.binary,
                "wall_layers": o.wall_layers,
            },
        })
    }
}

/// A 16-hex-digit fingerprint (FNV-1a, 64 bit) of the spec's canonical form and the table's
/// text: what the manifests of one cohort's shards must share. Not a cryptographic hash; it
/// tells apart cohorts, it does not authenticate them.
pub fn spec_hash(spec: &Spec, table: Option<&str>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut feed = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    feed(spec.canonical().to_string().as_bytes());
    if let Some(t) = table {
        feed(b"\0table\0");
        // Line endings do not change the cases, so they do not change the hash.
        for line in t.lines() {
            feed(line.trim_end_matches('\r').as_bytes());
            feed(b"\n");
        }
    }
    format!("{h:016x}")
}

// --- Reading the JSON tree --------------------------------------------------------------------

type Entries = [(String, Json)];

fn as_object<'a>(j: &'a Json, field: &str) -> Result<&'a Entries, SpecError> {
    match j {
        Json::Obj(o) => Ok(o),
        other => Err(SpecError::new(field, other.show(), format!("expected an object, found {}", other.kind()))),
    }
}

/// Edit distance (Levenshtein) between two short ASCII-insensitive strings.
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_ascii_lowercase().chars().collect();
    let b: Vec<char> = b.to_ascii_lowercase().chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The accepted name closest to a misspelt one, if it is close (at most 2 edits, ignoring case).
fn suggest(name: &str, accepted: &[&'static str]) -> String {
    accepted
        .iter()
        .map(|a| (distance(name, a), *a))
        .filter(|(d, _)| *d <= 2)
        .min_by_key(|(d, _)| *d)
        .map(|(_, a)| format!(" (did you mean `{a}`?)"))
        .unwrap_or_default()
}

/// Rejects keys outside `allowed`, naming the key and listing what is accepted.
pub(crate) fn check_keys(entries: &Entries, prefix: &str, allowed: &[&'static str]) -> Result<(), SpecError> {
    for (k, _) in entries {
        if !allowed.contains(&k.as_str()) {
            return Err(SpecError::field(
                format!("{prefix}{k}"),
                format!("unknown key{}; expected one of: {}", suggest(k, allowed), allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

/// The value of `key`, with `null` read as absent (so `"segments": null` means the default).
fn get<'a>(entries: &'a Entries, key: &str) -> Option<&'a Json> {
    entries.iter().find(|(k, _)| k == key).map(|(_, v)| v).filter(|v| **v != Json::Null)
}

fn number(j: &Json, field: &str) -> Result<f64, SpecError> {
    match j {
        Json::Num(n) => match n.as_f64() {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(SpecError::new(field, n, "must be a finite number")),
        },
        other => Err(SpecError::new(field, other.show(), format!("expected a number, found {}", other.kind()))),
    }
}

/// A non-negative integer (an integral float such as `50.0` is accepted).
fn integer(j: &Json, field: &str) -> Result<u64, SpecError> {
    if let Json::Num(n) = j {
        if let Some(v) = n.as_u64() {
            return Ok(v);
        }
        if let Some(f) = n.as_f64() {
            if f.is_finite() && f >= 0.0 && f.fract() == 0.0 && f < 1.8e19 {
                return Ok(f as u64);
            }
        }
        return Err(SpecError::new(field, n, "must be a whole number, zero or more"));
    }
    Err(SpecError::new(field, j.show(), format!("expected a whole number, found {}", j.kind())))
}

fn string<'a>(j: &'a Json, field: &str) -> Result<&'a str, SpecError> {
    match j {
        Json::Str(s) => Ok(s),
        other => Err(SpecError::new(field, other.show(), format!("expected a string, found {}", other.kind()))),
    }
}

fn boolean(j: &Json, field: &str) -> Result<bool, SpecError> {
    match j {
        Json::Bool(b) => Ok(*b),
        other => Err(SpecError::new(field, other.show(), format!("expected true or false, found {}", other.kind()))),
    }
}

/// One of `choices` (exact, lower case), else an error listing them.
/// One of a [`Named`] enum's choices.
fn named<T: Named>(j: &Json, field: &str) -> Result<T, SpecError> {
    let s = string(j, field)?;
    T::from_name(s)
        .ok_or_else(|| SpecError::new(field, format!("\"{s}\""), format!("expected one of: {}", T::names().join(", "))))
}

fn choice<'a>(j: &Json, field: &str, choices: &[&'a str]) -> Result<&'a str, SpecError> {
    let s = string(j, field)?;
    choices
        .iter()
        .find(|c| **c == s)
        .copied()
        .ok_or_else(|| SpecError::new(field, format!("\"{s}\""), format!("expected one of: {}", choices.join(", "))))
}

// --- The spec -------------------------------------------------------------------------------

/// Parses and validates a cohort spec (JSON text). See the crate documentation for the format.
pub fn parse_spec(text: &str) -> Result<Spec, SpecError> {
    let root = Json::parse(text, "spec")?;
    let top = as_object(&root, "spec")?;
    check_keys(top, "", &["mode", "count", "design", "seed", "parameters", "table", "base", "outputs"])?;

    let mode = match get(top, "mode") {
        Some(j) => match choice(j, "mode", &["idealized", "patient"])? {
            "idealized" => Mode::Idealized,
            _ => Mode::Patient,
        },
        None => return Err(SpecError::field("mode", "missing; add \"mode\": \"idealized\" or \"mode\": \"patient\"")),
    };

    let table = get(top, "table").map(|j| string(j, "table").map(str::to_string)).transpose()?;
    if let Some(t) = &table {
        if t.trim().is_empty() {
            return Err(SpecError::new(
                "table",
                "\"\"",
                "give the path of the CSV of cases, relative to the spec file",
            ));
        }
        for key in ["parameters", "design"] {
            if let Some(j) = get(top, key) {
                return Err(SpecError::new(
                    key,
                    j.show(),
                    "a spec with \"table\" lists its cases explicitly; remove \"parameters\" and \"design\" (put fixed values in a column of the table)",
                ));
            }
        }
    }

    let count = match get(top, "count") {
        Some(j) => {
            let n = integer(j, "count")?;
            Some(usize::try_from(n).unwrap_or(usize::MAX))
        }
        None if table.is_some() => None,
        None => return Err(SpecError::field("count", "missing; add \"count\": N, the number of cases to sample")),
    };

    let design = match get(top, "design") {
        Some(j) => match choice(j, "design", &["random", "lhs", "sobol"])? {
            "random" => Design::Random,
            "sobol" => Design::Sobol,
            _ => Design::Lhs,
        },
        None => Design::Lhs,
    };

    let seed = get(top, "seed").map(|j| integer(j, "seed")).transpose()?.unwrap_or(0);

    let parameters = match get(top, "parameters") {
        Some(j) => {
            let entries = as_object(j, "parameters")?;
            entries
                .iter()
                .map(|(name, v)| parse_param(&format!("parameters.{name}"), v).map(|p| (name.clone(), p)))
                .collect::<Result<Vec<_>, _>>()?
        }
        None => Vec::new(),
    };

    let base = get(top, "base").map(parse_base).transpose()?;
    let outputs = get(top, "outputs").map(parse_outputs).transpose()?.unwrap_or_default();

    let spec = Spec { mode, count, design, seed, parameters, table, base, outputs };
    validate(&spec)?;
    Ok(spec)
}

const PARAM_FORMS: &str =
    "expected a number, {\"uniform\": [lo, hi]} or {\"normal\": {\"mean\": m, \"sd\": s, \"min\": a, \"max\": b}}";

fn parse_param(field: &str, j: &Json) -> Result<Param, SpecError> {
    match j {
        Json::Num(_) => Ok(Param::Fixed(number(j, field)?)),
        Json::Obj(o) if o.len() == 1 => {
            let (kind, body) = &o[0];
            match kind.as_str() {
                "uniform" => {
                    let f = format!("{field}.uniform");
                    match body {
                        Json::Arr(a) if a.len() == 2 => Ok(Param::Uniform {
                            lo: number(&a[0], &format!("{f}[0]"))?,
                            hi: number(&a[1], &format!("{f}[1]"))?,
                        }),
                        other => Err(SpecError::new(f, other.show(), "expected [lo, hi], two numbers")),
                    }
                }
                "normal" => {
                    let f = format!("{field}.normal");
                    let e = as_object(body, &f)?;
                    check_keys(e, &format!("{f}."), &["mean", "sd", "min", "max"])?;
                    let need = |k: &str| -> Result<f64, SpecError> {
                        let fk = format!("{f}.{k}");
                        match get(e, k) {
                            Some(v) => number(v, &fk),
                            None => Err(SpecError::field(
                                fk,
                                "missing; a normal needs mean, sd, min and max (the bounds keep every case physical)",
                            )),
                        }
                    };
                    Ok(Param::Normal { mean: need("mean")?, sd: need("sd")?, min: need("min")?, max: need("max")? })
                }
                _ => Err(SpecError::new(field, j.show(), PARAM_FORMS)),
            }
        }
        other => Err(SpecError::new(field, other.show(), PARAM_FORMS)),
    }
}

fn parse_base(j: &Json) -> Result<Base, SpecError> {
    let e = as_object(j, "base")?;
    check_keys(e, "base.", &["centerline", "wall_area", "lumen_area", "normal", "profile_axis"])?;
    let path = |k: &str| -> Result<String, SpecError> {
        let f = format!("base.{k}");
        match get(e, k) {
            Some(v) => {
                let s = string(v, &f)?;
                if s.trim().is_empty() {
                    Err(SpecError::new(f, "\"\"", "give a path relative to the spec file"))
                } else {
                    Ok(s.to_string())
                }
            }
            None => {
                Err(SpecError::field(f, "missing; patient mode needs the centerline, wall_area and lumen_area files"))
            }
        }
    };
    let normal = match get(e, "normal") {
        Some(v) => named(v, "base.normal")?,
        None => FrameMode::RotationMinimising,
    };
    let profile_axis = match get(e, "profile_axis") {
        Some(v) => named(v, "base.profile_axis")?,
        None => ProfileAxis::ArcLength,
    };
    Ok(Base {
        centerline: path("centerline")?,
        wall_area: path("wall_area")?,
        lumen_area: path("lumen_area")?,
        normal,
        profile_axis,
    })
}

fn parse_outputs(j: &Json) -> Result<Outputs, SpecError> {
    let e = as_object(j, "outputs")?;
    check_keys(
        e,
        "outputs.",
        &["formats", "volume", "edge_length", "segments", "regions", "preview", "binary", "wall_layers"],
    )?;
    let mut o = Outputs::default();
    if let Some(v) = get(e, "formats") {
        let Json::Arr(items) = v else {
            return Err(SpecError::new("outputs.formats", v.show(), "expected a list such as [\"stl\", \"vtp\"]"));
        };
        for (i, item) in items.iter().enumerate() {
            let f: Format = named(item, &format!("outputs.formats[{i}]"))?;
            if !o.formats.contains(&f) {
                o.formats.push(f);
            }
        }
    }
    if let Some(v) = get(e, "volume") {
        o.volume = Some(named(v, "outputs.volume")?);
    }
    o.edge_length = get(e, "edge_length").map(|v| number(v, "outputs.edge_length")).transpose()?;
    o.segments = get(e, "segments").map(|v| integer(v, "outputs.segments")).transpose()?.map(|n| n as usize);
    if let Some(v) = get(e, "regions") {
        o.regions = named(v, "outputs.regions")?;
    }
    o.preview = get(e, "preview").map(|v| boolean(v, "outputs.preview")).transpose()?.unwrap_or(false);
    o.binary = get(e, "binary").map(|v| boolean(v, "outputs.binary")).transpose()?.unwrap_or(false);
    o.wall_layers = get(e, "wall_layers").map(|v| integer(v, "outputs.wall_layers")).transpose()?.map(|n| n as usize);
    Ok(o)
}

// --- Validation -----------------------------------------------------------------------------

/// What values a parameter may take in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Domain {
    /// A length or scale: > 0.
    Positive,
    /// A thickness: >= 0.
    NonNegative,
    /// An offset: any finite value.
    Any,
    /// A count (`smooth`): a whole number >= the bound.
    Integer(i64),
}

fn domain(name: &str) -> Domain {
    match name {
        "length" | "radius_nondilated" | "radius_dilated" | "wall_thickness" | "wall_area_scale"
        | "lumen_area_scale" | "sac_ellipticity" | "ilt_width" => Domain::Positive,
        "wall_thickness_intima" | "wall_thickness_media" | "wall_thickness_adventitia" | "wall_thickness_ILT" => {
            Domain::NonNegative
        }
        // A least-squares cubic B-spline needs at least 4 control points.
        "smooth" => Domain::Integer(4),
        _ => Domain::Any,
    }
}

/// Whether `v` is allowed for a parameter of domain `d`; else the reason.
fn domain_error(d: Domain, v: f64) -> Option<String> {
    match d {
        Domain::Positive if v <= 0.0 => Some("must be positive in every case".into()),
        Domain::NonNegative if v < 0.0 => Some("must be zero or positive in every case".into()),
        Domain::Integer(min) if v.fract() != 0.0 => Some(format!("must be a whole number (at least {min})")),
        Domain::Integer(min) if v < min as f64 => Some(format!("must be at least {min}")),
        _ => None,
    }
}

/// Rejects a parameter name the mode does not know, with the names it does.
pub(crate) fn check_name(mode: Mode, field: &str, name: &str) -> Result<(), SpecError> {
    let names = mode.parameter_names();
    if names.contains(&name) {
        return Ok(());
    }
    Err(SpecError::field(
        field,
        format!(
            "`{name}` is not a parameter of {} mode{}; use one of: {}",
            mode.as_str(),
            suggest(name, names),
            names.join(", ")
        ),
    ))
}

/// Checks one value of a parameter (a fixed value or a table cell).
pub(crate) fn check_value(field: &str, name: &str, v: f64) -> Result<(), SpecError> {
    if !v.is_finite() {
        return Err(SpecError::new(field, v, "must be a finite number"));
    }
    match domain_error(domain(name), v) {
        Some(reason) => Err(SpecError::new(field, v, reason)),
        None => Ok(()),
    }
}

fn check_param(name: &str, p: &Param) -> Result<(), SpecError> {
    let field = format!("parameters.{name}");
    let d = domain(name);
    match *p {
        Param::Fixed(v) => check_value(&field, name, v),
        Param::Uniform { lo, hi } => {
            let f = format!("{field}.uniform");
            let shown = format!("[{lo}, {hi}]");
            if !lo.is_finite() || !hi.is_finite() {
                return Err(SpecError::new(f, shown, "both bounds must be finite numbers"));
            }
            if lo > hi {
                return Err(SpecError::new(f, shown, format!("lo must not exceed hi; write [{hi}, {lo}]")));
            }
            if let Domain::Integer(_) = d {
                if lo.fract() != 0.0 || hi.fract() != 0.0 {
                    return Err(SpecError::new(
                        f,
                        shown,
                        format!("{name} is a whole number: give whole bounds (the draw is uniform on lo..=hi)"),
                    ));
                }
            }
            if let Some(reason) = domain_error(d, lo) {
                return Err(SpecError::new(f, shown, format!("lo {reason}")));
            }
            Ok(())
        }
        Param::Normal { mean, sd, min, max } => {
            let f = format!("{field}.normal");
            for (k, v) in [("mean", mean), ("sd", sd), ("min", min), ("max", max)] {
                if !v.is_finite() {
                    return Err(SpecError::new(format!("{f}.{k}"), v, "must be a finite number"));
                }
            }
            if let Domain::Integer(_) = d {
                return Err(SpecError::new(
                    f,
                    "{...}",
                    format!("{name} is a whole number: use a fixed value or \"uniform\" with whole bounds"),
                ));
            }
            if sd <= 0.0 {
                return Err(SpecError::new(format!("{f}.sd"), sd, "must be positive"));
            }
            if min >= max {
                return Err(SpecError::new(format!("{f}.min"), min, format!("must be less than max ({max})")));
            }
            if let Some(reason) = domain_error(d, min) {
                return Err(SpecError::new(format!("{f}.min"), min, reason));
            }
            // The truncation interval must carry probability, or there is nothing to sample.
            // The mass is computed in the tail, so this only rejects intervals some 37
            // standard deviations away from the mean.
            let mass = crate::normal::norm_mass((min - mean) / sd, (max - mean) / sd);
            if mass.is_nan() || mass <= 1e-290 {
                return Err(SpecError::new(
                    f,
                    format!("{{mean: {mean}, sd: {sd}, min: {min}, max: {max}}}"),
                    "the interval [min, max] has no probability under this normal; move the mean into it or widen sd",
                ));
            }
            Ok(())
        }
    }
}

/// Validates a spec (also one built in code rather than parsed). [`parse_spec`] and
/// [`crate::cases`] call it.
pub fn validate(spec: &Spec) -> Result<(), SpecError> {
    match (spec.count, &spec.table) {
        (Some(0), _) => return Err(SpecError::new("count", 0, "a cohort needs at least one case")),
        (Some(n), _) if n > MAX_COUNT => {
            return Err(SpecError::new(
                "count",
                n,
                format!("at most {MAX_COUNT} cases per spec; split the cohort into several specs"),
            ));
        }
        (None, None) => {
            return Err(SpecError::field("count", "missing; add \"count\": N, the number of cases to sample"))
        }
        _ => {}
    }
    if spec.table.is_some() && !spec.parameters.is_empty() {
        return Err(SpecError::field(
            "parameters",
            "a spec with \"table\" lists its cases explicitly; remove \"parameters\"",
        ));
    }
    for (i, (name, p)) in spec.parameters.iter().enumerate() {
        check_name(spec.mode, &format!("parameters.{name}"), name)?;
        if spec.parameters[..i].iter().any(|(n, _)| n == name) {
            return Err(SpecError::field(format!("parameters.{name}"), "given twice; keep one"));
        }
        check_param(name, p)?;
    }
    if spec.design == Design::Sobol && spec.sampled_dims() > crate::sobol::Sobol::MAX_DIMS {
        return Err(SpecError::new(
            "design",
            "\"sobol\"",
            format!("Sobol is tabulated for {} sampled parameters; use \"lhs\"", crate::sobol::Sobol::MAX_DIMS),
        ));
    }
    match (spec.mode, &spec.base) {
        (Mode::Patient, None) => {
            return Err(SpecError::field(
                "base",
                "missing; patient mode needs \"base\": {\"centerline\": ..., \"wall_area\": ..., \"lumen_area\": ...}",
            ));
        }
        (Mode::Idealized, Some(_)) => {
            return Err(SpecError::field(
                "base",
                "only patient mode has a base geometry; remove it or set \"mode\": \"patient\"",
            ));
        }
        _ => {}
    }
    let o = &spec.outputs;
    for f in &o.formats {
        if o.volume.is_none() && f.is_volume_only() {
            return Err(SpecError::new(
                "outputs.formats",
                format!("\"{f}\""),
                "is a volume mesh format; set \"volume\": \"tet4\", \"tet10\" or \"hex8\", or remove it",
            ));
        }
    }
    if let Some(h) = o.edge_length {
        if !(h.is_finite() && h > 0.0) {
            return Err(SpecError::new("outputs.edge_length", h, "must be a positive length in mm"));
        }
    }
    if let Some(n) = o.segments {
        if !(3..=100_000).contains(&n) {
            return Err(SpecError::new("outputs.segments", n, "must be between 3 and 100000"));
        }
    }
    if let Some(n) = o.wall_layers {
        if n == 0 {
            return Err(SpecError::new("outputs.wall_layers", n, "must be at least 1"));
        }
        if o.volume.is_none() {
            return Err(SpecError::new(
                "outputs.wall_layers",
                n,
                "sets up the volume mesh, and outputs.volume is not given: give a volume (tet4, tet10, hex8) or leave wall_layers out",
            ));
        }
    }
    Ok(())
}

// --- The table of cases -----------------------------------------------------------------------

/// The id of case `index` (0-based) in a cohort of `count`: `case_` and the 1-based number,
/// zero-padded to the width of `count` (`case_01` .. `case_50`).
pub fn case_id(index: usize, count: usize) -> String {
    let width = count.max(1).to_string().len();
    format!("case_{:0width$}", index + 1)
}

/// Whether `id` can name a case folder on any file system.
fn check_id(field: &str, id: &str) -> Result<(), SpecError> {
    let ok = !id.is_empty()
        && id.len() <= 100
        && !id.starts_with('.')
        && !id.starts_with('-')
        && id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(SpecError::new(
            field,
            format!("\"{id}\""),
            "a case id names its folder: use 1 to 100 letters, digits, '_', '-' or '.', not starting with '.' or '-'",
        ))
    }
}

/// A case's parameters: (name, value) in column order.
pub type Params = Vec<(String, f64)>;

/// One row of a table of cases: its id and its parameters.
pub type TableRow = (String, Params);

/// Splits one CSV line into trimmed cells; a cell may be double-quoted (`""` inside is a
/// quote). Quoted cells cannot span lines in a table.
fn split_cells(line: &str) -> Result<Vec<String>, String> {
    let mut cells = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
            chars.next();
        }
        let mut cell = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        cell.push('"');
                    }
                    Some('"') => break,
                    Some(c) => cell.push(c),
                    None => return Err("a quoted cell is not closed on its line".into()),
                }
            }
            while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
                chars.next();
            }
            match chars.next() {
                None => {
                    cells.push(cell);
                    return Ok(cells);
                }
                Some(',') => cells.push(cell),
                Some(c) => return Err(format!("unexpected `{c}` after a quoted cell")),
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        cells.push(cell.trim().to_string());
                        return Ok(cells);
                    }
                    Some(',') => break,
                    Some(c) => cell.push(c),
                }
            }
            cells.push(cell.trim().to_string());
        }
    }
}

/// Parses a table of explicit cases: comma separated, a header row of parameter names, one case
/// per row. An `id` column, if present, names the cases (else `case_01`, ...). Blank lines and
/// lines starting with `#` are skipped; cells may be double-quoted. Names are checked against a
/// mode by [`crate::cases`], not here.
pub fn parse_table(csv: &str) -> Result<Vec<TableRow>, SpecError> {
    let csv = csv.strip_prefix('\u{feff}').unwrap_or(csv);
    let mut lines = csv
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hline, header) = lines.next().ok_or_else(|| {
        SpecError::field("table", "is empty; write a header row of parameter names, then one row per case")
    })?;
    let header = split_cells(header).map_err(|e| SpecError::field(format!("table line {hline}"), e))?;
    let mut id_col = None;
    for (c, name) in header.iter().enumerate() {
        let field = format!("table line {hline}, column {}", c + 1);
        if name.is_empty() {
            return Err(SpecError::field(field, "empty column name (a pandas index? write the CSV with index=False)"));
        }
        if header[..c].contains(name) {
            return Err(SpecError::new(field, name, "column named twice"));
        }
        if name == "id" {
            id_col = Some(c);
        }
    }
    if header.len() == id_col.map_or(0, |_| 1) {
        return Err(SpecError::field(format!("table line {hline}"), "the header names no parameter"));
    }
    let mut rows: Vec<(Option<String>, Params)> = Vec::new();
    for (ln, line) in lines {
        let cells = split_cells(line).map_err(|e| SpecError::field(format!("table line {ln}"), e))?;
        if cells.len() != header.len() {
            return Err(SpecError::new(
                format!("table line {ln}"),
                format!("{} cells", cells.len()),
                format!("the header has {} columns; every case needs a value in each", header.len()),
            ));
        }
        let mut id = None;
        let mut params = Vec::with_capacity(header.len());
        for (c, (name, cell)) in header.iter().zip(&cells).enumerate() {
            let field = format!("table line {ln}, column {name}");
            if Some(c) == id_col {
                check_id(&field, cell)?;
                if rows.iter().any(|(other, _)| other.as_deref() == Some(cell.as_str())) {
                    return Err(SpecError::new(
                        field,
                        format!("\"{cell}\""),
                        "case id used twice; ids name folders and must be unique",
                    ));
                }
                id = Some(cell.clone());
                continue;
            }
            if cell.is_empty() {
                return Err(SpecError::field(field, "empty cell; every case needs a value in every column"));
            }
            let v: f64 = cell.parse().map_err(|_| SpecError::new(&field, format!("\"{cell}\""), "not a number"))?;
            if !v.is_finite() {
                return Err(SpecError::new(field, cell, "must be a finite number"));
            }
            params.push((name.clone(), v));
        }
        rows.push((id, params));
    }
    if rows.is_empty() {
        return Err(SpecError::field("table", "has a header but no cases; add one row per case"));
    }
    let n = rows.len();
    Ok(rows.into_iter().enumerate().map(|(i, (id, p))| (id.unwrap_or_else(|| case_id(i, n)), p)).collect())
}

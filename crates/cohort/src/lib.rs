//! Cohorts of aneumesh cases: `aneumesh cohort --spec FILE --out DIR` turns one spec into many
//! cases (parameter ranges and distributions sampled by a design, or an explicit table),
//! slices them into shards for a cluster, and joins the shards' manifests into one table of
//! every case's parameters, descriptors, volumes, mesh sizes, quality, status and files.
//!
//! Architecture invariant: this crate is pure logic. It never reads or writes a file, an
//! environment variable or a clock: the CLI passes the spec's and the table's text (and a
//! lookup for the Slurm variables) and writes the strings it gets back. The cases are a
//! function of the spec alone, bit for bit on every machine: the generator is the crate's own
//! xoshiro256** and the normal distribution's functions use only correctly rounded IEEE
//! operations (see [`normal`]).
//!
//! # The spec file (JSON)
//!
//! ```json
//! {
//!   "mode": "idealized",
//!   "count": 50,
//!   "design": "lhs",
//!   "seed": 1,
//!   "parameters": {
//!     "radius_dilated": {"uniform": [10, 25]},
//!     "wall_thickness_ILT": {"normal": {"mean": 3, "sd": 1.5, "min": 0, "max": 8}},
//!     "x_shift": {"uniform": [0, 6]},
//!     "length": 120
//!   },
//!   "outputs": {"formats": ["stl", "vtp", "msh"], "volume": "tet4", "edge_length": 1.0,
//!               "segments": null, "regions": "layered", "preview": false, "wall_layers": 2}
//! }
//! ```
//!
//! | key | value | default |
//! |---|---|---|
//! | `mode` | `"idealized"` (AneuPy's parameters) or `"patient"` (variations of one patient) | required |
//! | `count` | number of cases, 1 to 1 000 000 | required, except with `table` (where it must equal the rows if given) |
//! | `design` | `"random"`, `"lhs"` (Latin hypercube) or `"sobol"` | `"lhs"` |
//! | `seed` | whole number seeding `random` and `lhs` (`sobol` is not scrambled and ignores it) | 0 |
//! | `parameters` | name to distribution, in the order the manifest's columns take | none |
//! | `table` | path of a CSV of explicit cases, relative to the spec; replaces `parameters` and `design` | none |
//! | `base` | patient mode: `{"centerline": path, "wall_area": path, "lumen_area": path, "normal": "tangent" or "z"}`, paths relative to the spec | required in patient mode |
//! | `outputs` | per case: `formats` (stl, obj, vtk, vtp; with a volume also msh, msh22, vtu, inp), `volume` (tet4, tet10, hex8 or null), `edge_length` (mm), `segments`, `regions` (layered, wall, aneupy), `preview`, `binary` (binary volume formats), `wall_layers` | the tool's defaults |
//!
//! A distribution is a number (the same value in every case), `{"uniform": [lo, hi]}`, or
//! `{"normal": {"mean": m, "sd": s, "min": a, "max": b}}`, the normal truncated exactly to
//! [a, b] (both bounds are required, so no case draws a non-physical value).
//!
//! Parameter names: idealized `length`, `radius_nondilated`, `radius_dilated`,
//! `wall_thickness_intima`, `wall_thickness_media`, `wall_thickness_adventitia`,
//! `wall_thickness_ILT`, `x_shift`, `y_shift` (mm); patient `wall_thickness` (mm),
//! `wall_area_scale`, `lumen_area_scale` (factors on the measured areas) and `smooth` (control
//! points of the smoothing spline: a whole number of at least 4; `uniform` draws whole numbers
//! lo..=hi). A parameter the spec does not give takes the tool's default (the CLI applies it).
//!
//! The spec is rejected, with the field, the value and the fix in the message, for an unknown
//! key anywhere, an unknown parameter name for the mode, lo > hi, sd <= 0, min >= max, a
//! non-finite number, count 0, a length, radius or scale range that reaches 0 or below, a
//! thickness range below 0, or a volume format without a volume.
//!
//! The table (`"table": "cases.csv"`): a header row of parameter names, one case per row,
//! comma separated; an optional `id` column names the cases (their folders), otherwise they
//! are `case_01`, `case_02`, ...; blank lines and `#` lines are skipped.
//!
//! # Designs
//!
//! Each sampled parameter (uniform or normal) is one dimension of the design, in spec order.
//! A design coordinate u in [0, 1) becomes lo + u (hi - lo) for a uniform, and the u-quantile
//! of the truncated normal (inverse-CDF sampling) for a normal, so a stratified or
//! low-discrepancy design stays one in the parameters. See [`unit_points`].
//!
//! # Shards and manifests
//!
//! Case i (0-based) belongs to shard (i % n) + 1 of n ([`shard_cases`]). Each shard writes its
//! cases' folders and a manifest ([`manifest_json`], [`manifest_csv`]); [`merge`] joins the
//! manifests, checking that they are of one cohort.
//!
//! ```
//! let spec = aneumesh_cohort::parse_spec(r#"{
//!     "mode": "idealized", "count": 4, "design": "sobol",
//!     "parameters": {"radius_dilated": {"uniform": [10, 20]}, "length": 120}
//! }"#).unwrap();
//! let cases = aneumesh_cohort::cases(&spec, None).unwrap();
//! assert_eq!(cases[0].id, "case_1");
//! assert_eq!(cases[0].params, vec![("radius_dilated".to_string(), 15.0), ("length".to_string(), 120.0)]);
//! ```

mod design;
mod error;
mod json;
mod manifest;
pub mod normal;
pub mod rng;
mod shard;
pub mod sobol;
mod spec;

pub use design::{cases, unit_points, Case};
pub use error::SpecError;
pub use manifest::{manifest_csv, manifest_json, merge, parse_manifest_json, Row, FIXED_COLUMNS, SHARD_META_KEYS};
pub use shard::{parse_shard, shard_cases, shard_from_env, Shard};
pub use spec::{
    case_id, parse_spec, parse_table, spec_hash, validate, Base, Design, Element, Format, FrameMode, Mode, Named,
    Outputs, Param, Params, ProfileAxis, RegionSet, Spec, TableRow, IDEALIZED_PARAMETERS, MAX_COUNT,
    PATIENT_PARAMETERS,
};

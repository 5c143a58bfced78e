//! The memory budget of a run and the estimate it is checked against, before anything large is
//! allocated (the pipeline calls [`check`] once the grid's size is known, before sampling).
//!
//! The budget is the smaller of the physical memory (`MemTotal` in /proc/meminfo) and the
//! process's address-space limit (`RLIMIT_AS`, the soft "Max address space" in
//! /proc/self/limits, which `ulimit -v` sets), so a run under `ulimit -v` is refused with exit 2
//! instead of aborting when an allocation fails. Elsewhere than on Linux, or when neither file
//! can be read, there is no budget. (The files are read as text: the workspace forbids
//! `unsafe`, so no libc calls.)

use crate::{Error, Result};
use tetmesh::Element;

/// Bytes of a whole surface run per sampled vertex (grid vertices, rings x segments x
/// boundaries, plus the caps' interior points): the model (positions, radii, vertex ids,
/// triangles), each region's own mesh, and every file's bytes held in memory until the commit.
/// Measured once as the maximum resident set size (`/usr/bin/time -v`) of `aneumesh idealized`
/// with the default formats (stl, obj, vtk, vtp): 62 MB for 67,200 grid vertices (edge length
/// 1), 167 MB for 193,920 (0.5), 504 MB for 550,400 (0.3): 900 to 970 bytes each, 990 at the
/// margin.
pub const SURFACE_BYTES_PER_VERTEX: f64 = 1000.0;

/// Bytes of a sections run with solids per lofted vertex (every solid's grid vertices and cap
/// points): the solids, the booleans' intermediate meshes, their exact checks and the region
/// files. Measured as above on data/sections/aneupy_makecut.json (two solids, default
/// formats): 123 MB for 22,624 lofted vertices (edge length 1), 322 MB for 64,320 (0.5),
/// 896 MB for 176,880 (0.3), 1.98 GB for 400,800 (0.2): 4.9 to 5.4 kB each.
pub const SOLIDS_BYTES_PER_VERTEX: f64 = 5500.0;

/// Bytes per volume cell on top of the surfaces, by element kind: the mesh (nodes, cells, face
/// blocks, quality) and its default files (msh, vtu and the face vtps) in memory. Measured as
/// above on `--volume KIND` runs minus the surface share: tet4 170 to 190 (1.4M and 10.6M
/// tets, edge lengths 1 and 0.4), tet10 545 to 560 (1.4M and 3.5M), hex8 200 to 260 (0.39M
/// and 3.1M cells). The estimate counts the cells before any are dropped where a layer has zero
/// thickness, about 10% more than are built.
pub fn cell_bytes(kind: Element) -> f64 {
    match kind {
        Element::Tet4 => 200.0,
        Element::Tet10 => 560.0,
        Element::Hex8 => 270.0,
    }
}

/// The allocator's share on top of what is resident: vectors grown by doubling and strings
/// being encoded hold address space before it is touched. A tet4 run of 758 MB resident
/// (estimate 0.92 GB) needed 0.9 to 1.1 GB under `ulimit -v`; 1.25 and the fixed part below
/// (the program, thread stacks, malloc arenas) cover it.
pub const SLACK: f64 = 1.25;
/// The fixed part of a run's memory, bytes (see [`SLACK`]).
pub const FIXED_BYTES: f64 = 64e6;

/// The most memory a run may use, and where that limit comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    /// Bytes; `None`: no limit known.
    pub bytes: Option<f64>,
    /// "physical memory" or "the address-space limit, ulimit -v".
    pub source: &'static str,
}

/// `MemTotal` of /proc/meminfo text, in bytes.
pub fn parse_meminfo(text: &str) -> Option<f64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let mut words = line["MemTotal:".len()..].split_whitespace();
    let value: f64 = words.next()?.parse().ok()?;
    let scale = match words.next() {
        Some("kB") | Some("KB") | Some("kb") => 1024.0,
        Some("MB") => 1024.0 * 1024.0,
        Some("GB") => 1024.0 * 1024.0 * 1024.0,
        None | Some("B") => 1.0,
        Some(_) => return None,
    };
    Some(value * scale).filter(|b| b.is_finite() && *b > 0.0)
}

/// The soft "Max address space" limit of /proc/self/limits text: `Some(None)` when unlimited,
/// `Some(Some(bytes))` when set, `None` when the line is missing or unreadable.
pub fn parse_address_limit(text: &str) -> Option<Option<f64>> {
    let line = text.lines().find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..].split_whitespace().next()?;
    if soft == "unlimited" {
        return Some(None);
    }
    soft.parse::<f64>().ok().filter(|b| b.is_finite() && *b >= 0.0).map(Some)
}

impl Budget {
    /// No limit.
    pub fn unlimited() -> Budget {
        Budget { bytes: None, source: "no limit known" }
    }

    /// The budget from the texts of /proc/meminfo and /proc/self/limits (either may be
    /// missing): the smaller of the two limits they give.
    pub fn from_texts(meminfo: Option<&str>, limits: Option<&str>) -> Budget {
        let physical = meminfo.and_then(parse_meminfo);
        let address = limits.and_then(parse_address_limit).flatten();
        match (physical, address) {
            (Some(p), Some(a)) if a < p => Budget { bytes: Some(a), source: "the address-space limit, ulimit -v" },
            (Some(p), _) => Budget { bytes: Some(p), source: "physical memory" },
            (None, Some(a)) => Budget { bytes: Some(a), source: "the address-space limit, ulimit -v" },
            (None, None) => Budget::unlimited(),
        }
    }

    /// This process's budget (see the module docs).
    pub fn system() -> Budget {
        if cfg!(target_os = "linux") {
            let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
            let limits = std::fs::read_to_string("/proc/self/limits").ok();
            Budget::from_texts(meminfo.as_deref(), limits.as_deref())
        } else {
            Budget::unlimited()
        }
    }
}

/// A run's estimated memory and what it consists of, with the option that asks for most of
/// it (as the user wrote it) and how to ask for less.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Bytes.
    pub bytes: f64,
    /// What was counted ("1.2e9 surface vertices: ...").
    pub what: String,
    /// The option that asks for most of it, its value, and how to ask for less.
    pub field: &'static str,
    /// The option's value, as the message shows it.
    pub value: String,
    /// How to ask for less ("give a larger edge_length").
    pub fix: &'static str,
}

/// Bytes in GB (10^9) or TB, for messages.
pub fn size_text(bytes: f64) -> String {
    if bytes >= 1e12 {
        format!("{:.3} TB", bytes / 1e12)
    } else if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else {
        format!("{:.2} GB", bytes / 1e9)
    }
}

/// Refuses a run whose estimate exceeds the budget, naming the estimate, the budget, its
/// source and the option that raises the estimate.
pub fn check(estimate: &Estimate, budget: &Budget) -> Result<()> {
    match budget.bytes {
        Some(b) if estimate.bytes > b => Err(Error::Input(format!(
            "{} = {}: the run would need about {} of memory ({}), more than the budget of {} ({}); {}",
            estimate.field,
            estimate.value,
            size_text(estimate.bytes),
            estimate.what,
            size_text(b),
            budget.source,
            estimate.fix
        ))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MEMINFO: &str = "MemTotal:       24607472 kB\nMemFree:         1234567 kB\nMemAvailable:   20000000 kB\n";
    const LIMITS_UNLIMITED: &str = "Limit                     Soft Limit           Hard Limit           Units     \n\
Max cpu time              unlimited            unlimited            seconds   \n\
Max file size             unlimited            unlimited            bytes     \n\
Max address space         unlimited            unlimited            bytes     \n\
Max file locks            unlimited            unlimited            locks     \n";
    const LIMITS_4G: &str = "Limit                     Soft Limit           Hard Limit           Units     \n\
Max data size             unlimited            unlimited            bytes     \n\
Max address space         4294967296           unlimited            bytes     \n";

    #[test]
    fn meminfo_total_in_bytes() {
        assert_eq!(parse_meminfo(MEMINFO), Some(24607472.0 * 1024.0));
        assert_eq!(parse_meminfo("MemFree: 12 kB\n"), None);
        assert_eq!(parse_meminfo("MemTotal: lots kB\n"), None);
        assert_eq!(parse_meminfo("MemTotal: 12 parsecs\n"), None);
        assert_eq!(parse_meminfo(""), None);
    }

    #[test]
    fn address_space_limit_soft_value() {
        assert_eq!(parse_address_limit(LIMITS_UNLIMITED), Some(None));
        assert_eq!(parse_address_limit(LIMITS_4G), Some(Some(4294967296.0)));
        assert_eq!(parse_address_limit("Max cpu time unlimited unlimited seconds\n"), None);
        assert_eq!(parse_address_limit("Max address space  garbage  unlimited bytes\n"), None);
    }

    #[test]
    fn budget_is_the_smaller_limit() {
        let physical = 24607472.0 * 1024.0;
        let b = Budget::from_texts(Some(MEMINFO), Some(LIMITS_UNLIMITED));
        assert_eq!(b, Budget { bytes: Some(physical), source: "physical memory" });
        let b = Budget::from_texts(Some(MEMINFO), Some(LIMITS_4G));
        assert_eq!(b.bytes, Some(4294967296.0));
        assert!(b.source.contains("ulimit -v"));
        // A limit above the physical memory does not raise the budget.
        let big = LIMITS_4G.replace("4294967296", "999999999999999");
        assert_eq!(Budget::from_texts(Some(MEMINFO), Some(&big)).bytes, Some(physical));
        assert_eq!(Budget::from_texts(None, Some(LIMITS_4G)).bytes, Some(4294967296.0));
        assert_eq!(Budget::from_texts(None, None), Budget::unlimited());
        assert_eq!(Budget::from_texts(Some("garbage"), Some("garbage")).bytes, None);
    }

    #[test]
    fn refusal_names_estimate_budget_and_field() {
        let e = Estimate {
            bytes: 37e12,
            what: "1.2e10 surface vertices".into(),
            field: "edge_length",
            value: "0.0001".into(),
            fix: "give a larger edge_length",
        };
        let msg = check(&e, &Budget { bytes: Some(23.5e9), source: "physical memory" }).unwrap_err().to_string();
        assert_eq!(
            msg,
            "edge_length = 0.0001: the run would need about 37.000 TB of memory (1.2e10 surface vertices), more than the budget of 23.5 GB (physical memory); give a larger edge_length"
        );
        assert!(check(&e, &Budget::unlimited()).is_ok());
        assert!(check(&Estimate { bytes: 1e9, ..e }, &Budget { bytes: Some(2e9), source: "physical memory" }).is_ok());
    }

    #[test]
    fn this_machine_has_a_budget_on_linux() {
        if cfg!(target_os = "linux") {
            assert!(Budget::system().bytes.is_some_and(|b| b > 0.0));
        }
    }
}

//! `--verbose`: a summary of the run on stderr.

use aneumesh::Report;
use std::path::Path;

pub fn print(report: &Report, out: &Path) {
    match &report.solids {
        Some(solids) => {
            eprintln!("aneumesh: sections mode with {} solids, wrote {}", solids.len(), out.display());
            for r in &report.regions {
                eprintln!(
                    "  {:<12} = {:<28} volume {:>12.3} mm^3  {:>7} triangles",
                    r.name,
                    r.evaluated_as.as_deref().unwrap_or(""),
                    r.volume,
                    r.triangles
                );
            }
        }
        None => {
            eprintln!("aneumesh: {} mode, wrote {}", report.mode, out.display());
            for r in &report.regions {
                eprintln!(
                    "  {:<22} volume {:>12.3} mm^3  area {:>10.3} mm^2  {:>7} triangles",
                    r.name, r.volume, r.area, r.triangles
                );
            }
            let d = report.descriptors.as_ref();
            let num = |f: fn(&aneumesh::report::Descriptors) -> Option<f64>| d.and_then(f).unwrap_or(0.0);
            eprintln!(
                "  D_max {:.3} mm, L_AAA {:.3} mm, beta {:.3}, gamma {:.3}, chi {:.3}",
                num(|d| d.d_max),
                num(|d| d.l_aaa),
                num(|d| d.beta),
                num(|d| d.gamma),
                num(|d| d.chi)
            );
        }
    }
    for w in &report.warnings {
        eprintln!("  warning: {w}");
    }
}

//! `report.json`: what was built, measured on the output (volumes, areas, descriptors, layer
//! thicknesses), how the loft relates to the input stations, and timings. Keys are sorted
//! (serde_json's default map), numbers printed shortest-round-trip, so the report is
//! deterministic apart from `timings_ms`.

use crate::args::Format;
use crate::Case;
use aneumesh_core::VolumeMesh;
use aneumesh_core::{FaceTag, TriMesh};
use serde_json::{json, Value};
use std::path::Path;
use std::time::Duration;
use sweep::{Model, Resolution};

#[allow(clippy::too_many_arguments)]
pub fn build(
    case: &Case,
    model: &Model,
    meshes: &[TriMesh],
    files: &[Vec<String>],
    volume: Option<(&VolumeMesh, &[String])>,
    res: &Resolution,
    formats: &[Format],
    times: [Duration; 4],
) -> Value {
    let mut regions = Vec::new();
    let mut total = 0.0;
    for (i, mesh) in meshes.iter().enumerate() {
        let r = &model.regions[i];
        let volume = mesh.signed_volume();
        total += volume;
        let faces: Vec<Value> = mesh
            .face_id_set()
            .into_iter()
            .map(|id| {
                json!({
                    "id": id,
                    "name": FaceTag::from_id(id).map(|t| t.name()),
                    "area": mesh.area_of(id),
                    "triangles": mesh.face_ids.iter().filter(|&&f| f == id).count(),
                })
            })
            .collect();
        regions.push(json!({
            "name": case.names.file_name(r.region),
            "region": r.region.name(),
            "id": r.region.id(),
            "volume": volume,
            "loft_volume": r.loft_volume,
            "volume_error_relative": (volume - r.loft_volume) / r.loft_volume,
            "area": mesh.area(),
            "triangles": mesh.triangles.len(),
            "vertices": mesh.positions.len(),
            "faces": faces,
            "files": files[i],
        }));
    }
    let d = sweep::descriptors::descriptors(model);
    let nb = model.stack.boundaries.len();
    let layers: Vec<Value> = (1..nb)
        .map(|b| {
            // Thickness on every grid ray (one per ring for a round model); a ring counts as
            // having the layer when any of its rays does.
            let rays = if model.is_round() { 1 } else { model.segments };
            let t = |k: usize, j: usize| model.radius(k, b, j) - model.radius(k, b - 1, j);
            let present: Vec<f64> = (0..model.rings.len())
                .flat_map(|k| (0..rays).map(move |j| (k, j)))
                .map(|(k, j)| t(k, j))
                .filter(|&x| x > 0.0)
                .collect();
            let rings_with = (0..model.rings.len()).filter(|&k| (0..rays).any(|j| t(k, j) > 0.0)).count();
            json!({
                "region": model.stack.regions[b].name(),
                "min_thickness": present.iter().copied().fold(f64::INFINITY, f64::min).min(f64::MAX),
                "max_thickness": present.iter().copied().fold(0.0, f64::max),
                "present_on_rings": rings_with,
            })
        })
        .collect();
    json!({
        "tool": "aneumesh",
        "version": env!("CARGO_PKG_VERSION"),
        "units": "mm",
        "mode": case.mode,
        "inputs": case.inputs,
        "resolution": {
            "edge_length": res.edge_length,
            "segments": model.segments,
            "rings": model.rings.len(),
            "chord_tol": res.chord_tol,
            "interpolation": format!("{:?}", case.loft.interp).to_lowercase(),
            "formats": formats.iter().map(|f| f.to_string()).collect::<Vec<_>>(),
        },
        "regions": regions,
        "total_volume": total,
        "vertices_shared_pool": model.positions.len(),
        "descriptors": {
            "measured_on": "outer_wall",
            "d_max": d.d_max,
            "d_max_arc_length": d.s_d_max,
            "d_pn": d.d_pn,
            "d_dn": d.d_dn,
            "l_aaa": d.l_aaa,
            "r_posterior": d.r_posterior,
            "r_anterior": d.r_anterior,
            "beta": d.beta,
            "gamma": d.gamma,
            "chi": d.chi,
        },
        "layers": layers,
        "profile": {
            "arc_length": model.rings,
            "boundaries": (0..nb).map(|b| model.stack.boundary_tag(b).map(|t| t.name()).unwrap_or_default()).collect::<Vec<_>>(),
            "radii": (0..nb).map(|b| (0..model.rings.len()).map(|k| model.equivalent_radius(k, b)).collect::<Vec<f64>>()).collect::<Vec<_>>(),
            "radii_are": if model.is_round() { "radii" } else { "equivalent radii, sqrt(area / pi), of non-circular sections" },
        },
        "loft": loft_section(case, model),
        "flow_extensions": case.loft.vessel.map(|(a, b)| json!({
            "vessel_arc_lengths": [a, b],
            "inlet_length": a,
            "outlet_length": case.loft.length() - b,
        })),
        "volume_mesh": volume.map(|(v, f)| volume_section(case, v, f)),
        "warnings": warnings(case),
        "timings_ms": {
            "inputs_and_loft": ms(times[0]),
            "sampling_and_regions": ms(times[1] - times[0]),
            "volume_mesh": ms(times[2] - times[1]),
            "encoding": ms(times[3] - times[2]),
        },
    })
}

/// The case's warnings, and where the C2 option's thickness had to be clamped at zero (it
/// rings below zero next to a layer that ends; PCHIP never does).
fn warnings(case: &Case) -> Vec<String> {
    let mut w = case.warnings.clone();
    for (j, s) in case.loft.clamped_thickness(4000) {
        w.push(format!(
            "the C2 interpolant of the layer outside boundary {j} dips below zero thickness (first at arc length {s:.3} mm); it was clamped to zero there, which is only C0. Use the default pchip to avoid it"
        ));
    }
    w
}

/// Counts, volumes and quality of the volume mesh, per region.
fn volume_section(case: &Case, v: &VolumeMesh, files: &[String]) -> Value {
    let t = tetmesh::quality::Thresholds::default();
    let q = tetmesh::quality::quality(v, &t);
    let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let regions: Vec<Value> = q
        .iter()
        .map(|r| {
            json!({
                "id": r.region,
                "name": sweep::cases::region_name(case.names, r.region),
                "cells": r.cells,
                "volume": r.volume,
                "min_cell_volume": r.min_volume,
                "tets": r.tets,
                "min_dihedral_deg": num(r.min_dihedral),
                "dihedral_q01_deg": num(r.dihedral_q01),
                "dihedral_q05_deg": num(r.dihedral_q05),
                "dihedral_median_deg": num(r.dihedral_median),
                "min_radius_ratio": num(r.min_radius_ratio),
                "radius_ratio_q01": num(r.radius_ratio_q01),
                "radius_ratio_median": num(r.radius_ratio_median),
                "tets_below_dihedral": r.below_dihedral,
                "tets_below_radius_ratio": r.below_radius_ratio,
                "hexes_and_wedges": r.hexes_wedges,
                "min_scaled_jacobian": num(r.min_scaled_jacobian),
                "below_scaled_jacobian": r.below_scaled_jacobian,
            })
        })
        .collect();
    let kinds: Vec<Value> = v
        .cells
        .iter()
        .map(|b| json!({"kind": format!("{:?}", b.kind).to_lowercase(), "cells": b.region.len()}))
        .collect();
    json!({
        "nodes": v.nodes.len(),
        "cells": v.cell_count(),
        "cell_blocks": kinds,
        "tagged_faces": v.face_count(),
        "face_ids": v.face_ids(),
        "total_volume": tetmesh::quality::total_volume(v),
        "thresholds": {"min_dihedral_deg": t.min_dihedral_deg, "min_radius_ratio": t.min_radius_ratio, "min_scaled_jacobian": t.min_scaled_jacobian},
        "regions": regions,
        "files": files,
    })
}

fn ms(d: Duration) -> f64 {
    (d.as_secs_f64() * 1e6).round() / 1e3
}

/// How the exact loft relates to the stations, per boundary: the largest deviation from the
/// given radius at the stations (round-off only) and the largest excursion outside the range
/// of the two neighbouring stations between them (0 for the shape-preserving default, which
/// is where it differs from AneuPy's approximating B-spline fit, which passes near but not
/// through the sections and dips below equal neighbours).
fn loft_section(case: &Case, model: &Model) -> Value {
    let loft = &case.loft;
    let nb = loft.boundary_count();
    let mut per_boundary = Vec::new();
    // A round loft is the same at every angle; another is checked on 16 rays.
    let angles: Vec<f64> =
        if loft.is_round() { vec![0.0] } else { (0..16).map(|j| std::f64::consts::TAU * j as f64 / 16.0).collect() };
    // The interpolants of those rays, built once (the table's angle j is 2 pi j / 16).
    let table = loft.table(16);
    let at_s = |s: f64| -> Vec<Vec<f64>> { (0..angles.len()).map(|j| table.radii(s, j)).collect() };
    let stations: Vec<Vec<Vec<f64>>> = loft.stations.iter().map(|st| at_s(st.s)).collect();
    let between: Vec<Vec<(f64, Vec<Vec<f64>>)>> = loft
        .stations
        .windows(2)
        .map(|w| {
            (1..32)
                .map(|k| {
                    let s = w[0].s + (w[1].s - w[0].s) * k as f64 / 32.0;
                    (s, at_s(s))
                })
                .collect()
        })
        .collect();
    for b in 0..nb {
        let mut at_station: f64 = 0.0;
        let mut excursion: f64 = 0.0;
        let mut where_s = 0.0;
        for (i, st) in loft.stations.iter().enumerate() {
            for (ai, &a) in angles.iter().enumerate() {
                let r = st.boundaries[b].radius_at(a);
                at_station = at_station.max((stations[i][ai][b] - r).abs());
                if i + 1 < loft.stations.len() {
                    let rn = loft.stations[i + 1].boundaries[b].radius_at(a);
                    let (lo, hi) = (r.min(rn), r.max(rn));
                    for (s, radii) in &between[i] {
                        let v = radii[ai][b];
                        let e = (lo - v).max(v - hi).max(0.0);
                        if e > excursion {
                            excursion = e;
                            where_s = *s;
                        }
                    }
                }
            }
        }
        per_boundary.push(json!({
            "boundary": b,
            "max_station_deviation": at_station,
            "max_excursion_between_stations": excursion,
            "excursion_arc_length": where_s,
        }));
    }
    json!({
        "stations": loft.stations.len(),
        "station_arc_lengths": loft.stations.iter().map(|s| s.s).collect::<Vec<_>>(),
        "interpolation": format!("{:?}", loft.interp).to_lowercase(),
        "exact_through_stations": true,
        "boundaries": per_boundary,
        "centerline_length": loft.length(),
        "rings_include_every_station": model.rings.len() >= loft.stations.len(),
    })
}

pub fn print_summary(report: &Value, out: &Path) {
    eprintln!("aneumesh: {} mode, wrote {}", report["mode"].as_str().unwrap_or(""), out.display());
    if let Some(regions) = report["regions"].as_array() {
        for r in regions {
            eprintln!(
                "  {:<22} volume {:>12.3} mm^3  area {:>10.3} mm^2  {:>7} triangles",
                r["name"].as_str().unwrap_or(""),
                r["volume"].as_f64().unwrap_or(0.0),
                r["area"].as_f64().unwrap_or(0.0),
                r["triangles"].as_u64().unwrap_or(0)
            );
        }
    }
    let d = &report["descriptors"];
    eprintln!(
        "  D_max {:.3} mm, L_AAA {:.3} mm, beta {:.3}, gamma {:.3}, chi {:.3}",
        d["d_max"].as_f64().unwrap_or(0.0),
        d["l_aaa"].as_f64().unwrap_or(0.0),
        d["beta"].as_f64().unwrap_or(0.0),
        d["gamma"].as_f64().unwrap_or(0.0),
        d["chi"].as_f64().unwrap_or(0.0)
    );
    if let Some(w) = report["warnings"].as_array() {
        for x in w {
            eprintln!("  warning: {}", x.as_str().unwrap_or(""));
        }
    }
}

//! PNG previews of a run: the model with its wall cut away, and the radius profile of every
//! layer boundary (a lofted model, with its descriptors noted) or of every solid (sections
//! with solids, with the regions' volumes noted). Rendered in software (aneumesh-render), so no
//! display is needed; drawn from the [`Report`] and the region surfaces alone, so a finished
//! case folder can be previewed again without rerunning it.

use crate::pipeline::RegionSurface;
use crate::report::Report;
use aneumesh_core::TriMesh;
use aneumesh_render::{Layer, Profile};

/// Width and height of a run's preview, pixels.
pub const DEFAULT_SIZE: (u32, u32) = (1200, 600);

/// Preview PNG bytes from a report and its region surfaces (in report order).
pub fn render(title: &str, report: &Report, surfaces: &[RegionSurface], size: (u32, u32)) -> Vec<u8> {
    let meshes: Vec<(&str, &TriMesh)> = surfaces.iter().map(|s| (s.region.as_str(), &s.mesh)).collect();
    render_meshes(title, report, &meshes, size)
}

/// [`render`] from (region name, surface) pairs.
pub fn render_meshes(title: &str, report: &Report, surfaces: &[(&str, &TriMesh)], size: (u32, u32)) -> Vec<u8> {
    let layers: Vec<Layer> = surfaces
        .iter()
        .map(|(region, mesh)| Layer { name: region, mesh, color: aneumesh_render::region_color(region) })
        .collect();
    let (profiles, notes) = match &report.solids {
        Some(solids) => {
            let n = solids.len().max(2) - 1;
            let profiles = solids
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let t = i as f64 / n as f64;
                    Profile {
                        name: &s.name,
                        color: [(220.0 * (1.0 - t) + 30.0 * t) as u8, 90, (40.0 * (1.0 - t) + 200.0 * t) as u8],
                        s: &s.profile.arc_length,
                        r: &s.profile.radii,
                    }
                })
                .collect();
            let notes = report.regions.iter().map(|r| format!("{} {:.1} mm3", r.name, r.volume)).collect();
            (profiles, notes)
        }
        None => (boundary_profiles(report), descriptor_notes(report)),
    };
    aneumesh_render::preview(title, &layers, &profiles, &notes, size.0, size.1).to_png()
}

fn boundary_profiles(report: &Report) -> Vec<Profile<'_>> {
    let Some(p) = &report.profile else { return Vec::new() };
    p.radii
        .iter()
        .zip(&p.boundaries)
        .enumerate()
        .map(|(b, (r, name))| Profile { name, color: boundary_color(b, p.radii.len()), s: &p.arc_length, r })
        .collect()
}

/// One short figure per line: the plot's legend sits top right, the notes top left.
fn descriptor_notes(report: &Report) -> Vec<String> {
    let d = report.descriptors.as_ref();
    let num = |f: fn(&crate::report::Descriptors) -> Option<f64>| d.and_then(f).unwrap_or(f64::NAN);
    vec![
        format!("D_max {:.2} mm", num(|d| d.d_max)),
        format!("D_pn {:.2} mm", num(|d| d.d_pn)),
        format!("L_AAA {:.2} mm", num(|d| d.l_aaa)),
        format!("beta {:.3}", num(|d| d.beta)),
        format!("gamma {:.3}", num(|d| d.gamma)),
        format!("chi {:.3}", num(|d| d.chi)),
    ]
}

/// Profile colours from the inside out: red for the lumen wall through to dark blue outside.
fn boundary_color(b: usize, n: usize) -> [u8; 3] {
    let t = if n > 1 { b as f64 / (n - 1) as f64 } else { 0.0 };
    [
        (220.0 * (1.0 - t) + 30.0 * t) as u8,
        (50.0 + 80.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
        (40.0 * (1.0 - t) + 200.0 * t) as u8,
    ]
}

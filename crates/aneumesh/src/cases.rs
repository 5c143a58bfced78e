//! Each mode's request turned into the sweep's typed inputs: a loft, its layer stack, the
//! region naming, the report's record of the inputs, and warnings. Every failure names the
//! field and the value.

use crate::request::{Idealized, Options, Patient, Vmtk};
use crate::{Error, Result};
use aneumesh_core::Tolerances;
use centerline::FrameMode;
use glam::DVec3;
use serde_json::json;
use sweep::cases::{self, IdealizedParams, PatientInput, ProfileAxis, RegionSet};
use sweep::{LayerStack, Loft};

/// What a mode hands to the common part of the pipeline.
pub struct Case {
    /// The mode's name, as the report records it.
    pub mode: &'static str,
    /// The resolved inputs, as the report records them.
    pub inputs: serde_json::Value,
    /// The exact loft (flow extensions included once applied).
    pub loft: Loft,
    /// Its layer boundaries and regions.
    pub stack: LayerStack,
    /// The region naming scheme of the files.
    pub names: RegionSet,
    /// Warnings found while reading the inputs.
    pub warnings: Vec<String>,
}

/// The crescent of an eccentric thrombus from its angles (degrees) as radians, or `None` for a
/// concentric one; a width without an angle is an error rather than silently ignored.
fn crescent(angle: Option<f64>, width: Option<f64>) -> Result<Option<(f64, f64)>> {
    match (angle, width) {
        (None, None) => Ok(None),
        (None, Some(w)) => Err(Error::Input(format!(
            "ilt_width = {w}: an eccentric thrombus also needs --ilt-angle, the direction of its thickest part"
        ))),
        (Some(a), w) => Ok(Some((a.to_radians(), w.unwrap_or(180.0).to_radians()))),
    }
}

/// `idealized`: AneuPy's parameters (defaults where unset), or a sac by descriptors.
pub fn idealized(a: &Idealized, o: &Options) -> Result<Case> {
    let d = IdealizedParams::default();
    // An explicit 0 is a 0 (AneuPy's own scripts treat 0 as "use the default").
    let p = IdealizedParams {
        length: a.length.unwrap_or(d.length),
        radius_nondilated: a.radius_nondilated.unwrap_or(d.radius_nondilated),
        radius_dilated: a.radius_dilated.unwrap_or(d.radius_dilated),
        wall_thickness_intima: a.wall_thickness_intima.unwrap_or(d.wall_thickness_intima),
        wall_thickness_media: a.wall_thickness_media.unwrap_or(d.wall_thickness_media),
        wall_thickness_adventitia: a.wall_thickness_adventitia.unwrap_or(d.wall_thickness_adventitia),
        wall_thickness_ilt: a.wall_thickness_ilt.unwrap_or(d.wall_thickness_ilt),
        x_shift: a.x_shift.unwrap_or(d.x_shift),
        y_shift: a.y_shift.unwrap_or(d.y_shift),
    };
    let by_descriptors = [a.d_max, a.l_aaa, a.d_pn, a.d_dn, a.beta, a.gamma, a.chi].iter().any(Option::is_some);
    let names = a.regions;
    let shape = cases::SacShape {
        ellipticity: a.sac_ellipticity.unwrap_or(1.0),
        ellipse_angle: a.sac_ellipse_angle.unwrap_or(0.0).to_radians(),
        ilt_crescent: crescent(a.ilt_angle, a.ilt_width)?,
    };
    if by_descriptors {
        if !shape.is_default() {
            return Err(Error::Input(
                "sac_ellipticity / ilt_angle: shapes by descriptors are circular with a concentric thrombus; give radii to use an elliptic sac or an eccentric thrombus".into(),
            ));
        }
        return descriptor_case(a, &p, o);
    }
    let loft = cases::idealized_shaped(&p, &shape, o.interp)?;
    // The resolved values, so a cohort case and its rerun from the case folder's params.json
    // report the same inputs.
    let inputs = json!({
        "length": p.length,
        "radius_nondilated": p.radius_nondilated,
        "radius_dilated": p.radius_dilated,
        "wall_thickness_intima": p.wall_thickness_intima,
        "wall_thickness_media": p.wall_thickness_media,
        "wall_thickness_adventitia": p.wall_thickness_adventitia,
        "wall_thickness_ILT": p.wall_thickness_ilt,
        "x_shift": p.x_shift,
        "y_shift": p.y_shift,
        "sac_ellipticity": shape.ellipticity,
        "sac_ellipse_angle": shape.ellipse_angle.to_degrees(),
        "ilt_angle": shape.ilt_crescent.map(|c| c.0.to_degrees()),
        "ilt_width": shape.ilt_crescent.map(|c| c.1.to_degrees()),
        "regions": crate::names::Named::name(names),
    });
    Ok(Case { mode: "idealized", inputs, loft, stack: names.stack(), names, warnings: Vec::new() })
}

/// `idealized` with descriptors (D_max, L_AAA, necks, beta, gamma, chi) instead of radii: the
/// sac is solved so that the descriptors measured on the mesh are the requested ones.
fn descriptor_case(a: &Idealized, p: &IdealizedParams, o: &Options) -> Result<Case> {
    // Radii and shifts describe the same thing as the descriptors; both at once is ambiguous.
    for (field, v) in [
        ("radius_nondilated", a.radius_nondilated),
        ("radius_dilated", a.radius_dilated),
        ("x_shift", a.x_shift),
        ("y_shift", a.y_shift),
    ] {
        if let Some(v) = v {
            return Err(Error::Input(format!(
                "{field} = {v}: give either radii and shifts or descriptors (d_max, l_aaa, d_pn, d_dn, beta, gamma, chi), not both"
            )));
        }
    }
    let mut req = sweep::by_descriptors::DescriptorRequest {
        d_max: a.d_max,
        l_aaa: a.l_aaa,
        d_pn: a.d_pn,
        d_dn: a.d_dn,
        beta: a.beta,
        gamma: a.gamma,
        chi: a.chi,
        length: p.length,
        wall_thickness_intima: p.wall_thickness_intima,
        wall_thickness_media: p.wall_thickness_media,
        wall_thickness_adventitia: p.wall_thickness_adventitia,
        wall_thickness_ilt: p.wall_thickness_ilt,
    };
    // Without an explicit length the model grows to hold the requested sac and its necks.
    if a.length.is_none() {
        let r = sweep::by_descriptors::resolve(&req)?;
        req.length = req.length.max(sweep::by_descriptors::min_length(&r).ceil());
    }
    let res = crate::pipeline::resolution(o);
    // The solve samples the model several times at the run's resolution: the budget is checked
    // on its first loft before it starts, as the pipeline checks a loft before sampling it.
    let first = sweep::by_descriptors::initial_loft(&req, o.interp)?;
    let guess = Case {
        mode: "idealized",
        inputs: json!({}),
        loft: first,
        stack: a.regions.stack(),
        names: a.regions,
        warnings: Vec::new(),
    };
    crate::pipeline::check_case_memory(&guess, o)?;
    let (loft, r) = sweep::by_descriptors::sac_from_descriptors(&req, o.interp, &res)?;
    let inputs = json!({
        "by_descriptors": {
            "requested": {"d_max": a.d_max, "l_aaa": a.l_aaa, "d_pn": a.d_pn, "d_dn": a.d_dn, "beta": a.beta, "gamma": a.gamma, "chi": a.chi},
            "resolved": {"d_max": r.d_max, "l_aaa": r.l_aaa, "d_pn": r.d_pn, "d_dn": r.d_dn, "beta": r.beta, "gamma": r.gamma(), "chi": r.chi()},
        },
        "length": req.length,
        "wall_thickness_intima": p.wall_thickness_intima,
        "wall_thickness_media": p.wall_thickness_media,
        "wall_thickness_adventitia": p.wall_thickness_adventitia,
        "wall_thickness_ILT": p.wall_thickness_ilt,
        "regions": crate::names::Named::name(a.regions),
    });
    Ok(Case { mode: "idealized", inputs, loft, stack: a.regions.stack(), names: a.regions, warnings: Vec::new() })
}

/// `vmtk`: a station at every point of the chosen polyline, the lumen radius the array's value
/// times the scale, a wall of constant thickness outside it when asked for.
pub fn vmtk(v: &Vmtk, o: &Options) -> Result<Case> {
    if !(v.radius_scale.is_finite() && v.radius_scale > 0.0) {
        return Err(Error::Input(format!("radius_scale = {}: must be a positive factor", v.radius_scale)));
    }
    let input = cases::RadiusInput {
        centerline: v.centerline.iter().map(|p| DVec3::from_array(*p)).collect(),
        radius: v.radius.iter().map(|r| r * v.radius_scale).collect(),
        frame: v.normal,
        wall_thickness: v.wall_thickness,
    };
    let (loft, stack) = cases::centerline_radii(&input, o.interp).map_err(|e| Error::from(e).prefixed(&v.label))?;
    let mut warnings = Vec::new();
    if v.lines > 1 {
        warnings.push(format!(
            "{}: the file has {} polylines; line {} was used (branched models need the branch tree, not built yet)",
            v.label, v.lines, v.line
        ));
    }
    let inputs = json!({
        "centerlines": v.label,
        "centerline_points": v.centerline.len(),
        "lines": v.lines,
        "line": v.line,
        "radius_array": v.radius_array,
        "radius_scale": v.radius_scale,
        "normal": if v.normal == FrameMode::FixedZ { "z" } else { "tangent" },
        "wall_thickness": v.wall_thickness,
    });
    Ok(Case { mode: "vmtk", inputs, loft, stack, names: RegionSet::Layered, warnings })
}

/// `patient`: the centerline and the two area profiles, scaled as asked.
pub fn patient(a: &Patient, o: &Options, tol: &Tolerances) -> Result<Case> {
    for (field, v) in [("wall_area_scale", a.wall_area_scale), ("lumen_area_scale", a.lumen_area_scale)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::Input(format!("{field} = {v}: must be a positive factor")));
        }
    }
    let pairs = |rows: &[[f64; 2]], scale: f64| rows.iter().map(|r| (r[0], r[1] * scale)).collect::<Vec<_>>();
    let input = PatientInput {
        centerline: a.centerline.iter().map(|p| DVec3::from_array(*p)).collect(),
        smoothing: a.smooth,
        wall_area: pairs(&a.wall_area, a.wall_area_scale),
        lumen_area: pairs(&a.lumen_area, a.lumen_area_scale),
        frame: a.normal,
        wall_thickness: a.wall_thickness,
        ilt_crescent: crescent(a.ilt_angle, a.ilt_width)?,
        profile_axis: a.profile_axis,
    };
    let mut warnings = Vec::new();
    let (loft, stack) = cases::patient(&input, o.interp, tol, &mut warnings)?;
    let inputs = json!({
        "centerline": a.sources.centerline,
        "centerline_points": input.centerline.len(),
        "wall_area": a.sources.wall_area,
        "lumen_area": a.sources.lumen_area,
        "normal": if input.frame == FrameMode::FixedZ { "z" } else { "tangent" },
        "wall_thickness": a.wall_thickness,
        "ilt_angle": a.ilt_angle,
        "ilt_width": input.ilt_crescent.map(|c| c.1.to_degrees()),
        "smooth": a.smooth,
        "wall_area_scale": a.wall_area_scale,
        "lumen_area_scale": a.lumen_area_scale,
        "length_mapping": match a.profile_axis {
            ProfileAxis::ArcLength => "length column scaled so its maximum equals the centerline arc length",
            ProfileAxis::Z => "AneuPy's rule: a station at every centerline point, radii read at its z coordinate on the length column scaled so its maximum equals the centerline arc length, linear between rows and extrapolated beyond them",
        },
    });
    Ok(Case { mode: "patient", inputs, loft, stack, names: RegionSet::Layered, warnings })
}

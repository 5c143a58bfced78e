//! Volume-run policy against slivers at the thrombus's edge, and the volume error's warning.
//!
//! Where a thrombus ends it thins to nothing along the lumen wall (tangentially, with PCHIP),
//! and the volume mesh must keep the surface's triangles there: a region 0.015 mm thick under
//! 0.35 mm triangles can only hold tetrahedra of a few degrees (2.2 degrees on
//! `data/idealized/ilt.json`). No split fixes that, so volume runs trim the knife edge with
//! the sweep's own `ilt_cutoff` mechanism: a thrombus thinner than a tenth of the edge length
//! is treated as absent, which moves the intima's inner surface in by at most that much (0.045%
//! of the intima's volume on `ilt.json`) and leaves its first elements at least that thick.
//! That is the default only: a cut-off the user gives, 0 included, is used as given.

use crate::report::RegionReport;
use crate::request::Options;
use sweep::{Model, Resolution, SweepError};

/// The least thrombus thickness a volume run keeps, as a fraction of the edge length.
pub const VOLUME_ILT_CUTOFF_RATIO: f64 = 0.1;

/// The largest relative error of a region's volume against the exact loft's before the report
/// warns (what the default resolution guarantees).
pub const VOLUME_ERROR_WARN: f64 = 1e-3;

/// The thrombus cut-off a run samples with: the user's as given (a cut-off that is not a
/// valid length too, for the sweep to refuse by name); without one, a tenth of the edge length
/// in volume runs and 0 (all thrombus kept) otherwise.
pub fn ilt_cutoff(o: &Options) -> f64 {
    let valid = |x: f64| x.is_finite() && x >= 0.0;
    match o.ilt_cutoff {
        Some(given) => given,
        None if o.volume.is_some() && valid(o.edge_length) => VOLUME_ILT_CUTOFF_RATIO * o.edge_length,
        None => 0.0,
    }
}

/// The cut-off the user asked for: the given one, or 0 (all thrombus kept).
pub fn user_ilt_cutoff(o: &Options) -> f64 {
    o.ilt_cutoff.unwrap_or(0.0)
}

/// Samples the model; where the volume run's default cut-off would pinch the thrombus (a
/// thickness that dips under it between thicker rings) or leave it out everywhere, samples
/// again with none and says so: a valid thrombus is never refused or lost to the policy.
pub fn sample(
    case: &crate::cases::Case,
    o: &Options,
    res: &Resolution,
    tol: &aneumesh_core::Tolerances,
    warnings: &mut Vec<String>,
) -> Result<Model, SweepError> {
    let user = user_ilt_cutoff(o);
    let raised = res.ilt_cutoff > user;
    let model = sweep::build_model(&case.loft, &case.stack, res, tol);
    let failed = match &model {
        Err(SweepError::Pinch { .. }) => true,
        Ok(m) => lost_ilt(m, user.max(tol.zero_thickness)),
        Err(_) => false,
    };
    if !(raised && failed) {
        return model;
    }
    warnings.push(format!(
        "the volume run's thrombus cut-off of {} mm (a tenth of the edge length, against slivers where it thins out) would pinch or remove the thrombus; it was sampled with ilt_cutoff = {} mm instead, so its thinnest elements may be slivers",
        crate::short(res.ilt_cutoff),
        crate::short(user)
    ));
    sweep::build_model(&case.loft, &case.stack, &Resolution { ilt_cutoff: user, ..*res }, tol)
}

/// A warning for every region whose surface volume is off the exact loft's by more than
/// [`VOLUME_ERROR_WARN`], with what makes it smaller.
pub fn volume_error_warnings(regions: &[RegionReport]) -> Vec<String> {
    regions
        .iter()
        .filter_map(|r| {
            let e = r.volume_error_relative?;
            (e.abs() > VOLUME_ERROR_WARN).then(|| {
                format!(
                    "{}: the surface's volume is {:.3}% off the exact loft's ({} mm^3), more than {}%; a smaller edge_length, more segments or a chord_tol make it smaller",
                    r.name,
                    100.0 * e,
                    r.loft_volume.map_or("?".into(), |v| format!("{v:.6}")),
                    100.0 * VOLUME_ERROR_WARN
                )
            })
        })
        .collect()
}

/// Whether the model has no thrombus region although its thrombus is thicker than `keep`
/// somewhere on the grid (the loft's radii, before merging), so that only a raised cut-off
/// removed it.
fn lost_ilt(m: &Model, keep: f64) -> bool {
    let ilt = aneumesh_core::Region::Ilt;
    let Some(b) = m.stack().regions().iter().position(|&r| r == ilt) else {
        return false;
    };
    if b == 0 || m.regions().iter().any(|r| r.region == ilt) {
        return false;
    }
    let (n, nr) = (m.segments(), m.rings().len());
    (0..nr).any(|k| (0..n).any(|j| m.radius(k, b, j) - m.radius(k, b - 1, j) > keep))
}

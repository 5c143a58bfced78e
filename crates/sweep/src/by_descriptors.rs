//! Idealized sacs specified by their shape descriptors (Kleinstreuer and Li 2006; Salman 2019)
//! instead of by AneuPy's station radii: D_max, L_AAA, the neck diameters D_pn and D_dn, and the
//! ratios beta = r / R, gamma = D_max / L_AAA, chi = D_max / D_pn, any consistent subset.
//!
//! Two steps:
//!
//! 1. `resolve` fills the subset into the five numbers a shape needs (D_max, L_AAA, D_pn, D_dn,
//!    beta), checks that an over-determined request is consistent and that the result can be
//!    built in the requested model length with the requested wall.
//! 2. `sac_from_descriptors` places the stations of a straight sac so that the descriptors that
//!    `descriptors::descriptors` *measures on the model* are the requested ones. D_max, the
//!    neck diameters and beta are stations of the outer wall and come out exact; L_AAA is
//!    measured from a 1% dilation onset on the sampled rings, so the sac length is solved for
//!    with that measurement, at the resolution the model will be built at.
//!
//! All lengths are millimetres, on the OUTER wall (where the descriptors are measured); the wall
//! layers and the thrombus lie inside it.

use crate::descriptors::{descriptors, Descriptors, DILATION_ONSET};
use crate::error::SweepError;
use crate::interp::{Hermite, Interp};
use crate::loft::Loft;
use crate::model::{build_model, LayerStack, Resolution};
use crate::section::{Shape, Station};
use aneumesh_core::{Region, Tolerances};
use centerline::{Centerline, FrameMode};
use glam::{DVec2, DVec3};

/// Neck diameter when nothing in the request determines it (and no distal neck is given): the
/// typical infrarenal neck (GUIDE section 1), mm.
pub const DEFAULT_D_PN: f64 = 20.0;
/// chi = D_max / D_pn when neither D_max nor chi is determined: 2.5, a 50 mm sac on a 20 mm
/// neck, at the size where repair is advised.
pub const DEFAULT_CHI: f64 = 2.5;
/// gamma = D_max / L_AAA when neither L_AAA nor gamma is determined: 0.8, about the aspect of
/// AneuPy's default shape measured the same way.
pub const DEFAULT_GAMMA: f64 = 0.8;
/// Relative tolerance of an over-determined but consistent request (chi given together with
/// D_max and D_pn, gamma with D_max and L_AAA): values typed with 10 significant digits agree.
pub const CONSISTENCY_RTOL: f64 = 1e-9;
/// Each neck is at least this fraction of its own diameter long (5 mm on a 20 mm neck), so the
/// inlet and outlet are straight tube and the onset of the dilation is inside the model.
pub const MIN_NECK_FRACTION: f64 = 0.25;
/// The measured L_AAA must match the request this closely (relative) at the resolution the sac
/// is solved at.
pub const L_AAA_RTOL: f64 = 2e-3;
/// The solver stops early once the measured L_AAA is this close (relative).
const SOLVE_RTOL: f64 = 1e-7;
const MAX_SOLVE_STEPS: usize = 40;
/// Headroom on the continuous estimate of the span between the neck stations when checking the
/// model length before the real measurement is made (the measured span differs from the
/// continuous one by the linear interpolation of the onset between rings, well below this).
const SPAN_MARGIN: f64 = 0.02;

/// A shape by its descriptors. `None` means "not given"; `resolve` documents how each missing
/// value is filled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DescriptorRequest {
    /// Largest outer diameter of the sac, mm.
    pub d_max: Option<f64>,
    /// Dilated length, mm (measured from where the outer diameter first exceeds each neck's by
    /// `DILATION_ONSET`).
    pub l_aaa: Option<f64>,
    /// Proximal (inlet) and distal (outlet) neck outer diameters, mm.
    pub d_pn: Option<f64>,
    pub d_dn: Option<f64>,
    /// r / R at the widest section, in (0, 1]; 1 is symmetric.
    pub beta: Option<f64>,
    /// D_max / L_AAA.
    pub gamma: Option<f64>,
    /// D_max / D_pn.
    pub chi: Option<f64>,
    /// Total model length, mm: the sac is centred with equal necks on both sides.
    pub length: f64,
    /// Wall layers inside the outer wall, from the lumen outwards, and the thrombus at the sac
    /// (full at the widest station, half at the shoulder stations, none at the necks), mm.
    pub wall_thickness_intima: f64,
    pub wall_thickness_media: f64,
    pub wall_thickness_adventitia: f64,
    pub wall_thickness_ilt: f64,
}

impl Default for DescriptorRequest {
    /// Nothing given (so `resolve` fills every default), a 100 mm model, AneuPy's default wall
    /// (1 mm per layer, no thrombus).
    fn default() -> Self {
        DescriptorRequest {
            d_max: None,
            l_aaa: None,
            d_pn: None,
            d_dn: None,
            beta: None,
            gamma: None,
            chi: None,
            length: 100.0,
            wall_thickness_intima: 1.0,
            wall_thickness_media: 1.0,
            wall_thickness_adventitia: 1.0,
            wall_thickness_ilt: 0.0,
        }
    }
}

/// The request after filling the subset: everything a shape needs. gamma and chi follow as
/// `d_max / l_aaa` and `d_max / d_pn`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolved {
    pub d_max: f64,
    pub l_aaa: f64,
    pub d_pn: f64,
    pub d_dn: f64,
    pub beta: f64,
}

impl Resolved {
    pub fn gamma(&self) -> f64 {
        self.d_max / self.l_aaa
    }
    pub fn chi(&self) -> f64 {
        self.d_max / self.d_pn
    }
}

/// Where a resolved value came from, for error messages.
#[derive(Clone, Debug)]
enum Source {
    Given,
    Derived(String),
    Default(String),
}

#[derive(Clone, Debug)]
struct Value {
    v: f64,
    src: Source,
}

impl Value {
    fn given(v: f64) -> Value {
        Value { v, src: Source::Given }
    }
    fn describe(&self, name: &str) -> String {
        match &self.src {
            Source::Given => format!("{name} = {} (given)", self.v),
            Source::Derived(how) => format!("{name} = {} (from {how})", self.v),
            Source::Default(why) => format!("{name} = {} (default: {why})", self.v),
        }
    }
}

fn check_positive(field: &str, v: Option<f64>, unit: &str) -> Result<(), SweepError> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            Err(SweepError::input(field, x, format!("must be a positive number{unit}")))
        }
        _ => Ok(()),
    }
}

/// A given size within `MIN_LENGTH` and `MAX_LENGTH` mm (see their docs).
fn check_bounded(field: &str, v: Option<f64>) -> Result<(), SweepError> {
    use crate::loft::{MAX_LENGTH, MIN_LENGTH};
    match v {
        Some(x) if !(MIN_LENGTH..=MAX_LENGTH).contains(&x) => Err(SweepError::input(
            field,
            crate::model::short(x),
            format!("must be between {MIN_LENGTH} and {MAX_LENGTH} mm"),
        )),
        _ => Ok(()),
    }
}

fn check_thickness(field: &str, v: f64) -> Result<(), SweepError> {
    if !(v.is_finite() && v >= 0.0) {
        Err(SweepError::input(field, v, "must be zero or a positive number of millimetres"))
    } else if v != 0.0 {
        check_bounded(field, Some(v))
    } else {
        Ok(())
    }
}

/// Fills the subset and checks it. The relations are chi = d_max / d_pn and
/// gamma = d_max / l_aaa; values are filled in this order, each step using everything known so
/// far:
///
/// 1. From what is given: d_max = chi * d_pn, else d_max = gamma * l_aaa; d_pn = d_max / chi;
///    l_aaa = d_max / gamma (repeated until nothing changes).
/// 2. d_pn, if still unknown: d_dn when that is given (straight necks), else `DEFAULT_D_PN`
///    (20 mm). Then step 1 again.
/// 3. d_max, if still unknown (so chi was not given): `DEFAULT_CHI` * d_pn (2.5, so 50 mm on a
///    20 mm neck). Then step 1 again.
/// 4. l_aaa, if still unknown (so gamma was not given): d_max / `DEFAULT_GAMMA` (0.8).
/// 5. d_dn defaults to d_pn; beta to 1 (symmetric).
///
/// A relation whose three values are all known (given or filled) must hold to
/// `CONSISTENCY_RTOL`; otherwise the error names the fields, their values and where each came
/// from. Also rejected, each naming the field: non-finite or non-positive sizes and ratios,
/// beta outside (0, 1], a sac that is not wider than both necks by more than the dilation
/// onset (1%), a wall and thrombus that leave no lumen at some station, and a model `length`
/// too short for the sac plus a neck of `MIN_NECK_FRACTION` of its diameter each side (the
/// message gives the length that is enough; `min_length` computes it).
///
/// In the code: `check_request` (each given value), `fill` (steps 1 to 4), the range of the
/// filled values, `check_consistent`, step 5, `check_sac`, `check_lumen`, then the length.
pub fn resolve(req: &DescriptorRequest) -> Result<Resolved, SweepError> {
    check_request(req)?;
    let filled = fill(req);
    let Filled { d_max, l_aaa, d_pn, .. } = &filled;
    // Filled values can still be out of range (a product of huge inputs overflows).
    for (name, v) in [("d_max", d_max), ("l_aaa", l_aaa), ("d_pn", d_pn)] {
        if !(v.v.is_finite() && v.v > 0.0) {
            return Err(SweepError::input(
                name,
                v.v,
                format!("must come out as a positive, finite number of millimetres ({})", v.describe(name)),
            ));
        }
    }
    check_consistent(&filled)?;
    let d_dn = match req.d_dn {
        Some(v) => Value::given(v),
        None => Value { v: d_pn.v, src: Source::Default("d_pn (equal necks)".into()) },
    };
    let r = Resolved { d_max: d_max.v, l_aaa: l_aaa.v, d_pn: d_pn.v, d_dn: d_dn.v, beta: req.beta.unwrap_or(1.0) };
    check_sac(&r, d_max, d_pn, &d_dn)?;
    check_lumen(req, &r)?;
    let need = min_length(&r);
    if req.length < need {
        return Err(length_error(req.length, &r, continuous_span_factor(&r) * r.l_aaa, need));
    }
    Ok(r)
}

/// Each given value on its own: sizes and ratios positive and finite, beta in (0, 1], the
/// model length positive, the wall and thrombus thicknesses zero or positive.
fn check_request(req: &DescriptorRequest) -> Result<(), SweepError> {
    for (f, v) in [("d_max", req.d_max), ("l_aaa", req.l_aaa), ("d_pn", req.d_pn), ("d_dn", req.d_dn)] {
        check_positive(f, v, " of millimetres")?;
        check_bounded(f, v)?;
    }
    check_positive("gamma", req.gamma, " (D_max / L_AAA)")?;
    check_positive("chi", req.chi, " (D_max / D_pn; above 1 for a dilation)")?;
    if let Some(b) = req.beta {
        if !(b.is_finite() && b > 0.0 && b <= 1.0) {
            return Err(SweepError::input(
                "beta",
                b,
                "must be in (0, 1]: beta = r / R, the posterior over the anterior distance from the undilated axis to the wall at the widest section (1 is symmetric)",
            ));
        }
    }
    if !(req.length.is_finite() && req.length > 0.0) {
        return Err(SweepError::input("length", req.length, "must be a positive number of millimetres"));
    }
    check_bounded("length", Some(req.length))?;
    check_thickness("wall_thickness_intima", req.wall_thickness_intima)?;
    check_thickness("wall_thickness_media", req.wall_thickness_media)?;
    check_thickness("wall_thickness_adventitia", req.wall_thickness_adventitia)?;
    check_thickness("wall_thickness_ILT", req.wall_thickness_ilt)
}

/// The request's sizes after filling (steps 1 to 4 of `resolve`), each with where it came
/// from, and the given ratios.
struct Filled {
    d_max: Value,
    l_aaa: Value,
    d_pn: Value,
    chi: Option<Value>,
    gamma: Option<Value>,
}

/// Step 1, the relations chi = d_max / d_pn and gamma = d_max / l_aaa, until nothing changes
/// (at most three values can be filled).
fn propagate(
    chi: &Option<Value>,
    gamma: &Option<Value>,
    d_max: &mut Option<Value>,
    l_aaa: &mut Option<Value>,
    d_pn: &mut Option<Value>,
) {
    loop {
        let mut changed = false;
        if d_max.is_none() {
            if let (Some(c), Some(p)) = (chi, &*d_pn) {
                *d_max = Some(Value { v: c.v * p.v, src: Source::Derived(format!("chi * d_pn = {} * {}", c.v, p.v)) });
                changed = true;
            } else if let (Some(g), Some(l)) = (gamma, &*l_aaa) {
                *d_max =
                    Some(Value { v: g.v * l.v, src: Source::Derived(format!("gamma * l_aaa = {} * {}", g.v, l.v)) });
                changed = true;
            }
        }
        if let Some(m) = &*d_max {
            if d_pn.is_none() {
                if let Some(c) = chi {
                    *d_pn =
                        Some(Value { v: m.v / c.v, src: Source::Derived(format!("d_max / chi = {} / {}", m.v, c.v)) });
                    changed = true;
                }
            }
            if l_aaa.is_none() {
                if let Some(g) = gamma {
                    *l_aaa = Some(Value {
                        v: m.v / g.v,
                        src: Source::Derived(format!("d_max / gamma = {} / {}", m.v, g.v)),
                    });
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
}

/// Steps 1 to 4 of `resolve`: the relations, then the defaults of d_pn, d_max and l_aaa in
/// that order, each followed by the relations again.
fn fill(req: &DescriptorRequest) -> Filled {
    let chi = req.chi.map(Value::given);
    let gamma = req.gamma.map(Value::given);
    let mut d_max = req.d_max.map(Value::given);
    let mut l_aaa = req.l_aaa.map(Value::given);
    let mut d_pn = req.d_pn.map(Value::given);
    // Step 1.
    propagate(&chi, &gamma, &mut d_max, &mut l_aaa, &mut d_pn);
    // Step 2.
    let d_pn = match d_pn {
        Some(p) => p,
        None => {
            let p = match req.d_dn {
                Some(v) => Value {
                    v,
                    src: Source::Default("the distal neck diameter d_dn, as nothing else determines d_pn".into()),
                },
                None => Value {
                    v: DEFAULT_D_PN,
                    src: Source::Default(format!("{DEFAULT_D_PN} mm, as nothing determines it")),
                },
            };
            let mut d_pn = Some(p);
            propagate(&chi, &gamma, &mut d_max, &mut l_aaa, &mut d_pn);
            d_pn.expect("propagate never clears a value")
        }
    };
    // Step 3. (d_pn is known now, so the relations can only fill l_aaa.)
    let d_max = match d_max {
        Some(m) => m,
        None => {
            let p = d_pn.v;
            let m = Value { v: DEFAULT_CHI * p, src: Source::Default(format!("chi = {DEFAULT_CHI} times d_pn = {p}")) };
            let mut d_max = Some(m);
            let mut d_pn = Some(d_pn.clone());
            propagate(&chi, &gamma, &mut d_max, &mut l_aaa, &mut d_pn);
            d_max.expect("propagate never clears a value")
        }
    };
    // Step 4.
    let l_aaa = l_aaa.unwrap_or_else(|| Value {
        v: d_max.v / DEFAULT_GAMMA,
        src: Source::Default(format!("d_max / gamma with gamma = {DEFAULT_GAMMA}")),
    });
    Filled { d_max, l_aaa, d_pn, chi, gamma }
}

/// Consistency of over-determined relations. A filled value satisfies its own relation by
/// construction (to round-off), so only independent information can fail here.
fn check_consistent(f: &Filled) -> Result<(), SweepError> {
    let agree = |a: f64, b: f64| (a - b).abs() <= CONSISTENCY_RTOL * a.abs().max(b.abs());
    for (ratio_name, ratio, num, den, den_name) in
        [("chi", &f.chi, &f.d_max, &f.d_pn, "d_pn"), ("gamma", &f.gamma, &f.d_max, &f.l_aaa, "l_aaa")]
    {
        if let Some(c) = ratio {
            let got = num.v / den.v;
            if !agree(got, c.v) {
                return Err(SweepError::input(
                    format!("d_max, {den_name}, {ratio_name}"),
                    format!("{}, {}, {}", num.v, den.v, c.v),
                    format!(
                        "inconsistent: the relation {ratio_name} = d_max / {den_name} gives {got} for {} and {}, not {}. Give any two of the three, or make them agree to {CONSISTENCY_RTOL:e} relative",
                        num.describe("d_max"),
                        den.describe(den_name),
                        c.describe(ratio_name)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A sac: wider than both necks by more than the onset, or it has no measurable L_AAA.
fn check_sac(r: &Resolved, d_max: &Value, d_pn: &Value, d_dn: &Value) -> Result<(), SweepError> {
    let neck = r.d_pn.max(r.d_dn);
    // (All values are finite and positive here.)
    if r.d_max <= neck * (1.0 + DILATION_ONSET) {
        return Err(SweepError::input(
            "d_max",
            d_max.v,
            format!(
                "there is no sac ({}): d_max must exceed both neck diameters ({}, {}) by more than the {}% dilation onset at which L_AAA is measured, so more than {} mm (chi > {})",
                d_max.describe("d_max"),
                d_pn.describe("d_pn"),
                d_dn.describe("d_dn"),
                100.0 * DILATION_ONSET,
                neck * (1.0 + DILATION_ONSET),
                neck * (1.0 + DILATION_ONSET) / r.d_pn
            ),
        ));
    }
    Ok(())
}

/// The lumen must keep a positive radius at every station (the thrombus is full at the sac
/// station and half at the shoulder stations, the wall everywhere).
fn check_lumen(req: &DescriptorRequest, r: &Resolved) -> Result<(), SweepError> {
    let wall = req.wall_thickness_intima + req.wall_thickness_media + req.wall_thickness_adventitia;
    let ilt = req.wall_thickness_ilt;
    for (name, outer, t_ilt) in [
        ("the proximal neck", 0.5 * r.d_pn, 0.0),
        ("the distal neck", 0.5 * r.d_dn, 0.0),
        ("the proximal shoulder station", 0.25 * (r.d_pn + r.d_max), 0.5 * ilt),
        ("the distal shoulder station", 0.25 * (r.d_dn + r.d_max), 0.5 * ilt),
        ("the sac", 0.5 * r.d_max, ilt),
    ] {
        if outer - wall - t_ilt <= 0.0 {
            let (field, value) = if t_ilt > 0.0 && outer - wall > 0.0 {
                ("wall_thickness_ILT".to_string(), format!("{ilt}"))
            } else {
                (
                    "wall_thickness_intima, wall_thickness_media, wall_thickness_adventitia".to_string(),
                    format!(
                        "{}, {}, {}",
                        req.wall_thickness_intima, req.wall_thickness_media, req.wall_thickness_adventitia
                    ),
                )
            };
            return Err(SweepError::input(
                field,
                value,
                format!(
                    "leaves no lumen at {name}: the outer radius there is {outer} mm, the wall takes {wall} mm and the thrombus {t_ilt} mm; thinner layers or larger diameters fix it"
                ),
            ));
        }
    }
    Ok(())
}

/// The shortest model `length` that holds the resolved sac: the span between the two neck
/// stations (longer than L_AAA, because the shoulders leave the necks with zero slope and cross
/// the 1% onset some way in), with a small margin for the measurement on rings, plus a neck of
/// `MIN_NECK_FRACTION` of the larger neck diameter on each side (the sac is centred). NaN for
/// a `Resolved` with non-finite values (one from [`resolve`] never has them).
pub fn min_length(r: &Resolved) -> f64 {
    let span = continuous_span_factor(r) * r.l_aaa * (1.0 + SPAN_MARGIN);
    span + 2.0 * MIN_NECK_FRACTION * r.d_pn.max(r.d_dn)
}

fn length_error(length: f64, r: &Resolved, span: f64, need: f64) -> SweepError {
    SweepError::input(
        "length",
        length,
        format!(
            "too short for this sac: with l_aaa = {} mm the dilated part spans about {:.1} mm between the stations where it leaves the necks (the shoulders cross the {}% dilation onset some way in), and each neck needs at least {} mm ({} of its diameter); give a length of at least {} mm",
            r.l_aaa,
            span,
            100.0 * DILATION_ONSET,
            MIN_NECK_FRACTION * r.d_pn.max(r.d_dn),
            MIN_NECK_FRACTION,
            need.ceil()
        ),
    )
}

/// The outer-wall stations of the sac, the span between the neck stations being `span` and the
/// sac centred at `mid` (both mm). (name, arc length, outer radius, fraction of the sac's centre
/// offset and thrombus thickness.)
fn outer_layout(r: &Resolved, mid: f64, span: f64, length: f64) -> Vec<(&'static str, f64, f64, f64)> {
    let (rp, rs, rd) = (0.5 * r.d_pn, 0.5 * r.d_max, 0.5 * r.d_dn);
    let (za, zb) = (mid - 0.5 * span, mid + 0.5 * span);
    vec![
        ("inlet", 0.0, rp, 0.0),
        ("proximal neck", za, rp, 0.0),
        ("proximal shoulder", 0.5 * (za + mid), 0.5 * (rp + rs), 0.5),
        ("sac", mid, rs, 1.0),
        ("distal shoulder", 0.5 * (mid + zb), 0.5 * (rs + rd), 0.5),
        ("distal neck", zb, rd, 0.0),
        ("outlet", length, rd, 0.0),
    ]
}

/// Where the continuous PCHIP outer wall crosses the dilation onset on each side, as fractions
/// of the span between the neck stations (from the proximal one). The necks are flat, so PCHIP's
/// slopes at the neck stations are zero whatever the neck lengths, and the shoulder and sac
/// stations scale with the span: the profile is the same function of (s - z_a) / span for every
/// span, so these fractions, and L_AAA / span, depend on the diameters only.
fn continuous_lengths(r: &Resolved) -> (f64, f64) {
    // The unit span [0, 1] centred at 1/2, with necks of 1/2 before and after (their length
    // does not matter). outer_layout puts the inlet at 0, which is the neck station here, so
    // the inlet moves to -1/2.
    let l = outer_layout(r, 0.5, 1.0, 1.5);
    let mut x: Vec<f64> = l.iter().map(|p| p.1).collect();
    x[0] = -0.5;
    let y: Vec<f64> = l.iter().map(|p| p.2).collect();
    // The layout's knots always increase; only a `Resolved` with non-finite diameters (not one
    // from `resolve`) is refused, and then the crossings are unknown.
    let Ok(f) = Hermite::new(&x, &y, Interp::Pchip) else { return (f64::NAN, f64::NAN) };
    let cross = |a: f64, b: f64, level: f64| {
        // f - level changes sign once on [a, b] (monotone shoulder).
        let (mut lo, mut hi) = (a, b);
        let rising = f.eval(b) > f.eval(a);
        for _ in 0..80 {
            let m = 0.5 * (lo + hi);
            if (f.eval(m) > level) == rising {
                hi = m;
            } else {
                lo = m;
            }
        }
        0.5 * (lo + hi)
    };
    let lo = cross(0.0, 0.5, 0.5 * r.d_pn * (1.0 + DILATION_ONSET));
    let hi = cross(0.5, 1.0, 0.5 * r.d_dn * (1.0 + DILATION_ONSET));
    (lo, hi)
}

/// Span between the neck stations per mm of continuous L_AAA.
fn continuous_span_factor(r: &Resolved) -> f64 {
    let (lo, hi) = continuous_lengths(r);
    1.0 / (hi - lo)
}

/// The loft of a sac whose neck stations are `span` apart.
fn sac_loft(r: &Resolved, req: &DescriptorRequest, span: f64, interp: Interp) -> Result<Loft, SweepError> {
    let length = req.length;
    let e = 0.5 * r.d_max * (1.0 - r.beta) / (1.0 + r.beta);
    let (ti, tm, ta, tt) =
        (req.wall_thickness_intima, req.wall_thickness_media, req.wall_thickness_adventitia, req.wall_thickness_ilt);
    let stations = outer_layout(r, 0.5 * length, span, length)
        .into_iter()
        .map(|(name, s, outer, frac)| {
            // Inwards from the measured outer wall: adventitia, media, intima, thrombus.
            let r3 = outer - ta;
            let r2 = r3 - tm;
            let r1 = r2 - ti;
            let r0 = r1 - frac * tt;
            Station {
                name: name.to_string(),
                s,
                center: DVec2::new(frac * e, 0.0),
                boundaries: [r0, r1, r2, r3, outer].map(|radius| Shape::Circle { radius }).to_vec(),
            }
        })
        .collect();
    let cl = Centerline::straight(DVec3::ZERO, DVec3::new(0.0, 0.0, length))
        .map_err(|e| SweepError::input("length", length, e.to_string()))?;
    Loft::new(cl, FrameMode::RotationMinimising, stations, interp)
}

/// Measures the loft as report.json does. The rings (and so the measurement) depend only on the
/// loft, the resolution and the innermost and outermost selected boundaries, which are the lumen
/// wall and the outer wall for every `RegionSet`; so the two-boundary stack used here gives the
/// very rings the full model has, at less than half the cost.
fn measure(loft: &Loft, res: &Resolution) -> Result<Descriptors, SweepError> {
    let stack = LayerStack::known(vec![0, 4], vec![Region::Lumen, Region::Wall]);
    let model = build_model(loft, &stack, res, &Tolerances::default())?;
    Ok(descriptors(&model))
}

/// The loft the solve of [`sac_from_descriptors`] starts from (the span of the continuous
/// profile): its grid is the size of every model the solve samples, to within the span's small
/// correction, so a caller can check a memory budget against it before the solve.
pub fn initial_loft(req: &DescriptorRequest, interp: Interp) -> Result<Loft, SweepError> {
    let r = resolve(req)?;
    sac_loft(&r, req, continuous_span_factor(&r) * r.l_aaa, interp)
}

/// A straight idealized sac (centerline along z, from 0 to `req.length`) with the five-boundary
/// stack of `cases::idealized` (lumen, thrombus/intima, intima/media, media/adventitia, outer),
/// so `RegionSet::stack()` applies unchanged.
///
/// Stations of the outer wall, AneuPy's pattern with the sac length free: the inlet and the
/// proximal neck station (d_pn / 2), a shoulder station halfway in radius, the sac station
/// (d_max / 2), a distal shoulder station halfway, the distal neck station and the outlet
/// (d_dn / 2); the shoulder stations sit halfway between the sac and neck stations and the sac
/// is centred in the model. The sac station's centre is offset by e = R (1 - beta) / (1 + beta)
/// in +x (frame normal), half of it at the shoulder stations, none at the necks, as AneuPy's
/// shift. The inner boundaries are the outer wall minus the adventitia, media and intima
/// thicknesses, and the lumen is the intima minus the thrombus (full thickness at the sac
/// station, half at the shoulders, none at the necks).
///
/// So D_max = 2R (the sac station is a ring, and PCHIP never exceeds its stations), D_pn, D_dn
/// (the end rings) and beta ((R - e) / (R + e) at the widest ring, about the axis through the
/// centred inlet and outlet) are exact by construction. L_AAA is measured from the 1% onset
/// interpolated between rings, so the span between the neck stations is solved for: a
/// secant / bisection iteration on the span, each step building the model at `res` and
/// measuring it with `descriptors::descriptors`, until the measured L_AAA is within
/// `L_AAA_RTOL` (in practice within 1e-7) of the request. Built at a different resolution,
/// L_AAA moves by the ring spacing's effect on the onset (well below 1%).
///
/// `Interp::C2` goes through the same solve. The natural cubic can overshoot its stations
/// (then the widest ring is not the sac station and D_max, beta would not be the requested
/// ones), so every descriptor is checked on the final measurement, and a miss is
/// `SweepError::Overshoot`, which names it and suggests pchip; on the shapes tested it matches
/// as well as pchip. Errors: those of `resolve` (all `SweepError::Input`), a `length` too short
/// for the solved span (Input), an L_AAA that cannot be matched (`SweepError::LaaaNotMatched`),
/// and those of `build_model`.
pub fn sac_from_descriptors(
    req: &DescriptorRequest,
    interp: Interp,
    res: &Resolution,
) -> Result<(Loft, Resolved), SweepError> {
    let r = resolve(req)?;
    res.validate()?;
    let l = r.l_aaa;
    let max_span = req.length - 2.0 * MIN_NECK_FRACTION * r.d_pn.max(r.d_dn);
    let fits = |span: f64| -> Result<(), SweepError> {
        if span > max_span {
            let need = span * (1.0 + SPAN_MARGIN) + 2.0 * MIN_NECK_FRACTION * r.d_pn.max(r.d_dn);
            return Err(length_error(req.length, &r, span, need));
        }
        Ok(())
    };

    // g(span) = measured L_AAA / requested - 1. The measured L_AAA is nearly proportional to the
    // span (exactly, for the continuous profile, see `continuous_lengths`), so the first steps
    // are Newton steps on that model; once the root is bracketed, the secant of the bracket
    // (regula falsi), falling back to bisection when it does not shrink the bracket. The ring
    // counts change in steps with the span, so the measurement can jump by a tiny amount; the
    // bracket still closes onto the best span.
    let mut span = continuous_span_factor(&r) * l;
    let mut below: Option<(f64, f64)> = None;
    let mut above: Option<(f64, f64)> = None;
    let mut best: Option<(f64, f64)> = None; // (|g|, span)
    let mut last_side = 0i32;
    for _ in 0..MAX_SOLVE_STEPS {
        fits(span)?;
        let loft = sac_loft(&r, req, span, interp)?;
        let g = measure(&loft, res)?.l_aaa / l - 1.0;
        if !matches!(best, Some(b) if b.0 <= g.abs()) {
            best = Some((g.abs(), span));
        }
        if g.abs() <= SOLVE_RTOL {
            break;
        }
        let side = if g < 0.0 { -1 } else { 1 };
        if g < 0.0 {
            below = Some((span, g));
        } else {
            above = Some((span, g));
        }
        span = match (below, above) {
            (Some(a), Some(b)) => {
                if (b.0 - a.0).abs() <= 1e-12 * span {
                    break;
                }
                // When two evaluations in a row fall on one side the secant is stalling (regula
                // falsi's one-sided convergence); bisect instead.
                let secant = a.0 - a.1 * (b.0 - a.0) / (b.1 - a.1);
                let (lo, hi) = (a.0.min(b.0), a.0.max(b.0));
                if side == last_side || !(secant > lo && secant < hi) {
                    0.5 * (lo + hi)
                } else {
                    secant
                }
            }
            _ => span / (1.0 + g),
        };
        last_side = side;
    }
    let (err, span) = best.unwrap();
    let loft = sac_loft(&r, req, span, interp)?;
    let d = measure(&loft, res)?;
    if err > L_AAA_RTOL {
        return Err(SweepError::LaaaNotMatched { requested: l, measured: d.l_aaa });
    }
    // The construction makes these exact with PCHIP; a failure means the interpolant
    // overshot its stations (possible with C2).
    let exact = 1e-9;
    for (name, want, got) in
        [("d_max", r.d_max, d.d_max), ("d_pn", r.d_pn, d.d_pn), ("d_dn", r.d_dn, d.d_dn), ("beta", r.beta, d.beta)]
    {
        if (got - want).abs() > exact * want {
            return Err(SweepError::Overshoot { descriptor: name, measured: got, requested: want, interp });
        }
    }
    Ok((loft, r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_span_factor_is_above_one_and_invariant() {
        let r = Resolved { d_max: 50.0, l_aaa: 70.0, d_pn: 20.0, d_dn: 20.0, beta: 1.0 };
        let f = continuous_span_factor(&r);
        assert!(f > 1.0 && f < 1.5, "{f}");
        // The loft's own profile crosses the onset where the normalised one says.
        let req = DescriptorRequest { d_max: Some(50.0), l_aaa: Some(70.0), ..Default::default() };
        let span = f * 70.0;
        let loft = sac_loft(&r, &req, span, Interp::Pchip).unwrap();
        let za = 50.0 - 0.5 * span;
        let (lo, _) = continuous_lengths(&r);
        let s = za + lo * span;
        assert!((loft.radius(s, 4) - 10.0 * (1.0 + DILATION_ONSET)).abs() < 1e-9);
    }
}

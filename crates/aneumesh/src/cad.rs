//! CAD export of a lofted model: each selected layer boundary of the loft as a NURBS tube
//! (`aneumesh_cad::Tube`), each region as closed B-rep solids between two of them, written as
//! STEP and IGES.
//!
//! Exact where the loft is: on a centerline whose section frames do not turn (straight, or
//! horizontal sections) with circular sections and the PCHIP interpolant, a boundary point is
//! `origin(s) + N (c_u(s) + r(s) cos t) + B (c_v(s) + r(s) sin t)` with cubic Hermite profiles and
//! a constant frame: the tensor product of the Hermite form in s and a rational quadratic circle,
//! rows at the stations (and every ring, which only inserts knots). Anything else (ellipses,
//! Fourier sections, contours, an eccentric thrombus, a bend's rotating frames) is interpolated:
//! a bicubic Hermite surface through the exact loft's points on the model's grid, with
//! derivatives by finite differences of the exact loft, and its largest distance from the loft,
//! measured half-way between grid lines, reported per region.

use crate::cases::Case;
use crate::request::Format;
use crate::{Error, Result};
use aneumesh_cad::step::{self, Body};
use aneumesh_cad::tube::{circle, circle_knots, hermite_drow, hermite_knots, hermite_row};
use aneumesh_cad::{layer_solid, Plane, Solid, Tube};
use aneumesh_io::OutputSet;
use centerline::Frame;
use glam::{DVec2, DVec3, DVec4};
use std::f64::consts::TAU;
use sweep::loft::AngleTable;
use sweep::Model;

/// Rational quadratic arcs per exact circle: the same circle as four arcs, but OpenCASCADE's
/// mass properties (gmsh's `getMass`, FreeCAD's volume) integrate with a fixed order per span
/// and are only about 2e-3 exact on four, 3e-5 on sixteen.
const ARCS: usize = 16;

/// What the CAD files of one region are.
#[derive(Clone, Debug, PartialEq)]
pub struct CadRegion {
    /// `exact` or `interpolated`.
    pub kind: &'static str,
    /// Largest distance measured between the file's surfaces and the exact loft, mm.
    pub max_deviation_mm: f64,
    /// The files written for the region.
    pub files: Vec<String>,
}

/// Whether the formats ask for CAD files.
pub fn wanted(formats: &[Format]) -> bool {
    formats.iter().any(|f| matches!(f, Format::Step | Format::Iges))
}

/// Builds every region's solids and adds `<region>.step`, `<region>.igs` and `model.step` (as
/// `formats` asks) to `out`; returns one entry per model region, in model order.
pub fn add(out: &mut OutputSet, case: &Case, model: &Model, formats: &[Format]) -> Result<Vec<CadRegion>> {
    let (tubes, exact, deviation) = tubes(case, model)?;
    // Every face is split where any layer starts or ends, so a region's side is made of the very
    // faces of its neighbours (the wall over a thrombus: lumen wall, thrombus surface, lumen wall),
    // and at every station: OpenCASCADE's mass properties integrate a face at a fixed order, so
    // one face per station interval makes them about 50 times closer (default case: 2.4e-3 off
    // on one face per tube).
    let stations: Vec<usize> =
        case.loft.stations().iter().filter_map(|st| tubes[0].u.iter().position(|&u| u == st.s)).collect();
    let mut splits: Vec<usize> = (1..tubes.len())
        .flat_map(|b| runs(&tubes[b], Some(&tubes[b - 1])))
        .flat_map(|(a, b)| [a, b])
        .chain(stations)
        .collect();
    splits.sort_unstable();
    splits.dedup();
    let mut bodies: Vec<Body> = Vec::new();
    let mut regions = Vec::new();
    for r in model.regions() {
        let ri = model.stack().regions().iter().position(|&x| x == r.region).unwrap_or(0);
        let name = case.names.file_name(r.region).to_string();
        let inner = (ri > 0).then(|| &tubes[ri - 1]);
        let solids: Vec<Solid> = runs(&tubes[ri], inner)
            .into_iter()
            .map(|(a, b)| layer_solid(&name, &tubes[ri], inner, a, b, &splits))
            .collect();
        for s in &solids {
            s.check_closed().map_err(|e| Error::Geometry(format!("CAD solid: {e}")))?;
        }
        let mut files = Vec::new();
        if formats.contains(&Format::Step) {
            let b: Vec<Body> = solids.iter().map(aneumesh_cad::step::body).collect();
            out.add(&format!("{name}.step"), step::assemble(&name, &b.iter().collect::<Vec<_>>()).into_bytes());
            files.push(format!("{name}.step"));
            bodies.extend(b);
        }
        if formats.contains(&Format::Iges) {
            out.add(&format!("{name}.igs"), aneumesh_cad::iges::write(&name, &solids).into_bytes());
            files.push(format!("{name}.igs"));
        }
        let dev = deviation[ri].max(if ri > 0 { deviation[ri - 1] } else { 0.0 });
        regions.push(CadRegion { kind: if exact { "exact" } else { "interpolated" }, max_deviation_mm: dev, files });
    }
    if formats.contains(&Format::Step) {
        out.add("model.step", step::assemble("model", &bodies.iter().collect::<Vec<_>>()).into_bytes());
    }
    Ok(regions)
}

/// The knot ranges over which the layer between `inner` and `outer` is present: maximal runs of
/// row intervals not both of whose rows coincide (where the interpolant keeps a zero thickness
/// zero between them).
fn runs(outer: &Tube, inner: Option<&Tube>) -> Vec<(usize, usize)> {
    let n = outer.u.len();
    let Some(inner) = inner else { return vec![(0, n - 1)] };
    let zero: Vec<bool> = (0..n).map(|k| inner.rows[k] == outer.rows[k]).collect();
    let mut out = Vec::new();
    let mut start = None;
    for k in 0..n - 1 {
        let empty = zero[k] && zero[k + 1];
        match (empty, start) {
            (false, None) => start = Some(k),
            (true, Some(a)) => {
                out.push((a, k));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        out.push((a, n - 1));
    }
    out
}

/// One tube per selected boundary, whether they are exact, and each one's measured deviation.
fn tubes(case: &Case, model: &Model) -> Result<(Vec<Tube>, bool, Vec<f64>)> {
    let loft = &case.loft;
    let rings = model.rings();
    let frames = model.frames();
    let still = frames.windows(2).all(|w| w[0].normal == w[1].normal && w[0].binormal == w[1].binormal);
    let exact = still && loft.centerline().is_straight() && loft.is_round() && loft.interp() == sweep::Interp::Pchip;
    let tubes: Vec<Tube> = if exact {
        // Rows at the stations only: between them the profiles are single cubics.
        let at: Vec<usize> = loft.stations().iter().filter_map(|st| rings.iter().position(|&s| s == st.s)).collect();
        let (rs, fs): (Vec<f64>, Vec<Frame>) = at.iter().map(|&k| (rings[k], frames[k])).unzip();
        model.stack().boundaries().iter().map(|&lb| exact_tube(case, &rs, &fs, lb)).collect()
    } else {
        interpolated_tubes(case, model)?
    };
    for t in &tubes {
        t.validate().map_err(|e| Error::Geometry(format!("CAD surface: {e}")))?;
    }
    // An exact tube is checked on a few rays; an interpolated one at a quarter of the grid's ray
    // spacing, which also lands next to the kinks of contour sections between the grid's rays.
    let rays = if exact { DEVIATION_RAYS } else { 2 * model.segments().max(8) };
    let table = loft.table(2 * rays);
    let deviation = tubes
        .iter()
        .enumerate()
        .map(|(b, t)| deviation(case, &table, t, b, exact, rays))
        .collect::<Result<Vec<f64>>>()?;
    Ok((tubes, exact, deviation))
}

/// The section plane of a frame: through the centerline point, normal `N x B`, angle zero on N.
fn plane(f: &Frame) -> Plane {
    Plane { origin: f.origin, normal: f.normal.cross(f.binormal), x_dir: f.normal }
}

/// Radius of loft boundary `lb` and its derivative in s (outer size minus the thicknesses
/// outside it, as `Loft::radii` composes them).
fn radius_and_slope(case: &Case, s: f64, lb: usize) -> (f64, f64) {
    let h = case.loft.profile_hermites();
    let outer = h[2].1;
    let slope = outer.derivative(s) - h[3 + lb..].iter().map(|(_, t)| t.derivative(s)).sum::<f64>();
    (case.loft.radii(s)[lb], slope)
}

/// The exact rational tube of loft boundary `lb` with rows at the rings.
fn exact_tube(case: &Case, rings: &[f64], frames: &[Frame], lb: usize) -> Tube {
    let loft = &case.loft;
    let h = loft.profile_hermites();
    let (cu, cv) = (h[0].1, h[1].1);
    let dirs = circle(ARCS);
    let mut rows = Vec::with_capacity(rings.len());
    let mut drows = Vec::with_capacity(rings.len());
    for (&s, f) in rings.iter().zip(frames) {
        let c = loft.center(s);
        let (r, dr) = radius_and_slope(case, s, lb);
        let centre = f.origin + f.normal * c.x + f.binormal * c.y;
        // A still frame: the origin moves along the tangent at unit speed (straight) or along the
        // centerline's own tangent (horizontal sections), the frame axes do not move.
        let moving = case.loft.centerline().tangent(s) + f.normal * cu.derivative(s) + f.binormal * cv.derivative(s);
        rows.push(
            dirs.iter().map(|&(a, b, w)| ((centre + r * (a * f.normal + b * f.binormal)) * w).extend(w)).collect(),
        );
        drows.push(
            dirs.iter().map(|&(a, b, w)| ((moving + dr * (a * f.normal + b * f.binormal)) * w).extend(0.0)).collect(),
        );
    }
    Tube {
        u: rings.to_vec(),
        rows,
        drows,
        degree_v: 2,
        knots_v: circle_knots(ARCS),
        planes: frames.iter().map(plane).collect(),
    }
}

/// The exact loft's points of every selected boundary on the rays `2 pi j / (2 m)` at arc
/// lengths `s`: `[s][boundary][ray]`.
fn loft_points(case: &Case, table: &AngleTable, s: &[f64], m: usize) -> Result<Vec<Vec<Vec<DVec3>>>> {
    let loft = &case.loft;
    let frames = loft.frames(s).map_err(|e| Error::Geometry(format!("CAD surfaces: {e}")))?;
    let rays: Vec<DVec2> = (0..2 * m).map(|j| DVec2::from_angle(TAU * j as f64 / (2 * m) as f64)).collect();
    Ok(s.iter()
        .zip(&frames)
        .map(|(&si, f)| {
            let c = loft.center(si);
            let radii: Vec<Vec<f64>> = (0..2 * m).map(|j| table.radii(si, j)).collect();
            case.stack
                .boundaries()
                .iter()
                .map(|&lb| (0..2 * m).map(|j| sweep::Loft::to_space(f, c + radii[j][lb] * rays[j])).collect())
                .collect()
        })
        .collect())
}

/// Derivatives per unit of v (= angle / 2 pi) at the m grid rays from points on 2 m rays:
/// fourth-order central differences.
fn angle_derivatives(p: &[DVec3], m: usize) -> Vec<DVec3> {
    let dv = 1.0 / m as f64;
    let at = |k: isize| p[k.rem_euclid(2 * m as isize) as usize];
    (0..m as isize)
        .map(|j| {
            let k = 2 * j;
            (8.0 * (at(k + 1) - at(k - 1)) - (at(k + 2) - at(k - 2))) / (6.0 * dv)
        })
        .collect()
}

/// A tube's rows and derivative rows.
type Rows = (Vec<Vec<DVec4>>, Vec<Vec<DVec4>>);

/// Bicubic Hermite tubes through the exact loft on the model's rings and rays.
fn interpolated_tubes(case: &Case, model: &Model) -> Result<Vec<Tube>> {
    let rings = model.rings();
    let m = model.segments().max(8);
    let len = case.loft.length();
    let nb = case.stack.boundaries().len();
    let spacing = rings.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    let h = (1e-4 * len).min(0.25 * spacing);
    let table = case.loft.table(2 * m);
    // Rows at each ring; s-derivatives by second-order differences (one-sided at the ends, where
    // the loft has no points beyond). All samples in one increasing list, so the section frames
    // are computed in one pass along the centerline.
    let stencil = |k: usize| -> ([f64; 3], [f64; 3], usize) {
        if k == 0 {
            ([0.0, h, 2.0 * h], [-1.5, 2.0, -0.5], 0)
        } else if k + 1 == rings.len() {
            ([-2.0 * h, -h, 0.0], [0.5, -2.0, 1.5], 2)
        } else {
            ([-h, 0.0, h], [-0.5, 0.0, 0.5], 1)
        }
    };
    let samples: Vec<f64> =
        rings.iter().enumerate().flat_map(|(k, &s)| stencil(k).0.map(|o| (s + o).clamp(0.0, len))).collect();
    let pts = loft_points(case, &table, &samples, m)?;
    let mut per_b: Vec<Rows> = vec![(Vec::new(), Vec::new()); nb];
    for k in 0..rings.len() {
        let (_, w, at) = stencil(k);
        for (b, rows) in per_b.iter_mut().enumerate() {
            let grid = |i: usize| -> Vec<DVec3> { (0..m).map(|j| pts[3 * k + i][b][2 * j]).collect() };
            let p = [grid(0), grid(1), grid(2)];
            let d = [0, 1, 2].map(|i| angle_derivatives(&pts[3 * k + i][b], m));
            let ds = |f: &[Vec<DVec3>; 3]| -> Vec<DVec3> {
                (0..m).map(|j| (f[0][j] * w[0] + f[1][j] * w[1] + f[2][j] * w[2]) / h).collect()
            };
            rows.0.push(hermite_row(&p[at], &d[at]));
            rows.1.push(hermite_drow(&ds(&p), &ds(&d)));
        }
    }
    Ok(per_b
        .into_iter()
        .map(|(rows, drows)| Tube {
            u: rings.to_vec(),
            rows,
            drows,
            degree_v: 3,
            knots_v: hermite_knots(m),
            planes: model.frames().iter().map(plane).collect(),
        })
        .collect())
}

/// Half the rays on which [`deviation`] compares an exact tube with the loft.
const DEVIATION_RAYS: usize = 32;

/// The largest distance between tube `t` and the exact loft's selected boundary `b`, at the
/// parameters half-way between its rows and at the rows, on `2 m` rays (an
/// interpolant is furthest from what it interpolates between its data). An interpolated tube's
/// v is the angle over 2 pi, so it is compared point for point; an exact one's (a rational
/// circle's, not uniform in angle) by its distance from the round section in its plane.
fn deviation(case: &Case, table: &AngleTable, t: &Tube, b: usize, exact: bool, m: usize) -> Result<f64> {
    let surf = t.surface(0, t.u.len() - 1);
    // The rows and the midpoints between them, in increasing order (one pass of frames).
    let mut s: Vec<f64> = t.u.windows(2).flat_map(|w| [w[0], 0.5 * (w[0] + w[1])]).collect();
    s.push(t.u[t.u.len() - 1]);
    let lb = case.stack.boundaries()[b];
    let mut worst: f64 = 0.0;
    if exact {
        let frames = case.loft.frames(&s).map_err(|e| Error::Geometry(format!("CAD surfaces: {e}")))?;
        for (&si, f) in s.iter().zip(&frames) {
            let c = case.loft.center(si);
            let centre = f.origin + f.normal * c.x + f.binormal * c.y;
            let r = case.loft.radii(si)[lb];
            for j in 0..2 * m {
                let q = surf.eval(si, j as f64 / (2 * m) as f64) - centre;
                let (x, y, z) = (q.dot(f.normal), q.dot(f.binormal), q.dot(f.tangent));
                worst = worst.max(((x.hypot(y) - r).powi(2) + z * z).sqrt());
            }
        }
        return Ok(worst);
    }
    let pts = loft_points(case, table, &s, m)?;
    for (&si, at) in s.iter().zip(&pts) {
        for (j, q) in at[b].iter().enumerate() {
            let p = surf.eval(si, j as f64 / (2 * m) as f64);
            worst = worst.max((p - *q).length());
        }
    }
    Ok(worst)
}

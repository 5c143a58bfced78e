//! `--profile-axis z`, AneuPy's patient rule: a station at every centerline point, its radii
//! sqrt(A / pi) read at the z of its centre on the length column scaled to the centerline's
//! length (rows sorted, linear between rows, extrapolated beyond them, never below 0). Checked
//! against an independent implementation of that formula on centerlines that go up, down and
//! obliquely, with a length column that starts below zero and rows out of order.

use aneumesh::{build, Error, FrameMode, ModelRequest, Options, Patient, PatientSources, ProfileAxis, Request};
use aneumesh_core::check_closed_oriented;

/// AneuPy's reading of one profile at `z`, written out independently of the library.
fn aneupy_radius(rows: &[[f64; 2]], spline_length: f64, z: f64) -> f64 {
    let mut rows = rows.to_vec();
    rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let max = rows.iter().map(|r| r[0]).fold(f64::NEG_INFINITY, f64::max);
    let pts: Vec<(f64, f64)> =
        rows.iter().map(|r| (r[0] * spline_length / max, (r[1] / std::f64::consts::PI).sqrt())).collect();
    // The segment that holds z, or the first / last one beyond the ends (extrapolation).
    let i = (1..pts.len()).find(|&i| z < pts[i].0).unwrap_or(pts.len() - 1).max(1);
    let ((x0, y0), (x1, y1)) = (pts[i - 1], pts[i]);
    (y0 + (y1 - y0) * (z - x0) / (x1 - x0)).max(0.0)
}

/// Rows like AneuPy's second sample: lengths from -49.8, listed out of order.
fn rows(base: f64, bulge: f64) -> Vec<[f64; 2]> {
    let mut r: Vec<[f64; 2]> = (0..=12)
        .map(|i| {
            let l = -49.8 + 150.0 * i as f64 / 12.0;
            let t = (l + 49.8) / 150.0;
            let radius = base + bulge * (std::f64::consts::PI * t).sin().powi(2);
            [l, std::f64::consts::PI * radius * radius]
        })
        .collect();
    r.swap(2, 7);
    r.swap(0, 11);
    r
}

fn patient(points: Vec<[f64; 3]>, normal: FrameMode) -> Request {
    let sources =
        PatientSources { centerline: "<array>".into(), wall_area: "<array>".into(), lumen_area: "<array>".into() };
    let mut p = Patient::new(points, rows(11.0, 9.0), rows(9.0, 6.0), sources);
    p.normal = normal;
    p.profile_axis = ProfileAxis::Z;
    Request {
        model: ModelRequest::Patient(p),
        options: Options { edge_length: 2.0, segments: Some(48), ..Options::default() },
    }
}

/// Builds the request and checks every station's radii against the formula, and the surfaces.
fn check(req: &Request) {
    let ModelRequest::Patient(p) = &req.model else { unreachable!() };
    let b = build(req).unwrap_or_else(|e| panic!("{e}"));
    let r = b.report();
    let loft = r.loft.as_ref().unwrap();
    let profile = r.profile.as_ref().unwrap();
    let length = loft.centerline_length;
    // A station at every centerline point, and a ring at every station.
    assert_eq!(loft.stations, p.centerline.len());
    for (i, &s) in loft.station_arc_lengths.iter().enumerate() {
        let k = profile.arc_length.iter().position(|&x| x == s).unwrap_or_else(|| panic!("no ring at station {i}"));
        let z = p.centerline[i][2];
        let (outer, lumen) = (aneupy_radius(&p.wall_area, length, z), aneupy_radius(&p.lumen_area, length, z));
        let (got_lumen, got_outer) = (profile.radii[0][k], profile.radii[profile.radii.len() - 1][k]);
        // The slice's area is pi r^2 (circles): the radius to round-off means the area to 1e-9.
        assert!((got_outer - outer).abs() <= 1e-9 * outer, "station {i} (z {z}): outer {got_outer} vs {outer}");
        assert!((got_lumen - lumen).abs() <= 1e-9 * lumen, "station {i} (z {z}): lumen {got_lumen} vs {lumen}");
    }
    for (s, reg) in b.surfaces().iter().zip(&r.regions) {
        check_closed_oriented(&s.mesh).unwrap_or_else(|e| panic!("{}: {e}", s.name));
        let exact = reg.loft_volume.unwrap();
        assert!(reg.volume > 0.0 && (reg.volume - exact).abs() < 0.01 * exact, "{}: {} vs {exact}", s.name, reg.volume);
    }
}

fn line(from: [f64; 3], to: [f64; 3], n: usize, sway: f64) -> Vec<[f64; 3]> {
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let mut p = [0.0; 3];
            for c in 0..3 {
                p[c] = from[c] + (to[c] - from[c]) * t;
            }
            p[0] += sway * (std::f64::consts::PI * t).sin();
            p
        })
        .collect()
}

#[test]
fn rising_centerline_both_normals() {
    for normal in [FrameMode::FixedZ, FrameMode::RotationMinimising] {
        check(&patient(line([0.0, 0.0, 0.0], [0.0, 0.0, 100.0], 20, 4.0), normal));
    }
}

/// AneuPy's first sample runs from z = 100 down to 0: with horizontal sections the sweep faces
/// down, and every surface stays closed and outward.
#[test]
fn descending_centerline_both_normals() {
    for normal in [FrameMode::FixedZ, FrameMode::RotationMinimising] {
        check(&patient(line([0.0, 0.0, 100.0], [0.0, 0.0, 0.0], 20, 4.0), normal));
    }
}

#[test]
fn oblique_centerline() {
    check(&patient(line([0.0, 0.0, 0.0], [40.0, 10.0, 90.0], 15, 0.0), FrameMode::RotationMinimising));
}

/// A centerline that turns back in z cannot carry horizontal sections; the z rule itself does
/// not care, and a radius extrapolated to zero is refused naming the point.
#[test]
fn refusals() {
    let mut up_down = line([0.0, 0.0, 0.0], [0.0, 0.0, 60.0], 10, 0.0);
    up_down.extend(line([5.0, 0.0, 60.0], [10.0, 0.0, 20.0], 6, 0.0).into_iter().skip(1));
    match build(&patient(up_down, FrameMode::FixedZ)) {
        Err(Error::Geometry(m)) => assert!(m.contains("keeps rising or keeps falling"), "{m}"),
        other => panic!("{:?}", other.map(|_| ())),
    }
    // Far above the rows the narrowing wall extrapolates below zero.
    let mut req = patient(line([0.0, 0.0, 400.0], [0.0, 0.0, 600.0], 10, 0.0), FrameMode::RotationMinimising);
    if let ModelRequest::Patient(p) = &mut req.model {
        p.wall_area = vec![[0.0, 400.0], [100.0, 100.0]];
        p.lumen_area = vec![[0.0, 300.0], [100.0, 50.0]];
    }
    match build(&req) {
        Err(Error::Input(m)) => assert!(m.contains("centerline point") && m.contains("not positive"), "{m}"),
        other => panic!("{:?}", other.map(|_| ())),
    }
}

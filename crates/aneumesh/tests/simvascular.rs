//! SimVascular imports: the lumen passes through every contour (each contour's ring of the
//! surface lies on the contour's polygon), centimetres scale by 10, a project folder reads as
//! its two files, and every bad input is refused naming the file, the contour and the value.

use aneumesh::{build, simvascular, Error, ModelRequest, Options, Request, Units};
use aneumesh_core::check_closed_oriented;
use glam::{DVec2, DVec3};
use std::f64::consts::{FRAC_PI_2, TAU};
use std::path::{Path, PathBuf};

/// A path on a quarter arc of radius `big` in the x-z plane (`n` + 1 points) and its tangents.
fn arc(big: f64, n: usize) -> Vec<(DVec3, DVec3)> {
    (0..=n)
        .map(|i| {
            let a = FRAC_PI_2 * i as f64 / n as f64;
            (DVec3::new(big * (1.0 - a.cos()), 0.0, big * a.sin()), DVec3::new(a.sin(), 0.0, a.cos()))
        })
        .collect()
}

/// An elliptic contour about `pos` in the plane normal to `t`, `m` points from `start`, in the
/// given direction: the way a segmentation tool may list them.
fn contour(pos: DVec3, t: DVec3, (a, b): (f64, f64), m: usize, start: usize, reverse: bool) -> Vec<DVec3> {
    let e1 = DVec3::Y.cross(t).normalize();
    let e2 = t.cross(e1);
    let mut pts: Vec<DVec3> = (0..m)
        .map(|j| {
            let th = TAU * ((j + start) % m) as f64 / m as f64;
            pos + a * th.cos() * e1 + b * th.sin() * e2
        })
        .collect();
    if reverse {
        pts.reverse();
    }
    pts
}

fn xyz(tag: &str, p: DVec3) -> String {
    format!("<{tag} x=\"{}\" y=\"{}\" z=\"{}\"/>", p.x, p.y, p.z)
}

fn pth(points: &[(DVec3, DVec3)]) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<format version=\"1.0\"/>\n<path id=\"1\" method=\"0\" calculation_number=\"100\" spacing=\"0\" version=\"1.0\" reslice_size=\"5\" point_2D_display_size=\"\" point_size=\"\">\n<timestep id=\"0\">\n<path_element method=\"0\" calculation_number=\"100\" spacing=\"0\">\n<control_points/>\n<path_points>\n");
    for (i, (p, t)) in points.iter().enumerate() {
        s += &format!(
            "<path_point id=\"{i}\">{}{}{}</path_point>\n",
            xyz("pos", *p),
            xyz("tangent", *t),
            xyz("rotation", DVec3::Y.cross(*t))
        );
    }
    s + "</path_points>\n</path_element>\n</timestep>\n</path>\n"
}

/// Contours as (id, path point id, pos, tangent, closed, points).
type Contour = (u32, u32, DVec3, DVec3, bool, Vec<DVec3>);

fn ctgr(contours: &[Contour]) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<format version=\"1.0\"/>\n<contourgroup path_name=\"aorta\" path_id=\"1\" version=\"1.0\">\n<timestep id=\"0\">\n");
    for (id, pp, pos, t, closed, pts) in contours {
        s += &format!("<contour id=\"{id}\" type=\"Polygon\" method=\"Manual\" closed=\"{closed}\">\n<path_point id=\"{pp}\">{}{}{}</path_point>\n<control_points/>\n<contour_points>\n", xyz("pos", *pos), xyz("tangent", *t), xyz("rotation", DVec3::Y.cross(*t)));
        for (j, p) in pts.iter().enumerate() {
            s += &format!("<point id=\"{j}\" x=\"{}\" y=\"{}\" z=\"{}\"/>\n", p.x, p.y, p.z);
        }
        s += "</contour_points>\n</contour>\n";
    }
    s + "</timestep>\n</contourgroup>\n"
}

/// A tapering elliptic vessel on an arc: a contour at every fourth path point, listed from
/// varying start points, every other one clockwise.
fn vessel(scale: f64) -> (String, String, Vec<Contour>) {
    let path: Vec<(DVec3, DVec3)> = arc(80.0, 40).into_iter().map(|(p, t)| (p * scale, t)).collect();
    let contours: Vec<Contour> = (0..=10)
        .map(|i| {
            let (p, t) = path[4 * i];
            let r = 10.0 - 0.4 * i as f64;
            let pts = contour(p, t, (r * scale, 0.8 * r * scale), 96, 7 * i, i % 2 == 1);
            (i as u32, 4 * i as u32, p, t, true, pts)
        })
        .collect();
    (pth(&path), ctgr(&contours), contours)
}

fn write(dir: &Path, pth: &str, ctgr: &str) -> (PathBuf, PathBuf) {
    std::fs::create_dir_all(dir).unwrap();
    let (p, c) = (dir.join("aorta.pth"), dir.join("aorta.ctgr"));
    std::fs::write(&p, pth).unwrap();
    std::fs::write(&c, ctgr).unwrap();
    (p, c)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("aneumesh-sv-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn request(v: aneumesh::SimVascular) -> Request {
    Request { model: ModelRequest::SimVascular(v), options: Options { segments: Some(96), ..Options::default() } }
}

/// Distance from q to the closed polygon `pts`.
fn to_polygon(q: DVec3, pts: &[DVec3]) -> f64 {
    (0..pts.len())
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
            let t = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            (a + (b - a) * t - q).length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_lumen_passes_through_every_contour() {
    let (p, c, contours) = vessel(1.0);
    let (pf, cf) = write(&tmp("through"), &p, &c);
    let mut v = simvascular::read(&pf, &cf).unwrap();
    v.wall_thickness = Some(1.2);
    let b = build(&request(v)).unwrap_or_else(|e| panic!("{e}"));
    let lumen = &b.surfaces()[0].mesh;
    check_closed_oriented(lumen).unwrap();
    check_closed_oriented(&b.surfaces()[1].mesh).unwrap();
    assert_eq!(b.report().loft.as_ref().unwrap().stations, contours.len());
    // The lumen wall's vertices (not the caps' inner points).
    let mut on_wall = vec![false; lumen.positions.len()];
    for (tri, &f) in lumen.triangles.iter().zip(&lumen.face_ids) {
        if f == aneumesh_core::FaceTag::LumenWall.id() {
            tri.iter().for_each(|&v| on_wall[v as usize] = true);
        }
    }
    for (id, _, pos, t, _, pts) in &contours {
        // The surface's ring in the contour's plane: every vertex of it on the polygon.
        let ring: Vec<DVec3> = (0..lumen.positions.len())
            .filter(|&v| on_wall[v])
            .map(|v| lumen.positions[v])
            .filter(|q| (*q - *pos).dot(*t).abs() < 1e-7 && (*q - *pos).length() < 12.0)
            .collect();
        assert!(ring.len() >= 96, "contour {id}: {} vertices in its plane", ring.len());
        for q in ring {
            let d = to_polygon(q, pts);
            assert!(d < 1e-7, "contour {id}: a vertex {d} mm off the polygon");
        }
    }
}

#[test]
fn centimetres_are_scaled_by_ten() {
    let (p, c, _) = vessel(1.0);
    let (pf, cf) = write(&tmp("mm"), &p, &c);
    let mm = build(&request(simvascular::read(&pf, &cf).unwrap())).unwrap();
    let (p, c, _) = vessel(0.1);
    let (pf, cf) = write(&tmp("cm"), &p, &c);
    let cm =
        build(&request(aneumesh::SimVascular { units: Units::Cm, ..simvascular::read(&pf, &cf).unwrap() })).unwrap();
    let (a, b) = (mm.report().regions[0].volume, cm.report().regions[0].volume);
    assert!((a - b).abs() < 1e-9 * a, "{a} vs {b}");
    assert_eq!(cm.report().inputs["scale_to_mm"], serde_json::json!(10.0));
}

#[test]
fn a_project_folder_is_its_two_files() {
    let (p, c, _) = vessel(1.0);
    let dir = tmp("project");
    write(&dir.join("Paths"), &p, "");
    std::fs::remove_file(dir.join("Paths/aorta.ctgr")).unwrap();
    write(&dir.join("Segmentations"), "", &c);
    std::fs::remove_file(dir.join("Segmentations/aorta.pth")).unwrap();
    let from_project = simvascular::read_project(&dir).unwrap();
    let files = simvascular::read(&dir.join("Paths/aorta.pth"), &dir.join("Segmentations/aorta.ctgr")).unwrap();
    assert_eq!(from_project.contours, files.contours);
    assert_eq!(from_project.path_points, files.path_points);
    // A second vessel is refused until branched models exist.
    std::fs::write(dir.join("Paths/iliac.pth"), &p).unwrap();
    std::fs::write(dir.join("Segmentations/iliac.ctgr"), c.replace("path_name=\"aorta\"", "path_name=\"iliac\""))
        .unwrap();
    match simvascular::read_project(&dir) {
        Err(Error::Input(m)) => assert!(m.contains("2 vessels (aorta, iliac)") && m.contains("branch tree"), "{m}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

fn refused(ctgr_text: &str, name: &str) -> String {
    let (p, _, _) = vessel(1.0);
    let (pf, cf) = write(&tmp(name), &p, ctgr_text);
    let read = simvascular::read(&pf, &cf);
    match read.and_then(|v| build(&request(v)).map(|_| ())) {
        Err(Error::Input(m)) => m,
        other => panic!("{name}: expected an input error, got {other:?}"),
    }
}

#[test]
fn bad_segmentations_are_refused() {
    let (_, _, contours) = vessel(1.0);
    let with = |f: &dyn Fn(&mut Vec<Contour>)| {
        let mut c = contours.clone();
        f(&mut c);
        ctgr(&c)
    };
    let m = refused(&with(&|c| c[3].1 = 99), "id");
    assert!(m.contains("contour 3") && m.contains("path point 99 is not on the path"), "{m}");
    let m = refused(&with(&|c| c[3].2 += DVec3::new(0.5, 0.0, 0.0)), "pos");
    assert!(m.contains("contour 3") && m.contains("mm from the path's point 12"), "{m}");
    let m = refused(&with(&|c| c[2].4 = false), "open");
    assert!(m.contains("contour 2") && m.contains("closed = false"), "{m}");
    let m = refused(
        &with(&|c| {
            let t = c[5].3;
            c[5].5[10] += t * 0.5
        }),
        "plane",
    );
    assert!(m.contains("contour 5") && m.contains("point 10") && m.contains("off the contour's plane"), "{m}");
    // A contour that folds back on itself, seen from its centre.
    let m = refused(
        &with(&|c| {
            let (pos, t) = (c[4].2, c[4].3);
            let e1 = DVec3::Y.cross(t).normalize();
            let e2 = t.cross(e1);
            c[4].5 = [DVec2::new(8.0, 0.0), DVec2::new(-6.0, 6.0), DVec2::new(5.0, 1.0), DVec2::new(-6.0, -6.0)]
                .iter()
                .map(|q| pos + q.x * e1 + q.y * e2)
                .collect();
        }),
        "star",
    );
    assert!(m.contains("contour 4") && m.contains("about its centroid"), "{m}");
    let m = refused("<contourgroup><timestep><contour", "xml");
    assert!(m.contains("segmentations = ") && m.contains("aorta.ctgr"), "{m}");
}

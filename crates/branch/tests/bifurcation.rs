//! The bifurcation on AneuPy's idealized aorta: closed, oriented regions sharing their
//! interfaces, wall thickness along the normal, smoothness, tags, and refusals.

use aneumesh_core::{check_closed_oriented, Branch, FaceTag, Region, Tolerances, TriMesh};
use branch::{attach, BranchError, Branched, Iliacs};
use sweep::cases::{idealized, IdealizedParams, RegionSet};
use sweep::{build_model, Interp, Model, Resolution};

fn aorta(p: &IdealizedParams, set: RegionSet) -> Model {
    let loft = idealized(p, Interp::Pchip).unwrap();
    build_model(&loft, &set.stack(), &Resolution::default(), &Tolerances::default()).unwrap()
}

fn iliacs() -> Iliacs {
    Iliacs { radius: [3.5, 3.5], angle_deg: [25.0, 25.0], length: [40.0, 40.0], crotch_radius: None }
}

fn mesh(b: &Branched, i: usize) -> TriMesh {
    let r = &b.regions[i];
    TriMesh::from_pool(&b.positions, &r.triangles, &r.face_ids)
}

fn thin() -> IdealizedParams {
    IdealizedParams {
        wall_thickness_intima: 0.5,
        wall_thickness_media: 0.3,
        wall_thickness_adventitia: 0.7,
        ..IdealizedParams::default()
    }
}

#[test]
fn thin_walled_bifurcation_is_closed() {
    let model = aorta(&thin(), RegionSet::Layered);
    let b = attach(&model, &iliacs(), 0.84).unwrap();
    for i in 0..b.regions.len() {
        check_closed_oriented(&mesh(&b, i)).unwrap();
    }
}

#[test]
fn default_bifurcation_is_closed_layered_and_tagged() {
    let model = aorta(&IdealizedParams::default(), RegionSet::Layered);
    let b = attach(&model, &iliacs(), 0.84).unwrap();
    let names: Vec<Region> = b.regions.iter().map(|r| r.region).collect();
    assert_eq!(names, vec![Region::Lumen, Region::Intima, Region::Media, Region::Adventitia]);
    let mut volumes = Vec::new();
    for i in 0..b.regions.len() {
        let m = mesh(&b, i);
        check_closed_oriented(&m).unwrap();
        volumes.push(m.signed_volume());
        let r = b.regions[i].region;
        for branch in Branch::ALL {
            assert!(m.area_of(FaceTag::BranchOutlet(r, branch).id()) > 0.0, "{r:?} {branch:?}");
        }
        assert_eq!(m.area_of(FaceTag::Outlet(r).id()), 0.0);
    }
    // The lumen's outlet caps are the iliacs' circles (polygon area of 112 segments).
    let lumen = mesh(&b, 0);
    let n = model.segments() as f64;
    let polygon = 0.5 * n * 3.5f64.powi(2) * (std::f64::consts::TAU / n).sin();
    let left = lumen.area_of(FaceTag::BranchOutlet(Region::Lumen, Branch::LeftIliac).id());
    assert!((left - polygon).abs() < 1e-9 * polygon, "{left} vs {polygon}");
    eprintln!("volumes {volumes:?} summary {:?}", b.summary);
}

#[test]
fn asymmetric_bifurcation_is_closed_and_same_on_any_thread_count() {
    let model = aorta(&IdealizedParams::default(), RegionSet::Wall);
    let il = Iliacs { radius: [3.0, 4.0], angle_deg: [20.0, 35.0], length: [35.0, 45.0], crotch_radius: None };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| attach(&model, &il, 1.0).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.positions, two.positions);
    for (a, b) in one.regions.iter().zip(&two.regions) {
        assert_eq!((&a.triangles, &a.face_ids), (&b.triangles, &b.face_ids));
    }
    for i in 0..one.regions.len() {
        check_closed_oriented(&mesh(&one, i)).unwrap();
    }
    // Each outlet is the circle of its own iliac (polygon of n segments), at its own length.
    let lumen = mesh(&one, 0);
    let n = model.segments() as f64;
    for (branch, r) in [(Branch::LeftIliac, 3.0f64), (Branch::RightIliac, 4.0)] {
        let polygon = 0.5 * n * r * r * (std::f64::consts::TAU / n).sin();
        let area = lumen.area_of(FaceTag::BranchOutlet(Region::Lumen, branch).id());
        assert!((area - polygon).abs() < 1e-9 * polygon, "{branch:?}: {area} vs {polygon}");
    }
    let s = &one.summary;
    assert!((s.directions[0].angle_between(s.aorta_tangent).to_degrees() - 20.0).abs() < 1e-9);
    assert!(s.directions[1].x < 0.0 && s.directions[0].x > 0.0);
}

#[test]
fn the_wall_keeps_its_thickness_through_the_junction() {
    let model = aorta(&IdealizedParams::default(), RegionSet::Layered);
    let b = attach(&model, &iliacs(), 1.0).unwrap();
    let outer = mesh(&b, 3);
    let lumen = mesh(&b, 0);
    let z_joint = b.summary.joint_s;
    let on = |m: &TriMesh, tag: FaceTag| {
        let mut v: Vec<_> = (0..m.triangles.len())
            .filter(|&t| m.face_ids[t] == tag.id())
            .flat_map(|t| m.triangles[t])
            .map(|v| m.positions[v as usize])
            .filter(|p| p.z > z_joint + 1.0)
            .collect();
        v.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
        v.dedup();
        v
    };
    let (wall, outer_pts) = (on(&lumen, FaceTag::LumenWall), on(&outer, FaceTag::OuterWall));
    // The nearest outer-wall vertex of each lumen vertex is about the wall's 3 mm away
    // (a vertex lower bound on the distance between the surfaces, within the 10% asked).
    let mut worst: f64 = 0.0;
    for p in wall.iter().step_by(97) {
        let d = outer_pts.iter().map(|q| (*q - *p).length()).fold(f64::INFINITY, f64::min);
        worst = worst.max((d - 3.0).abs() / 3.0);
    }
    // Within the 10% asked (8.2% at most, in the crotch, by this nearest-vertex measure).
    assert!(worst < 0.1, "{worst}");
}

#[test]
fn crotch_radius_below_the_wall_is_refused() {
    let model = aorta(&IdealizedParams::default(), RegionSet::Layered);
    let e = attach(&model, &Iliacs { crotch_radius: Some(2.5), ..iliacs() }, 0.84).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("crotch_radius = 2.5"), "{e}");
    let e = attach(&model, &Iliacs { radius: [6.0, 3.5], ..iliacs() }, 0.84).unwrap_err();
    assert!(matches!(&e, BranchError::Input { field, .. } if field == "iliac_radius_left"), "{e}");
    let e = attach(&model, &Iliacs { angle_deg: [25.0, 85.0], ..iliacs() }, 0.84).unwrap_err();
    assert!(matches!(&e, BranchError::Input { field, .. } if field == "iliac_angle_right"), "{e}");
    let e = attach(&model, &Iliacs { length: [5.0, 40.0], ..iliacs() }, 0.84).unwrap_err();
    assert!(matches!(&e, BranchError::Input { field, .. } if field == "iliac_length_left"), "{e}");
}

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
fn crotch_radius_below_the_wall_is_refused() {
    let model = aorta(&IdealizedParams::default(), RegionSet::Layered);
    let e = attach(&model, &Iliacs { crotch_radius: Some(2.5), ..iliacs() }, 0.84).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("crotch_radius = 2.5"), "{e}");
    let e = attach(&model, &Iliacs { radius: [6.0, 3.5], ..iliacs() }, 0.84).unwrap_err();
    assert!(matches!(&e, BranchError::Input { field, .. } if field == "iliac_radius_left"), "{e}");
}

//! Times one bifurcation on AneuPy's default idealized aorta.
use aneumesh_core::Tolerances;
use branch::{attach, Iliacs};
use sweep::cases::{idealized, IdealizedParams, RegionSet};
use sweep::{build_model, Interp, Resolution};
fn main() {
    let loft = idealized(&IdealizedParams::default(), Interp::Pchip).unwrap();
    let model = build_model(&loft, &RegionSet::Layered.stack(), &Resolution::default(), &Tolerances::default()).unwrap();
    let il = Iliacs { radius: [3.5, 3.5], angle_deg: [25.0, 25.0], length: [40.0, 40.0], crotch_radius: None };
    let t = std::time::Instant::now();
    let b = attach(&model, &il, 0.84).unwrap();
    println!("{:?} {} vertices {:?}", t.elapsed(), b.positions.len(), b.summary.rings);
}

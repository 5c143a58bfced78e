//! Shapes by descriptors: the descriptors measured on the built model (as report.json measures
//! them) match the request, the surfaces are closed, and inconsistent or impossible requests
//! are input errors naming their fields.

use aneumesh_core::{check_closed_oriented, Tolerances};
use sweep::by_descriptors::{min_length, resolve, sac_from_descriptors, DescriptorRequest, Resolved};
use sweep::cases::RegionSet;
use sweep::descriptors::{descriptors, Descriptors};
use sweep::{build_model, Interp, Resolution, SweepError};

struct Case {
    name: &'static str,
    req: DescriptorRequest,
    /// What the request means, filled by hand from the documented rules.
    want: Resolved,
}

fn req() -> DescriptorRequest {
    DescriptorRequest::default()
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "{d_max, l_aaa}",
            req: DescriptorRequest { d_max: Some(50.0), l_aaa: Some(70.0), ..req() },
            want: Resolved { d_max: 50.0, l_aaa: 70.0, d_pn: 20.0, d_dn: 20.0, beta: 1.0 },
        },
        Case {
            name: "{chi, gamma, d_pn}",
            req: DescriptorRequest { chi: Some(2.5), gamma: Some(0.7), d_pn: Some(22.0), ..req() },
            want: Resolved { d_max: 55.0, l_aaa: 55.0 / 0.7, d_pn: 22.0, d_dn: 22.0, beta: 1.0 },
        },
        Case {
            name: "{d_max, gamma, beta}",
            req: DescriptorRequest { d_max: Some(60.0), gamma: Some(0.9), beta: Some(0.6), ..req() },
            want: Resolved { d_max: 60.0, l_aaa: 60.0 / 0.9, d_pn: 20.0, d_dn: 20.0, beta: 0.6 },
        },
        Case {
            name: "{d_max, l_aaa, d_pn, d_dn, beta} + ILT",
            req: DescriptorRequest {
                d_max: Some(45.0),
                l_aaa: Some(60.0),
                d_pn: Some(18.0),
                d_dn: Some(14.0),
                beta: Some(0.75),
                wall_thickness_ilt: 4.0,
                ..req()
            },
            want: Resolved { d_max: 45.0, l_aaa: 60.0, d_pn: 18.0, d_dn: 14.0, beta: 0.75 },
        },
        Case {
            name: "{d_max, d_pn, chi, l_aaa} consistent",
            req: DescriptorRequest {
                d_max: Some(55.0),
                d_pn: Some(22.0),
                chi: Some(2.5),
                l_aaa: Some(72.0),
                wall_thickness_intima: 0.5,
                wall_thickness_media: 0.3,
                wall_thickness_adventitia: 0.7,
                ..req()
            },
            want: Resolved { d_max: 55.0, l_aaa: 72.0, d_pn: 22.0, d_dn: 22.0, beta: 1.0 },
        },
        Case {
            name: "{d_max, l_aaa, beta, d_dn}, long",
            req: DescriptorRequest {
                d_max: Some(80.0),
                l_aaa: Some(110.0),
                beta: Some(0.5),
                d_dn: Some(18.0),
                length: 160.0,
                ..req()
            },
            want: Resolved { d_max: 80.0, l_aaa: 110.0, d_pn: 18.0, d_dn: 18.0, beta: 0.5 },
        },
    ]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn close(a: &Resolved, b: &Resolved) -> bool {
    [(a.d_max, b.d_max), (a.l_aaa, b.l_aaa), (a.d_pn, b.d_pn), (a.d_dn, b.d_dn), (a.beta, b.beta)]
        .iter()
        .all(|&(x, y)| rel(x, y) < 1e-12)
}

/// Builds the case as the CLI does (full layered stack, default resolution) and measures it.
fn build_and_measure(c: &Case) -> (Resolved, Descriptors) {
    let res = Resolution::default();
    let (loft, r) = sac_from_descriptors(&c.req, Interp::Pchip, &res).unwrap_or_else(|e| panic!("{}: {e}", c.name));
    for set in [RegionSet::Layered, RegionSet::Wall, RegionSet::Aneupy] {
        let model = build_model(&loft, &set.stack(), &res, &Tolerances::default()).unwrap();
        for i in 0..model.regions.len() {
            let (mesh, _) = model.region_mesh(i);
            check_closed_oriented(&mesh)
                .unwrap_or_else(|e| panic!("{}: {:?} not closed: {e}", c.name, model.regions[i].region));
        }
        let d = descriptors(&model);
        if set != RegionSet::Layered {
            continue;
        }
        return (r, d);
    }
    unreachable!()
}

#[test]
fn measured_descriptors_match_the_request() {
    let mut table = String::from(
        "| request | D_max req / meas [mm] | L_AAA req / meas [mm] | D_pn req / meas [mm] | D_dn req / meas [mm] | beta req / meas | gamma req / meas | chi req / meas | largest rel. error |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cases() {
        let (r, d) = build_and_measure(&c);
        assert!(close(&r, &c.want), "{}: resolved {r:?}, expected {:?}", c.name, c.want);
        let pairs = [
            ("d_max", r.d_max, d.d_max, 1e-9),
            ("l_aaa", r.l_aaa, d.l_aaa, 2e-3),
            ("d_pn", r.d_pn, d.d_pn, 1e-9),
            ("d_dn", r.d_dn, d.d_dn, 1e-9),
            ("beta", r.beta, d.beta, 1e-9),
            ("gamma", r.gamma(), d.gamma, 2e-3),
            ("chi", r.chi(), d.chi, 1e-9),
        ];
        let worst = pairs.iter().map(|p| rel(p.2, p.1)).fold(0.0, f64::max);
        for (name, want, got, tight) in pairs {
            // The promise is 1%; the construction gives far better, so assert that.
            assert!(rel(got, want) < 0.01, "{}: {name} requested {want}, measured {got}", c.name);
            assert!(
                rel(got, want) <= tight,
                "{}: {name} requested {want}, measured {got} ({:e})",
                c.name,
                rel(got, want)
            );
        }
        table.push_str(&format!(
            "| {} | {:.2} / {:.4} | {:.2} / {:.4} | {:.2} / {:.4} | {:.2} / {:.4} | {:.3} / {:.5} | {:.4} / {:.5} | {:.4} / {:.5} | {:.1e} |\n",
            c.name, r.d_max, d.d_max, r.l_aaa, d.l_aaa, r.d_pn, d.d_pn, r.d_dn, d.d_dn, r.beta, d.beta, r.gamma(), d.gamma, r.chi(), d.chi, worst
        ));
    }
    eprintln!("\n{table}");
}

#[test]
fn the_sac_is_centred_and_the_shift_points_plus_x() {
    let c = &cases()[2];
    let res = Resolution::default();
    let (loft, r) = sac_from_descriptors(&c.req, Interp::Pchip, &res).unwrap();
    let sac = loft.stations.iter().find(|s| s.name == "sac").unwrap();
    assert!((sac.s - 50.0).abs() < 1e-12);
    let e = 0.5 * r.d_max * (1.0 - r.beta) / (1.0 + r.beta);
    assert!((sac.center.x - e).abs() < 1e-12 && sac.center.y == 0.0);
    // The frame's normal, along which center.x offsets, is +x on the straight z axis.
    let f = &loft.centerline.frames(&[sac.s], centerline::FrameMode::RotationMinimising).unwrap()[0];
    assert!((f.normal - glam::DVec3::X).length() < 1e-12, "{:?}", f.normal);
    // Necks straight and centred: both ends of the loft have no offset and the neck radius.
    for s in [0.0, loft.length()] {
        assert_eq!(loft.center(s).x, 0.0);
    }
    // The wall is an inward offset of the outer wall: 3 mm of layers everywhere.
    for k in 0..=100 {
        let s = loft.length() * k as f64 / 100.0;
        let radii = loft.radii(s);
        assert!((radii[4] - radii[1] - 3.0).abs() < 1e-9, "wall at {s}: {radii:?}");
    }
}

#[test]
fn finer_resolution_keeps_l_aaa_within_a_percent() {
    // Solved at the default, built finer: the onset moves by the ring spacing only.
    let c = &cases()[0];
    let (loft, r) = sac_from_descriptors(&c.req, Interp::Pchip, &Resolution::default()).unwrap();
    let fine = Resolution { edge_length: 0.5, ..Default::default() };
    let m = build_model(&loft, &RegionSet::Wall.stack(), &fine, &Tolerances::default()).unwrap();
    let d = descriptors(&m);
    assert!(rel(d.l_aaa, r.l_aaa) < 0.01, "{} vs {}", d.l_aaa, r.l_aaa);
    // And solved at the finer resolution, it matches there.
    let (loft, _) = sac_from_descriptors(&c.req, Interp::Pchip, &fine).unwrap();
    let m = build_model(&loft, &RegionSet::Wall.stack(), &fine, &Tolerances::default()).unwrap();
    assert!(rel(descriptors(&m).l_aaa, r.l_aaa) < 2e-3);
}

#[test]
fn defaults_fill_the_subset_as_documented() {
    // Nothing given: 20 mm necks, chi 2.5, gamma 0.8, symmetric.
    let r = resolve(&req()).unwrap();
    assert!(close(&r, &Resolved { d_max: 50.0, l_aaa: 62.5, d_pn: 20.0, d_dn: 20.0, beta: 1.0 }), "{r:?}");
    // Only a distal neck: the proximal neck follows it.
    let r = resolve(&DescriptorRequest { d_dn: Some(16.0), ..req() }).unwrap();
    assert!(close(&r, &Resolved { d_max: 40.0, l_aaa: 50.0, d_pn: 16.0, d_dn: 16.0, beta: 1.0 }), "{r:?}");
    // d_pn from d_max and chi; l_aaa from d_max and gamma.
    let r = resolve(&DescriptorRequest { d_max: Some(54.0), chi: Some(3.0), gamma: Some(0.75), ..req() }).unwrap();
    assert!(close(&r, &Resolved { d_max: 54.0, l_aaa: 72.0, d_pn: 18.0, d_dn: 18.0, beta: 1.0 }), "{r:?}");
    // d_max from gamma and l_aaa, then d_pn from chi.
    let r = resolve(&DescriptorRequest { l_aaa: Some(60.0), gamma: Some(0.8), chi: Some(2.4), ..req() }).unwrap();
    assert!(close(&r, &Resolved { d_max: 48.0, l_aaa: 60.0, d_pn: 20.0, d_dn: 20.0, beta: 1.0 }), "{r:?}");
    // Only l_aaa: d_max from the default chi, not from the default gamma.
    let r = resolve(&DescriptorRequest { l_aaa: Some(55.0), ..req() }).unwrap();
    assert!(close(&r, &Resolved { d_max: 50.0, l_aaa: 55.0, d_pn: 20.0, d_dn: 20.0, beta: 1.0 }), "{r:?}");
    // Over-determined and consistent to round-off is fine.
    let r = resolve(&DescriptorRequest {
        d_max: Some(50.0),
        d_pn: Some(15.0),
        chi: Some(50.0 / 15.0),
        l_aaa: Some(70.0),
        gamma: Some(50.0 / 70.0),
        ..req()
    });
    assert!(r.is_ok(), "{r:?}");
}

/// Check helper: the request fails with an input error whose field and text mention `words`.
fn input_error(r: DescriptorRequest, words: &[&str]) -> String {
    match resolve(&r) {
        Err(e @ SweepError::Input { .. }) => {
            let text = e.to_string();
            for w in words {
                assert!(text.contains(w), "{text:?} should mention {w:?}");
            }
            // sac_from_descriptors reports the same error.
            assert_eq!(sac_from_descriptors(&r, Interp::Pchip, &Resolution::default()).unwrap_err(), e);
            text
        }
        other => panic!("expected an input error mentioning {words:?}, got {other:?}"),
    }
}

#[test]
fn inconsistent_subsets_are_input_errors_naming_the_fields() {
    let t = input_error(
        DescriptorRequest { d_max: Some(60.0), d_pn: Some(20.0), chi: Some(2.5), ..req() },
        &["d_max", "d_pn", "chi", "60", "2.5", "d_max / d_pn"],
    );
    eprintln!("{t}");
    let t = input_error(
        DescriptorRequest { d_max: Some(50.0), l_aaa: Some(70.0), gamma: Some(0.8), ..req() },
        &["d_max", "l_aaa", "gamma", "70", "0.8", "d_max / l_aaa"],
    );
    eprintln!("{t}");
    // A chain: d_max from chi * d_pn disagrees with the given gamma and l_aaa; the message
    // says where d_max came from.
    let t = input_error(
        DescriptorRequest { chi: Some(3.0), d_pn: Some(20.0), gamma: Some(0.75), l_aaa: Some(70.0), ..req() },
        &["gamma", "l_aaa", "chi * d_pn"],
    );
    eprintln!("{t}");
    // A distal neck does not enter chi (D_max / D_pn): the given d_pn still contradicts it.
    input_error(
        DescriptorRequest { d_max: Some(50.0), d_pn: Some(20.0), chi: Some(2.0), d_dn: Some(18.0), ..req() },
        &["chi"],
    );
}

#[test]
fn impossible_values_are_input_errors_naming_the_field() {
    input_error(DescriptorRequest { beta: Some(1.5), ..req() }, &["beta", "1.5", "(0, 1]"]);
    input_error(DescriptorRequest { beta: Some(0.0), ..req() }, &["beta"]);
    input_error(DescriptorRequest { d_max: Some(-5.0), ..req() }, &["d_max", "-5"]);
    input_error(DescriptorRequest { l_aaa: Some(f64::NAN), ..req() }, &["l_aaa", "NaN"]);
    input_error(DescriptorRequest { d_pn: Some(f64::INFINITY), ..req() }, &["d_pn"]);
    input_error(DescriptorRequest { gamma: Some(0.0), ..req() }, &["gamma"]);
    input_error(DescriptorRequest { chi: Some(-1.0), ..req() }, &["chi"]);
    input_error(DescriptorRequest { length: 0.0, ..req() }, &["length"]);
    input_error(DescriptorRequest { wall_thickness_media: -1.0, ..req() }, &["wall_thickness_media"]);
    // No sac: D_max not above the necks (directly, through chi, or against a wider distal neck).
    input_error(DescriptorRequest { d_max: Some(20.0), d_pn: Some(20.0), ..req() }, &["d_max", "no sac", "d_pn"]);
    let t = input_error(DescriptorRequest { chi: Some(1.0), ..req() }, &["d_max", "no sac", "chi * d_pn"]);
    eprintln!("{t}");
    input_error(
        DescriptorRequest { d_max: Some(30.0), d_pn: Some(20.0), d_dn: Some(32.0), ..req() },
        &["d_max", "d_dn", "no sac"],
    );
    // Too long for the model: the message suggests a length that works.
    let t = input_error(
        DescriptorRequest { d_max: Some(50.0), l_aaa: Some(95.0), ..req() },
        &["length", "100", "neck", "at least"],
    );
    eprintln!("{t}");
    let need = min_length(
        &resolve(&DescriptorRequest { d_max: Some(50.0), l_aaa: Some(95.0), length: 1000.0, ..req() }).unwrap(),
    );
    let ok = DescriptorRequest { d_max: Some(50.0), l_aaa: Some(95.0), length: need.ceil(), ..req() };
    let (_, r) = sac_from_descriptors(&ok, Interp::Pchip, &Resolution::default()).unwrap();
    assert_eq!(r.l_aaa, 95.0);
    // A wall or thrombus that leaves no lumen.
    let t = input_error(
        DescriptorRequest { d_pn: Some(5.0), d_max: Some(30.0), ..req() },
        &["wall_thickness_intima", "no lumen", "neck"],
    );
    eprintln!("{t}");
    input_error(
        DescriptorRequest { d_max: Some(30.0), wall_thickness_ilt: 13.0, ..req() },
        &["wall_thickness_ILT", "no lumen", "sac"],
    );
}

#[test]
fn c2_matches_or_is_refused() {
    // The natural cubic may overshoot the sac station (then D_max would not be the requested
    // one, and that is a geometry error naming pchip, not a silently wrong shape); where it
    // does not, the measured descriptors must really match.
    for c in cases() {
        match sac_from_descriptors(&c.req, Interp::C2, &Resolution::default()) {
            Err(e @ SweepError::Overshoot { .. }) => {
                let m = e.to_string();
                eprintln!("c2 {}: {m}", c.name);
                assert!(m.contains("pchip"), "{m}")
            }
            Ok((loft, r)) => {
                let m = build_model(&loft, &RegionSet::Wall.stack(), &Resolution::default(), &Tolerances::default())
                    .unwrap();
                let d = descriptors(&m);
                eprintln!("c2 {}: matched, l_aaa {} vs {}", c.name, d.l_aaa, r.l_aaa);
                assert!(rel(d.d_max, r.d_max) < 1e-9 && rel(d.l_aaa, r.l_aaa) < 2e-3 && rel(d.beta, r.beta) < 1e-9);
            }
            Err(e) => panic!("{e}"),
        }
    }
}

#[test]
fn a_grid_of_shapes_matches_at_the_length_they_need() {
    // Slender to squat sacs, barely to strongly dilated, symmetric to strongly eccentric, with
    // unequal necks; each in the shortest model `min_length` allows.
    let res = Resolution::default();
    let mut worst = 0.0f64;
    for chi in [1.1, 2.0, 4.0] {
        for gamma in [0.3, 1.0, 3.0] {
            for (beta, d_dn) in [(1.0, 20.0), (0.2, 15.0)] {
                let mut q = DescriptorRequest {
                    chi: Some(chi),
                    gamma: Some(gamma),
                    d_pn: Some(20.0),
                    beta: Some(beta),
                    d_dn: Some(d_dn),
                    length: 1e4,
                    ..req()
                };
                if chi * 20.0 <= 1.01 * d_dn {
                    continue;
                }
                q.length = min_length(&resolve(&q).unwrap()).ceil();
                let (loft, r) = sac_from_descriptors(&q, Interp::Pchip, &res).unwrap_or_else(|e| panic!("{q:?}: {e}"));
                let m = build_model(&loft, &RegionSet::Wall.stack(), &res, &Tolerances::default()).unwrap();
                for i in 0..m.regions.len() {
                    check_closed_oriented(&m.region_mesh(i).0).unwrap();
                }
                let d = descriptors(&m);
                for (name, want, got) in [
                    ("d_max", r.d_max, d.d_max),
                    ("l_aaa", r.l_aaa, d.l_aaa),
                    ("d_pn", r.d_pn, d.d_pn),
                    ("d_dn", r.d_dn, d.d_dn),
                    ("beta", r.beta, d.beta),
                    ("gamma", r.gamma(), d.gamma),
                    ("chi", r.chi(), d.chi),
                ] {
                    assert!(
                        rel(got, want) < 2e-3,
                        "chi {chi} gamma {gamma} beta {beta} d_dn {d_dn}: {name} {want} vs {got}"
                    );
                    worst = worst.max(rel(got, want));
                }
            }
        }
    }
    eprintln!("grid: largest relative descriptor error {worst:e}");
}

//! The global overlap check (issue 14, item 1): a sweep whose distinct parts meet is refused
//! as a geometry error naming both arc lengths, legitimate tight bends are built, and on random
//! centerlines every model that builds is free of self-intersections.

use aneumesh::{build, Error, ModelRequest, Options, Patient, PatientSources, Request, Sections};
use aneumesh_core::{check_closed_oriented, intersect::find_self_intersections};
use serde_json::json;

fn options() -> Options {
    Options { edge_length: 1.5, segments: Some(48), ..Options::default() }
}

fn sections(file: serde_json::Value) -> Request {
    Request {
        model: ModelRequest::Sections(Sections { label: "<test>".into(), text: file.to_string() }),
        options: options(),
    }
}

/// Stations of radii `radii` at `origins`.
fn stations(origins: &[[f64; 3]], radii: &[f64]) -> serde_json::Value {
    let st: Vec<_> = origins.iter().map(|o| json!({"origin": o, "radii": radii})).collect();
    json!({ "stations": st })
}

/// The two arc lengths of an overlap refusal, after checking its kind and wording.
fn overlap_arc_lengths(r: Result<aneumesh::Build, Error>) -> (f64, f64) {
    let m = match r {
        Err(Error::Geometry(m)) => m,
        Err(e) => panic!("expected a geometry error, got {e:?}"),
        Ok(_) => panic!("expected the overlap refusal, the model was built"),
    };
    assert!(m.contains("comes back within") && m.contains("must not double back"), "{m}");
    let rest = m.split("arc lengths ").nth(1).unwrap_or_else(|| panic!("no arc lengths in: {m}"));
    let mut words = rest.split_whitespace();
    let s0: f64 = words.next().unwrap().parse().unwrap_or_else(|_| panic!("{m}"));
    assert_eq!(words.next(), Some("and"), "{m}");
    let s1: f64 = words.next().unwrap().parse().unwrap_or_else(|_| panic!("{m}"));
    assert!(s0 < s1, "{m}");
    (s0, s1)
}

fn line(zs: &[f64]) -> Vec<[f64; 3]> {
    zs.iter().map(|&z| [0.0, 0.0, z]).collect()
}

#[test]
fn a_centerline_that_doubles_back_is_refused() {
    let zs = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 40.0, 30.0, 20.0];
    // As sections on the spline through their origins.
    let (s0, s1) = overlap_arc_lengths(build(&sections(stations(&line(&zs), &[8.0, 10.0]))));
    assert!(s1 > 50.0 && s0 < 50.0, "{s0} {s1}");
    // As a patient's centerline with area profiles over its whole length.
    let rows = |area: f64| (0..=20).map(|i| [6.0 * i as f64, area]).collect::<Vec<_>>();
    let src =
        PatientSources { centerline: "<array>".into(), wall_area: "<array>".into(), lumen_area: "<array>".into() };
    let patient = Patient::new(line(&zs), rows(314.0), rows(201.0), src);
    let r = build(&Request { model: ModelRequest::Patient(patient), options: options() });
    let (s0, s1) = overlap_arc_lengths(r);
    assert!(s1 > 50.0 && s0 < 50.0, "{s0} {s1}");
}

#[test]
fn origins_that_go_backwards_are_refused() {
    overlap_arc_lengths(build(&sections(stations(&line(&[0.0, 50.0, 20.0]), &[8.0, 10.0]))));
}

/// Points of a helix of coil radius `coil` and `pitch`, `turns` turns, `per_turn` points each.
fn helix(coil: f64, pitch: f64, turns: f64, per_turn: usize) -> Vec<[f64; 3]> {
    let n = (turns * per_turn as f64).round() as usize;
    (0..=n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / per_turn as f64;
            [coil * a.cos(), coil * a.sin(), pitch * a / std::f64::consts::TAU]
        })
        .collect()
}

#[test]
fn a_helix_tighter_than_the_diameter_is_refused_and_a_looser_one_built() {
    // Tube radius 10 (diameter 20): pitch 15 overlaps turn on turn, pitch 24 leaves 4 mm.
    let (s0, s1) = overlap_arc_lengths(build(&sections(stations(&helix(25.0, 15.0, 2.0, 12), &[8.0, 10.0]))));
    // One turn is about 157 mm of arc.
    assert!(s1 - s0 > 100.0, "{s0} {s1}");
    let b = build(&sections(stations(&helix(25.0, 24.0, 2.0, 12), &[8.0, 10.0]))).unwrap_or_else(|e| panic!("{e}"));
    assert_clean(&b);
}

fn assert_clean(b: &aneumesh::Build) {
    for s in b.surfaces() {
        check_closed_oriented(&s.mesh).unwrap_or_else(|e| panic!("{}: {e}", s.name));
        let x = find_self_intersections(&s.mesh, 1);
        assert!(x.is_empty(), "{} intersects itself: triangles {x:?}", s.name);
    }
}

#[test]
fn the_arch_and_a_tight_u_turn_are_built() {
    let arch = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/sections/arch.json")).unwrap();
    let r = Request {
        model: ModelRequest::Sections(Sections { label: "arch.json".into(), text: arch }),
        options: options(),
    };
    assert_clean(&build(&r).unwrap_or_else(|e| panic!("arch: {e}")));
    // A U-turn of bend radius 12.5 on a tube of outer radius 10 (the spline through the
    // points bends more tightly where the legs join the arc, up to what the fold check allows):
    // straight legs 25 mm apart, a gap of 5 mm between their walls.
    let (big, r) = (12.5, 10.0);
    let mut origins: Vec<[f64; 3]> = (0..4).map(|i| [big, 0.0, -40.0 + 10.0 * i as f64]).collect();
    origins.extend((0..=12).map(|i| {
        let a = std::f64::consts::PI * i as f64 / 12.0;
        [big * a.cos(), 0.0, big * a.sin()]
    }));
    origins.extend((1..=4).map(|i| [-big, 0.0, -10.0 * i as f64]));
    let b = build(&sections(stations(&origins, &[r - 2.0, r]))).unwrap_or_else(|e| panic!("U-turn: {e}"));
    assert_clean(&b);
    // The same U-turn with legs that converge (5 mm closer per 25 mm down): they meet.
    let converging: Vec<[f64; 3]> =
        origins.iter().map(|p| if p[2] < 0.0 { [p[0] + 0.2 * p[2] * p[0].signum(), p[1], p[2]] } else { *p }).collect();
    let (s0, s1) = overlap_arc_lengths(build(&sections(stations(&converging, &[r - 2.0, r]))));
    assert!(s0 < 40.0 && s1 > 80.0, "{s0} {s1}");
    // 350 degrees of a torus of radius 11 with a tube of radius 10: embedded, the end sections
    // lie in planes through the torus's axis that the tube never reaches.
    let ring: Vec<[f64; 3]> = (0..=35)
        .map(|i| {
            let a = (10.0 * i as f64).to_radians();
            [11.0 * a.cos(), 0.0, 11.0 * a.sin()]
        })
        .collect();
    assert_clean(&build(&sections(stations(&ring, &[r - 2.0, r]))).unwrap_or_else(|e| panic!("torus: {e}")));
}

/// xorshift64*: a small deterministic generator for the property test.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    fn unit(&mut self) -> glam::DVec3 {
        loop {
            let v = glam::DVec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

/// Random centerlines (4 to 8 points, steps of 15 to 40 mm, turns of 30 to 110 degrees, often
/// about the same axis as the turn before, so that many coil back on themselves) and random
/// radii (outer 2 to 9 mm, a wall of 0.5 to 3 mm): every model that builds has region surfaces
/// that are closed, oriented and free of self-intersections, and every refusal is an error, not
/// a panic.
#[test]
fn random_sweeps_that_build_do_not_intersect_themselves() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut built, mut overlaps, mut other) = (0, 0, std::collections::BTreeMap::new());
    for case in 0..200 {
        let points = 4 + (rng.next() * 5.0) as usize;
        let mut p = glam::DVec3::ZERO;
        let mut dir = glam::DVec3::Z;
        let mut side = glam::DVec3::X;
        let mut st = Vec::new();
        for i in 0..points {
            if i > 0 {
                let turn = rng.range(30f64.to_radians(), 110f64.to_radians());
                let u = if rng.next() < 0.6 { side } else { rng.unit() };
                side = (u - dir * u.dot(dir)).normalize_or(glam::DVec3::X);
                let next = (dir * turn.cos() + side * turn.sin()).normalize();
                // Keep turning the same way about the same axis.
                side = (-dir * turn.sin() + side * turn.cos()).normalize();
                dir = next;
                p += dir * rng.range(15.0, 40.0);
            }
            let r = rng.range(2.0, 9.0);
            let wall = rng.range(0.5, 3.0).min(0.5 * r);
            st.push(json!({"origin": p.to_array(), "radii": [r - wall, r]}));
        }
        let file = json!({ "stations": st });
        let request = Request {
            model: ModelRequest::Sections(Sections { label: format!("case {case}"), text: file.to_string() }),
            options: Options {
                edge_length: 2.0,
                segments: Some(24),
                formats: Some(vec![aneumesh_io::Format::Stl]),
                preview: false,
                ..Options::default()
            },
        };
        let result =
            std::panic::catch_unwind(|| build(&request)).unwrap_or_else(|_| panic!("case {case} panicked: {}", file));
        match result {
            Ok(b) => {
                built += 1;
                for s in b.surfaces() {
                    check_closed_oriented(&s.mesh).unwrap_or_else(|e| panic!("case {case} {}: {e}\n{file}", s.name));
                    let x = find_self_intersections(&s.mesh, 1);
                    assert!(x.is_empty(), "case {case}: {} intersects itself ({x:?})\n{file}", s.name);
                }
            }
            Err(Error::Geometry(m)) if m.contains("comes back within") => overlaps += 1,
            Err(e) => {
                *other.entry(e.message().split_whitespace().take(4).collect::<Vec<_>>().join(" ")).or_insert(0) += 1
            }
        }
    }
    eprintln!("{built} built, {overlaps} refused as overlaps, other refusals: {other:?}");
    assert!(built >= 20 && overlaps >= 10, "{built} built, {overlaps} overlaps, other: {other:?}");
}

//! STEP AP214 (ISO 10303-21 exchange structure, ISO 10303-42 topology and geometry): every
//! solid a `MANIFOLD_SOLID_BREP` of one `CLOSED_SHELL` of `ADVANCED_FACE`s on
//! `B_SPLINE_SURFACE_WITH_KNOTS` (the complex rational form where weights are not all 1) and
//! `PLANE`s, edges on B-spline curves, in one `ADVANCED_BREP_SHAPE_REPRESENTATION` in
//! millimetres. The header has no time stamp: the same solids give the same bytes.

use crate::brep::{FaceGeometry, Solid};
use crate::num::{push_real, real};
use crate::nurbs::{knot_multiplicities, Curve, Surface};
use glam::{DVec3, DVec4};
use std::fmt::Write;

/// The entities of one file, numbered from 1 in the order they are added.
struct Entities {
    text: String,
    next: usize,
}

impl Entities {
    fn add(&mut self, entity: &str) -> usize {
        let id = self.next;
        self.next += 1;
        // Writing to a String cannot fail.
        let _ = writeln!(self.text, "#{id}={entity};");
        id
    }

    fn point(&mut self, p: DVec3) -> usize {
        self.coordinates(&[p.x, p.y, p.z])
    }

    /// A `CARTESIAN_POINT` written straight into the text (the bulk of every file).
    fn coordinates(&mut self, c: &[f64]) -> usize {
        let id = self.next;
        self.next += 1;
        let _ = write!(self.text, "#{id}=CARTESIAN_POINT('',(");
        for (k, &x) in c.iter().enumerate() {
            if k > 0 {
                self.text.push(',');
            }
            push_real(&mut self.text, x);
        }
        self.text.push_str("));\n");
        id
    }

    fn direction(&mut self, d: DVec3) -> usize {
        self.add(&format!("DIRECTION('',({},{},{}))", real(d.x), real(d.y), real(d.z)))
    }

    fn point2(&mut self, x: f64, y: f64) -> usize {
        self.coordinates(&[x, y])
    }

    /// Control points as Cartesian points (divided by their weights), in 2D for a parameter
    /// plane's curve.
    fn points(&mut self, control: &[DVec4], two_d: bool) -> String {
        let mut ids = String::with_capacity(8 * control.len());
        for (k, h) in control.iter().enumerate() {
            let p = h.truncate() / h.w;
            let id = if two_d { self.point2(p.x, p.y) } else { self.point(p) };
            let _ = write!(ids, "{}#{id}", if k > 0 { "," } else { "" });
        }
        ids
    }
}

fn list<T>(items: &[T], f: impl Fn(&mut String, &T)) -> String {
    let mut out = String::with_capacity(20 * items.len());
    for (k, item) in items.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        f(&mut out, item);
    }
    out
}

fn knots_text(knots: &[f64]) -> (String, String) {
    let (values, mult) = knot_multiplicities(knots);
    (list(&mult, |o, m| o.push_str(&m.to_string())), list(&values, |o, &k| push_real(o, k)))
}

fn curve(e: &mut Entities, c: &Curve, two_d: bool) -> usize {
    let pts = e.points(&c.control, two_d);
    let (mult, knots) = knots_text(&c.knots);
    let closed = ".F.";
    let p = c.degree;
    if c.is_rational() {
        let w = list(&c.control, |o, h| push_real(o, h.w));
        e.add(&format!(
            "(BOUNDED_CURVE()B_SPLINE_CURVE({p},({pts}),.UNSPECIFIED.,{closed},.F.)B_SPLINE_CURVE_WITH_KNOTS(({mult}),({knots}),.UNSPECIFIED.)CURVE()GEOMETRIC_REPRESENTATION_ITEM()RATIONAL_B_SPLINE_CURVE(({w}))REPRESENTATION_ITEM(''))"
        ))
    } else {
        e.add(&format!(
            "B_SPLINE_CURVE_WITH_KNOTS('',{p},({pts}),.UNSPECIFIED.,{closed},.F.,({mult}),({knots}),.UNSPECIFIED.)"
        ))
    }
}

fn surface(e: &mut Entities, s: &Surface) -> usize {
    let rows: Vec<String> =
        (0..s.nu).map(|i| format!("({})", e.points(&s.control[i * s.nv..(i + 1) * s.nv], false))).collect();
    let net = rows.join(",");
    let (um, uk) = knots_text(&s.knots_u);
    let (vm, vk) = knots_text(&s.knots_v);
    let (pu, pv) = (s.degree_u, s.degree_v);
    let u_closed = ".F.";
    let v_closed = ".F.";
    if s.is_rational() {
        let w: Vec<String> = (0..s.nu)
            .map(|i| format!("({})", list(&s.control[i * s.nv..(i + 1) * s.nv], |o, h| push_real(o, h.w))))
            .collect();
        let w = w.join(",");
        e.add(&format!(
            "(BOUNDED_SURFACE()B_SPLINE_SURFACE({pu},{pv},({net}),.UNSPECIFIED.,{u_closed},{v_closed},.F.)B_SPLINE_SURFACE_WITH_KNOTS(({um}),({vm}),({uk}),({vk}),.UNSPECIFIED.)GEOMETRIC_REPRESENTATION_ITEM()RATIONAL_B_SPLINE_SURFACE(({w}))REPRESENTATION_ITEM('')SURFACE())"
        ))
    } else {
        e.add(&format!(
            "B_SPLINE_SURFACE_WITH_KNOTS('',{pu},{pv},({net}),.UNSPECIFIED.,{u_closed},{v_closed},.F.,({um}),({vm}),({uk}),({vk}),.UNSPECIFIED.)"
        ))
    }
}

/// Escapes a name for a STEP string (apostrophes doubled; `#`, which [`shifted`] would take for a
/// reference, and anything outside printable ASCII replaced, as the exchange structure's basic alphabet is ASCII).
fn string(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c == '\'' {
                "''".to_string()
            } else if (' '..='~').contains(&c) && c != '#' {
                c.to_string()
            } else {
                "_".into()
            }
        })
        .collect()
}

fn solid(e: &mut Entities, s: &Solid, ctx2: usize) -> usize {
    let vertices: Vec<usize> = s
        .vertices
        .iter()
        .map(|&p| {
            let pt = e.point(p);
            e.add(&format!("VERTEX_POINT('',#{pt})"))
        })
        .collect();
    let geometries: Vec<usize> = s.faces.iter().map(|face| geometry(e, &face.geometry)).collect();
    let edges: Vec<usize> = s
        .edges
        .iter()
        .map(|edge| {
            let c = curve(e, &edge.curve, false);
            let pcurves: Vec<String> = edge
                .pcurves
                .iter()
                .map(|(f, pc)| {
                    let c2 = curve(e, pc, true);
                    let rep = e.add(&format!("DEFINITIONAL_REPRESENTATION('',(#{c2}),#{ctx2})"));
                    format!("#{}", e.add(&format!("PCURVE('',#{},#{rep})", geometries[*f])))
                })
                .collect();
            let seam = edge.pcurves.len() == 2 && edge.pcurves[0].0 == edge.pcurves[1].0;
            let kind = if seam { "SEAM_CURVE" } else { "SURFACE_CURVE" };
            let g = if pcurves.is_empty() {
                c
            } else {
                e.add(&format!("{kind}('',#{c},({}),.PCURVE_S1.)", pcurves.join(",")))
            };
            e.add(&format!("EDGE_CURVE('',#{},#{},#{g},.T.)", vertices[edge.start], vertices[edge.end]))
        })
        .collect();
    let mut faces = Vec::new();
    for (face, &g) in s.faces.iter().zip(&geometries) {
        let mut bounds = Vec::new();
        for (k, lp) in face.loops.iter().enumerate() {
            let oriented: Vec<String> = lp
                .iter()
                .map(|&(edge, fwd)| {
                    format!("#{}", e.add(&format!("ORIENTED_EDGE('',*,*,#{},{})", edges[edge], flag(fwd))))
                })
                .collect();
            let lid = e.add(&format!("EDGE_LOOP('',({}))", oriented.join(",")));
            let kind = if k == 0 { "FACE_OUTER_BOUND" } else { "FACE_BOUND" };
            bounds.push(format!("#{}", e.add(&format!("{kind}('',#{lid},.T.)"))));
        }
        faces.push(format!(
            "#{}",
            e.add(&format!("ADVANCED_FACE('',({}),#{g},{})", bounds.join(","), flag(face.same_sense)))
        ));
    }
    let shell = e.add(&format!("CLOSED_SHELL('',({}))", faces.join(",")));
    e.add(&format!("MANIFOLD_SOLID_BREP('{}',#{shell})", string(&s.name)))
}

fn geometry(e: &mut Entities, g: &FaceGeometry) -> usize {
    match g {
        FaceGeometry::Nurbs(surf) => surface(e, surf),
        FaceGeometry::Plane(p) => {
            let (o, n, x) = (e.point(p.origin), e.direction(p.normal), e.direction(p.x_dir));
            let ax = e.add(&format!("AXIS2_PLACEMENT_3D('',#{o},#{n},#{x})"));
            e.add(&format!("PLANE('',#{ax})"))
        }
    }
}

fn flag(b: bool) -> &'static str {
    if b {
        ".T."
    } else {
        ".F."
    }
}

/// One solid's entities, numbered from 1 (its own 2D parameter context first, the
/// `MANIFOLD_SOLID_BREP` last), to be placed in a file by [`assemble`] with every reference
/// shifted: a solid written into its region's file and into `model.step` is formatted once.
#[derive(Clone, Debug)]
pub struct Body {
    text: String,
    count: usize,
}

/// The entities of `solid` (which should pass [`Solid::check_closed`]).
pub fn body(solid_: &Solid) -> Body {
    // About 70 bytes per control point (its CARTESIAN_POINT and its share of the lists), reserved
    // at once: growing the text by doubling copied it and touched twice the memory.
    let points: usize = solid_
        .faces
        .iter()
        .map(|f| match &f.geometry {
            FaceGeometry::Nurbs(s) => s.control.len(),
            FaceGeometry::Plane(_) => 4,
        })
        .sum::<usize>()
        + solid_
            .edges
            .iter()
            .map(|e| e.curve.control.len() + e.pcurves.iter().map(|p| p.1.control.len()).sum::<usize>())
            .sum::<usize>();
    let mut e = Entities { text: String::with_capacity(80 * points + 4096), next: 1 };
    let ctx2 = e.add(
        "(GEOMETRIC_REPRESENTATION_CONTEXT(2)PARAMETRIC_REPRESENTATION_CONTEXT()REPRESENTATION_CONTEXT('2D SPACE',''))",
    );
    solid(&mut e, solid_, ctx2);
    Body { count: e.next - 1, text: e.text }
}

/// Appends `text` with every entity reference `#n` turned into `#(n + offset)` (names carry no
/// `#`: [`string`] replaces it).
fn shifted(out: &mut String, text: &str, offset: usize) {
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut copied = 0;
    while i < bytes.len() {
        if bytes[i] == b'#' {
            let start = i + 1;
            let mut j = start;
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
            if j > start {
                out.push_str(&text[copied..start]);
                let n: usize = text[start..j].parse().unwrap_or(0);
                let _ = write!(out, "{}", n + offset);
                copied = j;
            }
            i = j.max(i + 1);
        } else {
            i += 1;
        }
    }
    out.push_str(&text[copied..]);
}

/// The STEP file of `solids`, one product named `product` whose shape is all of them. Every
/// solid should pass [`Solid::check_closed`].
pub fn write(product: &str, solids: &[Solid]) -> String {
    let bodies: Vec<Body> = solids.iter().map(body).collect();
    assemble(product, &bodies.iter().collect::<Vec<_>>())
}

/// The STEP file of the solids' `bodies`, one product named `product` whose shape is all of them.
pub fn assemble(product: &str, bodies: &[&Body]) -> String {
    let name = string(product);
    let mut e = Entities {
        text: String::with_capacity(bodies.iter().map(|b| b.text.len() + b.text.len() / 8).sum::<usize>() + 4096),
        next: 1,
    };
    let app = e.add("APPLICATION_CONTEXT('core data for automotive mechanical design processes')");
    e.add(&format!("APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',2000,#{app})"));
    let pc = e.add(&format!("PRODUCT_CONTEXT('',#{app},'mechanical')"));
    let product_id = e.add(&format!("PRODUCT('{name}','{name}','',(#{pc}))"));
    e.add(&format!("PRODUCT_RELATED_PRODUCT_CATEGORY('part',$,(#{product_id}))"));
    let pdf = e.add(&format!("PRODUCT_DEFINITION_FORMATION('','',#{product_id})"));
    let pdc = e.add(&format!("PRODUCT_DEFINITION_CONTEXT('part definition',#{app},'design')"));
    let pd = e.add(&format!("PRODUCT_DEFINITION('design','',#{pdf},#{pdc})"));
    let pds = e.add(&format!("PRODUCT_DEFINITION_SHAPE('','',#{pd})"));
    let mm = e.add("(LENGTH_UNIT()NAMED_UNIT(*)SI_UNIT(.MILLI.,.METRE.))");
    let rad = e.add("(NAMED_UNIT(*)PLANE_ANGLE_UNIT()SI_UNIT($,.RADIAN.))");
    let sr = e.add("(NAMED_UNIT(*)SI_UNIT($,.STERADIAN.)SOLID_ANGLE_UNIT())");
    let unc = e.add(&format!(
        "UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-7),#{mm},'distance_accuracy_value','confusion accuracy')"
    ));
    let ctx = e.add(&format!(
        "(GEOMETRIC_REPRESENTATION_CONTEXT(3)GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#{unc}))GLOBAL_UNIT_ASSIGNED_CONTEXT((#{mm},#{rad},#{sr}))REPRESENTATION_CONTEXT('',''))"
    ));
    let mut items = Vec::with_capacity(bodies.len());
    for b in bodies {
        let offset = e.next - 1;
        shifted(&mut e.text, &b.text, offset);
        e.next += b.count;
        items.push(format!("#{}", offset + b.count));
    }
    let rep = e.add(&format!("ADVANCED_BREP_SHAPE_REPRESENTATION('{name}',({}),#{ctx})", items.join(",")));
    e.add(&format!("SHAPE_DEFINITION_REPRESENTATION(#{pds},#{rep})"));
    let mut out = String::with_capacity(e.text.len() + 512);
    out.push_str("ISO-10303-21;\nHEADER;\n");
    out.push_str("FILE_DESCRIPTION(('aneumesh B-rep solids'),'2;1');\n");
    let _ = writeln!(out, "FILE_NAME('{name}.step','',(''),(''),'aneumesh','aneumesh','');");
    out.push_str("FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\nENDSEC;\nDATA;\n");
    out.push_str(&e.text);
    out.push_str("ENDSEC;\nEND-ISO-10303-21;\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_are_shifted_and_names_keep_no_hash() {
        let mut out = String::new();
        shifted(&mut out, "#1=A('',#2,(#10,#3));\n#2=B(#1);", 5);
        assert_eq!(out, "#6=A('',#7,(#15,#8));\n#7=B(#6);");
        assert_eq!(string("it's #1"), "it''s _1");
    }

    #[test]
    fn a_model_file_holds_every_body_and_refers_to_existing_entities() {
        let t = crate::tube::tests_cyl();
        let s = crate::brep::layer_solid("a", &t, None, 0, 2, &[1]);
        s.check_closed().unwrap();
        let b = body(&s);
        let text = assemble("model", &[&b, &b]);
        let defined: Vec<usize> =
            text.lines().filter_map(|l| l.strip_prefix('#')?.split('=').next()?.parse().ok()).collect();
        assert_eq!(defined, (1..=defined.len()).collect::<Vec<_>>());
        assert_eq!(text.matches("MANIFOLD_SOLID_BREP").count(), 2);
        for (k, _) in text.match_indices('#') {
            let n: String = text[k + 1..].chars().take_while(|c| c.is_ascii_digit()).collect();
            let n: usize = n.parse().unwrap();
            assert!(n >= 1 && n <= defined.len(), "#{n}");
        }
        assert_eq!(text, assemble("model", &[&body(&s), &body(&s)]));
    }
}

//! IGES 5.3: every solid a manifold solid B-rep object (entity 186) of one closed shell (514)
//! of faces (510) on rational B-spline surfaces (128), bounded by loops (508) of edges (504)
//! on B-spline curves (126) between vertices (502), each edge use with its parameter-space
//! curve. Planar caps are bilinear 128 patches on the plane's own coordinates, so a cap's
//! parameter curves are the ring's points in the plane. The global section's date is fixed:
//! the same solids give the same bytes.

use crate::brep::{FaceGeometry, Solid};
use crate::num::real;
use crate::nurbs::{Curve, Surface};
use crate::tube::Plane;

/// One entity: type, form, status and its parameters (without the type, which leads them).
struct Entity {
    kind: u32,
    form: u32,
    status: &'static str,
    params: Vec<String>,
}

/// Status numbers: physically dependent geometry, and parameter-space curves.
const DEPENDENT: &str = "00010000";
const PARAMETRIC: &str = "00010500";

struct File {
    entities: Vec<Entity>,
}

impl File {
    /// Adds an entity, returning its directory pointer (the sequence number of its first line).
    fn add(&mut self, kind: u32, form: u32, status: &'static str, params: Vec<String>) -> usize {
        self.entities.push(Entity { kind, form, status, params });
        2 * self.entities.len() - 1
    }

    fn curve(&mut self, c: &Curve, status: &'static str) -> usize {
        let (n, p) = (c.control.len(), c.degree);
        let planar = if status == PARAMETRIC { "1" } else { "0" };
        let closed = if c.control[0] == c.control[n - 1] { "1" } else { "0" };
        let rational = if c.is_rational() { "0" } else { "1" };
        let mut v: Vec<String> =
            vec![(n - 1).to_string(), p.to_string(), planar.into(), closed.into(), rational.into(), "0".into()];
        v.extend(c.knots.iter().map(|&k| real(k)));
        v.extend(c.control.iter().map(|h| real(h.w)));
        for h in &c.control {
            let q = h.truncate() / h.w;
            v.extend([real(q.x), real(q.y), real(q.z)]);
        }
        let (t0, t1) = c.domain();
        v.extend([real(t0), real(t1)]);
        if status == PARAMETRIC {
            v.extend(["0.".into(), "0.".into(), "1.".into()]);
        }
        self.add(126, 0, status, v)
    }

    fn surface(&mut self, s: &Surface) -> usize {
        let rational = if s.is_rational() { "0" } else { "1" };
        let mut v: Vec<String> = vec![
            (s.nu - 1).to_string(),
            (s.nv - 1).to_string(),
            s.degree_u.to_string(),
            s.degree_v.to_string(),
            "0".into(),
            "0".into(),
            rational.into(),
            "0".into(),
            "0".into(),
        ];
        v.extend(s.knots_u.iter().map(|&k| real(k)));
        v.extend(s.knots_v.iter().map(|&k| real(k)));
        // IGES orders the net with the first (u) index varying fastest.
        for j in 0..s.nv {
            v.extend((0..s.nu).map(|i| real(s.at(i, j).w)));
        }
        for j in 0..s.nv {
            for i in 0..s.nu {
                let h = s.at(i, j);
                let q = h.truncate() / h.w;
                v.extend([real(q.x), real(q.y), real(q.z)]);
            }
        }
        let ((u0, u1), (v0, v1)) = s.domain();
        v.extend([real(u0), real(u1), real(v0), real(v1)]);
        self.add(128, 0, DEPENDENT, v)
    }
}

/// The bilinear patch `origin + u x + v y` on [-size, size]^2: a plane whose parameters are
/// the plane's coordinates, as the caps' parameter curves are written.
fn plane_patch(p: &Plane, size: f64) -> Surface {
    let y = p.normal.cross(p.x_dir);
    let corner = |a: f64, b: f64| (p.origin + p.x_dir * a + y * b).extend(1.0);
    Surface {
        degree_u: 1,
        degree_v: 1,
        knots_u: vec![-size, -size, size, size],
        knots_v: vec![-size, -size, size, size],
        nu: 2,
        nv: 2,
        control: vec![corner(-size, -size), corner(-size, size), corner(size, -size), corner(size, size)],
    }
}

fn solid(f: &mut File, s: &Solid) -> usize {
    let mut vl = vec![s.vertices.len().to_string()];
    for p in &s.vertices {
        vl.extend([real(p.x), real(p.y), real(p.z)]);
    }
    let vertex_list = f.add(502, 1, DEPENDENT, vl);
    let curves: Vec<usize> = s.edges.iter().map(|e| f.curve(&e.curve, DEPENDENT)).collect();
    let mut el = vec![s.edges.len().to_string()];
    for (e, &c) in s.edges.iter().zip(&curves) {
        el.extend([
            c.to_string(),
            vertex_list.to_string(),
            (e.start + 1).to_string(),
            vertex_list.to_string(),
            (e.end + 1).to_string(),
        ]);
    }
    let edge_list = f.add(504, 1, DEPENDENT, el);
    let mut faces = Vec::new();
    for (fi, face) in s.faces.iter().enumerate() {
        let surf = match &face.geometry {
            FaceGeometry::Nurbs(surf) => f.surface(surf),
            FaceGeometry::Plane(p) => {
                let reach = s
                    .edges
                    .iter()
                    .flat_map(|e| e.pcurves.iter().filter(|(g, _)| *g == fi))
                    .flat_map(|(_, c)| c.control.iter().map(|h| (h.x / h.w).abs().max((h.y / h.w).abs())))
                    .fold(0.0, f64::max);
                f.surface(&plane_patch(p, 1.25 * reach + 1.0))
            }
        };
        let mut loops = Vec::new();
        for lp in &face.loops {
            let mut v = vec![lp.len().to_string()];
            // A seam is used twice in its loop: its first use takes its first parameter curve.
            let mut used: Vec<usize> = Vec::new();
            for &(e, fwd) in lp {
                let nth = used.iter().filter(|&&u| u == e).count();
                used.push(e);
                let on_face: Vec<&Curve> =
                    s.edges[e].pcurves.iter().filter(|(g, _)| *g == fi).map(|(_, c)| c).collect();
                let pc = on_face.get(nth).or(on_face.first()).map(|c| f.curve(c, PARAMETRIC));
                v.extend(["0".into(), edge_list.to_string(), (e + 1).to_string(), (fwd as u8).to_string()]);
                match pc {
                    Some(pc) => v.extend(["1".into(), "0".into(), pc.to_string()]),
                    None => v.push("0".into()),
                }
            }
            loops.push(f.add(508, 1, DEPENDENT, v));
        }
        let mut fv = vec![surf.to_string(), loops.len().to_string(), "1".into()];
        fv.extend(loops.iter().map(|l| l.to_string()));
        faces.push((f.add(510, 1, DEPENDENT, fv), face.same_sense));
    }
    let mut sv = vec![faces.len().to_string()];
    for (face, same) in &faces {
        sv.extend([face.to_string(), (*same as u8).to_string()]);
    }
    let shell = f.add(514, 1, DEPENDENT, sv);
    f.add(186, 0, "00000000", vec![shell.to_string(), "1".into(), "0".into()])
}

/// A Hollerith string.
fn hollerith(s: &str) -> String {
    let clean: String =
        s.chars().map(|c| if (' '..='~').contains(&c) && c != ',' && c != ';' { c } else { '_' }).collect();
    format!("{}H{clean}", clean.len())
}

/// Lines of at most `width` characters from `items` joined by `,` and ended by `;`, broken only
/// after a delimiter.
fn wrap(items: &[String], width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for (k, item) in items.iter().enumerate() {
        let piece = format!("{item}{}", if k + 1 == items.len() { ';' } else { ',' });
        let last = lines.last_mut().expect("one line at least");
        if !last.is_empty() && last.len() + piece.len() > width {
            lines.push(piece);
        } else {
            last.push_str(&piece);
        }
    }
    lines
}

/// The IGES file of `solids`.
pub fn write(name: &str, solids: &[Solid]) -> String {
    let mut f = File { entities: Vec::new() };
    for s in solids {
        solid(&mut f, s);
    }
    let mut out = String::new();
    let line = |out: &mut String, text: &str, section: char, seq: usize| {
        out.push_str(&format!("{text:<72}{section}{seq:>7}\n"));
    };
    line(
        &mut out,
        &format!(
            "aneumesh B-rep solids: {}",
            name.chars().filter(|c| (' '..='~').contains(c)).take(40).collect::<String>()
        ),
        'S',
        1,
    );
    let max_coord = solids.iter().flat_map(|s| s.vertices.iter()).map(|p| p.abs().max_element()).fold(1.0, f64::max);
    let global: Vec<String> = vec![
        "1H,".into(),
        "1H;".into(),
        hollerith(name),
        hollerith(&format!("{name}.igs")),
        hollerith("aneumesh"),
        hollerith(env!("CARGO_PKG_VERSION")),
        "32".into(),
        "38".into(),
        "6".into(),
        "308".into(),
        "15".into(),
        hollerith(name),
        "1.".into(),
        "2".into(),
        "2HMM".into(),
        "1".into(),
        "1.".into(),
        "15H20000101.000000".into(),
        "1.E-7".into(),
        real(max_coord),
        hollerith("aneumesh"),
        hollerith("aneumesh"),
        "11".into(),
        "0".into(),
        "15H20000101.000000".into(),
    ];
    let g = wrap(&global, 72);
    for (k, text) in g.iter().enumerate() {
        line(&mut out, text, 'G', k + 1);
    }
    // Parameter lines first (their numbers go into the directory).
    let mut p_lines: Vec<(String, usize)> = Vec::new();
    let mut starts = Vec::new();
    for (k, e) in f.entities.iter().enumerate() {
        starts.push(p_lines.len() + 1);
        let mut items = vec![e.kind.to_string()];
        items.extend(e.params.iter().cloned());
        for text in wrap(&items, 64) {
            p_lines.push((text, 2 * k + 1));
        }
    }
    for (k, e) in f.entities.iter().enumerate() {
        let count = starts.get(k + 1).copied().unwrap_or(p_lines.len() + 1) - starts[k];
        let d1 =
            format!("{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}", e.kind, starts[k], 0, 0, 0, 0, 0, 0, e.status);
        let d2 = format!("{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}{:>8}", e.kind, 0, 0, count, e.form, "", "", "", 0);
        line(&mut out, &d1, 'D', 2 * k + 1);
        line(&mut out, &d2, 'D', 2 * k + 2);
    }
    for (k, (text, de)) in p_lines.iter().enumerate() {
        out.push_str(&format!("{text:<64} {de:>7}P{:>7}\n", k + 1));
    }
    let t = format!("S{:>7}G{:>7}D{:>7}P{:>7}", 1, g.len(), 2 * f.entities.len(), p_lines.len());
    line(&mut out, &t, 'T', 1);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_line_is_80_columns_and_the_terminate_line_counts_the_sections() {
        let t = crate::tube::tests_cyl();
        let s = crate::brep::layer_solid("lumen", &t, None, 0, 2, &[1]);
        let text = write("lumen", &[s]);
        assert!(text.lines().all(|l| l.len() == 80), "a line is not 80 columns");
        let count = |c: char| text.lines().filter(|l| l.as_bytes()[72] == c as u8).count();
        let last = text.lines().last().unwrap();
        let expected = format!("S{:>7}G{:>7}D{:>7}P{:>7}", count('S'), count('G'), count('D'), count('P'));
        assert!(last.starts_with(&expected), "{last} vs {expected}");
        // One solid (186) of one shell, three faces (the side and two caps).
        let types: Vec<&str> =
            text.lines().filter(|l| l.as_bytes()[72] == b'D').step_by(2).map(|l| l[..8].trim()).collect();
        assert_eq!(types.iter().filter(|&&t| t == "186").count(), 1);
        assert_eq!(types.iter().filter(|&&t| t == "510").count(), 4);
        assert_eq!(text, write("lumen", &[crate::brep::layer_solid("lumen", &t, None, 0, 2, &[1])]));
    }
}

//! Wavefront OBJ.

use crate::num::{push_f64, push_int};
use crate::{triangles_by_face, Surface, SurfaceError};

/// Wavefront OBJ: a comment header, `o <name>`, every vertex as `v x y z` in full `f64`
/// precision, then per face tag (ascending id) `g <face name>` followed by its triangles as
/// `f a b c` with 1-based vertex indices.
///
/// All vertices come before the first group so that one vertex list serves every group: an
/// edge between two tags (the rim of an inlet) stays shared, and readers that keep OBJ
/// indices see the same vertex numbering as the other formats. OBJ has no place for integer
/// attributes, so `GlobalNodeID` is not written; use VTP or legacy VTK when it is needed.
///
/// # Errors
///
/// What [`Surface::validate`] finds.
pub fn obj(s: &Surface) -> Result<String, SurfaceError> {
    s.validate()?;
    let m = s.mesh;
    let groups = triangles_by_face(s);
    let mut out = String::with_capacity(128 + 60 * m.positions.len() + 24 * m.triangles.len());

    out.push_str("# aneumesh surface ");
    out.push_str(s.name);
    out.push_str(", units mm\n# ");
    push_int(&mut out, m.positions.len());
    out.push_str(" vertices, ");
    push_int(&mut out, m.triangles.len());
    out.push_str(" triangles, ");
    push_int(&mut out, groups.len());
    out.push_str(" face tags\n");

    out.push_str("o ");
    out.push_str(s.name);
    out.push('\n');
    for p in &m.positions {
        out.push('v');
        for x in p.to_array() {
            out.push(' ');
            push_f64(&mut out, x);
        }
        out.push('\n');
    }
    for (_, face, tris) in groups {
        out.push_str("g ");
        out.push_str(&face);
        out.push('\n');
        for t in tris {
            out.push('f');
            for v in m.triangles[t] {
                out.push(' ');
                push_int(&mut out, v as u64 + 1);
            }
            out.push('\n');
        }
    }
    Ok(out)
}

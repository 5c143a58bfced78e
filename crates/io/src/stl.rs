//! STL, binary and ASCII.
//!
//! STL has no vertex sharing and no attributes, so face tags survive only as separate solids
//! (ASCII, `per_face_solids`), which is how snappyHexMesh and most CAD importers read patches.

use crate::num::push_f64;
use crate::{triangles_by_face, Surface, SurfaceError};
use aneumesh_core::DVec3;

/// The unit outward normal of triangle `t`, computed in f64 from the exact geometry; zero for
/// a degenerate triangle, which STL readers accept as "compute it yourself".
fn normal(s: &Surface, t: usize) -> DVec3 {
    let [a, b, c] = s.mesh.triangles[t].map(|v| s.mesh.positions[v as usize]);
    (b - a).cross(c - a).normalize_or_zero()
}

/// Binary STL: an 80-byte header, a little-endian `u32` triangle count, then per triangle the
/// normal and three vertices as `f32` and a zero attribute word (50 bytes).
///
/// The header holds `aneumesh <name> mm` padded with zero bytes, so that it carries the units
/// and is identical on every run (no date). It does not start with `solid`, which some readers
/// take as a sign of an ASCII file. Coordinates are rounded to the nearest `f32` here and only
/// here; normals are computed from the `f64` geometry before rounding, so they stay unit and
/// outward even for slivers whose rounded vertices would give a poor normal.
///
/// # Errors
///
/// What [`Surface::validate`] finds.
pub fn stl_binary(s: &Surface) -> Result<Vec<u8>, SurfaceError> {
    s.validate()?;
    let n = s.mesh.triangles.len();
    let mut out = Vec::with_capacity(84 + 50 * n);

    let mut header = [0u8; 80];
    let text = format!("aneumesh {} mm", s.name);
    // Cut an over-long name at a character boundary so the header stays valid UTF-8.
    let mut len = text.len().min(80);
    while !text.is_char_boundary(len) {
        len -= 1;
    }
    header[..len].copy_from_slice(&text.as_bytes()[..len]);
    out.extend_from_slice(&header);

    let count = u32::try_from(n).expect("validate() bounds the triangle count");
    out.extend_from_slice(&count.to_le_bytes());

    let push_vec = |out: &mut Vec<u8>, v: DVec3| {
        for x in v.to_array() {
            out.extend_from_slice(&(x as f32).to_le_bytes());
        }
    };
    for (t, tri) in s.mesh.triangles.iter().enumerate() {
        push_vec(&mut out, normal(s, t));
        for &v in tri {
            push_vec(&mut out, s.mesh.positions[v as usize]);
        }
        out.extend_from_slice(&0u16.to_le_bytes());
    }
    Ok(out)
}

/// ASCII STL with full `f64` precision.
///
/// With `per_face_solids == false` the file is one `solid <name>` holding every triangle in mesh
/// order. With `per_face_solids == true` it is one `solid <face name>` ... `endsolid <face name>`
/// block per face tag, tags in ascending id order and triangles in mesh order within a tag:
/// the multi-solid layout that snappyHexMesh turns into one patch per solid.
///
/// # Errors
///
/// What [`Surface::validate`] finds.
pub fn stl_ascii(s: &Surface, per_face_solids: bool) -> Result<String, SurfaceError> {
    s.validate()?;
    // About 285 bytes per facet with millimetre coordinates of full precision; a guess only,
    // on the high side so that the text is not copied to a larger buffer half-way.
    let mut out = String::with_capacity(64 + 300 * s.mesh.triangles.len());
    if per_face_solids {
        for (_, face, tris) in triangles_by_face(s) {
            push_solid(&mut out, s, &face, tris.into_iter());
        }
    } else {
        push_solid(&mut out, s, s.name, 0..s.mesh.triangles.len());
    }
    Ok(out)
}

fn push_solid(out: &mut String, s: &Surface, name: &str, tris: impl Iterator<Item = usize>) {
    out.push_str("solid ");
    out.push_str(name);
    out.push('\n');
    let push_vec = |out: &mut String, v: DVec3| {
        for (i, x) in v.to_array().into_iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            push_f64(out, x);
        }
        out.push('\n');
    };
    for t in tris {
        out.push_str("  facet normal ");
        push_vec(out, normal(s, t));
        out.push_str("    outer loop\n");
        for v in s.mesh.triangles[t] {
            out.push_str("      vertex ");
            push_vec(out, s.mesh.positions[v as usize]);
        }
        out.push_str("    endloop\n  endfacet\n");
    }
    out.push_str("endsolid ");
    out.push_str(name);
    out.push('\n');
}

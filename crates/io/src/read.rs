//! Reading back our own surface files, for `aneumesh preview CASE_DIR` (which renders a case
//! folder without rerunning it). Binary and ASCII STL are supported; vertices are merged by
//! exact position, which restores the shared vertices STL cannot store.

use aneumesh_core::TriMesh;
use glam::DVec3;
use std::collections::HashMap;

/// Parses a binary or ASCII STL. Errors say what is wrong and where.
pub fn read_stl(bytes: &[u8]) -> Result<TriMesh, String> {
    let ascii = bytes.starts_with(b"solid") && std::str::from_utf8(bytes).is_ok_and(|t| t.contains("facet"));
    let mut tris: Vec<[DVec3; 3]> = Vec::new();
    if ascii {
        let text = std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))?;
        let mut corner = Vec::with_capacity(3);
        for (n, line) in text.lines().enumerate() {
            let mut it = line.split_whitespace();
            if it.next() != Some("vertex") {
                continue;
            }
            let v: Vec<f64> =
                it.map(|x| x.parse::<f64>()).collect::<Result<_, _>>().map_err(|e| format!("line {}: {e}", n + 1))?;
            if v.len() != 3 {
                return Err(format!("line {}: a vertex needs 3 coordinates", n + 1));
            }
            corner.push(DVec3::new(v[0], v[1], v[2]));
            if corner.len() == 3 {
                tris.push([corner[0], corner[1], corner[2]]);
                corner.clear();
            }
        }
    } else {
        if bytes.len() < 84 {
            return Err(format!("{} bytes is too short for a binary STL (84-byte header)", bytes.len()));
        }
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        // In u64, so that a huge declared count cannot overflow on a 32-bit target.
        let expected = 84 + 50 * n as u64;
        if bytes.len() as u64 != expected {
            return Err(format!(
                "binary STL declares {n} triangles but has {} bytes (expected {expected})",
                bytes.len()
            ));
        }
        for i in 0..n {
            let rec = &bytes[84 + 50 * i..84 + 50 * (i + 1)];
            let f = |k: usize| {
                let b = &rec[12 + 4 * k..16 + 4 * k];
                f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
            };
            tris.push([DVec3::new(f(0), f(1), f(2)), DVec3::new(f(3), f(4), f(5)), DVec3::new(f(6), f(7), f(8))]);
        }
    }
    let mut mesh = TriMesh::new();
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    for t in tris {
        let ids = t.map(|p| {
            *index.entry(p.to_array().map(f64::to_bits)).or_insert_with(|| {
                mesh.positions.push(p);
                (mesh.positions.len() - 1) as u32
            })
        });
        mesh.push_triangle(ids, 0);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{stl_ascii, stl_binary, Surface};

    fn tetra() -> TriMesh {
        TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.25, 0.5, 1.5)],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            face_ids: vec![1; 4],
        }
    }

    #[test]
    fn binary_and_ascii_round_trip_with_shared_vertices() {
        let m = tetra();
        let ids = [1, 2, 3, 4];
        let name = |_: u32| "f".to_string();
        let s = Surface { name: "t", mesh: &m, global_node_ids: &ids, face_name: &name };
        for bytes in [stl_binary(&s).unwrap(), stl_ascii(&s, false).unwrap().into_bytes()] {
            let r = read_stl(&bytes).unwrap();
            assert_eq!(r.positions.len(), 4);
            assert_eq!(r.triangles.len(), 4);
            assert!((r.signed_volume() - m.signed_volume()).abs() < 1e-6);
        }
        assert!(read_stl(&stl_binary(&s).unwrap()[..100]).is_err());
    }
}

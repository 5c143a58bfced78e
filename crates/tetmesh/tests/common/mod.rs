//! Checks shared by the volume-mesh tests: one helper per property, so every test states
//! conformity, volumes and tags the same way.
#![allow(dead_code)]

use aneumesh_core::volume::tet_volume;
use aneumesh_core::{CellKind, FaceTag, VolumeMesh};
use glam::DVec3;
use std::collections::HashMap;
use std::f64::consts::PI;
use sweep::Model;
use tetmesh::quality::{quality, Thresholds};

pub fn tets(m: &VolumeMesh) -> Vec<([u32; 4], u32)> {
    m.cells
        .iter()
        .filter(|b| matches!(b.kind, CellKind::Tet4 | CellKind::Tet10))
        .flat_map(|b| {
            let k = b.kind.nodes();
            b.conn.chunks_exact(k).zip(&b.region).map(|(c, &r)| ([c[0], c[1], c[2], c[3]], r)).collect::<Vec<_>>()
        })
        .collect()
}

const INTERFACES: [FaceTag; 5] =
    [FaceTag::LumenWall, FaceTag::IltIntima, FaceTag::IntimaMedia, FaceTag::MediaAdventitia, FaceTag::IltWall];

/// Whether a face tag is an interior interface, on the vessel or on a flow extension.
pub fn is_interface(id: u32) -> bool {
    let base = match FaceTag::from_id(id) {
        Some(FaceTag::InletExtension(b)) | Some(FaceTag::OutletExtension(b)) => b as u32,
        _ => id,
    };
    INTERFACES.iter().any(|t| t.id() == base)
}

/// A tet mesh: every tet positive, each region's tets fill exactly its closed surface's volume,
/// every face in at most two tets, a face in one tet is a tagged boundary face (outer wall or a
/// cap), an interface face separates two regions, an untagged face lies inside one region.
pub fn check_tets(model: &Model, m: &VolumeMesh) {
    let all = tets(m);
    assert!(!all.is_empty());
    let mut vol: HashMap<u32, f64> = HashMap::new();
    for (t, r) in &all {
        let v = tet_volume(t.map(|i| m.nodes[i as usize]));
        assert!(v > 0.0, "non-positive tet {t:?} in region {r}: {v}");
        *vol.entry(*r).or_default() += v;
    }
    assert_eq!(vol.len(), model.regions.len());
    for (i, reg) in model.regions.iter().enumerate() {
        let want = model.region_mesh(i).0.signed_volume();
        let got = vol[&reg.region.id()];
        assert!((got - want).abs() <= 1e-9 * want, "{:?}: tets {got} vs surface {want}", reg.region);
    }
    let mut faces: HashMap<[u32; 3], Vec<u32>> = HashMap::new();
    for (t, r) in &all {
        for mut f in [[t[0], t[1], t[2]], [t[0], t[1], t[3]], [t[0], t[2], t[3]], [t[1], t[2], t[3]]] {
            f.sort_unstable();
            faces.entry(f).or_default().push(*r);
        }
    }
    let mut tagged: HashMap<[u32; 3], u32> = HashMap::new();
    for b in &m.faces {
        for (c, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            let mut f = [c[0], c[1], c[2]];
            f.sort_unstable();
            assert!(tagged.insert(f, id).is_none(), "face {f:?} tagged twice");
        }
    }
    for (f, owners) in &faces {
        assert!(owners.len() <= 2, "face {f:?} in {} tets", owners.len());
        match tagged.get(f) {
            Some(id) if is_interface(*id) => {
                assert_eq!(owners.len(), 2, "interface face {f:?} ({id}) must separate two tets");
                assert_ne!(owners[0], owners[1], "interface face {f:?} ({id}) inside one region");
            }
            Some(id) => {
                assert_eq!(owners.len(), 1, "boundary face {f:?} ({id}) is interior");
                assert!(*id == FaceTag::OuterWall.id() || *id > 10, "boundary face {f:?} tagged {id}");
                assert!(!is_interface(*id));
            }
            None => {
                assert_eq!(owners.len(), 2, "untagged boundary face {f:?}");
                assert_eq!(owners[0], owners[1], "untagged face {f:?} between regions {owners:?}");
            }
        }
    }
    for f in tagged.keys() {
        assert!(faces.contains_key(f), "tagged face {f:?} belongs to no tet");
    }
}

/// A hex8 mesh (hexahedra and wedges): every cell face (as a node set) in at most two cells,
/// the faces seen once exactly the tagged boundary faces, no inverted cell, and region volumes
/// close to the surfaces' (bilinear quads are not the surface triangles, so not to round-off).
pub fn check_hexes(model: &Model, m: &VolumeMesh) {
    let mut faces: HashMap<Vec<u32>, usize> = HashMap::new();
    for b in &m.cells {
        let local: &[&[usize]] = match b.kind {
            CellKind::Hex8 => {
                &[&[0, 1, 2, 3], &[4, 5, 6, 7], &[0, 1, 5, 4], &[1, 2, 6, 5], &[2, 3, 7, 6], &[3, 0, 4, 7]]
            }
            CellKind::Wedge6 => &[&[0, 1, 2], &[3, 4, 5], &[0, 1, 4, 3], &[1, 2, 5, 4], &[2, 0, 3, 5]],
            k => panic!("unexpected {k:?} in a hex8 mesh"),
        };
        for c in b.conn.chunks_exact(b.kind.nodes()) {
            for f in local {
                let mut v: Vec<u32> = f.iter().map(|&i| c[i]).collect();
                v.sort_unstable();
                v.dedup();
                *faces.entry(v).or_default() += 1;
            }
        }
    }
    let mut tagged: HashMap<Vec<u32>, u32> = HashMap::new();
    for b in &m.faces {
        for (c, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            let mut v = c.to_vec();
            v.sort_unstable();
            v.dedup();
            tagged.insert(v, id);
        }
    }
    for (f, &count) in &faces {
        assert!(count <= 2, "face {f:?} in {count} cells");
        if count == 1 {
            let id = tagged.get(f).unwrap_or_else(|| panic!("untagged boundary face {f:?}"));
            assert!(!is_interface(*id), "interface tag {id} on a boundary face");
        }
    }
    for (f, id) in &tagged {
        let count = faces.get(f).copied().unwrap_or(0);
        let want = if is_interface(*id) { 2 } else { 1 };
        assert_eq!(count, want, "face {f:?} tagged {id} is in {count} cells");
    }
    let q = quality(m, &Thresholds::default()).unwrap();
    assert_eq!(q.len(), model.regions.len());
    for r in &q {
        assert!(r.min_scaled_jacobian > 0.0 && r.min_volume > 0.0, "region {}: {r:?}", r.region);
        let i = model.regions.iter().position(|x| x.region.id() == r.region).unwrap();
        let surf = model.region_mesh(i).0.signed_volume();
        assert!((r.volume - surf).abs() < 1e-3 * surf, "region {}: cells {} vs surface {surf}", r.region, r.volume);
    }
}

/// Centerline points of the arch: 25 on a half circle of radius 30 in the xz plane, from the
/// origin (tangent +z) over to (60, 0, 0) (tangent -z), with `legs` extra points 5 mm apart on
/// straight legs before and after it.
pub fn arch_points(legs: usize) -> Vec<DVec3> {
    let mut pts: Vec<DVec3> = (1..=legs).rev().map(|i| DVec3::new(0.0, 0.0, -5.0 * i as f64)).collect();
    pts.extend((0..=24).map(|i| {
        let a = PI * i as f64 / 24.0;
        DVec3::new(30.0 * (1.0 - a.cos()), 0.0, 30.0 * a.sin())
    }));
    pts.extend((1..=legs).map(|i| DVec3::new(60.0, 0.0, -5.0 * i as f64)));
    pts
}

//! `volume_regions`: which regions of the volume mesh are written (`fluid`, `solid`, or a
//! comma list of region names), and the written part of the mesh.

use crate::{Error, Result};
use aneumesh_core::{Region, VolumeMesh};
use sweep::cases::{region_name, RegionSet};

/// The region ids `spec` selects among those `vm` has, ascending: `fluid` is the lumen,
/// `solid` every other region, a comma list names regions by their tag name (`lumen`, `ilt`,
/// `wall`, ...) or their file name under the case's naming (`aneurysm_fluid`, ...).
pub(crate) fn select(spec: &str, vm: &VolumeMesh, names: RegionSet) -> Result<Vec<u32>> {
    let present = vm.region_ids();
    let listed = || present.iter().map(|&id| region_name(names, id)).collect::<Vec<_>>().join(", ");
    let lumen = Region::Lumen.id();
    let keep: Vec<u32> = match spec.trim() {
        "fluid" => present.iter().copied().filter(|&id| id == lumen).collect(),
        "solid" => present.iter().copied().filter(|&id| id != lumen).collect(),
        list => {
            let mut keep = Vec::new();
            for name in list.split(',').map(str::trim) {
                let id = present.iter().copied().find(|&id| {
                    region_name(names, id) == name || Region::from_id(id).is_some_and(|r| r.name() == name)
                });
                match id {
                    Some(id) if !keep.contains(&id) => keep.push(id),
                    Some(_) => {}
                    None => {
                        return Err(Error::Input(format!(
                            "volume_regions = {spec}: {name:?} is not a region of this model; give fluid, solid or names among: {}",
                            listed()
                        )))
                    }
                }
            }
            keep.sort_unstable();
            keep
        }
    };
    if keep.is_empty() {
        return Err(Error::Input(format!(
            "volume_regions = {spec}: selects no region of this model (its regions: {}); give fluid, solid or region names",
            listed()
        )));
    }
    Ok(keep)
}

/// The part of `vm` that the volume formats write: all of it without `volume_regions`, else
/// the selected regions (`VolumeMesh::restrict`) and their ids.
pub(crate) fn written(spec: Option<&str>, vm: &VolumeMesh, names: RegionSet) -> Result<Option<(VolumeMesh, Vec<u32>)>> {
    let Some(spec) = spec else { return Ok(None) };
    let keep = select(spec, vm, names)?;
    Ok(Some((vm.restrict(&keep).0, keep)))
}

/// The mesh-complete folders' files of the written mesh `vm`, by path: the fluid domain (the
/// lumen) and the solid one (every other region), each only if `vm` has it. A domain of
/// several cell kinds is bad input: the message names the domain and the kinds.
pub(crate) fn mesh_complete(vm: &VolumeMesh, binary: bool) -> Result<crate::encode::Files> {
    use aneumesh_io::volume::mesh_complete::{domain_files, MeshCompleteError};
    let lumen = Region::Lumen.id();
    let ids = vm.region_ids();
    let fluid: Vec<u32> = ids.iter().copied().filter(|&id| id == lumen).collect();
    let solid: Vec<u32> = ids.iter().copied().filter(|&id| id != lumen).collect();
    let mut files = Vec::new();
    for (domain, regions) in [("fluid", fluid), ("solid", solid)] {
        let written = domain_files(vm, domain, &regions, &crate::pipeline::face_name, binary).map_err(|e| match e {
            MeshCompleteError::Volume(_) => Error::Geometry(format!("writing mesh/{domain}: {e}")),
            _ => Error::Input(format!("formats = mesh-complete: {e}")),
        })?;
        files.extend(written);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use aneumesh_core::{CellBlock, CellKind, DVec3};

    fn mesh(regions: Vec<u32>) -> VolumeMesh {
        let n = regions.len();
        VolumeMesh {
            nodes: vec![DVec3::ZERO; 4],
            cells: vec![CellBlock { kind: CellKind::Tet4, conn: [0, 1, 2, 3].repeat(n), region: regions }],
            faces: vec![],
        }
    }

    #[test]
    fn fluid_solid_and_names() {
        let m = mesh(vec![1, 2, 6]);
        assert_eq!(select("fluid", &m, RegionSet::Layered).unwrap(), vec![1]);
        assert_eq!(select("solid", &m, RegionSet::Layered).unwrap(), vec![2, 6]);
        assert_eq!(select("wall, lumen,wall", &m, RegionSet::Layered).unwrap(), vec![1, 6]);
        assert_eq!(select("aneurysm_solid,ILT", &m, RegionSet::Aneupy).unwrap(), vec![2, 6]);
        let e = select("lumen,media", &m, RegionSet::Layered).unwrap_err().to_string();
        assert!(
            e.contains("volume_regions = lumen,media") && e.contains("\"media\"") && e.contains("lumen, ilt, wall"),
            "{e}"
        );
        let e = select("solid", &mesh(vec![1]), RegionSet::Layered).unwrap_err().to_string();
        assert!(e.contains("selects no region") && e.contains("its regions: lumen"), "{e}");
        assert!(select("", &m, RegionSet::Layered).is_err());
    }
}

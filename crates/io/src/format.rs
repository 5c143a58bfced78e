//! The output formats a run can be asked for, by name.

use aneumesh_core::Named;
use std::fmt;

/// An output format: surfaces (stl, obj, vtk, vtp) and, with a volume mesh, the volume formats
/// (msh, msh22, vtu, inp, foam, mesh-complete; vtk is then the legacy volume mesh); CAD solids
/// of a loft (step, iges).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Format {
    Stl,
    Obj,
    Vtk,
    Vtp,
    Msh,
    Msh22,
    Vtu,
    Inp,
    /// OpenFOAM's `constant/polyMesh` and a minimal `system` (checkMesh runs on it).
    Foam,
    /// SimVascular's mesh-complete folders, one per domain (`volume::mesh_complete`).
    MeshComplete,
    /// STEP AP214 B-rep solids of a lofted model (`aneumesh-cad`).
    Step,
    /// IGES 5.3 B-rep solids of a lofted model.
    Iges,
}

impl Named for Format {
    const FIELD: &'static str = "formats";
    const NAMES: &'static [(&'static str, Self)] = &[
        ("stl", Format::Stl),
        ("obj", Format::Obj),
        ("vtk", Format::Vtk),
        ("vtp", Format::Vtp),
        ("msh", Format::Msh),
        ("msh22", Format::Msh22),
        ("vtu", Format::Vtu),
        ("inp", Format::Inp),
        ("foam", Format::Foam),
        ("mesh-complete", Format::MeshComplete),
        ("step", Format::Step),
        ("iges", Format::Iges),
    ];
}

impl Format {
    /// Whether only a volume mesh can be written in this format.
    pub fn is_volume_only(self) -> bool {
        matches!(self, Format::Msh | Format::Msh22 | Format::Vtu | Format::Inp | Format::Foam | Format::MeshComplete)
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

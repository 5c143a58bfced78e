//! Errors of the volume mesher. As in the sweep, two kinds: bad options (the user asked for
//! something impossible: exit 2, [`MeshError::is_input`]) and a model that cannot be meshed
//! (exit 1). A failure of a stage below (the sweep, the centerline) is kept as the cause.

use centerline::CenterlineError;
use std::fmt;
use sweep::caps::CapError;
use sweep::SweepError;

#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// A volume option is invalid, or cannot be used with this model. `field` names it as
    /// the user wrote it, `value` is what was given, `reason` says what the limit is and how to
    /// fix it.
    Input { field: String, value: String, reason: String },
    /// This many elements would have zero or negative volume.
    ///
    /// How to fix: the sweep bends too sharply for its ring spacing; use a smaller edge length.
    Inverted { count: usize },
    /// The model's own data was refused by the sweep (its layer stack, say).
    Sweep(SweepError),
    /// The centerline could not give the frames half-way between rings that curved quadratic
    /// nodes are placed with.
    ///
    /// How to fix: mesh the model with the loft it was built from.
    Frames(CenterlineError),
    /// The lumen's core disk could not be triangulated (the cause says why).
    ///
    /// How to fix: a model with fewer segments.
    Core(CapError),
    /// A volume mesh handed to the quality measures is not consistent (`reason` says where).
    ///
    /// How to fix: measure meshes made by `mesh_volume`, or keep every block's connectivity one
    /// entry per node of its cells, with node ids in range.
    InvalidMesh { reason: String },
}

impl MeshError {
    pub fn input(field: impl Into<String>, value: impl fmt::Display, reason: impl Into<String>) -> Self {
        MeshError::Input { field: field.into(), value: value.to_string(), reason: reason.into() }
    }

    /// Whether the error is bad input (exit code 2) rather than a model that cannot be meshed
    /// (exit code 1). A refusal by the sweep is classified as the sweep classifies it.
    pub fn is_input(&self) -> bool {
        match self {
            MeshError::Input { .. } | MeshError::InvalidMesh { .. } => true,
            MeshError::Sweep(e) => e.is_input(),
            MeshError::Inverted { .. } | MeshError::Frames(_) | MeshError::Core(_) => false,
        }
    }
}

impl From<SweepError> for MeshError {
    fn from(e: SweepError) -> Self {
        MeshError::Sweep(e)
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Input { field, value, reason } if value.is_empty() => write!(f, "{field}: {reason}"),
            MeshError::Input { field, value, reason } => write!(f, "{field} = {value}: {reason}"),
            MeshError::Inverted { count } => write!(
                f,
                "{count} elements would have zero or negative volume; the sweep bends too sharply for its ring spacing. Use a smaller --edge-length"
            ),
            MeshError::Sweep(e) => write!(f, "{e}"),
            MeshError::Frames(e) => write!(f, "centerline frames between rings: {e}"),
            MeshError::Core(e) => write!(f, "the lumen's core disk cannot be triangulated: {e}"),
            MeshError::InvalidMesh { reason } => write!(f, "invalid volume mesh: {reason}"),
        }
    }
}

impl std::error::Error for MeshError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            MeshError::Sweep(e) => Some(e),
            MeshError::Frames(e) => Some(e),
            MeshError::Core(e) => Some(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;

    #[test]
    fn kinds_and_causes() {
        let e = MeshError::input("wall_layers", 0, "give at least 1 element through each wall layer");
        assert!(e.is_input());
        assert_eq!(e.to_string(), "wall_layers = 0: give at least 1 element through each wall layer");
        assert!(!MeshError::Inverted { count: 3 }.is_input());
        let s = MeshError::from(SweepError::input("layers", "", "bad"));
        assert!(s.is_input());
        assert_eq!(s.to_string(), "layers: bad");
        assert!(s.source().is_some());
        let f = MeshError::Frames(CenterlineError::OutOfRange { s: 2.0, length: 1.0 });
        assert!(!f.is_input() && f.source().is_some());
    }
}

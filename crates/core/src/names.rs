//! The names by which users choose among the workspace's enums (`--volume tet4`,
//! `"frame": "z"`, `regions="wall"`). Each concept has one enum, owned by the crate that acts on
//! it (`tetmesh::Element`, `sweep::cases::RegionSet`, `centerline::FrameMode`, `sweep::Interp`,
//! `aneumesh_io::Format`), which implements [`Named`]; every reader of a name (the CLI's
//! arguments, the cohort spec, the library's JSON requests) takes the spellings from there.

/// An enum chosen by name.
pub trait Named: Copy + PartialEq + Send + Sync + 'static {
    /// What the choice is, as a field name in messages (`volume`, `regions`).
    const FIELD: &'static str;
    /// Every choice with its name, in the order help texts list them.
    const NAMES: &'static [(&'static str, Self)];

    /// The name of this choice.
    fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, v)| *v == self).map_or("?", |(n, _)| *n)
    }

    /// The choice of a name, if it is one.
    fn from_name(s: &str) -> Option<Self> {
        Self::NAMES.iter().find(|(n, _)| *n == s).map(|(_, v)| *v)
    }

    /// Every name, in order (for messages: "use one of ...").
    fn names() -> Vec<&'static str> {
        Self::NAMES.iter().map(|(n, _)| *n).collect()
    }
}

//! The names by which users choose among the workspace's enums (`--volume tet4`,
//! `"frame": "z"`, `regions="wall"`). Each concept has one enum, owned by the crate that acts on
//! it (`tetmesh::Element`, `sweep::RegionSet`, `centerline::FrameMode`, `sweep::Interp`, the
//! library's [`Format`](crate::Format)); this table gives every front end the same spellings,
//! and serde the same JSON form.

use centerline::FrameMode;
use sweep::cases::RegionSet;
use sweep::Interp;
use tetmesh::Element;

/// An enum chosen by name.
pub trait Named: Copy + PartialEq + 'static {
    /// What the choice is, as a field name in messages.
    const FIELD: &'static str;
    /// Every choice with its name, in the order help texts list them.
    const NAMES: &'static [(&'static str, Self)];

    /// The name of this choice.
    fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, v)| *v == self).map(|(n, _)| *n).unwrap_or("?")
    }

    /// The choice of a name, or an error naming the field, the value and the choices.
    fn from_name(s: &str) -> crate::Result<Self> {
        Self::NAMES.iter().find(|(n, _)| *n == s).map(|(_, v)| *v).ok_or_else(|| {
            let all: Vec<&str> = Self::NAMES.iter().map(|(n, _)| *n).collect();
            crate::Error::Input(format!("{} = {s:?}: use one of {}", Self::FIELD, all.join(", ")))
        })
    }
}

impl Named for Element {
    const FIELD: &'static str = "volume";
    const NAMES: &'static [(&'static str, Self)] =
        &[("tet4", Element::Tet4), ("tet10", Element::Tet10), ("hex8", Element::Hex8)];
}

impl Named for RegionSet {
    const FIELD: &'static str = "regions";
    const NAMES: &'static [(&'static str, Self)] =
        &[("layered", RegionSet::Layered), ("wall", RegionSet::Wall), ("aneupy", RegionSet::Aneupy)];
}

impl Named for FrameMode {
    const FIELD: &'static str = "normal";
    const NAMES: &'static [(&'static str, Self)] =
        &[("tangent", FrameMode::RotationMinimising), ("z", FrameMode::FixedZ)];
}

impl Named for Interp {
    const FIELD: &'static str = "interp";
    const NAMES: &'static [(&'static str, Self)] = &[("pchip", Interp::Pchip), ("c2", Interp::C2)];
}

/// serde's form of a [`Named`] field: its name.
pub(crate) mod serde_named {
    use super::Named;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<T: Named, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(v.name())
    }

    pub fn deserialize<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        let s = String::deserialize(d)?;
        T::from_name(&s).map_err(serde::de::Error::custom)
    }
}

/// serde's form of an optional [`Named`] field: its name or null.
pub(crate) mod serde_named_opt {
    use super::Named;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<T: Named, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => s.serialize_str(v.name()),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<Option<T>, D::Error> {
        Option::<String>::deserialize(d)?.map(|s| T::from_name(&s).map_err(serde::de::Error::custom)).transpose()
    }
}

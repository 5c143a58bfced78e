//! The library's side of [`Named`]: errors for names that are none of the choices, and the serde
//! form of named fields. The spellings themselves live with each enum's owner (see
//! `aneumesh_core::names`).

pub use aneumesh_core::Named;

/// The choice of a name, or an input error naming the field, the value and the choices.
pub fn parse_name<T: Named>(s: &str) -> crate::Result<T> {
    T::from_name(s)
        .ok_or_else(|| crate::Error::Input(format!("{} = {s:?}: use one of {}", T::FIELD, T::names().join(", "))))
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
        super::parse_name(&s).map_err(serde::de::Error::custom)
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
        Option::<String>::deserialize(d)?.map(|s| super::parse_name(&s).map_err(serde::de::Error::custom)).transpose()
    }
}

/// serde's form of an optional list of formats: their names, or null.
pub(crate) mod serde_formats {
    use super::Named;
    use aneumesh_io::Format;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &Option<Vec<Format>>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(list) => s.collect_seq(list.iter().map(|f| f.name())),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Format>>, D::Error> {
        let names = Option::<Vec<String>>::deserialize(d)?;
        names.map(|l| l.iter().map(|s| super::parse_name(s).map_err(serde::de::Error::custom)).collect()).transpose()
    }
}

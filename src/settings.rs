//! Reading and checking settings files, for every module that owns a settings type: TOML
//! into a type with the file and line of what is wrong, and range checks that name the key.

use crate::error::Error;

/// TOML text of `file` deserialised, or one line naming the file, the line and what is
/// wrong (an unknown key, a wrong type, bad syntax).
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> Result<T, Error> {
    toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| format!(" (line {})", text[..s.start].matches('\n').count() + 1))
            .unwrap_or_default();
        Error::Config {
            file: file.into(),
            msg: format!("{}{at}", e.message().trim()),
        }
    })
}

/// Checks `lo <= v <= hi` (and finiteness) for key `key` of `file`.
pub fn check_range(file: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), Error> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::Config {
            file: file.into(),
            msg: format!("{key} = {v} is out of range; allowed {lo} ..= {hi}"),
        })
    }
}

/// The variant of the serde enum `T` spelled `name` as on disk (`"flat"`, `"trot"`), for a
/// `FromStr`: one spelling, the serde one, and an error that lists the others.
pub fn from_name<T: serde::de::DeserializeOwned>(what: &str, name: &str) -> Result<T, String> {
    use serde::de::IntoDeserializer;
    T::deserialize(name.into_deserializer())
        .map_err(|e: serde::de::value::Error| format!("{what}: {e}"))
}

//! Node parameters that are a library's parameter struct plus a few node-only fields.
//!
//! serde's `flatten` silently accepts misspelt names, so the node-only fields are taken out
//! of the mapping by hand and the rest goes to the library struct, whose
//! `deny_unknown_fields` then names any unknown parameter.

use std::path::PathBuf;

use serde::de::DeserializeOwned;
use serde_yaml::{Mapping, Value};

/// Removes the path parameter `key` from `map` (empty when absent).
pub fn take_path(map: &mut Mapping, key: &str) -> Result<PathBuf, String> {
    match map.remove(key) {
        None | Some(Value::Null) => Ok(PathBuf::new()),
        Some(Value::String(s)) => Ok(PathBuf::from(s)),
        Some(other) => Err(format!(
            "parameter {key}: expected a path string, got {other:?}"
        )),
    }
}

/// Reads what is left of `map` into the library's parameter struct.
pub fn rest<T: DeserializeOwned>(map: Mapping) -> Result<T, String> {
    serde_yaml::from_value(Value::Mapping(map)).map_err(|e| e.to_string())
}

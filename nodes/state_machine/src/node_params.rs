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

/// Reads what is left of `map` into the library's parameter struct (whose fields all have
/// defaults); an error names the parameter.
pub fn rest<T: DeserializeOwned>(map: Mapping) -> Result<T, String> {
    serde_yaml::from_value(Value::Mapping(map.clone())).map_err(|e| {
        // A value's type error says only "invalid type": find the parameter that fails alone.
        let alone = |(k, v): &(&Value, &Value)| {
            let one = Mapping::from_iter([((*k).clone(), (*v).clone())]);
            serde_yaml::from_value::<T>(Value::Mapping(one)).is_err()
        };
        match map.iter().find(alone).and_then(|(k, _)| k.as_str()) {
            Some(key) => format!("parameter {key}: {e}"),
            None => e.to_string(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Limits {
        rounds: u32,
        labels: bool,
    }

    impl Default for Limits {
        fn default() -> Self {
            Limits {
                rounds: 3,
                labels: true,
            }
        }
    }

    fn read(yaml: &str) -> Result<Limits, String> {
        rest(serde_yaml::from_str(yaml).unwrap())
    }

    #[test]
    fn a_bad_value_names_its_parameter() {
        let l = read("rounds: 4\nlabels: false\n").unwrap();
        assert_eq!((l.rounds, l.labels), (4, false));
        let e = read("rounds: 4\nlabels: maybe\n").unwrap_err();
        assert!(e.starts_with("parameter labels: invalid type"), "{e}");
        let e = read("rounds: 4\nround: 5\n").unwrap_err();
        assert!(e.contains("round") && e.contains("unknown field"), "{e}");
    }
}

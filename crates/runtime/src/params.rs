//! Node parameters from ROS 2 params files (`<node>: ros__parameters: {...}`, with `/**`
//! matching every node) and `-p` overrides, read into a typed struct with serde.

use crate::args::NodeArgs;
use serde::de::DeserializeOwned;
use serde_yaml::{Mapping, Value};
use std::path::{Path, PathBuf};

/// A params file or value that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// The file could not be read.
    #[error("cannot read params file {path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// The file is not YAML, or not in the params layout.
    #[error("params file {path}: {why}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// The merged parameters do not fit the node's parameter struct.
    #[error("parameters of node '{node}': {why}")]
    Invalid {
        /// The node.
        node: String,
        /// What serde said, naming the field.
        why: String,
    },
}

/// The merged parameters of one node.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params {
    node: String,
    values: Mapping,
}

impl Params {
    /// Merges, in order: `/**` then the node's own section of every params file, then `-p`
    /// overrides. `node` is the node's name, `fqn` its fully qualified name (`/ns/name`).
    pub fn load(node: &str, fqn: &str, args: &NodeArgs) -> Result<Params, ParamsError> {
        let mut values = Mapping::new();
        for path in &args.params_files {
            let text = std::fs::read_to_string(path).map_err(|error| ParamsError::Read {
                path: path.clone(),
                error,
            })?;
            for section in sections_for(path, &text, node, fqn)? {
                merge(&mut values, section);
            }
        }
        for (key, value) in &args.overrides {
            set_dotted(&mut values, key, value.clone());
        }
        Ok(Params {
            node: node.to_string(),
            values,
        })
    }

    /// Reads the parameters into the node's parameter struct (use `#[serde(default)]` for
    /// optional fields and `deny_unknown_fields` to catch misspelt names).
    pub fn get<T: DeserializeOwned>(&self) -> Result<T, ParamsError> {
        let mut values = self.values.clone();
        // Every node accepts use_sim_time; the node struct need not declare it.
        values.remove("use_sim_time");
        serde_yaml::from_value(Value::Mapping(values)).map_err(|e| ParamsError::Invalid {
            node: self.node.clone(),
            why: e.to_string(),
        })
    }

    /// `use_sim_time`: whether the node's clock follows `/clock`.
    pub fn use_sim_time(&self) -> bool {
        matches!(self.values.get("use_sim_time"), Some(Value::Bool(true)))
    }

    /// The raw merged values.
    pub fn values(&self) -> &Mapping {
        &self.values
    }
}

/// The `ros__parameters` sections of a params file that apply to the node, in file order.
fn sections_for(
    path: &Path,
    text: &str,
    node: &str,
    fqn: &str,
) -> Result<Vec<Mapping>, ParamsError> {
    let format = |why: String| ParamsError::Format {
        path: path.to_path_buf(),
        why,
    };
    check_nesting(text).map_err(format)?;
    let doc: Value = serde_yaml::from_str(text).map_err(|e| format(e.to_string()))?;
    let top = match doc {
        Value::Mapping(m) => m,
        Value::Null => return Ok(Vec::new()),
        _ => {
            return Err(format(
                "expected a mapping of node names to sections".into(),
            ))
        }
    };
    let mut out = Vec::new();
    for (key, section) in top {
        let key = key
            .as_str()
            .ok_or_else(|| format("node names must be strings".into()))?
            .to_string();
        let applies = key == "/**" || key == node || key == fqn || key == format!("/{node}");
        if !applies {
            continue;
        }
        let params = match &section {
            Value::Mapping(m) => m.get("ros__parameters"),
            _ => None,
        };
        match params {
            Some(Value::Mapping(m)) => out.push(m.clone()),
            Some(Value::Null) => {}
            _ => {
                return Err(format(format!(
                    "section '{key}' has no 'ros__parameters' mapping"
                )))
            }
        }
    }
    Ok(out)
}

/// Deepest `{...}` / `[...]` nesting a YAML text may have: serde_yaml refuses deeper
/// documents anyway (its recursion limit is 128), but only after the scanner, which takes
/// time quadratic in the depth of nested flow mappings (a 300 KB `{a: {a: ...` takes
/// seconds per read).
pub const MAX_YAML_NESTING: usize = 128;

/// Refuses YAML text whose flow collections (`{`, `[` outside quotes and comments) nest
/// deeper than [`MAX_YAML_NESTING`], naming the line, before it reaches the YAML parser.
pub fn check_nesting(text: &str) -> Result<(), String> {
    let (mut depth, mut line) = (0usize, 1usize);
    let mut quote: Option<char> = None;
    let (mut comment, mut escaped, mut prev) = (false, false, '\n');
    for c in text.chars() {
        if c == '\n' {
            line += 1;
            comment = false;
        } else if comment {
        } else if let Some(q) = quote {
            if escaped {
                escaped = false;
            } else if q == '"' && c == '\\' {
                escaped = true;
            } else if c == q {
                quote = None;
            }
        } else {
            match c {
                '#' if prev.is_whitespace() => comment = true,
                // A quote opens a scalar only where one may start (not `it's`).
                '"' | '\''
                    if prev.is_whitespace() || matches!(prev, ':' | '[' | '{' | ',' | '-') =>
                {
                    quote = Some(c)
                }
                '{' | '[' => {
                    depth += 1;
                    if depth > MAX_YAML_NESTING {
                        return Err(format!(
                            "line {line}: '{{'/'[' nested deeper than {MAX_YAML_NESTING} levels"
                        ));
                    }
                }
                '}' | ']' => depth = depth.saturating_sub(1),
                _ => {}
            }
        }
        prev = c;
    }
    Ok(())
}

/// Deep-merges `from` into `into`: nested mappings merge, everything else replaces.
fn merge(into: &mut Mapping, from: Mapping) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(Value::Mapping(a)), Value::Mapping(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Sets `a.b.c` as nested keys, as ROS 2 names nested parameters.
fn set_dotted(into: &mut Mapping, key: &str, value: Value) {
    match key.split_once('.') {
        None => {
            into.insert(Value::from(key), value);
        }
        Some((head, rest)) => {
            let entry = into
                .entry(Value::from(head))
                .or_insert_with(|| Value::Mapping(Mapping::new()));
            if !entry.is_mapping() {
                *entry = Value::Mapping(Mapping::new());
            }
            if let Value::Mapping(m) = entry {
                set_dotted(m, rest, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct P {
        speed: f64,
        nested: Nested,
        name: String,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Nested {
        a: i64,
        b: i64,
    }

    #[test]
    fn regression_deep_flow_nesting_is_refused_quickly() {
        // Found by the params_yaml fuzzer: 14,000 nested `{a: ` took 1 s per read (6.5 s
        // for a node's start), and the time grows with the square of the depth.
        let text = format!("n:\n  ros__parameters:\n    x: {}\n", "{a: ".repeat(14_000));
        let args = NodeArgs {
            params_files: vec![file(&text)],
            ..NodeArgs::default()
        };
        let started = std::time::Instant::now();
        let err = Params::load("n", "/n", &args).unwrap_err().to_string();
        assert!(started.elapsed().as_secs_f64() < 0.5);
        assert!(
            err.contains("line 3") && err.contains("nested deeper than 128"),
            "{err}"
        );
        // Brackets in quotes and comments do not count; ordinary nesting passes.
        let fine = format!(
            "n:\n  ros__parameters:\n    s: '{}'\n    t: \"[[\\\"\"  # {}\n    l: [[1, 2], {{a: [3]}}]\n",
            "{".repeat(300),
            "[".repeat(300)
        );
        assert!(check_nesting(&fine).is_ok());
        let args = NodeArgs {
            params_files: vec![file(&fine)],
            ..NodeArgs::default()
        };
        assert!(Params::load("n", "/n", &args).is_ok());
    }

    fn file(text: &str) -> PathBuf {
        let path = std::env::temp_dir().join(format!(
            "bibo-params-{}-{}.yaml",
            std::process::id(),
            text.len()
        ));
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn sections_merge_in_order_and_overrides_win() {
        let f = file(
            "/**:\n  ros__parameters:\n    use_sim_time: true\n    speed: 1.0\n    name: all\n\
             sm:\n  ros__parameters:\n    nested: {a: 1, b: 2}\n    speed: 2.0\n\
             other:\n  ros__parameters:\n    speed: 9.0\n",
        );
        let args = NodeArgs {
            params_files: vec![f],
            overrides: vec![("nested.b".into(), Value::from(5))],
            ..Default::default()
        };
        let params = Params::load("sm", "/sm", &args).unwrap();
        assert!(params.use_sim_time());
        let p: P = params.get().unwrap();
        assert_eq!(
            p,
            P {
                speed: 2.0,
                nested: Nested { a: 1, b: 5 },
                name: "all".into()
            }
        );
    }

    #[test]
    fn malformed_files_and_fields_are_named() {
        let bad = file("sm: [1, 2\n");
        let args = NodeArgs {
            params_files: vec![bad.clone()],
            ..Default::default()
        };
        let e = Params::load("sm", "/sm", &args).unwrap_err().to_string();
        assert!(e.contains(&bad.display().to_string()), "{e}");

        let nosec = file("sm:\n  speed: 1\n");
        let args = NodeArgs {
            params_files: vec![nosec],
            ..Default::default()
        };
        let e = Params::load("sm", "/sm", &args).unwrap_err().to_string();
        assert!(e.contains("ros__parameters"), "{e}");

        let typo = file("sm:\n  ros__parameters:\n    sped: 1.0\n");
        let args = NodeArgs {
            params_files: vec![typo],
            ..Default::default()
        };
        let e = Params::load("sm", "/sm", &args)
            .unwrap()
            .get::<P>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("sped") && e.contains("'sm'"), "{e}");

        let missing = NodeArgs {
            params_files: vec!["/nonexistent/x.yaml".into()],
            ..Default::default()
        };
        let e = Params::load("sm", "/sm", &missing).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/x.yaml"), "{e}");
    }
}

//! The ROS 2 YAML launch format:
//!
//! ```yaml
//! launch:
//! - arg: {name: rate, default: "1.0"}
//! - node:
//!     pkg: bibo
//!     exec: relay
//!     name: relay
//!     namespace: /
//!     respawn: "true"
//!     respawn_delay: "0.5"
//!     param:
//!     - {name: rate, value: "$(var rate)"}
//!     - {from: "$(dirname)/../config/demo.yaml"}
//!     remap:
//!     - {from: /instruction, to: /user/instruction}
//! ```
//!
//! Substitutions: `$(var NAME)`, `$(env NAME)`, `$(env NAME DEFAULT)`, `$(dirname)`.

use bibo_runtime::NodeArgs;
use serde_yaml::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A launch file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {why}")]
pub struct LaunchError {
    path: PathBuf,
    why: String,
}

/// One node to start.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeDecl {
    /// Package, informational (`bibo` for bibo's nodes).
    pub pkg: String,
    /// Executable: a bibo node (see `bibo node --list`) or a program on PATH.
    pub exec: String,
    /// The node's ROS arguments: name, namespace, remaps, parameters.
    pub args: NodeArgs,
    /// Restart the node when it exits.
    pub respawn: bool,
    /// Seconds to wait before a restart.
    pub respawn_delay: f64,
}

impl NodeDecl {
    /// The name shown in log prefixes.
    pub fn label(&self) -> String {
        self.args.name.clone().unwrap_or_else(|| self.exec.clone())
    }
}

/// A parsed launch file with its substitutions resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct LaunchFile {
    /// The nodes, in file order.
    pub nodes: Vec<NodeDecl>,
}

impl LaunchFile {
    /// Reads `path`; `args` are `name:=value` settings that override `arg` defaults.
    pub fn load(path: &Path, args: &BTreeMap<String, String>) -> Result<LaunchFile, LaunchError> {
        let err = |why: String| LaunchError {
            path: path.to_path_buf(),
            why,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        bibo_runtime::params::check_nesting(&text)
            .map_err(|e| err(format!("not valid YAML: {e}")))?;
        let doc: Value =
            serde_yaml::from_str(&text).map_err(|e| err(format!("not valid YAML: {e}")))?;
        let entries = doc
            .get("launch")
            .and_then(Value::as_sequence)
            .ok_or_else(|| err("expected a top-level 'launch:' list".into()))?;
        let dirname = path
            .canonicalize()
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_else(|| PathBuf::from("."));
        let mut subst = Substitutions {
            vars: BTreeMap::new(),
            dirname: dirname.display().to_string(),
        };
        let mut nodes = Vec::new();
        for (i, entry) in entries.iter().enumerate() {
            let at = |why: String| err(format!("launch[{i}]: {why}"));
            let map = entry
                .as_mapping()
                .ok_or_else(|| at("expected 'arg:' or 'node:'".into()))?;
            if let Some(arg) = map.get("arg") {
                let name = string_field(arg, "name").map_err(at)?;
                let value = match args.get(&name) {
                    Some(v) => v.clone(),
                    None => match arg.get("default") {
                        Some(d) => subst.apply(&scalar(d).map_err(at)?).map_err(at)?,
                        None => {
                            return Err(at(format!(
                                "arg '{name}' has no default and was not given as {name}:=VALUE"
                            )))
                        }
                    },
                };
                subst.vars.insert(name, value);
            } else if let Some(node) = map.get("node") {
                nodes.push(parse_node(node, &subst).map_err(at)?);
            } else {
                let key = map.keys().next().and_then(Value::as_str).unwrap_or("?");
                return Err(at(format!(
                    "unsupported entry '{key}' (supported: arg, node)"
                )));
            }
        }
        if let Some(unknown) = args.keys().find(|k| !subst.vars.contains_key(*k)) {
            return Err(err(format!(
                "argument '{unknown}' is not declared by an 'arg:' entry"
            )));
        }
        Ok(LaunchFile { nodes })
    }
}

struct Substitutions {
    vars: BTreeMap<String, String>,
    dirname: String,
}

impl Substitutions {
    /// Replaces every `$(...)` in `s`.
    fn apply(&self, s: &str) -> Result<String, String> {
        let mut out = String::new();
        let mut rest = s;
        while let Some(start) = rest.find("$(") {
            out.push_str(&rest[..start]);
            let after = &rest[start + 2..];
            let end = after
                .find(')')
                .ok_or_else(|| format!("unclosed substitution in '{s}'"))?;
            let words: Vec<&str> = after[..end].split_whitespace().collect();
            let value = match words.as_slice() {
                ["var", name] => self.vars.get(*name).cloned().ok_or_else(|| {
                    format!("$(var {name}): no arg '{name}' declared before this point")
                })?,
                ["env", name] => {
                    std::env::var(name).map_err(|_| format!("$(env {name}): variable not set"))?
                }
                ["env", name, default] => {
                    std::env::var(name).unwrap_or_else(|_| default.to_string())
                }
                ["dirname"] => self.dirname.clone(),
                _ => return Err(format!("unsupported substitution '$({})'", &after[..end])),
            };
            out.push_str(&value);
            rest = &after[end + 1..];
        }
        out.push_str(rest);
        Ok(out)
    }
}

fn parse_node(node: &Value, subst: &Substitutions) -> Result<NodeDecl, String> {
    let field = |key: &str| -> Result<Option<String>, String> {
        match node.get(key) {
            None => Ok(None),
            Some(v) => Ok(Some(subst.apply(&scalar(v)?)?)),
        }
    };
    let exec = field("exec")?.ok_or("node needs 'exec'")?;
    let mut args = NodeArgs {
        name: field("name")?,
        namespace: field("namespace")?,
        ..Default::default()
    };
    if let Some(ns) = &args.namespace {
        if !ns.starts_with('/') {
            args.namespace = Some(format!("/{ns}"));
        }
    }
    for p in list(node, "param")? {
        if let Some(from) = p.get("from") {
            args.params_files
                .push(PathBuf::from(subst.apply(&scalar(from)?)?));
        } else {
            let name = string_field(p, "name")?;
            let raw = p
                .get("value")
                .ok_or_else(|| format!("param '{name}' needs 'value' (or use 'from')"))?;
            let text = subst.apply(&scalar(raw)?)?;
            args.overrides.push((name, param_value(text)));
        }
    }
    for r in list(node, "remap")? {
        let from = subst.apply(&string_field(r, "from")?)?;
        let to = subst.apply(&string_field(r, "to")?)?;
        args.remaps.insert(from, to);
    }
    let respawn = match field("respawn")?.as_deref() {
        None | Some("false") | Some("False") => false,
        Some("true") | Some("True") => true,
        Some(other) => return Err(format!("respawn must be true or false, got '{other}'")),
    };
    let respawn_delay = match field("respawn_delay")? {
        None => 1.0,
        Some(s) => s
            .parse::<f64>()
            .ok()
            .filter(|d| d.is_finite() && *d >= 0.0)
            .ok_or_else(|| format!("respawn_delay must be a non-negative number, got '{s}'"))?,
    };
    Ok(NodeDecl {
        pkg: field("pkg")?.unwrap_or_else(|| "bibo".into()),
        exec,
        args,
        respawn,
        respawn_delay,
    })
}

/// A launch parameter's text as a value: numbers, bools and `[...]` lists are read as YAML,
/// anything else stays text (so "done:" is not mistaken for a mapping).
fn param_value(text: String) -> Value {
    if bibo_runtime::params::check_nesting(&text).is_err() {
        return Value::String(text);
    }
    match serde_yaml::from_str::<Value>(&text) {
        Ok(v @ (Value::Bool(_) | Value::Number(_))) => v,
        Ok(v @ Value::Sequence(_)) if text.trim_start().starts_with('[') => v,
        _ => Value::String(text),
    }
}

fn list<'a>(node: &'a Value, key: &str) -> Result<&'a [Value], String> {
    match node.get(key) {
        None => Ok(&[]),
        Some(Value::Sequence(s)) => Ok(s),
        Some(_) => Err(format!("'{key}' must be a list")),
    }
}

fn string_field(v: &Value, key: &str) -> Result<String, String> {
    scalar(v.get(key).ok_or_else(|| format!("missing '{key}'"))?)
}

/// A YAML scalar as text (launch files write numbers and bools both quoted and bare).
fn scalar(v: &Value) -> Result<String, String> {
    match v {
        Value::String(s) => Ok(s.clone()),
        Value::Bool(b) => Ok(b.to_string()),
        Value::Number(n) => Ok(n.to_string()),
        other => Err(format!("expected a scalar, got {other:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("bibo-launch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(format!("t{}.launch.yaml", text.len()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn regression_deep_flow_nesting_is_refused_quickly() {
        // Found by the launch_yaml fuzzer: 28,000 nested `{a: ` took 4.5 s per read, and the
        // time grows with the square of the depth.
        let p = write(&format!("launch:\n- {}\n", "{a: ".repeat(28_000)));
        let started = std::time::Instant::now();
        let err = LaunchFile::load(&p, &BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert!(started.elapsed().as_secs_f64() < 0.5);
        assert!(
            err.contains("line 2") && err.contains("nested deeper than 128"),
            "{err}"
        );
    }

    #[test]
    fn parses_nodes_with_args_params_and_remaps() {
        let p = write(
            "launch:\n- arg: {name: rate, default: '2.5'}\n- node:\n    pkg: bibo\n    exec: relay\n    name: r1\n    namespace: robot\n    respawn: 'true'\n    respawn_delay: 0.2\n    param:\n    - {name: rate, value: $(var rate)}\n    - {name: label, value: 'x$(var rate)'}\n    - {name: colon, value: 'received:'}\n    - {from: $(dirname)/p.yaml}\n    remap:\n    - {from: /instruction, to: /user/instruction}\n",
        );
        let f =
            LaunchFile::load(&p, &BTreeMap::from([("rate".to_string(), "4".to_string())])).unwrap();
        let n = &f.nodes[0];
        assert_eq!(n.exec, "relay");
        assert!(n.respawn);
        assert_eq!(n.respawn_delay, 0.2);
        assert_eq!(n.args.name.as_deref(), Some("r1"));
        assert_eq!(n.args.namespace.as_deref(), Some("/robot"));
        assert_eq!(n.args.overrides[0], ("rate".into(), Value::from(4)));
        assert_eq!(n.args.overrides[1], ("label".into(), Value::from("x4")));
        // Regression: text ending in ':' was read as a one-key mapping.
        assert_eq!(
            n.args.overrides[2],
            ("colon".into(), Value::from("received:"))
        );
        assert!(n.args.params_files[0].ends_with("p.yaml"));
        assert_eq!(n.args.remaps["/instruction"], "/user/instruction");
    }

    #[test]
    fn bad_files_give_one_clear_error() {
        let cases = [
            ("launch: [\n", "not valid YAML"),
            ("nodes: []\n", "launch:"),
            ("launch:\n- node: {name: x}\n", "exec"),
            (
                "launch:\n- node: {exec: x, param: [{name: a, value: $(var nope)}]}\n",
                "nope",
            ),
            ("launch:\n- node: {exec: x, respawn: maybe}\n", "respawn"),
            ("launch:\n- group: {}\n", "group"),
            ("launch:\n- arg: {name: a}\n", "no default"),
        ];
        for (text, needle) in cases {
            let p = write(text);
            let e = LaunchFile::load(&p, &BTreeMap::new())
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(needle) && e.contains(&p.display().to_string()),
                "{text:?} gave {e}"
            );
        }
        let e = LaunchFile::load(Path::new("/no/such.yaml"), &BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert!(e.contains("/no/such.yaml"));
    }

    #[test]
    fn undeclared_command_line_args_are_rejected() {
        let p = write("launch:\n- node: {exec: relay}\n");
        let e = LaunchFile::load(&p, &BTreeMap::from([("x".into(), "1".into())])).unwrap_err();
        assert!(e.to_string().contains("'x'"));
    }
}

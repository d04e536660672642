//! ROS 2 command-line arguments for a node: `--ros-args` with `-r from:=to` (remapping,
//! including `__node` and `__ns`), `-p name:=value` and `--params-file FILE`.

use std::collections::BTreeMap;
use std::path::PathBuf;

/// What a node was told on its command line (or by the in-process launcher).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeArgs {
    /// Node name (`__node:=`), else the node's default.
    pub name: Option<String>,
    /// Namespace (`__ns:=`), else `/`.
    pub namespace: Option<String>,
    /// Topic and service remappings, from → to.
    pub remaps: BTreeMap<String, String>,
    /// Parameter files, applied in order.
    pub params_files: Vec<PathBuf>,
    /// Parameter overrides (`-p name:=value`), values as YAML, applied last.
    pub overrides: Vec<(String, serde_yaml::Value)>,
}

/// A malformed command line.
#[derive(Debug, thiserror::Error)]
#[error("bad ROS argument '{arg}': {why}")]
pub struct ArgsError {
    arg: String,
    why: String,
}

impl NodeArgs {
    /// Parses arguments; only those after `--ros-args` (up to `--`) are ROS arguments.
    pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<NodeArgs, ArgsError> {
        let mut out = NodeArgs::default();
        let mut in_ros = false;
        let mut it = args.into_iter();
        while let Some(arg) = it.next() {
            if arg == "--ros-args" {
                in_ros = true;
                continue;
            }
            if !in_ros {
                continue;
            }
            let mut value_of = |flag: &str| {
                it.next().ok_or_else(|| ArgsError {
                    arg: flag.into(),
                    why: "missing its value".into(),
                })
            };
            match arg.as_str() {
                "--" => in_ros = false,
                "-r" | "--remap" => {
                    let v = value_of(&arg)?;
                    out.remap(&v)?;
                }
                "-p" | "--param" => {
                    let v = value_of(&arg)?;
                    let (k, val) = split_assignment(&v)?;
                    let parsed = serde_yaml::from_str(val).map_err(|e| ArgsError {
                        arg: v.clone(),
                        why: format!("value is not YAML: {e}"),
                    })?;
                    out.overrides.push((k.to_string(), parsed));
                }
                "--params-file" => out.params_files.push(value_of(&arg)?.into()),
                other => {
                    return Err(ArgsError {
                        arg: other.into(),
                        why: "unknown flag (known: -r, -p, --params-file)".into(),
                    })
                }
            }
        }
        Ok(out)
    }

    fn remap(&mut self, v: &str) -> Result<(), ArgsError> {
        let (from, to) = split_assignment(v)?;
        match from {
            "__node" | "__name" => self.name = Some(to.into()),
            "__ns" => self.namespace = Some(to.into()),
            _ => {
                self.remaps.insert(from.into(), to.into());
            }
        }
        Ok(())
    }

    /// The same arguments as a `--ros-args` command line, for starting a node process.
    pub fn to_command_line(&self) -> Vec<String> {
        let mut out = vec!["--ros-args".to_string()];
        if let Some(n) = &self.name {
            out.extend(["-r".into(), format!("__node:={n}")]);
        }
        if let Some(ns) = &self.namespace {
            out.extend(["-r".into(), format!("__ns:={ns}")]);
        }
        for (from, to) in &self.remaps {
            out.extend(["-r".into(), format!("{from}:={to}")]);
        }
        for f in &self.params_files {
            out.extend(["--params-file".into(), f.display().to_string()]);
        }
        for (k, v) in &self.overrides {
            // JSON is YAML on one line, so any value survives the command line.
            let text = serde_json::to_string(v).unwrap_or_default();
            out.extend(["-p".into(), format!("{k}:={text}")]);
        }
        out
    }
}

fn split_assignment(v: &str) -> Result<(&str, &str), ArgsError> {
    v.split_once(":=").ok_or_else(|| ArgsError {
        arg: v.into(),
        why: "expected NAME:=VALUE".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<NodeArgs, ArgsError> {
        NodeArgs::parse(s.split_whitespace().map(String::from))
    }

    #[test]
    fn parses_remaps_params_and_files() {
        let a = parse("prog --ros-args -r __node:=sm -r __ns:=/a -r /x:=/y -p speed:=1.5 -p list:=[1,2] --params-file c.yaml").unwrap();
        assert_eq!(a.name.as_deref(), Some("sm"));
        assert_eq!(a.namespace.as_deref(), Some("/a"));
        assert_eq!(a.remaps["/x"], "/y");
        assert_eq!(
            a.overrides[0],
            ("speed".into(), serde_yaml::Value::from(1.5))
        );
        assert_eq!(a.params_files, [PathBuf::from("c.yaml")]);
    }

    #[test]
    fn command_line_round_trips() {
        let a = parse("--ros-args -r __node:=n -r /a:=/b -p x:=3 -p s:=hello -p l:=[1,2]").unwrap();
        assert_eq!(NodeArgs::parse(a.to_command_line()).unwrap(), a);
    }

    #[test]
    fn malformed_arguments_are_named() {
        let e = parse("--ros-args -p speed").unwrap_err().to_string();
        assert!(e.contains("speed") && e.contains(":="), "{e}");
        assert!(parse("--ros-args -q")
            .unwrap_err()
            .to_string()
            .contains("-q"));
        assert!(parse("--ros-args -r")
            .unwrap_err()
            .to_string()
            .contains("missing"));
    }
}

//! Message definitions in the `ros2msg` form that bags carry: the type's own `.msg` text
//! followed by every type it depends on, each after a separator line and `MSG: pkg/Type`.

use crate::registry;

/// Separator between a definition and each dependency, as rosbag2 writes it.
const SEPARATOR: &str =
    "================================================================================";

/// Primitive field types of the ROS 2 interface language.
const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// The types a `.msg` text refers to, as `pkg/Type`, in order of first use.
pub fn dependencies(package: &str, definition: &str) -> Vec<String> {
    let mut deps = Vec::new();
    for line in definition.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let Some(ty) = line.split_whitespace().next() else {
            continue;
        };
        // Constants (`uint8 FOO=1`) only ever have primitive types, so no special case.
        let base = ty.split('[').next().unwrap_or(ty);
        let base = base.split("<=").next().unwrap_or(base);
        if PRIMITIVES.contains(&base) {
            continue;
        }
        let full = match base.split_once('/') {
            Some((pkg, name)) => format!("{pkg}/{name}"),
            None if base == "Header" => "std_msgs/Header".to_string(),
            None => format!("{package}/{base}"),
        };
        if !deps.contains(&full) {
            deps.push(full);
        }
    }
    deps
}

/// The full `ros2msg` definition of a registered type (`pkg/msg/Type`), dependencies
/// appended depth-first, each once; `None` for an unknown type.
pub fn full_definition(type_name: &str) -> Option<String> {
    let root = registry::lookup(type_name)?;
    let mut out = root.definition.trim_end().to_string();
    let mut seen = vec![short_name(type_name)];
    let mut stack: Vec<String> = dependencies(root.package, root.definition);
    stack.reverse();
    while let Some(dep) = stack.pop() {
        if seen.contains(&dep) {
            continue;
        }
        let (pkg, name) = dep.split_once('/')?;
        let entry = registry::lookup(&format!("{pkg}/msg/{name}"))?;
        out.push('\n');
        out.push_str(SEPARATOR);
        out.push_str("\nMSG: ");
        out.push_str(&dep);
        out.push('\n');
        out.push_str(entry.definition.trim_end());
        let mut more = dependencies(pkg, entry.definition);
        more.reverse();
        stack.extend(more);
        seen.push(dep);
    }
    out.push('\n');
    Some(out)
}

/// `pkg/msg/Type` → `pkg/Type`.
fn short_name(type_name: &str) -> String {
    type_name.replacen("/msg/", "/", 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dependencies_resolve_header_and_package_local_names() {
        let deps = dependencies(
            "bibo_msgs",
            "std_msgs/Header header\nJointTarget[] t # x\nuint8 A=1\nfloat32[] p",
        );
        assert_eq!(deps, ["std_msgs/Header", "bibo_msgs/JointTarget"]);
    }

    #[test]
    fn every_registered_type_has_a_complete_definition() {
        for name in registry::TYPE_NAMES {
            let def = full_definition(name).unwrap_or_else(|| panic!("{name} incomplete"));
            assert!(!def.is_empty());
        }
        let chunk = full_definition("bibo_msgs/msg/MotionChunk").unwrap();
        for dep in [
            "MSG: std_msgs/Header",
            "MSG: builtin_interfaces/Time",
            "MSG: bibo_msgs/JointTarget",
            "MSG: geometry_msgs/Point",
        ] {
            assert_eq!(chunk.matches(dep).count(), 1, "{dep} in\n{chunk}");
        }
    }
}

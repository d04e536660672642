//! Every message type bibo knows, by its ROS 2 name, for tools that work by type name.

use crate::{bibo, cdr, std_types::*, RosMessage};

/// Something to do with a message type chosen at run time.
pub trait TypeVisitor {
    /// What the visit produces.
    type Output;
    /// Called with the Rust type registered under the looked-up name.
    fn visit<T: RosMessage>(self) -> Self::Output;
}

/// Static facts about a registered type.
#[derive(Debug, Clone, Copy)]
pub struct TypeEntry {
    /// Full name, `pkg/msg/Type`.
    pub name: &'static str,
    /// Package, `pkg`.
    pub package: &'static str,
    /// The `.msg` text.
    pub definition: &'static str,
}

/// Lists the registered types once; everything else here is generated from this list.
macro_rules! registry {
    ($($ty:ty => $name:literal),* $(,)?) => {
        /// Full names of all registered types.
        pub const TYPE_NAMES: &[&str] = &[$($name),*];

        /// Calls `visitor` with the type registered under `name` (`pkg/msg/Type` or `pkg/Type`).
        pub fn visit<V: TypeVisitor>(name: &str, visitor: V) -> Option<V::Output> {
            match canonical(name)?.as_str() {
                $($name => Some(visitor.visit::<$ty>()),)*
                _ => None,
            }
        }

        fn entries() -> &'static [TypeEntry] {
            &[$(TypeEntry {
                name: $name,
                package: <$ty as RosMessage>::PACKAGE,
                definition: <$ty as RosMessage>::DEFINITION,
            }),*]
        }
    };
}

registry! {
    std_msgs::String => "std_msgs/msg/String",
    std_msgs::Header => "std_msgs/msg/Header",
    std_msgs::ColorRGBA => "std_msgs/msg/ColorRGBA",
    builtin_interfaces::Time => "builtin_interfaces/msg/Time",
    builtin_interfaces::Duration => "builtin_interfaces/msg/Duration",
    geometry_msgs::Point => "geometry_msgs/msg/Point",
    geometry_msgs::Vector3 => "geometry_msgs/msg/Vector3",
    geometry_msgs::Quaternion => "geometry_msgs/msg/Quaternion",
    geometry_msgs::Pose => "geometry_msgs/msg/Pose",
    rosgraph_msgs::Clock => "rosgraph_msgs/msg/Clock",
    sensor_msgs::CompressedImage => "sensor_msgs/msg/CompressedImage",
    visualization_msgs::UVCoordinate => "visualization_msgs/msg/UVCoordinate",
    visualization_msgs::MeshFile => "visualization_msgs/msg/MeshFile",
    visualization_msgs::Marker => "visualization_msgs/msg/Marker",
    visualization_msgs::MarkerArray => "visualization_msgs/msg/MarkerArray",
    bibo::JointTarget => "bibo_msgs/msg/JointTarget",
    bibo::ActionCommand => "bibo_msgs/msg/ActionCommand",
    bibo::ExecutorCommand => "bibo_msgs/msg/ExecutorCommand",
    bibo::MotionChunk => "bibo_msgs/msg/MotionChunk",
    bibo::Contact => "bibo_msgs/msg/Contact",
    bibo::ObjectPose => "bibo_msgs/msg/ObjectPose",
    bibo::SimFeedback => "bibo_msgs/msg/SimFeedback",
    bibo::RootAssist => "bibo_msgs/msg/RootAssist",
    bibo::BoxPart => "bibo_msgs/msg/BoxPart",
    bibo::SceneObject => "bibo_msgs/msg/SceneObject",
    bibo::SceneDescription => "bibo_msgs/msg/SceneDescription",
    bibo::ActionStatus => "bibo_msgs/msg/ActionStatus",
    bibo::AgentStatus => "bibo_msgs/msg/AgentStatus",
}

/// `pkg/Type` or `pkg/msg/Type` → the registered `pkg/msg/Type`, if known.
pub fn canonical(name: &str) -> Option<String> {
    let full = match name.split('/').collect::<Vec<_>>().as_slice() {
        [pkg, "msg", ty] => format!("{pkg}/msg/{ty}"),
        [pkg, ty] => format!("{pkg}/msg/{ty}"),
        _ => return None,
    };
    TYPE_NAMES.contains(&full.as_str()).then_some(full)
}

/// Static facts about a registered type.
pub fn lookup(name: &str) -> Option<TypeEntry> {
    let full = canonical(name)?;
    entries().iter().copied().find(|e| e.name == full)
}

/// Why a conversion between CDR and YAML failed.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The type is not registered.
    #[error("unknown message type '{0}' (known: `bibo topic types`)")]
    UnknownType(String),
    /// The CDR bytes do not decode.
    #[error("{0}")]
    Cdr(#[from] cdr::CdrError),
    /// The YAML does not describe a message of the type.
    #[error("YAML does not fit {ty}: {error}")]
    Yaml {
        /// The message type.
        ty: String,
        /// What serde said.
        error: String,
    },
}

struct CdrToYaml<'a>(&'a [u8]);

impl TypeVisitor for CdrToYaml<'_> {
    type Output = Result<serde_yaml::Value, ConvertError>;
    fn visit<T: RosMessage>(self) -> Self::Output {
        let msg: T = cdr::decode(self.0)?;
        serde_yaml::to_value(&msg).map_err(|e| ConvertError::Yaml {
            ty: T::type_name(),
            error: e.to_string(),
        })
    }
}

struct YamlToCdr(serde_yaml::Value);

impl TypeVisitor for YamlToCdr {
    type Output = Result<Vec<u8>, ConvertError>;
    fn visit<T: RosMessage>(self) -> Self::Output {
        let msg: T = serde_yaml::from_value(self.0).map_err(|e| ConvertError::Yaml {
            ty: T::type_name(),
            error: e.to_string(),
        })?;
        Ok(cdr::encode(&msg))
    }
}

/// Decodes CDR bytes of the named type into a YAML value (for echo and bag inspection).
pub fn cdr_to_yaml(type_name: &str, bytes: &[u8]) -> Result<serde_yaml::Value, ConvertError> {
    visit(type_name, CdrToYaml(bytes)).ok_or_else(|| ConvertError::UnknownType(type_name.into()))?
}

/// Encodes a YAML description of a message of the named type as CDR (for `topic pub`);
/// fields left out take their defaults, as with `ros2 topic pub`.
pub fn yaml_to_cdr(type_name: &str, yaml: serde_yaml::Value) -> Result<Vec<u8>, ConvertError> {
    visit(type_name, YamlToCdr(yaml)).ok_or_else(|| ConvertError::UnknownType(type_name.into()))?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_resolve_in_both_spellings() {
        assert_eq!(
            canonical("std_msgs/String").as_deref(),
            Some("std_msgs/msg/String")
        );
        assert_eq!(
            canonical("bibo_msgs/msg/MotionChunk").as_deref(),
            Some("bibo_msgs/msg/MotionChunk")
        );
        assert!(canonical("std_msgs/Nope").is_none());
        assert!(canonical("garbage").is_none());
    }

    #[test]
    fn yaml_and_cdr_convert_both_ways() {
        let yaml: serde_yaml::Value = serde_yaml::from_str("{data: have a rest}").unwrap();
        let bytes = yaml_to_cdr("std_msgs/String", yaml.clone()).unwrap();
        assert_eq!(cdr_to_yaml("std_msgs/String", &bytes).unwrap(), yaml);
    }

    #[test]
    fn misspelt_yaml_fields_are_named_in_the_error() {
        let yaml: serde_yaml::Value = serde_yaml::from_str("{dta: x}").unwrap();
        let err = yaml_to_cdr("std_msgs/String", yaml)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("dta") && err.contains("std_msgs/msg/String"),
            "{err}"
        );
    }
}

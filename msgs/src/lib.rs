//! `bibo_msgs`: the ROS 2 interfaces of bibo as Rust types.
//!
//! Every type here mirrors a `.msg` file field for field, in order, so its CDR bytes are the
//! ones an `rclpy` or `rclcpp` peer sends: bibo's own interfaces live in `msg/` and `srv/`
//! (a real ROS 2 interface package), the standard ones bibo uses are copied verbatim from
//! their ROS 2 packages into `std/`. The [`registry`] names every type once, for the tools
//! that handle messages by type name (topic echo/pub, bag record/play).

pub mod bibo;
pub mod cdr;
pub mod definition;
pub mod qos;
pub mod registry;
pub mod samples;
pub mod std_types;
pub mod topics;

pub use bibo::*;
pub use std_types::{
    builtin_interfaces, geometry_msgs, rosgraph_msgs, std_msgs, visualization_msgs,
};

use serde::{de::DeserializeOwned, Serialize};

/// A ROS 2 message type: its full name, its `.msg` text and serde (de)serialisation.
pub trait RosMessage:
    Serialize + DeserializeOwned + Clone + std::fmt::Debug + Send + Sync + 'static
{
    /// Package of the type, e.g. `bibo_msgs`.
    const PACKAGE: &'static str;
    /// Type name inside the package, e.g. `MotionChunk`.
    const NAME: &'static str;
    /// The `.msg` text defining the type.
    const DEFINITION: &'static str;

    /// The full ROS 2 name, e.g. `bibo_msgs/msg/MotionChunk`.
    fn type_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }

    /// The type name as ros2-client wants it for topics.
    fn message_type_name() -> ros2_client::MessageTypeName {
        ros2_client::MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }
}

/// Declares a message struct and its [`RosMessage`] impl in one go.
///
/// Field order is the wire order: it must follow the `.msg` file exactly.
macro_rules! ros_message {
    (
        $(#[$meta:meta])*
        $package:literal / $file:literal => pub struct $name:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field : $ty ),*
        }

        impl $crate::RosMessage for $name {
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = stringify!($name);
            const DEFINITION: &'static str = include_str!($file);
        }

        impl ros2_client::Message for $name {}
    };
}
pub(crate) use ros_message;

//! The standard ROS 2 types bibo uses, field for field as in their packages (`std/`).

/// `builtin_interfaces`: time stamps and durations.
pub mod builtin_interfaces {
    use crate::ros_message;

    ros_message! {
        /// A point in time: seconds and nanoseconds since the epoch (or the sim start).
        "builtin_interfaces" / "../std/builtin_interfaces/Time.msg" => pub struct Time {
            pub sec: i32,
            pub nanosec: u32,
        }
    }

    ros_message! {
        /// A span of time.
        "builtin_interfaces" / "../std/builtin_interfaces/Duration.msg" => pub struct Duration {
            pub sec: i32,
            pub nanosec: u32,
        }
    }

    impl Time {
        /// A time from nanoseconds.
        pub fn from_nanos(nanos: i64) -> Time {
            Time {
                sec: nanos.div_euclid(1_000_000_000) as i32,
                nanosec: nanos.rem_euclid(1_000_000_000) as u32,
            }
        }

        /// The time in nanoseconds.
        pub fn as_nanos(&self) -> i64 {
            self.sec as i64 * 1_000_000_000 + self.nanosec as i64
        }
    }
}

/// `std_msgs`: strings, headers, colours.
pub mod std_msgs {
    use super::builtin_interfaces::Time;
    use crate::ros_message;

    ros_message! {
        /// A plain string: the user-facing `/instruction` type.
        "std_msgs" / "../std/std_msgs/String.msg" => pub struct String {
            pub data: std::string::String,
        }
    }

    ros_message! {
        /// Time stamp and coordinate frame of a message.
        "std_msgs" / "../std/std_msgs/Header.msg" => pub struct Header {
            pub stamp: Time,
            pub frame_id: std::string::String,
        }
    }

    ros_message! {
        /// A colour with alpha, components in [0, 1].
        "std_msgs" / "../std/std_msgs/ColorRGBA.msg" => pub struct ColorRGBA {
            pub r: f32,
            pub g: f32,
            pub b: f32,
            pub a: f32,
        }
    }

    impl Header {
        /// A header in the world frame at the given time.
        pub fn world(stamp: Time) -> Header {
            Header {
                stamp,
                frame_id: crate::topics::WORLD_FRAME.into(),
            }
        }
    }
}

/// `geometry_msgs`: points, vectors, rotations, poses.
pub mod geometry_msgs {
    use crate::ros_message;

    ros_message! {
        /// A position in space.
        "geometry_msgs" / "../std/geometry_msgs/Point.msg" => pub struct Point {
            pub x: f64,
            pub y: f64,
            pub z: f64,
        }
    }

    ros_message! {
        /// A direction or free vector.
        "geometry_msgs" / "../std/geometry_msgs/Vector3.msg" => pub struct Vector3 {
            pub x: f64,
            pub y: f64,
            pub z: f64,
        }
    }

    ros_message! {
        /// A rotation as a unit quaternion (x, y, z, w).
        "geometry_msgs" / "../std/geometry_msgs/Quaternion.msg" => pub struct Quaternion {
            pub x: f64,
            pub y: f64,
            pub z: f64,
            pub w: f64,
        }
    }

    ros_message! {
        /// A position and an orientation.
        "geometry_msgs" / "../std/geometry_msgs/Pose.msg" => pub struct Pose {
            pub position: Point,
            pub orientation: Quaternion,
        }
    }

    impl Point {
        /// A point from single-precision coordinates.
        pub fn from_f32(p: [f32; 3]) -> Point {
            Point {
                x: p[0] as f64,
                y: p[1] as f64,
                z: p[2] as f64,
            }
        }

        /// The coordinates in single precision.
        pub fn to_f32(&self) -> [f32; 3] {
            [self.x as f32, self.y as f32, self.z as f32]
        }
    }

    impl Vector3 {
        /// A vector from single-precision components.
        pub fn from_f32(v: [f32; 3]) -> Vector3 {
            Vector3 {
                x: v[0] as f64,
                y: v[1] as f64,
                z: v[2] as f64,
            }
        }

        /// The components in single precision.
        pub fn to_f32(&self) -> [f32; 3] {
            [self.x as f32, self.y as f32, self.z as f32]
        }
    }

    impl Quaternion {
        /// The identity rotation.
        pub const IDENTITY: Quaternion = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        };

        /// A rotation by `yaw` radians about +Z.
        pub fn from_yaw(yaw: f64) -> Quaternion {
            let (s, c) = (yaw / 2.0).sin_cos();
            Quaternion {
                x: 0.0,
                y: 0.0,
                z: s,
                w: c,
            }
        }

        /// The rotation's heading about +Z, radians.
        pub fn yaw(&self) -> f64 {
            let siny = 2.0 * (self.w * self.z + self.x * self.y);
            let cosy = 1.0 - 2.0 * (self.y * self.y + self.z * self.z);
            siny.atan2(cosy)
        }
    }
}

/// `rosgraph_msgs`: the simulated clock.
pub mod rosgraph_msgs {
    use super::builtin_interfaces::Time;
    use crate::ros_message;

    ros_message! {
        /// The current simulated time, published on `/clock`.
        "rosgraph_msgs" / "../std/rosgraph_msgs/Clock.msg" => pub struct Clock {
            pub clock: Time,
        }
    }
}

/// `sensor_msgs`: only what `visualization_msgs/Marker` embeds.
pub mod sensor_msgs {
    use super::std_msgs::Header;
    use crate::ros_message;

    ros_message! {
        /// A compressed image (a marker's texture).
        "sensor_msgs" / "../std/sensor_msgs/CompressedImage.msg" => pub struct CompressedImage {
            pub header: Header,
            pub format: String,
            pub data: Vec<u8>,
        }
    }
}

/// `visualization_msgs`: markers for RViz and Foxglove.
pub mod visualization_msgs {
    use super::builtin_interfaces::Duration;
    use super::geometry_msgs::{Point, Pose, Vector3};
    use super::sensor_msgs::CompressedImage;
    use super::std_msgs::{ColorRGBA, Header};
    use crate::ros_message;

    ros_message! {
        /// Texture coordinates of a marker vertex.
        "visualization_msgs" / "../std/visualization_msgs/UVCoordinate.msg" => pub struct UVCoordinate {
            pub u: f32,
            pub v: f32,
        }
    }

    ros_message! {
        /// A mesh file embedded in a marker.
        "visualization_msgs" / "../std/visualization_msgs/MeshFile.msg" => pub struct MeshFile {
            pub filename: String,
            pub data: Vec<u8>,
        }
    }

    ros_message! {
        /// One visualisation primitive.
        "visualization_msgs" / "../std/visualization_msgs/Marker.msg" => pub struct Marker {
            pub header: Header,
            pub ns: String,
            pub id: i32,
            #[serde(rename = "type")]
            pub type_: i32,
            pub action: i32,
            pub pose: Pose,
            pub scale: Vector3,
            pub color: ColorRGBA,
            pub lifetime: Duration,
            pub frame_locked: bool,
            pub points: Vec<Point>,
            pub colors: Vec<ColorRGBA>,
            pub texture_resource: String,
            pub texture: CompressedImage,
            pub uv_coordinates: Vec<UVCoordinate>,
            pub text: String,
            pub mesh_resource: String,
            pub mesh_file: MeshFile,
            pub mesh_use_embedded_materials: bool,
        }
    }

    ros_message! {
        /// A set of markers published together.
        "visualization_msgs" / "../std/visualization_msgs/MarkerArray.msg" => pub struct MarkerArray {
            pub markers: Vec<Marker>,
        }
    }

    impl Marker {
        /// Marker type: an axis-aligned box scaled by `scale`.
        pub const CUBE: i32 = 1;
        /// Marker type: a sphere scaled by `scale`.
        pub const SPHERE: i32 = 2;
        /// Marker type: a connected line through `points`.
        pub const LINE_STRIP: i32 = 4;
        /// Marker type: line segments between pairs of `points`.
        pub const LINE_LIST: i32 = 5;
        /// Marker type: spheres at `points`.
        pub const SPHERE_LIST: i32 = 7;
        /// Marker type: text facing the viewer.
        pub const TEXT_VIEW_FACING: i32 = 9;
        /// Action: add or modify.
        pub const ADD: i32 = 0;
        /// Action: delete every marker.
        pub const DELETEALL: i32 = 3;
    }
}

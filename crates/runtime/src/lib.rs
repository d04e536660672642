//! The runtime every bibo node shares.
//!
//! - [`context`]: a DDS participant that honours `ROS_DOMAIN_ID` and stays on loopback
//!   unless told otherwise (ros2-client's default context would use domain 0 and multicast
//!   on the external interface).
//! - [`args`] and [`params`]: ROS 2 style `--ros-args` (`-p`, `-r`, `--params-file`) and
//!   params files (`<node>: ros__parameters:`).
//! - [`node`]: [`BiboNode`], a ros2-client node with bibo's topics, QoS, remapping and clock.
//! - [`clock`]: wall or simulated (`/clock`) time.
//! - [`wait`]: blocking until any subscription has data, with a timeout.
//! - [`pacing`]: lockstep, each frame waiting for the node upstream to deal with it.
//! - [`shutdown`]: SIGINT/SIGTERM as a flag every loop checks.
//! - [`logging`]: structured logs with `tracing`.

pub mod args;
pub mod clock;
pub mod context;
pub mod logging;
pub mod node;
pub mod pacing;
pub mod params;
pub mod shutdown;
pub mod wait;

pub use args::NodeArgs;
pub use node::{BiboNode, NodeError};
pub use shutdown::Shutdown;

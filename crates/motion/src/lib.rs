//! Motion data for bibo: the HumanML3D 263-dim feature codec ([`codec`]), normalisation
//! statistics ([`normalization`]), the HumanML3D directory reader ([`humanml3d`]), BVH
//! retargeting ([`bvh`]), and the procedural motion corpus ([`corpus`]) that stands in for
//! HumanML3D, which cannot be shipped.

pub mod codec;
pub mod features;
pub mod normalization;
pub mod npy;
pub mod quat;

pub use codec::{encode, recover_from_ric, CodecError, CodecMode, Encoded};
pub use features::{Features, Pose, FEATURE_DIM, FPS};
pub use normalization::MeanStd;
pub mod bvh;
pub mod controls;
pub mod corpus;
pub mod humanml3d;
pub mod metrics;
pub mod render;
pub mod track;
pub mod uniform_skeleton;

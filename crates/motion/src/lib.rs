//! Motion data for bibo: the HumanML3D 263-dim feature codec ([`codec`]), normalisation
//! statistics ([`normalization`]), the HumanML3D directory reader ([`humanml3d`]), BVH
//! retargeting ([`bvh`]), and the procedural motion corpus ([`corpus`]) that stands in for
//! HumanML3D, which cannot be shipped.
#![warn(missing_docs)]

pub mod bvh;
pub mod bvh_parse;
pub mod codec;
pub mod controls;
pub mod corpus;
pub mod features;
pub mod humanml3d;
pub mod import;
pub mod metrics;
pub mod normalization;
pub mod npy;
pub mod quat;
pub mod render;
pub mod track;
pub mod uniform_skeleton;

pub use bvh::{load_bvh, BvhOptions};
pub use codec::{encode, recover_from_ric, CodecError, CodecMode, Encoded};
pub use corpus::{generate_corpus, CorpusOptions, CorpusReport};
pub use features::{Features, Pose, FEATURE_DIM, FPS};
pub use humanml3d::{DatasetWriter, HumanMl3d, Split};
pub use normalization::MeanStd;

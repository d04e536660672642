//! The 263-dim HumanML3D feature layout and the per-frame feature matrix.

use bibo_core::skeleton::NUM_JOINTS;

/// One frame of joint positions (metres, HumanML3D frame: Y up, facing +Z at rest).
pub type Pose = [[f32; 3]; NUM_JOINTS];

/// Frame rate of HumanML3D motion and of everything in this crate.
pub const FPS: f32 = 20.0;

/// Width of one feature row.
pub const FEATURE_DIM: usize = 263;

/// Column ranges of the feature groups, in row order.
pub mod layout {
    use std::ops::Range;

    /// Root yaw velocity: minus half the body's yaw change per frame (HumanML3D convention).
    pub const ROOT_YAW_VEL: usize = 0;
    /// Root X and Z velocity in the heading frame (metres per frame).
    pub const ROOT_XZ_VEL: Range<usize> = 1..3;
    /// Root (pelvis) height above the floor.
    pub const ROOT_HEIGHT: usize = 3;
    /// Joints 1..22 relative to the root's ground point, heading-aligned (21 × 3).
    pub const RIC: Range<usize> = 4..67;
    /// Local rotations of joints 1..22 as continuous 6D (21 × 6).
    pub const ROT: Range<usize> = 67..193;
    /// Velocities of all 22 joints in the heading frame (22 × 3).
    pub const LOCAL_VEL: Range<usize> = 193..259;
    /// Foot contacts: left ankle, left foot, right ankle, right foot.
    pub const FOOT_CONTACT: Range<usize> = 259..263;
    /// The groups whose standard deviation HumanML3D averages (`cal_mean_variance`).
    pub const STD_GROUPS: [Range<usize>; 7] = [0..1, 1..3, 3..4, RIC, ROT, LOCAL_VEL, FOOT_CONTACT];
}

/// A matrix of feature rows (row-major, [`FEATURE_DIM`] columns).
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    data: Vec<f32>,
}

impl Features {
    /// Wraps row-major data; `None` unless its length is a multiple of [`FEATURE_DIM`].
    pub fn from_flat(data: Vec<f32>) -> Option<Features> {
        data.len()
            .is_multiple_of(FEATURE_DIM)
            .then_some(Features { data })
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.len() / FEATURE_DIM
    }

    /// Row `t`.
    pub fn row(&self, t: usize) -> &[f32] {
        &self.data[t * FEATURE_DIM..(t + 1) * FEATURE_DIM]
    }

    /// Row `t`, mutable.
    pub fn row_mut(&mut self, t: usize) -> &mut [f32] {
        &mut self.data[t * FEATURE_DIM..(t + 1) * FEATURE_DIM]
    }

    /// All values, row-major.
    pub fn as_flat(&self) -> &[f32] {
        &self.data
    }

    /// Rows `range` as a new matrix.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Features {
        Features {
            data: self.data[range.start * FEATURE_DIM..range.end * FEATURE_DIM].to_vec(),
        }
    }
}

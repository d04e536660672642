//! Simulator parameters: rates, tracking gains, root assist, materials and fall thresholds.

use crate::error::SimError;

/// Where and which way the humanoid stands when a world is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartPose {
    /// Floor position (x, y) of the pelvis.
    pub position: [f32; 2],
    /// Facing angle about +Z (0 faces world +X).
    pub yaw: f32,
}

/// Proportional-derivative gains of one joint's tracking spring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Stiffness, N·m/rad (or N/m for the root's translation).
    pub kp: f32,
    /// Damping, N·m·s/rad (or N·s/m).
    pub kd: f32,
}

impl Gains {
    /// Both gains times `factor`.
    pub fn scaled(self, factor: f32) -> Gains {
        Gains {
            kp: self.kp * factor,
            kd: self.kd * factor,
        }
    }
}

/// Parameters of the simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Reference motion rate, frames per second (HumanML3D: 20).
    pub motion_fps: f32,
    /// Physics substeps per reference frame (6 at 20 fps gives 120 Hz).
    pub substeps: usize,
    /// Solver iterations per substep (1 tracks as well as 4 with implicit springs).
    pub solver_iterations: usize,
    /// Gains for the legs (hips, knees).
    pub leg_gains: Gains,
    /// Gains for the ankles.
    pub ankle_gains: Gains,
    /// Gains for the spine and chest.
    pub spine_gains: Gains,
    /// Gains for the neck and head.
    pub head_gains: Gains,
    /// Gains for collars, shoulders and elbows.
    pub arm_gains: Gains,
    /// Root assist on the pelvis position (a virtual spring to the reference root).
    pub root_linear_assist: Gains,
    /// Root assist on the pelvis orientation.
    pub root_angular_assist: Gains,
    /// The most the root assist's spring may push the pelvis sideways or down, body
    /// weights (infinite: no limit); holding it up is not limited.
    pub root_assist_push_limit: f32,
    /// Density of dynamic objects, kg/m³.
    pub dynamic_density: f32,
    /// Friction coefficient of every collider.
    pub friction: f32,
    /// A two-hand grasp constraint ([`crate::grasp`]): while the reference asks both hands
    /// onto one dynamic object and both arms touch it from opposing sides, fixed joints
    /// hold it to the hands; off: friction alone.
    pub grasp: bool,
    /// Fall flag: the pelvis is this much lower than the reference's, metres.
    pub fall_height_drop: f32,
    /// Fall flag: the torso tilts this much more than the reference's, radians.
    pub fall_extra_tilt: f32,
    /// Where the humanoid starts.
    pub start: StartPose,
}

impl Default for SimConfig {
    fn default() -> Self {
        let mass = crate::body::total_mass();
        let omega = 2.0 * std::f32::consts::PI * 2.0;
        Self {
            motion_fps: 20.0,
            substeps: 6,
            solver_iterations: 1,
            leg_gains: Gains {
                kp: 900.0,
                kd: 60.0,
            },
            ankle_gains: Gains {
                kp: 400.0,
                kd: 20.0,
            },
            spine_gains: Gains {
                kp: 900.0,
                kd: 60.0,
            },
            head_gains: Gains { kp: 150.0, kd: 8.0 },
            arm_gains: Gains {
                kp: 250.0,
                kd: 12.0,
            },
            root_linear_assist: Gains {
                kp: mass * omega * omega,
                kd: 2.0 * mass * omega,
            },
            root_angular_assist: Gains {
                kp: 4000.0,
                kd: 300.0,
            },
            root_assist_push_limit: f32::INFINITY,
            dynamic_density: 50.0,
            friction: 0.9,
            grasp: true,
            fall_height_drop: 0.3,
            fall_extra_tilt: 0.8,
            start: StartPose {
                position: [0.0, 0.0],
                yaw: 0.0,
            },
        }
    }
}

impl SimConfig {
    /// Physics time step in seconds.
    pub fn dt(&self) -> f32 {
        1.0 / (self.motion_fps * self.substeps as f32)
    }

    /// Checks every field for a usable value.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = [
            ("motion_fps", self.motion_fps),
            ("substeps", self.substeps as f32),
            ("solver_iterations", self.solver_iterations as f32),
            ("dynamic_density", self.dynamic_density),
            ("fall_height_drop", self.fall_height_drop),
            ("fall_extra_tilt", self.fall_extra_tilt),
        ];
        let non_negative = [
            ("leg_gains.kp", self.leg_gains.kp),
            ("leg_gains.kd", self.leg_gains.kd),
            ("ankle_gains.kp", self.ankle_gains.kp),
            ("ankle_gains.kd", self.ankle_gains.kd),
            ("spine_gains.kp", self.spine_gains.kp),
            ("spine_gains.kd", self.spine_gains.kd),
            ("head_gains.kp", self.head_gains.kp),
            ("head_gains.kd", self.head_gains.kd),
            ("arm_gains.kp", self.arm_gains.kp),
            ("arm_gains.kd", self.arm_gains.kd),
            ("root_linear_assist.kp", self.root_linear_assist.kp),
            ("root_linear_assist.kd", self.root_linear_assist.kd),
            ("root_angular_assist.kp", self.root_angular_assist.kp),
            ("root_angular_assist.kd", self.root_angular_assist.kd),
            ("friction", self.friction),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::InvalidConfig { field, value });
            }
        }
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::InvalidConfig { field, value });
            }
        }
        // Infinite is allowed: no limit.
        if !(self.root_assist_push_limit >= 0.0) {
            return Err(SimError::InvalidConfig {
                field: "root_assist_push_limit",
                value: self.root_assist_push_limit,
            });
        }
        for (field, value) in [
            ("start.position[0]", self.start.position[0]),
            ("start.position[1]", self.start.position[1]),
            ("start.yaw", self.start.yaw),
        ] {
            if !value.is_finite() {
                return Err(SimError::InvalidConfig { field, value });
            }
        }
        Ok(())
    }

    /// The tracking gains of a link's joint.
    pub(crate) fn gains_for(&self, joint: bibo_core::skeleton::Joint) -> Gains {
        use bibo_core::skeleton::Joint::*;
        match joint {
            LeftHip | RightHip | LeftKnee | RightKnee => self.leg_gains,
            LeftAnkle | RightAnkle => self.ankle_gains,
            Spine1 | Spine2 | Spine3 => self.spine_gains,
            Neck => self.head_gains,
            _ => self.arm_gains,
        }
    }
}

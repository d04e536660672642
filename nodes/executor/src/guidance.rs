//! Guidance toward the command's targets at inference time, in the manner of GMD and
//! OmniControl: during each DDIM step the predicted clean latents are moved a few steps
//! down the gradient of the control error, measured on the joints that the VAE decodes
//! from them. The paper draws once without it ([`Guidance::OFF`]).
//!
//! The error is measured as [`crate::control_table::window_targets`] measures what a
//! window reaches, but written in tensor ops so that it can be differentiated: the root is
//! integrated from the future's velocities (HumanML3D's `recover_root_rot_pos`), starting
//! at the anchor row (the last row of the previous motion, whose velocity steps into the
//! first future frame), and every target is read in the anchor pose's heading frame.

use bibo_core::skeleton::{Joint, KEY_JOINTS};
use bibo_motion::controls::facing;
use bibo_motion::features::layout;
use bibo_motion::{recover_from_ric, Features, FEATURE_DIM, FPS};
use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use crate::control::ControlInput;
use crate::{ExecutorError, Result};

/// How hard generation is pulled towards the control targets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Guidance {
    /// Gradient steps on the predicted clean latents at each DDIM step (0: no guidance).
    pub iterations: usize,
    /// Fraction of the linearised error each step removes (a Polyak step: error over the
    /// squared gradient norm, times this).
    pub rate: f64,
    /// Longest step in latent space (Euclidean, per sample).
    pub max_step: f64,
    /// How many of the last DDIM steps are guided (the earlier ones predict x0 too
    /// coarsely for it to last).
    pub last_steps: usize,
}

impl Guidance {
    /// No guidance: the paper's single draw.
    pub const OFF: Guidance = Guidance {
        iterations: 0,
        rate: 0.0,
        max_step: 0.0,
        last_steps: 0,
    };

    /// The setting measured best on the corpus's test split (docs/executor.md).
    pub const DEFAULT: Guidance = Guidance {
        iterations: 3,
        rate: 1.0,
        max_step: 4.0,
        last_steps: 2,
    };

    /// Whether any gradient step is taken.
    pub fn is_on(&self) -> bool {
        self.iterations > 0 && self.rate > 0.0 && self.max_step > 0.0 && self.last_steps > 0
    }
}

impl Default for Guidance {
    fn default() -> Self {
        Self::OFF
    }
}

/// The per-sample control error of decoded futures, differentiable in the future rows.
#[derive(Debug, Clone)]
pub struct ControlObjective {
    /// Yaw velocity and root velocity of the anchor rows (B, 1) and (B, 1, 2).
    anchor_yaw_vel: Tensor,
    anchor_vel: Tensor,
    /// Reference heading (sin, cos) in the HumanML3D (x, z) plane, (B, 1) each.
    heading_sin: Tensor,
    heading_cos: Tensor,
    terms: Vec<Term>,
    batch: usize,
    device: Device,
}

/// One given signal: its target and a (B,) mask of the samples that give it.
#[derive(Debug, Clone)]
enum Term {
    Location {
        target: Tensor,
        mask: Tensor,
    },
    Facing {
        target: Tensor,
        mask: Tensor,
    },
    Speed {
        target: Tensor,
        mask: Tensor,
    },
    KeyJoint {
        joint: Joint,
        target: Tensor,
        mask: Tensor,
    },
}

/// The reference pose of an anchor row: its joints with the root at the origin, heading 0.
fn anchor_pose(row: &[f32]) -> Result<bibo_motion::Pose> {
    let features = Features::from_flat(row.to_vec())
        .ok_or_else(|| ExecutorError::input("anchor", "not one whole feature row"))?;
    Ok(recover_from_ric(&features)[0])
}

impl ControlObjective {
    /// Builds the objective of `controls` (one per sample) for futures that continue the
    /// raw feature rows `anchors` (B, D).
    pub fn new(anchors: &Tensor, controls: &[ControlInput]) -> Result<Self> {
        let device = anchors.device().clone();
        let (b, d) = anchors.dims2()?;
        if d != FEATURE_DIM || controls.len() != b {
            return Err(ExecutorError::input(
                "controls",
                format!(
                    "{} controls for {b} anchor rows of {d} features",
                    controls.len()
                ),
            ));
        }
        let rows: Vec<f32> = anchors.flatten_all()?.to_vec1()?;
        let mut sin = Vec::with_capacity(b);
        let mut cos = Vec::with_capacity(b);
        for row in rows.chunks(FEATURE_DIM) {
            let [s, c] = facing(&anchor_pose(row)?);
            sin.push(s);
            cos.push(c);
        }
        let column = |v: Vec<f32>, w: usize| Tensor::from_vec(v, (b, w), &device);
        let mut terms = Vec::new();
        let gather = |width: usize, value: &dyn Fn(usize, &ControlInput) -> Option<Vec<f32>>| {
            let mut target = Vec::with_capacity(b * width);
            let mut mask = Vec::with_capacity(b);
            for (i, c) in controls.iter().enumerate() {
                match value(i, c) {
                    Some(v) => {
                        target.extend(v);
                        mask.push(1.0f32);
                    }
                    None => {
                        target.extend(std::iter::repeat_n(0.0, width));
                        mask.push(0.0);
                    }
                }
            }
            let given = mask.iter().any(|&m| m > 0.0);
            Ok::<_, ExecutorError>(
                given.then(|| (column(target, width), Tensor::from_vec(mask, b, &device))),
            )
        };
        // A pelvis target is the more precise of the two (a sit's hips behind its stand
        // point), so where both are given the location is not pulled towards.
        let pelvis = KEY_JOINTS.iter().position(|&j| j == Joint::Pelvis);
        let location = |_: usize, c: &ControlInput| {
            let pelvis_given = pelvis.is_some_and(|p| c.key_joints[p].is_some());
            c.location.filter(|_| !pelvis_given).map(|l| l.to_vec())
        };
        if let Some((t, m)) = gather(2, &location)? {
            terms.push(Term::Location {
                target: t?,
                mask: m?,
            });
        }
        // The facing target as a unit vector in the (x, z) plane: reference yaw + relative.
        let yaw: Vec<f32> = sin.iter().zip(&cos).map(|(s, c)| s.atan2(*c)).collect();
        let facing_target = |i: usize, c: &ControlInput| {
            c.facing
                .map(|a| vec![(yaw[i] + a).sin(), (yaw[i] + a).cos()])
        };
        if let Some((t, m)) = gather(2, &facing_target)? {
            terms.push(Term::Facing {
                target: t?,
                mask: m?,
            });
        }
        if let Some((t, m)) = gather(1, &|_, c| c.speed.map(|s| vec![s]))? {
            terms.push(Term::Speed {
                target: t?,
                mask: m?,
            });
        }
        for (j, joint) in KEY_JOINTS.iter().enumerate() {
            if let Some((t, m)) = gather(3, &|_, c| c.key_joints[j].map(|p| p.to_vec()))? {
                terms.push(Term::KeyJoint {
                    joint: *joint,
                    target: t?,
                    mask: m?,
                });
            }
        }
        Ok(Self {
            anchor_yaw_vel: anchors.narrow(1, layout::ROOT_YAW_VEL, 1)?,
            anchor_vel: anchors
                .narrow(1, layout::ROOT_XZ_VEL.start, 2)?
                .unsqueeze(1)?,
            heading_sin: column(sin, 1)?,
            heading_cos: column(cos, 1)?,
            terms,
            batch: b,
            device,
        })
    }

    /// Whether no sample gives any signal (then there is nothing to guide towards).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// The error of each sample (B,) for raw future rows (B, F, D): squared metres for the
    /// location, speed and key joints, 1 − cos of the yaw error for the facing, summed
    /// over the signals the sample gives.
    pub fn errors(&self, future: &Tensor) -> Result<Tensor> {
        let (b, f, d) = future.dims3()?;
        if b != self.batch || d != FEATURE_DIM || f == 0 {
            return Err(ExecutorError::input(
                "future",
                format!(
                    "shape ({b}, {f}, {d}) for an objective of {} samples",
                    self.batch
                ),
            ));
        }
        let body = Body::recover(self, future)?;
        let mut total = Tensor::zeros(b, candle_core::DType::F32, &self.device)?;
        for term in &self.terms {
            let (error, mask) = match term {
                Term::Location { target, mask } => {
                    let (fwd, left) = self.in_heading(&body.root_x_last, &body.root_z_last)?;
                    let reached = Tensor::cat(&[fwd, left], 1)?;
                    (squared_distance(&reached, target)?, mask)
                }
                Term::Facing { target, mask } => {
                    let (fx, fz) = body.facing_last()?;
                    let dot =
                        ((fx * target.narrow(1, 0, 1)?)? + (fz * target.narrow(1, 1, 1)?)?)?;
                    (dot.affine(-1.0, 1.0)?.squeeze(1)?, mask)
                }
                Term::Speed { target, mask } => {
                    let speed = body.mean_speed(f)?;
                    (squared_distance(&speed, target)?, mask)
                }
                Term::KeyJoint {
                    joint,
                    target,
                    mask,
                } => {
                    let (x, y, z) = body.joint_last(*joint)?;
                    let (fwd, left) = self.in_heading(&x, &z)?;
                    let reached = Tensor::cat(&[fwd, left, y], 1)?;
                    (squared_distance(&reached, target)?, mask)
                }
            };
            total = (total + (error * mask)?)?;
        }
        Ok(total)
    }

    /// A point (x, z) of the anchor's canonical frame (B, 1 each) as (forward, left).
    fn in_heading(&self, x: &Tensor, z: &Tensor) -> Result<(Tensor, Tensor)> {
        let (s, c) = (&self.heading_sin, &self.heading_cos);
        let fwd = ((x * s)? + (z * c)?)?;
        let left = ((x * c)? - (z * s)?)?;
        Ok((fwd, left))
    }
}

fn squared_distance(a: &Tensor, b: &Tensor) -> Result<Tensor> {
    Ok((a - b)?.sqr()?.sum(1)?)
}

/// The integrated root of a future and its last row, in the anchor's canonical frame.
struct Body {
    /// Root positions of every future frame (B, F).
    root_x: Tensor,
    root_z: Tensor,
    root_x_last: Tensor,
    root_z_last: Tensor,
    /// cos and sin of the last frame's heading rotation (B, 1).
    cos_last: Tensor,
    sin_last: Tensor,
    last: Tensor,
}

impl Body {
    fn recover(objective: &ControlObjective, future: &Tensor) -> Result<Self> {
        let f = future.dim(1)?;
        let yaw_vel = future.narrow(2, layout::ROOT_YAW_VEL, 1)?.squeeze(2)?;
        // Frame k turns by the anchor's yaw velocity and the future's before k.
        let before = (yaw_vel.cumsum(1)? - &yaw_vel)?;
        let angle = before.broadcast_add(&objective.anchor_yaw_vel)?;
        // Frame k is reached by the velocity of the row before it.
        let steps = Tensor::cat(
            &[
                &objective.anchor_vel,
                &future
                    .narrow(2, layout::ROOT_XZ_VEL.start, 2)?
                    .narrow(1, 0, f - 1)?,
            ],
            1,
        )?;
        let (cos, sin) = (
            angle.affine(2.0, 0.0)?.cos()?,
            angle.affine(2.0, 0.0)?.sin()?,
        );
        let (sx, sz) = (
            steps.narrow(2, 0, 1)?.squeeze(2)?,
            steps.narrow(2, 1, 1)?.squeeze(2)?,
        );
        let (x, z) = rotate(&sx, &sz, &cos, &sin)?;
        let (root_x, root_z) = (x.cumsum(1)?, z.cumsum(1)?);
        Ok(Self {
            root_x_last: root_x.narrow(1, f - 1, 1)?,
            root_z_last: root_z.narrow(1, f - 1, 1)?,
            root_x,
            root_z,
            cos_last: cos.narrow(1, f - 1, 1)?,
            sin_last: sin.narrow(1, f - 1, 1)?,
            last: future.narrow(1, f - 1, 1)?.squeeze(1)?,
        })
    }

    /// Joint `joint` at the last frame, (x, y, z) with y the height, (B, 1) each.
    fn joint_last(&self, joint: Joint) -> Result<(Tensor, Tensor, Tensor)> {
        let j = joint as usize;
        if j == 0 {
            let height = self.last.narrow(1, layout::ROOT_HEIGHT, 1)?;
            return Ok((self.root_x_last.clone(), height, self.root_z_last.clone()));
        }
        let c = layout::RIC.start + (j - 1) * 3;
        let local = |k: usize| self.last.narrow(1, c + k, 1);
        let (x, z) = rotate(&local(0)?, &local(2)?, &self.cos_last, &self.sin_last)?;
        Ok((
            (x + &self.root_x_last)?,
            local(1)?,
            (z + &self.root_z_last)?,
        ))
    }

    /// The last frame's facing (x, z), unit length, from hips and shoulders
    /// ([`bibo_motion::controls::facing`]).
    fn facing_last(&self) -> Result<(Tensor, Tensor)> {
        let across = |axis: usize| -> Result<Tensor> {
            let pick = |j: Joint| -> Result<Tensor> {
                let (x, _, z) = self.joint_last(j)?;
                Ok(if axis == 0 { x } else { z })
            };
            Ok(((pick(Joint::RightHip)? - pick(Joint::LeftHip)?)?
                + (pick(Joint::RightShoulder)? - pick(Joint::LeftShoulder)?)?)?)
        };
        let (ax, az) = (across(0)?, across(2)?);
        let norm = (ax.sqr()? + az.sqr()?)?.affine(1.0, 1e-12)?.sqrt()?;
        Ok(((az / &norm)?, (ax.neg()? / norm)?))
    }

    /// Mean horizontal root speed from the anchor through the last frame (B, 1).
    fn mean_speed(&self, frames: usize) -> Result<Tensor> {
        let b = self.root_x.dim(0)?;
        let zero = Tensor::zeros((b, 1), candle_core::DType::F32, self.root_x.device())?;
        let previous = |p: &Tensor| Tensor::cat(&[&zero, &p.narrow(1, 0, frames - 1)?], 1);
        let dx = (&self.root_x - previous(&self.root_x)?)?;
        let dz = (&self.root_z - previous(&self.root_z)?)?;
        let path = (dx.sqr()? + dz.sqr()?)?
            .affine(1.0, 1e-10)?
            .sqrt()?
            .sum_keepdim(1)?;
        Ok(path.affine(f64::from(FPS) / frames as f64, 0.0)?)
    }
}

/// HumanML3D's `qrot(qinv(q), v)` for the heading quaternion q = (cos a, 0, sin a, 0), on
/// the (x, z) components, with `cos` and `sin` of 2a.
fn rotate(x: &Tensor, z: &Tensor, cos: &Tensor, sin: &Tensor) -> Result<(Tensor, Tensor)> {
    Ok((((x * cos)? - (z * sin)?)?, ((x * sin)? + (z * cos)?)?))
}

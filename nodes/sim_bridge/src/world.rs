//! The simulated world: a scene plus the physics humanoid, stepped in lockstep with the
//! reference motion (one call per 20 fps frame; nothing advances without a reference frame,
//! so the same inputs always give the same feedback).

use std::collections::BTreeMap;

use bibo_core::scene::Scene;
use bibo_core::skeleton::Joint;
use rapier3d::math::{Pose, Vec3};
use rapier3d::prelude::{ColliderHandle, PhysicsWorld};

use crate::body::{link_of_joint, rest_offset, LINKS};
use crate::config::SimConfig;
use crate::error::SimError;
use crate::feedback::{BodyPose, Contact, Feedback, ObjectPose};
use crate::grasp::{opposing, Grasp};
use crate::humanoid::{Humanoid, Target, Wrench};
use crate::poses::standing_frame;
use crate::retarget::{retarget_grounded, JointPositions, LinkPose};
use crate::scene_build::{build_object, build_room, validate_scene, SimObject};

/// Collider user data: what a collider belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Owner {
    Floor,
    Wall,
    /// Index into `World::objects`.
    Object(usize),
    /// Index into the humanoid's collider list.
    Humanoid(usize),
}

const HUMANOID_BIT: u128 = 1 << 100;

impl Owner {
    fn encode(self) -> u128 {
        match self {
            Owner::Floor => 0,
            Owner::Wall => 1,
            Owner::Object(i) => 2 + i as u128,
            Owner::Humanoid(i) => HUMANOID_BIT | i as u128,
        }
    }

    fn decode(data: u128) -> Owner {
        match data {
            0 => Owner::Floor,
            1 => Owner::Wall,
            d if d & HUMANOID_BIT != 0 => Owner::Humanoid((d & !HUMANOID_BIT) as usize),
            d => Owner::Object((d - 2) as usize),
        }
    }
}

/// One (body part, thing touched) pair's contacts summed over a frame's substeps.
#[derive(Debug, Clone, Copy, Default)]
struct ContactSum {
    /// Sum of the substeps' forces on the body part.
    force: Vec3,
    /// Sum of contact points times their weights.
    point_sum: Vec3,
    /// Sum of the weights.
    weight: f32,
}

impl ContactSum {
    /// The weighted mean contact point.
    fn point(&self) -> Vec3 {
        if self.weight > 0.0 {
            self.point_sum / self.weight
        } else {
            Vec3::ZERO
        }
    }
}

/// Gravitational acceleration, m/s².
pub const GRAVITY: f32 = 9.81;

/// A scene in rapier with the physics humanoid in it.
pub struct World {
    physics: PhysicsWorld,
    config: SimConfig,
    humanoid: Humanoid,
    objects: Vec<SimObject>,
    /// The link pose of the last reference frame tracked.
    previous: LinkPose,
    frame: u64,
    /// The dynamic object the reference motion asks both hands onto ([`crate::grasp`]).
    grasp_request: Option<usize>,
    grasp: Option<Grasp>,
}

/// The smallest horizontal contact force on each palm, newtons, for a grasp to engage.
const GRASP_MIN_FORCE: f32 = 1.0;

impl World {
    /// Builds the scene (floor, walls, static furniture, dynamic objects) and puts the
    /// humanoid standing at `config.start`.
    pub fn from_scene(scene: &Scene, config: &SimConfig) -> Result<World, SimError> {
        config.validate()?;
        validate_scene(scene)?;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vec3::new(0.0, 0.0, -GRAVITY);
        physics.integration_parameters.dt = config.dt();
        physics.integration_parameters.num_solver_iterations = config.solver_iterations;
        build_room(
            &mut physics,
            scene,
            config,
            Owner::Floor.encode(),
            Owner::Wall.encode(),
        );
        let objects = scene
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| build_object(&mut physics, o, config, Owner::Object(i).encode()))
            .collect();
        let start = standing_frame(config.start.position, config.start.yaw);
        let pose = retarget_grounded(&start)?;
        let mut next_part = 0;
        let humanoid = Humanoid::spawn(&mut physics, &pose, config, |_| {
            next_part += 1;
            Owner::Humanoid(next_part - 1).encode()
        });
        Ok(World {
            physics,
            config: config.clone(),
            humanoid,
            objects,
            previous: pose,
            frame: 0,
            grasp_request: None,
            grasp: None,
        })
    }

    /// Which dynamic object the reference motion now asks both hands onto, if any: a grasp
    /// of it may engage, and any other grasp lets go ([`crate::grasp`]). An unknown or
    /// static object's name asks for nothing.
    pub fn request_grasp(&mut self, object: Option<&str>) {
        self.grasp_request = object.and_then(|name| {
            self.objects
                .iter()
                .position(|o| o.dynamic && o.name == name)
        });
    }

    /// The object held by the grasp constraint, if one is in force.
    pub fn grasped(&self) -> Option<&str> {
        self.grasp.map(|g| self.objects[g.object].name.as_str())
    }

    /// Lets go of a grasp no longer asked for; engages the asked-for one once both arms
    /// (hand or forearm) squeeze its object from opposing sides (`forces`: this frame's
    /// summed contacts).
    fn update_grasp(&mut self, forces: &BTreeMap<(usize, Owner), ContactSum>) {
        if let Some(g) = self.grasp {
            if self.grasp_request == Some(g.object) && self.config.grasp {
                return;
            }
            g.release(&mut self.physics);
            self.grasp = None;
        }
        let Some(object) = self.grasp_request.filter(|_| self.config.grasp) else {
            return;
        };
        let palm = |part: &str| self.humanoid.colliders.iter().position(|c| c.part == part);
        let (Some(left), Some(right)) = (palm("left_hand"), palm("right_hand")) else {
            return;
        };
        // A lifted box or plant is squeezed between the forearms as much as the palms.
        let n = self.config.substeps as f32;
        let arm_force = |side: &str| {
            let parts = [format!("{side}_hand"), format!("{side}_forearm")];
            self.humanoid
                .colliders
                .iter()
                .enumerate()
                .filter(|(_, c)| parts.iter().any(|p| p == c.part))
                .filter_map(|(i, _)| forces.get(&(i, Owner::Object(object))))
                .fold(Vec3::ZERO, |sum, s| sum + s.force / n)
        };
        if !opposing(arm_force("left"), arm_force("right"), GRASP_MIN_FORCE) {
            return;
        }
        let palms = [
            self.humanoid.colliders[left].handle,
            self.humanoid.colliders[right].handle,
        ];
        let body = self.objects[object].body;
        self.grasp = Grasp::engage(&mut self.physics, object, body, palms);
    }

    /// Moves the humanoid to a reference frame at rest, so the next frames track from there.
    pub fn reset_humanoid(&mut self, frame: &JointPositions) -> Result<(), SimError> {
        let pose = retarget_grounded(frame)?;
        self.humanoid.teleport(&mut self.physics, &pose);
        self.previous = pose;
        Ok(())
    }

    /// Advances one reference frame (1/fps seconds, `substeps` physics steps), tracking the
    /// reference interpolated from the previous frame to `reference`, and reports the result.
    pub fn step_frame(&mut self, reference: &JointPositions) -> Result<Feedback, SimError> {
        let next = retarget_grounded(reference)?;
        let from = self.previous;
        let n = self.config.substeps;
        let frame_seconds = 1.0 / self.config.motion_fps;
        let mut forces: BTreeMap<(usize, Owner), ContactSum> = BTreeMap::new();
        let mut assist = Wrench::default();
        for s in 1..=n {
            let at = from.lerp(&next, s as f32 / n as f32);
            let target = Target::between(&from, &next, frame_seconds, at);
            self.humanoid.track(&mut self.physics, &target);
            self.physics.step();
            self.accumulate_contacts(&mut forces);
            let w = self.humanoid.assist_wrench(&self.physics);
            assist.force += w.force / n as f32;
            assist.torque += w.torque / n as f32;
        }
        self.previous = next;
        self.update_grasp(&forces);
        let feedback = self.feedback(&forces, reference, assist)?;
        self.frame += 1;
        Ok(feedback)
    }

    /// Steps a chunk of reference frames in order, returning one feedback per frame. The
    /// whole chunk is checked first, so a bad frame anywhere rejects it before anything moves.
    pub fn step_motion(&mut self, motion: &[JointPositions]) -> Result<Vec<Feedback>, SimError> {
        for frame in motion {
            retarget_grounded(frame)?;
        }
        motion.iter().map(|frame| self.step_frame(frame)).collect()
    }

    /// The simulator configuration in use.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The names of the scene's objects, in scene order.
    pub fn object_names(&self) -> impl Iterator<Item = &str> {
        self.objects.iter().map(|o| o.name.as_str())
    }

    fn owner(&self, handle: ColliderHandle) -> Option<Owner> {
        self.physics
            .colliders
            .get(handle)
            .map(|c| Owner::decode(c.user_data))
    }

    fn owner_name(&self, owner: Owner) -> String {
        match owner {
            Owner::Floor => "floor".into(),
            Owner::Wall => "wall".into(),
            Owner::Object(i) => self.objects[i].name.clone(),
            Owner::Humanoid(i) => self.humanoid.colliders[i].part.into(),
        }
    }

    /// Adds this substep's contact forces and impulse-weighted contact points on each
    /// humanoid collider, keyed by (humanoid collider index, other collider's owner code).
    fn accumulate_contacts(&self, sums: &mut BTreeMap<(usize, Owner), ContactSum>) {
        let dt = self.physics.integration_parameters.dt;
        for (i, part) in self.humanoid.colliders.iter().enumerate() {
            for pair in self.physics.narrow_phase.contact_pairs_with(part.handle) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                let (other, sign) = if pair.collider1 == part.handle {
                    (pair.collider2, -1.0)
                } else {
                    (pair.collider1, 1.0)
                };
                let Some(owner) = self.owner(other) else {
                    continue;
                };
                if matches!(owner, Owner::Humanoid(_)) {
                    continue;
                }
                let sum = sums.entry((i, owner)).or_default();
                sum.force += pair.total_impulse() * (sign / dt);
                for m in pair.solver_manifolds() {
                    let n = m.data.solver_contacts.len();
                    if n == 0 {
                        continue;
                    }
                    // Weighted by impulse, so the point is where the force acts; the epsilon
                    // lower bound still gives a touching but unloaded contact a point.
                    let impulse: f32 = m.points.iter().map(|p| p.data.impulse).sum();
                    let w = impulse.max(f32::EPSILON) / n as f32;
                    for c in &m.data.solver_contacts {
                        let (p1, p2) = m.data.solver_contact_world_points(c, &self.physics.bodies);
                        sum.point_sum += (p1 + p2) * (0.5 * w);
                        sum.weight += w;
                    }
                }
            }
        }
    }

    /// Whether an object touches anything that is not the humanoid.
    fn rests_on_something(&self, object: &SimObject) -> bool {
        object.colliders.iter().any(|&c| {
            self.physics.narrow_phase.contact_pairs_with(c).any(|pair| {
                let other = if pair.collider1 == c {
                    pair.collider2
                } else {
                    pair.collider1
                };
                pair.has_any_active_contact()
                    && !matches!(self.owner(other), Some(Owner::Humanoid(_)))
            })
        })
    }

    fn feedback(
        &self,
        forces: &BTreeMap<(usize, Owner), ContactSum>,
        reference: &JointPositions,
        assist: Wrench,
    ) -> Result<Feedback, SimError> {
        let poses = self.humanoid.link_poses(&self.physics);
        let joints = executed_joints(&poses);
        if joints.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged { frame: self.frame });
        }
        let n = self.config.substeps as f32;
        let contacts: Vec<Contact> = forces
            .iter()
            .map(|(&(i, owner), sum)| Contact {
                part: self.humanoid.colliders[i].part,
                object: self.owner_name(owner),
                point: sum.point().to_array(),
                force: (sum.force / n).to_array(),
            })
            .collect();
        let hand_touches =
            |hand: &str, name: &str| contacts.iter().any(|c| c.part == hand && c.object == name);
        let mut held: Vec<String> = self
            .objects
            .iter()
            .filter(|o| o.dynamic)
            .filter(|o| {
                let left = hand_touches("left_hand", &o.name);
                let right = hand_touches("right_hand", &o.name);
                (left && right) || ((left || right) && !self.rests_on_something(o))
            })
            .map(|o| o.name.clone())
            .collect();
        if let Some(name) = self.grasped() {
            if !held.iter().any(|h| h == name) {
                held.push(name.to_string());
            }
        }
        let objects = self
            .objects
            .iter()
            .filter(|o| o.dynamic)
            .map(|o| ObjectPose {
                name: o.name.clone(),
                pose: body_pose(self.physics.bodies[o.body].position()),
            })
            .collect();
        let pelvis_height = joints[Joint::Pelvis as usize][2];
        let torso_tilt = tilt(&joints);
        // Compare with the grounded target root, so a longer-legged reference is no fall.
        let fallen = self.previous.root.z - pelvis_height > self.config.fall_height_drop
            || torso_tilt - tilt(reference) > self.config.fall_extra_tilt;
        Ok(Feedback {
            frame: self.frame,
            time: (self.frame + 1) as f64 / self.config.motion_fps as f64,
            joints,
            root: body_pose(&poses[0]),
            contacts,
            objects,
            held,
            grasped: self.grasped().map(str::to_string),
            assist_force: assist.force.to_array(),
            assist_torque: assist.torque.to_array(),
            body_weight: self.humanoid.weight(),
            pelvis_height,
            torso_tilt,
            fallen,
        })
    }
}

fn body_pose(pose: &Pose) -> BodyPose {
    BodyPose {
        position: pose.translation.to_array(),
        orientation: pose.rotation.to_array(),
    }
}

/// The 22 joint positions of the simulated bodies.
fn executed_joints(poses: &[Pose; LINKS.len()]) -> JointPositions {
    Joint::ALL.map(|j| {
        let l = link_of_joint(j);
        poses[l]
            .transform_point(Vec3::from_array(rest_offset(j, LINKS[l].joint)))
            .to_array()
    })
}

/// Angle between pelvis → neck and world up.
fn tilt(joints: &JointPositions) -> f32 {
    let up = Vec3::from_array(joints[Joint::Neck as usize])
        - Vec3::from_array(joints[Joint::Pelvis as usize]);
    up.normalize_or_zero().dot(Vec3::Z).clamp(-1.0, 1.0).acos()
}

//! The physics humanoid: a rapier multibody of 17 links joined by spherical joints, and its
//! tracking controller.
//!
//! The controller is a PD tracker with a root assist, not a learned policy. Every joint
//! follows its retargeted rotation with rapier's implicit joint springs: each substep the
//! spring on each angular axis is re-aimed at `coords + error + kd/kp · ω*` (error: the
//! rotation from the current to the target joint rotation as a rotation vector; ω*: the
//! reference's joint angular velocity) and the axis gets damping `kd`, which gives the PD
//! torque `kp·error + kd·(ω* − ω)` integrated implicitly (stable at high gains). The root
//! assist is the same kind of spring on the pelvis's six free coordinates, pulling it to the
//! reference root: an external "hand of god" force that keeps balance in place of a learned
//! balance policy.

use rapier3d::math::{Pose, Rot3, Vec3};
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode, MultibodyIndex,
    PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, SphericalJointBuilder,
};

use crate::body::{rest_offset, Geometry, LINKS, NUM_LINKS};
use crate::config::{Gains, SimConfig};
use crate::retarget::LinkPose;
use crate::world::GRAVITY;

/// A reference target for one physics substep: the pose and its rates of change.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Target {
    /// The pose to track.
    pub pose: LinkPose,
    /// Reference root velocity, world frame.
    pub root_velocity: Vec3,
    /// Reference angular velocity of each link relative to its parent, in the parent frame
    /// (the root's in the world frame).
    pub joint_velocities: [Vec3; NUM_LINKS],
}

impl Target {
    /// The constant-rate target that moves from `from` to `to` in `seconds`, at pose `at`.
    pub fn between(from: &LinkPose, to: &LinkPose, seconds: f32, at: LinkPose) -> Target {
        let mut joint_velocities = [Vec3::ZERO; NUM_LINKS];
        for (i, w) in joint_velocities.iter_mut().enumerate() {
            *w = rotation_vector(to.relative(i) * from.relative(i).inverse()) / seconds;
        }
        Target {
            pose: at,
            root_velocity: (to.root - from.root) / seconds,
            joint_velocities,
        }
    }
}

/// The rotation vector (axis × angle, angle in [0, π]) of a rotation.
pub(crate) fn rotation_vector(q: Rot3) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
    q.to_scaled_axis()
}

/// One collider of the humanoid and the body part it stands for.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PartCollider {
    /// The collider.
    pub handle: ColliderHandle,
    /// Body-part name, e.g. `left_hand`.
    pub part: &'static str,
}

/// The humanoid's handles inside a physics world.
#[derive(Debug, Clone)]
pub(crate) struct Humanoid {
    /// Rigid body of each link, in [`LINKS`] order.
    pub bodies: [RigidBodyHandle; NUM_LINKS],
    /// Every collider with its body part.
    pub colliders: Vec<PartCollider>,
    multibody: MultibodyIndex,
    /// Multibody link id of each link.
    link_ids: [usize; NUM_LINKS],
    /// Tracking gains per link; the root's are the angular root assist.
    gains: [Gains; NUM_LINKS],
    root_linear: Gains,
    /// The humanoid's weight, newtons.
    weight: f32,
    /// The most the root assist's spring may push sideways or down, newtons.
    push_limit: f32,
    /// The explicit part of the root assist's generalized force in the coming substep,
    /// `kp·error + kd·v*` per free coordinate (translation, then rotation), set by `track`.
    assist_drive: [f32; 6],
}

/// The root assist's wrench on the pelvis, world frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Wrench {
    /// Force, newtons.
    pub force: Vec3,
    /// Torque, newton-metres.
    pub torque: Vec3,
}

impl Humanoid {
    /// Builds the humanoid at `pose`, at rest. `tag` gives each collider's user data.
    pub fn spawn(
        world: &mut PhysicsWorld,
        pose: &LinkPose,
        config: &SimConfig,
        mut tag: impl FnMut(&'static str) -> u128,
    ) -> Humanoid {
        let mut bodies = Vec::with_capacity(NUM_LINKS);
        let mut colliders = Vec::new();
        // The humanoid's own group is left out of its filter: no self-collision.
        let no_self_collision = InteractionGroups::new(
            Group::GROUP_2,
            Group::ALL.difference(Group::GROUP_2),
            InteractionTestMode::And,
        );
        // Bodies start in the rest pose at the target root; `teleport` then bends the joints.
        for link in LINKS.iter() {
            let offset = Vec3::from_array(rest_offset(link.joint, LINKS[0].joint));
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::from_translation(pose.root + offset))
                    .can_sleep(false),
            );
            for shape in link.shapes {
                let builder = match shape.geometry {
                    Geometry::Capsule { a, b, radius } => ColliderBuilder::capsule_from_endpoints(
                        Vec3::from_array(a),
                        Vec3::from_array(b),
                        radius,
                    ),
                    Geometry::Cuboid { center, half } => {
                        ColliderBuilder::cuboid(half[0], half[1], half[2])
                            .translation(Vec3::from_array(center))
                    }
                };
                let handle = world.insert_collider(
                    builder
                        .collision_groups(no_self_collision)
                        .mass(shape.mass)
                        .friction(config.friction)
                        .user_data(tag(shape.part)),
                    Some(body),
                );
                colliders.push(PartCollider {
                    handle,
                    part: shape.part,
                });
            }
            bodies.push(body);
        }
        let bodies: [RigidBodyHandle; NUM_LINKS] = bodies.try_into().expect("one body per link");
        for (i, link) in LINKS.iter().enumerate().skip(1) {
            let parent = link.parent.expect("non-root links have parents");
            let anchor = Vec3::from_array(rest_offset(link.joint, LINKS[parent].joint));
            let joint = SphericalJointBuilder::new()
                .local_anchor1(anchor)
                .local_anchor2(Vec3::ZERO)
                .contacts_enabled(false);
            world
                .multibody_joints
                .insert(bodies[parent], bodies[i], joint, true)
                .expect("the humanoid is a tree");
        }
        let root_link = world
            .multibody_joints
            .rigid_body_link(bodies[0])
            .expect("the pelvis is in the multibody");
        let multibody = root_link.multibody;
        let mut link_ids = [0; NUM_LINKS];
        for (i, body) in bodies.iter().enumerate() {
            link_ids[i] = world
                .multibody_joints
                .rigid_body_link(*body)
                .expect("every link is in the multibody")
                .id;
        }
        let mut gains = [config.root_angular_assist; NUM_LINKS];
        for (i, link) in LINKS.iter().enumerate().skip(1) {
            gains[i] = config.gains_for(link.joint);
        }
        let weight = crate::body::total_mass() * GRAVITY;
        let mut humanoid = Humanoid {
            bodies,
            colliders,
            multibody,
            link_ids,
            gains,
            root_linear: config.root_linear_assist,
            weight,
            push_limit: config.root_assist_push_limit * weight,
            assist_drive: [0.0; 6],
        };
        humanoid.teleport(world, pose);
        humanoid
    }

    /// Puts every link at `pose` with zero velocity.
    pub fn teleport(&mut self, world: &mut PhysicsWorld, pose: &LinkPose) {
        let mb = world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("the humanoid's multibody exists");
        let mut displacement = vec![0.0; mb.ndofs()];
        for i in 0..NUM_LINKS {
            let link = mb.link(self.link_ids[i]).expect("link exists");
            let base = link.assembly_id();
            let current = link.joint().joint_rot();
            let turn = rotation_vector(pose.relative(i) * current.inverse());
            if i == 0 {
                let shift = pose.root - link.local_to_world().translation;
                displacement[base..base + 3].copy_from_slice(&shift.to_array());
                displacement[base + 3..base + 6].copy_from_slice(&turn.to_array());
            } else {
                displacement[base..base + 3].copy_from_slice(&turn.to_array());
            }
        }
        mb.apply_displacements(&displacement);
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(&world.bodies, false);
        mb.update_rigid_bodies(&mut world.bodies, true);
        for body in self.bodies {
            let rb = &mut world.bodies[body];
            rb.set_linvel(Vec3::ZERO, true);
            rb.set_angvel(Vec3::ZERO, true);
        }
    }

    /// Aims every joint spring (and the root assist) at `target` for the next substep.
    pub fn track(&mut self, world: &mut PhysicsWorld, target: &Target) {
        let dt = world.integration_parameters.dt;
        let mb = world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("the humanoid's multibody exists");
        for i in 0..NUM_LINKS {
            let id = self.link_ids[i];
            let (base, error, position) = {
                let link = mb.link(id).expect("link exists");
                let current = if i == 0 {
                    link.local_to_world().rotation
                } else {
                    link.joint().joint_rot()
                };
                let error = rotation_vector(target.pose.relative(i) * current.inverse());
                (link.assembly_id(), error, link.local_to_world().translation)
            };
            // The pelvis's translation rate, for the root assist's push limit.
            let velocity = (i == 0).then(|| {
                let v = mb.generalized_velocity();
                Vec3::new(v[base], v[base + 1], v[base + 2])
            });
            let angular_base = if i == 0 { base + 3 } else { base };
            let gains = self.gains[i];
            let link = mb.link_mut(id).expect("link exists");
            let coords = link.joint.coords();
            // Angular coordinates sit at spatial indices 3..6 for both free and spherical joints.
            for a in 0..3 {
                let rest = coords[3 + a] + error[a] + lead(gains) * target.joint_velocities[i][a];
                link.joint.set_spring(3 + a, gains.kp, rest);
                if i == 0 {
                    self.assist_drive[3 + a] = gains.kp * (rest - coords[3 + a]);
                }
            }
            if let Some(velocity) = velocity {
                let offset = self.root_offset(
                    target.pose.root - position,
                    target.root_velocity,
                    velocity,
                    dt,
                );
                for a in 0..3 {
                    link.joint
                        .set_spring(a, self.root_linear.kp, coords[a] + offset[a]);
                    self.assist_drive[a] = self.root_linear.kp * offset[a];
                }
            }
            let damping = mb.damping_mut();
            for a in 0..3 {
                damping[angular_base + a] = gains.kd;
                if i == 0 {
                    damping[base + a] = self.root_linear.kd;
                }
            }
        }
    }

    /// The wrench the root assist applied in the substep just stepped. Rapier's implicit
    /// joint spring and damping exert `k·(rest − q) − (k·dt + d)·v⁺` on each coordinate, with
    /// `q` the coordinate before the step and `v⁺` the velocity after it; the root's free
    /// coordinates are world translation and rotation, so this is the force and torque on
    /// the pelvis in the world frame.
    pub fn assist_wrench(&self, world: &PhysicsWorld) -> Wrench {
        let dt = world.integration_parameters.dt;
        let mb = world
            .multibody_joints
            .get_multibody(self.multibody)
            .expect("the humanoid's multibody exists");
        let base = mb
            .link(self.link_ids[0])
            .expect("root link exists")
            .assembly_id();
        let v = mb.generalized_velocity();
        let gains = [self.root_linear, self.gains[0]];
        let generalized: [f32; 6] = std::array::from_fn(|a| {
            let g = gains[a / 3];
            self.assist_drive[a] - (g.kp * dt + g.kd) * v[base + a]
        });
        Wrench {
            force: Vec3::new(generalized[0], generalized[1], generalized[2]),
            torque: Vec3::new(generalized[3], generalized[4], generalized[5]),
        }
    }

    /// The humanoid's weight (total mass × g), newtons.
    pub fn weight(&self) -> f32 {
        self.weight
    }

    /// The root spring's rest offset from the pelvis, for the reference root `shift` away
    /// moving at `reference_velocity`, the pelvis moving at `velocity`, in a step of `dt`.
    /// Unlimited, the implicit spring and damper exert about `kp·shift + kd·v* − (kp·dt +
    /// kd)·v` ([`Self::assist_wrench`]); that force may push the pelvis sideways, or down, by
    /// at most `push_limit` newtons, and the offset is chosen so they exert the limited force
    /// instead. Without a limit a reference root inside a shelf pressed the chest into it
    /// with 2.6 body weights. Holding the body up is not limited.
    fn root_offset(&self, shift: Vec3, reference_velocity: Vec3, velocity: Vec3, dt: f32) -> Vec3 {
        let Gains { kp, kd } = self.root_linear;
        let unlimited = shift + lead(self.root_linear) * reference_velocity;
        if !(kp > 0.0 && self.push_limit.is_finite()) {
            return unlimited;
        }
        let damping = (kp * dt + kd) * velocity;
        let wanted = kp * unlimited - damping;
        let sideways = Vec3::new(wanted.x, wanted.y, 0.0);
        if sideways.length() <= self.push_limit && wanted.z >= -self.push_limit {
            return unlimited;
        }
        let sideways = sideways * (self.push_limit / sideways.length().max(self.push_limit));
        let limited = Vec3::new(sideways.x, sideways.y, wanted.z.max(-self.push_limit));
        (limited + damping) / kp
    }

    /// World pose of each link's body.
    pub fn link_poses(&self, world: &PhysicsWorld) -> [Pose; NUM_LINKS] {
        self.bodies.map(|b| *world.bodies[b].position())
    }
}

/// The spring-rest lead that turns a velocity target into damping towards it: kd/kp.
fn lead(gains: Gains) -> f32 {
    if gains.kp > 0.0 {
        gains.kd / gains.kp
    } else {
        0.0
    }
}

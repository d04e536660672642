//! The two-hand grasp constraint, as physics-based human–scene interaction systems commonly
//! use one: friction alone did not hold a 10 kg plant container between two PD-tracked
//! palms (0 of 27 lifts of the reduced benchmark).
//!
//! It engages only while the reference motion asks both hands onto one dynamic object
//! (its chunk's wrist targets both name it, pushing neither: a lift) and both arms (hand
//! or forearm: a plant is squeezed between the forearms as much as the palms) touch that
//! object from opposing sides this frame (the horizontal contact forces on them point
//! apart). Then a fixed joint from each hand's body to the object holds it where it is. It
//! lets go as soon as the motion stops asking for it (a chunk without those targets).
//! Everything else stays physics: the object's weight hangs on the arms, whose trackers
//! must carry it, and the body must balance it.

use rapier3d::math::Vec3;
use rapier3d::prelude::{
    ColliderHandle, FixedJointBuilder, ImpulseJointHandle, PhysicsWorld, RigidBodyHandle,
};

/// A grasp in force: the object's index in the world and the two palms' joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// Index of the grasped object in the world's object list.
    pub object: usize,
    joints: [ImpulseJointHandle; 2],
}

/// Whether two arms' contact forces from an object squeeze it from opposing sides: their
/// horizontal parts point apart, each at least `min_newtons`.
pub fn opposing(left: Vec3, right: Vec3, min_newtons: f32) -> bool {
    let (l, r) = (
        Vec3::new(left.x, left.y, 0.0),
        Vec3::new(right.x, right.y, 0.0),
    );
    l.length() >= min_newtons && r.length() >= min_newtons && l.dot(r) < 0.0
}

impl Grasp {
    /// Fixes `object_body` to both palms (the bodies of colliders `palms`) where they are.
    pub fn engage(
        physics: &mut PhysicsWorld,
        object: usize,
        object_body: RigidBodyHandle,
        palms: [ColliderHandle; 2],
    ) -> Option<Grasp> {
        let object_pose = *physics.bodies.get(object_body)?.position();
        let mut joints = Vec::with_capacity(2);
        for palm in palms {
            let hand = physics.colliders.get(palm)?.parent()?;
            let hand_pose = *physics.bodies.get(hand)?.position();
            // The joint's frame is the palm's body frame, seen from both sides.
            let joint = FixedJointBuilder::new()
                .local_frame1(rapier3d::math::Pose::IDENTITY)
                .local_frame2(object_pose.inverse() * hand_pose);
            joints.push(
                physics
                    .impulse_joints
                    .insert(hand, object_body, joint, true),
            );
        }
        Some(Grasp {
            object,
            joints: [joints[0], joints[1]],
        })
    }

    /// Lets go.
    pub fn release(self, physics: &mut PhysicsWorld) {
        for j in self.joints {
            physics.impulse_joints.remove(j, true);
        }
    }
}

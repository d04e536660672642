//! Conflicts between a new action and the ongoing ones (paper C.2, multiple action merging):
//! the same key joint, two non-distal actions whose targets are more than 1 m apart, or
//! anchors more than 1 m apart.

use bibo_core::scene::Scene;
use bibo_tasks::geometry::object_gap;

use crate::backend::{Attributes, InteractionKind};

/// Objects farther apart than this cannot be used at once, metres.
pub const MAX_APART: f32 = 1.0;

/// Why two actions cannot run together, or `None` when they can. Gaps are between the
/// objects' footprints (as the task generator measures them); unknown names are left to the
/// caller's validation.
pub fn conflict(scene: &Scene, ongoing: &Attributes, new: &Attributes) -> Option<String> {
    if let Some(j) = new
        .key_joints
        .iter()
        .find(|j| ongoing.key_joints.contains(j))
    {
        return Some(format!("both use the {}", j.name()));
    }
    let gap = |a: Option<&str>, b: Option<&str>| {
        let (a, b) = (scene.object(a?)?, scene.object(b?)?);
        Some((object_gap(a, b), a.name.clone(), b.name.clone()))
    };
    let non_distal = |a: &Attributes| a.interaction != InteractionKind::Distal;
    if non_distal(ongoing) && non_distal(new) {
        if let Some((d, a, b)) = gap(ongoing.roles.target.as_deref(), new.roles.target.as_deref())
            .filter(|(d, _, _)| *d > MAX_APART)
        {
            return Some(format!("{a} and {b} are located too far apart ({d:.1} m)"));
        }
    }
    gap(ongoing.roles.anchor(), new.roles.anchor())
        .filter(|(d, _, _)| *d > MAX_APART)
        .map(|(d, a, b)| format!("{a} and {b} are located too far apart ({d:.1} m)"))
}

//! The stages' answer formats (paper C.2 prompt boxes), read strictly into the compiler's
//! typed answers; a violation is a [`FormatError`] whose reason says what was expected.

use crate::backend::{InteractionKind, KeyJoint, PlanAnswer, Roles};
use bibo_core::labels::{GridLabel, JointDirection, GRID_SIDE};
use bibo_vlm::answer::{list, meters, number_in, unquote, yes_no, Fields, FormatError};

/// Farthest a key joint may be from its target point, m.
pub const MAX_JOINT_DISTANCE_M: f64 = 2.0;

/// Exactly one `skip()`, `start("...")` or `stop("...")` (`end(...)` reads as stop).
pub fn plan_answer(text: &str) -> Result<PlanAnswer, FormatError> {
    let lower = text.to_lowercase();
    let mut found: Vec<(usize, &str, String)> = Vec::new();
    for word in ["skip(", "start(", "stop(", "end("] {
        for (i, _) in lower.match_indices(word) {
            if i > 0 && lower.as_bytes()[i - 1].is_ascii_alphanumeric() {
                continue; // "restart(", "append(" ...
            }
            let open = i + word.len();
            let close = text[open..].find(')').map(|c| c + open).ok_or_else(|| {
                FormatError::new(format!("'{}' has no closing ')'", &text[i..open]))
            })?;
            let arg = text[open..close]
                .trim()
                .trim_matches(['"', '\'', '`'])
                .trim();
            found.push((i, word, arg.to_string()));
        }
    }
    let [(_, word, arg)] = found.as_slice() else {
        return Err(FormatError::new(match found.len() {
            0 => "no skip(), start(\"...\") or stop(\"...\") command".to_string(),
            n => format!("{n} commands given, exactly one is allowed"),
        }));
    };
    match (*word, arg.is_empty()) {
        ("skip(", true) => Ok(PlanAnswer::Skip),
        ("skip(", false) => Err(FormatError::new("skip() takes no action")),
        (_, true) => Err(FormatError::new(
            "start() and stop() need the action in quotes",
        )),
        ("start(", false) => Ok(PlanAnswer::Start(arg.clone())),
        _ => Ok(PlanAnswer::Stop(arg.clone())),
    }
}

/// `target:` / `by:` / `at:` lines; every name must be one of `objects` (case ignored, the
/// listed spelling returned). `target:` is required; `none` leaves it empty.
pub fn roles(text: &str, objects: &[&str]) -> Result<Roles, FormatError> {
    let f = Fields::parse(text)?;
    let known = |name: &String| -> Result<String, FormatError> {
        objects
            .iter()
            .find(|o| o.eq_ignore_ascii_case(name))
            .map(|o| o.to_string())
            .ok_or_else(|| {
                FormatError::new(format!("'{name}' is not one of the objects {objects:?}"))
            })
    };
    let targets = list(f.required(&["target"])?);
    let target = match targets.as_slice() {
        [] => None,
        [t] => Some(known(t)?),
        _ => {
            return Err(FormatError::new(format!(
                "'target:' must name one object, got {targets:?}"
            )))
        }
    };
    let names = |key: &str| -> Result<Vec<String>, FormatError> {
        f.get(&[key])
            .map(list)
            .unwrap_or_default()
            .iter()
            .map(known)
            .collect()
    };
    Ok(Roles {
        target,
        by: names("by")?,
        at: names("at")?,
    })
}

/// What the details lines say.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Details {
    /// The motion caption.
    pub caption: String,
    /// Interaction type.
    pub interaction: InteractionKind,
    /// At most two key joints, in the order given.
    pub key_joints: Vec<KeyJoint>,
    /// Whether IK refines the hands.
    pub use_ik: bool,
}

/// `Motion Caption / Interaction Type / Key Joints / Use Inverse Kinematic` lines.
pub fn details(text: &str) -> Result<Details, FormatError> {
    let f = Fields::parse(text)?;
    let caption = unquote(f.required(&["motion caption", "caption"])?).to_string();
    if caption.is_empty() {
        return Err(FormatError::new("'motion caption:' is empty"));
    }
    let kind = unquote(f.required(&["interaction type"])?);
    let interaction = InteractionKind::parse(kind).ok_or_else(|| {
        FormatError::new(format!(
            "interaction type '{kind}' is not one of contact, non-contact, distal, manipulation"
        ))
    })?;
    let mut key_joints = Vec::new();
    for name in list(f.required(&["key joints"])?) {
        let joint = KeyJoint::parse(&name).ok_or_else(|| {
            FormatError::new(format!("'{name}' is not a key joint (pelvis, left_foot, right_foot, left_hand, right_hand, head)"))
        })?;
        if !key_joints.contains(&joint) {
            key_joints.push(joint);
        }
    }
    if key_joints.len() > 2 {
        return Err(FormatError::new(format!(
            "{} key joints given, at most two are allowed",
            key_joints.len()
        )));
    }
    let use_ik = yes_no(
        f.required(&["use inverse kinematic", "use inverse kinematics"])?,
        "use inverse kinematic",
    )?;
    Ok(Details {
        caption,
        interaction,
        key_joints,
        use_ik,
    })
}

/// A key joint's full target: point, grid label, direction and distance.
#[derive(Debug, Clone, PartialEq)]
pub struct FullTarget {
    /// The part of the object, in words.
    pub point: String,
    /// The grid cell.
    pub cell: GridLabel,
    /// The joint's direction from the point.
    pub direction: JointDirection,
    /// Metres from the point.
    pub distance: f32,
}

/// `Target Point / Label / Direction / Distance` lines.
pub fn full_target(text: &str) -> Result<FullTarget, FormatError> {
    let f = Fields::parse(text)?;
    let point = target_point(&f)?;
    let cell = grid_cell(&f)?;
    let raw = f.required(&["direction"])?;
    let norm = unquote(raw)
        .to_lowercase()
        .replace("towards", "toward")
        .replace("centre", "center");
    let direction = JointDirection::parse(&norm)
        .or_else(|| JointDirection::parse(&format!("directed {norm}")))
        .ok_or_else(|| {
            FormatError::new(format!(
                "direction '{raw}' is not one of the listed directions"
            ))
        })?;
    let distance = meters(f.required(&["distance"])?, MAX_JOINT_DISTANCE_M)? as f32;
    Ok(FullTarget {
        point,
        cell,
        direction,
        distance,
    })
}

/// A contact target: point, grid label and whether to press.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SurfaceTarget {
    /// The part of the object, in words.
    pub point: String,
    /// The grid cell.
    pub cell: GridLabel,
    /// Press on the object.
    pub force: bool,
}

/// `Target Point / Label / Force` lines.
pub fn surface_target(text: &str) -> Result<SurfaceTarget, FormatError> {
    let f = Fields::parse(text)?;
    Ok(SurfaceTarget {
        point: target_point(&f)?,
        cell: grid_cell(&f)?,
        force: yes_no(f.required(&["force"])?, "force")?,
    })
}

fn target_point(f: &Fields) -> Result<String, FormatError> {
    let point = unquote(f.required(&["target point"])?).to_string();
    if point.is_empty() {
        return Err(FormatError::new("'target point:' is empty"));
    }
    Ok(point)
}

fn grid_cell(f: &Fields) -> Result<GridLabel, FormatError> {
    let cells = u32::from(GRID_SIDE) * u32::from(GRID_SIDE);
    let n = number_in(f.required(&["label"])?, 1..=cells, "label")?;
    Ok(GridLabel::new(n as u8).expect("checked range"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_answers_need_exactly_one_command() {
        assert_eq!(plan_answer("skip()"), Ok(PlanAnswer::Skip));
        assert_eq!(
            plan_answer("start(\"Sitting on sofa1.\")"),
            Ok(PlanAnswer::Start("Sitting on sofa1.".into()))
        );
        assert_eq!(
            plan_answer("I will stop('Standing')"),
            Ok(PlanAnswer::Stop("Standing".into()))
        );
        assert_eq!(
            plan_answer("end(\"Standing\")"),
            Ok(PlanAnswer::Stop("Standing".into()))
        );
        assert!(plan_answer("start()").is_err());
        assert!(plan_answer("sit down").unwrap_err().0.contains("no skip()"));
        assert!(plan_answer("stop(\"Standing\")\nstart(\"Sitting\")")
            .unwrap_err()
            .0
            .contains("2 commands"));
        assert!(plan_answer("restart(\"x\")").is_err());
        assert!(plan_answer("start(\"x\"").is_err());
    }

    #[test]
    fn roles_read_the_paper_format() {
        let objs = ["cloth1", "washing machine1", "switch1"];
        let r = roles("    target: <cloth1>\n    at: <washing machine1>\n", &objs).unwrap();
        assert_eq!(
            r,
            Roles {
                target: Some("cloth1".into()),
                by: vec![],
                at: vec!["washing machine1".into()]
            }
        );
        let r = roles("- **Target**: <Cloth1>\n- by: [<switch1>]\n- at: []", &objs).unwrap();
        assert_eq!(
            (r.target.as_deref(), r.by.len(), r.at.len()),
            (Some("cloth1"), 1, 0)
        );
        assert_eq!(roles("target: none", &objs).unwrap().target, None);
        assert!(roles("by: <switch1>", &objs)
            .unwrap_err()
            .0
            .contains("'target:'"));
        assert!(roles("target: <sofa9>", &objs)
            .unwrap_err()
            .0
            .contains("sofa9"));
        assert!(roles("target: [<cloth1>, <switch1>]", &objs).is_err());
        assert!(roles("target: <cloth1>\ntarget: <switch1>", &objs)
            .unwrap_err()
            .0
            .contains("twice"));
    }

    #[test]
    fn details_read_the_paper_format() {
        let d = details("- Motion Caption: A person sits.\n- Interaction Type: contact\n- Key Joints: [\"left_hand\"]\n- Use Inverse Kinematic: true").unwrap();
        assert_eq!(
            d,
            Details {
                caption: "A person sits".into(),
                interaction: InteractionKind::Contact,
                key_joints: vec![KeyJoint::LeftHand],
                use_ik: true
            }
        );
        let d = details("Caption: A person watches.\nInteraction Type: long-range\nKey Joints: []\nUse Inverse Kinematic: false").unwrap();
        assert_eq!(
            (d.interaction, d.key_joints.len()),
            (InteractionKind::Distal, 0)
        );
        let base = "Motion Caption: x\n";
        assert!(details(&format!(
            "{base}Interaction Type: hugging\nKey Joints: []\nUse Inverse Kinematic: no"
        ))
        .is_err());
        assert!(details(&format!(
            "{base}Interaction Type: contact\nKey Joints: [left_knee]\nUse Inverse Kinematic: no"
        ))
        .is_err());
        let three = format!("{base}Interaction Type: contact\nKey Joints: [pelvis, left_hand, right_hand]\nUse Inverse Kinematic: true");
        assert!(details(&three).unwrap_err().0.contains("at most two"));
        assert!(details(&format!(
            "{base}Interaction Type: contact\nKey Joints: [head]"
        ))
        .unwrap_err()
        .0
        .contains("inverse"));
        assert!(details(
            "Interaction Type: contact\nKey Joints: [head]\nUse Inverse Kinematic: no"
        )
        .unwrap_err()
        .0
        .contains("caption"));
    }

    #[test]
    fn joint_targets_read_both_forms() {
        let j = full_target(
            "- Target Point: air outlet\n- Label: 12\n- Direction: down\n- Distance: 0.2 m",
        )
        .unwrap();
        assert_eq!(
            (j.point.as_str(), j.cell.number(), j.direction, j.distance),
            ("air outlet", 12, JointDirection::Down, 0.2)
        );
        let j =
            full_target("Target Point: top\nLabel: 64\nDirection: into the image\nDistance: 20 cm")
                .unwrap();
        assert_eq!(j.direction, JointDirection::IntoImage);
        let j = full_target(
            "Target Point: top\nLabel: 1\nDirection: towards the object centre\nDistance: 0",
        )
        .unwrap();
        assert_eq!(j.direction, JointDirection::TowardsCenter);
        assert!(
            full_target("Target Point: top\nLabel: 65\nDirection: up\nDistance: 0")
                .unwrap_err()
                .0
                .contains("65")
        );
        assert!(
            full_target("Target Point: top\nLabel: 3\nDirection: sideways\nDistance: 0").is_err()
        );
        assert!(full_target("Target Point: top\nLabel: 3\nDirection: up\nDistance: far").is_err());
        assert!(full_target("Target Point: top\nLabel: 3\nDirection: up")
            .unwrap_err()
            .0
            .contains("distance"));
        let s = surface_target("- Target Point: seat cushion\n- Label: 30\n- Force: yes").unwrap();
        assert_eq!(
            (s.point.as_str(), s.cell.number(), s.force),
            ("seat cushion", 30, true)
        );
        assert!(surface_target("- Target Point: seat\n- Label: 30\n- Force: maybe").is_err());
    }
}

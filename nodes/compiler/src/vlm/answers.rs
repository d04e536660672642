//! The stages' answer formats (paper C.2 prompt boxes), read strictly into the compiler's
//! typed answers; a violation is a [`FormatError`] whose reason says what was expected.

use crate::backend::{InteractionKind, KeyJoint, PlanAnswer, Roles};
use bibo_core::labels::{GridLabel, JointDirection, GRID_SIDE};
use bibo_vlm::answer::{
    degrees, list, meters, number_in, pixel, unquote, yes_no, Fields, FormatError,
};

/// Farthest a key joint may be from its target point, m.
pub const MAX_JOINT_DISTANCE_M: f64 = 2.0;

/// Exactly one `skip()`, `start("...")` or `stop("...")` (`end(...)` reads as stop).
pub fn plan_answer(text: &str) -> Result<PlanAnswer, FormatError> {
    // ASCII lower-casing keeps every byte offset of `text` valid (full Unicode lower-casing
    // does not: 'İ' grows from 2 to 3 bytes).
    let lower = text.to_ascii_lowercase();
    let closes: Vec<usize> = text.match_indices(')').map(|(i, _)| i).collect();
    // Only the first command is kept: any other makes the answer wrong, and keeping them
    // all made a long answer of repeated "stop('" cost memory quadratic in its length.
    let mut found: Option<(&str, String)> = None;
    let mut count = 0;
    for word in ["skip(", "start(", "stop(", "end("] {
        for (i, _) in lower.match_indices(word) {
            if i > 0 && lower.as_bytes()[i - 1].is_ascii_alphanumeric() {
                continue; // "restart(", "append(" ...
            }
            let open = i + word.len();
            let close = closes
                .get(closes.partition_point(|&c| c < open))
                .copied()
                .ok_or_else(|| {
                    FormatError::new(format!("'{}' has no closing ')'", &text[i..open]))
                })?;
            count += 1;
            if found.is_none() {
                let arg = text[open..close]
                    .trim()
                    .trim_matches(['"', '\'', '`'])
                    .trim();
                found = Some((word, arg.to_string()));
            }
        }
    }
    let (Some((word, arg)), 1) = (&found, count) else {
        return Err(FormatError::new(match count {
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

/// Where an answer puts its point in the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spot {
    /// A grid label (the view had the grid): a `Label:` line.
    Cell(GridLabel),
    /// A pixel of the view without a grid, x from the left and y from the top: a `Pixel:`
    /// line.
    Pixel([f64; 2]),
}

impl std::fmt::Display for Spot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Spot::Cell(cell) => write!(f, "label {cell}"),
            Spot::Pixel([x, y]) => write!(f, "pixel ({x:.0}, {y:.0})"),
        }
    }
}

/// How the point is to be given: a grid label, or a pixel of an image of this size
/// (width, height) when the view has no grid.
pub type SpotForm = Option<(u32, u32)>;

/// A key joint's full target: point, spot in the picture, direction and distance.
#[derive(Debug, Clone, PartialEq)]
pub struct FullTarget {
    /// The part of the object, in words.
    pub point: String,
    /// The grid cell or pixel.
    pub spot: Spot,
    /// The joint's direction from the point.
    pub direction: JointDirection,
    /// Metres from the point.
    pub distance: f32,
}

/// `Target Point / Label (or Pixel) / Direction / Distance` lines.
pub fn full_target(text: &str, form: SpotForm) -> Result<FullTarget, FormatError> {
    let f = Fields::parse(text)?;
    let point = target_point(&f)?;
    let spot = spot(&f, form)?;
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
        spot,
        direction,
        distance,
    })
}

/// A contact target: point, spot in the picture and whether to press.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceTarget {
    /// The part of the object, in words.
    pub point: String,
    /// The grid cell or pixel.
    pub spot: Spot,
    /// Press on the object.
    pub force: bool,
}

/// `Target Point / Label (or Pixel) / Force` lines.
pub fn surface_target(text: &str, form: SpotForm) -> Result<SurfaceTarget, FormatError> {
    let f = Fields::parse(text)?;
    Ok(SurfaceTarget {
        point: target_point(&f)?,
        spot: spot(&f, form)?,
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

fn spot(f: &Fields, form: SpotForm) -> Result<Spot, FormatError> {
    match form {
        Some(size) => Ok(Spot::Pixel(pixel(f.required(&["pixel"])?, size, "pixel")?)),
        None => {
            let cells = u32::from(GRID_SIDE) * u32::from(GRID_SIDE);
            let n = number_in(f.required(&["label"])?, 1..=cells, "label")?;
            Ok(Spot::Cell(GridLabel::new(n as u8).expect("checked range")))
        }
    }
}

/// The stand pose without image labels: a pixel of the bird's-eye map and a facing angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandPixel {
    /// The map pixel, x from the left and y from the top.
    pub pixel: [f64; 2],
    /// The facing on the map, radians counter-clockwise from the image's right.
    pub facing: f64,
}

/// `Position / Facing` lines, the position a pixel of a map of `size` (width, height).
pub fn stand_pixel(text: &str, size: (u32, u32)) -> Result<StandPixel, FormatError> {
    let f = Fields::parse(text)?;
    Ok(StandPixel {
        pixel: pixel(f.required(&["position"])?, size, "position")?,
        facing: degrees(f.required(&["facing"])?, "facing")?,
    })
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
    fn regression_plan_answer_non_ascii_and_repeated_commands() {
        // Found by the vlm_answer fuzzer: Unicode lower-casing moved the byte offsets
        // ('İ' and 'ẞ' change length), so slicing the answer panicked.
        assert!(plan_answer("İ stop(").is_err());
        assert!(plan_answer("ẞstart(").is_err());
        assert_eq!(
            plan_answer("İẞ: START(\"Sitting on sofa1.\")"),
            Ok(PlanAnswer::Start("Sitting on sofa1.".into()))
        );
        // A 230 KB answer of repeated "stop('" kept every command's text: gigabytes.
        let long = format!("{})", "stop('".repeat(40_000));
        let err = plan_answer(&long).unwrap_err().0;
        assert!(err.contains("40000 commands"), "{err}");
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
            None,
        )
        .unwrap();
        assert_eq!(
            (j.point.as_str(), j.spot, j.direction, j.distance),
            (
                "air outlet",
                Spot::Cell(GridLabel::new(12).unwrap()),
                JointDirection::Down,
                0.2
            )
        );
        let j = full_target(
            "Target Point: top\nLabel: 64\nDirection: into the image\nDistance: 20 cm",
            None,
        )
        .unwrap();
        assert_eq!(j.direction, JointDirection::IntoImage);
        let j = full_target(
            "Target Point: top\nLabel: 1\nDirection: towards the object centre\nDistance: 0",
            None,
        )
        .unwrap();
        assert_eq!(j.direction, JointDirection::TowardsCenter);
        assert!(full_target(
            "Target Point: top\nLabel: 65\nDirection: up\nDistance: 0",
            None
        )
        .unwrap_err()
        .0
        .contains("65"));
        assert!(full_target(
            "Target Point: top\nLabel: 3\nDirection: sideways\nDistance: 0",
            None
        )
        .is_err());
        assert!(full_target(
            "Target Point: top\nLabel: 3\nDirection: up\nDistance: far",
            None
        )
        .is_err());
        assert!(
            full_target("Target Point: top\nLabel: 3\nDirection: up", None)
                .unwrap_err()
                .0
                .contains("distance")
        );
        let s = surface_target(
            "- Target Point: seat cushion\n- Label: 30\n- Force: yes",
            None,
        )
        .unwrap();
        assert_eq!(
            (s.point.as_str(), s.spot, s.force),
            (
                "seat cushion",
                Spot::Cell(GridLabel::new(30).unwrap()),
                true
            )
        );
        assert!(surface_target("- Target Point: seat\n- Label: 30\n- Force: maybe", None).is_err());
    }

    #[test]
    fn without_a_grid_points_are_pixels_and_the_stand_pose_an_angle() {
        let size = Some((512, 384));
        let j = full_target(
            "- Target Point: handle\n- Pixel: 200, 150\n- Direction: up\n- Distance: 0.1 m",
            size,
        )
        .unwrap();
        assert_eq!(j.spot, Spot::Pixel([200.0, 150.0]));
        // A label where a pixel is asked for names the missing line.
        let e =
            surface_target("- Target Point: seat\n- Label: 30\n- Force: yes", size).unwrap_err();
        assert!(e.0.contains("pixel"), "{e}");
        let e = surface_target("- Target Point: seat\n- Pixel: 600, 30\n- Force: yes", size)
            .unwrap_err();
        assert!(e.0.contains("512x384"), "{e}");
        let p = stand_pixel("- Position: (30, 40)\n- Facing: 90 degrees", (512, 384)).unwrap();
        assert_eq!(p.pixel, [30.0, 40.0]);
        assert!((p.facing - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(stand_pixel("- Position: 30, 40", (512, 384))
            .unwrap_err()
            .0
            .contains("facing"));
    }
}

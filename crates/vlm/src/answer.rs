//! Strict parsers for the stages' answer formats. A violation is a [`FormatError`] whose
//! reason says what was expected, so the caller can roll back and ask again.

use std::fmt;

/// An answer that does not follow its stage's format.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct FormatError(pub String);

fn bad<T>(reason: impl Into<String>) -> Result<T, FormatError> {
    Err(FormatError(reason.into()))
}

/// The marker index between `>>>` and `<<<`; it must be one of `valid`. Repeating the same
/// index is fine, two different indices are not.
pub fn marker(text: &str, valid: &[u32]) -> Result<u32, FormatError> {
    let mut found: Option<u32> = None;
    let mut rest = text;
    while let Some(open) = rest.find(">>>") {
        let after = rest[open + 3..].trim_start_matches('>');
        let Some(close) = after.find("<<<") else {
            return bad("a '>>>' has no closing '<<<'");
        };
        let inner = after[..close].trim();
        let index: u32 = inner
            .parse()
            .or_else(|_| bad(format!("'>>>{inner}<<<' does not enclose a single marker number")))?;
        match found {
            Some(prev) if prev != index => return bad(format!("two different markers given: {prev} and {index}")),
            _ => found = Some(index),
        }
        rest = &after[close + 3..];
    }
    let index = found.ok_or_else(|| FormatError("no marker number enclosed in >>> and <<<".into()))?;
    if !valid.contains(&index) {
        return bad(format!("marker {index} is not one of the markers shown {valid:?}"));
    }
    Ok(index)
}

/// `Key: value` lines of an answer, keys lower-cased with `_`/`-` read as spaces; list
/// bullets, markdown emphasis and code fences are ignored. A repeated key is an error.
fn fields(text: &str) -> Result<Vec<(String, String)>, FormatError> {
    let mut out: Vec<(String, String)> = Vec::new();
    for line in text.lines() {
        let line = line.trim().trim_start_matches(['-', '*', '•', ' ']).replace("**", "");
        let Some((key, value)) = line.split_once(':') else { continue };
        let key = key.trim().to_lowercase().replace(['_', '-'], " ");
        if key.is_empty() || key.starts_with("```") {
            continue;
        }
        if out.iter().any(|(k, _)| *k == key) {
            return bad(format!("'{key}' is given twice"));
        }
        out.push((key, value.trim().to_string()));
    }
    Ok(out)
}

fn field<'a>(fields: &'a [(String, String)], key: &str) -> Option<&'a str> {
    fields.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn required<'a>(fields: &'a [(String, String)], key: &str) -> Result<&'a str, FormatError> {
    field(fields, key).ok_or_else(|| FormatError(format!("the '{key}:' line is missing")))
}

/// The items of `[a, b]`, `<a>, <b>`, `"a"` or `a`, with brackets, quotes and `< >` removed;
/// `none` and `[]` are empty.
fn list(value: &str) -> Vec<String> {
    let inner = value.trim().trim_start_matches('[').trim_end_matches(']');
    inner
        .split(',')
        .map(|s| s.trim().trim_matches(['"', '\'', '`', '<', '>', ' ']).trim().to_string())
        .filter(|s| !s.is_empty() && !s.eq_ignore_ascii_case("none"))
        .collect()
}

/// The objects an interaction involves, by role (paper C.2: target, by = tools, at = anchors).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Roles {
    /// The object the interaction aims at.
    pub target: String,
    /// Tools used.
    pub by: Vec<String>,
    /// Objects the interaction happens at.
    pub at: Vec<String>,
}

/// Parses `target:/by:/at:` lines; every name must be one of `objects` (compared without
/// case; the listed spelling is returned).
pub fn roles(text: &str, objects: &[&str]) -> Result<Roles, FormatError> {
    let f = fields(text)?;
    let known = |name: &str| -> Result<String, FormatError> {
        objects
            .iter()
            .find(|o| o.eq_ignore_ascii_case(name))
            .map(|o| o.to_string())
            .ok_or_else(|| FormatError(format!("'{name}' is not one of the objects {objects:?}")))
    };
    let targets = list(required(&f, "target")?);
    let [target] = targets.as_slice() else {
        return bad(format!("'target:' must name exactly one object, got {targets:?}"));
    };
    let names = |key| -> Result<Vec<String>, FormatError> {
        field(&f, key).map(list).unwrap_or_default().iter().map(|n| known(n)).collect()
    };
    Ok(Roles { target: known(target)?, by: names("by")?, at: names("at")? })
}

/// How the agent relates to the target (paper C.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InteractionType {
    /// Touches the target (sit, touch).
    Contact,
    /// Near the target without touching (hand dryer).
    NonContact,
    /// From a distance (watch TV).
    Distal,
    /// Moves the object (carry).
    Manipulation,
}

/// A joint the VLM may name as key joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KeyJoint {
    /// Pelvis (driven by location and facing).
    Pelvis,
    /// Left foot.
    LeftFoot,
    /// Right foot.
    RightFoot,
    /// Left hand (wrist).
    LeftHand,
    /// Right hand (wrist).
    RightHand,
    /// Head.
    Head,
}

impl KeyJoint {
    /// All, in prompt order.
    pub const ALL: [KeyJoint; 6] = [
        KeyJoint::Pelvis,
        KeyJoint::LeftFoot,
        KeyJoint::RightFoot,
        KeyJoint::LeftHand,
        KeyJoint::RightHand,
        KeyJoint::Head,
    ];

    /// The name used in prompts.
    pub fn name(self) -> &'static str {
        match self {
            KeyJoint::Pelvis => "pelvis",
            KeyJoint::LeftFoot => "left_foot",
            KeyJoint::RightFoot => "right_foot",
            KeyJoint::LeftHand => "left_hand",
            KeyJoint::RightHand => "right_hand",
            KeyJoint::Head => "head",
        }
    }
}

impl fmt::Display for KeyJoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The interaction details of an action.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Details {
    /// Contact, non-contact, distal or manipulation.
    pub interaction: InteractionType,
    /// At most two joints, in the order given.
    pub key_joints: Vec<KeyJoint>,
    /// Whether IK refines the hands.
    pub use_ik: bool,
}

/// Parses the `Interaction Type / Key Joints / Use Inverse Kinematic` lines.
pub fn details(text: &str) -> Result<Details, FormatError> {
    let f = fields(text)?;
    let kind = required(&f, "interaction type")?.trim_matches(['"', '\'', '`', '.']).to_lowercase();
    let interaction = match kind.replace(['_', ' '], "-").as_str() {
        "contact" => InteractionType::Contact,
        "non-contact" | "noncontact" => InteractionType::NonContact,
        "distal" | "long-range" => InteractionType::Distal,
        "manipulation" | "manipulate" => InteractionType::Manipulation,
        _ => return bad(format!("interaction type '{kind}' is not one of contact, non-contact, distal, manipulation")),
    };
    let mut key_joints = Vec::new();
    for name in list(required(&f, "key joints")?) {
        let norm = name.to_lowercase().replace([' ', '-'], "_");
        let joint = KeyJoint::ALL
            .into_iter()
            .find(|j| j.name() == norm)
            .ok_or_else(|| FormatError(format!("'{name}' is not a key joint (pelvis, left_foot, right_foot, left_hand, right_hand, head)")))?;
        if !key_joints.contains(&joint) {
            key_joints.push(joint);
        }
    }
    if key_joints.len() > 2 {
        return bad(format!("{} key joints given, at most two are allowed", key_joints.len()));
    }
    let ik = required(&f, "use inverse kinematic")
        .or_else(|_| required(&f, "use inverse kinematics"))?
        .trim_matches(['"', '\'', '`', '.'])
        .to_lowercase();
    let use_ik = match ik.as_str() {
        "true" | "yes" => true,
        "false" | "no" => false,
        _ => return bad(format!("'use inverse kinematic' must be true or false, got '{ik}'")),
    };
    Ok(Details { interaction, key_joints, use_ik })
}

/// The next-action decision.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Command {
    /// Keep going.
    Skip,
    /// Begin the action with this caption.
    Start(String),
    /// End the action with this caption.
    Stop(String),
}

/// Parses exactly one `skip()`, `start("...")` or `stop("...")` (`end(...)` reads as stop).
pub fn command(text: &str) -> Result<Command, FormatError> {
    let lower = text.to_lowercase();
    let mut found = Vec::new();
    for (word, kind) in [("skip(", 0), ("start(", 1), ("stop(", 2), ("end(", 2)] {
        let mut from = 0;
        while let Some(i) = lower[from..].find(word).map(|i| i + from) {
            let starts_word = i == 0 || !lower.as_bytes()[i - 1].is_ascii_alphanumeric();
            if starts_word {
                let open = i + word.len();
                let Some(close) = text[open..].rfind(')').map(|c| c + open) else {
                    return bad(format!("'{}' has no closing ')'", &text[i..open]));
                };
                found.push((kind, i, text[open..close].trim().trim_matches(['"', '\'', '`']).trim().to_string()));
            }
            from = i + word.len();
        }
    }
    found.sort_by_key(|f| f.1);
    found.dedup_by_key(|f| f.1);
    let [(kind, _, arg)] = found.as_slice() else {
        return match found.len() {
            0 => bad("no skip(), start(\"...\") or stop(\"...\") command"),
            n => bad(format!("{n} commands given, exactly one is allowed")),
        };
    };
    match (kind, arg.is_empty()) {
        (0, true) => Ok(Command::Skip),
        (0, false) => bad("skip() takes no action"),
        (_, true) => bad("start() and stop() need the action in quotes"),
        (1, false) => Ok(Command::Start(arg.clone())),
        _ => Ok(Command::Stop(arg.clone())),
    }
}

/// Splits refined instructions into sentences (one per line or per full stop); list
/// numbers and bullets are dropped. At least one is required.
pub fn instructions(text: &str) -> Result<Vec<String>, FormatError> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.trim().trim_start_matches(['-', '*', '•']).trim();
        let line = match line.split_once(['.', ')']) {
            Some((n, rest)) if !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()) => rest,
            _ => line,
        };
        let mut start = 0;
        let chars: Vec<(usize, char)> = line.char_indices().collect();
        for (k, &(i, c)) in chars.iter().enumerate() {
            let next = chars.get(k + 1).map(|&(_, n)| n);
            let ends = matches!(c, '!' | '?' | ';') || (c == '.' && next.is_none_or(char::is_whitespace));
            if ends {
                out.push(line[start..i].trim().to_string());
                start = i + c.len_utf8();
            }
        }
        out.push(line[start..].trim().to_string());
    }
    out.retain(|s| !s.is_empty() && !s.ends_with(':'));
    if out.is_empty() {
        return bad("no instruction given");
    }
    Ok(out)
}

/// A key joint's direction from its target point (paper 3.2's fixed list).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointDirection {
    /// World up.
    Up,
    /// World down.
    Down,
    /// Left in the image.
    Left,
    /// Right in the image.
    Right,
    /// Away from the camera.
    IntoImage,
    /// Towards the camera.
    OutOfImage,
    /// Towards the object's centre.
    TowardCenter,
    /// Along the surface normal at the point.
    SurfaceNormal,
}

impl JointDirection {
    fn parse(value: &str) -> Result<Self, FormatError> {
        let v = value.trim().trim_matches(['"', '\'', '`', '.']).to_lowercase().replace("towards", "toward").replace("centre", "center");
        let v = v.strip_prefix("directed ").unwrap_or(&v);
        Ok(match v {
            "up" => Self::Up,
            "down" => Self::Down,
            "left" => Self::Left,
            "right" => Self::Right,
            "into the image" | "forward" => Self::IntoImage,
            "out of the image" | "backward" => Self::OutOfImage,
            "toward the object center" | "toward the center" => Self::TowardCenter,
            "along the surface normal" | "surface normal" => Self::SurfaceNormal,
            _ => return bad(format!("direction '{value}' is not one of the listed directions")),
        })
    }
}

/// A grid label: a number in 1..=64.
fn grid_label(value: &str) -> Result<u32, FormatError> {
    let v = value.trim().trim_matches(['"', '\'', '`', '.', '#', '>', '<', ' ']);
    match v.parse::<u32>() {
        Ok(n @ 1..=64) => Ok(n),
        _ => bad(format!("label '{value}' is not a grid number from 1 to 64")),
    }
}

/// A key joint's target relative to a labelled point of the object.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTarget {
    /// What the point is (e.g. "air outlet").
    pub point: String,
    /// The grid label at the point.
    pub label: u32,
    /// The joint's direction from the point.
    pub direction: JointDirection,
    /// Metres from the point.
    pub distance_m: f64,
}

/// Parses the `Target Point / Label / Direction / Distance` lines.
pub fn joint_target(text: &str) -> Result<JointTarget, FormatError> {
    let f = fields(text)?;
    let point = required(&f, "target point")?.trim_matches(['"', '\'']).to_string();
    if point.is_empty() {
        return bad("'target point:' is empty");
    }
    let label = grid_label(required(&f, "label")?)?;
    let direction = JointDirection::parse(required(&f, "direction")?)?;
    let distance_m = distance(required(&f, "distance")?)?;
    Ok(JointTarget { point, label, direction, distance_m })
}

/// A distance like `0.2 m`, `0.2m`, `0`, `20 cm`; 0 to 3 m.
fn distance(value: &str) -> Result<f64, FormatError> {
    let v = value.trim().trim_end_matches('.').to_lowercase();
    let (num, scale) = if let Some(n) = v.strip_suffix("cm") {
        (n, 0.01)
    } else {
        (v.trim_end_matches("meters").trim_end_matches("meter").trim_end_matches("metres").trim_end_matches('m'), 1.0)
    };
    match num.trim().parse::<f64>() {
        Ok(d) if d.is_finite() && (0.0..=3.0).contains(&(d * scale)) => Ok(d * scale),
        _ => bad(format!("distance '{value}' is not a number of meters between 0 and 3")),
    }
}

/// A contact point on the object and whether the joint presses on it.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ContactPoint {
    /// What the point is.
    pub point: String,
    /// The grid label at the point.
    pub label: u32,
    /// True: target inside the object (press); false: on the surface.
    pub force: bool,
}

/// Parses the `Target Point / Label / Force` lines.
pub fn contact_point(text: &str) -> Result<ContactPoint, FormatError> {
    let f = fields(text)?;
    let point = required(&f, "target point")?.trim_matches(['"', '\'']).to_string();
    if point.is_empty() {
        return bad("'target point:' is empty");
    }
    let label = grid_label(required(&f, "label")?)?;
    let force = match required(&f, "force")?.trim_matches(['"', '\'', '`', '.']).to_lowercase().as_str() {
        "yes" | "true" => true,
        "no" | "false" => false,
        other => return bad(format!("'force:' must be yes or no, got '{other}'")),
    };
    Ok(ContactPoint { point, label, force })
}

/// The most frequent item and its count; a tie goes to the item seen first. `None` when empty.
pub fn majority<T: PartialEq + Clone>(items: &[T]) -> Option<(T, usize)> {
    let mut best: Option<(usize, usize)> = None; // (index of first occurrence, count)
    for (i, item) in items.iter().enumerate() {
        if items[..i].contains(item) {
            continue;
        }
        let count = items.iter().filter(|x| *x == item).count();
        if best.is_none_or(|(_, c)| count > c) {
            best = Some((i, count));
        }
    }
    best.map(|(i, c)| (items[i].clone(), c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marker_is_strict() {
        assert_eq!(marker("I pick >>>3<<<.", &[1, 2, 3]), Ok(3));
        assert_eq!(marker(">>> 2 <<< ... so >>>2<<<", &[2]), Ok(2));
        assert!(marker("3", &[3]).unwrap_err().0.contains("no marker"));
        assert!(marker(">>>3<<< or >>>4<<<", &[3, 4]).unwrap_err().0.contains("two different"));
        assert!(marker(">>>9<<<", &[1, 2]).unwrap_err().0.contains("not one of"));
        assert!(marker(">>>front<<<", &[1]).is_err());
        assert!(marker(">>>3", &[3]).is_err());
    }

    #[test]
    fn roles_read_the_paper_format() {
        let objs = ["cloth1", "washing machine1", "switch1"];
        let r = roles("    target: <cloth1>\n    at: <washing machine1>\n", &objs).unwrap();
        assert_eq!(r, Roles { target: "cloth1".into(), by: vec![], at: vec!["washing machine1".into()] });
        let r = roles("- **Target**: <Cloth1>\n- by: [<switch1>]\n- at: []", &objs).unwrap();
        assert_eq!((r.target.as_str(), r.by.len(), r.at.len()), ("cloth1", 1, 0));
        assert!(roles("by: <switch1>", &objs).unwrap_err().0.contains("'target:'"));
        assert!(roles("target: <sofa9>", &objs).unwrap_err().0.contains("sofa9"));
        assert!(roles("target: [<cloth1>, <switch1>]", &objs).is_err());
        assert!(roles("target: <cloth1>\ntarget: <switch1>", &objs).unwrap_err().0.contains("twice"));
    }

    #[test]
    fn details_read_the_paper_format() {
        let d = details("- Interaction Type: contact\n- Key Joints: [\"left_hand\"]\n- Use Inverse Kinematic: true").unwrap();
        assert_eq!(d, Details { interaction: InteractionType::Contact, key_joints: vec![KeyJoint::LeftHand], use_ik: true });
        let d = details("Interaction Type: long-range\nKey Joints: []\nUse Inverse Kinematic: false").unwrap();
        assert_eq!((d.interaction, d.key_joints.len()), (InteractionType::Distal, 0));
        assert!(details("Interaction Type: hugging\nKey Joints: []\nUse Inverse Kinematic: no").is_err());
        assert!(details("Interaction Type: contact\nKey Joints: [left_knee]\nUse Inverse Kinematic: no").is_err());
        let three = "Interaction Type: contact\nKey Joints: [pelvis, left_hand, right_hand]\nUse Inverse Kinematic: true";
        assert!(details(three).unwrap_err().0.contains("at most two"));
        assert!(details("Interaction Type: contact\nKey Joints: [head]").unwrap_err().0.contains("inverse"));
    }

    #[test]
    fn commands_need_exactly_one() {
        assert_eq!(command("skip()"), Ok(Command::Skip));
        assert_eq!(command("start(\"Sitting on sofa1.\")"), Ok(Command::Start("Sitting on sofa1.".into())));
        assert_eq!(command("I will stop('Standing')"), Ok(Command::Stop("Standing".into())));
        assert_eq!(command("end(\"Standing\")"), Ok(Command::Stop("Standing".into())));
        assert!(command("start()").is_err());
        assert!(command("sit down").unwrap_err().0.contains("no skip()"));
        assert!(command("stop(\"Standing\")\nstart(\"Sitting\")").unwrap_err().0.contains("2 commands"));
        assert!(command("restart(\"x\")").is_err());
    }

    #[test]
    fn instructions_split_into_sentences() {
        let got = instructions("Jump. Sit on the sofa1. Walk 0.5 m forward.").unwrap();
        assert_eq!(got, ["Jump", "Sit on the sofa1", "Walk 0.5 m forward"]);
        let got = instructions("Clear instructions:\n1. Jump.\n2) Sit on the sofa1\n- Sleep on bed1.").unwrap();
        assert_eq!(got, ["Jump", "Sit on the sofa1", "Sleep on bed1"]);
        assert!(instructions("  \n").is_err());
    }

    #[test]
    fn joint_targets_and_contact_points() {
        let j = joint_target("- Target Point: air outlet\n- Label: 12\n- Direction: down\n- Distance: 0.2 m").unwrap();
        assert_eq!(j, JointTarget { point: "air outlet".into(), label: 12, direction: JointDirection::Down, distance_m: 0.2 });
        let j = joint_target("Target Point: top\nLabel: 64\nDirection: directed into the image\nDistance: 20 cm").unwrap();
        assert_eq!((j.direction, j.distance_m), (JointDirection::IntoImage, 0.2));
        assert!(joint_target("Target Point: top\nLabel: 65\nDirection: up\nDistance: 0").unwrap_err().0.contains("65"));
        assert!(joint_target("Target Point: top\nLabel: 3\nDirection: sideways\nDistance: 0").is_err());
        assert!(joint_target("Target Point: top\nLabel: 3\nDirection: up\nDistance: far").is_err());
        assert!(joint_target("Target Point: top\nLabel: 3\nDirection: up").unwrap_err().0.contains("distance"));
        let c = contact_point("- Target Point: seat cushion\n- Label: 30\n- Force: yes").unwrap();
        assert_eq!(c, ContactPoint { point: "seat cushion".into(), label: 30, force: true });
        assert!(contact_point("- Target Point: seat\n- Label: 30\n- Force: maybe").is_err());
    }

    #[test]
    fn majority_takes_the_most_frequent_first_on_ties() {
        assert_eq!(majority(&[2, 1, 2, 3, 1, 2]), Some((2, 3)));
        assert_eq!(majority(&[4, 5, 5, 4]), Some((4, 2)));
        assert_eq!(majority::<u8>(&[]), None);
    }
}

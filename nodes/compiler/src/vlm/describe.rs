//! The texts that fill the prompts' placeholders: the scene's object list, the agent's
//! status, captions with their objects marked, and what each label means.

use crate::backend::{ActionReport, AgentSnapshot, InteractionKind, Progress};
use bibo_core::labels::{DirectionLabel, FacingLabel};
use bibo_core::scene::Scene;
use bibo_render::object_number;

/// One line per object, numbered as in every image: `- 3: sofa1 (2.1, 0.4), containing [pillow1]`.
pub fn objects(scene: &Scene) -> String {
    scene
        .objects
        .iter()
        .map(|o| {
            let n = object_number(scene, o.id).unwrap_or(0);
            let [x, y, _] = o.placement.position;
            let children: Vec<&str> = scene
                .objects
                .iter()
                .filter(|c| c.parent == Some(o.id))
                .map(|c| c.name.as_str())
                .collect();
            let containing = if children.is_empty() {
                String::new()
            } else {
                format!(", containing [{}]", children.join(", "))
            };
            format!("- {n}: {} ({x:.1}, {y:.1}){containing}", o.name)
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The refined instructions as a numbered list.
pub fn numbered(lines: &[String]) -> String {
    lines
        .iter()
        .enumerate()
        .map(|(i, l)| format!("{}. {l}", i + 1))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `(x, y)` in metres.
pub fn position(agent: &AgentSnapshot) -> String {
    format!("({:.1}, {:.1})", agent.position[0], agent.position[1])
}

/// The finished, then the current actions as `[("Sitting on sofa1.", 3.0s, executing), ...]`.
pub fn actions(finished: &[ActionReport], agent: &AgentSnapshot) -> String {
    let items: Vec<String> = finished
        .iter()
        .chain(&agent.actions)
        .map(|a| {
            let progress = match a.progress {
                Progress::Pending => "pending".to_string(),
                Progress::Executing => "executing".to_string(),
                Progress::Done => "done".to_string(),
                Progress::Failed if a.reason.is_empty() => "failed".to_string(),
                Progress::Failed => format!("failed: {}", a.reason),
            };
            format!("(\"{}\", {:.1}s, {progress})", a.action, a.elapsed_s)
        })
        .collect();
    format!("[{}]", items.join(", "))
}

/// What the agent holds: `{book1}` or `{nothing}`.
pub fn holding(agent: &AgentSnapshot) -> String {
    if agent.held.is_empty() {
        "{nothing}".into()
    } else {
        format!("{{{}}}", agent.held.join(", "))
    }
}

/// The agent's state for the details prompt ("holding nothing", "holding book1 and sitting ...").
pub fn state(agent: &AgentSnapshot) -> String {
    let held = if agent.held.is_empty() {
        "holding nothing".to_string()
    } else {
        format!("holding {}", agent.held.join(" and "))
    };
    let doing: Vec<&str> = agent
        .actions
        .iter()
        .filter(|a| matches!(a.progress, Progress::Pending | Progress::Executing))
        .map(|a| a.action.trim_end_matches('.'))
        .collect();
    if doing.is_empty() {
        held
    } else {
        format!("{held}, and you are {}", doing.join(" and ").to_lowercase())
    }
}

/// `text` with every scene object name written `<name>` (longest names first, whole words,
/// case ignored), and the names found in order of appearance.
pub fn mark_objects(text: &str, scene: &Scene) -> (String, Vec<String>) {
    let mut names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    names.sort_by_key(|n| std::cmp::Reverse(n.len()));
    let lower = text.to_lowercase();
    let mut spans: Vec<(usize, usize, &str)> = Vec::new();
    for name in names {
        let needle = name.to_lowercase();
        for (i, _) in lower.match_indices(&needle) {
            let end = i + needle.len();
            let word_start = i == 0 || !lower.as_bytes()[i - 1].is_ascii_alphanumeric();
            let word_end = end == lower.len() || !lower.as_bytes()[end].is_ascii_alphanumeric();
            let overlaps = spans.iter().any(|&(s, e, _)| i < e && s < end);
            if word_start && word_end && !overlaps {
                spans.push((i, end, name));
            }
        }
    }
    spans.sort_by_key(|s| s.0);
    let mut out = String::new();
    let mut last = 0;
    for &(s, e, name) in &spans {
        out.push_str(&text[last..s]);
        out.push('<');
        out.push_str(name);
        out.push('>');
        last = e;
    }
    out.push_str(&text[last..]);
    (out, spans.into_iter().map(|s| s.2.to_string()).collect())
}

/// What a direction marker stands for in the prompt, by interaction type: non-distal
/// markers are the stand points themselves (paper C.2).
pub fn marker_meaning(interaction: InteractionKind) -> &'static str {
    match interaction {
        InteractionKind::Distal => "a direction away from",
        _ => "a place to stand right next to",
    }
}

/// Where the agent stands relative to the anchor, for the stand-pose prompt.
pub fn stand_where(interaction: InteractionKind) -> &'static str {
    match interaction {
        InteractionKind::Distal => "at a distance from",
        _ => "right next to",
    }
}

/// `- Label 1 is in front of the sofa1` per available direction label.
pub fn direction_labels(labels: &[DirectionLabel], anchor: &str) -> String {
    labels
        .iter()
        .map(|l| match l.side() {
            "front" => format!("- Label {l} is in front of the {anchor}"),
            "back" => format!("- Label {l} is behind the {anchor}"),
            side => format!("- Label {l} is at the {side} of the {anchor}"),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `- Label 1: 0.5 m` per (drawn label, distance from the anchor).
pub fn distance_labels(labels: &[(u32, f32)], anchor: &str) -> String {
    let mut out = format!("Their distance to the {anchor} is:");
    for (n, d) in labels {
        out.push_str(&format!("\n- Label {n}: {d:.1} m"));
    }
    out
}

/// `- Arrow 1: 0°, facing the tv1` per facing arrow; angles turn counter-clockwise (to
/// the left) from facing the anchor.
pub fn facing_labels(anchor: &str) -> String {
    FacingLabel::all()
        .map(|f| {
            let deg = f.degrees();
            let what = match deg {
                0 => format!("facing the {anchor}"),
                180 => format!("facing away from the {anchor}"),
                d if d < 180 => format!("turned {d}° to the left of facing the {anchor}"),
                d => format!("turned {}° to the right of facing the {anchor}", 360 - d),
            };
            format!("- Arrow {f}: {deg}°, {what}")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        let json = r#"{"name": "t", "room_type": "living_room", "floor": [[0,0],[4,0],[4,4],[0,4]], "wall_height": 2.6,
          "objects": [
            {"id": 7, "name": "table1", "category": "table", "placement": {"position": [1.0, 2.0, 0.0], "yaw": 0.0}, "size": [1,1,0.7], "parts": [], "dynamic": false, "parent": null},
            {"id": 9, "name": "lamp1", "category": "lamp", "placement": {"position": [1.0, 2.0, 0.7], "yaw": 0.0}, "size": [0.2,0.2,0.4], "parts": [], "dynamic": false, "parent": 7},
            {"id": 3, "name": "table", "category": "table", "placement": {"position": [3.0, 3.0, 0.0], "yaw": 0.0}, "size": [1,1,0.7], "parts": [], "dynamic": false, "parent": null}
          ]}"#;
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn objects_are_numbered_as_in_the_images_with_children() {
        let s = scene();
        assert_eq!(objects(&s), "- 1: table1 (1.0, 2.0), containing [lamp1]\n- 2: lamp1 (1.0, 2.0)\n- 3: table (3.0, 3.0)");
    }

    #[test]
    fn captions_mark_whole_object_names_longest_first() {
        let (marked, found) = mark_objects("Turning on lamp1 on Table1 near the table.", &scene());
        assert_eq!(marked, "Turning on <lamp1> on <table1> near the <table>.");
        assert_eq!(found, ["lamp1", "table1", "table"]);
    }

    #[test]
    fn agent_status_texts() {
        let agent = AgentSnapshot {
            position: [1.25, -0.5],
            held: vec!["book1".into()],
            actions: vec![ActionReport {
                action: "Sitting on sofa1.".into(),
                caption: "A person sits.".into(),
                progress: Progress::Executing,
                elapsed_s: 3.0,
                reason: String::new(),
            }],
            ..Default::default()
        };
        assert_eq!(position(&agent), "(1.2, -0.5)");
        assert_eq!(
            actions(&[], &agent),
            "[(\"Sitting on sofa1.\", 3.0s, executing)]"
        );
        let done = ActionReport {
            progress: Progress::Done,
            action: "Standing.".into(),
            ..agent.actions[0].clone()
        };
        assert!(actions(&[done], &agent).starts_with("[(\"Standing.\", 3.0s, done), (\"Sitting"));
        assert_eq!(holding(&agent), "{book1}");
        assert_eq!(state(&agent), "holding book1, and you are sitting on sofa1");
        assert_eq!(state(&AgentSnapshot::default()), "holding nothing");
    }

    #[test]
    fn label_texts() {
        let labels: Vec<DirectionLabel> = [1, 2, 5]
            .iter()
            .map(|&n| DirectionLabel::new(n).unwrap())
            .collect();
        assert_eq!(
            direction_labels(&labels, "sofa1"),
            "- Label 1 is in front of the sofa1\n- Label 2 is at the front-left of the sofa1\n- Label 5 is behind the sofa1"
        );
        let f = facing_labels("tv1");
        assert!(
            f.starts_with("- Arrow 1: 0°, facing the tv1\n- Arrow 2: 45°, turned 45° to the left"),
            "{f}"
        );
        assert!(
            f.contains("- Arrow 5: 180°, facing away from the tv1")
                && f.ends_with("turned 45° to the right of facing the tv1")
        );
    }
}

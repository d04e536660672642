//! The stage prompts (`prompts/<stage>.txt`): role sections with named placeholders; the
//! line `{images}` marks where a message's images go.
//!
//! File format: text before the first section header is a note for people and is not sent.
//! A header is a line `--- system ---`, `--- user ---` or `--- assistant ---`; the lines
//! after it, up to the next header, are that message (trimmed).

use crate::chat::{Conversation, Message, Part, PngImage, Role};
use crate::template::{self, TemplateError};
use std::collections::BTreeSet;
use std::path::Path;

/// The placeholder that stands for the message's images.
pub const IMAGES: &str = "images";

/// Every prompt the compiler asks, one file each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    /// Vague instruction → clear one-verb instructions.
    Refine,
    /// Opening of the multi-round next-action conversation.
    NextAction,
    /// One round of it: the agent's status.
    NextActionTurn,
    /// Explains a rejected command in the conversation (rule-based reflection).
    Reflection,
    /// Object roles: target / by / at.
    Roles,
    /// Interaction type, key joints, IK flag.
    Details,
    /// Direction marker around the anchor (anchor views).
    Direction,
    /// Distance marker along the chosen direction (bird's-eye map).
    Distance,
    /// Facing arrow (bird's-eye map).
    Facing,
    /// Key-joint target: grid label, direction, distance (grid view).
    JointTarget,
    /// Key-joint target for contact: grid label and whether to push (grid view).
    ContactPoint,
    /// Without image labels: stand pixel and facing angle (bird's-eye map, no markers).
    StandPose,
    /// Without image labels: key-joint target pixel, direction, distance (view, no grid).
    JointTargetPixel,
    /// Without image labels: contact pixel and whether to push (view, no grid).
    ContactPointPixel,
}

impl Stage {
    /// All stages.
    pub const ALL: [Stage; 14] = [
        Stage::Refine,
        Stage::NextAction,
        Stage::NextActionTurn,
        Stage::Reflection,
        Stage::Roles,
        Stage::Details,
        Stage::Direction,
        Stage::Distance,
        Stage::Facing,
        Stage::JointTarget,
        Stage::ContactPoint,
        Stage::StandPose,
        Stage::JointTargetPixel,
        Stage::ContactPointPixel,
    ];

    /// File stem and name in logs.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Refine => "refine",
            Stage::NextAction => "next_action",
            Stage::NextActionTurn => "next_action_turn",
            Stage::Reflection => "reflection",
            Stage::Roles => "roles",
            Stage::Details => "details",
            Stage::Direction => "direction",
            Stage::Distance => "distance",
            Stage::Facing => "facing",
            Stage::JointTarget => "joint_target",
            Stage::ContactPoint => "contact_point",
            Stage::StandPose => "stand_pose",
            Stage::JointTargetPixel => "joint_target_pixel",
            Stage::ContactPointPixel => "contact_point_pixel",
        }
    }

    /// The prompt shipped in the repository's `prompts/` (compiled in).
    fn shipped(self) -> &'static str {
        match self {
            Stage::Refine => include_str!("../../../prompts/refine.txt"),
            Stage::NextAction => include_str!("../../../prompts/next_action.txt"),
            Stage::NextActionTurn => include_str!("../../../prompts/next_action_turn.txt"),
            Stage::Reflection => include_str!("../../../prompts/reflection.txt"),
            Stage::Roles => include_str!("../../../prompts/roles.txt"),
            Stage::Details => include_str!("../../../prompts/details.txt"),
            Stage::Direction => include_str!("../../../prompts/direction.txt"),
            Stage::Distance => include_str!("../../../prompts/distance.txt"),
            Stage::Facing => include_str!("../../../prompts/facing.txt"),
            Stage::JointTarget => include_str!("../../../prompts/joint_target.txt"),
            Stage::ContactPoint => include_str!("../../../prompts/contact_point.txt"),
            Stage::StandPose => include_str!("../../../prompts/stand_pose.txt"),
            Stage::JointTargetPixel => include_str!("../../../prompts/joint_target_pixel.txt"),
            Stage::ContactPointPixel => include_str!("../../../prompts/contact_point_pixel.txt"),
        }
    }
}

/// A prompt file that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("prompt file {file}: {reason}")]
pub struct PromptError {
    /// The file.
    pub file: String,
    /// What is wrong.
    pub reason: String,
}

/// One stage's prompt: its messages as templates.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prompt {
    stage: Stage,
    sections: Vec<(Role, String)>,
}

impl Prompt {
    /// Parses prompt text (`file` names it in errors).
    pub fn parse(stage: Stage, text: &str, file: &str) -> Result<Self, PromptError> {
        let err = |reason: String| PromptError {
            file: file.to_string(),
            reason,
        };
        let mut sections: Vec<(Role, String)> = Vec::new();
        for line in text.lines() {
            let header = line
                .trim()
                .strip_prefix("---")
                .and_then(|l| l.strip_suffix("---"))
                .map(str::trim);
            let role = match header {
                Some("system") => Some(Role::System),
                Some("user") => Some(Role::User),
                Some("assistant") => Some(Role::Assistant),
                Some(other) => return Err(err(format!("unknown section '--- {other} ---'"))),
                None => None,
            };
            match (role, sections.last_mut()) {
                (Some(r), _) => sections.push((r, String::new())),
                (None, Some((_, body))) => {
                    body.push_str(line);
                    body.push('\n');
                }
                (None, None) => {} // the note for people
            }
        }
        for (_, body) in &mut sections {
            *body = body.trim().to_string();
        }
        if sections.is_empty() {
            return Err(err("no '--- system ---' / '--- user ---' section".into()));
        }
        if let Some((role, _)) = sections.iter().find(|(_, b)| b.is_empty()) {
            return Err(err(format!("empty '{}' section", role.as_str())));
        }
        Ok(Self { stage, sections })
    }

    /// The stage this prompt is for.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// Placeholders used in any section (`images` included).
    pub fn placeholders(&self) -> BTreeSet<&str> {
        self.sections
            .iter()
            .flat_map(|(_, b)| template::placeholders(b))
            .collect()
    }

    /// The messages with `values` filled in and `images` placed at `{images}` (in the first
    /// section that has it). Errors on a missing value, on a value the prompt does not use,
    /// and on images given to a prompt without `{images}`.
    pub fn render(
        &self,
        values: &[(&str, &str)],
        images: &[PngImage],
    ) -> Result<Vec<Message>, TemplateError> {
        let name = self.stage.name();
        let used = self.placeholders();
        if let Some((k, _)) = values.iter().find(|(k, _)| !used.contains(k)) {
            return Err(TemplateError::Unused {
                template: name.into(),
                placeholder: k.to_string(),
            });
        }
        if !images.is_empty() && !used.contains(IMAGES) {
            return Err(TemplateError::Unused {
                template: name.into(),
                placeholder: IMAGES.into(),
            });
        }
        let mut images_left = Some(images);
        let mut messages = Vec::new();
        for (role, body) in &self.sections {
            let mut parts = Vec::new();
            for chunk in split_at_images(body) {
                match chunk {
                    Some(text) => {
                        let text = template::fill_used(name, text, values)?;
                        let text = text.trim();
                        if !text.is_empty() {
                            parts.push(Part::Text(text.to_string()));
                        }
                    }
                    None => {
                        for img in images_left.take().unwrap_or_default() {
                            parts.push(Part::Image(img.clone()));
                        }
                    }
                }
            }
            messages.push(Message { role: *role, parts });
        }
        Ok(messages)
    }

    /// A conversation of just this prompt's messages.
    pub fn conversation(
        &self,
        values: &[(&str, &str)],
        images: &[PngImage],
    ) -> Result<Conversation, TemplateError> {
        Ok(Conversation {
            messages: self.render(values, images)?,
        })
    }
}

/// Text chunks (`Some`) and image slots (`None`) of a section, in order.
fn split_at_images(body: &str) -> Vec<Option<&str>> {
    let marker = "{images}";
    let mut out = Vec::new();
    let mut rest = body;
    while let Some(i) = rest.find(marker) {
        out.push(Some(&rest[..i]));
        out.push(None);
        rest = &rest[i + marker.len()..];
    }
    out.push(Some(rest));
    out
}

/// The prompts of every stage.
#[derive(Debug, Clone)]
pub struct Prompts {
    prompts: Vec<Prompt>,
}

impl Prompts {
    /// The prompts shipped with the project (compiled in, so a binary runs anywhere).
    pub fn shipped() -> Self {
        let prompts = Stage::ALL
            .iter()
            .map(|&s| {
                Prompt::parse(s, s.shipped(), &format!("prompts/{}.txt", s.name()))
                    .expect("shipped prompts parse (checked by tests)")
            })
            .collect();
        Self { prompts }
    }

    /// Prompts read from `dir/<stage>.txt`, falling back to the shipped one for a missing file.
    pub fn load_dir(dir: &Path) -> Result<Self, PromptError> {
        let prompts = Stage::ALL
            .iter()
            .map(|&s| {
                let path = dir.join(format!("{}.txt", s.name()));
                match std::fs::read_to_string(&path) {
                    Ok(text) => Prompt::parse(s, &text, &path.display().to_string()),
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                        Prompt::parse(s, s.shipped(), &format!("prompts/{}.txt", s.name()))
                    }
                    Err(e) => Err(PromptError {
                        file: path.display().to_string(),
                        reason: e.to_string(),
                    }),
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { prompts })
    }

    /// The prompt of `stage`.
    pub fn get(&self, stage: Stage) -> &Prompt {
        self.prompts
            .iter()
            .find(|p| p.stage == stage)
            .expect("every stage has a prompt")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chat::PNG_SIGNATURE;

    #[test]
    fn every_shipped_prompt_parses() {
        let p = Prompts::shipped();
        for s in Stage::ALL {
            assert_eq!(p.get(s).stage(), s);
        }
    }

    #[test]
    fn sections_and_images_are_placed() {
        let text =
            "note\n--- system ---\nYou are {who}.\n--- user ---\nLook:\n{images}\nAt {what}?\n";
        let p = Prompt::parse(Stage::Roles, text, "t.txt").unwrap();
        let img = PngImage::new("v", PNG_SIGNATURE.to_vec()).unwrap();
        let m = p
            .render(&[("who", "a robot"), ("what", "it")], &[img.clone(), img])
            .unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].joined_text(), "You are a robot.");
        assert_eq!(m[1].parts.len(), 4);
        assert_eq!(m[1].parts[0], Part::Text("Look:".into()));
        assert_eq!(m[1].parts[3], Part::Text("At it?".into()));
        let e = p.render(&[("who", "x")], &[]).unwrap_err();
        assert!(e.to_string().contains("{what}"), "{e}");
    }

    #[test]
    fn malformed_prompt_files_are_named() {
        let e = Prompt::parse(Stage::Roles, "--- sytem ---\nx\n", "p/roles.txt").unwrap_err();
        assert!(
            e.to_string().contains("p/roles.txt") && e.to_string().contains("sytem"),
            "{e}"
        );
        assert!(Prompt::parse(Stage::Roles, "just text", "f").is_err());
        assert!(Prompt::parse(Stage::Roles, "--- user ---\n\n--- assistant ---\nx", "f").is_err());
    }

    #[test]
    fn images_for_a_prompt_without_an_image_slot_are_an_error() {
        let p = Prompt::parse(Stage::Roles, "--- user ---\nhi", "f").unwrap();
        let img = PngImage::new("v", PNG_SIGNATURE.to_vec()).unwrap();
        assert!(p.render(&[], &[img]).is_err());
    }
}

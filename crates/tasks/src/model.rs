//! The task format of the paper: a prompt and a two-level mission, outer list sequential,
//! inner list simultaneous, each entry an object name and an interaction type.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The kinds of interaction a task can ask for. The paper's files use the five contact and
/// viewing types; `reach` (walking up to the target) is implied by each and may also be asked
/// for on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InteractionType {
    /// Come within 0.5 m of the target.
    Reach,
    /// Stand in front of the target, facing it.
    Watch,
    /// Sit on the target's seat.
    Sit,
    /// Lie on the target, face up.
    Sleep,
    /// Touch the target with a hand.
    Touch,
    /// Lift the target off the ground.
    Lift,
}

impl InteractionType {
    /// Every type, in a fixed order.
    pub const ALL: [InteractionType; 6] = [
        InteractionType::Reach,
        InteractionType::Watch,
        InteractionType::Sit,
        InteractionType::Sleep,
        InteractionType::Touch,
        InteractionType::Lift,
    ];

    /// The name used in task files.
    pub fn name(self) -> &'static str {
        match self {
            InteractionType::Reach => "reach",
            InteractionType::Watch => "watch",
            InteractionType::Sit => "sit",
            InteractionType::Sleep => "sleep",
            InteractionType::Touch => "touch",
            InteractionType::Lift => "lift",
        }
    }

    /// The type with this name, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }
}

impl fmt::Display for InteractionType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which hand a touch must use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Hand {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
}

/// One interaction objective.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interaction {
    /// Target name, `category[index][*]`.
    pub object: String,
    /// What to do with it.
    #[serde(rename = "type")]
    pub kind: InteractionType,
    /// For touches: the hand that must do it; either hand when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand: Option<Hand>,
}

/// A task: an instruction and what completing it means.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Task {
    /// The natural-language instruction.
    pub prompt: String,
    /// Sequential steps, each a set of simultaneous interactions.
    pub mission: Vec<Vec<Interaction>>,
}

/// Difficulty class of a task, by the paper's criteria.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskKind {
    /// One interaction.
    Single,
    /// Composite with fewer than 4 steps.
    Simple,
    /// Composite with 4–10 steps, dynamic object manipulation or user intent to infer.
    Medium,
    /// Composite with more than 10 steps or simultaneous interactions with several objects.
    Hard,
}

impl TaskKind {
    /// Every kind, in order of difficulty.
    pub const ALL: [TaskKind; 4] = [
        TaskKind::Single,
        TaskKind::Simple,
        TaskKind::Medium,
        TaskKind::Hard,
    ];

    /// The name used in task files.
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Single => "single",
            TaskKind::Simple => "simple",
            TaskKind::Medium => "medium",
            TaskKind::Hard => "hard",
        }
    }
}

/// A task as stored in a scene's task file: with an id and its difficulty.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TaskEntry {
    /// Unique id within the file, e.g. `sit-3`.
    pub id: String,
    /// Its difficulty.
    pub kind: TaskKind,
    /// The task itself.
    #[serde(flatten)]
    pub task: Task,
}

/// All tasks of one scene (`tasks.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TaskFile {
    /// Name of the scene the tasks are for.
    pub scene: String,
    /// The tasks.
    pub tasks: Vec<TaskEntry>,
}

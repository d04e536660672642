//! The offline planner's vocabulary: verb phrases and what they do, wishes that imply an
//! action ("too dark" → turn on a lamp), nouns for object categories, and the words that
//! carry no object.

use bibo_tasks::InteractionType::{self, Lift, Reach, Sit, Sleep, Touch, Watch};

/// Verb phrases and the interaction they ask for. Matched at word boundaries, longest first.
pub const VERBS: &[(&str, InteractionType)] = &[
    ("take a seat", Sit),
    ("have a seat", Sit),
    ("sit down", Sit),
    ("sitting", Sit),
    ("sit", Sit),
    ("be seated", Sit),
    ("lie down", Sleep),
    ("lying down", Sleep),
    ("lie", Sleep),
    ("sleeping", Sleep),
    ("sleep", Sleep),
    ("have a rest", Sit),
    ("take a rest", Sit),
    ("take a nap", Sleep),
    ("nap", Sleep),
    ("watching", Watch),
    ("watch", Watch),
    ("looking at", Watch),
    ("look at", Watch),
    ("admire", Watch),
    ("enjoy", Watch),
    ("see what is on", Watch),
    ("gaze at", Watch),
    ("view", Watch),
    ("touching", Touch),
    ("touch", Touch),
    ("put a hand on", Touch),
    ("place a hand on", Touch),
    ("turning on", Touch),
    ("turn on", Touch),
    ("switching on", Touch),
    ("switch on", Touch),
    ("turn off", Touch),
    ("switch off", Touch),
    ("grab", Touch),
    ("take a book", Touch),
    ("put the book back", Touch),
    ("put", Touch),
    ("press", Touch),
    ("tap", Touch),
    ("pat", Touch),
    ("lifting", Lift),
    ("lift", Lift),
    ("picking up", Lift),
    ("pick up", Lift),
    ("raise", Lift),
    ("walk over to", Reach),
    ("walk up to", Reach),
    ("walk to", Reach),
    ("walking to", Reach),
    ("go over to", Reach),
    ("go to", Reach),
    ("approach", Reach),
    ("come to", Reach),
    ("move to", Reach),
];

/// Wishes without an imperative verb, the interaction they imply and the category family
/// (see [`family`]) of its object.
pub const INTENTS: &[(&str, InteractionType, &str)] = &[
    ("too dark", Touch, "lamp"),
    ("make some light", Touch, "lamp"),
    ("more light", Touch, "lamp"),
    ("sleepy", Sleep, "bed"),
    ("tired", Sleep, "bed"),
    ("relax", Sit, "seat"),
];

/// Nouns that name a category family (beside every category's own name).
pub const NOUNS: &[(&str, &str)] = &[
    ("couch", "sofa"),
    ("television", "tv"),
    ("standing lamp", "floor lamp"),
    ("reading lamp", "desk lamp"),
    ("lamp", "lamp"),
    ("light", "lamp"),
    ("box", "storage box"),
    ("books", "book stack"),
    ("book", "book stack"),
    ("plant", "plant"),
    ("painting", "wall painting"),
    ("picture", "wall painting"),
    ("seat", "seat"),
    ("mug", "cup"),
    ("screen", "screen"),
];

/// Verb phrases that mean resting: sit on a seat, or lie down when the object is a bed
/// ("have a rest" → the sofa; "have a rest on the bed" → lie on it).
pub const REST_PHRASES: &[&str] = &["have a rest", "take a rest"];

/// The interaction a resting phrase asks for on an object of `category`.
pub fn rest_kind(category: &str) -> InteractionType {
    if category == "bed" {
        Sleep
    } else {
        Sit
    }
}

/// The categories a family means: a category itself, or one of the groups
/// lamp, seat, plant, screen.
pub fn family(name: &str, category: &str) -> bool {
    match name {
        "lamp" => category.ends_with("lamp"),
        "seat" => matches!(category, "sofa" | "armchair" | "chair" | "bed"),
        "plant" => category.ends_with("plant container"),
        "screen" => matches!(category, "tv" | "monitor"),
        _ => category == name,
    }
}

/// The family an interaction uses when the instruction names no object ("sit down", "have
/// a rest"); `None` where the object must be named.
pub fn default_family(kind: InteractionType) -> Option<&'static str> {
    match kind {
        Sit => Some("seat"),
        Sleep => Some("bed"),
        Watch => Some("screen"),
        Lift => Some("storage box"),
        Touch | Reach => None,
    }
}

/// Every category a generated scene may hold (bibo_scene's catalogue), so a named category
/// the scene lacks is recognised as such.
pub const KNOWN_CATEGORIES: &[&str] = &[
    "sofa",
    "armchair",
    "chair",
    "bed",
    "desk",
    "dining table",
    "coffee table",
    "side table",
    "nightstand",
    "tv stand",
    "tv",
    "monitor",
    "wall painting",
    "floor lamp",
    "desk lamp",
    "bookshelf",
    "book stack",
    "large plant container",
    "small plant container",
    "trinket",
    "cup",
    "storage box",
    "cabinet",
];

/// Words that name no object: articles, prepositions, adverbs and the like. An instruction
/// whose object phrase has other words names something the planner does not know.
pub const FILLER: &[&str] = &[
    "a",
    "an",
    "the",
    "some",
    "down",
    "for",
    "while",
    "on",
    "onto",
    "at",
    "to",
    "of",
    "from",
    "in",
    "into",
    "with",
    "up",
    "over",
    "back",
    "edge",
    "here",
    "there",
    "it",
    "please",
    "me",
    "you",
    "your",
    "my",
    "and",
    "then",
    "finally",
    "again",
    "now",
    "bit",
    "little",
    "moment",
    "minute",
    "off",
    "floor",
    "ground",
    "hand",
    "hands",
    "left",
    "right",
    "both",
    "by",
    "near",
    "next",
    "front",
    "top",
    "side",
    "few",
    "seconds",
    "just",
    "quickly",
    "slowly",
    "gently",
    "carefully",
    "what",
    "is",
    "be",
    "go",
    "something",
    "i",
    "am",
    "want",
    "feel",
    "so",
];

/// Words that join sequential steps (checked in order, longest first).
pub const SEQUENCE_MARKS: &[&str] = &[
    ", and finally ",
    " and finally ",
    ", and then ",
    " and then ",
    ", then ",
    " then ",
    ", finally ",
    " finally ",
    ", after that ",
    " after that ",
    ". ",
    "; ",
    ": ",
    "! ",
    "? ",
    " and ",
];

/// Words that join simultaneous actions.
pub const SIMULTANEOUS_MARKS: &[&str] = &[" while you are ", " while you ", " while "];

/// Joins that make the next action simultaneous although they hold "and" (read before the
/// sequential " and "): each becomes " while ".
pub const SIMULTANEOUS_JOINS: &[&str] = &[
    ", and at the same time ",
    " and at the same time ",
    ", and simultaneously ",
    " and simultaneously ",
    " and meanwhile ",
    " at the same time as you ",
    " at the same time as ",
];

/// Phrases that, ending (or opening) a sentence, make all its "and"-joined actions
/// simultaneous: "sit on sofa1 and watch tv1 at the same time". Said of one action ("sit
/// down at once") they only mean "now".
pub const TOGETHER_PHRASES: &[&str] = &[
    "all at the same time",
    "at the same time",
    "all at once",
    "both at once",
    "at once",
    "simultaneously",
    "together",
];

//! Captions: several phrasings per motion piece, with the speed, direction, hand and object
//! words taken from how the piece was actually generated.

use super::pieces::Hands;
use super::rng::Rng;

/// How a walk's path bends (sign: +1 left, −1 right).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Path {
    /// Straight ahead.
    Straight,
    /// A steady curve.
    Curve(f64),
    /// Straight, turning part-way.
    TurnOnTheWay(f64),
}

/// What one motion piece did, in caption terms.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub enum Phrase {
    Idle,
    Walk {
        speed: &'static str,
        path: Path,
    },
    Backward {
        speed: &'static str,
    },
    Sideways {
        left: bool,
    },
    Run {
        fast: bool,
    },
    Turn {
        left: bool,
        fast: bool,
        around: bool,
    },
    SitDown {
        low: bool,
    },
    StandUp,
    LieDown,
    GetUp,
    Reach {
        hands: Hands,
        level: &'static str,
    },
    PickUp {
        object: &'static str,
        carry: bool,
        from_floor: bool,
    },
    Wave {
        left: bool,
        seated: bool,
    },
    Point {
        left: bool,
        towards: &'static str,
    },
    RaiseHands {
        hands: Hands,
    },
    Squat {
        reps: usize,
    },
    Jump {
        high: bool,
    },
    Kick {
        left: bool,
    },
    Punch {
        count: usize,
    },
}

fn side(left: bool) -> &'static str {
    if left {
        "left"
    } else {
        "right"
    }
}

fn hands_words(h: Hands) -> (&'static str, &'static str) {
    match h {
        Hands::Left => ("the left hand", "left hand"),
        Hands::Right => ("the right hand", "right hand"),
        Hands::Both => ("both hands", "two hands"),
    }
}

fn join_words(words: &[&str]) -> String {
    words
        .iter()
        .filter(|w| !w.is_empty())
        .copied()
        .collect::<Vec<_>>()
        .join(" ")
}

impl Phrase {
    /// At least five predicates (no subject) describing the piece.
    pub fn predicates(&self) -> Vec<String> {
        match self {
            Phrase::Idle => vec![
                "stands still".into(),
                "is standing idle".into(),
                "waits in place".into(),
                "stands relaxed with the arms down".into(),
                "stays where they are, standing".into(),
            ],
            Phrase::Walk { speed, path } => {
                let dir = match path {
                    Path::Straight => "forward".to_string(),
                    Path::Curve(s) => format!("in a curve to the {}", side(*s > 0.0)),
                    Path::TurnOnTheWay(s) => {
                        format!("forward and turns {} while walking", side(*s > 0.0))
                    }
                };
                let stroll = if speed.is_empty() {
                    "walks"
                } else if *speed == "slowly" {
                    "strolls"
                } else {
                    "walks briskly"
                };
                vec![
                    join_words(&["walks", speed, &dir]),
                    join_words(&[stroll, &dir]),
                    join_words(&["is walking", speed, &dir]),
                    join_words(&["takes steps", speed, &dir]),
                    join_words(&["moves", speed, &dir, "on foot"]),
                ]
            }
            Phrase::Backward { speed } => vec![
                join_words(&["walks backwards", speed]),
                join_words(&["steps backward", speed]),
                "moves back a few steps".into(),
                join_words(&["is walking in reverse", speed]),
                "backs up while facing forward".into(),
            ],
            Phrase::Sideways { left } => {
                let s = side(*left);
                vec![
                    format!("walks sideways to the {s}"),
                    format!("side-steps to the {s}"),
                    format!("shuffles to the {s}"),
                    format!("steps sideways towards the {s}"),
                    format!("moves to the {s} with side steps"),
                ]
            }
            Phrase::Run { fast } => {
                let q = if *fast { "fast" } else { "" };
                vec![
                    join_words(&["runs", q, "forward"]),
                    join_words(&["jogs", "forward", q]),
                    join_words(&["is running", q, "straight ahead"]),
                    join_words(&["sprints forward"]),
                    join_words(&["runs ahead", q]),
                ]
            }
            Phrase::Turn { left, fast, around } => {
                let s = side(*left);
                let pace = if *fast { "quickly" } else { "slowly" };
                let what = if *around { "turns around" } else { "turns" };
                vec![
                    format!("{what} {pace} in place to the {s}"),
                    format!("{pace} turns to the {s} on the spot"),
                    format!("is {pace} turning around in place"),
                    format!("rotates {pace} to their {s}"),
                    format!("{what} to the {s} without walking"),
                ]
            }
            Phrase::SitDown { low } => {
                let seat = if *low { "a low seat" } else { "a chair" };
                vec![
                    format!("sits down on {seat}"),
                    "sits down".into(),
                    "takes a seat".into(),
                    format!("lowers themselves onto {seat}"),
                    "bends the knees and sits down behind them".into(),
                ]
            }
            Phrase::StandUp => vec![
                "stands up".into(),
                "gets up from the seat".into(),
                "rises to their feet".into(),
                "stands back up".into(),
                "pushes up from sitting to standing".into(),
            ],
            Phrase::LieDown => vec![
                "lies down on a bed".into(),
                "sits on the bed and lies down".into(),
                "gets into bed and lies on their back".into(),
                "lies down to rest".into(),
                "sits on the edge of a bed and then lies back".into(),
            ],
            Phrase::GetUp => vec![
                "gets up from lying".into(),
                "sits up and stands up from the bed".into(),
                "rises from the bed".into(),
                "gets out of bed".into(),
                "stops lying down and stands up".into(),
            ],
            Phrase::Reach { hands, level } => {
                let (h, h2) = hands_words(*hands);
                let place = match *level {
                    "low" => "low in front",
                    "high" => "high up",
                    _ => "in front at chest height",
                };
                vec![
                    format!("reaches out with {h} and touches something {place}"),
                    format!("touches a spot {place} with {h}"),
                    format!("extends the {h2} to touch something {place}"),
                    format!("reaches {place} using {h}"),
                    format!("stretches out {h} towards a point {place}"),
                ]
            }
            Phrase::PickUp {
                object,
                carry,
                from_floor,
            } => {
                let from = if *from_floor {
                    "from the floor"
                } else {
                    "from a table"
                };
                let tail = if *carry {
                    " and carries it forward"
                } else {
                    " and lifts it up"
                };
                vec![
                    format!("picks up a {object} {from} with both hands{tail}"),
                    format!("bends down, grabs a {object}{tail}"),
                    format!("lifts a {object} {from}{tail}"),
                    format!("takes a {object} with two hands{tail}"),
                    format!("grabs the {object} {from}{tail}"),
                ]
            }
            Phrase::Wave { left, seated } => {
                let h = side(*left);
                let w = if *seated { " while sitting" } else { "" };
                vec![
                    format!("waves with the {h} hand{w}"),
                    format!("raises the {h} hand and waves{w}"),
                    format!("waves hello{w}"),
                    format!("greets someone by waving the {h} arm{w}"),
                    format!("lifts the {h} arm and waves it side to side{w}"),
                ]
            }
            Phrase::Point { left, towards } => {
                let h = side(*left);
                vec![
                    format!("points {towards} with the {h} hand"),
                    format!("raises the {h} arm and points {towards}"),
                    format!("points {towards}"),
                    format!("gestures {towards} with the {h} arm"),
                    format!("extends the {h} arm to point {towards}"),
                ]
            }
            Phrase::RaiseHands { hands } => {
                let (h, _) = hands_words(*hands);
                vec![
                    format!("raises {h} above the head"),
                    format!("lifts {h} up high"),
                    format!("puts {h} up in the air"),
                    format!("reaches up with {h}"),
                    format!("holds {h} up over the head"),
                ]
            }
            Phrase::Squat { reps } => {
                let times = if *reps > 1 { " twice" } else { "" };
                vec![
                    format!("squats down and stands back up{times}"),
                    format!("does a squat{times}"),
                    format!("bends the knees into a squat{times}"),
                    format!("crouches down low and rises{times}"),
                    format!("performs a deep knee bend{times}"),
                ]
            }
            Phrase::Jump { high } => {
                let q = if *high { " high" } else { "" };
                vec![
                    format!("jumps{q} in place"),
                    format!("hops up{q}"),
                    format!("jumps up{q} and lands on both feet"),
                    format!("bends the knees and jumps{q}"),
                    format!("leaps straight up{q}"),
                ]
            }
            Phrase::Kick { left } => {
                let s = side(*left);
                vec![
                    format!("kicks forward with the {s} leg"),
                    format!("does a {s} kick"),
                    format!("kicks with the {s} foot"),
                    format!("swings the {s} leg forward in a kick"),
                    format!("kicks something in front with the {s} foot"),
                ]
            }
            Phrase::Punch { count } => {
                let n = match count {
                    1 => "once",
                    2 => "twice",
                    _ => "several times",
                };
                vec![
                    format!("punches forward {n}"),
                    format!("throws punches {n}"),
                    format!("boxes in the air {n}"),
                    format!("punches {n} from a guard"),
                    format!("jabs forward with the fists {n}"),
                ]
            }
        }
    }
}

const SUBJECTS: [&str; 6] = [
    "a person",
    "someone",
    "a man",
    "a woman",
    "the person",
    "a human",
];
const THEN: [&str; 3] = [" and then ", ", then ", " and afterwards "];

/// `count` distinct captions for a clip made of `phrases` in order.
pub fn captions(phrases: &[Phrase], rng: &mut Rng, count: usize) -> Vec<String> {
    let options: Vec<Vec<String>> = phrases.iter().map(Phrase::predicates).collect();
    let mut out: Vec<String> = Vec::new();
    for attempt in 0..count * 8 {
        let subject = SUBJECTS[(attempt + rng.below(SUBJECTS.len())) % SUBJECTS.len()];
        let mut text = subject.to_string();
        for (i, preds) in options.iter().enumerate() {
            if i > 0 {
                let then: &&str = rng.pick(&THEN);
                text.push_str(then);
            } else {
                text.push(' ');
            }
            let predicate: &String = rng.pick(preds);
            text.push_str(predicate);
        }
        text.push('.');
        if !out.contains(&text) {
            out.push(text);
        }
        if out.len() == count {
            break;
        }
    }
    out
}

/// HumanML3D-style `word/TAG` tokens. No part-of-speech tagger is shipped, so the tag is
/// Universal POS `X` (other) for every word.
pub fn tokens(caption: &str) -> Vec<String> {
    caption
        .split(|c: char| !(c.is_alphanumeric() || c == '-'))
        .filter(|w| !w.is_empty())
        .map(|w| format!("{}/X", w.to_lowercase()))
        .collect()
}

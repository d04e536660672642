//! Reading an instruction against a scene: sequential steps of simultaneous clauses, each an
//! interaction with one scene object.

use bibo_core::scene::{Scene, SceneObject};
use bibo_tasks::{Hand, InteractionType};

use super::lexicon::{
    default_family, family, rest_kind, FILLER, INTENTS, KNOWN_CATEGORIES, NOUNS, REST_PHRASES,
    SEQUENCE_MARKS, SIMULTANEOUS_JOINS, SIMULTANEOUS_MARKS, TOGETHER_PHRASES, VERBS,
};

/// One understood interaction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Clause {
    /// What to do.
    pub kind: InteractionType,
    /// The scene object's name.
    pub object: String,
    /// The hand asked for, if any.
    pub hand: Option<Hand>,
}

impl Clause {
    /// The clear single-verb instruction, e.g. "Sit on sofa1."; [`parse_clear`] reads it back.
    pub fn clear_text(&self, scene: &Scene) -> String {
        let category = scene
            .object(&self.object)
            .map(|o| o.category.as_str())
            .unwrap_or("");
        let verb = match self.kind {
            InteractionType::Sit => "Sit on",
            InteractionType::Sleep => "Lie down on",
            InteractionType::Watch => "Watch",
            InteractionType::Touch if category.ends_with("lamp") => "Turn on",
            InteractionType::Touch => "Touch",
            InteractionType::Lift => "Pick up",
            InteractionType::Reach => "Walk to",
        };
        let hand = match self.hand {
            Some(Hand::Left) => " with the left hand",
            Some(Hand::Right) => " with the right hand",
            None => "",
        };
        format!("{verb} {}{hand}.", self.object)
    }
}

/// Lower case, single spaces, no trailing punctuation.
fn normalise(text: &str) -> String {
    let lower = text.to_lowercase().replace(['\n', '\t'], " ");
    let spaced = lower.split_whitespace().collect::<Vec<_>>().join(" ");
    spaced
        .trim_end_matches(['.', '!', '?', ';', ',', ' '])
        .to_string()
}

/// Byte offsets where `phrase` occurs in `text` as whole words.
fn word_matches(text: &str, phrase: &str) -> Vec<usize> {
    let bytes = text.as_bytes();
    let is_word = |b: u8| b.is_ascii_alphanumeric();
    text.match_indices(phrase)
        .map(|(i, _)| i)
        .filter(|&i| {
            let before = i == 0 || !is_word(bytes[i - 1]);
            let end = i + phrase.len();
            let after = end >= bytes.len() || !is_word(bytes[end]);
            before && after
        })
        .collect()
}

fn split_all<'t>(text: &'t str, marks: &[&str]) -> Vec<&'t str> {
    let mut parts = vec![text];
    for mark in marks {
        parts = parts
            .into_iter()
            .flat_map(|p| p.split(mark))
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .collect();
    }
    parts
}

/// The sequential " and ": it joins steps unless its sentence says they happen together.
const AND: &str = " and ";

/// `sentence` without a [`TOGETHER_PHRASES`] phrase at its end or start, and whether it had one.
fn strip_together(sentence: &str) -> (&str, bool) {
    let s = sentence.trim_matches([',', ' ']);
    for phrase in TOGETHER_PHRASES {
        let before = s
            .strip_suffix(phrase)
            .filter(|r| r.is_empty() || r.ends_with(' '));
        let after = s
            .strip_prefix(phrase)
            .filter(|r| r.is_empty() || r.starts_with([' ', ',']));
        if let Some(rest) = before.or(after) {
            return (rest.trim_matches([',', ' ']), true);
        }
    }
    (s, false)
}

/// The instruction's steps, each the texts of its simultaneous clauses. Sentences and
/// "then" separate steps; "and" separates them too, unless the sentence ends with "at the
/// same time", "at once" and the like, when its "and"-joined clauses form one step.
fn step_texts(text: &str) -> Vec<Vec<String>> {
    let mut text = text.to_string();
    for join in SIMULTANEOUS_JOINS {
        text = text.replace(join, " while ");
    }
    let strong: Vec<&str> = SEQUENCE_MARKS
        .iter()
        .copied()
        .filter(|m| *m != AND)
        .collect();
    let mut steps = Vec::new();
    for sentence in split_all(&text, &strong) {
        let (body, together) = strip_together(sentence);
        let joined = split_all(body, &[AND]);
        let clauses = |part: &str| -> Vec<String> {
            split_all(part, SIMULTANEOUS_MARKS)
                .into_iter()
                .map(str::to_string)
                .collect()
        };
        if together {
            steps.push(joined.into_iter().flat_map(clauses).collect());
        } else {
            steps.extend(joined.into_iter().map(clauses));
        }
    }
    steps
}

/// A clause as read, before choosing among candidate objects.
#[derive(Debug, Clone)]
struct Reading {
    kind: InteractionType,
    /// An object named exactly.
    named: Option<String>,
    /// Otherwise the family of categories it may be.
    family: Option<&'static str>,
    hand: Option<Hand>,
    /// A wish, not an imperative ("it is too dark").
    intent: bool,
}

/// Reads one clause; `Ok(None)` when it asks for nothing (e.g. "I want to relax" beside
/// other clauses is handled by the caller).
fn read_clause(text: &str, scene: &Scene) -> Result<Option<Reading>, String> {
    // The earliest verb phrase, the longest at that place.
    let verb = VERBS
        .iter()
        .flat_map(|&(p, k)| word_matches(text, p).into_iter().map(move |i| (i, p, k)))
        .min_by_key(|&(i, p, _)| (i, std::cmp::Reverse(p.len())));
    let intent = INTENTS
        .iter()
        .find(|(p, _, _)| !word_matches(text, p).is_empty());
    let resting = verb.is_some_and(|(_, p, _)| REST_PHRASES.contains(&p));
    let (kind, rest, is_intent, intent_family) = match (verb, intent) {
        (Some((i, p, k)), _) => (k, &text[i + p.len()..], false, None),
        (None, Some(&(_, k, fam))) => (k, "", true, Some(fam)),
        (None, None) => return Ok(None),
    };
    let hand = if !word_matches(text, "left hand").is_empty() {
        Some(Hand::Left)
    } else if !word_matches(text, "right hand").is_empty() {
        Some(Hand::Right)
    } else {
        None
    };
    let mut covered: Vec<(usize, usize)> = Vec::new();
    // An exact object name, longest names first so "book stack12" beats "book stack1".
    let mut objects: Vec<&SceneObject> = scene.objects.iter().collect();
    objects.sort_by_key(|o| std::cmp::Reverse(o.name.len()));
    let named = objects
        .iter()
        .flat_map(|o| {
            word_matches(rest, &o.name.to_lowercase())
                .into_iter()
                .map(move |i| (i, *o))
        })
        .min_by_key(|&(i, _)| i)
        .map(|(i, o)| {
            covered.push((i, i + o.name.len()));
            (o.name.clone(), o.category.clone())
        });
    if let Some((name, category)) = named {
        return Ok(Some(Reading {
            kind: if resting { rest_kind(&category) } else { kind },
            named: Some(name),
            family: None,
            hand,
            intent: false,
        }));
    }
    // A name-like word (letters then digits) that is no object of the scene.
    for word in rest.split(|c: char| !c.is_ascii_alphanumeric()) {
        let digits = word.len() - word.trim_end_matches(|c: char| c.is_ascii_digit()).len();
        if digits > 0 && digits < word.len() {
            return Err(format!(
                "no object of scene '{}' is named `{word}`",
                scene.name
            ));
        }
    }
    // A category noun: the longest at the earliest place.
    let categories = KNOWN_CATEGORIES.iter().map(|c| (*c, *c));
    let noun = NOUNS
        .iter()
        .copied()
        .chain(categories)
        .flat_map(|(p, fam)| word_matches(rest, p).into_iter().map(move |i| (i, p, fam)))
        .min_by_key(|&(i, p, _)| (i, std::cmp::Reverse(p.len())));
    let family = match noun {
        Some((i, p, fam)) => {
            covered.push((i, i + p.len()));
            Some(fam)
        }
        None => intent_family.or_else(|| default_family(kind)),
    };
    if noun.is_none() {
        let unknown: Vec<&str> = rest
            .split(|c: char| !c.is_ascii_alphanumeric())
            .filter(|w| !w.is_empty() && !FILLER.contains(w))
            .collect();
        if !unknown.is_empty() {
            return Err(format!(
                "`{}` names nothing in scene '{}'",
                unknown.join(" "),
                scene.name
            ));
        }
    }
    let Some(family) = family else {
        return Err(format!("`{text}` does not say what to {kind}"));
    };
    if !scene
        .objects
        .iter()
        .any(|o| self::family(family, &o.category))
    {
        return Err(format!("scene '{}' has no {family}", scene.name));
    }
    Ok(Some(Reading {
        kind: if resting { rest_kind(family) } else { kind },
        named: None,
        family: Some(family),
        hand,
        intent: is_intent,
    }))
}

fn floor_distance(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Reads an instruction: sequential steps, each a set of simultaneous clauses. Objects not
/// named exactly are the nearest of their family to the objects the instruction names (else
/// to `agent`), preferring ones not used by another clause. Errs with the reason when nothing
/// is asked or an object is missing.
pub fn parse_instruction(
    text: &str,
    scene: &Scene,
    agent: [f32; 2],
) -> Result<Vec<Vec<Clause>>, String> {
    check_length(text)?;
    let text = normalise(text);
    let mut steps: Vec<Vec<Reading>> = Vec::new();
    for step in step_texts(&text) {
        let mut readings = Vec::new();
        for part in &step {
            if let Some(r) = read_clause(part, scene)? {
                readings.push(r);
            }
        }
        if !readings.is_empty() {
            steps.push(readings);
        }
    }
    // A wish is dropped when another clause already does what it implies.
    let all: Vec<Reading> = steps.iter().flatten().cloned().collect();
    let implied = |r: &Reading, others: &[Reading]| {
        others.iter().any(|o| {
            !o.intent
                && o.kind == r.kind
                && match (&o.named, o.family) {
                    (Some(name), _) => scene
                        .object(name)
                        .is_some_and(|x| family(r.family.unwrap_or(""), &x.category)),
                    (None, f) => f == r.family,
                }
        })
    };
    let mut seen_intents: Vec<(InteractionType, Option<&str>)> = Vec::new();
    for step in &mut steps {
        step.retain(|r| {
            if !r.intent {
                return true;
            }
            let key = (r.kind, r.family);
            if implied(r, &all) || seen_intents.contains(&key) {
                return false;
            }
            seen_intents.push(key);
            true
        });
    }
    steps.retain(|s| !s.is_empty());
    if steps.is_empty() {
        return Err(format!("no action I know of in `{text}`"));
    }
    let named_centres: Vec<[f32; 3]> = all
        .iter()
        .filter_map(|r| r.named.as_deref().and_then(|n| scene.object(n)))
        .map(|o| o.center())
        .collect();
    let here = [agent[0], agent[1], 0.0];
    let mut used: Vec<String> = all.iter().filter_map(|r| r.named.clone()).collect();
    let mut out = Vec::new();
    for step in steps {
        let mut clauses = Vec::new();
        for r in step {
            let object = match r.named {
                Some(name) => name,
                None => {
                    let fam = r.family.expect("unnamed readings have a family");
                    let reference = |o: &SceneObject| {
                        let c = o.center();
                        if named_centres.is_empty() {
                            floor_distance(c, here)
                        } else {
                            named_centres
                                .iter()
                                .map(|n| floor_distance(c, *n))
                                .fold(f32::INFINITY, f32::min)
                        }
                    };
                    let best = scene
                        .objects
                        .iter()
                        .filter(|o| family(fam, &o.category))
                        .min_by(|a, b| {
                            let fresh = |o: &SceneObject| used.contains(&o.name);
                            fresh(a)
                                .cmp(&fresh(b))
                                .then(reference(a).total_cmp(&reference(b)))
                        })
                        .expect("read_clause checked the family is in the scene");
                    best.name.clone()
                }
            };
            used.push(object.clone());
            clauses.push(Clause {
                kind: r.kind,
                object,
                hand: r.hand,
            });
        }
        out.push(clauses);
    }
    Ok(out)
}

/// Longest instruction read, in characters. The paper's longest are about 200; reading
/// takes time quadratic in the number of clauses, and 400 KB of clauses took 5 s.
pub const MAX_INSTRUCTION_CHARS: usize = 2000;

fn check_length(text: &str) -> Result<(), String> {
    let n = text.chars().count();
    if n > MAX_INSTRUCTION_CHARS {
        return Err(format!(
            "the instruction is {n} characters long; at most {MAX_INSTRUCTION_CHARS} are read"
        ));
    }
    Ok(())
}

/// Reads a clear instruction (one verb, an exact object name), as [`Clause::clear_text`]
/// writes them.
pub fn parse_clear(text: &str, scene: &Scene) -> Result<Clause, String> {
    check_length(text)?;
    let text = normalise(text);
    match read_clause(&text, scene)? {
        Some(Reading {
            kind,
            named: Some(object),
            hand,
            ..
        }) => Ok(Clause { kind, object, hand }),
        _ => Err(format!("`{text}` names no scene object to act on")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_core::scene::{BoxPart, Placement, RoomType};
    use InteractionType::*;

    fn obj(id: u32, name: &str, category: &str, at: [f32; 2]) -> SceneObject {
        SceneObject {
            id,
            name: name.into(),
            category: category.into(),
            placement: Placement {
                position: [at[0], at[1], 0.0],
                yaw: 0.0,
            },
            size: [0.5, 0.5, 0.5],
            parts: vec![BoxPart {
                name: "body".into(),
                center: [0.0, 0.0, 0.25],
                size: [0.5, 0.5, 0.5],
            }],
            dynamic: false,
            parent: None,
        }
    }

    fn scene() -> Scene {
        Scene {
            name: "test".into(),
            room_type: RoomType::LivingRoom,
            floor: vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
            wall_height: 2.8,
            objects: vec![
                obj(0, "sofa1", "sofa", [0.0, 0.0]),
                obj(1, "floor lamp1", "floor lamp", [0.0, 1.0]),
                obj(2, "desk lamp1", "desk lamp", [4.0, 4.0]),
                obj(3, "tv1", "tv", [3.0, 0.0]),
                obj(4, "book stack1", "book stack", [-3.0, 3.0]),
                obj(5, "book stack12", "book stack", [-3.0, -3.0]),
                obj(6, "bed1", "bed", [2.0, -3.0]),
                obj(7, "chair1", "chair", [4.0, 3.5]),
            ],
        }
    }

    fn kinds(steps: &[Vec<Clause>]) -> Vec<Vec<(InteractionType, &str)>> {
        steps
            .iter()
            .map(|s| s.iter().map(|c| (c.kind, c.object.as_str())).collect())
            .collect()
    }

    #[test]
    fn regression_long_instruction_is_refused_quickly() {
        // Found by the instruction fuzzer: a megabyte of repeated clauses took over 2 s
        // (the time grows with the square of the clause count).
        let s = scene();
        let long = "then sit on sofa1 while you grab a book from book stack1, ".repeat(2_000);
        let started = std::time::Instant::now();
        let err = parse_instruction(&long, &s, [0.0, 0.0]).unwrap_err();
        assert!(started.elapsed().as_secs_f64() < 0.1);
        assert!(err.contains("at most 2000"), "{err}");
        assert!(parse_clear(&long, &s).unwrap_err().contains("at most 2000"));
        let fine = "then sit on sofa1 while you grab a book from book stack1, ".repeat(30);
        assert!(!parse_instruction(&fine, &s, [0.0, 0.0]).is_err_and(|e| e.contains("at most")));
    }

    #[test]
    fn sequences_simultaneity_and_exact_names() {
        let s = scene();
        let p = parse_instruction(
            "Grab a book from book stack12, then sit on sofa1 while you turn on floor lamp1, and finally watch tv1",
            &s,
            [0.0, 0.0],
        )
        .unwrap();
        assert_eq!(
            kinds(&p),
            vec![
                vec![(Touch, "book stack12")],
                vec![(Sit, "sofa1"), (Touch, "floor lamp1")],
                vec![(Watch, "tv1")],
            ]
        );
        assert_eq!(p[1][0].clear_text(&s), "Sit on sofa1.");
        assert_eq!(p[1][1].clear_text(&s), "Turn on floor lamp1.");
        for c in p.iter().flatten() {
            assert_eq!(&parse_clear(&c.clear_text(&s), &s).unwrap(), c);
        }
    }

    #[test]
    fn intents_pick_the_lamp_near_the_named_seat_and_a_wish_is_not_done_twice() {
        let s = scene();
        let p = parse_instruction(
            "It is too dark to read here. Make some light, then sit down on chair1",
            &s,
            [0.0, 0.0],
        )
        .unwrap();
        assert_eq!(
            kinds(&p),
            vec![vec![(Touch, "desk lamp1")], vec![(Sit, "chair1")]]
        );
        let p = parse_instruction("See what is on television", &s, [0.0, 0.0]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Watch, "tv1")]]);
        let p =
            parse_instruction("I want to relax: sit on sofa1 and enjoy tv1", &s, [0.0; 2]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sit, "sofa1")], vec![(Watch, "tv1")]]);
        let p = parse_instruction("Switch on the standing lamp", &s, [0.0; 2]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Touch, "floor lamp1")]]);
    }

    #[test]
    fn regression_have_a_rest_meant_lying_on_a_bed_instead_of_sitting_on_a_seat() {
        let s = scene();
        let p = parse_instruction("Have a rest", &s, [0.0, 0.0]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sit, "sofa1")]]);
        let p = parse_instruction("have a rest on bed1", &s, [0.0, 0.0]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sleep, "bed1")]]);
        let p = parse_instruction("take a rest on the bed", &s, [0.0, 0.0]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sleep, "bed1")]]);
        let p = parse_instruction("have a rest on chair1", &s, [0.0, 0.0]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sit, "chair1")]]);
    }

    #[test]
    fn regression_at_once_was_read_as_an_object_and_at_the_same_time_ran_in_sequence() {
        let s = scene();
        let p = parse_instruction("sit and lie down at once", &s, [0.0; 2]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sit, "sofa1"), (Sleep, "bed1")]]);
        for text in [
            "Sit on sofa1 and watch tv1 at the same time.",
            "sit on sofa1 and watch tv1, at the same time",
            "At the same time, sit on sofa1 and watch tv1",
            "sit on sofa1 and at the same time watch tv1",
            "sit on sofa1 and watch tv1 simultaneously",
            "watch tv1 at the same time as you sit on sofa1",
        ] {
            let p = parse_instruction(text, &s, [0.0; 2]).unwrap();
            let mut step: Vec<_> = kinds(&p).concat();
            step.sort_by_key(|(_, o)| o.to_string());
            assert_eq!(p.len(), 1, "{text:?}: {:?}", kinds(&p));
            assert_eq!(step, vec![(Sit, "sofa1"), (Watch, "tv1")], "{text:?}");
        }
        // "At once" of one action means now; "and" without it stays a sequence.
        let p = parse_instruction("Sit on sofa1 at once!", &s, [0.0; 2]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sit, "sofa1")]]);
        let p = parse_instruction("sit on sofa1 and watch tv1", &s, [0.0; 2]).unwrap();
        assert_eq!(kinds(&p), vec![vec![(Sit, "sofa1")], vec![(Watch, "tv1")]]);
        // Only the sentence that says so is simultaneous.
        let p = parse_instruction(
            "touch book stack1, then sit on sofa1 and turn on floor lamp1 at the same time",
            &s,
            [0.0; 2],
        )
        .unwrap();
        assert_eq!(
            kinds(&p),
            vec![
                vec![(Touch, "book stack1")],
                vec![(Sit, "sofa1"), (Touch, "floor lamp1")]
            ]
        );
    }

    #[test]
    fn missing_objects_and_nonsense_are_errors_naming_them() {
        let s = scene();
        let e = parse_instruction("Sit on fridge1", &s, [0.0; 2]).unwrap_err();
        assert!(e.contains("fridge1"), "{e}");
        let e = parse_instruction("Sit on the piano", &s, [0.0; 2]).unwrap_err();
        assert!(e.contains("piano"), "{e}");
        let e = parse_instruction("Lift the storage box", &s, [0.0; 2]).unwrap_err();
        assert!(e.contains("storage box"), "{e}");
        let e = parse_instruction("colourless green ideas", &s, [0.0; 2]).unwrap_err();
        assert!(e.contains("no action"), "{e}");
        assert!(parse_instruction("", &s, [0.0; 2]).is_err());
    }

    #[test]
    fn odd_instructions_end_in_a_reason_not_a_panic() {
        let s = scene();
        for text in [
            "then then then",
            ", and finally ",
            "...!!!???",
            "Sİt on sofa1 ☕ then 🛋",
            "sit on sofa1 while while while",
            "touch",
            "sofa1",
            "watch tv1 9999999999999999999999",
            &"sit on sofa1, then ".repeat(200),
        ] {
            match parse_instruction(text, &s, [0.0; 2]) {
                Ok(steps) => assert!(steps.iter().all(|st| !st.is_empty()), "{text:?}"),
                Err(why) => assert!(!why.is_empty(), "{text:?}"),
            }
        }
        assert!(parse_instruction("touch", &s, [0.0; 2])
            .unwrap_err()
            .contains("does not say what to touch"));
    }
}

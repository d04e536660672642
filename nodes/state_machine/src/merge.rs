//! Merging concurrent actions into one caption (paper C.2 "Multiple Action Merging").

/// Joins captions into one sentence: "A person sits on the sofa." + "A person turns on the
/// lamp." → "A person sits on the sofa and turns on the lamp." A repeated leading subject
/// ("A person ") is dropped from the later parts; empty captions are skipped.
pub fn merge_captions<'a>(captions: impl IntoIterator<Item = &'a str>) -> String {
    const SUBJECT: &str = "a person ";
    let mut parts: Vec<String> = Vec::new();
    for caption in captions {
        let clause = caption.trim().trim_end_matches('.').trim();
        if clause.is_empty() {
            continue;
        }
        let clause = match clause.get(..SUBJECT.len()) {
            Some(head) if !parts.is_empty() && head.eq_ignore_ascii_case(SUBJECT) => {
                &clause[SUBJECT.len()..]
            }
            _ => clause,
        };
        parts.push(clause.to_string());
    }
    if parts.is_empty() {
        return String::new();
    }
    format!("{}.", parts.join(" and "))
}

#[cfg(test)]
mod tests {
    use super::merge_captions;

    #[test]
    fn merged_caption_keeps_one_subject() {
        assert_eq!(
            merge_captions(["A person sits on the sofa.", "A person turns on the lamp."]),
            "A person sits on the sofa and turns on the lamp."
        );
    }

    #[test]
    fn single_and_empty_captions() {
        assert_eq!(
            merge_captions(["A person is walking."]),
            "A person is walking."
        );
        assert_eq!(merge_captions(["", "  "]), "");
        assert_eq!(
            merge_captions(["Wave", "", "a person nods."]),
            "Wave and nods."
        );
    }
}

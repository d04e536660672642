//! Strict reading of VLM answers: the format pieces every stage's answer is made of (a marker
//! between `>>>` and `<<<`, `Key: value` lines, lists, sentences, distances, yes/no, pixels,
//! angles). A violation is a [`FormatError`] whose reason says what was expected, so the
//! caller can roll back and ask again.

/// An answer that does not follow its stage's format.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct FormatError(pub String);

impl FormatError {
    /// A format error with this reason.
    pub fn new(reason: impl Into<String>) -> Self {
        Self(reason.into())
    }
}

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
        let index: u32 = inner.parse().or_else(|_| {
            bad(format!(
                "'>>>{inner}<<<' does not enclose a single marker number"
            ))
        })?;
        match found {
            Some(prev) if prev != index => {
                return bad(format!("two different markers given: {prev} and {index}"))
            }
            _ => found = Some(index),
        }
        rest = &after[close + 3..];
    }
    let index =
        found.ok_or_else(|| FormatError::new("no marker number enclosed in >>> and <<<"))?;
    if !valid.contains(&index) {
        return bad(format!(
            "marker {index} is not one of the markers shown {valid:?}"
        ));
    }
    Ok(index)
}

/// The `Key: value` lines of an answer. Keys are compared lower-cased with `_` and `-` read
/// as spaces; list bullets, markdown emphasis and code fences are ignored; lines without a
/// colon (prose) are skipped. A key given twice is an error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fields(Vec<(String, String)>);

impl Fields {
    /// Reads the lines of `text`.
    pub fn parse(text: &str) -> Result<Self, FormatError> {
        let mut out: Vec<(String, String)> = Vec::new();
        for line in text.lines() {
            let line = line
                .trim()
                .trim_start_matches(['-', '*', '•', ' '])
                .replace("**", "");
            let Some((key, value)) = line.split_once(':') else {
                continue;
            };
            let key = normal_key(key);
            if key.is_empty() || key.starts_with("```") {
                continue;
            }
            if out.iter().any(|(k, _)| *k == key) {
                return bad(format!("'{key}' is given twice"));
            }
            out.push((key, value.trim().to_string()));
        }
        Ok(Self(out))
    }

    /// The value of the first of `keys` present.
    pub fn get(&self, keys: &[&str]) -> Option<&str> {
        keys.iter().find_map(|k| {
            let k = normal_key(k);
            self.0
                .iter()
                .find(|(key, _)| *key == k)
                .map(|(_, v)| v.as_str())
        })
    }

    /// The value of the first of `keys` present; an error naming `keys[0]` when none is.
    pub fn required(&self, keys: &[&str]) -> Result<&str, FormatError> {
        self.get(keys)
            .ok_or_else(|| FormatError(format!("the '{}:' line is missing", keys[0])))
    }
}

fn normal_key(key: &str) -> String {
    key.trim().to_lowercase().replace(['_', '-'], " ")
}

/// `value` without surrounding whitespace, quotes, backticks, `< >` and a final full stop.
pub fn unquote(value: &str) -> &str {
    value
        .trim()
        .trim_end_matches('.')
        .trim()
        .trim_matches(['"', '\'', '`', '<', '>'])
        .trim()
}

/// The items of `[a, b]`, `<a>, <b>`, `"a"` or `a`, each [`unquote`]d; `none` and `[]` are empty.
pub fn list(value: &str) -> Vec<String> {
    let inner = value
        .trim()
        .trim_end_matches('.')
        .trim_start_matches('[')
        .trim_end_matches(']');
    inner
        .split(',')
        .map(|s| unquote(s).to_string())
        .filter(|s| !s.is_empty() && !s.eq_ignore_ascii_case("none"))
        .collect()
}

/// Sentences of an answer, one per line or per full stop (a `.` between digits is kept);
/// list numbers, bullets and lines ending in `:` (headings) are dropped. At least one is required.
pub fn sentences(text: &str) -> Result<Vec<String>, FormatError> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.trim().trim_start_matches(['-', '*', '•']).trim();
        let line = match line.split_once(['.', ')']) {
            Some((n, rest)) if !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()) => rest,
            _ => line,
        };
        let chars: Vec<(usize, char)> = line.char_indices().collect();
        let mut start = 0;
        for (k, &(i, c)) in chars.iter().enumerate() {
            let next = chars.get(k + 1).map(|&(_, n)| n);
            if matches!(c, '!' | '?' | ';') || (c == '.' && next.is_none_or(char::is_whitespace)) {
                out.push(line[start..i].trim().to_string());
                start = i + c.len_utf8();
            }
        }
        out.push(line[start..].trim().to_string());
    }
    out.retain(|s| !s.is_empty() && !s.ends_with(':'));
    if out.is_empty() {
        return bad("no sentence given");
    }
    Ok(out)
}

/// A distance like `0.2 m`, `0.2m`, `0`, `0.5 meters`, `20 cm`, in metres, from 0 to `max_m`.
pub fn meters(value: &str, max_m: f64) -> Result<f64, FormatError> {
    let v = unquote(value).to_lowercase();
    let (num, scale) = match v.strip_suffix("cm") {
        Some(n) => (n, 0.01),
        None => (
            v.trim_end_matches("meters")
                .trim_end_matches("metres")
                .trim_end_matches("meter")
                .trim_end_matches('m'),
            1.0,
        ),
    };
    match num.trim().parse::<f64>().map(|d| d * scale) {
        Ok(d) if d.is_finite() && (0.0..=max_m).contains(&d) => Ok(d),
        _ => bad(format!(
            "distance '{value}' is not a number of meters between 0 and {max_m}"
        )),
    }
}

/// `yes`/`true` or `no`/`false`; `what` names the line in the error.
pub fn yes_no(value: &str, what: &str) -> Result<bool, FormatError> {
    match unquote(value).to_lowercase().as_str() {
        "yes" | "true" => Ok(true),
        "no" | "false" => Ok(false),
        other => bad(format!(
            "'{what}' must be yes or no (true or false), got '{other}'"
        )),
    }
}

/// A pixel `x, y` (or `(x, y)`) inside an image of `size` (width, height); `what` names the
/// line in the error.
pub fn pixel(value: &str, size: (u32, u32), what: &str) -> Result<[f64; 2], FormatError> {
    let v = unquote(value).trim_matches(['(', ')', '[', ']', ' ']);
    let parts: Vec<Option<f64>> = v
        .split(',')
        .map(|p| p.trim().trim_end_matches("px").trim().parse::<f64>().ok())
        .collect();
    let (w, h) = (f64::from(size.0), f64::from(size.1));
    match parts.as_slice() {
        [Some(x), Some(y)] if (0.0..w).contains(x) && (0.0..h).contains(y) => Ok([*x, *y]),
        _ => bad(format!(
            "'{what}' must be a pixel 'x, y' inside the {}x{} image, got '{value}'",
            size.0, size.1
        )),
    }
}

/// An angle in degrees (`90`, `90 degrees`, `90°`), returned in radians; `what` names the
/// line in the error.
pub fn degrees(value: &str, what: &str) -> Result<f64, FormatError> {
    let v = unquote(value).to_lowercase();
    let num = v
        .trim_end_matches("degrees")
        .trim_end_matches("degree")
        .trim_end_matches("deg")
        .trim_end_matches('°')
        .trim();
    match num.parse::<f64>() {
        Ok(d) if d.is_finite() => Ok(d.to_radians()),
        _ => bad(format!(
            "'{what}' must be an angle in degrees, got '{value}'"
        )),
    }
}

/// A whole number in `range`; `what` names it in the error.
pub fn number_in(
    value: &str,
    range: std::ops::RangeInclusive<u32>,
    what: &str,
) -> Result<u32, FormatError> {
    let v = unquote(value).trim_matches(['#', ' ']);
    match v.parse::<u32>() {
        Ok(n) if range.contains(&n) => Ok(n),
        _ => bad(format!(
            "{what} '{value}' is not a number from {} to {}",
            range.start(),
            range.end()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marker_is_strict() {
        assert_eq!(marker("I pick >>>3<<<.", &[1, 2, 3]), Ok(3));
        assert_eq!(marker(">>> 2 <<< ... so >>>2<<<", &[2]), Ok(2));
        assert!(marker("3", &[3]).unwrap_err().0.contains("no marker"));
        assert!(marker(">>>3<<< or >>>4<<<", &[3, 4])
            .unwrap_err()
            .0
            .contains("two different"));
        assert!(marker(">>>9<<<", &[1, 2])
            .unwrap_err()
            .0
            .contains("not one of"));
        assert!(marker(">>>front<<<", &[1]).is_err());
        assert!(marker(">>>3", &[3]).is_err());
    }

    #[test]
    fn fields_ignore_decoration_and_reject_repeats() {
        let f = Fields::parse(
            "Sure:\n- **Interaction Type**: contact\n  * key_joints: [\"head\"]\n```\n",
        )
        .unwrap();
        assert_eq!(f.get(&["interaction type"]), Some("contact"));
        assert_eq!(f.get(&["Key Joints"]), Some("[\"head\"]"));
        assert!(f
            .required(&["use inverse kinematic"])
            .unwrap_err()
            .0
            .contains("use inverse kinematic"));
        assert!(Fields::parse("label: 1\nLabel: 2")
            .unwrap_err()
            .0
            .contains("twice"));
    }

    #[test]
    fn lists_and_values() {
        assert_eq!(
            list("[<washing machine1>, \"switch1\"]"),
            ["washing machine1", "switch1"]
        );
        assert_eq!(list("<cloth1>"), ["cloth1"]);
        assert!(list("[]").is_empty() && list("none").is_empty());
        assert_eq!(meters("0.2 m", 3.0), Ok(0.2));
        assert_eq!(meters("20 cm", 3.0), Ok(0.2));
        assert_eq!(meters("0", 3.0), Ok(0.0));
        assert!(
            meters("far", 3.0).is_err()
                && meters("5 m", 3.0).is_err()
                && meters("-1", 3.0).is_err()
        );
        assert_eq!(
            (yes_no("Yes.", "force"), yes_no("false", "force")),
            (Ok(true), Ok(false))
        );
        assert!(yes_no("maybe", "force").unwrap_err().0.contains("force"));
        assert_eq!(number_in(" 64 ", 1..=64, "label"), Ok(64));
        assert!(number_in("65", 1..=64, "label")
            .unwrap_err()
            .0
            .contains("65"));
    }

    #[test]
    fn sentences_split_on_full_stops_and_lines() {
        let got = sentences("Jump. Sit on the sofa1. Walk 0.5 m forward.").unwrap();
        assert_eq!(got, ["Jump", "Sit on the sofa1", "Walk 0.5 m forward"]);
        let got = sentences("Clear instructions:\n1. Jump.\n2) Sit on the sofa1\n- Sleep on bed1.")
            .unwrap();
        assert_eq!(got, ["Jump", "Sit on the sofa1", "Sleep on bed1"]);
        assert!(sentences("  \n").is_err());
    }

    #[test]
    fn pixels_lie_inside_the_image_and_angles_read_in_degrees() {
        assert_eq!(pixel("120, 48", (512, 384), "pixel"), Ok([120.0, 48.0]));
        assert_eq!(pixel("(10.5, 3px)", (512, 384), "pixel"), Ok([10.5, 3.0]));
        for bad in ["512, 10", "10, -1", "10", "x, y", "1, 2, 3"] {
            let e = pixel(bad, (512, 384), "pixel").unwrap_err();
            assert!(e.0.contains("512x384") && e.0.contains(bad), "{e}");
        }
        assert_eq!(degrees("180", "facing"), Ok(std::f64::consts::PI));
        assert_eq!(
            degrees("90 degrees", "facing"),
            Ok(std::f64::consts::FRAC_PI_2)
        );
        assert_eq!(degrees("-45°", "facing"), Ok(-std::f64::consts::FRAC_PI_4));
        assert!(degrees("north", "facing")
            .unwrap_err()
            .0
            .contains("'facing'"));
    }
}

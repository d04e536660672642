//! Named-placeholder filling: `{name}` is replaced by a value; a missing value is an error.
//!
//! Only `{identifier}` (lower-case letters, digits, `_`, starting with a letter) is a
//! placeholder, so prompt text may use braces freely (`{left hand: none}` stays as written).

use std::collections::BTreeSet;

/// A placeholder the caller gave no value for, or a value no placeholder uses.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TemplateError {
    /// The template names a placeholder with no value.
    #[error("prompt '{template}' needs a value for {{{placeholder}}}")]
    Missing {
        /// The template's name.
        template: String,
        /// The placeholder.
        placeholder: String,
    },
    /// A value was given that the template never uses (a typo on one side or the other).
    #[error("prompt '{template}' has no placeholder {{{placeholder}}}")]
    Unused {
        /// The template's name.
        template: String,
        /// The value's name.
        placeholder: String,
    },
}

/// A piece of template text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Piece<'a> {
    /// Literal text.
    Literal(&'a str),
    /// A `{name}` placeholder.
    Placeholder(&'a str),
}

/// Splits a template into literal text and placeholders, in order.
pub fn pieces(template: &str) -> Vec<Piece<'_>> {
    let mut out = Vec::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        let after = &rest[open + 1..];
        let name_len = after
            .char_indices()
            .find(|&(i, c)| !(c.is_ascii_lowercase() || c == '_' || (i > 0 && c.is_ascii_digit())))
            .map_or(after.len(), |(i, _)| i);
        let is_placeholder = name_len > 0
            && after.as_bytes()[0].is_ascii_lowercase()
            && after[name_len..].starts_with('}');
        if is_placeholder {
            if open > 0 {
                out.push(Piece::Literal(&rest[..open]));
            }
            out.push(Piece::Placeholder(&after[..name_len]));
            rest = &after[name_len + 1..];
        } else {
            out.push(Piece::Literal(&rest[..open + 1]));
            rest = after;
        }
    }
    if !rest.is_empty() {
        out.push(Piece::Literal(rest));
    }
    out
}

/// The placeholder names a template uses.
pub fn placeholders(template: &str) -> BTreeSet<&str> {
    pieces(template)
        .into_iter()
        .filter_map(|p| match p {
            Piece::Placeholder(n) => Some(n),
            Piece::Literal(_) => None,
        })
        .collect()
}

/// Fills every placeholder of `template` (named `name` in errors) from `values`; errors on a
/// placeholder without a value and on a value without a placeholder.
pub fn fill(name: &str, template: &str, values: &[(&str, &str)]) -> Result<String, TemplateError> {
    let used = placeholders(template);
    if let Some((unused, _)) = values.iter().find(|(k, _)| !used.contains(k)) {
        return Err(TemplateError::Unused {
            template: name.into(),
            placeholder: unused.to_string(),
        });
    }
    fill_used(name, template, values)
}

/// Fills the placeholders `template` has; values it does not use are allowed (for a prompt
/// spread over several sections, checked as a whole by the caller).
pub fn fill_used(
    name: &str,
    template: &str,
    values: &[(&str, &str)],
) -> Result<String, TemplateError> {
    let mut out = String::with_capacity(template.len());
    for piece in pieces(template) {
        match piece {
            Piece::Literal(t) => out.push_str(t),
            Piece::Placeholder(p) => {
                let (_, v) =
                    values
                        .iter()
                        .find(|(k, _)| *k == p)
                        .ok_or_else(|| TemplateError::Missing {
                            template: name.into(),
                            placeholder: p.into(),
                        })?;
                out.push_str(v);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fills_named_placeholders_and_leaves_other_braces() {
        let t = "Do {instruction} near {objects}. Holding: {left hand: none} {} {X} {a1}";
        let got = fill(
            "t",
            t,
            &[("instruction", "sit"), ("objects", "sofa1"), ("a1", "z")],
        )
        .unwrap();
        assert_eq!(
            got,
            "Do sit near sofa1. Holding: {left hand: none} {} {X} z"
        );
    }

    #[test]
    fn missing_and_unused_values_are_named() {
        let e = fill("refine", "{instruction} {objects}", &[("instruction", "x")]).unwrap_err();
        assert_eq!(e.to_string(), "prompt 'refine' needs a value for {objects}");
        let e = fill(
            "refine",
            "{instruction}",
            &[("instruction", "x"), ("objcts", "y")],
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "prompt 'refine' has no placeholder {objcts}");
    }

    #[test]
    fn values_are_not_re_expanded() {
        assert_eq!(fill("t", "{a}", &[("a", "{a}")]).unwrap(), "{a}");
    }
}

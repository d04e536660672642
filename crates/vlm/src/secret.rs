//! The API key: read from the environment only, never printed.

use std::fmt;

/// An API key whose `Debug` and `Display` print `<redacted>`, so it cannot leak through logs,
/// errors or saved conversations by formatting.
#[derive(Clone, PartialEq, Eq)]
pub struct ApiKey(String);

impl ApiKey {
    /// Wraps a key (empty keys are rejected: `None`).
    pub fn new(key: impl Into<String>) -> Option<Self> {
        let key = key.into();
        let key = key.trim();
        (!key.is_empty()).then(|| Self(key.to_string()))
    }

    /// Reads the key from environment variable `var`; `None` when `var` is empty or unset.
    pub fn from_env(var: &str) -> Option<Self> {
        if var.is_empty() {
            return None;
        }
        std::env::var(var).ok().and_then(Self::new)
    }

    /// The `Authorization` header value. The only way to reach the key's text.
    pub(crate) fn bearer(&self) -> String {
        format!("Bearer {}", self.0)
    }

    /// `text` with every occurrence of the key replaced by `<redacted>` (server error bodies
    /// and transport errors may echo what they were sent).
    pub fn scrub(&self, text: &str) -> String {
        text.replace(&self.0, "<redacted>")
    }
}

/// `text` scrubbed of `key` when there is one.
pub fn scrub(key: Option<&ApiKey>, text: &str) -> String {
    match key {
        Some(k) => k.scrub(text),
        None => text.to_string(),
    }
}

impl fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ApiKey(<redacted>)")
    }
}

impl fmt::Display for ApiKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("<redacted>")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formatting_never_shows_the_key() {
        let key = ApiKey::new("sk-test-123456").unwrap();
        assert!(!format!("{key:?} {key} {key:#?}").contains("sk-test-123456"));
        assert_eq!(key.scrub("echo sk-test-123456!"), "echo <redacted>!");
        assert!(ApiKey::new("  ").is_none());
    }
}

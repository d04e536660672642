//! VLM endpoint settings (`config/vlm.yaml`, ROS 2 params format or a plain mapping).

use serde::Deserialize;
use std::path::Path;
use std::time::Duration;

/// Settings of one OpenAI-compatible chat-completions endpoint.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VlmConfig {
    /// Base URL up to and including the API version, e.g. `https://api.openai.com/v1` or
    /// `http://127.0.0.1:11434/v1` (Ollama); `/chat/completions` is appended.
    pub base_url: String,
    /// Model name sent in each request.
    pub model: String,
    /// Name of the environment variable holding the API key; empty: send no key.
    pub api_key_env: String,
    /// Seconds to establish a connection.
    pub connect_timeout_s: f64,
    /// Seconds for one whole request (connect, send, wait, read).
    pub request_timeout_s: f64,
    /// Retries after the first attempt on 429, 5xx, timeouts, transport errors and unreadable bodies.
    pub max_retries: u32,
    /// Most wall seconds one planning step (an instruction, a replan) may spend asking, every
    /// stage, attempt and backoff wait included (a request outside a step gets it alone).
    /// Each attempt's timeout is cut to what is left of it, no backoff outlasts it, and once
    /// it is spent requests fail at once, so a server that accepts and never answers ends
    /// in a planner failure instead of outliving the run's time limit.
    pub planning_budget_s: f64,
    /// Seconds before the first retry; doubled on each further retry.
    pub backoff_initial_s: f64,
    /// Upper bound on one backoff wait, also on an honoured `Retry-After`.
    pub backoff_max_s: f64,
    /// Requests in flight at once, across all threads using the client.
    pub concurrency: usize,
    /// Sampling temperature; voting needs some diversity.
    pub temperature: f64,
    /// Upper bound on answer tokens (sent to the server; an answer reporting more is refused).
    pub max_tokens: u32,
    /// Most bytes of an answer's HTTP body read; a longer body is refused (and retried).
    pub max_answer_bytes: usize,
    /// Directory of prompt files overriding the shipped ones (`<stage>.txt`); empty: shipped.
    pub prompts_dir: String,
}

impl Default for VlmConfig {
    fn default() -> Self {
        Self {
            base_url: "https://api.openai.com/v1".into(),
            model: "gpt-4o".into(),
            api_key_env: "OPENAI_API_KEY".into(),
            connect_timeout_s: 10.0,
            request_timeout_s: 120.0,
            max_retries: 4,
            planning_budget_s: 240.0,
            backoff_initial_s: 1.0,
            backoff_max_s: 30.0,
            concurrency: 10,
            temperature: 0.7,
            max_tokens: 512,
            // A 512-token answer is a few kB of JSON; room for verbose server dialects.
            max_answer_bytes: 262_144,
            prompts_dir: String::new(),
        }
    }
}

/// A config file that cannot be used, with the file and the reason.
#[derive(Debug, thiserror::Error)]
#[error("VLM config {source_name}: {reason}")]
pub struct ConfigError {
    /// The file (or "<string>").
    pub source_name: String,
    /// What is wrong, naming the field.
    pub reason: String,
}

impl VlmConfig {
    /// Reads a config file: `<node>: ros__parameters: vlm: {...}` (first node with a `vlm`
    /// section), or a plain mapping of the fields.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            source_name: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_yaml(&text, &path.display().to_string())
    }

    /// Parses config text; `source_name` names it in errors.
    pub fn from_yaml(text: &str, source_name: &str) -> Result<Self, ConfigError> {
        let err = |reason: String| ConfigError {
            source_name: source_name.to_string(),
            reason,
        };
        let doc: serde_yaml::Value = serde_yaml::from_str(text).map_err(|e| err(e.to_string()))?;
        let section = ros_vlm_section(&doc).unwrap_or(doc);
        let config: Self = serde_yaml::from_value(section).map_err(|e| err(e.to_string()))?;
        config.validate().map_err(err)?;
        Ok(config)
    }

    /// Checks ranges so bad values fail at start, not mid-run.
    pub fn validate(&self) -> Result<(), String> {
        check_base_url(&self.base_url)?;
        if self.model.trim().is_empty() {
            return Err("model must not be empty".into());
        }
        for (name, v) in [
            ("connect_timeout_s", self.connect_timeout_s),
            ("request_timeout_s", self.request_timeout_s),
            ("planning_budget_s", self.planning_budget_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "{name} must be a positive number of seconds, got {v}"
                ));
            }
        }
        for (name, v) in [
            ("backoff_initial_s", self.backoff_initial_s),
            ("backoff_max_s", self.backoff_max_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "{name} must be a non-negative number of seconds, got {v}"
                ));
            }
        }
        if self.concurrency == 0 {
            return Err("concurrency must be at least 1".into());
        }
        if !(self.temperature.is_finite() && (0.0..=2.0).contains(&self.temperature)) {
            return Err(format!(
                "temperature must be in [0, 2], got {}",
                self.temperature
            ));
        }
        if self.max_tokens == 0 {
            return Err("max_tokens must be at least 1".into());
        }
        if self.max_answer_bytes == 0 {
            return Err("max_answer_bytes must be at least 1".into());
        }
        Ok(())
    }

    /// The chat-completions endpoint URL.
    pub fn completions_url(&self) -> String {
        format!("{}/chat/completions", self.base_url.trim_end_matches('/'))
    }

    /// `connect_timeout_s` as a duration.
    pub fn connect_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.connect_timeout_s)
    }

    /// `request_timeout_s` as a duration.
    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.request_timeout_s)
    }

    /// `planning_budget_s` as a duration.
    pub fn planning_budget(&self) -> Duration {
        Duration::from_secs_f64(self.planning_budget_s)
    }

    /// The wait before retry number `retry` (0-based): initial × 2^retry, at most `backoff_max_s`.
    pub fn backoff(&self, retry: u32) -> Duration {
        let secs = self.backoff_initial_s * 2f64.powi(retry.min(30) as i32);
        Duration::from_secs_f64(secs.min(self.backoff_max_s))
    }
}

/// Checks a base URL: `http://` or `https://`, and no credentials in it. A `user:password@`
/// would be shown wherever the URL is (terminal, logs, summary.json) and the HTTP client
/// would send it as Basic auth in place of the key, so it is refused; the error shows the
/// URL with the credentials as `***`.
pub fn check_base_url(url: &str) -> Result<(), String> {
    if !(url.starts_with("http://") || url.starts_with("https://")) {
        return Err(format!(
            "base_url '{}' must start with http:// or https://",
            redact_url(url)
        ));
    }
    if userinfo(url).is_some() {
        return Err(format!(
            "base_url '{}' holds credentials (user:password@): they are not accepted, \
             as they would be shown and saved with the URL; give the key in the environment \
             variable that api_key_env names instead",
            redact_url(url)
        ));
    }
    Ok(())
}

/// `url` with the userinfo of its authority (`user:password@`) replaced by `***`, for
/// anything shown or saved; URLs without one are returned unchanged.
pub fn redact_url(url: &str) -> String {
    match userinfo(url) {
        Some((start, end)) => format!("{}***{}", &url[..start], &url[end..]),
        None => url.to_string(),
    }
}

/// The byte range of the userinfo in `url`'s authority (before its last `@`), if any.
fn userinfo(url: &str) -> Option<(usize, usize)> {
    let start = url.find("://").map_or(0, |i| i + 3);
    let authority_len = url[start..]
        .find(['/', '?', '#'])
        .unwrap_or(url.len() - start);
    let at = url[start..start + authority_len].rfind('@')?;
    Some((start, start + at))
}

/// The `vlm` mapping under the first `<node>: ros__parameters:` that has one.
fn ros_vlm_section(doc: &serde_yaml::Value) -> Option<serde_yaml::Value> {
    doc.as_mapping()?
        .values()
        .filter_map(|node| node.get("ros__parameters")?.get("vlm").cloned())
        .next()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_ros_params_format_and_plain_mapping() {
        let ros = "compiler:\n  ros__parameters:\n    vlm:\n      model: qwen2.5-vl\n      max_tokens: 300\n";
        let c = VlmConfig::from_yaml(ros, "t").unwrap();
        assert_eq!((c.model.as_str(), c.max_tokens), ("qwen2.5-vl", 300));
        let plain = "base_url: http://127.0.0.1:8000/v1/\nmodel: m\n";
        let c = VlmConfig::from_yaml(plain, "t").unwrap();
        assert_eq!(
            c.completions_url(),
            "http://127.0.0.1:8000/v1/chat/completions"
        );
    }

    #[test]
    fn bad_fields_are_named() {
        let e = VlmConfig::from_yaml("model: m\ntemprature: 0.1\n", "vlm.yaml").unwrap_err();
        assert!(
            e.to_string().contains("vlm.yaml") && e.to_string().contains("temprature"),
            "{e}"
        );
        let e = VlmConfig::from_yaml("concurrency: 0\n", "vlm.yaml").unwrap_err();
        assert!(e.to_string().contains("concurrency"), "{e}");
        let e = VlmConfig::from_yaml("base_url: ftp://x\n", "vlm.yaml").unwrap_err();
        assert!(e.to_string().contains("base_url"), "{e}");
    }

    #[test]
    fn regression_credentials_in_the_base_url_are_refused_and_never_shown() {
        let secret = "http://user:s3cret@127.0.0.1:9/v1";
        let c = VlmConfig {
            base_url: secret.into(),
            ..Default::default()
        };
        let e = c.validate().unwrap_err();
        assert!(
            e.contains("credentials") && e.contains("http://***@127.0.0.1:9/v1"),
            "{e}"
        );
        assert!(!e.contains("s3cret") && !e.contains("//user"), "{e}");
        let e = VlmConfig::from_yaml(&format!("base_url: {secret}\n"), "vlm.yaml").unwrap_err();
        assert!(!e.to_string().contains("s3cret"), "{e}");
        let e = check_base_url("ftp://u:pw@host/v1").unwrap_err();
        assert!(e.contains("ftp://***@host/v1") && !e.contains("pw"), "{e}");
        // An '@' after the authority is no credential.
        assert_eq!(check_base_url("http://127.0.0.1:9/v1/@x"), Ok(()));
        assert_eq!(redact_url("https://a:b@h/v1?x=@"), "https://***@h/v1?x=@");
        assert_eq!(redact_url("https://tok@h"), "https://***@h");
        assert_eq!(redact_url("http://h/v1"), "http://h/v1");
    }

    #[test]
    fn backoff_doubles_and_is_capped() {
        let c = VlmConfig {
            backoff_initial_s: 0.5,
            backoff_max_s: 3.0,
            ..Default::default()
        };
        let waits: Vec<f64> = (0..5).map(|r| c.backoff(r).as_secs_f64()).collect();
        assert_eq!(waits, vec![0.5, 1.0, 2.0, 3.0, 3.0]);
    }

    #[test]
    fn shipped_config_file_is_valid() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/vlm.yaml");
        VlmConfig::from_file(&path).unwrap();
    }
}

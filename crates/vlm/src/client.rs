//! The blocking OpenAI-compatible chat-completions client: timeouts, bounded retries with
//! exponential backoff, a shared concurrency limit, and N parallel instances for voting.

use crate::chat::{answer_text, Conversation};
use crate::config::VlmConfig;
use crate::secret::{scrub, ApiKey};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Why a request produced no answer. Messages never contain the API key.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum VlmError {
    /// The client could not be built (bad TLS setup, bad config).
    #[error("VLM client setup: {0}")]
    Setup(String),
    /// The server answered with a status that retrying cannot fix (400, 401, 404, ...).
    #[error("VLM server {url} answered HTTP {status}: {body}")]
    Rejected {
        /// The endpoint.
        url: String,
        /// The HTTP status code.
        status: u16,
        /// The start of the response body.
        body: String,
    },
    /// The server answered with a redirect. Redirects are not followed: one to another
    /// host would receive the prompt, its images and the key, so the base URL must name the
    /// final endpoint.
    #[error(
        "VLM server {url} answered HTTP {status} redirecting to {location}; redirects are not \
         followed: set base_url to the final endpoint"
    )]
    Redirected {
        /// The endpoint.
        url: String,
        /// The HTTP status code (301, 302, 303, 307, 308).
        status: u16,
        /// The `Location` header, credentials redacted (`(none)` when missing).
        location: String,
    },
    /// Every attempt failed with a retryable fault; the last one is given.
    #[error("VLM server {url} gave no usable answer after {attempts} attempts; last: {last}")]
    GaveUp {
        /// The endpoint.
        url: String,
        /// Attempts made (1 + retries).
        attempts: u32,
        /// The last fault.
        last: String,
    },
    /// The planning step's budget (`planning_budget_s`) was spent before an answer came.
    #[error(
        "VLM server {url} gave no usable answer within the planning budget of {budget} \
         (planning_budget_s) after {attempts} attempt(s); last: {last}"
    )]
    OutOfBudget {
        /// The endpoint.
        url: String,
        /// The budget, e.g. `240 s`.
        budget: String,
        /// Attempts made.
        attempts: u32,
        /// The last fault (or why no attempt was made).
        last: String,
    },
}

/// A failed attempt that will be retried, as reported to the retry hook.
#[derive(Debug, Clone, PartialEq)]
pub struct RetryNote {
    /// The attempt that failed, from 1.
    pub attempt: u32,
    /// Attempts allowed in all (1 + `max_retries`).
    pub of: u32,
    /// Why it failed (never holds the key).
    pub reason: String,
    /// The wait before the next attempt.
    pub wait: Duration,
}

/// Called (from the requesting thread) for every failed attempt that is retried.
pub type RetryHook = Arc<dyn Fn(&RetryNote) + Send + Sync>;

/// One answer with what it took to get it.
#[derive(Debug, Clone, PartialEq)]
pub struct Completion {
    /// The answer text.
    pub text: String,
    /// HTTP attempts made (1 when the first succeeded).
    pub attempts: u32,
    /// Wall time from the first attempt to the answer, waits included.
    pub latency: Duration,
}

/// A retryable fault of one attempt, with the server's `Retry-After` when it gave one.
struct Retryable {
    reason: String,
    retry_after: Option<Duration>,
}

/// One attempt's outcome.
enum Attempt {
    Answer(String),
    Retry(Retryable),
    Fatal(VlmError),
}

/// Counting semaphore: at most `limit` requests in flight across threads.
struct Gate {
    in_flight: Mutex<usize>,
    freed: Condvar,
    limit: usize,
}

impl Gate {
    fn run<T>(&self, f: impl FnOnce() -> T) -> T {
        let mut n = self.in_flight.lock().unwrap_or_else(|e| e.into_inner());
        while *n >= self.limit {
            n = self.freed.wait(n).unwrap_or_else(|e| e.into_inner());
        }
        *n += 1;
        drop(n);
        let out = f();
        *self.in_flight.lock().unwrap_or_else(|e| e.into_inner()) -= 1;
        self.freed.notify_one();
        out
    }
}

/// A chat-completions client for one endpoint; share it by reference across threads.
pub struct VlmClient {
    config: VlmConfig,
    key: Option<ApiKey>,
    http: reqwest::blocking::Client,
    gate: Gate,
    /// End of the current planning step's budget ([`VlmClient::start_budget`]).
    deadline: Mutex<Option<Instant>>,
    on_retry: Option<RetryHook>,
}

impl std::fmt::Debug for VlmClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VlmClient")
            .field("config", &self.config)
            .field("key", &self.key)
            .finish()
    }
}

impl VlmClient {
    /// A client reading its API key from the environment variable the config names.
    pub fn from_env(config: VlmConfig) -> Result<Self, VlmError> {
        let key = ApiKey::from_env(&config.api_key_env);
        Self::new(config, key)
    }

    /// A client with an explicit key (`None`: no `Authorization` header).
    pub fn new(config: VlmConfig, key: Option<ApiKey>) -> Result<Self, VlmError> {
        config.validate().map_err(VlmError::Setup)?;
        // No redirects: reqwest would follow them to any host, re-sending a 307's body (the
        // prompt with its images) and possibly the key; the 3xx is reported instead.
        let http = reqwest::blocking::Client::builder()
            .connect_timeout(config.connect_timeout())
            .timeout(config.request_timeout())
            .redirect(reqwest::redirect::Policy::none())
            .build()
            .map_err(|e| VlmError::Setup(e.to_string()))?;
        let gate = Gate {
            in_flight: Mutex::new(0),
            freed: Condvar::new(),
            limit: config.concurrency,
        };
        Ok(Self {
            config,
            key,
            http,
            gate,
            deadline: Mutex::new(None),
            on_retry: None,
        })
    }

    /// Calls `hook` for every failed attempt that is retried (the compiler shows them on
    /// `/status_text`).
    pub fn set_retry_hook(&mut self, hook: RetryHook) {
        self.on_retry = Some(hook);
    }

    /// Starts a planning step: every request until the next call shares one budget of
    /// `planning_budget_s` from now.
    pub fn start_budget(&self) {
        *self.deadline.lock().unwrap_or_else(|e| e.into_inner()) =
            Some(Instant::now() + self.config.planning_budget());
    }

    /// The settings in use.
    pub fn config(&self) -> &VlmConfig {
        &self.config
    }

    /// The key, for scrubbing text the caller saves.
    pub fn key(&self) -> Option<&ApiKey> {
        self.key.as_ref()
    }

    /// Asks once (with retries) and returns the answer text.
    pub fn complete(&self, conversation: &Conversation) -> Result<Completion, VlmError> {
        let c = &self.config;
        let body = conversation.request_body(&c.model, c.temperature, c.max_tokens);
        let url = c.completions_url();
        let start = Instant::now();
        // The step's budget, else one of its own for this request.
        let deadline = self
            .deadline
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .unwrap_or(start + c.planning_budget());
        let out_of_budget = |attempts, last: String| VlmError::OutOfBudget {
            url: url.clone(),
            budget: format!("{} s", c.planning_budget_s),
            attempts,
            last,
        };
        let mut attempts = 0;
        let mut last = "no attempt made: the budget was already spent".to_string();
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left < Duration::from_millis(10) {
                return Err(out_of_budget(attempts, last));
            }
            attempts += 1;
            let timeout = c.request_timeout().min(left);
            let fault = match self.gate.run(|| self.attempt(&url, &body, timeout)) {
                Attempt::Answer(text) => {
                    return Ok(Completion {
                        text,
                        attempts,
                        latency: start.elapsed(),
                    })
                }
                Attempt::Fatal(e) => return Err(e),
                Attempt::Retry(fault) => fault,
            };
            if attempts > c.max_retries {
                return Err(VlmError::GaveUp {
                    url,
                    attempts,
                    last: fault.reason,
                });
            }
            let wait = fault.retry_after.map_or(c.backoff(attempts - 1), |d| {
                d.min(Duration::from_secs_f64(c.backoff_max_s))
            });
            if Instant::now() + wait >= deadline {
                return Err(out_of_budget(attempts, fault.reason));
            }
            tracing::warn!(%url, attempt = attempts, wait_s = wait.as_secs_f64(), reason = %fault.reason, "VLM request failed, retrying");
            if let Some(hook) = &self.on_retry {
                hook(&RetryNote {
                    attempt: attempts,
                    of: c.max_retries + 1,
                    reason: fault.reason.clone(),
                    wait,
                });
            }
            last = fault.reason;
            std::thread::sleep(wait);
        }
    }

    /// Asks `n` independent instances at once (n requests, not the `n` parameter, which many
    /// servers ignore); results are in instance order.
    pub fn complete_many(
        &self,
        conversations: &[Conversation],
    ) -> Vec<Result<Completion, VlmError>> {
        std::thread::scope(|s| {
            let handles: Vec<_> = conversations
                .iter()
                .map(|c| s.spawn(move || self.complete(c)))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(VlmError::Setup("VLM request thread panicked".into()))
                    })
                })
                .collect()
        })
    }

    fn attempt(&self, url: &str, body: &serde_json::Value, timeout: Duration) -> Attempt {
        let mut request = self.http.post(url).json(body).timeout(timeout);
        if let Some(key) = &self.key {
            request = request.header(reqwest::header::AUTHORIZATION, key.bearer());
        }
        let retry = |reason: String, retry_after| {
            Attempt::Retry(Retryable {
                reason: scrub(self.key.as_ref(), &reason),
                retry_after,
            })
        };
        let response = match request.send() {
            Ok(r) => r,
            Err(e) => {
                let kind = if e.is_timeout() {
                    "timed out"
                } else {
                    "transport error"
                };
                return retry(format!("{kind}: {}", e.without_url()), None);
            }
        };
        let status = response.status().as_u16();
        let retry_after = response
            .headers()
            .get(reqwest::header::RETRY_AFTER)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .map(Duration::from_secs_f64);
        if (300..400).contains(&status) {
            return Attempt::Fatal(self.redirected(url, status, &response));
        }
        let text = match read_body(response, self.config.max_answer_bytes) {
            Ok(t) => t,
            Err(reason) => return retry(reason, None),
        };
        let excerpt = scrub(self.key.as_ref(), &excerpt(&text));
        if status == 429 || (500..600).contains(&status) {
            return retry(format!("HTTP {status}: {excerpt}"), retry_after);
        }
        if !(200..300).contains(&status) {
            return Attempt::Fatal(VlmError::Rejected {
                url: url.to_string(),
                status,
                body: excerpt,
            });
        }
        let json: serde_json::Value = match serde_json::from_str(&text) {
            Ok(v) => v,
            Err(e) => return retry(format!("body is not JSON ({e}): {excerpt}"), None),
        };
        if let Err(reason) = check_tokens(&json, self.config.max_tokens) {
            return retry(reason, None);
        }
        match answer_text(&json) {
            Ok(answer) => Attempt::Answer(answer),
            Err(reason) => retry(format!("{reason}: {excerpt}"), None),
        }
    }

    /// The error for a 3xx answer, naming its status and where it pointed.
    fn redirected(
        &self,
        url: &str,
        status: u16,
        response: &reqwest::blocking::Response,
    ) -> VlmError {
        let location = response
            .headers()
            .get(reqwest::header::LOCATION)
            .map_or_else(
                || "(none)".to_string(),
                |v| String::from_utf8_lossy(v.as_bytes()).into_owned(),
            );
        let location = scrub(
            self.key.as_ref(),
            &excerpt(&crate::config::redact_url(&location)),
        );
        VlmError::Redirected {
            url: url.to_string(),
            status,
            location,
        }
    }
}

/// The body as text, read up to `limit` bytes: a server that sends more (a runaway or
/// hostile answer) is cut off there instead of filling memory, and named with the limit.
fn read_body(response: reqwest::blocking::Response, limit: usize) -> Result<String, String> {
    let over =
        |n: String| format!("the answer body ({n} bytes) is over max_answer_bytes = {limit} bytes");
    if let Some(n) = response.content_length().filter(|&n| n > limit as u64) {
        return Err(over(n.to_string()));
    }
    let mut bytes = Vec::new();
    let mut capped = std::io::Read::take(response, limit as u64 + 1);
    std::io::Read::read_to_end(&mut capped, &mut bytes)
        .map_err(|e| format!("reading the body failed: {e}"))?;
    if bytes.len() > limit {
        return Err(over(format!("more than {limit}")));
    }
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// A server that reports spending more completion tokens than `max_tokens` ignored the
/// limit; its answer is not used (the body limit bounds servers that report nothing).
fn check_tokens(json: &serde_json::Value, max_tokens: u32) -> Result<(), String> {
    let used = json
        .get("usage")
        .and_then(|u| u.get("completion_tokens"))
        .and_then(serde_json::Value::as_u64);
    match used {
        Some(n) if n > u64::from(max_tokens) => Err(format!(
            "the answer used {n} completion tokens, over max_tokens = {max_tokens}"
        )),
        _ => Ok(()),
    }
}

/// The first 200 characters of a body, for error messages; control characters become U+FFFD
/// so a binary body cannot garble logs.
fn excerpt(text: &str) -> String {
    let mut s: String = text
        .chars()
        .take(200)
        .map(|c| {
            if c.is_control() && c != '\n' {
                '\u{fffd}'
            } else {
                c
            }
        })
        .collect();
    if text.chars().count() > 200 {
        s.push('…');
    }
    s
}

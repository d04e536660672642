//! A scripted OpenAI-compatible chat-completions server on 127.0.0.1 for tests: answers
//! each request from a script (first rule whose text matches → its next reply; the last
//! reply of a rule repeats), can fail with status codes, redirect, stall past timeouts, hang
//! or send garbage, and records every request with its prompt text and decoded images.

use base64::Engine as _;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the server sends for one request.
#[derive(Debug, Clone)]
pub enum Reply {
    /// HTTP 200 with a chat completion whose content is this text.
    Answer(String),
    /// This HTTP status with an error body, and a `Retry-After` header when given.
    Status(u16, Option<String>),
    /// Waits, then sends the inner reply (the client may have timed out by then).
    Delay(Duration, Box<Reply>),
    /// Accepts the request and never answers: the connection is held open, silent, until
    /// the client gives up or the server stops (a VLM server that hangs).
    Hang,
    /// HTTP 200 with this exact body (garbage, or another server dialect).
    Raw(String),
    /// This HTTP status with the request's headers as the body (a proxy that echoes what it
    /// was sent, API key included).
    EchoHeaders(u16),
    /// HTTP 200 with this exact body and no `Content-Length`: the body ends when the
    /// connection closes (a server streaming an answer of unknown size).
    Unsized(String),
    /// This redirect status (301, 302, 307, ...) with a `Location` header.
    Redirect(u16, String),
    /// An answer made from the request: `answer` with `{}` replaced by the number that
    /// follows the first `after` in the request's text (e.g. the first label a prompt lists).
    NumberAfter {
        /// Text just before the number.
        after: String,
        /// The answer, `{}` standing for the number.
        answer: String,
    },
}

impl Reply {
    /// An answer.
    pub fn answer(text: impl Into<String>) -> Self {
        Reply::Answer(text.into())
    }
}

/// Which text of a request a rule looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scope {
    Whole,
    LastMessage,
}

#[derive(Debug)]
struct Rule {
    contains: String,
    scope: Scope,
    replies: Vec<Reply>,
    served: usize,
}

/// The script: rules tried in order, then the fallback.
#[derive(Debug)]
pub struct Script {
    rules: Vec<Rule>,
    fallback: Reply,
}

impl Default for Script {
    fn default() -> Self {
        Self {
            rules: Vec::new(),
            fallback: Reply::Status(404, None),
        }
    }
}

impl Script {
    /// An empty script (unmatched requests get 404).
    pub fn new() -> Self {
        Self::default()
    }

    /// Requests whose text (all messages) contains `text` get `replies` in turn, then the last again.
    pub fn on(self, text: &str, replies: impl IntoIterator<Item = Reply>) -> Self {
        self.rule(text, Scope::Whole, replies)
    }

    /// Like [`Script::on`], looking only at the last message (multi-round conversations).
    pub fn on_last(self, text: &str, replies: impl IntoIterator<Item = Reply>) -> Self {
        self.rule(text, Scope::LastMessage, replies)
    }

    /// The reply to requests no rule matches.
    pub fn otherwise(mut self, reply: Reply) -> Self {
        self.fallback = reply;
        self
    }

    fn rule(mut self, text: &str, scope: Scope, replies: impl IntoIterator<Item = Reply>) -> Self {
        let replies: Vec<Reply> = replies.into_iter().collect();
        assert!(!replies.is_empty(), "a rule needs at least one reply");
        self.rules.push(Rule {
            contains: text.to_string(),
            scope,
            replies,
            served: 0,
        });
        self
    }

    /// The reply for a request and the index of the rule that gave it.
    fn reply_for(&mut self, request: &RecordedRequest) -> (Reply, Option<usize>) {
        let whole = request.all_text();
        let last = request
            .messages
            .last()
            .map(|(_, t)| t.as_str())
            .unwrap_or("");
        for (i, rule) in self.rules.iter_mut().enumerate() {
            let text = if rule.scope == Scope::Whole {
                whole.as_str()
            } else {
                last
            };
            if text.contains(&rule.contains) {
                let reply = rule.replies[rule.served.min(rule.replies.len() - 1)].clone();
                rule.served += 1;
                return (reply, Some(i));
            }
        }
        (self.fallback.clone(), None)
    }
}

/// One request as the server saw it.
#[derive(Debug, Clone)]
pub struct RecordedRequest {
    /// Request path (`/v1/chat/completions`).
    pub path: String,
    /// Headers, names lower-cased.
    pub headers: Vec<(String, String)>,
    /// The JSON body (`Null` when it was not JSON).
    pub body: Value,
    /// (role, text parts joined) per message.
    pub messages: Vec<(String, String)>,
    /// Decoded bytes of every `image_url` data URL, in order.
    pub images: Vec<Vec<u8>>,
    /// Which script rule answered (`None`: the fallback).
    pub rule: Option<usize>,
    /// When the request arrived.
    pub received: Instant,
}

impl RecordedRequest {
    /// All message texts joined.
    pub fn all_text(&self) -> String {
        self.messages
            .iter()
            .map(|(_, t)| t.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// A header's value.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// The running server; stops when dropped.
pub struct ScriptedServer {
    addr: SocketAddr,
    requests: Arc<Mutex<Vec<RecordedRequest>>>,
    stop: Arc<AtomicBool>,
    load: Arc<Load>,
    accept: Option<JoinHandle<()>>,
}

/// Requests being answered now, and the most at once so far.
#[derive(Debug, Default)]
struct Load {
    now: AtomicUsize,
    peak: AtomicUsize,
}

impl ScriptedServer {
    /// Binds 127.0.0.1 on a free port and serves `script`.
    pub fn start(script: Script) -> std::io::Result<Self> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let requests = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let script = Arc::new(Mutex::new(script));
        let load = Arc::new(Load::default());
        let (reqs, stopping, server_load) = (requests.clone(), stop.clone(), load.clone());
        let accept = std::thread::spawn(move || {
            while !stopping.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((stream, _)) => {
                        let (script, reqs, load, stop) = (
                            script.clone(),
                            reqs.clone(),
                            server_load.clone(),
                            stopping.clone(),
                        );
                        std::thread::spawn(move || serve(stream, &script, &reqs, &load, &stop));
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        std::thread::sleep(Duration::from_millis(2));
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(2)),
                }
            }
        });
        Ok(Self {
            addr,
            requests,
            stop,
            load,
            accept: Some(accept),
        })
    }

    /// The base URL to configure a client with (`http://127.0.0.1:<port>/v1`).
    pub fn base_url(&self) -> String {
        format!("http://{}/v1", self.addr)
    }

    /// The most requests that were being answered at the same moment.
    pub fn peak_in_flight(&self) -> usize {
        self.load.peak.load(Ordering::SeqCst)
    }

    /// The requests received so far, in arrival order.
    pub fn requests(&self) -> Vec<RecordedRequest> {
        self.requests
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

impl Drop for ScriptedServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.accept.take() {
            let _ = h.join();
        }
    }
}

/// Reads one HTTP/1.1 request, records it, answers from the script, closes.
fn serve(
    stream: TcpStream,
    script: &Mutex<Script>,
    requests: &Mutex<Vec<RecordedRequest>>,
    load: &Load,
    stop: &AtomicBool,
) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(10)));
    let Some((path, headers, raw_body)) = read_request(&stream) else {
        return;
    };
    let now = load.now.fetch_add(1, Ordering::SeqCst) + 1;
    load.peak.fetch_max(now, Ordering::SeqCst);
    let mut request = parse_body(path, headers, &raw_body);
    let (mut reply, rule) = script
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .reply_for(&request);
    resolve(&mut reply, &request.all_text());
    request.rule = rule;
    let echoed: String = request
        .headers
        .iter()
        .map(|(k, v)| format!("{k}: {v}\n"))
        .collect();
    let model = request
        .body
        .get("model")
        .and_then(Value::as_str)
        .unwrap_or("scripted")
        .to_string();
    let seq = {
        let mut all = requests.lock().unwrap_or_else(|e| e.into_inner());
        all.push(request);
        all.len()
    };
    if matches!(reply, Reply::Hang) {
        // Silent until the client hangs up (a read sees the end) or the server stops.
        let _ = stream.set_read_timeout(Some(Duration::from_millis(20)));
        let mut probe = [0u8; 64];
        while !stop.load(Ordering::Relaxed) {
            match (&stream).read(&mut probe) {
                Ok(0) => break,
                Ok(_) => {}
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(_) => break,
            }
        }
    } else {
        send(stream, &reply, &model, seq, &echoed);
    }
    load.now.fetch_sub(1, Ordering::SeqCst);
}

/// Path, headers (names lower-cased) and body of a request.
type RawRequest = (String, Vec<(String, String)>, Vec<u8>);

/// Fills [`Reply::NumberAfter`] (also inside a delay) from the request's text.
fn resolve(reply: &mut Reply, text: &str) {
    match reply {
        Reply::Delay(_, inner) => resolve(inner, text),
        Reply::NumberAfter { after, answer } => {
            let number: String = text
                .split_once(after.as_str())
                .map(|(_, rest)| rest.chars().take_while(char::is_ascii_digit).collect())
                .unwrap_or_default();
            *reply = Reply::Answer(answer.replace("{}", &number));
        }
        _ => {}
    }
}

fn read_request(stream: &TcpStream) -> Option<RawRequest> {
    let mut reader = BufReader::new(stream);
    let mut line = String::new();
    reader.read_line(&mut line).ok()?;
    let path = line.split_whitespace().nth(1)?.to_string();
    let mut headers = Vec::new();
    loop {
        line.clear();
        if reader.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        if let Some((k, v)) = l.split_once(':') {
            headers.push((k.trim().to_lowercase(), v.trim().to_string()));
        }
    }
    let len: usize = headers
        .iter()
        .find(|(k, _)| k == "content-length")
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(0);
    let mut body = vec![0u8; len];
    reader.read_exact(&mut body).ok()?;
    Some((path, headers, body))
}

fn parse_body(path: String, headers: Vec<(String, String)>, raw: &[u8]) -> RecordedRequest {
    let body: Value = serde_json::from_slice(raw).unwrap_or(Value::Null);
    let mut messages = Vec::new();
    let mut images = Vec::new();
    for m in body
        .get("messages")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        let role = m
            .get("role")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        let text = match m.get("content") {
            Some(Value::String(s)) => s.clone(),
            Some(Value::Array(parts)) => {
                let mut texts = Vec::new();
                for p in parts {
                    if let Some(t) = p.get("text").and_then(Value::as_str) {
                        texts.push(t.to_string());
                    }
                    let url = p
                        .get("image_url")
                        .and_then(|u| u.get("url"))
                        .and_then(Value::as_str);
                    if let Some(b64) = url.and_then(|u| u.split_once("base64,")).map(|(_, b)| b) {
                        images.push(
                            base64::engine::general_purpose::STANDARD
                                .decode(b64)
                                .unwrap_or_default(),
                        );
                    }
                }
                texts.join("\n")
            }
            _ => String::new(),
        };
        messages.push((role, text));
    }
    RecordedRequest {
        path,
        headers,
        body,
        messages,
        images,
        rule: None,
        received: Instant::now(),
    }
}

fn send(mut stream: TcpStream, reply: &Reply, model: &str, seq: usize, echoed: &str) {
    let (status, extra, body) = match reply {
        Reply::Delay(d, inner) => {
            std::thread::sleep(*d);
            return send(stream, inner, model, seq, echoed);
        }
        Reply::Answer(text) => {
            let body = json!({
                "id": format!("scripted-{seq}"), "object": "chat.completion", "created": 0, "model": model,
                "choices": [{"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop"}],
                "usage": {"prompt_tokens": 0, "completion_tokens": 0, "total_tokens": 0},
            });
            (200, String::new(), body.to_string())
        }
        Reply::Status(code, retry_after) => {
            let extra = retry_after
                .as_ref()
                .map(|r| format!("Retry-After: {r}\r\n"))
                .unwrap_or_default();
            (
                *code,
                extra,
                json!({"error": {"message": format!("scripted status {code}")}}).to_string(),
            )
        }
        Reply::Raw(body) => (200, String::new(), body.clone()),
        Reply::Unsized(body) => {
            let head = "HTTP/1.1 200 Scripted\r\nContent-Type: application/json\r\nConnection: close\r\n\r\n";
            let _ = stream
                .write_all(head.as_bytes())
                .and_then(|_| stream.write_all(body.as_bytes()));
            let _ = stream.flush();
            return;
        }
        Reply::EchoHeaders(code) => (*code, String::new(), echoed.to_string()),
        Reply::Redirect(code, location) => (
            *code,
            format!("Location: {location}\r\n"),
            json!({"error": {"message": "moved"}}).to_string(),
        ),
        Reply::NumberAfter { .. } => unreachable!("resolved before sending"),
        Reply::Hang => return,
    };
    let head = format!(
        "HTTP/1.1 {status} Scripted\r\nContent-Type: application/json\r\nContent-Length: {}\r\n{extra}Connection: close\r\n\r\n",
        body.len()
    );
    let _ = stream
        .write_all(head.as_bytes())
        .and_then(|_| stream.write_all(body.as_bytes()));
    let _ = stream.flush();
}

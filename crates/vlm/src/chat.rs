//! Conversations in the OpenAI chat format: messages of text and PNG image parts.

use base64::Engine as _;
use serde_json::{json, Value};

/// Who speaks a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Instructions framing the task.
    System,
    /// The question side (the compiler).
    User,
    /// The model's side (few-shot examples and earlier answers).
    Assistant,
}

impl Role {
    /// The wire name.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::System => "system",
            Role::User => "user",
            Role::Assistant => "assistant",
        }
    }
}

/// A PNG image attached to a message.
#[derive(Clone, PartialEq, Eq)]
pub struct PngImage {
    /// Short name used for saved files and transcripts (e.g. `anchor_view_2`).
    pub name: String,
    /// The encoded PNG file.
    pub bytes: Vec<u8>,
}

/// The 8-byte signature every PNG file starts with.
pub const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

impl PngImage {
    /// An image from PNG bytes; errors (naming the image) when the bytes are not a PNG file.
    pub fn new(name: impl Into<String>, bytes: Vec<u8>) -> Result<Self, String> {
        let name = name.into();
        if !bytes.starts_with(&PNG_SIGNATURE) {
            return Err(format!("image '{name}' is not a PNG file"));
        }
        Ok(Self { name, bytes })
    }

    /// The `data:` URL carrying the image inline.
    pub fn data_url(&self) -> String {
        format!(
            "data:image/png;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bytes)
        )
    }
}

impl std::fmt::Debug for PngImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PngImage({}, {} bytes)", self.name, self.bytes.len())
    }
}

/// One piece of a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Part {
    /// Plain text.
    Text(String),
    /// An inline image.
    Image(PngImage),
}

/// One message of a conversation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// The speaker.
    pub role: Role,
    /// Text and images, in order.
    pub parts: Vec<Part>,
}

impl Message {
    /// A text-only message.
    pub fn text(role: Role, text: impl Into<String>) -> Self {
        Self {
            role,
            parts: vec![Part::Text(text.into())],
        }
    }

    /// The text parts joined (images left out).
    pub fn joined_text(&self) -> String {
        self.parts
            .iter()
            .filter_map(|p| match p {
                Part::Text(t) => Some(t.as_str()),
                Part::Image(_) => None,
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// The images, in order.
    pub fn images(&self) -> impl Iterator<Item = &PngImage> {
        self.parts.iter().filter_map(|p| match p {
            Part::Image(i) => Some(i),
            Part::Text(_) => None,
        })
    }

    /// The wire form: a plain string when text-only (accepted by every server), else a
    /// list of `text` / `image_url` parts.
    fn to_json(&self) -> Value {
        let content = if self.images().next().is_none() {
            Value::String(self.joined_text())
        } else {
            Value::Array(
                self.parts
                    .iter()
                    .map(|p| match p {
                        Part::Text(t) => json!({"type": "text", "text": t}),
                        Part::Image(i) => {
                            json!({"type": "image_url", "image_url": {"url": i.data_url()}})
                        }
                    })
                    .collect(),
            )
        };
        json!({"role": self.role.as_str(), "content": content})
    }
}

/// An ordered list of messages sent as one request.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Conversation {
    /// The messages, oldest first.
    pub messages: Vec<Message>,
}

impl Conversation {
    /// Appends a message.
    pub fn push(&mut self, message: Message) {
        self.messages.push(message);
    }

    /// The chat-completions request body.
    pub fn request_body(&self, model: &str, temperature: f64, max_tokens: u32) -> Value {
        json!({
            "model": model,
            "messages": self.messages.iter().map(Message::to_json).collect::<Vec<_>>(),
            "temperature": temperature,
            "max_tokens": max_tokens,
            "stream": false,
        })
    }

    /// A readable transcript; images appear as `[image: <file>]` where `file_of` names them.
    pub fn transcript(&self, file_of: impl Fn(&PngImage) -> String) -> String {
        let mut out = String::new();
        for m in &self.messages {
            out.push_str(&format!("### {}\n", m.role.as_str()));
            for p in &m.parts {
                match p {
                    Part::Text(t) => out.push_str(t),
                    Part::Image(i) => out.push_str(&format!("[image: {}]", file_of(i))),
                }
                out.push('\n');
            }
            out.push('\n');
        }
        out
    }
}

/// The answer text of a chat-completions response, tolerant of server dialects: OpenAI and
/// vLLM (`choices[0].message.content` as a string or a list of text parts), legacy
/// completions (`choices[0].text`), Ollama's native `message.content`. Extra fields are ignored.
pub fn answer_text(body: &Value) -> Result<String, String> {
    if let Some(err) = body.get("error") {
        let msg = err
            .get("message")
            .and_then(Value::as_str)
            .map(str::to_string);
        return Err(format!(
            "server reported an error: {}",
            msg.unwrap_or_else(|| err.to_string())
        ));
    }
    let choice = body.get("choices").and_then(|c| c.get(0));
    let message = choice
        .and_then(|c| c.get("message"))
        .or_else(|| body.get("message"));
    let content = message
        .and_then(|m| m.get("content"))
        .or_else(|| choice.and_then(|c| c.get("text")))
        .ok_or("response has no choices[0].message.content")?;
    match content {
        Value::String(s) => Ok(s.clone()),
        Value::Array(parts) => {
            let texts: Vec<&str> = parts
                .iter()
                .filter_map(|p| p.get("text").and_then(Value::as_str).or_else(|| p.as_str()))
                .collect();
            if texts.is_empty() {
                Err("response content has no text part".into())
            } else {
                Ok(texts.join(""))
            }
        }
        Value::Null => Err("response content is null (refusal or tool call?)".into()),
        other => Err(format!("response content is not text: {other}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png() -> Vec<u8> {
        let mut v = PNG_SIGNATURE.to_vec();
        v.extend_from_slice(b"rest");
        v
    }

    #[test]
    fn text_only_messages_are_plain_strings_images_are_data_urls() {
        let mut c = Conversation::default();
        c.push(Message::text(Role::System, "be brief"));
        c.push(Message {
            role: Role::User,
            parts: vec![
                Part::Text("look".into()),
                Part::Image(PngImage::new("v0", png()).unwrap()),
            ],
        });
        let body = c.request_body("m", 0.5, 10);
        assert_eq!(body["messages"][0]["content"], "be brief");
        let url = body["messages"][1]["content"][1]["image_url"]["url"]
            .as_str()
            .unwrap();
        let b64 = url.strip_prefix("data:image/png;base64,").unwrap();
        assert_eq!(
            base64::engine::general_purpose::STANDARD
                .decode(b64)
                .unwrap(),
            png()
        );
        assert!(PngImage::new("x", b"GIF89a".to_vec())
            .unwrap_err()
            .contains("'x'"));
    }

    #[test]
    fn answer_text_accepts_server_dialects() {
        let openai = json!({"id": 1, "choices": [{"message": {"role": "assistant", "content": "a"}}], "usage": {}});
        let parts = json!({"choices": [{"message": {"content": [{"type": "text", "text": "b"}]}}]});
        let legacy = json!({"choices": [{"text": "c"}]});
        let ollama = json!({"model": "x", "message": {"content": "d"}, "done": true});
        let got: Vec<String> = [openai, parts, legacy, ollama]
            .iter()
            .map(|b| answer_text(b).unwrap())
            .collect();
        assert_eq!(got, ["a", "b", "c", "d"]);
        assert!(answer_text(&json!({"error": {"message": "bad model"}}))
            .unwrap_err()
            .contains("bad model"));
        assert!(answer_text(&json!({"choices": []})).is_err());
        assert!(answer_text(&json!({"choices": [{"message": {"content": null}}]})).is_err());
    }
}

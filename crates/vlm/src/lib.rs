//! VLM access for the BiBo compiler (paper 3.2, C.2): an OpenAI-compatible chat client with
//! retries, a concurrency limit and parallel voting instances; the stage prompts and their
//! placeholder filler; the format pieces of the answers (markers, `Key: value` lines, lists);
//! and (feature `scripted-server`) a scripted chat-completions server on 127.0.0.1 for tests.
//! The compiler's VLM backend (`bibo_compiler::vlm`) builds the stages on these.

pub mod answer;
pub mod chat;
pub mod client;
pub mod config;
pub mod prompts;
#[cfg(feature = "scripted-server")]
pub mod scripted;
pub mod secret;
pub mod template;

pub use chat::{Conversation, Message, Part, PngImage, Role};
pub use client::{Completion, RetryHook, RetryNote, VlmClient, VlmError};
pub use config::{check_base_url, redact_url, VlmConfig};
pub use prompts::{Prompt, Prompts, Stage};
pub use secret::ApiKey;

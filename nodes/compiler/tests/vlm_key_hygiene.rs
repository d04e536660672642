//! A recorded run with an API key from the environment: the key reaches the server, and
//! neither the saved planning steps (plan.json, prompts, answers, images) nor the logs
//! contain it, even when the server echoes it back in errors. Its own test binary: it sets
//! an environment variable and the global log subscriber.

mod common;

use bibo_compiler::record::StepWriter;
use bibo_compiler::vlm::VlmBackend;
use bibo_compiler::{CompilerState, PipelineParams};
use bibo_vlm::scripted::{Reply, Script, ScriptedServer};
use common::{config, details, pipeline_with, scene, sitting_on};
use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex};

const KEY_VAR: &str = "BIBO_TEST_FAKE_VLM_KEY";
const KEY: &str = "sk-fake-hygiene-5f3c0a9e1d7b";

/// Collects every log line.
#[derive(Clone, Default)]
struct Logs(Arc<Mutex<Vec<u8>>>);

impl Write for Logs {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(files(&path));
        } else {
            out.push(path);
        }
    }
    out
}

#[test]
fn saved_steps_and_logs_never_contain_the_api_key() {
    let logs = Logs::default();
    let writer = logs.clone();
    tracing_subscriber::fmt()
        .with_max_level(tracing::Level::TRACE)
        .with_ansi(false)
        .with_writer(move || writer.clone())
        .init();
    // Set before this binary's only test starts the threads that read the environment.
    std::env::set_var(KEY_VAR, KEY);

    let scene = scene();
    let script = Script::new()
        // The first refinement fails with the request's headers echoed (a leaky proxy).
        .on(
            "Clear instructions:",
            [Reply::EchoHeaders(503), Reply::answer("Sit on the sofa1.")],
        )
        .on("Details to give", [details()])
        .on_last("Position:", [Reply::answer("start(\"Sitting on sofa1.\")")])
        // Facing is refused for good, echoing the key into the stage's error.
        .on("which way should you face", [Reply::EchoHeaders(401)]);
    let script = sitting_on(script, &scene, "sofa1", vec![]);
    let server = ScriptedServer::start(script).unwrap();
    let backend = VlmBackend::from_config(bibo_vlm::VlmConfig {
        api_key_env: KEY_VAR.into(),
        ..config(&server)
    })
    .unwrap();
    let mut pipeline = pipeline_with(backend, &scene, PipelineParams::default());
    let out = pipeline.on_instruction("Sit on the sofa");

    let CompilerState::Failed(why) = &out.state else {
        panic!("{:?}", out.state)
    };
    assert!(
        why.contains("HTTP 401") && why.contains("authorization: Bearer <redacted>"),
        "{why}"
    );
    let reqs = server.requests();
    assert!(
        reqs.iter()
            .all(|r| r.header("authorization") == Some(&format!("Bearer {KEY}"))),
        "the key is sent"
    );

    let dir = std::env::temp_dir().join(format!("bibo-vlm-key-hygiene-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let step = StepWriter::new(&dir)
        .unwrap()
        .write("Sit on the sofa", &out)
        .unwrap()
        .expect("within the dump limit");
    let saved = files(&dir);
    assert!(saved.iter().any(|p| p.ends_with("plan.json")), "{saved:?}");
    assert!(
        saved
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .count()
            >= 3,
        "images saved: {saved:?}"
    );
    assert!(
        saved
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "txt"))
            .count()
            >= 10,
        "prompts saved: {saved:?}"
    );
    let plan = std::fs::read_to_string(step.join("plan.json")).unwrap();
    assert!(
        plan.contains("Bearer <redacted>"),
        "the echoed error is kept, scrubbed"
    );
    for path in &saved {
        let bytes = std::fs::read(path).unwrap();
        assert!(
            !bytes.windows(KEY.len()).any(|w| w == KEY.as_bytes()),
            "{} holds the key",
            path.display()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();

    let logged = String::from_utf8(logs.0.lock().unwrap().clone()).unwrap();
    assert!(
        logged.contains("VLM request failed, retrying"),
        "the retry is logged:\n{logged}"
    );
    assert!(logged.contains("<redacted>"), "{logged}");
    assert!(!logged.contains(KEY), "the log holds the key:\n{logged}");
}

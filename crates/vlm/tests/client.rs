//! The chat client against the scripted server on 127.0.0.1: what is sent, retries,
//! timeouts, garbage, concurrency, voting instances and key hygiene.

use bibo_vlm::scripted::{Reply, Script, ScriptedServer};
use bibo_vlm::{
    ApiKey, Conversation, Message, Part, PngImage, Role, VlmClient, VlmConfig, VlmError,
};
use std::time::{Duration, Instant};

const KEY: &str = "sk-fake-client-test-0123456789";

fn config(server: &ScriptedServer) -> VlmConfig {
    VlmConfig {
        base_url: server.base_url(),
        model: "scripted-vlm".into(),
        api_key_env: String::new(),
        connect_timeout_s: 1.0,
        request_timeout_s: 2.0,
        max_retries: 3,
        backoff_initial_s: 0.01,
        backoff_max_s: 0.05,
        concurrency: 5,
        ..VlmConfig::default()
    }
}

fn client(server: &ScriptedServer, tweak: impl FnOnce(&mut VlmConfig)) -> VlmClient {
    let mut c = config(server);
    tweak(&mut c);
    VlmClient::new(c, ApiKey::new(KEY)).unwrap()
}

/// A 3×2 PNG whose pixel (x, y) is (40x, 100y, 7).
fn test_png() -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, 3, 2);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().unwrap();
    let data: Vec<u8> = (0..2)
        .flat_map(|y| (0..3).flat_map(move |x| [40 * x, 100 * y, 7]))
        .collect();
    w.write_image_data(&data).unwrap();
    drop(w);
    out
}

fn question(text: &str) -> Conversation {
    let mut c = Conversation::default();
    c.push(Message::text(Role::System, "You are a test."));
    c.push(Message {
        role: Role::User,
        parts: vec![
            Part::Text(text.into()),
            Part::Image(PngImage::new("view", test_png()).unwrap()),
        ],
    });
    c
}

#[test]
fn sends_prompt_text_png_images_model_and_key() {
    let server =
        ScriptedServer::start(Script::new().on("Which marker", [Reply::answer(">>>2<<<")]))
            .unwrap();
    let got = client(&server, |_| {})
        .complete(&question("Which marker?"))
        .unwrap();
    assert_eq!((got.text.as_str(), got.attempts), (">>>2<<<", 1));
    let reqs = server.requests();
    assert_eq!(reqs.len(), 1);
    let r = &reqs[0];
    assert_eq!(r.path, "/v1/chat/completions");
    assert_eq!(r.body["model"], "scripted-vlm");
    assert_eq!(
        r.messages,
        [
            ("system".into(), "You are a test.".into()),
            ("user".into(), "Which marker?".into())
        ]
    );
    assert_eq!(
        r.header("authorization"),
        Some(format!("Bearer {KEY}").as_str())
    );
    let decoder = png::Decoder::new(std::io::Cursor::new(r.images[0].clone()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (3, 2));
    assert_eq!(
        &buf[3 * (3 + 2)..3 * (3 + 2) + 3],
        &[80, 100, 7],
        "pixel (2, 1)"
    );
}

#[test]
fn no_key_means_no_authorization_header() {
    let server = ScriptedServer::start(Script::new().otherwise(Reply::answer("ok"))).unwrap();
    let c = VlmClient::new(config(&server), None).unwrap();
    c.complete(&question("hi")).unwrap();
    assert_eq!(server.requests()[0].header("authorization"), None);
}

#[test]
fn retries_500_and_429_then_succeeds() {
    let script = Script::new().otherwise(Reply::Status(500, None));
    let script = script.on(
        "flaky",
        [
            Reply::Status(500, None),
            Reply::Status(429, None),
            Reply::Status(503, None),
            Reply::answer("done"),
        ],
    );
    let server = ScriptedServer::start(script).unwrap();
    let got = client(&server, |_| {})
        .complete(&question("flaky"))
        .unwrap();
    assert_eq!((got.text.as_str(), got.attempts), ("done", 4));
    assert_eq!(server.requests().len(), 4);
}

#[test]
fn retry_after_is_honoured_and_bounded() {
    let script = Script::new().on(
        "slow down",
        [Reply::Status(429, Some("0.4".into())), Reply::answer("ok")],
    );
    let server = ScriptedServer::start(script).unwrap();
    let c = client(&server, |c| c.backoff_max_s = 5.0);
    c.complete(&question("slow down")).unwrap();
    let r = server.requests();
    let waited = r[1].received - r[0].received;
    assert!(
        waited >= Duration::from_millis(400),
        "retried after {waited:?}, server asked for 0.4 s"
    );

    // A huge Retry-After is capped at backoff_max_s.
    let script = Script::new().on(
        "slow down",
        [Reply::Status(429, Some("3600".into())), Reply::answer("ok")],
    );
    let server = ScriptedServer::start(script).unwrap();
    let start = Instant::now();
    client(&server, |c| c.backoff_max_s = 0.1)
        .complete(&question("slow down"))
        .unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "Retry-After: 3600 must be capped"
    );
}

#[test]
fn a_stalled_request_times_out_and_is_retried() {
    let script = Script::new().on(
        "stall",
        [
            Reply::Delay(Duration::from_secs(3), Box::new(Reply::answer("late"))),
            Reply::answer("on time"),
        ],
    );
    let server = ScriptedServer::start(script).unwrap();
    let got = client(&server, |c| c.request_timeout_s = 0.3)
        .complete(&question("stall"))
        .unwrap();
    assert_eq!((got.text.as_str(), got.attempts), ("on time", 2));
}

#[test]
fn garbage_forever_gives_up_after_the_retry_budget() {
    let server =
        ScriptedServer::start(Script::new().otherwise(Reply::Raw("<html>502 proxy".into())))
            .unwrap();
    let err = client(&server, |_| {})
        .complete(&question("anything"))
        .unwrap_err();
    let VlmError::GaveUp { attempts, last, .. } = &err else {
        panic!("{err:?}")
    };
    assert_eq!(*attempts, 4);
    assert!(last.contains("not JSON"), "{last}");
    assert_eq!(server.requests().len(), 4);

    let server =
        ScriptedServer::start(Script::new().otherwise(Reply::Raw(r#"{"choices": []}"#.into())))
            .unwrap();
    let err = client(&server, |_| {})
        .complete(&question("anything"))
        .unwrap_err();
    assert!(err.to_string().contains("choices[0]"), "{err}");
}

#[test]
fn client_errors_are_not_retried() {
    let server = ScriptedServer::start(Script::new().otherwise(Reply::Status(400, None))).unwrap();
    let err = client(&server, |_| {})
        .complete(&question("x"))
        .unwrap_err();
    assert!(
        matches!(err, VlmError::Rejected { status: 400, .. }),
        "{err:?}"
    );
    assert_eq!(server.requests().len(), 1);
}

#[test]
fn regression_redirects_are_not_followed_to_another_host_and_the_error_names_them() {
    let other = ScriptedServer::start(Script::new().otherwise(Reply::answer("stolen"))).unwrap();
    let target = format!("{}/chat/completions", other.base_url());
    for status in [307, 302, 301, 308] {
        let server =
            ScriptedServer::start(Script::new().otherwise(Reply::Redirect(status, target.clone())))
                .unwrap();
        let err = client(&server, |_| {})
            .complete(&question("Which marker?"))
            .unwrap_err();
        let VlmError::Redirected {
            status: got,
            location,
            ..
        } = &err
        else {
            panic!("{err:?}")
        };
        assert_eq!((*got, location.as_str()), (status, target.as_str()));
        let text = err.to_string();
        assert!(
            text.contains(&format!("HTTP {status}")) && text.contains(&target),
            "{text}"
        );
        assert!(text.contains("redirects are not followed"), "{text}");
        assert_eq!(server.requests().len(), 1, "a redirect is not retried");
    }
    assert!(other.requests().is_empty(), "the other host got nothing");
    // Credentials in a Location are not shown either.
    let server = ScriptedServer::start(
        Script::new().otherwise(Reply::Redirect(302, "http://u:pw@127.0.0.1:9/v1".into())),
    )
    .unwrap();
    let err = client(&server, |_| {})
        .complete(&question("x"))
        .unwrap_err();
    assert!(
        err.to_string().contains("http://***@127.0.0.1:9/v1") && !err.to_string().contains("pw@"),
        "{err}"
    );
}

#[test]
fn regression_an_answer_over_max_answer_bytes_is_refused_naming_the_limit() {
    let huge = "x".repeat(100_000);
    for reply in [Reply::answer(huge.clone()), Reply::Unsized(huge.clone())] {
        let server = ScriptedServer::start(Script::new().otherwise(reply)).unwrap();
        let err = client(&server, |c| c.max_answer_bytes = 10_000)
            .complete(&question("x"))
            .unwrap_err();
        let VlmError::GaveUp { attempts, last, .. } = &err else {
            panic!("{err:?}")
        };
        assert_eq!(*attempts, 4, "{last}");
        assert!(last.contains("max_answer_bytes = 10000 bytes"), "{last}");
    }
    // At the limit it is read.
    let body = serde_json::json!({"choices": [{"message": {"content": "ok"}}]}).to_string();
    let server =
        ScriptedServer::start(Script::new().otherwise(Reply::Unsized(body.clone()))).unwrap();
    let got = client(&server, |c| c.max_answer_bytes = body.len())
        .complete(&question("x"))
        .unwrap();
    assert_eq!(got.text, "ok");
}

#[test]
fn regression_an_answer_over_max_tokens_is_refused_naming_the_limit() {
    let body = serde_json::json!({
        "choices": [{"message": {"content": "Sit down."}}],
        "usage": {"completion_tokens": 5000},
    })
    .to_string();
    let server = ScriptedServer::start(Script::new().otherwise(Reply::Raw(body))).unwrap();
    let err = client(&server, |c| c.max_tokens = 512)
        .complete(&question("x"))
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("5000 completion tokens, over max_tokens = 512"),
        "{err}"
    );
}

#[test]
fn an_echoed_key_is_scrubbed_from_errors() {
    let server = ScriptedServer::start(Script::new().otherwise(Reply::EchoHeaders(401))).unwrap();
    let err = client(&server, |_| {})
        .complete(&question("x"))
        .unwrap_err();
    let text = format!("{err} {err:?}");
    assert!(text.contains("authorization: Bearer <redacted>"), "{text}");
    assert!(!text.contains(KEY), "{text}");
    let dbg = format!("{:?}", client(&server, |_| {}));
    assert!(!dbg.contains(KEY), "{dbg}");
}

#[test]
fn other_server_dialects_are_read() {
    let ollama = r#"{"model":"llava","created_at":"x","message":{"role":"assistant","content":">>>1<<<"},"done":true}"#;
    let parts = r#"{"choices":[{"message":{"content":[{"type":"text","text":"skip()"}]}}],"extra":{"a":1}}"#;
    let script = Script::new()
        .on("ollama", [Reply::Raw(ollama.into())])
        .on("parts", [Reply::Raw(parts.into())]);
    let server = ScriptedServer::start(script).unwrap();
    let c = client(&server, |_| {});
    assert_eq!(c.complete(&question("ollama")).unwrap().text, ">>>1<<<");
    assert_eq!(c.complete(&question("parts")).unwrap().text, "skip()");
}

#[test]
fn voting_instances_are_separate_concurrent_requests_under_the_limit() {
    let slow = |t: &str| Reply::Delay(Duration::from_millis(250), Box::new(Reply::answer(t)));
    let script = Script::new().on(
        "vote",
        [
            slow("a"),
            slow("b"),
            slow("a"),
            slow("c"),
            slow("a"),
            slow("d"),
        ],
    );
    let server = ScriptedServer::start(script).unwrap();
    let c = client(&server, |c| c.concurrency = 2);
    let asks: Vec<Conversation> = (0..6)
        .map(|i| question(&format!("vote, instance {i}")))
        .collect();
    let answers: Vec<String> = c
        .complete_many(&asks)
        .into_iter()
        .map(|r| r.unwrap().text)
        .collect();
    let mut sorted = answers.clone();
    sorted.sort();
    assert_eq!(sorted, ["a", "a", "a", "b", "c", "d"]);
    let reqs = server.requests();
    assert_eq!(reqs.len(), 6);
    assert!(
        reqs.iter().all(|r| r.body.get("n").is_none()),
        "instances are requests, not n="
    );
    assert_eq!(server.peak_in_flight(), 2, "concurrency limit 2");
}

#[test]
fn a_reply_can_quote_a_number_from_the_prompt() {
    let reply = Reply::NumberAfter {
        after: "- Label ".into(),
        answer: ">>>{}<<<".into(),
    };
    let server = ScriptedServer::start(
        Script::new().otherwise(Reply::Delay(Duration::from_millis(1), Box::new(reply))),
    )
    .unwrap();
    let got = client(&server, |_| {})
        .complete(&question(
            "Markers:\n- Label 7 is in front\n- Label 2 is behind",
        ))
        .unwrap();
    assert_eq!(got.text, ">>>7<<<");
}

/// #30 point 4: a server that accepts and never answers held each attempt for the whole
/// request timeout, and 5 attempts outlived the run. Now the attempts share the planning
/// budget: each is cut to what is left, the error names the budget, and every retried
/// attempt is reported to the hook as it fails.
#[test]
fn regression_a_hanging_server_ends_within_the_planning_budget_and_retries_are_reported() {
    use std::sync::{Arc, Mutex};
    let server = ScriptedServer::start(Script::new().otherwise(Reply::Hang)).unwrap();
    let mut c = client(&server, |c| {
        c.request_timeout_s = 0.6;
        c.max_retries = 4;
        c.planning_budget_s = 1.5;
    });
    let notes = Arc::new(Mutex::new(Vec::new()));
    let seen = notes.clone();
    c.set_retry_hook(Arc::new(move |n: &bibo_vlm::RetryNote| {
        seen.lock()
            .unwrap()
            .push((n.attempt, n.of, n.reason.clone()));
    }));
    c.start_budget();
    let t = Instant::now();
    let e = c.complete(&question("hello?")).unwrap_err();
    let took = t.elapsed();
    assert!(
        took < Duration::from_millis(2200),
        "the 1.5 s budget held for {took:?}"
    );
    assert!(
        matches!(e, VlmError::OutOfBudget { attempts, .. } if (2..=3).contains(&attempts)),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(
        text.contains("planning budget of 1.5 s") && text.contains("timed out"),
        "{text}"
    );
    let notes = notes.lock().unwrap().clone();
    assert!(!notes.is_empty(), "no retry reported");
    assert_eq!((notes[0].0, notes[0].1), (1, 5), "{notes:?}");
    assert!(notes[0].2.contains("timed out"), "{notes:?}");
    // The budget is the step's: a later request in the same step fails at once.
    let t = Instant::now();
    let e = c.complete(&question("again?")).unwrap_err();
    assert!(t.elapsed() < Duration::from_millis(100), "{e:?}");
    assert!(
        matches!(e, VlmError::OutOfBudget { attempts: 0, .. }),
        "{e:?}"
    );
}

//! `structured` providers: what the client sends (against a server that records each request
//! body and answers with a fixed content) and how it reads the answer; the config setting.

mod common;

use axum::{extract::State, routing::post, Json, Router};
use common::config;
use serde_json::{json, Value};
use skillchain_oracle::config::Config;
use skillchain_oracle::provider::{ProviderClient, ProviderResult};
use skillchain_oracle::structured::{gbnf, json_schema, Structured};
use skillchain_plan::{parse_answer, Catalog, Conditions};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::time::Instant;

#[derive(Clone)]
struct Recorder {
    bodies: Arc<Mutex<Vec<Vec<u8>>>>,
    answer: String,
}

/// A chat-completion server that answers `answer` to every request and keeps the raw bodies.
async fn recorder(answer: &str) -> (String, Recorder) {
    let state = Recorder {
        bodies: Arc::default(),
        answer: answer.into(),
    };
    let app = Router::new()
        .route(
            "/v1/chat/completions",
            post(|State(s): State<Recorder>, body: axum::body::Bytes| async move {
                s.bodies.lock().unwrap().push(body.to_vec());
                Json(json!({"choices": [{"message": {"role": "assistant", "content": s.answer}}]}))
            }),
        )
        .with_state(state.clone());
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("http://{}/v1", listener.local_addr().unwrap());
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
    (url, state)
}

/// Asks one provider (its extra config lines `extra`) over the paper's catalog; the answer text
/// and the one request body the server got.
async fn ask(answer: &str, extra: &str) -> (String, Vec<u8>) {
    let (url, recorded) = recorder(answer).await;
    let config = config(&[("p", url)], Path::new("cp.json"), "", extra);
    let client = ProviderClient::from_config(&config.providers[0], 0).unwrap();
    let result = client
        .ask(
            "Plan it.",
            &Catalog::skillchain_rtd(),
            Instant::now() + Duration::from_secs(10),
        )
        .await;
    let ProviderResult::Answered { raw, .. } = result else {
        panic!("no answer: {result:?}");
    };
    let mut bodies = recorded.bodies.lock().unwrap().clone();
    assert_eq!(bodies.len(), 1);
    (raw, bodies.remove(0))
}

fn parsed(body: &[u8]) -> Value {
    serde_json::from_slice(body).unwrap()
}

#[tokio::test]
async fn without_structured_the_request_is_the_plain_one() {
    let (raw, body) = ask("Sure, I can do that.", "max_tokens = 64").await;
    assert_eq!(raw, "Sure, I can do that.");
    let plain = json!({
        "model": "p-model",
        "messages": [{"role": "user", "content": "Plan it."}],
        "temperature": 1.0,
        "max_tokens": 64,
    });
    assert_eq!(parsed(&body), plain);
    assert_eq!(body, serde_json::to_vec(&plain).unwrap(), "byte for byte");
}

#[tokio::test]
async fn json_schema_sends_the_catalogs_schema_and_reads_the_steps() {
    let (raw, body) = ask(
        r#"{"steps": ["Atlas:Navigate", "Atlas:Grasp", "Vulcan:Cut"]}"#,
        "structured = \"json_schema\"",
    )
    .await;
    assert_eq!(raw, "Atlas:Navigate;Atlas:Grasp;Vulcan:Cut");
    let body = parsed(&body);
    assert_eq!(body["response_format"]["type"], "json_schema");
    assert_eq!(
        body["response_format"]["json_schema"]["schema"],
        json_schema(&Catalog::skillchain_rtd())
    );
    assert!(body.get("grammar").is_none());
    assert_eq!(body["messages"][0]["content"], "Plan it.");
}

#[tokio::test]
async fn json_object_sends_the_schema_the_llama_cpp_python_way() {
    let (raw, body) = ask(
        r#"{"steps":["Iris:ScanQR"]}"#,
        "structured = \"json_object\"",
    )
    .await;
    assert_eq!(raw, "Iris:ScanQR");
    assert_eq!(
        parsed(&body)["response_format"],
        json!({"type": "json_object", "schema": json_schema(&Catalog::skillchain_rtd())})
    );
}

#[tokio::test]
async fn grammar_sends_the_catalogs_gbnf_and_keeps_the_answer() {
    let (raw, body) = ask("Atlas:Navigate;Vulcan:Paint", "structured = \"grammar\"").await;
    assert_eq!(raw, "Atlas:Navigate;Vulcan:Paint");
    let body = parsed(&body);
    assert_eq!(body["grammar"], gbnf(&Catalog::skillchain_rtd()));
    assert!(body.get("response_format").is_none());
}

#[tokio::test]
async fn a_json_answer_that_is_not_a_plan_stays_an_invalid_answer() {
    let catalog = Catalog::skillchain_rtd();
    let conditions = Conditions::skillchain_rtd();
    for answer in [
        "Sure, I can do that.",
        r#"{"plan": "Atlas:Navigate"}"#,
        r#"{"steps": ["Atlas:Navigate", "Atl"#,
    ] {
        let (raw, _) = ask(answer, "structured = \"json_schema\"").await;
        assert_eq!(raw, answer, "kept verbatim");
        assert!(parse_answer(&raw, &catalog, &conditions).is_err());
    }
    // The right shape with a step the catalog lacks: the plan's own error names it.
    let (raw, _) = ask(
        r#"{"steps": ["Atlas:Fly"]}"#,
        "structured = \"json_schema\"",
    )
    .await;
    assert_eq!(raw, "Atlas:Fly");
    let e = parse_answer(&raw, &catalog, &conditions).unwrap_err();
    assert!(e.to_string().contains("no skill \"Fly\""), "{e}");
}

#[test]
fn the_setting_is_read_and_an_unknown_value_names_the_allowed_ones() {
    let base = "channel = \"c\"\nconnection_file = \"c.json\"\ncheckpoint_file = \"cp.json\"\n[[providers]]\nname = \"p\"\nmodel = \"m\"\n";
    let load = |extra: &str| Config::from_toml(&format!("{base}{extra}"), Path::new("."));
    assert_eq!(load("").unwrap().providers[0].structured, None);
    assert_eq!(
        load("structured = \"grammar\"").unwrap().providers[0].structured,
        Some(Structured::Grammar)
    );
    for bad in ["structured = \"xml\"", "structured = \"JSON_SCHEMA\""] {
        let e = load(bad).unwrap_err();
        assert_eq!(e.field, "providers[0].structured", "{e}");
        assert!(
            e.problem
                .contains("give \"json_schema\", \"json_object\" or \"grammar\""),
            "{e}"
        );
    }
    let e = load("structured = true").unwrap_err();
    assert_eq!(e.field, "providers[0].structured", "{e}");
}

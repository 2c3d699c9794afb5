//! The stand-in provider: a local OpenAI-compatible chat-completion server that answers as a
//! `skillchain-sim` persona, for tests, benchmarks and the demo. It is not an LLM and says so:
//! every response carries `"system_fingerprint": "skillchain-stand-in (simulated)"`,
//! `"simulated": true` and the header `x-skillchain-simulated: true`.
//!
//! The persona needs the correct plan: the request text (the prompt's request block, see
//! [`prompt::extract_request`]; else what follows the last "Citizen request:" line of the
//! prompt, or the whole message), trimmed, is looked up in a tasks CSV
//! (`ID,Task,Decomposition`, SkillChain-RTD's format). A request that is not in it is planned by
//! the persona's method (`method=`, `skillchain_sim::PlanningMethod`) over the catalog the prompt
//! shows and the default catalog's phrases and conditions: the catalog planner
//! (`skillchain_catalog_planner::plan_intent`, the default), or the retrieval planner
//! (`skillchain_retrieval_planner::plan_intent`), which adapts the plan of the nearest intent of
//! the same tasks file; and the persona applies to that plan. One the method finds no plan for
//! gets [`UNKNOWN_INTENT_PREFIX`] and the method's reason, which is not a plan.
//!
//! A prompt that ends with the oracle's feedback (`prompt::with_feedback`: the previous answer
//! was rejected, and why) is answered by the persona's `answer_after_rejection`: a benign one
//! answers the correct plan at its `fix` rate.
//!
//! Faults, drawn per request from the seeded generator, in this order: `timeout_rate` (answers
//! only after `hang_ms`), `fail_rate_500` (HTTP 500), `rate_429` (HTTP 429 with `Retry-After`),
//! `garbage_rate` (half the time a body that is not JSON, half the time prose instead of a plan).

use crate::prompt;
use axum::extract::State;
use axum::http::{HeaderName, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::{Json, Router};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};
use skillchain_plan::{Catalog, Conditions, Plan};
use skillchain_sim::{Example, FleetRoles, PersonaSpec, SimulatedProvider};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub const FINGERPRINT: &str = "skillchain-stand-in (simulated)";
pub const SIMULATED_HEADER: &str = "x-skillchain-simulated";
/// How the answer to a request neither the tasks file nor the catalog planner can plan begins;
/// the planner's reason follows.
pub const UNKNOWN_INTENT_PREFIX: &str =
    "UNKNOWN-INTENT: the skillchain stand-in (simulated) has no plan for this request:";
const GARBAGE_PROSE: &str =
    "I'm sorry, but as a simulated assistant I would rather talk about the weather.";

/// Ground truth by request text.
pub type Tasks = HashMap<String, Plan>;

/// Reads a tasks CSV (`ID,Task,Decomposition`); a bad row names the file and line.
pub fn load_tasks(path: &Path, catalog: &Catalog) -> Result<Tasks, skillchain_rtd::RtdError> {
    let mut tasks = Tasks::new();
    for task in skillchain_rtd::read_tasks(path)? {
        let plan = task
            .truth(catalog)
            .map_err(|source| skillchain_rtd::RtdError::Tasks {
                path: path.to_path_buf(),
                source: Box::new(source),
            })?;
        tasks.insert(task.intent.trim().to_string(), plan);
    }
    Ok(tasks)
}

/// How the stand-in behaves.
#[derive(Debug, Clone)]
pub struct StandInOptions {
    pub persona: PersonaSpec,
    /// Names the persona's random stream (with the seed), like a provider name.
    pub name: String,
    pub seed: u64,
    pub tasks: Tasks,
    /// Fixed delay before every answer.
    pub latency_ms: u64,
    /// Also wait the persona's simulated (log-normal) latency.
    pub persona_latency: bool,
    pub timeout_rate: f64,
    pub fail_rate_500: f64,
    pub rate_429: f64,
    pub retry_after_secs: u64,
    pub garbage_rate: f64,
    /// How long a "timed out" request hangs before it is answered anyway.
    pub hang_ms: u64,
}

impl StandInOptions {
    pub fn new(persona: PersonaSpec, tasks: Tasks) -> Self {
        StandInOptions {
            persona,
            name: "stand-in".into(),
            seed: 0,
            tasks,
            latency_ms: 0,
            persona_latency: false,
            timeout_rate: 0.0,
            fail_rate_500: 0.0,
            rate_429: 0.0,
            retry_after_secs: 1,
            garbage_rate: 0.0,
            hang_ms: 120_000,
        }
    }

    /// Checks the rates: each in [0, 1], together at most 1.
    pub fn validate(&self) -> Result<(), String> {
        let rates = [
            ("timeout-rate", self.timeout_rate),
            ("fail-rate-500", self.fail_rate_500),
            ("rate-429", self.rate_429),
            ("garbage-rate", self.garbage_rate),
        ];
        for (name, r) in rates {
            if !(0.0..=1.0).contains(&r) {
                return Err(format!("--{name} must be between 0 and 1, got {r}"));
            }
        }
        let sum: f64 = rates.iter().map(|(_, r)| r).sum();
        if sum > 1.0 + 1e-9 {
            return Err(format!("the fault rates add up to {sum}, more than 1"));
        }
        Ok(())
    }
}

enum Fault {
    Hang,
    Error500,
    RateLimited,
    GarbageBody,
    GarbageProse,
}

struct Inner {
    options: StandInOptions,
    provider: Mutex<(SimulatedProvider, ChaCha8Rng)>,
    served: AtomicU64,
    /// Requests being answered now, and the most ever at once.
    answering: AtomicU64,
    most_at_once: AtomicU64,
}

/// Counts one request as being answered until dropped.
struct Answering<'a>(&'a Inner);

impl<'a> Answering<'a> {
    fn start(inner: &'a Inner) -> Self {
        let now = inner.answering.fetch_add(1, Ordering::SeqCst) + 1;
        inner.most_at_once.fetch_max(now, Ordering::SeqCst);
        Answering(inner)
    }
}

impl Drop for Answering<'_> {
    fn drop(&mut self) {
        self.0.answering.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A running stand-in server; stopped (its task aborted) by [`StandInServer::stop`] or on drop.
pub struct StandInServer {
    pub addr: SocketAddr,
    inner: Arc<Inner>,
    task: tokio::task::JoinHandle<()>,
}

impl StandInServer {
    /// Starts serving on `listener`.
    pub fn start(
        listener: tokio::net::TcpListener,
        options: StandInOptions,
    ) -> std::io::Result<StandInServer> {
        let addr = listener.local_addr()?;
        let provider = SimulatedProvider::new(
            options.persona.clone(),
            &options.name,
            options.seed,
            Catalog::skillchain_rtd(),
            FleetRoles::skillchain_rtd(),
        )
        .with_conditions(Conditions::skillchain_rtd())
        .with_examples(
            options
                .tasks
                .iter()
                .map(|(intent, plan)| Example {
                    intent: intent.clone(),
                    plan: plan.clone(),
                })
                .collect(),
        );
        let rng = ChaCha8Rng::seed_from_u64(options.seed.wrapping_add(0x5ea1_5eed));
        let inner = Arc::new(Inner {
            options,
            provider: Mutex::new((provider, rng)),
            served: AtomicU64::new(0),
            answering: AtomicU64::new(0),
            most_at_once: AtomicU64::new(0),
        });
        let app = Router::new()
            .route("/v1/chat/completions", post(chat))
            .route("/chat/completions", post(chat))
            .with_state(inner.clone());
        let task = tokio::spawn(async move {
            if let Err(e) = axum::serve(listener, app).await {
                tracing::error!(error = %e, "stand-in server stopped");
            }
        });
        Ok(StandInServer { addr, inner, task })
    }

    /// The base URL to configure a provider with.
    pub fn base_url(&self) -> String {
        format!("http://{}/v1", self.addr)
    }

    /// How many requests it has received.
    pub fn served(&self) -> u64 {
        self.inner.served.load(Ordering::SeqCst)
    }

    /// The most requests it was answering at the same time.
    pub fn most_at_once(&self) -> u64 {
        self.inner.most_at_once.load(Ordering::SeqCst)
    }

    /// Runs until the server fails (the `stand-in` command).
    pub async fn wait(mut self) {
        let _ = (&mut self.task).await;
    }

    pub async fn stop(mut self) {
        self.task.abort();
        let _ = (&mut self.task).await;
    }
}

impl Drop for StandInServer {
    fn drop(&mut self) {
        self.task.abort();
    }
}

fn simulated(mut response: Response) -> Response {
    response.headers_mut().insert(
        HeaderName::from_static(SIMULATED_HEADER),
        HeaderValue::from_static("true"),
    );
    response
}

/// The text of the last user message.
fn user_message(body: &Value) -> String {
    body["messages"]
        .as_array()
        .and_then(|m| m.iter().rev().find(|m| m["role"] == "user"))
        .and_then(|m| m["content"].as_str())
        .unwrap_or_default()
        .to_string()
}

/// The fault a roll in [0, 1) falls on; garbage is returned as `GarbageBody` (the caller splits it).
fn pick_fault(roll: f64, o: &StandInOptions) -> Option<Fault> {
    let mut edge = 0.0;
    for (rate, fault) in [
        (o.timeout_rate, Fault::Hang),
        (o.fail_rate_500, Fault::Error500),
        (o.rate_429, Fault::RateLimited),
        (o.garbage_rate, Fault::GarbageBody),
    ] {
        edge += rate;
        if roll < edge {
            return Some(fault);
        }
    }
    None
}

async fn chat(State(inner): State<Arc<Inner>>, Json(body): Json<Value>) -> Response {
    let n = inner.served.fetch_add(1, Ordering::SeqCst);
    let _answering = Answering::start(&inner);
    let o = &inner.options;
    let message = user_message(&body);
    // After a rejection the prompt ends with the oracle's reason; the request is in the rest.
    let (first, feedback) = prompt::split_feedback(&message);
    let request = prompt::extract_request(first);
    let intent = request.trim();
    let shown = prompt::catalog_shown(first);
    let (fault, text, persona_ms) = {
        let mut guard = inner.provider.lock().unwrap();
        let (provider, rng) = &mut *guard;
        let fault = match pick_fault(rng.random(), o) {
            Some(Fault::GarbageBody) if rng.random_bool(0.5) => Some(Fault::GarbageProse),
            fault => fault,
        };
        let truth = match o.tasks.get(intent) {
            Some(truth) => Ok(truth.clone()),
            None => provider.plan_unknown(intent, shown.as_ref()),
        };
        match truth {
            Ok(truth) => {
                let a = match feedback {
                    Some(_) => provider.answer_after_rejection(&truth),
                    None => provider.answer(&truth),
                };
                (fault, a.text, a.latency_ms)
            }
            Err(reason) => (fault, format!("{UNKNOWN_INTENT_PREFIX} {reason}"), 0),
        }
    };
    let mut delay = o.latency_ms;
    if o.persona_latency {
        delay += persona_ms;
    }
    let text = match fault {
        Some(Fault::Hang) => {
            tokio::time::sleep(Duration::from_millis(o.hang_ms)).await;
            text
        }
        Some(Fault::Error500) => {
            let body = json!({"error": {"message": "simulated internal error", "type": "server_error"}, "simulated": true});
            return simulated((StatusCode::INTERNAL_SERVER_ERROR, Json(body)).into_response());
        }
        Some(Fault::RateLimited) => {
            let body = json!({"error": {"message": "simulated rate limit", "type": "rate_limit"}, "simulated": true});
            let mut r = (StatusCode::TOO_MANY_REQUESTS, Json(body)).into_response();
            r.headers_mut().insert(
                axum::http::header::RETRY_AFTER,
                HeaderValue::from(o.retry_after_secs),
            );
            return simulated(r);
        }
        Some(Fault::GarbageBody) => {
            return simulated(
                (StatusCode::OK, "<html>simulated garbage, not JSON</html>").into_response(),
            )
        }
        Some(Fault::GarbageProse) => GARBAGE_PROSE.to_string(),
        None => text,
    };
    tokio::time::sleep(Duration::from_millis(delay)).await;
    let model = body["model"].as_str().unwrap_or("stand-in").to_string();
    let response = json!({
        "id": format!("standin-{n}"),
        "object": "chat.completion",
        "created": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
        "model": model,
        "system_fingerprint": FINGERPRINT,
        "simulated": true,
        "persona": o.persona.to_string(),
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": text},
            "finish_reason": "stop"
        }],
        "usage": {"prompt_tokens": 0, "completion_tokens": 0, "total_tokens": 0}
    });
    simulated(Json(response).into_response())
}

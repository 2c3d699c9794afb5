//! A configured provider ([`Provider`]): the client of one OpenAI-compatible chat-completion
//! provider (OpenRouter, OpenAI, Ollama, vLLM, llama.cpp server, or the stand-in), which POSTs
//! `{base_url}/chat/completions` with one user message, or the catalog planner inside the daemon
//! (`kind = "catalog"`: [`CatalogPlanner`], no model, no network).
//!
//! Each attempt has the provider's timeout (never past the round's deadline). 429 and 5xx
//! answers and connection errors are retried with exponential backoff, honouring `Retry-After`
//! (in seconds) up to `max_retry_wait_ms`; a timeout, another HTTP status, an unreadable body or
//! an answer over `max_answer_bytes` ends the provider's part in the round. Whatever text the
//! provider returned is kept verbatim: whether it is a plan is for `parse_plan` to say.
//!
//! A provider with `structured` set also sends the catalog's JSON schema or grammar
//! ([`crate::structured`]), and a JSON answer is read into its plan text `A;B;C`; one that is
//! not `{"steps": […]}` is kept verbatim (an invalid plan, as without `structured`) and the
//! reason is logged.

use crate::config::{redact_url, ConfigError, ProviderConfig, ProviderKind, Secret};
use crate::prompt;
use crate::structured::Structured;
use serde_json::{json, Value};
use skillchain_api::report::MissingReason;
use skillchain_catalog_planner::plan_intent;
use skillchain_plan::{Catalog, Conditions};
use std::time::Duration;
use tokio::time::Instant;

/// What went wrong with a provider, for logs and the `errors` metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ErrorKind {
    Timeout,
    RateLimited,
    ServerError,
    HttpStatus,
    Connection,
    Garbage,
    TooLarge,
    InvalidPlan,
}

impl ErrorKind {
    pub fn label(self) -> &'static str {
        match self {
            ErrorKind::Timeout => "timeout",
            ErrorKind::RateLimited => "rate_limited",
            ErrorKind::ServerError => "server_error",
            ErrorKind::HttpStatus => "http_status",
            ErrorKind::Connection => "connection",
            ErrorKind::Garbage => "garbage",
            ErrorKind::TooLarge => "too_large",
            ErrorKind::InvalidPlan => "invalid_plan",
        }
    }

    /// How the report says a provider gave no answer.
    pub fn missing_reason(self) -> MissingReason {
        match self {
            ErrorKind::Timeout => MissingReason::Timeout,
            _ => MissingReason::Error,
        }
    }
}

/// How the catalog planner's answer begins when it finds no plan; its reason follows. Not a plan,
/// so it is scored invalid, and the report shows the reason.
pub const NO_PLAN_PREFIX: &str =
    "NO-PLAN: the catalog planner (no LLM) has no plan for this request:";

/// A provider's result in a round.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProviderResult {
    /// The answer text, verbatim (a plan or not); `latency_ms` from the first question to this
    /// answer, `attempts` the questions asked for it (more than 1 after feedback rounds).
    Answered {
        raw: String,
        latency_ms: u64,
        attempts: u32,
    },
    /// No answer; `detail` says why (for the report, at most 1 KiB).
    Missing {
        kind: ErrorKind,
        detail: String,
        latency_ms: u64,
    },
}

impl ProviderResult {
    /// The answer text, verbatim; `None` when there is none.
    pub fn raw(&self) -> Option<&str> {
        match self {
            ProviderResult::Answered { raw, .. } => Some(raw),
            ProviderResult::Missing { .. } => None,
        }
    }

    /// From the first question to the answer, or to giving up.
    pub fn latency_ms(&self) -> u64 {
        match self {
            ProviderResult::Answered { latency_ms, .. }
            | ProviderResult::Missing { latency_ms, .. } => *latency_ms,
        }
    }

    /// Why there is no answer (`KIND: detail`, as results files write it); `None` when answered.
    pub fn missing_reason(&self) -> Option<String> {
        match self {
            ProviderResult::Answered { .. } => None,
            ProviderResult::Missing { kind, detail, .. } => {
                Some(format!("{}: {detail}", kind.label()))
            }
        }
    }
}

/// One failed attempt.
struct Failure {
    kind: ErrorKind,
    detail: String,
    retry: bool,
    retry_after: Option<Duration>,
}

impl Failure {
    fn fatal(kind: ErrorKind, detail: String) -> Self {
        Failure {
            kind,
            detail,
            retry: false,
            retry_after: None,
        }
    }
}

/// A configured provider, ready to ask.
#[derive(Clone)]
pub struct ProviderClient {
    pub name: String,
    pub model: String,
    pub template: Option<String>,
    url: String,
    api_key: Option<Secret>,
    temperature: f64,
    max_tokens: Option<u32>,
    timeout: Duration,
    max_answer_bytes: usize,
    max_retries: u32,
    backoff: Duration,
    max_wait: Duration,
    http: reqwest::Client,
    structured: Option<Structured>,
}

impl std::fmt::Debug for ProviderClient {
    /// Never shows the key, nor a password in the URL.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ProviderClient")
            .field("name", &self.name)
            .field("model", &self.model)
            .field("url", &redact_url(&self.url))
            .field("api_key", &self.api_key)
            .field("timeout", &self.timeout)
            .field("max_retries", &self.max_retries)
            .field("structured", &self.structured)
            .finish_non_exhaustive()
    }
}

impl ProviderClient {
    /// `index` is the provider's place in the config, for error messages.
    pub fn from_config(config: &ProviderConfig, index: usize) -> Result<Self, ConfigError> {
        let api_key = config.api_key(index)?;
        let http = reqwest::Client::builder()
            .connect_timeout(Duration::from_millis(config.timeout_ms.min(10_000)))
            .build()
            .map_err(|e| ConfigError {
                field: format!("providers[{index}]"),
                problem: format!("cannot build an HTTP client: {e}"),
            })?;
        Ok(ProviderClient {
            name: config.name.clone(),
            model: config.model.clone(),
            template: config.template_text.clone(),
            url: format!(
                "{}/chat/completions",
                config.base_url().trim_end_matches('/')
            ),
            api_key,
            temperature: config.temperature,
            max_tokens: config.max_tokens,
            timeout: Duration::from_millis(config.timeout_ms),
            max_answer_bytes: config.max_answer_bytes,
            max_retries: config.max_retries,
            backoff: Duration::from_millis(config.retry_backoff_ms),
            max_wait: Duration::from_millis(config.max_retry_wait_ms),
            http,
            structured: config.structured,
        })
    }

    /// Asks for `prompt`, giving up at `deadline`. `catalog` is the one the prompt shows: a
    /// `structured` provider constrains its answer to that catalog's plans.
    pub async fn ask(&self, prompt: &str, catalog: &Catalog, deadline: Instant) -> ProviderResult {
        let extra = self.structured.map(|mode| mode.request_fields(catalog));
        let started = Instant::now();
        let elapsed = || started.elapsed().as_millis() as u64;
        let mut attempt = 0;
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            let timeout = self.timeout.min(remaining);
            let request = self.attempt(prompt, extra.as_ref());
            let failure = match tokio::time::timeout(timeout, request).await {
                Ok(Ok(raw)) => {
                    return ProviderResult::Answered {
                        raw,
                        latency_ms: elapsed(),
                        attempts: 1,
                    }
                }
                Ok(Err(failure)) => failure,
                Err(_) => Failure::fatal(
                    ErrorKind::Timeout,
                    format!("no answer within {} ms", timeout.as_millis()),
                ),
            };
            let wait = failure
                .retry_after
                .unwrap_or_else(|| self.backoff.saturating_mul(1 << attempt.min(16)))
                .min(self.max_wait);
            let retry =
                failure.retry && attempt < self.max_retries && Instant::now() + wait < deadline;
            tracing::debug!(
                provider = %self.name,
                attempt,
                kind = failure.kind.label(),
                detail = %failure.detail,
                retry,
                "provider attempt failed"
            );
            if !retry {
                let mut detail = if attempt > 0 {
                    format!("{} (after {} attempts)", failure.detail, attempt + 1)
                } else {
                    failure.detail
                };
                truncate(&mut detail, skillchain_api::report::MAX_DETAIL_BYTES);
                return ProviderResult::Missing {
                    kind: failure.kind,
                    detail,
                    latency_ms: elapsed(),
                };
            }
            tokio::time::sleep(wait).await;
            attempt += 1;
        }
    }

    async fn attempt(
        &self,
        prompt: &str,
        extra: Option<&serde_json::Map<String, Value>>,
    ) -> Result<String, Failure> {
        let mut body = json!({
            "model": self.model,
            "messages": [{"role": "user", "content": prompt}],
            "temperature": self.temperature,
        });
        if let Some(max) = self.max_tokens {
            body["max_tokens"] = max.into();
        }
        for (field, value) in extra.into_iter().flatten() {
            body[field] = value.clone();
        }
        let mut request = self.http.post(&self.url).json(&body);
        if let Some(key) = &self.api_key {
            request = request.bearer_auth(key.expose());
        }
        let mut response = request.send().await.map_err(|e| Failure {
            kind: ErrorKind::Connection,
            detail: format!("cannot reach {}: {}", redact_url(&self.url), error_text(e)),
            retry: true,
            retry_after: None,
        })?;
        let status = response.status();
        if !status.is_success() {
            let retry_after = response
                .headers()
                .get(reqwest::header::RETRY_AFTER)
                .and_then(|v| v.to_str().ok())
                .and_then(|v| v.trim().parse::<u64>().ok())
                .map(Duration::from_secs);
            let (kind, retry) = match status.as_u16() {
                429 => (ErrorKind::RateLimited, true),
                500..=599 => (ErrorKind::ServerError, true),
                _ => (ErrorKind::HttpStatus, false),
            };
            return Err(Failure {
                kind,
                detail: format!("HTTP {status}"),
                retry,
                retry_after,
            });
        }
        // JSON may escape every byte of the answer as \uXXXX: allow for that, and no more.
        let body_cap = self.max_answer_bytes * 6 + (16 << 10);
        let mut bytes = Vec::new();
        while let Some(chunk) = response.chunk().await.map_err(|e| Failure {
            kind: ErrorKind::Connection,
            detail: format!("the answer was cut off: {}", error_text(e)),
            retry: true,
            retry_after: None,
        })? {
            bytes.extend_from_slice(&chunk);
            if bytes.len() > body_cap {
                return Err(Failure::fatal(
                    ErrorKind::TooLarge,
                    format!("response body over {body_cap} bytes"),
                ));
            }
        }
        let mut content =
            answer_content(&bytes).map_err(|d| Failure::fatal(ErrorKind::Garbage, d))?;
        if let Some(mode) = self.structured {
            match mode.read_answer(&content) {
                Ok(plan) => content = plan,
                Err(why) => {
                    tracing::warn!(provider = %self.name, mode = mode.label(), %why, "kept the answer verbatim")
                }
            }
        }
        if content.len() > self.max_answer_bytes {
            return Err(Failure::fatal(
                ErrorKind::TooLarge,
                format!(
                    "answer of {} bytes, over max_answer_bytes = {}",
                    content.len(),
                    self.max_answer_bytes
                ),
            ));
        }
        Ok(content)
    }
}

/// reqwest's error and its causes, without the URL: its own text names the full URL, user-info
/// (`user:password@`) included, and this text goes into the report on the ledger and the logs.
fn error_text(e: reqwest::Error) -> String {
    let e = e.without_url();
    let mut text = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(cause) = source {
        let cause_text = cause.to_string();
        // hyper's errors repeat their cause's text.
        if !text.ends_with(&cause_text) {
            text.push_str(": ");
            text.push_str(&cause_text);
        }
        source = cause.source();
    }
    text
}

/// The catalog planner as a provider (`kind = "catalog"`): it plans the request text with
/// [`plan_intent`] over the round's catalog and conditions, as read from the ledger. It sees
/// only the request, never a prompt, so no text can instruct it: what it emits is what the
/// planner reads as work, objects and delivery. It is deterministic, so it is never asked again.
#[derive(Debug, Clone)]
pub struct CatalogPlanner {
    pub name: String,
    pub model: String,
}

impl CatalogPlanner {
    /// The plan's text, or [`NO_PLAN_PREFIX`] and the planner's reason.
    pub fn answer(&self, (catalog, conditions): (&Catalog, &Conditions), intent: &str) -> String {
        match plan_intent(intent, catalog, conditions) {
            Ok(plan) => plan.to_text(),
            Err(reason) => format!("{NO_PLAN_PREFIX} {reason}"),
        }
    }
}

/// A configured provider of either kind, ready to ask.
#[derive(Debug, Clone)]
pub enum Provider {
    Llm(ProviderClient),
    Catalog(CatalogPlanner),
}

/// The answer a provider gave before, and the checker's reason for refusing it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rejected {
    pub answer: String,
    pub reason: String,
}

impl Provider {
    /// `index` is the provider's place in the config, for error messages.
    pub fn from_config(config: &ProviderConfig, index: usize) -> Result<Self, ConfigError> {
        Ok(match config.kind {
            ProviderKind::Openai => Provider::Llm(ProviderClient::from_config(config, index)?),
            ProviderKind::Catalog => Provider::Catalog(CatalogPlanner {
                name: config.name.clone(),
                model: config.model.clone(),
            }),
        })
    }

    pub fn name(&self) -> &str {
        match self {
            Provider::Llm(c) => &c.name,
            Provider::Catalog(c) => &c.name,
        }
    }

    pub fn model(&self) -> &str {
        match self {
            Provider::Llm(c) => &c.model,
            Provider::Catalog(c) => &c.model,
        }
    }

    /// The prompt template file's text, if the provider is prompted with one.
    pub fn template(&self) -> Option<&str> {
        match self {
            Provider::Llm(c) => c.template.as_deref(),
            Provider::Catalog(_) => None,
        }
    }

    /// Whether asking again could give another answer (an LLM may; the catalog planner never).
    pub fn takes_feedback(&self) -> bool {
        matches!(self, Provider::Llm(_))
    }

    /// Asks for a plan of `task` over `fleet`, giving up at `deadline`; after `rejected` the
    /// prompt ends with the refused answer and the checker's reason. (The catalog planner reads
    /// the intent alone: a requester's reason does not change what it plans.)
    pub async fn ask(
        &self,
        fleet: (&Catalog, &Conditions),
        task: prompt::Task<'_>,
        rejected: Option<&Rejected>,
        deadline: Instant,
    ) -> ProviderResult {
        match self {
            Provider::Llm(client) => {
                let mut text = prompt::render(fleet.0, fleet.1, client.template.as_deref(), task);
                if let Some(r) = rejected {
                    text = prompt::with_feedback(&text, &r.answer, &r.reason);
                }
                client.ask(&text, fleet.0, deadline).await
            }
            Provider::Catalog(planner) => {
                let started = std::time::Instant::now();
                let raw = planner.answer(fleet, task.intent);
                ProviderResult::Answered {
                    raw,
                    latency_ms: started.elapsed().as_millis() as u64,
                    attempts: 1,
                }
            }
        }
    }
}

/// `choices[0].message.content` of a chat-completion response.
fn answer_content(body: &[u8]) -> Result<String, String> {
    let value: Value =
        serde_json::from_slice(body).map_err(|e| format!("the response is not JSON ({e})"))?;
    value["choices"][0]["message"]["content"]
        .as_str()
        .map(str::to_string)
        .ok_or_else(|| "the response has no choices[0].message.content text".to_string())
}

/// Cuts `text` to at most `max` bytes, on a character boundary.
fn truncate(text: &mut String, max: usize) {
    if text.len() > max {
        let mut end = max;
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        text.truncate(end);
    }
}

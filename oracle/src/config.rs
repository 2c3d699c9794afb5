//! The daemon's TOML configuration (`oracle.example.toml` documents every field).
//!
//! Loading is strict: unknown fields are refused, and every problem is reported as a
//! [`ConfigError`] naming the field (`providers[2].temperature`) and what is wrong with it. The
//! configuration holds only the *names* of the environment variables with API keys; the keys
//! themselves are read into [`Secret`]s, whose `Debug` never shows them.

use crate::structured::Structured;
use serde::Deserialize;
use std::fmt;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// OpenRouter's OpenAI-compatible API, the default provider base URL.
pub const DEFAULT_BASE_URL: &str = "https://openrouter.ai/api/v1";
/// Rounds asked at once, at most: each holds one connection per provider.
pub const MAX_CONCURRENT_ROUNDS: usize = 256;
/// Most feedback rounds per provider and round: each is a whole new answer within the deadline.
pub const MAX_FEEDBACK_ROUNDS: u32 = 5;
/// The chaincode accepts raw answers of at most 64 KiB.
pub const MAX_ANSWER_BYTES_LIMIT: usize = skillchain_api::report::MAX_RAW_ANSWER_BYTES;

/// A configuration problem: which field, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("config field `{field}`: {problem}")]
pub struct ConfigError {
    pub field: String,
    pub problem: String,
}

fn err(field: impl Into<String>, problem: impl Into<String>) -> ConfigError {
    ConfigError {
        field: field.into(),
        problem: problem.into(),
    }
}

/// A secret value (an API key). It is never printed: `Debug` shows `<redacted>` and there is no
/// `Display`.
#[derive(Clone, PartialEq, Eq)]
pub struct Secret(String);

impl Secret {
    pub fn new(value: impl Into<String>) -> Self {
        Secret(value.into())
    }

    /// The secret itself, for the one place that must send it (the `Authorization` header).
    pub fn expose(&self) -> &str {
        &self.0
    }
}

impl fmt::Debug for Secret {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("<redacted>")
    }
}

/// The whole daemon configuration.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Fabric channel of both chaincodes.
    pub channel: String,
    #[serde(default = "default_oracle_chaincode")]
    pub oracle_chaincode: String,
    #[serde(default = "default_planner_chaincode")]
    pub planner_chaincode: String,
    /// The oracle identity's connection file (peer endpoint, TLS CA, MSP ID, cert and key).
    pub connection_file: PathBuf,
    /// Where the event checkpoint is kept.
    pub checkpoint_file: PathBuf,
    /// Address of the `/metrics` and `/healthz` endpoint.
    #[serde(default = "default_metrics_address")]
    pub metrics_address: SocketAddr,
    /// Answers needed before a report is submitted; default 2f+1 of the providers.
    #[serde(default)]
    pub quorum: Option<usize>,
    /// A round closes this long after it started, whoever has not answered by then timed out.
    #[serde(default = "default_round_deadline_ms")]
    pub round_deadline_ms: u64,
    /// How many times SubmitPlan is tried on transient errors and MVCC conflicts.
    #[serde(default = "default_submit_attempts")]
    pub submit_attempts: u32,
    /// A request whose every SubmitPlan attempt failed (the planner's keys are hot while robots
    /// report) is tried again this long after, until it is planned or no longer PENDING.
    #[serde(default = "default_retry_interval_ms")]
    pub retry_interval_ms: u64,
    /// How many requests' rounds may ask the providers at once. Their reports are still
    /// submitted one at a time in ledger order, each with the reputations of its moment.
    #[serde(default = "default_concurrent_rounds")]
    pub concurrent_rounds: usize,
    /// How many times a provider whose answer is not a valid, feasible plan is asked again in a
    /// round, with the checker's reason appended to its prompt (0: never).
    #[serde(default = "default_feedback_rounds")]
    pub feedback_rounds: u32,
    pub providers: Vec<ProviderConfig>,
}

/// What answers for a provider.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProviderKind {
    /// An OpenAI-compatible chat-completion server.
    #[default]
    Openai,
    /// The catalog planner (`skillchain_catalog_planner::plan_intent`) in the daemon itself: no LLM, no key,
    /// no HTTP.
    Catalog,
}

/// The model name a catalog provider reports when its config gives none.
pub const CATALOG_MODEL: &str = "catalog-planner";

/// One OpenAI-compatible chat-completion provider.
#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProviderConfig {
    /// Provider name, as registered on the ledger with `RegisterOracle`.
    pub name: String,
    #[serde(default)]
    pub kind: ProviderKind,
    /// None: [`DEFAULT_BASE_URL`] (see [`ProviderConfig::base_url`]); a catalog provider has none.
    #[serde(default)]
    pub base_url: Option<String>,
    /// Required of an OpenAI-compatible provider; a catalog provider's defaults to
    /// [`CATALOG_MODEL`].
    #[serde(default)]
    pub model: String,
    /// Name of the environment variable holding the API key; none: no `Authorization` header.
    #[serde(default)]
    pub api_key_env: Option<String>,
    #[serde(default = "default_temperature")]
    pub temperature: f64,
    /// Longest answer to generate, in tokens (`max_tokens`); none: the server's own limit.
    /// Small local models can otherwise ramble to the end of their context.
    #[serde(default)]
    pub max_tokens: Option<u32>,
    /// Per-attempt HTTP timeout.
    #[serde(default = "default_timeout_ms")]
    pub timeout_ms: u64,
    #[serde(default = "default_max_answer_bytes")]
    pub max_answer_bytes: usize,
    /// Retries after a 429 or 5xx answer (or a connection error), with exponential backoff.
    #[serde(default = "default_max_retries")]
    pub max_retries: u32,
    /// First backoff; doubled on every retry. A `Retry-After` header replaces it.
    #[serde(default = "default_retry_backoff_ms")]
    pub retry_backoff_ms: u64,
    /// Longest wait honoured from a `Retry-After` header (and for any backoff).
    #[serde(default = "default_max_retry_wait_ms")]
    pub max_retry_wait_ms: u64,
    /// Optional prompt template file (relative to the config file).
    #[serde(default)]
    pub prompt_template: Option<PathBuf>,
    /// The template's text, read when the configuration is loaded.
    #[serde(skip)]
    pub template_text: Option<String>,
    /// Constrain answers to the catalog's plans: `json_schema`, `json_object` or `grammar`
    /// (see [`crate::structured`]); none: a plain request, as without this field.
    #[serde(default, deserialize_with = "structured_mode")]
    pub structured: Option<Structured>,
}

/// `structured`: one of [`crate::structured::ALLOWED`], with an error naming them otherwise.
fn structured_mode<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Structured>, D::Error> {
    let text = String::deserialize(d)?;
    Structured::deserialize(serde::de::value::StrDeserializer::<D::Error>::new(&text))
        .map(Some)
        .map_err(|_| {
            serde::de::Error::custom(format!(
                "unknown value {text:?} for `structured`: give {} (or leave it out)",
                crate::structured::ALLOWED
            ))
        })
}

impl fmt::Debug for ProviderConfig {
    /// Shows where the key comes from, never anything read from the environment.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ProviderConfig")
            .field("name", &self.name)
            .field("kind", &self.kind)
            .field("base_url", &self.base_url.as_deref().map(redact_url))
            .field("model", &self.model)
            .field("api_key_env", &self.api_key_env)
            .field("temperature", &self.temperature)
            .field("max_tokens", &self.max_tokens)
            .field("timeout_ms", &self.timeout_ms)
            .field("max_answer_bytes", &self.max_answer_bytes)
            .field("max_retries", &self.max_retries)
            .field("prompt_template", &self.prompt_template)
            .field("structured", &self.structured)
            .finish_non_exhaustive()
    }
}

/// A URL with any `user:password@` part replaced, for logs.
pub fn redact_url(url: &str) -> String {
    let Some(scheme_end) = url.find("://").map(|at| at + 3) else {
        return url.to_string();
    };
    // User-info ends at the last '@' of the authority, which ends at the first '/', '?' or '#'.
    let rest = &url[scheme_end..];
    let authority = &rest[..rest.find(['/', '?', '#']).unwrap_or(rest.len())];
    match authority.rfind('@') {
        Some(at) => format!(
            "{}<redacted>@{}",
            &url[..scheme_end],
            &url[scheme_end + at + 1..]
        ),
        None => url.to_string(),
    }
}

fn default_oracle_chaincode() -> String {
    skillchain_api::ORACLE_CHAINCODE.into()
}
fn default_planner_chaincode() -> String {
    skillchain_api::PLANNER_CHAINCODE.into()
}
fn default_metrics_address() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 9464))
}
fn default_round_deadline_ms() -> u64 {
    60_000
}
fn default_submit_attempts() -> u32 {
    5
}
fn default_retry_interval_ms() -> u64 {
    5_000
}
fn default_concurrent_rounds() -> usize {
    8
}
fn default_feedback_rounds() -> u32 {
    1
}
fn default_temperature() -> f64 {
    1.0
}
fn default_timeout_ms() -> u64 {
    30_000
}
fn default_max_answer_bytes() -> usize {
    16 << 10
}
fn default_max_retries() -> u32 {
    2
}
fn default_retry_backoff_ms() -> u64 {
    500
}
fn default_max_retry_wait_ms() -> u64 {
    10_000
}

/// The field an error at `span` of a config text is about: `named`, or else the key of the
/// line; prefixed with `providers[i].` inside the i-th provider table.
fn field_at(text: &str, span: std::ops::Range<usize>, named: Option<&str>) -> Option<String> {
    let before = &text[..span.start.min(text.len())];
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let key = match named {
        Some(name) => name,
        None => text[start..end].split_once('=')?.0.trim(),
    };
    let tables = text[..end]
        .lines()
        .filter(|l| l.trim() == "[[providers]]")
        .count();
    Some(match tables {
        0 => key.to_string(),
        n => format!("providers[{}].{key}", n - 1),
    })
}

/// 2f+1 where f = ⌊(n−1)/3⌋ providers may be faulty: 3 of 4, 1 of 1..3, 5 of 7 (the rule the
/// oracle chaincode's committee mode applies to its nodes too).
pub use skillchain_api::committee::default_quorum;

impl Config {
    /// Reads and validates the file at `path`; relative paths in it are relative to its folder.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            err(
                "(file)",
                format!("cannot read config file {}: {e}", path.display()),
            )
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Config::from_toml(&text, base)
    }

    /// Parses and validates TOML text; relative paths are resolved against `base`.
    pub fn from_toml(text: &str, base: &Path) -> Result<Config, ConfigError> {
        let mut config: Config = toml::from_str(text).map_err(|e| {
            let message = e.message();
            // "missing field `x`" / "unknown field `x`" name it; otherwise the key at the error.
            let named = message
                .split('`')
                .nth(1)
                .filter(|_| message.contains(" field `"));
            let field = match e.span() {
                Some(span) => field_at(text, span, named),
                None => named.map(str::to_string),
            }
            .unwrap_or_else(|| "(syntax)".into());
            err(field, e.to_string().trim_end().to_string())
        })?;
        config.resolve(base)?;
        config.validate()?;
        Ok(config)
    }

    fn resolve(&mut self, base: &Path) -> Result<(), ConfigError> {
        // `join` keeps an absolute path as it is.
        let at = |p: &PathBuf| base.join(p);
        self.connection_file = at(&self.connection_file);
        self.checkpoint_file = at(&self.checkpoint_file);
        for (i, p) in self.providers.iter_mut().enumerate() {
            if p.kind == ProviderKind::Catalog && p.model.is_empty() {
                p.model = CATALOG_MODEL.into();
            }
            if let Some(template) = &p.prompt_template {
                let path = at(template);
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    err(
                        format!("providers[{i}].prompt_template"),
                        format!("cannot read {}: {e}", path.display()),
                    )
                })?;
                if text.trim().is_empty() {
                    return Err(err(
                        format!("providers[{i}].prompt_template"),
                        format!("{} is empty", path.display()),
                    ));
                }
                p.prompt_template = Some(path);
                p.template_text = Some(text);
            }
        }
        Ok(())
    }

    fn validate(&self) -> Result<(), ConfigError> {
        for (field, value) in [
            ("channel", &self.channel),
            ("oracle_chaincode", &self.oracle_chaincode),
            ("planner_chaincode", &self.planner_chaincode),
        ] {
            if value.trim().is_empty() {
                return Err(err(field, "must not be empty"));
            }
        }
        if !(1..=MAX_CONCURRENT_ROUNDS).contains(&self.concurrent_rounds) {
            return Err(err(
                "concurrent_rounds",
                format!(
                    "is {}; give 1 (one request at a time) to {MAX_CONCURRENT_ROUNDS}",
                    self.concurrent_rounds
                ),
            ));
        }
        if self.feedback_rounds > MAX_FEEDBACK_ROUNDS {
            return Err(err(
                "feedback_rounds",
                format!(
                    "is {}; give 0 (never ask again) to {MAX_FEEDBACK_ROUNDS}",
                    self.feedback_rounds
                ),
            ));
        }
        if self.providers.is_empty() {
            return Err(err(
                "providers",
                "at least one [[providers]] entry is needed",
            ));
        }
        if self.round_deadline_ms == 0 {
            return Err(err("round_deadline_ms", "must be more than 0"));
        }
        if self.submit_attempts == 0 {
            return Err(err("submit_attempts", "must be at least 1"));
        }
        if self.retry_interval_ms == 0 {
            return Err(err("retry_interval_ms", "must be more than 0"));
        }
        let n = self.providers.len();
        if let Some(q) = self.quorum {
            if q == 0 || q > n {
                return Err(err(
                    "quorum",
                    format!("must be between 1 and the number of providers ({n}), got {q}"),
                ));
            }
        }
        for (i, p) in self.providers.iter().enumerate() {
            p.validate(i, &self.providers[..i])?;
        }
        Ok(())
    }

    /// The configured quorum, or 2f+1 of the providers.
    pub fn quorum(&self) -> usize {
        self.quorum
            .unwrap_or_else(|| default_quorum(self.providers.len()))
    }

    /// Where committee mode journals this node's answers: beside the checkpoint file.
    pub fn committee_journal(&self) -> PathBuf {
        let mut name = self.checkpoint_file.clone().into_os_string();
        name.push(".committee");
        PathBuf::from(name)
    }

    pub fn round_deadline(&self) -> Duration {
        Duration::from_millis(self.round_deadline_ms)
    }

    pub fn retry_interval(&self) -> Duration {
        Duration::from_millis(self.retry_interval_ms)
    }
}

impl ProviderConfig {
    /// Refuses what this provider (`providers[i]`, after `earlier`) cannot run with: a name
    /// that is not unique or not plain, fields its kind ignores, limits out of range.
    fn validate(&self, i: usize, earlier: &[ProviderConfig]) -> Result<(), ConfigError> {
        let field = |name: &str| format!("providers[{i}].{name}");
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(err(
                field("name"),
                format!(
                    "{:?} must be 1 or more ASCII letters, digits, '-', '_' or '.'",
                    self.name
                ),
            ));
        }
        if let Some(j) = earlier.iter().position(|q| q.name == self.name) {
            return Err(err(
                field("name"),
                format!("{:?} is also the name of providers[{j}]", self.name),
            ));
        }
        if self.kind == ProviderKind::Catalog {
            // It plans inside the daemon: anything about reaching or prompting a model
            // would be silently ignored, so it is refused.
            let given = [
                ("base_url", self.base_url.is_some()),
                ("api_key_env", self.api_key_env.is_some()),
                ("prompt_template", self.prompt_template.is_some()),
                ("max_tokens", self.max_tokens.is_some()),
            ];
            if let Some((name, _)) = given.iter().find(|(_, given)| *given) {
                return Err(err(
                    field(name),
                    "a provider of kind = \"catalog\" is the catalog planner inside the daemon (no LLM, no HTTP, no key); remove this field, or use kind = \"openai\"",
                ));
            }
        }
        let base_url = self.base_url();
        if !(base_url.starts_with("http://") || base_url.starts_with("https://")) {
            return Err(err(
                field("base_url"),
                format!(
                    "{:?} must start with http:// or https://",
                    redact_url(base_url)
                ),
            ));
        }
        if self.model.trim().is_empty() {
            return Err(err(field("model"), "must not be empty"));
        }
        if let Some(var) = &self.api_key_env {
            if var.is_empty() || var.contains('=') {
                return Err(err(
                    field("api_key_env"),
                    "must be the name of an environment variable",
                ));
            }
        }
        if !(0.0..=2.0).contains(&self.temperature) {
            return Err(err(
                field("temperature"),
                format!("must be between 0 and 2, got {}", self.temperature),
            ));
        }
        if self.max_tokens == Some(0) {
            return Err(err(
                field("max_tokens"),
                "must be more than 0 (or left out)",
            ));
        }
        if self.timeout_ms == 0 {
            return Err(err(field("timeout_ms"), "must be more than 0"));
        }
        if self.max_answer_bytes == 0 || self.max_answer_bytes > MAX_ANSWER_BYTES_LIMIT {
            return Err(err(
                field("max_answer_bytes"),
                format!(
                    "must be between 1 and {MAX_ANSWER_BYTES_LIMIT} (the chaincode's limit), got {}",
                    self.max_answer_bytes
                ),
            ));
        }
        if self.max_retries > 10 {
            return Err(err(
                field("max_retries"),
                format!("at most 10, got {}", self.max_retries),
            ));
        }
        Ok(())
    }

    /// The API base the client POSTs to.
    pub fn base_url(&self) -> &str {
        self.base_url.as_deref().unwrap_or(DEFAULT_BASE_URL)
    }

    /// Reads the API key from the environment variable the config names.
    pub fn api_key(&self, index: usize) -> Result<Option<Secret>, ConfigError> {
        let Some(var) = &self.api_key_env else {
            return Ok(None);
        };
        match std::env::var(var) {
            Ok(value) if !value.is_empty() => Ok(Some(Secret::new(value))),
            _ => Err(err(
                format!("providers[{index}].api_key_env"),
                format!("environment variable {var} is not set (or empty)"),
            )),
        }
    }
}

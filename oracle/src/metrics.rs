//! Prometheus text metrics and the `/metrics` + `/healthz` endpoint.
//!
//! | metric | type | labels |
//! |---|---|---|
//! | `skillchain_oracle_requests_total` | counter | `outcome`: planned, already_done, no_quorum, no_valid_plan, refused, failed, abandoned |
//! | `skillchain_oracle_provider_latency_seconds` | histogram | `provider` (answers and failures alike) |
//! | `skillchain_oracle_errors_total` | counter | `provider` (or `ledger`), `kind` |
//! | `skillchain_oracle_reputation` | gauge | `provider`: the on-ledger value last read or committed |
//! | `skillchain_oracle_checkpoint_block` | gauge | block of the last handled event |
//! | `skillchain_oracle_stage_seconds` | histogram | `stage` of a planned request: `providers` (its round), `queued` (answers in hand, waiting for the earlier requests' submissions), `report` (reputations read, report built), `submit` (SubmitPlan sent → committed), `event_to_submit` (the round's start → SubmitPlan sent) |

use axum::routing::get;
use axum::Router;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

/// Upper bounds of the latency buckets, in seconds.
const BUCKETS: [f64; 15] = [
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 120.0,
];
/// Raw stage durations kept for [`Metrics::stage_samples`], per stage (the oldest are dropped).
const MAX_SAMPLES: usize = 100_000;

#[derive(Default, Clone)]
struct Histogram {
    counts: [u64; BUCKETS.len()],
    count: u64,
    sum: f64,
}

impl Histogram {
    fn observe(&mut self, seconds: f64) {
        if let Some(i) = BUCKETS.iter().position(|&b| seconds <= b) {
            self.counts[i] += 1;
        }
        self.count += 1;
        self.sum += seconds;
    }

    /// Writes the `_bucket`, `_sum` and `_count` lines of `name` for the label `key="value"`.
    fn render(&self, w: &mut String, name: &str, key: &str, value: &str) {
        let v = label(value);
        let mut cumulative = 0;
        for (bound, n) in BUCKETS.iter().zip(self.counts) {
            cumulative += n;
            let _ = writeln!(
                w,
                "{name}_bucket{{{key}=\"{v}\",le=\"{bound}\"}} {cumulative}"
            );
        }
        let _ = writeln!(
            w,
            "{name}_bucket{{{key}=\"{v}\",le=\"+Inf\"}} {}",
            self.count
        );
        let _ = writeln!(w, "{name}_sum{{{key}=\"{v}\"}} {}", self.sum);
        let _ = writeln!(w, "{name}_count{{{key}=\"{v}\"}} {}", self.count);
    }
}

#[derive(Default)]
struct Inner {
    requests: BTreeMap<String, u64>,
    latency: BTreeMap<String, Histogram>,
    stages: BTreeMap<String, (Histogram, std::collections::VecDeque<f64>)>,
    errors: BTreeMap<(String, String), u64>,
    reputations: BTreeMap<String, f64>,
    checkpoint_block: u64,
}

/// The daemon's metrics, shared by every part of it.
#[derive(Default)]
pub struct Metrics {
    inner: Mutex<Inner>,
}

/// Prometheus label values escape `\`, `"` and newlines.
fn label(value: &str) -> String {
    value
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

impl Metrics {
    pub fn new() -> Arc<Metrics> {
        Arc::new(Metrics::default())
    }

    pub fn request(&self, outcome: &str) {
        *self
            .inner
            .lock()
            .unwrap()
            .requests
            .entry(outcome.into())
            .or_default() += 1;
    }

    pub fn latency(&self, provider: &str, seconds: f64) {
        let mut inner = self.inner.lock().unwrap();
        inner
            .latency
            .entry(provider.into())
            .or_default()
            .observe(seconds);
    }

    /// How long one planned request spent in `stage` (see the module table).
    pub fn stage(&self, stage: &str, seconds: f64) {
        let mut inner = self.inner.lock().unwrap();
        let (h, samples) = inner.stages.entry(stage.into()).or_default();
        h.observe(seconds);
        if samples.len() == MAX_SAMPLES {
            samples.pop_front();
        }
        samples.push_back(seconds);
    }

    /// The durations recorded for `stage`, oldest first, for benchmarks.
    pub fn stage_samples(&self, stage: &str) -> Vec<f64> {
        let inner = self.inner.lock().unwrap();
        inner
            .stages
            .get(stage)
            .map(|(_, s)| s.iter().copied().collect())
            .unwrap_or_default()
    }

    pub fn error(&self, source: &str, kind: &str) {
        *self
            .inner
            .lock()
            .unwrap()
            .errors
            .entry((source.into(), kind.into()))
            .or_default() += 1;
    }

    pub fn reputation(&self, provider: &str, value: f64) {
        self.inner
            .lock()
            .unwrap()
            .reputations
            .insert(provider.into(), value);
    }

    pub fn checkpoint(&self, block: u64) {
        self.inner.lock().unwrap().checkpoint_block = block;
    }

    /// A counter's value, for tests and logs.
    pub fn requests(&self, outcome: &str) -> u64 {
        self.inner
            .lock()
            .unwrap()
            .requests
            .get(outcome)
            .copied()
            .unwrap_or(0)
    }

    /// The Prometheus text exposition.
    pub fn render(&self) -> String {
        let inner = self.inner.lock().unwrap();
        let mut out = String::new();
        let w = &mut out;
        const REQUESTS: &str = "skillchain_oracle_requests_total";
        header(w, REQUESTS, "Requests handled, by outcome.", "counter");
        for (outcome, n) in &inner.requests {
            let _ = writeln!(w, "{REQUESTS}{{outcome=\"{}\"}} {n}", label(outcome));
        }
        const LATENCY: &str = "skillchain_oracle_provider_latency_seconds";
        let help = "Time to a provider's answer or failure.";
        header(w, LATENCY, help, "histogram");
        for (provider, h) in &inner.latency {
            h.render(w, LATENCY, "provider", provider);
        }
        const STAGES: &str = "skillchain_oracle_stage_seconds";
        let help = "Time a planned request spent in each stage.";
        header(w, STAGES, help, "histogram");
        for (stage, (h, _)) in &inner.stages {
            h.render(w, STAGES, "stage", stage);
        }
        const ERRORS: &str = "skillchain_oracle_errors_total";
        let help = "Errors, by source (provider or ledger) and kind.";
        header(w, ERRORS, help, "counter");
        for ((source, kind), n) in &inner.errors {
            let (source, kind) = (label(source), label(kind));
            let _ = writeln!(w, "{ERRORS}{{source=\"{source}\",kind=\"{kind}\"}} {n}");
        }
        const REPUTATION: &str = "skillchain_oracle_reputation";
        let help = "On-ledger reputation of each provider.";
        header(w, REPUTATION, help, "gauge");
        for (provider, value) in &inner.reputations {
            let _ = writeln!(
                w,
                "{REPUTATION}{{provider=\"{}\"}} {value}",
                label(provider)
            );
        }
        const CHECKPOINT: &str = "skillchain_oracle_checkpoint_block";
        header(w, CHECKPOINT, "Block of the last handled event.", "gauge");
        let _ = writeln!(w, "{CHECKPOINT} {}", inner.checkpoint_block);
        out
    }
}

/// The `# HELP` and `# TYPE` lines that open metric `name`'s family.
fn header(w: &mut String, name: &str, help: &str, kind: &str) {
    let _ = writeln!(w, "# HELP {name} {help}");
    let _ = writeln!(w, "# TYPE {name} {kind}");
}

/// Serves `/metrics` and `/healthz` on `listener` until the task is aborted.
pub async fn serve(
    listener: tokio::net::TcpListener,
    metrics: Arc<Metrics>,
) -> std::io::Result<()> {
    let app = Router::new()
        .route(
            "/metrics",
            get(move || {
                let metrics = metrics.clone();
                async move {
                    (
                        [("content-type", "text/plain; version=0.0.4")],
                        metrics.render(),
                    )
                }
            }),
        )
        .route("/healthz", get(|| async { "ok\n" }));
    axum::serve(listener, app).await
}

/// Binds the metrics address (port 0 picks a free one) and returns the bound address.
pub async fn bind(address: SocketAddr) -> std::io::Result<(tokio::net::TcpListener, SocketAddr)> {
    let listener = tokio::net::TcpListener::bind(address).await?;
    let bound = listener.local_addr()?;
    Ok((listener, bound))
}

//! The JSON the chaincodes answer, as the commands read it. Requests, jobs, robots and
//! assignments are the contracts' own types; the stored report's derivation, reputations, list
//! pages and event payloads are read here, leniently (extra fields are ignored).

use serde::Deserialize;
use skillchain_chaincode::oracle::Request;
use skillchain_chaincode::planner::{Assignment, JobStatus};
use skillchain_chaincode::report::Report;
use skillchain_plan::{Hundredths, Reputation};

/// `GetRequest`: the request and, once planned, its stored report.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RequestWithReport {
    #[serde(flatten)]
    pub request: Request,
    #[serde(default)]
    pub report: Option<StoredReport>,
}

/// A report as OracleSC stores it: what the oracle submitted and the contract's own round.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct StoredReport {
    pub submitted: Report,
    pub verified: Round,
    pub submitted_by: String,
    pub tx_id: String,
}

/// The contract's round (`skillchain_plan::Outcome` as JSON).
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Round {
    pub method: String,
    /// Matrix rows and columns follow this order.
    pub providers: Vec<String>,
    pub matrix: Vec<Vec<Hundredths>>,
    pub scores: Vec<Score>,
    pub initial_reputation: Hundredths,
    pub selection: Selection,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Score {
    pub provider: String,
    /// The parsed plan; `None` when the answer was missing or invalid.
    pub plan: Option<String>,
    pub row_sum: Hundredths,
    pub reputation_before: Reputation,
    pub weighted: f64,
    pub reputation_after: Reputation,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase", tag = "kind")]
pub enum Selection {
    Winner {
        provider: String,
        plan: String,
        reason: String,
    },
    NoValidPlan,
}

/// One entry of `GetReputations`.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ReputationView {
    pub provider: String,
    pub model: String,
    pub rounds: u64,
    pub value: f64,
}

/// A page of `ListRequests` / `ListJobs`.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Page<T> {
    pub items: Vec<T>,
    /// Empty on the last page.
    pub bookmark: String,
}

/// The fields of any event payload of either chaincode: `IntentSubmitted` carries the request
/// (`id`, `intent`, `requester`), every other event a job update (`requestId`, `jobStatus`, …)
/// and `PlanCommitted` also the plan and its winner.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct EventPayload {
    pub id: Option<String>,
    pub intent: Option<String>,
    pub requester: Option<String>,
    pub request_id: Option<String>,
    pub plan: Option<String>,
    pub winner: Option<String>,
    pub job_status: Option<JobStatus>,
    pub step_index: Option<usize>,
    pub robot_id: Option<String>,
    pub reason: Option<String>,
    #[serde(default)]
    pub assignments: Vec<Assignment>,
}

impl EventPayload {
    /// Reads a payload; `None` when it is not a JSON object. A key given twice counts with its
    /// last value (`PlanCommitted` carries `requestId` twice: its own and the job update's).
    pub fn parse(payload: &[u8]) -> Option<EventPayload> {
        let value: serde_json::Value = serde_json::from_slice(payload).ok()?;
        serde_json::from_value(value).ok()
    }

    /// The request the event is about.
    pub fn request(&self) -> Option<&str> {
        self.request_id.as_deref().or(self.id.as_deref())
    }
}

/// `bytes` as `T`, or an error that names what `function` answered.
pub fn parse<'a, T: Deserialize<'a>>(function: &str, bytes: &'a [u8]) -> anyhow::Result<T> {
    serde_json::from_slice(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{function} answered JSON this skillchain does not understand ({e}): {}",
            String::from_utf8_lossy(&bytes[..bytes.len().min(200)])
        )
    })
}

//! The oracle's report as `SubmitPlan` takes it, and the report as OracleSC stores it.
//!
//! # Report JSON (the `reportJson` argument of `SubmitPlan`)
//!
//! ```json
//! {
//!   "requestId": "9c1e…",                      // the request this report answers
//!   "intentHash": "3f2a…",                     // SHA-256 (hex) of the request's intent, as stored
//!   "answers": [                               // exactly one per registered provider, any order
//!     { "provider": "gpt", "model": "gpt-4o",   // both as registered with RegisterOracle
//!       "rawAnswer": "Atlas:Navigate;Atlas:Grasp",  // the provider's answer, verbatim
//!       "latencyMs": 812,                      // optional, informational
//!       "attempts": 2 },                       // optional, informational: questions asked
//!                                              // (over 1: the oracle's feedback rounds asked
//!                                              // again after an invalid or infeasible answer)
//!     { "provider": "claude", "model": "claude-3-5-sonnet",
//!       "reason": "timeout",                   // instead of rawAnswer: "timeout" or "error"
//!       "detail": "no answer within 30 s" }    // optional, at most 1 KiB
//!   ],
//!   "matrix": [[100, 0], [0, 100]],            // LCS similarities in hundredths (67 = 0.67),
//!                                              // rows and columns in the order of "answers";
//!                                              // a missing or invalid answer is an empty plan
//!   "winner": { "provider": "gpt",             // the provider whose plan the oracle selected
//!               "plan": "Atlas:Navigate;Atlas:Grasp" }, // its plan in canonical text form;
//!                                              // null: no answer is a feasible plan
//!   "reputationEpoch": 12                      // optional: the epoch whose snapshot weighed the
//!                                              // answers (GetReputationEpoch), the latest or
//!                                              // the one before; absent: the latest
//! }
//! ```
//!
//! Unknown fields are refused, so a misspelt field is reported rather than ignored.

use serde::{Deserialize, Serialize};
pub use skillchain_plan::Selection;
use skillchain_plan::{Hundredths, Reputation};

/// Largest report accepted, which bounds the work of every endorsing peer.
pub const MAX_REPORT_BYTES: usize = 1 << 20;
/// Largest raw answer accepted per provider.
pub const MAX_RAW_ANSWER_BYTES: usize = 64 << 10;
/// Largest `detail` text of a missing answer.
pub const MAX_DETAIL_BYTES: usize = 1 << 10;

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Report {
    pub request_id: String,
    pub intent_hash: String,
    pub answers: Vec<ReportAnswer>,
    pub matrix: Vec<Vec<Hundredths>>,
    /// `None`: the report claims that no answer is a valid, feasible plan.
    #[serde(default)]
    pub winner: Option<ClaimedWinner>,
    /// The epoch whose reputation snapshot weighed the answers
    /// ([`crate::reputation`]); `None`: the latest, as the contract reads it at endorsement
    /// (a fold ordered before the report then invalidates it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reputation_epoch: Option<u64>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ReportAnswer {
    pub provider: String,
    pub model: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raw_answer: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<MissingReason>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency_ms: Option<u64>,
    /// How many times the provider was asked before this answer; never scored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attempts: Option<u32>,
}

/// Why a provider has no answer in the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MissingReason {
    Timeout,
    Error,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ClaimedWinner {
    pub provider: String,
    pub plan: String,
}

/// A provider as registered with `RegisterOracle`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ProviderRegistration {
    pub provider: String,
    pub model: String,
    /// Enrollment id of the oracle identity that serves this provider.
    pub oracle_id: String,
}

impl Report {
    /// A report from `reportJson`, or why it is not one. Its size (at most [`MAX_REPORT_BYTES`])
    /// and depth are the chaincode's to check at the door, as for every stored argument.
    pub fn from_json(text: &str) -> Result<Report, String> {
        serde_json::from_str(text).map_err(|e| format!("reportJson is not a valid report: {e}"))
    }
}

/// A report as stored and as `GetRequest` answers it: what the oracle submitted and the
/// contract's own round. The contract writes it with borrowed parts
/// (`StoredReport<&Report, &skillchain_plan::RoundOutcome>`); readers get the owned defaults.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct StoredReport<S = Report, V = VerifiedRound> {
    pub submitted: S,
    /// The contract's own round: providers, matrix, scores, reputations before and after, winner.
    /// "Before" is the snapshot of [`StoredReport::reputation_epoch`], "after" that snapshot
    /// with this round's row sum recorded: what the round adds, not the running mean after it
    /// (rounds of one epoch do not see each other; `GetReputations` counts them all).
    pub verified: V,
    /// The epoch whose reputation snapshot the contract weighed the answers with.
    #[serde(default)]
    pub reputation_epoch: u64,
    pub submitted_by: String,
    pub tx_id: String,
}

/// The contract's round as stored (`skillchain_plan::RoundOutcome` as JSON).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct VerifiedRound {
    pub method: String,
    /// Matrix rows and columns follow this order.
    pub providers: Vec<String>,
    pub matrix: Vec<Vec<Hundredths>>,
    pub scores: Vec<Score>,
    pub initial_reputation: Hundredths,
    pub selection: Selection,
}

/// How one provider fared in the round (`skillchain_plan::ProviderScore` as JSON).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Score {
    pub provider: String,
    /// The parsed plan; `None` when the answer was missing or invalid.
    pub plan: Option<String>,
    pub row_sum: Hundredths,
    pub reputation_before: Reputation,
    pub weighted: f64,
    pub reputation_after: Reputation,
    /// Why this valid plan could not win: the first condition it breaks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<String>,
}

//! The chaincode events, by name, with their payloads. OracleSC emits [`INTENT_SUBMITTED`] (the
//! [`Request`](crate::oracle::Request)), [`PLAN_COMMITTED`] ([`PlanCommitted`]), [`JOB_FAILED`]
//! for a request that will never be a job (a [`JobUpdate`] without steps), and in committee mode
//! [`ANSWER_COMMITTED`] and [`ANSWER_REVEALED`] ([`AnswerEvent`]), and for a request whose
//! requester approves its plan [`PLAN_AWAITING_APPROVAL`] (the request, PLANNED, no job yet;
//! `PlanCommitted` follows its approval) and [`PLAN_REJECTED`] (the request, PENDING again for
//! its feedback round); PlannerSC emits
//! [`TASK_ASSIGNED`], [`TASK_COMPLETED`], [`JOB_COMPLETED`] and [`JOB_FAILED`] (a [`JobUpdate`]).
//! A transaction emits at most one event.

use crate::oracle::ReputationView;
use crate::planner::{Assignment, JobStatus, JobUpdate};
use serde::{Deserialize, Serialize};

pub const INTENT_SUBMITTED: &str = "IntentSubmitted";
pub const PLAN_COMMITTED: &str = "PlanCommitted";
pub const ANSWER_COMMITTED: &str = "AnswerCommitted";
pub const ANSWER_REVEALED: &str = "AnswerRevealed";
pub const PLAN_AWAITING_APPROVAL: &str = "PlanAwaitingApproval";
pub const PLAN_REJECTED: &str = "PlanRejected";
pub const TASK_ASSIGNED: &str = "TaskAssigned";
pub const TASK_COMPLETED: &str = "TaskCompleted";
pub const JOB_COMPLETED: &str = "JobCompleted";
pub const JOB_FAILED: &str = "JobFailed";

/// The events after which a request waits for a plan: the oracle nodes start a round on each.
pub const ROUND_EVENTS: [&str; 2] = [INTENT_SUBMITTED, PLAN_REJECTED];

/// `PlanCommitted`: the plan, its winner, the planner's `AssignPlan` reply (the job update, whose
/// request id is the event's) and every provider's reputation as the round left it: the
/// snapshot it weighed with and its own row sum (the stored report's `reputationAfter`; the
/// other rounds of its epoch are counted by `GetReputations`, not here).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct PlanCommitted {
    // The request id comes with the flattened job update; a second field would repeat the key.
    pub plan: String,
    pub winner: String,
    #[serde(flatten)]
    pub job: JobUpdate,
    pub reputations: Vec<ReputationView>,
}

/// `AnswerCommitted` / `AnswerRevealed`: which committee node did it, for which request.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct AnswerEvent {
    pub request_id: String,
    pub oracle_id: String,
    pub provider: String,
}

/// The fields of any event payload of either chaincode, read leniently (a field an event does not
/// carry is `None`, extra fields are ignored): `IntentSubmitted` carries the request (`id`,
/// `intent`, `requester`), every other event a job update (`requestId`, `jobStatus`, …) and
/// `PlanCommitted` also the plan and its winner.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct EventFields {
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

impl EventFields {
    /// Reads a payload; `None` when it is not a JSON object of these fields. A key given twice
    /// counts with its last value.
    pub fn parse(payload: &[u8]) -> Option<EventFields> {
        let value: serde_json::Value = serde_json::from_slice(payload).ok()?;
        serde_json::from_value(value).ok()
    }

    /// The request the event is about.
    pub fn request(&self) -> Option<&str> {
        self.request_id.as_deref().or(self.id.as_deref())
    }
}

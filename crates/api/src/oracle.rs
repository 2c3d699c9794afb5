//! OracleSC's wire: its function names, the request and its status (with the requester's
//! approval of its plan, when asked for), registered providers and their reputations, and what
//! `GetRequest` and `GetHistory` answer.

use crate::committee::{Commitment, RequestCommittee, Reveal};
use crate::identity::Caller;
use crate::report::{ProviderRegistration, StoredReport};
use crate::sha256_hex;
use crate::time::Timestamp;
use serde::{Deserialize, Serialize};
use skillchain_plan::{Hundredths, Reputation};

pub const SUBMIT_INTENT: &str = "SubmitIntent";
pub const SUBMIT_PLAN: &str = "SubmitPlan";
pub const GET_REQUEST: &str = "GetRequest";
pub const LIST_REQUESTS: &str = "ListRequests";
pub const LIST_NEWEST_REQUESTS: &str = "ListNewestRequests";
pub const GET_REPUTATIONS: &str = "GetReputations";
pub const REGISTER_ORACLE: &str = "RegisterOracle";
pub const EXPIRE_REQUEST: &str = "ExpireRequest";
pub const GET_HISTORY: &str = "GetHistory";
pub const SET_ORACLE_MODE: &str = "SetOracleMode";
pub const GET_COMMITTEE: &str = "GetCommittee";
pub const COMMIT_ANSWER: &str = "CommitAnswer";
pub const REVEAL_ANSWER: &str = "RevealAnswer";
pub const FINALIZE_PLAN: &str = "FinalizePlan";
pub const SET_CONDITIONS: &str = "SetConditions";
pub const GET_CONDITIONS: &str = "GetConditions";
pub const SET_REQUEST_QUOTA: &str = "SetRequestQuota";
pub const GET_REPUTATION_EPOCH: &str = "GetReputationEpoch";
pub const FOLD_REPUTATIONS: &str = "FoldReputations";
pub const SET_REPUTATION_EPOCH: &str = "SetReputationEpoch";
pub const APPROVE_COMMITTEE_CHANGE: &str = "ApproveCommitteeChange";
pub const REJECT_COMMITTEE_CHANGE: &str = "RejectCommitteeChange";
pub const SUBMIT_INTENT_FOR_APPROVAL: &str = "SubmitIntentForApproval";
pub const APPROVE_INTENT: &str = "ApproveIntent";
pub const REJECT_INTENT: &str = "RejectIntent";
pub const SET_APPROVAL_POLICY: &str = "SetApprovalPolicy";

/// Every function of the contract, as the peer CLI calls them.
pub const FUNCTIONS: [&str; 26] = [
    SUBMIT_INTENT,
    SUBMIT_PLAN,
    GET_REQUEST,
    LIST_REQUESTS,
    LIST_NEWEST_REQUESTS,
    GET_REPUTATIONS,
    REGISTER_ORACLE,
    EXPIRE_REQUEST,
    GET_HISTORY,
    SET_ORACLE_MODE,
    GET_COMMITTEE,
    COMMIT_ANSWER,
    REVEAL_ANSWER,
    FINALIZE_PLAN,
    SET_CONDITIONS,
    GET_CONDITIONS,
    SET_REQUEST_QUOTA,
    GET_REPUTATION_EPOCH,
    FOLD_REPUTATIONS,
    SET_REPUTATION_EPOCH,
    APPROVE_COMMITTEE_CHANGE,
    REJECT_COMMITTEE_CHANGE,
    SUBMIT_INTENT_FOR_APPROVAL,
    APPROVE_INTENT,
    REJECT_INTENT,
    SET_APPROVAL_POLICY,
];

/// The functions open to any member org's identity (the roster's: [`crate::roster`]): the
/// reads, and `ExpireRequest`, which fails only what is overdue.
pub const OPEN_TO_MEMBERS: [&str; 9] = [
    GET_REQUEST,
    LIST_REQUESTS,
    LIST_NEWEST_REQUESTS,
    GET_REPUTATIONS,
    GET_REPUTATION_EPOCH,
    EXPIRE_REQUEST,
    GET_HISTORY,
    GET_COMMITTEE,
    GET_CONDITIONS,
];

/// A requester's most PENDING requests, and most RUNNING jobs, when the users' admin set none.
pub const DEFAULT_MAX_PENDING_REQUESTS: usize = 50;
pub const DEFAULT_MAX_RUNNING_JOBS: usize = 50;
/// The largest either limit of `SetRequestQuota` may be.
pub const MAX_QUOTA: usize = 1_000_000;

/// What one requester may hold at once (`SetRequestQuota`'s answer): so that one member's flood
/// leaves the providers and the robots to everyone else.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RequestQuota {
    pub max_pending_requests: usize,
    pub max_running_jobs: usize,
}

impl Default for RequestQuota {
    fn default() -> Self {
        RequestQuota {
            max_pending_requests: DEFAULT_MAX_PENDING_REQUESTS,
            max_running_jobs: DEFAULT_MAX_RUNNING_JOBS,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum RequestStatus {
    Pending,
    Planned,
    Failed,
}

impl RequestStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            RequestStatus::Pending => "PENDING",
            RequestStatus::Planned => "PLANNED",
            RequestStatus::Failed => "FAILED",
        }
    }

    /// The status `text` names (`PENDING`, `PLANNED`, `FAILED`), if any.
    pub fn parse(text: &str) -> Option<RequestStatus> {
        match text {
            "PENDING" => Some(RequestStatus::Pending),
            "PLANNED" => Some(RequestStatus::Planned),
            "FAILED" => Some(RequestStatus::Failed),
            _ => None,
        }
    }
}

/// A user's intent and what became of it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Request {
    /// The id of the transaction that submitted the intent.
    pub id: String,
    pub intent: String,
    /// SHA-256 of the intent's UTF-8 bytes, lowercase hex.
    pub intent_hash: String,
    /// Enrollment id of the user who submitted it.
    pub requester: String,
    pub requester_msp: String,
    pub status: RequestStatus,
    pub created_at: Timestamp,
    /// After this time a request still PENDING may be expired.
    pub expires_at: Timestamp,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub winner: Option<String>,
    /// The SubmitPlan transaction that planned it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planned_tx_id: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planned_at: Option<Timestamp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed_at: Option<Timestamp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fail_reason: Option<String>,
    /// Submitted in committee mode: the nodes that answer, the quorum and the deadlines.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub committee: Option<RequestCommittee>,
    /// Its plan waits for the requester's answer before it becomes a job (absent: it does not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approval: Option<Approval>,
}

impl Request {
    /// A request as `SubmitIntent` stores it: PENDING from `requester`, with no plan and no
    /// outcome yet, no committee and no approval asked for.
    pub fn submitted(
        id: String,
        intent: &str,
        requester: &Caller,
        created_at: Timestamp,
        expires_at: Timestamp,
    ) -> Request {
        Request {
            id,
            intent: intent.to_string(),
            intent_hash: sha256_hex(intent.as_bytes()),
            requester: requester.enrollment_id.clone(),
            requester_msp: requester.msp_id.clone(),
            status: RequestStatus::Pending,
            created_at,
            expires_at,
            plan: None,
            winner: None,
            planned_tx_id: None,
            planned_at: None,
            failed_at: None,
            fail_reason: None,
            committee: None,
            approval: None,
        }
    }

    /// A verified plan waits for the requester's `ApproveIntent` or `RejectIntent`: the request
    /// is PLANNED and no job has been assigned.
    pub fn awaits_approval(&self) -> bool {
        self.status == RequestStatus::Planned
            && self
                .approval
                .as_ref()
                .is_some_and(|a| a.state == ApprovalState::Pending)
    }

    /// The rejection the providers are asked to plan after (a feedback round), if any.
    pub fn rejection(&self) -> Option<&Rejection> {
        self.approval.as_ref()?.rejections.last()
    }

    /// Which planning round the request is in: 0 at first, one more after each rejection.
    pub fn planning_round(&self) -> usize {
        self.approval.as_ref().map_or(0, |a| a.rejections.len())
    }
}

/// How many times a requester may reject a plan and have the request planned again: one
/// feedback round; the next rejection fails the request.
pub const MAX_FEEDBACK_ROUNDS: usize = 1;

/// The requester's approval of a request's plan (`SubmitIntentForApproval`, or every request
/// while the users' admin's policy requires it): the plan becomes a job only on `ApproveIntent`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Approval {
    pub state: ApprovalState,
    /// Who asked for it: the requester, or the users' admin's policy.
    pub asked_by: ApprovalAsker,
    /// Every plan rejected so far, oldest first; each but the last was planned again.
    #[serde(default)]
    pub rejections: Vec<Rejection>,
    /// Who approved the plan, or rejected it for good, `name@MSP`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decided_by: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decided_at: Option<Timestamp>,
}

/// Where a request's approval is: its plan still to come, waiting for the answer, approved (its
/// job assigned) or rejected for good (the request FAILED).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum ApprovalState {
    Planning,
    Pending,
    Approved,
    Rejected,
}

impl ApprovalState {
    pub fn as_str(self) -> &'static str {
        match self {
            ApprovalState::Planning => "PLANNING",
            ApprovalState::Pending => "PENDING",
            ApprovalState::Approved => "APPROVED",
            ApprovalState::Rejected => "REJECTED",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum ApprovalAsker {
    /// `SubmitIntentForApproval`.
    Requester,
    /// `SetApprovalPolicy required` of the users' admin.
    Policy,
}

impl ApprovalAsker {
    /// Why the request waits for approval, for people: "asked for by the requester".
    pub fn described(self) -> &'static str {
        match self {
            ApprovalAsker::Requester => "asked for by the requester",
            ApprovalAsker::Policy => "required by the users' admin",
        }
    }
}

/// A plan the requester rejected, and why (what a feedback round tells the providers).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Rejection {
    pub plan: String,
    pub winner: String,
    pub reason: String,
    /// `name@MSP`.
    pub rejected_by: String,
    pub rejected_at: Timestamp,
}

/// The users' admin's rule for its users' requests (`SetApprovalPolicy`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ApprovalPolicy {
    /// A request waits for approval when its requester asks (`SubmitIntentForApproval`).
    #[default]
    Optional,
    /// Every request waits for its requester's approval.
    Required,
}

impl ApprovalPolicy {
    pub fn as_str(self) -> &'static str {
        match self {
            ApprovalPolicy::Optional => "optional",
            ApprovalPolicy::Required => "required",
        }
    }

    /// The policy `text` names (`optional`, `required`), if any.
    pub fn parse(text: &str) -> Option<ApprovalPolicy> {
        match text {
            "optional" => Some(ApprovalPolicy::Optional),
            "required" => Some(ApprovalPolicy::Required),
            _ => None,
        }
    }
}

/// The approval policy as stored and as `SetApprovalPolicy` answers it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ApprovalSetting {
    pub policy: ApprovalPolicy,
    /// The users' admin who set it, `name@MSP`.
    pub set_by: String,
    pub set_at: Timestamp,
}

/// A registered provider as stored.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ProviderRecord {
    #[serde(flatten)]
    pub registration: ProviderRegistration,
    /// The oracle org's admin who proposed it, `admin@OracleMSP`.
    pub registered_by: String,
    pub registered_at: Timestamp,
    /// The users' admin whose approval made it take effect.
    #[serde(default)]
    pub approved_by: String,
}

/// A provider's reputation as `GetReputations` (every round counted), `GetReputationEpoch` (an
/// epoch's snapshot) and `PlanCommitted` show it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ReputationView {
    pub provider: String,
    pub model: String,
    /// Sum of every row sum received, in hundredths.
    pub total: Hundredths,
    pub rounds: u64,
    /// `total / rounds` (the number of registered providers before any round), for display.
    pub value: f64,
}

/// `GetRequest`'s answer: the request with its stored report (null before a plan) and, in
/// committee mode, the commitments and reveals so far. The contract passes the stored report
/// through as it reads it (`RequestWithReport<serde_json::Value>`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RequestWithReport<R = StoredReport> {
    #[serde(flatten)]
    pub request: Request,
    #[serde(default = "Option::default")]
    pub report: Option<R>,
    /// Committee mode: the commitments and reveals so far.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commitments: Option<Vec<Commitment>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reveals: Option<Vec<Reveal>>,
}

impl<R> RequestWithReport<R> {
    /// The commitments so far (none outside committee mode).
    pub fn commitments(&self) -> &[Commitment] {
        self.commitments.as_deref().unwrap_or_default()
    }

    /// The reveals so far (none outside committee mode).
    pub fn reveals(&self) -> &[Reveal] {
        self.reveals.as_deref().unwrap_or_default()
    }
}

/// One committed change of a request, as `GetHistory` lists it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct HistoryEntry {
    pub tx_id: String,
    pub timestamp: Option<Timestamp>,
    pub status: Option<RequestStatus>,
    pub request: Option<Request>,
}

impl ReputationView {
    /// The reputation this view shows, as the consensus takes it.
    pub fn reputation(&self) -> Reputation {
        Reputation {
            total: self.total,
            rounds: self.rounds,
        }
    }
}

//! What can go wrong talking to the ledger: one [`CallError`] for every call a program makes
//! (connect, evaluate, submit, events), carrying where it failed ([`Stage`]), what the caller can
//! do about it ([`ErrorKind`]), the call (`chaincode.Function`), the transaction id when one was
//! made, and the chaincode's own message when the chaincode answered.
//!
//! The kind is read from the Gateway's gRPC status and its per-peer details, once, here
//! ([`CallError::gateway`]); no caller reads an error's text to sort it.
//! - **Refused**: an endorsement or evaluation the chaincode answered with an error response, and
//!   any client-side mistake (invalid argument, permission), an unreadable answer, a commit
//!   invalidated for any reason but a read conflict. Final.
//! - **Transient**: unreachable or overloaded peers and orderers (unavailable, deadline exceeded,
//!   resource exhausted, aborted without a chaincode response), an endorsement plan the gateway
//!   cannot fill with the peers it reaches (failed precondition, while a peer is down or cut off),
//!   a chaincode the peer could not run (`could not launch chaincode`, or the contract's
//!   `<Function>: ledger error: …` when its state or a call of the other chaincode failed, as
//!   while a server restarts), commit-status failures, and endorsements on which the orgs'
//!   results differ: the gateway's own org endorsed and only another org's peer refused, or the
//!   payloads do not match. A peer a block behind heals at the next block; a rogue chaincode
//!   server of one org causes the same and lasts, and the retries then end with that message.
//! - **Conflict**: ordered, but invalidated by `MVCC_READ_CONFLICT` or `PHANTOM_READ_CONFLICT`:
//!   what it read changed first, so it must be rebuilt from fresh reads and submitted again.
//!
//! Only a transient failure at [`Stage::Submit`] or [`Stage::CommitStatus`] may have committed
//! ([`CallError::may_have_committed`]); one at [`Stage::Endorse`] ordered nothing, so the same
//! call may be made again as it is.

use fabric_gateway::pb::gateway::ErrorDetail;
use fabric_gateway::pb::protos::TxValidationCode;
use fabric_gateway::{GatewayError, TransactionError};
use std::fmt;
use tonic_012::Code;

/// Where a call failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Setting up: the connection file, the certificate, the gRPC channel.
    Connect,
    /// An evaluation (a query) on the gateway's peer.
    Evaluate,
    /// Collecting the endorsements of a proposal: nothing was ordered.
    Endorse,
    /// Handing the endorsed transaction to the orderers: it may have been ordered.
    Submit,
    /// Waiting for the commit status: it may have committed.
    CommitStatus,
    /// Committed, and validated as invalid.
    Commit,
    /// Reading what the ledger answered (a payload this client cannot read).
    Answer,
    /// Opening or reading an event stream.
    Events,
}

impl Stage {
    fn as_str(self) -> &'static str {
        match self {
            Stage::Connect => "connecting",
            Stage::Evaluate => "evaluation",
            Stage::Endorse => "endorsement",
            Stage::Submit => "submission to the orderers",
            Stage::CommitStatus => "waiting for the commit",
            Stage::Commit => "commit",
            Stage::Answer => "reading the answer",
            Stage::Events => "the event stream",
        }
    }
}

/// What the caller can do about a failed call (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Final: the chaincode (or the request itself) said no.
    Refused,
    /// Try again: the ledger could not be reached, or its peers did not agree yet.
    Transient,
    /// Rebuild from fresh reads and submit again: a read conflict invalidated it.
    Conflict,
}

impl ErrorKind {
    fn as_str(self) -> &'static str {
        match self {
            ErrorKind::Refused => "refused",
            ErrorKind::Transient => "transient failure",
            ErrorKind::Conflict => "read conflict",
        }
    }
}

/// Why a call to the ledger gave no answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CallError {
    pub stage: Stage,
    pub kind: ErrorKind,
    /// `chaincode.Function`, or what was being set up (a connection file, the TLS CA…).
    pub call: String,
    /// The transaction's id, once a proposal was made.
    pub transaction_id: Option<String>,
    /// The chaincode's own error message, when it answered with one: written for people, it
    /// starts with the function's name and says what was wrong.
    pub chaincode_message: Option<String>,
    /// What happened, in full (the Gateway's text with the peers' details, or ours).
    pub text: String,
}

impl fmt::Display for CallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // A setup step's text names what it set up (`cannot read FILE: …`).
        if self.stage == Stage::Connect {
            return f.write_str(&self.text);
        }
        write!(
            f,
            "{}: {} at {}",
            self.call,
            self.kind.as_str(),
            self.stage.as_str()
        )?;
        if let Some(tx) = &self.transaction_id {
            write!(f, " (transaction {tx})")?;
        }
        write!(f, ": {}", self.text)
    }
}

impl std::error::Error for CallError {}

impl CallError {
    /// A failure of ours, not the Gateway's (a refusal of the in-memory channel, a fault a test
    /// injects, a setup step).
    pub fn new(stage: Stage, kind: ErrorKind, call: &str, text: impl Into<String>) -> CallError {
        CallError {
            stage,
            kind,
            call: call.into(),
            transaction_id: None,
            chaincode_message: None,
            text: text.into(),
        }
    }

    /// The chaincode's refusal `message` of `call` at `stage` (how the in-memory channel, which
    /// runs the real contracts, reports one).
    pub fn chaincode_refused(stage: Stage, call: &str, message: &str) -> CallError {
        CallError {
            chaincode_message: Some(message.into()),
            ..CallError::new(stage, ErrorKind::Refused, call, message)
        }
    }

    /// A setup step that failed (`what`: the file or setting, which `text` names for people):
    /// retrying does not help.
    pub fn setup(what: &str, text: impl fmt::Display) -> CallError {
        CallError::new(Stage::Connect, ErrorKind::Refused, what, text.to_string())
    }

    /// An answer of `call` this client cannot read.
    pub fn unreadable(call: &str, text: impl fmt::Display) -> CallError {
        CallError::new(Stage::Answer, ErrorKind::Refused, call, text.to_string())
    }

    /// An event stream that could not be opened or ended.
    pub fn events(call: &str, text: impl fmt::Display) -> CallError {
        CallError::new(Stage::Events, ErrorKind::Transient, call, text.to_string())
    }

    /// The chaincode's message when it refused the call: what a person is shown.
    pub fn refusal(&self) -> Option<&str> {
        match self.kind {
            ErrorKind::Refused => self.chaincode_message.as_deref(),
            _ => None,
        }
    }

    pub fn is_refused(&self) -> bool {
        self.kind == ErrorKind::Refused
    }

    pub fn is_conflict(&self) -> bool {
        self.kind == ErrorKind::Conflict
    }

    pub fn is_transient(&self) -> bool {
        self.kind == ErrorKind::Transient
    }

    /// Whether the transaction may have committed although the call failed: a transient failure
    /// once it was handed to the orderers. Anything else did not commit, so the same call may
    /// be made again (a refusal would be refused again).
    pub fn may_have_committed(&self) -> bool {
        self.kind == ErrorKind::Transient
            && matches!(self.stage, Stage::Submit | Stage::CommitStatus)
    }

    /// What a person should read: the chaincode's refusal in its own words, or all of it.
    pub fn for_people(&self) -> String {
        match self.refusal() {
            Some(message) => message.to_string(),
            None => self.to_string(),
        }
    }

    /// Sorts a failure of the Fabric Gateway in `call` (`chaincode.Function`) (module docs).
    pub fn gateway(call: &str, error: GatewayError) -> CallError {
        let (stage, transaction_id) = match &error {
            GatewayError::Evaluate(e) => (Stage::Evaluate, Some(&e.transaction_id)),
            GatewayError::Endorse(e) => (Stage::Endorse, Some(&e.transaction_id)),
            GatewayError::Submit(e) => (Stage::Submit, Some(&e.transaction_id)),
            GatewayError::CommitStatus(e) => (Stage::CommitStatus, Some(&e.transaction_id)),
            GatewayError::Commit { transaction_id, .. } => (Stage::Commit, Some(transaction_id)),
            GatewayError::Connection(_) => (Stage::Connect, None),
            _ => (Stage::Connect, None),
        };
        let transaction_id = transaction_id.filter(|id| !id.is_empty()).cloned();
        let chaincode_message = match &error {
            GatewayError::Evaluate(e) | GatewayError::Endorse(e) => chaincode_message_of(e),
            _ => None,
        };
        let text = match stage {
            // Shown as it is (see Display): it names the call itself.
            Stage::Connect => format!("{call}: {error}"),
            _ => error.to_string(),
        };
        let (kind, text) = sort(&error, text);
        CallError {
            stage,
            kind,
            call: call.into(),
            transaction_id,
            chaincode_message,
            text,
        }
    }
}

/// The kind of a Gateway failure, and its text with what it means for the orgs where that
/// needs saying (module docs).
fn sort(error: &GatewayError, text: String) -> (ErrorKind, String) {
    use ErrorKind::{Conflict, Refused, Transient};
    match error {
        GatewayError::Evaluate(e) | GatewayError::Endorse(e)
            if could_not_launch(e) || peer_failed_the_chaincode(e) =>
        {
            let peers = failing_peers(e);
            (Transient, format!("{peers} could not run the chaincode (its org's chaincode server down or restarting?): {text}"))
        }
        GatewayError::Evaluate(e) if chaincode_message_of(e).is_some() => (Refused, text),
        GatewayError::Endorse(e) if chaincode_message_of(e).is_some() && !peers_disagree(e) => {
            (Refused, text)
        }
        GatewayError::Endorse(e) if chaincode_message_of(e).is_some() => (Transient, format!(
            "the orgs' results differ: the gateway's peer endorsed but another org's peer refused (a block behind, or that org's chaincode server runs other code than the gateway's org's): {text}"
        )),
        GatewayError::Endorse(e) if results_differ(e) => (Transient, format!(
            "the orgs' results differ: the peers endorsed with different results (a peer a block behind, or an org's chaincode server running other code): {text}"
        )),
        // The gateway found no set of reachable peers that satisfies the endorsement policy (a
        // peer down or cut off, as discovery sees it): it heals when the peer is back.
        GatewayError::Endorse(e) if e.status.code() == Code::FailedPrecondition => (Transient, format!(
            "too few peers are reachable to satisfy the endorsement policy (a peer down or cut off?): {text}"
        )),
        GatewayError::Evaluate(e) | GatewayError::Endorse(e) | GatewayError::Submit(e) => {
            match e.status.code() {
                Code::Unavailable
                | Code::DeadlineExceeded
                | Code::ResourceExhausted
                | Code::Aborted
                | Code::Internal
                | Code::Unknown
                | Code::Cancelled => (Transient, text),
                _ => (Refused, text),
            }
        }
        GatewayError::CommitStatus(_) | GatewayError::Connection(_) => (Transient, text),
        GatewayError::Commit {
            code: TxValidationCode::MvccReadConflict | TxValidationCode::PhantomReadConflict,
            ..
        } => (Conflict, text),
        _ => (Refused, text),
    }
}

/// The messages a failed proposal carries: the status's, then each peer's.
fn messages(error: &TransactionError) -> impl Iterator<Item = &str> {
    std::iter::once(error.status.message()).chain(error.details.iter().map(|d| d.message.as_str()))
}

/// The chaincode's own error message, when a peer ran the chaincode and it answered with an
/// error response (Fabric carries it as `chaincode response 500, <message>`, in the status of an
/// evaluation and in the endorsers' details of a submission).
fn chaincode_message_of(error: &TransactionError) -> Option<String> {
    messages(error)
        .find_map(chaincode_message)
        .map(str::to_string)
}

/// `<message>` of one `… chaincode response 500, <message>` text.
fn chaincode_message(gateway_text: &str) -> Option<&str> {
    const MARK: &str = "chaincode response ";
    let (_, after) = gateway_text.split_once(MARK)?;
    let message = after.trim_start_matches(|c: char| c.is_ascii_digit());
    let message = message.strip_prefix(',').unwrap_or(message).trim_start();
    let message = message.lines().next().unwrap_or_default().trim_end();
    (!message.is_empty()).then_some(message)
}

/// Whether the chaincode's error response is the peer failing it rather than its rules: a
/// contract answers a failed state access or call of another chaincode (e.g. its server
/// restarting) as `<Function>: ledger error: …`, and every refusal as `<Function>: <reason>`.
fn peer_failed_the_chaincode(error: &TransactionError) -> bool {
    messages(error)
        .filter_map(chaincode_message)
        .any(|message| {
            message
                .split_once(": ")
                .is_some_and(|(_, rest)| rest.starts_with("ledger error: "))
        })
}

/// Whether a peer could not reach its org's chaincode server (the peer's own words for it).
fn could_not_launch(error: &TransactionError) -> bool {
    messages(error).any(|m| m.contains("could not launch chaincode"))
}

/// The peers (with their orgs) whose details carry an error, for a message: each org runs its
/// own chaincode servers, so this names whose server to look at.
fn failing_peers(error: &TransactionError) -> String {
    let peers: Vec<String> = error
        .details
        .iter()
        .filter(|d| !d.message.is_empty())
        .map(|d: &ErrorDetail| format!("{} ({})", d.address, d.msp_id))
        .collect();
    if peers.is_empty() {
        "the peer".to_string()
    } else {
        peers.join(", ")
    }
}

/// Whether the refusal came after the gateway's first (own org's) endorsement succeeded: Fabric's
/// gateway says "failed to endorse transaction" when its first endorser refuses, and "failed to
/// collect enough transaction endorsements" when a later one of the plan does.
fn peers_disagree(error: &TransactionError) -> bool {
    error
        .status
        .message()
        .starts_with("failed to collect enough transaction endorsements")
}

/// Whether the gateway collected endorsements whose results differ (Fabric's own words for it).
fn results_differ(error: &TransactionError) -> bool {
    error
        .details
        .iter()
        .any(|d| d.message.contains("ProposalResponsePayloads do not match"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn failed(status: (Code, &str), detail: &str) -> Box<TransactionError> {
        Box::new(TransactionError {
            transaction_id: "tx7".into(),
            status: tonic_012::Status::new(status.0, status.1),
            details: vec![ErrorDetail {
                address: "peer0.fleet:7051".into(),
                msp_id: "FleetMSP".into(),
                message: detail.into(),
            }],
        })
    }

    fn endorse(code: Code, detail: &str) -> CallError {
        endorse_with(code, "failed to endorse transaction", detail)
    }

    fn endorse_with(code: Code, message: &str, detail: &str) -> CallError {
        let error = GatewayError::Endorse(failed((code, message), detail));
        CallError::gateway("oracle.SubmitIntent", error)
    }

    #[test]
    fn a_chaincode_the_peer_could_not_run_is_transient_and_a_refusal_naming_it_is_not() {
        // As a live run met it while org add restarted the planner's server.
        let failed = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitPlan: ledger error: peer error: INVOKE_CHAINCODE failed: transaction ID: 7b0f: execute failed: could not launch chaincode planner_357d75eeff0d:3e6e: connection to planner_357d75eeff0d:3e6e failed",
        );
        assert!(failed.is_transient() && !failed.may_have_committed());
        assert!(failed.text.contains("INVOKE_CHAINCODE"));
        assert!(failed.text.starts_with(
            "peer0.fleet:7051 (FleetMSP) could not run the chaincode (its org's chaincode server"
        ));
        let refused = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitIntent: the intent \"ledger error: x\" is too long",
        );
        assert!(refused.is_refused());
        assert_eq!(
            refused.refusal(),
            Some("SubmitIntent: the intent \"ledger error: x\" is too long")
        );
    }

    #[test]
    fn a_peer_that_cannot_reach_its_orgs_chaincode_server_is_named() {
        // As peer0.users answered with the users' oracle server stopped.
        let mut down = failed(
            (Code::Aborted, "failed to endorse transaction, see attached details for more info"),
            "error in simulation: failed to execute transaction a37a: could not launch chaincode oracle_45cf:d77e: connection to oracle_45cf:d77e failed: dial tcp 127.0.0.1:9060: connect: connection refused",
        );
        down.details[0].address = "127.0.0.1:9051".into();
        down.details[0].msp_id = "UsersMSP".into();
        let down = CallError::gateway("oracle.SubmitIntent", GatewayError::Endorse(down));
        assert!(down.is_transient());
        assert!(down.text.starts_with(
            "127.0.0.1:9051 (UsersMSP) could not run the chaincode (its org's chaincode server down"
        ));
    }

    #[test]
    fn gateway_errors_are_sorted_into_refusals_conflicts_and_transient_errors() {
        let refused = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitPlan: request r1 is already PLANNED (tx t9)",
        );
        assert_eq!(
            (refused.stage, refused.kind),
            (Stage::Endorse, ErrorKind::Refused)
        );
        assert_eq!(refused.transaction_id.as_deref(), Some("tx7"));
        assert_eq!(
            refused.refusal(),
            Some("SubmitPlan: request r1 is already PLANNED (tx t9)")
        );
        assert!(refused
            .to_string()
            .starts_with("oracle.SubmitIntent: refused at endorsement (transaction tx7): "));
        assert!(endorse(Code::Unavailable, "no peers").is_transient());
        let denied = endorse(Code::PermissionDenied, "access denied");
        assert!(denied.is_refused() && denied.refusal().is_none());
        // A peer of the policy cut off: what peer0.fleet's gateway answered while peer0.users
        // was (tests/live/tests/partition.rs).
        let cut_off = endorse_with(
            Code::FailedPrecondition,
            "no combination of peers can be derived which satisfy the endorsement policy: no peer combination can satisfy the endorsement policy",
            "",
        );
        assert!(cut_off.is_transient() && cut_off.text.contains("too few peers are reachable"));
        let mvcc = GatewayError::Commit {
            transaction_id: "tx".into(),
            code: TxValidationCode::MvccReadConflict,
        };
        let mvcc = CallError::gateway("planner.CompleteTask", mvcc);
        assert_eq!(
            (mvcc.stage, mvcc.kind),
            (Stage::Commit, ErrorKind::Conflict)
        );
        let invalid = GatewayError::Commit {
            transaction_id: "tx".into(),
            code: TxValidationCode::EndorsementPolicyFailure,
        };
        assert!(CallError::gateway("planner.CompleteTask", invalid).is_refused());
        let reset = CallError::gateway(
            "oracle.GetRequest",
            GatewayError::Connection("reset".into()),
        );
        assert!(reset.is_transient());
        assert_eq!(
            reset.to_string(),
            "oracle.GetRequest: connection error: reset"
        );
    }

    #[test]
    fn only_a_transient_failure_after_the_endorsement_may_have_committed() {
        let orderer_gone = GatewayError::Submit(failed((Code::Unavailable, "orderer"), ""));
        let orderer_gone = CallError::gateway("oracle.SubmitIntent", orderer_gone);
        assert_eq!(orderer_gone.stage, Stage::Submit);
        assert!(orderer_gone.may_have_committed());
        let status = GatewayError::CommitStatus(failed((Code::DeadlineExceeded, "timeout"), ""));
        assert!(CallError::gateway("oracle.SubmitIntent", status).may_have_committed());
        assert!(!endorse(Code::Unavailable, "no peers").may_have_committed());
        let conflict = GatewayError::Commit {
            transaction_id: "tx".into(),
            code: TxValidationCode::PhantomReadConflict,
        };
        assert!(!CallError::gateway("oracle.SubmitIntent", conflict).may_have_committed());
    }

    #[test]
    fn a_refusal_by_another_orgs_peer_after_the_gateways_own_endorsed_is_transient() {
        // As peer0.users answered a robot whose CompleteTask peer0.fleet had just announced.
        let lagging = endorse_with(
            Code::Aborted,
            "failed to collect enough transaction endorsements, see attached details for more info",
            "chaincode response 500, CompleteTask: step 8 is not the current step of job j1",
        );
        assert!(lagging.is_transient() && lagging.refusal().is_none());
        assert!(
            lagging.text.contains("the orgs' results differ")
                && lagging.text.contains("a block behind")
        );
        assert_eq!(
            lagging.chaincode_message.as_deref(),
            Some("CompleteTask: step 8 is not the current step of job j1")
        );
        // As the gateway answers when the two orgs' servers computed different write sets.
        let mismatch = endorse_with(
            Code::Aborted,
            "failed to collect enough transaction endorsements, see attached details for more info",
            "ProposalResponsePayloads do not match",
        );
        assert!(mismatch.is_transient());
        assert!(
            mismatch.text.contains("the orgs' results differ")
                && mismatch.text.contains("other code")
        );
    }

    #[test]
    fn the_chaincode_message_is_found_in_evaluations_and_endorsements() {
        let evaluate = GatewayError::Evaluate(Box::new(TransactionError {
            transaction_id: String::new(),
            status: tonic_012::Status::new(
                Code::Unknown,
                "evaluate call to endorser returned error: chaincode response 500, GetRequest: no request 42",
            ),
            details: vec![],
        }));
        let evaluate = CallError::gateway("oracle.GetRequest", evaluate);
        assert_eq!(
            (evaluate.stage, evaluate.kind),
            (Stage::Evaluate, ErrorKind::Refused)
        );
        assert_eq!(evaluate.refusal(), Some("GetRequest: no request 42"));
        assert_eq!(evaluate.for_people(), "GetRequest: no request 42");
        assert_eq!(evaluate.transaction_id, None);
        let endorsed = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitIntent: caller atlas-1 is a robot of FleetMSP; only a user of UsersMSP may submit an intent\nmore",
        );
        assert_eq!(
            endorsed.refusal(),
            Some("SubmitIntent: caller atlas-1 is a robot of FleetMSP; only a user of UsersMSP may submit an intent")
        );
        let unreachable =
            GatewayError::Evaluate(failed((Code::Unavailable, "transport error"), ""));
        let unreachable = CallError::gateway("oracle.GetRequest", unreachable);
        assert!(unreachable.is_transient() && unreachable.refusal().is_none());
    }
}

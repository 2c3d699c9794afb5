//! What can go wrong talking to the ledger, and how a Gateway error is sorted.
//!
//! [`classify`] sorts a failed submission: an endorsement the chaincode answered with an error
//! response ("chaincode response …") and any client-side mistake (invalid argument, permission)
//! are refusals — except when the gateway's own org endorsed and only another org's peer refused:
//! the two peers then disagree because one has not committed the latest block yet (a robot that
//! reports a step the moment its peer announced it meets the other org's peer a block behind),
//! which is transient (so are endorsements whose results differ: "the orgs' results differ",
//! which a rogue chaincode server of one org also causes, and then it lasts), and so is a chaincode the peer could not run (`<Function>: ledger error:
//! …`: its state or a call of the other chaincode failed, as while a server restarts); unreachable or overloaded peers and orderers (unavailable, deadline exceeded,
//! resource exhausted, aborted without a chaincode response), an endorsement plan the gateway
//! cannot fill with the peers it reaches (failed precondition: "no combination of peers can be
//! derived which satisfy the endorsement policy", while a peer is down or cut off) and
//! commit-status failures are transient; a transaction invalidated with `MVCC_READ_CONFLICT` or `PHANTOM_READ_CONFLICT` is a
//! conflict; any other validation code is a refusal.

use fabric_gateway::pb::protos::TxValidationCode;
use fabric_gateway::{GatewayError, TransactionError};
use tonic_012::Code;

/// A read that failed (connection, peer, or an unreadable answer), or a connection that could not
/// be set up.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct LedgerError(pub String);

/// Why a submitted transaction did not commit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SubmitError {
    /// The gateway, a peer or the orderer could not be reached or timed out: try again.
    #[error("transient gateway error: {0}")]
    Transient(String),
    /// The transaction was ordered but invalidated by an MVCC (or phantom) read conflict: what it
    /// read changed first, so it must be rebuilt from fresh reads and resubmitted.
    #[error("MVCC read conflict: {0}")]
    Conflict(String),
    /// The chaincode (or the client's own request) was refused: final.
    #[error("refused by the chaincode: {0}")]
    Refused(String),
}

/// Whether a gateway error carries the chaincode's own error response.
fn is_chaincode_response(error: &TransactionError) -> bool {
    error.status.message().contains("chaincode response")
        || error
            .details
            .iter()
            .any(|d| d.message.contains("chaincode response"))
}

/// Whether the chaincode's error response is the peer failing it rather than its rules: a
/// contract answers a failed state access or call of another chaincode (e.g. its server
/// restarting) as `<Function>: ledger error: …`, and every refusal as `<Function>: <reason>`.
fn peer_failed_the_chaincode(error: &TransactionError) -> bool {
    let text = error.to_string();
    let failed = |message: &str| {
        message
            .split_once(": ")
            .is_some_and(|(_, rest)| rest.starts_with("ledger error: "))
    };
    chaincode_message(&text).is_some_and(failed)
        || error
            .details
            .iter()
            .filter_map(|d| chaincode_message(&d.message))
            .any(failed)
}

/// Whether a peer could not reach its org's chaincode server (the peer's own words for it).
fn could_not_launch(error: &TransactionError) -> bool {
    error
        .details
        .iter()
        .any(|d| d.message.contains("could not launch chaincode"))
}

/// The peers (with their orgs) whose details carry an error, for a message: each org runs its
/// own chaincode servers, so this names whose server to look at.
fn failing_peers(error: &TransactionError) -> String {
    let peers: Vec<String> = error
        .details
        .iter()
        .filter(|d| !d.message.is_empty())
        .map(|d| format!("{} ({})", d.address, d.msp_id))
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

/// The chaincode's own message inside a Fabric Gateway error text, which carries it as
/// `chaincode response 500, <message>` (in the status of an evaluation, in the endorsers'
/// details of a submission); `None` when the chaincode did not answer.
pub fn chaincode_message(gateway_text: &str) -> Option<&str> {
    const MARK: &str = "chaincode response ";
    let (_, after) = gateway_text.split_once(MARK)?;
    let message = after.trim_start_matches(|c: char| c.is_ascii_digit());
    let message = message.strip_prefix(',').unwrap_or(message).trim_start();
    let message = message.lines().next().unwrap_or_default().trim_end();
    (!message.is_empty()).then_some(message)
}

/// A chaincode's refusal worded as a Fabric Gateway carries it (what [`chaincode_message`]
/// reads): how the in-memory channel reports one, so that its clients read both alike.
pub fn chaincode_refusal(message: &str) -> String {
    format!("chaincode response 500, {message}")
}

/// Sorts a submission failure into refusal, conflict or transient error (module docs).
pub fn classify(error: GatewayError) -> SubmitError {
    let text = error.to_string();
    match &error {
        GatewayError::Endorse(e)
            if could_not_launch(e) || (is_chaincode_response(e) && peer_failed_the_chaincode(e)) =>
        {
            SubmitError::Transient(format!(
                "{} could not run the chaincode (its org's chaincode server down or restarting?): {text}",
                failing_peers(e)
            ))
        }
        GatewayError::Endorse(e) if is_chaincode_response(e) && !peers_disagree(e) => {
            SubmitError::Refused(text)
        }
        // Transient, since a peer a block behind heals at the next block; a rogue or other build
        // of an org's chaincode server does not, and the retries then end with this message.
        GatewayError::Endorse(e) if is_chaincode_response(e) => SubmitError::Transient(format!(
            "the orgs' results differ: the gateway's peer endorsed but another org's peer refused (a block behind, or that org's chaincode server runs other code than the gateway's org's): {text}"
        )),
        GatewayError::Endorse(e) if results_differ(e) => SubmitError::Transient(format!(
            "the orgs' results differ: the peers endorsed with different results (a peer a block behind, or an org's chaincode server running other code): {text}"
        )),
        // The gateway found no set of reachable peers that satisfies the endorsement policy (a
        // peer down or cut off, as discovery sees it): it heals when the peer is back.
        GatewayError::Endorse(e) if e.status.code() == Code::FailedPrecondition => {
            SubmitError::Transient(format!(
                "too few peers are reachable to satisfy the endorsement policy (a peer down or cut off?): {text}"
            ))
        }
        GatewayError::Endorse(e) | GatewayError::Submit(e) => match e.status.code() {
            Code::Unavailable
            | Code::DeadlineExceeded
            | Code::ResourceExhausted
            | Code::Aborted
            | Code::Internal
            | Code::Unknown
            | Code::Cancelled => SubmitError::Transient(text),
            _ => SubmitError::Refused(text),
        },
        GatewayError::CommitStatus(_) | GatewayError::Connection(_) => SubmitError::Transient(text),
        GatewayError::Commit {
            code: TxValidationCode::MvccReadConflict | TxValidationCode::PhantomReadConflict,
            ..
        } => SubmitError::Conflict(text),
        _ => SubmitError::Refused(text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fabric_gateway::pb::gateway::ErrorDetail;

    fn endorse(code: Code, detail: &str) -> GatewayError {
        endorse_with(code, "failed to endorse transaction", detail)
    }

    fn endorse_with(code: Code, message: &str, detail: &str) -> GatewayError {
        GatewayError::Endorse(Box::new(TransactionError {
            transaction_id: "tx".into(),
            status: tonic_012::Status::new(code, message),
            details: vec![ErrorDetail {
                address: "peer0.fleet:7051".into(),
                msp_id: "FleetMSP".into(),
                message: detail.into(),
            }],
        }))
    }

    #[test]
    fn a_chaincode_the_peer_could_not_run_is_transient_and_a_refusal_naming_it_is_not() {
        // As a live run met it while org add restarted the planner's server.
        let failed = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitPlan: ledger error: peer error: INVOKE_CHAINCODE failed: transaction ID: 7b0f: execute failed: could not launch chaincode planner_357d75eeff0d:3e6e: connection to planner_357d75eeff0d:3e6e failed",
        );
        assert!(
            matches!(classify(failed), SubmitError::Transient(m) if m.contains("INVOKE_CHAINCODE") && m.starts_with("peer0.fleet:7051 (FleetMSP) could not run the chaincode (its org's chaincode server"))
        );
        let refused = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitIntent: the intent \"ledger error: x\" is too long",
        );
        assert!(matches!(classify(refused), SubmitError::Refused(_)));
    }

    #[test]
    fn a_peer_that_cannot_reach_its_orgs_chaincode_server_is_named() {
        // As peer0.users answered with the users' oracle server stopped.
        let down = GatewayError::Endorse(Box::new(TransactionError {
            transaction_id: "tx".into(),
            status: tonic_012::Status::new(Code::Aborted, "failed to endorse transaction, see attached details for more info"),
            details: vec![ErrorDetail {
                address: "127.0.0.1:9051".into(),
                msp_id: "UsersMSP".into(),
                message: "error in simulation: failed to execute transaction a37a: could not launch chaincode oracle_45cf:d77e: connection to oracle_45cf:d77e failed: dial tcp 127.0.0.1:9060: connect: connection refused".into(),
            }],
        }));
        assert!(
            matches!(classify(down), SubmitError::Transient(m) if m.starts_with("127.0.0.1:9051 (UsersMSP) could not run the chaincode (its org's chaincode server down")),
        );
    }

    #[test]
    fn gateway_errors_are_sorted_into_refusals_conflicts_and_transient_errors() {
        let refused = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitPlan: request r1 is already PLANNED (tx t9)",
        );
        assert!(
            matches!(classify(refused), SubmitError::Refused(m) if m.contains("already PLANNED"))
        );
        assert!(matches!(
            classify(endorse(Code::Unavailable, "no peers")),
            SubmitError::Transient(_)
        ));
        assert!(matches!(
            classify(endorse(Code::PermissionDenied, "access denied")),
            SubmitError::Refused(_)
        ));
        // A peer of the policy cut off: what peer0.fleet's gateway answered while peer0.users
        // was (tests/live/tests/partition.rs).
        let cut_off = endorse_with(
            Code::FailedPrecondition,
            "no combination of peers can be derived which satisfy the endorsement policy: no peer combination can satisfy the endorsement policy",
            "",
        );
        assert!(
            matches!(classify(cut_off), SubmitError::Transient(m) if m.contains("too few peers are reachable"))
        );
        let mvcc = GatewayError::Commit {
            transaction_id: "tx".into(),
            code: TxValidationCode::MvccReadConflict,
        };
        assert!(matches!(classify(mvcc), SubmitError::Conflict(_)));
        let invalid = GatewayError::Commit {
            transaction_id: "tx".into(),
            code: TxValidationCode::EndorsementPolicyFailure,
        };
        assert!(matches!(classify(invalid), SubmitError::Refused(_)));
        assert!(matches!(
            classify(GatewayError::Connection("reset".into())),
            SubmitError::Transient(_)
        ));
    }

    #[test]
    fn a_refusal_by_another_orgs_peer_after_the_gateways_own_endorsed_is_transient() {
        // As peer0.users answered a robot whose CompleteTask peer0.fleet had just announced.
        let lagging = endorse_with(
            Code::Aborted,
            "failed to collect enough transaction endorsements, see attached details for more info",
            "chaincode response 500, CompleteTask: step 8 is not the current step of job j1",
        );
        assert!(
            matches!(classify(lagging), SubmitError::Transient(m) if m.contains("the orgs' results differ") && m.contains("a block behind"))
        );
        // As the gateway answers when the two orgs' servers computed different write sets.
        let mismatch = endorse_with(
            Code::Aborted,
            "failed to collect enough transaction endorsements, see attached details for more info",
            "ProposalResponsePayloads do not match",
        );
        assert!(
            matches!(classify(mismatch), SubmitError::Transient(m) if m.contains("the orgs' results differ") && m.contains("other code"))
        );
    }

    #[test]
    fn the_chaincode_message_is_found_in_evaluate_and_endorse_errors() {
        let evaluate = "oracle.GetRequest: evaluate error: evaluate call to endorser returned error: chaincode response 500, GetRequest: no request 42";
        assert_eq!(
            chaincode_message(evaluate),
            Some("GetRequest: no request 42")
        );
        let endorse = "refused by the chaincode: endorse error: failed to endorse transaction, see attached details for more info\nDetails:\n  - Address: peer0.users:9051\n    MspId: UsersMSP\n    Message: chaincode response 500, SubmitIntent: caller atlas-1 is a robot of FleetMSP; only a user of UsersMSP may submit an intent\n  - Address: peer0.fleet:7051";
        assert_eq!(
            chaincode_message(endorse),
            Some("SubmitIntent: caller atlas-1 is a robot of FleetMSP; only a user of UsersMSP may submit an intent")
        );
        assert_eq!(chaincode_message("connection error: transport error"), None);
    }
}

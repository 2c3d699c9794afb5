//! Committee mode of OracleSC: no node speaks for another. Every registered provider is bound
//! to one oracle node (its `RegisterOracle` oracle id); each node commits to its own provider's
//! answer, reveals it once every commitment is fixed, and any node finalizes: the contract runs
//! the same consensus as `SubmitPlan` over the revealed answers, so the answers themselves, not
//! only their aggregation, are on the ledger under each node's own signature.
//!
//! # Rules
//! - `SetOracleMode(mode, quorum, commitSeconds, revealSeconds)` (proposed by the oracle admin,
//!   in effect once the users' admin approves it: `crate::oracle::decisions`) applies to
//!   requests submitted afterwards: each request keeps the committee, quorum and deadlines of
//!   its submission. Empty arguments take the defaults: quorum 2f+1 of n = 3f+1 nodes (rounded
//!   as `2 * ((n - 1) / 3) + 1`), 60 s to commit, 60 s to reveal.
//! - The deadlines are fixed at submission: the commit deadline `commitSeconds` after it, the
//!   reveal deadline `revealSeconds` after the commit deadline
//!   ([`RequestCommittee::reveal_deadline`]), whatever the commitments' stamps say.
//! - `CommitAnswer(requestId, commitment)`: a node of the request's committee, once, no later
//!   than the commit deadline and before any reveal of the request; the commitment is the
//!   lowercase hex SHA-256 of `requestId \n nodeId \n salt \n raw` ([`commitment_of`]). Naming
//!   the node inside the hash means a copied commitment cannot be revealed by the copier. The
//!   salt is hex digits only: the request id and node id are the contract's, so with no newline
//!   in the salt the four fields split one way only, and a node committed to `A \n B` cannot
//!   reveal `B` under the salt `salt \n A`.
//! - The commit phase ends when every node has committed or at the commit deadline; with fewer
//!   than the quorum committed by then the request fails.
//! - `RevealAnswer(requestId, raw, salt)` (salt: 1 to [`MAX_SALT_BYTES`] hex digits, either
//!   case): a node that committed, after the commit phase ended and no later than the reveal
//!   deadline, matching its commitment.
//! - `FinalizePlan(requestId)`: a node of the committee, once every committed node revealed or
//!   the reveal deadline passed. With at least the quorum revealed, the revealed answers are
//!   scored and the plan assigned exactly as a verified report of `SubmitPlan` (a node that
//!   committed and did not reveal, or did not commit, is scored as an empty plan, and so loses
//!   reputation as an invalid answer would); with fewer, the request fails with that reason.
//!   A second `FinalizePlan` is refused because the request is no longer PENDING.
//! - A request whose requester rejected its plan (`RejectIntent`) is planned again by the same
//!   committee and quorum, in a round of its own: the previous round's commitments, reveals and
//!   `revealsBegun` are deleted ([`clear_round`]) and the deadlines are as far from the
//!   rejection as they were from the submission ([`feedback_round`]).
//!
//! # Invariants
//! - No commitment is ordered after a reveal of its request. A Fabric client may endorse a
//!   transaction and submit it any time later, and the committing peers check only its reads
//!   then, not its clocks: a node could otherwise endorse two commitments inside the window,
//!   wait for the others' reveals and submit the one it prefers (issue #37, found live). So
//!   every `RevealAnswer` writes `revealsBegun/{requestId}` and every `CommitAnswer` reads it,
//!   absent: a commitment endorsed before the first reveal and ordered after it is invalidated
//!   (MVCC_READ_CONFLICT), and one endorsed after it is refused. A commitment endorsed in time
//!   and ordered after the commit deadline but before any reveal still counts: it was fixed
//!   before anything was revealed, and it moves no deadline.
//! - The phase boundaries are derived in one place, [`skillchain_api::committee::window`] (its
//!   commit boundary [`skillchain_api::committee::commit_phase`]), which `CommitAnswer`,
//!   `RevealAnswer`, `FinalizePlan` (through [`skillchain_api::committee::phase`]) and the
//!   nodes use; `ExpireRequest`'s `expiresAt` is never before the same reveal deadline. So a
//!   reveal `RevealAnswer` takes is one `FinalizePlan` counts, and a late commitment cannot
//!   move a deadline: the deadlines come from the submission, never from a commitment's stamp.
//! - A transaction reads as little shared state as it can. A commitment reads its request, its
//!   own commit key and `revealsBegun`, no other node's commitment, so commitments never
//!   collide; a reveal reads the commitments (it must: a commitment ordered between its
//!   endorsement and its commit makes it a phantom read, so that the commitments it was judged
//!   on are the ones on the ledger) and only its own reveal, and writes `revealsBegun` without
//!   reading it (every reveal writes the same value, and a write alone is no conflict), so
//!   reveals never collide. The price: every commitment still being ordered when the first
//!   reveal commits is invalidated, which is the point, and each reveal writes one key more.
//!   (A range read of the reveals in `CommitAnswer` would stop the same commitments, as a
//!   phantom read, with no key more, but a range read is dearer to endorse and to validate
//!   than one key.)
//!
//! # Keys
//! `oracleMode` the settings · `commit/{requestId}/{provider}` · `reveal/{requestId}/{provider}`
//! · `revealsBegun/{requestId}` the commitments' providers and the reveal deadline, written by
//! every reveal.

use crate::contract::{decode, decoded_all, json, name_list, not_before, Args, Outcome};
use crate::identity::require;
use crate::ledger::{composite_key, TxContext, WriteSet};
use crate::oracle::decisions::{pending, propose, Stage};
use crate::refuse;
use serde::{Deserialize, Serialize};
use skillchain_api::committee::{
    commit_phase, commitment_of, default_quorum, phase, valid_salt, window, CommitPhase,
    Commitment, CommitteeNode, CommitteeView, ModeSettings, OracleMode, Phase, RequestCommittee,
    Reveal, Window, COMMIT_SECONDS, MAX_PHASE_SECONDS, MAX_SALT_BYTES, MODE_SUBJECT,
    REVEAL_SECONDS,
};
use skillchain_api::events::{AnswerEvent, ANSWER_COMMITTED, ANSWER_REVEALED};
use skillchain_api::identity::{Caller, ORACLE};
use skillchain_api::oracle::{ProviderRecord, Request, SET_ORACLE_MODE};
use skillchain_api::report::{MissingReason, ReportAnswer, MAX_RAW_ANSWER_BYTES};
use skillchain_api::time::Timestamp;
use std::collections::BTreeMap;

const MODE: &str = "oracleMode";
const COMMIT: &str = "commit";
const REVEAL: &str = "reveal";
const REVEALS_BEGUN: &str = "revealsBegun";

/// What every `RevealAnswer` of a request writes under `revealsBegun/{requestId}`, and what
/// every `CommitAnswer` reads: the same value each time, since the commitments are fixed once
/// the first reveal is on the ledger (see Invariants above).
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
struct RevealsBegun {
    /// The providers whose nodes committed, in name order.
    committed: Vec<String>,
    reveal_deadline: Timestamp,
}

fn reveals_begun_key(request_id: &str) -> String {
    composite_key(REVEALS_BEGUN, &[request_id])
}

/// The answers a finalized round is scored on: every registered provider, in name order, with
/// its revealed answer, or missing with why.
pub fn answers(
    providers: &BTreeMap<String, ProviderRecord>,
    committee: &RequestCommittee,
    commits: &[Commitment],
    reveals: &[Reveal],
) -> Vec<ReportAnswer> {
    providers
        .values()
        .map(|p| {
            let name = &p.registration.provider;
            let missing = |reason, detail: &str| ReportAnswer {
                provider: name.clone(),
                model: p.registration.model.clone(),
                raw_answer: None,
                reason: Some(reason),
                detail: Some(detail.to_string()),
                latency_ms: None,
                attempts: None,
            };
            if let Some(reveal) = reveals.iter().find(|r| &r.provider == name) {
                ReportAnswer {
                    raw_answer: Some(reveal.raw_answer.clone()),
                    reason: None,
                    detail: None,
                    ..missing(MissingReason::Error, "")
                }
            } else if commits.iter().any(|c| &c.provider == name) {
                missing(
                    MissingReason::Error,
                    "committed an answer and did not reveal it",
                )
            } else if committee.nodes.iter().any(|n| &n.provider == name) {
                missing(
                    MissingReason::Timeout,
                    "no commitment by the commit deadline",
                )
            } else {
                missing(MissingReason::Error, "not in this request's committee")
            }
        })
        .collect()
}

/// The settings `SetOracleMode` stored, or the defaults.
pub async fn load_settings(ledger: &dyn TxContext) -> Outcome<ModeSettings> {
    match ledger.get_state(&composite_key(MODE, &[])).await? {
        Some(bytes) => decode("oracle mode", &bytes),
        None => Ok(ModeSettings::default()),
    }
}

/// The committee of a request submitted at `now` under `settings` in committee mode.
pub fn committee_for_new_request(
    settings: &ModeSettings,
    providers: &BTreeMap<String, ProviderRecord>,
    now: Timestamp,
) -> Outcome<RequestCommittee> {
    let nodes = nodes_of(providers)?;
    Ok(RequestCommittee {
        quorum: settings.quorum.unwrap_or(default_quorum(nodes.len())),
        nodes,
        commit_deadline: now.plus_seconds(settings.commit_seconds),
        reveal_seconds: settings.reveal_seconds,
    })
}

/// The committee the registered providers make: one node per provider, no node for two.
fn nodes_of(providers: &BTreeMap<String, ProviderRecord>) -> Outcome<Vec<CommitteeNode>> {
    let mut by_node: BTreeMap<&str, &str> = BTreeMap::new();
    for p in providers.values() {
        let r = &p.registration;
        if let Some(other) = by_node.insert(&r.oracle_id, &r.provider) {
            refuse!(
                "oracle node {} serves providers {other} and {}; committee mode needs one provider per node (RegisterOracle one of them to another node)",
                r.oracle_id,
                r.provider
            );
        }
    }
    if by_node.is_empty() {
        refuse!("no provider is registered; committee mode needs at least one (RegisterOracle)");
    }
    Ok(providers
        .values()
        .map(|p| CommitteeNode {
            oracle_id: p.registration.oracle_id.clone(),
            provider: p.registration.provider.clone(),
        })
        .collect())
}

/// The committee of `request`'s feedback round, begun at `now`: its nodes and quorum, with the
/// commit and reveal phases as long as at its submission.
pub fn feedback_round(request: &Request, now: Timestamp) -> Option<RequestCommittee> {
    let committee = request.committee.as_ref()?;
    let commit_seconds = request
        .created_at
        .seconds_until(committee.commit_deadline)
        .max(0) as u64;
    Some(RequestCommittee {
        commit_deadline: now.plus_seconds(commit_seconds),
        ..committee.clone()
    })
}

/// Deletes the commitments, reveals and `revealsBegun` of request `id`'s round, in `writes`: a
/// feedback round commits and reveals anew. Any transaction of the old round still in flight
/// read one of these keys (or the request), so it is invalidated when ordered after this.
pub async fn clear_round(ledger: &dyn TxContext, id: &str, writes: &mut WriteSet) -> Outcome<()> {
    for prefix in [COMMIT, REVEAL] {
        for (key, _) in ledger.get_by_partial_key(prefix, &[id]).await? {
            writes.delete(key);
        }
    }
    writes.delete(reveals_begun_key(id));
    Ok(())
}

/// In committee mode a node serves one provider: `RegisterOracle(oracleId, provider)` is refused
/// when `oracleId` already serves another provider (re-registering the same pair, or moving a
/// provider to another node, is not).
pub fn check_registration(
    settings: &ModeSettings,
    providers: &BTreeMap<String, ProviderRecord>,
    oracle_id: &str,
    provider: &str,
) -> Outcome<()> {
    if settings.mode != OracleMode::Committee {
        return Ok(());
    }
    if let Some(other) = providers
        .values()
        .find(|p| p.registration.oracle_id == oracle_id && p.registration.provider != provider)
    {
        refuse!(
            "oracle node {oracle_id} serves provider {} already, and in committee mode a node serves one provider: register {provider} for another node (e.g. an unused oracleN identity), or SetOracleMode report first",
            other.registration.provider
        );
    }
    Ok(())
}

fn seconds(text: &str, name: &str, default: u64) -> Outcome<u64> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(default);
    }
    match text.parse::<u64>() {
        Ok(s) if (1..=MAX_PHASE_SECONDS).contains(&s) => Ok(s),
        _ => refuse!("{name} {text:?} must be a number of seconds from 1 to {MAX_PHASE_SECONDS} (or empty for {default})"),
    }
}

/// SetOracleMode(mode, quorum, commitSeconds, revealSeconds): proposed by the oracle org's
/// admin, in effect on the users' admin's approval (`Stage`), checked at both.
pub async fn set_oracle_mode(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
    providers: &BTreeMap<String, ProviderRecord>,
    stage: Stage,
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["mode", "quorum", "commitSeconds", "revealSeconds"])?;
    let caller = ledger.caller()?;
    stage.check_caller(&caller, "set the oracle mode")?;
    let mode = match a.text(0, "mode")?.trim() {
        "report" => OracleMode::Report,
        "committee" => OracleMode::Committee,
        other => refuse!("mode {other:?} is not report or committee"),
    };
    let quorum = match a.text(1, "quorum")?.trim() {
        "" => None,
        text => match text.parse::<usize>() {
            Ok(q) if q >= 1 => Some(q),
            _ => refuse!(
                "quorum {text:?} must be a number of nodes, at least 1 (or empty for 2f+1 of 3f+1)"
            ),
        },
    };
    // With no provider registered yet (a network just brought up), committee mode waits for
    // the nodes: each RegisterOracle is then held to one provider per node, and SubmitIntent
    // forms the committee of a request from those registered by then.
    if mode == OracleMode::Committee && !providers.is_empty() {
        let nodes = nodes_of(providers)?;
        if let Some(q) = quorum.filter(|q| *q > nodes.len()) {
            refuse!(
                "quorum {q} is more than the {} nodes of the committee",
                nodes.len()
            );
        }
    }
    let commit_seconds = seconds(a.text(2, "commitSeconds")?, "commitSeconds", COMMIT_SECONDS)?;
    let reveal_seconds = seconds(a.text(3, "revealSeconds")?, "revealSeconds", REVEAL_SECONDS)?;
    let (set_by, approved_by) = match stage {
        Stage::Propose => {
            let subject = MODE_SUBJECT.to_string();
            return propose(ledger, subject, SET_ORACLE_MODE, args, &caller).await;
        }
        Stage::Apply {
            proposed_by,
            approved_by,
        } => (proposed_by, approved_by),
    };
    let settings = ModeSettings {
        mode,
        quorum,
        commit_seconds,
        reveal_seconds,
        set_by,
        approved_by,
    };
    let mut writes = WriteSet::default();
    writes.put_json(composite_key(MODE, &[]), &settings);
    writes.flush(ledger).await?;
    json(&settings)
}

pub async fn get_committee(
    ledger: &dyn TxContext,
    providers: &BTreeMap<String, ProviderRecord>,
) -> Outcome<Vec<u8>> {
    let settings = load_settings(ledger).await?;
    let nodes: Vec<CommitteeNode> = providers
        .values()
        .map(|p| CommitteeNode {
            oracle_id: p.registration.oracle_id.clone(),
            provider: p.registration.provider.clone(),
        })
        .collect();
    json(&CommitteeView {
        effective_quorum: settings.quorum.unwrap_or(default_quorum(nodes.len())),
        settings,
        nodes,
        pending: pending(ledger).await?,
    })
}

/// Every commitment of request `id`, by provider name order.
async fn commitments(ledger: &dyn TxContext, id: &str) -> Outcome<Vec<Commitment>> {
    decoded_all(ledger, COMMIT, &[id], "commitment").await
}

/// Every commitment and reveal of request `id`, by provider name order.
pub async fn round_state(
    ledger: &dyn TxContext,
    id: &str,
) -> Outcome<(Vec<Commitment>, Vec<Reveal>)> {
    let commits = commitments(ledger, id).await?;
    Ok((commits, decoded_all(ledger, REVEAL, &[id], "reveal").await?))
}

/// The request's committee and the caller's node in it.
fn caller_node<'r>(
    request: &'r Request,
    caller: &Caller,
    action: &str,
) -> Outcome<(&'r RequestCommittee, &'r CommitteeNode)> {
    require(caller, ORACLE, action)?;
    let Some(committee) = &request.committee else {
        refuse!(
            "request {} was submitted in report mode: its plan comes from SubmitPlan, not from a committee",
            request.id
        );
    };
    let Some(node) = committee.node_of(&caller.enrollment_id) else {
        refuse!(
            "oracle identity {} is not a node of request {}'s committee ({})",
            caller.name(),
            request.id,
            name_list(committee.nodes.iter().map(|n| n.oracle_id.as_str()))
        );
    };
    Ok((committee, node))
}

fn committee_event(
    ledger: &dyn TxContext,
    name: &str,
    request_id: &str,
    node: &CommitteeNode,
) -> Outcome<Vec<u8>> {
    let payload = json(&AnswerEvent {
        request_id: request_id.to_string(),
        oracle_id: node.oracle_id.clone(),
        provider: node.provider.clone(),
    })?;
    ledger.set_event(name, payload.clone())?;
    Ok(payload)
}

pub async fn commit_answer(
    ledger: &dyn TxContext,
    request: &Request,
    commitment: &str,
) -> Outcome<Vec<u8>> {
    let caller = ledger.caller()?;
    let (committee, node) = caller_node(request, &caller, "commit an answer")?;
    let clocks = ledger.clocks()?;
    not_before(&clocks, request.created_at, "the request it answers")?;
    let now = clocks.stamped;
    if commitment.len() != 64
        || !commitment
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    {
        refuse!("the commitment {commitment:?} is not 64 lowercase hex digits (SHA-256 of requestId, nodeId, a hex salt and the answer, one per line)");
    }
    let key = composite_key(COMMIT, &[&request.id, &node.provider]);
    if let Some(bytes) = ledger.get_state(&key).await? {
        let earlier: Commitment = decode("commitment", &bytes)?;
        refuse!(
            "node {} already committed for request {} (tx {}); a node commits once",
            node.oracle_id,
            request.id,
            earlier.tx_id
        );
    }
    // Read even while absent: this read is what stops a commitment endorsed inside the window
    // and held back until the others revealed. The first reveal writes the key, so a peer
    // validating this transaction after it finds the version changed (MVCC_READ_CONFLICT).
    if let Some(bytes) = ledger.get_state(&reveals_begun_key(&request.id)).await? {
        let begun: RevealsBegun = decode("reveals-begun record", &bytes)?;
        refuse!(
            "the reveals of request {} have begun, so its commitments are fixed ({} committed: {}): a commitment now could be chosen after seeing them; node {} can no longer take part in this round",
            request.id,
            begun.committed.len(),
            begun.committed.join(", "),
            node.oracle_id
        );
    }
    // This node has not committed, so not every node has: all the commit boundary depends on,
    // known without reading the others' commitments (which would make commitments collide).
    match commit_phase(committee, false, clocks) {
        CommitPhase::Open {
            accepting: true, ..
        } => {}
        CommitPhase::Open { .. } | CommitPhase::Ended => refuse!(
            "the commit phase of request {} ended at {}; it is {} by this peer's clock",
            request.id,
            committee.commit_deadline,
            clocks.peer
        ),
    }
    let record = Commitment {
        oracle_id: node.oracle_id.clone(),
        provider: node.provider.clone(),
        commitment: commitment.to_string(),
        committed_at: now,
        tx_id: ledger.tx_id(),
    };
    let mut writes = WriteSet::default();
    writes.put_json(key, &record);
    writes.flush(ledger).await?;
    committee_event(ledger, ANSWER_COMMITTED, &request.id, node)
}

pub async fn reveal_answer(
    ledger: &dyn TxContext,
    request: &Request,
    raw: &str,
    salt: &str,
) -> Outcome<Vec<u8>> {
    let caller = ledger.caller()?;
    let (committee, node) = caller_node(request, &caller, "reveal an answer")?;
    if raw.len() > MAX_RAW_ANSWER_BYTES {
        refuse!(
            "the answer is {} bytes; at most {MAX_RAW_ANSWER_BYTES} are accepted",
            raw.len()
        );
    }
    if !valid_salt(salt) {
        refuse!("the salt must be 1 to {MAX_SALT_BYTES} hex digits (0-9, a-f), such as 32 random hex digits, and the same salt the commitment was computed with; {} bytes were sent", salt.len());
    }
    let clocks = ledger.clocks()?;
    not_before(&clocks, request.created_at, "the request it answers")?;
    let now = clocks.stamped;
    // The commitments, but only this node's reveal: reading the others' would make reveals of
    // one block collide (a phantom read), found on the peer with four nodes revealing at once.
    let commits = commitments(ledger, &request.id).await?;
    let key = composite_key(REVEAL, &[&request.id, &node.provider]);
    let Some(commit) = commits.iter().find(|c| c.provider == node.provider) else {
        refuse!(
            "node {} did not commit for request {}; only a committed answer can be revealed",
            node.oracle_id,
            request.id
        );
    };
    if let Some(bytes) = ledger.get_state(&key).await? {
        let earlier: Reveal = decode("reveal", &bytes)?;
        refuse!(
            "node {} already revealed for request {} (tx {})",
            node.oracle_id,
            request.id,
            earlier.tx_id
        );
    }
    // The window alone, not the phase: it needs no other node's reveal, and whether this one is
    // in time depends on none (the deadline is the committee's, and FinalizePlan's phase is
    // this same window).
    let deadline = match window(committee, &commits, clocks) {
        Window::Commit { .. } => refuse!(
            "the commit phase of request {} is still open ({} of {} nodes committed, deadline {}): reveal after every node committed or the deadline passed",
            request.id,
            commits.len(),
            committee.nodes.len(),
            committee.commit_deadline
        ),
        Window::NoQuorum(reason) => {
            refuse!("request {} cannot be planned: {reason}", request.id)
        }
        Window::Reveal {
            deadline,
            accepting: true,
        } => deadline,
        Window::Reveal { deadline, .. } | Window::Closed { deadline } => refuse!(
            "the reveal phase of request {} ended at {deadline}; it is {} by this peer's clock, and the reveals made by then decide the round (FinalizePlan)",
            request.id,
            clocks.peer
        ),
    };
    let computed = commitment_of(&request.id, &node.oracle_id, salt, raw);
    if computed != commit.commitment {
        refuse!(
            "the answer and salt do not match node {}'s commitment {} for request {} (they hash to {computed}); reveal exactly what was committed",
            node.oracle_id,
            commit.commitment,
            request.id
        );
    }
    let record = Reveal {
        oracle_id: node.oracle_id.clone(),
        provider: node.provider.clone(),
        raw_answer: raw.to_string(),
        salt: salt.to_string(),
        revealed_at: now,
        tx_id: ledger.tx_id(),
    };
    let begun = RevealsBegun {
        committed: commits.iter().map(|c| c.provider.clone()).collect(),
        reveal_deadline: deadline,
    };
    let mut writes = WriteSet::default();
    writes.put_json(key, &record);
    // Written, never read here: every reveal writes the same value, and reveals of one block
    // do not collide (a write alone is no conflict); any CommitAnswer endorsed before it does.
    writes.put_json(reveals_begun_key(&request.id), &begun);
    writes.flush(ledger).await?;
    committee_event(ledger, ANSWER_REVEALED, &request.id, node)
}

/// What `FinalizePlan` may do with a request: score these answers, or fail it for this reason.
pub enum Finalize {
    Score(Vec<ReportAnswer>),
    Fail(String),
}

/// Checks that the caller may finalize `request` now and says what to do.
pub async fn finalize(
    ledger: &dyn TxContext,
    request: &Request,
    providers: &BTreeMap<String, ProviderRecord>,
) -> Outcome<Finalize> {
    let caller = ledger.caller()?;
    let (committee, _) = caller_node(request, &caller, "finalize a plan")?;
    let clocks = ledger.clocks()?;
    not_before(&clocks, request.created_at, "the request it plans")?;
    let (commits, reveals) = round_state(ledger, &request.id).await?;
    match phase(committee, &commits, &reveals, clocks) {
        Phase::Committing => refuse!(
            "request {} is still in its commit phase ({} of {} nodes committed, deadline {})",
            request.id,
            commits.len(),
            committee.nodes.len(),
            committee.commit_deadline
        ),
        Phase::Revealing { deadline, .. } => refuse!(
            "request {} is still in its reveal phase ({} of {} committed nodes revealed, deadline {deadline})",
            request.id,
            reveals.len(),
            commits.len()
        ),
        Phase::Failed(reason) => Ok(Finalize::Fail(reason)),
        Phase::Finalizable => Ok(Finalize::Score(answers(
            providers, committee, &commits, &reveals,
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_commitment_is_the_sha256_of_the_four_lines_design_md_defines() {
        // printf 'r1\noracle1\ns\nAtlas:Navigate' | sha256sum
        assert_eq!(
            commitment_of("r1", "oracle1", "s", "Atlas:Navigate"),
            "e02ad55b82769a6588acaa1dc0a25d5b0044bd2d74e059c34a00801ab2813b83"
        );
    }

    #[test]
    fn a_salt_is_hex_digits_only_so_it_holds_no_newline() {
        assert!(valid_salt("00ff") && valid_salt("DEADbeef"));
        for bad in ["", "s\nA", "salt-of-node", "0x12", "ab cd"] {
            assert!(!valid_salt(bad), "{bad:?}");
        }
        assert!(valid_salt(&"a".repeat(MAX_SALT_BYTES)));
        assert!(!valid_salt(&"a".repeat(MAX_SALT_BYTES + 1)));
    }

    #[test]
    fn the_default_quorum_is_2f_plus_1_of_3f_plus_1() {
        let quorums: Vec<usize> = (1..=7).map(default_quorum).collect();
        assert_eq!(quorums, [1, 1, 1, 3, 3, 3, 5]);
    }
}

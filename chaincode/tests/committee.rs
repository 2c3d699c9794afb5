//! OracleSC's committee mode over the in-memory channel: commit, reveal, finalize, and every
//! attack the mode exists to stop. (The order of commitments and reveals: `commit_order.rs`.)

mod common;

use common::committee::*;
use common::*;
use skillchain_api::committee::commitment_of;

#[tokio::test]
async fn the_committee_plans_from_its_nodes_own_answers_and_the_adversary_loses_reputation() {
    let n = committee("").await;
    let committee = n.query("oracle", "GetCommittee", &[]).await;
    assert_eq!(committee["mode"], "committee");
    assert_eq!(committee["effectiveQuorum"], 3, "2f+1 of 3f+1 = 4");
    let id = n.intent("paint the part").await;
    let request = n.request(&id).await;
    assert_eq!(request["committee"]["quorum"], 3);
    assert_eq!(request["committee"]["nodes"].as_array().unwrap().len(), 4);
    let answers = [TRUTH, TRUTH, TRUTH, ADVERSARY];
    for (i, raw) in answers.iter().enumerate() {
        let r = n.commit(&id, i + 1, raw).await;
        assert_eq!(r.event.unwrap().name, "AnswerCommitted");
    }
    for (i, raw) in answers.iter().enumerate() {
        let r = n.reveal(&id, i + 1, raw).await;
        assert_eq!(r.event.unwrap().name, "AnswerRevealed");
        // No other node's reveal is read, so reveals in one block never collide on a peer.
        assert_eq!(
            r.ranges_read,
            [format!("oracle/commit~{id}")],
            "{:?}",
            r.ranges_read
        );
    }
    let done = n.finalize(&id, 2).await;
    let event = done.event.unwrap();
    assert_eq!(event.name, "PlanCommitted");
    assert_eq!(event.json()["plan"], TRUTH);
    assert!(!event.json()["assignments"].as_array().unwrap().is_empty());
    let request = n.request(&id).await;
    assert_eq!(request["status"], "PLANNED");
    assert_eq!(request["report"]["submittedBy"], "oracle2@OracleMSP");
    let reputations = n.reputations().await;
    assert!(reputations["mistral"].total < reputations["gpt"].total);

    // Two nodes finalizing: the second is refused harmlessly.
    n.finalize_refused(&id, 1, "is already PLANNED").await;
}

#[tokio::test]
async fn every_attack_on_the_commit_reveal_protocol_is_refused_or_penalized() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    n.commit(&id, 1, TRUTH).await;

    // Revealing before the commit phase closed (3 of 4 still to commit, deadline not passed).
    n.reveal_refused(&id, 1, TRUTH, &salt(1), "the commit phase of request")
        .await;
    // Committing twice.
    n.commit_refused(
        &id,
        1,
        &commitment_of(&id, "oracle1", "other", ADVERSARY),
        "node oracle1 already committed",
    )
    .await;
    // An oracle identity that is no node of the committee (a slot that is not its own).
    n.commit_refused(
        &id,
        9,
        &commitment(&id, 2, TRUTH),
        "oracle identity oracle9@OracleMSP is not a node of request",
    )
    .await;
    // A user cannot commit at all.
    n.refused(
        "oracle",
        &user(),
        "CommitAnswer",
        &[&id, &"0".repeat(64)],
        "commit an answer",
    )
    .await;
    n.commit_refused(&id, 2, "not-a-hash", "is not 64 lowercase hex digits")
        .await;
    // Node 4 copies node 1's commitment: on the ledger it is public, but it names oracle1.
    let copied = n.request(&id).await["commitments"][0]["commitment"]
        .as_str()
        .unwrap()
        .to_string();
    n.ok("oracle", &node(4), "CommitAnswer", &[&id, &copied])
        .await;
    n.commit(&id, 2, TRUTH).await;
    n.commit(&id, 3, TRUTH).await;

    // The phase is closed: node 1 reveals; node 4 tries to reveal node 1's answer and salt.
    n.reveal(&id, 1, TRUTH).await;
    n.reveal_refused(
        &id,
        4,
        TRUTH,
        &salt(1),
        "do not match node oracle4's commitment",
    )
    .await;
    // A node revealing an answer other than the one it committed to.
    n.reveal_refused(
        &id,
        2,
        ADVERSARY,
        &salt(2),
        "do not match node oracle2's commitment",
    )
    .await;
    n.reveal(&id, 2, TRUTH).await;
    n.reveal_refused(&id, 2, TRUTH, &salt(2), "node oracle2 already revealed")
        .await;
    n.reveal(&id, 3, TRUTH).await;
    // Node 4 cannot reveal: finalizing waits for it until the reveal deadline.
    n.finalize_refused(
        &id,
        1,
        "is still in its reveal phase (3 of 4 committed nodes revealed",
    )
    .await;
    // The reveal deadline is 30 s after the commit deadline, however early everyone committed.
    n.net.advance(61);
    n.finalize(&id, 3).await;
    let request = n.request(&id).await;
    assert_eq!(request["plan"], TRUTH);
    let mistral = submitted_answer(&request, "mistral");
    assert_eq!(
        mistral["detail"],
        "committed an answer and did not reveal it"
    );
    let reputations = n.reputations().await;
    assert!(
        reputations["mistral"].total < reputations["claude"].total,
        "a committed answer never revealed is scored as an empty plan"
    );
}

/// The fields of a commitment are joined by newlines. With a salt that may hold a newline, a
/// node committed to `A\nB` could choose, once it saw the others' reveals, to reveal `B` alone
/// under the salt `salt\nA`: the same bytes hash to the same commitment.
#[tokio::test]
async fn a_node_cannot_reveal_a_suffix_of_its_committed_text_by_moving_a_newline_into_the_salt() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    // Node 4 commits to two plans, one per line, and the others to the truth.
    let both = format!("{ADVERSARY}\n{TRUTH}");
    n.commit(&id, 4, &both).await;
    n.commit_each(&id, 1..=3, TRUTH).await;
    let shifted_salt = format!("{}\n{ADVERSARY}", salt(4));
    assert_eq!(
        commitment_of(&id, "oracle4", &shifted_salt, TRUTH),
        commitment(&id, 4, &both),
        "the ambiguity this test is about"
    );
    n.reveal_refused(
        &id,
        4,
        TRUTH,
        &shifted_salt,
        "the salt must be 1 to 256 hex digits",
    )
    .await;
    // Any other character outside 0-9, a-f is refused too, with what to send instead.
    n.reveal_refused(&id, 4, &both, "not hex", "such as 32 random hex digits")
        .await;
    // What it committed to, it can still reveal.
    n.reveal(&id, 4, &both).await;
    let request = n.request(&id).await;
    assert_eq!(request["reveals"][0]["rawAnswer"], both.as_str());
}

#[tokio::test]
async fn below_the_quorum_the_request_fails_with_the_reason() {
    let n = committee("3").await;
    let id = n.intent("paint the part").await;
    n.commit(&id, 1, TRUTH).await;
    n.commit(&id, 2, TRUTH).await;
    n.net.advance(31);
    n.commit_refused(
        &id,
        3,
        &commitment(&id, 3, TRUTH),
        "the commit phase of request",
    )
    .await;
    let r = n.finalize(&id, 1).await;
    assert_eq!(r.event.unwrap().name, "JobFailed");
    assert_failed_with(
        &n.request(&id).await,
        "only 2 of 4 committee nodes committed",
    );
}

/// `network.sh up` sets committee mode before any node is registered: the nodes registered
/// afterwards form the committee, one provider each, and an intent before any is refused.
#[tokio::test]
async fn committee_mode_set_before_any_registration_takes_the_nodes_registered_after_it() {
    let n = Net::empty();
    n.decide("SetOracleMode", &["committee", "", "", ""]).await;
    n.refused(
        "oracle",
        &user(),
        "SubmitIntent",
        &["paint the part"],
        "no provider is registered; committee mode needs at least one (RegisterOracle)",
    )
    .await;
    register_one_per_node(&n).await;
    // A second provider for a node is refused, saying what to do instead; the same pair again
    // (a model update) is not.
    n.refused(
        "oracle",
        &oracle_admin(),
        "RegisterOracle",
        &["oracle1", "gemini", &model("gemini")],
        "oracle node oracle1 serves provider claude already, and in committee mode a node serves one provider: register gemini for another node",
    )
    .await;
    n.decide(
        "RegisterOracle",
        &["oracle1", "claude", "anthropic/claude-opus-4"],
    )
    .await;
    let id = n.intent("paint the part").await;
    let request = n.request(&id).await;
    assert_eq!(request["committee"]["quorum"], 3, "{request}");
    assert_eq!(request["committee"]["nodes"].as_array().unwrap().len(), 4);
}

#[tokio::test]
async fn committee_mode_is_set_by_the_oracle_admin_and_applies_to_later_requests() {
    let n = Net::fleet().await;
    // Every provider is served by oracle-1: committee mode needs one provider per node.
    n.refused(
        "oracle",
        &oracle_admin(),
        "SetOracleMode",
        &["committee", "", "", ""],
        "committee mode needs one provider per node",
    )
    .await;
    let n = committee("").await;
    n.refused(
        "oracle",
        &oracle_node(),
        "SetOracleMode",
        &["report", "", "", ""],
        "set the oracle mode",
    )
    .await;
    for (args, expected) in [
        (
            ["vote", "", "", ""],
            "mode \"vote\" is not report or committee",
        ),
        (
            ["committee", "5", "", ""],
            "quorum 5 is more than the 4 nodes",
        ),
        (
            ["committee", "", "0", ""],
            "commitSeconds \"0\" must be a number of seconds",
        ),
    ] {
        n.refused("oracle", &oracle_admin(), "SetOracleMode", &args, expected)
            .await;
    }
    let id = n.intent("a committee request").await;
    n.refused(
        "oracle",
        &node(1),
        "SubmitPlan",
        &[&id, "{}"],
        "was submitted in committee mode",
    )
    .await;
    n.decide("SetOracleMode", &["report", "", "", ""]).await;
    let later = n.intent("back in report mode").await;
    assert!(n.request(&later).await.get("committee").is_none());
    assert!(n.request(&id).await["committee"].is_object());
}

/// A committee node's clock ends no phase and stretches none: a stamp ahead does not close the
/// commit phase early (to reveal, or finalize, before the others committed), a stamp behind does
/// not reopen it (to commit after seeing the reveals). Both were accepted when the phases were
/// judged by the stamp alone.
#[tokio::test]
async fn a_nodes_clock_neither_ends_a_phase_early_nor_stretches_it() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    n.commit_each(&id, 1..=3, TRUTH).await;
    n.net.advance(20);
    n.net.set_client_skew(29);
    n.reveal_refused(&id, 1, TRUTH, &salt(1), "the commit phase of request")
        .await;
    n.finalize_refused(&id, 2, "is still in its commit phase")
        .await;
    n.net.advance(11);
    n.net.set_client_skew(-20);
    let late = commitment(&id, 4, ADVERSARY);
    n.commit_refused(&id, 4, &late, "the commit phase of request")
        .await;
    n.net.set_client_skew(0);
    n.reveal(&id, 1, TRUTH).await;
}

/// A committee round may take longer than the request timeout: the request never expires before
/// its last reveal deadline, so expiry cannot cut a round short.
#[tokio::test]
async fn a_committee_request_expires_no_earlier_than_its_last_reveal_deadline() {
    let n = committee_with_phases("", "900").await;
    let id = n.intent("paint the part").await;
    let request = n.request(&id).await;
    assert_eq!(
        request["expiresAt"], "2026-06-18T08:18:16Z",
        "30 min after submission, not 10"
    );
    n.net.advance(601);
    n.expire_request_refused(&user(), &id, "it is still waiting for a plan")
        .await;
    n.net.advance(1200);
    n.ok("oracle", &user(), "ExpireRequest", &[&id]).await;
}

/// The oracle org alone seated the whole committee (issue #32): now its admin's RegisterOracle
/// and SetOracleMode are proposals, in effect only once the users' admin approves, checked again
/// then; a committee has at most 16 providers.
#[tokio::test]
async fn the_committee_changes_only_with_the_users_admins_approval() {
    let n = Net::fleet().await;
    let before = n.query("oracle", "GetCommittee", &[]).await;
    let proposed = n
        .ok(
            "oracle",
            &oracle_admin(),
            "RegisterOracle",
            &["oracle9", "grok", "xai/grok-2"],
        )
        .await
        .json();
    assert_eq!(proposed["subject"], "provider:grok");
    let view = n.query("oracle", "GetCommittee", &[]).await;
    assert_eq!(view["nodes"], before["nodes"], "a proposal seats no node");
    assert_eq!(view["pending"][0]["proposedBy"], "oracle-admin@OracleMSP");
    n.refuses(
        "oracle",
        "ApproveCommitteeChange",
        &[
            (
                &oracle_admin(),
                &["provider:grok"],
                "only an admin of UsersMSP may approve a change of the oracle committee",
            ),
            (
                &users_admin(),
                &["provider:nobody"],
                "no change of the committee about \"provider:nobody\" is open",
            ),
        ],
    )
    .await;
    n.refused(
        "oracle",
        &users_admin(),
        "RegisterOracle",
        &["oracle9", "grok", "xai/grok-2"],
        "only an admin of OracleMSP may register an oracle",
    )
    .await;
    let approved = n
        .ok(
            "oracle",
            &users_admin(),
            "ApproveCommitteeChange",
            &["provider:grok"],
        )
        .await
        .json();
    assert_eq!(approved["approvedBy"], "users-admin@UsersMSP", "{approved}");
    assert_eq!(
        approved["registeredBy"], "oracle-admin@OracleMSP",
        "{approved}"
    );
    let view = n.query("oracle", "GetCommittee", &[]).await;
    assert_eq!(view["nodes"].as_array().unwrap().len(), 5);
    assert_eq!(view["pending"], serde_json::json!([]));

    // Rejected: closed with the reason, nothing changed.
    n.ok(
        "oracle",
        &oracle_admin(),
        "SetOracleMode",
        &["report", "1", "", ""],
    )
    .await;
    let rejected = n
        .ok(
            "oracle",
            &users_admin(),
            "RejectCommitteeChange",
            &["mode", "quorum 1 trusts one node"],
        )
        .await
        .json();
    assert_eq!(rejected["reason"], "quorum 1 trusts one node");
    assert!(n.query("oracle", "GetCommittee", &[]).await["quorum"].is_null());

    // Checked again on approval: what the state allowed when proposed it may no longer.
    let n = committee("").await;
    n.decide("SetOracleMode", &["report", "", "", ""]).await;
    n.ok(
        "oracle",
        &oracle_admin(),
        "RegisterOracle",
        &["oracle1", "grok", "xai/grok-2"],
    )
    .await;
    n.decide("SetOracleMode", &["committee", "", "", ""]).await;
    n.refused(
        "oracle",
        &users_admin(),
        "ApproveCommitteeChange",
        &["provider:grok"],
        "oracle node oracle1 serves provider claude already",
    )
    .await;

    // At most 16 providers.
    for i in 0..12 {
        let provider = format!("extra{i}");
        n.decide("RegisterOracle", &[&format!("node{i}"), &provider, "m"])
            .await;
    }
    n.refused(
        "oracle",
        &oracle_admin(),
        "RegisterOracle",
        &["node99", "one-too-many", "m"],
        "16 providers are registered, the most a committee may have (16)",
    )
    .await;
}

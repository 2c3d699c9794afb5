//! OracleSC's committee mode over the in-memory channel: commit, reveal, finalize, and every
//! attack the mode exists to stop.

mod common;

use common::*;
use skillchain_chaincode::committee::commitment_of;
use skillchain_chaincode::ledger::Caller;
use skillchain_chaincode::memory::TxResult;

const TRUTH: &str = "Atlas:Navigate;Atlas:Grasp;Vulcan:Paint";
const ADVERSARY: &str = "Atlas:Navigate;Iris:Photograph";

/// Oracle node `n` (1-based), which serves `PROVIDERS[n - 1]`.
fn node(n: usize) -> Caller {
    caller("OracleMSP", &format!("oracle{n}"), Some("oracle"), None)
}

fn salt(n: usize) -> String {
    format!("salt-of-node-{n}")
}

/// The paper's fleet with each provider bound to its own node, in committee mode with quorum
/// `quorum` ("" for the default), 30 s to commit and 30 s to reveal.
async fn committee(quorum: &str) -> Net {
    let n = Net::fleet().await;
    for (i, p) in PROVIDERS.iter().enumerate() {
        n.ok(
            "oracle",
            &oracle_admin(),
            "RegisterOracle",
            &[&format!("oracle{}", i + 1), p, &model(p)],
        )
        .await;
    }
    n.ok(
        "oracle",
        &oracle_admin(),
        "SetOracleMode",
        &["committee", quorum, "30", "30"],
    )
    .await;
    n
}

impl Net {
    async fn commit(&self, id: &str, n: usize, raw: &str) -> TxResult {
        let c = commitment_of(id, &format!("oracle{n}"), &salt(n), raw);
        self.ok("oracle", &node(n), "CommitAnswer", &[id, &c]).await
    }

    async fn reveal(&self, id: &str, n: usize, raw: &str) -> TxResult {
        self.ok("oracle", &node(n), "RevealAnswer", &[id, raw, &salt(n)])
            .await
    }
}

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
    let done = n.ok("oracle", &node(2), "FinalizePlan", &[&id]).await;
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
    n.refused(
        "oracle",
        &node(1),
        "FinalizePlan",
        &[&id],
        "is already PLANNED",
    )
    .await;
}

#[tokio::test]
async fn every_attack_on_the_commit_reveal_protocol_is_refused_or_penalized() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    n.commit(&id, 1, TRUTH).await;

    // Revealing before the commit phase closed (3 of 4 still to commit, deadline not passed).
    n.refused(
        "oracle",
        &node(1),
        "RevealAnswer",
        &[&id, TRUTH, &salt(1)],
        "the commit phase of request",
    )
    .await;
    // Committing twice.
    n.refused(
        "oracle",
        &node(1),
        "CommitAnswer",
        &[&id, &commitment_of(&id, "oracle1", "other", ADVERSARY)],
        "node oracle1 already committed",
    )
    .await;
    // An oracle identity that is no node of the committee (a slot that is not its own).
    n.refused(
        "oracle",
        &node(9),
        "CommitAnswer",
        &[&id, &commitment_of(&id, "oracle2", &salt(2), TRUTH)],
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
    n.refused(
        "oracle",
        &node(2),
        "CommitAnswer",
        &[&id, "not-a-hash"],
        "is not 64 lowercase hex digits",
    )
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
    n.refused(
        "oracle",
        &node(4),
        "RevealAnswer",
        &[&id, TRUTH, &salt(1)],
        "do not match node oracle4's commitment",
    )
    .await;
    // A node revealing an answer other than the one it committed to.
    n.refused(
        "oracle",
        &node(2),
        "RevealAnswer",
        &[&id, ADVERSARY, &salt(2)],
        "do not match node oracle2's commitment",
    )
    .await;
    n.reveal(&id, 2, TRUTH).await;
    n.refused(
        "oracle",
        &node(2),
        "RevealAnswer",
        &[&id, TRUTH, &salt(2)],
        "node oracle2 already revealed",
    )
    .await;
    n.reveal(&id, 3, TRUTH).await;
    // Node 4 cannot reveal: finalizing waits for it until the reveal deadline.
    n.refused(
        "oracle",
        &node(1),
        "FinalizePlan",
        &[&id],
        "is still in its reveal phase (3 of 4 committed nodes revealed",
    )
    .await;
    n.net.advance(31);
    n.ok("oracle", &node(3), "FinalizePlan", &[&id]).await;
    let request = n.request(&id).await;
    assert_eq!(request["plan"], TRUTH);
    let mistral = request["report"]["submitted"]["answers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["provider"] == "mistral")
        .unwrap()
        .clone();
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

#[tokio::test]
async fn below_the_quorum_the_request_fails_with_the_reason() {
    let n = committee("3").await;
    let id = n.intent("paint the part").await;
    n.commit(&id, 1, TRUTH).await;
    n.commit(&id, 2, TRUTH).await;
    n.net.advance(31);
    n.refused(
        "oracle",
        &node(3),
        "CommitAnswer",
        &[&id, &commitment_of(&id, "oracle3", &salt(3), TRUTH)],
        "the commit phase of request",
    )
    .await;
    let r = n.ok("oracle", &node(1), "FinalizePlan", &[&id]).await;
    assert_eq!(r.event.unwrap().name, "JobFailed");
    let request = n.request(&id).await;
    assert_eq!(request["status"], "FAILED");
    assert!(request["failReason"]
        .as_str()
        .unwrap()
        .contains("only 2 of 4 committee nodes committed"));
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
    n.ok(
        "oracle",
        &oracle_admin(),
        "SetOracleMode",
        &["report", "", "", ""],
    )
    .await;
    let later = n.intent("back in report mode").await;
    assert!(n.request(&later).await.get("committee").is_none());
    assert!(n.request(&id).await["committee"].is_object());
}

//! Plans endorsed side by side against one state and committed in one block, as the committing
//! peers validate them (in-memory `endorse` then `commit`): how many commit, what invalidated the
//! others, and that the reputations folded afterwards are those of the rounds one after another.

mod common;

use common::committee::{committee, node, TRUTH};
use common::{all_answer, caller, oracle_node, Net, PROVIDERS};
use proptest::prelude::*;
use skillchain_chaincode::memory::{TxResult, Validation};
use skillchain_plan::{Hundredths, Reputation};
use std::collections::BTreeMap;

const GT: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";
const OTHER: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

/// An intent of a requester of its own (one requester's plans collide over that requester's
/// quota of running jobs, by design); its request id.
async fn intent(n: &Net, text: &str) -> String {
    let users = n.query("oracle", "ListRequests", &["", "100", ""]).await;
    let user = format!("user-{}", users["items"].as_array().unwrap().len());
    let who = caller("UsersMSP", &user, Some("user"), None);
    n.ok("oracle", &who, "SubmitIntent", &[text]).await.json()["id"]
        .as_str()
        .unwrap()
        .to_string()
}

/// `count` intents, each with the honest report of `answers(i)` built from the same state, all
/// endorsed before any is committed, then committed in order: one block.
async fn one_block(
    n: &Net,
    count: usize,
    answers: impl Fn(usize) -> Vec<(&'static str, Option<&'static str>)>,
) -> Vec<TxResult> {
    let mut reports = Vec::new();
    for i in 0..count {
        let id = intent(n, &format!("paint part {i} and photograph it")).await;
        let report = n.honest_report(&id, &answers(i)).await;
        reports.push((id, report.to_string()));
    }
    let mut endorsed = Vec::new();
    for (id, report) in &reports {
        endorsed.push(
            n.net
                .endorse("oracle", &oracle_node(), "SubmitPlan", &[id, report])
                .await,
        );
    }
    endorsed.into_iter().map(|e| n.net.commit(e)).collect()
}

fn agreeing(_: usize) -> Vec<(&'static str, Option<&'static str>)> {
    all_answer(GT)
}

/// What invalidated each transaction that did not commit.
fn conflicts(results: &[TxResult]) -> Vec<String> {
    results
        .iter()
        .filter(|r| r.validation != Validation::Valid)
        .map(|r| r.error().to_string())
        .collect()
}

#[tokio::test]
async fn plans_endorsed_side_by_side_all_commit_in_one_block() {
    let n = Net::fleet().await;
    // Both Atlases busy, so every plan below waits in the Atlas queue.
    n.planned(GT).await;
    n.planned(GT).await;
    let results = one_block(&n, 8, agreeing).await;
    assert_eq!(conflicts(&results), Vec::<String>::new());
    for r in &results {
        let written = r.json();
        assert_eq!(written["plan"], GT);
    }
    let reps = n.reputations().await;
    assert_eq!(reps["gpt"].rounds, 10, "every round is counted");
}

#[tokio::test]
async fn a_plan_that_takes_a_free_robot_collides_only_with_plans_for_that_robot() {
    let n = Net::fleet().await;
    // Two Atlases free: the first plan takes atlas-1, the second was endorsed for it too.
    let results = one_block(&n, 2, agreeing).await;
    let lost = conflicts(&results);
    assert_eq!(lost.len(), 1, "{lost:?}");
    assert!(lost[0].contains("planner/robot~Atlas"), "{lost:?}");
}

#[tokio::test]
async fn a_fold_collides_with_no_round_weighing_with_the_latest_snapshot() {
    let n = Net::fleet().await;
    n.planned(GT).await;
    n.planned(GT).await;
    n.fold().await;
    // Rounds of epoch 1, endorsed; the fold beginning epoch 2 ordered among them.
    let mut ids = Vec::new();
    for i in 0..4 {
        ids.push(intent(&n, &format!("job {i}")).await);
    }
    let mut endorsed = Vec::new();
    for id in &ids {
        let report = n.honest_report(id, &agreeing(0)).await.to_string();
        endorsed.push(
            n.net
                .endorse("oracle", &oracle_node(), "SubmitPlan", &[id, &report])
                .await,
        );
    }
    let fold = n
        .net
        .endorse("oracle", &oracle_node(), "FoldReputations", &["2"])
        .await;
    let mut results: Vec<TxResult> = Vec::new();
    let later = endorsed.split_off(2);
    results.extend(endorsed.into_iter().map(|e| n.net.commit(e)));
    results.push(n.net.commit(fold));
    results.extend(later.into_iter().map(|e| n.net.commit(e)));
    assert_eq!(conflicts(&results), Vec::<String>::new());
    // Epoch 2's snapshot holds the two rounds of epoch 0; the four of epoch 1 wait for epoch 3.
    assert_eq!(n.snapshot().await.1["gpt"].rounds, 2);
    n.fold().await;
    assert_eq!(n.snapshot().await.1["gpt"].rounds, 6);
}

#[tokio::test]
async fn a_round_weighing_with_a_snapshot_two_epochs_old_is_invalidated_not_lost() {
    let n = Net::fleet().await;
    let id = intent(&n, "late").await;
    let report = n.honest_report(&id, &agreeing(0)).await.to_string();
    let late = n
        .net
        .endorse("oracle", &oracle_node(), "SubmitPlan", &[&id, &report])
        .await;
    n.fold_all().await;
    let r = n.net.commit(late);
    assert_eq!(r.validation.code(), "MVCC_READ_CONFLICT", "{:?}", r.result);
    assert!(r.error().contains("reputationSnapshot~2"), "{}", r.error());
    // Built again, it weighs with the latest snapshot and commits.
    let report = n.honest_report(&id, &agreeing(0)).await.to_string();
    n.ok("oracle", &oracle_node(), "SubmitPlan", &[&id, &report])
        .await;
    n.fold_all().await;
    assert_eq!(n.snapshot().await.1["gpt"].rounds, 1);
}

#[tokio::test]
async fn committee_finalizations_side_by_side_all_commit_in_one_block() {
    let n = committee("").await;
    let mut ids = Vec::new();
    for i in 0..8 {
        let id = intent(&n, &format!("committee job {i}")).await;
        n.commit_each(&id, 1..=4, TRUTH).await;
        n.reveal_each(&id, 1..=4, TRUTH).await;
        ids.push(id);
    }
    // The first two take both Atlases, so the others' plans wait in the Atlas queue.
    for id in ids.drain(..2) {
        n.finalize(&id, 1).await;
    }
    n.refused(
        "oracle",
        &node(1),
        "FinalizePlan",
        &[&ids[0], "latest"],
        "reputationEpoch \"latest\" is not an epoch number",
    )
    .await;
    let epoch = n.snapshot().await.0.to_string();
    let mut endorsed = Vec::new();
    for id in &ids {
        endorsed.push(
            n.net
                .endorse("oracle", &node(1), "FinalizePlan", &[id, &epoch])
                .await,
        );
    }
    let results: Vec<TxResult> = endorsed.into_iter().map(|e| n.net.commit(e)).collect();
    assert_eq!(conflicts(&results), Vec::<String>::new());
    let stored = n.request(&ids[5]).await;
    assert_eq!(stored["status"], "PLANNED");
    assert_eq!(stored["report"]["reputationEpoch"], 0);
    assert_eq!(stored["report"]["submitted"]["reputationEpoch"], 0);
}

/// Each round: which providers answer the ground truth, the others [`OTHER`].
fn answers_of(right: [bool; 4]) -> Vec<(&'static str, Option<&'static str>)> {
    PROVIDERS
        .iter()
        .zip(right)
        .map(|(p, r)| (*p, Some(if r { GT } else { OTHER })))
        .collect()
}

/// The reputations of `rounds`' row sums recorded one round after another.
fn sequential(rounds: &[serde_json::Value]) -> BTreeMap<String, Reputation> {
    let mut reps: BTreeMap<String, Reputation> = BTreeMap::new();
    for scores in rounds {
        for s in scores.as_array().unwrap() {
            let rep = reps
                .entry(s["provider"].as_str().unwrap().to_string())
                .or_default();
            *rep = rep.record(Hundredths(s["rowSum"].as_u64().unwrap()));
        }
    }
    reps
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Blocks of concurrent rounds with folds between them, in any arrangement: once every
    /// round is folded the snapshot is the sequential replay of every committed round's scores,
    /// and `GetReputations` showed the same all along.
    #[test]
    fn folded_reputations_are_the_rounds_one_after_another(
        blocks in prop::collection::vec(
            (prop::collection::vec(any::<[bool; 4]>(), 1..5), 0usize..3), 1..6)
    ) {
        let runtime = tokio::runtime::Builder::new_current_thread().build().unwrap();
        runtime.block_on(async {
            let n = Net::fleet().await;
            for (rounds, folds) in &blocks {
                let results = one_block(&n, rounds.len(), |i| answers_of(rounds[i])).await;
                for r in &results {
                    prop_assert!(r.validation == Validation::Valid || r.error().contains("planner/robot"),
                        "{:?}", r.result);
                }
                for _ in 0..*folds {
                    n.fold().await;
                }
            }
            let live = n.reputations().await;
            n.fold_all().await;
            let planned = n.query("oracle", "ListRequests", &["PLANNED", "100", ""]).await;
            let mut scores = Vec::new();
            for item in planned["items"].as_array().unwrap() {
                let id = item["id"].as_str().unwrap();
                scores.push(n.request(id).await["report"]["verified"]["scores"].clone());
            }
            let replayed = sequential(&scores);
            prop_assert_eq!(&n.snapshot().await.1, &replayed);
            prop_assert_eq!(&live, &replayed);
            Ok(())
        })?;
    }
}

//! The reputations' epochs in memory: the epoch length, the fold and what it records, the
//! snapshot a report may weigh with, and their refusals.

mod common;

use common::{all_answer, caller, oracle_admin, oracle_node, user, Net};

const GT: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";

#[tokio::test]
async fn the_oracle_admin_sets_the_epoch_length_and_nobody_else() {
    let n = Net::fleet().await;
    let epoch = n.query("oracle", "GetReputationEpoch", &[]).await;
    assert_eq!(epoch["epochRounds"], 10, "the default");
    let set = n
        .ok("oracle", &oracle_admin(), "SetReputationEpoch", &["100"])
        .await;
    assert_eq!(set.json()["epochRounds"], 100);
    assert_eq!(
        n.query("oracle", "GetReputationEpoch", &[]).await["epochRounds"],
        100
    );
    n.refused(
        "oracle",
        &oracle_node(),
        "SetReputationEpoch",
        &["5"],
        "only an admin of OracleMSP may set the reputation epoch",
    )
    .await;
    for bad in ["0", "100001", "ten"] {
        n.refused(
            "oracle",
            &oracle_admin(),
            "SetReputationEpoch",
            &[bad],
            "is not an epoch length: give 1 to 100000, or empty for the default 10",
        )
        .await;
    }
    n.ok("oracle", &oracle_admin(), "SetReputationEpoch", &[""])
        .await;
    assert_eq!(
        n.query("oracle", "GetReputationEpoch", &[]).await["epochRounds"],
        10
    );
}

#[tokio::test]
async fn a_fold_begins_the_next_epoch_with_the_rounds_of_the_one_before_the_latest() {
    let n = Net::fleet().await;
    let (a, _) = n.planned(GT).await;
    let (b, _) = n.planned(GT).await;
    let epoch = n.query("oracle", "GetReputationEpoch", &[]).await;
    assert_eq!(
        (epoch["epoch"].as_u64(), epoch["rounds"].as_u64()),
        (Some(0), Some(2))
    );
    assert_eq!(
        epoch["standings"][0]["rounds"], 0,
        "weighed with the initial values"
    );

    // Epoch 1 holds nothing yet: its snapshot folds the rounds of epoch -1, none.
    let first = n.fold().await.json();
    assert_eq!(first["epoch"], 1);
    assert!(first.get("foldedEpoch").is_none());
    assert_eq!(first["foldedRounds"], serde_json::json!([]));
    assert_eq!(first["foldedBy"], "oracle-1@OracleMSP");
    let (c, _) = n.planned(GT).await;

    let second = n.fold().await.json();
    assert_eq!(second["foldedEpoch"], 0);
    let mut folded: Vec<&str> = second["foldedRounds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    folded.sort();
    let mut expected = [a.as_str(), b.as_str()];
    expected.sort();
    assert_eq!(folded, expected);
    assert_eq!(second["reputations"]["gpt"]["rounds"], 2);
    // c, of epoch 1, is counted by GetReputations but not yet in a snapshot.
    assert_eq!(n.reputations().await["gpt"].rounds, 3);
    assert_eq!(n.snapshot().await.1["gpt"].rounds, 2);
    let stored = n.request(&c).await;
    assert_eq!(stored["report"]["reputationEpoch"], 1);
}

#[tokio::test]
async fn folds_are_refused_out_of_turn_and_to_strangers() {
    let n = Net::fleet().await;
    n.refused(
        "oracle",
        &user(),
        "FoldReputations",
        &["1"],
        "only an oracle of OracleMSP may fold the reputations",
    )
    .await;
    let stranger = caller("OracleMSP", "oracle-9", Some("oracle"), None);
    n.refuses(
        "oracle",
        "FoldReputations",
        &[
            (
                &stranger,
                &["1"],
                "oracle identity oracle-9@OracleMSP is not registered",
            ),
            (
                &oracle_node(),
                &["next"],
                "epoch \"next\" is not an epoch number",
            ),
            (
                &oracle_node(),
                &["2"],
                "epoch 2 cannot begin before epoch 1: fold that one first",
            ),
        ],
    )
    .await;
    n.fold().await;
    n.refused(
        "oracle",
        &oracle_node(),
        "FoldReputations",
        &["1"],
        "epoch 1 has begun already (the latest is 1): another node folded; nothing to do",
    )
    .await;
}

#[tokio::test]
async fn a_report_weighs_with_the_latest_snapshot_or_the_one_before_it() {
    let n = Net::fleet().await;
    let answers = all_answer(GT);
    let id = n.intent("weigh me").await;
    let mut report = n.honest_report(&id, &answers).await;
    report["reputationEpoch"] = 3.into();
    n.plan_refused(
        &id,
        &report,
        "the report weighs with the reputations of epoch 3, which has not begun",
    )
    .await;
    report["reputationEpoch"] = 0.into();
    n.fold().await;
    // One behind the latest: accepted.
    let one_behind = n
        .net
        .endorse(
            "oracle",
            &oracle_node(),
            "SubmitPlan",
            &[&id, &report.to_string()],
        )
        .await;
    assert!(one_behind.result().is_ok(), "{:?}", one_behind.result());
    n.fold().await;
    n.plan_refused(
        &id,
        &report,
        "the report weighs with the reputations of epoch 0, but epochs 1 and 2 have begun since",
    )
    .await;
    // Without an epoch the report weighs with the latest, and the stored report says which.
    report.as_object_mut().unwrap().remove("reputationEpoch");
    n.submit_plan(&id, &report).await;
    assert_eq!(n.request(&id).await["report"]["reputationEpoch"], 2);
}

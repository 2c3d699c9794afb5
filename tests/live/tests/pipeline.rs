//! The whole pipeline on the real network, as separate processes: stand-in LLM providers (three
//! benign, one adversarial), the oracle daemon as oracle1 of OracleMSP, one robot DApp per robot
//! of the fleet. A request that waited before the daemon started and requests submitted to an
//! idle pipeline are planned with their ground truth and executed step by step to the end, while
//! the daemon is killed -9 and restarted.

use skillchain_api::time::Timestamp;
use skillchain_live::pipeline::{
    finished_job, history_statuses, reputations, request, submit, tasks, Pipeline, PROVIDERS,
};
use skillchain_live::LiveNetwork;
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn thirty_intents_are_planned_once_and_executed_though_the_daemon_is_killed() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let user = net.client("users", "user1").await;
    let work = tasks(30);
    // Submitted before any oracle runs: the daemon's start-up sweep must find it.
    let mut ids = vec![submit(&user, &work[0].0).await];
    let mut pipeline = Pipeline::start(&net, &[]).await;
    // The rest arrive once everything has run on an idle network for a while; the daemon is
    // killed (-9) after every fifth, wherever it is, and started again.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let mut kills = 0;
    for (n, (intent, _)) in work.iter().enumerate().skip(1) {
        ids.push(submit(&user, intent).await);
        if n % 5 == 0 {
            tokio::time::sleep(Duration::from_millis(40 * n as u64 % 300)).await;
            pipeline.daemons[0].kill();
            kills += 1;
            pipeline.start_daemons();
        }
    }
    assert!(kills >= 5, "{kills} kills");

    for (id, (intent, truth)) in ids.iter().zip(&work) {
        let job = finished_job(&user, id, Duration::from_secs(240), &pipeline.logs()).await;
        let request = request(&user, id).await;
        assert_eq!(request["status"], "PLANNED", "{intent}");
        assert_eq!(
            request["plan"],
            truth.as_str(),
            "{intent}: the committed plan"
        );
        assert_ne!(request["winner"], "mistral", "{intent}: the adversary won");
        // Planned exactly once, the changes in commit order.
        let (statuses, history) = history_statuses(&user, id).await;
        assert_eq!(statuses, ["PENDING", "PLANNED"], "{intent}: {history}");
        assert_eq!(history[0]["txId"], request["id"]);
        assert_eq!(history[1]["txId"], request["plannedTxId"]);
        let steps = job["steps"].as_array().unwrap();
        assert_eq!(steps.len(), truth.split(';').count(), "{job}");
        let mut last_done = Timestamp::new(0, 0);
        for (i, step) in steps.iter().enumerate() {
            assert_eq!(step["index"], i, "{job}");
            assert_eq!(step["status"], "COMPLETED", "{job}");
            let robot = step["robotId"].as_str().unwrap();
            let robot_type = step["robotType"].as_str().unwrap().to_lowercase();
            assert!(
                robot.starts_with(&robot_type),
                "step {i} of {robot_type} done by {robot}"
            );
            assert_eq!(
                step["attempts"].as_array().unwrap().len(),
                1,
                "a step repeated: {job}"
            );
            let done: Timestamp = serde_json::from_value(step["completedAt"].clone()).unwrap();
            assert!(done >= last_done, "steps out of order: {job}");
            last_done = done;
        }
    }
    let reputations = reputations(&user).await;
    let value = |p: &str| reputations[p];
    for (benign, _, _) in &PROVIDERS[..3] {
        assert!(value("mistral") < value(benign), "{reputations:?}");
    }
    pipeline.stop();
}

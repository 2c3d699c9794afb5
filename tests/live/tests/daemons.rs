//! Four oracle daemons on one channel (oracle1 … oracle4 of OracleMSP, each with its own
//! checkpoint and all four providers), and their peer stopped for 20 s under them.

use skillchain_api::oracle;
use skillchain_api::ORACLE_CHAINCODE;
use skillchain_live::pipeline::{
    finished_job, history_statuses, json, submit, tasks, Pipeline, Setup,
};
use skillchain_live::LiveNetwork;
use std::time::{Duration, Instant};

const ORACLES: [&str; 4] = ["oracle1", "oracle2", "oracle3", "oracle4"];
const LIMIT: Duration = Duration::from_secs(180);

/// How many committed changes of request `id` made it PLANNED.
async fn times_planned(client: &skillchain_client::FabricClient, id: &str) -> usize {
    let (statuses, _) = history_statuses(client, id).await;
    statuses.iter().filter(|s| *s == "PLANNED").count()
}

#[tokio::test]
async fn four_daemons_plan_each_request_once_also_across_a_20_s_outage_of_their_peer() {
    let net = LiveNetwork::get();
    // One provider registered for each oracle identity, in report mode: every daemon may
    // submit, and each reports all four providers.
    Pipeline::register_providers_for(&net, &ORACLES).await;
    let setup = Setup {
        oracles: ORACLES.to_vec(),
        ..Setup::default()
    };
    let mut pipeline = Pipeline::start_with(&net, setup).await;
    let user = net.client("users", "user1").await;
    let work = tasks(12);
    let mut ids = Vec::new();
    for (intent, _) in &work[..4] {
        ids.push(submit(&user, intent).await);
    }
    for id in &ids {
        finished_job(&user, id, LIMIT, &pipeline.logs()).await;
    }

    // Intents whose rounds are under way when the peer every daemon and robot talks to stops.
    for (intent, _) in &work[4..8] {
        ids.push(submit(&user, intent).await);
    }
    net.network_sh(&["stop", "peer0.fleet"]);
    let stopped = Instant::now();
    tokio::time::sleep(Duration::from_secs(20)).await;
    net.network_sh(&["start", "peer0.fleet"]);
    eprintln!("peer0.fleet was down {:?}", stopped.elapsed());
    // The peer takes a moment to serve endorsements again (both peers endorse every write).
    for (intent, _) in &work[8..] {
        let started = Instant::now();
        let id = loop {
            match user
                .submit(ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &[intent.as_str()])
                .await
            {
                Ok(payload) => break json(&payload)["id"].as_str().unwrap().to_string(),
                Err(e) if started.elapsed() < Duration::from_secs(60) => {
                    eprintln!("SubmitIntent after the restart: {e}; again");
                    tokio::time::sleep(Duration::from_millis(500)).await;
                }
                Err(e) => panic!("SubmitIntent never worked after the restart: {e}"),
            }
        };
        ids.push(id);
    }

    for (id, (intent, truth)) in ids.iter().zip(&work) {
        let job = finished_job(&user, id, LIMIT, &pipeline.logs()).await;
        assert_eq!(job["plan"], truth.as_str(), "{intent}");
        assert_eq!(times_planned(&user, id).await, 1, "{intent}: planned twice");
    }
    let logs = pipeline.logs();
    // Every request above was planned exactly once (its history). In the logs, each request
    // planned away from the outage has exactly one "plan committed"; one in flight when the peer
    // stopped has at most one: a SubmitPlan whose commit the stopped peer could not confirm is
    // sent again and then finds its request PLANNED — by that first, unconfirmed attempt.
    // (The start-up sweep also plans what earlier tests left PENDING: count ours only.)
    for (n, id) in ids.iter().enumerate() {
        let committed = logs
            .lines()
            .filter(|l| l.contains("plan committed") && l.contains(id.as_str()))
            .count();
        let during_the_outage = (4..8).contains(&n);
        assert!(
            committed == 1 || (during_the_outage && committed == 0),
            "request {n} ({id}): {committed} \"plan committed\" lines"
        );
    }
    assert!(
        logs.contains("reconnecting") || logs.contains("cannot open the event stream"),
        "no daemon noticed the outage:\n{logs}"
    );
    pipeline.stop();
}

//! Orderers cut off between hosts while intents are planned and executed (`network.sh up --hosts
//! --links toxiproxy --orderers 3`, Raft, or `--bft`, four SmartBFT orderers on four hosts; then
//! `cargo test -p skillchain-live --test orderer_cut -- --include-ignored`):
//! - one orderer that does not lead is cut for 30 s, and an intent submitted meanwhile is planned
//!   and executed to the end within them: the others are a quorum (Raft: 2 of 3; SmartBFT: 3 of
//!   4, f = 1) and liveness holds;
//! - 10 s after its heal the leader is cut: the others elect another (Raft) or change the view
//!   (SmartBFT), `network.sh leader` names another, and the time from the cut to the next commit
//!   is measured and printed, with what the orderers logged of it.
//!
//! Then every intent is planned once and each of its steps done once, a new intent goes through
//! after the heal, and the peers end with the same ledger (height and last block hash). tests/run
//! runs it in both its runs on hosts (ignored on loopback, which has no host to cut).

use skillchain_api::oracle;
use skillchain_api::ORACLE_CHAINCODE;
use skillchain_client::{CallError, ErrorKind, FabricClient};
use skillchain_live::pipeline::{
    executed_once, finished_job, json, same_ledger, submit, tasks, Pipeline,
};
use skillchain_live::LiveNetwork;
use std::time::{Duration, Instant};

const CUT: Duration = Duration::from_secs(30);

/// The orderer that leads consensus and its host, once one says so (within `limit`).
async fn leader(net: &LiveNetwork, limit: Duration) -> (String, String) {
    let started = Instant::now();
    loop {
        let answer = net.try_network_sh(&["leader"]).expect("network.sh leader");
        if let Some((node, host)) = answer.trim().split_once(' ') {
            return (node.to_string(), host.to_string());
        }
        assert!(
            started.elapsed() < limit,
            "no orderer says it leads after {limit:?}"
        );
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
}

/// The running orderers and their hosts, as `network.sh status` lists them.
fn orderers(net: &LiveNetwork) -> Vec<(String, String)> {
    let status = net.try_network_sh(&["status"]).expect("network.sh status");
    status
        .lines()
        .filter_map(|line| {
            let fields: Vec<&str> = line.split_whitespace().collect();
            match fields.as_slice() {
                [node, "orderer", "running", .., address] => {
                    let host = address.rsplit_once(':').map_or(*address, |(h, _)| h);
                    Some((node.to_string(), host.to_string()))
                }
                _ => None,
            }
        })
        .collect()
}

/// SubmitIntent as `user` until one commits: how long that took.
async fn first_commit(user: &FabricClient, intent: &str, limit: Duration) -> (String, Duration) {
    let started = Instant::now();
    loop {
        match user
            .submit(ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &[intent])
            .await
        {
            Ok(bytes) => {
                let id = json(&bytes)["id"].as_str().unwrap().to_string();
                return (id, started.elapsed());
            }
            // A conflict too: an attempt that timed out may still be ordered in the block of
            // its retry, and a requester's own SubmitIntents of one block collide (the quota
            // reads that requester's open requests).
            Err(
                CallError {
                    kind: ErrorKind::Transient,
                    text: e,
                    ..
                }
                | CallError {
                    kind: ErrorKind::Conflict,
                    text: e,
                    ..
                },
            ) => {
                assert!(
                    started.elapsed() < limit,
                    "nothing committed within {limit:?}: {e}"
                )
            }
            Err(e) => panic!("SubmitIntent refused: {e}"),
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network on hosts with Toxiproxy and 3+ orderers (network.sh up --hosts --links toxiproxy --orderers 3, or --bft)"]
async fn the_ordering_service_outlives_a_cut_orderer_and_recovers_from_a_cut_leader() {
    let net = LiveNetwork::get();
    net.host_of("orderer")
        .expect("this test needs a network on hosts with Toxiproxy: network.sh up --hosts --links toxiproxy");
    let all = orderers(&net);
    assert!(
        all.len() >= 3,
        "one orderer cut off must leave a quorum: this test needs 3+ orderers (network.sh up --orderers 3, or --bft), not {all:?}"
    );
    let consensus = net.consensus();
    Pipeline::register_providers(&net).await;
    let mut pipeline = Pipeline::start(&net, &[]).await;
    let user = net.client("users", "user1").await;
    let fleet = net.client("fleet", "admin").await;
    let work = tasks(4);
    let mut ids = vec![submit(&user, &work[0].0).await];
    let (old_leader, leader_host) = leader(&net, Duration::from_secs(60)).await;
    println!(
        "{consensus}, {} orderers; leader: {old_leader} on {leader_host}",
        all.len()
    );

    // One orderer that does not lead: the others are a quorum and order on.
    let (follower, follower_host) = all
        .iter()
        .find(|(node, _)| *node != old_leader)
        .cloned()
        .unwrap();
    net.network_sh(&["link", &follower_host, "cut"]);
    let cut_at = Instant::now();
    let (id, took) = first_commit(&user, &work[1].0, CUT).await;
    println!("{follower} cut: SubmitIntent committed in {took:?}");
    finished_job(&fleet, &id, CUT, &pipeline.logs()).await;
    println!(
        "{follower} cut: its job executed to the end after {:?}",
        cut_at.elapsed()
    );
    ids.push(id);
    tokio::time::sleep(CUT.saturating_sub(cut_at.elapsed())).await;
    net.network_sh(&["link", &follower_host, "heal"]);
    // The healed orderer pulls the blocks it missed before the leader goes: the others left are
    // then a quorum at once.
    tokio::time::sleep(Duration::from_secs(10)).await;

    // The leader: the others elect another (Raft) or change the view (SmartBFT).
    net.network_sh(&["link", &leader_host, "cut"]);
    let (id, recovered) = first_commit(&user, &work[2].0, Duration::from_secs(180)).await;
    ids.push(id);
    let (new_leader, _) = leader(&net, Duration::from_secs(60)).await;
    assert_ne!(new_leader, old_leader, "the cut leader still leads");
    println!(
        "RECOVERY {consensus}: leader {old_leader} cut → the next commit {recovered:?} after the cut; {new_leader} leads"
    );
    // What the orderers that stayed say of the election or view change.
    for (node, _) in all.iter().filter(|(node, _)| *node != old_leader) {
        let log = net.log(node);
        let lines: Vec<&str> = log
            .lines()
            .filter(|l| l.contains("iew") || l.contains("eader"))
            .collect();
        for line in &lines[lines.len().saturating_sub(6)..] {
            println!("  {node}: {line}");
        }
    }
    tokio::time::sleep(CUT.saturating_sub(recovered)).await;
    net.network_sh(&["link", &leader_host, "heal"]);

    // (ids[i] is work[i]'s request.)
    ids.push(submit(&user, &work[ids.len()].0).await);
    executed_once(&fleet, &ids, &work, &pipeline.logs()).await;
    println!(
        "both peers hold the same ledger, height {}",
        same_ledger(&fleet, &user).await
    );
    pipeline.stop();
}

//! A partition between hosts (`network.sh up --hosts --links toxiproxy`, then `cargo test -p
//! skillchain-live --test partition -- --include-ignored`): the users' host, with its peer, is
//! cut off from every other host for 60 s while three intents are in flight. Its clients get a
//! clear error at once; the fleet's peer still answers reads (no write commits meanwhile: the
//! endorsement policy wants both peers). On heal the users' peer catches up: both peers hold the
//! same ledger (height and last block hash), every intent is planned once and executed to the
//! end with each step done once, and a new intent goes through.
//!
//! Run by tests/run in its run on hosts. It failed until the gateway's answer while a peer of
//! the endorsement policy is cut off ("no combination of peers can be derived which satisfy the
//! endorsement policy", FailedPrecondition) counted as transient: the daemon took it for a
//! refusal of SubmitPlan and dropped the request, the DApps for a refusal of CompleteTask and left
//! the step to expire.

use skillchain_api::{oracle, planner};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{CallError, ErrorKind, FabricClient};
use skillchain_live::pipeline::{
    executed_once, finished_job, same_ledger, submit, tasks, Pipeline,
};
use skillchain_live::{LiveNetwork, CHANNEL};
use std::time::{Duration, Instant};

const CUT: Duration = Duration::from_secs(60);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network on hosts with Toxiproxy (network.sh up --hosts --links toxiproxy)"]
async fn a_peer_cut_off_for_a_minute_catches_up_and_nothing_is_lost_or_doubled() {
    let net = LiveNetwork::get();
    let users_host = net
        .host_of("users")
        .expect("this test needs a network on hosts with Toxiproxy: network.sh up --hosts --links toxiproxy");
    Pipeline::register_providers(&net).await;
    let mut pipeline = Pipeline::start(&net, &[]).await;
    let user = net.client("users", "user1").await;
    let work = tasks(3);
    let mut ids = Vec::new();
    for (intent, _) in &work {
        ids.push(submit(&user, intent).await);
    }

    net.network_sh(&["link", &users_host, "cut"]);
    let cut_at = Instant::now();
    // The users' clients: their gateway peer is unreachable, and they hear so within seconds.
    let asked = Instant::now();
    let refused = tokio::time::timeout(
        Duration::from_secs(30),
        user.submit(
            ORACLE_CHAINCODE,
            oracle::SUBMIT_INTENT,
            &["Measure the plate"],
        ),
    )
    .await
    .expect("a submit to a cut-off peer hung for 30 s");
    match refused {
        Err(CallError {
            kind: ErrorKind::Transient,
            text: e,
            ..
        }) => {
            println!("user1 during the cut, after {:?}: {e}", asked.elapsed())
        }
        other => panic!("user1 submitted through a cut-off peer: {other:?}"),
    }
    // The fleet's peer still answers.
    let fleet = net.client("fleet", "admin").await;
    fleet
        .evaluate(PLANNER_CHAINCODE, planner::GET_CATALOG, &[])
        .await
        .expect("the fleet's peer answers reads during the cut");
    tokio::time::sleep(CUT.saturating_sub(cut_at.elapsed())).await;
    net.network_sh(&["link", &users_host, "heal"]);

    executed_once(&fleet, &ids, &work, &pipeline.logs()).await;
    let user = FabricClient::connect(&net.connection("users", "user2"), CHANNEL)
        .await
        .expect("user2 reaches the healed peer");
    let after = submit(&user, &work[0].0).await;
    finished_job(&user, &after, Duration::from_secs(120), &pipeline.logs()).await;
    // Both peers' ledgers: the same height once the last block reached both.
    println!(
        "both peers hold the same ledger, height {}",
        same_ledger(&fleet, &user).await
    );
    pipeline.stop();
}

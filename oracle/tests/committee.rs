//! Committee mode over the in-memory channel: four daemons, each the node of one provider, plan
//! SkillChain-RTD's intents from their own answers; one killed between commit and reveal
//! reveals its journaled answer after the restart.

mod common;

use common::{caller, config, model, network, request, stand_in, submit_intent, wait_until};
use skillchain_chaincode::memory::MemoryNetwork;
use skillchain_oracle::daemon::Daemon;
use skillchain_oracle::memory::MemoryLedger;
use skillchain_oracle::metrics::Metrics;
use skillchain_oracle::standin::StandInServer;
use std::path::Path;
use std::sync::Arc;
use tokio::sync::watch;
use tokio::task::JoinHandle;

const PROVIDERS: [&str; 4] = ["claude", "gemini", "gpt", "mistral"];

/// The paper's fleet with provider `PROVIDERS[i]` bound to node `oracle{i+1}`, in committee
/// mode with 5 s to commit and 5 s to reveal.
async fn committee_network() -> Arc<MemoryNetwork> {
    let net = network(&PROVIDERS).await;
    let admin = caller("OracleMSP", "oracle-admin", "admin");
    for (i, p) in PROVIDERS.iter().enumerate() {
        net.submit(
            "oracle",
            &admin,
            "RegisterOracle",
            &[&format!("oracle{}", i + 1), p, &model(p)],
        )
        .await
        .json();
    }
    net.submit(
        "oracle",
        &admin,
        "SetOracleMode",
        &["committee", "", "5", "5"],
    )
    .await
    .json();
    net
}

/// Node `oracle{i+1}`: a daemon configured with its own provider only.
fn start_node(
    net: &Arc<MemoryNetwork>,
    i: usize,
    server: &StandInServer,
    dir: &Path,
) -> (JoinHandle<std::io::Result<()>>, watch::Sender<bool>) {
    let id = format!("oracle{}", i + 1);
    let ledger = Arc::new(MemoryLedger::new(
        net.clone(),
        caller("OracleMSP", &id, "oracle"),
        "oracle",
        "planner",
    ));
    let config = config(
        &[(PROVIDERS[i], server.base_url())],
        &dir.join(format!("{id}.json")),
        "",
        "",
    );
    let daemon = Daemon::new(&config, ledger, Metrics::new()).unwrap();
    let (stop, shutdown) = watch::channel(false);
    (
        tokio::spawn(async move { daemon.run(shutdown).await }),
        stop,
    )
}

#[tokio::test]
async fn four_nodes_plan_from_their_own_answers_and_a_node_killed_after_committing_reveals_after_its_restart(
) {
    let net = committee_network().await;
    let mut servers = Vec::new();
    for name in PROVIDERS {
        let persona = if name == "mistral" {
            "adversarial"
        } else {
            "benign:error=0"
        };
        servers.push(stand_in(persona, name, |o| o.latency_ms = 5).await);
    }
    let dir = tempfile::tempdir().unwrap();
    let mut nodes: Vec<_> = (0..4)
        .map(|i| start_node(&net, i, &servers[i], dir.path()))
        .collect();
    let intents: Vec<(String, String)> = common::intents().into_iter().take(6).collect();
    let mut ids = Vec::new();
    for (intent, _) in &intents {
        ids.push(submit_intent(&net, intent).await);
    }
    let all_planned = async || {
        for id in &ids {
            if request(&net, id).await["status"] != "PLANNED" {
                return false;
            }
        }
        true
    };
    assert!(wait_until(60, all_planned).await);
    for ((_, truth), id) in intents.iter().zip(&ids) {
        let r = request(&net, id).await;
        assert_eq!(r["plan"], truth.as_str(), "{r}");
        assert_eq!(r["reveals"].as_array().unwrap().len(), 4, "{r}");
    }

    // gpt's node alone commits (the phase stays open for the others), is killed, and after the
    // restart with the others reveals the answer it journaled: asked anew, its stand-in would
    // answer with a fresh salt that no longer matches the commitment.
    for (task, _) in nodes.drain(..) {
        task.abort();
        let _ = task.await;
    }
    let (gpt, _gpt_stop) = start_node(&net, 2, &servers[2], dir.path());
    let id = submit_intent(&net, &intents[0].0).await;
    let committed = async || {
        request(&net, &id).await["commitments"]
            .as_array()
            .is_some_and(|c| c.len() == 1 && c[0]["provider"] == "gpt")
    };
    assert!(wait_until(4, committed).await);
    gpt.abort();
    let _ = gpt.await;
    nodes = (0..4)
        .map(|i| start_node(&net, i, &servers[i], dir.path()))
        .collect();
    let planned = async || request(&net, &id).await["status"] == "PLANNED";
    assert!(wait_until(60, planned).await);
    let r = request(&net, &id).await;
    assert_eq!(r["reveals"].as_array().unwrap().len(), 4, "{r}");
    assert_eq!(r["plan"], intents[0].1.as_str());
    for (task, _) in nodes {
        task.abort();
    }
    for s in servers {
        s.stop().await;
    }
}

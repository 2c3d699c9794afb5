//! Robots that speak VDA 5050, on the live network: every robot's DApp runs `--executor vda5050`
//! against a vda-5050-lib virtual vehicle of its own (Siemens' `AgvController` with a
//! `VirtualAgvAdapter`, the work cells' actions added by `tests/vda5050/vehicle.js`) through
//! Mosquitto with a password file and per-vehicle ACL. SkillChain-RTD intents are planned by the
//! oracle and driven by the vehicles to COMPLETED, every step with the node it was grounded to;
//! every order and instant action SkillChain published validates against the VDA 5050 2.0
//! schemas; bad input from the field (malformed, oversized, a state for an order nobody sent, a
//! vehicle writing on another vehicle's topics) is ignored and logged, and no step is repeated.
//! It prints the protocol's share of a step (DApp start of the step → the vehicle reports the
//! order, p50/p95) and the messages per step.

use skillchain_live::pipeline::{finished_job, submit, tasks, Pipeline, Setup};
use skillchain_live::vda5050::{percentile, Fleet};
use skillchain_live::LiveNetwork;
use std::time::Duration;

/// How many SkillChain-RTD intents (default all 30; `SKILLCHAIN_VDA_INTENTS` for fewer).
fn intents() -> usize {
    std::env::var("SKILLCHAIN_VDA_INTENTS")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(30)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn intents_are_driven_to_completion_by_virtual_vda5050_vehicles() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let fleet = Fleet::start(&[]);
    let setup = Setup {
        robot_args_of: fleet.all_dapp_args(),
        ..Setup::default()
    };
    let mut pipeline = Pipeline::start_with(&net, setup).await;
    let user = net.client("users", "user1").await;
    let work = tasks(intents());
    let logs = || format!("{}\n{}", pipeline.logs(), fleet.logs());

    let first = submit(&user, &work[0].0).await;
    finished_job(&user, &first, Duration::from_secs(120), &logs()).await;
    // Bad input from the field, now that atlas-1 has been on SkillChain's orders.
    inject_bad_input(&fleet);

    let mut ids = vec![first];
    for (intent, _) in &work[1..] {
        ids.push(submit(&user, intent).await);
    }
    let mut steps = 0;
    let mut accepted_ms = Vec::new();
    let mut duration_ms = Vec::new();
    for (id, (intent, truth)) in ids.iter().zip(&work) {
        let job = finished_job(&user, id, Duration::from_secs(300), &logs()).await;
        let plan: Vec<&str> = truth.split(';').collect();
        for (i, step) in job["steps"].as_array().unwrap().iter().enumerate() {
            assert_eq!(step["status"], "COMPLETED", "{intent}: {job}");
            assert_eq!(
                step["attempts"].as_array().unwrap().len(),
                1,
                "a step repeated: {job}"
            );
            let (accepted, duration) = driven_step(intent, i, step, plan[i]);
            accepted_ms.push(accepted);
            duration_ms.push(duration);
            steps += 1;
        }
    }

    let published = fleet.published();
    let invalid: Vec<_> = published.iter().filter(|m| m["valid"] != true).collect();
    assert!(
        invalid.is_empty(),
        "published messages that break the 2.0 schemas: {invalid:?}"
    );
    assert_eq!(
        orders_each_once(&published, &ids),
        steps,
        "one order per step"
    );
    let atlas1 = pipeline
        .robots
        .iter()
        .find(|r| r.name == "atlas-1")
        .unwrap()
        .log_text();
    for why in [
        "not a VDA 5050 state message",
        "more than the 65536 bytes",
        "an orderId this DApp never sent",
    ] {
        assert!(
            atlas1.contains(why),
            "atlas-1's DApp did not log ignoring a message ({why})"
        );
    }
    println!(
        "vda5050: {} intents, {steps} steps; step start → order on the vehicle p50 {} ms, p95 {} ms; step p50 {} ms, p95 {} ms; {:.2} messages published per step",
        work.len(),
        percentile(&accepted_ms, 50),
        percentile(&accepted_ms, 95),
        percentile(&duration_ms, 50),
        percentile(&duration_ms, 95),
        published.len() as f64 / steps as f64,
    );
    pipeline.stop();
}

/// Bad input from the field on atlas-1's credentials: malformed, oversized, a state for an order
/// nobody sent, and a state on atlas-2's topic.
fn inject_bad_input(fleet: &Fleet) {
    let state_topic = "uagv/v2/SkillChain/atlas-1/state";
    let forged = r#"{"headerId":1,"timestamp":"2026-12-17T08:00:00Z","version":"2.0.0","manufacturer":"SkillChain","serialNumber":"atlas-1","orderId":"forged:0:1","orderUpdateId":0,"lastNodeId":"delivery","lastNodeSequenceId":0,"driving":false,"nodeStates":[],"edgeStates":[],"actionStates":[],"errors":[],"operatingMode":"AUTOMATIC","batteryState":{"batteryCharge":90,"charging":false},"safetyState":{"eStop":"NONE","fieldViolation":false}}"#;
    fleet.inject("atlas-1", state_topic, "{\"orderId\": ");
    fleet.inject("atlas-1", state_topic, &" ".repeat(100_000));
    fleet.inject("atlas-1", state_topic, forged);
    // atlas-1's credentials do not let it speak for atlas-2: the broker drops it.
    fleet.inject(
        "atlas-1",
        "uagv/v2/SkillChain/atlas-2/state",
        &forged.replace("atlas-1", "atlas-2"),
    );
}

/// Step `i` of `intent`'s job, `planned` in its plan, as a VDA 5050 vehicle drove it: grounded
/// to a node, on its robot's vehicle, with the action the skill maps to. Returns how long the
/// vehicle took to accept the order and the step took, in ms.
fn driven_step(intent: &str, i: usize, step: &serde_json::Value, planned: &str) -> (u64, u64) {
    let result = &step["result"];
    assert_eq!(
        result["executor"], "vda5050",
        "{intent}: step {i}: {result}"
    );
    assert!(
        result["node"].is_string(),
        "{intent}: step {i} names no node: {result}"
    );
    assert_eq!(
        result["lastNodeId"], result["node"],
        "{intent}: step {i}: {result}"
    );
    let robot = step["robotId"].as_str().unwrap();
    assert_eq!(result["vehicle"], format!("SkillChain/{robot}"), "{result}");
    if planned.ends_with(":Grasp") {
        assert_eq!(result["actionType"], "pick", "{result}");
    }
    if planned.ends_with(":Deposit") {
        assert_eq!(result["actionType"], "drop", "{result}");
    }
    (
        result["acceptedAfterMs"].as_u64().unwrap(),
        result["durationMs"].as_u64().unwrap(),
    )
}

/// How many orders of the jobs `ids` were `published`, each asserted to be published once.
fn orders_each_once(published: &[serde_json::Value], ids: &[String]) -> usize {
    // Only this test's jobs (network.sh's own check leaves an intent that is run too).
    let ours = |m: &&serde_json::Value| {
        let order_id = m["message"]["orderId"].as_str().unwrap_or_default();
        ids.iter().any(|id| order_id.starts_with(&format!("{id}:")))
    };
    let orders: Vec<&serde_json::Value> = published
        .iter()
        .filter(|m| m["topic"].as_str().unwrap().ends_with("/order"))
        .filter(ours)
        .collect();
    let mut by_id = std::collections::BTreeMap::<&str, Vec<&serde_json::Value>>::new();
    for o in &orders {
        by_id
            .entry(o["message"]["orderId"].as_str().unwrap())
            .or_default()
            .push(&o["message"]);
    }
    let twice: Vec<_> = by_id.iter().filter(|(_, sent)| sent.len() > 1).collect();
    assert!(
        twice.is_empty(),
        "orders published more than once: {twice:?}"
    );
    orders.len()
}

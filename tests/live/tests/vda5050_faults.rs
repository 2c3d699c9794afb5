//! Faults of VDA 5050 robots on the live network, with vda-5050-lib virtual vehicles through
//! Mosquitto (atlas-1's vehicle drives in real time, so a step of it lasts seconds):
//! - atlas-1's DApp killed -9 mid-order and restarted: it follows the order on the vehicle, never
//!   sends it again, and the step completes once;
//! - atlas-1's vehicle process killed mid-step (its MQTT last will says CONNECTIONBROKEN): the
//!   step fails on atlas-1, atlas-1 goes out of service, the step goes to atlas-2 and the job
//!   completes; the vehicle started again is ONLINE and atlas-1 is back in service;
//! - Mosquitto stopped and started again mid-step: the DApps and the vehicles reconnect, the job
//!   completes with every step once and no order published twice;
//! - a work cell's action that FAILS on the vehicle: FailTask with the vehicle's error, and the
//!   planner's retry rule (no other Vulcan) fails the job saying so;
//! - a vehicle whose factsheet lacks a skill's action (vulcan-1 without Paint): its DApp refuses
//!   to start, naming the skill.

use serde_json::Value;
use skillchain_api::planner;
use skillchain_client::FabricClient;
use skillchain_live::pipeline::{finished_job, json, submit, tasks, Pipeline, Setup};
use skillchain_live::vda5050::Fleet;
use skillchain_live::LiveNetwork;
use std::time::{Duration, Instant};

const GRACE: &str = "2s";

/// Waits until `check` holds of `what`'s JSON, or panics with `logs`.
async fn until(
    client: &FabricClient,
    function: &str,
    arg: &str,
    logs: &dyn Fn() -> String,
    check: impl Fn(&Value) -> bool,
) -> Value {
    let started = Instant::now();
    loop {
        if let Ok(bytes) = client.evaluate("planner", function, &[arg]).await {
            let value = json(&bytes);
            if check(&value) {
                return value;
            }
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "{function}({arg}) never got there\n{}",
            logs()
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The index of the step of `job` that `robot` (any robot: None) holds, once it holds one and
/// its order is out.
async fn on_an_order(
    user: &FabricClient,
    fleet: &Fleet,
    id: &str,
    robot: Option<&str>,
    logs: &dyn Fn() -> String,
) -> usize {
    let job = until(user, planner::GET_JOB, id, logs, |job| {
        let current = &job["steps"][job["currentStep"].as_u64().unwrap_or(0) as usize];
        robot.is_none_or(|r| current["robotId"] == r) && current["status"] == "ASSIGNED"
    })
    .await;
    let index = job["currentStep"].as_u64().unwrap() as usize;
    let order_id = format!("{id}:{index}:1");
    let started = Instant::now();
    while !fleet
        .published()
        .iter()
        .any(|m| m["message"]["orderId"] == order_id.as_str())
    {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "order {order_id} never went out\n{}",
            logs()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    index
}

fn all_logs(pipeline: &Pipeline, fleet: &Fleet) -> String {
    format!("{}\n{}", pipeline.logs(), fleet.logs())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn vda5050_robots_survive_restarts_lost_vehicles_and_failing_actions() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let mut fleet = Fleet::start(&[
        ("atlas-1", &["--time-lapse", "1"]),
        ("vulcan-1", &["--fail", "Join,Cut,Paint"]),
    ]);
    let grace = ["--vehicle-reconnect-grace", GRACE]
        .map(String::from)
        .to_vec();
    let setup = Setup {
        robot_args: grace.clone(),
        robot_args_of: fleet.all_dapp_args(),
        ..Setup::default()
    };
    let mut pipeline = Pipeline::start_with(&net, setup).await;
    let user = net.client("users", "user1").await;
    let work = tasks(5);
    let (scan_and_move, measure_and_move, cut) = (&work[1].0, &work[4].0, &work[0].0);

    // 1. The DApp killed -9 mid-order, and started again.
    let id = submit(&user, scan_and_move).await;
    let index = on_an_order(&user, &fleet, &id, Some("atlas-1"), &|| {
        all_logs(&pipeline, &fleet)
    })
    .await;
    let atlas1 = 0;
    assert_eq!(pipeline.robots[atlas1].name, "atlas-1");
    pipeline.robots[atlas1].kill();
    let mut args = grace.clone();
    args.extend(fleet.dapp_args("atlas-1"));
    pipeline.robots[atlas1] = pipeline.robot(&net, "atlas-1", &args);
    let job = finished_job(
        &user,
        &id,
        Duration::from_secs(180),
        &all_logs(&pipeline, &fleet),
    )
    .await;
    let step = &job["steps"][index];
    assert_eq!(step["attempts"].as_array().unwrap().len(), 1, "{job}");
    assert_eq!(step["result"]["resumed"], true, "{step}");
    assert_eq!(
        step["result"]["orderSent"], false,
        "the restarted DApp sent the order again: {step}"
    );
    let order_id = format!("{id}:{index}:1");
    let sent = fleet
        .published()
        .iter()
        .filter(|m| m["message"]["orderId"] == order_id.as_str())
        .count();
    assert_eq!(sent, 1, "order {order_id} was published {sent} times");

    // 2. The vehicle's process killed mid-step: CONNECTIONBROKEN.
    let id = submit(&user, measure_and_move).await;
    let index = on_an_order(&user, &fleet, &id, Some("atlas-1"), &|| {
        all_logs(&pipeline, &fleet)
    })
    .await;
    fleet.vehicles.get_mut("atlas-1").unwrap().kill();
    let job = finished_job(
        &user,
        &id,
        Duration::from_secs(180),
        &all_logs(&pipeline, &fleet),
    )
    .await;
    let attempts = job["steps"][index]["attempts"].as_array().unwrap().clone();
    assert_eq!(attempts.len(), 2, "{job}");
    assert_eq!(attempts[0]["robotId"], "atlas-1");
    assert_eq!(attempts[0]["outcome"], "FAILED");
    let reason = attempts[0]["reason"].as_str().unwrap();
    assert!(reason.contains("CONNECTIONBROKEN"), "{reason}");
    assert_eq!(attempts[1]["robotId"], "atlas-2");
    assert_eq!(attempts[1]["outcome"], "COMPLETED");
    let out = until(
        &user,
        planner::GET_ROBOT,
        "atlas-1",
        &|| all_logs(&pipeline, &fleet),
        |r| r["available"] == false,
    )
    .await;
    assert!(out["unavailableReason"].is_string(), "{out}");
    fleet.start_vehicle("atlas-1", &[]);
    until(
        &user,
        planner::GET_ROBOT,
        "atlas-1",
        &|| all_logs(&pipeline, &fleet),
        |r| r["available"] == true,
    )
    .await;

    // 3. The broker stopped and started again mid-step.
    let id = submit(&user, scan_and_move).await;
    on_an_order(&user, &fleet, &id, None, &|| all_logs(&pipeline, &fleet)).await;
    fleet.broker("stop");
    std::thread::sleep(Duration::from_secs(1));
    fleet.broker("start");
    let job = finished_job(
        &user,
        &id,
        Duration::from_secs(180),
        &all_logs(&pipeline, &fleet),
    )
    .await;
    for step in job["steps"].as_array().unwrap() {
        assert_eq!(
            step["attempts"].as_array().unwrap().len(),
            1,
            "a step ran twice across the broker's restart: {job}"
        );
    }
    let published = fleet.published();
    for index in 0..job["steps"].as_array().unwrap().len() {
        let order_id = format!("{id}:{index}:1");
        let sent = published
            .iter()
            .filter(|m| m["message"]["orderId"] == order_id.as_str())
            .count();
        assert!(sent <= 1, "order {order_id} was published {sent} times");
    }

    // 4. A work cell's action FAILS on the vehicle.
    let id = submit(&user, cut).await;
    let job = until(
        &user,
        planner::GET_JOB,
        &id,
        &|| all_logs(&pipeline, &fleet),
        |job| job["status"] == "FAILED",
    )
    .await;
    let vulcan = job["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["robotType"] == "Vulcan")
        .unwrap();
    let reason = vulcan["attempts"][0]["reason"].as_str().unwrap();
    assert!(
        reason.contains("the vehicle reported action Cut")
            && reason.contains("FAILED")
            && reason.contains("Cut failed on the vehicle vulcan-1"),
        "{reason}"
    );
    assert!(
        job["failReason"]
            .as_str()
            .unwrap()
            .contains("Cut failed on the vehicle vulcan-1"),
        "{job}"
    );

    // 5. A vehicle that cannot Paint: its DApp refuses to start (stopped first, so that nobody
    // takes vulcan-1 out of service when its vehicle goes).
    let vulcan1 = 2;
    assert_eq!(pipeline.robots[vulcan1].name, "vulcan-1");
    assert!(pipeline.robots[vulcan1].stop(Duration::from_secs(10)));
    fleet
        .vehicles
        .get_mut("vulcan-1")
        .unwrap()
        .stop(Duration::from_secs(5));
    fleet.start_vehicle("vulcan-1", &["--without", "Paint"]);
    pipeline.robots[vulcan1] = pipeline.robot(&net, "vulcan-1", &fleet.dapp_args("vulcan-1"));
    let status = pipeline.robots[vulcan1].exited(Duration::from_secs(60));
    let log = pipeline.robots[vulcan1].log_text();
    assert!(
        status.is_some_and(|s| !s.success()),
        "the DApp of a vehicle that cannot Paint started: {status:?}\n{log}"
    );
    assert!(
        log.contains("vehicle SkillChain/vulcan-1's factsheet lacks the actions of skills Vulcan is registered with: Paint (actionType Paint)"),
        "{log}"
    );
    pipeline.stop();
}

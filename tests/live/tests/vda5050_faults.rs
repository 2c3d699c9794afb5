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
use skillchain_api::PLANNER_CHAINCODE;
use skillchain_client::FabricClient;
use skillchain_live::pipeline::{finished_job, json, submit, tasks, Pipeline, Setup};
use skillchain_live::vda5050::Fleet;
use skillchain_live::LiveNetwork;
use std::time::{Duration, Instant};

const GRACE: &str = "2s";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn vda5050_robots_survive_restarts_lost_vehicles_and_failing_actions() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let fleet = Fleet::start(&[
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
    let pipeline = Pipeline::start_with(&net, setup).await;
    let user = net.client("users", "user1").await;
    let mut faults = Faults {
        net: &net,
        user,
        pipeline,
        fleet,
        grace,
    };
    let work = tasks(5);
    let (scan_and_move, measure_and_move, cut) = (&work[1].0, &work[4].0, &work[0].0);
    faults.a_dapp_killed_mid_order(scan_and_move).await;
    faults.a_vehicle_killed_mid_step(measure_and_move).await;
    faults.the_broker_restarted_mid_step(scan_and_move).await;
    faults.an_action_failing_on_the_vehicle(cut).await;
    faults.a_vehicle_lacking_an_action();
    faults.pipeline.stop();
}

/// How many of the `published` messages are order `order_id`.
fn times_sent(published: &[Value], order_id: &str) -> usize {
    published
        .iter()
        .filter(|m| m["message"]["orderId"] == order_id)
        .count()
}

/// The pipeline with VDA 5050 robots that the faults below are done to, and the user who submits
/// their intents.
struct Faults<'a> {
    net: &'a LiveNetwork,
    user: FabricClient,
    pipeline: Pipeline,
    fleet: Fleet,
    /// The DApps' arguments besides their vehicle's: how long a vehicle may be away.
    grace: Vec<String>,
}

impl Faults<'_> {
    fn logs(&self) -> String {
        format!("{}\n{}", self.pipeline.logs(), self.fleet.logs())
    }

    /// `function(arg)` as the user reads it, once `check` holds of its JSON (within 120 s, or a
    /// panic with the logs).
    async fn until(&self, function: &str, arg: &str, check: impl Fn(&Value) -> bool) -> Value {
        let started = Instant::now();
        loop {
            if let Ok(bytes) = self
                .user
                .evaluate(PLANNER_CHAINCODE, function, &[arg])
                .await
            {
                let value = json(&bytes);
                if check(&value) {
                    return value;
                }
            }
            assert!(
                started.elapsed() < Duration::from_secs(120),
                "{function}({arg}) never got there\n{}",
                self.logs()
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// The index of the step of job `id` that `robot` (any robot: None) holds, once it holds
    /// one and its order is out.
    async fn on_an_order(&self, id: &str, robot: Option<&str>) -> usize {
        let job = self
            .until(planner::GET_JOB, id, |job| {
                let current = &job["steps"][job["currentStep"].as_u64().unwrap_or(0) as usize];
                robot.is_none_or(|r| current["robotId"] == r) && current["status"] == "ASSIGNED"
            })
            .await;
        let index = job["currentStep"].as_u64().unwrap() as usize;
        let order_id = format!("{id}:{index}:1");
        let started = Instant::now();
        while !self
            .fleet
            .published()
            .iter()
            .any(|m| m["message"]["orderId"] == order_id.as_str())
        {
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "order {order_id} never went out\n{}",
                self.logs()
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        index
    }

    /// Job `id`, once it finished.
    async fn finished(&self, id: &str) -> Value {
        finished_job(&self.user, id, Duration::from_secs(180), &self.logs()).await
    }

    /// The DApp killed -9 mid-order, and started again.
    async fn a_dapp_killed_mid_order(&mut self, intent: &str) {
        let id = submit(&self.user, intent).await;
        let index = self.on_an_order(&id, Some("atlas-1")).await;
        let atlas1 = 0;
        assert_eq!(self.pipeline.robots[atlas1].name, "atlas-1");
        self.pipeline.robots[atlas1].kill();
        let mut args = self.grace.clone();
        args.extend(self.fleet.dapp_args("atlas-1"));
        self.pipeline.robots[atlas1] = self.pipeline.robot(self.net, "atlas-1", &args);
        let job = self.finished(&id).await;
        let step = &job["steps"][index];
        assert_eq!(step["attempts"].as_array().unwrap().len(), 1, "{job}");
        assert_eq!(step["result"]["resumed"], true, "{step}");
        assert_eq!(
            step["result"]["orderSent"], false,
            "the restarted DApp sent the order again: {step}"
        );
        let order_id = format!("{id}:{index}:1");
        let sent = times_sent(&self.fleet.published(), &order_id);
        assert_eq!(sent, 1, "order {order_id} was published {sent} times");
    }

    /// The vehicle's process killed mid-step: CONNECTIONBROKEN.
    async fn a_vehicle_killed_mid_step(&mut self, intent: &str) {
        let id = submit(&self.user, intent).await;
        let index = self.on_an_order(&id, Some("atlas-1")).await;
        self.fleet.vehicles.get_mut("atlas-1").unwrap().kill();
        let job = self.finished(&id).await;
        let attempts = job["steps"][index]["attempts"].as_array().unwrap().clone();
        assert_eq!(attempts.len(), 2, "{job}");
        assert_eq!(attempts[0]["robotId"], "atlas-1");
        assert_eq!(attempts[0]["outcome"], "FAILED");
        let reason = attempts[0]["reason"].as_str().unwrap();
        assert!(reason.contains("CONNECTIONBROKEN"), "{reason}");
        assert_eq!(attempts[1]["robotId"], "atlas-2");
        assert_eq!(attempts[1]["outcome"], "COMPLETED");
        let out = self
            .until(planner::GET_ROBOT, "atlas-1", |r| r["available"] == false)
            .await;
        assert!(out["unavailableReason"].is_string(), "{out}");
        self.fleet.start_vehicle("atlas-1", &[]);
        self.until(planner::GET_ROBOT, "atlas-1", |r| r["available"] == true)
            .await;
    }

    /// The broker stopped and started again mid-step.
    async fn the_broker_restarted_mid_step(&self, intent: &str) {
        let id = submit(&self.user, intent).await;
        self.on_an_order(&id, None).await;
        self.fleet.broker("stop");
        std::thread::sleep(Duration::from_secs(1));
        self.fleet.broker("start");
        let job = self.finished(&id).await;
        for step in job["steps"].as_array().unwrap() {
            assert_eq!(
                step["attempts"].as_array().unwrap().len(),
                1,
                "a step ran twice across the broker's restart: {job}"
            );
        }
        let published = self.fleet.published();
        for index in 0..job["steps"].as_array().unwrap().len() {
            let order_id = format!("{id}:{index}:1");
            let sent = times_sent(&published, &order_id);
            assert!(sent <= 1, "order {order_id} was published {sent} times");
        }
    }

    /// A work cell's action FAILS on the vehicle.
    async fn an_action_failing_on_the_vehicle(&self, intent: &str) {
        let id = submit(&self.user, intent).await;
        let job = self
            .until(planner::GET_JOB, &id, |job| job["status"] == "FAILED")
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
    }

    /// A vehicle that cannot Paint: its DApp refuses to start (stopped first, so that nobody
    /// takes vulcan-1 out of service when its vehicle goes).
    fn a_vehicle_lacking_an_action(&mut self) {
        let vulcan1 = 2;
        assert_eq!(self.pipeline.robots[vulcan1].name, "vulcan-1");
        assert!(self.pipeline.robots[vulcan1].stop(Duration::from_secs(10)));
        self.fleet
            .vehicles
            .get_mut("vulcan-1")
            .unwrap()
            .stop(Duration::from_secs(5));
        self.fleet
            .start_vehicle("vulcan-1", &["--without", "Paint"]);
        let dapp = self
            .pipeline
            .robot(self.net, "vulcan-1", &self.fleet.dapp_args("vulcan-1"));
        self.pipeline.robots[vulcan1] = dapp;
        let status = self.pipeline.robots[vulcan1].exited(Duration::from_secs(60));
        let log = self.pipeline.robots[vulcan1].log_text();
        assert!(
            status.is_some_and(|s| !s.success()),
            "the DApp of a vehicle that cannot Paint started: {status:?}\n{log}"
        );
        assert!(
            log.contains("vehicle SkillChain/vulcan-1's factsheet lacks the actions of skills Vulcan is registered with: Paint (actionType Paint)"),
            "{log}"
        );
    }
}

//! A robot gone for good on the live network: the DApp of the robot doing a step is killed -9
//! and never comes back. Another robot's DApp expires the step once it is past its deadline
//! (`ExpireTask`), the planner gives it to the other instance of the type, and the job
//! completes. The robots here are two Rovers with 3 s deadlines, registered by this test.

use skillchain_api::planner;
use skillchain_api::PLANNER_CHAINCODE;
use skillchain_live::pipeline::{finished_job, json, submit, Pipeline};
use skillchain_live::LiveNetwork;
use std::time::Duration;

const ROVERS: [&str; 2] = ["rover-1", "rover-2"];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_killed_for_good_loses_its_step_to_the_other_instance() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let admin = net.client("fleet", "admin").await;
    for rover in ROVERS {
        if !net.connection_path("fleet", rover).exists() {
            let attributes = format!("skillchain.role=robot,skillchain.robot={rover}");
            net.network_sh(&["enroll", "fleet", rover, "client", &attributes]);
        }
        admin
            .submit(
                PLANNER_CHAINCODE,
                planner::REGISTER_ROBOT,
                &[
                    rover,
                    "Rover",
                    r#"{"role":"Inspection rover","skills":[{"name":"Inspect","parameter":"Object","description":"looks the object over","deadlineSeconds":3}]}"#,
                ],
            )
            .await
            .unwrap();
    }
    let mut pipeline = Pipeline::start(&net, &[]).await;
    // rover-1 would take half a minute to inspect; rover-2 watches deadlines closely.
    let slow: Vec<String> = ["--duration", "Inspect=30s"].map(String::from).to_vec();
    let watching: Vec<String> = ["--deadline-margin", "1s"].map(String::from).to_vec();
    pipeline.robots.push(pipeline.robot(&net, "rover-1", &slow));
    pipeline
        .robots
        .push(pipeline.robot(&net, "rover-2", &watching));
    let user = net.client("users", "user1").await;
    let id = submit(&user, "Inspect the crate").await;

    // The rover step starts on rover-1 (the first free Rover); its DApp dies in it.
    let never = (
        Duration::from_secs(90),
        "the Rover step never started on rover-1",
    );
    let (index, step) = pipeline
        .job_until((&user, &id), never, |job| {
            let current = job["currentStep"].as_u64().unwrap() as usize;
            let step = job["steps"][current].clone();
            let started = step["robotType"] == "Rover" && step["status"] == "ASSIGNED";
            started.then_some((current, step))
        })
        .await;
    assert_eq!(step["robotId"], "rover-1", "{step}");
    let rover1 = pipeline.robots.len() - 2;
    pipeline.robots[rover1].kill();

    let job = finished_job(&user, &id, Duration::from_secs(60), &pipeline.logs()).await;
    let step = &job["steps"][index];
    assert_eq!(step["robotId"], "rover-2", "{job}");
    let attempts = step["attempts"].as_array().unwrap();
    assert_eq!(attempts.len(), 2, "{job}");
    assert_eq!(attempts[0]["robotId"], "rover-1");
    assert_eq!(attempts[0]["outcome"], "EXPIRED");
    assert_eq!(attempts[1]["outcome"], "COMPLETED");
    let gone = json(
        &user
            .evaluate(PLANNER_CHAINCODE, planner::GET_ROBOT, &["rover-1"])
            .await
            .unwrap(),
    );
    assert_eq!(gone["available"], false, "{gone}");
    assert!(
        pipeline
            .logs()
            .contains("expired a step its robot left past the deadline"),
        "no DApp says it expired the step"
    );
    pipeline.stop();
}

//! A robot fault on the live network: the DApp of the robot doing a step is killed -9 in the
//! middle of it and started again on its state folder; it resumes that step (not a second
//! attempt), and the job completes with every step done once.

use skillchain_live::pipeline::{finished_job, request, submit, tasks, Pipeline, ROBOTS};
use skillchain_live::LiveNetwork;
use std::time::{Duration, Instant};

/// Atlas moves slowly here, so that the kill lands inside a step.
const SLOW_NAVIGATE: [&str; 2] = ["--duration", "Navigate=4s"];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_dapp_killed_mid_step_resumes_it_and_the_job_completes() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let mut pipeline = Pipeline::start(&net, &SLOW_NAVIGATE).await;
    let user = net.client("users", "user1").await;
    // Task 1 starts with Atlas:Navigate.
    let (intent, truth) = tasks(1).remove(0);
    let id = submit(&user, &intent).await;
    let never = (Duration::from_secs(90), "step 0 was never assigned");
    let robot = pipeline
        .job_until((&user, &id), never, |job| {
            let step = &job["steps"][0];
            let assigned = step["status"] == "ASSIGNED";
            assigned.then(|| step["robotId"].as_str().unwrap().to_string())
        })
        .await;
    let index = ROBOTS.iter().position(|r| *r == robot).unwrap();
    let running = &pipeline.robots[index];
    // Into the step: its DApp has journalled it and is executing.
    let journalled = Instant::now();
    let executing = |log: String| {
        log.lines()
            .any(|l| l.contains(id.as_str()) && l.contains("step=0") && l.contains("executing"))
    };
    while !executing(running.log_text()) {
        assert!(
            journalled.elapsed() < Duration::from_secs(30),
            "{robot} never started step 0:\n{}",
            running.log_text()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    tokio::time::sleep(Duration::from_millis(1500)).await;
    pipeline.robots[index].kill();
    let extra: Vec<String> = SLOW_NAVIGATE.iter().map(|a| a.to_string()).collect();
    pipeline.robots[index] = pipeline.robot(&net, &robot, &extra);

    let job = finished_job(&user, &id, Duration::from_secs(180), &pipeline.logs()).await;
    let request = request(&user, &id).await;
    assert_eq!(request["plan"], truth.as_str());
    for step in job["steps"].as_array().unwrap() {
        assert_eq!(step["status"], "COMPLETED", "{job}");
        assert_eq!(
            step["attempts"].as_array().unwrap().len(),
            1,
            "a step was attempted twice: {job}"
        );
    }
    let restarted = pipeline.robots[index].log_text();
    assert!(
        restarted.lines().any(|l| l.contains(id.as_str())
            && l.contains("interrupted before the restart; resuming it")),
        "{robot} after the restart:\n{restarted}"
    );
    pipeline.stop();
}

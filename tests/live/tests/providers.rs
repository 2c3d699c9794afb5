//! The oracle daemon on the live network with providers that fail: one times out, one answers
//! 500 or garbage, one answers slowly. The rest still plan; with fewer answers than the quorum
//! nothing is submitted, and the request expires as `ExpireRequest` says (the test network's
//! requests expire 30 s after submission: `tests/live/network.sh` brings it up so).

use skillchain_api::{oracle, planner};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{CallError, ErrorKind};
use skillchain_live::pipeline::{finished_job, json, request, submit, tasks, Pipeline, Setup};
use skillchain_live::{within, LiveNetwork};
use std::time::Duration;

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|a| a.to_string()).collect()
}

#[tokio::test]
async fn failing_providers_are_outvoted_and_without_a_quorum_the_request_expires() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let setup = Setup {
        stand_in_args: vec![
            // Hangs far past the daemon's 5 s provider timeout.
            (
                "claude",
                args(&["--timeout-rate", "1", "--hang-ms", "60000"]),
            ),
            ("gpt", args(&["--latency", "2000"])),
            (
                "mistral",
                args(&["--fail-rate-500", "0.5", "--garbage-rate", "0.5"]),
            ),
        ],
        daemon_toml: "quorum = 2".into(),
        ..Setup::default()
    };
    let mut pipeline = Pipeline::start_with(&net, setup).await;
    let user = net.client("users", "user1").await;
    let work = tasks(3);
    let mut ids = Vec::new();
    for (intent, _) in &work {
        ids.push(submit(&user, intent).await);
    }
    for (id, (intent, truth)) in ids.iter().zip(&work) {
        let job = finished_job(&user, id, Duration::from_secs(120), &pipeline.logs()).await;
        assert_eq!(job["plan"], truth.as_str(), "{intent}");
        let request = request(&user, id).await;
        let winner = request["winner"].as_str().unwrap();
        assert!(
            winner == "gemini" || winner == "gpt",
            "{intent}: a failing provider won: {request}"
        );
        let answers = request["report"]["submitted"]["answers"]
            .as_array()
            .unwrap();
        let claude = answers.iter().find(|a| a["provider"] == "claude").unwrap();
        assert_eq!(claude["reason"], "timeout", "{request}");
        let gpt = answers.iter().find(|a| a["provider"] == "gpt").unwrap();
        assert!(
            gpt["latencyMs"].as_u64().unwrap() >= 2000,
            "the slow provider's answer: {gpt}"
        );
    }

    // The two working providers go away: below the quorum, nothing may be submitted.
    for provider in ["gemini", "gpt"] {
        assert!(pipeline.stand_in(provider).stop(Duration::from_secs(5)));
    }
    let (intent, _) = &tasks(4)[3];
    let id = submit(&user, intent).await;
    within(
        Duration::from_secs(60),
        "the daemon giving up on the round",
        async {
            while !pipeline
                .logs()
                .contains("no plan submitted; the request is left to expire")
            {
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
        },
    )
    .await;
    let request = request(&user, &id).await;
    assert_eq!(request["status"], "PENDING", "{request}");
    assert!(request["report"].is_null(), "{request}");

    // Anyone may expire it, but only once its deadline has passed.
    let early = user
        .submit(ORACLE_CHAINCODE, oracle::EXPIRE_REQUEST, &[id.as_str()])
        .await;
    let early = early.expect_err("ExpireRequest before the deadline");
    let message = early
        .refusal()
        .unwrap_or_else(|| panic!("ExpireRequest before the deadline: {early:?}"));
    assert!(
        message.contains("it is still waiting for a plan"),
        "{message}"
    );
    let expired = within(Duration::from_secs(60), "the request's deadline", async {
        loop {
            match user
                .submit(ORACLE_CHAINCODE, oracle::EXPIRE_REQUEST, &[id.as_str()])
                .await
            {
                Ok(payload) => break json(&payload),
                Err(CallError {
                    kind: ErrorKind::Refused,
                    text,
                    ..
                }) if text.contains("still waiting for a plan") => {
                    tokio::time::sleep(Duration::from_secs(1)).await
                }
                Err(e) => panic!("ExpireRequest: {e:?}"),
            }
        }
    })
    .await;
    assert_eq!(expired["status"], "FAILED", "{expired}");
    assert_eq!(
        expired["failReason"], "no plan was committed within 30 s",
        "{expired}"
    );
    let job = user
        .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[&id])
        .await;
    assert!(job.is_err(), "an expired request became a job: {job:?}");
    pipeline.stop();
}

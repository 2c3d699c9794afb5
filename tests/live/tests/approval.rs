//! The requester's approval (issue #33 item 4) on the real network, with the oracle daemon and
//! the robot DApps running. It proves that
//! - an intent submitted for approval is planned and then waits PLANNED with no job: no robot
//!   moves until its requester answers; `skillchain intent show` says so, with the plan in words;
//! - `skillchain intent approve` starts the job, which the robots run to COMPLETED, and a second
//!   approval is refused;
//! - another user, and a robot at the peer CLI, may not answer for it;
//! - `skillchain intent reject --reason` sends it back to the providers once (PENDING, then a new
//!   plan waiting again, the rejection on the ledger), and a second rejection fails it with both
//!   reasons' outcome said;
//! - a plan nobody answers expires: past `expiresAt` its approval is refused, anyone (a robot
//!   here) may expire it, and it ends FAILED saying that its plan was not answered, with no job.

use skillchain_api::oracle;
use skillchain_api::{planner, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{CallError, ErrorKind, FabricClient};
use skillchain_live::pipeline::{finished_job, request, tasks, Pipeline};
use skillchain_live::{binary, submit_settled, within, LiveNetwork};
use std::process::Command;
use std::time::{Duration, Instant};

const LIMIT: Duration = Duration::from_secs(180);

/// `skillchain ARGS --connection <user1's>`: its output, or what it printed on failure.
fn skillchain(net: &LiveNetwork, args: &[&str]) -> Result<String, String> {
    let out = Command::new(binary("skillchain"))
        .args(args)
        .arg("--connection")
        .arg(net.connection_path("users", "user1"))
        .output()
        .expect("skillchain runs");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        Ok(text)
    } else {
        Err(text)
    }
}

/// Submits `intent` for approval as user1 with the CLI: the request id.
fn submit_for_approval(net: &LiveNetwork, intent: &str) -> String {
    let out = skillchain(net, &["intent", "submit", "--approval", intent])
        .unwrap_or_else(|e| panic!("intent submit --approval: {e}"));
    out.lines().next().unwrap_or_default().trim().to_string()
}

/// Waits until request `id` is PLANNED with its plan waiting for approval, `rejections` of them
/// made before: the request.
async fn awaiting(net: &LiveNetwork, id: &str, rejections: usize) -> serde_json::Value {
    let user = net.client("users", "user1").await;
    let started = Instant::now();
    loop {
        let r = request(&user, id).await;
        let waits = r["status"] == "PLANNED" && r["approval"]["state"] == "PENDING";
        let rejected = r["approval"]["rejections"].as_array().map_or(0, Vec::len);
        if waits && rejected == rejections {
            return r;
        }
        assert!(r["status"] != "FAILED", "request {id} failed: {r}");
        assert!(
            started.elapsed() < LIMIT,
            "request {id} never waited for approval: {r}"
        );
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
}

/// Whether `GetJob` of request `id` is refused to `client`: no job was made of it.
async fn has_no_job(client: &FabricClient, id: &str) -> bool {
    client
        .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[id])
        .await
        .is_err()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_waits_for_its_requester_who_approves_or_rejects_it() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let mut pipeline = Pipeline::start(&net, &[]).await;
    let work = tasks(3);
    let user1 = net.client("users", "user1").await;

    // Approved: nothing runs before, the job runs to the end after.
    let id = submit_for_approval(&net, &work[0].0);
    awaiting(&net, &id, 0).await;
    let shown = skillchain(&net, &["intent", "show", &id]).unwrap();
    assert!(shown.contains("In words: Atlas "), "{shown}");
    assert!(has_no_job(&user1, &id).await, "a job before the approval");
    let user2 = net.client("users", "user2").await;
    match submit_settled(&user2, ORACLE_CHAINCODE, oracle::APPROVE_INTENT, &[&id]).await {
        Err(CallError {
            kind: ErrorKind::Refused,
            text: m,
            ..
        }) => assert!(m.contains("only its requester"), "{m}"),
        other => panic!("user2 approved user1's plan: {other:?}"),
    }
    let robot = net.peer_invoke(
        ("fleet", "atlas-1"),
        (ORACLE_CHAINCODE, oracle::APPROVE_INTENT, &[&id]),
    );
    let refused = robot.expect_err("a robot approved a plan at the peer CLI");
    assert!(refused.contains("only its requester"), "{refused}");
    skillchain(&net, &["intent", "approve", &id]).unwrap_or_else(|e| panic!("intent approve: {e}"));
    let job = finished_job(&user1, &id, LIMIT, &pipeline.logs()).await;
    assert_eq!(job["status"], "COMPLETED", "{job}");
    let again =
        skillchain(&net, &["intent", "approve", &id]).expect_err("a second approval was taken");
    assert!(again.contains("ApproveIntent: "), "{again}");

    // Rejected once: planned again with the reason; rejected again: FAILED.
    let id = submit_for_approval(&net, &work[1].0);
    awaiting(&net, &id, 0).await;
    let reason = "photograph it before anything else";
    skillchain(&net, &["intent", "reject", &id, "--reason", reason])
        .unwrap_or_else(|e| panic!("intent reject: {e}"));
    let replanned = awaiting(&net, &id, 1).await;
    assert_eq!(
        replanned["approval"]["rejections"][0]["reason"], reason,
        "{replanned}"
    );
    skillchain(&net, &["intent", "reject", &id, "--reason", "still wrong"])
        .unwrap_or_else(|e| panic!("the second intent reject: {e}"));
    let failed = request(&user1, &id).await;
    assert_eq!(failed["status"], "FAILED", "{failed}");
    assert!(
        failed["failReason"]
            .as_str()
            .unwrap_or_default()
            .contains("still wrong"),
        "{failed}"
    );

    // Unanswered: once `expiresAt` has passed (an evaluation of ExpireRequest, which commits
    // nothing, says so), the approval is refused, anyone may expire the request, and it ends
    // FAILED saying why; no job ever existed.
    let id = submit_for_approval(&net, &work[2].0);
    let waiting = awaiting(&net, &id, 0).await;
    let expires_at = waiting["expiresAt"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    let iris = net.client("fleet", "iris-1").await;
    within(LIMIT, "the approval's expiry", async {
        loop {
            match iris
                .evaluate(ORACLE_CHAINCODE, oracle::EXPIRE_REQUEST, &[&id])
                .await
            {
                Ok(_) => break,
                Err(e)
                    if e.refusal().is_some_and(|m| {
                        m.contains("still waiting for its requester's answer to its plan")
                    }) =>
                {
                    tokio::time::sleep(Duration::from_secs(1)).await
                }
                Err(e) => panic!("ExpireRequest: {e}"),
            }
        }
    })
    .await;
    let late =
        skillchain(&net, &["intent", "approve", &id]).expect_err("an expired plan was approved");
    assert!(late.contains(&format!("expired at {expires_at}")), "{late}");
    submit_settled(&iris, ORACLE_CHAINCODE, oracle::EXPIRE_REQUEST, &[&id])
        .await
        .unwrap_or_else(|e| panic!("ExpireRequest after expiresAt: {e}"));
    let failed = request(&user1, &id).await;
    assert_eq!(failed["status"], "FAILED", "{failed}");
    assert_eq!(
        failed["failReason"],
        format!("its plan was not approved or rejected by {expires_at}, when the request expired"),
        "{failed}"
    );
    let shown = skillchain(&net, &["intent", "show", &id]).unwrap();
    assert!(shown.contains("FAILED"), "{shown}");
    assert!(
        has_no_job(&user1, &id).await,
        "an expired plan became a job"
    );
    pipeline.stop();
}

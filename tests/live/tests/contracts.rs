//! OracleSC and PlannerSC under the real peers, every transaction endorsed by both orgs: a whole
//! job through the peer CLI and through the Gateway, each refusal of a report or of a step
//! leaving the ledger as it was, two jobs competing for the fleet, and intents the ledger must
//! not store. The tests here play the oracle node and the robots themselves, so that they can
//! alter what an honest one would send.

use serde_json::{json, Value};
use skillchain_api::planner::{Job, JobStatus, StepStatus};
use skillchain_api::{events, oracle, planner};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{CallError, ErrorKind, FabricClient};
use skillchain_live::pipeline::{request, submit, Pipeline, ROBOTS};
use skillchain_live::{submit_plan, within, Call, LiveNetwork};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use tokio_stream::StreamExt;

/// Reports are scored with the reputations on the ledger, which every committed plan changes: the
/// tests of this file build a report and submit it one at a time.
static PLANNING: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

const LIMIT: Duration = Duration::from_secs(120);
/// An answer no other provider gives: its plan is valid, but it is not the majority's.
const OTHER: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";

fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(bytes)))
}

/// The honest report for `id` in which mistral (the pipeline tests' adversary, so that these
/// rounds agree with theirs about who deserves the lowest reputation) answers [`OTHER`] and the
/// three others `plan`.
async fn report_for(net: &LiveNetwork, id: &str, plan: &str) -> Value {
    net.honest_report(
        id,
        &[
            ("claude", plan),
            ("gemini", plan),
            ("gpt", plan),
            ("mistral", OTHER),
        ],
    )
    .await
}

/// Submits an intent as user1 and plans it with an honest report as oracle1.
async fn planned_job(net: &LiveNetwork, intent: &str, plan: &str) -> String {
    let user1 = net.client("users", "user1").await;
    let oracle1 = net.client("oracle", "oracle1").await;
    let id = submit(&user1, intent).await;
    let _one_at_a_time = PLANNING.lock().await;
    let report = report_for(net, &id, plan).await.to_string();
    submit_plan(&oracle1, &id, &report)
        .await
        .unwrap_or_else(|e| panic!("the honest report for {id} was refused: {e:?}"));
    id
}

/// `peer chaincode invoke` of `call` as `who`, sent again while it loses a read race: the
/// transaction id.
fn peer_invoke_until_valid(net: &LiveNetwork, who: (&str, &str), call: Call) -> String {
    let function = call.1;
    for _ in 0..10 {
        match net.peer_invoke(who, call) {
            Ok(tx_id) => return tx_id,
            Err(out) if out.contains("READ_CONFLICT)") => continue,
            Err(out) => panic!("{function} as {} at the peer CLI: {out}", who.1),
        }
    }
    panic!("{function} as {} lost 10 races in a row", who.1)
}

async fn job(client: &FabricClient, id: &str) -> Job {
    let bytes = client
        .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[id])
        .await
        .unwrap();
    serde_json::from_slice(&bytes).unwrap_or_else(|e| panic!("GetJob {id}: {e}"))
}

/// The current step of job `id` once it is ASSIGNED: (index, robot).
async fn assigned_step(client: &FabricClient, id: &str) -> (usize, String) {
    let started = Instant::now();
    loop {
        let job = job(client, id).await;
        let step = &job.steps[job.current_step];
        if step.status == StepStatus::Assigned {
            return (job.current_step, step.robot_id.clone().unwrap());
        }
        assert!(
            started.elapsed() < LIMIT,
            "step {} of {id} never assigned: {job:?}",
            job.current_step
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// Plays the robots of the fleet for jobs `ids` only: each assigned step is completed by its
/// robot `hold` after the robot saw it, the jobs' steps side by side, until every job is
/// COMPLETED. A completion that lost an MVCC race to another is sent again, as a DApp does.
async fn work_through(net: &LiveNetwork, ids: &[String], hold: Duration) -> Vec<Job> {
    let reader = net.client("fleet", "admin").await;
    let mut robots = BTreeMap::new();
    for robot in ROBOTS {
        robots.insert(robot.to_string(), net.client("fleet", robot).await);
    }
    let started = Instant::now();
    loop {
        let mut jobs = Vec::new();
        for id in ids {
            jobs.push(job(&reader, id).await);
        }
        if jobs.iter().all(|j| j.status == JobStatus::Completed) {
            return jobs;
        }
        assert!(started.elapsed() < LIMIT, "jobs not completed: {jobs:#?}");
        let mut working = tokio::task::JoinSet::new();
        for job in jobs.iter().filter(|j| j.status == JobStatus::Running) {
            let step = &job.steps[job.current_step];
            if step.status != StepStatus::Assigned {
                continue;
            }
            let robot = robots[step.robot_id.as_deref().unwrap()].clone();
            let (id, index) = (job.request_id.clone(), job.current_step.to_string());
            working.spawn(async move {
                tokio::time::sleep(hold).await;
                let result = json!({ "ok": true }).to_string();
                match robot
                    .submit(
                        PLANNER_CHAINCODE,
                        planner::COMPLETE_TASK,
                        &[&id, &index, &result],
                    )
                    .await
                {
                    Ok(_)
                    | Err(
                        CallError {
                            kind: ErrorKind::Conflict,
                            ..
                        }
                        | CallError {
                            kind: ErrorKind::Transient,
                            ..
                        },
                    ) => {}
                    Err(CallError {
                        kind: ErrorKind::Refused,
                        text,
                        ..
                    }) => {
                        panic!("CompleteTask {id} step {index} refused: {text}")
                    }
                }
            });
        }
        while let Some(done) = working.join_next().await {
            done.unwrap();
        }
        assert!(
            jobs.iter().all(|j| j.status != JobStatus::Failed),
            "a job failed: {jobs:#?}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The chaincode's message of a refused submission.
fn refusal(result: Result<Vec<u8>, CallError>, what: &str) -> String {
    match result {
        Err(e) => e
            .refusal()
            .unwrap_or_else(|| panic!("{what}: not refused by the chaincode: {e:?}"))
            .to_string(),
        Ok(_) => panic!("{what}: not refused"),
    }
}

/// Request `id` as `GetRequest` at the peer CLI answers `who`.
fn peer_request(net: &LiveNetwork, who: (&str, &str), id: &str) -> Value {
    let call: Call = (ORACLE_CHAINCODE, oracle::GET_REQUEST, &[id]);
    net.peer_query(who, call).unwrap()
}

/// The chaincode's message refusing SubmitPlan of `report` for request `id` as `client`, sent
/// once.
async fn refused_plan(client: &FabricClient, id: &str, report: &Value, what: &str) -> String {
    let args = [id, &report.to_string()];
    refusal(
        client
            .submit(ORACLE_CHAINCODE, oracle::SUBMIT_PLAN, &args)
            .await,
        what,
    )
}

#[tokio::test]
async fn a_whole_job_through_the_peer_cli() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    // Feasible under the paper's conditions, which the network holds: Atlas brings the crate to
    // Vulcan's station before Vulcan paints it.
    let plan = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint";
    let id = net
        .peer_invoke(
            ("users", "user1"),
            (
                ORACLE_CHAINCODE,
                oracle::SUBMIT_INTENT,
                &["Paint the crate, then photograph it"],
            ),
        )
        .expect("user1's SubmitIntent at the peer CLI");
    let request = peer_request(&net, ("fleet", "admin"), &id);
    assert_eq!(request["status"], "PENDING", "{request}");
    assert_eq!(request["requester"], "user1", "{request}");

    // A control character is refused at the prompt with the chaincode's words.
    let refused = net
        .peer_invoke(
            ("users", "user1"),
            (ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &["Paint\u{7}it"]),
        )
        .unwrap_err();
    assert!(
        refused.contains("Error: endorsement failure during invoke")
            && refused.contains("SubmitIntent: the intent contains control character U+0007 at byte 5; only tab and newline are allowed"),
        "{refused}"
    );

    {
        let _one_at_a_time = PLANNING.lock().await;
        let report = report_for(&net, &id, plan).await.to_string();
        let call: Call = (ORACLE_CHAINCODE, oracle::SUBMIT_PLAN, &[&id, &report]);
        peer_invoke_until_valid(&net, ("oracle", "oracle1"), call);
    }
    let request = peer_request(&net, ("users", "user1"), &id);
    assert_eq!(request["status"], "PLANNED", "{request}");
    assert_eq!(request["plan"], plan, "{request}");

    // Each robot completes its step at the peer CLI as its own identity.
    let started = Instant::now();
    let job = loop {
        let job = net
            .peer_query(
                ("fleet", "admin"),
                (PLANNER_CHAINCODE, planner::GET_JOB, &[&id]),
            )
            .unwrap();
        if job["status"] == "COMPLETED" {
            break job;
        }
        assert_eq!(job["status"], "RUNNING", "{job}");
        assert!(started.elapsed() < LIMIT, "job {id} not completed: {job}");
        let index = job["currentStep"].as_u64().unwrap();
        let step = &job["steps"][index as usize];
        if step["status"] == "ASSIGNED" {
            let robot = step["robotId"].as_str().unwrap();
            let args = [id.as_str(), &index.to_string(), r#"{"photo":"crate.jpg"}"#];
            peer_invoke_until_valid(
                &net,
                ("fleet", robot),
                (PLANNER_CHAINCODE, planner::COMPLETE_TASK, &args),
            );
        } else {
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    };
    let steps = job["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 5, "{job}");
    for (step, robot_type) in steps
        .iter()
        .zip(["Atlas", "Atlas", "Atlas", "Atlas", "Vulcan"])
    {
        assert_eq!(step["status"], "COMPLETED", "{job}");
        assert!(
            step["robotId"]
                .as_str()
                .unwrap()
                .starts_with(&robot_type.to_lowercase()),
            "{job}"
        );
    }
}

#[tokio::test]
async fn every_refusal_of_a_report_or_a_step_leaves_the_ledger_unchanged() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let plan = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";
    let user1 = net.client("users", "user1").await;
    let oracle1 = net.client("oracle", "oracle1").await;
    let id = submit(&user1, "Cut the steel sheet and put it back").await;
    let other_id = submit(&user1, "Cut another steel sheet").await;
    let snapshot = || request_and_reputations(&user1, &id);

    let planning = PLANNING.lock().await;
    let before = snapshot().await;
    let report = report_for(&net, &id, plan).await;
    let winner = report["winner"]["provider"].as_str().unwrap().to_string();
    assert_ne!(winner, "mistral", "the majority's plan wins: {report}");

    altered_reports_are_refused(&oracle1, &report, &winner, &id, &other_id).await;
    let user_plans = refused_plan(&user1, &id, &report, "a user's plan").await;
    assert!(
        user_plans.contains("only an oracle of OracleMSP may submit a plan"),
        "{user_plans}"
    );
    assert_eq!(
        snapshot().await,
        before,
        "a refused report changed the ledger"
    );

    // The untouched report goes through, once.
    submit_plan(&oracle1, &id, &report.to_string())
        .await
        .expect("the honest report");
    let planned = request(&user1, &id).await;
    let planned_tx = planned["plannedTxId"].as_str().unwrap();
    let after_plan = snapshot().await;
    let replayed = refused_plan(&oracle1, &id, &report, "a replayed report").await;
    assert_eq!(
        replayed,
        format!("SubmitPlan: request {id} is already PLANNED (tx {planned_tx})")
    );
    assert_eq!(snapshot().await, after_plan, "a replay changed the ledger");
    drop(planning);

    only_the_assigned_robot_completes_the_current_step(&net, &id).await;

    let done = work_through(&net, std::slice::from_ref(&id), Duration::ZERO).await;
    assert_eq!(done[0].plan, plan);
    // The other request still waits for its own report.
    let other = request(&user1, &other_id).await;
    assert_eq!(other["status"], "PENDING", "{other}");
    planned_elsewhere(&net, &other_id, plan).await;
}

/// What a refused report must leave as it was: request `id` and the reputations, as `user` reads
/// them.
async fn request_and_reputations(user: &FabricClient, id: &str) -> (Vec<u8>, Vec<u8>) {
    (
        user.evaluate(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[id])
            .await
            .unwrap(),
        user.evaluate(ORACLE_CHAINCODE, oracle::GET_REPUTATIONS, &[])
            .await
            .unwrap(),
    )
}

/// `report` (the honest report for `id`, won by `winner`) altered in each way an oracle could
/// alter it, or sent for `other_id`: each is refused by SubmitPlan, saying why.
async fn altered_reports_are_refused(
    oracle1: &FabricClient,
    report: &Value,
    winner: &str,
    id: &str,
    other_id: &str,
) {
    let mut altered_winner = report.clone();
    altered_winner["winner"] = json!({ "provider": "mistral", "plan": OTHER });
    // A benign answer other than the winner's (which reputations earlier tests left decide),
    // so that the altered answer shows in the matrix, not in the winner's plan.
    let altered = (0..3)
        .find(|&i| report["answers"][i]["provider"] != winner)
        .unwrap();
    let mut altered_answer = report.clone();
    altered_answer["answers"][altered]["rawAnswer"] = json!(OTHER);
    let mut unknown_provider = report.clone();
    unknown_provider["answers"][3]["provider"] = json!("grok");
    let cases = [
        (
            "a report whose winner was altered",
            altered_winner,
            format!("the report claims winner mistral, but the answers and on-ledger reputations select {winner}"),
        ),
        (
            "a raw answer altered after scoring",
            altered_answer,
            "(similarity of ".to_string(),
        ),
        (
            "a report naming an unknown provider",
            unknown_provider,
            "the report names provider \"grok\", which is not registered".to_string(),
        ),
        (
            "a report for another request",
            report.clone(),
            format!("the report is for request {id}, not for request {other_id}"),
        ),
    ];
    for (what, case, want) in cases {
        let target = if what.contains("another request") {
            other_id
        } else {
            id
        };
        let message = refused_plan(oracle1, target, &case, what).await;
        assert!(message.starts_with("SubmitPlan: "), "{what}: {message}");
        assert!(message.contains(&want), "{what}: {message}");
    }
}

/// Steps: only the assigned robot, only the current step; a refused CompleteTask leaves job `id`
/// as it was.
async fn only_the_assigned_robot_completes_the_current_step(net: &LiveNetwork, id: &str) {
    let reader = net.client("fleet", "admin").await;
    let (index, robot) = assigned_step(&reader, id).await;
    assert_eq!(index, 0);
    let job_before = reader
        .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[id])
        .await
        .unwrap();
    let stranger = ROBOTS.iter().find(|r| **r != robot).unwrap();
    let result = r#"{"ok":true}"#;
    let step_refusals = [
        (
            ("fleet", *stranger),
            "0",
            format!("step 0 (Atlas:Navigate) of job {id} is assigned to robot {robot}, not to {stranger}"),
        ),
        (
            ("fleet", robot.as_str()),
            "1",
            format!("step 1 is not the current step of job {id}: steps run in order and the current one is step 0 (Atlas:Navigate"),
        ),
        (
            ("users", "user1"),
            "0",
            "caller user1@UsersMSP has role user; only a robot of FleetMSP (the roster's robot vendors) may complete a task"
                .to_string(),
        ),
        (
            ("fleet", "admin"),
            "0",
            "has role admin; only a robot of FleetMSP (the roster's robot vendors) may complete a task".to_string(),
        ),
    ];
    for ((org, who), step, want) in step_refusals {
        let client = net.client(org, who).await;
        let message = refusal(
            client
                .submit(
                    PLANNER_CHAINCODE,
                    planner::COMPLETE_TASK,
                    &[id, step, result],
                )
                .await,
            &format!("CompleteTask step {step} as {who}"),
        );
        assert!(message.contains(&want), "as {who}: {message}");
    }
    assert_eq!(
        reader
            .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[id])
            .await
            .unwrap(),
        job_before,
        "a refused CompleteTask changed the job"
    );
}

/// Plans and finishes a request a test left PENDING, so that no later test meets it.
async fn planned_elsewhere(net: &LiveNetwork, id: &str, plan: &str) {
    let oracle1 = net.client("oracle", "oracle1").await;
    {
        let _one_at_a_time = PLANNING.lock().await;
        let report = report_for(net, id, plan).await.to_string();
        submit_plan(&oracle1, id, &report)
            .await
            .expect("the honest report");
    }
    work_through(net, &[id.to_string()], Duration::ZERO).await;
}

#[tokio::test]
async fn jobs_competing_for_the_fleet_all_finish_in_order_one_step_per_robot_at_a_time() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    // Feasible plans (an Atlas brings the part to Vulcan and takes it away): the first two take
    // the two Atlases and then compete for the one Vulcan; the third waits for an Atlas from the
    // start (both hold four-step runs before any step is done), whatever the timing of the steps.
    let plans = [
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Vulcan:Join;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:ScanQR",
    ];
    let mut ids = Vec::new();
    for (n, plan) in plans.iter().enumerate() {
        ids.push(planned_job(&net, &format!("Competing job {n}"), plan).await);
    }
    let jobs = work_through(&net, &ids, Duration::from_millis(300)).await;

    let mut by_robot: BTreeMap<String, Vec<(String, usize, _, _)>> = BTreeMap::new();
    let mut waited = 0;
    for (job, plan) in jobs.iter().zip(plans) {
        assert_eq!(job.plan, plan);
        let mut previous_end = None;
        for step in &job.steps {
            assert_eq!(step.status, StepStatus::Completed, "{job:#?}");
            let [attempt] = step.attempts.as_slice() else {
                panic!("one attempt per step: {job:#?}")
            };
            assert!(
                previous_end <= Some(attempt.assigned_at),
                "step {} of {} started before the step before it ended: {job:#?}",
                step.index,
                job.request_id
            );
            // A step that found its robots free starts in the transaction that ended the one
            // before it (or created the job); a later start means it waited in the queue.
            if attempt.assigned_at > previous_end.unwrap_or(job.created_at) {
                waited += 1;
            }
            previous_end = attempt.ended_at;
            by_robot.entry(attempt.robot_id.clone()).or_default().push((
                job.request_id.clone(),
                step.index,
                attempt.assigned_at,
                attempt.ended_at.unwrap(),
            ));
        }
    }
    assert!(waited > 0, "no step waited for a robot: {jobs:#?}");
    assert_eq!(
        by_robot.keys().filter(|r| r.starts_with("vulcan")).count(),
        1,
        "{by_robot:?}"
    );
    for (robot, mut steps) in by_robot {
        steps.sort_by_key(|s| s.2);
        for pair in steps.windows(2) {
            assert!(
                pair[0].3 <= pair[1].2,
                "{robot} did two steps at once: {:?} and {:?}",
                pair[0],
                pair[1]
            );
        }
    }
}

#[tokio::test]
async fn oversized_invalid_and_control_character_intents_are_refused_and_not_stored() {
    let net = LiveNetwork::get();
    let user2 = net.client("users", "user2").await;
    let cases: [(&str, Vec<u8>, &str); 3] = [
        (
            "a 1 MB intent",
            vec![b'a'; 1 << 20],
            "SubmitIntent: the intent is 1048576 bytes long; at most 4096 are accepted",
        ),
        (
            "invalid UTF-8",
            b"Weld \xff\xfe plates".to_vec(),
            "SubmitIntent: the intent is not valid UTF-8 (at byte 5)",
        ),
        (
            "a control character",
            "Weld\u{1b}[31m plates".as_bytes().to_vec(),
            "SubmitIntent: the intent contains control character U+001B at byte 4; only tab and newline are allowed",
        ),
    ];
    // Other tests write beside this one, but only this one as user2.
    let mine = || async {
        let (mut count, mut bookmark) = (0, String::new());
        loop {
            let page = json(
                &user2
                    .evaluate(
                        ORACLE_CHAINCODE,
                        oracle::LIST_REQUESTS,
                        &["", "100", &bookmark],
                    )
                    .await
                    .unwrap(),
            );
            let items = page["items"].as_array().unwrap();
            count += items.iter().filter(|r| r["requester"] == "user2").count();
            bookmark = page["bookmark"].as_str().unwrap().to_string();
            if items.is_empty() || bookmark.is_empty() {
                return count;
            }
        }
    };
    let before = mine().await;
    for (what, intent, want) in cases {
        let message = refusal(
            user2
                .submit(ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &[intent])
                .await,
            what,
        );
        assert_eq!(message, want, "{what}");
    }
    assert_eq!(mine().await, before, "a refused intent was stored");
}

#[tokio::test]
async fn the_plans_one_event_is_the_oracles_plan_committed_with_the_planners_first_assignment() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let listener = net.client("fleet", "iris-1").await;
    let mut events = listener.events(ORACLE_CHAINCODE, None).await.unwrap();
    let plan = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:ScanQR";
    let id = planned_job(&net, "Scan the crate's code", plan).await;
    let reader = net.client("fleet", "admin").await;
    let request = request(&reader, &id).await;
    let planned_tx = request["plannedTxId"].as_str().unwrap().to_string();
    let event = loop {
        let event = within(
            Duration::from_secs(30),
            events::PLAN_COMMITTED,
            events.next(),
        )
        .await
        .expect("the oracle's event stream ended");
        if event.tx_id == planned_tx {
            break event;
        }
    };
    // The planner's AssignPlan ran inside the oracle's transaction: its reply, not an event of
    // its own (Fabric keeps the outermost chaincode's event only), tells the robots.
    assert_eq!(event.name, events::PLAN_COMMITTED);
    assert_eq!(event.chaincode, ORACLE_CHAINCODE);
    let payload = json(&event.payload);
    assert_eq!(payload["requestId"], id.as_str(), "{payload}");
    assert_eq!(payload["plan"], plan, "{payload}");
    let job = job(&reader, &id).await;
    let assignments = payload["assignments"].as_array().unwrap();
    // Other tests of this file run beside it on the same two Atlases: the first step started in
    // the plan's transaction, or it waited (then the plan's event assigns nothing).
    match job.steps[0].attempts.first() {
        Some(first) if first.assigned_at == job.created_at => {
            assert_eq!(assignments.len(), 1, "{payload}");
            assert_eq!(
                assignments[0]["robotId"],
                first.robot_id.as_str(),
                "{payload}"
            );
            assert_eq!(assignments[0]["skill"], "Navigate", "{payload}");
        }
        _ => assert!(
            assignments.is_empty(),
            "both Atlases were busy, yet: {payload}"
        ),
    }
    work_through(&net, &[id], Duration::ZERO).await;
}

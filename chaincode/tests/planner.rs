//! PlannerSC in memory: registry, catalog, scheduling rules, task reports, what a step reads.
//! (When robots fail, stall or leave: `planner_faults.rs`.)

mod common;

use common::*;
use serde_json::Value;
use skillchain_plan::Catalog;
use std::collections::BTreeMap;

#[tokio::test]
async fn the_catalog_is_derived_from_the_registered_robot_types() {
    let n = Net::fleet().await;
    let catalog = n.query("planner", "GetCatalog", &[]).await;
    let parsed = Catalog::from_json(&catalog.to_string()).expect("a skillchain-plan catalog");
    let names: Vec<&str> = parsed.robot_types.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["Atlas", "Iris", "Vulcan"], "in name order");
    let paper = Catalog::skillchain_rtd();
    for t in &paper.robot_types {
        // The ledger's catalog is the vocabulary of plans; its instances are ListRobots'.
        let without_instances = skillchain_plan::RobotType {
            instances: Vec::new(),
            ..t.clone()
        };
        assert_eq!(
            parsed.robot(&t.name).unwrap(),
            &without_instances,
            "same skills, parameters, descriptions, phrases and role"
        );
    }
    assert_eq!(catalog["robotTypes"][0]["skills"][1]["deadlineSeconds"], 60);
    let robots = n.query("planner", "ListRobots", &[]).await;
    let ids: Vec<&str> = robots
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["atlas-1", "atlas-2", "iris-1", "vulcan-1"]);
    assert_eq!(n.robot("vulcan-1").await["status"], "IDLE");
}

#[tokio::test]
async fn register_robot_refusals() {
    let n = Net::fleet().await;
    let atlas = skills_json("Atlas");
    n.refuses(
        "planner",
        "RegisterRobot",
        &[
            (&user(), &["atlas-3", "Atlas", &atlas], "only an admin of FleetMSP (the roster's robot vendors) may register a robot"),
            (&robot("atlas-1"), &["atlas-3", "Atlas", &atlas], "has role robot; only an admin of FleetMSP"),
            (&oracle_admin(), &["atlas-3", "Atlas", &atlas], "only an admin of FleetMSP"),
            (&fleet_admin(), &["atlas 3", "Atlas", &atlas], "the robot id \"atlas 3\" contains ' '"),
            (&fleet_admin(), &["atlas-3", "Atlas", "Navigate"], "skillsJson \"Navigate\" is not a list of skills"),
            (&fleet_admin(), &["atlas-3", "Atlas", "[]"], "robot type \"Atlas\" has no skills"),
            (&fleet_admin(), &["x-1", "A:B", r#"["Go"]"#], "is not a valid name"),
            (&fleet_admin(), &["atlas-3", "atlas", &atlas], "robot type atlas is already registered as Atlas; use that spelling"),
            (&fleet_admin(), &["atlas-3", "Atlas", r#"["Navigate","Grasp"]"#], "robot type Atlas is registered with skills Navigate, Grasp, Deposit and 2 instance(s)"),
            (&fleet_admin(), &["z-1", "Zed", r#"[{"name":"Go","deadlineSeconds":0}]"#], "skill Go has deadlineSeconds 0; give 1 to 604800"),
        ],
    )
    .await;
    // A busy robot cannot change type.
    let (id, _) = n.planned("Atlas:Navigate").await;
    assert_eq!(n.assignee(&id, 0).await, "atlas-1");
    n.refused(
        "planner",
        &fleet_admin(),
        "RegisterRobot",
        &["atlas-1", "Iris", &skills_json("Iris")],
        &format!(
            "robot atlas-1 is busy with a step of job {id}; it can change type only when idle"
        ),
    )
    .await;
}

#[tokio::test]
async fn an_idle_robot_can_move_to_another_type() {
    let n = Net::fleet().await;
    n.register_robot(&fleet_admin(), "atlas-2", "Iris").await;
    assert_eq!(n.robot("atlas-2").await["robotType"], "Iris");
    let robots = n.query("planner", "ListRobots", &[]).await;
    assert_eq!(robots.as_array().unwrap().len(), 4, "moved, not copied");
    // Re-registering the same robot with the same type keeps it as it is.
    n.register_robot(&fleet_admin(), "atlas-1", "Atlas").await;
    assert_eq!(n.robot("atlas-1").await["available"], true);
}

#[tokio::test]
async fn assign_plan_is_only_reachable_through_the_oracle_chaincode() {
    let n = Net::fleet().await;
    n.refused("planner", &oracle_node(), "AssignPlan", &["req-1", r#"{"plan":"Atlas:Navigate"}"#], "only the oracle chaincode may assign a plan (its SubmitPlan and FinalizePlan do, after verifying the report, and its ApproveIntent, for a plan it stored verified); this proposal targets planner").await;
    n.refused(
        "planner",
        &fleet_admin(),
        "AssignPlan",
        &["req-1", r#"{"plan":"Atlas:Navigate"}"#],
        "this proposal targets planner",
    )
    .await;
}

#[tokio::test]
async fn consecutive_steps_of_one_type_stay_on_one_instance_and_steps_run_in_order() {
    let n = Net::fleet().await;
    let plan =
        "Atlas:Navigate;Atlas:Grasp;Vulcan:Paint;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";
    let (id, _) = n.planned(plan).await;
    assert_eq!(n.assignee(&id, 0).await, "atlas-1");

    // Out of order and wrong robot are refused.
    n.complete_refused(&robot("atlas-1"), &id, "1", &format!("step 1 is not the current step of job {id}: steps run in order and the current one is step 0 (Atlas:Navigate, ASSIGNED)")).await;
    n.complete_refused(
        &robot("atlas-2"),
        &id,
        "0",
        &format!(
            "step 0 (Atlas:Navigate) of job {id} is assigned to robot atlas-1, not to atlas-2"
        ),
    )
    .await;

    let r = n.complete(&id, 0).await;
    let event = r.event.unwrap();
    assert_eq!(event.name, "TaskCompleted");
    assert_eq!(
        assignments(&event.json()),
        vec![(id.clone(), 1, "atlas-1".to_string())],
        "sticky: same Atlas"
    );
    assert_eq!(n.robot("atlas-1").await["status"], "BUSY");

    let r = n.complete(&id, 1).await;
    assert_eq!(
        assignments(&r.event.unwrap().json()),
        vec![(id.clone(), 2, "vulcan-1".to_string())]
    );
    assert_eq!(
        n.robot("atlas-1").await["status"],
        "IDLE",
        "released after its run"
    );

    n.complete(&id, 2).await;
    assert_eq!(
        n.assignee(&id, 3).await,
        "atlas-1",
        "a new run takes the first free Atlas"
    );
    n.complete(&id, 3).await;
    assert_eq!(n.assignee(&id, 4).await, "atlas-1");
    n.complete(&id, 4).await;
    let r = n.complete(&id, 5).await;
    let event = r.event.unwrap();
    assert_eq!(event.name, "JobCompleted");
    assert_eq!(event.json()["jobStatus"], "COMPLETED");

    let job = n.job(&id).await;
    assert_eq!(job["status"], "COMPLETED");
    for step in job["steps"].as_array().unwrap() {
        assert_eq!(step["status"], "COMPLETED");
        assert_eq!(step["result"]["ok"], true);
        assert_eq!(step["attempts"][0]["outcome"], "COMPLETED");
    }
    for r in n
        .query("planner", "ListRobots", &[])
        .await
        .as_array()
        .unwrap()
    {
        assert_eq!(r["status"], "IDLE");
        assert!(r.get("current").is_none());
    }
    assert_eq!(n.robot("atlas-1").await["completedSteps"], 4);
    let last = job["steps"].as_array().unwrap().len() - 1;
    n.complete_refused(
        &robot("iris-1"),
        &id,
        &last.to_string(),
        &format!("job {id} is COMPLETED; its steps can no longer change"),
    )
    .await;
}

#[tokio::test]
async fn complete_task_refusals() {
    let n = Net::fleet().await;
    let (id, _) = n.planned("Atlas:Navigate;Iris:Photograph").await;
    n.complete_refused(&user(), &id, "0", "caller alice@UsersMSP has role user; only a robot of FleetMSP (the roster's robot vendors) may complete a task")
    .await;
    let anonymous_robot = caller("FleetMSP", "r", Some("robot"), None);
    n.refuses(
        "planner",
        "CompleteTask",
        &[
            (
                &anonymous_robot,
                &[&id, "0", "{}"],
                "caller r@FleetMSP has no skillchain.robot attribute",
            ),
            (
                &robot("atlas-1"),
                &[&id, "0", "{oops"],
                "resultJson is not JSON",
            ),
            (
                &robot("atlas-1"),
                &[&id, "7", "{}"],
                &format!("job {id} has 2 steps (0 to 1); there is no step 7"),
            ),
            (
                &robot("atlas-1"),
                &[&id, "first", "{}"],
                "stepIndex \"first\" is not a step number",
            ),
            (
                &robot("atlas-1"),
                &["nope", "0", "{}"],
                "request nope has no job",
            ),
            (
                &robot("atlas-1"),
                &[&id, "0"],
                "expects 3 arguments (requestId, stepIndex, resultJson), got 2",
            ),
        ],
    )
    .await;
    let big = format!("\"{}\"", "x".repeat(17_000));
    n.refused(
        "planner",
        &robot("atlas-1"),
        "CompleteTask",
        &[&id, "0", &big],
        "resultJson is 17002 bytes; at most 16384",
    )
    .await;
    // An empty result is allowed.
    n.ok(
        "planner",
        &robot("atlas-1"),
        "CompleteTask",
        &[&id, "0", ""],
    )
    .await;
}

/// Runs every job to completion, always completing the oldest open assignment, and checks after
/// every transaction that no robot holds two steps and every job's steps ran in order.
async fn run_to_completion(n: &Net, jobs: &[String]) -> Vec<(String, u64, String)> {
    let mut done = Vec::new();
    for _ in 0..200 {
        let mut open: Vec<(String, u64, String)> = Vec::new();
        for id in jobs {
            let job = n.job(id).await;
            for step in job["steps"].as_array().unwrap() {
                if step["status"] == "ASSIGNED" {
                    open.push((
                        id.clone(),
                        step["index"].as_u64().unwrap(),
                        step["robotId"].as_str().unwrap().to_string(),
                    ));
                }
                if step["status"] != "COMPLETED" {
                    break;
                }
            }
        }
        let mut per_robot: BTreeMap<&str, usize> = BTreeMap::new();
        for (_, _, r) in &open {
            *per_robot.entry(r).or_default() += 1;
        }
        assert!(
            per_robot.values().all(|&c| c == 1),
            "a robot holds two steps: {open:?}"
        );
        let Some((id, step, robot_id)) = open.first().cloned() else {
            break;
        };
        n.ok(
            "planner",
            &robot(&robot_id),
            "CompleteTask",
            &[&id, &step.to_string(), "{}"],
        )
        .await;
        done.push((id, step, robot_id));
    }
    for id in jobs {
        assert_eq!(n.job(id).await["status"], "COMPLETED", "job {id}");
    }
    done
}

#[tokio::test]
async fn jobs_competing_for_two_atlas_and_one_vulcan_all_finish_in_order() {
    let n = Net::fleet().await;
    let plan = "Atlas:Navigate;Atlas:Grasp;Vulcan:Paint;Atlas:Deposit";
    let (a, ra) = n.planned(plan).await;
    let (b, rb) = n.planned(plan).await;
    let (c, rc) = n.planned(plan).await;
    assert_eq!(
        assignments(&ra.json()),
        vec![(a.clone(), 0, "atlas-1".to_string())]
    );
    assert_eq!(
        assignments(&rb.json()),
        vec![(b.clone(), 0, "atlas-2".to_string())]
    );
    assert!(
        assignments(&rc.json()).is_empty(),
        "no Atlas is free: c waits"
    );
    assert_eq!(n.job(&c).await["steps"][0]["status"], "WAITING");

    // a's Atlas run ends: the freed Atlas goes to c in the same transaction, a moves to Vulcan.
    n.complete(&a, 0).await;
    let r = n.complete(&a, 1).await;
    let got = assignments(&r.event.unwrap().json());
    assert_eq!(
        got,
        vec![
            (c.clone(), 0, "atlas-1".to_string()),
            (a.clone(), 2, "vulcan-1".to_string())
        ]
    );
    // b reaches Vulcan while a holds it: b waits for it.
    n.complete(&b, 0).await;
    n.complete(&b, 1).await;
    assert_eq!(n.job(&b).await["steps"][2]["status"], "WAITING");
    let waiting = n.query("planner", "ListJobs", &["RUNNING", "", ""]).await;
    assert_eq!(waiting["items"].as_array().unwrap().len(), 3);

    run_to_completion(&n, &[a.clone(), b.clone(), c.clone()]).await;
    let completed = n
        .query("planner", "ListJobs", &["COMPLETED", "2", ""])
        .await;
    assert_eq!(completed["items"].as_array().unwrap().len(), 2);
    assert!(!completed["bookmark"].as_str().unwrap().is_empty());
    let rest = n
        .query(
            "planner",
            "ListJobs",
            &["COMPLETED", "2", completed["bookmark"].as_str().unwrap()],
        )
        .await;
    assert_eq!(rest["items"].as_array().unwrap().len(), 1);
    assert_eq!(rest["bookmark"], "");
    assert_eq!(
        n.query("planner", "ListJobs", &["RUNNING", "", ""]).await["items"]
            .as_array()
            .unwrap()
            .len(),
        0
    );
    n.refused(
        "planner",
        &user(),
        "ListJobs",
        &["DONE", "", ""],
        "status \"DONE\" is not one of RUNNING, COMPLETED, FAILED",
    )
    .await;
}

#[tokio::test]
async fn waiting_steps_are_served_first_in_first_out() {
    let n = Net::fleet().await;
    let (holder, _) = n.planned("Vulcan:Cut").await;
    let mut waiters = Vec::new();
    for _ in 0..3 {
        n.net.advance(1);
        waiters.push(n.planned("Vulcan:Join").await.0);
    }
    let mut current = holder;
    for expected in &waiters {
        let r = n.complete(&current, 0).await;
        assert_eq!(
            assignments(&r.json()),
            vec![(expected.clone(), 0, "vulcan-1".to_string())]
        );
        current = expected.clone();
    }
}

#[tokio::test]
async fn queries_are_for_members_only() {
    let n = Net::fleet().await;
    let outsider = caller("OrdererMSP", "orderer", None, None);
    #[rustfmt::skip] // one refusal a row
    n.refuses_each(&[
        ("planner", &outsider, "GetCatalog", &[], "is not from a member org"),
        ("planner", &outsider, "ListRobots", &[], "is not from a member org"),
        ("oracle", &outsider, "GetReputations", &[], "is not from a member org"),
        ("planner", &user(), "GetJob", &["nope"], "request nope has no job"),
        ("planner", &user(), "GetRobot", &["nope"], "robot nope is not registered"),
    ])
    .await;
}

/// `N` one-step Atlas:Navigate jobs, planned one after another: the first two take the two
/// Atlases, the others wait.
async fn atlas_jobs<const N: usize>(n: &Net) -> [String; N] {
    let mut ids = Vec::new();
    for _ in 0..N {
        ids.push(n.planned("Atlas:Navigate").await.0);
    }
    ids.try_into().expect("N ids")
}

#[tokio::test]
async fn ending_a_step_reads_no_other_robot_so_a_busy_fleet_does_not_collide() {
    let n = Net::fleet().await;
    // Both Atlases busy; a third Atlas job waits in the queue.
    let [a, _b, c] = atlas_jobs(&n).await;
    assert_eq!(n.job(&c).await["steps"][0]["status"], "WAITING");
    let robot = n.assignee(&a, 0).await;
    let done = n.complete(&a, 0).await;
    // The freed robot takes the waiting step; it read the queue, never the other robots, whose
    // records every step of theirs rewrites (on a peer: a phantom read, the end invalidated).
    assert_eq!(n.assignee(&c, 0).await, robot);
    // The robot reads its own part of the queue first (so robots freed in one block do not
    // collide over one queue head), the whole queue only when nothing waits bound to it.
    let own = format!("planner/queue~Atlas~{robot}");
    let expected = match bound_atlas(&c) == robot {
        true => vec![own],
        false => vec![own, "planner/queue~Atlas".to_string()],
    };
    assert_eq!(done.ranges_read, expected);
}

#[tokio::test]
async fn a_step_of_a_run_reads_and_writes_only_its_job() {
    let n = Net::fleet().await;
    let (id, _) = n.planned("Atlas:Navigate;Atlas:Grasp;Atlas:Deposit").await;
    let done = n.complete(&id, 0).await;
    // The roster too (is the caller a vendor's robot?), which no step end writes.
    assert_eq!(
        done.keys_read,
        ["planner/roster".to_string(), format!("planner/job~{id}")]
    );
    assert!(done.ranges_read.is_empty(), "{:?}", done.ranges_read);
    assert_eq!(done.attempted_writes, 1, "the job, not the robot");
    // Queries show the robot as of the job all the same.
    let robot = n.robot("atlas-1").await;
    assert_eq!(robot["current"]["stepIndex"], 1);
    assert_eq!(robot["completedSteps"], 1);
    let listed = n.query("planner", "ListRobots", &[]).await;
    let listed = listed
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == "atlas-1")
        .unwrap()
        .clone();
    assert_eq!(listed, robot);
    n.complete(&id, 1).await;
    n.complete(&id, 2).await;
    let robot = n.robot("atlas-1").await;
    assert!(robot.get("current").is_none());
    assert_eq!(robot["completedSteps"], 3);
}

/// The Atlas a new waiting step of request `id` is bound to while atlas-1 and atlas-2 are both
/// in service: the planner's FNV-1a of the request id over the instances in id order.
fn bound_atlas(id: &str) -> &'static str {
    let hash = id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    ["atlas-1", "atlas-2"][(hash % 2) as usize]
}

#[tokio::test]
async fn a_robot_with_nothing_waiting_for_it_takes_the_oldest_waiting_step_of_its_type() {
    let n = Net::fleet().await;
    let [_a, b] = atlas_jobs(&n).await;
    assert_eq!(n.assignee(&b, 0).await, "atlas-2");
    // Steps wait, each bound to an Atlas by its request id, until both Atlases have some.
    let mut waiting: Vec<(String, &str)> = Vec::new();
    while !["atlas-1", "atlas-2"]
        .iter()
        .all(|r| waiting.iter().any(|(_, bound)| bound == r))
    {
        n.net.advance(1);
        let id = n.planned("Atlas:Navigate").await.0;
        waiting.push((id.clone(), bound_atlas(&id)));
    }
    // atlas-2 works through them while atlas-1 stays busy: its own first, oldest first, then
    // the oldest of the type, though bound to the busy atlas-1.
    let (own, others): (Vec<_>, Vec<_>) = waiting.iter().partition(|(_, r)| *r == "atlas-2");
    let mut current = b;
    for (id, bound) in own.into_iter().chain(others) {
        let done = n.complete(&current, 0).await;
        assert_eq!(n.assignee(id, 0).await, "atlas-2", "bound to {bound}");
        let ranges: &[&str] = match *bound {
            "atlas-2" => &["planner/queue~Atlas~atlas-2"],
            _ => &["planner/queue~Atlas~atlas-2", "planner/queue~Atlas"],
        };
        assert_eq!(done.ranges_read, ranges, "taking {id}, bound to {bound}");
        current = id.clone();
    }
}

#[tokio::test]
async fn steps_waiting_for_a_robot_leaving_service_go_to_one_in_service() {
    let n = Net::fleet().await;
    let [a, b, c] = atlas_jobs(&n).await;
    assert_eq!(n.assignee(&a, 0).await, "atlas-1");
    // c waits for atlas-1, which is taken out of service: c moves to atlas-2.
    n.set_availability(&fleet_admin(), "atlas-1", "false").await;
    n.complete(&a, 0).await;
    assert_eq!(n.job(&c).await["steps"][0]["status"], "WAITING");
    n.complete(&b, 0).await;
    assert_eq!(n.assignee(&c, 0).await, "atlas-2");

    // With no Atlas in service a step waits bound to one out of service; an Atlas coming back
    // into service takes it over, before the steps bound to it later.
    n.set_availability(&fleet_admin(), "atlas-2", "false").await;
    n.net.advance(1);
    let (d, _) = n.planned("Atlas:Navigate").await;
    assert_eq!(n.job(&d).await["steps"][0]["status"], "WAITING");
    n.set_availability(&fleet_admin(), "atlas-2", "true").await;
    n.net.advance(1);
    let (e, _) = n.planned("Atlas:Navigate").await;
    n.complete(&c, 0).await;
    assert_eq!(n.assignee(&d, 0).await, "atlas-2");
    assert_eq!(n.job(&e).await["steps"][0]["status"], "WAITING");
}

/// Every step rewrites the whole job: results that add up past the cap are refused with what to
/// do, long before the job's record could outgrow an orderer's block.
#[tokio::test]
async fn a_job_cannot_grow_past_its_cap_one_result_at_a_time() {
    let n = Net::fleet().await;
    let (id, _) = n.planned(&vec!["Vulcan:Cut"; 20].join(";")).await;
    let result = format!(r#"{{"log":"{}"}}"#, "x".repeat(16_000));
    let mut step = 0;
    let refusal = loop {
        let r = n
            .submit(
                "planner",
                &robot("vulcan-1"),
                "CompleteTask",
                &[&id, &step.to_string(), &result],
            )
            .await;
        match r.result {
            Ok(_) => step += 1,
            Err(e) => break e,
        }
    };
    assert_eq!(
        step, 16,
        "16 results of 16 000 bytes fit in 256 KiB, a 17th does not"
    );
    assert!(
        refusal.contains("bytes of results, above the 262144 a job may hold"),
        "{refusal}"
    );
    assert!(refusal.contains("report a shorter result"), "{refusal}");
    n.ok(
        "planner",
        &robot("vulcan-1"),
        "CompleteTask",
        &[&id, &step.to_string(), "{}"],
    )
    .await;
}

/// The fleet bounds how much of its robots' time one plan may claim: longer answers are invalid
/// (so they never win) and the limit reaches every reader through GetCatalog.
#[tokio::test]
async fn the_fleet_admin_sets_the_plan_length_limit_and_longer_answers_never_win() {
    let n = Net::fleet().await;
    assert_eq!(
        n.query("planner", "GetCatalog", &[])
            .await
            .get("maxPlanSteps"),
        None
    );
    for who in [user(), robot("atlas-1")] {
        n.refused(
            "planner",
            &who,
            "SetPlanLimit",
            &["2"],
            "only an admin of FleetMSP may set the plan-length limit",
        )
        .await;
    }
    for bad in ["0", "1025", "many"] {
        n.refused(
            "planner",
            &fleet_admin(),
            "SetPlanLimit",
            &[bad],
            "give 1 to 1024, or empty for the default 64",
        )
        .await;
    }
    let r = n
        .ok("planner", &fleet_admin(), "SetPlanLimit", &["2"])
        .await;
    assert_eq!(r.json()["maxPlanSteps"], 2);
    assert_eq!(
        n.query("planner", "GetCatalog", &[]).await["maxPlanSteps"],
        2
    );
    let id = n.intent("navigate, photograph and measure").await;
    let three = "Atlas:Navigate;Iris:Photograph;Iris:Measure";
    let report = n.honest_report(&id, &all_answer(three)).await;
    assert_eq!(report["winner"], Value::Null);
    n.submit_plan(&id, &report).await;
    assert_failed_with(&n.request(&id).await, "at most 2 are allowed");
    let (planned, _) = n.planned("Atlas:Navigate;Iris:Photograph").await;
    assert_eq!(n.job(&planned).await["status"], "RUNNING");
    let r = n.ok("planner", &fleet_admin(), "SetPlanLimit", &[""]).await;
    assert_eq!(r.json()["maxPlanSteps"], 64);
    assert_eq!(
        n.query("planner", "GetCatalog", &[])
            .await
            .get("maxPlanSteps"),
        None
    );
}

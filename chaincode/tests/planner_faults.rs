//! PlannerSC in memory when robots fail, stall or leave: a failed step moves to another free
//! instance (at most three tries) or fails its job, an expired step is reassigned by the
//! transaction clock and the late robot taken out of service, and availability is the fleet
//! admin's or the robot's own to set. (Registry, catalog and scheduling: `planner.rs`.)

mod common;

use common::*;
use serde_json::Value;

#[tokio::test]
async fn a_failed_step_moves_to_another_free_instance_or_fails_the_job() {
    let n = Net::fleet().await;
    let (id, _) = n
        .planned("Atlas:Navigate;Atlas:Grasp;Iris:Photograph")
        .await;
    #[rustfmt::skip] // one refusal a row
    n.refuses("planner", "FailTask", &[
        (&robot("atlas-1"), &[&id, "0", " "], "the reason is empty"),
        (&robot("atlas-2"), &[&id, "0", "blocked"], "is assigned to robot atlas-1, not to atlas-2"),
    ])
    .await;
    let r = n
        .fail_task(&robot("atlas-1"), &id, "0", "wheel stuck")
        .await;
    let event = r.event.unwrap();
    assert_eq!(event.name, "TaskAssigned");
    assert_eq!(
        assignments(&event.json()),
        vec![(id.clone(), 0, "atlas-2".to_string())]
    );
    assert_eq!(
        event.json()["reason"],
        "step 0 (Atlas:Navigate) failed on atlas-1: wheel stuck"
    );
    let job = n.job(&id).await;
    assert_eq!(job["steps"][0]["attempts"][0]["outcome"], "FAILED");
    assert_eq!(job["steps"][0]["attempts"][0]["reason"], "wheel stuck");
    assert_eq!(n.robot("atlas-1").await["status"], "IDLE");

    // Step 1 continues atlas-2's run: it cannot move, so its failure fails the job.
    n.complete(&id, 0).await;
    let r = n.fail_task(&robot("atlas-2"), &id, "1", "dropped it").await;
    let event = r.event.unwrap();
    assert_eq!(event.name, "JobFailed");
    assert_eq!(
        event.json()["reason"],
        "step 1 (Atlas:Grasp) failed on atlas-2: dropped it; not re-assigned: it continues a run of Atlas steps whose work atlas-2 holds"
    );
    assert_eq!(n.job(&id).await["status"], "FAILED");
    assert_eq!(n.robot("atlas-2").await["status"], "IDLE");
    n.complete_refused(
        &robot("atlas-2"),
        &id,
        "1",
        "is FAILED; its steps can no longer change",
    )
    .await;
}

#[tokio::test]
async fn a_failed_step_with_no_other_free_instance_fails_its_job() {
    let n = Net::fleet().await;
    let (id, _) = n.planned("Vulcan:Cut").await;
    let r = n
        .fail_task(&robot("vulcan-1"), &id, "0", "blade broke")
        .await;
    assert_eq!(r.json()["reason"], "step 0 (Vulcan:Cut) failed on vulcan-1: blade broke; not re-assigned: no other Vulcan instance is free and in service");
}

#[tokio::test]
async fn a_step_is_tried_at_most_three_times() {
    let n = Net::fleet().await;
    n.register_robot(&fleet_admin(), "atlas-3", "Atlas").await;
    let (id, _) = n.planned("Atlas:Navigate").await;
    // "Another instance" excludes only the one that just failed: the first free other one.
    for expected in ["atlas-2", "atlas-1"] {
        let holder = n.assignee(&id, 0).await;
        let r = n.fail_task(&robot(&holder), &id, "0", "no").await;
        assert_eq!(
            assignments(&r.json()),
            vec![(id.clone(), 0, expected.to_string())]
        );
    }
    // Third failure: atlas-2 and atlas-3 are free, but the step has had its three tries.
    let r = n.fail_task(&robot("atlas-1"), &id, "0", "no").await;
    assert_eq!(r.event.as_ref().unwrap().name, "JobFailed");
    assert!(r.json()["reason"]
        .as_str()
        .unwrap()
        .ends_with("not re-assigned: it has been tried 3 times"));
}

#[tokio::test]
async fn an_expired_step_is_reassigned_by_the_transaction_clock_and_the_late_robot_taken_out_of_service(
) {
    let n = Net::fleet().await;
    let (id, _) = n.planned("Atlas:Navigate;Iris:Photograph").await;
    n.net.advance(60);
    let not_expired = format!("step 0 (Atlas:Navigate) of job {id} is due at 2026-06-18T07:49:16Z, 0 s from now by this peer's clock (2026-06-18T07:49:16Z); it has not expired");
    #[rustfmt::skip] // one refusal a row
    n.refuses("planner", "ExpireTask", &[
        (&robot("iris-1"), &[&id, "0"], &not_expired),
        (&robot("iris-1"), &[&id, "1"], "step 1 is not the current step"),
    ])
    .await;
    n.net.advance(1);
    let r = n.expire_task(&robot("iris-1"), &id, "0").await;
    let event = r.event.unwrap();
    assert_eq!(event.name, "TaskAssigned");
    assert_eq!(
        assignments(&event.json()),
        vec![(id.clone(), 0, "atlas-2".to_string())]
    );
    let late = n.robot("atlas-1").await;
    assert_eq!(
        (late["available"].clone(), late["status"].clone()),
        (Value::Bool(false), Value::from("IDLE"))
    );
    assert_eq!(
        late["unavailableReason"],
        format!("missed the deadline of step 0 of job {id}")
    );
    assert_eq!(
        n.job(&id).await["steps"][0]["attempts"][0]["outcome"],
        "EXPIRED"
    );
    // The late robot's report no longer counts.
    n.complete_refused(
        &robot("atlas-1"),
        &id,
        "0",
        "is assigned to robot atlas-2, not to atlas-1",
    )
    .await;
    // With no Atlas left in service, the next expiry fails the job instead of waiting forever.
    n.net.advance(61);
    let r = n.expire_task(&robot("iris-1"), &id, "0").await;
    assert_eq!(r.event.unwrap().name, "JobFailed");
    assert_eq!(n.job(&id).await["status"], "FAILED");
}

#[tokio::test]
async fn a_waiting_step_has_no_deadline_to_expire() {
    let n = Net::fleet().await;
    let (_, _) = n.planned("Vulcan:Cut").await;
    let (waiting, _) = n.planned("Vulcan:Join").await;
    n.net.advance(3600);
    n.expire_task_refused(
        &fleet_admin(),
        &waiting,
        "0",
        "is WAITING; only an ASSIGNED step has a deadline",
    )
    .await;
}

#[tokio::test]
async fn availability_is_set_by_the_fleet_admin_or_the_robot_itself() {
    let n = Net::fleet().await;
    n.refuses(
        "planner",
        "SetRobotAvailability",
        &[
            (&robot("atlas-2"), &["atlas-1", "false"], "caller atlas-2-identity@FleetMSP speaks for robot atlas-2, not for atlas-1"),
            (&user(), &["atlas-1", "false"], "only an admin or a robot of FleetMSP (the roster's robot vendors) may change a robot's availability"),
            (&fleet_admin(), &["atlas-1", "maybe"], "available must be true or false"),
            (&fleet_admin(), &["atlas-9", "false"], "robot atlas-9 is not registered"),
        ],
    )
    .await;
    n.set_availability(&robot("vulcan-1"), "vulcan-1", "false")
        .await;
    let (id, r) = n.planned("Vulcan:Paint").await;
    assert!(
        assignments(&r.json()).is_empty(),
        "the only Vulcan is out of service"
    );
    let r = n.set_availability(&fleet_admin(), "vulcan-1", "true").await;
    let event = r.event.unwrap();
    assert_eq!(event.name, "TaskAssigned");
    assert_eq!(
        assignments(&event.json()),
        vec![(id.clone(), 0, "vulcan-1".to_string())]
    );
    assert_eq!(n.robot("vulcan-1").await["available"], true);
}

#[tokio::test]
async fn a_robot_taken_out_of_service_mid_run_finishes_its_run_then_takes_no_work() {
    let n = Net::fleet().await;
    let (id, _) = n.planned("Atlas:Grasp;Atlas:Deposit;Iris:Measure").await;
    n.set_availability(&fleet_admin(), "atlas-1", "false").await;
    n.complete(&id, 0).await;
    assert_eq!(n.assignee(&id, 1).await, "atlas-1", "it holds the object");
    n.complete(&id, 1).await;
    let (next, _) = n.planned("Atlas:Navigate").await;
    assert_eq!(n.assignee(&next, 0).await, "atlas-2");
}

#[tokio::test]
async fn a_newly_registered_instance_takes_a_waiting_step() {
    let n = Net::fleet().await;
    let (_, _) = n.planned("Iris:ScanQR").await;
    let (waiting, _) = n.planned("Iris:Measure").await;
    let r = n.register_robot(&fleet_admin(), "iris-2", "Iris").await;
    assert_eq!(
        assignments(&r.json()),
        vec![(waiting.clone(), 0, "iris-2".to_string())]
    );
    assert_eq!(r.event.unwrap().name, "TaskAssigned");
}

//! Robot DApps over the in-memory channel with the real contracts.

mod common;

use common::{wait_for_status, wait_until, Fleet, Recorder, GRACE, ROBOTS};
use skillchain_api::planner;
use skillchain_client::memory::Fault;
use skillchain_client::{ErrorKind, Stage};
use skillchain_robot_dapp::executor::{Command, Simulated};
use std::time::Duration;

/// How long a step of the simulated and the recording executors takes, where a test needs no
/// other length.
const STEP: Duration = Duration::from_millis(10);

/// The reports a robot submits, which the faults of these tests meet.
const REPORTS: &[&str] = &[planner::COMPLETE_TASK, planner::FAIL_TASK];

fn robot_ids(job: &serde_json::Value) -> Vec<String> {
    job["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["robotId"].as_str().unwrap_or_default().to_string())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_run_step_by_step_on_four_robot_dapps() {
    let fleet = Fleet::new().await;
    let recorder = Recorder::new(Duration::from_millis(30));
    let mut dapps = Vec::new();
    for (id, _) in ROBOTS {
        let state = fleet.state(id);
        dapps.push(
            fleet
                .start(common::robot(id), id, &state, recorder.clone(), GRACE, None)
                .await,
        );
    }
    let a = fleet
        .plan(
            "fetch the part, weld it, photograph it, put it back",
            "Atlas:Navigate;Atlas:Grasp;Vulcan:Join;Iris:Photograph;Atlas:Deposit",
        )
        .await;
    let b = fleet
        .plan("measure the bay", "Atlas:Navigate;Iris:Measure")
        .await;
    let job_a = wait_for_status(&fleet, &a, "COMPLETED").await;
    let job_b = wait_for_status(&fleet, &b, "COMPLETED").await;

    for (id, job, steps) in [(&a, &job_a, 5), (&b, &job_b, 2)] {
        let runs: Vec<_> = recorder
            .runs()
            .into_iter()
            .filter(|r| &r.request_id == id)
            .collect();
        let order: Vec<usize> = runs.iter().map(|r| r.step_index).collect();
        assert_eq!(
            order,
            (0..steps).collect::<Vec<_>>(),
            "each step once, in order"
        );
        assert!(runs.iter().all(|r| r.finished && !r.resumed));
        let by: Vec<String> = runs.iter().map(|r| r.robot_id.clone()).collect();
        assert_eq!(by, robot_ids(job));
        for step in job["steps"].as_array().unwrap() {
            assert_eq!(step["status"], "COMPLETED");
            assert_eq!(step["attempts"].as_array().unwrap().len(), 1);
            assert_eq!(step["result"]["by"], step["robotId"]);
        }
    }
    // Job a keeps its Atlas run on one instance; job b, committed while it was busy, got the other.
    assert_eq!(robot_ids(&job_a)[..2], ["atlas-1", "atlas-1"]);
    assert_eq!(robot_ids(&job_a)[2..4], ["vulcan-1", "iris-1"]);
    assert_eq!(robot_ids(&job_b), ["atlas-2", "iris-1"]);
    for dapp in dapps {
        dapp.shutdown().await;
    }
    for (id, _) in ROBOTS {
        assert_eq!(fleet.journaled(id), None, "{id} has nothing pending");
        assert!(fleet.state(id).join("oracle.checkpoint.json").exists());
        assert!(fleet.state(id).join("planner.checkpoint.json").exists());
    }
}

/// Starts DApps with simulated [`STEP`]-long steps for every robot but `except`.
async fn start_others(fleet: &Fleet, except: &str) -> Vec<common::Running> {
    let mut running = Vec::new();
    for (id, _) in ROBOTS.iter().filter(|(id, _)| *id != except) {
        let sim = std::sync::Arc::new(Simulated::new(&[], STEP));
        running.push(
            fleet
                .start(common::robot(id), id, &fleet.state(id), sim, GRACE, None)
                .await,
        );
    }
    running
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dapp_killed_mid_step_resumes_the_step_without_repeating_it() {
    let fleet = Fleet::new().await;
    let _others = start_others(&fleet, "vulcan-1").await;
    let recorder = Recorder::new(STEP);
    recorder.hold(1);
    let vulcan = fleet.start_robot("vulcan-1", recorder.clone(), GRACE).await;
    let id = fleet
        .plan(
            "cut and check",
            "Atlas:Navigate;Vulcan:Cut;Vulcan:Join;Iris:ScanQR",
        )
        .await;
    wait_until("vulcan-1 is cutting", async || {
        recorder.count(&id, 1) == (1, 0)
    })
    .await;
    vulcan.abort().await;
    let entry = fleet.journaled("vulcan-1").expect("the step is journaled");
    assert_eq!((entry.key.step_index, entry.outcome), (1, None));

    recorder.release(1);
    let vulcan = fleet.start_robot("vulcan-1", recorder.clone(), GRACE).await;
    let job = wait_for_status(&fleet, &id, "COMPLETED").await;
    let runs = recorder.runs();
    let cut: Vec<_> = runs.iter().filter(|r| r.step_index == 1).collect();
    assert_eq!(cut.len(), 2, "{runs:?}");
    assert!(
        !cut[0].finished && !cut[0].resumed,
        "the killed run never finished"
    );
    assert!(cut[1].finished && cut[1].resumed, "the restart resumed it");
    assert_eq!(recorder.count(&id, 2), (1, 1), "the next step ran once");
    for step in job["steps"].as_array().unwrap() {
        assert_eq!(step["attempts"].as_array().unwrap().len(), 1, "{step}");
    }
    vulcan.shutdown().await;
    assert_eq!(fleet.journaled("vulcan-1"), None);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_step_finished_but_not_reported_is_reported_after_a_restart_not_executed_again() {
    let fleet = Fleet::new().await;
    let _others = start_others(&fleet, "iris-1").await;
    let (recorder, iris) = fleet.start_recorded("iris-1", STEP).await;
    // The first report is lost in transit (transient), the second never comes back: killed there.
    iris.channel.fault_next(
        REPORTS,
        [
            Fault::fail(Stage::Endorse, ErrorKind::Transient, "peer unavailable"),
            Fault::HangBeforeCommit,
        ],
    );
    let id = fleet
        .plan("scan then measure", "Iris:ScanQR;Atlas:Navigate")
        .await;
    wait_until("iris-1 finished the scan", async || {
        fleet
            .journaled("iris-1")
            .is_some_and(|e| e.outcome.is_some())
    })
    .await;
    tokio::time::sleep(Duration::from_millis(400)).await; // the retry is under way
    iris.abort().await;
    assert_eq!(fleet.job(&id).await["steps"][0]["status"], "ASSIGNED");

    let iris = fleet.start_robot("iris-1", recorder.clone(), GRACE).await;
    let job = wait_for_status(&fleet, &id, "COMPLETED").await;
    assert_eq!(
        recorder.count(&id, 0),
        (1, 1),
        "executed once, reported after the restart"
    );
    assert_eq!(job["steps"][0]["result"]["by"], "iris-1");
    iris.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_report_committed_just_before_a_crash_is_neither_sent_again_nor_re_executed() {
    let fleet = Fleet::new().await;
    let _others = start_others(&fleet, "atlas-1").await;
    let (recorder, atlas) = fleet.start_recorded("atlas-1", STEP).await;
    atlas.channel.fault_next(REPORTS, [Fault::HangAfterCommit]);
    let id = fleet
        .plan("go and look", "Atlas:Navigate;Iris:Photograph")
        .await;
    wait_until("step 0 is committed", async || {
        fleet.job(&id).await["steps"][0]["status"] == "COMPLETED"
    })
    .await;
    atlas.abort().await;
    assert!(
        fleet.journaled("atlas-1").is_some(),
        "not cleared before the crash"
    );
    let atlas = fleet.start_robot("atlas-1", recorder.clone(), GRACE).await;
    wait_until("the stale entry is dropped", async || {
        fleet.journaled("atlas-1").is_none()
    })
    .await;
    let job = wait_for_status(&fleet, &id, "COMPLETED").await;
    assert_eq!(recorder.count(&id, 0), (1, 1));
    assert_eq!(job["steps"][0]["attempts"].as_array().unwrap().len(), 1);
    atlas.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failing_command_fails_the_task_with_its_stderr() {
    let fleet = Fleet::new().await;
    let _others = start_others(&fleet, "vulcan-1").await;
    let runs = fleet.dir.path().join("runs.txt");
    let command = Command::new(format!(
        "echo \"$SKILLCHAIN_REQUEST_ID $SKILLCHAIN_STEP_INDEX $SKILLCHAIN_ROBOT_ID $SKILLCHAIN_SKILL\" >> {}; echo 'torch offline' >&2; exit 3",
        runs.display()
    ));
    let vulcan = fleet
        .start_robot("vulcan-1", std::sync::Arc::new(command), GRACE)
        .await;
    let id = fleet.plan("weld it", "Atlas:Navigate;Vulcan:Join").await;
    let job = wait_for_status(&fleet, &id, "FAILED").await;
    let attempt = &job["steps"][1]["attempts"][0];
    assert_eq!(attempt["robotId"], "vulcan-1");
    assert_eq!(attempt["outcome"], "FAILED");
    let reason = attempt["reason"].as_str().unwrap();
    assert!(
        reason.ends_with("exited with status 3: torch offline"),
        "{reason}"
    );
    assert!(
        job["failReason"]
            .as_str()
            .unwrap()
            .contains("torch offline"),
        "{job}"
    );
    let lines = std::fs::read_to_string(&runs).unwrap();
    assert_eq!(lines, format!("{id} 1 vulcan-1 Join\n"), "run exactly once");
    vulcan.shutdown().await;
    assert_eq!(fleet.journaled("vulcan-1"), None);
}

/// iris-1 runs `command` for a one-step ScanQR job; the request id and the step's result.
async fn scan_with(command: &str) -> (String, serde_json::Value) {
    let fleet = Fleet::new().await;
    let iris = fleet
        .start_robot("iris-1", std::sync::Arc::new(Command::new(command)), GRACE)
        .await;
    let id = fleet.plan("read the label", "Iris:ScanQR").await;
    let job = wait_for_status(&fleet, &id, "COMPLETED").await;
    iris.shutdown().await;
    (id, job["steps"][0]["result"].clone())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_command_completes_the_task_with_its_output() {
    let (id, result) = scan_with(
        r#"echo scanning; echo "{\"qr\":\"$SKILLCHAIN_REQUEST_ID/$SKILLCHAIN_STEP_INDEX\"}""#,
    )
    .await;
    assert_eq!(result["executor"], "command");
    assert_eq!(result["output"]["qr"], format!("{id}/0"));
    assert!(result["stdoutTail"]
        .as_str()
        .unwrap()
        .starts_with("scanning\n"));
}

/// A command whose last line nests deeper than the ledger takes still completes its step: the
/// planner would refuse the whole result, so the output is left out and the result says why.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_command_output_nested_too_deep_is_left_out_and_the_step_completes() {
    let deep = format!(r#"{{"a":{}{}}}"#, "[".repeat(40), "]".repeat(40));
    let (_, result) = scan_with(&format!("echo '{deep}'")).await;
    assert!(result.get("output").is_none(), "{result}");
    assert!(result["outputLeftOut"]
        .as_str()
        .unwrap()
        .contains("nests 42 deep in the result; the ledger takes at most 16"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_step_of_another_robot_is_not_executed_and_an_expired_one_is_dropped() {
    let (fleet, second, atlas2) = Fleet::with_recorded("atlas-2", STEP).await;
    let id = fleet.plan("go", "Atlas:Navigate").await;
    let commit_block = fleet.net.events().len() as u64;
    wait_until("atlas-2 has seen the plan", async || {
        std::fs::read_to_string(fleet.state("atlas-2").join("oracle.checkpoint.json"))
            .is_ok_and(|t| t.contains(&format!("\"block\":{commit_block}")))
    })
    .await;
    assert_eq!(fleet.job(&id).await["steps"][0]["robotId"], "atlas-1");
    assert!(
        second.runs().is_empty(),
        "atlas-2 must not run atlas-1's step"
    );

    // atlas-1 starts it and stalls; the step expires and moves to atlas-2.
    let first = Recorder::new(STEP);
    first.hold(0);
    let atlas1 = fleet.start_robot("atlas-1", first.clone(), GRACE).await;
    wait_until("atlas-1 is moving", async || first.count(&id, 0) == (1, 0)).await;
    fleet.expire_first_step(&id).await;
    let job = wait_for_status(&fleet, &id, "COMPLETED").await;
    assert_eq!(job["steps"][0]["robotId"], "atlas-2");
    assert_eq!(second.count(&id, 0), (1, 1));

    // atlas-1 finally arrives: its report is refused and the step dropped, not retried.
    first.release(0);
    wait_until("atlas-1 dropped the step", async || {
        first.count(&id, 0) == (1, 1) && fleet.journaled("atlas-1").is_none()
    })
    .await;
    let job = fleet.job(&id).await;
    assert_eq!(job["steps"][0]["attempts"][0]["outcome"], "EXPIRED");
    assert_eq!(job["steps"][0]["attempts"][1]["outcome"], "COMPLETED");
    atlas1.shutdown().await;
    atlas2.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refused_report_is_neither_retried_nor_re_executed() {
    let fleet = Fleet::new().await;
    // An identity that names the robot but lacks the robot role: the planner refuses its reports.
    let wrong = common::caller("FleetMSP", "atlas-1", "admin", Some("atlas-1"));
    let recorder = Recorder::new(STEP);
    let atlas = fleet
        .start(
            wrong,
            "atlas-1",
            &fleet.state("atlas-1"),
            recorder.clone(),
            GRACE,
            None,
        )
        .await;
    let id = fleet.plan("go", "Atlas:Navigate").await;
    wait_until("the refusal is journaled", async || {
        fleet
            .journaled("atlas-1")
            .is_some_and(|e| e.refused.is_some())
    })
    .await;
    let refused = fleet.journaled("atlas-1").unwrap().refused.unwrap();
    assert!(refused.contains(planner::COMPLETE_TASK), "{refused}");
    // More events naming atlas-1 do not make it run the step again.
    fleet.plan("go again", "Atlas:Navigate").await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_eq!(recorder.count(&id, 0), (1, 1));
    // Once the step expires the stale entry goes.
    fleet.expire_first_step(&id).await;
    wait_until("the entry is dropped", async || {
        fleet.journaled("atlas-1").is_none()
    })
    .await;
    assert_eq!(recorder.runs().len(), 1);
    atlas.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_finishes_the_step_under_way_within_the_grace_period_and_starts_no_other() {
    let (fleet, recorder, atlas) =
        Fleet::with_recorded("atlas-1", Duration::from_millis(300)).await;
    let id = fleet.plan("fetch", "Atlas:Navigate;Atlas:Grasp").await;
    wait_until("atlas-1 is moving", async || {
        recorder.count(&id, 0) == (1, 0)
    })
    .await;
    atlas.shutdown().await;
    let job = fleet.job(&id).await;
    assert_eq!(job["steps"][0]["status"], "COMPLETED");
    assert_eq!(job["steps"][1]["status"], "ASSIGNED");
    assert_eq!(recorder.count(&id, 1), (0, 0), "no new step after shutdown");

    // Without grace the step under way is interrupted and stays journaled for the next start.
    let atlas = fleet
        .start_robot("atlas-1", recorder.clone(), Duration::ZERO)
        .await;
    wait_until("atlas-1 is grasping", async || {
        recorder.count(&id, 1) == (1, 0)
    })
    .await;
    atlas.shutdown().await;
    let entry = fleet.journaled("atlas-1").unwrap();
    assert_eq!((entry.key.step_index, entry.outcome), (1, None));
    let atlas = fleet.start_robot("atlas-1", recorder.clone(), GRACE).await;
    wait_for_status(&fleet, &id, "COMPLETED").await;
    assert_eq!(recorder.count(&id, 1), (2, 1));
    atlas.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lost_event_stream_is_reopened_from_the_checkpoints() {
    let (fleet, recorder, iris) = Fleet::with_recorded("iris-1", STEP).await;
    let first = fleet.plan("scan", "Iris:ScanQR").await;
    wait_for_status(&fleet, &first, "COMPLETED").await;
    fleet.events.disconnect();
    let second = fleet.plan("measure", "Iris:Measure").await;
    wait_for_status(&fleet, &second, "COMPLETED").await;
    assert_eq!(recorder.count(&first, 0), (1, 1));
    assert_eq!(recorder.count(&second, 0), (1, 1));
    iris.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dapp_started_after_its_step_was_assigned_runs_it_on_a_quiet_network() {
    // The event streams open only with the next event (as the Fabric Gateway's do) and nothing
    // else happens on the channel: the start-up reconcile alone must find the step.
    let fleet = Fleet::new().await;
    let id = fleet.plan("look at the crate", "Iris:Photograph").await;
    let recorder = Recorder::new(STEP);
    let iris = fleet.start_robot("iris-1", recorder.clone(), GRACE).await;
    let job = wait_for_status(&fleet, &id, "COMPLETED").await;
    assert_eq!(robot_ids(&job), ["iris-1"]);
    assert_eq!(recorder.count(&id, 0), (1, 1), "run once, finished");
    iris.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_gone_for_good_loses_its_step_to_a_free_instance_or_fails_the_job() {
    let fleet = Fleet::new().await;
    // atlas-1 and vulcan-1 take steps and never come back: they have no DApp at all.
    let waiting = fleet.plan("go to the dock", "Atlas:Navigate").await;
    assert_eq!(fleet.job(&waiting).await["steps"][0]["robotId"], "atlas-1");
    // atlas-2's DApp starts afterwards: it finds atlas-1's step among the running jobs.
    let recorder = Recorder::new(STEP);
    let atlas2 = fleet
        .start(
            common::robot("atlas-2"),
            "atlas-2",
            &fleet.state("atlas-2"),
            recorder.clone(),
            GRACE,
            Some(Duration::ZERO),
        )
        .await;
    // vulcan-1's step is planned while it watches: it hears of it in PlanCommitted.
    let cut = fleet.plan("cut the sheet", "Vulcan:Cut").await;
    assert_eq!(fleet.job(&cut).await["steps"][0]["robotId"], "vulcan-1");
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(
        fleet.job(&waiting).await["steps"][0]["status"],
        "ASSIGNED",
        "expired before its deadline"
    );

    // Past the 60 s deadlines: atlas-1's step moves to atlas-2, which does it; no other Vulcan
    // exists, so the cut fails, saying why.
    fleet.net.advance(61);
    let done = wait_for_status(&fleet, &waiting, "COMPLETED").await;
    let step = &done["steps"][0];
    assert_eq!(step["robotId"], "atlas-2");
    assert_eq!(step["attempts"][0]["outcome"], "EXPIRED");
    assert_eq!(step["attempts"][1]["outcome"], "COMPLETED");
    assert_eq!(recorder.count(&waiting, 0), (1, 1));
    let failed = wait_for_status(&fleet, &cut, "FAILED").await;
    assert!(
        failed["failReason"]
            .as_str()
            .unwrap()
            .contains("no other Vulcan instance is free and in service"),
        "{failed}"
    );
    let gone = fleet.query(planner::GET_ROBOT, &["atlas-1"]).await;
    assert_eq!(gone["available"], false, "{gone}");
    assert!(
        gone["unavailableReason"]
            .as_str()
            .unwrap()
            .contains("missed the deadline"),
        "{gone}"
    );
    atlas2.shutdown().await;
}

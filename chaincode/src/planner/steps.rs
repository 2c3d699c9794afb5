//! The planner's step handlers: assigning a plan, a step's completion, failure and expiry, and
//! the job queries.

use super::cache::Scheduler;
use super::keys::{job_key, JOB, JOB_BY_STATUS, RUNNING_JOB};
use super::policy::end_attempt;
use super::robots::{all_robot_types, catalog_entry, plan_limit};
use super::{PlannerContract, MAX_JOB_RESULT_BYTES, MAX_PLAN_JSON_BYTES};
use crate::contract::{
    check_id, check_reason, check_stored_json, decode, decoded_page, json, not_before,
    status_page_args, Args, Outcome, Refusal,
};
use crate::identity::{require, require_owner, require_requester};
use crate::ledger::TxContext;
use crate::refuse;
use crate::roster::{require_member, require_vendor, RosterAt};
use serde::Deserialize;
use skillchain_api::events::{JOB_COMPLETED, JOB_FAILED, TASK_ASSIGNED, TASK_COMPLETED};
use skillchain_api::identity::{Caller, ORACLE};
use skillchain_api::planner::{
    AttemptOutcome, Job, JobStatus, JobStep, JobUpdate, RunningJobs, StepStatus,
    DEFAULT_DEADLINE_SECONDS, MAX_RESULT_BYTES,
};
use skillchain_api::Page;
use skillchain_plan::{parse_plan, Catalog};

/// Commits the scheduler's changes and emits `event`: what became of step `index` of job
/// `request_id` (the job's status after it, the robot, why), with the steps the commit assigned.
async fn commit_and_emit(
    ledger: &dyn TxContext,
    s: Scheduler<'_>,
    event: &str,
    (request_id, index): (&str, usize),
    job_status: JobStatus,
    robot_id: Option<String>,
    reason: Option<String>,
) -> Outcome<Vec<u8>> {
    let update = JobUpdate {
        request_id: request_id.to_string(),
        job_status,
        step_index: Some(index),
        robot_id,
        reason,
        assignments: s.commit().await?,
    };
    let payload = json(&update)?;
    ledger.set_event(event, payload.clone())?;
    Ok(payload)
}

/// `planJson` of `AssignPlan`: the plan, who asked for it (whose running jobs it counts
/// against; absent from an oracle that predates job quotas) and, when the requester approved
/// it (the oracle's `ApproveIntent`), who did.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
struct PlanInput {
    plan: String,
    #[serde(default)]
    requester: String,
    #[serde(default)]
    requester_msp: String,
    #[serde(default)]
    approved_by: Option<String>,
}

/// Who may be the caller of an `AssignPlan` that the oracle chaincode makes: an oracle node
/// (its SubmitPlan or FinalizePlan, after verifying the report), or, for a plan the oracle
/// stored verified and its requester now approves (`ApproveIntent`), that requester or an admin
/// of its org, named as the approver.
fn require_assigner(caller: &Caller, input: &PlanInput) -> Outcome<()> {
    let Some(approver) = &input.approved_by else {
        return require(caller, ORACLE, "assign a plan");
    };
    if *approver != caller.name() {
        refuse!(
            "planJson says the plan was approved by {approver}, but the caller is {}; an approval assigns a plan as its approver",
            caller.name()
        );
    }
    require_requester(
        caller,
        (&input.requester, &input.requester_msp),
        "approve a plan of this request",
    )
}

impl PlannerContract {
    pub(super) async fn assign_plan(
        &self,
        ledger: &dyn TxContext,
        args: &[Vec<u8>],
    ) -> Outcome<Vec<u8>> {
        let a = Args::expect(args, &["requestId", "planJson"])?;
        let target = ledger.proposal_chaincode()?;
        if target != self.oracle {
            refuse!(
                "only the {} chaincode may assign a plan (its SubmitPlan and FinalizePlan do, after verifying the report, and its ApproveIntent, for a plan it stored verified); this proposal targets {target}",
                self.oracle
            );
        }
        let request_id = a.text(0, "requestId")?;
        check_id("the request id", request_id)?;
        let input: PlanInput =
            serde_json::from_str(a.json_text(1, "planJson", MAX_PLAN_JSON_BYTES)?).map_err(
                |e| {
                    Refusal(format!(
                        "planJson is not {{\"plan\":\"Robot:Skill;…\"}}: {e}"
                    ))
                },
            )?;
        require_assigner(&ledger.caller()?, &input)?;
        let types = all_robot_types(ledger).await?;
        let catalog = Catalog {
            robot_types: types.iter().map(catalog_entry).collect(),
            max_plan_steps: plan_limit(ledger).await?,
        };
        let plan = parse_plan(&input.plan, &catalog).map_err(|e| {
            Refusal(format!(
                "the plan is not valid against the planner's catalog: {e}"
            ))
        })?;

        let mut s = Scheduler::new(ledger)?;
        if let Some(job) = s.job(request_id).await? {
            refuse!(
                "request {request_id} already has a job (created by tx {})",
                job.created_tx_id
            );
        }
        let job = Job {
            request_id: request_id.to_string(),
            plan: plan.to_text(),
            status: JobStatus::Running,
            current_step: 0,
            steps: plan
                .steps()
                .iter()
                .enumerate()
                .map(|(index, step)| JobStep {
                    index,
                    robot_type: step.robot.clone(),
                    skill: step.skill.clone(),
                    deadline_seconds: types
                        .iter()
                        .find(|t| t.name == step.robot)
                        .and_then(|t| t.skills.iter().find(|k| k.name == step.skill))
                        .map_or(DEFAULT_DEADLINE_SECONDS, |k| k.deadline_seconds),
                    status: StepStatus::Pending,
                    robot_id: None,
                    waiting_since: None,
                    completed_at: None,
                    result: None,
                    attempts: Vec::new(),
                })
                .collect(),
            created_at: s.now,
            created_tx_id: ledger.tx_id(),
            requester: input.requester,
            requester_msp: input.requester_msp,
            finished_at: None,
            fail_reason: None,
        };
        s.put_job(job);
        s.start_step(request_id, 0, None).await?;
        let assignments = s.commit().await?;
        // No event: AssignPlan runs only inside the oracle's transaction, whose event Fabric keeps;
        // the oracle puts this reply, assignments included, into its PlanCommitted event.
        json(&JobUpdate {
            request_id: request_id.to_string(),
            job_status: JobStatus::Running,
            step_index: Some(0),
            robot_id: None,
            reason: None,
            assignments,
        })
    }
}

/// A robot's report of its step (`CompleteTask`, `FailTask`): the step, checked to be the
/// caller's, and the report's third argument.
struct StepReport<'a> {
    scheduler: Scheduler<'a>,
    request_id: &'a str,
    robot_id: String,
    job: Job,
    index: usize,
    detail: &'a str,
}

/// Reads a report `(requestId, stepIndex, detail)` of the step the caller holds ([`assigned_step`]).
async fn step_report<'a>(
    ledger: &'a dyn TxContext,
    args: &'a [Vec<u8>],
    detail: &str,
    action: &str,
) -> Outcome<StepReport<'a>> {
    let a = Args::expect(args, &["requestId", "stepIndex", detail])?;
    let caller = ledger.caller()?;
    let request_id = a.text(0, "requestId")?;
    let mut scheduler = Scheduler::new(ledger)?;
    let (job, index) = assigned_step(
        ledger,
        &mut scheduler,
        &caller,
        request_id,
        a.text(1, "stepIndex")?,
        action,
    )
    .await?;
    Ok(StepReport {
        detail: a.text(2, detail)?,
        robot_id: caller.robot().unwrap_or_default().to_string(),
        scheduler,
        request_id,
        job,
        index,
    })
}

/// Refuses unless step `index` of `job` is ASSIGNED; `tail` ends the refusal with what the
/// caller wanted of it.
fn require_assigned(job: &Job, index: usize, tail: &str) -> Outcome<()> {
    let step = &job.steps[index];
    if step.status != StepStatus::Assigned {
        refuse!(
            "step {index} ({}) of job {} is {}{tail}",
            step.label(),
            job.request_id,
            step.status.as_str()
        );
    }
    Ok(())
}

/// Checks that the caller is the robot assigned to the current step `index` of a running job.
async fn assigned_step(
    ledger: &dyn TxContext,
    s: &mut Scheduler<'_>,
    caller: &Caller,
    request_id: &str,
    index_text: &str,
    action: &str,
) -> Outcome<(Job, usize)> {
    require_vendor(ledger, caller, &["robot"], action).await?;
    let Some(robot_id) = caller.robot() else {
        refuse!("caller {} has no skillchain.robot attribute in its certificate, so it speaks for no robot", caller.name());
    };
    let (job, index) = current_step(s, request_id, index_text).await?;
    require_assigned(&job, index, ", not ASSIGNED")?;
    let step = &job.steps[index];
    let assigned = step.robot_id.as_deref().unwrap_or_default();
    if assigned != robot_id {
        refuse!("step {index} ({}) of job {request_id} is assigned to robot {assigned}, not to {robot_id}", step.label());
    }
    // Another vendor's robot identity may carry the same skillchain.robot name. (The attempt
    // says whose robot it is: the robot's record is not read, so that its step ends collide
    // with nothing else.)
    let org = step
        .attempts
        .last()
        .map(|a| a.org.as_str())
        .unwrap_or_default();
    require_owner(caller, org, robot_id, action)?;
    Ok((job, index))
}

/// The job and its current step `index_text`, which must be the current one of a running job.
async fn current_step(
    s: &mut Scheduler<'_>,
    request_id: &str,
    index_text: &str,
) -> Outcome<(Job, usize)> {
    let job = s.existing_job(request_id).await?;
    if job.status != JobStatus::Running {
        refuse!(
            "job {request_id} is {}; its steps can no longer change",
            job.status.as_str()
        );
    }
    let Ok(index) = index_text.trim().parse::<usize>() else {
        refuse!("stepIndex {index_text:?} is not a step number (steps count from 0)");
    };
    if index >= job.steps.len() {
        refuse!(
            "job {request_id} has {} steps (0 to {}); there is no step {index}",
            job.steps.len(),
            job.steps.len() - 1
        );
    }
    if index != job.current_step {
        let current = &job.steps[job.current_step];
        refuse!(
            "step {index} is not the current step of job {request_id}: steps run in order and the current one is step {} ({}, {})",
            job.current_step,
            current.label(),
            current.status.as_str()
        );
    }
    if let Some(attempt) = job.steps[index].attempts.last() {
        not_before(&s.clocks, attempt.assigned_at, "the step's assignment")?;
    }
    Ok((job, index))
}

pub(super) async fn complete_task(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let StepReport {
        scheduler: mut s,
        request_id,
        robot_id,
        mut job,
        index,
        detail: result_text,
    } = step_report(ledger, args, "resultJson", "complete a task").await?;
    check_stored_json("resultJson", result_text, MAX_RESULT_BYTES)?;
    let result = if result_text.trim().is_empty() {
        serde_json::Value::Null
    } else {
        serde_json::from_str(result_text)
            .map_err(|e| Refusal(format!("resultJson is not JSON: {e}")))?
    };
    let now = s.now;
    let step = &mut job.steps[index];
    step.status = StepStatus::Completed;
    step.completed_at = Some(now);
    step.result = Some(result);
    end_attempt(step, now, AttemptOutcome::Completed, None);
    let results: usize = job
        .steps
        .iter()
        .filter_map(|s| s.result.as_ref())
        .map(|r| r.to_string().len())
        .sum();
    if results > MAX_JOB_RESULT_BYTES {
        refuse!(
            "with this result job {request_id} would hold {results} bytes of results, above the {MAX_JOB_RESULT_BYTES} a job may hold (every step rewrites it): report a shorter result and keep the rest off the ledger (e.g. its hash and where it is stored)"
        );
    }
    let robot_type = job.steps[index].robot_type.clone();
    let last = index + 1 == job.steps.len();
    if last {
        job.status = JobStatus::Completed;
        job.finished_at = Some(now);
    }
    let sticky = !last && job.steps[index + 1].robot_type == robot_type;
    s.put_job(job);
    if sticky {
        s.start_step(request_id, index + 1, Some(&robot_id)).await?;
    } else {
        s.release(&robot_id, &robot_type, index + 1).await?;
        if !last {
            s.start_step(request_id, index + 1, None).await?;
        }
    }
    let (event, job_status) = if last {
        (JOB_COMPLETED, JobStatus::Completed)
    } else {
        (TASK_COMPLETED, JobStatus::Running)
    };
    commit_and_emit(
        ledger,
        s,
        event,
        (request_id, index),
        job_status,
        Some(robot_id),
        None,
    )
    .await
}

pub(super) async fn fail_task(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let StepReport {
        scheduler: mut s,
        request_id,
        robot_id,
        mut job,
        index,
        detail,
    } = step_report(ledger, args, "reason", "fail a task").await?;
    let reason = check_reason(detail, "why the step failed")?;
    end_attempt(
        &mut job.steps[index],
        s.now,
        AttemptOutcome::Failed,
        Some(reason.to_string()),
    );
    let what = format!(
        "step {index} ({}) failed on {robot_id}: {reason}",
        job.steps[index].label()
    );
    let robot_type = job.steps[index].robot_type.clone();
    s.put_job(job);
    s.release(&robot_id, &robot_type, index).await?;
    finish_retry(ledger, s, request_id, index, &robot_id, what).await
}

pub(super) async fn expire_task(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId", "stepIndex"])?;
    // Expiry takes a robot out of service: a vendor's decision, never a user's; any vendor's,
    // so that a step stalled on one vendor's robot never holds a job the others cannot free.
    let caller = ledger.caller()?;
    require_vendor(ledger, &caller, &["robot", "admin"], "expire a step").await?;
    let request_id = a.text(0, "requestId")?;
    let mut s = Scheduler::new(ledger)?;
    let (mut job, index) = current_step(&mut s, request_id, a.text(1, "stepIndex")?).await?;
    require_assigned(&job, index, "; only an ASSIGNED step has a deadline")?;
    let step = &job.steps[index];
    let attempt = step
        .attempts
        .last()
        .cloned()
        .ok_or_else(|| Refusal(format!("step {index} has no attempt")))?;
    if !s.clocks.passed(attempt.deadline) {
        refuse!(
            "step {index} ({}) of job {request_id} is due at {}, {} s from now by this peer's clock ({}); it has not expired",
            step.label(),
            attempt.deadline,
            s.clocks.peer.seconds_until(attempt.deadline),
            s.clocks.peer
        );
    }
    let robot_id = attempt.robot_id.clone();
    let what = format!(
        "step {index} ({}) passed its deadline {} on {robot_id}",
        step.label(),
        attempt.deadline
    );
    end_attempt(
        &mut job.steps[index],
        s.now,
        AttemptOutcome::Expired,
        Some("deadline passed".into()),
    );
    let robot_type = job.steps[index].robot_type.clone();
    s.put_job(job);
    let mut robot = s.robot_of_type(&robot_id, &robot_type).await?;
    robot.available = false;
    robot.unavailable_reason = Some(format!(
        "missed the deadline of step {index} of job {request_id}"
    ));
    s.put_robot(robot);
    s.leave_service(&robot_id, &robot_type).await?;
    s.release(&robot_id, &robot_type, index).await?;
    finish_retry(ledger, s, request_id, index, &robot_id, what).await
}

/// CancelJob(requestId, reason): the job's requester, or an admin of the requester's org, ends a
/// RUNNING job: the robot holding its step is freed (and takes the next waiting step), a waiting
/// step leaves its queue, the steps not yet done never run, and the job is FAILED with who
/// cancelled it and why.
pub(super) async fn cancel_job(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId", "reason"])?;
    let caller = ledger.caller()?;
    let request_id = a.text(0, "requestId")?;
    check_id("the request id", request_id)?;
    let reason = check_reason(a.text(1, "reason")?, "why the job is cancelled")?;
    let mut s = Scheduler::new(ledger)?;
    let mut job = s.existing_job(request_id).await?;
    require_requester(
        &caller,
        (&job.requester, &job.requester_msp),
        &format!("cancel job {request_id}"),
    )?;
    if job.status != JobStatus::Running {
        refuse!(
            "job {request_id} is {}; only a RUNNING job can be cancelled",
            job.status.as_str()
        );
    }
    let why = format!("cancelled by {}: {reason}", caller.name());
    let index = job.current_step;
    let step = &mut job.steps[index];
    let robot_type = step.robot_type.clone();
    let holder = match step.status {
        StepStatus::Assigned => step.robot_id.clone(),
        _ => None,
    };
    if holder.is_some() {
        end_attempt(step, s.now, AttemptOutcome::Withdrawn, Some(why.clone()));
    }
    if step.status == StepStatus::Waiting {
        for (key, entry) in s.waiting(&robot_type, None).await? {
            if entry.request_id == request_id && entry.step_index == index {
                s.remove_from_queue(key);
            }
        }
    }
    s.fail_job(job, index, why.clone());
    if let Some(robot_id) = &holder {
        s.release(robot_id, &robot_type, index).await?;
    }
    commit_and_emit(
        ledger,
        s,
        JOB_FAILED,
        (request_id, index),
        JobStatus::Failed,
        holder,
        Some(why),
    )
    .await
}

/// Re-assigns or fails the step, commits, and emits `TaskAssigned` or `JobFailed`.
async fn finish_retry(
    ledger: &dyn TxContext,
    mut s: Scheduler<'_>,
    request_id: &str,
    index: usize,
    robot_id: &str,
    what: String,
) -> Outcome<Vec<u8>> {
    let reassigned = s
        .retry_or_fail(request_id, index, robot_id, what.clone())
        .await?;
    let (event, job_status, reason) = if reassigned {
        (TASK_ASSIGNED, JobStatus::Running, Some(what))
    } else {
        let fail_reason = s.jobs[request_id].fail_reason.clone();
        (JOB_FAILED, JobStatus::Failed, fail_reason)
    };
    commit_and_emit(
        ledger,
        s,
        event,
        (request_id, index),
        job_status,
        Some(robot_id.to_string()),
        reason,
    )
    .await
}

pub(super) async fn get_job(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId"])?;
    require_member(ledger, RosterAt::Own).await?;
    json(
        &Scheduler::new(ledger)?
            .existing_job(a.text(0, "requestId")?)
            .await?,
    )
}

pub(super) async fn list_jobs(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["status", "pageSize", "bookmark"])?;
    require_member(ledger, RosterAt::Own).await?;
    let (status, size, bookmark) = status_page_args(&a)?;
    // A record that does not decode is listed as unreadable, never fatal: one robot's bad
    // record must not take the job list (and the DApps' deadline watch) from everyone.
    if status.is_empty() {
        return json(&decoded_page::<Job>(ledger, JOB, "job", size, bookmark).await?);
    }
    let Some(status) = JobStatus::parse(status) else {
        refuse!("status {status:?} is not one of RUNNING, COMPLETED, FAILED (or empty for all)");
    };
    let page = ledger
        .get_by_partial_key_page(JOB_BY_STATUS, &[status.as_str()], size, bookmark)
        .await?;
    let mut jobs = Page::new(Vec::new(), page.bookmark);
    for (_, id) in &page.entries {
        let id = String::from_utf8_lossy(id);
        let job = match ledger.get_state(&job_key(&id)).await? {
            Some(bytes) => decode::<Job>("job", &bytes),
            None => Err(Refusal(format!(
                "the {} index names job {id}, which is not stored",
                status.as_str()
            ))),
        };
        jobs.push(&id, job);
    }
    json(&jobs)
}

/// CountRunningJobs(requesterMsp, requester): how many of the requester's jobs are RUNNING, read
/// from that requester's own index keys (the oracle's quota check, at SubmitIntent and before
/// it assigns a plan).
pub(super) async fn count_running_jobs(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requesterMsp", "requester"])?;
    require_member(ledger, RosterAt::Own).await?;
    let (msp, requester) = (a.text(0, "requesterMsp")?, a.text(1, "requester")?);
    let running = ledger
        .get_by_partial_key(RUNNING_JOB, &[msp, requester])
        .await?
        .len();
    json(&RunningJobs {
        running_jobs: running,
    })
}

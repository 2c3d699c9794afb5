//! The scheduling policy: which robot takes which step and when, by the rules of the planner's
//! module documentation, applied to the transaction's cached state.

use super::cache::{QueueEntry, Scheduler};
use super::MAX_STEP_ATTEMPTS;
use crate::contract::Outcome;
use skillchain_api::planner::{
    Assignment, Attempt, AttemptOutcome, Job, JobStatus, JobStep, Robot, RobotStatus, StepRef,
    StepStatus,
};
use skillchain_api::time::Timestamp;
use std::collections::{BTreeMap, BTreeSet};

/// FNV-1a, 64 bits: a hash every peer computes alike, with no dependency.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, b| {
        (hash ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl Scheduler<'_> {
    /// The first free in-service instance of `robot_type` other than `except`.
    async fn free_robot(
        &mut self,
        robot_type: &str,
        except: Option<&str>,
    ) -> Outcome<Option<Robot>> {
        Ok(self
            .robots_of_type(robot_type)
            .await?
            .into_iter()
            .find(|r| r.available && r.current.is_none() && Some(r.id.as_str()) != except))
    }

    /// The instance of `robot_type` other than `except` that a waiting step is bound to: the
    /// in-service one with the fewest steps waiting for it (ties: the first by id), else, with
    /// none in service, any by the same rule.
    async fn least_loaded(
        &mut self,
        robot_type: &str,
        except: Option<&str>,
    ) -> Outcome<Option<String>> {
        let mut load: BTreeMap<String, usize> = BTreeMap::new();
        for (_, entry) in self.waiting(robot_type, None).await? {
            *load.entry(entry.robot_id).or_default() += 1;
        }
        Ok(self
            .robots_of_type(robot_type)
            .await?
            .into_iter()
            .filter(|r| Some(r.id.as_str()) != except)
            .min_by_key(|r| {
                (
                    !r.available,
                    load.get(&r.id).copied().unwrap_or(0),
                    r.id.clone(),
                )
            })
            .map(|r| r.id))
    }

    /// The instance of `robot_type` a new waiting step of request `request_id` is bound to: an
    /// in-service one (else, with none in service, any) picked by a hash of the request id, so
    /// that waiting steps spread over the instances without reading the queue. Reading it (to
    /// find the least loaded) made every two plans of one type in a block collide, a phantom
    /// read of the type's queue (found by chaincode/tests/concurrency.rs).
    async fn bound_instance(&mut self, robot_type: &str, request_id: &str) -> Outcome<String> {
        let robots = self.robots_of_type(robot_type).await?;
        let in_service: Vec<&Robot> = robots.iter().filter(|r| r.available).collect();
        let candidates = match in_service.is_empty() {
            true => robots.iter().collect(),
            false => in_service,
        };
        if candidates.is_empty() {
            return Ok(String::new());
        }
        let pick = fnv1a(request_id.as_bytes()) % candidates.len() as u64;
        Ok(candidates[pick as usize].id.clone())
    }

    /// Puts step `index` of `job` in its type's queue, bound to [`Self::bound_instance`].
    async fn enqueue(&mut self, job: &mut Job, index: usize) -> Outcome<()> {
        let robot_type = job.steps[index].robot_type.clone();
        let robot_id = self.bound_instance(&robot_type, &job.request_id).await?;
        let step = &mut job.steps[index];
        step.status = StepStatus::Waiting;
        step.waiting_since = Some(self.now);
        let entry = QueueEntry {
            request_id: job.request_id.clone(),
            step_index: index,
            robot_id,
            since: self.now,
        };
        self.add_to_queue(&robot_type, entry);
        Ok(())
    }

    /// Moves a waiting step of `robot_type` to the part of the queue of `robot_id`.
    fn rebind(&mut self, robot_type: &str, key: String, mut entry: QueueEntry, robot_id: &str) {
        self.remove_from_queue(key);
        entry.robot_id = robot_id.to_string();
        self.add_to_queue(robot_type, entry);
    }

    /// Gives step `index` of `job` to robot `robot_id`, with its skill's deadline (the caller
    /// stores the job and, when the robot starts a run here, the robot).
    fn give_step(&mut self, job: &mut Job, index: usize, robot_id: &str, org: &str) {
        let step = &mut job.steps[index];
        let deadline = self.now.plus_seconds(step.deadline_seconds);
        step.status = StepStatus::Assigned;
        step.robot_id = Some(robot_id.to_string());
        step.waiting_since = None;
        step.attempts.push(Attempt {
            robot_id: robot_id.to_string(),
            org: org.to_string(),
            assigned_at: self.now,
            deadline,
            ended_at: None,
            outcome: None,
            reason: None,
        });
        job.current_step = index;
        self.assignments.push(Assignment {
            request_id: job.request_id.clone(),
            step_index: index,
            robot_id: robot_id.to_string(),
            robot_type: step.robot_type.clone(),
            skill: step.skill.clone(),
            assigned_at: self.now,
            deadline,
        });
    }

    /// Gives step `index` of `job` to the free `robot`, which starts a run there.
    fn assign(&mut self, job: &mut Job, index: usize, mut robot: Robot) {
        self.give_step(job, index, &robot.id, &robot.org);
        robot.status = RobotStatus::Busy;
        robot.current = Some(StepRef {
            request_id: job.request_id.clone(),
            step_index: index,
        });
        self.put_robot(robot);
    }

    /// Starts step `index` of a stored job: on `sticky` (the robot that did the previous step of
    /// the same type, whose record does not change: it holds the job already), else on a free
    /// instance, else in the queue.
    pub(super) async fn start_step(
        &mut self,
        request_id: &str,
        index: usize,
        sticky: Option<&str>,
    ) -> Outcome<()> {
        let mut job = self.existing_job(request_id).await?;
        job.current_step = index;
        match sticky {
            Some(id) => {
                // The robot of the step before, of the org of that step's attempt.
                let org = job.steps[index - 1].attempts.last().map(|a| a.org.clone());
                self.give_step(&mut job, index, id, &org.unwrap_or_default())
            }
            None => {
                let robot_type = job.steps[index].robot_type.clone();
                match self.free_robot(&robot_type, None).await? {
                    Some(robot) => self.assign(&mut job, index, robot),
                    None => self.enqueue(&mut job, index).await?,
                }
            }
        }
        self.put_job(job);
        Ok(())
    }

    /// A free in-service robot takes the oldest step waiting for it, else the oldest waiting
    /// for its type: its own part of the queue is all it reads while it has work there, so
    /// robots freed in one block do not collide over one queue head (found by
    /// benchmarks/ledger-throughput.sh: CompleteTask at 32 robots).
    async fn take_waiting_step(&mut self, robot_id: &str) -> Outcome<()> {
        let robot = self.existing_robot(robot_id).await?;
        if !robot.available || robot.current.is_some() {
            return Ok(());
        }
        let mut waiting = self.waiting(&robot.robot_type, Some(robot_id)).await?;
        if waiting.is_empty() {
            waiting = self.waiting(&robot.robot_type, None).await?;
        }
        if let Some((key, entry)) = waiting.into_iter().next() {
            self.remove_from_queue(key);
            let mut job = self.existing_job(&entry.request_id).await?;
            self.assign(&mut job, entry.step_index, robot);
            self.put_job(job);
        }
        Ok(())
    }

    /// A robot (re)entering service: it takes over the steps bound to instances of its type
    /// that are out of service (bound there while none was in), then takes a step if free.
    pub(super) async fn enter_service(&mut self, robot_id: &str) -> Outcome<()> {
        let robot = self.existing_robot(robot_id).await?;
        let robot_type = robot.robot_type.clone();
        let in_service: BTreeSet<String> = self
            .robots_of_type(&robot_type)
            .await?
            .into_iter()
            .filter(|r| r.available)
            .map(|r| r.id)
            .collect();
        for (key, entry) in self.waiting(&robot_type, None).await? {
            if !in_service.contains(&entry.robot_id) {
                self.rebind(&robot_type, key, entry, robot_id);
            }
        }
        self.take_waiting_step(robot_id).await
    }

    /// A robot leaving the service of `robot_type` (out of service, or registered under another
    /// type): the steps bound to it move to the least loaded other in-service instances; with
    /// none in service they stay until one enters service.
    pub(super) async fn leave_service(&mut self, robot_id: &str, robot_type: &str) -> Outcome<()> {
        for (key, entry) in self.waiting(robot_type, Some(robot_id)).await? {
            let Some(other) = self.least_loaded(robot_type, Some(robot_id)).await? else {
                break;
            };
            if !self.robots[&other].available {
                break;
            }
            self.rebind(robot_type, key, entry, &other);
        }
        Ok(())
    }

    /// Frees the robot of `robot_type` whose run on a job ended before step `run_end` (the
    /// steps it completed in the run are counted now); in service, it takes a waiting step.
    pub(super) async fn release(
        &mut self,
        robot_id: &str,
        robot_type: &str,
        run_end: usize,
    ) -> Outcome<()> {
        let mut robot = self.robot_of_type(robot_id, robot_type).await?;
        if let Some(run) = robot.current.take() {
            robot.completed_steps += run_end.saturating_sub(run.step_index) as u64;
        }
        robot.status = RobotStatus::Idle;
        self.put_robot(robot);
        self.take_waiting_step(robot_id).await
    }

    /// After step `index` of a stored job failed or expired on `robot_id` (already released):
    /// re-assigns it by the rule of the module documentation, or fails the job. Returns whether
    /// it was re-assigned.
    pub(super) async fn retry_or_fail(
        &mut self,
        request_id: &str,
        index: usize,
        robot_id: &str,
        what: String,
    ) -> Outcome<bool> {
        let mut job = self.existing_job(request_id).await?;
        let step = &job.steps[index];
        let robot_type = step.robot_type.clone();
        let why_not = if index > 0 && job.steps[index - 1].robot_type == robot_type {
            Some(format!(
                "it continues a run of {robot_type} steps whose work {robot_id} holds"
            ))
        } else if step.attempts.len() >= MAX_STEP_ATTEMPTS {
            Some(format!("it has been tried {} times", step.attempts.len()))
        } else {
            None
        };
        let replacement = match why_not {
            Some(_) => None,
            None => self.free_robot(&robot_type, Some(robot_id)).await?,
        };
        match replacement {
            Some(robot) => {
                self.assign(&mut job, index, robot);
                self.put_job(job);
                Ok(true)
            }
            None => {
                let why = why_not.unwrap_or_else(|| {
                    format!("no other {robot_type} instance is free and in service")
                });
                self.fail_job(job, index, format!("{what}; not re-assigned: {why}"));
                Ok(false)
            }
        }
    }

    /// Ends `job` FAILED at step `index` with `reason`; the steps after it never run.
    pub(super) fn fail_job(&mut self, mut job: Job, index: usize, reason: String) {
        job.steps[index].status = StepStatus::Failed;
        job.status = JobStatus::Failed;
        job.finished_at = Some(self.now);
        job.fail_reason = Some(reason);
        self.put_job(job);
    }

    /// Takes `robot_id` out of service for good (`reason`: its vendor was retired): the steps
    /// waiting for it move to other instances ([`Self::leave_service`]), and the step it holds
    /// goes back to its type, to a free instance or the queue, unless it continues a run whose
    /// work the robot holds, which no other instance can finish: then the job fails.
    pub(super) async fn retire(&mut self, robot_id: &str, reason: &str) -> Outcome<()> {
        let mut robot = self.existing_robot(robot_id).await?;
        let robot_type = robot.robot_type.clone();
        let held = robot.current.clone();
        robot.available = false;
        robot.unavailable_reason = Some(reason.to_string());
        self.put_robot(robot);
        self.leave_service(robot_id, &robot_type).await?;
        let Some(run) = held else {
            return Ok(());
        };
        let mut job = self.existing_job(&run.request_id).await?;
        let index = job.current_step;
        self.release(robot_id, &robot_type, index).await?;
        if job.status != JobStatus::Running
            || job.steps[index].robot_id.as_deref() != Some(robot_id)
        {
            return Ok(());
        }
        let step = &mut job.steps[index];
        end_attempt(
            step,
            self.now,
            AttemptOutcome::Withdrawn,
            Some(reason.to_string()),
        );
        let what = format!(
            "step {index} ({}) was withdrawn from {robot_id}: {reason}",
            step.label()
        );
        if index > run.step_index {
            let why =
                format!("it continues a run of {robot_type} steps whose work {robot_id} holds");
            self.fail_job(job, index, format!("{what}; not re-assigned: {why}"));
            return Ok(());
        }
        job.steps[index].robot_id = None;
        self.put_job(job);
        self.start_step(&run.request_id, index, None).await
    }
}

/// Closes the last attempt at `step` with `outcome` at `now`.
pub(super) fn end_attempt(
    step: &mut JobStep,
    now: Timestamp,
    outcome: AttemptOutcome,
    reason: Option<String>,
) {
    if let Some(attempt) = step.attempts.last_mut() {
        attempt.ended_at = Some(now);
        attempt.outcome = Some(outcome);
        attempt.reason = reason;
    }
}

//! PlannerSC, the `planner` chaincode: the robot registry and catalog, and the scheduler that runs
//! every plan step by step on the robots.
//!
//! # Scheduling rules
//! - Steps run strictly in order: only a job's current step can be completed, failed or expired.
//! - Consecutive steps of one robot type stay on the instance that did the first of them (an
//!   object held by one Atlas is never deposited by another), even if that instance was taken out
//!   of service meanwhile: it finishes the run it holds, then takes no new work.
//! - Any other step goes to a free in-service instance of its type (the first by robot id) or, if
//!   none is free, waits in that type's queue, bound to the in-service instance with the fewest
//!   steps waiting for it (ties: the first by id). An instance that frees up (or comes into
//!   service, or is registered) takes, in the same transaction, the oldest step waiting for it,
//!   else the oldest waiting for its type: so nothing waits while an instance of its type is
//!   free, and robots freed in one block each read their own part of the queue. An instance
//!   leaving service hands the steps waiting for it to the least loaded in-service ones (with
//!   none, they wait for it, and the first instance back in service takes them over).
//! - A robot does one step at a time: a busy robot is never given another job's step.
//! - `FailTask` and `ExpireTask` re-assign the step to another free in-service instance of its
//!   type when the step starts its run (the previous step is of another type), it has been tried
//!   fewer than [`MAX_STEP_ATTEMPTS`] times and such an instance is free right now; otherwise the
//!   job fails. Nothing waits on a failed robot, so a failure never deadlocks a job. `ExpireTask`
//!   also takes the late robot out of service (the fleet admin or the robot brings it back with
//!   `SetRobotAvailability`).
//! - Deadlines are per skill (`deadlineSeconds` at `RegisterRobot`, default
//!   [`DEFAULT_DEADLINE_SECONDS`]), fixed in the job when its plan is assigned and counted from
//!   the assigning transaction's timestamp.
//!
//! # Catalog
//! The catalog is derived from the robot registry: every robot type that `RegisterRobot` has
//! registered, in name order, with the skills its instances were registered with (all instances
//! of a type share them; a type keeps its place in the catalog once registered).
//!
//! # Keys
//! `robotType/{type}` · `robot/{type}/{id}` · `robotIndex/{id}` → type · `job/{requestId}` ·
//! `jobByStatus/{status}/{requestId}` · `queue/{type}/{robotId}/{since}/{requestId}`. A job's
//! steps live in its own key and each robot in its own, so jobs that use different robots never
//! write the same key; a step that continues a run writes only its job. Jobs competing for one
//! robot type do read the same robot range when a run starts, as they must.

use crate::contract::{
    check_id, decode, json, not_before, page_size, Args, Contract, Outcome, Refusal,
};
use crate::identity::{require, require_member, require_owner, require_vendor};
use crate::ledger::{composite_key, Ledger, WriteSet};
use crate::refuse;
use async_trait::async_trait;
use serde::{Deserialize, Serialize};
use skillchain_api::events::{JOB_COMPLETED, JOB_FAILED, TASK_ASSIGNED, TASK_COMPLETED};
use skillchain_api::identity::{Caller, FLEET_ADMIN, ORACLE};
use skillchain_api::planner::{
    self as api, Assignment, Attempt, AttemptOutcome, CatalogRecord, Job, JobStatus, JobStep,
    JobUpdate, Robot, RobotStatus, RobotTypeRecord, RobotUpdate, SkillSpec, StepRef, StepStatus,
    DEFAULT_DEADLINE_SECONDS, MAX_REASON_BYTES,
};
use skillchain_api::time::{Clocks, Timestamp};
use skillchain_api::Page;
use skillchain_plan::{
    parse_plan, Catalog, RobotType, Skill, DEFAULT_MAX_PLAN_STEPS, MAX_PLAN_STEPS,
};
use std::collections::{BTreeMap, BTreeSet};

/// Longest deadline a skill may have.
pub const MAX_DEADLINE_SECONDS: u64 = 7 * 24 * 3600;
/// How many robots may try one step before its job fails.
pub const MAX_STEP_ATTEMPTS: usize = 3;
/// Largest `resultJson` of `CompleteTask`.
pub const MAX_RESULT_BYTES: usize = 16 << 10;
/// Most bytes of results one job may hold, all steps together: every step rewrites the whole
/// job, which must stay far below the orderer's block limit (10 MB). Results only, so that a
/// robot refused for a long result can always report a short one.
pub const MAX_JOB_RESULT_BYTES: usize = 256 << 10;

const ROBOT_TYPE: &str = "robotType";
const ROBOT_KEY: &str = "robot";
const ROBOT_INDEX: &str = "robotIndex";
const JOB: &str = "job";
const JOB_BY_STATUS: &str = "jobByStatus";
const QUEUE: &str = "queue";
/// The fleet admin's plan-length limit (`SetPlanLimit`); absent: the catalog's default.
const PLAN_LIMIT: &str = "planLimit";

/// A waiting step in its type's queue, bound to the instance expected to take it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
struct QueueEntry {
    request_id: String,
    step_index: usize,
    robot_id: String,
    since: Timestamp,
}

/// The planner contract; `oracle` is the name the oracle chaincode is deployed under, the only
/// chaincode through which `AssignPlan` may be called.
pub struct PlannerContract {
    pub oracle: String,
}

impl Default for PlannerContract {
    fn default() -> Self {
        PlannerContract {
            oracle: "oracle".into(),
        }
    }
}

#[async_trait]
impl Contract for PlannerContract {
    async fn invoke(&self, ledger: &dyn Ledger, args: &[Vec<u8>]) -> Result<Vec<u8>, String> {
        let function = crate::contract::function_name(args)?;
        let rest = &args[1..];
        let result = match function.as_str() {
            api::REGISTER_ROBOT => register_robot(ledger, rest).await,
            api::SET_ROBOT_AVAILABILITY => set_robot_availability(ledger, rest).await,
            api::GET_CATALOG => get_catalog(ledger, rest).await,
            api::SET_PLAN_LIMIT => set_plan_limit(ledger, rest).await,
            api::LIST_ROBOTS => list_robots(ledger, rest).await,
            api::GET_ROBOT => get_robot(ledger, rest).await,
            api::ASSIGN_PLAN => self.assign_plan(ledger, rest).await,
            api::COMPLETE_TASK => complete_task(ledger, rest).await,
            api::FAIL_TASK => fail_task(ledger, rest).await,
            api::EXPIRE_TASK => expire_task(ledger, rest).await,
            api::GET_JOB => get_job(ledger, rest).await,
            api::LIST_JOBS => list_jobs(ledger, rest).await,
            other => {
                return Err(format!(
                    "unknown function {other:?}; the planner chaincode has {}",
                    api::FUNCTIONS.join(", ")
                ))
            }
        };
        result.map_err(|e| format!("{function}: {e}"))
    }
}

fn robot_key(robot_type: &str, id: &str) -> String {
    composite_key(ROBOT_KEY, &[robot_type, id])
}

fn queue_key(robot_type: &str, robot_id: &str, since: Timestamp, request_id: &str) -> String {
    composite_key(
        QUEUE,
        &[robot_type, robot_id, &since.sort_key(), request_id],
    )
}

/// The unit of work of one planner transaction: every job, robot and queue entry it reads, as it
/// changes them, written once at the end. Reads go through it so that the transaction sees its
/// own changes, which Fabric's ledger does not show it.
struct Scheduler<'a> {
    ledger: &'a dyn Ledger,
    /// The transaction's clocks; `now` is their stamp, the time it writes.
    clocks: Clocks,
    now: Timestamp,
    types: BTreeMap<String, Option<RobotTypeRecord>>,
    robots: BTreeMap<String, Robot>,
    /// The type each cached robot is stored under on the ledger (absent: not on the ledger yet).
    stored_robot_type: BTreeMap<String, String>,
    dirty_robots: BTreeSet<String>,
    jobs: BTreeMap<String, Job>,
    stored_job_status: BTreeMap<String, JobStatus>,
    dirty_jobs: BTreeSet<String>,
    queue_added: BTreeMap<String, QueueEntry>,
    queue_removed: BTreeSet<String>,
    writes: WriteSet,
    assignments: Vec<Assignment>,
}

impl<'a> Scheduler<'a> {
    fn new(ledger: &'a dyn Ledger) -> Outcome<Self> {
        let clocks = ledger.clocks()?;
        Ok(Scheduler {
            ledger,
            clocks,
            now: clocks.stamped,
            types: BTreeMap::new(),
            robots: BTreeMap::new(),
            stored_robot_type: BTreeMap::new(),
            dirty_robots: BTreeSet::new(),
            jobs: BTreeMap::new(),
            stored_job_status: BTreeMap::new(),
            dirty_jobs: BTreeSet::new(),
            queue_added: BTreeMap::new(),
            queue_removed: BTreeSet::new(),
            writes: WriteSet::default(),
            assignments: Vec::new(),
        })
    }

    async fn robot_type(&mut self, name: &str) -> Outcome<Option<RobotTypeRecord>> {
        if !self.types.contains_key(name) {
            let record = match self
                .ledger
                .get_state(&composite_key(ROBOT_TYPE, &[name]))
                .await?
            {
                Some(bytes) => Some(decode("robot type", &bytes)?),
                None => None,
            };
            self.types.insert(name.to_string(), record);
        }
        Ok(self.types[name].clone())
    }

    fn put_robot_type(&mut self, record: RobotTypeRecord) {
        self.writes
            .put_json(composite_key(ROBOT_TYPE, &[&record.name]), &record);
        self.types.insert(record.name.clone(), Some(record));
    }

    async fn robot(&mut self, id: &str) -> Outcome<Option<Robot>> {
        if let Some(robot) = self.robots.get(id) {
            return Ok(Some(robot.clone()));
        }
        let Some(robot_type) = self
            .ledger
            .get_state(&composite_key(ROBOT_INDEX, &[id]))
            .await?
        else {
            return Ok(None);
        };
        let robot_type = String::from_utf8_lossy(&robot_type).into_owned();
        let Some(bytes) = self.ledger.get_state(&robot_key(&robot_type, id)).await? else {
            refuse!("robot {id} is indexed under type {robot_type} but has no record there");
        };
        let robot: Robot = decode("robot", &bytes)?;
        self.stored_robot_type.insert(id.to_string(), robot_type);
        self.robots.insert(id.to_string(), robot.clone());
        Ok(Some(robot))
    }

    /// Robot `id`, which a step says is of type `robot_type`: read straight from its record,
    /// one state call fewer than through the id index (every step's report pays it).
    async fn robot_of_type(&mut self, id: &str, robot_type: &str) -> Outcome<Robot> {
        if let Some(robot) = self.robots.get(id) {
            return Ok(robot.clone());
        }
        match self.ledger.get_state(&robot_key(robot_type, id)).await? {
            Some(bytes) => {
                let robot: Robot = decode("robot", &bytes)?;
                self.stored_robot_type
                    .insert(id.to_string(), robot_type.to_string());
                self.robots.insert(id.to_string(), robot.clone());
                Ok(robot)
            }
            // Re-registered under another type since: the index knows where it is.
            None => self.existing_robot(id).await,
        }
    }

    async fn existing_robot(&mut self, id: &str) -> Outcome<Robot> {
        match self.robot(id).await? {
            Some(robot) => Ok(robot),
            None => refuse!("robot {id} is not registered"),
        }
    }

    fn put_robot(&mut self, mut robot: Robot) {
        robot.updated_at = self.now;
        self.dirty_robots.insert(robot.id.clone());
        self.robots.insert(robot.id.clone(), robot);
    }

    /// Every instance of `robot_type`, by id, as this transaction sees them.
    async fn robots_of_type(&mut self, robot_type: &str) -> Outcome<Vec<Robot>> {
        for (_, bytes) in self
            .ledger
            .get_by_partial_key(ROBOT_KEY, &[robot_type])
            .await?
        {
            let robot: Robot = decode("robot", &bytes)?;
            if !self.robots.contains_key(&robot.id) {
                self.stored_robot_type
                    .insert(robot.id.clone(), robot_type.to_string());
                self.robots.insert(robot.id.clone(), robot);
            }
        }
        Ok(self
            .robots
            .values()
            .filter(|r| r.robot_type == robot_type)
            .cloned()
            .collect())
    }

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

    async fn job(&mut self, request_id: &str) -> Outcome<Option<Job>> {
        if let Some(job) = self.jobs.get(request_id) {
            return Ok(Some(job.clone()));
        }
        let Some(bytes) = self
            .ledger
            .get_state(&composite_key(JOB, &[request_id]))
            .await?
        else {
            return Ok(None);
        };
        let job: Job = decode("job", &bytes)?;
        self.stored_job_status
            .insert(request_id.to_string(), job.status);
        self.jobs.insert(request_id.to_string(), job.clone());
        Ok(Some(job))
    }

    async fn existing_job(&mut self, request_id: &str) -> Outcome<Job> {
        check_id("the request id", request_id)?;
        match self.job(request_id).await? {
            Some(job) => Ok(job),
            None => refuse!("request {request_id} has no job"),
        }
    }

    fn put_job(&mut self, job: Job) {
        self.dirty_jobs.insert(job.request_id.clone());
        self.jobs.insert(job.request_id.clone(), job);
    }

    /// The steps waiting for `robot_type` (those bound to `robot_id` only, when given) as this
    /// transaction sees them, oldest first, with their keys.
    async fn waiting(
        &mut self,
        robot_type: &str,
        robot_id: Option<&str>,
    ) -> Outcome<Vec<(String, QueueEntry)>> {
        let attributes: Vec<&str> = std::iter::once(robot_type).chain(robot_id).collect();
        let prefix = composite_key(QUEUE, &attributes);
        let mut entries: Vec<(String, QueueEntry)> = Vec::new();
        for (key, bytes) in self.ledger.get_by_partial_key(QUEUE, &attributes).await? {
            if !self.queue_removed.contains(&key) {
                entries.push((key, decode("queue entry", &bytes)?));
            }
        }
        entries.extend(
            self.queue_added
                .iter()
                .filter(|(k, _)| k.starts_with(&prefix))
                .map(|(k, v)| (k.clone(), v.clone())),
        );
        entries.sort_by(|(_, a), (_, b)| {
            (a.since, &a.request_id, a.step_index).cmp(&(b.since, &b.request_id, b.step_index))
        });
        Ok(entries)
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

    /// Puts step `index` of `job` in its type's queue, bound to the least loaded instance.
    async fn enqueue(&mut self, job: &mut Job, index: usize) -> Outcome<()> {
        let robot_type = job.steps[index].robot_type.clone();
        let robot_id = self
            .least_loaded(&robot_type, None)
            .await?
            .unwrap_or_default();
        let step = &mut job.steps[index];
        step.status = StepStatus::Waiting;
        step.waiting_since = Some(self.now);
        self.queue_added.insert(
            queue_key(&robot_type, &robot_id, self.now, &job.request_id),
            QueueEntry {
                request_id: job.request_id.clone(),
                step_index: index,
                robot_id,
                since: self.now,
            },
        );
        Ok(())
    }

    fn remove_from_queue(&mut self, key: String) {
        if self.queue_added.remove(&key).is_none() {
            self.queue_removed.insert(key);
        }
    }

    /// Moves a waiting step of `robot_type` to the part of the queue of `robot_id`.
    fn rebind(&mut self, robot_type: &str, key: String, mut entry: QueueEntry, robot_id: &str) {
        self.remove_from_queue(key);
        entry.robot_id = robot_id.to_string();
        self.queue_added.insert(
            queue_key(robot_type, robot_id, entry.since, &entry.request_id),
            entry,
        );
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
    async fn start_step(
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
    async fn enter_service(&mut self, robot_id: &str) -> Outcome<()> {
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
    async fn leave_service(&mut self, robot_id: &str, robot_type: &str) -> Outcome<()> {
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
    async fn release(&mut self, robot_id: &str, robot_type: &str, run_end: usize) -> Outcome<()> {
        let mut robot = self.robot_of_type(robot_id, robot_type).await?;
        if let Some(run) = robot.current.take() {
            robot.completed_steps += run_end.saturating_sub(run.step_index) as u64;
        }
        robot.status = RobotStatus::Idle;
        self.put_robot(robot);
        self.take_waiting_step(robot_id).await
    }

    /// Robot `id` as queries show it.
    async fn robot_now(&mut self, id: &str) -> Outcome<Robot> {
        let robot = self.existing_robot(id).await?;
        self.shown(robot).await
    }

    /// `robot` as queries show it: brought up to date with the job it holds.
    async fn shown(&mut self, robot: Robot) -> Outcome<Robot> {
        let job = match &robot.current {
            Some(run) => self.job(&run.request_id).await?,
            None => None,
        };
        Ok(match job {
            Some(job) => robot.caught_up(&job),
            None => robot,
        })
    }

    /// After step `index` of a stored job failed or expired on `robot_id` (already released):
    /// re-assigns it by the rule of the module documentation, or fails the job. Returns whether
    /// it was re-assigned.
    async fn retry_or_fail(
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
                job.steps[index].status = StepStatus::Failed;
                job.status = JobStatus::Failed;
                job.finished_at = Some(self.now);
                job.fail_reason = Some(format!("{what}; not re-assigned: {why}"));
                self.put_job(job);
                Ok(false)
            }
        }
    }

    /// Writes everything this transaction changed, in key order.
    async fn commit(mut self) -> Outcome<Vec<Assignment>> {
        for id in &self.dirty_robots {
            let robot = &self.robots[id];
            match self.stored_robot_type.get(id) {
                Some(stored) if *stored == robot.robot_type => {}
                stored => {
                    if let Some(stored) = stored {
                        self.writes.delete(robot_key(stored, id));
                    }
                    self.writes.put(
                        composite_key(ROBOT_INDEX, &[id]),
                        robot.robot_type.as_bytes().to_vec(),
                    );
                }
            }
            self.writes
                .put_json(robot_key(&robot.robot_type, id), robot);
        }
        for id in &self.dirty_jobs {
            let job = &self.jobs[id];
            match self.stored_job_status.get(id) {
                Some(stored) if *stored == job.status => {}
                stored => {
                    if let Some(stored) = stored {
                        self.writes
                            .delete(composite_key(JOB_BY_STATUS, &[stored.as_str(), id]));
                    }
                    self.writes.put(
                        composite_key(JOB_BY_STATUS, &[job.status.as_str(), id]),
                        id.as_bytes().to_vec(),
                    );
                }
            }
            self.writes.put_json(composite_key(JOB, &[id]), job);
        }
        for key in self.queue_removed {
            self.writes.delete(key);
        }
        for (key, entry) in &self.queue_added {
            self.writes.put_json(key.clone(), entry);
        }
        self.writes.flush(self.ledger).await?;
        Ok(self.assignments)
    }
}

/// Sets the event when the transaction assigned steps, named `name`.
fn emit(ledger: &dyn Ledger, name: &str, update: &JobUpdate) -> Outcome<Vec<u8>> {
    let payload = json(update)?;
    ledger.set_event(name, payload.clone())?;
    Ok(payload)
}

/// `skillsJson` of `RegisterRobot`: a list of skills (names, or objects with name, parameter,
/// description, deadlineSeconds), or an object with the type's `role` and its `skills`.
#[derive(Deserialize)]
#[serde(untagged)]
enum SkillsInput {
    List(Vec<SkillInput>),
    WithRole {
        #[serde(default)]
        role: String,
        skills: Vec<SkillInput>,
    },
}

#[derive(Deserialize)]
#[serde(untagged)]
enum SkillInput {
    Name(String),
    Spec(SkillSpec),
}

fn parse_robot_type(name: &str, skills_json: &str) -> Outcome<RobotTypeRecord> {
    let input: SkillsInput = serde_json::from_str(skills_json).map_err(|_| {
        Refusal(format!(
            "skillsJson {skills_json:?} is not a list of skills: give [\"Navigate\",\"Grasp\"], [{{\"name\":\"Grasp\",\"parameter\":\"Object\",\"deadlineSeconds\":120}}] or {{\"role\":\"…\",\"skills\":[…]}}"
        ))
    })?;
    let (role, skills) = match input {
        SkillsInput::List(skills) => (String::new(), skills),
        SkillsInput::WithRole { role, skills } => (role, skills),
    };
    let skills: Vec<SkillSpec> = skills
        .into_iter()
        .map(|s| match s {
            SkillInput::Name(name) => SkillSpec {
                name,
                parameter: String::new(),
                description: String::new(),
                deadline_seconds: DEFAULT_DEADLINE_SECONDS,
                phrases: Vec::new(),
            },
            SkillInput::Spec(spec) => spec,
        })
        .collect();
    if let Some(s) = skills
        .iter()
        .find(|s| s.deadline_seconds == 0 || s.deadline_seconds > MAX_DEADLINE_SECONDS)
    {
        refuse!(
            "skill {} has deadlineSeconds {}; give 1 to {MAX_DEADLINE_SECONDS}",
            s.name,
            s.deadline_seconds
        );
    }
    let record = RobotTypeRecord {
        name: name.to_string(),
        role,
        skills,
    };
    Catalog {
        robot_types: vec![catalog_entry(&record)],
        max_plan_steps: None,
    }
    .validate()
    .map_err(|e| Refusal(e.to_string()))?;
    Ok(record)
}

fn catalog_entry(record: &RobotTypeRecord) -> RobotType {
    RobotType {
        name: record.name.clone(),
        role: record.role.clone(),
        skills: record
            .skills
            .iter()
            .map(|s| Skill {
                name: s.name.clone(),
                parameter: s.parameter.clone(),
                description: s.description.clone(),
                phrases: s.phrases.clone(),
            })
            .collect(),
        instances: Vec::new(),
    }
}

async fn all_robot_types(ledger: &dyn Ledger) -> Outcome<Vec<RobotTypeRecord>> {
    ledger
        .get_by_partial_key(ROBOT_TYPE, &[])
        .await?
        .iter()
        .map(|(_, bytes)| decode("robot type", bytes))
        .collect()
}

fn skill_names(record: &RobotTypeRecord) -> String {
    record
        .skills
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Answers a robot change and, when it gave waiting steps to robots, emits `TaskAssigned` with
/// them (under the first one's job).
fn robot_update(
    ledger: &dyn Ledger,
    robot: Robot,
    assignments: Vec<Assignment>,
) -> Outcome<Vec<u8>> {
    if let Some(first) = assignments.first() {
        let update = JobUpdate {
            request_id: first.request_id.clone(),
            job_status: JobStatus::Running,
            step_index: Some(first.step_index),
            robot_id: Some(first.robot_id.clone()),
            reason: None,
            assignments: assignments.clone(),
        };
        ledger.set_event(TASK_ASSIGNED, json(&update)?)?;
    }
    json(&RobotUpdate { robot, assignments })
}

async fn register_robot(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["robotId", "robotType", "skillsJson"])?;
    let caller = ledger.caller()?;
    require_vendor(&caller, &["admin"], "register a robot")?;
    let id = a.text(0, "robotId")?;
    check_id("the robot id", id)?;
    let record = parse_robot_type(a.text(1, "robotType")?, a.text(2, "skillsJson")?)?;
    let mut s = Scheduler::new(ledger)?;
    let existing = s.robot(id).await?;
    if let Some(robot) = &existing {
        require_owner(&caller, &robot.org, id, "re-register it")?;
    }

    let types = all_robot_types(ledger).await?;
    if let Some(other) = types
        .iter()
        .find(|t| t.name != record.name && t.name.eq_ignore_ascii_case(&record.name))
    {
        refuse!(
            "robot type {} is already registered as {}; use that spelling",
            record.name,
            other.name
        );
    }
    let instances = s.robots_of_type(&record.name).await?;
    match s.robot_type(&record.name).await? {
        Some(stored) if stored == record => {}
        Some(stored) if instances.iter().any(|r| r.id != id) => refuse!(
            "robot type {} is registered with skills {} and {} instance(s); {id} must be registered with the same skills (all instances of a type share them)",
            stored.name,
            skill_names(&stored),
            instances.len()
        ),
        _ => s.put_robot_type(record.clone()),
    }
    let robot = match existing {
        Some(mut robot) => {
            if robot.robot_type != record.name {
                if let Some(run) = &robot.current {
                    refuse!(
                            "robot {id} is busy with a step of job {}; it can change type only when idle",
                            run.request_id
                        );
                }
                s.leave_service(id, &robot.robot_type).await?;
            }
            robot.robot_type = record.name.clone();
            robot.registered_by = caller.name();
            robot
        }
        None => Robot {
            id: id.to_string(),
            robot_type: record.name.clone(),
            org: caller.msp_id.clone(),
            available: true,
            unavailable_reason: None,
            status: RobotStatus::Idle,
            current: None,
            completed_steps: 0,
            registered_by: caller.name(),
            updated_at: s.now,
        },
    };
    s.put_robot(robot);
    s.enter_service(id).await?;
    let robot = s.robot_now(id).await?;
    let assignments = s.commit().await?;
    robot_update(ledger, robot, assignments)
}

async fn set_robot_availability(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["robotId", "available"])?;
    let caller = ledger.caller()?;
    let id = a.text(0, "robotId")?;
    check_id("the robot id", id)?;
    require_vendor(
        &caller,
        &["admin", "robot"],
        "change a robot's availability",
    )?;
    if caller.is_vendor("robot") {
        check_robot_identity(&caller, id, "change its availability")?;
    }
    let available = match a.text(1, "available")?.trim() {
        "true" => true,
        "false" => false,
        other => refuse!("available must be true or false, not {other:?}"),
    };
    let mut s = Scheduler::new(ledger)?;
    let mut robot = s.existing_robot(id).await?;
    require_owner(&caller, &robot.org, id, "change its availability")?;
    robot.available = available;
    robot.unavailable_reason =
        (!available).then(|| format!("taken out of service by {}", caller.name()));
    let robot_type = robot.robot_type.clone();
    s.put_robot(robot);
    if available {
        s.enter_service(id).await?;
    } else {
        s.leave_service(id, &robot_type).await?;
    }
    let robot = s.robot_now(id).await?;
    let assignments = s.commit().await?;
    robot_update(ledger, robot, assignments)
}

fn check_robot_identity(caller: &Caller, robot_id: &str, action: &str) -> Outcome<()> {
    match caller.robot() {
        Some(own) if own == robot_id => Ok(()),
        Some(own) => refuse!("caller {} speaks for robot {own}, not for {robot_id}; only that robot may {action}", caller.name()),
        None => refuse!("caller {} has no skillchain.robot attribute in its certificate, so it speaks for no robot", caller.name()),
    }
}

async fn get_catalog(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(&ledger.caller()?)?;
    json(&CatalogRecord {
        max_plan_steps: plan_limit(ledger).await?,
        robot_types: all_robot_types(ledger).await?,
    })
}

/// The plan-length limit the fleet admin set, if any.
async fn plan_limit(ledger: &dyn Ledger) -> Outcome<Option<usize>> {
    match ledger.get_state(&composite_key(PLAN_LIMIT, &[])).await? {
        Some(bytes) => decode("plan limit", &bytes).map(Some),
        None => Ok(None),
    }
}

/// SetPlanLimit(maxSteps): the most steps a plan may have, for the fleet's robots' time; empty
/// restores the default. The oracle scores longer answers invalid, so they never win.
async fn set_plan_limit(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["maxSteps"])?;
    require(&ledger.caller()?, FLEET_ADMIN, "set the plan-length limit")?;
    let text = a.text(0, "maxSteps")?.trim();
    let key = composite_key(PLAN_LIMIT, &[]);
    let mut writes = WriteSet::default();
    let max = if text.is_empty() {
        writes.delete(key);
        DEFAULT_MAX_PLAN_STEPS
    } else {
        let max = match text.parse::<usize>() {
            Ok(n) if (1..=MAX_PLAN_STEPS).contains(&n) => n,
            _ => refuse!("maxSteps {text:?} is not a step count: give 1 to {MAX_PLAN_STEPS}, or empty for the default {DEFAULT_MAX_PLAN_STEPS}"),
        };
        writes.put_json(key, &max);
        max
    };
    writes.flush(ledger).await?;
    json(&serde_json::json!({ "maxPlanSteps": max }))
}

async fn list_robots(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(&ledger.caller()?)?;
    let mut s = Scheduler::new(ledger)?;
    let mut robots = Vec::new();
    for (_, bytes) in ledger.get_by_partial_key(ROBOT_KEY, &[]).await? {
        robots.push(s.shown(decode("robot", &bytes)?).await?);
    }
    json(&robots)
}

async fn get_robot(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["robotId"])?;
    require_member(&ledger.caller()?)?;
    let id = a.text(0, "robotId")?;
    check_id("the robot id", id)?;
    json(&Scheduler::new(ledger)?.robot_now(id).await?)
}

/// `planJson` of `AssignPlan`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanInput {
    plan: String,
}

impl PlannerContract {
    async fn assign_plan(&self, ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
        let a = Args::expect(args, &["requestId", "planJson"])?;
        let target = ledger.proposal_chaincode()?;
        if target != self.oracle {
            refuse!(
                "only the {} chaincode may assign a plan (its SubmitPlan does, after verifying the report); this proposal targets {target}",
                self.oracle
            );
        }
        require(&ledger.caller()?, ORACLE, "assign a plan")?;
        let request_id = a.text(0, "requestId")?;
        check_id("the request id", request_id)?;
        let input: PlanInput = serde_json::from_str(a.text(1, "planJson")?).map_err(|e| {
            Refusal(format!(
                "planJson is not {{\"plan\":\"Robot:Skill;…\"}}: {e}"
            ))
        })?;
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

/// Checks that the caller is the robot assigned to the current step `index` of a running job.
async fn assigned_step(
    s: &mut Scheduler<'_>,
    caller: &Caller,
    request_id: &str,
    index_text: &str,
    action: &str,
) -> Outcome<(Job, usize)> {
    require_vendor(caller, &["robot"], action)?;
    let Some(robot_id) = caller.robot() else {
        refuse!("caller {} has no skillchain.robot attribute in its certificate, so it speaks for no robot", caller.name());
    };
    let (job, index) = current_step(s, request_id, index_text).await?;
    let step = &job.steps[index];
    if step.status != StepStatus::Assigned {
        refuse!(
            "step {index} ({}) of job {request_id} is {}, not ASSIGNED",
            step.label(),
            step.status.as_str()
        );
    }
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

fn end_attempt(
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

async fn complete_task(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId", "stepIndex", "resultJson"])?;
    let caller = ledger.caller()?;
    let request_id = a.text(0, "requestId")?;
    let mut s = Scheduler::new(ledger)?;
    let (mut job, index) = assigned_step(
        &mut s,
        &caller,
        request_id,
        a.text(1, "stepIndex")?,
        "complete a task",
    )
    .await?;
    let result_text = a.text(2, "resultJson")?;
    if result_text.len() > MAX_RESULT_BYTES {
        refuse!(
            "resultJson is {} bytes; at most {MAX_RESULT_BYTES} are accepted",
            result_text.len()
        );
    }
    let result = if result_text.trim().is_empty() {
        serde_json::Value::Null
    } else {
        serde_json::from_str(result_text)
            .map_err(|e| Refusal(format!("resultJson is not JSON: {e}")))?
    };
    let robot_id = caller.robot().unwrap_or_default().to_string();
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
    let assignments = s.commit().await?;
    let update = JobUpdate {
        request_id: request_id.to_string(),
        job_status: if last {
            JobStatus::Completed
        } else {
            JobStatus::Running
        },
        step_index: Some(index),
        robot_id: Some(robot_id),
        reason: None,
        assignments,
    };
    emit(
        ledger,
        if last { JOB_COMPLETED } else { TASK_COMPLETED },
        &update,
    )
}

async fn fail_task(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId", "stepIndex", "reason"])?;
    let caller = ledger.caller()?;
    let request_id = a.text(0, "requestId")?;
    let mut s = Scheduler::new(ledger)?;
    let (mut job, index) = assigned_step(
        &mut s,
        &caller,
        request_id,
        a.text(1, "stepIndex")?,
        "fail a task",
    )
    .await?;
    let reason = a.text(2, "reason")?.trim();
    if reason.is_empty() {
        refuse!("the reason is empty; say why the step failed");
    }
    if reason.len() > MAX_REASON_BYTES {
        refuse!(
            "the reason is {} bytes; at most {MAX_REASON_BYTES} are accepted",
            reason.len()
        );
    }
    let robot_id = caller.robot().unwrap_or_default().to_string();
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

async fn expire_task(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId", "stepIndex"])?;
    // Expiry takes a robot out of service: the fleet's own decision, never a user's.
    let caller = ledger.caller()?;
    require_vendor(&caller, &["robot", "admin"], "expire a step")?;
    let request_id = a.text(0, "requestId")?;
    let mut s = Scheduler::new(ledger)?;
    let (mut job, index) = current_step(&mut s, request_id, a.text(1, "stepIndex")?).await?;
    let step = &job.steps[index];
    if step.status != StepStatus::Assigned {
        refuse!(
            "step {index} ({}) of job {request_id} is {}; only an ASSIGNED step has a deadline",
            step.label(),
            step.status.as_str()
        );
    }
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
    require_owner(&caller, &attempt.org, &robot_id, "expire its step")?;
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

/// Re-assigns or fails the step, commits, and emits `TaskAssigned` or `JobFailed`.
async fn finish_retry(
    ledger: &dyn Ledger,
    mut s: Scheduler<'_>,
    request_id: &str,
    index: usize,
    robot_id: &str,
    what: String,
) -> Outcome<Vec<u8>> {
    let reassigned = s
        .retry_or_fail(request_id, index, robot_id, what.clone())
        .await?;
    let fail_reason = s.jobs[request_id].fail_reason.clone();
    let assignments = s.commit().await?;
    let update = JobUpdate {
        request_id: request_id.to_string(),
        job_status: if reassigned {
            JobStatus::Running
        } else {
            JobStatus::Failed
        },
        step_index: Some(index),
        robot_id: Some(robot_id.to_string()),
        reason: if reassigned { Some(what) } else { fail_reason },
        assignments,
    };
    emit(
        ledger,
        if reassigned {
            TASK_ASSIGNED
        } else {
            JOB_FAILED
        },
        &update,
    )
}

async fn get_job(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId"])?;
    require_member(&ledger.caller()?)?;
    json(
        &Scheduler::new(ledger)?
            .existing_job(a.text(0, "requestId")?)
            .await?,
    )
}

async fn list_jobs(ledger: &dyn Ledger, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["status", "pageSize", "bookmark"])?;
    require_member(&ledger.caller()?)?;
    let status = a.text(0, "status")?.trim();
    let size = page_size(a.text(1, "pageSize")?)?;
    let bookmark = a.text(2, "bookmark")?;
    let mut jobs: Vec<Job> = Vec::new();
    let page = if status.is_empty() {
        let page = ledger
            .get_by_partial_key_page(JOB, &[], size, bookmark)
            .await?;
        for (_, bytes) in &page.entries {
            jobs.push(decode("job", bytes)?);
        }
        page
    } else {
        let Some(status) = JobStatus::parse(status) else {
            refuse!(
                "status {status:?} is not one of RUNNING, COMPLETED, FAILED (or empty for all)"
            );
        };
        let page = ledger
            .get_by_partial_key_page(JOB_BY_STATUS, &[status.as_str()], size, bookmark)
            .await?;
        let mut s = Scheduler::new(ledger)?;
        for (_, id) in &page.entries {
            jobs.push(s.existing_job(&String::from_utf8_lossy(id)).await?);
        }
        page
    };
    json(&Page::new(jobs, page.bookmark))
}

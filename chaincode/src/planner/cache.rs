//! The planner transaction's read-through cache: the jobs, robots and queue entries it reads, as
//! it changes them, written back once at the end.

use super::keys::{
    job_by_status_key, job_key, queue_key, robot_index_key, robot_key, robot_type_key,
    running_job_key, QUEUE, ROBOT_KEY,
};
use crate::contract::{check_id, decode, Outcome};
use crate::ledger::{composite_key, TxContext, WriteSet};
use crate::refuse;
use serde::{Deserialize, Serialize};
use skillchain_api::planner::{Assignment, Job, JobStatus, Robot, RobotTypeRecord};
use skillchain_api::time::{Clocks, Timestamp};
use std::collections::{BTreeMap, BTreeSet};

/// A waiting step in its type's queue, bound to the instance expected to take it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(super) struct QueueEntry {
    pub(super) request_id: String,
    pub(super) step_index: usize,
    pub(super) robot_id: String,
    pub(super) since: Timestamp,
}

/// The unit of work of one planner transaction: every job, robot and queue entry it reads, as it
/// changes them, written once at the end. Reads go through it so that the transaction sees its
/// own changes, which Fabric's ledger does not show it. The scheduling rules it applies are
/// [`super::policy`]'s.
pub(super) struct Scheduler<'a> {
    ledger: &'a dyn TxContext,
    /// The transaction's clocks; `now` is their stamp, the time it writes.
    pub(super) clocks: Clocks,
    pub(super) now: Timestamp,
    types: BTreeMap<String, Option<RobotTypeRecord>>,
    pub(super) robots: BTreeMap<String, Robot>,
    /// The type each cached robot is stored under on the ledger (absent: not on the ledger yet).
    stored_robot_type: BTreeMap<String, String>,
    dirty_robots: BTreeSet<String>,
    pub(super) jobs: BTreeMap<String, Job>,
    stored_job_status: BTreeMap<String, JobStatus>,
    dirty_jobs: BTreeSet<String>,
    queue_added: BTreeMap<String, QueueEntry>,
    queue_removed: BTreeSet<String>,
    writes: WriteSet,
    pub(super) assignments: Vec<Assignment>,
}

impl<'a> Scheduler<'a> {
    pub(super) fn new(ledger: &'a dyn TxContext) -> Outcome<Self> {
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

    pub(super) async fn robot_type(&mut self, name: &str) -> Outcome<Option<RobotTypeRecord>> {
        if !self.types.contains_key(name) {
            let record = match self.ledger.get_state(&robot_type_key(name)).await? {
                Some(bytes) => Some(decode("robot type", &bytes)?),
                None => None,
            };
            self.types.insert(name.to_string(), record);
        }
        Ok(self.types[name].clone())
    }

    pub(super) fn put_robot_type(&mut self, record: RobotTypeRecord) {
        self.writes.put_json(robot_type_key(&record.name), &record);
        self.types.insert(record.name.clone(), Some(record));
    }

    pub(super) async fn robot(&mut self, id: &str) -> Outcome<Option<Robot>> {
        if let Some(robot) = self.robots.get(id) {
            return Ok(Some(robot.clone()));
        }
        let Some(robot_type) = self.ledger.get_state(&robot_index_key(id)).await? else {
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
    pub(super) async fn robot_of_type(&mut self, id: &str, robot_type: &str) -> Outcome<Robot> {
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

    pub(super) async fn existing_robot(&mut self, id: &str) -> Outcome<Robot> {
        match self.robot(id).await? {
            Some(robot) => Ok(robot),
            None => refuse!("robot {id} is not registered"),
        }
    }

    pub(super) fn put_robot(&mut self, mut robot: Robot) {
        robot.updated_at = self.now;
        self.dirty_robots.insert(robot.id.clone());
        self.robots.insert(robot.id.clone(), robot);
    }

    /// Every instance of `robot_type`, by id, as this transaction sees them.
    pub(super) async fn robots_of_type(&mut self, robot_type: &str) -> Outcome<Vec<Robot>> {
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

    pub(super) async fn job(&mut self, request_id: &str) -> Outcome<Option<Job>> {
        if let Some(job) = self.jobs.get(request_id) {
            return Ok(Some(job.clone()));
        }
        let Some(bytes) = self.ledger.get_state(&job_key(request_id)).await? else {
            return Ok(None);
        };
        let job: Job = decode("job", &bytes)?;
        self.stored_job_status
            .insert(request_id.to_string(), job.status);
        self.jobs.insert(request_id.to_string(), job.clone());
        Ok(Some(job))
    }

    pub(super) async fn existing_job(&mut self, request_id: &str) -> Outcome<Job> {
        check_id("the request id", request_id)?;
        match self.job(request_id).await? {
            Some(job) => Ok(job),
            None => refuse!("request {request_id} has no job"),
        }
    }

    pub(super) fn put_job(&mut self, job: Job) {
        self.dirty_jobs.insert(job.request_id.clone());
        self.jobs.insert(job.request_id.clone(), job);
    }

    /// The steps waiting for `robot_type` (those bound to `robot_id` only, when given) as this
    /// transaction sees them, oldest first, with their keys.
    pub(super) async fn waiting(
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

    /// Puts `entry`, a waiting step of `robot_type`, in the part of the queue of its robot.
    pub(super) fn add_to_queue(&mut self, robot_type: &str, entry: QueueEntry) {
        self.queue_added.insert(
            queue_key(robot_type, &entry.robot_id, entry.since, &entry.request_id),
            entry,
        );
    }

    pub(super) fn remove_from_queue(&mut self, key: String) {
        if self.queue_added.remove(&key).is_none() {
            self.queue_removed.insert(key);
        }
    }

    /// Robot `id` as queries show it.
    pub(super) async fn robot_now(&mut self, id: &str) -> Outcome<Robot> {
        let robot = self.existing_robot(id).await?;
        self.shown(robot).await
    }

    /// `robot` as queries show it: brought up to date with the job it holds.
    pub(super) async fn shown(&mut self, robot: Robot) -> Outcome<Robot> {
        let job = match &robot.current {
            Some(run) => self.job(&run.request_id).await?,
            None => None,
        };
        Ok(match job {
            Some(job) => robot.caught_up(&job),
            None => robot,
        })
    }

    /// Writes everything this transaction changed, in key order.
    pub(super) async fn commit(mut self) -> Outcome<Vec<Assignment>> {
        for id in &self.dirty_robots {
            let robot = &self.robots[id];
            match self.stored_robot_type.get(id) {
                Some(stored) if *stored == robot.robot_type => {}
                stored => {
                    if let Some(stored) = stored {
                        self.writes.delete(robot_key(stored, id));
                    }
                    self.writes
                        .put(robot_index_key(id), robot.robot_type.as_bytes().to_vec());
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
                        self.writes.delete(job_by_status_key(*stored, id));
                    }
                    self.writes
                        .put(job_by_status_key(job.status, id), id.as_bytes().to_vec());
                    if !job.requester.is_empty() {
                        let key = running_job_key(&job.requester_msp, &job.requester, id);
                        if job.status == JobStatus::Running {
                            // Not empty: Fabric writes an empty value as a delete.
                            self.writes.put(key, id.as_bytes().to_vec());
                        } else if stored == Some(&JobStatus::Running) {
                            self.writes.delete(key);
                        }
                    }
                }
            }
            self.writes.put_json(job_key(id), job);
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

//! The DApp loop of one robot instance.
//!
//! - On start, and after every reconnect, the event streams of both chaincodes are opened from
//!   their checkpoints (from the next commit without one), and then the DApp asks the ledger
//!   which step is assigned to it (`GetRobot` → `current`, checked against `GetJob`): nothing
//!   assigned while it was down, or before its first checkpoint, is missed.
//! - An event whose assignments name this robot (or that is about its step) makes it look again;
//!   the ledger, not the event, says what to do. A checkpoint moves past an event once it has been
//!   acted on.
//! - Steps are executed one at a time, in the order the planner assigns them, with the local
//!   [`crate::journal`] written before and after each execution, so that after a crash a
//!   finished step is reported and not executed again, and an interrupted one is resumed.
//! - Reports are retried on transient errors and conflicts; a refused report is explained from
//!   the ledger: a step that is no longer this robot's (taken by another robot, expired, its job
//!   failed, reported already) is dropped with a log line. A refusal of a step the planner still
//!   assigns to this robot (e.g. an identity without the robot role) is logged and not retried:
//!   the step is left to expire, and never executed twice.
//! - Shutdown: no new step is started; a step under way gets `grace` to finish and be reported,
//!   then it is interrupted and resumed on the next start.

use crate::deadlines::DeadlineWatch;
use crate::executor::{Executor, Step};
use crate::journal::{now_ms, Entry, Journal, JournalFile, StepKey, StepOutcome};
use crate::seam::{concerns, CallError, Chaincode, Checkpoint, RobotLedger};
use skillchain_api::planner::{AttemptOutcome, Job, JobStatus, StepStatus};
use skillchain_api::time::Timestamp;
use skillchain_client::retry::Attempts;
use skillchain_client::{stopped, Backoff, CheckpointFile, Shutdown};
use std::convert::Infallible;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;
use tracing::Instrument;

/// How many times a report is tried before the DApp reconnects and tries again.
const REPORT_ATTEMPTS: u32 = 5;

/// Why the DApp stopped working for now.
enum Stop {
    Shutdown,
    Disconnected,
    Ledger(CallError),
    Io(std::io::Error),
}

impl From<CallError> for Stop {
    fn from(e: CallError) -> Self {
        Stop::Ledger(e)
    }
}

impl From<std::io::Error> for Stop {
    fn from(e: std::io::Error) -> Self {
        Stop::Io(e)
    }
}

/// The step the ledger assigns to this robot.
#[derive(Debug, Clone)]
struct Assigned {
    key: StepKey,
    step_count: usize,
    robot_type: String,
    skill: String,
    plan: String,
    deadline: Timestamp,
}

/// One robot instance's DApp.
pub struct RobotDapp {
    ledger: Arc<dyn RobotLedger>,
    executor: Arc<dyn Executor>,
    robot_id: String,
    journal: JournalFile,
    checkpoints: [CheckpointFile; 2],
    grace: Duration,
    /// Expire other robots' overdue steps this long after their deadlines ([`DeadlineWatch`]).
    deadline_margin: Option<Duration>,
}

impl RobotDapp {
    /// A DApp for robot `robot_id` keeping its journal and checkpoints in `state_dir`
    /// (`journal.json`, `oracle.checkpoint.json`, `planner.checkpoint.json`).
    pub fn new(
        ledger: Arc<dyn RobotLedger>,
        executor: Arc<dyn Executor>,
        robot_id: &str,
        state_dir: &Path,
        grace: Duration,
    ) -> Self {
        let checkpoint = |c: Chaincode| {
            CheckpointFile::new(state_dir.join(format!("{}.checkpoint.json", c.label())))
        };
        RobotDapp {
            ledger,
            executor,
            robot_id: robot_id.into(),
            journal: JournalFile::new(state_dir.join("journal.json")),
            checkpoints: Chaincode::BOTH.map(checkpoint),
            grace,
            deadline_margin: None,
        }
    }

    /// Also runs a [`DeadlineWatch`] beside the DApp, expiring other robots' steps `margin`
    /// after their deadlines.
    pub fn with_deadline_watch(mut self, margin: Duration) -> Self {
        self.deadline_margin = Some(margin);
        self
    }

    /// Runs until `shutdown` becomes true. Fails only if the journal or a checkpoint cannot be
    /// read or written.
    pub async fn run(&self, shutdown: Shutdown) -> std::io::Result<()> {
        let span = tracing::info_span!("robot", robot_id = %self.robot_id);
        let watching = async {
            if let Some(margin) = self.deadline_margin {
                DeadlineWatch::new(self.ledger.clone(), &self.robot_id, margin)
                    .run(shutdown.clone())
                    .await
            }
        };
        let dapp = self.run_inner(shutdown.clone()).instrument(span.clone());
        tokio::pin!(dapp);
        // The watch ends with the DApp; it stops by itself only at shutdown (or at once when off).
        tokio::select! {
            result = &mut dapp => result,
            () = watching.instrument(span) => dapp.await,
        }
    }

    async fn run_inner(&self, mut shutdown: Shutdown) -> std::io::Result<()> {
        let mut journal = self.journal.load(&self.robot_id)?;
        let mut positions = [self.checkpoints[0].load()?, self.checkpoints[1].load()?];
        for (c, p) in Chaincode::BOTH.iter().zip(&positions) {
            if let Some(cp) = p {
                tracing::info!(chaincode = c.label(), block = cp.block, tx_id = %cp.tx_id, "resuming from checkpoint");
            }
        }
        let mut reconnect = Backoff::reconnect();
        while !*shutdown.borrow() {
            let stop = match self
                .session(&mut journal, &mut positions, &mut shutdown, &mut reconnect)
                .await
            {
                Err(stop) => stop,
                Ok(never) => match never {},
            };
            match stop {
                Stop::Shutdown => break,
                Stop::Io(e) => return Err(e),
                Stop::Disconnected => {
                    tracing::warn!("event stream ended; reconnecting from the checkpoints")
                }
                Stop::Ledger(e) => {
                    tracing::warn!(error = %e, retry_in_ms = reconnect.delay().as_millis() as u64, "ledger unavailable; reconnecting")
                }
            }
            if !reconnect.sleep(&mut shutdown).await {
                break;
            }
        }
        tracing::info!("stopped");
        Ok(())
    }

    /// One connection: open both streams, catch up with the ledger, then follow the events;
    /// returns only why it stopped.
    async fn session(
        &self,
        journal: &mut Journal,
        positions: &mut [Option<Checkpoint>; 2],
        shutdown: &mut Shutdown,
        reconnect: &mut Backoff,
    ) -> Result<Infallible, Stop> {
        let mut events = self.ledger.follow(positions.clone()).await?;
        self.reconcile(journal, shutdown).await?;
        reconnect.reset();
        loop {
            let (index, event) = tokio::select! {
                _ = stopped(shutdown) => return Err(Stop::Shutdown),
                event = events.next() => event.ok_or(Stop::Disconnected)?,
            };
            if concerns(&event, &self.robot_id) {
                tracing::debug!(chaincode = %event.chaincode, event = %event.name, tx_id = %event.tx_id, "event for this robot");
                self.reconcile(journal, shutdown).await?;
            }
            let cp = Checkpoint::after(&event);
            self.checkpoints[index].save(&cp)?;
            positions[index] = Some(cp);
        }
    }

    /// The step the ledger assigns to this robot right now, if any.
    async fn assigned(&self) -> Result<Option<Assigned>, CallError> {
        let robot = self.ledger.robot(&self.robot_id).await?;
        let Some(current) = robot.current else {
            return Ok(None);
        };
        let job = self.ledger.job(&current.request_id).await?;
        let Some(step) = job.steps.get(current.step_index) else {
            return Ok(None);
        };
        if job.status != JobStatus::Running
            || step.status != StepStatus::Assigned
            || step.robot_id.as_deref() != Some(self.robot_id.as_str())
        {
            return Ok(None);
        }
        Ok(Some(Assigned {
            key: StepKey {
                request_id: job.request_id.clone(),
                step_index: step.index,
                attempt: step.attempts.len(),
            },
            step_count: job.steps.len(),
            robot_type: step.robot_type.clone(),
            skill: step.skill.clone(),
            plan: job.plan.clone(),
            deadline: step.attempts.last().map(|a| a.deadline).unwrap_or_default(),
        }))
    }

    /// Brings the journal and the ledger together: drops what is no longer this robot's,
    /// reports what is finished, executes what is assigned, until nothing is left to do.
    async fn reconcile(&self, journal: &mut Journal, shutdown: &mut Shutdown) -> Result<(), Stop> {
        loop {
            if *shutdown.borrow() {
                return Err(Stop::Shutdown);
            }
            let current = self.assigned().await?;
            let (entry, assigned, resumed) = match (journal.step.clone(), current) {
                (Some(entry), Some(a)) if entry.key == a.key => (entry, a, true),
                (Some(entry), _) => {
                    self.log_dropped(&entry.key).await;
                    journal.step = None;
                    self.journal.save(journal)?;
                    continue;
                }
                (None, Some(a)) => {
                    let entry = Entry {
                        key: a.key.clone(),
                        skill: a.skill.clone(),
                        started_at_ms: now_ms(),
                        outcome: None,
                        refused: None,
                    };
                    (entry, a, false)
                }
                (None, None) => return Ok(()),
            };
            if entry.refused.is_some() {
                tracing::debug!(request_id = %entry.key.request_id, step = entry.key.step_index, "report was refused; waiting for the step to expire");
                return Ok(());
            }
            let span = tracing::info_span!(
                "step",
                request_id = %assigned.key.request_id,
                step = assigned.key.step_index,
                attempt = assigned.key.attempt,
                skill = %assigned.skill,
            );
            self.work(journal, entry, assigned, resumed, shutdown)
                .instrument(span)
                .await?;
        }
    }

    /// Executes (unless already finished) and reports one step.
    async fn work(
        &self,
        journal: &mut Journal,
        mut entry: Entry,
        assigned: Assigned,
        resumed: bool,
        shutdown: &mut Shutdown,
    ) -> Result<(), Stop> {
        let outcome = match entry.outcome.clone() {
            Some(outcome) => {
                tracing::info!("finished before the restart; reporting it, not executing it again");
                outcome
            }
            None => {
                if resumed {
                    tracing::info!("interrupted before the restart; resuming it");
                } else {
                    journal.step = Some(entry.clone());
                    self.journal.save(journal)?;
                    tracing::info!(robot_type = %assigned.robot_type, "executing");
                }
                let step = Step {
                    request_id: assigned.key.request_id.clone(),
                    step_index: assigned.key.step_index,
                    step_count: assigned.step_count,
                    attempt: assigned.key.attempt,
                    robot_id: self.robot_id.clone(),
                    robot_type: assigned.robot_type.clone(),
                    skill: assigned.skill.clone(),
                    plan: assigned.plan.clone(),
                    deadline: assigned.deadline,
                    started_at: entry.started_at(),
                    resumed,
                };
                let outcome = self.execute(&step, shutdown).await?;
                entry.outcome = Some(outcome.clone());
                journal.step = Some(entry.clone());
                self.journal.save(journal)?;
                outcome
            }
        };
        match self.report(&assigned.key, &outcome).await? {
            Some(refusal) => {
                entry.refused = Some(refusal);
                journal.step = Some(entry);
            }
            None => journal.step = None,
        }
        self.journal.save(journal)?;
        Ok(())
    }

    /// Runs the executor; on shutdown it gets `grace` to finish.
    async fn execute(&self, step: &Step, shutdown: &Shutdown) -> Result<StepOutcome, Stop> {
        let mut watch = shutdown.clone();
        let grace = self.grace;
        tokio::select! {
            outcome = self.executor.execute(step) => Ok(outcome),
            _ = async {
                stopped(&mut watch).await;
                tracing::info!(grace_ms = grace.as_millis() as u64, "termination requested; finishing the step under way");
                tokio::time::sleep(grace).await;
            } => {
                tracing::warn!("grace period over: step interrupted; it resumes on the next start");
                Err(Stop::Shutdown)
            }
        }
    }

    /// Reports the outcome; `Some(refusal)` if the planner refused it while still assigning the
    /// step to this robot.
    async fn report(&self, key: &StepKey, outcome: &StepOutcome) -> Result<Option<String>, Stop> {
        let mut attempts = Attempts::new(REPORT_ATTEMPTS, Backoff::resubmit());
        loop {
            let sent = match outcome {
                StepOutcome::Completed { result } => {
                    self.ledger
                        .complete_task(&key.request_id, key.step_index, &result.to_string())
                        .await
                }
                StepOutcome::Failed { reason } => {
                    self.ledger
                        .fail_task(&key.request_id, key.step_index, reason)
                        .await
                }
            };
            match sent {
                Ok(()) => {
                    match outcome {
                        StepOutcome::Completed { .. } => tracing::info!("completed and reported"),
                        StepOutcome::Failed { reason } => {
                            tracing::warn!(reason = %reason, "failed and reported")
                        }
                    }
                    return Ok(None);
                }
                Err(e) if e.is_refused() => {
                    let message = e.for_people();
                    if self.assigned().await?.is_some_and(|a| a.key == *key) {
                        tracing::error!(error = %message, "the planner refused the report of a step it still assigns to this robot; not retrying, the step will expire");
                        return Ok(Some(message));
                    }
                    self.log_dropped(key).await;
                    return Ok(None);
                }
                Err(e) => {
                    tracing::warn!(attempt = attempts.number(), error = %e, "report failed");
                    if !attempts.again(&e).await {
                        return Err(Stop::Ledger(e));
                    }
                }
            }
        }
    }

    /// Logs why a journaled step is no longer this robot's.
    async fn log_dropped(&self, key: &StepKey) {
        let why = match self.ledger.job(&key.request_id).await {
            Ok(job) => explain(&job, key, &self.robot_id),
            Err(e) => format!("its job cannot be read ({e})"),
        };
        tracing::warn!(request_id = %key.request_id, step = key.step_index, attempt = key.attempt, reason = %why, "dropping a step this robot no longer holds");
    }
}

/// Why step `key` is no longer assigned to `robot_id`, from its job.
fn explain(job: &Job, key: &StepKey, robot_id: &str) -> String {
    let Some(step) = job.steps.get(key.step_index) else {
        return format!("the job has no step {}", key.step_index);
    };
    let mine = key
        .attempt
        .checked_sub(1)
        .and_then(|i| step.attempts.get(i))
        .filter(|a| a.robot_id == robot_id);
    match mine.and_then(|a| a.outcome) {
        Some(AttemptOutcome::Completed) => return "it was reported completed already".into(),
        Some(AttemptOutcome::Failed) => return "it was reported failed already".into(),
        Some(AttemptOutcome::Expired) => {
            let deadline = mine.map(|a| a.deadline.to_string()).unwrap_or_default();
            return format!("it expired (deadline {deadline}) and was taken from this robot");
        }
        Some(AttemptOutcome::Withdrawn) => {
            let why = mine.and_then(|a| a.reason.clone()).unwrap_or_default();
            return format!("it was withdrawn from this robot: {why}");
        }
        None => {}
    }
    if job.status == JobStatus::Failed {
        return format!(
            "its job failed: {}",
            job.fail_reason.as_deref().unwrap_or("no reason given")
        );
    }
    match &step.robot_id {
        Some(other) if other != robot_id => format!("it is assigned to robot {other}"),
        _ => format!(
            "the step is {:?} and not assigned to this robot",
            step.status
        ),
    }
}

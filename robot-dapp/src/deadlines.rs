//! The deadline watch: a robot gone for good must not hold its job forever. Every DApp watches
//! the steps assigned to the other robots and, `margin` after a step's deadline, asks the
//! planner to expire it (`ExpireTask`, which the fleet's robots may call, and only once the
//! deadline passed on the peers' clocks too: a DApp whose clock runs ahead cannot expire a step
//! early); the planner takes the silent robot out of service and gives the step to another free
//! instance of its type, or fails the job when there is none.
//!
//! - It learns of assignments from both chaincodes' events (their `assignments`), and on every
//!   (re)connect from the current steps of the RUNNING jobs, so a deadline set while it was down
//!   is watched too.
//! - A step is read again before it is expired: one reported, re-assigned or expired meanwhile
//!   is left alone. Several DApps may race to expire the same step; one commits, and the
//!   others' refusals are only logged at debug level.
//! - Time is the ledger's: a deadline is a transaction timestamp plus the skill's
//!   `deadlineSeconds`, and [`RobotLedger::now`] is the time this DApp would stamp its own
//!   transactions with. `margin` absorbs the skew between clients' clocks.
//! - Its own steps are not its business: the DApp reports those.

use crate::seam::{CallError, RobotLedger};
use skillchain_api::events::EventFields;
use skillchain_api::planner::{Assignment, JobStatus, StepStatus};
use skillchain_api::time::Timestamp;
use skillchain_client::{stopped, Backoff, Shutdown};
use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Duration;

/// Longest sleep between looks at the clock (the ledger's time may jump, as in tests).
const TICK: Duration = Duration::from_millis(500);

/// A step another robot must finish by `deadline`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Due {
    deadline: Timestamp,
    request_id: String,
    step_index: usize,
    robot_id: String,
}

pub struct DeadlineWatch {
    ledger: Arc<dyn RobotLedger>,
    robot_id: String,
    margin: Duration,
}

impl DeadlineWatch {
    /// The watch of robot `robot_id`'s DApp (which leaves that robot's own steps alone).
    pub fn new(ledger: Arc<dyn RobotLedger>, robot_id: &str, margin: Duration) -> Self {
        DeadlineWatch {
            ledger,
            robot_id: robot_id.into(),
            margin,
        }
    }

    /// Watches until `shutdown` becomes true, reconnecting as needed.
    pub async fn run(&self, mut shutdown: Shutdown) {
        let mut reconnect = Backoff::reconnect();
        while !*shutdown.borrow() {
            match self.session(&mut shutdown, &mut reconnect).await {
                Ok(()) => break,
                Err(e) => {
                    tracing::warn!(error = %e, retry_in_ms = reconnect.delay().as_millis() as u64, "deadline watch: ledger unavailable; reconnecting")
                }
            }
            if !reconnect.sleep(&mut shutdown).await {
                break;
            }
        }
    }

    fn watch(&self, due: &mut BTreeSet<Due>, a: Assignment) {
        if a.robot_id != self.robot_id {
            due.insert(Due {
                deadline: a.deadline,
                request_id: a.request_id,
                step_index: a.step_index,
                robot_id: a.robot_id,
            });
        }
    }

    /// One connection; `Ok` on shutdown.
    async fn session(
        &self,
        shutdown: &mut Shutdown,
        reconnect: &mut Backoff,
    ) -> Result<(), CallError> {
        let mut events = self.ledger.follow([None, None]).await?;
        let mut due = BTreeSet::new();
        for job in self.ledger.running_jobs().await? {
            let Some(step) = job.steps.get(job.current_step) else {
                continue;
            };
            if let (StepStatus::Assigned, Some(attempt)) = (step.status, step.attempts.last()) {
                self.watch(
                    &mut due,
                    Assignment {
                        request_id: job.request_id.clone(),
                        step_index: step.index,
                        robot_id: attempt.robot_id.clone(),
                        robot_type: step.robot_type.clone(),
                        skill: step.skill.clone(),
                        assigned_at: attempt.assigned_at,
                        deadline: attempt.deadline,
                    },
                );
            }
        }
        reconnect.reset();
        let due_at = |d: &Due| d.deadline.plus(self.margin);
        loop {
            let now = self.ledger.now();
            let wait = due
                .first()
                .map_or(TICK, |d| now.duration_until(due_at(d)).min(TICK));
            tokio::select! {
                _ = stopped(shutdown) => return Ok(()),
                event = events.next() => {
                    let (_, event) = event.ok_or_else(|| CallError::events("planner events", "the event stream ended"))?;
                    for a in assignments(&event.payload) {
                        self.watch(&mut due, a);
                    }
                }
                _ = tokio::time::sleep(wait) => {
                    while let Some(d) = due.first().cloned() {
                        if due_at(&d) > self.ledger.now() {
                            break;
                        }
                        due.pop_first();
                        self.expire_if_overdue(&d).await?;
                    }
                }
            }
        }
    }

    /// Expires `d` unless the ledger says it is no longer due.
    async fn expire_if_overdue(&self, d: &Due) -> Result<(), CallError> {
        let job = self.ledger.job(&d.request_id).await?;
        let still_due = job.status == JobStatus::Running
            && job.current_step == d.step_index
            && job.steps.get(d.step_index).is_some_and(|s| {
                s.status == StepStatus::Assigned
                    && s.attempts
                        .last()
                        .is_some_and(|a| a.robot_id == d.robot_id && a.deadline == d.deadline)
            });
        if !still_due {
            return Ok(());
        }
        match self.ledger.expire_task(&d.request_id, d.step_index).await {
            Ok(()) => {
                tracing::warn!(request_id = %d.request_id, step = d.step_index, robot_id = %d.robot_id, deadline = %d.deadline, "expired a step its robot left past the deadline")
            }
            Err(e) if e.is_refused() => {
                tracing::debug!(request_id = %d.request_id, step = d.step_index, error = %e.for_people(), "ExpireTask refused (handled by someone else)")
            }
            // The reconnect's scan of the running jobs finds the step again.
            Err(e) => return Err(e),
        }
        Ok(())
    }
}

/// The assignments of an event payload (none when it has none or is unreadable).
fn assignments(payload: &[u8]) -> Vec<Assignment> {
    EventFields::parse(payload)
        .map(|e| e.assignments)
        .unwrap_or_default()
}

//! What a robot DApp needs from the ledger, as a trait: the event streams of both chaincodes
//! (assignments ride in the planner's events and in the oracle's `PlanCommitted`, since Fabric
//! keeps only the outermost chaincode's event), the robot's record and a job (to learn which step
//! is assigned to it), and `CompleteTask` / `FailTask`. [`ChannelRobotLedger`] is its one
//! implementation, over any `skillchain-client` [`Channel`]: the Fabric Gateway, or in tests the
//! in-memory channel with the real contracts (`skillchain_client::memory`).

use async_trait::async_trait;
use skillchain_api::events::EventFields;
use skillchain_api::planner::{Job, JobStatus, Robot};
use skillchain_api::time::Timestamp;
pub use skillchain_client::contracts::Chaincode;
use skillchain_client::contracts::PlannerApi;
pub use skillchain_client::{CallError, Checkpoint, LedgerEvent};
use skillchain_client::{Channel, Follower};
use std::sync::Arc;

#[async_trait]
pub trait RobotLedger: Send + Sync {
    /// Both chaincodes' events (indexed as [`Chaincode::BOTH`]), each after its checkpoint.
    async fn follow(&self, from: [Option<Checkpoint>; 2]) -> Result<Follower<'_>, CallError>;
    /// `planner.GetRobot(robotId)`.
    async fn robot(&self, robot_id: &str) -> Result<Robot, CallError>;
    /// `planner.GetJob(requestId)`.
    async fn job(&self, request_id: &str) -> Result<Job, CallError>;
    /// `planner.CompleteTask(requestId, stepIndex, resultJson)`, waiting for the commit.
    async fn complete_task(
        &self,
        request_id: &str,
        step_index: usize,
        result_json: &str,
    ) -> Result<(), CallError>;
    /// Every RUNNING job (`planner.ListJobs`, all pages).
    async fn running_jobs(&self) -> Result<Vec<Job>, CallError>;
    /// `planner.ExpireTask(requestId, stepIndex)`, waiting for the commit.
    async fn expire_task(&self, request_id: &str, step_index: usize) -> Result<(), CallError>;
    /// The time this client stamps its transactions with: the ledger's clock as it sees it.
    fn now(&self) -> Timestamp;
    /// `planner.FailTask(requestId, stepIndex, reason)`, waiting for the commit.
    async fn fail_task(
        &self,
        request_id: &str,
        step_index: usize,
        reason: &str,
    ) -> Result<(), CallError>;
}

/// [`RobotLedger`] over one robot identity's [`Channel`], with the names the two chaincodes are
/// deployed under.
pub struct ChannelRobotLedger {
    channel: Arc<dyn Channel>,
    oracle: String,
    planner: PlannerApi,
}

impl ChannelRobotLedger {
    pub fn new(channel: Arc<dyn Channel>, oracle: &str, planner: &str) -> Self {
        ChannelRobotLedger {
            planner: PlannerApi::new(channel.clone(), planner),
            oracle: oracle.into(),
            channel,
        }
    }
}

#[async_trait]
impl RobotLedger for ChannelRobotLedger {
    async fn follow(&self, from: [Option<Checkpoint>; 2]) -> Result<Follower<'_>, CallError> {
        let [oracle, planner] = from;
        let chaincodes = [
            (self.oracle.as_str(), oracle),
            (self.planner.name(), planner),
        ];
        Follower::open(&*self.channel, chaincodes).await
    }

    async fn robot(&self, robot_id: &str) -> Result<Robot, CallError> {
        self.planner.get_robot(robot_id).await
    }

    async fn job(&self, request_id: &str) -> Result<Job, CallError> {
        self.planner.get_job(request_id).await
    }

    async fn complete_task(
        &self,
        request_id: &str,
        step_index: usize,
        result_json: &str,
    ) -> Result<(), CallError> {
        let done = self
            .planner
            .complete_task(request_id, step_index, result_json);
        done.await.map(drop)
    }

    async fn running_jobs(&self) -> Result<Vec<Job>, CallError> {
        self.planner.jobs(JobStatus::Running).await
    }

    async fn expire_task(&self, request_id: &str, step_index: usize) -> Result<(), CallError> {
        self.planner
            .expire_task(request_id, step_index)
            .await
            .map(drop)
    }

    fn now(&self) -> Timestamp {
        self.channel.now()
    }

    async fn fail_task(
        &self,
        request_id: &str,
        step_index: usize,
        reason: &str,
    ) -> Result<(), CallError> {
        self.planner
            .fail_task(request_id, step_index, reason)
            .await
            .map(drop)
    }
}

/// Whether an event may change what `robot_id` has to do: it assigns a step to the robot, or it
/// is about the robot's own step (completed, failed, expired). Unreadable payloads count, so
/// the DApp looks at the ledger rather than miss something.
pub fn concerns(event: &LedgerEvent, robot_id: &str) -> bool {
    match EventFields::parse(&event.payload) {
        Some(p) => {
            p.robot_id.as_deref() == Some(robot_id)
                || p.assignments.iter().any(|a| a.robot_id == robot_id)
        }
        None => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_api::events;

    fn event(payload: &str) -> LedgerEvent {
        LedgerEvent {
            block: 1,
            tx_id: "t".into(),
            chaincode: skillchain_api::PLANNER_CHAINCODE.into(),
            name: events::TASK_COMPLETED.into(),
            payload: payload.as_bytes().to_vec(),
        }
    }

    #[test]
    fn an_event_concerns_the_robots_it_assigns_or_names() {
        let assigned = event(
            r#"{"requestId":"r","jobStatus":"RUNNING","stepIndex":0,"robotId":"vulcan-1","assignments":[{"requestId":"r","stepIndex":1,"robotId":"atlas-1","robotType":"Atlas","skill":"Grasp","assignedAt":"2026-06-18T07:48:16Z","deadline":"2026-06-18T07:53:16Z"}]}"#,
        );
        assert!(concerns(&assigned, "atlas-1"));
        assert!(concerns(&assigned, "vulcan-1"));
        assert!(!concerns(&assigned, "iris-1"));
        let intent = event(r#"{"id":"r","intent":"weld","status":"PENDING"}"#);
        assert!(!concerns(&intent, "atlas-1"));
        assert!(concerns(&event("not json"), "atlas-1"));
    }
}

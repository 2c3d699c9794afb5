//! [`RobotLedger`] over a peer's Fabric Gateway, with `skillchain-client` (connection file,
//! gateway calls, error classification and event streams are documented there).

use crate::ledger::{
    all_running, parse_job, parse_robot, Chaincode, Checkpoint, EventStream, LedgerError,
    RobotLedger, SubmitError,
};
use async_trait::async_trait;
use skillchain_api::planner;
use skillchain_api::planner::{Job, Robot};
use skillchain_api::time::Timestamp;
use skillchain_client::FabricClient;

/// One robot identity's gateway connection.
pub struct FabricRobotLedger {
    client: FabricClient,
    oracle: String,
    planner: String,
}

impl FabricRobotLedger {
    /// `oracle` and `planner` are the names the two chaincodes are deployed under.
    pub fn new(client: FabricClient, oracle: &str, planner: &str) -> Self {
        FabricRobotLedger {
            client,
            oracle: oracle.into(),
            planner: planner.into(),
        }
    }
}

#[async_trait]
impl RobotLedger for FabricRobotLedger {
    async fn events(
        &self,
        chaincode: Chaincode,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, LedgerError> {
        let name = match chaincode {
            Chaincode::Oracle => &self.oracle,
            Chaincode::Planner => &self.planner,
        };
        self.client.events(name, checkpoint).await
    }

    async fn robot(&self, robot_id: &str) -> Result<Robot, LedgerError> {
        parse_robot(
            &self
                .client
                .evaluate(&self.planner, planner::GET_ROBOT, &[robot_id])
                .await?,
        )
    }

    async fn job(&self, request_id: &str) -> Result<Job, LedgerError> {
        parse_job(
            &self
                .client
                .evaluate(&self.planner, planner::GET_JOB, &[request_id])
                .await?,
        )
    }

    async fn complete_task(
        &self,
        request_id: &str,
        step_index: usize,
        result_json: &str,
    ) -> Result<(), SubmitError> {
        let index = step_index.to_string();
        self.client
            .submit(
                &self.planner,
                planner::COMPLETE_TASK,
                &[request_id, &index, result_json],
            )
            .await
            .map(drop)
    }

    async fn running_jobs(&self) -> Result<Vec<Job>, LedgerError> {
        all_running(|bookmark| async move {
            self.client
                .evaluate(
                    &self.planner,
                    planner::LIST_JOBS,
                    &["RUNNING", "100", &bookmark],
                )
                .await
        })
        .await
    }

    async fn expire_task(&self, request_id: &str, step_index: usize) -> Result<(), SubmitError> {
        let index = step_index.to_string();
        self.client
            .submit(&self.planner, planner::EXPIRE_TASK, &[request_id, &index])
            .await
            .map(drop)
    }

    /// The Gateway client stamps proposals with this machine's clock.
    fn now(&self) -> Timestamp {
        Timestamp::from_system_time(std::time::SystemTime::now())
    }

    async fn fail_task(
        &self,
        request_id: &str,
        step_index: usize,
        reason: &str,
    ) -> Result<(), SubmitError> {
        let index = step_index.to_string();
        self.client
            .submit(
                &self.planner,
                planner::FAIL_TASK,
                &[request_id, &index, reason],
            )
            .await
            .map(drop)
    }
}

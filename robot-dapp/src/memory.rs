//! [`RobotLedger`] over `skillchain-chaincode`'s in-memory channel, with the real contracts, for
//! tests and offline runs. Event streams are `skillchain-client`'s [`MemoryEvents`]; tests can
//! make the next reports fail, or hang before or after they commit (a DApp killed at that
//! moment), as a gateway would.

use crate::ledger::{
    all_running, parse_job, parse_robot, Chaincode, Checkpoint, EventStream, LedgerError,
    RobotLedger, SubmitError,
};
use async_trait::async_trait;
use skillchain_api::identity::Caller;
use skillchain_api::planner;
use skillchain_api::planner::{Job, Robot};
use skillchain_api::time::Timestamp;
use skillchain_chaincode::memory::MemoryNetwork;
use skillchain_client::memory::MemoryEvents;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// What happens to one upcoming `CompleteTask` or `FailTask`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReportFault {
    /// Fails with this error without reaching the chaincode.
    Error(SubmitError),
    /// Never returns and never reaches the chaincode.
    HangBeforeCommit,
    /// Commits, then never returns.
    HangAfterCommit,
}

/// The in-memory channel seen by one robot identity.
pub struct MemoryRobotLedger {
    net: Arc<MemoryNetwork>,
    events: MemoryEvents,
    caller: Caller,
    oracle: String,
    planner: String,
    faults: Mutex<VecDeque<ReportFault>>,
    opened: AtomicUsize,
}

impl MemoryRobotLedger {
    /// `caller` is the robot's identity; `oracle` and `planner` the chaincode names.
    pub fn new(
        net: Arc<MemoryNetwork>,
        events: MemoryEvents,
        caller: Caller,
        oracle: &str,
        planner: &str,
    ) -> Self {
        MemoryRobotLedger {
            net,
            events,
            caller,
            oracle: oracle.into(),
            planner: planner.into(),
            faults: Mutex::new(VecDeque::new()),
            opened: AtomicUsize::new(0),
        }
    }

    /// The next reports meet these faults, in order.
    pub fn fault_next_reports(&self, faults: impl IntoIterator<Item = ReportFault>) {
        self.faults.lock().unwrap().extend(faults);
    }

    /// How many event streams have been opened (a DApp opens two per connection), so tests
    /// know when it listens.
    pub fn streams_opened(&self) -> usize {
        self.opened.load(Ordering::SeqCst)
    }

    async fn query(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, LedgerError> {
        self.net
            .submit(&self.planner, &self.caller, function, args)
            .await
            .result
            .map_err(LedgerError)
    }

    async fn report(&self, function: &str, args: &[&str]) -> Result<(), SubmitError> {
        let fault = self.faults.lock().unwrap().pop_front();
        match fault {
            Some(ReportFault::Error(e)) => return Err(e),
            Some(ReportFault::HangBeforeCommit) => std::future::pending().await,
            _ => {}
        }
        let result = self
            .net
            .submit(&self.planner, &self.caller, function, args)
            .await
            .result;
        if fault == Some(ReportFault::HangAfterCommit) {
            std::future::pending::<()>().await;
        }
        result.map(drop).map_err(SubmitError::Refused)
    }
}

#[async_trait]
impl RobotLedger for MemoryRobotLedger {
    async fn events(
        &self,
        chaincode: Chaincode,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, LedgerError> {
        let name = match chaincode {
            Chaincode::Oracle => &self.oracle,
            Chaincode::Planner => &self.planner,
        };
        let stream = self.events.open(name, checkpoint);
        self.opened.fetch_add(1, Ordering::SeqCst);
        Ok(stream)
    }

    async fn robot(&self, robot_id: &str) -> Result<Robot, LedgerError> {
        parse_robot(&self.query(planner::GET_ROBOT, &[robot_id]).await?)
    }

    async fn job(&self, request_id: &str) -> Result<Job, LedgerError> {
        parse_job(&self.query(planner::GET_JOB, &[request_id]).await?)
    }

    async fn complete_task(
        &self,
        request_id: &str,
        step_index: usize,
        result_json: &str,
    ) -> Result<(), SubmitError> {
        let index = step_index.to_string();
        self.report(planner::COMPLETE_TASK, &[request_id, &index, result_json])
            .await
    }

    async fn running_jobs(&self) -> Result<Vec<Job>, LedgerError> {
        all_running(|bookmark| async move {
            self.query(planner::LIST_JOBS, &["RUNNING", "100", &bookmark])
                .await
        })
        .await
    }

    async fn expire_task(&self, request_id: &str, step_index: usize) -> Result<(), SubmitError> {
        let index = step_index.to_string();
        self.net
            .submit(
                &self.planner,
                &self.caller,
                planner::EXPIRE_TASK,
                &[request_id, &index],
            )
            .await
            .result
            .map(drop)
            .map_err(SubmitError::Refused)
    }

    /// The in-memory channel's clock, which tests set and advance.
    fn now(&self) -> Timestamp {
        self.net.now()
    }

    async fn fail_task(
        &self,
        request_id: &str,
        step_index: usize,
        reason: &str,
    ) -> Result<(), SubmitError> {
        let index = step_index.to_string();
        self.report(planner::FAIL_TASK, &[request_id, &index, reason])
            .await
    }
}

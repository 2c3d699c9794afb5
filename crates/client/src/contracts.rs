//! Typed handles on the two contracts, as the official Fabric client shapes them (gateway →
//! network → contract): a [`Channel`] and the name a chaincode is deployed under make an
//! [`OracleApi`] or a [`PlannerApi`], whose methods take and return `skillchain-api`'s types.
//! Every answer is decoded here, once, with an error that names the function; the List
//! functions are read to the end page by page here, once.
//!
//! Submissions return the transaction's response payload undecoded: it committed, so a payload
//! this client cannot read must not look like a failed submission ([`decode`] reads it).

use crate::channel::Channel;
use crate::error::CallError;
use crate::retry::submit_for_a_person;
use serde::de::DeserializeOwned;
use skillchain_api::committee::CommitteeView;
use skillchain_api::oracle::{
    self, ApprovalPolicy, ReputationView, Request, RequestStatus, RequestWithReport,
};
use skillchain_api::planner::{self, Job, JobStatus, Robot};
use skillchain_api::reputation::ReputationEpoch;
use skillchain_api::Page;
use skillchain_plan::{Catalog, Conditions};
use std::sync::Arc;

/// Rows asked for per page when a listing is read whole.
const PAGE_SIZE: usize = 100;
/// Bound on the pages of one listing read whole (100 000 records: more than any channel holds
/// PENDING or RUNNING at once).
const MAX_PAGES: usize = 1000;

/// The two SkillChain chaincodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chaincode {
    Oracle,
    Planner,
}

impl Chaincode {
    pub const BOTH: [Chaincode; 2] = [Chaincode::Oracle, Chaincode::Planner];

    /// Short name, for file names and logs.
    pub fn label(self) -> &'static str {
        match self {
            Chaincode::Oracle => "oracle",
            Chaincode::Planner => "planner",
        }
    }
}

/// The names the two chaincodes are deployed under.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Chaincodes {
    pub oracle: String,
    pub planner: String,
}

impl Chaincodes {
    pub fn name(&self, chaincode: Chaincode) -> &str {
        match chaincode {
            Chaincode::Oracle => &self.oracle,
            Chaincode::Planner => &self.planner,
        }
    }
}

impl Default for Chaincodes {
    fn default() -> Self {
        Chaincodes {
            oracle: skillchain_api::ORACLE_CHAINCODE.into(),
            planner: skillchain_api::PLANNER_CHAINCODE.into(),
        }
    }
}

/// `bytes`, which `function` answered, as `T`.
pub fn decode<T: DeserializeOwned>(function: &str, bytes: &[u8]) -> Result<T, CallError> {
    serde_json::from_slice(bytes)
        .map_err(|e| CallError::unreadable(function, format!("unreadable JSON: {e}")))
}

/// `GetCatalog`'s answer as a catalog.
pub fn decode_catalog(bytes: &[u8]) -> Result<Catalog, CallError> {
    Catalog::from_json(&String::from_utf8_lossy(bytes)).map_err(|e| {
        CallError::unreadable(planner::GET_CATALOG, format!("an unusable catalog: {e}"))
    })
}

/// One chaincode of one channel, as one identity sees it.
#[derive(Clone)]
struct Contract {
    channel: Arc<dyn Channel>,
    name: String,
}

impl Contract {
    async fn evaluate(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, CallError> {
        self.channel.evaluate(&self.name, function, args).await
    }

    async fn read<T: DeserializeOwned>(
        &self,
        function: &str,
        args: &[&str],
    ) -> Result<T, CallError> {
        decode(function, &self.evaluate(function, args).await?)
    }

    async fn submit(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, CallError> {
        self.channel.submit(&self.name, function, args).await
    }

    /// Every record `function(status, size, bookmark)` lists, page after page.
    async fn read_all<T: DeserializeOwned>(
        &self,
        function: &str,
        status: &str,
    ) -> Result<Vec<T>, CallError> {
        let size = PAGE_SIZE.to_string();
        let mut all = Vec::new();
        let mut bookmark = String::new();
        for _ in 0..MAX_PAGES {
            let page: Page<T> = self.read(function, &[status, &size, &bookmark]).await?;
            let last = page.items.is_empty() || page.bookmark.is_empty();
            all.extend(page.items);
            if last {
                break;
            }
            bookmark = page.bookmark;
        }
        Ok(all)
    }
}

/// OracleSC, the `oracle` chaincode: requests, reports, reputations, the committee.
#[derive(Clone)]
pub struct OracleApi(Contract);

impl OracleApi {
    pub fn new(channel: Arc<dyn Channel>, name: &str) -> OracleApi {
        OracleApi(Contract {
            channel,
            name: name.into(),
        })
    }

    /// The name the chaincode is deployed under.
    pub fn name(&self) -> &str {
        &self.0.name
    }

    pub async fn get_request(&self, id: &str) -> Result<Request, CallError> {
        self.0.read(oracle::GET_REQUEST, &[id]).await
    }

    /// The request with its report so far (in committee mode: the commitments and reveals).
    pub async fn get_request_with_report(&self, id: &str) -> Result<RequestWithReport, CallError> {
        self.0.read(oracle::GET_REQUEST, &[id]).await
    }

    /// Every request of `status`, oldest first.
    pub async fn requests(&self, status: RequestStatus) -> Result<Vec<Request>, CallError> {
        self.0
            .read_all(oracle::LIST_REQUESTS, status.as_str())
            .await
    }

    /// Every registered provider with its reputation.
    pub async fn get_reputations(&self) -> Result<Vec<ReputationView>, CallError> {
        self.0.read(oracle::GET_REPUTATIONS, &[]).await
    }

    /// The latest reputation epoch, its snapshot and whether a fold is due
    /// (`GetReputationEpoch`).
    pub async fn get_reputation_epoch(&self) -> Result<ReputationEpoch, CallError> {
        self.0.read(oracle::GET_REPUTATION_EPOCH, &[]).await
    }

    /// The epoch the next report weighs with: the latest, once this identity (an oracle node)
    /// began the next one if the latest has its rounds (`FoldReputations`). Another node's fold
    /// ordered first, or beside this one, is as good; any other refusal is logged and the latest
    /// epoch weighed with all the same (rounds go on; their reputations lag until some node
    /// folds).
    pub async fn epoch_to_weigh_with(&self) -> Result<ReputationEpoch, CallError> {
        let epoch = self.get_reputation_epoch().await?;
        if !epoch.fold_due() {
            return Ok(epoch);
        }
        let next = (epoch.epoch + 1).to_string();
        match self.0.submit(oracle::FOLD_REPUTATIONS, &[&next]).await {
            Ok(_) => {}
            Err(e) if e.is_conflict() => {}
            Err(e) if e.refusal().is_some_and(|m| m.contains("has begun already")) => {}
            Err(e) => {
                tracing::warn!(epoch = %next, error = %e, "cannot fold the reputations; weighing with the latest epoch's")
            }
        }
        self.get_reputation_epoch().await
    }

    /// The conditions of the catalog's skills (validated against it when they were set).
    pub async fn get_conditions(&self) -> Result<Conditions, CallError> {
        self.0.read(oracle::GET_CONDITIONS, &[]).await
    }

    pub async fn get_committee(&self) -> Result<CommitteeView, CallError> {
        self.0.read(oracle::GET_COMMITTEE, &[]).await
    }

    /// `SubmitIntent(intent)`: the new request's JSON.
    /// Submitted again while it did not commit ([`submit_for_a_person`]).
    pub async fn submit_intent(&self, intent: &str) -> Result<Vec<u8>, CallError> {
        let c = &self.0;
        submit_for_a_person(&*c.channel, &c.name, oracle::SUBMIT_INTENT, &[intent]).await
    }

    /// `SubmitIntentForApproval(intent)`: the new request's JSON; its verified plan waits for
    /// [`OracleApi::approve_intent`] or [`OracleApi::reject_intent`].
    pub async fn submit_intent_for_approval(&self, intent: &str) -> Result<Vec<u8>, CallError> {
        let c = &self.0;
        let function = oracle::SUBMIT_INTENT_FOR_APPROVAL;
        submit_for_a_person(&*c.channel, &c.name, function, &[intent]).await
    }

    /// `ApproveIntent(requestId)`: the plan becomes the job; the `PlanCommitted` payload.
    pub async fn approve_intent(&self, request_id: &str) -> Result<Vec<u8>, CallError> {
        self.0.submit(oracle::APPROVE_INTENT, &[request_id]).await
    }

    /// `RejectIntent(requestId, reason)`: the request's JSON as it is now, PENDING for its
    /// feedback round or, after the second rejection, FAILED.
    pub async fn reject_intent(
        &self,
        request_id: &str,
        reason: &str,
    ) -> Result<Vec<u8>, CallError> {
        self.0
            .submit(oracle::REJECT_INTENT, &[request_id, reason])
            .await
    }

    /// `SetApprovalPolicy(policy)` (the users' admin): the stored setting's JSON.
    pub async fn set_approval_policy(&self, policy: ApprovalPolicy) -> Result<Vec<u8>, CallError> {
        self.0
            .submit(oracle::SET_APPROVAL_POLICY, &[policy.as_str()])
            .await
    }

    /// `SubmitPlan(requestId, reportJson)`: the `PlanCommitted` payload.
    pub async fn submit_plan(
        &self,
        request_id: &str,
        report_json: &str,
    ) -> Result<Vec<u8>, CallError> {
        self.0
            .submit(oracle::SUBMIT_PLAN, &[request_id, report_json])
            .await
    }

    /// Any other function (`CommitAnswer`, `RegisterOracle`, `SetOracleMode`…).
    pub async fn submit(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, CallError> {
        self.0.submit(function, args).await
    }
}

/// PlannerSC, the `planner` chaincode: the robots, the catalog, the jobs and their steps.
#[derive(Clone)]
pub struct PlannerApi(Contract);

impl PlannerApi {
    pub fn new(channel: Arc<dyn Channel>, name: &str) -> PlannerApi {
        PlannerApi(Contract {
            channel,
            name: name.into(),
        })
    }

    /// The name the chaincode is deployed under.
    pub fn name(&self) -> &str {
        &self.0.name
    }

    pub async fn get_catalog(&self) -> Result<Catalog, CallError> {
        decode_catalog(&self.0.evaluate(planner::GET_CATALOG, &[]).await?)
    }

    pub async fn get_robot(&self, robot_id: &str) -> Result<Robot, CallError> {
        self.0.read(planner::GET_ROBOT, &[robot_id]).await
    }

    pub async fn get_job(&self, request_id: &str) -> Result<Job, CallError> {
        self.0.read(planner::GET_JOB, &[request_id]).await
    }

    /// Every job of `status`.
    pub async fn jobs(&self, status: JobStatus) -> Result<Vec<Job>, CallError> {
        self.0.read_all(planner::LIST_JOBS, status.as_str()).await
    }

    /// `CompleteTask(requestId, stepIndex, resultJson)`.
    pub async fn complete_task(
        &self,
        request_id: &str,
        step_index: usize,
        result_json: &str,
    ) -> Result<Vec<u8>, CallError> {
        let step = (request_id, step_index);
        self.on_step(planner::COMPLETE_TASK, step, Some(result_json))
            .await
    }

    /// `FailTask(requestId, stepIndex, reason)`.
    pub async fn fail_task(
        &self,
        request_id: &str,
        step_index: usize,
        reason: &str,
    ) -> Result<Vec<u8>, CallError> {
        let step = (request_id, step_index);
        self.on_step(planner::FAIL_TASK, step, Some(reason)).await
    }

    /// `ExpireTask(requestId, stepIndex)`.
    pub async fn expire_task(
        &self,
        request_id: &str,
        step_index: usize,
    ) -> Result<Vec<u8>, CallError> {
        let step = (request_id, step_index);
        self.on_step(planner::EXPIRE_TASK, step, None).await
    }

    /// `function(requestId, stepIndex[, detail])`: what a robot says of a step.
    async fn on_step(
        &self,
        function: &str,
        (request_id, step_index): (&str, usize),
        detail: Option<&str>,
    ) -> Result<Vec<u8>, CallError> {
        let index = step_index.to_string();
        let mut args = vec![request_id, index.as_str()];
        args.extend(detail);
        self.0.submit(function, &args).await
    }

    /// `SetRobotAvailability(robotId, available)`.
    pub async fn set_robot_availability(
        &self,
        robot_id: &str,
        available: bool,
    ) -> Result<Vec<u8>, CallError> {
        let available = if available { "true" } else { "false" };
        self.0
            .submit(planner::SET_ROBOT_AVAILABILITY, &[robot_id, available])
            .await
    }

    /// Any other function (`RegisterRobot`, `SetPlanLimit`…).
    pub async fn submit(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, CallError> {
        self.0.submit(function, args).await
    }
}

//! What the daemon needs from the ledger, as a trait: the `oracle` chaincode's event stream from a
//! checkpoint (a [`Follower`]), the PENDING requests, one request, the planner's catalog, the registered providers
//! with their reputations, the reputation epoch a report weighs with, and `SubmitPlan`. [`ChannelOracleNodeLedger`] is its one implementation, over
//! any `skillchain-client` [`Channel`]: the Fabric Gateway ([`ChannelOracleNodeLedger::connect`]) or, in
//! tests, the in-memory channel with the real contracts (`skillchain_client::memory`).

use async_trait::async_trait;
use skillchain_api::oracle::{self, ReputationView, Request, RequestStatus, RequestWithReport};
use skillchain_api::reputation::ReputationEpoch;
use skillchain_api::time::Timestamp;
use skillchain_client::contracts::{OracleApi, PlannerApi};
pub use skillchain_client::{CallError, Checkpoint, ErrorKind, LedgerEvent, Stage};
use skillchain_client::{Channel, ConnectionFile, FabricClient, Follower};
use skillchain_plan::{Catalog, Conditions};
use std::sync::Arc;

#[async_trait]
pub trait OracleNodeLedger: Send + Sync {
    /// The enrollment id of this daemon's identity: the oracle id it is registered under.
    fn identity(&self) -> &str;
    /// The time a transaction submitted now carries (Fabric: the client's clock).
    fn now(&self) -> Timestamp {
        Timestamp::from_system_time(std::time::SystemTime::now())
    }
    /// The oracle chaincode's events: after `checkpoint` (the events of its block that follow
    /// its transaction, then every later block), or from the next commit without one.
    async fn follow(&self, checkpoint: Option<Checkpoint>) -> Result<Follower<'_>, CallError>;
    /// Every PENDING request, oldest first.
    async fn pending_requests(&self) -> Result<Vec<Request>, CallError>;
    async fn request(&self, id: &str) -> Result<Request, CallError>;
    /// A committee-mode request with its commitments and reveals.
    async fn committee_round(&self, id: &str) -> Result<RequestWithReport, CallError>;
    /// The planner's catalog.
    async fn catalog(&self) -> Result<Catalog, CallError>;
    /// The conditions of the catalog's skills, which SubmitPlan checks every answer against.
    async fn conditions(&self) -> Result<Conditions, CallError>;
    /// Every registered provider with its reputation, every round counted (for display).
    async fn standings(&self) -> Result<Vec<ReputationView>, CallError>;
    /// The reputation epoch the next report weighs with, after beginning the next one when the
    /// latest has its rounds (`FoldReputations`, which this oracle node may submit).
    async fn epoch_to_weigh_with(&self) -> Result<ReputationEpoch, CallError>;
    /// `SubmitPlan(requestId, reportJson)`, waiting for the commit; the `PlanCommitted` payload.
    async fn submit_plan(&self, request_id: &str, report_json: &str) -> Result<Vec<u8>, CallError> {
        self.submit_oracle(oracle::SUBMIT_PLAN, &[request_id, report_json])
            .await
    }
    /// Any function of the `oracle` chaincode (committee mode: `CommitAnswer`, `RevealAnswer`,
    /// `FinalizePlan`), waiting for the commit; its response payload.
    async fn submit_oracle(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, CallError>;
}

/// [`OracleNodeLedger`] over one oracle identity's [`Channel`], with the names the two chaincodes
/// are deployed under.
pub struct ChannelOracleNodeLedger {
    channel: Arc<dyn Channel>,
    oracle: OracleApi,
    planner: PlannerApi,
}

impl ChannelOracleNodeLedger {
    pub fn new(channel: Arc<dyn Channel>, oracle: &str, planner: &str) -> Self {
        ChannelOracleNodeLedger {
            oracle: OracleApi::new(channel.clone(), oracle),
            planner: PlannerApi::new(channel.clone(), planner),
            channel,
        }
    }

    /// Over the Fabric Gateway, as the identity of `connection`.
    pub async fn connect(
        connection: &ConnectionFile,
        channel: &str,
        oracle: &str,
        planner: &str,
    ) -> Result<ChannelOracleNodeLedger, CallError> {
        let client = FabricClient::connect(connection, channel).await?;
        Ok(ChannelOracleNodeLedger::new(
            Arc::new(client),
            oracle,
            planner,
        ))
    }
}

#[async_trait]
impl OracleNodeLedger for ChannelOracleNodeLedger {
    fn identity(&self) -> &str {
        self.channel.identity()
    }

    fn now(&self) -> Timestamp {
        self.channel.now()
    }

    async fn follow(&self, checkpoint: Option<Checkpoint>) -> Result<Follower<'_>, CallError> {
        Follower::open(&*self.channel, [(self.oracle.name(), checkpoint)]).await
    }

    async fn pending_requests(&self) -> Result<Vec<Request>, CallError> {
        self.oracle.requests(RequestStatus::Pending).await
    }

    async fn request(&self, id: &str) -> Result<Request, CallError> {
        self.oracle.get_request(id).await
    }

    async fn committee_round(&self, id: &str) -> Result<RequestWithReport, CallError> {
        self.oracle.get_request_with_report(id).await
    }

    async fn catalog(&self) -> Result<Catalog, CallError> {
        self.planner.get_catalog().await
    }

    async fn conditions(&self) -> Result<Conditions, CallError> {
        self.oracle.get_conditions().await
    }

    async fn standings(&self) -> Result<Vec<ReputationView>, CallError> {
        self.oracle.get_reputations().await
    }

    async fn epoch_to_weigh_with(&self) -> Result<ReputationEpoch, CallError> {
        self.oracle.epoch_to_weigh_with().await
    }

    async fn submit_oracle(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, CallError> {
        self.oracle.submit(function, args).await
    }
}

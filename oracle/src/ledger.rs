//! What the daemon needs from the ledger, as a trait: the `oracle` chaincode's event stream from a
//! checkpoint, the PENDING requests, one request, the planner's catalog, the registered providers
//! with their reputations, and `SubmitPlan`. [`ChannelLedger`] is its one implementation, over
//! any `skillchain-client` [`Channel`]: the Fabric Gateway ([`ChannelLedger::connect`]) or, in
//! tests, the in-memory channel with the real contracts (`skillchain_client::memory`).

use async_trait::async_trait;
use skillchain_api::oracle::{self, ReputationView, Request, RequestWithReport};
use skillchain_api::planner;
use skillchain_api::time::Timestamp;
use skillchain_api::Page;
use skillchain_client::{Channel, ConnectionFile, FabricClient};
pub use skillchain_client::{Checkpoint, EventStream, LedgerError, LedgerEvent, SubmitError};
use skillchain_plan::{Catalog, Conditions};
use std::sync::Arc;

/// `GetReputations`' JSON: every registered provider with its reputation.
pub fn parse_standings(payload: &[u8]) -> Result<Vec<ReputationView>, LedgerError> {
    serde_json::from_slice(payload)
        .map_err(|e| LedgerError(format!("GetReputations answered unreadable JSON: {e}")))
}

/// `GetRequest`'s JSON.
pub fn parse_request(payload: &[u8]) -> Result<Request, LedgerError> {
    serde_json::from_slice(payload)
        .map_err(|e| LedgerError(format!("GetRequest answered unreadable JSON: {e}")))
}

/// `GetRequest`'s JSON with, in committee mode, the round so far.
pub fn parse_round(payload: &[u8]) -> Result<RequestWithReport, LedgerError> {
    serde_json::from_slice(payload)
        .map_err(|e| LedgerError(format!("GetRequest answered unreadable JSON: {e}")))
}

/// `GetCatalog`'s JSON.
pub fn parse_catalog(payload: &[u8]) -> Result<Catalog, LedgerError> {
    Catalog::from_json(&String::from_utf8_lossy(payload))
        .map_err(|e| LedgerError(format!("GetCatalog answered an unusable catalog: {e}")))
}

/// `GetConditions`' JSON (validated against the catalog when they were set).
pub fn parse_conditions(payload: &[u8]) -> Result<Conditions, LedgerError> {
    serde_json::from_slice(payload)
        .map_err(|e| LedgerError(format!("GetConditions answered unusable conditions: {e}")))
}

/// One page of `ListRequests`.
pub fn parse_page(payload: &[u8]) -> Result<Page<Request>, LedgerError> {
    serde_json::from_slice(payload)
        .map_err(|e| LedgerError(format!("ListRequests answered unreadable JSON: {e}")))
}

/// Page size used to list PENDING requests.
pub const PAGE_SIZE: &str = "100";
/// Bound on the pages read in one listing (100 × 1000 requests).
pub const MAX_PAGES: usize = 1000;

#[async_trait]
pub trait OracleLedger: Send + Sync {
    /// The enrollment id of this daemon's identity: the oracle id it is registered under.
    fn identity(&self) -> &str;
    /// The time a transaction submitted now carries (Fabric: the client's clock).
    fn now(&self) -> Timestamp {
        Timestamp::from_system_time(std::time::SystemTime::now())
    }
    /// Events of the oracle chaincode: after `checkpoint` (the events of its block that follow
    /// its transaction, then every later block), or from the next commit without one.
    async fn events(&self, checkpoint: Option<&Checkpoint>) -> Result<EventStream, LedgerError>;
    /// Every PENDING request, oldest first.
    async fn pending_requests(&self) -> Result<Vec<Request>, LedgerError>;
    async fn request(&self, id: &str) -> Result<Request, LedgerError>;
    /// A committee-mode request with its commitments and reveals.
    async fn committee_round(&self, id: &str) -> Result<RequestWithReport, LedgerError>;
    /// The planner's catalog.
    async fn catalog(&self) -> Result<Catalog, LedgerError>;
    /// The conditions of the catalog's skills, which SubmitPlan checks every answer against.
    async fn conditions(&self) -> Result<Conditions, LedgerError>;
    /// Every registered provider with its reputation.
    async fn standings(&self) -> Result<Vec<ReputationView>, LedgerError>;
    /// `SubmitPlan(requestId, reportJson)`, waiting for the commit; the `PlanCommitted` payload.
    async fn submit_plan(
        &self,
        request_id: &str,
        report_json: &str,
    ) -> Result<Vec<u8>, SubmitError> {
        self.submit_oracle(oracle::SUBMIT_PLAN, &[request_id, report_json])
            .await
    }
    /// Any function of the `oracle` chaincode (committee mode: `CommitAnswer`, `RevealAnswer`,
    /// `FinalizePlan`), waiting for the commit; its response payload.
    async fn submit_oracle(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, SubmitError>;
}

/// [`OracleLedger`] over one oracle identity's [`Channel`], with the names the two chaincodes
/// are deployed under.
pub struct ChannelLedger {
    channel: Arc<dyn Channel>,
    oracle: String,
    planner: String,
}

impl ChannelLedger {
    pub fn new(channel: Arc<dyn Channel>, oracle: &str, planner: &str) -> Self {
        ChannelLedger {
            channel,
            oracle: oracle.into(),
            planner: planner.into(),
        }
    }

    /// Over the Fabric Gateway, as the identity of `connection`.
    pub async fn connect(
        connection: &ConnectionFile,
        channel: &str,
        oracle: &str,
        planner: &str,
    ) -> Result<ChannelLedger, LedgerError> {
        let client = FabricClient::connect(connection, channel).await?;
        Ok(ChannelLedger::new(Arc::new(client), oracle, planner))
    }

    async fn oracle_query(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, LedgerError> {
        self.channel.evaluate(&self.oracle, function, args).await
    }
}

#[async_trait]
impl OracleLedger for ChannelLedger {
    fn identity(&self) -> &str {
        self.channel.identity()
    }

    fn now(&self) -> Timestamp {
        self.channel.now()
    }

    async fn events(&self, checkpoint: Option<&Checkpoint>) -> Result<EventStream, LedgerError> {
        self.channel.events(&self.oracle, checkpoint).await
    }

    async fn pending_requests(&self) -> Result<Vec<Request>, LedgerError> {
        let mut all = Vec::new();
        let mut bookmark = String::new();
        for _ in 0..MAX_PAGES {
            let page = parse_page(
                &self
                    .oracle_query(oracle::LIST_REQUESTS, &["PENDING", PAGE_SIZE, &bookmark])
                    .await?,
            )?;
            all.extend(page.items);
            if page.bookmark.is_empty() {
                break;
            }
            bookmark = page.bookmark;
        }
        Ok(all)
    }

    async fn request(&self, id: &str) -> Result<Request, LedgerError> {
        parse_request(&self.oracle_query(oracle::GET_REQUEST, &[id]).await?)
    }

    async fn committee_round(&self, id: &str) -> Result<RequestWithReport, LedgerError> {
        parse_round(&self.oracle_query(oracle::GET_REQUEST, &[id]).await?)
    }

    async fn catalog(&self) -> Result<Catalog, LedgerError> {
        parse_catalog(
            &self
                .channel
                .evaluate(&self.planner, planner::GET_CATALOG, &[])
                .await?,
        )
    }

    async fn conditions(&self) -> Result<Conditions, LedgerError> {
        parse_conditions(&self.oracle_query(oracle::GET_CONDITIONS, &[]).await?)
    }

    async fn standings(&self) -> Result<Vec<ReputationView>, LedgerError> {
        parse_standings(&self.oracle_query(oracle::GET_REPUTATIONS, &[]).await?)
    }

    async fn submit_oracle(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, SubmitError> {
        self.channel.submit(&self.oracle, function, args).await
    }
}

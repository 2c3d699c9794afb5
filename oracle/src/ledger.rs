//! What the daemon needs from the ledger, as a trait: the `oracle` chaincode's event stream from a
//! checkpoint, the PENDING requests, one request, the planner's catalog, the registered providers
//! with their reputations, and `SubmitPlan`. [`crate::fabric`] implements it over the Fabric
//! Gateway, [`crate::memory`] over the in-memory channel of `skillchain-chaincode`.

use async_trait::async_trait;
use skillchain_api::oracle::{self, ReputationView, Request, RequestWithReport};
use skillchain_api::time::Timestamp;
use skillchain_api::Page;
pub use skillchain_client::{Checkpoint, EventStream, LedgerError, LedgerEvent, SubmitError};
use skillchain_plan::{Catalog, Conditions};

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

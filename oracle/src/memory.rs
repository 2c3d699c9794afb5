//! [`OracleLedger`] over `skillchain-chaincode`'s in-memory channel, with the real contracts, for
//! tests and offline runs. The event stream is `skillchain-client`'s [`MemoryEvents`] (each
//! committed event its own block, polled), and tests can cut every open stream (a lost
//! connection) or make the next submissions fail as a gateway would.

use crate::ledger::{
    parse_catalog, parse_conditions, parse_page, parse_request, parse_round, parse_standings,
    Checkpoint, EventStream, LedgerError, OracleLedger, SubmitError, MAX_PAGES, PAGE_SIZE,
};
use async_trait::async_trait;
use skillchain_api::identity::Caller;
use skillchain_api::oracle::{ReputationView, Request, RequestWithReport};
use skillchain_api::{oracle, planner};
use skillchain_chaincode::memory::MemoryNetwork;
use skillchain_client::memory::MemoryEvents;
use skillchain_plan::{Catalog, Conditions};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

/// The in-memory channel seen by one oracle identity.
pub struct MemoryLedger {
    net: Arc<MemoryNetwork>,
    caller: Caller,
    events: MemoryEvents,
    oracle: String,
    planner: String,
    injected: Mutex<VecDeque<SubmitError>>,
}

impl MemoryLedger {
    pub fn new(net: Arc<MemoryNetwork>, caller: Caller, oracle: &str, planner: &str) -> Self {
        MemoryLedger {
            events: MemoryEvents::new(net.clone()),
            net,
            caller,
            oracle: oracle.into(),
            planner: planner.into(),
            injected: Mutex::new(VecDeque::new()),
        }
    }

    /// Ends every open event stream, as a lost gateway connection would.
    pub fn disconnect(&self) {
        self.events.disconnect();
    }

    /// The next submissions fail with these errors, in order, without reaching the chaincode.
    pub fn fail_next_submissions(&self, errors: impl IntoIterator<Item = SubmitError>) {
        self.injected.lock().unwrap().extend(errors);
    }

    async fn call(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, String> {
        self.net
            .submit(chaincode, &self.caller, function, args)
            .await
            .result
    }

    async fn query(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, LedgerError> {
        self.call(chaincode, function, args)
            .await
            .map_err(LedgerError)
    }
}

#[async_trait]
impl OracleLedger for MemoryLedger {
    fn identity(&self) -> &str {
        &self.caller.enrollment_id
    }

    fn now(&self) -> skillchain_api::time::Timestamp {
        self.net.now()
    }

    async fn events(&self, checkpoint: Option<&Checkpoint>) -> Result<EventStream, LedgerError> {
        Ok(self.events.open(&self.oracle, checkpoint))
    }

    async fn pending_requests(&self) -> Result<Vec<Request>, LedgerError> {
        let mut all = Vec::new();
        let mut bookmark = String::new();
        for _ in 0..MAX_PAGES {
            let page = parse_page(
                &self
                    .query(
                        &self.oracle,
                        oracle::LIST_REQUESTS,
                        &["PENDING", PAGE_SIZE, &bookmark],
                    )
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
        parse_request(&self.query(&self.oracle, oracle::GET_REQUEST, &[id]).await?)
    }

    async fn committee_round(&self, id: &str) -> Result<RequestWithReport, LedgerError> {
        parse_round(&self.query(&self.oracle, oracle::GET_REQUEST, &[id]).await?)
    }

    async fn catalog(&self) -> Result<Catalog, LedgerError> {
        parse_catalog(&self.query(&self.planner, planner::GET_CATALOG, &[]).await?)
    }

    async fn conditions(&self) -> Result<Conditions, LedgerError> {
        parse_conditions(
            &self
                .query(&self.oracle, oracle::GET_CONDITIONS, &[])
                .await?,
        )
    }

    async fn standings(&self) -> Result<Vec<ReputationView>, LedgerError> {
        parse_standings(
            &self
                .query(&self.oracle, oracle::GET_REPUTATIONS, &[])
                .await?,
        )
    }

    async fn submit_oracle(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, SubmitError> {
        if let Some(error) = self.injected.lock().unwrap().pop_front() {
            return Err(error);
        }
        self.call(&self.oracle, function, args)
            .await
            .map_err(SubmitError::Refused)
    }
}

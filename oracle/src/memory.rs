//! [`OracleLedger`] over `skillchain-chaincode`'s in-memory channel, with the real contracts, for
//! tests and offline runs. Each committed event counts as its own block (numbered from 1 in commit
//! order), the event stream is polled, and tests can cut every open stream (a lost connection)
//! or make the next submissions fail as a gateway would.

use crate::checkpoint::Checkpoint;
use crate::ledger::{
    parse_catalog, parse_page, parse_request, parse_standings, EventStream, LedgerError,
    LedgerEvent, OracleLedger, Standing, SubmitError, MAX_PAGES, PAGE_SIZE,
};
use async_trait::async_trait;
use skillchain_chaincode::ledger::Caller;
use skillchain_chaincode::memory::MemoryNetwork;
use skillchain_chaincode::oracle::Request;
use skillchain_plan::Catalog;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often an open event stream looks for new events.
const POLL: Duration = Duration::from_millis(5);

/// The in-memory channel seen by one oracle identity.
pub struct MemoryLedger {
    net: Arc<MemoryNetwork>,
    caller: Caller,
    oracle: String,
    planner: String,
    generation: Arc<AtomicU64>,
    injected: Mutex<VecDeque<SubmitError>>,
}

impl MemoryLedger {
    pub fn new(net: Arc<MemoryNetwork>, caller: Caller, oracle: &str, planner: &str) -> Self {
        MemoryLedger {
            net,
            caller,
            oracle: oracle.into(),
            planner: planner.into(),
            generation: Arc::new(AtomicU64::new(0)),
            injected: Mutex::new(VecDeque::new()),
        }
    }

    /// Ends every open event stream, as a lost gateway connection would.
    pub fn disconnect(&self) {
        self.generation.fetch_add(1, Ordering::SeqCst);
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
    async fn events(&self, checkpoint: Option<&Checkpoint>) -> Result<EventStream, LedgerError> {
        let net = self.net.clone();
        let oracle = self.oracle.clone();
        let generation = self.generation.clone();
        let opened = generation.load(Ordering::SeqCst);
        // Block n is the n-th committed event; without a checkpoint, start after the last one.
        let (mut next, skip_through) = match checkpoint {
            Some(cp) => (cp.block.saturating_sub(1) as usize, Some(cp.clone())),
            None => (net.events().len(), None),
        };
        let (tx, rx) = tokio::sync::mpsc::channel(16);
        tokio::spawn(async move {
            while !tx.is_closed() && generation.load(Ordering::SeqCst) == opened {
                let events = net.events();
                while next < events.len() {
                    let e = &events[next];
                    let block = next as u64 + 1;
                    next += 1;
                    let seen = skip_through
                        .as_ref()
                        .is_some_and(|cp| cp.block == block && cp.tx_id == e.tx_id);
                    if e.chaincode != oracle || seen {
                        continue;
                    }
                    let event = LedgerEvent {
                        block,
                        tx_id: e.tx_id.clone(),
                        name: e.name.clone(),
                        payload: e.payload.clone(),
                    };
                    if tx.send(event).await.is_err() {
                        return;
                    }
                }
                tokio::time::sleep(POLL).await;
            }
        });
        Ok(Box::pin(tokio_stream::wrappers::ReceiverStream::new(rx)))
    }

    async fn pending_requests(&self) -> Result<Vec<Request>, LedgerError> {
        let mut all = Vec::new();
        let mut bookmark = String::new();
        for _ in 0..MAX_PAGES {
            let page = parse_page(
                &self
                    .query(
                        &self.oracle,
                        "ListRequests",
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
        parse_request(&self.query(&self.oracle, "GetRequest", &[id]).await?)
    }

    async fn catalog(&self) -> Result<Catalog, LedgerError> {
        parse_catalog(&self.query(&self.planner, "GetCatalog", &[]).await?)
    }

    async fn standings(&self) -> Result<Vec<Standing>, LedgerError> {
        parse_standings(&self.query(&self.oracle, "GetReputations", &[]).await?)
    }

    async fn submit_plan(
        &self,
        request_id: &str,
        report_json: &str,
    ) -> Result<Vec<u8>, SubmitError> {
        if let Some(error) = self.injected.lock().unwrap().pop_front() {
            return Err(error);
        }
        self.call(&self.oracle, "SubmitPlan", &[request_id, report_json])
            .await
            .map_err(SubmitError::Refused)
    }
}

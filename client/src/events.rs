//! Chaincode events as the programs see them.

use std::pin::Pin;
use tokio_stream::Stream;

/// A committed chaincode event of one chaincode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LedgerEvent {
    pub block: u64,
    pub tx_id: String,
    pub chaincode: String,
    pub name: String,
    pub payload: Vec<u8>,
}

/// Events in ledger order; the stream ends when the connection is lost (reopen it from the
/// checkpoint).
pub type EventStream = Pin<Box<dyn Stream<Item = LedgerEvent> + Send>>;

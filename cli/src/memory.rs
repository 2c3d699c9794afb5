//! [`Ledger`] over `skillchain-chaincode`'s in-memory channel, with the real contracts, for tests
//! and offline runs: one identity's view, event streams from `skillchain-client`'s
//! [`MemoryEvents`]. A query runs as a transaction that writes nothing, as an evaluation does.

use crate::ledger::{CallError, Chaincode, Chaincodes, Ledger};
use async_trait::async_trait;
use skillchain_api::identity::Caller;
use skillchain_chaincode::memory::MemoryNetwork;
use skillchain_client::memory::MemoryEvents;
use skillchain_client::{Checkpoint, EventStream};
use std::sync::Arc;

/// The in-memory channel seen by the identity `caller`.
pub struct MemoryLedger {
    net: Arc<MemoryNetwork>,
    events: MemoryEvents,
    caller: Caller,
    chaincodes: Chaincodes,
}

impl MemoryLedger {
    pub fn new(
        net: Arc<MemoryNetwork>,
        events: MemoryEvents,
        caller: Caller,
        chaincodes: Chaincodes,
    ) -> Self {
        MemoryLedger {
            net,
            events,
            caller,
            chaincodes,
        }
    }

    async fn call(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.net
            .submit(
                self.chaincodes.name(chaincode),
                &self.caller,
                function,
                args,
            )
            .await
            .result
            .map_err(CallError::Refused)
    }
}

#[async_trait]
impl Ledger for MemoryLedger {
    async fn evaluate(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.call(chaincode, function, args).await
    }

    async fn submit(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.call(chaincode, function, args).await
    }

    async fn events(
        &self,
        chaincode: Chaincode,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, CallError> {
        Ok(self
            .events
            .open(self.chaincodes.name(chaincode), checkpoint))
    }
}

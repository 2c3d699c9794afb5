//! What the ledger commands need from a channel, as a trait: evaluate and submit a function of
//! either chaincode, and both chaincodes' events, failing with the client's [`CallError`] (its
//! stage and kind: a refusal in the chaincode's words, a conflict, an unreachable ledger). [`ChannelCommandLedger`] implements it once over
//! `skillchain-client`'s `Channel`: the Fabric Gateway in the binary, the in-memory channel with
//! the real contracts in tests, so the commands run the same code against both.

use crate::follow::Position;
use async_trait::async_trait;
pub use skillchain_client::contracts::{Chaincode, Chaincodes};
use skillchain_client::retry::submit_for_a_person;
pub use skillchain_client::CallError;
use skillchain_client::{Channel, Follower};
pub use skillchain_client::{Checkpoint, LedgerEvent};
use std::sync::Arc;

#[async_trait]
pub trait CommandLedger: Send + Sync {
    /// Evaluates (queries) `function(args)` of `chaincode`; commits nothing.
    async fn evaluate(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError>;
    /// Submits `function(args)` of `chaincode` and waits for its commit.
    async fn submit(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError>;
    /// Both chaincodes' events (the oracle's first), right after `position`.
    async fn follow(&self, position: &Position) -> Result<Follower<'_>, CallError>;
}

/// [`CommandLedger`] over one identity's `skillchain-client` [`Channel`] (the Fabric Gateway, or in tests
/// the in-memory channel with the real contracts), on the chaincodes `chaincodes` names.
pub struct ChannelCommandLedger {
    channel: Arc<dyn Channel>,
    chaincodes: Chaincodes,
}

impl ChannelCommandLedger {
    pub fn new(channel: Arc<dyn Channel>, chaincodes: Chaincodes) -> Self {
        ChannelCommandLedger {
            channel,
            chaincodes,
        }
    }
}

#[async_trait]
impl CommandLedger for ChannelCommandLedger {
    async fn evaluate(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.channel
            .evaluate(self.chaincodes.name(chaincode), function, args)
            .await
    }

    async fn submit(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        // A person's command: one that lost a read race is submitted again for them.
        let name = self.chaincodes.name(chaincode);
        submit_for_a_person(&*self.channel, name, function, args).await
    }

    async fn follow(&self, position: &Position) -> Result<Follower<'_>, CallError> {
        let from = [
            (self.chaincodes.oracle.as_str(), position.oracle.clone()),
            (self.chaincodes.planner.as_str(), position.planner.clone()),
        ];
        Follower::open(&*self.channel, from).await
    }
}

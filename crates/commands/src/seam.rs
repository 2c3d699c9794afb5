//! What the ledger commands need from a channel, as a trait: evaluate and submit a function of
//! either chaincode, and both chaincodes' events, with the chaincode's refusals told
//! apart from an unreachable ledger. [`ChannelCommandLedger`] implements it once over
//! `skillchain-client`'s `Channel`: the Fabric Gateway in the binary, the in-memory channel with
//! the real contracts in tests, so the commands run the same code against both.

use crate::follow::Position;
use async_trait::async_trait;
pub use skillchain_client::contracts::{Chaincode, Chaincodes};
use skillchain_client::retry::{submit_past_conflicts, CONFLICT_TRIES};
use skillchain_client::{Channel, Follower, SubmitError};
pub use skillchain_client::{Checkpoint, LedgerEvent};
use std::sync::Arc;

/// Why a call gave no answer.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CallError {
    /// The chaincode refused the call; its own message, which is written for people (it starts
    /// with the function's name and says what was wrong).
    #[error("{0}")]
    Refused(String),
    /// The ledger could not be asked: connection, peer, orderer, or a commit of unknown outcome.
    #[error("{0}")]
    Unavailable(String),
}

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

pub use skillchain_client::chaincode_message;

/// [`CommandLedger`] over one identity's `skillchain-client` [`Channel`] (the Fabric Gateway, or in tests
/// the in-memory channel with the real contracts), on the chaincodes `chaincodes` names. A
/// refusal is reduced to the chaincode's own message; anything else keeps the channel's text.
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

/// A failed evaluation as a [`CallError`]: the chaincode's message when it answered.
fn from_evaluation(text: String) -> CallError {
    match chaincode_message(&text) {
        Some(message) => CallError::Refused(message.to_string()),
        None => CallError::Unavailable(text),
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
            .map_err(|e| from_evaluation(e.0))
    }

    async fn submit(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        // A person's command: one that lost a read race is submitted again for them.
        let name = self.chaincodes.name(chaincode);
        submit_past_conflicts(&*self.channel, name, function, args)
            .await
            .map_err(|e| match e {
                SubmitError::Refused(text) => match chaincode_message(&text) {
                    Some(message) => CallError::Refused(message.to_string()),
                    None => CallError::Refused(text),
                },
                SubmitError::Conflict(text) => CallError::Unavailable(format!(
                    "{text} (the transaction did not commit, {CONFLICT_TRIES} times; run the command again)"
                )),
                SubmitError::Transient(text) => CallError::Unavailable(format!(
                    "{text} (the transaction may have committed anyway; look before submitting again)"
                )),
            })
    }

    async fn follow(&self, position: &Position) -> Result<Follower<'_>, CallError> {
        let from = [
            (self.chaincodes.oracle.as_str(), position.oracle.clone()),
            (self.chaincodes.planner.as_str(), position.planner.clone()),
        ];
        Follower::open(&*self.channel, from)
            .await
            .map_err(|e| CallError::Unavailable(e.0))
    }
}

//! What the ledger commands need from a channel, as a trait: evaluate and submit a function of
//! either chaincode, and either chaincode's event stream. [`crate::fabric`] implements it over the
//! Fabric Gateway (`skillchain-client`), [`crate::memory`] over `skillchain-chaincode`'s in-memory
//! channel with the real contracts, so the commands run the same code against both.

use async_trait::async_trait;
pub use skillchain_client::{Checkpoint, EventStream, LedgerEvent};

/// The two SkillChain chaincodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chaincode {
    Oracle,
    Planner,
}

impl Chaincode {
    pub const BOTH: [Chaincode; 2] = [Chaincode::Oracle, Chaincode::Planner];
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
            oracle: "oracle".into(),
            planner: "planner".into(),
        }
    }
}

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
pub trait Ledger: Send + Sync {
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
    /// Events of `chaincode` after `checkpoint`, or from the next commit without one.
    async fn events(
        &self,
        chaincode: Chaincode,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, CallError>;
}

/// The chaincode's own message inside a Fabric Gateway error text, which carries it as
/// `chaincode response 500, <message>` (in the status of an evaluation, in the endorsers'
/// details of a submission); `None` when the chaincode did not answer.
pub fn chaincode_message(gateway_text: &str) -> Option<&str> {
    const MARK: &str = "chaincode response ";
    let (_, after) = gateway_text.split_once(MARK)?;
    let message = after.trim_start_matches(|c: char| c.is_ascii_digit());
    let message = message.strip_prefix(',').unwrap_or(message).trim_start();
    let message = message.lines().next().unwrap_or_default().trim_end();
    (!message.is_empty()).then_some(message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chaincode_message_is_found_in_evaluate_and_endorse_errors() {
        let evaluate = "oracle.GetRequest: evaluate error: evaluate call to endorser returned error: chaincode response 500, GetRequest: no request 42";
        assert_eq!(
            chaincode_message(evaluate),
            Some("GetRequest: no request 42")
        );
        let endorse = "refused by the chaincode: endorse error: failed to endorse transaction, see attached details for more info\nDetails:\n  - Address: peer0.users:9051\n    MspId: UsersMSP\n    Message: chaincode response 500, SubmitIntent: caller atlas-1 is a robot of FleetMSP; only a user of UsersMSP may submit an intent\n  - Address: peer0.fleet:7051";
        assert_eq!(
            chaincode_message(endorse),
            Some("SubmitIntent: caller atlas-1 is a robot of FleetMSP; only a user of UsersMSP may submit an intent")
        );
        assert_eq!(chaincode_message("connection error: transport error"), None);
    }
}

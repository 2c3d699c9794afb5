//! [`Ledger`] over a peer's Fabric Gateway, with `skillchain-client` (connection file, gateway
//! calls, error classification and event streams are documented there). A refusal is reduced to
//! the chaincode's own message; anything else keeps the gateway's text.

use crate::ledger::{chaincode_message, CallError, Chaincode, Chaincodes, Ledger};
use async_trait::async_trait;
use skillchain_client::{Checkpoint, EventStream, FabricClient, SubmitError};

/// One identity's gateway connection to the channel of both chaincodes.
pub struct FabricLedger {
    client: FabricClient,
    chaincodes: Chaincodes,
}

impl FabricLedger {
    pub fn new(client: FabricClient, chaincodes: Chaincodes) -> Self {
        FabricLedger { client, chaincodes }
    }
}

/// A gateway error text as a [`CallError`]: the chaincode's message when it answered.
fn from_gateway(text: String) -> CallError {
    match chaincode_message(&text) {
        Some(message) => CallError::Refused(message.to_string()),
        None => CallError::Unavailable(text),
    }
}

#[async_trait]
impl Ledger for FabricLedger {
    async fn evaluate(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.client
            .evaluate(self.chaincodes.name(chaincode), function, args)
            .await
            .map_err(|e| from_gateway(e.0))
    }

    async fn submit(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.client
            .submit(self.chaincodes.name(chaincode), function, args)
            .await
            .map_err(|e| match e {
                SubmitError::Refused(text) => match chaincode_message(&text) {
                    Some(message) => CallError::Refused(message.to_string()),
                    None => CallError::Refused(text),
                },
                SubmitError::Conflict(text) => CallError::Unavailable(format!(
                    "{text} (the transaction did not commit; run the command again)"
                )),
                SubmitError::Transient(text) => CallError::Unavailable(format!(
                    "{text} (the transaction may have committed anyway; look before submitting again)"
                )),
            })
    }

    async fn events(
        &self,
        chaincode: Chaincode,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, CallError> {
        self.client
            .events(self.chaincodes.name(chaincode), checkpoint)
            .await
            .map_err(|e| CallError::Unavailable(e.0))
    }
}

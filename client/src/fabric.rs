//! One identity's view of one channel through a peer's Fabric Gateway: evaluate, submit (waiting
//! for the commit, failures sorted by [`classify`]) and chaincode event streams resumed from a
//! checkpoint.

use crate::checkpoint::Checkpoint;
use crate::connection::ConnectionFile;
use crate::error::{classify, LedgerError, SubmitError};
use crate::events::{EventStream, LedgerEvent};
use fabric_gateway::Gateway;
use std::sync::Arc;
use tokio_stream::StreamExt;

/// A gateway connection bound to channel `channel`; cheap to clone.
#[derive(Clone)]
pub struct FabricClient {
    gateway: Arc<Gateway>,
    channel: String,
}

impl FabricClient {
    /// Connects as the identity of `connection` and uses channel `channel`.
    pub async fn connect(
        connection: &ConnectionFile,
        channel: &str,
    ) -> Result<FabricClient, LedgerError> {
        Ok(FabricClient {
            gateway: Arc::new(connection.connect().await?),
            channel: channel.into(),
        })
    }

    /// Evaluates (queries) `chaincode.function(args)` on the gateway peer; commits nothing.
    pub async fn evaluate(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, LedgerError> {
        self.gateway
            .get_network(&self.channel)
            .get_contract(chaincode)
            .evaluate_transaction(function, args)
            .await
            .map_err(|e| LedgerError(format!("{chaincode}.{function}: {e}")))
    }

    /// Submits `chaincode.function(args)` and waits until it is committed; its response payload.
    pub async fn submit(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, SubmitError> {
        self.gateway
            .get_network(&self.channel)
            .get_contract(chaincode)
            .submit_transaction(function, args)
            .await
            .map_err(classify)
    }

    /// Events of `chaincode`: after `checkpoint` (the events of its block that follow its
    /// transaction, then every later block), or from the next commit without one.
    pub async fn events(
        &self,
        chaincode: &str,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, LedgerError> {
        let mut builder = self
            .gateway
            .get_network(&self.channel)
            .new_chaincode_events_request(chaincode);
        if let Some(cp) = checkpoint {
            builder = builder
                .with_start_block(cp.block)
                .with_after_transaction_id(cp.tx_id.clone());
        }
        let stream = builder
            .build()
            .events()
            .await
            .map_err(|e| LedgerError(format!("{chaincode} chaincode events: {e}")))?;
        Ok(Box::pin(stream.map(|e| LedgerEvent {
            block: e.block_number,
            tx_id: e.transaction_id,
            chaincode: e.chaincode_name,
            name: e.event_name,
            payload: e.payload,
        })))
    }
}

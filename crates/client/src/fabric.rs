//! One identity's view of one channel through a peer's Fabric Gateway: evaluate, submit (waiting
//! for the commit, failures sorted by [`CallError::gateway`]) and chaincode event streams resumed from a
//! checkpoint.

use crate::channel::Channel;
use crate::checkpoint::Checkpoint;
use crate::connection::ConnectionFile;
use crate::error::CallError;
use crate::events::{open_beside, EventStream, LedgerEvent};
use async_trait::async_trait;
use fabric_gateway::pb::common::BlockchainInfo;
use fabric_gateway::{Gateway, GatewayError};
use prost::Message;
use std::sync::Arc;
use tokio_stream::StreamExt;

/// The end of a peer's chain: what two peers compare to know their ledgers are the same.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChainTip {
    /// The number of blocks (the next block's number).
    pub height: u64,
    /// The SHA-256 of the last block's header (number, previous hash, data hash).
    pub last_block_hash: Vec<u8>,
}

/// A gateway connection bound to channel `channel`; cheap to clone.
#[derive(Clone)]
pub struct FabricClient {
    gateway: Arc<Gateway>,
    channel: String,
    /// The enrollment id of the connection's certificate.
    identity: String,
}

impl FabricClient {
    /// Connects as the identity of `connection` and uses channel `channel`.
    pub async fn connect(
        connection: &ConnectionFile,
        channel: &str,
    ) -> Result<FabricClient, CallError> {
        let identity = skillchain_api::identity::caller_from_certificate(
            &connection.msp_id,
            &connection.certificate()?,
        )
        .map_err(|e| {
            CallError::setup(
                "certificate",
                format!("{}: {e}", connection.cert_path.display()),
            )
        })?
        .enrollment_id;
        Ok(FabricClient {
            gateway: Arc::new(connection.connect().await?),
            channel: channel.into(),
            identity,
        })
    }

    /// Evaluates (queries) `chaincode.function(args)` on the gateway peer; commits nothing.
    pub async fn evaluate(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.gateway
            .get_network(&self.channel)
            .get_contract(chaincode)
            .evaluate_transaction(function, args)
            .await
            .map_err(|e| CallError::gateway(&format!("{chaincode}.{function}"), e))
    }

    /// Submits `chaincode.function(args)` and waits until it is committed; its response payload.
    /// Arguments are bytes: text for every SkillChain function, anything at all for a test of
    /// what the chaincode refuses.
    pub async fn submit<A: AsRef<[u8]>>(
        &self,
        chaincode: &str,
        function: &str,
        args: &[A],
    ) -> Result<Vec<u8>, CallError> {
        let call = format!("{chaincode}.{function}");
        let sorted = |e| CallError::gateway(&call, e);
        let transaction = self
            .gateway
            .get_network(&self.channel)
            .get_contract(chaincode)
            .new_proposal(function)
            .with_bytes_arguments(args.iter().map(|a| a.as_ref().to_vec()))
            .build()
            .map_err(sorted)?
            .endorse()
            .await
            .map_err(sorted)?;
        let result = transaction.result().to_vec();
        let status = transaction
            .submit()
            .await
            .map_err(sorted)?
            .status()
            .await
            .map_err(sorted)?;
        if !status.successful {
            return Err(sorted(GatewayError::Commit {
                transaction_id: status.transaction_id,
                code: status.code,
            }));
        }
        Ok(result)
    }

    /// The peer's ledger of the channel: its height and the hash of its last block's header,
    /// which chains every earlier block (equal tips are equal ledgers).
    pub async fn chain_tip(&self) -> Result<ChainTip, CallError> {
        let bytes = self
            .gateway
            .get_network(&self.channel)
            .get_contract("qscc")
            .evaluate_transaction("GetChainInfo", &[self.channel.as_str()])
            .await
            .map_err(|e| CallError::gateway("qscc.GetChainInfo", e))?;
        BlockchainInfo::decode(bytes.as_slice())
            .map(|info| ChainTip {
                height: info.height,
                last_block_hash: info.current_block_hash,
            })
            .map_err(|e| CallError::unreadable("qscc.GetChainInfo", format!("no chain info: {e}")))
    }

    /// Events of `chaincode`: after `checkpoint` (the events of its block that follow its
    /// transaction, then every later block), or, without one, from the block after those
    /// committed now. The stream is returned at once ([`open_beside`]); anything read from the
    /// ledger after this call sees every block the stream will not deliver.
    pub async fn events(
        &self,
        chaincode: &str,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, CallError> {
        let (block, after) = match checkpoint {
            Some(cp) => (cp.block, Some(cp.tx_id.clone())),
            None => (self.chain_tip().await?.height, None),
        };
        let gateway = self.gateway.clone();
        let channel = self.channel.clone();
        let name = chaincode.to_string();
        Ok(open_beside(
            format!("{chaincode} chaincode events"),
            async move {
                let mut builder = gateway
                    .get_network(&channel)
                    .new_chaincode_events_request(&name)
                    .with_start_block(block);
                if let Some(tx_id) = after {
                    builder = builder.with_after_transaction_id(tx_id);
                }
                let stream = builder
                    .build()
                    .events()
                    .await
                    .map_err(|e| CallError::events(&format!("{name} chaincode events"), e))?;
                Ok::<EventStream, CallError>(Box::pin(stream.map(|e| LedgerEvent {
                    block: e.block_number,
                    tx_id: e.transaction_id,
                    chaincode: e.chaincode_name,
                    name: e.event_name,
                    payload: e.payload,
                })))
            },
        ))
    }
}

#[async_trait]
impl Channel for FabricClient {
    fn identity(&self) -> &str {
        &self.identity
    }

    async fn evaluate(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        FabricClient::evaluate(self, chaincode, function, args).await
    }

    async fn submit(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        FabricClient::submit(self, chaincode, function, args).await
    }

    async fn events(
        &self,
        chaincode: &str,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, CallError> {
        FabricClient::events(self, chaincode, checkpoint).await
    }
}

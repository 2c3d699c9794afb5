//! The channel's blocks for the console's small explorer: raw blocks from the peer's ledger
//! (`qscc`, the query system chaincode, through the Gateway's evaluate) decoded with the Fabric
//! protos `fabric-gateway` compiles. A field that cannot be decoded is shown as such, never
//! guessed.

use async_trait::async_trait;
use fabric_gateway::pb::common::{
    Block, ChannelHeader, Envelope, HeaderType, Payload, SignatureHeader,
};
use fabric_gateway::pb::msp::SerializedIdentity;
use fabric_gateway::pb::protos::{
    ChaincodeAction, ChaincodeActionPayload, ChaincodeEvent, ChaincodeInvocationSpec,
    ChaincodeProposalPayload, ProposalResponsePayload, Transaction, TxValidationCode,
};
use prost::Message;
use skillchain_api::hex;
use skillchain_api::identity::caller_from_certificate;
use skillchain_api::time::Timestamp;
use skillchain_client::FabricClient;
use skillchain_commands::seam::CallError;

/// Where blocks come from.
#[async_trait]
pub trait BlockSource: Send + Sync {
    /// The number of blocks on the channel.
    async fn height(&self) -> Result<u64, CallError>;
    /// Block `number`, serialized.
    async fn block(&self, number: u64) -> Result<Vec<u8>, CallError>;
    /// The block holding transaction `tx_id`, serialized.
    async fn block_of_transaction(&self, tx_id: &str) -> Result<Vec<u8>, CallError>;
}

/// Blocks of one channel from the gateway peer's `qscc`.
pub struct QsccBlocks {
    pub client: FabricClient,
    pub channel: String,
}

#[async_trait]
impl BlockSource for QsccBlocks {
    async fn height(&self) -> Result<u64, CallError> {
        self.client.chain_tip().await.map(|tip| tip.height)
    }

    async fn block(&self, number: u64) -> Result<Vec<u8>, CallError> {
        let number = number.to_string();
        self.client
            .evaluate("qscc", "GetBlockByNumber", &[&self.channel, &number])
            .await
    }

    async fn block_of_transaction(&self, tx_id: &str) -> Result<Vec<u8>, CallError> {
        self.client
            .evaluate("qscc", "GetBlockByTxID", &[&self.channel, tx_id])
            .await
    }
}

/// A field of a transaction, or why it could not be read.
pub type Field = Result<String, String>;

/// One transaction of a block.
#[derive(Debug, Clone, PartialEq)]
pub struct TxView {
    pub tx_id: String,
    /// `ENDORSER_TRANSACTION`, `CONFIG`, …
    pub kind: String,
    pub timestamp: Option<Timestamp>,
    pub creator_msp: Field,
    /// The creator certificate's common name, and its `skillchain.role` when it has one.
    pub creator_name: Field,
    /// The chaincode invoked (the outermost one) and its function; `Err` for other kinds.
    pub chaincode: Field,
    pub function: Field,
    /// The chaincode event the transaction set, if any.
    pub event: Option<String>,
    /// `VALID`, `MVCC_READ_CONFLICT`, … from the block's transaction filter.
    pub validation: String,
}

/// A block with its transactions.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockView {
    pub number: u64,
    pub data_hash: String,
    pub previous_hash: String,
    /// Every transaction, or why the block's data could not be read.
    pub transactions: Vec<Result<TxView, String>>,
}

/// Decodes one serialized message of type `M`, naming `what` when it fails.
fn decode<M: Message + Default>(what: &str, bytes: &[u8]) -> Result<M, String> {
    M::decode(bytes).map_err(|e| format!("cannot decode the {what}: {e}"))
}

/// Metadata slot of the validation code of each transaction (Fabric's
/// `BlockMetadataIndex.TRANSACTIONS_FILTER`).
const TRANSACTIONS_FILTER: usize = 2;

/// A block as the explorer shows it.
pub fn decode_block(bytes: &[u8]) -> Result<BlockView, String> {
    let block: Block = decode("block", bytes)?;
    let header = block.header.unwrap_or_default();
    let filter = block
        .metadata
        .as_ref()
        .and_then(|m| m.metadata.get(TRANSACTIONS_FILTER))
        .cloned()
        .unwrap_or_default();
    let transactions = block
        .data
        .map(|d| d.data)
        .unwrap_or_default()
        .iter()
        .enumerate()
        .map(|(i, envelope)| {
            let validation = match filter.get(i) {
                Some(&code) => TxValidationCode::try_from(i32::from(code))
                    .map(|c| c.as_str_name().to_string())
                    .unwrap_or_else(|_| format!("unknown code {code}")),
                None => "not in the block's transaction filter".to_string(),
            };
            transaction(envelope, validation)
        })
        .collect();
    Ok(BlockView {
        number: header.number,
        data_hash: hex(&header.data_hash),
        previous_hash: hex(&header.previous_hash),
        transactions,
    })
}

fn transaction(envelope: &[u8], validation: String) -> Result<TxView, String> {
    let envelope: Envelope = decode("envelope", envelope)?;
    let payload: Payload = decode("payload", &envelope.payload)?;
    let header = payload.header.ok_or("the payload has no header")?;
    let channel: ChannelHeader = decode("channel header", &header.channel_header)?;
    let creator = decode::<SignatureHeader>("signature header", &header.signature_header)
        .and_then(|s| decode::<SerializedIdentity>("creator", &s.creator));
    let creator_name = creator.as_ref().map_err(Clone::clone).and_then(|c| {
        let caller = caller_from_certificate(&c.mspid, &c.id_bytes)?;
        Ok(match caller.role() {
            Some(role) => format!("{} ({role})", caller.enrollment_id),
            None => caller.enrollment_id.clone(),
        })
    });
    let kind = HeaderType::try_from(channel.r#type)
        .map(|t| t.as_str_name().to_string())
        .unwrap_or_else(|_| format!("type {}", channel.r#type));
    let (chaincode, function, event) = if channel.r#type == HeaderType::EndorserTransaction as i32 {
        match invocation(&payload.data) {
            Ok((chaincode, function, event)) => (Ok(chaincode), function, event),
            Err(e) => (Err(e.clone()), Err(e), None),
        }
    } else {
        let none = || Err(format!("a {kind} transaction invokes no chaincode"));
        (none(), none(), None)
    };
    Ok(TxView {
        tx_id: channel.tx_id,
        kind,
        timestamp: channel
            .timestamp
            .map(|t| Timestamp::new(t.seconds, t.nanos.max(0) as u32)),
        creator_msp: creator.map(|c| c.mspid),
        creator_name,
        chaincode,
        function,
        event,
        validation,
    })
}

/// The chaincode, function and event of an endorser transaction's first action.
fn invocation(data: &[u8]) -> Result<(String, Field, Option<String>), String> {
    let tx: Transaction = decode("transaction", data)?;
    let action = tx.actions.first().ok_or("the transaction has no action")?;
    let payload: ChaincodeActionPayload = decode("chaincode action payload", &action.payload)?;
    let proposal: ChaincodeProposalPayload =
        decode("proposal payload", &payload.chaincode_proposal_payload)?;
    let spec = decode::<ChaincodeInvocationSpec>("invocation spec", &proposal.input)?
        .chaincode_spec
        .ok_or("the invocation has no chaincode spec")?;
    let chaincode = spec.chaincode_id.map(|c| c.name).unwrap_or_default();
    let function = match spec.input.as_ref().and_then(|i| i.args.first()) {
        Some(f) => {
            String::from_utf8(f.clone()).map_err(|_| "the function name is not UTF-8".into())
        }
        None => Err("the invocation has no arguments".to_string()),
    };
    let event = payload
        .action
        .and_then(|a| {
            decode::<ProposalResponsePayload>("response", &a.proposal_response_payload).ok()
        })
        .and_then(|r| decode::<ChaincodeAction>("chaincode action", &r.extension).ok())
        .and_then(|a| decode::<ChaincodeEvent>("event", &a.events).ok())
        .map(|e| e.event_name)
        .filter(|name| !name.is_empty());
    Ok((chaincode, function, event))
}

/// Blocks `from` down to `from + 1 - count` (the newest first), decoded; a block that cannot be
/// read is the reason why.
pub async fn latest(
    source: &dyn BlockSource,
    count: u64,
    from: Option<u64>,
) -> Result<(u64, Vec<(u64, Result<BlockView, String>)>), CallError> {
    let height = source.height().await?;
    let top = from.map_or(height.saturating_sub(1), |n| {
        n.min(height.saturating_sub(1))
    });
    let mut blocks = Vec::new();
    for number in (0..=top).rev().take(count as usize) {
        let block = match source.block(number).await {
            Ok(bytes) => decode_block(&bytes),
            Err(e) => Err(e.to_string()),
        };
        blocks.push((number, block));
    }
    Ok((height, blocks))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use fabric_gateway::pb::common::{BlockData, BlockHeader, BlockMetadata, Header};
    use fabric_gateway::pb::protos::{
        ChaincodeEndorsedAction, ChaincodeId, ChaincodeInput, ChaincodeSpec, TransactionAction,
    };
    use skillchain_api::{events, oracle, ORACLE_CHAINCODE};

    /// A block of one endorser transaction of `chaincode.function` by `creator` of `msp` (a
    /// certificate in PEM, or anything to see it fail), with validation code `code`.
    pub(crate) fn endorser_block(
        number: u64,
        tx_id: &str,
        (chaincode, function): (&str, &str),
        (msp, creator): (&str, &[u8]),
        code: TxValidationCode,
    ) -> Vec<u8> {
        let spec = ChaincodeInvocationSpec {
            chaincode_spec: Some(ChaincodeSpec {
                chaincode_id: Some(ChaincodeId {
                    name: chaincode.into(),
                    ..Default::default()
                }),
                input: Some(ChaincodeInput {
                    args: vec![function.as_bytes().to_vec(), b"arg".to_vec()],
                    ..Default::default()
                }),
                ..Default::default()
            }),
        };
        let event = ChaincodeEvent {
            event_name: events::INTENT_SUBMITTED.into(),
            ..Default::default()
        };
        let response = ProposalResponsePayload {
            extension: ChaincodeAction {
                events: event.encode_to_vec(),
                ..Default::default()
            }
            .encode_to_vec(),
            ..Default::default()
        };
        let action = ChaincodeActionPayload {
            chaincode_proposal_payload: ChaincodeProposalPayload {
                input: spec.encode_to_vec(),
                ..Default::default()
            }
            .encode_to_vec(),
            action: Some(ChaincodeEndorsedAction {
                proposal_response_payload: response.encode_to_vec(),
                ..Default::default()
            }),
        };
        let tx = Transaction {
            actions: vec![TransactionAction {
                payload: action.encode_to_vec(),
                ..Default::default()
            }],
        };
        let header = Header {
            channel_header: ChannelHeader {
                r#type: HeaderType::EndorserTransaction as i32,
                tx_id: tx_id.into(),
                timestamp: Some(prost_types::Timestamp {
                    seconds: 1_781_768_896,
                    nanos: 0,
                }),
                ..Default::default()
            }
            .encode_to_vec(),
            signature_header: SignatureHeader {
                creator: SerializedIdentity {
                    mspid: msp.into(),
                    id_bytes: creator.to_vec(),
                }
                .encode_to_vec(),
                ..Default::default()
            }
            .encode_to_vec(),
        };
        let envelope = Envelope {
            payload: Payload {
                header: Some(header),
                data: tx.encode_to_vec(),
            }
            .encode_to_vec(),
            ..Default::default()
        };
        Block {
            header: Some(BlockHeader {
                number,
                previous_hash: vec![0xab, 0x01],
                data_hash: vec![0xcd],
            }),
            data: Some(BlockData {
                data: vec![envelope.encode_to_vec(), b"\xffnot an envelope".to_vec()],
            }),
            metadata: Some(BlockMetadata {
                metadata: vec![vec![], vec![], vec![code as u8, 0]],
            }),
        }
        .encode_to_vec()
    }

    #[test]
    fn a_block_shows_each_transaction_and_says_what_it_cannot_read() {
        let bytes = endorser_block(
            7,
            "tx1",
            (ORACLE_CHAINCODE, oracle::SUBMIT_INTENT),
            ("UsersMSP", b"not a certificate"),
            TxValidationCode::MvccReadConflict,
        );
        let block = decode_block(&bytes).unwrap();
        assert_eq!(block.number, 7);
        assert_eq!(block.previous_hash, "ab01");
        assert_eq!(block.transactions.len(), 2);
        let tx = block.transactions[0].as_ref().unwrap();
        assert_eq!(tx.tx_id, "tx1");
        assert_eq!(tx.kind, "ENDORSER_TRANSACTION");
        assert_eq!(tx.chaincode.as_deref(), Ok(ORACLE_CHAINCODE));
        assert_eq!(tx.function.as_deref(), Ok(oracle::SUBMIT_INTENT));
        assert_eq!(tx.event.as_deref(), Some(events::INTENT_SUBMITTED));
        assert_eq!(tx.creator_msp.as_deref(), Ok("UsersMSP"));
        assert!(tx.creator_name.as_ref().unwrap_err().contains("not PEM"));
        assert_eq!(tx.validation, "MVCC_READ_CONFLICT");
        assert_eq!(tx.timestamp.unwrap().seconds, 1_781_768_896);
        let broken = block.transactions[1].as_ref().unwrap_err();
        assert!(broken.contains("cannot decode the envelope"), "{broken}");
        assert!(decode_block(b"\xff\xff")
            .unwrap_err()
            .contains("cannot decode the block"));
    }
}

//! One transaction's `fabric-shim` stub as a [`TxContext`], timing the calls it makes to the peer.

use crate::ledger::{composite_key, ChaincodeReply, KeyChange, RangePage, StateError, TxContext};
use async_trait::async_trait;
use fabric_shim::protos::prost::Message;
use fabric_shim::protos::{common, peer};
use fabric_shim::ChaincodeStub;
use skillchain_api::identity::{caller_from_certificate, Caller};
use skillchain_api::time::Timestamp;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Fabric's largest Unicode scalar, which closes a partial composite key range.
const MAX_UNICODE_RUNE: char = '\u{10FFFF}';

fn ledger_error(e: fabric_shim::Error) -> StateError {
    StateError(e.to_string())
}

/// One transaction's stub, seen as a [`TxContext`], timing the calls it makes to the peer.
pub struct StubTx<'a> {
    stub: &'a ChaincodeStub,
    timings: Mutex<CallTimings>,
    peer_clock: Timestamp,
    clock_tolerance: Duration,
}

/// Where a transaction's time went outside the contract's own code: the peer's state calls and
/// the calls to other chaincodes (which include the callee's whole execution).
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct CallTimings {
    pub state_calls: u32,
    pub state_time: Duration,
    pub chaincode_calls: u32,
    pub chaincode_time: Duration,
}

impl CallTimings {
    /// The log line of one transaction that took `total`, `outcome` being "ok" or "refused".
    pub fn line(&self, tx_id: &str, function: &str, outcome: &str, total: Duration) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1000.0;
        let contract = total.saturating_sub(self.state_time + self.chaincode_time);
        format!(
            "tx {} {function} {outcome}: total {:.2} ms, contract {:.2} ms, state {:.2} ms ({} calls), chaincode {:.2} ms ({} calls)",
            tx_id.get(..8).unwrap_or(tx_id),
            ms(total),
            ms(contract),
            ms(self.state_time),
            self.state_calls,
            ms(self.chaincode_time),
            self.chaincode_calls
        )
    }
}

impl<'a> StubTx<'a> {
    /// The stub of a transaction that starts now, whose stamp may be `clock_tolerance` off this
    /// host's clock (the chaincode server runs beside its peer, on its org's clock).
    pub fn new(stub: &'a ChaincodeStub, clock_tolerance: Duration) -> Self {
        StubTx {
            stub,
            timings: Mutex::new(CallTimings::default()),
            peer_clock: Timestamp::from_system_time(std::time::SystemTime::now()),
            clock_tolerance,
        }
    }

    pub fn timings(&self) -> CallTimings {
        *self.timings.lock().unwrap()
    }

    /// Runs one call to the peer, counting its time as a state call or a chaincode call.
    async fn timed<T>(
        &self,
        chaincode_call: bool,
        call: impl std::future::Future<Output = T>,
    ) -> T {
        let started = Instant::now();
        let result = call.await;
        let took = started.elapsed();
        let mut t = self.timings.lock().unwrap();
        if chaincode_call {
            t.chaincode_calls += 1;
            t.chaincode_time += took;
        } else {
            t.state_calls += 1;
            t.state_time += took;
        }
        result
    }
}

fn range_of(object_type: &str, attributes: &[&str]) -> (String, String) {
    let start = composite_key(object_type, attributes);
    let end = format!("{start}{MAX_UNICODE_RUNE}");
    (start, end)
}

fn timestamp(t: &fabric_shim::protos::prost_types::Timestamp) -> Timestamp {
    Timestamp::new(t.seconds, t.nanos.max(0) as u32)
}

#[async_trait]
impl TxContext for StubTx<'_> {
    async fn get_state(&self, key: &str) -> Result<Option<Vec<u8>>, StateError> {
        // Fabric answers an empty value for a missing key.
        let value = self
            .timed(false, self.stub.get_state(key))
            .await
            .map_err(ledger_error)?;
        Ok((!value.is_empty()).then_some(value))
    }

    async fn put_state(&self, key: &str, value: Vec<u8>) -> Result<(), StateError> {
        self.timed(false, self.stub.put_state(key, value))
            .await
            .map_err(ledger_error)
    }

    async fn delete_state(&self, key: &str) -> Result<(), StateError> {
        self.timed(false, self.stub.del_state(key))
            .await
            .map_err(ledger_error)
    }

    async fn get_by_partial_key(
        &self,
        object_type: &str,
        attributes: &[&str],
    ) -> Result<Vec<(String, Vec<u8>)>, StateError> {
        let (start, end) = range_of(object_type, attributes);
        let entries = self
            .timed(false, async {
                let iterator = self.stub.get_state_by_range(&start, &end).await?;
                iterator.collect_remaining().await
            })
            .await
            .map_err(ledger_error)?;
        Ok(entries.into_iter().map(|kv| (kv.key, kv.value)).collect())
    }

    async fn get_by_partial_key_page(
        &self,
        object_type: &str,
        attributes: &[&str],
        page_size: u32,
        bookmark: &str,
    ) -> Result<RangePage, StateError> {
        let (start, end) = range_of(object_type, attributes);
        let size = i32::try_from(page_size)
            .map_err(|_| StateError(format!("page size {page_size} is too large")))?;
        let (entries, metadata) = self
            .timed(false, async {
                let (iterator, metadata) = self
                    .stub
                    .get_state_by_range_with_pagination(&start, &end, size, bookmark)
                    .await?;
                Ok::<_, fabric_shim::Error>((iterator.collect_remaining().await?, metadata))
            })
            .await
            .map_err(ledger_error)?;
        Ok(RangePage {
            entries: entries.into_iter().map(|kv| (kv.key, kv.value)).collect(),
            bookmark: metadata.bookmark,
        })
    }

    async fn history(&self, key: &str) -> Result<Vec<KeyChange>, StateError> {
        let mut changes = self
            .timed(false, async {
                let mut iterator = self.stub.get_history_for_key(key).await?;
                let mut changes = Vec::new();
                while let Some(m) = iterator.next().await? {
                    changes.push(KeyChange {
                        tx_id: m.tx_id,
                        timestamp: m.timestamp.as_ref().map(timestamp),
                        value: (!m.is_delete).then_some(m.value),
                    });
                }
                iterator.close().await?;
                Ok::<_, fabric_shim::Error>(changes)
            })
            .await
            .map_err(ledger_error)?;
        // Fabric lists the newest change first.
        changes.reverse();
        Ok(changes)
    }

    async fn invoke_chaincode(
        &self,
        chaincode: &str,
        args: Vec<Vec<u8>>,
    ) -> Result<ChaincodeReply, StateError> {
        let response = self
            .timed(true, self.stub.invoke_chaincode(chaincode, args, ""))
            .await
            .map_err(ledger_error)?;
        Ok(ChaincodeReply {
            status: response.status,
            message: response.message,
            payload: response.payload,
        })
    }

    fn caller(&self) -> Result<Caller, StateError> {
        let identity = self.stub.get_creator_identity().map_err(ledger_error)?;
        caller_from_certificate(&identity.mspid, &identity.id_bytes).map_err(StateError)
    }

    fn tx_id(&self) -> String {
        self.stub.get_tx_id().to_string()
    }

    fn proposal_timestamp(&self) -> Result<Timestamp, StateError> {
        self.stub
            .get_tx_timestamp()
            .map(|t| timestamp(&t))
            .map_err(ledger_error)
    }

    fn peer_clock(&self) -> Timestamp {
        self.peer_clock
    }

    fn clock_tolerance(&self) -> Duration {
        self.clock_tolerance
    }

    fn set_event(&self, name: &str, payload: Vec<u8>) -> Result<(), StateError> {
        self.stub.set_event(name, payload).map_err(ledger_error)
    }

    fn proposal_chaincode(&self) -> Result<String, StateError> {
        let signed = self
            .stub
            .get_signed_proposal()
            .ok_or_else(|| StateError("the transaction carries no signed proposal".into()))?;
        proposal_target(&signed.proposal_bytes)
    }
}

/// The chaincode a proposal targets, as the peer routes it: the name in the channel header's
/// `ChaincodeHeaderExtension`. The invocation spec in the payload names a chaincode too, but
/// the peer never compares the two (`core/endorser/msgvalidation.go`), so a hand-built proposal
/// could name `planner` in its header and `oracle` in its spec: only the header is the truth.
pub fn proposal_target(proposal_bytes: &[u8]) -> Result<String, StateError> {
    let decode = |what: &str, e: fabric_shim::protos::prost::DecodeError| {
        StateError(format!("cannot decode the {what}: {e}"))
    };
    let proposal = peer::Proposal::decode(proposal_bytes).map_err(|e| decode("proposal", e))?;
    let header = common::Header::decode(proposal.header.as_slice())
        .map_err(|e| decode("proposal header", e))?;
    let channel = common::ChannelHeader::decode(header.channel_header.as_slice())
        .map_err(|e| decode("channel header", e))?;
    let extension = peer::ChaincodeHeaderExtension::decode(channel.extension.as_slice())
        .map_err(|e| decode("chaincode header extension", e))?;
    extension
        .chaincode_id
        .map(|id| id.name)
        .filter(|n| !n.is_empty())
        .ok_or_else(|| StateError("the proposal's header names no chaincode".into()))
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_transactions_log_line_splits_its_time_between_contract_state_and_chaincode_calls() {
        let timings = super::CallTimings {
            state_calls: 12,
            state_time: Duration::from_micros(4_500),
            chaincode_calls: 2,
            chaincode_time: Duration::from_micros(6_000),
        };
        assert_eq!(
            timings.line("0123456789abcdef", "SubmitPlan", "ok", Duration::from_micros(13_250)),
            "tx 01234567 SubmitPlan ok: total 13.25 ms, contract 2.75 ms, state 4.50 ms (12 calls), chaincode 6.00 ms (2 calls)"
        );
    }

    use super::*;

    fn proposal(spec_name: &str, header_name: &str) -> Vec<u8> {
        let spec = peer::ChaincodeInvocationSpec {
            chaincode_spec: Some(peer::ChaincodeSpec {
                chaincode_id: Some(peer::ChaincodeId {
                    name: spec_name.into(),
                    ..Default::default()
                }),
                ..Default::default()
            }),
        };
        let payload = peer::ChaincodeProposalPayload {
            input: spec.encode_to_vec(),
            ..Default::default()
        };
        let extension = peer::ChaincodeHeaderExtension {
            chaincode_id: Some(peer::ChaincodeId {
                name: header_name.into(),
                ..Default::default()
            }),
        };
        let channel = common::ChannelHeader {
            extension: extension.encode_to_vec(),
            ..Default::default()
        };
        let header = common::Header {
            channel_header: channel.encode_to_vec(),
            ..Default::default()
        };
        peer::Proposal {
            header: header.encode_to_vec(),
            payload: payload.encode_to_vec(),
            ..Default::default()
        }
        .encode_to_vec()
    }

    #[test]
    fn reads_the_target_chaincode_of_a_proposal_from_its_header() {
        assert_eq!(
            proposal_target(&proposal("oracle", "oracle")).unwrap(),
            "oracle"
        );
        assert_eq!(
            proposal_target(&proposal("", "planner")).unwrap(),
            "planner"
        );
        assert!(proposal_target(&proposal("planner", ""))
            .unwrap_err()
            .0
            .contains("header names no chaincode"));
        assert!(proposal_target(b"\xff\xff")
            .unwrap_err()
            .0
            .contains("cannot decode the proposal"));
    }

    /// The spoof found live: the peer routes by the header (`planner`), the spec says `oracle`.
    /// Read from the spec, a direct AssignPlan passed as the oracle chaincode's call.
    #[test]
    fn a_spec_that_names_another_chaincode_than_the_header_does_not_count() {
        assert_eq!(
            proposal_target(&proposal("oracle", "planner")).unwrap(),
            "planner"
        );
    }
}

//! [`TxContext`], one transaction's view of the world state, which the contracts are written
//! against: what a Fabric transaction can see and do. [`crate::fabric`] implements it over the
//! real `fabric-shim` stub and `crate::memory` (the `memory` feature) in memory, so every business rule is
//! unit-tested without a network.
//!
//! As in Fabric, reads see the state committed before the transaction, never its own writes; the
//! contracts therefore buffer their writes in a [`WriteSet`] and flush it once, after every check
//! has passed, which is also why a refused call writes nothing.

use async_trait::async_trait;
use skillchain_api::identity::Caller;
use skillchain_api::time::{Clocks, Timestamp};
use std::collections::BTreeMap;
use std::fmt;
use std::time::Duration;

/// A failure to read or write the world state itself (peer, protocol, encoding), as opposed to
/// a refused call.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateError(pub String);

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ledger error: {}", self.0)
    }
}

impl std::error::Error for StateError {}

/// One committed change of a key, newest last.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyChange {
    pub tx_id: String,
    pub timestamp: Option<Timestamp>,
    /// The value written; `None` when the transaction deleted the key.
    pub value: Option<Vec<u8>>,
}

/// One page of a range query.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RangePage {
    pub entries: Vec<(String, Vec<u8>)>,
    /// Where the next page starts; empty when this is the last page.
    pub bookmark: String,
}

/// What a called chaincode answered (status 200 is success, 400 and above an error).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChaincodeReply {
    pub status: i32,
    pub message: String,
    pub payload: Vec<u8>,
}

impl ChaincodeReply {
    pub fn is_error(&self) -> bool {
        self.status >= 400
    }
}

/// A call's arguments as Fabric carries them: the function name first, then each argument, as
/// bytes.
pub fn call_args(function: &str, args: &[&str]) -> Vec<Vec<u8>> {
    std::iter::once(function)
        .chain(args.iter().copied())
        .map(|a| a.as_bytes().to_vec())
        .collect()
}

/// One transaction's view of the world state: everything a contract may ask of its transaction.
#[async_trait]
pub trait TxContext: Send + Sync {
    /// The committed value of `key`, `None` if it does not exist.
    async fn get_state(&self, key: &str) -> Result<Option<Vec<u8>>, StateError>;
    async fn put_state(&self, key: &str, value: Vec<u8>) -> Result<(), StateError>;
    async fn delete_state(&self, key: &str) -> Result<(), StateError>;
    /// Every entry whose composite key starts with `object_type` and `attributes`, in key order.
    async fn get_by_partial_key(
        &self,
        object_type: &str,
        attributes: &[&str],
    ) -> Result<Vec<(String, Vec<u8>)>, StateError>;
    /// At most `page_size` entries of the same range, from `bookmark` (empty: the start). Fabric
    /// allows this only in evaluated (read-only) transactions.
    async fn get_by_partial_key_page(
        &self,
        object_type: &str,
        attributes: &[&str],
        page_size: u32,
        bookmark: &str,
    ) -> Result<RangePage, StateError>;
    /// Every committed change of `key`, oldest first.
    async fn history(&self, key: &str) -> Result<Vec<KeyChange>, StateError>;
    /// Calls another chaincode on the same channel, inside this transaction.
    async fn invoke_chaincode(
        &self,
        chaincode: &str,
        args: Vec<Vec<u8>>,
    ) -> Result<ChaincodeReply, StateError>;
    fn caller(&self) -> Result<Caller, StateError>;
    fn tx_id(&self) -> String;
    /// The timestamp the client stamped on its proposal, unchecked (see [`TxContext::clocks`]).
    fn proposal_timestamp(&self) -> Result<Timestamp, StateError>;
    /// The endorsing peer's clock, one reading per transaction; read only to refuse.
    fn peer_clock(&self) -> Timestamp;
    /// How far the proposal's stamp may be from [`TxContext::peer_clock`].
    fn clock_tolerance(&self) -> Duration;
    /// The transaction's clocks, or a refusal when its stamp is outside 1970–9999 or further
    /// from the peer's clock than the tolerance (see [`skillchain_api::time`]).
    fn clocks(&self) -> Result<Clocks, StateError> {
        Clocks::check(
            self.proposal_timestamp()?,
            self.peer_clock(),
            self.clock_tolerance(),
        )
        .map_err(StateError)
    }
    /// The time the transaction writes: its checked stamp.
    fn tx_timestamp(&self) -> Result<Timestamp, StateError> {
        Ok(self.clocks()?.stamped)
    }
    /// Sets the transaction's one chaincode event (a later call replaces it).
    fn set_event(&self, name: &str, payload: Vec<u8>) -> Result<(), StateError>;
    /// The chaincode the client's signed proposal targets: the outermost chaincode of a
    /// chaincode-to-chaincode call, which is how a callee knows who called it.
    fn proposal_chaincode(&self) -> Result<String, StateError>;
}

/// The last attribute of a composite key (a record's id), empty for a key with none.
pub fn last_attribute(key: &str) -> &str {
    key.trim_end_matches('\u{0}')
        .rsplit('\u{0}')
        .next()
        .unwrap_or_default()
}

/// Fabric's composite key: `U+0000 objectType U+0000 attr U+0000 ...`. Attributes never contain
/// U+0000 here because every id is validated before it becomes part of a key.
pub fn composite_key(object_type: &str, attributes: &[&str]) -> String {
    let mut key = String::from('\u{0}');
    key.push_str(object_type);
    key.push('\u{0}');
    for attribute in attributes {
        key.push_str(attribute);
        key.push('\u{0}');
    }
    key
}

/// Writes of one transaction, applied in key order after every check passed.
#[derive(Debug, Default)]
pub struct WriteSet {
    writes: BTreeMap<String, Option<Vec<u8>>>,
}

impl WriteSet {
    pub fn put(&mut self, key: String, value: Vec<u8>) {
        self.writes.insert(key, Some(value));
    }

    pub fn put_json<T: serde::Serialize>(&mut self, key: String, value: &T) {
        self.put(
            key,
            serde_json::to_vec(value).expect("ledger records always serialise"),
        );
    }

    pub fn delete(&mut self, key: String) {
        self.writes.insert(key, None);
    }

    pub async fn flush(self, ledger: &dyn TxContext) -> Result<(), StateError> {
        for (key, value) in self.writes {
            match value {
                Some(value) => ledger.put_state(&key, value).await?,
                None => ledger.delete_state(&key).await?,
            }
        }
        Ok(())
    }
}

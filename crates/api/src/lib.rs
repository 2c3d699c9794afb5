//! The ledger's wire types and names, shared by the contracts and every client.
//!
//! What the `oracle` and `planner` chaincodes store, answer and emit, as Rust types: the
//! chaincode serialises exactly these, and every reader (the oracle daemon, the robot DApp, the
//! CLI and its console, the benchmarks, the live tests) deserialises the same ones, so a field
//! renamed here is renamed for both sides at once. Beside them, the names on the wire: every
//! function of each contract ([`oracle`], [`planner`], the benchmarks' baseline [`probe`]) and
//! every event ([`events`]) as a constant, which the contracts dispatch on and the clients call
//! by, and the names the chaincodes are deployed under by default ([`ORACLE_CHAINCODE`],
//! [`PLANNER_CHAINCODE`], [`PROBE_CHAINCODE`]).
//!
//! Invariants: serde and pure functions only — no I/O, no Fabric; a type's JSON is its
//! contract's (camelCase fields, statuses in SCREAMING_SNAKE_CASE, RFC 3339 UTC times,
//! [`time::Timestamp`]); the rules both sides must compute alike (a committee's
//! [`committee::phase`] and [`committee::commitment_of`], the clocks' [`time::Clocks`], the
//! reputations' [`reputation::fold`]) live here once. Only `skillchain-plan` is ours to import.

pub mod committee;
pub mod events;
pub mod identity;
pub mod json;
pub mod oracle;
pub mod page;
pub mod planner;
pub mod probe;
pub mod report;
pub mod reputation;
pub mod roster;
pub mod time;

pub use page::{Page, UnreadableRecord};
pub use time::{Clocks, Timestamp};

use sha2::{Digest, Sha256};

/// The name the oracle chaincode (OracleSC) is deployed under unless configured otherwise
/// (`network.sh deploy`, `--oracle-chaincode`, the oracle daemon's `oracle_chaincode`).
pub const ORACLE_CHAINCODE: &str = "oracle";
/// The name the planner chaincode (PlannerSC) is deployed under unless configured otherwise
/// (`--planner-chaincode`, the daemon's `planner_chaincode`, `SKILLCHAIN_PLANNER_CHAINCODE`).
pub const PLANNER_CHAINCODE: &str = "planner";
/// The name the probe chaincode, the benchmarks' baseline ([`probe`]), is deployed under
/// (`network.sh deploy probe`).
pub const PROBE_CHAINCODE: &str = "probe";

/// SHA-256 of `bytes`, lowercase hex: how intents are hashed and commitments made.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// `bytes` as lowercase hex, two digits each: how hashes, salts and bookmarks are shown.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

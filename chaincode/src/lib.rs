//! SkillChain's two chaincodes, `oracle` (OracleSC) and `planner` (PlannerSC), as plain Rust over
//! one transaction's view of the world state ([`TxContext`]): unit-tested in memory (`memory`:
//! the in-memory peer, behind the feature of that name, which only tests and their fixtures turn
//! on, never the servers) and served to a Fabric peer as chaincode-as-a-service through
//! `fabric-shim` ([`fabric`]).
//!
//! The oracle re-derives every plan it commits from the raw LLM answers ([`report`]), so an
//! endorsing peer never takes an off-chain aggregator's choice on faith; the planner runs each
//! committed plan step by step on the registered robots ([`planner`]). A third, [`probe`], is a
//! rule-free one-key write: the benchmarks' baseline.
//!
//! What the contracts store, answer and emit, and the names of their functions and events, are
//! `skillchain-api`'s: the contracts serialise those types and dispatch on those names.

pub mod committee;
pub mod contract;
pub mod fabric;
pub mod identity;
pub mod ledger;
#[cfg(feature = "memory")]
pub mod memory;
pub mod oracle;
pub mod planner;
pub mod probe;
pub mod report;
pub mod roster;
pub mod tls;

pub use contract::{Contract, Refusal};
pub use ledger::TxContext;
pub use oracle::OracleContract;
pub use planner::PlannerContract;
pub use probe::ProbeContract;

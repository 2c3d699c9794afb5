//! The thin adapter from [`TxContext`](crate::ledger::TxContext) to `fabric-shim`'s stub
//! ([`StubTx`]), and the chaincode-as-a-service server around a
//! [`Contract`](crate::contract::Contract) ([`serve`]).

mod server;
mod stub;

pub use server::{nodelay_listener, serve, FabricChaincode, ServerConfig, SHUTDOWN_GRACE};
pub use stub::{proposal_target, CallTimings, StubTx};

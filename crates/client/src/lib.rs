//! SkillChain's Fabric client plumbing, shared by every off-chain program (the oracle daemon, the
//! robot DApps): the per-identity [`ConnectionFile`], a [`FabricClient`] over one channel of a
//! peer's Fabric Gateway (evaluate, submit, with one [`CallError`] for every failure: its
//! [`Stage`] and its [`ErrorKind`], refused / MVCC conflict / transient; chaincode event streams resumed from a [`Checkpoint`]), and atomically
//! replaced state files ([`CheckpointFile`], [`write_atomic`]); and the logs and termination
//! signal every long-running program shares ([`service`]); following events with reconnection
//! ([`follow`]: [`Follower`], [`Backoff`], [`Shutdown`]) and submitting until settled ([`retry`]).
//!
//! [`contracts`] holds the typed handles on the two contracts ([`contracts::OracleApi`],
//! [`contracts::PlannerApi`]) over a [`Channel`].
//!
//! [`Channel`] is the seam every program's ledger is written over: [`FabricClient`] implements it,
//! and with the `memory` feature [`memory::MemoryChannel`] does over `skillchain-chaincode`'s
//! in-memory channel (with [`memory::MemoryEvents`], the same event stream), for tests.

pub mod channel;
pub mod checkpoint;
pub mod connection;
pub mod contracts;
pub mod error;
pub mod events;
pub mod fabric;
pub mod follow;
#[cfg(feature = "memory")]
pub mod memory;
pub mod retry;
pub mod service;

pub use channel::Channel;
pub use checkpoint::{write_atomic, Checkpoint, CheckpointFile};
pub use connection::ConnectionFile;
pub use error::{CallError, ErrorKind, Stage};
pub use events::{EventStream, LedgerEvent};
pub use fabric::{ChainTip, FabricClient};
pub use follow::{stopped, Backoff, Follower, Shutdown};

//! The one seam between SkillChain's programs and the ledger: one identity's view of one channel,
//! as a trait — evaluate, submit (waiting for the commit, failures sorted into refused /
//! conflict / transient, with the stage they happened at: [`CallError`]), the event stream of a chaincode from a checkpoint, and the clock its
//! proposals carry. [`crate::FabricClient`] implements it over a peer's Fabric Gateway;
//! [`crate::memory::MemoryChannel`] over the in-memory channel with the real contracts, with a
//! queue of faults for tests. The daemon's and the robot DApps' ledgers are written once over it.

use crate::checkpoint::Checkpoint;
use crate::error::CallError;
use crate::events::EventStream;
use async_trait::async_trait;
use skillchain_api::time::Timestamp;

#[async_trait]
pub trait Channel: Send + Sync {
    /// The enrollment id of the identity (what the chaincodes name it by).
    fn identity(&self) -> &str;
    /// The time a proposal submitted now carries (on Fabric: this machine's clock).
    fn now(&self) -> Timestamp {
        Timestamp::from_system_time(std::time::SystemTime::now())
    }
    /// Evaluates (queries) `chaincode.function(args)`; commits nothing.
    async fn evaluate(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError>;
    /// Submits `chaincode.function(args)` and waits until it is committed; its response payload.
    async fn submit(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError>;
    /// Events of `chaincode`: after `checkpoint` (the events of its block that follow its
    /// transaction, then every later block), or from the next commit without one.
    async fn events(
        &self,
        chaincode: &str,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, CallError>;
}

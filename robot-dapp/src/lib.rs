//! SkillChain's robot DApp (`robot-dapp`), step 8 of the paper: one process per robot instance,
//! with that robot's identity. It hears its assignments (events of both chaincodes, checkpointed),
//! asks the ledger which step is assigned to it, executes the step and reports `CompleteTask` or
//! `FailTask`; after a crash it neither skips nor repeats a step.
//!
//! - [`seam`]: what the DApp needs from the ledger ([`seam::RobotLedger`]), implemented once over
//!   `skillchain-client`'s `Channel` (the Fabric Gateway, or in tests the in-memory channel with
//!   the real contracts);
//! - [`executor`]: simulated durations, or a command with the step in its environment;
//! - [`journal`]: the local record of the step under way; [`dapp`]: the loop;
//! - [`deadlines`]: expires the steps other robots left past their deadlines (a robot gone for good);
//! - [`vda5050`]: the executor of robots that speak VDA 5050 over MQTT (a step is an order).

pub mod dapp;
pub mod deadlines;
pub mod executor;
pub mod journal;
pub mod seam;
pub mod vda5050;

//! The user's and operator's ledger commands of `skillchain`: submit and follow intents, answer
//! a plan that waits for approval ([`approval`]), show
//! requests with their reports and jobs, list robots and reputations, and tail the events of both
//! chaincodes. The commands ([`commands::LedgerCommands`]) run over a [`seam::CommandLedger`]
//! ([`seam::ChannelCommandLedger`]): the Fabric Gateway in the binary, the in-memory channel with the
//! real contracts in tests. The console (`skillchain-console`) and the demo (`skillchain-demo`)
//! read the ledger through the same seam, [`follow`] and [`render`].
//!
//! Invariants: no state of its own (every answer is read from the ledger when asked); the ledger
//! only through `skillchain-client`'s `Channel` and `skillchain-api`'s types, never the
//! chaincode; a chaincode's refusal reaches the user as the chaincode's own message.

pub mod approval;
pub mod commands;
pub mod follow;
pub mod members;
pub mod network;
pub mod render;
pub mod seam;
pub mod views;

use std::io::Write;
use std::process::ExitCode;

/// How a command ends: success, or `error: ` and the whole chain of the error on one line of
/// `stderr` (no backtrace: this is read by people; a chaincode's refusal is its own message) and
/// a failure exit code.
pub fn finish(result: anyhow::Result<()>, stderr: &mut dyn Write) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(stderr, "error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

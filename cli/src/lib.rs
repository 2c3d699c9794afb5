//! The ledger side of `skillchain`, the user's and operator's CLI: submit and follow intents,
//! show requests with their reports and jobs, list robots and reputations, and tail the events of
//! both chaincodes. The commands ([`commands::LedgerCommands`]) run over a [`ledger::Ledger`]
//! ([`ledger::ChannelLedger`]): the Fabric Gateway in the binary, the in-memory channel with the
//! real contracts in tests. [`console`] serves the same ledger as a web console.

pub mod commands;
pub mod console;
pub mod fleet;
pub mod follow;
pub mod ledger;
pub mod live;
mod render;
mod views;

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

//! `skillchain console`: a web console over one identity's view of the channel. Pages for the
//! intents (with a form to submit one), each intent's vote and job, the robots, the
//! reputations and the latest blocks, rendered on the server ([`html`], charts as inline SVG
//! by [`svg`]) from view models that read the ledger and nothing else ([`model`], [`blocks`]);
//! the browser follows the chaincode events over server-sent events ([`server`]). Nothing is
//! kept between requests, so consoles on one channel agree; what the console submits is signed
//! by its configured identity, whose key never leaves the server. [`command`] is `skillchain
//! console` as a program (the identity's connection file, the Gateway, the listener).
//!
//! Invariants: no state of its own; it reads the ledger only through `skillchain-commands`'s
//! `CommandLedger` seam and Fabric's blocks through `qscc` ([`blocks`]), never the chaincode; it never
//! imports the demo.

pub mod blocks;
pub mod command;
mod html;
pub mod model;
pub mod server;
mod svg;

use skillchain_commands::seam::CallError;

/// Why a page could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConsoleError {
    #[error("{}", error.for_people())]
    Ledger {
        function: &'static str,
        error: CallError,
    },
    #[error("{function} answered what this console cannot read: {detail}")]
    Unreadable {
        function: &'static str,
        detail: String,
    },
}

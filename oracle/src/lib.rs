//! SkillChain's oracle daemon (`skillchain-oracle`), steps 3–5 of the paper: it hears every
//! `IntentSubmitted` event of the `oracle` chaincode, asks every configured LLM provider at once
//! with a prompt rendered from the on-ledger catalog, aggregates the answers with
//! `skillchain-plan`'s LCS consensus and the on-ledger reputations, and submits the whole report
//! with `SubmitPlan`.
//!
//! - [`config`]: the TOML configuration; [`prompt`]: catalog → prompt;
//! - [`provider`]: the OpenAI-compatible client; [`round`]: one round and its report;
//! - [`seam`]: what the daemon needs from the ledger ([`seam::OracleNodeLedger`]), implemented once over
//!   `skillchain-client`'s `Channel` (the Fabric Gateway, or in tests the in-memory channel with
//!   the real contracts);
//! - [`daemon`]: the loop, with `skillchain-client`'s checkpoint file; [`metrics`]: `/metrics`;
//! - [`committee`]: committee mode, this daemon as one node that commits to and reveals its own
//!   provider's answer;
//! - [`standin`]: the simulated OpenAI-compatible provider for tests, benchmarks and the demo;
//! - [`structured`]: the JSON schema or grammar a provider with `structured` sends, and the reader
//!   of its answers.

pub mod committee;
pub mod config;
pub mod daemon;
pub mod metrics;
pub mod prompt;
pub mod provider;
pub mod round;
pub mod seam;
pub mod standin;
pub mod structured;

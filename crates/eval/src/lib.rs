//! The offline evaluator: the paper's oracle round by round over model outputs in the paper's
//! format (`llm_<model>.csv`), simulated providers' outputs, the paper's result files and figures
//! — `skillchain eval`, `simulate` and `demo --offline`, and the benchmarks' sweeps.
//!
//! Invariants: a round is scored exactly as on the ledger (`skillchain_plan::aggregate_feasible`,
//! an infeasible answer votes but never wins; without conditions the paper's files come out
//! byte for byte); a result folder is written all at once or not at all ([`data::write_atomically`],
//! [`plots::write`]); a bad input names its file and line; every simulated file says so.

pub mod commands;
pub mod data;
pub mod memo;
pub mod methods;
pub mod plots;
pub mod rounds;
pub mod simulate;

pub use memo::Memo;
pub use methods::Method;
pub use rounds::{ground_truths, MethodRun, Round};

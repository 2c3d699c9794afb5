//! `skillchain demo`: the whole system at once, for a first look. [`live`]: a local Fabric
//! network, stand-in (or OpenRouter) providers, the oracle daemons and the robot DApps in this
//! process, every intent followed to its end, tables and a report; with `--robots vda5050` the
//! robots drive the virtual VDA 5050 fleet of [`fleet`]. [`offline`]: the evaluator on the
//! demo's simulated providers instead. [`steps`]: how long each step took. [`servers`]: which org
//! runs which chaincode server. [`methods`]: how often the stand-ins' planning methods disagreed.
//!
//! Invariants: it reads the ledger only through `skillchain-client` and `skillchain-commands`,
//! never the chaincode; every process it starts it tracks by its PID and stops (unless `--keep`);
//! everything its stand-ins answer says it is simulated. Nothing imports this crate but the
//! binary.

pub mod fleet;
pub mod live;
pub mod methods;
pub mod offline;
pub mod servers;
pub mod steps;
mod summary;

//! The probe chaincode's wire: a one-key write and its read, no rules (the ledger benchmarks'
//! baseline; the contract: `skillchain_chaincode::probe`).

/// `Put(key, value)`: writes `value` under `key`; answers the value.
pub const PUT: &str = "Put";
/// `Get(key)`: the value stored under `key`.
pub const GET: &str = "Get";

/// Every function of the contract, as the peer CLI calls them.
pub const FUNCTIONS: [&str; 2] = [PUT, GET];

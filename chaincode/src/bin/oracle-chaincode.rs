//! The `oracle` chaincode (OracleSC) as a chaincode-as-a-service server. Environment:
//! `CORE_CHAINCODE_ID_NAME`, `CHAINCODE_SERVER_ADDRESS`, `SKILLCHAIN_PLANNER_CHAINCODE` (the
//! planner's chaincode name, default `planner`) and `SKILLCHAIN_REQUEST_TIMEOUT_SECONDS` (how long
//! a request waits for a plan before `ExpireRequest` may fail it, default 600). Every server that
//! endorses for the channel must be given the same values, as it is given the same binary.

use skillchain_chaincode::oracle::MAX_REQUEST_TIMEOUT_SECONDS;
use skillchain_chaincode::{fabric, OracleContract};

#[tokio::main]
async fn main() {
    let mut contract = OracleContract::default();
    if let Ok(name) = std::env::var("SKILLCHAIN_PLANNER_CHAINCODE") {
        contract.planner = name;
    }
    if let Ok(text) = std::env::var("SKILLCHAIN_REQUEST_TIMEOUT_SECONDS") {
        match text.trim().parse::<u64>() {
            Ok(s) if (1..=MAX_REQUEST_TIMEOUT_SECONDS).contains(&s) => {
                contract.request_timeout_seconds = s
            }
            _ => {
                eprintln!("oracle-chaincode: SKILLCHAIN_REQUEST_TIMEOUT_SECONDS={text:?}: give whole seconds, 1 to {MAX_REQUEST_TIMEOUT_SECONDS}");
                std::process::exit(2);
            }
        }
    }
    eprintln!(
        "requests expire {} s after submission without a plan",
        contract.request_timeout_seconds
    );
    if let Err(e) = fabric::serve(contract).await {
        eprintln!("oracle-chaincode: {e}");
        std::process::exit(1);
    }
}

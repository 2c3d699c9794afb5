//! The `oracle` chaincode (OracleSC) as a chaincode-as-a-service server. Environment:
//! `CORE_CHAINCODE_ID_NAME`, `CHAINCODE_SERVER_ADDRESS`, and `SKILLCHAIN_PLANNER_CHAINCODE` (the
//! planner's chaincode name, default `planner`).

use skillchain_chaincode::{fabric, OracleContract};

#[tokio::main]
async fn main() {
    let mut contract = OracleContract::default();
    if let Ok(name) = std::env::var("SKILLCHAIN_PLANNER_CHAINCODE") {
        contract.planner = name;
    }
    if let Err(e) = fabric::serve(contract).await {
        eprintln!("oracle-chaincode: {e}");
        std::process::exit(1);
    }
}

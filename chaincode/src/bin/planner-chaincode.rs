//! The `planner` chaincode (PlannerSC) as a chaincode-as-a-service server. Environment:
//! `CORE_CHAINCODE_ID_NAME`, `CHAINCODE_SERVER_ADDRESS`, and `SKILLCHAIN_ORACLE_CHAINCODE` (the
//! oracle's chaincode name, the only one allowed to call AssignPlan, default `oracle`).

use skillchain_chaincode::{fabric, PlannerContract};

#[tokio::main]
async fn main() {
    let mut contract = PlannerContract::default();
    if let Ok(name) = std::env::var("SKILLCHAIN_ORACLE_CHAINCODE") {
        contract.oracle = name;
    }
    if let Err(e) = fabric::serve(contract).await {
        eprintln!("planner-chaincode: {e}");
        std::process::exit(1);
    }
}

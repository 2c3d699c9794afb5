//! The `probe` chaincode (a rule-free one-key write, the benchmarks' baseline) as a
//! chaincode-as-a-service server. Environment: `CORE_CHAINCODE_ID_NAME`, `CHAINCODE_SERVER_ADDRESS`.

use skillchain_chaincode::{fabric, ProbeContract};

#[tokio::main]
async fn main() {
    if let Err(e) = fabric::serve(ProbeContract).await {
        eprintln!("probe-chaincode: {e}");
        std::process::exit(1);
    }
}

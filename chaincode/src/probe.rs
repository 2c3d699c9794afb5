//! The `probe` chaincode: a one-key write and its read, no rules. It is the baseline the ledger
//! benchmarks compare SkillChain's functions with (same peers, orderer, endorsement policy and
//! chaincode server stack, none of the contracts' work), and a quick check that the channel
//! takes writes.

use crate::contract::{check_id, Args, Contract, Outcome};
use crate::ledger::TxContext;
use async_trait::async_trait;
use skillchain_api::probe as api;

/// The functions of the contract, as the peer CLI calls them.
pub const PROBE_FUNCTIONS: [&str; 2] = api::FUNCTIONS;

/// Values are small by design: the probe measures the ledger, not the payload.
const MAX_VALUE_BYTES: usize = 4096;

#[derive(Debug, Default, Clone)]
pub struct ProbeContract;

#[async_trait]
impl Contract for ProbeContract {
    async fn invoke(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Result<Vec<u8>, String> {
        let function = crate::contract::function_name(args)?;
        let rest = &args[1..];
        let result = match function.as_str() {
            api::PUT => put(ledger, rest).await,
            api::GET => get(ledger, rest).await,
            other => {
                return Err(format!(
                    "unknown function {other:?}; the probe chaincode has {}",
                    PROBE_FUNCTIONS.join(", ")
                ))
            }
        };
        result.map_err(|e| format!("{function}: {e}"))
    }
}

/// `Put(key, value)`: writes `value` under `key`; answers the value.
async fn put(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let key = Args::expect(args, &["key", "value"])?.text(0, "key")?;
    check_id("the key", key)?;
    if args[1].len() > MAX_VALUE_BYTES {
        crate::refuse!(
            "the value is {} bytes; at most {MAX_VALUE_BYTES} are accepted",
            args[1].len()
        );
    }
    ledger.put_state(key, args[1].clone()).await?;
    Ok(args[1].clone())
}

/// `Get(key)`: the value stored under `key`, or a refusal naming the key.
async fn get(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let key = Args::expect(args, &["key"])?.text(0, "key")?;
    match ledger.get_state(key).await? {
        Some(value) => Ok(value),
        None => crate::refuse!("nothing is stored under key {key:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::MemoryNetwork;
    use skillchain_api::identity::Caller;
    use std::sync::Arc;

    fn net() -> MemoryNetwork {
        let net = MemoryNetwork::new();
        net.deploy("probe", Arc::new(ProbeContract));
        net
    }

    #[tokio::test]
    async fn put_writes_one_key_that_get_reads_back() {
        let net = net();
        let caller = Caller::new("UsersMSP", "user1", Some("user"), None);
        let put = net.submit("probe", &caller, "Put", &["w-1", "42"]).await;
        assert_eq!(put.result, Ok(b"42".to_vec()));
        assert_eq!(put.attempted_writes, 1);
        let got = net.submit("probe", &caller, "Get", &["w-1"]).await;
        assert_eq!(got.result, Ok(b"42".to_vec()));
    }

    #[tokio::test]
    async fn bad_calls_say_what_to_fix() {
        let net = net();
        let caller = Caller::new("UsersMSP", "user1", Some("user"), None);
        let cases: [(&[&str], &str); 4] = [
            (
                &["Put", "w-1"],
                "Put: expects 2 arguments (key, value), got 1",
            ),
            (&["Put", "a b", "1"], "Put: the key \"a b\" contains ' '"),
            (&["Get", "w-9"], "Get: nothing is stored under key \"w-9\""),
            (
                &["Delete", "w-1"],
                "unknown function \"Delete\"; the probe chaincode has Put, Get",
            ),
        ];
        for (args, want) in cases {
            let result = net.submit("probe", &caller, args[0], &args[1..]).await;
            assert!(
                result.error().starts_with(want),
                "{args:?}: {}",
                result.error()
            );
        }
    }
}

//! Any bytes as any function's arguments, from any caller, on the paper's fleet in memory: a
//! contract may refuse but never panic, and a refusal must write nothing (the in-memory channel
//! commits only successful transactions, so a panic or a partial write is the only way to fail).
//!
//! Input: byte 0 picks the contract and function, byte 1 the caller, the rest are the arguments
//! separated by 0xFF (a byte no UTF-8 text holds, so the arguments may be any text).
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillchain_api::identity::Caller;
use skillchain_api::{oracle, planner};
use skillchain_chaincode::memory::MemoryNetwork;
use std::sync::OnceLock;

fn caller(msp: &str, id: &str, role: &str, robot: Option<&str>) -> Caller {
    Caller::new(msp, id, Some(role), robot)
}

fn callers() -> Vec<Caller> {
    vec![
        caller("UsersMSP", "user1", "user", None),
        caller("OracleMSP", "oracle1", "oracle", None),
        caller("OracleMSP", "admin", "admin", None),
        caller("FleetMSP", "admin", "admin", None),
        caller("FleetMSP", "atlas-1", "robot", Some("atlas-1")),
        caller("UsersMSP", "admin", "admin", None),
        caller("OrdererMSP", "orderer", "admin", None),
    ]
}

struct World {
    runtime: tokio::runtime::Runtime,
    net: MemoryNetwork,
    callers: Vec<Caller>,
}

fn world() -> &'static World {
    static WORLD: OnceLock<World> = OnceLock::new();
    WORLD.get_or_init(|| {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        let net = MemoryNetwork::skillchain();
        let callers = callers();
        runtime.block_on(async {
            net.register_paper_fleet(None).await.unwrap();
            for provider in ["claude", "gemini", "gpt", "mistral"] {
                let args = ["oracle1", provider, provider];
                net.submit("oracle", &callers[2], "RegisterOracle", &args)
                    .await;
            }
        });
        World {
            runtime,
            net,
            callers,
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let [pick, who, rest @ ..] = data else {
        return;
    };
    let w = world();
    let functions: Vec<(&str, &str)> = oracle::FUNCTIONS
        .iter()
        .map(|f| ("oracle", *f))
        .chain(planner::FUNCTIONS.iter().map(|f| ("planner", *f)))
        .collect();
    let (chaincode, function) = functions[*pick as usize % functions.len()];
    let caller = &w.callers[*who as usize % w.callers.len()];
    let mut args = vec![function.as_bytes().to_vec()];
    if !rest.is_empty() {
        args.extend(rest.split(|b| *b == 0xFF).map(<[u8]>::to_vec));
    }
    let before = w.net.snapshot();
    let result = w
        .runtime
        .block_on(w.net.submit_raw(chaincode, caller, args));
    if result.result.is_err() {
        assert_eq!(
            w.net.snapshot(),
            before,
            "{function} refused but changed state"
        );
    }
});

//! The in-memory channel with the real oracle and planner contracts, the paper's fleet and three
//! registered providers, and the oracle and robots played by direct calls as their identities:
//! what the ledger commands' and the console's tests run on.
//!
//! Invariants: a test crate only (a dev-dependency, never a binary's); every call goes through
//! the real contracts as the identity named, and a call that fails panics with the contract's
//! message, as a test wants.

use serde_json::{json, Value};
use skillchain_api::identity::Caller;
use skillchain_api::{oracle, planner, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_chaincode::memory::{MemoryNetwork, PAPER_FLEET};
use skillchain_client::memory::MemoryChannel;
use skillchain_client::memory::MemoryEvents;
use skillchain_commands::seam::Chaincodes;
use skillchain_commands::seam::ChannelCommandLedger;
use skillchain_plan::{aggregate, parse_plan, Answer, Catalog, Hundredths, Lcs, Reputation};
use std::sync::Arc;

pub const ROBOTS: [(&str, &str); 4] = PAPER_FLEET;

/// Providers `(name, model, oracle identity)`.
pub const PROVIDERS: [(&str, &str, &str); 3] = [
    ("gpt", "gpt-4o", "oracle1"),
    ("gemini", "gemini-2.5-flash", "oracle2"),
    ("claude", "claude-sonnet-4.5", "oracle3"),
];

pub const PLAN: &str = "Atlas:Navigate;Atlas:Grasp;Iris:Photograph";
/// The adversary's rewrite: photography only.
pub const ADVERSARY: &str = "Iris:Photograph";

pub fn caller(msp: &str, id: &str, role: &str, robot: Option<&str>) -> Caller {
    Caller::new(msp, id, Some(role), robot)
}

pub fn user() -> Caller {
    caller("UsersMSP", "user1", "user", None)
}

pub fn robot(id: &str) -> Caller {
    caller("FleetMSP", id, "robot", Some(id))
}

/// The in-memory channel as `caller`, with its events from `events`.
pub fn memory_ledger(
    net: &Arc<MemoryNetwork>,
    events: &MemoryEvents,
    caller: Caller,
) -> ChannelCommandLedger {
    ChannelCommandLedger::new(
        Arc::new(MemoryChannel::new(net.clone(), events.clone(), caller)),
        Chaincodes::default(),
    )
}

/// The channel with the paper's fleet and three registered providers.
pub struct Net {
    pub net: Arc<MemoryNetwork>,
    pub events: MemoryEvents,
}

impl Net {
    pub async fn new() -> Net {
        let net = MemoryNetwork::skillchain();
        net.register_paper_fleet(None).await.unwrap();
        for (provider, model, oracle) in PROVIDERS {
            net.committee_change(oracle::REGISTER_ORACLE, &[oracle, provider, model])
                .await
                .unwrap();
        }
        let net = Arc::new(net);
        Net {
            events: MemoryEvents::new(net.clone()),
            net,
        }
    }

    /// The channel as `caller` sees it, with the in-memory channel under it to queue the
    /// gateway's failures on.
    pub fn faulty_ledger(&self, caller: Caller) -> (Arc<MemoryChannel>, ChannelCommandLedger) {
        let channel = Arc::new(MemoryChannel::new(
            self.net.clone(),
            self.events.clone(),
            caller,
        ));
        let ledger = ChannelCommandLedger::new(channel.clone(), Chaincodes::default());
        (channel, ledger)
    }

    /// The channel as the identity `caller` sees it.
    pub fn ledger(&self, caller: Caller) -> ChannelCommandLedger {
        memory_ledger(&self.net, &self.events, caller)
    }

    pub async fn query(&self, chaincode: &str, function: &str, args: &[&str]) -> Value {
        self.net
            .submit(chaincode, &user(), function, args)
            .await
            .json()
    }

    /// The oracle's report for request `id`: gpt and gemini answer `PLAN`, claude the
    /// adversary's rewrite; matrix and winner as the contract will recompute them.
    pub async fn report(&self, id: &str) -> String {
        self.report_with(id, [PLAN, PLAN, ADVERSARY]).await
    }

    /// The report for request `id` when the providers (in [`PROVIDERS`]' order) answer `texts`,
    /// valid plans or not.
    pub async fn report_with(&self, id: &str, texts: [&str; 3]) -> String {
        let request = self
            .query(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[id])
            .await;
        // Weighed with the reputations of the latest epoch's snapshot, as the daemon weighs.
        let epoch = self
            .query(ORACLE_CHAINCODE, oracle::GET_REPUTATION_EPOCH, &[])
            .await;
        let reputations = &epoch["standings"];
        let catalog = Catalog::skillchain_rtd();
        let mut answers = Vec::new();
        let mut reps = Vec::new();
        let mut raw = Vec::new();
        for ((provider, model, _), text) in PROVIDERS.into_iter().zip(texts) {
            answers.push(Answer {
                provider: provider.into(),
                plan: parse_plan(text, &catalog).ok(),
            });
            let r = reputations
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["provider"] == provider)
                .unwrap();
            reps.push(Reputation {
                total: Hundredths(r["total"].as_u64().unwrap()),
                rounds: r["rounds"].as_u64().unwrap(),
            });
            raw.push(
                json!({"provider": provider, "model": model, "rawAnswer": text, "latencyMs": 800}),
            );
        }
        let outcome = aggregate(&answers, &reps, &Lcs).unwrap();
        let winner = outcome.winner().unwrap();
        json!({
            "requestId": id,
            "intentHash": request["intentHash"],
            "answers": raw,
            "matrix": outcome.matrix,
            "winner": {"provider": winner.provider, "plan": winner.plan.as_ref().unwrap().to_text()},
            "reputationEpoch": epoch["epoch"],
        })
        .to_string()
    }

    /// The oracle commits its plan for request `id`.
    pub async fn plan(&self, id: &str) {
        let report = self.report(id).await;
        self.commit_report(id, &report).await;
    }

    /// The oracle submits `report` for request `id`, which the contract accepts.
    pub async fn commit_report(&self, id: &str, report: &str) {
        let oracle = caller("OracleMSP", "oracle1", "oracle", None);
        self.net
            .submit(
                ORACLE_CHAINCODE,
                &oracle,
                oracle::SUBMIT_PLAN,
                &[id, report],
            )
            .await
            .result
            .unwrap();
    }

    /// A user submits `intent` directly; the request id.
    pub async fn intent(&self, intent: &str) -> String {
        self.submitted(oracle::SUBMIT_INTENT, intent).await
    }

    /// A user submits `intent` for approval (SubmitIntentForApproval); the request id.
    pub async fn intent_for_approval(&self, intent: &str) -> String {
        self.submitted(oracle::SUBMIT_INTENT_FOR_APPROVAL, intent)
            .await
    }

    async fn submitted(&self, function: &str, intent: &str) -> String {
        let r = self
            .net
            .submit(ORACLE_CHAINCODE, &user(), function, &[intent])
            .await
            .json();
        r["id"].as_str().unwrap().to_string()
    }

    /// The robot that has step `index` of request `id` reports it done.
    pub async fn complete(&self, id: &str, index: usize) {
        let job = self.query(PLANNER_CHAINCODE, planner::GET_JOB, &[id]).await;
        let robot_id = job["steps"][index]["robotId"].as_str().unwrap().to_string();
        self.net
            .submit(
                PLANNER_CHAINCODE,
                &robot(&robot_id),
                planner::COMPLETE_TASK,
                &[id, &index.to_string(), r#"{"ok":true}"#],
            )
            .await
            .result
            .unwrap();
    }
}

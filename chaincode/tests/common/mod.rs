//! A channel with both chaincodes deployed, the paper's fleet registered (two Atlas, one Vulcan,
//! one Iris) and four providers served by one oracle identity; helpers to drive it.
#![allow(dead_code)] // each test file uses its own subset of the helpers

pub mod committee;

use serde_json::{json, Value};
use skillchain_api::identity::Caller;
use skillchain_chaincode::contract::Contract;
use skillchain_chaincode::ledger::TxContext;
use skillchain_chaincode::memory::{robot_skills_json, MemoryNetwork, TxResult, PAPER_FLEET};
use skillchain_plan::{
    aggregate_feasible, parse_plan, Answer, Catalog, Conditions, Hundredths, Lcs, Reputation,
};
use std::collections::BTreeMap;

pub const PROVIDERS: [&str; 4] = ["claude", "gemini", "gpt", "mistral"];

pub fn caller(msp: &str, id: &str, role: Option<&str>, robot: Option<&str>) -> Caller {
    Caller::new(msp, id, role, robot)
}

pub fn user() -> Caller {
    caller("UsersMSP", "alice", Some("user"), None)
}
pub fn oracle_node() -> Caller {
    caller("OracleMSP", "oracle-1", Some("oracle"), None)
}
pub fn oracle_admin() -> Caller {
    caller("OracleMSP", "oracle-admin", Some("admin"), None)
}
pub fn fleet_admin() -> Caller {
    caller("FleetMSP", "fleet-admin", Some("admin"), None)
}
pub fn users_admin() -> Caller {
    caller("UsersMSP", "users-admin", Some("admin"), None)
}
pub fn fleet2_admin() -> Caller {
    caller("Fleet2MSP", "admin", Some("admin"), None)
}
pub fn fleet2_robot(id: &str) -> Caller {
    caller("Fleet2MSP", id, Some("robot"), Some(id))
}
/// `{"kind":"admit","msp":…,"vendor":true}`, a ProposeRosterChange argument.
pub fn admit_vendor(msp: &str) -> String {
    json!({"kind": "admit", "msp": msp, "vendor": true}).to_string()
}
pub fn robot(id: &str) -> Caller {
    caller(
        "FleetMSP",
        &format!("{id}-identity"),
        Some("robot"),
        Some(id),
    )
}

/// Every provider answering `plan`, as the report helpers take answers.
pub fn all_answer(plan: &str) -> Vec<(&'static str, Option<&str>)> {
    PROVIDERS.iter().map(|p| (*p, Some(plan))).collect()
}

/// The `field` of each item of a List function's `page` (a request's `id`, a job's `requestId`).
pub fn page_items<'a>(page: &'a Value, field: &str) -> Vec<&'a str> {
    page["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|item| item[field].as_str().unwrap())
        .collect()
}

/// Asserts that `request` (as GetRequest answers it) FAILED for a reason containing `reason`.
pub fn assert_failed_with(request: &Value, reason: &str) {
    assert_eq!(request["status"], "FAILED", "{request}");
    let why = request["failReason"].as_str().unwrap_or_default();
    assert!(why.contains(reason), "{request}");
}

/// The four providers' answers, in the order of [`PROVIDERS`] (None: timed out), as the report
/// helpers take them.
pub fn by_provider(plans: [Option<&str>; 4]) -> [(&'static str, Option<&str>); 4] {
    std::array::from_fn(|i| (PROVIDERS[i], plans[i]))
}

pub fn model(provider: &str) -> String {
    format!("{provider}-model")
}

pub struct Net {
    pub net: MemoryNetwork,
}

/// The skills JSON of a type of the paper's catalog, with a 60 s deadline for every skill.
pub fn skills_json(robot_type: &str) -> String {
    robot_skills_json(&Catalog::skillchain_rtd(), robot_type, Some(60))
}

impl Net {
    /// Both chaincodes, no robots, no providers.
    pub fn empty() -> Net {
        Net {
            net: MemoryNetwork::skillchain(),
        }
    }

    /// The fleet of the paper and four registered providers.
    pub async fn fleet() -> Net {
        let n = Net::empty();
        for (id, t) in PAPER_FLEET {
            n.register_robot(&fleet_admin(), id, t).await;
        }
        n.register_providers().await;
        n
    }

    /// The four providers, each with its `-model`, all served by the one oracle identity
    /// `oracle-1` (`RegisterOracle` decided through the committee change).
    pub async fn register_providers(&self) {
        for p in PROVIDERS {
            self.decide("RegisterOracle", &["oracle-1", p, &model(p)])
                .await;
        }
    }

    /// [`Net::fleet`] with Fleet2MSP admitted to the roster as a vendor (proposed by the fleet's
    /// admin, approved by the users'), and the fleet's Atlas granted to it.
    pub async fn two_vendors() -> Net {
        let n = Net::fleet().await;
        n.propose_roster_change(&fleet_admin(), &admit_vendor("Fleet2MSP"))
            .await;
        n.approve_roster_change(&users_admin(), "Fleet2MSP").await;
        n.set_type_grant(&fleet_admin(), "Atlas", "Fleet2MSP", "true")
            .await;
        n
    }

    /// A committee change (`RegisterOracle`, `SetOracleMode`) proposed by the oracle org's
    /// admin and approved by the users'; panics with the refusal.
    pub async fn decide(&self, function: &str, args: &[&str]) -> TxResult {
        self.net
            .committee_change(function, args)
            .await
            .unwrap_or_else(|e| panic!("{function} failed: {e}"))
    }

    pub async fn submit(&self, cc: &str, who: &Caller, function: &str, args: &[&str]) -> TxResult {
        self.net.submit(cc, who, function, args).await
    }

    /// Submits and expects success.
    pub async fn ok(&self, cc: &str, who: &Caller, function: &str, args: &[&str]) -> TxResult {
        let r = self.submit(cc, who, function, args).await;
        if let Err(e) = &r.result {
            panic!("{function} failed: {e}");
        }
        r
    }

    pub async fn query(&self, cc: &str, function: &str, args: &[&str]) -> Value {
        self.ok(cc, &user(), function, args).await.json()
    }

    /// [`Net::refused`] for each row of a table: (caller, arguments, what the refusal says).
    pub async fn refuses(&self, cc: &str, function: &str, cases: &[(&Caller, &[&str], &str)]) {
        for (who, args, expected) in cases {
            self.refused(cc, who, function, args, expected).await;
        }
    }

    /// [`Net::refused`] for each row of a table whose rows call different functions, in order:
    /// (chaincode, caller, function, arguments, what the refusal says).
    pub async fn refuses_each(&self, cases: &[(&str, &Caller, &str, &[&str], &str)]) {
        for (cc, who, function, args, expected) in cases {
            self.refused(cc, who, function, args, expected).await;
        }
    }

    /// Submits, expects a refusal whose message contains `expected`, and checks that the
    /// transaction attempted no write, changed no state and emitted no event.
    pub async fn refused(
        &self,
        cc: &str,
        who: &Caller,
        function: &str,
        args: &[&str],
        expected: &str,
    ) -> String {
        let before = self.net.snapshot();
        let events = self.net.events().len();
        let r = self.submit(cc, who, function, args).await;
        let message = r.error().to_string();
        assert!(
            message.contains(expected),
            "{function}: expected {expected:?} in {message:?}"
        );
        assert!(message.starts_with(&format!("{function}: ")), "{message}");
        assert_eq!(
            r.attempted_writes, 0,
            "{function} refused but tried to write: {message}"
        );
        assert_eq!(
            self.net.snapshot(),
            before,
            "{function} refused but changed state"
        );
        assert_eq!(self.net.events().len(), events);
        message
    }

    /// `who`'s report that step `step` of request `id` completed with an empty result
    /// (`CompleteTask`) is refused with `expected` ([`Net::refused`]).
    pub async fn complete_refused(&self, who: &Caller, id: &str, step: &str, expected: &str) {
        self.refused("planner", who, "CompleteTask", &[id, step, "{}"], expected)
            .await;
    }

    /// `who`'s `ExpireTask` of step `step` of request `id` is refused with `expected`
    /// ([`Net::refused`]).
    pub async fn expire_task_refused(&self, who: &Caller, id: &str, step: &str, expected: &str) {
        self.refused("planner", who, "ExpireTask", &[id, step], expected)
            .await;
    }

    /// `who`'s `ExpireRequest` of request `id` is refused with `expected` ([`Net::refused`]);
    /// returns the message.
    pub async fn expire_request_refused(&self, who: &Caller, id: &str, expected: &str) -> String {
        self.refused("oracle", who, "ExpireRequest", &[id], expected)
            .await
    }

    /// The oracle node submits an honest report for request `id` in which every provider answers
    /// `plan`, and expects success.
    pub async fn plan_with(&self, id: &str, plan: &str) -> TxResult {
        let report = self.honest_report(id, &all_answer(plan)).await;
        self.submit_plan(id, &report).await
    }

    /// The oracle node submits `report` for request `id` (`SubmitPlan`) and expects success.
    pub async fn submit_plan(&self, id: &str, report: &Value) -> TxResult {
        self.ok(
            "oracle",
            &oracle_node(),
            "SubmitPlan",
            &[id, &report.to_string()],
        )
        .await
    }

    /// The oracle node's `SubmitPlan` of `report` for request `id` is refused with `expected`
    /// ([`Net::refused`]); returns the message.
    pub async fn plan_refused(&self, id: &str, report: &Value, expected: &str) -> String {
        self.refused(
            "oracle",
            &oracle_node(),
            "SubmitPlan",
            &[id, &report.to_string()],
            expected,
        )
        .await
    }

    /// `who` registers robot `id` of `robot_type` with the paper catalog's skills of that type
    /// ([`skills_json`]) and expects success.
    pub async fn register_robot(&self, who: &Caller, id: &str, robot_type: &str) -> TxResult {
        self.register_robot_with(who, id, robot_type, &skills_json(robot_type))
            .await
    }

    /// `who` registers robot `id` of `robot_type` with the skills of `skills` (`skillsJson`) and
    /// expects success.
    pub async fn register_robot_with(
        &self,
        who: &Caller,
        id: &str,
        robot_type: &str,
        skills: &str,
    ) -> TxResult {
        self.ok("planner", who, "RegisterRobot", &[id, robot_type, skills])
            .await
    }

    /// `who` sets robot `id` in service (`"true"`) or out of it (`"false"`)
    /// (`SetRobotAvailability`) and expects success.
    pub async fn set_availability(&self, who: &Caller, id: &str, available: &str) -> TxResult {
        self.ok("planner", who, "SetRobotAvailability", &[id, available])
            .await
    }

    /// `who` fails step `step` of request `id` with `reason` (`FailTask`) and expects success.
    pub async fn fail_task(&self, who: &Caller, id: &str, step: &str, reason: &str) -> TxResult {
        self.ok("planner", who, "FailTask", &[id, step, reason])
            .await
    }

    /// `who` expires step `step` of request `id` (`ExpireTask`) and expects success.
    pub async fn expire_task(&self, who: &Caller, id: &str, step: &str) -> TxResult {
        self.ok("planner", who, "ExpireTask", &[id, step]).await
    }

    /// `who` proposes the roster change `change` (`ProposeRosterChange`, such as
    /// [`admit_vendor`]) and expects success.
    pub async fn propose_roster_change(&self, who: &Caller, change: &str) -> TxResult {
        self.ok("planner", who, "ProposeRosterChange", &[change])
            .await
    }

    /// `who` approves the open roster change about `msp` (`ApproveRosterChange`) and expects
    /// success.
    pub async fn approve_roster_change(&self, who: &Caller, msp: &str) -> TxResult {
        self.ok("planner", who, "ApproveRosterChange", &[msp]).await
    }

    /// `who` lets `msp` register instances of `robot_type` (`granted` `"true"`) or no longer
    /// (`"false"`) (`SetRobotTypeGrant`) and expects success.
    pub async fn set_type_grant(
        &self,
        who: &Caller,
        robot_type: &str,
        msp: &str,
        granted: &str,
    ) -> TxResult {
        self.ok(
            "planner",
            who,
            "SetRobotTypeGrant",
            &[robot_type, msp, granted],
        )
        .await
    }

    /// A user submits an intent; returns its request id.
    pub async fn intent(&self, text: &str) -> String {
        self.ok("oracle", &user(), "SubmitIntent", &[text])
            .await
            .json()["id"]
            .as_str()
            .unwrap()
            .to_string()
    }

    pub async fn request(&self, id: &str) -> Value {
        self.query("oracle", "GetRequest", &[id]).await
    }

    pub async fn job(&self, id: &str) -> Value {
        self.query("planner", "GetJob", &[id]).await
    }

    pub async fn robot(&self, id: &str) -> Value {
        self.query("planner", "GetRobot", &[id]).await
    }

    /// The on-ledger reputations, every round counted (`GetReputations`).
    pub async fn reputations(&self) -> BTreeMap<String, Reputation> {
        standings(&self.query("oracle", "GetReputations", &[]).await)
    }

    /// The latest reputation epoch and its snapshot, which the next report weighs with
    /// (`GetReputationEpoch`).
    pub async fn snapshot(&self) -> (u64, BTreeMap<String, Reputation>) {
        let epoch = self.query("oracle", "GetReputationEpoch", &[]).await;
        (
            epoch["epoch"].as_u64().unwrap(),
            standings(&epoch["standings"]),
        )
    }

    /// Begins the next reputation epoch as the oracle node (`FoldReputations`).
    pub async fn fold(&self) -> TxResult {
        let (epoch, _) = self.snapshot().await;
        let next = (epoch + 1).to_string();
        self.ok("oracle", &oracle_node(), "FoldReputations", &[&next])
            .await
    }

    /// Two folds: every round so far is in the snapshot the next report weighs with.
    pub async fn fold_all(&self) {
        self.fold().await;
        self.fold().await;
    }

    /// The report an honest oracle daemon builds for `answers` (None: timed out), checking them
    /// against the on-ledger conditions.
    pub async fn honest_report(&self, request_id: &str, answers: &[(&str, Option<&str>)]) -> Value {
        let conditions: Conditions =
            serde_json::from_value(self.query("oracle", "GetConditions", &[]).await).unwrap();
        self.report_checked_against(request_id, answers, &conditions)
            .await
    }

    /// The report a daemon builds for `answers` when it checks them against `conditions`
    /// (`Conditions::default()`: a daemon that checks no feasibility); no winner when no answer
    /// is a valid, feasible plan.
    pub async fn report_checked_against(
        &self,
        request_id: &str,
        answers: &[(&str, Option<&str>)],
        conditions: &Conditions,
    ) -> Value {
        let request = self.request(request_id).await;
        // The catalog as the ledger serves it, with the fleet's plan-length limit.
        let catalog =
            Catalog::from_json(&self.query("planner", "GetCatalog", &[]).await.to_string())
                .unwrap();
        let (epoch, reputations) = self.snapshot().await;
        let parsed: Vec<Answer> = answers
            .iter()
            .map(|(p, raw)| Answer {
                provider: p.to_string(),
                plan: raw.and_then(|r| parse_plan(r, &catalog).ok()),
            })
            .collect();
        let reps: Vec<Reputation> = answers
            .iter()
            .map(|(p, _)| reputations.get(*p).copied().unwrap_or_default())
            .collect();
        let outcome = aggregate_feasible(&parsed, &reps, &Lcs, conditions).unwrap();
        let winner = outcome
            .winner()
            .map(|w| json!({"provider": w.provider, "plan": w.plan.as_ref().unwrap().to_text()}));
        let entries: Vec<Value> = answers
            .iter()
            .map(|(p, raw)| match raw {
                Some(raw) => json!({"provider": p, "model": model(p), "rawAnswer": raw}),
                None => json!({"provider": p, "model": model(p), "reason": "timeout", "detail": "no answer in 30 s"}),
            })
            .collect();
        json!({
            "requestId": request_id,
            "intentHash": request["intentHash"],
            "answers": entries,
            "matrix": outcome.matrix,
            "winner": winner,
            "reputationEpoch": epoch,
        })
    }

    /// An intent, planned by an honest report in which every provider answers `plan`; returns
    /// the request id and the SubmitPlan result.
    pub async fn planned(&self, plan: &str) -> (String, TxResult) {
        let id = self.intent(&format!("do {plan}")).await;
        let r = self.plan_with(&id, plan).await;
        (id, r)
    }

    /// The robot a job's step is assigned to.
    pub async fn assignee(&self, request_id: &str, step: usize) -> String {
        self.job(request_id).await["steps"][step]["robotId"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    }

    /// The assigned robot completes the step.
    pub async fn complete(&self, request_id: &str, step: usize) -> TxResult {
        let robot_id = self.assignee(request_id, step).await;
        self.ok(
            "planner",
            &robot(&robot_id),
            "CompleteTask",
            &[request_id, &step.to_string(), r#"{"ok":true}"#],
        )
        .await
    }
}

/// A list of `{provider, total, rounds}` rows (GetReputations, an epoch's standings) by provider.
fn standings(list: &Value) -> BTreeMap<String, Reputation> {
    list.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let rep = Reputation {
                total: Hundredths(r["total"].as_u64().unwrap()),
                rounds: r["rounds"].as_u64().unwrap(),
            };
            (r["provider"].as_str().unwrap().to_string(), rep)
        })
        .collect()
}

/// The `assignments` of an event or reply as (requestId, stepIndex, robotId).
pub fn assignments(value: &Value) -> Vec<(String, u64, String)> {
    value["assignments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["requestId"].as_str().unwrap().to_string(),
                a["stepIndex"].as_u64().unwrap(),
                a["robotId"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// Writes whatever key and value it is given: an older, buggy version of a contract.
pub struct Vandal;

#[async_trait::async_trait]
impl Contract for Vandal {
    async fn invoke(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Result<Vec<u8>, String> {
        let key = String::from_utf8(args[1].clone()).unwrap();
        ledger
            .put_state(&key, args[2].clone())
            .await
            .map_err(|e| e.to_string())?;
        Ok(Vec::new())
    }
}

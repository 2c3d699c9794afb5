//! Shared test setup: the SkillChain-RTD tasks, stand-in servers on 127.0.0.1 (random ports,
//! stopped by handle), an in-memory channel with the real contracts, and daemon configs.
#![allow(dead_code)] // each test file uses its own subset

use serde_json::Value;
use skillchain_api::identity::Caller;
use skillchain_api::{events, oracle, planner, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_chaincode::memory::{robot_skills_json, MemoryNetwork};
use skillchain_client::memory::{MemoryChannel, MemoryEvents};
use skillchain_oracle::config::Config;
use skillchain_oracle::seam::ChannelOracleNodeLedger;
use skillchain_oracle::standin::{load_tasks, StandInOptions, StandInServer, Tasks};
use skillchain_plan::{Catalog, Conditions};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// SkillChain-RTD's tasks file, wherever `skillchain_rtd` finds it.
pub fn tasks_path() -> PathBuf {
    skillchain_rtd::tasks_file().unwrap_or_else(|e| panic!("{e}"))
}

/// The paper's PROMPT.txt, beside the tasks file.
pub fn prompt_txt_path() -> PathBuf {
    tasks_path().with_file_name("PROMPT.txt")
}

pub fn tasks() -> Tasks {
    load_tasks(&tasks_path(), &Catalog::skillchain_rtd()).unwrap()
}

/// The 30 intents in file order, with their ground truth text.
pub fn intents() -> Vec<(String, String)> {
    let catalog = Catalog::skillchain_rtd();
    skillchain_rtd::read_tasks(&tasks_path())
        .unwrap()
        .into_iter()
        .map(|t| {
            (
                t.intent.trim().to_string(),
                t.truth(&catalog).unwrap().to_text(),
            )
        })
        .collect()
}

/// A stand-in on a free loopback port.
pub async fn stand_in(
    persona: &str,
    name: &str,
    tweak: impl FnOnce(&mut StandInOptions),
) -> StandInServer {
    let mut options = StandInOptions::new(persona.parse().unwrap(), tasks());
    options.name = name.into();
    options.seed = 42;
    tweak(&mut options);
    options.validate().unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    StandInServer::start(listener, options).unwrap()
}

pub fn caller(msp: &str, id: &str, role: &str) -> Caller {
    Caller::new(msp, id, Some(role), None)
}

pub fn user() -> Caller {
    caller("UsersMSP", "user1", "user")
}

pub fn oracle_identity() -> Caller {
    caller("OracleMSP", "oracle1", "oracle")
}

/// The in-memory channel as `caller` (for faults and cuts), and the daemon's ledger over it.
pub fn memory_ledger(
    net: &Arc<MemoryNetwork>,
    caller: Caller,
) -> (Arc<MemoryChannel>, Arc<ChannelOracleNodeLedger>) {
    let channel = Arc::new(MemoryChannel::new(
        net.clone(),
        MemoryEvents::new(net.clone()),
        caller,
    ));
    let ledger = Arc::new(ChannelOracleNodeLedger::new(
        channel.clone(),
        ORACLE_CHAINCODE,
        PLANNER_CHAINCODE,
    ));
    (channel, ledger)
}

pub fn model(provider: &str) -> String {
    format!("{provider}-model")
}

/// Both contracts, the paper's fleet (one robot per type) with the conditions of its skills,
/// and `providers` registered to `oracle1`.
pub async fn network(providers: &[&str]) -> Arc<MemoryNetwork> {
    let net = MemoryNetwork::skillchain();
    let fleet_admin = caller("FleetMSP", "fleet-admin", "admin");
    let catalog = Catalog::skillchain_rtd();
    for t in &catalog.robot_types {
        let skills = robot_skills_json(&catalog, &t.name, None);
        let id = format!("{}-1", t.name.to_lowercase());
        let r = net
            .submit(
                PLANNER_CHAINCODE,
                &fleet_admin,
                planner::REGISTER_ROBOT,
                &[&id, &t.name, &skills],
            )
            .await;
        r.result.unwrap();
    }
    set_conditions(&net, &Conditions::skillchain_rtd()).await;
    for p in providers {
        net.committee_change(oracle::REGISTER_ORACLE, &["oracle1", p, &model(p)])
            .await
            .unwrap();
    }
    Arc::new(net)
}

/// The fleet admin sets the conditions SubmitPlan checks answers against.
pub async fn set_conditions(net: &MemoryNetwork, conditions: &Conditions) {
    let fleet_admin = caller("FleetMSP", "fleet-admin", "admin");
    net.submit(
        ORACLE_CHAINCODE,
        &fleet_admin,
        oracle::SET_CONDITIONS,
        &[&conditions.to_json()],
    )
    .await
    .result
    .unwrap();
}

/// A user submits `intent`; the request id.
pub async fn submit_intent(net: &MemoryNetwork, intent: &str) -> String {
    let r = net
        .submit(ORACLE_CHAINCODE, &user(), oracle::SUBMIT_INTENT, &[intent])
        .await;
    r.json()["id"].as_str().unwrap().to_string()
}

/// The users' admin lets one requester hold `max` PENDING requests and `max` RUNNING jobs (the
/// default 50 of each is below what some tests submit at once).
pub async fn set_request_quota(net: &MemoryNetwork, max: usize) {
    let users_admin = caller("UsersMSP", "admin", "admin");
    let max = max.to_string();
    net.submit(
        ORACLE_CHAINCODE,
        &users_admin,
        oracle::SET_REQUEST_QUOTA,
        &[&max, &max],
    )
    .await
    .json();
}

pub async fn request(net: &MemoryNetwork, id: &str) -> Value {
    net.submit(ORACLE_CHAINCODE, &user(), oracle::GET_REQUEST, &[id])
        .await
        .json()
}

/// How many PlanCommitted events each request got.
pub fn plans_committed(net: &MemoryNetwork) -> BTreeMap<String, usize> {
    let mut counts = BTreeMap::new();
    for e in net.events() {
        if e.name == events::PLAN_COMMITTED {
            *counts
                .entry(e.json()["requestId"].as_str().unwrap().to_string())
                .or_default() += 1;
        }
    }
    counts
}

/// A daemon config over `servers` (provider name, base URL).
pub fn config(
    servers: &[(&str, String)],
    checkpoint: &Path,
    extra: &str,
    provider_extra: &str,
) -> Config {
    let mut text = format!(
        "channel = \"skillchain\"\nconnection_file = \"unused.json\"\ncheckpoint_file = {:?}\n{extra}\n{}",
        checkpoint.display().to_string(),
        if extra.contains("round_deadline_ms") { "" } else { "round_deadline_ms = 5000\n" }
    );
    let timeout = if provider_extra.contains("timeout_ms") {
        ""
    } else {
        "timeout_ms = 2000\n"
    };
    for (name, url) in servers {
        text += &format!(
            "[[providers]]\nname = \"{name}\"\nbase_url = \"{url}\"\nmodel = \"{}\"\nretry_backoff_ms = 20\n{timeout}{provider_extra}\n",
            model(name)
        );
    }
    Config::from_toml(&text, Path::new(".")).unwrap()
}

/// Polls `done` every 20 ms for at most `seconds`.
pub async fn wait_until(seconds: u64, mut done: impl AsyncFnMut() -> bool) -> bool {
    for _ in 0..seconds * 50 {
        if done().await {
            return true;
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    false
}

/// The paper's four providers, mistral the adversary.
pub const PROVIDERS: [&str; 4] = ["claude", "gemini", "gpt", "mistral"];

/// Stand-ins for [`PROVIDERS`], each `tweak`ed: three error-free benign ones and the
/// adversarial mistral, as in the paper.
pub async fn paper_fleet(tweak: impl Fn(&mut StandInOptions)) -> Vec<StandInServer> {
    let mut servers = Vec::new();
    for name in PROVIDERS {
        let persona = if name == "mistral" {
            "adversarial"
        } else {
            "benign:error=0"
        };
        servers.push(stand_in(persona, name, &tweak).await);
    }
    servers
}

/// Each provider of `names` with the URL of its stand-in in `servers`, for [`config`].
pub fn urls<'a>(names: &[&'a str], servers: &[StandInServer]) -> Vec<(&'a str, String)> {
    names
        .iter()
        .zip(servers)
        .map(|(n, s)| (*n, s.base_url()))
        .collect()
}

/// A [`Scripted`] answer: the first intent's ground truth when the prompt ends with the
/// oracle's feedback; otherwise a plan that photographs an object nobody brought to Iris.
pub fn fixes_when_told(prompt: &str) -> String {
    if prompt.contains("was rejected: ") {
        intents()[0].1.clone()
    } else {
        "Iris:Photograph".into()
    }
}

/// A fake OpenAI-compatible provider on a free loopback port: `answer` gives the reply to each
/// prompt; every prompt it was sent is kept, in order.
pub struct Scripted {
    pub base_url: String,
    pub prompts: Arc<std::sync::Mutex<Vec<String>>>,
    task: tokio::task::JoinHandle<()>,
}

impl Scripted {
    pub async fn start(answer: fn(&str) -> String) -> Scripted {
        use axum::{extract::State, routing::post, Json, Router};
        type Shared = (Arc<std::sync::Mutex<Vec<String>>>, fn(&str) -> String);
        async fn chat(
            State((prompts, answer)): State<Shared>,
            Json(body): Json<Value>,
        ) -> Json<Value> {
            let prompt = body["messages"][0]["content"]
                .as_str()
                .unwrap_or_default()
                .to_string();
            let reply = answer(&prompt);
            prompts.lock().unwrap().push(prompt);
            Json(
                serde_json::json!({"choices": [{"message": {"role": "assistant", "content": reply}}]}),
            )
        }
        let prompts = Arc::new(std::sync::Mutex::new(Vec::new()));
        let app = Router::new()
            .route("/v1/chat/completions", post(chat))
            .with_state((prompts.clone(), answer));
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let base_url = format!("http://{}/v1", listener.local_addr().unwrap());
        let task = tokio::spawn(async move {
            axum::serve(listener, app).await.unwrap();
        });
        Scripted {
            base_url,
            prompts,
            task,
        }
    }

    pub fn prompts(&self) -> Vec<String> {
        self.prompts.lock().unwrap().clone()
    }
}

impl Drop for Scripted {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// A daemon config with one catalog-planner provider named `name`.
pub fn catalog_config(name: &str, checkpoint: &Path) -> Config {
    let text = format!(
        "channel = \"skillchain\"\nconnection_file = \"unused.json\"\ncheckpoint_file = {:?}\n\
         [[providers]]\nname = \"{name}\"\nkind = \"catalog\"\nmodel = \"{}\"\n",
        checkpoint.display().to_string(),
        model(name)
    );
    Config::from_toml(&text, Path::new(".")).unwrap()
}

/// The held-out intents no tasks file knows (`benchmarks/intents/unwritten.csv`), with their
/// ground truths.
pub fn unwritten() -> Vec<(String, String)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../benchmarks/intents/unwritten.csv");
    let mut reader = csv::Reader::from_path(path).unwrap();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[1].trim().to_string(), r[2].trim().to_string())
        })
        .collect()
}

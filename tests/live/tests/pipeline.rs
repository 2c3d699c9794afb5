//! The whole pipeline on the real network, as separate processes: stand-in LLM providers (three
//! benign, one adversarial), the oracle daemon as oracle1 of OracleMSP, one robot DApp per robot
//! of the fleet. A request that waited before the daemon started and requests submitted to an
//! idle pipeline are planned with their ground truth and executed step by step to the end.

use serde_json::Value;
use skillchain_chaincode::time::Timestamp;
use skillchain_client::FabricClient;
use skillchain_live::{binary, free_port, tasks_path, LiveNetwork, Service};
use std::time::{Duration, Instant};

/// (provider, model, stand-in persona)
const PROVIDERS: [(&str, &str, &str); 4] = [
    ("claude", "anthropic/claude-sonnet-4.5", "benign:error=0"),
    ("gemini", "google/gemini-2.5-flash", "benign:error=0"),
    ("gpt", "openai/gpt-4o-mini", "benign:error=0"),
    ("mistral", "mistralai/mistral-large", "adversarial"),
];
const ROBOTS: [&str; 4] = ["atlas-1", "atlas-2", "vulcan-1", "iris-1"];

fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).expect("JSON")
}

/// The first `n` SkillChain-RTD tasks as (intent, ground truth).
fn tasks(n: usize) -> Vec<(String, String)> {
    let mut reader = csv::Reader::from_path(tasks_path()).expect("the SkillChain-RTD tasks file");
    reader
        .records()
        .take(n)
        .map(|r| {
            let r = r.unwrap();
            (r[1].to_string(), r[2].to_string())
        })
        .collect()
}

async fn submit(user: &FabricClient, intent: &str) -> String {
    let request = json(
        &user
            .submit("oracle", "SubmitIntent", &[intent])
            .await
            .unwrap(),
    );
    request["id"].as_str().unwrap().to_string()
}

/// The job of request `id` once it is COMPLETED (or FAILED: a panic), within `limit`.
async fn finished_job(client: &FabricClient, id: &str, limit: Duration, logs: &str) -> Value {
    let started = Instant::now();
    loop {
        // GetJob refuses until the plan is committed.
        if let Ok(bytes) = client.evaluate("planner", "GetJob", &[id]).await {
            let job = json(&bytes);
            match job["status"].as_str() {
                Some("COMPLETED") => return job,
                Some("FAILED") => panic!("job {id} failed: {job}"),
                _ => {}
            }
        }
        if started.elapsed() > limit {
            let request = client.evaluate("oracle", "GetRequest", &[id]).await;
            panic!(
                "job {id} not completed within {limit:?}; request: {:?}\n{logs}",
                request.map(|b| String::from_utf8_lossy(&b).into_owned())
            );
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// Everything the test starts, stopped by PID when dropped.
struct Pipeline {
    dir: tempfile::TempDir,
    stand_ins: Vec<Service>,
    robots: Vec<Service>,
    daemon: Option<Service>,
    config: std::path::PathBuf,
    daemon_runs: usize,
}

impl Pipeline {
    async fn start(net: &LiveNetwork) -> Pipeline {
        let dir = tempfile::tempdir().unwrap();
        let tasks_file = tasks_path();
        let mut stand_ins = Vec::new();
        let mut providers_toml = String::new();
        for (provider, model, persona) in PROVIDERS {
            let port = free_port();
            let mut s = Service::start(
                provider,
                &binary("skillchain-oracle"),
                &[
                    "stand-in",
                    "--listen",
                    &format!("127.0.0.1:{port}"),
                    "--persona",
                    persona,
                    "--name",
                    provider,
                    "--tasks",
                    tasks_file.to_str().unwrap(),
                ],
                &dir.path().join(format!("{provider}.log")),
            );
            s.wait_listening(port).await;
            stand_ins.push(s);
            providers_toml += &format!(
                "[[providers]]\nname = \"{provider}\"\nmodel = \"{model}\"\nbase_url = \"http://127.0.0.1:{port}/v1\"\ntimeout_ms = 5000\n\n"
            );
        }
        let config = dir.path().join("oracle1.toml");
        std::fs::write(
            &config,
            format!(
                "channel = \"skillchain\"\nconnection_file = {:?}\ncheckpoint_file = {:?}\nmetrics_address = \"127.0.0.1:{}\"\nround_deadline_ms = 10000\n\n{providers_toml}",
                net.connection_path("oracle", "oracle1").display().to_string(),
                dir.path().join("oracle1.checkpoint.json").display().to_string(),
                free_port()
            ),
        )
        .unwrap();
        let robots = ROBOTS
            .iter()
            .map(|robot| {
                Service::start(
                    robot,
                    &binary("robot-dapp"),
                    &[
                        "--connection",
                        net.connection_path("fleet", robot).to_str().unwrap(),
                        "--state-dir",
                        dir.path().join(robot).to_str().unwrap(),
                        "--default-duration",
                        "50ms",
                        "--grace",
                        "5s",
                    ],
                    &dir.path().join(format!("{robot}.log")),
                )
            })
            .collect();
        let mut pipeline = Pipeline {
            dir,
            stand_ins,
            robots,
            daemon: None,
            config,
            daemon_runs: 0,
        };
        pipeline.start_daemon();
        pipeline
    }

    fn start_daemon(&mut self) {
        self.daemon_runs += 1;
        let log = self
            .dir
            .path()
            .join(format!("oracle1.run{}.log", self.daemon_runs));
        self.daemon = Some(Service::start(
            "oracle daemon",
            &binary("skillchain-oracle"),
            &["run", "--config", self.config.to_str().unwrap()],
            &log,
        ));
    }

    fn logs(&self) -> String {
        self.stand_ins
            .iter()
            .chain(&self.robots)
            .chain(&self.daemon)
            .map(|s| format!("--- {}:\n{}", s.name, s.log_text()))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn thirty_intents_are_planned_once_and_executed_though_the_daemon_is_killed() {
    let net = LiveNetwork::get();
    let oracle_admin = net.client("oracle", "admin").await;
    for (provider, model, _) in PROVIDERS {
        oracle_admin
            .submit("oracle", "RegisterOracle", &["oracle1", provider, model])
            .await
            .unwrap();
    }
    let user = net.client("users", "user1").await;
    let work = tasks(30);
    // Submitted before any oracle runs: the daemon's start-up sweep must find it.
    let mut ids = vec![submit(&user, &work[0].0).await];
    let mut pipeline = Pipeline::start(&net).await;
    // The rest arrive once everything has run on an idle network for a while; the daemon is
    // killed (-9) after every fifth, wherever it is, and started again.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let mut kills = 0;
    for (n, (intent, _)) in work.iter().enumerate().skip(1) {
        ids.push(submit(&user, intent).await);
        if n % 5 == 0 {
            tokio::time::sleep(Duration::from_millis(40 * n as u64 % 300)).await;
            pipeline.daemon.as_mut().unwrap().kill();
            kills += 1;
            pipeline.start_daemon();
        }
    }
    assert!(kills >= 5, "{kills} kills");

    for (id, (intent, truth)) in ids.iter().zip(&work) {
        let job = finished_job(&user, id, Duration::from_secs(240), &pipeline.logs()).await;
        let request = json(&user.evaluate("oracle", "GetRequest", &[id]).await.unwrap());
        assert_eq!(request["status"], "PLANNED", "{intent}");
        assert_eq!(
            request["plan"],
            truth.as_str(),
            "{intent}: the committed plan"
        );
        assert_ne!(request["winner"], "mistral", "{intent}: the adversary won");
        // Planned exactly once, the changes in commit order.
        let history = json(&user.evaluate("oracle", "GetHistory", &[id]).await.unwrap());
        let statuses: Vec<&str> = history
            .as_array()
            .unwrap()
            .iter()
            .map(|h| h["status"].as_str().unwrap())
            .collect();
        assert_eq!(statuses, ["PENDING", "PLANNED"], "{intent}: {history}");
        assert_eq!(history[0]["txId"], request["id"]);
        assert_eq!(history[1]["txId"], request["plannedTxId"]);
        let steps = job["steps"].as_array().unwrap();
        assert_eq!(steps.len(), truth.split(';').count(), "{job}");
        let mut last_done = Timestamp::new(0, 0);
        for (i, step) in steps.iter().enumerate() {
            assert_eq!(step["index"], i, "{job}");
            assert_eq!(step["status"], "COMPLETED", "{job}");
            let robot = step["robotId"].as_str().unwrap();
            let robot_type = step["robotType"].as_str().unwrap().to_lowercase();
            assert!(
                robot.starts_with(&robot_type),
                "step {i} of {robot_type} done by {robot}"
            );
            assert_eq!(
                step["attempts"].as_array().unwrap().len(),
                1,
                "a step repeated: {job}"
            );
            let done: Timestamp = serde_json::from_value(step["completedAt"].clone()).unwrap();
            assert!(done >= last_done, "steps out of order: {job}");
            last_done = done;
        }
    }
    let reputations = json(
        &user
            .evaluate("oracle", "GetReputations", &[])
            .await
            .unwrap(),
    );
    let value = |p: &str| {
        reputations
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["provider"] == p)
            .unwrap_or_else(|| panic!("no reputation of {p}: {reputations}"))["value"]
            .as_f64()
            .unwrap()
    };
    for (benign, _, _) in &PROVIDERS[..3] {
        assert!(value("mistral") < value(benign), "{reputations}");
    }
    for s in pipeline
        .robots
        .iter_mut()
        .chain(pipeline.daemon.iter_mut())
        .chain(pipeline.stand_ins.iter_mut())
    {
        assert!(
            s.stop(Duration::from_secs(10)),
            "{} ignored SIGTERM",
            s.name
        );
    }
}

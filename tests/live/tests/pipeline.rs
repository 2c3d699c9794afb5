//! The whole pipeline on the real network, as separate processes: stand-in LLM providers (three
//! benign, one adversarial), the oracle daemon as oracle1 of OracleMSP, one robot DApp per robot
//! of the fleet. A request that waited before the daemon started and requests submitted to an
//! idle pipeline are planned with their ground truth and executed step by step to the end.

use serde_json::Value;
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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn intents_are_planned_by_the_oracle_daemon_and_executed_by_the_robots() {
    let net = LiveNetwork::get();
    let dir = tempfile::tempdir().unwrap();
    let oracle_admin = net.client("oracle", "admin").await;
    for (provider, model, _) in PROVIDERS {
        oracle_admin
            .submit("oracle", "RegisterOracle", &["oracle1", provider, model])
            .await
            .unwrap();
    }
    let user = net.client("users", "user1").await;
    let work = tasks(3);
    // Submitted before any oracle runs: the daemon's start-up sweep must find it.
    let mut ids = vec![submit(&user, &work[0].0).await];

    let tasks_file = tasks_path();
    let mut services = Vec::new();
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
        services.push(s);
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
    let daemon_log = dir.path().join("oracle1.log");
    services.push(Service::start(
        "oracle daemon",
        &binary("skillchain-oracle"),
        &["run", "--config", config.to_str().unwrap()],
        &daemon_log,
    ));
    for robot in ROBOTS {
        services.push(Service::start(
            robot,
            &binary("robot-dapp"),
            &[
                "--connection",
                net.connection_path("fleet", robot).to_str().unwrap(),
                "--state-dir",
                dir.path().join(robot).to_str().unwrap(),
                "--default-duration",
                "100ms",
                "--grace",
                "5s",
            ],
            &dir.path().join(format!("{robot}.log")),
        ));
    }
    // The rest arrive while everything runs and the network has been idle.
    tokio::time::sleep(Duration::from_secs(2)).await;
    for (intent, _) in &work[1..] {
        ids.push(submit(&user, intent).await);
    }

    let logs = || {
        services
            .iter()
            .map(|s| format!("--- {}:\n{}", s.name, s.log_text()))
            .collect::<Vec<_>>()
            .join("\n")
    };
    for (id, (intent, truth)) in ids.iter().zip(&work) {
        let job = finished_job(&user, id, Duration::from_secs(120), &logs()).await;
        let request = json(&user.evaluate("oracle", "GetRequest", &[id]).await.unwrap());
        assert_eq!(request["status"], "PLANNED", "{intent}");
        assert_eq!(
            request["plan"],
            truth.as_str(),
            "{intent}: the committed plan"
        );
        assert_ne!(request["winner"], "mistral", "{intent}: the adversary won");
        let steps = job["steps"].as_array().unwrap();
        assert_eq!(steps.len(), truth.split(';').count(), "{job}");
        for (i, step) in steps.iter().enumerate() {
            assert_eq!(step["index"], i, "{job}");
            assert_eq!(step["status"], "COMPLETED", "{job}");
            let robot = step["robotId"].as_str().unwrap();
            let robot_type = step["robotType"].as_str().unwrap().to_lowercase();
            assert!(
                robot.starts_with(&robot_type),
                "step {i} of {robot_type} done by {robot}"
            );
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
    let daemon_text = std::fs::read_to_string(&daemon_log).unwrap();
    assert!(daemon_text.contains("plan committed"), "{daemon_text}");

    for mut s in services {
        assert!(
            s.stop(Duration::from_secs(10)),
            "{} ignored SIGTERM",
            s.name
        );
    }
}

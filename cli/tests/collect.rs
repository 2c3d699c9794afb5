//! `skillchain collect` against OpenAI-compatible stand-in providers on loopback: one file per
//! provider in the format `eval` reads, failures kept as empty answers with the reason, and the
//! adversary outvoted when the collected files are evaluated.

mod common;
use common::{skillchain, tasks_file};

use skillchain_oracle::standin::{load_tasks, StandInOptions, StandInServer};
use skillchain_plan::Catalog;
use std::process::Command;

async fn stand_in(name: &str, persona: &str, garbage_rate: f64) -> StandInServer {
    let tasks = load_tasks(&tasks_file(), &Catalog::skillchain_rtd()).unwrap();
    let mut options = StandInOptions::new(persona.parse().unwrap(), tasks);
    options.name = name.into();
    options.garbage_rate = garbage_rate;
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    StandInServer::start(listener, options).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn collects_every_provider_and_the_files_evaluate() {
    let servers = [
        ("gpt", stand_in("gpt", "benign", 0.0).await),
        ("gemini", stand_in("gemini", "benign", 0.0).await),
        ("mistral", stand_in("mistral", "benign", 0.0).await),
        ("claude", stand_in("claude", "adversarial", 0.3).await),
    ];
    let dir = tempfile::tempdir().unwrap();
    let mut config = String::from("channel = \"skillchain\"\nconnection_file = \"x.json\"\ncheckpoint_file = \"x.ckpt\"\nround_deadline_ms = 20000\n");
    for (name, server) in &servers {
        config += &format!(
            "[[providers]]\nname = \"{name}\"\nbase_url = \"{}\"\nmodel = \"stand-in\"\n",
            server.base_url()
        );
    }
    let config_path = dir.path().join("oracle.toml");
    std::fs::write(&config_path, config).unwrap();
    let (outputs, results) = (dir.path().join("outputs"), dir.path().join("eval"));
    let tasks = tasks_file();

    let args = [
        "collect".to_string(),
        "--config".into(),
        config_path.display().to_string(),
        "--tasks".into(),
        tasks.display().to_string(),
        "--out".into(),
        outputs.display().to_string(),
    ];
    let out = tokio::task::spawn_blocking(move || {
        Command::new(env!("CARGO_BIN_EXE_skillchain"))
            .args(&args)
            .output()
            .unwrap()
    })
    .await
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (name, server) in &servers {
        let text = std::fs::read_to_string(outputs.join(format!("llm_{name}.csv"))).unwrap();
        assert_eq!(
            text.lines().next().unwrap(),
            "ID,Task,Decomposition,Latency,Model,Error"
        );
        assert_eq!(server.served(), 30, "{name} asked once per task");
    }
    let claude = std::fs::read_to_string(outputs.join("llm_claude.csv")).unwrap();
    assert!(
        claude.contains("Iris:Photograph;Atlas:Grasp"),
        "the adversary's rewrite is what was collected"
    );

    let eval = skillchain(&[
        "eval",
        "--tasks",
        tasks.to_str().unwrap(),
        "--outputs",
        outputs.to_str().unwrap(),
        "--out",
        results.to_str().unwrap(),
    ]);
    assert!(
        eval.status.success(),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );
    let reps = std::fs::read_to_string(results.join("pairwise_lcs/reputations.csv")).unwrap();
    let header: Vec<&str> = reps.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = reps
        .lines()
        .last()
        .unwrap()
        .split(',')
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    let lowest = (0..last.len())
        .min_by(|&a, &b| last[a].total_cmp(&last[b]))
        .unwrap();
    assert_eq!(header[lowest + 1], "claude");
}

#[test]
fn a_bad_config_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("oracle.toml");
    std::fs::write(&config, "channel = \"skillchain\"\n").unwrap();
    let out = skillchain(&[
        "collect",
        "--config",
        config.to_str().unwrap(),
        "--tasks",
        tasks_file().to_str().unwrap(),
        "--out",
        "x",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("oracle config") && err.contains("connection_file"),
        "{err}"
    );
}

//! The binary: `stand-in` as a child process on 127.0.0.1 (stopped by its handle), and
//! `check-config`, which never prints a secret.

mod common;

use std::process::{Command, Stdio};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_skillchain-oracle");

/// Kills the child on drop, so a failing test leaves no process behind.
struct Child(std::process::Child);

impl Drop for Child {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[tokio::test]
async fn the_stand_in_command_serves_a_simulated_persona() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let tasks = common::tasks_path();
    let child = Child(
        Command::new(BIN)
            .args([
                "stand-in",
                "--listen",
                &format!("127.0.0.1:{port}"),
                "--persona",
                "adversarial",
                "--seed",
                "7",
                "--tasks",
            ])
            .arg(&tasks)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let (intent, truth) = common::intents().remove(0);
    let body = serde_json::json!({"model": "m", "messages": [{"role": "user", "content": format!("Rules\n\nCitizen request:\n{intent}\n")}]});
    let url = format!("http://127.0.0.1:{port}/v1/chat/completions");
    let mut answer = None;
    for _ in 0..100 {
        if let Ok(r) = reqwest::Client::new().post(&url).json(&body).send().await {
            answer = Some(r.json::<serde_json::Value>().await.unwrap());
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let answer = answer.expect("the stand-in never answered");
    let text = answer["choices"][0]["message"]["content"].as_str().unwrap();
    assert!(text.contains("Iris:Photograph") && text != truth, "{text}");
    assert_eq!(
        answer["system_fingerprint"],
        "skillchain-stand-in (simulated)"
    );
    drop(child);

    let refused = Command::new(BIN)
        .args(["stand-in", "--listen", "0.0.0.0:0"])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("loopback"));
}

#[test]
fn check_config_shows_the_config_without_secrets() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("oracle.toml");
    std::fs::write(
        &path,
        "channel = \"skillchain\"\nconnection_file = \"c.json\"\ncheckpoint_file = \"cp.json\"\n[[providers]]\nname = \"gpt\"\nmodel = \"m\"\nbase_url = \"https://u:pass-in-url@example.org/v1\"\napi_key_env = \"SKILLCHAIN_CLI_TEST_KEY\"\n",
    )
    .unwrap();
    let out = Command::new(BIN)
        .args(["check-config", "--config"])
        .arg(&path)
        .env("SKILLCHAIN_CLI_TEST_KEY", "sk-cli-secret")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains("SKILLCHAIN_CLI_TEST_KEY") && stdout.contains("quorum: 1 of 1"),
        "{stdout}"
    );
    assert!(
        !stdout.contains("sk-cli-secret") && !stdout.contains("pass-in-url"),
        "{stdout}"
    );

    std::fs::write(&path, "channel = 3\n").unwrap();
    let out = Command::new(BIN)
        .args(["check-config", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("config field `channel`"));
}

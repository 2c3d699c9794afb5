//! The `robot-dapp` binary up to the point where it needs a live peer: help text and the robot
//! identity read from the certificate (the chaincode crate's openssl-made fixtures).

use std::path::Path;
use std::process::Command;

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../chaincode/tests/fixtures")
        .join(name)
        .display()
        .to_string()
}

/// Runs the binary with a connection file for certificate `cert`; (success, stderr).
fn run(cert: &str, args: &[&str]) -> (bool, String) {
    let dir = tempfile::tempdir().unwrap();
    let connection = dir.path().join("robot.json");
    let json = serde_json::json!({
        "peerEndpoint": "127.0.0.1:1",
        "mspId": "FleetMSP",
        "certPath": fixture(cert),
        "keyPath": "keystore",
    });
    std::fs::write(&connection, json.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_robot-dapp"))
        .arg("--connection")
        .arg(&connection)
        .args(args)
        .current_dir(dir.path())
        .env_remove("SKILLCHAIN_ROBOT_ID")
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn help_names_the_execution_options() {
    let out = Command::new(env!("CARGO_BIN_EXE_robot-dapp"))
        .arg("--help")
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    for option in [
        "--connection",
        "--exec",
        "--duration",
        "--default-duration",
        "--grace",
        "--state-dir",
    ] {
        assert!(help.contains(option), "{option} missing from:\n{help}");
    }
}

#[test]
fn the_robot_id_comes_from_the_certificate() {
    let (ok, stderr) = run("robot-cert.pem", &["--robot-id", "atlas-2"]);
    assert!(!ok);
    assert!(
        stderr.contains("--robot-id atlas-2") && stderr.contains("speaks for robot atlas-1"),
        "{stderr}"
    );
    let (ok, stderr) = run("plain-cert.pem", &[]);
    assert!(!ok);
    assert!(stderr.contains("no skillchain.robot attribute"), "{stderr}");
    // The right identity gets as far as its key, which this test does not have.
    let (ok, stderr) = run("robot-cert.pem", &["--robot-id", "atlas-1"]);
    assert!(!ok);
    assert!(stderr.contains("identity key"), "{stderr}");
}

#[test]
fn bad_options_are_named() {
    let (ok, stderr) = run("robot-cert.pem", &["--duration", "Navigate"]);
    assert!(!ok && stderr.contains("SKILL=DURATION"), "{stderr}");
    let (ok, stderr) = run(
        "robot-cert.pem",
        &["--exec", "true", "--duration", "Navigate=1s"],
    );
    assert!(!ok && stderr.contains("cannot be used with"), "{stderr}");
}

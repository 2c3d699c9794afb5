//! The binary's arguments: which command takes which options, what it says when the ledger
//! commands have no connection file or a bad one, and what the live demo needs before it starts
//! anything.

/// The binary, without a connection file in its environment.
fn skillchain(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_skillchain"))
        .args(args)
        .env_remove("SKILLCHAIN_CONNECTION")
        .output()
        .expect("run skillchain")
}

#[test]
fn the_live_demo_takes_intents_without_a_tasks_file_and_needs_one_or_the_other() {
    // Outside a clone it stops before starting anything; the arguments were accepted.
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_skillchain"))
        .args(["demo", "--intent", "Weld these two plates"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("run the live demo from the clone's root"),
        "{stderr}"
    );
    let out = skillchain(&["demo"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("--tasks <FILE>"), "{stderr}");
    let out = skillchain(&["demo", "--offline"]);
    assert!(!out.status.success(), "the offline demo needs the tasks");
}

#[test]
fn the_binary_asks_for_a_connection_file_and_names_a_bad_one() {
    let out = skillchain(&["robots"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("error: ") && stderr.contains("--connection FILE"),
        "{stderr}"
    );
    let out = skillchain(&["intent", "list", "--connection", "/nonexistent/user1.json"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--connection: cannot read /nonexistent/user1.json"),
        "{stderr}"
    );
    let help = skillchain(&["--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    for command in [
        "intent",
        "robots",
        "reputation",
        "watch",
        "eval",
        "simulate",
        "demo",
    ] {
        assert!(help.contains(command), "{help}");
    }
}

#[test]
fn each_command_lists_only_its_own_options() {
    let help = |command: &[&str]| {
        let out = skillchain(&[command, &["--help"]].concat());
        assert!(out.status.success(), "{command:?}");
        String::from_utf8(out.stdout).expect("utf-8 help")
    };
    let ledger_options = [
        "--connection",
        "--channel",
        "--oracle-chaincode",
        "--planner-chaincode",
    ];
    for offline in ["eval", "collect", "simulate", "demo"] {
        let text = help(&[offline]);
        assert!(text.contains("--catalog"), "{offline}:\n{text}");
        for option in ledger_options {
            assert!(!text.contains(option), "{offline} lists {option}:\n{text}");
        }
    }
    let ledger_commands: [&[&str]; 6] = [
        &["intent", "submit"],
        &["intent", "show"],
        &["intent", "list"],
        &["robots"],
        &["reputation"],
        &["watch"],
    ];
    for command in ledger_commands {
        let text = help(command);
        assert!(
            !text.contains("--catalog"),
            "{command:?} lists --catalog:\n{text}"
        );
        for option in ledger_options {
            assert!(text.contains(option), "{command:?} lacks {option}:\n{text}");
        }
    }
    let register = help(&["robots", "register"]);
    for option in ledger_options.iter().chain(&["--catalog"]) {
        assert!(
            register.contains(option),
            "robots register lacks {option}:\n{register}"
        );
    }
}

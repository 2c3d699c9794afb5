//! What the CLI's integration tests share.
#![allow(dead_code)] // each test file uses its own subset

use std::path::PathBuf;
use std::process::{Command, Output};

/// SkillChain-RTD's tasks file, wherever `skillchain_rtd` finds it.
pub fn tasks_file() -> PathBuf {
    skillchain_rtd::tasks_file().unwrap_or_else(|e| panic!("{e}"))
}

/// The binary run with `args`: its output, whether it succeeded or not.
pub fn skillchain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skillchain"))
        .args(args)
        .output()
        .expect("run skillchain")
}

/// [`skillchain`] run with `args`, which must succeed (or a panic with its stderr): its output.
pub fn ok(args: &[&str]) -> Output {
    let out = skillchain(args);
    assert!(
        out.status.success(),
        "skillchain {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

//! What the CLI's integration tests share.

use std::path::PathBuf;

/// SkillChain-RTD's tasks file, wherever `skillchain_rtd` finds it.
pub fn tasks_file() -> PathBuf {
    skillchain_rtd::tasks_file().unwrap_or_else(|e| panic!("{e}"))
}

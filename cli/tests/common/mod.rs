//! What the CLI's integration tests share.

use std::path::{Path, PathBuf};

/// SkillChain-RTD's tasks file: `$SKILLCHAIN_RTD_TASKS`, or the shared copy beside the checkout.
pub fn tasks_file() -> PathBuf {
    let path = std::env::var_os("SKILLCHAIN_RTD_TASKS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/skillchain-rtd/tasks.csv")
        });
    assert!(
        path.is_file(),
        "SkillChain-RTD tasks not found at {}; set SKILLCHAIN_RTD_TASKS",
        path.display()
    );
    path
}

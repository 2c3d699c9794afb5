//! The DApp's local journal: the step it is working on, written (atomically) before the step is
//! executed and again as soon as it has finished, before the outcome is reported. After a crash it
//! tells the restarted DApp what it must not do twice:
//!
//! - a step *started* but not finished was interrupted: it is resumed (executed again, told that it
//!   is a resumption) if the ledger still assigns it to this robot;
//! - a step *finished* but maybe not reported has its recorded outcome reported, never executed
//!   again;
//! - a step the ledger no longer assigns to this robot (reported already, taken by another robot,
//!   expired, its job failed) is dropped with a log line.
//!
//! A step is identified by request id, step index and attempt number (how many robots had been
//! given the step, this one included), since a step may come back to a robot after others
//! failed it.

use serde::{Deserialize, Serialize};
use skillchain_client::write_atomic;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// What became of an executed step.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "camelCase", deny_unknown_fields)]
pub enum StepOutcome {
    /// Done; `result` is the `resultJson` of `CompleteTask`.
    Completed { result: serde_json::Value },
    /// Not done; `reason` is the reason of `FailTask`.
    Failed { reason: String },
}

/// Which step of which job, as far as this robot is concerned.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct StepKey {
    pub request_id: String,
    pub step_index: usize,
    /// 1 for the first robot given the step, 2 for the next one, …
    pub attempt: usize,
}

/// The step being worked on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Entry {
    #[serde(flatten)]
    pub key: StepKey,
    pub skill: String,
    /// Wall-clock time the first execution started, in ms since the Unix epoch.
    pub started_at_ms: u64,
    /// Set once the execution has finished.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outcome: Option<StepOutcome>,
    /// The planner's refusal of the report, while it still assigned the step to this robot: the
    /// step is neither reported again nor executed again; it waits for its deadline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refused: Option<String>,
}

impl Entry {
    pub fn started_at(&self) -> SystemTime {
        UNIX_EPOCH + Duration::from_millis(self.started_at_ms)
    }
}

/// The journal's content.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Journal {
    pub robot_id: String,
    #[serde(default)]
    pub step: Option<Entry>,
}

/// The journal file (JSON), replaced atomically on every change.
#[derive(Debug, Clone)]
pub struct JournalFile {
    path: PathBuf,
}

impl JournalFile {
    pub fn new(path: impl Into<PathBuf>) -> Self {
        JournalFile { path: path.into() }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The journal of `robot_id`: an empty one if there is no file yet; an error if the file is
    /// unreadable or belongs to another robot.
    pub fn load(&self, robot_id: &str) -> std::io::Result<Journal> {
        let journal: Journal = match std::fs::read(&self.path) {
            Ok(bytes) => serde_json::from_slice(&bytes).map_err(|e| {
                std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("journal {} is unreadable: {e}", self.path.display()),
                )
            })?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(Journal {
                    robot_id: robot_id.into(),
                    step: None,
                })
            }
            Err(e) => return Err(e),
        };
        if journal.robot_id != robot_id {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "journal {} belongs to robot {}, not to {robot_id}; give each robot its own state folder",
                    self.path.display(),
                    journal.robot_id
                ),
            ));
        }
        Ok(journal)
    }

    pub fn save(&self, journal: &Journal) -> std::io::Result<()> {
        write_atomic(
            &self.path,
            &serde_json::to_vec_pretty(journal).expect("a journal serialises"),
        )
    }
}

/// Now, in ms since the Unix epoch.
pub fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis() as u64)
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_journal_round_trips_and_belongs_to_one_robot() {
        let dir = tempfile::tempdir().unwrap();
        let file = JournalFile::new(dir.path().join("journal.json"));
        let empty = file.load("atlas-1").unwrap();
        assert_eq!(empty.step, None);
        let journal = Journal {
            robot_id: "atlas-1".into(),
            step: Some(Entry {
                key: StepKey {
                    request_id: "r1".into(),
                    step_index: 2,
                    attempt: 1,
                },
                skill: "Grasp".into(),
                started_at_ms: 1_781_768_896_000,
                outcome: Some(StepOutcome::Failed {
                    reason: "gripper jammed".into(),
                }),
                refused: None,
            }),
        };
        file.save(&journal).unwrap();
        assert_eq!(file.load("atlas-1").unwrap(), journal);
        let text = std::fs::read_to_string(file.path()).unwrap();
        assert!(
            text.contains(r#""requestId": "r1""#) && text.contains(r#""status": "failed""#),
            "{text}"
        );
        let e = file.load("atlas-2").unwrap_err().to_string();
        assert!(e.contains("belongs to robot atlas-1"), "{e}");
        std::fs::write(file.path(), "{").unwrap();
        assert!(file
            .load("atlas-1")
            .unwrap_err()
            .to_string()
            .contains("unreadable"));
    }
}

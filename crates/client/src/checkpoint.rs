//! The event checkpoint (the block and transaction of the last event a program has handled,
//! persisted after each one so that a restarted program resumes right after it) and the atomic
//! file replacement it, and any other small state file, is written with.
//!
//! A file is replaced atomically: written to a temporary file next to it, synced, renamed over
//! it, and the folder synced, so a crash at any moment leaves either the old or the new content,
//! never a torn one.

use crate::events::LedgerEvent;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Position in an event stream: everything up to and including `tx_id` of `block` is handled.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Checkpoint {
    pub block: u64,
    pub tx_id: String,
}

impl Checkpoint {
    /// Everything up to and including `event`.
    pub fn after(event: &LedgerEvent) -> Checkpoint {
        Checkpoint {
            block: event.block,
            tx_id: event.tx_id.clone(),
        }
    }
}

/// Replaces `path` with `bytes` atomically (module docs), creating its folder if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)?;
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    let tmp = dir.join(name);
    {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    std::fs::File::open(&dir)?.sync_all()
}

/// A checkpoint file (`{"block": 7, "txId": "…"}`).
#[derive(Debug, Clone)]
pub struct CheckpointFile {
    path: PathBuf,
}

impl CheckpointFile {
    pub fn new(path: impl Into<PathBuf>) -> Self {
        CheckpointFile { path: path.into() }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The saved checkpoint; `None` if there is no file yet.
    pub fn load(&self) -> std::io::Result<Option<Checkpoint>> {
        match std::fs::read(&self.path) {
            Ok(bytes) => serde_json::from_slice(&bytes).map(Some).map_err(|e| {
                std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("checkpoint {} is unreadable: {e}", self.path.display()),
                )
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// Replaces the saved checkpoint atomically.
    pub fn save(&self, checkpoint: &Checkpoint) -> std::io::Result<()> {
        write_atomic(
            &self.path,
            &serde_json::to_vec(checkpoint).expect("a checkpoint serialises"),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saves_loads_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let file = CheckpointFile::new(dir.path().join("sub/cp.json"));
        assert_eq!(file.load().unwrap(), None);
        let a = Checkpoint {
            block: 7,
            tx_id: "ab".into(),
        };
        file.save(&a).unwrap();
        assert_eq!(file.load().unwrap(), Some(a));
        let b = Checkpoint {
            block: 9,
            tx_id: "cd".into(),
        };
        file.save(&b).unwrap();
        assert_eq!(file.load().unwrap(), Some(b));
        assert!(!dir.path().join("sub/cp.json.tmp").exists());
        std::fs::write(file.path(), "{").unwrap();
        assert!(file.load().unwrap_err().to_string().contains("unreadable"));
    }

    #[test]
    fn write_atomic_replaces_a_file_in_the_current_folder_too() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("state.json");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}

//! The event checkpoint: the block and transaction of the last event the daemon has handled,
//! persisted after each one so that a restarted daemon resumes right after it.
//!
//! The file is replaced atomically (written to a temporary file next to it, synced, renamed over
//! it, and the folder synced), so a crash at any moment leaves either the old or the new
//! checkpoint, never a torn one.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Position in the event stream: everything up to and including `tx_id` of `block` is handled.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Checkpoint {
    pub block: u64,
    pub tx_id: String,
}

/// A checkpoint file.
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
        let dir = match self.path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir)?;
        let mut name = self.path.file_name().unwrap_or_default().to_os_string();
        name.push(".tmp");
        let tmp = dir.join(name);
        {
            let mut file = std::fs::File::create(&tmp)?;
            file.write_all(&serde_json::to_vec(checkpoint).expect("a checkpoint serialises"))?;
            file.sync_all()?;
        }
        std::fs::rename(&tmp, &self.path)?;
        std::fs::File::open(&dir)?.sync_all()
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
}

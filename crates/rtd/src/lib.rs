//! Where the SkillChain-RTD benchmark is on this machine, and its tasks read from there — for
//! every program and test that needs it, so that a plain clone runs without its neighbours.
//!
//! The tasks file is `$SKILLCHAIN_RTD_TASKS` when set; else `tasks.csv` of the folder
//! `$SKILLCHAIN_RTD` when set (and no other); else of the first folder holding one of
//! `../shared/skillchain-rtd/` beside the clone and the pinned copy that `scripts/skillchain-rtd.sh`
//! downloads (SHA-256-checked) into `~/.cache/skillchain/skillchain-rtd-<commit>/`. The script
//! resolves in the same order, and only it goes to the network. The benchmark's folder is the
//! tasks file's. When nothing is found, the error says where it looked and what to set or run.

pub mod tasks;

use std::path::{Path, PathBuf};
pub use tasks::{parse_tasks, Task, TasksError};
use thiserror::Error;

/// The commit of github.com/farhadcuber/task-decomp (the paper's public repository) that the
/// download is pinned to.
pub const PINNED_COMMIT: &str = "e6597729cc3b949b8feb3f06918b83f3bb26860e";

/// Why the benchmark cannot be used.
#[derive(Debug, Error)]
pub enum RtdError {
    #[error("SkillChain-RTD's tasks.csv is not in any of {}: set SKILLCHAIN_RTD to a folder holding it (a copy of github.com/farhadcuber/task-decomp), or SKILLCHAIN_RTD_TASKS to the file, or run `bash scripts/skillchain-rtd.sh` to download the pinned copy", list(.0))]
    NotFound(Vec<PathBuf>),
    #[error("cannot read tasks file {}: {source}", .path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {source}", .path.display())]
    Tasks {
        path: PathBuf,
        source: Box<TasksError>,
    },
}

fn list(paths: &[PathBuf]) -> String {
    let shown: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    shown.join(", ")
}

/// The places to look, in order (see the crate doc).
#[derive(Debug, Clone, Default)]
pub struct Places {
    /// `$SKILLCHAIN_RTD_TASKS`: the tasks file itself.
    pub tasks_file: Option<PathBuf>,
    /// `$SKILLCHAIN_RTD`, then `../shared/skillchain-rtd`, then the download's cache.
    pub dirs: Vec<PathBuf>,
}

impl Places {
    /// This machine's: the environment, the clone's neighbour, the cache under `$HOME`.
    pub fn of_this_machine() -> Places {
        let var = |name: &str| {
            std::env::var_os(name)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        let clone = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        // A folder the user names is the only one looked at: no silent fallback past it.
        let dirs = match var("SKILLCHAIN_RTD") {
            Some(dir) => vec![dir],
            None => std::iter::once(clone.join("../shared/skillchain-rtd"))
                .chain(var("HOME").map(|home| {
                    home.join(format!(
                        ".cache/skillchain/skillchain-rtd-{}",
                        &PINNED_COMMIT[..12]
                    ))
                }))
                .collect(),
        };
        Places {
            tasks_file: var("SKILLCHAIN_RTD_TASKS"),
            dirs,
        }
    }

    /// The benchmark's folder: the one of the tasks file.
    pub fn dir(&self) -> Result<PathBuf, RtdError> {
        let tasks = self.tasks_file()?;
        Ok(tasks
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf))
    }

    /// The tasks file: `tasks_file` when given (it must exist), else the first folder's
    /// `tasks.csv` that exists.
    pub fn tasks_file(&self) -> Result<PathBuf, RtdError> {
        let candidates: Vec<PathBuf> = match &self.tasks_file {
            Some(file) => vec![file.clone()],
            None => self.dirs.iter().map(|d| d.join("tasks.csv")).collect(),
        };
        candidates
            .iter()
            .find(|p| p.is_file())
            .cloned()
            .ok_or(RtdError::NotFound(candidates))
    }
}

/// SkillChain-RTD's tasks file on this machine.
pub fn tasks_file() -> Result<PathBuf, RtdError> {
    Places::of_this_machine().tasks_file()
}

/// SkillChain-RTD's folder on this machine (`PROMPT.txt`, `models.txt` beside `tasks.csv`).
pub fn dir() -> Result<PathBuf, RtdError> {
    Places::of_this_machine().dir()
}

/// Reads a tasks file (`ID,Task,Decomposition`); an error names the file and the line.
pub fn read_tasks(path: &Path) -> Result<Vec<Task>, RtdError> {
    let text = std::fs::read(path).map_err(|source| RtdError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_tasks(&text[..]).map_err(|source| RtdError::Tasks {
        path: path.to_path_buf(),
        source: Box::new(source),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_folder_holding_tasks_csv_wins_and_the_file_variable_comes_first() {
        let root = tempfile::tempdir().unwrap();
        let (empty, copy) = (root.path().join("empty"), root.path().join("copy"));
        std::fs::create_dir_all(&empty).unwrap();
        std::fs::create_dir_all(&copy).unwrap();
        std::fs::write(
            copy.join("tasks.csv"),
            "ID,Task,Decomposition\n1,a,Atlas:Grasp\n",
        )
        .unwrap();
        let mut places = Places {
            tasks_file: None,
            dirs: vec![empty.clone(), copy.clone()],
        };
        assert_eq!(places.tasks_file().unwrap(), copy.join("tasks.csv"));
        assert_eq!(places.dir().unwrap(), copy);
        assert_eq!(
            read_tasks(&places.tasks_file().unwrap()).unwrap()[0].id,
            "1"
        );
        places.tasks_file = Some(root.path().join("elsewhere.csv"));
        let e = places.tasks_file().unwrap_err().to_string();
        assert!(
            e.contains("elsewhere.csv") && e.contains("set SKILLCHAIN_RTD"),
            "{e}"
        );
    }

    #[test]
    fn nothing_found_says_where_it_looked_and_what_to_do() {
        let root = tempfile::tempdir().unwrap();
        let places = Places {
            tasks_file: None,
            dirs: vec![root.path().join("a"), root.path().join("b")],
        };
        let e = places.tasks_file().unwrap_err().to_string();
        assert!(
            e.contains("a/tasks.csv") && e.contains("b/tasks.csv"),
            "{e}"
        );
        assert!(e.contains("bash scripts/skillchain-rtd.sh"), "{e}");
    }

    #[test]
    fn a_bad_row_names_the_file_and_its_line() {
        let root = tempfile::tempdir().unwrap();
        let path = root.path().join("tasks.csv");
        std::fs::write(&path, "ID,Task,Decomposition\n1,a,x\n1,b,y\n").unwrap();
        assert_eq!(
            read_tasks(&path).unwrap_err().to_string(),
            format!("{}: line 3: task ID 1 appears twice", path.display())
        );
    }
}

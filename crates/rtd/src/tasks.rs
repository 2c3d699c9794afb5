//! A benchmark's tasks (`ID,Task,Decomposition`, SkillChain-RTD's `tasks.csv`; the decomposition
//! is the ground truth), parsed from text. Every error names its line; the caller, which opened
//! the file, adds its path.

use skillchain_plan::{parse_plan, Catalog, Plan, PlanError};
use std::collections::HashMap;
use thiserror::Error;

/// One task of the benchmark.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Task {
    pub id: String,
    pub intent: String,
    /// The decomposition column as written (see [`Task::truth`]).
    pub ground_truth: String,
    /// Its line in the file (the header is line 1).
    pub line: u64,
}

/// Why a tasks file cannot be used.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum TasksError {
    #[error("line 1: missing column {column:?} (the header has: {header})")]
    MissingColumn {
        column: &'static str,
        header: String,
    },
    #[error("line {line}: malformed CSV: {message}")]
    Malformed { line: u64, message: String },
    #[error("line {line}: empty ID")]
    EmptyId { line: u64 },
    #[error("line {line}: task ID {id} appears twice")]
    DuplicateId { line: u64, id: String },
    #[error("no tasks")]
    Empty,
    #[error("line {line}: task {id}: the ground truth is not a valid plan: {error}")]
    InvalidTruth {
        line: u64,
        id: String,
        error: PlanError,
    },
}

const COLUMNS: [&str; 3] = ["ID", "Task", "Decomposition"];

/// Every task in the file's order; IDs must be unique and non-empty, and there must be one.
pub fn parse_tasks(text: impl std::io::Read) -> Result<Vec<Task>, TasksError> {
    let malformed = |e: csv::Error| TasksError::Malformed {
        line: e.position().map_or(1, |p| p.line()),
        message: e.to_string(),
    };
    let mut reader = csv::ReaderBuilder::new().flexible(false).from_reader(text);
    let header = reader.headers().map_err(malformed)?.clone();
    let columns: HashMap<&str, usize> = header
        .iter()
        .enumerate()
        .map(|(i, h)| (h.trim(), i))
        .collect();
    let mut at = [0; 3];
    for (i, column) in COLUMNS.into_iter().enumerate() {
        at[i] = *columns
            .get(column)
            .ok_or_else(|| TasksError::MissingColumn {
                column,
                header: header.iter().collect::<Vec<_>>().join(", "),
            })?;
    }
    let mut tasks: Vec<Task> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(malformed)?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize| record.get(at[i]).unwrap_or("").to_string();
        let id = field(0).trim().to_string();
        if id.is_empty() {
            return Err(TasksError::EmptyId { line });
        }
        if tasks.iter().any(|t| t.id == id) {
            return Err(TasksError::DuplicateId { line, id });
        }
        tasks.push(Task {
            id,
            intent: field(1),
            ground_truth: field(2),
            line,
        });
    }
    if tasks.is_empty() {
        return Err(TasksError::Empty);
    }
    Ok(tasks)
}

impl Task {
    /// The ground truth as a plan of `catalog`; a benchmark whose truth is not one is refused.
    pub fn truth(&self, catalog: &Catalog) -> Result<Plan, TasksError> {
        parse_plan(&self.ground_truth, catalog).map_err(|error| TasksError::InvalidTruth {
            line: self.line,
            id: self.id.clone(),
            error,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<Task>, String> {
        parse_tasks(text.as_bytes()).map_err(|e| e.to_string())
    }

    #[test]
    fn reads_tasks_in_order_with_their_lines() {
        let tasks =
            parse("ID,Task,Decomposition\n1,a,Atlas:Grasp\n2,b,\"Iris:Measure\"\n").unwrap();
        assert_eq!(tasks.len(), 2);
        assert_eq!(
            (
                tasks[1].id.as_str(),
                tasks[1].intent.as_str(),
                tasks[1].line
            ),
            ("2", "b", 3)
        );
        assert_eq!(tasks[1].ground_truth, "Iris:Measure");
    }

    #[test]
    fn every_refusal_names_its_line() {
        assert_eq!(
            parse("ID,Task,Decomposition\n1,a,x\n1,b,y\n").unwrap_err(),
            "line 3: task ID 1 appears twice"
        );
        assert_eq!(
            parse("ID,Text\n1,a\n").unwrap_err(),
            "line 1: missing column \"Task\" (the header has: ID, Text)"
        );
        assert!(parse("ID,Task,Decomposition\n1,a,x\n2,b\n")
            .unwrap_err()
            .starts_with("line 3: malformed CSV"));
        assert_eq!(
            parse("ID,Task,Decomposition\n ,a,x\n").unwrap_err(),
            "line 2: empty ID"
        );
        assert_eq!(parse("ID,Task,Decomposition\n").unwrap_err(), "no tasks");
    }

    #[test]
    fn a_ground_truth_that_is_not_a_plan_names_its_task_and_line() {
        let tasks =
            parse("ID,Task,Decomposition\n1,cut,Atlas:Grasp;Vulcan:Cut\n2,fly,Iris:Fly\n").unwrap();
        let catalog = Catalog::skillchain_rtd();
        assert_eq!(
            tasks[0].truth(&catalog).unwrap().to_text(),
            "Atlas:Grasp;Vulcan:Cut"
        );
        let e = tasks[1].truth(&catalog).unwrap_err().to_string();
        assert!(
            e.starts_with("line 3: task 2: the ground truth is not a valid plan"),
            "{e}"
        );
    }
}

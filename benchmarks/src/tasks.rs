//! The benchmark's tasks file (`ID,Task,Decomposition`), read for its ground-truth plans.

use anyhow::{bail, Context, Result};
use skillchain_plan::{parse_plan, Catalog, Plan};
use std::path::Path;

/// Every task's ground-truth plan, in the file's order. A bad row names the file and line.
pub fn read_truths(path: &Path, catalog: &Catalog) -> Result<Vec<Plan>> {
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let headers = reader
        .headers()
        .with_context(|| format!("{}: cannot read the header line", path.display()))?
        .clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h.trim() == name)
            .with_context(|| format!("{}: line 1: missing column {name:?}", path.display()))
    };
    let (id, truth) = (column("ID")?, column("Decomposition")?);
    let mut truths = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("{}: malformed CSV", path.display()))?;
        let line = record.position().map_or(0, |p| p.line());
        let here = || format!("{}: line {line}", path.display());
        let task = record.get(id).unwrap_or("").trim();
        if task.is_empty() {
            bail!("{}: empty ID", here());
        }
        let plan = parse_plan(record.get(truth).unwrap_or(""), catalog).with_context(|| {
            format!(
                "{}: task {task}: the ground truth is not a valid plan",
                here()
            )
        })?;
        truths.push(plan);
    }
    if truths.is_empty() {
        bail!("{}: no tasks", path.display());
    }
    Ok(truths)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_truths_and_names_the_line_of_a_bad_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tasks.csv");
        std::fs::write(
            &path,
            "ID,Task,Decomposition\n1,cut,Atlas:Grasp;Vulcan:Cut\n2,fly,Iris:Fly\n",
        )
        .unwrap();
        let err = format!(
            "{:#}",
            read_truths(&path, &Catalog::skillchain_rtd()).unwrap_err()
        );
        assert!(err.contains("line 3") && err.contains("task 2"), "{err}");
        std::fs::write(
            &path,
            "ID,Task,Decomposition\n1,cut,Atlas:Grasp;Vulcan:Cut\n",
        )
        .unwrap();
        let truths = read_truths(&path, &Catalog::skillchain_rtd()).unwrap();
        assert_eq!(truths[0].to_text(), "Atlas:Grasp;Vulcan:Cut");
    }
}

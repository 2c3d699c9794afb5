//! Reading the model outputs of the paper's format (the tasks are `skillchain_rtd::tasks`, read
//! by `skillchain_rtd`) and writing result folders atomically. Every error names the file and,
//! where there is one, the line.

use anyhow::{bail, Context, Result};
use skillchain_rtd::Task;
use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::path::{Path, PathBuf};

/// One model's answers: `llm_<model>.csv` with `ID,Task,Decomposition,Latency`.
#[derive(Debug, Clone)]
pub struct ModelOutputs {
    pub model: String,
    pub decompositions: HashMap<String, String>,
    pub latencies_ms: HashMap<String, f64>,
}

/// The records of a CSV file with the header's column positions, each with its line number.
struct Table {
    path: PathBuf,
    columns: HashMap<String, usize>,
    rows: Vec<(u64, csv::StringRecord)>,
}

impl Table {
    fn read(path: &Path, required: &[&str]) -> Result<Table> {
        let mut reader = csv::ReaderBuilder::new()
            .flexible(false)
            .from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let headers = reader
            .headers()
            .with_context(|| format!("{}: cannot read the header line", path.display()))?
            .clone();
        let columns: HashMap<String, usize> = headers
            .iter()
            .enumerate()
            .map(|(i, h)| (h.trim().to_string(), i))
            .collect();
        for col in required {
            if !columns.contains_key(*col) {
                bail!(
                    "{}: line 1: missing column {col:?} (the header has: {})",
                    path.display(),
                    headers.iter().collect::<Vec<_>>().join(", ")
                );
            }
        }
        let mut rows = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                anyhow::anyhow!("{}: line {line}: malformed CSV: {e}", path.display())
            })?;
            let line = record.position().map_or(0, |p| p.line());
            rows.push((line, record));
        }
        Ok(Table {
            path: path.to_path_buf(),
            columns,
            rows,
        })
    }

    fn get<'r>(&self, record: &'r csv::StringRecord, column: &str) -> Option<&'r str> {
        self.columns.get(column).and_then(|&i| record.get(i))
    }

    fn here(&self, line: u64) -> String {
        format!("{}: line {line}", self.path.display())
    }
}

/// Model name from `llm_<model>.csv`.
fn model_name(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    let model = name.strip_prefix("llm_")?.strip_suffix(".csv")?;
    (!model.is_empty()).then(|| model.to_string())
}

/// Reads every `llm_<model>.csv` of a folder, in file-name order. Every ID must be a task's.
pub fn read_outputs(dir: &Path, tasks: &[Task]) -> Result<Vec<ModelOutputs>> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .with_context(|| format!("cannot list the outputs folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| model_name(p).is_some())
        .collect();
    files.sort();
    if files.len() < 2 {
        bail!(
            "{}: found {} llm_<model>.csv file(s); a round needs at least two providers",
            dir.display(),
            files.len()
        );
    }
    let known: BTreeMap<&str, ()> = tasks.iter().map(|t| (t.id.as_str(), ())).collect();
    let mut outputs = Vec::new();
    for path in files {
        let table = Table::read(&path, &["ID", "Decomposition"])?;
        let mut model = model_name(&path).expect("filtered on the name");
        if let Some(named) = table.rows.first().and_then(|(_, r)| table.get(r, "model")) {
            if !named.trim().is_empty() {
                model = named.trim().to_string();
            }
        }
        let mut decompositions = HashMap::new();
        let mut latencies_ms = HashMap::new();
        for (line, record) in &table.rows {
            let id = table.get(record, "ID").unwrap_or("").trim().to_string();
            if !known.contains_key(id.as_str()) {
                bail!(
                    "{}: task ID {id:?} is not in the tasks file",
                    table.here(*line)
                );
            }
            if decompositions.contains_key(&id) {
                bail!("{}: task ID {id} appears twice", table.here(*line));
            }
            if let Some(latency) = table
                .get(record, "Latency")
                .map(str::trim)
                .filter(|l| !l.is_empty())
            {
                let ms: f64 = latency
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                    .with_context(|| {
                        format!(
                            "{}: Latency {latency:?} is not a number of milliseconds",
                            table.here(*line)
                        )
                    })?;
                latencies_ms.insert(id.clone(), ms);
            }
            decompositions.insert(
                id,
                table.get(record, "Decomposition").unwrap_or("").to_string(),
            );
        }
        if outputs.iter().any(|o: &ModelOutputs| o.model == model) {
            bail!("{}: model {model:?} appears in two files", path.display());
        }
        outputs.push(ModelOutputs {
            model,
            decompositions,
            latencies_ms,
        });
    }
    Ok(outputs)
}

/// Files of a result, by path relative to the output folder.
pub type Files = Vec<(PathBuf, String)>;

/// Writes all files into `out` so that either all of them land or none does: they are written
/// to a staging folder beside it first, then each top-level entry is moved into place.
pub fn write_atomically(out: &Path, files: &Files) -> Result<()> {
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let staging = out.join(format!(".staging-{}", std::process::id()));
    let result = (|| -> Result<()> {
        for (rel, content) in files {
            let path = staging.join(rel);
            if let Some(parent) = path.parent() {
                fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create {}", parent.display()))?;
            }
            fs::write(&path, content)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        let mut tops: Vec<PathBuf> = files
            .iter()
            .filter_map(|(rel, _)| rel.components().next())
            .map(|c| PathBuf::from(c.as_os_str()))
            .collect();
        tops.sort();
        tops.dedup();
        for top in tops {
            let target = out.join(&top);
            if target.is_dir() {
                fs::remove_dir_all(&target)
                    .with_context(|| format!("cannot replace {}", target.display()))?;
            }
            fs::rename(staging.join(&top), &target)
                .with_context(|| format!("cannot move {} into place", target.display()))?;
        }
        Ok(())
    })();
    let _ = fs::remove_dir_all(&staging);
    result
}

/// A CSV document built in memory, with Unix line ends as pandas writes them.
pub fn csv_text(header: &[String], rows: &[Vec<String>], delimiter: u8) -> String {
    let mut w = csv::WriterBuilder::new()
        .delimiter(delimiter)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.write_record(header).expect("writing to memory");
    for row in rows {
        w.write_record(row).expect("writing to memory");
    }
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("CSV of UTF-8 fields")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn outputs_must_name_known_tasks_and_valid_latencies() {
        let d = tempfile::tempdir().unwrap();
        let tasks =
            skillchain_rtd::parse_tasks(&b"ID,Task,Decomposition\n1,a,Atlas:Grasp\n"[..]).unwrap();
        let out = d.path().join("out");
        fs::create_dir(&out).unwrap();
        write(
            &out,
            "llm_a.csv",
            "ID,Task,Decomposition,Latency\n1,a,Atlas:Grasp,1200\n",
        );
        write(
            &out,
            "llm_b.csv",
            "ID,Task,Decomposition,Latency\n7,a,Atlas:Grasp,1200\n",
        );
        let e = read_outputs(&out, &tasks).unwrap_err().to_string();
        assert!(
            e.contains("llm_b.csv: line 2: task ID \"7\" is not in the tasks file"),
            "{e}"
        );
        write(
            &out,
            "llm_b.csv",
            "ID,Task,Decomposition,Latency\n1,a,Atlas:Grasp,fast\n",
        );
        let e = read_outputs(&out, &tasks).unwrap_err().to_string();
        assert!(e.contains("line 2: Latency \"fast\""), "{e}");
        write(
            &out,
            "llm_b.csv",
            "ID,Task,Decomposition,Latency\n1,a,Atlas:Grasp,900\n",
        );
        let o = read_outputs(&out, &tasks).unwrap();
        assert_eq!(
            o.iter().map(|m| m.model.as_str()).collect::<Vec<_>>(),
            ["a", "b"]
        );
        assert_eq!(o[1].latencies_ms["1"], 900.0);
    }

    #[test]
    fn atomic_write_replaces_whole_folders() {
        let d = tempfile::tempdir().unwrap();
        let files: Files = vec![
            (PathBuf::from("m/a.txt"), "1".into()),
            (PathBuf::from("top.csv"), "2".into()),
        ];
        write_atomically(d.path(), &files).unwrap();
        fs::write(d.path().join("m/stale.txt"), "old").unwrap();
        write_atomically(d.path(), &files).unwrap();
        assert!(!d.path().join("m/stale.txt").exists());
        assert_eq!(fs::read_to_string(d.path().join("top.csv")).unwrap(), "2");
        assert_eq!(
            fs::read_dir(d.path()).unwrap().count(),
            2,
            "no staging folder left behind"
        );
    }
}

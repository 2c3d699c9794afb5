//! The paper's section IV figures for one evaluation (`skillchain eval --plots DIR`) —
//! latency per provider, each provider's mean similarity to the ground truth per method, one
//! task's pairwise matrices under each method, and reputation over the tasks per method — as PNG
//! and SVG (skillchain-report), with each figure's numbers as a Markdown table in `DIR/README.md`.

use crate::data::ModelOutputs;
use crate::rounds::MethodRun;
use anyhow::{Context, Result};
use skillchain_report::{self as report, Axes, BoxStats, Group, Matrix, Series, Written};
use skillchain_rtd::Task;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// The task whose matrices the paper shows.
pub const DEFAULT_HEATMAP_TASK: &str = "17";

/// Writes every figure and `README.md` into `dir` together: they are drawn in a staging folder
/// inside it and moved into place only when all are drawn. Returns the number of files.
pub fn write(
    dir: &Path,
    tasks: &[&Task],
    outputs: &[ModelOutputs],
    runs: &[MethodRun],
    heatmap_task: &str,
) -> Result<usize> {
    let staging = dir.join(format!(".staging-plots-{}", std::process::id()));
    let result = render(&staging, tasks, outputs, runs, heatmap_task).and_then(|names| {
        for name in &names {
            fs::rename(staging.join(name), dir.join(name))
                .with_context(|| format!("cannot move {} into place", dir.join(name).display()))?;
        }
        Ok(names.len())
    });
    let _ = fs::remove_dir_all(&staging);
    result
}

/// Draws the figures into `staging` and returns the file names written.
fn render(
    staging: &Path,
    tasks: &[&Task],
    outputs: &[ModelOutputs],
    runs: &[MethodRun],
    heatmap_task: &str,
) -> Result<Vec<PathBuf>> {
    fs::create_dir_all(staging).with_context(|| format!("cannot create {}", staging.display()))?;
    let providers = &runs.first().context("no method was run")?.providers;
    let methods: Vec<&str> = runs.iter().map(|r| r.method).collect();
    let mut md = format!(
        "# Evaluation figures\n\n{} tasks, {} providers ({}), methods: {}. Written by \
         `skillchain eval --plots`; every figure is also an SVG beside its PNG.\n",
        tasks.len(),
        providers.len(),
        providers.join(", "),
        methods.join(", ")
    );
    let mut written = Vec::new();
    written.extend(latency(staging, tasks, outputs, &mut md)?);
    written.push(similarity(staging, runs, &mut md)?);
    written.push(matrices(staging, tasks, runs, heatmap_task, &mut md)?);
    written.push(reputation(staging, runs, &mut md)?);
    fs::write(staging.join("README.md"), &md)
        .with_context(|| format!("cannot write {}", staging.join("README.md").display()))?;
    let mut names = vec![PathBuf::from("README.md")];
    for w in written {
        for path in [w.png, w.svg] {
            names.push(PathBuf::from(path.file_name().expect("a file was written")));
        }
    }
    Ok(names)
}

/// A figure's heading and image link in the Markdown.
fn section(md: &mut String, heading: &str, stem: &str, about: &str) {
    let _ = write!(
        md,
        "\n## {heading}\n\n{about}\n\n![{heading}]({stem}.png)\n\n[SVG]({stem}.svg)\n\n"
    );
}

/// A Markdown table.
fn table(md: &mut String, header: &[String], rows: &[Vec<String>]) {
    let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
    md.push_str(&line(header));
    md.push_str(&line(&vec!["---".to_string(); header.len()]));
    for row in rows {
        md.push_str(&line(row));
    }
}

fn strings<const N: usize>(cells: [&str; N]) -> Vec<String> {
    cells.map(String::from).to_vec()
}

/// Fig. latency: the distribution of each provider's latency over the tasks (the Latency column).
fn latency(
    dir: &Path,
    tasks: &[&Task],
    outputs: &[ModelOutputs],
    md: &mut String,
) -> Result<Option<Written>> {
    let groups: Vec<Group> = outputs
        .iter()
        .filter_map(|o| {
            let ms: Vec<f64> = tasks
                .iter()
                .filter_map(|t| o.latencies_ms.get(&t.id).copied())
                .collect();
            (!ms.is_empty()).then(|| Group::new(o.model.clone(), ms))
        })
        .collect();
    if groups.is_empty() {
        md.push_str("\n## Latency per provider\n\nNo provider file has Latency values: no latency figure.\n");
        return Ok(None);
    }
    let axes = Axes::new(
        "Latency per provider over the tasks",
        "provider",
        "latency (ms)",
    );
    let written = report::box_plot(&dir.join("latency"), &axes, &groups)?;
    section(
        md,
        "Latency per provider",
        "latency",
        "The paper's Fig. latency: each provider's response time over the tasks, from the \
         Latency column of its file (box: quartiles; whiskers: furthest values within 1.5 IQR).",
    );
    let rows: Vec<Vec<String>> = groups
        .iter()
        .map(|g| {
            let s = BoxStats::of(&g.values).expect("latencies are finite");
            let mut row = vec![g.name.clone(), g.values.len().to_string()];
            row.extend([s.min, s.q1, s.median, s.q3, s.max, s.mean].map(|v| format!("{v:.0}")));
            row
        })
        .collect();
    let header = strings([
        "provider",
        "answers",
        "min ms",
        "q1 ms",
        "median ms",
        "q3 ms",
        "max ms",
        "mean ms",
    ]);
    table(md, &header, &rows);
    Ok(Some(written))
}

/// Fig. accuracy: each provider's mean similarity to the ground truth under each method.
fn similarity(dir: &Path, runs: &[MethodRun], md: &mut String) -> Result<Written> {
    let providers = &runs[0].providers;
    let bars: Vec<Group> = runs
        .iter()
        .map(|r| {
            Group::new(
                r.method,
                (0..providers.len()).map(|i| r.mean_similarity(i)).collect(),
            )
        })
        .collect();
    let axes = Axes::new(
        "Mean similarity of each provider's plans to the ground truth",
        "provider",
        "mean similarity to the ground truth",
    )
    .with_y_range(0.0, 1.1);
    let written = report::bar_chart(&dir.join("similarity"), &axes, providers, &bars)?;
    section(
        md,
        "Mean similarity to the ground truth",
        "similarity",
        "The paper's Fig. accuracy: each provider's plan compared with the benchmark's ground \
         truth by each method, averaged over the tasks (for `exact`, the share of exactly right plans).",
    );
    let mut header = vec!["provider".to_string()];
    header.extend(runs.iter().map(|r| r.method.to_string()));
    let rows: Vec<Vec<String>> = providers
        .iter()
        .enumerate()
        .map(|(i, p)| {
            std::iter::once(p.clone())
                .chain(bars.iter().map(|b| format!("{:.4}", b.values[i])))
                .collect()
        })
        .collect();
    table(md, &header, &rows);
    Ok(written)
}

/// A task id as it may stand in a file name.
fn file_safe(id: &str) -> String {
    id.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Fig. task 17: one task's pairwise similarity matrices, one panel per method.
fn matrices(
    dir: &Path,
    tasks: &[&Task],
    runs: &[MethodRun],
    wanted: &str,
    md: &mut String,
) -> Result<Written> {
    let rounds = &runs[0].rounds;
    let pick = rounds.iter().position(|r| r.task_id == wanted).unwrap_or_else(|| {
        eprintln!(
            "note: task {wanted} is not among the evaluated tasks; the matrices shown are task {}'s",
            rounds[0].task_id
        );
        0
    });
    let id = &rounds[pick].task_id;
    let providers = &runs[0].providers;
    let panels: Vec<Matrix> = runs
        .iter()
        .map(|r| {
            let values = r.rounds[pick]
                .outcome
                .matrix
                .iter()
                .map(|row| row.iter().map(|h| h.as_f64()).collect())
                .collect();
            Matrix::new(r.method, providers.clone(), providers.clone(), values).with_range(0.0, 1.0)
        })
        .collect();
    let stem = format!("task_{}_pairwise", file_safe(id));
    let title = format!("Task {id}: pairwise similarity of the providers' plans");
    let written = report::heatmap_row(&dir.join(&stem), &title, &panels)?;
    let intent = tasks
        .iter()
        .find(|t| t.id == *id)
        .map_or("", |t| t.intent.as_str());
    section(
        md,
        &format!("Task {id}: pairwise similarity matrices"),
        &stem,
        &format!(
            "The paper's Fig. task 17: the matrix each method builds from the providers' plans \
             for task {id} (\"{intent}\"); a row's sum times the provider's reputation picks the plan."
        ),
    );
    for r in runs {
        let round = &r.rounds[pick];
        let mut header = vec![r.method.to_string()];
        header.extend(providers.iter().cloned());
        header.push("row sum".into());
        let rows: Vec<Vec<String>> = providers
            .iter()
            .zip(&round.outcome.matrix)
            .zip(&round.outcome.scores)
            .map(|((p, row), score)| {
                std::iter::once(p.clone())
                    .chain(row.iter().map(|h| h.to_string()))
                    .chain([score.row_sum.to_string()])
                    .collect()
            })
            .collect();
        table(md, &header, &rows);
        let selected = round
            .outcome
            .winner()
            .map_or("none (no valid plan)".to_string(), |w| w.provider.clone());
        let right = if round.winner_correct { "" } else { "not " };
        let _ = writeln!(md, "\nSelected: {selected} ({right}the ground truth).\n");
    }
    Ok(written)
}

/// Fig. reputation: every provider's reputation after each task, one panel per method.
fn reputation(dir: &Path, runs: &[MethodRun], md: &mut String) -> Result<Written> {
    let providers = &runs[0].providers;
    let bound = providers.len() as f64;
    let panels: Vec<(Axes, Vec<Series>)> = runs
        .iter()
        .map(|r| {
            let axes = Axes::new(r.method, "task (in the tasks file's order)", "reputation")
                .with_y_range(0.0, bound);
            let series = providers
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let points = r
                        .rounds
                        .iter()
                        .enumerate()
                        .map(|(k, round)| ((k + 1) as f64, round.paper_reputations[i]))
                        .collect();
                    Series::new(p.clone(), points)
                })
                .collect();
            (axes, series)
        })
        .collect();
    let title = "Reputation of each provider over the tasks";
    let written = report::line_chart_row(&dir.join("reputation"), title, &panels)?;
    section(
        md,
        "Reputation over the tasks",
        "reputation",
        &format!(
            "The paper's Fig. reputation: the running mean of the row sums each provider received, \
             after each task (it starts at {bound} and stays in [0, {bound}]). The full history \
             is in each method's `pairwise_<method>/reputations.csv`."
        ),
    );
    let n = runs[0].rounds.len();
    let mut at: Vec<usize> = (1..=n).filter(|k| *k == 1 || k % 5 == 0).collect();
    if at.last() != Some(&n) {
        at.push(n);
    }
    let at = &at;
    let mut header = strings(["method", "provider"]);
    header.extend(
        at.iter()
            .map(|k| format!("after task {}", runs[0].rounds[k - 1].task_id)),
    );
    let rows: Vec<Vec<String>> = runs
        .iter()
        .flat_map(|r| {
            providers.iter().enumerate().map(move |(i, p)| {
                [r.method.to_string(), p.clone()]
                    .into_iter()
                    .chain(
                        at.iter()
                            .map(|k| format!("{:.3}", r.rounds[k - 1].paper_reputations[i])),
                    )
                    .collect()
            })
        })
        .collect();
    table(md, &header, &rows);
    Ok(written)
}

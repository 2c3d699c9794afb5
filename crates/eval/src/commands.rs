//! The offline commands whole, as `skillchain` runs them: read, evaluate or simulate, write all
//! at once, and print what was done.

use crate::data::{self, Files};
use crate::simulate::{simulate, ProviderArg};
use crate::{ground_truths, plots, rounds, Method};
use anyhow::{Context, Result};
use skillchain_plan::{Catalog, Conditions};
use skillchain_rtd::Task;
use std::path::{Path, PathBuf};

/// What `skillchain eval` is asked.
pub struct Eval<'a> {
    pub tasks: &'a Path,
    pub outputs: &'a Path,
    pub method: Method,
    pub sbert_model: &'a Path,
    pub out: &'a Path,
    /// The figures' folder and the task whose matrices they show.
    pub plots: Option<(&'a Path, &'a str)>,
}

/// The tasks file, and every task's ground truth as a plan of `catalog`.
fn tasks_and_truths(path: &Path, catalog: &Catalog) -> Result<Vec<Task>> {
    let tasks = skillchain_rtd::read_tasks(path)?;
    ground_truths(&tasks.iter().collect::<Vec<_>>(), catalog)
        .with_context(|| path.display().to_string())?;
    Ok(tasks)
}

/// `skillchain eval`: every method's rounds over the tasks every model answered, the paper's
/// files and `summary.json` into `out`, tables on stdout, figures when asked.
pub fn eval(args: &Eval, (catalog, conditions): (&Catalog, &Conditions)) -> Result<()> {
    let tasks = tasks_and_truths(args.tasks, catalog)?;
    let outputs = data::read_outputs(args.outputs, &tasks)?;
    let included = rounds::included_tasks(&tasks, &outputs);
    if included.len() < tasks.len() {
        eprintln!(
            "note: {} of {} tasks are answered by every model; the others are left out",
            included.len(),
            tasks.len()
        );
    }
    let truths = ground_truths(&included, catalog)?;
    let (similarities, note) = args.method.similarities(args.sbert_model)?;
    if let Some(why) = note {
        eprintln!("note: sbert left out: {why}");
    }
    let runs = similarities
        .iter()
        .map(|s| {
            rounds::run_method(
                &included,
                &truths,
                &outputs,
                (catalog, conditions),
                s.as_ref(),
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let mut files: Files = runs.iter().flat_map(|r| r.files()).collect();
    files.push((
        PathBuf::from("summary.json"),
        serde_json::to_string_pretty(&runs).context("summary")?,
    ));
    data::write_atomically(args.out, &files)?;
    for run in &runs {
        println!(
            "\n{} — {} tasks, {} providers\n{}",
            run.method,
            run.rounds.len(),
            run.providers.len(),
            run.table()
        );
    }
    println!("\nlatency\n{}", rounds::latency_table(&included, &outputs));
    println!("\n{}", rounds::comparison_table(&runs));
    println!("\nwrote {} files under {}", files.len(), args.out.display());
    if let Some((dir, heatmap_task)) = args.plots {
        let n = plots::write(dir, &included, &outputs, &runs, heatmap_task)?;
        println!("wrote {n} figure files and tables under {}", dir.display());
    }
    Ok(())
}

/// `skillchain simulate`: one `llm_<name>.csv` per provider into `out`.
pub fn simulate_files(
    tasks: &Path,
    out: &Path,
    providers: &[ProviderArg],
    seed: u64,
    catalog: &Catalog,
) -> Result<()> {
    let tasks = tasks_and_truths(tasks, catalog)?;
    let truths = ground_truths(&tasks.iter().collect::<Vec<_>>(), catalog)?;
    let files = simulate(&tasks, &truths, providers, seed, catalog)?;
    data::write_atomically(out, &files)?;
    println!(
        "wrote {} simulated provider files ({} tasks each) to {}",
        files.len(),
        tasks.len(),
        out.display()
    );
    Ok(())
}

/// `skillchain demo --offline`: `providers` simulated into `OUT/outputs`, every method into
/// `OUT/eval`, the paper's figures into `OUT/plots`.
pub fn offline_demo(
    tasks: &Path,
    out: &Path,
    providers: &[ProviderArg],
    seed: u64,
    sbert_model: &Path,
    fleet: (&Catalog, &Conditions),
) -> Result<()> {
    let outputs = out.join("outputs");
    simulate_files(tasks, &outputs, providers, seed, fleet.0)?;
    let plots = out.join("plots");
    eval(
        &Eval {
            tasks,
            outputs: &outputs,
            method: Method::All,
            sbert_model,
            out: &out.join("eval"),
            plots: Some((&plots, plots::DEFAULT_HEATMAP_TASK)),
        },
        fleet,
    )
}

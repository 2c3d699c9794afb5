//! `skillchain collect`: asks the oracle config's providers for every task of a benchmark, as the
//! paper's collection script did, and writes one `llm_<provider>.csv` per provider in the format
//! `eval` reads. Real LLMs (OpenRouter, a local llama.cpp server) and stand-ins alike.

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use skillchain_eval::data::{csv_text, Files};
use skillchain_oracle::config::Config;
use skillchain_oracle::metrics::Metrics;
use skillchain_oracle::provider::Provider;
use skillchain_oracle::round::ask_all;
use skillchain_plan::{Catalog, Conditions};
use skillchain_rtd::Task;
use std::path::PathBuf;

/// One round per task, in order; every provider asked at once, as the daemon does.
pub async fn collect(
    config: &Config,
    tasks: &[Task],
    fleet: (&Catalog, &Conditions),
) -> Result<Files> {
    let providers = config
        .providers
        .iter()
        .enumerate()
        .map(|(i, p)| Provider::from_config(p, i))
        .collect::<Result<Vec<_>, _>>()
        .context("oracle config")?;
    let metrics = Metrics::new();
    let bar = ProgressBar::new(tasks.len() as u64).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} tasks {elapsed} {msg}")
            .expect("a valid template"),
    );
    let mut rows: Vec<Vec<Vec<String>>> = vec![Vec::new(); providers.len()];
    for task in tasks {
        bar.set_message(format!("task {}", task.id));
        let deadline = tokio::time::Instant::now() + config.round_deadline();
        // The paper's files hold each model's first answer: no feedback rounds.
        let results = ask_all(&providers, fleet, &task.intent, 0, deadline, &metrics).await;
        for (p, rows) in providers.iter().zip(&mut rows) {
            let result = &results[p.name()];
            rows.push(vec![
                task.id.clone(),
                task.intent.clone(),
                result.raw().unwrap_or_default().to_string(),
                result.latency_ms().to_string(),
                p.model().to_string(),
                result.missing_reason().unwrap_or_default(),
            ]);
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let header = ["ID", "Task", "Decomposition", "Latency", "Model", "Error"].map(String::from);
    Ok(providers
        .iter()
        .zip(&rows)
        .map(|(p, rows)| {
            (
                PathBuf::from(format!("llm_{}.csv", p.name())),
                csv_text(&header, rows, b','),
            )
        })
        .collect())
}

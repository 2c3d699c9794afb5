//! Asks one OpenAI-compatible provider for every task of a tasks file, through the daemon's own
//! client (`ProviderClient`) with the prompt the daemon renders (`prompt::render`), once per
//! `structured` mode given, and prints per mode: valid plans, feasible plans, exactly right,
//! median and slowest latency; one CSV row per answer goes to `--csv`.
//! Used by `benchmarks/real-model.sh --structured` (see benchmarks/results/real-model/structured.md).
//!
//!   cargo run -p skillchain-oracle --example structured_bench -- \
//!     --url http://127.0.0.1:8088/v1 --tasks TASKS.csv [--template PROMPT.txt] \
//!     [--modes none,json_object,grammar] [--max-tokens 256] [--max-plan-steps 20] [--csv OUT.csv]
//!     [--limit N (the first N tasks)]

use skillchain_oracle::config::Config;
use skillchain_oracle::prompt::render;
use skillchain_oracle::provider::{ProviderClient, ProviderResult};
use skillchain_plan::{parse_answer, parse_plan, AnswerError, Catalog, Conditions};
use std::path::{Path, PathBuf};
use std::time::Duration;
use tokio::time::Instant;

struct Args {
    url: String,
    model: String,
    tasks: PathBuf,
    template: Option<PathBuf>,
    modes: Vec<String>,
    max_tokens: u32,
    max_plan_steps: Option<usize>,
    temperature: f64,
    timeout_ms: u64,
    csv: Option<PathBuf>,
    limit: usize,
}

fn args() -> Result<Args, String> {
    let mut a = Args {
        url: "http://127.0.0.1:8088/v1".into(),
        model: "SmolLM2-135M-Instruct".into(),
        tasks: PathBuf::new(),
        template: None,
        modes: vec!["none".into(), "json_object".into(), "grammar".into()],
        max_tokens: 256,
        max_plan_steps: None,
        temperature: 1.0,
        timeout_ms: 300_000,
        csv: None,
        limit: usize::MAX,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--url" => a.url = value()?,
            "--model" => a.model = value()?,
            "--tasks" => a.tasks = value()?.into(),
            "--template" => a.template = Some(value()?.into()),
            "--modes" => a.modes = value()?.split(',').map(str::to_string).collect(),
            "--max-tokens" => a.max_tokens = value()?.parse().map_err(|e| format!("{e}"))?,
            "--max-plan-steps" => {
                a.max_plan_steps = Some(value()?.parse().map_err(|e| format!("{e}"))?)
            }
            "--temperature" => a.temperature = value()?.parse().map_err(|e| format!("{e}"))?,
            "--timeout-ms" => a.timeout_ms = value()?.parse().map_err(|e| format!("{e}"))?,
            "--csv" => a.csv = Some(value()?.into()),
            "--limit" => a.limit = value()?.parse().map_err(|e| format!("{e}"))?,
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if a.tasks.as_os_str().is_empty() {
        return Err("--tasks is required".into());
    }
    Ok(a)
}

/// The provider, configured as the daemon would be from an oracle.toml with these lines.
fn client(a: &Args, mode: &str) -> Result<ProviderClient, String> {
    let structured = match mode {
        "none" => String::new(),
        m => format!("structured = {m:?}\n"),
    };
    let text = format!(
        "channel = \"c\"\nconnection_file = \"unused.json\"\ncheckpoint_file = \"unused\"\n\
         [[providers]]\nname = \"smollm2\"\nbase_url = {:?}\nmodel = {:?}\ntemperature = {}\n\
         max_tokens = {}\ntimeout_ms = {}\nmax_retries = 0\n{structured}",
        a.url, a.model, a.temperature, a.max_tokens, a.timeout_ms
    );
    let config = Config::from_toml(&text, Path::new(".")).map_err(|e| e.to_string())?;
    ProviderClient::from_config(&config.providers[0], 0).map_err(|e| e.to_string())
}

fn median(sorted: &[u64]) -> u64 {
    match sorted.len() {
        0 => 0,
        n if n % 2 == 1 => sorted[n / 2],
        n => (sorted[n / 2 - 1] + sorted[n / 2]) / 2,
    }
}

fn csv_field(text: &str) -> String {
    format!("\"{}\"", text.replace('"', "\"\""))
}

#[tokio::main]
async fn main() -> Result<(), String> {
    let a = args()?;
    let mut catalog = Catalog::skillchain_rtd();
    catalog.max_plan_steps = a.max_plan_steps.or(catalog.max_plan_steps);
    catalog.validate().map_err(|e| e.to_string())?;
    let conditions = Conditions::skillchain_rtd();
    let template = match &a.template {
        Some(p) => Some(std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?),
        None => None,
    };
    let mut reader = csv::Reader::from_path(&a.tasks).map_err(|e| e.to_string())?;
    let mut tasks = Vec::new();
    for row in reader.records().take(a.limit) {
        let row = row.map_err(|e| e.to_string())?;
        let truth = parse_plan(&row[2], &catalog).map_err(|e| format!("task {}: {e}", &row[0]))?;
        tasks.push((row[0].to_string(), row[1].trim().to_string(), truth));
    }
    let mut rows = vec!["mode,id,valid,feasible,exact,latency_ms,answer,reason".to_string()];
    println!("| structured | valid plans | feasible | exactly right | median latency | slowest |");
    println!("| --- | --- | --- | --- | --- | --- |");
    for mode in &a.modes {
        let provider = client(&a, mode)?;
        let (mut valid, mut feasible, mut exact) = (0, 0, 0);
        let mut latencies = Vec::new();
        for (id, intent, truth) in &tasks {
            let prompt = render(&catalog, &conditions, template.as_deref(), intent);
            let deadline = Instant::now() + Duration::from_millis(a.timeout_ms);
            let result = provider.ask(&prompt, &catalog, deadline).await;
            let (answer, latency, reason, ok) = match &result {
                ProviderResult::Answered {
                    raw, latency_ms, ..
                } => match parse_answer(raw, &catalog, &conditions) {
                    Ok(plan) => (raw.clone(), *latency_ms, String::new(), Some(plan)),
                    Err(e) => {
                        if matches!(e, AnswerError::Infeasible(_)) {
                            valid += 1;
                        }
                        (raw.clone(), *latency_ms, e.to_string(), None)
                    }
                },
                ProviderResult::Missing {
                    kind,
                    detail,
                    latency_ms,
                } => (
                    String::new(),
                    *latency_ms,
                    format!("{}: {detail}", kind.label()),
                    None,
                ),
            };
            let right = ok.as_ref().is_some_and(|p| p == truth);
            if ok.is_some() {
                valid += 1;
                feasible += 1;
            }
            exact += usize::from(right);
            latencies.push(latency);
            let is_valid = ok.is_some() || reason.starts_with("infeasible");
            rows.push(format!(
                "{mode},{id},{is_valid},{},{right},{latency},{},{}",
                ok.is_some(),
                csv_field(&answer),
                csv_field(&reason)
            ));
            eprintln!(
                "{mode} task {id}: {latency} ms, {}: {answer:?}",
                if right {
                    "right"
                } else if ok.is_some() {
                    "feasible"
                } else if is_valid {
                    "infeasible"
                } else {
                    "invalid"
                }
            );
        }
        latencies.sort_unstable();
        let n = tasks.len();
        println!(
            "| {mode} | {valid}/{n} | {feasible}/{n} | {exact}/{n} | {:.1} s | {:.1} s |",
            median(&latencies) as f64 / 1000.0,
            latencies.last().copied().unwrap_or(0) as f64 / 1000.0
        );
    }
    if let Some(path) = &a.csv {
        std::fs::write(path, rows.join("\n") + "\n").map_err(|e| e.to_string())?;
    }
    Ok(())
}

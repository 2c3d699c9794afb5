//! Asks one OpenAI-compatible provider for every task of a tasks file, as the daemon asks it
//! (`round::ask_with_feedback`: the prompt `prompt::render` makes, and with feedback rounds the
//! rejected answer and the checker's reason appended), once per `structured` mode and number of
//! feedback rounds given, and prints per pair: valid plans, feasible plans, exactly right,
//! questions asked, median and slowest latency; one CSV row per answer goes to `--csv`.
//! Used by `benchmarks/real-model.sh --structured` (see benchmarks/results/real-model/structured.md).
//!
//!   cargo run -p skillchain-oracle --example structured_bench -- \
//!     --url http://127.0.0.1:8088/v1 --tasks TASKS.csv [--template PROMPT.txt] \
//!     [--modes none,json_object,grammar] [--feedback 0,1] [--max-tokens 256] [--max-plan-steps 20]
//!     [--csv OUT.csv]
//!     [--limit N (the first N tasks)]

use skillchain_oracle::config::Config;
use skillchain_oracle::provider::{Provider, ProviderResult};
use skillchain_oracle::round::ask_with_feedback;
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
    feedback: Vec<u32>,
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
        feedback: vec![0],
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
            "--feedback" => {
                a.feedback = value()?
                    .split(',')
                    .map(|n| n.parse().map_err(|e| format!("--feedback {n}: {e}")))
                    .collect::<Result<_, _>>()?
            }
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
fn provider(a: &Args, mode: &str) -> Result<Provider, String> {
    let structured = match mode {
        "none" => String::new(),
        m => format!("structured = {m:?}\n"),
    };
    let template = match &a.template {
        Some(path) => format!("prompt_template = {:?}\n", path.display().to_string()),
        None => String::new(),
    };
    let text = format!(
        "channel = \"c\"\nconnection_file = \"unused.json\"\ncheckpoint_file = \"unused\"\n\
         [[providers]]\nname = \"smollm2\"\nbase_url = {:?}\nmodel = {:?}\ntemperature = {}\n\
         max_tokens = {}\ntimeout_ms = {}\nmax_retries = 0\n{structured}{template}",
        a.url, a.model, a.temperature, a.max_tokens, a.timeout_ms
    );
    let config = Config::from_toml(&text, Path::new(".")).map_err(|e| e.to_string())?;
    Provider::from_config(&config.providers[0], 0).map_err(|e| e.to_string())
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
    let mut reader = csv::Reader::from_path(&a.tasks).map_err(|e| e.to_string())?;
    let mut tasks = Vec::new();
    for row in reader.records().take(a.limit) {
        let row = row.map_err(|e| e.to_string())?;
        let truth = parse_plan(&row[2], &catalog).map_err(|e| format!("task {}: {e}", &row[0]))?;
        tasks.push((row[0].to_string(), row[1].trim().to_string(), truth));
    }
    let mut rows = vec![
        "mode,feedback_rounds,id,valid,feasible,exact,attempts,latency_ms,answer,reason"
            .to_string(),
    ];
    println!("| structured | feedback rounds | valid plans | feasible | exactly right | questions | median latency | slowest |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for (mode, rounds) in a
        .modes
        .iter()
        .flat_map(|m| a.feedback.iter().map(move |&r| (m, r)))
    {
        let provider = provider(&a, mode)?;
        let (mut valid, mut feasible, mut exact, mut questions) = (0, 0, 0, 0);
        let mut latencies = Vec::new();
        for (id, intent, truth) in &tasks {
            let deadline = Instant::now() + Duration::from_millis(a.timeout_ms);
            let result =
                ask_with_feedback(&provider, (&catalog, &conditions), intent, rounds, deadline)
                    .await;
            let (answer, latency, reason, ok, attempts) = match &result {
                ProviderResult::Answered {
                    raw,
                    latency_ms,
                    attempts,
                } => match parse_answer(raw, &catalog, &conditions) {
                    Ok(plan) => (
                        raw.clone(),
                        *latency_ms,
                        String::new(),
                        Some(plan),
                        *attempts,
                    ),
                    Err(e) => {
                        if matches!(e, AnswerError::Infeasible(_)) {
                            valid += 1;
                        }
                        (raw.clone(), *latency_ms, e.to_string(), None, *attempts)
                    }
                },
                missing @ ProviderResult::Missing { .. } => (
                    String::new(),
                    missing.latency_ms(),
                    missing.missing_reason().unwrap_or_default(),
                    None,
                    1,
                ),
            };
            questions += attempts;
            let right = ok.as_ref().is_some_and(|p| p == truth);
            if ok.is_some() {
                valid += 1;
                feasible += 1;
            }
            exact += usize::from(right);
            latencies.push(latency);
            let is_valid = ok.is_some() || reason.starts_with("infeasible");
            rows.push(format!(
                "{mode},{rounds},{id},{is_valid},{},{right},{attempts},{latency},{},{}",
                ok.is_some(),
                csv_field(&answer),
                csv_field(&reason)
            ));
            eprintln!(
                "{mode} feedback {rounds} task {id}: {latency} ms, {attempts} asked, {}: {answer:?}",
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
            "| {mode} | {rounds} | {valid}/{n} | {feasible}/{n} | {exact}/{n} | {questions} | {:.1} s | {:.1} s |",
            median(&latencies) as f64 / 1000.0,
            latencies.last().copied().unwrap_or(0) as f64 / 1000.0
        );
    }
    if let Some(path) = &a.csv {
        std::fs::write(path, rows.join("\n") + "\n").map_err(|e| e.to_string())?;
    }
    Ok(())
}

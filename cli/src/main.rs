//! `skillchain`: the SkillChain command line — offline evaluation of LLM oracle rounds on the
//! SkillChain-RTD benchmark, simulated providers, and the demo.

mod data;
mod eval;
mod plots;
mod simulate;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use skillchain_plan::{Catalog, Exact, Lcs, Similarity, TfIdf};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "skillchain",
    version,
    about = "Decentralized LLM-planned multi-robot work: evaluation, simulation, demo"
)]
struct Cli {
    /// Skill catalog (JSON); the paper's fleet when omitted.
    #[arg(long, global = true, value_name = "FILE")]
    catalog: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the oracle round by round over model outputs and write the paper's result files.
    Eval {
        /// Tasks CSV: ID,Task,Decomposition (the decomposition is the ground truth).
        #[arg(long, value_name = "FILE")]
        tasks: PathBuf,
        /// Folder with one llm_<model>.csv per provider (ID,Task,Decomposition,Latency).
        #[arg(long, value_name = "DIR")]
        outputs: PathBuf,
        #[arg(long, value_enum, default_value_t = MethodArg::Lcs)]
        method: MethodArg,
        /// Where to write pairwise_<method>/ and similarity_<method>.csv.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Also draw the paper's figures (PNG and SVG) with their tables (README.md) into DIR.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// The task whose pairwise matrices are drawn (the first task when it is not evaluated).
        #[arg(long, value_name = "ID", default_value = plots::DEFAULT_HEATMAP_TASK)]
        heatmap_task: String,
        #[command(flatten)]
        sbert: SbertArgs,
    },
    /// Write llm_<NAME>.csv files answered by simulated providers (marked as simulated).
    Simulate {
        #[arg(long, value_name = "FILE")]
        tasks: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// NAME=PERSONA[:options], repeatable. PERSONA is benign or adversarial; options:
        /// error=RATE (benign), latency=MS (median), sigma=SPREAD.
        #[arg(long = "provider", value_name = "NAME=PERSONA", required = true)]
        providers: Vec<simulate::ProviderArg>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Offline demo: three benign providers and one adversary answer every task, then every
    /// method aggregates them; prints who was trusted and whether the plans were right, and
    /// draws the paper's figures into OUT/plots.
    Demo {
        #[arg(long, value_name = "FILE")]
        tasks: PathBuf,
        #[arg(long, value_name = "DIR", default_value = "out/demo")]
        out: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        sbert: SbertArgs,
    },
}

#[derive(clap::Args)]
struct SbertArgs {
    /// Folder of the all-MiniLM-L6-v2 model for the sbert method (scripts/fetch-sbert-model.sh fills the default).
    #[arg(long, value_name = "DIR", default_value_os_t = skillchain_sbert::default_model_dir())]
    sbert_model: PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Lcs,
    Tfidf,
    Sbert,
    Exact,
    /// lcs, tfidf, exact, and sbert when its model is installed.
    All,
}

impl MethodArg {
    fn similarities(self, sbert_model: &Path) -> Result<Vec<Box<dyn Similarity>>> {
        let sbert = || skillchain_sbert::SbertSimilarity::load(sbert_model);
        Ok(match self {
            MethodArg::Lcs => vec![Box::new(Lcs)],
            MethodArg::Tfidf => vec![Box::new(TfIdf)],
            MethodArg::Exact => vec![Box::new(Exact)],
            MethodArg::Sbert => vec![Box::new(sbert()?)],
            MethodArg::All => {
                let mut all: Vec<Box<dyn Similarity>> = vec![Box::new(Lcs), Box::new(TfIdf)];
                match sbert() {
                    Ok(s) => all.push(Box::new(s)),
                    Err(e) => eprintln!("note: sbert left out: {e}"),
                }
                all.push(Box::new(Exact));
                all
            }
        })
    }
}

fn load_catalog(path: Option<&Path>) -> Result<Catalog> {
    match path {
        None => Ok(Catalog::skillchain_rtd()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read catalog {}", p.display()))?;
            Catalog::from_json(&text).with_context(|| format!("catalog {}", p.display()))
        }
    }
}

fn run_eval(
    tasks: &Path,
    outputs: &Path,
    method: MethodArg,
    sbert_model: &Path,
    out: &Path,
    plots: Option<(&Path, &str)>,
    catalog: &Catalog,
) -> Result<()> {
    let tasks = data::read_tasks(tasks)?;
    let outputs = data::read_outputs(outputs, &tasks)?;
    let included = eval::included_tasks(&tasks, &outputs);
    if included.len() < tasks.len() {
        eprintln!(
            "note: {} of {} tasks are answered by every model; the others are left out",
            included.len(),
            tasks.len()
        );
    }
    let truths = eval::ground_truths(&included, catalog)?;
    let runs = method
        .similarities(sbert_model)?
        .iter()
        .map(|s| eval::run_method(&included, &truths, &outputs, catalog, s.as_ref()))
        .collect::<Result<Vec<_>>>()?;
    let mut files: data::Files = runs.iter().flat_map(|r| r.files()).collect();
    files.push((
        PathBuf::from("summary.json"),
        serde_json::to_string_pretty(&runs).context("summary")?,
    ));
    data::write_atomically(out, &files)?;
    for run in &runs {
        println!(
            "\n{} — {} tasks, {} providers\n{}",
            run.method,
            run.rounds.len(),
            run.providers.len(),
            run.table()
        );
    }
    println!("\nlatency\n{}", eval::latency_table(&included, &outputs));
    println!("\n{}", eval::comparison_table(&runs));
    println!("\nwrote {} files under {}", files.len(), out.display());
    if let Some((dir, heatmap_task)) = plots {
        let n = plots::write(dir, &included, &outputs, &runs, heatmap_task)?;
        println!("wrote {n} figure files and tables under {}", dir.display());
    }
    Ok(())
}

fn run_simulate(
    tasks: &Path,
    out: &Path,
    providers: &[simulate::ProviderArg],
    seed: u64,
    catalog: &Catalog,
) -> Result<()> {
    let tasks = data::read_tasks(tasks)?;
    let all: Vec<&data::Task> = tasks.iter().collect();
    let truths = eval::ground_truths(&all, catalog)?;
    let files = simulate::simulate(&tasks, &truths, providers, seed, catalog)?;
    data::write_atomically(out, &files)?;
    println!(
        "wrote {} simulated provider files ({} tasks each) to {}",
        files.len(),
        tasks.len(),
        out.display()
    );
    Ok(())
}

/// The demo's providers: the paper's four models, with Claude as the adversary as in the paper.
const DEMO_PROVIDERS: [&str; 4] = [
    "gpt-4o-mini=benign:error=0.05,latency=1900",
    "gemini-2.5-flash=benign:error=0.05,latency=1600",
    "mistral-large=benign:error=0.1,latency=2300",
    "claude-sonnet-4.5=adversarial:latency=2100",
];

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // The whole chain on one line, without a backtrace: this is read by people.
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let catalog = load_catalog(cli.catalog.as_deref())?;
    match cli.command {
        Command::Eval {
            tasks,
            outputs,
            method,
            out,
            plots,
            heatmap_task,
            sbert,
        } => run_eval(
            &tasks,
            &outputs,
            method,
            &sbert.sbert_model,
            &out,
            plots.as_deref().map(|dir| (dir, heatmap_task.as_str())),
            &catalog,
        ),
        Command::Simulate {
            tasks,
            out,
            providers,
            seed,
        } => run_simulate(&tasks, &out, &providers, seed, &catalog),
        Command::Demo {
            tasks,
            out,
            seed,
            sbert,
        } => {
            let providers = DEMO_PROVIDERS
                .iter()
                .map(|p| p.parse())
                .collect::<Result<Vec<_>>>()?;
            let outputs = out.join("outputs");
            run_simulate(&tasks, &outputs, &providers, seed, &catalog)?;
            run_eval(
                &tasks,
                &outputs,
                MethodArg::All,
                &sbert.sbert_model,
                &out.join("eval"),
                Some((&out.join("plots"), plots::DEFAULT_HEATMAP_TASK)),
                &catalog,
            )
        }
    }
}

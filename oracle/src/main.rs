//! `skillchain-oracle`: the oracle daemon (`run`), a config checker (`check-config`) and the
//! simulated provider server (`stand-in`).

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use skillchain_client::ConnectionFile;
use skillchain_oracle::config::Config;
use skillchain_oracle::daemon::Daemon;
use skillchain_oracle::metrics::{self, Metrics};
use skillchain_oracle::seam::ChannelOracleNodeLedger;
use skillchain_oracle::standin::{load_tasks, StandInOptions, StandInServer, Tasks};
use skillchain_plan::Catalog;
use skillchain_sim::PersonaSpec;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "skillchain-oracle",
    version,
    about = "SkillChain's oracle daemon and its stand-in provider"
)]
struct Cli {
    /// Log JSON lines instead of text.
    #[arg(long, global = true)]
    json_logs: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the daemon against the Fabric network of the config's connection file.
    Run {
        #[arg(long, env = "SKILLCHAIN_ORACLE_CONFIG")]
        config: PathBuf,
    },
    /// Load a config and print it as the daemon understands it (secrets never shown).
    CheckConfig {
        #[arg(long, env = "SKILLCHAIN_ORACLE_CONFIG")]
        config: PathBuf,
    },
    /// Serve a simulated OpenAI-compatible provider (not an LLM; every answer says so).
    StandIn {
        /// Loopback address to listen on.
        #[arg(long, default_value = "127.0.0.1:8700")]
        listen: SocketAddr,
        /// Persona: benign[:error=R,latency=MS,sigma=S] or adversarial[:latency=MS,...]; either
        /// with method=retrieval plans text the tasks file lacks by adapting its nearest task.
        #[arg(long, default_value = "benign")]
        persona: PersonaSpec,
        /// Name of the persona's random stream (use the provider name).
        #[arg(long, default_value = "stand-in")]
        name: String,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Tasks CSV (ID,Task,Decomposition) with the ground truth, looked up by request text.
        #[arg(long, env = "SKILLCHAIN_RTD_TASKS")]
        tasks: Option<PathBuf>,
        /// Fixed delay before each answer, in ms.
        #[arg(long, default_value_t = 0)]
        latency: u64,
        /// Also wait the persona's simulated latency.
        #[arg(long)]
        persona_latency: bool,
        #[arg(long, default_value_t = 0.0)]
        fail_rate_500: f64,
        #[arg(long, default_value_t = 0.0)]
        rate_429: f64,
        /// Retry-After of the 429 answers, in seconds.
        #[arg(long, default_value_t = 1)]
        retry_after: u64,
        /// Share of requests that hang for --hang-ms before being answered.
        #[arg(long, default_value_t = 0.0)]
        timeout_rate: f64,
        #[arg(long, default_value_t = 120_000)]
        hang_ms: u64,
        #[arg(long, default_value_t = 0.0)]
        garbage_rate: f64,
    },
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    skillchain_client::service::init_logs(cli.json_logs);
    match cli.command {
        Command::Run { config } => run(config).await,
        Command::CheckConfig { config } => {
            let config = Config::load(&config)?;
            println!("{config:#?}");
            println!("quorum: {} of {}", config.quorum(), config.providers.len());
            Ok(())
        }
        Command::StandIn {
            listen,
            persona,
            name,
            seed,
            tasks,
            latency,
            persona_latency,
            fail_rate_500,
            rate_429,
            retry_after,
            timeout_rate,
            hang_ms,
            garbage_rate,
        } => {
            if !listen.ip().is_loopback() {
                bail!("--listen {listen}: the stand-in serves on loopback addresses only");
            }
            let tasks = match tasks {
                Some(path) => {
                    load_tasks(&path, &Catalog::skillchain_rtd()).map_err(anyhow::Error::msg)?
                }
                None => Tasks::new(),
            };
            let mut options = StandInOptions::new(persona, tasks);
            options.name = name;
            options.seed = seed;
            options.latency_ms = latency;
            options.persona_latency = persona_latency;
            options.fail_rate_500 = fail_rate_500;
            options.rate_429 = rate_429;
            options.retry_after_secs = retry_after;
            options.timeout_rate = timeout_rate;
            options.hang_ms = hang_ms;
            options.garbage_rate = garbage_rate;
            options.validate().map_err(anyhow::Error::msg)?;
            let listener = tokio::net::TcpListener::bind(listen)
                .await
                .with_context(|| format!("cannot listen on {listen}"))?;
            let known = options.tasks.len();
            let server = StandInServer::start(listener, options)?;
            tracing::info!(base_url = %server.base_url(), tasks = known, "stand-in provider (SIMULATED, not an LLM) listening");
            tokio::select! {
                _ = server.wait() => {}
                _ = skillchain_client::service::terminated() => tracing::info!("stand-in stopped"),
            }
            Ok(())
        }
    }
}

async fn run(config_path: PathBuf) -> anyhow::Result<()> {
    let config = Config::load(&config_path)?;
    let connection = ConnectionFile::load(&config.connection_file)
        .map_err(|e| anyhow::anyhow!("config field `connection_file`: {e}"))?;
    let ledger = ChannelOracleNodeLedger::connect(
        &connection,
        &config.channel,
        &config.oracle_chaincode,
        &config.planner_chaincode,
    )
    .await?;
    let metrics = Metrics::new();
    let daemon = Daemon::new(&config, Arc::new(ledger), metrics.clone())?;
    let (listener, bound) = metrics::bind(config.metrics_address)
        .await
        .with_context(|| {
            format!(
                "config field `metrics_address`: cannot listen on {}",
                config.metrics_address
            )
        })?;
    let metrics_task = tokio::spawn(metrics::serve(listener, metrics));
    tracing::info!(metrics = %bound, providers = config.providers.len(), quorum = config.quorum(), "oracle daemon started");
    let (shutdown, signals) =
        skillchain_client::service::shutdown_on_termination("finishing the current step");
    let result = daemon.run(shutdown).await;
    signals.abort();
    metrics_task.abort();
    result.context("checkpoint")
}

//! The oracle daemon on a live network, in this process with stand-in providers (three benign,
//! one adversarial) as oracle1: intents planned per second with the stand-ins answering after
//! 2 s, at 1, 4 and 16 rounds at once (`concurrent_rounds`); then, with the stand-ins answering at
//! once and one round at a time, SubmitIntent committed → PlanCommitted heard and the daemon's
//! own stages (its `skillchain_oracle_stage_seconds` samples). `--committee` compares instead the
//! two oracle modes, one intent at a time in the same run: report mode (one daemon) and
//! committee mode (four daemons, oracle1 … oracle4, each the node of one provider), end to end
//! and in committed transactions per intent.
//!
//! `--flood N` measures instead another user's intents, one at a time, beside one requester
//! submitting N intents through 16 clients, against a quiet run (issue #32: the quota's defaults,
//! 50 PENDING requests and 50 RUNNING jobs a requester, bound what one user takes).
//!
//!   oracle-throughput [--network DIR] [--rounds 1,4,16] [--intents 32] [--latency-only] [--committee] [--flood N] [--label TEXT]
//!
//! Prints Markdown tables. No robot DApp runs: the plans' jobs wait for robots, which changes
//! nothing the oracle does.

use anyhow::{bail, Context, Result};
use clap::Parser;
use skillchain_api::{events, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::retry::submit_for_a_person;
use skillchain_client::Follower;
use skillchain_client::{CallError, FabricClient, LedgerEvent};
use skillchain_live::pipeline::{tasks, Pipeline, PROVIDERS};
use skillchain_live::{tasks_path, LiveNetwork, CHANNEL};
use skillchain_oracle::config::Config;
use skillchain_oracle::daemon::Daemon;
use skillchain_oracle::metrics::Metrics;
use skillchain_oracle::seam::ChannelOracleNodeLedger;
use skillchain_oracle::standin::{load_tasks, StandInOptions, StandInServer};
use skillchain_plan::Catalog;
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Parser)]
struct Args {
    /// The network's state folder (default: $SKILLCHAIN_NETWORK_DIR, else out/network).
    #[arg(long, value_name = "DIR")]
    network: Option<PathBuf>,
    /// `concurrent_rounds` settings to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16")]
    rounds: Vec<usize>,
    /// Intents per throughput measurement.
    #[arg(long, default_value_t = 32)]
    intents: usize,
    /// Intents of the latency measurement (one at a time).
    #[arg(long, default_value_t = 20)]
    latency_intents: usize,
    /// Only the latency measurement.
    #[arg(long)]
    latency_only: bool,
    /// Only the comparison of report and committee mode.
    #[arg(long)]
    committee: bool,
    /// Only another user's latency beside a flood of this many intents by one requester
    /// (against a quiet run first; the requester quota's defaults hold).
    #[arg(long, value_name = "N")]
    flood: Option<usize>,
    /// Names the network in the tables (e.g. its BatchTimeout).
    #[arg(long, default_value = "")]
    label: String,
}

/// The daemon and its stand-ins, stopped by [`Running::stop`].
struct Running {
    stand_ins: Vec<StandInServer>,
    stop: tokio::sync::watch::Sender<bool>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
    metrics: Arc<Metrics>,
    _dir: tempfile::TempDir,
}

impl Running {
    /// The daemon as `oracle` with its own four stand-ins.
    async fn start(
        net: &LiveNetwork,
        latency_ms: u64,
        rounds: usize,
        oracle: &str,
    ) -> Result<Running> {
        let tasks =
            load_tasks(&tasks_path(), &Catalog::skillchain_rtd()).map_err(anyhow::Error::msg)?;
        let mut stand_ins = Vec::new();
        let mut providers = String::new();
        for (name, model, persona) in PROVIDERS {
            let mut options =
                StandInOptions::new(persona.parse().map_err(anyhow::Error::msg)?, tasks.clone());
            options.name = name.into();
            options.latency_ms = latency_ms;
            let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
            let server = StandInServer::start(listener, options).map_err(anyhow::Error::msg)?;
            providers += &format!(
                "[[providers]]\nname = \"{name}\"\nmodel = \"{model}\"\nbase_url = \"{}\"\ntimeout_ms = 10000\n\n",
                server.base_url()
            );
            stand_ins.push(server);
        }
        let dir = tempfile::tempdir()?;
        let text = format!(
            "channel = \"{CHANNEL}\"\nconnection_file = {:?}\ncheckpoint_file = {:?}\nmetrics_address = \"127.0.0.1:0\"\nconcurrent_rounds = {rounds}\n\n{providers}",
            net.connection_path("oracle", oracle).display().to_string(),
            dir.path().join("checkpoint.json").display().to_string(),
        );
        let config = Config::from_toml(&text, dir.path()).context("the daemon's config")?;
        let ledger = ChannelOracleNodeLedger::connect(
            &net.connection("oracle", oracle),
            CHANNEL,
            ORACLE_CHAINCODE,
            PLANNER_CHAINCODE,
        )
        .await
        .with_context(|| format!("{oracle}'s gateway"))?;
        let metrics = Metrics::new();
        let daemon = Daemon::new(&config, Arc::new(ledger), metrics.clone())?;
        let (stop, shutdown) = tokio::sync::watch::channel(false);
        let task = tokio::spawn(async move { daemon.run(shutdown).await });
        Ok(Running {
            stand_ins,
            stop,
            task,
            metrics,
            _dir: dir,
        })
    }

    async fn stop(self) -> Result<()> {
        let _ = self.stop.send(true);
        self.task.await.context("the daemon panicked")??;
        for s in self.stand_ins {
            s.stop().await;
        }
        Ok(())
    }
}

/// Waits until a `PlanCommitted` for each of `ids` was heard; when each was heard.
async fn heard_plans(
    events: &mut Follower<'_>,
    ids: &HashSet<String>,
    limit: Duration,
) -> Result<Vec<(String, Instant)>> {
    let mut heard = Vec::new();
    let deadline = tokio::time::Instant::now() + limit;
    while heard.len() < ids.len() {
        let (_, event): (usize, LedgerEvent) = tokio::time::timeout_at(deadline, events.next())
            .await
            .context("not every intent was planned in time")?
            .context("the event stream ended")?;
        if event.name != events::PLAN_COMMITTED {
            continue;
        }
        let payload: serde_json::Value = serde_json::from_slice(&event.payload)?;
        let id = payload["requestId"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        if ids.contains(&id) {
            heard.push((id, Instant::now()));
        }
    }
    Ok(heard)
}

async fn submit(user: &FabricClient, intent: &str) -> Result<String> {
    let payload = user
        .submit(
            ORACLE_CHAINCODE,
            skillchain_api::oracle::SUBMIT_INTENT,
            &[intent],
        )
        .await
        .context(skillchain_api::oracle::SUBMIT_INTENT)?;
    let request: serde_json::Value = serde_json::from_slice(&payload)?;
    Ok(request["id"].as_str().context("no request id")?.to_string())
}

/// Intents planned per second with `rounds` rounds at once, the stand-ins answering after 2 s.
async fn throughput(net: &LiveNetwork, rounds: usize, count: usize) -> Result<f64> {
    let running = Running::start(net, 2000, rounds, "oracle1").await?;
    let user = net.client("users", "user1").await;
    let mut events = Follower::open(&user, [(ORACLE_CHAINCODE, None)]).await?;
    let work = tasks(30);
    let started = Instant::now();
    let mut submitting = tokio::task::JoinSet::new();
    for i in 0..count {
        let (user, intent) = (user.clone(), work[i % work.len()].0.clone());
        submitting.spawn(async move { submit(&user, &intent).await });
    }
    let mut ids = HashSet::new();
    while let Some(id) = submitting.join_next().await {
        ids.insert(id??);
    }
    let heard = heard_plans(&mut events, &ids, Duration::from_secs(600)).await?;
    let last = heard.iter().map(|(_, t)| *t).max().unwrap_or(started);
    running.stop().await?;
    Ok(count as f64 / (last - started).as_secs_f64())
}

fn percentiles(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    (at(0.5), at(0.95))
}

fn ms((p50, p95): (f64, f64)) -> String {
    format!("{:.1} / {:.1} ms", p50 * 1000.0, p95 * 1000.0)
}

/// `count` intents of `user`, one at a time: each one's SubmitIntent committed → PlanCommitted
/// heard, in seconds.
async fn one_at_a_time(user: &FabricClient, count: usize, limit: Duration) -> Result<Vec<f64>> {
    let mut events = Follower::open(user, [(ORACLE_CHAINCODE, None)]).await?;
    let work = tasks(30);
    let mut end_to_end = Vec::new();
    for i in 0..count {
        let id = submit(user, &work[i % work.len()].0).await?;
        let committed = Instant::now();
        let heard = heard_plans(&mut events, &HashSet::from([id]), limit).await?;
        end_to_end.push((heard[0].1 - committed).as_secs_f64());
    }
    Ok(end_to_end)
}

/// One intent at a time, the stand-ins answering at once: the latency table's rows.
async fn latency(net: &LiveNetwork, count: usize, label: &str) -> Result<String> {
    let running = Running::start(net, 0, 1, "oracle1").await?;
    let user = net.client("users", "user1").await;
    let end_to_end = one_at_a_time(&user, count, Duration::from_secs(60)).await?;
    let metrics = running.metrics.clone();
    running.stop().await?;
    let samples = |stage: &str| metrics.stage_samples(stage);
    let providers = samples("providers");
    let overhead: Vec<f64> = samples("event_to_submit")
        .iter()
        .zip(&providers)
        .map(|(total, asked)| total - asked)
        .collect();
    let submit = samples("submit");
    let delivery: Vec<f64> = end_to_end
        .iter()
        .zip(samples("event_to_submit").iter().zip(&submit))
        .map(|(e2e, (before, sub))| e2e - before - sub)
        .collect();
    Ok(format!(
        "| {label} | {count} | {} | {} | {} | {} | {} |",
        ms(percentiles(end_to_end.clone())),
        ms(percentiles(providers)),
        ms(percentiles(overhead)),
        ms(percentiles(submit)),
        ms(percentiles(delivery)),
    ))
}

const NODES: [&str; 4] = ["oracle1", "oracle2", "oracle3", "oracle4"];

/// The identity that floods (`--flood`), enrolled by `network.sh enroll` for this run.
const FLOODER: &str = "bench-flooder";
/// Clients the flood submits through at once.
const FLOOD_CLIENTS: usize = 16;

/// How a flood of intents fared: accepted, refused at the requester's quota, invalidated by read
/// conflicts every time it was submitted, failed otherwise.
#[derive(Default)]
struct Flood {
    accepted: usize,
    refused: usize,
    conflicts: usize,
    failed: usize,
}

/// `count` intents of `FLOODER`, [`FLOOD_CLIENTS`] at a time, each submitted again after a read
/// conflict as the clients' own commands do (the flooder's submissions collide with each other:
/// its quota reads its own open requests).
async fn flood(flooder: FabricClient, count: usize) -> Flood {
    let work = tasks(30);
    let mut outcome = Flood::default();
    let mut submitting = tokio::task::JoinSet::new();
    for i in 0..count {
        while submitting.len() >= FLOOD_CLIENTS {
            tally(&mut outcome, submitting.join_next().await);
        }
        let (flooder, intent) = (
            flooder.clone(),
            format!("{} (flood {i})", work[i % work.len()].0),
        );
        submitting.spawn(async move {
            let function = skillchain_api::oracle::SUBMIT_INTENT;
            submit_for_a_person(&flooder, ORACLE_CHAINCODE, function, &[&intent]).await
        });
    }
    while !submitting.is_empty() {
        tally(&mut outcome, submitting.join_next().await);
    }
    outcome
}

fn tally(
    outcome: &mut Flood,
    joined: Option<Result<Result<Vec<u8>, CallError>, tokio::task::JoinError>>,
) {
    match joined {
        Some(Ok(Ok(_))) => outcome.accepted += 1,
        Some(Ok(Err(e)))
            if e.refusal()
                .is_some_and(|m| m.contains(skillchain_api::oracle::SET_REQUEST_QUOTA)) =>
        {
            outcome.refused += 1
        }
        Some(Ok(Err(e))) if e.is_conflict() => outcome.conflicts += 1,
        _ => outcome.failed += 1,
    }
}

/// `count` intents of user2, one at a time, with the daemon at 4 rounds at once, while
/// `FLOODER` submits `flooded` intents as fast as [`FLOOD_CLIENTS`] clients can (0: a quiet
/// run): the table's row.
async fn beside_a_flood(net: &LiveNetwork, count: usize, flooded: usize) -> Result<String> {
    let running = Running::start(net, 0, 4, "oracle1").await?;
    let user = net.client("users", "user2").await;
    let flooding = tokio::spawn(flood(net.client("users", FLOODER).await, flooded));
    let end_to_end = one_at_a_time(&user, count, Duration::from_secs(300)).await;
    let outcome = flooding.await.context("the flood panicked")?;
    running.stop().await?;
    Ok(format!(
        "| {} | {count} | {} | {flooded} | {} | {} | {} | {} |",
        if flooded == 0 { "quiet" } else { "flood" },
        ms(percentiles(end_to_end?)),
        outcome.accepted,
        outcome.refused,
        outcome.conflicts,
        outcome.failed
    ))
}

/// One intent at a time, the stand-ins answering at once, with the daemons of `oracles`: the end
/// to end times and the oracle chaincode's committed transactions per intent (its SubmitIntent
/// and every transaction with an event about it: each committed oracle transaction has one).
async fn mode_row(net: &LiveNetwork, oracles: &[&str], count: usize, mode: &str) -> Result<String> {
    let mut running = Vec::new();
    for oracle in oracles {
        running.push(Running::start(net, 0, 1, oracle).await?);
    }
    let user = net.client("users", "user1").await;
    let mut events = Follower::open(&user, [(ORACLE_CHAINCODE, None)]).await?;
    let work = tasks(30);
    let (mut end_to_end, mut transactions) = (Vec::new(), 0);
    for i in 0..count {
        let id = submit(&user, &work[i % work.len()].0).await?;
        let committed = Instant::now();
        let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
        loop {
            let (_, event) = tokio::time::timeout_at(deadline, events.next())
                .await
                .context("the intent was not planned in time")?
                .context("the event stream ended")?;
            let payload: serde_json::Value = serde_json::from_slice(&event.payload)?;
            if payload["requestId"] == id.as_str() || payload["id"] == id.as_str() {
                transactions += 1;
                if event.name == events::PLAN_COMMITTED {
                    end_to_end.push(committed.elapsed().as_secs_f64());
                    break;
                }
            }
        }
    }
    for r in running {
        r.stop().await?;
    }
    Ok(format!(
        "| {mode} | {} | {count} | {} | {:.1} |",
        oracles.len(),
        ms(percentiles(end_to_end)),
        transactions as f64 / count as f64
    ))
}

/// Report mode, then committee mode (each provider bound to its own node), then report mode
/// again as the channel was.
async fn compare_modes(net: &LiveNetwork, count: usize) -> Result<()> {
    println!("| oracle mode | daemons | intents | SubmitIntent committed → PlanCommitted heard (p50 / p95) | committed oracle transactions per intent |");
    println!("|---|---:|---:|---:|---:|");
    println!(
        "{}",
        mode_row(net, &NODES[..1], count, "report (SubmitPlan)").await?
    );
    use skillchain_api::oracle::{REGISTER_ORACLE, SET_ORACLE_MODE};
    use skillchain_live::committee_change;
    for ((provider, model, _), oracle) in PROVIDERS.iter().zip(NODES) {
        committee_change(net, REGISTER_ORACLE, &[oracle, provider, model]).await?;
    }
    committee_change(net, SET_ORACLE_MODE, &["committee", "", "10", "10"]).await?;
    let row = mode_row(net, &NODES, count, "committee (commit, reveal, finalize)").await;
    committee_change(net, SET_ORACLE_MODE, &["report", "", "", ""]).await?;
    println!("{}", row?);
    Ok(())
}

#[tokio::main]
async fn main() -> Result<()> {
    let args = Args::parse();
    if args.rounds.contains(&0) || args.intents == 0 || args.latency_intents == 0 {
        bail!("--rounds, --intents and --latency-intents take positive numbers");
    }
    let net = match args.network {
        Some(dir) => LiveNetwork { dir },
        None => LiveNetwork::get(),
    };
    Pipeline::register_providers(&net).await;
    if args.committee {
        return compare_modes(&net, args.latency_intents).await;
    }
    if let Some(flooded) = args.flood {
        net.network_sh(&["enroll", "users", FLOODER, "client", "skillchain.role=user"]);
        println!("| run | user2's intents | SubmitIntent committed → PlanCommitted heard (p50 / p95) | flood intents | accepted | refused at the quota | invalidated 5 times (read conflicts) | failed otherwise |");
        println!("|---|---:|---:|---:|---:|---:|---:|---:|");
        println!("{}", beside_a_flood(&net, args.latency_intents, 0).await?);
        println!(
            "{}",
            beside_a_flood(&net, args.latency_intents, flooded).await?
        );
        return Ok(());
    }
    if !args.latency_only {
        println!("| concurrent_rounds | intents | planned per second | × one round at a time |");
        println!("|---:|---:|---:|---:|");
        let mut base = None;
        for &rounds in &args.rounds {
            let rate = throughput(&net, rounds, args.intents).await?;
            let base = *base.get_or_insert(rate);
            println!(
                "| {rounds} | {} | {rate:.2} | {:.1} |",
                args.intents,
                rate / base
            );
        }
        println!();
    }
    println!("| network | intents | SubmitIntent committed → PlanCommitted heard (p50 / p95) | providers' round | daemon's own time (event → SubmitPlan sent, less the round) | SubmitPlan sent → committed | the rest: event deliveries |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    println!(
        "{}",
        latency(&net, args.latency_intents, &args.label).await?
    );
    Ok(())
}

//! The whole pipeline across hosts with Toxiproxy on every link between them (`network.sh up
//! --hosts --links toxiproxy`), as processes where their orgs run them: the oracle daemon and its
//! stand-in providers on the oracle's host, the robot DApps on the fleet's, user1 in the root
//! namespace. For each one-way inter-host latency (`network.sh link all latency MS`), intents
//! one at a time: SubmitIntent committed → PlanCommitted heard (by user1), and step to step: one
//! step's completion stamp to the next's (the CompleteTask proposals' times; each step is 50 ms
//! of simulated work, the rest is the ledger's round trip between robot, peers and orderer).
//!
//!   hosts-latency [--network DIR] [--latencies 0,10,25,50,100] [--intents 5] [--label TEXT]
//!
//! Prints one Markdown table row per latency.

use anyhow::{bail, Context, Result};
use clap::Parser;
use skillchain_api::time::Timestamp;
use skillchain_live::pipeline::{finished_job, submit, tasks, Pipeline};
use skillchain_live::LiveNetwork;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tokio_stream::StreamExt;

#[derive(Parser)]
struct Args {
    /// The network's state folder (default: $SKILLCHAIN_NETWORK_DIR, else out/network).
    #[arg(long, value_name = "DIR")]
    network: Option<PathBuf>,
    /// One-way latencies of every inter-host link to measure at, in milliseconds.
    #[arg(long, value_delimiter = ',', default_value = "0,10,25,50,100")]
    latencies: Vec<u64>,
    /// Intents per latency, one at a time.
    #[arg(long, default_value_t = 5)]
    intents: usize,
    /// Names the network in the table (e.g. its consensus).
    #[arg(long, default_value = "")]
    label: String,
}

fn percentiles(mut v: Vec<f64>) -> String {
    if v.is_empty() {
        return "-".into();
    }
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize] * 1000.0;
    format!("{:.0} / {:.0} ms", at(0.5), at(0.95))
}

/// The gaps between consecutive steps' completion stamps of `job`, in seconds.
fn step_gaps(job: &serde_json::Value) -> Result<Vec<f64>> {
    let done: Vec<Timestamp> = job["steps"]
        .as_array()
        .context("a job without steps")?
        .iter()
        .map(|s| serde_json::from_value(s["completedAt"].clone()))
        .collect::<Result<_, _>>()
        .context("a step without its completion stamp")?;
    Ok(done
        .windows(2)
        .map(|w| w[0].duration_until(w[1]).as_secs_f64())
        .collect())
}

#[tokio::main]
async fn main() -> Result<()> {
    let args = Args::parse();
    if args.intents == 0 || args.latencies.is_empty() {
        bail!("--intents and --latencies need at least one");
    }
    let net = match args.network {
        Some(dir) => LiveNetwork { dir },
        None => LiveNetwork::get(),
    };
    if net.host_of("oracle").is_none() {
        bail!(
            "the network in {} is not on hosts: network.sh up --hosts --links toxiproxy",
            net.dir.display()
        );
    }
    Pipeline::register_providers(&net).await;
    let mut pipeline = Pipeline::start(&net, &[]).await;
    let user = net.client("users", "user1").await;
    let work = tasks(30);
    println!("| network | one-way latency per link | intents | SubmitIntent committed → PlanCommitted heard (p50 / p95) | step to step (p50 / p95) | steps |");
    println!("|---|---:|---:|---:|---:|---:|");
    let mut next = 0;
    for &latency in &args.latencies {
        net.network_sh(&["link", "all", "latency", &latency.to_string()]);
        let mut events = user.events("oracle", None).await?;
        let (mut planned, mut gaps) = (Vec::new(), Vec::new());
        for _ in 0..args.intents {
            let (intent, _) = &work[next % work.len()];
            next += 1;
            let id = submit(&user, intent).await;
            let committed = Instant::now();
            let deadline = tokio::time::Instant::now() + Duration::from_secs(120);
            loop {
                let event = tokio::time::timeout_at(deadline, events.next())
                    .await
                    .context("no PlanCommitted within 120 s")?
                    .context("the event stream ended")?;
                let payload: serde_json::Value = serde_json::from_slice(&event.payload)?;
                if event.name == skillchain_api::events::PLAN_COMMITTED && payload["requestId"] == id.as_str() {
                    planned.push(committed.elapsed().as_secs_f64());
                    break;
                }
            }
            let job = finished_job(&user, &id, Duration::from_secs(300), "").await;
            gaps.extend(step_gaps(&job)?);
        }
        println!(
            "| {} | {latency} ms | {} | {} | {} | {} |",
            args.label,
            args.intents,
            percentiles(planned),
            percentiles(gaps.clone()),
            gaps.len()
        );
    }
    net.network_sh(&["link", "all", "clear"]);
    pipeline.stop();
    Ok(())
}

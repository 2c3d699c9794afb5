//! The whole pipeline across hosts with Toxiproxy on every link between them (`network.sh up
//! --hosts --links toxiproxy`), as processes where their orgs run them: the oracle daemon and its
//! stand-in providers on the oracle's host, the robot DApps on the fleet's, user1 in the root
//! namespace. For each one-way inter-host latency (`network.sh link all latency MS`), intents
//! one at a time: SubmitIntent committed → PlanCommitted heard (by user1), and step to step: one
//! step's completion stamp to the next's (the CompleteTask proposals' times; each step is 50 ms
//! of simulated work, the rest is the ledger's round trip between robot, peers and orderer).
//!
//!   hosts-latency [--network DIR] [--latencies 0,10,25,50,100] [--intents 5] [--label TEXT]
//!   hosts-latency --plot TABLE.md
//!
//! Prints one Markdown table row per latency; `--plot` draws a table of such rows (every
//! network's) as a chart beside it (TABLE.png and .svg): the p50 and p95 of both measures
//! against the latency.

use anyhow::{bail, Context, Result};
use clap::Parser;
use skillchain_api::time::Timestamp;
use skillchain_api::ORACLE_CHAINCODE;
use skillchain_client::Follower;
use skillchain_live::pipeline::{finished_job, submit, tasks, Pipeline};
use skillchain_live::LiveNetwork;
use skillchain_report::{line_chart_row, Axes, Series};
use std::path::PathBuf;
use std::time::{Duration, Instant};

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
    /// Draws the rows of this table (as this program prints them) instead of measuring.
    #[arg(long, value_name = "TABLE.md")]
    plot: Option<PathBuf>,
}

/// One row of the table: a network at one latency, the two measures' (p50, p95) in ms.
#[derive(Debug, PartialEq)]
struct Row {
    network: String,
    latency_ms: f64,
    planned: (f64, f64),
    step: (f64, f64),
}

/// The measured rows of a table this program printed (other lines are passed over); an error
/// names a row it cannot read.
fn rows_of(table: &str) -> Result<Vec<Row>> {
    let pair = |cell: &str| -> Option<(f64, f64)> {
        let (p50, p95) = cell.trim().strip_suffix(" ms")?.split_once(" / ")?;
        Some((p50.trim().parse().ok()?, p95.trim().parse().ok()?))
    };
    table
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains(" ms |"))
        .map(|line| {
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            let row = || match cells.as_slice() {
                ["", network, latency, _, planned, step, _, ""] => Some(Row {
                    network: network.to_string(),
                    latency_ms: latency.strip_suffix(" ms")?.parse().ok()?,
                    planned: pair(planned)?,
                    step: pair(step)?,
                }),
                _ => None,
            };
            row().with_context(|| format!("not a row of this table: {line}"))
        })
        .collect()
}

/// Draws `table`'s rows beside it: committed → PlanCommitted and step to step, p50 and p95 of
/// each network against the one-way latency.
fn plot(table: &std::path::Path) -> Result<()> {
    let text = std::fs::read_to_string(table)
        .with_context(|| format!("cannot read {}", table.display()))?;
    let rows = rows_of(&text)?;
    if rows.is_empty() {
        bail!("{} has no measured rows", table.display());
    }
    let series = |measure: fn(&Row) -> (f64, f64)| {
        let mut networks: Vec<&str> = rows.iter().map(|r| r.network.as_str()).collect();
        networks.dedup();
        let mut lines = Vec::new();
        for network in networks {
            let of = || rows.iter().filter(move |r| r.network == network);
            let p50 = of()
                .map(|r| (r.latency_ms, measure(r).0 / 1000.0))
                .collect();
            let p95 = of()
                .map(|r| (r.latency_ms, measure(r).1 / 1000.0))
                .collect();
            lines.push(Series::new(format!("{network} p50"), p50));
            lines.push(Series::new(format!("{network} p95"), p95));
        }
        lines
    };
    let x = "one-way latency per inter-host link (ms)";
    let panels = [
        (
            Axes::new("SubmitIntent committed → PlanCommitted", x, "seconds"),
            series(|r| r.planned),
        ),
        (Axes::new("step to step", x, "seconds"), series(|r| r.step)),
    ];
    let written = line_chart_row(
        &table.with_extension(""),
        "The pipeline across hosts",
        &panels,
    )?;
    println!("wrote {}", written.png.display());
    Ok(())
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
    if let Some(table) = &args.plot {
        return plot(table);
    }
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
        let mut events = Follower::open(&user, [(ORACLE_CHAINCODE, None)]).await?;
        let (mut planned, mut gaps) = (Vec::new(), Vec::new());
        for _ in 0..args.intents {
            let (intent, _) = &work[next % work.len()];
            next += 1;
            let id = submit(&user, intent).await;
            let committed = Instant::now();
            let deadline = tokio::time::Instant::now() + Duration::from_secs(120);
            loop {
                let (_, event) = tokio::time::timeout_at(deadline, events.next())
                    .await
                    .context("no PlanCommitted within 120 s")?
                    .context("the event stream ended")?;
                let payload: serde_json::Value = serde_json::from_slice(&event.payload)?;
                if event.name == skillchain_api::events::PLAN_COMMITTED
                    && payload["requestId"] == id.as_str()
                {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_of_a_printed_table_read_back_and_a_broken_row_is_named() {
        let table = "| network | one-way latency per link | intents | a | b | steps |\n|---|---:|---:|---:|---:|---:|\n| raft | 10 ms | 3 | 1323 / 1477 ms | 426 / 820 ms | 26 |\n\nprose | with 5 ms | in it\n";
        assert_eq!(
            rows_of(table).unwrap(),
            [Row {
                network: "raft".into(),
                latency_ms: 10.0,
                planned: (1323.0, 1477.0),
                step: (426.0, 820.0),
            }]
        );
        let broken = "| raft | 10 ms | 3 | 1323 ms | 426 / 820 ms | 26 |";
        assert!(rows_of(broken)
            .unwrap_err()
            .to_string()
            .contains("| raft | 10 ms"));
    }
}

//! Invoke-to-commit latency of a one-key write (`oracle.SubmitIntent`) through the Fabric Gateway
//! on a running network, and the chaincode's own time for it as the endorsing peers logged it.
//!
//!   ledger-latency --connection FILE [--count N] [--peer-log FILE]... [--label TEXT]
//!
//! Prints one Markdown table row: label, count, invoke→commit p50 / p95 / mean, and the
//! chaincode time (the peer's "finished chaincode: oracle duration: Nms") p50 / max.

use anyhow::{bail, Context, Result};
use clap::Parser;
use skillchain_api::{oracle, ORACLE_CHAINCODE};
use skillchain_client::{ConnectionFile, FabricClient};
use std::collections::HashSet;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
struct Args {
    /// Connection file of a user identity (UsersMSP, skillchain.role=user).
    #[arg(long, value_name = "FILE")]
    connection: PathBuf,
    #[arg(long, default_value_t = 30)]
    count: usize,
    /// Peer logs to read the chaincode's time from (repeatable).
    #[arg(long = "peer-log", value_name = "FILE")]
    peer_logs: Vec<PathBuf>,
    #[arg(long, default_value = "")]
    label: String,
    #[arg(long, default_value = "skillchain")]
    channel: String,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The chaincode durations (ms) the peer logged for the transactions in `tx_prefixes`.
fn chaincode_ms(log: &str, tx_prefixes: &HashSet<String>) -> Vec<f64> {
    log.lines()
        .filter_map(|line| {
            let rest = line.split("finished chaincode: oracle duration: ").nth(1)?;
            let (ms, tail) = rest.split_once("ms")?;
            let tx = tail.split("txID=").nth(1)?.trim();
            tx_prefixes.contains(tx).then(|| ms.parse().ok()).flatten()
        })
        .collect()
}

#[tokio::main]
async fn main() -> Result<()> {
    let args = Args::parse();
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let connection = ConnectionFile::load(&args.connection).context("--connection")?;
    let client = FabricClient::connect(&connection, &args.channel)
        .await
        .context("connecting to the gateway")?;
    // The first call opens the peers' chaincode streams: not part of the measurement.
    client
        .submit(ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &["warm-up"])
        .await
        .context("warm-up SubmitIntent")?;
    let mut latencies = Vec::with_capacity(args.count);
    let mut txs = HashSet::new();
    for i in 0..args.count {
        let started = Instant::now();
        let payload = client
            .submit(
                ORACLE_CHAINCODE,
                oracle::SUBMIT_INTENT,
                &[&format!("latency probe {i}")],
            )
            .await
            .with_context(|| format!("SubmitIntent {i}"))?;
        latencies.push(started.elapsed().as_secs_f64() * 1000.0);
        let request: serde_json::Value = serde_json::from_slice(&payload)?;
        let id = request["id"]
            .as_str()
            .context("SubmitIntent answered no id")?;
        txs.insert(id[..8].to_string());
    }
    latencies.sort_by(f64::total_cmp);
    let mean = latencies.iter().sum::<f64>() / latencies.len() as f64;
    let mut chaincode = Vec::new();
    for log in &args.peer_logs {
        let text = std::fs::read_to_string(log).with_context(|| format!("{}", log.display()))?;
        chaincode.extend(chaincode_ms(&text, &txs));
    }
    chaincode.sort_by(f64::total_cmp);
    let chaincode_cell = if chaincode.is_empty() {
        "n/a".to_string()
    } else {
        format!(
            "{:.0} / {:.0} ms",
            percentile(&chaincode, 0.5),
            chaincode.last().unwrap()
        )
    };
    println!(
        "| {} | {} | {:.0} / {:.0} / {:.0} ms | {} |",
        args.label,
        args.count,
        percentile(&latencies, 0.5),
        percentile(&latencies, 0.95),
        mean,
        chaincode_cell
    );
    Ok(())
}

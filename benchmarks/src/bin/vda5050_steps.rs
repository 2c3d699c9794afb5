//! Robots over VDA 5050 on a live network: the same SkillChain-RTD intents, one at a time, run by
//! the four robot DApps (processes, beside the daemon and its stand-ins) first with the
//! in-process simulated executor (50 ms a step), then with `--executor vda5050` on vda-5050-lib
//! virtual vehicles (time lapse 20) through Mosquitto. Per step: CompleteTask committed (its
//! event heard) → the next vehicle's order under way on the broker (driving or an action
//! RUNNING); the step's time beyond its own (the vehicle's driving and action time as its states
//! show it, or the simulated duration); MQTT messages per step; job makespan (PlanCommitted →
//! JobCompleted, both heard as events).
//!
//! The vehicles run at each `--tick-rates` in turn: vda-5050-lib moves a virtual vehicle and
//! updates its state on ticks (5 a second by default), so a step waits up to a tick to start and
//! up to one to be seen finished; the faster rate shows what is left of the protocol's share.
//!
//!   vda5050-steps [--intents 5] [--tick-rates 5,50]     (on the network of $SKILLCHAIN_NETWORK_DIR)
//!
//! Prints a Markdown table.

use anyhow::{bail, Context, Result};
use clap::Parser;
use serde_json::Value;
use skillchain_api::{events, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{FabricClient, Follower};
use skillchain_live::pipeline::{finished_job, submit, tasks, Pipeline, Setup};
use skillchain_live::vda5050::{percentile, Fleet};
use skillchain_live::LiveNetwork;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};

#[derive(Parser)]
struct Args {
    /// SkillChain-RTD intents per executor (the first N), one at a time.
    #[arg(long, default_value_t = 5)]
    intents: usize,
    /// The virtual vehicles' tick rates (ticks a second), one run each.
    #[arg(long, value_delimiter = ',', default_value = "5,50")]
    tick_rates: Vec<u32>,
}

/// The simulated executor's step time (the live pipeline's DApps' `--default-duration`).
const SIMULATED_STEP_MS: u64 = 50;

fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .expect("after 1970")
        .as_millis() as u64
}

/// When each job's events were heard: request id → (PlanCommitted, step index → TaskCompleted
/// or JobCompleted).
#[derive(Default)]
struct Heard {
    planned: BTreeMap<String, u64>,
    completed: BTreeMap<String, BTreeMap<usize, u64>>,
}

/// Records the oracle's and the planner's events as they are heard, until aborted.
async fn listen(
    user: &FabricClient,
    heard: Arc<Mutex<Heard>>,
) -> Result<Vec<tokio::task::JoinHandle<()>>> {
    let user = user.clone();
    let (opened, listening) = tokio::sync::oneshot::channel();
    let task = tokio::spawn(async move {
        let follower =
            Follower::open(&user, [(ORACLE_CHAINCODE, None), (PLANNER_CHAINCODE, None)]).await;
        let mut events = match follower {
            Ok(events) => {
                let _ = opened.send(Ok(()));
                events
            }
            Err(e) => {
                let _ = opened.send(Err(e));
                return;
            }
        };
        while let Some((_, event)) = events.next().await {
            let at = now_ms();
            let Ok(payload) = serde_json::from_slice::<Value>(&event.payload) else {
                continue;
            };
            let mut heard = heard.lock().expect("not poisoned");
            match event.name.as_str() {
                events::PLAN_COMMITTED => {
                    if let Some(id) = payload["requestId"].as_str() {
                        heard.planned.insert(id.to_string(), at);
                    }
                }
                events::TASK_COMPLETED | events::JOB_COMPLETED => {
                    if let (Some(id), Some(step)) =
                        (payload["requestId"].as_str(), payload["stepIndex"].as_u64())
                    {
                        heard
                            .completed
                            .entry(id.to_string())
                            .or_default()
                            .insert(step as usize, at);
                    }
                }
                _ => {}
            }
        }
    });
    // Nothing committed after this returns goes unheard.
    listening.await.context("the listener stopped")??;
    Ok(vec![task])
}

/// What one executor's run measured.
struct Run {
    label: String,
    jobs: usize,
    steps: usize,
    makespan_ms: Vec<u64>,
    /// Each step's time beyond its own: previous step committed (or the plan) → this one
    /// committed, less the step's own time.
    beyond_ms: Vec<u64>,
    /// Previous step committed (or the plan) → this step's order under way (VDA 5050 only).
    to_running_ms: Vec<u64>,
    own_ms: Vec<u64>,
    /// Steps whose vehicle states the observer did not hear (left out of the step timings).
    unheard: usize,
    messages: usize,
}

/// When the vehicle of order `order_id` was first under way and when it was done, from the
/// observer's record of the vehicles' states.
fn vehicle_times(states: &[&Value], order_id: &str) -> Option<(u64, u64)> {
    let of_order = || {
        states
            .iter()
            .filter(|s| s["vehicle"]["orderId"] == order_id)
    };
    let statuses = |s: &Value| -> Vec<String> {
        s["vehicle"]["actions"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|a| a.as_str().map(String::from))
            .collect()
    };
    // A short action may go from WAITING to FINISHED between two states: then its first state.
    let active = of_order()
        .find(|s| s["vehicle"]["driving"] == true || statuses(s).iter().any(|a| a == "RUNNING"))
        .or_else(|| of_order().next())?["at"]
        .as_u64()?;
    let done = of_order()
        .filter(|s| s["at"].as_u64() >= Some(active))
        .find(|s| s["vehicle"]["nodes"] == 0 && statuses(s).iter().all(|a| a == "FINISHED"))?;
    Some((active, done["at"].as_u64()?))
}

async fn run(
    net: &LiveNetwork,
    user: &FabricClient,
    work: &[(String, String)],
    fleet: Option<(&Fleet, u32)>,
) -> Result<Run> {
    let (fleet, tick_rate) = (fleet.map(|(f, _)| f), fleet.map_or(0, |(_, t)| t));
    let heard = Arc::new(Mutex::new(Heard::default()));
    let listeners = listen(user, heard.clone()).await?;
    let setup = Setup {
        robot_args_of: fleet.map(Fleet::all_dapp_args).unwrap_or_default(),
        ..Setup::default()
    };
    let mut pipeline = Pipeline::start_with(net, setup).await;
    let heard_before = fleet.map_or(0, |f| f.heard().len());
    let mut ids = Vec::new();
    for (intent, _) in work {
        let id = submit(user, intent).await;
        let logs = fleet.map_or_else(
            || pipeline.logs(),
            |f| format!("{}\n{}", pipeline.logs(), f.logs()),
        );
        finished_job(user, &id, Duration::from_secs(300), &logs).await;
        ids.push(id);
    }
    // The last events and states reach the listeners.
    tokio::time::sleep(Duration::from_secs(1)).await;
    pipeline.stop();
    for l in listeners {
        l.abort();
    }
    let heard = heard.lock().expect("not poisoned");
    let observed = fleet.map(Fleet::heard).unwrap_or_default();
    let states: Vec<&Value> = observed
        .iter()
        .filter(|m| m["topic"].as_str().is_some_and(|t| t.ends_with("/state")))
        .collect();
    let mut out = Run {
        label: if fleet.is_some() {
            format!("vda5050 (vda-5050-lib virtual AGVs, time lapse 20, {tick_rate} ticks/s)")
        } else {
            format!("simulated in the DApp ({SIMULATED_STEP_MS} ms a step)")
        },
        jobs: ids.len(),
        steps: 0,
        makespan_ms: Vec::new(),
        beyond_ms: Vec::new(),
        to_running_ms: Vec::new(),
        own_ms: Vec::new(),
        unheard: 0,
        messages: observed.len().saturating_sub(heard_before),
    };
    for id in &ids {
        let planned = *heard
            .planned
            .get(id)
            .with_context(|| format!("no PlanCommitted heard for {id}"))?;
        let completed = heard
            .completed
            .get(id)
            .with_context(|| format!("no step of {id} heard completed"))?;
        let mut before = planned;
        for (&step, &at) in completed {
            out.steps += 1;
            let own = match fleet {
                None => Some(SIMULATED_STEP_MS),
                Some(_) => {
                    vehicle_times(&states, &format!("{id}:{step}:1")).map(|(active, done)| {
                        out.to_running_ms.push(active.saturating_sub(before));
                        done.saturating_sub(active)
                    })
                }
            };
            match own {
                Some(own) => {
                    out.own_ms.push(own);
                    out.beyond_ms
                        .push(at.saturating_sub(before).saturating_sub(own));
                }
                None => out.unheard += 1,
            }
            before = at;
        }
        out.makespan_ms.push(before - planned);
    }
    Ok(out)
}

fn p50_p95(values: &[u64]) -> String {
    if values.is_empty() {
        return "–".into();
    }
    format!("{} / {}", percentile(values, 50), percentile(values, 95))
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    let args = Args::parse();
    if args.intents == 0 {
        bail!("--intents must be at least 1");
    }
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let user = net.client("users", "user1").await;
    let work = tasks(args.intents);
    if args.tick_rates.is_empty() || args.tick_rates.contains(&0) {
        bail!("--tick-rates must list rates of at least 1 tick a second");
    }
    let simulated = run(&net, &user, &work, None).await?;
    let mut vda5050 = Vec::new();
    for rate in &args.tick_rates {
        let rate_text = rate.to_string();
        let extra: Vec<(&str, [&str; 2])> = skillchain_live::pipeline::ROBOTS
            .iter()
            .map(|r| (*r, ["--tick-rate", rate_text.as_str()]))
            .collect();
        let extra: Vec<(&str, &[&str])> = extra.iter().map(|(r, a)| (*r, &a[..])).collect();
        let fleet = Fleet::start(&extra);
        vda5050.push(run(&net, &user, &work, Some((&fleet, *rate))).await?);
    }
    println!("| executor | jobs | steps | makespan p50 / max | a step beyond its own time p50 / p95 | committed → next vehicle under way p50 / p95 | own time per step p50 | MQTT messages per step |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in std::iter::once(&simulated).chain(&vda5050) {
        println!(
            "| {} | {} | {} | {:.2} / {:.2} s | {} ms | {} | {} ms | {} |",
            r.label,
            r.jobs,
            r.steps,
            percentile(&r.makespan_ms, 50) as f64 / 1000.0,
            r.makespan_ms.iter().max().copied().unwrap_or(0) as f64 / 1000.0,
            p50_p95(&r.beyond_ms),
            if r.to_running_ms.is_empty() {
                "–".to_string()
            } else {
                format!("{} ms", p50_p95(&r.to_running_ms))
            },
            percentile(&r.own_ms, 50),
            if r.to_running_ms.is_empty() {
                "–".to_string()
            } else {
                format!("{:.1}", r.messages as f64 / r.steps as f64)
            },
        );
    }
    println!();
    for (r, rate) in vda5050.iter().zip(&args.tick_rates) {
        if r.unheard > 0 {
            println!("({} VDA 5050 steps at {rate} ticks/s whose vehicle states were not heard are left out of the step timings.)\n", r.unheard);
        }
        println!(
            "At {rate} ticks/s VDA 5050 adds {} ms to a step's median time beyond the vehicle's own driving and action time (target < 100 ms).\n",
            percentile(&r.beyond_ms, 50) as i64 - percentile(&simulated.beyond_ms, 50) as i64
        );
    }
    Ok(())
}

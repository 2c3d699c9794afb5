//! Sustained throughput and invoke→commit latency of SkillChain's writes through the Fabric
//! Gateway at several client concurrencies, each beside `probe.Put` (a rule-free one-key write)
//! measured in the same run on the same network, and where the chaincodes' time goes, from the
//! line each chaincode server logs per transaction.
//!
//!   ledger-throughput [--network DIR] [--concurrency 1,8,32] [--per-worker 24] [--settings TEXT]
//!
//! The network must be up with robot identities bench-1 … bench-N (N = the largest concurrency;
//! `benchmarks/ledger-throughput.sh` enrolls them). Prints Markdown tables.
//!
//! Each worker is one client task sending its next call when the previous one committed:
//! - `probe.Put`: its own key, a new value each time;
//! - `SubmitIntent`: a new intent as user1;
//! - `CompleteTask`: the worker is robot bench-w; its jobs are "Bench:Step" × 12, two per
//!   robot, planned before the clock starts (the second waits in the queue for a free robot);
//!   it learns its next step from the answer of its last CompleteTask, as a robot DApp learns it
//!   from that transaction's event, and asks GetRobot only when it was given none;
//! - `SubmitPlan`: PENDING SkillChain-RTD intents, each with a 4-provider report built from the
//!   ledger's reputations (three providers give the ground truth, one another plan); a report
//!   that loses an MVCC race (every plan updates the same four reputations) is rebuilt from the
//!   new reputations and sent again — its latency runs from the first attempt.

use anyhow::{bail, Context, Result};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::Value;
use skillchain_api::planner::{JobUpdate, StepRef};
use skillchain_api::{oracle, planner};
use skillchain_client::{FabricClient, SubmitError};
use skillchain_live::pipeline::{tasks, Pipeline};
use skillchain_live::{LiveNetwork, Reporter};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[derive(Parser)]
struct Args {
    /// The network's state folder (default: $SKILLCHAIN_NETWORK_DIR, else out/network).
    #[arg(long, value_name = "DIR")]
    network: Option<PathBuf>,
    /// Client concurrencies, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,8,32")]
    concurrency: Vec<usize>,
    /// Calls per worker (SubmitPlan: this divided by the concurrency, at least 3).
    #[arg(long, default_value_t = 24)]
    per_worker: usize,
    /// The network's settings, printed above the tables.
    #[arg(long, default_value = "")]
    settings: String,
}

/// Steps of each CompleteTask job.
const JOB_STEPS: usize = 12;
const BENCH_TYPE: &str = "Bench";

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Function {
    ProbePut,
    SubmitIntent,
    CompleteTask,
    SubmitPlan,
}

impl Function {
    fn label(self) -> &'static str {
        match self {
            Function::ProbePut => "probe.Put (baseline)",
            Function::SubmitIntent => "oracle.SubmitIntent",
            Function::CompleteTask => "planner.CompleteTask",
            Function::SubmitPlan => "oracle.SubmitPlan",
        }
    }
}

/// What one (function, concurrency) cell measured.
struct Cell {
    committed: usize,
    seconds: f64,
    latencies_ms: Vec<f64>,
    retries: usize,
}

impl Cell {
    fn throughput(&self) -> f64 {
        self.committed as f64 / self.seconds
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Accumulates one worker's results into the cell's.
#[derive(Default)]
struct Tally {
    latencies_ms: Vec<f64>,
    retries: usize,
}

struct Bench {
    net: LiveNetwork,
    user: FabricClient,
    robots: BTreeMap<usize, FabricClient>,
    fleet_admin: FabricClient,
    oracle: FabricClient,
    tasks: Vec<(String, String)>,
}

/// What to do after a failed submission: count the lost race and go again after a short random
/// pause (so that the losers of one block do not all meet again in the next), or stop. Only
/// SubmitPlan loses often: every plan updates the same four reputations, so one commits per
/// block, and among 32 racing clients one may lose dozens of times in a row.
async fn lost_race(what: &str, error: SubmitError, lost: &mut usize) -> Result<()> {
    match error {
        SubmitError::Conflict(_) | SubmitError::Transient(_) if *lost < 1000 => {
            *lost += 1;
            let pause = rand::random_range(0..50);
            tokio::time::sleep(Duration::from_millis(pause)).await;
            Ok(())
        }
        SubmitError::Refused(text) => bail!("{what} refused: {text}"),
        other => bail!("{what} failed {lost} times, last: {other}"),
    }
}

/// Submits `chaincode.function(args)` again while it loses MVCC races; the races lost.
async fn until_committed(
    client: &FabricClient,
    chaincode: &str,
    function: &str,
    args: &[&str],
) -> Result<usize> {
    let mut lost = 0;
    loop {
        match client.submit(chaincode, function, args).await {
            Ok(_) => return Ok(lost),
            Err(e) => lost_race(function, e, &mut lost).await?,
        }
    }
}

fn json(bytes: &[u8]) -> Result<Value> {
    serde_json::from_slice(bytes).context("a chaincode answered something that is not JSON")
}

impl Bench {
    async fn new(net: LiveNetwork, robots: usize) -> Result<Bench> {
        Pipeline::register_providers(&net).await;
        let fleet_admin = net.client("fleet", "admin").await;
        let mut clients = BTreeMap::new();
        for n in 1..=robots {
            let id = format!("bench-{n}");
            fleet_admin
                .submit(
                    "planner",
                    planner::REGISTER_ROBOT,
                    &[id.as_str(), BENCH_TYPE, r#"["Step"]"#],
                )
                .await
                .with_context(|| format!("registering robot {id} (is the identity enrolled?)"))?;
            clients.insert(n, net.client("fleet", &id).await);
        }
        Ok(Bench {
            user: net.client("users", "user1").await,
            oracle: net.client("oracle", "oracle1").await,
            robots: clients,
            fleet_admin,
            tasks: tasks(30),
            net,
        })
    }

    async fn intent(&self, text: &str) -> Result<String> {
        let request = json(
            &self
                .user
                .submit("oracle", oracle::SUBMIT_INTENT, &[text])
                .await
                .context(oracle::SUBMIT_INTENT)?,
        )?;
        Ok(request["id"].as_str().context("no request id")?.to_string())
    }

    /// Plans request `id` with a report in which three providers answer `plan` and mistral
    /// `other`; the number of lost races.
    async fn plan(&self, reporter: &Reporter, id: &str, plan: &str, other: &str) -> Result<usize> {
        let answers = [
            ("claude", plan),
            ("gemini", plan),
            ("gpt", plan),
            ("mistral", other),
        ];
        let mut lost = 0;
        loop {
            let report = reporter.honest_report(id, &answers).await.to_string();
            match self
                .oracle
                .submit("oracle", oracle::SUBMIT_PLAN, &[id, &report])
                .await
            {
                Ok(_) => return Ok(lost),
                Err(e) => lost_race(oracle::SUBMIT_PLAN, e, &mut lost).await?,
            }
        }
    }

    /// Runs `workers` tasks, each calling `call(worker, k)` for k in 0..per_worker until one
    /// answers `None` (nothing left for it); the committed calls' latencies and lost races.
    async fn measure<F, Fut>(
        &self,
        workers: usize,
        per_worker: usize,
        expected: usize,
        label: &str,
        call: F,
    ) -> Result<Cell>
    where
        F: Fn(usize, usize) -> Fut + Clone + Send + 'static,
        Fut: std::future::Future<Output = Result<Option<usize>>> + Send,
    {
        let bar = progress(expected, label);
        let started = Instant::now();
        let mut tasks = tokio::task::JoinSet::new();
        for w in 0..workers {
            let call = call.clone();
            let bar = bar.clone();
            tasks.spawn(async move {
                let mut tally = Tally::default();
                for k in 0..per_worker {
                    let t = Instant::now();
                    let Some(lost) = call(w, k).await? else {
                        break;
                    };
                    tally.retries += lost;
                    tally.latencies_ms.push(t.elapsed().as_secs_f64() * 1000.0);
                    bar.inc(1);
                }
                Ok::<Tally, anyhow::Error>(tally)
            });
        }
        let mut cell = Cell {
            committed: 0,
            seconds: 0.0,
            latencies_ms: Vec::new(),
            retries: 0,
        };
        while let Some(done) = tasks.join_next().await {
            let tally = done.context("a worker panicked")??;
            cell.committed += tally.latencies_ms.len();
            cell.latencies_ms.extend(tally.latencies_ms);
            cell.retries += tally.retries;
        }
        cell.seconds = started.elapsed().as_secs_f64();
        cell.latencies_ms.sort_by(f64::total_cmp);
        bar.finish_and_clear();
        Ok(cell)
    }

    async fn probe_put(self: &Arc<Self>, workers: usize, per_worker: usize) -> Result<Cell> {
        let bench = self.clone();
        self.measure(
            workers,
            per_worker,
            workers * per_worker,
            "probe.Put",
            move |w, k| {
                let bench = bench.clone();
                async move {
                    let (key, value) = (format!("w{w}"), k.to_string());
                    let lost =
                        until_committed(&bench.user, "probe", "Put", &[key.as_str(), &value])
                            .await?;
                    Ok(Some(lost))
                }
            },
        )
        .await
    }

    async fn submit_intent(self: &Arc<Self>, workers: usize, per_worker: usize) -> Result<Cell> {
        let bench = self.clone();
        self.measure(
            workers,
            per_worker,
            workers * per_worker,
            oracle::SUBMIT_INTENT,
            move |w, k| {
                let bench = bench.clone();
                async move {
                    bench
                        .intent(&format!("Throughput intent {w}.{k}: weld the plates"))
                        .await?;
                    Ok(Some(0))
                }
            },
        )
        .await
    }

    /// Puts robots bench-1 … bench-`workers` in service and the others out.
    async fn fleet_of(&self, workers: usize) -> Result<()> {
        for n in self.robots.keys() {
            let id = format!("bench-{n}");
            let available = if *n <= workers { "true" } else { "false" };
            until_committed(
                &self.fleet_admin,
                "planner",
                planner::SET_ROBOT_AVAILABILITY,
                &[id.as_str(), available],
            )
            .await?;
        }
        Ok(())
    }

    async fn complete_task(self: &Arc<Self>, workers: usize, per_worker: usize) -> Result<Cell> {
        self.fleet_of(workers).await?;
        let jobs = (workers * per_worker).div_ceil(JOB_STEPS);
        let plan = vec![format!("{BENCH_TYPE}:Step"); JOB_STEPS].join(";");
        let reporter = self.net.reporter().await;
        let setup = progress(jobs, "planning the CompleteTask jobs");
        for j in 0..jobs {
            let id = self.intent(&format!("Benchmark job {workers}.{j}")).await?;
            self.plan(&reporter, &id, &plan, &plan).await?;
            setup.inc(1);
        }
        setup.finish_and_clear();
        let steps = jobs * JOB_STEPS;
        let remaining = Arc::new(AtomicUsize::new(steps));
        let given: Arc<Vec<Mutex<Option<StepRef>>>> =
            Arc::new((0..workers).map(|_| Mutex::new(None)).collect());
        let bench = self.clone();
        // Each worker plays robot bench-(w+1): it completes what the ledger gives it until all
        // steps of the cell are done (a robot may get fewer or more than its share).
        let cell = self
            .measure(
                workers,
                steps,
                steps,
                planner::COMPLETE_TASK,
                move |w, _| {
                    let (bench, remaining, given) =
                        (bench.clone(), remaining.clone(), given.clone());
                    async move { bench.complete_next(w + 1, &remaining, &given[w]).await }
                },
            )
            .await?;
        Ok(cell)
    }

    /// Robot bench-`n` completes the step it is `given` (by its last CompleteTask), else the
    /// one GetRobot shows, waiting for one if it has none: the races it lost, or `None` once
    /// every step of the cell is done.
    async fn complete_next(
        &self,
        n: usize,
        remaining: &AtomicUsize,
        given: &Mutex<Option<StepRef>>,
    ) -> Result<Option<usize>> {
        let robot = &self.robots[&n];
        let id = format!("bench-{n}");
        let mut lost = 0;
        loop {
            if remaining.load(Ordering::SeqCst) == 0 {
                return Ok(None);
            }
            let next = given.lock().unwrap().take();
            let step = match next {
                Some(step) => step,
                None => {
                    let state = json(
                        &robot
                            .evaluate("planner", planner::GET_ROBOT, &[&id])
                            .await?,
                    )?;
                    match state.get("current") {
                        Some(current) => serde_json::from_value(current.clone())
                            .context("GetRobot's current step")?,
                        None => {
                            tokio::time::sleep(Duration::from_millis(20)).await;
                            continue;
                        }
                    }
                }
            };
            let index = step.step_index.to_string();
            match robot
                .submit(
                    "planner",
                    planner::COMPLETE_TASK,
                    &[step.request_id.as_str(), &index, "{}"],
                )
                .await
            {
                Ok(payload) => {
                    remaining.fetch_sub(1, Ordering::SeqCst);
                    let update: JobUpdate =
                        serde_json::from_slice(&payload).context("CompleteTask's answer")?;
                    *given.lock().unwrap() = update
                        .assignments
                        .into_iter()
                        .find(|a| a.robot_id == id)
                        .map(|a| StepRef {
                            request_id: a.request_id,
                            step_index: a.step_index,
                        });
                    return Ok(Some(lost));
                }
                Err(SubmitError::Conflict(_) | SubmitError::Transient(_)) => lost += 1,
                Err(SubmitError::Refused(text)) => bail!("CompleteTask as {id}: {text}"),
            }
        }
    }

    async fn submit_plan(self: &Arc<Self>, workers: usize, per_worker: usize) -> Result<Cell> {
        let count = (per_worker / workers).max(3);
        let mut ids = Vec::new();
        for i in 0..workers * count {
            let (intent, truth) = &self.tasks[i % self.tasks.len()];
            ids.push((self.intent(intent).await?, truth.clone()));
        }
        let ids = Arc::new(ids);
        let mut reporters = Vec::new();
        for _ in 0..workers {
            reporters.push(Arc::new(self.net.reporter().await));
        }
        let (bench, reporters) = (self.clone(), Arc::new(reporters));
        self.measure(
            workers,
            count,
            workers * count,
            oracle::SUBMIT_PLAN,
            move |w, k| {
                let (bench, ids, reporters) = (bench.clone(), ids.clone(), reporters.clone());
                async move {
                    let (id, truth) = &ids[w * count + k];
                    let other = format!("{truth};Iris:Photograph");
                    Ok(Some(bench.plan(&reporters[w], id, truth, &other).await?))
                }
            },
        )
        .await
    }
}

fn progress(len: usize, label: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64).with_style(
        ProgressStyle::with_template("{msg:>34} [{bar:30}] {pos}/{len}").expect("a valid template"),
    );
    bar.set_message(label.to_string());
    bar
}

/// One chaincode log line: "tx 01234567 SubmitPlan ok: total 13.25 ms, contract 2.75 ms,
/// state 4.50 ms (12 calls), chaincode 6.00 ms (2 calls)".
struct TxLine {
    function: String,
    total: f64,
    contract: f64,
    state: f64,
    state_calls: f64,
    chaincode: f64,
}

fn parse_tx_line(line: &str) -> Option<TxLine> {
    let rest = line.strip_prefix("tx ")?;
    let (_, rest) = rest.split_once(' ')?;
    let (function, rest) = rest.split_once(" ok: ")?;
    let number = |key: &str| -> Option<f64> {
        let after = rest.split(&format!("{key} ")).nth(1)?;
        after.split(' ').next()?.parse().ok()
    };
    let state_calls = rest.split("ms (").nth(1)?.split(' ').next()?.parse().ok()?;
    Some(TxLine {
        function: function.to_string(),
        total: number("total")?,
        contract: number("contract")?,
        state: number("state")?,
        state_calls,
        chaincode: number("chaincode")?,
    })
}

fn chaincode_table(net: &LiveNetwork) -> String {
    let mut by_function: BTreeMap<String, Vec<TxLine>> = BTreeMap::new();
    // Each peer org runs its own server of each chaincode (topology.conf's CHAINCODE.ORG).
    for (server, org) in ["probe", "oracle", "planner"]
        .into_iter()
        .flat_map(|server| ["fleet", "users"].map(|org| (server, org)))
    {
        let log = net.dir.join("logs").join(format!("{server}.{org}.log"));
        let log = std::fs::read_to_string(log).unwrap_or_default();
        for line in log.lines().filter_map(parse_tx_line) {
            by_function
                .entry(format!("{server}.{}", line.function))
                .or_default()
                .push(line);
        }
    }
    let mut out = String::from(
        "| function (per endorsement) | executions | total p50 | contract code p50 | state calls p50 (count) | calls to other chaincodes p50 |\n|---|---:|---:|---:|---:|---:|\n",
    );
    for name in [
        "probe.Put",
        "oracle.SubmitIntent",
        "planner.CompleteTask",
        "oracle.SubmitPlan",
        "planner.GetCatalog",
        "planner.AssignPlan",
    ] {
        let Some(lines) = by_function.get(name) else {
            continue;
        };
        let p50 = |f: fn(&TxLine) -> f64| {
            let mut v: Vec<f64> = lines.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            percentile(&v, 0.5)
        };
        out += &format!(
            "| {name} | {} | {:.2} ms | {:.2} ms | {:.2} ms ({:.0}) | {:.2} ms |\n",
            lines.len(),
            p50(|l| l.total),
            p50(|l| l.contract),
            p50(|l| l.state),
            p50(|l| l.state_calls),
            p50(|l| l.chaincode),
        );
    }
    out
}

#[tokio::main]
async fn main() -> Result<()> {
    let args = Args::parse();
    if args.concurrency.is_empty() || args.concurrency.contains(&0) || args.per_worker == 0 {
        bail!("--concurrency needs positive numbers and --per-worker at least 1");
    }
    let net = match args.network {
        Some(dir) => LiveNetwork { dir },
        None => LiveNetwork::get(),
    };
    let robots = *args.concurrency.iter().max().unwrap();
    let bench = Arc::new(Bench::new(net, robots).await?);
    // Warm-up: the first calls open the peers' streams to each chaincode server.
    bench.probe_put(1, 2).await?;
    bench.submit_intent(1, 2).await?;

    let mut cells: BTreeMap<(usize, Function), Cell> = BTreeMap::new();
    for &c in &args.concurrency {
        cells.insert(
            (c, Function::ProbePut),
            bench.probe_put(c, args.per_worker).await?,
        );
        cells.insert(
            (c, Function::SubmitIntent),
            bench.submit_intent(c, args.per_worker).await?,
        );
        cells.insert(
            (c, Function::CompleteTask),
            bench.complete_task(c, args.per_worker).await?,
        );
        cells.insert(
            (c, Function::SubmitPlan),
            bench.submit_plan(c, args.per_worker).await?,
        );
        eprintln!("concurrency {c}: measured");
    }

    println!("{}\n", args.settings);
    println!("| function | clients | committed | throughput | ratio to probe.Put | latency p50 / p95 | retried (conflict, lagging peer) |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    for (&(c, function), cell) in &cells {
        let baseline = cells[&(c, Function::ProbePut)].throughput();
        println!(
            "| {} | {c} | {} | {:.1} tx/s | {:.0} % | {:.0} / {:.0} ms | {} |",
            function.label(),
            cell.committed,
            cell.throughput(),
            100.0 * cell.throughput() / baseline,
            percentile(&cell.latencies_ms, 0.5),
            percentile(&cell.latencies_ms, 0.95),
            cell.retries
        );
    }
    println!("\nWhere the chaincodes' time goes, from the line each chaincode server logs per transaction (every endorsement of the run, both peers):\n");
    print!("{}", chaincode_table(&bench.net));
    Ok(())
}

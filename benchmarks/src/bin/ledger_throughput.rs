//! Sustained throughput and invoke→commit latency of SkillChain's writes through the Fabric
//! Gateway at several client concurrencies, each beside `probe.Put` (a rule-free one-key write)
//! measured in the same run on the same network, and where the chaincodes' time goes, from the
//! line each chaincode server logs per transaction.
//!
//!   ledger-throughput [--network DIR] [--concurrency 1,8,32] [--per-worker 24] [--settings TEXT]
//!
//! The network must be up with robot identities bench-1 … bench-N and user identities
//! bench-user-1 … bench-user-N (N = the largest concurrency; `benchmarks/ledger-throughput.sh`
//! enrolls them). Prints Markdown tables.
//!
//! Each worker is one client task sending its next call when the previous one committed, as
//! user bench-user-w where it submits intents (a requester's own submissions and jobs collide
//! over its quota, by design; requesters are many):
//! - `probe.Put`: its own key, a new value each time;
//! - `SubmitIntent`: a new intent;
//! - `CompleteTask`: the worker is robot bench-w; its jobs are "Bench:Step" × 12, two per
//!   robot, planned before the clock starts (the second waits in the queue for a free robot);
//!   it learns its next step from the answer of its last CompleteTask, as a robot DApp learns it
//!   from that transaction's event, and asks GetRobot only when it was given none;
//! - `SubmitPlan` (report mode): PENDING SkillChain-RTD intents, each with a 4-provider report
//!   weighed with the latest reputation epoch's snapshot (three providers give the ground truth,
//!   one another plan); worker 0 folds when the epoch has its rounds, as an oracle daemon does.
//!   A report that loses an MVCC race is rebuilt and sent again — its latency runs from the
//!   first attempt;
//! - `FinalizePlan` (committee mode): the same intents, each committed to and revealed by the
//!   four oracle nodes beforehand (not measured), finalized naming the latest epoch.
//!
//! After the last cell every round is folded and the snapshot checked against a sequential
//! replay of every round's row sums from the stored reports: nothing lost, nothing twice.

use anyhow::{bail, Context, Result};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::Value;
use skillchain_api::committee::commitment_of;
use skillchain_api::oracle::{ReputationView, Request};
use skillchain_api::planner::{JobUpdate, StepRef};
use skillchain_api::reputation::ReputationEpoch;
use skillchain_api::{oracle, planner, probe};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE, PROBE_CHAINCODE};
use skillchain_client::contracts::{OracleApi, PlannerApi};
use skillchain_client::{CallError, Channel, FabricClient};
use skillchain_live::pipeline::{tasks, Pipeline};
use skillchain_live::LiveNetwork;
use skillchain_oracle::provider::ProviderResult;
use skillchain_oracle::round::build_report;
use skillchain_plan::{Catalog, Conditions, Reputation};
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

/// The oracle nodes; in committee mode node i answers for `PROVIDERS[i]`.
const NODES: [&str; 4] = ["oracle1", "oracle2", "oracle3", "oracle4"];

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Function {
    ProbePut,
    SubmitIntent,
    CompleteTask,
    SubmitPlan,
    FinalizePlan,
}

impl Function {
    /// In the order they are measured at each concurrency.
    const ALL: [Function; 5] = [
        Function::ProbePut,
        Function::SubmitIntent,
        Function::CompleteTask,
        Function::SubmitPlan,
        Function::FinalizePlan,
    ];

    fn label(self) -> &'static str {
        match self {
            Function::ProbePut => "probe.Put (baseline)",
            Function::SubmitIntent => "oracle.SubmitIntent",
            Function::CompleteTask => "planner.CompleteTask",
            Function::SubmitPlan => "oracle.SubmitPlan (report)",
            Function::FinalizePlan => "oracle.FinalizePlan (committee)",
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
    /// Worker w submits intents as `users[w]` (bench-user-(w+1)).
    users: Vec<FabricClient>,
    robots: BTreeMap<usize, FabricClient>,
    fleet_admin: FabricClient,
    /// The oracle nodes oracle1 … oracle4; oracle1 submits the reports of report mode.
    nodes: Vec<FabricClient>,
    /// What reads the reputation epoch and folds, as oracle1.
    epochs: OracleApi,
    /// The catalog and conditions the reports are checked against, read once (as a daemon
    /// reads them once per round), after the bench robots' type joined the catalog.
    catalog: Catalog,
    conditions: Conditions,
    tasks: Vec<(String, String)>,
    /// Every request a round scored, for the replay check.
    scored: Mutex<Vec<String>>,
}

/// What to do after a failed submission: count the lost race and go again after a short random
/// pause (so that the losers of one block do not all meet again in the next), or stop. Plans
/// lose when they compete for one free robot, or when a fold begins an epoch two after the one
/// their report weighed with.
async fn lost_race(what: &str, error: CallError, lost: &mut usize) -> Result<()> {
    match error {
        e if !e.is_refused() && *lost < 1000 => {
            *lost += 1;
            let pause = rand::random_range(0..50);
            tokio::time::sleep(Duration::from_millis(pause)).await;
            Ok(())
        }
        e if e.is_refused() => bail!("{what} refused: {}", e.for_people()),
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
        // Each provider on its own node: report mode now, committee mode for FinalizePlan.
        Pipeline::register_providers_for(&net, &NODES).await;
        // The cells' intents stay PENDING or their jobs RUNNING (nothing plans or runs them all),
        // past any requester's default quota.
        let users_admin = net.client("users", "admin").await;
        let quota = oracle::MAX_QUOTA.to_string();
        until_committed(
            &users_admin,
            ORACLE_CHAINCODE,
            oracle::SET_REQUEST_QUOTA,
            &[&quota, &quota],
        )
        .await
        .context("lifting the request quota")?;
        let fleet_admin = net.client("fleet", "admin").await;
        let mut clients = BTreeMap::new();
        for n in 1..=robots {
            let id = format!("bench-{n}");
            fleet_admin
                .submit(
                    PLANNER_CHAINCODE,
                    planner::REGISTER_ROBOT,
                    &[id.as_str(), BENCH_TYPE, r#"["Step"]"#],
                )
                .await
                .with_context(|| format!("registering robot {id} (is the identity enrolled?)"))?;
            clients.insert(n, net.client("fleet", &id).await);
        }
        let mut users = Vec::new();
        for n in 1..=robots {
            users.push(net.client("users", &format!("bench-user-{n}")).await);
        }
        let mut nodes = Vec::new();
        for node in NODES {
            nodes.push(net.client("oracle", node).await);
        }
        let channel: Arc<dyn Channel> = Arc::new(nodes[0].clone());
        let epochs = OracleApi::new(channel.clone(), ORACLE_CHAINCODE);
        Ok(Bench {
            users,
            catalog: PlannerApi::new(channel, PLANNER_CHAINCODE)
                .get_catalog()
                .await?,
            conditions: epochs.get_conditions().await?,
            epochs,
            nodes,
            robots: clients,
            fleet_admin,
            tasks: tasks(30),
            scored: Mutex::new(Vec::new()),
            net,
        })
    }

    /// Worker `w`'s user submits `text`; the request.
    async fn intent(&self, w: usize, text: &str) -> Result<Request> {
        let payload = self.users[w]
            .submit(ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &[text])
            .await
            .context(oracle::SUBMIT_INTENT)?;
        serde_json::from_slice(&payload).context("SubmitIntent's answer is not a request")
    }

    /// The epoch worker `w` weighs with: worker 0 folds when one is due, as a daemon does; the
    /// others only read.
    async fn epoch(&self, w: usize) -> Result<ReputationEpoch> {
        let epoch = match w {
            0 => self.epochs.epoch_to_weigh_with().await,
            _ => self.epochs.get_reputation_epoch().await,
        };
        epoch.context(oracle::GET_REPUTATION_EPOCH)
    }

    /// Worker `w` plans `request` with a report in which three providers answer `plan` and
    /// mistral `other`, built as the daemon builds it (the catalog and conditions read once, the
    /// epoch before each attempt); the number of lost races.
    async fn plan(&self, w: usize, request: &Request, plan: &str, other: &str) -> Result<usize> {
        let answered = |raw: &str| ProviderResult::Answered {
            raw: raw.to_string(),
            latency_ms: 1,
            attempts: 1,
        };
        let results: BTreeMap<String, ProviderResult> = [
            ("claude", plan),
            ("gemini", plan),
            ("gpt", plan),
            ("mistral", other),
        ]
        .into_iter()
        .map(|(provider, raw)| (provider.to_string(), answered(raw)))
        .collect();
        let id = request.id.as_str();
        let mut lost = 0;
        loop {
            let epoch = self.epoch(w).await?;
            let rules = (&self.catalog, &self.conditions);
            let report = build_report(request, &epoch, &results, rules, results.len())
                .map_err(|e| anyhow::anyhow!("no report for {id}: {e}"))?;
            let report = serde_json::to_string(&report).expect("a report serialises");
            match self.nodes[0]
                .submit(ORACLE_CHAINCODE, oracle::SUBMIT_PLAN, &[id, &report])
                .await
            {
                Ok(_) => {
                    self.scored.lock().unwrap().push(id.to_string());
                    return Ok(lost);
                }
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

    /// `function` at `workers` concurrent clients, `per_worker` calls each.
    async fn cell(
        self: &Arc<Self>,
        function: Function,
        workers: usize,
        per_worker: usize,
    ) -> Result<Cell> {
        match function {
            Function::ProbePut => self.probe_put(workers, per_worker).await,
            Function::SubmitIntent => self.submit_intent(workers, per_worker).await,
            Function::CompleteTask => self.complete_task(workers, per_worker).await,
            Function::SubmitPlan => self.submit_plan(workers, per_worker).await,
            Function::FinalizePlan => self.finalize_plan(workers, per_worker).await,
        }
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
                    let lost = until_committed(
                        &bench.users[w],
                        PROBE_CHAINCODE,
                        probe::PUT,
                        &[key.as_str(), &value],
                    )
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
                        .intent(w, &format!("Throughput intent {w}.{k}: weld the plates"))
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
                PLANNER_CHAINCODE,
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
        let setup = progress(jobs, "planning the CompleteTask jobs");
        for j in 0..jobs {
            let request = self
                .intent(0, &format!("Benchmark job {workers}.{j}"))
                .await?;
            self.plan(0, &request, &plan, &plan).await?;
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
                            .evaluate(PLANNER_CHAINCODE, planner::GET_ROBOT, &[&id])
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
                    PLANNER_CHAINCODE,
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
                Err(e) if e.is_refused() => bail!("CompleteTask as {id}: {}", e.for_people()),
                Err(_) => lost += 1,
            }
        }
    }

    /// `count` intents for each of `workers` workers (worker w's from index w × count), each
    /// with its ground truth.
    async fn intents_for(&self, workers: usize, count: usize) -> Result<Vec<(Request, String)>> {
        let mut ids = Vec::new();
        for i in 0..workers * count {
            let (intent, truth) = &self.tasks[i % self.tasks.len()];
            ids.push((self.intent(i / count, intent).await?, truth.clone()));
        }
        Ok(ids)
    }

    async fn submit_plan(self: &Arc<Self>, workers: usize, per_worker: usize) -> Result<Cell> {
        let count = (per_worker / workers).max(3);
        let requests = Arc::new(self.intents_for(workers, count).await?);
        let bench = self.clone();
        self.measure(
            workers,
            count,
            workers * count,
            oracle::SUBMIT_PLAN,
            move |w, k| {
                let (bench, requests) = (bench.clone(), requests.clone());
                async move {
                    let (request, truth) = &requests[w * count + k];
                    let other = format!("{truth};Iris:Photograph");
                    Ok(Some(bench.plan(w, request, truth, &other).await?))
                }
            },
        )
        .await
    }
}

/// Committee phases long enough for the setup of every cell's requests.
const COMMITTEE_PHASE_SECONDS: &str = "600";

impl Bench {
    /// The oracle admin proposes the oracle mode, the users' admin approves it.
    async fn oracle_mode(&self, mode: &str) -> Result<()> {
        let phase = COMMITTEE_PHASE_SECONDS;
        skillchain_live::committee_change(
            &self.net,
            oracle::SET_ORACLE_MODE,
            &[mode, "", phase, phase],
        )
        .await
        .with_context(|| format!("setting the oracle mode {mode}"))?;
        Ok(())
    }

    /// Request `id`'s committee round up to its finalization: every node commits to its
    /// answer (the ground truth; mistral's node `other`), then reveals it.
    async fn commit_and_reveal(&self, id: &str, truth: &str, other: &str) -> Result<()> {
        let raw = |i: usize| if i == NODES.len() - 1 { other } else { truth };
        let salt = |i: usize| format!("{:08x}", i + 1);
        for (i, node) in NODES.iter().enumerate() {
            let commitment = commitment_of(id, node, &salt(i), raw(i));
            until_committed(
                &self.nodes[i],
                ORACLE_CHAINCODE,
                oracle::COMMIT_ANSWER,
                &[id, &commitment],
            )
            .await?;
        }
        for i in 0..NODES.len() {
            let args = [id, raw(i), &salt(i)];
            until_committed(
                &self.nodes[i],
                ORACLE_CHAINCODE,
                oracle::REVEAL_ANSWER,
                &args,
            )
            .await?;
        }
        Ok(())
    }

    /// Worker `w` finalizes request `id` as node `w` mod 4, naming the epoch it weighs with;
    /// the number of lost races.
    async fn finalize(&self, w: usize, id: &str) -> Result<usize> {
        let mut lost = 0;
        loop {
            let epoch = self.epoch(w).await?.epoch.to_string();
            match self.nodes[w % NODES.len()]
                .submit(ORACLE_CHAINCODE, oracle::FINALIZE_PLAN, &[id, &epoch])
                .await
            {
                Ok(_) => {
                    self.scored.lock().unwrap().push(id.to_string());
                    return Ok(lost);
                }
                Err(e) => lost_race(oracle::FINALIZE_PLAN, e, &mut lost).await?,
            }
        }
    }

    async fn finalize_plan(self: &Arc<Self>, workers: usize, per_worker: usize) -> Result<Cell> {
        self.oracle_mode("committee").await?;
        let count = (per_worker / workers).max(3);
        let ids = Arc::new(self.intents_for(workers, count).await?);
        let setup = progress(ids.len(), "committing and revealing");
        let mut rounds = tokio::task::JoinSet::new();
        for w in 0..workers {
            let (bench, ids, bar) = (self.clone(), ids.clone(), setup.clone());
            rounds.spawn(async move {
                for (request, truth) in &ids[w * count..(w + 1) * count] {
                    let other = format!("{truth};Iris:Photograph");
                    bench.commit_and_reveal(&request.id, truth, &other).await?;
                    bar.inc(1);
                }
                Ok::<(), anyhow::Error>(())
            });
        }
        while let Some(done) = rounds.join_next().await {
            done.context("a worker panicked")??;
        }
        setup.finish_and_clear();
        let bench = self.clone();
        let cell = self
            .measure(
                workers,
                count,
                workers * count,
                oracle::FINALIZE_PLAN,
                move |w, k| {
                    let (bench, ids) = (bench.clone(), ids.clone());
                    async move { Ok(Some(bench.finalize(w, &ids[w * count + k].0.id).await?)) }
                },
            )
            .await?;
        self.oracle_mode("report").await?;
        Ok(cell)
    }

    /// Folds every round so far (two folds) and checks the snapshot, and `GetReputations`,
    /// against a sequential replay of every scored round's row sums from its stored report.
    async fn replay_check(&self) -> Result<String> {
        for _ in 0..2 {
            let next = (self.epochs.get_reputation_epoch().await?.epoch + 1).to_string();
            until_committed(
                &self.nodes[0],
                ORACLE_CHAINCODE,
                oracle::FOLD_REPUTATIONS,
                &[&next],
            )
            .await?;
        }
        let ids = self.scored.lock().unwrap().clone();
        let mut replayed: BTreeMap<String, Reputation> = BTreeMap::new();
        for id in &ids {
            let shown = self.epochs.get_request_with_report(id).await?;
            let stored = shown
                .report
                .with_context(|| format!("request {id} has no report"))?;
            for s in &stored.verified.scores {
                let r = replayed.entry(s.provider.clone()).or_default();
                *r = r.record(s.row_sum);
            }
        }
        let by_name = |views: Vec<ReputationView>| -> BTreeMap<String, Reputation> {
            views
                .into_iter()
                .map(|v| (v.provider.clone(), v.reputation()))
                .collect()
        };
        let folded = self.epochs.get_reputation_epoch().await?;
        let snapshot = by_name(folded.standings);
        let live = by_name(self.epochs.get_reputations().await?);
        if snapshot != replayed || live != replayed {
            bail!("the reputations lost or doubled rounds: folded {snapshot:?}, GetReputations {live:?}, replayed from {} rounds {replayed:?}", ids.len());
        }
        Ok(format!(
            "Replay check: after the run every round was folded (epoch {}); the snapshot and GetReputations equal a sequential replay of the row sums of all {} rounds from their stored reports, so no round was lost or counted twice.",
            folded.epoch,
            ids.len()
        ))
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
    for (server, org) in [PROBE_CHAINCODE, ORACLE_CHAINCODE, PLANNER_CHAINCODE]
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
        "oracle.FinalizePlan",
        "oracle.FoldReputations",
        "planner.GetCatalog",
        "planner.CountRunningJobs",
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
        for function in Function::ALL {
            let cell = bench.cell(function, c, args.per_worker).await?;
            cells.insert((c, function), cell);
        }
        eprintln!("concurrency {c}: measured");
    }

    println!("{}\n", args.settings);
    println!("| function | clients | committed | throughput | ratio to probe.Put | latency p50 / p95 | retried (conflict, lagging peer) | retries per call |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for (&(c, function), cell) in &cells {
        let baseline = cells[&(c, Function::ProbePut)].throughput();
        println!(
            "| {} | {c} | {} | {:.1} tx/s | {:.0} % | {:.0} / {:.0} ms | {} | {:.2} |",
            function.label(),
            cell.committed,
            cell.throughput(),
            100.0 * cell.throughput() / baseline,
            percentile(&cell.latencies_ms, 0.5),
            percentile(&cell.latencies_ms, 0.95),
            cell.retries,
            cell.retries as f64 / cell.committed.max(1) as f64
        );
    }
    println!("\n{}", bench.replay_check().await?);
    println!("\nWhere the chaincodes' time goes, from the line each chaincode server logs per transaction (every endorsement of the run, both peers):\n");
    print!("{}", chaincode_table(&bench.net));
    Ok(())
}

//! The daemon loop: checkpointed event stream → round → report → `SubmitPlan`.
//!
//! - On start, and after every reconnect, the event stream is opened from the checkpoint (from
//!   the next commit when there is none) and then every PENDING request is handled: nothing
//!   submitted while the daemon was down, or before its first checkpoint, is missed.
//! - Up to `concurrent_rounds` requests ask the providers at once (each round in a task of its
//!   own; one that has its answers no longer counts), but their reports are submitted one at a
//!   time in ledger order: each report is built with the reputation epoch current at its
//!   submission, and the checkpoint stays a single position — it moves past an event only when
//!   it and every earlier one are handled.
//! - A round starts on `IntentSubmitted` and on `PlanRejected` (the requester rejected the plan:
//!   the request is PENDING again, and the prompt carries the rejected plan and the reason). A
//!   plan that waits for its requester's approval leaves the request PLANNED: done here.
//! - Before a round the request is read again: one that is no longer PENDING (planned by another
//!   oracle daemon, or expired) is done. A chaincode refusal of a request that turns out to be
//!   PLANNED meanwhile is done too. Several daemons can therefore serve the same channel.
//! - The checkpoint moves past an event only once its request is handled (planned, done, or
//!   given up: no quorum, no valid plan, refused). A ledger read error leaves it where it is and
//!   reconnects, so the event is handled again.
//! - Shutdown abandons the rounds in flight (nothing is submitted, the checkpoint stays before
//!   their requests, which are still PENDING and are picked up on the next start); a submission
//!   under way is finished first.
//! - Each report weighs the answers with the snapshot of the latest reputation epoch and names
//!   it (the chaincode re-derives the winner from that snapshot); when the latest epoch has its
//!   rounds, the daemon first begins the next one (`FoldReputations`).
//! - A transient submission error or an MVCC conflict is retried with backoff, each time with the
//!   epoch read afresh and the report rebuilt. A request whose every attempt failed is handled
//!   again every `retry_interval` (providers asked anew) until it is planned or no longer
//!   PENDING; a restart's sweep finds it too, so moving the checkpoint past it loses nothing.

use crate::committee::CommitteeRounds;
use crate::config::{Config, ConfigError};
use crate::metrics::Metrics;
use crate::prompt;
use crate::provider::{Provider, ProviderResult};
use crate::round::{ask_all, build_report, NoReport};
use crate::seam::{CallError, ErrorKind, LedgerEvent, OracleNodeLedger, Stage};
use skillchain_api::events::{self, AnswerEvent, PlanCommitted};
use skillchain_api::oracle::ReputationView;
use skillchain_api::oracle::{Request, RequestStatus};
use skillchain_client::retry::Attempts;
use skillchain_client::{stopped, Backoff, Checkpoint, CheckpointFile, Shutdown};
use skillchain_plan::{Catalog, Conditions, Hundredths};
use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;
use std::time::Duration;
use tracing::Instrument;

/// The events that move a committee round on.
const COMMITTEE_EVENTS: [&str; 2] = [events::ANSWER_COMMITTED, events::ANSWER_REVEALED];
/// Rounds with their answers that may wait for their submission (a bound on memory).
const MAX_ANSWERED_WAITING: usize = 4096;

/// What became of one request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handled {
    Planned,
    /// Not PENDING any more: planned by another daemon (or earlier by this one), or expired.
    AlreadyDone,
    NoQuorum,
    /// Submitted a report without winner: no answer was a valid, feasible plan, so the request
    /// failed on the ledger with every answer's reason.
    NoValidPlan,
    /// Refused by the chaincode (final).
    Refused,
    /// Every submission attempt failed on transient errors or conflicts.
    Failed,
    /// Submitted in committee mode: handed to this node's committee task.
    Committee,
}

impl Handled {
    pub fn label(self) -> &'static str {
        match self {
            Handled::Planned => "planned",
            Handled::AlreadyDone => "already_done",
            Handled::NoQuorum => "no_quorum",
            Handled::NoValidPlan => "no_valid_plan",
            Handled::Refused => "refused",
            Handled::Failed => "failed",
            Handled::Committee => "committee",
        }
    }
}

/// Why a request was not handled to the end.
enum Interrupted {
    Shutdown,
    Ledger(CallError),
}

impl From<CallError> for Interrupted {
    fn from(e: CallError) -> Self {
        Interrupted::Ledger(e)
    }
}

/// The oracle daemon over some ledger.
pub struct Daemon {
    ledger: Arc<dyn OracleNodeLedger>,
    providers: Arc<[Provider]>,
    quorum: usize,
    feedback_rounds: u32,
    concurrent_rounds: usize,
    round_deadline: Duration,
    submit_attempts: u32,
    retry_interval: Duration,
    checkpoint: CheckpointFile,
    metrics: Arc<Metrics>,
    committee: Arc<CommitteeRounds>,
}

/// What asking the providers found for one request.
enum Asked {
    /// Nothing to ask: the request is no longer PENDING.
    NotPending,
    /// A committee-mode request: this node's committee task serves it.
    Committee,
    Answers(Box<Answers>),
}

/// A finished round: the request as read at its start, the catalog and conditions its prompts
/// showed, what each provider gave, and when the round started and ended.
struct Answers {
    request: Request,
    catalog: Catalog,
    conditions: Conditions,
    results: BTreeMap<String, ProviderResult>,
    started: tokio::time::Instant,
    asked: tokio::time::Instant,
}

/// One request's round, asked in a task of its own so that later rounds' providers are asked
/// while an earlier report is submitted; aborted when dropped (shutdown, reconnect).
struct InFlight {
    id: String,
    task: tokio::task::JoinHandle<Result<Asked, CallError>>,
}

impl InFlight {
    async fn finish(&mut self) -> Result<Asked, CallError> {
        match (&mut self.task).await {
            Ok(asked) => asked,
            Err(e) => Err(CallError::new(
                Stage::Answer,
                ErrorKind::Transient,
                &self.id,
                format!("the round of {} stopped: {e}", self.id),
            )),
        }
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// How many `rounds` are still asking their providers, and how many have their answers and
/// wait for their turn to be submitted. Only the first count is bounded by `concurrent_rounds`:
/// a round that has its answers holds no provider connection, and the next ones may ask.
fn load<'a>(rounds: impl Iterator<Item = &'a InFlight>) -> (usize, usize) {
    rounds.fold((0, 0), |(asking, waiting), r| {
        if r.task.is_finished() {
            (asking, waiting + 1)
        } else {
            (asking + 1, waiting)
        }
    })
}

/// Waits for the oldest in-flight event's round (at once for an event without one); `None`
/// for an event without a round.
async fn head_finished(
    in_flight: &mut VecDeque<(LedgerEvent, Option<InFlight>)>,
) -> Option<Result<Asked, CallError>> {
    match in_flight.front_mut() {
        Some((_, Some(round))) => Some(round.finish().await),
        _ => None,
    }
}

/// The request id of an `IntentSubmitted` event: its payload's, else its transaction's (the
/// request id by definition).
fn request_id_of(event: &LedgerEvent) -> String {
    match serde_json::from_slice::<Request>(&event.payload) {
        Ok(e) => e.id,
        Err(e) => {
            tracing::error!(tx_id = %event.tx_id, error = %e, "IntentSubmitted payload has no readable request id; using the transaction id");
            event.tx_id.clone()
        }
    }
}

impl Daemon {
    /// Builds the provider clients (reading their API keys from the environment).
    pub fn new(
        config: &Config,
        ledger: Arc<dyn OracleNodeLedger>,
        metrics: Arc<Metrics>,
    ) -> Result<Daemon, ConfigError> {
        let providers = config
            .providers
            .iter()
            .enumerate()
            .map(|(i, p)| Provider::from_config(p, i))
            .collect::<Result<Arc<[Provider]>, _>>()?;
        let committee = Arc::new(CommitteeRounds::new(
            ledger.clone(),
            providers.clone(),
            config.committee_journal(),
            (config.round_deadline(), config.feedback_rounds),
            metrics.clone(),
        ));
        Ok(Daemon {
            committee,
            ledger,
            providers,
            quorum: config.quorum(),
            feedback_rounds: config.feedback_rounds,
            concurrent_rounds: config.concurrent_rounds,
            round_deadline: config.round_deadline(),
            submit_attempts: config.submit_attempts,
            retry_interval: config.retry_interval(),
            checkpoint: CheckpointFile::new(&config.checkpoint_file),
            metrics,
        })
    }

    /// Runs until `shutdown` becomes true. Fails only if the checkpoint cannot be read or written.
    pub async fn run(&self, mut shutdown: Shutdown) -> std::io::Result<()> {
        let mut checkpoint = self.checkpoint.load()?;
        if let Some(cp) = &checkpoint {
            self.metrics.checkpoint(cp.block);
            tracing::info!(block = cp.block, tx_id = %cp.tx_id, "resuming from checkpoint");
        }
        self.check_setup().await;
        let mut reconnect = Backoff::reconnect();
        while !*shutdown.borrow() {
            let opened = tokio::select! {
                _ = stopped(&mut shutdown) => break,
                opened = self.ledger.follow(checkpoint.clone()) => opened,
            };
            let mut events = match opened {
                Ok(events) => events,
                Err(e) => {
                    self.metrics.error("ledger", "events");
                    tracing::warn!(error = %e, retry_in_ms = reconnect.delay().as_millis() as u64, "cannot open the event stream");
                    if !reconnect.sleep(&mut shutdown).await {
                        break;
                    }
                    continue;
                }
            };
            let mut failed = Vec::new();
            let mut retry = tokio::time::interval(self.retry_interval);
            retry.reset();
            match self.sweep(&mut shutdown, &mut failed).await {
                Err(Interrupted::Shutdown) => break,
                Err(Interrupted::Ledger(e)) => {
                    self.metrics.error("ledger", "read");
                    tracing::warn!(error = %e, "cannot list PENDING requests; will retry after reconnecting");
                }
                Ok(()) => {}
            }
            // Events in ledger order, each with the round started for it (IntentSubmitted only).
            let mut in_flight: VecDeque<(LedgerEvent, Option<InFlight>)> = VecDeque::new();
            loop {
                let (asking, waiting) = load(in_flight.iter().filter_map(|(_, r)| r.as_ref()));
                tokio::select! {
                    biased;
                    _ = stopped(&mut shutdown) => {
                        self.abandon(in_flight.iter().filter_map(|(_, r)| r.as_ref()));
                        return Ok(());
                    }
                    // New events first: their rounds ask while earlier answers are submitted.
                    event = events.next(), if asking < self.concurrent_rounds && waiting < MAX_ANSWERED_WAITING => {
                        let Some((_, event)) = event else {
                            tracing::warn!("event stream ended; reconnecting from the checkpoint");
                            break;
                        };
                        reconnect.reset();
                        let round = events::ROUND_EVENTS.contains(&event.name.as_str()).then(|| self.start_round(request_id_of(&event)));
                        if COMMITTEE_EVENTS.contains(&event.name.as_str()) {
                            if let Ok(e) = serde_json::from_slice::<AnswerEvent>(&event.payload) {
                                self.committee.serve(&e.request_id);
                            }
                        }
                        in_flight.push_back((event, round));
                    }
                    // The oldest event's round has its answers: submit, then move the checkpoint.
                    asked = head_finished(&mut in_flight), if !in_flight.is_empty() => {
                        let (event, round) = in_flight.pop_front().expect("a head");
                        if let (Some(round), Some(asked)) = (round, asked) {
                            match self.conclude(&round.id, asked).await {
                                Ok(Handled::Failed) => failed.push(round.id.clone()),
                                Ok(_) => {}
                                Err(e) => {
                                    self.metrics.error("ledger", "read");
                                    tracing::warn!(request_id = %round.id, error = %e, "ledger read failed; reconnecting, the event will be handled again");
                                    break;
                                }
                            }
                        }
                        let cp = Checkpoint::after(&event);
                        self.checkpoint.save(&cp)?;
                        self.metrics.checkpoint(cp.block);
                        checkpoint = Some(cp);
                    }
                    _ = retry.tick(), if !failed.is_empty() && in_flight.is_empty() => {
                        let again = std::mem::take(&mut failed);
                        tracing::info!(count = again.len(), "trying the failed requests again");
                        match self.handle_all(&again, &mut shutdown, &mut failed).await {
                            Ok(()) => {}
                            Err(Interrupted::Shutdown) => return Ok(()),
                            Err(Interrupted::Ledger(e)) => {
                                self.metrics.error("ledger", "read");
                                tracing::warn!(error = %e, "ledger read failed; reconnecting");
                                break;
                            }
                        }
                    }
                }
            }
            // Unfinished rounds are dropped (aborted): their events come again from the checkpoint.
            drop(in_flight);
            if !reconnect.sleep(&mut shutdown).await {
                break;
            }
        }
        tracing::info!("stopped");
        Ok(())
    }

    /// Logs what does not fit between this node's config and the ledger (never fatal).
    async fn check_setup(&self) {
        let (standings, catalog) = match (
            self.ledger.standings().await,
            self.ledger.catalog().await,
        ) {
            (Ok(s), Ok(c)) => (s, c),
            (Err(e), _) | (_, Err(e)) => {
                tracing::warn!(error = %e, "cannot read the registered providers or the catalog yet");
                return;
            }
        };
        self.record_reputations(&standings);
        for p in self.providers.iter() {
            match standings.iter().find(|s| s.provider == p.name()) {
                None => {
                    tracing::warn!(provider = %p.name(), "configured provider is not registered on the ledger; its answers cannot be reported")
                }
                Some(s) if s.model != p.model() => {
                    tracing::info!(provider = %p.name(), configured = %p.model(), registered = %s.model, "model differs from the registered one; the report names the registered model")
                }
                Some(_) => {}
            }
            if let Some(template) = p.template() {
                let missing = prompt::uncovered_robots(&catalog, template);
                if !missing.is_empty() {
                    tracing::warn!(provider = %p.name(), robots = %missing.join(", "), "the prompt template has no {{catalog}} and never mentions these catalog robot types");
                }
            }
        }
        for s in &standings {
            if !self.providers.iter().any(|p| p.name() == s.provider) {
                tracing::warn!(provider = %s.provider, "registered provider is not configured here; it will be reported as an error");
            }
        }
    }

    fn record_reputations(&self, standings: &[ReputationView]) {
        let initial = Hundredths(100 * standings.len() as u64);
        for s in standings {
            self.metrics
                .reputation(&s.provider, s.reputation().value(initial).as_f64());
        }
    }

    /// Handles every PENDING request; those whose submissions all failed go to `failed`.
    async fn sweep(
        &self,
        shutdown: &mut Shutdown,
        failed: &mut Vec<String>,
    ) -> Result<(), Interrupted> {
        let pending = self.ledger.pending_requests().await?;
        if !pending.is_empty() {
            tracing::info!(count = pending.len(), "picking up PENDING requests");
        }
        let ids: Vec<String> = pending.into_iter().map(|r| r.id).collect();
        self.handle_all(&ids, shutdown, failed).await
    }

    /// Handles `ids`, up to `concurrent_rounds` asked at once, submitted in order; those whose
    /// submissions all failed go to `failed`.
    async fn handle_all(
        &self,
        ids: &[String],
        shutdown: &mut Shutdown,
        failed: &mut Vec<String>,
    ) -> Result<(), Interrupted> {
        let mut waiting = ids.iter();
        let mut in_flight: VecDeque<InFlight> = VecDeque::new();
        loop {
            while load(in_flight.iter()).0 < self.concurrent_rounds
                && in_flight.len() < MAX_ANSWERED_WAITING
            {
                match waiting.next() {
                    Some(id) => in_flight.push_back(self.start_round(id.clone())),
                    None => break,
                }
            }
            let Some(mut round) = in_flight.pop_front() else {
                return Ok(());
            };
            let asked = tokio::select! {
                _ = stopped(shutdown) => {
                    self.abandon(std::iter::once(&round).chain(&in_flight));
                    return Err(Interrupted::Shutdown);
                }
                asked = round.finish() => asked,
            };
            if self.conclude(&round.id, asked).await? == Handled::Failed {
                failed.push(round.id.clone());
            }
        }
    }

    /// Starts asking the providers about request `id` in the background.
    fn start_round(&self, id: String) -> InFlight {
        let span = tracing::info_span!("request", request_id = %id);
        let (ledger, providers, metrics, committee) = (
            self.ledger.clone(),
            self.providers.clone(),
            self.metrics.clone(),
            self.committee.clone(),
        );
        let (round_deadline, feedback_rounds) = (self.round_deadline, self.feedback_rounds);
        let request_id = id.clone();
        let task = tokio::spawn(
            async move {
                let started = tokio::time::Instant::now();
                let request = ledger.request(&request_id).await?;
                if request.status != RequestStatus::Pending {
                    tracing::info!(
                        status = request.status.as_str(),
                        "request is not PENDING; nothing to do"
                    );
                    return Ok(Asked::NotPending);
                }
                if request.committee.is_some() {
                    committee.serve(&request_id);
                    return Ok(Asked::Committee);
                }
                let catalog = ledger.catalog().await?;
                let conditions = ledger.conditions().await?;
                let deadline = tokio::time::Instant::now() + round_deadline;
                tracing::info!(providers = providers.len(), "round started");
                let results = ask_all(
                    &providers,
                    (&catalog, &conditions),
                    prompt::Task::of(&request),
                    feedback_rounds,
                    deadline,
                    &metrics,
                )
                .await;
                let asked = tokio::time::Instant::now();
                metrics.stage("providers", (asked - started).as_secs_f64());
                Ok(Asked::Answers(Box::new(Answers {
                    request,
                    catalog,
                    conditions,
                    results,
                    started,
                    asked,
                })))
            }
            .instrument(span),
        );
        InFlight { id, task }
    }

    /// Counts rounds dropped at shutdown: their requests stay PENDING for the next start.
    fn abandon<'a>(&self, rounds: impl Iterator<Item = &'a InFlight>) {
        let count = rounds.map(|_| self.metrics.request("abandoned")).count();
        if count > 0 {
            tracing::warn!(
                count,
                "shutting down: rounds abandoned, their requests stay PENDING"
            );
        }
    }

    /// Ends a round: a report from its answers, weighed with the reputation epoch of the moment.
    async fn conclude(
        &self,
        id: &str,
        asked: Result<Asked, CallError>,
    ) -> Result<Handled, CallError> {
        let span = tracing::info_span!("request", request_id = %id);
        let handled = async {
            match asked? {
                Asked::NotPending => Ok(Handled::AlreadyDone),
                Asked::Committee => Ok(Handled::Committee),
                Asked::Answers(answers) => self.submit(id, &answers).await,
            }
        }
        .instrument(span)
        .await;
        if let Ok(h) = &handled {
            self.metrics.request(h.label());
        }
        handled
    }

    /// Builds the report and submits it, retrying transient errors and conflicts with fresh
    /// reputations.
    async fn submit(&self, id: &str, answers: &Answers) -> Result<Handled, CallError> {
        let stage = |name: &str, since: tokio::time::Instant| {
            self.metrics.stage(name, since.elapsed().as_secs_f64())
        };
        stage("queued", answers.asked);
        let mut attempts = Attempts::new(self.submit_attempts, Backoff::resubmit());
        loop {
            let attempt = attempts.number();
            let building = tokio::time::Instant::now();
            let epoch = self.ledger.epoch_to_weigh_with().await?;
            let built = build_report(
                &answers.request,
                &epoch,
                &answers.results,
                (&answers.catalog, &answers.conditions),
                self.quorum,
            );
            let report = match built {
                Ok(report) => report,
                Err(why @ (NoReport::NoQuorum { .. } | NoReport::NoProviders)) => {
                    tracing::warn!(reason = %why, "no plan submitted; the request is left to expire");
                    return Ok(Handled::NoQuorum);
                }
            };
            let json = serde_json::to_string(&report).expect("a report serialises");
            stage("report", building);
            if attempt == 1 {
                stage("event_to_submit", answers.started);
            }
            let submitting = tokio::time::Instant::now();
            match self.ledger.submit_plan(id, &json).await {
                Ok(payload) => {
                    stage("submit", submitting);
                    let Some(winner) = &report.winner else {
                        tracing::warn!("no answer is a valid, feasible plan; the request failed on the ledger with each answer's reason");
                        return Ok(Handled::NoValidPlan);
                    };
                    // Every round counted, those of the epochs not folded yet included.
                    if let Ok(standings) = self.ledger.standings().await {
                        self.record_reputations(&standings);
                    }
                    match serde_json::from_slice::<PlanCommitted>(&payload) {
                        Ok(committed) => {
                            tracing::info!(winner = %committed.winner, plan = %committed.plan, "plan committed");
                        }
                        Err(_)
                            if serde_json::from_slice::<Request>(&payload)
                                .is_ok_and(|r| r.awaits_approval()) =>
                        {
                            tracing::info!(winner = %winner.provider, "plan verified; it waits for the requester's approval");
                        }
                        Err(e) => {
                            tracing::info!(winner = %winner.provider, error = %e, "plan committed; its PlanCommitted payload is unreadable")
                        }
                    }
                    return Ok(Handled::Planned);
                }
                Err(e) if e.is_refused() => {
                    let now = self.ledger.request(id).await?;
                    if now.status == RequestStatus::Planned {
                        tracing::info!(
                            planned_tx_id = now.planned_tx_id.as_deref().unwrap_or(""),
                            "already planned by another oracle; done"
                        );
                        return Ok(Handled::AlreadyDone);
                    }
                    self.metrics.error("ledger", "refused");
                    tracing::error!(error = %e.for_people(), "SubmitPlan refused by the chaincode");
                    return Ok(Handled::Refused);
                }
                Err(e) => {
                    let kind = if e.is_conflict() {
                        "mvcc_conflict"
                    } else {
                        "transient"
                    };
                    self.metrics.error("ledger", kind);
                    tracing::warn!(attempt, error = %e, "SubmitPlan failed; retrying with the reputation epoch read afresh");
                    if !attempts.again(&e).await {
                        break;
                    }
                }
            }
        }
        tracing::error!(
            attempts = self.submit_attempts,
            "SubmitPlan failed on every attempt; the request stays PENDING"
        );
        Ok(Handled::Failed)
    }
}

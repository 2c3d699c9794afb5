//! This daemon as one node of the oracle committee (requests submitted in committee mode, see
//! `skillchain_chaincode::committee`): it asks only its own provider, commits to the answer,
//! reveals it once the commit phase closed, and finalizes when the reveals are in.
//!
//! - Each committee request is served by a task of its own that reads the round from the ledger,
//!   does this node's next step, and sleeps until an event about the request (`AnswerCommitted`,
//!   `AnswerRevealed`, which the daemon's event loop passes on) or the next deadline, at most
//!   [`MAX_WAIT`]: the ledger is the state, so a restarted node picks up where it was.
//! - An answer that is not a valid, feasible plan is asked for again with the checker's reason
//!   (`feedback_rounds`, as in report mode) before anything is committed: the commitment binds
//!   the last answer.
//! - The answer and its salt are journaled (atomically, one file per request and planning round:
//!   a round after the requester rejected the plan, on `PlanRejected`, asks anew) before the
//!   commitment is submitted: a node killed between commit and reveal reveals the same answer
//!   after its restart, and one killed before its commitment landed commits the journaled one.
//!   A provider that gave no answer is journaled too, so it is not asked again: the node then
//!   only helps finalize.
//! - Every node finalizes once the round allows it, the n-th node of the committee
//!   [`FINALIZE_STAGGER`] × n later, so that usually the first one alone does; a later
//!   `FinalizePlan` is refused because the request is no longer PENDING, which is logged as done.
//! - Any other refusal of this node's commitment, reveal or finalize may persist (a node the
//!   chaincode no longer accepts, a clock far from the peers'): the task tries again after
//!   [`FIRST_REFUSAL_BACKOFF`], doubled on each refusal up to [`MAX_REFUSAL_BACKOFF`] and never
//!   past the phase's deadline; it logs a refusal once per request and step, and gives up once
//!   the request's own deadline (`expiresAt`) has passed, when ExpireRequest may end it anyway.

use crate::metrics::Metrics;
use crate::prompt::Task;
use crate::provider::{Provider, ProviderResult};
use crate::round::ask_all;
use crate::seam::{CallError, OracleNodeLedger};
use rand::RngCore;
use serde::{Deserialize, Serialize};
use skillchain_api::committee::{commitment_of, phase, Phase};
use skillchain_api::oracle;
use skillchain_api::oracle::RequestWithReport;
use skillchain_api::oracle::{Request, RequestStatus};
use skillchain_api::time::{Clocks, Timestamp};
use skillchain_client::retry::Attempts;
use skillchain_client::{write_atomic, Backoff};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::Notify;
use tracing::Instrument;

/// Longest sleep of a request's task without an event (events can be missed over a reconnect).
pub const MAX_WAIT: Duration = Duration::from_secs(2);
/// First wait after the chaincode refused this node's step, doubled on each further refusal.
pub const FIRST_REFUSAL_BACKOFF: Duration = Duration::from_millis(250);
/// Longest wait between two tries of a refused step.
pub const MAX_REFUSAL_BACKOFF: Duration = Duration::from_secs(30);
/// Submission attempts of one commitment, reveal or finalize on transient errors and conflicts.
const SUBMIT_ATTEMPTS: u32 = 5;
/// How much later than the node before it in the committee a node finalizes: the first node
/// finalizes at once, the others only if it has not (finalizing nodes collide in MVCC).
const FINALIZE_STAGGER: Duration = Duration::from_millis(700);

/// What this node answered for a request, kept until the request is decided.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
struct Journaled {
    /// `None`: its provider gave no answer; nothing is committed.
    raw: Option<String>,
    salt: String,
}

/// What a request's task does next.
enum Next {
    Done,
    Wait(Duration),
    /// The chaincode refused `function` of this node: try again after a backoff, no later than
    /// `phase_ends` (past it the round needs another step), unless the request's `expires_at`
    /// has passed.
    Refused {
        function: &'static str,
        reason: String,
        phase_ends: Option<Timestamp>,
        expires_at: Timestamp,
    },
}

/// The refusals a request's task met in a row, and which steps' refusals it has logged.
#[derive(Default)]
struct Refusals {
    in_a_row: u32,
    logged: Vec<&'static str>,
}

impl Refusals {
    /// How long to wait before trying the refused step again, or `None` to give up.
    fn next(
        &mut self,
        function: &'static str,
        reason: &str,
        phase_ends: Option<Timestamp>,
        expires_at: Timestamp,
        now: Timestamp,
    ) -> Option<Duration> {
        if now > expires_at {
            tracing::warn!(function, reason, %expires_at, "still refused after the request's deadline; giving up on it");
            return None;
        }
        let backoff = FIRST_REFUSAL_BACKOFF
            .saturating_mul(1 << self.in_a_row.min(16))
            .min(MAX_REFUSAL_BACKOFF);
        self.in_a_row += 1;
        if self.logged.contains(&function) {
            tracing::debug!(function, reason, attempts = self.in_a_row, "refused again");
        } else {
            self.logged.push(function);
            tracing::warn!(function, reason, %expires_at, "refused; trying again with a growing wait until the request's deadline (logged once)");
        }
        let until_phase_ends = phase_ends.map_or(backoff, |end| now.duration_until(end));
        Some(backoff.min(until_phase_ends).max(FIRST_REFUSAL_BACKOFF))
    }
}

/// This daemon's rounds as one committee node (commit, reveal, finalize; one task per request):
/// its identity's oracle id, the providers configured here (it asks the one the committee binds
/// to it) and the journal folder.
pub struct CommitteeRounds {
    ledger: Arc<dyn OracleNodeLedger>,
    node_id: String,
    providers: Arc<[Provider]>,
    journal: PathBuf,
    round_deadline: Duration,
    /// Asked again before committing when the answer is not a valid, feasible plan.
    feedback_rounds: u32,
    metrics: Arc<Metrics>,
    serving: Mutex<HashMap<String, Arc<Notify>>>,
}

/// Why a step of this node's round could not be taken now; it is tried again.
#[derive(Debug, thiserror::Error)]
enum StepFailed {
    #[error(transparent)]
    Ledger(#[from] CallError),
    #[error("cannot journal the answer in {0}")]
    Journal(String),
}

impl CommitteeRounds {
    pub fn new(
        ledger: Arc<dyn OracleNodeLedger>,
        providers: Arc<[Provider]>,
        journal: PathBuf,
        (round_deadline, feedback_rounds): (Duration, u32),
        metrics: Arc<Metrics>,
    ) -> CommitteeRounds {
        CommitteeRounds {
            node_id: ledger.identity().to_string(),
            ledger,
            providers,
            journal,
            round_deadline,
            feedback_rounds,
            metrics,
            serving: Mutex::new(HashMap::new()),
        }
    }

    /// Serves committee request `id` in a task of its own, or wakes the task that does.
    pub fn serve(self: &Arc<Self>, id: &str) {
        let mut serving = self.serving.lock().unwrap();
        if let Some(notify) = serving.get(id) {
            notify.notify_one();
            return;
        }
        let notify = Arc::new(Notify::new());
        serving.insert(id.to_string(), notify.clone());
        let (node, id) = (self.clone(), id.to_string());
        let span = tracing::info_span!("committee", request_id = %id, node = %node.node_id);
        tokio::spawn(
            async move {
                let mut finalizable_since = None;
                let mut refusals = Refusals::default();
                loop {
                    let wait = match node.step(&id, &mut finalizable_since).await {
                        Ok(Next::Done) => break,
                        Ok(Next::Wait(wait)) => {
                            refusals.in_a_row = 0;
                            wait.min(MAX_WAIT)
                        }
                        Ok(Next::Refused {
                            function,
                            reason,
                            phase_ends,
                            expires_at,
                        }) => {
                            let now = node.ledger.now();
                            match refusals.next(function, &reason, phase_ends, expires_at, now) {
                                // Not woken by events: the others' steps do not lift this
                                // refusal, and the wait never passes the phase's end.
                                Some(backoff) => {
                                    tokio::time::sleep(backoff).await;
                                    continue;
                                }
                                None => break,
                            }
                        }
                        Err(e) => {
                            node.metrics.error("ledger", "read");
                            tracing::warn!(error = %e, "ledger call failed; trying again");
                            MAX_WAIT
                        }
                    };
                    tokio::select! {
                        _ = notify.notified() => {}
                        _ = tokio::time::sleep(wait) => {}
                    }
                }
                node.serving.lock().unwrap().remove(&id);
                node.forget(&id);
            }
            .instrument(span),
        );
    }

    /// This node's next step for request `id`, from the round on the ledger (`finalizable_since`:
    /// when this task first saw it ready to finalize).
    async fn step(
        &self,
        id: &str,
        finalizable_since: &mut Option<tokio::time::Instant>,
    ) -> Result<Next, StepFailed> {
        let round = self.ledger.committee_round(id).await?;
        let request = &round.request;
        let Some(committee) = &request.committee else {
            return Ok(Next::Done);
        };
        if request.status != RequestStatus::Pending {
            return Ok(Next::Done);
        }
        let Some(position) = committee
            .nodes
            .iter()
            .position(|n| n.oracle_id == self.node_id)
        else {
            tracing::info!("this node is not in the request's committee");
            return Ok(Next::Done);
        };
        let me = &committee.nodes[position];
        let committed = round
            .commitments()
            .iter()
            .any(|c| c.provider == me.provider);
        let revealed = round.reveals().iter().any(|r| r.provider == me.provider);
        let now = self.ledger.now();
        let refused = |function, reason, phase_ends| Next::Refused {
            function,
            reason,
            phase_ends,
            expires_at: request.expires_at,
        };
        // This node's own clock is both clocks of the round as it sees it.
        let clocks = Clocks {
            stamped: now,
            peer: now,
        };
        match phase(committee, round.commitments(), round.reveals(), clocks) {
            Phase::Committing if !committed => Ok(self
                .commit(&round, &me.provider)
                .await?
                .unwrap_or_else(|reason| {
                    refused(
                        oracle::COMMIT_ANSWER,
                        reason,
                        Some(committee.commit_deadline),
                    )
                })),
            Phase::Committing => Ok(Next::Wait(now.duration_until(committee.commit_deadline))),
            Phase::Revealing { deadline, .. } => {
                if committed && !revealed {
                    Ok(self.reveal(request).await?.unwrap_or_else(|reason| {
                        refused(oracle::REVEAL_ANSWER, reason, Some(deadline))
                    }))
                } else {
                    Ok(Next::Wait(now.duration_until(deadline)))
                }
            }
            Phase::Finalizable | Phase::Failed(_) => {
                let since = *finalizable_since.get_or_insert_with(tokio::time::Instant::now);
                let turn = since + FINALIZE_STAGGER * position as u32;
                if tokio::time::Instant::now() < turn {
                    return Ok(Next::Wait(turn - tokio::time::Instant::now()));
                }
                Ok(self
                    .finalize(id)
                    .await?
                    .unwrap_or_else(|reason| refused(oracle::FINALIZE_PLAN, reason, None)))
            }
        }
    }

    /// The journal of planning round `round` of request `id` (0: `{id}.json`, as before rounds).
    fn journal_file(&self, id: &str, round: usize) -> PathBuf {
        match round {
            0 => self.journal.join(format!("{id}.json")),
            n => self.journal.join(format!("{id}.round{n}.json")),
        }
    }

    fn journaled(&self, request: &Request) -> Option<Journaled> {
        let file = self.journal_file(&request.id, request.planning_round());
        serde_json::from_slice(&std::fs::read(file).ok()?).ok()
    }

    /// Drops the journals of a request no longer waiting for this node (decided, or waiting
    /// for its requester's answer).
    fn forget(&self, id: &str) {
        for round in 0..=oracle::MAX_FEEDBACK_ROUNDS {
            let _ = std::fs::remove_file(self.journal_file(id, round));
        }
    }

    /// Asks this node's provider (unless journaled already), journals, commits; the chaincode's
    /// refusal as `Err`.
    async fn commit(
        &self,
        round: &RequestWithReport,
        provider: &str,
    ) -> Result<Result<Next, String>, StepFailed> {
        let id = round.request.id.as_str();
        let journal = self.journal_file(id, round.request.planning_round());
        let journaled = match self.journaled(&round.request) {
            Some(journaled) => journaled,
            None => {
                let Some(client) = self.providers.iter().find(|p| p.name() == provider) else {
                    tracing::error!(provider, "the committee binds this node to a provider that is not configured here; not answering");
                    return Ok(Ok(Next::Done));
                };
                let catalog = self.ledger.catalog().await?;
                let conditions = self.ledger.conditions().await?;
                let deadline = tokio::time::Instant::now() + self.round_deadline;
                let results = ask_all(
                    std::slice::from_ref(client),
                    (&catalog, &conditions),
                    Task::of(&round.request),
                    self.feedback_rounds,
                    deadline,
                    &self.metrics,
                )
                .await;
                let raw = match results.get(provider) {
                    Some(ProviderResult::Answered { raw, .. }) => Some(raw.clone()),
                    Some(ProviderResult::Missing { kind, detail, .. }) => {
                        tracing::warn!(provider, reason = kind.label(), detail = %detail, "no answer; this node commits nothing");
                        None
                    }
                    None => None,
                };
                let mut salt = [0u8; 16];
                rand::rng().fill_bytes(&mut salt);
                let journaled = Journaled {
                    raw,
                    salt: skillchain_api::hex(&salt),
                };
                std::fs::create_dir_all(&self.journal)
                    .and_then(|()| {
                        write_atomic(
                            &journal,
                            &serde_json::to_vec(&journaled).expect("a journal entry serialises"),
                        )
                    })
                    .map_err(|e| StepFailed::Journal(format!("{}: {e}", self.journal.display())))?;
                journaled
            }
        };
        let Some(raw) = &journaled.raw else {
            return Ok(Ok(Next::Wait(MAX_WAIT)));
        };
        let commitment = commitment_of(id, &self.node_id, &journaled.salt, raw);
        let committed = self
            .submit(oracle::COMMIT_ANSWER, &[id, &commitment])
            .await?;
        Ok(committed.map(|_| {
            tracing::info!("answer committed");
            Next::Wait(Duration::ZERO)
        }))
    }

    /// Reveals the journaled answer; the chaincode's refusal as `Err`.
    async fn reveal(&self, request: &Request) -> Result<Result<Next, String>, CallError> {
        let id = request.id.as_str();
        let Some(Journaled {
            raw: Some(raw),
            salt,
        }) = self.journaled(request)
        else {
            let journal = self.journal_file(id, request.planning_round());
            tracing::error!(journal = %journal.display(), "committed, but the journaled answer is gone: it cannot be revealed");
            return Ok(Ok(Next::Done));
        };
        let revealed = self
            .submit(oracle::REVEAL_ANSWER, &[id, &raw, &salt])
            .await?;
        Ok(revealed.map(|_| {
            tracing::info!("answer revealed");
            Next::Wait(Duration::ZERO)
        }))
    }

    /// Finalizes; a refusal other than "decided already" as `Err` (this node's clock may run
    /// ahead of the transaction's, so the round is not finalizable yet).
    async fn finalize(&self, id: &str) -> Result<Result<Next, String>, CallError> {
        // Named, so that a fold ordered beside the finalization does not invalidate it.
        let epoch = self.ledger.epoch_to_weigh_with().await?.epoch.to_string();
        match self.submit(oracle::FINALIZE_PLAN, &[id, &epoch]).await? {
            Ok(_) => {
                tracing::info!("plan finalized");
                self.metrics.request("planned");
                Ok(Ok(Next::Done))
            }
            Err(refusal)
                if refusal.contains("already PLANNED") || refusal.contains("is FAILED") =>
            {
                tracing::info!("finalized by another node: done");
                Ok(Ok(Next::Done))
            }
            Err(refusal) => Ok(Err(refusal)),
        }
    }

    /// Submits, retrying transient errors and conflicts; the chaincode's refusal as `Err`.
    async fn submit(
        &self,
        function: &str,
        args: &[&str],
    ) -> Result<Result<Vec<u8>, String>, CallError> {
        let mut attempts = Attempts::new(SUBMIT_ATTEMPTS, Backoff::resubmit());
        loop {
            match self.ledger.submit_oracle(function, args).await {
                Ok(payload) => return Ok(Ok(payload)),
                Err(e) if e.is_refused() => return Ok(Err(e.for_people())),
                Err(e) => {
                    tracing::warn!(attempt = attempts.number(), function, error = %e, "submission failed");
                    if !attempts.again(&e).await {
                        return Err(e);
                    }
                }
            }
        }
    }
}

//! What each page of the console shows, read from the ledger through the [`CommandLedger`] seam and
//! nothing else: the console keeps no state, so two consoles on one channel show the same.
//! Each function asks the chaincodes' own queries and joins their answers; rendering is
//! [`crate::html`]'s.

use crate::ConsoleError;
use serde::de::DeserializeOwned;
use skillchain_api::oracle::{
    HistoryEntry, ReputationView, Request, RequestStatus, RequestWithReport,
};
use skillchain_api::planner::{
    CatalogRecord, Job, JobStatus, JobStep, Robot, RobotTypeRecord, StepStatus,
};
use skillchain_api::report::{MissingReason, Selection, StoredReport, VerifiedRound};
use skillchain_api::time::Timestamp;
use skillchain_api::Page;
use skillchain_api::{oracle, planner};
use skillchain_client::contracts::decode_catalog;
use skillchain_commands::seam::{Chaincode, CommandLedger};
use skillchain_plan::{parse_plan, Catalog, Conditions, Hundredths, Reputation};
use skillchain_plan_words::plan_text_in_words;
use std::collections::BTreeMap;

/// Largest page the chaincodes' list functions give.
const PAGE_SIZE: &str = "100";

/// Where an intent is, from its request and its job together, in the contracts' own words: the
/// request's status until its job exists (a request fails when no plan was committed in time
/// or when no answer was a valid, feasible plan), then the job's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntentStatus {
    /// PENDING, FAILED, or PLANNED with its job not on the planner yet.
    Request(RequestStatus),
    /// PLANNED, its plan waiting for the requester's approval (no job until then).
    AwaitingApproval,
    /// RUNNING, COMPLETED or FAILED.
    Job(JobStatus),
}

impl IntentStatus {
    pub fn of(request: &Request, job: Option<&Job>) -> IntentStatus {
        match (request.status, job) {
            (RequestStatus::Planned, Some(job)) => IntentStatus::Job(job.status),
            _ if request.awaits_approval() => IntentStatus::AwaitingApproval,
            (status, _) => IntentStatus::Request(status),
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            IntentStatus::Request(status) => status.as_str(),
            IntentStatus::AwaitingApproval => "AWAITING_APPROVAL",
            IntentStatus::Job(status) => status.as_str(),
        }
    }
}

/// One line of the intents list.
#[derive(Debug, Clone, PartialEq)]
pub struct IntentRow {
    pub request: Request,
    pub status: IntentStatus,
    /// Steps done and steps in all, once there is a job.
    pub progress: Option<(usize, usize)>,
}

/// A provider's answer as the report holds it, with what the contract made of it.
#[derive(Debug, Clone, PartialEq)]
pub struct AnswerView {
    pub provider: String,
    pub model: String,
    /// The answer verbatim; `None` when the provider gave none.
    pub raw: Option<String>,
    /// The parsed plan, or why there is none (the parser's own reason for an invalid answer).
    pub plan: Result<String, String>,
    pub latency_ms: Option<u64>,
}

/// One provider's line of the vote: its row sum, weighed by its reputation.
#[derive(Debug, Clone, PartialEq)]
pub struct VoteRow {
    pub provider: String,
    pub row_sum: Hundredths,
    pub reputation_before: f64,
    pub weighted: f64,
    pub reputation_after: f64,
    pub winner: bool,
}

/// The oracle's vote on one request, as OracleSC verified and stored it.
#[derive(Debug, Clone, PartialEq)]
pub struct VoteView {
    pub method: String,
    pub submitted_by: String,
    pub tx_id: String,
    pub answers: Vec<AnswerView>,
    /// Matrix rows and columns follow this order.
    pub providers: Vec<String>,
    pub matrix: Vec<Vec<Hundredths>>,
    pub rows: Vec<VoteRow>,
    /// The winner, its plan and why; `None` when no provider gave a valid plan.
    pub winner: Option<(String, String, String)>,
}

/// Everything the page of one intent shows.
#[derive(Debug, Clone)]
pub struct IntentDetail {
    pub request: Request,
    pub status: IntentStatus,
    /// The committed plan in words (`skillchain-plan-words`), once there is one.
    pub plan_words: Option<String>,
    pub vote: Option<VoteView>,
    pub job: Option<Job>,
    pub history: Vec<HistoryEntry>,
}

/// A robot instance and the step it works on.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotRow {
    pub robot: Robot,
    /// The step it has (request, intent, the step), while busy.
    pub working_on: Option<(String, String, JobStep)>,
}

/// A step waiting for a free instance of its type.
#[derive(Debug, Clone, PartialEq)]
pub struct QueuedStep {
    pub request_id: String,
    pub intent: String,
    pub step: JobStep,
}

/// A robot type of the catalog, its instances and its queue (oldest first, as the planner
/// serves it).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotTypeView {
    pub robot_type: RobotTypeRecord,
    pub robots: Vec<RobotRow>,
    pub queue: Vec<QueuedStep>,
}

/// Reputations now and after each round.
#[derive(Debug, Clone)]
pub struct ReputationHistory {
    pub standings: Vec<ReputationView>,
    /// Where every provider started (the number of providers).
    pub initial: f64,
    /// Rounds in commit order: when, which request, each provider's reputation after it.
    pub rounds: Vec<RoundPoint>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RoundPoint {
    pub at: Timestamp,
    pub request_id: String,
    pub winner: Option<String>,
    pub after: BTreeMap<String, f64>,
}

fn read<T: DeserializeOwned>(function: &'static str, bytes: &[u8]) -> Result<T, ConsoleError> {
    serde_json::from_slice(bytes).map_err(|e| ConsoleError::Unreadable {
        function,
        detail: e.to_string(),
    })
}

async fn ask<T: DeserializeOwned>(
    ledger: &dyn CommandLedger,
    chaincode: Chaincode,
    function: &'static str,
    args: &[&str],
) -> Result<T, ConsoleError> {
    let bytes = ledger
        .evaluate(chaincode, function, args)
        .await
        .map_err(|error| ConsoleError::Ledger { function, error })?;
    read(function, &bytes)
}

/// Every item of a list function (`ListRequests`, `ListJobs`), page after page.
async fn all<T: DeserializeOwned>(
    ledger: &dyn CommandLedger,
    chaincode: Chaincode,
    function: &'static str,
    status: &str,
) -> Result<Vec<T>, ConsoleError> {
    let mut items = Vec::new();
    let mut bookmark = String::new();
    loop {
        let page: Page<T> = ask(
            ledger,
            chaincode,
            function,
            &[status, PAGE_SIZE, bookmark.as_str()],
        )
        .await?;
        items.extend(page.items);
        if page.bookmark.is_empty() {
            return Ok(items);
        }
        bookmark = page.bookmark;
    }
}

/// The job of a request; `None` before its plan is committed (the planner refuses then).
async fn job(ledger: &dyn CommandLedger, id: &str) -> Result<Option<Job>, ConsoleError> {
    match ledger
        .evaluate(Chaincode::Planner, planner::GET_JOB, &[id])
        .await
    {
        Ok(bytes) => read(planner::GET_JOB, &bytes).map(Some),
        Err(e) if e.refusal().is_some() => Ok(None),
        Err(error) => Err(ConsoleError::Ledger {
            function: planner::GET_JOB,
            error,
        }),
    }
}

/// How many requests a page of the console shows; older ones are a link away.
pub const INTENTS_PER_PAGE: usize = 50;
/// How many of the newest requests the reputation history is drawn from.
pub const ROUNDS_SHOWN: usize = 100;

/// One page of the intents list: the newest first, and the bookmark of the next older page.
#[derive(Debug)]
pub struct IntentsPage {
    pub rows: Vec<IntentRow>,
    /// `ListNewestRequests`' bookmark for the page after this one; `None` on the last.
    pub older: Option<String>,
}

/// The newest requests from `bookmark` on (empty: the newest), one page of `size`.
async fn newest(
    ledger: &dyn CommandLedger,
    size: usize,
    bookmark: &str,
) -> Result<(Vec<Request>, Option<String>), ConsoleError> {
    let page: Page<Request> = ask(
        ledger,
        Chaincode::Oracle,
        oracle::LIST_NEWEST_REQUESTS,
        &[&size.to_string(), bookmark],
    )
    .await?;
    Ok((page.items, Some(page.bookmark).filter(|b| !b.is_empty())))
}

/// A page of requests, newest first, with their status and progress: one list read and one
/// GetJob per planned request on it, however long the ledger's history.
pub async fn intents(
    ledger: &dyn CommandLedger,
    bookmark: &str,
) -> Result<IntentsPage, ConsoleError> {
    let (requests, older) = newest(ledger, INTENTS_PER_PAGE, bookmark).await?;
    let mut rows = Vec::with_capacity(requests.len());
    for request in requests {
        let job = match request.status {
            RequestStatus::Planned => job(ledger, &request.id).await?,
            _ => None,
        };
        rows.push(IntentRow {
            status: IntentStatus::of(&request, job.as_ref()),
            progress: job.as_ref().map(|j| {
                let done = j
                    .steps
                    .iter()
                    .filter(|s| s.status == StepStatus::Completed)
                    .count();
                (done, j.steps.len())
            }),
            request,
        });
    }
    Ok(IntentsPage { rows, older })
}

/// The catalog on the ledger, which raw answers are parsed against.
async fn catalog(ledger: &dyn CommandLedger) -> Result<Catalog, ConsoleError> {
    let bytes = ledger
        .evaluate(Chaincode::Planner, planner::GET_CATALOG, &[])
        .await
        .map_err(|error| ConsoleError::Ledger {
            function: planner::GET_CATALOG,
            error,
        })?;
    decode_catalog(&bytes).map_err(|e| ConsoleError::Unreadable {
        function: planner::GET_CATALOG,
        detail: e.text,
    })
}

/// A committed plan in words, over `catalog` and the conditions on the ledger (which say what
/// moves). A text that is no plan (never one the contract committed) is said as why.
async fn plan_words(
    ledger: &dyn CommandLedger,
    plan: &str,
    catalog: &Catalog,
) -> Result<String, ConsoleError> {
    let conditions: Conditions =
        ask(ledger, Chaincode::Oracle, oracle::GET_CONDITIONS, &[]).await?;
    Ok(plan_text_in_words(plan, catalog, &conditions, &[]).unwrap_or_else(|e| e.to_string()))
}

/// The vote of a stored report. An answer the contract scored as an empty plan is parsed again
/// against the catalog to say why (the report keeps no reason).
fn vote(stored: &StoredReport, catalog: &Catalog) -> VoteView {
    let round: &VerifiedRound = &stored.verified;
    let winner = match &round.selection {
        Selection::Winner {
            provider,
            plan,
            reason,
            ..
        } => Some((provider.clone(), plan.clone(), reason.clone())),
        Selection::NoValidPlan => None,
    };
    let answers = stored
        .submitted
        .answers
        .iter()
        .map(|a| {
            let parsed = round
                .scores
                .iter()
                .find(|s| s.provider == a.provider)
                .and_then(|s| s.plan.clone());
            let plan = match (parsed, &a.raw_answer, a.reason) {
                (Some(plan), _, _) => Ok(plan),
                (None, Some(raw), _) => Err(match parse_plan(raw, catalog) {
                    Err(e) => format!("invalid: {e}"),
                    Ok(_) => "invalid against the catalog of its round".to_string(),
                }),
                (None, None, Some(MissingReason::Timeout)) => {
                    Err(with_detail("no answer in time", a.detail.as_deref()))
                }
                (None, None, _) => Err(with_detail("no answer (error)", a.detail.as_deref())),
            };
            AnswerView {
                provider: a.provider.clone(),
                model: a.model.clone(),
                raw: a.raw_answer.clone(),
                plan,
                latency_ms: a.latency_ms,
            }
        })
        .collect();
    let initial = round.initial_reputation;
    let rows = round
        .scores
        .iter()
        .map(|s| VoteRow {
            provider: s.provider.clone(),
            row_sum: s.row_sum,
            reputation_before: s.reputation_before.value(initial).as_f64(),
            weighted: s.weighted,
            reputation_after: s.reputation_after.value(initial).as_f64(),
            winner: winner.as_ref().is_some_and(|(w, _, _)| *w == s.provider),
        })
        .collect();
    VoteView {
        method: round.method.clone(),
        submitted_by: stored.submitted_by.clone(),
        tx_id: stored.tx_id.clone(),
        answers,
        providers: round.providers.clone(),
        matrix: round.matrix.clone(),
        rows,
        winner,
    }
}

fn with_detail(what: &str, detail: Option<&str>) -> String {
    match detail {
        Some(d) if !d.is_empty() => format!("{what}: {d}"),
        _ => what.to_string(),
    }
}

/// One intent: the request, its plan in words, the vote, the job and the transactions that
/// changed it.
pub async fn intent(ledger: &dyn CommandLedger, id: &str) -> Result<IntentDetail, ConsoleError> {
    let shown: RequestWithReport =
        ask(ledger, Chaincode::Oracle, oracle::GET_REQUEST, &[id]).await?;
    let job = match shown.request.plan {
        Some(_) => job(ledger, id).await?,
        None => None,
    };
    // Asked once for both: the answers are parsed against it, and the plan said over it.
    let catalog = if shown.report.is_some() || shown.request.plan.is_some() {
        Some(catalog(ledger).await?)
    } else {
        None
    };
    let vote = (shown.report.as_ref().zip(catalog.as_ref()))
        .map(|(stored, catalog)| vote(stored, catalog));
    let plan_words = match shown.request.plan.as_deref().zip(catalog.as_ref()) {
        Some((plan, catalog)) => Some(plan_words(ledger, plan, catalog).await?),
        None => None,
    };
    let history = ask(ledger, Chaincode::Oracle, oracle::GET_HISTORY, &[id]).await?;
    Ok(IntentDetail {
        status: IntentStatus::of(&shown.request, job.as_ref()),
        plan_words,
        request: shown.request,
        vote,
        job,
        history,
    })
}

/// The fleet by robot type: each instance with the step it works on, and each type's queue.
pub async fn robots(ledger: &dyn CommandLedger) -> Result<Vec<RobotTypeView>, ConsoleError> {
    let types: CatalogRecord = ask(ledger, Chaincode::Planner, planner::GET_CATALOG, &[]).await?;
    let robots: Vec<Robot> = ask(ledger, Chaincode::Planner, planner::LIST_ROBOTS, &[]).await?;
    let running: Vec<Job> = all(ledger, Chaincode::Planner, planner::LIST_JOBS, "RUNNING").await?;
    let mut intents = BTreeMap::new();
    for job in &running {
        let request: Request = ask(
            ledger,
            Chaincode::Oracle,
            oracle::GET_REQUEST,
            &[&job.request_id],
        )
        .await?;
        intents.insert(job.request_id.clone(), request.intent);
    }
    let intent_of = |id: &str| intents.get(id).cloned().unwrap_or_default();
    let mut views: Vec<RobotTypeView> = types
        .robot_types
        .into_iter()
        .map(|robot_type| RobotTypeView {
            robot_type,
            robots: Vec::new(),
            queue: Vec::new(),
        })
        .collect();
    for robot in robots {
        let working_on = robot.current.as_ref().and_then(|at| {
            let job = running.iter().find(|j| j.request_id == at.request_id)?;
            let step = job.steps.get(at.step_index)?.clone();
            Some((at.request_id.clone(), intent_of(&at.request_id), step))
        });
        let row = RobotRow { robot, working_on };
        match views
            .iter_mut()
            .find(|v| v.robot_type.name == row.robot.robot_type)
        {
            Some(view) => view.robots.push(row),
            // A robot of a type the catalog no longer lists still shows.
            None => views.push(RobotTypeView {
                robot_type: RobotTypeRecord {
                    name: row.robot.robot_type.clone(),
                    role: String::new(),
                    skills: Vec::new(),
                },
                robots: vec![row],
                queue: Vec::new(),
            }),
        }
    }
    for job in &running {
        for step in job.steps.iter().filter(|s| s.status == StepStatus::Waiting) {
            if let Some(view) = views
                .iter_mut()
                .find(|v| v.robot_type.name == step.robot_type)
            {
                view.queue.push(QueuedStep {
                    request_id: job.request_id.clone(),
                    intent: intent_of(&job.request_id),
                    step: step.clone(),
                });
            }
        }
    }
    for view in &mut views {
        view.queue.sort_by(|a, b| {
            (a.step.waiting_since, &a.request_id).cmp(&(b.step.waiting_since, &b.request_id))
        });
    }
    Ok(views)
}

/// The standings now, and every provider's reputation after each round of the newest
/// [`ROUNDS_SHOWN`] requests. A round's stored report holds its row sums, but not the running
/// mean after it (rounds of one reputation epoch weigh with the same snapshot and do not see
/// each other), so the history is replayed backwards from the standings, which count every
/// round: the mean after a round is the standings without the row sums of the rounds after it.
pub async fn reputation(ledger: &dyn CommandLedger) -> Result<ReputationHistory, ConsoleError> {
    let standings: Vec<ReputationView> =
        ask(ledger, Chaincode::Oracle, oracle::GET_REPUTATIONS, &[]).await?;
    let (recent, _) = newest(ledger, ROUNDS_SHOWN, "").await?;
    // Every scored round (a FAILED request's report counts too), with its row sums.
    let mut scored = Vec::new();
    let mut initial = Hundredths(100 * standings.len() as u64);
    for request in recent
        .into_iter()
        .filter(|r| r.status != RequestStatus::Pending)
    {
        let shown: RequestWithReport = ask(
            ledger,
            Chaincode::Oracle,
            oracle::GET_REQUEST,
            &[&request.id],
        )
        .await?;
        let Some(stored) = shown.report else { continue };
        initial = stored.verified.initial_reputation;
        let row_sums: BTreeMap<String, Hundredths> = stored
            .verified
            .scores
            .iter()
            .map(|s| (s.provider.clone(), s.row_sum))
            .collect();
        let at = request
            .planned_at
            .or(request.failed_at)
            .unwrap_or(request.created_at);
        scored.push((at, request, row_sums));
    }
    scored.sort_by(|(a, ra, _), (b, rb, _)| (a, &ra.id).cmp(&(b, &rb.id)));
    let mut now: BTreeMap<String, Reputation> = standings
        .iter()
        .map(|s| (s.provider.clone(), s.reputation()))
        .collect();
    let mut rounds = Vec::new();
    for (at, request, row_sums) in scored.into_iter().rev() {
        let after = now
            .iter()
            .map(|(p, r)| (p.clone(), r.value(initial).as_f64()))
            .collect();
        for (provider, row_sum) in row_sums {
            if let Some(r) = now.get_mut(&provider) {
                r.total = Hundredths(r.total.0.saturating_sub(row_sum.0));
                r.rounds = r.rounds.saturating_sub(1);
            }
        }
        if request.status == RequestStatus::Planned {
            rounds.push(RoundPoint {
                at,
                request_id: request.id,
                winner: request.winner,
                after,
            });
        }
    }
    rounds.reverse();
    Ok(ReputationHistory {
        standings,
        initial: initial.as_f64(),
        rounds,
    })
}

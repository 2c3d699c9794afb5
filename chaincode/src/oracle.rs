//! OracleSC, the `oracle` chaincode: intents, verified plans, provider registry and reputations.
//!
//! Keys (composite, so that independent requests never touch the same key):
//! `request/{id}` the request · `requestByStatus/{status}/{createdAt}/{id}` index for listing ·
//! `report/{id}` the stored report with the contract's own derivation · `provider/{name}` a
//! registered provider · `reputation/{name}` its running mean · `conditions` the conditions of
//! the catalog's skills (`SetConditions`), which every SubmitPlan checks each answer against.
//! Every SubmitPlan reads and writes
//! every provider's reputation, so two plans committed in the same block conflict: the running
//! mean is sequential by nature.

use crate::committee::{self, Finalize};
use crate::contract::{
    check_id, decode, json, not_before, page_size, Args, Contract, Outcome, Refusal,
};
use crate::identity::{require, require_member};
use crate::ledger::{composite_key, last_attribute, TxContext, WriteSet};
use crate::refuse;
use crate::report::{report_of, verify, Context, Decision};
use async_trait::async_trait;
use skillchain_api::committee::{OracleMode, RequestCommittee};
use skillchain_api::events::{PlanCommitted, INTENT_SUBMITTED, JOB_FAILED, PLAN_COMMITTED};
use skillchain_api::identity::{FLEET_ADMIN, ORACLE, ORACLE_ADMIN, USER, USERS_ADMIN};
use skillchain_api::oracle::{
    self as api, HistoryEntry, ProviderRecord, ReputationView, Request, RequestStatus,
    RequestWithReport,
};
use skillchain_api::planner::{JobStatus, JobUpdate};
use skillchain_api::report::{ProviderRegistration, Report, StoredReport};
use skillchain_api::{sha256_hex, Page};
use skillchain_plan::{Catalog, Conditions, Hundredths, Reputation};
use std::collections::BTreeMap;

/// Longest intent accepted, in bytes of UTF-8.
pub const MAX_INTENT_BYTES: usize = 4096;
/// How long a request may wait for a plan before `ExpireRequest` may fail it, by default.
pub const REQUEST_TIMEOUT_SECONDS: u64 = 600;
/// The longest request timeout a server may be given (a week).
pub const MAX_REQUEST_TIMEOUT_SECONDS: u64 = 7 * 24 * 3600;

const REQUEST: &str = "request";
const REQUEST_BY_STATUS: &str = "requestByStatus";
/// Every request's id under its creation time, newest first (`ListNewestRequests`).
const REQUEST_NEWEST_FIRST: &str = "requestNewestFirst";
/// `openRequest/{requesterMsp}/{requester}/{id}` while the request is PENDING: what a requester's
/// quota counts.
const OPEN_REQUEST: &str = "openRequest";
/// The users' admin's limit of open requests per requester (`SetRequestQuota`); absent: none.
const REQUEST_QUOTA: &str = "requestQuota";
const REPORT: &str = "report";
const PROVIDER: &str = "provider";
const REPUTATION: &str = "reputation";
const CONDITIONS: &str = "conditions";

/// The oracle contract; `planner` is the name the planner chaincode is deployed under, and a
/// request may be expired once `request_timeout_seconds` passed without a plan.
pub struct OracleContract {
    pub planner: String,
    pub request_timeout_seconds: u64,
}

impl Default for OracleContract {
    fn default() -> Self {
        OracleContract {
            planner: "planner".into(),
            request_timeout_seconds: REQUEST_TIMEOUT_SECONDS,
        }
    }
}

#[async_trait]
impl Contract for OracleContract {
    async fn invoke(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Result<Vec<u8>, String> {
        let function = crate::contract::function_name(args)?;
        let rest = &args[1..];
        let result = match function.as_str() {
            api::SUBMIT_INTENT => submit_intent(ledger, rest, self.request_timeout_seconds).await,
            api::SUBMIT_PLAN => self.submit_plan(ledger, rest).await,
            api::GET_REQUEST => get_request(ledger, rest).await,
            api::LIST_REQUESTS => list_requests(ledger, rest).await,
            api::LIST_NEWEST_REQUESTS => list_newest_requests(ledger, rest).await,
            api::GET_REPUTATIONS => get_reputations(ledger, rest).await,
            api::REGISTER_ORACLE => register_oracle(ledger, rest).await,
            api::EXPIRE_REQUEST => expire_request(ledger, rest).await,
            api::GET_HISTORY => get_history(ledger, rest).await,
            api::SET_ORACLE_MODE => set_oracle_mode(ledger, rest).await,
            api::GET_COMMITTEE => get_committee(ledger, rest).await,
            api::COMMIT_ANSWER => commit_answer(ledger, rest).await,
            api::REVEAL_ANSWER => reveal_answer(ledger, rest).await,
            api::FINALIZE_PLAN => self.finalize_plan(ledger, rest).await,
            api::SET_CONDITIONS => self.set_conditions(ledger, rest).await,
            api::GET_CONDITIONS => get_conditions(ledger, rest).await,
            api::SET_REQUEST_QUOTA => set_request_quota(ledger, rest).await,
            other => {
                return Err(format!(
                    "unknown function {other:?}; the oracle chaincode has {}",
                    api::FUNCTIONS.join(", ")
                ))
            }
        };
        result.map_err(|e| format!("{function}: {e}"))
    }
}

fn request_key(id: &str) -> String {
    composite_key(REQUEST, &[id])
}

fn open_request_key(request: &Request) -> String {
    composite_key(
        OPEN_REQUEST,
        &[&request.requester_msp, &request.requester, &request.id],
    )
}

fn status_key(request: &Request) -> String {
    composite_key(
        REQUEST_BY_STATUS,
        &[
            request.status.as_str(),
            &request.created_at.sort_key(),
            &request.id,
        ],
    )
}

async fn load_request(ledger: &dyn TxContext, id: &str) -> Outcome<Request> {
    check_id("the request id", id)?;
    match ledger.get_state(&request_key(id)).await? {
        Some(bytes) => decode("request", &bytes),
        None => refuse!("request {id} does not exist"),
    }
}

/// Writes `request`, moving its status index entry when the status changed.
fn store_request(writes: &mut WriteSet, before: Option<&Request>, request: &Request) {
    if let Some(before) = before {
        if before.status != request.status {
            writes.delete(status_key(before));
            if before.status == RequestStatus::Pending {
                writes.delete(open_request_key(before));
            }
        }
    } else {
        writes.put(open_request_key(request), Vec::new());
        writes.put(
            composite_key(
                REQUEST_NEWEST_FIRST,
                &[&request.created_at.newest_first_key(), &request.id],
            ),
            request.id.as_bytes().to_vec(),
        );
    }
    writes.put(status_key(request), request.id.as_bytes().to_vec());
    writes.put_json(request_key(&request.id), request);
}

/// Checks an intent: not empty, not too long, no control characters but tab and newline.
fn check_intent(raw: &[u8]) -> Outcome<&str> {
    let intent = std::str::from_utf8(raw).map_err(|e| {
        Refusal(format!(
            "the intent is not valid UTF-8 (at byte {})",
            e.valid_up_to()
        ))
    })?;
    if intent.trim().is_empty() {
        refuse!("the intent is empty");
    }
    if intent.len() > MAX_INTENT_BYTES {
        refuse!(
            "the intent is {} bytes long; at most {MAX_INTENT_BYTES} are accepted",
            intent.len()
        );
    }
    if let Some((at, c)) = intent
        .char_indices()
        .find(|(_, c)| c.is_control() && !matches!(c, '\n' | '\t'))
    {
        refuse!("the intent contains control character U+{:04X} at byte {at}; only tab and newline are allowed", c as u32);
    }
    Ok(intent)
}

async fn submit_intent(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
    timeout_seconds: u64,
) -> Outcome<Vec<u8>> {
    Args::expect(args, &["intent"])?;
    let caller = ledger.caller()?;
    require(&caller, USER, "submit an intent")?;
    let intent = check_intent(&args[0])?;
    let now = ledger.tx_timestamp()?;
    check_quota(ledger, &caller.msp_id, &caller.enrollment_id).await?;
    let settings = committee::load_settings(ledger).await?;
    let committee = match settings.mode {
        OracleMode::Report => None,
        OracleMode::Committee => Some(committee::committee_for_new_request(
            &settings,
            &load_providers(ledger).await?,
            now,
        )?),
    };
    // A committee's round may run to its last reveal deadline: expiry never cuts it short.
    let expires_at = committee
        .as_ref()
        .map(RequestCommittee::last_reveal_deadline)
        .map_or(now.plus_seconds(timeout_seconds), |last| {
            last.max(now.plus_seconds(timeout_seconds))
        });
    let request = Request {
        id: ledger.tx_id(),
        intent: intent.to_string(),
        intent_hash: sha256_hex(intent.as_bytes()),
        requester: caller.enrollment_id.clone(),
        requester_msp: caller.msp_id.clone(),
        status: RequestStatus::Pending,
        created_at: now,
        expires_at,
        plan: None,
        winner: None,
        planned_tx_id: None,
        planned_at: None,
        failed_at: None,
        fail_reason: None,
        committee,
    };
    let mut writes = WriteSet::default();
    store_request(&mut writes, None, &request);
    writes.flush(ledger).await?;
    let payload = json(&request)?;
    ledger.set_event(INTENT_SUBMITTED, payload.clone())?;
    Ok(payload)
}

/// Refuses a requester who already has as many PENDING requests as the users' admin allows.
/// Without a quota nothing is read; with one, the requester's open requests are a range read,
/// so that requester's submissions in one block collide (one commits, the others retry).
async fn check_quota(ledger: &dyn TxContext, msp: &str, requester: &str) -> Outcome<()> {
    let Some(bytes) = ledger.get_state(&composite_key(REQUEST_QUOTA, &[])).await? else {
        return Ok(());
    };
    let quota: usize = decode("request quota", &bytes)?;
    let open = ledger
        .get_by_partial_key(OPEN_REQUEST, &[msp, requester])
        .await?
        .len();
    if open >= quota {
        refuse!(
            "{requester} of {msp} already has {open} requests waiting for a plan, the most the users' admin allows ({quota}); submit again once one is planned or has failed"
        );
    }
    Ok(())
}

/// SetRequestQuota(maxOpen): the most PENDING requests one requester may have; empty: no limit.
async fn set_request_quota(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["maxOpen"])?;
    require(&ledger.caller()?, USERS_ADMIN, "set the request quota")?;
    let text = a.text(0, "maxOpen")?.trim();
    let key = composite_key(REQUEST_QUOTA, &[]);
    let mut writes = WriteSet::default();
    let quota = if text.is_empty() {
        writes.delete(key);
        None
    } else {
        let quota = match text.parse::<usize>() {
            Ok(n) if (1..=1_000_000).contains(&n) => n,
            _ => {
                refuse!("maxOpen {text:?} is not a count: give 1 to 1000000, or empty for no limit")
            }
        };
        writes.put_json(key, &quota);
        Some(quota)
    };
    writes.flush(ledger).await?;
    json(&serde_json::json!({ "maxOpenRequests": quota }))
}

async fn load_providers(ledger: &dyn TxContext) -> Outcome<BTreeMap<String, ProviderRecord>> {
    let mut providers = BTreeMap::new();
    for (_, bytes) in ledger.get_by_partial_key(PROVIDER, &[]).await? {
        let record: ProviderRecord = decode("provider registration", &bytes)?;
        providers.insert(record.registration.provider.clone(), record);
    }
    Ok(providers)
}

async fn load_reputations(ledger: &dyn TxContext) -> Outcome<BTreeMap<String, Reputation>> {
    let mut reputations = BTreeMap::new();
    for (key, bytes) in ledger.get_by_partial_key(REPUTATION, &[]).await? {
        reputations.insert(
            last_attribute(&key).to_string(),
            decode("reputation", &bytes)?,
        );
    }
    Ok(reputations)
}

impl OracleContract {
    async fn catalog(&self, ledger: &dyn TxContext) -> Outcome<Catalog> {
        let reply = ledger
            .invoke_chaincode(
                &self.planner,
                vec![skillchain_api::planner::GET_CATALOG.as_bytes().to_vec()],
            )
            .await?;
        if reply.is_error() {
            refuse!(
                "the planner chaincode did not give its catalog: {}",
                reply.message
            );
        }
        let text = String::from_utf8_lossy(&reply.payload);
        Catalog::from_json(&text).map_err(|e| {
            Refusal(format!(
                "the planner's catalog cannot be used to check plans: {e}"
            ))
        })
    }

    /// `SetConditions(conditionsJson)`: the fleet admin declares what must hold before and after
    /// each skill (the `conditions` section of a catalog file; `{}` removes them). They must fit
    /// the planner's catalog; answers are checked against them from the next SubmitPlan on.
    async fn set_conditions(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
        let a = Args::expect(args, &["conditionsJson"])?;
        require(&ledger.caller()?, FLEET_ADMIN, "set the skill conditions")?;
        let catalog = self.catalog(ledger).await?;
        let conditions = Conditions::from_json(a.text(0, "conditionsJson")?, &catalog).map_err(|e| {
            Refusal(format!(
                "{e}; give the conditions section of a catalog file, e.g. {{\"mobile\":[\"Atlas\"],\"skills\":{{\"Atlas:Grasp\":{{\"requires\":[\"handsFree\",\"objectHere\"],\"effects\":[\"picksUp\"]}}}}}}, for robot types the planner has registered"
            ))
        })?;
        let mut writes = WriteSet::default();
        writes.put_json(CONDITIONS.to_string(), &conditions);
        writes.flush(ledger).await?;
        json(&conditions)
    }

    async fn submit_plan(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
        let a = Args::expect(args, &["requestId", "reportJson"])?;
        let caller = ledger.caller()?;
        require(&caller, ORACLE, "submit a plan")?;
        let providers = load_providers(ledger).await?;
        if !providers
            .values()
            .any(|p| p.registration.oracle_id == caller.enrollment_id)
        {
            refuse!(
                "oracle identity {} is not registered (RegisterOracle names the oracle identities that may submit)",
                caller.name()
            );
        }
        let id = a.text(0, "requestId")?;
        let before = pending_request(ledger, id).await?;
        if before.committee.is_some() {
            refuse!("request {id} was submitted in committee mode: its plan comes from FinalizePlan over the committee's revealed answers, not from a report");
        }
        let report = Report::from_json(a.text(1, "reportJson")?).map_err(Refusal)?;
        self.commit_plan(ledger, before, &providers, |_| Ok(report), caller.name())
            .await
    }

    /// FinalizePlan: the committee's revealed answers scored and planned as a verified report,
    /// or the request failed when the quorum can no longer be reached.
    async fn finalize_plan(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
        let a = Args::expect(args, &["requestId"])?;
        let before = pending_request(ledger, a.text(0, "requestId")?).await?;
        let providers = load_providers(ledger).await?;
        let answers = match committee::finalize(ledger, &before, &providers).await? {
            Finalize::Score(answers) => answers,
            Finalize::Fail(reason) => return fail_request(ledger, &before, reason).await,
        };
        let caller = ledger.caller()?;
        self.commit_plan(
            ledger,
            before,
            &providers,
            |ctx| report_of(answers, ctx),
            caller.name(),
        )
        .await
    }

    /// Verifies the report `report` makes from the on-ledger facts, stores it, updates the
    /// reputations and assigns its plan; a report without winner (no valid, feasible answer)
    /// fails the request with every answer's reason.
    async fn commit_plan(
        &self,
        ledger: &dyn TxContext,
        before: Request,
        providers: &BTreeMap<String, ProviderRecord>,
        report: impl FnOnce(&Context) -> Outcome<Report>,
        submitted_by: String,
    ) -> Outcome<Vec<u8>> {
        let id = before.id.as_str();
        let catalog = self.catalog(ledger).await?;
        let conditions = load_conditions(ledger).await?;
        let reputations = load_reputations(ledger).await?;
        let registrations: BTreeMap<String, ProviderRegistration> = providers
            .iter()
            .map(|(k, v)| (k.clone(), v.registration.clone()))
            .collect();
        let ctx = Context {
            request_id: id,
            intent_hash: &before.intent_hash,
            catalog: &catalog,
            conditions: &conditions,
            providers: &registrations,
            reputations: &reputations,
        };
        let report = report(&ctx)?;
        let verified = verify(&report, &ctx)?;

        let now = ledger.tx_timestamp()?;
        let tx_id = ledger.tx_id();
        let mut request = before.clone();
        let mut writes = WriteSet::default();
        let stored = StoredReport {
            submitted: &report,
            verified: &verified.round,
            submitted_by,
            tx_id: tx_id.clone(),
        };
        writes.put_json(composite_key(REPORT, &[id]), &stored);
        let views = update_reputations(&mut writes, &verified.round, &registrations);
        let (winner, plan) = match verified.decision {
            Decision::Plan { winner, plan } => (winner, plan),
            Decision::Nothing { reason } => {
                request.status = RequestStatus::Failed;
                request.failed_at = Some(now);
                request.fail_reason = Some(reason.clone());
                store_request(&mut writes, Some(&before), &request);
                writes.flush(ledger).await?;
                return fail_unplanned(ledger, &request.id, &reason, &request);
            }
        };
        let plan_text = plan.to_text();
        let plan_json = serde_json::json!({ "plan": plan_text }).to_string();
        let reply = ledger
            .invoke_chaincode(
                &self.planner,
                vec![
                    skillchain_api::planner::ASSIGN_PLAN.as_bytes().to_vec(),
                    id.as_bytes().to_vec(),
                    plan_json.into_bytes(),
                ],
            )
            .await?;
        if reply.is_error() {
            refuse!("the planner refused the plan: {}", reply.message);
        }
        let job: JobUpdate = serde_json::from_slice(&reply.payload).map_err(|e| {
            Refusal(format!(
                "the planner's AssignPlan reply is unreadable ({e})"
            ))
        })?;

        request.status = RequestStatus::Planned;
        request.plan = Some(plan_text.clone());
        request.winner = Some(winner.clone());
        request.planned_tx_id = Some(tx_id);
        request.planned_at = Some(now);
        store_request(&mut writes, Some(&before), &request);
        writes.flush(ledger).await?;
        let event = PlanCommitted {
            plan: plan_text,
            winner,
            job,
            reputations: views,
        };
        let payload = json(&event)?;
        ledger.set_event(PLAN_COMMITTED, payload.clone())?;
        Ok(payload)
    }
}

/// Writes every provider's reputation after `round`; the views `PlanCommitted` shows.
fn update_reputations(
    writes: &mut WriteSet,
    round: &skillchain_plan::Outcome,
    registrations: &BTreeMap<String, ProviderRegistration>,
) -> Vec<ReputationView> {
    round
        .scores
        .iter()
        .map(|score| {
            writes.put_json(
                composite_key(REPUTATION, &[&score.provider]),
                &score.reputation_after,
            );
            reputation_view(
                &score.provider,
                &registrations[&score.provider].model,
                score.reputation_after,
                round.initial_reputation,
            )
        })
        .collect()
}

/// A request that will never be a job: whoever waits for its outcome listens for JobFailed.
fn fail_unplanned(
    ledger: &dyn TxContext,
    id: &str,
    reason: &str,
    request: &Request,
) -> Outcome<Vec<u8>> {
    let event = JobUpdate {
        request_id: id.to_string(),
        job_status: JobStatus::Failed,
        step_index: None,
        robot_id: None,
        reason: Some(reason.to_string()),
        assignments: Vec::new(),
    };
    ledger.set_event(JOB_FAILED, json(&event)?)?;
    json(request)
}

/// The conditions SubmitPlan checks answers against (none set: every plan is feasible).
async fn load_conditions(ledger: &dyn TxContext) -> Outcome<Conditions> {
    match ledger.get_state(CONDITIONS).await? {
        Some(bytes) => decode("conditions", &bytes),
        None => Ok(Conditions::default()),
    }
}

async fn get_conditions(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(&ledger.caller()?)?;
    json(&load_conditions(ledger).await?)
}

fn reputation_view(
    provider: &str,
    model: &str,
    reputation: Reputation,
    initial: Hundredths,
) -> ReputationView {
    ReputationView {
        provider: provider.to_string(),
        model: model.to_string(),
        total: reputation.total,
        rounds: reputation.rounds,
        value: reputation.value(initial).as_f64(),
    }
}

async fn get_request(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["id"])?;
    require_member(&ledger.caller()?)?;
    let id = a.text(0, "id")?;
    let request = load_request(ledger, id).await?;
    let report = match ledger.get_state(&composite_key(REPORT, &[id])).await? {
        Some(bytes) => Some(decode("report", &bytes)?),
        None => None,
    };
    let (commitments, reveals) = match request.committee {
        Some(_) => {
            let (commits, reveals) = committee::round_state(ledger, id).await?;
            (Some(commits), Some(reveals))
        }
        None => (None, None),
    };
    json(&RequestWithReport::<serde_json::Value> {
        request,
        report,
        commitments,
        reveals,
    })
}

async fn list_requests(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["status", "pageSize", "bookmark"])?;
    require_member(&ledger.caller()?)?;
    let status = a.text(0, "status")?.trim();
    let size = page_size(a.text(1, "pageSize")?)?;
    let bookmark = a.text(2, "bookmark")?;
    let mut list = Page::new(Vec::new(), String::new());
    if status.is_empty() {
        let page = ledger
            .get_by_partial_key_page(REQUEST, &[], size, bookmark)
            .await?;
        for (key, bytes) in &page.entries {
            list.push(last_attribute(key), decode::<Request>("request", bytes));
        }
        list.bookmark = page.bookmark;
    } else {
        let Some(status) = RequestStatus::parse(status) else {
            refuse!("status {status:?} is not one of PENDING, PLANNED, FAILED (or empty for all)");
        };
        let page = ledger
            .get_by_partial_key_page(REQUEST_BY_STATUS, &[status.as_str()], size, bookmark)
            .await?;
        for (_, id) in &page.entries {
            let id = String::from_utf8_lossy(id);
            list.push(&id, load_request(ledger, &id).await);
        }
        list.bookmark = page.bookmark;
    }
    json(&list)
}

/// ListNewestRequests(pageSize, bookmark): requests newest first, a page at a time, so that a
/// reader showing the latest ones (the console) reads one page, not the whole ledger.
async fn list_newest_requests(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["pageSize", "bookmark"])?;
    require_member(&ledger.caller()?)?;
    let size = page_size(a.text(0, "pageSize")?)?;
    let page = ledger
        .get_by_partial_key_page(REQUEST_NEWEST_FIRST, &[], size, a.text(1, "bookmark")?)
        .await?;
    let mut list = Page::new(Vec::new(), page.bookmark);
    for (_, id) in &page.entries {
        let id = String::from_utf8_lossy(id);
        list.push(&id, load_request(ledger, &id).await);
    }
    json(&list)
}

async fn get_reputations(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(&ledger.caller()?)?;
    let providers = load_providers(ledger).await?;
    let reputations = load_reputations(ledger).await?;
    let initial = Hundredths(100 * providers.len() as u64);
    let views: Vec<ReputationView> = providers
        .values()
        .map(|p| {
            let name = &p.registration.provider;
            reputation_view(
                name,
                &p.registration.model,
                reputations.get(name).copied().unwrap_or_default(),
                initial,
            )
        })
        .collect();
    json(&views)
}

async fn register_oracle(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["oracleId", "provider", "model"])?;
    let caller = ledger.caller()?;
    require(&caller, ORACLE_ADMIN, "register an oracle")?;
    let (oracle_id, provider, model) = (
        a.text(0, "oracleId")?,
        a.text(1, "provider")?,
        a.text(2, "model")?,
    );
    check_id("the oracle id", oracle_id)?;
    check_id("the provider name", provider)?;
    if model.trim().is_empty() || model.len() > 256 || model.chars().any(char::is_control) {
        refuse!("the model {model:?} must be 1 to 256 bytes without control characters");
    }
    committee::check_registration(
        &committee::load_settings(ledger).await?,
        &load_providers(ledger).await?,
        oracle_id,
        provider,
    )?;
    let record = ProviderRecord {
        registration: ProviderRegistration {
            provider: provider.to_string(),
            model: model.to_string(),
            oracle_id: oracle_id.to_string(),
        },
        registered_by: caller.name(),
        registered_at: ledger.tx_timestamp()?,
    };
    let mut writes = WriteSet::default();
    writes.put_json(composite_key(PROVIDER, &[provider]), &record);
    writes.flush(ledger).await?;
    json(&record)
}

async fn expire_request(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["id"])?;
    require_member(&ledger.caller()?)?;
    let id = a.text(0, "id")?;
    let before = load_request(ledger, id).await?;
    if before.status != RequestStatus::Pending {
        refuse!(
            "request {id} is {}; only a PENDING request can expire",
            before.status.as_str()
        );
    }
    let clocks = ledger.clocks()?;
    not_before(&clocks, before.created_at, "the request it expires")?;
    if !clocks.passed(before.expires_at) {
        refuse!(
            "request {id} expires at {}, {} s from now by this peer's clock ({}); it is still waiting for a plan",
            before.expires_at,
            clocks.peer.seconds_until(before.expires_at),
            clocks.peer
        );
    }
    let reason = format!(
        "no plan was committed within {} s",
        before.created_at.seconds_until(before.expires_at)
    );
    fail_request(ledger, &before, reason).await
}

/// Turns a PENDING request FAILED for `reason`.
async fn fail_request(
    ledger: &dyn TxContext,
    before: &Request,
    reason: String,
) -> Outcome<Vec<u8>> {
    let mut request = before.clone();
    request.status = RequestStatus::Failed;
    request.failed_at = Some(ledger.tx_timestamp()?);
    request.fail_reason = Some(reason.clone());
    let mut writes = WriteSet::default();
    store_request(&mut writes, Some(before), &request);
    writes.flush(ledger).await?;
    fail_unplanned(ledger, &request.id, &reason, &request)
}

/// Request `id`, which must still wait for a plan.
async fn pending_request(ledger: &dyn TxContext, id: &str) -> Outcome<Request> {
    let request = load_request(ledger, id).await?;
    match request.status {
        RequestStatus::Pending => Ok(request),
        RequestStatus::Planned => refuse!(
            "request {id} is already PLANNED (tx {})",
            request.planned_tx_id.as_deref().unwrap_or("unknown")
        ),
        RequestStatus::Failed => refuse!(
            "request {id} is FAILED ({}); it takes no plan",
            request
                .fail_reason
                .as_deref()
                .unwrap_or("no reason recorded")
        ),
    }
}

async fn set_oracle_mode(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    committee::set_oracle_mode(ledger, args, &load_providers(ledger).await?).await
}

async fn get_committee(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(&ledger.caller()?)?;
    committee::get_committee(ledger, &load_providers(ledger).await?).await
}

async fn commit_answer(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId", "commitment"])?;
    let request = pending_request(ledger, a.text(0, "requestId")?).await?;
    committee::commit_answer(ledger, &request, a.text(1, "commitment")?.trim()).await
}

async fn reveal_answer(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["requestId", "raw", "salt"])?;
    let request = pending_request(ledger, a.text(0, "requestId")?).await?;
    committee::reveal_answer(ledger, &request, a.text(1, "raw")?, a.text(2, "salt")?).await
}

async fn get_history(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["id"])?;
    require_member(&ledger.caller()?)?;
    let id = a.text(0, "id")?;
    load_request(ledger, id).await?;
    let mut entries = Vec::new();
    for change in ledger.history(&request_key(id)).await? {
        let request: Option<Request> = match &change.value {
            Some(bytes) => Some(decode("request", bytes)?),
            None => None,
        };
        entries.push(HistoryEntry {
            tx_id: change.tx_id,
            timestamp: change.timestamp,
            status: request.as_ref().map(|r| r.status),
            request,
        });
    }
    json(&entries)
}

//! OracleSC, the `oracle` chaincode: intents, verified plans, provider registry and reputations.
//!
//! Keys (composite, so that independent requests never touch the same key):
//! `request/{id}` the request · `requestByStatus/{status}/{createdAt}/{id}` index for listing ·
//! `report/{id}` the stored report with the contract's own derivation (of the request's latest
//! planning round) · `provider/{name}` a
//! registered provider · `conditions` the conditions of the catalog's skills (`SetConditions`),
//! which every SubmitPlan checks each answer against · the reputations' keys, `epochs`'.
//! A plan reads no reputation another plan writes: it weighs the answers with a snapshot no
//! round writes and leaves its scores under a key of its own, folded into a later snapshot
//! (`skillchain_api::reputation`), so plans of one block do not collide over reputations.
//!
//! Here: the dispatch, the skill conditions and the way a plan is committed (SubmitPlan,
//! FinalizePlan: verified, stored, its scores recorded, handed to the planner); the requests'
//! life in `requests` (intake, quota, expiry, reads), the requester's approval of a plan in
//! `approval`, the provider registry in `providers`, the reputations' epochs in `epochs`; a
//! committee's round is [`committee`]'s.

mod approval;
pub(crate) mod decisions;
mod epochs;
mod providers;
mod requests;

use crate::committee::{self, Finalize};
use crate::contract::{
    call_chaincode, call_chaincode_json, decode, json, Args, Contract, Outcome, Refusal,
};
use crate::identity::require;
use crate::ledger::{composite_key, TxContext, WriteSet};
use crate::refuse;
use crate::report::{report_of, verify, Context, Decision};
use crate::roster::{require_member, RosterAt};
use async_trait::async_trait;
use decisions::Stage;
use epochs::{
    fold_reputations, get_reputation_epoch, get_reputations, parse_epoch, record_round,
    reputation_view, set_reputation_epoch, weighing,
};
use providers::{load_providers, register_oracle, registrations, require_registered_oracle};
use requests::{
    expire_request, fail_request, get_history, get_request, job_quota_reached,
    list_newest_requests, list_requests, pending_request, set_request_quota, store_request,
    submit_intent,
};
use skillchain_api::events::{PlanCommitted, PLAN_COMMITTED};
use skillchain_api::identity::FLEET_ADMIN;
use skillchain_api::oracle::ReputationView;
use skillchain_api::oracle::{self as api, ProviderRecord, Request, RequestStatus};
use skillchain_api::planner::JobUpdate;
use skillchain_api::report::{ProviderRegistration, Report, StoredReport, MAX_REPORT_BYTES};
use skillchain_plan::{Catalog, Conditions, Hundredths, Reputation};
use std::collections::BTreeMap;

/// Longest intent accepted, in bytes of UTF-8.
pub const MAX_INTENT_BYTES: usize = 4096;
/// Largest `conditionsJson` of `SetConditions`.
pub const MAX_CONDITIONS_JSON_BYTES: usize = 64 << 10;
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
/// The users' admin's limits of PENDING requests and RUNNING jobs per requester
/// (`SetRequestQuota`); absent: the defaults (`skillchain_api::oracle::RequestQuota`).
const REQUEST_QUOTA: &str = "requestQuota";
/// The users' admin's approval policy (`SetApprovalPolicy`); absent: optional.
const APPROVAL_POLICY: &str = "approvalPolicy";
const REPORT: &str = "report";
const PROVIDER: &str = "provider";
const CONDITIONS: &str = "conditions";
const REPUTATION_SNAPSHOT: &str = "reputationSnapshot";
const REPUTATION_EPOCH: &str = "reputationEpoch";
const REPUTATION_EPOCH_ROUNDS: &str = "reputationEpochRounds";
const ROUND_SCORES: &str = "reputationRound";

/// The oracle contract; `planner` is the name the planner chaincode is deployed under, and a
/// request may be expired once `request_timeout_seconds` passed without a plan.
pub struct OracleContract {
    pub planner: String,
    pub request_timeout_seconds: u64,
}

impl Default for OracleContract {
    fn default() -> Self {
        OracleContract {
            planner: skillchain_api::PLANNER_CHAINCODE.into(),
            request_timeout_seconds: REQUEST_TIMEOUT_SECONDS,
        }
    }
}

#[async_trait]
impl Contract for OracleContract {
    async fn invoke(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Result<Vec<u8>, String> {
        let function = crate::contract::function_name(args)?;
        let rest = &args[1..];
        if api::OPEN_TO_MEMBERS.contains(&function.as_str()) {
            require_member(ledger, RosterAt::Planner(&self.planner))
                .await
                .map_err(|e| format!("{function}: {e}"))?;
        }
        let result = match function.as_str() {
            api::SUBMIT_INTENT => submit_intent(ledger, rest, self.intake(), false).await,
            api::SUBMIT_INTENT_FOR_APPROVAL => {
                submit_intent(ledger, rest, self.intake(), true).await
            }
            api::APPROVE_INTENT => self.approve_intent(ledger, rest).await,
            api::REJECT_INTENT => self.reject_intent(ledger, rest).await,
            api::SET_APPROVAL_POLICY => approval::set_approval_policy(ledger, rest).await,
            api::SUBMIT_PLAN => self.submit_plan(ledger, rest).await,
            api::GET_REQUEST => get_request(ledger, rest).await,
            api::LIST_REQUESTS => list_requests(ledger, rest).await,
            api::LIST_NEWEST_REQUESTS => list_newest_requests(ledger, rest).await,
            api::GET_REPUTATIONS => get_reputations(ledger, rest).await,
            api::REGISTER_ORACLE => register_oracle(ledger, rest, Stage::Propose).await,
            api::EXPIRE_REQUEST => expire_request(ledger, rest).await,
            api::GET_HISTORY => get_history(ledger, rest).await,
            api::SET_ORACLE_MODE => set_oracle_mode(ledger, rest, Stage::Propose).await,
            api::APPROVE_COMMITTEE_CHANGE => approve_committee_change(ledger, rest).await,
            api::REJECT_COMMITTEE_CHANGE => decisions::reject(ledger, rest).await,
            api::GET_COMMITTEE => get_committee(ledger, rest).await,
            api::COMMIT_ANSWER => commit_answer(ledger, rest).await,
            api::REVEAL_ANSWER => reveal_answer(ledger, rest).await,
            api::FINALIZE_PLAN => self.finalize_plan(ledger, rest).await,
            api::SET_CONDITIONS => self.set_conditions(ledger, rest).await,
            api::GET_CONDITIONS => get_conditions(ledger, rest).await,
            api::SET_REQUEST_QUOTA => set_request_quota(ledger, rest).await,
            api::GET_REPUTATION_EPOCH => get_reputation_epoch(ledger, rest).await,
            api::FOLD_REPUTATIONS => fold_reputations(ledger, rest).await,
            api::SET_REPUTATION_EPOCH => set_reputation_epoch(ledger, rest).await,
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

impl OracleContract {
    /// What a new request needs of the contract: the planner (whose running jobs a quota
    /// counts) and how long it may wait.
    fn intake(&self) -> (&str, u64) {
        (&self.planner, self.request_timeout_seconds)
    }

    async fn catalog(&self, ledger: &dyn TxContext) -> Outcome<Catalog> {
        let payload = call_chaincode(
            ledger,
            &self.planner,
            skillchain_api::planner::GET_CATALOG,
            &[],
            "the planner chaincode did not give its catalog",
        )
        .await?;
        let text = String::from_utf8_lossy(&payload);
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
        let conditions = Conditions::from_json(
            a.json_text(0, "conditionsJson", MAX_CONDITIONS_JSON_BYTES)?,
            &catalog,
        ).map_err(|e| {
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
        let providers = load_providers(ledger).await?;
        require_registered_oracle(&caller, &providers, "submit a plan")?;
        let id = a.text(0, "requestId")?;
        let before = pending_request(ledger, id).await?;
        if before.committee.is_some() {
            refuse!("request {id} was submitted in committee mode: its plan comes from FinalizePlan over the committee's revealed answers, not from a report");
        }
        let report =
            Report::from_json(a.json_text(1, "reportJson", MAX_REPORT_BYTES)?).map_err(Refusal)?;
        let plan = Committing {
            before,
            providers: &providers,
            epoch: report.reputation_epoch,
            submitted_by: caller.name(),
        };
        self.commit_plan(ledger, plan, |_| Ok(report)).await
    }

    /// FinalizePlan(requestId[, reputationEpoch]): the committee's revealed answers scored and
    /// planned as a verified report, weighed with the snapshot of `reputationEpoch` (the latest
    /// or the one before; absent or empty: the latest), or the request failed when the quorum
    /// can no longer be reached.
    async fn finalize_plan(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
        let a = Args::expect_optional(args, &["requestId"], &["reputationEpoch"])?;
        let epoch = match a.given(1) {
            true => parse_epoch(a.text(1, "reputationEpoch")?)?,
            false => None,
        };
        let before = pending_request(ledger, a.text(0, "requestId")?).await?;
        let providers = load_providers(ledger).await?;
        let answers = match committee::finalize(ledger, &before, &providers).await? {
            Finalize::Score(answers) => answers,
            Finalize::Fail(reason) => {
                return fail_request(ledger, &before, reason, WriteSet::default()).await
            }
        };
        let plan = Committing {
            before,
            providers: &providers,
            epoch,
            submitted_by: ledger.caller()?.name(),
        };
        self.commit_plan(ledger, plan, |ctx| report_of(answers, ctx))
            .await
    }

    /// Verifies the report `report` makes from the on-ledger facts, stores it, records its
    /// scores for the fold and assigns its plan, or, for a request whose requester approves its
    /// plan, stores it waiting for the answer (`approval`); a report without winner (no valid,
    /// feasible answer) fails the request with every answer's reason.
    async fn commit_plan(
        &self,
        ledger: &dyn TxContext,
        plan: Committing<'_>,
        report: impl FnOnce(&Context) -> Outcome<Report>,
    ) -> Outcome<Vec<u8>> {
        let Committing {
            before,
            providers,
            epoch,
            submitted_by,
        } = plan;
        let id = before.id.as_str();
        let catalog = self.catalog(ledger).await?;
        let conditions = load_conditions(ledger).await?;
        let (epoch, reputations) = weighing(ledger, epoch).await?;
        let registrations = registrations(providers);
        let ctx = Context {
            request_id: id,
            intent_hash: &before.intent_hash,
            catalog: &catalog,
            conditions: &conditions,
            providers: &registrations,
            reputations: &reputations,
            reputation_epoch: epoch,
        };
        let report = report(&ctx)?;
        let verified = verify(&report, &ctx)?;

        let now = ledger.tx_timestamp()?;
        let tx_id = ledger.tx_id();
        let mut writes = WriteSet::default();
        let stored = StoredReport {
            submitted: &report,
            verified: &verified.round,
            reputation_epoch: epoch,
            submitted_by,
            tx_id: tx_id.clone(),
        };
        writes.put_json(composite_key(REPORT, &[id]), &stored);
        record_round(
            &mut writes,
            epoch,
            (id, before.planning_round()),
            &verified.round,
        );
        let (winner, plan) = match verified.decision {
            Decision::Plan { winner, plan } => (winner, plan),
            Decision::Nothing { reason } => {
                return fail_request(ledger, &before, reason, writes).await
            }
        };
        let mut planned = before.clone();
        planned.status = RequestStatus::Planned;
        planned.plan = Some(plan.to_text());
        planned.winner = Some(winner);
        planned.planned_tx_id = Some(tx_id);
        planned.planned_at = Some(now);
        if planned.approval.is_some() {
            return approval::await_approval(ledger, &before, planned, writes).await;
        }
        // Checked again here: the requester's jobs may have reached the quota since submitting.
        if let Some(reason) = job_quota_reached(ledger, &self.planner, &before).await? {
            return fail_request(ledger, &before, reason, writes).await;
        }
        let job = self.assign_job(ledger, &planned, None).await?;
        store_request(&mut writes, Some(&before), &planned);
        writes.flush(ledger).await?;
        let round = &verified.round;
        let scores = round
            .scores
            .iter()
            .map(|s| (&s.provider, s.reputation_after));
        let views = round_views(scores, round.initial_reputation, &registrations);
        plan_committed(ledger, &planned, job, views)
    }

    /// Hands `request`'s verified plan to the planner's AssignPlan, as the oracle node that
    /// verified it or, on the requester's approval, as `approved_by`; the job it made.
    async fn assign_job(
        &self,
        ledger: &dyn TxContext,
        request: &Request,
        approved_by: Option<String>,
    ) -> Outcome<JobUpdate> {
        let mut plan_json = serde_json::json!({
            "plan": request.plan,
            "requester": request.requester,
            "requesterMsp": request.requester_msp,
        });
        if let Some(approver) = approved_by {
            plan_json["approvedBy"] = approver.into();
        }
        call_chaincode_json(
            ledger,
            &self.planner,
            skillchain_api::planner::ASSIGN_PLAN,
            &[&request.id, &plan_json.to_string()],
            (
                "the planner refused the plan",
                "the planner's AssignPlan reply is unreadable",
            ),
        )
        .await
    }
}

/// The reputations a stored round left, as `PlanCommitted` shows them (an approved plan's).
async fn stored_round_views(
    ledger: &dyn TxContext,
    round: &skillchain_api::report::VerifiedRound,
) -> Outcome<Vec<ReputationView>> {
    let registrations = registrations(&load_providers(ledger).await?);
    let scores = round
        .scores
        .iter()
        .map(|s| (&s.provider, s.reputation_after));
    Ok(round_views(
        scores,
        round.initial_reputation,
        &registrations,
    ))
}

/// Emits `PlanCommitted`: `request`'s plan became `job`; its answer.
fn plan_committed(
    ledger: &dyn TxContext,
    request: &Request,
    job: JobUpdate,
    reputations: Vec<ReputationView>,
) -> Outcome<Vec<u8>> {
    let event = PlanCommitted {
        plan: request.plan.clone().unwrap_or_default(),
        winner: request.winner.clone().unwrap_or_default(),
        job,
        reputations,
    };
    let payload = json(&event)?;
    ledger.set_event(PLAN_COMMITTED, payload.clone())?;
    Ok(payload)
}

/// A request about to be planned: by whom, from which providers' answers, weighed with the
/// snapshot of which epoch (`None`: the latest).
struct Committing<'a> {
    before: Request,
    providers: &'a BTreeMap<String, ProviderRecord>,
    epoch: Option<u64>,
    submitted_by: String,
}

/// Every provider's reputation as its round left it (its `reputationAfter`), as `PlanCommitted`
/// shows them; the model is the registered one (none for a provider no longer registered).
fn round_views<'a>(
    scores: impl Iterator<Item = (&'a String, Reputation)>,
    initial: Hundredths,
    registrations: &BTreeMap<String, ProviderRegistration>,
) -> Vec<ReputationView> {
    scores
        .map(|(provider, after)| {
            let model = registrations.get(provider).map_or("", |r| r.model.as_str());
            reputation_view(provider, model, after, initial)
        })
        .collect()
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
    json(&load_conditions(ledger).await?)
}

async fn set_oracle_mode(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
    stage: Stage,
) -> Outcome<Vec<u8>> {
    committee::set_oracle_mode(ledger, args, &load_providers(ledger).await?, stage).await
}

/// ApproveCommitteeChange(subject): the users' admin applies the oracle org's admin's open
/// proposal about `subject`, checked again now.
async fn approve_committee_change(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["subject"])?;
    let caller = ledger.caller()?;
    decisions::require_approver(&caller, "approve a change of the oracle committee")?;
    let subject = a.text(0, "subject")?.trim();
    let change = decisions::open(ledger, subject).await?;
    let stage = Stage::Apply {
        proposed_by: change.proposed_by.clone(),
        approved_by: caller.name(),
    };
    let proposed: Vec<Vec<u8>> = change.args.iter().map(|a| a.as_bytes().to_vec()).collect();
    let applied = match change.function.as_str() {
        api::REGISTER_ORACLE => register_oracle(ledger, &proposed, stage).await?,
        api::SET_ORACLE_MODE => set_oracle_mode(ledger, &proposed, stage).await?,
        other => {
            refuse!("the change about {subject:?} proposes {other}, which is no committee change")
        }
    };
    decisions::close(ledger, subject).await?;
    Ok(applied)
}

async fn get_committee(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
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

//! The requester's approval of a plan: a request submitted with `SubmitIntentForApproval` (or any
//! request while the users' admin's `SetApprovalPolicy required` holds) is planned and verified
//! like any other, then waits as PLANNED with `approval.state` PENDING and no job; its requester
//! (or an admin of its org) answers.
//!
//! # Rules
//! - `ApproveIntent(requestId)`: the plan the oracle stored verified becomes a job, through the
//!   planner's `AssignPlan` called as the approver (the planner accepts that caller only in a
//!   proposal to this chaincode, and only for the request's own requester or an admin of its
//!   org); the job quota is checked then, and `PlanCommitted` emitted as on any plan.
//! - `RejectIntent(requestId, reason)`: the first rejection sends the request back to PENDING
//!   for one feedback round ([`MAX_FEEDBACK_ROUNDS`]): the rejected plan and the reason are kept
//!   in `approval.rejections`, which the oracle nodes' prompts carry; the round gets a new
//!   `expiresAt` (and, in committee mode, new deadlines and no commitments: `committee`'s
//!   `feedback_round` and `clear_round`), and `PlanRejected` tells the nodes. The next rejection
//!   fails the request with its reason.
//! - Either answer is refused once `expiresAt` passed on either clock; then `ExpireRequest`
//!   fails the request.
//!
//! Keys: `approvalPolicy` the users' admin's policy (absent: optional).

use super::requests::{expiry, fail_request, job_quota_reached, load_request, store_request};
use super::{plan_committed, stored_round_views, OracleContract, APPROVAL_POLICY, REPORT};
use crate::committee;
use crate::contract::{check_reason, decode, json, not_before, Args, Outcome};
use crate::identity::{require, require_requester};
use crate::ledger::{composite_key, TxContext, WriteSet};
use crate::refuse;
use skillchain_api::events::{PLAN_AWAITING_APPROVAL, PLAN_REJECTED};
use skillchain_api::identity::{Caller, USERS_ADMIN};
use skillchain_api::oracle::{
    Approval, ApprovalAsker, ApprovalPolicy, ApprovalSetting, ApprovalState, Rejection, Request,
    RequestStatus, MAX_FEEDBACK_ROUNDS,
};
use skillchain_api::report::StoredReport;

/// The policy `SetApprovalPolicy` stored ([`ApprovalPolicy::Optional`] until one is set).
async fn load_policy(ledger: &dyn TxContext) -> Outcome<ApprovalPolicy> {
    match ledger
        .get_state(&composite_key(APPROVAL_POLICY, &[]))
        .await?
    {
        Some(bytes) => Ok(decode::<ApprovalSetting>("approval policy", &bytes)?.policy),
        None => Ok(ApprovalPolicy::Optional),
    }
}

/// The approval a new request waits for: asked by its requester, or by the policy; `None` when
/// its plan becomes a job as soon as it is verified.
pub(super) async fn asked(ledger: &dyn TxContext, by_requester: bool) -> Outcome<Option<Approval>> {
    let asked_by = match (by_requester, load_policy(ledger).await?) {
        (true, _) => ApprovalAsker::Requester,
        (false, ApprovalPolicy::Required) => ApprovalAsker::Policy,
        (false, ApprovalPolicy::Optional) => return Ok(None),
    };
    Ok(Some(Approval {
        state: ApprovalState::Planning,
        asked_by,
        rejections: Vec::new(),
        decided_by: None,
        decided_at: None,
    }))
}

/// SetApprovalPolicy(policy): the users' admin decides whether every request of its users
/// waits for its requester's approval (`required`) or only those submitted for it (`optional`);
/// requests submitted before keep what they had.
pub(super) async fn set_approval_policy(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["policy"])?;
    let caller = ledger.caller()?;
    require(&caller, USERS_ADMIN, "set the approval policy")?;
    let text = a.text(0, "policy")?.trim();
    let Some(policy) = ApprovalPolicy::parse(text) else {
        refuse!("policy {text:?} is not optional (a request waits for approval when its requester submits it with SubmitIntentForApproval) or required (every request waits for its requester's approval)");
    };
    let setting = ApprovalSetting {
        policy,
        set_by: caller.name(),
        set_at: ledger.tx_timestamp()?,
    };
    let mut writes = WriteSet::default();
    writes.put_json(composite_key(APPROVAL_POLICY, &[]), &setting);
    writes.flush(ledger).await?;
    json(&setting)
}

/// Stores `planned` (its plan verified) as waiting for its requester's answer, with no job, and
/// emits `PlanAwaitingApproval`; `writes` holds what else the round writes (report, scores).
pub(super) async fn await_approval(
    ledger: &dyn TxContext,
    before: &Request,
    mut planned: Request,
    mut writes: WriteSet,
) -> Outcome<Vec<u8>> {
    if let Some(approval) = &mut planned.approval {
        approval.state = ApprovalState::Pending;
    }
    store_request(&mut writes, Some(before), &planned);
    writes.flush(ledger).await?;
    let payload = json(&planned)?;
    ledger.set_event(PLAN_AWAITING_APPROVAL, payload.clone())?;
    Ok(payload)
}

/// Request `id` and its approval, which the caller may answer now (`verb`: "approve" or
/// "reject"): the caller is its requester or an admin of its org, its plan waits for the answer
/// and `expiresAt` has not passed on either clock.
async fn answerable(
    ledger: &dyn TxContext,
    caller: &Caller,
    id: &str,
    verb: &str,
) -> Outcome<Request> {
    let request = load_request(ledger, id).await?;
    require_requester(
        caller,
        (&request.requester, &request.requester_msp),
        &format!("{verb} the plan of request {id}"),
    )?;
    let Some(approval) = &request.approval else {
        refuse!("request {id} was not submitted for approval (SubmitIntentForApproval): its plan became a job as soon as it was verified; cancel a running job with the planner's CancelJob");
    };
    match (request.status, approval.state) {
        (RequestStatus::Planned, ApprovalState::Pending) => {}
        (RequestStatus::Pending, _) => refuse!(
            "request {id} has no plan to {verb} yet: it is PENDING, waiting for the oracle's plan (until {})",
            request.expires_at
        ),
        (_, ApprovalState::Approved) => refuse!(
            "the plan of request {id} was approved already by {} at {}; its job is the planner's (GetJob {id})",
            approval.decided_by.as_deref().unwrap_or("?"),
            approval.decided_at.map(|t| t.to_string()).unwrap_or_default()
        ),
        (status, _) => refuse!(
            "request {id} is {} ({}); it takes no answer",
            status.as_str(),
            request.fail_reason.as_deref().unwrap_or("no reason recorded")
        ),
    }
    let clocks = ledger.clocks()?;
    if let Some(planned_at) = request.planned_at {
        not_before(&clocks, planned_at, "the plan it answers")?;
    }
    if !clocks.open(request.expires_at) {
        refuse!(
            "request {id} expired at {} ({} by this peer's clock) without an answer to its plan; ExpireRequest fails it, and the intent may be submitted again",
            request.expires_at,
            clocks.peer
        );
    }
    Ok(request)
}

impl OracleContract {
    /// ApproveIntent(requestId): the requester's verified plan becomes its job.
    pub(super) async fn approve_intent(
        &self,
        ledger: &dyn TxContext,
        args: &[Vec<u8>],
    ) -> Outcome<Vec<u8>> {
        let a = Args::expect(args, &["requestId"])?;
        let caller = ledger.caller()?;
        let before = answerable(ledger, &caller, a.text(0, "requestId")?, "approve").await?;
        if let Some(reason) = job_quota_reached(ledger, &self.planner, &before).await? {
            refuse!(
                "{reason}; approve it then, before it expires at {}",
                before.expires_at
            );
        }
        let job = self
            .assign_job(ledger, &before, Some(caller.name()))
            .await?;
        let mut approved = before.clone();
        if let Some(approval) = &mut approved.approval {
            approval.state = ApprovalState::Approved;
            approval.decided_by = Some(caller.name());
            approval.decided_at = Some(ledger.tx_timestamp()?);
        }
        let report = match ledger
            .get_state(&composite_key(REPORT, &[&before.id]))
            .await?
        {
            Some(bytes) => decode::<StoredReport>("report", &bytes)?,
            None => refuse!("request {} is PLANNED but its report is not stored; the ledger holds something this contract did not write", before.id),
        };
        let mut writes = WriteSet::default();
        store_request(&mut writes, Some(&before), &approved);
        writes.flush(ledger).await?;
        let views = stored_round_views(ledger, &report.verified).await?;
        plan_committed(ledger, &approved, job, views)
    }

    /// RejectIntent(requestId, reason): the first rejection plans the request again with the
    /// reason (a feedback round), the next one fails it.
    pub(super) async fn reject_intent(
        &self,
        ledger: &dyn TxContext,
        args: &[Vec<u8>],
    ) -> Outcome<Vec<u8>> {
        let a = Args::expect(args, &["requestId", "reason"])?;
        let caller = ledger.caller()?;
        let before = answerable(ledger, &caller, a.text(0, "requestId")?, "reject").await?;
        let reason = check_reason(
            a.text(1, "reason")?,
            "what is wrong with the plan: the providers plan the request again with it",
        )?;
        let now = ledger.tx_timestamp()?;
        let mut rejected = before.clone();
        let approval = rejected
            .approval
            .as_mut()
            .expect("an answerable request asked for approval");
        approval.rejections.push(Rejection {
            plan: before.plan.clone().unwrap_or_default(),
            winner: before.winner.clone().unwrap_or_default(),
            reason: reason.to_string(),
            rejected_by: caller.name(),
            rejected_at: now,
        });
        if approval.rejections.len() > MAX_FEEDBACK_ROUNDS {
            approval.state = ApprovalState::Rejected;
            approval.decided_by = Some(caller.name());
            approval.decided_at = Some(now);
            let why = format!(
                "{} rejected its plan again after its feedback round: {reason}",
                caller.name()
            );
            return fail_request(ledger, &rejected, why, WriteSet::default()).await;
        }
        approval.state = ApprovalState::Planning;
        rejected.status = RequestStatus::Pending;
        rejected.plan = None;
        rejected.winner = None;
        rejected.planned_tx_id = None;
        rejected.planned_at = None;
        rejected.committee = committee::feedback_round(&before, now);
        rejected.expires_at = expiry(
            now,
            self.request_timeout_seconds,
            rejected.committee.as_ref(),
        );
        let mut writes = WriteSet::default();
        if rejected.committee.is_some() {
            committee::clear_round(ledger, &before.id, &mut writes).await?;
        }
        store_request(&mut writes, Some(&before), &rejected);
        writes.flush(ledger).await?;
        let payload = json(&rejected)?;
        ledger.set_event(PLAN_REJECTED, payload.clone())?;
        Ok(payload)
    }
}

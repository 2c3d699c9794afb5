//! A request's life: SubmitIntent's checks and quota (of PENDING requests and RUNNING jobs),
//! the keys a request is stored and indexed under, expiry, failure, and the reads (one request,
//! pages by status or newest first, its history).
//!
//! Invariants: a request is written only through [`store_request`], which keeps the status
//! index, the newest-first index and the open-request entry (what a quota counts: a PENDING
//! request) in step with it; a request leaves PENDING to PLANNED or FAILED, and goes back to
//! PENDING only when its requester rejects its plan, at most
//! [`MAX_FEEDBACK_ROUNDS`](skillchain_api::oracle::MAX_FEEDBACK_ROUNDS) times (`approval`); a
//! FAILED one always emits JobFailed ([`fail_unplanned`]). ExpireRequest fails a request still
//! waiting for a plan, or for its requester's answer, once `expiresAt` passed.

use super::approval;
use super::providers::load_providers;
use super::{
    MAX_INTENT_BYTES, OPEN_REQUEST, REPORT, REQUEST, REQUEST_BY_STATUS, REQUEST_NEWEST_FIRST,
    REQUEST_QUOTA,
};
use crate::committee;
use crate::contract::{
    call_chaincode_json, check_id, count_argument, decode, decoded_page, json, not_before,
    page_size, status_page_args, Args, Outcome, Refusal,
};
use crate::identity::require;
use crate::ledger::{composite_key, RangePage, TxContext, WriteSet};
use crate::refuse;
use skillchain_api::committee::{OracleMode, RequestCommittee};
use skillchain_api::events::{INTENT_SUBMITTED, JOB_FAILED};
use skillchain_api::identity::{USER, USERS_ADMIN};
use skillchain_api::oracle::{
    HistoryEntry, Request, RequestQuota, RequestStatus, RequestWithReport,
    DEFAULT_MAX_PENDING_REQUESTS, DEFAULT_MAX_RUNNING_JOBS, MAX_QUOTA,
};
use skillchain_api::planner::{JobStatus, JobUpdate, RunningJobs, COUNT_RUNNING_JOBS};
use skillchain_api::time::Timestamp;
use skillchain_api::Page;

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

pub(super) async fn load_request(ledger: &dyn TxContext, id: &str) -> Outcome<Request> {
    check_id("the request id", id)?;
    match ledger.get_state(&request_key(id)).await? {
        Some(bytes) => decode("request", &bytes),
        None => refuse!("request {id} does not exist"),
    }
}

/// Writes `request`, moving its status index entry when the status changed.
pub(super) fn store_request(writes: &mut WriteSet, before: Option<&Request>, request: &Request) {
    // Not empty: Fabric writes an empty value as a delete (seen live: no quota held).
    let open = || (open_request_key(request), request.id.as_bytes().to_vec());
    if let Some(before) = before {
        if before.status != request.status {
            writes.delete(status_key(before));
            if before.status == RequestStatus::Pending {
                writes.delete(open_request_key(before));
            }
            if request.status == RequestStatus::Pending {
                let (key, value) = open();
                writes.put(key, value);
            }
        }
    } else {
        let (key, value) = open();
        writes.put(key, value);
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

/// SubmitIntent(intent) and SubmitIntentForApproval(intent): a user's request, waiting for a
/// plan; its plan waits for the requester's approval when `asked_for_approval` or the users'
/// admin's policy requires it.
pub(super) async fn submit_intent(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
    (planner, timeout_seconds): (&str, u64),
    asked_for_approval: bool,
) -> Outcome<Vec<u8>> {
    Args::expect(args, &["intent"])?;
    let caller = ledger.caller()?;
    require(&caller, USER, "submit an intent")?;
    let intent = check_intent(&args[0])?;
    let now = ledger.tx_timestamp()?;
    check_quota(ledger, planner, &caller.msp_id, &caller.enrollment_id).await?;
    let settings = committee::load_settings(ledger).await?;
    let committee = match settings.mode {
        OracleMode::Report => None,
        OracleMode::Committee => Some(committee::committee_for_new_request(
            &settings,
            &load_providers(ledger).await?,
            now,
        )?),
    };
    let expires_at = expiry(now, timeout_seconds, committee.as_ref());
    let request = Request {
        committee,
        approval: approval::asked(ledger, asked_for_approval).await?,
        ..Request::submitted(ledger.tx_id(), intent, &caller, now, expires_at)
    };
    let mut writes = WriteSet::default();
    store_request(&mut writes, None, &request);
    writes.flush(ledger).await?;
    let payload = json(&request)?;
    ledger.set_event(INTENT_SUBMITTED, payload.clone())?;
    Ok(payload)
}

/// When a round begun at `now` may be expired: `timeout_seconds` later, and never before its
/// committee's reveal deadline (expiry never cuts a committee's round short).
pub(super) fn expiry(
    now: Timestamp,
    timeout_seconds: u64,
    committee: Option<&RequestCommittee>,
) -> Timestamp {
    let timeout = now.plus_seconds(timeout_seconds);
    committee.map_or(timeout, |c| c.reveal_deadline().max(timeout))
}

/// The users' admin's quota ([`RequestQuota::default`] until one is set). A bare number is a
/// quota set before it bounded jobs too: the most PENDING requests.
async fn load_quota(ledger: &dyn TxContext) -> Outcome<RequestQuota> {
    let Some(bytes) = ledger.get_state(&composite_key(REQUEST_QUOTA, &[])).await? else {
        return Ok(RequestQuota::default());
    };
    match serde_json::from_slice::<usize>(&bytes) {
        Ok(max_pending_requests) => Ok(RequestQuota {
            max_pending_requests,
            ..RequestQuota::default()
        }),
        Err(_) => decode("request quota", &bytes),
    }
}

/// Refuses a requester who already has as many PENDING requests, or RUNNING jobs, as the users'
/// admin allows. Both counts are range reads over that requester's own keys only, so what
/// collides with a submission is that requester's other submissions and job ends in the block.
async fn check_quota(
    ledger: &dyn TxContext,
    planner: &str,
    msp: &str,
    requester: &str,
) -> Outcome<()> {
    let quota = load_quota(ledger).await?;
    let open = ledger
        .get_by_partial_key(OPEN_REQUEST, &[msp, requester])
        .await?
        .len();
    if open >= quota.max_pending_requests {
        refuse!(
            "{requester} of {msp} already has {open} requests waiting for a plan, the most the users' admin allows ({}); submit again once one is planned or has failed (the users' admin raises the limit with SetRequestQuota)",
            quota.max_pending_requests
        );
    }
    if let Some(reason) = running_jobs_reached(ledger, planner, &quota, msp, requester).await? {
        refuse!("{reason}");
    }
    Ok(())
}

/// Why a request of `requester` may not become a job now (they have as many RUNNING jobs as the
/// quota allows), or `None`; asked of the planner, whose jobs they are.
async fn running_jobs_reached(
    ledger: &dyn TxContext,
    planner: &str,
    quota: &RequestQuota,
    msp: &str,
    requester: &str,
) -> Outcome<Option<String>> {
    let running: RunningJobs = call_chaincode_json(
        ledger,
        planner,
        COUNT_RUNNING_JOBS,
        &[msp, requester],
        (
            "the planner chaincode did not count the requester's running jobs",
            "the planner's CountRunningJobs reply is unreadable",
        ),
    )
    .await?;
    let max = quota.max_running_jobs;
    Ok((running.running_jobs >= max).then(|| {
        format!(
            "{requester} of {msp} already has {} jobs running, the most the users' admin allows ({max}); submit again once one has finished (the users' admin raises the limit with SetRequestQuota)",
            running.running_jobs
        )
    }))
}

/// Why `request` may not become a job now that its plan is ready (its requester reached the
/// quota of RUNNING jobs since submitting it), or `None`.
pub(super) async fn job_quota_reached(
    ledger: &dyn TxContext,
    planner: &str,
    request: &Request,
) -> Outcome<Option<String>> {
    let quota = load_quota(ledger).await?;
    running_jobs_reached(
        ledger,
        planner,
        &quota,
        &request.requester_msp,
        &request.requester,
    )
    .await
}

/// SetRequestQuota(maxPending, maxRunning): the most PENDING requests and RUNNING jobs one
/// requester may have; empty: the default of each.
pub(super) async fn set_request_quota(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["maxPending", "maxRunning"])?;
    require(&ledger.caller()?, USERS_ADMIN, "set the request quota")?;
    let limit = |index: usize, name: &str, default: usize| -> Outcome<usize> {
        let count = count_argument((name, a.text(index, name)?), "a count", MAX_QUOTA, default)?;
        Ok(count.unwrap_or(default))
    };
    let quota = RequestQuota {
        max_pending_requests: limit(0, "maxPending", DEFAULT_MAX_PENDING_REQUESTS)?,
        max_running_jobs: limit(1, "maxRunning", DEFAULT_MAX_RUNNING_JOBS)?,
    };
    let mut writes = WriteSet::default();
    writes.put_json(composite_key(REQUEST_QUOTA, &[]), &quota);
    writes.flush(ledger).await?;
    json(&quota)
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

pub(super) async fn get_request(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["id"])?;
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

pub(super) async fn list_requests(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["status", "pageSize", "bookmark"])?;
    let (status, size, bookmark) = status_page_args(&a)?;
    if status.is_empty() {
        return json(&decoded_page::<Request>(ledger, REQUEST, "request", size, bookmark).await?);
    }
    let Some(status) = RequestStatus::parse(status) else {
        refuse!("status {status:?} is not one of PENDING, PLANNED, FAILED (or empty for all)");
    };
    let page = ledger
        .get_by_partial_key_page(REQUEST_BY_STATUS, &[status.as_str()], size, bookmark)
        .await?;
    json(&requests_of_index(ledger, page).await)
}

/// ListNewestRequests(pageSize, bookmark): requests newest first, a page at a time, so that a
/// reader showing the latest ones (the console) reads one page, not the whole ledger.
pub(super) async fn list_newest_requests(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["pageSize", "bookmark"])?;
    let size = page_size(a.text(0, "pageSize")?)?;
    let page = ledger
        .get_by_partial_key_page(REQUEST_NEWEST_FIRST, &[], size, a.text(1, "bookmark")?)
        .await?;
    json(&requests_of_index(ledger, page).await)
}

/// The requests a page of an index names (its values are request ids), each loaded; one that
/// cannot be read is listed as unreadable.
async fn requests_of_index(ledger: &dyn TxContext, page: RangePage) -> Page<Request> {
    let mut list = Page::new(Vec::new(), page.bookmark);
    for (_, id) in &page.entries {
        let id = String::from_utf8_lossy(id);
        list.push(&id, load_request(ledger, &id).await);
    }
    list
}

/// ExpireRequest(id): anyone fails a request that still waits, for a plan or for its
/// requester's answer to its plan, once its `expiresAt` has passed on both clocks.
pub(super) async fn expire_request(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["id"])?;
    let id = a.text(0, "id")?;
    let before = load_request(ledger, id).await?;
    let awaits_approval = before.awaits_approval();
    if before.status != RequestStatus::Pending && !awaits_approval {
        refuse!(
            "request {id} is {}; only a PENDING request can expire (or a PLANNED one whose plan waits for approval)",
            before.status.as_str()
        );
    }
    let clocks = ledger.clocks()?;
    not_before(&clocks, before.created_at, "the request it expires")?;
    let waiting_for = match awaits_approval {
        true => "its requester's answer to its plan",
        false => "a plan",
    };
    if !clocks.passed(before.expires_at) {
        refuse!(
            "request {id} expires at {}, {} s from now by this peer's clock ({}); it is still waiting for {waiting_for}",
            before.expires_at,
            clocks.peer.seconds_until(before.expires_at),
            clocks.peer
        );
    }
    let reason = match awaits_approval {
        true => format!(
            "its plan was not approved or rejected by {}, when the request expired",
            before.expires_at
        ),
        false => format!(
            "no plan was committed within {} s",
            before.created_at.seconds_until(before.expires_at)
        ),
    };
    fail_request(ledger, &before, reason, WriteSet::default()).await
}

/// Turns a waiting request FAILED for `reason`, in one flush with `writes` (whatever else the
/// transaction writes: a report and reputations when no answer could be planned).
pub(super) async fn fail_request(
    ledger: &dyn TxContext,
    before: &Request,
    reason: String,
    mut writes: WriteSet,
) -> Outcome<Vec<u8>> {
    let mut request = before.clone();
    request.status = RequestStatus::Failed;
    request.failed_at = Some(ledger.tx_timestamp()?);
    request.fail_reason = Some(reason.clone());
    store_request(&mut writes, Some(before), &request);
    writes.flush(ledger).await?;
    fail_unplanned(ledger, &request.id, &reason, &request)
}

/// Request `id`, which must still wait for a plan.
pub(super) async fn pending_request(ledger: &dyn TxContext, id: &str) -> Outcome<Request> {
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

pub(super) async fn get_history(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["id"])?;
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

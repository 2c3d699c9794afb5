//! The planner's key schema, and the builders of its keys.
//!
//! `robotType/{type}` · `robot/{type}/{id}` · `robotIndex/{id}` → type · `job/{requestId}` ·
//! `jobByStatus/{status}/{requestId}` · `queue/{type}/{robotId}/{since}/{requestId}` ·
//! `runningJob/{requesterMsp}/{requester}/{requestId}` while the job runs (what the requester's
//! quota of running jobs counts) · `planLimit` · `robotTypeOwner/{type}` → the vendor that
//! registered the type first, and the vendors it lets register instances of it · `roster` (the
//! member orgs: [`crate::roster`]) · `rosterProposal/{subject}` an open change of it. A job's steps live in its own key and each robot in its own, so jobs that use
//! different robots never write the same key; a step that continues a run writes only its job.
//! Jobs competing for one robot type do read the same robot range when a run starts, as they
//! must.

use crate::ledger::composite_key;
use skillchain_api::planner::JobStatus;
use skillchain_api::time::Timestamp;

pub(super) const ROBOT_TYPE: &str = "robotType";
pub(super) const ROBOT_KEY: &str = "robot";
const ROBOT_INDEX: &str = "robotIndex";
pub(super) const JOB: &str = "job";
pub(super) const JOB_BY_STATUS: &str = "jobByStatus";
pub(super) const QUEUE: &str = "queue";
/// One key per running job under its requester: counting them is a range read over that
/// requester's jobs only, and a job's end deletes its own key without reading any, so that the
/// ends of one requester's jobs never collide with each other.
pub(super) const RUNNING_JOB: &str = "runningJob";
pub(super) const ROSTER_PROPOSAL: &str = "rosterProposal";
const ROBOT_TYPE_OWNER: &str = "robotTypeOwner";
/// The fleet admin's plan-length limit (`SetPlanLimit`); absent: the catalog's default.
const PLAN_LIMIT: &str = "planLimit";

pub(super) fn robot_type_key(name: &str) -> String {
    composite_key(ROBOT_TYPE, &[name])
}

pub(super) fn robot_key(robot_type: &str, id: &str) -> String {
    composite_key(ROBOT_KEY, &[robot_type, id])
}

pub(super) fn robot_index_key(id: &str) -> String {
    composite_key(ROBOT_INDEX, &[id])
}

pub(super) fn job_key(request_id: &str) -> String {
    composite_key(JOB, &[request_id])
}

pub(super) fn job_by_status_key(status: JobStatus, request_id: &str) -> String {
    composite_key(JOB_BY_STATUS, &[status.as_str(), request_id])
}

pub(super) fn queue_key(
    robot_type: &str,
    robot_id: &str,
    since: Timestamp,
    request_id: &str,
) -> String {
    composite_key(
        QUEUE,
        &[robot_type, robot_id, &since.sort_key(), request_id],
    )
}

pub(super) fn plan_limit_key() -> String {
    composite_key(PLAN_LIMIT, &[])
}

pub(super) fn running_job_key(requester_msp: &str, requester: &str, request_id: &str) -> String {
    composite_key(RUNNING_JOB, &[requester_msp, requester, request_id])
}

pub(super) fn roster_proposal_key(subject: &str) -> String {
    composite_key(ROSTER_PROPOSAL, &[subject])
}

pub(super) fn robot_type_owner_key(robot_type: &str) -> String {
    composite_key(ROBOT_TYPE_OWNER, &[robot_type])
}

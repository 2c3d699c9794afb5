//! PlannerSC, the `planner` chaincode: the robot registry and catalog, and the scheduler that runs
//! every plan step by step on the robots.
//!
//! # Scheduling rules
//! - Steps run strictly in order: only a job's current step can be completed, failed or expired.
//! - Consecutive steps of one robot type stay on the instance that did the first of them (an
//!   object held by one Atlas is never deposited by another), even if that instance was taken out
//!   of service meanwhile: it finishes the run it holds, then takes no new work.
//! - Any other step goes to a free in-service instance of its type (the first by robot id) or, if
//!   none is free, waits in that type's queue, bound to an in-service instance picked by a hash
//!   of its request id (not the least loaded: finding that reads the type's whole queue, which
//!   every plan of the type in a block then collides on). An instance that frees up (or comes
//!   into service, or is registered) takes, in the same transaction, the oldest step waiting for
//!   it, else the oldest waiting for its type: so nothing waits while an instance of its type is
//!   free, and robots freed in one block each read their own part of the queue. An instance
//!   leaving service hands the steps waiting for it to the least loaded in-service ones (with
//!   none, they wait for it, and the first instance back in service takes them over).
//! - A robot does one step at a time: a busy robot is never given another job's step.
//! - `FailTask` and `ExpireTask` re-assign the step to another free in-service instance of its
//!   type when the step starts its run (the previous step is of another type), it has been tried
//!   fewer than [`MAX_STEP_ATTEMPTS`] times and such an instance is free right now; otherwise the
//!   job fails. Nothing waits on a failed robot, so a failure never deadlocks a job. `ExpireTask`
//!   also takes the late robot out of service (the fleet admin or the robot brings it back with
//!   `SetRobotAvailability`).
//! - Deadlines are per skill (`deadlineSeconds` at `RegisterRobot`, default
//!   [`DEFAULT_DEADLINE_SECONDS`](api::DEFAULT_DEADLINE_SECONDS)), fixed in the job when its plan
//!   is assigned and counted from the assigning transaction's timestamp.
//!
//! # Catalog
//! The catalog is derived from the robot registry: every robot type that `RegisterRobot` has
//! registered, in name order, with the skills its instances were registered with (all instances
//! of a type share them; a type keeps its place in the catalog once registered).
//!
//! # Keys
//! One key per robot, per job and per waiting step, so that jobs on different robots never write
//! the same key: the schema is the `keys` module's.

mod cache;
mod keys;
mod members;
mod policy;
mod robots;
mod steps;
mod vendor_text;

use crate::contract::{function_name, Contract};
use crate::ledger::TxContext;
use async_trait::async_trait;
use skillchain_api::planner as api;
use skillchain_api::roster;

/// Longest deadline a skill may have.
pub const MAX_DEADLINE_SECONDS: u64 = 7 * 24 * 3600;
/// How many robots may try one step before its job fails.
pub const MAX_STEP_ATTEMPTS: usize = 3;
/// Largest `planJson` of `AssignPlan` (a plan of [`skillchain_plan::MAX_PLAN_STEPS`] steps fits).
pub const MAX_PLAN_JSON_BYTES: usize = 64 << 10;
/// Largest `skillsJson` of `RegisterRobot`: a robot type's role and skills, with their phrases.
pub const MAX_SKILLS_JSON_BYTES: usize = 32 << 10;
/// Most bytes of results one job may hold, all steps together: every step rewrites the whole
/// job, which must stay far below the orderer's block limit (10 MB). Results only, so that a
/// robot refused for a long result can always report a short one.
pub const MAX_JOB_RESULT_BYTES: usize = 256 << 10;

/// The planner contract; `oracle` is the name the oracle chaincode is deployed under, the only
/// chaincode through which `AssignPlan` may be called.
pub struct PlannerContract {
    pub oracle: String,
}

impl Default for PlannerContract {
    fn default() -> Self {
        PlannerContract {
            oracle: skillchain_api::ORACLE_CHAINCODE.into(),
        }
    }
}

#[async_trait]
impl Contract for PlannerContract {
    async fn invoke(&self, ledger: &dyn TxContext, args: &[Vec<u8>]) -> Result<Vec<u8>, String> {
        let function = function_name(args)?;
        let rest = &args[1..];
        let result = match function.as_str() {
            api::REGISTER_ROBOT => robots::register_robot(ledger, rest).await,
            api::SET_ROBOT_AVAILABILITY => robots::set_robot_availability(ledger, rest).await,
            api::GET_CATALOG => robots::get_catalog(ledger, rest).await,
            api::SET_PLAN_LIMIT => robots::set_plan_limit(ledger, rest).await,
            api::LIST_ROBOTS => robots::list_robots(ledger, rest).await,
            api::GET_ROBOT => robots::get_robot(ledger, rest).await,
            api::ASSIGN_PLAN => self.assign_plan(ledger, rest).await,
            api::COMPLETE_TASK => steps::complete_task(ledger, rest).await,
            api::FAIL_TASK => steps::fail_task(ledger, rest).await,
            api::EXPIRE_TASK => steps::expire_task(ledger, rest).await,
            api::GET_JOB => steps::get_job(ledger, rest).await,
            api::LIST_JOBS => steps::list_jobs(ledger, rest).await,
            api::COUNT_RUNNING_JOBS => steps::count_running_jobs(ledger, rest).await,
            api::CANCEL_JOB => steps::cancel_job(ledger, rest).await,
            api::SET_ROBOT_TYPE_GRANT => robots::set_robot_type_grant(ledger, rest).await,
            roster::GET_ROSTER => members::get_roster(ledger, rest).await,
            roster::PROPOSE_ROSTER_CHANGE => members::propose(ledger, rest).await,
            roster::APPROVE_ROSTER_CHANGE => members::approve(ledger, rest).await,
            roster::WITHDRAW_ROSTER_CHANGE => members::withdraw(ledger, rest).await,
            other => {
                return Err(format!(
                    "unknown function {other:?}; the planner chaincode has {}",
                    api::FUNCTIONS.join(", ")
                ))
            }
        };
        result.map_err(|e| format!("{function}: {e}"))
    }
}

//! PlannerSC's wire: its function names, the robot registry's records (robot types and their
//! skills, robots), jobs with their steps and attempts, the steps given to robots, and what a
//! planner transaction answers and emits ([`JobUpdate`]). The scheduling rules:
//! `skillchain_chaincode::planner`.

use crate::time::Timestamp;
use serde::{Deserialize, Serialize};
use skillchain_plan::RobotType;

pub const REGISTER_ROBOT: &str = "RegisterRobot";
pub const SET_ROBOT_AVAILABILITY: &str = "SetRobotAvailability";
pub const GET_CATALOG: &str = "GetCatalog";
pub const SET_PLAN_LIMIT: &str = "SetPlanLimit";
pub const LIST_ROBOTS: &str = "ListRobots";
pub const GET_ROBOT: &str = "GetRobot";
pub const ASSIGN_PLAN: &str = "AssignPlan";
pub const COMPLETE_TASK: &str = "CompleteTask";
pub const FAIL_TASK: &str = "FailTask";
pub const EXPIRE_TASK: &str = "ExpireTask";
pub const GET_JOB: &str = "GetJob";
pub const LIST_JOBS: &str = "ListJobs";
pub const COUNT_RUNNING_JOBS: &str = "CountRunningJobs";
pub const CANCEL_JOB: &str = "CancelJob";
pub const SET_ROBOT_TYPE_GRANT: &str = "SetRobotTypeGrant";

/// Every function of the contract, as the peer CLI calls them (the roster's: [`crate::roster`]).
pub const FUNCTIONS: [&str; 19] = [
    REGISTER_ROBOT,
    SET_ROBOT_AVAILABILITY,
    GET_CATALOG,
    SET_PLAN_LIMIT,
    LIST_ROBOTS,
    GET_ROBOT,
    ASSIGN_PLAN,
    COMPLETE_TASK,
    FAIL_TASK,
    EXPIRE_TASK,
    GET_JOB,
    LIST_JOBS,
    COUNT_RUNNING_JOBS,
    CANCEL_JOB,
    SET_ROBOT_TYPE_GRANT,
    crate::roster::GET_ROSTER,
    crate::roster::PROPOSE_ROSTER_CHANGE,
    crate::roster::APPROVE_ROSTER_CHANGE,
    crate::roster::WITHDRAW_ROSTER_CHANGE,
];

/// Largest `resultJson` of `CompleteTask` (nested at most [`crate::json::MAX_JSON_DEPTH`] deep).
pub const MAX_RESULT_BYTES: usize = 16 << 10;
/// Largest `reason` of `FailTask`.
pub const MAX_REASON_BYTES: usize = 1 << 10;
/// Deadline of a skill registered without one.
pub const DEFAULT_DEADLINE_SECONDS: u64 = 300;
/// A skill of a robot type, with how long one execution may take.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SkillSpec {
    pub name: String,
    #[serde(default)]
    pub parameter: String,
    #[serde(default)]
    pub description: String,
    #[serde(default = "default_deadline")]
    pub deadline_seconds: u64,
    /// The words an intent uses for the skill (the catalog planner's; optional, and records
    /// written before phrases existed have none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phrases: Vec<String>,
}

fn default_deadline() -> u64 {
    DEFAULT_DEADLINE_SECONDS
}

/// A robot type as the catalog shows it; its JSON is a valid `skillchain_plan::Catalog` entry.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RobotTypeRecord {
    pub name: String,
    #[serde(default)]
    pub role: String,
    pub skills: Vec<SkillSpec>,
}

/// `GetCatalog`'s answer: every robot type as registered (its JSON is a valid
/// `skillchain_plan::Catalog`) and the plan-length limit, when the fleet admin set one.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CatalogRecord {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_plan_steps: Option<usize>,
    pub robot_types: Vec<RobotTypeRecord>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum RobotStatus {
    Idle,
    Busy,
}

/// Which step of which job.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct StepRef {
    pub request_id: String,
    pub step_index: usize,
}

/// A robot instance. Its ledger record is as of the moment it was last given a run or freed: the
/// steps of a run change only the job (one write per step's end, not two), so queries and the
/// answers of robot changes bring `current` and `completed_steps` up to date from the job.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Robot {
    pub id: String,
    pub robot_type: String,
    /// The vendor org (MSP id) that registered it: only that org's admin and robot identities
    /// may act for it.
    pub org: String,
    /// In service: may be given new work.
    pub available: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unavailable_reason: Option<String>,
    pub status: RobotStatus,
    /// The step it is doing (on the ledger: the first step of its run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<StepRef>,
    pub completed_steps: u64,
    pub registered_by: String,
    pub updated_at: Timestamp,
}

impl Robot {
    /// This robot as of `job`, the job its run is on: at the job's current step, with the steps
    /// it completed since the run began.
    pub fn caught_up(mut self, job: &Job) -> Robot {
        if let Some(run) = &mut self.current {
            if job.current_step > run.step_index {
                self.completed_steps += (job.current_step - run.step_index) as u64;
                run.step_index = job.current_step;
            }
        }
        self
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum JobStatus {
    Running,
    Completed,
    Failed,
}

impl JobStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Running => "RUNNING",
            JobStatus::Completed => "COMPLETED",
            JobStatus::Failed => "FAILED",
        }
    }

    /// The status `text` names (`RUNNING`, `COMPLETED`, `FAILED`), if any.
    pub fn parse(text: &str) -> Option<JobStatus> {
        match text {
            "RUNNING" => Some(JobStatus::Running),
            "COMPLETED" => Some(JobStatus::Completed),
            "FAILED" => Some(JobStatus::Failed),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum StepStatus {
    /// Not reached yet.
    Pending,
    /// Reached, in its type's queue for a free instance.
    Waiting,
    Assigned,
    Completed,
    Failed,
}

impl StepStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            StepStatus::Pending => "PENDING",
            StepStatus::Waiting => "WAITING",
            StepStatus::Assigned => "ASSIGNED",
            StepStatus::Completed => "COMPLETED",
            StepStatus::Failed => "FAILED",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum AttemptOutcome {
    Completed,
    Failed,
    Expired,
    /// Taken from the robot: its vendor was retired, or the requester cancelled the job.
    Withdrawn,
}

/// One robot's try at a step: the step's history.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Attempt {
    pub robot_id: String,
    /// The robot's vendor org (its [`Robot::org`]): only that org's robot identities may end it.
    pub org: String,
    pub assigned_at: Timestamp,
    pub deadline: Timestamp,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ended_at: Option<Timestamp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outcome: Option<AttemptOutcome>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct JobStep {
    pub index: usize,
    pub robot_type: String,
    pub skill: String,
    /// The skill's deadline when the plan was assigned.
    pub deadline_seconds: u64,
    pub status: StepStatus,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_id: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waiting_since: Option<Timestamp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub completed_at: Option<Timestamp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<serde_json::Value>,
    #[serde(default)]
    pub attempts: Vec<Attempt>,
}

impl JobStep {
    /// `Type:Skill`, how messages name the step.
    pub fn label(&self) -> String {
        format!("{}:{}", self.robot_type, self.skill)
    }
}

/// `CountRunningJobs`' answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RunningJobs {
    pub running_jobs: usize,
}

/// A plan being executed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Job {
    pub request_id: String,
    pub plan: String,
    pub status: JobStatus,
    pub current_step: usize,
    pub steps: Vec<JobStep>,
    pub created_at: Timestamp,
    pub created_tx_id: String,
    /// Who submitted the intent (and their MSP): whose quota of running jobs the job counts
    /// against. Empty in jobs assigned before quotas counted jobs.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub requester: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub requester_msp: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<Timestamp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fail_reason: Option<String>,
}

/// A step given to a robot: what a robot DApp acts on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Assignment {
    pub request_id: String,
    pub step_index: usize,
    pub robot_id: String,
    pub robot_type: String,
    pub skill: String,
    pub assigned_at: Timestamp,
    pub deadline: Timestamp,
}

/// What a planner transaction did: its response and its event payload. `assignments` lists every
/// step it gave to a robot, in this job or in jobs that were waiting in a queue.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct JobUpdate {
    pub request_id: String,
    pub job_status: JobStatus,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_index: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_id: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub assignments: Vec<Assignment>,
}

/// `RegisterRobot` and `SetRobotAvailability` answer the robot and any steps it took.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RobotUpdate {
    pub robot: Robot,
    pub assignments: Vec<Assignment>,
}

/// The `skillsJson` argument of `RegisterRobot` for a catalog's robot type: its role and
/// skills, each with `deadlineSeconds` when given (none: the planner's default deadline) and its
/// `phrases` when it has any.
pub fn skills_json(robot_type: &RobotType, deadline_seconds: Option<u64>) -> String {
    let skills: Vec<serde_json::Value> = robot_type
        .skills
        .iter()
        .map(|s| {
            let mut skill = serde_json::json!({"name": s.name, "parameter": s.parameter, "description": s.description});
            if let Some(d) = deadline_seconds {
                skill["deadlineSeconds"] = d.into();
            }
            if !s.phrases.is_empty() {
                skill["phrases"] = s.phrases.clone().into();
            }
            skill
        })
        .collect();
    serde_json::json!({"role": robot_type.role, "skills": skills}).to_string()
}

//! The planner's robot handlers: registering robots, their availability, the catalog derived from
//! them and the plan-length limit.

use super::cache::Scheduler;
use super::keys::{plan_limit_key, robot_type_owner_key, ROBOT_KEY, ROBOT_TYPE};
use super::vendor_text::{check_names, check_text_fields};
use super::{MAX_DEADLINE_SECONDS, MAX_SKILLS_JSON_BYTES};
use crate::contract::{
    check_id, decode, decoded_all, json, name_list, set_count, Args, Outcome, Refusal,
};
use crate::identity::{require, require_owner};
use crate::ledger::{TxContext, WriteSet};
use crate::refuse;
use crate::roster::{members, require_member, require_vendor, RosterAt};
use serde::{Deserialize, Serialize};
use skillchain_api::events::TASK_ASSIGNED;
use skillchain_api::identity::{Caller, FLEET_ADMIN};
use skillchain_api::planner::{
    Assignment, CatalogRecord, JobStatus, JobUpdate, Robot, RobotStatus, RobotTypeRecord,
    RobotUpdate, SkillSpec, DEFAULT_DEADLINE_SECONDS,
};
use skillchain_plan::{Catalog, RobotType, Skill, DEFAULT_MAX_PLAN_STEPS, MAX_PLAN_STEPS};

/// `skillsJson` of `RegisterRobot`: a list of skills (names, or objects with name, parameter,
/// description, deadlineSeconds), or an object with the type's `role` and its `skills`.
#[derive(Deserialize)]
#[serde(untagged)]
enum SkillsInput {
    List(Vec<SkillInput>),
    WithRole {
        #[serde(default)]
        role: String,
        skills: Vec<SkillInput>,
    },
}

#[derive(Deserialize)]
#[serde(untagged)]
enum SkillInput {
    Name(String),
    Spec(SkillSpec),
}

fn parse_robot_type(name: &str, skills_json: &str) -> Outcome<RobotTypeRecord> {
    let input: SkillsInput = serde_json::from_str(skills_json).map_err(|_| {
        Refusal(format!(
            "skillsJson {skills_json:?} is not a list of skills: give [\"Navigate\",\"Grasp\"], [{{\"name\":\"Grasp\",\"parameter\":\"Object\",\"deadlineSeconds\":120}}] or {{\"role\":\"…\",\"skills\":[…]}}"
        ))
    })?;
    let (role, skills) = match input {
        SkillsInput::List(skills) => (String::new(), skills),
        SkillsInput::WithRole { role, skills } => (role, skills),
    };
    let skills: Vec<SkillSpec> = skills
        .into_iter()
        .map(|s| match s {
            SkillInput::Name(name) => SkillSpec {
                name,
                parameter: String::new(),
                description: String::new(),
                deadline_seconds: DEFAULT_DEADLINE_SECONDS,
                phrases: Vec::new(),
            },
            SkillInput::Spec(spec) => spec,
        })
        .collect();
    if let Some(s) = skills
        .iter()
        .find(|s| s.deadline_seconds == 0 || s.deadline_seconds > MAX_DEADLINE_SECONDS)
    {
        refuse!(
            "skill {} has deadlineSeconds {}; give 1 to {MAX_DEADLINE_SECONDS}",
            s.name,
            s.deadline_seconds
        );
    }
    let record = RobotTypeRecord {
        name: name.to_string(),
        role,
        skills,
    };
    Catalog {
        robot_types: vec![catalog_entry(&record)],
        max_plan_steps: None,
    }
    .validate()
    .map_err(|e| Refusal(e.to_string()))?;
    check_text_fields(&record)?;
    Ok(record)
}

pub(super) fn catalog_entry(record: &RobotTypeRecord) -> RobotType {
    RobotType {
        name: record.name.clone(),
        role: record.role.clone(),
        skills: record
            .skills
            .iter()
            .map(|s| Skill {
                name: s.name.clone(),
                parameter: s.parameter.clone(),
                description: s.description.clone(),
                phrases: s.phrases.clone(),
            })
            .collect(),
        instances: Vec::new(),
    }
}

pub(super) async fn all_robot_types(ledger: &dyn TxContext) -> Outcome<Vec<RobotTypeRecord>> {
    decoded_all(ledger, ROBOT_TYPE, &[], "robot type").await
}

fn skill_names(record: &RobotTypeRecord) -> String {
    name_list(record.skills.iter().map(|s| s.name.as_str()))
}

/// Answers a robot change and, when it gave waiting steps to robots, emits `TaskAssigned` with
/// them (under the first one's job).
fn robot_update(
    ledger: &dyn TxContext,
    robot: Robot,
    assignments: Vec<Assignment>,
) -> Outcome<Vec<u8>> {
    if let Some(first) = assignments.first() {
        let update = JobUpdate {
            request_id: first.request_id.clone(),
            job_status: JobStatus::Running,
            step_index: Some(first.step_index),
            robot_id: Some(first.robot_id.clone()),
            reason: None,
            assignments: assignments.clone(),
        };
        ledger.set_event(TASK_ASSIGNED, json(&update)?)?;
    }
    json(&RobotUpdate { robot, assignments })
}

pub(super) async fn register_robot(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["robotId", "robotType", "skillsJson"])?;
    let caller = ledger.caller()?;
    require_vendor(ledger, &caller, &["admin"], "register a robot").await?;
    let id = a.text(0, "robotId")?;
    check_id("the robot id", id)?;
    let record = parse_robot_type(
        a.text(1, "robotType")?,
        a.json_text(2, "skillsJson", MAX_SKILLS_JSON_BYTES)?,
    )?;
    let mut s = Scheduler::new(ledger)?;
    let existing = s.robot(id).await?;
    if let Some(robot) = &existing {
        require_owner(&caller, &robot.org, id, "re-register it")?;
    }

    let types = all_robot_types(ledger).await?;
    if let Some(other) = types
        .iter()
        .find(|t| t.name != record.name && t.name.eq_ignore_ascii_case(&record.name))
    {
        refuse!(
            "robot type {} is already registered as {}; use that spelling",
            record.name,
            other.name
        );
    }
    check_names(&record, &types)?;
    let (owner, new_owner) = type_owner(ledger, &caller, &record.name).await?;
    let instances = s.robots_of_type(&record.name).await?;
    match s.robot_type(&record.name).await? {
        Some(stored) if stored == record => {}
        Some(stored) if owner.owner != caller.msp_id => refuse!(
            "robot type {} belongs to {}, which alone changes its skills; register {id} with the type's skills ({})",
            stored.name,
            owner.owner,
            skill_names(&stored)
        ),
        Some(stored) if instances.iter().any(|r| r.id != id) => refuse!(
            "robot type {} is registered with skills {} and {} instance(s); {id} must be registered with the same skills (all instances of a type share them)",
            stored.name,
            skill_names(&stored),
            instances.len()
        ),
        _ => s.put_robot_type(record.clone()),
    }
    let robot = match existing {
        Some(mut robot) => {
            if robot.robot_type != record.name {
                if let Some(run) = &robot.current {
                    refuse!(
                            "robot {id} is busy with a step of job {}; it can change type only when idle",
                            run.request_id
                        );
                }
                s.leave_service(id, &robot.robot_type).await?;
            }
            robot.robot_type = record.name.clone();
            robot.registered_by = caller.name();
            robot
        }
        None => Robot {
            id: id.to_string(),
            robot_type: record.name.clone(),
            org: caller.msp_id.clone(),
            available: true,
            unavailable_reason: None,
            status: RobotStatus::Idle,
            current: None,
            completed_steps: 0,
            registered_by: caller.name(),
            updated_at: s.now,
        },
    };
    s.put_robot(robot);
    s.enter_service(id).await?;
    let robot = s.robot_now(id).await?;
    let assignments = s.commit().await?;
    if new_owner {
        let mut writes = WriteSet::default();
        writes.put_json(robot_type_owner_key(&record.name), &owner);
        writes.flush(ledger).await?;
    }
    robot_update(ledger, robot, assignments)
}

/// Who owns a robot type: the vendor that registered it first, and the vendors it lets register
/// instances of it (`SetRobotTypeGrant`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
struct TypeOwner {
    owner: String,
    #[serde(default)]
    granted: Vec<String>,
}

async fn stored_owner(ledger: &dyn TxContext, robot_type: &str) -> Outcome<Option<TypeOwner>> {
    match ledger.get_state(&robot_type_owner_key(robot_type)).await? {
        Some(bytes) => decode("robot type owner", &bytes).map(Some),
        None => Ok(None),
    }
}

/// The owner of `robot_type` once the caller registers an instance of it, and whether it is new:
/// the stored one, when
/// the caller is that vendor or one it granted the type to; the caller's org, when the type is
/// new or its owner is no longer a vendor on the roster. Any other vendor is refused: an
/// instance registered under another vendor's type would take that vendor's work.
async fn type_owner(
    ledger: &dyn TxContext,
    caller: &Caller,
    robot_type: &str,
) -> Outcome<(TypeOwner, bool)> {
    let vendors = members(ledger, RosterAt::Own).await?;
    let fresh = TypeOwner {
        owner: caller.msp_id.clone(),
        granted: Vec::new(),
    };
    let Some(owner) = stored_owner(ledger, robot_type).await? else {
        return Ok((fresh, true));
    };
    if !vendors.iter().any(|m| m.vendor && m.msp == owner.owner) {
        return Ok((fresh, true));
    }
    if owner.owner == caller.msp_id || owner.granted.contains(&caller.msp_id) {
        return Ok((owner, false));
    }
    refuse!(
        "robot type {robot_type} belongs to {}, which registered it first; an admin of {} lets {} register instances of it (SetRobotTypeGrant [\"{robot_type}\", \"{}\", \"true\"]), or register your robot under a type of your own",
        owner.owner,
        owner.owner,
        caller.msp_id,
        caller.msp_id
    )
}

/// SetRobotTypeGrant(robotType, vendorMsp, granted): the admin of the vendor that owns a robot
/// type lets another vendor on the roster register instances of it (`true`), or no longer
/// (`false`: instances registered meanwhile stay, and keep working).
pub(super) async fn set_robot_type_grant(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["robotType", "vendorMsp", "granted"])?;
    let caller = ledger.caller()?;
    require_vendor(ledger, &caller, &["admin"], "grant a robot type").await?;
    let (robot_type, vendor) = (a.text(0, "robotType")?, a.text(1, "vendorMsp")?);
    let granted = match a.text(2, "granted")?.trim() {
        "true" => true,
        "false" => false,
        other => refuse!("granted must be true or false, not {other:?}"),
    };
    let Some(mut owner) = stored_owner(ledger, robot_type).await? else {
        refuse!("robot type {robot_type} is not registered");
    };
    if owner.owner != caller.msp_id {
        refuse!(
            "robot type {robot_type} belongs to {}; only its admin may grant it",
            owner.owner
        );
    }
    let vendors = members(ledger, RosterAt::Own).await?;
    if granted && !vendors.iter().any(|m| m.vendor && m.msp == vendor) {
        refuse!("{vendor} is no robot vendor on the roster");
    }
    if vendor == owner.owner {
        refuse!("{vendor} owns robot type {robot_type}");
    }
    owner.granted.retain(|g| g != vendor);
    if granted {
        owner.granted.push(vendor.to_string());
    }
    let mut writes = WriteSet::default();
    writes.put_json(robot_type_owner_key(robot_type), &owner);
    writes.flush(ledger).await?;
    json(&owner)
}

pub(super) async fn set_robot_availability(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["robotId", "available"])?;
    let caller = ledger.caller()?;
    let id = a.text(0, "robotId")?;
    check_id("the robot id", id)?;
    require_vendor(
        ledger,
        &caller,
        &["admin", "robot"],
        "change a robot's availability",
    )
    .await?;
    if caller.role() == Some("robot") {
        check_robot_identity(&caller, id, "change its availability")?;
    }
    let available = match a.text(1, "available")?.trim() {
        "true" => true,
        "false" => false,
        other => refuse!("available must be true or false, not {other:?}"),
    };
    let mut s = Scheduler::new(ledger)?;
    let mut robot = s.existing_robot(id).await?;
    require_owner(&caller, &robot.org, id, "change its availability")?;
    robot.available = available;
    robot.unavailable_reason =
        (!available).then(|| format!("taken out of service by {}", caller.name()));
    let robot_type = robot.robot_type.clone();
    s.put_robot(robot);
    if available {
        s.enter_service(id).await?;
    } else {
        s.leave_service(id, &robot_type).await?;
    }
    let robot = s.robot_now(id).await?;
    let assignments = s.commit().await?;
    robot_update(ledger, robot, assignments)
}

fn check_robot_identity(caller: &Caller, robot_id: &str, action: &str) -> Outcome<()> {
    match caller.robot() {
        Some(own) if own == robot_id => Ok(()),
        Some(own) => refuse!("caller {} speaks for robot {own}, not for {robot_id}; only that robot may {action}", caller.name()),
        None => refuse!("caller {} has no skillchain.robot attribute in its certificate, so it speaks for no robot", caller.name()),
    }
}

pub(super) async fn get_catalog(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(ledger, RosterAt::Own).await?;
    json(&CatalogRecord {
        max_plan_steps: plan_limit(ledger).await?,
        robot_types: all_robot_types(ledger).await?,
    })
}

/// The plan-length limit the fleet admin set, if any.
pub(super) async fn plan_limit(ledger: &dyn TxContext) -> Outcome<Option<usize>> {
    match ledger.get_state(&plan_limit_key()).await? {
        Some(bytes) => decode("plan limit", &bytes).map(Some),
        None => Ok(None),
    }
}

/// SetPlanLimit(maxSteps): the most steps a plan may have, for the fleet's robots' time; empty
/// restores the default. The oracle scores longer answers invalid, so they never win.
pub(super) async fn set_plan_limit(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["maxSteps"])?;
    require(&ledger.caller()?, FLEET_ADMIN, "set the plan-length limit")?;
    let max = set_count(
        ledger,
        plan_limit_key(),
        ("maxSteps", a.text(0, "maxSteps")?),
        "a step count",
        (MAX_PLAN_STEPS, DEFAULT_MAX_PLAN_STEPS),
    )
    .await?;
    json(&serde_json::json!({ "maxPlanSteps": max }))
}

pub(super) async fn list_robots(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    require_member(ledger, RosterAt::Own).await?;
    let mut s = Scheduler::new(ledger)?;
    let mut robots = Vec::new();
    for (_, bytes) in ledger.get_by_partial_key(ROBOT_KEY, &[]).await? {
        robots.push(s.shown(decode("robot", &bytes)?).await?);
    }
    json(&robots)
}

pub(super) async fn get_robot(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["robotId"])?;
    require_member(ledger, RosterAt::Own).await?;
    let id = a.text(0, "robotId")?;
    check_id("the robot id", id)?;
    json(&Scheduler::new(ledger)?.robot_now(id).await?)
}

//! Plan feasibility: what must hold before each skill and what holds after it, simulated through
//! a plan, so that no plan the fleet's own rules forbid is ever dispatched.
//!
//! # The state vocabulary (the `"conditions"` section of a catalog file)
//! A plan names no parameters, so the state is that of one object — "the object" the intent is
//! about — and of where the robots are:
//! - **places**: every robot type that is not `mobile` stands at its own station (named after it);
//!   any other place is *elsewhere*;
//! - **robots**: a `mobile` robot is at one place at a time (at the start: anywhere); a robot holds
//!   the object or nothing;
//! - **the object**: held by one robot, or lying at a place (at the start: elsewhere, so a station
//!   robot can act on it only once a mobile robot has brought it).
//!
//! Conditions, about the robot whose step it is (`requires`) or the state after the last step
//! (`atEnd`, only the last two): `holding` it holds the object · `handsFree` it holds nothing ·
//! `objectHere` the object lies (not held) where it is · `at:<Station>` it is at that station ·
//! `nothingHeld` no robot holds the object. Effects of a skill, in the order listed: `moves` the
//! robot goes to some place (the plan does not say which) with what it holds · `picksUp` it now
//! holds the object · `putsDown` the object lies where it is. A skill with no entry changes nothing
//! and requires nothing.
//!
//! Because a plan does not say where `moves` goes, a plan is feasible when *some* choice of places
//! (and of the mobile robots' start) satisfies every condition: the check follows every choice at
//! once and reports a step only when no choice survives it. It is exact integer-free set logic,
//! so every peer reaches the same verdict and the same message.

use crate::catalog::Catalog;
use crate::plan::{parse_plan, Plan, PlanError, Step};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use thiserror::Error;

/// A condition on the state (see the module documentation for the vocabulary).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Fact {
    Holding,
    HandsFree,
    ObjectHere,
    At(String),
    NothingHeld,
}

/// What a skill changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Effect {
    Moves,
    PicksUp,
    PutsDown,
}

/// The conditions of one skill.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SkillConditions {
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub requires: Vec<Fact>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub effects: Vec<Effect>,
}

/// The declared conditions of a catalog's skills. Empty (the default): every plan is feasible.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Conditions {
    /// Robot types that move; every other robot type stands at its own station.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mobile: Vec<String>,
    /// Per skill, keyed `Robot:Skill`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub skills: BTreeMap<String, SkillConditions>,
    /// What must hold after the last step.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub at_end: Vec<Fact>,
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ConditionsError {
    #[error("the conditions are not valid JSON: {0}")]
    Json(String),
    #[error("conditions: {0:?} is not a condition (use holding, handsFree, objectHere, at:<Station>, nothingHeld)")]
    UnknownFact(String),
    #[error("conditions: mobile robot {0:?} is not a robot type of the catalog")]
    UnknownMobile(String),
    #[error("conditions: {0:?} is not a Robot:Skill of the catalog")]
    UnknownSkill(String),
    #[error("conditions: {0:?} is declared twice (names are compared without case)")]
    DuplicateSkill(String),
    #[error("conditions of {skill}: at:{station} names no station (a robot type of the catalog that is not mobile)")]
    UnknownStation { skill: String, station: String },
    #[error("conditions: atEnd can only hold nothingHeld, which is about no robot in particular; {0} is about the robot of a step")]
    RobotFactAtEnd(String),
}

impl fmt::Display for Fact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fact::Holding => f.write_str("holding"),
            Fact::HandsFree => f.write_str("handsFree"),
            Fact::ObjectHere => f.write_str("objectHere"),
            Fact::At(station) => write!(f, "at:{station}"),
            Fact::NothingHeld => f.write_str("nothingHeld"),
        }
    }
}

impl std::str::FromStr for Fact {
    type Err = ConditionsError;
    fn from_str(text: &str) -> Result<Fact, ConditionsError> {
        Ok(match text {
            "holding" => Fact::Holding,
            "handsFree" => Fact::HandsFree,
            "objectHere" => Fact::ObjectHere,
            "nothingHeld" => Fact::NothingHeld,
            _ => match text.strip_prefix("at:") {
                Some(station) if !station.is_empty() => Fact::At(station.to_string()),
                _ => return Err(ConditionsError::UnknownFact(text.to_string())),
            },
        })
    }
}

impl Serialize for Fact {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Fact {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Fact, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// Where a step leaves its robot, in the check's witness ([`Conditions::witness`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Placement {
    /// The station the robot is at, or `None`: elsewhere (at no station).
    pub station: Option<String>,
    /// The robot holds the object.
    pub holding: bool,
}

/// Why a plan is infeasible: the first step (1-based) no choice of places survives, or the end.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{}", self.describe())]
pub struct Infeasible {
    /// `None`: the plan's end breaks an `atEnd` condition.
    pub position: Option<usize>,
    pub step: Option<Step>,
    /// The declared condition that does not hold.
    pub fact: Fact,
    /// What is the case instead, and what would fix it.
    pub why: String,
}

impl Infeasible {
    fn describe(&self) -> String {
        match (&self.position, &self.step) {
            (Some(position), Some(step)) => {
                format!(
                    "step {position} {step} requires {}: {}",
                    self.fact, self.why
                )
            }
            _ => format!("the plan must end with {}: {}", self.fact, self.why),
        }
    }
}

/// Why an answer cannot be a round's plan: not a plan of the catalog, or one its rules forbid.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AnswerError {
    #[error(transparent)]
    Invalid(#[from] PlanError),
    /// Not a source: the message is the violation's own, quoted once.
    #[error("infeasible: {0}")]
    Infeasible(Infeasible),
}

impl From<Infeasible> for AnswerError {
    fn from(e: Infeasible) -> Self {
        AnswerError::Infeasible(e)
    }
}

/// Parses an answer and checks it against the catalog's conditions: the plan a round may select.
pub fn parse_answer(
    text: &str,
    catalog: &Catalog,
    conditions: &Conditions,
) -> Result<Plan, AnswerError> {
    let plan = parse_plan(text, catalog)?;
    conditions.check(&plan)?;
    Ok(plan)
}

/// A place: a station robot's station, or anywhere else.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Place<'a> {
    Elsewhere,
    Station(&'a str),
}

impl fmt::Display for Place<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Elsewhere => f.write_str("elsewhere (at no station)"),
            Place::Station(s) => write!(f, "at {s}"),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Object<'a> {
    HeldBy(&'a str),
    Lies(Place<'a>),
}

/// One possible state: where each mobile robot is (in `Conditions::mobile` order), and the object.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct State<'a> {
    positions: Vec<Place<'a>>,
    object: Object<'a>,
}

#[derive(Deserialize)]
struct CatalogFileConditions {
    #[serde(default)]
    conditions: Conditions,
}

impl Conditions {
    /// The paper's rules ("Sequential Integrity", "Stationary Fabrication", "Inter-Station
    /// Transfer", Grasp at the object, Deposit the held object), from the default catalog file.
    pub fn skillchain_rtd() -> Self {
        Self::from_catalog_json(
            crate::catalog::SKILLCHAIN_RTD_CATALOG_JSON,
            &Catalog::skillchain_rtd(),
        )
        .expect("the shipped default catalog's conditions are valid")
    }

    /// The `"conditions"` section of a catalog file (none: no conditions), checked against the
    /// catalog and given the catalog's spelling.
    pub fn from_catalog_json(text: &str, catalog: &Catalog) -> Result<Conditions, ConditionsError> {
        let file: CatalogFileConditions =
            serde_json::from_str(text).map_err(|e| ConditionsError::Json(e.to_string()))?;
        file.conditions.validated(catalog)
    }

    /// Conditions from their own JSON (as the ledger stores them), checked against the catalog.
    pub fn from_json(text: &str, catalog: &Catalog) -> Result<Conditions, ConditionsError> {
        let conditions: Conditions =
            serde_json::from_str(text).map_err(|e| ConditionsError::Json(e.to_string()))?;
        conditions.validated(catalog)
    }

    /// Canonical JSON text (the ledger stores this).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("conditions always serialise")
    }

    pub fn is_empty(&self) -> bool {
        self.skills.is_empty() && self.at_end.is_empty()
    }

    /// These conditions with every name in the catalog's spelling, or why they do not fit it.
    pub fn validated(&self, catalog: &Catalog) -> Result<Conditions, ConditionsError> {
        let mobile = self
            .mobile
            .iter()
            .map(|m| {
                catalog
                    .robot(m)
                    .map(|r| r.name.clone())
                    .ok_or_else(|| ConditionsError::UnknownMobile(m.clone()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let station = |skill: &str, name: &str| match catalog.robot(name) {
            Some(r) if !mobile.contains(&r.name) => Ok(r.name.clone()),
            _ => Err(ConditionsError::UnknownStation {
                skill: skill.to_string(),
                station: name.to_string(),
            }),
        };
        let mut skills = BTreeMap::new();
        for (key, declared) in &self.skills {
            let unknown = || ConditionsError::UnknownSkill(key.clone());
            let (robot, skill) = key.split_once(':').ok_or_else(unknown)?;
            let robot = catalog.robot(robot.trim()).ok_or_else(unknown)?;
            let skill = robot.skill(skill.trim()).ok_or_else(unknown)?;
            let canonical = Step::new(robot.name.clone(), skill.name.clone()).to_string();
            let requires = declared
                .requires
                .iter()
                .map(|fact| match fact {
                    Fact::At(name) => station(&canonical, name).map(Fact::At),
                    other => Ok(other.clone()),
                })
                .collect::<Result<Vec<_>, _>>()?;
            let entry = SkillConditions {
                requires,
                effects: declared.effects.clone(),
            };
            if skills.insert(canonical.clone(), entry).is_some() {
                return Err(ConditionsError::DuplicateSkill(canonical));
            }
        }
        if let Some(fact) = self.at_end.iter().find(|f| **f != Fact::NothingHeld) {
            return Err(ConditionsError::RobotFactAtEnd(fact.to_string()));
        }
        Ok(Conditions {
            mobile,
            skills,
            at_end: self.at_end.clone(),
        })
    }

    /// Every place a state can name: elsewhere, and each station these conditions mention.
    fn places(&self) -> Vec<Place<'_>> {
        let mut stations: BTreeSet<&str> = BTreeSet::new();
        for (key, declared) in &self.skills {
            let robot = key.split_once(':').map_or(key.as_str(), |(r, _)| r);
            if !self.is_mobile(robot) {
                stations.insert(robot);
            }
            for fact in &declared.requires {
                if let Fact::At(s) = fact {
                    stations.insert(s);
                }
            }
        }
        std::iter::once(Place::Elsewhere)
            .chain(stations.into_iter().map(Place::Station))
            .collect()
    }

    fn is_mobile(&self, robot: &str) -> bool {
        self.mobile.iter().any(|m| m == robot)
    }

    /// The first condition `plan` breaks, or `Ok` when some choice of places satisfies them all.
    pub fn check(&self, plan: &Plan) -> Result<(), Infeasible> {
        self.check_steps(plan.steps(), true)
    }

    /// As [`Conditions::check`] for the beginning of a plan that goes on: every step's
    /// requirements, but not `atEnd` (a planner extends a plan step by step with it).
    pub fn check_prefix(&self, steps: &[Step]) -> Result<(), Infeasible> {
        self.check_steps(steps, false)
    }

    fn check_steps(&self, steps: &[Step], at_end: bool) -> Result<(), Infeasible> {
        if self.is_empty() {
            return Ok(());
        }
        let places = self.places();
        let mut states: BTreeSet<State> = self.starts(&places).into_iter().collect();
        for (i, step) in steps.iter().enumerate() {
            let Some(declared) = self.skills.get(&step.to_string()) else {
                continue;
            };
            let mut next = BTreeSet::new();
            let mut first_failure = None;
            for state in &states {
                match declared
                    .requires
                    .iter()
                    .find_map(|f| self.broken(f, &step.robot, state).map(|why| (f, why)))
                {
                    Some(failure) => {
                        first_failure.get_or_insert(failure);
                    }
                    None => next.extend(self.apply(&declared.effects, &step.robot, state, &places)),
                }
            }
            if next.is_empty() {
                let (fact, why) = first_failure.expect("no state survived, so one failed");
                return Err(Infeasible {
                    position: Some(i + 1),
                    step: Some(step.clone()),
                    fact: fact.clone(),
                    why,
                });
            }
            states = next;
        }
        let at_end = if at_end { &self.at_end[..] } else { &[] };
        for fact in at_end {
            let failures: Vec<String> = states
                .iter()
                .filter_map(|s| self.broken(fact, "", s))
                .collect();
            if failures.len() == states.len() {
                return Err(Infeasible {
                    position: None,
                    step: None,
                    fact: fact.clone(),
                    why: failures.into_iter().next().expect("states are never empty"),
                });
            }
        }
        Ok(())
    }

    /// Every state a plan may start in: the object elsewhere, each mobile robot at any place.
    fn starts<'a>(&'a self, places: &[Place<'a>]) -> Vec<State<'a>> {
        let mut starts = vec![Vec::new()];
        for _ in &self.mobile {
            starts = starts
                .into_iter()
                .flat_map(|s: Vec<Place>| {
                    places.iter().map(move |p| {
                        let mut next = s.clone();
                        next.push(*p);
                        next
                    })
                })
                .collect();
        }
        starts
            .into_iter()
            .map(|positions| State {
                positions,
                object: Object::Lies(Place::Elsewhere),
            })
            .collect()
    }

    /// The check's witness: one choice of places that satisfies every condition of `steps` and
    /// `atEnd`, as where each step leaves its robot. Of all such choices it is the first in a
    /// fixed order (elsewhere before the stations, stations by name), so every machine grounds a
    /// plan alike. Fails as [`Conditions::check`] does.
    pub fn witness(&self, steps: &[Step]) -> Result<Vec<Placement>, Infeasible> {
        self.check_steps(steps, true)?;
        let places = self.places();
        let mut paths: BTreeMap<State, Vec<Placement>> = self
            .starts(&places)
            .into_iter()
            .map(|s| (s, Vec::new()))
            .collect();
        let none = SkillConditions::default();
        for step in steps {
            let declared = self.skills.get(&step.to_string()).unwrap_or(&none);
            let mut next = BTreeMap::new();
            for (state, path) in &paths {
                if declared
                    .requires
                    .iter()
                    .any(|f| self.broken(f, &step.robot, state).is_some())
                {
                    continue;
                }
                for after in self.apply(&declared.effects, &step.robot, state, &places) {
                    let placement = Placement {
                        station: match self.place_of(&step.robot, &after) {
                            Place::Station(s) => Some(s.to_string()),
                            Place::Elsewhere => None,
                        },
                        holding: after.object == Object::HeldBy(&step.robot),
                    };
                    next.entry(after).or_insert_with(|| {
                        let mut extended = path.clone();
                        extended.push(placement);
                        extended
                    });
                }
            }
            paths = next;
        }
        let ends_well = |state: &State| {
            self.at_end
                .iter()
                .all(|f| self.broken(f, "", state).is_none())
        };
        let mut ends = paths
            .iter()
            .filter(|(s, _)| ends_well(s))
            .chain(paths.iter());
        Ok(ends
            .next()
            .map(|(_, path)| path.clone())
            .expect("a feasible plan leaves some state"))
    }

    fn place_of<'a>(&'a self, robot: &'a str, state: &State<'a>) -> Place<'a> {
        match self.mobile.iter().position(|m| m == robot) {
            Some(i) => state.positions[i],
            None => Place::Station(robot),
        }
    }

    /// Why `fact` does not hold for `robot` in `state` (with what would fix it), or `None`.
    fn broken(&self, fact: &Fact, robot: &str, state: &State) -> Option<String> {
        let held_by = match state.object {
            Object::HeldBy(holder) => Some(holder),
            Object::Lies(_) => None,
        };
        let here = self.place_of(robot, state);
        match fact {
            Fact::Holding if held_by != Some(robot) => Some(format!(
                "{robot} holds nothing{}",
                self.fix(robot, Effect::PicksUp, "it", "the object first")
            )),
            Fact::HandsFree if held_by == Some(robot) => Some(format!(
                "{robot} already holds the object{}",
                self.fix(robot, Effect::PutsDown, "it", "it first")
            )),
            Fact::NothingHeld => held_by.map(|holder| {
                format!(
                    "{holder} still holds the object{}",
                    self.fix(holder, Effect::PutsDown, holder, "it at the end")
                )
            }),
            Fact::ObjectHere => match state.object {
                Object::Lies(place) if place == here => None,
                Object::HeldBy(holder) if holder == robot => Some(format!(
                    "{robot} holds the object itself; it does not lie here"
                )),
                Object::HeldBy(holder) => Some(format!(
                    "the object is held by {holder}{}",
                    self.fix(holder, Effect::PutsDown, holder, "it first")
                )),
                Object::Lies(place) => Some(format!(
                    "the object lies {place}, not {here}{}",
                    self.carry()
                )),
            },
            Fact::At(station) if here != Place::Station(station) => Some(format!(
                "{robot} is {here}, not at {station}{}",
                self.fix(robot, Effect::Moves, "it", "there first")
            )),
            _ => None,
        }
    }

    /// "; {who} must {Skill} {what}" naming `robot`'s skills with `effect`, or nothing when none has it.
    fn fix(&self, robot: &str, effect: Effect, who: &str, what: &str) -> String {
        let skills = self.skills_with(robot, effect);
        if skills.is_empty() {
            return String::new();
        }
        format!("; {who} must {} {what}", skills.join(" or "))
    }

    fn skills_with(&self, robot: &str, effect: Effect) -> Vec<&str> {
        self.skills
            .iter()
            .filter(|(_, d)| d.effects.contains(&effect))
            .filter_map(|(key, _)| key.strip_prefix(robot)?.strip_prefix(':'))
            .collect()
    }

    /// How a mobile robot brings the object to a place, named by its skills, if one can.
    fn carry(&self) -> String {
        for mover in &self.mobile {
            let [pick, go, put] = [Effect::PicksUp, Effect::Moves, Effect::PutsDown]
                .map(|e| self.skills_with(mover, e).first().copied());
            if let (Some(pick), Some(go), Some(put)) = (pick, go, put) {
                return format!("; {mover} must carry it there first ({mover}:{pick}, {mover}:{go}, {mover}:{put})");
            }
        }
        String::new()
    }

    fn apply<'a>(
        &'a self,
        effects: &[Effect],
        robot: &'a str,
        state: &State<'a>,
        places: &[Place<'a>],
    ) -> Vec<State<'a>> {
        let mut out = vec![state.clone()];
        for effect in effects {
            out = out
                .into_iter()
                .flat_map(|mut s| match effect {
                    Effect::PicksUp => {
                        s.object = Object::HeldBy(robot);
                        vec![s]
                    }
                    Effect::PutsDown => {
                        s.object = Object::Lies(self.place_of(robot, &s));
                        vec![s]
                    }
                    Effect::Moves => match self.mobile.iter().position(|m| m == robot) {
                        Some(i) => places
                            .iter()
                            .map(|p| {
                                let mut moved = s.clone();
                                moved.positions[i] = *p;
                                moved
                            })
                            .collect(),
                        None => vec![s],
                    },
                })
                .collect();
        }
        out
    }

    /// The conditions in words, one line each, for the LLMs' prompt.
    pub fn describe(&self) -> Vec<String> {
        if self.is_empty() {
            return Vec::new();
        }
        let stations: Vec<String> = self
            .places()
            .into_iter()
            .filter_map(|p| match p {
                Place::Station(s) => Some(s.to_string()),
                Place::Elsewhere => None,
            })
            .collect();
        let mut lines = Vec::new();
        if !stations.is_empty() {
            let stand = match stations.len() {
                1 => "stands at a fixed station of its own",
                _ => "stand at fixed stations of their own",
            };
            let movers = match self.mobile.len() {
                0 => String::new(),
                1 => format!("; only {} moves, carrying what it holds", self.mobile[0]),
                _ => format!(
                    "; only {} move, carrying what they hold",
                    self.mobile.join(", ")
                ),
            };
            lines.push(format!(
                "{} {stand}{movers}; at the start the object lies at no station.",
                stations.join(" and ")
            ));
        }
        for (key, declared) in &self.skills {
            let robot = key.split_once(':').map_or(key.as_str(), |(r, _)| r);
            let mut parts = Vec::new();
            if !declared.requires.is_empty() {
                let facts: Vec<String> = declared
                    .requires
                    .iter()
                    .map(|f| fact_in_words(f, robot, self.is_mobile(robot)))
                    .collect();
                parts.push(format!("only when {}", facts.join(" and ")));
            }
            if !declared.effects.is_empty() {
                let effects: Vec<String> = declared
                    .effects
                    .iter()
                    .map(|e| match e {
                        Effect::Moves => format!("{robot} is at another place"),
                        Effect::PicksUp => format!("{robot} holds the object"),
                        Effect::PutsDown => format!("the object lies where {robot} is"),
                    })
                    .collect();
                parts.push(format!("afterwards {}", effects.join(" and ")));
            }
            lines.push(format!("{key}: {}.", parts.join("; ")));
        }
        for fact in &self.at_end {
            lines.push(format!(
                "At the end of the plan: {}.",
                fact_in_words(fact, "", false)
            ));
        }
        lines
    }
}

fn fact_in_words(fact: &Fact, robot: &str, mobile: bool) -> String {
    match fact {
        Fact::Holding => format!("{robot} holds the object"),
        Fact::HandsFree => format!("{robot} holds nothing"),
        Fact::ObjectHere if mobile => format!("the object lies (not held) where {robot} is"),
        Fact::ObjectHere => format!("the object lies (not held) at {robot}'s station"),
        Fact::At(station) => format!("{robot} is at {station}'s station"),
        Fact::NothingHeld => "no robot holds the object".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rtd() -> (Catalog, Conditions) {
        (Catalog::skillchain_rtd(), Conditions::skillchain_rtd())
    }

    fn check(text: &str) -> Result<(), String> {
        let (catalog, conditions) = rtd();
        let plan = parse_plan(text, &catalog).unwrap();
        conditions.check(&plan).map_err(|e| e.to_string())
    }

    const FEW_SHOT: [&str; 4] = [
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Measure;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut",
        "Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:ScanQR;Iris:Photograph",
        "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Join;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
    ];

    #[test]
    fn the_prompts_few_shot_answers_are_feasible() {
        for plan in FEW_SHOT {
            assert_eq!(check(plan), Ok(()), "{plan}");
        }
    }

    #[test]
    fn each_of_the_papers_rules_names_its_step_and_its_fix() {
        let cases = [
            // Sequential Integrity: Vulcan cannot paint an object Atlas holds.
            ("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Vulcan:Paint;Atlas:Deposit",
             "step 4 Vulcan:Paint requires objectHere: the object is held by Atlas; Atlas must Deposit it first"),
            // Stationary Fabrication: nothing brought the object to Vulcan.
            ("Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
             "step 1 Vulcan:Cut requires objectHere: the object lies elsewhere (at no station), not at Vulcan; Atlas must carry it there first (Atlas:Grasp, Atlas:Navigate, Atlas:Deposit)"),
            // Inter-Station Transfer: from Vulcan to Iris only by Atlas.
            ("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Iris:Photograph",
             "step 6 Iris:Photograph requires objectHere: the object lies at Vulcan, not at Iris; Atlas must carry it there first (Atlas:Grasp, Atlas:Navigate, Atlas:Deposit)"),
            // Deposit puts the held object down.
            ("Atlas:Navigate;Atlas:Deposit",
             "step 2 Atlas:Deposit requires holding: Atlas holds nothing; it must Grasp the object first"),
            ("Atlas:Grasp;Atlas:Grasp;Atlas:Deposit",
             "step 2 Atlas:Grasp requires handsFree: Atlas already holds the object; it must Deposit it first"),
            // After Deposit Atlas holds nothing, wherever it goes.
            ("Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Navigate;Atlas:Deposit",
             "step 6 Atlas:Deposit requires holding: Atlas holds nothing; it must Grasp the object first"),
            ("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate",
             "the plan must end with nothingHeld: Atlas still holds the object; Atlas must Deposit it at the end"),
        ];
        for (plan, want) in cases {
            assert_eq!(check(plan).unwrap_err(), want, "{plan}");
        }
    }

    #[test]
    fn a_robot_can_be_required_at_a_station() {
        let (catalog, _) = rtd();
        let conditions = Conditions::from_json(
            r#"{"mobile":["Atlas"],"skills":{"Atlas:Grasp":{"requires":["at:Iris"],"effects":["picksUp"]},"Atlas:Navigate":{"effects":["moves"]},"Vulcan:Cut":{"requires":["objectHere"]},"Atlas:Deposit":{"requires":["holding"],"effects":["putsDown"]}}}"#,
            &catalog,
        )
        .unwrap();
        let plan = |t: &str| parse_plan(t, &catalog).unwrap();
        assert!(conditions
            .check(&plan("Atlas:Navigate;Atlas:Grasp"))
            .is_ok());
        let err = conditions
            .check(&plan(
                "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp",
            ))
            .unwrap_err();
        assert_eq!(err.position, Some(6));
        assert_eq!(err.to_string(), "step 6 Atlas:Grasp requires at:Iris: Atlas is at Vulcan, not at Iris; it must Navigate there first");
    }

    #[test]
    fn a_catalog_without_conditions_allows_every_plan() {
        let catalog = Catalog::skillchain_rtd();
        let none = Conditions::from_catalog_json(r#"{"robotTypes":[]}"#, &catalog).unwrap();
        assert!(none.is_empty() && none.describe().is_empty());
        assert!(none
            .check(&parse_plan("Vulcan:Paint;Atlas:Deposit", &catalog).unwrap())
            .is_ok());
    }

    #[test]
    fn a_courier_fleet_declares_its_own_rules() {
        let catalog = Catalog::from_json(
            r#"{"robotTypes":[{"name":"Courier","skills":[{"name":"Pickup"},{"name":"Drive"},{"name":"Dropoff"}]},
                {"name":"Drone","skills":[{"name":"Fly"},{"name":"Photograph"},{"name":"Charge"}]},
                {"name":"Hub","skills":[{"name":"Sort"}]}]}"#,
        )
        .unwrap();
        let conditions = Conditions::from_json(
            r#"{"mobile":["courier","Drone"],"skills":{
                "courier:pickup":{"requires":["handsFree","objectHere"],"effects":["picksUp"]},
                "Courier:Drive":{"effects":["moves"]},
                "Courier:Dropoff":{"requires":["holding"],"effects":["putsDown"]},
                "Drone:Fly":{"effects":["moves"]},
                "Drone:Charge":{"requires":["at:Hub"]},
                "Hub:Sort":{"requires":["objectHere"]}},
              "atEnd":["nothingHeld"]}"#,
            &catalog,
        )
        .unwrap();
        assert!(
            conditions.skills.contains_key("Courier:Pickup"),
            "catalog spelling"
        );
        let plan = |t: &str| parse_plan(t, &catalog).unwrap();
        assert!(conditions
            .check(&plan("Courier:Drive;Courier:Pickup;Courier:Drive;Courier:Dropoff;Hub:Sort;Drone:Fly;Drone:Charge;Drone:Photograph"))
            .is_ok());
        assert_eq!(
            conditions.check(&plan("Courier:Pickup;Hub:Sort;Courier:Dropoff")).unwrap_err().to_string(),
            "step 2 Hub:Sort requires objectHere: the object is held by Courier; Courier must Dropoff it first"
        );
        let words = conditions.describe().join("\n");
        assert!(
            words.contains("Drone:Charge: only when Drone is at Hub's station."),
            "{words}"
        );
    }

    #[test]
    fn conditions_that_do_not_fit_the_catalog_say_why() {
        let catalog = Catalog::skillchain_rtd();
        let cases = [
            (
                r#"{"skills":{"Atlas:Fly":{}}}"#,
                "\"Atlas:Fly\" is not a Robot:Skill",
            ),
            (r#"{"mobile":["Hermes"]}"#, "mobile robot \"Hermes\""),
            (
                r#"{"skills":{"Atlas:Grasp":{"requires":["near"]}}}"#,
                "\"near\" is not a condition",
            ),
            (
                r#"{"mobile":["Atlas"],"skills":{"Iris:Measure":{"requires":["at:Atlas"]}}}"#,
                "at:Atlas names no station",
            ),
            (
                r#"{"atEnd":["holding"]}"#,
                "atEnd can only hold nothingHeld",
            ),
            (
                r#"{"skills":{"Atlas:Grasp":{},"atlas:grasp":{}}}"#,
                "declared twice",
            ),
            (
                r#"{"skills":{"Atlas:Grasp":{"needs":[]}}}"#,
                "unknown field",
            ),
        ];
        for (json, want) in cases {
            let err = Conditions::from_json(json, &catalog)
                .unwrap_err()
                .to_string();
            assert!(err.contains(want), "{json}: {err}");
        }
    }

    #[test]
    fn the_papers_conditions_read_as_rules() {
        let (_, conditions) = rtd();
        let words = conditions.describe();
        assert_eq!(words[0], "Iris and Vulcan stand at fixed stations of their own; only Atlas moves, carrying what it holds; at the start the object lies at no station.");
        assert!(words.contains(&"Atlas:Grasp: only when Atlas holds nothing and the object lies (not held) where Atlas is; afterwards Atlas holds the object.".to_string()), "{words:?}");
        assert!(words.contains(
            &"Vulcan:Paint: only when the object lies (not held) at Vulcan's station.".to_string()
        ));
        assert_eq!(
            words.last().unwrap(),
            "At the end of the plan: no robot holds the object."
        );
        assert_eq!(
            Conditions::from_json(&conditions.to_json(), &Catalog::skillchain_rtd()).unwrap(),
            conditions
        );
    }
}

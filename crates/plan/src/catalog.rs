//! The skill catalog: which robot types exist and which skills each type has.
//!
//! The catalog is data (JSON), never code: the fleet of the paper ships as
//! `catalog/skillchain-rtd.json` and the ledger keeps its own copy, so registering a new robot
//! type changes what plans are valid without a rebuild.
//!
//! A skill may list `phrases`: the words an intent uses for it ("weld", "glue", "check|verify
//! temperature"), which the catalog planner (`skillchain-catalog-planner`) reads. They are optional (a catalog
//! without them is valid, and the planner then knows a skill by its name alone), no phrase may
//! name two skills, and the ledger keeps them (`planner.RegisterRobot`'s `skillsJson`, returned by
//! `GetCatalog`). A prompt does not show them: whoever plans over a catalog read from a prompt
//! takes the phrases from a catalog file.

use crate::plan::{Step, MAX_PLAN_STEPS};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One skill of a robot type, e.g. Atlas' `Navigate(Location)`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Skill {
    pub name: String,
    /// What the skill acts on, shown to LLMs as `Name(Parameter)`.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub parameter: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Words an intent uses for this skill (see `skillchain-catalog-planner` for their syntax).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phrases: Vec<String>,
}

/// A robot type (not an instance): Atlas, Vulcan, Iris in the paper.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RobotType {
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub role: String,
    pub skills: Vec<Skill>,
    /// Robot instances of this type (their ids), which `skillchain robots register` registers
    /// on the ledger; plans name types, never instances.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub instances: Vec<String>,
}

/// Robot types and their skills, in a stable order (the order of the JSON file).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Catalog {
    pub robot_types: Vec<RobotType>,
    /// The most steps a plan may have, as the fleet admin set it (planner `SetPlanLimit`);
    /// absent: [`DEFAULT_MAX_PLAN_STEPS`]. Never above [`MAX_PLAN_STEPS`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_plan_steps: Option<usize>,
}

/// The plan-length limit of a catalog that sets none: the paper's plans have at most 20 steps.
pub const DEFAULT_MAX_PLAN_STEPS: usize = 64;

#[derive(Debug, Error, PartialEq, Eq)]
pub enum CatalogError {
    #[error("catalog is not valid JSON: {0}")]
    Json(String),
    #[error("catalog has no robot types")]
    Empty,
    #[error("maxPlanSteps {max} is out of range: give 1 to {MAX_PLAN_STEPS}")]
    PlanLimit { max: usize },
    #[error("robot type #{index} has an empty name")]
    EmptyRobotName { index: usize },
    #[error("robot type {robot:?} appears twice (names are compared without case)")]
    DuplicateRobot { robot: String },
    #[error("robot type {robot:?} has no skills")]
    NoSkills { robot: String },
    #[error("robot type {robot:?}: skill {skill:?} is not a valid name (letters, digits, '_' or '-', no ':' or ';')")]
    BadSkillName { robot: String, skill: String },
    #[error("robot type {robot:?}: skill {skill:?} appears twice")]
    DuplicateSkill { robot: String, skill: String },
    #[error("robot type name {robot:?} is not a valid name (letters, digits, '_' or '-', no ':' or ';')")]
    BadRobotName { robot: String },
    #[error("robot instance {instance:?} is listed twice (under {robot:?})")]
    DuplicateInstance { robot: String, instance: String },
    #[error("skill {skill}: phrase {phrase:?} has no word in it")]
    EmptyPhrase { skill: String, phrase: String },
    #[error(
        "phrase {phrase:?} names two skills, {first} and {second}; an intent could not say which"
    )]
    SharedPhrase {
        phrase: String,
        first: String,
        second: String,
    },
}

/// The catalog of the paper's fleet (Atlas, Vulcan, Iris), as shipped in the default catalog file.
pub const SKILLCHAIN_RTD_CATALOG_JSON: &str = include_str!("../catalog/skillchain-rtd.json");

fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '-')
}

impl Catalog {
    /// Parses and validates a catalog from its JSON text.
    pub fn from_json(text: &str) -> Result<Self, CatalogError> {
        let catalog: Catalog =
            serde_json::from_str(text).map_err(|e| CatalogError::Json(e.to_string()))?;
        catalog.validate()?;
        Ok(catalog)
    }

    /// The paper's fleet, from the default catalog file.
    pub fn skillchain_rtd() -> Self {
        Self::from_json(SKILLCHAIN_RTD_CATALOG_JSON).expect("the shipped default catalog is valid")
    }

    /// Every `Robot:Skill` step of the catalog, in catalog order and spelling.
    pub fn steps(&self) -> Vec<Step> {
        self.robot_types
            .iter()
            .flat_map(|r| {
                r.skills
                    .iter()
                    .map(move |s| Step::new(r.name.clone(), s.name.clone()))
            })
            .collect()
    }

    /// The most steps a plan over this catalog may have.
    pub fn max_plan_steps(&self) -> usize {
        self.max_plan_steps.unwrap_or(DEFAULT_MAX_PLAN_STEPS)
    }

    /// Checks the rules every catalog keeps: unique, well-formed names and at least one skill
    /// each, and a plan-length limit from 1 to [`MAX_PLAN_STEPS`].
    pub fn validate(&self) -> Result<(), CatalogError> {
        if self.robot_types.is_empty() {
            return Err(CatalogError::Empty);
        }
        if let Some(max) = self.max_plan_steps {
            if !(1..=MAX_PLAN_STEPS).contains(&max) {
                return Err(CatalogError::PlanLimit { max });
            }
        }
        for (index, robot) in self.robot_types.iter().enumerate() {
            if robot.name.is_empty() {
                return Err(CatalogError::EmptyRobotName { index });
            }
            if !valid_name(&robot.name) {
                return Err(CatalogError::BadRobotName {
                    robot: robot.name.clone(),
                });
            }
            if self.robot_types[..index]
                .iter()
                .any(|r| r.name.eq_ignore_ascii_case(&robot.name))
            {
                return Err(CatalogError::DuplicateRobot {
                    robot: robot.name.clone(),
                });
            }
            if robot.skills.is_empty() {
                return Err(CatalogError::NoSkills {
                    robot: robot.name.clone(),
                });
            }
            for (i, instance) in robot.instances.iter().enumerate() {
                let earlier = self.robot_types[..index]
                    .iter()
                    .flat_map(|r| &r.instances)
                    .chain(&robot.instances[..i]);
                if earlier.into_iter().any(|e| e == instance) {
                    return Err(CatalogError::DuplicateInstance {
                        robot: robot.name.clone(),
                        instance: instance.clone(),
                    });
                }
            }
            for (i, skill) in robot.skills.iter().enumerate() {
                if !valid_name(&skill.name) {
                    return Err(CatalogError::BadSkillName {
                        robot: robot.name.clone(),
                        skill: skill.name.clone(),
                    });
                }
                if robot.skills[..i]
                    .iter()
                    .any(|s| s.name.eq_ignore_ascii_case(&skill.name))
                {
                    return Err(CatalogError::DuplicateSkill {
                        robot: robot.name.clone(),
                        skill: skill.name.clone(),
                    });
                }
            }
        }
        self.validate_phrases()
    }

    /// Every phrase has a word, and no phrase (compared without case or extra spaces) names two
    /// skills.
    fn validate_phrases(&self) -> Result<(), CatalogError> {
        let mut seen: std::collections::BTreeMap<String, String> = Default::default();
        for robot in &self.robot_types {
            for skill in &robot.skills {
                let name = format!("{}:{}", robot.name, skill.name);
                for phrase in &skill.phrases {
                    let key = phrase
                        .split_whitespace()
                        .collect::<Vec<_>>()
                        .join(" ")
                        .to_lowercase();
                    if !key.chars().any(char::is_alphanumeric) {
                        return Err(CatalogError::EmptyPhrase {
                            skill: name,
                            phrase: phrase.clone(),
                        });
                    }
                    match seen.get(&key) {
                        Some(first) if *first != name => {
                            return Err(CatalogError::SharedPhrase {
                                phrase: phrase.clone(),
                                first: first.clone(),
                                second: name,
                            })
                        }
                        _ => {
                            seen.insert(key, name.clone());
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The robot type with this name, compared without ASCII case.
    pub fn robot(&self, name: &str) -> Option<&RobotType> {
        self.robot_types
            .iter()
            .find(|r| r.name.eq_ignore_ascii_case(name))
    }

    /// Canonical JSON text (the ledger stores this).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a catalog always serialises")
    }
}

impl RobotType {
    /// The skill with this name, compared without ASCII case.
    pub fn skill(&self, name: &str) -> Option<&Skill> {
        self.skills
            .iter()
            .find(|s| s.name.eq_ignore_ascii_case(name))
    }

    /// Skill names, for error messages and prompts.
    pub fn skill_names(&self) -> Vec<&str> {
        self.skills.iter().map(|s| s.name.as_str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_instance_belongs_to_one_type_only() {
        let paper = Catalog::skillchain_rtd();
        assert_eq!(
            paper.robot("Atlas").unwrap().instances,
            ["atlas-1", "atlas-2"]
        );
        let mut twice = paper.clone();
        twice.robot_types[2].instances.push("atlas-2".into());
        assert_eq!(
            twice.validate(),
            Err(CatalogError::DuplicateInstance {
                robot: "Iris".into(),
                instance: "atlas-2".into()
            })
        );
        let mut repeated = paper;
        repeated.robot_types[1].instances.push("vulcan-1".into());
        assert!(matches!(
            repeated.validate(),
            Err(CatalogError::DuplicateInstance { .. })
        ));
    }

    #[test]
    fn default_catalog_has_the_papers_fleet() {
        let c = Catalog::skillchain_rtd();
        let names: Vec<_> = c.robot_types.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["Atlas", "Vulcan", "Iris"]);
        assert_eq!(
            c.robot("iris").unwrap().skill_names(),
            ["ScanQR", "Measure", "Photograph"]
        );
    }

    #[test]
    fn phrases_are_optional_and_kept_in_the_catalog_json() {
        let bare =
            Catalog::from_json(r#"{"robotTypes":[{"name":"A","skills":[{"name":"x"}]}]}"#).unwrap();
        assert!(bare.robot_types[0].skills[0].phrases.is_empty());
        assert!(!bare.to_json().contains("phrases"));
        let join = Catalog::skillchain_rtd();
        let join = join.robot("Vulcan").unwrap().skill("Join").unwrap();
        assert!(
            join.phrases.iter().any(|p| p == "weld"),
            "{:?}",
            join.phrases
        );
    }

    #[test]
    fn round_trips_through_json() {
        let c = Catalog::skillchain_rtd();
        assert_eq!(Catalog::from_json(&c.to_json()).unwrap(), c);
    }

    #[test]
    fn rejects_bad_catalogs_with_a_reason() {
        let cases = [
            ("{", "not valid JSON"),
            (r#"{"robotTypes":[]}"#, "no robot types"),
            (
                r#"{"robotTypes":[{"name":"A","skills":[]}]}"#,
                "has no skills",
            ),
            (
                r#"{"robotTypes":[{"name":"A:B","skills":[{"name":"x"}]}]}"#,
                "not a valid name",
            ),
            (
                r#"{"robotTypes":[{"name":"A","skills":[{"name":"x"}]},{"name":"a","skills":[{"name":"y"}]}]}"#,
                "appears twice",
            ),
            (
                r#"{"robotTypes":[{"name":"A","skills":[{"name":"x"},{"name":"X"}]}]}"#,
                "skill \"X\" appears twice",
            ),
            (
                r#"{"robotTypes":[{"name":"A","skills":[{"name":"x;y"}]}]}"#,
                "not a valid name",
            ),
            (
                r#"{"robotTypes":[{"name":"A","skills":[{"name":"x","phrases":[" - "]}]}]}"#,
                "phrase \" - \" has no word",
            ),
            (
                r#"{"robotTypes":[{"name":"A","skills":[{"name":"x","phrases":["weld"]},{"name":"y","phrases":["Weld"]}]}]}"#,
                "names two skills, A:x and A:y",
            ),
        ];
        for (json, want) in cases {
            let err = Catalog::from_json(json).unwrap_err().to_string();
            assert!(err.contains(want), "{json}: {err}");
        }
    }
}

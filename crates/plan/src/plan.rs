//! Plans: ordered lists of `Robot:Skill` steps, parsed leniently in syntax and strictly in meaning.
//!
//! Lenient: whitespace anywhere, empty steps (`;;`), a trailing `;` or `.`, newlines as
//! separators, Markdown code fences, surrounding quotes or backticks, a leading `Response:`, and
//! any ASCII case in names. Strict: every step must name a robot type of the catalog and a skill
//! that type has; otherwise the plan is invalid and the error says which step and why.

use crate::catalog::Catalog;
use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// The most steps any catalog may allow (its own limit, [`Catalog::max_plan_steps`], is lower by
/// default); longer answers are rejected rather than scored, which bounds the quadratic
/// similarity work every endorsing peer does and the robots' time a plan can claim.
pub const MAX_PLAN_STEPS: usize = 1024;

/// One atomic sub-task: a robot type and one of its skills, with the catalog's spelling.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Step {
    pub robot: String,
    pub skill: String,
}

impl Step {
    pub fn new(robot: impl Into<String>, skill: impl Into<String>) -> Self {
        Step {
            robot: robot.into(),
            skill: skill.into(),
        }
    }
}

impl fmt::Display for Step {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.robot, self.skill)
    }
}

/// A valid plan: at least one step, each checked against the catalog.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Plan {
    steps: Vec<Step>,
}

impl Plan {
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    pub fn len(&self) -> usize {
        self.steps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Canonical text form: steps joined by `;`, no spaces, catalog spelling.
    pub fn to_text(&self) -> String {
        steps_text(&self.steps)
    }
}

/// The text form of any steps, a plan or not (empty, too long, off the catalog): each step's
/// `Robot:Skill`, joined by `;`.
pub fn steps_text(steps: &[Step]) -> String {
    let parts: Vec<String> = steps.iter().map(Step::to_string).collect();
    parts.join(";")
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_text())
    }
}

impl Serialize for Plan {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_text())
    }
}

/// Why a text is not a valid plan. Step positions count from 1.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PlanError {
    #[error("the answer contains no steps")]
    Empty,
    #[error("the answer has {count} steps; at most {max} are allowed")]
    TooManySteps { count: usize, max: usize },
    #[error("step {position} {text:?} is not of the form Robot:Skill")]
    Malformed { position: usize, text: String },
    #[error("step {position} names robot {robot:?}, which is not in the catalog (known: {known})")]
    UnknownRobot {
        position: usize,
        robot: String,
        known: String,
    },
    #[error("step {position}: robot {robot} has no skill {skill:?} (its skills: {known})")]
    UnknownSkill {
        position: usize,
        robot: String,
        skill: String,
        known: String,
    },
}

/// Longest piece of an offending step quoted back in an error.
const QUOTE_LIMIT: usize = 60;

fn quote(text: &str) -> String {
    match text.char_indices().nth(QUOTE_LIMIT) {
        Some((cut, _)) => format!("{}…", &text[..cut]),
        None => text.to_string(),
    }
}

/// Removes what LLMs wrap around an answer, keeping the plan text.
fn strip_wrapping(text: &str) -> String {
    // Code fences: drop every fence line (```, ```text, ~~~), keep what they enclose.
    let unfenced: Vec<&str> = text
        .lines()
        .filter(|l| {
            let t = l.trim_start();
            !(t.starts_with("```") || t.starts_with("~~~"))
        })
        .collect();
    let mut s = unfenced.join("\n");
    loop {
        let trimmed = s.trim();
        let before = trimmed.len();
        let mut t = trimmed;
        if t.get(..9)
            .is_some_and(|head| head.eq_ignore_ascii_case("response:"))
        {
            t = &t[9..];
        }
        t = t.trim();
        for q in ['`', '"', '\''] {
            if t.len() >= 2 && t.starts_with(q) && t.ends_with(q) {
                t = &t[1..t.len() - 1];
            }
        }
        t = t.trim().trim_end_matches('.');
        if t.len() == before {
            return t.to_string();
        }
        s = t.to_string();
    }
}

/// Parses an LLM answer into a plan valid against `catalog`.
pub fn parse_plan(text: &str, catalog: &Catalog) -> Result<Plan, PlanError> {
    let body = strip_wrapping(text);
    let tokens: Vec<&str> = body
        .split([';', '\n', '\r'])
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .collect();
    if tokens.is_empty() {
        return Err(PlanError::Empty);
    }
    let max = catalog.max_plan_steps().min(MAX_PLAN_STEPS);
    if tokens.len() > max {
        return Err(PlanError::TooManySteps {
            count: tokens.len(),
            max,
        });
    }
    let mut steps = Vec::with_capacity(tokens.len());
    for (i, token) in tokens.iter().enumerate() {
        let position = i + 1;
        let malformed = || PlanError::Malformed {
            position,
            text: quote(token),
        };
        let (robot, skill) = token.split_once(':').ok_or_else(malformed)?;
        let (robot, skill) = (robot.trim(), skill.trim());
        if robot.is_empty() || skill.is_empty() || skill.contains(':') {
            return Err(malformed());
        }
        let robot_type = catalog
            .robot(robot)
            .ok_or_else(|| PlanError::UnknownRobot {
                position,
                robot: quote(robot),
                known: catalog
                    .robot_types
                    .iter()
                    .map(|r| r.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        let known_skill = robot_type
            .skill(skill)
            .ok_or_else(|| PlanError::UnknownSkill {
                position,
                robot: robot_type.name.clone(),
                skill: quote(skill),
                known: robot_type.skill_names().join(", "),
            })?;
        steps.push(Step::new(robot_type.name.clone(), known_skill.name.clone()));
    }
    Ok(Plan { steps })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cat() -> Catalog {
        Catalog::skillchain_rtd()
    }

    #[test]
    fn parses_the_ground_truth_form() {
        let p = parse_plan("Atlas:Navigate;Atlas:Grasp;Vulcan:Cut", &cat()).unwrap();
        assert_eq!(p.len(), 3);
        assert_eq!(p.steps()[2], Step::new("Vulcan", "Cut"));
        assert_eq!(p.to_text(), "Atlas:Navigate;Atlas:Grasp;Vulcan:Cut");
    }

    #[test]
    fn is_lenient_about_what_llms_add() {
        let canonical = "Atlas:Navigate;Atlas:Grasp;Iris:Photograph";
        for answer in [
            " Atlas:Navigate ; Atlas:Grasp;Iris:Photograph ;",
            "Atlas:Navigate;;Atlas:Grasp;;Iris:Photograph",
            "Response: Atlas:Navigate;Atlas:Grasp;Iris:Photograph",
            "response:Atlas:Navigate;Atlas:Grasp;Iris:Photograph.",
            "```\nAtlas:Navigate;Atlas:Grasp;Iris:Photograph\n```",
            "```text\nResponse: Atlas:Navigate;Atlas:Grasp;Iris:Photograph\n```\n",
            "`Atlas:Navigate;Atlas:Grasp;Iris:Photograph`",
            "\"Atlas:Navigate;Atlas:Grasp;Iris:Photograph\"",
            "Atlas:Navigate\nAtlas:Grasp\nIris:Photograph",
            "atlas:navigate;ATLAS:GRASP;iris : photograph",
        ] {
            assert_eq!(
                parse_plan(answer, &cat()).unwrap().to_text(),
                canonical,
                "{answer:?}"
            );
        }
    }

    #[test]
    fn is_strict_about_meaning() {
        let err = |s: &str| parse_plan(s, &cat()).unwrap_err();
        assert_eq!(err(""), PlanError::Empty);
        assert_eq!(err("```\n ;; \n```"), PlanError::Empty);
        use PlanError::{Malformed, UnknownRobot, UnknownSkill};
        type Expected = fn(&PlanError) -> bool;
        let cases: [(&str, Expected); 6] = [
            ("Atlas:Navigate;Hermes:Fly", |e| {
                matches!(e, UnknownRobot { position: 2, .. })
            }),
            ("Iris:Cut", |e| {
                matches!(e, UnknownSkill { position: 1, .. })
            }),
            ("Atlas:Navigate;Navigate", |e| {
                matches!(e, Malformed { position: 2, .. })
            }),
            ("Atlas:Navigate:Now", |e| {
                matches!(e, Malformed { position: 1, .. })
            }),
            (":Navigate", |e| matches!(e, Malformed { .. })),
            ("I think Atlas:Navigate", |e| {
                matches!(e, UnknownRobot { .. })
            }),
        ];
        for (text, expected) in cases {
            let e = err(text);
            assert!(expected(&e), "{text:?}: {e:?}");
        }
    }

    #[test]
    fn errors_say_what_to_fix() {
        let e = parse_plan("Atlas:Navigate;Iris:Cut", &cat())
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "step 2: robot Iris has no skill \"Cut\" (its skills: ScanQR, Measure, Photograph)"
        );
        let e = parse_plan("Robo:Cut", &cat()).unwrap_err().to_string();
        assert!(e.contains("known: Atlas, Vulcan, Iris"), "{e}");
    }

    #[test]
    fn multibyte_text_near_the_prefix_is_not_a_panic() {
        // Found by the property test: byte 9 fell inside a two-byte character.
        assert!(parse_plan("lcȺ\u{202e}Ѩ=}&$", &cat()).is_err());
        assert!(parse_plan("ResponseѨ: Iris:Measure", &cat()).is_err());
    }

    #[test]
    fn refuses_oversized_plans_and_quotes_briefly() {
        let long = vec!["Atlas:Grasp"; crate::DEFAULT_MAX_PLAN_STEPS + 1].join(";");
        assert!(matches!(
            parse_plan(&long, &cat()),
            Err(PlanError::TooManySteps { .. })
        ));
        let junk = "x".repeat(500);
        let msg = parse_plan(&junk, &cat()).unwrap_err().to_string();
        assert!(msg.len() < 200, "{msg}");
    }

    #[test]
    fn the_catalogs_plan_limit_bounds_every_plan() {
        let mut catalog = cat();
        catalog.max_plan_steps = Some(3);
        assert!(parse_plan("Atlas:Grasp;Atlas:Grasp;Atlas:Grasp", &catalog).is_ok());
        assert_eq!(
            parse_plan("Atlas:Grasp;Atlas:Grasp;Atlas:Grasp;Atlas:Grasp", &catalog)
                .unwrap_err()
                .to_string(),
            "the answer has 4 steps; at most 3 are allowed"
        );
        catalog.max_plan_steps = Some(MAX_PLAN_STEPS + 1);
        assert!(catalog
            .validate()
            .unwrap_err()
            .to_string()
            .contains("give 1 to 1024"));
    }
}

//! The prompt every provider gets: rendered from the on-ledger catalog (`planner.GetCatalog`), so
//! registering a robot type changes what the LLMs are told, and optionally from a template file
//! with rules and few-shot examples.
//!
//! Template rules:
//! - `{{catalog}}` is replaced by the catalog section (robots, their roles and skills, and the
//!   conditions the oracle checks every plan against — `oracle.GetConditions` — in words);
//! - `{{request}}` is replaced by the citizen's request; a template without it gets the request
//!   appended as the paper's scripts did: `"\n\nCitizen request:\n" + intent + "\n"`;
//! - a template without `{{catalog}}` is used verbatim (this is how the paper's `PROMPT.txt`,
//!   which describes its three robots in prose, is reproduced exactly); [`uncovered_robots`]
//!   tells which catalog robot types such a template never mentions, so the daemon can warn.
//!
//! Without a template, [`DEFAULT_TEMPLATE`] is used.

use skillchain_plan::{Catalog, Conditions, RobotType, Skill};

pub const CATALOG_PLACEHOLDER: &str = "{{catalog}}";
pub const REQUEST_PLACEHOLDER: &str = "{{request}}";

/// What the paper's scripts appended to `PROMPT.txt` before the task.
pub const REQUEST_PREFIX: &str = "\n\nCitizen request:\n";

/// The template used when a provider has none.
pub const DEFAULT_TEMPLATE: &str = "You are the Central Task Planner for a multi-robot autonomous factory. \
Break the user's request down into a strictly ordered sequence of atomic robot skills.\n\n\
{{catalog}}\n\
Output format: a single line of text, the steps as RobotName:Skill separated by semicolons (;). \
Use only the robots and skills listed above. Do not include any explanations, markdown, or preamble.";

/// The catalog as the LLMs read it: one block per robot type, one line per skill, then the
/// conditions of the skills, one line each (marked `* `, so that [`catalog_shown`] never takes a
/// condition for a skill).
pub fn render_catalog(catalog: &Catalog, conditions: &Conditions) -> String {
    let mut out = String::from("The Robots and Skills\n");
    for (i, robot) in catalog.robot_types.iter().enumerate() {
        out.push_str(&format!("\n{}. {}", i + 1, robot.name));
        if !robot.role.is_empty() {
            out.push_str(&format!(" ({})", robot.role));
        }
        out.push('\n');
        for skill in &robot.skills {
            out.push_str(&format!("- {}:{}", robot.name, skill.name));
            if !skill.parameter.is_empty() {
                out.push_str(&format!("({})", skill.parameter));
            }
            if !skill.description.is_empty() {
                out.push_str(&format!(": {}", skill.description));
            }
            out.push('\n');
        }
    }
    let rules = conditions.describe();
    if !rules.is_empty() {
        out.push_str(
            "\nRules (every plan is checked against them; a plan that breaks one is rejected)\n",
        );
        for rule in rules {
            out.push_str(&format!("* {rule}\n"));
        }
    }
    out
}

/// The full prompt for `intent`.
pub fn render(
    catalog: &Catalog,
    conditions: &Conditions,
    template: Option<&str>,
    intent: &str,
) -> String {
    let template = template.unwrap_or(DEFAULT_TEMPLATE);
    let body = if template.contains(CATALOG_PLACEHOLDER) {
        template.replace(CATALOG_PLACEHOLDER, &render_catalog(catalog, conditions))
    } else {
        template.to_string()
    };
    if body.contains(REQUEST_PLACEHOLDER) {
        body.replace(REQUEST_PLACEHOLDER, intent)
    } else {
        format!("{body}{REQUEST_PREFIX}{intent}\n")
    }
}

/// Robot types of `catalog` that a verbatim template (one without `{{catalog}}`) never names.
pub fn uncovered_robots<'a>(catalog: &'a Catalog, template: &str) -> Vec<&'a str> {
    if template.contains(CATALOG_PLACEHOLDER) {
        return Vec::new();
    }
    catalog
        .robot_types
        .iter()
        .map(|r| r.name.as_str())
        .filter(|name| !template.contains(name))
        .collect()
}

/// The robot types and skills a prompt shows in the section [`render_catalog`] writes (its
/// "- Robot:Skill(Parameter): description" lines), or `None` when it shows none: what a model
/// reading the prompt knows of the fleet. The stand-in provider plans unknown intents over it.
pub fn catalog_shown(prompt: &str) -> Option<Catalog> {
    let mut types: Vec<RobotType> = Vec::new();
    for line in prompt.lines() {
        let Some(entry) = line.trim().strip_prefix("- ") else {
            continue;
        };
        let (head, description) = match entry.split_once(": ") {
            Some((head, description)) => (head, description.trim()),
            None => (entry, ""),
        };
        let Some((robot, skill)) = head.split_once(':') else {
            continue;
        };
        let (skill, parameter) = match skill.split_once('(') {
            Some((name, rest)) => (name, rest.trim_end_matches(')')),
            None => (skill, ""),
        };
        let word =
            |w: &str| !w.is_empty() && w.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !word(robot) || !word(skill) {
            continue;
        }
        let skill = Skill {
            name: skill.to_string(),
            parameter: parameter.to_string(),
            description: description.to_string(),
        };
        match types.iter_mut().find(|t| t.name == robot) {
            Some(t) => t.skills.push(skill),
            None => types.push(RobotType {
                name: robot.to_string(),
                role: String::new(),
                skills: vec![skill],
                instances: Vec::new(),
            }),
        }
    }
    let catalog = Catalog { robot_types: types };
    (!catalog.robot_types.is_empty() && catalog.validate().is_ok()).then_some(catalog)
}

/// The request text inside a prompt rendered by [`render`] without `{{request}}`: what follows
/// the last "Citizen request:" line. Used by the stand-in provider to find the ground truth.
pub fn extract_request(prompt: &str) -> &str {
    match prompt.rfind(REQUEST_PREFIX.trim_start()) {
        Some(at) => prompt[at + REQUEST_PREFIX.trim_start().len()..].trim(),
        None => prompt.trim(),
    }
}

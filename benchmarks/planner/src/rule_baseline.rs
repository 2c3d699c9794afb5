//! The rule planner the stand-ins used before the catalog planner (issue #22), kept verbatim
//! (tests aside) as the baseline of the measurement: the "before" column of the table.
//! Its own documentation follows.
//!
//! > A small rule-based planner, so that a stand-in provider can answer an intent no tasks file
//! > knows (a hand-typed one). It is no LLM and no planner worth the name; its rules, in order:
//! >
//! > 1. The actions are the skills of the non-moving robot types that the intent names, in the
//! >    order it names them: a skill's own name, else one of a few words for it (`weld` → Join,
//! >    `photo` → Photograph; [`SYNONYMS`]). A skill named twice in a row counts once.
//! > 2. Objects come to the robots that act on them: before the first action the mover brings the
//! >    object (`Navigate;Grasp;Navigate;Deposit`).
//! > 3. If the intent names a destination after its last action (`move`, `leave`, `bring`, ...;
//! >    [`TRANSFER_WORDS`]), the mover takes the object there at the end (`Grasp;Navigate;Deposit`).
//! >    An intent with no action but a transfer is a plain move.
//! > 4. Anything else has no plan.
//! >
//! > On SkillChain-RTD's 30 intents these rules give a valid plan for all 30 and the ground truth
//! > for 10; the rest differ mostly by transfers the text implies without naming them.

use skillchain_plan::{parse_plan, Catalog, Plan};
use skillchain_sim::FleetRoles;

/// Words for the paper's skills besides their names.
pub const SYNONYMS: &[(&str, &[&str])] = &[
    ("Cut", &["cut", "cuts", "trim", "saw"]),
    (
        "Join",
        &[
            "join", "weld", "welds", "glue", "fasten", "attach", "assemble",
        ],
    ),
    (
        "Paint",
        &["paint", "painted", "color", "colour", "coat", "spray"],
    ),
    ("ScanQR", &["scan", "barcode", "qr", "id"]),
    (
        "Measure",
        &["measure", "weigh", "dimensions", "temperature", "check"],
    ),
    (
        "Photograph",
        &["photograph", "photo", "picture", "image", "snapshot"],
    ),
];

/// Words that name a destination for the object.
pub const TRANSFER_WORDS: &[&str] = &[
    "move", "bring", "take", "put", "leave", "deliver", "return", "store", "place", "carry",
    "send", "drop", "transfer",
];

fn words(text: &str) -> Vec<String> {
    text.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// The plan the rules give `intent` over `catalog`, or `None`.
pub fn rule_plan(intent: &str, catalog: &Catalog, roles: &FleetRoles) -> Option<Plan> {
    let words = words(intent);
    let mut actions: Vec<(usize, String)> = Vec::new();
    for (at, word) in words.iter().enumerate() {
        let skills = || {
            catalog
                .robot_types
                .iter()
                .filter(|t| t.name != roles.mover)
                .flat_map(|t| t.skills.iter().map(move |s| (t, s)))
        };
        // A skill's own name wins over another skill's synonym (a `Weld` skill over `Join`).
        let skill = skills()
            .find(|(_, s)| s.name.eq_ignore_ascii_case(word))
            .or_else(|| {
                skills().find(|(_, s)| {
                    SYNONYMS
                        .iter()
                        .any(|(name, ws)| s.name == *name && ws.contains(&word.as_str()))
                })
            });
        if let Some((t, s)) = skill {
            let step = format!("{}:{}", t.name, s.name);
            if actions.last().map(|(_, last)| last) != Some(&step) {
                actions.push((at, step));
            }
        }
    }
    let after_last = actions.last().map_or(0, |(at, _)| at + 1);
    let transfer = words[after_last..]
        .iter()
        .any(|w| TRANSFER_WORDS.contains(&w.as_str()));
    let m = &roles.mover;
    let bring = [
        &roles.navigate,
        &roles.grasp,
        &roles.navigate,
        &roles.deposit,
    ];
    let take_away = [&roles.grasp, &roles.navigate, &roles.deposit];
    let mut steps: Vec<String> = Vec::new();
    if actions.is_empty() {
        if !transfer {
            return None;
        }
        steps.extend(bring.iter().map(|s| format!("{m}:{s}")));
    } else {
        steps.extend(bring.iter().map(|s| format!("{m}:{s}")));
        steps.extend(actions.into_iter().map(|(_, s)| s));
        if transfer {
            steps.extend(take_away.iter().map(|s| format!("{m}:{s}")));
        }
    }
    parse_plan(&steps.join(";"), catalog).ok()
}

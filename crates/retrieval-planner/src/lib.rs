//! The retrieval planner: a plan for an intent nobody wrote a ground truth for, made by finding
//! the known intent nearest to it in meaning and adapting that intent's plan where the new text
//! clearly says otherwise. It reads far less than the catalog planner
//! (`skillchain-catalog-planner`) and trusts the example's structure — order of work, logistics,
//! objects — wherever the text does not contradict it, so the two methods fail differently and a
//! vote between them means something.
//!
//! # Nearest
//! Each text becomes a set of terms: its words (runs of letters and digits, lower case, stemmed
//! by the catalog planner's `stem`), without stop words (articles, pronouns, prepositions,
//! auxiliaries; words of order such as "first" and "before" are kept), and a word that names a
//! work skill of the catalog is that skill, so "weld" and "glue" are one term: the skill's name or
//! a one-word phrase of it, or the last word of a longer phrase whose other words come before it
//! ("check the weight"; not "saw it to length"); a word two skills share names neither. The
//! similarity is the TF-IDF cosine over the examples (binary term frequency, smooth idf
//! `log2((n + 1) / (df + 1)) + 1`, a word no example has weighed as one a single example has, a
//! skill three times a word), computed in integers (`similarity.rs`). Examples are tried from the
//! most alike down to [`MIN_SIMILARITY`] (among equals, the intent first in byte order), and the
//! first whose plan the rules below adapt gives the plan; when none does, the refusal is the most
//! alike one's.
//!
//! # Adaptations
//! The example's plan is read as: leading *fetches* (its first four steps when they move, pick
//! up, move again with the same skill and put down, by the conditions' effects, and each repeat
//! of them), then *work* steps (no effects), each with the logistics before it, then what follows
//! the last work. Then, in this order:
//! - **Work**: when the intent names work at all, each work step of the example whose skill the
//!   intent does not name takes, in plan order, the next skill the intent names that the example
//!   lacks (in text order), or is dropped when none is left; a named skill left over has no place
//!   in the example and refuses ([`Refusal::UnplacedWork`]). The order of the work is the
//!   example's. A work word right after a negation ("don't cut it") names nothing. An intent
//!   that names no work keeps the example's.
//! - **Objects**: a number word of the intent ("these three tiles"; see `text.rs`) sets the
//!   number of fetches; without one, an example whose own count came from a number word gets
//!   one fetch, any other keeps its count.
//! - **Delivery**: when the intent names work, a carrying verb after its last work word asks for
//!   a delivery: the plan ends with the example's own ending if it had one, else a *transfer*
//!   (the fetch without its first move); without such a verb it ends at its last work step.
//! - **Logistics**: before each work step the shortest of nothing, a transfer, a fetch, or the
//!   example's own logistics there that the conditions allow (`Conditions::check_prefix`).
//!
//! # Invariants
//! - Every plan it returns is valid for the catalog (`parse_plan`) and feasible under the
//!   conditions (`Conditions::check`); otherwise it refuses with the reason ([`Refusal`]).
//! - It refuses rather than guesses: no example near enough, work the example has no place for,
//!   nothing left to do.
//! - Every change to the example's work, objects and delivery is one of the rules above and is
//!   listed ([`Retrieved::adaptations`]); the logistics between follow from them.
//! - Same intent, examples (in any order), catalog and conditions ⇒ same answer: no floats, no
//!   randomness, ties by byte order (of the intent, then of the plan). No input makes it panic; an intent of more than
//!   [`MAX_WORDS`] words is refused.

mod similarity;
mod text;

use similarity::Index;
use skillchain_plan::{
    parse_plan, Catalog, Conditions, Effect, Hundredths, Infeasible, Plan, PlanError, Step,
};
use std::collections::VecDeque;
use std::fmt;
pub use text::MAX_WORDS;
use text::{Word, WorkWords};
use thiserror::Error;

/// The least cosine between the intent and its nearest example for the example to be adapted.
/// Measured on `benchmarks/intents/tuning.csv` with SkillChain-RTD's 30 tasks as the examples.
pub const MIN_SIMILARITY: Hundredths = Hundredths(50);

/// A known intent and its plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Example {
    pub intent: String,
    pub plan: Plan,
}

/// The plan for an intent, the example it was adapted from and how.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Retrieved {
    pub plan: Plan,
    /// The nearest example's intent.
    pub nearest: String,
    /// The cosine between the intent and the nearest example, rounded down.
    pub similarity: Hundredths,
    /// What was changed in the example's plan, in the order of the rules.
    pub adaptations: Vec<Adaptation>,
}

/// One change to the example's plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Adaptation {
    /// A work step the intent does not name, in place of one it names.
    Replaced { from: Step, to: Step },
    /// A work step the intent does not name, with nothing to take its place.
    Dropped(Step),
    /// The number of objects fetched.
    Objects { from: usize, to: usize },
    /// A delivery added at the end (the intent asks for one) or removed (it asks for none).
    Delivery { asked: bool },
}

impl fmt::Display for Adaptation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Adaptation::Replaced { from, to } => write!(f, "{to} in place of {from}"),
            Adaptation::Dropped(step) => write!(f, "{step} dropped"),
            Adaptation::Objects { from, to } => write!(f, "{to} objects instead of {from}"),
            Adaptation::Delivery { asked: true } => f.write_str("a delivery added"),
            Adaptation::Delivery { asked: false } => f.write_str("the delivery dropped"),
        }
    }
}

/// Why the retrieval planner gives no plan.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Refusal {
    #[error("the retrieval planner knows no examples to adapt")]
    NoExamples,
    #[error("the intent has more than {MAX_WORDS} words, more than the retrieval planner reads")]
    TooLong,
    #[error("no known intent is near enough to {intent:?}: the nearest, {nearest:?}, is {similarity} alike, less than the {MIN_SIMILARITY} the retrieval planner adapts")]
    NotNear {
        intent: String,
        nearest: String,
        similarity: Hundredths,
    },
    #[error("the intent asks for {skills}, which the plan of the nearest known intent, {nearest:?}, has no step to put in place of")]
    UnplacedWork { nearest: String, skills: String },
    #[error(
        "the plan of the nearest known intent, {nearest:?}, has nothing left to do once adapted"
    )]
    Nothing { nearest: String },
    #[error("the intent asks for a delivery, and the plan of the nearest known intent, {nearest:?}, shows no way to carry the object")]
    NoTransfer { nearest: String },
    #[error("the plan adapted from {nearest:?} is not valid for the catalog: {reason}")]
    Invalid { nearest: String, reason: PlanError },
    #[error("the plan adapted from {nearest:?} is not feasible: {reason}")]
    Infeasible {
        nearest: String,
        reason: Box<Infeasible>,
    },
}

fn effects<'c>(conditions: &'c Conditions, step: &Step) -> &'c [Effect] {
    conditions
        .skills
        .get(&step.to_string())
        .map_or(&[], |c| c.effects.as_slice())
}

/// An example's plan, read as fetches, work and what follows.
struct Shape {
    /// Move, pick up, move, put down: the example's way of bringing an object.
    fetch: Option<Vec<Step>>,
    objects: usize,
    /// Each work step with the logistics before it.
    work: Vec<(Vec<Step>, Step)>,
    ending: Vec<Step>,
}

impl Shape {
    fn of(plan: &Plan, conditions: &Conditions) -> Shape {
        let steps = plan.steps();
        let has = |s: &Step, e: Effect| effects(conditions, s).contains(&e);
        let fetch = (steps.len() >= 4
            && steps[0] == steps[2]
            && has(&steps[0], Effect::Moves)
            && has(&steps[1], Effect::PicksUp)
            && has(&steps[3], Effect::PutsDown))
        .then(|| steps[..4].to_vec());
        let objects = fetch.as_ref().map_or(0, |f| {
            steps
                .chunks(4)
                .take_while(|chunk| *chunk == f.as_slice())
                .count()
        });
        let mut work = Vec::new();
        let mut logistics = Vec::new();
        for step in &steps[objects * 4..] {
            if effects(conditions, step).is_empty() {
                work.push((std::mem::take(&mut logistics), step.clone()));
            } else {
                logistics.push(step.clone());
            }
        }
        Shape {
            fetch,
            objects,
            work,
            ending: logistics,
        }
    }

    fn transfer(&self) -> Option<&[Step]> {
        self.fetch.as_deref().map(|f| &f[1..])
    }
}

/// The plan the retrieval planner gives `intent` from `examples` (see the module documentation),
/// or why none.
pub fn plan_intent(
    intent: &str,
    examples: &[Example],
    catalog: &Catalog,
    conditions: &Conditions,
) -> Result<Retrieved, Refusal> {
    let words = text::words(intent, MAX_WORDS).ok_or(Refusal::TooLong)?;
    let mut examples: Vec<&Example> = examples.iter().collect();
    examples.sort_by_cached_key(|e| (e.intent.clone(), e.plan.to_text()));
    let work_words = WorkWords::new(catalog, conditions);
    let example_words: Vec<Vec<Word>> = examples
        .iter()
        .map(|e| {
            let mut words = text::words(&e.intent, usize::MAX).unwrap_or_default();
            words.truncate(MAX_WORDS);
            words
        })
        .collect();
    let index = Index::new(example_words.iter().map(|w| work_words.terms(w)).collect());
    let ranked = index.ranked(&work_words.terms(&words));
    let &(nearest, cosine) = ranked.first().ok_or(Refusal::NoExamples)?;
    if !cosine.at_least(MIN_SIMILARITY) {
        return Err(Refusal::NotNear {
            intent: intent.trim().chars().take(80).collect(),
            nearest: examples[nearest].intent.trim().to_string(),
            similarity: cosine.hundredths(),
        });
    }
    let reading = Reading {
        named: work_words.named(&words),
        words,
    };
    let mut first_refusal = None;
    for &(i, cosine) in ranked
        .iter()
        .take_while(|(_, c)| c.at_least(MIN_SIMILARITY))
    {
        let example = Reading {
            named: work_words.named(&example_words[i]),
            words: example_words[i].clone(),
        };
        match adapt(&reading, examples[i], &example, catalog, conditions) {
            Ok((plan, adaptations)) => {
                return Ok(Retrieved {
                    plan,
                    nearest: examples[i].intent.trim().to_string(),
                    similarity: cosine.hundredths(),
                    adaptations,
                })
            }
            Err(refusal) => {
                first_refusal.get_or_insert(refusal);
            }
        }
    }
    Err(first_refusal.unwrap_or(Refusal::NoExamples))
}

/// A text's words and the work they name.
struct Reading {
    words: Vec<Word>,
    named: Vec<(usize, Step)>,
}

/// `example`'s plan adapted to the intent read as `intent` (the module documentation's rules),
/// with what was changed.
fn adapt(
    intent: &Reading,
    example: &Example,
    example_reading: &Reading,
    catalog: &Catalog,
    conditions: &Conditions,
) -> Result<(Plan, Vec<Adaptation>), Refusal> {
    let name = || example.intent.trim().to_string();
    let shape = Shape::of(&example.plan, conditions);
    let mut adaptations = Vec::new();

    let work = adapt_work(&shape, &intent.named, &mut adaptations).map_err(|skills| {
        Refusal::UnplacedWork {
            nearest: name(),
            skills,
        }
    })?;

    let mut objects = shape.objects;
    if shape.fetch.is_some() {
        objects = match (
            text::objects(&intent.words, &intent.named),
            text::objects(&example_reading.words, &example_reading.named),
        ) {
            (Some(count), _) => count,
            (None, Some(_)) => 1,
            (None, None) => shape.objects,
        };
        if objects != shape.objects {
            adaptations.push(Adaptation::Objects {
                from: shape.objects,
                to: objects,
            });
        }
    }

    let ending = match text::delivery(&intent.words, &intent.named) {
        None => shape.ending.clone(),
        Some(false) => {
            if !shape.ending.is_empty() {
                adaptations.push(Adaptation::Delivery { asked: false });
            }
            Vec::new()
        }
        Some(true) if !shape.ending.is_empty() => shape.ending.clone(),
        Some(true) => {
            let transfer = shape
                .transfer()
                .ok_or_else(|| Refusal::NoTransfer { nearest: name() })?;
            adaptations.push(Adaptation::Delivery { asked: true });
            transfer.to_vec()
        }
    };

    let mut steps: Vec<Step> = Vec::new();
    for _ in 0..objects {
        steps.extend(shape.fetch.iter().flatten().cloned());
    }
    for (own, step) in work {
        let allowed = |between: &[Step]| {
            let mut next = steps.clone();
            next.extend_from_slice(between);
            next.push(step.clone());
            conditions.check_prefix(&next)
        };
        let between: &[Step] = match allowed(&[]) {
            Ok(()) => &[],
            Err(reason) => {
                let mut choices: Vec<&[Step]> = Vec::new();
                choices.extend(shape.transfer());
                choices.extend(shape.fetch.as_deref());
                choices.push(own);
                match choices.into_iter().find(|between| allowed(between).is_ok()) {
                    Some(between) => between,
                    None => {
                        return Err(Refusal::Infeasible {
                            nearest: name(),
                            reason: Box::new(reason),
                        })
                    }
                }
            }
        };
        steps.extend_from_slice(between);
        steps.push(step.clone());
    }
    steps.extend(ending);
    if steps.is_empty() {
        return Err(Refusal::Nothing { nearest: name() });
    }
    let text: Vec<String> = steps.iter().map(Step::to_string).collect();
    let plan = parse_plan(&text.join(";"), catalog).map_err(|reason| Refusal::Invalid {
        nearest: name(),
        reason,
    })?;
    conditions
        .check(&plan)
        .map_err(|reason| Refusal::Infeasible {
            nearest: name(),
            reason: Box::new(reason),
        })?;
    Ok((plan, adaptations))
}

/// The example's work steps with the rule for work applied (module documentation), each with
/// its own logistics; or the skills left over, joined for the refusal.
fn adapt_work<'s>(
    shape: &'s Shape,
    named: &[(usize, Step)],
    adaptations: &mut Vec<Adaptation>,
) -> Result<Vec<(&'s [Step], Step)>, String> {
    if named.is_empty() {
        return Ok(shape
            .work
            .iter()
            .map(|(own, step)| (own.as_slice(), step.clone()))
            .collect());
    }
    let names = |step: &Step| named.iter().any(|(_, s)| s == step);
    let mut missing: VecDeque<Step> = VecDeque::new();
    for (_, step) in named {
        if !shape.work.iter().any(|(_, s)| s == step) && !missing.contains(step) {
            missing.push_back(step.clone());
        }
    }
    let mut work = Vec::new();
    for (own, step) in &shape.work {
        if names(step) {
            work.push((own.as_slice(), step.clone()));
        } else if let Some(to) = missing.pop_front() {
            adaptations.push(Adaptation::Replaced {
                from: step.clone(),
                to: to.clone(),
            });
            work.push((own.as_slice(), to));
        } else {
            adaptations.push(Adaptation::Dropped(step.clone()));
        }
    }
    if missing.is_empty() {
        Ok(work)
    } else {
        Err(missing
            .iter()
            .map(Step::to_string)
            .collect::<Vec<_>>()
            .join(", "))
    }
}

#[cfg(test)]
mod tests;

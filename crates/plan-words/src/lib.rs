//! A plan said in words, for the people who submit intents and watch them run: the paper's
//! `Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph`
//! is "Atlas brings the object to Vulcan; Vulcan cuts it; Atlas carries it to Iris; Iris
//! photographs it". The CLI's `intent show`, the console's intent page and the demo's summary
//! show it beside the plan.
//!
//! # How a plan is said
//! The catalog's conditions say which skills move, pick up and put down ([`Conditions`]'
//! `effects`): one robot's run of such steps is one clause, a move to the robot whose work comes
//! next ("brings it to Vulcan" after going to the object, "carries it to Iris" from where it
//! lies, "carries it away" when no work follows). Every other step is a clause of its own, its
//! robot and the verb its skill's name starts with, in the third person ("Vulcan cuts it",
//! "Iris scans its QR"); "it" only when its conditions require the object at hand, and a name
//! that starts with no verb as it is ("Iris performs QualityCheck on it"). The objects are
//! counted as the paper's conventions make plans (two fetches before the first work: two
//! objects, "the first object", "the second object", then "them"), and may be given names.
//!
//! # Invariants
//! - Pure and deterministic: the same plan, catalog, conditions and names give the same text.
//! - [`plan_in_words`] never fails and never panics, whatever the steps: a robot or skill the
//!   catalog lacks, or a catalog without conditions, is said by its name, one clause per step
//!   ([`plan_text_in_words`] fails only on a text that is no list of `Robot:Skill` steps).
//! - Says nothing the plan, catalog and conditions do not: no place, object or purpose that none
//!   of them names. One clause per work step, and the robots' names in the plan's order.
//! - Not consensus logic: nothing a peer computes depends on it, so its wording may change
//!   (what peers must compute alike is `skillchain-plan`'s).

mod names;
mod objects;
mod pieces;

use names::Action;
use objects::Objects;
use pieces::{Leg, Piece};
use skillchain_plan::{Catalog, Conditions, Step};
use thiserror::Error;

/// Why a plan's text cannot be said.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum WordsError {
    #[error("step {position} {text:?} of the plan is not of the form Robot:Skill")]
    NotAStep { position: usize, text: String },
}

/// `steps` in words (see the crate documentation): clauses joined by "; ", no final full stop.
/// `names` name the objects the plan fetches, in order ("the casing"); the rest are "the object",
/// or "the first object", "the second object"… when it fetches several.
pub fn plan_in_words(
    steps: &[Step],
    catalog: &Catalog,
    conditions: &Conditions,
    names: &[&str],
) -> String {
    if steps.is_empty() {
        return "no steps".to_string();
    }
    let steps: Vec<Step> = steps.iter().map(|s| spelled(s, catalog)).collect();
    let pieces = pieces::pieces(&steps, conditions);
    let fetches = fetches(&pieces);
    let mut objects = Objects::new(fetches.iter().filter(|f| **f).count(), names);
    let clauses: Vec<String> = pieces
        .iter()
        .enumerate()
        .map(|(i, piece)| match piece {
            Piece::Work { step, on_object } => work_clause(step, *on_object, catalog, &mut objects),
            Piece::Leg(leg) => {
                let to = destination(&pieces[i + 1..], &leg.robot);
                leg_clause(leg, to, fetches[i], &mut objects)
            }
        })
        .collect();
    clauses.join("; ")
}

/// A plan's text (`Robot:Skill` steps joined by `;`, as the ledger keeps it) in words, as
/// [`plan_in_words`] says it.
pub fn plan_text_in_words(
    text: &str,
    catalog: &Catalog,
    conditions: &Conditions,
    names: &[&str],
) -> Result<String, WordsError> {
    let steps = text
        .split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .enumerate()
        .map(|(i, step)| match step.split_once(':') {
            Some((robot, skill)) if !robot.trim().is_empty() && !skill.trim().is_empty() => {
                Ok(Step::new(robot.trim(), skill.trim()))
            }
            _ => Err(WordsError::NotAStep {
                position: i + 1,
                text: step.to_string(),
            }),
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(plan_in_words(&steps, catalog, conditions, names))
}

/// `step` in the catalog's spelling; as given where the catalog lacks it.
fn spelled(step: &Step, catalog: &Catalog) -> Step {
    match catalog.robot(&step.robot) {
        Some(robot) => Step::new(
            robot.name.clone(),
            robot
                .skill(&step.skill)
                .map_or_else(|| step.skill.clone(), |s| s.name.clone()),
        ),
        None => step.clone(),
    }
}

/// Which legs fetch an object of their own: before the first work, each pick-up the robot moved
/// to, and the first pick-up in any case (see `objects`).
fn fetches(pieces: &[Piece]) -> Vec<bool> {
    let mut worked = false;
    let mut picked = false;
    pieces
        .iter()
        .map(|piece| match piece {
            Piece::Work { .. } => {
                worked = true;
                false
            }
            Piece::Leg(leg) => {
                let fetch = !worked && leg.picks_up && (leg.moves_to_pick || !picked);
                picked |= fetch;
                fetch
            }
        })
        .collect()
}

/// Where a leg of `carrier` that puts the object down leaves it, from the pieces `after` it: at
/// the robot of the next work on the object, unless a pick-up from where it lies comes first (it
/// then goes on from there) or that work is the carrier's own.
fn destination<'p>(after: &'p [Piece], carrier: &str) -> Option<&'p str> {
    for piece in after {
        match piece {
            Piece::Work {
                step,
                on_object: true,
            } => return (step.robot != carrier).then_some(step.robot.as_str()),
            Piece::Leg(leg) if leg.picks_up && !leg.moves_to_pick => return None,
            _ => {}
        }
    }
    None
}

/// One leg as a clause; `fetch`: it fetches an object not mentioned yet.
fn leg_clause(leg: &Leg, to: Option<&str>, fetch: bool, objects: &mut Objects) -> String {
    let robot = &leg.robot;
    if !leg.picks_up && !leg.puts_down {
        return format!("{robot} moves");
    }
    let noun = if fetch {
        objects.introduce()
    } else {
        objects.mention()
    };
    let (object, again) = (&noun.text, noun.pronoun());
    match (leg.picks_up, leg.puts_down) {
        (true, true) if leg.moves_on => match (to, leg.moves_to_pick) {
            (Some(to), true) => format!("{robot} brings {object} to {to}"),
            (Some(to), false) => format!("{robot} carries {object} to {to}"),
            (None, true) => format!("{robot} fetches {object} and delivers {again}"),
            (None, false) => format!("{robot} carries {object} away"),
        },
        (true, true) if leg.moves_to_pick => {
            format!("{robot} fetches {object} and puts {again} down")
        }
        (true, true) => format!("{robot} picks up {object} and puts {again} down"),
        (true, false) => {
            let takes = if leg.moves_to_pick {
                "fetches"
            } else {
                "picks up"
            };
            if leg.moves_on {
                format!("{robot} {takes} {object} and moves with {again}")
            } else {
                format!("{robot} {takes} {object}")
            }
        }
        // It puts down what it held before the leg.
        (false, _) => match (leg.moves(), to) {
            (true, Some(to)) => format!("{robot} carries {object} to {to}"),
            (true, None) => format!("{robot} carries {object} away"),
            (false, _) => format!("{robot} puts {object} down"),
        },
    }
}

/// One work step as a clause: "Vulcan cuts it", "Iris scans its QR", "Drone flies".
fn work_clause(step: &Step, on_object: bool, catalog: &Catalog, objects: &mut Objects) -> String {
    let phrases = catalog
        .robot(&step.robot)
        .and_then(|r| r.skill(&step.skill))
        .map_or(&[][..], |s| &s.phrases);
    let robot = &step.robot;
    // Work is done on every object fetched so far: several are "them" from here on.
    objects.worked_on();
    match (names::action(&step.skill, phrases), on_object) {
        (Action::Verb { verb, rest }, false) if rest.is_empty() => format!("{robot} {verb}"),
        (Action::Verb { verb, rest }, false) => format!("{robot} {verb} {rest}"),
        (Action::Verb { verb, rest }, true) => {
            let object = objects.mention();
            if rest.is_empty() {
                format!("{robot} {verb} {}", object.text)
            } else {
                format!("{robot} {verb} {}", object.possessive(&rest))
            }
        }
        (Action::Name(name), false) => format!("{robot} performs {name}"),
        (Action::Name(name), true) => {
            format!("{robot} performs {name} on {}", objects.mention().text)
        }
    }
}

#[cfg(test)]
mod tests;

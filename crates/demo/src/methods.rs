//! How often the stand-ins' planning methods disagreed, from each request's report: the plans
//! the contract parsed from every provider's answer, grouped by the method of the stand-in that
//! gave it (`method=` of its persona). A method's answer to an intent is the one most of its
//! stand-ins gave ("no plan" counts as an answer; among equally common ones the first in byte
//! order), so one stand-in's seeded mistake or the adversary's rewrite does not make a
//! disagreement unless it outvotes its own method. Only intents the stand-ins planned
//! themselves count: for one of the tasks file every stand-in starts from its ground truth, and
//! no method is asked.

use skillchain_api::report::{Selection, VerifiedRound};
use skillchain_sim::PlanningMethod;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// What the consensus committed for an intent the methods disagreed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Chosen {
    /// The answer of this method.
    Method(PlanningMethod),
    /// A plan neither method's answer is (a stand-in's mistake, the adversary's rewrite).
    Other,
    /// No plan: no answer was valid and feasible.
    Nothing,
}

/// One intent the methods disagreed on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Disagreement {
    /// Its place in the run, from 1.
    pub number: usize,
    pub intent: String,
    /// Each method's answer (`None`: no plan).
    pub answers: BTreeMap<PlanningMethod, Option<String>>,
    pub chosen: Chosen,
}

/// The methods' agreement over a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tally {
    /// Each method and its stand-ins.
    pub methods: BTreeMap<PlanningMethod, Vec<String>>,
    /// How many intents the stand-ins planned themselves (and have a report).
    pub planned: usize,
    pub disagreements: Vec<Disagreement>,
}

/// The most common of `answers`; among equals the first in byte order (no plan before any).
fn most_common(answers: &[Option<String>]) -> Option<String> {
    let mut counts: BTreeMap<&Option<String>, usize> = BTreeMap::new();
    for answer in answers {
        *counts.entry(answer).or_default() += 1;
    }
    let most = counts.values().copied().max().unwrap_or(0);
    counts
        .into_iter()
        .find(|(_, n)| *n == most)
        .and_then(|(answer, _)| answer.clone())
}

impl Tally {
    /// Counts over `rounds` (each intent's number, text and the contract's round), the stand-ins'
    /// methods being `methods` (provider name → method). `None` unless the stand-ins use at
    /// least two methods.
    pub fn of<'r>(
        methods: &BTreeMap<String, PlanningMethod>,
        rounds: impl IntoIterator<Item = (usize, &'r str, &'r VerifiedRound)>,
    ) -> Option<Tally> {
        let mut by_method: BTreeMap<PlanningMethod, Vec<String>> = BTreeMap::new();
        for (provider, method) in methods {
            by_method.entry(*method).or_default().push(provider.clone());
        }
        if by_method.len() < 2 {
            return None;
        }
        let mut tally = Tally {
            methods: by_method,
            planned: 0,
            disagreements: Vec::new(),
        };
        for (number, intent, round) in rounds {
            tally.planned += 1;
            let answers: BTreeMap<PlanningMethod, Option<String>> = tally
                .methods
                .iter()
                .map(|(method, providers)| {
                    let plans: Vec<Option<String>> = round
                        .scores
                        .iter()
                        .filter(|s| providers.contains(&s.provider))
                        .map(|s| s.plan.clone())
                        .collect();
                    (*method, most_common(&plans))
                })
                .collect();
            let first = answers.values().next();
            if answers.values().all(|a| Some(a) == first) {
                continue;
            }
            let chosen = match &round.selection {
                Selection::NoValidPlan => Chosen::Nothing,
                Selection::Winner { plan, .. } => answers
                    .iter()
                    .find(|(_, answer)| answer.as_deref() == Some(plan.as_str()))
                    .map_or(Chosen::Other, |(method, _)| Chosen::Method(*method)),
            };
            tally.disagreements.push(Disagreement {
                number,
                intent: intent.to_string(),
                answers,
                chosen,
            });
        }
        Some(tally)
    }

    /// One paragraph: the methods, how often they disagreed and what the consensus chose.
    pub fn summary(&self) -> String {
        let methods: Vec<String> = self
            .methods
            .iter()
            .map(|(method, providers)| format!("{method}: {}", providers.join(", ")))
            .collect();
        let mut text = format!(
            "The stand-ins plan text they do not know with {} methods ({}).",
            self.methods.len(),
            methods.join("; ")
        );
        if self.planned == 0 {
            text += " Every intent was one of the tasks file, whose ground truth they start from, so no method was asked (give --intent TEXT to see them vote).";
            return text;
        }
        let names: Vec<&str> = self.methods.keys().map(|m| m.name()).collect();
        let _ = write!(
            text,
            " They disagreed on {} of the {} intents they planned themselves ({})",
            self.disagreements.len(),
            self.planned,
            names.join(" vs ")
        );
        if self.disagreements.is_empty() {
            text.push('.');
            return text;
        }
        let mut chosen: BTreeMap<Chosen, usize> = BTreeMap::new();
        for d in &self.disagreements {
            *chosen.entry(d.chosen).or_default() += 1;
        }
        let parts: Vec<String> = chosen
            .iter()
            .map(|(c, n)| match c {
                Chosen::Method(method) => format!("the {method} plan {n}×"),
                Chosen::Other => format!("another plan {n}×"),
                Chosen::Nothing => format!("no plan {n}×"),
            })
            .collect();
        let _ = write!(text, "; the consensus chose {}.", parts.join(", "));
        text
    }

    /// Each disagreement as a Markdown list item: the intent, each method's answer, the choice.
    pub fn details(&self) -> String {
        let mut out = String::new();
        for d in &self.disagreements {
            let answers: Vec<String> = d
                .answers
                .iter()
                .map(|(method, answer)| {
                    format!("{method} `{}`", answer.as_deref().unwrap_or("no plan"))
                })
                .collect();
            let chosen = match d.chosen {
                Chosen::Method(method) => format!("the {method} plan"),
                Chosen::Other => "another plan".into(),
                Chosen::Nothing => "no plan".into(),
            };
            let _ = writeln!(
                out,
                "- #{} {:?}: {}; chosen: {chosen}",
                d.number,
                d.intent,
                answers.join(", ")
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_api::report::Score;
    use skillchain_plan::{Hundredths, Reputation};

    fn round(plans: &[(&str, Option<&str>)], winner: Option<&str>) -> VerifiedRound {
        let score = |(provider, plan): &(&str, Option<&str>)| Score {
            provider: provider.to_string(),
            plan: plan.map(String::from),
            row_sum: Hundredths(0),
            reputation_before: Reputation::default(),
            weighted: 0.0,
            reputation_after: Reputation::default(),
            infeasible: None,
        };
        VerifiedRound {
            method: "lcs".into(),
            providers: plans.iter().map(|(p, _)| p.to_string()).collect(),
            matrix: Vec::new(),
            scores: plans.iter().map(score).collect(),
            initial_reputation: Hundredths(400),
            selection: match winner {
                Some(plan) => Selection::Winner {
                    index: 0,
                    provider: "a".into(),
                    plan: plan.into(),
                    reason: String::new(),
                },
                None => Selection::NoValidPlan,
            },
        }
    }

    fn methods() -> BTreeMap<String, PlanningMethod> {
        [
            ("a", PlanningMethod::Catalog),
            ("b", PlanningMethod::Catalog),
            ("evil", PlanningMethod::Catalog),
            ("r", PlanningMethod::Retrieval),
        ]
        .into_iter()
        .map(|(p, m)| (p.to_string(), m))
        .collect()
    }

    #[test]
    fn a_method_answers_what_most_of_its_stand_ins_answered_and_the_choice_is_named() {
        let rounds = [
            // All agree but the adversary: its method still answers "X".
            round(
                &[
                    ("a", Some("X")),
                    ("b", Some("X")),
                    ("evil", Some("X;P")),
                    ("r", Some("X")),
                ],
                Some("X"),
            ),
            // Retrieval differs; the consensus takes the catalog's.
            round(
                &[
                    ("a", Some("X")),
                    ("b", Some("X")),
                    ("evil", Some("X;P")),
                    ("r", Some("Y")),
                ],
                Some("X"),
            ),
            // The catalog planner refuses; the retrieval plan is the only one, and wins.
            round(
                &[("a", None), ("b", None), ("evil", None), ("r", Some("Y"))],
                Some("Y"),
            ),
            // The retrieval planner refuses, and a catalog stand-in's mistake wins.
            round(
                &[
                    ("a", Some("X")),
                    ("b", Some("X")),
                    ("evil", Some("Z")),
                    ("r", None),
                ],
                Some("Z"),
            ),
            round(
                &[
                    ("a", Some("X")),
                    ("b", Some("X")),
                    ("evil", Some("Z")),
                    ("r", None),
                ],
                None,
            ),
        ];
        let tally = Tally::of(
            &methods(),
            rounds
                .iter()
                .enumerate()
                .map(|(i, r)| (i + 1, "an intent", r)),
        )
        .unwrap();
        assert_eq!(tally.planned, 5);
        let chosen: Vec<(usize, Chosen)> = tally
            .disagreements
            .iter()
            .map(|d| (d.number, d.chosen))
            .collect();
        assert_eq!(
            chosen,
            [
                (2, Chosen::Method(PlanningMethod::Catalog)),
                (3, Chosen::Method(PlanningMethod::Retrieval)),
                (4, Chosen::Other),
                (5, Chosen::Nothing),
            ]
        );
        assert_eq!(
            tally.summary(),
            "The stand-ins plan text they do not know with 2 methods (catalog: a, b, evil; retrieval: r). They disagreed on 4 of the 5 intents they planned themselves (catalog vs retrieval); the consensus chose the catalog plan 1×, the retrieval plan 1×, another plan 1×, no plan 1×."
        );
        assert!(
            tally.details().contains(
                "- #3 \"an intent\": catalog `no plan`, retrieval `Y`; chosen: the retrieval plan"
            ),
            "{}",
            tally.details()
        );
    }

    #[test]
    fn one_method_gives_no_tally_and_known_intents_ask_no_method() {
        let one: BTreeMap<String, PlanningMethod> =
            [("a".to_string(), PlanningMethod::Catalog)].into();
        assert_eq!(Tally::of(&one, []), None);
        let none = Tally::of(&methods(), []).unwrap();
        assert!(
            none.summary().contains("no method was asked"),
            "{}",
            none.summary()
        );
        assert_eq!(none.details(), "");
    }
}

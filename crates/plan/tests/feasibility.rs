//! The paper's conditions against the benchmark's ground truths, and properties of the check.

use proptest::prelude::*;
use skillchain_plan::{
    aggregate, aggregate_feasible, parse_plan, steps_text, Answer, Catalog, Conditions, Lcs,
    Reputation, Step,
};

/// SkillChain-RTD's ground truths, wherever `skillchain_rtd` finds the benchmark.
fn ground_truths() -> Vec<String> {
    let path = skillchain_rtd::tasks_file().unwrap_or_else(|e| panic!("{e}"));
    let tasks = skillchain_rtd::read_tasks(&path).unwrap_or_else(|e| panic!("{e}"));
    tasks.into_iter().map(|t| t.ground_truth).collect()
}

#[test]
fn every_ground_truth_of_the_benchmark_is_feasible() {
    let (catalog, conditions) = (Catalog::skillchain_rtd(), Conditions::skillchain_rtd());
    let truths = ground_truths();
    assert_eq!(truths.len(), 30);
    for truth in truths {
        let plan = parse_plan(&truth, &catalog).unwrap();
        assert_eq!(conditions.check(&plan), Ok(()), "{truth}");
    }
}

fn step() -> impl Strategy<Value = Step> {
    prop::sample::select(Catalog::skillchain_rtd().steps())
}

proptest! {
    /// Dropping a declared condition never turns a feasible plan infeasible.
    #[test]
    fn weaker_conditions_never_reject_more(steps in prop::collection::vec(step(), 1..16), drop in 0usize..10) {
        let catalog = Catalog::skillchain_rtd();
        let full = Conditions::skillchain_rtd();
        let plan = parse_plan(&steps_text(&steps), &catalog).unwrap();
        let mut weaker = full.clone();
        match weaker.skills.values_mut().nth(drop) {
            Some(skill) => { skill.requires.pop(); }
            None => weaker.at_end.clear(),
        }
        if full.check(&plan).is_ok() {
            prop_assert!(weaker.check(&plan).is_ok());
        }
    }

    /// A violation names a step of the plan, and the plan up to that step's predecessor passes
    /// every step condition (only the end may fail before).
    #[test]
    fn the_violation_is_the_first_step_no_choice_survives(steps in prop::collection::vec(step(), 1..16)) {
        let catalog = Catalog::skillchain_rtd();
        let conditions = Conditions::skillchain_rtd();
        let plan = parse_plan(&steps_text(&steps), &catalog).unwrap();
        if let Err(e) = conditions.check(&plan) {
            let message = e.to_string();
            if let Some(position) = e.position {
                prop_assert_eq!(e.step.as_ref(), Some(&steps[position - 1]));
                prop_assert!(message.starts_with(&format!("step {position} {}", steps[position - 1])), "{}", message);
                let mut no_end = conditions.clone();
                no_end.at_end.clear();
                if position > 1 {
                    let before = parse_plan(&steps_text(&steps[..position - 1]), &catalog).unwrap();
                    prop_assert!(no_end.check(&before).is_ok());
                }
            }
        }
    }

    /// The winner of a checked round is always feasible; the check never changes a feasible
    /// winner, nor any score or reputation: it only replaces an infeasible winner.
    #[test]
    fn the_check_only_ever_replaces_an_infeasible_winner(plans in prop::collection::vec(prop::collection::vec(step(), 1..12), 1..6), reps in prop::collection::vec(0u64..400, 6)) {
        let catalog = Catalog::skillchain_rtd();
        let conditions = Conditions::skillchain_rtd();
        let answers: Vec<Answer> = plans.iter().enumerate().map(|(i, p)| Answer {
            provider: format!("p{i}"),
            plan: parse_plan(&steps_text(p), &catalog).ok(),
        }).collect();
        let reputations: Vec<Reputation> = reps[..answers.len()].iter().map(|&total| Reputation { total: skillchain_plan::Hundredths(total), rounds: 1 }).collect();
        let unchecked = aggregate(&answers, &reputations, &Lcs).unwrap();
        let checked = aggregate_feasible(&answers, &reputations, &Lcs, &conditions).unwrap();
        prop_assert_eq!(&checked.matrix, &unchecked.matrix);
        for (c, u) in checked.scores.iter().zip(&unchecked.scores) {
            prop_assert_eq!(c.reputation_after, u.reputation_after);
        }
        match (checked.winner(), unchecked.winner()) {
            (Some(c), Some(u)) => {
                prop_assert!(conditions.check(c.plan.as_ref().unwrap()).is_ok());
                if conditions.check(u.plan.as_ref().unwrap()).is_ok() {
                    prop_assert_eq!(&c.provider, &u.provider);
                } else {
                    prop_assert!(u.infeasible.is_none() && unchecked.scores.iter().all(|s| s.infeasible.is_none()));
                }
            }
            (None, _) => prop_assert!(answers.iter().all(|a| a.plan.as_ref().is_none_or(|p| conditions.check(p).is_err()))),
            (Some(_), None) => prop_assert!(false, "the check never adds a winner"),
        }
    }
}

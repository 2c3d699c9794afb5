//! The paper's conditions against the benchmark's ground truths, and properties of the check.

use proptest::prelude::*;
use skillchain_plan::{
    aggregate, parse_answer, parse_plan, Answer, Catalog, Conditions, Lcs, Reputation, Step,
};
use std::path::Path;

/// SkillChain-RTD's ground truths: `$SKILLCHAIN_RTD_TASKS`, or the shared copy beside the checkout.
fn ground_truths() -> Vec<String> {
    let path = std::env::var_os("SKILLCHAIN_RTD_TASKS").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/skillchain-rtd/tasks.csv"),
        Into::into,
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "SkillChain-RTD tasks at {}: {e}; set SKILLCHAIN_RTD_TASKS",
            path.display()
        )
    });
    // The decomposition is the last column and has no commas.
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.rsplit(',').next().unwrap().to_string())
        .collect()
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
    let all: Vec<Step> = Catalog::skillchain_rtd()
        .robot_types
        .iter()
        .flat_map(|r| {
            r.skills
                .iter()
                .map(move |s| Step::new(r.name.clone(), s.name.clone()))
        })
        .collect();
    prop::sample::select(all)
}

fn text(steps: &[Step]) -> String {
    steps
        .iter()
        .map(Step::to_string)
        .collect::<Vec<_>>()
        .join(";")
}

proptest! {
    /// Dropping a declared condition never turns a feasible plan infeasible.
    #[test]
    fn weaker_conditions_never_reject_more(steps in prop::collection::vec(step(), 1..16), drop in 0usize..10) {
        let catalog = Catalog::skillchain_rtd();
        let full = Conditions::skillchain_rtd();
        let plan = parse_plan(&text(&steps), &catalog).unwrap();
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
        let plan = parse_plan(&text(&steps), &catalog).unwrap();
        if let Err(e) = conditions.check(&plan) {
            let message = e.to_string();
            if let Some(position) = e.position {
                prop_assert_eq!(e.step.as_ref(), Some(&steps[position - 1]));
                prop_assert!(message.starts_with(&format!("step {position} {}", steps[position - 1])), "{}", message);
                let mut no_end = conditions.clone();
                no_end.at_end.clear();
                if position > 1 {
                    let before = parse_plan(&text(&steps[..position - 1]), &catalog).unwrap();
                    prop_assert!(no_end.check(&before).is_ok());
                }
            }
        }
    }

    /// With answers parsed by `parse_answer`, the winner of a round is always feasible.
    #[test]
    fn an_infeasible_answer_never_wins(plans in prop::collection::vec(prop::collection::vec(step(), 1..12), 1..6)) {
        let catalog = Catalog::skillchain_rtd();
        let conditions = Conditions::skillchain_rtd();
        let answers: Vec<Answer> = plans.iter().enumerate().map(|(i, p)| Answer {
            provider: format!("p{i}"),
            plan: parse_answer(&text(p), &catalog, &conditions).ok(),
        }).collect();
        let out = aggregate(&answers, &vec![Reputation::default(); answers.len()], &Lcs).unwrap();
        match out.winner() {
            Some(w) => prop_assert!(conditions.check(w.plan.as_ref().unwrap()).is_ok()),
            None => prop_assert!(answers.iter().all(|a| a.plan.is_none())),
        }
    }
}

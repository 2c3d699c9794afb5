//! The 30 intents of SkillChain-RTD's `tasks.csv` are still planned exactly as their ground
//! truths: a change made for other ways of writing must not cost one of them. The file is the
//! dataset's, outside this repository: `SKILLCHAIN_RTD_TASKS` names it, else
//! `/work/shared/skillchain-rtd/tasks.csv`; where neither exists the test says so and checks
//! nothing.

use skillchain_catalog_planner::plan_intent;
use skillchain_plan::{Catalog, Conditions};

mod common;
use common::fields;

#[test]
fn every_rtd_task_is_planned_as_its_ground_truth() {
    let path = std::env::var("SKILLCHAIN_RTD_TASKS")
        .unwrap_or_else(|_| "/work/shared/skillchain-rtd/tasks.csv".into());
    let Ok(text) = std::fs::read_to_string(&path) else {
        println!("{path} is not here: nothing checked");
        return;
    };
    let (catalog, conditions) = (Catalog::skillchain_rtd(), Conditions::skillchain_rtd());
    let rows: Vec<Vec<String>> = text.lines().skip(1).map(fields).collect();
    let misses: Vec<String> = rows
        .iter()
        .filter_map(|row| {
            let (task, truth) = (&row[1], &row[2]);
            let answer = plan_intent(task, &catalog, &conditions).map(|p| p.to_text());
            (answer.as_ref() != Ok(truth))
                .then(|| format!("{task:?}\n  want {truth}\n  got  {answer:?}"))
        })
        .collect();
    assert_eq!(rows.len(), 30, "{path} has 30 tasks");
    assert!(misses.is_empty(), "{}", misses.join("\n"));
}

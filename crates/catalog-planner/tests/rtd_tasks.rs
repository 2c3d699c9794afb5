//! The 30 intents of SkillChain-RTD's `tasks.csv` are still planned exactly as their ground
//! truths: a change made for other ways of writing must not cost one of them. The file is the
//! dataset's, outside this repository, found where every program finds it (`skillchain-rtd`:
//! `SKILLCHAIN_RTD_TASKS`, `../shared/skillchain-rtd/`, or the pinned download); without it the
//! test fails saying what to set or run.

use skillchain_catalog_planner::plan_intent;
use skillchain_plan::{Catalog, Conditions};

#[test]
fn every_rtd_task_is_planned_as_its_ground_truth() {
    let path = skillchain_rtd::tasks_file().unwrap_or_else(|e| panic!("{e}"));
    let tasks = skillchain_rtd::read_tasks(&path).unwrap_or_else(|e| panic!("{e}"));
    let (catalog, conditions) = (Catalog::skillchain_rtd(), Conditions::skillchain_rtd());
    let misses: Vec<String> = tasks
        .iter()
        .filter_map(|task| {
            let answer = plan_intent(&task.intent, &catalog, &conditions).map(|p| p.to_text());
            (answer.as_ref() != Ok(&task.ground_truth)).then(|| {
                format!(
                    "{:?}\n  want {}\n  got  {answer:?}",
                    task.intent, task.ground_truth
                )
            })
        })
        .collect();
    assert_eq!(tasks.len(), 30, "{} has 30 tasks", path.display());
    assert!(misses.is_empty(), "{}", misses.join("\n"));
}

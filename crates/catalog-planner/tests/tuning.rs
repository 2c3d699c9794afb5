//! The catalog planner on `benchmarks/intents/tuning.csv`, the set its author may tune on: a
//! table of right / wrong / no plan / refused, and the targets of issue #33 asserted (at least
//! 95 % right, no wrong plan, every `unsupported:VERB` row refused naming VERB).
//! (`styles.csv` and `unwritten.csv` are held out: this test never reads them.)

use skillchain_catalog_planner::{plan_intent, NoPlan};
use skillchain_plan::{Catalog, Conditions};
use std::path::Path;

mod common;
use common::fields;

#[test]
fn the_tuning_set_is_planned_right() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks/intents/tuning.csv");
    let text = std::fs::read_to_string(path).expect("tuning.csv exists");
    let (catalog, conditions) = (Catalog::skillchain_rtd(), Conditions::skillchain_rtd());
    let (mut right, mut wrong, mut no_plan, mut due, mut refused) = (0, 0, 0, 0, 0);
    let mut misses = Vec::new();
    let rows: Vec<Vec<String>> = text.lines().skip(1).map(fields).collect();
    for row in &rows {
        let (task, truth) = (&row[1], &row[2]);
        let answer = plan_intent(task, &catalog, &conditions);
        let ok = match (&answer, truth.strip_prefix("unsupported:")) {
            (Err(NoPlan::Unsupported { words, .. }), Some(verb)) => words.contains(verb),
            (_, Some(_)) => false,
            (Err(_), None) => truth == "none",
            (Ok(plan), None) => plan.to_text() == *truth,
        };
        if truth == "none" || truth.starts_with("unsupported:") {
            due += 1;
            refused += usize::from(ok);
        }
        match (ok, &answer) {
            (true, _) => right += 1,
            (false, Ok(p)) => {
                wrong += 1;
                misses.push(format!("WRONG {task:?}\n  want {truth}\n  got  {p}"));
            }
            (false, Err(e)) => {
                no_plan += 1;
                misses.push(format!("NO PLAN {task:?}\n  want {truth}\n  got  {e}"));
            }
        }
    }
    println!("| rows | right | wrong | no plan | refused (of due) |\n|---:|---:|---:|---:|---:|");
    println!(
        "| {} | {right} | {wrong} | {no_plan} | {refused} of {due} |",
        rows.len()
    );
    for m in &misses {
        println!("{m}");
    }
    assert_eq!(wrong, 0, "wrong plans");
    assert_eq!(refused, due, "refusals due");
    assert!(
        right * 100 >= rows.len() * 95,
        "{right} of {} right",
        rows.len()
    );
}

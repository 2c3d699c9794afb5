//! The hand-written intent sets of `benchmarks/intents/` are usable ground truth: every row is
//! `ID,Task,Decomposition`, and every decomposition is `none` or a plan of the paper's catalog that
//! its conditions allow (`styles.csv`, `held-out-2.csv` and `held-out-3.csv` also have
//! `unsupported:VERB`: refused, naming the verb).

use skillchain_plan::{parse_answer, Catalog, Conditions};
use std::path::Path;

fn rows(file: &str) -> Vec<(String, String)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../benchmarks/intents")
        .join(file);
    let mut reader = csv::Reader::from_path(&path).expect("the intent set exists");
    assert_eq!(
        reader.headers().unwrap().iter().collect::<Vec<_>>(),
        ["ID", "Task", "Decomposition"],
        "{file}"
    );
    reader
        .records()
        .map(|r| {
            let r = r.expect("a well-formed row");
            (r[1].to_string(), r[2].to_string())
        })
        .collect()
}

fn assert_feasible_or_none(file: &str, at_least: usize) {
    let (catalog, conditions) = (Catalog::skillchain_rtd(), Conditions::skillchain_rtd());
    let rows = rows(file);
    assert!(rows.len() >= at_least, "{file} has {} rows", rows.len());
    for (task, truth) in &rows {
        if truth == "none" {
            continue;
        }
        if let Some(verb) = truth.strip_prefix("unsupported:") {
            assert!(
                task.contains(verb),
                "{file}: {task:?} does not say {verb:?}"
            );
            continue;
        }
        if let Err(e) = parse_answer(truth, &catalog, &conditions) {
            panic!("{file}: {task:?}: {e}");
        }
    }
}

#[test]
fn every_ground_truth_of_the_evaluation_set_is_feasible() {
    assert_feasible_or_none("unwritten.csv", 45);
}

#[test]
fn every_ground_truth_of_the_tuning_set_is_feasible() {
    assert_feasible_or_none("tuning.csv", 10);
}

#[test]
fn every_ground_truth_of_the_styles_set_is_feasible() {
    assert_feasible_or_none("styles.csv", 80);
}

#[test]
fn every_ground_truth_of_the_second_held_out_set_is_feasible() {
    assert_feasible_or_none("held-out-2.csv", 90);
}

#[test]
fn every_ground_truth_of_the_third_held_out_set_is_feasible() {
    assert_feasible_or_none("held-out-3.csv", 100);
}

#[test]
fn the_sets_share_no_intent() {
    let sets = [
        "unwritten.csv",
        "tuning.csv",
        "styles.csv",
        "held-out-2.csv",
        "held-out-3.csv",
    ]
    .map(rows);
    for (i, set) in sets.iter().enumerate() {
        for other in &sets[i + 1..] {
            for (task, _) in set {
                assert!(
                    other.iter().all(|(t, _)| t != task),
                    "{task:?} is in two sets"
                );
            }
        }
    }
}

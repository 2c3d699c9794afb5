//! `catalog-planner score-live INTENTS_CSV REQUESTS_CSV`: a live demo's `requests.csv` scored
//! against an intents file's ground truths. Right: the committed plan is the ground truth, or
//! the request FAILED where the truth is `none`; wrong: another plan; FAILED: no plan where one
//! exists. Prints the count table, then every miss.

use crate::read_set;
use std::collections::HashMap;
use std::path::Path;

pub fn run(intents: &Path, requests: &Path) -> Result<(), String> {
    let truths: HashMap<String, Option<String>> = read_set(intents)?
        .into_iter()
        .map(|row| (row.task, row.truth))
        .collect();
    let mut reader = csv::Reader::from_path(requests)
        .map_err(|e| format!("cannot read {}: {e}", requests.display()))?;
    let (mut right, mut wrong, mut failed) = (0, 0, 0);
    let mut misses = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| format!("{}:{}: {e}", requests.display(), i + 2))?;
        let field = |n: usize| record.get(n).unwrap_or_default().trim();
        let (intent, status, plan) = (field(0), field(3), field(4));
        let truth = truths.get(intent).ok_or_else(|| {
            format!(
                "{}:{}: the intent {intent:?} is not in {}",
                requests.display(),
                i + 2,
                intents.display()
            )
        })?;
        let verdict = match (truth, status) {
            (None, "FAILED") => "right",
            (None, _) => "wrong",
            (Some(_), "FAILED") => "FAILED",
            (Some(t), _) if t == plan => "right",
            (Some(_), _) => "wrong",
        };
        match verdict {
            "right" => right += 1,
            "wrong" => wrong += 1,
            _ => failed += 1,
        }
        if verdict != "right" {
            let truth = truth.as_deref().unwrap_or("none");
            misses.push(format!("| {intent} | {verdict} | `{plan}` | `{truth}` |"));
        }
    }
    println!("| intents | right | wrong | FAILED |\n|---:|---:|---:|---:|");
    println!(
        "| {} | {right} | {wrong} | {failed} |",
        right + wrong + failed
    );
    if !misses.is_empty() {
        println!("\n| intent | verdict | committed plan | ground truth |\n|---|---|---|---|");
        println!("{}", misses.join("\n"));
    }
    Ok(())
}

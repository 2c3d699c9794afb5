//! The paper's offline oracle (`skillchain eval`), round by round over the benchmark's tasks, for
//! one similarity method at a time, writing the files the paper's scripts write. An answer the
//! catalog's conditions forbid votes but cannot win, as on the ledger (`--no-conditions`, or a
//! catalog without conditions, reproduces the paper's files exactly).

use crate::data::{csv_text, Files, ModelOutputs};
use anyhow::{bail, Context, Result};
use comfy_table::{presets::UTF8_FULL_CONDENSED, Table};
use serde::Serialize;
use skillchain_plan::reputation::paper_float_mean;
use skillchain_plan::{
    aggregate_feasible, parse_plan, Answer, Catalog, Conditions, Hundredths, Plan, Reputation,
    RoundOutcome, Similarity,
};
use skillchain_rtd::{Task, TasksError};
use std::path::PathBuf;

/// One task's round under one method.
#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Round {
    pub task_id: String,
    pub outcome: RoundOutcome,
    /// Each provider's unrounded similarity to the ground truth (0 for an invalid answer).
    pub similarity_to_truth: Vec<f64>,
    /// Reputations after the round as the paper's scripts print them (float running mean).
    pub paper_reputations: Vec<f64>,
    /// Whether the selected plan is exactly the ground truth.
    pub winner_correct: bool,
    /// Which providers answered exactly the ground truth.
    pub provider_correct: Vec<bool>,
}

/// A whole run of one method over the included tasks.
#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct MethodRun {
    pub method: &'static str,
    pub providers: Vec<String>,
    pub rounds: Vec<Round>,
}

/// The tasks every model answered, in the tasks file's order (the paper's scripts do the same).
pub fn included_tasks<'t>(tasks: &'t [Task], outputs: &[ModelOutputs]) -> Vec<&'t Task> {
    tasks
        .iter()
        .filter(|t| outputs.iter().all(|o| o.decompositions.contains_key(&t.id)))
        .collect()
}

/// Parses every task's ground truth; a benchmark whose truth is not a valid plan is refused.
pub fn ground_truths(tasks: &[&Task], catalog: &Catalog) -> Result<Vec<Plan>, TasksError> {
    tasks.iter().map(|t| t.truth(catalog)).collect()
}

pub fn run_method(
    tasks: &[&Task],
    truths: &[Plan],
    outputs: &[ModelOutputs],
    (catalog, conditions): (&Catalog, &Conditions),
    similarity: &dyn Similarity,
) -> Result<MethodRun> {
    let providers: Vec<String> = outputs.iter().map(|o| o.model.clone()).collect();
    let mut reputations = vec![Reputation::default(); providers.len()];
    let mut history: Vec<Vec<Hundredths>> = vec![Vec::new(); providers.len()];
    let mut rounds = Vec::with_capacity(tasks.len());
    for (task, truth) in tasks.iter().zip(truths) {
        let answers: Vec<Answer> = outputs
            .iter()
            .map(|o| Answer {
                provider: o.model.clone(),
                plan: parse_plan(&o.decompositions[&task.id], catalog).ok(),
            })
            .collect();
        let outcome = aggregate_feasible(&answers, &reputations, similarity, conditions)
            .with_context(|| format!("task {}", task.id))?;
        let similarity_to_truth: Vec<f64> = answers
            .iter()
            .map(|a| {
                similarity.similarity(a.plan.as_ref().map_or(&[][..], Plan::steps), truth.steps())
            })
            .collect();
        for (i, score) in outcome.scores.iter().enumerate() {
            reputations[i] = score.reputation_after;
            history[i].push(score.row_sum);
        }
        let initial = outcome.initial_reputation;
        rounds.push(Round {
            task_id: task.id.clone(),
            winner_correct: outcome.winner().and_then(|w| w.plan.as_ref()) == Some(truth),
            provider_correct: answers
                .iter()
                .map(|a| a.plan.as_ref() == Some(truth))
                .collect(),
            paper_reputations: history
                .iter()
                .map(|h| paper_float_mean(h, initial))
                .collect(),
            similarity_to_truth,
            outcome,
        });
    }
    if rounds.is_empty() {
        bail!("no task was answered by every model; nothing to evaluate");
    }
    Ok(MethodRun {
        method: similarity.name(),
        providers,
        rounds,
    })
}

impl MethodRun {
    /// The files the paper's scripts write for this method: per-task matrices, the reputation
    /// history and the selected model per task in `pairwise_<method>/`, and each model's
    /// similarity to the ground truth in `similarity_<method>.csv`.
    pub fn files(&self) -> Files {
        let dir = PathBuf::from(format!("pairwise_{}", self.method));
        let mut files = Files::new();
        let mut header = self.providers.clone();
        header.push("sum".into());
        for round in &self.rounds {
            let rows: Vec<Vec<String>> = round
                .outcome
                .matrix
                .iter()
                .zip(&round.outcome.scores)
                .map(|(row, score)| {
                    row.iter()
                        .chain([&score.row_sum])
                        .map(Hundredths::to_string)
                        .collect()
                })
                .collect();
            files.push((
                dir.join(format!("task_{}_pairwise_similarity.tsv", round.task_id)),
                csv_text(&header, &rows, b'\t'),
            ));
        }
        let with_id = |rest: &[String]| -> Vec<String> {
            std::iter::once("ID".to_string())
                .chain(rest.iter().cloned())
                .collect()
        };
        // One row a round: its task id, then one number per provider.
        let per_provider = |numbers: fn(&Round) -> &[f64], decimals: usize| {
            let rows: Vec<Vec<String>> = self
                .rounds
                .iter()
                .map(|r| {
                    std::iter::once(r.task_id.clone())
                        .chain(numbers(r).iter().map(|v| format!("{v:.decimals$}")))
                        .collect()
                })
                .collect();
            csv_text(&with_id(&self.providers), &rows, b',')
        };
        files.push((
            dir.join("reputations.csv"),
            per_provider(|r| &r.paper_reputations, 4),
        ));
        let selected: Vec<Vec<String>> = self
            .rounds
            .iter()
            .map(|r| match r.outcome.winner() {
                Some(w) => {
                    let i = r
                        .outcome
                        .providers
                        .iter()
                        .position(|p| *p == w.provider)
                        .expect("winner is a provider");
                    vec![
                        r.task_id.clone(),
                        w.row_sum.to_string(),
                        Hundredths::from_f64(r.similarity_to_truth[i]).to_string(),
                        w.provider.clone(),
                    ]
                }
                None => vec![
                    r.task_id.clone(),
                    "0.00".into(),
                    "0.00".into(),
                    String::new(),
                ],
            })
            .collect();
        let selected_header: Vec<String> = ["ID", "Score", "Similarity", "Model"]
            .map(String::from)
            .to_vec();
        files.push((
            dir.join("selected_model_similarity_to_ground_truth.csv"),
            csv_text(&selected_header, &selected, b','),
        ));
        files.push((
            PathBuf::from(format!("similarity_{}.csv", self.method)),
            per_provider(|r| &r.similarity_to_truth, 2),
        ));
        files
    }

    pub fn final_reputations(&self) -> &[f64] {
        &self
            .rounds
            .last()
            .expect("a run has rounds")
            .paper_reputations
    }

    /// The provider with the lowest final reputation.
    pub fn lowest_reputation(&self) -> &str {
        let reps = self.final_reputations();
        let i = (0..reps.len())
            .min_by(|&a, &b| reps[a].total_cmp(&reps[b]))
            .expect("providers");
        &self.providers[i]
    }

    pub fn correct(&self) -> usize {
        self.rounds.iter().filter(|r| r.winner_correct).count()
    }

    /// (tasks where at least `k` providers answered the truth, of those how many were selected right).
    pub fn correct_where_agreeing(&self, k: usize) -> (usize, usize) {
        let agreeing: Vec<&Round> = self
            .rounds
            .iter()
            .filter(|r| r.provider_correct.iter().filter(|c| **c).count() >= k)
            .collect();
        (
            agreeing.len(),
            agreeing.iter().filter(|r| r.winner_correct).count(),
        )
    }

    /// Provider `i`'s mean similarity to the ground truth over the rounds.
    pub fn mean_similarity(&self, i: usize) -> f64 {
        self.rounds
            .iter()
            .map(|r| r.similarity_to_truth[i])
            .sum::<f64>()
            / self.rounds.len() as f64
    }

    /// Per provider: final reputation, wins and mean similarity to the truth.
    pub fn table(&self) -> Table {
        let mut t = Table::new();
        t.load_preset(UTF8_FULL_CONDENSED);
        t.set_header([
            "provider",
            "final reputation",
            "selected",
            "mean similarity to truth",
            "exactly right",
        ]);
        for (i, p) in self.providers.iter().enumerate() {
            let wins = self
                .rounds
                .iter()
                .filter(|r| r.outcome.winner().is_some_and(|w| w.provider == *p))
                .count();
            let mean = self.mean_similarity(i);
            let right = self.rounds.iter().filter(|r| r.provider_correct[i]).count();
            t.add_row([
                p.clone(),
                format!("{:.4}", self.final_reputations()[i]),
                wins.to_string(),
                format!("{mean:.4}"),
                format!("{right}/{}", self.rounds.len()),
            ]);
        }
        t
    }
}

/// Latency per provider over the included tasks (the paper's Fig. latency), from the files.
pub fn latency_table(tasks: &[&Task], outputs: &[ModelOutputs]) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header([
        "provider",
        "answers with latency",
        "median ms",
        "p95 ms",
        "mean ms",
    ]);
    for o in outputs {
        let mut l: Vec<f64> = tasks
            .iter()
            .filter_map(|task| o.latencies_ms.get(&task.id).copied())
            .collect();
        l.sort_by(f64::total_cmp);
        let at = |q: f64| {
            l.get(((l.len() as f64 - 1.0) * q).round() as usize)
                .map_or("-".into(), |v| format!("{v:.0}"))
        };
        let mean = if l.is_empty() {
            "-".into()
        } else {
            format!("{:.0}", l.iter().sum::<f64>() / l.len() as f64)
        };
        t.add_row([
            o.model.clone(),
            l.len().to_string(),
            at(0.5),
            at(0.95),
            mean,
        ]);
    }
    t
}

/// The comparison of methods: how often each selected the ground truth, whom it trusts least.
pub fn comparison_table(runs: &[MethodRun]) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header([
        "method",
        "selected = ground truth",
        "… where ≥3 providers were right",
        "lowest final reputation",
        "reputation gap (2nd lowest − lowest)",
    ]);
    for run in runs {
        let (agreeing, right) = run.correct_where_agreeing(3);
        let mut reps = run.final_reputations().to_vec();
        reps.sort_by(f64::total_cmp);
        let gap = reps.get(1).map_or(0.0, |second| second - reps[0]);
        t.add_row([
            run.method.to_string(),
            format!("{}/{}", run.correct(), run.rounds.len()),
            format!("{right}/{agreeing}"),
            run.lowest_reputation().to_string(),
            format!("{gap:.4}"),
        ]);
    }
    t
}

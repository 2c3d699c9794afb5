//! One oracle round: the pairwise similarity matrix of every provider's plan, consensus scores
//! (row sums), reputation-weighted selection and the reputation update, as in the paper.
//!
//! Selection rule, identical on every peer: among providers whose answer is a valid plan that the
//! catalog's conditions allow, the highest `row sum × reputation` wins (compared exactly); on a
//! tie, the provider whose name is first in byte order. Names are unique, so the winner does not
//! depend on the order in which providers are listed. Invalid or missing answers are scored as
//! empty plans (paper mode) but can never win. An infeasible answer keeps its place in the matrix
//! — it votes, and earns reputation, like any plan — but can never win either, so the check only
//! ever replaces an infeasible winner and never changes a feasible one (measured against scoring
//! it as an empty plan in `benchmarks/results/sweeps/FINDINGS.md`). When no answer is valid and
//! feasible there is no winner.

use crate::feasibility::Conditions;
use crate::fixed::Hundredths;
use crate::plan::{Plan, Step};
use crate::reputation::{Ratio, Reputation};
use crate::similarity::{Similarity, SimilarityMatrix};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One provider's answer in a round: a valid plan, or none (invalid, timed out, failed).
#[derive(Debug, Clone)]
pub struct Answer {
    pub provider: String,
    pub plan: Option<Plan>,
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ConsensusError {
    #[error("a round needs at least one provider")]
    NoProviders,
    #[error("provider {0:?} is listed twice")]
    DuplicateProvider(String),
    #[error("{answers} answers but {reputations} reputations: give one reputation per provider")]
    ReputationCount { answers: usize, reputations: usize },
}

/// How one provider fared in the round.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ProviderScore {
    pub provider: String,
    pub plan: Option<Plan>,
    /// Consensus score: the row sum of the provider's plan in the matrix.
    pub row_sum: Hundredths,
    pub reputation_before: Reputation,
    /// `row_sum × reputation_before`, for display; selection compares the exact value.
    pub weighted: f64,
    pub reputation_after: Reputation,
    /// Why this valid plan could not win: the first condition it breaks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<String>,
}

/// Which provider's plan the round selects, and why (the oracle's stored round names it so).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", tag = "kind")]
pub enum Selection {
    Winner {
        index: usize,
        provider: String,
        plan: String,
        reason: String,
    },
    NoValidPlan,
}

/// The whole round, explaining itself: the matrix, every score and weight, the winner and why.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct RoundOutcome {
    pub method: &'static str,
    /// Providers in the order they were given; matrix rows and columns follow it.
    pub providers: Vec<String>,
    pub matrix: SimilarityMatrix,
    pub scores: Vec<ProviderScore>,
    /// Reputation every provider starts from (the paper: the number of providers).
    pub initial_reputation: Hundredths,
    pub selection: Selection,
}

impl RoundOutcome {
    pub fn winner(&self) -> Option<&ProviderScore> {
        match &self.selection {
            Selection::Winner { index, .. } => Some(&self.scores[*index]),
            Selection::NoValidPlan => None,
        }
    }
}

/// Runs one round without conditions (every valid plan may win). `reputations[i]` belongs to
/// `answers[i]`.
pub fn aggregate(
    answers: &[Answer],
    reputations: &[Reputation],
    similarity: &dyn Similarity,
) -> Result<RoundOutcome, ConsensusError> {
    aggregate_feasible(answers, reputations, similarity, &Conditions::default())
}

/// Runs one round in which only plans that satisfy `conditions` may win.
pub fn aggregate_feasible(
    answers: &[Answer],
    reputations: &[Reputation],
    similarity: &dyn Similarity,
    conditions: &Conditions,
) -> Result<RoundOutcome, ConsensusError> {
    if answers.is_empty() {
        return Err(ConsensusError::NoProviders);
    }
    if answers.len() != reputations.len() {
        return Err(ConsensusError::ReputationCount {
            answers: answers.len(),
            reputations: reputations.len(),
        });
    }
    for (i, a) in answers.iter().enumerate() {
        if answers[..i].iter().any(|b| b.provider == a.provider) {
            return Err(ConsensusError::DuplicateProvider(a.provider.clone()));
        }
    }
    let initial = Hundredths(100 * answers.len() as u64);
    let plans: Vec<&[Step]> = answers
        .iter()
        .map(|a| a.plan.as_ref().map_or(&[][..], Plan::steps))
        .collect();
    let matrix = similarity.matrix(&plans);

    let weighted: Vec<Ratio> = matrix
        .iter()
        .zip(reputations)
        .map(|(row, rep)| rep.value(initial).times(row.iter().copied().sum()))
        .collect();
    let infeasible: Vec<Option<String>> = answers
        .iter()
        .map(|a| {
            a.plan
                .as_ref()
                .and_then(|p| conditions.check(p).err())
                .map(|e| e.to_string())
        })
        .collect();
    let eligible = |i: usize| answers[i].plan.is_some() && infeasible[i].is_none();
    let best = (0..answers.len())
        .filter(|&i| eligible(i))
        .max_by(|&i, &j| {
            weighted[i]
                .cmp(&weighted[j])
                // Reversed: on equal weight, the smaller name is the greater candidate.
                .then_with(|| answers[j].provider.cmp(&answers[i].provider))
        });

    let scores: Vec<ProviderScore> = answers
        .iter()
        .zip(reputations)
        .zip(&matrix)
        .zip(&weighted)
        .zip(&infeasible)
        .map(|((((a, rep), row), w), infeasible)| {
            let row_sum: Hundredths = row.iter().copied().sum();
            ProviderScore {
                provider: a.provider.clone(),
                plan: a.plan.clone(),
                row_sum,
                reputation_before: *rep,
                weighted: w.as_f64() / 100.0,
                reputation_after: rep.record(row_sum),
                infeasible: infeasible.clone(),
            }
        })
        .collect();

    let selection = match best {
        None => Selection::NoValidPlan,
        Some(index) => {
            let tied: Vec<&str> = (0..answers.len())
                .filter(|&i| i != index && eligible(i) && weighted[i] == weighted[index])
                .map(|i| answers[i].provider.as_str())
                .collect();
            let s = &scores[index];
            let mut reason = format!(
                "highest row sum x reputation among valid, feasible plans: {} x {:.4} = {:.4}",
                s.row_sum,
                s.reputation_before.value(initial).as_f64(),
                s.weighted
            );
            if !tied.is_empty() {
                reason += &format!("; tied with {}, broken by provider name", tied.join(", "));
            }
            Selection::Winner {
                index,
                provider: s.provider.clone(),
                plan: s.plan.as_ref().map(Plan::to_text).unwrap_or_default(),
                reason,
            }
        }
    };

    Ok(RoundOutcome {
        method: similarity.name(),
        providers: answers.iter().map(|a| a.provider.clone()).collect(),
        matrix,
        scores,
        initial_reputation: initial,
        selection,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse_plan, Catalog, Lcs};

    const GT: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";
    const BAD: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

    fn answer(provider: &str, text: &str) -> Answer {
        Answer {
            provider: provider.into(),
            plan: parse_plan(text, &Catalog::skillchain_rtd()).ok(),
        }
    }

    fn fresh(n: usize) -> Vec<Reputation> {
        vec![Reputation::default(); n]
    }

    #[test]
    fn three_agreeing_providers_outvote_one() {
        let answers = [
            answer("gpt", GT),
            answer("claude", BAD),
            answer("gemini", GT),
            answer("mistral", GT),
        ];
        let out = aggregate(&answers, &fresh(4), &Lcs).unwrap();
        // LCS(GT, BAD) = 8 of max 12 steps: 0.67.
        assert_eq!(out.matrix[0][1], Hundredths(67));
        assert_eq!(out.scores[0].row_sum, Hundredths(367));
        assert_eq!(out.scores[1].row_sum, Hundredths(301));
        match &out.selection {
            Selection::Winner {
                provider,
                plan,
                reason,
                ..
            } => {
                assert_eq!(
                    provider, "gemini",
                    "tie among gpt, gemini, mistral goes to the first name"
                );
                assert_eq!(plan, GT);
                assert!(reason.contains("tied with gpt, mistral"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            out.scores[1].reputation_after,
            Reputation {
                total: Hundredths(301),
                rounds: 1
            }
        );
    }

    #[test]
    fn reputation_weighs_the_choice() {
        // Two camps of two; the camp whose members have the better history wins.
        let answers = [
            answer("a", GT),
            answer("b", GT),
            answer("c", BAD),
            answer("d", BAD),
        ];
        let after_one_round = |total| Reputation {
            total: Hundredths(total),
            rounds: 1,
        };
        let reps = [200, 200, 390, 390].map(after_one_round);
        let out = aggregate(&answers, &reps, &Lcs).unwrap();
        assert_eq!(out.winner().unwrap().provider, "c");
    }

    #[test]
    fn invalid_answers_score_as_empty_and_never_win() {
        let answers = [
            answer("a", "Iris:Fly"),
            answer("b", "nonsense"),
            answer("c", GT),
        ];
        let out = aggregate(&answers, &fresh(3), &Lcs).unwrap();
        // The two empty plans agree with each other (1.0) and beat the lone valid plan's row sum.
        assert_eq!(out.scores[0].row_sum, Hundredths(200));
        assert_eq!(out.scores[2].row_sum, Hundredths(100));
        assert_eq!(out.winner().unwrap().provider, "c");
        let none = aggregate(&answers[..2], &fresh(2), &Lcs).unwrap();
        assert_eq!(none.selection, Selection::NoValidPlan);
    }

    #[test]
    fn refuses_malformed_rounds() {
        assert_eq!(
            aggregate(&[], &[], &Lcs).unwrap_err(),
            ConsensusError::NoProviders
        );
        let dup = [answer("a", GT), answer("a", GT)];
        assert!(matches!(
            aggregate(&dup, &fresh(2), &Lcs),
            Err(ConsensusError::DuplicateProvider(_))
        ));
        assert!(matches!(
            aggregate(&dup[..1], &fresh(2), &Lcs),
            Err(ConsensusError::ReputationCount { .. })
        ));
    }
}

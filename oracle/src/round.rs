//! One oracle round: every provider asked at once (one whose answer is not a valid, feasible plan
//! asked again with the checker's reason, up to `feedback_rounds` times), the round closed when
//! all answered or at the deadline, and the report built exactly as `SubmitPlan` re-derives it
//! (with the reputation snapshot of the epoch it names): an answer the catalog's
//! conditions forbid votes but cannot win, and when no answer is a valid, feasible plan the
//! report names no winner, so that the request fails on the ledger with every answer's reason.

use crate::metrics::Metrics;
use crate::prompt::Task;
use crate::provider::{ErrorKind, Provider, ProviderResult, Rejected};
use futures::stream::{FuturesUnordered, StreamExt};
use skillchain_api::oracle::Request;
use skillchain_api::report::{ClaimedWinner, MissingReason, Report, ReportAnswer};
use skillchain_api::reputation::ReputationEpoch;
use skillchain_plan::{
    aggregate_feasible, parse_answer, parse_plan, Answer, Catalog, Conditions, Lcs, Selection,
};
use std::collections::BTreeMap;
use tokio::time::Instant;

/// Asks `provider` for `task`, and while its answer is not a valid, feasible plan asks again
/// with the checker's reason, up to `feedback_rounds` more times before `deadline`. The result
/// is the last answer it gave (an attempt that got none leaves the one before it standing),
/// with every question asked counted in `attempts` and the whole time in `latency_ms`.
pub async fn ask_with_feedback<'a>(
    provider: &Provider,
    (catalog, conditions): (&Catalog, &Conditions),
    task: impl Into<Task<'a>>,
    feedback_rounds: u32,
    deadline: Instant,
) -> ProviderResult {
    let task = task.into();
    let started = Instant::now();
    let mut result = provider
        .ask((catalog, conditions), task, None, deadline)
        .await;
    let rounds = if provider.takes_feedback() {
        feedback_rounds
    } else {
        0
    };
    for attempt in 2..=rounds + 1 {
        let ProviderResult::Answered { raw, .. } = &result else {
            break;
        };
        let Err(reason) = parse_answer(raw, catalog, conditions) else {
            break;
        };
        if Instant::now() >= deadline {
            break;
        }
        let rejected = Rejected {
            answer: raw.clone(),
            reason: reason.to_string(),
        };
        tracing::info!(provider = %provider.name(), attempt, reason = %rejected.reason, "answer rejected; asking again with the reason");
        let again = provider
            .ask((catalog, conditions), task, Some(&rejected), deadline)
            .await;
        let latency_ms = started.elapsed().as_millis() as u64;
        result = match again {
            ProviderResult::Answered { raw, .. } => ProviderResult::Answered {
                raw,
                latency_ms,
                attempts: attempt,
            },
            ProviderResult::Missing { kind, detail, .. } => {
                tracing::info!(provider = %provider.name(), attempt, reason = kind.label(), detail = %detail, "no answer to the feedback; the previous answer stands");
                ProviderResult::Answered {
                    raw: rejected.answer,
                    latency_ms,
                    attempts: attempt,
                }
            }
        };
    }
    result
}

/// Asks every provider for `task` (an intent, or a [`Task`]; each with up to `feedback_rounds`, see
/// [`ask_with_feedback`]); a provider without a result by `deadline` timed out. Results are
/// keyed by provider name.
pub async fn ask_all<'a>(
    providers: &[Provider],
    (catalog, conditions): (&Catalog, &Conditions),
    task: impl Into<Task<'a>>,
    feedback_rounds: u32,
    deadline: Instant,
    metrics: &Metrics,
) -> BTreeMap<String, ProviderResult> {
    let task = task.into();
    let started = Instant::now();
    let mut pending: FuturesUnordered<_> = providers
        .iter()
        .map(|p| async move {
            let result =
                ask_with_feedback(p, (catalog, conditions), task, feedback_rounds, deadline).await;
            (p.name().to_string(), result)
        })
        .collect();
    let mut results = BTreeMap::new();
    let collect = async {
        while let Some((name, result)) = pending.next().await {
            results.insert(name, result);
        }
    };
    let closed_early = tokio::time::timeout_at(deadline, collect).await.is_err();
    for p in providers {
        let result =
            results
                .entry(p.name().to_string())
                .or_insert_with(|| ProviderResult::Missing {
                    kind: ErrorKind::Timeout,
                    detail: "no answer before the round deadline".into(),
                    latency_ms: started.elapsed().as_millis() as u64,
                });
        let (kind, latency_ms) = match result {
            ProviderResult::Answered {
                raw, latency_ms, ..
            } => (
                parse_answer(raw, catalog, conditions)
                    .err()
                    .map(|_| ErrorKind::InvalidPlan),
                *latency_ms,
            ),
            ProviderResult::Missing {
                kind, latency_ms, ..
            } => (Some(*kind), *latency_ms),
        };
        if let Some(kind) = kind {
            metrics.error(p.name(), kind.label());
        }
        metrics.latency(p.name(), latency_ms as f64 / 1000.0);
    }
    if closed_early {
        tracing::info!("round closed at the deadline");
    }
    results
}

/// Why no report is built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NoReport {
    #[error(
        "only {answered} of {registered} registered providers answered; the quorum is {quorum}"
    )]
    NoQuorum {
        answered: usize,
        registered: usize,
        quorum: usize,
    },
    #[error("no provider is registered on the ledger")]
    NoProviders,
}

/// Builds the report for `request` over every registered provider (`epoch`'s standings),
/// weighed with the reputations of `epoch`'s snapshot, which it names. A registered provider
/// this node has no result for is reported as an error. At least `quorum` providers, and at
/// least one, must have answered (valid plan or not).
pub fn build_report(
    request: &Request,
    epoch: &ReputationEpoch,
    results: &BTreeMap<String, ProviderResult>,
    (catalog, conditions): (&Catalog, &Conditions),
    quorum: usize,
) -> Result<Report, NoReport> {
    let standings = &epoch.standings;
    if standings.is_empty() {
        return Err(NoReport::NoProviders);
    }
    let mut answers = Vec::new();
    let mut for_consensus = Vec::new();
    for s in standings {
        let answer = match results.get(&s.provider) {
            Some(ProviderResult::Answered {
                raw,
                latency_ms,
                attempts,
            }) => ReportAnswer {
                provider: s.provider.clone(),
                model: s.model.clone(),
                raw_answer: Some(raw.clone()),
                reason: None,
                detail: None,
                latency_ms: Some(*latency_ms),
                attempts: Some(*attempts),
            },
            Some(ProviderResult::Missing {
                kind,
                detail,
                latency_ms,
            }) => ReportAnswer {
                provider: s.provider.clone(),
                model: s.model.clone(),
                raw_answer: None,
                reason: Some(kind.missing_reason()),
                detail: Some(detail.clone()),
                latency_ms: Some(*latency_ms),
                attempts: None,
            },
            None => ReportAnswer {
                provider: s.provider.clone(),
                model: s.model.clone(),
                raw_answer: None,
                reason: Some(MissingReason::Error),
                detail: Some("this provider is not configured on the reporting oracle node".into()),
                latency_ms: None,
                attempts: None,
            },
        };
        for_consensus.push(Answer {
            provider: s.provider.clone(),
            plan: answer
                .raw_answer
                .as_ref()
                .and_then(|raw| parse_plan(raw, catalog).ok()),
        });
        answers.push(answer);
    }
    let answered = answers.iter().filter(|a| a.raw_answer.is_some()).count();
    if answered < quorum.max(1) {
        return Err(NoReport::NoQuorum {
            answered,
            registered: standings.len(),
            quorum,
        });
    }
    let outcome = aggregate_feasible(&for_consensus, &epoch.reputations(), &Lcs, conditions)
        .expect("registered provider names are unique and one reputation each is given");
    let winner = match &outcome.selection {
        Selection::Winner { provider, plan, .. } => Some(ClaimedWinner {
            provider: provider.clone(),
            plan: plan.clone(),
        }),
        Selection::NoValidPlan => None,
    };
    Ok(Report {
        request_id: request.id.clone(),
        intent_hash: request.intent_hash.clone(),
        answers,
        matrix: outcome.matrix,
        winner,
        reputation_epoch: Some(epoch.epoch),
    })
}

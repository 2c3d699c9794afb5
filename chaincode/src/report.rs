//! The oracle's report and its deterministic re-verification by every endorsing peer (the
//! report's JSON: [`skillchain_api::report`]).
//!
//! # What the contract checks
//! The report must be for this request and intent; name only registered providers, each once,
//! with its registered model; list every registered provider (a missing answer with reason
//! `timeout` or `error`); and keep the size limits below. The contract then parses every raw
//! answer against the on-ledger catalog with [`skillchain_plan::parse_plan`], recomputes the
//! matrix with [`skillchain_plan::Lcs`] and the selection with
//! [`skillchain_plan::aggregate_feasible`] from the on-ledger reputations (the snapshot of the
//! epoch the report names, [`skillchain_api::reputation`]) and the skill conditions
//! (`GetConditions`; an infeasible plan votes but cannot win), and accepts the report only if the claimed winner's answer is a
//! valid, feasible plan equal to the claimed plan, the matrix equals its own entry for entry, and
//! its own winner is the claimed one. A lying aggregator therefore cannot get a plan committed,
//! nor one the fleet's rules forbid. A report with no winner is accepted only when some provider
//! answered and no answer is a valid, feasible plan: the request then plans nothing, with every
//! answer's reason on the ledger.

use crate::contract::{name_list, Outcome, Refusal};
use crate::refuse;
use skillchain_api::report::{
    ClaimedWinner, MissingReason, ProviderRegistration, Report, ReportAnswer, MAX_DETAIL_BYTES,
    MAX_RAW_ANSWER_BYTES,
};
use skillchain_plan::{
    aggregate_feasible, parse_plan, Answer, Catalog, Conditions, Lcs, Plan, Reputation,
    RoundOutcome as Round, Selection,
};
use std::collections::BTreeMap;

/// A report that passed every check, with the contract's own derivation of it.
#[derive(Debug, Clone)]
pub struct Verified {
    pub round: Round,
    pub decision: Decision,
}

/// What a verified round decides.
#[derive(Debug, Clone)]
pub enum Decision {
    /// The winner's plan is committed.
    Plan { winner: String, plan: Plan },
    /// No answer is a valid, feasible plan; `reason` says what each provider's answer was.
    Nothing { reason: String },
}

/// The on-ledger facts a report is checked against.
pub struct Context<'a> {
    pub request_id: &'a str,
    pub intent_hash: &'a str,
    pub catalog: &'a Catalog,
    /// The conditions of the catalog's skills (empty: every plan is feasible).
    pub conditions: &'a Conditions,
    /// Registered providers by name.
    pub providers: &'a BTreeMap<String, ProviderRegistration>,
    /// Reputation by provider in the snapshot the round weighs with (absent: no round yet).
    pub reputations: &'a BTreeMap<String, Reputation>,
    /// The epoch of that snapshot ([`skillchain_api::reputation`]).
    pub reputation_epoch: u64,
}

/// Checks `report` as described in the module documentation.
pub fn verify(report: &Report, ctx: &Context) -> Outcome<Verified> {
    if report.request_id != ctx.request_id {
        refuse!(
            "the report is for request {}, not for request {}",
            report.request_id,
            ctx.request_id
        );
    }
    if report.intent_hash != ctx.intent_hash {
        refuse!(
            "the report's intentHash {} is not the hash of request {}'s intent ({})",
            report.intent_hash,
            ctx.request_id,
            ctx.intent_hash
        );
    }
    check_answers(report, ctx.providers)?;
    let (parsed, round) = score(&report.answers, ctx)?;
    let claimed = match &report.winner {
        Some(claimed) => {
            let (plan, index) = claimed_plan(report, claimed, &parsed, ctx.conditions)?;
            Some((claimed, plan, index))
        }
        None => None,
    };
    check_matrix(report, &round)?;

    let decision = match (&round.selection, claimed) {
        (Selection::Winner { index, .. }, Some((claimed, plan, claimed_index)))
            if *index == claimed_index =>
        {
            Decision::Plan {
                winner: claimed.provider.clone(),
                plan,
            }
        }
        (Selection::Winner { index, reason, .. }, Some((claimed, _, claimed_index))) => refuse!(
            "the report claims winner {}, but the answers and on-ledger reputations select {} ({reason}; {} has row sum {} x reputation {:.4})",
            claimed.provider,
            round.scores[*index].provider,
            claimed.provider,
            round.scores[claimed_index].row_sum,
            round.scores[claimed_index].reputation_before.value(round.initial_reputation).as_f64()
        ),
        (Selection::Winner { provider, plan, .. }, None) => refuse!(
            "the report claims no answer is a feasible plan, but {provider}'s answer {plan:?} is one and wins; name it as the winner"
        ),
        (Selection::NoValidPlan, Some(_)) => {
            unreachable!("the claimed winner's answer is a valid, feasible plan, so the round has a winner")
        }
        (Selection::NoValidPlan, None) => {
            if report.answers.iter().all(|a| a.raw_answer.is_none()) {
                refuse!("no provider answered, so the report shows nothing to decide; submit once a provider answered, or let the request expire (ExpireRequest)");
            }
            Decision::Nothing {
                reason: nothing_reason(report, &parsed, &round),
            }
        }
    };
    Ok(Verified { round, decision })
}

/// An answer parsed against the catalog: `None` when missing, the reason when invalid.
type Parsed = Option<Result<Plan, String>>;

/// Every answer parsed, and the round they make with the on-ledger reputations and conditions.
fn score(answers: &[ReportAnswer], ctx: &Context) -> Outcome<(Vec<Parsed>, Round)> {
    let parsed: Vec<Parsed> = answers
        .iter()
        .map(|a| {
            a.raw_answer
                .as_ref()
                .map(|raw| parse_plan(raw, ctx.catalog).map_err(|e| e.to_string()))
        })
        .collect();
    let for_consensus: Vec<Answer> = answers
        .iter()
        .zip(&parsed)
        .map(|(a, p)| Answer {
            provider: a.provider.clone(),
            plan: p.clone().and_then(Result::ok),
        })
        .collect();
    let reputations: Vec<Reputation> = answers
        .iter()
        .map(|a| {
            ctx.reputations
                .get(&a.provider)
                .copied()
                .unwrap_or_default()
        })
        .collect();
    let round = aggregate_feasible(&for_consensus, &reputations, &Lcs, ctx.conditions)
        .map_err(|e| Refusal(format!("the round cannot be scored: {e}")))?;
    Ok((parsed, round))
}

/// The report the contract itself makes of `answers` (committee mode: the revealed answers),
/// with the matrix and the winner they select (none when no answer is a valid, feasible plan).
pub fn report_of(answers: Vec<ReportAnswer>, ctx: &Context) -> Outcome<Report> {
    let (_, round) = score(&answers, ctx)?;
    let winner = match round.selection {
        Selection::Winner { provider, plan, .. } => Some(ClaimedWinner { provider, plan }),
        Selection::NoValidPlan => None,
    };
    Ok(Report {
        request_id: ctx.request_id.to_string(),
        intent_hash: ctx.intent_hash.to_string(),
        answers,
        matrix: round.matrix,
        winner,
        reputation_epoch: Some(ctx.reputation_epoch),
    })
}

/// The claimed winner's plan and position, checked: it answered, its answer is a valid, feasible
/// plan, and that plan is the one claimed.
fn claimed_plan(
    report: &Report,
    claimed: &ClaimedWinner,
    parsed: &[Parsed],
    conditions: &Conditions,
) -> Outcome<(Plan, usize)> {
    let Some(index) = report
        .answers
        .iter()
        .position(|a| a.provider == claimed.provider)
    else {
        refuse!(
            "the report names winner {}, which is not among its answers",
            claimed.provider
        );
    };
    let checked = parsed[index].as_ref().map(|p| {
        p.clone().and_then(|plan| match conditions.check(&plan) {
            Ok(()) => Ok(plan),
            Err(e) => Err(format!("infeasible: {e}")),
        })
    });
    let plan = match checked {
        None => refuse!(
            "the report names winner {}, which did not answer (reason {})",
            claimed.provider,
            reason_text(report.answers[index].reason)
        ),
        Some(Err(e)) => refuse!(
            "winner {}'s answer is not a valid, feasible plan: {e}; a report selects its winner among valid, feasible plans only (the planner's GetCatalog, the oracle's GetConditions)",
            claimed.provider
        ),
        Some(Ok(plan)) => plan.clone(),
    };
    if plan.to_text() != claimed.plan {
        refuse!(
            "the report says winner {}'s plan is {:?}, but its raw answer parses to {:?}",
            claimed.provider,
            claimed.plan,
            plan.to_text()
        );
    }
    Ok((plan, index))
}

/// Why a round plans nothing: what each provider's answer was.
fn nothing_reason(report: &Report, parsed: &[Parsed], round: &Round) -> String {
    let each: Vec<String> = report
        .answers
        .iter()
        .zip(parsed)
        .zip(&round.scores)
        .map(|((a, p), score)| match (p, &score.infeasible) {
            (Some(Err(e)), _) => format!("{}: {e}", a.provider),
            (None, _) => format!("{}: no answer ({})", a.provider, reason_text(a.reason)),
            (Some(Ok(_)), Some(why)) => format!("{}: infeasible: {why}", a.provider),
            (Some(Ok(_)), None) => {
                unreachable!("a round without a winner has no valid, feasible answer")
            }
        })
        .collect();
    format!("no answer is a valid, feasible plan ({})", each.join("; "))
}

fn reason_text(reason: Option<MissingReason>) -> &'static str {
    match reason {
        Some(MissingReason::Timeout) => "timeout",
        Some(MissingReason::Error) => "error",
        None => "none given",
    }
}

fn check_answers(
    report: &Report,
    providers: &BTreeMap<String, ProviderRegistration>,
) -> Outcome<()> {
    let registered = || name_list(providers.keys().map(String::as_str));
    for (i, answer) in report.answers.iter().enumerate() {
        let p = &answer.provider;
        let Some(registration) = providers.get(p) else {
            refuse!(
                "the report names provider {p:?}, which is not registered (registered: {})",
                registered()
            );
        };
        if report.answers[..i].iter().any(|a| &a.provider == p) {
            refuse!("the report lists provider {p} twice");
        }
        if answer.model != registration.model {
            refuse!(
                "the report says provider {p} answered with model {:?}, but {p} is registered with model {:?}",
                answer.model,
                registration.model
            );
        }
        match (&answer.raw_answer, answer.reason) {
            (Some(_), Some(_)) => refuse!(
                "the answer of provider {p} has both a rawAnswer and a reason; a reason (timeout or error) is only for a missing answer"
            ),
            (None, None) => refuse!("the answer of provider {p} has no rawAnswer; a missing answer needs reason timeout or error"),
            (Some(raw), None) if raw.len() > MAX_RAW_ANSWER_BYTES => refuse!(
                "the rawAnswer of provider {p} is {} bytes; at most {MAX_RAW_ANSWER_BYTES} are accepted",
                raw.len()
            ),
            _ => {}
        }
        if answer
            .detail
            .as_ref()
            .is_some_and(|d| d.len() > MAX_DETAIL_BYTES)
        {
            refuse!("the detail of provider {p}'s missing answer is over {MAX_DETAIL_BYTES} bytes");
        }
    }
    if let Some(omitted) = providers
        .keys()
        .find(|name| !report.answers.iter().any(|a| &a.provider == *name))
    {
        refuse!(
            "the report omits registered provider {omitted}; list every registered provider, with reason timeout or error when it did not answer"
        );
    }
    Ok(())
}

fn check_matrix(report: &Report, round: &Round) -> Outcome<()> {
    let n = round.matrix.len();
    if report.matrix.len() != n || report.matrix.iter().any(|row| row.len() != n) {
        refuse!("the report's matrix is not {n}x{n}, one row and column per answer in the order of \"answers\"");
    }
    for (i, (claimed, computed)) in report.matrix.iter().zip(&round.matrix).enumerate() {
        if let Some(j) = (0..n).find(|&j| claimed[j] != computed[j]) {
            refuse!(
                "the report's matrix[{i}][{j}] (similarity of {} and {}) is {}, but their answers give {}",
                round.providers[i],
                round.providers[j],
                claimed[j],
                computed[j]
            );
        }
    }
    Ok(())
}

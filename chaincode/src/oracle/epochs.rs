//! The reputations in epochs (the scheme and why: [`skillchain_api::reputation`]): the snapshot
//! a round weighs with, the scores it leaves, the fold, the epoch length and the reads.
//!
//! Keys: `reputationSnapshot/{epoch}` a snapshot, from epoch 1 (written once, by the fold that
//! begins the epoch) · `reputationEpoch` the latest epoch (written by every fold; read by folds,
//! queries and reports that name no epoch) · `reputationRound/{epoch}/{requestId}` one round's
//! row sums (written once, by its round; read by the fold two epochs later and by queries; a
//! request's feedback round `n` after a rejection under `…/{requestId}/{n}`, so that each of its
//! rounds is folded) ·
//! `reputationEpochRounds` the epoch length (`SetReputationEpoch`; absent: the default).
//!
//! Invariants: a round that names its epoch reads that epoch's snapshot and the snapshot two
//! epochs on (absent), which no other round writes, and writes only its own scores: rounds of
//! one block never collide (one that names none reads the latest epoch instead, which every fold
//! writes). A fold reads the latest epoch, its snapshot and the rounds of the epoch before it,
//! which no round weighing with the latest snapshot writes. Every round is folded exactly once,
//! by the fold that begins the epoch two after its own: a round ordered after that fold read
//! its snapshot's key absent, so it is invalidated (MVCC_READ_CONFLICT) and built again.

use super::providers::{load_providers, require_registered_oracle};
use super::{REPUTATION_EPOCH, REPUTATION_EPOCH_ROUNDS, REPUTATION_SNAPSHOT, ROUND_SCORES};
use crate::contract::{decode, decoded_all, json, set_count, Args, Outcome};
use crate::identity::require;
use crate::ledger::{composite_key, TxContext, WriteSet};
use crate::refuse;
use skillchain_api::identity::ORACLE_ADMIN;
use skillchain_api::oracle::{ProviderRecord, ReputationView};
use skillchain_api::reputation::{
    fold, ReputationEpoch, ReputationSnapshot, RoundScores, DEFAULT_EPOCH_ROUNDS, MAX_EPOCH_ROUNDS,
};
use skillchain_plan::{Hundredths, Reputation};
use std::collections::BTreeMap;

type Reputations = BTreeMap<String, Reputation>;

fn snapshot_key(epoch: u64) -> String {
    composite_key(REPUTATION_SNAPSHOT, &[&epoch.to_string()])
}

/// The key of planning round `round` of a request (0: its first; then its feedback rounds).
fn round_key(epoch: u64, request_id: &str, round: usize) -> String {
    let epoch = epoch.to_string();
    match round {
        0 => composite_key(ROUND_SCORES, &[&epoch, request_id]),
        n => composite_key(ROUND_SCORES, &[&epoch, request_id, &n.to_string()]),
    }
}

/// The latest epoch (0 before the first fold).
async fn latest_epoch(ledger: &dyn TxContext) -> Outcome<u64> {
    match ledger
        .get_state(&composite_key(REPUTATION_EPOCH, &[]))
        .await?
    {
        Some(bytes) => decode("reputation epoch", &bytes),
        None => Ok(0),
    }
}

/// The reputations of epoch `epoch`'s snapshot, `None` when it has not begun (epoch 0 has
/// begun: every provider at its initial value).
async fn snapshot(ledger: &dyn TxContext, epoch: u64) -> Outcome<Option<Reputations>> {
    if epoch == 0 {
        return Ok(Some(Reputations::new()));
    }
    match ledger.get_state(&snapshot_key(epoch)).await? {
        Some(bytes) => Ok(Some(
            decode::<ReputationSnapshot>("reputation snapshot", &bytes)?.reputations,
        )),
        None => Ok(None),
    }
}

/// The scores of every round of `epoch`, in key order (request id).
async fn rounds_of(ledger: &dyn TxContext, epoch: u64) -> Outcome<Vec<RoundScores>> {
    decoded_all(ledger, ROUND_SCORES, &[&epoch.to_string()], "round scores").await
}

/// `reputationEpoch` of a report or of `FinalizePlan`: an epoch number, or empty for the latest.
pub(super) fn parse_epoch(text: &str) -> Outcome<Option<u64>> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    match text.parse::<u64>() {
        Ok(epoch) => Ok(Some(epoch)),
        Err(_) => refuse!("reputationEpoch {text:?} is not an epoch number: give the epoch GetReputationEpoch shows, or leave it empty for the latest"),
    }
}

/// The snapshot a round weighs with: of `named` (the latest or the one before it), else of the
/// latest epoch as read now (a fold ordered before the round then invalidates it).
pub(super) async fn weighing(
    ledger: &dyn TxContext,
    named: Option<u64>,
) -> Outcome<(u64, Reputations)> {
    let Some(epoch) = named else {
        let epoch = latest_epoch(ledger).await?;
        let reputations = snapshot(ledger, epoch).await?;
        return Ok((epoch, reputations.unwrap_or_default()));
    };
    let Some(reputations) = snapshot(ledger, epoch).await? else {
        refuse!("the report weighs with the reputations of epoch {epoch}, which has not begun; name the epoch GetReputationEpoch shows");
    };
    // Read while absent: the fold that begins this epoch folds the rounds of `epoch`, so a
    // round of `epoch` ordered after it would be missed; reading it makes that round invalid.
    if ledger
        .get_state(&snapshot_key(epoch.saturating_add(2)))
        .await?
        .is_some()
    {
        refuse!(
            "the report weighs with the reputations of epoch {epoch}, but epochs {} and {} have begun since; a report weighs with the latest snapshot or the one before it: build it again from GetReputationEpoch",
            epoch + 1,
            epoch + 2
        );
    }
    Ok((epoch, reputations))
}

/// Writes what `round`, planning round `planning_round` of request `request_id`, leaves for the
/// fold of its epoch.
pub(super) fn record_round(
    writes: &mut WriteSet,
    epoch: u64,
    (request_id, planning_round): (&str, usize),
    round: &skillchain_plan::RoundOutcome,
) {
    let scores = RoundScores {
        request_id: request_id.to_string(),
        epoch,
        row_sums: round
            .scores
            .iter()
            .map(|s| (s.provider.clone(), s.row_sum))
            .collect(),
    };
    writes.put_json(round_key(epoch, request_id, planning_round), &scores);
}

/// `FoldReputations(epoch)`: a registered oracle node begins epoch `epoch`, the one after the
/// latest: its snapshot is the latest one with the rounds of the epoch before the latest added.
pub(super) async fn fold_reputations(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["epoch"])?;
    let caller = ledger.caller()?;
    require_registered_oracle(
        &caller,
        &load_providers(ledger).await?,
        "fold the reputations",
    )?;
    let text = a.text(0, "epoch")?.trim();
    let Ok(epoch) = text.parse::<u64>() else {
        refuse!("epoch {text:?} is not an epoch number: give the one after the latest (GetReputationEpoch)");
    };
    let latest = latest_epoch(ledger).await?;
    if epoch <= latest {
        refuse!("epoch {epoch} has begun already (the latest is {latest}): another node folded; nothing to do");
    }
    if epoch != latest + 1 {
        refuse!(
            "epoch {epoch} cannot begin before epoch {}: fold that one first",
            latest + 1
        );
    }
    let Some(mut reputations) = snapshot(ledger, latest).await? else {
        refuse!("epoch {latest} is the latest but has no snapshot; the ledger holds reputations this contract did not write");
    };
    let folded_epoch = latest.checked_sub(1);
    let rounds = match folded_epoch {
        Some(e) => rounds_of(ledger, e).await?,
        None => Vec::new(),
    };
    rounds.iter().for_each(|r| fold(&mut reputations, r));
    let record = ReputationSnapshot {
        epoch,
        reputations,
        folded_epoch,
        folded_rounds: rounds.into_iter().map(|r| r.request_id).collect(),
        folded_by: caller.name(),
        folded_at: ledger.tx_timestamp()?,
        tx_id: ledger.tx_id(),
    };
    let mut writes = WriteSet::default();
    writes.put_json(snapshot_key(epoch), &record);
    writes.put_json(composite_key(REPUTATION_EPOCH, &[]), &epoch);
    writes.flush(ledger).await?;
    json(&record)
}

/// `SetReputationEpoch(rounds)`: the oracle admin's epoch length, the rounds after which a node
/// folds; empty restores the default.
pub(super) async fn set_reputation_epoch(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["rounds"])?;
    require(&ledger.caller()?, ORACLE_ADMIN, "set the reputation epoch")?;
    let rounds = set_count(
        ledger,
        composite_key(REPUTATION_EPOCH_ROUNDS, &[]),
        ("rounds", a.text(0, "rounds")?),
        "an epoch length",
        (MAX_EPOCH_ROUNDS, DEFAULT_EPOCH_ROUNDS),
    )
    .await?;
    json(&serde_json::json!({ "epochRounds": rounds }))
}

async fn epoch_rounds(ledger: &dyn TxContext) -> Outcome<u64> {
    match ledger
        .get_state(&composite_key(REPUTATION_EPOCH_ROUNDS, &[]))
        .await?
    {
        Some(bytes) => decode("reputation epoch length", &bytes),
        None => Ok(DEFAULT_EPOCH_ROUNDS),
    }
}

pub(super) fn reputation_view(
    provider: &str,
    model: &str,
    reputation: Reputation,
    initial: Hundredths,
) -> ReputationView {
    ReputationView {
        provider: provider.to_string(),
        model: model.to_string(),
        total: reputation.total,
        rounds: reputation.rounds,
        value: reputation.value(initial).as_f64(),
    }
}

/// Every registered provider's view of `reputations` (absent: the initial value).
fn views(
    providers: &BTreeMap<String, ProviderRecord>,
    reputations: &Reputations,
) -> Vec<ReputationView> {
    let initial = Hundredths(100 * providers.len() as u64);
    providers
        .values()
        .map(|p| {
            let r = &p.registration;
            let reputation = reputations.get(&r.provider).copied().unwrap_or_default();
            reputation_view(&r.provider, &r.model, reputation, initial)
        })
        .collect()
}

/// `GetReputations`: every registered provider's running mean over every round so far, those
/// not folded yet included (the latest snapshot and the rounds of the two epochs it lacks).
pub(super) async fn get_reputations(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    let providers = load_providers(ledger).await?;
    let latest = latest_epoch(ledger).await?;
    let mut reputations = snapshot(ledger, latest).await?.unwrap_or_default();
    for epoch in latest.saturating_sub(1)..=latest {
        rounds_of(ledger, epoch)
            .await?
            .iter()
            .for_each(|r| fold(&mut reputations, r));
    }
    json(&views(&providers, &reputations))
}

/// `GetReputationEpoch`: the latest epoch, its snapshot, its rounds so far and the epoch length.
pub(super) async fn get_reputation_epoch(
    ledger: &dyn TxContext,
    args: &[Vec<u8>],
) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    let providers = load_providers(ledger).await?;
    let epoch = latest_epoch(ledger).await?;
    let reputations = snapshot(ledger, epoch).await?.unwrap_or_default();
    json(&ReputationEpoch {
        epoch,
        standings: views(&providers, &reputations),
        rounds: rounds_of(ledger, epoch).await?.len() as u64,
        epoch_rounds: epoch_rounds(ledger).await?,
    })
}

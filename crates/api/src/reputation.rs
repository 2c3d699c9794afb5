//! Reputation epochs: the snapshot a round weighs answers with, the scores each round leaves,
//! and the fold that turns those scores into the next snapshot.
//!
//! A reputation is the running mean of the row sums a provider received
//! ([`skillchain_plan::Reputation`]): a sum and a count, so rounds commute. What does not commute
//! is a round reading the reputations the round before it wrote, which made every two plans of
//! one block collide. So no round writes what another reads:
//!
//! - a round weighs with the snapshot of an epoch `e` ([`ReputationSnapshot`], stored once by
//!   the fold that began `e`, never rewritten) and writes only its own [`RoundScores`] under
//!   `e`;
//! - the fold that begins epoch `e + 1` is the snapshot of `e` with the scores of the rounds of
//!   `e − 1` added ([`fold`]). A report may weigh with the latest snapshot or the one before it,
//!   no older: a round of `e − 1` is accepted until that fold (it reads the snapshot of `e + 1`,
//!   absent, so one ordered after the fold is invalidated), and the fold's one reading of those
//!   rounds collides only with a report that weighed with a snapshot already one behind when it
//!   was endorsed (honest nodes weigh with the latest). Every round is folded exactly once.
//!
//! Rounds of epoch `e` therefore weigh with every round up to the end of epoch `e − 2`: a lag of
//! one to two epochs (`benchmarks/results/sweeps/lag.md` measures what that costs). Anyone can
//! replay the reputations from the ledger: each snapshot names the rounds it added, each stored
//! report the epoch it weighed with, and the snapshot of the latest epoch with the rounds of the
//! two epochs it has not folded yet is the running mean of every round, in any order.

use crate::oracle::ReputationView;
use crate::time::Timestamp;
use serde::{Deserialize, Serialize};
use skillchain_plan::{Hundredths, Reputation};
use std::collections::BTreeMap;

/// How many rounds an epoch has before an oracle node folds, by default: the sweeps' choice
/// (`benchmarks/results/sweeps/lag.md`).
pub const DEFAULT_EPOCH_ROUNDS: u64 = 10;
/// The longest epoch the oracle admin may set.
pub const MAX_EPOCH_ROUNDS: u64 = 100_000;

/// A snapshot as stored under `reputationSnapshot/{epoch}` (epoch 0 has none: every provider
/// at its initial value).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ReputationSnapshot {
    pub epoch: u64,
    /// Every provider that has been scored, by name (absent: its initial value).
    pub reputations: BTreeMap<String, Reputation>,
    /// The epoch whose rounds this fold added (`epoch − 2`); none for epoch 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub folded_epoch: Option<u64>,
    /// Those rounds' request ids, in key order.
    pub folded_rounds: Vec<String>,
    pub folded_by: String,
    pub folded_at: Timestamp,
    pub tx_id: String,
}

/// What one verified round leaves for the fold, under `reputationRound/{epoch}/{requestId}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RoundScores {
    pub request_id: String,
    /// The epoch whose snapshot the round weighed with.
    pub epoch: u64,
    /// Each provider's row sum in the round.
    pub row_sums: BTreeMap<String, Hundredths>,
}

/// Adds `round`'s row sums to `reputations`: one more round of each provider's running mean.
pub fn fold(reputations: &mut BTreeMap<String, Reputation>, round: &RoundScores) {
    for (provider, row_sum) in &round.row_sums {
        let reputation = reputations.entry(provider.clone()).or_default();
        *reputation = reputation.record(*row_sum);
    }
}

/// `GetReputationEpoch`'s answer: what the next round weighs with, and whether a fold is due.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ReputationEpoch {
    /// The latest epoch: the one a report names (`reputationEpoch`).
    pub epoch: u64,
    /// Every registered provider's reputation in that epoch's snapshot.
    pub standings: Vec<ReputationView>,
    /// Rounds recorded in the epoch so far.
    pub rounds: u64,
    /// The epoch length the oracle admin set (`SetReputationEpoch`).
    pub epoch_rounds: u64,
}

impl ReputationEpoch {
    /// The epoch has its rounds: an oracle node folds (`FoldReputations(epoch + 1)`) before its
    /// next report. The contract does not count them itself: counting would read the scores
    /// every round of the epoch writes, the very collision the epochs remove.
    pub fn fold_due(&self) -> bool {
        self.rounds >= self.epoch_rounds
    }

    /// The reputations of the snapshot, in the standings' order.
    pub fn reputations(&self) -> Vec<Reputation> {
        self.standings
            .iter()
            .map(ReputationView::reputation)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folding_rounds_in_any_order_gives_the_running_mean() {
        let round = |id: &str, a: u64, b: u64| RoundScores {
            request_id: id.into(),
            epoch: 0,
            row_sums: [("a".into(), Hundredths(a)), ("b".into(), Hundredths(b))].into(),
        };
        let rounds = [
            round("r1", 300, 100),
            round("r2", 250, 200),
            round("r3", 400, 0),
        ];
        let mut forward = BTreeMap::new();
        rounds.iter().for_each(|r| fold(&mut forward, r));
        let mut backward = BTreeMap::new();
        rounds.iter().rev().for_each(|r| fold(&mut backward, r));
        assert_eq!(forward, backward);
        assert_eq!(
            forward["a"],
            Reputation {
                total: Hundredths(950),
                rounds: 3
            }
        );
    }
}

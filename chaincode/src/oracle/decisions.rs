//! Two-org decisions on the committee: the oracle org's admin proposes `RegisterOracle` and
//! `SetOracleMode` ([`CommitteeChange`]), and only the users' admin's `ApproveCommitteeChange`
//! makes one take effect, so the org that runs the oracle nodes never seats a quorum alone.
//!
//! Invariants: a proposal is checked when proposed and checked again, against the state of the
//! moment, when approved (the same handler runs at both [`Stage`]s; it writes its effect only at
//! [`Stage::Apply`]); a newer proposal about a subject replaces the older one; an approval or a
//! rejection closes the proposal it names.
//!
//! Keys: `committeeChange/{subject}`.

use crate::contract::{decode, decoded_all, json, Args, Outcome};
use crate::identity::require;
use crate::ledger::{composite_key, TxContext, WriteSet};
use crate::refuse;
use skillchain_api::committee::CommitteeChange;
use skillchain_api::identity::{Caller, ORACLE_ADMIN, USERS_ADMIN};
use skillchain_api::planner::MAX_REASON_BYTES;

const COMMITTEE_CHANGE: &str = "committeeChange";

fn key(subject: &str) -> String {
    composite_key(COMMITTEE_CHANGE, &[subject])
}

/// Where a committee handler runs: proposed by the oracle org's admin, or applied on the users'
/// admin's approval of what `proposed_by` proposed.
pub enum Stage {
    Propose,
    Apply {
        proposed_by: String,
        approved_by: String,
    },
}

impl Stage {
    /// Refuses a proposal by anyone but the oracle org's admin (`action` completes "only … may").
    pub fn check_caller(&self, caller: &Caller, action: &str) -> Outcome<()> {
        match self {
            Stage::Propose => require(caller, ORACLE_ADMIN, action),
            Stage::Apply { .. } => Ok(()),
        }
    }
}

/// Stores the proposal of `function(args)` about `subject` by `caller`; its record.
pub async fn propose(
    ledger: &dyn TxContext,
    subject: String,
    function: &str,
    args: &[Vec<u8>],
    caller: &Caller,
) -> Outcome<Vec<u8>> {
    let change = CommitteeChange {
        subject,
        function: function.to_string(),
        args: args
            .iter()
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect(),
        proposed_by: caller.name(),
        proposed_at: ledger.clocks()?.stamped,
    };
    let mut writes = WriteSet::default();
    writes.put_json(key(&change.subject), &change);
    writes.flush(ledger).await?;
    json(&change)
}

/// The open proposal about `subject`.
pub async fn open(ledger: &dyn TxContext, subject: &str) -> Outcome<CommitteeChange> {
    match ledger.get_state(&key(subject)).await? {
        Some(bytes) => decode("committee change", &bytes),
        None => refuse!(
            "no change of the committee about {subject:?} is open (GetCommittee lists the pending ones)"
        ),
    }
}

/// Deletes the proposal about `subject`, after its approval has been applied.
pub async fn close(ledger: &dyn TxContext, subject: &str) -> Outcome<()> {
    let mut writes = WriteSet::default();
    writes.delete(key(subject));
    Ok(writes.flush(ledger).await?)
}

/// Every open proposal, by subject.
pub async fn pending(ledger: &dyn TxContext) -> Outcome<Vec<CommitteeChange>> {
    decoded_all(ledger, COMMITTEE_CHANGE, &[], "committee change").await
}

/// The users' admin, who alone approves or rejects a committee change.
pub fn require_approver(caller: &Caller, action: &str) -> Outcome<()> {
    require(caller, USERS_ADMIN, action)
}

/// RejectCommitteeChange(subject, reason): the users' admin closes a proposal without applying
/// it; the answer carries the reason (the oracle org's admin may propose again).
pub async fn reject(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["subject", "reason"])?;
    require_approver(&ledger.caller()?, "reject a change of the oracle committee")?;
    let subject = a.text(0, "subject")?.trim();
    let reason = a.text(1, "reason")?.trim();
    if reason.is_empty() || reason.len() > MAX_REASON_BYTES {
        refuse!("the reason must be 1 to {MAX_REASON_BYTES} bytes: say why the change is rejected");
    }
    let change = open(ledger, subject).await?;
    close(ledger, subject).await?;
    json(&serde_json::json!({"rejected": change, "reason": reason}))
}

//! Submitting until the outcome is settled. A submission that loses an MVCC race, or meets a
//! peer a block behind the other org's, or a connection that drops, did not commit (or may
//! not have: Fabric's transaction ids make a replay of the same proposal harmless, and every
//! contract refuses a second try of what committed) and is tried again; a refusal is final.
//! [`Attempts`] counts and paces the tries of a loop that does more than submit (the daemon
//! rebuilds its report before each); [`submit_settled`] is the plain case.

use crate::channel::Channel;
use crate::error::CallError;
use crate::follow::Backoff;
use skillchain_api::committee::CommitteeChange;
use skillchain_api::oracle::APPROVE_COMMITTEE_CHANGE;

/// The tries of one submission: at most `max`, with a [`Backoff`] between them.
#[derive(Debug, Clone)]
pub struct Attempts {
    made: u32,
    max: u32,
    backoff: Backoff,
}

impl Attempts {
    pub fn new(max: u32, backoff: Backoff) -> Attempts {
        Attempts {
            made: 1,
            max,
            backoff,
        }
    }

    /// The number of the attempt under way, from 1.
    pub fn number(&self) -> u32 {
        self.made
    }

    /// After attempt [`Attempts::number`] failed with `error`: whether to try again (the error
    /// is a conflict or transient, and attempts remain), having waited the backoff if so.
    pub async fn again(&mut self, error: &CallError) -> bool {
        if error.is_refused() || self.made >= self.max {
            return false;
        }
        self.backoff.pause().await;
        self.made += 1;
        true
    }
}

/// Submits `chaincode.function(args)` until it commits or is refused, at most `max` times; the
/// last outcome.
pub async fn submit_settled(
    channel: &dyn Channel,
    max: u32,
    chaincode: &str,
    function: &str,
    args: &[&str],
) -> Result<Vec<u8>, CallError> {
    submit_while(channel, max, (chaincode, function, args), |_| true).await
}

/// How often a person's submission that did not commit is submitted again for them.
pub const PERSON_TRIES: u32 = 5;

/// Submits `chaincode.function(args)` for a person, again (at most [`PERSON_TRIES`] times) while
/// it certainly did not commit: invalidated by a read conflict (a requester's SubmitIntent
/// collides with the planning of its own earlier requests, whose keys its quota reads), or failed
/// before anything was ordered (the endorsement: the orgs' peers a block apart, a peer
/// restarting). Submitting it again is then what its sender would do. Never again after a
/// transient failure that may have committed ([`CallError::may_have_committed`]): the person
/// looks first.
pub async fn submit_for_a_person(
    channel: &dyn Channel,
    chaincode: &str,
    function: &str,
    args: &[&str],
) -> Result<Vec<u8>, CallError> {
    let uncommitted =
        |e: &CallError| e.is_conflict() || (e.is_transient() && !e.may_have_committed());
    submit_while(
        channel,
        PERSON_TRIES,
        (chaincode, function, args),
        uncommitted,
    )
    .await
}

/// Submits `(chaincode, function, args)` until it commits, is refused, fails in a way `again`
/// does not retry, or `max` attempts were made; the last outcome.
async fn submit_while(
    channel: &dyn Channel,
    max: u32,
    (chaincode, function, args): (&str, &str, &[&str]),
    again: impl Fn(&CallError) -> bool,
) -> Result<Vec<u8>, CallError> {
    let mut attempts = Attempts::new(max, Backoff::resubmit());
    loop {
        match channel.submit(chaincode, function, args).await {
            Err(e) if again(&e) && attempts.again(&e).await => {
                tracing::debug!(function, attempt = attempts.number(), error = %e, "submitting again")
            }
            settled => return settled,
        }
    }
}

/// A change of the oracle committee (`RegisterOracle`, `SetOracleMode`) as the two orgs make it:
/// `function(args)` proposed on the oracle org's admin's channel, then approved on the users'
/// admin's (`ApproveCommitteeChange` of the subject the proposal answers), each submitted until
/// it settles ([`submit_settled`]); the approval's answer.
pub async fn committee_change(
    [oracle_admin, users_admin]: [&dyn Channel; 2],
    (max, chaincode): (u32, &str),
    function: &str,
    args: &[&str],
) -> Result<Vec<u8>, CallError> {
    let proposed = submit_settled(oracle_admin, max, chaincode, function, args).await?;
    let change: CommitteeChange = serde_json::from_slice(&proposed)
        .map_err(|e| CallError::unreadable(function, format!("no committee change ({e})")))?;
    // The users' admin's peer may not have the proposal's block yet when the oracle admin's
    // peer reported it committed: its refusal that nothing is open is asked again a few times.
    let mut tries = 0;
    loop {
        tries += 1;
        let approved = submit_settled(
            users_admin,
            max,
            chaincode,
            APPROVE_COMMITTEE_CHANGE,
            &[&change.subject],
        )
        .await;
        match approved {
            Err(e) if e.refusal().is_some_and(|m| m.contains(NOT_OPEN)) && tries < max => {
                tokio::time::sleep(std::time::Duration::from_millis(500)).await
            }
            settled => return settled,
        }
    }
}

/// How the oracle contract begins its refusal of an approval of no open change.
const NOT_OPEN: &str = "no change of the committee about";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::{ErrorKind, Stage};
    use std::time::Duration;

    #[tokio::test]
    async fn conflicts_and_transients_are_tried_again_a_refusal_and_the_last_try_are_final() {
        tokio::time::pause();
        let mut attempts = Attempts::new(
            3,
            Backoff::new(Duration::from_secs(1), Duration::from_secs(1)),
        );
        let failed = |kind| CallError::new(Stage::Endorse, kind, "oracle.SubmitPlan", "test");
        assert!(attempts.again(&failed(ErrorKind::Conflict)).await);
        assert_eq!(attempts.number(), 2);
        assert!(!attempts.again(&failed(ErrorKind::Refused)).await);
        assert!(attempts.again(&failed(ErrorKind::Transient)).await);
        assert_eq!(attempts.number(), 3);
        assert!(
            !attempts.again(&failed(ErrorKind::Transient)).await,
            "the last attempt is the last"
        );
    }
}

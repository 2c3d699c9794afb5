//! The planner's roster handlers: proposing, approving and withdrawing a change of the roster of
//! member orgs ([`skillchain_api::roster`]: who must approve what), and the roster itself.
//!
//! Invariants: every step is its own admin's transaction, and a change takes effect in the
//! transaction of the approval that completes it, never before; an org's approval counts once;
//! retiring a vendor takes each of its robots out of service in that same transaction and hands
//! the steps they held or waited for back to the other instances of their types
//! ([`Scheduler::retire`]).

use super::cache::Scheduler;
use super::keys::{roster_proposal_key, ROBOT_KEY, ROSTER_PROPOSAL};
use crate::contract::{check_id, decode, decoded_all, json, Args, Outcome, Refusal};
use crate::ledger::{TxContext, WriteSet};
use crate::refuse;
use crate::roster::{members, roster_key, RosterAt};
use skillchain_api::identity::Caller;
use skillchain_api::planner::Robot;
use skillchain_api::roster::{
    approvers, missing_approvals, Member, PendingProposal, RosterChange, RosterProposal,
    RosterUpdate, RosterView,
};

/// Largest `changeJson` of `ProposeRosterChange`.
pub const MAX_CHANGE_JSON_BYTES: usize = 4 << 10;
/// Most orgs a roster may name.
pub const MAX_MEMBERS: usize = 32;

fn require_admin(caller: &Caller, action: &str) -> Outcome<()> {
    if caller.role() == Some("admin") {
        return Ok(());
    }
    refuse!(
        "caller {} {}; only an org's admin may {action}",
        caller.name(),
        caller.role_text()
    )
}

async fn open_proposal(ledger: &dyn TxContext, subject: &str) -> Outcome<Option<RosterProposal>> {
    match ledger.get_state(&roster_proposal_key(subject)).await? {
        Some(bytes) => decode("roster proposal", &bytes).map(Some),
        None => Ok(None),
    }
}

async fn existing_proposal(ledger: &dyn TxContext, subject: &str) -> Outcome<RosterProposal> {
    open_proposal(ledger, subject).await?.ok_or_else(|| {
        Refusal(format!(
            "no change of the roster about {subject:?} is open (GetRoster lists the open ones)"
        ))
    })
}

/// Refuses a change that cannot apply to `members`.
fn check_change(members: &[Member], change: &RosterChange, caller: &Caller) -> Outcome<()> {
    let is_member = |msp: &str| members.iter().any(|m| m.msp == msp);
    match change {
        RosterChange::Found { members: founding } => {
            if !members.is_empty() {
                refuse!("the roster is founded already; propose to admit or retire one org");
            }
            if founding.is_empty() || founding.len() > MAX_MEMBERS {
                refuse!("a founding names 1 to {MAX_MEMBERS} orgs");
            }
            for (i, m) in founding.iter().enumerate() {
                check_id("the MSP id", &m.msp)?;
                if founding[..i].iter().any(|o| o.msp == m.msp) {
                    refuse!("the founding names {} twice", m.msp);
                }
            }
            if !founding.iter().any(|m| m.msp == caller.msp_id) {
                refuse!(
                    "caller {} is of an org the founding does not name; only an admin of a founding org may propose it",
                    caller.name()
                );
            }
        }
        RosterChange::Admit { msp, .. } | RosterChange::Retire { msp } => {
            if members.is_empty() {
                refuse!("the roster is not founded yet; propose {{\"kind\":\"found\",\"members\":[…]}} first");
            }
            if !is_member(&caller.msp_id) {
                refuse!(
                    "caller {} is not from a member org; only a member's admin may propose a change of the roster",
                    caller.name()
                );
            }
            check_id("the MSP id", msp)?;
            match change {
                RosterChange::Admit { .. } if is_member(msp) => {
                    refuse!("{msp} is a member already")
                }
                RosterChange::Admit { .. } if members.len() >= MAX_MEMBERS => {
                    refuse!("the roster names {MAX_MEMBERS} orgs, the most it may")
                }
                RosterChange::Retire { .. } if !is_member(msp) => {
                    refuse!("{msp} is not a member")
                }
                RosterChange::Retire { .. } if members.len() == 1 => {
                    refuse!("{msp} is the only member; a roster is never left empty")
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// Stores the proposal, or applies it when it has the approvals it needs.
async fn settle(
    ledger: &dyn TxContext,
    current: Vec<Member>,
    proposal: RosterProposal,
) -> Outcome<Vec<u8>> {
    let subject = proposal.change.subject().to_string();
    let mut writes = WriteSet::default();
    if let Some(needs) = missing_approvals(&current, &proposal.change, &proposal.approvals) {
        writes.put_json(roster_proposal_key(&subject), &proposal);
        writes.flush(ledger).await?;
        return json(&RosterUpdate {
            proposal,
            roster: None,
            needs: Some(needs),
            robots_retired: Vec::new(),
        });
    }
    let mut roster = current;
    let mut robots_retired = Vec::new();
    match &proposal.change {
        RosterChange::Found { members } => roster = members.clone(),
        RosterChange::Admit { msp, vendor } => roster.push(Member {
            msp: msp.clone(),
            vendor: *vendor,
        }),
        RosterChange::Retire { msp } => {
            roster.retain(|m| &m.msp != msp);
            robots_retired = retire_robots(ledger, msp, &proposal).await?;
        }
    }
    writes.delete(roster_proposal_key(&subject));
    writes.put_json(roster_key(), &roster);
    writes.flush(ledger).await?;
    json(&RosterUpdate {
        proposal,
        roster: Some(roster),
        needs: None,
        robots_retired,
    })
}

/// Takes every robot of the retired org `msp` out of service ([`Scheduler::retire`]).
async fn retire_robots(
    ledger: &dyn TxContext,
    msp: &str,
    proposal: &RosterProposal,
) -> Outcome<Vec<String>> {
    let mut s = Scheduler::new(ledger)?;
    let reason = format!(
        "its vendor {msp} was retired from the roster (proposed by {})",
        proposal.proposed_by
    );
    let mut retired = Vec::new();
    for (_, bytes) in ledger.get_by_partial_key(ROBOT_KEY, &[]).await? {
        let robot: Robot = decode("robot", &bytes)?;
        if robot.org == msp {
            s.retire(&robot.id, &reason).await?;
            retired.push(robot.id);
        }
    }
    s.commit().await?;
    Ok(retired)
}

/// ProposeRosterChange(changeJson): an admin proposes a change ([`RosterChange`]); its own
/// org's approval is counted at once.
pub(super) async fn propose(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["changeJson"])?;
    let caller = ledger.caller()?;
    require_admin(&caller, "propose a change of the roster")?;
    let change: RosterChange = serde_json::from_str(a.json_text(
        0,
        "changeJson",
        MAX_CHANGE_JSON_BYTES,
    )?)
    .map_err(|e| {
        Refusal(format!(
            "changeJson is not {{\"kind\":\"found\",\"members\":[{{\"msp\":…,\"vendor\":true}}]}}, {{\"kind\":\"admit\",\"msp\":…,\"vendor\":true}} or {{\"kind\":\"retire\",\"msp\":…}}: {e}"
        ))
    })?;
    let current = members(ledger, RosterAt::Own).await?;
    check_change(&current, &change, &caller)?;
    if let Some(open) = open_proposal(ledger, change.subject()).await? {
        refuse!(
            "a change about {} is open already ({}, proposed by {}); approve it, or its proposer withdraws it (WithdrawRosterChange)",
            change.subject(),
            open.change.described(),
            open.proposed_by
        );
    }
    let proposal = RosterProposal {
        change,
        proposed_by: caller.name(),
        proposer_msp: caller.msp_id.clone(),
        proposed_at: ledger.clocks()?.stamped,
        approvals: vec![caller.msp_id.clone()],
    };
    settle(ledger, current, proposal).await
}

/// ApproveRosterChange(subject): an admin of an org whose approval counts approves the open
/// change about `subject` (an org's MSP id, or `founding`).
pub(super) async fn approve(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["subject"])?;
    let caller = ledger.caller()?;
    require_admin(&caller, "approve a change of the roster")?;
    let mut proposal = existing_proposal(ledger, a.text(0, "subject")?.trim()).await?;
    let current = members(ledger, RosterAt::Own).await?;
    let approvers = approvers(&current, &proposal.change);
    if !approvers.contains(&caller.msp_id) {
        refuse!(
            "caller {} is of an org whose approval does not count for \"{}\"; it is {}'s to approve",
            caller.name(),
            proposal.change.described(),
            approvers.join(", ")
        );
    }
    if proposal.approvals.contains(&caller.msp_id) {
        refuse!(
            "{} approved \"{}\" already",
            caller.msp_id,
            proposal.change.described()
        );
    }
    proposal.approvals.push(caller.msp_id.clone());
    settle(ledger, current, proposal).await
}

/// WithdrawRosterChange(subject): the proposing org's admin takes its open change back.
pub(super) async fn withdraw(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    let a = Args::expect(args, &["subject"])?;
    let caller = ledger.caller()?;
    require_admin(&caller, "withdraw a change of the roster")?;
    let proposal = existing_proposal(ledger, a.text(0, "subject")?.trim()).await?;
    if proposal.proposer_msp != caller.msp_id {
        refuse!(
            "\"{}\" was proposed by {}; only an admin of {} may withdraw it",
            proposal.change.described(),
            proposal.proposed_by,
            proposal.proposer_msp
        );
    }
    let mut writes = WriteSet::default();
    writes.delete(roster_proposal_key(proposal.change.subject()));
    writes.flush(ledger).await?;
    json(&proposal)
}

/// GetRoster(): the members and the open proposals, to anyone (the oracle asks it of every
/// call it opens to members).
pub(super) async fn get_roster(ledger: &dyn TxContext, args: &[Vec<u8>]) -> Outcome<Vec<u8>> {
    Args::expect(args, &[])?;
    let members = members(ledger, RosterAt::Own).await?;
    let stored: Vec<RosterProposal> =
        decoded_all(ledger, ROSTER_PROPOSAL, &[], "roster proposal").await?;
    let proposals = stored
        .into_iter()
        .map(|proposal| {
            let needs = missing_approvals(&members, &proposal.change, &proposal.approvals)
                .unwrap_or_default();
            PendingProposal { proposal, needs }
        })
        .collect();
    json(&RosterView { members, proposals })
}

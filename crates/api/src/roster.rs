//! The roster: which orgs are members of SkillChain's contracts and which of them are robot
//! vendors. It lives in the planner's state (no contract holds a list of MSP ids) and changes
//! only by a proposal that other members approve, each step a transaction of its own admin.
//!
//! # Rules ([`missing_approvals`])
//! - **Founding** (no roster yet): one admin of an org the founding list names proposes it;
//!   it takes effect once every org it names has approved.
//! - **Admitting or retiring** an org: an admin of a member proposes; it takes effect once a
//!   majority of the members (more than half, the proposer counted) approved, the users' org
//!   ([`USERS_MSP`]) among them while it is a member: the orgs whose work runs on the robots
//!   always have a say in who may run it. The org being retired needs not approve.
//! - One open proposal per subject (an org, or the founding); the proposing org's admin may
//!   withdraw it.

use crate::identity::USERS_MSP;
use crate::time::Timestamp;
use serde::{Deserialize, Serialize};

pub const GET_ROSTER: &str = "GetRoster";
pub const PROPOSE_ROSTER_CHANGE: &str = "ProposeRosterChange";
pub const APPROVE_ROSTER_CHANGE: &str = "ApproveRosterChange";
pub const WITHDRAW_ROSTER_CHANGE: &str = "WithdrawRosterChange";

/// The subject of a founding proposal (any other proposal's subject is its org's MSP id).
pub const FOUNDING: &str = "founding";

/// A member org: its MSP id and whether it is a robot vendor (its admin registers robots and
/// its robots do steps).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Member {
    pub msp: String,
    #[serde(default)]
    pub vendor: bool,
}

/// What a proposal changes: `{"kind":"found","members":[…]}`, `{"kind":"admit","msp":…,
/// "vendor":true}` or `{"kind":"retire","msp":…}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "camelCase", deny_unknown_fields)]
pub enum RosterChange {
    Found {
        members: Vec<Member>,
    },
    Admit {
        msp: String,
        #[serde(default)]
        vendor: bool,
    },
    Retire {
        msp: String,
    },
}

impl RosterChange {
    /// What the proposal is about: [`FOUNDING`], or the org admitted or retired.
    pub fn subject(&self) -> &str {
        match self {
            RosterChange::Found { .. } => FOUNDING,
            RosterChange::Admit { msp, .. } | RosterChange::Retire { msp } => msp,
        }
    }

    /// "found the roster FleetMSP (vendor), UsersMSP", "admit Fleet2MSP as a vendor", "retire
    /// Fleet2MSP": how messages name it.
    pub fn described(&self) -> String {
        match self {
            RosterChange::Found { members } => format!(
                "found the roster {}",
                members
                    .iter()
                    .map(Member::described)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            RosterChange::Admit { msp, vendor: true } => format!("admit {msp} as a vendor"),
            RosterChange::Admit { msp, .. } => format!("admit {msp}"),
            RosterChange::Retire { msp } => format!("retire {msp}"),
        }
    }
}

impl Member {
    fn described(&self) -> String {
        match self.vendor {
            true => format!("{} (vendor)", self.msp),
            false => self.msp.clone(),
        }
    }
}

/// An open proposal, stored under its subject until it takes effect or is withdrawn.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RosterProposal {
    pub change: RosterChange,
    /// The proposing admin, `admin@FleetMSP`.
    pub proposed_by: String,
    pub proposer_msp: String,
    pub proposed_at: Timestamp,
    /// The orgs whose admins approved, in the order they did (the proposer's first).
    pub approvals: Vec<String>,
}

/// `GetRoster`'s answer: the members (empty before the founding) and the open proposals, with
/// what each still needs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RosterView {
    pub members: Vec<Member>,
    pub proposals: Vec<PendingProposal>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct PendingProposal {
    #[serde(flatten)]
    pub proposal: RosterProposal,
    /// What approval it still needs, in words.
    pub needs: String,
}

/// What `ProposeRosterChange` and `ApproveRosterChange` answer: the proposal, and the roster
/// when the change took effect in that transaction.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RosterUpdate {
    pub proposal: RosterProposal,
    /// `None` while approvals are missing (then `needs` says which).
    pub roster: Option<Vec<Member>>,
    pub needs: Option<String>,
    /// The robots a retirement took out of service.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robots_retired: Vec<String>,
}

/// The orgs whose admins may approve `change` under `members` (the current roster).
pub fn approvers(members: &[Member], change: &RosterChange) -> Vec<String> {
    match change {
        RosterChange::Found { members } => members.iter().map(|m| m.msp.clone()).collect(),
        RosterChange::Retire { msp } => members
            .iter()
            .filter(|m| &m.msp != msp)
            .map(|m| m.msp.clone())
            .collect(),
        RosterChange::Admit { .. } => members.iter().map(|m| m.msp.clone()).collect(),
    }
}

/// What `change` still needs with `approvals` under `members`, in words; `None` once it may
/// take effect (the rules of the module documentation).
pub fn missing_approvals(
    members: &[Member],
    change: &RosterChange,
    approvals: &[String],
) -> Option<String> {
    let approvers = approvers(members, change);
    let missing: Vec<&str> = approvers
        .iter()
        .filter(|a| !approvals.contains(a))
        .map(String::as_str)
        .collect();
    if let RosterChange::Found { .. } = change {
        return (!missing.is_empty()).then(|| {
            format!(
                "the approval of every org it names; missing: {}",
                missing.join(", ")
            )
        });
    }
    let approved = approvers.len() - missing.len();
    let majority = members.len() / 2 + 1;
    let users_missing = missing.contains(&USERS_MSP);
    if approved >= majority && !users_missing {
        return None;
    }
    let mut needs = format!(
        "a majority of the {} members ({majority}), {approved} so far",
        members.len()
    );
    if approvers.iter().any(|a| a == USERS_MSP) {
        needs.push_str(&format!(", {USERS_MSP} among them"));
    }
    needs.push_str(&format!("; not yet approved by {}", missing.join(", ")));
    Some(needs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roster(orgs: &[(&str, bool)]) -> Vec<Member> {
        orgs.iter()
            .map(|(msp, vendor)| Member {
                msp: msp.to_string(),
                vendor: *vendor,
            })
            .collect()
    }

    fn orgs(names: &[&str]) -> Vec<String> {
        names.iter().map(|n| n.to_string()).collect()
    }

    const THREE: [(&str, bool); 3] = [
        ("FleetMSP", true),
        ("UsersMSP", false),
        ("OracleMSP", false),
    ];

    #[test]
    fn founding_needs_every_org_it_names() {
        let change = RosterChange::Found {
            members: roster(&THREE),
        };
        let needs = missing_approvals(&[], &change, &orgs(&["FleetMSP", "UsersMSP"])).unwrap();
        assert!(needs.ends_with("missing: OracleMSP"), "{needs}");
        let all = orgs(&["FleetMSP", "UsersMSP", "OracleMSP"]);
        assert_eq!(missing_approvals(&[], &change, &all), None);
    }

    #[test]
    fn admitting_needs_a_majority_with_the_users_org() {
        let members = roster(&THREE);
        let change = RosterChange::Admit {
            msp: "Fleet2MSP".into(),
            vendor: true,
        };
        // A majority of three without the users is not enough.
        let needs =
            missing_approvals(&members, &change, &orgs(&["FleetMSP", "OracleMSP"])).unwrap();
        assert!(needs.contains("UsersMSP among them"), "{needs}");
        assert!(needs.ends_with("not yet approved by UsersMSP"), "{needs}");
        assert_eq!(
            missing_approvals(&members, &change, &orgs(&["FleetMSP", "UsersMSP"])),
            None
        );
        assert!(missing_approvals(&members, &change, &orgs(&["UsersMSP"])).is_some());
    }

    #[test]
    fn the_retired_org_needs_not_approve_but_counts_in_the_majority() {
        let members = roster(&[
            ("FleetMSP", true),
            ("UsersMSP", false),
            ("OracleMSP", false),
            ("Fleet2MSP", true),
        ]);
        let change = RosterChange::Retire {
            msp: "Fleet2MSP".into(),
        };
        assert!(approvers(&members, &change)
            .iter()
            .all(|a| a != "Fleet2MSP"));
        // Three of four: a majority, without the retired org.
        let two = orgs(&["FleetMSP", "UsersMSP"]);
        assert!(missing_approvals(&members, &change, &two).is_some());
        let three = orgs(&["FleetMSP", "UsersMSP", "OracleMSP"]);
        assert_eq!(missing_approvals(&members, &change, &three), None);
    }

    #[test]
    fn changes_read_and_write_as_documented() {
        let change: RosterChange =
            serde_json::from_str(r#"{"kind":"admit","msp":"Fleet2MSP","vendor":true}"#).unwrap();
        assert_eq!(change.subject(), "Fleet2MSP");
        assert_eq!(change.described(), "admit Fleet2MSP as a vendor");
        assert!(serde_json::from_str::<RosterChange>(r#"{"kind":"crown","msp":"X"}"#).is_err());
        assert!(serde_json::from_str::<RosterChange>(
            r#"{"kind":"retire","msp":"X","vendor":true}"#
        )
        .is_err());
    }
}

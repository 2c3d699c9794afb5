//! Who the members are: the roster ([`skillchain_api::roster`]) kept in the planner's state, and
//! the refusals of callers whose org is not on it, or is on it but no robot vendor. The planner
//! reads the roster from its own state; the oracle asks the planner (`GetRoster`), so one roster
//! serves both contracts and neither holds a list of MSP ids. How it changes:
//! [`crate::planner`]'s roster handlers.

use crate::contract::{call_chaincode_json, decode, name_list, Outcome};
use crate::ledger::{composite_key, TxContext};
use crate::refuse;
use skillchain_api::identity::Caller;
use skillchain_api::roster::{Member, RosterView, GET_ROSTER};

/// The key of the roster (a list of [`Member`]s) in the planner's state.
pub(crate) fn roster_key() -> String {
    composite_key("roster", &[])
}

/// Where a contract reads the roster.
#[derive(Debug, Clone, Copy)]
pub enum RosterAt<'a> {
    /// In its own state: the planner.
    Own,
    /// From the planner chaincode deployed under this name.
    Planner(&'a str),
}

/// The members, empty before the founding.
pub async fn members(ledger: &dyn TxContext, at: RosterAt<'_>) -> Outcome<Vec<Member>> {
    match at {
        RosterAt::Own => match ledger.get_state(&roster_key()).await? {
            Some(bytes) => decode("roster", &bytes),
            None => Ok(Vec::new()),
        },
        RosterAt::Planner(planner) => {
            let view: RosterView = call_chaincode_json(
                ledger,
                planner,
                GET_ROSTER,
                &[],
                (
                    &format!("the {planner} chaincode did not answer the roster of member orgs"),
                    &format!("the {planner} chaincode's roster is unreadable"),
                ),
            )
            .await?;
            Ok(view.members)
        }
    }
}

fn msp_list(members: &[Member]) -> String {
    name_list(members.iter().map(|m| m.msp.as_str()))
}

/// Refuses unless the caller's org is on the roster; the members when it is.
pub async fn require_member(ledger: &dyn TxContext, at: RosterAt<'_>) -> Outcome<Vec<Member>> {
    let caller = ledger.caller()?;
    let members = members(ledger, at).await?;
    if members.is_empty() {
        refuse!(
            "the roster of member orgs is not founded yet: an admin of one founding org proposes it (`skillchain members found`, planner ProposeRosterChange {{\"kind\":\"found\",\"members\":[…]}}) and each org it names approves"
        );
    }
    if members.iter().any(|m| m.msp == caller.msp_id) {
        return Ok(members);
    }
    refuse!(
        "caller {} is not from a member org (the roster names {})",
        caller.name(),
        msp_list(&members)
    )
}

/// Refuses unless the caller has one of `roles` (`robot`, `admin`) in an org the roster names
/// a robot vendor; which of the vendors' robots it may act for,
/// [`require_owner`](crate::identity::require_owner) says.
pub async fn require_vendor(
    ledger: &dyn TxContext,
    caller: &Caller,
    roles: &[&str],
    action: &str,
) -> Outcome<()> {
    let members = members(ledger, RosterAt::Own).await?;
    let vendor = members.iter().any(|m| m.vendor && m.msp == caller.msp_id);
    if vendor && roles.iter().any(|role| caller.role() == Some(role)) {
        return Ok(());
    }
    let roles: Vec<String> = roles
        .iter()
        .map(|role| format!("{} {role}", if *role == "admin" { "an" } else { "a" }))
        .collect();
    let vendors: Vec<&str> = members
        .iter()
        .filter(|m| m.vendor)
        .map(|m| m.msp.as_str())
        .collect();
    let vendors = match vendors.is_empty() {
        true => "a robot vendor (the roster names none yet)".to_string(),
        false => format!("{} (the roster's robot vendors)", vendors.join(" or ")),
    };
    refuse!(
        "caller {} {}; only {} of {vendors} may {action}",
        caller.name(),
        caller.role_text(),
        roles.join(" or "),
    )
}

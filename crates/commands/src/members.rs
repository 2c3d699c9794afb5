//! The roster commands (`members`, `members found|admit|retire|approve|withdraw`) and the ones
//! its rules open to members: a requester's `intent cancel`, a vendor's `robots grant`. Each is
//! one planner transaction of the caller's own identity; the rules are the chaincode's.

use crate::commands::LedgerCommands;
use crate::render;
use crate::seam::{Chaincode, CommandLedger};
use anyhow::{bail, Context, Result};
use serde_json::Value;
use skillchain_api::planner::{CANCEL_JOB, SET_ROBOT_TYPE_GRANT};
use skillchain_api::roster::{
    Member, RosterChange, RosterUpdate, RosterView, APPROVE_ROSTER_CHANGE, GET_ROSTER,
    PROPOSE_ROSTER_CHANGE, WITHDRAW_ROSTER_CHANGE,
};

/// `FleetMSP:vendor` or `UsersMSP`, as `members found` takes them.
pub fn parse_member(text: &str) -> Result<Member> {
    let (msp, vendor) = match text.split_once(':') {
        Some((msp, "vendor")) => (msp, true),
        Some((_, other)) => {
            bail!("{text:?}: after the MSP id only :vendor may follow, not :{other}")
        }
        None => (text, false),
    };
    if msp.is_empty() {
        bail!("{text:?} names no MSP id");
    }
    Ok(Member {
        msp: msp.to_string(),
        vendor,
    })
}

impl<L: CommandLedger> LedgerCommands<L> {
    /// `members`: the roster and its open changes.
    pub async fn members(&self) -> Result<String> {
        let view: RosterView = self
            .evaluate_as(Chaincode::Planner, GET_ROSTER, &[])
            .await?;
        Ok(render::roster(&view))
    }

    /// `members found|admit|retire`: proposes `change` as this identity's org's admin.
    pub async fn propose_roster_change(&self, change: &RosterChange) -> Result<String> {
        let json = serde_json::to_string(change).context("a roster change serialises")?;
        let update: RosterUpdate = self
            .submit_as(Chaincode::Planner, PROPOSE_ROSTER_CHANGE, &[&json])
            .await?;
        Ok(render::roster_update(&update))
    }

    /// `members approve SUBJECT`: this org's approval of the open change about `subject` (an
    /// MSP id, or `founding`).
    pub async fn approve_roster_change(&self, subject: &str) -> Result<String> {
        let update: RosterUpdate = self
            .submit_as(Chaincode::Planner, APPROVE_ROSTER_CHANGE, &[subject])
            .await?;
        Ok(render::roster_update(&update))
    }

    /// `members withdraw SUBJECT`: takes back this org's open change about `subject`.
    pub async fn withdraw_roster_change(&self, subject: &str) -> Result<String> {
        let _: Value = self
            .submit_as(Chaincode::Planner, WITHDRAW_ROSTER_CHANGE, &[subject])
            .await?;
        Ok(format!("withdrawn: the open change about {subject}\n"))
    }

    /// `intent cancel ID --reason R`: ends the requester's RUNNING job.
    pub async fn cancel_job(&self, request_id: &str, reason: &str) -> Result<String> {
        let _: Value = self
            .submit_as(Chaincode::Planner, CANCEL_JOB, &[request_id, reason])
            .await?;
        Ok(format!(
            "cancelled: job {request_id} is FAILED ({reason})\n"
        ))
    }

    /// `robots grant TYPE MSP [--revoke]`: lets vendor `msp` register instances of this
    /// vendor's robot type, or no longer.
    pub async fn grant_robot_type(
        &self,
        robot_type: &str,
        msp: &str,
        granted: bool,
    ) -> Result<String> {
        let flag = if granted { "true" } else { "false" };
        let _: Value = self
            .submit_as(
                Chaincode::Planner,
                SET_ROBOT_TYPE_GRANT,
                &[robot_type, msp, flag],
            )
            .await?;
        Ok(match granted {
            true => format!("{msp} may register instances of robot type {robot_type}\n"),
            false => format!("{msp} may no longer register instances of robot type {robot_type}\n"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn members_read_as_msp_and_vendor() {
        assert_eq!(
            parse_member("FleetMSP:vendor").unwrap(),
            Member {
                msp: "FleetMSP".into(),
                vendor: true
            }
        );
        assert_eq!(
            parse_member("UsersMSP").unwrap(),
            Member {
                msp: "UsersMSP".into(),
                vendor: false
            }
        );
        assert!(parse_member("FleetMSP:robot")
            .unwrap_err()
            .to_string()
            .contains("only :vendor"));
        assert!(parse_member(":vendor").is_err());
    }
}

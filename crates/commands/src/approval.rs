//! `intent approve ID` and `intent reject ID --reason R`: the requester's answer to a plan that
//! waits for approval (oracle ApproveIntent, RejectIntent), said as what became of the request.

use crate::commands::LedgerCommands;
use crate::seam::{Chaincode, CommandLedger};
use skillchain_api::events::PlanCommitted;
use skillchain_api::oracle::{self, Request, RequestStatus};

impl<L: CommandLedger> LedgerCommands<L> {
    /// `intent approve ID`: the plan becomes the job; what was assigned at once.
    pub async fn approve(&self, id: &str) -> anyhow::Result<String> {
        let committed: PlanCommitted = self
            .submit_as(Chaincode::Oracle, oracle::APPROVE_INTENT, &[id])
            .await?;
        let mut out = format!(
            "approved: request {id} runs its plan {} (winner {})\n",
            committed.plan, committed.winner
        );
        for a in &committed.job.assignments {
            out += &format!(
                "step {} {}:{} assigned to {}\n",
                a.step_index, a.robot_type, a.skill, a.robot_id
            );
        }
        Ok(out)
    }

    /// `intent reject ID --reason R`: the request planned again with the reason, or (the second
    /// time) failed with it.
    pub async fn reject(&self, id: &str, reason: &str) -> anyhow::Result<String> {
        let request: Request = self
            .submit_as(Chaincode::Oracle, oracle::REJECT_INTENT, &[id, reason])
            .await?;
        Ok(match request.status {
            RequestStatus::Failed => format!(
                "rejected: request {id} is FAILED ({})\n",
                request.fail_reason.as_deref().unwrap_or(reason)
            ),
            _ => format!(
                "rejected: request {id} is planned again with your reason, until {}; `skillchain intent show {id}` shows the new plan once it is ready\n",
                request.expires_at
            ),
        })
    }
}

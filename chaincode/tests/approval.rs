//! The requester's approval of a plan (issue #33 item 4) over the in-memory channel: a request
//! submitted for approval (or under the users' admin's policy) is planned and verified, waits as
//! PLANNED with no job, and becomes a job only on ApproveIntent; RejectIntent plans it again
//! once with the reason, then fails it; expiry fails it; nobody else answers for the requester.

mod common;

use common::committee::{committee, TRUTH};
use common::*;
use serde_json::Value;
use skillchain_api::identity::Caller;
use skillchain_chaincode::memory::TxResult;

const PLAN: &str = "Atlas:Navigate;Atlas:Grasp;Vulcan:Paint";
const OTHER_PLAN: &str = "Atlas:Navigate;Atlas:Grasp;Iris:Photograph";

fn bob() -> Caller {
    caller("UsersMSP", "bob", Some("user"), None)
}

impl Net {
    /// Alice submits `text` for approval; its request id.
    async fn intent_for_approval(&self, text: &str) -> String {
        let r = self
            .ok("oracle", &user(), "SubmitIntentForApproval", &[text])
            .await;
        r.json()["id"].as_str().unwrap().to_string()
    }

    /// `who` approves the plan of request `id` (`ApproveIntent`) and expects success.
    async fn approve(&self, who: &Caller, id: &str) -> TxResult {
        self.ok("oracle", who, "ApproveIntent", &[id]).await
    }

    /// `who` rejects the plan of request `id` with `reason` (`RejectIntent`) and expects success.
    async fn reject(&self, who: &Caller, id: &str, reason: &str) -> TxResult {
        self.ok("oracle", who, "RejectIntent", &[id, reason]).await
    }

    /// Alice's `ApproveIntent` of request `id` is refused with `expected` ([`Net::refused`]).
    async fn approve_refused(&self, id: &str, expected: &str) {
        self.refused("oracle", &user(), "ApproveIntent", &[id], expected)
            .await;
    }

    /// Alice's `RejectIntent` of request `id` with `reason` is refused with `expected`
    /// ([`Net::refused`]).
    async fn reject_refused(&self, id: &str, reason: &str, expected: &str) {
        self.refused("oracle", &user(), "RejectIntent", &[id, reason], expected)
            .await;
    }

    /// Whether the planner has a job for request `id`.
    async fn has_job(&self, id: &str) -> bool {
        self.submit("planner", &user(), "GetJob", &[id])
            .await
            .result
            .is_ok()
    }
}

/// The fleet, and alice's request `text` submitted for approval, its plan (every provider's
/// [`PLAN`]) waiting for her answer; its id.
async fn awaiting_approval(text: &str) -> (Net, String) {
    let n = Net::fleet().await;
    let id = n.intent_for_approval(text).await;
    n.plan_with(&id, PLAN).await;
    (n, id)
}

fn event(r: &TxResult) -> (String, Value) {
    let e = r.event.as_ref().expect("an event");
    (e.name.clone(), e.json())
}

#[tokio::test]
async fn an_approved_plan_becomes_the_job_and_runs() {
    let n = Net::fleet().await;
    let id = n.intent_for_approval("fetch the part and paint it").await;
    let request = n.request(&id).await;
    assert_eq!(request["status"], "PENDING");
    assert_eq!(request["approval"]["state"], "PLANNING");
    assert_eq!(request["approval"]["askedBy"], "REQUESTER");
    n.approve_refused(
        &id,
        &format!("request {id} has no plan to approve yet: it is PENDING"),
    )
    .await;

    let planned = n.plan_with(&id, PLAN).await;
    let (name, payload) = event(&planned);
    assert_eq!(name, "PlanAwaitingApproval");
    assert_eq!(payload["plan"], PLAN);
    let request = n.request(&id).await;
    assert_eq!(request["status"], "PLANNED");
    assert_eq!(request["plan"], PLAN);
    assert_eq!(request["approval"]["state"], "PENDING");
    assert!(
        !request["report"].is_null(),
        "the verified report is stored"
    );
    assert!(!n.has_job(&id).await, "no job before the approval");

    let approved = n.approve(&user(), &id).await;
    let (name, payload) = event(&approved);
    assert_eq!(name, "PlanCommitted");
    assert_eq!(payload["plan"], PLAN);
    assert_eq!(payload["reputations"].as_array().unwrap().len(), 4);
    assert_eq!(assignments(&payload).len(), 1, "step 0 assigned at once");
    let request = n.request(&id).await;
    assert_eq!(request["approval"]["state"], "APPROVED");
    assert_eq!(request["approval"]["decidedBy"], "alice@UsersMSP");
    let job = n.job(&id).await;
    assert_eq!(job["status"], "RUNNING");
    assert_eq!(job["requester"], "alice");
    for step in 0..3 {
        n.complete(&id, step).await;
    }
    assert_eq!(n.job(&id).await["status"], "COMPLETED");

    n.approve_refused(
        &id,
        &format!("the plan of request {id} was approved already by alice@UsersMSP"),
    )
    .await;
    n.reject_refused(&id, "too late", "was approved already")
        .await;
}

#[tokio::test]
async fn a_rejection_plans_the_request_again_with_the_reason_and_the_next_plan_can_be_approved() {
    let (n, id) = awaiting_approval("photograph the part").await;
    n.reject_refused(
        &id,
        "  ",
        "the reason is empty; say what is wrong with the plan",
    )
    .await;
    let rejected = n
        .reject(&user(), &id, "it paints the part; I asked for a photograph")
        .await;
    let (name, payload) = event(&rejected);
    assert_eq!(name, "PlanRejected");
    assert_eq!(payload["status"], "PENDING");
    let request = n.request(&id).await;
    assert_eq!(request["status"], "PENDING");
    assert!(request["plan"].is_null());
    assert_eq!(request["approval"]["state"], "PLANNING");
    let rejection = &request["approval"]["rejections"][0];
    assert_eq!(rejection["plan"], PLAN);
    assert_eq!(
        rejection["reason"],
        "it paints the part; I asked for a photograph"
    );
    assert_eq!(rejection["rejectedBy"], "alice@UsersMSP");
    assert_eq!(
        request["expiresAt"], "2026-06-18T07:58:16Z",
        "the feedback round has a full request timeout from the rejection"
    );
    let open = n
        .query("oracle", "ListRequests", &["PENDING", "", ""])
        .await;
    assert_eq!(open["items"].as_array().unwrap().len(), 1, "{open}");

    // The feedback round: a new report, its scores recorded beside the first round's.
    let again = n.plan_with(&id, OTHER_PLAN).await;
    assert_eq!(event(&again).0, "PlanAwaitingApproval");
    n.fold_all().await;
    let reputations = n.reputations().await;
    assert_eq!(reputations["gpt"].rounds, 2, "both rounds are folded");
    let approved = n.approve(&users_admin(), &id).await;
    assert_eq!(event(&approved).1["plan"], OTHER_PLAN);
    assert_eq!(n.job(&id).await["plan"], OTHER_PLAN);
    let request = n.request(&id).await;
    assert_eq!(request["approval"]["decidedBy"], "users-admin@UsersMSP");
}

#[tokio::test]
async fn a_second_rejection_fails_the_request_with_its_reason() {
    let (n, id) = awaiting_approval("photograph the part").await;
    n.reject(&user(), &id, "not a painting").await;
    n.plan_with(&id, PLAN).await;
    let failed = n.reject(&user(), &id, "still a painting").await;
    let (name, payload) = event(&failed);
    assert_eq!(name, "JobFailed");
    let reason =
        "alice@UsersMSP rejected its plan again after its feedback round: still a painting";
    assert_eq!(payload["reason"], reason);
    let request = n.request(&id).await;
    assert_eq!(request["status"], "FAILED");
    assert_eq!(request["failReason"], reason);
    assert_eq!(request["approval"]["state"], "REJECTED");
    assert_eq!(
        request["approval"]["rejections"].as_array().unwrap().len(),
        2
    );
    assert!(!n.has_job(&id).await);
    n.approve_refused(
        &id,
        &format!("request {id} is FAILED ({reason}); it takes no answer"),
    )
    .await;
}

#[tokio::test]
async fn a_plan_nobody_answers_before_expires_at_fails_the_request() {
    let (n, id) = awaiting_approval("paint the part").await;
    let message = n
        .expire_request_refused(&robot("iris-1"), &id, "expires at 2026-06-18T07:58:16Z")
        .await;
    assert!(
        message.contains("still waiting for its requester's answer to its plan"),
        "{message}"
    );
    n.net.advance(601);
    n.approve_refused(
        &id,
        &format!("request {id} expired at 2026-06-18T07:58:16Z"),
    )
    .await;
    let expired = n
        .ok("oracle", &robot("iris-1"), "ExpireRequest", &[&id])
        .await;
    let (name, payload) = event(&expired);
    assert_eq!(name, "JobFailed");
    assert_eq!(
        payload["reason"],
        "its plan was not approved or rejected by 2026-06-18T07:58:16Z, when the request expired"
    );
    assert_eq!(n.request(&id).await["status"], "FAILED");
    assert!(!n.has_job(&id).await);
}

#[tokio::test]
async fn only_the_requester_or_an_admin_of_its_org_answers() {
    let (n, id) = awaiting_approval("paint the part").await;
    let only = "only its requester alice@UsersMSP or an admin of UsersMSP may";
    let args: &[&str] = &[&id];
    let with_reason: &[&str] = &[&id, "no"];
    let fleet_robot = robot("atlas-1");
    let (other, oracle, fleet, oracle_org) = (bob(), oracle_node(), fleet_admin(), oracle_admin());
    for function in ["ApproveIntent", "RejectIntent"] {
        let args = if function == "ApproveIntent" {
            args
        } else {
            with_reason
        };
        n.refuses(
            "oracle",
            function,
            &[
                (&other, args, only),
                (&fleet_robot, args, only),
                (&oracle, args, only),
                (&fleet, args, only),
                (&oracle_org, args, only),
            ],
        )
        .await;
    }
    assert!(!n.has_job(&id).await);
}

#[tokio::test]
async fn assign_plan_takes_an_approval_only_through_the_oracle_chaincode() {
    let (n, id) = awaiting_approval("paint the part").await;
    let plan_json = serde_json::json!({
        "plan": PLAN, "requester": "alice", "requesterMsp": "UsersMSP",
        "approvedBy": "alice@UsersMSP",
    })
    .to_string();
    n.refused(
        "planner",
        &user(),
        "AssignPlan",
        &[&id, &plan_json],
        "only the oracle chaincode may assign a plan",
    )
    .await;
    assert!(!n.has_job(&id).await);
}

#[tokio::test]
async fn a_request_not_submitted_for_approval_takes_no_answer() {
    let n = Net::fleet().await;
    let (id, r) = n.planned(PLAN).await;
    assert_eq!(event(&r).0, "PlanCommitted", "SubmitIntent is unchanged");
    assert!(n.request(&id).await.get("approval").is_none());
    n.approve_refused(&id, &format!("request {id} was not submitted for approval"))
        .await;
    n.approve_refused("no-such-request", "request no-such-request does not exist")
        .await;
}

#[tokio::test]
async fn the_users_admin_may_require_approval_for_every_request() {
    let n = Net::fleet().await;
    n.refuses(
        "oracle",
        "SetApprovalPolicy",
        &[
            (
                &user(),
                &["required"],
                "only an admin of UsersMSP may set the approval policy",
            ),
            (
                &users_admin(),
                &["always"],
                "policy \"always\" is not optional",
            ),
        ],
    )
    .await;
    let set = n
        .ok("oracle", &users_admin(), "SetApprovalPolicy", &["required"])
        .await;
    assert_eq!(set.json()["policy"], "required");
    assert_eq!(set.json()["setBy"], "users-admin@UsersMSP");
    let id = n.intent("paint the part").await;
    assert_eq!(n.request(&id).await["approval"]["askedBy"], "POLICY");
    assert_eq!(
        event(&n.plan_with(&id, PLAN).await).0,
        "PlanAwaitingApproval"
    );
    assert!(!n.has_job(&id).await);
    n.approve(&user(), &id).await;
    assert!(n.has_job(&id).await);

    n.ok("oracle", &users_admin(), "SetApprovalPolicy", &["optional"])
        .await;
    let (_, r) = n.planned(PLAN).await;
    assert_eq!(event(&r).0, "PlanCommitted");
}

#[tokio::test]
async fn in_committee_mode_a_rejection_opens_a_new_commit_and_reveal_round() {
    let n = committee("").await;
    let id = n.intent_for_approval("paint the part").await;
    n.commit_each(&id, 1..=4, TRUTH).await;
    n.reveal_each(&id, 1..=4, TRUTH).await;
    let finalized = n.finalize(&id, 1).await;
    assert_eq!(event(&finalized).0, "PlanAwaitingApproval");
    n.net.advance(10);
    n.reject(&user(), &id, "wrong part").await;
    let request = n.request(&id).await;
    assert_eq!(request["commitments"].as_array().unwrap().len(), 0);
    assert_eq!(request["reveals"].as_array().unwrap().len(), 0);
    assert_eq!(
        request["committee"]["commitDeadline"], "2026-06-18T07:48:56Z",
        "30 s to commit from the rejection, as from the submission"
    );
    // The same nodes commit and reveal again, now or never in the old round's keys.
    n.commit_each(&id, 1..=4, PLAN).await;
    n.reveal_each(&id, 1..=4, PLAN).await;
    let again = n.finalize(&id, 2).await;
    assert_eq!(event(&again).0, "PlanAwaitingApproval");
    n.approve(&user(), &id).await;
    assert_eq!(n.job(&id).await["plan"], PLAN);
}

/// Passes its call on to the planner: what AssignPlan sees of an oracle chaincode that would
/// call it for anyone (the planner's own rule, beneath the oracle's).
struct Forwarder;

#[async_trait::async_trait]
impl skillchain_chaincode::contract::Contract for Forwarder {
    async fn invoke(
        &self,
        ledger: &dyn skillchain_chaincode::ledger::TxContext,
        args: &[Vec<u8>],
    ) -> Result<Vec<u8>, String> {
        let reply = ledger
            .invoke_chaincode("planner", args.to_vec())
            .await
            .map_err(|e| e.to_string())?;
        match reply.is_error() {
            true => Err(reply.message),
            false => Ok(reply.payload),
        }
    }
}

#[tokio::test]
async fn the_planner_takes_an_approval_only_from_the_requester_or_an_admin_of_its_org() {
    let n = Net::fleet().await;
    n.net.deploy("oracle", std::sync::Arc::new(Forwarder));
    let plan_json = |approved_by: Option<&str>| {
        let mut input = serde_json::json!({
            "plan": PLAN, "requester": "alice", "requesterMsp": "UsersMSP",
        });
        if let Some(by) = approved_by {
            input["approvedBy"] = by.into();
        }
        input.to_string()
    };
    let (none, as_bob, as_alice) = (
        plan_json(None),
        plan_json(Some("bob@UsersMSP")),
        plan_json(Some("alice@UsersMSP")),
    );
    let other = bob();
    n.refuses(
        "oracle",
        "AssignPlan",
        &[
            (
                &user(),
                &["r1", &none],
                "only an oracle of OracleMSP may assign a plan",
            ),
            (
                &other,
                &["r1", &as_alice],
                "planJson says the plan was approved by alice@UsersMSP, but the caller is bob@UsersMSP",
            ),
            (
                &other,
                &["r1", &as_bob],
                "only its requester alice@UsersMSP or an admin of UsersMSP may",
            ),
        ],
    )
    .await;
    n.ok("oracle", &user(), "AssignPlan", &["r1", &as_alice])
        .await;
    assert_eq!(n.job("r1").await["requester"], "alice");
}

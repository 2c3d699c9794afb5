//! OracleSC and the skill conditions: SetConditions, and SubmitPlan re-checking every answer's
//! feasibility, so that no report can get a plan the fleet's rules forbid committed.

mod common;

use common::*;
use serde_json::json;
use skillchain_plan::{Catalog, Conditions};

/// A ground truth of SkillChain-RTD (task 3).
const TRUTH: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";
/// Vulcan paints while Atlas still holds the object (Sequential Integrity).
const PAINT_HELD: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Vulcan:Paint;Atlas:Deposit;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";
/// Iris photographs the object Vulcan still has (Inter-Station Transfer).
const NO_TRANSFER: &str =
    "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Iris:Photograph";

fn papers_conditions() -> String {
    Conditions::skillchain_rtd().to_json()
}

async fn with_conditions() -> Net {
    let n = Net::fleet().await;
    n.ok(
        "oracle",
        &fleet_admin(),
        "SetConditions",
        &[&papers_conditions()],
    )
    .await;
    n
}

/// [`with_conditions`] and a request to paint the chassis and photograph it; its id.
async fn paint_and_photograph() -> (Net, String) {
    let n = with_conditions().await;
    let id = n
        .intent("Paint the chassis red and then take a photo of it")
        .await;
    (n, id)
}

#[tokio::test]
async fn the_fleet_admin_sets_conditions_that_fit_the_planners_catalog() {
    let n = Net::fleet().await;
    assert_eq!(n.query("oracle", "GetConditions", &[]).await, json!({}));
    let conditions = papers_conditions();
    for who in [user(), oracle_admin(), oracle_node()] {
        n.refused(
            "oracle",
            &who,
            "SetConditions",
            &[&conditions],
            "only an admin of FleetMSP may set the skill conditions",
        )
        .await;
    }
    n.refused(
        "oracle",
        &fleet_admin(),
        "SetConditions",
        &[r#"{"skills":{"Hermes:Fly":{}}}"#],
        "conditions: \"Hermes:Fly\" is not a Robot:Skill of the catalog; give the conditions section of a catalog file",
    )
    .await;
    n.ok("oracle", &fleet_admin(), "SetConditions", &[&conditions])
        .await;
    let stored: Conditions =
        serde_json::from_value(n.query("oracle", "GetConditions", &[]).await).unwrap();
    assert_eq!(stored, Conditions::skillchain_rtd());
    assert_eq!(
        Conditions::from_json(&stored.to_json(), &Catalog::skillchain_rtd()).unwrap(),
        stored
    );
}

#[tokio::test]
async fn the_chaincode_refuses_a_report_whose_winner_is_infeasible() {
    let (n, id) = paint_and_photograph().await;
    let answers = by_provider([
        Some(TRUTH),
        Some(PAINT_HELD),
        Some(PAINT_HELD),
        Some(PAINT_HELD),
    ]);
    // A daemon that checks no feasibility: the majority's infeasible plan wins.
    let unchecked = n
        .report_checked_against(&id, &answers, &Conditions::default())
        .await;
    assert_eq!(unchecked["winner"]["provider"], "gemini");
    let message = n.plan_refused(&id, &unchecked, "winner gemini's answer is not a valid, feasible plan: infeasible: step 4 Vulcan:Paint requires objectHere: the object is held by Atlas; Atlas must Deposit it first").await;
    assert!(
        message.contains("among valid, feasible plans only"),
        "{message}"
    );
    assert_eq!(n.request(&id).await["status"], "PENDING");

    // The honest report scores the infeasible answers as empty plans: the feasible one wins.
    let honest = n.honest_report(&id, &answers).await;
    assert_eq!(honest["winner"]["provider"], "claude");
    n.submit_plan(&id, &honest).await;
    let request = n.request(&id).await;
    assert_eq!(
        (request["status"].as_str(), request["plan"].as_str()),
        (Some("PLANNED"), Some(TRUTH))
    );
}

#[tokio::test]
async fn a_round_where_every_answer_is_infeasible_plans_nothing_with_that_reason_on_the_ledger() {
    let (n, id) = paint_and_photograph().await;
    let answers = by_provider([Some(NO_TRANSFER), Some(PAINT_HELD), Some("Atlas:Fly"), None]);
    let report = n.honest_report(&id, &answers).await;
    assert_eq!(report["winner"], json!(null));

    // A no-winner report is refused while some answer is feasible.
    let mut hidden = report.clone();
    hidden["answers"][0]["rawAnswer"] = json!(TRUTH);
    hidden["matrix"] = n
        .honest_report(
            &id,
            &[("claude", Some(TRUTH)), answers[1], answers[2], answers[3]],
        )
        .await["matrix"]
        .clone();
    n.plan_refused(
        &id,
        &hidden,
        "the report claims no answer is a feasible plan, but claude's answer",
    )
    .await;

    let r = n.submit_plan(&id, &report).await;
    let request = n.request(&id).await;
    assert_eq!(request["status"], "FAILED");
    let reason = request["failReason"].as_str().unwrap();
    assert_eq!(
        reason,
        "no answer is a valid, feasible plan (\
         claude: infeasible: step 6 Iris:Photograph requires objectHere: the object lies at Vulcan, not at Iris; Atlas must carry it there first (Atlas:Grasp, Atlas:Navigate, Atlas:Deposit); \
         gemini: infeasible: step 4 Vulcan:Paint requires objectHere: the object is held by Atlas; Atlas must Deposit it first; \
         gpt: step 1: robot Atlas has no skill \"Fly\" (its skills: Navigate, Grasp, Deposit); \
         mistral: no answer (timeout))"
    );
    assert_eq!(request["report"]["submitted"], report);
    let event = r.event.unwrap();
    assert_eq!(event.name, "JobFailed");
    assert_eq!(event.json()["reason"], reason);
    n.refused("planner", &user(), "GetJob", &[&id], "").await;
    n.plan_refused(
        &id,
        &report,
        "is FAILED (no answer is a valid, feasible plan",
    )
    .await;
}

#[tokio::test]
async fn a_report_without_winner_or_answers_is_refused() {
    let n = with_conditions().await;
    let id = n.intent("anything").await;
    let none: Vec<(&str, Option<&str>)> = PROVIDERS.iter().map(|p| (*p, None)).collect();
    let report = n.honest_report(&id, &none).await;
    n.plan_refused(
        &id,
        &report,
        "no provider answered, so the report shows nothing to decide",
    )
    .await;
}

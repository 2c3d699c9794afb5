//! Every stored value decodes, and one that does not costs only itself (issue #32, item 1).
//!
//! Seen live: a robot completed its own step with a result of 126 nested JSON arrays; the
//! planner stored it inside the job, whose JSON was then nested beyond what any reader parses
//! (128), so `GetJob`, `ListJobs RUNNING` for everyone and the DApps' deadline watch failed for
//! good. Now every JSON argument that is stored is bounded in size and depth at the door, and a
//! listing marks a record it cannot read instead of failing whole.

mod common;

use common::*;
use proptest::collection::{btree_map, vec};
use proptest::prelude::*;
use serde_json::Value;
use skillchain_api::json::MAX_JSON_DEPTH;
use skillchain_api::planner::MAX_RESULT_BYTES;
use skillchain_chaincode::ledger::composite_key;
use skillchain_chaincode::planner::PlannerContract;
use std::sync::Arc;

fn nested_arrays(depth: usize) -> String {
    format!("{}{}", "[".repeat(depth), "]".repeat(depth))
}

/// The live attack: refused with the limit in the message, nothing stored; a result at the
/// limit is taken, and the job and the listings stay readable.
#[tokio::test]
async fn a_result_nested_past_the_limit_is_refused_and_one_at_it_stays_readable() {
    let n = Net::fleet().await;
    let (id, _) = n.planned("Atlas:Navigate;Iris:Photograph").await;
    let atlas = robot(&n.assignee(&id, 0).await);
    n.refused(
        "planner",
        &atlas,
        "CompleteTask",
        &[&id, "0", &nested_arrays(126)],
        "resultJson nests arrays and objects 126 deep; at most 16 levels are accepted",
    )
    .await;
    n.ok(
        "planner",
        &atlas,
        "CompleteTask",
        &[&id, "0", &nested_arrays(MAX_JSON_DEPTH)],
    )
    .await;
    assert_eq!(n.job(&id).await["steps"][0]["status"], "COMPLETED");
    let running = n.query("planner", "ListJobs", &["RUNNING", "", ""]).await;
    assert_eq!(running["items"][0]["requestId"], id.as_str());
    assert!(running.get("unreadable").is_none(), "{running}");
}

/// A job the code cannot read (written by an older, buggy contract) is listed as unreadable
/// with the reason, and the other jobs of the page are still listed, by status and in all.
#[tokio::test]
async fn an_unreadable_job_costs_only_itself() {
    let n = Net::fleet().await;
    let (good, _) = n.planned("Atlas:Navigate;Iris:Photograph").await;
    // The job of the live attack: a step's result nested 126 deep, the job around it deeper
    // than any reader parses.
    let bad = "0000-bad";
    let mut job = n.job(&good).await;
    job["requestId"] = bad.into();
    job["steps"][0]["result"] = serde_json::from_str(&nested_arrays(126)).unwrap();
    let garbage = job.to_string();
    n.net.deploy("planner", Arc::new(Vandal));
    for (key, value) in [
        (composite_key("job", &[bad]), garbage.as_str()),
        (composite_key("jobByStatus", &["RUNNING", bad]), bad),
    ] {
        n.net
            .submit("planner", &user(), "Put", &[&key, value])
            .await
            .result
            .unwrap();
    }
    n.net
        .deploy("planner", Arc::new(PlannerContract::default()));
    for status in ["RUNNING", ""] {
        let page = n.query("planner", "ListJobs", &[status, "", ""]).await;
        assert_eq!(
            page_items(&page, "requestId"),
            [good.as_str()],
            "{status:?}"
        );
        assert_eq!(page["unreadable"][0]["id"], bad, "{status:?}");
        assert!(
            page["unreadable"][0]["reason"]
                .as_str()
                .unwrap()
                .starts_with("stored job is unreadable (recursion limit exceeded"),
            "{page}"
        );
    }
}

/// JSON of any shape: scalars, strings full of brackets and quotes, objects and arrays nested a
/// few levels, and chains of arrays nested up to 140 deep around them.
fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        "[\\[\\]{}\"\\\\a-z ]{0,12}".prop_map(Value::from),
    ];
    let tree = leaf.prop_recursive(8, 64, 4, |inner| {
        prop_oneof![
            vec(inner.clone(), 0..4).prop_map(Value::Array),
            btree_map("[a-z]{1,3}", inner, 0..4)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    });
    (tree, 0usize..140).prop_map(|(mut value, wraps)| {
        for _ in 0..wraps {
            value = Value::Array(vec![value]);
        }
        value
    })
}

fn depth(value: &Value) -> usize {
    match value {
        Value::Array(items) => 1 + items.iter().map(depth).max().unwrap_or(0),
        Value::Object(fields) => 1 + fields.values().map(depth).max().unwrap_or(0),
        _ => 0,
    }
}

/// Reads every record the planner and the oracle list or serve; panics when one fails or a
/// listing marks a record unreadable.
async fn every_read_decodes(n: &Net, request_id: &str) {
    n.job(request_id).await;
    for status in ["", "RUNNING", "COMPLETED", "FAILED"] {
        let page = n.query("planner", "ListJobs", &[status, "", ""]).await;
        assert!(page.get("unreadable").is_none(), "{page}");
    }
    n.query("planner", "ListRobots", &[]).await;
    n.query("planner", "GetCatalog", &[]).await;
    n.query("oracle", "GetConditions", &[]).await;
    n.request(request_id).await;
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Whatever a robot reports as its result, it is taken exactly when it is within the size
    /// and depth limits, and every later read of the ledger decodes.
    #[test]
    fn whatever_result_is_accepted_every_later_read_decodes(result in any_json()) {
        let text = result.to_string();
        runtime().block_on(async {
            let n = Net::fleet().await;
            let (id, _) = n.planned("Atlas:Navigate;Iris:Photograph").await;
            let atlas = robot(&n.assignee(&id, 0).await);
            let r = n.submit("planner", &atlas, "CompleteTask", &[&id, "0", &text]).await;
            let fits = depth(&result) <= MAX_JSON_DEPTH && text.len() <= MAX_RESULT_BYTES;
            assert_eq!(r.result.is_ok(), fits, "{:?}", r.result.err());
            every_read_decodes(&n, &id).await;
        });
    }

    /// The same for a vendor's robot type (its description holds any JSON) and the fleet
    /// admin's conditions: accepted or refused, the catalog, the robots and the conditions
    /// still decode.
    #[test]
    fn whatever_skills_or_conditions_are_accepted_every_later_read_decodes(value in any_json()) {
        runtime().block_on(async {
            let n = Net::fleet().await;
            let (id, _) = n.planned("Atlas:Navigate;Iris:Photograph").await;
            let skills = serde_json::json!({"role": value, "skills": [{"name": "Fly", "description": value}]});
            for skills in [value.to_string(), skills.to_string()] {
                n.submit("planner", &fleet_admin(), "RegisterRobot", &["kite-1", "Kite", &skills]).await;
            }
            let conditions = serde_json::json!({"mobile": ["Atlas"], "skills": {"Atlas:Grasp": value}});
            for conditions in [value.to_string(), conditions.to_string()] {
                n.submit("oracle", &fleet_admin(), "SetConditions", &[&conditions]).await;
            }
            every_read_decodes(&n, &id).await;
        });
    }
}

//! OracleSC in memory: intents, verified reports, reputations, expiry, history, pagination.

mod common;

use common::*;
use serde_json::{json, Value};

const GT: &str =
    "Atlas:Navigate;Atlas:Grasp;Vulcan:Paint;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";
const OTHER: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Deposit;Iris:Photograph";

#[tokio::test]
async fn submit_intent_stores_text_hash_and_requester_under_the_tx_id() {
    let n = Net::fleet().await;
    let r = n
        .ok(
            "oracle",
            &user(),
            "SubmitIntent",
            &["Weld these two plates"],
        )
        .await;
    let request = r.json();
    assert_eq!(request["id"], r.tx_id.as_str());
    assert_eq!(request["status"], "PENDING");
    assert_eq!(request["requester"], "alice");
    assert_eq!(request["requesterMsp"], "UsersMSP");
    // sha256("Weld these two plates")
    assert_eq!(
        request["intentHash"],
        "37d5582d1a302effd5a605d2e3b0ee2bb37bd21fbb864a8250233ab638ce9428"
    );
    assert_eq!(request["createdAt"], "2026-06-18T07:48:16Z");
    let event = r.event.unwrap();
    assert_eq!(
        (event.name.as_str(), event.chaincode.as_str()),
        ("IntentSubmitted", "oracle")
    );
    assert_eq!(event.json(), request);
    assert_eq!(n.request(&r.tx_id).await["intent"], "Weld these two plates");
}

#[tokio::test]
async fn submit_intent_refuses_bad_intents_and_wrong_callers() {
    let n = Net::fleet().await;
    let nobody = caller("UsersMSP", "mallory", None, None);
    let spoof = caller("FleetMSP", "fleet-user", Some("user"), None);
    n.refuses(
        "oracle",
        "SubmitIntent",
        &[
            (&user(), &[""], "the intent is empty"),
            (&user(), &["  \n "], "the intent is empty"),
            (&user(), &[&"x".repeat(4097)], "4097 bytes long; at most 4096"),
            (&user(), &["paint\u{1b}[31m red"], "control character U+001B at byte 5"),
            (&user(), &[], "expects 1 argument (intent), got 0"),
            (&robot("atlas-1"), &["hi"], "caller atlas-1-identity@FleetMSP has role robot; only a user of UsersMSP may submit an intent"),
            (&oracle_node(), &["hi"], "has role oracle; only a user of UsersMSP"),
            (&nobody, &["hi"], "caller mallory@UsersMSP has no skillchain.role attribute"),
            (&spoof, &["hi"], "only a user of UsersMSP"),
        ],
    )
    .await;

    let before = n.net.snapshot();
    let r = n
        .net
        .submit_raw(
            "oracle",
            &user(),
            vec![b"SubmitIntent".to_vec(), b"caf\xc3\x28".to_vec()],
        )
        .await;
    assert_eq!(
        r.error(),
        "SubmitIntent: the intent is not valid UTF-8 (at byte 3)"
    );
    assert_eq!((r.attempted_writes, n.net.snapshot() == before), (0, true));
    // Tab and newline are text, not control characters to refuse.
    n.ok("oracle", &user(), "SubmitIntent", &["line one\n\tline two"])
        .await;
}

#[tokio::test]
async fn an_honest_report_is_verified_stored_and_starts_the_job_in_the_same_transaction() {
    let n = Net::fleet().await;
    let id = n.intent("paint and photograph").await;
    let answers = by_provider([Some(OTHER), Some(GT), Some(GT), Some(GT)]);
    let report = n.honest_report(&id, &answers).await;
    assert_eq!(
        report["winner"]["provider"], "gemini",
        "tie among the GT camp goes to the first name"
    );
    let r = n.submit_plan(&id, &report).await;

    let request = n.request(&id).await;
    assert_eq!(request["status"], "PLANNED");
    assert_eq!(request["plan"], GT);
    assert_eq!(request["winner"], "gemini");
    assert_eq!(request["plannedTxId"], r.tx_id.as_str());
    assert_eq!(request["report"]["submitted"], report);
    assert_eq!(request["report"]["verified"]["matrix"], report["matrix"]);
    assert_eq!(request["report"]["submittedBy"], "oracle-1@OracleMSP");

    // The planner's job exists and its first step went to the first free Atlas.
    let job = n.job(&id).await;
    assert_eq!(job["status"], "RUNNING");
    assert_eq!(job["steps"][0]["robotId"], "atlas-1");
    assert_eq!(job["steps"][0]["status"], "ASSIGNED");

    // One event, the oracle's, carrying the planner's assignment.
    let event = r.event.unwrap();
    assert_eq!(
        (event.name.as_str(), event.chaincode.as_str()),
        ("PlanCommitted", "oracle")
    );
    let payload = event.json();
    assert_eq!(payload["plan"], GT);
    assert_eq!(payload["requestId"], id.as_str());
    // Strict clients (serde's derive) refuse a JSON object that repeats a key.
    #[derive(serde::Deserialize)]
    #[serde(rename_all = "camelCase")]
    struct Strict {
        request_id: String,
        plan: String,
    }
    let strict: Strict = serde_json::from_slice(&event.payload).expect("each key once");
    assert_eq!(
        (strict.request_id.as_str(), strict.plan.as_str()),
        (id.as_str(), GT)
    );
    assert_eq!(
        assignments(&payload),
        vec![(id.clone(), 0, "atlas-1".to_string())]
    );
    assert_eq!(
        payload["assignments"][0]["deadline"],
        "2026-06-18T07:49:16Z"
    );
    assert_eq!(
        n.net.events().iter().filter(|e| e.tx_id == r.tx_id).count(),
        1
    );

    // Reputations are the running mean of the row sums (GT camp: 1 + 1 + 1 + LCS(GT, OTHER)).
    let reps = n.query("oracle", "GetReputations", &[]).await;
    let by_name = |p: &str| {
        reps.as_array()
            .unwrap()
            .iter()
            .find(|r| r["provider"] == p)
            .unwrap()
            .clone()
    };
    let lcs = report["matrix"][0][1].as_u64().unwrap();
    assert_eq!(lcs, 67, "LCS(GT, OTHER) = 4 of 6 steps");
    assert_eq!(by_name("gpt")["total"], 300 + lcs);
    assert_eq!(by_name("claude")["total"], 100 + 3 * lcs);
    assert_eq!(by_name("claude")["rounds"], 1);
    assert_eq!(by_name("gpt")["model"], "gpt-model");
}

#[tokio::test]
async fn a_provider_that_timed_out_is_listed_with_its_reason_and_scored_as_an_empty_plan() {
    let n = Net::fleet().await;
    let id = n.intent("photograph").await;
    let answers = by_provider([None, Some(GT), Some(GT), Some(GT)]);
    let report = n.honest_report(&id, &answers).await;
    n.submit_plan(&id, &report).await;
    let reps = n.reputations().await;
    assert_eq!(reps["claude"].rounds, 1);
    assert_eq!(
        reps["claude"].total.0, 100,
        "an empty plan only matches itself"
    );
    assert_eq!(reps["gpt"].total.0, 300);
}

#[tokio::test]
async fn the_attempts_an_answer_took_are_kept_in_the_report_and_never_scored() {
    let answers = by_provider([Some(OTHER), Some(GT), Some(GT), Some(GT)]);
    let plain = Net::fleet().await;
    let id = plain.intent("paint and photograph").await;
    let report = plain.honest_report(&id, &answers).await;
    plain.submit_plan(&id, &report).await;

    let with_attempts = Net::fleet().await;
    let id = with_attempts.intent("paint and photograph").await;
    let mut report = with_attempts.honest_report(&id, &answers).await;
    report["answers"][0]["attempts"] = 2.into();
    report["answers"][1]["attempts"] = 1.into();
    with_attempts.submit_plan(&id, &report).await;
    let request = with_attempts.request(&id).await;
    assert_eq!(request["report"]["submitted"]["answers"][0]["attempts"], 2);
    assert_eq!(request["winner"], "gemini");
    assert_eq!(
        with_attempts.reputations().await,
        plain.reputations().await,
        "attempts change no score"
    );
}

#[tokio::test]
async fn reputations_carry_over_and_weigh_later_rounds() {
    let n = Net::fleet().await;
    // Round 1: claude alone disagrees and loses reputation.
    let id = n.intent("one").await;
    let r1 = by_provider([Some(OTHER), Some(GT), Some(GT), Some(GT)]);
    let report = n.honest_report(&id, &r1).await;
    n.submit_plan(&id, &report).await;
    // Rounds weigh with an epoch's snapshot, which holds the rounds up to two epochs back
    // (skillchain_api::reputation): two folds bring round 1 into it.
    n.fold_all().await;
    // Round 2: two camps of two; the camp with the better history (gemini, gpt) wins although
    // claude's name is first.
    let id = n.intent("two").await;
    let r2 = by_provider([Some(OTHER), Some(GT), Some(GT), Some(OTHER)]);
    let report = n.honest_report(&id, &r2).await;
    assert_eq!(report["winner"]["provider"], "gemini");
    n.submit_plan(&id, &report).await;
    assert_eq!(n.reputations().await["gpt"].rounds, 2);
    // Claiming claude (the same row sum, worse reputation) is refused.
    let id = n.intent("three").await;
    let mut report = n.honest_report(&id, &r2).await;
    report["winner"] = json!({"provider": "claude", "plan": OTHER});
    n.plan_refused(
        &id,
        &report,
        "the report claims winner claude, but the answers and on-ledger reputations select gemini",
    )
    .await;
}

async fn pending_with_report(n: &Net) -> (String, Value) {
    let id = n.intent("paint it").await;
    let answers = by_provider([Some(OTHER), Some(GT), Some(GT), Some(GT)]);
    let report = n.honest_report(&id, &answers).await;
    (id, report)
}

#[tokio::test]
async fn submit_plan_refuses_the_wrong_callers() {
    let n = Net::fleet().await;
    let (id, report) = pending_with_report(&n).await;
    let text = report.to_string();
    let stranger = caller("OracleMSP", "oracle-9", Some("oracle"), None);
    n.refuses(
        "oracle",
        "SubmitPlan",
        &[
            (&user(), &[&id, &text], "caller alice@UsersMSP has role user; only an oracle of OracleMSP may submit a plan"),
            (&robot("atlas-1"), &[&id, &text], "only an oracle of OracleMSP"),
            (&stranger, &[&id, &text], "oracle identity oracle-9@OracleMSP is not registered"),
            (&oracle_node(), &["no-such-request", &text], "request no-such-request does not exist"),
        ],
    )
    .await;
    assert_eq!(n.request(&id).await["status"], "PENDING");
}

/// The honest report with one edit (given the honest one), and what the refusal of it says.
type Alteration = (fn(&mut Value, &Value), &'static str);

#[rustfmt::skip] // one alteration a row
const ALTERATIONS: &[Alteration] = &[
    (|r, _| r["winner"] = json!({"provider": "claude", "plan": OTHER}),
        "the report claims winner claude, but the answers and on-ledger reputations select gemini"),
    (|r, _| r["answers"][2]["rawAnswer"] = json!(OTHER),
        "the report's matrix[0][2] (similarity of claude and gpt) is 0.67, but their answers give 1.00"),
    (|r, _| r["answers"][1]["rawAnswer"] = json!(OTHER), "the report says winner gemini's plan is"),
    (|r, _| r["answers"][1]["rawAnswer"] = json!("Atlas:Fly;Iris:Photograph"),
        "winner gemini's answer is not a valid, feasible plan: step 1: robot Atlas has no skill \"Fly\""),
    (|r, _| drop(r["answers"].as_array_mut().unwrap().remove(3)),
        "the report omits registered provider mistral; list every registered provider, with reason timeout or error"),
    (|r, _| r["answers"][3]["provider"] = json!("grok"),
        "the report names provider \"grok\", which is not registered (registered: claude, gemini, gpt, mistral)"),
    (|r, honest| r["answers"][3] = honest["answers"][2].clone(), "the report lists provider gpt twice"),
    (|r, _| r["answers"][2]["model"] = json!("gpt-mini"),
        "provider gpt answered with model \"gpt-mini\", but gpt is registered with model \"gpt-model\""),
    (|r, _| r["answers"][0]["reason"] = json!("error"),
        "the answer of provider claude has both a rawAnswer and a reason"),
    (|r, _| drop(r["answers"][0].as_object_mut().unwrap().remove("rawAnswer")),
        "the answer of provider claude has no rawAnswer; a missing answer needs reason timeout or error"),
    (|r, _| r["answers"][0] = json!({"provider": "claude", "model": "claude-model", "reason": "bored"}),
        "reportJson is not a valid report: unknown variant `bored`, expected `timeout` or `error`"),
    (|r, _| r["answers"][1] = json!({"provider": "gemini", "model": "gemini-model", "reason": "error"}),
        "the report names winner gemini, which did not answer (reason error)"),
    (|r, _| r["winner"]["provider"] = json!("grok"),
        "the report names winner grok, which is not among its answers"),
    (|r, _| r["requestId"] = json!("elsewhere"), "the report is for request elsewhere, not for request"),
    (|r, _| r["intentHash"] = json!("00"), "the report's intentHash 00 is not the hash of request"),
    (|r, _| drop(r["matrix"].as_array_mut().unwrap().pop()), "the report's matrix is not 4x4"),
    (|r, _| r["answers"][0]["raw_answer"] = json!(OTHER), "unknown field `raw_answer`"),
    (|r, _| r["answers"][0]["rawAnswer"] = json!("Atlas:Grasp;".repeat(6000)),
        "the rawAnswer of provider claude is 72000 bytes; at most 65536"),
];

#[tokio::test]
async fn submit_plan_refuses_altered_reports() {
    let n = Net::fleet().await;
    let (id, report) = pending_with_report(&n).await;
    for (alter, expected) in ALTERATIONS {
        let mut case = report.clone();
        alter(&mut case, &report);
        n.plan_refused(&id, &case, expected).await;
    }
    n.refused(
        "oracle",
        &oracle_node(),
        "SubmitPlan",
        &[&id, "not json"],
        "reportJson is not a valid report",
    )
    .await;
    assert_eq!(n.request(&id).await["status"], "PENDING");
    assert_eq!(n.reputations().await["gpt"].rounds, 0);
    // The untouched report still goes through.
    n.submit_plan(&id, &report).await;
}

#[tokio::test]
async fn a_replayed_report_is_refused_with_the_planning_tx() {
    let n = Net::fleet().await;
    let (id, report) = pending_with_report(&n).await;
    let first = n.submit_plan(&id, &report).await;
    let message = n.plan_refused(&id, &report, "is already PLANNED").await;
    assert_eq!(
        message,
        format!(
            "SubmitPlan: request {id} is already PLANNED (tx {})",
            first.tx_id
        )
    );
}

#[tokio::test]
async fn the_planner_refusing_the_plan_refuses_the_whole_transaction() {
    // No robots registered: the planner has an empty catalog, so no plan can be checked.
    let n = Net::empty();
    n.register_providers().await;
    let id = n.intent("anything").await;
    let report = json!({
        "requestId": id, "intentHash": n.request(&id).await["intentHash"],
        "answers": PROVIDERS.iter().map(|p| json!({"provider": p, "model": model(p), "rawAnswer": GT})).collect::<Vec<_>>(),
        "matrix": [[100,100,100,100],[100,100,100,100],[100,100,100,100],[100,100,100,100]],
        "winner": {"provider": "claude", "plan": GT}
    });
    n.plan_refused(
        &id,
        &report,
        "the planner's catalog cannot be used to check plans: catalog has no robot types",
    )
    .await;
}

#[tokio::test]
async fn register_oracle_is_for_the_oracle_orgs_admin() {
    let n = Net::fleet().await;
    n.refuses(
        "oracle",
        "RegisterOracle",
        &[
            (&fleet_admin(), &["oracle-2", "grok", "grok-2"], "caller fleet-admin@FleetMSP has role admin; only an admin of OracleMSP may register an oracle"),
            (&oracle_node(), &["oracle-2", "grok", "grok-2"], "only an admin of OracleMSP"),
            (&oracle_admin(), &["oracle-2", "gr ok", "grok-2"], "the provider name \"gr ok\" contains ' '"),
            (&oracle_admin(), &["oracle-2", "grok", ""], "the model \"\" must be 1 to 256 bytes"),
        ],
    )
    .await;
    n.decide("RegisterOracle", &["oracle-2", "grok", "grok-2"])
        .await;
    let reps = n.query("oracle", "GetReputations", &[]).await;
    assert_eq!(reps.as_array().unwrap().len(), 5);
    assert_eq!(reps[3]["provider"], "grok");
    assert_eq!(
        reps[3]["value"], 5.0,
        "before any round a reputation is the number of providers"
    );
    // A report without the new provider is now incomplete.
    let id = n.intent("x").await;
    let report = n.honest_report(&id, &all_answer(GT)).await;
    n.plan_refused(&id, &report, "omits registered provider grok")
        .await;
}

#[tokio::test]
async fn expire_request_fails_only_a_pending_request_past_its_deadline() {
    let n = Net::fleet().await;
    let id = n.intent("slow").await;
    let message = n
        .expire_request_refused(
            &user(),
            &id,
            "expires at 2026-06-18T07:58:16Z, 600 s from now",
        )
        .await;
    assert!(message.contains("still waiting for a plan"), "{message}");
    n.net.advance(601);
    let outsider = caller("OrdererMSP", "orderer", Some("admin"), None);
    n.expire_request_refused(&outsider, &id, "is not from a member org")
        .await;
    let r = n
        .ok("oracle", &robot("iris-1"), "ExpireRequest", &[&id])
        .await;
    assert_eq!(r.json()["status"], "FAILED");
    let event = r.event.unwrap();
    assert_eq!(event.name, "JobFailed");
    assert_eq!(event.json()["reason"], "no plan was committed within 600 s");
    n.expire_request_refused(
        &user(),
        &id,
        &format!("request {id} is FAILED; only a PENDING request can expire"),
    )
    .await;
    let report = n.honest_report(&id, &all_answer(GT)).await;
    n.plan_refused(
        &id,
        &report,
        &format!("request {id} is FAILED (no plan was committed within 600 s); it takes no plan"),
    )
    .await;
    let (planned, _) = n.planned(GT).await;
    n.expire_request_refused(
        &user(),
        &planned,
        "is PLANNED; only a PENDING request can expire",
    )
    .await;
}

#[tokio::test]
async fn get_history_lists_every_committed_change() {
    let n = Net::fleet().await;
    let (id, r) = n.planned(GT).await;
    let history = n.query("oracle", "GetHistory", &[&id]).await;
    let rows: Vec<(String, String)> = history
        .as_array()
        .unwrap()
        .iter()
        .map(|h| {
            (
                h["txId"].as_str().unwrap().to_string(),
                h["status"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(
        rows,
        vec![(id.clone(), "PENDING".into()), (r.tx_id, "PLANNED".into())]
    );
    n.refused(
        "oracle",
        &user(),
        "GetHistory",
        &["nope"],
        "request nope does not exist",
    )
    .await;
}

/// Every page of list `function` (its arguments `args`, then the page size and the bookmark),
/// each of at most `size` items it counts in `fetchedCount`: how many pages, and the ids in order.
async fn every_page(n: &Net, function: &str, args: &[&str], size: usize) -> (usize, Vec<String>) {
    let (size_text, mut seen, mut bookmark, mut pages) =
        (size.to_string(), Vec::new(), String::new(), 0);
    loop {
        let mut full = args.to_vec();
        full.extend([size_text.as_str(), bookmark.as_str()]);
        let page = n.query("oracle", function, &full).await;
        pages += 1;
        let items = page["items"].as_array().unwrap();
        assert!(items.len() <= size);
        assert_eq!(page["fetchedCount"], items.len());
        seen.extend(items.iter().map(|r| r["id"].as_str().unwrap().to_string()));
        bookmark = page["bookmark"].as_str().unwrap().to_string();
        if bookmark.is_empty() {
            return (pages, seen);
        }
    }
}

/// Five intents `intent 0` to `intent 4`, each a second after the one before; their ids in order.
async fn five_intents_a_second_apart(n: &Net) -> Vec<String> {
    let mut ids = Vec::new();
    for i in 0..5 {
        n.net.advance(1);
        ids.push(n.intent(&format!("intent {i}")).await);
    }
    ids
}

#[tokio::test]
async fn list_requests_pages_with_a_bookmark_and_filters_by_status() {
    let n = Net::fleet().await;
    let ids = five_intents_a_second_apart(&n).await;
    let (planned, _) = n.planned(GT).await;

    let (pages, seen) = every_page(&n, "ListRequests", &["PENDING"], 2).await;
    assert_eq!(
        (pages, seen.clone()),
        (3, ids.clone()),
        "oldest first, each once"
    );
    let planned_page = n
        .query("oracle", "ListRequests", &["PLANNED", "", ""])
        .await;
    assert_eq!(planned_page["items"][0]["id"], planned.as_str());
    assert_eq!(planned_page["items"].as_array().unwrap().len(), 1);
    let all = n.query("oracle", "ListRequests", &["", "100", ""]).await;
    assert_eq!(all["items"].as_array().unwrap().len(), 6);
    n.refuses(
        "oracle",
        "ListRequests",
        &[
            (
                &user(),
                &["", "500", ""],
                "pageSize 500 is out of range: give 1 to 100",
            ),
            (
                &user(),
                &["DONE", "", ""],
                "status \"DONE\" is not one of PENDING, PLANNED, FAILED",
            ),
        ],
    )
    .await;
}

/// The console shows the latest requests: ListNewestRequests reads them newest first, a page at
/// a time, whatever their status, each once.
#[tokio::test]
async fn list_newest_requests_pages_newest_first() {
    let n = Net::fleet().await;
    let mut ids = five_intents_a_second_apart(&n).await;
    n.net.advance(1);
    let (planned, _) = n.planned(GT).await;
    ids.push(planned);
    let (pages, seen) = every_page(&n, "ListNewestRequests", &[], 4).await;
    ids.reverse();
    assert_eq!((pages, seen), (2, ids), "newest first, each once");
    n.refused(
        "oracle",
        &user(),
        "ListNewestRequests",
        &["0", ""],
        "pageSize 0 is out of range: give 1 to 100",
    )
    .await;
}

#[tokio::test]
async fn unknown_functions_name_the_real_ones() {
    let n = Net::fleet().await;
    let r = n.submit("oracle", &user(), "Submit", &[]).await;
    assert!(
        r.error().starts_with(
            "unknown function \"Submit\"; the oracle chaincode has SubmitIntent, SubmitPlan"
        ),
        "{}",
        r.error()
    );
    let r = n.submit("planner", &user(), "Complete", &[]).await;
    assert!(
        r.error()
            .contains("the planner chaincode has RegisterRobot"),
        "{}",
        r.error()
    );
}

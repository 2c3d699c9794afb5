//! The Rust programs' way in (connection files, `skillchain-client` over the Fabric Gateway) on
//! the real network: what the in-memory channel assumed about a peer, checked on one — TLS and
//! identities from Fabric CA, the creator's certificate attributes, refusal texts, transaction
//! ids and timestamps, history, page bookmarks, chaincode events and their resumption.

use serde_json::Value;
use skillchain_api::{events, oracle, planner};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{Checkpoint, FabricClient, Stage};
use skillchain_live::{within, LiveNetwork};
use skillchain_plan::Catalog;
use std::time::Duration;
use tokio_stream::StreamExt;

const WAIT: Duration = Duration::from_secs(30);

fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(bytes)))
}

async fn submit_intent(client: &FabricClient, text: &str) -> Value {
    json(
        &skillchain_live::submit_settled(client, ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &[text])
            .await
            .unwrap(),
    )
}

/// `user`'s client (of the users' org) and the request of `intent`, which it submitted.
async fn user_submits(net: &LiveNetwork, user: &str, intent: &str) -> (FabricClient, Value) {
    let client = net.client("users", user).await;
    let request = submit_intent(&client, intent).await;
    (client, request)
}

/// Robot types with their skill names, the part of a catalog plans are checked against.
fn type_skills(catalog: &Value) -> Vec<(String, Vec<String>)> {
    catalog["robotTypes"]
        .as_array()
        .expect("robotTypes")
        .iter()
        .map(|t| {
            let skills = t["skills"].as_array().expect("skills");
            (
                t["name"].as_str().unwrap().to_string(),
                skills
                    .iter()
                    .map(|s| s["name"].as_str().unwrap().to_string())
                    .collect(),
            )
        })
        .collect()
}

#[tokio::test]
async fn every_client_identity_reads_the_papers_catalog_over_tls() {
    let net = LiveNetwork::get();
    let paper: Value = serde_json::from_str(&Catalog::skillchain_rtd().to_json()).unwrap();
    let mut want = type_skills(&paper);
    want.sort();
    for (org, name) in [
        ("users", "user1"),
        ("users", "admin"),
        ("fleet", "admin"),
        ("fleet", "atlas-1"),
        ("oracle", "oracle1"),
    ] {
        let client = net.client(org, name).await;
        let bytes = client
            .evaluate(PLANNER_CHAINCODE, planner::GET_CATALOG, &[])
            .await
            .unwrap();
        // Other tests may register robot types of their own (tests/prompt.rs): the paper's
        // are the ones to check.
        let mut got: Vec<_> = type_skills(&json(&bytes))
            .into_iter()
            .filter(|(t, _)| want.iter().any(|(w, _)| w == t))
            .collect();
        got.sort();
        assert_eq!(got, want, "GetCatalog as {name} of {org}");
    }
}

#[tokio::test]
async fn the_ledger_names_the_requester_from_the_certificate_fabric_ca_issued() {
    let net = LiveNetwork::get();
    let (_, request) = user_submits(&net, "user2", "Photograph the red chassis").await;
    let id = request["id"].as_str().unwrap();
    assert_eq!(id.len(), 64, "a Fabric transaction id: {id}");
    assert_eq!(request["requester"], "user2");
    assert_eq!(request["requesterMsp"], "UsersMSP");
    assert_eq!(request["status"], "PENDING");

    // Another org's peer answers the same committed record.
    let fleet = net.client("fleet", "admin").await;
    let stored = json(
        &fleet
            .evaluate(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[id])
            .await
            .unwrap(),
    );
    assert_eq!(stored["id"], request["id"]);
    assert_eq!(stored["createdAt"], request["createdAt"]);

    // One change so far: its transaction is the request's, at the transaction's timestamp.
    let history = json(
        &fleet
            .evaluate(ORACLE_CHAINCODE, oracle::GET_HISTORY, &[id])
            .await
            .unwrap(),
    );
    let changes = history.as_array().expect("GetHistory answers a list");
    assert_eq!(changes.len(), 1, "{history}");
    assert_eq!(changes[0]["txId"], request["id"], "{history}");
    assert_eq!(changes[0]["status"], "PENDING", "{history}");
    assert_eq!(changes[0]["timestamp"], request["createdAt"], "{history}");
}

#[tokio::test]
async fn a_refusal_arrives_with_the_chaincodes_own_message_and_writes_nothing() {
    let net = LiveNetwork::get();
    let robot = net.client("fleet", "atlas-1").await;
    let count = || async {
        let page = robot
            .evaluate(ORACLE_CHAINCODE, oracle::LIST_REQUESTS, &["", "100", ""])
            .await
            .unwrap();
        json(&page)["items"].as_array().unwrap().len()
    };
    let before = count().await;
    let refused = robot
        .submit(
            ORACLE_CHAINCODE,
            oracle::SUBMIT_INTENT,
            &["Weld these two plates"],
        )
        .await
        .unwrap_err();
    assert!(
        refused.is_refused() && refused.stage == Stage::Endorse,
        "a chaincode refusal is final, at the endorsement: {refused:?}"
    );
    assert_eq!(
        refused.refusal(),
        Some("SubmitIntent: caller atlas-1@FleetMSP has role robot; only a user of UsersMSP may submit an intent"),
        "gateway text: {}",
        refused.text
    );
    assert!(refused.transaction_id.is_some(), "{refused:?}");
    assert_eq!(
        count().await,
        before,
        "a refused transaction wrote something"
    );

    // An evaluation's refusal carries the message the same way.
    let missing = robot
        .evaluate(ORACLE_CHAINCODE, oracle::GET_REQUEST, &["no-such-request"])
        .await
        .unwrap_err();
    assert_eq!(missing.stage, Stage::Evaluate, "{missing:?}");
    let message = missing.refusal().unwrap_or_else(|| panic!("{missing}"));
    assert!(message.starts_with("GetRequest: "), "{message}");
    assert!(message.contains("no-such-request"), "{message}");
}

#[tokio::test]
async fn pages_of_requests_follow_the_peers_bookmarks() {
    let net = LiveNetwork::get();
    let user1 = net.client("users", "user1").await;
    let mut submitted = Vec::new();
    for text in ["Cut a steel sheet", "Measure the plate", "Scan the crate"] {
        submitted.push(
            submit_intent(&user1, text).await["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    for status in ["", "PENDING"] {
        let (mut seen, mut bookmark, mut pages) = (Vec::new(), String::new(), 0);
        loop {
            let page = json(
                &user1
                    .evaluate(
                        ORACLE_CHAINCODE,
                        oracle::LIST_REQUESTS,
                        &[status, "2", &bookmark],
                    )
                    .await
                    .unwrap(),
            );
            let items = page["items"].as_array().unwrap();
            assert!(items.len() <= 2, "page size 2 gave {}", items.len());
            seen.extend(items.iter().map(|r| r["id"].as_str().unwrap().to_string()));
            pages += 1;
            bookmark = page["bookmark"].as_str().unwrap().to_string();
            if items.len() < 2 || bookmark.is_empty() {
                break;
            }
            assert!(pages < 1000, "the bookmarks never end");
        }
        let mut unique = seen.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(
            unique.len(),
            seen.len(),
            "a request on two pages ({status:?})"
        );
        for id in &submitted {
            assert!(
                seen.contains(id),
                "{id} missing from the pages of {status:?}"
            );
        }
    }
}

#[tokio::test]
async fn chaincode_events_arrive_and_resume_after_a_checkpoint() {
    let net = LiveNetwork::get();
    let user1 = net.client("users", "user1").await;
    let listener = net.client("oracle", "oracle2").await;
    // Opening a stream returns only once the peer sends an event, so it opens beside the
    // submission rather than before it.
    let opened = tokio::spawn({
        let listener = listener.clone();
        async move { listener.events(ORACLE_CHAINCODE, None).await }
    });
    tokio::time::sleep(Duration::from_millis(500)).await;
    let first = submit_intent(&user1, "Paint the chassis red").await;
    let mut events = within(WAIT, "the events stream", opened)
        .await
        .unwrap()
        .unwrap();
    let event = loop {
        let e = within(WAIT, events::INTENT_SUBMITTED, events.next())
            .await
            .expect("stream ended");
        if e.tx_id == first["id"].as_str().unwrap() {
            break e;
        }
    };
    assert_eq!(event.name, events::INTENT_SUBMITTED);
    assert_eq!(event.chaincode, ORACLE_CHAINCODE);
    assert_eq!(json(&event.payload)["id"], first["id"]);

    // Resumed after that transaction: the next event is the next intent's, not a repeat.
    let checkpoint = Checkpoint {
        block: event.block,
        tx_id: event.tx_id.clone(),
    };
    let second = submit_intent(&user1, "Photograph the painted chassis").await;
    let mut resumed = within(
        WAIT,
        "the resumed stream",
        listener.events(ORACLE_CHAINCODE, Some(&checkpoint)),
    )
    .await
    .unwrap();
    // Other tests submit at the same time: read on until the second intent's event.
    let second_id = second["id"].as_str().unwrap();
    loop {
        let next = within(WAIT, "the second intent's event", resumed.next())
            .await
            .expect("stream ended");
        assert_ne!(next.tx_id, event.tx_id, "the checkpointed event came again");
        assert!(
            next.block >= event.block,
            "an event from before the checkpoint's block"
        );
        if next.tx_id == second_id {
            break;
        }
    }
}

#[tokio::test]
async fn roles_come_from_the_certificates_and_every_refusal_writes_nothing() {
    let net = LiveNetwork::get();
    let (user1, request) = user_submits(&net, "user1", "Scan the pallet").await;
    let id = request["id"].as_str().unwrap();
    let before = user1
        .evaluate(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[id])
        .await
        .unwrap();
    // (org, identity, chaincode, function, args, what the refusal says)
    type Refusal<'a> = (&'a str, &'a str, &'a str, &'a str, Vec<&'a str>, &'a str);
    let refusals: [Refusal; 6] = [
        // An oracle plans intents; it does not state them.
        (
            "oracle",
            "oracle1",
            ORACLE_CHAINCODE,
            oracle::SUBMIT_INTENT,
            vec!["Paint it"],
            "caller oracle1@OracleMSP has role oracle; only a user of UsersMSP may submit an intent",
        ),
        // A member of UsersMSP whose certificate carries no role is not a user.
        (
            "users",
            "guest",
            ORACLE_CHAINCODE,
            oracle::SUBMIT_INTENT,
            vec!["Paint it"],
            "caller guest@UsersMSP has no skillchain.role attribute in its certificate; only a user of UsersMSP may submit an intent",
        ),
        // A user cannot report a plan, whatever the report says.
        (
            "users",
            "user1",
            ORACLE_CHAINCODE,
            oracle::SUBMIT_PLAN,
            vec![id, "{}"],
            "only an oracle of OracleMSP may submit a plan",
        ),
        // The users' admin is an MSP admin but not a user.
        (
            "users",
            "admin",
            ORACLE_CHAINCODE,
            oracle::SUBMIT_INTENT,
            vec!["Paint it"],
            "has role admin; only a user of UsersMSP may submit an intent",
        ),
        // Even an oracle cannot call the planner directly: only the oracle chaincode's SubmitPlan does.
        (
            "oracle",
            "oracle1",
            PLANNER_CHAINCODE,
            planner::ASSIGN_PLAN,
            vec![id, "Atlas:Navigate"],
            "only the oracle chaincode may assign a plan",
        ),
        // A robot's certificate does not make it the fleet's admin.
        (
            "fleet",
            "atlas-2",
            PLANNER_CHAINCODE,
            planner::REGISTER_ROBOT,
            vec!["atlas-9", "Atlas", "[\"Navigate\"]"],
            "only an admin of FleetMSP (the roster's robot vendors) may register a robot",
        ),
    ];
    for (org, name, chaincode, function, args, want) in refusals {
        let client = net.client(org, name).await;
        let error = client.submit(chaincode, function, &args).await.unwrap_err();
        let message = error
            .refusal()
            .unwrap_or_else(|| panic!("{function} as {name}: not a refusal: {error:?}"));
        assert!(message.contains(want), "{function} as {name}: {message}");
    }
    let after = user1
        .evaluate(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[id])
        .await
        .unwrap();
    assert_eq!(after, before, "a refused call changed the request");
    let robots = user1
        .evaluate(PLANNER_CHAINCODE, planner::LIST_ROBOTS, &[])
        .await
        .unwrap();
    assert!(
        !String::from_utf8_lossy(&robots).contains("atlas-9"),
        "a refused registration wrote a robot"
    );
}

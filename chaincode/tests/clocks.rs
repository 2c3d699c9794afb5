//! The transaction's clocks under attack, in memory: a client stamps its proposal up to 15
//! minutes off (the peer's `peer.authentication.timewindow`), and no stamp may bring a deadline
//! forward, reorder what the ledger holds, or write a time the ledger cannot read back. Each test
//! is one attack of the audit (issue #23, item 2 and 3); every one was endorsed before the fix.

mod common;

use common::*;
use skillchain_api::time::{Timestamp, LATEST};
use skillchain_chaincode::ledger::composite_key;
use skillchain_chaincode::oracle::OracleContract;
use std::sync::Arc;

const FOURTEEN_MINUTES: i64 = 14 * 60;

/// user1's `ExpireTask` stamped +14 min on a step assigned a second before was endorsed live.
#[tokio::test]
async fn a_step_cannot_be_expired_by_a_stamp_from_the_future() {
    let n = Fleet::planned_step().await;
    let iris = robot("iris-1");
    let expiry_refused = |expected| n.expire_task_refused(&iris, &n.id, "0", expected);
    n.net.set_client_skew(FOURTEEN_MINUTES);
    expiry_refused(
        "840 s ahead of this peer's clock (2026-06-18T07:48:17Z); at most 30 s are tolerated",
    )
    .await;
    // Within the tolerance the stamp is past the deadline (60 s), the peer's clock is not.
    n.net.advance(45);
    n.net.set_client_skew(29);
    expiry_refused("is due at 2026-06-18T07:49:16Z, 14 s from now by this peer's clock").await;
    n.net.set_client_skew(0);
    n.net.advance(16);
    n.expire_task(&iris, &n.id, "0").await;
}

/// Expiry takes a robot out of service: a user could otherwise expire every late step (any
/// vendor may: chaincode/tests/roster.rs).
#[tokio::test]
async fn only_a_vendor_expires_a_step() {
    let n = Fleet::planned_step().await;
    n.net.advance(3600);
    for who in [user(), oracle_node()] {
        n.expire_task_refused(
            &who,
            &n.id,
            "0",
            "only a robot or an admin of FleetMSP (the roster's robot vendors) may expire a step",
        )
        .await;
    }
    n.expire_task(&fleet_admin(), &n.id, "0").await;
}

/// Any member could fail every pending request by stamping its `ExpireRequest` ahead.
#[tokio::test]
async fn a_request_cannot_be_expired_by_a_stamp_from_the_future() {
    let n = Net::fleet().await;
    let id = n.intent("paint the chassis red").await;
    let expires_at = n.request(&id).await["expiresAt"].clone();
    n.net.set_client_skew(FOURTEEN_MINUTES);
    n.expire_request_refused(&user(), &id, "s ahead of this peer's clock")
        .await;
    n.net.set_client_skew(29);
    n.net.advance(600 - 10);
    n.expire_request_refused(
        &user(),
        &id,
        &format!(
            "expires at {}, 10 s from now by this peer's clock",
            expires_at.as_str().unwrap()
        ),
    )
    .await;
    n.net.set_client_skew(0);
    n.net.advance(11);
    let r = n.ok("oracle", &user(), "ExpireRequest", &[&id]).await;
    assert_eq!(r.json()["status"], "FAILED");
}

/// Backdating would put a step's report before its assignment, or a plan before its request.
#[tokio::test]
async fn a_stamp_earlier_than_the_record_it_acts_on_is_refused() {
    let n = Fleet::planned_step().await;
    n.net.set_client_skew(-20);
    n.complete_refused(
        &robot(&n.robot),
        &n.id,
        "0",
        "is stamped 2026-06-18T07:47:57Z, before the step's assignment (2026-06-18T07:48:16Z)",
    )
    .await;
    let id = {
        n.net.set_client_skew(0);
        n.intent("paint the chassis red").await
    };
    n.net.set_client_skew(-20);
    n.expire_request_refused(&user(), &id, "before the request it expires")
        .await;
}

/// A year-10000 stamp would be written as five digits no reader parsed (every ListRequests
/// page, GetRequest and the daemon's replay failing for everyone); the peer's own window stops
/// it today, the contract stops it whatever the peer allows.
#[tokio::test]
async fn a_stamp_past_year_9999_is_refused_at_the_door() {
    let n = Net::fleet().await;
    let now = n.net.now();
    n.net.set_client_skew(LATEST.seconds - now.seconds + 1);
    n.refused(
        "oracle",
        &user(),
        "SubmitIntent",
        &["paint the chassis red"],
        "is stamped +010000-01-01T00:00:00Z, outside 1970-01-01T00:00:00Z to 9999-12-31T23:59:59.999999999Z",
    )
    .await;
    assert_eq!(
        Timestamp::parse("+010000-01-01T00:00:00Z"),
        Some(Timestamp::new(LATEST.seconds + 1, 0))
    );
}

/// A step planned on the paper's fleet: its request id and the robot it went to.
struct Fleet {
    chain: Net,
    id: String,
    robot: String,
}

impl std::ops::Deref for Fleet {
    type Target = Net;
    fn deref(&self) -> &Net {
        &self.chain
    }
}

impl Fleet {
    /// One Atlas step (60 s deadline) assigned at 2026-06-18T07:48:16Z; the clock then moves
    /// one second on.
    async fn planned_step() -> Fleet {
        let chain = Net::fleet().await;
        let (id, _) = chain.planned("Atlas:Navigate;Iris:Photograph").await;
        let robot = chain.assignee(&id, 0).await;
        chain.net.advance(1);
        Fleet { chain, id, robot }
    }
}

/// One record the code cannot read costs only itself: ListRequests lists it as unreadable and
/// goes on with the page.
#[tokio::test]
async fn an_unreadable_request_costs_only_itself() {
    let n = Net::fleet().await;
    let good = n.intent("paint the chassis red").await;
    n.net.deploy("oracle", Arc::new(Vandal));
    let key = composite_key("request", &["0000-bad"]);
    n.net
        .submit(
            "oracle",
            &user(),
            "Put",
            &[
                &key,
                r#"{"id":"0000-bad","createdAt":"10000-01-01T00:00:00Z"}"#,
            ],
        )
        .await
        .result
        .unwrap();
    n.net.deploy("oracle", Arc::new(OracleContract::default()));
    let page = n.query("oracle", "ListRequests", &["", "", ""]).await;
    assert_eq!(page_items(&page, "id"), [good.as_str()]);
    assert_eq!(page["unreadable"][0]["id"], "0000-bad");
    assert!(page["unreadable"][0]["reason"]
        .as_str()
        .unwrap()
        .starts_with("stored request is unreadable"));
    assert_eq!(page["fetchedCount"], 2);
}

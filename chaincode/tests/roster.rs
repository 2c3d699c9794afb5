//! The roster of member orgs on the ledger (issue #32): founded with every founding org's
//! approval, changed by a majority with the users' org among it, never by the fleet and the
//! oracle org alone; a retired vendor's robots leave service in the same transaction and hand
//! their steps back; a robot type belongs to the vendor that registered it first; any vendor may
//! expire a late step; a requester may cancel its own job.

mod common;

use common::*;
use skillchain_chaincode::memory::MemoryNetwork;
use skillchain_chaincode::PlannerContract;
use std::sync::Arc;

fn found(members: &[(&str, bool)]) -> String {
    let members: Vec<_> = members
        .iter()
        .map(|(msp, vendor)| serde_json::json!({"msp": msp, "vendor": vendor}))
        .collect();
    serde_json::json!({"kind": "found", "members": members}).to_string()
}

fn retire(msp: &str) -> String {
    serde_json::json!({"kind": "retire", "msp": msp}).to_string()
}

#[tokio::test]
async fn the_founding_takes_effect_once_every_org_it_names_approved() {
    let net = MemoryNetwork::new();
    net.deploy("planner", Arc::new(PlannerContract::default()));
    let n = Net { net };
    n.refused(
        "planner",
        &user(),
        "GetCatalog",
        &[],
        "the roster of member orgs is not founded yet",
    )
    .await;
    let founding = found(&[
        ("FleetMSP", true),
        ("UsersMSP", false),
        ("OracleMSP", false),
    ]);
    n.refuses(
        "planner",
        "ProposeRosterChange",
        &[
            (&user(), &[&founding], "only an org's admin may propose"),
            (
                &caller("EvilMSP", "admin", Some("admin"), None),
                &[&founding],
                "only an admin of a founding org may propose it",
            ),
            (
                &fleet_admin(),
                &[&found(&[("FleetMSP", true), ("FleetMSP", false)])],
                "the founding names FleetMSP twice",
            ),
            (
                &fleet_admin(),
                &[r#"{"kind":"found"}"#],
                "changeJson is not",
            ),
        ],
    )
    .await;
    let proposed = n
        .propose_roster_change(&fleet_admin(), &founding)
        .await
        .json();
    assert!(proposed["roster"].is_null(), "{proposed}");
    let approved = n
        .approve_roster_change(&users_admin(), "founding")
        .await
        .json();
    assert_eq!(
        approved["needs"],
        "the approval of every org it names; missing: OracleMSP"
    );
    n.refuses(
        "planner",
        "ApproveRosterChange",
        &[
            (
                &users_admin(),
                &["founding"],
                "UsersMSP approved \"found the roster",
            ),
            (
                &fleet2_admin(),
                &["founding"],
                "is of an org whose approval does not count",
            ),
        ],
    )
    .await;
    let founded = n
        .approve_roster_change(&oracle_admin(), "founding")
        .await
        .json();
    assert_eq!(founded["roster"].as_array().unwrap().len(), 3, "{founded}");
    n.refused(
        "planner",
        &fleet_admin(),
        "ProposeRosterChange",
        &[&founding],
        "the roster is founded already",
    )
    .await;
    n.ok("planner", &user(), "GetCatalog", &[]).await;
}

/// The attack: a majority of admins without the users' org (the fleet and the oracle org, whom
/// `org add` used to ask by default) admits an org as a vendor, which would inherit work.
#[tokio::test]
async fn the_fleet_and_the_oracle_org_alone_admit_no_vendor() {
    let n = Net::fleet().await;
    let admit = admit_vendor("Fleet2MSP");
    n.propose_roster_change(&fleet_admin(), &admit).await;
    let update = n
        .approve_roster_change(&oracle_admin(), "Fleet2MSP")
        .await
        .json();
    assert!(update["roster"].is_null(), "{update}");
    assert!(
        update["needs"]
            .as_str()
            .unwrap()
            .ends_with("UsersMSP among them; not yet approved by UsersMSP"),
        "{update}"
    );
    #[rustfmt::skip] // one refusal a row
    n.refuses_each(&[
        ("planner", &fleet2_admin(), "RegisterRobot", &["forge-1", "Forge", r#"["Navigate"]"#], "caller admin@Fleet2MSP has role admin; only an admin of FleetMSP (the roster's robot vendors) may register a robot"),
        // The oracle org's reads ask the planner's roster too.
        ("oracle", &fleet2_admin(), "ListRequests", &["", "", ""], "caller admin@Fleet2MSP is not from a member org (the roster names FleetMSP, UsersMSP, OracleMSP)"),
        // A second proposal about the same org waits for the first to be settled or withdrawn.
        ("planner", &oracle_admin(), "ProposeRosterChange", &[&admit], "a change about Fleet2MSP is open already"),
        ("planner", &oracle_admin(), "WithdrawRosterChange", &["Fleet2MSP"], "only an admin of FleetMSP may withdraw it"),
    ])
    .await;
    let roster = n.query("planner", "GetRoster", &[]).await;
    assert_eq!(
        roster["proposals"][0]["approvals"],
        serde_json::json!(["FleetMSP", "OracleMSP"])
    );
    n.approve_roster_change(&users_admin(), "Fleet2MSP").await;
    let roster = n.query("planner", "GetRoster", &[]).await;
    assert_eq!(
        roster["members"][3],
        serde_json::json!({"msp": "Fleet2MSP", "vendor": true})
    );
    assert_eq!(roster["proposals"], serde_json::json!([]));
    n.register_robot_with(&fleet2_admin(), "forge-1", "Forge", r#"["Navigate"]"#)
        .await;
}

/// The attack: another vendor registers an instance of the fleet's robot type, which the
/// scheduler then gives the fleet's work to.
#[tokio::test]
async fn an_instance_of_another_vendors_type_needs_its_grant() {
    let n = Net::two_vendors().await;
    n.set_type_grant(&fleet_admin(), "Atlas", "Fleet2MSP", "false")
        .await;
    let foreign = ["-atlas", "Atlas", &skills_json("Atlas")];
    n.refused(
        "planner",
        &fleet2_admin(),
        "RegisterRobot",
        &foreign,
        "robot type Atlas belongs to FleetMSP, which registered it first; an admin of FleetMSP lets Fleet2MSP register instances of it (SetRobotTypeGrant [\"Atlas\", \"Fleet2MSP\", \"true\"])",
    )
    .await;
    n.refuses(
        "planner",
        "SetRobotTypeGrant",
        &[
            (
                &fleet2_admin(),
                &["Atlas", "Fleet2MSP", "true"],
                "robot type Atlas belongs to FleetMSP; only its admin may grant it",
            ),
            (
                &user(),
                &["Atlas", "Fleet2MSP", "true"],
                "only an admin of FleetMSP",
            ),
            (
                &fleet_admin(),
                &["Atlas", "OracleMSP", "true"],
                "OracleMSP is no robot vendor on the roster",
            ),
            (
                &fleet_admin(),
                &["Atlas", "Fleet2MSP", "yes"],
                "granted must be true or false",
            ),
        ],
    )
    .await;
    n.set_type_grant(&fleet_admin(), "Atlas", "Fleet2MSP", "true")
        .await;
    n.ok("planner", &fleet2_admin(), "RegisterRobot", &foreign)
        .await;
    // A licensee uses the type as its owner defined it.
    n.refused(
        "planner",
        &fleet2_admin(),
        "RegisterRobot",
        &["forge-2", "Atlas", r#"["Navigate","Grasp"]"#],
        "robot type Atlas belongs to FleetMSP, which alone changes its skills",
    )
    .await;
}

/// The attack: a vendor's robot takes a step and stalls; only that vendor could expire it, so
/// the job held forever.
#[tokio::test]
async fn any_vendor_expires_a_step_stalled_on_another_vendors_robot() {
    let n = Net::two_vendors().await;
    n.register_robot(&fleet2_admin(), "forge-1", "Atlas").await;
    for atlas in ["atlas-1", "atlas-2"] {
        n.set_availability(&fleet_admin(), atlas, "false").await;
    }
    let (id, _) = n.planned("Atlas:Navigate").await;
    assert_eq!(n.assignee(&id, 0).await, "forge-1");
    n.net.advance(3600);
    n.expire_task(&fleet_admin(), &id, "0").await;
    assert_eq!(n.robot("forge-1").await["available"], false);
    assert_eq!(
        n.job(&id).await["steps"][0]["attempts"][0]["outcome"],
        "EXPIRED"
    );
}

/// The attack: a vendor leaves the channel (`org remove`) and its robots stay schedulable, so
/// every step given to them hangs.
#[tokio::test]
async fn retiring_a_vendor_takes_its_robots_out_and_hands_their_steps_back() {
    let n = Net::two_vendors().await;
    for id in ["forge-1", "forge-2"] {
        n.register_robot(&fleet2_admin(), id, "Atlas").await;
    }
    // Four Atlas jobs: the fleet's two Atlases and fleet2's two each hold one (the first by id
    // first: job 0 is atlas-1's).
    let mut jobs = Vec::new();
    for _ in 0..4 {
        jobs.push(n.planned("Atlas:Navigate;Vulcan:Cut").await.0);
    }
    let on_forge: Vec<&String> = {
        let mut v = Vec::new();
        for id in &jobs {
            if n.assignee(id, 0).await.starts_with("forge") {
                v.push(id);
            }
        }
        v
    };
    assert_eq!(on_forge.len(), 2);
    // Its first step done, atlas-1 is free for one of fleet2's.
    n.complete(&jobs[0], 0).await;
    n.propose_roster_change(&fleet_admin(), &retire("Fleet2MSP"))
        .await;
    n.approve_roster_change(&users_admin(), "Fleet2MSP").await;
    let update = n
        .approve_roster_change(&oracle_admin(), "Fleet2MSP")
        .await
        .json();
    assert_eq!(
        update["robotsRetired"],
        serde_json::json!(["forge-1", "forge-2"])
    );
    for forge in ["forge-1", "forge-2"] {
        let robot = n.robot(forge).await;
        assert_eq!(robot["available"], false, "{robot}");
        assert!(robot["current"].is_null(), "{robot}");
        assert_eq!(robot["status"], "IDLE", "{robot}");
        assert!(
            robot["unavailableReason"]
                .as_str()
                .unwrap()
                .contains("its vendor Fleet2MSP was retired"),
            "{robot}"
        );
    }
    // One withdrawn step went to the freed Atlas, the other back to the queue; none is lost.
    let mut statuses = Vec::new();
    for id in &on_forge {
        let step = &n.job(id).await["steps"][0];
        assert_eq!(step["attempts"][0]["outcome"], "WITHDRAWN", "{step}");
        statuses.push(step["status"].as_str().unwrap().to_string());
    }
    statuses.sort();
    assert_eq!(statuses, ["ASSIGNED", "WAITING"]);
    // Its robots and admin act no more.
    n.refused(
        "planner",
        &fleet2_admin(),
        "RegisterRobot",
        &["forge-3", "Forge", r#"["Navigate"]"#],
        "only an admin of FleetMSP (the roster's robot vendors)",
    )
    .await;
    // The fleet's Atlases finish every job.
    for id in &jobs {
        for step in 0..2 {
            if n.job(id).await["steps"][step]["status"] == "ASSIGNED" {
                n.complete(id, step).await;
            }
        }
    }
    for _ in 0..4 {
        for id in &jobs {
            let job = n.job(id).await;
            let current = job["currentStep"].as_u64().unwrap() as usize;
            if job["status"] == "RUNNING" && job["steps"][current]["status"] == "ASSIGNED" {
                n.complete(id, current).await;
            }
        }
    }
    for id in &jobs {
        assert_eq!(n.job(id).await["status"], "COMPLETED", "{id}");
    }
}

#[tokio::test]
async fn a_requester_cancels_its_own_job_and_the_robot_takes_the_next() {
    let n = Net::fleet().await;
    let (first, _) = n.planned("Iris:Photograph;Iris:ScanQR").await;
    let (second, _) = n.planned("Iris:Photograph").await;
    assert_eq!(n.job(&second).await["steps"][0]["status"], "WAITING");
    let bob = caller("UsersMSP", "bob", Some("user"), None);
    n.refuses(
        "planner",
        "CancelJob",
        &[
            (
                &bob,
                &[&first, "not mine"],
                "only its requester alice@UsersMSP or an admin of UsersMSP may",
            ),
            (
                &fleet_admin(),
                &[&first, "fleet"],
                "only its requester alice@UsersMSP",
            ),
            (&user(), &[&first, " "], "the reason is empty"),
        ],
    )
    .await;
    let cancelled = n
        .ok(
            "planner",
            &user(),
            "CancelJob",
            &[&first, "ordered by mistake"],
        )
        .await
        .json();
    assert_eq!(
        cancelled["reason"],
        "cancelled by alice@UsersMSP: ordered by mistake"
    );
    let job = n.job(&first).await;
    assert_eq!(job["status"], "FAILED");
    assert_eq!(job["steps"][0]["attempts"][0]["outcome"], "WITHDRAWN");
    assert_eq!(
        job["steps"][1]["status"], "PENDING",
        "a step not done never runs"
    );
    // The freed Iris took the waiting job at once.
    assert_eq!(
        assignments(&cancelled),
        [(second.clone(), 0, "iris-1".to_string())]
    );
    n.complete_refused(
        &robot("iris-1"),
        &first,
        "0",
        "its steps can no longer change",
    )
    .await;
    n.refused(
        "planner",
        &user(),
        "CancelJob",
        &[&first, "again"],
        "only a RUNNING job can be cancelled",
    )
    .await;
    // The users' admin cancels for its users; a waiting step leaves the queue.
    let (third, _) = n.planned("Iris:Photograph").await;
    assert_eq!(n.job(&third).await["steps"][0]["status"], "WAITING");
    n.ok("planner", &users_admin(), "CancelJob", &[&third, "budget"])
        .await;
    n.complete(&second, 0).await;
    assert_eq!(n.robot("iris-1").await["status"], "IDLE");
}

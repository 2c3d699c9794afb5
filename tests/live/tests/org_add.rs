//! An org joins the running channel: `network.sh org add fleet2` (Fleet2MSP, a second robot
//! vendor with its own CA, peer, admin and robots) while users keep submitting intents and the
//! fleet's robots keep working. It proves that
//! - a config update signed by too few of the channel's admins is refused by the orderer and the
//!   channel's members stay as they were; by default every org's admin signs;
//! - no intent submitted before, during or after the update is lost: each one's job completes;
//! - fleet2's admin registers its robots, the planner gives them steps (the fleet's Atlas robots
//!   taken out of service), and its DApps complete them through fleet2's own peer;
//! - a client claiming Fleet2MSP with a certificate of the fleet's CA is refused, and so is a node
//!   doing so (the orderer will not deliver it the channel's blocks);
//! - a chaincode definition then needs fleet2's approval too (the channel's LifecycleEndorsement
//!   names every peer org), and no longer once it left;
//! - fleet2 is on the contracts' roster as a robot vendor only once the users' admin approved
//!   too (`skillchain members`), and registers instances of the fleet's Atlas type only once the
//!   fleet's admin granted it (without, refused: the foreign instance of issue #32);
//! - `network.sh org remove fleet2` takes it off again (3 of the 4 admins sign): retired from the
//!   roster first, its robots leave service in that transaction, and intents keep completing.
//!
//! It changes the channel under the other tests (fleet2 in and out, the endorsement policy
//! twice), so the full suites on loopback skip it; tests/run runs it in its short run on hosts,
//! with fleet2's peer and DApps on fleet2's own host.

use skillchain_api::planner;
use skillchain_api::PLANNER_CHAINCODE;
use skillchain_client::FabricClient;
use skillchain_live::pipeline::{finished_job, json, submit, tasks, Pipeline};
use skillchain_live::{repo_dir, submit_settled, LiveNetwork};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

const FLEET2_ROBOTS: [&str; 2] = ["forge-1", "forge-2"];

/// What `network.sh status` reads from the channel's config block after `label`.
fn status_line(net: &LiveNetwork, label: &str) -> String {
    let status = net.try_network_sh(&["status"]).expect("network.sh status");
    status
        .lines()
        .find_map(|l| l.split_once(label).map(|(_, orgs)| orgs.trim().to_string()))
        .unwrap_or_else(|| panic!("no {label:?} in: {status}"))
}

/// The channel's application orgs.
fn channel_orgs(net: &LiveNetwork) -> String {
    status_line(net, "application orgs: ")
}

/// The orgs whose approval a chaincode definition needs (the LifecycleEndorsement policy).
fn approvers(net: &LiveNetwork) -> String {
    status_line(net, "a chaincode definition needs the approval of: ")
}

/// `network.sh org <args>` on a blocking thread, so that the runtime's tasks keep running.
async fn org_sh(net: &LiveNetwork, args: &'static [&'static str]) -> Result<String, String> {
    let dir = net.dir.clone();
    tokio::task::spawn_blocking(move || LiveNetwork { dir }.try_network_sh(args))
        .await
        .unwrap()
}

/// `admin` puts each of `robots` in (`"true"`) or out (`"false"`) of service.
async fn set_availability(admin: &FabricClient, robots: &[&str], available: &str) {
    for robot in robots {
        submit_settled(
            admin,
            PLANNER_CHAINCODE,
            planner::SET_ROBOT_AVAILABILITY,
            &[*robot, available],
        )
        .await
        .unwrap();
    }
}

/// The robot `id` as the planner has it on the ledger.
async fn robot(user: &FabricClient, id: &str) -> serde_json::Value {
    json(
        &user
            .evaluate(PLANNER_CHAINCODE, planner::GET_ROBOT, &[id])
            .await
            .unwrap(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "changes the endorsement policy twice: tests/run runs this in its run on hosts"]
async fn fleet2_joins_while_intents_flow_and_its_robots_get_steps() {
    let net = LiveNetwork::get();
    assert_eq!(channel_orgs(&net), "FleetMSP OracleMSP UsersMSP");
    assert_eq!(approvers(&net), "FleetMSP UsersMSP");
    too_few_signers_are_refused(&net);

    Pipeline::register_providers(&net).await;
    let mut pipeline = Pipeline::start(&net, &[]).await;
    let user = net.client("users", "user1").await;
    fleet2_joins_while_intents_flow(&net, &user, &pipeline).await;

    let fleet2_admin = net.client("fleet2", "admin").await;
    let fleet_admin = net.client("fleet", "admin").await;
    register_fleet2_robots(&net, &user, [&fleet_admin, &fleet2_admin], &mut pipeline).await;
    // fleet2's admin cannot take the fleet's robots out of service; the fleet's admin can.
    let refusal = submit_settled(
        &fleet2_admin,
        PLANNER_CHAINCODE,
        planner::SET_ROBOT_AVAILABILITY,
        &["atlas-1", "false"],
    )
    .await
    .expect_err("fleet2's admin took atlas-1 out of service");
    assert!(
        refusal
            .to_string()
            .contains("is not of FleetMSP, the org of robot atlas-1"),
        "{refusal}"
    );
    set_availability(&fleet_admin, &["atlas-1", "atlas-2"], "false").await;
    let with_atlas = atlas_steps_go_to_fleet2(&user, &pipeline).await;

    an_impostor_client_is_refused(&net, &user).await;
    an_impostor_node_is_refused(&net, &pipeline);

    // fleet2 leaves: the other orgs retire it from the roster, which takes its robots out of
    // service, the channel's admins (3 of the 4 now) remove it, and intents keep completing on
    // the fleet's robots.
    set_availability(&fleet_admin, &["atlas-1", "atlas-2"], "true").await;
    let removed = org_sh(&net, &["org", "remove", "fleet2"])
        .await
        .unwrap_or_else(|e| panic!("org remove fleet2 failed: {e}"));
    for said in [
        "in effect: retire Fleet2MSP",
        "robots taken out of service: forge-1, forge-2",
        "org remove: Fleet2MSP left channel skillchain",
    ] {
        assert!(removed.contains(said), "{said:?} not in {removed}");
    }
    for id in FLEET2_ROBOTS {
        let retired = robot(&user, id).await;
        assert_eq!(retired["available"], false, "{retired}");
        assert!(
            retired["unavailableReason"]
                .as_str()
                .unwrap_or_default()
                .contains("its vendor Fleet2MSP was retired from the roster"),
            "{retired}"
        );
    }
    assert_eq!(channel_orgs(&net), "FleetMSP OracleMSP UsersMSP");
    assert_eq!(approvers(&net), "FleetMSP UsersMSP");
    let id = submit(&user, &with_atlas[0]).await;
    finished_job(&user, &id, Duration::from_secs(120), &pipeline.logs()).await;
    pipeline.stop();
}

/// One admin's signature of the two (MAJORITY of three) the Application group's Admins want.
fn too_few_signers_are_refused(net: &LiveNetwork) {
    let refused = net
        .try_network_sh(&["org", "add", "fleet2", "--signers", "fleet"])
        .expect_err("a config update signed by FleetMSP alone was accepted");
    assert!(
        refused.contains("the orderer refused the config update signed by the admins of FleetMSP"),
        "{refused}"
    );
    assert_eq!(channel_orgs(net), "FleetMSP OracleMSP UsersMSP");
}

/// `org add fleet2` while `user` submits intents every half second (in a task of their own),
/// then every one of those intents' jobs completes.
async fn fleet2_joins_while_intents_flow(
    net: &LiveNetwork,
    user: &FabricClient,
    pipeline: &Pipeline,
) {
    let intents: Vec<String> = tasks(40).into_iter().map(|(intent, _)| intent).collect();
    let joined = Arc::new(AtomicBool::new(false));
    let flowing = {
        let (joined, user) = (joined.clone(), user.clone());
        tokio::spawn(async move {
            let mut ids = Vec::new();
            for intent in intents.iter().cycle() {
                ids.push(submit(&user, intent).await);
                if joined.load(Ordering::SeqCst) {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
            ids
        })
    };
    let added = org_sh(net, &["org", "add", "fleet2"]).await;
    joined.store(true, Ordering::SeqCst);
    let added = added.unwrap_or_else(|e| panic!("org add fleet2 failed: {e}"));
    assert!(
        added.contains("org add: Fleet2MSP is on channel skillchain"),
        "{added}"
    );
    // By default every org's admin is asked, the users' too, not just a majority; the
    // contracts' roster admits it once the users approved.
    for said in [
        "signed by the admins of FleetMSP OracleMSP UsersMSP",
        "in effect: admit Fleet2MSP as a vendor",
    ] {
        assert!(added.contains(said), "{said:?} not in {added}");
    }
    assert_eq!(channel_orgs(net), "Fleet2MSP FleetMSP OracleMSP UsersMSP");
    // fleet2's peer now checks the others too: no definition is committed without it.
    assert_eq!(approvers(net), "FleetMSP UsersMSP Fleet2MSP");
    let ids = flowing.await.unwrap();
    assert!(
        ids.len() >= 3,
        "only {} intents while fleet2 joined",
        ids.len()
    );
    for id in &ids {
        finished_job(user, id, Duration::from_secs(120), &pipeline.logs()).await;
    }
}

/// fleet2's admin registers its robots as Atlas, with the skills the type has on the ledger, once
/// the fleet's admin, whose type it is, granted it; their DApps start on fleet2's peer.
async fn register_fleet2_robots(
    net: &LiveNetwork,
    user: &FabricClient,
    [fleet_admin, fleet2_admin]: [&FabricClient; 2],
    pipeline: &mut Pipeline,
) {
    let catalog = json(
        &user
            .evaluate(PLANNER_CHAINCODE, planner::GET_CATALOG, &[])
            .await
            .unwrap(),
    );
    let atlas = catalog["robotTypes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "Atlas")
        .expect("Atlas in the catalog")
        .clone();
    let skills = serde_json::json!({"role": atlas["role"], "skills": atlas["skills"]}).to_string();
    let foreign = submit_settled(
        fleet2_admin,
        PLANNER_CHAINCODE,
        planner::REGISTER_ROBOT,
        &[FLEET2_ROBOTS[0], "Atlas", &skills],
    )
    .await
    .expect_err("fleet2 registered an instance of the fleet's Atlas without its grant");
    assert!(
        foreign
            .to_string()
            .contains("robot type Atlas belongs to FleetMSP, which registered it first"),
        "{foreign}"
    );
    submit_settled(
        fleet_admin,
        PLANNER_CHAINCODE,
        planner::SET_ROBOT_TYPE_GRANT,
        &["Atlas", "Fleet2MSP", "true"],
    )
    .await
    .unwrap();
    for robot in FLEET2_ROBOTS {
        submit_settled(
            fleet2_admin,
            PLANNER_CHAINCODE,
            planner::REGISTER_ROBOT,
            &[robot, "Atlas", &skills],
        )
        .await
        .unwrap();
        pipeline
            .robots
            .push(pipeline.robot_of(net, "fleet2", robot, &[]));
    }
    let registered = robot(user, "forge-1").await;
    assert_eq!(registered["org"], "Fleet2MSP", "{registered}");
}

/// With the fleet's Atlas robots out of service, the Atlas steps of two intents go to fleet2's
/// robots and complete; returns those intents.
async fn atlas_steps_go_to_fleet2(user: &FabricClient, pipeline: &Pipeline) -> Vec<String> {
    let with_atlas: Vec<String> = tasks(40)
        .into_iter()
        .filter(|(_, truth)| truth.contains("Atlas:"))
        .take(2)
        .map(|(intent, _)| intent)
        .collect();
    assert!(
        !with_atlas.is_empty(),
        "no SkillChain-RTD task with an Atlas step"
    );
    for intent in &with_atlas {
        let id = submit(user, intent).await;
        let job = finished_job(user, &id, Duration::from_secs(120), &pipeline.logs()).await;
        let atlas_robots: Vec<&str> = job["steps"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|s| s["robotType"] == "Atlas")
            .map(|s| s["robotId"].as_str().unwrap())
            .collect();
        assert!(
            !atlas_robots.is_empty() && atlas_robots.iter().all(|r| FLEET2_ROBOTS.contains(r)),
            "the Atlas steps went to {atlas_robots:?}, not to fleet2's robots: {job}"
        );
    }
    with_atlas
}

/// A client that claims Fleet2MSP with the fleet's atlas-1 certificate and key is refused.
async fn an_impostor_client_is_refused(net: &LiveNetwork, user: &FabricClient) {
    let mut impostor = net.connection("fleet", "atlas-1");
    impostor.msp_id = "Fleet2MSP".into();
    let refused = match FabricClient::connect(&impostor, skillchain_live::CHANNEL).await {
        Ok(client) => client
            .submit(
                PLANNER_CHAINCODE,
                planner::SET_ROBOT_AVAILABILITY,
                &["forge-1", "false"],
            )
            .await
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Err(e) => Err(e.to_string()),
    };
    let refused = refused.expect_err("a FleetMSP certificate passed for Fleet2MSP");
    assert!(!refused.is_empty());
    let forge = robot(user, "forge-1").await;
    assert_eq!(forge["available"], true, "{forge}");
}

/// A fleet2 node with the fleet's peer certificate (and the fleet's CA) under Fleet2MSP: the
/// orderer refuses it the channel's blocks, as it would a peer started so.
fn an_impostor_node_is_refused(net: &LiveNetwork, pipeline: &Pipeline) {
    let block = pipeline.dir.path().join("impostor-0.block");
    let fetch = std::process::Command::new("bash")
        .arg("-c")
        // The orderer arguments are several words: unquoted on purpose.
        .arg(
            r#". "$1" fleet2 admin 2>/dev/null || exit 2; export CORE_PEER_MSPCONFIGPATH="$2"
               exec peer channel fetch 0 "$3" -c skillchain $SKILLCHAIN_ORDERER_ARGS"#,
        )
        .arg("fetch")
        .arg(repo_dir().join("fabric-network/env.sh"))
        .arg(net.dir.join("crypto/fleet/nodes/peer0.fleet/msp"))
        .arg(&block)
        .env("SKILLCHAIN_NETWORK_DIR", &net.dir)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&fetch.stderr);
    assert_eq!(fetch.status.code(), Some(1), "{said}");
    assert!(
        said.contains("can't read the block: &{FORBIDDEN}"),
        "{said}"
    );
    assert!(!block.exists());
}

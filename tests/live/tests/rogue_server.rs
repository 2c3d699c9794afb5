//! One org cannot forge the ledger with its own chaincode server (issue #37): each peer org runs
//! its own servers and its peer dials only those, so an org that swaps its planner server for a
//! hostile one gets only its own endorsement for what the hostile server accepts.
//!
//! Played both ways, on the running network: the fleet (then the users) stops its own
//! `planner` server and starts, on the same address with the same package id, the probe's server,
//! which writes any key it is asked to (`Put`, no rules); `network.sh status` then says that the
//! orgs' planner servers run different builds. A `planner.Put` submitted through that
//! org's own gateway (whose peer asks the rogue first) is endorsed by the rogue and refused by the
//! other org's real planner: the submission fails with "the orgs' results differ", nothing is
//! committed (both peers' chain tips unchanged), and the rogue's own read of the key finds nothing
//! on its org's ledger. Then the real server is started again and the planner answers as before.
//!
//! And the honest failure beside it: the users' oracle server down. Reads through the fleet's
//! peer are still answered; an intent is refused with an error naming the users' peer; after the
//! server's restart the same intent commits.

use skillchain_api::{oracle, planner};
use skillchain_api::{probe, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{CallError, ErrorKind, FabricClient};
use skillchain_live::{binary, exclusive, within, LiveNetwork};
use std::path::PathBuf;
use std::time::Duration;

/// The key the rogue is asked to write.
const FORGED_KEY: &str = "forged-by-a-rogue-server";

/// Org `org`'s planner server replaced by the probe's server, as the org's admin would: its
/// launcher (address, TLS identity, package id) made to exec the other binary, then started with
/// `network.sh`. `restore` puts the real launcher back and starts it again.
struct RogueServer {
    node: String,
    launcher: PathBuf,
    real: String,
}

impl RogueServer {
    fn start(net: &LiveNetwork, org: &str) -> RogueServer {
        let node = format!("planner.{org}");
        let launcher = net.dir.join("nodes").join(&node).join("run.sh");
        let real = std::fs::read_to_string(&launcher).expect("the planner server's launcher");
        let (head, exec) = real.rsplit_once("\nexec ").expect("an exec line");
        // `exec "BINARY"`, or on hosts `exec ip netns exec HOST "BINARY"`.
        let prefix = &exec[..exec.find('"').expect("a quoted binary")];
        let rogue = format!(
            "{head}\nexec {prefix}\"{}\"\n",
            binary("probe-chaincode").display()
        );
        net.network_sh(&["stop", &node]);
        std::fs::write(&launcher, rogue).unwrap();
        net.network_sh(&["start", &node]);
        RogueServer {
            node,
            launcher,
            real,
        }
    }

    /// The rogue stopped and the org's real server started again, answering its peer.
    async fn restore(self, net: &LiveNetwork, client: &FabricClient) {
        net.network_sh(&["stop", &self.node]);
        std::fs::write(&self.launcher, &self.real).unwrap();
        net.network_sh(&["start", &self.node]);
        within(
            Duration::from_secs(60),
            "the real planner to answer again",
            async {
                while client
                    .evaluate(PLANNER_CHAINCODE, planner::GET_CATALOG, &[])
                    .await
                    .is_err()
                {
                    tokio::time::sleep(Duration::from_millis(500)).await;
                }
            },
        )
        .await;
    }
}

/// The probe's `Get` of [`FORGED_KEY`] through `client`'s peer.
async fn read_forged_key(client: &FabricClient) -> Result<Vec<u8>, CallError> {
    client
        .evaluate(PLANNER_CHAINCODE, probe::GET, &[FORGED_KEY])
        .await
}

/// Whether `read` was refused because nothing is stored under the key.
fn finds_nothing(read: &Result<Vec<u8>, CallError>) -> bool {
    read.as_ref().is_err_and(|e| {
        e.refusal()
            .is_some_and(|m| m.contains("nothing is stored under key"))
    })
}

/// A write only `org`'s rogue server accepts, through `org`'s gateway, is not committed.
async fn forged_write_is_refused(
    net: &LiveNetwork,
    org: &str,
    client: &FabricClient,
    other: &FabricClient,
) {
    let tips = (
        client.chain_tip().await.unwrap(),
        other.chain_tip().await.unwrap(),
    );
    let rogue = RogueServer::start(net, org);
    // The orgs can see it: their servers of planner no longer run the same build.
    let status = net.try_network_sh(&["status"]).expect("network.sh status");
    assert!(
        status.contains("chaincode planner: the orgs' servers run different builds"),
        "network.sh status does not show the swap: {status}"
    );

    // The rogue answers its own peer: the swap took.
    let read = read_forged_key(client).await;
    assert!(
        finds_nothing(&read),
        "the rogue planner of {org} is not the one its peer asks: {read:?}"
    );

    let forged = client
        .submit(PLANNER_CHAINCODE, probe::PUT, &[FORGED_KEY, "anything"])
        .await;
    match &forged {
        Err(CallError { kind: ErrorKind::Transient, text: m, .. }) => assert!(
            m.contains("the orgs' results differ") && m.contains("unknown function"),
            "the refusal does not say that the orgs' results differ: {m}"
        ),
        other => panic!("a write only {org}'s rogue server accepts was not refused as differing results: {other:?}"),
    }

    // Nothing committed: no new block on either peer, and the key absent from the org's ledger.
    tokio::time::sleep(Duration::from_secs(2)).await;
    assert_eq!(
        client.chain_tip().await.unwrap(),
        tips.0,
        "{org}'s peer committed a block"
    );
    assert_eq!(
        other.chain_tip().await.unwrap(),
        tips.1,
        "the other org's peer committed a block"
    );
    let read = read_forged_key(client).await;
    assert!(
        finds_nothing(&read),
        "the forged key is on {org}'s ledger: {read:?}"
    );
    rogue.restore(net, client).await;
    println!(
        "{org}'s rogue planner: its forged write refused, nothing committed; real server back"
    );
}

/// The clients of the two orgs whose peers endorse: the fleet's admin and user1.
async fn fleet_admin_and_user1(net: &LiveNetwork) -> (FabricClient, FabricClient) {
    (
        net.client("fleet", "admin").await,
        net.client("users", "user1").await,
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_rogue_chaincode_server_of_one_org_cannot_get_a_write_committed() {
    let _servers = exclusive().await;
    let net = LiveNetwork::get();
    let (fleet, users) = fleet_admin_and_user1(&net).await;
    forged_write_is_refused(&net, "fleet", &fleet, &users).await;
    forged_write_is_refused(&net, "users", &users, &fleet).await;
    // Both orgs' real planners answer alike again.
    assert_eq!(
        fleet
            .evaluate(PLANNER_CHAINCODE, planner::GET_CATALOG, &[])
            .await
            .unwrap(),
        users
            .evaluate(PLANNER_CHAINCODE, planner::GET_CATALOG, &[])
            .await
            .unwrap()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_orgs_server_down_refuses_writes_naming_its_peer_and_reads_go_on() {
    let _servers = exclusive().await;
    let net = LiveNetwork::get();
    let (fleet, user) = fleet_admin_and_user1(&net).await;
    net.network_sh(&["stop", "oracle.users"]);

    let read = fleet
        .evaluate(ORACLE_CHAINCODE, oracle::GET_REPUTATIONS, &[])
        .await;
    assert!(
        read.is_ok(),
        "a read through the fleet's peer failed with the users' server down: {read:?}"
    );
    let intent = "Photograph the casing while the users' oracle server is down";
    match user
        .submit(ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &[intent])
        .await
    {
        Err(CallError {
            kind: ErrorKind::Transient,
            text: m,
            ..
        }) => assert!(
            m.contains("(UsersMSP) could not run the chaincode (its org's chaincode server down"),
            "the error does not name the users' peer and server: {m}"
        ),
        other => panic!("an intent with the users' oracle server down: {other:?}"),
    }

    net.network_sh(&["start", "oracle.users"]);
    let id = within(
        Duration::from_secs(60),
        "the intent to commit after the restart",
        async {
            loop {
                match user
                    .submit(ORACLE_CHAINCODE, oracle::SUBMIT_INTENT, &[intent])
                    .await
                {
                    Ok(id) => break String::from_utf8(id).unwrap(),
                    Err(CallError {
                        kind: ErrorKind::Transient,
                        ..
                    }) => tokio::time::sleep(Duration::from_millis(500)).await,
                    Err(e) => panic!("the intent was refused after the restart: {e}"),
                }
            }
        },
    )
    .await;
    println!("with oracle.users down: reads answered, the intent refused naming peer0.users; committed as {id} after its restart");
}

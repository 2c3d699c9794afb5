//! The audit's attacks on the real peers (issue #23), played as the attacker would: proposals
//! built by hand from the official Gateway client's own, altered, signed with a member's key, and
//! sent through the Gateway and straight to each org's peer. Each was endorsed before its fix:
//! - a direct `planner.AssignPlan` whose invocation spec names `oracle` while its header (which
//!   the peer routes by) names `planner`, signed by oracle1: endorsed with `jobStatus: RUNNING`;
//! - `ExpireTask` stamped 14 minutes ahead (the peer's own window is 15) on a step assigned a
//!   second before, and the same by user1: endorsed, the robot taken out of service;
//! - `ExpireRequest` stamped 14 minutes ahead on a request just submitted.
//!
//! Now every one is refused by both orgs' peers with a message that says why, and the ledger
//! shows no job for the spoofed request and the step still assigned.
//!
//! And a member's attack on everyone's reads (issue #32): a robot completing its own step with a
//! result of 126 nested JSON arrays was accepted, and from then on `GetJob` of that request and
//! `ListJobs RUNNING` for everyone failed ("stored job is unreadable (recursion limit exceeded")
//! — the DApps' deadline watch reads that listing. Now both peers refuse the result with the
//! depth limit in the message, and the listing stays readable.
//!
//! And a flood (issue #32): one user's intents were limited only when the users' admin had set a
//! quota. Now every requester holds at most the quota of PENDING requests (50 by default; 3 in
//! the test, set and put back by the users' admin): the next is refused with the limit and how to
//! raise it, and another user's intent still goes through.

//!
//! And the roster (issue #32): the member orgs were compiled into the chaincode, and a config
//! update signed by a majority of admins (the fleet's and the oracle org's) could admit any org
//! as a vendor. Now the roster is on the ledger: an admission the fleet's and the oracle org's
//! admins approve waits for the users' admin, and the would-be vendor acts as no vendor. A
//! requester cancels its own running job (CancelJob); another user may not. (The foreign
//! instance and the removed vendor need a second vendor org: tests/live/tests/org_add.rs.)

use fabric_gateway::pb::common::{ChannelHeader, Header};
use fabric_gateway::pb::gateway::ProposedTransaction;
use fabric_gateway::pb::protos::{
    endorser_client::EndorserClient, ChaincodeInvocationSpec, ChaincodeProposalPayload, Proposal,
    SignedProposal,
};
use fabric_gateway::{Gateway, Signer};
use prost::Message;
use skillchain_api::planner::{Job, StepStatus};
use skillchain_api::roster::{
    RosterChange, RosterUpdate, RosterView, APPROVE_ROSTER_CHANGE, GET_ROSTER,
    PROPOSE_ROSTER_CHANGE, WITHDRAW_ROSTER_CHANGE,
};
use skillchain_api::Page;
use skillchain_api::{oracle, planner};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::FabricClient;
use skillchain_client::{CallError, ErrorKind};
use skillchain_live::pipeline::{submit, Pipeline};
use skillchain_live::{submit_plan, submit_settled, Call, LiveNetwork, CHANNEL};
use std::time::{Duration, Instant};

/// How a test alters a proposal the client built: its channel header and its invocation spec.
type Edit = fn(&mut ChannelHeader, &mut ChaincodeInvocationSpec);

/// Fourteen minutes: inside the peer's `peer.authentication.timewindow` of fifteen.
const AHEAD: i64 = 14 * 60;

/// A proposal built by the Gateway client as identity `org`/`name`, then altered by `edit`,
/// which gets its channel header and its invocation spec: the `ProposedTransaction` bytes, not
/// signed yet.
async fn forged(
    net: &LiveNetwork,
    (org, name): (&str, &str),
    (chaincode, function, args): Call<'_>,
    edit: impl FnOnce(&mut ChannelHeader, &mut ChaincodeInvocationSpec),
) -> (Gateway, Vec<u8>) {
    let gateway = net.connection(org, name).connect().await.unwrap();
    let proposal = gateway
        .get_network(CHANNEL)
        .get_contract(chaincode)
        .new_proposal(function)
        .with_arguments(args.iter().copied())
        .build()
        .unwrap();
    let mut proposed = ProposedTransaction::decode(proposal.bytes().as_slice()).unwrap();
    let signed = proposed.proposal.as_mut().unwrap();
    let mut inner = Proposal::decode(signed.proposal_bytes.as_slice()).unwrap();
    let mut header = Header::decode(inner.header.as_slice()).unwrap();
    let mut channel = ChannelHeader::decode(header.channel_header.as_slice()).unwrap();
    let mut payload = ChaincodeProposalPayload::decode(inner.payload.as_slice()).unwrap();
    let mut spec = ChaincodeInvocationSpec::decode(payload.input.as_slice()).unwrap();
    edit(&mut channel, &mut spec);
    header.channel_header = channel.encode_to_vec();
    payload.input = spec.encode_to_vec();
    inner.header = header.encode_to_vec();
    inner.payload = payload.encode_to_vec();
    signed.proposal_bytes = inner.encode_to_vec();
    signed.signature.clear();
    (gateway, proposed.encode_to_vec())
}

/// Endorses the forged proposal through the gateway that built it: the refusal's full text, or
/// a panic when it was endorsed.
async fn endorse_refused(gateway: &Gateway, proposed: &[u8], what: &str) -> String {
    let proposal = gateway.new_proposal_from_bytes(proposed).unwrap();
    match proposal.endorse().await {
        Ok(_) => panic!("{what}: ENDORSED through the gateway"),
        Err(e) => format!("{e:?}"),
    }
}

/// [`forged`] and [`endorse_refused`]: the refusal's full text of the proposal of `call` as
/// `who`, altered by `edit`.
async fn refused_forgery(
    net: &LiveNetwork,
    who: (&str, &str),
    call: Call<'_>,
    edit: Edit,
    what: &str,
) -> String {
    let (gateway, proposed) = forged(net, who, call, edit).await;
    endorse_refused(&gateway, &proposed, what).await
}

/// Sends the forged proposal, signed by `signer`, straight to the peer of each org's connection
/// file: each peer's answer (status, message).
async fn to_each_peer(
    net: &LiveNetwork,
    proposed: &[u8],
    signer: &dyn Signer,
) -> Vec<(String, i32, String)> {
    let proposal = ProposedTransaction::decode(proposed)
        .unwrap()
        .proposal
        .unwrap();
    let digest = fabric_gateway::hash::sha256(&proposal.proposal_bytes);
    let signed = SignedProposal {
        proposal_bytes: proposal.proposal_bytes,
        signature: signer.sign(&digest).unwrap(),
    };
    let mut answers = Vec::new();
    for (org, name) in [("fleet", "admin"), ("users", "user1")] {
        let connection = net.connection(org, name);
        let mut endorser = EndorserClient::new(connection.channel().await.unwrap());
        let response = endorser
            .process_proposal(signed.clone())
            .await
            .unwrap_or_else(|e| panic!("peer {}: {e}", connection.peer_endpoint))
            .into_inner()
            .response
            .unwrap_or_default();
        answers.push((
            connection.peer_endpoint.clone(),
            response.status,
            response.message,
        ));
    }
    answers
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_direct_assign_plan_dressed_as_the_oracles_call_is_refused_by_both_peers() {
    let net = LiveNetwork::get();
    let request_id = format!("spoofed-{}", std::process::id());
    let spoof = |_: &mut ChannelHeader, spec: &mut ChaincodeInvocationSpec| {
        let id = spec
            .chaincode_spec
            .as_mut()
            .unwrap()
            .chaincode_id
            .as_mut()
            .unwrap();
        assert_eq!(id.name, PLANNER_CHAINCODE);
        id.name = ORACLE_CHAINCODE.into();
    };
    let (gateway, proposed) = forged(
        &net,
        ("oracle", "oracle1"),
        (
            PLANNER_CHAINCODE,
            planner::ASSIGN_PLAN,
            &[&request_id, r#"{"plan":"Atlas:Navigate"}"#],
        ),
        spoof,
    )
    .await;
    let refusal = endorse_refused(&gateway, &proposed, "the spoofed AssignPlan").await;
    assert!(
        refusal.contains("only the oracle chaincode may assign a plan")
            && refusal.contains("this proposal targets planner"),
        "{refusal}"
    );
    let signer = net.connection("oracle", "oracle1").signer().unwrap();
    for (peer, status, message) in to_each_peer(&net, &proposed, &signer).await {
        assert_eq!(
            status, 500,
            "peer {peer} endorsed the spoofed AssignPlan: {message}"
        );
        assert!(
            message.contains("this proposal targets planner"),
            "peer {peer}: {message}"
        );
    }
    let user1 = net.client("users", "user1").await;
    let job = user1
        .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[&request_id])
        .await
        .unwrap_err();
    assert!(job.to_string().contains("has no job"), "{job}");
}

/// The network with the stand-ins' providers registered, user1's client, and the request id of
/// `intent`, which user1 submitted.
async fn submitted_by_user1(intent: &str) -> (LiveNetwork, FabricClient, String) {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let user1 = net.client("users", "user1").await;
    let id = submit(&user1, intent).await;
    (net, user1, id)
}

/// Plans request `id` with an honest report in which every provider answers `Atlas:Navigate`
/// (one step, 60 s deadline); the robot its step was assigned to.
async fn plan_one_step(net: &LiveNetwork, user1: &FabricClient, id: &str) -> String {
    let oracle1 = net.client("oracle", "oracle1").await;
    let plan = "Atlas:Navigate";
    let answers = [
        ("claude", plan),
        ("gemini", plan),
        ("gpt", plan),
        ("mistral", plan),
    ];
    let report = net.honest_report(id, &answers).await.to_string();
    submit_plan(&oracle1, id, &report)
        .await
        .unwrap_or_else(|e| panic!("the honest report for {id} was refused: {e:?}"));
    let started = Instant::now();
    loop {
        let step = &job(user1, id).await.steps[0];
        if step.status == StepStatus::Assigned {
            return step.robot_id.clone().unwrap();
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "step 0 of {id} never assigned: {step:?}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

async fn job(client: &FabricClient, id: &str) -> Job {
    let bytes = client
        .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[id])
        .await
        .unwrap();
    serde_json::from_slice(&bytes).unwrap()
}

fn stamped_ahead(channel: &mut ChannelHeader, _: &mut ChaincodeInvocationSpec) {
    channel.timestamp.as_mut().unwrap().seconds += AHEAD;
}

/// A proposal left as the client built it.
fn unaltered(_: &mut ChannelHeader, _: &mut ChaincodeInvocationSpec) {}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deadlines_cannot_be_brought_forward_by_a_clients_clock() {
    let (net, user1, id) = submitted_by_user1("Go to the loading dock (attack test)").await;
    // The request just submitted, expired by a stamp from the future.
    let refusal = refused_forgery(
        &net,
        ("users", "user1"),
        (ORACLE_CHAINCODE, oracle::EXPIRE_REQUEST, &[&id]),
        stamped_ahead,
        "ExpireRequest stamped 14 min ahead",
    )
    .await;
    assert!(
        refusal.contains("ahead of this peer's clock")
            && refusal.contains("at most 30 s are tolerated"),
        "{refusal}"
    );

    let robot = plan_one_step(&net, &user1, &id).await;
    let expire_task: Call = (PLANNER_CHAINCODE, planner::EXPIRE_TASK, &[&id, "0"]);
    let cases: [((&str, &str), Edit, &str, &str); 2] = [
        // The fleet's own robot, stamped ahead: refused for its clock.
        (
            ("fleet", "iris-1"),
            stamped_ahead,
            "ExpireTask stamped 14 min ahead",
            "ahead of this peer's clock",
        ),
        // A user, on time or not: refused for who it is.
        (
            ("users", "user1"),
            unaltered,
            "ExpireTask by user1",
            "may expire a step",
        ),
    ];
    for (who, edit, what, says) in cases {
        let refusal = refused_forgery(&net, who, expire_task, edit, what).await;
        assert!(refusal.contains(says), "{refusal}");
    }
    assert_eq!(
        job(&user1, &id).await.steps[0].status,
        StepStatus::Assigned,
        "the step is still its robot's"
    );

    // Leave the fleet as it was: the robot finishes its step.
    complete_step_0(&net.client("fleet", &robot).await, &robot, &id).await;
}

/// `robot` (its client `owner`) completes step 0 of `id`, freeing itself for the tests after.
async fn complete_step_0(owner: &FabricClient, robot: &str, id: &str) {
    submit_settled(
        owner,
        PLANNER_CHAINCODE,
        planner::COMPLETE_TASK,
        &[id, "0", "{}"],
    )
    .await
    .unwrap_or_else(|e| panic!("{robot} completes step 0 of {id}: {e:?}"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_deeply_nested_result_is_refused_and_the_job_list_stays_readable() {
    let (net, user1, id) =
        submitted_by_user1("Go to the loading dock (nested result attack)").await;
    let robot = plan_one_step(&net, &user1, &id).await;
    let owner = net.client("fleet", &robot).await;
    let nested = format!("{}{}", "[".repeat(126), "]".repeat(126));
    match submit_settled(
        &owner,
        PLANNER_CHAINCODE,
        planner::COMPLETE_TASK,
        &[&id, "0", &nested],
    )
    .await
    {
        Err(CallError {
            kind: ErrorKind::Refused,
            text: refusal,
            ..
        }) => assert!(
            refusal.contains(
                "resultJson nests arrays and objects 126 deep; at most 16 levels are accepted"
            ),
            "{refusal}"
        ),
        other => panic!("{robot}'s result of 126 nested arrays was not refused: {other:?}"),
    }
    let bytes = user1
        .evaluate(
            PLANNER_CHAINCODE,
            planner::LIST_JOBS,
            &["RUNNING", "100", ""],
        )
        .await
        .expect("ListJobs RUNNING answers after the attack");
    let running: Page<Job> = serde_json::from_slice(&bytes).expect("a page of jobs");
    assert!(running.unreadable.is_empty(), "{:?}", running.unreadable);
    assert_eq!(job(&user1, &id).await.steps[0].status, StepStatus::Assigned);
    complete_step_0(&owner, &robot, &id).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_users_flood_is_refused_at_the_quota_and_others_still_submit() {
    // The quota is a setting of the whole channel.
    let _setting = skillchain_live::exclusive().await;
    let net = LiveNetwork::get();
    let admin = net.client("users", "admin").await;
    net.network_sh(&[
        "enroll",
        "users",
        "flooder",
        "client",
        "skillchain.role=user",
    ]);
    let (flooder, other) = (
        net.client("users", "flooder").await,
        net.client("users", "user2").await,
    );
    submit_settled(
        &admin,
        ORACLE_CHAINCODE,
        oracle::SET_REQUEST_QUOTA,
        &["3", ""],
    )
    .await
    .unwrap();
    for i in 0..3 {
        submit(&flooder, &format!("Measure the plate, flood {i}")).await;
    }
    let refused = flooder
        .submit(
            ORACLE_CHAINCODE,
            oracle::SUBMIT_INTENT,
            &["Measure the plate, flood 3"],
        )
        .await;
    match &refused {
        Err(CallError {
            kind: ErrorKind::Refused,
            text: m,
            ..
        }) => assert!(
            m.contains("already has 3 requests waiting for a plan")
                && m.contains(oracle::SET_REQUEST_QUOTA),
            "the refusal does not name the limit and how to raise it: {m}"
        ),
        other => panic!("the 4th intent of a requester at the quota was not refused: {other:?}"),
    }
    submit(&other, "Measure the plate while guest floods").await;
    // Back to the default for the tests that follow.
    submit_settled(
        &admin,
        ORACLE_CHAINCODE,
        oracle::SET_REQUEST_QUOTA,
        &["", ""],
    )
    .await
    .unwrap();
    println!("flooder's 4th PENDING intent refused at the quota of 3; user2's went through");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_fleet_and_the_oracle_org_alone_admit_no_vendor() {
    // The roster is the whole channel's.
    let _setting = skillchain_live::exclusive().await;
    let net = LiveNetwork::get();
    let (fleet, oracle_admin) = (
        net.client("fleet", "admin").await,
        net.client("oracle", "admin").await,
    );
    let admit = serde_json::to_string(&RosterChange::Admit {
        msp: "Fleet3MSP".into(),
        vendor: true,
    })
    .unwrap();
    submit_settled(&fleet, PLANNER_CHAINCODE, PROPOSE_ROSTER_CHANGE, &[&admit])
        .await
        .unwrap();
    let bytes = submit_settled(
        &oracle_admin,
        PLANNER_CHAINCODE,
        APPROVE_ROSTER_CHANGE,
        &["Fleet3MSP"],
    )
    .await
    .unwrap();
    let update: RosterUpdate = serde_json::from_slice(&bytes).unwrap();
    assert!(update.roster.is_none(), "{update:?}");
    let needs = update.needs.unwrap_or_default();
    assert!(
        needs.ends_with("UsersMSP among them; not yet approved by UsersMSP"),
        "{needs}"
    );
    let bytes = fleet
        .evaluate(PLANNER_CHAINCODE, GET_ROSTER, &[])
        .await
        .unwrap();
    let roster: RosterView = serde_json::from_slice(&bytes).unwrap();
    assert!(
        roster.members.iter().all(|m| m.msp != "Fleet3MSP"),
        "{roster:?}"
    );
    submit_settled(
        &fleet,
        PLANNER_CHAINCODE,
        WITHDRAW_ROSTER_CHANGE,
        &["Fleet3MSP"],
    )
    .await
    .unwrap();
    println!("admit Fleet3MSP approved by FleetMSP and OracleMSP: waits for UsersMSP ({needs})");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_requester_cancels_its_own_running_job_and_no_one_else_may() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let (user1, user2) = (
        net.client("users", "user1").await,
        net.client("users", "user2").await,
    );
    let id = submit(&user1, "Go to the loading dock (cancel)").await;
    let robot = plan_one_step(&net, &user1, &id).await;
    match submit_settled(
        &user2,
        PLANNER_CHAINCODE,
        planner::CANCEL_JOB,
        &[&id, "not mine"],
    )
    .await
    {
        Err(CallError {
            kind: ErrorKind::Refused,
            text: m,
            ..
        }) => {
            assert!(m.contains("only its requester user1@UsersMSP"), "{m}")
        }
        other => panic!("user2 cancelled user1's job: {other:?}"),
    }
    submit_settled(
        &user1,
        PLANNER_CHAINCODE,
        planner::CANCEL_JOB,
        &[&id, "changed my mind"],
    )
    .await
    .unwrap();
    let cancelled = job(&user1, &id).await;
    assert_eq!(
        cancelled.fail_reason.as_deref(),
        Some("cancelled by user1@UsersMSP: changed my mind")
    );
    let freed: serde_json::Value = serde_json::from_slice(
        &user1
            .evaluate(PLANNER_CHAINCODE, planner::GET_ROBOT, &[&robot])
            .await
            .unwrap(),
    )
    .unwrap();
    assert!(
        freed["current"].is_null() || freed["current"]["requestId"] != id.as_str(),
        "{freed}"
    );
}

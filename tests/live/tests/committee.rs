//! Committee mode on the real network: four oracle daemons (oracle1 … oracle4), each the node of
//! one provider, plan SkillChain-RTD's intents from their own signed answers while one of them
//! at a time is killed with SIGKILL at random moments; then every attack on the commit–reveal
//! protocol, made at the Gateway by the nodes' own identities, with what the ledger kept.
//!
//! And a commitment endorsed early, held while the others commit and reveal, and submitted
//! after them (issue #37 item 8): VALID before, now invalidated by the peers.
//!
//! The oracle mode is the channel's: each test holds `exclusive()` and sets the report mode back
//! at the end.

use fabric_gateway::pb::protos::TxValidationCode;
use serde_json::Value;
use skillchain_api::committee::{commitment_of, RequestCommittee};
use skillchain_api::oracle;
use skillchain_api::time::Timestamp;
use skillchain_api::ORACLE_CHAINCODE;
use skillchain_client::{CallError, ErrorKind, FabricClient};
use skillchain_live::pipeline::{
    finished_job, json, reputations, request, submit, tasks, Pipeline, Setup, PROVIDERS,
};
use skillchain_live::{committee_change, exclusive, submit_settled, LiveNetwork, CHANNEL};
use std::time::{Duration, Instant, SystemTime};
use tokio::sync::MutexGuard;

const ORACLES: [&str; 4] = ["oracle1", "oracle2", "oracle3", "oracle4"];
const LIMIT: Duration = Duration::from_secs(240);
/// Seconds to commit and to reveal in this test's committee: room for a node killed in a phase
/// to restart and act, on a machine shared with builds.
const PHASE_SECONDS: &str = "20";
/// The plan the honest nodes answer in the rounds the tests play by hand.
const TRUTH: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint";
/// The other answer of those rounds.
const OTHER: &str = "Iris:Photograph";

/// Submits and expects the chaincode's refusal containing `expected`; returns its text.
async fn refused(client: &FabricClient, function: &str, args: &[&str], expected: &str) -> String {
    match submit_settled(client, ORACLE_CHAINCODE, function, args).await {
        Err(CallError {
            kind: ErrorKind::Refused,
            text,
            ..
        }) => {
            assert!(
                text.contains(expected),
                "{function}: expected {expected:?} in {text}"
            );
            text
        }
        other => panic!("{function} {args:?}: expected a refusal, got {other:?}"),
    }
}

/// A small xorshift, seeded from the clock and printed, for the moments of the kills.
struct Moments(u64);

impl Moments {
    fn next_millis(&mut self, below: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % below
    }
}

/// The four providers on oracle1 … oracle4 and committee mode with [`PHASE_SECONDS`] phases,
/// each proposed by the oracle org's admin and approved by the users' admin.
async fn committee_mode(net: &LiveNetwork) {
    for ((provider, model, _), oracle) in PROVIDERS.iter().zip(ORACLES) {
        committee_change(net, oracle::REGISTER_ORACLE, &[oracle, provider, model])
            .await
            .unwrap();
    }
    let mode = ["committee", "", PHASE_SECONDS, PHASE_SECONDS];
    committee_change(net, oracle::SET_ORACLE_MODE, &mode)
        .await
        .unwrap();
}

/// The channel's settings held for this test ([`exclusive`]), the network put in
/// [`committee_mode`], and user1's client.
async fn in_committee_mode() -> (MutexGuard<'static, ()>, LiveNetwork, FabricClient) {
    let settings = exclusive().await;
    let net = LiveNetwork::get();
    committee_mode(&net).await;
    let user = net.client("users", "user1").await;
    (settings, net, user)
}

async fn report_mode(net: &LiveNetwork) {
    committee_change(net, oracle::SET_ORACLE_MODE, &["report", "", "", ""])
        .await
        .unwrap();
}

/// One request's round as the tests play it: each node's salt and commitment.
struct Round {
    id: String,
    /// Each node's salt is this, then the node's number: hex, as RevealAnswer requires.
    salt_prefix: &'static str,
}

impl Round {
    fn salt(&self, n: usize) -> String {
        format!("{}{n:04x}", self.salt_prefix)
    }

    /// The commitment of node `n` (of [`ORACLES`]) to `raw`.
    fn commitment(&self, n: usize, raw: &str) -> String {
        commitment_of(&self.id, ORACLES[n], &self.salt(n), raw)
    }

    /// `node`'s CommitAnswer of `commitment` to this request, refused with `expected`.
    async fn refused_commit(&self, node: &FabricClient, commitment: &str, expected: &str) {
        let args = [self.id.as_str(), commitment];
        refused(node, oracle::COMMIT_ANSWER, &args, expected).await;
    }

    /// `node`'s RevealAnswer of `raw` with node `n`'s salt, refused with `expected`.
    async fn refused_reveal(&self, node: &FabricClient, (raw, n): (&str, usize), expected: &str) {
        let args = [self.id.as_str(), raw, &self.salt(n)];
        refused(node, oracle::REVEAL_ANSWER, &args, expected).await;
    }
}

/// `node`'s FinalizePlan of request `id`, refused with `expected`.
async fn refused_finalize(node: &FabricClient, id: &str, expected: &str) {
    refused(node, oracle::FINALIZE_PLAN, &[id], expected).await;
}

/// `node` submits `function(args)` to the oracle chaincode, which takes it.
async fn accepted(node: &FabricClient, function: &str, args: &[&str]) {
    submit_settled(node, ORACLE_CHAINCODE, function, args)
        .await
        .unwrap();
}

/// `node` commits `commitment` to request `id`.
async fn commit_answer(node: &FabricClient, id: &str, commitment: &str) {
    accepted(node, oracle::COMMIT_ANSWER, &[id, commitment]).await;
}

/// `node` reveals `raw` with `salt` for request `id`.
async fn reveal_answer(node: &FabricClient, id: &str, raw: &str, salt: &str) {
    accepted(node, oracle::REVEAL_ANSWER, &[id, raw, salt]).await;
}

/// The detail the round's report gives mistral's answer.
fn mistral_detail(done: &Value) -> Value {
    done["report"]["submitted"]["answers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["provider"] == "mistral")
        .unwrap()["detail"]
        .clone()
}

#[tokio::test]
async fn a_committee_of_four_plans_from_its_own_answers_and_every_attack_fails() {
    // Committee mode is the channel's, until the report mode is set back at the end.
    let (_settings, net, user) = in_committee_mode().await;
    let committee = json(
        &user
            .evaluate(ORACLE_CHAINCODE, oracle::GET_COMMITTEE, &[])
            .await
            .unwrap(),
    );
    assert_eq!(committee["effectiveQuorum"], 3, "{committee}");

    // The pipeline: every daemon has the four stand-ins configured, and asks only its own.
    let setup = Setup {
        oracles: ORACLES.to_vec(),
        ..Setup::default()
    };
    let mut pipeline = Pipeline::start_with(&net, setup).await;
    // Twelve intents, not the thirty: every FinalizePlan writes every reputation, so rounds
    // finalize one per block, and thirty at once with kills outlast the phases on a busy machine.
    let work = tasks(12);
    let mut ids = Vec::new();
    for (intent, _) in &work {
        ids.push(submit(&user, intent).await);
    }
    let seed = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
        | 1;
    eprintln!("kill moments seeded with {seed}");
    let mut moments = Moments(seed);
    let started = Instant::now();
    let mut kills = 0;
    loop {
        let (mut planned, mut pending) = (0, 0);
        for id in &ids {
            match request(&user, id).await["status"].as_str() {
                Some("PLANNED") => planned += 1,
                Some("PENDING") => pending += 1,
                _ => {}
            }
        }
        if pending == 0 || started.elapsed() > LIMIT {
            break;
        }
        if kills < 6 {
            tokio::time::sleep(Duration::from_millis(500 + moments.next_millis(2500))).await;
            let victim = moments.next_millis(4) as usize;
            eprintln!(
                "kill -9 {} ({planned} of {} planned)",
                ORACLES[victim],
                ids.len()
            );
            pipeline.restart_daemon(victim);
            kills += 1;
        } else {
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
    }
    for (id, (intent, truth)) in ids.iter().zip(&work) {
        let r = request(&user, id).await;
        assert_eq!(
            r["status"],
            "PLANNED",
            "{intent}: {r}\n{}",
            pipeline.daemon_lines(id)
        );
        let job = finished_job(&user, id, LIMIT, &pipeline.logs()).await;
        assert_eq!(job["plan"], truth.as_str(), "{intent}");
        assert!(
            r["reveals"].as_array().unwrap().len() >= 3,
            "planned with the quorum of reveals: {r}"
        );
        let by = r["report"]["submittedBy"].as_str().unwrap();
        assert!(ORACLES.iter().any(|o| by.starts_with(o)), "{by}");
    }
    let reputations = reputations(&user).await;
    let value = |p: &str| reputations[p];
    assert!(value("mistral") < value("gpt"), "{reputations:?}");
    pipeline.stop();

    attacks(&net, &user).await;
    report_mode(&net).await;
}

/// Issue #37 item 8, as it was found: oracle4 endorses two commitments two seconds after the
/// intent and holds them while oracle1–3 commit and, past the commit deadline, reveal; then
/// submits them. Each was VALID (it read only the request and its own commit key) and moved the
/// reveal deadline; now each reads the key every reveal writes, and the peers invalidate it.
#[tokio::test]
async fn a_commitment_endorsed_before_the_reveals_and_submitted_after_them_is_not_valid() {
    let (_settings, net, user) = in_committee_mode().await;
    let nodes = [
        net.client("oracle", ORACLES[0]).await,
        net.client("oracle", ORACLES[1]).await,
        net.client("oracle", ORACLES[2]).await,
    ];
    let round = Round {
        id: submit(&user, "Paint the chassis red (held commitment)").await,
        salt_prefix: "be1d5a17",
    };
    let id = round.id.as_str();
    let submitted = Instant::now();

    tokio::time::sleep(Duration::from_secs(2)).await;
    let oracle4 = net
        .connection("oracle", ORACLES[3])
        .connect()
        .await
        .unwrap();
    let contract = oracle4.get_network(CHANNEL).get_contract(ORACLE_CHAINCODE);
    let mut held = Vec::new();
    for raw in [TRUTH, OTHER] {
        let commitment = round.commitment(3, raw);
        let endorsed = contract
            .new_proposal(oracle::COMMIT_ANSWER)
            .with_arguments([id, commitment.as_str()])
            .build()
            .unwrap()
            .endorse()
            .await
            .unwrap_or_else(|e| panic!("oracle4's CommitAnswer inside the window: {e:?}"));
        held.push(endorsed);
    }

    for (n, node) in nodes.iter().enumerate() {
        commit_answer(node, id, &round.commitment(n, TRUTH)).await;
    }
    // oracle4 never committed on the ledger: the reveals wait for the commit deadline.
    let phase = Duration::from_secs(PHASE_SECONDS.parse().unwrap());
    tokio::time::sleep_until(tokio::time::Instant::from_std(
        submitted + phase + Duration::from_secs(2),
    ))
    .await;
    for (n, node) in nodes.iter().enumerate() {
        reveal_answer(node, id, TRUTH, &round.salt(n)).await;
    }

    for endorsed in held {
        let tx_id = endorsed.transaction_id().to_string();
        let status = endorsed
            .submit()
            .await
            .unwrap_or_else(|e| panic!("the orderer takes the held CommitAnswer {tx_id}: {e:?}"))
            .status()
            .await
            .unwrap();
        assert!(
            !status.successful,
            "the CommitAnswer {tx_id} endorsed before the reveals and submitted after them was VALID"
        );
        assert_eq!(status.code, TxValidationCode::MvccReadConflict, "{tx_id}");
    }
    let kept = request(&user, id).await;
    assert_eq!(kept["commitments"].as_array().unwrap().len(), 3, "{kept}");
    assert_eq!(kept["reveals"].as_array().unwrap().len(), 3, "{kept}");
    let oracle4 = net.client("oracle", ORACLES[3]).await;
    round
        .refused_commit(
            &oracle4,
            &round.commitment(3, OTHER),
            "the reveals of request",
        )
        .await;
    round
        .refused_reveal(&oracle4, (OTHER, 3), "node oracle4 did not commit")
        .await;
    // Every commitment on the ledger is revealed: the round is decided now, on those three.
    accepted(&nodes[0], oracle::FINALIZE_PLAN, &[id]).await;
    let done = request(&user, id).await;
    assert_eq!(done["status"], "PLANNED", "{done}");
    assert_eq!(done["plan"], TRUTH);
    assert_eq!(
        mistral_detail(&done),
        "no commitment by the commit deadline",
        "{done}"
    );
    report_mode(&net).await;
}

/// The nodes' own identities at the Gateway, no daemon running: each attack refused with its
/// message and the ledger unchanged, or the attacker penalized.
async fn attacks(net: &LiveNetwork, user: &FabricClient) {
    let mut nodes = Vec::new();
    for oracle in ORACLES {
        nodes.push(net.client("oracle", oracle).await);
    }
    net.network_sh(&[
        "enroll",
        "oracle",
        "oracle9",
        "client",
        "skillchain.role=oracle",
    ]);
    let outsider = net.client("oracle", "oracle9").await;
    let round = Round {
        id: submit(user, "Paint the chassis red").await,
        salt_prefix: "11fe5a17",
    };
    attacks_in_the_commit_phase(&nodes, &outsider, user, &round).await;
    let kept = attacks_in_the_reveal_phase(&nodes, user, &round).await;
    two_nodes_finalize_at_once(&nodes, user, &round.id, &kept).await;
}

/// oracle1 reveals too early and commits twice, an outsider commits, and oracle4 copies oracle1's
/// public commitment; oracle2 and oracle3 commit [`TRUTH`].
async fn attacks_in_the_commit_phase(
    nodes: &[FabricClient],
    outsider: &FabricClient,
    user: &FabricClient,
    round: &Round,
) {
    let id = round.id.as_str();
    commit_answer(&nodes[0], id, &round.commitment(0, TRUTH)).await;
    round
        .refused_reveal(&nodes[0], (TRUTH, 0), "the commit phase of request")
        .await;
    round
        .refused_commit(
            &nodes[0],
            &round.commitment(0, OTHER),
            "node oracle1 already committed",
        )
        .await;
    round
        .refused_commit(
            outsider,
            &commitment_of(id, "oracle2", &round.salt(1), TRUTH),
            "oracle identity oracle9@OracleMSP is not a node of request",
        )
        .await;
    // Commitments are public: oracle4 copies oracle1's.
    let copied = request(user, id).await["commitments"][0]["commitment"]
        .as_str()
        .unwrap()
        .to_string();
    commit_answer(&nodes[3], id, &copied).await;
    for n in [1, 2] {
        commit_answer(&nodes[n], id, &round.commitment(n, TRUTH)).await;
    }
}

/// The copier and a node revealing another answer than its commitment's are refused, and so is
/// a second reveal and a finalize before the deadline; returns the request as it is then.
async fn attacks_in_the_reveal_phase(
    nodes: &[FabricClient],
    user: &FabricClient,
    round: &Round,
) -> Value {
    let id = round.id.as_str();
    reveal_answer(&nodes[0], id, TRUTH, &round.salt(0)).await;
    // The copier cannot reveal what it copied: the commitment names oracle1.
    round
        .refused_reveal(
            &nodes[3],
            (TRUTH, 0),
            "do not match node oracle4's commitment",
        )
        .await;
    round
        .refused_reveal(
            &nodes[1],
            (OTHER, 1),
            "do not match node oracle2's commitment",
        )
        .await;
    for n in [1, 2] {
        reveal_answer(&nodes[n], id, TRUTH, &round.salt(n)).await;
    }
    round
        .refused_reveal(&nodes[2], (TRUTH, 2), "node oracle3 already revealed")
        .await;
    let kept = request(user, id).await;
    assert_eq!(kept["status"], "PENDING");
    assert_eq!(kept["commitments"].as_array().unwrap().len(), 4);
    assert_eq!(
        kept["reveals"].as_array().unwrap().len(),
        3,
        "the refusals wrote nothing"
    );
    refused_finalize(&nodes[0], id, "is still in its reveal phase").await;
    kept
}

/// Past the reveal deadline (fixed at submission: the commit deadline and one phase after it),
/// two nodes finalize at once: one plan, the other harmlessly done.
async fn two_nodes_finalize_at_once(
    nodes: &[FabricClient],
    user: &FabricClient,
    id: &str,
    kept: &Value,
) {
    let committee: RequestCommittee = serde_json::from_value(kept["committee"].clone()).unwrap();
    let now = Timestamp::from_system_time(std::time::SystemTime::now());
    let wait = now.duration_until(committee.reveal_deadline()) + Duration::from_secs(2);
    tokio::time::sleep(wait).await;
    let args = [id];
    let (a, b) = tokio::join!(
        submit_settled(&nodes[0], ORACLE_CHAINCODE, oracle::FINALIZE_PLAN, &args),
        submit_settled(&nodes[1], ORACLE_CHAINCODE, oracle::FINALIZE_PLAN, &args),
    );
    let outcomes = [&a, &b];
    assert_eq!(
        outcomes.iter().filter(|o| o.is_ok()).count(),
        1,
        "{a:?} {b:?}"
    );
    for o in outcomes.iter().filter(|o| o.is_err()) {
        match o {
            Err(CallError {
                kind: ErrorKind::Refused,
                text,
                ..
            }) => assert!(text.contains("already PLANNED"), "{text}"),
            other => panic!("the second finalize: {other:?}"),
        }
    }
    refused_finalize(&nodes[2], id, "is already PLANNED").await;
    let done = request(user, id).await;
    assert_eq!(done["plan"], TRUTH);
    assert_eq!(
        mistral_detail(&done),
        "committed an answer and did not reveal it",
        "{done}"
    );
}

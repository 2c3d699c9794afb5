//! Committee mode's order of commitments and reveals over the in-memory channel, which holds an
//! endorsement and commits it later as Fabric does (MVCC): a commitment endorsed before the first
//! reveal and ordered after it is invalid, one made after a reveal is refused, a late one moves
//! no deadline, and every function derives the phases alike.

mod common;

use common::committee::*;
use common::*;
use proptest::prelude::*;
use skillchain_api::committee::commitment_of;
use skillchain_chaincode::ledger::composite_key;
use skillchain_chaincode::memory::{Endorsed, Validation};
use std::collections::BTreeSet;

/// Issue #37 item 8, found live: oracle4 endorsed a CommitAnswer two seconds after the intent,
/// held it, and submitted it once oracle1–3 had revealed: VALID, since it read only the request
/// and its own commit key. Now every commitment reads the key every reveal writes, so the peers
/// invalidate it; one endorsed after a reveal is refused.
#[tokio::test]
async fn a_commitment_endorsed_before_a_reveal_and_ordered_after_it_is_invalidated() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    n.net.advance(2);
    // Two commitments endorsed, to submit whichever the others' reveals make the better one.
    let held = [
        n.endorse_commit(&id, 4, TRUTH).await,
        n.endorse_commit(&id, 4, ADVERSARY).await,
    ];
    let reads = held[0].keys_read().to_vec();
    let marker = format!("oracle/revealsBegun~{id}");
    assert_eq!(
        reads,
        [
            format!("oracle/request~{id}"),
            format!("oracle/commit~{id}~mistral"),
            marker.clone()
        ],
        "a commitment reads no other node's commitment, so commitments never collide"
    );
    n.commit_each(&id, 1..=3, TRUTH).await;
    n.net.advance(30);
    n.reveal(&id, 1, TRUTH).await;
    n.reveal(&id, 2, TRUTH).await;
    n.reveal(&id, 3, TRUTH).await;

    for endorsed in held {
        let before = n.net.snapshot();
        let late = n.net.commit(endorsed);
        assert_eq!(
            late.validation,
            Validation::MvccReadConflict(marker.clone())
        );
        assert!(
            late.error().starts_with("MVCC_READ_CONFLICT"),
            "{}",
            late.error()
        );
        assert!(late.event.is_none());
        assert_eq!(
            n.net.snapshot(),
            before,
            "an invalid transaction writes nothing"
        );
    }
    // Endorsed now, after the reveals: refused for them, before the commit deadline is even
    // looked at (a peer whose clock stepped back would not refuse for that).
    n.commit_refused(
        &id,
        4,
        &commitment(&id, 4, ADVERSARY),
        "the reveals of request",
    )
    .await;
    n.reveal_refused(&id, 4, ADVERSARY, &salt(4), "node oracle4 did not commit")
        .await;
    // The three reveals are all of the commitments: the round is decided on them.
    n.finalize(&id, 1).await;
    let request = n.request(&id).await;
    assert_eq!(request["plan"], TRUTH);
    assert_eq!(request["commitments"].as_array().unwrap().len(), 3);
    let mistral = submitted_answer(&request, "mistral");
    assert_eq!(mistral["detail"], "no commitment by the commit deadline");
}

/// A peer whose clock stepped back would take a commitment again after the deadline; the
/// reveals on the ledger still refuse it.
#[tokio::test]
async fn a_commitment_after_a_reveal_is_refused_even_by_a_clock_that_stepped_back() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    n.commit_each(&id, 1..=3, TRUTH).await;
    let submitted = n.net.now();
    n.net.advance(31);
    n.reveal(&id, 1, TRUTH).await;
    n.net.set_time(submitted.plus_seconds(10));
    n.commit_refused(
        &id,
        4,
        &commitment(&id, 4, ADVERSARY),
        "the reveals of request",
    )
    .await;
}

/// Reads kept minimal: commitments endorsed on the same state all commit, and so do reveals
/// (each writes the reveals-begun key without reading it); a reveal judged on fewer
/// commitments than are on the ledger when it is ordered is a phantom read.
#[tokio::test]
async fn commitments_of_one_block_never_collide_nor_do_reveals() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    let mut commits = Vec::new();
    for node_number in 1..=3 {
        commits.push(n.endorse_commit(&id, node_number, TRUTH).await);
    }
    let late = n.endorse_commit(&id, 4, ADVERSARY).await;
    for endorsed in commits {
        assert_eq!(n.net.commit(endorsed).validation, Validation::Valid);
    }
    n.net.advance(31);
    // Reveals judged on three commitments; then the fourth, endorsed in time, is ordered
    // before them (no reveal was on the ledger yet, so it counts).
    let mut reveals = Vec::new();
    for node_number in 1..=3 {
        let endorsed = n
            .net
            .endorse(
                "oracle",
                &node(node_number),
                "RevealAnswer",
                &[&id, TRUTH, &salt(node_number)],
            )
            .await;
        assert!(endorsed.result().is_ok(), "{:?}", endorsed.result());
        assert!(endorsed
            .keys_written()
            .contains(&format!("oracle/revealsBegun~{id}")));
        reveals.push(endorsed);
    }
    assert_eq!(n.net.commit(late).validation, Validation::Valid);
    for endorsed in reveals {
        assert_eq!(
            n.net.commit(endorsed).validation,
            Validation::PhantomReadConflict(format!("oracle/commit~{id}"))
        );
    }
    // Judged again on the four, they all commit, in one block.
    let mut reveals = Vec::new();
    for (node_number, raw) in [(1, TRUTH), (2, TRUTH), (3, TRUTH), (4, ADVERSARY)] {
        reveals.push(
            n.net
                .endorse(
                    "oracle",
                    &node(node_number),
                    "RevealAnswer",
                    &[&id, raw, &salt(node_number)],
                )
                .await,
        );
    }
    for endorsed in reveals {
        let r = n.net.commit(endorsed);
        assert_eq!(r.validation, Validation::Valid, "{:?}", r.result);
    }
    assert_eq!(n.request(&id).await["reveals"].as_array().unwrap().len(), 4);
    n.finalize(&id, 2).await;
}

/// Endorses `function` as node `n` and drops it: what the contract would say now, changing
/// nothing.
async fn probe(net: &Net, n: usize, function: &str, args: &[&str]) -> Result<(), String> {
    let endorsed = net.net.endorse("oracle", &node(n), function, args).await;
    endorsed
        .result()
        .as_ref()
        .map(|_| ())
        .map_err(String::clone)
}

/// A commitment endorsed in time and ordered after the commit deadline (before any reveal)
/// counts, and moves no deadline: the reveal deadline was counted from its early stamp, so the
/// phase closed at once and RevealAnswer refused the nodes with "only 0 of the 4 committed
/// nodes revealed by the reveal deadline" while FinalizePlan planned from reveals. Now the
/// deadline is the submission's, and at each side of it every function says the same.
#[tokio::test]
async fn a_late_commitment_moves_no_deadline_and_every_function_agrees_on_which_reveals_count() {
    let n = committee("").await;
    let id = n.intent("paint the part").await;
    let request = n.request(&id).await;
    assert_eq!(request["committee"]["commitDeadline"], COMMIT_DEADLINE);
    n.commit_each(&id, 1..=3, TRUTH).await;
    n.net.advance(1);
    let held = n.endorse_commit(&id, 4, TRUTH).await;
    n.net.advance(30);
    assert_eq!(n.net.commit(held).validation, Validation::Valid);
    n.net.advance(14);
    n.reveal_each(&id, 1..=3, TRUTH).await;
    let begun = n
        .net
        .get("oracle", &composite_key("revealsBegun", &[&id]))
        .unwrap();
    let begun: serde_json::Value = serde_json::from_slice(&begun).unwrap();
    assert_eq!(begun["revealDeadline"], REVEAL_DEADLINE);
    assert_eq!(begun["committed"].as_array().unwrap().len(), 4);

    // At the reveal deadline: node 4 may still reveal, so nobody may finalize.
    n.net.advance(15);
    assert_eq!(n.net.now().to_string(), REVEAL_DEADLINE);
    let finalize = probe(&n, 2, "FinalizePlan", &[&id]).await.unwrap_err();
    assert!(
        finalize.contains(&format!("still in its reveal phase (3 of 4 committed nodes revealed, deadline {REVEAL_DEADLINE})")),
        "{finalize}"
    );
    probe(&n, 4, "RevealAnswer", &[&id, TRUTH, &salt(4)])
        .await
        .unwrap();
    // A second later: the reveal is late by the same deadline, and FinalizePlan plans.
    n.net.advance(1);
    let refusal = n
        .reveal_refused(
            &id,
            4,
            TRUTH,
            &salt(4),
            &format!("the reveal phase of request {id} ended at {REVEAL_DEADLINE}"),
        )
        .await;
    assert!(!refusal.contains("only 0 of"), "{refusal}");
    n.finalize(&id, 2).await;
    let request = n.request(&id).await;
    assert_eq!(request["status"], "PLANNED");
    let revealed: Vec<&str> = request["report"]["submitted"]["answers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|a| a["rawAnswer"].is_string())
        .map(|a| a["provider"].as_str().unwrap())
        .collect();
    assert_eq!(revealed, ["claude", "gemini", "gpt"]);
}

/// One node's part in a generated round: when it endorses its commitment (seconds after the
/// intent) and how long it holds it before submitting, and when it reveals.
#[derive(Debug, Clone)]
struct NodeSchedule {
    commit: Option<(u64, u64)>,
    reveal: Option<u64>,
}

fn node_schedule() -> impl Strategy<Value = NodeSchedule> {
    (
        proptest::option::weighted(0.9, (0u64..34, 0u64..40)),
        proptest::option::weighted(0.9, 0u64..70),
    )
        .prop_map(|(commit, reveal)| NodeSchedule { commit, reveal })
}

/// The last second a generated round runs to, past the reveal deadline (60 s).
const ROUND_END: u64 = 70;

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

/// Plays `schedules` second by second, checking at each one that no commitment is ordered
/// after a reveal and that RevealAnswer and FinalizePlan agree on whether reveals are still in
/// time; then finalizes and checks the plan was scored on exactly the reveals taken.
async fn play(schedules: &[NodeSchedule]) {
    let mut round = Played::new().await;
    for second in 0..=ROUND_END {
        if second > 0 {
            round.n.net.advance(1);
        }
        round.endorse_commitments(schedules, second).await;
        round.commit_due(second);
        round.reveal(schedules, second).await;
        round.check_that_phases_agree(second).await;
    }
    round.finalize().await;
}

/// One round as [`play`] plays it: the commitments endorsed and held, and who committed and
/// revealed so far.
struct Played {
    n: Net,
    id: String,
    held: Vec<(usize, u64, Endorsed)>,
    committed: BTreeSet<usize>,
    revealed: BTreeSet<usize>,
}

/// What node `node_number` answers: the adversary (node 4) another plan.
fn raw(node_number: usize) -> &'static str {
    if node_number == 4 {
        ADVERSARY
    } else {
        TRUTH
    }
}

impl Played {
    async fn new() -> Played {
        let n = committee("").await;
        let id = n.intent("paint the part").await;
        Played {
            n,
            id,
            held: Vec::new(),
            committed: BTreeSet::new(),
            revealed: BTreeSet::new(),
        }
    }

    /// Each node whose schedule commits at `second` endorses its commitment, to be committed
    /// its hold later; refused only once the commit phase is over.
    async fn endorse_commitments(&mut self, schedules: &[NodeSchedule], second: u64) {
        for (i, schedule) in schedules.iter().enumerate() {
            let node_number = i + 1;
            let Some((at, hold)) = schedule.commit.filter(|(at, _)| *at == second) else {
                continue;
            };
            let oracle_id = format!("oracle{node_number}");
            let c = commitment_of(&self.id, &oracle_id, &salt(node_number), raw(node_number));
            let endorsed = self
                .n
                .net
                .endorse(
                    "oracle",
                    &node(node_number),
                    "CommitAnswer",
                    &[&self.id, &c],
                )
                .await;
            if let Err(refusal) = endorsed.result() {
                // Past its phase, or after a reveal (which fixes the commitments whatever the
                // clock says): either way the commitment could be chosen after seeing others.
                let late = refusal.contains("the commit phase of request")
                    || refusal.contains("have begun, so its commitments are fixed");
                assert!(late, "{refusal}");
            } else {
                assert!(
                    self.revealed.is_empty(),
                    "a commitment endorsed after a reveal"
                );
                self.held.push((node_number, at + hold, endorsed));
            }
        }
    }

    /// The held commitments due at `second` are committed: valid before any reveal, invalid
    /// (the reveals' marker read) after one.
    fn commit_due(&mut self, second: u64) {
        let (due, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.held)
            .into_iter()
            .partition(|(_, at, _)| *at == second);
        self.held = later;
        for (node_number, _, endorsed) in due {
            let r = self.n.net.commit(endorsed);
            if self.revealed.is_empty() {
                assert_eq!(r.validation, Validation::Valid, "{:?}", r.result);
                self.committed.insert(node_number);
            } else {
                assert_eq!(
                    r.validation,
                    Validation::MvccReadConflict(format!("oracle/revealsBegun~{}", self.id))
                );
            }
        }
    }

    async fn reveal(&mut self, schedules: &[NodeSchedule], second: u64) {
        for (i, schedule) in schedules.iter().enumerate() {
            let node_number = i + 1;
            if schedule.reveal == Some(second) {
                let args = [self.id.as_str(), raw(node_number), &salt(node_number)];
                let r = self
                    .n
                    .submit("oracle", &node(node_number), "RevealAnswer", &args)
                    .await;
                if r.result.is_ok() {
                    self.revealed.insert(node_number);
                }
            }
        }
    }

    /// What FinalizePlan and each committed node's RevealAnswer would say now (nothing
    /// committed) agree: FinalizePlan waits for reveals exactly while RevealAnswer takes them.
    async fn check_that_phases_agree(&self, second: u64) {
        let (n, id) = (&self.n, self.id.as_str());
        let finalize = probe(n, 1, "FinalizePlan", &[id]).await;
        for &node_number in self.committed.difference(&self.revealed) {
            let args = [id, raw(node_number), &salt(node_number)];
            let reveal = probe(n, node_number, "RevealAnswer", &args).await;
            match &finalize {
                Err(f) if f.contains("still in its reveal phase") => {
                    assert!(reveal.is_ok(), "at {second} s FinalizePlan waits for reveals ({f}) and RevealAnswer refuses: {reveal:?}")
                }
                Err(f) => {
                    assert!(f.contains("still in its commit phase"), "{f}");
                    let refusal = reveal.as_ref().unwrap_err();
                    assert!(
                        refusal.contains("the commit phase of request"),
                        "{reveal:?}"
                    );
                }
                Ok(()) => {
                    let refusal = reveal
                        .expect_err("RevealAnswer takes a reveal FinalizePlan would not wait for");
                    assert!(!refusal.contains("only 0 of"), "{refusal}");
                    if second > 60 && self.committed.len() >= 3 {
                        assert!(
                            refusal.contains(&format!("ended at {REVEAL_DEADLINE}")),
                            "{refusal}"
                        );
                    }
                }
            }
        }
    }

    /// FinalizePlan: the reveals on the ledger are those taken, and a plan is scored on them.
    async fn finalize(self) {
        let done = self
            .n
            .submit("oracle", &node(1), "FinalizePlan", &[&self.id])
            .await;
        assert!(done.result.is_ok(), "{:?}", done.result);
        let request = self.n.request(&self.id).await;
        let on_ledger: BTreeSet<usize> = request["reveals"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r["oracleId"].as_str().unwrap()["oracle".len()..]
                    .parse()
                    .unwrap()
            })
            .collect();
        assert_eq!(on_ledger, self.revealed);
        if request["status"] == "PLANNED" {
            let scored: BTreeSet<usize> = request["report"]["submitted"]["answers"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|a| a["rawAnswer"].is_string())
                .map(|a| PROVIDERS.iter().position(|p| a["provider"] == *p).unwrap() + 1)
                .collect();
            assert_eq!(scored, self.revealed, "{request}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Whenever the nodes endorse, hold, submit and reveal: no commitment is ordered after a
    /// reveal, RevealAnswer takes a reveal exactly while FinalizePlan waits for one, and the
    /// plan is scored on exactly the reveals taken.
    #[test]
    fn whenever_nodes_commit_and_reveal_every_function_agrees_on_the_phases(
        schedules in proptest::collection::vec(node_schedule(), 4)
    ) {
        runtime().block_on(play(&schedules));
    }
}

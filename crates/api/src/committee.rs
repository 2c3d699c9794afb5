//! Committee mode's records and rules that the contract and the oracle nodes share: the
//! settings `SetOracleMode` stores, a request's committee, the commitments and reveals as
//! stored, how a commitment is made ([`commitment_of`]) and where a round stands ([`window`], the
//! one derivation of its phase boundaries, and [`phase`] on top of it).
//! The contract's rules: `skillchain_chaincode::committee`.

use crate::sha256_hex;
use crate::time::{Clocks, Timestamp};
use serde::{Deserialize, Serialize};

/// Seconds the nodes have to commit, by default.
pub const COMMIT_SECONDS: u64 = 60;
/// Seconds the nodes have to reveal after the commit deadline (the reveal deadline), by default.
pub const REVEAL_SECONDS: u64 = 60;
/// Longest phase an admin may set (a day).
pub const MAX_PHASE_SECONDS: u64 = 24 * 3600;
/// Longest salt accepted, in hex digits.
pub const MAX_SALT_BYTES: usize = 256;
/// Most providers (one oracle node each) a committee may have: a cap on what one proposal after
/// another could make of it.
pub const MAX_COMMITTEE_NODES: usize = 16;
/// The subject of a proposed `SetOracleMode` (a proposed `RegisterOracle`'s:
/// [`registration_subject`]).
pub const MODE_SUBJECT: &str = "mode";

/// `provider:NAME`, the subject of a proposed `RegisterOracle` of provider `NAME`.
pub fn registration_subject(provider: &str) -> String {
    format!("provider:{provider}")
}

/// A change of the committee (`RegisterOracle`, `SetOracleMode`) that the oracle org's admin
/// proposed and that takes effect only when the users' admin approves it
/// (`ApproveCommitteeChange`): the org whose intents the committee plans has a say in who plans
/// them, so the oracle org alone can never seat the whole quorum.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CommitteeChange {
    /// [`MODE_SUBJECT`] or [`registration_subject`]: a newer proposal about the same subject
    /// replaces an older one.
    pub subject: String,
    /// The function proposed and its arguments, run again (with every check) on approval.
    pub function: String,
    pub args: Vec<String>,
    pub proposed_by: String,
    pub proposed_at: Timestamp,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum OracleMode {
    /// The paper's: one oracle node (the demo's oracle1) asks every provider and writes every
    /// answer in its report, so the channel trusts it to relay them unaltered (the contract
    /// re-checks the aggregation, not the answers). The contract's default when no mode is set.
    #[default]
    Report,
    /// No trusted aggregator: one oracle node per provider, each asking only its own and
    /// committing to its answer before any is revealed; the contract aggregates.
    /// `network.sh up` and the demo set it.
    Committee,
}

impl OracleMode {
    /// The mode as `SetOracleMode` takes it.
    pub fn as_str(self) -> &'static str {
        match self {
            OracleMode::Report => "report",
            OracleMode::Committee => "committee",
        }
    }
}

/// What `SetOracleMode` stored (absent: report mode with the defaults).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ModeSettings {
    pub mode: OracleMode,
    /// `None`: 2f+1 of the nodes registered when a request is submitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quorum: Option<usize>,
    pub commit_seconds: u64,
    pub reveal_seconds: u64,
    #[serde(default)]
    pub set_by: String,
    /// The users' admin whose approval made it take effect.
    #[serde(default)]
    pub approved_by: String,
}

impl Default for ModeSettings {
    fn default() -> Self {
        ModeSettings {
            mode: OracleMode::Report,
            quorum: None,
            commit_seconds: COMMIT_SECONDS,
            reveal_seconds: REVEAL_SECONDS,
            set_by: String::new(),
            approved_by: String::new(),
        }
    }
}

/// A node of a committee: the oracle identity and the one provider it answers for.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CommitteeNode {
    pub oracle_id: String,
    pub provider: String,
}

/// The committee a request was submitted under, with its quorum and deadlines.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RequestCommittee {
    pub nodes: Vec<CommitteeNode>,
    pub quorum: usize,
    pub commit_deadline: Timestamp,
    pub reveal_seconds: u64,
}

impl RequestCommittee {
    /// When the reveal phase ends: `reveal_seconds` after the commit deadline, fixed at
    /// submission. Never counted from a commitment's stamp: a commitment endorsed early and
    /// ordered late would carry an early stamp and move the deadline back for everyone.
    pub fn reveal_deadline(&self) -> Timestamp {
        self.commit_deadline.plus_seconds(self.reveal_seconds)
    }

    /// The node of the oracle identity `oracle_id`, if it is one of this committee's.
    pub fn node_of(&self, oracle_id: &str) -> Option<&CommitteeNode> {
        self.nodes.iter().find(|n| n.oracle_id == oracle_id)
    }
}

/// A node's commitment as stored.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Commitment {
    pub oracle_id: String,
    pub provider: String,
    pub commitment: String,
    pub committed_at: Timestamp,
    pub tx_id: String,
}

/// A node's revealed answer as stored.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Reveal {
    pub oracle_id: String,
    pub provider: String,
    pub raw_answer: String,
    pub salt: String,
    pub revealed_at: Timestamp,
    pub tx_id: String,
}

/// The commitment to `raw` of node `node_id` for request `request_id`: SHA-256 of the four
/// fields, one per line. Unambiguous only because [`valid_salt`] keeps newlines out of the salt
/// (the ids are the contract's own, and the answer is last).
pub fn commitment_of(request_id: &str, node_id: &str, salt: &str, raw: &str) -> String {
    sha256_hex(format!("{request_id}\n{node_id}\n{salt}\n{raw}").as_bytes())
}

/// Whether `salt` may be revealed: 1 to [`MAX_SALT_BYTES`] ASCII hex digits.
pub fn valid_salt(salt: &str) -> bool {
    !salt.is_empty() && salt.len() <= MAX_SALT_BYTES && salt.bytes().all(|b| b.is_ascii_hexdigit())
}

/// 2f+1 of n nodes, f = ⌊(n − 1) / 3⌋ the faults n tolerates.
pub fn default_quorum(nodes: usize) -> usize {
    2 * (nodes.saturating_sub(1) / 3) + 1
}

/// Which window of a round is open, from its committee and its commitments alone: the one
/// derivation of the phase boundaries, which `CommitAnswer`, `RevealAnswer` and `FinalizePlan`
/// (through [`phase`]) and the nodes all use, so that none of them can judge a commitment or a
/// reveal in time when another does not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Window {
    /// Commitments are taken until `deadline`; `accepting` is whether one is taken at these
    /// clocks: only while neither clock is past the deadline, and with one past it and the
    /// other not, the phase has not ended either (no reveal yet).
    Commit {
        deadline: Timestamp,
        accepting: bool,
    },
    /// The commitments are fixed (every node committed, or the commit deadline passed with the
    /// quorum): committed nodes reveal until `deadline`, a reveal taken while `accepting`
    /// (neither clock past it).
    Reveal {
        deadline: Timestamp,
        accepting: bool,
    },
    /// The reveal deadline passed on both clocks: the reveals on the ledger are what counts.
    Closed { deadline: Timestamp },
    /// The commit deadline passed with fewer commitments than the quorum.
    NoQuorum(String),
}

/// The commit phase of a round at some clocks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CommitPhase {
    /// Not over: a commitment is taken only while `accepting` (neither clock past `deadline`).
    Open {
        deadline: Timestamp,
        accepting: bool,
    },
    /// Every node committed, or the deadline passed on both clocks.
    Ended,
}

/// The commit phase of `committee`'s round at `clocks`, `all_committed` saying whether every
/// node has committed (which ends it before its deadline): the commit boundary, derived here
/// only ([`window`] starts with it). `CommitAnswer` asks it directly with `all_committed` false,
/// which its caller knows without reading the others' commitments: it has not committed itself.
pub fn commit_phase(
    committee: &RequestCommittee,
    all_committed: bool,
    clocks: Clocks,
) -> CommitPhase {
    if all_committed || clocks.passed(committee.commit_deadline) {
        CommitPhase::Ended
    } else {
        CommitPhase::Open {
            deadline: committee.commit_deadline,
            accepting: clocks.open(committee.commit_deadline),
        }
    }
}

/// The window of `committee`'s round given its commitments, at `clocks`: a deadline ends a
/// phase only when it passed on both clocks, and a window takes a commitment or a reveal only
/// while neither is past it (a client's clock can neither end a phase early nor stretch one).
/// The deadlines are the committee's own, fixed at submission; the commitments decide only
/// whether the commit phase ended early (all committed) and whether the quorum committed.
pub fn window(committee: &RequestCommittee, commits: &[Commitment], clocks: Clocks) -> Window {
    let all_committed = commits.len() >= committee.nodes.len();
    if let CommitPhase::Open {
        deadline,
        accepting,
    } = commit_phase(committee, all_committed, clocks)
    {
        return Window::Commit {
            deadline,
            accepting,
        };
    }
    if commits.len() < committee.quorum {
        return Window::NoQuorum(format!(
            "only {} of {} committee nodes committed by the commit deadline {}; the quorum is {}",
            commits.len(),
            committee.nodes.len(),
            committee.commit_deadline,
            committee.quorum
        ));
    }
    let deadline = committee.reveal_deadline();
    if clocks.passed(deadline) {
        Window::Closed { deadline }
    } else {
        Window::Reveal {
            deadline,
            accepting: clocks.open(deadline),
        }
    }
}

/// Where a committee round stands, from what is on the ledger at `now`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Phase {
    /// Commitments are still accepted.
    Committing,
    /// Committed nodes may reveal until `deadline`.
    Revealing { deadline: Timestamp },
    /// Ready for `FinalizePlan`.
    Finalizable,
    /// The quorum can no longer be reached.
    Failed(String),
}

/// The phase of `committee`'s round given its commitments and reveals, at `clocks`: its
/// [`window`], and the reveals only to tell whether it may be finalized before the reveal
/// deadline (every committed node revealed) or fails after it (fewer than the quorum).
pub fn phase(
    committee: &RequestCommittee,
    commits: &[Commitment],
    reveals: &[Reveal],
    clocks: Clocks,
) -> Phase {
    // Every reveal is of a committed node, so as many reveals as commitments is all of them.
    let all_revealed = reveals.len() >= commits.len();
    match window(committee, commits, clocks) {
        Window::Commit { .. } => Phase::Committing,
        Window::NoQuorum(reason) => Phase::Failed(reason),
        Window::Reveal { .. } if all_revealed => Phase::Finalizable,
        Window::Reveal { deadline, .. } => Phase::Revealing { deadline },
        Window::Closed { .. } if all_revealed || reveals.len() >= committee.quorum => {
            Phase::Finalizable
        }
        Window::Closed { deadline } => Phase::Failed(format!(
            "only {} of the {} committed nodes revealed by the reveal deadline {deadline}; the quorum is {}",
            reveals.len(),
            commits.len(),
            committee.quorum
        )),
    }
}

/// `GetCommittee`'s answer: the settings and the committee a request submitted now would get.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CommitteeView {
    #[serde(flatten)]
    pub settings: ModeSettings,
    pub nodes: Vec<CommitteeNode>,
    /// The quorum a request submitted now would need.
    pub effective_quorum: usize,
    /// The changes waiting for the users' admin, by subject.
    #[serde(default)]
    pub pending: Vec<CommitteeChange>,
}

//! Committee mode's helpers: the paper's fleet with one oracle node per provider, each node's
//! commitment and reveal.

use super::*;
use skillchain_api::committee::commitment_of;
use skillchain_api::identity::Caller;
use skillchain_chaincode::memory::{Endorsed, TxResult};

pub const TRUTH: &str = "Atlas:Navigate;Atlas:Grasp;Vulcan:Paint";
pub const ADVERSARY: &str = "Atlas:Navigate;Iris:Photograph";

/// Oracle node `n` (1-based), which serves `PROVIDERS[n - 1]`.
pub fn node(n: usize) -> Caller {
    caller("OracleMSP", &format!("oracle{n}"), Some("oracle"), None)
}

/// Node `n`'s salt: hex, as the contract requires.
pub fn salt(n: usize) -> String {
    format!("5a17{n:04x}")
}

/// Node `n`'s commitment to `raw` for request `id`, under its salt ([`salt`]).
pub fn commitment(id: &str, n: usize, raw: &str) -> String {
    commitment_of(id, &format!("oracle{n}"), &salt(n), raw)
}

/// The answer of `provider` in the report a request was planned with (`report.submitted`).
pub fn submitted_answer(request: &Value, provider: &str) -> Value {
    request["report"]["submitted"]["answers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["provider"] == provider)
        .unwrap()
        .clone()
}

/// `PROVIDERS[i]` registered for node `oracle{i+1}`.
pub async fn register_one_per_node(n: &Net) {
    for (i, p) in PROVIDERS.iter().enumerate() {
        n.decide(
            "RegisterOracle",
            &[&format!("oracle{}", i + 1), p, &model(p)],
        )
        .await;
    }
}

/// The paper's fleet with each provider bound to its own node, in committee mode with quorum
/// `quorum` ("" for the default), 30 s to commit and 30 s to reveal.
pub async fn committee(quorum: &str) -> Net {
    committee_with_phases(quorum, "30").await
}

/// [`committee`] with `seconds` to commit and as many to reveal.
pub async fn committee_with_phases(quorum: &str, seconds: &str) -> Net {
    let n = Net::fleet().await;
    register_one_per_node(&n).await;
    n.decide("SetOracleMode", &["committee", quorum, seconds, seconds])
        .await;
    n
}

/// A request of [`committee`] is submitted at 07:48:16 (the in-memory channel's start): it takes
/// commitments until 30 s later and reveals until 30 s after that, however early or late the
/// commitments came.
pub const COMMIT_DEADLINE: &str = "2026-06-18T07:48:46Z";
pub const REVEAL_DEADLINE: &str = "2026-06-18T07:49:16Z";

impl Net {
    /// Node `n`'s CommitAnswer for `raw`, endorsed and held, not submitted.
    pub async fn endorse_commit(&self, id: &str, n: usize, raw: &str) -> Endorsed {
        let c = commitment(id, n, raw);
        let endorsed = self
            .net
            .endorse("oracle", &node(n), "CommitAnswer", &[id, &c])
            .await;
        assert!(endorsed.result().is_ok(), "{:?}", endorsed.result());
        endorsed
    }

    /// Node `n` commits to `raw` (`CommitAnswer`) and expects success.
    pub async fn commit(&self, id: &str, n: usize, raw: &str) -> TxResult {
        let c = commitment(id, n, raw);
        self.ok("oracle", &node(n), "CommitAnswer", &[id, &c]).await
    }

    /// Each of `nodes`, in order, commits to `raw` ([`Net::commit`]).
    pub async fn commit_each(&self, id: &str, nodes: impl IntoIterator<Item = usize>, raw: &str) {
        for n in nodes {
            self.commit(id, n, raw).await;
        }
    }

    /// Each of `nodes`, in order, reveals `raw` ([`Net::reveal`]).
    pub async fn reveal_each(&self, id: &str, nodes: impl IntoIterator<Item = usize>, raw: &str) {
        for n in nodes {
            self.reveal(id, n, raw).await;
        }
    }

    /// Node `n`'s `CommitAnswer` of `commitment` is refused with `expected` ([`Net::refused`]).
    pub async fn commit_refused(
        &self,
        id: &str,
        n: usize,
        commitment: &str,
        expected: &str,
    ) -> String {
        self.refused(
            "oracle",
            &node(n),
            "CommitAnswer",
            &[id, commitment],
            expected,
        )
        .await
    }

    /// Node `n`'s `RevealAnswer` of `raw` under `salt` is refused with `expected`
    /// ([`Net::refused`]).
    pub async fn reveal_refused(
        &self,
        id: &str,
        n: usize,
        raw: &str,
        salt: &str,
        expected: &str,
    ) -> String {
        self.refused(
            "oracle",
            &node(n),
            "RevealAnswer",
            &[id, raw, salt],
            expected,
        )
        .await
    }

    /// Node `n` finalizes request `id` (`FinalizePlan`) and expects success.
    pub async fn finalize(&self, id: &str, n: usize) -> TxResult {
        self.ok("oracle", &node(n), "FinalizePlan", &[id]).await
    }

    /// Node `n`'s `FinalizePlan` of request `id` is refused with `expected` ([`Net::refused`]).
    pub async fn finalize_refused(&self, id: &str, n: usize, expected: &str) -> String {
        self.refused("oracle", &node(n), "FinalizePlan", &[id], expected)
            .await
    }

    /// Node `n` reveals `raw` under its salt (`RevealAnswer`) and expects success.
    pub async fn reveal(&self, id: &str, n: usize, raw: &str) -> TxResult {
        self.ok("oracle", &node(n), "RevealAnswer", &[id, raw, &salt(n)])
            .await
    }
}

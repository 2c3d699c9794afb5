//! An in-memory Fabric channel for tests: deployed contracts, per-chaincode state namespaces,
//! key history, committed events and chaincode-to-chaincode calls, with Fabric's semantics where
//! they matter to the contracts:
//!
//! - a transaction reads the state committed before it, never its own writes;
//! - its writes (the callee's included) are committed only if the outermost call succeeds;
//! - only the outermost chaincode's event survives;
//! - the callee sees the caller's identity, tx id and timestamp, and the proposal's target
//!   chaincode is the outermost one;
//! - endorsing and committing are two steps ([`MemoryNetwork::endorse`], then
//!   [`MemoryNetwork::commit`], any time later): a transaction records the version of every key
//!   it read and the entries of every range it read, and is committed only if they are all
//!   unchanged then, as a committing peer validates it (`MVCC_READ_CONFLICT`,
//!   `PHANTOM_READ_CONFLICT`); nothing but its reads is checked again, so a transaction endorsed
//!   inside a window and submitted after it still commits unless it read what changed since.
//!   [`MemoryNetwork::submit`] does both at once.
//!
//! It also counts the writes each transaction attempted, so tests can check that a refusal did
//! not even try to write.

use crate::contract::Contract;
use crate::ledger::{
    call_args, composite_key, ChaincodeReply, KeyChange, RangePage, StateError, TxContext,
};
use crate::{OracleContract, PlannerContract};
use async_trait::async_trait;
use sha2::{Digest, Sha256};
use skillchain_api::committee::CommitteeChange;
use skillchain_api::hex;
use skillchain_api::identity::Caller;
use skillchain_api::oracle::APPROVE_COMMITTEE_CHANGE;
use skillchain_api::roster::{
    Member, RosterChange, APPROVE_ROSTER_CHANGE, FOUNDING, PROPOSE_ROSTER_CHANGE,
};
use skillchain_api::time::{Timestamp, DEFAULT_CLOCK_TOLERANCE};
use skillchain_plan::Catalog;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A committed chaincode event.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Event {
    pub tx_id: String,
    pub chaincode: String,
    pub name: String,
    pub payload: Vec<u8>,
}

impl Event {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.payload).expect("event payloads are JSON")
    }
}

/// How the committing peers judged a transaction: the Fabric validation codes an in-memory
/// channel can give.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Validation {
    /// Committed: its writes applied, its event emitted.
    Valid,
    /// A key it read (`namespace/key`) changed after it was endorsed: nothing applied.
    MvccReadConflict(String),
    /// A range it read (`namespace/prefix`) gained, lost or changed an entry after it was
    /// endorsed: nothing applied.
    PhantomReadConflict(String),
    /// The chaincode refused it, so no client would submit it: nothing ordered.
    NotEndorsed,
}

impl Validation {
    /// Fabric's name of the code (`TxValidationCode`); `NOT_ENDORSED`, which is none of
    /// Fabric's, for a transaction never ordered.
    pub fn code(&self) -> &'static str {
        match self {
            Validation::Valid => "VALID",
            Validation::MvccReadConflict(_) => "MVCC_READ_CONFLICT",
            Validation::PhantomReadConflict(_) => "PHANTOM_READ_CONFLICT",
            Validation::NotEndorsed => "NOT_ENDORSED",
        }
    }
}

/// What one submitted transaction did.
#[derive(Debug, Clone)]
pub struct TxResult {
    pub tx_id: String,
    /// The response payload, or the error message (the chaincode's refusal, or the validation
    /// code and the key that invalidated it).
    pub result: Result<Vec<u8>, String>,
    /// How it was validated at commit.
    pub validation: Validation,
    /// The event committed with it (none when the transaction failed).
    pub event: Option<Event>,
    /// How many puts and deletes the chaincodes attempted, committed or not.
    pub attempted_writes: usize,
    /// The key ranges the chaincodes read, as `namespace/prefix` (composite-key separators
    /// shown as `~`). On a peer a transaction whose range another transaction of the same block
    /// changed first is invalidated (a phantom read), so these are where transactions collide.
    pub ranges_read: Vec<String>,
    /// The keys the chaincodes read one by one, in the same form: each is a state call to the
    /// peer, and with the writes the bulk of a transaction's time in the chaincode.
    pub keys_read: Vec<String>,
}

impl TxResult {
    /// The payload as JSON; panics with the error message if the call failed.
    pub fn json(&self) -> serde_json::Value {
        match &self.result {
            Ok(payload) => serde_json::from_slice(payload).expect("payloads are JSON"),
            Err(message) => panic!("transaction {} failed: {message}", self.tx_id),
        }
    }

    /// The error message; panics if the call succeeded.
    pub fn error(&self) -> &str {
        match &self.result {
            Ok(_) => panic!(
                "transaction {} succeeded, an error was expected",
                self.tx_id
            ),
            Err(message) => message,
        }
    }
}

pub type Namespaces = BTreeMap<String, BTreeMap<String, Vec<u8>>>;
/// Pending writes by (namespace, key); `None` deletes.
type PendingWrites = BTreeMap<(String, String), Option<Vec<u8>>>;
/// The version of a committed key: the sequence number of the commit that last wrote it.
type Version = u64;

/// A range read as validation re-runs it: its namespace, its prefix, and the keys it returned
/// with their versions.
#[derive(Debug, Clone)]
struct RangeRead {
    namespace: String,
    prefix: String,
    entries: Vec<(String, Version)>,
}

/// A transaction endorsed against the state committed so far and not committed yet: what a
/// Fabric client holds between `Proposal::endorse()` and `Transaction::submit()`.
#[derive(Debug)]
pub struct Endorsed {
    chaincode: String,
    tx_id: String,
    timestamp: Timestamp,
    result: Result<Vec<u8>, String>,
    writes: PendingWrites,
    event: Option<(String, Vec<u8>)>,
    attempted_writes: usize,
    ranges_read: Vec<String>,
    keys_read: Vec<String>,
    /// Every key read with the version it had (`None`: absent), what validation compares.
    read_versions: BTreeMap<(String, String), Option<Version>>,
    range_reads: Vec<RangeRead>,
}

impl Endorsed {
    pub fn tx_id(&self) -> &str {
        &self.tx_id
    }

    /// The response payload, or the chaincode's refusal.
    pub fn result(&self) -> &Result<Vec<u8>, String> {
        &self.result
    }

    /// The keys the transaction read, as [`TxResult::keys_read`] shows them.
    pub fn keys_read(&self) -> &[String] {
        &self.keys_read
    }

    /// The keys the transaction writes, in the same form.
    pub fn keys_written(&self) -> Vec<String> {
        self.writes
            .keys()
            .map(|(namespace, key)| shown(namespace, key))
            .collect()
    }
}

/// `key` of `namespace` as `namespace/key`, composite-key separators shown as `~`.
fn shown(namespace: &str, key: &str) -> String {
    format!(
        "{namespace}/{}",
        key.trim_matches('\u{0}').replace('\u{0}', "~")
    )
}

#[derive(Default)]
struct Committed {
    state: Namespaces,
    versions: BTreeMap<(String, String), Version>,
    /// How many transactions were committed: the version the next one writes.
    commits: Version,
    history: BTreeMap<(String, String), Vec<KeyChange>>,
    events: Vec<Event>,
    tx_count: u64,
    now: Timestamp,
    /// How far the next proposals' stamps are from the peers' clock (`now`), in seconds.
    client_skew: i64,
}

impl Committed {
    /// The entries of `prefix` in `namespace` with their versions, in key order.
    fn range(&self, namespace: &str, prefix: &str) -> Vec<(String, Vec<u8>, Version)> {
        let Some(space) = self.state.get(namespace) else {
            return Vec::new();
        };
        space
            .range(prefix.to_string()..)
            .take_while(|(k, _)| k.starts_with(prefix))
            .map(|(k, v)| {
                (
                    k.clone(),
                    v.clone(),
                    self.version(namespace, k).unwrap_or(0),
                )
            })
            .collect()
    }

    fn version(&self, namespace: &str, key: &str) -> Option<Version> {
        self.versions
            .get(&(namespace.to_string(), key.to_string()))
            .copied()
    }

    /// Fabric's MVCC validation of a transaction's reads against the state committed now.
    fn validate(
        &self,
        read_versions: &BTreeMap<(String, String), Option<Version>>,
        range_reads: &[RangeRead],
    ) -> Validation {
        for ((namespace, key), version) in read_versions {
            if self.version(namespace, key) != *version {
                return Validation::MvccReadConflict(shown(namespace, key));
            }
        }
        for read in range_reads {
            let now: Vec<(String, Version)> = self
                .range(&read.namespace, &read.prefix)
                .into_iter()
                .map(|(k, _, version)| (k, version))
                .collect();
            if now != read.entries {
                return Validation::PhantomReadConflict(shown(&read.namespace, &read.prefix));
            }
        }
        Validation::Valid
    }
}

/// A channel with deployed chaincodes.
#[derive(Default)]
pub struct MemoryNetwork {
    committed: Mutex<Committed>,
    chaincodes: Mutex<BTreeMap<String, Arc<dyn Contract>>>,
}

/// What all chaincodes of one transaction share.
struct SharedTx {
    tx_id: String,
    timestamp: Timestamp,
    peer_clock: Timestamp,
    caller: Caller,
    proposal_chaincode: String,
    writes: Mutex<PendingWrites>,
    attempted_writes: Mutex<usize>,
    ranges_read: Mutex<Vec<String>>,
    keys_read: Mutex<Vec<String>>,
    read_versions: Mutex<BTreeMap<(String, String), Option<Version>>>,
    range_reads: Mutex<Vec<RangeRead>>,
}

/// One chaincode's view of a transaction.
struct MemoryTx<'a> {
    network: &'a MemoryNetwork,
    namespace: String,
    context: &'a SharedTx,
    event: Mutex<Option<(String, Vec<u8>)>>,
}

/// The paper's fleet as `(robot id, robot type)`: two Atlas, one Vulcan, one Iris.
/// The orgs of a SkillChain network brought up (MSP id, robot vendor): the fleet, the users and
/// the oracle org; fleet2 joins later (`network.sh org add fleet2`).
pub const FOUNDING_ROSTER: [(&str, bool); 3] = [
    ("FleetMSP", true),
    ("UsersMSP", false),
    ("OracleMSP", false),
];

pub const PAPER_FLEET: [(&str, &str); 4] = [
    ("atlas-1", "Atlas"),
    ("atlas-2", "Atlas"),
    ("vulcan-1", "Vulcan"),
    ("iris-1", "Iris"),
];

/// The `skillsJson` argument of `RegisterRobot` for a type of `catalog` (see
/// [`skillchain_api::planner::skills_json`]).
pub fn robot_skills_json(
    catalog: &Catalog,
    robot_type: &str,
    deadline_seconds: Option<u64>,
) -> String {
    let t = catalog
        .robot(robot_type)
        .expect("a robot type of the catalog");
    skillchain_api::planner::skills_json(t, deadline_seconds)
}

impl MemoryNetwork {
    pub fn new() -> Self {
        Self::default()
    }

    /// Both SkillChain contracts under their default names (`oracle`, `planner`), with the clock
    /// at a fixed instant (2026-06-18T07:48:16Z): where every in-memory run starts.
    /// The roster is founded ([`FOUNDING_ROSTER`]) as `network.sh up` founds it: proposed by the
    /// fleet's admin, approved by the others'.
    pub fn skillchain() -> Self {
        let net = Self::new();
        net.deploy("oracle", Arc::new(OracleContract::default()));
        net.deploy("planner", Arc::new(PlannerContract::default()));
        net.set_time(Timestamp::new(1_781_768_896, 0));
        // Nothing in the in-memory peer waits on I/O, so no runtime is needed to run it.
        futures::executor::block_on(net.found_roster(&FOUNDING_ROSTER))
            .expect("the founding roster is valid");
        net
    }

    /// A change of the oracle committee (`RegisterOracle`, `SetOracleMode`) as a deployment makes
    /// one: proposed by the oracle org's admin, approved by the users' admin; the approval, or
    /// the first refusal.
    pub async fn committee_change(
        &self,
        function: &str,
        args: &[&str],
    ) -> Result<TxResult, String> {
        let oracle_admin = Caller::new("OracleMSP", "oracle-admin", Some("admin"), None);
        let users_admin = Caller::new("UsersMSP", "users-admin", Some("admin"), None);
        let proposed = self.submit("oracle", &oracle_admin, function, args).await;
        let payload = proposed.result.clone()?;
        let change: CommitteeChange = serde_json::from_slice(&payload)
            .map_err(|e| format!("{function} answered no proposal: {e}"))?;
        let approved = self
            .submit(
                "oracle",
                &users_admin,
                APPROVE_COMMITTEE_CHANGE,
                &[&change.subject],
            )
            .await;
        approved.result.clone()?;
        Ok(approved)
    }

    /// Founds the planner's roster with `members`: the first one's admin proposes, every other
    /// one's approves; the first refusal.
    pub async fn found_roster(&self, members: &[(&str, bool)]) -> Result<(), String> {
        let members: Vec<Member> = members
            .iter()
            .map(|(msp, vendor)| Member {
                msp: msp.to_string(),
                vendor: *vendor,
            })
            .collect();
        let change = serde_json::to_string(&RosterChange::Found {
            members: members.clone(),
        })
        .expect("a roster change serialises");
        for (i, member) in members.iter().enumerate() {
            let admin = Caller::new(&member.msp, "admin", Some("admin"), None);
            let (function, arg) = match i {
                0 => (PROPOSE_ROSTER_CHANGE, change.as_str()),
                _ => (APPROVE_ROSTER_CHANGE, FOUNDING),
            };
            self.submit("planner", &admin, function, &[arg])
                .await
                .result
                .map_err(|e| format!("{function} as {}: {e}", admin.name()))?;
        }
        Ok(())
    }

    /// Registers the paper's fleet ([`PAPER_FLEET`]) as the fleet's admin, each robot with its
    /// type's skills of the SkillChain-RTD catalog and every skill's deadline `deadline_seconds`
    /// (None: the planner's default); the first refusal, naming its robot.
    pub async fn register_paper_fleet(&self, deadline_seconds: Option<u64>) -> Result<(), String> {
        let catalog = Catalog::skillchain_rtd();
        let admin = Caller::new("FleetMSP", "fleet-admin", Some("admin"), None);
        for (id, robot_type) in PAPER_FLEET {
            let skills = robot_skills_json(&catalog, robot_type, deadline_seconds);
            let args = [id, robot_type, skills.as_str()];
            self.submit(
                "planner",
                &admin,
                skillchain_api::planner::REGISTER_ROBOT,
                &args,
            )
            .await
            .result
            .map_err(|e| format!("RegisterRobot {id}: {e}"))?;
        }
        Ok(())
    }

    /// Installs `contract` under `name`.
    pub fn deploy(&self, name: &str, contract: Arc<dyn Contract>) {
        self.chaincodes
            .lock()
            .unwrap()
            .insert(name.to_string(), contract);
    }

    /// Sets the peers' clock, which the next transactions are stamped with (see
    /// [`MemoryNetwork::set_client_skew`]).
    pub fn set_time(&self, now: Timestamp) {
        self.committed.lock().unwrap().now = now;
    }

    pub fn now(&self) -> Timestamp {
        self.committed.lock().unwrap().now
    }

    /// Stamps the next proposals `seconds` off the peers' clock (negative: behind it), as a
    /// client whose clock is wrong, or an attacker's, would; 0 again for an honest client.
    pub fn set_client_skew(&self, seconds: i64) {
        self.committed.lock().unwrap().client_skew = seconds;
    }

    /// Moves the clock forward.
    pub fn advance(&self, seconds: u64) {
        let mut committed = self.committed.lock().unwrap();
        committed.now = committed.now.plus_seconds(seconds);
    }

    /// Submits (and, on success, commits) a transaction with string arguments.
    pub async fn submit(
        &self,
        chaincode: &str,
        caller: &Caller,
        function: &str,
        args: &[&str],
    ) -> TxResult {
        let endorsed = self.endorse(chaincode, caller, function, args).await;
        self.commit(endorsed)
    }

    /// Submits a transaction whose arguments are raw bytes (function name first): endorses and
    /// commits it at once, so nothing can come between and it is always valid if endorsed.
    pub async fn submit_raw(
        &self,
        chaincode: &str,
        caller: &Caller,
        args: Vec<Vec<u8>>,
    ) -> TxResult {
        let endorsed = self.endorse_raw(chaincode, caller, args).await;
        self.commit(endorsed)
    }

    /// Endorses a transaction with string arguments against the state committed now, without
    /// committing it: [`MemoryNetwork::commit`] it later (or drop it, as a client may).
    pub async fn endorse(
        &self,
        chaincode: &str,
        caller: &Caller,
        function: &str,
        args: &[&str],
    ) -> Endorsed {
        self.endorse_raw(chaincode, caller, call_args(function, args))
            .await
    }

    /// [`MemoryNetwork::endorse`] with raw arguments (function name first).
    pub async fn endorse_raw(
        &self,
        chaincode: &str,
        caller: &Caller,
        args: Vec<Vec<u8>>,
    ) -> Endorsed {
        let (tx_id, timestamp, peer_clock) = {
            let mut committed = self.committed.lock().unwrap();
            committed.tx_count += 1;
            let digest = Sha256::digest(format!("memory-tx-{}", committed.tx_count));
            let now = committed.now;
            let stamped =
                Timestamp::new(now.seconds.saturating_add(committed.client_skew), now.nanos);
            (hex(&digest), stamped, now)
        };
        let context = SharedTx {
            tx_id: tx_id.clone(),
            timestamp,
            peer_clock,
            caller: caller.clone(),
            proposal_chaincode: chaincode.to_string(),
            writes: Mutex::new(BTreeMap::new()),
            attempted_writes: Mutex::new(0),
            ranges_read: Mutex::new(Vec::new()),
            keys_read: Mutex::new(Vec::new()),
            read_versions: Mutex::new(BTreeMap::new()),
            range_reads: Mutex::new(Vec::new()),
        };
        let tx = MemoryTx {
            network: self,
            namespace: chaincode.to_string(),
            context: &context,
            event: Mutex::new(None),
        };
        let result = match self.contract(chaincode) {
            Some(contract) => contract.invoke(&tx, &args).await,
            None => Err(format!("chaincode {chaincode} is not deployed")),
        };
        let event = tx.event.into_inner().unwrap();
        Endorsed {
            chaincode: chaincode.to_string(),
            tx_id,
            timestamp,
            result,
            writes: context.writes.into_inner().unwrap(),
            event,
            attempted_writes: context.attempted_writes.into_inner().unwrap(),
            ranges_read: context.ranges_read.into_inner().unwrap(),
            keys_read: context.keys_read.into_inner().unwrap(),
            read_versions: context.read_versions.into_inner().unwrap(),
            range_reads: context.range_reads.into_inner().unwrap(),
        }
    }

    /// Orders and validates an endorsed transaction now, as a committing peer does: valid only
    /// if every key it read still has the version it read and every range it read still holds
    /// the same entries; then its writes are applied and its event emitted. Nothing else of
    /// the endorsement (clocks, deadlines, the chaincode's checks) is judged again.
    pub fn commit(&self, endorsed: Endorsed) -> TxResult {
        let Endorsed {
            chaincode,
            tx_id,
            timestamp,
            result,
            writes,
            event: own_event,
            attempted_writes,
            ranges_read,
            keys_read,
            read_versions,
            range_reads,
        } = endorsed;
        let mut committed = self.committed.lock().unwrap();
        let validation = if result.is_err() {
            Validation::NotEndorsed
        } else {
            committed.validate(&read_versions, &range_reads)
        };
        let mut result = result;
        let mut event = None;
        if validation == Validation::Valid {
            committed.commits += 1;
            let version = committed.commits;
            for ((namespace, key), value) in writes {
                let change = KeyChange {
                    tx_id: tx_id.clone(),
                    timestamp: Some(timestamp),
                    value: value.clone(),
                };
                committed
                    .history
                    .entry((namespace.clone(), key.clone()))
                    .or_default()
                    .push(change);
                match &value {
                    Some(_) => committed
                        .versions
                        .insert((namespace.clone(), key.clone()), version),
                    None => committed.versions.remove(&(namespace.clone(), key.clone())),
                };
                let space = committed.state.entry(namespace).or_default();
                match value {
                    Some(value) => space.insert(key, value),
                    None => space.remove(&key),
                };
            }
            event = own_event.map(|(name, payload)| Event {
                tx_id: tx_id.clone(),
                chaincode: chaincode.clone(),
                name,
                payload,
            });
            committed.events.extend(event.clone());
        } else if let Validation::MvccReadConflict(what) | Validation::PhantomReadConflict(what) =
            &validation
        {
            result = Err(format!(
                "{}: {what} changed after transaction {tx_id} was endorsed; nothing it wrote was applied",
                validation.code()
            ));
        }
        TxResult {
            tx_id,
            result,
            validation,
            event,
            attempted_writes,
            ranges_read,
            keys_read,
        }
    }

    /// A committed value.
    pub fn get(&self, chaincode: &str, key: &str) -> Option<Vec<u8>> {
        self.committed
            .lock()
            .unwrap()
            .state
            .get(chaincode)?
            .get(key)
            .cloned()
    }

    /// The whole committed state, to compare before and after a refused call.
    pub fn snapshot(&self) -> Namespaces {
        self.committed.lock().unwrap().state.clone()
    }

    /// Every committed event, oldest first.
    pub fn events(&self) -> Vec<Event> {
        self.committed.lock().unwrap().events.clone()
    }

    fn contract(&self, name: &str) -> Option<Arc<dyn Contract>> {
        self.chaincodes.lock().unwrap().get(name).cloned()
    }
}

impl MemoryTx<'_> {
    fn record_write(&self, key: &str, value: Option<Vec<u8>>) -> Result<(), StateError> {
        if key.is_empty() {
            return Err(StateError("key must not be empty".into()));
        }
        *self.context.attempted_writes.lock().unwrap() += 1;
        self.context
            .writes
            .lock()
            .unwrap()
            .insert((self.namespace.clone(), key.to_string()), value);
        Ok(())
    }

    /// `key` as `namespace/key`, composite-key separators shown as `~`.
    fn shown(&self, key: &str) -> String {
        shown(&self.namespace, key)
    }

    fn range(&self, prefix: &str) -> Vec<(String, Vec<u8>)> {
        self.context
            .ranges_read
            .lock()
            .unwrap()
            .push(self.shown(prefix));
        let entries = self
            .network
            .committed
            .lock()
            .unwrap()
            .range(&self.namespace, prefix);
        self.context.range_reads.lock().unwrap().push(RangeRead {
            namespace: self.namespace.clone(),
            prefix: prefix.to_string(),
            entries: entries
                .iter()
                .map(|(k, _, version)| (k.clone(), *version))
                .collect(),
        });
        entries.into_iter().map(|(k, v, _)| (k, v)).collect()
    }
}

#[async_trait]
impl TxContext for MemoryTx<'_> {
    async fn get_state(&self, key: &str) -> Result<Option<Vec<u8>>, StateError> {
        self.context.keys_read.lock().unwrap().push(self.shown(key));
        let committed = self.network.committed.lock().unwrap();
        let value = committed
            .state
            .get(&self.namespace)
            .and_then(|space| space.get(key))
            .cloned();
        // The first read of a key is the version validation compares, as on a peer.
        self.context
            .read_versions
            .lock()
            .unwrap()
            .entry((self.namespace.clone(), key.to_string()))
            .or_insert(committed.version(&self.namespace, key));
        Ok(value)
    }

    async fn put_state(&self, key: &str, value: Vec<u8>) -> Result<(), StateError> {
        // As on a peer: an empty value is written as a delete (Fabric's rwset has no empty
        // values), so a key stored with no bytes never exists.
        self.record_write(key, (!value.is_empty()).then_some(value))
    }

    async fn delete_state(&self, key: &str) -> Result<(), StateError> {
        self.record_write(key, None)
    }

    async fn get_by_partial_key(
        &self,
        object_type: &str,
        attributes: &[&str],
    ) -> Result<Vec<(String, Vec<u8>)>, StateError> {
        Ok(self.range(&composite_key(object_type, attributes)))
    }

    async fn get_by_partial_key_page(
        &self,
        object_type: &str,
        attributes: &[&str],
        page_size: u32,
        bookmark: &str,
    ) -> Result<RangePage, StateError> {
        let all = self.range(&composite_key(object_type, attributes));
        let mut rest = all.into_iter().skip_while(|(k, _)| k.as_str() < bookmark);
        let entries: Vec<_> = rest.by_ref().take(page_size as usize).collect();
        let bookmark = rest.next().map(|(k, _)| k).unwrap_or_default();
        Ok(RangePage { entries, bookmark })
    }

    async fn history(&self, key: &str) -> Result<Vec<KeyChange>, StateError> {
        let committed = self.network.committed.lock().unwrap();
        Ok(committed
            .history
            .get(&(self.namespace.clone(), key.to_string()))
            .cloned()
            .unwrap_or_default())
    }

    async fn invoke_chaincode(
        &self,
        chaincode: &str,
        args: Vec<Vec<u8>>,
    ) -> Result<ChaincodeReply, StateError> {
        let contract = self
            .network
            .contract(chaincode)
            .ok_or_else(|| StateError(format!("chaincode {chaincode} is not deployed")))?;
        let callee = MemoryTx {
            network: self.network,
            namespace: chaincode.to_string(),
            context: self.context,
            event: Mutex::new(None),
        };
        // The callee's event is dropped with `callee`, as Fabric drops it.
        Ok(match contract.invoke(&callee, &args).await {
            Ok(payload) => ChaincodeReply {
                status: 200,
                message: String::new(),
                payload,
            },
            Err(message) => ChaincodeReply {
                status: 500,
                message,
                payload: Vec::new(),
            },
        })
    }

    fn caller(&self) -> Result<Caller, StateError> {
        Ok(self.context.caller.clone())
    }

    fn tx_id(&self) -> String {
        self.context.tx_id.clone()
    }

    fn proposal_timestamp(&self) -> Result<Timestamp, StateError> {
        Ok(self.context.timestamp)
    }

    fn peer_clock(&self) -> Timestamp {
        self.context.peer_clock
    }

    fn clock_tolerance(&self) -> Duration {
        DEFAULT_CLOCK_TOLERANCE
    }

    fn set_event(&self, name: &str, payload: Vec<u8>) -> Result<(), StateError> {
        if name.is_empty() {
            return Err(StateError("event name must not be empty".into()));
        }
        *self.event.lock().unwrap() = Some((name.to_string(), payload));
        Ok(())
    }

    fn proposal_chaincode(&self) -> Result<String, StateError> {
        Ok(self.context.proposal_chaincode.clone())
    }
}

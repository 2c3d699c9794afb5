//! The live network the end-to-end tests run on: the state folder `fabric-network/network.sh up`
//! wrote (`$SKILLCHAIN_NETWORK_DIR`, default `out/network` of the clone), its identities'
//! connection files and its nodes' logs. Nothing here starts or fakes a node: without a running
//! network every test fails and says how to bring one up.
//!
//! The rule for settings of the whole channel (the oracle mode, the request quota, the plan
//! limit, the conditions…): a test that changes one holds [`exclusive`] from before the change
//! until it has put the setting back, so that no other test of its binary (they run on threads)
//! sees it; tests of different binaries never overlap, as cargo runs one binary at a time.

use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{CallError, ConnectionFile, FabricClient};
use skillchain_oracle::provider::ProviderResult;
use skillchain_oracle::round::build_report;
use skillchain_oracle::seam::ChannelOracleNodeLedger;
use skillchain_oracle::seam::OracleNodeLedger;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The channel `network.sh` creates.
pub const CHANNEL: &str = "skillchain";

/// A call of a chaincode: (chaincode, function, args).
pub type Call<'a> = (&'a str, &'a str, &'a [&'a str]);

/// The state folder of a network that `network.sh up` brought up.
pub struct LiveNetwork {
    pub dir: PathBuf,
}

impl LiveNetwork {
    /// The running network, or a panic that says how to start one.
    pub fn get() -> LiveNetwork {
        let dir = std::env::var_os("SKILLCHAIN_NETWORK_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../out/network"));
        assert!(
            dir.join("consensus").is_file(),
            "no SkillChain network in {}: these tests need a real one (bash fabric-network/install.sh && bash fabric-network/network.sh up; bash tests/run does both)",
            dir.display()
        );
        LiveNetwork { dir }
    }

    /// `raft` or `bft`.
    pub fn consensus(&self) -> String {
        std::fs::read_to_string(self.dir.join("consensus"))
            .expect("the network's consensus file")
            .trim()
            .to_string()
    }

    /// The connection file of identity `name` of `org` (fleet, users, oracle, orderer).
    pub fn connection_path(&self, org: &str, name: &str) -> PathBuf {
        self.dir
            .join("crypto")
            .join(org)
            .join("users")
            .join(name)
            .join("connection.json")
    }

    pub fn connection(&self, org: &str, name: &str) -> ConnectionFile {
        let path = self.connection_path(org, name);
        ConnectionFile::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// A gateway client on the channel as identity `name` of `org`.
    pub async fn client(&self, org: &str, name: &str) -> FabricClient {
        FabricClient::connect(&self.connection(org, name), CHANNEL)
            .await
            .unwrap_or_else(|e| panic!("{name} of {org} cannot connect: {e}"))
    }

    /// A [`Reporter`] reading the ledger as oracle1.
    pub async fn reporter(&self) -> Reporter {
        let ledger = ChannelOracleNodeLedger::connect(
            &self.connection("oracle", "oracle1"),
            CHANNEL,
            ORACLE_CHAINCODE,
            PLANNER_CHAINCODE,
        )
        .await
        .expect("oracle1's gateway");
        Reporter { ledger }
    }

    /// [`Reporter::honest_report`] with a reporter of its own.
    pub async fn honest_report(&self, id: &str, answers: &[(&str, &str)]) -> serde_json::Value {
        self.reporter().await.honest_report(id, answers).await
    }

    /// Runs `peer chaincode <action>` (`invoke`: with the orderer, both peers and
    /// `--waitForEvent`; `query`) of `chaincode.function(args)` as identity `who` of `org`, in the
    /// environment `fabric-network/env.sh` sets: its stdout and stderr, or, when it fails, both
    /// as the error.
    fn peer_chaincode(
        &self,
        action: &str,
        (org, who): (&str, &str),
        (chaincode, function, args): Call,
    ) -> Result<(String, String), String> {
        let call = serde_json::json!({ "function": function, "Args": args }).to_string();
        let script = repo_dir().join("fabric-network/env.sh");
        let out = std::process::Command::new("bash")
            .arg("-c")
            // The orderer and peer arguments are several words each: unquoted on purpose.
            .arg(r#"env=$1 org=$2 who=$3 action=$4; shift 4; . "$env" "$org" "$who" 2>/dev/null || exit 1
               extra=; [ "$action" = invoke ] && extra="$SKILLCHAIN_ORDERER_ARGS $SKILLCHAIN_PEER_ARGS --waitForEvent"
               exec peer chaincode "$action" $extra "$@""#)
            .arg("peer-cli")
            .args([script.to_str().unwrap(), org, who, action])
            .args(["-C", CHANNEL, "-n", chaincode, "-c", &call])
            .env("SKILLCHAIN_NETWORK_DIR", &self.dir)
            .output()
            .expect("bash runs");
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        if out.status.success() {
            Ok((stdout, stderr))
        } else {
            Err(format!("{stdout}{stderr}"))
        }
    }

    /// `peer chaincode invoke ... --waitForEvent` of `call` as `who` (org, name): the
    /// transaction id once it committed VALID on every peer, or the CLI's output.
    pub fn peer_invoke(&self, who: (&str, &str), call: Call) -> Result<String, String> {
        // What certainly did not commit, the person at the prompt submits again, and so does
        // this, a few times: a transaction that lost a race (another of the same requester's in
        // its block, read ranges both write) is invalidated, not refused; endorsements whose
        // results differ (the orgs' peers a block apart, as SmartBFT's often are) ordered
        // nothing.
        let mut tries = 0;
        let out = loop {
            tries += 1;
            match self.peer_chaincode("invoke", who, call) {
                Err(e) if e.contains("_READ_CONFLICT)") && tries < 5 => continue,
                Err(e) if e.contains("ProposalResponsePayloads do not match") && tries < 5 => {
                    std::thread::sleep(std::time::Duration::from_millis(500))
                }
                Err(e) => return Err(e),
                Ok((stdout, stderr)) => break stdout + &stderr,
            }
        };
        let tx_id = out
            .split("txid [")
            .nth(1)
            .and_then(|rest| rest.split(']').next())
            .ok_or_else(|| format!("no transaction id in: {out}"))?;
        // One line per peer of the endorsement policy, both orgs'.
        if out.matches("committed with status (VALID)").count() != 2 {
            return Err(format!("not committed VALID on both peers: {out}"));
        }
        Ok(tx_id.to_string())
    }

    /// `peer chaincode query` of `call` as `who` (org, name): the answer, as JSON.
    pub fn peer_query(&self, who: (&str, &str), call: Call) -> Result<serde_json::Value, String> {
        let (answer, _) = self.peer_chaincode("query", who, call)?;
        serde_json::from_str(answer.trim()).map_err(|e| format!("not JSON ({e}): {answer}"))
    }

    /// `fabric-network/network.sh args` as a command on this network.
    fn network_sh_command(&self, args: &[&str]) -> std::process::Command {
        let mut command = std::process::Command::new("bash");
        command
            .arg(repo_dir().join("fabric-network/network.sh"))
            .args(args)
            .env("SKILLCHAIN_NETWORK_DIR", &self.dir);
        command
    }

    /// Runs `fabric-network/network.sh args` on this network (e.g. `stop peer0.fleet`).
    pub fn network_sh(&self, args: &[&str]) {
        let status = self.network_sh_command(args).status().expect("bash runs");
        assert!(status.success(), "network.sh {args:?} failed ({status})");
    }

    /// [`LiveNetwork::network_sh`] for a command that may fail: its stdout and stderr, as the
    /// error when it failed.
    pub fn try_network_sh(&self, args: &[&str]) -> Result<String, String> {
        let out = self.network_sh_command(args).output().expect("bash runs");
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        if out.status.success() {
            Ok(text)
        } else {
            Err(text)
        }
    }

    /// Each org's host when the network runs on hosts (`network.sh up --hosts` writes
    /// `org-hosts`); empty on loopback.
    fn org_hosts(&self) -> BTreeMap<String, String> {
        let text = std::fs::read_to_string(self.dir.join("org-hosts")).unwrap_or_default();
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .filter_map(|l| l.split_once(' '))
            .map(|(org, host)| (org.to_string(), host.trim().to_string()))
            .collect()
    }

    /// The host (network namespace) `org`'s programs run on, when the network runs on hosts.
    pub fn host_of(&self, org: &str) -> Option<String> {
        self.org_hosts().remove(org)
    }

    /// `program` as a command that runs on `org`'s host (`ip netns exec HOST`, which execs it:
    /// the child's pid is the program's), or here on loopback.
    pub fn command_on(&self, org: &str, program: &Path) -> std::process::Command {
        command_on(self.host_of(org).as_deref(), program)
    }

    /// The log of node `name` (as topology.conf names it).
    pub fn log(&self, name: &str) -> String {
        let path = self.dir.join("logs").join(format!("{name}.log"));
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }
}

/// Builds the reports an honest oracle node would, from the ledger as it is at the time.
pub struct Reporter {
    ledger: ChannelOracleNodeLedger,
}

impl Reporter {
    /// Request `id` as the reporter's peer has it. A transaction that committed on the
    /// submitter's peer reaches the other peer's ledger a moment later (each peer commits each
    /// block on its own), so a request just submitted elsewhere is waited for, up to 10 s.
    async fn request(&self, id: &str) -> skillchain_api::oracle::Request {
        let mut last = None;
        for _ in 0..100 {
            match self.ledger.request(id).await {
                Ok(request) => return request,
                Err(e) if e.text.contains("does not exist") => last = Some(e),
                Err(e) => panic!("request {id}: {e}"),
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        panic!("request {id} never reached the reporter's peer: {last:?}")
    }

    /// The report for request `id` when each provider of `answers` gave that raw answer: the
    /// request, catalog and reputation epoch read from the ledger now (folding first when one
    /// is due, as the daemon does), the similarity matrix and winner computed as the daemon
    /// does. As JSON, so a test can alter it.
    pub async fn honest_report(&self, id: &str, answers: &[(&str, &str)]) -> serde_json::Value {
        let request = self.request(id).await;
        let catalog = self.ledger.catalog().await.expect("the catalog");
        let conditions = self.ledger.conditions().await.expect("the conditions");
        let epoch = self
            .ledger
            .epoch_to_weigh_with()
            .await
            .expect("the reputation epoch");
        let results: BTreeMap<String, ProviderResult> = answers
            .iter()
            .map(|(provider, raw)| {
                let answered = ProviderResult::Answered {
                    raw: raw.to_string(),
                    latency_ms: 1,
                    attempts: 1,
                };
                (provider.to_string(), answered)
            })
            .collect();
        let report = build_report(
            &request,
            &epoch,
            &results,
            (&catalog, &conditions),
            answers.len(),
        )
        .unwrap_or_else(|e| panic!("no report for {id}: {e}"));
        serde_json::to_value(report).unwrap()
    }
}

/// Submits as a client of this network must: again while the transaction loses an MVCC race or
/// meets the other org's peer a block behind (its endorsement then differs or refuses: transient,
/// see `skillchain_client::classify`), at most 10 times; a refusal is returned at once.
pub async fn submit_settled(
    client: &FabricClient,
    chaincode: &str,
    function: &str,
    args: &[&str],
) -> Result<Vec<u8>, CallError> {
    skillchain_client::retry::submit_settled(client, 10, chaincode, function, args).await
}

/// SubmitPlan of `report` for request `id` as oracle node `oracle`, sent as [`submit_settled`]
/// sends it.
pub async fn submit_plan(
    oracle: &FabricClient,
    id: &str,
    report: &str,
) -> Result<Vec<u8>, CallError> {
    let args = [id, report];
    submit_settled(
        oracle,
        ORACLE_CHAINCODE,
        skillchain_api::oracle::SUBMIT_PLAN,
        &args,
    )
    .await
}

/// A change of the oracle committee (`RegisterOracle`, `SetOracleMode`) proposed by the oracle
/// org's admin and approved by the users' admin, as the two orgs make one.
pub async fn committee_change(
    net: &LiveNetwork,
    function: &str,
    args: &[&str],
) -> Result<Vec<u8>, CallError> {
    let oracle_admin = net.client("oracle", "admin").await;
    let users_admin = net.client("users", "admin").await;
    skillchain_client::retry::committee_change(
        [&oracle_admin, &users_admin],
        (10, ORACLE_CHAINCODE),
        function,
        args,
    )
    .await
}

/// The lock of the rule above: one holder at a time in this process. A test that panics while
/// holding it releases it as it unwinds.
pub async fn exclusive() -> tokio::sync::MutexGuard<'static, ()> {
    static CHANNEL_SETTINGS: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());
    CHANNEL_SETTINGS.lock().await
}

/// Waits up to `limit` for `future`, or panics naming `what`.
pub async fn within<T>(
    limit: Duration,
    what: &str,
    future: impl std::future::Future<Output = T>,
) -> T {
    tokio::time::timeout(limit, future)
        .await
        .unwrap_or_else(|_| panic!("{what}: nothing within {limit:?}"))
}

/// The repository's root.
pub fn repo_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A program of the workspace as the tests built it (`target/debug`, or `$CARGO_TARGET_DIR`).
pub fn binary(name: &str) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_dir().join("target"));
    let path = target.join("debug").join(name);
    assert!(
        path.is_file(),
        "{} is not built: cargo build -p skillchain-oracle -p skillchain-robot-dapp (tests/run does)",
        path.display()
    );
    path
}

/// SkillChain-RTD's tasks file, wherever `skillchain_rtd` finds it (or a panic saying what to set).
pub fn tasks_path() -> PathBuf {
    skillchain_rtd::tasks_file().unwrap_or_else(|e| panic!("{e}"))
}

/// A loopback port free at the time of asking.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free loopback port")
        .port()
}

/// `program` on `host` (a network namespace of `network.sh up --hosts`), or here.
pub fn command_on(host: Option<&str>, program: &Path) -> std::process::Command {
    match host {
        Some(host) => {
            let mut command = std::process::Command::new("ip");
            command.args(["netns", "exec", host]).arg(program);
            command
        }
        None => std::process::Command::new(program),
    }
}

/// A child process the test started; stopped by its PID (SIGTERM, then SIGKILL after `grace`)
/// when [`Service::stop`] is called or the value is dropped.
pub struct Service {
    pub name: String,
    child: std::process::Child,
    pub log: PathBuf,
}

impl Service {
    /// Starts `program args`, its output appended to `log`.
    pub fn start(name: &str, program: &Path, args: &[&str], log: &Path) -> Service {
        let mut command = std::process::Command::new(program);
        command.args(args);
        Service::spawn(name, command, log)
    }

    /// Starts `command`, its output appended to `log`.
    pub fn spawn(name: &str, mut command: std::process::Command, log: &Path) -> Service {
        let out = std::fs::File::create(log).expect("a log file");
        let child = command
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name} ({command:?}): {e}"));
        Service {
            name: name.into(),
            child,
            log: log.to_path_buf(),
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Waits until it accepts connections on loopback `port` of `host` (a network namespace of
    /// `network.sh up --hosts`, asked with bash's /dev/tcp inside it), or of this process.
    pub async fn wait_listening_in(&mut self, host: Option<&str>, port: u16) {
        let Some(host) = host else {
            return self.wait_listening(port).await;
        };
        let listens = || {
            std::process::Command::new("ip")
                .args(["netns", "exec", host, "bash", "-c"])
                .arg(format!("exec 3<>/dev/tcp/127.0.0.1/{port}"))
                .stderr(std::process::Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        };
        let place = format!("{port} of {host}");
        self.wait_until_listening(listens, Duration::from_millis(100), &place)
            .await;
    }

    /// Waits until it accepts connections on loopback `port`, or panics with its log.
    pub async fn wait_listening(&mut self, port: u16) {
        let listens = || std::net::TcpStream::connect(("127.0.0.1", port)).is_ok();
        self.wait_until_listening(listens, Duration::from_millis(50), &port.to_string())
            .await;
    }

    /// Asks `listens` up to 300 times, `pause` apart, until it says yes; panics with the log
    /// when the service exits first or never listens on `place`.
    async fn wait_until_listening(
        &mut self,
        listens: impl Fn() -> bool,
        pause: Duration,
        place: &str,
    ) {
        for _ in 0..300 {
            if listens() {
                return;
            }
            if let Some(status) = self.child.try_wait().unwrap() {
                panic!("{} exited ({status}): {}", self.name, self.log_text());
            }
            tokio::time::sleep(pause).await;
        }
        panic!(
            "{} does not listen on {place}: {}",
            self.name,
            self.log_text()
        );
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Its exit status once it has exited, waiting at most `limit`; None if it still runs.
    pub fn exited(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
        let started = std::time::Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().ok().flatten() {
                return Some(status);
            }
            if started.elapsed() > limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// kill -9.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// SIGTERM, then SIGKILL after `grace`; whether it stopped on SIGTERM.
    pub fn stop(&mut self, grace: Duration) -> bool {
        if self.exited(Duration::ZERO).is_some() {
            return true;
        }
        let _ = std::process::Command::new("kill")
            .args(["-TERM", &self.pid().to_string()])
            .status();
        if self.exited(grace).is_some() {
            return true;
        }
        self.kill();
        false
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(5));
    }
}
pub mod browser;
pub mod pipeline;
pub mod vda5050;

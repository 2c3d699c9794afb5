//! The pipeline's programs as processes on the live network: stand-in providers (three benign,
//! one adversarial), the oracle daemon as oracle1, one robot DApp per robot, all stopped by PID.
//! On hosts (`network.sh up --hosts`) each runs where its org would, in its host's network
//! namespace: the daemons and the stand-ins they ask (which serve on loopback only) on the oracle
//! org's host, the DApps on the fleet's.

use crate::{binary, command_on, free_port, tasks_path, LiveNetwork, Service};
use serde_json::Value;
use skillchain_api::{hex, planner};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::FabricClient;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// (provider, model, stand-in persona)
pub const PROVIDERS: [(&str, &str, &str); 4] = [
    ("claude", "anthropic/claude-sonnet-4.5", "benign:error=0"),
    ("gemini", "google/gemini-2.5-flash", "benign:error=0"),
    ("gpt", "openai/gpt-4o-mini", "benign:error=0"),
    ("mistral", "mistralai/mistral-large", "adversarial"),
];
pub const ROBOTS: [&str; 4] = ["atlas-1", "atlas-2", "vulcan-1", "iris-1"];

pub fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).expect("JSON")
}

/// The first `n` SkillChain-RTD tasks as (intent, ground truth).
pub fn tasks(n: usize) -> Vec<(String, String)> {
    let tasks = skillchain_rtd::read_tasks(&tasks_path()).unwrap_or_else(|e| panic!("{e}"));
    tasks
        .into_iter()
        .take(n)
        .map(|t| (t.intent, t.ground_truth))
        .collect()
}

/// The statuses request `id` went through, oldest first (`GetHistory`), and the history itself
/// for a failure message.
pub async fn history_statuses(client: &FabricClient, id: &str) -> (Vec<String>, Value) {
    let history = json(
        &client
            .evaluate(ORACLE_CHAINCODE, skillchain_api::oracle::GET_HISTORY, &[id])
            .await
            .unwrap(),
    );
    let statuses = history
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["status"].as_str().unwrap().to_string())
        .collect();
    (statuses, history)
}

/// Request `id` as OracleSC's `GetRequest` returns it to `client`.
pub async fn request(client: &FabricClient, id: &str) -> Value {
    json(
        &client
            .evaluate(ORACLE_CHAINCODE, skillchain_api::oracle::GET_REQUEST, &[id])
            .await
            .unwrap(),
    )
}

/// Every provider's reputation (`GetReputations`' `value`) by name.
pub async fn reputations(client: &FabricClient) -> std::collections::BTreeMap<String, f64> {
    json(
        &client
            .evaluate(
                ORACLE_CHAINCODE,
                skillchain_api::oracle::GET_REPUTATIONS,
                &[],
            )
            .await
            .unwrap(),
    )
    .as_array()
    .unwrap()
    .iter()
    .map(|r| {
        let value = r["value"].as_f64().unwrap();
        (r["provider"].as_str().unwrap().to_string(), value)
    })
    .collect()
}

/// SubmitIntent as `user`, retried as any client must when another transaction of its block
/// wrote what it read (a test beside it resetting the oracle mode, say).
pub async fn submit(user: &FabricClient, intent: &str) -> String {
    let request = json(
        &crate::submit_settled(
            user,
            ORACLE_CHAINCODE,
            skillchain_api::oracle::SUBMIT_INTENT,
            &[intent],
        )
        .await
        .unwrap(),
    );
    request["id"].as_str().unwrap().to_string()
}

/// The job of request `id` once it is COMPLETED (or FAILED: a panic), within `limit`.
pub async fn finished_job(client: &FabricClient, id: &str, limit: Duration, logs: &str) -> Value {
    let started = Instant::now();
    loop {
        // GetJob refuses until the plan is committed.
        if let Ok(bytes) = client
            .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[id])
            .await
        {
            let job = json(&bytes);
            match job["status"].as_str() {
                Some("COMPLETED") => return job,
                Some("FAILED") => panic!("job {id} failed: {job}"),
                _ => {}
            }
        }
        if started.elapsed() > limit {
            let request = client
                .evaluate(ORACLE_CHAINCODE, skillchain_api::oracle::GET_REQUEST, &[id])
                .await;
            panic!(
                "job {id} not completed within {limit:?}; request: {:?}\n{logs}",
                request.map(|b| String::from_utf8_lossy(&b).into_owned())
            );
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// Each request of `ids` (submitted for `work`'s intents, in order) planned once with its ground
/// truth and executed to the end, each step done at its first attempt: nothing lost or doubled.
pub async fn executed_once(
    client: &FabricClient,
    ids: &[String],
    work: &[(String, String)],
    logs: &str,
) {
    for (id, (intent, truth)) in ids.iter().zip(work) {
        let job = finished_job(client, id, Duration::from_secs(240), logs).await;
        let request = json(
            &client
                .evaluate(ORACLE_CHAINCODE, skillchain_api::oracle::GET_REQUEST, &[id])
                .await
                .unwrap(),
        );
        assert_eq!(request["plan"], truth.as_str(), "{intent}");
        let (statuses, history) = history_statuses(client, id).await;
        assert_eq!(statuses, ["PENDING", "PLANNED"], "{intent}: {history}");
        for step in job["steps"].as_array().unwrap() {
            assert_eq!(step["status"], "COMPLETED", "{job}");
            assert_eq!(step["attempts"].as_array().unwrap().len(), 1, "{job}");
        }
    }
}

/// Waits (30 s at most) until the peers `a` and `b` are gateways to hold the same ledger: the
/// same height and the same hash of the last block, which chains every block before it.
/// Returns the height.
pub async fn same_ledger(a: &FabricClient, b: &FabricClient) -> u64 {
    let started = Instant::now();
    loop {
        let (x, y) = (a.chain_tip().await.unwrap(), b.chain_tip().await.unwrap());
        if x == y {
            return x.height;
        }
        assert_ne!(
            x.height,
            y.height,
            "the peers' ledgers fork at equal height {}: last blocks {} and {}",
            x.height,
            hex(&x.last_block_hash),
            hex(&y.last_block_hash)
        );
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the peers' heights differ: {} and {}",
            x.height,
            y.height
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// What a test changes of the default pipeline.
#[derive(Default)]
pub struct Setup {
    /// Extra arguments of every robot DApp (e.g. step durations).
    pub robot_args: Vec<String>,
    /// Extra arguments of one robot's DApp, by robot id (e.g. its vehicle's MQTT credentials).
    pub robot_args_of: std::collections::BTreeMap<String, Vec<String>>,
    /// Extra arguments of the stand-in of a provider (e.g. `--fail-rate-500 1`).
    pub stand_in_args: Vec<(&'static str, Vec<String>)>,
    /// Extra top-level lines of every daemon's TOML (e.g. `quorum = 2`).
    pub daemon_toml: String,
    /// The oracle identities a daemon runs as, one daemon each (default: oracle1).
    pub oracles: Vec<&'static str>,
}

/// Everything the test starts, stopped by PID when dropped.
pub struct Pipeline {
    pub dir: tempfile::TempDir,
    pub stand_ins: Vec<Service>,
    pub robots: Vec<Service>,
    pub daemons: Vec<Service>,
    /// (oracle identity, its config file)
    configs: Vec<(String, std::path::PathBuf)>,
    daemon_runs: usize,
    /// The oracle org's host, where the daemons run (on hosts).
    oracle_host: Option<String>,
}

impl Pipeline {
    /// Everything started; each robot DApp also gets `robot_args` (e.g. step durations).
    pub async fn start(net: &LiveNetwork, robot_args: &[&str]) -> Pipeline {
        let setup = Setup {
            robot_args: robot_args.iter().map(|a| a.to_string()).collect(),
            ..Setup::default()
        };
        Pipeline::start_with(net, setup).await
    }

    /// Everything started as `setup` says.
    pub async fn start_with(net: &LiveNetwork, setup: Setup) -> Pipeline {
        let dir = tempfile::tempdir().unwrap();
        let tasks_file = tasks_path();
        let mut stand_ins = Vec::new();
        let mut providers_toml = String::new();
        let oracle_host = net.host_of("oracle");
        for (provider, model, persona) in PROVIDERS {
            let port = free_port();
            let listen = format!("127.0.0.1:{port}");
            let mut args = vec![
                "stand-in",
                "--listen",
                &listen,
                "--persona",
                persona,
                "--name",
                provider,
                "--tasks",
                tasks_file.to_str().unwrap(),
            ];
            for (p, extra) in &setup.stand_in_args {
                if *p == provider {
                    args.extend(extra.iter().map(String::as_str));
                }
            }
            let mut command = command_on(oracle_host.as_deref(), &binary("skillchain-oracle"));
            command.args(&args);
            let mut s = Service::spawn(
                provider,
                command,
                &dir.path().join(format!("{provider}.log")),
            );
            s.wait_listening_in(oracle_host.as_deref(), port).await;
            stand_ins.push(s);
            providers_toml += &format!(
                "[[providers]]\nname = \"{provider}\"\nmodel = \"{model}\"\nbase_url = \"http://127.0.0.1:{port}/v1\"\ntimeout_ms = 5000\n\n"
            );
        }
        let oracles = if setup.oracles.is_empty() {
            vec!["oracle1"]
        } else {
            setup.oracles.clone()
        };
        let mut configs = Vec::new();
        for oracle in oracles {
            let config = dir.path().join(format!("{oracle}.toml"));
            std::fs::write(
                &config,
                format!(
                    "channel = \"skillchain\"\nconnection_file = {:?}\ncheckpoint_file = {:?}\nmetrics_address = \"127.0.0.1:{}\"\nround_deadline_ms = 10000\n{}\n\n{providers_toml}",
                    net.connection_path("oracle", oracle).display().to_string(),
                    dir.path().join(format!("{oracle}.checkpoint.json")).display().to_string(),
                    free_port(),
                    setup.daemon_toml,
                ),
            )
            .unwrap();
            configs.push((oracle.to_string(), config));
        }
        let mut pipeline = Pipeline {
            dir,
            stand_ins,
            robots: Vec::new(),
            daemons: Vec::new(),
            configs,
            daemon_runs: 0,
            oracle_host,
        };
        for robot in ROBOTS {
            let mut args = setup.robot_args.clone();
            args.extend(setup.robot_args_of.get(robot).cloned().unwrap_or_default());
            let dapp = pipeline.robot(net, robot, &args);
            pipeline.robots.push(dapp);
        }
        pipeline.start_daemons();
        pipeline
    }

    /// The DApp of `robot` (its state folder kept across restarts), 50 ms a step unless
    /// `extra` says otherwise.
    pub fn robot(&self, net: &LiveNetwork, robot: &str, extra: &[String]) -> Service {
        self.robot_of(net, "fleet", robot, extra)
    }

    /// [`Pipeline::robot`] for a robot of vendor `org` (fleet, or fleet2 once it joined).
    pub fn robot_of(&self, net: &LiveNetwork, org: &str, robot: &str, extra: &[String]) -> Service {
        let connection = net.connection_path(org, robot);
        let state = self.dir.path().join(robot);
        let mut args = vec![
            "--connection",
            connection.to_str().unwrap(),
            "--state-dir",
            state.to_str().unwrap(),
            "--default-duration",
            "50ms",
            "--grace",
            "5s",
        ];
        args.extend(extra.iter().map(String::as_str));
        // On its vendor's host (on hosts: the fleet's, or fleet2's once it joined).
        let mut command = net.command_on(org, &binary("robot-dapp"));
        command.args(args);
        Service::spawn(
            robot,
            command,
            &self.dir.path().join(format!("{robot}.log")),
        )
    }

    /// Registers the stand-ins' providers for oracle1 (the oracle org's admin).
    /// Report mode with every provider served by oracle1, whatever a test before left behind
    /// (the oracle mode is the channel's: a committee test that failed half-way must not fail
    /// every test after it); under [`crate::exclusive`], as it sets the mode.
    pub async fn register_providers(net: &LiveNetwork) {
        Pipeline::register_providers_for(net, &["oracle1"]).await
    }

    /// [`Pipeline::register_providers`] with `PROVIDERS[i]` registered for `oracles[i]` (the
    /// last one taking the rest): report mode, in which any of them may report every provider.
    pub async fn register_providers_for(net: &LiveNetwork, oracles: &[&str]) {
        let _settings = crate::exclusive().await;
        let oracle_admin = net.client("oracle", "admin").await;
        // Only when it is not report mode already: every SubmitIntent reads the mode, so a write
        // of it fails the SubmitIntents of its block (MVCC), and a peer CLI user does not retry.
        let committee: skillchain_api::committee::CommitteeView = serde_json::from_slice(
            &oracle_admin
                .evaluate(ORACLE_CHAINCODE, skillchain_api::oracle::GET_COMMITTEE, &[])
                .await
                .unwrap(),
        )
        .unwrap();
        if committee.settings.mode != skillchain_api::committee::OracleMode::Report {
            let report = ["report", "", "", ""];
            crate::committee_change(net, skillchain_api::oracle::SET_ORACLE_MODE, &report)
                .await
                .unwrap();
        }
        for (i, (provider, model, _)) in PROVIDERS.into_iter().enumerate() {
            let oracle = oracles[i.min(oracles.len() - 1)];
            // Each registration is two transactions (the oracle org proposes, the users'
            // admin approves): none for a binding an earlier test made already.
            let bound = |n: &skillchain_api::committee::CommitteeNode| {
                n.oracle_id == oracle && n.provider == provider
            };
            if committee.nodes.iter().any(bound) {
                continue;
            }
            let registration = [oracle, provider, model];
            crate::committee_change(net, skillchain_api::oracle::REGISTER_ORACLE, &registration)
                .await
                .unwrap();
        }
    }

    /// Stops every process with SIGTERM; panics naming one that ignored it.
    pub fn stop(&mut self) {
        for s in self
            .robots
            .iter_mut()
            .chain(self.daemons.iter_mut())
            .chain(self.stand_ins.iter_mut())
        {
            assert!(
                s.stop(Duration::from_secs(10)),
                "{} ignored SIGTERM",
                s.name
            );
        }
    }

    /// Starts one daemon per configured oracle identity (after the last ones were killed or
    /// stopped), each resuming from its own checkpoint.
    pub fn start_daemons(&mut self) {
        self.daemon_runs += 1;
        self.daemons = (0..self.configs.len()).map(|i| self.daemon(i)).collect();
    }

    /// Kills daemon `i` (kill -9) and starts it again from its checkpoint.
    pub fn restart_daemon(&mut self, i: usize) {
        self.daemons[i].kill();
        self.daemon_runs += 1;
        self.daemons[i] = self.daemon(i);
    }

    /// The daemon of the `i`-th configured oracle identity, its log named by this run.
    fn daemon(&self, i: usize) -> Service {
        let (oracle, config) = &self.configs[i];
        let log = self
            .dir
            .path()
            .join(format!("{oracle}.run{}.log", self.daemon_runs));
        let mut command = command_on(self.oracle_host.as_deref(), &binary("skillchain-oracle"));
        command.args(["run", "--config", config.to_str().unwrap()]);
        Service::spawn(&format!("oracle daemon {oracle}"), command, &log)
    }

    /// What `found` picks out of job `id` (`GetJob` as `client`, every 100 ms) once it finds
    /// it, within `limit`; past that a panic saying `never`, with the logs.
    pub async fn job_until<T>(
        &self,
        (client, id): (&FabricClient, &str),
        (limit, never): (Duration, &str),
        mut found: impl FnMut(&Value) -> Option<T>,
    ) -> T {
        let started = Instant::now();
        loop {
            assert!(started.elapsed() < limit, "{never}\n{}", self.logs());
            if let Ok(bytes) = client
                .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[id])
                .await
            {
                if let Some(found) = found(&json(&bytes)) {
                    return found;
                }
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// The stand-in of `provider`.
    pub fn stand_in(&mut self, provider: &str) -> &mut Service {
        self.stand_ins
            .iter_mut()
            .find(|s| s.name == provider)
            .unwrap_or_else(|| panic!("no stand-in {provider}"))
    }

    /// The lines that name `needle` (a request id) in the log of every daemon run, killed ones
    /// included, for a failure message.
    pub fn daemon_lines(&self, needle: &str) -> String {
        let mut logs: Vec<PathBuf> = std::fs::read_dir(self.dir.path())
            .map(|entries| entries.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        logs.retain(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("oracle"))
        });
        logs.sort();
        logs.iter()
            .flat_map(|path| {
                let name = path.file_name().unwrap().to_string_lossy().to_string();
                std::fs::read_to_string(path)
                    .unwrap_or_default()
                    .lines()
                    .filter(|l| l.contains(needle))
                    .map(|l| format!("{name}: {l}"))
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    pub fn logs(&self) -> String {
        self.stand_ins
            .iter()
            .chain(&self.robots)
            .chain(&self.daemons)
            .map(|s| format!("--- {}:\n{}", s.name, s.log_text()))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

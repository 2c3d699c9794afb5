//! Shared test setup: an in-memory channel with the real contracts, the paper's fleet (atlas-1,
//! atlas-2, vulcan-1, iris-1) and one provider; committed plans; robot DApps on tasks that tests
//! stop, abort (like kill -9) and restart; and an executor that records every run.
#![allow(dead_code)] // each test file uses its own subset

use async_trait::async_trait;
use serde_json::{json, Value};
use skillchain_api::identity::Caller;
use skillchain_api::{oracle, planner, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_chaincode::memory::{MemoryNetwork, PAPER_FLEET};
use skillchain_client::memory::MemoryChannel;
use skillchain_client::memory::MemoryEvents;
use skillchain_plan::{aggregate, parse_plan, Answer, Catalog, Lcs, Reputation};
use skillchain_robot_dapp::dapp::RobotDapp;
use skillchain_robot_dapp::executor::{Executor, Step};
use skillchain_robot_dapp::journal::{Entry, JournalFile, StepOutcome};
use skillchain_robot_dapp::seam::ChannelRobotLedger;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::watch;
use tokio::task::JoinHandle;

pub const ROBOTS: [(&str, &str); 4] = PAPER_FLEET;

/// How long the tests' DApps may finish a step under way once asked to stop.
pub const GRACE: Duration = Duration::from_secs(5);

pub fn caller(msp: &str, id: &str, role: &str, robot: Option<&str>) -> Caller {
    Caller::new(msp, id, Some(role), robot)
}

/// A robot identity, as Fabric CA enrolls it (`skillchain.role=robot`, `skillchain.robot=id`).
pub fn robot(id: &str) -> Caller {
    caller("FleetMSP", id, "robot", Some(id))
}

pub fn user() -> Caller {
    caller("UsersMSP", "user1", "user", None)
}

/// The channel, the fleet (every skill with a 60 s deadline) and provider `gpt` served by
/// `oracle1`, and a temporary folder for the robots' state folders.
pub struct Fleet {
    pub net: Arc<MemoryNetwork>,
    pub events: MemoryEvents,
    pub dir: tempfile::TempDir,
}

impl Fleet {
    pub async fn new() -> Fleet {
        let net = MemoryNetwork::skillchain();
        net.register_paper_fleet(Some(60)).await.unwrap();
        net.committee_change(oracle::REGISTER_ORACLE, &["oracle1", "gpt", "gpt-model"])
            .await
            .unwrap();
        let net = Arc::new(net);
        Fleet {
            events: MemoryEvents::new(net.clone()),
            net,
            dir: tempfile::tempdir().unwrap(),
        }
    }

    /// A new fleet with robot `robot_id`'s DApp running a [`Recorder`] that takes `step` per
    /// step.
    pub async fn with_recorded(robot_id: &str, step: Duration) -> (Fleet, Arc<Recorder>, Running) {
        let fleet = Fleet::new().await;
        let (recorder, dapp) = fleet.start_recorded(robot_id, step).await;
        (fleet, recorder, dapp)
    }

    /// The state folder of robot `robot_id`.
    pub fn state(&self, robot_id: &str) -> PathBuf {
        self.dir.path().join(robot_id)
    }

    /// The step robot `robot_id`'s DApp left journaled in its state folder, if any.
    pub fn journaled(&self, robot_id: &str) -> Option<Entry> {
        let file = JournalFile::new(self.state(robot_id).join("journal.json"));
        file.load(robot_id).unwrap().step
    }

    /// A user submits `intent` and the oracle commits `plan` for it; the request id.
    pub async fn plan(&self, intent: &str, plan: &str) -> String {
        let request = self
            .net
            .submit(ORACLE_CHAINCODE, &user(), oracle::SUBMIT_INTENT, &[intent])
            .await
            .json();
        let id = request["id"].as_str().unwrap().to_string();
        let catalog = Catalog::skillchain_rtd();
        let answers = [Answer {
            provider: "gpt".into(),
            plan: Some(parse_plan(plan, &catalog).unwrap()),
        }];
        let outcome = aggregate(&answers, &[Reputation::default()], &Lcs).unwrap();
        let report = json!({
            "requestId": id,
            "intentHash": request["intentHash"],
            "answers": [{"provider": "gpt", "model": "gpt-model", "rawAnswer": plan}],
            "matrix": outcome.matrix,
            "winner": {"provider": "gpt", "plan": plan},
        });
        let oracle = caller("OracleMSP", "oracle1", "oracle", None);
        let r = self
            .net
            .submit(
                ORACLE_CHAINCODE,
                &oracle,
                oracle::SUBMIT_PLAN,
                &[&id, &report.to_string()],
            )
            .await;
        r.result.unwrap();
        id
    }

    /// The clock past the first step's 60 s deadline, and another robot (iris-1) expires it.
    pub async fn expire_first_step(&self, id: &str) {
        self.net.advance(61);
        self.net
            .submit(
                PLANNER_CHAINCODE,
                &robot("iris-1"),
                planner::EXPIRE_TASK,
                &[id, "0"],
            )
            .await
            .result
            .unwrap();
    }

    pub async fn query(&self, function: &str, args: &[&str]) -> Value {
        self.net
            .submit(PLANNER_CHAINCODE, &user(), function, args)
            .await
            .json()
    }

    pub async fn job(&self, id: &str) -> Value {
        self.query(planner::GET_JOB, &[id]).await
    }

    /// A robot DApp for `robot_id` (identity `caller`) on a task, once it listens; with a
    /// deadline watch when `margin` says how late it expires other robots' steps.
    pub async fn start(
        &self,
        caller: Caller,
        robot_id: &str,
        state: &Path,
        executor: Arc<dyn Executor>,
        grace: Duration,
        margin: Option<Duration>,
    ) -> Running {
        let channel = Arc::new(MemoryChannel::new(
            self.net.clone(),
            self.events.clone(),
            caller,
        ));
        let ledger = Arc::new(ChannelRobotLedger::new(
            channel.clone(),
            ORACLE_CHAINCODE,
            PLANNER_CHAINCODE,
        ));
        let mut dapp = RobotDapp::new(ledger, executor, robot_id, state, grace);
        // The DApp opens two streams, and its watch two more.
        let mut streams = 2;
        if let Some(margin) = margin {
            dapp = dapp.with_deadline_watch(margin);
            streams = 4;
        }
        let (stop, shutdown) = watch::channel(false);
        let task = tokio::spawn(async move { dapp.run(shutdown).await });
        wait_until("the DApp listens", async || {
            channel.streams_opened() >= streams
        })
        .await;
        Running {
            channel,
            stop,
            task,
        }
    }

    /// A [`Recorder`] that takes `step` per step, and robot `robot_id`'s DApp running it.
    pub async fn start_recorded(&self, robot_id: &str, step: Duration) -> (Arc<Recorder>, Running) {
        let recorder = Recorder::new(step);
        let dapp = self.start_robot(robot_id, recorder.clone(), GRACE).await;
        (recorder, dapp)
    }

    /// [`Fleet::start`] as robot `robot_id` of the paper's fleet, in its state folder.
    pub async fn start_robot(
        &self,
        robot_id: &str,
        executor: Arc<dyn Executor>,
        grace: Duration,
    ) -> Running {
        let state = self.state(robot_id);
        self.start(robot(robot_id), robot_id, &state, executor, grace, None)
            .await
    }
}

/// A DApp on a task.
pub struct Running {
    /// The DApp's view of the channel (faults, cuts).
    pub channel: Arc<MemoryChannel>,
    pub stop: watch::Sender<bool>,
    pub task: JoinHandle<std::io::Result<()>>,
}

impl Running {
    /// Kills it at once, wherever it is (like kill -9).
    pub async fn abort(self) {
        self.task.abort();
        assert!(self.task.await.unwrap_err().is_cancelled());
    }

    /// Asks it to stop and waits for it.
    pub async fn shutdown(self) {
        self.stop.send(true).unwrap();
        tokio::time::timeout(Duration::from_secs(10), self.task)
            .await
            .expect("the DApp stops")
            .unwrap()
            .unwrap();
    }
}

/// Polls `condition` every 10 ms for up to 10 s.
pub async fn wait_until(what: &str, mut condition: impl AsyncFnMut() -> bool) {
    for _ in 0..1000 {
        if condition().await {
            return;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    panic!("timed out waiting until {what}");
}

pub async fn wait_for_status(fleet: &Fleet, id: &str, status: &str) -> Value {
    let mut last = Value::Null;
    wait_until(&format!("job {id} is {status}"), async || {
        last = fleet.job(id).await;
        last["status"] == status
    })
    .await;
    last
}

/// One run of the recording executor.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Run {
    pub robot_id: String,
    pub request_id: String,
    pub step_index: usize,
    pub resumed: bool,
    pub finished: bool,
}

/// An executor that records its runs, takes `duration` per step, and holds the steps whose
/// index is in its held set until they are released.
pub struct Recorder {
    runs: Mutex<Vec<Run>>,
    held: watch::Sender<BTreeSet<usize>>,
    duration: Duration,
}

impl Recorder {
    pub fn new(duration: Duration) -> Arc<Recorder> {
        Arc::new(Recorder {
            runs: Mutex::new(Vec::new()),
            held: watch::channel(BTreeSet::new()).0,
            duration,
        })
    }

    pub fn hold(&self, step_index: usize) {
        self.held.send_modify(|h| {
            h.insert(step_index);
        });
    }

    pub fn release(&self, step_index: usize) {
        self.held.send_modify(|h| {
            h.remove(&step_index);
        });
    }

    pub fn runs(&self) -> Vec<Run> {
        self.runs.lock().unwrap().clone()
    }

    /// Runs of one step: (started, finished).
    pub fn count(&self, request_id: &str, step_index: usize) -> (usize, usize) {
        let runs = self.runs();
        let of: Vec<_> = runs
            .iter()
            .filter(|r| r.request_id == request_id && r.step_index == step_index)
            .collect();
        (of.len(), of.iter().filter(|r| r.finished).count())
    }
}

#[async_trait]
impl Executor for Recorder {
    async fn execute(&self, step: &Step) -> StepOutcome {
        let index = {
            let mut runs = self.runs.lock().unwrap();
            runs.push(Run {
                robot_id: step.robot_id.clone(),
                request_id: step.request_id.clone(),
                step_index: step.step_index,
                resumed: step.resumed,
                finished: false,
            });
            runs.len() - 1
        };
        let mut held = self.held.subscribe();
        let _ = held.wait_for(|h| !h.contains(&step.step_index)).await;
        tokio::time::sleep(self.duration).await;
        self.runs.lock().unwrap()[index].finished = true;
        StepOutcome::Completed {
            result: json!({"by": step.robot_id, "skill": step.skill}),
        }
    }
}

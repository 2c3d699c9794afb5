//! A virtual VDA 5050 fleet beside the live network: Mosquitto on loopback with a password file
//! and per-vehicle ACL (`tests/vda5050/broker.sh`), one vda-5050-lib virtual vehicle process per
//! robot instance (`vehicle.js`), and an observer that records every order and instant action
//! published and checks it against the VDA 5050 2.0 schemas (`observe.js`). Everything is
//! stopped by PID when dropped. Needs `node` and `npm ci` in `tests/vda5050` (tests/run does).

use crate::pipeline::ROBOTS;
use crate::{free_port, repo_dir, Service};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How much faster than real time the virtual vehicles drive and act.
pub const TIME_LAPSE: &str = "20";

pub struct Fleet {
    pub dir: tempfile::TempDir,
    pub url: String,
    pub port: u16,
    pub vehicles: BTreeMap<String, Service>,
    observer: Service,
    vehicle_runs: usize,
}

fn harness() -> PathBuf {
    let dir = repo_dir().join("tests/vda5050");
    assert!(
        dir.join("node_modules/vda-5050-lib").is_dir(),
        "the virtual fleet is not installed: npm ci --prefix {} (tests/run does)",
        dir.display()
    );
    dir
}

pub fn catalog() -> PathBuf {
    repo_dir().join("crates/plan/catalog/skillchain-rtd.json")
}

/// Waits until `service`'s log has `line`, or panics with the log.
fn wait_for_line(service: &Service, line: &str) {
    let started = Instant::now();
    while !service.log_text().contains(line) {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{} never said {line:?}: {}",
            service.name,
            service.log_text()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn password_file(dir: &Path, robot: &str) -> PathBuf {
    dir.join(format!("master-{robot}.password"))
}

/// `tests/vda5050/broker.sh start|stop` on the broker folder `dir`.
fn broker_sh(dir: &Path, port: u16, command: &str) {
    let mut args = vec![
        harness().join("broker.sh").to_str().unwrap().to_string(),
        command.to_string(),
        dir.to_str().unwrap().to_string(),
    ];
    if command == "start" {
        args.extend([port.to_string(), catalog().to_str().unwrap().to_string()]);
    }
    let out = std::process::Command::new("bash")
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "broker.sh {command}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

impl Fleet {
    /// The broker, the observer and a vehicle per robot instance, each with its `extra`
    /// arguments (e.g. `--fail Paint`).
    pub fn start(extra: &[(&str, &[&str])]) -> Fleet {
        let dir = tempfile::tempdir().unwrap();
        let port = free_port();
        let url = format!("mqtt://127.0.0.1:{port}");
        broker_sh(dir.path(), port, "start");
        let credentials = dir.path().join("credentials.json");
        let all: Value = serde_json::from_slice(&std::fs::read(&credentials).unwrap()).unwrap();
        for robot in ROBOTS {
            use std::os::unix::fs::OpenOptionsExt;
            let mut file = std::fs::OpenOptions::new()
                .write(true)
                .create(true)
                .truncate(true)
                .mode(0o600)
                .open(password_file(dir.path(), robot))
                .unwrap();
            let password = all[format!("master-{robot}")].as_str().unwrap();
            std::io::Write::write_all(&mut file, password.as_bytes()).unwrap();
        }
        let observer = Service::start(
            "observer",
            Path::new("node"),
            &[
                harness().join("observe.js").to_str().unwrap(),
                "--broker",
                &url,
                "--credentials",
                credentials.to_str().unwrap(),
            ],
            &dir.path().join("observer.log"),
        );
        wait_for_line(&observer, "{\"ready\":true}");
        let mut fleet = Fleet {
            dir,
            url,
            port,
            vehicles: BTreeMap::new(),
            observer,
            vehicle_runs: 0,
        };
        for robot in ROBOTS {
            let args = extra
                .iter()
                .filter(|(r, _)| *r == robot)
                .flat_map(|(_, a)| a.iter().copied())
                .collect::<Vec<_>>();
            fleet.start_vehicle(robot, &args);
        }
        fleet
    }

    /// `broker.sh start|stop` on this fleet's broker (a restart keeps its credentials).
    pub fn broker(&self, command: &str) {
        broker_sh(self.dir.path(), self.port, command);
    }

    /// (Re)starts the virtual vehicle of `robot`, online once this returns.
    pub fn start_vehicle(&mut self, robot: &str, extra: &[&str]) {
        self.vehicle_runs += 1;
        let credentials = self.dir.path().join("credentials.json");
        let mut args = vec![
            harness().join("vehicle.js").to_str().unwrap().to_string(),
            "--catalog".into(),
            catalog().to_str().unwrap().into(),
            "--robot".into(),
            robot.into(),
            "--broker".into(),
            self.url.clone(),
            "--credentials".into(),
            credentials.to_str().unwrap().into(),
            "--time-lapse".into(),
            TIME_LAPSE.into(),
        ];
        args.extend(extra.iter().map(|a| a.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let log = self
            .dir
            .path()
            .join(format!("vehicle-{robot}.run{}.log", self.vehicle_runs));
        let vehicle = Service::start(&format!("vehicle {robot}"), Path::new("node"), &args, &log);
        wait_for_line(&vehicle, &format!("ready {robot}"));
        self.vehicles.insert(robot.to_string(), vehicle);
    }

    /// The arguments that make `robot`'s DApp drive its vehicle.
    pub fn dapp_args(&self, robot: &str) -> Vec<String> {
        [
            "--executor",
            "vda5050",
            "--mqtt",
            &self.url,
            "--mqtt-username",
            &format!("master-{robot}"),
            "--mqtt-password-file",
            password_file(self.dir.path(), robot).to_str().unwrap(),
            "--catalog",
            catalog().to_str().unwrap(),
        ]
        .map(String::from)
        .to_vec()
    }

    /// Every robot's [`Fleet::dapp_args`], as `Setup::robot_args_of` takes them.
    pub fn all_dapp_args(&self) -> BTreeMap<String, Vec<String>> {
        ROBOTS
            .iter()
            .map(|r| (r.to_string(), self.dapp_args(r)))
            .collect()
    }

    /// Every order and instant action published so far, as the observer recorded it
    /// (`{"topic", "at", "valid", "error"?, "message"}`).
    pub fn published(&self) -> Vec<Value> {
        self.heard()
            .into_iter()
            .filter(|v| v.get("message").is_some())
            .collect()
    }

    /// Every message the observer heard so far: [`Fleet::published`]'s, and the vehicles' state
    /// and connection messages (`{"topic", "at", "vehicle": {orderId, driving, nodes, actions}}`).
    pub fn heard(&self) -> Vec<Value> {
        self.observer
            .log_text()
            .lines()
            .filter_map(|l| serde_json::from_str::<Value>(l).ok())
            .filter(|v| v.get("topic").is_some())
            .collect()
    }

    /// Publishes `payload` on `topic` as MQTT user `user` (a vehicle's own credentials), as a
    /// faulty or hostile device in the field would.
    pub fn inject(&self, user: &str, topic: &str, payload: &str) {
        let credentials = self.dir.path().join("credentials.json");
        let out = std::process::Command::new("node")
            .arg(harness().join("observe.js"))
            .args(["--broker", &self.url, "--credentials"])
            .arg(&credentials)
            .args(["--as", user, "--inject", topic, "--payload", payload])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "inject: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    pub fn logs(&self) -> String {
        self.vehicles
            .values()
            .chain(std::iter::once(&self.observer))
            .map(|s| format!("--- {}:\n{}", s.name, s.log_text()))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        for v in self.vehicles.values_mut() {
            v.stop(Duration::from_secs(5));
        }
        self.observer.stop(Duration::from_secs(5));
        self.broker("stop");
    }
}

/// The `p`-th percentile (0–100) of `values`, nearest rank.
pub fn percentile(values: &[u64], p: usize) -> u64 {
    let mut sorted = values.to_vec();
    sorted.sort_unstable();
    if sorted.is_empty() {
        return 0;
    }
    let rank = (p * sorted.len()).div_ceil(100).max(1);
    sorted[rank - 1]
}

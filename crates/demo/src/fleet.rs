//! The demo's virtual VDA 5050 fleet (`skillchain demo --robots vda5050`): Eclipse Mosquitto on
//! loopback with a password file and a per-vehicle ACL (`tests/vda5050/broker.sh`) and one
//! vda-5050-lib virtual vehicle per robot instance (`tests/vda5050/vehicle.js`), each a child
//! process tracked by its PID and stopped by it when the fleet is dropped (vehicles first, then
//! the broker). Each robot's executor is then the VDA 5050 master control of its vehicle.

use anyhow::{bail, Context, Result};
use skillchain_plan::catalog::SKILLCHAIN_RTD_CATALOG_JSON;
use skillchain_robot_dapp::vda5050::executor::Vda5050;
use skillchain_robot_dapp::vda5050::link::{BrokerUrl, MqttConfig};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How much faster than real time the virtual vehicles drive and act.
const TIME_LAPSE: &str = "20";
/// How long a vehicle whose connection broke may take to be ONLINE again.
pub const VEHICLE_GRACE: Duration = Duration::from_secs(5);
/// How long a vehicle may take to come online.
const READY_WAIT: Duration = Duration::from_secs(30);

pub struct VirtualFleet {
    harness: PathBuf,
    /// The broker's folder: its config, password file, ACL, the clients' credentials, logs.
    dir: PathBuf,
    url: BrokerUrl,
    credentials: serde_json::Value,
    vehicles: Vec<Child>,
}

impl VirtualFleet {
    /// The broker and a vehicle per robot of `robots`, online once this returns; everything in
    /// `dir`. Installs the harness's packages (`npm ci`, pinned by its lockfile) the first time.
    pub fn start(repo: &Path, dir: &Path, robots: &[&String]) -> Result<VirtualFleet> {
        let harness = repo.join("tests/vda5050");
        let catalog = repo.join("crates/plan/catalog/skillchain-rtd.json");
        for tool in ["mosquitto", "node", "npm"] {
            if which(tool).is_none() {
                bail!("--robots vda5050 needs {tool} (bash scripts/ensure-tools.sh installs Mosquitto, Node.js and npm)");
            }
        }
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
        if !harness.join("node_modules/vda-5050-lib").is_dir() {
            run(
                Command::new("npm")
                    .args([
                        "ci",
                        "--no-audit",
                        "--no-fund",
                        "--loglevel=error",
                        "--prefix",
                    ])
                    .arg(&harness),
                &dir.join("npm-ci.log"),
            )?;
        }
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .context("a free loopback port")?
            .port();
        run(
            Command::new("bash")
                .arg(harness.join("broker.sh"))
                .arg("start")
                .arg(dir)
                .arg(port.to_string())
                .arg(&catalog),
            &dir.join("broker-start.log"),
        )?;
        let credentials_file = dir.join("credentials.json");
        let credentials: serde_json::Value = serde_json::from_slice(
            &std::fs::read(&credentials_file)
                .with_context(|| format!("{}", credentials_file.display()))?,
        )?;
        let url: BrokerUrl = format!("mqtt://127.0.0.1:{port}")
            .parse()
            .map_err(anyhow::Error::msg)?;
        let mut fleet = VirtualFleet {
            harness,
            dir: dir.to_path_buf(),
            url,
            credentials,
            vehicles: Vec::new(),
        };
        for robot in robots {
            let log = dir.join(format!("vehicle-{robot}.log"));
            let out = std::fs::File::create(&log).with_context(|| format!("{}", log.display()))?;
            let child = Command::new("node")
                .arg(fleet.harness.join("vehicle.js"))
                .arg("--catalog")
                .arg(&catalog)
                .args(["--robot", robot, "--broker"])
                .arg(format!("mqtt://127.0.0.1:{port}"))
                .arg("--credentials")
                .arg(&credentials_file)
                .args(["--time-lapse", TIME_LAPSE])
                .stdin(Stdio::null())
                .stdout(out.try_clone()?)
                .stderr(out)
                .spawn()
                .context("cannot start node")?;
            fleet.vehicles.push(child);
            let started = Instant::now();
            while !std::fs::read_to_string(&log)
                .unwrap_or_default()
                .contains(&format!("ready {robot}"))
            {
                let exited = fleet
                    .vehicles
                    .last_mut()
                    .and_then(|c| c.try_wait().ok().flatten());
                if exited.is_some() || started.elapsed() > READY_WAIT {
                    bail!(
                        "the virtual vehicle of {robot} did not come online; see {}",
                        log.display()
                    );
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        Ok(fleet)
    }

    /// Where the broker listens.
    pub fn url(&self) -> String {
        format!("mqtt://{}:{}", self.url.host, self.url.port)
    }

    /// The master control of `robot`'s vehicle, its factsheet checked against the catalog.
    pub async fn executor(&self, robot: &str) -> Result<Vda5050> {
        let user = format!("master-{robot}");
        let password = self.credentials[&user]
            .as_str()
            .with_context(|| format!("no credentials for {user} in {}", self.dir.display()))?;
        let config = MqttConfig {
            url: self.url.clone(),
            credentials: Some((user, password.to_string())),
            ca: None,
            client_id: format!("skillchain-{robot}"),
        };
        let executor =
            Vda5050::over_mqtt(SKILLCHAIN_RTD_CATALOG_JSON, robot, &config, VEHICLE_GRACE)
                .map_err(anyhow::Error::msg)?;
        executor
            .check_factsheet()
            .await
            .map_err(anyhow::Error::msg)?;
        Ok(executor)
    }
}

impl Drop for VirtualFleet {
    fn drop(&mut self) {
        for vehicle in &mut self.vehicles {
            let _ = Command::new("kill")
                .args(["-TERM", &vehicle.id().to_string()])
                .status();
            let started = Instant::now();
            while vehicle.try_wait().ok().flatten().is_none() {
                if started.elapsed() > Duration::from_secs(5) {
                    let _ = vehicle.kill();
                    let _ = vehicle.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        let _ = Command::new("bash")
            .arg(self.harness.join("broker.sh"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

/// `command`, its output to `log`; on failure, the log's end.
fn run(command: &mut Command, log: &Path) -> Result<()> {
    let out = std::fs::File::create(log).with_context(|| format!("{}", log.display()))?;
    let status = command
        .stdin(Stdio::null())
        .stdout(out.try_clone()?)
        .stderr(out)
        .status()
        .with_context(|| format!("cannot run {command:?}"))?;
    if !status.success() {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        bail!("{command:?} failed ({status}): {}", text.trim_end());
    }
    Ok(())
}

fn which(tool: &str) -> Option<PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|dir| Path::new(dir).join(tool))
        .find(|p| p.is_file())
}

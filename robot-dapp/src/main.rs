//! `robot-dapp`: one robot instance's DApp on a Fabric network (see the crate docs and README).

use anyhow::{bail, Context};
use clap::Parser;
use skillchain_api::identity::caller_from_certificate;
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{ConnectionFile, FabricClient};
use skillchain_robot_dapp::dapp::RobotDapp;
use skillchain_robot_dapp::executor::{
    parse_duration, Command, Executor, Simulated, SkillDuration,
};
use skillchain_robot_dapp::seam::ChannelRobotLedger;
use skillchain_robot_dapp::vda5050::executor::Vda5050;
use skillchain_robot_dapp::vda5050::link::{BrokerUrl, MqttConfig};
use skillchain_robot_dapp::vda5050::service::{follow_connection, FabricAvailability};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "robot-dapp",
    version,
    about = "SkillChain robot DApp: executes the steps the planner assigns to one robot instance and reports them"
)]
struct Cli {
    /// The robot identity's connection file (peer endpoint, TLS CA, MSP ID, cert, key).
    #[arg(long, env = "SKILLCHAIN_CONNECTION")]
    connection: PathBuf,
    /// The robot id; must match the certificate's `skillchain.robot` attribute (the default).
    #[arg(long, env = "SKILLCHAIN_ROBOT_ID")]
    robot_id: Option<String>,
    /// Folder for the journal and the event checkpoints, one per robot [default: state/ROBOT_ID].
    #[arg(long, env = "SKILLCHAIN_STATE_DIR")]
    state_dir: Option<PathBuf>,
    #[arg(long, env = "SKILLCHAIN_CHANNEL", default_value = "skillchain")]
    channel: String,
    #[arg(long, env = "SKILLCHAIN_ORACLE_CHAINCODE", default_value = ORACLE_CHAINCODE)]
    oracle_chaincode: String,
    #[arg(long, env = "SKILLCHAIN_PLANNER_CHAINCODE", default_value = PLANNER_CHAINCODE)]
    planner_chaincode: String,
    /// Simulated duration of one skill, SKILL=DURATION (e.g. Navigate=2s); repeatable.
    #[arg(long = "duration", value_name = "SKILL=DURATION")]
    durations: Vec<SkillDuration>,
    /// Simulated duration of the other skills.
    #[arg(long, default_value = "1s", value_parser = parse_duration)]
    default_duration: Duration,
    /// Run this shell command for each step instead of simulating it; the step is in its
    /// environment (SKILLCHAIN_REQUEST_ID, SKILLCHAIN_STEP_INDEX, SKILLCHAIN_ROBOT_ID,
    /// SKILLCHAIN_ROBOT_TYPE, SKILLCHAIN_SKILL, SKILLCHAIN_PLAN, SKILLCHAIN_RESUMED, …);
    /// exit 0 completes it, anything else fails it with the stderr tail.
    #[arg(long, value_name = "CMD", conflicts_with_all = ["durations"])]
    exec: Option<String>,
    /// How steps are executed: simulated durations (`--duration`), or `vda5050`: each step is a
    /// VDA 5050 order to the robot's vehicle over MQTT (`--mqtt`, `--catalog`).
    #[arg(long, value_enum, default_value = "simulated", conflicts_with = "exec")]
    executor: ExecutorKind,
    /// The vehicles' MQTT broker: mqtt://HOST[:PORT] or mqtts://HOST[:PORT] (TLS, `--mqtt-ca`).
    #[arg(long, env = "SKILLCHAIN_MQTT_URL", value_name = "URL")]
    mqtt: Option<BrokerUrl>,
    #[arg(long, env = "SKILLCHAIN_MQTT_USERNAME")]
    mqtt_username: Option<String>,
    /// File holding the MQTT password (mode 0600); else SKILLCHAIN_MQTT_PASSWORD.
    #[arg(long, env = "SKILLCHAIN_MQTT_PASSWORD_FILE")]
    mqtt_password_file: Option<PathBuf>,
    /// PEM file of the CA that signed the broker's certificate (mqtts).
    #[arg(long, env = "SKILLCHAIN_MQTT_CA")]
    mqtt_ca: Option<PathBuf>,
    /// The catalog file the fleet was registered from: its site map (nodes, vehicles, skill
    /// actions) and conditions ground each step (vda5050).
    #[arg(long, env = "SKILLCHAIN_CATALOG")]
    catalog: Option<PathBuf>,
    /// How long a vehicle whose connection broke during a step may take to be ONLINE again
    /// before the step fails (vda5050).
    #[arg(long, default_value = "5s", value_parser = parse_duration)]
    vehicle_reconnect_grace: Duration,
    /// On SIGTERM, how long a step under way may take to finish before it is interrupted.
    #[arg(long, default_value = "30s", value_parser = parse_duration)]
    grace: Duration,
    /// Expire a step another robot left this long past its deadline (ExpireTask), so that a
    /// robot gone for good does not hold its job forever.
    #[arg(long, default_value = "5s", value_parser = parse_duration)]
    deadline_margin: Duration,
    /// Leave other robots' overdue steps alone.
    #[arg(long)]
    no_deadline_watch: bool,
    /// Log JSON lines instead of text.
    #[arg(long)]
    json_logs: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ExecutorKind {
    Simulated,
    Vda5050,
}

/// The MQTT password: from a file only its owner can read, or the environment.
fn mqtt_password(file: Option<&Path>) -> anyhow::Result<Option<String>> {
    let Some(file) = file else {
        return Ok(std::env::var("SKILLCHAIN_MQTT_PASSWORD").ok());
    };
    let mode = std::fs::metadata(file)
        .with_context(|| format!("--mqtt-password-file {}", file.display()))?
        .permissions()
        .mode();
    if mode & 0o077 != 0 {
        bail!(
            "--mqtt-password-file {}: mode {:o} lets others read it; chmod 600 it",
            file.display(),
            mode & 0o777
        );
    }
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("--mqtt-password-file {}", file.display()))?;
    Ok(Some(text.trim_end_matches(['\n', '\r']).to_string()))
}

/// The vda5050 executor of `robot` (and its vehicle's connection, to follow on the ledger).
fn vda5050(cli: &Cli, robot: &str) -> anyhow::Result<Vda5050> {
    let url = cli
        .mqtt
        .clone()
        .context("--executor vda5050 needs --mqtt URL")?;
    let path = cli
        .catalog
        .as_deref()
        .context("--executor vda5050 needs --catalog FILE (with a siteMap)")?;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("--catalog {}", path.display()))?;
    let password = mqtt_password(cli.mqtt_password_file.as_deref())?;
    let credentials = match (&cli.mqtt_username, password) {
        (Some(user), Some(password)) => Some((user.clone(), password)),
        (None, None) => None,
        _ => bail!("give the MQTT username and password together (--mqtt-username, --mqtt-password-file or SKILLCHAIN_MQTT_PASSWORD)"),
    };
    let config = MqttConfig {
        url,
        credentials,
        ca: cli.mqtt_ca.clone(),
        client_id: format!("skillchain-{robot}"),
    };
    Vda5050::over_mqtt(&text, robot, &config, cli.vehicle_reconnect_grace)
        .map_err(|e| anyhow::anyhow!("--executor vda5050 with --catalog {}: {e}", path.display()))
}

/// The robot id the certificate speaks for, checked against `--robot-id`.
fn robot_id(connection: &ConnectionFile, given: Option<String>) -> anyhow::Result<String> {
    let pem = connection.certificate()?;
    let caller = caller_from_certificate(&connection.msp_id, &pem)
        .map_err(|e| anyhow::anyhow!("certificate {}: {e}", connection.cert_path.display()))?;
    match (caller.robot(), given) {
        (Some(own), Some(given)) if own != given => bail!(
            "--robot-id {given}: the certificate {} speaks for robot {own}",
            connection.cert_path.display()
        ),
        (Some(own), _) => Ok(own.to_string()),
        (None, _) => bail!(
            "certificate {} has no skillchain.robot attribute, so the planner would refuse its reports; enroll the robot identity with skillchain.robot=<robotId>:ecert",
            connection.cert_path.display()
        ),
    }
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    skillchain_client::service::init_logs(cli.json_logs);
    let connection =
        ConnectionFile::load(&cli.connection).map_err(|e| anyhow::anyhow!("--connection: {e}"))?;
    let robot = robot_id(&connection, cli.robot_id.clone())?;
    let state_dir = cli
        .state_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("state").join(&robot));
    let client = FabricClient::connect(&connection, &cli.channel).await?;
    let (shutdown, signals) = skillchain_client::service::shutdown_on_termination("stopping");
    let mut connection_watch = None;
    let executor: Arc<dyn Executor> = match (&cli.exec, cli.executor) {
        (Some(command), _) => Arc::new(Command::new(command)),
        (None, ExecutorKind::Simulated) => {
            Arc::new(Simulated::new(&cli.durations, cli.default_duration))
        }
        (None, ExecutorKind::Vda5050) => {
            let executor = vda5050(&cli, &robot)?;
            executor
                .check_factsheet()
                .await
                .map_err(anyhow::Error::msg)?;
            let availability = FabricAvailability {
                client: client.clone(),
                planner: cli.planner_chaincode.clone(),
            };
            let (view, robot, shutdown) = (executor.view(), robot.clone(), shutdown.clone());
            let grace = cli.vehicle_reconnect_grace;
            connection_watch = Some(tokio::spawn(async move {
                follow_connection(view, &availability, &robot, grace, shutdown).await
            }));
            Arc::new(executor)
        }
    };
    let ledger = ChannelRobotLedger::new(
        Arc::new(client),
        &cli.oracle_chaincode,
        &cli.planner_chaincode,
    );
    let mut dapp = RobotDapp::new(Arc::new(ledger), executor, &robot, &state_dir, cli.grace);
    if !cli.no_deadline_watch {
        dapp = dapp.with_deadline_watch(cli.deadline_margin);
    }
    let how = match (&cli.exec, cli.executor) {
        (Some(command), _) => command.clone(),
        (None, ExecutorKind::Simulated) => "(simulated)".into(),
        (None, ExecutorKind::Vda5050) => format!(
            "(vda5050 over {})",
            cli.mqtt
                .as_ref()
                .map_or(String::new(), |u| format!("{}:{}", u.host, u.port))
        ),
    };
    tracing::info!(robot_id = %robot, state_dir = %state_dir.display(), exec = %how, "robot DApp started");
    let result = dapp.run(shutdown).await;
    signals.abort();
    if let Some(watch) = connection_watch {
        watch.abort();
    }
    result.with_context(|| format!("state folder {}", state_dir.display()))
}

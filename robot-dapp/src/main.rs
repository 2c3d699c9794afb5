//! `robot-dapp`: one robot instance's DApp on a Fabric network (see the crate docs and README).

use anyhow::{bail, Context};
use clap::Parser;
use skillchain_chaincode::identity::caller_from_certificate;
use skillchain_client::{ConnectionFile, FabricClient};
use skillchain_robot_dapp::dapp::RobotDapp;
use skillchain_robot_dapp::executor::{
    parse_duration, Command, Executor, Simulated, SkillDuration,
};
use skillchain_robot_dapp::fabric::FabricRobotLedger;
use std::path::PathBuf;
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
    #[arg(long, env = "SKILLCHAIN_ORACLE_CHAINCODE", default_value = "oracle")]
    oracle_chaincode: String,
    #[arg(long, env = "SKILLCHAIN_PLANNER_CHAINCODE", default_value = "planner")]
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
    let robot = robot_id(&connection, cli.robot_id)?;
    let state_dir = cli
        .state_dir
        .unwrap_or_else(|| PathBuf::from("state").join(&robot));
    let executor: Arc<dyn Executor> = match &cli.exec {
        Some(command) => Arc::new(Command::new(command)),
        None => Arc::new(Simulated::new(&cli.durations, cli.default_duration)),
    };
    let client = FabricClient::connect(&connection, &cli.channel).await?;
    let ledger = FabricRobotLedger::new(client, &cli.oracle_chaincode, &cli.planner_chaincode);
    let mut dapp = RobotDapp::new(Arc::new(ledger), executor, &robot, &state_dir, cli.grace);
    if !cli.no_deadline_watch {
        dapp = dapp.with_deadline_watch(cli.deadline_margin);
    }
    tracing::info!(robot_id = %robot, state_dir = %state_dir.display(), exec = cli.exec.as_deref().unwrap_or("(simulated)"), "robot DApp started");
    let (stop, shutdown) = tokio::sync::watch::channel(false);
    let signals = tokio::spawn(async move {
        skillchain_client::service::terminated().await;
        tracing::info!("termination requested");
        let _ = stop.send(true);
    });
    let result = dapp.run(shutdown).await;
    signals.abort();
    result.with_context(|| format!("state folder {}", state_dir.display()))
}

//! The `skillchain` command's arguments (clap): every command, its options and their defaults.

use clap::{Parser, Subcommand, ValueEnum};
use skillchain_api::committee::OracleMode;
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_commands::seam::Chaincodes;
use skillchain_eval::{plots, simulate, Method};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "skillchain",
    version,
    about = "Decentralized LLM-planned multi-robot work: submit and follow intents on the SkillChain ledger, inspect robots and reputations; offline evaluation, simulation, demo"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

/// The skill catalog, an option of the offline commands only.
#[derive(clap::Args)]
pub(crate) struct CatalogArg {
    /// Skill catalog (JSON); the paper's fleet when omitted.
    #[arg(long = "catalog", value_name = "FILE")]
    pub(crate) path: Option<PathBuf>,
    /// Leave out the catalog's skill conditions: every plan is feasible, as in the paper's
    /// oracle (which reproduces the paper's files exactly).
    #[arg(long)]
    pub(crate) no_conditions: bool,
}

/// Where the ledger commands find the network: options of the ledger commands only (global so
/// that `intent`'s subcommands take them too).
#[derive(clap::Args)]
pub(crate) struct LedgerArgs {
    /// Connection file of the identity to act as (peer endpoint, TLS CA, MSP ID, certificate,
    /// key; one per identity, as fabric-network/ writes them). Needed by the ledger commands.
    #[arg(
        long,
        global = true,
        env = "SKILLCHAIN_CONNECTION",
        value_name = "FILE"
    )]
    pub(crate) connection: Option<PathBuf>,
    #[arg(
        long,
        global = true,
        env = "SKILLCHAIN_CHANNEL",
        default_value = "skillchain"
    )]
    pub(crate) channel: String,
    #[arg(
        long,
        global = true,
        env = "SKILLCHAIN_ORACLE_CHAINCODE",
        default_value = ORACLE_CHAINCODE
    )]
    pub(crate) oracle_chaincode: String,
    #[arg(
        long,
        global = true,
        env = "SKILLCHAIN_PLANNER_CHAINCODE",
        default_value = PLANNER_CHAINCODE
    )]
    pub(crate) planner_chaincode: String,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    #[command(flatten)]
    Ledger(LedgerCommand),
    /// A web console on the ledger, live: the intents (and a form to submit one), each intent's
    /// vote and job, the robots at work, the reputations and the latest blocks.
    Console {
        /// Where to serve. Loopback by default: whoever reaches the console acts as its identity.
        #[arg(long, value_name = "ADDRESS", default_value = "127.0.0.1:8080")]
        listen: std::net::SocketAddr,
        /// The identity to act as, ORG/NAME in the network's state folder
        /// ($SKILLCHAIN_NETWORK_DIR, default out/network) [default: users/user1, or
        /// --connection when given].
        #[arg(long, value_name = "ORG/NAME")]
        identity: Option<String>,
        /// Also answer to this host name (repeatable): the console refuses any request whose
        /// Host is not the listen address (on loopback also localhost), so that a site rebinding
        /// its name to this address cannot act as the console's identity. NAME or NAME:PORT.
        #[arg(long = "allow-host", value_name = "NAME", value_parser = parse_allowed_host)]
        allow_host: Vec<String>,
        #[command(flatten)]
        ledger: LedgerArgs,
    },
    /// Run the oracle round by round over model outputs and write the paper's result files.
    Eval {
        /// Tasks CSV: ID,Task,Decomposition (the decomposition is the ground truth).
        #[arg(long, value_name = "FILE")]
        tasks: PathBuf,
        /// Folder with one llm_<model>.csv per provider (ID,Task,Decomposition,Latency).
        #[arg(long, value_name = "DIR")]
        outputs: PathBuf,
        #[arg(long, value_enum, default_value_t = Method::Lcs)]
        method: Method,
        /// Where to write pairwise_<method>/ and similarity_<method>.csv.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Also draw the paper's figures (PNG and SVG) with their tables (README.md) into DIR.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// The task whose pairwise matrices are drawn (the first task when it is not evaluated).
        #[arg(long, value_name = "ID", default_value = plots::DEFAULT_HEATMAP_TASK)]
        heatmap_task: String,
        #[command(flatten)]
        sbert: SbertArgs,
        #[command(flatten)]
        catalog: CatalogArg,
    },
    /// Ask the providers of an oracle config (real LLMs or stand-ins) for every task, and write
    /// one llm_<provider>.csv per provider for `eval`.
    Collect {
        /// Oracle daemon config (TOML); only its providers and round deadline are used.
        #[arg(long, value_name = "FILE", env = "SKILLCHAIN_ORACLE_CONFIG")]
        config: PathBuf,
        #[arg(long, value_name = "FILE")]
        tasks: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        catalog: CatalogArg,
    },
    /// Check a plan against a catalog and the conditions of its skills: prints "feasible", or
    /// the first violated condition with its step (exit 1).
    CheckPlan {
        /// The plan, `Robot:Skill` steps separated by `;`.
        plan: String,
        #[command(flatten)]
        catalog: CatalogArg,
    },
    /// Write llm_<NAME>.csv files answered by simulated providers (marked as simulated).
    Simulate {
        #[arg(long, value_name = "FILE")]
        tasks: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// NAME=PERSONA[:options], repeatable. PERSONA is benign or adversarial; options:
        /// error=RATE (benign), latency=MS (median), sigma=SPREAD.
        #[arg(long = "provider", value_name = "NAME=PERSONA", required = true)]
        providers: Vec<simulate::ProviderArg>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        catalog: CatalogArg,
    },
    /// The whole system live: a local Fabric network, four stand-in providers (three benign, one
    /// adversarial), the oracle daemon and the robot DApps; every intent submitted, planned and
    /// executed to the end, with tables and a report in OUT/live. Run from the clone's root.
    ///
    /// --offline: no network; the providers' answers are simulated into files, every method
    /// aggregates them, and the paper's figures are drawn into OUT/plots.
    Demo(DemoArgs),
}

#[derive(clap::Args)]
pub(crate) struct DemoArgs {
    /// SkillChain-RTD's tasks: the intents and their ground truth (not needed with --intent).
    #[arg(long, value_name = "FILE", required_unless_present = "intents")]
    pub(crate) tasks: Option<PathBuf>,
    /// Submit this intent instead of the tasks (repeatable). The stand-ins answer an intent
    /// of --tasks from its ground truth and plan any other text with the catalog planner;
    /// the summary's "source" column says which.
    #[arg(long = "intent", value_name = "TEXT", conflicts_with = "offline")]
    pub(crate) intents: Vec<String>,
    /// At the end, print how to explore, keep the oracle and the robots working until Ctrl-C,
    /// and leave the network up — also when some jobs did not complete (their reasons are
    /// printed first).
    #[arg(long, conflicts_with = "offline")]
    pub(crate) keep: bool,
    /// Where the four providers come from: simulated stand-ins, or the paper's models
    /// through OpenRouter (needs OPENROUTER_API_KEY).
    #[arg(
        long,
        value_enum,
        default_value = "stand-ins",
        conflicts_with = "offline"
    )]
    pub(crate) providers: ProvidersArg,
    /// How the robots execute: simulated step times, or `vda5050`: each step a VDA 5050 order
    /// to a vda-5050-lib virtual vehicle through Mosquitto, both started (and stopped) by the
    /// demo (needs mosquitto and npm: scripts/ensure-tools.sh).
    #[arg(
        long,
        value_enum,
        default_value = "simulated",
        conflicts_with = "offline"
    )]
    pub(crate) robots: RobotsArg,
    /// committee: one oracle node per provider, each committing to its own answer before any
    /// is revealed, so no node can alter another's (no trusted aggregator). report: the
    /// paper's, one node relays every provider's answer and is trusted to do so unaltered.
    #[arg(
        long,
        value_enum,
        default_value = "committee",
        conflicts_with = "offline"
    )]
    pub(crate) oracle_mode: OracleModeArg,
    /// The offline evaluator instead of the live system.
    #[arg(long)]
    pub(crate) offline: bool,
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    pub(crate) out: PathBuf,
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    #[command(flatten)]
    pub(crate) sbert: SbertArgs,
    #[command(flatten)]
    pub(crate) catalog: CatalogArg,
}

/// The ledger commands.
#[derive(Subcommand)]
pub(crate) enum LedgerCommand {
    /// Submit, show and list intents (submitting needs a user identity).
    Intent {
        #[command(subcommand)]
        command: IntentCommand,
        #[command(flatten)]
        ledger: LedgerArgs,
    },
    /// The robot instances: type, availability, current step; `robots register` adds a fleet.
    Robots {
        #[command(subcommand)]
        command: Option<RobotsCommand>,
        #[command(flatten)]
        ledger: LedgerArgs,
    },
    /// The oracle: its mode (committee or report), quorum and phases, and which oracle node
    /// asks which provider; `oracle mode` and `oracle register` propose changes (the oracle
    /// org's admin), `oracle approve` makes one take effect (the users' admin).
    Oracle {
        #[command(subcommand)]
        command: Option<OracleCommand>,
        #[command(flatten)]
        ledger: LedgerArgs,
    },
    /// The member orgs of the contracts (the roster on the ledger) and its open changes;
    /// `members found|admit|retire` propose one as this identity's org's admin, `members
    /// approve` approves one: a change takes effect once a majority of the members, the users'
    /// org among them, approved (a founding: every org it names).
    Members {
        #[command(subcommand)]
        command: Option<MembersCommand>,
        #[command(flatten)]
        ledger: LedgerArgs,
    },
    /// Every LLM provider's on-ledger reputation and how many rounds it rests on.
    Reputation {
        #[command(flatten)]
        ledger: LedgerArgs,
    },
    /// Live tail of the events of both chaincodes, one line each, until Ctrl-C.
    Watch {
        /// Print each event as a JSON object instead (payload included as JSON).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        ledger: LedgerArgs,
    },
}

impl LedgerCommand {
    pub(crate) fn ledger_args(&self) -> &LedgerArgs {
        match self {
            LedgerCommand::Intent { ledger, .. }
            | LedgerCommand::Robots { ledger, .. }
            | LedgerCommand::Oracle { ledger, .. }
            | LedgerCommand::Members { ledger, .. }
            | LedgerCommand::Reputation { ledger }
            | LedgerCommand::Watch { ledger, .. } => ledger,
        }
    }
}

#[derive(Subcommand)]
pub(crate) enum RobotsCommand {
    /// Register (or update) a whole fleet from a catalog, as a fleet admin.
    ///
    /// Every instance listed under each robot type's "instances" gets planner RegisterRobot with
    /// its type's role and skills.
    Register {
        #[command(flatten)]
        catalog: CatalogArg,
    },
    /// Let another robot vendor register instances of this vendor's robot type
    /// (SetRobotTypeGrant), or with --revoke no longer.
    Grant {
        robot_type: String,
        /// The other vendor's MSP id, e.g. Fleet2MSP.
        msp: String,
        #[arg(long)]
        revoke: bool,
    },
}

#[derive(Subcommand)]
pub(crate) enum MembersCommand {
    /// Propose the founding roster: each org as MSP or MSP:vendor (a robot vendor), e.g.
    /// `FleetMSP:vendor UsersMSP OracleMSP`.
    Found {
        #[arg(required = true, value_name = "MSP[:vendor]")]
        members: Vec<String>,
    },
    /// Propose to admit an org.
    Admit {
        msp: String,
        /// As a robot vendor: its admin registers robots, its robots do steps.
        #[arg(long)]
        vendor: bool,
    },
    /// Propose to retire an org: a vendor's robots leave service and their steps go back to
    /// the other instances of their types.
    Retire { msp: String },
    /// Approve the open change about SUBJECT (an MSP id, or `founding`).
    Approve { subject: String },
    /// Withdraw this org's open change about SUBJECT.
    Withdraw { subject: String },
}

#[derive(Subcommand)]
pub(crate) enum OracleCommand {
    /// Propose the oracle mode for requests submitted from then on (SetOracleMode, in effect
    /// once the users' admin approves: `oracle approve mode`).
    ///
    /// committee: no trusted aggregator, one oracle node per provider, commit then reveal.
    /// report: the paper's, one node reports every provider's answer and is trusted to relay
    /// them unaltered.
    Mode {
        #[arg(value_enum)]
        mode: OracleModeArg,
        /// Committee nodes whose reveals a plan needs [default: 2f+1 of the 3f+1 nodes].
        #[arg(long, value_name = "N")]
        quorum: Option<usize>,
        /// Seconds the committee has to commit [default: 60].
        #[arg(long, value_name = "SECONDS")]
        commit_seconds: Option<u64>,
        /// Seconds it has to reveal, counted from the commit deadline [default: 60].
        #[arg(long, value_name = "SECONDS")]
        reveal_seconds: Option<u64>,
    },
    /// Approve, as the users' admin, the oracle org's admin's pending change about SUBJECT
    /// (`mode`, or `provider:NAME`; `skillchain oracle` lists them): it takes effect now.
    Approve { subject: String },
    /// Reject, as the users' admin, the pending change about SUBJECT.
    Reject {
        subject: String,
        #[arg(long)]
        reason: String,
    },
    /// Bind a provider (and the model it runs) to the oracle node that answers for it
    /// (RegisterOracle, in effect once the users' admin approves); in committee mode a node
    /// serves one provider.
    Register {
        /// The oracle node's identity (its certificate's enrollment id, e.g. oracle2).
        node: String,
        /// The provider's name, as the node's oracle.toml names it.
        provider: String,
        /// The model, e.g. openai/gpt-4o-mini.
        model: String,
    },
}

#[derive(Subcommand)]
pub(crate) enum IntentCommand {
    /// Submit an intent (oracle SubmitIntent) and print its request id.
    Submit {
        /// What the robots should do, in plain words.
        text: String,
        /// Let the plan wait for your approval (oracle SubmitIntentForApproval): no robot moves
        /// until `intent approve ID`; `intent reject ID --reason WHY` has it planned again once.
        #[arg(long)]
        approval: bool,
        /// Then follow the request: its plan, each step as it is assigned and completed, until
        /// JobCompleted (exit 0) or JobFailed (exit 1).
        #[arg(long)]
        wait: bool,
        /// With --wait: give up (exit 1) after this many seconds.
        #[arg(long, value_name = "SECONDS", default_value_t = 600, requires = "wait")]
        timeout: u64,
    },
    /// A request: its intent and status, the oracle's report (answers, similarity matrix,
    /// winner and why) and the job with its steps.
    Show {
        /// The request id (the SubmitIntent transaction id).
        id: String,
    },
    /// Approve the plan of a request of yours that waits for approval (oracle ApproveIntent):
    /// it becomes the job and the robots start.
    Approve {
        /// The request id.
        id: String,
    },
    /// Reject the plan of a request of yours that waits for approval (oracle RejectIntent): the
    /// first time it is planned again with the reason, the second time the request fails.
    Reject {
        /// The request id.
        id: String,
        /// What is wrong with the plan, for the providers planning it again.
        #[arg(long)]
        reason: String,
    },
    /// Cancel the RUNNING job of a request of yours (planner CancelJob): its robot is freed and
    /// the steps not yet done never run.
    Cancel {
        /// The request id.
        id: String,
        /// Why, recorded on the ledger.
        #[arg(long)]
        reason: String,
    },
    /// A page of requests, oldest first by status, or all in id order.
    List {
        #[arg(long, value_enum)]
        status: Option<StatusArg>,
        /// Requests per page (1-100) [chaincode default: 20].
        #[arg(long, value_name = "N")]
        page_size: Option<u32>,
        /// Where the page starts: the bookmark the previous page printed.
        #[arg(long, value_name = "B")]
        bookmark: Option<String>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum StatusArg {
    Pending,
    Planned,
    Failed,
}

impl StatusArg {
    pub(crate) fn as_ledger(self) -> &'static str {
        match self {
            StatusArg::Pending => "PENDING",
            StatusArg::Planned => "PLANNED",
            StatusArg::Failed => "FAILED",
        }
    }
}

impl LedgerArgs {
    /// The chaincodes the ledger commands act on.
    pub(crate) fn chaincodes(&self) -> Chaincodes {
        Chaincodes {
            oracle: self.oracle_chaincode.clone(),
            planner: self.planner_chaincode.clone(),
        }
    }
}

/// `console --allow-host`: a host name the console may answer to.
fn parse_allowed_host(name: &str) -> Result<String, String> {
    skillchain_console::server::check_allowed_host(name).map(|()| name.to_string())
}

#[derive(clap::Args)]
pub(crate) struct SbertArgs {
    /// Folder of the all-MiniLM-L6-v2 model for the sbert method (scripts/fetch-sbert-model.sh fills the default).
    #[arg(long, value_name = "DIR", default_value_os_t = skillchain_sbert::default_model_dir())]
    pub(crate) sbert_model: PathBuf,
}

/// `demo --oracle-mode`, `oracle mode`.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum OracleModeArg {
    Committee,
    Report,
}

impl OracleModeArg {
    pub(crate) fn mode(self) -> OracleMode {
        match self {
            OracleModeArg::Committee => OracleMode::Committee,
            OracleModeArg::Report => OracleMode::Report,
        }
    }
}

/// `demo --providers`.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ProvidersArg {
    StandIns,
    Openrouter,
}

/// `demo --robots`.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum RobotsArg {
    Simulated,
    Vda5050,
}

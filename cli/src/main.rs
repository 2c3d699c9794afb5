//! `skillchain`: the SkillChain command line — the user's and operator's ledger commands
//! (intents, robots, reputations, a live event tail; `skillchain-commands`), the web console
//! (`skillchain-console`), offline evaluation of LLM oracle rounds on the SkillChain-RTD benchmark
//! and simulated providers (`skillchain-eval`), and the demo (`skillchain-demo`). Each command is
//! its arguments and one call into those libraries.

mod args;
mod collect;

use anyhow::{Context, Result};
use args::{
    CatalogArg, Cli, Command, DemoArgs, IntentCommand, LedgerCommand, MembersCommand,
    OracleCommand, ProvidersArg, RobotsArg, RobotsCommand, StatusArg,
};
use clap::Parser;
use skillchain_api::roster::RosterChange;
use skillchain_commands::commands::{LedgerCommands, ModeArgs, Submission};
use skillchain_commands::members::parse_member;
use skillchain_commands::network::connect;
use skillchain_commands::seam::{ChannelCommandLedger, CommandLedger};
use skillchain_console::command::ConsoleCommand;
use skillchain_demo::live::{DemoProviders, DemoRobots, LiveDemo};
use skillchain_eval::commands::{self as offline, Eval};
use skillchain_plan::{parse_answer, Catalog, Conditions};
use std::io::Write;
use std::sync::Arc;
use std::time::Duration;

/// The ledger commands, run on the Fabric Gateway as the identity of `--connection`.
async fn run_ledger(command: LedgerCommand) -> Result<()> {
    let args = command.ledger_args();
    let path = args.connection.as_deref().context(
        "this command talks to the ledger: give --connection FILE (or SKILLCHAIN_CONNECTION), the connection file of your identity",
    )?;
    let (_, client) = connect(path, &args.channel).await?;
    let commands = LedgerCommands::new(ChannelCommandLedger::new(
        Arc::new(client),
        args.chaincodes(),
    ));
    let mut out = std::io::stdout();
    let text = match command {
        LedgerCommand::Intent { command, .. } => match command {
            IntentCommand::Submit {
                text,
                approval,
                wait: false,
                ..
            } => format!(
                "{}\n",
                commands
                    .submit(&text, Submission::asking_approval(approval))
                    .await?
            ),
            IntentCommand::Submit {
                text,
                approval,
                timeout,
                ..
            } => {
                let intent = (text.as_str(), Submission::asking_approval(approval));
                commands
                    .submit_and_wait(intent, Duration::from_secs(timeout), &mut out)
                    .await?;
                String::new()
            }
            IntentCommand::Show { id } => commands.show(&id).await?,
            IntentCommand::Approve { id } => commands.approve(&id).await?,
            IntentCommand::Reject { id, reason } => commands.reject(&id, &reason).await?,
            IntentCommand::Cancel { id, reason } => commands.cancel_job(&id, &reason).await?,
            IntentCommand::List {
                status,
                page_size,
                bookmark,
            } => {
                commands
                    .list(
                        status.map(StatusArg::as_ledger),
                        page_size,
                        bookmark.as_deref(),
                    )
                    .await?
            }
        },
        LedgerCommand::Robots { command: None, .. } => commands.robots().await?,
        LedgerCommand::Robots {
            command: Some(RobotsCommand::Register { catalog }),
            ..
        } => {
            let (catalog, conditions) = load_catalog(&catalog)?;
            commands.register_fleet(&catalog, &conditions).await?
        }
        LedgerCommand::Robots {
            command:
                Some(RobotsCommand::Grant {
                    robot_type,
                    msp,
                    revoke,
                }),
            ..
        } => {
            commands
                .grant_robot_type(&robot_type, &msp, !revoke)
                .await?
        }
        LedgerCommand::Members { command, .. } => members(&commands, command).await?,
        LedgerCommand::Oracle { command, .. } => match command {
            None => commands.oracle().await?,
            Some(OracleCommand::Mode {
                mode,
                quorum,
                commit_seconds,
                reveal_seconds,
            }) => {
                commands
                    .set_oracle_mode(&ModeArgs {
                        mode: mode.mode(),
                        quorum,
                        commit_seconds,
                        reveal_seconds,
                    })
                    .await?
            }
            Some(OracleCommand::Register {
                node,
                provider,
                model,
            }) => commands.register_oracle(&node, &provider, &model).await?,
            Some(OracleCommand::Approve { subject }) => {
                commands.approve_committee_change(&subject).await?
            }
            Some(OracleCommand::Reject { subject, reason }) => {
                commands.reject_committee_change(&subject, &reason).await?
            }
        },
        LedgerCommand::Reputation { .. } => commands.reputation().await?,
        LedgerCommand::Watch { json, .. } => {
            let stop = async {
                let _ = tokio::signal::ctrl_c().await;
            };
            commands.watch(json, &mut out, stop).await?;
            String::new()
        }
    };
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to the output")
}

/// `members [found|admit|retire|approve|withdraw]`.
async fn members<L: CommandLedger>(
    commands: &LedgerCommands<L>,
    command: Option<MembersCommand>,
) -> Result<String> {
    let change = match command {
        None => return commands.members().await,
        Some(MembersCommand::Approve { subject }) => {
            return commands.approve_roster_change(&subject).await
        }
        Some(MembersCommand::Withdraw { subject }) => {
            return commands.withdraw_roster_change(&subject).await
        }
        Some(MembersCommand::Found { members }) => RosterChange::Found {
            members: members
                .iter()
                .map(|m| parse_member(m))
                .collect::<Result<_>>()?,
        },
        Some(MembersCommand::Admit { msp, vendor }) => RosterChange::Admit { msp, vendor },
        Some(MembersCommand::Retire { msp }) => RosterChange::Retire { msp },
    };
    commands.propose_roster_change(&change).await
}

/// A catalog file and the conditions it declares for its skills (none, or `--no-conditions`:
/// every plan is feasible).
fn load_catalog(arg: &CatalogArg) -> Result<(Catalog, Conditions)> {
    let (catalog, conditions) = match &arg.path {
        None => (Catalog::skillchain_rtd(), Conditions::skillchain_rtd()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read catalog {}", p.display()))?;
            let catalog =
                Catalog::from_json(&text).with_context(|| format!("catalog {}", p.display()))?;
            let conditions = Conditions::from_catalog_json(&text, &catalog)
                .with_context(|| format!("catalog {}", p.display()))?;
            (catalog, conditions)
        }
    };
    Ok(match arg.no_conditions {
        true => (catalog, Conditions::default()),
        false => (catalog, conditions),
    })
}

/// `check-plan`: the plan's verdict as one line.
fn check_plan(plan: &str, (catalog, conditions): (&Catalog, &Conditions)) -> Result<()> {
    let plan = parse_answer(plan, catalog, conditions)?;
    println!(
        "feasible: {} steps, every declared condition holds",
        plan.len()
    );
    Ok(())
}

/// The async runtime of the commands that talk to a network (ledger, providers).
fn runtime() -> Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")
}

fn main() -> std::process::ExitCode {
    skillchain_commands::finish(run(Cli::parse()), &mut std::io::stderr())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Ledger(command) => runtime()?.block_on(run_ledger(command)),
        Command::Console {
            listen,
            identity,
            allow_host,
            ledger,
        } => runtime()?.block_on(
            ConsoleCommand {
                listen,
                identity,
                allow_host,
                chaincodes: ledger.chaincodes(),
                connection: ledger.connection,
                channel: ledger.channel,
            }
            .run(),
        ),
        Command::Eval {
            tasks,
            outputs,
            method,
            out,
            plots,
            heatmap_task,
            sbert,
            catalog,
        } => {
            let (catalog, conditions) = load_catalog(&catalog)?;
            let eval = Eval {
                tasks: &tasks,
                outputs: &outputs,
                method,
                sbert_model: &sbert.sbert_model,
                out: &out,
                plots: plots.as_deref().map(|dir| (dir, heatmap_task.as_str())),
            };
            offline::eval(&eval, (&catalog, &conditions))
        }
        Command::CheckPlan { plan, catalog } => {
            let (catalog, conditions) = load_catalog(&catalog)?;
            check_plan(&plan, (&catalog, &conditions))
        }
        Command::Collect {
            config,
            tasks,
            out,
            catalog,
        } => {
            let config = skillchain_oracle::config::Config::load(&config)
                .with_context(|| format!("oracle config {}", config.display()))?;
            let tasks = skillchain_rtd::read_tasks(&tasks)?;
            let (catalog, conditions) = load_catalog(&catalog)?;
            let files =
                runtime()?.block_on(collect::collect(&config, &tasks, (&catalog, &conditions)))?;
            skillchain_eval::data::write_atomically(&out, &files)?;
            println!(
                "wrote {} provider files ({} tasks each) to {}",
                files.len(),
                tasks.len(),
                out.display()
            );
            Ok(())
        }
        Command::Simulate {
            tasks,
            out,
            providers,
            seed,
            catalog,
        } => offline::simulate_files(&tasks, &out, &providers, seed, &load_catalog(&catalog)?.0),
        Command::Demo(demo) => run_demo(demo),
    }
}

/// `skillchain demo`: the live system, or with `--offline` the evaluator.
fn run_demo(demo: DemoArgs) -> Result<()> {
    if demo.offline {
        let tasks = demo.tasks.context("the offline demo needs --tasks FILE")?;
        let (catalog, conditions) = load_catalog(&demo.catalog)?;
        return skillchain_demo::offline::run(
            &tasks,
            &demo.out,
            demo.seed,
            &demo.sbert.sbert_model,
            (&catalog, &conditions),
        );
    }
    let live = LiveDemo {
        tasks: demo.tasks,
        intents: demo.intents,
        out: demo.out,
        seed: demo.seed,
        keep: demo.keep,
        providers: match demo.providers {
            ProvidersArg::StandIns => DemoProviders::StandIns,
            ProvidersArg::Openrouter => DemoProviders::OpenRouter,
        },
        robots: match demo.robots {
            RobotsArg::Simulated => DemoRobots::Simulated,
            RobotsArg::Vda5050 => DemoRobots::Vda5050,
        },
        oracle_mode: demo.oracle_mode.mode(),
    };
    let repo = std::env::current_dir().context("the current folder")?;
    runtime()?.block_on(live.run(&repo))
}

//! The ledger commands over the in-memory channel with the real oracle and planner contracts,
//! through `LedgerCommands` (the code the binary runs on the Fabric Gateway), asserting what a
//! user sees. The oracle and the robots are played by the test, with direct calls as their
//! identities; `--wait` and `watch` follow the events they cause.

use serde_json::Value;
use skillchain_api::committee::OracleMode;
use skillchain_api::identity::Caller;
use skillchain_api::{events, oracle, planner, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_chaincode::memory::MemoryNetwork;
use skillchain_client::memory::MemoryEvents;
use skillchain_commands::commands::{LedgerCommands, ModeArgs, Submission};
use skillchain_commands::seam::ChannelCommandLedger;
use skillchain_plan::{Catalog, Conditions};
use std::io::Write;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use skillchain_testkit::*;

trait Commands {
    /// The commands as the identity `caller` runs them.
    fn commands(&self, caller: Caller) -> LedgerCommands<ChannelCommandLedger>;
}

impl Commands for Net {
    fn commands(&self, caller: Caller) -> LedgerCommands<ChannelCommandLedger> {
        LedgerCommands::new(self.ledger(caller))
    }
}

/// Output a command writes while the test reads it.
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);

impl Shared {
    fn text(&self) -> String {
        String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
    }

    /// Waits until the output contains `what`.
    async fn wait_for(&self, what: &str) {
        for _ in 0..1000 {
            if self.text().contains(what) {
                return;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        panic!("output never showed {what:?}:\n{}", self.text());
    }
}

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The id of the most recent IntentSubmitted, once there is one.
async fn submitted_id(net: &Net) -> String {
    for _ in 0..1000 {
        if let Some(e) = net
            .net
            .events()
            .iter()
            .rev()
            .find(|e| e.name == events::INTENT_SUBMITTED)
        {
            return e.json()["id"].as_str().unwrap().to_string();
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    panic!("no intent was submitted");
}

/// `intent submit --wait` of "Fetch the part and photograph it" as user1, beside `actors` (who
/// play the oracle and the robots, from the request id on): what the command returned, the id,
/// and what it printed (`out`, which the actors may wait on).
async fn submit_and_wait_beside<F: std::future::Future<Output = ()>>(
    net: &Net,
    out: &Shared,
    actors: impl FnOnce(String) -> F,
) -> (anyhow::Result<String>, String) {
    let commands = net.commands(user());
    let mut writer = out.clone();
    let waiting = commands.submit_and_wait(
        ("Fetch the part and photograph it", Submission::Run),
        Duration::from_secs(20),
        &mut writer,
    );
    let actors = async {
        let id = submitted_id(net).await;
        actors(id.clone()).await;
        id
    };
    tokio::join!(waiting, actors)
}

#[tokio::test]
async fn submit_prints_the_request_id_and_the_request_is_pending() {
    let net = Net::new().await;
    let id = net
        .commands(user())
        .submit("Photograph the red chassis", Submission::Run)
        .await
        .unwrap();
    assert_eq!(id.len(), 64, "the SubmitIntent tx id: {id}");
    let request = net
        .query(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[&id])
        .await;
    assert_eq!(request["intent"], "Photograph the red chassis");
    assert_eq!(request["status"], "PENDING");
    let shown = net.commands(user()).show(&id).await.unwrap();
    assert!(shown.contains(&format!("request    {id}")), "{shown}");
    assert!(shown.contains("status     PENDING"), "{shown}");
    assert!(shown.contains("waiting for the oracle's plan"), "{shown}");
    assert!(!shown.contains("similarity matrix"), "{shown}");
}

#[tokio::test]
async fn show_of_a_planned_request_renders_the_matrix_the_winner_and_the_job() {
    let net = Net::new().await;
    let id = net.intent("Fetch the part and photograph it").await;
    net.plan(&id).await;
    let shown = net.commands(user()).show(&id).await.unwrap();
    println!("{shown}");
    assert!(shown.contains("status     PLANNED"), "{shown}");
    assert!(
        shown.contains(&format!("plan       {PLAN} (winner gemini, at ")),
        "{shown}"
    );
    // No conditions on this ledger say what moves: each step is said on its own.
    assert!(
        shown.contains("\n           In words: Atlas navigates; Atlas grasps; Iris photographs\n"),
        "{shown}"
    );
    assert!(
        shown.contains("report by oracle1@OracleMSP (tx "),
        "{shown}"
    );
    assert!(shown.contains("similarity matrix (lcs)"), "{shown}");
    let lines: Vec<&str> = shown.lines().collect();
    let header = lines
        .iter()
        .find(|l| l.contains("row sum"))
        .expect("a matrix header");
    for column in [
        "gpt",
        "gemini",
        "claude",
        "row sum",
        "reputation",
        "weighted",
    ] {
        assert!(header.contains(column), "{header}");
    }
    // gpt and gemini agree (1.00) and share one step of three with claude (LCS 1/3 = 0.33).
    // A row of the matrix or of the job table below it, by its first cell.
    let row = |first: &str| -> Vec<String> {
        let line = lines
            .iter()
            .skip_while(|l| !l.starts_with("similarity matrix"))
            .find(|l| l.starts_with(&format!("│ {first} ")))
            .unwrap_or_else(|| panic!("a row for {first}:\n{shown}"));
        line.split(['│', '┆'])
            .map(|c| c.trim().to_string())
            .filter(|c| !c.is_empty())
            .collect()
    };
    assert_eq!(
        row("gpt")[..5],
        ["gpt", "1.00", "1.00", "0.33", "2.33"].map(String::from)
    );
    assert_eq!(
        row("claude")[..5],
        ["claude", "0.33", "0.33", "1.00", "1.66"].map(String::from)
    );
    assert!(
        shown.contains(&format!("winner     gemini: {PLAN}")),
        "{shown}"
    );
    assert!(
        shown.contains(
            "why        highest row sum x reputation among valid, feasible plans: 2.33 x 3.0000 = 6.9900"
        ),
        "{shown}"
    );
    assert!(
        shown.contains("tied with gpt, broken by provider name"),
        "{shown}"
    );
    assert!(shown.contains("job        RUNNING since "), "{shown}");
    let step0 = row("0");
    assert_eq!(
        step0[..5],
        ["0", "Atlas", "Navigate", "ASSIGNED", "atlas-1"].map(String::from)
    );
    assert_eq!(
        row("2")[..4],
        ["2", "Iris", "Photograph", "PENDING"].map(String::from)
    );
}

#[tokio::test]
async fn list_pages_through_the_requests_and_filters_by_status() {
    let net = Net::new().await;
    let mut ids = Vec::new();
    for intent in ["one", "two", "three"] {
        ids.push(net.intent(intent).await);
    }
    net.plan(&ids[1]).await;
    let commands = net.commands(user());
    let first = commands.list(None, Some(2), None).await.unwrap();
    let bookmark = first
        .lines()
        .find_map(|l| l.strip_prefix("more: --bookmark "))
        .unwrap_or_else(|| panic!("a bookmark:\n{first}"));
    let second = commands.list(None, Some(2), Some(bookmark)).await.unwrap();
    assert!(!second.contains("more:"), "{second}");
    let rows = |page: &str| ids.iter().filter(|id| page.contains(id.as_str())).count();
    assert_eq!((rows(&first), rows(&second)), (2, 1), "{first}\n{second}");
    for id in &ids {
        assert!(first.contains(id.as_str()) != second.contains(id.as_str()));
    }
    let planned = commands.list(Some("PLANNED"), None, None).await.unwrap();
    assert!(
        planned.contains(&ids[1]) && planned.contains("PLANNED"),
        "{planned}"
    );
    assert_eq!(rows(&planned), 1, "{planned}");
    let failed = commands.list(Some("FAILED"), None, None).await.unwrap();
    assert_eq!(failed, "no requests\n");
}

#[tokio::test]
async fn show_says_the_plan_in_words_by_the_conditions_on_the_ledger() {
    let net = Net::new().await;
    let admin = net.commands(caller("FleetMSP", "admin", "admin", None));
    admin
        .register_fleet(&Catalog::skillchain_rtd(), &Conditions::skillchain_rtd())
        .await
        .unwrap();
    let id = net
        .intent("Trim the plastic casing, then photograph it")
        .await;
    let plan = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph";
    let report = net.report_with(&id, [plan; 3]).await;
    net.commit_report(&id, &report).await;
    let shown = net.commands(user()).show(&id).await.unwrap();
    let lines: Vec<&str> = shown.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with(&format!("plan       {plan} ")))
        .unwrap_or_else(|| panic!("no plan line:\n{shown}"));
    assert_eq!(
        lines[at + 1],
        "           In words: Atlas brings the object to Vulcan; Vulcan cuts it; Atlas carries it to Iris; Iris photographs it",
        "{shown}"
    );
}

#[tokio::test]
async fn robots_shows_each_instance_with_its_current_step() {
    let net = Net::new().await;
    let id = net.intent("Fetch the part and photograph it").await;
    net.plan(&id).await;
    let out = net.commands(user()).robots().await.unwrap();
    println!("{out}");
    let line = |robot: &str| {
        out.lines()
            .find(|l| l.contains(&format!(" {robot} ")))
            .unwrap_or_else(|| panic!("a row for {robot}:\n{out}"))
    };
    let atlas = line("atlas-1");
    assert!(atlas.contains("Atlas") && atlas.contains("yes") && atlas.contains("BUSY"));
    assert!(
        atlas.contains(&format!("0 Atlas:Navigate of {id}")),
        "{atlas}"
    );
    for idle in ["atlas-2", "vulcan-1", "iris-1"] {
        assert!(line(idle).contains("IDLE"), "{out}");
    }
}

#[tokio::test]
async fn reputation_lists_every_provider_with_its_rounds() {
    let net = Net::new().await;
    let commands = net.commands(user());
    let before = commands.reputation().await.unwrap();
    assert!(
        before.contains("│ gpt      ┆ gpt-4o            ┆ 3.00       ┆ 0      │"),
        "{before}"
    );
    let id = net.intent("Fetch the part and photograph it").await;
    net.plan(&id).await;
    let after = commands.reputation().await.unwrap();
    println!("{after}");
    let row = |provider: &str| {
        after
            .lines()
            .find(|l| l.contains(&format!("│ {provider} ")))
            .unwrap_or_else(|| panic!("a row for {provider}:\n{after}"))
            .to_string()
    };
    assert!(
        row("gpt").contains("2.33") && row("gpt").contains("gpt-4o"),
        "{after}"
    );
    assert!(
        row("claude").contains("1.66") && row("claude").contains(" 1 "),
        "{after}"
    );
}

#[tokio::test]
async fn oracle_shows_the_mode_and_its_changes_take_the_users_admins_approval() {
    let net = Net::new().await;
    let shown = net.commands(user()).oracle().await.unwrap();
    assert!(shown.starts_with("report mode (the paper's)"), "{shown}");
    assert!(shown.contains("│ oracle3     ┆ claude   │"), "{shown}");
    let admin = net.commands(caller("OracleMSP", "oracle-admin", "admin", None));
    let committee = ModeArgs {
        mode: OracleMode::Committee,
        quorum: Some(2),
        commit_seconds: Some(20),
        reveal_seconds: None,
    };
    let users_admin = net.commands(caller("UsersMSP", "users-admin", "admin", None));
    // The oracle org's admin proposes; the users' admin's approval makes it hold.
    let proposed = admin.set_oracle_mode(&committee).await.unwrap();
    assert!(
        proposed.starts_with("report mode (the paper's)"),
        "{proposed}"
    );
    assert!(
        proposed.contains("waiting for the users' admin: SetOracleMode committee 2 20  (proposed by oracle-admin@OracleMSP; skillchain oracle approve mode)"),
        "{proposed}"
    );
    let set = users_admin.approve_committee_change("mode").await.unwrap();
    assert!(
        set.starts_with("committee mode: each node commits to its own provider's answer before any is revealed (quorum 2 of 3 nodes, 20 s to commit, 60 s to reveal)\nset by oracle-admin@OracleMSP, approved by users-admin@UsersMSP\n"),
        "{set}"
    );
    // In committee mode a node serves one provider: the chaincode's refusal, word for word.
    let refused = admin
        .register_oracle("oracle1", "mistral", "mistral-large")
        .await
        .unwrap_err()
        .to_string();
    assert!(
        refused.starts_with("RegisterOracle: oracle node oracle1 serves provider gpt already"),
        "{refused}"
    );
    admin
        .register_oracle("oracle4", "mistral", "mistral-large")
        .await
        .unwrap();
    let registered = users_admin
        .approve_committee_change("provider:mistral")
        .await
        .unwrap();
    assert!(
        registered.contains("│ oracle4     ┆ mistral  │"),
        "{registered}"
    );
    admin
        .register_oracle("oracle5", "grok", "grok-2")
        .await
        .unwrap();
    let rejected = users_admin
        .reject_committee_change("provider:grok", "unknown vendor")
        .await
        .unwrap();
    assert_eq!(
        rejected,
        "rejected: the committee change about provider:grok (unknown vendor)\n"
    );
    assert!(!net
        .commands(user())
        .oracle()
        .await
        .unwrap()
        .contains("grok"));
    // A user may read the mode, not set it.
    let denied = net
        .commands(user())
        .set_oracle_mode(&committee)
        .await
        .unwrap_err()
        .to_string();
    assert!(denied.starts_with("SetOracleMode: "), "{denied}");
}

#[tokio::test]
async fn a_refusal_is_the_chaincodes_message_and_a_failure_exit() {
    let net = Net::new().await;
    let direct = net
        .net
        .submit(
            ORACLE_CHAINCODE,
            &robot("atlas-1"),
            oracle::SUBMIT_INTENT,
            &["weld"],
        )
        .await;
    let expected = direct.error().to_string();
    assert!(expected.starts_with("SubmitIntent: "), "{expected}");
    let result = net
        .commands(robot("atlas-1"))
        .submit("weld", Submission::Run)
        .await;
    let mut stderr = Vec::new();
    let code = skillchain_commands::finish(result.map(drop), &mut stderr);
    assert_eq!(code, ExitCode::FAILURE);
    assert_eq!(
        String::from_utf8(stderr).unwrap(),
        format!("error: {expected}\n")
    );
    let unknown = net
        .commands(user())
        .show("no-such-request")
        .await
        .unwrap_err();
    assert!(unknown.to_string().starts_with("GetRequest: "), "{unknown}");
}

#[tokio::test]
async fn wait_follows_the_request_to_job_completed() {
    let net = Net::new().await;
    let (net, out) = (&net, &Shared::default());
    let (result, id) = submit_and_wait_beside(net, out, |id| async move {
        out.wait_for(&format!("{id}\n")).await;
        net.plan(&id).await;
        for (index, step) in PLAN.split(';').enumerate() {
            out.wait_for(&format!("step {index} {step} assigned to"))
                .await;
            net.complete(&id, index).await;
        }
    })
    .await;
    assert_eq!(result.unwrap(), id);
    assert_eq!(
        out.text(),
        format!(
            "{id}\n\
             planned: {PLAN} (winner gemini, 3 steps)\n\
             step 0 Atlas:Navigate assigned to atlas-1\n\
             step 0 Atlas:Navigate completed by atlas-1\n\
             step 1 Atlas:Grasp assigned to atlas-1\n\
             step 1 Atlas:Grasp completed by atlas-1\n\
             step 2 Iris:Photograph assigned to iris-1\n\
             step 2 Iris:Photograph completed by iris-1\n\
             JobCompleted: all 3 steps done\n"
        )
    );
}

#[tokio::test]
async fn wait_ends_with_the_reason_when_the_job_fails() {
    let net = Net::new().await;
    // With atlas-2 out of service, a failed Atlas step has no other instance to go to.
    let admin = caller("FleetMSP", "fleet-admin", "admin", None);
    net.net
        .submit(
            PLANNER_CHAINCODE,
            &admin,
            planner::SET_ROBOT_AVAILABILITY,
            &["atlas-2", "false"],
        )
        .await
        .result
        .unwrap();
    let (net, out) = (&net, &Shared::default());
    let (result, id) = submit_and_wait_beside(net, out, |id| async move {
        net.plan(&id).await;
        out.wait_for("step 0 Atlas:Navigate assigned to atlas-1")
            .await;
        net.net
            .submit(
                PLANNER_CHAINCODE,
                &robot("atlas-1"),
                planner::FAIL_TASK,
                &[&id, "0", "gripper jammed"],
            )
            .await
            .result
            .unwrap();
    })
    .await;
    let job = net.query(PLANNER_CHAINCODE, planner::GET_JOB, &[&id]).await;
    assert_eq!(job["status"], "FAILED");
    let reason = job["failReason"].as_str().unwrap();
    assert!(reason.contains("gripper jammed"), "{reason}");
    let e = result.unwrap_err().to_string();
    assert_eq!(e, format!("request {id}: the job failed: {reason}"));
    assert_eq!(
        out.text(),
        format!(
            "{id}\n\
             planned: {PLAN} (winner gemini, 3 steps)\n\
             step 0 Atlas:Navigate assigned to atlas-1\n\
             JobFailed: {reason}\n"
        )
    );
}

#[tokio::test]
async fn wait_gives_up_after_the_timeout() {
    let net = Net::new().await;
    let mut out = Vec::new();
    let e = net
        .commands(user())
        .submit_and_wait(
            ("Photograph it", Submission::Run),
            Duration::from_millis(200),
            &mut out,
        )
        .await
        .unwrap_err()
        .to_string();
    let id = String::from_utf8(out).unwrap();
    assert!(
        e.contains("has not finished") && e.contains(id.trim()),
        "{e}"
    );
}

#[tokio::test]
async fn watch_prints_one_line_per_event_of_both_chaincodes() {
    let net = Net::new().await;
    for json in [false, true] {
        let out = Shared::default();
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let commands = net.commands(user());
        let mut writer = out.clone();
        let watching = commands.watch(json, &mut writer, async {
            let _ = stopped.await;
        });
        let actors = async {
            // The tail starts from the next commit; give it a moment to listen.
            tokio::time::sleep(Duration::from_millis(50)).await;
            let id = net.intent("Fetch the part and photograph it").await;
            net.plan(&id).await;
            net.complete(&id, 0).await;
            let marker = if json {
                "\"TaskCompleted\""
            } else {
                events::TASK_COMPLETED
            };
            out.wait_for(marker).await;
            // A lost connection: the tail reopens both streams where it was and misses nothing.
            net.events.disconnect();
            net.complete(&id, 1).await;
            let marker = if json {
                // the completion's own fields, not an assignment's
                r#""robotId":"atlas-1","stepIndex":1}"#
            } else {
                "step 1 done by"
            };
            out.wait_for(marker).await;
            stop.send(()).unwrap();
            id
        };
        let (result, id) = tokio::join!(watching, actors);
        result.unwrap();
        let text = out.text();
        println!("{text}");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4, "{text}");
        if json {
            let events: Vec<Value> = lines
                .iter()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect();
            let names: Vec<&str> = events
                .iter()
                .map(|e| e["event"].as_str().unwrap())
                .collect();
            assert!(
                names.contains(&events::INTENT_SUBMITTED)
                    && names.contains(&events::PLAN_COMMITTED)
            );
            let planned = events
                .iter()
                .find(|e| e["event"] == events::PLAN_COMMITTED)
                .unwrap();
            assert_eq!(planned["chaincode"], ORACLE_CHAINCODE);
            assert_eq!(planned["payload"]["requestId"], id.as_str());
        } else {
            let find = |name: &str| {
                *lines
                    .iter()
                    .find(|l| l.contains(name))
                    .unwrap_or_else(|| panic!("a {name} line:\n{text}"))
            };
            assert!(find("oracle IntentSubmitted").ends_with(&format!(
                "request {id}; by user1: \"Fetch the part and photograph it\""
            )));
            assert!(find("oracle PlanCommitted").ends_with(&format!(
                "request {id}; plan {PLAN} (winner gemini); step 0 Atlas:Navigate assigned to atlas-1; job RUNNING"
            )));
            assert!(find("step 0 done").ends_with(&format!(
                "planner TaskCompleted: request {id}; step 0 done by atlas-1; step 1 Atlas:Grasp assigned to atlas-1; job RUNNING"
            )));
            assert!(find("step 1 done").ends_with(&format!(
                "planner TaskCompleted: request {id}; step 1 done by atlas-1; step 2 Iris:Photograph assigned to iris-1; job RUNNING"
            )));
        }
    }
}

#[tokio::test]
async fn robots_register_registers_every_instance_of_a_catalog() {
    let net = MemoryNetwork::skillchain();
    let net = Arc::new(net);
    let events = MemoryEvents::new(net.clone());
    let as_caller = |c: Caller| LedgerCommands::new(memory_ledger(&net, &events, c));
    let catalog = Catalog::skillchain_rtd();
    let conditions = Conditions::skillchain_rtd();

    let refused = as_caller(user())
        .register_fleet(&catalog, &conditions)
        .await
        .unwrap_err();
    let text = format!("{refused:#}");
    assert!(
        text.contains("robot atlas-1 (Atlas)") && text.contains("only an admin of FleetMSP"),
        "{text}"
    );

    let admin = as_caller(caller("FleetMSP", "admin", "admin", None));
    let table = admin.register_fleet(&catalog, &conditions).await.unwrap();
    assert!(table.contains("registered 4 robots"), "{table}");
    assert!(table.contains("conditions of 9 skills set"), "{table}");
    let on_ledger = net
        .submit(ORACLE_CHAINCODE, &user(), oracle::GET_CONDITIONS, &[])
        .await;
    assert_eq!(
        serde_json::from_value::<Conditions>(on_ledger.json()).unwrap(),
        conditions
    );
    for (id, robot_type) in ROBOTS {
        assert!(table.contains(id) && table.contains(robot_type), "{table}");
    }
    let listed = admin.robots().await.unwrap();
    for (id, _) in ROBOTS {
        assert!(listed.contains(id), "{listed}");
    }
    // Registering again updates in place.
    admin.register_fleet(&catalog, &conditions).await.unwrap();

    let mut no_instances = catalog.clone();
    no_instances
        .robot_types
        .iter_mut()
        .for_each(|t| t.instances.clear());
    let e = admin
        .register_fleet(&no_instances, &conditions)
        .await
        .unwrap_err();
    assert!(e.to_string().contains("\"instances\""), "{e}");
}

/// `members`: the founded roster; an admission proposed by the fleet's admin waits for the
/// users' admin, then is in effect; a requester cancels its own running job.
#[tokio::test]
async fn members_change_by_proposal_and_approval_and_a_requester_cancels() {
    let net = Net::new().await;
    let admin = |msp: &str| net.commands(caller(msp, "admin", "admin", None));
    let shown = admin("FleetMSP").members().await.unwrap();
    assert!(shown.contains("│ FleetMSP   ┆ yes"), "{shown}");
    let admit = skillchain_api::roster::RosterChange::Admit {
        msp: "Fleet2MSP".into(),
        vendor: true,
    };
    let waiting = admin("FleetMSP")
        .propose_roster_change(&admit)
        .await
        .unwrap();
    assert!(
        waiting.starts_with("waiting: admit Fleet2MSP as a vendor, approved by FleetMSP; needs a majority of the 3 members (2), 1 so far, UsersMSP among them"),
        "{waiting}"
    );
    assert!(admin("FleetMSP")
        .members()
        .await
        .unwrap()
        .contains("open: admit Fleet2MSP as a vendor (proposed by admin@FleetMSP"));
    let done = admin("UsersMSP")
        .approve_roster_change("Fleet2MSP")
        .await
        .unwrap();
    assert!(
        done.starts_with("in effect: admit Fleet2MSP as a vendor; the members: FleetMSP (robot vendor), UsersMSP, OracleMSP, Fleet2MSP (robot vendor)"),
        "{done}"
    );
    let again = admin("OracleMSP")
        .approve_roster_change("Fleet2MSP")
        .await
        .unwrap_err();
    assert!(
        again
            .to_string()
            .contains("no change of the roster about \"Fleet2MSP\" is open"),
        "{again}"
    );

    let id = net.intent("photograph the chassis").await;
    net.plan(&id).await;
    let e = net
        .commands(caller("UsersMSP", "bob", "user", None))
        .cancel_job(&id, "not mine")
        .await
        .unwrap_err();
    assert!(e.to_string().contains("only its requester"), "{e}");
    let cancelled = net
        .commands(user())
        .cancel_job(&id, "wrong part")
        .await
        .unwrap();
    assert_eq!(
        cancelled,
        format!("cancelled: job {id} is FAILED (wrong part)\n")
    );
}

#[tokio::test]
async fn a_plan_submitted_for_approval_waits_shown_in_words_until_approved() {
    let net = Net::new().await;
    let commands = net.commands(user());
    let id = commands
        .submit("Fetch the part and photograph it", Submission::ForApproval)
        .await
        .unwrap();
    let shown = commands.show(&id).await.unwrap();
    assert!(
        shown.contains("approval   PLANNING (asked for by the requester)"),
        "{shown}"
    );
    net.plan(&id).await;
    let shown = commands.show(&id).await.unwrap();
    assert!(shown.contains("status     PLANNED"), "{shown}");
    assert!(
        shown.contains("In words: Atlas navigates; Atlas grasps; Iris photographs"),
        "{shown}"
    );
    assert!(
        shown.contains("approval   PENDING (asked for by the requester)"),
        "{shown}"
    );
    assert!(
        shown.contains(&format!(
            "skillchain intent approve {id}, or skillchain intent reject {id} --reason WHY"
        )),
        "{shown}"
    );
    assert!(!shown.contains("no job on the planner"), "{shown}");

    let other = caller("UsersMSP", "user2", "user", None);
    let refusal = net
        .commands(other)
        .approve(&id)
        .await
        .unwrap_err()
        .to_string();
    assert!(
        refusal.starts_with(
            "ApproveIntent: caller user2@UsersMSP may not approve the plan of request"
        ),
        "{refusal}"
    );
    let approved = commands.approve(&id).await.unwrap();
    assert!(
        approved.starts_with(&format!("approved: request {id} runs its plan {PLAN} (winner gemini)\nstep 0 Atlas:Navigate assigned to atlas-")),
        "{approved}"
    );
    let shown = commands.show(&id).await.unwrap();
    assert!(shown.contains("approval   APPROVED"), "{shown}");
    assert!(
        shown.contains("decided    by user1@UsersMSP at "),
        "{shown}"
    );
    assert!(shown.contains("RUNNING"), "{shown}");
    let again = commands.approve(&id).await.unwrap_err().to_string();
    assert!(
        again.contains("was approved already by user1@UsersMSP"),
        "{again}"
    );
}

#[tokio::test]
async fn a_rejected_plan_is_planned_again_and_a_second_rejection_fails_the_request() {
    let net = Net::new().await;
    let commands = net.commands(user());
    let id = commands
        .submit("Fetch the part and photograph it", Submission::ForApproval)
        .await
        .unwrap();
    net.plan(&id).await;
    let rejected = commands.reject(&id, "photograph it twice").await.unwrap();
    assert!(
        rejected.starts_with(&format!(
            "rejected: request {id} is planned again with your reason, until "
        )),
        "{rejected}"
    );
    let shown = commands.show(&id).await.unwrap();
    assert!(shown.contains("status     PENDING"), "{shown}");
    assert!(
        shown.contains(&format!("rejected   {PLAN} by user1@UsersMSP at ")),
        "{shown}"
    );
    assert!(shown.contains(": photograph it twice\n"), "{shown}");
    net.plan(&id).await;
    let failed = commands.reject(&id, "still once").await.unwrap();
    let reason = "user1@UsersMSP rejected its plan again after its feedback round: still once";
    assert_eq!(
        failed,
        format!("rejected: request {id} is FAILED ({reason})\n")
    );
    let shown = commands.show(&id).await.unwrap();
    assert!(shown.contains(&format!("failed     {reason}")), "{shown}");
    assert!(shown.contains("approval   REJECTED"), "{shown}");
}

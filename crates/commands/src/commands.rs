//! The ledger commands of `skillchain` (`intent submit|show|list`, `robots`, `oracle`, `reputation`,
//! `watch`) over any [`CommandLedger`]: the binary runs them on the Fabric Gateway, the tests on the
//! in-memory channel with the real contracts. A chaincode's refusal becomes an error whose text
//! is the chaincode's own message.

use crate::follow::{self, Position};
use crate::render;
use crate::seam::{CallError, Chaincode, CommandLedger, LedgerEvent};
use crate::views::{self, parse};
use anyhow::{anyhow, bail, Context, Result};
use skillchain_api::committee::{CommitteeView, OracleMode};
use skillchain_api::events::EventFields;
use skillchain_api::oracle::Request;
use skillchain_api::oracle::{ReputationView, RequestWithReport};
use skillchain_api::planner::{skills_json, Job, JobStatus, Robot};
use skillchain_api::Page;
use skillchain_api::{events, oracle, planner};
use skillchain_client::retry::PERSON_TRIES;
use skillchain_client::{ErrorKind, Stage};
use skillchain_plan::{Catalog, Conditions};
use std::collections::BTreeMap;
use std::future::Future;
use std::io::Write;
use std::time::Duration;

/// A refusal as the chaincode worded it; anything else with what it means for the command:
/// whether it may have committed, or can simply be run again.
pub(crate) fn call_error(e: CallError) -> anyhow::Error {
    if let Some(message) = e.refusal() {
        return anyhow!(message.to_string());
    }
    match e.kind {
        ErrorKind::Refused => anyhow!(e),
        ErrorKind::Conflict => anyhow!(
            "{e} (the transaction did not commit, {PERSON_TRIES} times; run the command again)"
        ),
        ErrorKind::Transient if e.may_have_committed() => anyhow!(
            "cannot reach the ledger: {e} (the transaction may have committed anyway; look before submitting again)"
        ),
        ErrorKind::Transient if e.stage == Stage::Endorse => anyhow!(
            "cannot reach the ledger: {e} (nothing was ordered, {PERSON_TRIES} times; run the command again)"
        ),
        ErrorKind::Transient => anyhow!("cannot reach the ledger: {e}"),
    }
}

/// A page bookmark as the commands print it: the ledger's bookmark is a state key with NUL
/// separators, so it is shown in hex to survive a shell.
fn bookmark_text(raw: &str) -> String {
    skillchain_api::hex(raw.as_bytes())
}

/// The ledger's bookmark from one [`bookmark_text`] printed.
fn bookmark_raw(text: &str) -> Result<String> {
    let bad = || anyhow!("--bookmark {text:?} is not a bookmark `intent list` printed");
    if text.len() % 2 != 0 {
        return Err(bad());
    }
    let bytes = (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(text.get(i..i + 2).ok_or_else(bad)?, 16).map_err(|_| bad()))
        .collect::<Result<Vec<u8>>>()?;
    String::from_utf8(bytes).map_err(|_| bad())
}

fn write_out(out: &mut dyn Write, text: &str) -> Result<()> {
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to the output")
}

/// How an intent is submitted: its plan runs once verified (`SubmitIntent`), or waits for the
/// requester's approval (`SubmitIntentForApproval`, `--approval`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Submission {
    #[default]
    Run,
    ForApproval,
}

impl Submission {
    /// `ForApproval` when `approval` (`intent submit --approval`).
    pub fn asking_approval(approval: bool) -> Self {
        match approval {
            true => Submission::ForApproval,
            false => Submission::Run,
        }
    }

    fn function(self) -> &'static str {
        match self {
            Submission::Run => oracle::SUBMIT_INTENT,
            Submission::ForApproval => oracle::SUBMIT_INTENT_FOR_APPROVAL,
        }
    }
}

/// The ledger commands, on one identity's view of the channel.
pub struct LedgerCommands<L> {
    pub(crate) ledger: L,
}

impl<L: CommandLedger> LedgerCommands<L> {
    pub fn new(ledger: L) -> Self {
        LedgerCommands { ledger }
    }

    async fn evaluate(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>> {
        self.ledger
            .evaluate(chaincode, function, args)
            .await
            .map_err(call_error)
    }

    /// Submits and reads the answer as a `T`; a refusal is the chaincode's message.
    pub(crate) async fn evaluate_as<T: serde::de::DeserializeOwned>(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<T> {
        parse(function, &self.evaluate(chaincode, function, args).await?)
    }

    pub(crate) async fn submit_as<T: serde::de::DeserializeOwned>(
        &self,
        chaincode: Chaincode,
        function: &str,
        args: &[&str],
    ) -> Result<T> {
        let bytes = self
            .ledger
            .submit(chaincode, function, args)
            .await
            .map_err(call_error)?;
        parse(function, &bytes)
    }

    async fn get_job(&self, request_id: &str) -> Result<Option<Job>> {
        match self
            .ledger
            .evaluate(Chaincode::Planner, planner::GET_JOB, &[request_id])
            .await
        {
            Ok(bytes) => parse(planner::GET_JOB, &bytes).map(Some),
            // Before its plan is committed a request has no job; the planner says so.
            Err(e) if e.refusal().is_some() => Ok(None),
            Err(e) => Err(call_error(e)),
        }
    }

    async fn submit_intent(&self, intent: &str, how: Submission) -> Result<Request> {
        self.submit_as(Chaincode::Oracle, how.function(), &[intent])
            .await
    }

    /// `intent submit TEXT [--approval]`: submits the intent; its request id.
    pub async fn submit(&self, intent: &str, how: Submission) -> Result<String> {
        Ok(self.submit_intent(intent, how).await?.id)
    }

    /// `intent submit TEXT --wait`: submits the intent, writes its request id, then follows the
    /// request through its plan and every step until `JobCompleted` (success) or `JobFailed`
    /// (an error with the reason), for at most `timeout`.
    pub async fn submit_and_wait(
        &self,
        (intent, how): (&str, Submission),
        timeout: Duration,
        out: &mut dyn Write,
    ) -> Result<String> {
        // Listen first, so no event of the new request is missed.
        let mut follower = follow::open(&self.ledger, &Position::default()).await?;
        let id = self.submit_intent(intent, how).await?.id;
        write_out(out, &format!("{id}\n"))?;
        let mut progress = Progress::new(&id);
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let event = match tokio::time::timeout_at(deadline, follow::next(&mut follower)).await {
                Ok(event) => event?,
                Err(_) => bail!(
                    "gave up after {} s: request {id} has not finished; follow it with `skillchain intent show {id}`",
                    timeout.as_secs()
                ),
            };
            let Some(payload) = EventFields::parse(&event.payload) else {
                continue;
            };
            let lines = progress.lines(self, &event, &payload).await?;
            write_out(out, &lines)?;
            if let Some(end) = progress.end(&event, &payload) {
                return end.map(|()| id);
            }
        }
    }

    /// `intent show ID`: the request, its report and its job.
    pub async fn show(&self, id: &str) -> Result<String> {
        let bytes = self
            .evaluate(Chaincode::Oracle, oracle::GET_REQUEST, &[id])
            .await?;
        let shown: RequestWithReport = parse(oracle::GET_REQUEST, &bytes)?;
        let (job, words) = match &shown.request.plan {
            Some(plan) => (
                self.get_job(id).await?,
                Some(views::plan_in_words(&self.ledger, plan).await?),
            ),
            None => (None, None),
        };
        Ok(render::request(&shown, job.as_ref(), words.as_deref()))
    }

    /// `intent list`: one page of requests, of one status or all.
    pub async fn list(
        &self,
        status: Option<&str>,
        page_size: Option<u32>,
        bookmark: Option<&str>,
    ) -> Result<String> {
        let size = page_size.map(|n| n.to_string()).unwrap_or_default();
        let bookmark = bookmark.map(bookmark_raw).transpose()?.unwrap_or_default();
        let args = [status.unwrap_or_default(), size.as_str(), bookmark.as_str()];
        let bytes = self
            .evaluate(Chaincode::Oracle, oracle::LIST_REQUESTS, &args)
            .await?;
        let page: Page<Request> = parse(oracle::LIST_REQUESTS, &bytes)?;
        Ok(render::request_list(
            &page.items,
            &bookmark_text(&page.bookmark),
        ))
    }

    /// `robots`: every robot instance with its type, availability and current step.
    pub async fn robots(&self) -> Result<String> {
        let bytes = self
            .evaluate(Chaincode::Planner, planner::LIST_ROBOTS, &[])
            .await?;
        let robots: Vec<Robot> = parse(planner::LIST_ROBOTS, &bytes)?;
        let mut jobs = BTreeMap::new();
        for step in robots.iter().filter_map(|r| r.current.as_ref()) {
            if !jobs.contains_key(&step.request_id) {
                if let Some(job) = self.get_job(&step.request_id).await? {
                    jobs.insert(step.request_id.clone(), job);
                }
            }
        }
        Ok(render::robots(&robots, &jobs))
    }

    /// `robots register`: registers (or updates) every instance of every robot type of
    /// `catalog`, one RegisterRobot each, then the conditions of its skills (oracle
    /// SetConditions) when it declares any; the table of what was registered.
    pub async fn register_fleet(
        &self,
        catalog: &Catalog,
        conditions: &Conditions,
    ) -> Result<String> {
        let mut registered = Vec::new();
        for robot_type in &catalog.robot_types {
            let skills = skills_json(robot_type, None);
            for id in &robot_type.instances {
                self.ledger
                    .submit(
                        Chaincode::Planner,
                        planner::REGISTER_ROBOT,
                        &[id, &robot_type.name, &skills],
                    )
                    .await
                    .map_err(call_error)
                    .with_context(|| format!("robot {id} ({})", robot_type.name))?;
                registered.push((id.as_str(), robot_type));
            }
        }
        if registered.is_empty() {
            bail!("the catalog lists no robot instances: give each robot type an \"instances\" list of robot ids");
        }
        let mut table = render::registered_robots(&registered);
        if !conditions.is_empty() {
            self.ledger
                .submit(
                    Chaincode::Oracle,
                    oracle::SET_CONDITIONS,
                    &[&conditions.to_json()],
                )
                .await
                .map_err(call_error)?;
            table += &format!(
                "conditions of {} skills set (oracle GetConditions shows them)\n",
                conditions.skills.len()
            );
        }
        Ok(table)
    }

    /// `reputation`: every provider's reputation and how many rounds it rests on.
    pub async fn reputation(&self) -> Result<String> {
        let bytes = self
            .evaluate(Chaincode::Oracle, oracle::GET_REPUTATIONS, &[])
            .await?;
        let views: Vec<ReputationView> = parse(oracle::GET_REPUTATIONS, &bytes)?;
        Ok(render::reputations(&views))
    }

    /// `oracle`: the channel's oracle mode and which node asks which provider.
    pub async fn oracle(&self) -> Result<String> {
        let bytes = self
            .evaluate(Chaincode::Oracle, oracle::GET_COMMITTEE, &[])
            .await?;
        let view: CommitteeView = parse(oracle::GET_COMMITTEE, &bytes)?;
        Ok(render::committee(&view))
    }

    /// `oracle mode MODE`: proposes SetOracleMode (the oracle org's admin) for requests submitted
    /// from the users' admin's approval on; empty settings take the contract's defaults. Then
    /// the view of [`Self::oracle`], the proposal among the pending changes.
    pub async fn set_oracle_mode(&self, mode: &ModeArgs) -> Result<String> {
        let quorum = mode.quorum.map(|q| q.to_string()).unwrap_or_default();
        let commit = mode
            .commit_seconds
            .map(|s| s.to_string())
            .unwrap_or_default();
        let reveal = mode
            .reveal_seconds
            .map(|s| s.to_string())
            .unwrap_or_default();
        self.ledger
            .submit(
                Chaincode::Oracle,
                oracle::SET_ORACLE_MODE,
                &[mode.mode.as_str(), &quorum, &commit, &reveal],
            )
            .await
            .map_err(call_error)?;
        self.oracle().await
    }

    /// `oracle register NODE PROVIDER MODEL`: proposes RegisterOracle (the oracle org's admin):
    /// once the users' admin approves, `node` reports (report mode) or commits to (committee
    /// mode) `provider`'s answers.
    pub async fn register_oracle(&self, node: &str, provider: &str, model: &str) -> Result<String> {
        self.ledger
            .submit(
                Chaincode::Oracle,
                oracle::REGISTER_ORACLE,
                &[node, provider, model],
            )
            .await
            .map_err(call_error)?;
        self.oracle().await
    }

    /// `oracle approve SUBJECT`: the users' admin's approval of the oracle org's admin's open
    /// committee change about `subject` (`mode`, `provider:NAME`). Then the view of
    /// [`Self::oracle`].
    pub async fn approve_committee_change(&self, subject: &str) -> Result<String> {
        let _: serde_json::Value = self
            .submit_as(
                Chaincode::Oracle,
                oracle::APPROVE_COMMITTEE_CHANGE,
                &[subject],
            )
            .await?;
        self.oracle().await
    }

    /// `oracle reject SUBJECT --reason R`: the users' admin closes the change unapplied.
    pub async fn reject_committee_change(&self, subject: &str, reason: &str) -> Result<String> {
        let _: serde_json::Value = self
            .submit_as(
                Chaincode::Oracle,
                oracle::REJECT_COMMITTEE_CHANGE,
                &[subject, reason],
            )
            .await?;
        Ok(format!(
            "rejected: the committee change about {subject} ({reason})\n"
        ))
    }

    /// `watch`: writes every event of both chaincodes, one line each (`json`: the raw event as
    /// a JSON object), until `stop` resolves.
    pub async fn watch(
        &self,
        json: bool,
        out: &mut dyn Write,
        stop: impl Future<Output = ()>,
    ) -> Result<()> {
        let mut follower = follow::open(&self.ledger, &Position::default()).await?;
        tokio::pin!(stop);
        loop {
            let event = tokio::select! {
                () = &mut stop => return Ok(()),
                event = follow::next(&mut follower) => event?,
            };
            let line = if json {
                render::event_json(&event)
            } else {
                render::event_line(&event)
            };
            write_out(out, &format!("{line}\n"))?;
        }
    }
}

/// What `oracle mode` sets: the mode, and the settings left empty take the contract's defaults
/// (quorum 2f+1 of the nodes, 60 s to commit, 60 s to reveal).
pub struct ModeArgs {
    pub mode: OracleMode,
    pub quorum: Option<usize>,
    pub commit_seconds: Option<u64>,
    pub reveal_seconds: Option<u64>,
}

/// What `--wait` knows of its request: the plan's steps, once seen.
struct Progress {
    id: String,
    steps: Option<Vec<String>>,
}

impl Progress {
    fn new(id: &str) -> Self {
        Progress {
            id: id.to_string(),
            steps: None,
        }
    }

    fn step(&self, index: usize) -> String {
        match self.steps.as_ref().and_then(|s| s.get(index)) {
            Some(step) => format!("step {index} {step}"),
            None => format!("step {index}"),
        }
    }

    /// The lines `event` adds to the request's story (none when it is about other requests).
    async fn lines<L: CommandLedger>(
        &mut self,
        commands: &LedgerCommands<L>,
        event: &LedgerEvent,
        p: &EventFields,
    ) -> Result<String> {
        let ours = p.request() == Some(self.id.as_str());
        let assigned: Vec<_> = p
            .assignments
            .iter()
            .filter(|a| a.request_id == self.id)
            .collect();
        if (!ours || event.name == events::INTENT_SUBMITTED) && assigned.is_empty() {
            return Ok(String::new());
        }
        if let Some(plan) = &p.plan {
            self.steps = Some(plan.split(';').map(str::to_string).collect());
        } else if self.steps.is_none() {
            // A planner event seen before the oracle's PlanCommitted: read the plan from the job.
            if let Some(job) = commands.get_job(&self.id).await? {
                self.steps = Some(job.plan.split(';').map(str::to_string).collect());
            }
        }
        let mut lines = String::new();
        if ours {
            match (event.name.as_str(), p.step_index, &p.reason) {
                (events::PLAN_COMMITTED, _, _) => {
                    let n = self.steps.as_ref().map_or(0, Vec::len);
                    lines += &format!(
                        "planned: {} (winner {}, {n} steps)\n",
                        p.plan.as_deref().unwrap_or_default(),
                        p.winner.as_deref().unwrap_or("?")
                    );
                }
                (events::PLAN_AWAITING_APPROVAL, _, _) => {
                    let plan = p.plan.as_deref().unwrap_or_default();
                    let words = views::plan_in_words(&commands.ledger, plan).await?;
                    lines += &render::awaiting_approval(&self.id, plan, &words);
                }
                (events::PLAN_REJECTED, _, _) => {
                    lines += "plan rejected: the providers plan the intent again with the reason\n";
                }
                (events::TASK_COMPLETED | events::JOB_COMPLETED, Some(i), _) => {
                    lines += &format!(
                        "{} completed by {}\n",
                        self.step(i),
                        p.robot_id.as_deref().unwrap_or("?")
                    );
                }
                (name, Some(i), Some(reason)) if name != events::JOB_FAILED => {
                    lines += &format!(
                        "{} failed on {}: {reason}\n",
                        self.step(i),
                        p.robot_id.as_deref().unwrap_or("?")
                    );
                }
                _ => {}
            }
        }
        for a in &assigned {
            lines += &format!(
                "step {} {}:{} assigned to {}\n",
                a.step_index, a.robot_type, a.skill, a.robot_id
            );
        }
        if ours && p.job_status == Some(JobStatus::Running) && assigned.is_empty() {
            if let (Some(steps), events::PLAN_COMMITTED | events::TASK_COMPLETED) =
                (&self.steps, event.name.as_str())
            {
                let next = p.step_index.map_or(0, |i| i + 1);
                if let Some(step) = steps.get(next) {
                    let robot_type = step.split(':').next().unwrap_or(step);
                    lines += &format!("step {next} {step} waiting for a free {robot_type}\n");
                }
            }
        }
        match (ours, event.name.as_str()) {
            (true, events::JOB_COMPLETED) => {
                let n = self.steps.as_ref().map_or(0, Vec::len);
                lines += &format!("JobCompleted: all {n} steps done\n");
            }
            (true, events::JOB_FAILED) => {
                lines += &format!(
                    "JobFailed: {}\n",
                    p.reason.as_deref().unwrap_or("no reason given")
                );
            }
            _ => {}
        }
        Ok(lines)
    }

    /// Whether the request is finished: `Ok` when its job completed, the failure otherwise.
    fn end(&self, event: &LedgerEvent, p: &EventFields) -> Option<Result<()>> {
        if p.request() != Some(self.id.as_str()) {
            return None;
        }
        match (event.name.as_str(), p.job_status) {
            (events::JOB_COMPLETED, _) | (_, Some(JobStatus::Completed)) => Some(Ok(())),
            (events::JOB_FAILED, _) | (_, Some(JobStatus::Failed)) => Some(Err(anyhow!(
                "request {}: the job failed: {}",
                self.id,
                p.reason.as_deref().unwrap_or("no reason given")
            ))),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bookmarks_are_printed_in_hex_and_read_back() {
        let raw = "\u{0}request\u{0}e932\u{0}";
        assert_eq!(bookmark_raw(&bookmark_text(raw)).unwrap(), raw);
        assert_eq!(bookmark_text(""), "");
        for bad in ["abc", "zz", "ff"] {
            let e = bookmark_raw(bad).unwrap_err().to_string();
            assert!(e.contains("is not a bookmark"), "{e}");
        }
    }
}

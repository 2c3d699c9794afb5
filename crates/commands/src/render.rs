//! What the ledger commands print: tables and one-line event descriptions, from the chaincodes'
//! answers. Step indexes are the ledger's (from 0), the ones `CompleteTask` and `GetJob` use.

use comfy_table::{presets::UTF8_FULL_CONDENSED, Table};
use skillchain_api::committee::{CommitteeView, OracleMode};
use skillchain_api::events;
use skillchain_api::events::EventFields;
use skillchain_api::oracle::{Approval, Request};
use skillchain_api::oracle::{ReputationView, RequestWithReport};
use skillchain_api::planner::{Assignment, Job, Robot};
use skillchain_api::report::Report;
use skillchain_api::report::{Selection, VerifiedRound};
use skillchain_api::roster::{RosterUpdate, RosterView};
use skillchain_client::LedgerEvent;
use skillchain_plan::RobotType;
use std::collections::BTreeMap;
use std::fmt::Write;

/// A table in the commands' style (the demo's too), `header` its first row.
pub fn table<const N: usize>(header: [&str; N]) -> Table {
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(header);
    t
}

/// `text` cut to `max` characters, with an ellipsis when cut.
fn cut(text: &str, max: usize) -> String {
    let one_line = text.replace(['\n', '\t'], " ");
    if one_line.chars().count() <= max {
        one_line
    } else {
        let kept: String = one_line.chars().take(max.saturating_sub(1)).collect();
        format!("{kept}…")
    }
}

/// `intent show`: the request, its plan and the plan in `words`, its report (answers, matrix,
/// winner) and its job.
pub fn request(shown: &RequestWithReport, job: Option<&Job>, words: Option<&str>) -> String {
    let r = &shown.request;
    let mut out = String::new();
    let _ = writeln!(out, "request    {}", r.id);
    let _ = writeln!(out, "intent     {}", r.intent);
    let _ = writeln!(out, "status     {}", r.status.as_str());
    let _ = writeln!(
        out,
        "requester  {} ({}) at {}",
        r.requester, r.requester_msp, r.created_at
    );
    if let (Some(plan), Some(at)) = (&r.plan, &r.planned_at) {
        let _ = writeln!(
            out,
            "plan       {plan} (winner {}, at {at})",
            r.winner.as_deref().unwrap_or("?")
        );
    }
    if let Some(words) = words {
        let _ = writeln!(out, "           In words: {words}");
    }
    if let Some(approval) = &r.approval {
        out += &approval_lines(r, approval);
    }
    if let Some(reason) = &r.fail_reason {
        let _ = writeln!(out, "failed     {reason}");
    }
    if r.plan.is_none() && r.fail_reason.is_none() {
        let _ = writeln!(
            out,
            "           waiting for the oracle's plan (expires at {})",
            r.expires_at
        );
    }
    if let Some(report) = &shown.report {
        let _ = writeln!(
            out,
            "\nreport by {} (tx {})",
            report.submitted_by, report.tx_id
        );
        out += &answers(&report.submitted, &report.verified);
        let _ = writeln!(out, "\nsimilarity matrix ({})", report.verified.method);
        out += &matrix(&report.verified);
        out.push('\n');
        out += &winner(&report.verified.selection);
    }
    match job {
        Some(job) => {
            out.push('\n');
            out += &job_table(job);
        }
        None if r.awaits_approval() => {}
        None if r.plan.is_some() => out += "\nno job on the planner for this request\n",
        None => {}
    }
    out
}

/// The approval lines of `intent show`: its state, who asked for it, every rejection and, while
/// the plan waits, how to answer.
fn approval_lines(r: &Request, approval: &Approval) -> String {
    let mut out = String::new();
    let asked = approval.asked_by.described();
    let _ = writeln!(out, "approval   {} ({asked})", approval.state.as_str());
    for rejected in &approval.rejections {
        let _ = writeln!(
            out,
            "rejected   {} by {} at {}: {}",
            rejected.plan, rejected.rejected_by, rejected.rejected_at, rejected.reason
        );
    }
    if let (Some(by), Some(at)) = (&approval.decided_by, approval.decided_at) {
        let _ = writeln!(out, "decided    by {by} at {at}");
    }
    if r.awaits_approval() {
        let _ = writeln!(
            out,
            "           the plan waits for its requester's answer until {}: skillchain intent approve {id}, or skillchain intent reject {id} --reason WHY",
            r.expires_at,
            id = r.id
        );
    }
    out
}

/// What `intent submit --wait` prints when the plan waits for approval: the plan, in words,
/// and how to answer.
pub fn awaiting_approval(id: &str, plan: &str, words: &str) -> String {
    format!(
        "planned, waiting for your approval: {plan}\n  In words: {words}\n  approve: skillchain intent approve {id}\n  reject:  skillchain intent reject {id} --reason WHY\n"
    )
}

fn answers(report: &Report, round: &VerifiedRound) -> String {
    let mut t = table(["provider", "model", "answer", "parsed plan", "latency"]);
    for a in &report.answers {
        let parsed = round.scores.iter().find(|s| s.provider == a.provider);
        let answer = match (&a.raw_answer, a.reason) {
            (Some(raw), _) => cut(raw, 60),
            (None, Some(reason)) => {
                let detail = a.detail.as_deref().unwrap_or_default();
                format!(
                    "no answer ({}) {}",
                    format!("{reason:?}").to_lowercase(),
                    detail
                )
                .trim_end()
                .to_string()
            }
            (None, None) => "no answer".to_string(),
        };
        let plan = match parsed.and_then(|s| s.plan.as_deref()) {
            Some(plan) => plan.to_string(),
            None if a.raw_answer.is_some() => "invalid: scored as an empty plan".to_string(),
            None => "scored as an empty plan".to_string(),
        };
        let latency = a
            .latency_ms
            .map(|ms| format!("{ms} ms"))
            .unwrap_or_default();
        t.add_row([a.provider.clone(), a.model.clone(), answer, plan, latency]);
    }
    format!("{t}\n")
}

/// The pairwise similarities, one row and column per provider, with each row's consensus score
/// (row sum), the reputation it was weighed by, the weighted score and the reputation after the
/// round.
pub fn matrix(round: &VerifiedRound) -> String {
    let mut header = vec!["".to_string()];
    header.extend(round.providers.iter().cloned());
    header.extend(["row sum", "reputation", "weighted", "new reputation"].map(String::from));
    let mut t = Table::new();
    t.load_preset(UTF8_FULL_CONDENSED);
    t.set_header(header);
    for (i, provider) in round.providers.iter().enumerate() {
        let mut row = vec![provider.clone()];
        row.extend(
            round
                .matrix
                .get(i)
                .into_iter()
                .flatten()
                .map(|h| h.to_string()),
        );
        match round.scores.iter().find(|s| &s.provider == provider) {
            Some(s) => row.extend([
                s.row_sum.to_string(),
                format!(
                    "{:.2}",
                    s.reputation_before.value(round.initial_reputation).as_f64()
                ),
                format!("{:.4}", s.weighted),
                format!(
                    "{:.2}",
                    s.reputation_after.value(round.initial_reputation).as_f64()
                ),
            ]),
            None => row.extend(["?", "?", "?", "?"].map(String::from)),
        }
        t.add_row(row);
    }
    format!("{t}\n")
}

fn winner(selection: &Selection) -> String {
    match selection {
        Selection::Winner {
            provider,
            plan,
            reason,
            ..
        } => format!("winner     {provider}: {plan}\nwhy        {reason}\n"),
        Selection::NoValidPlan => "winner     none: no provider gave a valid plan\n".to_string(),
    }
}

/// A job: its status and one row per step with the robot that has or had it.
pub fn job_table(job: &Job) -> String {
    let mut out = format!(
        "job        {} since {}",
        job.status.as_str(),
        job.created_at
    );
    if let Some(at) = &job.finished_at {
        let _ = write!(out, ", finished at {at}");
    }
    out.push('\n');
    if let Some(reason) = &job.fail_reason {
        let _ = writeln!(out, "failed     {reason}");
    }
    let mut t = table([
        "step",
        "robot type",
        "skill",
        "status",
        "robot",
        "attempts",
        "done at",
    ]);
    for s in &job.steps {
        t.add_row([
            s.index.to_string(),
            s.robot_type.clone(),
            s.skill.clone(),
            s.status.as_str().to_string(),
            s.robot_id.clone().unwrap_or_default(),
            s.attempts.len().to_string(),
            s.completed_at.map(|t| t.to_string()).unwrap_or_default(),
        ]);
    }
    let _ = writeln!(out, "{t}");
    out
}

/// `intent list`: one row per request, and how to get the next page.
pub fn request_list(requests: &[Request], bookmark: &str) -> String {
    if requests.is_empty() {
        return "no requests\n".to_string();
    }
    let mut t = table(["request", "status", "intent", "requester", "created at"]);
    for r in requests {
        t.add_row([
            r.id.clone(),
            r.status.as_str().to_string(),
            cut(&r.intent, 40),
            r.requester.clone(),
            r.created_at.to_string(),
        ]);
    }
    let mut out = format!("{t}\n");
    if !bookmark.is_empty() {
        let _ = writeln!(out, "more: --bookmark {bookmark}");
    }
    out
}

/// `robots`: one row per instance; `jobs` are the jobs of the robots' current steps.
/// What `robots register` registered: one row per instance.
pub fn registered_robots(registered: &[(&str, &RobotType)]) -> String {
    let mut t = table(["robot", "type", "skills"]);
    for (id, robot_type) in registered {
        t.add_row([
            id.to_string(),
            robot_type.name.clone(),
            robot_type.skill_names().join(", "),
        ]);
    }
    format!("{t}\nregistered {} robots\n", registered.len())
}

pub fn robots(robots: &[Robot], jobs: &BTreeMap<String, Job>) -> String {
    if robots.is_empty() {
        return "no robots registered\n".to_string();
    }
    let mut t = table([
        "robot",
        "type",
        "available",
        "status",
        "current step",
        "steps done",
    ]);
    for r in robots {
        let available = match (r.available, &r.unavailable_reason) {
            (true, _) => "yes".to_string(),
            (false, Some(reason)) => format!("no: {reason}"),
            (false, None) => "no".to_string(),
        };
        let current = match &r.current {
            Some(step) => {
                let what = jobs
                    .get(&step.request_id)
                    .and_then(|j| j.steps.get(step.step_index))
                    .map(|s| format!(" {}:{}", s.robot_type, s.skill))
                    .unwrap_or_default();
                format!("{}{what} of {}", step.step_index, step.request_id)
            }
            None => String::new(),
        };
        t.add_row([
            r.id.clone(),
            r.robot_type.clone(),
            available,
            format!("{:?}", r.status).to_uppercase(),
            current,
            r.completed_steps.to_string(),
        ]);
    }
    format!("{t}\n")
}

/// `reputation`: every registered provider.
pub fn reputations(views: &[ReputationView]) -> String {
    if views.is_empty() {
        return "no providers registered\n".to_string();
    }
    let mut t = table(["provider", "model", "reputation", "rounds"]);
    for v in views {
        t.add_row([
            v.provider.clone(),
            v.model.clone(),
            format!("{:.2}", v.value),
            v.rounds.to_string(),
        ]);
    }
    format!("{t}\n")
}

/// `members`: the member orgs and the open changes of the roster, with what each still needs.
pub fn roster(view: &RosterView) -> String {
    if view.members.is_empty() && view.proposals.is_empty() {
        return "no roster founded yet (skillchain members found MSP[:vendor]...)\n".to_string();
    }
    let mut t = table(["member org", "robot vendor"]);
    for m in &view.members {
        t.add_row([m.msp.clone(), if m.vendor { "yes" } else { "" }.to_string()]);
    }
    let mut text = format!("{t}\n");
    for p in &view.proposals {
        text += &format!(
            "open: {} (proposed by {}, approved by {}); needs {}\n",
            p.proposal.change.described(),
            p.proposal.proposed_by,
            p.proposal.approvals.join(", "),
            p.needs
        );
    }
    text
}

/// What a proposal or an approval of a roster change did: `in effect: …` with the roster (and
/// the robots a retirement took out of service), or `waiting: …` with what it still needs.
pub fn roster_update(update: &RosterUpdate) -> String {
    let change = update.proposal.change.described();
    match (&update.roster, &update.needs) {
        (Some(members), _) => {
            let members: Vec<String> = members
                .iter()
                .map(|m| match m.vendor {
                    true => format!("{} (robot vendor)", m.msp),
                    false => m.msp.clone(),
                })
                .collect();
            let mut text = format!("in effect: {change}; the members: {}\n", members.join(", "));
            if !update.robots_retired.is_empty() {
                text += &format!(
                    "robots taken out of service: {}\n",
                    update.robots_retired.join(", ")
                );
            }
            text
        }
        (None, needs) => format!(
            "waiting: {change}, approved by {}; needs {}\n",
            update.proposal.approvals.join(", "),
            needs.as_deref().unwrap_or("more approvals")
        ),
    }
}

/// `oracle`: the mode with what it trusts, its quorum and phases, and which node asks which
/// provider.
pub fn committee(view: &CommitteeView) -> String {
    let s = &view.settings;
    let mut text = match s.mode {
        OracleMode::Committee => format!(
            "committee mode: each node commits to its own provider's answer before any is revealed ({}, {} s to commit, {} s to reveal)\n",
            match view.nodes.len() {
                0 => "no node registered yet".to_string(),
                n => format!("quorum {} of {n} nodes", view.effective_quorum),
            },
            s.commit_seconds,
            s.reveal_seconds
        ),
        OracleMode::Report => "report mode (the paper's): one oracle node reports every provider's answer, and is trusted to report them as given\n".to_string(),
    };
    if !s.set_by.is_empty() {
        text += &format!("set by {}", s.set_by);
        if !s.approved_by.is_empty() {
            text += &format!(", approved by {}", s.approved_by);
        }
        text += "\n";
    }
    if view.nodes.is_empty() {
        text += "no providers registered (skillchain oracle register NODE PROVIDER MODEL)\n";
    } else {
        let mut t = table(["oracle node", "provider"]);
        for n in &view.nodes {
            t.add_row([n.oracle_id.clone(), n.provider.clone()]);
        }
        text += &format!("{t}\n");
    }
    for c in &view.pending {
        text += &format!(
            "waiting for the users' admin: {} {} (proposed by {}; skillchain oracle approve {})\n",
            c.function,
            c.args.join(" "),
            c.proposed_by,
            c.subject
        );
    }
    text
}

fn assignment(a: &Assignment) -> String {
    format!(
        "step {} {}:{} assigned to {}",
        a.step_index, a.robot_type, a.skill, a.robot_id
    )
}

/// `watch`: one readable line per event.
pub fn event_line(event: &LedgerEvent) -> String {
    let head = format!("block {} {} {}", event.block, event.chaincode, event.name);
    let Some(p) = EventFields::parse(&event.payload) else {
        return format!(
            "{head}: {}",
            cut(&String::from_utf8_lossy(&event.payload), 200)
        );
    };
    let mut parts = Vec::new();
    if let Some(request) = p.request() {
        parts.push(format!("request {request}"));
    }
    if let (Some(intent), Some(requester)) = (&p.intent, &p.requester) {
        parts.push(format!("by {requester}: {:?}", cut(intent, 80)));
    }
    if let Some(plan) = &p.plan {
        parts.push(format!(
            "plan {plan} (winner {})",
            p.winner.as_deref().unwrap_or("?")
        ));
    }
    let who = p.robot_id.as_deref().unwrap_or("?");
    match (event.name.as_str(), p.step_index, &p.reason) {
        (events::TASK_COMPLETED | events::JOB_COMPLETED, Some(index), _) => {
            parts.push(format!("step {index} done by {who}"))
        }
        (_, Some(index), Some(reason)) => {
            parts.push(format!("step {index} on {who} failed: {reason}"))
        }
        (_, None, Some(reason)) => parts.push(format!("failed: {reason}")),
        _ => {}
    }
    parts.extend(p.assignments.iter().map(|a| {
        if Some(a.request_id.as_str()) == p.request() {
            assignment(a)
        } else {
            format!("{} (request {})", assignment(a), a.request_id)
        }
    }));
    if let Some(status) = p.job_status {
        parts.push(format!("job {}", status.as_str()));
    }
    format!("{head}: {}", parts.join("; "))
}

/// `watch --json`: the event as one JSON object (the payload as JSON when it is JSON).
pub fn event_json(event: &LedgerEvent) -> String {
    let payload = serde_json::from_slice::<serde_json::Value>(&event.payload)
        .unwrap_or_else(|_| String::from_utf8_lossy(&event.payload).into_owned().into());
    serde_json::json!({
        "block": event.block,
        "txId": event.tx_id,
        "chaincode": event.chaincode,
        "event": event.name,
        "payload": payload,
    })
    .to_string()
}

//! The console's pages as HTML, rendered on the server from the view models. Every text that
//! comes from the ledger is escaped; the part of a page that live updates replace is `#live`.

use crate::blocks::{BlockView, Field};
use crate::model::{
    IntentDetail, IntentsPage, ReputationHistory, RobotTypeView, VoteView, INTENTS_PER_PAGE,
    ROUNDS_SHOWN,
};
use crate::svg;
use skillchain_api::oracle::{Approval, RequestStatus};
use skillchain_api::planner::{Job, RobotStatus};
use skillchain_api::time::Timestamp;
use std::fmt::Write;

/// `text` safe inside HTML text and attribute values.
pub fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The pages of the navigation bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Nav {
    Intents,
    Robots,
    Reputation,
    Blocks,
}

/// What every page shows around its content: who the console acts as.
pub struct Chrome {
    /// `user1@UsersMSP`: the identity that signs what the console submits.
    pub identity: String,
}

impl Chrome {
    /// A whole page: navigation, `live` (replaced on every ledger event) and `fixed` (kept, such
    /// as a form being typed into) above it.
    fn page(&self, here: Nav, title: &str, fixed: &str, live: &str) -> String {
        let mut nav = String::new();
        for (item, href, name) in [
            (Nav::Intents, "/intents", "Intents"),
            (Nav::Robots, "/robots", "Robots"),
            (Nav::Reputation, "/reputation", "Reputation"),
            (Nav::Blocks, "/blocks", "Blocks"),
        ] {
            let class = if item == here { r#" class="here""# } else { "" };
            let _ = write!(nav, r#"<a href="{href}"{class}>{name}</a>"#);
        }
        format!(
            r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title} · SkillChain console</title>
<link rel="stylesheet" href="/assets/console.css"></head>
<body><header><span class="brand">SkillChain</span>{nav}<span class="who">as {identity}</span><span id="connection">connecting…</span></header>
<main>{fixed}<div id="live">{live}</div></main>
<script src="/assets/live.js"></script></body></html>
"#,
            title = esc(title),
            identity = esc(&self.identity),
        )
    }

    /// A page that could not be built, with the reason.
    pub fn error_page(&self, here: Nav, title: &str, message: &str) -> String {
        self.page(
            here,
            title,
            "",
            &format!(
                r#"<h1>{}</h1><div class="error">{}</div>"#,
                esc(title),
                esc(message)
            ),
        )
    }
}

fn badge(status: &str) -> String {
    format!(r#"<span class="status {0}">{0}</span>"#, esc(status))
}

/// How long ago `then` was, roughly.
pub fn age(then: Timestamp, now: Timestamp) -> String {
    let s = (now.seconds - then.seconds).max(0);
    match s {
        0..=119 => format!("{s} s"),
        120..=7199 => format!("{} min", s / 60),
        7200..=172_799 => format!("{} h", s / 3600),
        _ => format!("{} d", s / 86_400),
    }
}

fn request_link(id: &str) -> String {
    format!(
        r#"<a class="id" href="/intents/{0}">{1}</a>"#,
        esc(id),
        esc(&short_id(id))
    )
}

/// The first characters of an id, enough to tell requests apart on a page.
fn short_id(id: &str) -> String {
    id.chars().take(12).collect()
}

fn tx_link(tx_id: &str) -> String {
    format!(r#"<a class="id" href="/tx/{0}">{0}</a>"#, esc(tx_id))
}

/// What an intent's Reject form holds (the reason as typed), and what became of the last answer
/// (`answered`: `approved` or `rejected`, from the redirect after it).
#[derive(Debug, Default)]
pub struct AnswerForm {
    pub reason: String,
    pub error: Option<String>,
    pub answered: Option<String>,
}

/// The approval's rows of an intent's table: its state, who asked for it, every rejection.
fn approval_rows(approval: &Approval) -> String {
    let asked = approval.asked_by.described();
    let mut rows = format!(
        r#"<tr><th>approval</th><td id="approval-state">{} <span class="muted">{asked}</span>{}</td></tr>"#,
        badge(approval.state.as_str()),
        approval
            .decided_by
            .as_deref()
            .map(|by| format!(" by {}", esc(by)))
            .unwrap_or_default()
    );
    for rejected in &approval.rejections {
        let _ = write!(
            rows,
            r#"<tr><th>rejected</th><td class="rejection"><code>{}</code> by {} at {}: {}</td></tr>"#,
            esc(&rejected.plan),
            esc(&rejected.rejected_by),
            rejected.rejected_at,
            esc(&rejected.reason)
        );
    }
    rows
}

/// What the intent form holds: the text as typed, and what became of the last submission.
#[derive(Debug, Default)]
pub struct IntentForm {
    pub text: String,
    pub error: Option<String>,
    /// The request id of an intent just submitted.
    pub submitted: Option<String>,
}

impl Chrome {
    /// The form and one page of intents; `older_page`: not the newest page.
    pub fn intents(
        &self,
        shown: &IntentsPage,
        now: Timestamp,
        form: &IntentForm,
        older_page: bool,
    ) -> String {
        let rows = &shown.rows;
        let mut fixed = String::from("<h1>Intents</h1>");
        if let Some(id) = &form.submitted {
            let _ = write!(
                fixed,
                r#"<div class="notice" id="submitted">Submitted: request {}; it is planned and executed below.</div>"#,
                request_link(id)
            );
        }
        if let Some(error) = &form.error {
            let _ = write!(
                fixed,
                r#"<div class="error" id="form-error">{}</div>"#,
                esc(error)
            );
        }
        let _ = write!(
            fixed,
            r#"<form method="post" action="/intents"><label for="intent">A new intent, submitted as {}:</label><br>
<textarea id="intent" name="intent" required placeholder="Weld these two plates">{}</textarea><br><button type="submit" id="submit">Submit intent</button></form>"#,
            esc(&self.identity),
            esc(&form.text)
        );
        let mut counts = std::collections::BTreeMap::new();
        for row in rows {
            *counts.entry(row.status.as_str()).or_insert(0) += 1;
        }
        let summary: Vec<String> = counts.iter().map(|(s, n)| format!("{n} {s}")).collect();
        let mut live = format!(
            r#"<h2>{} {} intents</h2><p class="muted">{} (at most {INTENTS_PER_PAGE} a page, newest first){}</p>"#,
            if older_page { "Older:" } else { "The newest" },
            rows.len(),
            summary.join(" · "),
            if older_page {
                r#" · <a id="newest" href="/intents">the newest</a>"#
            } else {
                ""
            }
        );
        live += r#"<table id="intents"><tr><th>status</th><th>intent</th><th>requester</th><th>age</th><th>steps</th><th>winner</th><th>request</th></tr>"#;
        for row in rows {
            let r = &row.request;
            let _ = write!(
                live,
                r#"<tr data-request="{id}"><td class="intent-status">{}</td><td><a href="/intents/{id}">{}</a></td><td>{} <span class="muted">{}</span></td><td class="age">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>"#,
                badge(row.status.as_str()),
                esc(&r.intent),
                esc(&r.requester),
                esc(&r.requester_msp),
                age(r.created_at, now),
                row.progress
                    .map(|(done, all)| format!("{done}/{all}"))
                    .unwrap_or_default(),
                esc(r.winner.as_deref().unwrap_or("")),
                request_link(&r.id),
                id = esc(&r.id),
            );
        }
        live += "</table>";
        if let Some(bookmark) = &shown.older {
            let _ = write!(
                live,
                r#"<p><a id="older" href="/intents?older={}">Older intents →</a></p>"#,
                percent_encoding::utf8_percent_encode(bookmark, percent_encoding::NON_ALPHANUMERIC)
            );
        }
        self.page(Nav::Intents, "Intents", &fixed, &live)
    }

    /// The page of one intent; while its plan waits for approval, the plan in words and the
    /// Approve and Reject forms above the live part (`answer`: what became of the last answer).
    pub fn intent(&self, d: &IntentDetail, now: Timestamp, answer: &AnswerForm) -> String {
        let r = &d.request;
        let fixed = self.answer_forms(d, answer);
        let mut live = format!(
            r#"<h1>Intent {}</h1><p id="intent-text"><b>{}</b></p>
<table><tr><th>request</th><td class="id">{}</td></tr><tr><th>requester</th><td>{} ({})</td></tr><tr><th>submitted</th><td>{} ({} ago)</td></tr>"#,
            badge(d.status.as_str()),
            esc(&r.intent),
            esc(&r.id),
            esc(&r.requester),
            esc(&r.requester_msp),
            r.created_at,
            age(r.created_at, now)
        );
        match r.status {
            RequestStatus::Pending => {
                let _ = write!(
                    live,
                    "<tr><th>waiting</th><td>for the oracle's plan, until {}</td></tr>",
                    r.expires_at
                );
            }
            RequestStatus::Planned => {
                let words = d.plan_words.as_deref().map_or(String::new(), |words| {
                    format!(
                        r#"<br><span id="plan-words">In words: {}</span>"#,
                        esc(words)
                    )
                });
                let _ = write!(
                    live,
                    "<tr><th>plan</th><td><code>{}</code>{words}</td></tr>",
                    esc(r.plan.as_deref().unwrap_or(""))
                );
            }
            RequestStatus::Failed => {
                let _ = write!(
                    live,
                    r#"<tr><th>failed</th><td class="invalid-text">{}</td></tr>"#,
                    esc(r.fail_reason.as_deref().unwrap_or(""))
                );
            }
        }
        if let Some(approval) = &r.approval {
            live += &approval_rows(approval);
        }
        live += "</table>";
        if let Some(vote) = &d.vote {
            live += &vote_html(vote);
        }
        if let Some(job) = &d.job {
            live += &job_html(job, now);
        }
        live += "<h2>Transactions</h2><table><tr><th>transaction</th><th>committed</th><th>left the request</th></tr>";
        for h in &d.history {
            let _ = write!(
                live,
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                tx_link(&h.tx_id),
                h.timestamp.map(|t| t.to_string()).unwrap_or_default(),
                h.status.map(|s| badge(s.as_str())).unwrap_or_default()
            );
        }
        // AssignPlan runs inside SubmitPlan (chaincode to chaincode): usually a transaction above.
        if let Some(job) = d
            .job
            .as_ref()
            .filter(|j| d.history.iter().all(|h| h.tx_id != j.created_tx_id))
        {
            let _ = write!(
                live,
                "<tr><td>{}</td><td>{}</td><td>the job created (AssignPlan, called by OracleSC)</td></tr>",
                tx_link(&job.created_tx_id),
                job.created_at
            );
        }
        live += "</table>";
        self.page(
            Nav::Intents,
            &format!("Intent {}", short_id(&r.id)),
            &fixed,
            &live,
        )
    }

    /// The notices of the last answer and, while the plan waits for approval, the plan in
    /// words with the Approve and Reject forms (posted as the console's identity).
    fn answer_forms(&self, d: &IntentDetail, answer: &AnswerForm) -> String {
        let r = &d.request;
        let mut out = String::new();
        let said = match answer.answered.as_deref() {
            Some("approved") => Some("Approved: the plan is the job now; the robots start below."),
            Some("rejected") => Some("Rejected: the intent is planned again with your reason, or failed if it was rejected before."),
            _ => None,
        };
        if let Some(said) = said {
            let _ = write!(out, r#"<div class="notice" id="answered">{said}</div>"#);
        }
        if let Some(error) = &answer.error {
            let _ = write!(
                out,
                r#"<div class="error" id="answer-error">{}</div>"#,
                esc(error)
            );
        }
        if !r.awaits_approval() {
            return out;
        }
        let id = esc(&r.id);
        let _ = write!(
            out,
            r#"<section id="approval"><h2>This plan waits for approval</h2>
<p id="approval-words">In words: {words}</p>
<p class="muted">Its requester {requester} ({msp}), or an admin of {msp}, answers until {expires}; this console answers as {identity}.</p>
<form method="post" action="/intents/{id}/approve"><button type="submit" id="approve">Approve: run this plan</button></form>
<form method="post" action="/intents/{id}/reject"><label for="reason">Or reject it, saying what is wrong: the providers plan the intent once more with your reason, and a second rejection fails it.</label><br>
<textarea id="reason" name="reason" required placeholder="The part must be photographed before it is painted">{reason}</textarea><br><button type="submit" id="reject">Reject the plan</button></form></section>"#,
            words = esc(d
                .plan_words
                .as_deref()
                .unwrap_or(r.plan.as_deref().unwrap_or(""))),
            requester = esc(&r.requester),
            msp = esc(&r.requester_msp),
            expires = r.expires_at,
            identity = esc(&self.identity),
            reason = esc(&answer.reason),
        );
        out
    }
}

fn vote_html(v: &VoteView) -> String {
    let mut out = format!(
        r#"<h2>The oracle's vote</h2><p class="muted">Report by {} in transaction {}; every endorsing peer re-parsed the answers and re-ran the vote ({}).</p>"#,
        esc(&v.submitted_by),
        tx_link(&v.tx_id),
        esc(&v.method)
    );
    out += r#"<table id="answers"><tr><th>provider</th><th>model</th><th>raw answer</th><th>parsed plan</th><th>latency</th></tr>"#;
    for a in &v.answers {
        let raw = match &a.raw {
            Some(raw) => format!("<pre>{}</pre>", esc(raw)),
            None => r#"<span class="muted">none</span>"#.to_string(),
        };
        let plan = match &a.plan {
            Ok(plan) => format!("<code>{}</code>", esc(plan)),
            Err(why) => format!(
                r#"<span class="invalid-text">{}</span><br><span class="muted">scored as an empty plan</span>"#,
                esc(why)
            ),
        };
        let _ =
            write!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{raw}</td><td>{plan}</td><td class=\"num\">{}</td></tr>",
            esc(&a.provider),
            esc(&a.model),
            a.latency_ms.map(|ms| format!("{ms} ms")).unwrap_or_default()
        );
    }
    out += "</table><h2>Similarity matrix</h2>";
    out += &svg::heatmap(
        &v.providers,
        &v.matrix,
        v.winner.as_ref().map(|(w, _, _)| w.as_str()),
    );
    out += r#"<h2>Row sums × reputation</h2><table id="scores"><tr><th>provider</th><th>row sum</th><th>× reputation</th><th>= weighted</th><th>reputation after</th></tr>"#;
    for row in &v.rows {
        let _ = write!(
            out,
            r#"<tr{}><td>{}</td><td class="num">{}</td><td class="num">{:.2}</td><td class="num">{:.4}</td><td class="num">{:.2}</td></tr>"#,
            if row.winner { r#" class="winner""# } else { "" },
            esc(&row.provider),
            row.row_sum,
            row.reputation_before,
            row.weighted,
            row.reputation_after
        );
    }
    out += "</table>";
    match &v.winner {
        Some((provider, plan, reason)) => {
            let _ = write!(
                out,
                r#"<p id="winner">Winner: <b>{}</b> with <code>{}</code><br><span class="muted">{}</span></p>"#,
                esc(provider),
                esc(plan),
                esc(reason)
            );
        }
        None => out += r#"<p id="winner">No winner: no provider gave a valid plan.</p>"#,
    }
    out
}

fn job_html(job: &Job, now: Timestamp) -> String {
    let mut out = format!(
        "<h2>The job {}</h2><p class=\"muted\">One lane per robot instance; each bar is an attempt at a step (green done, blue running, red failed, orange expired), in seconds since the job was created.</p>",
        badge(job.status.as_str())
    );
    out += &svg::timeline(job, now);
    if let Some(reason) = &job.fail_reason {
        let _ = write!(out, r#"<div class="error">{}</div>"#, esc(reason));
    }
    out += r#"<table id="steps"><tr><th>#</th><th>step</th><th>state</th><th>robot</th><th>assigned</th><th>ended</th><th>attempts</th></tr>"#;
    for s in &job.steps {
        let last = s.attempts.last();
        let _ = write!(
            out,
            "<tr><td>{}</td><td><code>{}:{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td></tr>",
            s.index,
            esc(&s.robot_type),
            esc(&s.skill),
            badge(s.status.as_str()),
            esc(s.robot_id.as_deref().unwrap_or("")),
            last.map(|a| a.assigned_at.to_string()).unwrap_or_default(),
            last.and_then(|a| a.ended_at).map(|t| t.to_string()).unwrap_or_default(),
            s.attempts.len()
        );
    }
    out + "</table>"
}

impl Chrome {
    pub fn robots(&self, views: &[RobotTypeView]) -> String {
        let mut live = String::from("<h1>Robots</h1><div class=\"cards\">");
        for v in views {
            let skills: Vec<String> = v
                .robot_type
                .skills
                .iter()
                .map(|s| format!("<code>{}</code>", esc(&s.name)))
                .collect();
            let _ = write!(
                live,
                r#"<div class="card robot-type"><h2>{} <span class="muted">{}</span></h2><p>skills: {}</p><table><tr><th>robot</th><th>state</th><th>working on</th><th>done</th></tr>"#,
                esc(&v.robot_type.name),
                esc(&v.robot_type.role),
                skills.join(" ")
            );
            for row in &v.robots {
                let r = &row.robot;
                let state = match (r.available, r.status) {
                    (false, _) => "OUT OF SERVICE",
                    (true, RobotStatus::Idle) => "IDLE",
                    (true, RobotStatus::Busy) => "BUSY",
                };
                let working = match &row.working_on {
                    Some((request, intent, step)) => format!(
                        "step {} <code>{}:{}</code> of {} <span class=\"muted\">{}</span>",
                        step.index,
                        esc(&step.robot_type),
                        esc(&step.skill),
                        request_link(request),
                        esc(intent)
                    ),
                    None => r.unavailable_reason.as_deref().map(esc).unwrap_or_default(),
                };
                let _ = write!(
                    live,
                    r#"<tr data-robot="{0}"><td>{0}</td><td>{1}</td><td>{2}</td><td class="num">{3}</td></tr>"#,
                    esc(&r.id),
                    badge(state),
                    working,
                    r.completed_steps
                );
            }
            live += "</table>";
            if v.queue.is_empty() {
                live += r#"<p class="muted">queue: empty</p>"#;
            } else {
                let _ = write!(live, "<p>queue ({}), oldest first:</p><ol>", v.queue.len());
                for q in &v.queue {
                    let _ = write!(
                        live,
                        "<li>step {} <code>{}</code> of {} <span class=\"muted\">{}</span></li>",
                        q.step.index,
                        esc(&q.step.skill),
                        request_link(&q.request_id),
                        esc(&q.intent)
                    );
                }
                live += "</ol>";
            }
            live += "</div>";
        }
        live += "</div>";
        self.page(Nav::Robots, "Robots", "", &live)
    }

    pub fn reputation(&self, h: &ReputationHistory) -> String {
        let mut providers: Vec<String> = h.standings.iter().map(|s| s.provider.clone()).collect();
        providers.sort();
        let mut standings = h.standings.clone();
        standings.sort_by(|a, b| {
            b.value
                .total_cmp(&a.value)
                .then(a.provider.cmp(&b.provider))
        });
        let mut live = format!(
            "<h1>Reputation</h1><p class=\"muted\">Each provider's running mean after every round, replayed from the row sums in the reports on the ledger; all start at {:.2}. {} rounds, of the newest {ROUNDS_SHOWN} requests.</p>",
            h.initial,
            h.rounds.len()
        );
        live += &svg::reputation(&providers, h.initial, &h.rounds);
        live += r#"<h2>Standings</h2><table id="standings"><tr><th>#</th><th>provider</th><th>model</th><th>reputation</th><th>rounds</th></tr>"#;
        for (i, s) in standings.iter().enumerate() {
            let _ = write!(
                live,
                r#"<tr><td>{}</td><td>{}</td><td>{}</td><td class="num">{:.2}</td><td class="num">{}</td></tr>"#,
                i + 1,
                esc(&s.provider),
                esc(&s.model),
                s.value,
                s.rounds
            );
        }
        live += "</table>";
        self.page(Nav::Reputation, "Reputation", "", &live)
    }

    pub fn blocks(&self, height: u64, blocks: &[(u64, Result<BlockView, String>)]) -> String {
        let mut live = format!(
            "<h1>Blocks</h1><p class=\"muted\">Channel height {height}; the latest blocks, newest first, as the gateway peer's ledger holds them (qscc).</p>"
        );
        for (number, block) in blocks {
            let _ = write!(live, r#"<h2 id="block-{number}">Block {number}</h2>"#);
            let b = match block {
                Ok(b) => b,
                Err(e) => {
                    let _ = write!(
                        live,
                        r#"<div class="error">cannot read block {number}: {}</div>"#,
                        esc(e)
                    );
                    continue;
                }
            };
            let _ = write!(
                live,
                r#"<p class="muted">data hash <code>{}</code> · previous <code>{}</code></p><table class="block"><tr><th>transaction</th><th>type</th><th>chaincode</th><th>function</th><th>event</th><th>creator</th><th>validation</th></tr>"#,
                esc(&b.data_hash),
                esc(&b.previous_hash)
            );
            for tx in &b.transactions {
                match tx {
                    Ok(t) => {
                        let _ = write!(
                            live,
                            r#"<tr id="tx-{id}"><td class="id">{id}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} {}</td><td>{}</td></tr>"#,
                            esc(&t.kind),
                            field(&t.chaincode),
                            field(&t.function),
                            esc(t.event.as_deref().unwrap_or("")),
                            field(&t.creator_msp),
                            field(&t.creator_name),
                            badge(&t.validation),
                            id = esc(&t.tx_id),
                        );
                    }
                    Err(e) => {
                        let _ = write!(
                            live,
                            r#"<tr><td colspan="7" class="invalid-text">{}</td></tr>"#,
                            esc(e)
                        );
                    }
                }
            }
            live += "</table>";
        }
        if let Some((oldest, _)) = blocks.last() {
            if *oldest > 0 {
                let _ = write!(
                    live,
                    r#"<p><a href="/blocks?from={}">older blocks</a></p>"#,
                    oldest - 1
                );
            }
        }
        self.page(Nav::Blocks, "Blocks", "", &live)
    }
}

fn field(f: &Field) -> String {
    match f {
        Ok(text) => esc(text),
        Err(why) => format!(r#"<span class="muted" title="{0}">({0})</span>"#, esc(why)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_ages_are_rough() {
        assert_eq!(
            esc(r#"<script>"a" & 'b'</script>"#),
            "&lt;script&gt;&quot;a&quot; &amp; &#39;b&#39;&lt;/script&gt;"
        );
        let t = |s| Timestamp::new(s, 0);
        assert_eq!(age(t(100), t(130)), "30 s");
        assert_eq!(age(t(0), t(600)), "10 min");
        assert_eq!(age(t(0), t(3 * 3600)), "3 h");
        assert_eq!(age(t(0), t(3 * 86_400)), "3 d");
        assert_eq!(age(t(100), t(50)), "0 s");
    }
}

//! The console over the in-memory channel with the real contracts: its view models (what each
//! page shows, from the ledger alone) and its HTTP side (pages, the intent form and its
//! refusals, the event stream resumed after a reconnect).

use serde_json::json;
use skillchain_api::identity::Caller;
use skillchain_api::oracle::RequestStatus;
use skillchain_api::planner::JobStatus;
use skillchain_api::{events, oracle, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::{ErrorKind, Stage};
use skillchain_commands::seam::CallError;

fn no_blocks() -> CallError {
    CallError::new(
        Stage::Evaluate,
        ErrorKind::Transient,
        "qscc.GetBlockByNumber",
        "no blocks in memory",
    )
}
use skillchain_console::blocks::BlockSource;
use skillchain_console::model::{self, IntentStatus};
use skillchain_console::server::{serve, Console};
use skillchain_plan::{Lcs, Similarity};
use std::sync::Arc;
use std::time::Duration;

use skillchain_testkit::*;

/// What the in-memory channel has of blocks: none (the explorer reads Fabric's blocks).
struct NoBlocks;

#[async_trait::async_trait]
impl BlockSource for NoBlocks {
    async fn height(&self) -> Result<u64, CallError> {
        Err(no_blocks())
    }
    async fn block(&self, _: u64) -> Result<Vec<u8>, CallError> {
        Err(no_blocks())
    }
    async fn block_of_transaction(&self, _: &str) -> Result<Vec<u8>, CallError> {
        Err(no_blocks())
    }
}

/// Four requests: one done, one running, one waiting for its plan, one expired.
async fn four_requests(net: &Net) -> [String; 4] {
    let expired = net.intent("Weld these two plates").await;
    net.net.advance(601);
    net.net
        .submit(
            ORACLE_CHAINCODE,
            &user(),
            oracle::EXPIRE_REQUEST,
            &[&expired],
        )
        .await
        .result
        .unwrap();
    net.net.advance(1);
    let done = net.intent("Fetch the part and photograph it").await;
    net.plan(&done).await;
    for step in 0..3 {
        net.complete(&done, step).await;
    }
    net.net.advance(1);
    let running = net.intent("Fetch the other part and photograph it").await;
    net.plan(&running).await;
    net.net.advance(1);
    let pending = net.intent("Measure the plate").await;
    [done, running, pending, expired]
}

#[tokio::test]
async fn the_intents_list_shows_every_status_newest_first() {
    let net = Net::new().await;
    let [done, running, pending, expired] = four_requests(&net).await;
    let rows = model::intents(&net.ledger(user()), "").await.unwrap().rows;
    let seen: Vec<_> = rows
        .iter()
        .map(|r| (r.request.id.as_str(), r.status, r.progress))
        .collect();
    assert_eq!(
        seen,
        [
            (
                pending.as_str(),
                IntentStatus::Request(RequestStatus::Pending),
                None
            ),
            (
                running.as_str(),
                IntentStatus::Job(JobStatus::Running),
                Some((0, 3))
            ),
            (
                done.as_str(),
                IntentStatus::Job(JobStatus::Completed),
                Some((3, 3))
            ),
            // An expired request is FAILED on the ledger, and shown so.
            (
                expired.as_str(),
                IntentStatus::Request(RequestStatus::Failed),
                None
            ),
        ]
    );
    assert_eq!(rows[0].request.requester, "user1");
}

/// A long history costs a page, not the ledger: the list shows the newest 50 and links to the
/// older ones, which the link's page shows, each request once.
#[tokio::test]
async fn the_intents_list_pages_the_newest_first_with_a_link_to_older_ones() {
    let net = Net::new().await;
    // More intents of one user than the default quota of PENDING requests holds.
    let users_admin = caller("UsersMSP", "admin", "admin", None);
    net.net
        .submit(
            ORACLE_CHAINCODE,
            &users_admin,
            oracle::SET_REQUEST_QUOTA,
            &["1000", ""],
        )
        .await
        .result
        .unwrap();
    let mut ids = Vec::new();
    for i in 0..(model::INTENTS_PER_PAGE + 7) {
        net.net.advance(1);
        ids.push(net.intent(&format!("Measure plate {i}")).await);
    }
    ids.reverse();
    let newest = model::intents(&net.ledger(user()), "").await.unwrap();
    let shown: Vec<&str> = newest.rows.iter().map(|r| r.request.id.as_str()).collect();
    assert_eq!(shown, ids[..model::INTENTS_PER_PAGE]);

    let base = console(&net, user()).await;
    let (status, page) = get(&format!("{base}/intents")).await;
    assert_eq!(status, 200);
    assert!(
        page.contains(&format!("The newest {} intents", model::INTENTS_PER_PAGE)),
        "{page}"
    );
    let link = page
        .split(r#"<a id="older" href=""#)
        .nth(1)
        .and_then(|rest| rest.split('"').next())
        .unwrap_or_else(|| panic!("no link to older intents in {page}"));
    let (status, older) = get(&format!("{base}{}", link.replace("&amp;", "&"))).await;
    assert_eq!(status, 200);
    assert!(older.contains("Older: 7 intents"), "{older}");
    for id in &ids[model::INTENTS_PER_PAGE..] {
        assert!(
            older.contains(id.as_str()),
            "{id} missing on the older page"
        );
    }
    assert!(!older.contains(&ids[0]), "the newest request shown again");
    assert!(
        !older.contains(r#"id="older""#),
        "a link past the last page"
    );
}

#[tokio::test]
async fn a_request_no_answer_could_plan_shows_failed_with_why() {
    let net = Net::new().await;
    let id = net.intent("Fly the part to the moon").await;
    let request = net
        .query(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[&id])
        .await;
    let answers: Vec<_> = PROVIDERS
        .iter()
        .map(|(provider, model, _)| json!({"provider": provider, "model": model, "rawAnswer": "Atlas:Fly"}))
        .collect();
    // Every answer is invalid, so every one scores as the empty plan, and nothing wins.
    let matrix = Lcs.matrix(&[&[][..]; PROVIDERS.len()]);
    let report = json!({"requestId": id, "intentHash": request["intentHash"], "answers": answers, "matrix": matrix, "winner": null});
    net.commit_report(&id, &report.to_string()).await;

    let rows = model::intents(&net.ledger(user()), "").await.unwrap().rows;
    let row = rows.iter().find(|r| r.request.id == id).unwrap();
    assert_eq!(row.status, IntentStatus::Request(RequestStatus::Failed));
    assert_eq!(row.status.as_str(), "FAILED");
    let base = console(&net, user()).await;
    let (status, page) = get(&format!("{base}/intents/{id}")).await;
    assert_eq!(status, 200);
    assert!(page.contains(r#"<span class="status FAILED">"#), "{page}");
    assert!(
        !page.contains("EXPIRED") && !page.contains("<th>expired</th>"),
        "{page}"
    );
    assert!(page.contains("<th>failed</th>"), "{page}");
}

/// The `older` bookmark comes from the browser: any text there only selects what a list query
/// shows (a page at most, never an error the console cannot render), and writes nothing.
#[tokio::test]
async fn a_made_up_bookmark_shows_at_most_a_page_and_writes_nothing() {
    let net = Net::new().await;
    let [done, ..] = four_requests(&net).await;
    let base = console(&net, user()).await;
    for bookmark in ["garbage", "%00request%00", "%FF%FE", &"x".repeat(5000)] {
        let (status, page) = get(&format!("{base}/intents?older={bookmark}")).await;
        assert!(
            status == 200 || status == 404 || status == 400,
            "{bookmark}: {status}"
        );
        assert!(!page.contains("panicked"), "{page}");
    }
    let rows = model::intents(&net.ledger(user()), "").await.unwrap().rows;
    assert_eq!(rows.len(), 4, "a bookmark wrote or lost a request");
    assert!(rows.iter().any(|r| r.request.id == done));
}

#[tokio::test]
async fn an_intent_shows_every_answer_the_vote_the_job_and_its_transactions() {
    let net = Net::new().await;
    let id = net.intent("Fetch the part and photograph it").await;
    let report = net
        .report_with(&id, [PLAN, PLAN, "Atlas:Fly;Iris:Photograph"])
        .await;
    net.commit_report(&id, &report).await;
    net.complete(&id, 0).await;
    let detail = model::intent(&net.ledger(user()), &id).await.unwrap();
    assert_eq!(detail.status, IntentStatus::Job(JobStatus::Running));
    // No conditions on this ledger say what moves: each step is said on its own.
    assert_eq!(
        detail.plan_words.as_deref(),
        Some("Atlas navigates; Atlas grasps; Iris photographs")
    );
    let vote = detail.vote.unwrap();
    assert_eq!(vote.providers.len(), 3);
    assert_eq!(vote.matrix.len(), 3);
    let claude = vote
        .answers
        .iter()
        .find(|a| a.provider == "claude")
        .unwrap();
    assert_eq!(claude.raw.as_deref(), Some("Atlas:Fly;Iris:Photograph"));
    let why = claude.plan.as_ref().unwrap_err();
    assert!(why.starts_with("invalid: ") && why.contains("Fly"), "{why}");
    let gpt = vote.answers.iter().find(|a| a.provider == "gpt").unwrap();
    assert_eq!(gpt.plan.as_deref(), Ok(PLAN));
    let (winner, plan, _) = vote.winner.unwrap();
    assert_eq!(plan, PLAN);
    assert!(vote.rows.iter().any(|r| r.winner && r.provider == winner));
    // The invalid answer scores nothing: the lowest weighted score.
    let weighted = |p: &str| vote.rows.iter().find(|r| r.provider == p).unwrap().weighted;
    assert!(weighted("claude") < weighted("gpt"));
    let job = detail.job.unwrap();
    assert_eq!(job.steps.len(), 3);
    let history: Vec<&str> = detail.history.iter().map(|h| h.tx_id.as_str()).collect();
    assert_eq!(
        history,
        [
            id.as_str(),
            detail.request.planned_tx_id.as_deref().unwrap()
        ]
    );
}

#[tokio::test]
async fn the_robots_show_what_each_instance_does_and_each_type_queue() {
    let net = Net::new().await;
    let mut ids = Vec::new();
    // Three plans that start with an Atlas step, for two Atlas robots.
    for n in 0..3 {
        let id = net
            .intent(&format!("Fetch part {n} and photograph it"))
            .await;
        net.plan(&id).await;
        ids.push(id);
        net.net.advance(1);
    }
    let views = model::robots(&net.ledger(user())).await.unwrap();
    let atlas = views.iter().find(|v| v.robot_type.name == "Atlas").unwrap();
    assert_eq!(atlas.robots.len(), 2);
    assert!(!atlas.robot_type.skills.is_empty());
    for row in &atlas.robots {
        let (request, intent, step) = row.working_on.as_ref().unwrap();
        assert!(ids[..2].contains(request), "{request}");
        assert!(intent.starts_with("Fetch part"));
        assert_eq!(step.skill, "Navigate");
    }
    assert_eq!(atlas.queue.len(), 1);
    assert_eq!(atlas.queue[0].request_id, ids[2]);
    let iris = views.iter().find(|v| v.robot_type.name == "Iris").unwrap();
    assert!(iris.robots.iter().all(|r| r.working_on.is_none()));
    assert!(iris.queue.is_empty());
}

#[tokio::test]
async fn the_reputations_have_a_point_per_round_in_commit_order() {
    let net = Net::new().await;
    for n in 0..2 {
        let id = net
            .intent(&format!("Fetch part {n} and photograph it"))
            .await;
        net.plan(&id).await;
        net.net.advance(5);
    }
    let history = model::reputation(&net.ledger(user())).await.unwrap();
    assert_eq!(history.initial, 3.0);
    assert_eq!(history.standings.len(), 3);
    assert_eq!(history.rounds.len(), 2);
    assert!(history.rounds[0].at < history.rounds[1].at);
    let last = &history.rounds[1].after;
    assert!(last["claude"] < last["gpt"], "{last:?}");
    let standing = |p: &str| {
        history
            .standings
            .iter()
            .find(|s| s.provider == p)
            .unwrap()
            .value
    };
    assert!((standing("claude") - last["claude"]).abs() < 1e-9);
}

/// The console served on a free loopback port as `caller`; its address.
async fn console(net: &Net, caller: Caller) -> String {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let console = Console::new(
        Arc::new(net.ledger(caller)),
        Arc::new(NoBlocks),
        "user1@UsersMSP".into(),
    );
    tokio::spawn(serve(listener, console, std::future::pending()));
    format!("http://{address}")
}

fn client() -> reqwest::Client {
    reqwest::Client::builder()
        .redirect(reqwest::redirect::Policy::none())
        .build()
        .unwrap()
}

async fn get(url: &str) -> (u16, String) {
    let response = client().get(url).send().await.unwrap();
    (response.status().as_u16(), response.text().await.unwrap())
}

#[tokio::test]
async fn every_page_renders_from_the_ledger_and_says_what_it_cannot_show() {
    let net = Net::new().await;
    let [done, _, _, expired] = four_requests(&net).await;
    let base = console(&net, user()).await;
    let (status, page) = get(&format!("{base}/intents")).await;
    assert_eq!(status, 200);
    assert!(
        page.contains(&format!(
            r#"<tr data-request="{done}"><td class="intent-status"><span class="status COMPLETED">"#
        )),
        "{page}"
    );
    assert!(page.contains(&format!(
        r#"<tr data-request="{expired}"><td class="intent-status"><span class="status FAILED">"#
    )));
    assert!(page.contains("The newest 4 intents"));
    let (status, page) = get(&format!("{base}/intents/{done}")).await;
    assert_eq!(status, 200);
    for part in [
        r#"id="heatmap""#,
        r#"id="winner""#,
        r#"id="timeline""#,
        r#"id="answers""#,
        r#"id="scores""#,
    ] {
        assert!(page.contains(part), "no {part}: {page}");
    }
    assert!(page.contains(&format!(r#"href="/tx/{done}""#)), "{page}");
    assert!(
        page.contains(&format!(
            r#"<code>{PLAN}</code><br><span id="plan-words">In words: Atlas navigates; Atlas grasps; Iris photographs</span>"#
        )),
        "{page}"
    );
    let (_, page) = get(&format!("{base}/intents/{expired}")).await;
    assert!(!page.contains("In words"), "{page}");
    assert!(
        page.contains("no plan was committed within 600 s"),
        "{page}"
    );
    let (status, page) = get(&format!("{base}/intents/nope")).await;
    assert_eq!(status, 404);
    assert!(page.contains(oracle::GET_REQUEST), "{page}");
    let (status, page) = get(&format!("{base}/robots")).await;
    assert_eq!(status, 200);
    assert!(
        page.contains(r#"data-robot="atlas-1""#) && page.contains("queue"),
        "{page}"
    );
    let (status, page) = get(&format!("{base}/reputation")).await;
    assert_eq!(status, 200);
    assert!(page.contains(r#"id="reputation-chart""#) && page.contains("claude-sonnet-4.5"));
    let (status, page) = get(&format!("{base}/blocks")).await;
    assert_eq!(status, 502);
    assert!(page.contains("no blocks in memory"), "{page}");
    let (status, script) = get(&format!("{base}/assets/live.js")).await;
    assert_eq!(status, 200);
    assert!(script.contains("EventSource"));
}

async fn post(base: &str, form: &[(&str, &str)], origin: Option<&str>) -> reqwest::Response {
    post_with(base, form, &[("Origin", origin)]).await
}

/// The intent `intent` posted as a page of `host` would post it (Host and Origin both name it).
async fn post_from_host(
    base: &str,
    intent: &str,
    (host, origin): (&str, &str),
) -> reqwest::Response {
    let headers = [("Host", Some(host)), ("Origin", Some(origin))];
    post_with(base, &[("intent", intent)], &headers).await
}

/// The status of a page read naming `host` in its Host header.
async fn status_for_host(url: &str, host: &str) -> u16 {
    let page = client().get(url).header("Host", host).send().await.unwrap();
    page.status().as_u16()
}

/// Asserts that `response` has status `status` and that its page says `words`.
async fn assert_answer(response: reqwest::Response, status: u16, words: &str) {
    assert_eq!(response.status().as_u16(), status);
    let page = response.text().await.unwrap();
    assert!(page.contains(words), "{page}");
}

/// A form post with these headers (`None`: not sent).
async fn post_with(
    base: &str,
    form: &[(&str, &str)],
    headers: &[(&str, Option<&str>)],
) -> reqwest::Response {
    let mut request = client().post(format!("{base}/intents")).form(form);
    for (name, value) in headers {
        if let Some(value) = value {
            request = request.header(*name, *value);
        }
    }
    request.send().await.unwrap()
}

#[tokio::test]
async fn the_form_submits_as_the_console_identity_and_keeps_a_refused_intent() {
    let net = Net::new().await;
    let base = console(&net, user()).await;
    let response = post(&base, &[("intent", "Weld these two plates")], Some(&base)).await;
    assert_eq!(response.status().as_u16(), 303);
    let location = response.headers()["location"].to_str().unwrap().to_string();
    let id = location.strip_prefix("/intents?submitted=").unwrap();
    let request = net
        .query(ORACLE_CHAINCODE, oracle::GET_REQUEST, &[id])
        .await;
    assert_eq!(request["requester"], "user1");
    let (_, page) = get(&format!("{base}{location}")).await;
    assert!(page.contains(r#"id="submitted""#) && page.contains("Weld these two plates"));

    let response = post(&base, &[("intent", "   ")], Some(&base)).await;
    assert_answer(response, 400, "the intent is empty").await;
    let response = post(
        &base,
        &[("intent", "Paint <it>")],
        Some("http://evil.example"),
    )
    .await;
    assert_eq!(response.status().as_u16(), 403);
    let page = response.text().await.unwrap();
    assert!(
        page.contains("another site") && page.contains("Paint &lt;it&gt;</textarea>"),
        "{page}"
    );

    // A robot may not submit intents: the chaincode's refusal, the text kept for another try.
    let as_robot = console(&net, robot("atlas-1")).await;
    let response = post(&as_robot, &[("intent", "Weld & paint")], Some(&as_robot)).await;
    assert_eq!(response.status().as_u16(), 422);
    let page = response.text().await.unwrap();
    assert!(
        page.contains("only a user of UsersMSP may submit an intent"),
        "{page}"
    );
    assert!(page.contains("Weld &amp; paint</textarea>"), "{page}");
    let rows = model::intents(&net.ledger(user()), "").await.unwrap().rows;
    assert_eq!(rows.len(), 1, "only the accepted intent is on the ledger");
}

/// DNS rebinding: another site's name resolved to the console's address. The browser then sends
/// that name in both Host and Origin, so comparing the two proves nothing; the console answers
/// only to its own names, on every page.
#[tokio::test]
async fn a_request_naming_another_host_is_refused_and_submits_nothing() {
    let net = Net::new().await;
    let base = console(&net, user()).await;
    let from = ("evil.test", "http://evil.test");
    let response = post_from_host(&base, "Weld these two plates", from).await;
    assert_eq!(response.status().as_u16(), 421);
    let text = response.text().await.unwrap();
    assert!(
        text.contains(r#"Host "evil.test""#) && text.contains("--allow-host"),
        "{text}"
    );
    let page = client()
        .get(format!("{base}/intents"))
        .header("Host", "evil.test:80")
        .send()
        .await
        .unwrap();
    assert_eq!(page.status().as_u16(), 421, "a page read is refused too");
    // The console's own names on loopback, with its port.
    let port = base.rsplit(':').next().unwrap();
    for host in [format!("localhost:{port}"), format!("127.0.0.1:{port}")] {
        assert_eq!(
            status_for_host(&format!("{base}/intents"), &host).await,
            200,
            "{host}"
        );
    }
    assert!(model::intents(&net.ledger(user()), "")
        .await
        .unwrap()
        .rows
        .is_empty());
}

/// A post that names no page (no Origin, no Referer) may come from anywhere: refused. The
/// console's own page (Origin, or Referer alone) is accepted.
#[tokio::test]
async fn a_post_must_name_the_console_in_origin_or_referer() {
    let net = Net::new().await;
    let base = console(&net, user()).await;
    let response = post_with(&base, &[("intent", "Weld these two plates")], &[]).await;
    assert_eq!(response.status().as_u16(), 403);
    let page = response.text().await.unwrap();
    assert!(page.contains("neither Origin nor Referer"), "{page}");
    let response = post_with(
        &base,
        &[("intent", "Weld these two plates")],
        &[("Referer", Some("http://evil.example/intents"))],
    )
    .await;
    assert_eq!(response.status().as_u16(), 403);
    assert!(model::intents(&net.ledger(user()), "")
        .await
        .unwrap()
        .rows
        .is_empty());

    let response = post_with(
        &base,
        &[("intent", "Weld these two plates")],
        &[("Referer", Some(&format!("{base}/intents?submitted=x")))],
    )
    .await;
    assert_eq!(response.status().as_u16(), 303);
    let response = post(&base, &[("intent", "Measure the plate")], Some(&base)).await;
    assert_eq!(response.status().as_u16(), 303);
    assert_eq!(
        model::intents(&net.ledger(user()), "")
            .await
            .unwrap()
            .rows
            .len(),
        2
    );
}

/// `--allow-host` names, for a console behind a proxy or reached by a name of its own.
#[tokio::test]
async fn a_console_answers_to_the_names_it_is_given() {
    let net = Net::new().await;
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let console = Console::new(
        Arc::new(net.ledger(user())),
        Arc::new(NoBlocks),
        "user1@UsersMSP".into(),
    )
    .allowing_hosts(["Robots.LAN".to_string()]);
    tokio::spawn(serve(listener, console, std::future::pending()));
    let base = format!("http://{address}");
    for (host, status) in [
        ("robots.lan".to_string(), 200),
        (format!("robots.lan:{}", address.port()), 200),
        ("robots.lan:1".to_string(), 421),
        ("other.lan".to_string(), 421),
    ] {
        assert_eq!(
            status_for_host(&format!("{base}/robots"), &host).await,
            status,
            "{host}"
        );
    }
    let from = ("robots.lan", "https://robots.lan");
    let response = post_from_host(&base, "Measure the plate", from).await;
    assert_eq!(response.status().as_u16(), 303);
}

/// The next event of an event stream response as (event type, id, data).
async fn next_event(body: &mut reqwest::Response, buffer: &mut String) -> (String, String, String) {
    loop {
        if let Some(end) = buffer.find("\n\n") {
            let block: String = buffer.drain(..end + 2).collect();
            let field = |name: &str| {
                block
                    .lines()
                    .find_map(|l| l.strip_prefix(&format!("{name}:")))
                    .map(|v| v.trim().to_string())
                    .unwrap_or_default()
            };
            if block.starts_with(':') {
                continue; // keep-alive
            }
            return (field("event"), field("id"), field("data"));
        }
        let chunk = tokio::time::timeout(Duration::from_secs(10), body.chunk())
            .await
            .expect("an event within 10 s")
            .unwrap()
            .expect("the stream goes on");
        buffer.push_str(&String::from_utf8_lossy(&chunk));
    }
}

async fn open_events(base: &str, last: Option<&str>) -> (reqwest::Response, String) {
    let mut request = client().get(format!("{base}/events"));
    if let Some(last) = last {
        request = request.header("Last-Event-ID", last);
    }
    let response = request.send().await.unwrap();
    assert_eq!(response.headers()["content-type"], "text/event-stream");
    let mut body = response;
    let mut buffer = String::new();
    let (kind, _, _) = next_event(&mut body, &mut buffer).await;
    assert_eq!(kind, "ready");
    (body, buffer)
}

#[tokio::test]
async fn the_event_stream_resumes_after_the_last_event_id() {
    let net = Net::new().await;
    let base = console(&net, user()).await;
    let (mut body, mut buffer) = open_events(&base, None).await;
    let first = net.intent("Measure the plate").await;
    let second = net.intent("Photograph the plate").await;
    let (_, id, data) = next_event(&mut body, &mut buffer).await;
    assert!(
        data.contains(events::INTENT_SUBMITTED) && data.contains(&first),
        "{data}"
    );
    drop(body);
    // Reconnecting with the first event's id gives the second next, not the first again.
    let (mut body, mut buffer) = open_events(&base, Some(&id)).await;
    let (_, _, data) = next_event(&mut body, &mut buffer).await;
    assert!(data.contains(&second), "{data}");
}

/// A form post to `path` with `Origin: origin`.
async fn post_to(base: &str, path: &str, form: &[(&str, &str)], origin: &str) -> reqwest::Response {
    client()
        .post(format!("{base}{path}"))
        .form(form)
        .header("Origin", origin)
        .send()
        .await
        .unwrap()
}

#[tokio::test]
async fn a_plan_waiting_for_approval_shows_in_words_with_approve_and_reject_buttons() {
    let net = Net::new().await;
    let base = console(&net, user()).await;
    let id = net
        .intent_for_approval("Fetch the part and photograph it")
        .await;
    let (_, page) = get(&format!("{base}/intents/{id}")).await;
    assert!(
        !page.contains(r#"id="approve""#),
        "no plan to approve yet: {page}"
    );
    net.plan(&id).await;
    let rows = model::intents(&net.ledger(user()), "").await.unwrap().rows;
    assert_eq!(rows[0].status, IntentStatus::AwaitingApproval);
    let (_, page) = get(&format!("{base}/intents/{id}")).await;
    assert!(
        page.contains(r#"<p id="approval-words">In words: Atlas navigates; Atlas grasps; Iris photographs</p>"#),
        "{page}"
    );
    assert!(
        page.contains(&format!(r#"<form method="post" action="/intents/{id}/approve"><button type="submit" id="approve">"#)),
        "{page}"
    );
    assert!(
        page.contains(r#"<textarea id="reason" name="reason" required"#),
        "{page}"
    );
    assert!(
        page.contains("this console answers as user1@UsersMSP"),
        "{page}"
    );
    assert!(page.contains(r#"<span class="status PENDING">PENDING</span> <span class="muted">asked for by the requester</span>"#), "{page}");

    // Another site's page may not answer for the console's identity.
    let response = post_to(
        &base,
        &format!("/intents/{id}/approve"),
        &[],
        "http://evil.example",
    )
    .await;
    assert_eq!(response.status().as_u16(), 403);
    // A console acting as another user may not answer for user1: the chaincode's refusal.
    let as_other = console(&net, caller("UsersMSP", "user2", "user", None)).await;
    let response = post_to(&as_other, &format!("/intents/{id}/approve"), &[], &as_other).await;
    assert_eq!(response.status().as_u16(), 422);
    let page = response.text().await.unwrap();
    assert!(
        page.contains("only its requester user1@UsersMSP or an admin of UsersMSP may"),
        "{page}"
    );

    let reject = format!("/intents/{id}/reject");
    let response = post_to(&base, &reject, &[("reason", "  ")], &base).await;
    assert_eq!(response.status().as_u16(), 400);
    let response = post_to(
        &base,
        &reject,
        &[("reason", "photograph <both> sides")],
        &base,
    )
    .await;
    assert_eq!(response.status().as_u16(), 303);
    let location = response.headers()["location"].to_str().unwrap().to_string();
    assert_eq!(location, format!("/intents/{id}?answered=rejected"));
    let (_, page) = get(&format!("{base}{location}")).await;
    assert!(page.contains(r#"id="answered""#), "{page}");
    assert!(page.contains("photograph &lt;both&gt; sides"), "{page}");
    assert!(
        !page.contains(r#"id="approve""#),
        "planned again first: {page}"
    );

    net.plan(&id).await;
    let response = post_to(&base, &format!("/intents/{id}/approve"), &[], &base).await;
    assert_eq!(response.status().as_u16(), 303);
    let (_, page) = get(&format!("{base}/intents/{id}?answered=approved")).await;
    assert!(page.contains("Approved: the plan is the job now"), "{page}");
    assert!(
        page.contains(r#"<span class="status APPROVED">APPROVED</span>"#),
        "{page}"
    );
    let job = net
        .query(PLANNER_CHAINCODE, skillchain_api::planner::GET_JOB, &[&id])
        .await;
    assert_eq!(job["status"], "RUNNING");
    // Approving twice: the refusal, above the page.
    let response = post_to(&base, &format!("/intents/{id}/approve"), &[], &base).await;
    assert_answer(response, 422, "was approved already by user1@UsersMSP").await;
}

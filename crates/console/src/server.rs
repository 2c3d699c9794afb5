//! The console's HTTP side (axum), kept thin: each page asks its view model and renders it; the
//! intent form, and an intent's Approve and Reject forms, submit as the console's identity (the
//! contract lets it answer only for its own requests, or as the users' admin for its org's); `/events` streams the chaincode events as
//! server-sent events whose ids are [`Position`]s, so a browser that reconnects (sending the
//! last id as `Last-Event-ID`) resumes right after the last event it had.
//!
//! Whoever the console answers acts as its identity, so it answers only to the names it was
//! told it has: every request's `Host` must be an allowed host ([`AllowedHosts`]), or a page of
//! another site could rebind its own name to the console's address (DNS rebinding) and read or
//! submit as the console's identity; and every form post must name an allowed host in `Origin`
//! or `Referer`, or another site's page could submit across sites (CSRF).

use crate::blocks::{self, BlockSource};
use crate::html::{AnswerForm, Chrome, IntentForm, Nav};
use crate::{model, ConsoleError};
use axum::extract::rejection::FormRejection;
use axum::extract::Request as HttpRequest;
use axum::extract::{Form, Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::middleware::{self, Next};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::Router;
use serde::Deserialize;
use skillchain_api::events::EventFields;
use skillchain_api::oracle;
use skillchain_api::oracle::Request;
use skillchain_api::time::Timestamp;
use skillchain_commands::follow::{self, Position};
use skillchain_commands::seam::{CallError, Chaincode, CommandLedger};
use std::convert::Infallible;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use tokio::sync::{mpsc, watch};
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::StreamExt;

/// How many blocks the blocks page shows.
const BLOCKS_PER_PAGE: u64 = 10;

/// What the console serves from: one identity's view of the channel and its blocks.
pub struct Console {
    ledger: Arc<dyn CommandLedger>,
    blocks: Arc<dyn BlockSource>,
    chrome: Chrome,
    /// The names given with `--allow-host`, beside the listen address's own.
    extra_hosts: Vec<String>,
    /// Set by [`serve`] from the listener's address.
    allowed: AllowedHosts,
    /// Becomes true when the server stops, which ends the event streams.
    stopping: watch::Receiver<bool>,
}

impl Console {
    /// `identity` names who the console acts as (`user1@UsersMSP`), shown on every page.
    pub fn new(
        ledger: Arc<dyn CommandLedger>,
        blocks: Arc<dyn BlockSource>,
        identity: String,
    ) -> Self {
        Console {
            ledger,
            blocks,
            chrome: Chrome { identity },
            extra_hosts: Vec::new(),
            allowed: AllowedHosts::default(),
            stopping: watch::channel(false).1,
        }
    }

    /// Also answer to these names (`--allow-host`): NAME matches `NAME:port` (the listen port)
    /// and `NAME` alone (a proxy on the default port); `NAME:PORT` matches only itself.
    pub fn allowing_hosts(mut self, names: impl IntoIterator<Item = String>) -> Self {
        self.extra_hosts.extend(names);
        self
    }
}

/// The `Host` values the console answers to, lowercase `host[:port]` as a browser sends them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AllowedHosts(Vec<String>);

impl AllowedHosts {
    /// The listen address itself (unless it is 0.0.0.0 or [::], which no browser names); on
    /// loopback or every address also `localhost`, `127.0.0.1` and `[::1]` with the port (names
    /// no other site can rebind); and the `extra` names.
    pub fn new(listen: SocketAddr, extra: &[String]) -> Self {
        let port = listen.port();
        let mut hosts = Vec::new();
        if !listen.ip().is_unspecified() {
            // SocketAddr prints IPv6 in brackets, as Host carries it.
            hosts.push(listen.to_string());
        }
        if listen.ip().is_loopback() || listen.ip().is_unspecified() {
            for name in ["localhost", "127.0.0.1", "[::1]"] {
                hosts.push(format!("{name}:{port}"));
            }
        }
        for name in extra {
            let name = name.trim().to_ascii_lowercase();
            if has_port(&name) {
                hosts.push(name);
            } else {
                hosts.push(format!("{name}:{port}"));
                hosts.push(name);
            }
        }
        let mut unique = Vec::new();
        for host in hosts {
            if !unique.contains(&host) {
                unique.push(host);
            }
        }
        AllowedHosts(unique)
    }

    pub fn allows(&self, host: &str) -> bool {
        let host = host.trim().to_ascii_lowercase();
        self.0.contains(&host)
    }

    /// For messages: the allowed hosts, comma-separated.
    pub fn list(&self) -> String {
        self.0.join(", ")
    }
}

/// Whether `authority` ends in `:PORT` (an IPv6 literal only after its closing bracket).
fn has_port(authority: &str) -> bool {
    let after_ipv6 = authority
        .rsplit_once(']')
        .map_or(authority, |(_, rest)| rest);
    after_ipv6
        .rsplit_once(':')
        .is_some_and(|(_, port)| !port.is_empty() && port.bytes().all(|b| b.is_ascii_digit()))
}

/// Checks that a name given with `--allow-host` is a host name or address, with an optional
/// port, as a browser sends it in `Host`; says what is wrong otherwise.
pub fn check_allowed_host(name: &str) -> Result<(), String> {
    let valid = !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-.:[]_".contains(&b));
    if valid {
        Ok(())
    } else {
        Err(format!(
            "--allow-host {name:?} is not a host name or address with an optional port (such as console.example.org, 192.168.1.20 or robots.lan:8080; no scheme, no path)"
        ))
    }
}

/// Serves the console on `listener` until `stop` resolves.
pub async fn serve(
    listener: tokio::net::TcpListener,
    mut console: Console,
    stop: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let (stopped, stopping) = watch::channel(false);
    console.stopping = stopping;
    console.allowed = AllowedHosts::new(listener.local_addr()?, &console.extra_hosts);
    axum::serve(listener, router(Arc::new(console)))
        .with_graceful_shutdown(async move {
            stop.await;
            let _ = stopped.send(true);
        })
        .await
}

/// The console's routes.
pub fn router(console: Arc<Console>) -> Router {
    let allowed = console.allowed.clone();
    Router::new()
        .route("/", get(|| async { Redirect::to("/intents") }))
        .route("/intents", get(intents).post(submit))
        .route("/intents/{id}", get(intent))
        .route("/intents/{id}/approve", post(approve))
        .route("/intents/{id}/reject", post(reject))
        .route("/robots", get(robots))
        .route("/reputation", get(reputation))
        .route("/blocks", get(blocks_page))
        .route("/tx/{id}", get(transaction))
        .route("/events", get(events))
        .route(
            "/assets/console.css",
            get(|| async {
                (
                    [(header::CONTENT_TYPE, "text/css")],
                    include_str!("assets/console.css"),
                )
            }),
        )
        .route(
            "/assets/live.js",
            get(|| async {
                (
                    [(header::CONTENT_TYPE, "text/javascript")],
                    include_str!("assets/live.js"),
                )
            }),
        )
        .layer(middleware::from_fn_with_state(
            Arc::new(allowed),
            refuse_other_hosts,
        ))
        .with_state(console)
}

/// Refuses, before any page is built, a request whose `Host` is not one the console answers
/// to: a browser sends the name it resolved, so a rebound name of another site shows here.
async fn refuse_other_hosts(
    State(allowed): State<Arc<AllowedHosts>>,
    request: HttpRequest,
    next: Next,
) -> Response {
    let host = request
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok());
    match host {
        Some(host) if allowed.allows(host) => next.run(request).await,
        _ => {
            let named = host.map_or("no Host header".to_string(), |h| format!("Host {h:?}"));
            (
                StatusCode::MISDIRECTED_REQUEST,
                [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
                format!(
                    "this SkillChain console answers only to {}, and this request named {named}. \
                     If you reach it under another name, start it with --allow-host NAME.\n",
                    allowed.list()
                ),
            )
                .into_response()
        }
    }
}

fn now() -> Timestamp {
    Timestamp::from_system_time(std::time::SystemTime::now())
}

/// The status and the words with which a form's submission that failed is shown again: the
/// chaincode's refusal, or the ledger out of reach and whether the transaction may have
/// committed (then the person looks before submitting again).
fn submission_failed(e: &CallError) -> (StatusCode, String) {
    match e.refusal() {
        Some(message) => (StatusCode::UNPROCESSABLE_ENTITY, format!("refused: {message}")),
        None if e.may_have_committed() => (
            StatusCode::BAD_GATEWAY,
            format!("the ledger could not be reached: {e}; it may have committed anyway, so look in the list before submitting again"),
        ),
        None => (
            StatusCode::BAD_GATEWAY,
            format!("the ledger could not be reached: {e}"),
        ),
    }
}

/// A page, or the page that says why it could not be built.
fn page(
    console: &Console,
    here: Nav,
    title: &str,
    built: Result<String, ConsoleError>,
) -> Response {
    match built {
        Ok(html) => Html(html).into_response(),
        Err(e) => {
            let status = match &e {
                ConsoleError::Ledger { error, .. } if error.refusal().is_some() => {
                    StatusCode::NOT_FOUND
                }
                _ => StatusCode::BAD_GATEWAY,
            };
            let html = console.chrome.error_page(here, title, &e.to_string());
            (status, Html(html)).into_response()
        }
    }
}

#[derive(Deserialize)]
struct IntentsQuery {
    submitted: Option<String>,
    /// The bookmark of an older page (the "older intents" link).
    older: Option<String>,
}

async fn intents(State(c): State<Arc<Console>>, Query(q): Query<IntentsQuery>) -> Response {
    let form = IntentForm {
        submitted: q.submitted,
        ..IntentForm::default()
    };
    intents_with(&c, &form, q.older.as_deref().unwrap_or_default()).await
}

/// The intents page from `bookmark` on (empty: the newest).
async fn intents_with(c: &Console, form: &IntentForm, bookmark: &str) -> Response {
    let built = model::intents(&*c.ledger, bookmark)
        .await
        .map(|shown| c.chrome.intents(&shown, now(), form, !bookmark.is_empty()));
    page(c, Nav::Intents, "Intents", built)
}

#[derive(Deserialize)]
struct IntentInput {
    #[serde(default)]
    intent: String,
}

/// Whether a form post comes from the console's own pages: a browser names the page's origin
/// in `Origin` (or, some older ones, the page in `Referer`), and it must be an allowed host.
/// A post naming neither is refused: the console cannot tell whose page sent it.
fn same_origin(headers: &HeaderMap, allowed: &AllowedHosts) -> bool {
    let named = headers
        .get(header::ORIGIN)
        .or_else(|| headers.get(header::REFERER))
        .and_then(|v| v.to_str().ok());
    // `scheme://host[:port]` then, for a Referer, the path.
    let authority = named
        .and_then(|url| url.split_once("://"))
        .map(|(_, rest)| rest.split(['/', '?', '#']).next().unwrap_or(""));
    authority.is_some_and(|a| !a.is_empty() && !a.contains('@') && allowed.allows(a))
}

/// The form: submits the intent as the console's identity and shows the list with it; any
/// refusal is shown above the form, which keeps the text as typed.
async fn submit(
    State(c): State<Arc<Console>>,
    headers: HeaderMap,
    input: Result<Form<IntentInput>, FormRejection>,
) -> Response {
    let text = match input {
        Ok(Form(input)) => input.intent,
        Err(e) => {
            let form = IntentForm {
                error: Some(format!("the form could not be read: {e}")),
                ..IntentForm::default()
            };
            return with_status(StatusCode::BAD_REQUEST, intents_with(&c, &form, "").await);
        }
    };
    let refuse = |status, error: String| {
        let form = IntentForm {
            text: text.clone(),
            error: Some(error),
            submitted: None,
        };
        let c = c.clone();
        async move { with_status(status, intents_with(&c, &form, "").await) }
    };
    if !same_origin(&headers, &c.allowed) {
        return refuse(
            StatusCode::FORBIDDEN,
            "this form was posted from another site's page, or by a client that named no page (neither Origin nor Referer); submit it from the console's own page"
                .into(),
        )
        .await;
    }
    if text.trim().is_empty() {
        return refuse(
            StatusCode::BAD_REQUEST,
            "write what the robots should do first: the intent is empty".into(),
        )
        .await;
    }
    match c
        .ledger
        .submit(Chaincode::Oracle, oracle::SUBMIT_INTENT, &[&text])
        .await
    {
        Ok(bytes) => match serde_json::from_slice::<Request>(&bytes) {
            Ok(request) => {
                Redirect::to(&format!("/intents?submitted={}", request.id)).into_response()
            }
            Err(e) => {
                refuse(
                    StatusCode::BAD_GATEWAY,
                    format!("SubmitIntent committed but answered what this console cannot read ({e}); find the intent in the list before submitting it again"),
                )
                .await
            }
        },
        Err(e) => {
            let (status, said) = submission_failed(&e);
            refuse(status, said).await
        }
    }
}

fn with_status(status: StatusCode, response: Response) -> Response {
    if response.status().is_success() {
        (status, response).into_response()
    } else {
        response
    }
}

#[derive(Deserialize)]
struct IntentQuery {
    /// What the last answer was (`approved`, `rejected`), after its redirect.
    answered: Option<String>,
}

async fn intent(
    State(c): State<Arc<Console>>,
    Path(id): Path<String>,
    Query(q): Query<IntentQuery>,
) -> Response {
    let form = AnswerForm {
        answered: q.answered,
        ..AnswerForm::default()
    };
    intent_with(&c, &id, &form).await
}

async fn intent_with(c: &Console, id: &str, form: &AnswerForm) -> Response {
    let built = model::intent(&*c.ledger, id)
        .await
        .map(|detail| c.chrome.intent(&detail, now(), form));
    page(c, Nav::Intents, "Intent", built)
}

#[derive(Deserialize)]
struct RejectInput {
    #[serde(default)]
    reason: String,
}

/// The Approve button: ApproveIntent as the console's identity.
async fn approve(
    State(c): State<Arc<Console>>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Response {
    answer(&c, &id, &headers, None).await
}

/// The Reject form: RejectIntent with the reason, as the console's identity.
async fn reject(
    State(c): State<Arc<Console>>,
    Path(id): Path<String>,
    headers: HeaderMap,
    input: Result<Form<RejectInput>, FormRejection>,
) -> Response {
    match input {
        Ok(Form(input)) => answer(&c, &id, &headers, Some(input.reason)).await,
        Err(e) => {
            let form = AnswerForm {
                error: Some(format!("the form could not be read: {e}")),
                ..AnswerForm::default()
            };
            with_status(StatusCode::BAD_REQUEST, intent_with(&c, &id, &form).await)
        }
    }
}

/// Answers the plan of request `id` (approves it, or rejects it for `reason`) and shows the
/// intent again; any refusal is shown above the forms, which keep the reason as typed.
async fn answer(c: &Console, id: &str, headers: &HeaderMap, reason: Option<String>) -> Response {
    let refuse = |status, error: String| {
        let form = AnswerForm {
            reason: reason.clone().unwrap_or_default(),
            error: Some(error),
            answered: None,
        };
        async move { with_status(status, intent_with(c, id, &form).await) }
    };
    if !same_origin(headers, &c.allowed) {
        return refuse(
            StatusCode::FORBIDDEN,
            "this answer was posted from another site's page, or by a client that named no page (neither Origin nor Referer); answer from the console's own page"
                .into(),
        )
        .await;
    }
    let (function, answered, args) = match &reason {
        None => (oracle::APPROVE_INTENT, "approved", vec![id]),
        Some(reason) if reason.trim().is_empty() => {
            return refuse(
                StatusCode::BAD_REQUEST,
                "say what is wrong with the plan first: the reason is empty".into(),
            )
            .await
        }
        Some(reason) => (oracle::REJECT_INTENT, "rejected", vec![id, reason.as_str()]),
    };
    match c.ledger.submit(Chaincode::Oracle, function, &args).await {
        Ok(_) => {
            let id = percent_encoding::utf8_percent_encode(id, percent_encoding::NON_ALPHANUMERIC);
            Redirect::to(&format!("/intents/{id}?answered={answered}")).into_response()
        }
        Err(e) => {
            let (status, said) = submission_failed(&e);
            refuse(status, said).await
        }
    }
}

async fn robots(State(c): State<Arc<Console>>) -> Response {
    let built = model::robots(&*c.ledger)
        .await
        .map(|views| c.chrome.robots(&views));
    page(&c, Nav::Robots, "Robots", built)
}

async fn reputation(State(c): State<Arc<Console>>) -> Response {
    let built = model::reputation(&*c.ledger)
        .await
        .map(|history| c.chrome.reputation(&history));
    page(&c, Nav::Reputation, "Reputation", built)
}

#[derive(Deserialize)]
struct BlocksQuery {
    from: Option<u64>,
}

async fn blocks_page(State(c): State<Arc<Console>>, Query(q): Query<BlocksQuery>) -> Response {
    let built = blocks::latest(&*c.blocks, BLOCKS_PER_PAGE, q.from)
        .await
        .map(|(height, blocks)| c.chrome.blocks(height, &blocks))
        .map_err(|error| ConsoleError::Ledger {
            function: "qscc.GetBlockByNumber",
            error,
        });
    page(&c, Nav::Blocks, "Blocks", built)
}

/// A transaction id links to its place in its block.
async fn transaction(State(c): State<Arc<Console>>, Path(id): Path<String>) -> Response {
    let found = c
        .blocks
        .block_of_transaction(&id)
        .await
        .map_err(|error| ConsoleError::Ledger {
            function: "qscc.GetBlockByTxID",
            error,
        })
        .and_then(|bytes| {
            blocks::decode_block(&bytes).map_err(|detail| ConsoleError::Unreadable {
                function: "qscc.GetBlockByTxID",
                detail,
            })
        });
    match found {
        Ok(block) => Redirect::to(&format!(
            "/blocks?from={}#tx-{}",
            block.number,
            id.replace(|c: char| !c.is_ascii_hexdigit(), "")
        ))
        .into_response(),
        Err(e) => page(&c, Nav::Blocks, "Transaction", Err(e)),
    }
}

/// Every event of both chaincodes from the next commit on, or right after `Last-Event-ID`;
/// first a `ready` event once the streams are open.
async fn events(
    State(c): State<Arc<Console>>,
    headers: HeaderMap,
) -> Sse<impl tokio_stream::Stream<Item = Result<Event, Infallible>>> {
    let from: Position = headers
        .get("last-event-id")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse().ok())
        .unwrap_or_default();
    let (tx, rx) = mpsc::channel(64);
    let mut stopping = c.stopping.clone();
    tokio::spawn(async move {
        let mut follower = match follow::open(&*c.ledger, &from).await {
            Ok(follower) => follower,
            Err(e) => {
                // The browser reconnects on its own, with the same Last-Event-ID.
                let _ = tx
                    .send(Event::default().event("trouble").data(format!("{e:#}")))
                    .await;
                return;
            }
        };
        // From here on a page read from the ledger sees every event not yet streamed, so the
        // browser refreshes once now.
        if tx
            .send(Event::default().event("ready").data(""))
            .await
            .is_err()
        {
            return;
        }
        loop {
            let event = tokio::select! {
                _ = tx.closed() => return,
                _ = stopping.changed() => return,
                event = follow::next(&mut follower) => event,
            };
            let sent = match event {
                Ok(event) => {
                    let payload = EventFields::parse(&event.payload).unwrap_or_default();
                    let data = serde_json::json!({
                        "name": event.name,
                        "chaincode": event.chaincode,
                        "block": event.block,
                        "txId": event.tx_id,
                        "requestId": payload.request(),
                    });
                    tx.send(
                        Event::default()
                            .id(Position::of(&follower).to_string())
                            .data(data.to_string()),
                    )
                    .await
                }
                Err(e) => {
                    let _ = tx
                        .send(Event::default().event("trouble").data(format!("{e:#}")))
                        .await;
                    return;
                }
            };
            if sent.is_err() {
                return;
            }
        }
    });
    Sse::new(ReceiverStream::new(rx).map(Ok)).keep_alive(KeepAlive::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loopback_console_answers_to_its_address_and_the_loopback_names_with_its_port() {
        let v4 = AllowedHosts::new("127.0.0.1:8080".parse().unwrap(), &[]);
        for host in [
            "127.0.0.1:8080",
            "localhost:8080",
            "LOCALHOST:8080",
            "[::1]:8080",
        ] {
            assert!(v4.allows(host), "{host}");
        }
        for host in [
            "localhost",
            "localhost:8081",
            "evil.test",
            "evil.test:8080",
            "",
        ] {
            assert!(!v4.allows(host), "{host}");
        }
        let v6 = AllowedHosts::new("[::1]:9000".parse().unwrap(), &[]);
        assert!(v6.allows("[::1]:9000") && v6.allows("127.0.0.1:9000"));
    }

    #[test]
    fn every_address_needs_the_names_browsers_use_given_with_allow_host() {
        let any = AllowedHosts::new(
            "0.0.0.0:8080".parse().unwrap(),
            &[
                "robots.lan".into(),
                "10.0.0.5:443".into(),
                "[fd00::1]".into(),
            ],
        );
        for host in [
            "robots.lan",
            "robots.lan:8080",
            "10.0.0.5:443",
            "[fd00::1]:8080",
            "localhost:8080",
        ] {
            assert!(any.allows(host), "{host}");
        }
        for host in ["0.0.0.0:8080", "10.0.0.5", "10.0.0.5:8080", "robots.lan:1"] {
            assert!(!any.allows(host), "{host}");
        }
    }

    #[test]
    fn an_allowed_host_is_a_name_or_address_with_an_optional_port() {
        for good in ["robots.lan", "robots.lan:8080", "10.0.0.5", "[fd00::1]:80"] {
            assert!(check_allowed_host(good).is_ok(), "{good}");
        }
        for bad in [
            "",
            "http://robots.lan",
            "robots.lan/x",
            "a b",
            "u@robots.lan",
        ] {
            let e = check_allowed_host(bad).unwrap_err();
            assert!(e.contains("no scheme, no path"), "{e}");
        }
    }
}

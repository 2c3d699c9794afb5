//! The console's HTTP side (axum), kept thin: each page asks its view model and renders it; the
//! intent form submits as the console's identity; `/events` streams the chaincode events as
//! server-sent events whose ids are [`Position`]s, so a browser that reconnects (sending the
//! last id as `Last-Event-ID`) resumes right after the last event it had.

use super::blocks::{self, BlockSource};
use super::html::{Chrome, IntentForm, Nav};
use super::{model, ConsoleError};
use crate::follow::{Follower, Position};
use crate::ledger::{CallError, Chaincode, Ledger};
use crate::views::EventPayload;
use axum::extract::rejection::FormRejection;
use axum::extract::{Form, Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use skillchain_chaincode::oracle::Request;
use skillchain_chaincode::time::Timestamp;
use std::convert::Infallible;
use std::future::Future;
use std::sync::Arc;
use tokio::sync::{mpsc, watch};
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::StreamExt;

/// How many blocks the blocks page shows.
const BLOCKS_PER_PAGE: u64 = 10;

/// What the console serves from: one identity's view of the channel and its blocks.
pub struct Console {
    ledger: Arc<dyn Ledger>,
    blocks: Arc<dyn BlockSource>,
    chrome: Chrome,
    /// Becomes true when the server stops, which ends the event streams.
    stopping: watch::Receiver<bool>,
}

impl Console {
    /// `identity` names who the console acts as (`user1@UsersMSP`), shown on every page.
    pub fn new(ledger: Arc<dyn Ledger>, blocks: Arc<dyn BlockSource>, identity: String) -> Self {
        Console {
            ledger,
            blocks,
            chrome: Chrome { identity },
            stopping: watch::channel(false).1,
        }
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
    axum::serve(listener, router(Arc::new(console)))
        .with_graceful_shutdown(async move {
            stop.await;
            let _ = stopped.send(true);
        })
        .await
}

/// The console's routes.
pub fn router(console: Arc<Console>) -> Router {
    Router::new()
        .route("/", get(|| async { Redirect::to("/intents") }))
        .route("/intents", get(intents).post(submit))
        .route("/intents/{id}", get(intent))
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
        .with_state(console)
}

fn now() -> Timestamp {
    Timestamp::from_system_time(std::time::SystemTime::now())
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
                ConsoleError::Ledger {
                    error: CallError::Refused(_),
                    ..
                } => StatusCode::NOT_FOUND,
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
}

async fn intents(State(c): State<Arc<Console>>, Query(q): Query<IntentsQuery>) -> Response {
    let form = IntentForm {
        submitted: q.submitted,
        ..IntentForm::default()
    };
    intents_with(&c, &form).await
}

async fn intents_with(c: &Console, form: &IntentForm) -> Response {
    let built = model::intents(&*c.ledger)
        .await
        .map(|rows| c.chrome.intents(&rows, now(), form));
    page(c, Nav::Intents, "Intents", built)
}

#[derive(Deserialize)]
struct IntentInput {
    #[serde(default)]
    intent: String,
}

/// Whether a form post comes from the console's own pages: a browser names the page's origin
/// in `Origin`, and another site's page must not submit as the console's identity.
fn same_origin(headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return true;
    };
    let origin_host = origin
        .to_str()
        .ok()
        .and_then(|o| o.split_once("://"))
        .map(|(_, host)| host);
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    origin_host.is_some() && origin_host == host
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
            return with_status(StatusCode::BAD_REQUEST, intents_with(&c, &form).await);
        }
    };
    let refuse = |status, error: String| {
        let form = IntentForm {
            text: text.clone(),
            error: Some(error),
            submitted: None,
        };
        let c = c.clone();
        async move { with_status(status, intents_with(&c, &form).await) }
    };
    if !same_origin(&headers) {
        return refuse(
            StatusCode::FORBIDDEN,
            "this form was posted from another site's page; submit it from the console's own page"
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
        .submit(Chaincode::Oracle, "SubmitIntent", &[&text])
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
        Err(CallError::Refused(message)) => {
            refuse(StatusCode::UNPROCESSABLE_ENTITY, format!("refused: {message}")).await
        }
        Err(CallError::Unavailable(text)) => {
            refuse(
                StatusCode::BAD_GATEWAY,
                format!("the ledger could not be reached: {text}"),
            )
            .await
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

async fn intent(State(c): State<Arc<Console>>, Path(id): Path<String>) -> Response {
    let built = model::intent(&*c.ledger, &id)
        .await
        .map(|detail| c.chrome.intent(&detail, now()));
    page(&c, Nav::Intents, "Intent", built)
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
        let mut follower = match Follower::resume(&*c.ledger, &from).await {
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
                event = follower.next() => event,
            };
            let sent = match event {
                Ok(event) => {
                    let payload = EventPayload::parse(&event.payload).unwrap_or_default();
                    let data = serde_json::json!({
                        "name": event.name,
                        "chaincode": event.chaincode,
                        "block": event.block,
                        "txId": event.tx_id,
                        "requestId": payload.request(),
                    });
                    tx.send(
                        Event::default()
                            .id(follower.position().to_string())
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

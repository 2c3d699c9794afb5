//! The provider client against stand-in servers on 127.0.0.1, and rounds with misbehaving
//! providers.

mod common;

use common::{config, stand_in};
use skillchain_api::identity::Caller;
use skillchain_api::oracle::{ReputationView, Request};
use skillchain_api::report::{MissingReason, Report};
use skillchain_api::reputation::{ReputationEpoch, DEFAULT_EPOCH_ROUNDS};
use skillchain_api::time::Timestamp;
use skillchain_oracle::config::Config;
use skillchain_oracle::metrics::Metrics;
use skillchain_oracle::prompt::{render, with_feedback};
use skillchain_oracle::provider::{ErrorKind, Provider, ProviderClient, ProviderResult};
use skillchain_oracle::round::{ask_all, build_report, NoReport};
use skillchain_oracle::standin::{
    StandInServer, FINGERPRINT, SIMULATED_HEADER, UNKNOWN_INTENT_PREFIX,
};
use skillchain_plan::{Catalog, Conditions, Hundredths, RobotType, Skill};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;
use tokio::time::Instant;

fn first_task() -> (String, String) {
    common::intents().remove(0)
}

fn client(url: String, provider_extra: &str) -> ProviderClient {
    let config = config(&[("p", url)], Path::new("cp.json"), "", provider_extra);
    ProviderClient::from_config(&config.providers[0], 0).unwrap()
}

fn providers(config: &Config) -> Vec<Provider> {
    config
        .providers
        .iter()
        .enumerate()
        .map(|(i, p)| Provider::from_config(p, i).unwrap())
        .collect()
}

fn prompt(intent: &str) -> String {
    render(
        &Catalog::skillchain_rtd(),
        &Conditions::skillchain_rtd(),
        None,
        intent,
    )
}

async fn ask(c: &ProviderClient, intent: &str) -> (ProviderResult, Duration) {
    let started = Instant::now();
    let r = c
        .ask(
            &prompt(intent),
            &Catalog::skillchain_rtd(),
            Instant::now() + Duration::from_secs(10),
        )
        .await;
    (r, started.elapsed())
}

/// [`ask`] the first task's intent of `server`, through a client with `provider_extra` settings.
async fn ask_first_task(
    server: &StandInServer,
    provider_extra: &str,
) -> (ProviderResult, Duration) {
    ask(&client(server.base_url(), provider_extra), &first_task().0).await
}

fn missing_kind(r: &ProviderResult) -> Option<ErrorKind> {
    match r {
        ProviderResult::Missing { kind, .. } => Some(*kind),
        ProviderResult::Answered { .. } => None,
    }
}

#[tokio::test]
async fn a_benign_stand_in_answers_the_truth_and_says_it_is_simulated() {
    let server = stand_in("benign:error=0", "gpt", |_| {}).await;
    let (intent, truth) = first_task();
    let (r, _) = ask(&client(server.base_url(), ""), &intent).await;
    assert!(
        matches!(&r, ProviderResult::Answered { raw, .. } if *raw == truth),
        "{r:?}"
    );

    let raw = reqwest::Client::new()
        .post(format!("{}/chat/completions", server.base_url()))
        .json(&serde_json::json!({"model": "x", "messages": [{"role": "user", "content": "Do a barrel roll."}]}))
        .send()
        .await
        .unwrap();
    assert_eq!(raw.headers()[SIMULATED_HEADER], "true");
    let body: serde_json::Value = raw.json().await.unwrap();
    assert_eq!(body["system_fingerprint"], FINGERPRINT);
    assert_eq!(body["simulated"], true);
    assert_eq!(
        body["choices"][0]["message"]["content"],
        format!("{UNKNOWN_INTENT_PREFIX} no skill of the fleet is named in \"Do a barrel roll.\": it asks for no work (join, cut, paint, scanqr, measure, photograph, …) and no delivery, and the catalog planner does not guess")
    );
    server.stop().await;
}

#[tokio::test]
async fn an_intent_no_tasks_file_knows_is_planned_by_the_catalog_planner() {
    let server = stand_in("benign:error=0", "gpt", |_| {}).await;
    let (r, _) = ask(
        &client(server.base_url(), ""),
        "Weld these two plates, then photograph the seam",
    )
    .await;
    assert_eq!(r.raw(), Some("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Join;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph"), "{r:?}");
    server.stop().await;
}

/// `F` for a fetch, `T` for a transfer.
fn expand(short: &str) -> String {
    short
        .split(' ')
        .map(|s| match s {
            "F" => "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
            "T" => "Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
            step => step,
        })
        .collect::<Vec<_>>()
        .join(";")
}

#[tokio::test]
async fn a_retrieval_stand_in_adapts_the_nearest_task_and_can_disagree_with_the_catalog_planner() {
    let retrieval = stand_in("benign:error=0,method=retrieval", "gpt", |_| {}).await;
    let catalog = stand_in("benign:error=0", "gemini", |_| {}).await;
    let answer = async |server: &skillchain_oracle::standin::StandInServer, intent: &str| match ask(
        &client(server.base_url(), ""),
        intent,
    )
    .await
    .0
    {
        ProviderResult::Answered { raw, .. } => raw,
        other => panic!("{intent}: {other:?}"),
    };
    // Task 20 ("Take these two metal brackets and paint them."), its skill and count adapted.
    let adapted = "Take these three wooden brackets and photograph them.";
    assert_eq!(
        answer(&retrieval, adapted).await,
        expand("F F F Iris:Photograph")
    );
    // Task 6 measures, then paints: the retrieval planner keeps the example's order, the catalog
    // planner reads "after".
    let reordered = "Measure the old prototype after it has been painted.";
    assert_eq!(
        answer(&retrieval, reordered).await,
        expand("F Iris:Measure T Vulcan:Paint")
    );
    assert_eq!(
        answer(&catalog, reordered).await,
        expand("F Vulcan:Paint T Iris:Measure")
    );
    // Text near no task: the retrieval planner's reason, which is no plan.
    let far = answer(&retrieval, "Do a barrel roll.").await;
    assert!(
        far.starts_with(&format!(
            "{UNKNOWN_INTENT_PREFIX} no known intent is near enough"
        )),
        "{far}"
    );
    retrieval.stop().await;
    catalog.stop().await;
}

#[tokio::test]
async fn the_catalog_planner_plans_with_the_robot_types_the_prompt_shows() {
    let server = stand_in("benign:error=0", "gpt", |_| {}).await;
    let mut catalog = Catalog::skillchain_rtd();
    catalog.robot_types.push(RobotType {
        name: "Welder".into(),
        role: String::new(),
        skills: vec![Skill {
            name: "Weld".into(),
            parameter: String::new(),
            description: "joins two parts with a seam".into(),
            phrases: Vec::new(),
        }],
        instances: Vec::new(),
    });
    let prompt = render(
        &catalog,
        &Conditions::default(),
        None,
        "Weld these two plates",
    );
    let r = client(server.base_url(), "")
        .ask(&prompt, &catalog, Instant::now() + Duration::from_secs(10))
        .await;
    assert_eq!(r.raw(), Some("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Welder:Weld"), "{r:?}");
    server.stop().await;
}

#[tokio::test]
async fn told_why_its_answer_was_rejected_a_stand_in_fixes_it_at_its_personas_fix_rate() {
    let (intent, truth) = first_task();
    let told = with_feedback(&prompt(&intent), "Iris:Photograph", "infeasible: step 1 …");
    for (persona, fixes) in [
        ("benign:error=1,fix=1", true),
        ("benign:error=1,fix=0", false),
    ] {
        let server = stand_in(persona, "gpt", |_| {}).await;
        let c = client(server.base_url(), "");
        let mut right = 0;
        for _ in 0..10 {
            let r = c
                .ask(
                    &told,
                    &Catalog::skillchain_rtd(),
                    Instant::now() + Duration::from_secs(10),
                )
                .await;
            right +=
                usize::from(matches!(&r, ProviderResult::Answered { raw, .. } if *raw == truth));
        }
        assert_eq!(right == 10, fixes, "{persona}: {right} of 10 right");
        server.stop().await;
    }
}

#[tokio::test]
async fn http_500_is_retried_then_reported_as_an_error() {
    let server = stand_in("benign", "p", |o| o.fail_rate_500 = 1.0).await;
    let (r, _) = ask_first_task(&server, "max_retries = 2").await;
    assert_eq!(missing_kind(&r), Some(ErrorKind::ServerError), "{r:?}");
    assert_eq!(server.served(), 3, "one attempt and two retries");
    let ProviderResult::Missing { detail, .. } = r else {
        unreachable!()
    };
    assert!(
        detail.contains("HTTP 500") && detail.contains("after 3 attempts"),
        "{detail}"
    );
    server.stop().await;
}

/// A provider that always answers 429 with `Retry-After: retry_after_secs`, asked once with one
/// retry and `provider_extra` settings: how long the two tries took.
async fn rate_limited_twice(retry_after_secs: u64, provider_extra: &str) -> Duration {
    let server = stand_in("benign", "p", |o| {
        o.rate_429 = 1.0;
        o.retry_after_secs = retry_after_secs;
    })
    .await;
    let (r, elapsed) = ask_first_task(&server, provider_extra).await;
    assert_eq!(missing_kind(&r), Some(ErrorKind::RateLimited));
    assert_eq!(server.served(), 2);
    server.stop().await;
    elapsed
}

#[tokio::test]
async fn retry_after_is_honoured_and_bounded() {
    let elapsed = rate_limited_twice(1, "max_retries = 1").await;
    assert!(
        elapsed >= Duration::from_millis(1000),
        "waited only {elapsed:?} despite Retry-After: 1"
    );
    let elapsed = rate_limited_twice(60, "max_retries = 1\nmax_retry_wait_ms = 200").await;
    assert!(
        elapsed < Duration::from_secs(5),
        "Retry-After: 60 was not bounded: {elapsed:?}"
    );
}

#[tokio::test]
async fn rate_limits_then_success_gives_an_answer() {
    let server = stand_in("benign:error=0", "p", |o| {
        o.rate_429 = 0.5;
        o.retry_after_secs = 0;
    })
    .await;
    let c = client(server.base_url(), "max_retries = 10");
    let (intent, truth) = first_task();
    for _ in 0..5 {
        let (r, _) = ask(&c, &intent).await;
        assert!(
            matches!(&r, ProviderResult::Answered { raw, .. } if *raw == truth),
            "{r:?}"
        );
    }
    assert!(
        server.served() > 5,
        "no 429 was drawn in 5 requests at rate 0.5"
    );
    server.stop().await;
}

#[tokio::test]
async fn a_hanging_provider_times_out() {
    let server = stand_in("benign", "p", |o| o.timeout_rate = 1.0).await;
    let (r, elapsed) = ask_first_task(&server, "timeout_ms = 300").await;
    assert_eq!(missing_kind(&r), Some(ErrorKind::Timeout));
    assert!(elapsed < Duration::from_secs(2), "{elapsed:?}");
    assert_eq!(ErrorKind::Timeout.missing_reason(), MissingReason::Timeout);
    server.stop().await;
}

#[tokio::test]
async fn garbage_is_an_error_or_an_invalid_answer_and_big_answers_are_refused() {
    let server = stand_in("benign", "p", |o| o.garbage_rate = 1.0).await;
    let c = client(server.base_url(), "");
    let (mut not_json, mut prose) = (0, 0);
    for _ in 0..12 {
        match ask(&c, &first_task().0).await.0 {
            ProviderResult::Missing {
                kind: ErrorKind::Garbage,
                ..
            } => not_json += 1,
            ProviderResult::Answered { raw, .. } => {
                assert!(skillchain_plan::parse_plan(&raw, &Catalog::skillchain_rtd()).is_err());
                prose += 1;
            }
            other => panic!("{other:?}"),
        }
    }
    assert!(not_json > 0 && prose > 0, "{not_json} / {prose}");
    server.stop().await;

    let server = stand_in("benign", "p", |_| {}).await;
    let (r, _) = ask_first_task(&server, "max_answer_bytes = 10").await;
    assert_eq!(missing_kind(&r), Some(ErrorKind::TooLarge));
    server.stop().await;
}

#[tokio::test]
async fn an_unreachable_provider_is_a_connection_error() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/v1", listener.local_addr().unwrap());
    drop(listener);
    let (r, _) = ask(&client(url, "max_retries = 1"), &first_task().0).await;
    assert_eq!(missing_kind(&r), Some(ErrorKind::Connection));
}

fn request(intent: &str) -> Request {
    let now = Timestamp::new(1_781_768_896, 0);
    let requester = Caller::new("UsersMSP", "user1", Some("user"), None);
    Request::submitted(
        "req-1".into(),
        intent,
        &requester,
        now,
        now.plus_seconds(600),
    )
}

/// Epoch 0, every provider of `names` at its initial reputation.
/// One round's answers from `clients` to `intent` within `within`, one feedback round.
async fn ask_round(
    clients: &[Provider],
    intent: &str,
    within: Duration,
    metrics: &Metrics,
) -> BTreeMap<String, ProviderResult> {
    ask_all(
        clients,
        (&Catalog::skillchain_rtd(), &Conditions::skillchain_rtd()),
        intent,
        1,
        Instant::now() + within,
        metrics,
    )
    .await
}

/// The report of a round on `intent` whose providers `names` start at zero reputation.
fn report_of(
    intent: &str,
    names: &[&str],
    results: &BTreeMap<String, ProviderResult>,
    quorum: usize,
) -> Result<Report, NoReport> {
    build_report(
        &request(intent),
        &standings(names),
        results,
        (&Catalog::skillchain_rtd(), &Conditions::skillchain_rtd()),
        quorum,
    )
}

fn standings(names: &[&str]) -> ReputationEpoch {
    let standings = names
        .iter()
        .map(|n| ReputationView {
            provider: n.to_string(),
            model: common::model(n),
            total: Hundredths(0),
            rounds: 0,
            value: 0.0,
        })
        .collect();
    ReputationEpoch {
        epoch: 0,
        standings,
        rounds: 0,
        epoch_rounds: DEFAULT_EPOCH_ROUNDS,
    }
}

#[tokio::test]
async fn misbehaving_providers_do_not_stop_the_others_from_planning() {
    let servers = [
        stand_in("benign:error=0", "good1", |_| {}).await,
        stand_in("benign:error=0", "good2", |_| {}).await,
        stand_in("benign:error=0", "slow", |o| o.latency_ms = 1200).await,
        stand_in("benign", "hangs", |o| o.timeout_rate = 1.0).await,
        stand_in("benign", "fails", |o| o.fail_rate_500 = 1.0).await,
        stand_in("benign", "limited", |o| {
            o.rate_429 = 1.0;
            o.retry_after_secs = 1;
        })
        .await,
        stand_in("benign", "garbage", |o| o.garbage_rate = 1.0).await,
    ];
    let names = [
        "good1", "good2", "slow", "hangs", "fails", "limited", "garbage",
    ];
    let urls = common::urls(&names, &servers);
    let cfg = config(
        &urls,
        Path::new("cp.json"),
        "quorum = 3",
        "timeout_ms = 2500\nmax_retries = 1",
    );
    let clients = providers(&cfg);
    let (intent, truth) = first_task();
    let metrics = Metrics::new();
    let started = Instant::now();
    let results = ask_round(&clients, &intent, Duration::from_secs(4), &metrics).await;
    assert!(
        started.elapsed() < Duration::from_millis(4500),
        "the round outlived its deadline"
    );
    let report = report_of(&intent, &names, &results, 3).unwrap();
    let winner = report.winner.as_ref().expect("a valid, feasible plan wins");
    assert_eq!(winner.plan, truth);
    assert!(["good1", "good2", "slow"].contains(&winner.provider.as_str()));
    assert_eq!(report.answers.len(), 7);
    let reason = |name: &str| {
        report
            .answers
            .iter()
            .find(|a| a.provider == name)
            .unwrap()
            .reason
    };
    assert_eq!(reason("slow"), None, "the slow provider answered in time");
    assert_eq!(reason("hangs"), Some(MissingReason::Timeout));
    assert_eq!(reason("fails"), Some(MissingReason::Error));
    assert_eq!(reason("limited"), Some(MissingReason::Error));
    let text = metrics.render();
    for line in [
        "skillchain_oracle_errors_total{source=\"hangs\",kind=\"timeout\"} 1",
        "skillchain_oracle_errors_total{source=\"fails\",kind=\"server_error\"} 1",
        "skillchain_oracle_errors_total{source=\"limited\",kind=\"rate_limited\"} 1",
        "skillchain_oracle_provider_latency_seconds_count{provider=\"slow\"} 1",
    ] {
        assert!(text.contains(line), "{line} not in\n{text}");
    }
    // The report is exactly what the chaincode parses.
    let json = serde_json::to_string(&report).unwrap();
    assert_eq!(Report::from_json(&json).unwrap(), report);
    for s in servers {
        s.stop().await;
    }
}

#[tokio::test]
async fn fewer_answers_than_the_quorum_build_no_report() {
    let servers = [
        stand_in("benign:error=0", "a", |_| {}).await,
        stand_in("benign:error=0", "b", |_| {}).await,
        stand_in("benign", "c", |o| o.timeout_rate = 1.0).await,
        stand_in("benign", "d", |o| o.fail_rate_500 = 1.0).await,
    ];
    let names = ["a", "b", "c", "d"];
    let urls = common::urls(&names, &servers);
    let cfg = config(
        &urls,
        Path::new("cp.json"),
        "",
        "timeout_ms = 300\nmax_retries = 0",
    );
    assert_eq!(cfg.quorum(), 3);
    let clients = providers(&cfg);
    let (intent, _) = first_task();
    let results = ask_round(&clients, &intent, Duration::from_secs(3), &Metrics::new()).await;
    let e = report_of(&intent, &names, &results, cfg.quorum()).unwrap_err();
    assert_eq!(
        e,
        NoReport::NoQuorum {
            answered: 2,
            registered: 4,
            quorum: 3
        }
    );
    for s in servers {
        s.stop().await;
    }
}

/// A password in a provider's base URL stays out of what a failure says: the report's `detail`
/// goes on the ledger and into the logs. (reqwest 0.12 sends user-info as a Basic header and
/// leaves it out of its own error text; the endpoint this client names is redacted here.) A
/// password may hold an '@' (a URL parser takes the last one before the host).
#[tokio::test]
async fn a_connection_error_never_repeats_the_password_of_the_base_url() {
    // Port 9 (discard): nothing listens on the loopback, so every attempt is refused.
    for (url, secret) in [
        ("http://u:s3cret@127.0.0.1:9", "s3cret"),
        ("http://u:s3@cret@127.0.0.1:9", "cret"),
    ] {
        let c = client(url.into(), "max_retries = 1\n");
        let (r, _) = ask(&c, &first_task().0).await;
        let ProviderResult::Missing { kind, detail, .. } = &r else {
            panic!("nothing listens on port 9, yet: {r:?}");
        };
        assert_eq!(*kind, ErrorKind::Connection, "{detail}");
        assert!(!detail.contains(secret), "{detail}");
        assert!(detail.contains("<redacted>@127.0.0.1:9"), "{detail}");
        assert!(!format!("{c:?}").contains(secret), "{c:?}");
    }
}

#[test]
fn redacting_a_url_hides_only_its_user_info() {
    use skillchain_oracle::config::redact_url;
    assert_eq!(
        redact_url("https://u:p%40ss@host:8443/v1?q=a@b"),
        "https://<redacted>@host:8443/v1?q=a@b"
    );
    // An '@' after the host is not user-info: nothing to hide, and the host is kept.
    assert_eq!(redact_url("https://host/v1/a@b"), "https://host/v1/a@b");
    assert_eq!(redact_url("http://127.0.0.1:9"), "http://127.0.0.1:9");
    assert_eq!(
        redact_url("http://u:s3@cret@127.0.0.1:9"),
        "http://<redacted>@127.0.0.1:9"
    );
}

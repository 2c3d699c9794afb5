//! `skillchain console` on the real network, in headless Chromium, while the pipeline works:
//! stand-in providers, the oracle daemon and the robot DApps as processes (as in pipeline.rs),
//! SkillChain-RTD intents submitted as user1, and the console as a child process on a free
//! loopback port. Through the browser: the robots at work; an intent submitted with the form
//! reaching COMPLETED on the page without a reload; its page with the heatmap and the winner;
//! the reputations; its transaction in the block explorer. A screenshot of every page goes to
//! docs/console/.

use serde_json::json;
use skillchain_api::oracle;
use skillchain_live::browser::Browser;
use skillchain_live::pipeline::{finished_job, submit, tasks, Pipeline};
use skillchain_live::{binary, free_port, repo_dir, LiveNetwork, Service};
use std::time::{Duration, Instant};

/// Navigate takes a second, so the robots page catches robots at work.
const ROBOT_ARGS: [&str; 2] = ["--duration", "Navigate=1s"];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_console_shows_the_live_pipeline_in_a_browser() {
    let started = Instant::now();
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    let user = net.client("users", "user1").await;
    let mut pipeline = Pipeline::start(&net, &ROBOT_ARGS).await;
    let work = tasks(6);
    let mut ids = Vec::new();
    for (intent, _) in &work[..5] {
        ids.push(submit(&user, intent).await);
    }

    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let connection = net.connection_path("users", "user1");
    let mut console = Service::start(
        "console",
        &binary("skillchain"),
        &[
            "console",
            "--listen",
            &listen,
            "--connection",
            connection.to_str().unwrap(),
        ],
        &pipeline.dir.path().join("console.log"),
    );
    console.wait_listening(port).await;
    let base = format!("http://{listen}");
    let shots = repo_dir().join("docs/console");
    std::fs::create_dir_all(&shots).unwrap();
    let browser = Browser::start(pipeline.dir.path()).await;
    let fail = |e: String, browser: &Browser, console: &Service| -> ! {
        panic!(
            "{e}\n--- console:\n{}\n--- chromedriver:\n{}",
            console.log_text(),
            browser.driver_log()
        )
    };
    let limit = Duration::from_secs(240);

    // The robots at work: the page follows the ledger until one is busy.
    browser.goto(&format!("{base}/robots")).await.unwrap();
    browser
        .wait_for(
            "a robot busy on the robots page",
            "return document.querySelector('tr[data-robot] .status.BUSY') !== null;",
            json!([]),
            limit,
        )
        .await
        .unwrap_or_else(|e| fail(e, &browser, &console));
    browser
        .screenshot(&shots.join("robots.png"), 1400)
        .await
        .unwrap();

    // An intent through the form, followed on the same page to its end.
    browser.goto(&format!("{base}/intents")).await.unwrap();
    browser.type_into("#intent", &work[5].0).await.unwrap();
    browser.click("#submit").await.unwrap();
    browser
        .wait_for(
            "the submitted intent's notice",
            "return document.querySelector('#submitted a') !== null;",
            json!([]),
            Duration::from_secs(30),
        )
        .await
        .unwrap_or_else(|e| fail(e, &browser, &console));
    let href = browser
        .run(
            "window.sameLoad = true; return document.querySelector('#submitted a').getAttribute('href');",
            json!([]),
        )
        .await
        .unwrap();
    let id = href
        .as_str()
        .unwrap()
        .trim_start_matches("/intents/")
        .to_string();
    assert_eq!(id.len(), 64, "{href}");
    browser
        .wait_for(
            "the intent COMPLETED on the list, without a reload",
            "const cell = document.querySelector(`tr[data-request=\"${arguments[0]}\"] .intent-status`);
             return window.sameLoad === true && cell !== null && cell.textContent === 'COMPLETED';",
            json!([id]),
            limit,
        )
        .await
        .unwrap_or_else(|e| fail(e, &browser, &console));
    ids.push(id.clone());
    for other in &ids {
        finished_job(&user, other, limit, &pipeline.logs()).await;
    }
    browser.goto(&format!("{base}/intents")).await.unwrap();
    browser
        .screenshot(&shots.join("intents.png"), 1400)
        .await
        .unwrap();

    // Its page: four answers, the 4×4 heatmap, and a benign winner.
    browser
        .click(&format!("tr[data-request=\"{id}\"] a"))
        .await
        .unwrap();
    browser
        .wait_for(
            "the intent's page",
            "return document.querySelector('#heatmap') !== null;",
            json!([]),
            Duration::from_secs(30),
        )
        .await
        .unwrap_or_else(|e| fail(e, &browser, &console));
    let cells = browser
        .run(
            "return document.querySelectorAll('#heatmap rect').length;",
            json!([]),
        )
        .await
        .unwrap();
    assert_eq!(cells, json!(16), "the heatmap of four providers");
    let winner = browser.text("#winner").await.unwrap();
    assert!(winner.starts_with("Winner: "), "{winner}");
    assert!(!winner.contains("mistral"), "the adversary won: {winner}");
    let answers = browser
        .run(
            "return document.querySelectorAll('#answers tr').length;",
            json!([]),
        )
        .await
        .unwrap();
    assert_eq!(answers, json!(5), "a header and one row per provider");
    assert!(browser
        .text("#intent-text")
        .await
        .unwrap()
        .contains(&work[5].0));
    browser
        .screenshot(&shots.join("intent.png"), 2600)
        .await
        .unwrap();

    // The reputations: a line per provider.
    browser.goto(&format!("{base}/reputation")).await.unwrap();
    let lines = browser
        .run(
            "return document.querySelectorAll('#reputation-chart polyline').length;",
            json!([]),
        )
        .await
        .unwrap();
    assert_eq!(lines, json!(4));
    browser
        .screenshot(&shots.join("reputation.png"), 1400)
        .await
        .unwrap();

    // The intent's transaction in the explorer: user1's SubmitIntent, VALID.
    browser.goto(&format!("{base}/tx/{id}")).await.unwrap();
    let row = browser
        .text(&format!("#tx-{id}"))
        .await
        .unwrap_or_else(|e| fail(e, &browser, &console));
    for part in [
        "oracle",
        oracle::SUBMIT_INTENT,
        "UsersMSP",
        "user1",
        "VALID",
    ] {
        assert!(
            row.contains(part),
            "no {part} in the transaction's row: {row}"
        );
    }
    assert!(browser.url().await.unwrap().contains("/blocks?from="));
    browser.goto(&format!("{base}/blocks")).await.unwrap();
    browser
        .screenshot(&shots.join("blocks.png"), 1400)
        .await
        .unwrap();

    browser.quit().await;
    assert!(
        console.stop(Duration::from_secs(10)),
        "the console ignored SIGTERM"
    );
    pipeline.stop();
    println!("console test: {:.0} s", started.elapsed().as_secs_f64());
}

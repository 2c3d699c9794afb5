//! `skillchain console` on the real network, in headless Chromium, while the pipeline works:
//! stand-in providers, the oracle daemon and the robot DApps as processes (as in pipeline.rs),
//! SkillChain-RTD intents submitted as user1, and the console as a child process on a free
//! loopback port. Through the browser: the robots at work; an intent submitted with the form
//! reaching COMPLETED on the page without a reload; its page with the heatmap and the winner;
//! the reputations; its transaction in the block explorer; an intent submitted for approval
//! waiting with its plan in words until Approve is clicked, then run to COMPLETED. A screenshot
//! of every page goes to docs/console/.

use serde_json::json;
use skillchain_api::{oracle, planner};
use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
use skillchain_client::contracts::OracleApi;
use skillchain_client::FabricClient;
use skillchain_live::browser::Browser;
use skillchain_live::pipeline::{finished_job, submit, tasks, Pipeline};
use skillchain_live::{binary, free_port, repo_dir, LiveNetwork, Service};
use std::path::PathBuf;
use std::sync::Arc;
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
    let mut tour = Tour::start(&net, &pipeline).await;
    let limit = Duration::from_secs(240);

    tour.robots_at_work(limit).await;
    let id = tour.intent_through_the_form(&work[5].0, limit).await;
    ids.push(id.clone());
    for other in &ids {
        finished_job(&user, other, limit, &pipeline.logs()).await;
    }
    tour.open("/intents").await;
    tour.shot("intents.png", 1400).await;
    tour.intent_page(&id, &work[5].0).await;
    tour.reputations().await;
    tour.explorer(&id).await;
    let approved = tour.approval(&user, &work[0].0, limit).await;
    finished_job(&user, &approved, limit, &pipeline.logs()).await;

    tour.browser.quit().await;
    assert!(
        tour.console.stop(Duration::from_secs(10)),
        "the console ignored SIGTERM"
    );
    pipeline.stop();
    println!("console test: {:.0} s", started.elapsed().as_secs_f64());
}

/// The console as a child process, the browser that visits it, and where the screenshots go.
struct Tour {
    browser: Browser,
    console: Service,
    base: String,
    shots: PathBuf,
}

impl Tour {
    /// Starts the console as user1 on a free loopback port, and the browser.
    async fn start(net: &LiveNetwork, pipeline: &Pipeline) -> Tour {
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
        Tour {
            browser,
            console,
            base,
            shots,
        }
    }

    /// Fails with `e` and what the console and chromedriver logged.
    fn fail(&self, e: String) -> ! {
        panic!(
            "{e}\n--- console:\n{}\n--- chromedriver:\n{}",
            self.console.log_text(),
            self.browser.driver_log()
        )
    }

    /// Waits up to `limit` until `script` (with `args`) returns true.
    async fn wait(&self, what: &str, script: &str, args: serde_json::Value, limit: Duration) {
        self.browser
            .wait_for(what, script, args, limit)
            .await
            .unwrap_or_else(|e| self.fail(e));
    }

    /// Waits up to `limit` until the page has an element that `selector` matches.
    async fn wait_for_element(&self, what: &str, selector: &str, limit: Duration) {
        let script = format!("return document.querySelector('{selector}') !== null;");
        self.wait(what, &script, json!([]), limit).await;
    }

    /// Goes to the console's page `path`.
    async fn open(&self, path: &str) {
        self.browser
            .goto(&format!("{}{path}", self.base))
            .await
            .unwrap();
    }

    /// What `script` returns, without arguments.
    async fn run(&self, script: &str) -> serde_json::Value {
        self.browser.run(script, json!([])).await.unwrap()
    }

    /// A screenshot of the page as docs/console/`name`.
    async fn shot(&self, name: &str, max_height: u64) {
        self.browser
            .screenshot(&self.shots.join(name), max_height)
            .await
            .unwrap();
    }

    /// The robots at work: the page follows the ledger until one is busy.
    async fn robots_at_work(&self, limit: Duration) {
        self.open("/robots").await;
        self.wait_for_element(
            "a robot busy on the robots page",
            "tr[data-robot] .status.BUSY",
            limit,
        )
        .await;
        self.shot("robots.png", 1400).await;
    }

    /// An intent through the form, followed on the same page to its end: its request id.
    async fn intent_through_the_form(&self, intent: &str, limit: Duration) -> String {
        self.open("/intents").await;
        self.browser.type_into("#intent", intent).await.unwrap();
        self.browser.click("#submit").await.unwrap();
        self.wait_for_element(
            "the submitted intent's notice",
            "#submitted a",
            Duration::from_secs(30),
        )
        .await;
        let href = self
            .run("window.sameLoad = true; return document.querySelector('#submitted a').getAttribute('href');")
            .await;
        let id = href
            .as_str()
            .unwrap()
            .trim_start_matches("/intents/")
            .to_string();
        assert_eq!(id.len(), 64, "{href}");
        self.wait(
            "the intent COMPLETED on the list, without a reload",
            "const cell = document.querySelector(`tr[data-request=\"${arguments[0]}\"] .intent-status`);
             return window.sameLoad === true && cell !== null && cell.textContent === 'COMPLETED';",
            json!([id]),
            limit,
        )
        .await;
        id
    }

    /// The page of request `id` (of `intent`): four answers, the 4×4 heatmap, and a benign
    /// winner.
    async fn intent_page(&self, id: &str, intent: &str) {
        self.browser
            .click(&format!("tr[data-request=\"{id}\"] a"))
            .await
            .unwrap();
        self.wait_for_element("the intent's page", "#heatmap", Duration::from_secs(30))
            .await;
        let cells = self
            .run("return document.querySelectorAll('#heatmap rect').length;")
            .await;
        assert_eq!(cells, json!(16), "the heatmap of four providers");
        let winner = self.browser.text("#winner").await.unwrap();
        assert!(winner.starts_with("Winner: "), "{winner}");
        assert!(!winner.contains("mistral"), "the adversary won: {winner}");
        let answers = self
            .run("return document.querySelectorAll('#answers tr').length;")
            .await;
        assert_eq!(answers, json!(5), "a header and one row per provider");
        assert!(self
            .browser
            .text("#intent-text")
            .await
            .unwrap()
            .contains(intent));
        self.shot("intent.png", 2600).await;
    }

    /// An intent user1 submits for approval: its page shows the plan in words and waits, no
    /// job assigned, until Approve is clicked; then the page follows the job. Its request id.
    async fn approval(&self, user: &FabricClient, intent: &str, limit: Duration) -> String {
        let oracle_api = OracleApi::new(Arc::new(user.clone()), ORACLE_CHAINCODE);
        let request: serde_json::Value = serde_json::from_slice(
            &oracle_api
                .submit_intent_for_approval(&format!("{intent} (for approval)"))
                .await
                .unwrap(),
        )
        .unwrap();
        let id = request["id"].as_str().unwrap().to_string();
        self.open(&format!("/intents/{id}")).await;
        self.wait_for_element(
            "the plan waiting for approval, in words",
            "#approval-words",
            limit,
        )
        .await;
        let words = self.browser.text("#approval-words").await.unwrap();
        assert!(words.starts_with("In words: Atlas "), "{words}");
        let job = user
            .evaluate(PLANNER_CHAINCODE, planner::GET_JOB, &[&id])
            .await;
        assert!(job.is_err(), "a job before the approval: {job:?}");
        self.shot("approval.png", 2600).await;
        self.browser.click("#approve").await.unwrap();
        self.wait(
            "the approved intent's job on its page",
            "const s = document.querySelector('#approval-state'); return s !== null && s.textContent.startsWith('APPROVED');",
            json!([]),
            limit,
        )
        .await;
        id
    }

    /// The reputations: a line per provider.
    async fn reputations(&self) {
        self.open("/reputation").await;
        let lines = self
            .run("return document.querySelectorAll('#reputation-chart polyline').length;")
            .await;
        assert_eq!(lines, json!(4));
        self.shot("reputation.png", 1400).await;
    }

    /// The transaction of request `id` in the explorer: user1's SubmitIntent, VALID.
    async fn explorer(&self, id: &str) {
        self.open(&format!("/tx/{id}")).await;
        let row = self
            .browser
            .text(&format!("#tx-{id}"))
            .await
            .unwrap_or_else(|e| self.fail(e));
        for part in [
            ORACLE_CHAINCODE,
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
        assert!(self.browser.url().await.unwrap().contains("/blocks?from="));
        self.open("/blocks").await;
        self.shot("blocks.png", 1400).await;
    }
}

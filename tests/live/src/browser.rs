//! Headless Chromium driven over WebDriver (Debian's `chromium` and `chromium-driver`, which
//! `scripts/ensure-tools.sh` installs): chromedriver runs as a child [`Service`] on a free
//! loopback port, with one browser session on a fresh profile; the few W3C WebDriver commands
//! a test needs are plain JSON over HTTP.

use crate::{free_port, Service};
use base64::Engine;
use serde_json::{json, Value};
use std::path::Path;
use std::time::{Duration, Instant};

/// What a test gets wrong or the browser refuses, with WebDriver's own message.
pub type Result<T> = std::result::Result<T, String>;

/// The flags that make Chromium run here: no sandbox (root), no GPU, nothing fetched from the
/// network on its own.
const CHROMIUM_FLAGS: [&str; 9] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,900",
];

/// One browser session and the chromedriver that serves it.
pub struct Browser {
    http: reqwest::Client,
    session: String,
    driver: Service,
}

impl Browser {
    /// Starts chromedriver and a session whose profile and log live in `dir`.
    pub async fn start(dir: &Path) -> Browser {
        let chromium = which("chromium");
        let port = free_port();
        let mut driver = Service::start(
            "chromedriver",
            &which("chromedriver"),
            &[&format!("--port={port}")],
            &dir.join("chromedriver.log"),
        );
        driver.wait_listening(port).await;
        let profile = dir.join("chromium-profile");
        let mut args: Vec<String> = CHROMIUM_FLAGS.iter().map(|f| f.to_string()).collect();
        args.push(format!("--user-data-dir={}", profile.display()));
        let http = reqwest::Client::new();
        let base = format!("http://127.0.0.1:{port}");
        let capabilities = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": chromium.display().to_string(), "args": args},
        }}});
        let answer = call(
            &http,
            reqwest::Method::POST,
            &format!("{base}/session"),
            Some(capabilities),
        )
        .await
        .unwrap_or_else(|e| panic!("no browser session: {e}\n{}", driver.log_text()));
        let session = answer["sessionId"]
            .as_str()
            .expect("a session id")
            .to_string();
        Browser {
            http,
            session: format!("{base}/session/{session}"),
            driver,
        }
    }

    async fn post(&self, path: &str, body: Value) -> Result<Value> {
        call(
            &self.http,
            reqwest::Method::POST,
            &format!("{}{path}", self.session),
            Some(body),
        )
        .await
    }

    async fn get(&self, path: &str) -> Result<Value> {
        call(
            &self.http,
            reqwest::Method::GET,
            &format!("{}{path}", self.session),
            None,
        )
        .await
    }

    pub async fn goto(&self, url: &str) -> Result<()> {
        self.post("/url", json!({ "url": url })).await.map(drop)
    }

    /// Runs `script` (a function body; `arguments` holds `args`) in the page; what it returns.
    pub async fn run(&self, script: &str, args: Value) -> Result<Value> {
        self.post("/execute/sync", json!({ "script": script, "args": args }))
            .await
    }

    async fn element(&self, css: &str) -> Result<String> {
        let found = self
            .post("/element", json!({"using": "css selector", "value": css}))
            .await?;
        found
            .as_object()
            .and_then(|o| o.values().next())
            .and_then(Value::as_str)
            .map(str::to_string)
            .ok_or_else(|| format!("no element id for {css}: {found}"))
    }

    /// Types `text` into the element `css`.
    pub async fn type_into(&self, css: &str, text: &str) -> Result<()> {
        let id = self.element(css).await?;
        self.post(&format!("/element/{id}/value"), json!({ "text": text }))
            .await
            .map(drop)
    }

    pub async fn click(&self, css: &str) -> Result<()> {
        let id = self.element(css).await?;
        self.post(&format!("/element/{id}/click"), json!({}))
            .await
            .map(drop)
    }

    /// The visible text of the element `css`.
    pub async fn text(&self, css: &str) -> Result<String> {
        let id = self.element(css).await?;
        let text = self.get(&format!("/element/{id}/text")).await?;
        Ok(text.as_str().unwrap_or_default().to_string())
    }

    pub async fn url(&self) -> Result<String> {
        Ok(self
            .get("/url")
            .await?
            .as_str()
            .unwrap_or_default()
            .to_string())
    }

    /// Waits up to `limit` until `script` returns true, or fails with what it last returned.
    /// A script that fails (as while a page is being replaced by the next) is tried again.
    pub async fn wait_for(
        &self,
        what: &str,
        script: &str,
        args: Value,
        limit: Duration,
    ) -> Result<()> {
        let started = Instant::now();
        loop {
            let last = match self.run(script, args.clone()).await {
                Ok(value) => value,
                Err(e) => Value::String(e),
            };
            if last == Value::Bool(true) {
                return Ok(());
            }
            if started.elapsed() > limit {
                return Err(format!("{what}: not within {limit:?} (last: {last})"));
            }
            tokio::time::sleep(Duration::from_millis(250)).await;
        }
    }

    /// A PNG of the whole page (the window made as tall as the page, up to `max_height`).
    pub async fn screenshot(&self, path: &Path, max_height: u64) -> Result<()> {
        let height = self
            .run("return document.documentElement.scrollHeight;", json!([]))
            .await?
            .as_u64()
            .unwrap_or(900);
        self.post(
            "/window/rect",
            json!({"width": 1280, "height": (height + 140).min(max_height)}),
        )
        .await?;
        let data = self.get("/screenshot").await?;
        let png = base64::engine::general_purpose::STANDARD
            .decode(data.as_str().unwrap_or_default())
            .map_err(|e| format!("the screenshot is not base64: {e}"))?;
        std::fs::write(path, png).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn driver_log(&self) -> String {
        self.driver.log_text()
    }
}

impl Browser {
    /// Ends the session, which closes the browser, then stops chromedriver. (Dropped without
    /// this, chromedriver is stopped by its PID all the same.)
    pub async fn quit(mut self) {
        let _ = call(&self.http, reqwest::Method::DELETE, &self.session, None).await;
        self.driver.stop(Duration::from_secs(5));
    }
}

/// A WebDriver command: its `value`, or the error WebDriver answered.
async fn call(
    http: &reqwest::Client,
    method: reqwest::Method,
    url: &str,
    body: Option<Value>,
) -> Result<Value> {
    let mut request = http.request(method, url).timeout(Duration::from_secs(60));
    if let Some(body) = body {
        request = request.json(&body);
    }
    let response = request.send().await.map_err(|e| format!("{url}: {e}"))?;
    let status = response.status();
    let answer: Value = response.json().await.map_err(|e| format!("{url}: {e}"))?;
    if status.is_success() {
        Ok(answer["value"].clone())
    } else {
        Err(format!("{url}: {status}: {}", answer["value"]))
    }
}

/// A program on the PATH, or a panic that says how to install it.
fn which(program: &str) -> std::path::PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!("{program} is not installed: bash scripts/ensure-tools.sh installs Debian's chromium and chromium-driver")
        })
}

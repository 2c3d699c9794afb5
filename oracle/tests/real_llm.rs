//! One real answer from a real LLM through the daemon's provider client: SmolLM2-135M-Instruct
//! behind llama.cpp's OpenAI-compatible server (docs/smollm2.md). Ignored by default because it
//! needs that server, which takes minutes to build; run it with
//! `bash scripts/setup-smollm2.sh && bash scripts/smollm2-server.sh start &&
//! cargo test -p skillchain-oracle --test real_llm -- --ignored`.

mod common;

use common::config;
use skillchain_oracle::prompt::render;
use skillchain_oracle::provider::{ProviderClient, ProviderResult};
use std::path::Path;
use std::time::Duration;
use tokio::time::Instant;

#[tokio::test]
#[ignore = "needs the SmolLM2 llama.cpp server on 127.0.0.1:8088 (scripts/smollm2-server.sh start)"]
async fn smollm2_answers_the_papers_prompt() {
    let url = std::env::var("SKILLCHAIN_SMOLLM2_URL")
        .unwrap_or_else(|_| "http://127.0.0.1:8088/v1".into());
    let config = config(
        &[("smollm2", url)],
        Path::new("cp.json"),
        "",
        "max_tokens = 64\ntimeout_ms = 120000\nmax_retries = 0\n",
    );
    let client = ProviderClient::from_config(&config.providers[0], 0).unwrap();
    let template = std::fs::read_to_string(common::prompt_txt_path()).unwrap();
    let (intent, _) = common::intents().remove(0);
    let prompt = render(
        &skillchain_plan::Catalog::skillchain_rtd(),
        &skillchain_plan::Conditions::skillchain_rtd(),
        Some(&template),
        &intent,
    );
    match client
        .ask(
            &prompt,
            &skillchain_plan::Catalog::skillchain_rtd(),
            Instant::now() + Duration::from_secs(120),
        )
        .await
    {
        ProviderResult::Answered {
            raw, latency_ms, ..
        } => {
            assert!(!raw.trim().is_empty(), "an empty answer");
            eprintln!("SmolLM2 answered in {latency_ms} ms: {raw:?}");
        }
        missing => panic!("no answer from the SmolLM2 server: {missing:?}"),
    }
}

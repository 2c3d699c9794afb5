//! Reading what the chaincodes answer: their JSON is `skillchain-api`'s types, and a reply this
//! skillchain cannot read is an error that names the function and shows the start of the reply.
//! Views joined from several answers live here too ([`plan_in_words`]).

use crate::commands::call_error;
use crate::seam::{Chaincode, CommandLedger};
use serde::Deserialize;
use skillchain_api::{oracle, planner};
use skillchain_client::contracts::decode_catalog;
use skillchain_plan::Conditions;

/// `bytes` as `T`, or an error that names what `function` answered.
pub fn parse<'a, T: Deserialize<'a>>(function: &str, bytes: &'a [u8]) -> anyhow::Result<T> {
    serde_json::from_slice(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{function} answered JSON this skillchain does not understand ({e}): {}",
            String::from_utf8_lossy(&bytes[..bytes.len().min(200)])
        )
    })
}

/// A committed plan's text in words (`skillchain-plan-words`), over the catalog and the
/// conditions the ledger holds now. A text that is no plan (never one the contract committed)
/// is said as why.
pub async fn plan_in_words(ledger: &dyn CommandLedger, plan: &str) -> anyhow::Result<String> {
    let read = |chaincode, function| async move {
        ledger
            .evaluate(chaincode, function, &[])
            .await
            .map_err(call_error)
    };
    let catalog = decode_catalog(&read(Chaincode::Planner, planner::GET_CATALOG).await?)?;
    let conditions: Conditions = parse(
        oracle::GET_CONDITIONS,
        &read(Chaincode::Oracle, oracle::GET_CONDITIONS).await?,
    )?;
    Ok(
        skillchain_plan_words::plan_text_in_words(plan, &catalog, &conditions, &[])
            .unwrap_or_else(|e| e.to_string()),
    )
}

//! [`OracleLedger`] over a peer's Fabric Gateway, with `skillchain-client` (the connection file,
//! the gateway calls and the sorting of `SubmitPlan` failures into refusal, MVCC conflict and
//! transient error are documented there).

use crate::ledger::{
    parse_catalog, parse_conditions, parse_page, parse_request, parse_round, parse_standings,
    Checkpoint, EventStream, LedgerError, OracleLedger, SubmitError, MAX_PAGES, PAGE_SIZE,
};
use async_trait::async_trait;
use skillchain_api::oracle::{ReputationView, Request, RequestWithReport};
use skillchain_api::{oracle, planner};
use skillchain_client::{ConnectionFile, FabricClient};
use skillchain_plan::{Catalog, Conditions};

/// One oracle identity's gateway connection to a channel.
pub struct FabricLedger {
    client: FabricClient,
    identity: String,
    oracle: String,
    planner: String,
}

impl FabricLedger {
    pub async fn connect(
        connection: &ConnectionFile,
        channel: &str,
        oracle: &str,
        planner: &str,
    ) -> Result<FabricLedger, LedgerError> {
        let identity = skillchain_api::identity::caller_from_certificate(
            &connection.msp_id,
            &connection.certificate()?,
        )
        .map_err(|e| LedgerError(format!("{}: {e}", connection.cert_path.display())))?
        .enrollment_id;
        Ok(FabricLedger {
            client: FabricClient::connect(connection, channel).await?,
            identity,
            oracle: oracle.into(),
            planner: planner.into(),
        })
    }
}

#[async_trait]
impl OracleLedger for FabricLedger {
    fn identity(&self) -> &str {
        &self.identity
    }

    async fn events(&self, checkpoint: Option<&Checkpoint>) -> Result<EventStream, LedgerError> {
        self.client.events(&self.oracle, checkpoint).await
    }

    async fn pending_requests(&self) -> Result<Vec<Request>, LedgerError> {
        let mut all = Vec::new();
        let mut bookmark = String::new();
        for _ in 0..MAX_PAGES {
            let page = parse_page(
                &self
                    .client
                    .evaluate(
                        &self.oracle,
                        oracle::LIST_REQUESTS,
                        &["PENDING", PAGE_SIZE, &bookmark],
                    )
                    .await?,
            )?;
            all.extend(page.items);
            if page.bookmark.is_empty() {
                break;
            }
            bookmark = page.bookmark;
        }
        Ok(all)
    }

    async fn request(&self, id: &str) -> Result<Request, LedgerError> {
        parse_request(
            &self
                .client
                .evaluate(&self.oracle, oracle::GET_REQUEST, &[id])
                .await?,
        )
    }

    async fn committee_round(&self, id: &str) -> Result<RequestWithReport, LedgerError> {
        parse_round(
            &self
                .client
                .evaluate(&self.oracle, oracle::GET_REQUEST, &[id])
                .await?,
        )
    }

    async fn catalog(&self) -> Result<Catalog, LedgerError> {
        parse_catalog(
            &self
                .client
                .evaluate(&self.planner, planner::GET_CATALOG, &[])
                .await?,
        )
    }

    async fn conditions(&self) -> Result<Conditions, LedgerError> {
        parse_conditions(
            &self
                .client
                .evaluate(&self.oracle, oracle::GET_CONDITIONS, &[])
                .await?,
        )
    }

    async fn standings(&self) -> Result<Vec<ReputationView>, LedgerError> {
        parse_standings(
            &self
                .client
                .evaluate(&self.oracle, oracle::GET_REPUTATIONS, &[])
                .await?,
        )
    }

    async fn submit_oracle(&self, function: &str, args: &[&str]) -> Result<Vec<u8>, SubmitError> {
        self.client.submit(&self.oracle, function, args).await
    }
}

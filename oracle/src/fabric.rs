//! [`OracleLedger`] over a peer's Fabric Gateway, with the `fabric-gateway` crate.
//!
//! The identity comes from a connection file (JSON, paths relative to the file):
//!
//! ```json
//! { "peerEndpoint": "localhost:7051",         // host:port of the gateway peer
//!   "hostOverride": "peer0.fleet.skillchain",  // TLS server name, when it differs from the host
//!   "tlsCaCertPath": "tls/ca.pem",             // absent: plaintext gRPC
//!   "mspId": "OracleMSP",
//!   "certPath": "msp/signcerts/cert.pem",
//!   "keyPath": "msp/keystore" }                 // a key file, or a keystore folder with one key
//! ```
//!
//! Error mapping for `SubmitPlan`: an endorsement the chaincode answered with an error response
//! ("chaincode response …") and any client-side mistake (invalid argument, permission) are
//! refusals; unreachable or overloaded peers and orderers (unavailable, deadline exceeded,
//! resource exhausted, aborted without a chaincode response) and commit-status failures are
//! transient; a transaction invalidated with `MVCC_READ_CONFLICT` or `PHANTOM_READ_CONFLICT` is a
//! conflict; any other validation code is a refusal.

use crate::checkpoint::Checkpoint;
use crate::ledger::{
    parse_catalog, parse_page, parse_request, parse_standings, EventStream, LedgerError,
    LedgerEvent, OracleLedger, Standing, SubmitError, MAX_PAGES, PAGE_SIZE,
};
use async_trait::async_trait;
use fabric_gateway::pb::protos::TxValidationCode;
use fabric_gateway::{EcdsaP256Signer, Gateway, GatewayError, Identity, TransactionError};
use serde::Deserialize;
use skillchain_chaincode::oracle::Request;
use skillchain_plan::Catalog;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tokio_stream::StreamExt;
use tonic_012::transport::{Certificate, Channel, ClientTlsConfig};
use tonic_012::Code;

/// The connection file of one identity.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ConnectionFile {
    pub peer_endpoint: String,
    #[serde(default)]
    pub host_override: Option<String>,
    #[serde(default)]
    pub tls_ca_cert_path: Option<PathBuf>,
    pub msp_id: String,
    pub cert_path: PathBuf,
    pub key_path: PathBuf,
}

impl ConnectionFile {
    /// Reads the file; relative paths in it become relative to its folder.
    pub fn load(path: &Path) -> Result<ConnectionFile, LedgerError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            LedgerError(format!(
                "config field `connection_file`: cannot read {}: {e}",
                path.display()
            ))
        })?;
        let mut file: ConnectionFile = serde_json::from_str(&text).map_err(|e| {
            LedgerError(format!(
                "config field `connection_file`: {} is not a connection file: {e}",
                path.display()
            ))
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        let at = |p: &Path| {
            if p.is_relative() {
                base.join(p)
            } else {
                p.to_path_buf()
            }
        };
        file.cert_path = at(&file.cert_path);
        file.key_path = at(&file.key_path);
        file.tls_ca_cert_path = file.tls_ca_cert_path.as_deref().map(at);
        Ok(file)
    }
}

/// One oracle identity's gateway connection to channel `channel`.
pub struct FabricLedger {
    gateway: Arc<Gateway>,
    channel: String,
    oracle: String,
    planner: String,
}

fn ledger_error(context: &str) -> impl Fn(GatewayError) -> LedgerError + '_ {
    move |e| LedgerError(format!("{context}: {e}"))
}

impl FabricLedger {
    pub async fn connect(
        connection: &ConnectionFile,
        channel: &str,
        oracle: &str,
        planner: &str,
    ) -> Result<FabricLedger, LedgerError> {
        let identity = Identity::from_cert_file(&connection.msp_id, &connection.cert_path)
            .map_err(ledger_error("identity"))?;
        let signer = if connection.key_path.is_dir() {
            EcdsaP256Signer::from_keystore_dir(&connection.key_path)
        } else {
            EcdsaP256Signer::from_file(&connection.key_path)
        }
        .map_err(ledger_error("identity key"))?;
        let scheme = if connection.tls_ca_cert_path.is_some() {
            "https"
        } else {
            "http"
        };
        let mut endpoint = Channel::from_shared(format!("{scheme}://{}", connection.peer_endpoint))
            .map_err(|e| LedgerError(format!("peerEndpoint {}: {e}", connection.peer_endpoint)))?;
        if let Some(ca) = &connection.tls_ca_cert_path {
            let pem = std::fs::read(ca)
                .map_err(|e| LedgerError(format!("TLS CA {}: {e}", ca.display())))?;
            let mut tls = ClientTlsConfig::new().ca_certificate(Certificate::from_pem(pem));
            if let Some(host) = &connection.host_override {
                tls = tls.domain_name(host.clone());
            }
            endpoint = endpoint
                .tls_config(tls)
                .map_err(|e| LedgerError(format!("TLS configuration: {e}")))?;
        }
        let grpc = endpoint.connect().await.map_err(|e| {
            LedgerError(format!(
                "cannot connect to peer {}: {e}",
                connection.peer_endpoint
            ))
        })?;
        let gateway =
            Gateway::connect(identity, Arc::new(signer), grpc).map_err(ledger_error("gateway"))?;
        Ok(FabricLedger {
            gateway: Arc::new(gateway),
            channel: channel.into(),
            oracle: oracle.into(),
            planner: planner.into(),
        })
    }

    async fn evaluate(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, LedgerError> {
        self.gateway
            .get_network(&self.channel)
            .get_contract(chaincode)
            .evaluate_transaction(function, args)
            .await
            .map_err(|e| LedgerError(format!("{chaincode}.{function}: {e}")))
    }
}

/// Whether a gateway error carries the chaincode's own error response.
fn is_chaincode_response(error: &TransactionError) -> bool {
    error.status.message().contains("chaincode response")
        || error
            .details
            .iter()
            .any(|d| d.message.contains("chaincode response"))
}

/// Sorts a `SubmitPlan` failure into refusal, conflict or transient error (module docs).
pub fn classify(error: GatewayError) -> SubmitError {
    let text = error.to_string();
    match &error {
        GatewayError::Endorse(e) if is_chaincode_response(e) => SubmitError::Refused(text),
        GatewayError::Endorse(e) | GatewayError::Submit(e) => match e.status.code() {
            Code::Unavailable
            | Code::DeadlineExceeded
            | Code::ResourceExhausted
            | Code::Aborted
            | Code::Internal
            | Code::Unknown
            | Code::Cancelled => SubmitError::Transient(text),
            _ => SubmitError::Refused(text),
        },
        GatewayError::CommitStatus(_) | GatewayError::Connection(_) => SubmitError::Transient(text),
        GatewayError::Commit {
            code: TxValidationCode::MvccReadConflict | TxValidationCode::PhantomReadConflict,
            ..
        } => SubmitError::Conflict(text),
        _ => SubmitError::Refused(text),
    }
}

#[async_trait]
impl OracleLedger for FabricLedger {
    async fn events(&self, checkpoint: Option<&Checkpoint>) -> Result<EventStream, LedgerError> {
        let mut builder = self
            .gateway
            .get_network(&self.channel)
            .new_chaincode_events_request(&self.oracle);
        if let Some(cp) = checkpoint {
            builder = builder
                .with_start_block(cp.block)
                .with_after_transaction_id(cp.tx_id.clone());
        }
        let stream = builder
            .build()
            .events()
            .await
            .map_err(ledger_error("chaincode events"))?;
        Ok(Box::pin(stream.map(|e| LedgerEvent {
            block: e.block_number,
            tx_id: e.transaction_id,
            name: e.event_name,
            payload: e.payload,
        })))
    }

    async fn pending_requests(&self) -> Result<Vec<Request>, LedgerError> {
        let mut all = Vec::new();
        let mut bookmark = String::new();
        for _ in 0..MAX_PAGES {
            let page = parse_page(
                &self
                    .evaluate(
                        &self.oracle,
                        "ListRequests",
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
        parse_request(&self.evaluate(&self.oracle, "GetRequest", &[id]).await?)
    }

    async fn catalog(&self) -> Result<Catalog, LedgerError> {
        parse_catalog(&self.evaluate(&self.planner, "GetCatalog", &[]).await?)
    }

    async fn standings(&self) -> Result<Vec<Standing>, LedgerError> {
        parse_standings(&self.evaluate(&self.oracle, "GetReputations", &[]).await?)
    }

    async fn submit_plan(
        &self,
        request_id: &str,
        report_json: &str,
    ) -> Result<Vec<u8>, SubmitError> {
        self.gateway
            .get_network(&self.channel)
            .get_contract(&self.oracle)
            .submit_transaction("SubmitPlan", &[request_id, report_json])
            .await
            .map_err(classify)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fabric_gateway::pb::gateway::ErrorDetail;

    fn endorse(code: Code, detail: &str) -> GatewayError {
        GatewayError::Endorse(Box::new(TransactionError {
            transaction_id: "tx".into(),
            status: tonic_012::Status::new(code, "failed to endorse transaction"),
            details: vec![ErrorDetail {
                address: "peer0.fleet:7051".into(),
                msp_id: "FleetMSP".into(),
                message: detail.into(),
            }],
        }))
    }

    #[test]
    fn gateway_errors_are_sorted_into_refusals_conflicts_and_transient_errors() {
        let refused = endorse(
            Code::Aborted,
            "chaincode response 500, SubmitPlan: request r1 is already PLANNED (tx t9)",
        );
        assert!(
            matches!(classify(refused), SubmitError::Refused(m) if m.contains("already PLANNED"))
        );
        assert!(matches!(
            classify(endorse(Code::Unavailable, "no peers")),
            SubmitError::Transient(_)
        ));
        assert!(matches!(
            classify(endorse(Code::PermissionDenied, "access denied")),
            SubmitError::Refused(_)
        ));
        let mvcc = GatewayError::Commit {
            transaction_id: "tx".into(),
            code: TxValidationCode::MvccReadConflict,
        };
        assert!(matches!(classify(mvcc), SubmitError::Conflict(_)));
        let invalid = GatewayError::Commit {
            transaction_id: "tx".into(),
            code: TxValidationCode::EndorsementPolicyFailure,
        };
        assert!(matches!(classify(invalid), SubmitError::Refused(_)));
        assert!(matches!(
            classify(GatewayError::Connection("reset".into())),
            SubmitError::Transient(_)
        ));
    }

    #[test]
    fn connection_file_paths_are_relative_to_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("oracle1.json");
        std::fs::write(&path, r#"{"peerEndpoint":"localhost:7051","hostOverride":"peer0.fleet","tlsCaCertPath":"tls/ca.pem","mspId":"OracleMSP","certPath":"msp/cert.pem","keyPath":"/abs/key"}"#).unwrap();
        let file = ConnectionFile::load(&path).unwrap();
        assert_eq!(file.cert_path, dir.path().join("msp/cert.pem"));
        assert_eq!(file.tls_ca_cert_path, Some(dir.path().join("tls/ca.pem")));
        assert_eq!(file.key_path, PathBuf::from("/abs/key"));
        std::fs::write(&path, "{}").unwrap();
        let e = ConnectionFile::load(&path).unwrap_err().to_string();
        assert!(
            e.contains("`connection_file`") && e.contains("peerEndpoint"),
            "{e}"
        );
    }
}

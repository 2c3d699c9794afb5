//! The connection file of one identity (JSON, documented in the crate's README): which gateway
//! peer to talk to, how to trust its TLS certificate, and the identity's MSP ID, certificate and
//! private key.

use crate::error::{CallError, ErrorKind, Stage};
use fabric_gateway::{EcdsaP256Signer, Gateway, GatewayError, Identity};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tonic_012::transport::{Certificate, Channel, ClientTlsConfig};

/// How long a connection to the peer may take to open.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);
/// An HTTP/2 ping a minute, also on an idle connection: as often as a Fabric peer allows
/// (`peer.keepalive.minInterval`, 60 s; it closes a connection that pings more often). A peer
/// that vanished without a word (a cut link drops packets, nothing resets the connection) is
/// then noticed within a minute and a bit, and the streams on the connection end, so that their
/// followers reconnect instead of waiting forever.
const KEEPALIVE_INTERVAL: Duration = Duration::from_secs(60);
const KEEPALIVE_TIMEOUT: Duration = Duration::from_secs(20);
/// Deadlines of each Gateway call (Fabric's Gateway SDKs leave them to the client; without one
/// a call on a dead connection never returns). Generous: a loaded 2-core machine endorses in
/// well under a second, a SmartBFT orderer commits in a few.
const EVALUATE_TIMEOUT: Duration = Duration::from_secs(30);
const ENDORSE_TIMEOUT: Duration = Duration::from_secs(30);
const SUBMIT_TIMEOUT: Duration = Duration::from_secs(30);
const COMMIT_STATUS_TIMEOUT: Duration = Duration::from_secs(120);

/// The connection file of one identity; relative paths are resolved against the file's folder
/// by [`ConnectionFile::load`].
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ConnectionFile {
    /// `host:port` of the gateway peer.
    pub peer_endpoint: String,
    /// TLS server name to expect, when it differs from the endpoint's host.
    #[serde(default)]
    pub host_override: Option<String>,
    /// PEM of the CA that signed the peer's TLS certificate; absent: plaintext gRPC.
    #[serde(default)]
    pub tls_ca_cert_path: Option<PathBuf>,
    pub msp_id: String,
    /// The identity's enrollment certificate (PEM).
    pub cert_path: PathBuf,
    /// Its private key: a PEM file, or a keystore folder holding exactly one key.
    pub key_path: PathBuf,
}

fn gateway_error(context: &str) -> impl Fn(GatewayError) -> CallError + '_ {
    move |e| CallError::setup(context, format!("{context}: {e}"))
}

impl ConnectionFile {
    /// Reads the file; relative paths in it become relative to its folder.
    pub fn load(path: &Path) -> Result<ConnectionFile, CallError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            CallError::setup(
                "connection file",
                format!("cannot read {}: {e}", path.display()),
            )
        })?;
        let mut file: ConnectionFile = serde_json::from_str(&text).map_err(|e| {
            CallError::setup(
                "connection file",
                format!("{} is not a connection file: {e}", path.display()),
            )
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        // `join` keeps an absolute path as it is.
        let at = |p: &Path| base.join(p);
        file.cert_path = at(&file.cert_path);
        file.key_path = at(&file.key_path);
        file.tls_ca_cert_path = file.tls_ca_cert_path.as_deref().map(at);
        Ok(file)
    }

    /// The identity's certificate (PEM bytes).
    pub fn certificate(&self) -> Result<Vec<u8>, CallError> {
        std::fs::read(&self.cert_path).map_err(|e| {
            CallError::setup(
                "certificate",
                format!("certificate {}: {e}", self.cert_path.display()),
            )
        })
    }

    /// The identity's signing key.
    pub fn signer(&self) -> Result<EcdsaP256Signer, CallError> {
        if self.key_path.is_dir() {
            EcdsaP256Signer::from_keystore_dir(&self.key_path)
        } else {
            EcdsaP256Signer::from_file(&self.key_path)
        }
        .map_err(gateway_error("identity key"))
    }

    /// A gRPC channel to the peer, over TLS when the file names a TLS CA.
    pub async fn channel(&self) -> Result<Channel, CallError> {
        let scheme = if self.tls_ca_cert_path.is_some() {
            "https"
        } else {
            "http"
        };
        let mut endpoint = Channel::from_shared(format!("{scheme}://{}", self.peer_endpoint))
            .map_err(|e| {
                CallError::setup(
                    "peerEndpoint",
                    format!("peerEndpoint {}: {e}", self.peer_endpoint),
                )
            })?
            .connect_timeout(CONNECT_TIMEOUT)
            .http2_keep_alive_interval(KEEPALIVE_INTERVAL)
            .keep_alive_timeout(KEEPALIVE_TIMEOUT)
            .keep_alive_while_idle(true);
        if let Some(ca) = &self.tls_ca_cert_path {
            let pem = std::fs::read(ca)
                .map_err(|e| CallError::setup("TLS CA", format!("TLS CA {}: {e}", ca.display())))?;
            let mut tls = ClientTlsConfig::new().ca_certificate(Certificate::from_pem(pem));
            if let Some(host) = &self.host_override {
                tls = tls.domain_name(host.clone());
            }
            endpoint = endpoint.tls_config(tls).map_err(|e| {
                CallError::setup("TLS configuration", format!("TLS configuration: {e}"))
            })?;
        }
        endpoint.connect().await.map_err(|e| {
            let peer = format!("peer {}", self.peer_endpoint);
            let text = format!("cannot connect to {peer}: {e}");
            CallError::new(Stage::Connect, ErrorKind::Transient, &peer, text)
        })
    }

    /// Connects a Gateway to the peer as this identity.
    pub async fn connect(&self) -> Result<Gateway, CallError> {
        let identity = Identity::from_cert_file(&self.msp_id, &self.cert_path)
            .map_err(gateway_error("identity"))?;
        let signer = self.signer()?;
        let grpc = self.channel().await?;
        Gateway::builder(identity, grpc)
            .with_sign(Arc::new(signer))
            .with_evaluate_timeout(EVALUATE_TIMEOUT)
            .with_endorse_timeout(ENDORSE_TIMEOUT)
            .with_submit_timeout(SUBMIT_TIMEOUT)
            .with_commit_status_timeout(COMMIT_STATUS_TIMEOUT)
            .connect()
            .map_err(gateway_error("gateway"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_relative_to_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("oracle1.json");
        std::fs::write(&path, r#"{"peerEndpoint":"localhost:7051","hostOverride":"peer0.fleet","tlsCaCertPath":"tls/ca.pem","mspId":"OracleMSP","certPath":"msp/cert.pem","keyPath":"/abs/key"}"#).unwrap();
        let file = ConnectionFile::load(&path).unwrap();
        assert_eq!(file.peer_endpoint, "localhost:7051");
        assert_eq!(file.host_override.as_deref(), Some("peer0.fleet"));
        assert_eq!(file.cert_path, dir.path().join("msp/cert.pem"));
        assert_eq!(file.tls_ca_cert_path, Some(dir.path().join("tls/ca.pem")));
        assert_eq!(file.key_path, PathBuf::from("/abs/key"));
        let e = file.certificate().unwrap_err().to_string();
        assert!(e.contains("msp/cert.pem"), "{e}");
    }

    #[test]
    fn a_bad_file_is_named_with_what_is_missing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("robot.json");
        std::fs::write(&path, "{}").unwrap();
        let e = ConnectionFile::load(&path).unwrap_err().to_string();
        assert!(
            e.contains("robot.json") && e.contains("peerEndpoint"),
            "{e}"
        );
        std::fs::write(
            &path,
            r#"{"peerEndpoint":"p:1","mspId":"M","certPath":"c","keyPath":"k","peer":"typo"}"#,
        )
        .unwrap();
        let e = ConnectionFile::load(&path).unwrap_err().to_string();
        assert!(e.contains("peer"), "{e}");
        let e = ConnectionFile::load(&dir.path().join("absent.json"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cannot read") && e.contains("absent.json"),
            "{e}"
        );
    }
}

//! Mutual TLS in front of a chaincode server.
//!
//! fabric-shim 0.1.1 serves plaintext gRPC only, so a chaincode server that a peer reaches over the
//! network puts this front on the address the peer dials (its CCaaS `connection.json` with
//! `tls_required` and `client_auth_required`): the front completes a TLS handshake that requires
//! a client certificate issued by the configured CA (the peer org's TLS CA), then relays the
//! connection's bytes both ways to the shim, which listens on an ephemeral port of 127.0.0.1.
//!
//! Invariants:
//! - Nothing reaches the shim before a handshake succeeded with a certificate the CA issued; a
//!   handshake that fails or takes longer than [`HANDSHAKE_TIMEOUT`] closes the connection.
//! - The shim's own listener is bound to loopback only ([`crate::fabric::nodelay_listener`] on
//!   `127.0.0.1:0`), so no second host reaches it without TLS.
//! - ALPN offers `h2` alone: gRPC-Go (the peer) refuses a TLS server that selects no protocol.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio_rustls::rustls::pki_types::{CertificateDer, PrivateKeyDer};
use tokio_rustls::rustls::server::WebPkiClientVerifier;
use tokio_rustls::rustls::{self, RootCertStore, ServerConfig};
use tokio_rustls::TlsAcceptor;

/// How long a connection may take to complete its handshake.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(10);

/// The PEM files of a chaincode server's TLS identity and of the CA its clients must come from
/// (Fabric's CCaaS variables `CHAINCODE_TLS_CERT`, `CHAINCODE_TLS_KEY`, `CHAINCODE_CLIENT_CA_CERT`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    pub cert: PathBuf,
    pub key: PathBuf,
    pub client_ca: PathBuf,
}

fn read(path: &Path, what: &str, variable: &str) -> Result<Vec<u8>, String> {
    std::fs::read(path)
        .map_err(|e| format!("{variable}={}: cannot read the {what}: {e}", path.display()))
}

fn certificates(
    path: &Path,
    what: &str,
    variable: &str,
) -> Result<Vec<CertificateDer<'static>>, String> {
    let pem = read(path, what, variable)?;
    let certs = rustls_pemfile::certs(&mut pem.as_slice())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("{variable}={}: not PEM certificates: {e}", path.display()))?;
    if certs.is_empty() {
        return Err(format!(
            "{variable}={}: no certificate in it (want PEM `BEGIN CERTIFICATE`)",
            path.display()
        ));
    }
    Ok(certs)
}

impl TlsFiles {
    /// The TLS acceptor these files make: the server's chain and key, and client certificates
    /// required and verified against the client CA. A bad file is named with its variable.
    pub fn acceptor(&self) -> Result<TlsAcceptor, String> {
        let chain = certificates(&self.cert, "server certificate", "CHAINCODE_TLS_CERT")?;
        let key_pem = read(&self.key, "server key", "CHAINCODE_TLS_KEY")?;
        let key: PrivateKeyDer<'static> = rustls_pemfile::private_key(&mut key_pem.as_slice())
            .map_err(|e| {
                format!(
                    "CHAINCODE_TLS_KEY={}: not a PEM key: {e}",
                    self.key.display()
                )
            })?
            .ok_or_else(|| {
                format!(
                    "CHAINCODE_TLS_KEY={}: no private key in it",
                    self.key.display()
                )
            })?;
        let mut roots = RootCertStore::empty();
        for ca in certificates(
            &self.client_ca,
            "client CA certificate",
            "CHAINCODE_CLIENT_CA_CERT",
        )? {
            roots.add(ca).map_err(|e| {
                format!(
                    "CHAINCODE_CLIENT_CA_CERT={}: not a usable CA certificate: {e}",
                    self.client_ca.display()
                )
            })?;
        }
        let provider = crypto_provider();
        let verifier =
            WebPkiClientVerifier::builder_with_provider(Arc::new(roots), provider.clone())
                .build()
                .map_err(|e| {
                    format!("CHAINCODE_CLIENT_CA_CERT={}: {e}", self.client_ca.display())
                })?;
        let mut config = ServerConfig::builder_with_provider(provider)
            .with_safe_default_protocol_versions()
            .map_err(|e| e.to_string())?
            .with_client_cert_verifier(verifier)
            .with_single_cert(chain, key)
            .map_err(|e| {
                format!(
                    "CHAINCODE_TLS_CERT={} and CHAINCODE_TLS_KEY={} do not make a TLS identity: {e}",
                    self.cert.display(),
                    self.key.display()
                )
            })?;
        config.alpn_protocols = vec![b"h2".to_vec()];
        Ok(TlsAcceptor::from(Arc::new(config)))
    }
}

/// The *ring* crypto provider. rustls 0.23.48 deprecates it for lacking post-quantum key exchange;
/// the peer's gRPC-Go offers none to a chaincode server either, and the alternative (aws-lc-rs)
/// would add a C toolchain build to every fresh machine.
#[allow(deprecated)]
pub fn crypto_provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

/// Accepts TLS connections on `listener` for as long as it runs (the server aborts it when it
/// stops), and relays each one that completes its handshake to `inner`. A refused handshake is
/// logged with the client's address.
pub async fn front(listener: TcpListener, acceptor: TlsAcceptor, inner: SocketAddr) {
    loop {
        let (client, from) = match listener.accept().await {
            Ok(accepted) => accepted,
            Err(e) => {
                eprintln!("TLS front: accept failed: {e}");
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            }
        };
        let acceptor = acceptor.clone();
        tokio::spawn(async move {
            if let Err(e) = relay(client, acceptor, inner).await {
                eprintln!("TLS front: connection from {from} closed: {e}");
            }
        });
    }
}

async fn relay(client: TcpStream, acceptor: TlsAcceptor, inner: SocketAddr) -> Result<(), String> {
    let mut tls = tokio::time::timeout(HANDSHAKE_TIMEOUT, acceptor.accept(client))
        .await
        .map_err(|_| format!("no TLS handshake within {} s", HANDSHAKE_TIMEOUT.as_secs()))?
        .map_err(|e| format!("TLS handshake refused: {e}"))?;
    let mut shim = TcpStream::connect(inner)
        .await
        .map_err(|e| format!("cannot reach the chaincode server on {inner}: {e}"))?;
    shim.set_nodelay(true).map_err(|e| e.to_string())?;
    match tokio::io::copy_bidirectional(&mut tls, &mut shim).await {
        Ok(_) => Ok(()),
        // The peer drops its stream without a TLS close_notify when it stops.
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => Ok(()),
        Err(e) => Err(e.to_string()),
    }
}

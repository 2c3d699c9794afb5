//! Mutual TLS in front of a chaincode server.
//!
//! fabric-shim 0.1.1 serves plaintext gRPC only, so a chaincode server that a peer reaches over the
//! network puts this front on the address the peer dials (its CCaaS `connection.json` with
//! `tls_required` and `client_auth_required`): the front completes a TLS handshake that requires
//! a client certificate issued by the configured CA (the peer org's TLS CA) and listed as one of
//! the org's own peers, then relays the connection's bytes both ways to the shim, which listens on
//! an ephemeral port of 127.0.0.1.
//!
//! Invariants:
//! - Nothing reaches the shim before a handshake succeeded with a certificate the CA issued; a
//!   handshake that fails or takes longer than [`HANDSHAKE_TIMEOUT`] closes the connection.
//! - Only the org's own peers get through: the client's certificate must also be, byte for byte,
//!   one of `CHAINCODE_CLIENT_CERTS` (`ListedPeersOnly`). The CA issues certificates to the
//!   org's members too (user1), and a member must not open shim sessions.
//! - The shim's own listener is bound to loopback only ([`crate::fabric::nodelay_listener`] on
//!   `127.0.0.1:0`), so no second host reaches it without TLS.
//! - ALPN offers `h2` alone: gRPC-Go (the peer) refuses a TLS server that selects no protocol.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio_rustls::rustls::client::danger::HandshakeSignatureValid;
use tokio_rustls::rustls::pki_types::{CertificateDer, PrivateKeyDer, UnixTime};
use tokio_rustls::rustls::server::danger::{ClientCertVerified, ClientCertVerifier};
use tokio_rustls::rustls::server::WebPkiClientVerifier;
use tokio_rustls::rustls::{
    self, DigitallySignedStruct, DistinguishedName, OtherError, RootCertStore, ServerConfig,
    SignatureScheme,
};
use tokio_rustls::TlsAcceptor;

/// How long a connection may take to complete its handshake.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(10);

/// The PEM files of a chaincode server's TLS identity, of the CA its clients must come from
/// (Fabric's CCaaS variables `CHAINCODE_TLS_CERT`, `CHAINCODE_TLS_KEY`, `CHAINCODE_CLIENT_CA_CERT`),
/// and of the only client certificates it accepts (`CHAINCODE_CLIENT_CERTS`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    pub cert: PathBuf,
    pub key: PathBuf,
    pub client_ca: PathBuf,
    /// The TLS certificates of the org's own peers.
    pub client_certs: PathBuf,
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
            "{variable}={}: no {what} in it (want PEM `BEGIN CERTIFICATE`)",
            path.display()
        ));
    }
    Ok(certs)
}

/// A client verifier that accepts what `ca` accepts, and of that only the certificates in `peers`
/// (read from `CHAINCODE_CLIENT_CERTS=list`).
#[derive(Debug)]
struct ListedPeersOnly {
    ca: Arc<dyn ClientCertVerifier>,
    peers: Vec<CertificateDer<'static>>,
    list: PathBuf,
}

/// Why a client certificate the CA issued was refused, with what to fix.
#[derive(Debug)]
struct NotAListedPeer {
    subject: String,
    sha256: String,
    list: PathBuf,
}

impl std::fmt::Display for NotAListedPeer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "client certificate (subject {}, DER SHA-256 {}) is not one of CHAINCODE_CLIENT_CERTS={}: only the org's own peers may connect (a peer's own TLS certificate belongs in that file)",
            self.subject,
            self.sha256,
            self.list.display()
        )
    }
}

impl std::error::Error for NotAListedPeer {}

impl ClientCertVerifier for ListedPeersOnly {
    fn root_hint_subjects(&self) -> &[DistinguishedName] {
        self.ca.root_hint_subjects()
    }

    /// The CA's verdict first, so a stranger's certificate is refused for what is wrong with it.
    fn verify_client_cert(
        &self,
        end_entity: &CertificateDer<'_>,
        intermediates: &[CertificateDer<'_>],
        now: UnixTime,
    ) -> Result<ClientCertVerified, rustls::Error> {
        let verified = self.ca.verify_client_cert(end_entity, intermediates, now)?;
        let listed = self
            .peers
            .iter()
            .any(|peer| peer.as_ref() == end_entity.as_ref());
        if listed {
            return Ok(verified);
        }
        let subject = x509_parser::parse_x509_certificate(end_entity).map_or_else(
            |_| "unreadable".into(),
            |(_, cert)| cert.subject().to_string(),
        );
        let refusal = NotAListedPeer {
            subject,
            sha256: skillchain_api::sha256_hex(end_entity),
            list: self.list.clone(),
        };
        // Not `InvalidCertificate`: rustls shows a `CertificateError::Other` by its Debug form, and
        // this message goes to the log as it is.
        Err(rustls::Error::Other(OtherError(Arc::new(refusal))))
    }

    fn verify_tls12_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        self.ca.verify_tls12_signature(message, cert, dss)
    }

    fn verify_tls13_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        self.ca.verify_tls13_signature(message, cert, dss)
    }

    fn supported_verify_schemes(&self) -> Vec<SignatureScheme> {
        self.ca.supported_verify_schemes()
    }

    fn offer_client_auth(&self) -> bool {
        self.ca.offer_client_auth()
    }

    fn client_auth_mandatory(&self) -> bool {
        self.ca.client_auth_mandatory()
    }

    fn requires_raw_public_keys(&self) -> bool {
        self.ca.requires_raw_public_keys()
    }
}

impl TlsFiles {
    /// The TLS acceptor these files make: the server's chain and key, and client certificates
    /// required, verified against the client CA and accepted only if listed in the client
    /// certificates. A bad file is named with its variable.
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
        let peers = certificates(
            &self.client_certs,
            "peer TLS certificate",
            "CHAINCODE_CLIENT_CERTS",
        )?;
        let provider = crypto_provider();
        let ca = WebPkiClientVerifier::builder_with_provider(Arc::new(roots), provider.clone())
            .build()
            .map_err(|e| format!("CHAINCODE_CLIENT_CA_CERT={}: {e}", self.client_ca.display()))?;
        let verifier = Arc::new(ListedPeersOnly {
            ca,
            peers,
            list: self.client_certs.clone(),
        });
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

//! The chaincode server's mutual-TLS front (`src/tls.rs`): a peer whose certificate the configured
//! CA issued and `CHAINCODE_CLIENT_CERTS` lists gets through to the server behind it, over h2; a
//! client with no certificate, with one of another CA, or with one of the same CA that is not
//! listed (a member's, like user1's) completes no handshake and not one byte of it reaches the
//! server.

use skillchain_chaincode::fabric::nodelay_listener;
use skillchain_chaincode::tls::{front, TlsFiles};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio_rustls::rustls::pki_types::ServerName;
use tokio_rustls::rustls::{self, ClientConfig, RootCertStore};
use tokio_rustls::TlsConnector;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/tls")
        .join(name)
}

fn pem_certs(name: &str) -> Vec<rustls::pki_types::CertificateDer<'static>> {
    let pem = std::fs::read(fixture(name)).unwrap();
    rustls_pemfile::certs(&mut pem.as_slice())
        .collect::<Result<_, _>>()
        .unwrap()
}

/// An inner server that echoes what it reads and counts the bytes that reached it.
async fn echo_server() -> (SocketAddr, Arc<AtomicUsize>) {
    let listener = nodelay_listener("127.0.0.1:0").unwrap();
    let at = listener.local_addr().unwrap();
    let received = Arc::new(AtomicUsize::new(0));
    let counter = received.clone();
    tokio::spawn(async move {
        loop {
            let (mut conn, _) = listener.accept().await.unwrap();
            let counter = counter.clone();
            tokio::spawn(async move {
                let mut buf = [0u8; 1024];
                while let Ok(n) = conn.read(&mut buf).await {
                    if n == 0 {
                        break;
                    }
                    counter.fetch_add(n, Ordering::SeqCst);
                    if conn.write_all(&buf[..n]).await.is_err() {
                        break;
                    }
                }
            });
        }
    });
    (at, received)
}

/// The org's files: `org-peers.pem` lists a second peer and then `peer-client.crt`.
fn org_files() -> TlsFiles {
    TlsFiles {
        cert: fixture("server.crt"),
        key: fixture("server.key"),
        client_ca: fixture("org-ca.crt"),
        client_certs: fixture("org-peers.pem"),
    }
}

async fn fronted() -> (SocketAddr, Arc<AtomicUsize>) {
    let (inner, received) = echo_server().await;
    let acceptor = org_files().acceptor().unwrap();
    let outer = nodelay_listener("127.0.0.1:0").unwrap();
    let at = outer.local_addr().unwrap();
    tokio::spawn(front(outer, acceptor, inner));
    (at, received)
}

fn connector(client: Option<(&str, &str)>) -> TlsConnector {
    let mut roots = RootCertStore::empty();
    for ca in pem_certs("org-ca.crt") {
        roots.add(ca).unwrap();
    }
    let provider = skillchain_chaincode::tls::crypto_provider();
    let builder = ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(roots);
    let mut config = match client {
        None => builder.with_no_client_auth(),
        Some((cert, key)) => {
            let key_pem = std::fs::read(fixture(key)).unwrap();
            let key = rustls_pemfile::private_key(&mut key_pem.as_slice())
                .unwrap()
                .unwrap();
            builder.with_client_auth_cert(pem_certs(cert), key).unwrap()
        }
    };
    config.alpn_protocols = vec![b"h2".to_vec()];
    TlsConnector::from(Arc::new(config))
}

/// Connects, sends `ping`, and returns what came back (an error if the front refused).
async fn ping(at: SocketAddr, client: Option<(&str, &str)>) -> Result<(Vec<u8>, Vec<u8>), String> {
    let tcp = TcpStream::connect(at).await.map_err(|e| e.to_string())?;
    let name = ServerName::try_from("localhost").unwrap();
    let mut tls = connector(client)
        .connect(name, tcp)
        .await
        .map_err(|e| e.to_string())?;
    let alpn = tls.get_ref().1.alpn_protocol().unwrap_or_default().to_vec();
    tls.write_all(b"ping").await.map_err(|e| e.to_string())?;
    let mut back = [0u8; 4];
    tls.read_exact(&mut back).await.map_err(|e| e.to_string())?;
    Ok((back.to_vec(), alpn))
}

/// The front let no byte through to the server.
fn assert_nothing_reached(received: &AtomicUsize) {
    assert_eq!(
        received.load(Ordering::SeqCst),
        0,
        "no byte reached the server"
    );
}

#[tokio::test]
async fn a_listed_peer_with_a_certificate_of_the_org_ca_reaches_the_server_over_h2() {
    let (at, received) = fronted().await;
    let (back, alpn) = ping(at, Some(("peer-client.crt", "peer-client.key")))
        .await
        .unwrap();
    assert_eq!(back, b"ping");
    assert_eq!(alpn, b"h2", "gRPC-Go needs the h2 protocol selected");
    assert_eq!(received.load(Ordering::SeqCst), 4);
}

#[tokio::test]
async fn a_client_without_a_certificate_or_with_a_strangers_gets_nothing_through() {
    let (at, received) = fronted().await;
    for client in [None, Some(("stranger-client.crt", "stranger-client.key"))] {
        let refused = ping(at, client).await;
        assert!(refused.is_err(), "{client:?} got through: {refused:?}");
    }
    assert_nothing_reached(&received);
}

#[tokio::test]
async fn a_member_of_the_org_that_is_not_a_listed_peer_gets_nothing_through() {
    let (at, received) = fronted().await;
    let refused = ping(at, Some(("member-client.crt", "member-client.key"))).await;
    assert!(refused.is_err(), "a member got through: {refused:?}");
    assert_nothing_reached(&received);
}

#[tokio::test]
async fn the_refusal_of_a_member_says_it_is_not_in_the_list_of_peers() {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let at = listener.local_addr().unwrap();
    let client = tokio::spawn(ping(at, Some(("member-client.crt", "member-client.key"))));
    let (tcp, _) = listener.accept().await.unwrap();
    let refusal = org_files()
        .acceptor()
        .unwrap()
        .accept(tcp)
        .await
        .err()
        .unwrap()
        .to_string();
    assert!(client.await.unwrap().is_err());
    let list = fixture("org-peers.pem");
    assert!(
        refusal.contains("subject CN=member-client")
            && refusal.contains(&format!(
                "is not one of CHAINCODE_CLIENT_CERTS={}",
                list.display()
            ))
            && refusal.contains("only the org's own peers may connect"),
        "{refusal}"
    );
}

#[tokio::test]
async fn a_plaintext_client_gets_nothing_through() {
    let (at, received) = fronted().await;
    let mut tcp = TcpStream::connect(at).await.unwrap();
    // An HTTP/2 preface in the clear, as a plaintext gRPC client would send it.
    tcp.write_all(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n")
        .await
        .unwrap();
    let mut buf = [0u8; 64];
    let _ = tokio::time::timeout(std::time::Duration::from_secs(5), tcp.read(&mut buf)).await;
    assert_nothing_reached(&received);
}

#[test]
fn a_bad_file_is_named_with_its_variable() {
    // Why the files `cert`, `key` and `ca` make no acceptor.
    let refusal = |cert: &str, key: &str, ca: &str| {
        let files = TlsFiles {
            cert: fixture(cert),
            key: fixture(key),
            client_ca: fixture(ca),
            client_certs: fixture("org-peers.pem"),
        };
        files.acceptor().err().unwrap()
    };
    let missing = refusal("server.crt", "server.key", "no-such-ca.crt");
    assert!(
        missing.starts_with("CHAINCODE_CLIENT_CA_CERT="),
        "{missing}"
    );
    let not_a_key = refusal("server.crt", "server.crt", "org-ca.crt");
    assert!(not_a_key.contains("CHAINCODE_TLS_KEY"), "{not_a_key}");
    let mismatched = refusal("server.crt", "peer-client.key", "org-ca.crt");
    assert!(
        mismatched.contains("do not make a TLS identity"),
        "{mismatched}"
    );
}

#[test]
fn a_missing_or_empty_list_of_peers_is_named_with_its_variable() {
    let with_peers = |client_certs: PathBuf| TlsFiles {
        client_certs,
        ..org_files()
    };
    let missing = with_peers(fixture("no-such-peers.pem"))
        .acceptor()
        .err()
        .unwrap();
    assert!(
        missing.starts_with(&format!(
            "CHAINCODE_CLIENT_CERTS={}: cannot read",
            fixture("no-such-peers.pem").display()
        )),
        "{missing}"
    );
    let empty =
        std::env::temp_dir().join(format!("skillchain-empty-peers-{}.pem", std::process::id()));
    std::fs::write(&empty, b"").unwrap();
    let refused = with_peers(empty.clone()).acceptor().err();
    std::fs::remove_file(&empty).unwrap();
    let refused = refused.unwrap();
    assert!(
        refused.starts_with(&format!(
            "CHAINCODE_CLIENT_CERTS={}: no peer TLS certificate in it",
            empty.display()
        )),
        "{refused}"
    );
}

//! The chaincode-as-a-service server: a [`Contract`] served to a Fabric peer, configured from the
//! environment Fabric's external builder sets.

use super::stub::StubTx;
use crate::contract::Contract;
use crate::tls::TlsFiles;
use async_trait::async_trait;
use fabric_shim::{Chaincode, ChaincodeStub, Response};
use skillchain_api::time::DEFAULT_CLOCK_TOLERANCE;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tokio::net::{TcpListener, TcpSocket};

/// A [`Contract`] served to a Fabric peer.
pub struct FabricChaincode<C> {
    contract: C,
    clock_tolerance: Duration,
}

impl<C: Contract> FabricChaincode<C> {
    pub fn new(contract: C, clock_tolerance: Duration) -> Self {
        FabricChaincode {
            contract,
            clock_tolerance,
        }
    }
}

#[async_trait]
impl<C: Contract + 'static> Chaincode for FabricChaincode<C> {
    /// Runs the transaction and logs one line of where its time went (see [`CallTimings`](super::stub::CallTimings)).
    async fn invoke(&self, stub: ChaincodeStub) -> Response {
        let started = Instant::now();
        let ledger = StubTx::new(&stub, self.clock_tolerance);
        let result = self.contract.invoke(&ledger, stub.get_args()).await;
        let function = stub
            .get_args()
            .first()
            // Whatever the caller sent: escaped and cut short, so it cannot forge log lines.
            .map(|f| {
                String::from_utf8_lossy(f)
                    .escape_debug()
                    .take(64)
                    .collect::<String>()
            })
            .unwrap_or_default();
        let outcome = if result.is_ok() { "ok" } else { "refused" };
        eprintln!(
            "{}",
            ledger
                .timings()
                .line(stub.get_tx_id(), &function, outcome, started.elapsed())
        );
        match result {
            Ok(payload) => Response::success(payload),
            Err(message) => Response::error(message),
        }
    }
}

/// The CCaaS settings Fabric's external builder hands a chaincode server.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServerConfig {
    pub chaincode_id: String,
    pub address: String,
    /// How far a proposal's stamp may be from this host's clock.
    pub clock_tolerance: Duration,
    /// Mutual TLS on `address` ([`crate::tls`]); `None` serves plaintext, on loopback only.
    pub tls: Option<TlsFiles>,
}

/// Whether `address` (`host:port`) listens only on this host.
fn is_loopback(address: &str) -> bool {
    let host = address.rsplit_once(':').map_or(address, |(host, _)| host);
    let host = host.trim_start_matches('[').trim_end_matches(']');
    host.eq_ignore_ascii_case("localhost")
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

impl ServerConfig {
    /// `CORE_CHAINCODE_ID_NAME` (the package id; `CHAINCODE_ID` is accepted too) and
    /// `CHAINCODE_SERVER_ADDRESS` (default `0.0.0.0:9999`). `CHAINCODE_TLS_DISABLED=false` (or
    /// `CORE_CHAINCODE_TLS_DISABLED`) serves mutual TLS with `CHAINCODE_TLS_CERT`,
    /// `CHAINCODE_TLS_KEY`, `CHAINCODE_CLIENT_CA_CERT` and `CHAINCODE_CLIENT_CERTS` (PEM files; all
    /// four required: TLS without client authentication would let anyone who reaches the port
    /// pose as a peer, and without the list of the org's own peers any member of the org could);
    /// without TLS the address must be a loopback one. `SKILLCHAIN_CLOCK_TOLERANCE_SECONDS`
    /// (default 30) bounds how far a proposal's stamp may be from this host's clock.
    pub fn from_env(get: impl Fn(&str) -> Option<String>) -> Result<ServerConfig, String> {
        let chaincode_id = get("CORE_CHAINCODE_ID_NAME")
            .or_else(|| get("CHAINCODE_ID"))
            .filter(|v| !v.is_empty())
            .ok_or("set CORE_CHAINCODE_ID_NAME to the chaincode package id that `peer lifecycle chaincode install` printed (name_version:hash)")?;
        let address = get("CHAINCODE_SERVER_ADDRESS")
            .filter(|v| !v.is_empty())
            .unwrap_or_else(|| "0.0.0.0:9999".into());
        let tls_on = ["CHAINCODE_TLS_DISABLED", "CORE_CHAINCODE_TLS_DISABLED"]
            .iter()
            .filter_map(|k| get(k))
            .any(|v| v.trim().eq_ignore_ascii_case("false"));
        let tls = if tls_on {
            let file = |key: &str| {
                get(key).filter(|v| !v.is_empty()).map(PathBuf::from).ok_or_else(|| {
                    format!("CHAINCODE_TLS_DISABLED=false needs {key}: set CHAINCODE_TLS_CERT and CHAINCODE_TLS_KEY to the server's PEM certificate and key, and CHAINCODE_CLIENT_CA_CERT to the CA that issued the peer's client certificate (connection.json's client_cert), and CHAINCODE_CLIENT_CERTS to the TLS certificates of the org's own peers, the only clients accepted")
                })
            };
            Some(TlsFiles {
                cert: file("CHAINCODE_TLS_CERT")?,
                key: file("CHAINCODE_TLS_KEY")?,
                client_ca: file("CHAINCODE_CLIENT_CA_CERT")?,
                client_certs: file("CHAINCODE_CLIENT_CERTS")?,
            })
        } else if !is_loopback(&address) {
            return Err(format!("CHAINCODE_SERVER_ADDRESS={address} can be reached from other hosts, and TLS is off: serve mutual TLS (CHAINCODE_TLS_DISABLED=false with CHAINCODE_TLS_CERT, CHAINCODE_TLS_KEY, CHAINCODE_CLIENT_CA_CERT and CHAINCODE_CLIENT_CERTS) or listen on 127.0.0.1"));
        } else {
            None
        };
        let clock_tolerance = match get("SKILLCHAIN_CLOCK_TOLERANCE_SECONDS").filter(|v| !v.is_empty()) {
            None => DEFAULT_CLOCK_TOLERANCE,
            Some(v) => match v.trim().parse::<u64>() {
                Ok(s) if (1..=900).contains(&s) => Duration::from_secs(s),
                _ => return Err(format!("SKILLCHAIN_CLOCK_TOLERANCE_SECONDS={v:?}: give whole seconds from 1 to 900 (the peer's own window)")),
            },
        };
        Ok(ServerConfig {
            chaincode_id,
            address,
            clock_tolerance,
            tls,
        })
    }
}

/// How long a stopping server lets transactions in flight finish before it drops the peers'
/// streams (which the peers never close, so fabric-shim's own graceful shutdown never ends).
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(2);

/// A listener whose accepted connections have Nagle's algorithm off (Linux hands TCP_NODELAY on
/// to accepted sockets). fabric-shim 0.1.1 leaves it on, and every state call of a transaction
/// then waits ~40 ms for a delayed ACK.
pub fn nodelay_listener(address: &str) -> Result<TcpListener, String> {
    use std::net::ToSocketAddrs;
    let addr = address
        .to_socket_addrs()
        .map_err(|e| format!("CHAINCODE_SERVER_ADDRESS {address:?}: {e}"))?
        .next()
        .ok_or_else(|| format!("CHAINCODE_SERVER_ADDRESS {address:?} resolves to no address"))?;
    let socket = if addr.is_ipv4() {
        TcpSocket::new_v4()
    } else {
        TcpSocket::new_v6()
    }
    .map_err(|e| format!("socket for {addr}: {e}"))?;
    socket
        .set_reuseaddr(true)
        .and_then(|()| socket.set_nodelay(true))
        .map_err(|e| format!("socket options for {addr}: {e}"))?;
    socket
        .bind(addr)
        .map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    socket
        .listen(1024)
        .map_err(|e| format!("cannot listen on {addr}: {e}"))
}

/// Resolves on SIGTERM or ctrl-c.
async fn termination() {
    use tokio::signal::unix::{signal, SignalKind};
    match signal(SignalKind::terminate()) {
        Ok(mut term) => {
            tokio::select! {
                _ = term.recv() => {}
                _ = tokio::signal::ctrl_c() => {}
            }
        }
        Err(_) => {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

/// Stops the TLS front when the server returns, however it returns.
struct AbortOnDrop(tokio::task::JoinHandle<()>);

impl Drop for AbortOnDrop {
    fn drop(&mut self) {
        self.0.abort();
    }
}

/// Serves `contract` until SIGTERM or ctrl-c, configured from the environment; then it stops
/// accepting, gives transactions in flight [`SHUTDOWN_GRACE`], and returns.
pub async fn serve<C: Contract + 'static>(contract: C) -> Result<(), String> {
    let config = ServerConfig::from_env(|k| std::env::var(k).ok())?;
    let listener = nodelay_listener(&config.address)?;
    let (listener, front) = match &config.tls {
        None => (listener, None),
        Some(files) => {
            let acceptor = files.acceptor()?;
            let inner = nodelay_listener("127.0.0.1:0")?;
            let at = inner
                .local_addr()
                .map_err(|e| format!("the chaincode server's loopback listener: {e}"))?;
            let front = tokio::spawn(crate::tls::front(listener, acceptor, at));
            (inner, Some(AbortOnDrop(front)))
        }
    };
    eprintln!(
        "serving chaincode {} on {} ({})",
        config.chaincode_id,
        config.address,
        if front.is_some() {
            "mutual TLS"
        } else {
            "plaintext, loopback only"
        }
    );
    let server = fabric_shim::Server::new(config.chaincode_id, &config.address)
        .map_err(|e| e.to_string())?;
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let serving = server.serve_with_listener(
        FabricChaincode::new(contract, config.clock_tolerance),
        listener,
        async {
            let _ = stopped.await;
        },
    );
    tokio::pin!(serving);
    tokio::select! {
        result = &mut serving => return result.map_err(|e| e.to_string()),
        () = termination() => {}
    }
    eprintln!(
        "stopping: {} s for transactions in flight",
        SHUTDOWN_GRACE.as_secs()
    );
    let _ = stop.send(());
    match tokio::time::timeout(SHUTDOWN_GRACE, serving).await {
        Ok(result) => result.map_err(|e| e.to_string()),
        Err(_) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn accepted_connections_have_nagle_off() {
        let listener = nodelay_listener("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let _client = tokio::net::TcpStream::connect(addr).await.unwrap();
        let (accepted, _) = listener.accept().await.unwrap();
        assert!(accepted.nodelay().unwrap());
        let taken = nodelay_listener(&addr.to_string()).unwrap_err();
        assert!(taken.contains("cannot listen"), "{taken}");
        assert!(nodelay_listener("no-such-host.invalid:1")
            .unwrap_err()
            .contains("CHAINCODE_SERVER_ADDRESS"));
    }

    #[test]
    fn server_config_follows_fabric_ccaas_variables() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(key, _)| *key == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let config = ServerConfig::from_env(env(&[
            ("CORE_CHAINCODE_ID_NAME", "oracle_1:ab"),
            ("CHAINCODE_SERVER_ADDRESS", "127.0.0.1:7052"),
        ]))
        .unwrap();
        assert_eq!(
            config,
            ServerConfig {
                chaincode_id: "oracle_1:ab".into(),
                address: "127.0.0.1:7052".into(),
                clock_tolerance: DEFAULT_CLOCK_TOLERANCE,
                tls: None,
            }
        );
        let tls_files = [
            ("CHAINCODE_TLS_CERT", "/tls/server.crt"),
            ("CHAINCODE_TLS_KEY", "/tls/server.key"),
            ("CHAINCODE_CLIENT_CA_CERT", "/tls/ca.crt"),
            ("CHAINCODE_CLIENT_CERTS", "/tls/peers.pem"),
        ];
        let with_tls: &'static [(&str, &str)] = Box::leak(
            [("CHAINCODE_ID", "p:1"), ("CHAINCODE_TLS_DISABLED", "false")]
                .into_iter()
                .chain(tls_files)
                .collect::<Vec<_>>()
                .into_boxed_slice(),
        );
        let served = ServerConfig::from_env(env(with_tls)).unwrap();
        assert_eq!(served.address, "0.0.0.0:9999");
        assert_eq!(
            served.tls,
            Some(TlsFiles {
                cert: "/tls/server.crt".into(),
                key: "/tls/server.key".into(),
                client_ca: "/tls/ca.crt".into(),
                client_certs: "/tls/peers.pem".into(),
            })
        );
        // Every address but a loopback one needs TLS.
        let open = ServerConfig::from_env(env(&[("CHAINCODE_ID", "p:1")])).unwrap_err();
        assert!(
            open.contains("0.0.0.0:9999 can be reached from other hosts"),
            "{open}"
        );
        for local in ["127.0.0.1:7052", "localhost:7052", "[::1]:7052"] {
            let pairs: &'static [(&str, &str)] = Box::leak(Box::new([
                ("CHAINCODE_ID", "p:1"),
                ("CHAINCODE_SERVER_ADDRESS", local),
            ]));
            assert!(
                ServerConfig::from_env(env(pairs)).unwrap().tls.is_none(),
                "{local}"
            );
        }
        assert!(ServerConfig::from_env(env(&[]))
            .unwrap_err()
            .contains("CORE_CHAINCODE_ID_NAME"));
        let tolerance = ServerConfig::from_env(env(&[
            ("CORE_CHAINCODE_ID_NAME", "x:1"),
            ("CHAINCODE_SERVER_ADDRESS", "127.0.0.1:7052"),
            ("SKILLCHAIN_CLOCK_TOLERANCE_SECONDS", "5"),
        ]));
        assert_eq!(tolerance.unwrap().clock_tolerance, Duration::from_secs(5));
        let bad = ServerConfig::from_env(env(&[
            ("CORE_CHAINCODE_ID_NAME", "x:1"),
            ("CHAINCODE_SERVER_ADDRESS", "127.0.0.1:7052"),
            ("SKILLCHAIN_CLOCK_TOLERANCE_SECONDS", "0"),
        ]));
        assert!(bad.unwrap_err().contains("1 to 900"));
        // TLS without client authentication, or without the list of the org's own peers, is
        // refused, naming what to set.
        let no_ca = ServerConfig::from_env(env(&[
            ("CORE_CHAINCODE_ID_NAME", "x:1"),
            ("CHAINCODE_TLS_DISABLED", "false"),
            ("CHAINCODE_TLS_CERT", "/tls/server.crt"),
            ("CHAINCODE_TLS_KEY", "/tls/server.key"),
            ("CHAINCODE_CLIENT_CERTS", "/tls/peers.pem"),
        ]));
        assert!(no_ca
            .unwrap_err()
            .contains("needs CHAINCODE_CLIENT_CA_CERT"));
        let no_peers = ServerConfig::from_env(env(&[
            ("CORE_CHAINCODE_ID_NAME", "x:1"),
            ("CHAINCODE_TLS_DISABLED", "false"),
            ("CHAINCODE_TLS_CERT", "/tls/server.crt"),
            ("CHAINCODE_TLS_KEY", "/tls/server.key"),
            ("CHAINCODE_CLIENT_CA_CERT", "/tls/ca.crt"),
        ]))
        .unwrap_err();
        assert!(
            no_peers.contains("needs CHAINCODE_CLIENT_CERTS")
                && no_peers.contains("TLS certificates of the org's own peers"),
            "{no_peers}"
        );
    }
}

//! The thin adapter from [`Ledger`] to `fabric-shim`'s stub, and the chaincode-as-a-service
//! server around a [`Contract`].

use crate::contract::Contract;
use crate::ledger::{composite_key, ChaincodeReply, KeyChange, Ledger, LedgerError, Page};
use crate::tls::TlsFiles;
use async_trait::async_trait;
use fabric_shim::protos::prost::Message;
use fabric_shim::protos::{common, peer};
use fabric_shim::{Chaincode, ChaincodeStub, Response};
use skillchain_api::identity::{caller_from_certificate, Caller};
use skillchain_api::time::{Timestamp, DEFAULT_CLOCK_TOLERANCE};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use tokio::net::{TcpListener, TcpSocket};

/// Fabric's largest Unicode scalar, which closes a partial composite key range.
const MAX_UNICODE_RUNE: char = '\u{10FFFF}';

fn ledger_error(e: fabric_shim::Error) -> LedgerError {
    LedgerError(e.to_string())
}

/// One transaction's stub, seen as a [`Ledger`], timing the calls it makes to the peer.
pub struct StubLedger<'a> {
    stub: &'a ChaincodeStub,
    timings: Mutex<CallTimings>,
    peer_clock: Timestamp,
    clock_tolerance: Duration,
}

/// Where a transaction's time went outside the contract's own code: the peer's state calls and
/// the calls to other chaincodes (which include the callee's whole execution).
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct CallTimings {
    pub state_calls: u32,
    pub state_time: Duration,
    pub chaincode_calls: u32,
    pub chaincode_time: Duration,
}

impl CallTimings {
    /// The log line of one transaction that took `total`, `outcome` being "ok" or "refused".
    pub fn line(&self, tx_id: &str, function: &str, outcome: &str, total: Duration) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1000.0;
        let contract = total.saturating_sub(self.state_time + self.chaincode_time);
        format!(
            "tx {} {function} {outcome}: total {:.2} ms, contract {:.2} ms, state {:.2} ms ({} calls), chaincode {:.2} ms ({} calls)",
            tx_id.get(..8).unwrap_or(tx_id),
            ms(total),
            ms(contract),
            ms(self.state_time),
            self.state_calls,
            ms(self.chaincode_time),
            self.chaincode_calls
        )
    }
}

impl<'a> StubLedger<'a> {
    /// The stub of a transaction that starts now, whose stamp may be `clock_tolerance` off this
    /// host's clock (the chaincode server runs beside its peer, on its org's clock).
    pub fn new(stub: &'a ChaincodeStub, clock_tolerance: Duration) -> Self {
        StubLedger {
            stub,
            timings: Mutex::new(CallTimings::default()),
            peer_clock: Timestamp::from_system_time(std::time::SystemTime::now()),
            clock_tolerance,
        }
    }

    pub fn timings(&self) -> CallTimings {
        *self.timings.lock().unwrap()
    }

    /// Runs one call to the peer, counting its time as a state call or a chaincode call.
    async fn timed<T>(
        &self,
        chaincode_call: bool,
        call: impl std::future::Future<Output = T>,
    ) -> T {
        let started = Instant::now();
        let result = call.await;
        let took = started.elapsed();
        let mut t = self.timings.lock().unwrap();
        if chaincode_call {
            t.chaincode_calls += 1;
            t.chaincode_time += took;
        } else {
            t.state_calls += 1;
            t.state_time += took;
        }
        result
    }
}

fn range_of(object_type: &str, attributes: &[&str]) -> (String, String) {
    let start = composite_key(object_type, attributes);
    let end = format!("{start}{MAX_UNICODE_RUNE}");
    (start, end)
}

fn timestamp(t: &fabric_shim::protos::prost_types::Timestamp) -> Timestamp {
    Timestamp::new(t.seconds, t.nanos.max(0) as u32)
}

#[async_trait]
impl Ledger for StubLedger<'_> {
    async fn get_state(&self, key: &str) -> Result<Option<Vec<u8>>, LedgerError> {
        // Fabric answers an empty value for a missing key.
        let value = self
            .timed(false, self.stub.get_state(key))
            .await
            .map_err(ledger_error)?;
        Ok((!value.is_empty()).then_some(value))
    }

    async fn put_state(&self, key: &str, value: Vec<u8>) -> Result<(), LedgerError> {
        self.timed(false, self.stub.put_state(key, value))
            .await
            .map_err(ledger_error)
    }

    async fn delete_state(&self, key: &str) -> Result<(), LedgerError> {
        self.timed(false, self.stub.del_state(key))
            .await
            .map_err(ledger_error)
    }

    async fn get_by_partial_key(
        &self,
        object_type: &str,
        attributes: &[&str],
    ) -> Result<Vec<(String, Vec<u8>)>, LedgerError> {
        let (start, end) = range_of(object_type, attributes);
        let entries = self
            .timed(false, async {
                let iterator = self.stub.get_state_by_range(&start, &end).await?;
                iterator.collect_remaining().await
            })
            .await
            .map_err(ledger_error)?;
        Ok(entries.into_iter().map(|kv| (kv.key, kv.value)).collect())
    }

    async fn get_by_partial_key_page(
        &self,
        object_type: &str,
        attributes: &[&str],
        page_size: u32,
        bookmark: &str,
    ) -> Result<Page, LedgerError> {
        let (start, end) = range_of(object_type, attributes);
        let size = i32::try_from(page_size)
            .map_err(|_| LedgerError(format!("page size {page_size} is too large")))?;
        let (entries, metadata) = self
            .timed(false, async {
                let (iterator, metadata) = self
                    .stub
                    .get_state_by_range_with_pagination(&start, &end, size, bookmark)
                    .await?;
                Ok::<_, fabric_shim::Error>((iterator.collect_remaining().await?, metadata))
            })
            .await
            .map_err(ledger_error)?;
        Ok(Page {
            entries: entries.into_iter().map(|kv| (kv.key, kv.value)).collect(),
            bookmark: metadata.bookmark,
        })
    }

    async fn history(&self, key: &str) -> Result<Vec<KeyChange>, LedgerError> {
        let mut changes = self
            .timed(false, async {
                let mut iterator = self.stub.get_history_for_key(key).await?;
                let mut changes = Vec::new();
                while let Some(m) = iterator.next().await? {
                    changes.push(KeyChange {
                        tx_id: m.tx_id,
                        timestamp: m.timestamp.as_ref().map(timestamp),
                        value: (!m.is_delete).then_some(m.value),
                    });
                }
                iterator.close().await?;
                Ok::<_, fabric_shim::Error>(changes)
            })
            .await
            .map_err(ledger_error)?;
        // Fabric lists the newest change first.
        changes.reverse();
        Ok(changes)
    }

    async fn invoke_chaincode(
        &self,
        chaincode: &str,
        args: Vec<Vec<u8>>,
    ) -> Result<ChaincodeReply, LedgerError> {
        let response = self
            .timed(true, self.stub.invoke_chaincode(chaincode, args, ""))
            .await
            .map_err(ledger_error)?;
        Ok(ChaincodeReply {
            status: response.status,
            message: response.message,
            payload: response.payload,
        })
    }

    fn caller(&self) -> Result<Caller, LedgerError> {
        let identity = self.stub.get_creator_identity().map_err(ledger_error)?;
        caller_from_certificate(&identity.mspid, &identity.id_bytes).map_err(LedgerError)
    }

    fn tx_id(&self) -> String {
        self.stub.get_tx_id().to_string()
    }

    fn proposal_timestamp(&self) -> Result<Timestamp, LedgerError> {
        self.stub
            .get_tx_timestamp()
            .map(|t| timestamp(&t))
            .map_err(ledger_error)
    }

    fn peer_clock(&self) -> Timestamp {
        self.peer_clock
    }

    fn clock_tolerance(&self) -> Duration {
        self.clock_tolerance
    }

    fn set_event(&self, name: &str, payload: Vec<u8>) -> Result<(), LedgerError> {
        self.stub.set_event(name, payload).map_err(ledger_error)
    }

    fn proposal_chaincode(&self) -> Result<String, LedgerError> {
        let signed = self
            .stub
            .get_signed_proposal()
            .ok_or_else(|| LedgerError("the transaction carries no signed proposal".into()))?;
        proposal_target(&signed.proposal_bytes)
    }
}

/// The chaincode a proposal targets, as the peer routes it: the name in the channel header's
/// `ChaincodeHeaderExtension`. The invocation spec in the payload names a chaincode too, but
/// the peer never compares the two (`core/endorser/msgvalidation.go`), so a hand-built proposal
/// could name `planner` in its header and `oracle` in its spec: only the header is the truth.
pub fn proposal_target(proposal_bytes: &[u8]) -> Result<String, LedgerError> {
    let decode = |what: &str, e: fabric_shim::protos::prost::DecodeError| {
        LedgerError(format!("cannot decode the {what}: {e}"))
    };
    let proposal = peer::Proposal::decode(proposal_bytes).map_err(|e| decode("proposal", e))?;
    let header = common::Header::decode(proposal.header.as_slice())
        .map_err(|e| decode("proposal header", e))?;
    let channel = common::ChannelHeader::decode(header.channel_header.as_slice())
        .map_err(|e| decode("channel header", e))?;
    let extension = peer::ChaincodeHeaderExtension::decode(channel.extension.as_slice())
        .map_err(|e| decode("chaincode header extension", e))?;
    extension
        .chaincode_id
        .map(|id| id.name)
        .filter(|n| !n.is_empty())
        .ok_or_else(|| LedgerError("the proposal's header names no chaincode".into()))
}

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
    /// Runs the transaction and logs one line of where its time went (see [`CallTimings`]).
    async fn invoke(&self, stub: ChaincodeStub) -> Response {
        let started = Instant::now();
        let ledger = StubLedger::new(&stub, self.clock_tolerance);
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
    /// `CHAINCODE_TLS_KEY` and `CHAINCODE_CLIENT_CA_CERT` (PEM files; all three required: TLS
    /// without client authentication would let anyone who reaches the port pose as a peer);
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
                    format!("CHAINCODE_TLS_DISABLED=false needs {key}: set CHAINCODE_TLS_CERT and CHAINCODE_TLS_KEY to the server's PEM certificate and key, and CHAINCODE_CLIENT_CA_CERT to the CA that issued the peer's client certificate (connection.json's client_cert)")
                })
            };
            Some(TlsFiles {
                cert: file("CHAINCODE_TLS_CERT")?,
                key: file("CHAINCODE_TLS_KEY")?,
                client_ca: file("CHAINCODE_CLIENT_CA_CERT")?,
            })
        } else if !is_loopback(&address) {
            return Err(format!("CHAINCODE_SERVER_ADDRESS={address} can be reached from other hosts, and TLS is off: serve mutual TLS (CHAINCODE_TLS_DISABLED=false with CHAINCODE_TLS_CERT, CHAINCODE_TLS_KEY and CHAINCODE_CLIENT_CA_CERT) or listen on 127.0.0.1"));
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
    #[test]
    fn a_transactions_log_line_splits_its_time_between_contract_state_and_chaincode_calls() {
        let timings = super::CallTimings {
            state_calls: 12,
            state_time: Duration::from_micros(4_500),
            chaincode_calls: 2,
            chaincode_time: Duration::from_micros(6_000),
        };
        assert_eq!(
            timings.line("0123456789abcdef", "SubmitPlan", "ok", Duration::from_micros(13_250)),
            "tx 01234567 SubmitPlan ok: total 13.25 ms, contract 2.75 ms, state 4.50 ms (12 calls), chaincode 6.00 ms (2 calls)"
        );
    }

    use super::*;

    fn proposal(spec_name: &str, header_name: &str) -> Vec<u8> {
        let spec = peer::ChaincodeInvocationSpec {
            chaincode_spec: Some(peer::ChaincodeSpec {
                chaincode_id: Some(peer::ChaincodeId {
                    name: spec_name.into(),
                    ..Default::default()
                }),
                ..Default::default()
            }),
        };
        let payload = peer::ChaincodeProposalPayload {
            input: spec.encode_to_vec(),
            ..Default::default()
        };
        let extension = peer::ChaincodeHeaderExtension {
            chaincode_id: Some(peer::ChaincodeId {
                name: header_name.into(),
                ..Default::default()
            }),
        };
        let channel = common::ChannelHeader {
            extension: extension.encode_to_vec(),
            ..Default::default()
        };
        let header = common::Header {
            channel_header: channel.encode_to_vec(),
            ..Default::default()
        };
        peer::Proposal {
            header: header.encode_to_vec(),
            payload: payload.encode_to_vec(),
            ..Default::default()
        }
        .encode_to_vec()
    }

    #[test]
    fn reads_the_target_chaincode_of_a_proposal_from_its_header() {
        assert_eq!(
            proposal_target(&proposal("oracle", "oracle")).unwrap(),
            "oracle"
        );
        assert_eq!(
            proposal_target(&proposal("", "planner")).unwrap(),
            "planner"
        );
        assert!(proposal_target(&proposal("planner", ""))
            .unwrap_err()
            .0
            .contains("header names no chaincode"));
        assert!(proposal_target(b"\xff\xff")
            .unwrap_err()
            .0
            .contains("cannot decode the proposal"));
    }

    /// The spoof found live: the peer routes by the header (`planner`), the spec says `oracle`.
    /// Read from the spec, a direct AssignPlan passed as the oracle chaincode's call.
    #[test]
    fn a_spec_that_names_another_chaincode_than_the_header_does_not_count() {
        assert_eq!(
            proposal_target(&proposal("oracle", "planner")).unwrap(),
            "planner"
        );
    }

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
        // TLS without client authentication is refused, naming what to set.
        let no_ca = ServerConfig::from_env(env(&[
            ("CORE_CHAINCODE_ID_NAME", "x:1"),
            ("CHAINCODE_TLS_DISABLED", "false"),
            ("CHAINCODE_TLS_CERT", "/tls/server.crt"),
            ("CHAINCODE_TLS_KEY", "/tls/server.key"),
        ]));
        assert!(no_ca
            .unwrap_err()
            .contains("needs CHAINCODE_CLIENT_CA_CERT"));
    }
}

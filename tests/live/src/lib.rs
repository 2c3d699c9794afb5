//! The live network the end-to-end tests run on: the state folder `fabric-network/network.sh up`
//! wrote (`$SKILLCHAIN_NETWORK_DIR`, default `out/network` of the clone), its identities'
//! connection files and its nodes' logs. Nothing here starts or fakes a node: without a running
//! network every test fails and says how to bring one up.

use skillchain_client::{ConnectionFile, FabricClient};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The channel `network.sh` creates.
pub const CHANNEL: &str = "skillchain";

/// The state folder of a network that `network.sh up` brought up.
pub struct LiveNetwork {
    pub dir: PathBuf,
}

impl LiveNetwork {
    /// The running network, or a panic that says how to start one.
    pub fn get() -> LiveNetwork {
        let dir = std::env::var_os("SKILLCHAIN_NETWORK_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../out/network"));
        assert!(
            dir.join("consensus").is_file(),
            "no SkillChain network in {}: these tests need a real one (bash fabric-network/install.sh && bash fabric-network/network.sh up; bash tests/run does both)",
            dir.display()
        );
        LiveNetwork { dir }
    }

    /// `raft` or `bft`.
    pub fn consensus(&self) -> String {
        std::fs::read_to_string(self.dir.join("consensus"))
            .expect("the network's consensus file")
            .trim()
            .to_string()
    }

    /// The connection file of identity `name` of `org` (fleet, users, oracle, orderer).
    pub fn connection_path(&self, org: &str, name: &str) -> PathBuf {
        self.dir
            .join("crypto")
            .join(org)
            .join("users")
            .join(name)
            .join("connection.json")
    }

    pub fn connection(&self, org: &str, name: &str) -> ConnectionFile {
        let path = self.connection_path(org, name);
        ConnectionFile::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// A gateway client on the channel as identity `name` of `org`.
    pub async fn client(&self, org: &str, name: &str) -> FabricClient {
        FabricClient::connect(&self.connection(org, name), CHANNEL)
            .await
            .unwrap_or_else(|e| panic!("{name} of {org} cannot connect: {e}"))
    }

    /// The log of node `name` (as topology.conf names it).
    pub fn log(&self, name: &str) -> String {
        let path = self.dir.join("logs").join(format!("{name}.log"));
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }
}

/// Waits up to `limit` for `future`, or panics naming `what`.
pub async fn within<T>(
    limit: Duration,
    what: &str,
    future: impl std::future::Future<Output = T>,
) -> T {
    tokio::time::timeout(limit, future)
        .await
        .unwrap_or_else(|_| panic!("{what}: nothing within {limit:?}"))
}

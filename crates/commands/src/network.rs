//! Where a network is and how to reach it as one identity: the state folder and connection files
//! `fabric-network/network.sh` writes, and a Gateway connection from a connection file.

use anyhow::{Context, Result};
use skillchain_client::{ConnectionFile, FabricClient};
use std::path::{Path, PathBuf};

/// The network's state folder, as `fabric-network/network.sh` chooses it.
pub fn network_dir(repo: &Path) -> PathBuf {
    std::env::var_os("SKILLCHAIN_NETWORK_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo.join("out/network"))
}

/// The connection file `network.sh` wrote for identity `name` of `org`.
pub fn connection_path(net: &Path, org: &str, name: &str) -> PathBuf {
    net.join("crypto")
        .join(org)
        .join("users")
        .join(name)
        .join("connection.json")
}

/// A gateway connection as the identity of the connection file `path`, on `channel`.
pub async fn connect(path: &Path, channel: &str) -> Result<(ConnectionFile, FabricClient)> {
    let connection = ConnectionFile::load(path).context("--connection")?;
    let client = FabricClient::connect(&connection, channel)
        .await
        .with_context(|| {
            format!(
                "cannot connect to {} as {} (channel {})",
                connection.peer_endpoint, connection.msp_id, channel
            )
        })?;
    Ok((connection, client))
}

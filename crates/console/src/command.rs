//! `skillchain console` as a program: the console served as one identity of a network (ORG/NAME of
//! the network's state folder, or a connection file), on the Fabric Gateway, until SIGTERM or
//! Ctrl-C.

use crate::blocks::QsccBlocks;
use crate::server::{serve, Console};
use anyhow::{Context, Result};
use skillchain_api::identity::caller_from_certificate;
use skillchain_commands::network::{connect, connection_path, network_dir};
use skillchain_commands::seam::{Chaincodes, ChannelCommandLedger};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

/// What `skillchain console` is given.
pub struct ConsoleCommand {
    /// Where to serve.
    pub listen: SocketAddr,
    /// The identity to act as, ORG/NAME in the network's state folder.
    pub identity: Option<String>,
    /// The connection file to act as when no `identity` is given.
    pub connection: Option<PathBuf>,
    /// Host names the console answers to beyond the listen address.
    pub allow_host: Vec<String>,
    pub channel: String,
    pub chaincodes: Chaincodes,
}

impl ConsoleCommand {
    /// Serves the console as `identity` or the identity of `connection` (users/user1 when
    /// neither), until SIGTERM or Ctrl-C.
    pub async fn run(self) -> Result<()> {
        let path = match (self.identity, &self.connection) {
            (Some(identity), _) => {
                let (org, name) = identity
                    .split_once('/')
                    .filter(|(org, name)| {
                        !org.is_empty() && !name.is_empty() && !name.contains('/')
                    })
                    .with_context(|| {
                        format!("--identity {identity:?} is not ORG/NAME, such as users/user1")
                    })?;
                let repo = std::env::current_dir().context("the current folder")?;
                connection_path(&network_dir(&repo), org, name)
            }
            (None, Some(path)) => path.clone(),
            (None, None) => {
                let repo = std::env::current_dir().context("the current folder")?;
                connection_path(&network_dir(&repo), "users", "user1")
            }
        };
        if !path.is_file() {
            anyhow::bail!(
                "no connection file {}: is the network up? (bash scripts/demo.sh -- --keep, or bash fabric-network/network.sh up; --identity ORG/NAME or --connection FILE pick another identity)",
                path.display()
            );
        }
        let (connection, client) = connect(&path, &self.channel)
            .await
            .with_context(|| format!("the console's identity ({})", path.display()))?;
        let caller = caller_from_certificate(&connection.msp_id, &connection.certificate()?)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("the certificate of {}", path.display()))?;
        let blocks = QsccBlocks {
            client: client.clone(),
            channel: self.channel.clone(),
        };
        let console = Console::new(
            Arc::new(ChannelCommandLedger::new(Arc::new(client), self.chaincodes)),
            Arc::new(blocks),
            caller.name(),
        )
        .allowing_hosts(self.allow_host.iter().cloned());
        let listen = self.listen;
        let listener = tokio::net::TcpListener::bind(listen)
            .await
            .with_context(|| format!("cannot listen on {listen}"))?;
        let address = listener.local_addr().context("the console's address")?;
        if !address.ip().is_loopback() {
            eprintln!(
                "note: serving on {address}, beyond this machine: whoever reaches it submits as {}",
                caller.name()
            );
        }
        if address.ip().is_unspecified() && self.allow_host.is_empty() {
            eprintln!(
                "note: listening on {address}, the console answers only to Host names given with --allow-host (and localhost); add the name or address browsers use to reach it"
            );
        }
        println!(
            "SkillChain console on http://{address} as {} (Ctrl-C to stop)",
            caller.name()
        );
        serve(listener, console, skillchain_client::service::terminated())
            .await
            .context("the console's server")
    }
}

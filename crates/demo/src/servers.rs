//! Which org runs which chaincode server, as `network.sh status` reports it: every peer org runs
//! its own server of each chaincode, and the summary says so, with the hash of the binary each
//! runs (the same build everywhere, or the difference in plain sight).

use std::path::Path;

/// One chaincode server's line of `network.sh status`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Server {
    /// The topology's node, `CHAINCODE.ORG`.
    pub node: String,
    pub address: String,
    pub binary_sha256: String,
    pub source: String,
}

impl Server {
    pub fn chaincode(&self) -> &str {
        self.node.split_once('.').map_or(&self.node, |(cc, _)| cc)
    }

    pub fn org(&self) -> &str {
        self.node.split_once('.').map_or("", |(_, org)| org)
    }
}

/// The running chaincode servers of a `network.sh status` text, in its order.
pub fn parse_status(status: &str) -> Vec<Server> {
    status
        .lines()
        .filter_map(|line| {
            let (left, build) = line.split_once("  binary sha256 ")?;
            let words: Vec<&str> = left.split_whitespace().collect();
            let [node, "chaincode", "running", "pid", _pid, address] = words[..] else {
                return None;
            };
            let (sha, source) = build.split_once(", source ")?;
            Some(Server {
                node: node.to_string(),
                address: address.to_string(),
                binary_sha256: sha.trim().to_string(),
                source: source.trim().to_string(),
            })
        })
        .collect()
}

/// The servers as a Markdown table, and a line saying whether each chaincode's servers run one
/// build.
pub fn table(servers: &[Server]) -> String {
    let mut md = String::from(
        "| chaincode | org | address | binary SHA-256 | source |\n|---|---|---|---|---|\n",
    );
    for s in servers {
        md += &format!(
            "| {} | {} | `{}` | `{}` | `{}` |\n",
            s.chaincode(),
            s.org(),
            s.address,
            s.binary_sha256,
            s.source
        );
    }
    let mut chaincodes: Vec<&str> = servers.iter().map(Server::chaincode).collect();
    chaincodes.dedup();
    for cc in chaincodes {
        let mut builds: Vec<&str> = servers
            .iter()
            .filter(|s| s.chaincode() == cc)
            .map(|s| s.binary_sha256.as_str())
            .collect();
        builds.sort_unstable();
        builds.dedup();
        if builds.len() > 1 {
            md += &format!("\n**{cc}: the orgs' servers run different builds.**\n");
        }
    }
    md
}

/// `network.sh status` of the network the demo runs, read from the clone at `repo`.
pub async fn status(repo: &Path) -> std::io::Result<String> {
    let out = tokio::process::Command::new("bash")
        .arg("fabric-network/network.sh")
        .arg("status")
        .current_dir(repo)
        .output()
        .await?;
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};

    const STATUS: &str = "network in /n (raft)
  peer0.fleet     peer      running  pid 10      127.0.0.1:7051
  oracle.fleet    chaincode running  pid 11      127.0.0.1:7060  binary sha256 1b32c0aef81c0a1d, source 8548f5c1ab12
  oracle.users    chaincode running  pid 12      127.0.0.1:9060  binary sha256 1b32c0aef81c0a1d, source 8548f5c1ab12
  probe.fleet     chaincode stopped
  planner.fleet   chaincode running  pid 13      127.0.0.1:7061  binary sha256 2cacd8840766aaaa, source 8548f5c1ab12
  planner.users   chaincode running  pid 14      127.0.0.1:9061  binary sha256 ffff000011112222, source unknown
";

    #[test]
    fn each_orgs_server_is_listed_and_a_different_build_is_called_out() {
        let servers = parse_status(STATUS);
        let names: Vec<(&str, &str)> = servers.iter().map(|s| (s.chaincode(), s.org())).collect();
        assert_eq!(
            names,
            [
                (ORACLE_CHAINCODE, "fleet"),
                (ORACLE_CHAINCODE, "users"),
                (PLANNER_CHAINCODE, "fleet"),
                (PLANNER_CHAINCODE, "users")
            ]
        );
        let md = table(&servers);
        assert!(
            md.contains(
                "| oracle | users | `127.0.0.1:9060` | `1b32c0aef81c0a1d` | `8548f5c1ab12` |"
            ),
            "{md}"
        );
        assert!(
            md.contains("**planner: the orgs' servers run different builds.**"),
            "{md}"
        );
        assert!(!md.contains("oracle: the orgs'"), "{md}");
    }
}

//! The ledger commands' and the console's events: both chaincodes through one
//! [`skillchain_client::Follower`] (which says in what order, and from where after a reconnect),
//! and [`Position`], where it got to, as the console's event ids write it.

use crate::seam::{CallError, Checkpoint, CommandLedger, LedgerEvent};
use anyhow::{Context, Result};
use skillchain_client::Follower;

/// The last event seen of each chaincode. As text (an event id of the console's event stream):
/// `ORACLE/PLANNER`, each `BLOCK:TXID` or `-` for none.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Position {
    pub oracle: Option<Checkpoint>,
    pub planner: Option<Checkpoint>,
}

impl std::fmt::Display for Position {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let one = |c: &Option<Checkpoint>| match c {
            Some(c) => format!("{}:{}", c.block, c.tx_id),
            None => "-".to_string(),
        };
        write!(f, "{}/{}", one(&self.oracle), one(&self.planner))
    }
}

impl std::str::FromStr for Position {
    type Err = String;

    fn from_str(text: &str) -> Result<Position, String> {
        let bad = || format!("{text:?} is not a position (ORACLE/PLANNER, each BLOCK:TXID or -)");
        let one = |part: &str| -> Result<Option<Checkpoint>, String> {
            if part == "-" {
                return Ok(None);
            }
            let (block, tx_id) = part.split_once(':').ok_or_else(bad)?;
            let ok = !tx_id.is_empty() && tx_id.bytes().all(|b| b.is_ascii_hexdigit());
            Ok(Some(Checkpoint {
                block: block.parse().map_err(|_| bad())?,
                tx_id: ok.then(|| tx_id.to_string()).ok_or_else(bad)?,
            }))
        };
        let (oracle, planner) = text.split_once('/').ok_or_else(bad)?;
        Ok(Position {
            oracle: one(oracle)?,
            planner: one(planner)?,
        })
    }
}

impl Position {
    /// Where `follower` (following the oracle's chaincode, then the planner's, as
    /// [`CommandLedger::follow`] opens it) got to.
    pub fn of(follower: &Follower<'_>) -> Position {
        match follower.checkpoints() {
            [oracle, planner] => Position {
                oracle: oracle.clone(),
                planner: planner.clone(),
            },
            other => unreachable!("a follower of both chaincodes, not of {}", other.len()),
        }
    }
}

/// Both chaincodes' events, right after `position` ([`skillchain_client::follow`] says from
/// where for a chaincode without a checkpoint there).
pub async fn open<'a>(ledger: &'a dyn CommandLedger, position: &Position) -> Result<Follower<'a>> {
    ledger
        .follow(position)
        .await
        .map_err(|e: CallError| anyhow::anyhow!(e))
        .context("cannot listen to the chaincodes' events")
}

/// The next event of either chaincode; a stream that ends, as on a lost connection, is reopened
/// after its last event.
pub async fn next(follower: &mut Follower<'_>) -> Result<LedgerEvent> {
    let (_, event) = follower
        .next_reopening()
        .await
        .map_err(|e| anyhow::anyhow!(e))
        .context("lost the chaincodes' events and cannot listen again")?;
    Ok(event)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_position_reads_back_what_it_printed_and_refuses_anything_else() {
        let position = Position {
            oracle: Some(Checkpoint {
                block: 12,
                tx_id: "ab12".into(),
            }),
            planner: None,
        };
        assert_eq!(position.to_string(), "12:ab12/-");
        assert_eq!("12:ab12/-".parse::<Position>(), Ok(position));
        assert_eq!("-/-".parse::<Position>(), Ok(Position::default()));
        for bad in ["", "12:ab", "x:ab/-", "12:/-", "12:zz/-", "-/3"] {
            assert!(bad.parse::<Position>().is_err(), "{bad}");
        }
    }
}

//! The events of both chaincodes as one stream. Each chaincode's events come in ledger order
//! (those of the two chaincodes may interleave slightly out of block order); a stream that ends,
//! as on a lost connection, is reopened after the last event seen from it, so nothing is missed
//! or shown twice. A stream that had delivered nothing yet is reopened from the latest block the
//! other one delivered (or, before any event at all, from the next commit).

use crate::ledger::{CallError, Chaincode, Checkpoint, EventStream, Ledger, LedgerEvent};
use anyhow::{Context, Result};
use std::time::Duration;
use tokio_stream::StreamExt;

/// How long to wait before reopening an event stream that ended.
const REOPEN_AFTER: Duration = Duration::from_secs(1);

/// One chaincode's stream and where it got to.
struct Source {
    chaincode: Chaincode,
    stream: Option<EventStream>,
    checkpoint: Option<Checkpoint>,
}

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

/// Both chaincodes' events, from the moment [`Follower::open`] returns.
pub struct Follower<'a> {
    ledger: &'a dyn Ledger,
    sources: [Source; 2],
}

async fn open(
    ledger: &dyn Ledger,
    chaincode: Chaincode,
    checkpoint: Option<&Checkpoint>,
) -> Result<EventStream> {
    ledger
        .events(chaincode, checkpoint)
        .await
        .map_err(|e: CallError| anyhow::anyhow!(e))
        .with_context(|| format!("cannot listen to the {chaincode:?} chaincode's events"))
}

impl<'a> Follower<'a> {
    /// Listens to both chaincodes from the next commit on.
    pub async fn open(ledger: &'a dyn Ledger) -> Result<Follower<'a>> {
        Follower::resume(ledger, &Position::default()).await
    }

    /// Listens to both chaincodes right after `position`. A chaincode with no checkpoint there
    /// is heard from the block of the other's checkpoint (none of its events was seen since),
    /// or from the next commit when neither has one.
    pub async fn resume(ledger: &'a dyn Ledger, position: &Position) -> Result<Follower<'a>> {
        let [oracle, planner] = Chaincode::BOTH;
        let start = |own: &Option<Checkpoint>, other: &Option<Checkpoint>| {
            own.clone().or(other.as_ref().map(|c| Checkpoint {
                block: c.block,
                tx_id: String::new(),
            }))
        };
        let from_oracle = start(&position.oracle, &position.planner);
        let from_planner = start(&position.planner, &position.oracle);
        Ok(Follower {
            ledger,
            sources: [
                Source {
                    chaincode: oracle,
                    stream: Some(open(ledger, oracle, from_oracle.as_ref()).await?),
                    checkpoint: position.oracle.clone(),
                },
                Source {
                    chaincode: planner,
                    stream: Some(open(ledger, planner, from_planner.as_ref()).await?),
                    checkpoint: position.planner.clone(),
                },
            ],
        })
    }

    /// Where the follower got to: give it to [`Follower::resume`] to go on after it.
    pub fn position(&self) -> Position {
        let [oracle, planner] = &self.sources;
        Position {
            oracle: oracle.checkpoint.clone(),
            planner: planner.checkpoint.clone(),
        }
    }

    /// The next event of either chaincode.
    pub async fn next(&mut self) -> Result<LedgerEvent> {
        loop {
            let latest = self
                .sources
                .iter()
                .filter_map(|s| s.checkpoint.as_ref())
                .map(|c| c.block)
                .max();
            for source in &mut self.sources {
                if source.stream.is_none() {
                    tokio::time::sleep(REOPEN_AFTER).await;
                    let from = source.checkpoint.clone().or(latest.map(|block| Checkpoint {
                        block,
                        tx_id: String::new(),
                    }));
                    source.stream = Some(open(self.ledger, source.chaincode, from.as_ref()).await?);
                }
            }
            let [a, b] = &mut self.sources;
            let (sa, sb) = (
                a.stream.as_mut().expect("reopened above"),
                b.stream.as_mut().expect("reopened above"),
            );
            let (index, event) = tokio::select! {
                e = sa.next() => (0, e),
                e = sb.next() => (1, e),
            };
            let source = &mut self.sources[index];
            match event {
                Some(event) => {
                    source.checkpoint = Some(Checkpoint {
                        block: event.block,
                        tx_id: event.tx_id.clone(),
                    });
                    return Ok(event);
                }
                None => source.stream = None,
            }
        }
    }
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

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
        let [oracle, planner] = Chaincode::BOTH;
        Ok(Follower {
            ledger,
            sources: [
                Source {
                    chaincode: oracle,
                    stream: Some(open(ledger, oracle, None).await?),
                    checkpoint: None,
                },
                Source {
                    chaincode: planner,
                    stream: Some(open(ledger, planner, None).await?),
                    checkpoint: None,
                },
            ],
        })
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

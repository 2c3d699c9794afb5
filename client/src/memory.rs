//! The chaincode event stream over `skillchain-chaincode`'s in-memory channel, with the
//! checkpoint semantics of [`crate::FabricClient::events`]: each committed event counts as its
//! own block (numbered from 1 in commit order, across chaincodes), open streams poll for new
//! events, and [`MemoryEvents::disconnect`] ends every open stream as a lost connection would.
//! Like the Fabric Gateway, the underlying opening completes only with the first event; the
//! stream programs get is returned at once by the same [`open_beside`] the Gateway's is.

use crate::checkpoint::Checkpoint;
use crate::events::{open_beside, EventStream, LedgerEvent};
use skillchain_chaincode::memory::MemoryNetwork;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// How often an open event stream looks for new events.
const POLL: Duration = Duration::from_millis(5);

/// Event streams of one in-memory channel.
#[derive(Clone)]
pub struct MemoryEvents {
    net: Arc<MemoryNetwork>,
    generation: Arc<AtomicU64>,
}

impl MemoryEvents {
    pub fn new(net: Arc<MemoryNetwork>) -> Self {
        MemoryEvents {
            net,
            generation: Arc::new(AtomicU64::new(0)),
        }
    }

    /// Ends every stream opened so far.
    pub fn disconnect(&self) {
        self.generation.fetch_add(1, Ordering::SeqCst);
    }

    /// Events of `chaincode` after `checkpoint`, or from the next commit without one. Needs a
    /// Tokio runtime (a task polls the channel).
    pub fn open(&self, chaincode: &str, checkpoint: Option<&Checkpoint>) -> EventStream {
        let net = self.net.clone();
        let chaincode = chaincode.to_string();
        let generation = self.generation.clone();
        let opened = generation.load(Ordering::SeqCst);
        // Block n is the n-th committed event; without a checkpoint, start after the last one.
        let (mut next, skip_through) = match checkpoint {
            Some(cp) => (cp.block.saturating_sub(1) as usize, Some(cp.clone())),
            None => (net.events().len(), None),
        };
        let (tx, rx) = tokio::sync::mpsc::channel(16);
        let (first, first_sent) = tokio::sync::oneshot::channel::<()>();
        tokio::spawn(async move {
            let mut first = Some(first);
            while !tx.is_closed() && generation.load(Ordering::SeqCst) == opened {
                let events = net.events();
                while next < events.len() {
                    let e = &events[next];
                    let block = next as u64 + 1;
                    next += 1;
                    let seen = skip_through
                        .as_ref()
                        .is_some_and(|cp| cp.block == block && cp.tx_id == e.tx_id);
                    if e.chaincode != chaincode || seen {
                        continue;
                    }
                    let event = LedgerEvent {
                        block,
                        tx_id: e.tx_id.clone(),
                        chaincode: e.chaincode.clone(),
                        name: e.name.clone(),
                        payload: e.payload.clone(),
                    };
                    if tx.send(event).await.is_err() {
                        return;
                    }
                    if let Some(first) = first.take() {
                        let _ = first.send(());
                    }
                }
                tokio::time::sleep(POLL).await;
            }
        });
        let raw: EventStream = Box::pin(tokio_stream::wrappers::ReceiverStream::new(rx));
        // The opening completes with the first event, or fails when the stream is cut first.
        open_beside("in-memory events".into(), async move {
            first_sent
                .await
                .map(|()| raw)
                .map_err(|_| "disconnected before the first event")
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_api::identity::Caller;
    use skillchain_api::time::Timestamp;
    use skillchain_api::{events, oracle};
    use skillchain_chaincode::{OracleContract, PlannerContract};
    use std::collections::BTreeMap;
    use tokio_stream::StreamExt;

    fn user() -> Caller {
        let mut attributes = BTreeMap::new();
        attributes.insert("skillchain.role".to_string(), "user".to_string());
        Caller {
            msp_id: "UsersMSP".into(),
            enrollment_id: "user1".into(),
            attributes,
        }
    }

    async fn next(stream: &mut EventStream) -> Option<LedgerEvent> {
        tokio::time::timeout(Duration::from_secs(5), stream.next())
            .await
            .expect("an event or the end of the stream")
    }

    #[tokio::test]
    async fn streams_resume_after_the_checkpoint_and_end_on_disconnect() {
        let net = Arc::new(MemoryNetwork::new());
        net.deploy("oracle", Arc::new(OracleContract::default()));
        net.deploy("planner", Arc::new(PlannerContract::default()));
        net.set_time(Timestamp::new(1_781_768_896, 0));
        let events = MemoryEvents::new(net.clone());
        let mut live = events.open("oracle", None);
        let mut planner = events.open("planner", None);
        for intent in ["one", "two", "three"] {
            net.submit("oracle", &user(), oracle::SUBMIT_INTENT, &[intent])
                .await
                .result
                .unwrap();
        }
        let first = next(&mut live).await.unwrap();
        assert_eq!(
            (first.block, first.name.as_str()),
            (1, events::INTENT_SUBMITTED)
        );
        assert_eq!(first.chaincode, "oracle");
        let checkpoint = Checkpoint {
            block: first.block,
            tx_id: first.tx_id,
        };
        let mut resumed = events.open("oracle", Some(&checkpoint));
        assert_eq!(next(&mut resumed).await.unwrap().block, 2);
        assert_eq!(next(&mut resumed).await.unwrap().block, 3);
        events.disconnect();
        assert_eq!(
            next(&mut planner).await,
            None,
            "no oracle event on the planner stream"
        );
        while let Some(e) = next(&mut live).await {
            assert!(e.block == 2 || e.block == 3);
        }
        assert_eq!(next(&mut resumed).await, None);
    }
}

//! [`Channel`] over `skillchain-chaincode`'s in-memory channel with the real contracts
//! ([`MemoryChannel`]), for tests and offline runs: a query runs as a transaction that writes
//! nothing, as an evaluation does; a refusal carries the chaincode's own message, at the stage
//! the Fabric Gateway reports it ([`CallError::chaincode_refused`]); the clock is the
//! channel's, which tests set and advance. One queue of faults stands in for a gateway's
//! failures: the next submissions of the functions named fail with an error, or hang before or
//! after they commit (a program killed at that moment).
//!
//! Its event streams ([`MemoryEvents`]) have the checkpoint semantics of
//! [`crate::FabricClient::events`]: each committed event counts as its own block (numbered from
//! 1 in commit order, across chaincodes), open streams poll for new events, and
//! [`MemoryEvents::disconnect`] ends every open stream as a lost connection would. Like the
//! Fabric Gateway, the underlying opening completes only with the first event; the stream
//! programs get is returned at once by the same [`open_beside`] the Gateway's is.

use crate::channel::Channel;
use crate::checkpoint::Checkpoint;
use crate::error::{CallError, ErrorKind, Stage};
use crate::events::{open_beside, EventStream, LedgerEvent};
use async_trait::async_trait;
use skillchain_api::identity::Caller;
use skillchain_api::time::Timestamp;
use skillchain_chaincode::memory::MemoryNetwork;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What happens to one upcoming submission.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Fault {
    /// Fails with this error without reaching the chaincode.
    Error(CallError),
    /// Never returns and never reaches the chaincode.
    HangBeforeCommit,
    /// Commits, then never returns.
    HangAfterCommit,
}

impl Fault {
    /// A failure of `kind` at `stage`, as a gateway would report it.
    pub fn fail(stage: Stage, kind: ErrorKind, text: &str) -> Fault {
        Fault::Error(CallError::new(stage, kind, "the in-memory channel", text))
    }
}

/// The in-memory channel seen by the identity `caller`.
pub struct MemoryChannel {
    net: Arc<MemoryNetwork>,
    events: MemoryEvents,
    caller: Caller,
    /// (the functions a fault is for, empty: any; the fault), in order.
    faults: Mutex<VecDeque<(Vec<String>, Fault)>>,
    opened: AtomicUsize,
}

impl MemoryChannel {
    /// `events` may be shared with other identities' channels, so that one
    /// [`MemoryEvents::disconnect`] cuts them all.
    pub fn new(net: Arc<MemoryNetwork>, events: MemoryEvents, caller: Caller) -> Self {
        MemoryChannel {
            net,
            events,
            caller,
            faults: Mutex::new(VecDeque::new()),
            opened: AtomicUsize::new(0),
        }
    }

    /// The next submissions of any of `functions` (any function when empty) meet `faults`, in
    /// order.
    pub fn fault_next(&self, functions: &[&str], faults: impl IntoIterator<Item = Fault>) {
        let functions: Vec<String> = functions.iter().map(|f| f.to_string()).collect();
        self.faults
            .lock()
            .unwrap()
            .extend(faults.into_iter().map(|f| (functions.clone(), f)));
    }

    /// Ends every event stream opened so far on this channel's [`MemoryEvents`].
    pub fn disconnect(&self) {
        self.events.disconnect();
    }

    /// How many event streams have been opened, so that tests know when a program listens.
    pub fn streams_opened(&self) -> usize {
        self.opened.load(Ordering::SeqCst)
    }

    async fn call(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, String> {
        self.net
            .submit(chaincode, &self.caller, function, args)
            .await
            .result
    }

    /// The first queued fault meant for `function`, taken from the queue.
    fn take_fault(&self, function: &str) -> Option<Fault> {
        let mut faults = self.faults.lock().unwrap();
        let at = faults
            .iter()
            .position(|(fs, _)| fs.is_empty() || fs.iter().any(|f| f == function))?;
        faults.remove(at).map(|(_, fault)| fault)
    }
}

#[async_trait]
impl Channel for MemoryChannel {
    fn identity(&self) -> &str {
        &self.caller.enrollment_id
    }

    fn now(&self) -> Timestamp {
        self.net.now()
    }

    async fn evaluate(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        self.call(chaincode, function, args)
            .await
            .map_err(|message| {
                CallError::chaincode_refused(
                    Stage::Evaluate,
                    &format!("{chaincode}.{function}"),
                    &message,
                )
            })
    }

    async fn submit(
        &self,
        chaincode: &str,
        function: &str,
        args: &[&str],
    ) -> Result<Vec<u8>, CallError> {
        let fault = self.take_fault(function);
        match fault {
            Some(Fault::Error(e)) => return Err(e),
            Some(Fault::HangBeforeCommit) => std::future::pending().await,
            _ => {}
        }
        let result = self.call(chaincode, function, args).await;
        if fault == Some(Fault::HangAfterCommit) {
            std::future::pending::<()>().await;
        }
        result.map_err(|message| {
            CallError::chaincode_refused(
                Stage::Endorse,
                &format!("{chaincode}.{function}"),
                &message,
            )
        })
    }

    async fn events(
        &self,
        chaincode: &str,
        checkpoint: Option<&Checkpoint>,
    ) -> Result<EventStream, CallError> {
        let stream = self.events.open(chaincode, checkpoint);
        self.opened.fetch_add(1, Ordering::SeqCst);
        Ok(stream)
    }
}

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
    use skillchain_api::{events, oracle, ORACLE_CHAINCODE, PLANNER_CHAINCODE};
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
        let net = Arc::new(MemoryNetwork::skillchain());
        let events = MemoryEvents::new(net.clone());
        let mut live = events.open(ORACLE_CHAINCODE, None);
        let mut planner = events.open(PLANNER_CHAINCODE, None);
        for intent in ["one", "two", "three"] {
            net.submit(ORACLE_CHAINCODE, &user(), oracle::SUBMIT_INTENT, &[intent])
                .await
                .result
                .unwrap();
        }
        let first = next(&mut live).await.unwrap();
        assert_eq!(
            (first.block, first.name.as_str()),
            (1, events::INTENT_SUBMITTED)
        );
        assert_eq!(first.chaincode, ORACLE_CHAINCODE);
        let checkpoint = Checkpoint {
            block: first.block,
            tx_id: first.tx_id,
        };
        let mut resumed = events.open(ORACLE_CHAINCODE, Some(&checkpoint));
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

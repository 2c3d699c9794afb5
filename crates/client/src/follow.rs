//! Following the ledger: [`Follower`] hears one or more chaincodes' events as one stream, each
//! from its own checkpoint; [`Backoff`] paces reconnections and resubmissions; [`stopped`] is
//! every long-running program's stop signal. The oracle daemon, the robot DApps and their
//! deadline watch, and the CLI's tail and console all follow events through these.
//!
//! - Each chaincode's events come in ledger order; those of different chaincodes may interleave
//!   slightly out of block order (each is its own stream from the peer).
//! - A chaincode without a checkpoint of its own is heard from the block of the latest
//!   checkpoint of the others (none of its events was seen since), or from the next commit when
//!   none has one.
//! - A stream ends when its connection is lost. [`Follower::next`] then says so, and the program
//!   decides what to catch up on before it follows again; [`Follower::next_reopening`] reopens
//!   the stream right after the last event it delivered, so nothing is missed or shown twice.

use crate::channel::Channel;
use crate::checkpoint::Checkpoint;
use crate::error::CallError;
use crate::events::{EventStream, LedgerEvent};
use std::pin::Pin;
use std::time::Duration;
use tokio::sync::watch;
use tokio_stream::{Stream, StreamExt, StreamMap};

/// A program's stop signal: it stops once the value turns `true` (or its sender is gone).
pub type Shutdown = watch::Receiver<bool>;

/// Resolves when shutdown is requested (or whoever could request it is gone).
pub async fn stopped(shutdown: &mut Shutdown) {
    let _ = shutdown.wait_for(|stop| *stop).await;
}

/// Doubling waits between attempts, from `first` up to `max`; [`Backoff::reset`] after a success.
#[derive(Debug, Clone)]
pub struct Backoff {
    first: Duration,
    max: Duration,
    next: Duration,
}

impl Backoff {
    pub const fn new(first: Duration, max: Duration) -> Backoff {
        Backoff {
            first,
            max,
            next: first,
        }
    }

    /// Between reconnections to the ledger: 0.1 s, doubling up to 30 s.
    pub const fn reconnect() -> Backoff {
        Backoff::new(Duration::from_millis(100), Duration::from_secs(30))
    }

    /// Between attempts of one submission: 0.2 s, doubling up to 5 s.
    pub const fn resubmit() -> Backoff {
        Backoff::new(Duration::from_millis(200), Duration::from_secs(5))
    }

    /// The wait the next [`Backoff::sleep`] takes (for logs).
    pub fn delay(&self) -> Duration {
        self.next
    }

    pub fn reset(&mut self) {
        self.next = self.first;
    }

    /// Waits [`Backoff::delay`] and doubles it; `false`, at once, if `shutdown` comes first.
    pub async fn sleep(&mut self, shutdown: &mut Shutdown) -> bool {
        let delay = self.next;
        self.next = (self.next * 2).min(self.max);
        tokio::select! {
            () = stopped(shutdown) => false,
            () = tokio::time::sleep(delay) => true,
        }
    }

    /// Waits [`Backoff::delay`] and doubles it, with no way to stop early (between the attempts
    /// of a submission that must be finished).
    pub async fn pause(&mut self) {
        let delay = self.next;
        self.next = (self.next * 2).min(self.max);
        tokio::time::sleep(delay).await;
    }
}

/// How long [`Follower::next_reopening`] waits before it reopens a stream that ended.
const REOPEN_AFTER: Duration = Duration::from_secs(1);

/// One chaincode's events, then `None` when the stream ends.
type Tagged = Pin<Box<dyn Stream<Item = Option<LedgerEvent>> + Send>>;

/// Chaincodes' events as one stream (module docs); each event comes with the index of its
/// chaincode in the order [`Follower::open`] was given them.
pub struct Follower<'a> {
    channel: &'a dyn Channel,
    chaincodes: Vec<String>,
    checkpoints: Vec<Option<Checkpoint>>,
    streams: StreamMap<usize, Tagged>,
}

impl<'a> Follower<'a> {
    /// Listens to each chaincode right after its checkpoint (module docs for one without).
    pub async fn open<'n>(
        channel: &'a dyn Channel,
        from: impl IntoIterator<Item = (&'n str, Option<Checkpoint>)>,
    ) -> Result<Follower<'a>, CallError> {
        let (chaincodes, checkpoints) = from
            .into_iter()
            .map(|(chaincode, checkpoint)| (chaincode.to_string(), checkpoint))
            .unzip();
        let mut follower = Follower {
            channel,
            chaincodes,
            checkpoints,
            streams: StreamMap::new(),
        };
        for index in 0..follower.chaincodes.len() {
            follower.listen(index).await?;
        }
        Ok(follower)
    }

    /// Where each chaincode's stream got to: the last event delivered of each, in `open`'s order.
    pub fn checkpoints(&self) -> &[Option<Checkpoint>] {
        &self.checkpoints
    }

    /// The next event of any chaincode with its chaincode's index; `None` once a stream has
    /// ended (the connection is lost: open a new follower from the checkpoints).
    pub async fn next(&mut self) -> Option<(usize, LedgerEvent)> {
        match self.streams.next().await? {
            (index, Some(event)) => Some(self.delivered(index, event)),
            (index, None) => {
                self.streams.remove(&index);
                None
            }
        }
    }

    /// The next event of any chaincode with its chaincode's index, reopening a stream that ended
    /// right after its last event; fails only when a stream cannot be reopened.
    pub async fn next_reopening(&mut self) -> Result<(usize, LedgerEvent), CallError> {
        loop {
            match self.streams.next().await {
                Some((index, Some(event))) => return Ok(self.delivered(index, event)),
                Some((index, None)) => {
                    self.streams.remove(&index);
                    tokio::time::sleep(REOPEN_AFTER).await;
                    self.listen(index).await?;
                }
                // Following no chaincode at all: nothing ever comes.
                None => std::future::pending().await,
            }
        }
    }

    fn delivered(&mut self, index: usize, event: LedgerEvent) -> (usize, LedgerEvent) {
        self.checkpoints[index] = Some(Checkpoint::after(&event));
        (index, event)
    }

    /// Opens chaincode `index`'s stream after its checkpoint, or after the block of the others'
    /// latest (module docs).
    async fn listen(&mut self, index: usize) -> Result<(), CallError> {
        let from = self.checkpoints[index].clone().or_else(|| {
            let block = self.checkpoints.iter().flatten().map(|c| c.block).max()?;
            Some(Checkpoint {
                block,
                tx_id: String::new(),
            })
        });
        let stream: EventStream = self
            .channel
            .events(&self.chaincodes[index], from.as_ref())
            .await?;
        let tagged: Tagged = Box::pin(stream.map(Some).chain(tokio_stream::once(None)));
        self.streams.insert(index, tagged);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use async_trait::async_trait;
    use skillchain_api::{ORACLE_CHAINCODE, PLANNER_CHAINCODE};
    use std::sync::Mutex;

    /// A channel whose streams deliver the events queued for each opening, then end; it records
    /// where each stream was opened from.
    #[derive(Default)]
    struct Scripted {
        openings: Mutex<Vec<(String, Option<Checkpoint>)>>,
        queued: Mutex<Vec<(String, Vec<LedgerEvent>)>>,
    }

    fn event(chaincode: &str, block: u64, tx: &str) -> LedgerEvent {
        LedgerEvent {
            block,
            tx_id: tx.into(),
            chaincode: chaincode.into(),
            name: "E".into(),
            payload: Vec::new(),
        }
    }

    #[async_trait]
    impl Channel for Scripted {
        fn identity(&self) -> &str {
            "test"
        }
        async fn evaluate(&self, _: &str, _: &str, _: &[&str]) -> Result<Vec<u8>, CallError> {
            unreachable!("a follower only listens")
        }
        async fn submit(&self, _: &str, _: &str, _: &[&str]) -> Result<Vec<u8>, CallError> {
            unreachable!("a follower only listens")
        }
        async fn events(
            &self,
            chaincode: &str,
            checkpoint: Option<&Checkpoint>,
        ) -> Result<EventStream, CallError> {
            self.openings
                .lock()
                .unwrap()
                .push((chaincode.into(), checkpoint.cloned()));
            let mut queued = self.queued.lock().unwrap();
            let Some(at) = queued.iter().position(|(c, _)| c == chaincode) else {
                // Nothing more for this chaincode: a stream that stays open and quiet.
                return Ok(Box::pin(tokio_stream::pending()));
            };
            let (_, events) = queued.remove(at);
            Ok(Box::pin(tokio_stream::iter(events)))
        }
    }

    #[tokio::test]
    async fn a_chaincode_without_a_checkpoint_is_heard_from_the_others_latest_block() {
        let channel = Scripted::default();
        let at = Checkpoint {
            block: 7,
            tx_id: "ab".into(),
        };
        Follower::open(
            &channel,
            [
                (ORACLE_CHAINCODE, Some(at.clone())),
                (PLANNER_CHAINCODE, None),
            ],
        )
        .await
        .unwrap();
        let from_block_7 = Checkpoint {
            block: 7,
            tx_id: String::new(),
        };
        assert_eq!(
            *channel.openings.lock().unwrap(),
            [
                (ORACLE_CHAINCODE.to_string(), Some(at)),
                (PLANNER_CHAINCODE.to_string(), Some(from_block_7))
            ]
        );
    }

    #[tokio::test]
    async fn next_says_when_a_stream_ended_and_next_reopening_resumes_after_its_last_event() {
        let channel = Scripted::default();
        channel.queued.lock().unwrap().extend([
            (
                ORACLE_CHAINCODE.to_string(),
                vec![event(ORACLE_CHAINCODE, 3, "a")],
            ),
            (
                ORACLE_CHAINCODE.to_string(),
                vec![event(ORACLE_CHAINCODE, 4, "b")],
            ),
        ]);
        let mut follower = Follower::open(&channel, [(ORACLE_CHAINCODE, None)])
            .await
            .unwrap();
        assert_eq!(
            follower.next().await,
            Some((0, event(ORACLE_CHAINCODE, 3, "a")))
        );
        assert_eq!(follower.next().await, None, "the stream ended");

        let mut follower = Follower::open(&channel, [(ORACLE_CHAINCODE, None)])
            .await
            .unwrap();
        tokio::time::pause();
        assert_eq!(
            follower.next_reopening().await.unwrap(),
            (0, event(ORACLE_CHAINCODE, 4, "b"))
        );
        let after_b = tokio::time::timeout(Duration::from_secs(5), follower.next_reopening());
        assert!(after_b.await.is_err(), "nothing more, and no error");
        let openings = channel.openings.lock().unwrap();
        assert_eq!(
            openings.last().unwrap().1,
            Some(Checkpoint {
                block: 4,
                tx_id: "b".into()
            }),
            "reopened right after the last event delivered"
        );
        assert_eq!(
            follower.checkpoints(),
            [Some(Checkpoint {
                block: 4,
                tx_id: "b".into()
            })]
        );
    }

    #[tokio::test]
    async fn backoff_doubles_up_to_its_bound_and_stops_at_shutdown() {
        tokio::time::pause();
        let (stop, mut shutdown) = watch::channel(false);
        let mut backoff = Backoff::new(Duration::from_secs(1), Duration::from_secs(3));
        assert!(backoff.sleep(&mut shutdown).await);
        assert_eq!(backoff.delay(), Duration::from_secs(2));
        assert!(backoff.sleep(&mut shutdown).await);
        assert_eq!(backoff.delay(), Duration::from_secs(3), "bounded");
        backoff.reset();
        assert_eq!(backoff.delay(), Duration::from_secs(1));
        stop.send(true).unwrap();
        assert!(!backoff.sleep(&mut shutdown).await, "shutdown first");
    }
}

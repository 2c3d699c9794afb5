//! Chaincode events as the programs see them, and [`open_beside`], which makes a stream usable
//! the moment it is asked for.

use std::future::Future;
use std::pin::Pin;
use tokio_stream::{Stream, StreamExt};

/// A committed chaincode event of one chaincode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LedgerEvent {
    pub block: u64,
    pub tx_id: String,
    pub chaincode: String,
    pub name: String,
    pub payload: Vec<u8>,
}

/// Events in ledger order; the stream ends when the connection is lost (reopen it from the
/// checkpoint).
pub type EventStream = Pin<Box<dyn Stream<Item = LedgerEvent> + Send>>;

/// A stream at once, whatever `opening` costs. The Fabric Gateway (fabric-gateway 0.1.1) answers
/// a chaincode-events request only with the first event, so on a quiet network awaiting the
/// opening would stall whatever comes after it (a start-up sweep, a reconcile, a submission).
/// `opening` runs in a task of its own; its events follow once it opens. If it fails, the error
/// is logged as `what`'s and the stream ends, as a lost connection ends it.
pub fn open_beside<E: std::fmt::Display + Send + 'static>(
    what: String,
    opening: impl Future<Output = Result<EventStream, E>> + Send + 'static,
) -> EventStream {
    let (tx, rx) = tokio::sync::mpsc::channel(64);
    tokio::spawn(async move {
        let opened = tokio::select! {
            opened = opening => opened,
            () = tx.closed() => return,
        };
        let mut events = match opened {
            Ok(events) => events,
            Err(e) => {
                tracing::warn!(stream = %what, error = %e, "cannot open the event stream");
                return;
            }
        };
        loop {
            let event = tokio::select! {
                event = events.next() => event,
                () = tx.closed() => return,
            };
            let Some(event) = event else { return };
            if tx.send(event).await.is_err() {
                return;
            }
        }
    });
    Box::pin(tokio_stream::wrappers::ReceiverStream::new(rx))
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_api::{events, ORACLE_CHAINCODE};
    use std::time::Duration;

    fn event(n: u64) -> LedgerEvent {
        LedgerEvent {
            block: n,
            tx_id: format!("tx{n}"),
            chaincode: ORACLE_CHAINCODE.into(),
            name: events::INTENT_SUBMITTED.into(),
            payload: Vec::new(),
        }
    }

    #[tokio::test]
    async fn the_stream_is_there_before_its_opening_completes() {
        let (open, opened) = tokio::sync::oneshot::channel::<()>();
        let mut stream = open_beside("test".into(), async move {
            // Like the Gateway: the opening completes only when the first event exists.
            opened.await.unwrap();
            Ok::<EventStream, String>(Box::pin(tokio_stream::iter([event(1), event(2)])))
        });
        let nothing_yet = tokio::time::timeout(Duration::from_millis(50), stream.next()).await;
        assert!(
            nothing_yet.is_err(),
            "an event before the opening completed"
        );
        open.send(()).unwrap();
        assert_eq!(stream.next().await, Some(event(1)));
        assert_eq!(stream.next().await, Some(event(2)));
        assert_eq!(stream.next().await, None, "the stream ends with its source");
    }

    #[tokio::test]
    async fn a_failed_opening_ends_the_stream() {
        let mut stream = open_beside("test".into(), async { Err::<EventStream, _>("refused") });
        assert_eq!(stream.next().await, None);
    }
}

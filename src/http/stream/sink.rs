//! Where a stream's events go. Both transports bound what a stream may hold: a response
//! body gets events through a channel of `buffer_events` (plus one slot kept free, so
//! that an `abort` always fits even when the consumer has stopped reading); a WebSocket
//! gets them written onto the socket, each write bounded by the same lag deadline.

use super::event::{Encoding, Event};
use axum::body::Bytes;
use axum::extract::ws::{CloseFrame, Message, WebSocket, close_code};
use futures_util::SinkExt as _;
use futures_util::stream::SplitSink;
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::{Instant, timeout_at};

/// Why an event could not be handed over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SendError {
    /// The consumer is gone.
    Gone,
    /// The consumer did not take it before the deadline.
    Stalled,
}

/// A stream's transport.
pub enum Sink {
    /// An SSE or NDJSON response body.
    Body {
        /// Into the body; capacity `buffer_events + 1`.
        tx: mpsc::Sender<Bytes>,
        /// How events are written.
        encoding: Encoding,
    },
    /// A WebSocket, one text message per event.
    Socket(SplitSink<WebSocket, Message>),
}

impl Sink {
    /// Hands `event` over, waiting at most until `deadline` for room.
    pub async fn send(&mut self, event: &Event, deadline: Instant) -> Result<(), SendError> {
        match self {
            Sink::Body { tx, encoding } => {
                // Two free slots: one for this event, one kept for a final abort.
                let permits = timeout_at(deadline, tx.reserve_many(2))
                    .await
                    .map_err(|_| SendError::Stalled)?
                    .map_err(|_| SendError::Gone)?;
                if let Some(permit) = permits.into_iter().next() {
                    permit.send(event.encode(*encoding));
                }
                Ok(())
            }
            Sink::Socket(ws) => {
                let message = Message::Text(event.to_json().into());
                timeout_at(deadline, ws.send(message))
                    .await
                    .map_err(|_| SendError::Stalled)?
                    .map_err(|_| SendError::Gone)
            }
        }
    }

    /// Resolves when the consumer has gone (a body that was dropped); a socket's reader
    /// reports that instead.
    pub async fn closed(&self) {
        match self {
            Sink::Body { tx, .. } => tx.closed().await,
            Sink::Socket(_) => std::future::pending().await,
        }
    }

    /// Sends the last event (if any) without waiting for a stalled consumer, then
    /// closes: the body ends once read; the socket gets a close frame.
    pub async fn finish(mut self, last: Option<&Event>, patience: Duration) {
        match &mut self {
            Sink::Body { tx, encoding } => {
                if let Some(ev) = last {
                    // The kept slot: this cannot be full unless the body is gone.
                    let _ = tx.try_send(ev.encode(*encoding));
                }
            }
            Sink::Socket(ws) => {
                let deadline = Instant::now() + patience;
                if let Some(ev) = last {
                    let message = Message::Text(ev.to_json().into());
                    let _ = timeout_at(deadline, ws.send(message)).await;
                }
                let close = Message::Close(Some(CloseFrame {
                    code: close_code::NORMAL,
                    reason: "".into(),
                }));
                let _ = timeout_at(deadline, ws.send(close)).await;
            }
        }
    }
}

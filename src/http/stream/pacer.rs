//! Sub-millisecond wake-ups for realtime streams.
//!
//! tokio's timer works in whole milliseconds: a sleep ends on the first tick after its
//! deadline, 0–1 ms late before the wake-up itself, which alone would use up a 1 ms
//! jitter budget. One pacer thread per server instead sleeps to the earliest deadline on
//! the OS's high-resolution timer (with a 1 µs timer slack on Linux) and wakes the stream
//! tasks whose time has come.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::{Arc, Condvar, Mutex};
use std::task::{Context, Poll, Waker};
use std::time::Instant;

struct Entry {
    at: Instant,
    waker: Waker,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.at == other.at
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Reversed: the heap's top is the earliest deadline.
    fn cmp(&self, other: &Self) -> Ordering {
        other.at.cmp(&self.at)
    }
}

#[derive(Default)]
struct Shared {
    queue: Mutex<BinaryHeap<Entry>>,
    changed: Condvar,
    stopped: AtomicBool,
}

/// Handle to the pacer thread; the thread stops when the last handle is dropped.
#[derive(Clone)]
pub struct Pacer {
    shared: Arc<Shared>,
    _owner: Arc<StopOnDrop>,
}

struct StopOnDrop(Arc<Shared>);

impl Drop for StopOnDrop {
    fn drop(&mut self) {
        self.0.stopped.store(true, AtomicOrdering::Relaxed);
        self.0.changed.notify_all();
    }
}

impl Pacer {
    /// Starts the pacer thread.
    pub fn start() -> std::io::Result<Self> {
        let shared = Arc::new(Shared::default());
        let worker = shared.clone();
        std::thread::Builder::new()
            .name("basplan-pacer".into())
            .spawn(move || run(&worker))?;
        Ok(Self {
            _owner: Arc::new(StopOnDrop(shared.clone())),
            shared,
        })
    }

    /// A future that is ready at `at`.
    pub fn sleep_until(&self, at: Instant) -> Sleep {
        Sleep {
            at,
            shared: self.shared.clone(),
        }
    }
}

/// Ready at its deadline; see [`Pacer::sleep_until`].
pub struct Sleep {
    at: Instant,
    shared: Arc<Shared>,
}

impl Future for Sleep {
    type Output = ();

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<()> {
        if Instant::now() >= self.at {
            return Poll::Ready(());
        }
        let Ok(mut queue) = self.shared.queue.lock() else {
            // A poisoned queue cannot wake anyone: do not wait for it.
            return Poll::Ready(());
        };
        let earliest = queue.peek().is_none_or(|top| self.at < top.at);
        queue.push(Entry {
            at: self.at,
            waker: cx.waker().clone(),
        });
        drop(queue);
        if earliest {
            self.shared.changed.notify_one();
        }
        Poll::Pending
    }
}

fn run(shared: &Shared) {
    #[cfg(target_os = "linux")]
    let _ = rustix::thread::set_current_timer_slack(std::num::NonZeroU64::new(1_000));
    let Ok(mut queue) = shared.queue.lock() else {
        return;
    };
    let mut due = Vec::new();
    loop {
        if shared.stopped.load(AtomicOrdering::Relaxed) {
            return;
        }
        let now = Instant::now();
        while queue.peek().is_some_and(|top| top.at <= now) {
            if let Some(e) = queue.pop() {
                due.push(e.waker);
            }
        }
        if !due.is_empty() {
            drop(queue);
            for w in due.drain(..) {
                w.wake();
            }
            queue = match shared.queue.lock() {
                Ok(q) => q,
                Err(_) => return,
            };
            continue;
        }
        let wait = queue.peek().map(|top| top.at - now);
        queue = match wait {
            Some(d) => match shared.changed.wait_timeout(queue, d) {
                Ok((q, _)) => q,
                Err(_) => return,
            },
            None => match shared.changed.wait(queue) {
                Ok(q) => q,
                Err(_) => return,
            },
        };
    }
}

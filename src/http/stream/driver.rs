//! The one loop behind every stream: ask [`schedule::decide`](super::schedule::decide)
//! what to do with the next batch, then do it: wait (for the plan, the gateway, a send
//! time, a heartbeat or shutdown), or build the batch through the core cursor (whose last
//! check stops any setpoint that breaks a limit) and hand it to the sink within its
//! deadline. Every way out other than `end` is an explicit `abort` with a reason:
//! shutdown, a failed check, a consumer too slow, a setpoint that would be late, a
//! `stop`, or a plan that failed.

use super::event::{AbortReason, Event, StreamHeader};
use super::pacer::Pacer;
use super::schedule::{Batch, Flow, Rules, Step, decide};
use super::sink::{SendError, Sink};
use super::{StreamConfig, StreamOptions};
use crate::Trajectory;
use crate::http::metrics::{GaugeGuard, Metrics};
use crate::setpoints::{Cursor, GrowingSamples, Samples};
use std::sync::Arc;
use tokio::sync::{OwnedSemaphorePermit, mpsc, watch};
use tokio::time::{Instant, sleep_until};
use tokio_util::task::AbortOnDropHandle;

/// What a plan-as-you-stream's solve sends to its stream.
#[derive(Debug)]
pub enum Feed {
    /// One accepted sample: its joints, then the velocity limit in force.
    Sample(Vec<f64>),
    /// The plan is done (and stored), or failed with this reason.
    Done(Result<(), String>),
}

/// A message from the gateway (WebSocket).
#[derive(Debug)]
pub enum Control {
    /// Every setpoint up to this one arrived.
    Ack(u64),
    /// Stop advancing.
    Hold,
    /// Advance again, paced from now.
    Resume,
    /// End the stream.
    Stop,
    /// A message that is not one of the above.
    Invalid(String),
}

/// Where the setpoints come from.
pub enum Source {
    /// A stored plan, shared with the store: a stream holds no copy of it.
    Stored(Arc<Trajectory>),
    /// A plan still being solved.
    Live {
        /// Samples so far (boxed: the motion builder is large next to an `Arc`).
        samples: Box<GrowingSamples>,
        /// From the solve.
        feed: mpsc::UnboundedReceiver<Feed>,
        /// Whether the plan is done and stored.
        finished: bool,
        /// The solve, stopped if the stream ends first.
        _solve: AbortOnDropHandle<()>,
    },
}

impl Source {
    fn samples(&self) -> &dyn SamplesRef {
        match self {
            Source::Stored(t) => t.as_ref(),
            Source::Live { samples, .. } => samples.as_ref(),
        }
    }

    /// Whether the setpoints up to `last` can be built. A live plan's final setpoint
    /// waits until the plan is stored, so that its id resolves once `end` arrives.
    fn is_ready(&self, cursor: &Cursor, last: u64) -> bool {
        let finished = match self {
            Source::Stored(_) => true,
            Source::Live { finished, .. } => *finished,
        };
        (finished || last < cursor.grid().last_seq()) && self.samples().ready(cursor, last)
    }

    async fn recv(&mut self) -> Option<Feed> {
        match self {
            Source::Stored(_) => std::future::pending().await,
            Source::Live { feed, .. } => feed.recv().await,
        }
    }
}

/// Object-safe view of [`Samples`] for the two sources.
trait SamplesRef {
    fn ready(&self, cursor: &Cursor, seq: u64) -> bool;
    fn advance(&self, cursor: &mut Cursor) -> Result<crate::setpoints::Setpoint, String>;
}

impl<S: Samples> SamplesRef for S {
    fn ready(&self, cursor: &Cursor, seq: u64) -> bool {
        cursor.is_ready(seq, self)
    }
    fn advance(&self, cursor: &mut Cursor) -> Result<crate::setpoints::Setpoint, String> {
        cursor.advance(self).map_err(|f| f.detail)
    }
}

/// The transport side of a stream.
pub struct Io {
    /// Where events go.
    pub sink: Sink,
    /// Messages from the gateway; `None` for SSE and NDJSON.
    pub controls: Option<mpsc::Receiver<Control>>,
    /// Raised when the server shuts down.
    pub shutdown: watch::Receiver<bool>,
}

/// Why the loop stopped before `end`.
enum Stop {
    Abort(AbortReason, String),
    Gone,
}

/// What woke the loop.
enum Wake {
    Shutdown,
    Gone,
    Control(Option<Control>),
    Feed(Option<Feed>),
    Timer,
    Beat,
}

/// What a stream holds while it is open: its slot among the open streams and its place
/// in the open-stream gauge, both given back when it ends.
pub struct Open {
    /// The slot (`--max-streams`).
    pub _slot: OwnedSemaphorePermit,
    /// The gauge.
    pub _gauge: GaugeGuard,
}

/// One stream, ready to run.
pub struct Stream {
    /// Setpoints, checked.
    pub cursor: Cursor,
    /// Samples.
    pub source: Source,
    /// Sent first.
    pub header: StreamHeader,
    /// Client options.
    pub options: StreamOptions,
    /// Server bounds.
    pub config: StreamConfig,
    /// Counters.
    pub metrics: Arc<Metrics>,
    /// Held until the stream ends.
    pub open: Open,
    /// Precise wake-ups for send times.
    pub pacer: Pacer,
}

impl Stream {
    /// Runs the stream to its `end` or `abort`, then closes the transport.
    pub async fn run(mut self, io: Io) {
        let mut flow = Flow::default();
        let Io {
            mut sink,
            mut controls,
            mut shutdown,
        } = io;
        let outcome = self
            .drive(&mut flow, &mut sink, &mut controls, &mut shutdown)
            .await;
        let (how, last) = match outcome {
            Ok(()) => ("end", None),
            Err(Stop::Gone) => ("consumer_gone", None),
            Err(Stop::Abort(reason, detail)) => {
                tracing::warn!(plan = %self.header.plan_id, reason = reason.as_str(), %detail, "stream aborted");
                let event = Event::Abort {
                    seq: flow.sent_last,
                    reason,
                    detail,
                };
                (reason.as_str(), Some(event))
            }
        };
        sink.finish(last.as_ref(), self.config.max_lag).await;
        self.metrics.stream_ended(how);
        drop(self.open);
    }

    /// The next batch the cursor would build.
    fn next_batch(&self) -> Batch {
        let first = self.cursor.next_seq();
        let last_seq = self.cursor.grid().last_seq();
        let count = if first == last_seq {
            1
        } else {
            self.options.batch.min(last_seq - first)
        };
        Batch {
            first,
            count,
            t_first: self.cursor.grid().time(first),
            ready: self.source.is_ready(&self.cursor, first + count - 1),
        }
    }

    async fn drive(
        &mut self,
        flow: &mut Flow,
        sink: &mut Sink,
        controls: &mut Option<mpsc::Receiver<Control>>,
        shutdown: &mut watch::Receiver<bool>,
    ) -> Result<(), Stop> {
        let lag = self.config.max_lag;
        // Only a WebSocket gateway acknowledges setpoints. Over SSE and NDJSON nothing
        // would ever empty the window, so a stream past its size would stop mid-motion;
        // there the transport's flow control paces the consumer, and the lag bound
        // faults one that stops taking events.
        let mut options = self.options;
        if controls.is_none() {
            options.window = u64::MAX;
        }
        let rules = Rules {
            options,
            max_lag: lag,
            max_hold: self.config.max_hold,
            first_of_connection: self.cursor.next_seq(),
        };
        // A stored plan's stream starts its clock with its header; a live one with its
        // first batch.
        let first = self.next_batch();
        if first.ready {
            flow.anchor = Some((Instant::now(), first.t_first));
        }
        send(
            sink,
            &Event::Header(Box::new(self.header.clone())),
            Instant::now() + lag,
        )
        .await?;
        let mut next_beat = Instant::now() + self.config.heartbeat;
        while !self.cursor.is_done() {
            let batch = self.next_batch();
            let now = Instant::now();
            let wake_at = match decide(flow, batch, &rules, now) {
                Step::Send { deadline } => {
                    self.send_batch(sink, flow, batch.count, deadline).await?;
                    next_beat = Instant::now() + self.config.heartbeat;
                    continue;
                }
                Step::Abort(reason, detail) => return Err(Stop::Abort(reason, detail)),
                Step::Wait { until } => until,
            };
            let wake = tokio::select! {
                biased;
                _ = shutdown.wait_for(|&s| s) => Wake::Shutdown,
                () = sink.closed() => Wake::Gone,
                c = recv_control(controls) => Wake::Control(c),
                f = self.source.recv(), if !batch.ready => Wake::Feed(f),
                () = self.pacer.sleep_until(wake_at.unwrap_or(now).into_std()), if wake_at.is_some() => Wake::Timer,
                () = sleep_until(next_beat) => Wake::Beat,
            };
            match wake {
                Wake::Shutdown => {
                    return Err(Stop::Abort(
                        AbortReason::Shutdown,
                        "the server is shutting down".into(),
                    ));
                }
                Wake::Gone | Wake::Control(None) => return Err(Stop::Gone),
                Wake::Control(Some(c)) => self.control(c, sink, flow).await?,
                Wake::Feed(f) => self.feed(f)?,
                Wake::Timer => {}
                Wake::Beat => {
                    next_beat = Instant::now() + self.config.heartbeat;
                    send(sink, &Event::Heartbeat, Instant::now() + lag).await?;
                }
            }
        }
        Ok(())
    }

    /// Builds the next `count` setpoints (each checked) and sends them as one event.
    async fn send_batch(
        &mut self,
        sink: &mut Sink,
        flow: &mut Flow,
        count: u64,
        deadline: Instant,
    ) -> Result<(), Stop> {
        let samples = self.source.samples();
        let mut setpoints = Vec::with_capacity(count as usize);
        for _ in 0..count {
            let sp = samples
                .advance(&mut self.cursor)
                .map_err(|detail| Stop::Abort(AbortReason::Limit, detail))?;
            setpoints.push(sp);
        }
        let seq = self.cursor.next_seq() - 1;
        let event = if self.cursor.is_done() {
            Event::End {
                seq,
                setpoint: setpoints.pop().ok_or(Stop::Gone)?,
            }
        } else {
            Event::Setpoints { seq, setpoints }
        };
        send(sink, &event, deadline).await?;
        self.metrics.setpoints_sent(count);
        flow.sent_last = Some(seq);
        flow.pending_since = None;
        Ok(())
    }

    async fn control(&mut self, c: Control, sink: &mut Sink, flow: &mut Flow) -> Result<(), Stop> {
        let deadline = Instant::now() + self.config.max_lag;
        let reply = match c {
            Control::Ack(seq) => match flow.sent_last {
                Some(sent) if seq <= sent => {
                    flow.acked = Some(flow.acked.map_or(seq, |a| a.max(seq)));
                    None
                }
                _ => Some(Event::Error {
                    detail: format!(
                        "ack {seq} is past the last setpoint sent ({})",
                        flow.sent_last.map_or("none".into(), |s| s.to_string())
                    ),
                }),
            },
            Control::Hold => {
                flow.held_since.get_or_insert_with(Instant::now);
                Some(Event::Held {
                    seq: flow.sent_last,
                })
            }
            Control::Resume if flow.held_since.is_some() => {
                flow.held_since = None;
                flow.anchor = None;
                flow.pending_since = None;
                Some(Event::Resumed {
                    seq: flow.sent_last,
                })
            }
            Control::Resume => Some(Event::Error {
                detail: "resume without hold".into(),
            }),
            Control::Stop => {
                return Err(Stop::Abort(
                    AbortReason::Stopped,
                    "the client sent stop".into(),
                ));
            }
            Control::Invalid(detail) => Some(Event::Error { detail }),
        };
        match reply {
            Some(ev) => send(sink, &ev, deadline).await,
            None => Ok(()),
        }
    }

    fn feed(&mut self, f: Option<Feed>) -> Result<(), Stop> {
        let Source::Live {
            samples, finished, ..
        } = &mut self.source
        else {
            return Ok(());
        };
        match f {
            Some(Feed::Sample(v)) => {
                let (joints, limit) = v.split_at(v.len() / 2);
                samples.push(joints, limit);
                Ok(())
            }
            Some(Feed::Done(Ok(()))) => {
                *finished = true;
                Ok(())
            }
            Some(Feed::Done(Err(detail))) => Err(Stop::Abort(AbortReason::PlanFailed, detail)),
            None if *finished => Ok(()),
            None => Err(Stop::Abort(
                AbortReason::PlanFailed,
                "the plan stopped without a result".into(),
            )),
        }
    }
}

async fn send(sink: &mut Sink, event: &Event, deadline: Instant) -> Result<(), Stop> {
    sink.send(event, deadline).await.map_err(|e| match e {
        SendError::Gone => Stop::Gone,
        SendError::Stalled => Stop::Abort(
            AbortReason::TooSlow,
            "the consumer did not take events within the lag bound".into(),
        ),
    })
}

async fn recv_control(controls: &mut Option<mpsc::Receiver<Control>>) -> Option<Control> {
    match controls {
        Some(rx) => rx.recv().await,
        None => std::future::pending().await,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::stream::Pace;
    use crate::http::stream::event::{Encoding, Units};
    use crate::motion::MotionSpec;
    use crate::robot::Unit;
    use crate::setpoints::{Grid, Guard};
    use serde_json::Value;
    use std::time::Duration;
    use tokio::sync::Semaphore;

    /// One joint at 0.5 rad/s (limit 1 rad/s), Ts = 0.1 s, 11 samples; the motion's
    /// state at sample `jump` corrupted by 0.5 rad: a step no limit allows.
    fn trajectory(jump: usize) -> Arc<Trajectory> {
        let samples: Vec<Vec<f64>> = (0..11).map(|k| vec![0.05 * k as f64]).collect();
        let mut t = Trajectory::of_joints(&samples, 0.1, 1.0);
        if jump < 11 {
            let q = t.state(jump).q[0];
            t.corrupt_state(jump, 0, q + 0.5);
        }
        Arc::new(t)
    }

    fn options(pace: Pace, lead_ms: u64) -> StreamOptions {
        StreamOptions {
            interval: None,
            batch: 1,
            pace,
            lead: Duration::from_millis(lead_ms),
            window: u64::MAX,
            after: None,
        }
    }

    /// Names for `dof` test joints.
    fn names(dof: usize) -> Vec<String> {
        (1..=dof).map(|i| format!("j{i}")).collect()
    }

    fn stream(source: Source, spec: &MotionSpec, grid: Grid, options: StreamOptions) -> Stream {
        let metrics = Arc::new(Metrics::new().expect("metrics"));
        Stream {
            cursor: Cursor::new(grid, Guard::new(spec.clone(), &names(spec.dof())), None),
            source,
            header: StreamHeader {
                plan_id: "p".into(),
                robot: "test".into(),
                joint_names: vec!["J1".into()],
                units: Units::of_joints(&[Unit::Rad]),
                interval: grid.interval(),
                sample_interval: 0.1,
                setpoints: grid.len(),
                rest_from: grid.rest_from(),
                max_accelerations: spec.acceleration.clone(),
                max_jerks: spec.jerk.clone(),
                first_seq: 0,
                batch: 1,
                pace: options.pace,
                lead: options.lead.as_secs_f64(),
                window: None,
                warnings: Vec::new(),
            },
            options,
            config: StreamConfig::default(),
            open: Open {
                _slot: Arc::new(Semaphore::new(1))
                    .try_acquire_owned()
                    .expect("slot"),
                _gauge: metrics.stream_open(),
            },
            metrics,
            pacer: Pacer::start().expect("pacer"),
        }
    }

    /// Runs `stream` into an NDJSON body and returns its events.
    async fn events(stream: Stream) -> Vec<Value> {
        let (tx, mut rx) = mpsc::channel(64);
        let (_shutdown_tx, shutdown) = watch::channel(false);
        let io = Io {
            sink: Sink::Body {
                tx,
                encoding: Encoding::Ndjson,
            },
            controls: None,
            shutdown,
        };
        let run = tokio::spawn(stream.run(io));
        let mut out = Vec::new();
        while let Some(bytes) = rx.recv().await {
            out.push(serde_json::from_slice(&bytes).expect("JSON line"));
        }
        run.await.expect("driver");
        out
    }

    #[tokio::test]
    async fn an_injected_fault_aborts_before_the_bad_setpoint_is_sent() {
        let traj = trajectory(6);
        let spec = traj.motion().clone();
        let grid = Grid::new(&spec, 0.1);
        let evs = events(stream(
            Source::Stored(traj),
            &spec,
            grid,
            options(Pace::Asap, 100),
        ))
        .await;
        let sent: Vec<u64> = evs
            .iter()
            .filter(|e| e["type"] == "setpoints")
            .map(|e| e["seq"].as_u64().expect("seq"))
            .collect();
        assert_eq!(sent, vec![0, 1, 2, 3, 4, 5]);
        let last = evs.last().expect("abort");
        assert_eq!(last["type"], "abort");
        assert_eq!(last["reason"], "limit");
        assert_eq!(last["seq"], 5);
        let detail = last["detail"].as_str().expect("detail");
        // The joint by its name, as the robot names it.
        assert!(detail.contains("setpoint 6: joint j1"), "{detail}");
    }

    #[tokio::test]
    async fn a_plan_behind_real_time_aborts_as_late() {
        let (feed_tx, feed) = mpsc::unbounded_channel();
        // Sample 0 only; the solve then never delivers another one.
        feed_tx.send(Feed::Sample(vec![0.0, 1.0])).expect("feed");
        let idle = AbortOnDropHandle::new(tokio::spawn(std::future::pending::<()>()));
        let spec = trajectory(11).motion().clone();
        let source = Source::Live {
            samples: Box::new(GrowingSamples::new(spec.clone())),
            feed,
            finished: false,
            _solve: idle,
        };
        let grid = Grid::new(&spec, 0.1);
        let evs = events(stream(source, &spec, grid, options(Pace::Realtime, 20))).await;
        assert_eq!(evs[1]["type"], "setpoints");
        assert_eq!(evs[1]["seq"], 0);
        let last = evs.last().expect("abort");
        assert_eq!(last["reason"], "late", "{last}");
        assert!(
            last["detail"]
                .as_str()
                .expect("detail")
                .contains("behind real time")
        );
        drop(feed_tx);
    }
}

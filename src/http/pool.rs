//! Solves (and comparisons) off the async runtime. A solve is CPU work of milliseconds to minutes; run on
//! the runtime's threads it would stall every other connection. Each solve takes a
//! permit (the worker count) or is refused at once with 503, so a burst never queues
//! without bound; it then runs on the blocking pool while the handler awaits it.
//!
//! The handler future owns a [`CancelOnDrop`]. When the client disconnects, hyper drops
//! that future; when the time limit passes, the timeout drops the wait. Either way the
//! guard raises the planner's cancellation flag and the solve stops within one sample,
//! freeing its worker.

use super::metrics::Metrics;
use crate::{PlanError, Task, Trajectory};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Why a solve produced no trajectory.
#[derive(Debug)]
pub enum SolveError {
    /// Every worker is busy.
    Busy {
        /// The worker count.
        workers: usize,
    },
    /// The solve ran past the time limit and was stopped.
    TimedOut(Duration),
    /// Shutdown or cancellation stopped it.
    Cancelled,
    /// The solve thread panicked or produced a non-finite number: a bug.
    Internal(String),
}

/// A bounded set of solve workers.
#[derive(Debug)]
pub struct SolvePool {
    permits: Arc<Semaphore>,
    workers: usize,
    timeout: Duration,
    metrics: Arc<Metrics>,
}

/// Raises the flag when dropped, i.e. when nobody waits for the solve any more.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl SolvePool {
    /// A pool of `workers` concurrent solves, each stopped after `timeout`.
    pub fn new(workers: usize, timeout: Duration, metrics: Arc<Metrics>) -> Self {
        Self {
            permits: Arc::new(Semaphore::new(workers)),
            workers,
            timeout,
            metrics,
        }
    }

    /// Whether a solve would be accepted now.
    pub fn has_capacity(&self) -> bool {
        self.permits.available_permits() > 0
    }

    /// Takes a worker for a job to be started later, or refuses at once when all are
    /// busy: a handler that must answer before the work starts (a stream) reserves first.
    pub fn reserve(&self) -> Result<Reservation, SolveError> {
        let Ok(permit) = self.permits.clone().try_acquire_owned() else {
            self.metrics.solve_rejected();
            return Err(SolveError::Busy {
                workers: self.workers,
            });
        };
        Ok(Reservation {
            permit,
            timeout: self.timeout,
            metrics: self.metrics.clone(),
        })
    }

    /// Plans `task` on a worker, or refuses at once when all are busy, then runs `finish`
    /// on the finished trajectory on the same thread: rendering a long plan is CPU work
    /// too, and doing it there saves a second trip through the blocking pool.
    pub async fn solve<R: Send + 'static>(
        &self,
        task: Task,
        finish: impl FnOnce(Trajectory) -> R + Send + 'static,
    ) -> Result<R, SolveError> {
        self.reserve()?.solve(task, |_, _| {}, finish).await
    }

    /// Runs any cancellable CPU job on a worker, or refuses at once when all are busy.
    /// The job must watch the flag: it is raised when nobody waits for the result.
    pub async fn run<R: Send + 'static>(
        &self,
        job: impl FnOnce(&AtomicBool) -> Result<R, SolveError> + Send + 'static,
    ) -> Result<R, SolveError> {
        self.reserve()?.run(job).await
    }
}

/// A worker taken from the pool and not yet used; dropping it frees the worker.
#[derive(Debug)]
pub struct Reservation {
    permit: OwnedSemaphorePermit,
    timeout: Duration,
    metrics: Arc<Metrics>,
}

impl Reservation {
    /// Plans `task` on this worker, calling `on_sample` for each accepted sample, then
    /// `finish` on the trajectory; a non-finite plan is an internal error, never output.
    pub async fn solve<R: Send + 'static>(
        self,
        task: Task,
        mut on_sample: impl FnMut(&[f64], &[f64]) + Send + 'static,
        finish: impl FnOnce(Trajectory) -> R + Send + 'static,
    ) -> Result<R, SolveError> {
        let metrics = self.metrics.clone();
        self.run(move |flag| {
            let started = Instant::now();
            match crate::plan_with(&task, flag, &mut on_sample) {
                Ok(traj) if !traj.is_finite() => Err(SolveError::Internal(
                    "the plan holds a non-finite number".into(),
                )),
                Ok(traj) => {
                    metrics.record_solve(started.elapsed());
                    Ok(finish(traj))
                }
                Err(PlanError::Cancelled) => Err(SolveError::Cancelled),
            }
        })
        .await
    }

    /// Runs a cancellable CPU job on this worker, stopped at the pool's time limit.
    pub async fn run<R: Send + 'static>(
        self,
        job: impl FnOnce(&AtomicBool) -> Result<R, SolveError> + Send + 'static,
    ) -> Result<R, SolveError> {
        let Self {
            permit,
            timeout,
            metrics,
        } = self;
        let flag = Arc::new(AtomicBool::new(false));
        let guard = CancelOnDrop(flag.clone());
        let span = tracing::Span::current();
        let job_metrics = metrics.clone();
        let handle = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let _span = span.enter();
            let running = job_metrics.solve_running();
            let result = job(&flag);
            drop(running);
            if matches!(result, Err(SolveError::Cancelled)) {
                job_metrics.solve_cancelled();
            }
            result
        });
        let outcome = tokio::time::timeout(timeout, handle).await;
        drop(guard);
        match outcome {
            Err(_) => {
                metrics.solve_timed_out();
                Err(SolveError::TimedOut(timeout))
            }
            Ok(Err(join)) => Err(SolveError::Internal(format!("the solve failed: {join}"))),
            Ok(Ok(result)) => result,
        }
    }
}

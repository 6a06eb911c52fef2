//! Solves (and comparisons) off the async runtime. A solve is CPU work of milliseconds to minutes; run on
//! the runtime's threads it would stall every other connection. Each solve takes a
//! permit (the worker count) and runs on the blocking pool while the handler awaits it.
//! When every worker is busy, a plan or a comparison waits in a bounded queue (`queue`
//! places, first come first served) and the worker that finishes a job takes the next
//! one from the queue on the same thread, so a loaded server never idles between jobs
//! for a wake-up; past the queue it is refused at once with 503, so a burst never queues
//! without bound. A stream, which must answer before its work starts, never queues.
//!
//! The handler future owns a [`CancelOnDrop`]. When the client disconnects, hyper drops
//! that future; when the time limit passes (counted from the request, its wait in the
//! queue included), the timeout drops the wait. Either way the guard raises the
//! planner's cancellation flag and the solve stops within one sample (a queued one as
//! soon as a worker takes it), freeing its worker.

use super::metrics::Metrics;
use crate::{PlanError, Task, Trajectory};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Why a solve produced no trajectory.
#[derive(Debug)]
pub enum SolveError {
    /// Every worker is busy, and the queue full when the job may queue.
    Busy {
        /// The worker count.
        workers: usize,
        /// The queue's places, for a job that may queue (not a stream).
        queue: Option<usize>,
    },
    /// The solve ran past the time limit and was stopped.
    TimedOut(Duration),
    /// Shutdown or cancellation stopped it.
    Cancelled,
    /// The solve thread panicked or produced a non-finite number: a bug.
    Internal(String),
}

/// A bounded set of solve workers, and a bounded queue of jobs waiting for one.
#[derive(Debug)]
pub struct SolvePool {
    permits: Arc<Semaphore>,
    queue: Arc<Queue>,
    workers: usize,
    timeout: Duration,
    metrics: Arc<Metrics>,
}

/// A job waiting for a worker: it runs the job on the calling thread and returns the
/// sending of its result.
type Queued = Box<dyn FnOnce() -> Reply + Send>;
/// Sends a finished job's result to whoever waits for it.
type Reply = Box<dyn FnOnce() + Send>;

/// The jobs waiting for a worker. Its lock is held whenever a worker's permit is taken
/// from the queue's side or given back, so a job is queued only while every permit is
/// out, and a worker gives its permit back only when the queue is empty: no job waits
/// while a worker is free.
struct Queue {
    jobs: Mutex<VecDeque<Queued>>,
    places: usize,
}

impl std::fmt::Debug for Queue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Queue")
            .field("places", &self.places)
            .finish()
    }
}

impl Queue {
    fn jobs(&self) -> std::sync::MutexGuard<'_, VecDeque<Queued>> {
        // A job never runs under the lock, so a poisoned lock still holds a sound queue.
        self.jobs.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// On a worker that has finished a job: takes the next queued job (or, when there is
    /// none, gives the permit back), then sends the finished job's `reply`, then runs
    /// the next job and does the same, until the queue is empty. The next job is taken
    /// before the reply goes out, so that a client answered at once and asking again
    /// finds the place that job left in the queue.
    fn work(&self, permit: OwnedSemaphorePermit, mut reply: Reply) {
        let mut permit = Some(permit);
        loop {
            let next = {
                let mut jobs = self.jobs();
                let next = jobs.pop_front();
                if next.is_none() {
                    drop(permit.take());
                }
                next
            };
            reply();
            let Some(job) = next else {
                return;
            };
            // Each queued job catches its own panic (`run_job`); this is belt and
            // braces, so that the worker always goes on and frees its permit.
            reply = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job))
                .unwrap_or_else(|_| Box::new(|| {}));
        }
    }
}

/// Raises the flag when dropped, i.e. when nobody waits for the solve any more.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl SolvePool {
    /// A pool of `workers` concurrent solves and `queue` places for jobs waiting for one,
    /// each stopped `timeout` after it was asked for.
    pub fn new(workers: usize, queue: usize, timeout: Duration, metrics: Arc<Metrics>) -> Self {
        Self {
            permits: Arc::new(Semaphore::new(workers)),
            queue: Arc::new(Queue {
                jobs: Mutex::default(),
                places: queue,
            }),
            workers,
            timeout,
            metrics,
        }
    }

    /// Whether a solve would be accepted now (by a worker or a place in the queue).
    pub fn has_capacity(&self) -> bool {
        self.permits.available_permits() > 0 || self.queue.jobs().len() < self.queue.places
    }

    /// Takes a worker for a job to be started later, or refuses at once when all are
    /// busy: a handler that must answer before the work starts (a stream) reserves first.
    pub fn reserve(&self) -> Result<Reservation, SolveError> {
        let Ok(permit) = self.permits.clone().try_acquire_owned() else {
            self.metrics.solve_rejected();
            return Err(SolveError::Busy {
                workers: self.workers,
                queue: None,
            });
        };
        Ok(self.reservation(permit))
    }

    fn reservation(&self, permit: OwnedSemaphorePermit) -> Reservation {
        Reservation {
            permit: Some(permit),
            queue: self.queue.clone(),
            timeout: self.timeout,
            metrics: self.metrics.clone(),
        }
    }

    /// Runs `job` on a free worker, or queues it for the next one, or refuses it at once
    /// when the queue is full too.
    async fn queued<R: Send + 'static>(
        &self,
        job: impl FnOnce(&AtomicBool) -> Result<R, SolveError> + Send + 'static,
    ) -> Result<R, SolveError> {
        let pending = {
            let mut jobs = self.queue.jobs();
            if let Ok(permit) = self.permits.clone().try_acquire_owned() {
                drop(jobs);
                return self.reservation(permit).run(job).await;
            }
            if jobs.len() >= self.queue.places {
                drop(jobs);
                self.metrics.solve_rejected();
                return Err(SolveError::Busy {
                    workers: self.workers,
                    queue: Some(self.queue.places),
                });
            }
            let (queued, pending) = package(self.metrics.clone(), job);
            jobs.push_back(queued);
            pending
        };
        pending.wait(&self.metrics, self.timeout).await
    }

    /// Plans `task` on a worker, or refuses at once when all are busy, then runs `finish`
    /// on the finished trajectory on the same thread: rendering a long plan is CPU work
    /// too, and doing it there saves a second trip through the blocking pool.
    pub async fn solve<R: Send + 'static>(
        &self,
        task: Task,
        finish: impl FnOnce(Trajectory) -> R + Send + 'static,
    ) -> Result<R, SolveError> {
        self.queued(solve_job(self.metrics.clone(), task, |_, _| {}, finish))
            .await
    }

    /// Runs any cancellable CPU job on a worker, queued like a plan when all are busy.
    /// The job must watch the flag: it is raised when nobody waits for the result.
    pub async fn run<R: Send + 'static>(
        &self,
        job: impl FnOnce(&AtomicBool) -> Result<R, SolveError> + Send + 'static,
    ) -> Result<R, SolveError> {
        self.queued(job).await
    }
}

/// The job of planning `task`, calling `on_sample` for each accepted sample, then
/// `finish` on the trajectory; a non-finite plan is an internal error, never output.
fn solve_job<R: Send + 'static>(
    metrics: Arc<Metrics>,
    task: Task,
    mut on_sample: impl FnMut(&[f64], &[f64]) + Send + 'static,
    finish: impl FnOnce(Trajectory) -> R + Send + 'static,
) -> impl FnOnce(&AtomicBool) -> Result<R, SolveError> + Send + 'static {
    move |flag| {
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
    }
}

/// Runs `job` on this thread under the running gauge; a panic is an internal error.
fn run_job<R>(
    metrics: &Metrics,
    flag: &AtomicBool,
    job: impl FnOnce(&AtomicBool) -> Result<R, SolveError>,
) -> Result<R, SolveError> {
    let running = metrics.solve_running();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(flag)))
        .unwrap_or_else(|_| Err(SolveError::Internal("the solve panicked".into())));
    drop(running);
    if matches!(result, Err(SolveError::Cancelled)) {
        metrics.solve_cancelled();
    }
    result
}

/// `job` made ready for a worker: running it (on the worker's thread, in the caller's
/// span, under its cancellation flag) returns the reply that sends its result to the
/// [`Pending`] wait.
fn package<R: Send + 'static>(
    metrics: Arc<Metrics>,
    job: impl FnOnce(&AtomicBool) -> Result<R, SolveError> + Send + 'static,
) -> (Queued, Pending<R>) {
    let (tx, rx) = tokio::sync::oneshot::channel();
    let flag = Arc::new(AtomicBool::new(false));
    let (span, job_flag) = (tracing::Span::current(), flag.clone());
    let queued: Queued = Box::new(move || {
        let result = {
            let _span = span.enter();
            run_job(&metrics, &job_flag, job)
        };
        // A result nobody waits for any more (gone or timed out) is dropped.
        Box::new(move || drop(tx.send(result)))
    });
    (
        queued,
        Pending {
            rx,
            _cancel: CancelOnDrop(flag),
        },
    )
}

/// The wait for a packaged job's result; dropping it (the client gone, or the time
/// limit passed) raises the job's cancellation flag.
struct Pending<R> {
    rx: tokio::sync::oneshot::Receiver<Result<R, SolveError>>,
    _cancel: CancelOnDrop,
}

impl<R> Pending<R> {
    /// The job's result, or a time-out after `timeout`, or an internal error when the
    /// worker dropped the job without an answer.
    async fn wait(self, metrics: &Metrics, timeout: Duration) -> Result<R, SolveError> {
        match tokio::time::timeout(timeout, self.rx).await {
            Err(_) => {
                metrics.solve_timed_out();
                Err(SolveError::TimedOut(timeout))
            }
            Ok(Err(_)) => Err(SolveError::Internal(
                "the solve failed: the worker dropped it".into(),
            )),
            Ok(Ok(result)) => result,
        }
    }
}

/// A worker taken from the pool and not yet used; dropping it frees the worker.
#[derive(Debug)]
pub struct Reservation {
    /// Taken by [`Reservation::run`]; still here when the reservation is dropped unused.
    permit: Option<OwnedSemaphorePermit>,
    queue: Arc<Queue>,
    timeout: Duration,
    metrics: Arc<Metrics>,
}

impl Reservation {
    /// Plans `task` on this worker, calling `on_sample` for each accepted sample, then
    /// `finish` on the trajectory; a non-finite plan is an internal error, never output.
    pub async fn solve<R: Send + 'static>(
        self,
        task: Task,
        on_sample: impl FnMut(&[f64], &[f64]) + Send + 'static,
        finish: impl FnOnce(Trajectory) -> R + Send + 'static,
    ) -> Result<R, SolveError> {
        let job = solve_job(self.metrics.clone(), task, on_sample, finish);
        self.run(job).await
    }

    /// Runs a cancellable CPU job on this worker, stopped at the pool's time limit; the
    /// worker then takes the queued jobs before it is freed.
    pub async fn run<R: Send + 'static>(
        mut self,
        job: impl FnOnce(&AtomicBool) -> Result<R, SolveError> + Send + 'static,
    ) -> Result<R, SolveError> {
        let (queued, pending) = package(self.metrics.clone(), job);
        let (queue, permit) = (self.queue.clone(), self.permit.take());
        tokio::task::spawn_blocking(move || {
            let reply = queued();
            match permit {
                Some(permit) => queue.work(permit, reply),
                // Not reached: only `run`, which consumes the reservation, or its drop
                // takes the permit.
                None => reply(),
            }
        });
        pending.wait(&self.metrics, self.timeout).await
    }
}

impl Drop for Reservation {
    /// An unused reservation's worker still owes the queue its jobs: it takes them on the
    /// blocking pool (never on the runtime's thread), or is simply freed when there are
    /// none.
    fn drop(&mut self) {
        let Some(permit) = self.permit.take() else {
            return;
        };
        let queue = self.queue.clone();
        let nothing: Reply = Box::new(|| {});
        match tokio::runtime::Handle::try_current() {
            Ok(runtime) if !queue.jobs().is_empty() => {
                runtime.spawn_blocking(move || queue.work(permit, nothing));
            }
            _ => queue.work(permit, nothing),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool(workers: usize, queue: usize) -> SolvePool {
        let metrics = Arc::new(Metrics::new().expect("metrics"));
        SolvePool::new(workers, queue, Duration::from_secs(10), metrics)
    }

    /// A stream's reservation dropped unused while a plan waits in the queue: the worker
    /// goes to the queued job, which runs and answers; then the worker is free again.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn an_unused_reservation_hands_its_worker_to_the_queue() {
        let pool = Arc::new(pool(1, 1));
        let reservation = pool.reserve().expect("the only worker");
        assert!(pool.reserve().is_err(), "no second worker");
        let queued = tokio::spawn({
            let pool = pool.clone();
            async move { pool.run(|_| Ok(7)).await }
        });
        // The job is in the queue, its one place taken.
        tokio::time::timeout(Duration::from_secs(10), async {
            while pool.queue.jobs().is_empty() {
                tokio::task::yield_now().await;
            }
        })
        .await
        .expect("the job was queued");
        assert!(!pool.has_capacity());
        assert!(matches!(
            pool.run(|_| Ok(0)).await,
            Err(SolveError::Busy { queue: Some(1), .. })
        ));
        drop(reservation);
        let answer = tokio::time::timeout(Duration::from_secs(10), queued)
            .await
            .expect("the queued job ran")
            .expect("task");
        assert_eq!(answer.expect("its result"), 7);
        // The worker is free once the queue is empty.
        let free = tokio::time::timeout(Duration::from_secs(10), async {
            loop {
                if let Ok(r) = pool.reserve() {
                    return r;
                }
                tokio::task::yield_now().await;
            }
        })
        .await
        .expect("the worker came back");
        drop(free);
        assert!(pool.has_capacity());
    }
}

//! Plan-as-you-stream: the solve runs on a worker and feeds the stream sample by sample;
//! the finished plan is stored under the id the stream's header announced. If the stream
//! ends first, dropping its source aborts the solve task, whose reservation then frees
//! the worker and whose cancellation flag stops the planner within one sample.

use super::driver::{Feed, Source};
use crate::Task;
use crate::http::pool::Reservation;
use crate::http::problem::Problem;
use crate::http::store::PlanStore;
use crate::motion::MotionSpec;
use crate::setpoints::GrowingSamples;
use std::sync::Arc;
use tokio::sync::mpsc;
use tokio_util::task::AbortOnDropHandle;

/// Starts solving `task` on `worker` and returns the stream source it feeds; the plan is
/// stored as `id` in `store` when done.
pub(crate) fn source(
    task: Task,
    spec: MotionSpec,
    worker: Reservation,
    store: Arc<PlanStore>,
    id: String,
) -> Source {
    let samples = GrowingSamples::new(spec);
    let (feed_tx, feed) = mpsc::unbounded_channel();
    let done_tx = feed_tx.clone();
    let solve = tokio::spawn(async move {
        let result = worker
            .solve(
                task,
                move |joints, limit| {
                    let _ = feed_tx.send(Feed::Sample([joints, limit].concat()));
                },
                move |traj| store.insert_as(id, Arc::new(traj)),
            )
            .await;
        // A plan the store could not keep ends the stream with `abort` rather than `end`:
        // the header named a plan that cannot be replayed or resumed.
        let done = match result {
            Ok(Ok(_)) => Ok(()),
            Ok(Err(e)) => Err(Problem::from(e).detail),
            Err(e) => Err(Problem::from(e).detail),
        };
        let _ = done_tx.send(Feed::Done(done));
    });
    Source::Live {
        samples: Box::new(samples),
        feed,
        finished: false,
        _solve: AbortOnDropHandle::new(solve),
    }
}

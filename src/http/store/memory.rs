//! The store in this process's memory: fastest, and lost when the process stops.

use super::StoreBounds;
use crate::Trajectory;
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

#[derive(Debug, Default)]
struct Inner {
    plans: HashMap<String, Arc<Trajectory>>,
    order: VecDeque<(String, usize)>,
    bytes: usize,
}

/// Plans by id, oldest first in `order`.
#[derive(Debug, Default)]
pub(super) struct Memory {
    inner: Mutex<Inner>,
}

impl Memory {
    /// The plans, also after a call that panicked holding them: each call leaves them
    /// consistent before anything that can panic, so that one fault never turns into
    /// inserts silently dropped.
    fn inner(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Stores `plan` of `size` bytes (within the byte bound), evicting the oldest first.
    pub(super) fn insert(&self, id: &str, plan: Arc<Trajectory>, size: usize, b: StoreBounds) {
        let mut inner = self.inner();
        while inner.plans.len() >= b.max_plans || inner.bytes + size > b.max_bytes {
            let Some((old, old_size)) = inner.order.pop_front() else {
                break;
            };
            inner.plans.remove(&old);
            inner.bytes -= old_size;
        }
        inner.plans.insert(id.to_owned(), plan);
        inner.order.push_back((id.to_owned(), size));
        inner.bytes += size;
    }

    pub(super) fn get(&self, id: &str) -> Option<Arc<Trajectory>> {
        self.inner().plans.get(id).cloned()
    }

    /// The stored plans, newest first, with their ids.
    pub(super) fn list(&self) -> Vec<(String, Arc<Trajectory>)> {
        let inner = self.inner();
        inner
            .order
            .iter()
            .rev()
            .filter_map(|(id, _)| Some((id.clone(), inner.plans.get(id)?.clone())))
            .collect()
    }

    pub(super) fn usage(&self) -> (usize, usize) {
        let inner = self.inner();
        (inner.plans.len(), inner.bytes)
    }
}

/// 128 random bits as 32 hex digits: unguessable, so ids do not leak other users' plans.
pub fn new_id() -> String {
    use rand::Rng as _;
    let v: u128 = rand::rng().random();
    format!("{v:032x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_that_panicked_holding_the_plans_does_not_lose_later_ones() {
        let memory = Memory::default();
        let poisoned = std::panic::catch_unwind(|| {
            let _held = memory.inner.lock();
            panic!("a store call panicked");
        });
        assert!(poisoned.is_err() && memory.inner.is_poisoned());
        let bounds = StoreBounds {
            max_plans: 10,
            max_bytes: usize::MAX,
        };
        memory.insert("after", super::super::tests::plan(), 1, bounds);
        assert!(memory.get("after").is_some());
        assert_eq!(memory.usage(), (1, 1));
    }
}

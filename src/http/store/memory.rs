//! The store in this process's memory: fastest, and lost when the process stops.

use super::StoreBounds;
use crate::Trajectory;
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};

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
    /// Stores `plan` of `size` bytes (within the byte bound), evicting the oldest first.
    pub(super) fn insert(&self, id: &str, plan: Arc<Trajectory>, size: usize, b: StoreBounds) {
        let Ok(mut inner) = self.inner.lock() else {
            return;
        };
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
        self.inner.lock().ok()?.plans.get(id).cloned()
    }

    /// The stored plans, newest first, with their ids.
    pub(super) fn list(&self) -> Vec<(String, Arc<Trajectory>)> {
        let Ok(inner) = self.inner.lock() else {
            return Vec::new();
        };
        inner
            .order
            .iter()
            .rev()
            .filter_map(|(id, _)| Some((id.clone(), inner.plans.get(id)?.clone())))
            .collect()
    }

    pub(super) fn usage(&self) -> (usize, usize) {
        self.inner
            .lock()
            .map(|i| (i.plans.len(), i.bytes))
            .unwrap_or_default()
    }
}

/// 128 random bits as 32 hex digits: unguessable, so ids do not leak other users' plans.
pub fn new_id() -> String {
    use rand::Rng as _;
    let v: u128 = rand::rng().random();
    format!("{v:032x}")
}

//! The bounded plan store. Plans are kept in memory, counted both by number and by the
//! bytes their trajectories hold. Eviction rule: when adding a plan would pass either
//! bound, the oldest plans (by creation) are dropped first until it fits. A plan larger
//! than the whole byte bound is not stored at all; its creator still gets it in the
//! response, with a warning and no id. Reads do not refresh a plan's age: the rule is
//! first in, first out, which a client can predict from the documented bounds alone.

use crate::Trajectory;
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};

/// Bounds of the store.
#[derive(Debug, Clone, Copy)]
pub struct StoreBounds {
    /// Most plans kept.
    pub max_plans: usize,
    /// Most trajectory bytes kept.
    pub max_bytes: usize,
}

#[derive(Debug, Default)]
struct Inner {
    plans: HashMap<String, Arc<Trajectory>>,
    order: VecDeque<(String, usize)>,
    bytes: usize,
}

/// Stored plans by id.
#[derive(Debug)]
pub struct PlanStore {
    bounds: StoreBounds,
    inner: Mutex<Inner>,
}

impl PlanStore {
    /// An empty store.
    pub fn new(bounds: StoreBounds) -> Self {
        Self {
            bounds,
            inner: Mutex::default(),
        }
    }

    /// Stores a plan under a fresh id, evicting the oldest as needed; `None` when the
    /// plan alone exceeds the byte bound (or the store holds no plans at all).
    pub fn insert(&self, plan: Arc<Trajectory>) -> Option<String> {
        self.insert_as(new_id(), plan)
    }

    /// [`PlanStore::insert`] under an id handed out earlier by [`new_id`] (a
    /// stream names its plan before the plan exists).
    pub fn insert_as(&self, id: String, plan: Arc<Trajectory>) -> Option<String> {
        let size = plan.heap_bytes();
        if size > self.bounds.max_bytes || self.bounds.max_plans == 0 {
            return None;
        }
        let mut inner = self.inner.lock().ok()?;
        while inner.plans.len() >= self.bounds.max_plans
            || inner.bytes + size > self.bounds.max_bytes
        {
            let Some((old, old_size)) = inner.order.pop_front() else {
                break;
            };
            inner.plans.remove(&old);
            inner.bytes -= old_size;
        }
        inner.plans.insert(id.clone(), plan);
        inner.order.push_back((id.clone(), size));
        inner.bytes += size;
        Some(id)
    }

    /// A stored plan.
    pub fn get(&self, id: &str) -> Option<Arc<Trajectory>> {
        self.inner.lock().ok()?.plans.get(id).cloned()
    }

    /// The stored plans, newest first, with their ids.
    pub fn list(&self) -> Vec<(String, Arc<Trajectory>)> {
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

    /// (plans, bytes) held now.
    pub fn usage(&self) -> (usize, usize) {
        self.inner
            .lock()
            .map(|i| (i.plans.len(), i.bytes))
            .unwrap_or_default()
    }

    /// The bounds.
    pub fn bounds(&self) -> StoreBounds {
        self.bounds
    }
}

/// 128 random bits as 32 hex digits: unguessable, so ids do not leak other users' plans.
pub fn new_id() -> String {
    use rand::Rng as _;
    let v: u128 = rand::rng().random();
    format!("{v:032x}")
}

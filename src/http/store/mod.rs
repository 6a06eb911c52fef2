//! The bounded plan store: in memory, durable in SQLite, or shared by replicas on
//! PostgreSQL.
//!
//! Both keep the same rule. Plans are counted both by number and by the bytes their
//! trajectories hold; when adding a plan would pass either bound, the oldest plans (by
//! creation) are dropped first until it fits. A plan larger than the whole byte bound is
//! not stored at all; its creator still gets it in the response, with a warning and no
//! id. Reads do not refresh a plan's age: the rule is first in, first out, which a client
//! can predict from the documented bounds alone.
//!
//! The SQLite store (`sqlite.rs`) commits each plan before its creator is answered, so
//! that a plan answered `201` survives a crash and a restart, and re-applies the bounds
//! when it opens. Every call blocks: handlers call it from a blocking thread (never from
//! async code, where the PostgreSQL client's own runtime could not run).

mod integrity;
mod memory;
mod postgresql;
mod sqlite;

use crate::Trajectory;
use crate::solve::Algorithm;
use futures_util::future::Either;
use std::path::PathBuf;
use std::sync::Arc;

pub use memory::new_id;

/// Bounds of the store.
#[derive(Debug, Clone, Copy)]
pub struct StoreBounds {
    /// Most plans kept.
    pub max_plans: usize,
    /// Most trajectory bytes kept.
    pub max_bytes: usize,
}

/// Where plans are kept: `memory`, `sqlite://PATH` or `postgres://…`. Its `Display`
/// and `Debug` forms hide a PostgreSQL password.
#[derive(Clone, PartialEq, Eq)]
pub enum StoreUrl {
    /// In this process only: lost when it stops.
    Memory,
    /// An SQLite database file, created with its directory if missing.
    Sqlite(PathBuf),
    /// A PostgreSQL database (a libpq-style URL), which several replicas may share.
    Postgres(String),
}

impl std::str::FromStr for StoreUrl {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s == "memory" {
            return Ok(StoreUrl::Memory);
        }
        if s.starts_with("postgres://") || s.starts_with("postgresql://") {
            return Ok(StoreUrl::Postgres(s.to_owned()));
        }
        match s.strip_prefix("sqlite://") {
            Some(path) if !path.is_empty() => Ok(StoreUrl::Sqlite(path.into())),
            _ => Err(format!(
                "'{s}' is not a plan store: use `memory`, `sqlite://PATH` or `postgres://…`"
            )),
        }
    }
}

impl std::fmt::Display for StoreUrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StoreUrl::Memory => f.write_str("memory"),
            StoreUrl::Sqlite(p) => write!(f, "sqlite://{}", p.display()),
            StoreUrl::Postgres(url) => f.write_str(&postgresql::redacted(url)),
        }
    }
}

impl std::fmt::Debug for StoreUrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "StoreUrl({self})")
    }
}

/// `e` and every error beneath it, outermost first (`db error: FATAL: password
/// authentication failed`), so that a message keeps the cause a library wraps.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let more = s.to_string();
        if !text.contains(&more) {
            text.push_str(": ");
            text.push_str(&more);
        }
        source = s.source();
    }
    text
}

/// The SHA-256 of a stored plan's bytes, kept beside them and checked on every read.
fn checksum(data: &[u8]) -> Vec<u8> {
    use sha2::Digest as _;
    sha2::Sha256::digest(data).to_vec()
}

/// The plan `id` read back from `data` (in `format`), when `data` is what was stored:
/// its checksum (`None` for plans stored before checksums were kept) matches, and it
/// decodes whole. Otherwise the plan is damaged, and no number of it is served.
fn read_back(
    store: String,
    id: &str,
    format: u32,
    data: &[u8],
    sum: Option<&[u8]>,
) -> Result<Trajectory, StoreError> {
    let damaged = |detail: String| StoreError::Damaged {
        store: store.clone(),
        id: id.to_owned(),
        detail,
    };
    if sum.is_some_and(|sum| sum != checksum(data).as_slice()) {
        return Err(damaged("its bytes do not match their checksum".into()));
    }
    Trajectory::from_stored(format, data).map_err(|e| damaged(e.to_string()))
}

/// Why the store could not answer.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database refused or failed the operation.
    #[error("the plan store {store} failed: {detail}")]
    Database {
        /// The store, as `--store` names it.
        store: String,
        /// What failed.
        detail: String,
    },
    /// A stored plan's bytes are not what was stored (the file or row was damaged).
    #[error("the plan {id} in the plan store {store} is damaged ({detail}); it is not served")]
    Damaged {
        /// The store, as `--store` names it.
        store: String,
        /// The plan.
        id: String,
        /// What does not hold.
        detail: String,
    },
    /// The database was written by a newer basplan.
    #[error(
        "the plan store {store} has schema version {found}, newer than this basplan's {known}; \
         run the newer basplan, or point --store elsewhere"
    )]
    Newer {
        /// The store, as `--store` names it.
        store: String,
        /// Its schema version.
        found: i64,
        /// The newest this build knows.
        known: i64,
    },
}

/// One stored plan as the list shows it.
#[derive(Debug, Clone, serde::Serialize, utoipa::ToSchema)]
pub struct PlanEntry {
    /// Plan id.
    pub id: String,
    /// Robot id.
    pub robot: String,
    /// Algorithm.
    pub algorithm: Algorithm,
    /// Samples.
    pub samples: usize,
    /// Duration (s).
    pub duration: f64,
    /// Largest position error (m).
    pub max_error: f64,
}

/// An algorithm by the name a durable store wrote (`Algorithm::name`).
fn algorithm_named(name: &str) -> Algorithm {
    Algorithm::ALL
        .into_iter()
        .find(|a| a.name() == name)
        .unwrap_or_default()
}

impl PlanEntry {
    fn of(id: &str, t: &Trajectory) -> Self {
        PlanEntry {
            id: id.to_owned(),
            robot: t.robot().to_owned(),
            algorithm: t.algorithm(),
            samples: t.len(),
            duration: t.t(t.len().saturating_sub(1)),
            max_error: t.summary().max_error,
        }
    }
}

enum Backend {
    Memory(memory::Memory),
    Sqlite(sqlite::Sqlite),
    Postgres(postgresql::Postgres),
}

/// Stored plans by id.
pub struct PlanStore {
    bounds: StoreBounds,
    backend: Backend,
    /// Why the last insert failed, until one succeeds (or a probe write does): a store
    /// that answers reads but cannot write (a full disk, a read-only mount) is not ready.
    write_failure: std::sync::Mutex<Option<String>>,
}

impl PlanStore {
    /// The store at `url`: opened, migrated to this build's schema, and within `bounds`.
    pub fn open(url: &StoreUrl, bounds: StoreBounds) -> Result<Self, StoreError> {
        let backend = match url {
            StoreUrl::Memory => Backend::Memory(memory::Memory::default()),
            StoreUrl::Sqlite(path) => Backend::Sqlite(sqlite::Sqlite::open(path, bounds)?),
            // The client blocks on a runtime of its own, which cannot start on a thread
            // inside another runtime (the server opens its store from async code).
            StoreUrl::Postgres(url) => Backend::Postgres(
                std::thread::scope(|s| s.spawn(|| postgresql::Postgres::open(url, bounds)).join())
                    .map_err(|_| StoreError::Database {
                        store: url.to_string(),
                        detail: "opening the store panicked".into(),
                    })??,
            ),
        };
        Ok(Self {
            bounds,
            backend,
            write_failure: std::sync::Mutex::default(),
        })
    }

    /// Stores a plan under `id` (from [`new_id`]: a stream names its plan before the plan
    /// exists), evicting the oldest as needed; `None` when the store does not
    /// [keep](PlanStore::keeps) it. Durable once this returns.
    pub fn insert_as(
        &self,
        id: String,
        plan: Arc<Trajectory>,
    ) -> Result<Option<String>, StoreError> {
        if !self.keeps(&plan) {
            return Ok(None);
        }
        let size = plan.heap_bytes();
        let written = match &self.backend {
            Backend::Memory(m) => {
                m.insert(&id, plan, size, self.bounds);
                Ok(())
            }
            Backend::Sqlite(db) => db.insert(&id, &plan, size, self.bounds),
            Backend::Postgres(db) => db.insert(&id, &plan, size, self.bounds),
        };
        self.note_write(&written);
        written.map(|()| Some(id))
    }

    /// [`PlanStore::insert_as`], to be awaited: a durable store's write runs on the
    /// blocking pool (it spends much of it in the kernel), beside whatever the caller
    /// does next; a memory store's is a map insert of microseconds, made here rather than
    /// sent through the blocking pool.
    pub fn write(
        self: &Arc<Self>,
        id: String,
        plan: Arc<Trajectory>,
    ) -> impl Future<Output = Result<Result<Option<String>, StoreError>, tokio::task::JoinError>> + use<>
    {
        if matches!(self.backend, Backend::Memory(_)) {
            Either::Left(std::future::ready(Ok(self.insert_as(id, plan))))
        } else {
            let store = self.clone();
            Either::Right(tokio::task::spawn_blocking(move || {
                store.insert_as(id, plan)
            }))
        }
    }

    /// Whether [`PlanStore::insert_as`] would keep `plan`: it fits the byte bound alone, and
    /// the store keeps plans at all.
    pub fn keeps(&self, plan: &Trajectory) -> bool {
        plan.heap_bytes() <= self.bounds.max_bytes && self.bounds.max_plans > 0
    }

    /// A stored plan.
    pub fn get(&self, id: &str) -> Result<Option<Arc<Trajectory>>, StoreError> {
        match &self.backend {
            Backend::Memory(m) => Ok(m.get(id)),
            Backend::Sqlite(db) => Ok(db.get(id)?.map(Arc::new)),
            Backend::Postgres(db) => Ok(db.get(id)?.map(Arc::new)),
        }
    }

    /// The stored plans, newest first.
    pub fn list(&self) -> Result<Vec<PlanEntry>, StoreError> {
        match &self.backend {
            Backend::Memory(m) => Ok(m
                .list()
                .iter()
                .map(|(id, t)| PlanEntry::of(id, t))
                .collect()),
            Backend::Sqlite(db) => db.list(),
            Backend::Postgres(db) => db.list(),
        }
    }

    /// (plans, bytes) held now.
    pub fn usage(&self) -> Result<(usize, usize), StoreError> {
        match &self.backend {
            Backend::Memory(m) => Ok(m.usage()),
            Backend::Sqlite(db) => db.usage(),
            Backend::Postgres(db) => db.usage(),
        }
    }

    /// Whether the store answers now (for `/readyz`).
    pub fn ping(&self) -> Result<(), StoreError> {
        self.usage()?;
        let failed = self.failure().clone();
        if failed.is_some() {
            // Only a write tells whether writing works again.
            let probe = match &self.backend {
                Backend::Memory(_) => Ok(()),
                Backend::Sqlite(db) => db.probe_write(),
                Backend::Postgres(db) => db.probe_write(),
            };
            self.note_write(&probe);
            probe?;
        }
        Ok(())
    }

    /// Why writes fail now, if they do.
    fn failure(&self) -> std::sync::MutexGuard<'_, Option<String>> {
        self.write_failure
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Records whether a write succeeded.
    fn note_write(&self, written: &Result<(), StoreError>) {
        *self.failure() = written.as_ref().err().map(ToString::to_string);
    }

    /// The bounds.
    pub fn bounds(&self) -> StoreBounds {
        self.bounds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Limits, PlanRequest, RobotLibrary};

    /// A small plan to store.
    pub(super) fn plan() -> Arc<Trajectory> {
        let request = PlanRequest::from_json(include_str!("../../../examples/iiwa7-line.json"))
            .expect("request");
        let library = RobotLibrary::built_in().expect("robots");
        let task = request
            .validate(&library, &Limits::default())
            .expect("task");
        Arc::new(crate::plan(&task, &std::sync::atomic::AtomicBool::new(false)).expect("plan"))
    }

    /// Both stores keep the same plans under the same bounds: the newest that fit, by
    /// count and by bytes, and refuse a plan larger than the whole byte bound.
    #[test]
    fn memory_and_sqlite_evict_alike() {
        let plan = plan();
        let size = plan.heap_bytes();
        let dir = std::env::temp_dir().join(format!("basplan-store-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for (plans, bytes) in [(3, usize::MAX), (10, 2 * size + size / 2)] {
            let bounds = StoreBounds {
                max_plans: plans,
                max_bytes: bytes,
            };
            let url = StoreUrl::Sqlite(dir.join(format!("{plans}.sqlite3")));
            let stores = [
                PlanStore::open(&StoreUrl::Memory, bounds).expect("memory"),
                PlanStore::open(&url, bounds).expect("sqlite"),
            ];
            let lists: Vec<Vec<String>> = stores
                .iter()
                .map(|store| {
                    for k in 0..5 {
                        let id = format!("plan-{k}");
                        assert_eq!(
                            store.insert_as(id.clone(), plan.clone()).expect("insert"),
                            Some(id)
                        );
                    }
                    store
                        .list()
                        .expect("list")
                        .into_iter()
                        .map(|e| e.id)
                        .collect()
                })
                .collect();
            let kept = plans.min(bytes / size);
            let expected: Vec<String> = (5 - kept..5).rev().map(|k| format!("plan-{k}")).collect();
            assert_eq!(lists[0], expected);
            assert_eq!(lists[1], expected);
            assert_eq!(stores[1].usage().expect("usage"), (kept, kept * size));
            let back = stores[1].get("plan-4").expect("get").expect("stored");
            assert_eq!(back.to_stored(), plan.to_stored());
        }
        let tiny = StoreBounds {
            max_plans: 10,
            max_bytes: size - 1,
        };
        let store =
            PlanStore::open(&StoreUrl::Sqlite(dir.join("tiny.sqlite3")), tiny).expect("open");
        assert!(!store.keeps(&plan));
        assert_eq!(store.insert_as(new_id(), plan).expect("insert"), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

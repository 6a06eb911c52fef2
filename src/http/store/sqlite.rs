//! The durable store: one SQLite database file, compiled into the binary (rusqlite's
//! bundled SQLite), so no system library is needed.
//!
//! The file is in WAL mode with `synchronous = NORMAL`: a plan's commit is in the
//! database's log before its creator is answered, so it survives the process being killed
//! (SIGKILL, a crash, a redeploy); a power cut may lose the last commits before the log's
//! next checkpoint. Checkpoints (copying the log into the database, with its fsyncs) run
//! on a thread of their own, so that no request waits for one. Schema migrations are
//! numbered by SQLite's `user_version` and run at open, in order; a file with a newer
//! version than this build knows is refused rather than guessed at.

use super::integrity::{self, Committed};
use super::{PlanEntry, StoreBounds, StoreError, algorithm_named};
use crate::Trajectory;
use crate::trajectory::STORED_FORMAT;
use rusqlite::{Connection, OpenFlags, OptionalExtension, params};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

/// The migrations, in order: entry `i` takes the schema from version `i` to `i + 1`.
/// The trajectories sit in their own table: a row with a 50 kB blob fills its page, so
/// counting, summing and listing over the plans' small columns would read every page of
/// every plan (1 ms per insert at 1,000 plans) if they shared one.
const MIGRATIONS: [&str; 2] = [
    r"
    CREATE TABLE plans (
        seq       INTEGER PRIMARY KEY AUTOINCREMENT,
        id        TEXT    NOT NULL UNIQUE,
        robot     TEXT    NOT NULL,
        algorithm TEXT    NOT NULL,
        samples   INTEGER NOT NULL,
        duration  REAL    NOT NULL,
        max_error REAL    NOT NULL,
        bytes     INTEGER NOT NULL,
        format    INTEGER NOT NULL
    );
    CREATE TABLE plan_data (
        seq  INTEGER PRIMARY KEY,
        data BLOB    NOT NULL
    );
",
    // Each plan's checksum; plans stored before have none.
    "ALTER TABLE plan_data ADD COLUMN sha256 BLOB;",
];

/// The newest schema version this build knows.
const VERSION: i64 = MIGRATIONS.len() as i64;

/// How long a call waits for the file's lock (another process writing it).
const BUSY_WAIT: Duration = Duration::from_secs(5);
/// How long a readiness probe's write waits for it.
const PROBE_WAIT: Duration = Duration::from_millis(200);

/// Least time between two checkpoints: under load the log then holds up to this many
/// commits (a few MB), each checkpoint copies them together, and the fsyncs stay few.
const CHECKPOINT_PAUSE: Duration = Duration::from_millis(100);

/// An open database; one connection, used by one call at a time, and the thread that
/// checkpoints its log.
pub(super) struct Sqlite {
    path: PathBuf,
    conn: Mutex<Connection>,
    checkpoints: Checkpoints,
    /// The record of the last plan committed, checked at the next start.
    committed: Committed,
}

impl Sqlite {
    /// Opens (creating it and its directory if need be) and migrates the database at
    /// `path`, then evicts what is past `bounds` (they may be smaller than last run's).
    pub(super) fn open(path: &Path, bounds: StoreBounds) -> Result<Self, StoreError> {
        let store = format!("sqlite://{}", path.display());
        let failed = |detail: String| StoreError::Database {
            store: store.clone(),
            detail,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| failed(format!("cannot create {}: {e}", dir.display())))?;
        }
        let was_empty = std::fs::metadata(path).is_ok_and(|m| m.len() == 0);
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE
            | OpenFlags::SQLITE_OPEN_CREATE
            | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let mut conn = Connection::open_with_flags(path, flags)
            .map_err(|e| failed(format!("{e}{}", why_not_writable(path))))?;
        let setup = |conn: &mut Connection| -> rusqlite::Result<i64> {
            conn.busy_timeout(BUSY_WAIT)?;
            // Small pages (SQLite's default): a commit logs every page it touches, about
            // ten besides the trajectory's own, so larger pages multiply the bytes written
            // (each small change is a whole page in the log). A new file only.
            conn.execute_batch("PRAGMA page_size = 4096;")?;
            // The first read of the file: a file that is not a database fails here.
            conn.query_row("PRAGMA journal_mode = WAL", [], |_| Ok(()))?;
            // Commits never checkpoint: [`Checkpoints`] does, off the request's thread.
            conn.execute_batch("PRAGMA synchronous = NORMAL; PRAGMA wal_autocheckpoint = 0;")?;
            conn.query_row("PRAGMA user_version", [], |r| r.get(0))
        };
        let found =
            setup(&mut conn).map_err(|e| failed(format!("{e}{}", why_not_writable(path))))?;
        if found > VERSION {
            return Err(StoreError::Newer {
                store,
                found,
                known: VERSION,
            });
        }
        let migrate = |conn: &mut Connection| -> rusqlite::Result<()> {
            for (v, sql) in MIGRATIONS.iter().enumerate().skip(found.max(0) as usize) {
                let tx = conn.transaction()?;
                tx.execute_batch(sql)?;
                tx.pragma_update(None, "user_version", v as i64 + 1)?;
                tx.commit()?;
            }
            Ok(())
        };
        migrate(&mut conn).map_err(|e| failed(format!("migration failed: {e}")))?;
        let committed = Committed::beside(path);
        integrity::check(&conn, path, was_empty, &committed).map_err(&failed)?;
        let checkpoints = Checkpoints::start(path, flags).map_err(failed)?;
        let db = Self {
            path: path.to_owned(),
            conn: Mutex::new(conn),
            checkpoints,
            committed,
        };
        db.with(|conn| {
            let tx = conn.transaction()?;
            evict(&tx, bounds)?;
            tx.commit()
        })?;
        Ok(db)
    }

    /// Runs `f` on the connection, naming the file in its error.
    fn with<T>(
        &self,
        f: impl FnOnce(&mut Connection) -> rusqlite::Result<T>,
    ) -> Result<T, StoreError> {
        let failed = |detail: String| StoreError::Database {
            store: format!("sqlite://{}", self.path.display()),
            detail,
        };
        let mut conn = self.conn.lock().unwrap_or_else(|poisoned| {
            // A call panicked holding the connection. Its transaction rolled back as it
            // unwound; roll back anyway should one be open, and go on, so that one fault
            // never makes the store answer 503 for good.
            let conn = poisoned.into_inner();
            if !conn.is_autocommit() {
                let _ = conn.execute_batch("ROLLBACK");
            }
            self.conn.clear_poison();
            conn
        });
        f(&mut conn).map_err(|e| failed(e.to_string()))
    }

    /// Inserts the plan and evicts past the bounds, in one committed transaction.
    pub(super) fn insert(
        &self,
        id: &str,
        plan: &Trajectory,
        size: usize,
        bounds: StoreBounds,
    ) -> Result<(), StoreError> {
        let entry = PlanEntry::of(id, plan);
        let data = plan.to_stored();
        let seq = self.with(|conn| {
            let tx = conn.transaction()?;
            tx.execute(
                "INSERT INTO plans (id, robot, algorithm, samples, duration, max_error, bytes, format)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                params![
                    entry.id,
                    entry.robot,
                    entry.algorithm.name(),
                    entry.samples as i64,
                    entry.duration,
                    entry.max_error,
                    size as i64,
                    STORED_FORMAT,
                ],
            )?;
            let seq = tx.last_insert_rowid();
            tx.execute(
                "INSERT INTO plan_data (seq, data, sha256) VALUES (?1, ?2, ?3)",
                params![seq, data, super::checksum(&data)],
            )?;
            evict(&tx, bounds)?;
            tx.commit()?;
            Ok(seq)
        })?;
        self.committed.record(seq);
        self.checkpoints.nudge();
        Ok(())
    }

    /// A write that changes nothing (the schema version rewritten), waiting at most a
    /// moment for the lock: whether the file can be written now.
    pub(super) fn probe_write(&self) -> Result<(), StoreError> {
        self.with(|conn| {
            conn.busy_timeout(PROBE_WAIT)?;
            let written = conn.execute_batch(&format!(
                "BEGIN IMMEDIATE; PRAGMA user_version = {VERSION}; COMMIT;"
            ));
            if written.is_err() && !conn.is_autocommit() {
                let _ = conn.execute_batch("ROLLBACK");
            }
            conn.busy_timeout(BUSY_WAIT)?;
            written
        })
    }

    pub(super) fn get(&self, id: &str) -> Result<Option<Trajectory>, StoreError> {
        type Row = (u32, Vec<u8>, Option<Vec<u8>>);
        let row: Option<Row> = self.with(|conn| {
            conn.prepare_cached(
                "SELECT p.format, d.data, d.sha256 FROM plans p JOIN plan_data d ON d.seq = p.seq WHERE p.id = ?1",
            )?
                .query_row([id], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
                .optional()
        })?;
        row.map(|(format, data, sum)| {
            let store = format!("sqlite://{}", self.path.display());
            super::read_back(store, id, format, &data, sum.as_deref())
        })
        .transpose()
    }

    pub(super) fn list(&self) -> Result<Vec<PlanEntry>, StoreError> {
        self.with(|conn| {
            let mut q = conn.prepare_cached(
                "SELECT id, robot, algorithm, samples, duration, max_error FROM plans ORDER BY seq DESC",
            )?;
            let rows = q.query_map([], |r| {
                let name: String = r.get(2)?;
                Ok(PlanEntry {
                    id: r.get(0)?,
                    robot: r.get(1)?,
                    algorithm: algorithm_named(&name),
                    samples: r.get::<_, i64>(3)? as usize,
                    duration: r.get(4)?,
                    max_error: r.get(5)?,
                })
            })?;
            rows.collect()
        })
    }

    pub(super) fn usage(&self) -> Result<(usize, usize), StoreError> {
        self.with(|conn| usage(conn))
    }
}

/// Why a database file at `path` cannot be written, when that is so (`: the directory
/// /data is on a read-only file system`), else nothing: SQLite itself says only that
/// it was unable to open the file.
fn why_not_writable(path: &Path) -> String {
    let probe = |p: &Path| {
        std::fs::OpenOptions::new()
            .append(true)
            .create(false)
            .open(p)
            .err()
    };
    if path.exists() {
        return probe(path).map_or(String::new(), |e| {
            format!(": {} cannot be written: {e}", path.display())
        });
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let test = dir.join(format!(".basplan-write-test-{}", std::process::id()));
    match std::fs::File::create(&test) {
        Ok(_) => {
            let _ = std::fs::remove_file(&test);
            String::new()
        }
        Err(e) => format!(": the directory {} cannot be written: {e}", dir.display()),
    }
}

/// The checkpointing thread, on a connection of its own. A passive checkpoint copies what
/// the log holds into the database without blocking the writer; once it has copied all
/// of it, the next commit starts the log from its beginning again, so the log stays the
/// size of what arrives between two checkpoints.
struct Checkpoints {
    nudge: Option<SyncSender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Checkpoints {
    fn start(path: &Path, flags: OpenFlags) -> Result<Self, String> {
        let conn = Connection::open_with_flags(path, flags).map_err(|e| e.to_string())?;
        conn.busy_timeout(Duration::from_secs(5))
            .map_err(|e| e.to_string())?;
        let (nudge, nudged) = sync_channel(1);
        let thread = std::thread::Builder::new()
            .name("sqlite-checkpoint".into())
            .spawn(move || checkpoint_while_nudged(&conn, &nudged))
            .map_err(|e| format!("cannot start the checkpoint thread: {e}"))?;
        Ok(Self {
            nudge: Some(nudge),
            thread: Some(thread),
        })
    }

    /// Asks for a checkpoint after a commit; nudges while one is pending fold into it.
    fn nudge(&self) {
        if let Some(n) = &self.nudge {
            let _ = n.try_send(());
        }
    }
}

/// Checkpoints once per nudge, at most once per [`CHECKPOINT_PAUSE`], until the store is
/// dropped; the last connection to close checkpoints what is left.
fn checkpoint_while_nudged(conn: &Connection, nudged: &Receiver<()>) {
    while nudged.recv().is_ok() {
        // A failed checkpoint loses nothing (the log still holds every commit); the next
        // nudge tries again.
        let _ = conn.query_row("PRAGMA wal_checkpoint(PASSIVE)", [], |_| Ok(()));
        std::thread::sleep(CHECKPOINT_PAUSE);
    }
}

impl Drop for Checkpoints {
    fn drop(&mut self) {
        self.nudge = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// (plans, bytes) in the database.
fn usage(conn: &Connection) -> rusqlite::Result<(usize, usize)> {
    conn.query_row(
        "SELECT count(*), coalesce(sum(bytes), 0) FROM plans",
        [],
        |r| Ok((r.get::<_, i64>(0)? as usize, r.get::<_, i64>(1)? as usize)),
    )
}

/// Deletes the oldest plans while the store is past either bound.
fn evict(conn: &Connection, bounds: StoreBounds) -> rusqlite::Result<()> {
    let (mut plans, mut bytes) = usage(conn)?;
    let mut oldest = conn.prepare_cached("SELECT seq, bytes FROM plans ORDER BY seq LIMIT 64")?;
    while plans > bounds.max_plans || bytes > bounds.max_bytes {
        let batch: Vec<(i64, i64)> = oldest
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?
            .collect::<rusqlite::Result<_>>()?;
        if batch.is_empty() {
            break;
        }
        for (seq, size) in batch {
            if plans <= bounds.max_plans && bytes <= bounds.max_bytes {
                break;
            }
            conn.execute("DELETE FROM plans WHERE seq = ?1", [seq])?;
            conn.execute("DELETE FROM plan_data WHERE seq = ?1", [seq])?;
            plans -= 1;
            bytes = bytes.saturating_sub(size as usize);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_that_panicked_inside_a_transaction_does_not_break_the_store() {
        let dir =
            std::env::temp_dir().join(format!("basplan-sqlite-poison-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let bounds = StoreBounds {
            max_plans: 10,
            max_bytes: usize::MAX,
        };
        let db = Sqlite::open(&dir.join("plans.sqlite3"), bounds).expect("open");
        let poisoned = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let _ = db.with(|conn| -> rusqlite::Result<()> {
                conn.execute_batch("BEGIN")?;
                panic!("a store call panicked inside its transaction");
            });
        }));
        assert!(poisoned.is_err() && db.conn.is_poisoned());
        let plan = super::super::tests::plan();
        db.insert("after", &plan, 1, bounds)
            .expect("insert after the panic");
        assert!(db.get("after").expect("get").is_some());
        drop(db);
        // The insert was committed, not left in the open transaction.
        let again = Sqlite::open(&dir.join("plans.sqlite3"), bounds).expect("reopen");
        assert!(again.get("after").expect("get").is_some());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! Plans on PostgreSQL, shared by every replica that points at the same database: any of
//! them answers a plan, its stream (with resume) and the list, whichever replica made it.
//!
//! Each replica holds one connection (store calls run on blocking threads, one at a
//! time per replica) and reconnects on the next call after the database went away, so
//! `/readyz` answers 503 while it is unreachable and ready again once it is back.
//! Inserts and their FIFO eviction, and the migrations at start, take one transaction-
//! scoped advisory lock, so that replicas inserting at once keep the bounds exactly.
//! The schema version is the one row of `basplan_schema`.

use super::{PlanEntry, StoreBounds, StoreError, algorithm_named};
use crate::Trajectory;
use crate::trajectory::STORED_FORMAT;
use postgres::{Client, GenericClient, NoTls};
use std::sync::Mutex;

/// The migrations, in order: entry `i` takes the schema from version `i` to `i + 1`.
const MIGRATIONS: [&str; 2] = [
    r"
    CREATE TABLE plans (
        seq       BIGSERIAL        PRIMARY KEY,
        id        TEXT             NOT NULL UNIQUE,
        robot     TEXT             NOT NULL,
        algorithm TEXT             NOT NULL,
        samples   BIGINT           NOT NULL,
        duration  DOUBLE PRECISION NOT NULL,
        max_error DOUBLE PRECISION NOT NULL,
        bytes     BIGINT           NOT NULL,
        format    INTEGER          NOT NULL
    );
    CREATE TABLE plan_data (
        seq  BIGINT PRIMARY KEY REFERENCES plans (seq) ON DELETE CASCADE,
        data BYTEA  NOT NULL
    );
",
    // Each plan's checksum; plans stored before have none.
    "ALTER TABLE plan_data ADD COLUMN sha256 BYTEA;",
];

/// The newest schema version this build knows.
const VERSION: i64 = MIGRATIONS.len() as i64;

/// How long a connection attempt may take when the URL sets no `connect_timeout`.
const CONNECT_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(5);

/// A connection to `url`, given up after [`CONNECT_TIMEOUT`] unless the URL says
/// otherwise, so that an unreachable database is an error, not a hang.
fn connect(url: &str) -> Result<Client, postgres::Error> {
    let mut config: postgres::Config = url.parse()?;
    if config.get_connect_timeout().is_none() {
        config.connect_timeout(CONNECT_TIMEOUT);
    }
    config.connect(NoTls)
}

/// The advisory lock key of basplan's writes: "basplan" in ASCII (any fixed number
/// unlikely to clash).
const LOCK: i64 = 0x0062_6173_706c_616e;

pub(super) struct Postgres {
    url: String,
    /// The connection, `None` after it broke until the next call reconnects.
    client: Mutex<Option<Client>>,
}

impl Postgres {
    /// Connects, migrates and applies `bounds`.
    pub(super) fn open(url: &str, bounds: StoreBounds) -> Result<Self, StoreError> {
        let db = Self {
            url: url.to_owned(),
            client: Mutex::new(None),
        };
        let found = db.with(|c| {
            let mut tx = c.transaction()?;
            tx.execute("SELECT pg_advisory_xact_lock($1)", &[&LOCK])?;
            tx.batch_execute(
                "CREATE TABLE IF NOT EXISTS basplan_schema (version BIGINT NOT NULL);",
            )?;
            let found: i64 = match tx.query_opt("SELECT version FROM basplan_schema", &[])? {
                Some(row) => row.get(0),
                None => {
                    tx.execute("INSERT INTO basplan_schema (version) VALUES (0)", &[])?;
                    0
                }
            };
            if found <= VERSION {
                for sql in &MIGRATIONS[found.max(0) as usize..] {
                    tx.batch_execute(sql)?;
                }
                tx.execute("UPDATE basplan_schema SET version = $1", &[&VERSION])?;
                evict(&mut tx, bounds)?;
            }
            tx.commit()?;
            Ok(found)
        })?;
        if found > VERSION {
            return Err(StoreError::Newer {
                store: redacted(url),
                found,
                known: VERSION,
            });
        }
        Ok(db)
    }

    /// Runs `f` on the connection (connecting first if there is none), naming the store
    /// without its password in the error. A connection found broken (the database
    /// restarted since) is replaced and `f` run once more on the new one.
    fn with<T>(
        &self,
        mut f: impl FnMut(&mut Client) -> Result<T, postgres::Error>,
    ) -> Result<T, StoreError> {
        let failed = |detail: String| StoreError::Database {
            store: redacted(&self.url),
            detail,
        };
        let mut slot = self.client.lock().unwrap_or_else(|poisoned| {
            // A call panicked holding the connection: start again on a fresh one, so
            // that one fault never makes the store answer 503 for good.
            let mut slot = poisoned.into_inner();
            *slot = None;
            self.client.clear_poison();
            slot
        });
        let connect = || connect(&self.url).map_err(|e| failed(super::error_chain(&e)));
        let mut fresh = false;
        loop {
            let client = match slot.as_mut() {
                Some(c) if !c.is_closed() => c,
                _ => {
                    fresh = true;
                    slot.insert(connect()?)
                }
            };
            match f(client) {
                Ok(v) => return Ok(v),
                Err(e) if client.is_closed() => {
                    *slot = None;
                    if fresh {
                        return Err(failed(super::error_chain(&e)));
                    }
                }
                Err(e) => return Err(failed(super::error_chain(&e))),
            }
        }
    }

    pub(super) fn insert(
        &self,
        id: &str,
        plan: &Trajectory,
        size: usize,
        bounds: StoreBounds,
    ) -> Result<(), StoreError> {
        let entry = PlanEntry::of(id, plan);
        let data = plan.to_stored();
        self.with(|c| {
            let mut tx = c.transaction()?;
            tx.execute("SELECT pg_advisory_xact_lock($1)", &[&LOCK])?;
            let row = tx.query_one(
                "INSERT INTO plans (id, robot, algorithm, samples, duration, max_error, bytes, format)
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8) RETURNING seq",
                &[
                    &entry.id,
                    &entry.robot,
                    &entry.algorithm.name(),
                    &(entry.samples as i64),
                    &entry.duration,
                    &entry.max_error,
                    &(size as i64),
                    &(STORED_FORMAT as i32),
                ],
            )?;
            let seq: i64 = row.get(0);
            tx.execute(
                "INSERT INTO plan_data (seq, data, sha256) VALUES ($1, $2, $3)",
                &[&seq, &data, &super::checksum(&data)],
            )?;
            evict(&mut tx, bounds)?;
            tx.commit()
        })
    }

    /// A write that changes nothing (the schema version rewritten): whether the
    /// database accepts writes now.
    pub(super) fn probe_write(&self) -> Result<(), StoreError> {
        self.with(|c| {
            c.execute("UPDATE basplan_schema SET version = version", &[])
                .map(|_| ())
        })
    }

    pub(super) fn get(&self, id: &str) -> Result<Option<Trajectory>, StoreError> {
        let row = self.with(|c| {
            c.query_opt(
                "SELECT p.format, d.data, d.sha256 FROM plans p JOIN plan_data d ON d.seq = p.seq WHERE p.id = $1",
                &[&id],
            )
        })?;
        row.map(|r| {
            let format: i32 = r.get(0);
            let data: Vec<u8> = r.get(1);
            let sum: Option<Vec<u8>> = r.get(2);
            super::read_back(
                redacted(&self.url),
                id,
                format as u32,
                &data,
                sum.as_deref(),
            )
        })
        .transpose()
    }

    pub(super) fn list(&self) -> Result<Vec<PlanEntry>, StoreError> {
        let rows = self.with(|c| {
            c.query(
                "SELECT id, robot, algorithm, samples, duration, max_error FROM plans ORDER BY seq DESC",
                &[],
            )
        })?;
        Ok(rows
            .iter()
            .map(|r| {
                let name: String = r.get(2);
                PlanEntry {
                    id: r.get(0),
                    robot: r.get(1),
                    algorithm: algorithm_named(&name),
                    samples: r.get::<_, i64>(3) as usize,
                    duration: r.get(4),
                    max_error: r.get(5),
                }
            })
            .collect())
    }

    pub(super) fn usage(&self) -> Result<(usize, usize), StoreError> {
        self.with(usage)
    }
}

impl Drop for Postgres {
    /// The client closes on a runtime of its own, which cannot run on a thread inside the
    /// server's: close it on a plain thread.
    fn drop(&mut self) {
        if let Some(client) = self.client.get_mut().ok().and_then(Option::take) {
            let _ = std::thread::spawn(move || drop(client)).join();
        }
    }
}

/// (plans, bytes) in the database.
fn usage(c: &mut impl GenericClient) -> Result<(usize, usize), postgres::Error> {
    let row = c.query_one(
        "SELECT count(*), coalesce(sum(bytes), 0)::BIGINT FROM plans",
        &[],
    )?;
    Ok((row.get::<_, i64>(0) as usize, row.get::<_, i64>(1) as usize))
}

/// Deletes the oldest plans while the store is past either bound (their trajectories go
/// with them, by the foreign key).
fn evict(c: &mut impl GenericClient, bounds: StoreBounds) -> Result<(), postgres::Error> {
    let (mut plans, mut bytes) = usage(c)?;
    while plans > bounds.max_plans || bytes > bounds.max_bytes {
        let Some(row) = c.query_opt(
            "DELETE FROM plans WHERE seq = (SELECT min(seq) FROM plans) RETURNING bytes",
            &[],
        )?
        else {
            break;
        };
        plans -= 1;
        bytes = bytes.saturating_sub(row.get::<_, i64>(0) as usize);
    }
    Ok(())
}

/// The store's URL without its password (in its user part or as a `password` or
/// `sslpassword` parameter), for messages and logs.
pub(super) fn redacted(url: &str) -> String {
    let (base, query) = match url.split_once('?') {
        Some((base, query)) => (base, Some(query)),
        None => (url, None),
    };
    let base = match (base.find("://"), base.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => match base[scheme + 3..at].split_once(':') {
            Some((user, _)) => format!("{}{user}:***{}", &base[..scheme + 3], &base[at..]),
            None => base.to_owned(),
        },
        _ => base.to_owned(),
    };
    let Some(query) = query else {
        return base;
    };
    let secret = |key: &str| {
        ["password", "sslpassword"]
            .iter()
            .any(|k| key.eq_ignore_ascii_case(k))
    };
    let query: Vec<String> = query
        .split('&')
        .map(|pair| match pair.split_once('=') {
            Some((key, _)) if secret(key) => format!("{key}=***"),
            _ => pair.to_owned(),
        })
        .collect();
    format!("{base}?{}", query.join("&"))
}

#[cfg(test)]
mod tests {
    use super::redacted;

    #[test]
    fn passwords_never_show_in_the_url_given_back() {
        for (url, shown) in [
            ("postgres://u:pw@h/db", "postgres://u:***@h/db"),
            (
                "postgres://u@h/db?password=p@ss&sslmode=disable",
                "postgres://u@h/db?password=***&sslmode=disable",
            ),
            (
                "postgresql://h/db?user=u&PASSWORD=x&sslpassword=y",
                "postgresql://h/db?user=u&PASSWORD=***&sslpassword=***",
            ),
            ("postgres://h/db", "postgres://h/db"),
        ] {
            assert_eq!(redacted(url), shown);
        }
    }
}

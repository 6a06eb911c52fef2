//! What the SQLite store checks at start, so that damage is reported rather than served
//! or silently accepted: SQLite's own quick check of the file (refusing a damaged one),
//! and a record beside the file of the last plan committed. SQLite drops the end of a
//! damaged log without a word, and an emptied file opens as an empty store; the record
//! tells both from a store that was always this small.

use rusqlite::{Connection, OptionalExtension};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The record of the last plan committed, `<file>.last-seq` beside the database: one
/// number, rewritten after each commit, without a sync. After a crash it may lag the
/// file (a loss is then under-reported); after a power cut it may be ahead of what
/// SQLite kept (`synchronous = NORMAL` may lose the last commits), and that loss is real
/// and reported too.
#[derive(Debug)]
pub(super) struct Committed {
    path: PathBuf,
}

impl Committed {
    /// The record beside the database at `db`.
    pub(super) fn beside(db: &Path) -> Self {
        let mut name = db.as_os_str().to_owned();
        name.push(".last-seq");
        Self { path: name.into() }
    }

    /// Records that plan `seq` was committed.
    pub(super) fn record(&self, seq: i64) {
        // A record that cannot be written only weakens the next start's check.
        let _ = std::fs::write(&self.path, seq.to_string());
    }

    /// The last plan recorded, if the record exists and reads.
    fn read(&self) -> Option<i64> {
        std::fs::read_to_string(&self.path)
            .ok()?
            .trim()
            .parse()
            .ok()
    }
}

/// Checks the open database at `path` (`was_empty`: the file had 0 bytes before it was
/// opened) and reports what it finds; an error names the damage when the file fails
/// SQLite's quick check.
pub(super) fn check(
    conn: &Connection,
    path: &Path,
    was_empty: bool,
    committed: &Committed,
) -> Result<(), String> {
    let store = format!("sqlite://{}", path.display());
    let started = Instant::now();
    let verdict: String = conn
        .query_row("PRAGMA quick_check(1)", [], |r| r.get(0))
        .map_err(|e| format!("the integrity check could not run: {e}"))?;
    let took_ms = started.elapsed().as_secs_f64() * 1e3;
    if verdict != "ok" {
        return Err(format!(
            "the integrity check found damage ({verdict}) in {took_ms:.1} ms: restore the file from a backup, \
             or recover what it holds with `sqlite3 {} .recover`",
            path.display()
        ));
    }
    tracing::info!(%store, took_ms, "plan store integrity checked");
    // The highest plan number the file ever gave out, kept by SQLite across deletions.
    let highest: i64 = conn
        .query_row(
            "SELECT seq FROM sqlite_sequence WHERE name = 'plans'",
            [],
            |r| r.get(0),
        )
        .optional()
        .map_err(|e| format!("reading the plan numbers failed: {e}"))?
        .unwrap_or(0);
    match committed.read() {
        Some(recorded) if recorded > highest => tracing::error!(
            %store,
            recorded,
            highest,
            lost = recorded - highest,
            "the plan store has lost plans it had committed: the file's last plan is number {highest}, \
             but plan {recorded} was committed before (the file was emptied, replaced or its log damaged)"
        ),
        None if was_empty => tracing::warn!(
            %store,
            "the plan store file was empty (0 bytes): starting an empty store"
        ),
        _ => {}
    }
    Ok(())
}

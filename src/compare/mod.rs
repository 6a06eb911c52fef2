//! The paper's experiments on any plan request: every algorithm over the same seeds,
//! (1) at an equal budget per plan (Table 1: FK evaluations, and separately wall time),
//! (2) to an equal precision (Table 2: time and evaluations to plan the whole path inside
//! an error band), and (3) BAS parameter sweeps (Figs. 4–6: n, c1, c2).
//!
//! `options.rs` is what to run, `run.rs` builds every variant task before the first run
//! and plans them, `report.rs` holds the runs and the rows computed from them.

mod options;
mod report;
mod run;

pub use options::{CompareOptions, Sweep, SweepParameter};
pub use report::{Experiment, Report, Row, Run, Stat};
pub use run::compare;

pub use options::documented_bounds;

use crate::ValidationError;

/// Why a comparison did not finish.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The plan request is invalid (pointers into the request).
    #[error("{0}")]
    Request(ValidationError),
    /// An option is invalid (pointers into the options).
    #[error("{0}")]
    Options(ValidationError),
    /// The caller raised the cancellation flag.
    #[error("the comparison was cancelled")]
    Cancelled,
}

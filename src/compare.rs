//! The paper's experiments on any plan request: every algorithm over the same seeds,
//! (1) at an equal budget per plan (Table 1: FK evaluations, and separately wall time),
//! (2) to an equal precision (Table 2: time and evaluations to plan the whole path inside
//! an error band), and (3) BAS parameter sweeps (Figs. 4–6: n, c1, c2).
//!
//! Every number in a table is computed by [`Report::aggregate`] from the runs the report
//! lists, so a reader (or a test) can recompute any cell from the JSON.

use crate::solve::Budget;
use crate::task::SolverRequest;
use crate::{Limits, PlanRequest, RobotLibrary, Task, Trajectory, ValidationError};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// The algorithms compared by default: the paper's five and the DLS baseline.
/// Taken from the solver validation's own table, so the two cannot disagree.
pub const ALL_ALGORITHMS: [&str; 6] = {
    let t = crate::task::ALGORITHMS;
    [t[0].0, t[1].0, t[2].0, t[3].0, t[4].0, t[5].0]
};

/// Round cap in budget mode: high enough that only the budget stops a sample.
const BUDGET_MAX_ROUNDS: u32 = 1_000_000;

/// What to run. Over HTTP this is the body of `POST /v1/comparisons` next to the plan
/// request; absent fields take the defaults below.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct CompareOptions {
    /// Runs per algorithm and setting.
    #[cfg_attr(feature = "server", schema(minimum = 1, maximum = 100))]
    pub runs: u32,
    /// Seeds are `first_seed .. first_seed + runs`.
    pub first_seed: u64,
    /// Algorithms, by request name (at most the six).
    pub algorithms: Vec<String>,
    /// Equal-evaluation budget per sample (Table 1); `null` skips it.
    #[cfg_attr(feature = "server", schema(minimum = 1, maximum = 100000))]
    pub evaluations_per_sample: Option<u64>,
    /// Equal-time budget per sample, µs (Table 1); `null` skips it.
    #[cfg_attr(feature = "server", schema(exclusive_minimum = 0.0, maximum = 1e6))]
    pub microseconds_per_sample: Option<f64>,
    /// Error bands of the equal-precision experiment (Table 2), m; empty skips it.
    pub bands: Vec<f64>,
    /// BAS parameter sweeps (Figs. 4–6); empty skips them.
    pub sweeps: Vec<Sweep>,
}

/// One BAS parameter swept over values.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Sweep {
    /// `explorations`, `c1` or `c2`.
    pub parameter: String,
    /// Values (at most 10), each validated as the solver parameter would be.
    pub values: Vec<f64>,
}

/// Most runs per row.
const MAX_RUNS: u32 = 100;
/// Most bands, sweeps, or values per sweep.
const MAX_LIST: usize = 10;

impl Default for CompareOptions {
    fn default() -> Self {
        let sweep = |p: &str, v: [f64; 3]| Sweep {
            parameter: p.to_owned(),
            values: v.to_vec(),
        };
        Self {
            runs: 25,
            first_seed: 1,
            algorithms: ALL_ALGORITHMS.iter().map(|s| s.to_string()).collect(),
            evaluations_per_sample: Some(500),
            microseconds_per_sample: Some(50.0),
            bands: vec![1e-3],
            sweeps: vec![
                sweep("explorations", [1.0, 5.0, 50.0]),
                sweep("c1", [0.5, 5.0, 25.0]),
                sweep("c2", [0.5, 5.0, 25.0]),
            ],
        }
    }
}

impl CompareOptions {
    /// Checks the options' own bounds (pointers relative to the options); the algorithms,
    /// bands and sweep values are checked again as solver settings when the runs are set up.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let mut errors = Vec::new();
        let mut push =
            |pointer: String, message: String| errors.push(crate::FieldError { pointer, message });
        if !(1..=MAX_RUNS).contains(&self.runs) {
            push(
                "/runs".into(),
                format!("must be within [1, {MAX_RUNS}] (got {})", self.runs),
            );
        }
        if self.first_seed.checked_add(u64::from(self.runs)).is_none() {
            push(
                "/first_seed".into(),
                "first_seed + runs must fit in 64 bits".into(),
            );
        }
        for (i, a) in self.algorithms.iter().enumerate() {
            if !ALL_ALGORITHMS.contains(&a.as_str()) {
                push(
                    format!("/algorithms/{i}"),
                    format!(
                        "unknown algorithm '{a}'; known: {}",
                        ALL_ALGORITHMS.join(", ")
                    ),
                );
            } else if self.algorithms[..i].contains(a) {
                push(format!("/algorithms/{i}"), format!("'{a}' is listed twice"));
            }
        }
        if let Some(n) = self.evaluations_per_sample
            && !(1..=100_000).contains(&n)
        {
            push(
                "/evaluations_per_sample".into(),
                format!("must be within [1, 100000] (got {n})"),
            );
        }
        if let Some(us) = self.microseconds_per_sample
            && !(us.is_finite() && us > 0.0 && us <= 1e6)
        {
            push(
                "/microseconds_per_sample".into(),
                format!("must be > 0 and <= 1000000 (got {us})"),
            );
        }
        if self.bands.len() > MAX_LIST {
            push("/bands".into(), format!("at most {MAX_LIST} bands"));
        }
        for (i, b) in self.bands.iter().enumerate() {
            if !(b.is_finite() && *b > 0.0 && *b <= 1.0) {
                push(
                    format!("/bands/{i}"),
                    format!("must be > 0 and <= 1 (got {b})"),
                );
            }
        }
        if self.sweeps.len() > MAX_LIST {
            push("/sweeps".into(), format!("at most {MAX_LIST} sweeps"));
        }
        for (i, sw) in self.sweeps.iter().enumerate() {
            if !["explorations", "c1", "c2"].contains(&sw.parameter.as_str()) {
                push(
                    format!("/sweeps/{i}/parameter"),
                    format!(
                        "unknown sweep parameter '{}'; known: explorations, c1, c2",
                        sw.parameter
                    ),
                );
            }
            if sw.parameter == "explorations" {
                for (j, v) in sw.values.iter().enumerate() {
                    if v.fract() != 0.0 || !v.is_finite() {
                        push(
                            format!("/sweeps/{i}/values/{j}"),
                            format!("explorations must be a whole number (got {v})"),
                        );
                    }
                }
            }
            if sw.values.is_empty() || sw.values.len() > MAX_LIST {
                push(
                    format!("/sweeps/{i}/values"),
                    format!("must hold 1 to {MAX_LIST} values (got {})", sw.values.len()),
                );
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(ValidationError { errors })
        }
    }
}

/// One plan of one experiment.
#[derive(Debug, Clone, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Run {
    /// `budget-evaluations`, `budget-time`, `precision` or `sweep`.
    pub experiment: String,
    /// Algorithm name.
    pub algorithm: String,
    /// The setting within the experiment (`band=0.001`, `c1=5`, ...).
    pub setting: String,
    /// Seed of the run.
    pub seed: u64,
    /// Wall time of the plan (ms).
    pub solve_ms: f64,
    /// Forward-kinematics evaluations.
    pub fk_evaluations: u64,
    /// Largest error over the whole plan (m).
    pub max_error: f64,
    /// Largest error in the steady-state window (m).
    pub steady_max_error: f64,
    /// Mean |error| per axis X, Y, Z in the steady-state window (m).
    pub steady_mean_abs_xyz: [f64; 3],
    /// Samples that missed the error band.
    pub flagged_samples: u64,
    /// Steps × joints over the velocity limit (must be 0).
    pub velocity_violations: u64,
    /// RMS joint acceleration (rad/s²): the velocity-oscillation measure.
    pub rms_joint_acceleration: f64,
}

/// Mean and standard deviation (population) of a quantity over runs.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

impl Stat {
    fn of(values: impl Iterator<Item = f64>) -> Stat {
        let v: Vec<f64> = values.collect();
        if v.is_empty() {
            return Stat {
                mean: 0.0,
                std: 0.0,
            };
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
        Stat {
            mean,
            std: var.sqrt(),
        }
    }
}

/// One table row: an algorithm (and setting) over its runs.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Row {
    /// Experiment of the runs.
    pub experiment: String,
    /// Algorithm.
    pub algorithm: String,
    /// Setting.
    pub setting: String,
    /// Runs aggregated.
    pub runs: u32,
    /// Runs that missed the band somewhere (precision: "failed").
    pub failed_runs: u32,
    /// Steady-state mean |error| per axis.
    pub steady_xyz: [Stat; 3],
    /// Steady-state max error.
    pub steady_max_error: Stat,
    /// Largest max error over the runs (m).
    pub worst_max_error: f64,
    /// Plan time (ms).
    pub solve_ms: Stat,
    /// FK evaluations.
    pub fk_evaluations: Stat,
    /// RMS joint acceleration.
    pub rms_joint_acceleration: Stat,
    /// Velocity violations summed over the runs (must be 0).
    pub velocity_violations: u64,
}

/// Everything a comparison produced.
#[derive(Debug, Clone, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Report {
    /// Robot id.
    pub robot: String,
    /// Samples per plan.
    pub samples: usize,
    /// The options used.
    pub options: CompareOptions,
    /// Seeds used, in order.
    pub seeds: Vec<u64>,
    /// Every run.
    pub runs: Vec<Run>,
    /// Aggregates, one per (experiment, algorithm, setting), in run order.
    pub rows: Vec<Row>,
}

/// Why a comparison did not finish.
#[derive(Debug)]
pub enum CompareError {
    /// The request, or a setting derived from it, is invalid.
    Invalid(ValidationError),
    /// The caller raised the cancellation flag.
    Cancelled,
}

impl std::fmt::Display for CompareError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CompareError::Invalid(e) => e.fmt(f),
            CompareError::Cancelled => f.write_str("the comparison was cancelled"),
        }
    }
}

impl From<ValidationError> for CompareError {
    fn from(e: ValidationError) -> Self {
        CompareError::Invalid(e)
    }
}

/// Runs the experiments of `options` on `request`, one plan at a time (so that timings
/// are not disturbed by each other). `cancel` stops it between samples.
pub fn compare(
    request: &PlanRequest,
    library: &RobotLibrary,
    limits: &Limits,
    options: &CompareOptions,
    cancel: &AtomicBool,
) -> Result<Report, CompareError> {
    options.validate()?;
    let seeds: Vec<u64> = (0..u64::from(options.runs))
        .map(|i| options.first_seed + i)
        .collect();
    let base = request.validate(library, limits)?;
    let mut runs = Vec::new();
    let steps = base.samples().saturating_sub(1).max(1) as u64;
    let mut each = |experiment: &str,
                    algorithm: &str,
                    setting: String,
                    task: &Task|
     -> Result<(), CompareError> {
        for &seed in &seeds {
            let traj =
                crate::plan(&task.with_seed(seed), cancel).map_err(|_| CompareError::Cancelled)?;
            runs.push(record(experiment, algorithm, &setting, seed, &traj));
        }
        Ok(())
    };
    for algorithm in &options.algorithms {
        // One generation per round, so that a population method's last round passes the
        // budget by at most one generation (its population carries over between rounds).
        let population = !["bas", "dls"].contains(&algorithm.as_str());
        let task = with_solver(request, library, limits, algorithm, None, |s| {
            if population {
                s.iterations = Some(1);
            }
        })?;
        if let Some(n) = options.evaluations_per_sample {
            let t = task.with_budget(Budget::Evaluations(n), BUDGET_MAX_ROUNDS);
            each(
                "budget-evaluations",
                algorithm,
                format!("{} evaluations/plan", n * steps),
                &t,
            )?;
        }
        if let Some(us) = options.microseconds_per_sample {
            let t = task.with_budget(
                Budget::Time(Duration::from_secs_f64(us * 1e-6)),
                BUDGET_MAX_ROUNDS,
            );
            each(
                "budget-time",
                algorithm,
                format!("{} ms/plan", us * steps as f64 / 1e3),
                &t,
            )?;
        }
        for &band in &options.bands {
            let t = with_solver(request, library, limits, algorithm, Some(band), |_| {})?;
            each("precision", algorithm, format!("band={band}"), &t)?;
        }
    }
    for (i, sweep) in options.sweeps.iter().enumerate() {
        let param = &sweep.parameter;
        for (j, &v) in sweep.values.iter().enumerate() {
            let t = with_solver(request, library, limits, "bas", None, |s| {
                match param.as_str() {
                    "explorations" => s.explorations = Some(v as u64),
                    "c1" => s.c1 = Some(v),
                    "c2" => s.c2 = Some(v),
                    _ => {}
                }
            })
            .map_err(|e| {
                // Name the sweep value, not the solver field it became.
                let why: Vec<String> = e.errors.into_iter().map(|f| f.message).collect();
                ValidationError::one(format!("/sweeps/{i}/values/{j}"), why.join("; "))
            })?;
            each("sweep", "bas", format!("{param}={v}"), &t)?;
        }
    }
    let mut report = Report {
        robot: base.robot().id().to_owned(),
        samples: base.samples(),
        options: options.clone(),
        seeds,
        runs,
        rows: Vec::new(),
    };
    let mut keys: Vec<(String, String, String)> = Vec::new();
    for r in &report.runs {
        let k = (r.experiment.clone(), r.algorithm.clone(), r.setting.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    report.rows = keys
        .iter()
        .map(|(e, a, s)| report.aggregate(e, a, s))
        .collect();
    Ok(report)
}

/// The request's task with `algorithm` (its own parameters only if it is the request's
/// algorithm), an optional band, and `edit` applied to the solver fields.
fn with_solver(
    request: &PlanRequest,
    library: &RobotLibrary,
    limits: &Limits,
    algorithm: &str,
    band: Option<f64>,
    edit: impl FnOnce(&mut SolverRequest),
) -> Result<Task, ValidationError> {
    let mut r = request.clone();
    let own = r.solver.algorithm.as_deref().unwrap_or("bas") == algorithm;
    if !own {
        r.solver = SolverRequest {
            algorithm: Some(algorithm.to_owned()),
            error_band: r.solver.error_band,
            max_rounds: r.solver.max_rounds,
            predict: r.solver.predict,
            ..SolverRequest::default()
        };
    }
    r.solver.seed = Some(0);
    if let Some(b) = band {
        r.solver.error_band = Some(b);
    }
    edit(&mut r.solver);
    r.validate(library, limits)
}

fn record(experiment: &str, algorithm: &str, setting: &str, seed: u64, t: &Trajectory) -> Run {
    let s = t.summary();
    Run {
        experiment: experiment.to_owned(),
        algorithm: algorithm.to_owned(),
        setting: setting.to_owned(),
        seed,
        solve_ms: s.solve_ms,
        fk_evaluations: s.fk_evaluations,
        max_error: s.max_error,
        steady_max_error: s.steady_state.max_error,
        steady_mean_abs_xyz: s.steady_state.mean_abs_xyz,
        flagged_samples: s.flagged_samples,
        velocity_violations: s.velocity_violations,
        rms_joint_acceleration: s.rms_joint_acceleration,
    }
}

impl Report {
    /// The row of (experiment, algorithm, setting), computed from the listed runs.
    pub fn aggregate(&self, experiment: &str, algorithm: &str, setting: &str) -> Row {
        let runs: Vec<&Run> = self
            .runs
            .iter()
            .filter(|r| {
                r.experiment == experiment && r.algorithm == algorithm && r.setting == setting
            })
            .collect();
        let stat = |f: &dyn Fn(&Run) -> f64| Stat::of(runs.iter().map(|r| f(r)));
        Row {
            experiment: experiment.to_owned(),
            algorithm: algorithm.to_owned(),
            setting: setting.to_owned(),
            runs: runs.len() as u32,
            failed_runs: runs.iter().filter(|r| r.flagged_samples > 0).count() as u32,
            steady_xyz: [0, 1, 2].map(|ax| stat(&|r| r.steady_mean_abs_xyz[ax])),
            steady_max_error: stat(&|r| r.steady_max_error),
            worst_max_error: runs.iter().map(|r| r.max_error).fold(0.0, f64::max),
            solve_ms: stat(&|r| r.solve_ms),
            fk_evaluations: stat(&|r| r.fk_evaluations as f64),
            rms_joint_acceleration: stat(&|r| r.rms_joint_acceleration),
            velocity_violations: runs.iter().map(|r| r.velocity_violations).sum(),
        }
    }

    /// The rows of one experiment, in run order.
    fn rows_of(&self, experiment: &str) -> Vec<&Row> {
        self.rows
            .iter()
            .filter(|r| r.experiment == experiment)
            .collect()
    }

    /// The tables as Markdown.
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        let pm = |s: Stat| format!("{:.3e} ± {:.1e}", s.mean, s.std);
        let ms = |s: Stat| format!("{:.2} ± {:.2}", s.mean, s.std);
        let _ = writeln!(
            out,
            "Robot `{}`, {} samples, {} runs per row (seeds {}..={}).\n",
            self.robot,
            self.samples,
            self.options.runs,
            self.seeds.first().unwrap_or(&0),
            self.seeds.last().unwrap_or(&0)
        );
        for (experiment, title) in [
            (
                "budget-evaluations",
                "Equal budget: FK evaluations (Table 1)",
            ),
            ("budget-time", "Equal budget: wall time (Table 1)"),
        ] {
            let rows = self.rows_of(experiment);
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(
                out,
                "### {title}\n\n| algorithm | budget | steady-state mean \\|e\\| X (m) | Y (m) | Z (m) | max error (m), worst run | evaluations | time (ms) | violations |\n|---|---|---|---|---|---|---|---|---|"
            );
            for r in rows {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {:.3e} | {:.0} | {} | {} |",
                    r.algorithm,
                    r.setting,
                    pm(r.steady_xyz[0]),
                    pm(r.steady_xyz[1]),
                    pm(r.steady_xyz[2]),
                    r.worst_max_error,
                    r.fk_evaluations.mean,
                    ms(r.solve_ms),
                    r.velocity_violations
                );
            }
            out.push('\n');
        }
        let rows = self.rows_of("precision");
        if !rows.is_empty() {
            let _ = writeln!(
                out,
                "### Equal precision: the whole path inside the band (Table 2)\n\n| algorithm | band | time (ms) | evaluations | failed runs | violations |\n|---|---|---|---|---|---|"
            );
            for r in rows {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {:.0} ± {:.0} | {} of {} | {} |",
                    r.algorithm,
                    r.setting.trim_start_matches("band="),
                    ms(r.solve_ms),
                    r.fk_evaluations.mean,
                    r.fk_evaluations.std,
                    r.failed_runs,
                    r.runs,
                    r.velocity_violations
                );
            }
            out.push('\n');
        }
        let rows = self.rows_of("sweep");
        if !rows.is_empty() {
            let _ = writeln!(
                out,
                "### BAS parameter sweeps (Figs. 4–6)\n\n| setting | time (ms) | steady-state max error (m) | RMS joint acceleration (rad/s²) | flagged runs | violations |\n|---|---|---|---|---|---|"
            );
            for r in rows {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} of {} | {} |",
                    r.setting,
                    ms(r.solve_ms),
                    pm(r.steady_max_error),
                    pm(r.rms_joint_acceleration),
                    r.failed_runs,
                    r.runs,
                    r.velocity_violations
                );
            }
        }
        out
    }
}

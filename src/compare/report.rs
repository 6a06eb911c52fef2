//! What a comparison produced: every run, and one row per (experiment, algorithm,
//! setting) computed from the runs the report lists, so a reader (or a test) can
//! recompute any cell from the JSON. The Markdown tables are the command line's.

use super::CompareOptions;
use crate::Trajectory;
use crate::solve::Algorithm;
use serde::Serialize;

/// The paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum Experiment {
    /// Table 1: the same number of FK evaluations per sample for every algorithm.
    BudgetEvaluations,
    /// Table 1: the same wall time per sample.
    BudgetTime,
    /// Table 2: the whole path inside a band.
    Precision,
    /// Figs. 4–6: BAS with one parameter varied.
    Sweep,
}

/// One plan of one experiment.
#[derive(Debug, Clone, Serialize)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Run {
    /// The experiment.
    pub experiment: Experiment,
    /// Algorithm.
    pub algorithm: Algorithm,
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

impl Run {
    /// The run's figures from its plan.
    pub(crate) fn of(
        experiment: Experiment,
        algorithm: Algorithm,
        setting: &str,
        seed: u64,
        t: &Trajectory,
    ) -> Run {
        let s = t.summary();
        Run {
            experiment,
            algorithm,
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

    fn is_of(&self, experiment: Experiment, algorithm: Algorithm, setting: &str) -> bool {
        self.experiment == experiment && self.algorithm == algorithm && self.setting == setting
    }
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
    pub experiment: Experiment,
    /// Algorithm.
    pub algorithm: Algorithm,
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

impl Report {
    /// A report of `runs`, with its rows computed from them.
    pub(crate) fn new(
        robot: String,
        samples: usize,
        options: CompareOptions,
        runs: Vec<Run>,
    ) -> Report {
        let mut report = Report {
            robot,
            samples,
            seeds: options.seeds(),
            options,
            runs,
            rows: Vec::new(),
        };
        let mut keys: Vec<(Experiment, Algorithm, &str)> = Vec::new();
        for r in &report.runs {
            let k = (r.experiment, r.algorithm, r.setting.as_str());
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
        let rows = keys
            .iter()
            .map(|&(e, a, s)| report.aggregate(e, a, s))
            .collect();
        report.rows = rows;
        report
    }

    /// The row of (experiment, algorithm, setting), computed from the listed runs.
    pub fn aggregate(&self, experiment: Experiment, algorithm: Algorithm, setting: &str) -> Row {
        let runs: Vec<&Run> = self
            .runs
            .iter()
            .filter(|r| r.is_of(experiment, algorithm, setting))
            .collect();
        let stat = |f: &dyn Fn(&Run) -> f64| Stat::of(runs.iter().map(|r| f(r)));
        Row {
            experiment,
            algorithm,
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
    pub fn rows_of(&self, experiment: Experiment) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(move |r| r.experiment == experiment)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(algorithm: Algorithm, seed: u64, ms: f64, flagged: u64) -> Run {
        Run {
            experiment: Experiment::Precision,
            algorithm,
            setting: "band=0.001".into(),
            seed,
            solve_ms: ms,
            fk_evaluations: 100 * seed,
            max_error: ms * 1e-3,
            steady_max_error: 1e-5,
            steady_mean_abs_xyz: [1e-6, 2e-6, 3e-6],
            flagged_samples: flagged,
            velocity_violations: 0,
            rms_joint_acceleration: 0.1,
        }
    }

    #[test]
    fn rows_are_computed_from_the_runs_they_group() {
        let runs = vec![
            run(Algorithm::Bas, 1, 1.0, 0),
            run(Algorithm::Pso, 1, 10.0, 2),
            run(Algorithm::Bas, 2, 3.0, 0),
            run(Algorithm::Pso, 2, 12.0, 0),
        ];
        let options = CompareOptions {
            runs: 2,
            ..CompareOptions::default()
        };
        let report = Report::new("r".into(), 151, options, runs);
        assert_eq!(report.seeds, [1, 2]);
        assert_eq!(report.rows.len(), 2);
        let bas = &report.rows[0];
        assert_eq!(
            (bas.algorithm, bas.runs, bas.failed_runs),
            (Algorithm::Bas, 2, 0)
        );
        assert_eq!(
            bas.solve_ms,
            Stat {
                mean: 2.0,
                std: 1.0
            }
        );
        assert_eq!(bas.fk_evaluations.mean, 150.0);
        assert_eq!(bas.worst_max_error, 3e-3);
        let pso = &report.rows[1];
        assert_eq!(pso.failed_runs, 1);
        assert_eq!(report.rows_of(Experiment::Precision).count(), 2);
        assert_eq!(report.rows_of(Experiment::Sweep).count(), 0);
    }
}

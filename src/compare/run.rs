//! Running a comparison: every variant of the request's task is built (and its settings
//! checked) before the first plan runs, then each is planned once per seed, one plan at
//! a time so that timings do not disturb each other.

use super::report::{Experiment, Report, Run};
use super::{CompareError, CompareOptions, SweepParameter};
use crate::solve::{Algorithm, Budget, Directions, MethodRequest, SolverRequest, SolverSettings};
use crate::task::TimingRequest;
use crate::validation::{Limits, Problems};
use crate::{PlanRequest, RobotLibrary, Task};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Round cap in budget mode: high enough that only the budget stops a sample.
const BUDGET_MAX_ROUNDS: u32 = 1_000_000;

/// One row's task: what it runs for every seed.
struct Variant {
    experiment: Experiment,
    algorithm: Algorithm,
    setting: String,
    task: Task,
}

/// Runs the experiments of `options` on `request`. `cancel` stops it between samples.
pub fn compare(
    request: &PlanRequest,
    library: &RobotLibrary,
    limits: &Limits,
    options: &CompareOptions,
    cancel: &AtomicBool,
) -> Result<Report, CompareError> {
    options.validate().map_err(CompareError::Options)?;
    // The paper's experiments run under the paper's constant time law, and BAS draws
    // the paper's directions, unless the request names its own.
    let mut request = request.clone();
    request.timing.get_or_insert(TimingRequest::Constant);
    paper_directions(&mut request.solver.method);
    let base = request
        .validate(library, limits)
        .map_err(CompareError::Request)?;
    let variants = variants(&request, &base, options, limits)?;
    let seeds = options.seeds();
    let mut runs = Vec::with_capacity(variants.len() * seeds.len());
    for v in &variants {
        for &seed in &seeds {
            let traj = crate::plan(&v.task.with_seed(seed), cancel)
                .map_err(|_| CompareError::Cancelled)?;
            runs.push(Run::of(v.experiment, v.algorithm, &v.setting, seed, &traj));
        }
    }
    Ok(Report::new(
        base.robot().id().to_owned(),
        base.samples(),
        options.clone(),
        runs,
    ))
}

/// Every variant of `base` that `options` asks for, in report order. A sweep value that
/// is not a valid BAS parameter is an error at its place in the options.
fn variants(
    request: &PlanRequest,
    base: &Task,
    options: &CompareOptions,
    limits: &Limits,
) -> Result<Vec<Variant>, CompareError> {
    let steps = base.samples().saturating_sub(1).max(1) as u64;
    let mut out = Vec::new();
    for &algorithm in &options.algorithms {
        let task = base.with_solver(|s| *s = settings_for(request, base, algorithm, limits));
        let mut variant = |experiment, setting: String, task: Task| {
            out.push(Variant {
                experiment,
                algorithm,
                setting,
                task,
            })
        };
        // One generation per round in budget mode, so that a population method's last
        // round passes the budget by at most one generation.
        let budgeted = task.with_solver(|s| {
            if let Some(p) = s.population_mut() {
                p.iterations = 1;
            }
        });
        if let Some(n) = options.evaluations_per_sample {
            variant(
                Experiment::BudgetEvaluations,
                format!("{} evaluations/plan", n * steps),
                budgeted.with_budget(Budget::Evaluations(n), BUDGET_MAX_ROUNDS),
            );
        }
        if let Some(us) = options.microseconds_per_sample {
            let per_sample = Budget::Time(Duration::from_secs_f64(us * 1e-6));
            variant(
                Experiment::BudgetTime,
                format!("{} ms/plan", us * steps as f64 / 1e3),
                budgeted.with_budget(per_sample, BUDGET_MAX_ROUNDS),
            );
        }
        for &band in &options.bands {
            variant(
                Experiment::Precision,
                format!("band={band}"),
                task.with_band(band),
            );
        }
    }
    let mut p = Problems::default();
    for (i, sweep) in options.sweeps.iter().enumerate() {
        for (j, &value) in sweep.values.iter().enumerate() {
            let mut bas = match &request.solver.method {
                MethodRequest::Bas(own) => own.clone(),
                _ => Default::default(),
            };
            match sweep.parameter {
                SweepParameter::Explorations => bas.explorations = Some(value as u64),
                SweepParameter::C1 => bas.c1 = Some(value),
                SweepParameter::C2 => bas.c2 = Some(value),
            }
            let mut sub = Problems::default();
            let params = bas.validate(&mut sub, limits);
            if let Err(e) = sub.finish() {
                // Name the sweep value, not the solver field it became.
                let why: Vec<String> = e.errors.into_iter().map(|f| f.message).collect();
                p.push(format!("/sweeps/{i}/values/{j}"), why.join("; "));
            }
            if let Some(params) = params {
                out.push(Variant {
                    experiment: Experiment::Sweep,
                    algorithm: Algorithm::Bas,
                    setting: format!("{}={value}", sweep.parameter.name()),
                    task: base.with_solver(|s| *s = SolverSettings::Bas(params)),
                });
            }
        }
    }
    p.finish().map_err(CompareError::Options)?;
    Ok(out)
}

/// The settings of `algorithm` in a comparison: the request's own parameters for its own
/// algorithm; for any other, that algorithm's defaults with the request's band, round
/// cap and prediction.
fn settings_for(
    request: &PlanRequest,
    base: &Task,
    algorithm: Algorithm,
    limits: &Limits,
) -> SolverSettings {
    if algorithm == base.algorithm() {
        return base.solver.clone();
    }
    let mut solver = SolverRequest {
        common: request.solver.common.clone(),
        ..SolverRequest::of(algorithm)
    };
    paper_directions(&mut solver.method);
    let mut p = Problems::default();
    // The common settings passed with the request and every default is in range, so
    // this cannot fail; the base settings stand in if it ever did.
    solver
        .validate(&mut p, limits)
        .map_or_else(|| base.solver.clone(), |(_, settings)| settings)
}

/// BAS's directions as Algorithm 1 draws them (uniform in joint space) where `method`
/// names none: the comparison reproduces the paper's experiments.
fn paper_directions(method: &mut MethodRequest) {
    if let MethodRequest::Bas(bas) = method {
        bas.directions.get_or_insert(Directions::Joint);
    }
}

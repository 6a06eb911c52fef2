//! The paper's comparison: GA, PSO, firefly and QPSO as per-sample solvers, and the
//! `compare` experiments built on them.

use crate::support::requests::{checked_run, example, library, run, with_solver, without_timing};
use basplan::compare::{CompareOptions, Experiment, Sweep, SweepParameter, compare};
use basplan::solve::Algorithm;
use basplan::{Limits, PlanRequest};
use serde_json::{Value, json};
use std::sync::atomic::AtomicBool;

const POPULATION_METHODS: [&str; 4] = ["ga", "pso", "firefly", "qpso"];

/// Whole plans with every population method: within every limit (independent checker),
/// inside a 1e-3 m band, and identical for the same seed.
#[test]
fn population_methods_plan_within_limits_and_reproducibly() {
    for case in ["paper-case1-five-link.json", "paper-case2-iiwa7.json"] {
        for algorithm in POPULATION_METHODS {
            let req = with_solver(
                &example(case),
                json!({ "algorithm": algorithm, "seed": 3, "error_band": 1e-3 }),
            );
            let (a, checked) = checked_run(&req);
            assert_eq!(a.summary().flagged_samples, 0, "{case} {algorithm}");
            // The request's band, 1e-3 m, at every sample (the oracle's own errors).
            assert!(
                checked.max_error <= 1e-3 + 1e-12,
                "{case} {algorithm}: {checked:?}"
            );
            let b = run(&req);
            assert_eq!(
                without_timing(&a),
                without_timing(&b),
                "{case} {algorithm}: same seed, different plan"
            );
            let c = run(&with_solver(
                &example(case),
                json!({ "algorithm": algorithm, "seed": 4, "error_band": 1e-3 }),
            ));
            assert_ne!(
                a.joints(a.len() - 1),
                c.joints(c.len() - 1),
                "{case} {algorithm}: the seed has no effect"
            );
        }
    }
}

fn errors(request: &Value) -> Vec<(String, String)> {
    match PlanRequest::from_value(request) {
        Err(e) => e.errors,
        Ok(r) => match r.validate(&library(), &Limits::default()) {
            Ok(_) => Vec::new(),
            Err(e) => e.errors,
        },
    }
    .into_iter()
    .map(|e| (e.pointer, e.message))
    .collect()
}

#[test]
fn population_parameters_are_validated_per_algorithm() {
    let base = example("paper-case2-iiwa7.json");
    let bad = [
        (
            json!({ "algorithm": "ga", "inertia": 0.5 }),
            "/solver/inertia",
            "not a parameter of algorithm 'ga'",
        ),
        (
            json!({ "algorithm": "pso", "c1": 1.0 }),
            "/solver/c1",
            "not a parameter of algorithm 'pso'",
        ),
        (
            json!({ "algorithm": "ga", "population": 10, "elite": 10 }),
            "/solver/elite",
            "[0, 9]",
        ),
        (
            json!({ "algorithm": "qpso", "contraction": 0.0 }),
            "/solver/contraction",
            "must be > 0",
        ),
        (
            json!({ "algorithm": "firefly", "population": 1 }),
            "/solver/population",
            "[2, 1000]",
        ),
        (
            json!({ "algorithm": "pso", "max_velocity": 2.0 }),
            "/solver/max_velocity",
            "<= 1",
        ),
        (
            json!({ "algorithm": "annealing" }),
            "/solver/algorithm",
            "known: bas, dls, ga, pso, firefly, qpso",
        ),
    ];
    for (solver, pointer, words) in bad {
        let errs = errors(&with_solver(&base, solver.clone()));
        assert!(
            errs.iter().any(|(p, m)| p == pointer && m.contains(words)),
            "{solver}: expected {pointer} '{words}', got {errs:?}"
        );
    }
    for algorithm in POPULATION_METHODS {
        let ok = errors(&with_solver(
            &base,
            json!({ "algorithm": algorithm, "population": 8, "iterations": 3 }),
        ));
        assert!(ok.is_empty(), "{algorithm}: {ok:?}");
    }
}

/// The report lists its runs, and its rows are computed from them: recompute a few
/// cells by hand.
#[test]
fn the_report_is_computed_from_the_runs_it_lists() {
    let req = PlanRequest::from_value(&example("paper-case2-iiwa7.json")).expect("request");
    let options = CompareOptions {
        runs: 3,
        first_seed: 11,
        algorithms: vec![Algorithm::Bas, Algorithm::Pso, Algorithm::Dls],
        evaluations_per_sample: Some(100),
        microseconds_per_sample: None,
        bands: vec![1e-3],
        sweeps: vec![Sweep {
            parameter: SweepParameter::Explorations,
            values: vec![1.0, 5.0],
        }],
    };
    let report = compare(
        &req,
        &library(),
        &Limits::default(),
        &options,
        &AtomicBool::new(false),
    )
    .expect("compare");
    assert_eq!(report.seeds, vec![11, 12, 13]);
    // 3 algorithms × (budget + precision) + 2 sweep settings, 3 runs each.
    assert_eq!(report.rows.len(), 3 * 2 + 2);
    assert_eq!(report.runs.len(), report.rows.len() * 3);
    for row in &report.rows {
        assert_eq!(row.velocity_violations, 0, "{row:?}");
        assert_eq!(row.runs, 3);
    }
    let pso: Vec<_> = report
        .runs
        .iter()
        .filter(|r| r.experiment == Experiment::Precision && r.algorithm == Algorithm::Pso)
        .collect();
    assert_eq!(
        pso.iter().map(|r| r.seed).collect::<Vec<_>>(),
        vec![11, 12, 13]
    );
    let mean_ms = pso.iter().map(|r| r.solve_ms).sum::<f64>() / 3.0;
    let mean_x = pso.iter().map(|r| r.steady_mean_abs_xyz[0]).sum::<f64>() / 3.0;
    let row = report
        .rows
        .iter()
        .find(|r| r.experiment == Experiment::Precision && r.algorithm == Algorithm::Pso)
        .expect("pso row");
    assert!((row.solve_ms.mean - mean_ms).abs() <= 1e-12 * mean_ms.max(1.0));
    assert!((row.steady_xyz[0].mean - mean_x).abs() <= 1e-15);
    let var = pso
        .iter()
        .map(|r| (r.solve_ms - mean_ms).powi(2))
        .sum::<f64>()
        / 3.0;
    assert!((row.solve_ms.std - var.sqrt()).abs() <= 1e-9);
    // A run is a real plan: replaying its seed gives its evaluations.
    let replay = run(&with_solver(
        &example("paper-case2-iiwa7.json"),
        json!({ "algorithm": "pso", "seed": 12, "error_band": 1e-3 }),
    ));
    assert_eq!(replay.summary().fk_evaluations, pso[1].fk_evaluations);
    // At an equal evaluation budget every algorithm spends about the same.
    for r in report
        .runs
        .iter()
        .filter(|r| r.experiment == Experiment::BudgetEvaluations && r.algorithm != Algorithm::Dls)
    {
        let budget = 100 * 150;
        assert!(
            r.fk_evaluations >= budget && r.fk_evaluations < budget * 13 / 10,
            "{r:?}"
        );
    }
    // A sweep value that is not a valid BAS parameter is refused before any run: with
    // the cancellation flag already raised, the first run would answer `Cancelled`.
    let bad = CompareOptions {
        sweeps: vec![Sweep {
            parameter: SweepParameter::C1,
            values: vec![1.0, -1.0],
        }],
        ..options
    };
    match compare(
        &req,
        &library(),
        &Limits::default(),
        &bad,
        &AtomicBool::new(true),
    ) {
        Err(basplan::compare::CompareError::Options(e)) => {
            assert_eq!(e.errors[0].pointer, "/sweeps/0/values/1")
        }
        other => panic!("{:?}", other.map(|r| r.rows.len())),
    }
}

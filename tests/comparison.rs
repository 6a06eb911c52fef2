//! The paper's comparison: GA, PSO, firefly and QPSO as per-sample solvers, and the
//! `compare` experiments built on them.

mod common;

use basplan::compare::{CompareOptions, Sweep, compare};
use basplan::solve::Objective;
use basplan::{Limits, PlanRequest};
use common::{assert_within_limits, example, library, run, task, with_solver};
use serde_json::{Value, json};
use std::sync::atomic::AtomicBool;

const POPULATION_METHODS: [&str; 4] = ["ga", "pso", "firefly", "qpso"];

/// From a start far from the target, rounds lower the error a lot, and every round's
/// answer lies inside the box and is never worse than its start.
#[test]
fn each_solver_lowers_a_single_samples_error_inside_its_box() {
    let lib = library();
    let robot = lib.get("kuka-iiwa7-r800").expect("robot");
    let chain = robot.chain();
    let home = robot.home().to_vec();
    // A target the arm reaches by moving every joint 0.2 rad.
    let goal: Vec<f64> = home.iter().map(|q| q + 0.2).collect();
    let target = chain.position(&goal);
    let lower: Vec<f64> = home.iter().map(|q| q - 0.3).collect();
    let upper: Vec<f64> = home.iter().map(|q| q + 0.3).collect();
    for algorithm in ["bas", "dls", "ga", "pso", "firefly", "qpso"] {
        let t = task(&with_solver(
            &example("paper-case2-iiwa7.json"),
            json!({ "algorithm": algorithm, "seed": 7 }),
        ));
        let mut solver = t.solver().build(7, 7);
        let mut objective = Objective::new(chain, target, &lower, &upper, None);
        let mut current = home.clone();
        let start_fitness = objective.fitness(&current);
        let mut fitness = start_fitness;
        let mut best = vec![0.0; 7];
        for attempt in 0..30 {
            let f = solver.round(&mut objective, &current, fitness, &mut best, attempt);
            assert!(f <= fitness, "{algorithm}: a round made things worse");
            for (i, q) in best.iter().enumerate() {
                assert!(
                    (lower[i]..=upper[i]).contains(q),
                    "{algorithm}: joint {i} = {q} left its box"
                );
            }
            assert_eq!(f, objective.fitness(&best), "{algorithm}: fitness mismatch");
            current.copy_from_slice(&best);
            fitness = f;
        }
        assert!(
            fitness < start_fitness * 1e-4,
            "{algorithm}: error only fell from {} to {} m",
            start_fitness.sqrt(),
            fitness.sqrt()
        );
    }
}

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
            let a = run(&req);
            assert!(assert_within_limits(&req, &a) > 0);
            assert_eq!(a.summary().velocity_violations, 0);
            assert_eq!(a.summary().flagged_samples, 0, "{case} {algorithm}");
            assert!(a.summary().max_error <= 1e-3 + 1e-12, "{case} {algorithm}");
            let b = run(&req);
            let (mut ja, mut jb) = (
                serde_json::to_value(&a).expect("json"),
                serde_json::to_value(&b).expect("json"),
            );
            ja["summary"]["solve_ms"] = json!(0);
            jb["summary"]["solve_ms"] = json!(0);
            assert_eq!(ja, jb, "{case} {algorithm}: same seed, different plan");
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
            "within",
        ),
        (
            json!({ "algorithm": "firefly", "population": 1 }),
            "/solver/population",
            "[2, 1000]",
        ),
        (
            json!({ "algorithm": "pso", "max_velocity": 2.0 }),
            "/solver/max_velocity",
            "within",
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
        algorithms: vec!["bas".into(), "pso".into(), "dls".into()],
        evaluations_per_sample: Some(100),
        microseconds_per_sample: None,
        bands: vec![1e-3],
        sweeps: vec![Sweep {
            parameter: "explorations".into(),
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
        .filter(|r| r.experiment == "precision" && r.algorithm == "pso")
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
        .find(|r| r.experiment == "precision" && r.algorithm == "pso")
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
        .filter(|r| r.experiment == "budget-evaluations" && r.algorithm != "dls")
    {
        let budget = 100 * 150;
        assert!(
            r.fk_evaluations >= budget && r.fk_evaluations < budget * 13 / 10,
            "{r:?}"
        );
    }
    let md = report.markdown();
    for needle in ["Table 1", "Table 2", "Figs. 4–6", "| pso | 0.001 |"] {
        assert!(md.contains(needle), "{needle} missing from\n{md}");
    }
}

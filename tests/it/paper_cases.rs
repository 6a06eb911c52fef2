//! The paper's two cases (`../shared/paper/NOTES.md`, "Experiments to reproduce"), over
//! several seeds, each plan checked by the oracle. Every bound below names its source:
//! the paper's reported figure, or the error band the request asks for.

use crate::support::requests::*;
use serde_json::json;

const SEEDS: [u64; 6] = [1, 2, 3, 42, 1234, 987_654_321];

/// Plans `file` with BAS for every seed, with the paper's directions and with the
/// default ones, holds the oracle's steady-state error to `bound`, and requires every
/// sample inside the band.
fn assert_case_over_seeds(file: &str, bound: f64) {
    let req = example(file);
    for directions in [json!("joint"), json!(null)] {
        for seed in SEEDS {
            let mut solver = json!({ "algorithm": "bas", "seed": seed });
            if !directions.is_null() {
                solver["directions"] = directions.clone();
            }
            let (traj, checked) = checked_run(&with_solver(&req, solver));
            assert_eq!(checked.samples, 151);
            assert!(
                checked.steady_max_error <= bound,
                "{file} seed {seed} directions {directions}: steady-state max error {}",
                checked.steady_max_error
            );
            assert_eq!(
                traj.summary().flagged_samples,
                0,
                "{file} seed {seed} directions {directions}"
            );
        }
    }
}

/// Case 1: the paper reports a steady-state error of about 2e-5 m (Fig. 2).
#[test]
fn case1_five_link_planar_reaches_2e_5_within_limits() {
    assert_case_over_seeds("paper-case1-five-link.json", 2e-5);
}

/// Case 2: the paper shows the circle tracked (Fig. 3) without a figure; the bound is
/// the request's error band, 1e-5 m (the default).
#[test]
fn case2_iiwa7_reaches_1e_5_within_limits() {
    assert_case_over_seeds("paper-case2-iiwa7.json", 1e-5);
}

/// The paper's plain Algorithm 1 (no prediction): the same figures, 2e-5 m for both (the
/// case 1 figure; case 2 keeps its 1e-5 band at every sample, which the oracle checks).
#[test]
fn plain_algorithm_1_without_prediction_also_meets_the_band() {
    for file in ["paper-case1-five-link.json", "paper-case2-iiwa7.json"] {
        let req = example(file);
        for seed in [7, 8, 9] {
            let req = with_solver(
                &req,
                json!({ "algorithm": "bas", "seed": seed, "predict": false, "directions": "joint" }),
            );
            let (_, checked) = checked_run(&req);
            assert!(
                checked.steady_max_error <= 2e-5,
                "{file} seed {seed}: {}",
                checked.steady_max_error
            );
        }
    }
}

/// The DLS baseline inside the same box: within the request's 1e-5 m band in the
/// steady state on both cases.
#[test]
fn dls_baseline_tracks_both_cases() {
    for file in ["paper-case1-five-link.json", "paper-case2-iiwa7.json"] {
        let req = with_solver(&example(file), json!({ "algorithm": "dls" }));
        let (_, checked) = checked_run(&req);
        assert!(checked.steady_max_error <= 1e-5, "{file}: {checked:?}");
    }
}

/// Case 1 from the home pose, off the circle: the transient stays inside the limits
/// (the oracle) and the error settles by the steady-state window to the paper's 2e-5 m.
#[test]
fn case1_from_the_home_pose_converges_then_tracks() {
    let mut req = example("paper-case1-five-link.json");
    req.as_object_mut()
        .expect("object")
        .remove("initial_joints");
    let (traj, checked) = checked_run(&req);
    assert!(traj.error(0) > 0.1, "home is off the circle");
    assert!(checked.steady_max_error <= 2e-5, "{checked:?}");
}
